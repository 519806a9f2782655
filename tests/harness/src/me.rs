//! A monolithic Model-Exchange master: several ME FMUs integrated together as **one** system of
//! ordinary differential equations by one adaptive integrator (DOP853, the 8th-order
//! Dormand–Prince pair with 7th-order dense output, of the crate `ode_solvers`).
//!
//! The system is described as for the co-simulation master ([`crate::cosim`]): a list of
//! [`Component`]s and of [`Connection`]s from a Real output to a Real input, names written
//! `"component.variable"`; the result is a [`CosimResult`] sampled at a fixed output interval.
//!
//! FMI 3.0 components are driven the same way through [`crate::FmiInstance`] (the calls below
//! are written with their FMI 2.0 names: `fmi3SetTime`, `fmi3GetContinuousStateDerivatives`,
//! `fmi3UpdateDiscreteStates`, … for an FMI 3.0 FMU); the same system of either edition gets
//! the same calls with the same values, so the two integrate bit for bit alike.
//!
//! # The right-hand side
//!
//! The state vector is the concatenation of every component's continuous states, in component
//! order. One evaluation f(t, x) of the whole system:
//!
//! 1. `fmi2SetTime(t)` and `fmi2SetContinuousStates(x_i)` of every component, and the inputs of
//!    [`MeOptions::inputs`] (a table, linearly interpolated at t);
//! 2. the connections in **causal order**: each connected output is read (`fmi2GetReal`) only
//!    after every connected input it depends on has been set (`fmi2SetReal`). The order comes
//!    from the `<ModelStructure><Outputs>` dependencies of each FMU (an output without a
//!    `dependencies` attribute depends on all inputs of its FMU); the connections are sorted
//!    into levels (longest path in the graph "the source output of connection b depends on the
//!    input driven by connection a"), and a cycle — an algebraic loop — is reported as
//!    [`HarnessError::InvalidArgument`] before anything is instantiated. For the vehicle–bridge
//!    passage: `vehicle.x_wheelset` (time only) → `bridge.x_load`; then `bridge.rail_z` (bridge
//!    states and `x_load`) → `vehicle.rail_z`; then `vehicle.wheel_load` → `bridge.force`;
//! 3. `fmi2GetDerivatives` of every component.
//!
//! # Tolerances
//!
//! The integrator takes one scalar absolute tolerance, so it integrates the scaled states
//! ξᵢ = xᵢ/sᵢ: with [`MeOptions::atol`] `= None`, sᵢ is the FMU's nominal of state i
//! (`fmi2GetNominalsOfContinuousStates`) and the absolute tolerance is `rtol` in those units
//! (atolᵢ = rtol·nominalᵢ); with `Some(a)`, sᵢ = 1 and every state has the absolute tolerance
//! a. The step control is DOP853's own (error norm max(|ξ|, |ξ_new|)·rtol + atol per state).
//! DOP853's stiffness test is switched off: a stiff stretch just costs more steps.
//!
//! # Events
//!
//! After every accepted step the master evaluates the event indicators at the step end. A sign
//! change of any indicator (z ≤ 0 against z > 0) is a state event: its time is located by
//! bisection in the step (to 1e-12 s + 1e-14·|t|; each trial state comes from re-integrating
//! the step's start state with DOP853 at the same tolerances), and the event time is the right
//! end of the final bracket, where the indicator has changed sign. Output points before the
//! event keep the trajectory before it. At the event every FMU gets
//! `fmi2CompletedIntegratorStep`, `fmi2EnterEventMode`, `fmi2NewDiscreteStates` (repeated while
//! any FMU asks for it, with the connections propagated in between, at most 100 times) and
//! `fmi2EnterContinuousTimeMode`; changed states and nominals are read again, and the
//! integration restarts there. Without an event `fmi2CompletedIntegratorStep` is called after
//! every accepted step; an FMU asking for event mode there gets a step event at the step end.
//! Two crossings within one step (of the same indicator) are not seen; [`MeOptions::max_step`]
//! bounds the step for that. Time events (`nextEventTime`) are not supported: an FMU that
//! announces one makes the run fail. `terminateSimulation` ends the run at that time (the
//! result then stops there).
//!
//! # Output
//!
//! The outputs are recorded at t₀ + k·Δ ([`MeOptions::output_interval`]) and at the stop time,
//! from DOP853's dense output: at each output point the master sets the time and the
//! interpolated states, propagates the connections and reads the recorded variables (every
//! variable of an ME FMU in continuous-time mode is a function of t, x, the inputs and the
//! discrete states, which do not change between events). The step sequence does not depend on
//! Δ, so the values at common output points of two runs with different Δ agree to the dense
//! output's interpolation error, far below the tolerance. Between two events the integration is
//! one DOP853 run whose dense-output grid is the output grid (it runs 10⁻³·Δ past its last
//! output point, to keep `ode_solvers`' end-point handling from extrapolating that point);
//! after an event off the grid, a short run without dense output reaches the next output point
//! exactly.
//!
//! `ode_solvers` 0.6.2 hands `solout` the last dense-output point instead of the state at the
//! step end; the master therefore takes the step-end state from its own record of the
//! right-hand side's last calls (the first call after an accepted step is at its end, with its
//! state: DOP853's first-same-as-last stage).

use std::cell::{Cell, RefCell};
use std::collections::VecDeque;

use ode_solvers::{DVector, Dop853, OutputType, System};

use crate::cosim::{
    check_parameter, in_initialization, instantiate, record, resolve, set_parameter, Component,
    Connection, CosimResult, Live, RecordGroup, StepWarning,
};
use crate::input::InputTable;
use crate::instance::{Interface, Status};
use crate::model_description::{BaseType, Causality, ModelDescription};
use crate::HarnessError;

/// Tolerances, time span and recording of a Model-Exchange run.
#[derive(Debug, Clone)]
pub struct MeOptions {
    /// Start time t₀.
    pub start_time: f64,
    /// Stop time.
    pub stop_time: f64,
    /// Output interval Δ: outputs are recorded at t₀ + k·Δ and at the stop time.
    pub output_interval: f64,
    /// Relative tolerance of DOP853 (also passed to `fmi2SetupExperiment`).
    pub rtol: f64,
    /// Absolute tolerance of every state, or `None` for rtol × the state's nominal (see the
    /// module docs).
    pub atol: Option<f64>,
    /// Largest step, s (`None`: no bound besides the time span).
    pub max_step: Option<f64>,
    /// Largest number of steps of one integration run (between two events).
    pub max_steps: u32,
    /// Variables to record, `"component.variable"` (any non-String variable).
    pub outputs: Vec<String>,
    /// Inputs given as a table: columns named `"component.variable"` (Real inputs that are not
    /// connected), linearly interpolated and set at every right-hand-side evaluation.
    pub inputs: Option<InputTable>,
    /// `loggingOn` of `fmi2Instantiate`.
    pub logging_on: bool,
    /// Echo the FMUs' log records to stderr as they arrive.
    pub echo_log: bool,
}

impl Default for MeOptions {
    /// t ∈ [0, 1], Δ = 1 ms, rtol = 1e-8 with nominal-scaled atol, nothing recorded.
    fn default() -> Self {
        MeOptions {
            start_time: 0.0,
            stop_time: 1.0,
            output_interval: 1e-3,
            rtol: 1e-8,
            atol: None,
            max_step: None,
            max_steps: 10_000_000,
            outputs: Vec::new(),
            inputs: None,
            logging_on: false,
            echo_log: false,
        }
    }
}

/// Cost of a Model-Exchange run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeStats {
    /// Number of continuous states of the whole system.
    pub states: usize,
    /// Number of event indicators of the whole system.
    pub event_indicators: usize,
    /// Steps accepted by DOP853 (all runs, including the event location).
    pub accepted_steps: u64,
    /// Steps rejected by DOP853.
    pub rejected_steps: u64,
    /// Right-hand-side evaluations of the whole system (each one sets the states of, and gets
    /// the derivatives from, every FMU).
    pub rhs_evaluations: u64,
    /// Times of the events handled (state events and step events).
    pub event_times: Vec<f64>,
}

/// The result of [`me_simulate`]: the recorded trajectories and the cost.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeResult {
    /// The recorded variables at the output points (`warnings` lists the events at which an
    /// FMU logged a message with status Warning).
    pub result: CosimResult,
    /// Steps, evaluations and events.
    pub stats: MeStats,
}

// ---- causal order ----------------------------------------------------------

/// A resolved connection.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Link {
    src: usize,
    src_vr: u32,
    dst: usize,
    dst_vr: u32,
}

/// The connections of one level: read from the sources (one `fmi2GetReal` per component),
/// then set into the destinations (one `fmi2SetReal` per component).
#[derive(Debug, Clone, Default, PartialEq)]
struct Level {
    /// (component, value references); the values land in the level buffer in this order.
    gets: Vec<(usize, Vec<u32>)>,
    /// (component, value references, positions in the level buffer).
    sets: Vec<(usize, Vec<u32>, Vec<usize>)>,
    len: usize,
}

/// The 1-based variable indices of the inputs `out_index` (a 1-based variable index) of `md`
/// depends on: its `dependencies` that are inputs, or every input if the attribute is absent
/// (or the output is not listed in `<Outputs>`).
fn input_dependencies(md: &ModelDescription, out_index: u32) -> Vec<u32> {
    let all_inputs = || {
        md.variables()
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Input)
            .map(|(i, _)| i as u32 + 1)
            .collect::<Vec<u32>>()
    };
    match md
        .model_structure
        .outputs
        .iter()
        .find(|u| u.index == out_index)
        .and_then(|u| u.dependencies.as_ref())
    {
        Some(deps) => deps
            .iter()
            .copied()
            .filter(|&d| md.variable_by_index(d).map(|v| v.causality) == Some(Causality::Input))
            .collect(),
        None => all_inputs(),
    }
}

/// Sorts the connections into levels: connection b comes after a if b's source output depends
/// on the input a drives. A cycle is an algebraic loop (error naming its connections).
fn causal_levels(
    links: &[Link],
    source_deps: &[Vec<u32>],
    dst_index: &[u32],
    names: &[String],
) -> Result<Vec<Vec<usize>>, HarnessError> {
    let n = links.len();
    // pred[b] = the connections b's source depends on.
    let pred: Vec<Vec<usize>> = (0..n)
        .map(|b| {
            (0..n)
                .filter(|&a| links[a].dst == links[b].src && source_deps[b].contains(&dst_index[a]))
                .collect()
        })
        .collect();
    let mut level: Vec<Option<usize>> = vec![None; n];
    let mut done = 0;
    while done < n {
        let mut progressed = false;
        for b in 0..n {
            if level[b].is_some() {
                continue;
            }
            if pred[b].iter().all(|&a| level[a].is_some()) {
                let l = pred[b].iter().map(|&a| level[a].unwrap_or(0) + 1).max();
                level[b] = Some(l.unwrap_or(0));
                done += 1;
                progressed = true;
            }
        }
        if !progressed {
            let in_loop: Vec<&str> = (0..n)
                .filter(|&b| level[b].is_none())
                .map(|b| names[b].as_str())
                .collect();
            return Err(HarnessError::InvalidArgument(format!(
                "algebraic loop: the outputs of these connections depend on each other's \
                 inputs directly (<ModelStructure><Outputs> dependencies): {}",
                in_loop.join(", ")
            )));
        }
    }
    let depth = level.iter().flatten().max().map_or(0, |m| m + 1);
    let mut levels = vec![Vec::new(); depth];
    for (b, l) in level.iter().enumerate() {
        if let Some(l) = l {
            levels[*l].push(b);
        }
    }
    Ok(levels)
}

/// The reads and writes of one level: one `fmi2GetReal` per source component (values in the
/// level buffer in that order), one `fmi2SetReal` per destination component.
fn build_level(links: &[Link], members: &[usize]) -> Level {
    let mut lv = Level::default();
    for &b in members {
        let l = links[b];
        match lv.gets.iter_mut().find(|(c, _)| *c == l.src) {
            Some((_, vrs)) => vrs.push(l.src_vr),
            None => lv.gets.push((l.src, vec![l.src_vr])),
        }
    }
    let mut offset = Vec::with_capacity(lv.gets.len());
    for (_, vrs) in &lv.gets {
        offset.push(lv.len);
        lv.len += vrs.len();
    }
    let mut fill = vec![0usize; lv.gets.len()];
    for &b in members {
        let l = links[b];
        let g = lv.gets.iter().position(|(c, _)| *c == l.src).unwrap_or(0);
        let p = offset[g] + fill[g];
        fill[g] += 1;
        match lv.sets.iter_mut().find(|(c, _, _)| *c == l.dst) {
            Some((_, vrs, ps)) => {
                vrs.push(l.dst_vr);
                ps.push(p);
            }
            None => lv.sets.push((l.dst, vec![l.dst_vr], vec![p])),
        }
    }
    lv
}

// ---- the system ------------------------------------------------------------

/// One component during the run.
struct Node {
    live: Live,
    /// Offset and count of its states in the system vector.
    x0: usize,
    nx: usize,
    /// Offset and count of its event indicators.
    z0: usize,
    nz: usize,
}

/// Scratch buffers of the right-hand side.
struct Scratch {
    x: Vec<f64>,
    dx: Vec<f64>,
    levels: Vec<Vec<f64>>,
    set_buf: Vec<f64>,
    inputs: Vec<f64>,
}

/// The FMUs as one ODE system in the scaled states ξ = x / scale.
struct Master {
    nodes: Vec<Node>,
    levels: Vec<Level>,
    /// External inputs, per component: (component, scalar references, table columns).
    external: Vec<(usize, Vec<u32>, Vec<usize>)>,
    table: Option<InputTable>,
    scale: Vec<f64>,
    n: usize,
    nz: usize,
    scratch: RefCell<Scratch>,
    error: RefCell<Option<HarnessError>>,
    evals: Cell<u64>,
}

impl Master {
    fn fail(&self, e: HarnessError) {
        let mut slot = self.error.borrow_mut();
        if slot.is_none() {
            *slot = Some(e);
        }
    }

    fn failed(&self) -> bool {
        self.error.borrow().is_some()
    }

    /// Sets the external inputs at t and propagates the connections in causal order.
    fn propagate(&self, t: f64, s: &mut Scratch) -> Result<(), HarnessError> {
        if let Some(table) = &self.table {
            for (c, refs, cols) in &self.external {
                s.inputs.clear();
                s.inputs.extend(cols.iter().map(|&col| table.value(col, t)));
                let node = &self.nodes[*c];
                node.live.ok(node.live.inst.write_real(refs, &s.inputs))?;
            }
        }
        for (lv, buf) in self.levels.iter().zip(s.levels.iter_mut()) {
            let mut at = 0;
            for (c, vrs) in &lv.gets {
                let node = &self.nodes[*c];
                let out = &mut buf[at..at + vrs.len()];
                node.live.ok(node.live.inst.read_real(vrs, out))?;
                at += vrs.len();
            }
            for (c, vrs, ps) in &lv.sets {
                s.set_buf.clear();
                s.set_buf.extend(ps.iter().map(|&p| buf[p]));
                let node = &self.nodes[*c];
                node.live.ok(node.live.inst.write_real(vrs, &s.set_buf))?;
            }
        }
        Ok(())
    }

    /// Sets time and (unscaled) states of every component, then the inputs.
    fn load(&self, t: f64, xi: &[f64], s: &mut Scratch) -> Result<(), HarnessError> {
        for ((x, &v), &sc) in s.x.iter_mut().zip(xi).zip(&self.scale) {
            *x = v * sc;
        }
        for node in &self.nodes {
            node.live.ok(node.live.inst.set_time_to(t))?;
            if node.nx > 0 {
                let x = &s.x[node.x0..node.x0 + node.nx];
                node.live.ok(node.live.inst.write_states(x))?;
            }
        }
        self.propagate(t, s)
    }

    /// dξ/dt at (t, ξ).
    fn rhs(&self, t: f64, xi: &[f64], dxi: &mut [f64]) -> Result<(), HarnessError> {
        let mut s = self.scratch.borrow_mut();
        let s = &mut *s;
        self.load(t, xi, s)?;
        for node in &self.nodes {
            if node.nx > 0 {
                let dx = &mut s.dx[node.x0..node.x0 + node.nx];
                node.live.ok(node.live.inst.read_derivatives(dx))?;
            }
        }
        for ((d, &v), &sc) in dxi.iter_mut().zip(&s.dx).zip(&self.scale) {
            *d = v / sc;
        }
        Ok(())
    }

    /// The event indicators at (t, ξ) into `z`.
    fn indicators(&self, t: f64, xi: &[f64], z: &mut [f64]) -> Result<(), HarnessError> {
        let mut s = self.scratch.borrow_mut();
        self.load(t, xi, &mut s)?;
        for node in &self.nodes {
            if node.nz > 0 {
                let z = &mut z[node.z0..node.z0 + node.nz];
                node.live.ok(node.live.inst.read_indicators(z))?;
            }
        }
        Ok(())
    }

    /// `fmi2CompletedIntegratorStep` of every component at (t, ξ): (enter event mode,
    /// terminate).
    fn completed_step(&self, t: f64, xi: &[f64]) -> Result<(bool, bool), HarnessError> {
        let mut s = self.scratch.borrow_mut();
        self.load(t, xi, &mut s)?;
        let (mut enter, mut stop) = (false, false);
        for node in &self.nodes {
            let not_needed = node
                .live
                .inst
                .model_description()
                .model_exchange
                .as_ref()
                .is_some_and(|m| m.completed_integrator_step_not_needed);
            if not_needed {
                continue;
            }
            let (e, t) = node
                .live
                .inst
                .integrator_step_done(true)
                .map_err(|e| node.live.annotate(e))?;
            enter |= e;
            stop |= t;
        }
        Ok((enter, stop))
    }
}

/// Whether an indicator changed sign between `a` and `b` (z ≤ 0 against z > 0).
fn crossed(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).any(|(&p, &q)| (p > 0.0) != (q > 0.0))
}

/// The last right-hand-side calls (time and state), to recover the state at a step end.
const RING: usize = 6;

/// What ended an integration run (beside reaching its end).
enum RunEnd {
    /// An indicator changed sign in the accepted step ending at (t, ξ).
    Crossing { t: f64, xi: Vec<f64> },
    /// An FMU asked for event mode (or to terminate) after the step ending at (t, ξ).
    StepEvent {
        t: f64,
        xi: Vec<f64>,
        terminate: bool,
    },
}

/// What a run leaves behind: the last accepted step end before its end (or its start), with
/// the indicators there, and why it ended.
#[derive(Default)]
struct RunOut {
    t_prev: f64,
    xi_prev: Vec<f64>,
    z_prev: Vec<f64>,
    end: Option<RunEnd>,
    last_h: f64,
}

/// The `ode_solvers` face of the master for one run.
struct Run<'m> {
    m: &'m Master,
    /// Look for events after accepted steps (off while locating one).
    detect: bool,
    /// Accepted steps ending at or after this time are the overshoot past the run's last
    /// output point: nothing is done after them.
    detect_until: f64,
    ring: RefCell<VecDeque<(f64, Vec<f64>)>>,
    out: &'m RefCell<RunOut>,
    z: Vec<f64>,
}

impl<'m> Run<'m> {
    fn new(m: &'m Master, out: &'m RefCell<RunOut>, detect: bool, until: f64) -> Self {
        Run {
            m,
            detect,
            detect_until: until,
            ring: RefCell::new(VecDeque::with_capacity(RING)),
            out,
            z: vec![0.0; m.nz],
        }
    }

    /// The state the right-hand side was last called with at exactly time `t`.
    fn state_at(&self, t: f64) -> Option<Vec<f64>> {
        self.ring
            .borrow()
            .iter()
            .rev()
            .find(|(tt, _)| *tt == t)
            .map(|(_, y)| y[..self.m.n].to_vec())
    }
}

impl System<f64, DVector<f64>> for Run<'_> {
    fn system(&self, t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) {
        if self.detect {
            let mut ring = self.ring.borrow_mut();
            if ring.len() == RING {
                if let Some(mut old) = ring.pop_front() {
                    old.0 = t;
                    old.1.copy_from_slice(y.as_slice());
                    ring.push_back(old);
                }
            } else {
                ring.push_back((t, y.as_slice().to_vec()));
            }
        }
        let n = self.m.n;
        dy.fill(0.0);
        // The last entry is the time itself (dτ/dt = 1): see `solver`.
        dy[n] = 1.0;
        if self.m.failed() {
            return;
        }
        let tau = y[n];
        self.m.evals.set(self.m.evals.get() + 1);
        if let Err(e) = self
            .m
            .rhs(tau, &y.as_slice()[..n], &mut dy.as_mut_slice()[..n])
        {
            self.m.fail(HarnessError::Simulation {
                time: tau,
                source: Box::new(e),
            });
            dy.as_mut_slice()[..n].fill(0.0);
        }
    }

    fn solout(&mut self, t: f64, y: &DVector<f64>, _dy: &DVector<f64>) -> bool {
        if self.m.failed() {
            return true;
        }
        let mut out = self.out.borrow_mut();
        if !self.detect {
            out.last_h = t - out.t_prev;
            // Sparse output: `y` is the state at the step end.
            out.t_prev = t;
            out.xi_prev.copy_from_slice(&y.as_slice()[..self.m.n]);
            return false;
        }
        if t >= self.detect_until {
            return false;
        }
        // The next run starts with the last step size before the overshoot.
        out.last_h = t - out.t_prev;
        let Some(xi) = self.state_at(t) else {
            self.m.fail(HarnessError::Simulation {
                time: t,
                source: Box::new(HarnessError::InvalidArgument(
                    "internal: the step-end state is not among the last right-hand-side calls"
                        .into(),
                )),
            });
            return true;
        };
        let at = |e| HarnessError::Simulation {
            time: t,
            source: Box::new(e),
        };
        if self.m.nz > 0 {
            if let Err(e) = self.m.indicators(t, &xi, &mut self.z) {
                self.m.fail(at(e));
                return true;
            }
            if crossed(&out.z_prev, &self.z) {
                out.end = Some(RunEnd::Crossing { t, xi });
                return true;
            }
        }
        match self.m.completed_step(t, &xi) {
            Err(e) => {
                self.m.fail(at(e));
                return true;
            }
            Ok((enter, terminate)) if enter || terminate => {
                out.end = Some(RunEnd::StepEvent { t, xi, terminate });
                return true;
            }
            Ok(_) => {}
        }
        out.t_prev = t;
        out.xi_prev = xi;
        std::mem::swap(&mut out.z_prev, &mut self.z);
        false
    }
}

/// Integration settings of one run.
#[derive(Clone, Copy)]
struct Tol {
    rtol: f64,
    atol: f64,
    h_max: f64,
    n_max: u32,
}

/// DOP853 from (t0, ξ0) to t1: with dense output every `dense` s from t0, else sparse (one
/// result per accepted step, the last one exactly at t1). `h0` = 0 lets DOP853 choose the
/// first step.
///
/// The integrated vector is [ξ; τ] with dτ/dt = 1, and the right-hand side is evaluated at
/// the time τ taken from it rather than at the time DOP853 passes: `ode_solvers` 0.6.2 has
/// c₁₂ = 0 instead of 1 in its DOP853 tableau, so the twelfth stage of a non-autonomous
/// system is evaluated at the wrong time (the step size control then sees an O(h²) error and
/// takes tiny steps, ẍ = −ω²x + ω²t already fails as "stiff"). The stage values of τ are
/// t + h·Σⱼaᵢⱼ = t + h·cᵢ with the true cᵢ (the rows of the tableau's A are right).
fn solver<'m>(
    run: Run<'m>,
    t0: f64,
    t1: f64,
    dense: Option<f64>,
    xi0: &[f64],
    tol: Tol,
    h0: f64,
) -> Dop853<f64, DVector<f64>, Run<'m>> {
    let (dx, out) = match dense {
        Some(dx) => (dx, OutputType::Dense),
        None => (t1 - t0, OutputType::Sparse),
    };
    Dop853::from_param(
        run,
        t0,
        t1,
        dx,
        DVector::from_iterator(xi0.len() + 1, xi0.iter().copied().chain([t0])),
        tol.rtol,
        tol.atol,
        0.9,
        0.0,
        0.333,
        6.0,
        tol.h_max.min(t1 - t0),
        h0.min(t1 - t0).max(0.0),
        tol.n_max,
        // No stiffness test (a step count it is never a multiple of).
        u32::MAX,
        out,
    )
}

type SolverOutcome =
    Result<ode_solvers::dop_shared::Stats, ode_solvers::dop_shared::IntegrationError>;

/// The master's own error from a run, else `ode_solvers`' failure; else the run's counts.
fn run_result(
    m: &Master,
    r: SolverOutcome,
    t: f64,
    stats: &mut MeStats,
) -> Result<(), HarnessError> {
    if let Some(e) = m.error.borrow_mut().take() {
        return Err(e);
    }
    let st = r.map_err(|e| HarnessError::Simulation {
        time: t,
        source: Box::new(HarnessError::InvalidArgument(format!("DOP853: {e}"))),
    })?;
    stats.accepted_steps += u64::from(st.accepted_steps);
    stats.rejected_steps += u64::from(st.rejected_steps);
    Ok(())
}

/// The state at `t1` from (t0, ξ0), without event detection (for locating an event).
fn advance(
    m: &Master,
    t0: f64,
    xi0: &[f64],
    t1: f64,
    tol: Tol,
    stats: &mut MeStats,
) -> Result<Vec<f64>, HarnessError> {
    if t1 <= t0 {
        return Ok(xi0.to_vec());
    }
    let out = RefCell::new(RunOut {
        t_prev: t0,
        xi_prev: xi0.to_vec(),
        ..Default::default()
    });
    let run = Run::new(m, &out, false, f64::INFINITY);
    let mut s = solver(run, t0, t1, None, xi0, tol, t1 - t0);
    let r = s.integrate();
    run_result(m, r, t0, stats)?;
    s.y_out()
        .last()
        .map(|y| y.as_slice()[..m.n].to_vec())
        .ok_or_else(|| HarnessError::InvalidArgument("internal: DOP853 gave no state".into()))
}

/// Locates the first sign change of the indicators in (t_lo, t_hi] by bisection: returns the
/// right end of the final bracket (where the sign has changed) and the state there.
#[allow(clippy::too_many_arguments)]
fn locate(
    m: &Master,
    t_lo: f64,
    xi_lo: &[f64],
    z_lo: &[f64],
    t_hi: f64,
    xi_hi: &[f64],
    tol: Tol,
    stats: &mut MeStats,
) -> Result<(f64, Vec<f64>), HarnessError> {
    let eps = 1e-12 + 1e-14 * t_hi.abs();
    let (mut a, mut b) = (t_lo, t_hi);
    let mut xb = xi_hi.to_vec();
    let mut z = vec![0.0; m.nz];
    while b - a > eps {
        let mid = 0.5 * (a + b);
        if mid <= a || mid >= b {
            break;
        }
        let xm = advance(m, t_lo, xi_lo, mid, tol, stats)?;
        m.indicators(mid, &xm, &mut z)?;
        if crossed(z_lo, &z) {
            b = mid;
            xb = xm;
        } else {
            a = mid;
        }
    }
    Ok((b, xb))
}

/// Runs the event iteration at time t with the states ξ (the FMUs must be in continuous-time
/// mode, or in event mode after initialisation with `in_event_mode`). Returns (terminate,
/// states changed, nominals changed, warnings).
fn event_iteration(
    m: &Master,
    t: f64,
    xi: &[f64],
    in_event_mode: bool,
) -> Result<(bool, bool, bool, Vec<usize>), HarnessError> {
    {
        let mut s = m.scratch.borrow_mut();
        if !in_event_mode {
            m.load(t, xi, &mut s)?;
            for node in &m.nodes {
                node.live.ok(node.live.inst.event_mode())?;
            }
        }
    }
    let (mut terminate, mut values, mut nominals) = (false, false, false);
    let mut warned = Vec::new();
    const MAX_ITERATIONS: usize = 100;
    let mut converged = false;
    for _ in 0..MAX_ITERATIONS {
        {
            let mut s = m.scratch.borrow_mut();
            m.propagate(t, &mut s)?;
        }
        let mut again = false;
        for (i, node) in m.nodes.iter().enumerate() {
            let before = node.live.inst.log_len();
            let info = node
                .live
                .inst
                .discrete_states()
                .map_err(|e| node.live.annotate(e))?;
            if node
                .live
                .inst
                .log_since(before)
                .iter()
                .any(|r| r.status == Status::Warning)
                && !warned.contains(&i)
            {
                warned.push(i);
            }
            if info.next_event_time.is_some() {
                return Err(HarnessError::InvalidArgument(format!(
                    "component {:?} announces a time event at t = {}: time events are not \
                     supported by the Model-Exchange master",
                    node.live.name,
                    info.next_event_time.unwrap_or(f64::NAN)
                )));
            }
            again |= info.new_discrete_states_needed;
            terminate |= info.terminate_simulation;
            values |= info.values_of_continuous_states_changed;
            nominals |= info.nominals_of_continuous_states_changed;
        }
        if !again || terminate {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(HarnessError::InvalidArgument(format!(
            "the event iteration at t = {t} did not converge in {MAX_ITERATIONS} iterations"
        )));
    }
    for node in &m.nodes {
        node.live.ok(node.live.inst.continuous_time_mode())?;
    }
    Ok((terminate, values, nominals, warned))
}

/// Reads every component's states (and, with `nominals`, the scale) into ξ.
fn read_states(m: &mut Master, xi: &mut [f64], nominals: bool) -> Result<(), HarnessError> {
    let mut x = vec![0.0; m.n];
    for node in &m.nodes {
        if node.nx == 0 {
            continue;
        }
        let states = &mut x[node.x0..node.x0 + node.nx];
        node.live
            .inst
            .read_states(states)
            .map_err(|e| node.live.annotate(e))?;
        if nominals {
            let mut nom = vec![1.0; node.nx];
            node.live
                .inst
                .read_nominals(&mut nom)
                .map_err(|e| node.live.annotate(e))?;
            for (k, s) in nom.iter().enumerate() {
                m.scale[node.x0 + k] = if s.is_finite() && *s > 0.0 { *s } else { 1.0 };
            }
        }
    }
    for ((v, &xv), &s) in xi.iter_mut().zip(&x).zip(&m.scale) {
        *v = xv / s;
    }
    Ok(())
}

/// The output points t₀ + k·Δ ≤ stop, and the stop time if it is not one of them.
fn output_points(o: &MeOptions) -> Result<Vec<f64>, HarnessError> {
    let (t0, stop, h) = (o.start_time, o.stop_time, o.output_interval);
    let bad = |m: String| Err(HarnessError::InvalidArgument(m));
    if !t0.is_finite() || !stop.is_finite() || stop < t0 {
        return bad(format!("invalid time interval [{t0}, {stop}]"));
    }
    if !(h.is_finite() && h > 0.0) {
        return bad(format!("invalid output interval {h}"));
    }
    if (stop - t0) / h > 1e8 {
        return bad("more than 1e8 output points".into());
    }
    if !(o.rtol.is_finite() && o.rtol > 0.0 && o.rtol < 1.0) {
        return bad(format!("invalid relative tolerance {}", o.rtol));
    }
    if let Some(a) = o.atol {
        if !(a.is_finite() && a > 0.0) {
            return bad(format!("invalid absolute tolerance {a}"));
        }
    }
    let ratio = (stop - t0) / h;
    let nearest = ratio.round();
    let n = if (ratio - nearest).abs() <= 1e-9 * nearest.max(1.0) {
        nearest
    } else {
        ratio.floor()
    } as u64;
    let mut p: Vec<f64> = (0..=n).map(|k| t0 + k as f64 * h).collect();
    if let Some(last) = p.last_mut() {
        if (*last - stop).abs() <= 1e-9 * h {
            *last = stop;
        }
    }
    if p.last().is_some_and(|&l| l < stop) {
        p.push(stop);
    }
    Ok(p)
}

/// Integrates the coupled ME FMUs from `options.start_time` to `options.stop_time` as one ODE
/// system (see the module docs for the right-hand side, the events and the output).
///
/// Order of calls per component: `fmi2Instantiate(fmi2ModelExchange)`, parameters,
/// `fmi2SetupExperiment(rtol, t0)`, `fmi2EnterInitializationMode`, the table inputs and the
/// connections at t₀ (causal order), `fmi2ExitInitializationMode`, the event iteration,
/// `fmi2EnterContinuousTimeMode`, `fmi2GetContinuousStates`,
/// `fmi2GetNominalsOfContinuousStates`; then the integration; finally `fmi2Terminate`.
pub fn me_simulate(
    components: &[Component<'_>],
    connections: &[Connection],
    options: &MeOptions,
) -> Result<MeResult, HarnessError> {
    let names: Vec<&str> = components.iter().map(|c| c.name.as_str()).collect();
    for (i, n) in names.iter().enumerate() {
        if n.is_empty() || n.contains('.') {
            return Err(HarnessError::InvalidArgument(format!(
                "component name {n:?} must be non-empty and contain no '.'"
            )));
        }
        if names[..i].contains(n) {
            return Err(HarnessError::InvalidArgument(format!(
                "two components are named {n:?}"
            )));
        }
    }
    let mds: Vec<&ModelDescription> = components
        .iter()
        .map(|c| c.fmu.model_description())
        .collect();
    for (c, md) in components.iter().zip(&mds) {
        md.model_exchange()?;
        if !c.fmu.supports_model_exchange() {
            return Err(HarnessError::InvalidArgument(format!(
                "component {:?}: the binary does not export the model-exchange functions",
                c.name
            )));
        }
    }
    // Connections, resolved and in causal order.
    let mut links = Vec::with_capacity(connections.len());
    let mut source_deps = Vec::with_capacity(connections.len());
    let mut dst_index = Vec::with_capacity(connections.len());
    let mut link_names = Vec::with_capacity(connections.len());
    for c in connections {
        let (si, sv) = resolve(&names, &mds, &c.from)?;
        let (di, dv) = resolve(&names, &mds, &c.to)?;
        let bad = |m: String| Err(HarnessError::InvalidArgument(m));
        if sv.causality != Causality::Output || dv.causality != Causality::Input {
            return bad(format!(
                "connection {} → {}: must go from an output to an input",
                c.from, c.to
            ));
        }
        if sv.base_type() != BaseType::Real || dv.base_type() != BaseType::Real {
            return bad(format!(
                "connection {} → {}: only Real variables can be connected",
                c.from, c.to
            ));
        }
        if links
            .iter()
            .any(|l: &Link| l.dst == di && l.dst_vr == dv.scalar_ref())
        {
            return bad(format!("input {} is connected twice", c.to));
        }
        let index_of = |md: &ModelDescription, vr: u32, name: &str| {
            md.variables()
                .iter()
                .position(|v| v.name == name && v.scalar_ref() == vr)
                .map(|i| i as u32 + 1)
                .unwrap_or(0)
        };
        let s_index = index_of(mds[si], sv.scalar_ref(), &sv.name);
        source_deps.push(input_dependencies(mds[si], s_index));
        dst_index.push(index_of(mds[di], dv.scalar_ref(), &dv.name));
        links.push(Link {
            src: si,
            src_vr: sv.scalar_ref(),
            dst: di,
            dst_vr: dv.scalar_ref(),
        });
        link_names.push(format!("{} → {}", c.from, c.to));
    }
    let level_members = causal_levels(&links, &source_deps, &dst_index, &link_names)?;
    let levels: Vec<Level> = level_members
        .iter()
        .map(|m| build_level(&links, m))
        .collect();
    // External inputs.
    let mut external: Vec<(usize, Vec<u32>, Vec<usize>)> = Vec::new();
    if let Some(table) = &options.inputs {
        for (col, full) in table.names().iter().enumerate() {
            let (i, v) = resolve(&names, &mds, full)?;
            if v.causality != Causality::Input || v.base_type() != BaseType::Real {
                return Err(HarnessError::InvalidArgument(format!(
                    "input table column {full}: not a Real input"
                )));
            }
            if links
                .iter()
                .any(|l| l.dst == i && l.dst_vr == v.scalar_ref())
            {
                return Err(HarnessError::InvalidArgument(format!(
                    "input table column {full}: the input is connected"
                )));
            }
            match external.iter_mut().find(|(c, _, _)| *c == i) {
                Some((_, refs, cols)) => {
                    refs.push(v.scalar_ref());
                    cols.push(col);
                }
                None => external.push((i, vec![v.scalar_ref()], vec![col])),
            }
        }
    }
    // Parameters and recorded variables.
    let mut params = Vec::with_capacity(components.len());
    for (c, md) in components.iter().zip(&mds) {
        let mut p = Vec::with_capacity(c.parameters.len());
        for (name, value) in &c.parameters {
            let full = format!("{}.{name}", c.name);
            let v = md
                .variable(name)
                .ok_or_else(|| HarnessError::UnknownVariable(full.clone()))?;
            check_parameter(&full, v, value)?;
            p.push((v, value));
        }
        params.push(p);
    }
    let mut groups: Vec<RecordGroup> = components.iter().map(|_| Default::default()).collect();
    for (pos, full) in options.outputs.iter().enumerate() {
        let (i, v) = resolve(&names, &mds, full)?;
        let g = &mut groups[i];
        let slot = match v.base_type() {
            BaseType::Real => &mut g.real,
            BaseType::Integer | BaseType::Enumeration => &mut g.integer,
            BaseType::Boolean => &mut g.boolean,
            BaseType::String => {
                return Err(HarnessError::InvalidArgument(format!(
                    "{full} is a String variable and cannot be recorded"
                )))
            }
        };
        slot.0.push(v.scalar_ref());
        slot.1.push(pos);
    }
    let points = output_points(options)?;
    let t0 = options.start_time;
    let at = |time: f64| {
        move |e: HarnessError| match e {
            e @ HarnessError::Simulation { .. } => e,
            e => HarnessError::Simulation {
                time,
                source: Box::new(e),
            },
        }
    };

    // Instantiate and initialise.
    let mut nodes = Vec::with_capacity(components.len());
    let (mut nx, mut nz) = (0, 0);
    for (c, md) in components.iter().zip(&mds) {
        let live = instantiate(
            c,
            Interface::ModelExchange,
            options.logging_on,
            options.echo_log,
            "model exchange",
        )?;
        let n_states = md.model_structure.derivatives.len();
        let n_ind = md.event_indicator_count();
        nodes.push(Node {
            live,
            x0: nx,
            nx: n_states,
            z0: nz,
            nz: n_ind,
        });
        nx += n_states;
        nz += n_ind;
    }
    let mut m = Master {
        levels,
        external,
        table: options.inputs.clone(),
        scale: vec![1.0; nx],
        n: nx,
        nz,
        scratch: RefCell::new(Scratch {
            x: vec![0.0; nx],
            dx: vec![0.0; nx],
            levels: level_members.iter().map(|l| vec![0.0; l.len()]).collect(),
            set_buf: Vec::new(),
            inputs: Vec::with_capacity(options.inputs.as_ref().map_or(0, |t| t.names().len())),
        }),
        error: RefCell::new(None),
        evals: Cell::new(0),
        nodes,
    };
    for (node, p) in m.nodes.iter().zip(&params) {
        for (v, value) in p.iter().filter(|(v, _)| !in_initialization(v)) {
            set_parameter(&node.live, v, value).map_err(at(t0))?;
        }
        node.live
            .ok(node
                .live
                .inst
                .enter_initialization(Some(options.rtol), t0, None))
            .map_err(at(t0))?;
        for (v, value) in p.iter().filter(|(v, _)| in_initialization(v)) {
            set_parameter(&node.live, v, value).map_err(at(t0))?;
        }
    }
    {
        let mut s = m.scratch.borrow_mut();
        m.propagate(t0, &mut s).map_err(at(t0))?;
    }
    for node in &m.nodes {
        node.live
            .ok(node.live.inst.exit_initialization())
            .map_err(at(t0))?;
    }
    let mut xi = vec![0.0; nx];
    let mut warnings = Vec::new();
    let (mut terminate, _, _, warned) = event_iteration(&m, t0, &xi, true).map_err(at(t0))?;
    warnings.extend(warned.into_iter().map(|i| StepWarning {
        time: t0,
        component: names[i].to_string(),
    }));
    read_states(&mut m, &mut xi, options.atol.is_none()).map_err(at(t0))?;
    let tol = Tol {
        rtol: options.rtol,
        atol: options.atol.unwrap_or(options.rtol),
        h_max: options.max_step.unwrap_or(f64::INFINITY),
        n_max: options.max_steps,
    };

    let mut stats = MeStats {
        states: nx,
        event_indicators: nz,
        ..Default::default()
    };
    let mut columns = vec![Vec::with_capacity(points.len()); options.outputs.len()];
    let mut time = Vec::with_capacity(points.len());
    let record_at = |m: &Master,
                     t: f64,
                     state: &[f64],
                     columns: &mut [Vec<f64>],
                     time: &mut Vec<f64>|
     -> Result<(), HarnessError> {
        {
            let mut s = m.scratch.borrow_mut();
            m.load(t, state, &mut s)?;
        }
        let lives: Vec<&Live> = m.nodes.iter().map(|n| &n.live).collect();
        record(&lives, &groups, columns)?;
        time.push(t);
        Ok(())
    };
    record_at(&m, t0, &xi, &mut columns, &mut time).map_err(at(t0))?;
    let mut next = 1; // index of the next output point to record
    let mut t = t0;
    let mut z = vec![0.0; nz];
    if nz > 0 {
        m.indicators(t, &xi, &mut z).map_err(at(t))?;
    }
    let mut h0 = 0.0;
    // The last point of the regular grid (the stop time may follow off the grid).
    let n_pts = points.len();
    let grid_last = if n_pts >= 2
        && (points[n_pts - 1] - points[n_pts - 2] - options.output_interval).abs()
            > 1e-9 * options.output_interval
    {
        n_pts - 2
    } else {
        n_pts - 1
    };
    let near = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + b.abs());
    while !terminate && next < n_pts {
        // On the grid: one dense run to the last grid point; off it (after an event, or
        // before an off-grid stop time): a sparse run to the next output point exactly.
        let dense =
            (near(t, points[next - 1]) && next <= grid_last).then_some(options.output_interval);
        let target = if dense.is_some() {
            points[grid_last]
        } else {
            points[next]
        };
        let (overshoot, until) = match dense {
            Some(dt) => (1e-3 * dt, target + 0.5e-3 * dt),
            None => (0.0, f64::INFINITY),
        };
        let out = RefCell::new(RunOut {
            t_prev: t,
            xi_prev: xi.clone(),
            z_prev: z.clone(),
            ..Default::default()
        });
        let run = Run::new(&m, &out, true, until);
        let mut dop = solver(run, t, target + overshoot, dense, &xi, tol, h0);
        let r = dop.integrate();
        run_result(&m, r, t, &mut stats).map_err(at(t))?;
        let (ts, ys) = (dop.x_out().clone(), dop.y_out().clone());
        drop(dop);
        let out = out.into_inner();
        if out.last_h > 0.0 {
            h0 = out.last_h;
        }
        // Where this run's trajectory holds up to, the state there, and what happens there.
        let (mut t_end, mut xi_end, mut event, mut stop_now);
        let mut crossing = None;
        match out.end {
            None => {
                xi_end = if dense.is_some() {
                    ys.iter()
                        .zip(&ts)
                        .rev()
                        .find(|(_, &tt)| near(tt, target))
                        .map(|(y, _)| y.as_slice()[..nx].to_vec())
                } else {
                    ys.last().map(|y| y.as_slice()[..nx].to_vec())
                }
                .ok_or_else(|| {
                    at(target)(HarnessError::InvalidArgument(
                        "internal: no DOP853 state at the run's end".into(),
                    ))
                })?;
                t_end = target;
                (event, stop_now) = (false, false);
                if dense.is_some() {
                    // The steps past the last accepted one before `target` were not checked.
                    let mut zt = vec![0.0; nz];
                    if nz > 0 {
                        m.indicators(t_end, &xi_end, &mut zt).map_err(at(t_end))?;
                    }
                    if nz > 0 && crossed(&out.z_prev, &zt) {
                        crossing = Some((t_end, xi_end.clone()));
                    } else {
                        let (enter, term) = m.completed_step(t_end, &xi_end).map_err(at(t_end))?;
                        event = enter || term;
                        stop_now = term;
                    }
                }
            }
            Some(RunEnd::StepEvent { t, xi, terminate }) => {
                (t_end, xi_end, event, stop_now) = (t, xi, true, terminate);
            }
            Some(RunEnd::Crossing { t, xi }) => {
                crossing = Some((t, xi.clone()));
                (t_end, xi_end, event, stop_now) = (t, xi, true, false);
            }
        }
        if let Some((t_hi, xi_hi)) = crossing {
            let (te, xe) = locate(
                &m,
                out.t_prev,
                &out.xi_prev,
                &out.z_prev,
                t_hi,
                &xi_hi,
                tol,
                &mut stats,
            )
            .map_err(at(out.t_prev))?;
            let (_, term) = m.completed_step(te, &xe).map_err(at(te))?;
            (t_end, xi_end, event, stop_now) = (te, xe, true, term);
        }
        // Record the output points this run covered (up to t_end: left limits at an event).
        if dense.is_some() {
            for (tt, y) in ts.iter().zip(&ys).skip(1) {
                if next >= n_pts || *tt > t_end + 1e-9 * (1.0 + t_end.abs()) {
                    break;
                }
                if !near(*tt, points[next]) {
                    continue;
                }
                record_at(
                    &m,
                    points[next],
                    &y.as_slice()[..nx],
                    &mut columns,
                    &mut time,
                )
                .map_err(at(points[next]))?;
                next += 1;
            }
        } else if near(t_end, points[next]) {
            record_at(&m, points[next], &xi_end, &mut columns, &mut time)
                .map_err(at(points[next]))?;
            next += 1;
        }
        t = if !event && near(t_end, points[next - 1]) {
            points[next - 1]
        } else {
            t_end
        };
        xi = xi_end;
        if event {
            stats.event_times.push(t);
            let (term, values, nominals, warned) =
                event_iteration(&m, t, &xi, false).map_err(at(t))?;
            warnings.extend(warned.into_iter().map(|i| StepWarning {
                time: t,
                component: names[i].to_string(),
            }));
            let rescale = nominals && options.atol.is_none();
            if values || rescale {
                read_states(&mut m, &mut xi, rescale).map_err(at(t))?;
            }
            terminate = term || stop_now;
        }
        if nz > 0 {
            m.indicators(t, &xi, &mut z).map_err(at(t))?;
        }
    }
    stats.rhs_evaluations = m.evals.get();
    for node in &m.nodes {
        node.live.ok(node.live.inst.finish()).map_err(at(t))?;
    }
    let logs = m
        .nodes
        .iter()
        .map(|n| (n.live.name.clone(), n.live.inst.log()))
        .collect();
    Ok(MeResult {
        result: CosimResult {
            time,
            names: options.outputs.clone(),
            columns,
            warnings,
            logs,
        },
        stats,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The vehicle–bridge connections in the order of `railvib cosim`: wheel_load → force,
    /// x_wheelset → x_load, rail_z → rail_z. Component 0 is the vehicle (inputs rail_z = 30,
    /// outputs wheel_load depending on rail_z, x_wheelset on nothing), 1 the bridge (rail_z
    /// depending on x_load = 11, not on force = 1).
    #[test]
    fn connections_are_ordered_by_their_dependencies() {
        let links = [
            Link {
                src: 0,
                src_vr: 7,
                dst: 1,
                dst_vr: 1,
            }, // wheel_load → force
            Link {
                src: 0,
                src_vr: 8,
                dst: 1,
                dst_vr: 11,
            }, // x_wheelset → x_load
            Link {
                src: 1,
                src_vr: 20,
                dst: 0,
                dst_vr: 30,
            }, // rail_z → rail_z
        ];
        // 1-based variable indices: vehicle rail_z input = 3; bridge force = 1, x_load = 2.
        let dst_index = [1, 2, 3];
        let deps = vec![vec![3], vec![], vec![2]];
        let names: Vec<String> = (0..3).map(|i| format!("c{i}")).collect();
        let levels = causal_levels(&links, &deps, &dst_index, &names).unwrap();
        assert_eq!(levels, vec![vec![1], vec![2], vec![0]]);
        let lv = build_level(&links, &levels[2]);
        assert_eq!(lv.gets, vec![(0, vec![7])]);
        assert_eq!(lv.sets, vec![(1, vec![1], vec![0])]);
        // If rail_z depended on force, the three would form a loop.
        let looped = vec![vec![3], vec![], vec![1, 2]];
        let err = causal_levels(&links, &looped, &dst_index, &names).unwrap_err();
        assert!(err.to_string().contains("algebraic loop"), "{err}");
    }

    #[test]
    fn sign_changes_count_zero_as_non_positive() {
        assert!(crossed(&[1.0, 2.0], &[1.0, -1.0]));
        assert!(crossed(&[1.0], &[0.0]));
        assert!(!crossed(&[0.0], &[-1.0]));
        assert!(crossed(&[-1.0], &[1e-300]));
    }
}
