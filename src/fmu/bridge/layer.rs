//! RailBridge's track layer (`track_layer` = 1, 2): the ballasted track on the deck and on
//! both approaches ([`crate::bridge::track_on_span`]) under the loads (with 2: the wheelsets on
//! it), held by an instance's simulation.
//!
//! # What a communication step computes
//!
//! `DoStep(t, h)` takes n = ⌈h/`h_max`⌉ equal Newmark steps (average acceleration: second
//! order, unconditionally stable) with each load at the position and force of its inputs'
//! Taylor polynomial at the end of each internal step (as RailTrack does; a position given
//! without a derivative moves on at the rate of its last two communication points,
//! `Layer::extrapolate`); the effective
//! matrix is factorised for the internal step and kept while the step size stays. The deck's
//! modal coordinates and rates are copied into the instance's modal state after each step, so
//! that `z_midspan`, `theta_*` and the locals `q[n]`, `qdot[n]` read them as without the layer.
//!
//! # Outputs
//!
//! `rail_z[j]` is the rail's displacement w(x_A + x_j) (0 off the modelled track), the deck
//! accelerations Σ φₙ(L/2)·q̈ₙ of the Newmark state (they do not depend on the loads at the
//! same instant: the loads reach the deck through the track's springs). Output derivatives:
//! `rail_z` as RailTrack's (N·q̇ + w′ẋ and its second derivative), `z_midspan` and `theta_*`
//! from the deck's modal rates and accelerations, the deck accelerations' from the first and
//! second differences of the modal accelerations over the last internal steps.
//!
//! At `ExitInitializationMode` the track and the deck start in static equilibrium under the
//! loads at the start time.
//!
//! # The wheelsets (`track_layer` = 2)
//!
//! Then each active load is a wheelset ([`Wheelsets`]) riding on the rail through the linear
//! Hertz contact, pushed from above by `force[j]` (held or Taylor-extrapolated as the loads
//! are), on the irregularity `eta[j]` held over the step; the internal steps solve the
//! wheelsets, the track and the deck together. `wheel_z`, `wheel_zdot` and `wheel_load` are
//! of the state at the end of the last step (no direct feedthrough); their output derivatives
//! are ż, z̈ (and z⃛ from the last two internal steps' z̈) and k_H·(d/dt w(x_j) − ż). At
//! `ExitInitializationMode` each wheelset rests on the rail at `eta[j]` + w(x_j), its preload
//! the `force[j]` then.

use super::settings::{Inputs, LayerSettings};
use crate::bridge::track_on_span::{TrackOnSpan, TrackOnSpanStepper};
use crate::bridge::BridgeParams;
use crate::fmu::track::instance::SLOPE_STEP;
use crate::track::wheelsets::Wheelsets;

/// The built track layer and its Newmark state. A communication step allocates nothing
/// unless its size changes (the effective matrix is factorised again then).
pub(super) struct Layer {
    pub(super) span: TrackOnSpan,
    /// The state [track | deck] and the factorisation for its step size.
    pub(super) stepper: TrackOnSpanStepper,
    h_max: f64,
    /// The loads of an internal step, (x along the span, F).
    loads: Vec<(f64, f64)>,
    /// The state before the last communication step (restored when it overflows): y, ẏ, ÿ
    /// and the two past modal accelerations.
    backup: [Vec<f64>; 5],
    /// The deck's modal accelerations one and two internal steps back.
    pub(super) acc_prev: [Vec<f64>; 2],
    /// A communication step above [`COUPLING_STEP`] has been logged.
    pub(super) warned: bool,
    /// The loads' positions as set for the last communication step and its size (0: none
    /// yet), for [`Layer::extrapolate`].
    x_prev: Vec<f64>,
    h_prev: f64,
    /// `track_layer` = 2: the wheelsets on the rail, their contact forces at the end of the
    /// last step, their accelerations one internal step back, and the state of the wheelsets
    /// before the last communication step.
    pub(super) wheels: Option<Box<WheelState>>,
}

/// The wheelsets of `track_layer` = 2 ([`Layer::wheels`]).
pub(super) struct WheelState {
    pub(super) set: Wheelsets,
    /// F_c,j at the end of the last step, N.
    pub(super) contact: Vec<f64>,
    /// z̈_j one internal step back.
    zdd_prev: Vec<f64>,
    /// z, ż, z̈, preload, contact, z̈ back, before the last communication step.
    backup: [Vec<f64>; 6],
    /// The irregularities of an internal step.
    eta: Vec<f64>,
    x: Vec<f64>,
    push: Vec<f64>,
}

/// The largest communication step at which a vehicle's contact on the rail couples stably, s
/// (docs/track.md: 50 µs diverges).
pub const COUPLING_STEP: f64 = 2e-5;

impl Layer {
    /// The track layer of `ls` on the span `bp`, at rest.
    pub(super) fn build(
        bp: &BridgeParams,
        ls: &LayerSettings,
        n_loads: usize,
    ) -> Result<Layer, String> {
        let span = TrackOnSpan::laid(bp, &ls.track, ls.approach).map_err(|e| e.to_string())?;
        let stepper = TrackOnSpanStepper::new(&span, ls.h_max, &[]).map_err(|e| e.to_string())?;
        let n = span.dof();
        let nb = span.bridge().n_modes();
        let wheels = match ls.wheels {
            Some((m_w, k_h)) => {
                let set = Wheelsets::new(n_loads, m_w, k_h, n).map_err(|e| e.to_string())?;
                let v = || vec![0.0; n_loads];
                Some(Box::new(WheelState {
                    set,
                    contact: v(),
                    zdd_prev: v(),
                    backup: [v(), v(), v(), v(), v(), v()],
                    eta: v(),
                    x: v(),
                    push: v(),
                }))
            }
            None => None,
        };
        Ok(Layer {
            x_prev: vec![0.0; n_loads],
            h_prev: 0.0,
            wheels,
            span,
            stepper,
            h_max: ls.h_max,
            loads: Vec::with_capacity(crate::bridge::MAX_LOADS),
            backup: [
                vec![0.0; n],
                vec![0.0; n],
                vec![0.0; n],
                vec![0.0; nb],
                vec![0.0; nb],
            ],
            acc_prev: [vec![0.0; nb], vec![0.0; nb]],
            warned: false,
        })
    }

    /// Number of numbers of the state in an FMU state: y, ẏ, ÿ, the two past modal
    /// accelerations, with the wheelsets their z, ż, z̈, preloads, contact forces and past
    /// z̈, the loads' positions as set for the last step and its size, and the internal step
    /// the past accelerations are apart: 3·dof + 2·n_modes (+ 6·n_loads) + n_loads + 2.
    pub(super) fn state_len(&self) -> usize {
        let nw = self.wheels.as_ref().map_or(0, |w| w.set.len());
        3 * self.span.dof() + 2 * self.span.bridge().n_modes() + 6 * nw + self.x_prev.len() + 2
    }

    /// The state's numbers, in [`Layer::state_len`]'s order.
    pub(super) fn state(&self) -> impl Iterator<Item = &f64> {
        let s = &self.stepper;
        let w = self.wheels.as_deref();
        let wheel = w.into_iter().flat_map(|w| {
            w.set
                .z
                .iter()
                .chain(&w.set.zd)
                .chain(&w.set.zdd)
                .chain(&w.set.preload)
                .chain(&w.contact)
                .chain(&w.zdd_prev)
        });
        s.y.iter()
            .chain(&s.v)
            .chain(&s.a)
            .chain(&self.acc_prev[0])
            .chain(&self.acc_prev[1])
            .chain(wheel)
            .chain(&self.x_prev)
            .chain(std::iter::once(&self.h_prev))
            .chain(std::iter::once(&s.h))
    }

    /// Sets the state from `values` ([`Layer::state_len`] of them); the step is refactorised
    /// if the state's internal step differs (an invalid one is refused, nothing changed).
    pub(super) fn set_state(&mut self, values: &[f64]) -> Result<(), String> {
        let (n, nb) = (self.span.dof(), self.span.bridge().n_modes());
        let h = values[values.len() - 1];
        if self.stepper.step_size().to_bits() != h.to_bits() {
            self.stepper = self
                .stepper
                .with_step(&self.span, h)
                .map_err(|e| format!("the FMU state's internal step: {e}"))?;
        }
        let s = &mut self.stepper;
        s.y.copy_from_slice(&values[..n]);
        s.v.copy_from_slice(&values[n..2 * n]);
        s.a.copy_from_slice(&values[2 * n..3 * n]);
        self.acc_prev[0].copy_from_slice(&values[3 * n..3 * n + nb]);
        self.acc_prev[1].copy_from_slice(&values[3 * n + nb..3 * n + 2 * nb]);
        let nl = self.x_prev.len();
        let tail = values.len() - 2 - nl;
        self.x_prev.copy_from_slice(&values[tail..tail + nl]);
        self.h_prev = values[tail + nl];
        if let Some(w) = self.wheels.as_deref_mut() {
            let mut rest = values[3 * n + 2 * nb..tail].chunks_exact(w.set.len());
            for v in [
                &mut w.set.z,
                &mut w.set.zd,
                &mut w.set.zdd,
                &mut w.set.preload,
                &mut w.contact,
                &mut w.zdd_prev,
            ] {
                v.copy_from_slice(rest.next().expect("state_len numbers"));
            }
        }
        if let Some(w) = self.wheels.as_deref_mut() {
            // The kept columns of S₀⁻¹ may be of another step.
            w.set.clear_columns();
        }
        Ok(())
    }

    /// Static equilibrium under the first `n_loads` loads of `io` (ẏ = ÿ = 0), the
    /// wheelsets (if any) resting on the rail at `eta`.
    pub(super) fn equilibrium(&mut self, io: &Inputs, eta: &[f64], n_loads: usize) {
        self.loads.clear();
        self.loads
            .extend((0..n_loads).map(|j| (io.x[j], io.force[j])));
        self.stepper.set_static(&self.span, &self.loads);
        for a in self.acc_prev.iter_mut() {
            a.fill(0.0);
        }
        self.h_prev = 0.0;
        if let Some(w) = self.wheels.as_deref_mut() {
            let rail: Vec<f64> = (0..n_loads)
                .map(|j| self.span.rail_z(&self.stepper.y, io.x[j]))
                .collect();
            w.set
                .set_static(&rail, &eta[..n_loads], &io.force[..n_loads]);
            w.contact.copy_from_slice(&io.force[..n_loads]);
            w.zdd_prev.fill(0.0);
        }
    }

    /// One communication step of length h under the loads of `io` (module docs). A state
    /// that is not finite afterwards is refused and the one before the step kept.
    pub(super) fn step(
        &mut self,
        io: &Inputs,
        eta: &[f64],
        n_loads: usize,
        t: f64,
        h: f64,
    ) -> Result<(), String> {
        // n equal internal steps of at most h_max (a relative 1e-9 of slack, so that h =
        // k·h_max computed in floating point takes k steps).
        let n = ((h / self.h_max) * (1.0 - 1e-9)).ceil().max(1.0);
        if n > 1e7 {
            return Err(format!(
                "communicationStepSize = {h} would take {n:.0} internal steps of h_max = {}: \
                 raise h_max or shorten the step",
                self.h_max
            ));
        }
        let hi = h / n;
        if self.stepper.step_size().to_bits() != hi.to_bits() {
            self.stepper = self
                .stepper
                .with_step(&self.span, hi)
                .map_err(|e| e.to_string())?;
            // The past accelerations' differences belong to the old step: start them again.
            let nt = self.span.track().dof();
            for p in self.acc_prev.iter_mut() {
                p.copy_from_slice(&self.stepper.a[nt..]);
            }
            if let Some(w) = self.wheels.as_deref_mut() {
                w.set.clear_columns();
                w.zdd_prev.copy_from_slice(&w.set.zdd);
            }
        }
        let s = &self.stepper;
        let now = [&s.y, &s.v, &s.a, &self.acc_prev[0], &self.acc_prev[1]];
        for (b, v) in self.backup.iter_mut().zip(now) {
            b.copy_from_slice(v);
        }
        if let Some(w) = self.wheels.as_deref_mut() {
            let now = [
                &w.set.z,
                &w.set.zd,
                &w.set.zdd,
                &w.set.preload,
                &w.contact,
                &w.zdd_prev,
            ];
            for (b, v) in w.backup.iter_mut().zip(now) {
                b.copy_from_slice(v);
            }
            w.eta.copy_from_slice(&eta[..n_loads]);
        }
        let nt = self.span.track().dof();
        for i in 1..=n as usize {
            let tau = if i == n as usize { h } else { hi * i as f64 };
            self.loads.clear();
            for j in 0..n_loads {
                let (x, f, _) = io.at(j, tau);
                self.loads.push((x, f));
            }
            self.acc_prev.swap(0, 1);
            self.acc_prev[0].copy_from_slice(&self.stepper.a[nt..]);
            if let Some(w) = self.wheels.as_deref_mut() {
                for (j, &(x, f)) in self.loads.iter().enumerate() {
                    (w.x[j], w.push[j]) = (x, f);
                }
                w.zdd_prev.copy_from_slice(&w.set.zdd);
                self.stepper
                    .step_wheels(&self.span, &mut w.set, &w.x, &w.push, &w.eta);
            } else {
                self.stepper.step(&self.span, &self.loads);
            }
        }
        if let Some(w) = self.wheels.as_deref_mut() {
            for j in 0..w.set.len() {
                let rail = self.span.rail_z(&self.stepper.y, w.x[j]);
                w.contact[j] = w.set.contact_force(j, rail, w.eta[j]);
            }
        }
        let wheels_finite = self.wheels.as_deref().map_or(true, |w| {
            w.contact.iter().chain(&w.set.zdd).all(|v| v.is_finite())
        });
        if !(wheels_finite
            && self
                .stepper
                .y
                .iter()
                .chain(&self.stepper.a)
                .all(|v| v.is_finite()))
        {
            if let Some(w) = self.wheels.as_deref_mut() {
                let WheelState {
                    set,
                    contact,
                    zdd_prev,
                    backup,
                    ..
                } = w;
                for (v, b) in [
                    &mut set.z,
                    &mut set.zd,
                    &mut set.zdd,
                    &mut set.preload,
                    contact,
                    zdd_prev,
                ]
                .into_iter()
                .zip(backup.iter())
                {
                    v.copy_from_slice(b);
                }
            }
            let s = &mut self.stepper;
            let [p0, p1] = &mut self.acc_prev;
            for (v, b) in [&mut s.y, &mut s.v, &mut s.a, p0, p1]
                .into_iter()
                .zip(&self.backup)
            {
                v.copy_from_slice(b);
            }
            return Err(format!(
                "the step from t = {t} with communicationStepSize = {h} overflows (the new \
                 state would not be finite): the inputs are too large; the state before the \
                 step is kept"
            ));
        }
        Ok(())
    }

    /// `wheel_z`, `wheel_zdot`, `wheel_load` of wheelset j (0 without the wheelsets).
    pub(super) fn wheel(&self, j: usize) -> [f64; 3] {
        match self.wheels.as_deref() {
            Some(w) if j < w.set.len() => [w.set.z[j], w.set.zd[j], w.contact[j]],
            _ => [0.0; 3],
        }
    }

    /// d^order/dt^order (1 or 2) of `wheel_z`, `wheel_zdot`, `wheel_load` of wheelset j at x
    /// moving at `v` with acceleration `acc` (`eta` held: k_H·(d/dt w − ż)).
    pub(super) fn wheel_rates(&self, j: usize, x: f64, v: f64, acc: f64, order: i32) -> [f64; 3] {
        let Some(w) = self.wheels.as_deref().filter(|w| j < w.set.len()) else {
            return [0.0; 3];
        };
        let (zd, zdd) = (w.set.zd[j], w.set.zdd[j]);
        let zddd = (zdd - w.zdd_prev[j]) / self.stepper.step_size();
        let k = w.set.contact_stiffness();
        let rail = self.rail_z_rate(x, v, acc, order);
        if order == 1 {
            [zd, zdd, k * (rail - zd)]
        } else {
            [zdd, zddd, k * (rail - zdd)]
        }
    }

    /// A load whose position comes without a derivative moves on over the step at the rate of
    /// its last two communication points (held on the first step): held positions would make
    /// the wheels jump along the rail by V·h each step (5.5 cm at 200 km/h and 1 ms).
    pub(super) fn extrapolate(&self, io: &mut Inputs, n_loads: usize) {
        if self.h_prev > 0.0 {
            for j in 0..n_loads.min(self.x_prev.len()) {
                if io.x_der[j] == 0.0 && io.x_der2[j] == 0.0 {
                    io.x_der[j] = (io.x[j] - self.x_prev[j]) / self.h_prev;
                }
            }
        }
    }

    /// After a step of size h: the positions as set for it.
    pub(super) fn remember(&mut self, x: &[f64], h: f64) {
        let n = self.x_prev.len();
        self.x_prev.copy_from_slice(&x[..n]);
        self.h_prev = h;
    }

    /// Copies the deck's modal coordinates and rates into the interleaved `q`.
    pub(super) fn sync(&self, q: &mut [f64]) {
        let s = &self.stepper;
        let (y, v) = (self.span.deck(&s.y), self.span.deck(&s.v));
        for (n, (y, v)) in y.iter().zip(v).enumerate() {
            q[2 * n] = *y;
            q[2 * n + 1] = *v;
        }
    }

    /// The rail's displacement at x (along the span) of the coordinates `y`.
    fn w(&self, y: &[f64], x: f64) -> f64 {
        self.span.rail_z(y, x)
    }

    /// The rail's displacement under a load at x, m.
    pub(super) fn rail_z(&self, x: f64) -> f64 {
        self.w(&self.stepper.y, x)
    }

    /// Σ φₙ(x)·cₙ over the modes up to `n_max` of the modal values `c`.
    fn deck_sum(&self, c: &[f64], x: f64, n_max: usize) -> f64 {
        let b = self.span.bridge();
        c.iter()
            .take(n_max)
            .enumerate()
            .map(|(n, c)| b.shape(n + 1, x) * c)
            .sum()
    }

    /// The deck's acceleration at x over the modes up to `n_max`, m/s².
    pub(super) fn deck_acc(&self, x: f64, n_max: usize) -> f64 {
        self.deck_sum(self.span.deck(&self.stepper.a), x, n_max)
    }

    /// d^order/dt^order (1 or 2) of the rail displacement under a load at x moving at speed
    /// `v` with acceleration `acc`.
    pub(super) fn rail_z_rate(&self, x: f64, v: f64, acc: f64, order: i32) -> f64 {
        let s = &self.stepper;
        let d = SLOPE_STEP;
        let slope = |y: &[f64]| (self.w(y, x + d) - self.w(y, x - d)) / (2.0 * d);
        if order == 1 {
            self.w(&s.v, x) + slope(&s.y) * v
        } else {
            let curv =
                (self.w(&s.y, x + d) - 2.0 * self.w(&s.y, x) + self.w(&s.y, x - d)) / (d * d);
            self.w(&s.a, x) + 2.0 * slope(&s.v) * v + curv * v * v + slope(&s.y) * acc
        }
    }

    /// The deck's modal rates of order k (0 displacement, 1 velocity, 2 acceleration, 3 and 4
    /// the first and second differences of the acceleration over the last internal steps),
    /// interleaved in the q slots as [`crate::bridge::Bridge::displacement`] reads them.
    pub(super) fn deck_rates(&self, k: usize) -> Vec<f64> {
        let s = &self.stepper;
        let h = s.step_size();
        let a = self.span.deck(&s.a);
        let values: Vec<f64> = match k {
            0 => self.span.deck(&s.y).to_vec(),
            1 => self.span.deck(&s.v).to_vec(),
            2 => a.to_vec(),
            3 => a
                .iter()
                .zip(&self.acc_prev[0])
                .map(|(a, p)| (a - p) / h)
                .collect(),
            _ => a
                .iter()
                .zip(&self.acc_prev[0])
                .zip(&self.acc_prev[1])
                .map(|((a, p), pp)| (a - 2.0 * p + pp) / (h * h))
                .collect(),
        };
        values.iter().flat_map(|&c| [c, 0.0]).collect()
    }
}

/// One known of [`Layer::partials`]: the direction of a load's force and position.
#[derive(Debug, Clone, Copy)]
pub(super) struct LoadDirection {
    /// The load.
    pub(super) j: usize,
    /// dF_j, N.
    pub(super) force: f64,
    /// dx_j, m.
    pub(super) x: f64,
}

/// The partials of the outputs along a direction of the loads (`GetDirectionalDerivative`).
pub(super) struct Partials {
    /// The change of the state [track | deck] (0 at a communication point).
    dy: Vec<f64>,
    /// dx_j of each load.
    dx: Vec<f64>,
}

impl Layer {
    /// The partials along `dirs` of the loads (`force`, `x`): at a communication point
    /// (`initial` false) only the rail under a moved load changes, by its slope; in
    /// Initialization Mode the static state moves too, K·dy = df, with
    /// df = −Σ (dF_j·N(x_j) + F_j·N′(x_j)·dx_j) (N′ by central differences over
    /// ±[`SLOPE_STEP`]).
    pub(super) fn partials(
        &self,
        force: &[f64],
        x: &[f64],
        dirs: &[LoadDirection],
        initial: bool,
    ) -> Partials {
        let mut dx = vec![0.0; force.len()];
        let mut dy = vec![0.0; self.span.dof()];
        for d in dirs {
            dx[d.j] += d.x;
            if initial {
                let e = SLOPE_STEP;
                self.span.add_loads(&[(x[d.j], d.force)], &mut dy);
                let f = force[d.j] * d.x / (2.0 * e);
                self.span
                    .add_loads(&[(x[d.j] + e, f), (x[d.j] - e, -f)], &mut dy);
            }
        }
        if initial {
            self.span.static_solve(&mut dy);
        }
        Partials { dy, dx }
    }

    /// d rail_z[j] along the partials' direction.
    pub(super) fn d_rail_z(&self, p: &Partials, j: usize, x: f64) -> f64 {
        let e = SLOPE_STEP;
        let slope = (self.rail_z(x + e) - self.rail_z(x - e)) / (2.0 * e);
        self.w(&p.dy, x) + slope * p.dx[j]
    }

    /// The deck's modal changes along the partials' direction, interleaved as
    /// [`Layer::deck_rates`].
    pub(super) fn d_deck(&self, p: &Partials) -> Vec<f64> {
        self.span
            .deck(&p.dy)
            .iter()
            .flat_map(|&c| [c, 0.0])
            .collect()
    }
}
