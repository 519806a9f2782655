//! The one table of RailVehicle's variables: the instance dispatches on it and
//! `modelDescription.xml` (and the FMU's documentation) is generated from it.
//!
//! # Value references (stable)
//!
//! | range | variables | type |
//! |---|---|---|
//! | 1–4 | inputs `eta[1]` … `eta[4]`: irregularity under wheelset j (1 = leading), m | Real |
//! | 10–12 | outputs `acc_centre`, `acc_bogie1`, `acc_bogie2`: carbody vertical acceleration, m/s² | Real |
//! | 20–23 | outputs `contact_force[1]` … `contact_force[4]`: dynamic wheel–rail force, N | Real |
//! | 30–33 | inputs `rail_z[1]` … `rail_z[4]`: rail top under wheelset j (track_model 5 only), m | Real |
//! | 40–43 | outputs `wheel_load[1]` … `wheel_load[4]`: total wheel–rail force Q_j0 + contact_force, N | Real |
//! | 50–53 | outputs `x_wheelset[1]` … `x_wheelset[4]`: position of wheelset j along the track, m | Real |
//! | 60–63 | outputs `contact_lost[1]` … `contact_lost[4]`: `wheel_load[j]` < 0 at the end of the last step | Boolean |
//! | 70–73 | inputs `eta_rate[1]` … `eta_rate[4]`: dη_j/dt for the rigid track's primary dampers (Model Exchange's contact forces; Co-Simulation's rate of η over a step), m/s | Real |
//! | 100–123 | outputs: displacement of every coordinate of any model ([`COORDS`] order), m or rad; Model Exchange: the states q | Real |
//! | 200–223 | outputs `vel.<coordinate>`: the same coordinates' velocities, m/s or rad/s; Model Exchange: der(q) | Real |
//! | 300–323 | locals `v_state.<coordinate>`: Model Exchange's states v = q̇ − M⁻¹C_u·u | Real |
//! | 400–423 | locals `der(v_state.<coordinate>)`: their derivatives | Real |
//! | 500, 510, 520, 530 | FMI 3.0 only, not in this table ([`extras`]): the inputs `der(eta)`, `der(rail_z)`, `der(eta,2)`, `der(rail_z,2)` (arrays of 4; 501–503, … reserved) | Float64 |
//! | 1000–1099 | parameters: [`crate::params::PARAMS`], value reference 1000 + table index | Real |
//! | 1100–1103 | parameters `speed`, `generator.f_min`, `generator.f_max`, `x_start` | Real |
//! | 2000–2005 | parameters `track_model`, `irregularity_source`, `bending_modes`, `equipment`, `seed`, `generator.lines` | Integer |
//! | 3000 | parameter `spectrum` | String |
//!
//! A new entry of `PARAMS` is appended there (its index, so its value reference, is new);
//! existing value references never move. The outputs in the buffer of the exact output map
//! (value references 10–223, [`N_OUT`] of them) are [`VarKind::Output`]; `wheel_load`,
//! `x_wheelset` and `contact_lost` are derived from it, the time and the static loads when
//! read, and have their own kinds.
//!
//! All parameters are `causality="parameter" variability="fixed" initial="exact"`: FMI 2.0
//! has no structural parameters, and every parameter here changes the assembled model, so none
//! can be changed after initialisation.

pub use crate::fmu::variable::{Causality, Initial, Type, Variability};
use crate::model::{Coord, TrackModel, N_INPUTS};
use crate::params::{EquipmentMount, Params, PARAMS};

/// First value reference of the inputs `eta[j]` (vr = 1 + j, j 0-based).
pub const VR_ETA: u32 = 1;
/// First value reference of the carbody accelerations.
pub const VR_ACC: u32 = 10;
/// First value reference of `contact_force[j]`.
pub const VR_CONTACT: u32 = 20;
/// First value reference of the inputs `rail_z[j]`.
pub const VR_RAIL_Z: u32 = 30;
/// First value reference of `wheel_load[j]`.
pub const VR_WHEEL_LOAD: u32 = 40;
/// First value reference of `x_wheelset[j]`.
pub const VR_X_WHEELSET: u32 = 50;
/// First value reference of the Boolean outputs `contact_lost[j]`.
pub const VR_CONTACT_LOST: u32 = 60;
/// First value reference of the inputs `eta_rate[j]`.
pub const VR_ETA_RATE: u32 = 70;
/// First value reference of the coordinate displacements.
pub const VR_DISP: u32 = 100;
/// First value reference of the coordinate velocities.
pub const VR_VEL: u32 = 200;
/// First value reference of the states `v_state.<coordinate>`.
pub const VR_V_STATE: u32 = 300;
/// First value reference of the derivatives `der(v_state.<coordinate>)`.
pub const VR_DER_V: u32 = 400;
/// Value reference of FMI 3.0's input `der(eta)` (and of its elements, 500–503; not in
/// this table: [`extras`]).
pub const VR_DER_ETA: u32 = 500;
/// Value reference of FMI 3.0's input `der(rail_z)` (510–513).
pub const VR_DER_RAIL_Z: u32 = 510;
/// Value reference of FMI 3.0's input `der(eta,2)` (520–523).
pub const VR_DER2_ETA: u32 = 520;
/// Value reference of FMI 3.0's input `der(rail_z,2)` (530–533).
pub const VR_DER2_RAIL_Z: u32 = 530;
/// First value reference of the [`PARAMS`] parameters.
pub const VR_PARAMS: u32 = 1000;
/// Value reference of `speed`.
pub const VR_SPEED: u32 = 1100;
/// Value reference of `generator.f_min`.
pub const VR_F_MIN: u32 = 1101;
/// Value reference of `generator.f_max`.
pub const VR_F_MAX: u32 = 1102;
/// Value reference of `x_start`.
pub const VR_X_START: u32 = 1103;
/// First value reference of the Integer parameters ([`IntParam`] order).
pub const VR_INT: u32 = 2000;
/// Value reference of `spectrum`.
pub const VR_SPECTRUM: u32 = 3000;

/// Every generalised coordinate of any model variant, in the order of the FMU's outputs:
/// carbody, bogies, wheelsets (vertical, then longitudinal), rails, equipment.
pub const COORDS: [Coord; 24] = [
    Coord::CarbodyBounce,
    Coord::CarbodyPitch,
    Coord::CarbodyBending(2),
    Coord::CarbodyBending(3),
    Coord::BogieBounce(0),
    Coord::BogiePitch(0),
    Coord::BogieLongitudinal(0),
    Coord::BogieBounce(1),
    Coord::BogiePitch(1),
    Coord::BogieLongitudinal(1),
    Coord::WheelsetBounce(0),
    Coord::WheelsetBounce(1),
    Coord::WheelsetBounce(2),
    Coord::WheelsetBounce(3),
    Coord::WheelsetLongitudinal(0),
    Coord::WheelsetLongitudinal(1),
    Coord::WheelsetLongitudinal(2),
    Coord::WheelsetLongitudinal(3),
    Coord::RailBounce(0),
    Coord::RailBounce(1),
    Coord::RailBounce(2),
    Coord::RailBounce(3),
    Coord::EquipmentBounce,
    Coord::EquipmentPitch,
];

/// Number of carbody acceleration outputs (centre, above bogie 1, above bogie 2).
pub const N_ACC: usize = 3;
/// Offset of the accelerations in the output buffer.
pub const OUT_ACC: usize = 0;
/// Offset of the contact forces in the output buffer.
pub const OUT_CONTACT: usize = OUT_ACC + N_ACC;
/// Offset of the displacements in the output buffer.
pub const OUT_DISP: usize = OUT_CONTACT + N_INPUTS;
/// Offset of the velocities in the output buffer.
pub const OUT_VEL: usize = OUT_DISP + COORDS.len();
/// Length of the output buffer (every output, in value-reference order).
pub const N_OUT: usize = OUT_VEL + COORDS.len();
/// Number of Model Exchange's continuous states: x = [q; v] over every coordinate of any
/// model ([`COORDS`]), q the displacement outputs, v = q̇ − M⁻¹C_u·u the `v_state` locals;
/// the coordinates a variant lacks stay 0.
pub const N_STATES: usize = 2 * COORDS.len();
/// Nominal value of the displacement states q (m or rad): millimetres and milliradians.
pub const NOMINAL_Q: f64 = 1e-3;
/// Nominal value of the states v (m/s or rad/s).
pub const NOMINAL_V: f64 = 1e-2;

/// The Integer parameters, in value-reference order (vr = [`VR_INT`] + discriminant).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntParam {
    /// 1 rigid (7 DOF), 2 elastic (15), 3 extended-rigid (18), 4 extended-elastic (22),
    /// 5 external track (11).
    TrackModel = 0,
    /// 0 = the inputs `eta[j]`, 1 = the internal generator.
    IrregularitySource = 1,
    /// 1 or 2 carbody bending modes (the extended models always use 2).
    BendingModes = 2,
    /// 0 none, 1 rigid, 2 elastic equipment mounting.
    Equipment = 3,
    /// Seed of the internal generator.
    Seed = 4,
    /// Number of cosines of the internal generator.
    GeneratorLines = 5,
}

impl IntParam {
    /// All, in value-reference order.
    pub const ALL: [IntParam; 6] = [
        IntParam::TrackModel,
        IntParam::IrregularitySource,
        IntParam::BendingModes,
        IntParam::Equipment,
        IntParam::Seed,
        IntParam::GeneratorLines,
    ];
}

/// The extra Real parameters (not in [`PARAMS`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExtraReal {
    /// Running speed V, m/s.
    Speed,
    /// Lower edge of the generator's band, Hz.
    FMin,
    /// Upper edge of the generator's band, Hz.
    FMax,
    /// Position of wheelset 1 along the track at t = 0, m.
    XStart,
}

/// What a variable is, for the instance's dispatch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarKind {
    /// Input `eta[j+1]`.
    Input(usize),
    /// Input `rail_z[j+1]`.
    RailZ(usize),
    /// Output `wheel_load[j+1]` = Q_j0 + contact force.
    WheelLoad(usize),
    /// Output `x_wheelset[j+1]`.
    XWheelset(usize),
    /// Boolean output `contact_lost[j+1]`.
    ContactLost(usize),
    /// An output: index into the output buffer (layout: [`OUT_ACC`], [`OUT_CONTACT`],
    /// [`OUT_DISP`], [`OUT_VEL`]).
    Output(usize),
    /// A [`PARAMS`] entry (index).
    RealParam(usize),
    /// `speed`, `generator.f_min`, `generator.f_max`, `x_start`.
    ExtraReal(ExtraReal),
    /// An Integer parameter.
    Int(IntParam),
    /// `spectrum`.
    Spectrum,
    /// Input `eta_rate[j+1]` (Model Exchange).
    EtaRate(usize),
    /// Local `v_state.<COORDS[k]>` (Model Exchange's state).
    VState(usize),
    /// Local `der(v_state.<COORDS[k]>)`.
    DerVState(usize),
}

/// One variable of RailVehicle.
pub type Variable = crate::fmu::variable::Variable<VarKind>;

/// Defaults of the non-`PARAMS` parameters.
pub mod defaults {
    /// Running speed V, m/s (200 km/h).
    pub const SPEED: f64 = 200.0 / 3.6;
    /// `generator.f_min`, Hz.
    pub const F_MIN: f64 = 0.2;
    /// `generator.f_max`, Hz.
    pub const F_MAX: f64 = 100.0;
    /// `generator.lines`.
    pub const LINES: i32 = 600;
    /// `seed`.
    pub const SEED: i32 = 1;
    /// `spectrum`.
    pub const SPECTRUM: &str = "ore-b176-low";
    /// `irregularity_source`.
    pub const IRREGULARITY_SOURCE: i32 = 0;
    /// `track_model` (rigid track).
    pub const TRACK_MODEL: i32 = 1;
    /// `x_start`, m.
    pub const X_START: f64 = 0.0;
}

/// The FMU's `equipment` integer of a mounting (0 none, 1 rigid, 2 elastic).
pub fn equipment_code(e: EquipmentMount) -> i32 {
    match e {
        EquipmentMount::None => 0,
        EquipmentMount::Rigid => 1,
        EquipmentMount::Elastic => 2,
    }
}

/// Inverse of [`equipment_code`].
pub fn equipment_from_code(code: i32) -> Option<EquipmentMount> {
    match code {
        0 => Some(EquipmentMount::None),
        1 => Some(EquipmentMount::Rigid),
        2 => Some(EquipmentMount::Elastic),
        _ => None,
    }
}

/// Which model variants have a coordinate, in words (for descriptions and docs).
pub fn presence(c: Coord) -> &'static str {
    match c {
        Coord::CarbodyBounce | Coord::CarbodyPitch | Coord::CarbodyBending(2) => "all models",
        Coord::BogieBounce(_) | Coord::BogiePitch(_) => "all models",
        Coord::CarbodyBending(_) => "bending_modes = 2, and track_model 3, 4 (always 2 modes)",
        Coord::BogieLongitudinal(_) | Coord::WheelsetLongitudinal(_) => {
            "track_model 3, 4 (extended models)"
        }
        Coord::WheelsetBounce(_) => {
            "track_model 2, 3, 4, 5 (wheelset on Hertz contact; on the rigid track z_w = eta)"
        }
        Coord::RailBounce(_) => "track_model 2, 4 (lumped elastic track)",
        Coord::EquipmentBounce | Coord::EquipmentPitch => "equipment = 2 (elastic mounting)",
    }
}

/// Whether a coordinate exists in a variant (the rule [`presence`] states in words).
pub fn is_present(
    c: Coord,
    track: TrackModel,
    bending_modes: u32,
    equipment: EquipmentMount,
) -> bool {
    match c {
        Coord::CarbodyBending(n) if n > 2 => bending_modes >= n - 1 || track.is_extended(),
        Coord::BogieLongitudinal(_) | Coord::WheelsetLongitudinal(_) => track.is_extended(),
        Coord::WheelsetBounce(_) => track.has_wheelsets(),
        Coord::RailBounce(_) => track.has_rails(),
        Coord::EquipmentBounce | Coord::EquipmentPitch => equipment == EquipmentMount::Elastic,
        _ => true,
    }
}

fn which(c: Coord) -> String {
    match c {
        Coord::BogieBounce(i) | Coord::BogiePitch(i) | Coord::BogieLongitudinal(i) => {
            format!(", bogie {}", i + 1)
        }
        Coord::WheelsetBounce(j) | Coord::WheelsetLongitudinal(j) | Coord::RailBounce(j) => {
            format!(", wheelset {}", j + 1)
        }
        Coord::CarbodyBending(n) => format!(" modal coordinate T_{n}"),
        _ => String::new(),
    }
}

fn velocity_unit(unit: &str) -> &'static str {
    if unit == "rad" {
        "rad/s"
    } else {
        "m/s"
    }
}

/// Builds the table, sorted by value reference. Start values are the seed 001 defaults
/// ([`Params::default`]).
pub fn variables() -> Vec<Variable> {
    let p = Params::default();
    let mut v = Vec::with_capacity(128);
    let real_out = |unit: &'static str| Type::Real {
        start: None,
        unit,
        display_unit: None,
    };
    for j in 0..N_INPUTS {
        v.push(Variable {
            vr: VR_ETA + j as u32,
            name: format!("eta[{}]", j + 1),
            kind: VarKind::Input(j),
            causality: Causality::Input,
            variability: Variability::Continuous,
            initial: None,
            ty: Type::Real {
                start: Some(0.0),
                unit: "m",
                display_unit: None,
            },
            description: format!(
                "vertical track irregularity under wheelset {} (1 = leading), positive upwards; \
                 ignored when irregularity_source = 1",
                j + 1
            ),
        });
    }
    let acc = [
        (
            "acc_centre",
            "carbody vertical acceleration at the centre, x = l_c/2",
        ),
        (
            "acc_bogie1",
            "carbody vertical acceleration above bogie 1 (leading), x = l_c/2 + a_c",
        ),
        (
            "acc_bogie2",
            "carbody vertical acceleration above bogie 2, x = l_c/2 - a_c",
        ),
    ];
    for (k, (name, desc)) in acc.iter().enumerate() {
        v.push(Variable {
            vr: VR_ACC + k as u32,
            name: (*name).into(),
            kind: VarKind::Output(OUT_ACC + k),
            causality: Causality::Output,
            variability: Variability::Continuous,
            initial: Some(Initial::Calculated),
            ty: real_out("m/s2"),
            description: format!("{desc}, positive upwards (value at the end of the last step)"),
        });
    }
    for j in 0..N_INPUTS {
        v.push(Variable {
            vr: VR_CONTACT + j as u32,
            name: format!("contact_force[{}]", j + 1),
            kind: VarKind::Output(OUT_CONTACT + j),
            causality: Causality::Output,
            variability: Variability::Continuous,
            initial: Some(Initial::Calculated),
            ty: real_out("N"),
            description: format!(
                "dynamic wheel-rail force of wheelset {}, positive = compression: \
                 k_H*(eta + z_r - z_w) on track_model 2, 3, 4; on the rigid track (1) the primary \
                 suspension force on the wheelset, -(k_zb*d + c_zb*d'), d = z_b + s*theta_b - eta \
                 (the wheelset's inertia is not included); static load excluded (value at the \
                 end of the last step)",
                j + 1
            ),
        });
    }
    for j in 0..N_INPUTS {
        v.push(Variable {
            vr: VR_RAIL_Z + j as u32,
            name: format!("rail_z[{}]", j + 1),
            kind: VarKind::RailZ(j),
            causality: Causality::Input,
            variability: Variability::Continuous,
            initial: None,
            ty: Type::Real {
                start: Some(0.0),
                unit: "m",
                display_unit: None,
            },
            description: format!(
                "vertical displacement of the rail top under wheelset {}, positive upwards, from \
                 another model (a track or bridge FMU: connect its rail displacement); used by \
                 track_model = 5 only, where the contact's far end is eta[{0}] + rail_z[{0}]; in \
                 track_model 1-4 it must stay 0 (otherwise the next @DoStep fails)",
                j + 1
            ),
        });
        v.push(Variable {
            vr: VR_WHEEL_LOAD + j as u32,
            name: format!("wheel_load[{}]", j + 1),
            kind: VarKind::WheelLoad(j),
            causality: Causality::Output,
            variability: Variability::Continuous,
            initial: Some(Initial::Calculated),
            ty: real_out("N"),
            description: format!(
                "total wheel-rail force of wheelset {}, positive = compression: the static load \
                 Q_j0 (gravity g = 9.81 m/s2, the model's own static equilibrium) plus \
                 contact_force[{0}]; what a track or bridge model is loaded with (value at the \
                 end of the last step)",
                j + 1
            ),
        });
        v.push(Variable {
            vr: VR_X_WHEELSET + j as u32,
            name: format!("x_wheelset[{}]", j + 1),
            kind: VarKind::XWheelset(j),
            causality: Causality::Output,
            variability: Variability::Continuous,
            initial: Some(Initial::Calculated),
            ty: real_out("m"),
            description: format!(
                "position of wheelset {} along the track: x_start + speed*t - (s_1 - s_{0}), s_j \
                 the wheelset positions from the carbody centre (wheelset 1 leads)",
                j + 1
            ),
        });
        v.push(Variable {
            vr: VR_CONTACT_LOST + j as u32,
            name: format!("contact_lost[{}]", j + 1),
            kind: VarKind::ContactLost(j),
            causality: Causality::Output,
            variability: Variability::Discrete,
            initial: Some(Initial::Calculated),
            ty: Type::Boolean { start: None },
            description: format!(
                "true if wheel_load[{}] < 0 at the end of the last step: the linear contact then \
                 carries a tensile force and the results are not physical; the onset is logged \
                 (logStatusWarning) and that @DoStep returns @Warning",
                j + 1
            ),
        });
    }
    for j in 0..N_INPUTS {
        v.push(Variable {
            vr: VR_ETA_RATE + j as u32,
            name: format!("eta_rate[{}]", j + 1),
            kind: VarKind::EtaRate(j),
            causality: Causality::Input,
            variability: Variability::Continuous,
            initial: None,
            ty: Type::Real {
                start: Some(0.0),
                unit: "m/s",
                display_unit: None,
            },
            description: format!(
                "rate d(eta[{0}])/dt: the rigid track's (track_model 1) primary dampers need \
                 it. Model Exchange: for the damper force in contact_force[{0}] and \
                 wheel_load[{0}] (the states do not need it: v = q' - M^-1*C_u*u). \
                 Co-Simulation: eta[{0}]'s rate over the next step, eta[{0}] + tau*eta_rate[{0}], \
                 unless @SetRealInputDerivatives gives a non-zero one (connect RailBridge's \
                 wheel_zdot[{0}] with track_layer = 2). The internal generator ignores it",
                j + 1
            ),
        });
    }
    for (k, c) in COORDS.iter().enumerate() {
        let name = c.name();
        let pres = presence(*c);
        let vu = velocity_unit(c.unit());
        v.push(Variable {
            vr: VR_V_STATE + k as u32,
            name: format!("v_state.{name}"),
            kind: VarKind::VState(k),
            causality: Causality::Local,
            variability: Variability::Continuous,
            initial: Some(Initial::Calculated),
            ty: real_out(vu),
            description: format!(
                "Model Exchange's velocity state of {name}: v = {name}' - (M^-1*C_u*u)_{name}, \
                 equal to vel.{name} except for the bogies on the rigid track, whose primary \
                 dampers act on eta (so the states need no input rate) (exists in: {pres}; \
                 reads 0 otherwise)"
            ),
        });
        v.push(Variable {
            vr: VR_DER_V + k as u32,
            name: format!("der(v_state.{name})"),
            kind: VarKind::DerVState(k),
            causality: Causality::Local,
            variability: Variability::Continuous,
            initial: Some(Initial::Calculated),
            ty: real_out(if c.unit() == "rad" { "rad/s2" } else { "m/s2" }),
            description: format!("derivative of v_state.{name} (A*x + B*u)"),
        });
        v.push(Variable {
            vr: VR_DISP + k as u32,
            name: name.clone(),
            kind: VarKind::Output(OUT_DISP + k),
            causality: Causality::Output,
            variability: Variability::Continuous,
            initial: Some(Initial::Calculated),
            ty: real_out(c.unit()),
            description: format!(
                "{}{}, from static equilibrium (exists in: {pres}; reads 0 otherwise)",
                c.motion(),
                which(*c)
            ),
        });
        v.push(Variable {
            vr: VR_VEL + k as u32,
            name: format!("vel.{name}"),
            kind: VarKind::Output(OUT_VEL + k),
            causality: Causality::Output,
            variability: Variability::Continuous,
            initial: Some(Initial::Calculated),
            ty: real_out(velocity_unit(c.unit())),
            description: format!(
                "velocity of {name}: {}{} (exists in: {pres}; reads 0 otherwise)",
                c.motion(),
                which(*c)
            ),
        });
    }
    for (i, info) in PARAMS.iter().enumerate() {
        v.push(Variable {
            vr: VR_PARAMS + i as u32,
            name: info.name.into(),
            kind: VarKind::RealParam(i),
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Exact),
            ty: Type::Real {
                start: Some(info.get(&p)),
                unit: info.unit,
                display_unit: None,
            },
            description: format!(
                "{}: {} (used by: {})",
                info.symbol, info.description, info.used_by
            ),
        });
    }
    let extra = [
        (
            VR_SPEED,
            "speed",
            ExtraReal::Speed,
            defaults::SPEED,
            "m/s",
            Some("km/h"),
            "V: running speed (constant); used by the internal irregularity generator \
             (wheelset j sees eta(V*t + s_j)); with external inputs the importer applies the delays",
        ),
        (
            VR_F_MIN,
            "generator.f_min",
            ExtraReal::FMin,
            defaults::F_MIN,
            "Hz",
            None,
            "lower edge of the internal generator's band, f = V*Omega/(2*pi)",
        ),
        (
            VR_F_MAX,
            "generator.f_max",
            ExtraReal::FMax,
            defaults::F_MAX,
            "Hz",
            None,
            "upper edge of the internal generator's band",
        ),
        (
            VR_X_START,
            "x_start",
            ExtraReal::XStart,
            defaults::X_START,
            "m",
            None,
            "position of wheelset 1 along the track at t = 0 (the x_wheelset outputs); negative \
             to start before a bridge span",
        ),
    ];
    for (vr, name, kind, start, unit, display_unit, desc) in extra {
        v.push(Variable {
            vr,
            name: name.into(),
            kind: VarKind::ExtraReal(kind),
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Exact),
            ty: Type::Real {
                start: Some(start),
                unit,
                display_unit,
            },
            description: desc.into(),
        });
    }
    for ip in IntParam::ALL {
        let (name, start, min, max, desc): (&str, i32, Option<i32>, Option<i32>, String) = match ip {
            IntParam::TrackModel => (
                "track_model",
                defaults::TRACK_MODEL,
                Some(1),
                Some(5),
                "track model: 1 rigid track (7 DOF, 001), 2 lumped elastic track (15 DOF, 001), \
                 3 extended longitudinal on rigid track (18 DOF, 000), 4 extended on elastic track \
                 (22 DOF, 002), 5 external track (11 DOF: wheelsets on the Hertz contact whose far \
                 end is eta[j] + rail_z[j], the rail given by another model); DOF without \
                 equipment and with one bending mode"
                    .into(),
            ),
            IntParam::IrregularitySource => (
                "irregularity_source",
                defaults::IRREGULARITY_SOURCE,
                Some(0),
                Some(1),
                "0: the inputs eta[j]; 1: the internal seeded generator (spectrum, seed, speed, \
                 generator.*), the inputs are then ignored"
                    .into(),
            ),
            IntParam::BendingModes => (
                "bending_modes",
                p.bending_modes as i32,
                Some(1),
                Some(2),
                "number of carbody bending modes: 1 symmetric T_2, 2 adds antisymmetric T_3 \
                 (track_model 3, 4 always use 2)"
                    .into(),
            ),
            IntParam::Equipment => (
                "equipment",
                equipment_code(p.equipment),
                Some(0),
                Some(2),
                "suspended equipment (003): 0 none, 1 rigidly fixed, 2 on elastic mounts (adds z_e, theta_e)"
                    .into(),
            ),
            IntParam::Seed => (
                "seed",
                defaults::SEED,
                None,
                None,
                "seed of the internal generator's random wavenumbers and phases".into(),
            ),
            IntParam::GeneratorLines => (
                "generator.lines",
                defaults::LINES,
                Some(1),
                Some(100_000),
                "number of cosines of the internal generator (log-spaced sub-bands)".into(),
            ),
        };
        v.push(Variable {
            vr: VR_INT + ip as u32,
            name: name.into(),
            kind: VarKind::Int(ip),
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Exact),
            ty: Type::Integer { start, min, max },
            description: desc,
        });
    }
    v.push(Variable {
        vr: VR_SPECTRUM,
        name: "spectrum".into(),
        kind: VarKind::Spectrum,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Exact),
        ty: Type::String {
            start: defaults::SPECTRUM,
        },
        description: "track irregularity spectrum of the internal generator: ore-b176-low, \
                      ore-b176-high, seed001-good, seed001-poor, fra-1 ... fra-6, \
                      seed004-class4 ... seed004-class6"
            .into(),
    });
    v.sort_by_key(|x| x.vr);
    v
}

/// Model Exchange's continuous states in `<Derivatives>` order: the displacement outputs q
/// (derivatives `vel.*`), then the locals `v_state.*` (derivatives `der(v_state.*)`).
pub fn states() -> Vec<crate::fmu::description::StateVar> {
    use crate::fmu::description::StateVar;
    let q = (0..COORDS.len()).map(|k| StateVar {
        state: VR_DISP + k as u32,
        derivative: VR_VEL + k as u32,
        nominal: NOMINAL_Q,
    });
    let v = (0..COORDS.len()).map(|k| StateVar {
        state: VR_V_STATE + k as u32,
        derivative: VR_DER_V + k as u32,
        nominal: NOMINAL_V,
    });
    q.chain(v).collect()
}

/// Binary search of the sorted table by value reference (no allocation).
pub fn find(table: &[Variable], vr: u32) -> Option<&Variable> {
    crate::fmu::variable::find(table, vr)
}

/// The `instantiationToken` of the edition with arrays and enumerations (FMI 3.0).
pub const INSTANTIATION_TOKEN: &str = "{4df21a15-0b93-45c7-9ebf-e633ba57a4a7}";

/// What RailVehicle's FMI 3.0 edition declares beyond this table
/// (`crate::fmi3::variables::View`): its instantiation token, the descriptions of the
/// arrays (`eta[1]` … `eta[4]` are the array `eta` there) and the enumeration types of the
/// coded parameters (the codes are this table's Integer values; `spectrum`'s items are
/// [`crate::ride::spectrum::SPECTRUM_NAMES`] in order, from 1).
pub fn extras() -> crate::fmu::variable::Extras {
    use crate::fmu::variable::{Enumeration, Extras, InputDerivative, Item};
    let items = |list: &[(&str, i64, &str)]| -> Vec<Item> {
        list.iter()
            .map(|&(name, value, d)| Item {
                name: name.into(),
                value,
                description: d.into(),
            })
            .collect()
    };
    Extras {
        instantiation_token: INSTANTIATION_TOKEN,
        arrays: vec![
            (
                "eta",
                "vertical track irregularity under wheelset j (j = 1 leading), positive upwards, \
                 m; ignored when irregularity_source = generator",
            ),
            (
                "contact_force",
                "dynamic wheel-rail force of wheelset j, positive = compression: k_H*(eta + z_r - \
                 z_w) on track_model elastic, extended-rigid, extended-elastic, external; on the \
                 rigid track the primary suspension force on the wheelset, -(k_zb*d + c_zb*d'), \
                 d = z_b + s*theta_b - eta; static load excluded",
            ),
            (
                "rail_z",
                "vertical displacement of the rail top under wheelset j, positive upwards, from \
                 another model (a track or bridge FMU); used by track_model = external only, \
                 where the contact's far end is eta[j] + rail_z[j]; otherwise it must stay 0",
            ),
            (
                "wheel_load",
                "total wheel-rail force of wheelset j, positive = compression: the static load \
                 Q_j0 plus contact_force[j]; what a track or bridge model is loaded with; Model \
                 Exchange's event indicators (a contact loss is a state event)",
            ),
            (
                "x_wheelset",
                "position of wheelset j along the track: x_start + speed*t - (s_1 - s_j), s_j \
                 the wheelset positions from the carbody centre (wheelset 1 leads)",
            ),
            (
                "contact_lost",
                "true where wheel_load[j] < 0 (at the end of the last step in Co-Simulation): \
                 the linear contact then carries a tensile force and the results are not \
                 physical; the onset is logged (logStatusWarning)",
            ),
            (
                "eta_rate",
                "rate d(eta[j])/dt, for the rigid track's primary dampers: in Model Exchange \
                 their force in contact_force and wheel_load; in Co-Simulation eta's rate over \
                 the next step unless der(eta) is given (connect RailBridge's wheel_zdot with \
                 track_layer = 2). The internal generator ignores it",
            ),
        ],
        enumerations: vec![
            Enumeration {
                variable: "track_model",
                type_name: "TrackModel",
                items: items(&[
                    ("rigid", 1, "rigid track, 7 DOF (seed 001)"),
                    ("elastic", 2, "lumped elastic track, 15 DOF (seed 001)"),
                    (
                        "extended-rigid",
                        3,
                        "extended model with longitudinal motions on rigid track, 18 DOF (000)",
                    ),
                    (
                        "extended-elastic",
                        4,
                        "extended model on elastic track, 22 DOF (002)",
                    ),
                    (
                        "external",
                        5,
                        "external track: wheelsets on the Hertz contact whose far end is \
                         eta[j] + rail_z[j], the rail given by another model (11 DOF)",
                    ),
                ]),
            },
            Enumeration {
                variable: "irregularity_source",
                type_name: "IrregularitySource",
                items: items(&[
                    ("inputs", 0, "the inputs eta[j]"),
                    (
                        "generator",
                        1,
                        "the internal seeded generator (spectrum, seed, speed, generator.*)",
                    ),
                ]),
            },
            Enumeration {
                variable: "equipment",
                type_name: "Equipment",
                items: items(&[
                    ("none", 0, "no suspended equipment"),
                    ("rigid", 1, "equipment rigidly fixed to the carbody (003)"),
                    (
                        "elastic",
                        2,
                        "equipment on elastic mounts, adds z_e and theta_e (003)",
                    ),
                ]),
            },
            Enumeration {
                variable: "spectrum",
                type_name: "Spectrum",
                items: crate::ride::spectrum::SPECTRUM_NAMES
                    .iter()
                    .zip(1..)
                    .map(|(name, value)| Item {
                        name: (*name).into(),
                        value,
                        description: format!("track irregularity spectrum {name}"),
                    })
                    .collect(),
            },
        ],
        input_derivatives: vec![
            InputDerivative {
                vr: VR_DER_ETA,
                input: "eta",
                order: 1,
                unit: "m/s",
            },
            InputDerivative {
                vr: VR_DER_RAIL_Z,
                input: "rail_z",
                order: 1,
                unit: "m/s",
            },
            InputDerivative {
                vr: VR_DER2_ETA,
                input: "eta",
                order: 2,
                unit: "m/s2",
            },
            InputDerivative {
                vr: VR_DER2_RAIL_Z,
                input: "rail_z",
                order: 2,
                unit: "m/s2",
            },
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Model;

    #[test]
    fn value_references_unique_and_names_unique() {
        let t = variables();
        for w in t.windows(2) {
            assert!(w[0].vr < w[1].vr, "{} / {}", w[0].name, w[1].name);
        }
        let mut names: Vec<&str> = t.iter().map(|v| v.name.as_str()).collect();
        names.sort();
        let n = names.len();
        names.dedup();
        assert_eq!(n, names.len());
        assert!(
            PARAMS.len() < 100,
            "PARAMS outgrew its value-reference block"
        );
        let outputs = t
            .iter()
            .filter(|v| matches!(v.kind, VarKind::Output(_)))
            .count();
        assert_eq!(outputs, N_OUT);
        for v in &t {
            if let VarKind::Output(i) = v.kind {
                let expected = match v.vr {
                    r if (VR_ACC..VR_ACC + 3).contains(&r) => OUT_ACC + (r - VR_ACC) as usize,
                    r if (VR_CONTACT..VR_CONTACT + 4).contains(&r) => {
                        OUT_CONTACT + (r - VR_CONTACT) as usize
                    }
                    r if (VR_DISP..VR_DISP + 24).contains(&r) => OUT_DISP + (r - VR_DISP) as usize,
                    r => OUT_VEL + (r - VR_VEL) as usize,
                };
                assert_eq!(i, expected, "{}", v.name);
            }
        }
    }

    /// The words of [`presence`] and the rule [`is_present`] agree with the assembled models.
    #[test]
    fn presence_matches_the_models() {
        let mut all = std::collections::HashSet::new();
        for track in TrackModel::ALL {
            for bm in 1..=2u32 {
                for eq in [
                    EquipmentMount::None,
                    EquipmentMount::Rigid,
                    EquipmentMount::Elastic,
                ] {
                    let p = Params {
                        bending_modes: bm,
                        equipment: eq,
                        ..Params::default()
                    };
                    if eq != EquipmentMount::None && p.m_e <= 0.0 {
                        continue;
                    }
                    let m = Model::build(&p, track).unwrap();
                    for c in &m.coords {
                        assert!(COORDS.contains(c), "{} missing from COORDS", c.name());
                        all.insert(*c);
                    }
                    for c in COORDS {
                        assert_eq!(
                            m.index(c).is_some(),
                            is_present(c, track, bm, eq),
                            "{}",
                            c.name()
                        );
                    }
                }
            }
        }
        assert_eq!(
            all.len(),
            COORDS.len(),
            "every coordinate of COORDS exists in some model"
        );
    }
}
