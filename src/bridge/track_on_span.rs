//! The track on and beside a span under moving loads: the track and deck of the monolithic
//! reference ([`super::tracked`]) without the vehicles, the wheels' loads given as forces on
//! the rail. This is RailBridge's track layer (`track_layer = 1`).
//!
//! # The system
//! [`TrackOnSpan`] holds the track ([`crate::track::Track`]: the rail on Zhai's support chain
//! under every sleeper) laid over the approaches and the span, and the span's modes
//! ([`super::Bridge`], modal mass μL/2): on the span the base spring of each sleeper's support
//! chain ends on the deck ([`OnDeck`]), whose displacement there is u_i = Σ φₙ(x_i)·qₙ; off it
//! on the ground. The coordinates are [track | deck modes], the matrices banded for the track
//! with the deck's modes as a border (module docs of [`super::tracked`]). A load F at x along
//! the span (x from the left abutment, so x < 0 on the left approach) enters through the rail's
//! shape functions at x_A + x, x_A the abutment's place on the track.
//!
//! # Stepping
//! [`TrackOnSpanStepper`] takes Newmark's average-acceleration rule (second order,
//! unconditionally stable, no numerical damping) with S₀ = K + (2/h)C + (4/h²)M factorised
//! once through the deck's Schur complement: the monolithic reference's step with the
//! vehicles' contact terms left out.

use super::{Bridge, BridgeParams};
use crate::params::ParamError;
use crate::track::banded::{Banded, BandedCholesky};
use crate::track::wheelsets::Wheelsets;
use crate::track::{Foundation, Track, TrackParams};
use nalgebra::{DMatrix, DVector};

/// How the support chain of a sleeper on the span meets the deck.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OnDeck {
    /// The ballast rests on the deck itself (a ballasted deck, TTB-2D's
    /// `WithBallastOnBridge`): the ballast mass moves with the deck — joined to it by a spring
    /// [`RIGID_BALLAST_FACTOR`] times the pad and ballast springs, and no subgrade spring —
    /// so the sleeper rides on k_b, c_b on the deck. The support stiffens at the abutments
    /// (pad and ballast in series, against pad, ballast and subgrade on the approaches).
    Ballast,
    /// The whole chain, the subgrade spring k_f, c_f ending on the deck (a ballast bed on a
    /// resilient layer).
    Subgrade,
}

/// The spring that holds a ballast mass to the deck under [`OnDeck::Ballast`], as a
/// multiple of k_p + k_b: its mode (ballast mass on it, tens of kHz) is far above anything
/// the passage excites, and a factor of ten more changes no figure by more than 1e-4
/// (`tests/integration/track_layer.rs`).
pub const RIGID_BALLAST_FACTOR: f64 = 1e3;

/// One row of a border: a ballast coordinate and its entry for each deck mode.
pub(super) type BorderRow = (usize, Vec<f64>);

/// A symmetric matrix over [track | deck]: banded track block, a border between the ballast
/// masses of the span and the deck's modes, and a dense deck block.
pub(super) struct Bordered {
    pub(super) track: Banded<f64>,
    /// (ballast coordinate, entry for each mode).
    pub(super) border: Vec<BorderRow>,
    pub(super) deck: DMatrix<f64>,
}

impl Bordered {
    pub(super) fn combine(parts: &[(f64, &Bordered)]) -> Bordered {
        let tracks: Vec<(f64, &Banded<f64>)> = parts.iter().map(|(w, b)| (*w, &b.track)).collect();
        let mut border = parts[0].1.border.clone();
        for (i, row) in border.iter_mut().enumerate() {
            for (n, v) in row.1.iter_mut().enumerate() {
                *v = parts.iter().map(|(w, b)| w * b.border[i].1[n]).sum();
            }
        }
        let mut deck = parts[0].1.deck.clone() * 0.0;
        for (w, b) in parts {
            deck += &b.deck * *w;
        }
        Bordered {
            track: Banded::combine(&tracks),
            border,
            deck,
        }
    }

    /// y = A·x over [track | deck].
    pub(super) fn mul(&self, x: &[f64], y: &mut [f64]) {
        let nt = self.track.size();
        let (xt, xd) = x.split_at(nt);
        let (yt, yd) = y.split_at_mut(nt);
        self.track.mul(xt, yt);
        for (j, v) in yd.iter_mut().enumerate() {
            *v = (0..xd.len()).map(|m| self.deck[(j, m)] * xd[m]).sum();
        }
        for (i, row) in &self.border {
            for (n, b) in row.iter().enumerate() {
                yt[*i] += b * xd[n];
                yd[n] += b * xt[*i];
            }
        }
    }

    /// y = A·x + B·z − C·w over [track | deck] (A = self; the track blocks in one pass).
    pub(super) fn mul_add_pair_sub(
        &self,
        x: &[f64],
        (b, z): (&Bordered, &[f64]),
        (c, w): (&Bordered, &[f64]),
        y: &mut [f64],
    ) {
        let nt = self.track.size();
        let (yt, yd) = y.split_at_mut(nt);
        self.track
            .mul_add_pair_sub(&x[..nt], (&b.track, &z[..nt]), (&c.track, &w[..nt]), yt);
        yd.fill(0.0);
        for (mat, v, sign) in [(self, x, 1.0), (b, z, 1.0), (c, w, -1.0)] {
            let vd = &v[nt..];
            for (j, out) in yd.iter_mut().enumerate() {
                let s: f64 = (0..vd.len()).map(|m| mat.deck[(j, m)] * vd[m]).sum();
                *out += sign * s;
            }
            for (i, row) in &mat.border {
                for (n, bv) in row.iter().enumerate() {
                    yt[*i] += sign * bv * vd[n];
                    yd[n] += sign * bv * v[*i];
                }
            }
        }
    }

    /// The factors of the matrix through the deck's Schur complement (the track block is
    /// symmetric positive definite: Cholesky).
    pub(super) fn factor(&self) -> Option<BorderedLu> {
        let lu = self.track.cholesky()?;
        let (nt, nb) = (self.track.size(), self.deck.nrows());
        // Z = A⁻¹B, one column per mode.
        let mut z = vec![0.0; nt * nb];
        for n in 0..nb {
            let col = &mut z[n * nt..(n + 1) * nt];
            for (i, row) in &self.border {
                col[*i] += row[n];
            }
            lu.solve(col);
        }
        let mut schur = self.deck.clone();
        for (i, row) in &self.border {
            for (n, b) in row.iter().enumerate() {
                for m in 0..nb {
                    schur[(n, m)] -= b * z[m * nt + i];
                }
            }
        }
        let schur = schur.lu();
        schur.is_invertible().then_some(BorderedLu {
            lu,
            z,
            border: self.border.clone(),
            schur,
            nt,
        })
    }
}

/// The factors of a [`Bordered`] matrix.
pub(super) struct BorderedLu {
    lu: BandedCholesky,
    z: Vec<f64>,
    border: Vec<BorderRow>,
    schur: nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
    nt: usize,
}

impl BorderedLu {
    /// x ← A⁻¹x over [track | deck].
    pub(super) fn solve(&self, x: &mut [f64]) {
        let mut r = DVector::zeros(x.len() - self.nt);
        self.solve_in(x, &mut r);
    }

    /// [`BorderedLu::solve`] with the deck's work space `r` (one entry per mode): no
    /// allocation.
    pub(super) fn solve_in(&self, x: &mut [f64], r: &mut DVector<f64>) {
        let nt = self.nt;
        let (xt, xd) = x.split_at_mut(nt);
        self.lu.solve(xt);
        r.copy_from_slice(xd);
        for (i, row) in &self.border {
            for (n, b) in row.iter().enumerate() {
                r[n] -= b * xt[*i];
            }
        }
        self.schur.solve_mut(r);
        for (n, q) in r.iter().enumerate() {
            for (xi, zi) in xt.iter_mut().zip(&self.z[n * nt..(n + 1) * nt]) {
                *xi -= zi * q;
            }
        }
        xd.copy_from_slice(r.as_slice());
    }
}

/// The deck's dense blocks and the borders being assembled.
struct DeckCoupling<'a> {
    k: &'a mut DMatrix<f64>,
    c: &'a mut DMatrix<f64>,
    bk: &'a mut Vec<BorderRow>,
    bc: &'a mut Vec<BorderRow>,
}

impl DeckCoupling<'_> {
    /// A spring k and damper c on z_b − φᵀq (z_b the ballast coordinate `ballast`, q the
    /// deck's modes): −k·φ on the ballast's border row, k·φφᵀ on the deck.
    fn spring(&mut self, ballast: usize, phi: &[f64], k: f64, c: f64) {
        let nb = phi.len();
        for n in 0..nb {
            for m in 0..nb {
                self.k[(n, m)] += k * phi[n] * phi[m];
                self.c[(n, m)] += c * phi[n] * phi[m];
            }
        }
        self.bk
            .push((ballast, phi.iter().map(|f| -k * f).collect()));
        self.bc
            .push((ballast, phi.iter().map(|f| -c * f).collect()));
    }
}

/// The track over the approaches and the span, and the span's modes (module docs).
pub struct TrackOnSpan {
    pub(super) track: Track,
    pub(super) bridge: Bridge,
    /// Stiffness, damping and mass over [track | deck].
    pub(super) k: Bordered,
    pub(super) c: Bordered,
    pub(super) m: Bordered,
    /// x_A — position along the track of the left abutment, m.
    pub(super) abutment: f64,
    /// The factors of K, for static states.
    pub(super) k_lu: BorderedLu,
}

impl TrackOnSpan {
    /// The track `tp` with the span `bp` under it from x_A = `abutment` (m along the track) to
    /// x_A + L, the ballast on the span meeting the deck as `on_deck` says.
    ///
    /// Errors: invalid bridge or track parameters, or a track without discrete supports.
    pub fn new(
        bp: &BridgeParams,
        tp: &TrackParams,
        abutment: f64,
        on_deck: OnDeck,
    ) -> Result<Self, ParamError> {
        let bridge = Bridge::new(bp)?;
        let track = Track::new(tp)?;
        let Foundation::Discrete(sp) = &tp.foundation else {
            return Err(ParamError::Invalid {
                name: "foundation".into(),
                value: 0.0,
                reason: "the track layer needs discrete supports".into(),
            });
        };
        // Deck: modal mass μL/2, the subgrade of each sleeper on the span between its ballast
        // mass and the deck.
        let nb = bridge.n_modes();
        let mm = bp.mu * bp.l / 2.0;
        let (mut kd, mut cd) = (DMatrix::zeros(nb, nb), DMatrix::zeros(nb, nb));
        let md = DMatrix::from_diagonal_element(nb, nb, mm);
        for (n, w) in bridge.omega().iter().enumerate() {
            kd[(n, n)] = mm * w * w;
            cd[(n, n)] = mm * 2.0 * bp.zeta * w;
        }
        let (mut bk, mut bc): (Vec<BorderRow>, Vec<BorderRow>) = (Vec::new(), Vec::new());
        // φ(x_i) of each support's base: the deck's modes on the span, nothing off it.
        let base: Vec<Option<Vec<f64>>> = track
            .supports()
            .iter()
            .map(|sup| {
                let xb = sup.x - abutment;
                (xb > 0.0 && xb < bp.l).then(|| (1..=nb).map(|n| bridge.shape(n, xb)).collect())
            })
            .collect();
        let sups = track.supports();
        let (mut kt, mut ct) = (track.stiffness().clone(), track.damping().clone());
        for (i, sup) in sups.iter().enumerate() {
            // This sleeper's own support constants (the track's variations applied).
            let si = track.effective_support(i);
            if let Some(phi) = &base[i] {
                // The base spring: this sleeper's subgrade, or the stiff joint of a ballast
                // mass to the deck (sized on the uniform support, so that a hanging sleeper
                // or a transition does not change that numerical device).
                let (k_base, c_base) = match on_deck {
                    OnDeck::Subgrade => (si.k_subgrade, si.c_subgrade),
                    OnDeck::Ballast => (RIGID_BALLAST_FACTOR * (sp.k_pad + sp.k_ballast), 0.0),
                };
                // The track's own matrices hold the subgrade to the ground; on the span the
                // base spring goes to the deck instead.
                kt.add(sup.ballast, sup.ballast, k_base - si.k_subgrade);
                ct.add(sup.ballast, sup.ballast, c_base - si.c_subgrade);
                let mut deck = DeckCoupling {
                    k: &mut kd,
                    c: &mut cd,
                    bk: &mut bk,
                    bc: &mut bc,
                };
                deck.spring(sup.ballast, phi, k_base, c_base);
            }
            // Zhai's shear coupling acts on the ballast masses' motion relative to their bases,
            // (z_b,i − u_i) − (z_b,i+1 − u_i+1): a ballast bed that moves with a bending deck
            // shears nothing, and none is carried over the abutment.
            let Some(next) = sups.get(i + 1) else {
                continue;
            };
            if base[i].is_none() && base[i + 1].is_none() {
                continue;
            }
            let zero = vec![0.0; nb];
            let (a, b) = (
                base[i].as_deref().unwrap_or(&zero),
                base[i + 1].as_deref().unwrap_or(&zero),
            );
            let g: Vec<f64> = a.iter().zip(b).map(|(a, b)| a - b).collect();
            // Sleeper i's k_w, c_w, as the track's assembly takes them.
            if si.k_shear > 0.0 || si.c_shear > 0.0 {
                // Δ = z_b,i − z_b,i+1 − gᵀq: −k·g on ballast i and k·ggᵀ on the deck (as a
                // spring on z_b,i − gᵀq), +k·g on ballast i+1.
                let mut deck = DeckCoupling {
                    k: &mut kd,
                    c: &mut cd,
                    bk: &mut bk,
                    bc: &mut bc,
                };
                deck.spring(sup.ballast, &g, si.k_shear, si.c_shear);
                bk.push((next.ballast, g.iter().map(|v| si.k_shear * v).collect()));
                bc.push((next.ballast, g.iter().map(|v| si.c_shear * v).collect()));
            }
        }
        let zero_border: Vec<BorderRow> =
            bk.iter().map(|(i, r)| (*i, vec![0.0; r.len()])).collect();
        let k = Bordered {
            track: kt,
            border: bk,
            deck: kd,
        };
        let k_lu = k.factor().ok_or_else(|| ParamError::Invalid {
            name: "stiffness".into(),
            value: 0.0,
            reason: "the static stiffness of the track and the span could not be factorised".into(),
        })?;
        Ok(TrackOnSpan {
            k,
            k_lu,
            c: Bordered {
                track: ct,
                border: bc,
                deck: cd,
            },
            m: Bordered {
                track: track.mass().clone(),
                border: zero_border,
                deck: md,
            },
            track,
            bridge,
            abutment,
        })
    }

    /// The track `tp` laid symmetrically about the span, `approach` (m) of it beyond each
    /// abutment rounded up to whole bays, with a sleeper at midspan (so the sleepers lie
    /// symmetrically on the span); the ballast on the deck ([`OnDeck::Ballast`]).
    /// `tp.length` is replaced; its variations keep their places along the laid track.
    pub fn laid(bp: &BridgeParams, tp: &TrackParams, approach: f64) -> Result<Self, ParamError> {
        let Foundation::Discrete(s) = &tp.foundation else {
            return Err(ParamError::Invalid {
                name: "foundation".into(),
                value: 0.0,
                reason: "the track layer needs discrete supports".into(),
            });
        };
        if !(approach.is_finite() && approach >= 0.0) {
            return Err(ParamError::Invalid {
                name: "approach".into(),
                value: approach,
                reason: "the track beyond each abutment must be a length of 0 m or more".into(),
            });
        }
        let half = ((bp.l / 2.0 + approach) / s.spacing).ceil();
        let laid = TrackParams {
            length: 2.0 * half * s.spacing,
            ..tp.clone()
        };
        Self::new(bp, &laid, half * s.spacing - bp.l / 2.0, OnDeck::Ballast)
    }

    /// The track.
    pub fn track(&self) -> &Track {
        &self.track
    }

    /// The span.
    pub fn bridge(&self) -> &Bridge {
        &self.bridge
    }

    /// x_A — position of the left abutment along the track, m.
    pub fn abutment(&self) -> f64 {
        self.abutment
    }

    /// Number of coordinates: the track's, then one per deck mode.
    pub fn dof(&self) -> usize {
        self.track.dof() + self.bridge.n_modes()
    }

    /// The rail's displacement w at x (m along the span, from the left abutment) of the
    /// coordinates `y` (0 off the modelled track), m.
    pub fn rail_z(&self, y: &[f64], x: f64) -> f64 {
        self.track.rail_z(&y[..self.track.dof()], self.abutment + x)
    }

    /// The deck's modal coordinates of `y` (or of its rates), one per mode.
    pub fn deck<'a>(&self, y: &'a [f64]) -> &'a [f64] {
        &y[self.track.dof()..]
    }

    /// The rail's static displacement under each of the downward loads (x along the span, F),
    /// m: the start values of a vehicle's `rail_z` in the coupled static equilibrium.
    pub fn static_rail_z(&self, loads: &[(f64, f64)]) -> Vec<f64> {
        let mut y = vec![0.0; self.dof()];
        self.add_loads(loads, &mut y);
        self.static_solve(&mut y);
        loads.iter().map(|&(x, _)| self.rail_z(&y, x)).collect()
    }

    /// Adds the generalised forces of the downward loads (x along the span, F) to `f`.
    pub fn add_loads(&self, loads: &[(f64, f64)], f: &mut [f64]) {
        for &(x, force) in loads {
            for (dof, n) in self.track.rail_shape(self.abutment + x) {
                f[dof] -= force * n;
            }
        }
    }
}

impl TrackOnSpan {
    /// f ← K⁻¹f: the static displacement under the generalised forces f.
    pub fn static_solve(&self, f: &mut [f64]) {
        self.k_lu.solve(f);
    }
}

/// The response of a [`TrackOnSpan`] in time under moving loads: Newmark's
/// average-acceleration rule on [track | deck] (module docs).
pub struct TrackOnSpanStepper {
    /// The step, s.
    pub(crate) h: f64,
    lu: BorderedLu,
    /// y: the track's coordinates, then the deck's modal ones (m, rad).
    pub y: Vec<f64>,
    /// ẏ.
    pub v: Vec<f64>,
    /// ÿ.
    pub a: Vec<f64>,
    w1: Vec<f64>,
    rhs: Vec<f64>,
    /// The deck's work space of a solve.
    deck_work: DVector<f64>,
}

impl TrackOnSpanStepper {
    fn effective(span: &TrackOnSpan, h: f64) -> Result<BorderedLu, ParamError> {
        let invalid = |reason: &str| ParamError::Invalid {
            name: "h".into(),
            value: h,
            reason: reason.into(),
        };
        if !(h.is_finite() && h > 0.0) {
            return Err(invalid(
                "the step must be a positive finite number of seconds",
            ));
        }
        Bordered::combine(&[(1.0, &span.k), (2.0 / h, &span.c), (4.0 / (h * h), &span.m)])
            .factor()
            .ok_or_else(|| invalid("the effective stiffness could not be factorised"))
    }

    /// The stepper with step h (s), at rest in the static deflection under `loads` (x along
    /// the span, F).
    pub fn new(span: &TrackOnSpan, h: f64, loads: &[(f64, f64)]) -> Result<Self, ParamError> {
        let lu = Self::effective(span, h)?;
        let n = span.dof();
        let mut y = vec![0.0; n];
        span.add_loads(loads, &mut y);
        span.static_solve(&mut y);
        Ok(Self {
            h,
            lu,
            y,
            v: vec![0.0; n],
            a: vec![0.0; n],
            w1: vec![0.0; n],
            rhs: vec![0.0; n],
            deck_work: DVector::zeros(span.bridge.n_modes()),
        })
    }

    /// Puts the state at rest in the static deflection under `loads` (x along the span, F).
    pub fn set_static(&mut self, span: &TrackOnSpan, loads: &[(f64, f64)]) {
        self.y.fill(0.0);
        span.add_loads(loads, &mut self.y);
        span.static_solve(&mut self.y);
        self.v.fill(0.0);
        self.a.fill(0.0);
    }

    /// The step h, s.
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// The same state with the step h instead (only S₀ is factorised again).
    pub fn with_step(&self, span: &TrackOnSpan, h: f64) -> Result<Self, ParamError> {
        Ok(Self {
            h,
            lu: Self::effective(span, h)?,
            y: self.y.clone(),
            v: self.v.clone(),
            a: self.a.clone(),
            w1: self.w1.clone(),
            rhs: self.rhs.clone(),
            deck_work: self.deck_work.clone(),
        })
    }

    /// Advances one step with the wheelsets `wheels` on the rail (solved together with the
    /// track, [`crate::track::wheelsets`]), at the step's end at `x` (along the span), pushed
    /// by `push` (N, down) on the irregularities `eta` (m). No allocation.
    pub fn step_wheels(
        &mut self,
        span: &TrackOnSpan,
        wheels: &mut Wheelsets,
        x: &[f64],
        push: &[f64],
        eta: &[f64],
    ) {
        self.own_rhs(span);
        let (lu, work) = (&self.lu, &mut self.deck_work);
        let mut solve = |v: &mut [f64]| lu.solve_in(v, work);
        let track = &span.track;
        let shape = |xs: f64| track.rail_shape(span.abutment + xs);
        wheels.step(
            self.h,
            shape,
            x,
            push,
            eta,
            &self.y,
            &mut self.rhs,
            &mut solve,
        );
        self.advance();
    }

    /// Advances one step to the loads `loads_next` (x along the span, F) at its end (no
    /// allocation). The step is solved for the increment, S₀·Δy = f₁ − K·y + C·ẏ +
    /// M·((4/h)·ẏ + ÿ) (the average-acceleration rule, rearranged): with the new state
    /// y + Δy, ÿ₁ = (4/h²)·Δy − (4/h)·ẏ − ÿ carries no cancellation of y's digits, so a
    /// step much shorter than the rest (a master's last one, to its stop time) gives
    /// accelerations as accurate as any other.
    pub fn step(&mut self, span: &TrackOnSpan, loads_next: &[(f64, f64)]) {
        self.own_rhs(span);
        span.add_loads(loads_next, &mut self.rhs);
        self.lu.solve_in(&mut self.rhs, &mut self.deck_work);
        self.advance();
    }

    /// `rhs` ← −K·y + C·ẏ + M·((4/h)·ẏ + ÿ): the increment's right-hand side without loads.
    fn own_rhs(&mut self, span: &TrackOnSpan) {
        let h = self.h;
        for i in 0..self.y.len() {
            self.w1[i] = 4.0 / h * self.v[i] + self.a[i];
        }
        span.m.mul_add_pair_sub(
            &self.w1,
            (&span.c, &self.v),
            (&span.k, &self.y),
            &mut self.rhs,
        );
    }

    /// y, ẏ, ÿ from the increment Δy in `rhs`.
    fn advance(&mut self) {
        let h = self.h;
        let (c1, c2) = (4.0 / (h * h), 2.0 / h);
        for i in 0..self.y.len() {
            let dy = self.rhs[i];
            let v1 = c2 * dy - self.v[i];
            self.a[i] = c1 * dy - 4.0 / h * self.v[i] - self.a[i];
            self.v[i] = v1;
            self.y[i] += dy;
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::bridge::analytic::moving_force_midspan_z;
    use crate::track::{BeamTheory, MovingLoadStepper, RailEnds, RailParams, SupportParams};

    /// A track of stiff supports at 0.1 m under a rail of bending stiffness `ei`, the ballast
    /// masses coupled in shear by `k_shear`.
    pub(crate) fn stiff_track(ei: f64, k_shear: f64) -> TrackParams {
        TrackParams {
            rail: RailParams {
                ei,
                mass_per_m: 1.0,
                kappa_ga: 1.0,
                rho_i: 0.0,
                theory: BeamTheory::EulerBernoulli,
            },
            foundation: Foundation::Discrete(SupportParams {
                spacing: 0.1,
                k_pad: 1e12,
                c_pad: 0.0,
                m_sleeper: 0.01,
                k_ballast: 1e12,
                c_ballast: 0.0,
                m_ballast: 0.01,
                k_shear,
                c_shear: 0.0,
                k_subgrade: 1e12,
                c_subgrade: 0.0,
            }),
            length: 60.0,
            elements_per_bay: 2,
            ends: RailEnds::Pinned,
            variations: Vec::new(),
        }
    }

    /// A load crossing the span through a limp rail on stiff supports moves the deck as the
    /// closed-form response of the bare span to a moving constant force (Frýba, the same
    /// modes): the track layer hands the span its load without adding or losing any.
    #[test]
    fn a_limp_rail_hands_the_span_the_bare_moving_load_response() {
        let bp = BridgeParams::default();
        let span = TrackOnSpan::new(&bp, &stiff_track(1e3, 0.0), 17.5, OnDeck::Subgrade).unwrap();
        let (p, v, h) = (1e5, 30.0, 1e-4);
        let x0 = -3.0;
        let mut st = TrackOnSpanStepper::new(&span, h, &[(x0, p)]).unwrap();
        let n = ((bp.l + 6.0) / v / h) as usize;
        let (mut worst, mut peak) = (0.0_f64, 0.0_f64);
        let mut interleaved = vec![0.0; 2 * bp.n_modes];
        for k in 1..=n {
            let t = k as f64 * h;
            st.step(&span, &[(x0 + v * t, p)]);
            for (i, q) in span.deck(&st.y).iter().enumerate() {
                interleaved[2 * i] = *q;
            }
            let z = span.bridge().displacement(&interleaved, bp.l / 2.0);
            let exact = moving_force_midspan_z(&bp, p, v, t + x0 / v, bp.n_modes);
            worst = worst.max((z - exact).abs());
            peak = peak.max(exact.abs());
        }
        println!("midspan: worst difference {worst:.3e} m of a {peak:.4e}-m peak");
        assert!(worst < 1e-3 * peak, "{worst:e} of {peak:e}");
    }

    /// On a span too stiff to move, the track with its subgrade on the deck responds as the
    /// plain track on the ground ([`MovingLoadStepper`], assembled and stepped on its own):
    /// the deck border and its Schur complement change nothing.
    #[test]
    fn on_a_rigid_span_the_track_moves_as_on_the_ground() {
        let bp = BridgeParams {
            ei: 3e18,
            ..BridgeParams::default()
        };
        let tp = TrackParams {
            length: 60.0,
            elements_per_bay: 4,
            ..TrackParams::ttb2d_zhai()
        };
        let abutment = 17.5;
        let span = TrackOnSpan::new(&bp, &tp, abutment, OnDeck::Subgrade).unwrap();
        let track = Track::new(&tp).unwrap();
        let (p, v, h) = (1e5, 50.0, 2e-5);
        let x0 = -10.0;
        let mut on_span = TrackOnSpanStepper::new(&span, h, &[(x0, p)]).unwrap();
        let mut ground = MovingLoadStepper::new(&track, h, &[(abutment + x0, p)]).unwrap();
        let (mut worst, mut peak) = (0.0_f64, 0.0_f64);
        for k in 1..=((bp.l + 20.0) / v / h) as usize {
            let x = x0 + v * k as f64 * h;
            on_span.step(&span, &[(x, p)]);
            ground.step(&track, &[(abutment + x, p)]);
            let (a, b) = (
                span.rail_z(&on_span.y, x),
                track.rail_z(&ground.q, abutment + x),
            );
            worst = worst.max((a - b).abs());
            peak = peak.max(b.abs());
        }
        println!("rail under the load: worst difference {worst:.3e} m of {peak:.4e} m");
        assert!(worst < 1e-6 * peak, "{worst:e} of {peak:e}");
    }

    /// A step 10⁻⁷ of the others (a master's last step to its stop time) leaves the state's
    /// accelerations where they were: the increment form keeps them free of rounding.
    #[test]
    fn a_tiny_last_step_keeps_the_accelerations() {
        let bp = BridgeParams::default();
        let tp = TrackParams {
            elements_per_bay: 4,
            ..TrackParams::uic60_zhai().both_rails()
        };
        let span = TrackOnSpan::laid(&bp, &tp, 10.0).unwrap();
        let (p, v, h) = (1e5, 50.0, 1e-5);
        let mut st = TrackOnSpanStepper::new(&span, h, &[(5.0, p)]).unwrap();
        for k in 1..=2000 {
            st.step(&span, &[(5.0 + v * k as f64 * h, p)]);
        }
        let (t, tiny) = (2000.0 * h, 1e-12);
        let before = st.a.clone();
        let mut st = st.with_step(&span, tiny).unwrap();
        st.step(&span, &[(5.0 + v * (t + tiny), p)]);
        let scale = before.iter().fold(0.0_f64, |m, a| m.max(a.abs()));
        let worst =
            st.a.iter()
                .zip(&before)
                .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        println!("a 1e-12-s step changes the accelerations by {worst:.2e} of {scale:.2e} m/s²");
        assert!(worst < 1e-5 * scale, "{worst:e} of {scale:e}");
    }

    /// The fused product of the step, M·x + C·z − K·w over [track | deck] with the borders,
    /// against three separate products.
    #[test]
    fn the_fused_product_is_the_three_products() {
        let bp = BridgeParams::default();
        let tp = TrackParams {
            elements_per_bay: 2,
            ..TrackParams::uic60_zhai().both_rails()
        };
        let span = TrackOnSpan::laid(&bp, &tp, 5.0).unwrap();
        let n = span.dof();
        let vec = |k: usize| -> Vec<f64> {
            (0..n)
                .map(|i| ((i * 7 + k * 13) % 17) as f64 - 8.0)
                .collect()
        };
        let (x, z, w) = (vec(1), vec(2), vec(3));
        let (mut a, mut b, mut c, mut fused) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        span.m.mul(&x, &mut a);
        span.c.mul(&z, &mut b);
        span.k.mul(&w, &mut c);
        span.m
            .mul_add_pair_sub(&x, (&span.c, &z), (&span.k, &w), &mut fused);
        let scale = c.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        for i in 0..n {
            let d = (fused[i] - (a[i] + b[i] - c[i])).abs();
            assert!(d < 1e-12 * scale, "{i}: {d:e} of {scale:e}");
        }
    }

    #[test]
    fn the_laid_track_puts_a_sleeper_at_midspan_and_refuses_a_negative_approach() {
        let bp = BridgeParams::default();
        let tp = TrackParams {
            elements_per_bay: 2,
            ..TrackParams::ttb2d_zhai()
        };
        let span = TrackOnSpan::laid(&bp, &tp, 30.0).unwrap();
        let mid = span.abutment() + bp.l / 2.0;
        assert!(span
            .track()
            .supports()
            .iter()
            .any(|s| (s.x - mid).abs() < 1e-9));
        assert!(span.abutment() >= 30.0 && span.abutment() < 30.6);
        assert!((span.track().length() - 2.0 * mid).abs() < 1e-9);
        assert!(TrackOnSpan::laid(&bp, &tp, -1.0).is_err());
    }
}
