//! One RailTrack instance: the parameters, the track with its Newmark state ([`crate::track`])
//! and FMU states, on the shared [`Core`]. Safe Rust only; the editions reach it through
//! [`crate::fmu::faces`].
//!
//! # What a communication step computes
//!
//! `DoStep(t, h)` takes n = ⌈h/`h_max`⌉ equal Newmark steps (average acceleration: second
//! order, unconditionally stable, [`MovingLoadStepper`]) with each load at the position and
//! force of its inputs' Taylor polynomial at the end of each internal step (x_j + τẋ_j +
//! τ²ẍ_j/2, F_j + τḞ_j + τ²F̈_j/2, with the input derivatives of this step; without them the
//! inputs are held). The effective stiffness is factorised for the internal step and kept
//! while the step size stays.
//!
//! # Outputs at a communication point
//!
//! `rail_z[j]` = w(x_j) of the state at the end of the step, at the position reached then. An
//! `x_load[j]` set at the new point feeds through: `rail_z[j]` is then w at the new position
//! (`rail_z` does not depend on `force` at the point, so a vehicle–track system has no
//! algebraic loop). `GetRealOutputDerivatives` gives d/dt w(x_j(t), t) = N(x_j)·q̇ + w′(x_j)·ẋ_j
//! and its second derivative, the rail slope and curvature by central differences over ±
//! [`SLOPE_STEP`].
//!
//! At `ExitInitializationMode` the track starts in **static equilibrium** under the loads at
//! the start time (q̇ = q̈ = 0).

use super::settings::Settings;
use super::snapshot::Snapshot;
use super::variables::{variables, VarKind, MAX_LOADS};
use crate::fmu::base::{fail, Call, Core, Failure, Interface, Mode, Res, Status};
use crate::fmu::faces::{
    ContinuousTime, Derivatives, DiscreteStep, ModelInstance, Snapshots, Variables,
};
use crate::fmu::log::LogTarget;
use crate::fmu::moving_loads::{check_n_loads, Inputs, LoadInput};
use crate::fmu::state::StateData;
use crate::fmu::variable::VarIndex;
use crate::track::{MovingLoadStepper, Track};
use std::ffi::{c_char, CStr, CString};

/// Half the interval of the central differences that give the rail's slope and curvature
/// under a load for the output derivatives, m (1e-5 m: the differences' truncation error is
/// below 1e-9 of the slope, their rounding error near 1e-11).
pub const SLOPE_STEP: f64 = 1e-5;

/// The built track of an initialised instance and its state.
pub(super) struct Simulation {
    pub(super) settings: Settings,
    pub(super) n_loads: usize,
    pub(super) h_max: f64,
    pub(super) track: Track,
    /// The Newmark state (q, q̇, q̈) and the factorisation for its step size.
    pub(super) stepper: MovingLoadStepper,
    /// The state before the last step (restored when a step overflows).
    backup: [Vec<f64>; 3],
    /// The loads of an internal step, (x, F).
    loads: Vec<(f64, f64)>,
    /// The point's loads: positions the outputs are evaluated at, their speed and
    /// acceleration (the last step's at its end, or the start's), and `x_load` as it was set
    /// then (a different value set at the point feeds through).
    pub(super) x_at: [f64; MAX_LOADS],
    pub(super) v_at: [f64; MAX_LOADS],
    pub(super) a_at: [f64; MAX_LOADS],
    pub(super) x_set: [f64; MAX_LOADS],
}

impl Simulation {
    /// The track of these settings, at rest in the static deflection under `io`'s loads.
    pub(super) fn build(s: &Settings, io: &Inputs) -> Result<Simulation, String> {
        let n_loads = check_n_loads(s.n_loads)?;
        let (params, h_max) = s.params()?;
        let track = Track::new(&params).map_err(|e| e.to_string())?;
        let loads: Vec<(f64, f64)> = (0..n_loads).map(|j| (io.x[j], io.force[j])).collect();
        let stepper = MovingLoadStepper::new(&track, h_max, &loads).map_err(|e| e.to_string())?;
        let n = track.dof();
        Ok(Simulation {
            settings: *s,
            n_loads,
            h_max,
            track,
            stepper,
            backup: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            loads,
            x_at: io.x,
            v_at: io.x_der,
            a_at: io.x_der2,
            x_set: io.x,
        })
    }

    /// w(x) of the coordinates `q` (0 off the track).
    fn w(&self, q: &[f64], x: f64) -> f64 {
        self.track.rail_z(q, x)
    }

    /// The rail displacement under load j at the point (`x_now`: `x_load[j]` as set now).
    fn rail_z(&self, j: usize, x_now: f64) -> f64 {
        if j >= self.n_loads {
            return 0.0;
        }
        self.w(&self.stepper.q, self.position(j, x_now))
    }

    fn position(&self, j: usize, x_now: f64) -> f64 {
        if x_now.to_bits() == self.x_set[j].to_bits() {
            self.x_at[j]
        } else {
            x_now
        }
    }

    /// d^order/dt^order of w(x_j(t), t) at the point (order 1 or 2).
    fn rail_z_rate(&self, j: usize, x_now: f64, order: i32) -> f64 {
        if j >= self.n_loads {
            return 0.0;
        }
        let x = self.position(j, x_now);
        let (v, a) = (self.v_at[j], self.a_at[j]);
        let s = &self.stepper;
        let d = SLOPE_STEP;
        let slope = |q: &[f64]| (self.w(q, x + d) - self.w(q, x - d)) / (2.0 * d);
        if order == 1 {
            self.w(&s.v, x) + slope(&s.q) * v
        } else {
            let curv =
                (self.w(&s.q, x + d) - 2.0 * self.w(&s.q, x) + self.w(&s.q, x - d)) / (d * d);
            self.w(&s.a, x) + 2.0 * slope(&s.v) * v + curv * v * v + slope(&s.q) * a
        }
    }
}

/// A RailTrack instance.
pub struct Instance {
    pub(super) core: Core,
    vars: VarIndex<VarKind>,
    pub(super) settings: Settings,
    pub(super) io: Inputs,
    pub(super) sim: Option<Box<Simulation>>,
}

impl Instance {
    /// A new Co-Simulation instance in state Instantiated with the default parameters.
    pub fn new(name: CString, target: Box<dyn LogTarget>, logging_on: bool) -> Self {
        Instance {
            core: Core::new(Interface::CoSimulation, name, target, logging_on),
            vars: VarIndex::new(variables()),
            settings: Settings::default(),
            io: Inputs::default(),
            sim: None,
        }
    }

    /// Builds the track in static equilibrium under the loads as they are (Initialization
    /// Mode: again whenever a parameter or a load changed).
    fn initial_state(&mut self, f: Call) -> Result<(), Failure> {
        let fresh = self.sim.as_ref().is_some_and(|s| {
            s.settings == self.settings && s.x_set == self.io.x && s.loads_match(&self.io)
        });
        if fresh {
            return Ok(());
        }
        match Simulation::build(&self.settings, &self.io) {
            Ok(sim) if sim.stepper.q.iter().all(|v| v.is_finite()) => {
                self.sim = Some(Box::new(sim));
                // Derivatives of the inactive loads act on nothing.
                let n = self.sim.as_ref().map_or(0, |s| s.n_loads);
                self.io.clear_derivatives(n..MAX_LOADS);
                Ok(())
            }
            Ok(_) => Err(fail!(
                self.core,
                "{}: the static deflection under the initial loads (force = {:?} N) overflows",
                f.name(),
                &self.io.force[..]
            )),
            Err(msg) => {
                self.sim = None;
                Err(fail!(self.core, "{}: {msg}", f.name()))
            }
        }
    }

    fn fill_snapshot(&mut self, s: &mut Snapshot) -> Res {
        self.core.trace(format_args!("@GetFMUstate()"));
        s.machine = self.core.state;
        s.settings = self.settings;
        s.start_time = self.core.start_time;
        s.time = self.core.time;
        s.io = self.io;
        for v in s.state.iter_mut() {
            v.clear();
        }
        if self.core.state.has_model_state() {
            if let Some(sim) = self.sim.as_ref().filter(|x| x.settings == self.settings) {
                let st = &sim.stepper;
                for (dst, src) in s.state.iter_mut().zip([&st.q, &st.v, &st.a]) {
                    dst.extend_from_slice(src);
                }
                s.point = [sim.x_at, sim.v_at, sim.a_at, sim.x_set];
            }
        }
        Ok(Status::Ok)
    }

    /// `SetFMUstate`: the snapshot's parameters are adopted (the track is rebuilt when they
    /// differ); a snapshot whose parameters do not build a track or whose state does not fit
    /// it is refused and the instance left as it was.
    fn restore_snapshot(&mut self, s: &Snapshot) -> Res {
        let with_model = self
            .core
            .snapshot_has_model(s.machine, !s.state[0].is_empty())?;
        if self.settings != s.settings {
            let diff = s.settings.first_difference(&self.settings);
            self.core.trace_adopted_parameters(&diff);
        }
        if with_model {
            let reuse = self.sim.as_ref().is_some_and(|x| x.settings == s.settings);
            let mut built = None;
            if !reuse {
                match Simulation::build(&s.settings, &s.io) {
                    Ok(sim) => built = Some(Box::new(sim)),
                    Err(msg) => {
                        return Err(fail!(
                            self.core,
                            "@SetFMUstate: the FMU state's parameters do not build a track: {msg}"
                        ))
                    }
                }
            }
            let n = built
                .as_ref()
                .or(self.sim.as_ref())
                .map_or(0, |x| x.track.dof());
            if s.state.iter().any(|v| v.len() != n) {
                let len = s.state[0].len();
                return Err(fail!(
                    self.core,
                    "@SetFMUstate: the FMU state has {len} track coordinates, the track {n}"
                ));
            }
            if built.is_some() {
                self.sim = built;
            }
            if let Some(sim) = self.sim.as_mut() {
                let st = &mut sim.stepper;
                for (dst, src) in [&mut st.q, &mut st.v, &mut st.a].into_iter().zip(&s.state) {
                    dst.copy_from_slice(src);
                }
                [sim.x_at, sim.v_at, sim.a_at, sim.x_set] = s.point;
            }
        } else if s.machine == Mode::Error {
            self.sim = None;
        }
        self.settings = s.settings;
        self.core.adopt(s.machine, s.start_time, s.time);
        self.io = s.io;
        Ok(Status::Ok)
    }

    fn fixed(&mut self, f: Call, name: &str) -> Failure {
        fail!(
            self.core,
            "{}: {name} is a fixed parameter: it can only be set before @ExitInitializationMode \
             (reset the instance to change it)",
            f.name()
        )
    }

    fn no_model_exchange(&mut self) -> Res {
        Err(fail!(
            self.core,
            "RailTrack has no Model Exchange interface (it is a Co-Simulation FMU)"
        ))
    }
}

impl Simulation {
    /// Whether the static state was computed for these loads.
    fn loads_match(&self, io: &Inputs) -> bool {
        (0..self.n_loads).all(|j| self.loads[j] == (io.x[j], io.force[j]))
    }
}

impl ModelInstance for Instance {
    fn model_identifier(&self) -> &'static str {
        super::MODEL_IDENTIFIER
    }
    fn core(&self) -> &Core {
        &self.core
    }
    fn core_mut(&mut self) -> &mut Core {
        &mut self.core
    }
    fn exit_initialization_mode(&mut self) -> Res {
        self.core.trace(format_args!("@ExitInitializationMode()"));
        self.initial_state(Call::ExitInitializationMode)?;
        // The loads' rates at the start are the input derivatives as set now (they may have
        // been set after the static state was built), for the output derivatives.
        if let Some(sim) = self.sim.as_deref_mut() {
            (sim.v_at, sim.a_at) = (self.io.x_der, self.io.x_der2);
        }
        self.core.state = self.core.initialized_state();
        Ok(Status::Ok)
    }
    fn reset(&mut self) -> Res {
        self.core.trace(format_args!("@Reset()"));
        self.core.state = Mode::Instantiated;
        self.core.start_time = 0.0;
        self.core.time = 0.0;
        self.settings = Settings::default();
        self.sim = None;
        self.io = Inputs::default();
        Ok(Status::Ok)
    }
}

impl Variables for Instance {
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Res {
        self.core
            .trace(format_args!("@GetReal(nvr = {})", vrs.len()));
        let outputs = vrs
            .iter()
            .any(|vr| matches!(self.vars.kind_of(*vr), Some(VarKind::RailZ(_))));
        if outputs && self.core.state == Mode::InitializationMode {
            self.initial_state(Call::GetReal)?;
        }
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            *out = match self.vars.kind_of(vr) {
                Some(VarKind::Force(j)) => self.io.force[j],
                Some(VarKind::XLoad(j)) => self.io.x[j],
                Some(VarKind::RailZ(j)) => match self.sim.as_ref() {
                    Some(sim) if self.core.state.has_model_state() => sim.rail_z(j, self.io.x[j]),
                    _ => 0.0,
                },
                Some(VarKind::Real(r)) => self.settings.real(r),
                _ => return Err(self.core.no_variable(Call::GetReal, "Real", vr)),
            };
        }
        Ok(Status::Ok)
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Res {
        self.core
            .trace(format_args!("@SetReal(nvr = {})", vrs.len()));
        for (&vr, &x) in vrs.iter().zip(values.iter()) {
            let kind = self.vars.kind_of(vr);
            match kind {
                Some(VarKind::Real(_)) if self.core.state.is_running() => {
                    let name = self.vars.name(vr).to_string();
                    return Err(self.fixed(Call::SetReal, &name));
                }
                Some(VarKind::RailZ(_)) => {
                    return Err(fail!(
                        self.core,
                        "@SetReal: {} is an output and cannot be set",
                        self.vars.name(vr)
                    ))
                }
                Some(VarKind::Force(_) | VarKind::XLoad(_) | VarKind::Real(_)) => {}
                _ => return Err(self.core.no_variable(Call::SetReal, "Real", vr)),
            }
            // A parameter may be NaN only where it means "none" (checked when the track is
            // built); inputs must be finite.
            if !x.is_finite() {
                return Err(fail!(
                    self.core,
                    "@SetReal: {} = {x} is not a finite number",
                    self.vars.name(vr)
                ));
            }
            match kind {
                Some(VarKind::Force(j)) => self.io.force[j] = x,
                Some(VarKind::XLoad(j)) => self.io.x[j] = x,
                Some(VarKind::Real(r)) => self.settings.reals[r as usize] = x,
                _ => {}
            }
        }
        Ok(Status::Ok)
    }
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Res {
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            *out = match self.vars.kind_of(vr) {
                Some(VarKind::Track) => self.settings.track,
                Some(VarKind::NLoads) => self.settings.n_loads,
                Some(VarKind::ElementsPerBay) => self.settings.elements_per_bay,
                _ => return Err(self.core.no_variable(Call::GetInteger, "Integer", vr)),
            };
        }
        Ok(Status::Ok)
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Res {
        for (&vr, &x) in vrs.iter().zip(values.iter()) {
            let kind = self.vars.kind_of(vr);
            if matches!(
                kind,
                Some(VarKind::Track | VarKind::NLoads | VarKind::ElementsPerBay)
            ) && self.core.state.is_running()
            {
                let name = self.vars.name(vr).to_string();
                return Err(self.fixed(Call::SetInteger, &name));
            }
            match kind {
                Some(VarKind::Track) => self.settings.track = x,
                Some(VarKind::ElementsPerBay) => self.settings.elements_per_bay = x,
                Some(VarKind::NLoads) => match check_n_loads(x) {
                    Ok(_) => self.settings.n_loads = x,
                    Err(msg) => return Err(fail!(self.core, "@SetInteger: {msg}")),
                },
                _ => return Err(self.core.no_variable(Call::SetInteger, "Integer", vr)),
            }
        }
        Ok(Status::Ok)
    }
    // No Boolean or String variables.
    fn get_boolean(&mut self, vrs: &[u32], _values: &mut [bool]) -> Res {
        self.core
            .no_variables_of_type(Call::GetBoolean, "Boolean", vrs)
    }
    fn set_boolean(&mut self, vrs: &[u32], _values: &[bool]) -> Res {
        self.core
            .no_variables_of_type(Call::SetBoolean, "Boolean", vrs)
    }
    fn get_string(&mut self, vrs: &[u32], _values: &mut [*const c_char]) -> Res {
        self.core
            .no_variables_of_type(Call::GetString, "String", vrs)
    }
    fn set_string(&mut self, vrs: &[u32], _values: &[Option<&CStr>]) -> Res {
        self.core
            .no_variables_of_type(Call::SetString, "String", vrs)
    }
}

impl Instance {
    /// The load input a value reference names.
    fn load_input(&self, vr: u32) -> Option<(LoadInput, usize)> {
        match self.vars.kind_of(vr) {
            Some(VarKind::Force(j)) => Some((LoadInput::Force, j)),
            Some(VarKind::XLoad(j)) => Some((LoadInput::X, j)),
            _ => None,
        }
    }
}

impl DiscreteStep for Instance {
    fn set_real_input_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &[f64]) -> Res {
        self.core.trace(format_args!(
            "@SetRealInputDerivatives(nvr = {})",
            vrs.len()
        ));
        let mut status = Status::Ok;
        for ((&vr, &order), &x) in vrs.iter().zip(orders.iter()).zip(values.iter()) {
            let Some((which, j)) = self.load_input(vr) else {
                return Err(fail!(
                    self.core,
                    "@SetRealInputDerivatives: value reference {vr} is not a Real input"
                ));
            };
            let name = self.vars.name(vr);
            let order = self
                .core
                .input_derivative_order(name, order, x, &mut status)?;
            let active = usize::try_from(self.settings.n_loads).unwrap_or(0);
            if j >= active && !self.core.hold_input_derivatives {
                continue;
            }
            if let Some(d) = order.and_then(|o| self.io.derivative_mut(which, j, o)) {
                *d = x;
            }
        }
        Ok(status)
    }
    fn get_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Res {
        for ((&vr, &order), out) in vrs.iter().zip(orders.iter()).zip(values.iter_mut()) {
            let load = self.load_input(vr);
            let o = usize::try_from(order).unwrap_or(0);
            *out = match load.and_then(|(w, j)| self.io.derivative_mut(w, j, o)) {
                Some(d) => *d,
                None => {
                    return Err(fail!(
                        self.core,
                        "@GetRealInputDerivatives: no derivative of order {order} of value \
                         reference {vr} (orders 1 and 2 of the Real inputs)"
                    ))
                }
            };
        }
        Ok(Status::Ok)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Res {
        self.core.check_step(t, h)?;
        let Some(sim) = self.sim.as_deref_mut() else {
            return Err(fail!(
                self.core,
                "@DoStep: internal: no model in state StepComplete"
            ));
        };
        // n equal internal steps of at most h_max (a relative 1e-9 of slack, so that h =
        // k·h_max computed in floating point takes k steps).
        let n = ((h / sim.h_max) * (1.0 - 1e-9)).ceil().max(1.0);
        if n > 1e7 {
            return Err(fail!(
                self.core,
                "@DoStep: communicationStepSize = {h} would take {n:.0} internal steps of \
                 h_max = {}: raise h_max or shorten the step",
                sim.h_max
            ));
        }
        let hs = h / n;
        if sim.stepper.step_size().to_bits() != hs.to_bits() {
            match sim.stepper.with_step(&sim.track, hs) {
                Ok(fresh) => sim.stepper = fresh,
                Err(e) => return Err(fail!(self.core, "@DoStep: {e}")),
            }
        }
        let st = &sim.stepper;
        for (b, s) in sim.backup.iter_mut().zip([&st.q, &st.v, &st.a]) {
            b.copy_from_slice(s);
        }
        let io = &self.io;
        let nl = sim.n_loads;
        for k in 1..=(n as usize) {
            let tau = if k == n as usize { h } else { k as f64 * hs };
            for (j, l) in sim.loads.iter_mut().enumerate() {
                let (x, f, _) = io.at(j, tau);
                *l = (x, f);
            }
            sim.stepper.step(&sim.track, &sim.loads);
        }
        let st = &sim.stepper;
        if ![&st.q, &st.v, &st.a]
            .iter()
            .all(|v| v.iter().all(|x| x.is_finite()))
        {
            let st = &mut sim.stepper;
            for (s, b) in [&mut st.q, &mut st.v, &mut st.a]
                .into_iter()
                .zip(&sim.backup)
            {
                s.copy_from_slice(b);
            }
            return Err(fail!(
                self.core,
                "@DoStep: the step from t = {t} with communicationStepSize = {h} overflows (the \
                 new state would not be finite numbers): the inputs are too large; the state \
                 before the step is kept"
            ));
        }
        for j in 0..nl {
            let (x, _, v) = io.at(j, h);
            (sim.x_at[j], sim.v_at[j], sim.a_at[j]) = (x, v, io.x_der2[j]);
        }
        sim.x_set[..nl].copy_from_slice(&io.x[..nl]);
        self.core.time = t + h;
        if !self.core.hold_input_derivatives {
            self.io.clear_derivatives(0..nl);
        }
        Ok(Status::Ok)
    }
}

impl Derivatives for Instance {
    fn output_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &mut [f64]) -> Res {
        self.core.trace(format_args!(
            "@GetRealOutputDerivatives(nvr = {})",
            vrs.len()
        ));
        for (&vr, &order) in vrs.iter().zip(orders) {
            if !matches!(self.vars.kind_of(vr), Some(VarKind::RailZ(_))) {
                return Err(fail!(
                    self.core,
                    "@GetRealOutputDerivatives: {} (value reference {vr}) is not a Real output",
                    self.vars.name(vr)
                ));
            }
            self.core
                .check_output_derivative_order(order, self.vars.name(vr))?;
        }
        let Some(sim) = self.sim.as_ref() else {
            return Err(fail!(
                self.core,
                "@GetRealOutputDerivatives: the instance has no track (it failed before \
                 initialisation ended)"
            ));
        };
        for ((&vr, &order), v) in vrs.iter().zip(orders).zip(values.iter_mut()) {
            if let Some(VarKind::RailZ(j)) = self.vars.kind_of(vr) {
                *v = sim.rail_z_rate(j, self.io.x[j], order);
            }
        }
        Ok(Status::Ok)
    }
    fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        _knowns: &[u32],
        _dv_known: &[f64],
        _dv_unknown: &mut [f64],
    ) -> Res {
        // Nothing asked, nothing to refuse (the call sequence was checked).
        if unknowns.is_empty() {
            return Ok(Status::Ok);
        }
        Err(fail!(
            self.core,
            "@GetDirectionalDerivative: RailTrack provides no directional derivatives \
             (providesDirectionalDerivative = false)"
        ))
    }
}

/// RailTrack is Co-Simulation only: the registry never instantiates it for Model Exchange,
/// so these are not reached; each refuses with the reason all the same.
impl ContinuousTime for Instance {
    fn n_states(&self) -> usize {
        0
    }
    fn n_event_indicators(&self) -> usize {
        0
    }
    fn time_changed(&mut self) {}
    fn states(&mut self, _x: &mut [f64]) -> Res {
        self.no_model_exchange()
    }
    fn set_states(&mut self, _x: &[f64]) -> Res {
        self.no_model_exchange()
    }
    fn derivatives(&mut self, _dx: &mut [f64]) -> Res {
        self.no_model_exchange()
    }
    fn nominals(&self, _x: &mut [f64]) {}
    fn event_indicators(&mut self, _z: &mut [f64]) -> Res {
        self.no_model_exchange()
    }
    fn update_discrete_states(&mut self) -> Res {
        self.no_model_exchange()
    }
}

impl Snapshots for Instance {
    fn empty_state(&self) -> StateData {
        StateData::Track(Box::new(Snapshot::empty()))
    }
    fn fill_state(&mut self, s: &mut StateData) -> Res {
        if !matches!(s, StateData::Track(_)) {
            *s = self.empty_state();
        }
        match s {
            StateData::Track(snap) => self.fill_snapshot(snap),
            _ => Err(Failure),
        }
    }
    fn restore(&mut self, s: &StateData) -> Res {
        match s {
            StateData::Track(snap) => self.restore_snapshot(snap),
            other => self
                .core
                .foreign_state(other.model_identifier(), super::MODEL_IDENTIFIER),
        }
    }
    fn deserialize_state(&self, bytes: &[u8]) -> Result<StateData, String> {
        Snapshot::deserialize(bytes).map(|s| StateData::Track(Box::new(s)))
    }
}
