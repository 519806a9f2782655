//! The model-independent parts of a variable table: causality, variability, `initial`, the
//! base type with its start value, and [`Variable`], generic over the model's own "what is
//! it" kind `K` (each model's `variables.rs` defines its kind and builds its table). The
//! instance looks variables up by value reference through a [`VarIndex`]; `modelDescription.xml`
//! is written from the same table, by each edition (`crate::fmi2::model_description`,
//! `crate::fmi3::model_description`). A description may name calls by the model layer's
//! tokens (`@DoStep`, [`super::log`]): each edition's writer names them its way.

/// FMI causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// `parameter`.
    Parameter,
    /// `input`.
    Input,
    /// `output`.
    Output,
    /// `local` (Model Exchange's states and derivatives that are not outputs).
    Local,
}

impl Causality {
    /// The attribute value.
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        }
    }
}

/// FMI variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// `fixed`: set before initialisation only.
    Fixed,
    /// `discrete`: changes at communication points only.
    Discrete,
    /// `continuous`.
    Continuous,
}

impl Variability {
    /// The attribute value.
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// FMI `initial`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    /// `exact`: the start value is used.
    Exact,
    /// `calculated`: computed by the FMU (no start value).
    Calculated,
}

impl Initial {
    /// The attribute value.
    pub fn as_str(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Calculated => "calculated",
        }
    }
}

/// FMI base type with the start value.
#[derive(Debug, Clone, PartialEq)]
pub enum Type {
    /// `<Real>`: start, unit, displayUnit.
    Real {
        /// Start value (None where initial is calculated).
        start: Option<f64>,
        /// Unit name (declared in UnitDefinitions).
        unit: &'static str,
        /// Display unit, if any.
        display_unit: Option<&'static str>,
    },
    /// `<Integer>`: start, min, max.
    Integer {
        /// Start value.
        start: i32,
        /// Minimum, if bounded.
        min: Option<i32>,
        /// Maximum, if bounded.
        max: Option<i32>,
    },
    /// `<Boolean>`: start (None where initial is calculated).
    Boolean {
        /// Start value.
        start: Option<bool>,
    },
    /// `<String>`: start.
    String {
        /// Start value.
        start: &'static str,
    },
}

/// One FMU variable; `K` says what it is to the model's instance.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable<K> {
    /// Value reference (unique over all types).
    pub vr: u32,
    /// Structured name.
    pub name: String,
    /// What it is.
    pub kind: K,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// `initial`, where the attribute is written (None for inputs).
    pub initial: Option<Initial>,
    /// Type, start value, unit.
    pub ty: Type,
    /// One line of description.
    pub description: String,
}

/// Binary search of a table sorted by value reference (no allocation).
pub fn find<K>(table: &[Variable<K>], vr: u32) -> Option<&Variable<K>> {
    table
        .binary_search_by_key(&vr, |v| v.vr)
        .ok()
        .map(|i| &table[i])
}

/// A table sorted by value reference with a dense index, so that `GetReal`/`SetReal`
/// find a variable with one load instead of a binary search.
#[derive(Debug, Clone)]
pub struct VarIndex<K> {
    table: Vec<Variable<K>>,
    /// `table` position + 1 of each value reference up to the largest one (0: none).
    by_vr: Vec<u16>,
}

impl<K> Variable<K> {
    /// A fixed Integer parameter (`initial="exact"`) with its start value and range.
    pub fn integer_parameter(
        vr: u32,
        name: &str,
        kind: K,
        start: i32,
        range: (i32, i32),
        description: &str,
    ) -> Self {
        Variable {
            vr,
            name: name.into(),
            kind,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Exact),
            ty: Type::Integer {
                start,
                min: Some(range.0),
                max: Some(range.1),
            },
            description: description.into(),
        }
    }
}

impl<K: Copy> VarIndex<K> {
    /// Indexes a table (sorted by value reference, fewer than 65535 variables).
    pub fn new(table: Vec<Variable<K>>) -> Self {
        let max = table.iter().map(|v| v.vr as usize).max().unwrap_or(0);
        let mut by_vr = vec![0u16; max + 1];
        for (i, v) in table.iter().enumerate() {
            by_vr[v.vr as usize] = u16::try_from(i + 1).expect("fewer than 65535 variables");
        }
        VarIndex { table, by_vr }
    }

    /// The kind of the variable with value reference `vr`, if there is one.
    #[inline]
    pub fn kind_of(&self, vr: u32) -> Option<K> {
        match self.by_vr.get(vr as usize) {
            Some(&i) if i > 0 => Some(self.table[usize::from(i) - 1].kind),
            _ => None,
        }
    }

    /// The name of the variable with value reference `vr` ("?" if there is none).
    pub fn name(&self, vr: u32) -> &str {
        match self.by_vr.get(vr as usize) {
            Some(&i) if i > 0 => &self.table[usize::from(i) - 1].name,
            _ => "?",
        }
    }

    /// The table.
    pub fn table(&self) -> &[Variable<K>] {
        &self.table
    }
}

/// One item of an enumeration type.
#[derive(Debug, Clone, PartialEq)]
pub struct Item {
    /// Item name (for a String parameter: the string it stands for).
    pub name: String,
    /// Its value (the Integer's code, or k for the k-th string).
    pub value: i64,
    /// One line of description.
    pub description: String,
}

/// An enumeration type and the parameter that has it.
#[derive(Debug, Clone, PartialEq)]
pub struct Enumeration {
    /// The variable of the table (an Integer or a String parameter).
    pub variable: &'static str,
    /// `<EnumerationType name>`.
    pub type_name: &'static str,
    /// The items.
    pub items: Vec<Item>,
}

/// What a model declares beyond its table of scalars, for an edition with arrays and
/// enumerations (FMI 3.0): the scalars `name[1]` … `name[n]` (consecutive value references) as
/// one array, coded Integer and closed-list String parameters as enumerations.
#[derive(Debug, Clone, PartialEq)]
pub struct Extras {
    /// The token an importer of that edition instantiates with (its `instantiationToken`).
    pub instantiation_token: &'static str,
    /// The description of each array (its name without the index); the elements' own
    /// descriptions name one element each.
    pub arrays: Vec<(&'static str, &'static str)>,
    /// The enumeration types.
    pub enumerations: Vec<Enumeration>,
    /// The inputs that are time derivatives of other inputs (FMI 3.0's way of giving the
    /// Co-Simulation step what FMI 2.0's `SetRealInputDerivatives` gives it).
    pub input_derivatives: Vec<InputDerivative>,
}

/// An input that is the time derivative of order 1 or 2 of an input (array) of the table, for
/// an edition that declares such inputs as variables: FMI 3.0's `der(rail_z)` with
/// `derivative="vr of rail_z"` and `der(rail_z,2)` with `derivative="vr of der(rail_z)"`.
/// The Co-Simulation step uses its value as FMI 2.0's `SetRealInputDerivatives` of that order
/// (the input is the polynomial u + τu̇ + τ²ü/2 over the step); it keeps its value until set
/// again, as every input does. Model Exchange does not use it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InputDerivative {
    /// Its value reference (an array's, whose elements' value references follow it and are
    /// reserved); not a value reference of the table.
    pub vr: u32,
    /// The input it is a derivative of: an array (or a scalar) of the table, by name.
    pub input: &'static str,
    /// 1 or 2.
    pub order: i32,
    /// Its unit: the input's divided by s^order (the edition defines it from the input's unit
    /// where the model's units lack it).
    pub unit: &'static str,
}
