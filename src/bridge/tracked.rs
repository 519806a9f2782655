//! The monolithic vehicle–track–bridge reference: the train on a ballasted track that runs
//! continuously over the approaches and the span, the ballast of the span resting on the deck.
//!
//! # The system
//! * Track ([`crate::track::Track`]): the rail as a finite element beam on Zhai's support
//!   chain under every sleeper (pad → sleeper → ballast → subgrade). Off the span the
//!   subgrade spring k_f, c_f ends on the ground; on the span (0 < x < L) the ballast rests on
//!   the deck ([`OnDeck::Ballast`], the default) or the subgrade spring ends on it
//!   ([`OnDeck::Subgrade`]); the deck's displacement there is u_i = Σ φₙ(x_i)·qₙ.
//! * Deck: the span's modes ([`super::Bridge`]) with modal mass m_n = μL/2, loaded only by
//!   the base forces under its sleepers: m_n(q̈ₙ + 2ζωₙq̇ₙ + ωₙ²qₙ) =
//!   Σ_i φₙ(x_i)·(k·(z_b,i − u_i) + c·(ż_b,i − u̇_i)), k, c the base spring (k_f, c_f, or the
//!   stiff one of [`OnDeck::Ballast`]).
//! * Vehicles: [`TrackModel::External`] (M q̈ + C q̇ + K q = K_u u, the linear Hertz contact
//!   k_H of each wheelset inside K and K_u), u_l = w(x_l(t)) the rail under wheelset l, and the
//!   rail loaded by F_l = Q_l0 − k_H·(z_w,l − u_l) through its shape functions, positive in
//!   compression, Q_l0 the static wheel load ([`Model::static_wheel_loads`]).
//!
//! Every coordinate is measured from the static equilibrium of the unloaded track and span;
//! t = 0 is the static equilibrium under the train at its starting place.
//!
//! # Integration
//! Newmark's average-acceleration rule on the whole second-order system (second order,
//! unconditionally stable, no numerical damping), at a step h = Δt_out/substeps. Only the
//! contact terms move with the loads, so each step solves
//!
//! (S₀ + P·D·Pᵀ)·y = r̃,  S₀ = K + (2/h)C + (4/h²)M of track and deck (fixed, factorised once),
//!
//! where P holds the rail's shape functions at the 4N_c wheelsets and D = K_H − K_H·E·K_H
//! (per coach, E = A_wᵀV⁻¹A_w, V the vehicle's own effective matrix, A_w its wheelset rows)
//! is each vehicle condensed onto its four contact points. The Woodbury identity reduces that
//! to one solve with S₀, one small (4N_c)² system (I + D·G)·s = D·Pᵀy₀ with G = PᵀS₀⁻¹P, and a
//! correction by the columns of S₀⁻¹ at the rail coordinates under the wheels (cached while a
//! wheel stays in an element). S₀ is banded for the track with the deck's N modes as a border,
//! solved through the N×N Schur complement of the deck.

use super::coupled::{PassageSpec, Train, TrainPassage, MAX_COACHES};
use super::track_on_span::{Bordered, BorderedLu, TrackOnSpan};
pub use super::track_on_span::{OnDeck, RIGID_BALLAST_FACTOR};
use super::{BridgeParams, N_LOADS};
use crate::linear::SecondOrder;
use crate::model::{CarbodyPoint, ElementKind, Model, TrackModel, G};
use crate::params::{ParamError, Params};
use crate::track::{Foundation, Track, TrackParams};
use nalgebra::{DMatrix, DVector};
use std::collections::HashMap;

/// Where the track lies: its constants and the place of the span on it.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackLayer {
    /// The track (rail, supports, length). Its supports must be discrete; its
    /// [`variations`](TrackParams::variations) are placed along the track (x from its first
    /// sleeper, the span from `abutment` to `abutment` + L), also on the span.
    pub track: TrackParams,
    /// x_A — position of the left abutment (the span's x = 0) along the track, m.
    pub abutment: f64,
    /// The rail's vertical irregularity under the wheels.
    pub profile: RailProfile,
    /// What the ballast of a sleeper on the span rests on.
    pub on_deck: OnDeck,
}

/// A vertical irregularity η(x) of the rail surface (m, upward; x along the track), felt by
/// every wheelset at its own position: the contact acts on z_w − (w + η).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RailProfile {
    /// η = 0.
    Smooth,
    /// A dipped joint at `at` (m): η = −α·(ℓ − |x − at|) within ℓ of it, 0 elsewhere, so the
    /// rail turns by the total dip angle 2α at the joint (Jenkins et al. 1974) and by α at
    /// both ends of the dip.
    DippedJoint {
        /// Position of the joint along the track, m.
        at: f64,
        /// 2α — total dip angle, rad.
        angle: f64,
        /// ℓ — length of each ramp, m.
        ramp: f64,
    },
}

impl RailProfile {
    /// η(x), m.
    pub fn eta(&self, x: f64) -> f64 {
        match *self {
            RailProfile::Smooth => 0.0,
            RailProfile::DippedJoint { at, angle, ramp } => {
                let d = (x - at).abs();
                if d < ramp {
                    -0.5 * angle * (ramp - d)
                } else {
                    0.0
                }
            }
        }
    }
}

/// The run-in before t = 0, m: the run starts this much earlier from the static equilibrium,
/// whose missing moving-load inertia rings for a few metres (the peer TTB-2D, started so,
/// shows it over its first 2 m), and t = 0 of the record is the passage's start.
pub const RUN_IN: f64 = 10.0;

/// Track laid beyond the first and the last wheelset's positions of a passage by
/// [`TrackLayer::for_passage`], m: its ends then reflect nothing measurable (docs/track.md).
pub const TRACK_MARGIN: f64 = 20.0;

impl TrackLayer {
    /// The track `track` laid for a passage: from [`TRACK_MARGIN`] behind the train's last
    /// wheelset at the start of the run-in ([`RUN_IN`]) to [`TRACK_MARGIN`] ahead of its first at `spec.t_end`, with a
    /// sleeper at midspan (so the sleepers lie symmetrically on the span). The track's
    /// `variations` are kept as given, in the x of the laid track: place them from the
    /// returned `abutment`.
    pub fn for_passage(
        track: TrackParams,
        vehicle: &Params,
        bridge: &BridgeParams,
        train: &Train,
        spec: &PassageSpec,
    ) -> Result<Self, ParamError> {
        let Foundation::Discrete(s) = &track.foundation else {
            return Err(ParamError::Invalid {
                name: "foundation".into(),
                value: 0.0,
                reason: "the track layer needs discrete supports".into(),
            });
        };
        let d = s.spacing;
        let (from, to) = passage_extent(vehicle, train, spec);
        // Whole bays from a sleeper at midspan: x_A + L/2 = k·d.
        let before = ((bridge.l / 2.0 - from) / d).ceil();
        let after = ((to - bridge.l / 2.0) / d).ceil();
        Ok(Self {
            track: TrackParams {
                length: (before + after) * d,
                ..track
            },
            abutment: before * d - bridge.l / 2.0,
            profile: RailProfile::Smooth,
            on_deck: OnDeck::Ballast,
        })
    }
}

impl TrackLayer {
    /// The track RailBridge lays with `track_layer` 1 or 2 ([`TrackOnSpan::laid`]) as the
    /// monolithic model's layer: its rail, supports and abutment, a smooth rail, the ballast
    /// on the deck. The reference of a co-simulation over that FMU runs on it.
    pub fn of_span(span: &TrackOnSpan) -> Self {
        Self {
            track: span.track().params().clone(),
            abutment: span.abutment(),
            profile: RailProfile::Smooth,
            on_deck: OnDeck::Ballast,
        }
    }

    /// RailBridge's `approach` for the passage `spec` of `train` (coaches of `vehicle`): the
    /// track beyond each abutment that covers what [`TrackLayer::for_passage`] lays on the
    /// longer side (RailBridge lays it symmetrically), m.
    pub fn approach_for_passage(
        vehicle: &Params,
        bridge: &BridgeParams,
        train: &Train,
        spec: &PassageSpec,
    ) -> f64 {
        let (from, to) = passage_extent(vehicle, train, spec);
        (-from).max(to - bridge.l).max(0.0)
    }
}

/// The stretch of track a passage covers, m along the span from the left abutment: from
/// [`TRACK_MARGIN`] behind the last wheelset at the start of the run-in to [`TRACK_MARGIN`]
/// ahead of the first at `spec.t_end`.
fn passage_extent(vehicle: &Params, train: &Train, spec: &PassageSpec) -> (f64, f64) {
    let lags = lags(vehicle, train);
    let rear = spec.x_start - RUN_IN - lags.iter().copied().fold(0.0, f64::max);
    let front = spec.x_start + spec.speed * spec.t_end;
    (rear - TRACK_MARGIN, front + TRACK_MARGIN)
}

/// Distance of load l = 4c + j (0-based) behind the leading wheelset of coach 1 of `train`,
/// m.
pub fn lags(vehicle: &Params, train: &Train) -> Vec<f64> {
    let s = vehicle.wheelset_positions();
    (0..train.coaches)
        .flat_map(|c| (0..N_LOADS).map(move |j| c as f64 * train.coach_length + s[0] - s[j]))
        .collect()
}

/// One vehicle's matrices, shared by every coach.
struct Vehicle {
    m: DMatrix<f64>,
    c: DMatrix<f64>,
    k: DMatrix<f64>,
    /// k_H of each wheelset, N/m.
    k_h: [f64; 4],
    /// a_j — the wheelset coordinate each contact acts on (a unit row in this model).
    a: [Vec<(usize, f64)>; 4],
    q0: [f64; 4],
    rows: [Vec<f64>; 3],
}

/// The vehicle condensed onto its contact points for one effective matrix V.
struct Condensed {
    chol: nalgebra::Cholesky<f64, nalgebra::Dyn>,
    /// H = V⁻¹A_w, n_v×4.
    h: DMatrix<f64>,
    /// D = K_H − K_H·A_wᵀV⁻¹A_w·K_H, 4×4.
    d: DMatrix<f64>,
}

impl Vehicle {
    fn condense(&self, v: DMatrix<f64>) -> Result<Condensed, ParamError> {
        let nv = v.nrows();
        let chol = v.cholesky().ok_or_else(|| ParamError::Invalid {
            name: "vehicle".into(),
            value: 0.0,
            reason: "the vehicle's effective matrix is not positive definite".into(),
        })?;
        let mut aw = DMatrix::zeros(nv, 4);
        for (j, a) in self.a.iter().enumerate() {
            for &(i, ai) in a {
                aw[(i, j)] = ai;
            }
        }
        let h = chol.solve(&aw);
        let e = aw.transpose() * &h;
        let kh = DMatrix::from_diagonal(&DVector::from_column_slice(&self.k_h));
        let d = &kh - &kh * e * &kh;
        Ok(Condensed { chol, h, d })
    }

    /// a_j·q.
    fn contact_coord(&self, j: usize, q: &[f64]) -> f64 {
        self.a[j].iter().map(|&(i, ai)| ai * q[i]).sum()
    }
}

/// The assembled system of one passage.
struct System {
    /// The track and the deck.
    span: TrackOnSpan,
    vehicle: Vehicle,
    coaches: usize,
    lag: Vec<f64>,
    /// Position along the track of the left abutment, m.
    abutment: f64,
    profile: RailProfile,
    x_start: f64,
    speed: f64,
}

impl System {
    fn new(
        vehicle: &Params,
        bp: &BridgeParams,
        layer: &TrackLayer,
        train: &Train,
        spec: &PassageSpec,
    ) -> Result<Self, ParamError> {
        if !(1..=MAX_COACHES).contains(&train.coaches) {
            return Err(ParamError::Invalid {
                name: "coaches".into(),
                value: train.coaches as f64,
                reason: "the number of coaches must be between 1 and 64".into(),
            });
        }
        let span = TrackOnSpan::new(bp, &layer.track, layer.abutment, layer.on_deck)?;
        let model = Model::build(vehicle, TrackModel::External)?;
        let so = SecondOrder::assemble(&model);
        let mut k_h = [0.0; 4];
        let mut a: [Vec<(usize, f64)>; 4] = Default::default();
        for j in 0..N_LOADS {
            let e = model
                .element(ElementKind::Contact(j))
                .expect("the external-track model has a contact per wheelset");
            if e.damping != 0.0 {
                return Err(ParamError::Invalid {
                    name: "contact damping".into(),
                    value: e.damping,
                    reason: "the track layer takes an undamped wheel-rail contact".into(),
                });
            }
            k_h[j] = e.stiffness;
            a[j] = e.on_coords.clone();
        }
        let veh = Vehicle {
            m: so.m,
            c: so.c,
            k: so.k,
            k_h,
            a,
            q0: model.static_wheel_loads(G),
            rows: [
                model.carbody_row(CarbodyPoint::Centre),
                model.carbody_row(CarbodyPoint::Bogie1),
                model.carbody_row(CarbodyPoint::Bogie2),
            ],
        };
        Ok(Self {
            span,
            vehicle: veh,
            coaches: train.coaches,
            lag: lags(vehicle, train),
            abutment: layer.abutment,
            profile: layer.profile,
            x_start: spec.x_start,
            speed: spec.speed,
        })
    }

    fn n_td(&self) -> usize {
        self.span.dof()
    }

    fn nv(&self) -> usize {
        self.vehicle.m.nrows()
    }

    /// Positions of the loads along the track at t, m.
    fn positions(&self, t: f64, out: &mut [f64]) {
        for (o, lag) in out.iter_mut().zip(&self.lag) {
            *o = self.abutment + self.x_start + self.speed * t - lag;
        }
    }
}

/// The rail's shape functions at each load: (coordinate, value), zeros left out.
fn shapes(track: &Track, x: &[f64]) -> Vec<Vec<(usize, f64)>> {
    x.iter()
        .map(|&xl| {
            track
                .rail_shape(xl)
                .into_iter()
                .filter(|&(_, n)| n != 0.0)
                .collect()
        })
        .collect()
}

/// Solves (S₀ + P·D·Pᵀ)·y = r for the track and deck, S₀ given by its factors, D block
/// diagonal (one 4×4 block per coach); `cols` caches the columns of S₀⁻¹ at rail coordinates.
fn solve_with_contacts(
    s0: &BorderedLu,
    n: usize,
    p: &[Vec<(usize, f64)>],
    d: &DMatrix<f64>,
    cols: &mut HashMap<usize, Vec<f64>>,
    y: &mut [f64],
) {
    let nl = p.len();
    for pl in p {
        for &(dof, _) in pl {
            cols.entry(dof).or_insert_with(|| {
                let mut e = vec![0.0; n];
                e[dof] = 1.0;
                s0.solve(&mut e);
                e
            });
        }
    }
    s0.solve(y);
    // G = PᵀS₀⁻¹P and Pᵀy₀.
    let mut g = DMatrix::zeros(nl, nl);
    let mut py = DVector::zeros(nl);
    for (l, pl) in p.iter().enumerate() {
        py[l] = pl.iter().map(|&(i, v)| v * y[i]).sum();
        for (m, pm) in p.iter().enumerate() {
            let mut s = 0.0;
            for &(e, ve) in pm {
                let col = &cols[&e];
                for &(i, vi) in pl {
                    s += vi * ve * col[i];
                }
            }
            g[(l, m)] = s;
        }
    }
    let lhs = DMatrix::identity(nl, nl) + d * &g;
    let s = lhs
        .lu()
        .solve(&(d * py))
        .expect("I + D·G is regular for a positive definite system");
    for (pl, sl) in p.iter().zip(s.iter()) {
        for &(e, ve) in pl {
            let f = sl * ve;
            for (yi, ci) in y.iter_mut().zip(&cols[&e]) {
                *yi -= f * ci;
            }
        }
    }
    // Keep only the columns of the coordinates in use once the cache outgrows them.
    if cols.len() > 8 * nl + 16 {
        cols.retain(|dof, _| p.iter().any(|pl| pl.iter().any(|&(i, _)| i == *dof)));
    }
}

/// r ← r − P·D·η: the irregularity's share of the condensed contact forces.
fn subtract_irregularity(p: &[Vec<(usize, f64)>], d: &DMatrix<f64>, eta: &[f64], r: &mut [f64]) {
    let de = d * DVector::from_column_slice(eta);
    for (pl, f) in p.iter().zip(de.iter()) {
        for &(i, v) in pl {
            r[i] -= f * v;
        }
    }
}

/// Block-diagonal D of `coaches` copies of the 4×4 `block`.
fn block_diagonal(block: &DMatrix<f64>, coaches: usize) -> DMatrix<f64> {
    let mut d = DMatrix::zeros(4 * coaches, 4 * coaches);
    for c in 0..coaches {
        d.view_mut((4 * c, 4 * c), (4, 4)).copy_from(block);
    }
    d
}

/// The passage of a train over the span on the track layer `layer` (module docs): the
/// outputs of [`super::coupled::monolithic_train`], `rail_z` the rail (not the deck) under
/// each wheelset. Newmark's rule at h = `spec.dt_out / spec.substeps`.
///
/// Errors: invalid vehicle, bridge, track or train parameters, a damped contact, or a
/// wheelset that leaves the modelled track ([`TrackLayer::for_passage`] lays one long
/// enough).
pub fn monolithic_train_on_track(
    vehicle: &Params,
    train: &Train,
    bridge: &BridgeParams,
    layer: &TrackLayer,
    spec: &PassageSpec,
) -> Result<TrainPassage, ParamError> {
    let sys = System::new(vehicle, bridge, layer, train, spec)?;
    let h = spec.h_ref();
    let (nt, ntd, nv, nc) = (sys.span.track.dof(), sys.n_td(), sys.nv(), sys.coaches);
    let nl = N_LOADS * nc;
    let n_out = (spec.t_end / spec.dt_out * (1.0 + 1e-12)).floor() as usize + 1;
    // The run starts RUN_IN earlier, in the static equilibrium, so that the loads' start
    // from rest has died out at t = 0.
    let n_pre = (RUN_IN / spec.speed / spec.dt_out).ceil() as i64;
    let t_first = -(n_pre as f64) * spec.dt_out;
    // Every wheelset stays on the modelled track.
    let mut xl = vec![0.0; nl];
    for t in [t_first, spec.t_end] {
        sys.positions(t, &mut xl);
        if let Some(&x) = xl
            .iter()
            .find(|&&x| !(x > 0.0 && x < sys.span.track.length()))
        {
            return Err(ParamError::Invalid {
                name: "track length".into(),
                value: sys.span.track.length(),
                reason: format!("a wheelset is at {x:.2} m at t = {t} s, off the modelled track"),
            });
        }
    }
    let veh = &sys.vehicle;
    let singular = |what: &str| ParamError::Invalid {
        name: "h".into(),
        value: h,
        reason: format!("the {what} matrix could not be factorised"),
    };

    // The static state at t = 0: K·X = F with the loads at their starting places.
    let mut x = vec![0.0; ntd];
    let mut q = vec![vec![0.0; nv]; nc];
    {
        let k_lu = &sys.span.k_lu;
        let stat = veh.condense(veh.k.clone())?;
        sys.positions(t_first, &mut xl);
        let p = shapes(&sys.span.track, &xl);
        for (l, pl) in p.iter().enumerate() {
            for &(i, v) in pl {
                x[i] -= veh.q0[l % N_LOADS] * v;
            }
        }
        let d = block_diagonal(&stat.d, nc);
        let eta: Vec<f64> = xl.iter().map(|&x| sys.profile.eta(x)).collect();
        subtract_irregularity(&p, &d, &eta, &mut x);
        let mut cols = HashMap::new();
        solve_with_contacts(k_lu, ntd, &p, &d, &mut cols, &mut x);
        for (c, qc) in q.iter_mut().enumerate() {
            // q = V⁻¹·A_w·K_H·(u + η) (r_v = 0).
            for j in 0..N_LOADS {
                let u: f64 =
                    p[4 * c + j].iter().map(|&(i, v)| v * x[i]).sum::<f64>() + eta[4 * c + j];
                for (i, qi) in qc.iter_mut().enumerate() {
                    *qi += stat.h[(i, j)] * veh.k_h[j] * u;
                }
            }
        }
    }
    let mut v = vec![0.0; ntd];
    let mut a = vec![0.0; ntd];
    let mut qd = vec![vec![0.0; nv]; nc];
    let mut qdd = vec![vec![0.0; nv]; nc];

    // The effective matrices of the step.
    let (c1, c2) = (4.0 / (h * h), 2.0 / h);
    let s0 = Bordered::combine(&[(1.0, &sys.span.k), (c2, &sys.span.c), (c1, &sys.span.m)])
        .factor()
        .ok_or_else(|| singular("effective"))?;
    let veff = &veh.k + &veh.c * c2 + &veh.m * c1;
    let dynv = veh.condense(veff)?;
    let d = block_diagonal(&dynv.d, nc);
    let mut cols: HashMap<usize, Vec<f64>> = HashMap::new();

    let mut out = TrainPassage::with_capacity(n_out);
    let mid = bridge.l / 2.0;
    let n_en = sys.span.bridge.en1991_modes();
    let nb = sys.span.bridge.n_modes();
    let mut modal = vec![0.0; 2 * nb];
    let mut modal_a = vec![0.0; nb];
    let (mut w1, mut w2, mut rhs) = (vec![0.0; ntd], vec![0.0; ntd], vec![0.0; ntd]);
    let mut record = |t: f64,
                      x: &[f64],
                      a: &[f64],
                      q: &[Vec<f64>],
                      qdd: &[Vec<f64>],
                      xl: &[f64],
                      out: &mut TrainPassage| {
        for n in 0..nb {
            modal[2 * n] = x[nt + n];
            modal_a[n] = a[nt + n];
        }
        let b = &sys.span.bridge;
        out.time.push(t);
        out.z_midspan.push(b.displacement(&modal, mid));
        // The modal accelerations sit in the q slots of an interleaved vector.
        let acc: Vec<f64> = modal_a.iter().flat_map(|&an| [an, 0.0]).collect();
        out.acc_midspan.push(b.displacement_up_to(&acc, mid, nb));
        out.acc_midspan_en
            .push(b.displacement_up_to(&acc, mid, n_en));
        out.theta
            .push([b.slope(&modal, 0.0), b.slope(&modal, bridge.l)]);
        let dot = |r: &[f64], v: &[f64]| -> f64 { r.iter().zip(v).map(|(r, v)| r * v).sum() };
        out.carbody.push(
            qdd.iter()
                .map(|ac| {
                    [
                        dot(&veh.rows[0], ac),
                        dot(&veh.rows[1], ac),
                        dot(&veh.rows[2], ac),
                    ]
                })
                .collect(),
        );
        let u: Vec<f64> = xl
            .iter()
            .map(|&x_l| sys.span.track.rail_z(&x[..nt], x_l))
            .collect();
        out.wheel_load.push(
            (0..nl)
                .map(|l| {
                    let (c, j) = (l / N_LOADS, l % N_LOADS);
                    let eta = sys.profile.eta(xl[l]);
                    veh.q0[j] - veh.k_h[j] * (veh.contact_coord(j, &q[c]) - u[l] - eta)
                })
                .collect(),
        );
        out.rail_z.push(u);
    };
    if n_pre == 0 {
        sys.positions(0.0, &mut xl);
        record(0.0, &x, &a, &q, &qdd, &xl, &mut out);
    }
    let mut rv = DVector::zeros(nv);
    for k in (1 - n_pre)..n_out as i64 {
        for i in 0..spec.substeps {
            let t1 = (k - 1) as f64 * spec.dt_out + (i + 1) as f64 * h;
            let t1 = if i + 1 == spec.substeps {
                k as f64 * spec.dt_out
            } else {
                t1
            };
            sys.positions(t1, &mut xl);
            let p = shapes(&sys.span.track, &xl);
            // r = F₁ + M(c1·x + 4/h·v + a) + C(c2·x + v) over track and deck.
            for i in 0..ntd {
                w1[i] = c1 * x[i] + 4.0 / h * v[i] + a[i];
                w2[i] = c2 * x[i] + v[i];
            }
            sys.span.m.mul(&w1, &mut rhs);
            sys.span.c.mul(&w2, &mut w1);
            for (r, c) in rhs.iter_mut().zip(&w1) {
                *r += c;
            }
            for (l, pl) in p.iter().enumerate() {
                for &(dof, nv_) in pl {
                    rhs[dof] -= veh.q0[l % N_LOADS] * nv_;
                }
            }
            // The vehicles' own right-hand sides; r̃ adds P·K_H·A_wᵀ·V⁻¹·r_v.
            let mut g = Vec::with_capacity(nc);
            for c in 0..nc {
                let w = DVector::from_iterator(
                    nv,
                    (0..nv).map(|i| c1 * q[c][i] + 4.0 / h * qd[c][i] + qdd[c][i]),
                );
                let wc = DVector::from_iterator(nv, (0..nv).map(|i| c2 * q[c][i] + qd[c][i]));
                rv.gemv(1.0, &veh.m, &w, 0.0);
                rv.gemv(1.0, &veh.c, &wc, 1.0);
                let gc = dynv.chol.solve(&rv);
                for j in 0..N_LOADS {
                    let e = veh.contact_coord(j, gc.as_slice());
                    for &(dof, nv_) in &p[4 * c + j] {
                        rhs[dof] += veh.k_h[j] * e * nv_;
                    }
                }
                g.push(gc);
            }
            let eta: Vec<f64> = xl.iter().map(|&x| sys.profile.eta(x)).collect();
            subtract_irregularity(&p, &d, &eta, &mut rhs);
            // The right-hand side becomes the new state in place.
            solve_with_contacts(&s0, ntd, &p, &d, &mut cols, &mut rhs);
            for i in 0..ntd {
                let dx = rhs[i] - x[i];
                let v1 = c2 * dx - v[i];
                a[i] = c1 * dx - 4.0 / h * v[i] - a[i];
                v[i] = v1;
                x[i] = rhs[i];
            }
            for c in 0..nc {
                let mut q1 = g[c].clone();
                for j in 0..N_LOADS {
                    let u: f64 =
                        p[4 * c + j].iter().map(|&(i, s)| s * x[i]).sum::<f64>() + eta[4 * c + j];
                    for ii in 0..nv {
                        q1[ii] += dynv.h[(ii, j)] * veh.k_h[j] * u;
                    }
                }
                for ii in 0..nv {
                    let dq = q1[ii] - q[c][ii];
                    let v1 = c2 * dq - qd[c][ii];
                    qdd[c][ii] = c1 * dq - 4.0 / h * qd[c][ii] - qdd[c][ii];
                    qd[c][ii] = v1;
                    q[c][ii] = q1[ii];
                }
            }
        }
        if k >= 0 {
            let t = k as f64 * spec.dt_out;
            sys.positions(t, &mut xl);
            record(t, &x, &a, &q, &qdd, &xl, &mut out);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::super::track_on_span::tests::stiff_track;
    use super::*;

    /// The span's static deflection at L/2 under a point load through a limp rail on stiff
    /// supports is the bare span's (the N-mode sum Σ φₙ(a)φₙ(L/2)·2P/(μLωₙ²)), also with the
    /// ballast masses coupled in shear (they shear relative to the deck under them, which they
    /// follow); a rail with bending stiffness, continuous over the abutments, stiffens the span.
    #[test]
    fn a_limp_rail_on_stiff_supports_hands_the_span_its_bare_static_deflection() {
        let (p, bp) = (Params::default(), BridgeParams::default());
        let spec = PassageSpec::new(&p, &bp, 10.0, 0.0);
        let bare = |a: f64| -> f64 {
            (1..=bp.n_modes)
                .map(|n| {
                    let s = |x: f64| (n as f64 * std::f64::consts::PI * x / bp.l).sin();
                    -2.0 / (bp.mu * bp.l) * s(a) * 1e5 / bp.omega(n).powi(2) * s(bp.l / 2.0)
                })
                .sum()
        };
        for (ei, k_shear, a, low, high) in [
            (1e3, 0.0, 12.5, -1e-4, 1e-4),
            (1e3, 0.0, 6.25, -1e-4, 1e-4),
            (1e3, 1e11, 6.25, -1e-4, 1e-4),
            (1e7, 0.0, 12.5, -0.06, -0.01),
        ] {
            let layer = TrackLayer {
                track: stiff_track(ei, k_shear),
                abutment: 17.5,
                profile: RailProfile::Smooth,
                on_deck: OnDeck::Subgrade,
            };
            let sys = System::new(&p, &bp, &layer, &Train::single(), &spec).unwrap();
            let mut x = vec![0.0; sys.n_td()];
            sys.span
                .track
                .add_loads(&[(layer.abutment + a, 1e5)], &mut x);
            sys.span.static_solve(&mut x);
            let nt = sys.span.track.dof();
            let z: f64 = (0..bp.n_modes)
                .map(|n| sys.span.bridge.shape(n + 1, bp.l / 2.0) * x[nt + n])
                .sum();
            let rel = z / bare(a) - 1.0;
            assert!(
                (low..=high).contains(&rel),
                "EI = {ei:e}, load at {a} m: {z:e} against {:e} ({rel:+e})",
                bare(a)
            );
        }
    }

    /// The deck coupling takes each sleeper's own support ([`Track::effective_support`]): with
    /// the subgrade of every sleeper halved (a soft spot over the whole track, the subgrade on
    /// the deck), a subgrade transition on the span (ballast on the deck) or a hanging sleeper
    /// under the load, the limp rail on stiff supports still hands the whole load to the span,
    /// whose midspan deflection is the bare span's (a base spring left to the ground would take
    /// a share of it).
    #[test]
    fn the_deck_coupling_takes_each_sleepers_own_support() {
        use crate::track::SupportVariation;
        let (p, bp) = (Params::default(), BridgeParams::default());
        let spec = PassageSpec::new(&p, &bp, 10.0, 0.0);
        let bare = |a: f64| -> f64 {
            (1..=bp.n_modes)
                .map(|n| {
                    let s = |x: f64| (n as f64 * std::f64::consts::PI * x / bp.l).sin();
                    -2.0 / (bp.mu * bp.l) * s(a) * 1e5 / bp.omega(n).powi(2) * s(bp.l / 2.0)
                })
                .sum()
        };
        let abutment = 17.5;
        let a = 12.5;
        for (variation, on_deck, tol) in [
            (
                SupportVariation::SoftSpot {
                    x: 0.0,
                    length: 60.0,
                    factor: 0.5,
                },
                OnDeck::Subgrade,
                1e-4,
            ),
            (
                SupportVariation::Transition {
                    x: abutment + 5.0,
                    length: 10.0,
                    factor: 0.5,
                },
                OnDeck::Subgrade,
                1e-4,
            ),
            (
                SupportVariation::Transition {
                    x: abutment + 5.0,
                    length: 10.0,
                    factor: 0.5,
                },
                OnDeck::Ballast,
                1e-4,
            ),
            // The load then goes to the sleepers 0.1 m either side.
            (
                SupportVariation::HangingSleeper { x: abutment + a },
                OnDeck::Ballast,
                1e-3,
            ),
        ] {
            let mut track = stiff_track(1e3, 0.0);
            track.variations = vec![variation];
            let layer = TrackLayer {
                track,
                abutment,
                profile: RailProfile::Smooth,
                on_deck,
            };
            let sys = System::new(&p, &bp, &layer, &Train::single(), &spec).unwrap();
            let mut x = vec![0.0; sys.n_td()];
            sys.span.track.add_loads(&[(abutment + a, 1e5)], &mut x);
            sys.span.static_solve(&mut x);
            let nt = sys.span.track.dof();
            let z: f64 = (0..bp.n_modes)
                .map(|n| sys.span.bridge.shape(n + 1, bp.l / 2.0) * x[nt + n])
                .sum();
            let rel = z / bare(a) - 1.0;
            println!(
                "{variation:?}, {on_deck:?}: midspan {z:.6e} m, bare span {:.6e} m ({rel:+.1e})",
                bare(a)
            );
            assert!(rel.abs() < tol, "{variation:?}, {on_deck:?}: {rel:+e}");
        }
    }

    #[test]
    fn the_dip_turns_the_rail_by_its_angle() {
        let dip = RailProfile::DippedJoint {
            at: 10.0,
            angle: 0.01,
            ramp: 2.0,
        };
        assert_eq!(dip.eta(7.0), 0.0);
        assert!((dip.eta(10.0) + 0.01).abs() < 1e-15);
        let slope = |x: f64| (dip.eta(x + 1e-6) - dip.eta(x - 1e-6)) / 2e-6;
        assert!((slope(10.5) - slope(9.5) - 0.01).abs() < 1e-9);
        assert_eq!(RailProfile::Smooth.eta(10.0), 0.0);
    }
}
