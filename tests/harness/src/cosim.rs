//! A fixed-step co-simulation master for several FMUs coupled by name.
//!
//! The system is a list of [`Component`]s (an [`Fmu`], an instance name, parameters) and a list
//! of [`Connection`]s, each from a Real `causality="output"` of one component to a Real
//! `causality="input"` of another, written `"component.variable"` (the component name is the
//! text before the first `.`, so variable names may contain dots). Names are resolved to value
//! references once, before any FMU is instantiated, so a misspelt name fails with
//! [`HarnessError::UnknownVariable`] and nothing runs.
//!
//! The components may be FMI 2.0 or FMI 3.0 FMUs, in any mix ([`crate::FmiInstance`]): names
//! are those of the scalar view (an FMI 3.0 array element is `name[k]`, as in FMI 2.0), and
//! the calls below are written with their FMI 2.0 names; an FMI 3.0 component gets its
//! edition's (`fmi3SetFloat64` of whole arrays, `fmi3DoStep`, …). FMI 3.0 has no
//! `fmi2SetRealInputDerivatives`: its input derivatives are inputs of their own, `der(u)` and
//! `der(u,2)` (a Float64 input whose `derivative` names u), and an FMI 3.0 component that
//! declares them "can interpolate inputs" here and gets its derivatives through them
//! (`fmi3SetFloat64`); one that declares none holds its inputs over the step, whatever
//! [`Extrapolation`] says.
//!
//! # The communication step
//!
//! The master steps every component from t_k to t_{k+1} = t_k + h. The value of a connection is
//! its source output y; y_k is its value at t_k.
//!
//! * [`Scheme::Jacobi`]: every component steps with the outputs of t_k; the new outputs are
//!   exchanged after all have stepped (parallelisable, both directions lag by one step).
//! * [`Scheme::GaussSeidel`]: the components step one after the other in the order given; an
//!   input whose source has already stepped gets the fresh y_{k+1}, the others y_k.
//!
//! Input extrapolation for FMUs that declare `canInterpolateInputs` (others always get held
//! values, as with [`Extrapolation::None`]):
//!
//! * [`Extrapolation::None`]: the value is set with `fmi2SetReal` and held over the step
//!   (zero-order hold: y_k, or y_{k+1} for a source that already stepped in Gauss–Seidel).
//! * [`Extrapolation::Linear`]: additionally `fmi2SetRealInputDerivatives` (order 1) gives the
//!   slope over the step. For a source not yet stepped: value y_k, slope ẏ_k from
//!   `fmi2GetRealOutputDerivatives` if [`CosimOptions::output_derivatives`] is on and the
//!   source FMU declares `maxOutputDerivativeOrder` ≥ 1, else (y_k − y_{k−1})/h_{k−1} from the
//!   last two communication points (0 on the first step, where there is no y_{−1}). For a
//!   source that already stepped (Gauss–Seidel): value y_k, slope (y_{k+1} − y_k)/h, i.e.
//!   linear *interpolation* between the two known points.
//!
//! Without extrapolation the coupling error is O(h); with linear extrapolation O(h²).
//!
//! # Initialisation
//!
//! Every component is instantiated, gets its parameters (before
//! `fmi2EnterInitializationMode`), `fmi2SetupExperiment(t0, stop)` and is initialised with its
//! inputs at their start values; the components are not iterated during initialisation. The
//! connection values at t0 are then the sources' outputs after `fmi2ExitInitializationMode`.
//!
//! [`CosimOptions::zero_initial_connectors`] starts them at 0 instead and
//! [`CosimOptions::accumulate_time`] computes the communication points as fmpy does
//! (t ← t + h while t < stop, instead of t0 + k·h): both together reproduce fmpy 0.3.32's
//! `simulate_ssp` exactly (a Jacobi master without extrapolation). fmpy stamps each result row
//! with the time at the *start* of the step that produced it; this master records at t0 and
//! then at every t_{k+1} with its own time, so fmpy's row k is row k + 1 here.
//!
//! # Results and errors
//!
//! The chosen variables (any non-String variable, `"component.variable"`) are recorded at t0
//! and at every communication point. A step that returns `fmi2Warning` is noted in
//! [`CosimResult::warnings`] and the run goes on; any status worse than that stops it with
//! [`HarnessError::Simulation`] (the time of the failed step) around [`HarnessError::Fmi`]
//! whose log ends with a record (category `fmi-harness`) naming the component.

use std::path::Path;

use crate::fmi_instance::{Checked, FmiInstance};
use crate::fmu::Fmu;
use crate::instance::{Interface, Status};
use crate::log::{LogRecord, HARNESS_CATEGORY};
use crate::model_description::{BaseType, Causality, ModelDescription, ScalarVariable};
use crate::simulate::StartValue;
use crate::HarnessError;

/// How the components are ordered within a communication step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scheme {
    /// All components step from the outputs at t_k.
    Jacobi,
    /// Components step in the given order; later ones see the fresh outputs at t_{k+1}.
    #[default]
    GaussSeidel,
}

impl Scheme {
    /// Parses `jacobi` or `gauss-seidel` (also `gauss_seidel`, `gs`).
    pub fn from_name(s: &str) -> Option<Scheme> {
        match s.trim().to_ascii_lowercase().as_str() {
            "jacobi" => Some(Scheme::Jacobi),
            "gauss-seidel" | "gauss_seidel" | "gaussseidel" | "gs" => Some(Scheme::GaussSeidel),
            _ => None,
        }
    }

    /// The name [`Scheme::from_name`] accepts.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Jacobi => "jacobi",
            Scheme::GaussSeidel => "gauss-seidel",
        }
    }
}

/// What an input does between two communication points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Extrapolation {
    /// Held (zero-order hold).
    None,
    /// Linear, passed as first derivative with `fmi2SetRealInputDerivatives`.
    #[default]
    Linear,
    /// As OMSimulator's master does it: the source's output derivative of the highest order N
    /// its FMU declares (`maxOutputDerivativeOrder`, capped by
    /// [`CosimOptions::max_derivative_order`]), read with `fmi2GetRealOutputDerivatives` at
    /// t_k and passed as the input derivative of order N only; the lower orders are not set,
    /// so the FMU takes them as 0. With N = 1 this is [`Extrapolation::Linear`] with the exact
    /// tangent; with N = 2 the input is u_k + ü_k τ²/2, no better than held.
    HighestOrder,
    /// Every order 1 … N the source's FMU declares (capped by
    /// [`CosimOptions::max_derivative_order`]), each read from its output derivatives at t_k
    /// and passed as the input derivative of that order: a Taylor extrapolation of order N.
    AllOrders,
}

impl Extrapolation {
    /// Parses `none` or `linear`.
    pub fn from_name(s: &str) -> Option<Extrapolation> {
        match s.trim().to_ascii_lowercase().as_str() {
            "none" | "hold" | "constant" => Some(Extrapolation::None),
            "linear" => Some(Extrapolation::Linear),
            "highest-order" => Some(Extrapolation::HighestOrder),
            "all-orders" => Some(Extrapolation::AllOrders),
            _ => None,
        }
    }

    /// The name [`Extrapolation::from_name`] accepts.
    pub fn name(self) -> &'static str {
        match self {
            Extrapolation::None => "none",
            Extrapolation::Linear => "linear",
            Extrapolation::HighestOrder => "highest-order",
            Extrapolation::AllOrders => "all-orders",
        }
    }

    /// Whether the input derivatives come from the sources' output derivatives of the orders
    /// their FMUs declare ([`Extrapolation::HighestOrder`], [`Extrapolation::AllOrders`]).
    fn uses_declared_orders(self) -> bool {
        matches!(self, Extrapolation::HighestOrder | Extrapolation::AllOrders)
    }
}

/// One FMU instance of the system.
#[derive(Debug, Clone)]
pub struct Component<'a> {
    /// Instance name; also the prefix of its variables in connections and outputs. Must be
    /// non-empty, unique and contain no `.`.
    pub name: String,
    /// The FMU it instantiates.
    pub fmu: &'a Fmu,
    /// Values set by name before `fmi2EnterInitializationMode` (Real, Integer or Boolean
    /// variables whose initial is exact or approx: parameters), or, for inputs, in
    /// Initialization Mode (their start values, connected or not: a coupled system can
    /// so start in its coupled equilibrium; the connections take over from the first step).
    pub parameters: Vec<(String, StartValue)>,
}

impl<'a> Component<'a> {
    /// A component without parameters.
    pub fn new(name: impl Into<String>, fmu: &'a Fmu) -> Self {
        Component {
            name: name.into(),
            fmu,
            parameters: Vec::new(),
        }
    }

    /// The same component with one more parameter value.
    pub fn with(mut self, name: impl Into<String>, value: StartValue) -> Self {
        self.parameters.push((name.into(), value));
        self
    }
}

/// Output `from` drives input `to`, both `"component.variable"`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Connection {
    /// The source: a Real output.
    pub from: String,
    /// The destination: a Real input (connected at most once).
    pub to: String,
}

impl Connection {
    /// A connection from `from` to `to`.
    pub fn new(from: impl Into<String>, to: impl Into<String>) -> Self {
        Connection {
            from: from.into(),
            to: to.into(),
        }
    }
}

/// Time grid, scheme and recording of a co-simulation run.
#[derive(Debug, Clone)]
pub struct CosimOptions {
    /// Start time t0.
    pub start_time: f64,
    /// Stop time. If it is not a whole number of steps after t0, the last step is shortened
    /// (every FMU must then declare `canHandleVariableCommunicationStepSize`), unless
    /// [`CosimOptions::accumulate_time`] is set.
    pub stop_time: f64,
    /// Communication step h.
    pub step_size: f64,
    /// Jacobi or Gauss–Seidel.
    pub scheme: Scheme,
    /// Held or linear inputs.
    pub extrapolation: Extrapolation,
    /// Start every connection at 0 instead of the source's output after initialisation (as
    /// fmpy's `simulate_ssp` does).
    pub zero_initial_connectors: bool,
    /// Communication points t ← t + h (accumulated, as fmpy's `simulate_ssp`), stepping while
    /// t < stop; instead of t0 + k·h ending exactly at the stop time.
    pub accumulate_time: bool,
    /// Variables to record, `"component.variable"` (any non-String variable).
    pub outputs: Vec<String>,
    /// `loggingOn` of `fmi2Instantiate`.
    pub logging_on: bool,
    /// Echo the FMUs' log records to stderr as they arrive.
    pub echo_log: bool,
    /// With linear extrapolation, take the slope of a source not yet stepped from its output
    /// derivative (`fmi2GetRealOutputDerivatives`, order 1) when its FMU provides them,
    /// instead of the backward difference of its last two outputs. Off by default: the exact
    /// tangent is not always the better extrapolation (a signal with content near ωh ≈ 1, like
    /// the vehicle's wheel loads at 1 ms, is extrapolated better by the secant).
    pub output_derivatives: bool,
    /// Caps the derivative order [`Extrapolation::HighestOrder`] and
    /// [`Extrapolation::AllOrders`] use below what the source FMUs declare as their
    /// `maxOutputDerivativeOrder` (`None`: what each declares).
    pub max_derivative_order: Option<u32>,
    /// A step that returns `fmi2Warning` stops the run with [`HarnessError::Simulation`], as
    /// in OMSimulator, instead of being noted in [`CosimResult::warnings`].
    pub warnings_are_failures: bool,
    /// With [`CosimOptions::accumulate_time`]: each step is min(h, stop − t), so the
    /// accumulated time ends exactly at the stop time, with a final step as small as the
    /// rounding left over (as OMSimulator does), instead of the last step overshooting it.
    pub end_at_stop: bool,
}

impl Default for CosimOptions {
    /// t ∈ [0, 1], h = 1 ms, Gauss–Seidel with linear extrapolation, nothing recorded.
    fn default() -> Self {
        CosimOptions {
            start_time: 0.0,
            stop_time: 1.0,
            step_size: 1e-3,
            scheme: Scheme::GaussSeidel,
            extrapolation: Extrapolation::Linear,
            zero_initial_connectors: false,
            accumulate_time: false,
            outputs: Vec::new(),
            logging_on: false,
            echo_log: false,
            output_derivatives: false,
            max_derivative_order: None,
            warnings_are_failures: false,
            end_at_stop: false,
        }
    }
}

impl CosimOptions {
    /// The master of fmpy 0.3.32's `simulate_ssp`: Jacobi, held inputs, connections starting at
    /// 0, accumulated communication points.
    pub fn fmpy_compatible(start_time: f64, stop_time: f64, step_size: f64) -> Self {
        CosimOptions {
            start_time,
            stop_time,
            step_size,
            scheme: Scheme::Jacobi,
            extrapolation: Extrapolation::None,
            zero_initial_connectors: true,
            accumulate_time: true,
            ..CosimOptions::default()
        }
    }

    /// A master that behaves as OMSimulator's (v3.0) fixed-step master does with these FMUs:
    /// Jacobi, the connections starting at the sources' outputs after initialisation, input
    /// derivatives of the highest declared order only ([`Extrapolation::HighestOrder`]), a
    /// step's `fmi2Warning` taken as a failure, and the communication points accumulated as
    /// t ← t + h with a last step min(h, stop − t).
    pub fn as_omsimulator(start_time: f64, stop_time: f64, step_size: f64) -> Self {
        CosimOptions {
            start_time,
            stop_time,
            step_size,
            scheme: Scheme::Jacobi,
            extrapolation: Extrapolation::HighestOrder,
            accumulate_time: true,
            end_at_stop: true,
            warnings_are_failures: true,
            ..CosimOptions::default()
        }
    }
}

/// A communication step after which a component returned `fmi2Warning`.
#[derive(Debug, Clone, PartialEq)]
pub struct StepWarning {
    /// Communication point at the start of the step.
    pub time: f64,
    /// The component's name.
    pub component: String,
}

/// Recorded trajectories of a co-simulation: one row per communication point.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CosimResult {
    /// Communication points, starting with t0.
    pub time: Vec<f64>,
    /// Recorded variables, `"component.variable"`.
    pub names: Vec<String>,
    /// `columns[j][k]` is `names[j]` at `time[k]` (Integer and Boolean values as f64).
    pub columns: Vec<Vec<f64>>,
    /// Steps after which a component returned `fmi2Warning`, in order.
    pub warnings: Vec<StepWarning>,
    /// Each component's log at the end of the run, in component order.
    pub logs: Vec<(String, Vec<LogRecord>)>,
}

impl CosimResult {
    /// The trajectory of `"component.variable"`.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|j| self.columns[j].as_slice())
    }

    /// The result as CSV text: header `time,<names…>`, full precision.
    pub fn to_csv_string(&self) -> String {
        let mut header: Vec<&str> = vec!["time"];
        header.extend(self.names.iter().map(String::as_str));
        let rows = (0..self.time.len())
            .map(|k| std::iter::once(self.time[k]).chain(self.columns.iter().map(move |c| c[k])));
        crate::csv::format(&header, rows)
    }

    /// Writes [`CosimResult::to_csv_string`] to `path`.
    pub fn write_csv(&self, path: &Path) -> Result<(), HarnessError> {
        std::fs::write(path, self.to_csv_string()).map_err(|source| HarnessError::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}

// ---- resolution ------------------------------------------------------------

/// Splits `"component.variable"` at the first dot.
pub(crate) fn split_name(full: &str) -> Result<(&str, &str), HarnessError> {
    match full.split_once('.') {
        Some((c, v)) if !c.is_empty() && !v.is_empty() => Ok((c, v)),
        _ => Err(HarnessError::InvalidArgument(format!(
            "{full:?} is not of the form \"component.variable\""
        ))),
    }
}

/// Finds `"component.variable"` among the components' model descriptions.
pub(crate) fn resolve<'m>(
    names: &[&str],
    mds: &[&'m ModelDescription],
    full: &str,
) -> Result<(usize, &'m ScalarVariable), HarnessError> {
    let (c, v) = split_name(full)?;
    let i = names.iter().position(|n| *n == c).ok_or_else(|| {
        HarnessError::InvalidArgument(format!(
            "{full:?}: no component named {c:?} (components: {})",
            names.join(", ")
        ))
    })?;
    let var = mds[i]
        .variable(v)
        .ok_or_else(|| HarnessError::UnknownVariable(full.to_string()))?;
    Ok((i, var))
}

/// Connections resolved to value references, grouped per component. A *signal* is one
/// distinct source output; several inputs may share it.
#[derive(Debug, Clone, Default, PartialEq)]
struct Plan {
    /// Owning component of each signal.
    owner: Vec<usize>,
    /// Per component: (signal, value reference of the connected input).
    inputs: Vec<Vec<(usize, u32)>>,
    /// Per component: (signal, value reference of the source output).
    sources: Vec<Vec<(usize, u32)>>,
    /// Per component: `canInterpolateInputs`.
    interpolates: Vec<bool>,
}

impl Plan {
    fn new(
        names: &[&str],
        mds: &[&ModelDescription],
        connections: &[Connection],
    ) -> Result<Plan, HarnessError> {
        let n = names.len();
        let mut plan = Plan {
            owner: Vec::new(),
            inputs: vec![Vec::new(); n],
            sources: vec![Vec::new(); n],
            interpolates: Vec::with_capacity(n),
        };
        for md in mds {
            plan.interpolates
                .push(md.co_simulation()?.can_interpolate_inputs);
        }
        let mut signal_of: Vec<((usize, u32), usize)> = Vec::new();
        let mut connected: Vec<(usize, u32, &str)> = Vec::new();
        for c in connections {
            let (si, sv) = resolve(names, mds, &c.from)?;
            let (di, dv) = resolve(names, mds, &c.to)?;
            let bad = |m: String| Err(HarnessError::InvalidArgument(m));
            if sv.causality != Causality::Output {
                return bad(format!(
                    "connection {} → {}: the source is not an output (causality {:?})",
                    c.from, c.to, sv.causality
                ));
            }
            if dv.causality != Causality::Input {
                return bad(format!(
                    "connection {} → {}: the destination is not an input (causality {:?})",
                    c.from, c.to, dv.causality
                ));
            }
            for (what, v) in [("source", sv), ("destination", dv)] {
                if v.base_type() != BaseType::Real {
                    return bad(format!(
                        "connection {} → {}: the {what} is {:?}; only Real variables can be \
                         connected",
                        c.from,
                        c.to,
                        v.base_type()
                    ));
                }
            }
            if let Some((_, _, other)) = connected
                .iter()
                .find(|(i, vr, _)| *i == di && *vr == dv.scalar_ref())
            {
                return bad(format!(
                    "input {} is connected twice (from {other} and from {})",
                    c.to, c.from
                ));
            }
            connected.push((di, dv.scalar_ref(), c.from.as_str()));
            let key = (si, sv.scalar_ref());
            let s = match signal_of.iter().find(|(k, _)| *k == key) {
                Some((_, s)) => *s,
                None => {
                    let s = plan.owner.len();
                    plan.owner.push(si);
                    plan.sources[si].push((s, sv.scalar_ref()));
                    signal_of.push((key, s));
                    s
                }
            };
            plan.inputs[di].push((s, dv.scalar_ref()));
        }
        Ok(plan)
    }
}

// ---- the step algorithm, independent of FMI --------------------------------

/// The calls the master makes on a component between communication points (implemented for
/// an [`FmiInstance`] of either edition, and by test doubles).
trait Slave {
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), HarnessError>;
    /// Input derivatives of one order over the next step.
    fn set_input_derivatives(
        &mut self,
        vrs: &[u32],
        order: u32,
        values: &[f64],
    ) -> Result<(), HarnessError>;
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), HarnessError>;
    /// Time derivatives of one order of outputs into `out`; `Ok(false)` if not provided.
    fn output_derivatives(
        &mut self,
        vrs: &[u32],
        order: u32,
        out: &mut [f64],
    ) -> Result<bool, HarnessError> {
        let _ = (vrs, order, out);
        Ok(false)
    }
    /// `Ok(true)` for fmi2Warning.
    fn do_step(&mut self, t: f64, h: f64) -> Result<bool, HarnessError>;
}

/// Connection values at the last two communication points and the one being computed.
#[derive(Debug, Clone)]
struct Signals {
    prev: Vec<f64>,
    cur: Vec<f64>,
    new: Vec<f64>,
    /// Step size between `prev` and `cur` (0 before the first step: no slope yet).
    h_prev: f64,
    /// The sources' output derivatives at `cur` and at `new`, where provided.
    rate: Vec<Option<f64>>,
    rate_new: Vec<Option<f64>>,
    /// Per signal, the order N of the derivatives [`Extrapolation::HighestOrder`] and
    /// [`Extrapolation::AllOrders`] use (0: none), and the derivatives of orders 1 … N at
    /// `cur` and at `new`.
    order: Vec<u32>,
    derivs: Vec<Vec<f64>>,
    derivs_new: Vec<Vec<f64>>,
}

impl Signals {
    fn new(initial: Vec<f64>) -> Self {
        Signals {
            prev: initial.clone(),
            new: initial.clone(),
            rate: vec![None; initial.len()],
            rate_new: vec![None; initial.len()],
            order: vec![0; initial.len()],
            derivs: vec![Vec::new(); initial.len()],
            derivs_new: vec![Vec::new(); initial.len()],
            cur: initial,
            h_prev: 0.0,
        }
    }

    /// Signal `s` uses derivatives up to `order`.
    fn with_order(mut self, plan: &Plan, orders: &[u32]) -> Self {
        for (s, &owner) in plan.owner.iter().enumerate() {
            self.order[s] = orders[owner];
            self.derivs[s] = vec![0.0; orders[owner] as usize];
            self.derivs_new[s] = vec![0.0; orders[owner] as usize];
        }
        self
    }
}

/// Reads every source output of component `i` into `dest`.
fn read_sources<S: Slave>(
    plan: &Plan,
    i: usize,
    slave: &mut S,
    dest: &mut [f64],
) -> Result<(), HarnessError> {
    let src = &plan.sources[i];
    if src.is_empty() {
        return Ok(());
    }
    let vrs: Vec<u32> = src.iter().map(|&(_, vr)| vr).collect();
    let mut v = vec![0.0; vrs.len()];
    slave.get_real(&vrs, &mut v)?;
    for (&(s, _), x) in src.iter().zip(v) {
        dest[s] = x;
    }
    Ok(())
}

/// Reads the first derivatives of every source output of component `i` into `dest` (None
/// where the component does not provide them).
fn read_rates<S: Slave>(
    plan: &Plan,
    i: usize,
    slave: &mut S,
    dest: &mut [Option<f64>],
) -> Result<(), HarnessError> {
    let src = &plan.sources[i];
    if src.is_empty() {
        return Ok(());
    }
    let vrs: Vec<u32> = src.iter().map(|&(_, vr)| vr).collect();
    let mut v = vec![0.0; vrs.len()];
    let provided = slave.output_derivatives(&vrs, 1, &mut v)?;
    for (&(s, _), x) in src.iter().zip(v) {
        dest[s] = provided.then_some(x);
    }
    Ok(())
}

/// Reads the output derivatives that [`Extrapolation::HighestOrder`] (`highest_only`: order
/// N alone) or [`Extrapolation::AllOrders`] (orders 1 … N) pass on, of every source output
/// of component `i`, into `dest` (`dest[s][k]`: order k + 1).
fn read_declared_orders<S: Slave>(
    plan: &Plan,
    i: usize,
    slave: &mut S,
    order: &[u32],
    highest_only: bool,
    dest: &mut [Vec<f64>],
) -> Result<(), HarnessError> {
    let src = &plan.sources[i];
    let Some(&(s0, _)) = src.first() else {
        return Ok(());
    };
    let n = order[s0];
    let vrs: Vec<u32> = src.iter().map(|&(_, vr)| vr).collect();
    let mut v = vec![0.0; vrs.len()];
    let first = if highest_only { n } else { 1 };
    for k in first.max(1)..=n {
        if !slave.output_derivatives(&vrs, k, &mut v)? {
            return Err(HarnessError::InvalidArgument(format!(
                "output derivatives of order {k} are not provided"
            )));
        }
        for (&(s, _), &x) in src.iter().zip(&v) {
            dest[s][k as usize - 1] = x;
        }
    }
    Ok(())
}

/// One communication step t → t + h of every component. Returns the indices of the
/// components that returned fmi2Warning; an error carries the failing component's index.
#[allow(clippy::too_many_arguments)]
fn macro_step<S: Slave>(
    plan: &Plan,
    slaves: &mut [S],
    sig: &mut Signals,
    t: f64,
    h: f64,
    scheme: Scheme,
    extrapolation: Extrapolation,
    use_rates: bool,
) -> Result<Vec<usize>, (usize, HarnessError)> {
    let mut warned = Vec::new();
    sig.new.clone_from(&sig.cur);
    sig.rate_new.clone_from(&sig.rate);
    sig.derivs_new.clone_from(&sig.derivs);
    let declared = extrapolation.uses_declared_orders();
    let highest_only = extrapolation == Extrapolation::HighestOrder;
    for (i, slave) in slaves.iter_mut().enumerate() {
        let inputs = &plan.inputs[i];
        if declared {
            if !inputs.is_empty() {
                set_declared_orders(plan, i, slave, sig, scheme, highest_only)
                    .map_err(|e| (i, e))?;
            }
            if slave.do_step(t, h).map_err(|e| (i, e))? {
                warned.push(i);
            }
            read_sources(plan, i, slave, &mut sig.new).map_err(|e| (i, e))?;
            read_declared_orders(
                plan,
                i,
                slave,
                &sig.order,
                highest_only,
                &mut sig.derivs_new,
            )
            .map_err(|e| (i, e))?;
            continue;
        }
        let linear = extrapolation == Extrapolation::Linear && plan.interpolates[i];
        if !inputs.is_empty() {
            let mut vrs = Vec::with_capacity(inputs.len());
            let mut values = Vec::with_capacity(inputs.len());
            let mut slopes = Vec::with_capacity(inputs.len());
            for &(s, vr) in inputs {
                // Gauss–Seidel: a source earlier in the order has already stepped to t + h.
                let fresh = scheme == Scheme::GaussSeidel && plan.owner[s] < i;
                let (value, slope) = match (fresh, linear) {
                    (true, true) => (sig.cur[s], (sig.new[s] - sig.cur[s]) / h),
                    (true, false) => (sig.new[s], 0.0),
                    (false, true) if sig.rate[s].is_some() => {
                        (sig.cur[s], sig.rate[s].unwrap_or(0.0))
                    }
                    (false, true) if sig.h_prev > 0.0 => {
                        (sig.cur[s], (sig.cur[s] - sig.prev[s]) / sig.h_prev)
                    }
                    (false, _) => (sig.cur[s], 0.0),
                };
                vrs.push(vr);
                values.push(value);
                slopes.push(slope);
            }
            slave.set_real(&vrs, &values).map_err(|e| (i, e))?;
            if linear {
                slave
                    .set_input_derivatives(&vrs, 1, &slopes)
                    .map_err(|e| (i, e))?;
            }
        }
        if slave.do_step(t, h).map_err(|e| (i, e))? {
            warned.push(i);
        }
        read_sources(plan, i, slave, &mut sig.new).map_err(|e| (i, e))?;
        if use_rates {
            read_rates(plan, i, slave, &mut sig.rate_new).map_err(|e| (i, e))?;
        }
    }
    std::mem::swap(&mut sig.prev, &mut sig.cur);
    std::mem::swap(&mut sig.cur, &mut sig.new);
    std::mem::swap(&mut sig.rate, &mut sig.rate_new);
    std::mem::swap(&mut sig.derivs, &mut sig.derivs_new);
    sig.h_prev = h;
    Ok(warned)
}

/// The inputs of component `i` for [`Extrapolation::HighestOrder`] / [`Extrapolation::AllOrders`]:
/// the values, then (if it can interpolate inputs) the derivatives of the sources' orders.
/// A source that already stepped (Gauss–Seidel) gives its fresh value, held.
fn set_declared_orders<S: Slave>(
    plan: &Plan,
    i: usize,
    slave: &mut S,
    sig: &Signals,
    scheme: Scheme,
    highest_only: bool,
) -> Result<(), HarnessError> {
    let inputs = &plan.inputs[i];
    let fresh = |s: usize| scheme == Scheme::GaussSeidel && plan.owner[s] < i;
    let vrs: Vec<u32> = inputs.iter().map(|&(_, vr)| vr).collect();
    let values: Vec<f64> = inputs
        .iter()
        .map(|&(s, _)| if fresh(s) { sig.new[s] } else { sig.cur[s] })
        .collect();
    slave.set_real(&vrs, &values)?;
    if !plan.interpolates[i] {
        return Ok(());
    }
    let top = inputs.iter().map(|&(s, _)| sig.order[s]).max().unwrap_or(0);
    for k in 1..=top {
        let (vrs, ds): (Vec<u32>, Vec<f64>) = inputs
            .iter()
            .filter(|&&(s, _)| {
                !fresh(s) && sig.order[s] >= k && (!highest_only || sig.order[s] == k)
            })
            .map(|&(s, vr)| (vr, sig.derivs[s][k as usize - 1]))
            .unzip();
        if !vrs.is_empty() {
            slave.set_input_derivatives(&vrs, k, &ds)?;
        }
    }
    Ok(())
}

/// The communication points and the step taken from each: t0 + k·h with the step exactly h
/// (the FMUs cache their discretisation per step size), the last one shortened to end at the
/// stop time if needed; or accumulated t ← t + h while t < stop.
fn time_grid(o: &CosimOptions) -> Result<(Vec<f64>, Vec<f64>), HarnessError> {
    let (t0, stop, h) = (o.start_time, o.stop_time, o.step_size);
    let bad = |m: String| Err(HarnessError::InvalidArgument(m));
    if !t0.is_finite() || !stop.is_finite() || stop < t0 {
        return bad(format!("invalid time interval [{t0}, {stop}]"));
    }
    if !(h.is_finite() && h > 0.0) {
        return bad(format!("invalid communication step {h}"));
    }
    let ratio = (stop - t0) / h;
    if ratio > 1e8 {
        return bad(format!("{ratio:.3e} communication steps is too many"));
    }
    let mut points = vec![t0];
    let mut steps = Vec::new();
    if o.accumulate_time {
        let mut t = t0;
        while t < stop {
            let step = if o.end_at_stop { h.min(stop - t) } else { h };
            steps.push(step);
            t += step;
            points.push(t);
        }
    } else {
        let nearest = ratio.round();
        let whole = (ratio - nearest).abs() <= 1e-9 * nearest.max(1.0);
        let n = if whole { nearest } else { ratio.ceil() } as u64;
        for k in 1..n {
            points.push(t0 + k as f64 * h);
            steps.push(h);
        }
        if n > 0 {
            let last = *points.last().unwrap_or(&t0);
            steps.push(if whole { h } else { stop - last });
            points.push(stop);
        }
    }
    Ok((points, steps))
}

// ---- FMI -------------------------------------------------------------------

/// An instance with the component name, for error messages.
pub(crate) struct Live {
    pub(crate) inst: Box<dyn FmiInstance>,
    pub(crate) name: String,
}

/// Instantiates component `c` for `interface`; a NULL from the instantiate function gets a
/// record naming the component (`master` says which master: "co-simulation", …).
pub(crate) fn instantiate(
    c: &Component<'_>,
    interface: Interface,
    logging_on: bool,
    echo: bool,
    master: &str,
) -> Result<Live, HarnessError> {
    let function = match (c.fmu.fmi_major(), interface) {
        (3, Interface::CoSimulation) => "fmi3InstantiateCoSimulation",
        (3, Interface::ModelExchange) => "fmi3InstantiateModelExchange",
        _ => "fmi2Instantiate",
    };
    let inst = c
        .fmu
        .instantiate_any(&c.name, interface, logging_on, echo)
        .map_err(|e| match e {
            // The instantiate function's NULL carries no component name: say which one.
            HarnessError::InstantiateFailed { mut log } => {
                log.push(LogRecord {
                    status: Status::Error,
                    category: HARNESS_CATEGORY.to_string(),
                    message: format!("{master}: {function} of component {:?}", c.name),
                });
                HarnessError::InstantiateFailed { log }
            }
            other => other,
        })?;
    Ok(Live {
        inst,
        name: c.name.clone(),
    })
}

impl Live {
    /// `maxOutputDerivativeOrder` of the component's FMU (0 if it has no Co-Simulation).
    pub(crate) fn declared_order(&self) -> u32 {
        self.inst
            .model_description()
            .co_simulation()
            .map_or(0, |cs| cs.max_output_derivative_order)
    }

    /// Adds a record naming the component to the log of an `fmi2*` error.
    pub(crate) fn annotate(&self, e: HarnessError) -> HarnessError {
        match e {
            HarnessError::Fmi {
                function,
                status,
                mut log,
            } => {
                log.push(LogRecord {
                    status,
                    category: HARNESS_CATEGORY.to_string(),
                    message: format!("{function} of component {:?}", self.name),
                });
                HarnessError::Fmi {
                    function,
                    status,
                    log,
                }
            }
            other => other,
        }
    }

    /// `Ok(true)` for a Warning; an FMI error gets a record naming the component.
    pub(crate) fn ok(&self, r: Checked) -> Result<bool, HarnessError> {
        match r {
            Ok(s) => Ok(s == Status::Warning),
            Err(HarnessError::Fmi {
                function,
                status,
                mut log,
            }) => {
                log.push(LogRecord {
                    status,
                    category: HARNESS_CATEGORY.to_string(),
                    message: format!("co-simulation: {function} of component {:?}", self.name),
                });
                Err(HarnessError::Fmi {
                    function,
                    status,
                    log,
                })
            }
            Err(e) => Err(e),
        }
    }
}

impl Slave for Live {
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), HarnessError> {
        self.ok(self.inst.write_real(vrs, values)).map(drop)
    }

    fn set_input_derivatives(
        &mut self,
        vrs: &[u32],
        order: u32,
        values: &[f64],
    ) -> Result<(), HarnessError> {
        self.ok(self.inst.write_input_derivatives(vrs, order as i32, values))
            .map(drop)
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), HarnessError> {
        self.ok(self.inst.read_real(vrs, values)).map(drop)
    }

    fn output_derivatives(
        &mut self,
        vrs: &[u32],
        order: u32,
        out: &mut [f64],
    ) -> Result<bool, HarnessError> {
        if order > self.declared_order() {
            return Ok(false);
        }
        self.ok(self.inst.read_output_derivatives(vrs, order as i32, out))?;
        Ok(true)
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<bool, HarnessError> {
        self.ok(self.inst.step(t, h))
    }
}

/// Checks that a start value fits the variable's type and may be set before initialisation
/// (or, for an input, in Initialization Mode: [`in_initialization`]).
pub(crate) fn check_parameter(
    full: &str,
    v: &ScalarVariable,
    value: &StartValue,
) -> Result<(), HarnessError> {
    let type_ok = matches!(
        (v.base_type(), value),
        (BaseType::Real, StartValue::Real(_) | StartValue::Integer(_))
            | (
                BaseType::Integer | BaseType::Enumeration,
                StartValue::Integer(_)
            )
            | (BaseType::Boolean, StartValue::Boolean(_))
    );
    if !type_ok {
        return Err(HarnessError::InvalidArgument(format!(
            "{full}: value {value:?} does not fit its type {:?} (Real, Integer and Boolean \
             values only)",
            v.base_type()
        )));
    }
    if !(v.settable_before_initialization() || in_initialization(v)) {
        return Err(HarnessError::InvalidArgument(format!(
            "{full}: cannot be set before initialisation (causality {:?}, variability {:?})",
            v.causality, v.variability
        )));
    }
    Ok(())
}

/// Whether a start value of this variable is set in Initialization Mode rather than before it:
/// an input, which FMI 2.0 lets be set there and not in Instantiated.
pub(crate) fn in_initialization(v: &ScalarVariable) -> bool {
    v.causality == Causality::Input && !v.settable_before_initialization()
}

pub(crate) fn set_parameter(
    live: &Live,
    v: &ScalarVariable,
    value: &StartValue,
) -> Result<(), HarnessError> {
    let r = [v.scalar_ref()];
    let inst = live.inst.as_ref();
    live.ok(match value {
        StartValue::Real(x) => inst.write_real(&r, &[*x]),
        StartValue::Integer(i) if v.base_type() == BaseType::Real => {
            inst.write_real(&r, &[f64::from(*i)])
        }
        StartValue::Integer(i) => inst.write_integer(&r, &[*i]),
        StartValue::Boolean(b) => inst.write_boolean(&r, &[*b]),
        StartValue::String(_) => unreachable!("rejected by check_parameter"),
    })
    .map(drop)
}

/// The recorded variables of one component, by type.
#[derive(Default)]
pub(crate) struct RecordGroup {
    pub(crate) real: (Vec<u32>, Vec<usize>),
    pub(crate) integer: (Vec<u32>, Vec<usize>),
    pub(crate) boolean: (Vec<u32>, Vec<usize>),
}

pub(crate) fn record<L: std::borrow::Borrow<Live>>(
    lives: &[L],
    groups: &[RecordGroup],
    columns: &mut [Vec<f64>],
) -> Result<(), HarnessError> {
    for (live, g) in lives.iter().zip(groups) {
        let live: &Live = live.borrow();
        if !g.real.0.is_empty() {
            let mut v = vec![0.0; g.real.0.len()];
            live.ok(live.inst.read_real(&g.real.0, &mut v))?;
            for (&p, x) in g.real.1.iter().zip(v) {
                columns[p].push(x);
            }
        }
        if !g.integer.0.is_empty() {
            let mut v = vec![0; g.integer.0.len()];
            live.ok(live.inst.read_integer(&g.integer.0, &mut v))?;
            for (&p, x) in g.integer.1.iter().zip(v) {
                columns[p].push(f64::from(x));
            }
        }
        if !g.boolean.0.is_empty() {
            let mut v = vec![false; g.boolean.0.len()];
            live.ok(live.inst.read_boolean(&g.boolean.0, &mut v))?;
            for (&p, x) in g.boolean.1.iter().zip(v) {
                columns[p].push(if x { 1.0 } else { 0.0 });
            }
        }
    }
    Ok(())
}

/// Runs the coupled system from `options.start_time` to `options.stop_time`.
///
/// Order of calls per component: `fmi2Instantiate`, parameters, `fmi2SetupExperiment`,
/// `fmi2EnterInitializationMode`, `fmi2ExitInitializationMode`; then per communication step
/// (components in the given order) `fmi2SetReal` of the connected inputs,
/// `fmi2SetRealInputDerivatives` (linear extrapolation, FMUs that can interpolate inputs),
/// `fmi2DoStep(t_k, h, fmi2True)`, `fmi2GetReal` of its connected outputs; finally
/// `fmi2Terminate`. See the module documentation for the values passed. An FMI 3.0 component
/// gets the same sequence in its edition's calls (`fmi3InstantiateCoSimulation`,
/// `fmi3EnterInitializationMode`, `fmi3SetFloat64` of whole arrays, `fmi3DoStep`, …); its
/// input derivatives are its `der(…)` inputs, set with `fmi3SetFloat64` (`canInterpolateInputs`
/// is true in its scalar view when it declares them).
pub fn cosimulate(
    components: &[Component<'_>],
    connections: &[Connection],
    options: &CosimOptions,
) -> Result<CosimResult, HarnessError> {
    // Resolve everything before instantiating, so configuration errors need no FMU call.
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
    let plan = Plan::new(&names, &mds, connections)?;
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
    let (points, steps) = time_grid(options)?;
    if steps.iter().any(|&h| h != options.step_size) {
        for (c, md) in components.iter().zip(&mds) {
            if !md
                .co_simulation()?
                .can_handle_variable_communication_step_size
            {
                return Err(HarnessError::InvalidArgument(format!(
                    "the stop time {} is not a whole number of steps of {} after {}, and \
                     component {:?} cannot handle a variable communication step size",
                    options.stop_time, options.step_size, options.start_time, c.name
                )));
            }
        }
    }

    let t0 = options.start_time;
    let at = |time: f64| {
        move |e: HarnessError| HarnessError::Simulation {
            time,
            source: Box::new(e),
        }
    };
    let mut lives = Vec::with_capacity(components.len());
    for c in components {
        lives.push(instantiate(
            c,
            Interface::CoSimulation,
            options.logging_on,
            options.echo_log,
            "co-simulation",
        )?);
    }
    let stop = *points.last().unwrap_or(&t0);
    for (live, p) in lives.iter().zip(&params) {
        for (v, value) in p.iter().filter(|(v, _)| !in_initialization(v)) {
            set_parameter(live, v, value).map_err(at(t0))?;
        }
        live.ok(live.inst.enter_initialization(None, t0, Some(stop)))
            .map_err(at(t0))?;
        for (v, value) in p.iter().filter(|(v, _)| in_initialization(v)) {
            set_parameter(live, v, value).map_err(at(t0))?;
        }
        live.ok(live.inst.exit_initialization()).map_err(at(t0))?;
    }
    let mut initial = vec![0.0; plan.owner.len()];
    if !options.zero_initial_connectors {
        for (i, live) in lives.iter_mut().enumerate() {
            read_sources(&plan, i, live, &mut initial).map_err(at(t0))?;
        }
    }
    let declared = options.extrapolation.uses_declared_orders();
    let orders: Vec<u32> = lives
        .iter()
        .enumerate()
        .map(|(i, l)| {
            if !declared || plan.sources[i].is_empty() || l.declared_order() == 0 {
                0
            } else {
                options
                    .max_derivative_order
                    .map_or(l.declared_order(), |cap| cap.min(l.declared_order()))
            }
        })
        .collect();
    let mut sig = Signals::new(initial).with_order(&plan, &orders);
    if declared && !options.zero_initial_connectors {
        let highest_only = options.extrapolation == Extrapolation::HighestOrder;
        for (i, live) in lives.iter_mut().enumerate() {
            read_declared_orders(&plan, i, live, &sig.order, highest_only, &mut sig.derivs)
                .map_err(at(t0))?;
        }
    }
    let use_rates = options.output_derivatives && options.extrapolation == Extrapolation::Linear;
    if use_rates && !options.zero_initial_connectors {
        for (i, live) in lives.iter_mut().enumerate() {
            read_rates(&plan, i, live, &mut sig.rate).map_err(at(t0))?;
        }
    }

    let mut columns = vec![Vec::with_capacity(points.len()); options.outputs.len()];
    record(&lives, &groups, &mut columns).map_err(at(t0))?;
    let mut warnings = Vec::new();
    for (k, &h) in steps.iter().enumerate() {
        let t = points[k];
        let warned = macro_step(
            &plan,
            &mut lives,
            &mut sig,
            t,
            h,
            options.scheme,
            options.extrapolation,
            use_rates,
        )
        .map_err(|(_, e)| at(t)(e))?;
        if options.warnings_are_failures {
            if let Some(&i) = warned.first() {
                let function = if components[i].fmu.fmi_major() == 3 {
                    "fmi3DoStep"
                } else {
                    "fmi2DoStep"
                };
                return Err(at(t)(HarnessError::Fmi {
                    function,
                    status: Status::Warning,
                    log: {
                        let mut log = lives[i].inst.take_log();
                        log.push(LogRecord {
                            status: Status::Warning,
                            category: HARNESS_CATEGORY.to_string(),
                            message: format!(
                                "co-simulation: {function} of component {:?} returned \
                                 a Warning, which this master takes as a failure",
                                names[i]
                            ),
                        });
                        log
                    },
                }));
            }
        }
        warnings.extend(warned.into_iter().map(|i| StepWarning {
            time: t,
            component: names[i].to_string(),
        }));
        record(&lives, &groups, &mut columns).map_err(at(points[k + 1]))?;
    }
    for live in &lives {
        live.ok(live.inst.finish()).map_err(at(stop))?;
    }
    Ok(CosimResult {
        time: points,
        names: options.outputs.clone(),
        columns,
        warnings,
        logs: lives
            .iter()
            .map(|l| (l.name.clone(), l.inst.take_log()))
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Records what the master passes; outputs follow a closure of time.
    struct Probe {
        out: fn(f64) -> f64,
        t: f64,
        seen: Vec<(f64, f64, Option<f64>)>,
        pending: (f64, Option<f64>),
    }

    impl Probe {
        fn new(out: fn(f64) -> f64) -> Self {
            Probe {
                out,
                t: 0.0,
                seen: Vec::new(),
                pending: (f64::NAN, None),
            }
        }
    }

    impl Slave for Probe {
        fn set_real(&mut self, _: &[u32], values: &[f64]) -> Result<(), HarnessError> {
            self.pending.0 = values[0];
            Ok(())
        }
        fn set_input_derivatives(
            &mut self,
            _: &[u32],
            order: u32,
            values: &[f64],
        ) -> Result<(), HarnessError> {
            assert_eq!(order, 1, "the probes take slopes only");
            self.pending.1 = Some(values[0]);
            Ok(())
        }
        fn get_real(&mut self, _: &[u32], values: &mut [f64]) -> Result<(), HarnessError> {
            values[0] = (self.out)(self.t);
            Ok(())
        }
        fn do_step(&mut self, t: f64, h: f64) -> Result<bool, HarnessError> {
            self.seen.push((t, self.pending.0, self.pending.1.take()));
            self.t = t + h;
            Ok(false)
        }
    }

    /// Component 0 drives component 1 with y = t², component 1 drives 0 with y = −t.
    fn two_way_plan() -> Plan {
        Plan {
            owner: vec![0, 1],
            inputs: vec![vec![(1, 7)], vec![(0, 8)]],
            sources: vec![vec![(0, 3)], vec![(1, 4)]],
            interpolates: vec![true, true],
        }
    }

    fn run_probes(scheme: Scheme, ex: Extrapolation, steps: usize, h: f64) -> Vec<Probe> {
        let plan = two_way_plan();
        let mut probes = vec![Probe::new(|t| t * t), Probe::new(|t| -t)];
        let mut initial = vec![0.0; 2];
        for (i, p) in probes.iter_mut().enumerate() {
            read_sources(&plan, i, p, &mut initial).unwrap();
        }
        let mut sig = Signals::new(initial);
        for k in 0..steps {
            macro_step(
                &plan,
                &mut probes,
                &mut sig,
                k as f64 * h,
                h,
                scheme,
                ex,
                true,
            )
            .unwrap();
        }
        probes
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
    }

    #[test]
    fn jacobi_passes_the_values_at_the_step_start_and_the_backward_slope() {
        let h = 0.1;
        let p = run_probes(Scheme::Jacobi, Extrapolation::Linear, 4, h);
        for (k, &(t, u, du)) in p[1].seen.iter().enumerate() {
            assert!(close(t, k as f64 * h));
            assert!(close(u, t * t), "step {k}: {u} vs {}", t * t);
            // first step: no earlier point, slope 0; then (y_k − y_{k−1})/h
            let want = if k == 0 {
                0.0
            } else {
                (t * t - (t - h) * (t - h)) / h
            };
            assert!(close(du.unwrap(), want), "step {k}: slope {du:?} vs {want}");
        }
        for &(t, u, _) in &p[0].seen {
            assert!(close(u, -t));
        }
    }

    #[test]
    fn gauss_seidel_gives_later_components_the_fresh_outputs() {
        let h = 0.1;
        let held = run_probes(Scheme::GaussSeidel, Extrapolation::None, 3, h);
        for &(t, u, du) in &held[1].seen {
            assert!(close(u, (t + h) * (t + h)), "held fresh value y_(k+1)");
            assert!(du.is_none(), "no derivatives without extrapolation");
        }
        // the first component sees its (later) source as in Jacobi
        for &(t, u, _) in &held[0].seen {
            assert!(close(u, -t));
        }
        let lin = run_probes(Scheme::GaussSeidel, Extrapolation::Linear, 3, h);
        for &(t, u, du) in &lin[1].seen {
            assert!(close(u, t * t));
            let want = ((t + h) * (t + h) - t * t) / h;
            assert!(close(du.unwrap(), want), "interpolating slope");
        }
        for (k, &(t, u, du)) in lin[0].seen.iter().enumerate() {
            assert!(close(u, -t));
            let want = if k == 0 { 0.0 } else { -1.0 };
            assert!(close(du.unwrap(), want), "extrapolating slope");
        }
    }

    #[test]
    fn no_derivatives_for_components_that_cannot_interpolate() {
        let mut plan = two_way_plan();
        plan.interpolates = vec![false, false];
        let mut probes = vec![Probe::new(|t| t * t), Probe::new(|t| -t)];
        let mut sig = Signals::new(vec![0.0, 0.0]);
        for k in 0..3 {
            let t = k as f64 * 0.1;
            macro_step(
                &plan,
                &mut probes,
                &mut sig,
                t,
                0.1,
                Scheme::GaussSeidel,
                Extrapolation::Linear,
                true,
            )
            .unwrap();
        }
        for &(t, u, du) in &probes[1].seen {
            assert!(du.is_none());
            assert!(close(u, (t + 0.1) * (t + 0.1)), "the fresh value, held");
        }
    }

    /// ẋ = v in one slave, v̇ = −ω²x in the other, each integrating its input exactly as
    /// a polynomial over the step: the coupling is the only error.
    struct Half {
        gain: f64,
        state: f64,
        u: f64,
        du: f64,
    }

    impl Slave for Half {
        fn set_real(&mut self, _: &[u32], values: &[f64]) -> Result<(), HarnessError> {
            self.u = values[0];
            Ok(())
        }
        fn set_input_derivatives(
            &mut self,
            _: &[u32],
            order: u32,
            values: &[f64],
        ) -> Result<(), HarnessError> {
            assert_eq!(order, 1, "the halves take slopes only");
            self.du = values[0];
            Ok(())
        }
        fn get_real(&mut self, _: &[u32], values: &mut [f64]) -> Result<(), HarnessError> {
            values[0] = self.state;
            Ok(())
        }
        fn do_step(&mut self, _: f64, h: f64) -> Result<bool, HarnessError> {
            self.state += self.gain * (h * self.u + 0.5 * h * h * self.du);
            self.du = 0.0; // derivatives act over one step only, as in FMI
            Ok(false)
        }
    }

    fn oscillator_error(scheme: Scheme, ex: Extrapolation, h: f64) -> f64 {
        let w: f64 = 2.0;
        let plan = two_way_plan();
        let mut s = vec![
            Half {
                gain: 1.0,
                state: 1.0,
                u: 0.0,
                du: 0.0,
            },
            Half {
                gain: -w * w,
                state: 0.0,
                u: 0.0,
                du: 0.0,
            },
        ];
        let mut sig = Signals::new(vec![1.0, 0.0]);
        let n = (2.0 / h).round() as usize;
        for k in 0..n {
            macro_step(&plan, &mut s, &mut sig, k as f64 * h, h, scheme, ex, true).unwrap();
        }
        (sig.cur[0] - (w * 2.0).cos()).abs()
    }

    #[test]
    fn coupling_order_is_one_held_and_two_linear() {
        for scheme in [Scheme::Jacobi, Scheme::GaussSeidel] {
            for (ex, order) in [(Extrapolation::None, 1.0), (Extrapolation::Linear, 2.0)] {
                let e1 = oscillator_error(scheme, ex, 2e-3);
                let e2 = oscillator_error(scheme, ex, 1e-3);
                let p = (e1 / e2).log2();
                assert!(
                    (p - order).abs() < 0.15,
                    "{scheme:?}/{ex:?}: errors {e1:.3e}, {e2:.3e}, order {p:.3}"
                );
            }
        }
    }

    #[test]
    fn time_grid_whole_partial_and_accumulated() {
        let mut o = CosimOptions {
            stop_time: 0.3,
            step_size: 0.1,
            ..Default::default()
        };
        let (g, s) = time_grid(&o).unwrap();
        assert_eq!(g.len(), 4);
        assert_eq!(g[3], 0.3);
        assert_eq!(g[2], 2.0 * 0.1);
        // every step exactly h: the FMUs cache their discretisation per step size
        assert_eq!(s, vec![0.1; 3]);
        o.stop_time = 0.25;
        let (g, s) = time_grid(&o).unwrap();
        assert_eq!(g, vec![0.0, 0.1, 0.2, 0.25]);
        assert_eq!(s[..2], [0.1, 0.1]);
        assert!((s[2] - 0.05).abs() < 1e-15);
        o.accumulate_time = true;
        o.stop_time = 0.3;
        let (g, s) = time_grid(&o).unwrap();
        // 0.1 + 0.1 + 0.1 = 0.30000000000000004 > 0.3: as in fmpy, three steps
        assert_eq!(g.len(), 4);
        assert_eq!(g[3], 0.1 + 0.1 + 0.1);
        assert_eq!(s, vec![0.1; 3]);
        o.step_size = 0.0;
        assert!(time_grid(&o).is_err());
    }

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{g}">
  <CoSimulation modelIdentifier="m" canInterpolateInputs="true"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="1" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="2" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="b" valueReference="3" causality="output" variability="discrete"><Boolean/></ScalarVariable>
    <ScalarVariable name="k" valueReference="4" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2"/><Unknown index="3"/></Outputs>
  </ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn connections_resolve_once_and_bad_names_are_refused() {
        let md = ModelDescription::parse(XML).unwrap();
        let mds = [&md, &md];
        let names = ["a", "b"];
        let conns = [Connection::new("a.y", "b.u"), Connection::new("b.y", "a.u")];
        let plan = Plan::new(&names, &mds, &conns).unwrap();
        assert_eq!(plan.owner, vec![0, 1]);
        assert_eq!(plan.inputs[1], vec![(0, 1)]);
        assert_eq!(plan.sources[0], vec![(0, 2)]);
        // one output feeding two inputs is one signal
        let shared = Plan::new(&names, &mds, &[Connection::new("a.y", "b.u")]).unwrap();
        assert_eq!(shared.owner.len(), 1);

        let err = |c: Connection| Plan::new(&names, &mds, &[c]).unwrap_err().to_string();
        assert!(err(Connection::new("a.nope", "b.u")).contains("a.nope"));
        assert!(err(Connection::new("c.y", "b.u")).contains("no component named \"c\""));
        assert!(err(Connection::new("a.u", "b.u")).contains("not an output"));
        assert!(err(Connection::new("a.y", "b.y")).contains("not an input"));
        assert!(err(Connection::new("a.b", "b.u")).contains("only Real"));
        assert!(err(Connection::new("ay", "b.u")).contains("component.variable"));
        let twice = Plan::new(
            &names,
            &mds,
            &[Connection::new("a.y", "b.u"), Connection::new("b.y", "b.u")],
        )
        .unwrap_err()
        .to_string();
        assert!(twice.contains("connected twice"), "{twice}");
    }

    #[test]
    fn parameters_must_fit_type_and_causality() {
        let md = ModelDescription::parse(XML).unwrap();
        let k = md.variable("k").unwrap();
        assert!(check_parameter("a.k", k, &StartValue::Real(2.0)).is_ok());
        assert!(check_parameter("a.k", k, &StartValue::Boolean(true)).is_err());
        let y = md.variable("y").unwrap();
        let e = check_parameter("a.y", y, &StartValue::Real(2.0)).unwrap_err();
        assert!(e.to_string().contains("cannot be set"), "{e}");
        // An input's start value is set in Initialization Mode.
        let u = md.variable("u").unwrap();
        assert!(in_initialization(u));
        assert!(check_parameter("a.u", u, &StartValue::Real(2.0)).is_ok());
        assert!(!in_initialization(k));
    }
}
