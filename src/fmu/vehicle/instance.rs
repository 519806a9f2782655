//! One RailVehicle instance: the parameters, the exact discrete-time simulation and FMU
//! states, on the shared [`Core`] (call-sequence state machine, logging). Safe Rust only;
//! the editions reach it through [`crate::fmu::faces`].
//!
//! # What a communication step computes
//!
//! The model is linear, M q̈ + C q̇ + K q = K_u u + C_u u̇, in the state
//! x = [q; q̇ − M⁻¹C_u u] of [`crate::linear::statespace`]. `DoStep(t, h)` advances x
//! *exactly* (matrix exponential, cached per step size) under the input
//!
//! * **held** over the step, u(t + τ) = u(t) (the FMI default), or
//! * **linear** over the step, u(t + τ) = u(t) + τ·u̇, when `SetRealInputDerivatives` gave
//!   first derivatives (order 1) for this step; they are reset to 0 after each step.
//!
//! With `irregularity_source = 1` the inputs `eta[j]` are ignored: wheelset j sees
//! η(V·t + s_j) of one seeded realisation of the spectrum, and its exact rate V·dη/dx at the
//! start of the step is used as the input derivative (so the dampers of the rigid track see it).
//!
//! # The external track (`track_model = 5`) and the wheel loads
//!
//! On the external track the far end of wheelset j's Hertz contact is u_j = η_j + rail_z_j
//! (values and input derivatives add), `rail_z` coming from another model (a track or bridge
//! FMU). In track models 1–4 the rail is part of this model, so a non-zero `rail_z` (or
//! derivative) makes the next `DoStep` fail before anything changes. On every track
//! `wheel_load[j]` = Q_j0 + `contact_force[j]`, Q_j0 the static load of the model's own
//! equilibrium under gravity ([`crate::model::Model::static_wheel_loads`]); `contact_lost[j]` is
//! `wheel_load[j] < 0` after the last step — the linear contact is then in tension, which a
//! real wheel cannot be: the onset is logged as a warning (the step returns OK)
//! (the simulation goes on, linearly). `x_wheelset[j]` = x_start + V·t − (s_1 − s_j).
//!
//! # Outputs at a communication point, and inputs set there
//!
//! At the end of each step the outputs are computed from the new state and the input that was
//! used *over that step*, evaluated at its end (u + h·u̇, or the held u), and stored in a
//! buffer that `GetReal` reads. An input set at the new communication point acts over the
//! *next* step, and it also feeds through to the outputs now, as `ModelStructure/Outputs`
//! declares and Model Exchange does: the next `GetReal` computes y = C_x·x + D_u·u + D_u̇·u̇
//! with the new value in u (u̇ the step's at its end; `Instance::feed_through`), and
//! `GetDirectionalDerivative` gives the same partials as Model Exchange (with respect to the
//! inputs and the states). With the inputs as the step left them the step's own outputs are
//! read, bit for bit. The carbody accelerations depend on no input (the carbody is not
//! directly coupled to the track); the contact forces and wheel loads do.
//!
//! At `ExitInitializationMode` the state starts in **static equilibrium** with the inputs
//! at the start time (K q = K_u u, q̇ = 0), and the outputs are computed from it. During
//! initialisation mode the outputs do depend on the inputs and the parameters (no
//! `dependencies` attribute in `InitialUnknowns`); there `GetDirectionalDerivative`
//! returns ∂y₀/∂u₀ of that equilibrium.
//!
//! # Allocation
//!
//! `DoStep`, `SetReal` and `GetReal` do not allocate after initialisation, with two
//! documented exceptions: the first step with a new step size computes and caches its
//! discretisation (an LRU of `DISCRETE_CACHE` (8) entries keyed by the bits of h; masters that
//! compute communication points as t₀ + n·h produce a few step sizes that differ in the last
//! bits: fmpy's 10 000 steps of 1 ms use 13, i.e. 13 discretisations), and a call trace
//! (`logCalls`) formats into a preallocated buffer. Error messages also use that buffer. The model is built (and allocates) at
//! `ExitInitializationMode`, or when an output is read during initialisation mode.
//!

use super::outputs::{GATHER_LEN, IN_ORDER};
use super::rates::InputJet;
use super::settings::{Inputs, Settings};
use super::simulation::{Simulation, REPEAT_MAX};
use super::snapshot::Snapshot;
use super::variables::{variables, IntParam, VarKind, N_OUT, OUT_CONTACT};
use crate::fmu::base::Status;
use crate::fmu::base::{fail, Call, Core, Failure, Interface, Mode, Res};
use crate::fmu::faces::{Derivatives, DiscreteStep, ModelInstance, Snapshots, Variables};
use crate::fmu::log::Category;
use crate::fmu::log::LogTarget;
use crate::fmu::state::StateData;
use crate::fmu::variable::VarIndex;
use crate::model::N_INPUTS;
use std::ffi::c_char;
use std::ffi::{CStr, CString};
use std::fmt;

/// One FMU instance.
pub struct Instance {
    /// Logger, call-sequence state, time.
    pub(crate) core: Core,
    /// The variable table, indexed by value reference.
    pub(super) vars: VarIndex<VarKind>,
    pub(super) settings: Settings,
    pub(super) io: Inputs,
    pub(super) outputs: [f64; N_OUT],
    /// `contact_lost[j]` at the end of the last step (or at initialisation; Model Exchange:
    /// at the last event).
    pub(super) contact_lost: [bool; N_INPUTS],
    pub(super) sim: Option<Box<Simulation>>,
    /// Model Exchange: the time, states or inputs changed since `outputs` were computed.
    pub(super) stale: bool,
    /// [`SLOW_STEP_KNOB`] was set at instantiation.
    slow_step: bool,
    /// The fast path of `GetReal` / `SetReal`, indexed by value reference (up to the
    /// last output): output index + 1 of an `Output`, `eta` index + 1 of an `Input` (as
    /// `0x80 | j`), 0 for anything else (the general path).
    pub(super) fast_vr: Vec<u8>,
}

/// [`Instance::fast_vr`] of a variable table.
fn fast_vr_table(vars: &VarIndex<VarKind>) -> Vec<u8> {
    let mut t = Vec::new();
    for v in vars.table() {
        let code = match v.kind {
            VarKind::Output(i) => u8::try_from(i + 1).ok().filter(|c| *c < 0x80),
            VarKind::Input(j) => u8::try_from(j).ok().filter(|c| *c < 0x7f).map(|c| 0x80 | c),
            _ => None,
        };
        if let Some(code) = code {
            let vr = v.vr as usize;
            if t.len() <= vr {
                t.resize(vr + 1, 0);
            }
            t[vr] = code;
        }
    }
    t
}

/// Environment variable for the step-cost guard (`tests/step_cost.rs`): when it is set as an
/// instance is created, that instance's `DoStep` recomputes ‖[A B]‖₁ on every step, the
/// cost issue 16 removed, so that the guard can be shown to catch it. Read once, in
/// [`Instance::new`]; unset, a step pays one predictable branch.
pub const SLOW_STEP_KNOB: &str = "RAILVIB_TEST_SLOW_STEP";

impl Instance {
    /// A new Co-Simulation instance in state Instantiated with the default parameters (seed
    /// 001, rigid track, inputs as the irregularity source).
    pub fn new(name: CString, target: Box<dyn LogTarget>, logging_on: bool) -> Self {
        Self::with_interface(Interface::CoSimulation, name, target, logging_on)
    }

    /// A new instance for the interface, in state Instantiated with the default parameters.
    pub fn with_interface(
        interface: Interface,
        name: CString,
        target: Box<dyn LogTarget>,
        logging_on: bool,
    ) -> Self {
        let vars = VarIndex::new(variables());
        Instance {
            core: Core::new(interface, name, target, logging_on),
            stale: true,
            fast_vr: fast_vr_table(&vars),
            vars,
            settings: Settings::default(),
            io: Inputs::default(),
            outputs: [0.0; N_OUT],
            contact_lost: [false; N_INPUTS],
            sim: None,
            slow_step: std::env::var_os(SLOW_STEP_KNOB).is_some(),
        }
    }

    /// Number of discretisations computed so far (tests).
    #[cfg(test)]
    pub(crate) fn cache_misses(&self) -> usize {
        self.sim.as_ref().map_or(0, |s| s.cache.misses)
    }

    /// Builds the simulation if it is missing or the parameters changed.
    fn ensure_sim(&mut self, f: Call) -> Result<(), Failure> {
        let fingerprint = self.settings.fingerprint();
        if self
            .sim
            .as_ref()
            .is_some_and(|s| s.fingerprint == fingerprint)
        {
            return Ok(());
        }
        match Simulation::build(&self.settings) {
            Ok(sim) => {
                self.sim = Some(Box::new(sim));
                Ok(())
            }
            Err(msg) => {
                self.sim = None;
                Err(fail!(self.core, "{}: {msg}", f.name()))
            }
        }
    }

    /// Static equilibrium at the start time and the initial outputs (and contact flags).
    pub(super) fn initial_state(&mut self, f: Call) -> Result<(), Failure> {
        self.ensure_sim(f)?;
        let me = self.core.interface() == Interface::ModelExchange;
        if let Some(sim) = self.sim.as_mut() {
            let (u, du, ddu) = if me {
                let (u, du) = sim.input_now(self.core.time, &self.io);
                (u, du, [0.0; N_INPUTS])
            } else {
                sim.input_at(self.core.time, &self.io)
            };
            sim.equilibrium(&u, &du, &mut self.outputs);
            sim.last = InputJet { u, du, ddu };
            for j in 0..N_INPUTS {
                self.contact_lost[j] = sim.static_loads[j] + self.outputs[OUT_CONTACT + j] < 0.0;
            }
        }
        Ok(())
    }

    /// `wheel_load[j]` = Q_j0 + contact force (N); the contact force alone while no model is
    /// built.
    pub(super) fn wheel_load(&self, j: usize) -> f64 {
        self.sim.as_ref().map_or(0.0, |s| s.static_loads[j]) + self.output(OUT_CONTACT + j)
    }

    /// Output `i` (index into [`N_OUT`]): the last step's, read from its map buffer, or the
    /// instance's `outputs`.
    #[inline(always)]
    pub(super) fn output(&self, i: usize) -> f64 {
        let (src, index) = self.output_source();
        src[usize::from(index[i])]
    }

    /// Where the outputs are: the last step's map buffer and the output's place in it, or the
    /// instance's `outputs` in order.
    #[inline(always)]
    pub(super) fn output_source(&self) -> (&[f64], &[u8; GATHER_LEN]) {
        match self.sim.as_deref() {
            Some(s) if s.outputs_in_map => {
                let (map, gather) = s.step_outputs();
                (map, gather)
            }
            _ => (&self.outputs, &IN_ORDER),
        }
    }

    /// Remembers a request of outputs only, as places in the map buffer (see
    /// [`Simulation::repeat`]); requests longer than [`REPEAT_MAX`] are not kept.
    pub(super) fn remember_request(&mut self, vrs: &[u32]) {
        let Some(sim) = self.sim.as_deref_mut() else {
            return;
        };
        if vrs.len() > REPEAT_MAX || vrs == &sim.repeat.vrs[..] {
            return;
        }
        sim.repeat.vrs.clear();
        sim.repeat.places.clear();
        for &vr in vrs {
            match self.fast_vr.get(vr as usize) {
                Some(&code) if (1..0x80).contains(&code) => {
                    sim.repeat.vrs.push(vr);
                    sim.repeat.places.push(sim.gather[usize::from(code - 1)]);
                }
                _ => {
                    sim.repeat.vrs.clear();
                    sim.repeat.places.clear();
                    return;
                }
            }
        }
    }

    /// Co-Simulation: the communication point is here, with the instance's inputs and
    /// outputs as they are (after initialisation and a restored FMU state).
    fn point_here(&mut self) {
        let cs = self.core.interface() == Interface::CoSimulation;
        if let Some(sim) = self.sim.as_deref_mut() {
            let p = &mut sim.point;
            p.valid = cs && self.core.state == Mode::StepMode;
            p.set = [self.io.eta, self.io.rail_z];
            p.at = p.set;
            p.u = sim.last.u;
            p.du = sim.last.du;
            p.in_map = sim.outputs_in_map;
            p.base = self.outputs;
            p.fed = false;
        }
    }

    /// Co-Simulation at a communication point: the outputs with the inputs as they are now
    /// (direct feedthrough, as `<Outputs>` declares). An input the importer set after the
    /// outputs were computed replaces its value at the point in u, and y = C_x·x + D_u·u +
    /// D_u̇·u̇ is computed again (u̇ the step's at its end); with every input as it was, the
    /// point's own outputs stand, bit for bit (the map buffer of the step is not touched).
    /// The internal generator ignores `eta`, track models 1–4 `rail_z`.
    pub(super) fn feed_through(&mut self) {
        self.stale = false;
        let Some(sim) = self.sim.as_deref_mut() else {
            return;
        };
        let p = sim.point;
        if !p.valid {
            return;
        }
        let mut u = p.u;
        let mut moved = false;
        let mut feed = |now: &[f64; N_INPUTS], k: usize| {
            for j in 0..N_INPUTS {
                if now[j].to_bits() != p.set[k][j].to_bits() {
                    u[j] += now[j] - p.at[k][j];
                    moved = true;
                }
            }
        };
        if sim.generator.is_none() {
            feed(&self.io.eta, 0);
        }
        if sim.external {
            feed(&self.io.rail_z, 1);
        }
        if moved {
            sim.compute_outputs(&u, &p.du, &mut self.outputs);
            sim.last.u = u;
            sim.point.fed = true;
        } else if p.fed {
            if p.in_map {
                sim.outputs_in_map = true;
            } else {
                self.outputs = p.base;
            }
            sim.last.u = p.u;
            sim.point.fed = false;
        }
    }

    /// Copies the last step's outputs into `outputs` (before they are saved as a whole).
    fn settle_outputs(&mut self) {
        if let Some(s) = self.sim.as_deref_mut() {
            if s.outputs_in_map {
                s.gather_outputs(&mut self.outputs);
                s.outputs_in_map = false;
            }
        }
    }

    /// `x_wheelset[j]` = x_start + V·t − (s_1 − s_j) (m), at the instance's time.
    pub(super) fn x_wheelset(&self, j: usize) -> f64 {
        let s = self.settings.params.wheelset_positions();
        self.settings.x_start + self.settings.speed * self.core.time - (s[0] - s[j])
    }

    /// Updates `contact_lost` from the wheel loads and logs the onset of each loss, with
    /// status Warning under `logStatusWarning`. The call that finds it still returns OK: the
    /// linear model's results go on being the linear model's, a master that stops on a
    /// Warning (OMSimulator does) would lose the rest of the passage, and `contact_lost[j]`
    /// says it to any master that reads it.
    pub(super) fn update_contact(&mut self, when: fmt::Arguments<'_>) -> Status {
        let status = Status::Ok;
        let loads: [f64; N_INPUTS] = std::array::from_fn(|j| self.wheel_load(j));
        // One test for the common case: every wheel in contact before and after.
        if loads.iter().all(|&q| q >= 0.0) && self.contact_lost == [false; N_INPUTS] {
            return status;
        }
        for (j, &q) in loads.iter().enumerate() {
            let lost = q < 0.0;
            if lost && !self.contact_lost[j] {
                let x = self.x_wheelset(j);
                self.core.log.log(
                    Status::Warning,
                    Category::Warning,
                    format_args!(
                        "contact lost: wheelset {} {when} (t = {}, x_wheelset = {x} m): \
                         wheel_load = {q} N < 0, the linear contact carries a tensile force and \
                         the results are not physical (contact_lost[{}] = true)",
                        j + 1,
                        self.core.time,
                        j + 1
                    ),
                );
            }
            self.contact_lost[j] = lost;
        }
        status
    }

    /// `ExitInitializationMode`: validates the parameters, builds the model, starts in
    /// static equilibrium (Warning if a wheel load is tensile there).
    pub fn exit_initialization_mode(&mut self) -> Res {
        self.core.trace(format_args!("@ExitInitializationMode()"));
        self.initial_state(Call::ExitInitializationMode)?;
        self.core.state = self.core.initialized_state();
        self.stale = false;
        self.point_here();
        self.contact_lost = [false; N_INPUTS];
        Ok(self.update_contact(format_args!("in the initial static equilibrium")))
    }

    /// `Reset`: back to Instantiated with the default parameters (the logging switches are
    /// kept).
    pub fn reset(&mut self) -> Res {
        self.core.trace(format_args!("@Reset()"));
        self.core.state = Mode::Instantiated;
        self.settings = Settings::default();
        self.sim = None;
        self.core.start_time = 0.0;
        self.core.time = 0.0;
        self.io = Inputs::default();
        self.outputs = [0.0; N_OUT];
        self.contact_lost = [false; N_INPUTS];
        self.stale = true;
        Ok(Status::Ok)
    }

    /// `SetRealInputDerivatives`: first (order 1) and second (order 2) derivatives of
    /// inputs at the start of the next step, which then integrates the input
    /// u + τu̇ + τ²ü/2 exactly; a higher order is ignored with Warning.
    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Res {
        self.core.trace(format_args!(
            "@SetRealInputDerivatives(nvr = {})",
            vrs.len()
        ));
        let mut status = Status::Ok;
        for ((&vr, &order), &x) in vrs.iter().zip(orders.iter()).zip(values.iter()) {
            let kind = self.vars.kind_of(vr);
            if !matches!(
                kind,
                Some(VarKind::Input(_) | VarKind::RailZ(_) | VarKind::EtaRate(_))
            ) {
                return Err(fail!(
                    self.core,
                    "@SetRealInputDerivatives: value reference {vr} is not a Real input"
                ));
            }
            let name = self.vars.name(vr);
            let order = self
                .core
                .input_derivative_order(name, order, x, &mut status)?;
            match (kind, order) {
                (Some(VarKind::Input(j)), Some(1)) => self.io.eta_der[j] = x,
                (Some(VarKind::RailZ(j)), Some(1)) => self.io.rail_z_der[j] = x,
                (Some(VarKind::Input(j)), Some(2)) => self.io.eta_der2[j] = x,
                (Some(VarKind::RailZ(j)), Some(2)) => self.io.rail_z_der2[j] = x,
                // eta_rate is itself eta's rate over the step: its derivatives are accepted
                // (a master passes them for every continuous input) and not used.
                _ => {}
            }
        }
        Ok(status)
    }

    /// The input derivatives set for the next step: `GetRealInputDerivatives`, FMI 3.0's
    /// `fmi3GetFloat64` of `der(eta)`, `der(rail_z)` and their second derivatives.
    pub fn get_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Res {
        for ((&vr, &order), out) in vrs.iter().zip(orders.iter()).zip(values.iter_mut()) {
            *out = match (self.vars.kind_of(vr), order) {
                (Some(VarKind::Input(j)), 1) => self.io.eta_der[j],
                (Some(VarKind::RailZ(j)), 1) => self.io.rail_z_der[j],
                (Some(VarKind::Input(j)), 2) => self.io.eta_der2[j],
                (Some(VarKind::RailZ(j)), 2) => self.io.rail_z_der2[j],
                (Some(VarKind::EtaRate(_)), 1 | 2) => 0.0,
                _ => {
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

    /// `DoStep`: one exact step of size h from the current communication point.
    pub fn do_step(&mut self, t: f64, h: f64) -> Res {
        self.core.check_step(t, h)?;
        // One branch while rail_z and its derivative are 0 (±0), the search only if not.
        let io = &self.io;
        let rail = || {
            io.rail_z
                .iter()
                .chain(&io.rail_z_der)
                .chain(&io.rail_z_der2)
        };
        let rail_bits = rail().fold(0u64, |a, r| a | (r.to_bits() << 1));
        if rail_bits != 0 && !self.sim.as_ref().is_some_and(|s| s.external) {
            if let Some((k, &value)) = rail().enumerate().find(|&(_, &r)| r != 0.0) {
                let what = [
                    "rail_z",
                    "the derivative of rail_z",
                    "the second derivative of rail_z",
                ];
                let (what, j) = (what[k / N_INPUTS], k % N_INPUTS);
                let code = self.settings.ints[IntParam::TrackModel as usize];
                return Err(fail!(
                    self.core,
                    "@DoStep: {what}[{}] = {value} is not 0, but track_model = {code} does not \
                     use the rail inputs: rail_z[j] is the rail displacement of the external \
                     track, track_model = 5 (set track_model = 5 to couple a track or bridge \
                     model, or keep rail_z = 0); the step was not made, the state before it is kept",
                    j + 1
                ));
            }
        }
        let Some(sim) = self.sim.as_mut() else {
            return Err(fail!(
                self.core,
                "@DoStep: internal: no model in state StepComplete"
            ));
        };
        if self.slow_step && h > std::hint::black_box(sim.ss.max_step()) {
            return Err(fail!(
                self.core,
                "@DoStep: {SLOW_STEP_KNOB}: step too large"
            ));
        }
        let (u, du, ddu, u_end, du_end) = sim.step_input(t, h, &self.io);
        let Some(d) = sim.cache.get(&sim.ss, &sim.sparse_out.dense_m, h) else {
            return Err(fail!(
                self.core,
                "@DoStep: communicationStepSize = {h:e} s is too large to discretise (at most \
                 {:e} s for this model: the matrix exponential would not finish); the state \
                 before the step is kept",
                sim.ss.max_step()
            ));
        };
        let rows = sim.nx + d.output_rows();
        let back = 1 - sim.front;
        let [m0, m1] = &mut *sim.maps;
        let (from, to) = if back == 1 { (m0, m1) } else { (m1, m0) };
        let finite = d.map(&from[..sim.nx], &u, &du, &ddu, &mut to[..rows]);
        // The input's value and rate at the end of the step, for the outputs that copy them.
        if !(sim.finish_map(&u_end, &du_end) && finite) {
            // An overflow (a step size whose exact discretisation does not exist in double
            // precision, e.g. h = 1e100 s, or inputs near the largest double): refuse the step
            // rather than go on with NaN; the state is not changed yet.
            return Err(fail!(
                self.core,
                "@DoStep: the step from t = {t} with communicationStepSize = {h} overflows \
                 (the new state or outputs would not be finite numbers): the step size or the \
                 inputs are too large; the state before the step is kept"
            ));
        }
        sim.front = back;
        sim.outputs_in_map = true;
        // For GetRealOutputDerivatives: the step's input at its end. With the generator, ü
        // keeps only the given part (the rail's, on the external track): the generator's η̈
        // and η⃛ at the end are added exactly when the derivatives are asked for.
        let ddu_given = match (sim.generator.is_some(), sim.external) {
            (false, _) => ddu,
            (true, true) => self.io.rail_z_der2,
            (true, false) => [0.0; N_INPUTS],
        };
        sim.last = InputJet {
            u: u_end,
            du: du_end,
            ddu: ddu_given,
        };
        // The communication point the outputs are of, for an input set there (feedthrough):
        // the inputs as set, their values at the step's end, the model's input there.
        let io = &self.io;
        let end = |v: &[f64; N_INPUTS], d: &[f64; N_INPUTS], dd: &[f64; N_INPUTS]| {
            std::array::from_fn(|j| v[j] + h * (d[j] + 0.5 * h * dd[j]))
        };
        let p = &mut sim.point;
        p.valid = true;
        p.set = [io.eta, io.rail_z];
        p.at = [
            end(&io.eta, &io.eta_der, &io.eta_der2),
            end(&io.rail_z, &io.rail_z_der, &io.rail_z_der2),
        ];
        p.u = u_end;
        p.du = du_end;
        p.in_map = true;
        p.fed = false;
        self.core.time = t + h;
        if !self.core.hold_input_derivatives {
            self.io.eta_der = [0.0; N_INPUTS];
            self.io.rail_z_der = [0.0; N_INPUTS];
            self.io.eta_der2 = [0.0; N_INPUTS];
            self.io.rail_z_der2 = [0.0; N_INPUTS];
        }
        // The common case in four comparisons, without going through the output table.
        if self.contact_lost == [false; N_INPUTS] && sim.all_in_contact() {
            return Ok(Status::Ok);
        }
        Ok(self.update_contact(format_args!("in the step from t = {t}")))
    }

    /// `GetRealOutputDerivatives`: the exact first or second time derivative of Real
    /// outputs at the current communication point ([`super::rates`]): of the output buffer
    /// along the input the outputs were computed with; `wheel_load[j]` has those of
    /// `contact_force[j]`, `x_wheelset[j]` the speed and 0. Computed only when asked for.
    pub fn output_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &mut [f64]) -> Res {
        self.core.trace(format_args!(
            "@GetRealOutputDerivatives(nvr = {})",
            vrs.len()
        ));
        for (&vr, &order) in vrs.iter().zip(orders) {
            if !matches!(
                self.vars.kind_of(vr),
                Some(VarKind::Output(_) | VarKind::WheelLoad(_) | VarKind::XWheelset(_))
            ) {
                return Err(fail!(
                    self.core,
                    "@GetRealOutputDerivatives: {} (value reference {vr}) is not a Real output",
                    self.vars.name(vr)
                ));
            }
            self.core
                .check_output_derivative_order(order, self.vars.name(vr))?;
        }
        if self.stale && self.core.state == Mode::StepMode {
            self.feed_through();
        }
        let Some(sim) = self.sim.as_mut() else {
            return Err(fail!(
                self.core,
                "@GetRealOutputDerivatives: the instance has no model (it failed before \
                 initialisation ended)"
            ));
        };
        // The input jet the outputs were computed with; the generator's part of ü and u⃛ at
        // this time, exactly.
        let mut jet = sim.last;
        let mut dddu = [0.0; N_INPUTS];
        if let Some(g) = sim.generator.as_ref() {
            for ((ddu, d3), &s) in jet.ddu.iter_mut().zip(&mut dddu).zip(&sim.positions) {
                let d = g.jet(self.core.time, s);
                *ddu += d[2];
                *d3 = d[3];
            }
        }
        // Each order is computed once per call, and only if asked for.
        let mut rates: [Option<[f64; N_OUT]>; 2] = [None, None];
        for ((&vr, &order), v) in vrs.iter().zip(orders).zip(values.iter_mut()) {
            let i = match self.vars.kind_of(vr) {
                Some(VarKind::Output(i)) => i,
                Some(VarKind::WheelLoad(j)) => OUT_CONTACT + j,
                _ => {
                    *v = if order == 1 { self.settings.speed } else { 0.0 };
                    continue;
                }
            };
            let k = (order - 1) as usize;
            let r = rates[k].get_or_insert_with(|| {
                let mut out = [0.0; N_OUT];
                let x = &sim.maps[sim.front][..sim.nx];
                sim.rates
                    .compute(order, x, &jet, &dddu, &sim.sparse_out, &mut out);
                out
            });
            *v = r[i];
        }
        Ok(Status::Ok)
    }

    /// `GetDirectionalDerivative`. In initialisation mode (unknowns Real outputs, knowns
    /// inputs): ∂y₀/∂u₀ of the static equilibrium (`wheel_load` as `contact_force`,
    /// `x_wheelset` 0; `rail_z` as `eta` on the external track, else 0), and ∂y₀/∂`eta_rate`
    /// = D_u̇ (the dampers on the rail; 0 where a non-zero der(eta) replaces it); 0 with the
    /// internal generator (inputs `eta` and `eta_rate` ignored). Afterwards, in both interfaces, the partials of the
    /// outputs and state derivatives with respect to the states and inputs
    /// (`me_directional_derivative`; Co-Simulation's outputs feed through the inputs set at a
    /// communication point; `eta_rate` feeds through in Model Exchange only, Co-Simulation
    /// uses it over the next step).
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Res {
        // After initialisation both interfaces have the same partials of the outputs and
        // state derivatives with respect to the states and inputs (Co-Simulation at its
        // communication point, where the outputs feed through the inputs: `feed_through`).
        if self.core.continuous_outputs()
            || (self.core.interface() == Interface::CoSimulation
                && matches!(self.core.state, Mode::StepMode | Mode::Terminated))
        {
            return self.me_directional_derivative(unknowns, knowns, dv_known, dv_unknown);
        }
        for &vr in unknowns {
            if !matches!(
                self.vars.kind_of(vr),
                Some(VarKind::Output(_) | VarKind::WheelLoad(_) | VarKind::XWheelset(_))
            ) {
                return Err(fail!(
                    self.core,
                    "@GetDirectionalDerivative: unknown {} (value reference {vr}) is not a Real output",
                    self.vars.name(vr)
                ));
            }
        }
        for &vr in knowns {
            if !matches!(
                self.vars.kind_of(vr),
                Some(VarKind::Input(_) | VarKind::RailZ(_) | VarKind::EtaRate(_))
            ) {
                return Err(fail!(
                    self.core,
                    "@GetDirectionalDerivative: known {} (value reference {vr}) is not an input; \
                     derivatives are provided with respect to the inputs eta[j], eta_rate[j] and \
                     rail_z[j] only",
                    self.vars.name(vr)
                ));
            }
        }
        dv_unknown.iter_mut().for_each(|d| *d = 0.0);
        if self.core.state != Mode::InitializationMode {
            return Ok(Status::Ok);
        }
        self.ensure_sim(Call::GetDirectionalDerivative)?;
        let Some(sim) = self.sim.as_ref() else {
            return Ok(Status::Ok);
        };
        for (&u, d) in unknowns.iter().zip(dv_unknown.iter_mut()) {
            let i = match self.vars.kind_of(u) {
                Some(VarKind::Output(i)) => i,
                Some(VarKind::WheelLoad(j)) => OUT_CONTACT + j,
                _ => continue,
            };
            for (&k, &dk) in knowns.iter().zip(dv_known.iter()) {
                match self.vars.kind_of(k) {
                    Some(VarKind::Input(j)) if sim.generator.is_none() => {
                        *d += sim.init_jacobian[(i, j)] * dk;
                    }
                    Some(VarKind::RailZ(j)) if sim.external => {
                        *d += sim.init_jacobian[(i, j)] * dk;
                    }
                    // The equilibrium's rate input (`Simulation::input_at`): eta_rate where
                    // der(eta) is 0.
                    Some(VarKind::EtaRate(j))
                        if sim.generator.is_none() && self.io.eta_der[j] == 0.0 =>
                    {
                        *d += sim.out_map.ddu[(i, j)] * dk;
                    }
                    _ => {}
                }
            }
        }
        Ok(Status::Ok)
    }

    /// Writes everything that determines the future into `s` (reusing its memory).
    fn fill_snapshot(&mut self, s: &mut Snapshot) -> Res {
        self.core.trace(format_args!("@GetFMUstate()"));
        s.machine = self.core.state;
        s.settings.clone_from(&self.settings);
        s.fingerprint = self.settings.fingerprint();
        s.start_time = self.core.start_time;
        s.time = self.core.time;
        s.io = self.io;
        self.settle_outputs();
        s.outputs = self.outputs;
        s.contact_lost = self.contact_lost;
        s.x.clear();
        s.last = InputJet::default();
        // In Error the state vector is kept if there is a model: it is the one the instance
        // had when the call failed (failing calls leave it unchanged).
        if self.core.state.has_model_state() {
            if let Some(sim) = self
                .sim
                .as_ref()
                .filter(|sim| sim.fingerprint == s.fingerprint)
            {
                s.x.extend_from_slice(sim.x());
                s.last = sim.last;
            }
        }
        Ok(Status::Ok)
    }

    /// `SetFMUstate`. The snapshot is everything needed to continue, its parameters
    /// included: they are adopted whatever this instance's own parameters are, and the model
    /// is rebuilt from them when they differ (the GUID and the layout version were checked
    /// when the state was made or deserialized). A state taken after initialisation brings
    /// its state vector; one taken in Error restores into Error (for debugging, as FMI 2.0
    /// allows). If the snapshot's parameters do not build a model (only a crafted blob can
    /// have such), or its state vector does not fit the model, it is refused and the
    /// instance's data are left as they were.
    fn restore_snapshot(&mut self, s: &Snapshot) -> Res {
        let with_model = self.core.snapshot_has_model(s.machine, !s.x.is_empty())?;
        if self.settings.fingerprint() != s.fingerprint {
            let diff = s.settings.first_difference(&self.settings);
            self.core.trace_adopted_parameters(&diff);
        }
        // Build the snapshot's model (unless this instance has it already) before anything
        // changes, so that a refusal leaves the instance's data as they were.
        if with_model {
            let reuse = self
                .sim
                .as_ref()
                .is_some_and(|sim| sim.fingerprint == s.fingerprint);
            let mut built = None;
            if !reuse {
                match Simulation::build(&s.settings) {
                    Ok(sim) => built = Some(Box::new(sim)),
                    Err(msg) => {
                        return Err(fail!(
                            self.core,
                            "@SetFMUstate: the FMU state's parameters do not build a model: {msg}"
                        ))
                    }
                }
            }
            let n = built.as_ref().or(self.sim.as_ref()).map_or(0, |sim| sim.nx);
            if n != s.x.len() {
                let len = s.x.len();
                return Err(fail!(
                    self.core,
                    "@SetFMUstate: the FMU state has {len} state variables, the model {n}"
                ));
            }
            if built.is_some() {
                self.sim = built;
            }
            if let Some(sim) = self.sim.as_mut() {
                sim.x_mut().copy_from_slice(&s.x);
                sim.last = s.last;
            }
        } else if s.machine == Mode::Error {
            self.sim = None;
        }
        self.settings.clone_from(&s.settings);
        self.core.adopt(s.machine, s.start_time, s.time);
        self.io = s.io;
        self.outputs = s.outputs;
        if let Some(sim) = self.sim.as_deref_mut() {
            sim.outputs_in_map = false;
        }
        self.contact_lost = s.contact_lost;
        self.stale = true;
        self.point_here();
        Ok(Status::Ok)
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
        Instance::exit_initialization_mode(self)
    }
    fn reset(&mut self) -> Res {
        Instance::reset(self)
    }
}

impl Variables for Instance {
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Res {
        Instance::get_real(self, vrs, values)
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Res {
        Instance::set_real(self, vrs, values)
    }
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Res {
        Instance::get_integer(self, vrs, values)
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Res {
        Instance::set_integer(self, vrs, values)
    }
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Res {
        Instance::get_boolean(self, vrs, values)
    }
    fn set_boolean(&mut self, vrs: &[u32], _values: &[bool]) -> Res {
        Instance::set_boolean(self, vrs)
    }
    fn get_string(&mut self, vrs: &[u32], values: &mut [*const c_char]) -> Res {
        Instance::get_string(self, vrs, values)
    }
    fn set_string(&mut self, vrs: &[u32], values: &[Option<&CStr>]) -> Res {
        Instance::set_string(self, vrs, values)
    }
}

impl DiscreteStep for Instance {
    fn set_real_input_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &[f64]) -> Res {
        Instance::set_real_input_derivatives(self, vrs, orders, values)
    }
    fn get_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Res {
        Instance::get_real_input_derivatives(self, vrs, orders, values)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Res {
        Instance::do_step(self, t, h)
    }
}

impl Derivatives for Instance {
    fn output_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &mut [f64]) -> Res {
        Instance::output_derivatives(self, vrs, orders, values)
    }
    fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Res {
        Instance::directional_derivative(self, unknowns, knowns, dv_known, dv_unknown)
    }
}

impl Snapshots for Instance {
    fn empty_state(&self) -> StateData {
        StateData::Vehicle(Box::new(Snapshot::empty()))
    }
    fn fill_state(&mut self, s: &mut StateData) -> Res {
        if !matches!(s, StateData::Vehicle(_)) {
            *s = self.empty_state();
        }
        match s {
            StateData::Vehicle(snap) => self.fill_snapshot(snap),
            _ => Err(Failure),
        }
    }
    fn restore(&mut self, s: &StateData) -> Res {
        match s {
            StateData::Vehicle(snap) => self.restore_snapshot(snap),
            other => self
                .core
                .foreign_state(other.model_identifier(), super::MODEL_IDENTIFIER),
        }
    }
    fn deserialize_state(&self, bytes: &[u8]) -> Result<StateData, String> {
        Snapshot::deserialize(bytes).map(|s| StateData::Vehicle(Box::new(s)))
    }
}
