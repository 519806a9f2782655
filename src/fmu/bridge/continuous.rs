//! RailBridge's continuous-time face, for Model Exchange: the modal states and their
//! derivatives q̈ₙ = pₙ − 2ζωₙq̇ₙ − ωₙ²qₙ, pₙ the modal force of the loads `force[j]` at
//! `x_load[j]` now — the same modes the Co-Simulation step integrates exactly.
//!
//! # States
//!
//! x = [q₁ … q_M, q̇₁ … q̇_M] for M = [`MAX_MODES`] modes ([`super::variables::N_STATES`]); the modes above
//! `n_modes` stay 0. A load entering or leaving the span needs no event: the mode shapes
//! sin(nπx/L) vanish at both supports, so the modal force, and the right-hand side, are
//! continuous in time (only its time derivative jumps at the crossing, which a
//! variable-step integrator handles by itself).
//!
//! # Outputs
//!
//! `rail_z[j]` = z(`x_load[j]`) and `acc_midspan` (`acc_midspan_en`: its modes up to
//! max(30 Hz, 1.5 f₁, f₃)) with the modal force of the loads now: both
//! depend directly on the inputs (`x_load`, and `force` for the acceleration), declared in
//! `<Outputs>`; `rail_z` does not depend on `force`, so the vehicle–bridge loop
//! (`wheel_load` → `force`, `rail_z` → the vehicle's `rail_z` → its `wheel_load`) has no
//! algebraic loop. Only the loads 1 … `n_loads` act; `rail_z[j]` of j > `n_loads` reads 0.
//! `<ModelStructure>` declares the dependencies of all 64 loads (a parameter cannot change
//! it), the inactive ones included.

use super::instance::Instance;
use super::layer::LoadDirection;
use super::variables::{
    variables, VarKind, NOMINAL_Q, NOMINAL_QDOT, N_STATES, OUT_ACC_MIDSPAN, OUT_ACC_MIDSPAN_EN,
    OUT_RAIL_Z, OUT_THETA, OUT_WHEEL_LOAD, OUT_WHEEL_Z, OUT_WHEEL_ZDOT, OUT_Z_MIDSPAN, VR_DER_QDOT,
    VR_ETA, VR_FORCE, VR_Q, VR_QDOT, VR_X_LOAD,
};
use crate::bridge::{MAX_LOADS, MAX_MODES};
use crate::fmu::base::Status;
use crate::fmu::base::{fail, Call, Failure, Interface, Mode, Res};
use crate::fmu::description::{DepKind, Structure};
use crate::fmu::faces::ContinuousTime;
use std::collections::BTreeMap;

impl Instance {
    /// Model Exchange: the modal force of the loads now and the outputs at the current states
    /// and inputs. Fails (for `f`, logged) if they are not finite (states or loads near the
    /// largest double).
    pub(super) fn refresh_outputs(&mut self, f: Call) -> Result<(), Failure> {
        if let Some(sim) = self.sim.as_mut() {
            let nl = sim.n_loads;
            sim.bridge
                .modal_force(&self.io.x[..nl], &self.io.force[..nl], &mut sim.p_now);
            let mid = 0.5 * sim.bridge.params().l;
            for j in 0..nl {
                self.outputs[OUT_RAIL_Z + j] = sim.bridge.displacement(&sim.q, self.io.x[j]);
            }
            self.outputs[OUT_Z_MIDSPAN] = sim.bridge.displacement(&sim.q, mid);
            self.outputs[OUT_ACC_MIDSPAN] = sim.bridge.acceleration(&sim.q, &sim.p_now, mid);
            let n_en = sim.bridge.en1991_modes();
            self.outputs[OUT_ACC_MIDSPAN_EN] =
                sim.bridge.acceleration_up_to(&sim.q, &sim.p_now, mid, n_en);
            self.outputs[OUT_THETA] = sim.bridge.slope(&sim.q, 0.0);
            self.outputs[OUT_THETA + 1] = sim.bridge.slope(&sim.q, 2.0 * mid);
        }
        if !self.outputs.iter().all(|v| v.is_finite()) {
            return Err(fail!(
                self.core,
                "{}: the outputs overflow (the states or loads are too large)",
                f.name()
            ));
        }
        self.stale = false;
        Ok(())
    }

    /// q (`k` = 0) or q̇ (1) of mode m + 1 (0 above `n_modes` or without a span).
    pub(super) fn modal(&self, m: usize, k: usize) -> f64 {
        self.sim
            .as_ref()
            .and_then(|sim| sim.q.get(2 * m + k).copied())
            .unwrap_or(0.0)
    }

    /// q̈ of mode m + 1 under the loads now (with the track layer: of its state).
    pub(super) fn modal_acc(&mut self, m: usize) -> f64 {
        let Some(sim) = self.sim.as_mut() else {
            return 0.0;
        };
        if m >= sim.bridge.n_modes() {
            return 0.0;
        }
        if let Some(layer) = sim.layer.as_deref() {
            return layer.span.deck(&layer.stepper.a)[m];
        }
        let nl = sim.n_loads;
        sim.bridge
            .modal_force(&self.io.x[..nl], &self.io.force[..nl], &mut sim.p_now);
        sim.bridge.modal_acceleration(&sim.q, &sim.p_now, m + 1)
    }
}

impl ContinuousTime for Instance {
    fn n_states(&self) -> usize {
        N_STATES
    }

    fn n_event_indicators(&self) -> usize {
        0
    }

    fn time_changed(&mut self) {
        // Nothing depends on the time itself (the loads' positions are inputs).
    }

    fn nominals(&self, x: &mut [f64]) {
        for (i, v) in x.iter_mut().enumerate() {
            *v = if i < MAX_MODES {
                NOMINAL_Q
            } else {
                NOMINAL_QDOT
            };
        }
    }

    fn event_indicators(&mut self, _z: &mut [f64]) -> Res {
        Ok(Status::Ok)
    }

    fn update_discrete_states(&mut self) -> Res {
        Ok(Status::Ok)
    }

    /// `GetContinuousStates` (in initialisation mode: the static equilibrium).
    fn states(&mut self, x: &mut [f64]) -> Res {
        if self.core.state == Mode::InitializationMode {
            self.initial_state(Call::GetContinuousStates)?;
        }
        x.fill(0.0);
        let Some(sim) = self.sim.as_ref() else {
            return Err(self.core.no_model(Call::GetContinuousStates));
        };
        for m in 0..sim.bridge.n_modes() {
            x[m] = sim.q[2 * m];
            x[MAX_MODES + m] = sim.q[2 * m + 1];
        }
        Ok(Status::Ok)
    }

    /// `SetContinuousStates`: the modes up to `n_modes` are taken, the others ignored.
    fn set_states(&mut self, x: &[f64]) -> Res {
        let Some(sim) = self.sim.as_mut() else {
            return Err(self.core.no_model(Call::SetContinuousStates));
        };
        for m in 0..sim.bridge.n_modes() {
            sim.q[2 * m] = x[m];
            sim.q[2 * m + 1] = x[MAX_MODES + m];
        }
        self.stale = true;
        Ok(Status::Ok)
    }

    /// `GetDerivatives` (no allocation).
    fn derivatives(&mut self, dx: &mut [f64]) -> Res {
        if self.core.state == Mode::InitializationMode {
            // FMI 3.0 allows the derivatives in Initialization Mode: those of the initial state.
            self.initial_state(Call::GetDerivatives)?;
        }
        let Some(sim) = self.sim.as_mut() else {
            return Err(self.core.no_model(Call::GetDerivatives));
        };
        let nl = sim.n_loads;
        sim.bridge
            .modal_force(&self.io.x[..nl], &self.io.force[..nl], &mut sim.p_now);
        dx.fill(0.0);
        for m in 0..sim.bridge.n_modes() {
            dx[m] = sim.q[2 * m + 1];
            dx[MAX_MODES + m] = sim.bridge.modal_acceleration(&sim.q, &sim.p_now, m + 1);
        }
        Ok(Status::Ok)
    }
}

/// A known of the bridge's Jacobians.
#[derive(Clone, Copy)]
enum Known {
    Q(usize),
    Qdot(usize),
    Force(usize),
    X(usize),
    Eta(usize),
}

impl Instance {
    /// `GetDirectionalDerivative`: exact (with the track layer: the layer's partials, the
    /// rail's slope by central differences). Model Exchange after initialisation: the
    /// Jacobians of the derivatives and outputs with respect to the states and inputs at the
    /// current point (linear in the states; through the mode shapes at the loads' positions in
    /// `x_load` and `force`). Initialisation mode: ∂y₀/∂u₀ of the static equilibrium
    /// q = p/ω². Co-Simulation after initialisation: Model Exchange's partials at the loads
    /// of the communication point ([`Instance::point_loads`]), the outputs feeding through.
    pub(super) fn jacobian(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Res {
        // Co-Simulation at a communication point has the partials of Model Exchange (its
        // outputs feed through the loads set there, `feed_through`), at the loads as they are.
        let cs = self.core.interface() == Interface::CoSimulation
            && matches!(self.core.state, Mode::StepMode | Mode::Terminated);
        let me = self.core.continuous_outputs() || cs;
        let init = self.core.state == Mode::InitializationMode;
        let mut ks = Vec::with_capacity(knowns.len());
        for &vr in knowns {
            let k = match self.vars.kind_of(vr) {
                Some(VarKind::ModalQ(m)) if me => Known::Q(m),
                Some(VarKind::ModalQdot(m)) if me => Known::Qdot(m),
                Some(VarKind::Force(j)) => Known::Force(j),
                Some(VarKind::XLoad(j)) => Known::X(j),
                Some(VarKind::Eta(j)) => Known::Eta(j),
                _ => {
                    return Err(fail!(
                        self.core,
                        "@GetDirectionalDerivative: known {} (value reference {vr}) is not an \
                         input{}",
                        self.vars.name(vr),
                        if me { " or a continuous state" } else { "" }
                    ))
                }
            };
            ks.push(k);
        }
        for &vr in unknowns {
            let ok = match self.vars.kind_of(vr) {
                Some(VarKind::Output(_)) => true,
                Some(VarKind::ModalQdot(_) | VarKind::ModalAcc(_)) => me,
                _ => false,
            };
            if !ok {
                return Err(fail!(
                    self.core,
                    "@GetDirectionalDerivative: unknown {} (value reference {vr}) is not a Real \
                     output{}",
                    self.vars.name(vr),
                    if me { " or a state derivative" } else { "" }
                ));
            }
        }
        dv_unknown.fill(0.0);
        if !(me || init) {
            return Ok(Status::Ok);
        }
        if init {
            self.initial_state(Call::GetDirectionalDerivative)?;
        }
        let loads = self.point_loads();
        let Some(sim) = self.sim.as_mut() else {
            return Err(self.core.no_model(Call::GetDirectionalDerivative));
        };
        if let Some(layer) = sim.layer.as_deref() {
            let (force, x) = if cs {
                (loads.0, loads.1)
            } else {
                (self.io.force, self.io.x)
            };
            let nl = sim.n_loads;
            let dirs: Vec<LoadDirection> = ks
                .iter()
                .zip(dv_known)
                .filter_map(|(k, &d)| match *k {
                    Known::Force(j) if j < nl => Some(LoadDirection {
                        j,
                        force: d,
                        x: 0.0,
                    }),
                    Known::X(j) if j < nl => Some(LoadDirection {
                        j,
                        force: 0.0,
                        x: d,
                    }),
                    _ => None,
                })
                .collect();
            let p = layer.partials(&force[..nl], &x[..nl], &dirs, init);
            // The deck's change: the static one (initialisation), plus the deck's states
            // taken as knowns.
            let mut dq = layer.d_deck(&p);
            for (k, &d) in ks.iter().zip(dv_known) {
                match *k {
                    Known::Q(m) if 2 * m < dq.len() => dq[2 * m] += d,
                    Known::Qdot(m) if 2 * m + 1 < dq.len() => dq[2 * m + 1] += d,
                    _ => {}
                }
            }
            let b = &sim.bridge;
            let l = b.params().l;
            // The wheelsets' static place and preload (initialisation only: afterwards their
            // outputs are the state's): wheel_z = eta + w(x), wheel_load = force.
            let wheels = init && layer.wheels.is_some();
            let along = |j: usize, want: fn(Known) -> Option<usize>| -> f64 {
                ks.iter()
                    .zip(dv_known)
                    .filter(|(k, _)| want(**k) == Some(j))
                    .map(|(_, d)| d)
                    .sum()
            };
            let in_block = |i: usize, first: usize| (first..first + nl).contains(&i);
            for (&vr, out) in unknowns.iter().zip(dv_unknown.iter_mut()) {
                *out = match self.vars.kind_of(vr) {
                    Some(VarKind::Output(i)) if wheels && in_block(i, OUT_WHEEL_Z) => {
                        let j = i - OUT_WHEEL_Z;
                        let eta = along(j, |k| match k {
                            Known::Eta(j) => Some(j),
                            _ => None,
                        });
                        layer.d_rail_z(&p, j, x[j]) + eta
                    }
                    Some(VarKind::Output(i)) if wheels && in_block(i, OUT_WHEEL_LOAD) => {
                        along(i - OUT_WHEEL_LOAD, |k| match k {
                            Known::Force(j) => Some(j),
                            _ => None,
                        })
                    }
                    Some(VarKind::Output(i)) if i >= OUT_WHEEL_Z => 0.0,
                    Some(VarKind::Output(i)) if (OUT_RAIL_Z..OUT_RAIL_Z + nl).contains(&i) => {
                        let j = i - OUT_RAIL_Z;
                        layer.d_rail_z(&p, j, x[j])
                    }
                    Some(VarKind::Output(OUT_Z_MIDSPAN)) => b.displacement(&dq, 0.5 * l),
                    Some(VarKind::Output(OUT_THETA)) => b.slope(&dq, 0.0),
                    Some(VarKind::Output(i)) if i == OUT_THETA + 1 => b.slope(&dq, l),
                    Some(VarKind::ModalQdot(m)) => dq.get(2 * m + 1).copied().unwrap_or(0.0),
                    // The accelerations are the Newmark state's: no direct dependence.
                    _ => 0.0,
                };
            }
            return Ok(Status::Ok);
        }
        let b = &sim.bridge;
        let n = b.n_modes();
        let (zeta, mid) = (b.params().zeta, 0.5 * b.params().l);
        let io = &self.io;
        let (force, x) = if cs {
            (loads.0, loads.1)
        } else {
            (io.force, io.x)
        };
        // dp[n] along the knowns' direction (the modal force is linear in `force` and moves
        // with `x_load`: its rate for ẋ = dx is ∂p/∂x·dx).
        let nl = sim.n_loads;
        let mut df = [0.0; MAX_LOADS];
        let mut dx = [0.0; MAX_LOADS];
        let mut dq = vec![0.0; 2 * n];
        for (k, &d) in ks.iter().zip(dv_known) {
            match *k {
                Known::Q(m) if m < n => dq[2 * m] += d,
                Known::Qdot(m) if m < n => dq[2 * m + 1] += d,
                Known::Force(j) => df[j] += d,
                Known::X(j) => dx[j] += d,
                _ => {}
            }
        }
        let (mut p0, mut dp) = (vec![0.0; n], vec![0.0; n]);
        b.modal_force_and_rate(
            &x[..nl],
            &dx[..nl],
            &force[..nl],
            &df[..nl],
            &mut p0,
            &mut dp,
        );
        // The states' change: given (ME), or the equilibrium's q = p/ω² (initialisation).
        if init {
            for (m, &w) in b.omega().iter().enumerate() {
                dq[2 * m] = dp[m] / (w * w);
                dq[2 * m + 1] = 0.0;
            }
        }
        // q̈'s change: ∂q̈ = ∂p − 2ζω ∂q̇ − ω² ∂q (0 at the equilibrium, identically).
        let mut dacc = vec![0.0; 2 * n];
        if !init {
            for (m, &w) in b.omega().iter().enumerate() {
                dacc[2 * m] = dp[m] - 2.0 * zeta * w * dq[2 * m + 1] - w * w * dq[2 * m];
            }
        }
        for (&vr, out) in unknowns.iter().zip(dv_unknown.iter_mut()) {
            *out = match self.vars.kind_of(vr) {
                Some(VarKind::Output(i)) if (OUT_RAIL_Z..OUT_RAIL_Z + MAX_LOADS).contains(&i) => {
                    let j = i - OUT_RAIL_Z;
                    if j >= nl {
                        // An inactive load: rail_z reads 0 whatever the knowns.
                        0.0
                    } else
                    // z(x_j): the states' change at x_j, plus the slope times x_j's change.
                    {
                        b.displacement(&dq, x[j]) + b.slope(&sim.q, x[j]) * dx[j]
                    }
                }
                Some(VarKind::Output(OUT_Z_MIDSPAN)) => b.displacement(&dq, mid),
                Some(VarKind::Output(OUT_THETA)) => b.slope(&dq, 0.0),
                Some(VarKind::Output(i)) if i == OUT_THETA + 1 => b.slope(&dq, 2.0 * mid),
                Some(VarKind::Output(OUT_ACC_MIDSPAN_EN)) => {
                    b.displacement_up_to(&dacc, mid, b.en1991_modes())
                }
                // The wheelsets' outputs are 0 on the bare deck.
                Some(VarKind::Output(i)) if i >= OUT_WHEEL_Z => 0.0,
                Some(VarKind::Output(_)) => b.displacement(&dacc, mid),
                Some(VarKind::ModalQdot(m)) if m < n => dq[2 * m + 1],
                Some(VarKind::ModalAcc(m)) if m < n => dacc[2 * m],
                _ => 0.0,
            };
        }
        Ok(Status::Ok)
    }
}

/// The `<ModelStructure>` facts: the states in `<Derivatives>` order, no event indicators,
/// and the dependencies (on the states: linear with fixed coefficients; on `x_load` and
/// `force`: through the mode shapes at the loads' positions, "dependent").
pub fn structure() -> Structure {
    let table = variables();
    let q = |m: usize| VR_Q + m as u32;
    let qd = |m: usize| VR_QDOT + m as u32;
    let loads = || {
        (0..MAX_LOADS).flat_map(|j| {
            [
                (VR_FORCE + j as u32, DepKind::Dependent),
                (VR_X_LOAD + j as u32, DepKind::Dependent),
            ]
        })
    };
    let mut deps = BTreeMap::new();
    for v in &table {
        let d: Vec<(u32, DepKind)> = match v.kind {
            VarKind::Output(i) if (OUT_RAIL_Z..OUT_RAIL_Z + MAX_LOADS).contains(&i) => {
                let j = (i - OUT_RAIL_Z) as u32;
                (0..MAX_MODES)
                    .map(|m| (q(m), DepKind::Dependent))
                    .chain([(VR_X_LOAD + j, DepKind::Dependent)])
                    .collect()
            }
            VarKind::Output(i) if i == OUT_Z_MIDSPAN || i == OUT_THETA || i == OUT_THETA + 1 => {
                (0..MAX_MODES).map(|m| (q(m), DepKind::Fixed)).collect()
            }
            // The wheelsets' outputs (track_layer = 2, Co-Simulation) are of the layer's state
            // at the end of a step: no direct dependence on the inputs (0 in Model Exchange).
            VarKind::Output(i) if i >= OUT_WHEEL_Z => Vec::new(),
            VarKind::Output(_) => (0..MAX_MODES)
                .flat_map(|m| [(q(m), DepKind::Fixed), (qd(m), DepKind::Fixed)])
                .chain(loads())
                .collect(),
            VarKind::ModalQdot(m) => vec![(qd(m), DepKind::Fixed)],
            VarKind::ModalAcc(m) => [(q(m), DepKind::Fixed), (qd(m), DepKind::Fixed)]
                .into_iter()
                .chain(loads())
                .collect(),
            _ => continue,
        };
        deps.insert(v.vr, d);
    }
    debug_assert!(deps.contains_key(&(VR_DER_QDOT)));
    // Initialization Mode starts the span in static equilibrium under the initial loads,
    // q = K⁻¹ F(force, x_load), at rest: everything computed there depends on the loads,
    // except the modal velocities (0).
    let all_loads: Vec<u32> = loads().map(|(vr, _)| vr).collect();
    let init_inputs = table
        .iter()
        .filter_map(|v| match v.kind {
            VarKind::ModalQdot(_) => Some((v.vr, Vec::new())),
            // At rest on the rail at eta + w(x), preloaded by force.
            VarKind::Output(i) if (OUT_WHEEL_ZDOT..OUT_WHEEL_LOAD).contains(&i) => {
                Some((v.vr, Vec::new()))
            }
            VarKind::Output(i) if i >= OUT_WHEEL_Z => Some((
                v.vr,
                all_loads
                    .iter()
                    .copied()
                    .chain((0..MAX_LOADS).map(|j| VR_ETA + j as u32))
                    .collect(),
            )),
            VarKind::Output(_) | VarKind::ModalQ(_) | VarKind::ModalAcc(_) => {
                Some((v.vr, all_loads.clone()))
            }
            _ => None,
        })
        .collect();
    Structure {
        states: super::variables::states(),
        deps,
        init_inputs,
        time_dependent: Default::default(),
        n_event_indicators: 0,
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn state_table_has_n_states() {
        assert_eq!(
            super::super::variables::states().len(),
            super::super::variables::N_STATES
        );
    }
}
