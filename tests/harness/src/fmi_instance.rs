//! [`FmiInstance`]: the calls the masters ([`crate::simulate()`], [`crate::cosim`],
//! [`crate::me`]) make, for an instance of either FMI edition, on the scalar view of its model
//! description.
//!
//! A scalar is named by its [`ScalarVariable::scalar_ref`](crate::ScalarVariable::scalar_ref):
//! for FMI 2.0 its value reference (the calls are the `fmi2*` ones on those value
//! references, unchanged), for FMI 3.0 its position in the scalar view. An FMI 3.0 call gets
//! or sets whole variables: the scalars of one call are grouped by variable (each variable
//! once, in the order of first appearance, one `fmi3Get…`/`fmi3Set…` per type); a set that
//! covers only some elements of an array first gets the array, so the other elements keep
//! their values. Integer scalars are Int32 (`fmi3GetInt32`) or Int64 and Enumeration
//! (`fmi3GetInt64`, values outside `i32` are an error).
//!
//! Every call returns `Ok(status)` for OK and Warning, else [`HarnessError::Fmi`] naming the
//! C function (`fmi2…` or `fmi3…`) with the instance's log.

use crate::instance::{EventInfo, Instance, Interface, Status};
use crate::instance3::Instance3;
use crate::log::LogRecord;
use crate::model_description::fmi3::{Slot, Type3};
use crate::model_description::ModelDescription;
use crate::HarnessError;

/// A call's status if it is OK or Warning.
pub type Checked = Result<Status, HarnessError>;

/// An FMU instance (FMI 2.0 [`Instance`] or FMI 3.0 [`Instance3`]) as the masters drive it.
/// Scalars are named by scalar references (module docs).
pub trait FmiInstance: Send {
    /// The instance name.
    fn name(&self) -> &str;
    /// The scalar view of the model description.
    fn model_description(&self) -> &ModelDescription;
    /// The interface it was instantiated for.
    fn interface(&self) -> Interface;
    /// A copy of the log.
    fn log(&self) -> Vec<LogRecord>;
    /// Removes and returns the log.
    fn take_log(&self) -> Vec<LogRecord>;
    /// Number of log records held.
    fn log_len(&self) -> usize;
    /// The records from position `start` on.
    fn log_since(&self, start: usize) -> Vec<LogRecord>;

    /// `fmi2SetDebugLogging` / `fmi3SetDebugLogging`.
    fn debug_logging(&self, on: bool, categories: &[&str]) -> Checked;
    /// FMI 2.0: `fmi2SetupExperiment` then `fmi2EnterInitializationMode`; FMI 3.0:
    /// `fmi3EnterInitializationMode`.
    fn enter_initialization(
        &self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Checked;
    /// `fmi2ExitInitializationMode` / `fmi3ExitInitializationMode`.
    fn exit_initialization(&self) -> Checked;
    /// `fmi2Terminate` / `fmi3Terminate`.
    fn finish(&self) -> Checked;

    /// Real (Float64) scalars into `out`.
    fn read_real(&self, srefs: &[u32], out: &mut [f64]) -> Checked;
    /// Sets Real (Float64) scalars.
    fn write_real(&self, srefs: &[u32], values: &[f64]) -> Checked;
    /// Integer and Enumeration scalars into `out`.
    fn read_integer(&self, srefs: &[u32], out: &mut [i32]) -> Checked;
    /// Sets Integer and Enumeration scalars.
    fn write_integer(&self, srefs: &[u32], values: &[i32]) -> Checked;
    /// Boolean scalars into `out`.
    fn read_boolean(&self, srefs: &[u32], out: &mut [bool]) -> Checked;
    /// Sets Boolean scalars.
    fn write_boolean(&self, srefs: &[u32], values: &[bool]) -> Checked;
    /// Sets String scalars.
    fn write_string(&self, srefs: &[u32], values: &[&str]) -> Checked;

    /// First derivatives of Real inputs over the next step (`fmi2SetRealInputDerivatives`,
    /// order 1; FMI 3.0 has none: [`HarnessError::Unsupported`]).
    fn write_input_slopes(&self, srefs: &[u32], slopes: &[f64]) -> Checked {
        self.write_input_derivatives(srefs, 1, slopes)
    }
    /// First derivatives of Real outputs (`fmi2GetRealOutputDerivatives` /
    /// `fmi3GetOutputDerivatives`, order 1).
    fn read_output_rates(&self, srefs: &[u32], out: &mut [f64]) -> Checked {
        self.read_output_derivatives(srefs, 1, out)
    }
    /// Derivatives of one `order` of Real inputs over the next step
    /// (`fmi2SetRealInputDerivatives`; FMI 3.0 has none: [`HarnessError::Unsupported`]).
    fn write_input_derivatives(&self, srefs: &[u32], order: i32, values: &[f64]) -> Checked;
    /// Derivatives of one `order` of Real outputs (`fmi2GetRealOutputDerivatives` /
    /// `fmi3GetOutputDerivatives`).
    fn read_output_derivatives(&self, srefs: &[u32], order: i32, out: &mut [f64]) -> Checked;
    /// One communication step `t → t + h` (noSetFMUStatePriorToCurrentPoint = true). An FMI
    /// 3.0 step that asks for event handling, to terminate or returns early is an error here
    /// (the masters have no Co-Simulation event mode).
    fn step(&self, t: f64, h: f64) -> Checked;

    /// `fmi2SetTime` / `fmi3SetTime`.
    fn set_time_to(&self, t: f64) -> Checked;
    /// `fmi2SetContinuousStates` / `fmi3SetContinuousStates`.
    fn write_states(&self, x: &[f64]) -> Checked;
    /// `fmi2GetContinuousStates` / `fmi3GetContinuousStates`.
    fn read_states(&self, x: &mut [f64]) -> Checked;
    /// `fmi2GetNominalsOfContinuousStates` / `fmi3GetNominalsOfContinuousStates`.
    fn read_nominals(&self, x: &mut [f64]) -> Checked;
    /// `fmi2GetDerivatives` / `fmi3GetContinuousStateDerivatives`.
    fn read_derivatives(&self, dx: &mut [f64]) -> Checked;
    /// `fmi2GetEventIndicators` / `fmi3GetEventIndicators`.
    fn read_indicators(&self, z: &mut [f64]) -> Checked;
    /// `fmi2EnterEventMode` / `fmi3EnterEventMode`.
    fn event_mode(&self) -> Checked;
    /// `fmi2EnterContinuousTimeMode` / `fmi3EnterContinuousTimeMode`.
    fn continuous_time_mode(&self) -> Checked;
    /// `fmi2NewDiscreteStates` / `fmi3UpdateDiscreteStates`.
    fn discrete_states(&self) -> Result<EventInfo, HarnessError>;
    /// `fmi2CompletedIntegratorStep` / `fmi3CompletedIntegratorStep`:
    /// (enterEventMode, terminateSimulation).
    fn integrator_step_done(&self, no_set_prior: bool) -> Result<(bool, bool), HarnessError>;
}

/// `Ok(s)` for OK and Warning, else the error of `function`.
fn checked(
    function: &'static str,
    s: Status,
    error: impl FnOnce(&'static str, Status) -> HarnessError,
) -> Checked {
    if s.is_success() {
        Ok(s)
    } else {
        Err(error(function, s))
    }
}

impl Instance {
    fn ok(&self, function: &'static str, s: Status) -> Checked {
        checked(function, s, |f, s| self.fmi_error(f, s))
    }
}

impl FmiInstance for Instance {
    fn name(&self) -> &str {
        Instance::name(self)
    }
    fn model_description(&self) -> &ModelDescription {
        Instance::model_description(self)
    }
    fn interface(&self) -> Interface {
        Instance::interface(self)
    }
    fn log(&self) -> Vec<LogRecord> {
        Instance::log(self)
    }
    fn take_log(&self) -> Vec<LogRecord> {
        Instance::take_log(self)
    }
    fn log_len(&self) -> usize {
        Instance::log_len(self)
    }
    fn log_since(&self, start: usize) -> Vec<LogRecord> {
        Instance::log_since(self, start)
    }

    fn debug_logging(&self, on: bool, categories: &[&str]) -> Checked {
        self.ok(
            "fmi2SetDebugLogging",
            self.set_debug_logging(on, categories),
        )
    }
    fn enter_initialization(
        &self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Checked {
        self.ok(
            "fmi2SetupExperiment",
            self.setup_experiment(tolerance, start, stop),
        )?;
        self.ok(
            "fmi2EnterInitializationMode",
            self.enter_initialization_mode(),
        )
    }
    fn exit_initialization(&self) -> Checked {
        self.ok(
            "fmi2ExitInitializationMode",
            self.exit_initialization_mode(),
        )
    }
    fn finish(&self) -> Checked {
        self.ok("fmi2Terminate", self.terminate())
    }

    fn read_real(&self, srefs: &[u32], out: &mut [f64]) -> Checked {
        self.ok("fmi2GetReal", self.get_real_into(srefs, out))
    }
    fn write_real(&self, srefs: &[u32], values: &[f64]) -> Checked {
        self.ok("fmi2SetReal", self.set_real(srefs, values))
    }
    fn read_integer(&self, srefs: &[u32], out: &mut [i32]) -> Checked {
        self.ok("fmi2GetInteger", self.get_integer_into(srefs, out))
    }
    fn write_integer(&self, srefs: &[u32], values: &[i32]) -> Checked {
        self.ok("fmi2SetInteger", self.set_integer(srefs, values))
    }
    fn read_boolean(&self, srefs: &[u32], out: &mut [bool]) -> Checked {
        let v = self.get_boolean(srefs)?;
        out.copy_from_slice(&v);
        Ok(Status::Ok)
    }
    fn write_boolean(&self, srefs: &[u32], values: &[bool]) -> Checked {
        self.ok("fmi2SetBoolean", self.set_boolean(srefs, values))
    }
    fn write_string(&self, srefs: &[u32], values: &[&str]) -> Checked {
        self.ok("fmi2SetString", self.set_string(srefs, values))
    }

    fn write_input_derivatives(&self, srefs: &[u32], order: i32, values: &[f64]) -> Checked {
        let orders = vec![order; srefs.len()];
        self.ok(
            "fmi2SetRealInputDerivatives",
            self.set_real_input_derivatives(srefs, &orders, values),
        )
    }
    fn read_output_derivatives(&self, srefs: &[u32], order: i32, out: &mut [f64]) -> Checked {
        let v = self.get_real_output_derivatives(srefs, &vec![order; srefs.len()])?;
        out.copy_from_slice(&v);
        Ok(Status::Ok)
    }
    fn step(&self, t: f64, h: f64) -> Checked {
        self.ok("fmi2DoStep", self.do_step(t, h, true))
    }

    fn set_time_to(&self, t: f64) -> Checked {
        self.ok("fmi2SetTime", self.set_time(t))
    }
    fn write_states(&self, x: &[f64]) -> Checked {
        self.ok("fmi2SetContinuousStates", self.set_continuous_states(x))
    }
    fn read_states(&self, x: &mut [f64]) -> Checked {
        self.ok(
            "fmi2GetContinuousStates",
            self.get_continuous_states_into(x),
        )
    }
    fn read_nominals(&self, x: &mut [f64]) -> Checked {
        let v = self.get_nominals_of_continuous_states()?;
        if v.len() != x.len() {
            return Err(HarnessError::InvalidArgument(format!(
                "fmi2GetNominalsOfContinuousStates: {} nominals for {} states",
                v.len(),
                x.len()
            )));
        }
        x.copy_from_slice(&v);
        Ok(Status::Ok)
    }
    fn read_derivatives(&self, dx: &mut [f64]) -> Checked {
        self.ok("fmi2GetDerivatives", self.get_derivatives_into(dx))
    }
    fn read_indicators(&self, z: &mut [f64]) -> Checked {
        self.ok("fmi2GetEventIndicators", self.get_event_indicators_into(z))
    }
    fn event_mode(&self) -> Checked {
        self.ok("fmi2EnterEventMode", self.enter_event_mode())
    }
    fn continuous_time_mode(&self) -> Checked {
        self.ok(
            "fmi2EnterContinuousTimeMode",
            self.enter_continuous_time_mode(),
        )
    }
    fn discrete_states(&self) -> Result<EventInfo, HarnessError> {
        self.new_discrete_states()
    }
    fn integrator_step_done(&self, no_set_prior: bool) -> Result<(bool, bool), HarnessError> {
        self.completed_integrator_step(no_set_prior)
    }
}

/// The FMI 3.0 call for a list of scalars: the variables (each once), their number of values,
/// where each scalar sits among the values, and whether the scalars are all the values in
/// order (then the caller's buffer is passed as it is).
#[derive(Debug)]
struct Gather {
    vrs: Vec<u32>,
    n_values: usize,
    pos: Vec<usize>,
    identity: bool,
    /// Whether every value is one of the scalars (a set needs no get first).
    covers: bool,
}

fn gather(
    slots: &[Slot],
    function: &str,
    srefs: &[u32],
    accept: &[Type3],
) -> Result<Gather, HarnessError> {
    let mut g = Gather {
        vrs: Vec::with_capacity(srefs.len()),
        n_values: 0,
        pos: Vec::with_capacity(srefs.len()),
        identity: true,
        covers: false,
    };
    let mut offsets: Vec<usize> = Vec::with_capacity(srefs.len());
    for (i, &r) in srefs.iter().enumerate() {
        let slot = slots.get(r as usize).ok_or_else(|| {
            HarnessError::InvalidArgument(format!(
                "{function}: scalar reference {r} is not a scalar of the model description"
            ))
        })?;
        if !accept.contains(&slot.ty) {
            return Err(HarnessError::InvalidArgument(format!(
                "{function}: scalar reference {r} (value reference {}) is a {:?} variable",
                slot.vr, slot.ty
            )));
        }
        let offset = match g.vrs.iter().position(|&v| v == slot.vr) {
            Some(k) => offsets[k],
            None => {
                g.vrs.push(slot.vr);
                offsets.push(g.n_values);
                g.n_values += slot.len;
                offsets[offsets.len() - 1]
            }
        };
        let p = offset + slot.element;
        g.identity &= p == i;
        g.pos.push(p);
    }
    g.identity &= g.n_values == srefs.len();
    let mut seen = vec![false; g.n_values];
    for &p in &g.pos {
        seen[p] = true;
    }
    g.covers = seen.iter().all(|&s| s);
    Ok(g)
}

impl Instance3 {
    fn ok(&self, function: &'static str, s: Status) -> Checked {
        checked(function, s, |f, s| self.fmi_error(f, s))
    }

    fn gather(
        &self,
        function: &str,
        srefs: &[u32],
        accept: &[Type3],
    ) -> Result<Gather, HarnessError> {
        gather(self.model_description().slots(), function, srefs, accept)
    }

    /// Reads scalars of one FMI 3.0 type family with `get` (whole variables).
    fn read_via<T: Copy + Default>(
        &self,
        function: &'static str,
        accept: &[Type3],
        srefs: &[u32],
        out: &mut [T],
        get: impl Fn(&[u32], &mut [T]) -> Status,
    ) -> Checked {
        lengths(function, srefs.len(), out.len())?;
        let g = self.gather(function, srefs, accept)?;
        if g.identity {
            return self.ok(function, get(&g.vrs, out));
        }
        let mut buf = vec![T::default(); g.n_values];
        let s = self.ok(function, get(&g.vrs, &mut buf))?;
        for (o, &p) in out.iter_mut().zip(&g.pos) {
            *o = buf[p];
        }
        Ok(s)
    }

    /// Sets scalars of one FMI 3.0 type family with `set`, getting the variables first with
    /// `get` where the scalars are not all their values.
    #[allow(clippy::too_many_arguments)]
    fn write_via<T: Copy + Default>(
        &self,
        (get_name, set_name): (&'static str, &'static str),
        accept: &[Type3],
        srefs: &[u32],
        values: &[T],
        get: impl Fn(&[u32], &mut [T]) -> Status,
        set: impl Fn(&[u32], &[T]) -> Status,
    ) -> Checked {
        lengths(set_name, srefs.len(), values.len())?;
        let g = self.gather(set_name, srefs, accept)?;
        if g.identity {
            return self.ok(set_name, set(&g.vrs, values));
        }
        let mut buf = vec![T::default(); g.n_values];
        if !g.covers {
            self.ok(get_name, get(&g.vrs, &mut buf))?;
        }
        for (v, &p) in values.iter().zip(&g.pos) {
            buf[p] = *v;
        }
        self.ok(set_name, set(&g.vrs, &buf))
    }

    /// The positions of the Int32 scalars and of the Int64/Enumeration ones.
    fn split_integers(&self, srefs: &[u32]) -> (Vec<usize>, Vec<usize>) {
        let slots = self.model_description().slots();
        (0..srefs.len()).partition(|&i| {
            slots
                .get(srefs[i] as usize)
                .is_none_or(|s| s.ty == Type3::Int32)
        })
    }
}

fn lengths(function: &str, n: usize, got: usize) -> Result<(), HarnessError> {
    if n == got {
        Ok(())
    } else {
        Err(HarnessError::InvalidArgument(format!(
            "{function}: {got} values for {n} scalars"
        )))
    }
}

const FLOAT: &[Type3] = &[Type3::Float64];
const INT32: &[Type3] = &[Type3::Int32];
const INT64: &[Type3] = &[Type3::Int64, Type3::Enumeration];
const BOOLEAN: &[Type3] = &[Type3::Boolean];

impl FmiInstance for Instance3 {
    fn name(&self) -> &str {
        Instance3::name(self)
    }
    fn model_description(&self) -> &ModelDescription {
        Instance3::model_description(self)
    }
    fn interface(&self) -> Interface {
        Instance3::interface(self)
    }
    fn log(&self) -> Vec<LogRecord> {
        Instance3::log(self)
    }
    fn take_log(&self) -> Vec<LogRecord> {
        Instance3::take_log(self)
    }
    fn log_len(&self) -> usize {
        Instance3::log_len(self)
    }
    fn log_since(&self, start: usize) -> Vec<LogRecord> {
        Instance3::log_since(self, start)
    }

    fn debug_logging(&self, on: bool, categories: &[&str]) -> Checked {
        self.ok(
            "fmi3SetDebugLogging",
            self.set_debug_logging(on, categories),
        )
    }
    fn enter_initialization(
        &self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Checked {
        self.ok(
            "fmi3EnterInitializationMode",
            self.enter_initialization_mode(tolerance, start, stop),
        )
    }
    fn exit_initialization(&self) -> Checked {
        self.ok(
            "fmi3ExitInitializationMode",
            self.exit_initialization_mode(),
        )
    }
    fn finish(&self) -> Checked {
        self.ok("fmi3Terminate", self.terminate())
    }

    fn read_real(&self, srefs: &[u32], out: &mut [f64]) -> Checked {
        self.read_via("fmi3GetFloat64", FLOAT, srefs, out, |v, o| {
            self.get_float64(v, o)
        })
    }
    fn write_real(&self, srefs: &[u32], values: &[f64]) -> Checked {
        self.write_via(
            ("fmi3GetFloat64", "fmi3SetFloat64"),
            FLOAT,
            srefs,
            values,
            |v, o| self.get_float64(v, o),
            |v, x| self.set_float64(v, x),
        )
    }
    fn read_integer(&self, srefs: &[u32], out: &mut [i32]) -> Checked {
        lengths("fmi3GetInt32", srefs.len(), out.len())?;
        let (i32s, i64s) = self.split_integers(srefs);
        let mut status = Status::Ok;
        if !i32s.is_empty() {
            let r: Vec<u32> = i32s.iter().map(|&i| srefs[i]).collect();
            let mut v = vec![0; r.len()];
            status = status.max(self.read_via("fmi3GetInt32", INT32, &r, &mut v, |v, o| {
                self.get_int32(v, o)
            })?);
            for (&i, x) in i32s.iter().zip(v) {
                out[i] = x;
            }
        }
        if !i64s.is_empty() {
            let r: Vec<u32> = i64s.iter().map(|&i| srefs[i]).collect();
            let mut v = vec![0i64; r.len()];
            status = status.max(self.read_via("fmi3GetInt64", INT64, &r, &mut v, |v, o| {
                self.get_int64(v, o)
            })?);
            for (&i, x) in i64s.iter().zip(v) {
                out[i] = i32::try_from(x).map_err(|_| {
                    HarnessError::InvalidArgument(format!(
                        "fmi3GetInt64: value {x} of scalar reference {} does not fit an i32",
                        srefs[i]
                    ))
                })?;
            }
        }
        Ok(status)
    }
    fn write_integer(&self, srefs: &[u32], values: &[i32]) -> Checked {
        lengths("fmi3SetInt32", srefs.len(), values.len())?;
        let (i32s, i64s) = self.split_integers(srefs);
        let mut status = Status::Ok;
        if !i32s.is_empty() {
            let r: Vec<u32> = i32s.iter().map(|&i| srefs[i]).collect();
            let v: Vec<i32> = i32s.iter().map(|&i| values[i]).collect();
            status = status.max(self.write_via(
                ("fmi3GetInt32", "fmi3SetInt32"),
                INT32,
                &r,
                &v,
                |v, o| self.get_int32(v, o),
                |v, x| self.set_int32(v, x),
            )?);
        }
        if !i64s.is_empty() {
            let r: Vec<u32> = i64s.iter().map(|&i| srefs[i]).collect();
            let v: Vec<i64> = i64s.iter().map(|&i| i64::from(values[i])).collect();
            status = status.max(self.write_via(
                ("fmi3GetInt64", "fmi3SetInt64"),
                INT64,
                &r,
                &v,
                |v, o| self.get_int64(v, o),
                |v, x| self.set_int64(v, x),
            )?);
        }
        Ok(status)
    }
    fn read_boolean(&self, srefs: &[u32], out: &mut [bool]) -> Checked {
        self.read_via("fmi3GetBoolean", BOOLEAN, srefs, out, |v, o| {
            self.get_boolean(v, o)
        })
    }
    fn write_boolean(&self, srefs: &[u32], values: &[bool]) -> Checked {
        self.write_via(
            ("fmi3GetBoolean", "fmi3SetBoolean"),
            BOOLEAN,
            srefs,
            values,
            |v, o| self.get_boolean(v, o),
            |v, x| self.set_boolean(v, x),
        )
    }
    fn write_string(&self, srefs: &[u32], values: &[&str]) -> Checked {
        const F: &str = "fmi3SetString";
        lengths(F, srefs.len(), values.len())?;
        let g = self.gather(F, srefs, &[Type3::String])?;
        let mut all: Vec<String> = if g.covers {
            vec![String::new(); g.n_values]
        } else {
            self.get_string(&g.vrs)?
        };
        for (v, &p) in values.iter().zip(&g.pos) {
            all[p] = (*v).to_string();
        }
        let refs: Vec<&str> = all.iter().map(String::as_str).collect();
        self.ok(F, self.set_string(&g.vrs, &refs))
    }

    /// FMI 3.0 has no `fmi3SetRealInputDerivatives`: the derivatives are inputs of their
    /// own, `der(u)` and `der(u,2)` (declared with `derivative`), set with `fmi3SetFloat64`.
    /// They keep their values until set again (FMI 2.0's act over one step). An input whose
    /// FMU declares no such derivative has none to set: it is held, as an FMI 3.0 importer
    /// holds it (an error only if no input of the call has one).
    fn write_input_derivatives(&self, srefs: &[u32], order: i32, values: &[f64]) -> Checked {
        let md = self.model_description();
        let mut ders = Vec::with_capacity(srefs.len());
        let mut given = Vec::with_capacity(srefs.len());
        for (&r, &v) in srefs.iter().zip(values) {
            if let Some(d) = md.input_derivative(r, order) {
                ders.push(d);
                given.push(v);
            }
        }
        if ders.is_empty() && !srefs.is_empty() {
            let r = srefs[0];
            let name = md
                .model_variables
                .variables
                .get(r as usize)
                .map_or("?", |v| v.name.as_str());
            return Err(HarnessError::InvalidArgument(format!(
                "input derivative of order {order} of {name} (scalar reference {r}): the FMI \
                 3.0 FMU declares no input with derivative = that input"
            )));
        }
        self.write_real(&ders, &given)
    }
    fn read_output_derivatives(&self, srefs: &[u32], order: i32, out: &mut [f64]) -> Checked {
        const F: &str = "fmi3GetOutputDerivatives";
        lengths(F, srefs.len(), out.len())?;
        let g = self.gather(F, srefs, FLOAT)?;
        let v = self.get_output_derivatives(&g.vrs, &vec![order; g.vrs.len()])?;
        for (o, &p) in out.iter_mut().zip(&g.pos) {
            *o = v[p];
        }
        Ok(Status::Ok)
    }
    fn step(&self, t: f64, h: f64) -> Checked {
        let out = self.do_step(t, h, true);
        let s = self.ok("fmi3DoStep", out.status)?;
        if out.event_handling_needed || out.terminate_simulation || out.early_return {
            return Err(HarnessError::InvalidArgument(format!(
                "fmi3DoStep({t}, {h}) of {:?}: eventHandlingNeeded = {}, terminateSimulation = \
                 {}, earlyReturn = {} (lastSuccessfulTime {}); the masters support none of them",
                self.name(),
                out.event_handling_needed,
                out.terminate_simulation,
                out.early_return,
                out.last_successful_time
            )));
        }
        Ok(s)
    }

    fn set_time_to(&self, t: f64) -> Checked {
        self.ok("fmi3SetTime", self.set_time(t))
    }
    fn write_states(&self, x: &[f64]) -> Checked {
        self.ok("fmi3SetContinuousStates", self.set_continuous_states(x))
    }
    fn read_states(&self, x: &mut [f64]) -> Checked {
        self.ok(
            "fmi3GetContinuousStates",
            self.get_continuous_states_into(x),
        )
    }
    fn read_nominals(&self, x: &mut [f64]) -> Checked {
        self.ok(
            "fmi3GetNominalsOfContinuousStates",
            self.get_nominals_of_continuous_states_into(x),
        )
    }
    fn read_derivatives(&self, dx: &mut [f64]) -> Checked {
        self.ok(
            "fmi3GetContinuousStateDerivatives",
            self.get_continuous_state_derivatives_into(dx),
        )
    }
    fn read_indicators(&self, z: &mut [f64]) -> Checked {
        self.ok("fmi3GetEventIndicators", self.get_event_indicators_into(z))
    }
    fn event_mode(&self) -> Checked {
        self.ok("fmi3EnterEventMode", self.enter_event_mode())
    }
    fn continuous_time_mode(&self) -> Checked {
        self.ok(
            "fmi3EnterContinuousTimeMode",
            self.enter_continuous_time_mode(),
        )
    }
    fn discrete_states(&self) -> Result<EventInfo, HarnessError> {
        self.update_discrete_states()
    }
    fn integrator_step_done(&self, no_set_prior: bool) -> Result<(bool, bool), HarnessError> {
        self.completed_integrator_step(no_set_prior)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slot(vr: u32, element: usize, len: usize, ty: Type3) -> Slot {
        Slot {
            vr,
            element,
            len,
            ty,
        }
    }

    /// time (0), eta[1..4] (vr 1), x (vr 10), flag[1..2] (vr 20).
    fn slots() -> Vec<Slot> {
        let mut s = vec![slot(0, 0, 1, Type3::Float64)];
        s.extend((0..4).map(|e| slot(1, e, 4, Type3::Float64)));
        s.push(slot(10, 0, 1, Type3::Float64));
        s.extend((0..2).map(|e| slot(20, e, 2, Type3::Boolean)));
        s
    }

    #[test]
    fn whole_arrays_in_order_pass_the_buffer_through() {
        let g = gather(&slots(), "f", &[1, 2, 3, 4, 5], FLOAT).unwrap();
        assert_eq!((g.vrs.clone(), g.n_values), (vec![1, 10], 5));
        assert!(g.identity && g.covers);
    }

    #[test]
    fn elements_out_of_order_or_partial_are_gathered() {
        let g = gather(&slots(), "f", &[3, 5, 1], FLOAT).unwrap();
        assert_eq!(g.vrs, vec![1, 10]);
        assert_eq!(g.pos, vec![2, 4, 0]);
        assert!(!g.identity && !g.covers);
        let g = gather(&slots(), "f", &[4, 3, 2, 1], FLOAT).unwrap();
        assert_eq!(g.pos, vec![3, 2, 1, 0]);
        assert!(!g.identity && g.covers);
    }

    #[test]
    fn wrong_types_and_unknown_scalars_are_refused() {
        let e = gather(&slots(), "fmi3GetFloat64", &[6], FLOAT).unwrap_err();
        assert!(e.to_string().contains("Boolean"), "{e}");
        let e = gather(&slots(), "fmi3GetFloat64", &[99], FLOAT).unwrap_err();
        assert!(e.to_string().contains("scalar reference 99"), "{e}");
    }
}
