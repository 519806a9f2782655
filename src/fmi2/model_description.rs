//! The `modelDescription.xml` writer, shared by every model: it is parametrised by a
//! [`ModelInfo`] (name, `modelIdentifier`, GUID, description, units, default experiment,
//! capabilities) and the model's variable table ([`super::variable::Variable`]). Each model
//! has its `model_description_xml()` ([`super::vehicle::model_description_xml`],
//! [`super::bridge::model_description_xml`]); the generated texts are checked in under
//! `modelDescription/` and unit tests fail when they drift apart (`cargo run -p fmu-build
//! --release` regenerates them).
//!
//! One `<ModelStructure>` serves both interfaces. Its `dependencies` are Model Exchange's,
//! where an output is a function of the current states and inputs ([`Structure`], computed
//! by each model from its matrices); in Co-Simulation the outputs are left limits of the last
//! step and depend on no input set at the current communication point, so the declared
//! dependencies are a superset there (allowed: a declared dependency may be numerically 0).
//! `<InitialUnknowns>` lists every calculated output, state and derivative without
//! `dependencies` (the initial values depend on the initial inputs and parameters).

pub use super::log::LOG_CATEGORIES;
use super::variable::{Causality, Initial, Type, Variable};
use std::fmt::Write;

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
    /// `canInterpolateInputs` (the FMU uses `fmi2SetRealInputDerivatives`).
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
    fn as_str(self) -> &'static str {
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
    /// `guid`, checked by `fmi2Instantiate`.
    pub guid: &'static str,
    /// `description`.
    pub description: &'static str,
    /// `<UnitDefinitions>`: every unit a variable uses.
    pub units: &'static [UnitDef],
    /// `<DefaultExperiment>`: start, stop, step (s).
    pub default_experiment: (f64, f64, f64),
    /// `<CoSimulation>` flags.
    pub capabilities: Capabilities,
}

/// Escapes text for an XML attribute value (double-quoted).
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\t' => out.push_str("&#9;"),
            // Other C0 controls are not allowed in XML 1.0 at all.
            c if (c as u32) < 0x20 => out.push('?'),
            c => out.push(c),
        }
    }
    out
}

/// An xs:double that round-trips: shortest representation, exponent form for very large or
/// small magnitudes.
pub fn real(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 {
        "0".into()
    } else if !(1e-4..1e7).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn bool_attr(b: bool) -> &'static str {
    if b {
        "true"
    } else {
        "false"
    }
}

/// Extra attributes of a `<Real>`: `derivative` (ScalarVariable index) and `nominal`.
#[derive(Default, Clone, Copy)]
struct RealExtra {
    derivative: Option<usize>,
    nominal: Option<f64>,
}

fn scalar_variable<K>(out: &mut String, index: usize, v: &Variable<K>, extra: RealExtra) {
    let _ = writeln!(out, "    <!-- index {index} -->");
    let _ = write!(
        out,
        "    <ScalarVariable name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{}\"",
        escape(&v.name),
        v.vr,
        escape(&v.description),
        v.causality.as_str(),
        v.variability.as_str()
    );
    if let Some(i) = v.initial {
        let _ = write!(out, " initial=\"{}\"", i.as_str());
    }
    out.push_str(">\n");
    match &v.ty {
        Type::Real {
            start,
            unit,
            display_unit,
        } => {
            let _ = write!(out, "      <Real unit=\"{}\"", escape(unit));
            if let Some(d) = display_unit {
                let _ = write!(out, " displayUnit=\"{}\"", escape(d));
            }
            if let Some(n) = extra.nominal {
                let _ = write!(out, " nominal=\"{}\"", real(n));
            }
            if let Some(d) = extra.derivative {
                let _ = write!(out, " derivative=\"{d}\"");
            }
            if let Some(s) = start {
                let _ = write!(out, " start=\"{}\"", real(*s));
            }
            out.push_str("/>\n");
        }
        Type::Integer { start, min, max } => {
            out.push_str("      <Integer");
            if let Some(m) = min {
                let _ = write!(out, " min=\"{m}\"");
            }
            if let Some(m) = max {
                let _ = write!(out, " max=\"{m}\"");
            }
            let _ = writeln!(out, " start=\"{start}\"/>");
        }
        Type::Boolean { start } => {
            out.push_str("      <Boolean");
            if let Some(b) = start {
                let _ = write!(out, " start=\"{}\"", bool_attr(*b));
            }
            out.push_str("/>\n");
        }
        Type::String { start } => {
            let _ = writeln!(out, "      <String start=\"{}\"/>", escape(start));
        }
    }
    out.push_str("    </ScalarVariable>\n");
}

/// The `dependencies` and `dependenciesKind` attributes of an unknown (empty if it depends on
/// every known); `index` maps value references to ScalarVariable indices.
fn dependency_attrs(
    st: &Structure,
    vr: u32,
    index: &std::collections::HashMap<u32, usize>,
) -> String {
    let Some(d) = st.deps.get(&vr) else {
        return String::new();
    };
    let mut known: Vec<(usize, DepKind)> = d.iter().map(|(k, kind)| (index[k], *kind)).collect();
    known.sort();
    let idx: Vec<String> = known.iter().map(|(i, _)| i.to_string()).collect();
    let kinds: Vec<&str> = known.iter().map(|(_, k)| k.as_str()).collect();
    format!(
        " dependencies=\"{}\" dependenciesKind=\"{}\"",
        idx.join(" "),
        kinds.join(" ")
    )
}

/// The complete `modelDescription.xml` of a model.
pub fn model_description_xml<K>(info: &ModelInfo, vars: &[Variable<K>], st: &Structure) -> String {
    let index: std::collections::HashMap<u32, usize> = vars
        .iter()
        .enumerate()
        .map(|(i, v)| (v.vr, i + 1))
        .collect();
    let mut out = String::with_capacity(64 * 1024);
    out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        out,
        "<!-- Generated by fmu-build from railvib::fmi2 ({}: variables.rs; model_description.rs). Do not edit. -->",
        info.model_identifier
    );
    let _ = writeln!(
        out,
        "<fmiModelDescription\n  fmiVersion=\"2.0\"\n  modelName=\"{}\"\n  guid=\"{}\"\n  \
         description=\"{}\"\n  version=\"{}\"\n  license=\"{}\"\n  generationTool=\"railvib {} (fmu-build)\"\n  \
         variableNamingConvention=\"structured\"\n  numberOfEventIndicators=\"{}\">",
        escape(info.model_name),
        escape(info.guid),
        escape(info.description),
        env!("CARGO_PKG_VERSION"),
        escape(env!("CARGO_PKG_LICENSE")),
        env!("CARGO_PKG_VERSION"),
        st.n_event_indicators,
    );
    let c = info.capabilities;
    let _ = writeln!(
        out,
        "  <ModelExchange\n    modelIdentifier=\"{}\"\n    needsExecutionTool=\"false\"\n    \
         completedIntegratorStepNotNeeded=\"true\"\n    \
         canBeInstantiatedOnlyOncePerProcess=\"false\"\n    canNotUseMemoryManagementFunctions=\"true\"\n    \
         canGetAndSetFMUstate=\"{}\"\n    canSerializeFMUstate=\"{}\"\n    providesDirectionalDerivative=\"{}\"/>",
        escape(info.model_identifier),
        bool_attr(c.can_get_and_set_fmu_state),
        bool_attr(c.can_serialize_fmu_state),
        bool_attr(c.provides_directional_derivative),
    );
    let _ = writeln!(
        out,
        "  <CoSimulation\n    modelIdentifier=\"{}\"\n    needsExecutionTool=\"false\"\n    \
         canHandleVariableCommunicationStepSize=\"true\"\n    canInterpolateInputs=\"{}\"\n    \
         maxOutputDerivativeOrder=\"{}\"\n    canRunAsynchronuously=\"false\"\n    \
         canBeInstantiatedOnlyOncePerProcess=\"false\"\n    canNotUseMemoryManagementFunctions=\"true\"\n    \
         canGetAndSetFMUstate=\"{}\"\n    canSerializeFMUstate=\"{}\"\n    providesDirectionalDerivative=\"{}\"/>",
        escape(info.model_identifier),
        bool_attr(c.can_interpolate_inputs),
        c.max_output_derivative_order,
        bool_attr(c.can_get_and_set_fmu_state),
        bool_attr(c.can_serialize_fmu_state),
        bool_attr(c.provides_directional_derivative),
    );
    unit_definitions(&mut out, info.units);
    log_categories(&mut out, "fmi2");
    default_experiment(&mut out, info.default_experiment);
    out.push_str("  <ModelVariables>\n");
    for (i, v) in vars.iter().enumerate() {
        let mut extra = RealExtra::default();
        if let Some(s) = st.states.iter().find(|s| s.state == v.vr) {
            extra.nominal = Some(s.nominal);
        }
        if let Some(s) = st.states.iter().find(|s| s.derivative == v.vr) {
            extra.derivative = Some(index[&s.state]);
        }
        scalar_variable(&mut out, i + 1, v, extra);
    }
    out.push_str("  </ModelVariables>\n");
    out.push_str("  <ModelStructure>\n");
    out.push_str("    <Outputs>\n");
    for (i, v) in vars.iter().enumerate() {
        if v.causality == Causality::Output {
            let deps = dependency_attrs(st, v.vr, &index);
            let _ = writeln!(out, "      <Unknown index=\"{}\"{deps}/>", i + 1);
        }
    }
    out.push_str("    </Outputs>\n");
    if !st.states.is_empty() {
        // The order of <Derivatives> is the order of the state vector.
        out.push_str("    <Derivatives>\n");
        for s in &st.states {
            let deps = dependency_attrs(st, s.derivative, &index);
            let _ = writeln!(
                out,
                "      <Unknown index=\"{}\"{deps}/>",
                index[&s.derivative]
            );
        }
        out.push_str("    </Derivatives>\n");
    }
    // The initial outputs, states and derivatives depend on the initial inputs (static
    // equilibrium) and on the parameters: no `dependencies` attribute = depends on all knowns.
    out.push_str("    <InitialUnknowns>\n");
    for (i, v) in vars.iter().enumerate() {
        let is_state = st
            .states
            .iter()
            .any(|s| s.state == v.vr || s.derivative == v.vr);
        if (v.causality == Causality::Output || is_state) && v.initial == Some(Initial::Calculated)
        {
            let _ = writeln!(out, "      <Unknown index=\"{}\"/>", i + 1);
        }
    }
    out.push_str("    </InitialUnknowns>\n");
    out.push_str("  </ModelStructure>\n");
    out.push_str("</fmiModelDescription>\n");
    out
}

/// `<UnitDefinitions>` (the same in FMI 2.0 and 3.0).
pub fn unit_definitions(out: &mut String, units: &[UnitDef]) {
    out.push_str("  <UnitDefinitions>\n");
    for u in units {
        let _ = write!(
            out,
            "    <Unit name=\"{}\">\n      <BaseUnit",
            escape(u.name)
        );
        for (n, e) in [("kg", u.kg), ("m", u.m), ("s", u.s), ("rad", u.rad)] {
            if e != 0 {
                let _ = write!(out, " {n}=\"{e}\"");
            }
        }
        out.push_str("/>\n");
        for (name, factor, offset) in u.display {
            let _ = writeln!(
                out,
                "      <DisplayUnit name=\"{}\" factor=\"{}\" offset=\"{}\"/>",
                escape(name),
                real(*factor),
                real(*offset)
            );
        }
        out.push_str("    </Unit>\n");
    }
    out.push_str("  </UnitDefinitions>\n");
}

/// `<LogCategories>`, the descriptions naming the functions of FMI version `prefix`
/// (`fmi2` or `fmi3`).
pub fn log_categories(out: &mut String, prefix: &str) {
    out.push_str("  <LogCategories>\n");
    for (name, desc) in LOG_CATEGORIES {
        let _ = writeln!(
            out,
            "    <Category name=\"{}\" description=\"{}\"/>",
            escape(name),
            escape(&desc.replace("fmi2", prefix))
        );
    }
    out.push_str("  </LogCategories>\n");
}

/// `<DefaultExperiment>` of (start, stop, step).
pub fn default_experiment(out: &mut String, (t0, t1, h): (f64, f64, f64)) {
    let _ = writeln!(
        out,
        "  <DefaultExperiment startTime=\"{}\" stopTime=\"{}\" stepSize=\"{}\"/>",
        real(t0),
        real(t1),
        real(h)
    );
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_round_trip() {
        for x in [
            0.0,
            1.0,
            -2.5,
            1e-7,
            3.107e9,
            200.0 / 3.6,
            0.015,
            26.105e3,
            5e-324,
            1.7e308,
        ] {
            let s = real(x);
            assert_eq!(s.parse::<f64>().unwrap(), x, "{s}");
        }
        assert_eq!(
            escape("a<b & \"c\" 'd'"),
            "a&lt;b &amp; &quot;c&quot; &apos;d&apos;"
        );
    }
}
