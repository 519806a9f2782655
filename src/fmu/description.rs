//! What `modelDescription.xml` says about a model besides its variables, as data: its
//! [`ModelInfo`] (name, `modelIdentifier`, GUID, description, units, default experiment,
//! capabilities) and [`Structure`] (continuous states, dependencies, event indicators). Each
//! edition writes its own XML from these and the model's variable table
//! (`crate::fmi2::model_description`, `crate::fmi3::model_description`).
//!
//! One structure serves both interfaces. Its dependencies are those of the outputs as
//! functions of the current states and inputs (computed by each model from its matrices):
//! Model Exchange's at any time, and Co-Simulation's at a communication point, where an input
//! set there feeds through to the outputs that depend on it (each model's `feed_through`).
//! One declared dependency is numerically 0 in Co-Simulation: the rigid track's outputs on
//! `eta_rate`, Model Exchange's input, which Co-Simulation does not use (it takes η̇ from its
//! step).

use super::variable::{Type, Variable};

/// One unit of `<UnitDefinitions>`: name, SI base-unit exponents, display units.
#[derive(Debug, Clone, Copy)]
pub struct UnitDef {
    /// The unit's name as used by the variables.
    pub name: &'static str,
    /// Exponents of kg, m, s, rad (the base units this model needs).
    pub kg: i32,
    /// Exponent of m.
    pub m: i32,
    /// Exponent of s.
    pub s: i32,
    /// Exponent of rad.
    pub rad: i32,
    /// Display units: (name, factor, offset): display = factor·value + offset.
    pub display: &'static [(&'static str, f64, f64)],
}

/// A unit without display units: name and exponents of kg, m, s, rad.
pub const fn unit(name: &'static str, kg: i32, m: i32, s: i32, rad: i32) -> UnitDef {
    UnitDef {
        name,
        kg,
        m,
        s,
        rad,
        display: &[],
    }
}

/// The `<CoSimulation>` capability flags a model declares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Capabilities {
    /// `canInterpolateInputs` (the FMU uses input derivatives).
    pub can_interpolate_inputs: bool,
    /// `maxOutputDerivativeOrder`.
    pub max_output_derivative_order: u32,
    /// `canGetAndSetFMUstate`.
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate`.
    pub can_serialize_fmu_state: bool,
    /// `providesDirectionalDerivative`.
    pub provides_directional_derivative: bool,
}

/// One of Model Exchange's continuous states: its variable, its derivative's variable (value
/// references) and its nominal value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateVar {
    /// Value reference of the state.
    pub state: u32,
    /// Value reference of its derivative (the variable that gets `derivative="…"`).
    pub derivative: u32,
    /// `nominal` of the state, in its unit.
    pub nominal: f64,
}

/// How an unknown depends on a known (`dependenciesKind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum DepKind {
    /// Linear with a coefficient that depends on fixed parameters only.
    Fixed,
    /// Any other dependence (e.g. on a load position).
    Dependent,
}

impl DepKind {
    /// The `dependenciesKind` attribute's word.
    pub fn as_str(self) -> &'static str {
        match self {
            DepKind::Fixed => "fixed",
            DepKind::Dependent => "dependent",
        }
    }
}

/// What `<ModelStructure>` and `<ModelExchange>` need beyond the variables.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Structure {
    /// The continuous states, in state-vector (`<Derivatives>`) order.
    pub states: Vec<StateVar>,
    /// The knowns (value reference, kind) each output and derivative depends on, keyed by the
    /// unknown's value reference; an unknown without an entry depends on every known.
    pub deps: std::collections::BTreeMap<u32, Vec<(u32, DepKind)>>,
    /// The inputs each initial unknown (an output, state or derivative computed in
    /// Initialization Mode) depends on there, keyed by the unknown's value reference; it also
    /// depends on every parameter. An unknown without an entry depends on every known.
    pub init_inputs: std::collections::BTreeMap<u32, Vec<u32>>,
    /// The unknowns that depend on time itself (FMI 3.0 declares the known `time` for them;
    /// FMI 2.0 has no time variable here).
    pub time_dependent: std::collections::BTreeSet<u32>,
    /// `numberOfEventIndicators`.
    pub n_event_indicators: usize,
}

/// What `modelDescription.xml` says about a model besides its variables.
#[derive(Debug, Clone, Copy)]
pub struct ModelInfo {
    /// `modelName`.
    pub model_name: &'static str,
    /// `modelIdentifier`: the name of the shared library in `binaries/<platform>/`.
    pub model_identifier: &'static str,
    /// `guid` (2.0) / `instantiationToken` (3.0), checked at instantiation.
    pub guid: &'static str,
    /// `description`.
    pub description: &'static str,
    /// `<UnitDefinitions>`: every unit a variable uses.
    pub units: &'static [UnitDef],
    /// `<DefaultExperiment>`: start, stop, step (s).
    pub default_experiment: (f64, f64, f64),
    /// `<CoSimulation>` flags.
    pub capabilities: Capabilities,
    /// Whether the model has a Model-Exchange interface (`<ModelExchange>` is declared and
    /// the editions instantiate it for Model Exchange).
    pub model_exchange: bool,
}

/// Checks that every unit (and display unit) a table uses is defined in `units` (the models'
/// tests call it).
pub fn check_units<K>(units: &[UnitDef], vars: &[Variable<K>]) -> Result<(), String> {
    for v in vars {
        if let Type::Real {
            unit, display_unit, ..
        } = v.ty
        {
            let u = units
                .iter()
                .find(|u| u.name == unit)
                .ok_or_else(|| format!("unit {unit} of {} is not defined", v.name))?;
            if let Some(d) = display_unit {
                if !u.display.iter().any(|x| x.0 == d) {
                    return Err(format!("display unit {d} of {} is not defined", v.name));
                }
            }
        }
    }
    Ok(())
}
