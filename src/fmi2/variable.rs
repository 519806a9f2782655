//! The model-independent parts of a variable table: causality, variability, `initial`, the
//! base type with its start value, and [`Variable`], generic over the model's own "what is
//! it" kind `K` (each model's `variables.rs` defines its kind and builds its table). The
//! instance looks variables up by value reference through a [`VarIndex`]; `modelDescription.xml`
//! is written from the same table ([`super::model_description`]).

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

/// A table sorted by value reference with a dense index, so that `fmi2GetReal`/`fmi2SetReal`
/// find a variable with one load instead of a binary search.
#[derive(Debug, Clone)]
pub struct VarIndex<K> {
    table: Vec<Variable<K>>,
    /// `table` position + 1 of each value reference up to the largest one (0: none).
    by_vr: Vec<u16>,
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
