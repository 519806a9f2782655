//! The one table of RailTrack's variables: the instance dispatches on it and
//! `modelDescription.xml` (and the FMU's documentation) is generated from it.
//!
//! # Value references (stable)
//!
//! The moving-load family is RailBridge's ([`crate::fmu::moving_loads`]), with the same value
//! references, so a master couples a vehicle to either the same way.
//!
//! | range | variables | type |
//! |---|---|---|
//! | 400–463 | inputs `force[1]` … `force[64]`: downward load of axle j on the rail, N | Real |
//! | 500–563 | inputs `x_load[1]` … `x_load[64]`: position of load j from the track's left end, m | Real |
//! | 600–663 | outputs `rail_z[1]` … `rail_z[64]`: rail displacement under load j, m, upward | Real |
//! | 1000–1008 | parameters `length`, `h_max`, `transition_x`, `transition_length`, `transition_factor`, `soft_spot_x`, `soft_spot_length`, `soft_spot_factor`, `hanging_sleeper_x` | Real |
//! | 2000 | parameter `track`: 1 UIC60 on concrete monoblock sleepers (Zhai et al. 2004), 2 TTB-2D's track | Integer |
//! | 2001 | parameter `n_loads` (1 … 64, default 4) | Integer |
//! | 2002 | parameter `elements_per_bay` (1 … 64, default 4) | Integer |
//! | 3000, 3100, 3200, 3300 | FMI 3.0 only ([`extras`]): `der(force)`, `der(x_load)`, `der(force,2)`, `der(x_load,2)` | Float64 |
//!
//! All parameters are `causality="parameter" variability="fixed" initial="exact"`.

pub use crate::fmu::moving_loads::{
    DEFAULT_N_LOADS, MAX_LOADS, VR_DER2_FORCE, VR_DER2_X_LOAD, VR_DER_FORCE, VR_DER_X_LOAD,
    VR_FORCE, VR_N_LOADS, VR_RAIL_Z, VR_X_LOAD,
};
pub use crate::fmu::variable::{Causality, Initial, Type, Variability};

/// First value reference of the Real parameters ([`RealParam`] order).
pub const VR_PARAMS: u32 = 1000;
/// Value reference of `track` (the preset).
pub const VR_TRACK: u32 = 2000;
/// Value reference of `elements_per_bay`.
pub const VR_ELEMENTS_PER_BAY: u32 = 2002;
/// `track` = 1: UIC60 on concrete monoblock sleepers at 0.6 m, both rails as one Timoshenko
/// beam ([`crate::track::TrackParams::uic60_zhai`]).
pub const TRACK_UIC60: i32 = 1;
/// `track` = 2: TTB-2D's track ([`crate::track::TrackParams::ttb2d_zhai`]).
pub const TRACK_TTB2D: i32 = 2;
/// Default of `elements_per_bay`: a passage's figures change by less than 0.1 % from 4 to
/// 12 (docs/track.md).
pub const DEFAULT_ELEMENTS_PER_BAY: i32 = 4;

/// The Real parameters, in value-reference order (vr = [`VR_PARAMS`] + discriminant).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RealParam {
    /// `length`: track length, m (whole sleeper bays).
    Length = 0,
    /// `h_max`: the largest internal Newmark step, s.
    HMax = 1,
    /// `transition_x`: where a stiffness transition starts, m.
    TransitionX = 2,
    /// `transition_length`: its length, m.
    TransitionLength = 3,
    /// `transition_factor`: the factor on k_b, k_f beyond it (1: no transition).
    TransitionFactor = 4,
    /// `soft_spot_x`: where a soft spot starts, m.
    SoftSpotX = 5,
    /// `soft_spot_length`: its length, m.
    SoftSpotLength = 6,
    /// `soft_spot_factor`: the factor on k_f within it (1: no soft spot).
    SoftSpotFactor = 7,
    /// `hanging_sleeper_x`: position of a hanging sleeper, m (negative: none).
    HangingSleeperX = 8,
}

impl RealParam {
    /// All, in value-reference order.
    pub const ALL: [RealParam; 9] = [
        RealParam::Length,
        RealParam::HMax,
        RealParam::TransitionX,
        RealParam::TransitionLength,
        RealParam::TransitionFactor,
        RealParam::SoftSpotX,
        RealParam::SoftSpotLength,
        RealParam::SoftSpotFactor,
        RealParam::HangingSleeperX,
    ];

    /// The variable name.
    pub fn name(self) -> &'static str {
        match self {
            RealParam::Length => "length",
            RealParam::HMax => "h_max",
            RealParam::TransitionX => "transition_x",
            RealParam::TransitionLength => "transition_length",
            RealParam::TransitionFactor => "transition_factor",
            RealParam::SoftSpotX => "soft_spot_x",
            RealParam::SoftSpotLength => "soft_spot_length",
            RealParam::SoftSpotFactor => "soft_spot_factor",
            RealParam::HangingSleeperX => "hanging_sleeper_x",
        }
    }

    /// The default value.
    pub fn default_value(self) -> f64 {
        match self {
            RealParam::Length => 100.0,
            RealParam::HMax => 5e-5,
            RealParam::TransitionX | RealParam::SoftSpotX => 0.0,
            RealParam::TransitionLength | RealParam::SoftSpotLength => 0.0,
            RealParam::TransitionFactor | RealParam::SoftSpotFactor => 1.0,
            RealParam::HangingSleeperX => -1.0,
        }
    }

    /// Unit and description.
    fn doc(self) -> (&'static str, &'static str) {
        match self {
            RealParam::Length => (
                "m",
                "track length, rounded to whole sleeper bays; the rail is pinned at both ends \
                 (keep the loads 20 m or more from them: their reflections are then below \
                 1e-3 of the deflection, docs/track.md)",
            ),
            RealParam::HMax => (
                "s",
                "largest internal step: a communication step h is taken in ceil(h/h_max) equal \
                 Newmark (average-acceleration) steps",
            ),
            RealParam::TransitionX => ("m", "start of a stiffness transition from the left end"),
            RealParam::TransitionLength => (
                "m",
                "length over which the transition's factor goes linearly from 1 to \
                 transition_factor",
            ),
            RealParam::TransitionFactor => (
                "1",
                "factor on the ballast and subgrade stiffnesses at and beyond \
                 transition_x + transition_length (1: no transition)",
            ),
            RealParam::SoftSpotX => ("m", "start of a soft spot from the left end"),
            RealParam::SoftSpotLength => ("m", "length of the soft spot"),
            RealParam::SoftSpotFactor => (
                "1",
                "factor on the subgrade stiffness of the sleepers in the soft spot (1: none)",
            ),
            RealParam::HangingSleeperX => (
                "m",
                "position of a hanging (voided) sleeper: the sleeper nearest it has no ballast \
                 contact; negative: none",
            ),
        }
    }
}

/// What a variable is, for the instance's dispatch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarKind {
    /// Input `force[j+1]`.
    Force(usize),
    /// Input `x_load[j+1]`.
    XLoad(usize),
    /// Output `rail_z[j+1]`.
    RailZ(usize),
    /// A Real parameter.
    Real(RealParam),
    /// `track`.
    Track,
    /// `n_loads`.
    NLoads,
    /// `elements_per_bay`.
    ElementsPerBay,
}

/// One variable of RailTrack.
pub type Variable = crate::fmu::variable::Variable<VarKind>;

/// Builds the table, sorted by value reference.
pub fn variables() -> Vec<Variable> {
    let mut v = Vec::with_capacity(3 * MAX_LOADS + 12);
    let real =
        |vr: u32, name: String, kind, causality, initial, start, unit, desc: String| Variable {
            vr,
            name,
            kind,
            causality,
            variability: if causality == Causality::Parameter {
                Variability::Fixed
            } else {
                Variability::Continuous
            },
            initial,
            ty: Type::Real {
                start,
                unit,
                display_unit: None,
            },
            description: desc,
        };
    for j in 0..MAX_LOADS {
        let k = j + 1;
        let note = if k > DEFAULT_N_LOADS {
            format!(" (only if n_loads >= {k})")
        } else {
            String::new()
        };
        v.push(real(
            VR_FORCE + j as u32,
            format!("force[{k}]"),
            VarKind::Force(j),
            Causality::Input,
            None,
            Some(0.0),
            "N",
            format!(
                "downward load of axle {k} on the rail, positive in compression (connect the \
                 vehicle's wheel_load[{k}]){note}"
            ),
        ));
        v.push(real(
            VR_X_LOAD + j as u32,
            format!("x_load[{k}]"),
            VarKind::XLoad(j),
            Causality::Input,
            None,
            Some(0.0),
            "m",
            format!(
                "position of load {k} from the track's left end (connect the vehicle's \
                 x_wheelset[{k}]); off the track (< 0 or > length) it acts on nothing{note}"
            ),
        ));
        v.push(real(
            VR_RAIL_Z + j as u32,
            format!("rail_z[{k}]"),
            VarKind::RailZ(j),
            Causality::Output,
            Some(Initial::Calculated),
            None,
            "m",
            format!(
                "rail displacement under load {k}, positive upwards, 0 off the track and if \
                 {k} > n_loads (connect to the vehicle's rail_z[{k}]); at the end of the last \
                 step, at the position x_load[{k}] reached then"
            ),
        ));
    }
    for rp in RealParam::ALL {
        let (unit, desc) = rp.doc();
        v.push(real(
            VR_PARAMS + rp as u32,
            rp.name().into(),
            VarKind::Real(rp),
            Causality::Parameter,
            Some(Initial::Exact),
            Some(rp.default_value()),
            unit,
            desc.into(),
        ));
    }
    v.push(Variable::integer_parameter(
        VR_TRACK,
        "track",
        VarKind::Track,
        TRACK_UIC60,
        (TRACK_UIC60, TRACK_TTB2D),
        "the track: 1 = UIC60 on concrete monoblock sleepers at 0.6 m (both rails as one \
         Timoshenko beam; pads, sleepers, shear-coupled ballast and subgrade of Zhai et al. \
         2004), 2 = TTB-2D's track (Euler-Bernoulli rails, no ballast shear)",
    ));
    v.push(Variable::integer_parameter(
        VR_N_LOADS,
        "n_loads",
        VarKind::NLoads,
        DEFAULT_N_LOADS as i32,
        (1, MAX_LOADS as i32),
        "number of active moving loads: force[j], x_load[j] and rail_z[j] for j = 1 ... \
         n_loads (4 per coach; loads above n_loads act on nothing and their rail_z reads 0)",
    ));
    v.push(Variable::integer_parameter(
        VR_ELEMENTS_PER_BAY,
        "elements_per_bay",
        VarKind::ElementsPerBay,
        DEFAULT_ELEMENTS_PER_BAY,
        (1, 64),
        "rail finite elements per sleeper bay",
    ));
    v.sort_by_key(|x| x.vr);
    v
}

/// `<ModelStructure>`: no continuous states; at a communication point `rail_z[j]` depends on
/// `x_load[j]` (it is w at that position: feedthrough), and initially on every load (the
/// static deflection under all of them).
pub fn structure() -> crate::fmu::description::Structure {
    use crate::fmu::description::{DepKind, Structure};
    let mut st = Structure::default();
    let every_load: Vec<u32> = (0..MAX_LOADS as u32)
        .flat_map(|j| [VR_FORCE + j, VR_X_LOAD + j])
        .collect();
    for j in 0..MAX_LOADS as u32 {
        st.deps
            .insert(VR_RAIL_Z + j, vec![(VR_X_LOAD + j, DepKind::Dependent)]);
        st.init_inputs.insert(VR_RAIL_Z + j, every_load.clone());
    }
    st
}

/// The `instantiationToken` of the FMI 3.0 edition.
pub const INSTANTIATION_TOKEN: &str = "{0b7c4e0e-5d3a-4f0f-9c54-2b8f1f7a3e61}";

/// What RailTrack's FMI 3.0 edition declares beyond this table: its instantiation token,
/// the descriptions of the arrays and the input derivatives.
pub fn extras() -> crate::fmu::variable::Extras {
    crate::fmu::variable::Extras {
        instantiation_token: INSTANTIATION_TOKEN,
        arrays: vec![
            (
                "force",
                "downward load of axle j on the rail, positive in compression (connect the \
                 vehicle's wheel_load; coach c's wheelset j is load 4(c-1)+j); acts only on \
                 the track and for j <= n_loads",
            ),
            (
                "x_load",
                "position of load j from the track's left end (connect the vehicle's \
                 x_wheelset)",
            ),
            (
                "rail_z",
                "rail displacement under load j, positive upwards, 0 off the track and for j > \
                 n_loads (connect to the vehicle's rail_z); the value at the end of the last \
                 step",
            ),
        ],
        enumerations: Vec::new(),
        input_derivatives: crate::fmu::moving_loads::input_derivatives(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_references_unique_and_units_defined() {
        let t = variables();
        for w in t.windows(2) {
            assert!(w[0].vr < w[1].vr, "{} / {}", w[0].name, w[1].name);
        }
        crate::fmu::description::check_units(super::super::UNITS, &t).unwrap();
    }
}
