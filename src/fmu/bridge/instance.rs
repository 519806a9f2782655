//! One RailBridge instance: the parameters, the exact modal step ([`crate::bridge`]) and FMU
//! states, on the shared [`Core`] (call-sequence state machine, logging). Safe Rust only;
//! the editions reach it through [`crate::fmu::faces`].
//!
//! # What a communication step computes
//!
//! `DoStep(t, h)` advances every mode exactly (a 2×2 matrix exponential per mode, cached per
//! step size) under the modal force p_n(t + τ) = p_n + τ·ṗ_n, linear over the step, with
//! p_n = −(2/(μL))·Σ_j sin(nπx_j/L)·F_j. The line is the chord between the modal forces of
//! the inputs at the step start and of the inputs extrapolated to its end with the first
//! derivatives of `x_load` and `force` that `SetRealInputDerivatives` gave for this step
//! (x_j + h·ẋ_j, F_j + h·Ḟ_j); without derivatives the force is held (they are reset to 0
//! after each step). The chord rather than the tangent ṗ at the start keeps a load that
//! crosses a support during the step from acting beyond it.
//! A load off the span (x < 0 or x > L) acts on nothing.
//!
//! With `track_layer` = 1 the loads act on the ballasted track on the deck and on both
//! approaches instead, stepped by Newmark's rule in ⌈h/`h_max`⌉ internal steps
//! ([`super::layer`]); Model Exchange refuses it.
//!
//! # Outputs at a communication point
//!
//! At the end of the step the outputs are computed from the new modal state and the input
//! used over the step, evaluated at its end: `rail_z[j]` = z(x_j + h·ẋ_j), `z_midspan` =
//! z(L/2), `acc_midspan` = Σ sin(nπ/2)·q̈_n with the modal force at the step end
//! (`acc_midspan_en` the same sum over the modes up to max(30 Hz, 1.5 f₁, f₃), EN 1991-2
//! 6.4.6.5, [`Bridge::en1991_modes`]). A load set at the new communication point acts over
//! the next step and feeds through to the outputs now, as `<Outputs>` declares
//! (`Instance::feed_through`): `rail_z[j]` with `x_load[j]`, the deck accelerations with
//! `force` and `x_load`. `rail_z` does not depend on `force`, so the vehicle–bridge system
//! has no algebraic loop.
//!
//! At `ExitInitializationMode` the span starts in **static equilibrium** under the loads at
//! the start time (q_n = p_n/ω_n², q̇_n = 0): with the vehicle before the span (the intended
//! use, `x_start` < 0) that is the undeformed span.
//!
//! # Allocation
//!
//! `DoStep`, `SetReal` and `GetReal` do not allocate after initialisation, except
//! for the first step with a new step size, which computes and caches its discretisation (an
//! LRU of [`DISCRETE_CACHE`] entries keyed by the bits of h).

use super::layer::{Layer, COUPLING_STEP};
use super::settings::{check_n_loads, Inputs, Settings};
use super::snapshot::Snapshot;
use super::variables::{
    variables, VarKind, N_OUT, OUT_ACC_MIDSPAN, OUT_ACC_MIDSPAN_EN, OUT_RAIL_Z, OUT_THETA,
    OUT_WHEEL_LOAD, OUT_WHEEL_Z, OUT_WHEEL_ZDOT, OUT_Z_MIDSPAN,
};
use super::variables::{LAYER_OFF, LAYER_WHEELS};
use super::Variant;
use crate::bridge::{Bridge, DiscreteBridge, MAX_LOADS, MAX_MODES};
use crate::fmu::base::Status;
use crate::fmu::base::{fail, Call, Core, Failure, Interface, Mode, Res};
use crate::fmu::faces::{Derivatives, DiscreteStep, ModelInstance, Snapshots, Variables};
use crate::fmu::log::{Category, LogTarget};
use crate::fmu::moving_loads::LoadInput;
use crate::fmu::state::StateData;
use crate::fmu::variable::VarIndex;
use std::ffi::c_char;
use std::ffi::{CStr, CString};

/// Why Model Exchange refuses the track layer.
pub(super) const LAYER_NEEDS_CS: &str = "track_layer = 1 or 2 (the ballasted track, without or \
    with the wheelsets on it) is Co-Simulation only: the rail's elements have modes of tens of \
    kHz, which no Model Exchange solver steps over; set track_layer = 0 for Model Exchange";

/// Number of step sizes whose discretisation is kept (least recently used is replaced).
pub const DISCRETE_CACHE: usize = 8;

/// The built span of an initialised instance and its preallocated work space.
pub(super) struct Simulation {
    pub(super) settings: Settings,
    /// `n_loads`, checked: the loads 0 … n − 1 act.
    pub(super) n_loads: usize,
    pub(super) bridge: Bridge,
    /// Interleaved modal state [q₁, q̇₁, …].
    pub(super) q: Vec<f64>,
    /// Model Exchange: the modal force of the loads now.
    pub(super) p_now: Vec<f64>,
    /// The state before the last step (restored when a step overflows).
    pub(super) backup: Vec<f64>,
    pub(super) p: Vec<f64>,
    pub(super) pdot: Vec<f64>,
    pub(super) p_end: Vec<f64>,
    /// Load positions at the communication point and their velocities: the last step's at
    /// its end (with `p_end` and `pdot`, what the output derivatives need), or at the start.
    pub(super) x_end: [f64; MAX_LOADS],
    pub(super) x_rate: [f64; MAX_LOADS],
    /// The loads' acceleration over the last step (the second input derivative, 0 without).
    pub(super) x_acc: [f64; MAX_LOADS],
    /// Work space of a step: the loads' positions, forces and velocities at its end.
    x_new: [f64; MAX_LOADS],
    f_new: [f64; MAX_LOADS],
    v_new: [f64; MAX_LOADS],
    /// Co-Simulation's communication point (after initialisation, each step, a restored FMU
    /// state): `force` and `x_load` as the importer had set them when the outputs were
    /// computed (`Instance::feed_through`).
    pub(super) point_valid: bool,
    pub(super) point_set: [[f64; MAX_LOADS]; 2],
    /// Their values at the point in the outputs (the step's loads at its end).
    pub(super) point_at: [[f64; MAX_LOADS]; 2],
    /// The point's own outputs while the instance's are fed through (`point_fed`).
    pub(super) point_base: [f64; N_OUT],
    pub(super) point_fed: bool,
    cache: Vec<(u64, u64, DiscreteBridge)>,
    tick: u64,
    /// The track layer (`track_layer` = 1), which then carries the state: `q` is a copy of
    /// its deck's modal coordinates and rates.
    pub(super) layer: Option<Box<Layer>>,
    #[cfg(test)]
    misses: usize,
}

impl Simulation {
    pub(super) fn build(s: &Settings) -> Result<Simulation, String> {
        let p = s.params()?;
        let n_loads = check_n_loads(s.n_loads)?;
        let bridge = Bridge::new(&p).map_err(|e| e.to_string())?;
        let n = bridge.n_modes();
        let layer = match s.layer()? {
            Some(ls) => Some(Box::new(Layer::build(&p, &ls, n_loads)?)),
            None => None,
        };
        Ok(Simulation {
            layer,
            settings: *s,
            q: vec![0.0; 2 * n],
            p_now: vec![0.0; n],
            backup: vec![0.0; 4 * n],
            p: vec![0.0; n],
            pdot: vec![0.0; n],
            p_end: vec![0.0; n],
            x_end: [0.0; MAX_LOADS],
            x_rate: [0.0; MAX_LOADS],
            x_acc: [0.0; MAX_LOADS],
            x_new: [0.0; MAX_LOADS],
            f_new: [0.0; MAX_LOADS],
            v_new: [0.0; MAX_LOADS],
            point_valid: false,
            point_set: [[0.0; MAX_LOADS]; 2],
            point_at: [[0.0; MAX_LOADS]; 2],
            point_base: [0.0; N_OUT],
            point_fed: false,
            n_loads,
            cache: Vec::with_capacity(DISCRETE_CACHE),
            tick: 0,
            #[cfg(test)]
            misses: 0,
            bridge,
        })
    }

    /// The exact step for h, from the cache or computed (and cached).
    fn discrete(&mut self, h: f64) -> Result<usize, String> {
        self.tick += 1;
        let key = h.to_bits();
        let slot = match self.cache.iter().position(|e| e.0 == key) {
            Some(i) => i,
            None => {
                #[cfg(test)]
                {
                    self.misses += 1;
                }
                let d = self.bridge.discretise(h).map_err(|e| e.to_string())?;
                if self.cache.len() < DISCRETE_CACHE {
                    self.cache.push((key, 0, d));
                    self.cache.len() - 1
                } else {
                    let lru = (0..self.cache.len())
                        .min_by_key(|&i| self.cache[i].1)
                        .unwrap_or(0);
                    self.cache[lru] = (key, 0, d);
                    lru
                }
            }
        };
        self.cache[slot].1 = self.tick;
        Ok(slot)
    }

    /// Static equilibrium under the loads `io` (q_n = p_n/ω_n², q̇_n = 0; with the track
    /// layer the static deflection of track and deck) and its outputs.
    fn equilibrium(&mut self, io: &Inputs, eta: &[f64], outputs: &mut [f64; N_OUT]) {
        let nl = self.n_loads;
        self.bridge
            .modal_force(&io.x[..nl], &io.force[..nl], &mut self.p);
        if let Some(layer) = self.layer.as_mut() {
            layer.equilibrium(io, eta, nl);
            layer.sync(&mut self.q);
        } else {
            for (n, &w) in self.bridge.omega().iter().enumerate() {
                self.q[2 * n] = self.p[n] / (w * w);
                self.q[2 * n + 1] = 0.0;
            }
        }
        self.p_end.copy_from_slice(&self.p);
        self.outputs(&io.x, outputs);
    }

    /// The first (`order` 1) or second (2) time derivative of every output at the
    /// communication point, exactly, along the last step: the modal force linear over it
    /// (rate `pdot`, p̈ = 0), the loads moving at `x_rate` with acceleration `x_acc`, each
    /// mode q̈ₙ = pₙ − 2ζωₙq̇ₙ − ωₙ²qₙ differentiated once and twice more. `rail_z[j]` is
    /// z(x_j(t), t): d/dt = ∂z/∂t + ẋ∂z/∂x,
    /// d²/dt² = ∂²z/∂t² + 2ẋ∂²z/∂x∂t + ẋ²∂²z/∂x² + ẍ∂z/∂x.
    /// A load off the span reads 0, and so do its derivatives (and those above `n_loads`).
    fn output_rates(&self, order: i32) -> [f64; N_OUT] {
        if let Some(layer) = self.layer.as_deref() {
            return self.layer_rates(layer, order);
        }
        let b = &self.bridge;
        let (zeta, l) = (b.params().zeta, b.params().l);
        let n2 = self.q.len();
        // d[k]: the k-th time derivative of every modal coordinate in the even slots, so
        // that `displacement` and `slope` sum it with φₙ and φₙ'; curv: −kₙ²qₙ (φₙ'' = −kₙ²φₙ).
        let mut d = vec![vec![0.0; n2]; 5];
        let mut curv = vec![0.0; n2];
        for (m, &w) in b.omega().iter().enumerate() {
            let (q, v) = (self.q[2 * m], self.q[2 * m + 1]);
            let c = 2.0 * zeta * w;
            let a = self.p_end[m] - c * v - w * w * q;
            let j = self.pdot[m] - c * a - w * w * v;
            let s = -c * j - w * w * a;
            for (k, val) in [q, v, a, j, s].into_iter().enumerate() {
                d[k][2 * m] = val;
            }
            let kn = (m + 1) as f64 * std::f64::consts::PI / l;
            curv[2 * m] = -kn * kn * q;
        }
        let mut out = [0.0; N_OUT];
        let k = order as usize;
        for j in 0..self.n_loads {
            let (x, xd) = (self.x_end[j], self.x_rate[j]);
            out[OUT_RAIL_Z + j] = if order == 1 {
                b.displacement(&d[1], x) + xd * b.slope(&d[0], x)
            } else {
                b.displacement(&d[2], x)
                    + 2.0 * xd * b.slope(&d[1], x)
                    + xd * xd * b.displacement(&curv, x)
                    + self.x_acc[j] * b.slope(&d[0], x)
            };
        }
        let mid = 0.5 * l;
        out[OUT_Z_MIDSPAN] = b.displacement(&d[k], mid);
        out[OUT_ACC_MIDSPAN] = b.displacement(&d[k + 2], mid);
        out[OUT_ACC_MIDSPAN_EN] = b.displacement_up_to(&d[k + 2], mid, b.en1991_modes());
        out[OUT_THETA] = b.slope(&d[k], 0.0);
        out[OUT_THETA + 1] = b.slope(&d[k], l);
        out
    }

    /// [`Simulation::output_rates`] with the track layer ([`super::layer`]).
    fn layer_rates(&self, layer: &Layer, order: i32) -> [f64; N_OUT] {
        let b = &self.bridge;
        let l = b.params().l;
        let k = order as usize;
        let mut out = [0.0; N_OUT];
        for j in 0..self.n_loads {
            let (x, v, a) = (self.x_end[j], self.x_rate[j], self.x_acc[j]);
            out[OUT_RAIL_Z + j] = layer.rail_z_rate(x, v, a, order);
            let [z, zd, f] = layer.wheel_rates(j, x, v, a, order);
            (out[OUT_WHEEL_Z + j], out[OUT_WHEEL_ZDOT + j]) = (z, zd);
            out[OUT_WHEEL_LOAD + j] = f;
        }
        let (d, acc) = (layer.deck_rates(k), layer.deck_rates(k + 2));
        out[OUT_Z_MIDSPAN] = b.displacement(&d, 0.5 * l);
        out[OUT_ACC_MIDSPAN] = b.displacement(&acc, 0.5 * l);
        out[OUT_ACC_MIDSPAN_EN] = b.displacement_up_to(&acc, 0.5 * l, b.en1991_modes());
        out[OUT_THETA] = b.slope(&d, 0.0);
        out[OUT_THETA + 1] = b.slope(&d, l);
        out
    }

    /// The outputs of the current state with the loads at `x` and the modal force `p_end`
    /// (`rail_z[j]` for the active loads only: the others are left as they are, 0).
    fn outputs(&self, x: &[f64; MAX_LOADS], outputs: &mut [f64; N_OUT]) {
        self.outputs_with(x, &self.p_end, outputs);
    }

    /// The outputs with the loads at `x` and the modal force `p` (with the track layer: the
    /// rail under the loads and the deck's accelerations of its state, p unused).
    fn outputs_with(&self, x: &[f64; MAX_LOADS], p: &[f64], outputs: &mut [f64; N_OUT]) {
        let mid = 0.5 * self.bridge.params().l;
        let n_en = self.bridge.en1991_modes();
        if let Some(layer) = self.layer.as_deref() {
            for j in 0..self.n_loads {
                outputs[OUT_RAIL_Z + j] = layer.rail_z(x[j]);
                let [z, zd, f] = layer.wheel(j);
                (outputs[OUT_WHEEL_Z + j], outputs[OUT_WHEEL_ZDOT + j]) = (z, zd);
                outputs[OUT_WHEEL_LOAD + j] = f;
            }
            outputs[OUT_ACC_MIDSPAN] = layer.deck_acc(mid, self.bridge.n_modes());
            outputs[OUT_ACC_MIDSPAN_EN] = layer.deck_acc(mid, n_en);
        } else {
            for j in 0..self.n_loads {
                outputs[OUT_RAIL_Z + j] = self.bridge.displacement(&self.q, x[j]);
            }
            outputs[OUT_ACC_MIDSPAN] = self.bridge.acceleration(&self.q, p, mid);
            outputs[OUT_ACC_MIDSPAN_EN] = self.bridge.acceleration_up_to(&self.q, p, mid, n_en);
        }
        outputs[OUT_Z_MIDSPAN] = self.bridge.displacement(&self.q, mid);
        outputs[OUT_THETA] = self.bridge.slope(&self.q, 0.0);
        outputs[OUT_THETA + 1] = self.bridge.slope(&self.q, 2.0 * mid);
    }
}

/// One RailBridge (or RailBridgeTrack) instance.
pub struct Instance {
    /// Logger, call-sequence state, time.
    pub(crate) core: Core,
    /// Which of the two FMUs: its name and defaults.
    pub(super) variant: Variant,
    pub(super) vars: VarIndex<VarKind>,
    pub(super) settings: Settings,
    pub(super) io: Inputs,
    /// The inputs `eta[j]` (`track_layer` = 2), m.
    pub(super) eta: [f64; MAX_LOADS],
    pub(super) outputs: [f64; N_OUT],
    pub(super) sim: Option<Box<Simulation>>,
    /// Model Exchange: the time, states or inputs changed since `outputs` were computed.
    pub(super) stale: bool,
}

impl Instance {
    /// A new Co-Simulation instance in state Instantiated with the default parameters.
    pub fn new(name: CString, target: Box<dyn LogTarget>, logging_on: bool) -> Self {
        Self::with_interface(
            Variant::Deck,
            Interface::CoSimulation,
            name,
            target,
            logging_on,
        )
    }

    /// A new instance of the variant for the interface, in state Instantiated with the
    /// variant's default parameters.
    pub fn with_interface(
        variant: Variant,
        interface: Interface,
        name: CString,
        target: Box<dyn LogTarget>,
        logging_on: bool,
    ) -> Self {
        Instance {
            core: Core::new(interface, name, target, logging_on),
            variant,
            stale: true,
            vars: VarIndex::new(variables()),
            settings: variant.settings(),
            io: Inputs::default(),
            eta: [0.0; MAX_LOADS],
            outputs: [0.0; N_OUT],
            sim: None,
        }
    }

    /// Number of discretisations computed so far (tests).
    #[cfg(test)]
    pub(crate) fn cache_misses(&self) -> usize {
        self.sim.as_ref().map_or(0, |s| s.misses)
    }

    /// Builds the simulation if it is missing or the parameters changed.
    fn ensure_sim(&mut self, f: Call) -> Result<(), Failure> {
        if self
            .sim
            .as_ref()
            .is_some_and(|s| s.settings == self.settings)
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

    /// Static equilibrium under the loads at the start time, and the initial outputs.
    pub(super) fn initial_state(&mut self, f: Call) -> Result<(), Failure> {
        if self.settings.track_layer != LAYER_OFF
            && self.core.interface() == Interface::ModelExchange
        {
            return Err(fail!(self.core, "{}: {LAYER_NEEDS_CS}", f.name()));
        }
        self.ensure_sim(f)?;
        if let Some(sim) = self.sim.as_mut() {
            let mut outputs = [0.0; N_OUT];
            sim.equilibrium(&self.io, &self.eta, &mut outputs);
            // Finite parameters and loads can still overflow here (a huge force on a light
            // span): refuse instead of handing out ±∞/NaN outputs.
            if !(sim.q.iter().all(|v| v.is_finite()) && outputs.iter().all(|v| v.is_finite())) {
                sim.q.fill(0.0);
                return Err(fail!(
                    self.core,
                    "{}: the static equilibrium under the initial loads (force = {:?} N at \
                     x_load = {:?} m) overflows for these parameters: the loads or the span's \
                     constants are out of range",
                    f.name(),
                    self.io.force,
                    self.io.x
                ));
            }
            self.outputs = outputs;
            // Derivatives of the inactive loads (given before n_loads was lowered) act on
            // nothing; the steps clear the active ones only.
            self.io.clear_derivatives(sim.n_loads..MAX_LOADS);
            // The first step's loads at the start, for the output derivatives (the tangent
            // of the modal force: the step size is not known yet).
            sim.x_end = self.io.x;
            sim.x_rate = self.io.x_der;
            sim.x_acc = self.io.x_der2;
            let io = &self.io;
            let nl = sim.n_loads;
            sim.bridge.modal_force_and_rate(
                &io.x[..nl],
                &io.x_der[..nl],
                &io.force[..nl],
                &io.force_der[..nl],
                &mut sim.p,
                &mut sim.pdot,
            );
        }
        Ok(())
    }

    /// Co-Simulation: the communication point is here, with the loads as they are (after
    /// initialisation and a restored FMU state).
    pub(super) fn point_here(&mut self) {
        let valid =
            self.core.interface() == Interface::CoSimulation && self.core.state == Mode::StepMode;
        if let Some(sim) = self.sim.as_deref_mut() {
            sim.point_set = [self.io.force, self.io.x];
            sim.point_at = sim.point_set;
            sim.point_valid = valid;
            sim.point_fed = false;
        }
    }

    /// The loads (force, position) at the Co-Simulation communication point as they are now:
    /// a load the importer set since the outputs were computed has its new value, the others
    /// the one the outputs were computed with (the last step's at its end).
    pub(super) fn point_loads(&self) -> ([f64; MAX_LOADS], [f64; MAX_LOADS], bool) {
        let Some(sim) = self.sim.as_deref().filter(|s| s.point_valid) else {
            return (self.io.force, self.io.x, false);
        };
        let [mut f, mut x] = sim.point_at;
        let mut moved = false;
        for j in 0..sim.n_loads {
            if self.io.force[j].to_bits() != sim.point_set[0][j].to_bits() {
                f[j] = self.io.force[j];
                moved = true;
            }
            if self.io.x[j].to_bits() != sim.point_set[1][j].to_bits() {
                x[j] = self.io.x[j];
                moved = true;
            }
        }
        (f, x, moved)
    }

    /// Co-Simulation at a communication point: the outputs with the loads as they are now
    /// (direct feedthrough, as `<Outputs>` declares: `rail_z[j]` moves with `x_load[j]`, the
    /// deck acceleration with `force` and `x_load`); with every load as it was, the point's
    /// own outputs, bit for bit.
    pub(super) fn feed_through(&mut self) {
        self.stale = false;
        let (f, x, moved) = self.point_loads();
        let Some(sim) = self.sim.as_deref_mut().filter(|s| s.point_valid) else {
            return;
        };
        if moved {
            if !sim.point_fed {
                sim.point_base = self.outputs;
            }
            let nl = sim.n_loads;
            let mut p = std::mem::take(&mut sim.p_now);
            sim.bridge.modal_force(&x[..nl], &f[..nl], &mut p);
            sim.outputs_with(&x, &p, &mut self.outputs);
            sim.p_now = p;
            sim.point_fed = true;
        } else if sim.point_fed {
            self.outputs = sim.point_base;
            sim.point_fed = false;
        }
    }
}

impl ModelInstance for Instance {
    fn model_identifier(&self) -> &'static str {
        self.variant.model_identifier()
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
        self.core.state = self.core.initialized_state();
        self.stale = false;
        self.point_here();
        Ok(Status::Ok)
    }
    fn reset(&mut self) -> Res {
        self.core.trace(format_args!("@Reset()"));
        self.core.state = Mode::Instantiated;
        self.core.start_time = 0.0;
        self.core.time = 0.0;
        self.settings = self.variant.settings();
        self.sim = None;
        self.io = Inputs::default();
        self.eta = [0.0; MAX_LOADS];
        self.outputs = [0.0; N_OUT];
        self.stale = true;
        Ok(Status::Ok)
    }
}

impl Variables for Instance {
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Res {
        self.core
            .trace(format_args!("@GetReal(nvr = {})", vrs.len()));
        if self.core.state == Mode::InitializationMode
            && vrs.iter().any(|vr| {
                matches!(
                    self.vars.kind_of(*vr),
                    Some(
                        VarKind::Output(_)
                            | VarKind::ModalQ(_)
                            | VarKind::ModalQdot(_)
                            | VarKind::ModalAcc(_)
                    )
                )
            })
        {
            self.initial_state(Call::GetReal)?;
        }
        if self.stale {
            if self.core.continuous_outputs() {
                self.refresh_outputs(Call::GetReal)?;
            } else if self.core.state == Mode::StepMode {
                self.feed_through();
            }
        }
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            *out = match self.vars.kind_of(vr) {
                Some(VarKind::Force(j)) => self.io.force[j],
                Some(VarKind::XLoad(j)) => self.io.x[j],
                Some(VarKind::Eta(j)) => self.eta[j],
                Some(VarKind::Output(i)) => self.outputs[i],
                Some(VarKind::Real(r)) => self.settings.reals[r as usize],
                Some(VarKind::LayerReal(r)) => self.settings.layer_reals[r as usize],
                Some(VarKind::ModalQ(m)) => self.modal(m, 0),
                Some(VarKind::ModalQdot(m)) => self.modal(m, 1),
                Some(VarKind::ModalAcc(m)) => self.modal_acc(m),
                _ => return Err(self.core.no_variable(Call::GetReal, "Real", vr)),
            };
        }
        Ok(Status::Ok)
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Res {
        self.core
            .trace(format_args!("@SetReal(nvr = {})", vrs.len()));
        self.stale = true;
        for (&vr, &x) in vrs.iter().zip(values.iter()) {
            let kind = self.vars.kind_of(vr);
            match kind {
                Some(VarKind::Real(_) | VarKind::LayerReal(_)) if self.core.state.is_running() => {
                    return Err(fail!(
                        self.core,
                        "@SetReal: {} is a fixed parameter: it can only be set before \
                         @ExitInitializationMode (reset the instance to change it)",
                        self.vars.name(vr)
                    ))
                }
                Some(VarKind::Output(_)) => {
                    return Err(fail!(
                        self.core,
                        "@SetReal: {} is an output and cannot be set",
                        self.vars.name(vr)
                    ))
                }
                None
                | Some(
                    VarKind::NModes
                    | VarKind::NLoads
                    | VarKind::TrackLayer
                    | VarKind::Track
                    | VarKind::ElementsPerBay,
                ) => return Err(self.core.no_variable(Call::SetReal, "Real", vr)),
                // A continuous state, in Continuous-Time Mode (Model Exchange): one entry of
                // the state vector (q first, then qdot).
                Some(VarKind::ModalQ(m)) if self.core.state == Mode::ContinuousTimeMode => {
                    let name = self.vars.name(vr).to_string();
                    crate::fmu::continuous::set_state_entry(self, m, x, &name)?;
                    continue;
                }
                Some(VarKind::ModalQdot(m)) if self.core.state == Mode::ContinuousTimeMode => {
                    let name = self.vars.name(vr).to_string();
                    crate::fmu::continuous::set_state_entry(self, MAX_MODES + m, x, &name)?;
                    continue;
                }
                Some(VarKind::ModalQ(_) | VarKind::ModalQdot(_) | VarKind::ModalAcc(_)) => {
                    return Err(fail!(
                        self.core,
                        "@SetReal: {} is computed by the model and cannot be set (Model \
                         Exchange sets the states with @SetContinuousStates, or one by one \
                         in Continuous-Time Mode)",
                        self.vars.name(vr)
                    ))
                }
                _ => {}
            }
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
                Some(VarKind::Eta(j)) => self.eta[j] = x,
                Some(VarKind::Real(r)) => self.settings.reals[r as usize] = x,
                Some(VarKind::LayerReal(r)) => self.settings.layer_reals[r as usize] = x,
                _ => {}
            }
        }
        Ok(Status::Ok)
    }
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Res {
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            match self.vars.kind_of(vr) {
                Some(VarKind::NModes) => *out = self.settings.n_modes,
                Some(VarKind::NLoads) => *out = self.settings.n_loads,
                Some(VarKind::TrackLayer) => *out = self.settings.track_layer,
                Some(VarKind::Track) => *out = self.settings.track,
                Some(VarKind::ElementsPerBay) => *out = self.settings.elements_per_bay,
                _ => return Err(self.core.no_variable(Call::GetInteger, "Integer", vr)),
            }
        }
        Ok(Status::Ok)
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Res {
        for (&vr, &x) in vrs.iter().zip(values.iter()) {
            let kind = self.vars.kind_of(vr);
            let integer = matches!(
                kind,
                Some(
                    VarKind::NModes
                        | VarKind::NLoads
                        | VarKind::TrackLayer
                        | VarKind::Track
                        | VarKind::ElementsPerBay
                )
            );
            if !integer {
                return Err(self.core.no_variable(Call::SetInteger, "Integer", vr));
            }
            if self.core.state.is_running() {
                return Err(fail!(
                    self.core,
                    "@SetInteger: {} is a fixed parameter: it can only be set before \
                     @ExitInitializationMode (reset the instance to change it)",
                    self.vars.name(vr)
                ));
            }
            match kind {
                Some(VarKind::NModes) => self.settings.n_modes = x,
                Some(VarKind::NLoads) => match check_n_loads(x) {
                    Ok(_) => self.settings.n_loads = x,
                    Err(msg) => return Err(fail!(self.core, "@SetInteger: {msg}")),
                },
                Some(VarKind::TrackLayer) => {
                    if x != LAYER_OFF && self.core.interface() == Interface::ModelExchange {
                        return Err(fail!(self.core, "@SetInteger: {LAYER_NEEDS_CS}"));
                    }
                    if !(LAYER_OFF..=LAYER_WHEELS).contains(&x) {
                        return Err(fail!(
                            self.core,
                            "@SetInteger: {}",
                            super::settings::track_layer_invalid(x)
                        ));
                    }
                    self.settings.track_layer = x;
                }
                Some(VarKind::Track) => self.settings.track = x,
                Some(VarKind::ElementsPerBay) => self.settings.elements_per_bay = x,
                _ => {}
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

impl DiscreteStep for Instance {
    fn set_real_input_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &[f64]) -> Res {
        self.core.trace(format_args!(
            "@SetRealInputDerivatives(nvr = {})",
            vrs.len()
        ));
        let mut status = Status::Ok;
        for ((&vr, &order), &x) in vrs.iter().zip(orders.iter()).zip(values.iter()) {
            let kind = self.vars.kind_of(vr);
            if !matches!(kind, Some(VarKind::Force(_) | VarKind::XLoad(_))) {
                return Err(fail!(
                    self.core,
                    "@SetRealInputDerivatives: value reference {vr} is not a Real input"
                ));
            }
            let name = self.vars.name(vr);
            let order = self
                .core
                .input_derivative_order(name, order, x, &mut status)?;
            // The loads above n_loads act on nothing: their derivatives are not kept.
            let active = usize::try_from(self.settings.n_loads).unwrap_or(0);
            let (which, j) = match kind {
                Some(VarKind::Force(j)) => (LoadInput::Force, j),
                Some(VarKind::XLoad(j)) => (LoadInput::X, j),
                _ => continue,
            };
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
            let load = match self.vars.kind_of(vr) {
                Some(VarKind::Force(j)) => Some((LoadInput::Force, j)),
                Some(VarKind::XLoad(j)) => Some((LoadInput::X, j)),
                _ => None,
            };
            let order = usize::try_from(order).unwrap_or(0);
            *out = match load.and_then(|(w, j)| self.io.derivative_mut(w, j, order)) {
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
        let Some(sim) = self.sim.as_mut() else {
            return Err(fail!(
                self.core,
                "@DoStep: internal: no model in state StepComplete"
            ));
        };
        let io = &self.io;
        if sim.layer.is_some() {
            return self.layer_step(t, h);
        }
        let slot = match sim.discrete(h) {
            Ok(slot) => slot,
            Err(msg) => return Err(fail!(self.core, "@DoStep: {msg}")),
        };
        // The modal force is taken linear over the step between its values at the loads'
        // positions and forces at both ends (the chord, not the tangent ṗ at the start): a
        // load that leaves the span during the step then ends with zero force instead of
        // being pushed on past the support. Without input derivatives it is held; with them
        // the end values are those of the inputs' Taylor polynomial (order 1 or 2). Only the
        // n_loads active loads are computed.
        let nl = sim.n_loads;
        for j in 0..nl {
            (sim.x_new[j], sim.f_new[j], sim.v_new[j]) = io.at(j, h);
        }
        // Kept for a refused step: q, and the last step's modal force and rate (the output
        // derivatives and FMU states read them).
        let n = sim.p.len();
        sim.backup[..2 * n].copy_from_slice(&sim.q);
        sim.backup[2 * n..3 * n].copy_from_slice(&sim.p_end);
        sim.backup[3 * n..].copy_from_slice(&sim.pdot);
        sim.bridge
            .modal_force(&io.x[..nl], &io.force[..nl], &mut sim.p);
        sim.bridge
            .modal_force(&sim.x_new[..nl], &sim.f_new[..nl], &mut sim.p_end);
        for ((d, &p), &e) in sim.pdot.iter_mut().zip(&sim.p).zip(&sim.p_end) {
            *d = (e - p) / h;
        }
        sim.cache[slot].2.step(&mut sim.q, &sim.p, &sim.pdot);
        let mut outputs = [0.0; N_OUT];
        sim.outputs(&sim.x_new, &mut outputs);
        if !(sim.q.iter().all(|v| v.is_finite()) && outputs.iter().all(|v| v.is_finite())) {
            sim.q.copy_from_slice(&sim.backup[..2 * n]);
            sim.p_end.copy_from_slice(&sim.backup[2 * n..3 * n]);
            sim.pdot.copy_from_slice(&sim.backup[3 * n..]);
            return Err(fail!(
                self.core,
                "@DoStep: the step from t = {t} with communicationStepSize = {h} overflows \
                 (the new state or outputs would not be finite numbers): the step size or the \
                 inputs are too large; the state before the step is kept"
            ));
        }
        self.outputs = outputs;
        self.end_step(t, h);
        Ok(Status::Ok)
    }
}

impl Instance {
    /// `DoStep` with the track layer ([`super::layer`]).
    fn layer_step(&mut self, t: f64, h: f64) -> Res {
        let Some(sim) = self.sim.as_mut() else {
            return Err(self.core.no_model(Call::DoStep));
        };
        let mut io = self.io;
        let nl = sim.n_loads;
        let Some(layer) = sim.layer.as_mut() else {
            return Err(self.core.no_model(Call::DoStep));
        };
        layer.extrapolate(&mut io, nl);
        for j in 0..nl {
            (sim.x_new[j], sim.f_new[j], sim.v_new[j]) = io.at(j, h);
        }
        if h > COUPLING_STEP && !layer.warned && layer.wheels.is_none() {
            // Alone the layer steps any h; coupled with a vehicle's contact spring it does
            // not, and a diverging co-simulation gives huge but finite numbers: say it once.
            layer.warned = true;
            self.core.log(
                Status::Warning,
                Category::Warning,
                format_args!(
                    "@DoStep: communicationStepSize = {h} with track_layer = 1: coupled with a \
                     vehicle's wheel-rail contact the exchange needs {COUPLING_STEP} s or \
                     less (the contact spring on the rail's local mass diverges at 5e-5 s and \
                     above; track_layer = 2 couples at 1 ms); the step is taken"
                ),
            );
        }
        if let Err(msg) = layer.step(&io, &self.eta, nl, t, h) {
            return Err(fail!(self.core, "@DoStep: {msg}"));
        }
        layer.remember(&self.io.x, h);
        layer.sync(&mut sim.q);
        let mut outputs = [0.0; N_OUT];
        sim.outputs(&sim.x_new, &mut outputs);
        self.outputs = outputs;
        self.end_step(t, h);
        Ok(Status::Ok)
    }

    /// After a step: the loads at its end for the output derivatives and the feedthrough,
    /// the time, the input derivatives cleared.
    fn end_step(&mut self, t: f64, h: f64) {
        let Some(sim) = self.sim.as_mut() else {
            return;
        };
        let io = &self.io;
        let nl = sim.n_loads;
        // For GetRealOutputDerivatives (p_end and pdot are this step's already).
        sim.x_end[..nl].copy_from_slice(&sim.x_new[..nl]);
        sim.x_rate[..nl].copy_from_slice(&sim.v_new[..nl]);
        sim.x_acc[..nl].copy_from_slice(&io.x_der2[..nl]);
        // The communication point the outputs are of, for loads set there (feedthrough).
        sim.point_set[0][..nl].copy_from_slice(&io.force[..nl]);
        sim.point_set[1][..nl].copy_from_slice(&io.x[..nl]);
        sim.point_at[0][..nl].copy_from_slice(&sim.f_new[..nl]);
        sim.point_at[1][..nl].copy_from_slice(&sim.x_new[..nl]);
        sim.point_valid = true;
        sim.point_fed = false;
        self.core.time = t + h;
        if !self.core.hold_input_derivatives {
            self.io.clear_derivatives(0..nl);
        }
    }
}

impl Derivatives for Instance {
    fn output_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &mut [f64]) -> Res {
        self.core.trace(format_args!(
            "@GetRealOutputDerivatives(nvr = {})",
            vrs.len()
        ));
        for (&vr, &order) in vrs.iter().zip(orders) {
            if !matches!(self.vars.kind_of(vr), Some(VarKind::Output(_))) {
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
                "@GetRealOutputDerivatives: the instance has no span (it failed before \
                 initialisation ended)"
            ));
        };
        // Each order is computed once per call, and only if asked for.
        let mut rates: [Option<[f64; N_OUT]>; 2] = [None, None];
        for ((&vr, &order), v) in vrs.iter().zip(orders).zip(values.iter_mut()) {
            if let Some(VarKind::Output(i)) = self.vars.kind_of(vr) {
                let k = (order - 1) as usize;
                *v = rates[k].get_or_insert_with(|| sim.output_rates(order))[i];
            }
        }
        Ok(Status::Ok)
    }
    fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Res {
        self.jacobian(unknowns, knowns, dv_known, dv_unknown)
    }
}

impl Snapshots for Instance {
    fn empty_state(&self) -> StateData {
        StateData::Bridge(Box::new(Snapshot::empty(self.variant)))
    }
    fn fill_state(&mut self, s: &mut StateData) -> Res {
        if !matches!(s, StateData::Bridge(_)) {
            *s = self.empty_state();
        }
        match s {
            StateData::Bridge(snap) => self.fill_snapshot(snap),
            _ => Err(Failure),
        }
    }
    fn restore(&mut self, s: &StateData) -> Res {
        match s {
            StateData::Bridge(snap) => self.restore_snapshot(snap),
            other => self
                .core
                .foreign_state(other.model_identifier(), self.variant.model_identifier()),
        }
    }
    fn deserialize_state(&self, bytes: &[u8]) -> Result<StateData, String> {
        Snapshot::deserialize(bytes, self.variant).map(|s| StateData::Bridge(Box::new(s)))
    }
}
