//! `fmi-harness`: a small, careful FMI 2.0 and FMI 3.0 **Co-Simulation** and **Model
//! Exchange** importer.
//!
//! It is written against the FMI 2.0 standard (`fmi2FunctionTypes.h`,
//! `fmi2TypesPlatform.h`, `fmi2ModelDescription.xsd`) and the FMI 3.0 one (v3.0.2:
//! `fmi3FunctionTypes.h`, `fmi3PlatformTypes.h`, `fmi3ModelDescription.xsd`), and used by
//! railvib's integration tests and by `railvib simulate` / `railvib cosim`.
//!
//! [`Fmu::open`] reads either edition (by the `fmiVersion` of its model description). An FMI
//! 2.0 FMU is instantiated as an [`Instance`] ([`Fmu::instantiate`],
//! [`Fmu::instantiate_me`]), an FMI 3.0 one as an [`Instance3`] ([`Fmu::instantiate3`]), each
//! with wrappers of its own edition's functions. The masters ([`simulate()`], [`cosim`],
//! [`me`]) drive both through [`FmiInstance`] ([`Fmu::instantiate_any`]) on the *scalar view*
//! of the model description: FMI 3.0 arrays are scalars `name[k]` there, so the same
//! variable names work for both editions (see [`model_description::fmi3`]).
//!
//! Typical use:
//!
//! ```no_run
//! use fmi_harness::{simulate, Fmu, SimulationOptions};
//! # fn main() -> Result<(), fmi_harness::HarnessError> {
//! let fmu = Fmu::open("target/fmu/RailVehicle.fmu".as_ref())?;
//! let result = simulate(&fmu, &SimulationOptions::default())?;
//! result.write_csv("out.csv".as_ref())?;
//! # Ok(()) }
//! ```
//!
//! Model Exchange: [`Fmu::instantiate_me`] and the ME methods of [`Instance`]
//! (`set_time`, `set_continuous_states`, `get_derivatives`, `new_discrete_states`, …), and
//! [`me::me_simulate`], a master that integrates several ME FMUs as one ODE system.
//!
//! Lower-level access goes through [`Fmu::instantiate`] and the
//! [`Instance`] methods, which wrap each `fmi2*` function; [`Instance::raw`]
//! exposes the raw function table for negative tests.

#![warn(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn)]

pub mod cosim;
pub mod csv;
pub mod ffi;
pub mod ffi3;
mod fmi_instance;
mod fmu;
mod input;
mod instance;
mod instance3;
mod log;
pub mod me;
pub mod model_description;
mod simulate;
pub mod ssp;
mod state;
mod uri;

use std::fmt;
use std::path::PathBuf;

pub use fmi_instance::{Checked, FmiInstance};
pub use fmu::{platform_folder, platform_tuple, shared_library_extension, Fmu};
pub use input::InputTable;
pub use instance::{EventInfo, FmuState, Instance, Interface, RawInstance, Status, StatusKind};
pub use instance3::{Instance3, RawInstance3, StepOutcome};
pub use log::LogRecord;
pub use model_description::{
    BaseType, Causality, CoSimulation, DefaultExperiment, Initial, ModelDescription, ModelExchange,
    ScalarVariable, Unknown, Variability, VariableKind,
};
pub use simulate::{
    simulate, simulate_with_input_fn, InputFn, SimulationOptions, SimulationResult, StartValue,
};
pub use uri::file_uri;

/// Everything that can go wrong while importing or running an FMU.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum HarnessError {
    /// A file-system operation failed.
    #[error("I/O error on {}: {source}", path.display())]
    Io {
        /// The file or directory involved.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The .fmu archive could not be read.
    #[error("cannot read FMU archive {}: {source}", path.display())]
    Zip {
        /// The archive.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: zip::result::ZipError,
    },
    /// An archive entry would be written outside the unpack directory, or is
    /// a symbolic link.
    #[error("refusing unsafe entry {0:?} in FMU archive")]
    UnsafeArchiveEntry(String),
    /// `modelDescription.xml` is malformed or inconsistent.
    #[error("invalid modelDescription.xml: {0}")]
    ModelDescription(String),
    /// The FMU has no `<CoSimulation>` element.
    #[error("the FMU does not support Co-Simulation (no <CoSimulation> element)")]
    NotCoSimulation,
    /// The shared library could not be loaded.
    #[error("cannot load FMU binary {}: {source}", path.display())]
    Library {
        /// The shared library.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: libloading::Error,
    },
    /// A required `fmi2*` function is not exported by the binary.
    #[error("FMU binary {} does not export {name}: {source}", path.display())]
    MissingSymbol {
        /// The missing function's C name, e.g. `fmi2DoStep`.
        name: &'static str,
        /// The shared library.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: libloading::Error,
    },
    /// The binary reports a version or types platform this importer cannot use.
    #[error("incompatible FMU binary: {0}")]
    Incompatible(String),
    /// No variable with this name exists.
    #[error("unknown variable {0:?}")]
    UnknownVariable(String),
    /// An argument is invalid (length mismatch, NUL in a string, …).
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// The FMU does not declare the capability needed for the call.
    #[error("the FMU does not declare the capability {0}")]
    Unsupported(&'static str),
    /// `fmi2Instantiate` (or `fmi3Instantiate…`) returned NULL.
    #[error("the instantiate function returned NULL{}", log_tail(log))]
    InstantiateFailed {
        /// Log records emitted by the FMU during the failed call.
        log: Vec<LogRecord>,
    },
    /// An `fmi2*` / `fmi3*` function returned a status other than OK/Warning.
    #[error("{function} returned {}{}", status.name_for(function), log_tail(log))]
    Fmi {
        /// The C function name, e.g. `fmi2DoStep` or `fmi3DoStep`.
        function: &'static str,
        /// The status it returned.
        status: Status,
        /// The instance's log at the time of the failure.
        log: Vec<LogRecord>,
    },
    /// A simulation failed at a given time.
    #[error("simulation failed at t = {time}: {source}")]
    Simulation {
        /// Communication point at which the failure happened.
        time: f64,
        /// What failed.
        #[source]
        source: Box<HarnessError>,
    },
    /// A CSV file or string is malformed.
    #[error("CSV error{} line {line}: {message}", path.as_ref().map(|p| format!(" in {}", p.display())).unwrap_or_default())]
    Csv {
        /// The file, if reading from a file.
        path: Option<PathBuf>,
        /// 1-based line number (0 if not line-specific).
        line: usize,
        /// What is wrong.
        message: String,
    },
}

impl HarnessError {
    /// The FMU log attached to this error, if any.
    pub fn log(&self) -> Option<&[LogRecord]> {
        match self {
            HarnessError::InstantiateFailed { log } | HarnessError::Fmi { log, .. } => Some(log),
            HarnessError::Simulation { source, .. } => source.log(),
            _ => None,
        }
    }

    /// The FMI status carried by this error, if it came from an `fmi2*` call.
    pub fn status(&self) -> Option<Status> {
        match self {
            HarnessError::Fmi { status, .. } => Some(*status),
            HarnessError::Simulation { source, .. } => source.status(),
            _ => None,
        }
    }
}

/// Shortcut for results of this crate.
pub type Result<T, E = HarnessError> = std::result::Result<T, E>;

/// Formats the last few log records for an error message.
fn log_tail(log: &[LogRecord]) -> String {
    const SHOWN: usize = 5;
    if log.is_empty() {
        return String::new();
    }
    let mut s = String::from("; FMU log");
    if log.len() > SHOWN {
        s.push_str(&format!(" (last {SHOWN} of {})", log.len()));
    }
    s.push(':');
    for r in &log[log.len().saturating_sub(SHOWN)..] {
        s.push_str(&format!("\n  {r}"));
    }
    s
}

impl fmt::Display for LogRecord {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}] {}: {}", self.status, self.category, self.message)
    }
}
