//! RailVehicle's continuous-time face, for Model Exchange: the states, derivatives, event
//! indicators and Jacobians of the same linear model the Co-Simulation step integrates
//! exactly ([`super::instance`]: the same [`crate::linear::statespace::StateSpace`], output
//! map and input), and the true `<ModelStructure>` dependencies.
//!
//! # States
//!
//! x = [q; v] over every coordinate of any variant ([`COORDS`], 2 × 24 = [`super::variables::N_STATES`]):
//! q the displacement outputs, v = q̇ − M⁻¹C_u·u the `v_state.*` locals. A coordinate the
//! chosen variant lacks has state 0 and derivative 0 (what the importer sets there is
//! ignored). With this v (the realisation of [`crate::linear::statespace`]), ẋ = A x + B u
//! holds *without* input rates: on the rigid track the primary dampers act on η, and their
//! c·η̇ is part of v rather than of ẋ, so an importer integrates the exact model from the
//! values of `eta[j]` alone. Only one output needs η̇: the rigid track's `contact_force[j]`
//! (and `wheel_load[j]`), which include the damper force c·(η̇ − ż); Model Exchange has no
//! input derivatives, so the importer gives η̇ as the input `eta_rate[j]` (0 if not given,
//! which leaves that force without its damper part). With `irregularity_source = 1` the
//! generator gives η and η̇ as functions of time.
//!
//! # Outputs
//!
//! In Model Exchange every output is y = C_x x + D_u u + D_u̇ u̇ at the current time, states
//! and inputs — the same map as Co-Simulation's outputs at a communication point, so both
//! interfaces agree where their inputs agree. The four event indicators are the wheel loads; a zero crossing is a
//! loss (or return) of contact, and `contact_lost[j]` changes at that event (logged).

use super::instance::Instance;
use super::settings::Settings;
use super::simulation::Simulation;
use super::variables::{
    variables, IntParam, VarKind, COORDS, NOMINAL_Q, NOMINAL_V, N_STATES, OUT_CONTACT, OUT_DISP,
    VR_DISP, VR_ETA, VR_ETA_RATE, VR_RAIL_Z, VR_V_STATE,
};
use crate::fmu::base::Status;
use crate::fmu::base::{fail, Call, Failure, Mode, Res};
use crate::fmu::description::{DepKind, Structure};
use crate::fmu::faces::ContinuousTime;
use crate::model::N_INPUTS;
use std::collections::{BTreeMap, BTreeSet};

/// Number of coordinates in [`COORDS`] (the offset of the v states).
const NC: usize = COORDS.len();

/// A column of the model's matrices that a known stands for.
#[derive(Clone, Copy)]
enum Col {
    /// State entry (model coordinates: q then v).
    X(usize),
    /// Input u_j.
    U(usize),
    /// Input rate u̇_j.
    Du(usize),
}

impl Simulation {
    /// The model index of [`COORDS`]`[k]`, if the variant has it.
    fn index_of(&self, k: usize) -> Option<usize> {
        self.slot.iter().position(|&s| s == k)
    }

    /// ẋ = [A | B]·[x; u] into `ab_dx` (no allocation).
    fn rates(&mut self, u: &[f64; N_INPUTS]) {
        let x = &self.maps[self.front][..self.nx];
        self.ab.mul_parts(x, u, &mut self.ab_dx);
    }
}

impl Instance {
    /// Model Exchange: the outputs at the current time, states and inputs. Fails (for `f`,
    /// logged) if they are not finite: states and inputs are finite, but near the largest
    /// double their combinations overflow.
    pub(super) fn refresh_outputs(&mut self, f: Call) -> Result<(), Failure> {
        if let Some(sim) = self.sim.as_mut() {
            let (u, du) = sim.input_now(self.core.time, &self.io);
            sim.compute_outputs(&u, &du, &mut self.outputs);
        }
        if !self.outputs.iter().all(|v| v.is_finite()) {
            let t = self.core.time;
            return Err(fail!(
                self.core,
                "{}: the outputs at t = {t} overflow (the states or inputs are too large)",
                f.name()
            ));
        }
        self.stale = false;
        Ok(())
    }

    /// The state v of [`COORDS`]`[k]` (0 where the variant lacks it or no model is built).
    pub(super) fn v_state(&self, k: usize) -> f64 {
        self.sim.as_ref().map_or(0.0, |sim| {
            let n = sim.nx / 2;
            sim.index_of(k).map_or(0.0, |i| sim.x()[n + i])
        })
    }

    /// dv/dt of [`COORDS`]`[k]`: Model Exchange's at the current input; Co-Simulation's at the
    /// communication point, with the input the outputs were computed with there.
    pub(super) fn der_v_state(&mut self, k: usize) -> f64 {
        let t = self.core.time;
        let me = self.core.continuous_outputs();
        let Some(sim) = self.sim.as_mut() else {
            return 0.0;
        };
        let Some(i) = sim.index_of(k) else {
            return 0.0;
        };
        let u = if me {
            sim.input_now(t, &self.io).0
        } else {
            sim.last.u
        };
        sim.rates(&u);
        sim.ab_dx[sim.nx / 2 + i]
    }

    /// The column a known stands for in this variant (None: the output does not depend on
    /// it here), or Err if it is no known of Model Exchange.
    fn known_column(&self, sim: &Simulation, vr: u32) -> Result<Option<Col>, ()> {
        let n = sim.nx / 2;
        Ok(match self.vars.kind_of(vr) {
            Some(VarKind::Output(i)) if (OUT_DISP..OUT_DISP + NC).contains(&i) => {
                sim.index_of(i - OUT_DISP).map(Col::X)
            }
            Some(VarKind::VState(k)) => sim.index_of(k).map(|i| Col::X(n + i)),
            Some(VarKind::Input(j)) => sim.generator.is_none().then_some(Col::U(j)),
            Some(VarKind::RailZ(j)) => sim.external.then_some(Col::U(j)),
            // Model Exchange's input: Co-Simulation takes η̇ from its step and ignores it.
            Some(VarKind::EtaRate(j)) => {
                (sim.generator.is_none() && self.core.continuous_outputs()).then_some(Col::Du(j))
            }
            _ => return Err(()),
        })
    }

    /// `GetDirectionalDerivative` after initialisation (Model Exchange, and Co-Simulation at a
    /// communication point): the exact Jacobians of [ẋ; y] with respect to [x; u] (A, B, C,
    /// D), unknowns being outputs or state derivatives, knowns states or inputs
    /// (`eta_rate` feeds through in Model Exchange only: Co-Simulation uses it over the next
    /// step).
    pub(super) fn me_directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Res {
        let Some(sim) = self.sim.as_deref() else {
            return Err(self.core.no_model(Call::GetDirectionalDerivative));
        };
        let mut cols = Vec::with_capacity(knowns.len());
        for &vr in knowns {
            match self.known_column(sim, vr) {
                Ok(c) => cols.push(c),
                Err(()) => {
                    return Err(fail!(
                        self.core,
                        "@GetDirectionalDerivative: known {} (value reference {vr}) is neither \
                         a continuous state nor an input",
                        self.vars.name(vr)
                    ))
                }
            }
        }
        let n = sim.nx / 2;
        for (&vr, d) in unknowns.iter().zip(dv_unknown.iter_mut()) {
            // The row: of the output map, or of [A | B] for der(v_state).
            enum Row {
                Out(usize),
                State(usize),
                Zero,
            }
            let row = match self.vars.kind_of(vr) {
                Some(VarKind::Output(i)) => Row::Out(i),
                Some(VarKind::WheelLoad(j)) => Row::Out(OUT_CONTACT + j),
                Some(VarKind::XWheelset(_)) => Row::Zero,
                Some(VarKind::DerVState(k)) => {
                    sim.index_of(k).map_or(Row::Zero, |i| Row::State(n + i))
                }
                _ => {
                    return Err(fail!(
                        self.core,
                        "@GetDirectionalDerivative: unknown {} (value reference {vr}) is \
                         neither a Real output nor a state derivative",
                        self.vars.name(vr)
                    ))
                }
            };
            let mut sum = 0.0;
            for (c, &dk) in cols.iter().zip(dv_known) {
                let coef = match (&row, c) {
                    (Row::Out(i), Some(Col::X(c))) => sim.out_map.cx[(*i, *c)],
                    (Row::Out(i), Some(Col::U(j))) => sim.out_map.du[(*i, *j)],
                    (Row::Out(i), Some(Col::Du(j))) => sim.out_map.ddu[(*i, *j)],
                    (Row::State(r), Some(Col::X(c))) => sim.ss.a[(*r, *c)],
                    (Row::State(r), Some(Col::U(j))) => sim.ss.b[(*r, *j)],
                    _ => 0.0,
                };
                sum += coef * dk;
            }
            *d = sum;
        }
        Ok(Status::Ok)
    }
}

impl ContinuousTime for Instance {
    fn n_states(&self) -> usize {
        N_STATES
    }

    fn n_event_indicators(&self) -> usize {
        N_INPUTS
    }

    fn time_changed(&mut self) {
        self.stale = true;
    }

    fn nominals(&self, x: &mut [f64]) {
        for (i, v) in x.iter_mut().enumerate() {
            *v = if i < NC { NOMINAL_Q } else { NOMINAL_V };
        }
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
        let n = sim.nx / 2;
        for (i, &k) in sim.slot.iter().enumerate() {
            x[k] = sim.x()[i];
            x[NC + k] = sim.x()[n + i];
        }
        Ok(Status::Ok)
    }

    /// `SetContinuousStates`: the variant's entries are taken, the others ignored.
    fn set_states(&mut self, x: &[f64]) -> Res {
        let Some(sim) = self.sim.as_mut() else {
            return Err(self.core.no_model(Call::SetContinuousStates));
        };
        let n = sim.nx / 2;
        let state = &mut sim.maps[sim.front][..2 * n];
        for (i, &k) in sim.slot.iter().enumerate() {
            state[i] = x[k];
            state[n + i] = x[NC + k];
        }
        self.stale = true;
        Ok(Status::Ok)
    }

    /// `GetDerivatives`: ẋ = A x + B u, u at the current time (no allocation).
    fn derivatives(&mut self, dx: &mut [f64]) -> Res {
        if self.core.state == Mode::InitializationMode {
            // FMI 3.0 allows the derivatives in Initialization Mode: those of the initial
            // (static) state.
            self.initial_state(Call::GetDerivatives)?;
        }
        let t = self.core.time;
        let Some(sim) = self.sim.as_mut() else {
            return Err(self.core.no_model(Call::GetDerivatives));
        };
        let (u, _) = sim.input_now(t, &self.io);
        sim.rates(&u);
        dx.fill(0.0);
        let n = sim.nx / 2;
        for (i, &k) in sim.slot.iter().enumerate() {
            dx[k] = sim.ab_dx[i];
            dx[NC + k] = sim.ab_dx[n + i];
        }
        Ok(Status::Ok)
    }

    /// `GetEventIndicators`: the wheel loads (N).
    fn event_indicators(&mut self, z: &mut [f64]) -> Res {
        if self.core.state == Mode::InitializationMode {
            self.initial_state(Call::GetEventIndicators)?;
        } else if self.stale && self.core.continuous_outputs() {
            self.refresh_outputs(Call::GetEventIndicators)?;
        }
        for (j, z) in z.iter_mut().enumerate() {
            *z = self.wheel_load(j);
        }
        if !z.iter().all(|v| v.is_finite()) {
            return Err(fail!(
                self.core,
                "@GetEventIndicators: the wheel loads overflow (the states or inputs are too \
                 large)"
            ));
        }
        Ok(Status::Ok)
    }

    /// `NewDiscreteStates`: `contact_lost` from the wheel loads now (the onset of a loss
    /// is logged and answered with Warning).
    fn update_discrete_states(&mut self) -> Res {
        if self.stale {
            self.refresh_outputs(Call::NewDiscreteStates)?;
        }
        let t = self.core.time;
        Ok(self.update_contact(format_args!("at the event at t = {t}")))
    }
}

/// The `<ModelStructure>` facts: the states (in `<Derivatives>` order), the four event
/// indicators, and every output's and derivative's dependencies — the union, over every
/// variant (track model, bending modes, equipment), of the non-zero entries of [C_x D_u D_u̇]
/// and [A B] in the FMU's coordinates. The coefficients depend on fixed parameters only.
pub fn structure() -> Structure {
    let table = variables();
    let vr_of_output = |i: usize| {
        table
            .iter()
            .find(|v| v.kind == VarKind::Output(i))
            .map(|v| v.vr)
    };
    let mut deps: BTreeMap<u32, BTreeSet<u32>> = BTreeMap::new();
    let mut init: BTreeMap<u32, BTreeSet<u32>> = BTreeMap::new();
    for v in &table {
        if matches!(
            v.kind,
            VarKind::Output(_)
                | VarKind::WheelLoad(_)
                | VarKind::XWheelset(_)
                | VarKind::DerVState(_)
        ) {
            deps.insert(v.vr, BTreeSet::new());
        }
    }
    for track in 1..=5 {
        for bending in 1..=2 {
            for equipment in 0..=2 {
                let mut s = Settings::default();
                if equipment != 0 {
                    // A preset with suspended equipment (the default vehicle has none).
                    s.params = crate::params::preset("seed003").expect("the seed003 preset exists");
                }
                s.ints[IntParam::TrackModel as usize] = track;
                s.ints[IntParam::BendingModes as usize] = bending;
                s.ints[IntParam::Equipment as usize] = equipment;
                let sim = Simulation::build(&s).unwrap_or_else(|e| {
                    panic!("variant track {track}, bending {bending}, equipment {equipment}: {e}")
                });
                let n = sim.nx / 2;
                let x_vr = |c: usize| {
                    if c < n {
                        VR_DISP + sim.slot[c] as u32
                    } else {
                        VR_V_STATE + sim.slot[c - n] as u32
                    }
                };
                let u_vrs = |j: usize| {
                    let mut v = vec![VR_ETA + j as u32];
                    if sim.external {
                        v.push(VR_RAIL_Z + j as u32);
                    }
                    v
                };
                let mut add_row = |unknown: u32,
                                   xs: &dyn Fn(usize) -> f64,
                                   us: &dyn Fn(usize) -> f64,
                                   dus: &dyn Fn(usize) -> f64| {
                    let e = deps.entry(unknown).or_default();
                    for c in 0..2 * n {
                        if xs(c) != 0.0 {
                            e.insert(x_vr(c));
                        }
                    }
                    for j in 0..N_INPUTS {
                        if us(j) != 0.0 {
                            e.extend(u_vrs(j));
                        }
                        if dus(j) != 0.0 {
                            e.insert(VR_ETA_RATE + j as u32);
                        }
                    }
                };
                initial_inputs(&sim, &vr_of_output, &u_vrs, &mut init);
                let m = &sim.out_map;
                for i in 0..m.cx.nrows() {
                    let Some(vr) = vr_of_output(i) else { continue };
                    let targets = if (OUT_CONTACT..OUT_CONTACT + N_INPUTS).contains(&i) {
                        vec![
                            vr,
                            super::variables::VR_WHEEL_LOAD + (i - OUT_CONTACT) as u32,
                        ]
                    } else {
                        vec![vr]
                    };
                    for t in targets {
                        add_row(t, &|c| m.cx[(i, c)], &|j| m.du[(i, j)], &|j| m.ddu[(i, j)]);
                    }
                }
                for (i, &k) in sim.slot.iter().enumerate() {
                    let r = n + i;
                    add_row(
                        super::variables::VR_DER_V + k as u32,
                        &|c| sim.ss.a[(r, c)],
                        &|j| sim.ss.b[(r, j)],
                        &|_| 0.0,
                    );
                }
            }
        }
    }
    // Time itself: x_wheelset = x_start + V t − offset, and, with the internal generator
    // (irregularity_source = 1), η_j(t) and η̇_j(t) in place of the inputs, so everything that
    // depends on eta or eta_rate.
    let time_dependent = deps
        .iter()
        .filter(|(vr, d)| {
            (super::variables::VR_X_WHEELSET..super::variables::VR_X_WHEELSET + N_INPUTS as u32)
                .contains(vr)
                || d.iter().any(|k| {
                    (VR_ETA..VR_ETA + N_INPUTS as u32).contains(k)
                        || (VR_ETA_RATE..VR_ETA_RATE + N_INPUTS as u32).contains(k)
                })
        })
        .map(|(vr, _)| *vr)
        .chain(init.iter().filter_map(|(vr, d)| {
            d.iter()
                .any(|k| (VR_ETA..VR_ETA + N_INPUTS as u32).contains(k))
                .then_some(*vr)
        }))
        .collect();
    Structure {
        states: super::variables::states(),
        time_dependent,
        deps: deps
            .into_iter()
            .map(|(k, v)| (k, v.into_iter().map(|vr| (vr, DepKind::Fixed)).collect()))
            .collect(),
        init_inputs: init
            .into_iter()
            .map(|(k, v)| (k, v.into_iter().collect()))
            .collect(),
        n_event_indicators: N_INPUTS,
    }
}

/// Adds to `init` the inputs each initial unknown of one variant depends on in
/// Initialization Mode, where the state is the static equilibrium x = X u (X = `x_eq`):
/// an output y = (C_x X + D_u) u + D_u̇ u̇, a state x = X u, a derivative ẋ = (A X + B) u
/// (zero at equilibrium). An entry counts when it does not cancel: |J_ij| above 10⁻⁹ of the
/// sum of the magnitudes it is made of (the derivatives' rows, for one, cancel exactly). The
/// wheel loads do depend on the rail there: 1 mm of `eta[1]` at initialisation changes
/// `wheel_load[1…4]` by +51, −14, −9, −27 N.
fn initial_inputs(
    sim: &Simulation,
    vr_of_output: &dyn Fn(usize) -> Option<u32>,
    u_vrs: &dyn Fn(usize) -> Vec<u32>,
    init: &mut BTreeMap<u32, BTreeSet<u32>>,
) {
    let (n, x) = (sim.nx / 2, &sim.x_eq);
    // Row `r` of P·X + D over u, with the cancellation test; `p(c)` is entry c of P's row.
    let uses = |p: &dyn Fn(usize) -> f64, d: &dyn Fn(usize) -> f64, j: usize| {
        let (mut sum, mut mag) = (d(j), d(j).abs());
        for c in 0..2 * n {
            let term = p(c) * x[(c, j)];
            sum += term;
            mag += term.abs();
        }
        sum.abs() > 1e-9 * mag
    };
    let mut add = |vr: u32,
                   p: &dyn Fn(usize) -> f64,
                   d: &dyn Fn(usize) -> f64,
                   rate: &dyn Fn(usize) -> f64| {
        let e = init.entry(vr).or_default();
        for j in 0..N_INPUTS {
            if uses(p, d, j) {
                e.extend(u_vrs(j));
            }
            if rate(j) != 0.0 {
                e.insert(VR_ETA_RATE + j as u32);
            }
        }
    };
    let m = &sim.out_map;
    for i in 0..m.cx.nrows() {
        let Some(vr) = vr_of_output(i) else { continue };
        let mut targets = vec![vr];
        if (OUT_CONTACT..OUT_CONTACT + N_INPUTS).contains(&i) {
            targets.push(super::variables::VR_WHEEL_LOAD + (i - OUT_CONTACT) as u32);
        }
        for t in targets {
            add(t, &|c| m.cx[(i, c)], &|j| m.du[(i, j)], &|j| m.ddu[(i, j)]);
        }
    }
    for (i, &k) in sim.slot.iter().enumerate() {
        let r = n + i;
        let zero = |_: usize| 0.0;
        add(
            VR_V_STATE + k as u32,
            &|c| if c == r { 1.0 } else { 0.0 },
            &zero,
            &zero,
        );
        add(
            super::variables::VR_DER_V + k as u32,
            &|c| sim.ss.a[(r, c)],
            &|j| sim.ss.b[(r, j)],
            &zero,
        );
    }
    for j in 0..N_INPUTS {
        init.entry(super::variables::VR_X_WHEELSET + j as u32)
            .or_default();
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
