//! The packaged `RailBridge.fmu`, loaded through `dlopen` by our importer, against closed
//! forms: a single moving constant force against Frýba's solution at mid-span, and the
//! span's eigenfrequencies against (nπ/L)²√(EI/μ).

mod common;

use common::bridge_fmu;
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
