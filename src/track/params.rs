//! The constants of the track: the rail, the support chain under each sleeper, the layout.
//!
//! Two presets: [`TrackParams::uic60_zhai`] (UIC60 on concrete monoblock sleepers at 0.6 m,
//! one rail, the support values of Zhai et al. 2004) and [`TrackParams::ttb2d_zhai`] (the
//! track that TTB-2D's input `TrackProp_Zhai_et_al_WithBallastOnBridge` describes: both rails
//! as one beam, no shear coupling of the ballast masses).

use crate::params::ParamError;

/// Which beam theory the rail follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BeamTheory {
    /// Euler–Bernoulli: bending only (cubic Hermite elements, w and w′ per node).
    EulerBernoulli,
    /// Timoshenko: bending, shear deformation and rotary inertia (linear elements for w and
    /// the cross-section rotation ψ, shear integrated at one point so that they do not lock).
    Timoshenko,
}

/// How the rail ends at the first and the last sleeper.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RailEnds {
    /// w = 0 at both ends (rotation free): the pinned–pinned mode of every bay is then an
    /// exact mode of the finite track.
    Pinned,
    /// Free ends resting on the end sleepers' pads.
    Free,
}

/// The rail (per beam: one rail, or both rails together in a 2-D model).
#[derive(Debug, Clone, PartialEq)]
pub struct RailParams {
    /// EI — bending stiffness, N·m².
    pub ei: f64,
    /// m_r = ρA — mass per unit length, kg/m.
    pub mass_per_m: f64,
    /// κGA — shear stiffness (κ the shear coefficient), N. Timoshenko only.
    pub kappa_ga: f64,
    /// ρI — rotary inertia per unit length, kg·m. Timoshenko only.
    pub rho_i: f64,
    /// The beam theory of the rail elements.
    pub theory: BeamTheory,
}

/// The discrete support under one rail seat (Zhai's model: pad, sleeper, ballast mass with
/// shear coupling to its neighbours, subgrade).
#[derive(Debug, Clone, PartialEq)]
pub struct SupportParams {
    /// d — sleeper spacing, m.
    pub spacing: f64,
    /// k_p — rail pad stiffness, N/m.
    pub k_pad: f64,
    /// c_p — rail pad damping, N·s/m.
    pub c_pad: f64,
    /// m_s — sleeper mass carried by this beam, kg.
    pub m_sleeper: f64,
    /// k_b — ballast stiffness (sleeper to ballast mass), N/m.
    pub k_ballast: f64,
    /// c_b — ballast damping, N·s/m.
    pub c_ballast: f64,
    /// m_b — vibrating ballast mass under one rail seat, kg.
    pub m_ballast: f64,
    /// k_w — shear stiffness between neighbouring ballast masses, N/m (0: no coupling).
    pub k_shear: f64,
    /// c_w — shear damping between neighbouring ballast masses, N·s/m.
    pub c_shear: f64,
    /// k_f — subgrade stiffness (ballast mass to ground or deck), N/m.
    pub k_subgrade: f64,
    /// c_f — subgrade damping, N·s/m.
    pub c_subgrade: f64,
}

/// How the rail is supported.
#[derive(Debug, Clone, PartialEq)]
pub enum Foundation {
    /// Discrete supports at every sleeper (the track).
    Discrete(SupportParams),
    /// A continuous viscoelastic (Winkler) layer under the rail: the closed forms' model,
    /// used to check the rail elements and the moving load.
    Winkler {
        /// k — foundation stiffness per metre of rail, N/m².
        k_per_m: f64,
        /// c — foundation damping per metre of rail, N·s/m².
        c_per_m: f64,
        /// Node spacing of the rail mesh, m (there are no sleepers to align with).
        element_length: f64,
    },
}

/// A change of the support along the track (applied to the sleepers at their positions x,
/// measured along the track from its first sleeper, m).
///
/// The factors scale the stiffnesses of [`SupportParams`] per sleeper; the dampings of the
/// same layers scale with them (c/k kept, so the layer's loss factor ωc/k at any frequency is
/// unchanged: a softer or stiffer ballast or subgrade is taken as the same material with
/// another modulus, not as a more or less dissipative one). Masses, the pad and the ballast
/// shear coupling k_w, c_w are not changed. Several variations compose: their factors multiply,
/// and a hanging sleeper has no ballast contact whatever else applies.
/// [`Track::effective_support`](super::Track::effective_support) gives the result per sleeper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SupportVariation {
    /// A stiffness transition (e.g. an embankment meeting a bridge or a slab): the ballast and
    /// subgrade stiffnesses k_b, k_f of the sleepers at x ≥ `x` are scaled by a factor that goes
    /// linearly from 1 at `x` to `factor` at `x + length` and stays `factor` beyond (c_b, c_f
    /// with them). `length` = 0 is a step at `x`.
    Transition {
        /// Where the transition starts, m.
        x: f64,
        /// Its length, m (≥ 0).
        length: f64,
        /// The stiffness factor reached at `x + length` and kept beyond (> 0).
        factor: f64,
    },
    /// A soft spot: the subgrade stiffness k_f of the sleepers within [x, x + length] is scaled
    /// by `factor` (c_f with it).
    SoftSpot {
        /// Where the spot starts, m.
        x: f64,
        /// Its length, m (≥ 0).
        length: f64,
        /// The subgrade stiffness factor within it (> 0; < 1 for a soft spot).
        factor: f64,
    },
    /// A hanging (voided) sleeper: the sleeper nearest `x` has lost its ballast contact
    /// (k_b = c_b = 0; it hangs on the rail by its pad, its ballast mass stays on the
    /// subgrade). `x` must lie on the track (within half a sleeper spacing of its ends); at a
    /// tie the later sleeper is taken.
    HangingSleeper {
        /// Where the sleeper is, m (the nearest sleeper is taken).
        x: f64,
    },
}

impl SupportVariation {
    /// Applies the stiffness factors of this variation to the support `s` of the sleeper at
    /// x_j (a hanging sleeper is applied by [`TrackParams::sleeper_supports`]).
    fn scale(&self, xj: f64, spacing: f64, s: &mut SupportParams) {
        // A sleeper within this of a boundary counts as on it (rounding of x_j = j·d).
        let eps = 1e-9 * spacing;
        match *self {
            SupportVariation::Transition { x, length, factor } => {
                let f = if xj < x - eps {
                    1.0
                } else if xj >= x + length - eps {
                    factor
                } else {
                    1.0 + (factor - 1.0) * ((xj - x) / length).clamp(0.0, 1.0)
                };
                s.k_ballast *= f;
                s.c_ballast *= f;
                s.k_subgrade *= f;
                s.c_subgrade *= f;
            }
            SupportVariation::SoftSpot { x, length, factor } => {
                if (x - eps..=x + length + eps).contains(&xj) {
                    s.k_subgrade *= factor;
                    s.c_subgrade *= factor;
                }
            }
            SupportVariation::HangingSleeper { .. } => {}
        }
    }
}

/// The index of the sleeper nearest x among n sleepers at j·d (the later one at a tie).
fn nearest_sleeper(x: f64, spacing: f64, n: usize) -> usize {
    ((x / spacing).round().max(0.0) as usize).min(n.saturating_sub(1))
}

/// A finite length of track.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackParams {
    /// The rail.
    pub rail: RailParams,
    /// What carries it.
    pub foundation: Foundation,
    /// Track length, m: discrete support, rounded to whole bays (a sleeper at each end).
    pub length: f64,
    /// Rail elements per sleeper bay (discrete support).
    pub elements_per_bay: usize,
    /// Boundary condition of the rail at both ends.
    pub ends: RailEnds,
    /// Changes of the support along the track (discrete support only; empty: every sleeper
    /// has the support of [`Foundation::Discrete`]).
    pub variations: Vec<SupportVariation>,
}

/// Young's modulus of rail steel, Pa (EN 13674-1 gives sections; 210 GPa is the usual value,
/// e.g. Thompson, *Railway Noise and Vibration*, 2009, table 3.1).
pub const E_STEEL: f64 = 2.10e11;
/// Poisson's ratio of rail steel (shear modulus G = E/(2(1 + ν)) = 80.8 GPa).
pub const NU_STEEL: f64 = 0.3;
/// Density of rail steel, kg/m³ (7850; with A below, ρA = 60.21 kg/m as EN 13674-1 lists).
pub const RHO_STEEL: f64 = 7850.0;
/// UIC60 (60E1) cross-section area, m²: 76.70 cm² (EN 13674-1, profile 60E1).
pub const UIC60_AREA: f64 = 76.70e-4;
/// UIC60 (60E1) second moment of area about the horizontal axis, m⁴: 3038.3 cm⁴
/// (EN 13674-1, profile 60E1).
pub const UIC60_I: f64 = 30.383e-6;
/// UIC60 (60E1) mass per metre, kg/m (EN 13674-1, profile 60E1).
pub const UIC60_MASS: f64 = 60.21;
/// Shear coefficient κ of the UIC60 section for vertical bending, 0.4 (Grassie, Gregory,
/// Harrison & Johnson, J. Mech. Eng. Sci. 24 (1982) 77–90; Thompson 2009, table 3.1).
pub const UIC60_KAPPA: f64 = 0.4;

impl RailParams {
    /// UIC60 (60E1) as a Timoshenko beam: EI = 210 GPa × 30.383e-6 m⁴ = 6.380e6 N·m²,
    /// m_r = 60.21 kg/m, κGA = 0.4 × 80.77 GPa × 76.70e-4 m² = 2.478e8 N,
    /// ρI = 7850 × 30.383e-6 = 0.2385 kg·m (sources at [`UIC60_I`], [`UIC60_KAPPA`], …).
    pub fn uic60() -> Self {
        let g = E_STEEL / (2.0 * (1.0 + NU_STEEL));
        Self {
            ei: E_STEEL * UIC60_I,
            mass_per_m: UIC60_MASS,
            kappa_ga: UIC60_KAPPA * g * UIC60_AREA,
            rho_i: RHO_STEEL * UIC60_I,
            theory: BeamTheory::Timoshenko,
        }
    }
}

impl SupportParams {
    /// Concrete monoblock sleepers at d = 0.6 m with the pad, sleeper, ballast and subgrade
    /// values of W. M. Zhai, K. Y. Wang, J. H. Lin, *Modelling and experiment of railway
    /// ballast vibrations*, J. Sound Vib. 270 (2004) 673–683 (as TTB-2D quotes them from that
    /// paper, per rail seat): k_p = 65 MN/m, c_p = 75 kN·s/m, m_s = 125.5 kg (half sleeper),
    /// m_b = 531.4 kg, k_b = 137.75 MN/m, c_b = 58.8 kN·s/m, k_f = 77.5 MN/m,
    /// c_f = 31.15 kN·s/m; ballast shear coupling k_w = 78.4 MN/m, c_w = 80 kN·s/m (Zhai's
    /// typical values, e.g. Zhai, Wang & Cai, Veh. Syst. Dyn. 47 (2009) 1349–1376, table 2 —
    /// quoted from memory in this session and not re-checked against the paper: see
    /// docs/track.md).
    pub fn zhai_2004() -> Self {
        Self {
            spacing: 0.6,
            k_pad: 6.5e7,
            c_pad: 7.5e4,
            m_sleeper: 125.5,
            k_ballast: 137.75e6,
            c_ballast: 5.88e4,
            m_ballast: 531.4,
            k_shear: 7.84e7,
            c_shear: 8.0e4,
            k_subgrade: 77.5e6,
            c_subgrade: 3.115e4,
        }
    }

    /// The static stiffness of one support without shear coupling, N/m: pad, ballast and
    /// subgrade in series, 1/(1/k_p + 1/k_b + 1/k_f).
    pub fn series_stiffness(&self) -> f64 {
        1.0 / (1.0 / self.k_pad + 1.0 / self.k_ballast + 1.0 / self.k_subgrade)
    }
}

impl TrackParams {
    /// UIC60 (Timoshenko) on concrete monoblock sleepers at 0.6 m, Zhai's support values with
    /// the shear-coupled ballast masses ([`SupportParams::zhai_2004`]), 100 m long (167 bays
    /// → 100.2 m), 12 rail elements per bay (the pinned–pinned frequency 0.6 % high: the
    /// linear elements' h² error, docs/track.md), pinned rail ends.
    pub fn uic60_zhai() -> Self {
        Self {
            rail: RailParams::uic60(),
            foundation: Foundation::Discrete(SupportParams::zhai_2004()),
            length: 100.0,
            elements_per_bay: 12,
            ends: RailEnds::Pinned,
            variations: Vec::new(),
        }
    }

    /// TTB-2D's `TrackProp_Zhai_et_al_WithBallastOnBridge` (D. Cantero, TTB-2D, SoftwareX 20
    /// (2022) 101253; values from Zhai et al. 2004): both rails as one Euler–Bernoulli beam,
    /// E = 2.059e11 Pa, I = 2 × 3.217e-5 m⁴, m_r = 2 × 60.64 kg/m; pad 65 MN/m, 75 kN·s/m;
    /// sleepers 2 × 125.5 kg at 0.6 m; ballast 531.4 kg, 137.75 MN/m, 58.8 kN·s/m; subgrade
    /// ("SubBallast") 77.5 MN/m, 31.15 kN·s/m; no shear coupling. On the bridge the same
    /// ballast sits on the deck (phase 2). TTB-2D's rail damping of 0.1 % is not modelled
    /// here. κGA and ρI are those of two UIC60 rails (used only if `theory` is switched to
    /// Timoshenko).
    pub fn ttb2d_zhai() -> Self {
        let uic = RailParams::uic60();
        Self {
            rail: RailParams {
                ei: 2.059e11 * 2.0 * 3.217e-5,
                mass_per_m: 2.0 * 60.64,
                kappa_ga: 2.0 * uic.kappa_ga,
                rho_i: 2.0 * uic.rho_i,
                theory: BeamTheory::EulerBernoulli,
            },
            foundation: Foundation::Discrete(SupportParams {
                spacing: 0.6,
                k_pad: 6.5e7,
                c_pad: 7.5e4,
                m_sleeper: 2.0 * 125.5,
                k_ballast: 137.75e6,
                c_ballast: 5.88e4,
                m_ballast: 531.4,
                k_shear: 0.0,
                c_shear: 0.0,
                k_subgrade: 77.5e6,
                c_subgrade: 3.115e4,
            }),
            length: 100.0,
            elements_per_bay: 12,
            ends: RailEnds::Pinned,
            variations: Vec::new(),
        }
    }

    /// The same track as one beam for both rails, as a 2-D vehicle model that carries a whole
    /// wheelset load sees it: rail EI, ρA, κGA, ρI and every support constant doubled (the
    /// rail seats of both rails side by side; a load F on it deflects it as F/2 deflects one
    /// rail). TTB-2D's preset is already given that way.
    pub fn both_rails(mut self) -> Self {
        let r = &mut self.rail;
        r.ei *= 2.0;
        r.mass_per_m *= 2.0;
        r.kappa_ga *= 2.0;
        r.rho_i *= 2.0;
        match &mut self.foundation {
            Foundation::Discrete(s) => {
                for v in [
                    &mut s.k_pad,
                    &mut s.c_pad,
                    &mut s.m_sleeper,
                    &mut s.k_ballast,
                    &mut s.c_ballast,
                    &mut s.m_ballast,
                    &mut s.k_shear,
                    &mut s.c_shear,
                    &mut s.k_subgrade,
                    &mut s.c_subgrade,
                ] {
                    *v *= 2.0;
                }
            }
            Foundation::Winkler {
                k_per_m, c_per_m, ..
            } => {
                *k_per_m *= 2.0;
                *c_per_m *= 2.0;
            }
        }
        self
    }

    /// The effective support of every sleeper, j = 0 … N (at x_j = j·d), with the
    /// [`variations`](Self::variations) applied in order (empty on a Winkler foundation).
    /// Hanging sleepers are applied last, so they have no ballast contact whatever else
    /// applies.
    pub(crate) fn sleeper_supports(&self) -> Vec<SupportParams> {
        let Foundation::Discrete(base) = &self.foundation else {
            return Vec::new();
        };
        let d = base.spacing;
        let n = (self.length / d).round() as usize + 1;
        let mut out: Vec<SupportParams> = (0..n)
            .map(|j| {
                let mut s = base.clone();
                for v in &self.variations {
                    v.scale(j as f64 * d, d, &mut s);
                }
                s
            })
            .collect();
        for v in &self.variations {
            if let SupportVariation::HangingSleeper { x } = *v {
                let s = &mut out[nearest_sleeper(x, d, n)];
                s.k_ballast = 0.0;
                s.c_ballast = 0.0;
            }
        }
        out
    }

    /// Checks every constant; the error names the parameter and the rejected value.
    pub fn validate(&self) -> Result<(), ParamError> {
        let r = &self.rail;
        positive("rail.ei", r.ei)?;
        positive("rail.mass_per_m", r.mass_per_m)?;
        if r.theory == BeamTheory::Timoshenko {
            positive("rail.kappa_ga", r.kappa_ga)?;
            non_negative("rail.rho_i", r.rho_i)?;
        }
        positive("length", self.length)?;
        match &self.foundation {
            Foundation::Discrete(s) => {
                positive("spacing", s.spacing)?;
                for (name, v) in [
                    ("k_pad", s.k_pad),
                    ("m_sleeper", s.m_sleeper),
                    ("k_ballast", s.k_ballast),
                    ("m_ballast", s.m_ballast),
                    ("k_subgrade", s.k_subgrade),
                ] {
                    positive(name, v)?;
                }
                for (name, v) in [
                    ("c_pad", s.c_pad),
                    ("c_ballast", s.c_ballast),
                    ("k_shear", s.k_shear),
                    ("c_shear", s.c_shear),
                    ("c_subgrade", s.c_subgrade),
                ] {
                    non_negative(name, v)?;
                }
                if self.elements_per_bay == 0 || self.elements_per_bay > 64 {
                    return Err(invalid(
                        "elements_per_bay",
                        self.elements_per_bay as f64,
                        "the rail needs 1 … 64 elements per sleeper bay",
                    ));
                }
                let bays = (self.length / s.spacing).round();
                if !(2.0..=100_000.0).contains(&bays) {
                    return Err(invalid(
                        "length",
                        self.length,
                        "the track must span 2 … 100000 sleeper bays",
                    ));
                }
                for (i, v) in self.variations.iter().enumerate() {
                    validate_variation(i, v, s.spacing, bays * s.spacing)?;
                }
            }
            Foundation::Winkler {
                k_per_m,
                c_per_m,
                element_length,
            } => {
                if !self.variations.is_empty() {
                    return Err(invalid(
                        "variations",
                        self.variations.len() as f64,
                        "support variations need discrete supports (sleepers)",
                    ));
                }
                positive("k_per_m", *k_per_m)?;
                non_negative("c_per_m", *c_per_m)?;
                positive("element_length", *element_length)?;
                let n = (self.length / element_length).round();
                if !(2.0..=1_000_000.0).contains(&n) {
                    return Err(invalid(
                        "element_length",
                        *element_length,
                        "the rail must have 2 … 1e6 elements over its length",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Checks the variation `i` on a track of sleepers at `spacing` from 0 to `track_length`.
fn validate_variation(
    i: usize,
    v: &SupportVariation,
    spacing: f64,
    track_length: f64,
) -> Result<(), ParamError> {
    let name = |field: &str| format!("variations[{i}].{field}");
    let finite = |field: &str, x: f64| {
        if x.is_finite() {
            Ok(())
        } else {
            Err(invalid(&name(field), x, "must be a finite number"))
        }
    };
    match *v {
        SupportVariation::Transition { x, length, factor }
        | SupportVariation::SoftSpot { x, length, factor } => {
            finite("x", x)?;
            non_negative(&name("length"), length)?;
            positive(&name("factor"), factor)?;
        }
        SupportVariation::HangingSleeper { x } => {
            finite("x", x)?;
            if !(-0.5 * spacing..=track_length + 0.5 * spacing).contains(&x) {
                return Err(invalid(
                    &name("x"),
                    x,
                    "a hanging sleeper must lie on the track (0 … its length, within half a \
                     sleeper spacing)",
                ));
            }
        }
    }
    Ok(())
}

fn invalid(name: &str, value: f64, reason: &str) -> ParamError {
    ParamError::Invalid {
        name: name.into(),
        value,
        reason: reason.into(),
    }
}

fn positive(name: &str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(name, v, "must be a positive finite number"))
    }
}

fn non_negative(name: &str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(invalid(name, v, "must be a finite number >= 0"))
    }
}
