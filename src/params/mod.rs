//! Vehicle, track and equipment constants, with presets per seed paper and validation.
//!
//! # Conventions
//! * SI units everywhere (kg, m, N, s, rad).
//! * **Suspension constants are the seeds' totals**, exactly as they appear in the seeds'
//!   equations: `k_zc` is the seed's 2k_zc (secondary vertical stiffness of one bogie, both
//!   sides together), `k_zb` is 2k_zb (primary vertical stiffness of one wheelset, both axle
//!   boxes), `k_H` is 2k_H (contact stiffness of one wheelset, two wheels), `k_zr`/`c_zr` are
//!   2k_zr/2c_zr (the track under one wheelset, both rails), `k_ze`/`c_ze` are 2k_ze/2c_ze (one
//!   equipment mount). A seed that prints "4k_zb = 4.4 MN/m" (per bogie) therefore gives
//!   `k_zb = 2.2e6`.
//! * Inertias are J = m·i² (seeds 001–003); the thesis (004) prints J = 0.5·m·i², and its
//!   preset keeps the thesis's printed values.
//!
//! The table [`PARAMS`] is the one list of every real-valued constant: name (also the FMU
//! variable name and the CLI's `--param NAME=VALUE`), unit, seed symbol, description. The FMU's
//! modelDescription.xml, the parameter table of docs/model.md and the CLI all come from it.

#![allow(non_snake_case)] // fields carry the seeds' symbols (J_c, EI, k_H)

use serde::{Deserialize, Serialize};
use std::fmt;

mod presets;
pub use presets::{preset, PRESET_NAMES};

/// How the under-floor equipment (seed 003) is attached to the carbody.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum EquipmentMount {
    /// No equipment.
    #[default]
    None,
    /// Rigidly fixed: its mass m_e and inertia J_e move with the carbody at x_e.
    Rigid,
    /// On two Kelvin–Voigt mounts 2k_ze, 2c_ze at ±a_e about its centre (adds z_e, θ_e).
    Elastic,
}

impl EquipmentMount {
    /// Parses `none`, `rigid` or `elastic`.
    pub fn from_name(s: &str) -> Result<Self, ParamError> {
        match s {
            "none" => Ok(Self::None),
            "rigid" => Ok(Self::Rigid),
            "elastic" => Ok(Self::Elastic),
            _ => Err(ParamError::UnknownName {
                kind: "equipment mounting",
                name: s.to_string(),
                expected: "none, rigid, elastic".into(),
            }),
        }
    }
    /// The CLI/FMU name.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Rigid => "rigid",
            Self::Elastic => "elastic",
        }
    }
}

/// All constants of the vehicle–track system. Field docs give the seed symbol and unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// m_c — carbody mass, kg.
    pub m_c: f64,
    /// J_c — carbody pitch inertia about its centre, kg·m².
    pub J_c: f64,
    /// l_c (L in 003) — carbody length, m.
    pub l_c: f64,
    /// a_c — half the distance between the bogie centres (the seeds' 2a_c is the carbody wheelbase), m.
    pub a_c: f64,
    /// E_cI_c — bending stiffness of the equivalent free–free beam, N·m².
    pub EI: f64,
    /// ξ_m — modal damping ratio of each carbody bending mode (seeds: 0.015), –.
    pub xi_c: f64,
    /// m_mc — modal mass of the symmetric bending mode, kg; 0 = computed from ρ∫X₂² (default).
    pub m_m2: f64,
    /// k_mc — modal stiffness of the symmetric bending mode, N/m; 0 = computed from EI∫X₂''².
    pub k_m2: f64,
    /// c_mc — modal damping of the symmetric bending mode, N·s/m; 0 = 2ξ_m√(k_m2·m_m2).
    pub c_m2: f64,
    /// h_c — depth of the secondary longitudinal link below the carbody neutral fibre, m.
    pub h_c: f64,
    /// m_b — bogie frame mass, kg.
    pub m_b: f64,
    /// J_b — bogie frame pitch inertia, kg·m².
    pub J_b: f64,
    /// a_b — half the bogie wheelbase (the seeds' 2a_b), m.
    pub a_b: f64,
    /// h_b (h_b2 in 002) — height of the secondary longitudinal link above the bogie centre, m.
    pub h_b: f64,
    /// h_b1 (002) — depth of the primary longitudinal (axle guidance) plane below the bogie centre, m.
    pub h_b1: f64,
    /// 2k_zc — secondary vertical stiffness per bogie, N/m.
    pub k_zc: f64,
    /// 2c_zc — secondary vertical damping per bogie, N·s/m.
    pub c_zc: f64,
    /// 2k_xc — secondary longitudinal (traction link) stiffness per bogie, N/m.
    pub k_xc: f64,
    /// 2c_xc — secondary longitudinal damping per bogie, N·s/m.
    pub c_xc: f64,
    /// 2k_θc (002) — secondary carbody–bogie pitch stiffness per bogie, N·m/rad (extended models).
    pub k_thc: f64,
    /// 2c_θc (002) — secondary carbody–bogie pitch damping per bogie, N·m·s/rad (extended models).
    pub c_thc: f64,
    /// 2k_zb — primary vertical stiffness per wheelset, N/m.
    pub k_zb: f64,
    /// 2c_zb — primary vertical damping per wheelset, N·s/m.
    pub c_zb: f64,
    /// 2k_xb (002) — primary longitudinal (elastic steering) stiffness per wheelset, N/m (extended models).
    pub k_xb: f64,
    /// 2c_xb (002) — primary longitudinal damping per wheelset, N·s/m (extended models).
    pub c_xb: f64,
    /// m_w (m_o in 002) — wheelset mass, kg (elastic-track and extended models).
    pub m_w: f64,
    /// 2k_H — linearised Hertz contact stiffness per wheelset, N/m.
    pub k_H: f64,
    /// m_r (m_s in 002) — rail mass lumped under one wheelset, kg (elastic track).
    pub m_r: f64,
    /// 2k_zr (2k_zs in 002) — track vertical stiffness under one wheelset, N/m (elastic track).
    pub k_zr: f64,
    /// 2c_zr (2c_zs in 002) — track vertical damping under one wheelset, N·s/m (elastic track).
    pub c_zr: f64,
    /// m_e (003) — suspended equipment mass, kg.
    pub m_e: f64,
    /// J_e (003) — suspended equipment pitch inertia, kg·m².
    pub J_e: f64,
    /// 2k_ze (003) — vertical stiffness of one equipment mount, N/m.
    pub k_ze: f64,
    /// 2c_ze (003) — vertical damping of one equipment mount, N·s/m.
    pub c_ze: f64,
    /// a_e (003) — half the distance between the two equipment mounts, m.
    pub a_e: f64,
    /// x_e — longitudinal position of the equipment centre from the carbody centre, positive
    /// towards bogie 1 (003 uses 0), m.
    pub x_e: f64,
    /// Number of carbody bending modes (1: symmetric T₂ only; 2: adds antisymmetric T₃).
    /// The extended models always use 2.
    pub bending_modes: u32,
    /// Suspended equipment mounting.
    pub equipment: EquipmentMount,
}

/// Which total a constant is, shown in docs and modelDescription.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Check {
    /// Must be > 0.
    Positive,
    /// Must be ≥ 0.
    NonNegative,
    /// Any finite value.
    Finite,
}

/// Metadata of one real-valued parameter.
#[derive(Debug, Clone, Copy)]
pub struct ParamInfo {
    /// Name: the struct field, the FMU variable and the CLI `--param` name.
    pub name: &'static str,
    /// SI unit, as declared in modelDescription's UnitDefinitions ("1" for dimensionless).
    pub unit: &'static str,
    /// The symbol in the seed papers (with the seeds' multiplier, e.g. "2k_zc").
    pub symbol: &'static str,
    /// One line: what it is and which total it is.
    pub description: &'static str,
    /// Validation class.
    pub check: Check,
    /// Which model variants use it.
    pub used_by: &'static str,
    get: fn(&Params) -> f64,
    set: fn(&mut Params, f64),
}

impl ParamInfo {
    /// Reads this parameter from a parameter set.
    pub fn get(&self, p: &Params) -> f64 {
        (self.get)(p)
    }
    /// Writes this parameter (no validation: call [`Params::validate`]).
    pub fn set(&self, p: &mut Params, v: f64) {
        (self.set)(p, v)
    }
}

macro_rules! param_table {
    ($( $field:ident, $unit:expr, $symbol:expr, $check:ident, $used:expr, $desc:expr; )*) => {
        /// Every real-valued constant, in a stable order (the FMU's value references follow it).
        pub const PARAMS: &[ParamInfo] = &[
            $( ParamInfo {
                name: stringify!($field),
                unit: $unit,
                symbol: $symbol,
                description: $desc,
                check: Check::$check,
                used_by: $used,
                get: |p: &Params| p.$field,
                set: |p: &mut Params, v: f64| p.$field = v,
            }, )*
        ];
    };
}

param_table! {
    m_c, "kg", "m_c", Positive, "all", "carbody mass";
    J_c, "kg.m2", "J_c", Positive, "all", "carbody pitch inertia about its centre (J = m i^2)";
    l_c, "m", "l_c", Positive, "all", "carbody length";
    a_c, "m", "a_c", Positive, "all", "half the distance between bogie centres (2a_c = carbody wheelbase)";
    EI, "N.m2", "E_cI_c", Positive, "all", "bending stiffness of the free-free carbody beam";
    xi_c, "1", "xi_m", NonNegative, "all", "modal damping ratio of each carbody bending mode";
    m_m2, "kg", "m_mc", NonNegative, "all", "modal mass of symmetric bending, 0 = from rho*int(X2^2)";
    k_m2, "N/m", "k_mc", NonNegative, "all", "modal stiffness of symmetric bending, 0 = from EI*int(X2''^2)";
    c_m2, "N.s/m", "c_mc", NonNegative, "all", "modal damping of symmetric bending, 0 = 2 xi_m sqrt(k m)";
    h_c, "m", "h_c", Finite, "all", "depth of secondary longitudinal link below carbody neutral fibre";
    m_b, "kg", "m_b", Positive, "all", "bogie frame mass";
    J_b, "kg.m2", "J_b", Positive, "all", "bogie frame pitch inertia";
    a_b, "m", "a_b", Positive, "all", "half the bogie wheelbase (2a_b)";
    h_b, "m", "h_b (h_b2)", Finite, "all", "height of secondary longitudinal link above bogie centre";
    h_b1, "m", "h_b1", Finite, "extended", "depth of axle guidance plane below bogie centre";
    k_zc, "N/m", "2k_zc", Positive, "all", "secondary vertical stiffness per bogie (both sides)";
    c_zc, "N.s/m", "2c_zc", NonNegative, "all", "secondary vertical damping per bogie";
    k_xc, "N/m", "2k_xc", NonNegative, "all", "secondary longitudinal (traction link) stiffness per bogie";
    c_xc, "N.s/m", "2c_xc", NonNegative, "all", "secondary longitudinal damping per bogie";
    k_thc, "N.m/rad", "2k_thetac", NonNegative, "extended", "secondary carbody-bogie pitch stiffness per bogie";
    c_thc, "N.m.s/rad", "2c_thetac", NonNegative, "extended", "secondary carbody-bogie pitch damping per bogie";
    k_zb, "N/m", "2k_zb", Positive, "all", "primary vertical stiffness per wheelset (both axle boxes)";
    c_zb, "N.s/m", "2c_zb", NonNegative, "all", "primary vertical damping per wheelset";
    k_xb, "N/m", "2k_xb", NonNegative, "extended", "primary longitudinal (elastic steering) stiffness per wheelset";
    c_xb, "N.s/m", "2c_xb", NonNegative, "extended", "primary longitudinal damping per wheelset";
    m_w, "kg", "m_w (m_o)", Positive, "elastic, extended", "wheelset mass";
    k_H, "N/m", "2k_H", Positive, "elastic, extended", "linear Hertz contact stiffness per wheelset (two wheels)";
    m_r, "kg", "m_r (m_s)", Positive, "elastic", "rail mass lumped under one wheelset";
    k_zr, "N/m", "2k_zr", Positive, "elastic", "track vertical stiffness under one wheelset";
    c_zr, "N.s/m", "2c_zr", NonNegative, "elastic", "track vertical damping under one wheelset";
    m_e, "kg", "m_e", Positive, "equipment", "suspended equipment mass";
    J_e, "kg.m2", "J_e", Positive, "equipment", "suspended equipment pitch inertia";
    k_ze, "N/m", "2k_ze", Positive, "elastic equipment", "vertical stiffness of one equipment mount";
    c_ze, "N.s/m", "2c_ze", NonNegative, "elastic equipment", "vertical damping of one equipment mount";
    a_e, "m", "a_e", Positive, "equipment", "half the distance between the equipment mounts";
    x_e, "m", "x_e", Finite, "equipment", "equipment centre from carbody centre, + towards bogie 1";
}

/// A parameter-related error: always names the parameter and the offending value.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamError {
    /// A value outside its physical range.
    Invalid {
        /// Parameter name.
        name: String,
        /// The rejected value.
        value: f64,
        /// Why it is rejected.
        reason: String,
    },
    /// An unknown parameter, preset, track model, … name.
    UnknownName {
        /// What kind of name.
        kind: &'static str,
        /// The name given.
        name: String,
        /// The accepted names.
        expected: String,
    },
    /// A parameter file that could not be read or parsed.
    File(String),
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamError::Invalid {
                name,
                value,
                reason,
            } => write!(f, "invalid parameter {name} = {value}: {reason}"),
            ParamError::UnknownName {
                kind,
                name,
                expected,
            } => write!(f, "unknown {kind} '{name}' (expected one of: {expected})"),
            ParamError::File(msg) => write!(f, "parameter file: {msg}"),
        }
    }
}

impl std::error::Error for ParamError {}

fn invalid(name: &str, value: f64, reason: impl Into<String>) -> ParamError {
    ParamError::Invalid {
        name: name.to_string(),
        value,
        reason: reason.into(),
    }
}

impl Default for Params {
    /// The seed 001 vehicle and track (the FMU's and the CLI's default).
    fn default() -> Self {
        presets::seed001()
    }
}

impl Params {
    /// Looks a parameter up by name.
    pub fn info(name: &str) -> Result<&'static ParamInfo, ParamError> {
        PARAMS
            .iter()
            .find(|p| p.name == name)
            .ok_or_else(|| ParamError::UnknownName {
                kind: "parameter",
                name: name.to_string(),
                expected: PARAMS.iter().map(|p| p.name).collect::<Vec<_>>().join(", ")
                    + ", bending_modes, equipment",
            })
    }

    /// Reads a real-valued parameter by name.
    pub fn get(&self, name: &str) -> Result<f64, ParamError> {
        Ok(Self::info(name)?.get(self))
    }

    /// Sets a parameter by name from text (`--param NAME=VALUE`). Real parameters take a number;
    /// `bending_modes` an integer; `equipment` one of none/rigid/elastic. Does not validate the
    /// whole set: call [`Params::validate`] afterwards.
    pub fn set_from_str(&mut self, name: &str, value: &str) -> Result<(), ParamError> {
        match name {
            "bending_modes" => {
                self.bending_modes = value.trim().parse().map_err(|_| ParamError::Invalid {
                    name: name.into(),
                    value: f64::NAN,
                    reason: format!("'{value}' is not an integer"),
                })?;
                Ok(())
            }
            "equipment" => {
                self.equipment = EquipmentMount::from_name(value.trim())?;
                Ok(())
            }
            _ => {
                let info = Self::info(name)?;
                let v: f64 = value.trim().parse().map_err(|_| ParamError::Invalid {
                    name: name.into(),
                    value: f64::NAN,
                    reason: format!("'{value}' is not a number"),
                })?;
                info.set(self, v);
                Ok(())
            }
        }
    }

    /// Applies `NAME=VALUE` overrides in order, then validates.
    pub fn with_overrides<S: AsRef<str>>(mut self, overrides: &[S]) -> Result<Self, ParamError> {
        for o in overrides {
            let o = o.as_ref();
            let (n, v) = o.split_once('=').ok_or_else(|| ParamError::Invalid {
                name: o.to_string(),
                value: f64::NAN,
                reason: "expected NAME=VALUE".into(),
            })?;
            self.set_from_str(n.trim(), v)?;
        }
        self.validate()?;
        Ok(self)
    }

    /// Parses a TOML or JSON parameter file (every field required, unknown fields rejected)
    /// and validates it. A file may also give `preset = "NAME"` plus a subset of fields,
    /// which override that preset.
    pub fn from_file_text(text: &str, json: bool) -> Result<Self, ParamError> {
        let table: serde_json::Value = if json {
            serde_json::from_str(text).map_err(|e| ParamError::File(e.to_string()))?
        } else {
            let t: toml::Value =
                toml::from_str(text).map_err(|e| ParamError::File(e.to_string()))?;
            serde_json::to_value(t).map_err(|e| ParamError::File(e.to_string()))?
        };
        let serde_json::Value::Object(mut map) = table else {
            return Err(ParamError::File("expected a table of NAME = VALUE".into()));
        };
        let base = match map.remove("preset") {
            Some(serde_json::Value::String(name)) => preset(&name)?,
            Some(other) => {
                return Err(ParamError::File(format!(
                    "preset must be a string, got {other}"
                )))
            }
            None => {
                let p: Params = serde_json::from_value(serde_json::Value::Object(map))
                    .map_err(|e| ParamError::File(e.to_string()))?;
                p.validate()?;
                return Ok(p);
            }
        };
        let mut full = serde_json::to_value(&base).map_err(|e| ParamError::File(e.to_string()))?;
        let obj = full
            .as_object_mut()
            .expect("Params serialises to an object");
        for (k, v) in map {
            if !obj.contains_key(&k) {
                return Err(ParamError::UnknownName {
                    kind: "parameter",
                    name: k,
                    expected: "the field names of Params".into(),
                });
            }
            obj.insert(k, v);
        }
        let p: Params =
            serde_json::from_value(full).map_err(|e| ParamError::File(e.to_string()))?;
        p.validate()?;
        Ok(p)
    }

    /// Reads a parameter file (`.json` is JSON, anything else TOML).
    pub fn from_path(path: &std::path::Path) -> Result<Self, ParamError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ParamError::File(format!("{}: {e}", path.display())))?;
        let json = path.extension().is_some_and(|e| e == "json");
        Self::from_file_text(&text, json)
    }

    /// Checks every constant (finite, sign) and the geometry. The error names the first
    /// offending parameter and its value.
    pub fn validate(&self) -> Result<(), ParamError> {
        for info in PARAMS {
            let v = info.get(self);
            if !v.is_finite() {
                return Err(invalid(info.name, v, "must be a finite number"));
            }
            let needed = match info.used_by {
                "equipment" => self.equipment != EquipmentMount::None,
                "elastic equipment" => self.equipment == EquipmentMount::Elastic,
                _ => true,
            };
            match info.check {
                Check::Positive if needed && v <= 0.0 => {
                    return Err(invalid(
                        info.name,
                        v,
                        format!("{} must be positive", info.description),
                    ))
                }
                Check::NonNegative if v < 0.0 => {
                    return Err(invalid(
                        info.name,
                        v,
                        format!("{} must not be negative", info.description),
                    ))
                }
                _ => {}
            }
        }
        if self.a_c >= self.l_c / 2.0 {
            return Err(invalid(
                "a_c",
                self.a_c,
                format!(
                    "the bogie centres must lie on the carbody: a_c < l_c/2 = {}",
                    self.l_c / 2.0
                ),
            ));
        }
        if self.a_b >= self.a_c {
            return Err(invalid(
                "a_b",
                self.a_b,
                format!(
                    "the two bogies' wheelsets must not overlap: a_b < a_c = {}",
                    self.a_c
                ),
            ));
        }
        if !(1..=2).contains(&self.bending_modes) {
            return Err(invalid(
                "bending_modes",
                self.bending_modes as f64,
                "1 (symmetric) or 2 (symmetric + antisymmetric) bending modes",
            ));
        }
        let given = [self.m_m2, self.k_m2].iter().filter(|v| **v > 0.0).count();
        if given == 1 {
            return Err(invalid(
                if self.m_m2 > 0.0 { "k_m2" } else { "m_m2" },
                0.0,
                "give both m_m2 and k_m2 (or neither, to compute them from EI)",
            ));
        }
        if self.equipment != EquipmentMount::None {
            let reach = self.x_e.abs() + self.a_e;
            if reach >= self.l_c / 2.0 {
                return Err(invalid(
                    "x_e",
                    self.x_e,
                    format!("the equipment mounts (|x_e| + a_e = {reach}) must lie on the carbody"),
                ));
            }
        }
        Ok(())
    }

    /// Longitudinal position s_j of wheelset j (0-based, 0 = leading) from the carbody centre,
    /// positive forwards: a_c + a_b, a_c − a_b, −a_c + a_b, −a_c − a_b (m).
    pub fn wheelset_positions(&self) -> [f64; 4] {
        [
            self.a_c + self.a_b,
            self.a_c - self.a_b,
            -self.a_c + self.a_b,
            -self.a_c - self.a_b,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_is_valid() {
        for name in PRESET_NAMES {
            preset(name).unwrap().validate().unwrap();
        }
    }

    #[test]
    fn table_names_unique_and_roundtrip() {
        let mut p = Params::default();
        for (i, info) in PARAMS.iter().enumerate() {
            assert!(
                PARAMS[..i].iter().all(|o| o.name != info.name),
                "{}",
                info.name
            );
            info.set(&mut p, 1.0 + i as f64);
            assert_eq!(p.get(info.name).unwrap(), 1.0 + i as f64);
        }
    }
}
