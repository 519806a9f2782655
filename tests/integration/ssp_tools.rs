//! The shipped `VehicleBridge.ssp` opened and run as a system-simulation tool does it: read
//! by the harness's SSP reader (its components, FMUs, parameter sets, connections,
//! DefaultExperiment and the step of its OMSimulator annotation), and run by the harness's
//! master in its OMSimulator mode ([`CosimOptions::as_omsimulator`]: Jacobi, input derivatives
//! of the highest declared order only, a step's warning taken as a failure, t ← t + h with a
//! last step to the stop time). Every figure `railvib cosim` prints is judged against the
//! monolithic reference.
//!
//! Also the study that decides `maxOutputDerivativeOrder`: the passage at 1 ms and 0.1 ms
//! with a master that sends only the highest declared order and with one that sends every
//! order, for a declared order of 1 and of 2.
//!
//! `cargo test --release --test integration ssp_tools:: -- --include-ignored --nocapture`
//! prints the tables.

use crate::common;
use fmi_harness::cosim::{CosimOptions, CosimResult, Extrapolation, Scheme};
use fmi_harness::ssp::Ssp;
use fmi_harness::{Fmu, StartValue};
use railvib::bridge::coupled::PassageSpec;
use railvib::bridge::system::recorded_outputs;
use railvib::bridge::BridgeParams;
use railvib::params::Params;
use railvib::passage::{
    recorded_signals, reference_passage, rel_diff, NamedFigure, PassageFigures,
};

/// The SSP's passage parameters: (speed, x_start) of the vehicle and the bridge's.
fn passage_parameters(ssp: &Ssp) -> (f64, f64, BridgeParams) {
    let real = |c: &str, n: &str| -> f64 {
        let comp = ssp.components.iter().find(|k| k.name == c).unwrap();
        match comp.parameters.iter().find(|(k, _)| k == n) {
            Some((_, StartValue::Real(v))) => *v,
            Some((_, StartValue::Integer(v))) => f64::from(*v),
            other => panic!("{c}.{n}: {other:?}"),
        }
    };
    let b = BridgeParams {
        l: real("bridge", "L"),
        ei: real("bridge", "EI"),
        mu: real("bridge", "mu"),
        zeta: real("bridge", "zeta"),
        n_modes: real("bridge", "n_modes") as usize,
    };
    (real("vehicle", "speed"), real("vehicle", "x_start"), b)
}

/// The figures of a run of the one-coach SSP.
fn figures(r: &CosimResult, t_end: f64) -> PassageFigures {
    let s = recorded_signals(&r.time, 1, |n| r.column(n)).expect("every signal recorded");
    PassageFigures::of_signals(&s, t_end)
}

/// The monolithic reference's figures for the SSP's passage, sampled every `h` to `t_end`.
fn reference_figures(ssp: &Ssp, h: f64, t_end: f64) -> PassageFigures {
    let (speed, x_start, b) = passage_parameters(ssp);
    let spec = PassageSpec {
        speed,
        x_start,
        t_end,
        dt_out: h,
        substeps: railvib::passage::reference_substeps(None, h),
    };
    let train = railvib::bridge::coupled::Train::single();
    let t = reference_passage(&Params::default(), &b, &train, &spec).expect("reference runs");
    PassageFigures::of_train(&t, usize::MAX)
}

/// The largest relative difference of the named figures (the label of the worst).
fn worst(a: &PassageFigures, r: &PassageFigures) -> (f64, &'static str) {
    a.named()
        .iter()
        .zip(r.named())
        .map(|(x, y): (&NamedFigure, NamedFigure)| (rel_diff(x.value, y.value), y.key))
        .fold((0.0, ""), |m, e| if e.0 > m.0 { e } else { m })
}

fn run(ssp: &Ssp, fmus: &[Fmu], options: CosimOptions) -> CosimResult {
    let options = CosimOptions {
        outputs: recorded_outputs(1),
        ..options
    };
    ssp.run(fmus, &options).unwrap_or_else(|e| {
        panic!(
            "the SSP run failed: {e}\n{:?}",
            e.log().map(|l| l.iter().rev().take(3).collect::<Vec<_>>())
        )
    })
}

#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn the_shipped_ssp_runs_in_a_master_that_behaves_as_omsimulator() {
    let ssp = Ssp::open(&common::ssp()).unwrap();
    let fmus = ssp.fmus().unwrap();
    let h = ssp
        .step_size
        .expect("the SSD carries OMSimulator's FixedStepMaster step size");
    let stop = ssp
        .stop_time
        .expect("the SSD has a DefaultExperiment stop time");
    // SSP 1.0 has no step attribute; each FMU's own DefaultExperiment step is for the FMU
    // alone (1 ms), not for the coupled system: the annotation is the only place.
    for s in ssp.fmu_step_sizes(&fmus) {
        assert!(s.is_some_and(|s| s > h));
    }
    let r = run(
        &ssp,
        &fmus,
        CosimOptions::as_omsimulator(ssp.start_time, stop, h),
    );
    let last = *r.time.last().unwrap();
    assert!(
        (last - stop).abs() <= 1e-12 * stop,
        "ends at the stop time: {last} vs {stop}"
    );
    let got = figures(&r, stop);
    let want = reference_figures(&ssp, h, stop);
    println!(
        "VehicleBridge.ssp at h = {h} s, master as OMSimulator, against the monolithic reference:"
    );
    for (a, b) in got.named().iter().zip(want.named()) {
        println!(
            "  {:<28} {:>12} {:>12}  {:+.3} %",
            b.key,
            a.show(a.value),
            b.show(b.value),
            100.0 * (a.value - b.value) / b.value.abs().max(f64::MIN_POSITIVE)
        );
    }
    let (e, key) = worst(&got, &want);
    assert!(
        e < 5e-3,
        "figure {key} is {:.3} % off the reference",
        100.0 * e
    );
}

/// The passage at step `h` with `extrapolation`, the FMUs' declared order capped at `order`:
/// the largest relative error of a figure, and that figure.
fn order_case(
    ssp: &Ssp,
    fmus: &[Fmu],
    h: f64,
    ex: Extrapolation,
    order: u32,
) -> (f64, &'static str) {
    let stop = ssp.stop_time.unwrap();
    let options = CosimOptions {
        max_derivative_order: Some(order),
        scheme: Scheme::Jacobi,
        extrapolation: ex,
        ..CosimOptions::as_omsimulator(ssp.start_time, stop, h)
    };
    let r = run(ssp, fmus, options);
    worst(&figures(&r, stop), &reference_figures(ssp, h, stop))
}

/// The SSP's FMUs unpacked with their `maxOutputDerivativeOrder` declared as `order` (the
/// binaries provide orders 1 and 2 whatever they declare), in component order.
fn declaring(ssp: &Ssp, order: u32, dirs: &mut Vec<tempfile::TempDir>) -> Vec<Fmu> {
    ssp.components
        .iter()
        .map(|c| {
            let dir = tempfile::tempdir().unwrap();
            let file = std::fs::File::open(&c.fmu_path).unwrap();
            zip::ZipArchive::new(file)
                .unwrap()
                .extract(dir.path())
                .unwrap();
            let md = dir.path().join("modelDescription.xml");
            let text = std::fs::read_to_string(&md).unwrap();
            let declared = "maxOutputDerivativeOrder=\"1\"";
            assert!(text.contains(declared), "{}: declares order 1", c.name);
            let text = text.replace(declared, &format!("maxOutputDerivativeOrder=\"{order}\""));
            std::fs::write(&md, text).unwrap();
            let fmu = Fmu::open_unpacked(dir.path()).unwrap();
            dirs.push(dir);
            fmu
        })
        .collect()
}

#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn the_declared_derivative_order_is_the_one_both_kinds_of_master_gain_from() {
    let ssp = Ssp::open(&common::ssp()).unwrap();
    let mut dirs = Vec::new();
    let fmus = declaring(&ssp, 2, &mut dirs);
    println!("worst figure error of VehicleBridge.ssp, Jacobi, against the monolithic reference:");
    println!(
        "  {:<10} {:<22} {:>16} {:>16}",
        "h", "master", "declared 1", "declared 2"
    );
    let mut table = Vec::new();
    for h in [1e-3, 1e-4] {
        for (ex, what) in [
            (Extrapolation::HighestOrder, "highest order only"),
            (Extrapolation::AllOrders, "every order"),
        ] {
            let one = order_case(&ssp, &fmus, h, ex, 1);
            let two = order_case(&ssp, &fmus, h, ex, 2);
            println!(
                "  {h:<10} {what:<22} {:>9.3} % ({}) {:>9.3} % ({})",
                100.0 * one.0,
                one.1,
                100.0 * two.0,
                two.1
            );
            table.push((h, ex, one.0, two.0));
        }
    }
    let held = order_case(&ssp, &fmus, 1e-4, Extrapolation::None, 0);
    println!(
        "  held inputs at 1e-4: {:.3} % ({})",
        100.0 * held.0,
        held.1
    );
    for &(h, ex, one, two) in &table {
        if ex == Extrapolation::HighestOrder {
            // Declared 2, a master that sends only order 2 passes ü without u̇: the input is
            // held to first order, no better than without derivatives.
            assert!(
                two > 3.0 * one,
                "h = {h}: highest order only: declared 2 ({two:.3e}) should be far worse than 1 ({one:.3e})"
            );
        }
    }
}
