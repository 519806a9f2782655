//! The frequency response against independent facts: geometric-filtering zeros, the
//! low-frequency limit, a closed-form bounce response, the published equations of motion,
//! the undamped symmetry between the bogies, and the elastic → rigid track limit.

#![allow(clippy::needless_range_loop)] // element-by-element matrix comparisons read best with indices

use num_complex::Complex64;
use railvib::linear::frf::{Excitation, Frf};
use railvib::linear::SecondOrder;
use railvib::model::{CarbodyPoint, Coord, Model, TrackModel};
use railvib::params::{preset, Params};
use std::f64::consts::PI;

fn model(p: &Params, t: TrackModel) -> Model {
    Model::build(p, t).unwrap()
}

/// seed001 with the secondary longitudinal link removed: bogie pitch then decouples from the
/// carbody and the carbody sees only the wheelsets' bounce (physics.md, geometric filtering).
fn decoupled() -> Params {
    preset("seed001")
        .unwrap()
        .with_overrides(&["k_xc=0", "c_xc=0"])
        .unwrap()
}

/// |H(f0)| relative to the largest |H| within ±10 % of f0.
fn depth(frf: &Frf, point: CarbodyPoint, f0: f64, exc: Excitation) -> f64 {
    let at = frf.carbody_acceleration(point, f0, exc).norm();
    let near = (0..=40)
        .map(|k| f0 * (0.9 + 0.005 * k as f64))
        .map(|f| frf.carbody_acceleration(point, f, exc).norm())
        .fold(0.0, f64::max);
    at / near
}

#[test]
fn centre_response_vanishes_at_geometric_filtering_frequencies() {
    let p = decoupled();
    for track in [TrackModel::Rigid, TrackModel::Elastic] {
        let frf = Frf::new(&model(&p, track));
        for v_kmh in [80.0, 200.0] {
            let v = v_kmh / 3.6;
            let exc = Excitation::Track { speed: v };
            // Bogie-wheelset filter (2n+1)V/(4a_b) and carbody-wheelbase filter (2n+1)V/(4a_c).
            let mut zeros: Vec<f64> = (0..3)
                .map(|n| (2 * n + 1) as f64 * v / (4.0 * p.a_b))
                .collect();
            zeros.extend((0..6).map(|n| (2 * n + 1) as f64 * v / (4.0 * p.a_c)));
            for f0 in zeros {
                let d = depth(&frf, CarbodyPoint::Centre, f0, exc);
                assert!(
                    d < 1e-9,
                    "{track:?} {v_kmh} km/h: centre |H({f0:.3} Hz)| / nearby max = {d:e}"
                );
            }
            // Above the bogies only the bogie-wheelset filter acts on both parts.
            for n in 0..2 {
                let f0 = (2 * n + 1) as f64 * v / (4.0 * p.a_b);
                for pt in [CarbodyPoint::Bogie1, CarbodyPoint::Bogie2] {
                    let d = depth(&frf, pt, f0, exc);
                    assert!(d < 1e-9, "{track:?} {pt:?} at {f0:.3} Hz: {d:e}");
                }
            }
        }
    }
}

#[test]
fn pitch_response_vanishes_at_antisymmetric_filter_frequencies() {
    // The antisymmetric excitation (η₁+η₂) − (η₃+η₄) ∝ cos(ωa_b/V)·sin(ωa_c/V) vanishes at
    // f = nV/(2a_c) (004 §5.1): carbody pitch is not excited there.
    let p = decoupled();
    let m = model(&p, TrackModel::Rigid);
    let frf = Frf::new(&m);
    let ip = m.index(Coord::CarbodyPitch).unwrap();
    let v = 160.0 / 3.6;
    let exc = Excitation::Track { speed: v };
    for n in 1..6 {
        let f0 = n as f64 * v / (2.0 * p.a_c);
        let at = frf.coordinate_acceleration(ip, f0, exc).norm();
        let near = frf.coordinate_acceleration(ip, 1.05 * f0, exc).norm();
        assert!(at < 1e-9 * near, "pitch at {f0:.3} Hz: {at:e} vs {near:e}");
    }
}

#[test]
fn low_frequency_limit_carbody_follows_the_track() {
    // In phase, at very low frequency, every point of the carbody moves with the track:
    // |H_acc| → ω² (per unit irregularity).
    for name in ["seed001", "seed003", "thesis"] {
        let p = preset(name).unwrap();
        for track in [
            TrackModel::Rigid,
            TrackModel::Elastic,
            TrackModel::ExtendedElastic,
        ] {
            let frf = Frf::new(&model(&p, track));
            let f = 0.01;
            let w2 = (2.0 * PI * f).powi(2);
            for pt in [
                CarbodyPoint::Centre,
                CarbodyPoint::Bogie1,
                CarbodyPoint::Bogie2,
            ] {
                let h = frf.carbody_acceleration(pt, f, Excitation::InPhase);
                assert!(
                    (h.norm() / w2 - 1.0).abs() < 1e-3,
                    "{name} {track:?} {pt:?}: {}",
                    h.norm() / w2
                );
                // −ω²: acceleration in antiphase with displacement.
                assert!((h / -w2 - 1.0).norm() < 2e-3);
            }
        }
    }
}

#[test]
fn bounce_matches_closed_form_of_the_thesis() {
    // 004 eq 14: with the bending mode made very stiff and no longitudinal link, the carbody
    // bounce is a two-stage oscillator excited by η⁺ = cos(ωa_b/V)·cos(ωa_c/V):
    // H = (ω_c²+iα_cω)(ω_b²+iα_bω) / [(ω_c²−ω²+iα_cω)(μω_c²+ω_b²−ω²+i(μα_c+α_b)ω) − μ(ω_c²+iα_cω)²]
    // with ω_c² = 2·2k_zc/m_c, α_c = 2·2c_zc/m_c, ω_b² = 2·2k_zb/m_b, α_b = 2·2c_zb/m_b, μ = m_c/(2m_b).
    let p = preset("thesis")
        .unwrap()
        .with_overrides(&["EI=1e16", "bending_modes=1"])
        .unwrap();
    let m = model(&p, TrackModel::Rigid);
    let frf = Frf::new(&m);
    let iz = m.index(Coord::CarbodyBounce).unwrap();
    let wc2 = 2.0 * p.k_zc / p.m_c;
    let ac = 2.0 * p.c_zc / p.m_c;
    let wb2 = 2.0 * p.k_zb / p.m_b;
    let ab = 2.0 * p.c_zb / p.m_b;
    let mu = p.m_c / (2.0 * p.m_b);
    for v_kmh in [50.0, 200.0] {
        let v = v_kmh / 3.6;
        for f in [0.3, 1.0, 1.2, 2.5, 5.0, 7.0, 12.0] {
            let w = 2.0 * PI * f;
            let i = Complex64::i();
            let num = (wc2 + i * ac * w) * (wb2 + i * ab * w);
            let den = (wc2 - w * w + i * ac * w)
                * (mu * wc2 + wb2 - w * w + i * (mu * ac + ab) * w)
                - mu * (wc2 + i * ac * w).powi(2);
            let hv = (w * p.a_b / v).cos() * (w * p.a_c / v).cos();
            let expected = num / den * hv;
            let q = frf.coordinates(f, Excitation::Track { speed: v }).unwrap();
            let got = q[iz];
            assert!(
                (got - expected).norm() <= 1e-6 * expected.norm().max(1e-12) + 1e-12,
                "{v_kmh} km/h, {f} Hz: {got} vs closed form {expected}"
            );
        }
    }
}

#[test]
fn matrices_equal_the_published_equations_of_001() {
    // 001 eqs 14–16 and 21–24 (with the erratum on 21–22), typed in as printed, with bogie 1
    // at x = l_c/2 + a_c: ε = Y(l_c1), λ = dY(l_c1)/dx.
    let p = preset("seed001").unwrap();
    let m = model(&p, TrackModel::Rigid);
    let s = SecondOrder::assemble(&m);
    let beam = m.beam_modes[0];
    let x1 = p.l_c / 2.0 + p.a_c;
    let (eps, lam) = (beam.shape(x1), beam.slope(x1));
    // q = [z_c, θ_c, T_c, z_b1, θ_b1, z_b2, θ_b2]; "2k" below is the seeds' total = our field.
    let (kzc, kxc, kzb) = (p.k_zc, p.k_xc, p.k_zb);
    let (ac, ab, hc, hb) = (p.a_c, p.a_b, p.h_c, p.h_b);
    #[rustfmt::skip]
    let k = [
        // eq 14
        [2.0 * kzc, 0.0, 2.0 * eps * kzc, -kzc, 0.0, -kzc, 0.0],
        // eq 15
        [0.0, kzc * ac * 2.0 * ac + kxc * hc * 2.0 * hc, 0.0, -kzc * ac, kxc * hc * hb, kzc * ac, kxc * hc * hb],
        // eq 16 (modal stiffness + coupling)
        [2.0 * eps * kzc, 0.0, p.k_m2 + kzc * eps * 2.0 * eps + kxc * hc * lam * 2.0 * hc * lam,
         -kzc * eps, kxc * hc * lam * hb, -kzc * eps, -kxc * hc * lam * hb],
        // eq 21 (erratum: 2k_zb[2z_b1 − (z_w1 + z_w2)])
        [-kzc, -kzc * ac, -kzc * eps, 2.0 * kzb + kzc, 0.0, 0.0, 0.0],
        // eq 23
        [0.0, kxc * hb * hc, kxc * hb * hc * lam, 0.0, kzb * ab * 2.0 * ab + kxc * hb * hb, 0.0, 0.0],
        // eq 22
        [-kzc, kzc * ac, -kzc * eps, 0.0, 0.0, 2.0 * kzb + kzc, 0.0],
        // eq 24
        [0.0, kxc * hb * hc, -kxc * hb * hc * lam, 0.0, 0.0, 0.0, kzb * ab * 2.0 * ab + kxc * hb * hb],
    ];
    for i in 0..7 {
        for j in 0..7 {
            let scale = s.k[(i, i)].abs().max(s.k[(j, j)].abs());
            assert!(
                (s.k[(i, j)] - k[i][j]).abs() <= 1e-9 * scale,
                "K[{i}][{j}] = {} but 001 gives {}",
                s.k[(i, j)],
                k[i][j]
            );
        }
    }
    // Inputs: primary forces on the bogies per η_j (eq 21–24 right-hand sides).
    #[rustfmt::skip]
    let ku = [
        [0.0; 4], [0.0; 4], [0.0; 4],
        [kzb, kzb, 0.0, 0.0],
        [kzb * ab, -kzb * ab, 0.0, 0.0],
        [0.0, 0.0, kzb, kzb],
        [0.0, 0.0, kzb * ab, -kzb * ab],
    ];
    for i in 0..7 {
        for j in 0..4 {
            assert!((s.ku[(i, j)] - ku[i][j]).abs() < 1e-6, "K_u[{i}][{j}]");
            // The dampers mirror the springs.
            assert!(
                (s.cu[(i, j)] - ku[i][j] * p.c_zb / p.k_zb).abs() < 1e-6,
                "C_u[{i}][{j}]"
            );
        }
    }
}

#[test]
fn undamped_response_is_symmetric_between_the_bogies() {
    // 001 Fig. 3: without damping |H| above bogie 1 equals |H| above bogie 2; damping breaks
    // the symmetry (Fig. 4).
    let p = preset("seed001").unwrap();
    for track in [TrackModel::Rigid, TrackModel::Elastic] {
        let m = model(&p, track);
        let undamped = Frf::with_system(&m, SecondOrder::assemble(&m).undamped());
        let damped = Frf::new(&m);
        let freqs: Vec<f64> = (1..400).map(|k| 0.137 * k as f64).collect();
        let mut max_asym_damped: f64 = 0.0;
        for v_kmh in [100.0, 200.0, 250.0] {
            let exc = Excitation::Track { speed: v_kmh / 3.6 };
            let u = undamped.carbody(&freqs, exc);
            for i in 0..freqs.len() {
                let (a, b) = (u.bogie1[i].norm(), u.bogie2[i].norm());
                assert!(
                    (a - b).abs() <= 1e-8 * a.max(b) + 1e-9,
                    "{track:?} {v_kmh} km/h {} Hz: {a} vs {b}",
                    freqs[i]
                );
            }
            let d = damped.carbody(&freqs, exc);
            for i in 0..freqs.len() {
                let (a, b) = (d.bogie1[i].norm(), d.bogie2[i].norm());
                max_asym_damped = max_asym_damped.max((a - b).abs() / a.max(b));
            }
        }
        assert!(
            max_asym_damped > 0.1,
            "damping should break the symmetry ({max_asym_damped})"
        );
    }
}

#[test]
fn elastic_track_tends_to_rigid_track_when_stiff() {
    let p = preset("seed001").unwrap();
    let rigid = Frf::new(&model(&p, TrackModel::Rigid));
    let stiff = p
        .clone()
        .with_overrides(&["k_H=3e13", "k_zr=1.4e12"])
        .unwrap();
    let elastic = Frf::new(&model(&stiff, TrackModel::Elastic));
    let nominal = Frf::new(&model(&p, TrackModel::Elastic));
    let exc = Excitation::Track { speed: 200.0 / 3.6 };
    let freqs: Vec<f64> = (1..=60).map(|k| 0.5 * k as f64).collect();
    let r = rigid.carbody(&freqs, exc);
    let e = elastic.carbody(&freqs, exc);
    let n = nominal.carbody(&freqs, exc);
    let mut nominal_diff: f64 = 0.0;
    for i in 0..freqs.len() {
        for (a, b, c) in [
            (r.centre[i], e.centre[i], n.centre[i]),
            (r.bogie1[i], e.bogie1[i], n.bogie1[i]),
        ] {
            assert!(
                (a - b).norm() <= 1e-3 * a.norm() + 1e-6,
                "{} Hz: rigid {a} vs stiff elastic {b}",
                freqs[i]
            );
            nominal_diff = nominal_diff.max((a - c).norm() / a.norm());
        }
    }
    // The nominal elastic track differs visibly (the test would pass trivially otherwise).
    assert!(nominal_diff > 0.01, "{nominal_diff}");
}

#[test]
fn external_track_on_a_fixed_rail_is_the_rigid_track_with_hertz_contact() {
    // track_model 5 with rail_z = 0 (what a very stiff bridge gives): the wheelsets ride the
    // Hertz contact on a fixed rail. With a stiff contact it is the 7-DOF rigid-track model;
    // with the nominal k_H (wheelset on contact ≈ 215 Hz) it differs little in the ride band.
    let p = preset("seed001").unwrap();
    let rigid = Frf::new(&model(&p, TrackModel::Rigid));
    let stiff = p.clone().with_overrides(&["k_H=3e13"]).unwrap();
    let external = Frf::new(&model(&stiff, TrackModel::External));
    let nominal = Frf::new(&model(&p, TrackModel::External));
    let exc = Excitation::Track { speed: 200.0 / 3.6 };
    let freqs: Vec<f64> = (1..=60).map(|k| 0.5 * k as f64).collect();
    let (r, e, n) = (
        rigid.carbody(&freqs, exc),
        external.carbody(&freqs, exc),
        nominal.carbody(&freqs, exc),
    );
    let mut nominal_diff: f64 = 0.0;
    for i in 0..freqs.len() {
        for (a, b, c) in [
            (r.centre[i], e.centre[i], n.centre[i]),
            (r.bogie1[i], e.bogie1[i], n.bogie1[i]),
            (r.bogie2[i], e.bogie2[i], n.bogie2[i]),
        ] {
            assert!(
                (a - b).norm() <= 1e-3 * a.norm() + 1e-6,
                "{} Hz: rigid {a} vs external, stiff contact {b}",
                freqs[i]
            );
            nominal_diff = nominal_diff.max((a - c).norm() / a.norm());
        }
    }
    // Up to 30 Hz the nominal contact changes the carbody response by a few per cent at most.
    println!("external track, nominal k_H, vs rigid track: max relative FRF difference {nominal_diff:.2e}");
    assert!(nominal_diff > 1e-4 && nominal_diff < 0.05, "{nominal_diff}");
}

#[test]
fn extended_model_reduces_to_the_7_dof_model() {
    // With the longitudinal elements removed (002's bogies and wheelsets then move freely
    // along the track and carry no vertical coupling), a rigid contact and massless wheelsets,
    // the 18-DOF model's carbody response equals the 7-DOF model's (both with T_2 and T_3).
    let p = preset("seed001")
        .unwrap()
        .with_overrides(&["bending_modes=2", "k_xc=0", "c_xc=0"])
        .unwrap();
    let reduced = p
        .clone()
        .with_overrides(&[
            "k_thc=0", "c_thc=0", "k_xb=0", "c_xb=0", "k_H=3e13", "m_w=1e-3",
        ])
        .unwrap();
    let seven = Frf::new(&model(&p, TrackModel::Rigid));
    let ext = Frf::new(&model(&reduced, TrackModel::ExtendedRigid));
    let exc = Excitation::Track { speed: 120.0 / 3.6 };
    for f in [0.7, 1.3, 3.0, 6.6, 8.1, 9.5, 15.0, 22.0] {
        for pt in [
            CarbodyPoint::Centre,
            CarbodyPoint::Bogie1,
            CarbodyPoint::Bogie2,
        ] {
            let a = seven.carbody_acceleration(pt, f, exc);
            let b = ext.carbody_acceleration(pt, f, exc);
            assert!(
                (a - b).norm() <= 1e-6 * a.norm() + 1e-9,
                "{f} Hz {pt:?}: 7-DOF {a} vs extended {b}"
            );
        }
    }
}
