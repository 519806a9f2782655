//! The one table of RailBridge's variables: the instance dispatches on it and
//! `modelDescription.xml` (and the FMU's documentation) is generated from it.
//!
//! # Value references (stable)
//!
//! Users script against the names; the value references below stay as they are. Each indexed
//! family is one block of consecutive value references, so that FMI 3.0 sees it as one array.
//!
//! | range | variables | type |
//! |---|---|---|
//! | 30, 31 | outputs `z_midspan` (m), `acc_midspan` (m/s², all modes) | Real |
//! | 32 | output `acc_midspan_en` (m/s², the modes up to max(30 Hz, 1.5 f₁, f₃): EN 1991-2 6.4.6.5) | Real |
//! | 33, 34 | outputs `theta_left`, `theta_right`: end rotations ∂z/∂x at x = 0 and x = L, rad | Real |
//! | 100–199 | locals `q[n]`: modal coordinate of mode n (Model Exchange's states), m | Real |
//! | 200–299 | locals `qdot[n]`: its rate (state, and the derivative of `q[n]`), m/s | Real |
//! | 300–399 | locals `der(qdot[n])`: modal acceleration, m/s² | Real |
//! | 400–463 | inputs `force[1]` … `force[64]`: downward load of axle j, N (connect `wheel_load[j]` of coach c to `force[4(c−1)+j]`) | Real |
//! | 500–563 | inputs `x_load[1]` … `x_load[64]`: position of load j from the left support, m (connect `x_wheelset[j]`) | Real |
//! | 600–663 | outputs `rail_z[1]` … `rail_z[64]`: deck (`track_layer` = 0) or rail (1, 2) displacement under load j, m (connect to the vehicle's `rail_z[j]` with `track_layer` 0, 1) | Real |
//! | 700–763 | inputs `eta[1]` … `eta[64]`: the rail's irregularity under wheelset j (`track_layer` = 2), m | Real |
//! | 800–863 | outputs `wheel_z[1]` … `wheel_z[64]`: displacement of wheelset j (`track_layer` = 2; connect to the rigid-track vehicle's `eta[j]`), m | Real |
//! | 900–963 | outputs `wheel_zdot[1]` … `wheel_zdot[64]`: its rate (connect to the vehicle's `eta_rate[j]`), m/s | Real |
//! | 1100–1163 | outputs `wheel_load[1]` … `wheel_load[64]`: wheel–rail contact force of wheelset j (`track_layer` = 2), N | Real |
//! | 1000–1003 | parameters `L`, `EI`, `mu`, `zeta` | Real |
//! | 1004–1007 | track layer parameters `approach` (m), `h_max` (s), `wheelset_mass` (kg), `contact_stiffness` (N/m) | Real |
//! | 2000 | parameter `n_modes` | Integer |
//! | 2001 | parameter `n_loads`: the number of active loads, 1 … 64 (default 4) | Integer |
//! | 2002–2004 | parameters `track_layer` (0 the bare deck, 1 the ballasted track on it and on both approaches, 2 that track carrying the wheelsets), `track` (RailTrack's presets), `elements_per_bay` | Integer |
//! | 3000, 3100, 3200, 3300 | FMI 3.0 only, not in this table ([`extras`]): the inputs `der(force)`, `der(x_load)`, `der(force,2)`, `der(x_load,2)` (arrays of 64; their elements' value references reserved) | Float64 |
//!
//! Until issue 15's trains the loads were `force[1..4]` = 1–4, `x_load[1..4]` = 11–14,
//! `rail_z[1..4]` = 21–24; those value references are no longer used. Names are unchanged.
//!
//! Only loads 1 … `n_loads` act on the span: the inputs `force[j]`, `x_load[j]` of
//! j > `n_loads` can be set and read back but act on nothing, and `rail_z[j]` reads 0 for
//! them (as for a load off the span). With the default `n_loads = 4` the FMU computes exactly
//! what the four-load FMU did.
//!
//! All parameters are `causality="parameter" variability="fixed" initial="exact"` (FMI 2.0
//! has no structural parameters; `n_modes` sizes the state and `n_loads` the active loads, so
//! they are structural in spirit).

use crate::bridge::{BridgeParams, MAX_LOADS, MAX_MODES};
pub use crate::fmu::variable::{Causality, Initial, Type, Variability};

pub use crate::fmu::moving_loads::{
    DEFAULT_N_LOADS, VR_DER2_FORCE, VR_DER2_X_LOAD, VR_DER_FORCE, VR_DER_X_LOAD, VR_FORCE,
    VR_N_LOADS, VR_RAIL_Z, VR_X_LOAD,
};
/// Value reference of `z_midspan`.
pub const VR_Z_MIDSPAN: u32 = 30;
/// Value reference of `acc_midspan`.
pub const VR_ACC_MIDSPAN: u32 = 31;
/// Value reference of `acc_midspan_en` (EN 1991-2 6.4.6.5 deck acceleration).
pub const VR_ACC_MIDSPAN_EN: u32 = 32;
/// Value reference of `theta_left` (end rotation at x = 0).
pub const VR_THETA_LEFT: u32 = 33;
/// Value reference of `theta_right` (end rotation at x = L).
pub const VR_THETA_RIGHT: u32 = 34;
/// First value reference of the modal coordinates `q[n]`.
pub const VR_Q: u32 = 100;
/// First value reference of the modal rates `qdot[n]`.
pub const VR_QDOT: u32 = 200;
/// First value reference of the modal accelerations `der(qdot[n])`.
pub const VR_DER_QDOT: u32 = 300;
/// Number of Model Exchange's continuous states: q and q̇ of [`MAX_MODES`] modes (the modes
/// above `n_modes` stay 0).
pub const N_STATES: usize = 2 * MAX_MODES;
/// Nominal value of the modal coordinates, m.
pub const NOMINAL_Q: f64 = 1e-3;
/// Nominal value of the modal rates, m/s.
pub const NOMINAL_QDOT: f64 = 1e-2;
/// First value reference of the Real parameters ([`RealParam`] order).
pub const VR_PARAMS: u32 = 1000;
/// Value reference of `n_modes`.
pub const VR_N_MODES: u32 = 2000;
/// First value reference of the track layer's Real parameters ([`LayerReal`] order).
pub const VR_LAYER_PARAMS: u32 = 1004;
/// Value reference of `track_layer`.
pub const VR_TRACK_LAYER: u32 = 2002;
/// Value reference of `track` (the track layer's preset, RailTrack's `track`).
pub const VR_TRACK: u32 = 2003;
/// Value reference of `elements_per_bay`.
pub const VR_ELEMENTS_PER_BAY: u32 = 2004;
/// `track_layer` = 0: the loads act on the deck itself (`rail_z` is the deck's displacement).
pub const LAYER_OFF: i32 = 0;
/// `track_layer` = 1: the ballasted track on the deck and on both approaches
/// ([`crate::bridge::track_on_span`]); Co-Simulation only.
pub const LAYER_ON: i32 = 1;
/// `track_layer` = 2: the ballasted track carrying the wheelsets ([`crate::track::wheelsets`]):
/// `force[j]` pushes wheelset j, which rides on the rail through the linear Hertz contact;
/// Co-Simulation only.
pub const LAYER_WHEELS: i32 = 2;
/// First value reference of the inputs `eta[j]` (the rail's irregularity under wheelset j).
pub const VR_ETA: u32 = 700;
/// First value reference of the outputs `wheel_z[j]`.
pub const VR_WHEEL_Z: u32 = 800;
/// First value reference of the outputs `wheel_zdot[j]`.
pub const VR_WHEEL_ZDOT: u32 = 900;
/// First value reference of the outputs `wheel_load[j]`.
pub const VR_WHEEL_LOAD: u32 = 1100;
/// Default of `track_layer`.
pub const DEFAULT_TRACK_LAYER: i32 = LAYER_OFF;

/// Offset of `rail_z[j]` in the output buffer ([`MAX_LOADS`] of them).
pub const OUT_RAIL_Z: usize = 0;
/// Offset of `z_midspan` in the output buffer.
pub const OUT_Z_MIDSPAN: usize = MAX_LOADS;
/// Offset of `acc_midspan` in the output buffer.
pub const OUT_ACC_MIDSPAN: usize = MAX_LOADS + 1;
/// Offset of `acc_midspan_en` in the output buffer.
pub const OUT_ACC_MIDSPAN_EN: usize = MAX_LOADS + 2;
/// Offset of `theta_left` in the output buffer (`theta_right` follows).
pub const OUT_THETA: usize = MAX_LOADS + 3;
/// Offset of `wheel_z[j]` in the output buffer ([`MAX_LOADS`] of them).
pub const OUT_WHEEL_Z: usize = MAX_LOADS + 5;
/// Offset of `wheel_zdot[j]` in the output buffer.
pub const OUT_WHEEL_ZDOT: usize = 2 * MAX_LOADS + 5;
/// Offset of `wheel_load[j]` in the output buffer.
pub const OUT_WHEEL_LOAD: usize = 3 * MAX_LOADS + 5;
/// Length of the output buffer.
pub const N_OUT: usize = 4 * MAX_LOADS + 5;

/// The Real parameters, in value-reference order (vr = [`VR_PARAMS`] + discriminant).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RealParam {
    /// `L`: span, m.
    L = 0,
    /// `EI`: bending stiffness, N·m².
    Ei = 1,
    /// `mu`: mass per unit length, kg/m.
    Mu = 2,
    /// `zeta`: modal damping ratio.
    Zeta = 3,
}

impl RealParam {
    /// All, in value-reference order.
    pub const ALL: [RealParam; 4] = [RealParam::L, RealParam::Ei, RealParam::Mu, RealParam::Zeta];

    /// The variable name.
    pub fn name(self) -> &'static str {
        match self {
            RealParam::L => "L",
            RealParam::Ei => "EI",
            RealParam::Mu => "mu",
            RealParam::Zeta => "zeta",
        }
    }

    /// The value in `p`.
    pub fn get(self, p: &BridgeParams) -> f64 {
        match self {
            RealParam::L => p.l,
            RealParam::Ei => p.ei,
            RealParam::Mu => p.mu,
            RealParam::Zeta => p.zeta,
        }
    }

    /// Sets the value in `p`.
    pub fn set(self, p: &mut BridgeParams, v: f64) {
        match self {
            RealParam::L => p.l = v,
            RealParam::Ei => p.ei = v,
            RealParam::Mu => p.mu = v,
            RealParam::Zeta => p.zeta = v,
        }
    }
}

/// The track layer's Real parameters, in value-reference order
/// (vr = [`VR_LAYER_PARAMS`] + discriminant).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LayerReal {
    /// `approach`: track modelled beyond each abutment, m.
    Approach = 0,
    /// `h_max`: the largest internal Newmark step of the track layer, s.
    HMax = 1,
    /// `wheelset_mass`: m_w of each wheelset (`track_layer` = 2), kg.
    WheelsetMass = 2,
    /// `contact_stiffness`: the linear Hertz contact k_H of each wheelset (`track_layer` = 2),
    /// N/m.
    ContactStiffness = 3,
}

impl LayerReal {
    /// All, in value-reference order.
    pub const ALL: [LayerReal; 4] = [
        LayerReal::Approach,
        LayerReal::HMax,
        LayerReal::WheelsetMass,
        LayerReal::ContactStiffness,
    ];

    /// The variable name.
    pub fn name(self) -> &'static str {
        match self {
            LayerReal::Approach => "approach",
            LayerReal::HMax => "h_max",
            LayerReal::WheelsetMass => "wheelset_mass",
            LayerReal::ContactStiffness => "contact_stiffness",
        }
    }

    /// The start value.
    pub fn default_value(self) -> f64 {
        match self {
            LayerReal::Approach => 30.0,
            LayerReal::HMax => 5e-5,
            LayerReal::WheelsetMass => crate::params::Params::default().m_w,
            LayerReal::ContactStiffness => crate::params::Params::default().k_H,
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
    /// Input `eta[j+1]`.
    Eta(usize),
    /// An output: index into the output buffer ([`OUT_RAIL_Z`], [`OUT_Z_MIDSPAN`],
    /// [`OUT_ACC_MIDSPAN`], [`OUT_ACC_MIDSPAN_EN`], [`OUT_THETA`]).
    Output(usize),
    /// A Real parameter.
    Real(RealParam),
    /// `n_modes`.
    NModes,
    /// `n_loads`.
    NLoads,
    /// A Real parameter of the track layer.
    LayerReal(LayerReal),
    /// `track_layer`.
    TrackLayer,
    /// `track`.
    Track,
    /// `elements_per_bay`.
    ElementsPerBay,
    /// Local `q[m+1]`.
    ModalQ(usize),
    /// Local `qdot[m+1]`.
    ModalQdot(usize),
    /// Local `der(qdot[m+1])`.
    ModalAcc(usize),
}

/// One variable of RailBridge.
pub type Variable = crate::fmu::variable::Variable<VarKind>;

/// A continuous Real the model computes (`initial="calculated"`, no start value).
fn computed(
    vr: u32,
    name: String,
    kind: VarKind,
    causality: Causality,
    unit: &'static str,
    description: String,
) -> Variable {
    Variable {
        vr,
        name,
        kind,
        causality,
        variability: Variability::Continuous,
        initial: Some(Initial::Calculated),
        ty: Type::Real {
            start: None,
            unit,
            display_unit: None,
        },
        description,
    }
}

/// Model Exchange's continuous states in `<Derivatives>` order: `q[n]` (derivatives
/// `qdot[n]`), then `qdot[n]` (derivatives `der(qdot[n])`).
pub fn states() -> Vec<crate::fmu::description::StateVar> {
    use crate::fmu::description::StateVar;
    let q = (0..MAX_MODES).map(|m| StateVar {
        state: VR_Q + m as u32,
        derivative: VR_QDOT + m as u32,
        nominal: NOMINAL_Q,
    });
    let qd = (0..MAX_MODES).map(|m| StateVar {
        state: VR_QDOT + m as u32,
        derivative: VR_DER_QDOT + m as u32,
        nominal: NOMINAL_QDOT,
    });
    q.chain(qd).collect()
}

/// Builds the table, sorted by value reference. Start values are [`BridgeParams::default`].
pub fn variables() -> Vec<Variable> {
    let p = BridgeParams::default();
    let mut v = Vec::with_capacity(7 * MAX_LOADS + 3 * MAX_MODES + 14);
    let input = |vr: u32, name: String, kind: VarKind, unit: &'static str, desc: String| Variable {
        vr,
        name,
        kind,
        causality: Causality::Input,
        variability: Variability::Continuous,
        initial: None,
        ty: Type::Real {
            start: Some(0.0),
            unit,
            display_unit: None,
        },
        description: desc,
    };
    let output = |vr: u32, name: String, i: usize, unit: &'static str, desc: String| {
        computed(vr, name, VarKind::Output(i), Causality::Output, unit, desc)
    };
    let inactive = |k: usize| {
        if k > DEFAULT_N_LOADS {
            format!(" (only if n_loads >= {k}: loads above n_loads act on nothing)")
        } else {
            String::new()
        }
    };
    for j in 0..MAX_LOADS {
        let k = j + 1;
        let note = inactive(k);
        v.push(input(
            VR_FORCE + j as u32,
            format!("force[{k}]"),
            VarKind::Force(j),
            "N",
            format!(
                "downward load of axle {k} on the span, positive in compression (connect the \
                 vehicle's wheel_load[{k}]); acts only while 0 <= x_load[{k}] <= L (track_layer = \
                 0) or on the modelled track (1){note}"
            ),
        ));
        v.push(input(
            VR_X_LOAD + j as u32,
            format!("x_load[{k}]"),
            VarKind::XLoad(j),
            "m",
            format!(
                "position of load {k} from the left support (connect the vehicle's \
                 x_wheelset[{k}]); off the span (< 0 or > L) the load acts on nothing, with \
                 track_layer = 1 only off the modelled track{note}"
            ),
        ));
        v.push(output(
            VR_RAIL_Z + j as u32,
            format!("rail_z[{k}]"),
            OUT_RAIL_Z + j,
            "m",
            format!(
                "displacement under load {k}, positive upwards: of the deck, 0 off the span \
                 (track_layer = 0), or of the rail, 0 off the modelled track (1) (connect \
                 to the vehicle's rail_z[{k}] with track_layer 0 or 1); value at the end of \
                 the last step, at the position x_load[{k}] reached then; 0 if {k} > n_loads"
            ),
        ));
        v.push(input(
            VR_ETA + j as u32,
            format!("eta[{k}]"),
            VarKind::Eta(j),
            "m",
            format!(
                "track_layer = 2: the rail's vertical irregularity under wheelset {k}, positive \
                 upwards (the contact acts on eta[{k}] + rail - wheel_z[{k}]); held over a step; \
                 unused otherwise{note}"
            ),
        ));
        v.push(output(
            VR_WHEEL_Z + j as u32,
            format!("wheel_z[{k}]"),
            OUT_WHEEL_Z + j,
            "m",
            format!(
                "track_layer = 2: displacement of wheelset {k}, positive upwards, from its \
                 place on the undeformed track (connect to the eta[{k}] of a vehicle on the \
                 rigid track, track_model = 1); value at the end of the last step; 0 otherwise"
            ),
        ));
        v.push(output(
            VR_WHEEL_ZDOT + j as u32,
            format!("wheel_zdot[{k}]"),
            OUT_WHEEL_ZDOT + j,
            "m/s",
            format!(
                "track_layer = 2: rate of wheel_z[{k}] (connect to the vehicle's \
                 eta_rate[{k}]: its primary dampers need it); 0 otherwise"
            ),
        ));
        v.push(output(
            VR_WHEEL_LOAD + j as u32,
            format!("wheel_load[{k}]"),
            OUT_WHEEL_LOAD + j,
            "N",
            format!(
                "track_layer = 2: wheel-rail contact force of wheelset {k}, positive in \
                 compression: force[{k}] at the start plus k_H*(eta + rail - wheel_z) (the \
                 linear contact: negative means the wheel has lifted); value at the end of \
                 the last step; 0 otherwise"
            ),
        ));
    }
    v.push(output(
        VR_Z_MIDSPAN,
        "z_midspan".into(),
        OUT_Z_MIDSPAN,
        "m",
        "deck displacement at x = L/2, positive upwards (value at the end of the last step)".into(),
    ));
    v.push(output(
        VR_ACC_MIDSPAN,
        "acc_midspan".into(),
        OUT_ACC_MIDSPAN,
        "m/s2",
        "deck vertical acceleration at x = L/2, positive upwards, every mode of n_modes (value \
         at the end of the last step, with the modal force reached then)"
            .into(),
    ));
    v.push(output(
        VR_ACC_MIDSPAN_EN,
        "acc_midspan_en".into(),
        OUT_ACC_MIDSPAN_EN,
        "m/s2",
        "deck vertical acceleration at x = L/2 as EN 1991-2 6.4.6.5 checks it: the modes with \
         f_n <= max(30 Hz, 1.5 f_1, f_3) only (of the n_modes retained), positive upwards, \
         computed like acc_midspan"
            .into(),
    ));
    for (k, name, side) in [(0, "theta_left", "x = 0"), (1, "theta_right", "x = L")] {
        v.push(output(
            VR_THETA_LEFT + k,
            name.into(),
            OUT_THETA + k as usize,
            "rad",
            format!(
                "end rotation of the deck at the support {side}: the slope dz/dx there (z \
                 upwards, so a sagging span has theta_left < 0 < theta_right); value at the \
                 end of the last step"
            ),
        ));
    }
    for rp in RealParam::ALL {
        let (unit, desc) = match rp {
            RealParam::L => ("m", "span between the supports (simply supported)"),
            RealParam::Ei => ("N.m2", "bending stiffness of the deck"),
            RealParam::Mu => ("kg/m", "mass per unit length of the deck"),
            RealParam::Zeta => ("1", "modal damping ratio of every mode, 0 <= zeta < 1"),
        };
        v.push(Variable {
            vr: VR_PARAMS + rp as u32,
            name: rp.name().into(),
            kind: VarKind::Real(rp),
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Exact),
            ty: Type::Real {
                start: Some(rp.get(&p)),
                unit,
                display_unit: None,
            },
            description: desc.into(),
        });
    }
    v.push(Variable {
        vr: VR_N_MODES,
        name: "n_modes".into(),
        kind: VarKind::NModes,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Exact),
        ty: Type::Integer {
            start: p.n_modes as i32,
            min: Some(1),
            max: Some(MAX_MODES as i32),
        },
        description: "number of modes sin(n*pi*x/L), n = 1 ... n_modes (a structural parameter: \
                      it sizes the state)"
            .into(),
    });
    v.push(Variable {
        vr: VR_N_LOADS,
        name: "n_loads".into(),
        kind: VarKind::NLoads,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Exact),
        ty: Type::Integer {
            start: DEFAULT_N_LOADS as i32,
            min: Some(1),
            max: Some(MAX_LOADS as i32),
        },
        description: "number of active moving loads: force[j], x_load[j] and rail_z[j] for j = 1 \
                      ... n_loads (4 per coach: a train of N coaches needs 4N; loads above \
                      n_loads act on nothing and their rail_z reads 0)"
            .into(),
    });
    for lr in LayerReal::ALL {
        let (unit, desc) = match lr {
            LayerReal::Approach => (
                "m",
                "track_layer = 1, 2: the track modelled beyond each abutment (rounded up to whole \
                 sleeper bays, a sleeper at midspan); a load beyond it acts on nothing and its \
                 rail_z reads 0 (keep the loads 20 m or more inside the track's ends: their \
                 reflections are then below 1e-3 of the deflection)",
            ),
            LayerReal::HMax => (
                "s",
                "track_layer = 1, 2: the largest internal step; each communication step is \
                 taken in ceil(h/h_max) equal Newmark steps (with the wheelsets set 1e-5: the \
                 wheel loads are then within 1 % of their dynamic peak, at 5e-5 within 3 %)",
            ),
            LayerReal::WheelsetMass => (
                "kg",
                "track_layer = 2: mass of each wheelset (the vehicle's m_w)",
            ),
            LayerReal::ContactStiffness => (
                "N/m",
                "track_layer = 2: linear Hertz contact stiffness of each wheelset, two wheels \
                 (the vehicle's k_H)",
            ),
        };
        v.push(Variable {
            vr: VR_LAYER_PARAMS + lr as u32,
            name: lr.name().into(),
            kind: VarKind::LayerReal(lr),
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Exact),
            ty: Type::Real {
                start: Some(lr.default_value()),
                unit,
                display_unit: None,
            },
            description: desc.into(),
        });
    }
    use crate::fmu::track::variables::{DEFAULT_ELEMENTS_PER_BAY, TRACK_TTB2D, TRACK_UIC60};
    v.push(Variable::integer_parameter(
        VR_TRACK_LAYER,
        "track_layer",
        VarKind::TrackLayer,
        DEFAULT_TRACK_LAYER,
        (LAYER_OFF, LAYER_WHEELS),
        "0 = the loads act on the deck itself (rail_z is the deck's displacement); 1 = a \
         ballasted track (rail on pads, sleepers, ballast) on the deck and on both approaches, \
         continuous over the abutments: the loads act on the rail and rail_z is the rail's \
         displacement (couple at 20 us or less: the vehicle's wheel-rail contact against the \
         rail's local mass); 2 = that track carrying the wheelsets on their contacts: \
         force[j] pushes wheelset j (connect the wheel_load[j] of a vehicle on the rigid \
         track, track_model = 1) and wheel_z[j], wheel_zdot[j] go to its eta[j], \
         eta_rate[j] (couples at 1 ms). 1 and 2 are Co-Simulation only",
    ));
    v.push(Variable::integer_parameter(
        VR_TRACK,
        "track",
        VarKind::Track,
        TRACK_UIC60,
        (TRACK_UIC60, TRACK_TTB2D),
        "track_layer = 1, 2: the track, as RailTrack's: 1 = UIC60 on concrete monoblock sleepers \
         at 0.6 m (Zhai et al. 2004), 2 = TTB-2D's track",
    ));
    v.push(Variable::integer_parameter(
        VR_ELEMENTS_PER_BAY,
        "elements_per_bay",
        VarKind::ElementsPerBay,
        DEFAULT_ELEMENTS_PER_BAY,
        (1, 64),
        "track_layer = 1, 2: rail finite elements per sleeper bay",
    ));
    let local = |vr: u32, name: String, kind: VarKind, unit: &'static str, desc: String| {
        computed(vr, name, kind, Causality::Local, unit, desc)
    };
    for m in 0..MAX_MODES {
        let n = m + 1;
        v.push(local(
            VR_Q + m as u32,
            format!("q[{n}]"),
            VarKind::ModalQ(m),
            "m",
            format!(
                "modal coordinate of mode {n}: z(x) = sum of sin(n*pi*x/L)*q[n] (Model \
                 Exchange's state; 0 if n > n_modes)"
            ),
        ));
        v.push(local(
            VR_QDOT + m as u32,
            format!("qdot[{n}]"),
            VarKind::ModalQdot(m),
            "m/s",
            format!("rate of q[{n}] (Model Exchange's state, the derivative of q[{n}])"),
        ));
        v.push(local(
            VR_DER_QDOT + m as u32,
            format!("der(qdot[{n}])"),
            VarKind::ModalAcc(m),
            "m/s2",
            format!(
                "modal acceleration of mode {n}: p_n - 2*zeta*omega_n*qdot[{n}] - \
                 omega_n^2*q[{n}], p_n the modal force of the loads now"
            ),
        ));
    }
    v.sort_by_key(|x| x.vr);
    v
}

/// The `instantiationToken` of the edition with arrays and enumerations (FMI 3.0).
pub const INSTANTIATION_TOKEN: &str = "{49ffd3f6-bbde-43cc-943c-78d7b4e734e5}";

/// What RailBridge's FMI 3.0 edition declares beyond this table
/// (`crate::fmi3::variables::View`): its instantiation token and the descriptions of the
/// arrays (`force[1]` … are the array `force` there). It has no coded parameters.
pub fn extras() -> crate::fmu::variable::Extras {
    crate::fmu::variable::Extras {
        instantiation_token: INSTANTIATION_TOKEN,
        arrays: vec![
            (
                "force",
                "downward load of axle j on the span, positive in compression (connect the \
                 vehicle's wheel_load; coach c's wheelset j is load 4(c-1)+j); acts only while \
                 0 <= x_load[j] <= L (with track_layer = 1 on the modelled track) and j <= \
                 n_loads",
            ),
            (
                "x_load",
                "position of load j from the left support (connect the vehicle's x_wheelset); \
                 off the span (< 0 or > L; with track_layer = 1 off the modelled track), or j > \
                 n_loads, the load acts on nothing",
            ),
            (
                "rail_z",
                "displacement under load j, positive upwards: of the deck (track_layer = 0, 0 \
                 off the span) or of the rail (1, 2; 0 off the modelled track), 0 for j > \
                 n_loads (connect to the vehicle's rail_z); in Co-Simulation the value at the \
                 end of the last step",
            ),
            (
                "eta",
                "track_layer = 2: the rail's vertical irregularity under wheelset j, positive \
                 upwards; held over a step; unused otherwise",
            ),
            (
                "wheel_z",
                "track_layer = 2: displacement of wheelset j, positive upwards (connect to the \
                 eta of a vehicle on the rigid track, track_model = 1); 0 otherwise",
            ),
            (
                "wheel_zdot",
                "track_layer = 2: rate of wheel_z (connect to the vehicle's eta_rate); 0 \
                 otherwise",
            ),
            (
                "wheel_load",
                "track_layer = 2: wheel-rail contact force of wheelset j, positive in \
                 compression; 0 otherwise",
            ),
            (
                "q",
                "modal coordinates: z(x) = sum of sin(n*pi*x/L)*q[n] (Model Exchange's states; 0 \
                 for n > n_modes)",
            ),
            (
                "qdot",
                "modal rates, the derivatives of q (Model Exchange's states)",
            ),
            (
                "der(qdot)",
                "modal accelerations p_n - 2*zeta*omega_n*qdot[n] - omega_n^2*q[n], p_n the \
                 modal force of the loads now",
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
    fn value_references_unique_and_outputs_in_the_buffer() {
        let t = variables();
        for w in t.windows(2) {
            assert!(w[0].vr < w[1].vr, "{} / {}", w[0].name, w[1].name);
        }
        let mut outs: Vec<usize> = t
            .iter()
            .filter_map(|v| match v.kind {
                VarKind::Output(i) => Some(i),
                _ => None,
            })
            .collect();
        outs.sort();
        assert_eq!(outs, (0..N_OUT).collect::<Vec<_>>());
    }
}
