//! Bodies, coordinates and elements of the vehicle–track models, and the one assembly routine.
//!
//! Every connection is a linear spring–damper acting on a *deformation*
//! Δ = a·q − b·u, a linear combination of the generalised coordinates q and of the inputs u
//! (the track irregularities η_j). Its potential energy ½k·Δ² and dissipation ½c·Δ̇² give
//! K += k·aaᵀ, C += c·aaᵀ and the input terms K_u += k·abᵀ, C_u += c·abᵀ; every inertia is
//! ½m·(a·q̇)², giving M += m·aaᵀ. So the equations of motion
//!
//! M q̈ + C q̇ + K q = K_u u + C_u u̇
//!
//! of every variant (001 eq 33–34, 003 eq 7–16, 002 eq 2–9) come from a list of elements, and
//! the signs of the couplings follow from the geometry of each element rather than from the
//! printed equations (see physics.md, "A sign that eigenvalues do not catch").

pub mod beam;
mod second_order;

pub use second_order::SecondOrder;

use crate::params::{EquipmentMount, ParamError, Params};
use beam::BeamMode;

/// Which vehicle–track model to assemble.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TrackModel {
    /// Rigid track, 7 DOF (001 eqs 14–24): the primary suspension rests on η_j directly.
    Rigid,
    /// Lumped elastic track, 15 DOF (001 eqs 25–34): wheelset z_wj on Hertz contact 2k_H over a
    /// rail mass m_r on 2k_zr, 2c_zr.
    Elastic,
    /// Extended longitudinal model on rigid track with Hertz contact, 18 DOF (000).
    ExtendedRigid,
    /// Extended longitudinal model on the lumped elastic track, 22 DOF (002).
    ExtendedElastic,
    /// External track, 11 DOF: the 7-DOF vehicle plus the four wheelsets z_wj as bodies on the
    /// linear Hertz contact 2k_H, whose far end is the input u_j — the rail surface
    /// computed by another model (a track or bridge FMU) plus the irregularity
    /// (u_j = rail_z_j + η_j in the FMU). No rail mass and no track support.
    External,
}

impl TrackModel {
    /// All variants, in the FMU's `track_model` order (1, 2, 3, 4, 5).
    pub const ALL: [TrackModel; 5] = [
        TrackModel::Rigid,
        TrackModel::Elastic,
        TrackModel::ExtendedRigid,
        TrackModel::ExtendedElastic,
        TrackModel::External,
    ];

    /// Parses the CLI name: `rigid`, `elastic`, `extended-rigid`, `extended-elastic`,
    /// `external`.
    pub fn from_name(s: &str) -> Result<Self, ParamError> {
        Self::ALL
            .into_iter()
            .find(|t| t.name() == s)
            .ok_or_else(|| ParamError::UnknownName {
                kind: "track model",
                name: s.into(),
                expected: "rigid, elastic, extended-rigid, extended-elastic, external".into(),
            })
    }

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            TrackModel::Rigid => "rigid",
            TrackModel::Elastic => "elastic",
            TrackModel::ExtendedRigid => "extended-rigid",
            TrackModel::ExtendedElastic => "extended-elastic",
            TrackModel::External => "external",
        }
    }

    /// The FMU's `track_model` integer (1-based).
    pub fn code(self) -> i32 {
        Self::ALL.iter().position(|t| *t == self).unwrap() as i32 + 1
    }

    /// Inverse of [`TrackModel::code`].
    pub fn from_code(code: i32) -> Option<Self> {
        usize::try_from(code - 1)
            .ok()
            .and_then(|i| Self::ALL.get(i).copied())
    }

    /// True for the models with longitudinal bogie and wheelset motion (000, 002).
    pub fn is_extended(self) -> bool {
        matches!(
            self,
            TrackModel::ExtendedRigid | TrackModel::ExtendedElastic
        )
    }

    /// True where the wheelsets are bodies (Hertz contact), false where z_wj = η_j.
    pub fn has_wheelsets(self) -> bool {
        self != TrackModel::Rigid
    }

    /// True where a rail mass under each wheelset is modelled.
    pub fn has_rails(self) -> bool {
        matches!(self, TrackModel::Elastic | TrackModel::ExtendedElastic)
    }
}

/// A generalised coordinate. Indices i (bogie) and j (wheelset) are 0-based here; names and
/// the FMU use the seeds' 1-based numbering.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Coord {
    /// z_c — carbody bounce, m.
    CarbodyBounce,
    /// θ_c — carbody pitch, rad.
    CarbodyPitch,
    /// T_n — carbody bending modal coordinate (n = 2 symmetric, 3 antisymmetric), m.
    CarbodyBending(u32),
    /// z_bi — bogie bounce, m.
    BogieBounce(usize),
    /// θ_bi — bogie pitch, rad.
    BogiePitch(usize),
    /// x_bi — bogie longitudinal ("rebound"), m (extended models).
    BogieLongitudinal(usize),
    /// z_wj — wheelset vertical, m (elastic and extended models).
    WheelsetBounce(usize),
    /// x_wj (x_oj in 002) — wheelset longitudinal, m (extended models).
    WheelsetLongitudinal(usize),
    /// z_rj — rail under wheelset j, m (elastic track).
    RailBounce(usize),
    /// z_e — equipment bounce, m.
    EquipmentBounce,
    /// θ_e — equipment pitch, rad.
    EquipmentPitch,
}

impl Coord {
    /// Short name with the seeds' symbol and 1-based index: `z_c`, `theta_b1`, `T_2`, `z_w3`, …
    pub fn name(&self) -> String {
        match *self {
            Coord::CarbodyBounce => "z_c".into(),
            Coord::CarbodyPitch => "theta_c".into(),
            Coord::CarbodyBending(n) => format!("T_{n}"),
            Coord::BogieBounce(i) => format!("z_b{}", i + 1),
            Coord::BogiePitch(i) => format!("theta_b{}", i + 1),
            Coord::BogieLongitudinal(i) => format!("x_b{}", i + 1),
            Coord::WheelsetBounce(j) => format!("z_w{}", j + 1),
            Coord::WheelsetLongitudinal(j) => format!("x_w{}", j + 1),
            Coord::RailBounce(j) => format!("z_r{}", j + 1),
            Coord::EquipmentBounce => "z_e".into(),
            Coord::EquipmentPitch => "theta_e".into(),
        }
    }

    /// SI unit of the coordinate ("m" or "rad").
    pub fn unit(&self) -> &'static str {
        match self {
            Coord::CarbodyPitch | Coord::BogiePitch(_) | Coord::EquipmentPitch => "rad",
            _ => "m",
        }
    }

    /// The kind of motion, used to label modes ("carbody bounce", "bogie pitch", …).
    pub fn motion(&self) -> &'static str {
        match self {
            Coord::CarbodyBounce => "carbody bounce",
            Coord::CarbodyPitch => "carbody pitch",
            Coord::CarbodyBending(2) => "carbody symmetric bending",
            Coord::CarbodyBending(_) => "carbody antisymmetric bending",
            Coord::BogieBounce(_) => "bogie bounce",
            Coord::BogiePitch(_) => "bogie pitch",
            Coord::BogieLongitudinal(_) => "bogie longitudinal",
            Coord::WheelsetBounce(_) => "wheelset on track",
            Coord::WheelsetLongitudinal(_) => "wheelset longitudinal",
            Coord::RailBounce(_) => "rail on contact",
            Coord::EquipmentBounce => "equipment bounce",
            Coord::EquipmentPitch => "equipment pitch",
        }
    }
}

/// A linear combination Σ aᵢ·qᵢ of coordinates (or of inputs), sparse.
pub type LinComb = Vec<(usize, f64)>;

/// What an element is (bogie i and wheelset j 0-based), so analyses and the FMU can find one
/// without parsing names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ElementKind {
    /// Modal stiffness/damping of bending mode T_n.
    Bending(u32),
    /// Secondary vertical suspension of bogie i (2k_zc, 2c_zc).
    SecondaryVertical(usize),
    /// Secondary longitudinal link of bogie i (2k_xc, 2c_xc).
    SecondaryLongitudinal(usize),
    /// Secondary pitch element of bogie i (2k_θc, 2c_θc).
    SecondaryPitch(usize),
    /// Primary vertical suspension of wheelset j (2k_zb, 2c_zb).
    PrimaryVertical(usize),
    /// Primary longitudinal guidance of wheelset j (2k_xb, 2c_xb).
    PrimaryLongitudinal(usize),
    /// Linear Hertz contact of wheelset j (2k_H).
    Contact(usize),
    /// Track support under wheelset j (2k_zr, 2c_zr).
    TrackSupport(usize),
    /// Equipment mount m (0: at x_e + a_e, 1: at x_e − a_e).
    EquipmentMount(usize),
}

/// A Kelvin–Voigt element on the deformation Δ = a·q − b·u.
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    /// What it is.
    pub kind: ElementKind,
    /// Readable name, e.g. "secondary vertical, bogie 1".
    pub name: String,
    /// Stiffness k (N/m or N·m/rad).
    pub stiffness: f64,
    /// Damping c (N·s/m or N·m·s/rad).
    pub damping: f64,
    /// a: the deformation's coefficients on the coordinates.
    pub on_coords: LinComb,
    /// b: the deformation's coefficients on the inputs (subtracted).
    pub on_inputs: LinComb,
}

/// An inertia ½m·(a·q̇)².
#[derive(Debug, Clone, PartialEq)]
pub struct Inertia {
    /// Mass or moment of inertia.
    pub mass: f64,
    /// a: the velocity it multiplies, as a combination of coordinates.
    pub on_coords: LinComb,
}

/// Number of inputs: the irregularities η₁…η₄ under the four wheelsets (m).
pub const N_INPUTS: usize = 4;

/// Standard gravity g, m/s², for the static wheel loads.
pub const G: f64 = 9.81;

/// Where on the carbody a response is wanted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CarbodyPoint {
    /// x = l_c/2.
    Centre,
    /// Above bogie 1 (leading), x = l_c/2 + a_c.
    Bogie1,
    /// Above bogie 2, x = l_c/2 − a_c.
    Bogie2,
    /// Any x from the carbody's rear end, m.
    At(f64),
}

/// An assembled vehicle–track model: its coordinates, inertias and elements.
#[derive(Debug, Clone)]
pub struct Model {
    /// The constants it was built from.
    pub params: Params,
    /// The track variant.
    pub track: TrackModel,
    /// The generalised coordinates, in the order of the matrices' rows.
    pub coords: Vec<Coord>,
    /// The carbody bending modes retained (T₂, and T₃ where used).
    pub beam_modes: Vec<BeamMode>,
    /// Modal mass, stiffness, damping of each retained bending mode.
    pub modal: Vec<(f64, f64, f64)>,
    /// All inertias.
    pub inertias: Vec<Inertia>,
    /// All spring–damper elements.
    pub elements: Vec<Element>,
}

impl Model {
    /// Validates the parameters and assembles the chosen variant.
    pub fn build(params: &Params, track: TrackModel) -> Result<Model, ParamError> {
        params.validate()?;
        let p = params;
        let n_bend = if track.is_extended() {
            2
        } else {
            p.bending_modes
        };
        let beam_modes: Vec<BeamMode> = (0..n_bend).map(|k| BeamMode::new(2 + k, p.l_c)).collect();
        let rho = p.m_c / p.l_c;
        let modal: Vec<(f64, f64, f64)> = beam_modes
            .iter()
            .map(|b| {
                let (m, k) = if b.n == 2 && p.m_m2 > 0.0 {
                    (p.m_m2, p.k_m2)
                } else {
                    let i2 = b.integral_shape_squared();
                    (rho * i2, p.EI * b.beta.powi(4) * i2)
                };
                let c = if b.n == 2 && p.c_m2 > 0.0 {
                    p.c_m2
                } else {
                    2.0 * p.xi_c * (k * m).sqrt()
                };
                (m, k, c)
            })
            .collect();

        let mut coords = vec![Coord::CarbodyBounce, Coord::CarbodyPitch];
        coords.extend(beam_modes.iter().map(|b| Coord::CarbodyBending(b.n)));
        for i in 0..2 {
            coords.push(Coord::BogieBounce(i));
            coords.push(Coord::BogiePitch(i));
            if track.is_extended() {
                coords.push(Coord::BogieLongitudinal(i));
            }
        }
        for j in 0..4 {
            if track.has_wheelsets() {
                coords.push(Coord::WheelsetBounce(j));
                if track.is_extended() {
                    coords.push(Coord::WheelsetLongitudinal(j));
                }
            }
            if track.has_rails() {
                coords.push(Coord::RailBounce(j));
            }
        }
        if p.equipment == EquipmentMount::Elastic {
            coords.push(Coord::EquipmentBounce);
            coords.push(Coord::EquipmentPitch);
        }

        let mut model = Model {
            params: p.clone(),
            track,
            coords,
            beam_modes,
            modal,
            inertias: Vec::new(),
            elements: Vec::new(),
        };
        model.add_inertias();
        model.add_elements();
        Ok(model)
    }

    /// Static compression Q_j0 of each wheelset on the rail, N (> 0), from the model's own
    /// static equilibrium K·q_s = −g·M·r, where r is a unit rigid upward translation of the
    /// vehicle (every vehicle body's bounce 1, rotations and bending 0; rails are track, not
    /// vehicle). With wheelsets as bodies Q_j0 is the compression of contact j; on the rigid
    /// 7-DOF track it is the compression of primary suspension j plus the wheelset's weight
    /// m_w·g. Either way Σ Q_j0 = g · (m_c + 2m_b + 4m_w + m_e), which the tests check.
    pub fn static_wheel_loads(&self, g: f64) -> [f64; 4] {
        use nalgebra::DVector;
        let sys = SecondOrder::assemble(self);
        let r = DVector::from_iterator(
            self.dof(),
            self.coords.iter().map(|c| match c {
                Coord::CarbodyBounce
                | Coord::BogieBounce(_)
                | Coord::WheelsetBounce(_)
                | Coord::EquipmentBounce => 1.0,
                _ => 0.0,
            }),
        );
        let f = -g * (&sys.m * r);
        // K is singular only in the longitudinal directions of the extended models, where
        // gravity has no component: the minimum-norm solution is the equilibrium then.
        let q = match sys.k.clone().cholesky() {
            Some(ch) => ch.solve(&f),
            None => sys
                .k
                .clone()
                .svd(true, true)
                .solve(&f, 1e-12)
                .unwrap_or_else(|_| DVector::zeros(self.dof())),
        };
        let deformation = |e: &Element| e.on_coords.iter().map(|&(i, a)| a * q[i]).sum::<f64>();
        let mut loads = [0.0; 4];
        for (j, load) in loads.iter_mut().enumerate() {
            *load = if let Some(e) = self.element(ElementKind::Contact(j)) {
                -e.stiffness * deformation(e)
            } else {
                let e = self
                    .element(ElementKind::PrimaryVertical(j))
                    .expect("every model has a primary suspension per wheelset");
                -e.stiffness * deformation(e) + self.params.m_w * g
            };
        }
        loads
    }

    /// Row index of a coordinate, if the model has it.
    pub fn index(&self, c: Coord) -> Option<usize> {
        self.coords.iter().position(|x| *x == c)
    }

    fn idx(&self, c: Coord) -> usize {
        self.index(c)
            .unwrap_or_else(|| panic!("coordinate {} not in this model", c.name()))
    }

    /// The element of a given kind, if the model has it.
    pub fn element(&self, kind: ElementKind) -> Option<&Element> {
        self.elements.iter().find(|e| e.kind == kind)
    }

    /// Number of degrees of freedom.
    pub fn dof(&self) -> usize {
        self.coords.len()
    }

    /// x (from the rear end) of a carbody point.
    pub fn point_x(&self, point: CarbodyPoint) -> f64 {
        let half = self.params.l_c / 2.0;
        match point {
            CarbodyPoint::Centre => half,
            CarbodyPoint::Bogie1 => half + self.params.a_c,
            CarbodyPoint::Bogie2 => half - self.params.a_c,
            CarbodyPoint::At(x) => x,
        }
    }

    /// Carbody vertical displacement w(x) = z_c + (x − l_c/2)θ_c + Σ X_n(x)T_n as a combination.
    pub fn carbody_displacement(&self, x: f64) -> LinComb {
        let mut a = vec![
            (self.idx(Coord::CarbodyBounce), 1.0),
            (self.idx(Coord::CarbodyPitch), x - self.params.l_c / 2.0),
        ];
        for b in &self.beam_modes {
            a.push((self.idx(Coord::CarbodyBending(b.n)), b.shape(x)));
        }
        a
    }

    /// Carbody slope ∂w/∂x(x) = θ_c + Σ X_n'(x)T_n as a combination.
    pub fn carbody_slope(&self, x: f64) -> LinComb {
        let mut a = vec![(self.idx(Coord::CarbodyPitch), 1.0)];
        for b in &self.beam_modes {
            a.push((self.idx(Coord::CarbodyBending(b.n)), b.slope(x)));
        }
        a
    }

    /// The carbody displacement at a point, as a dense row over the coordinates.
    pub fn carbody_row(&self, point: CarbodyPoint) -> Vec<f64> {
        let mut row = vec![0.0; self.dof()];
        for (i, a) in self.carbody_displacement(self.point_x(point)) {
            row[i] += a;
        }
        row
    }

    /// The mirror image of each coordinate about the carbody centre (x → −x): returns, for each
    /// coordinate i, the coordinate j and sign σ with (P·q)_j = σ·q_i. Bounce-like motions map
    /// to their mirror body (bogie 1 ↔ 2, wheelset j ↔ 5 − j) with +1; pitch, antisymmetric
    /// bending and longitudinal motions change sign. `None` where the model has no mirror image
    /// (equipment off the centre).
    pub fn mirror(&self) -> Option<Vec<(usize, f64)>> {
        if self.params.equipment != EquipmentMount::None && self.params.x_e != 0.0 {
            return None;
        }
        self.coords
            .iter()
            .map(|c| {
                let (image, sign) = match *c {
                    Coord::CarbodyBounce => (Coord::CarbodyBounce, 1.0),
                    Coord::CarbodyPitch => (Coord::CarbodyPitch, -1.0),
                    Coord::CarbodyBending(n) => (
                        Coord::CarbodyBending(n),
                        if n % 2 == 0 { 1.0 } else { -1.0 },
                    ),
                    Coord::BogieBounce(i) => (Coord::BogieBounce(1 - i), 1.0),
                    Coord::BogiePitch(i) => (Coord::BogiePitch(1 - i), -1.0),
                    Coord::BogieLongitudinal(i) => (Coord::BogieLongitudinal(1 - i), -1.0),
                    Coord::WheelsetBounce(j) => (Coord::WheelsetBounce(3 - j), 1.0),
                    Coord::WheelsetLongitudinal(j) => (Coord::WheelsetLongitudinal(3 - j), -1.0),
                    Coord::RailBounce(j) => (Coord::RailBounce(3 - j), 1.0),
                    Coord::EquipmentBounce => (Coord::EquipmentBounce, 1.0),
                    Coord::EquipmentPitch => (Coord::EquipmentPitch, -1.0),
                };
                self.index(image).map(|j| (j, sign))
            })
            .collect()
    }

    fn add_inertias(&mut self) {
        let p = self.params.clone();
        let inertia = |model: &mut Model, mass: f64, a: LinComb| {
            model.inertias.push(Inertia { mass, on_coords: a })
        };
        // Carbody: rigid modes and the bending modes are mass-orthogonal (free–free beam).
        inertia(self, p.m_c, vec![(self.idx(Coord::CarbodyBounce), 1.0)]);
        inertia(self, p.J_c, vec![(self.idx(Coord::CarbodyPitch), 1.0)]);
        for (k, b) in self.beam_modes.clone().iter().enumerate() {
            let m = self.modal[k].0;
            inertia(self, m, vec![(self.idx(Coord::CarbodyBending(b.n)), 1.0)]);
        }
        for i in 0..2 {
            inertia(self, p.m_b, vec![(self.idx(Coord::BogieBounce(i)), 1.0)]);
            inertia(self, p.J_b, vec![(self.idx(Coord::BogiePitch(i)), 1.0)]);
            if self.track.is_extended() {
                inertia(
                    self,
                    p.m_b,
                    vec![(self.idx(Coord::BogieLongitudinal(i)), 1.0)],
                );
            }
        }
        for j in 0..4 {
            if self.track.has_wheelsets() {
                inertia(self, p.m_w, vec![(self.idx(Coord::WheelsetBounce(j)), 1.0)]);
                if self.track.is_extended() {
                    inertia(
                        self,
                        p.m_w,
                        vec![(self.idx(Coord::WheelsetLongitudinal(j)), 1.0)],
                    );
                }
            }
            if self.track.has_rails() {
                inertia(self, p.m_r, vec![(self.idx(Coord::RailBounce(j)), 1.0)]);
            }
        }
        let xe = p.l_c / 2.0 + p.x_e;
        match p.equipment {
            EquipmentMount::None => {}
            // Rigidly fixed: the equipment moves as the carbody section at x_e does
            // (translation w(x_e), rotation ∂w/∂x(x_e)).
            EquipmentMount::Rigid => {
                let w = self.carbody_displacement(xe);
                let s = self.carbody_slope(xe);
                inertia(self, p.m_e, w);
                inertia(self, p.J_e, s);
            }
            EquipmentMount::Elastic => {
                inertia(self, p.m_e, vec![(self.idx(Coord::EquipmentBounce), 1.0)]);
                inertia(self, p.J_e, vec![(self.idx(Coord::EquipmentPitch), 1.0)]);
            }
        }
    }

    fn add_elements(&mut self) {
        let p = self.params.clone();
        let track = self.track;
        let el = |model: &mut Model,
                  kind: ElementKind,
                  name: String,
                  k: f64,
                  c: f64,
                  a: LinComb,
                  b: LinComb| {
            model.elements.push(Element {
                kind,
                name,
                stiffness: k,
                damping: c,
                on_coords: a,
                on_inputs: b,
            })
        };
        // Carbody bending: modal stiffness and damping (001 eq 10–11).
        for (k, b) in self.beam_modes.clone().iter().enumerate() {
            let (_, km, cm) = self.modal[k];
            let a = vec![(self.idx(Coord::CarbodyBending(b.n)), 1.0)];
            el(
                self,
                ElementKind::Bending(b.n),
                format!("carbody bending T_{}", b.n),
                km,
                cm,
                a,
                vec![],
            );
        }
        let s = p.wheelset_positions();
        for i in 0..2 {
            let bogie_s = if i == 0 { p.a_c } else { -p.a_c };
            let x_bogie = p.l_c / 2.0 + bogie_s;
            let zb = self.idx(Coord::BogieBounce(i));
            let tb = self.idx(Coord::BogiePitch(i));
            // Secondary vertical: Δ = w(l_i) − z_bi (001 eq 6).
            let mut a = self.carbody_displacement(x_bogie);
            a.push((zb, -1.0));
            el(
                self,
                ElementKind::SecondaryVertical(i),
                format!("secondary vertical, bogie {}", i + 1),
                p.k_zc,
                p.c_zc,
                a,
                vec![],
            );
            // Secondary longitudinal link h_c below the carbody neutral fibre and h_b above the
            // bogie centre: a section rotating by the slope w' moves a point at depth h by +h·w';
            // the bogie, pitching by θ_b, moves a point at height h_b by −h_b·θ_b and translates
            // by x_b. Δ = h_c·w'(l_i) + h_b·θ_bi − x_bi (001 eq 7).
            let mut a: LinComb = self
                .carbody_slope(x_bogie)
                .into_iter()
                .map(|(q, v)| (q, p.h_c * v))
                .collect();
            a.push((tb, p.h_b));
            if track.is_extended() {
                a.push((self.idx(Coord::BogieLongitudinal(i)), -1.0));
            }
            el(
                self,
                ElementKind::SecondaryLongitudinal(i),
                format!("secondary longitudinal, bogie {}", i + 1),
                p.k_xc,
                p.c_xc,
                a,
                vec![],
            );
            if track.is_extended() {
                // Secondary pitch: relative rotation Δ = w'(l_i) − θ_bi (002).
                let mut a = self.carbody_slope(x_bogie);
                a.push((tb, -1.0));
                el(
                    self,
                    ElementKind::SecondaryPitch(i),
                    format!("secondary pitch, bogie {}", i + 1),
                    p.k_thc,
                    p.c_thc,
                    a,
                    vec![],
                );
            }
            for (j, s_j) in s.iter().enumerate().skip(2 * i).take(2) {
                let arm = s_j - bogie_s;
                // Primary vertical: Δ = z_bi + (s_j − s_i)·θ_bi − z_wj, with z_wj = η_j on the
                // rigid track (001 eq 19–20, 003 eq 13–14).
                let mut a = vec![(zb, 1.0), (tb, arm)];
                let mut b = vec![];
                if track.has_wheelsets() {
                    a.push((self.idx(Coord::WheelsetBounce(j)), -1.0));
                } else {
                    b.push((j, 1.0));
                }
                el(
                    self,
                    ElementKind::PrimaryVertical(j),
                    format!("primary vertical, wheelset {}", j + 1),
                    p.k_zb,
                    p.c_zb,
                    a,
                    b,
                );
                if track.is_extended() {
                    // Elastic steering in the axle plane h_b1 below the bogie centre:
                    // Δ = x_bi + h_b1·θ_bi − x_wj (002 eq 4, 7).
                    let a = vec![
                        (self.idx(Coord::BogieLongitudinal(i)), 1.0),
                        (tb, p.h_b1),
                        (self.idx(Coord::WheelsetLongitudinal(j)), -1.0),
                    ];
                    el(
                        self,
                        ElementKind::PrimaryLongitudinal(j),
                        format!("primary longitudinal, wheelset {}", j + 1),
                        p.k_xb,
                        p.c_xb,
                        a,
                        vec![],
                    );
                }
            }
        }
        for j in 0..4 {
            if !track.has_wheelsets() {
                continue;
            }
            // Linear Hertz contact: Δ = z_wj − z_rj − η_j (001 eq 25), z_rj = 0 on rigid track.
            let mut a = vec![(self.idx(Coord::WheelsetBounce(j)), 1.0)];
            if track.has_rails() {
                a.push((self.idx(Coord::RailBounce(j)), -1.0));
            }
            el(
                self,
                ElementKind::Contact(j),
                format!("wheel-rail contact, wheelset {}", j + 1),
                p.k_H,
                0.0,
                a,
                vec![(j, 1.0)],
            );
            if track.has_rails() {
                // Track under the rail: Δ = z_rj (001 eq 29).
                let a = vec![(self.idx(Coord::RailBounce(j)), 1.0)];
                el(
                    self,
                    ElementKind::TrackSupport(j),
                    format!("track support, wheelset {}", j + 1),
                    p.k_zr,
                    p.c_zr,
                    a,
                    vec![],
                );
            }
        }
        if p.equipment == EquipmentMount::Elastic {
            let xe = p.l_c / 2.0 + p.x_e;
            for (m, sign) in [(1, 1.0), (2, -1.0)] {
                // Mount at x_e ± a_e: Δ = w(x_e ± a_e) − (z_e ± a_e·θ_e) (003 eq 6).
                let mut a = self.carbody_displacement(xe + sign * p.a_e);
                a.push((self.idx(Coord::EquipmentBounce), -1.0));
                a.push((self.idx(Coord::EquipmentPitch), -sign * p.a_e));
                el(
                    self,
                    ElementKind::EquipmentMount(m - 1),
                    format!("equipment mount {m}"),
                    p.k_ze,
                    p.c_ze,
                    a,
                    vec![],
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::preset;

    #[test]
    fn dof_counts() {
        let p = preset("seed001").unwrap();
        let n = |t| Model::build(&p, t).unwrap().dof();
        assert_eq!(n(TrackModel::Rigid), 7);
        assert_eq!(n(TrackModel::Elastic), 15);
        assert_eq!(n(TrackModel::ExtendedRigid), 18);
        assert_eq!(n(TrackModel::ExtendedElastic), 22);
        assert_eq!(n(TrackModel::External), 11);
        let e = preset("seed003").unwrap();
        assert_eq!(Model::build(&e, TrackModel::Rigid).unwrap().dof(), 9);
    }

    #[test]
    fn static_wheel_loads_carry_the_vehicle_weight() {
        for preset_name in ["seed001", "seed003"] {
            let p = preset(preset_name).unwrap();
            let weight = G
                * (p.m_c
                    + 2.0 * p.m_b
                    + 4.0 * p.m_w
                    + if p.equipment == EquipmentMount::None {
                        0.0
                    } else {
                        p.m_e
                    });
            for track in TrackModel::ALL {
                let m = Model::build(&p, track).unwrap();
                let q = m.static_wheel_loads(G);
                let total: f64 = q.iter().sum();
                assert!(
                    (total - weight).abs() < 1e-9 * weight,
                    "{preset_name} {track:?}: {total} vs {weight}"
                );
                // Symmetric vehicle (equipment at the centre): each bogie carries half, and
                // the loads mirror (1 ↔ 4, 2 ↔ 3). Within a bogie they differ slightly: the
                // carbody's static sag tilts the secondary longitudinal links (001 eq 7),
                // which pitch the bogies (0.3 % on seed001).
                if p.equipment == EquipmentMount::None || p.x_e == 0.0 {
                    let tol = 1e-9 * weight;
                    assert!((q[0] + q[1] - weight / 2.0).abs() < tol, "{track:?} {q:?}");
                    assert!((q[0] - q[3]).abs() < tol && (q[1] - q[2]).abs() < tol);
                    assert!((q[0] - q[1]).abs() < 0.01 * q[0], "{track:?} {q:?}");
                }
            }
        }
    }
}
