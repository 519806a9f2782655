//! The train on the track layer, partitioned at the primary suspension: the co-simulation
//! that a vehicle on the rigid track (`track_model = 1`) and a track carrying the wheelsets
//! ([`crate::track::wheelsets`]) compute, in the library.
//!
//! # The partition
//! * Each vehicle is the 7-DOF model on the rigid track ([`TrackModel::Rigid`]): its primary
//!   suspension ends on u_j, here the displacement z_w,j of wheelset j, extrapolated over each
//!   exchange step with its rate ż_w,j (held, the push would lack the primary dampers' c·ż_w:
//!   7.6 % on the wheel loads); it is stepped exactly ([`Discrete`]) and hands back the push on each wheelset,
//!   P_j = Q_j0 + (its primary suspension's compression force), Q_j0 its static wheel load
//!   (the wheelset's weight included).
//! * The track and the deck ([`TrackOnSpan`]) carry the wheelsets (mass m_w on the linear
//!   Hertz contact k_H), stepped together by Newmark's rule in ⌈H/`track_step`⌉ internal steps
//!   with the pushes of the vehicles held.
//! * Gauss–Seidel: over each exchange step H the vehicles go first (with the wheelsets'
//!   displacement at its start), then the track (with the vehicles' pushes at its end).
//!
//! The delayed coupling is the bogie on its primary suspension, not the wheelset on its
//! contact, so H can be a millisecond; [`super::tracked::monolithic_train_on_track`] is the
//! same physics solved as one system (model [`TrackModel::External`] = the rigid-track vehicle
//! plus the wheelsets on their contacts), the reference the tests compare with.

use super::coupled::{PassageSpec, Train, TrainPassage, MAX_COACHES};
use super::track_on_span::{TrackOnSpan, TrackOnSpanStepper};
use super::tracked::{TrackLayer, RUN_IN};
use super::{BridgeParams, N_LOADS};
use crate::linear::statespace::{Discrete, Signal, StateSpace};
use crate::linear::SecondOrder;
use crate::model::{CarbodyPoint, ElementKind, Model, TrackModel, G, N_INPUTS};
use crate::params::{ParamError, Params};
use crate::track::wheelsets::Wheelsets;
use nalgebra::{DMatrix, DVector};

/// The exchange of a partitioned passage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exchange {
    /// H — the exchange (communication) step, s; `spec.dt_out` must be a whole number of
    /// them.
    pub step: f64,
    /// The largest internal Newmark step of the track, s.
    pub track_step: f64,
}

fn invalid(name: &str, value: f64, reason: &str) -> ParamError {
    ParamError::Invalid {
        name: name.into(),
        value,
        reason: reason.into(),
    }
}

/// The passage of `train` over the span on `layer`, partitioned at the primary suspension
/// (module docs), sampled as [`super::tracked::monolithic_train_on_track`] samples it, from
/// the same static start [`RUN_IN`] before t = 0. `rail_z` is the rail under each wheelset,
/// `wheel_load` the contact force. The vehicles' carbody accelerations are those of the
/// exact step with the wheelsets' displacement held.
///
/// Errors: invalid parameters, an exchange step that does not divide `spec.dt_out`, or a
/// wheelset off the modelled track.
pub fn partitioned_train_on_track(
    vehicle: &Params,
    train: &Train,
    bridge: &BridgeParams,
    layer: &TrackLayer,
    spec: &PassageSpec,
    exchange: Exchange,
) -> Result<TrainPassage, ParamError> {
    if !(1..=MAX_COACHES).contains(&train.coaches) {
        return Err(invalid(
            "coaches",
            train.coaches as f64,
            "the number of coaches must be between 1 and 64",
        ));
    }
    let hx = exchange.step;
    let per_out = (spec.dt_out / hx).round();
    if !(hx > 0.0 && per_out >= 1.0 && (per_out * hx - spec.dt_out).abs() <= 1e-9 * spec.dt_out) {
        return Err(invalid(
            "exchange step",
            hx,
            "the output interval must be a whole number of exchange steps",
        ));
    }
    let per_out = per_out as usize;
    let n_sub = (hx / exchange.track_step * (1.0 - 1e-9)).ceil().max(1.0);
    let span = TrackOnSpan::new(bridge, &layer.track, layer.abutment, layer.on_deck)?;

    // The vehicle on the rigid track, stepped exactly over H with its outputs: the carbody's
    // three accelerations, then the primary suspensions' compression forces.
    let model = Model::build(vehicle, TrackModel::Rigid)?;
    let so = SecondOrder::assemble(&model);
    let ss = StateSpace::new(&so);
    let n = model.dof();
    let mut signals: Vec<Signal> = [
        CarbodyPoint::Centre,
        CarbodyPoint::Bogie1,
        CarbodyPoint::Bogie2,
    ]
    .iter()
    .map(|&p| Signal::Acceleration(model.carbody_row(p)))
    .collect();
    for j in 0..N_LOADS {
        let e = model
            .element(ElementKind::PrimaryVertical(j))
            .expect("every model has a primary suspension per wheelset");
        signals.push(Signal::compression_of(e, n));
    }
    let om = ss.outputs(&signals);
    let mut rows = DMatrix::zeros(signals.len(), 2 * n + 2 * N_INPUTS);
    rows.view_mut((0, 0), (signals.len(), 2 * n))
        .copy_from(&om.cx);
    rows.view_mut((0, 2 * n), (signals.len(), N_INPUTS))
        .copy_from(&om.du);
    rows.view_mut((0, 2 * n + N_INPUTS), (signals.len(), N_INPUTS))
        .copy_from(&om.ddu);
    let disc = Discrete::with_outputs(&ss, hx, &rows);
    let q0 = model.static_wheel_loads(G);
    let nc = train.coaches;
    let nl = N_LOADS * nc;

    // Positions along the span: wheelset j of coach c lags the first by c·d + s₀ − s_j.
    let s = vehicle.wheelset_positions();
    let lag: Vec<f64> = (0..nc)
        .flat_map(|c| (0..N_LOADS).map(move |j| c as f64 * train.coach_length + s[0] - s[j]))
        .collect();
    let positions = |t: f64, out: &mut [f64]| {
        for (o, l) in out.iter_mut().zip(&lag) {
            *o = spec.x_start + spec.speed * t - l;
        }
    };
    let eta_at = |xs: &[f64], out: &mut [f64]| {
        for (o, &x) in out.iter_mut().zip(xs) {
            *o = layer.profile.eta(layer.abutment + x);
        }
    };

    let n_out = (spec.t_end / spec.dt_out * (1.0 + 1e-12)).floor() as usize + 1;
    let n_pre = (RUN_IN / spec.speed / spec.dt_out).ceil() as i64;
    let t_first = -(n_pre as f64) * spec.dt_out;
    let mut xs = vec![0.0; nl];
    for t in [t_first, spec.t_end] {
        positions(t, &mut xs);
        let len = span.track().length();
        if let Some(&x) = xs
            .iter()
            .find(|&&x| !(layer.abutment + x > 0.0 && layer.abutment + x < len))
        {
            return Err(invalid(
                "track length",
                len,
                &format!("a wheelset is at {x:.2} m from the abutment at t = {t} s, off the modelled track"),
            ));
        }
    }

    // The static start: the track under the static wheel loads, the wheelsets on it, each
    // vehicle at rest on its wheelsets (q = K⁻¹K_u·u).
    positions(t_first, &mut xs);
    let mut push: Vec<f64> = (0..nl).map(|l| q0[l % N_LOADS]).collect();
    let mut eta = vec![0.0; nl];
    eta_at(&xs, &mut eta);
    let loads: Vec<(f64, f64)> = xs.iter().zip(&push).map(|(&x, &f)| (x, f)).collect();
    let mut track = TrackOnSpanStepper::new(&span, hx / n_sub, &loads)?;
    let rail: Vec<f64> = xs.iter().map(|&x| span.rail_z(&track.y, x)).collect();
    let mut wheels = Wheelsets::new(nl, vehicle.m_w, vehicle.k_H, span.dof())?;
    wheels.set_static(&rail, &eta, &push);
    let k_chol =
        so.k.clone()
            .cholesky()
            .ok_or_else(|| invalid("vehicle", 0.0, "the rigid-track stiffness is singular"))?;
    let mut states: Vec<DVector<f64>> = (0..nc)
        .map(|c| {
            let u: [f64; N_INPUTS] = std::array::from_fn(|j| wheels.z[N_LOADS * c + j]);
            let q = k_chol.solve(&(&so.ku * DVector::from_row_slice(&u)));
            ss.state_from_physical(q.as_slice(), &vec![0.0; n], &u)
        })
        .collect();
    let mut map = vec![0.0; 2 * n + signals.len()];
    let mut carbody = vec![[0.0; 3]; nc];

    let mut out = TrainPassage::with_capacity(n_out);
    let nb = span.bridge().n_modes();
    let n_en = span.bridge().en1991_modes();
    let mid = bridge.l / 2.0;
    let record = |t: f64,
                  track: &TrackOnSpanStepper,
                  wheels: &Wheelsets,
                  xs: &[f64],
                  eta: &[f64],
                  carbody: &[[f64; 3]],
                  out: &mut TrainPassage| {
        let b = span.bridge();
        let modal: Vec<f64> = span.deck(&track.y).iter().flat_map(|&q| [q, 0.0]).collect();
        let acc: Vec<f64> = span.deck(&track.a).iter().flat_map(|&a| [a, 0.0]).collect();
        out.time.push(t);
        out.z_midspan.push(b.displacement(&modal, mid));
        out.acc_midspan.push(b.displacement_up_to(&acc, mid, nb));
        out.acc_midspan_en
            .push(b.displacement_up_to(&acc, mid, n_en));
        out.theta
            .push([b.slope(&modal, 0.0), b.slope(&modal, bridge.l)]);
        out.carbody.push(carbody.to_vec());
        let rail: Vec<f64> = xs.iter().map(|&x| span.rail_z(&track.y, x)).collect();
        out.wheel_load.push(
            (0..xs.len())
                .map(|l| wheels.contact_force(l, rail[l], eta[l]))
                .collect(),
        );
        out.rail_z.push(rail);
    };
    if n_pre == 0 {
        record(0.0, &track, &wheels, &xs, &eta, &carbody, &mut out);
    }
    let hi = hx / n_sub;
    for k in (1 - n_pre)..n_out as i64 {
        for e in 0..per_out {
            let t0 = (k - 1) as f64 * spec.dt_out + e as f64 * hx;
            // The vehicles over [t0, t0 + H] on the wheelsets' displacement at t0.
            for (c, x) in states.iter_mut().enumerate() {
                let u: [f64; N_INPUTS] = std::array::from_fn(|j| wheels.z[N_LOADS * c + j]);
                let du: [f64; N_INPUTS] = std::array::from_fn(|j| wheels.zd[N_LOADS * c + j]);
                if !disc.map(x.as_slice(), &u, &du, &[0.0; N_INPUTS], &mut map) {
                    return Err(invalid("exchange step", hx, "the vehicle's step overflows"));
                }
                x.copy_from_slice(&map[..2 * n]);
                carbody[c] = [map[2 * n], map[2 * n + 1], map[2 * n + 2]];
                for j in 0..N_LOADS {
                    push[N_LOADS * c + j] = q0[j] + map[2 * n + 3 + j];
                }
            }
            // The track and the wheelsets over the same step with those pushes held.
            for i in 1..=n_sub as usize {
                let t1 = if i == n_sub as usize {
                    t0 + hx
                } else {
                    t0 + i as f64 * hi
                };
                positions(t1, &mut xs);
                eta_at(&xs, &mut eta);
                track.step_wheels(&span, &mut wheels, &xs, &push, &eta);
            }
        }
        if k >= 0 {
            let t = k as f64 * spec.dt_out;
            positions(t, &mut xs);
            eta_at(&xs, &mut eta);
            record(t, &track, &wheels, &xs, &eta, &carbody, &mut out);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::super::tracked::{monolithic_train_on_track, OnDeck, RailProfile};
    use super::*;
    use crate::track::TrackParams;

    /// Largest |a − b| over the records, and the largest |b|.
    fn worst(a: &[Vec<f64>], b: &[Vec<f64>]) -> (f64, f64) {
        let mut d: f64 = 0.0;
        let mut m: f64 = 0.0;
        for (ra, rb) in a.iter().zip(b) {
            for (x, y) in ra.iter().zip(rb) {
                d = d.max((x - y).abs());
                m = m.max(y.abs());
            }
        }
        (d, m)
    }

    /// One coach at 200 km/h over the default span on UIC60, partitioned at the primary
    /// suspension with a 1-ms and a 0.1-ms exchange (track step 10 µs) and a 1-ms one with a
    /// 50-µs track step, against the monolithic model (Newmark at 10 µs).
    #[test]
    #[ignore = "seconds in release: cargo test --release --lib partitioned -- --ignored"]
    fn the_partitioned_passage_is_the_monolithic_one() {
        let vehicle = Params::default();
        let bp = BridgeParams::default();
        let speed = 200.0 / 3.6;
        let spec = PassageSpec {
            speed,
            x_start: -12.0,
            t_end: 1.0,
            dt_out: 1e-3,
            substeps: 100,
        };
        let tp = TrackParams {
            elements_per_bay: 4,
            ..TrackParams::uic60_zhai().both_rails()
        };
        let layer = TrackLayer {
            profile: RailProfile::Smooth,
            on_deck: OnDeck::Ballast,
            ..TrackLayer::for_passage(tp, &vehicle, &bp, &Train::single(), &spec).unwrap()
        };
        let reference =
            monolithic_train_on_track(&vehicle, &Train::single(), &bp, &layer, &spec).unwrap();
        let q0 = Model::build(&vehicle, TrackModel::External)
            .unwrap()
            .static_wheel_loads(G);
        let mut rows = Vec::new();
        for (step, track_step) in [(1e-3, 1e-5), (1e-4, 1e-5), (1e-3, 5e-5)] {
            let ex = Exchange { step, track_step };
            let run =
                partitioned_train_on_track(&vehicle, &Train::single(), &bp, &layer, &spec, ex)
                    .unwrap();
            let dynamic: Vec<Vec<f64>> = reference
                .wheel_load
                .iter()
                .map(|r| r.iter().zip(&q0).map(|(f, q)| f - q).collect())
                .collect();
            let (dw, _) = worst(&run.wheel_load, &reference.wheel_load);
            let (_, peak) = worst(&dynamic, &dynamic);
            let cb = |p: &TrainPassage| -> Vec<Vec<f64>> {
                p.carbody.iter().map(|c| vec![c[0][0]]).collect()
            };
            let (dc, mc) = worst(&cb(&run), &cb(&reference));
            let dk = |p: &TrainPassage| -> Vec<Vec<f64>> {
                p.acc_midspan.iter().map(|&a| vec![a]).collect()
            };
            let (dd, md) = worst(&dk(&run), &dk(&reference));
            eprintln!(
                "H = {step:e}, track step {track_step:e}: wheel loads {:.3e} of the {:.1}-kN \
                 dynamic peak, carbody {:.3e} of {mc:.3e}, deck {:.3e} of {md:.3e}",
                dw / peak,
                peak / 1e3,
                dc / mc,
                dd / md
            );
            rows.push([dw / peak, dc / mc, dd / md]);
        }
        // Within 1 %, 0.1 % and 1 % at a 1-ms exchange; closer at 0.1 ms; a 50-µs track step
        // is what then dominates the wheel loads' error.
        let [ms, tenth, coarse] = [rows[0], rows[1], rows[2]];
        assert!(ms[0] < 0.01 && ms[1] < 1e-3 && ms[2] < 0.01, "{ms:?}");
        assert!((0..3).all(|m| tenth[m] < ms[m]), "{tenth:?} against {ms:?}");
        assert!(coarse[0] > 3.0 * ms[0], "{coarse:?} against {ms:?}");
    }
}
