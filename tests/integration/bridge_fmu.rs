//! The packaged `RailBridge.fmu`, loaded through `dlopen` by our importer, against closed
//! forms: a single moving constant force against Frýba's solution at mid-span, and the
//! span's eigenfrequencies against (nπ/L)²√(EI/μ).

use crate::common;

use common::{bridge_fmu, train_offsets};
use fmi_harness::{Instance, Status};
use railvib::bridge::analytic::moving_force_midspan_z;
use railvib::bridge::BridgeParams;
use std::f64::consts::PI;

/// An initialised bridge instance with the given span parameters.
fn bridge(fmu: &fmi_harness::Fmu, b: &BridgeParams, name: &str) -> Instance {
    let inst = fmu.instantiate(name, true).unwrap();
    let vr = |n: &str| fmu.vr(n).unwrap();
    assert_eq!(
        inst.set_real(
            &[vr("L"), vr("EI"), vr("mu"), vr("zeta")],
            &[b.l, b.ei, b.mu, b.zeta]
        ),
        Status::Ok
    );
    assert_eq!(
        inst.set_integer(&[vr("n_modes")], &[b.n_modes as i32]),
        Status::Ok
    );
    assert_eq!(inst.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(inst.enter_initialization_mode(), Status::Ok);
    assert_eq!(inst.exit_initialization_mode(), Status::Ok);
    inst
}

/// One force P = 100 kN enters the span at t = 0 and crosses it at speed v; the FMU gets
/// `x_load[1]` = v·t at each communication point with its derivative v (a master's linear
/// extrapolation), the other three loads stay off the span. Its `z_midspan` at every
/// communication point is compared with Frýba's closed form (damped modes, 200 terms),
/// over the passage and 1 s of free vibration after it.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn a_moving_constant_force_matches_frybas_closed_form_at_midspan() {
    let fmu = bridge_fmu();
    let vr = |n: &str| fmu.vr(n).unwrap();
    let (force, x) = (
        [1, 2, 3, 4].map(|j| vr(&format!("force[{j}]"))),
        [1, 2, 3, 4].map(|j| vr(&format!("x_load[{j}]"))),
    );
    let zm = vr("z_midspan");
    let b = BridgeParams::default();
    let p = 100e3;
    let h = 1e-3;
    println!("alpha  v [m/s]  peak z [mm]  max |FMU - Fryba| / peak  (h = 1 ms, 10 modes)");
    for alpha in [0.1, 0.5] {
        let v = alpha * b.critical_speed();
        let inst = bridge(&fmu, &b, "fryba");
        let t_end = b.l / v + 1.0;
        let n = (t_end / h).ceil() as usize;
        let (mut peak, mut err) = (0.0f64, 0.0f64);
        for k in 0..n {
            let t = k as f64 * h;
            assert_eq!(
                inst.set_real(
                    &[force[0], force[1], force[2], force[3], x[0], x[1], x[2], x[3]],
                    &[p, 0.0, 0.0, 0.0, v * t, -100.0, -100.0, -100.0],
                ),
                Status::Ok
            );
            assert_eq!(
                inst.set_real_input_derivatives(&[x[0]], &[1], &[v]),
                Status::Ok
            );
            assert_eq!(inst.do_step(t, h, true), Status::Ok);
            let z = inst.get_real(&[zm]).unwrap()[0];
            let exact = moving_force_midspan_z(&b, p, v, t + h, 200);
            peak = peak.max(exact.abs());
            err = err.max((z - exact).abs());
        }
        println!(
            "{alpha:5.2}  {v:7.2}  {:11.4}  {:.2e}",
            peak * 1e3,
            err / peak
        );
        // The bound is 1 %; measured 1e-4 (modal truncation and the chord of the
        // moving load's modal force over each step).
        assert!(err < 1e-2 * peak, "alpha {alpha}: {:e}", err / peak);
        assert!(err < 1e-3 * peak, "alpha {alpha}: {:e}", err / peak);
    }
}

/// Undamped free vibration after a one-step impulse at 0.2 L, read at four points (the four
/// `rail_z` outputs under force-free "loads" used as probes): the modal coordinates follow
/// from the 4×4 system of mode shapes, and each samples cos(ω_n t + φ) exactly, so
/// q_{k+1} + q_{k−1} = 2 cos(ω_n h)·q_k gives ω_n. Against (nπ/L)²√(EI/μ) written out here.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn the_span_vibrates_at_the_euler_bernoulli_eigenfrequencies() {
    let fmu = bridge_fmu();
    let vr = |n: &str| fmu.vr(n).unwrap();
    let force = [1, 2, 3, 4].map(|j| vr(&format!("force[{j}]")));
    let x = [1, 2, 3, 4].map(|j| vr(&format!("x_load[{j}]")));
    let rail = [1, 2, 3, 4].map(|j| vr(&format!("rail_z[{j}]")));
    let b = BridgeParams {
        zeta: 0.0,
        n_modes: 4,
        ..BridgeParams::default()
    };
    let probes = [0.2, 0.35, 0.6, 0.85].map(|s| s * b.l);
    let inst = bridge(&fmu, &b, "modes");
    let h = 2e-3;
    let steps = 600;
    let mut z = Vec::with_capacity(steps);
    for k in 0..steps {
        let p = if k == 0 { 50e3 } else { 0.0 };
        let mut vrs = force.to_vec();
        vrs.extend(x);
        let mut vals = vec![p, 0.0, 0.0, 0.0];
        vals.extend(probes);
        assert_eq!(inst.set_real(&vrs, &vals), Status::Ok);
        assert_eq!(inst.do_step(k as f64 * h, h, true), Status::Ok);
        let r = inst.get_real(&rail).unwrap();
        z.push([r[0], r[1], r[2], r[3]]);
    }
    // Mode shapes at the probes: z_p = Σ_n sin(nπ x_p / L) q_n.
    let s = nalgebra::Matrix4::from_fn(|p, n| ((n + 1) as f64 * PI * probes[p] / b.l).sin());
    let s_inv = s.try_inverse().unwrap();
    let q: Vec<nalgebra::Vector4<f64>> = z
        .iter()
        .map(|zk| s_inv * nalgebra::Vector4::from_column_slice(zk))
        .collect();
    println!("mode  f (FMU) [Hz]  f = (nπ/L)²√(EI/μ)/2π [Hz]  rel. difference");
    for (n, w) in (0..4).map(|n| (n, (n + 1) as f64)) {
        // Least squares over the free record (from the second step: the first holds the
        // impulse): 2cos(ωh) = Σ q_k (q_{k+1} + q_{k−1}) / Σ q_k².
        let (mut num, mut den) = (0.0, 0.0);
        for k in 2..steps - 1 {
            num += q[k][n] * (q[k + 1][n] + q[k - 1][n]);
            den += q[k][n] * q[k][n];
        }
        let omega = (num / den / 2.0).acos() / h;
        let k = w * PI / b.l;
        let formula = k * k * (b.ei / b.mu).sqrt();
        let rel = (omega - formula).abs() / formula;
        println!(
            "{:4}  {:12.6}  {:27.6}  {rel:.1e}",
            n + 1,
            omega / (2.0 * PI),
            formula / (2.0 * PI)
        );
        assert!(rel < 1e-8, "mode {}: {omega} vs {formula}", n + 1);
    }
}

/// EN 1991-2 6.4.6.5(3): the deck acceleration of a bridge check counts the modes up to
/// f_max = max(30 Hz, 1.5 f₁, f₃). One force P = 100 kN crosses the default span (f₁ = 3.554
/// Hz, f₃ = 9 f₁ = 32.0 Hz, so modes 1–3) at α = 0.5; the FMU's `acc_midspan_en` against
/// the closed-form modal superposition truncated here by hand to those three modes
/// (q̈ₙ = fₙ(t) − 2ζωₙq̇ₙ − ωₙ²qₙ from Frýba's qₙ, q̇ₙ), and `acc_midspan` against the same
/// sum over all ten modes. The two differ by the high modes (the force's direct term
/// included), which is what the filter removes.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn the_en_filtered_deck_acceleration_is_the_three_mode_closed_form() {
    use railvib::bridge::analytic::moving_force_mode;
    let fmu = bridge_fmu();
    let vr = |n: &str| fmu.vr(n).unwrap();
    let (force, x) = (
        [1, 2, 3, 4].map(|j| vr(&format!("force[{j}]"))),
        [1, 2, 3, 4].map(|j| vr(&format!("x_load[{j}]"))),
    );
    let (acc, acc_en) = (vr("acc_midspan"), vr("acc_midspan_en"));
    let b = BridgeParams::default();
    // Written out: f_n = n²·(π/(2L²))·√(EI/μ); f_max = max(30, 1.5 f₁, f₃) = f₃ = 31.99 Hz.
    let f1 = PI / (2.0 * b.l * b.l) * (b.ei / b.mu).sqrt();
    let f_max = 30f64.max(1.5 * f1).max(9.0 * f1);
    let n_en = (1..=b.n_modes)
        .filter(|&n| (n * n) as f64 * f1 <= f_max * (1.0 + 1e-9))
        .count();
    assert_eq!(n_en, 3);
    // At 1 ms the all-mode sum is off by 1.8 % (mode 10 at ω₁₀h = 2.2 under the chord of
    // the modal force), the three EN modes by 5.7e-4; at 0.25 ms both are resolved.
    let (p, h) = (100e3, 2.5e-4);
    let v = 0.5 * b.critical_speed();
    // Σ_{n ≤ m} sin(nπ/2)·q̈ₙ(t) of the closed form.
    let closed = |t: f64, m: usize| -> f64 {
        (1..=m)
            .map(|n| {
                let w = (n * n) as f64 * 2.0 * PI * f1;
                let (q, qd) = moving_force_mode(&b, n, p, v, t);
                let f = if t <= b.l / v {
                    -2.0 * p / (b.mu * b.l) * (n as f64 * PI * v * t / b.l).sin()
                } else {
                    0.0
                };
                (n as f64 * PI / 2.0).sin() * (f - 2.0 * b.zeta * w * qd - w * w * q)
            })
            .sum()
    };
    let inst = bridge(&fmu, &b, "en");
    let t_end = b.l / v + 0.5;
    let n = (t_end / h).ceil() as usize;
    let (mut peak_en, mut err_en, mut peak_all, mut err_all, mut diff) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for k in 0..n {
        let t = k as f64 * h;
        assert_eq!(
            inst.set_real(
                &[force[0], force[1], force[2], force[3], x[0], x[1], x[2], x[3]],
                &[p, 0.0, 0.0, 0.0, v * t, -100.0, -100.0, -100.0],
            ),
            Status::Ok
        );
        assert_eq!(
            inst.set_real_input_derivatives(&[x[0]], &[1], &[v]),
            Status::Ok
        );
        assert_eq!(inst.do_step(t, h, true), Status::Ok);
        let y = inst.get_real(&[acc, acc_en]).unwrap();
        let (e_all, e_en) = (closed(t + h, b.n_modes), closed(t + h, 3));
        peak_en = peak_en.max(e_en.abs());
        peak_all = peak_all.max(e_all.abs());
        err_en = err_en.max((y[1] - e_en).abs());
        err_all = err_all.max((y[0] - e_all).abs());
        diff = diff.max((e_all - e_en).abs());
    }
    println!(
        "peak acc: EN modes {peak_en:.4}, all {peak_all:.4} m/s²; max |FMU − closed| / peak: \
         EN {:.2e}, all {:.2e}; max |all − EN| / peak EN {:.2e}",
        err_en / peak_en,
        err_all / peak_all,
        diff / peak_en
    );
    assert!(err_en < 1e-3 * peak_en, "{:e}", err_en / peak_en);
    assert!(err_all < 5e-3 * peak_all, "{:e}", err_all / peak_all);
    // The filter matters: the high modes change the peak by more than the FMU's error.
    assert!(diff > 10.0 * err_en, "{diff} vs {err_en}");
}

/// The first mode's free vibration amplitude A = √(q₁² + (q̇₁/ω₁)²) (undamped) read from the
/// FMU's `q[1]`, `qdot[1]` after `loads` constant forces P spaced `d` apart have crossed the
/// span at `v`; h = 0.1 ms, 10 modes, each load given with its velocity (linear extrapolation).
fn free_amplitude_after(b: &BridgeParams, loads: usize, d: f64, v: f64) -> f64 {
    let fmu = bridge_fmu();
    let vr = |n: &str| fmu.vr(n).unwrap();
    let force = [1, 2, 3, 4].map(|j| vr(&format!("force[{j}]")));
    let x = [1, 2, 3, 4].map(|j| vr(&format!("x_load[{j}]")));
    let (q1, qd1) = (vr("q[1]"), vr("qdot[1]"));
    let inst = bridge(&fmu, b, "free");
    let (p, h) = (100e3, 1e-4);
    let t_end = (b.l + (loads - 1) as f64 * d) / v + 0.01;
    let n = (t_end / h).ceil() as usize;
    for k in 0..n {
        let t = k as f64 * h;
        let mut vrs = force.to_vec();
        vrs.extend(x);
        let mut vals: Vec<f64> = (0..4).map(|j| if j < loads { p } else { 0.0 }).collect();
        vals.extend((0..4).map(|j| v * t - j as f64 * d));
        assert_eq!(inst.set_real(&vrs, &vals), Status::Ok);
        assert_eq!(
            inst.set_real_input_derivatives(&x, &[1; 4], &[v; 4]),
            Status::Ok
        );
        assert_eq!(inst.do_step(t, h, true), Status::Ok);
    }
    let y = inst.get_real(&[q1, qd1]).unwrap();
    let w1 = b.omega(1);
    (y[0] * y[0] + (y[1] / w1).powi(2)).sqrt()
}

/// Closed-form speeds of a span under a row of equal loads (EN 1991-2's resonance check):
/// at V = f₁·d the free vibrations that four loads spaced d leave behind are in phase, so
/// the first mode's free amplitude is 4× that of one load (undamped, linear); at the
/// cancellation speed V = 2f₁L/3 a single load leaves the first mode at rest, and so does a
/// row of them. Both through the FMU, against numbers written out here (not the FMU's own
/// output captured once).
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn resonance_and_cancellation_speeds_of_a_row_of_loads() {
    use railvib::bridge::en1990::{cancellation_speeds, resonance_speeds};
    let b = BridgeParams {
        zeta: 0.0,
        ..BridgeParams::default()
    };
    let f1 = b.omega(1) / (2.0 * PI);
    let d = 18.0;
    // f₁·d = 63.98 m/s (230 km/h).
    let v_res = resonance_speeds(f1, d, 1)[0];
    assert!((v_res - 3.5543 * 18.0).abs() < 1e-2, "{v_res}");
    let one = free_amplitude_after(&b, 1, d, v_res);
    let four = free_amplitude_after(&b, 4, d, v_res);
    println!(
        "V = f1·d = {v_res:.3} m/s: A(4 loads)/A(1 load) = {:.5}",
        four / one
    );
    assert!((four / one - 4.0).abs() < 1e-3, "{}", four / one);
    // Off resonance (V = 0.9 f₁d) the four do not add up: |Σ e^{iω₁ k d/V}| < 4.
    let off = 0.9 * v_res;
    let ratio_off = free_amplitude_after(&b, 4, d, off) / free_amplitude_after(&b, 1, d, off);
    let phase = 2.0 * PI * f1 * d / off;
    let expect = ((0..4)
        .map(|k| (k as f64 * phase).cos())
        .sum::<f64>()
        .powi(2)
        + (0..4)
            .map(|k| (k as f64 * phase).sin())
            .sum::<f64>()
            .powi(2))
    .sqrt();
    println!("V = 0.9 f1·d: ratio {ratio_off:.5}, |Σ exp(iω₁kd/V)| = {expect:.5}");
    assert!(
        (ratio_off - expect).abs() < 1e-3 * 4.0,
        "{ratio_off} vs {expect}"
    );
    // Cancellation: V = 2f₁L/3 = 59.24 m/s; one load's free amplitude there is < 0.2 % of the
    // one at 0.8 of that speed (the second-order residual of the 0.1-ms chord).
    let v_can = cancellation_speeds(f1, b.l, 1)[0];
    assert!((v_can - 2.0 * 3.5543 * 25.0 / 3.0).abs() < 1e-2, "{v_can}");
    let at = free_amplitude_after(&b, 1, d, v_can);
    let near = free_amplitude_after(&b, 1, d, 0.8 * v_can);
    println!("V_can = {v_can:.3} m/s: A = {at:.3e} m vs {near:.3e} m at 0.8 V_can");
    assert!(at < 2e-3 * near, "{at} vs {near}");
    let row = free_amplitude_after(&b, 4, d, v_can);
    assert!(row < 8e-3 * near, "{row} vs {near}");
}

/// Runs one bridge instance with `n_loads` = the number of loads: constant forces `p` at the
/// offsets behind a first axle that enters the span at t = 0 at speed v, each given with its
/// velocity (a master's linear extrapolation), over `t_end`; returns (t, z_midspan) at every
/// communication point and the first mode's free amplitude √(q₁² + (q̇₁/ω₁)²) at the end.
fn train_of_loads(
    b: &BridgeParams,
    offsets: &[f64],
    p: f64,
    v: f64,
    h: f64,
    t_end: f64,
) -> (Vec<(f64, f64)>, f64) {
    let fmu = bridge_fmu();
    let vr = |n: &str| fmu.vr(n).unwrap();
    let n = offsets.len();
    let force: Vec<u32> = (1..=n).map(|j| vr(&format!("force[{j}]"))).collect();
    let x: Vec<u32> = (1..=n).map(|j| vr(&format!("x_load[{j}]"))).collect();
    // The loads are consecutive value references (one FMI 3.0 array).
    assert!(force.windows(2).all(|w| w[1] == w[0] + 1));
    assert!(x.windows(2).all(|w| w[1] == w[0] + 1));
    let (zm, q1, qd1) = (vr("z_midspan"), vr("q[1]"), vr("qdot[1]"));
    let inst = fmu.instantiate("train", true).unwrap();
    assert_eq!(
        inst.set_real(
            &[vr("L"), vr("EI"), vr("mu"), vr("zeta")],
            &[b.l, b.ei, b.mu, b.zeta]
        ),
        Status::Ok
    );
    assert_eq!(
        inst.set_integer(
            &[vr("n_modes"), vr("n_loads")],
            &[b.n_modes as i32, n as i32]
        ),
        Status::Ok
    );
    assert_eq!(inst.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(inst.enter_initialization_mode(), Status::Ok);
    assert_eq!(inst.exit_initialization_mode(), Status::Ok);
    let steps = (t_end / h).ceil() as usize;
    let mut z = Vec::with_capacity(steps);
    let mut vrs = force.clone();
    vrs.extend(&x);
    for k in 0..steps {
        let t = k as f64 * h;
        let mut vals = vec![p; n];
        vals.extend(offsets.iter().map(|o| v * t - o));
        assert_eq!(inst.set_real(&vrs, &vals), Status::Ok);
        assert_eq!(
            inst.set_real_input_derivatives(&x, &vec![1; n], &vec![v; n]),
            Status::Ok
        );
        assert_eq!(inst.do_step(t, h, true), Status::Ok);
        z.push((t + h, inst.get_real(&[zm]).unwrap()[0]));
    }
    let y = inst.get_real(&[q1, qd1]).unwrap();
    let w1 = b.omega(1);
    (z, (y[0] * y[0] + (y[1] / w1).powi(2)).sqrt())
}

/// The bridge FMU alone under a train of ten coaches' 40 constant axle loads (n_loads = 40)
/// at 200 km/h against Frýba's closed-form series superposed over the 40 loads (200 terms,
/// damped), every 2 ms (each 8th communication point: the series' 40 × 200 terms at all 22 450
/// would take half a minute) over the passage and 0.5 s after it.
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn forty_moving_loads_match_frybas_series() {
    use railvib::bridge::analytic::moving_forces_midspan_z;
    let b = BridgeParams::default();
    let offsets = train_offsets(10, 26.4);
    assert_eq!(offsets.len(), 40);
    let (p, v, h) = (100e3, 200.0 / 3.6, 2.5e-4);
    let t_end = (b.l + offsets[39]) / v + 0.5;
    let (z, _) = train_of_loads(&b, &offsets, p, v, h, t_end);
    let loads: Vec<(f64, f64)> = offsets.iter().map(|o| (p, o / v)).collect();
    let (mut peak, mut err) = (0.0f64, 0.0f64);
    for &(t, zf) in z.iter().step_by(8) {
        let exact = moving_forces_midspan_z(&b, &loads, v, t, 200);
        peak = peak.max(exact.abs());
        err = err.max((zf - exact).abs());
    }
    println!(
        "40 loads at 200 km/h: peak {:.4} mm, max |FMU − Frýba| / peak = {:.2e}",
        peak * 1e3,
        err / peak
    );
    // Several loads on the span at once: millimetres, more than one 100-kN load's 1.3 mm.
    assert!(peak > 3e-3, "{peak}");
    assert!(err < 1e-3 * peak, "{:e}", err / peak);
}

/// A train resonates the span at V = f₁·d (d the coach length, EN 1991-2's resonance speed
/// with i = 1): the first mode's free vibration after ten coaches (40 loads) is ten times
/// that after one coach (undamped: each coach leaves the same vibration, in phase); at
/// 0.9·f₁·d the ten add up to |Σₖ e^{iω₁kd/V}| (k = 0 … 9), 1.0000 here (measured 1.00000).
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn a_train_of_forty_loads_resonates_at_f1_d() {
    use railvib::bridge::en1990::resonance_speeds;
    let b = BridgeParams {
        zeta: 0.0,
        ..BridgeParams::default()
    };
    let f1 = b.omega(1) / (2.0 * PI);
    let d = 26.4;
    let v_res = resonance_speeds(f1, d, 1)[0];
    assert!((v_res - 3.5543 * 26.4).abs() < 1e-2, "{v_res}");
    let amp = |coaches: usize, v: f64| {
        let o = train_offsets(coaches, d);
        let t_end = (b.l + o[o.len() - 1]) / v + 0.01;
        train_of_loads(&b, &o, 100e3, v, 1e-4, t_end).1
    };
    let ratio = amp(10, v_res) / amp(1, v_res);
    println!(
        "V = f1·d = {:.1} km/h: A(10 coaches)/A(1 coach) = {ratio:.5}",
        v_res * 3.6
    );
    assert!((ratio - 10.0).abs() < 1e-2, "{ratio}");
    let off = 0.9 * v_res;
    let phase = 2.0 * PI * f1 * d / off;
    let (c, s) = (0..10).fold((0.0, 0.0), |(c, s), k| {
        let a = k as f64 * phase;
        (c + a.cos(), s + a.sin())
    });
    let expect = (c * c + s * s).sqrt();
    let ratio_off = amp(10, off) / amp(1, off);
    println!("V = 0.9 f1·d: ratio {ratio_off:.5}, |Σ exp(iω₁kd/V)| = {expect:.5}");
    assert!(expect < 2.0, "{expect}");
    assert!((ratio_off - expect).abs() < 1e-2, "{ratio_off} vs {expect}");
}

/// EN 1991-2's cancellation for a train: one constant load crossing the span leaves its first
/// mode with the free amplitude A ∝ |cos(π/(2S))|, S = V/(2f₁L) (undamped), which vanishes at
/// V_i = 2f₁L/(2i + 1) (`cancellation_speeds`) whatever the coach length; every axle of a
/// train then leaves the span at rest, so the train leaves nothing either, even where the
/// coaches' vibrations would add up in phase. Ten coaches (40 loads, n_loads = 40) at
/// V₁ = 2f₁L/3 = 213.3 km/h for two coach lengths d: 26.4 m (seed001's), where the ten free
/// vibrations off cancellation would sum to |Σₖ e^{iω₁kd/V}| = 0.50 of one coach's, and
/// d = 4L/3 = 33.3 m, for which V₁ is also the train's resonance speed f₁d/2 (ω₁d/V₁ = 4π:
/// L/d = (2i + 1)/(2j) with i = 1, j = 2), so that they would add up tenfold. Measured
/// against one coach at the generic speed 0.8·V₁ (A₀, what a coach leaves where nothing
/// cancels). In exact arithmetic the residual is 0; the FMU's comes from the 0.1-ms chord of
/// each load's modal force (second order in h), per coach the residual r₁ of one coach at
/// V₁, and ten coaches' residuals add up to at most 10·r₁ (triangle inequality).
#[test]
#[ignore = "needs target/fmu: cargo run --release -p fmu-build, then cargo test -- --ignored"]
fn a_train_of_forty_loads_leaves_the_span_at_rest_at_the_cancellation_speed() {
    use railvib::bridge::en1990::{cancellation_speeds, resonance_speeds};
    let b = BridgeParams {
        zeta: 0.0,
        ..BridgeParams::default()
    };
    let f1 = b.omega(1) / (2.0 * PI);
    let v_can = cancellation_speeds(f1, b.l, 1)[0];
    assert!((v_can - 2.0 * 3.5543 * 25.0 / 3.0).abs() < 1e-2, "{v_can}");
    // (free amplitude after the train, peak |z_midspan| once the last coach is alone on the
    // span: from the exit of the second last coach's last axle)
    let run = |coaches: usize, d: f64, v: f64| {
        let o = train_offsets(coaches, d);
        let t_end = (b.l + o[o.len() - 1]) / v + 0.01;
        let (z, a) = train_of_loads(&b, &o, 100e3, v, 1e-4, t_end);
        let alone = if coaches > 1 {
            (b.l + o[o.len() - 5]) / v
        } else {
            0.0
        };
        let peak = z
            .iter()
            .filter(|&&(t, _)| t >= alone)
            .fold(0.0f64, |m, &(_, z)| m.max(z.abs()));
        (a, peak)
    };
    let d_res = 4.0 * b.l / 3.0;
    let v_res2 = resonance_speeds(f1, d_res, 2)[1];
    assert!((v_res2 - v_can).abs() < 1e-9 * v_can, "{v_res2} vs {v_can}");
    for d in [26.4, d_res] {
        let a0 = run(1, d, 0.8 * v_can).0;
        let (r1, z1) = run(1, d, v_can);
        let (r10, z10) = run(10, d, v_can);
        let phase = 2.0 * PI * f1 * d / v_can;
        let (c, s) = (0..10).fold((0.0, 0.0), |(c, s), k| {
            let a = k as f64 * phase;
            (c + a.cos(), s + a.sin())
        });
        let in_phase = (c * c + s * s).sqrt();
        println!(
            "d = {d:.2} m, V1 = {:.2} km/h: A0 (1 coach, 0.8 V1) = {a0:.4e} m; at V1: r1 (1 coach) \
             = {r1:.3e} m = {:.2e} A0, A (10 coaches) = {r10:.3e} m = {:.2e} A0 = {:.3} r1; \
             |Σ exp(iω1kd/V1)| = {in_phase:.4}; peak |z| with coach 10 alone on the span {:.4} mm (1 coach: {:.4} mm)",
            v_can * 3.6,
            r1 / a0,
            r10 / a0,
            r10 / r1,
            z10 * 1e3,
            z1 * 1e3
        );
        // The last coach's loads (37–40) act: once coach 9 has left the span at rest, coach
        // 10 deflects it as one coach an empty span (measured 3.1132 mm both, both d).
        assert!((z10 - z1).abs() < 1e-3 * z1, "{z10} vs {z1}");
        // Measured: r₁ = 5.3e-7 A₀ for both d; ten coaches 3.98e-6 A₀ (7.46 r₁) at d = 26.4
        // m and 3.88e-6 A₀ (7.27 r₁) at d = 4L/3, where off cancellation they would leave
        // 10 A₀. Each coach's chord residual is r₁ up to where its axles fall in the step
        // grid, so the sum stays below 10·r₁ with a margin of 1.5 for that, and below 1e-5 A₀
        // (10·r₁ = 5.3e-6 A₀, doubled).
        assert!(r10 <= 1.5 * 10.0 * r1, "{r10} vs 10 × {r1}");
        assert!(r10 < 1e-5 * a0, "{:e}", r10 / a0);
        assert!(r1 < 1e-6 * a0, "{:e}", r1 / a0);
    }
}
