//! The vehicle–bridge passage with the Model-Exchange master (`railvib cosim --interface me`):
//! both FMUs integrated as one ODE system by DOP853 against the library's own monolithic
//! vehicle+bridge ODE (`railvib::bridge::coupled::monolithic_passage`, RK4), the independence
//! of the result from the output interval, and `railvib simulate --interface me` against the
//! exact Co-Simulation step.
//!
//! Needs target/fmu/RailVehicle.fmu and RailBridge.fmu (scripts/test.sh builds them first).

use crate::common;

use common::railvib;

fn fmus() -> (String, String) {
    (
        common::built("RailVehicle.fmu").display().to_string(),
        common::built("RailBridge.fmu").display().to_string(),
    )
}

/// Reads a CSV written by the CLI: header and rows.
fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

/// At rtol 1e-10 the ME passage is the monolithic ODE to ≤ 1e-6 of the peaks: midspan
/// deflection, carbody acceleration, deck acceleration, wheel loads, and the summary's peak
/// deck acceleration and minimum wheel load. The reference runs RK4 at 10 µs (100 substeps per
/// ms), whose own error is below 1e-8 of these peaks (halving its step changes them by less
/// than that: docs/coupling.md's numbers in the report).
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn me_passage_matches_the_monolithic_reference() {
    let (vf, bf) = fmus();
    let (ok, out, err) = railvib(&[
        "cosim",
        "--vehicle-fmu",
        &vf,
        "--bridge-fmu",
        &bf,
        "--interface",
        "me",
        "--rtol",
        "1e-10",
        "--reference",
        "--reference-substeps",
        "100",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["interface"], "me");
    assert_eq!(v["rtol"].as_f64(), Some(1e-10));
    assert_eq!(v["me_stats"]["states"].as_u64(), Some(248));
    let r = &v["reference"];
    for (name, bound) in [
        ("z_midspan_rel_error", 1e-8),
        ("acc_centre_rel_error", 1e-8),
        ("acc_midspan_rel_error", 1e-6),
        ("wheel_load_rel_error", 1e-6),
        ("peak_deck_acceleration_rel_error", 1e-6),
        ("min_wheel_load_rel_error", 1e-6),
    ] {
        let e = r[name].as_f64().unwrap();
        assert!(e <= bound, "{name} = {e:e} > {bound:e}\n{out}");
    }
    // The same passage, not a trivial one: the deck deflects by millimetres.
    let z = v["peak_midspan_deflection_m"].as_f64().unwrap();
    assert!(z > 1e-3 && z < 1e-2, "{z}");
    // A loose tolerance is measurably worse: the comparison can fail.
    let (ok, out, err) = railvib(&[
        "cosim",
        "--vehicle-fmu",
        &vf,
        "--bridge-fmu",
        &bf,
        "--interface",
        "me",
        "--rtol",
        "1e-5",
        "--reference",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let e = v["reference"]["acc_midspan_rel_error"].as_f64().unwrap();
    assert!(e > 1e-5, "rtol 1e-5 gave acc_midspan error {e:e}");
}

/// The output interval only samples the trajectory: 1 ms and 0.5 ms give the same values at
/// the common times (DOP853's step sequence does not depend on it; the dense output is 7th
/// order).
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn me_passage_does_not_depend_on_the_output_interval() {
    let (vf, bf) = fmus();
    let dir = std::env::temp_dir().join(format!("railvib-me-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut runs = Vec::new();
    for step in ["1e-3", "5e-4"] {
        let csv = dir.join(format!("passage-{step}.csv"));
        let (ok, out, err) = railvib(&[
            "cosim",
            "--vehicle-fmu",
            &vf,
            "--bridge-fmu",
            &bf,
            "--interface",
            "me",
            "--rtol",
            "1e-10",
            "--step",
            step,
            "--t-end",
            "2.5",
            "--csv",
            csv.to_str().unwrap(),
        ]);
        assert!(ok, "{err}");
        assert!(
            out.contains("Model Exchange (DOP853, rtol = 1e-10"),
            "{out}"
        );
        runs.push(read_csv(&csv));
    }
    let (h1, coarse) = &runs[0];
    let (h2, fine) = &runs[1];
    assert_eq!(h1, h2);
    assert_eq!(coarse.len(), 2501);
    assert_eq!(fine.len(), 5001);
    for (c, name) in h1.iter().enumerate().skip(1) {
        let peak = fine.iter().fold(0.0f64, |m, r| m.max(r[c].abs()));
        let mut err = 0.0f64;
        for (k, row) in coarse.iter().enumerate() {
            let other = &fine[2 * k];
            assert!((row[0] - other[0]).abs() < 1e-12);
            err = err.max((row[c] - other[c]).abs());
        }
        let rel = if peak > 0.0 { err / peak } else { err };
        assert!(
            rel < 1e-8,
            "{name}: 1 ms vs 0.5 ms differ by {rel:e} of the peak"
        );
    }
}

/// `railvib simulate --interface me` integrates the vehicle's derivatives with the inputs of
/// the CSV interpolated linearly; the CS run with input derivatives is exact for such inputs.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn simulate_model_exchange_matches_the_exact_co_simulation_step() {
    let (vf, _) = fmus();
    let dir = std::env::temp_dir().join(format!("railvib-me-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("eta.csv");
    let mut text = String::from("time,eta[1],eta[2]\n");
    for k in 0..=1000 {
        let t = k as f64 * 1e-3;
        let e1 = 1e-3 * (t * 37.0).sin() * (t * 3.0).cos();
        let e2 = if (0.3..0.31).contains(&t) { -2e-4 } else { 0.0 };
        text.push_str(&format!("{t},{e1},{e2}\n"));
    }
    std::fs::write(&input, text).unwrap();
    let mut results = Vec::new();
    for interface in ["cs", "me"] {
        let out_csv = dir.join(format!("{interface}.csv"));
        let mut args = vec![
            "simulate",
            "--fmu",
            &vf,
            "--interface",
            interface,
            "--set",
            "track_model=2",
            "--start-time",
            "0",
            "--stop-time",
            "1",
            "--step",
            "1e-3",
            "--input",
            input.to_str().unwrap(),
            "--outputs",
            "acc_centre,acc_bogie1,wheel_load[1],wheel_load[2]",
            "-o",
            out_csv.to_str().unwrap(),
        ];
        if interface == "cs" {
            args.push("--input-derivatives");
        } else {
            args.extend(["--rtol", "1e-10"]);
        }
        let (ok, _, err) = railvib(&args);
        assert!(ok, "{interface}: {err}");
        results.push(read_csv(&out_csv));
    }
    let (hc, cs) = &results[0];
    let (hm, me) = &results[1];
    assert_eq!(hc, hm);
    assert_eq!(cs.len(), me.len());
    for c in 1..hc.len() {
        let peak = cs.iter().fold(0.0f64, |m, r| m.max(r[c].abs()));
        let err = cs
            .iter()
            .zip(me)
            .fold(0.0f64, |m, (a, b)| m.max((a[c] - b[c]).abs()));
        assert!(peak > 0.0);
        // The input has a kink at every table point (1 ms), which DOP853 steps across: 1.6e-7
        // for wheel_load[1] at rtol 1e-10.
        assert!(err / peak < 1e-6, "{}: ME vs CS {:e}", hc[c], err / peak);
    }
}
