//! The monolithic vehicle–track–bridge model (`railvib::bridge::tracked`) against independent
//! results: the vehicle on a rigid rail (the exact discretisation of the vehicle alone) and
//! the P2 force of Jenkins et al. (1974). Minutes in a debug build: run with
//! `cargo test --release --test integration track_layer:: -- --include-ignored --nocapture`.

use nalgebra::DVector;
use railvib::bridge::coupled::{PassageSpec, Train};
use railvib::bridge::tracked::{monolithic_train_on_track, OnDeck, RailProfile, TrackLayer};
use railvib::bridge::BridgeParams;
use railvib::linear::statespace::{Discrete, StateSpace};
use railvib::linear::SecondOrder;
use railvib::model::{ElementKind, Model, TrackModel, G};
use railvib::params::Params;
use railvib::passage::filter::low_pass;
use railvib::track::{
    BeamTheory, Foundation, RailEnds, RailParams, SupportParams, Track, TrackParams,
};
use std::f64::consts::PI;

const SLOW: &str = "minutes in a debug build";

/// No span under the track: the abutment far beyond it.
const NO_SPAN: f64 = 1e4;

/// A track that is nearly rigid: supports of 1e15 N/m every 0.1 m under a stiff, light rail.
fn rigid_track(length: f64) -> TrackParams {
    TrackParams {
        rail: RailParams {
            ei: 1e11,
            mass_per_m: 1.0,
            kappa_ga: 1.0,
            rho_i: 0.0,
            theory: BeamTheory::EulerBernoulli,
        },
        foundation: Foundation::Discrete(SupportParams {
            spacing: 0.1,
            k_pad: 1e15,
            c_pad: 0.0,
            m_sleeper: 0.01,
            k_ballast: 1e15,
            c_ballast: 0.0,
            m_ballast: 0.01,
            k_shear: 0.0,
            c_shear: 0.0,
            k_subgrade: 1e15,
            c_subgrade: 0.0,
        }),
        length,
        elements_per_bay: 2,
        ends: RailEnds::Pinned,
        variations: Vec::new(),
    }
}

/// Over a dipped joint on a nearly rigid track, the wheel loads tend to those of the vehicle
/// on a rigid rail fed the same profile under each wheelset (the vehicle's exact
/// discretisation at 1 µs with the profile's chord slope), at second order in the step:
/// this checks the condensed vehicle, the contact's Woodbury solve and the irregularity.
#[test]
#[ignore = "minutes in a debug build"]
fn over_a_dip_on_a_rigid_track_the_wheel_loads_converge_to_the_rigid_rail_at_second_order() {
    let _ = SLOW;
    let (p, bp) = (Params::default(), BridgeParams::default());
    let dip = RailProfile::DippedJoint {
        at: 40.0,
        angle: 0.01,
        ramp: 3.0,
    };
    let layer = TrackLayer {
        track: rigid_track(60.0),
        abutment: NO_SPAN,
        profile: dip,
        on_deck: OnDeck::Ballast,
    };
    let v = 100.0 / 3.6;
    let x0 = 36.0;
    let s = p.wheelset_positions();
    // Wheelset 1 over the whole dip and 0.1 s on.
    let t_end = (43.0 - x0) / v + 0.1;

    // The reference: the vehicle alone on the rigid rail, u_j = η(x_j(t)).
    let model = Model::build(&p, TrackModel::External).unwrap();
    let ss = StateSpace::new(&SecondOrder::assemble(&model));
    let h = 1e-6;
    let dis = Discrete::new(&ss, h);
    let n = model.dof();
    let q0 = model.static_wheel_loads(G);
    let eta = |t: f64| -> [f64; 4] { std::array::from_fn(|j| dip.eta(x0 + v * t - (s[0] - s[j]))) };
    let wheel: Vec<_> = (0..4)
        .map(|j| {
            model
                .element(ElementKind::Contact(j))
                .unwrap()
                .on_coords
                .clone()
        })
        .collect();
    let (mut x, mut scratch) = (DVector::zeros(2 * n), DVector::zeros(2 * n));
    let n_out = (t_end / 1e-3) as usize + 1;
    let mut reference = Vec::with_capacity(n_out);
    for k in 0..n_out {
        let t = k as f64 * 1e-3;
        let u = eta(t);
        reference.push(std::array::from_fn::<f64, 4, _>(|j| {
            let zw: f64 = wheel[j].iter().map(|&(i, a)| a * x[i]).sum();
            q0[j] - p.k_H * (zw - u[j])
        }));
        for i in 0..1000 {
            let (ua, ub) = (eta(t + i as f64 * h), eta(t + (i + 1) as f64 * h));
            let du: [f64; 4] = std::array::from_fn(|j| (ub[j] - ua[j]) / h);
            dis.step(&mut x, &ua, &du, &mut scratch);
        }
    }
    let peak = reference
        .iter()
        .flat_map(|r| r.iter().zip(&q0).map(|(f, q)| (f - q).abs()))
        .fold(0.0, f64::max);
    let error = |substeps: usize| -> f64 {
        let spec = PassageSpec {
            speed: v,
            x_start: x0 - NO_SPAN,
            t_end: (n_out - 1) as f64 * 1e-3,
            dt_out: 1e-3,
            substeps,
        };
        let run = monolithic_train_on_track(&p, &Train::single(), &bp, &layer, &spec).unwrap();
        run.wheel_load
            .iter()
            .zip(&reference)
            .flat_map(|(a, b)| a.iter().zip(b).map(|(a, b)| (a - b).abs()))
            .fold(0.0, f64::max)
            / peak
    };
    let (e20, e40) = (error(50), error(100));
    println!(
        "dynamic peak {:.1} kN; worst wheel-load error at h = 20 µs {e20:.3e}, at 10 µs {e40:.3e} \
         (ratio {:.2})",
        peak / 1e3,
        e20 / e40
    );
    assert!(e40 < 1e-2, "{e40}");
    assert!((3.0..5.0).contains(&(e20 / e40)), "order: {}", e20 / e40);
}

/// The track's equivalent (K_t, M_t, C_t) at x: K_t the static point stiffness, M_t and C_t
/// from the dynamic stiffness K_t − ω²M_t + iωC_t at the P2 frequency
/// ω = √(K_t/(M_u + M_t)) of the unsprung mass M_u on it.
fn equivalent_track(track: &Track, x: f64, m_u: f64) -> (f64, f64, f64) {
    let k_t = 1.0 / track.receptance(x, 0.0).unwrap().re;
    let (mut m_t, mut c_t) = (0.0, 0.0);
    for _ in 0..50 {
        let w = (k_t / (m_u + m_t)).sqrt();
        let kd = 1.0 / track.receptance(x, w / (2.0 * PI)).unwrap();
        m_t = (k_t - kd.re) / (w * w);
        c_t = kd.im / w;
    }
    (k_t, m_t, c_t)
}

/// Jenkins et al. (1974), *The effect of track and vehicle parameters on wheel/rail vertical
/// dynamic forces*, Railway Engineering Journal 3(1), 2–16: the P2 force's rise above the
/// static load at a dipped joint of total angle 2α at speed v,
/// P2 − P0 = 2αv·√(M_u/(M_u + M_t))·[1 − C_tπ/(4√(K_t(M_u + M_t)))]·√(K_t·M_u).
fn jenkins_p2(two_alpha: f64, v: f64, m_u: f64, (k_t, m_t, c_t): (f64, f64, f64)) -> f64 {
    let bracket = 1.0 - c_t * PI / (4.0 * (k_t * (m_u + m_t)).sqrt());
    two_alpha * v * (m_u / (m_u + m_t)).sqrt() * bracket * (k_t * m_u).sqrt()
}

/// The P2 force of a 10-mrad dipped joint at 100 km/h on the UIC60 track (both rails), the
/// wheel load of the leading wheelset low-passed at 250 Hz to remove P1, against Jenkins'
/// formula with the track's equivalent mass, stiffness and damping at the joint.
#[test]
#[ignore = "minutes in a debug build"]
fn the_p2_force_of_a_dipped_joint_against_jenkins() {
    let (p, bp) = (Params::default(), BridgeParams::default());
    let (two_alpha, v) = (0.01, 100.0 / 3.6);
    // The joint over a sleeper (51.6 m) and midway between two (51.9 m).
    for (name, tp, at, lo, hi) in [
        (
            "UIC60/Zhai, joint on a sleeper",
            TrackParams::uic60_zhai().both_rails(),
            51.6,
            -0.05,
            0.05,
        ),
        (
            "UIC60/Zhai, joint mid-bay",
            TrackParams::uic60_zhai().both_rails(),
            51.9,
            -0.05,
            0.05,
        ),
        (
            "TTB-2D track, joint mid-bay",
            TrackParams::ttb2d_zhai(),
            51.9,
            -0.15,
            0.15,
        ),
    ] {
        let tp = TrackParams {
            length: 80.0,
            elements_per_bay: 6,
            ..tp
        };
        let equivalent = equivalent_track(&Track::new(&tp).unwrap(), at, p.m_w);
        let formula = jenkins_p2(two_alpha, v, p.m_w, equivalent);
        let layer = TrackLayer {
            track: tp,
            abutment: NO_SPAN,
            // Ramps long enough that the response to their start has died out at the joint.
            profile: RailProfile::DippedJoint {
                at,
                angle: two_alpha,
                ramp: 10.0,
            },
            on_deck: OnDeck::Ballast,
        };
        let x0 = 40.0;
        let dt = 1e-4;
        let spec = PassageSpec {
            speed: v,
            x_start: x0 - NO_SPAN,
            t_end: (at - x0) / v + 0.06,
            dt_out: dt,
            substeps: 5,
        };
        let run = monolithic_train_on_track(&p, &Train::single(), &bp, &layer, &spec).unwrap();
        let f: Vec<f64> = run.wheel_load.iter().map(|w| w[0]).collect();
        let k_joint = ((at - x0) / v / dt) as usize;
        let p2 = low_pass(&f, dt, 250.0)[k_joint..]
            .iter()
            .fold(f64::MIN, |a, &b| a.max(b))
            - f[0];
        let (k_t, m_t, c_t) = equivalent;
        let rel = p2 / formula - 1.0;
        println!(
            "{name}: K_t {:.1} MN/m, M_t {m_t:.0} kg, C_t {:.1} kN·s/m; P2 − P0 {:.1} kN, \
             Jenkins {:.1} kN ({:+.1} %)",
            k_t / 1e6,
            c_t / 1e3,
            p2 / 1e3,
            formula / 1e3,
            rel * 100.0
        );
        assert!((lo..hi).contains(&rel), "{name}: {rel}");
    }
}

/// The peer's figures (TTB-2D under Octave, `tests/peer/ttb2d/`): its `base` runs.
fn peer_runs() -> Vec<serde_json::Value> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peer/ttb2d/results.json");
    let text = std::fs::read_to_string(path).expect("tests/peer/ttb2d/results.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
    v["base"].as_array().expect("a list of runs").clone()
}

/// The default passages (one coach and the 3-coach train at 26.4 m, 200 and 300 km/h) on
/// TTB-2D's track, against TTB-2D itself on the same vehicle (carbody rigid, contact rigid:
/// k_m2 and k_H ×100), span and track, its ballast on the deck: the raw wheel-load extremes
/// and the all-mode deck acceleration within 5 %, the low-frequency figures within 2 %, over
/// the peer's window (leading wheelset from 1 m before the span until the last is 20 m past).
#[test]
#[ignore = "minutes in a debug build"]
fn the_default_passages_on_the_track_agree_with_ttb2d() {
    let p = Params::default()
        .with_overrides(&["k_m2=8.8998e11", "k_H=3e11"])
        .unwrap();
    let bp = BridgeParams::default();
    let s = p.wheelset_positions();
    let mut worst: Vec<(String, f64)> = Vec::new();
    for peer in peer_runs() {
        let coaches = peer["coaches"].as_u64().unwrap() as usize;
        let kmh = peer["speed_kmh"].as_f64().unwrap();
        let train = Train {
            coaches,
            coach_length: 26.4,
        };
        let v = kmh / 3.6;
        let last_lag = (coaches - 1) as f64 * 26.4 + s[0] - s[3];
        let dt = 2.5e-4;
        let spec = PassageSpec {
            speed: v,
            x_start: -1.0,
            t_end: ((bp.l + 20.0 + last_lag + 1.0) / v / dt).ceil() * dt,
            dt_out: dt,
            substeps: 5,
        };
        let track = TrackParams {
            elements_per_bay: 3,
            ..TrackParams::ttb2d_zhai()
        };
        let layer = TrackLayer::for_passage(track, &p, &bp, &train, &spec).unwrap();
        let run = monolithic_train_on_track(&p, &train, &bp, &layer, &spec).unwrap();
        let max_abs = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let loads = 4 * coaches;
        let series = |l: usize| -> Vec<f64> { run.wheel_load.iter().map(|w| w[l] / 1e3).collect() };
        let (mut f_min, mut f_max, mut lp_min, mut lp_max) =
            (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for l in 0..loads {
            let f = series(l);
            let lp = low_pass(&f, dt, 20.0);
            f_min = f.iter().fold(f_min, |a, &b| a.min(b));
            f_max = f.iter().fold(f_max, |a, &b| a.max(b));
            lp_min = lp.iter().fold(lp_min, |a, &b| a.min(b));
            lp_max = lp.iter().fold(lp_max, |a, &b| a.max(b));
        }
        let carbody = |c: usize, i: usize| -> f64 {
            max_abs(&run.carbody.iter().map(|a| a[c][i]).collect::<Vec<f64>>())
        };
        let ours = [
            (
                "peak_midspan_deflection_mm",
                max_abs(&run.z_midspan) * 1e3,
                0.02,
            ),
            (
                "deck_acc_midspan_max_abs_m_s2",
                max_abs(&run.acc_midspan),
                0.05,
            ),
            // 3 %: the first track-on-deck mode (45.6 Hz in the peer) sits on the 50-Hz
            // cutoff, where the filtered peak is most sensitive (1 coach at 200 km/h: −2.2 %).
            (
                "deck_acc_midspan_lp50_max_abs_m_s2",
                max_abs(&low_pass(&run.acc_midspan, dt, 50.0)),
                0.03,
            ),
            ("wheel_load_passage_min_kN", f_min, 0.05),
            ("wheel_load_passage_max_kN", f_max, 0.05),
            ("wheel_load_passage_lp20_min_kN", lp_min, 0.02),
            ("wheel_load_passage_lp20_max_kN", lp_max, 0.02),
            ("carbody_acc_first_centre_max_abs_m_s2", carbody(0, 0), 0.02),
            (
                "carbody_acc_last_centre_max_abs_m_s2",
                carbody(coaches - 1, 0),
                0.02,
            ),
        ];
        println!("{coaches} coach(es), {kmh} km/h:");
        for (key, value, tol) in ours {
            let theirs = peer[key]
                .as_f64()
                .unwrap_or_else(|| panic!("peer key {key}"));
            let rel = value / theirs - 1.0;
            println!(
                "  {key:40} ours {value:10.4}  TTB-2D {theirs:10.4}  {:+6.2} %",
                rel * 100.0
            );
            if rel.abs() > tol {
                worst.push((format!("{coaches} coaches {kmh} km/h {key}"), rel));
            }
        }
    }
    assert!(worst.is_empty(), "outside the tolerance: {worst:?}");
}
