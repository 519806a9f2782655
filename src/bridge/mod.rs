//! A simply supported Euler–Bernoulli bridge span under moving wheel loads, in modal form.
//!
//! # Model
//! The deck displacement (positive **upward**, as every z in this crate) is
//!
//! z(x, t) = Σₙ φₙ(x)·qₙ(t),  φₙ(x) = sin(nπx/L) for 0 ≤ x ≤ L, 0 outside,
//!
//! with n = 1 … N. Projecting μ·z̈ + EI·z'''' = −Σⱼ Fⱼ·δ(x − xⱼ) (Fⱼ the downward load of
//! axle j, positive in compression) onto φₙ (∫₀ᴸ φₙ² dx = L/2) and adding modal damping ζ gives
//! the uncoupled modal equations
//!
//! q̈ₙ + 2ζωₙ·q̇ₙ + ωₙ²·qₙ = pₙ(t),  pₙ = −(2/(μL))·Σⱼ φₙ(xⱼ)·Fⱼ,  ωₙ = (nπ/L)²·√(EI/μ)
//!
//! (Frýba, *Vibration of solids and structures under moving loads*, ch. 1). A load off the span
//! (xⱼ < 0 or xⱼ > L) acts on nothing and sees z = 0.
//!
//! # Exact discretisation
//! Over a step h the modal force is taken linear, pₙ(t_k + τ) = pₙ,k + τ·ṗₙ,k, and each mode's
//! state [qₙ, q̇ₙ] advances exactly:
//!
//! [qₙ; q̇ₙ]_{k+1} = Φₙ·[qₙ; q̇ₙ]_k + Γ0ₙ·pₙ,k + Γ1ₙ·ṗₙ,k,
//!
//! Φₙ = e^{Aₙh}, Γ0ₙ = ∫₀ʰ e^{Aₙσ}dσ·b, Γ1ₙ = ∫₀ʰ e^{Aₙ(h−τ)}τ dτ·b, Aₙ = [0, 1; −ωₙ², −2ζωₙ],
//! b = [0; 1], read off one 4×4 matrix exponential per mode (Van Loan's block form, as in
//! [`crate::linear::statespace`]). The slope ṗₙ is the caller's choice: the tangent from the
//! load velocities and force rates ([`Bridge::modal_force_and_rate`]), or — what the
//! RailBridge FMU does — the chord (p(t_k + h) − p(t_k))/h between the modal forces of the
//! loads at both ends of the step, which keeps a load that leaves the span during a step from
//! acting beyond the support; with ṗ = 0 the force is held over the step.
//!
//! # State layout
//! Every modal state vector in this module is **interleaved**: `[q₁, q̇₁, q₂, q̇₂, …, q_N, q̇_N]`
//! (length 2N, qₙ in m, q̇ₙ in m/s), so that each mode's 2×2 block reads two neighbouring
//! entries. Modal force vectors are `[p₁, …, p_N]` (m/s²).
//!
//! * [`analytic`] — the closed-form response to one moving constant force (Frýba) and the
//!   static deflection line, written independently of the discretised code, to check it;
//! * [`en1990`] — the EN 1990 A2 / EN 1991-2 limits and levels a passage is checked against;
//! * [`coupled`] — the monolithic vehicle–bridge reference (vehicle on
//!   [`crate::model::TrackModel::External`] coupled with this span, integrated with RK4);
//! * [`tracked`] — the same with a ballasted track ([`crate::track`]) between the wheels and
//!   the deck, over the approaches and the span (Newmark).

pub mod analytic;
pub mod coupled;
pub mod en1990;
pub mod partitioned;
pub mod system;
pub mod track_on_span;
pub mod tracked;

use crate::math;
use crate::params::ParamError;
use nalgebra::Matrix4;
use std::f64::consts::PI;

/// Number of moving loads of one vehicle (its four wheelsets).
pub const N_LOADS: usize = 4;

/// Largest number of moving loads of the RailBridge FMU: 16 coaches of [`N_LOADS`] wheelsets
/// (its parameter `n_loads`, 1 … 64). The library's [`Bridge::modal_force`] takes any number.
pub const MAX_LOADS: usize = 16 * N_LOADS;

/// Largest number of modes accepted by [`BridgeParams::validate`].
pub const MAX_MODES: usize = 100;

/// The constants of the span.
#[derive(Debug, Clone, PartialEq)]
pub struct BridgeParams {
    /// L — span between the supports, m (default 25).
    pub l: f64,
    /// EI — bending stiffness, N·m² (default 3.0e10).
    pub ei: f64,
    /// μ — mass per unit length, kg/m (default 15000).
    pub mu: f64,
    /// ζ — modal damping ratio of every mode, – (default 0.02), 0 ≤ ζ < 1.
    pub zeta: f64,
    /// N — number of modes retained, 1 … 100 (default 10).
    pub n_modes: usize,
}

impl Default for BridgeParams {
    /// L = 25 m, EI = 3.0e10 N·m², μ = 15000 kg/m, ζ = 0.02, 10 modes (f₁ = 3.55 Hz).
    fn default() -> Self {
        Self {
            l: 25.0,
            ei: 3.0e10,
            mu: 15000.0,
            zeta: 0.02,
            n_modes: 10,
        }
    }
}

fn invalid(name: &str, value: f64, reason: &str) -> ParamError {
    ParamError::Invalid {
        name: name.into(),
        value,
        reason: reason.into(),
    }
}

impl BridgeParams {
    /// Checks every constant; the error names the parameter (`L`, `EI`, `mu`, `zeta`,
    /// `n_modes`, the bridge FMU's variable names) and the rejected value.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (name, v, what) in [
            ("L", self.l, "span length"),
            ("EI", self.ei, "bending stiffness"),
            ("mu", self.mu, "mass per unit length"),
        ] {
            if !v.is_finite() || v <= 0.0 {
                return Err(invalid(
                    name,
                    v,
                    &format!("the bridge's {what} must be a positive finite number"),
                ));
            }
        }
        if !self.zeta.is_finite() || !(0.0..1.0).contains(&self.zeta) {
            return Err(invalid(
                "zeta",
                self.zeta,
                "the modal damping ratio must satisfy 0 <= zeta < 1",
            ));
        }
        if !(1..=MAX_MODES).contains(&self.n_modes) {
            return Err(invalid(
                "n_modes",
                self.n_modes as f64,
                "the number of bridge modes must be between 1 and 100",
            ));
        }
        // Each positive and finite, but together they may leave the range of f64 (e.g.
        // L = 1e100 makes ω₁² underflow to 0, and the static equilibrium 0/0).
        let (w1, wn) = (self.omega(1), self.omega(self.n_modes));
        let gain = 2.0 / (self.mu * self.l);
        if !((w1 * w1).is_normal() && (wn * wn).is_finite() && gain.is_normal()) {
            return Err(invalid(
                "L",
                self.l,
                &format!(
                    "with EI = {} and mu = {} the span's modal frequencies \
                     (ω₁ = {w1:e}, ω_N = {wn:e} rad/s) or its modal gain 2/(μL) = {gain:e} \
                     are outside the range of floating-point numbers",
                    self.ei, self.mu
                ),
            ));
        }
        Ok(())
    }

    /// Undamped circular frequency of mode n (1-based), ωₙ = (nπ/L)²·√(EI/μ), rad/s.
    pub fn omega(&self, n: usize) -> f64 {
        (n as f64 * PI / self.l).powi(2) * (self.ei / self.mu).sqrt()
    }

    /// The critical speed v_cr = ω₁L/π = (π/L)·√(EI/μ), m/s: the speed at which the first
    /// mode's forcing frequency πv/L equals ω₁. Frýba's speed parameter is α = v / v_cr.
    pub fn critical_speed(&self) -> f64 {
        self.omega(1) * self.l / PI
    }

    /// f_max = max(30 Hz, 1.5·f₁, f₃), Hz: the highest frequency EN 1991-2 6.4.6.5(3) asks to
    /// include in the peak deck acceleration (fₙ = ωₙ/(2π); for this span f₃ = 9·f₁, so
    /// f_max = max(30 Hz, f₃)). Does not depend on `n_modes`.
    pub fn en1991_max_frequency_hz(&self) -> f64 {
        let f = |n: usize| self.omega(n) / (2.0 * PI);
        30.0f64.max(1.5 * f(1)).max(f(3))
    }
}

/// A validated span with its modal frequencies: modal forces and point responses.
///
/// All methods take caller-owned slices and allocate nothing (except
/// [`Bridge::frequencies_hz`], for reporting).
#[derive(Debug, Clone, PartialEq)]
pub struct Bridge {
    params: BridgeParams,
    /// ωₙ, rad/s, n = 1 … N.
    omega: Vec<f64>,
    /// 2/(μL), 1/(kg·m⁻¹·m) = 1/kg: modal force per newton at an antinode.
    gain: f64,
}

impl Bridge {
    /// Validates the parameters and computes ωₙ.
    pub fn new(params: &BridgeParams) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            params: params.clone(),
            omega: (1..=params.n_modes).map(|n| params.omega(n)).collect(),
            gain: 2.0 / (params.mu * params.l),
        })
    }

    /// The constants it was built from.
    pub fn params(&self) -> &BridgeParams {
        &self.params
    }

    /// Number of modes N.
    pub fn n_modes(&self) -> usize {
        self.omega.len()
    }

    /// Length of a modal state vector, 2N (interleaved [q₁, q̇₁, …], see the module docs).
    pub fn state_len(&self) -> usize {
        2 * self.omega.len()
    }

    /// Undamped circular frequencies ωₙ, rad/s (index 0 is mode 1).
    pub fn omega(&self) -> &[f64] {
        &self.omega
    }

    /// Undamped natural frequencies fₙ = ωₙ/(2π), Hz (index 0 is mode 1).
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.omega.iter().map(|w| w / (2.0 * PI)).collect()
    }

    /// N_EN — the number of modes the EN 1991-2 deck acceleration counts: those of the N
    /// retained with fₙ ≤ [`BridgeParams::en1991_max_frequency_hz`] (modes 1 … 3 at least,
    /// as f₃ ≤ f_max; fewer only if N < 3).
    pub fn en1991_modes(&self) -> usize {
        let f_max = self.params.en1991_max_frequency_hz();
        // fₙ = ωₙ/(2π) computed as in `en1991_max_frequency_hz`, so f₃ compares equal to
        // itself; the relative slack only guards against a different rounding path.
        self.omega
            .iter()
            .take_while(|&&w| w / (2.0 * PI) <= f_max * (1.0 + 1e-12))
            .count()
    }

    /// Calls `f(n, φₙ(x), φₙ'(x))` for n = 0 … N−1 (mode n + 1), or nothing if x is off the
    /// span. sin and cos of nθ come from the rotation recurrence (one sin_cos per point):
    /// its rounding error grows like n·ε, below 1e-13 for 100 modes.
    #[inline]
    fn for_each_shape(&self, x: f64, f: impl FnMut(usize, f64, f64)) {
        self.for_each_shape_up_to(x, self.omega.len(), f)
    }

    /// [`Bridge::for_each_shape`] for the first min(`n_max`, N) modes only.
    #[inline]
    fn for_each_shape_up_to(&self, x: f64, n_max: usize, mut f: impl FnMut(usize, f64, f64)) {
        let l = self.params.l;
        // Closed interval: at the supports φ = 0 anyway, and φ' is the one-sided value.
        if !(0.0..=l).contains(&x) {
            return;
        }
        let theta = PI * x / l;
        let (s1, c1) = math::sin_cos(theta);
        let (mut s, mut c) = (s1, c1);
        for n in 0..n_max.min(self.omega.len()) {
            let k = (n + 1) as f64 * PI / l;
            f(n, s, k * c);
            (s, c) = (s * c1 + c * s1, c * c1 - s * s1);
        }
    }

    /// Mode shape φₙ(x) = sin(nπx/L) on [0, L], 0 outside (n 1-based).
    pub fn shape(&self, n: usize, x: f64) -> f64 {
        if (0.0..=self.params.l).contains(&x) {
            math::sin(n as f64 * PI * x / self.params.l)
        } else {
            0.0
        }
    }

    /// Modal forces pₙ = −(2/(μL))·Σⱼ φₙ(xⱼ)·Fⱼ (m/s²) of the loads `force` (N, downward,
    /// positive in compression) at the positions `x` (m from the left support), into `p`
    /// (length N). Any number of loads, `x` and `force` of the same length; the loads are
    /// summed in their order.
    pub fn modal_force(&self, x: &[f64], force: &[f64], p: &mut [f64]) {
        assert_eq!(p.len(), self.n_modes(), "p must have one entry per mode");
        assert_eq!(x.len(), force.len(), "one position per load");
        p.fill(0.0);
        for (&xj, &fj) in x.iter().zip(force) {
            let g = -self.gain * fj;
            self.for_each_shape(xj, |n, phi, _| p[n] += g * phi);
        }
    }

    /// Modal forces pₙ (as [`Bridge::modal_force`]) and their time rates
    /// ṗₙ = −(2/(μL))·Σⱼ (φₙ'(xⱼ)·ẋⱼ·Fⱼ + φₙ(xⱼ)·Ḟⱼ) (m/s³), given the load velocities `xdot`
    /// (m/s) and force rates `fdot` (N/s): the tangent at the step start, one choice of the
    /// exact step's pₖ, ṗₖ (the FMU uses the chord instead, see the module docs). Any number
    /// of loads, the four load slices of the same length.
    pub fn modal_force_and_rate(
        &self,
        x: &[f64],
        xdot: &[f64],
        force: &[f64],
        fdot: &[f64],
        p: &mut [f64],
        pdot: &mut [f64],
    ) {
        let n = self.n_modes();
        assert!(
            p.len() == n && pdot.len() == n,
            "p and pdot must have one entry per mode"
        );
        let loads = x.len();
        assert!(
            xdot.len() == loads && force.len() == loads && fdot.len() == loads,
            "one position, velocity, force and force rate per load"
        );
        p.fill(0.0);
        pdot.fill(0.0);
        for j in 0..loads {
            // The same products as `modal_force`, so that both give identical pₙ.
            let g = -self.gain * force[j];
            let gv = g * xdot[j];
            let gd = -self.gain * fdot[j];
            self.for_each_shape(x[j], |n, phi, dphi| {
                p[n] += g * phi;
                pdot[n] += gv * dphi + gd * phi;
            });
        }
    }

    /// Deck displacement z(x) = Σ φₙ(x)·qₙ (m, upward) of an interleaved modal state.
    pub fn displacement(&self, state: &[f64], x: f64) -> f64 {
        assert_eq!(state.len(), self.state_len());
        let mut z = 0.0;
        self.for_each_shape(x, |n, phi, _| z += phi * state[2 * n]);
        z
    }

    /// Deck velocity ∂z/∂t(x) = Σ φₙ(x)·q̇ₙ (m/s, upward) at a fixed point x.
    pub fn velocity(&self, state: &[f64], x: f64) -> f64 {
        assert_eq!(state.len(), self.state_len());
        let mut v = 0.0;
        self.for_each_shape(x, |n, phi, _| v += phi * state[2 * n + 1]);
        v
    }

    /// Deck slope ∂z/∂x(x) = Σ φₙ'(x)·qₙ (–), so that the rail under a load moving at ẋ moves
    /// at dz/dt = ∂z/∂t + ẋ·∂z/∂x.
    pub fn slope(&self, state: &[f64], x: f64) -> f64 {
        assert_eq!(state.len(), self.state_len());
        let mut s = 0.0;
        self.for_each_shape(x, |n, _, dphi| s += dphi * state[2 * n]);
        s
    }

    /// Modal acceleration q̈ₙ = pₙ − 2ζωₙ·q̇ₙ − ωₙ²·qₙ (m/s², mode n 1-based) for the modal
    /// force `p` acting at the same instant as `state`.
    #[inline]
    pub fn modal_acceleration(&self, state: &[f64], p: &[f64], n: usize) -> f64 {
        let w = self.omega[n - 1];
        p[n - 1] - 2.0 * self.params.zeta * w * state[2 * n - 1] - w * w * state[2 * n - 2]
    }

    /// Deck acceleration ∂²z/∂t²(x) = Σ φₙ(x)·q̈ₙ (m/s², upward) at a fixed point x, with the
    /// modal force `p` acting at the same instant as `state` (at the end of a step: pₖ + h·ṗₖ,
    /// or the force recomputed from the new loads).
    pub fn acceleration(&self, state: &[f64], p: &[f64], x: f64) -> f64 {
        self.acceleration_up_to(state, p, x, self.n_modes())
    }

    /// The deck acceleration Σ_{n ≤ n_max} φₙ(x)·q̈ₙ (m/s², upward) of the first `n_max`
    /// modes only (all N if `n_max` ≥ N), as [`Bridge::acceleration`]. With
    /// `n_max` = [`Bridge::en1991_modes`] it is the deck acceleration EN 1991-2 6.4.6.5
    /// checks (modes up to max(30 Hz, 1.5 f₁, f₃)).
    pub fn acceleration_up_to(&self, state: &[f64], p: &[f64], x: f64, n_max: usize) -> f64 {
        assert!(state.len() == self.state_len() && p.len() == self.n_modes());
        let mut a = 0.0;
        self.for_each_shape_up_to(x, n_max, |n, phi, _| {
            a += phi * self.modal_acceleration(state, p, n + 1)
        });
        a
    }

    /// Σ_{n ≤ n_max} φₙ(x)·sₙ of the even entries sₙ = `state`[2(n−1)] of an interleaved
    /// vector: z(x) of the first `n_max` modes if `state` is the modal state (as
    /// [`Bridge::displacement`]), or any other modal quantity stored in the q slots.
    pub fn displacement_up_to(&self, state: &[f64], x: f64, n_max: usize) -> f64 {
        assert_eq!(state.len(), self.state_len());
        let mut z = 0.0;
        self.for_each_shape_up_to(x, n_max, |n, phi, _| z += phi * state[2 * n]);
        z
    }

    /// The exact one-step map for a step `h` (s, finite and > 0).
    pub fn discretise(&self, h: f64) -> Result<DiscreteBridge, ParamError> {
        if !h.is_finite() || h <= 0.0 {
            return Err(invalid(
                "h",
                h,
                "the bridge's step size must be positive and finite",
            ));
        }
        // The scaled block below has norm ≈ ωh: bound it as for the vehicle
        // (crate::linear::statespace::MAX_EXPM_NORM), or the exponential may not finish.
        let w_max = self.omega.last().copied().unwrap_or(0.0);
        let norm = (w_max * h).max(h).max(1.0) * (1.0 + 2.0 * self.params.zeta);
        if norm > crate::linear::statespace::MAX_EXPM_NORM {
            return Err(invalid(
                "h",
                h,
                &format!(
                    "the step is too large to discretise (at most {:e} s for this span: the \
                     matrix exponential would not finish)",
                    crate::linear::statespace::MAX_EXPM_NORM
                        / (w_max.max(1.0) * (1.0 + 2.0 * self.params.zeta))
                ),
            ));
        }
        let zeta = self.params.zeta;
        let coef = self
            .omega
            .iter()
            .map(|&w| {
                // Van Loan's block matrix in scaled variables, so that every entry is O(1) or
                // O(ωh) whatever the mode: the state y = [ω·q, q̇] (Aₙ becomes
                // [0, ω; −ω, −2ζω]), the force chain scaled by 1/h and 1/h² (a diagonal
                // similarity), so exp gives Φ_y, Γ0/h and Γ1/h² directly.
                let wh = w * h;
                #[rustfmt::skip]
                let z = Matrix4::new(
                    0.0, wh,                 0.0, 0.0,
                    -wh, -2.0 * zeta * wh,   1.0, 0.0,
                    0.0, 0.0,                0.0, 1.0,
                    0.0, 0.0,                0.0, 0.0,
                );
                let e = z.exp();
                // Back to [q, q̇]: Φ = S⁻¹Φ_y S with S = diag(ω, 1); Γ = S⁻¹Γ_y.
                ModeStep {
                    phi: [e[(0, 0)], e[(0, 1)] / w, e[(1, 0)] * w, e[(1, 1)]],
                    gamma0: [e[(0, 2)] * h / w, e[(1, 2)] * h],
                    gamma1: [e[(0, 3)] * h * h / w, e[(1, 3)] * h * h],
                }
            })
            .collect();
        Ok(DiscreteBridge { h, coef })
    }
}

/// The exact one-step map of one mode: [q; q̇] ← Φ·[q; q̇] + Γ0·p + Γ1·ṗ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeStep {
    /// Φ = e^{Ah} row by row: [Φ₁₁, Φ₁₂, Φ₂₁, Φ₂₂] (Φ₁₂ in s, Φ₂₁ in 1/s).
    pub phi: [f64; 4],
    /// Γ0 = ∫₀ʰ e^{Aσ}dσ·b: response [q, q̇] to a unit modal force held over the step (s², s).
    pub gamma0: [f64; 2],
    /// Γ1 = ∫₀ʰ e^{A(h−τ)}τ dτ·b: response to a unit force slope over the step (s³, s²).
    pub gamma1: [f64; 2],
}

/// The exact discretisation of a [`Bridge`] for a fixed step h, stored contiguously (one
/// [`ModeStep`] of 8 numbers per mode).
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteBridge {
    h: f64,
    coef: Vec<ModeStep>,
}

impl DiscreteBridge {
    /// The step size h, s.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// The per-mode maps (index 0 is mode 1).
    pub fn modes(&self) -> &[ModeStep] {
        &self.coef
    }

    /// Advances an interleaved modal state `[q₁, q̇₁, …]` (length 2N) by one step h with the
    /// modal force p(t_k + τ) = `p` + τ·`pdot` (length N each: the value at the step start and
    /// a slope, the tangent of [`Bridge::modal_force_and_rate`] or a chord). Allocates nothing.
    pub fn step(&self, state: &mut [f64], p: &[f64], pdot: &[f64]) {
        let n = self.coef.len();
        assert!(
            state.len() == 2 * n && p.len() == n && pdot.len() == n,
            "state must have 2N entries, p and pdot N"
        );
        for (((m, s), &pk), &dk) in self
            .coef
            .iter()
            .zip(state.chunks_exact_mut(2))
            .zip(p)
            .zip(pdot)
        {
            let (q, v) = (s[0], s[1]);
            s[0] = m.phi[0] * q + m.phi[1] * v + m.gamma0[0] * pk + m.gamma1[0] * dk;
            s[1] = m.phi[2] * q + m.phi[3] * v + m.gamma0[1] * pk + m.gamma1[1] * dk;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenfrequencies_match_the_euler_bernoulli_formula() {
        let p = BridgeParams {
            n_modes: 20,
            ..Default::default()
        };
        let b = Bridge::new(&p).unwrap();
        // Independently: ωₙ = n²·ω₁, ω₁ = π²/L²·√(EI/μ) = π²/625·√(2e6).
        let w1 = PI * PI / 625.0 * (3.0e10f64 / 15000.0).sqrt();
        for (i, w) in b.omega().iter().enumerate() {
            let n = (i + 1) as f64;
            assert!((w - n * n * w1).abs() <= 1e-13 * w, "mode {}: {w}", i + 1);
        }
        let f = b.frequencies_hz();
        // Spec: f₁ = (π/(2L²))·√(EI/μ) = 3.554 Hz.
        assert!((f[0] - 3.5543).abs() < 1e-4, "f1 = {}", f[0]);
        assert!((p.critical_speed() - 177.72).abs() < 0.01);
    }

    /// EN 1991-2 6.4.6.5(3): f_max = max(30 Hz, 1.5 f₁, f₃), counted by hand from
    /// fₙ = n²·f₁, f₁ = (π/(2L²))·√(EI/μ) for three spans.
    #[test]
    fn en1991_mode_count() {
        let count = |l: f64, n_modes: usize| {
            let p = BridgeParams {
                l,
                n_modes,
                ..Default::default()
            };
            let f1 = PI / (2.0 * l * l) * (p.ei / p.mu).sqrt();
            (
                Bridge::new(&p).unwrap().en1991_modes(),
                p.en1991_max_frequency_hz(),
                f1,
            )
        };
        // L = 25 m: f₁ = 3.554, f₃ = 31.99 Hz > 30 → f_max = f₃, modes 1–3.
        let (n, fmax, f1) = count(25.0, 10);
        assert_eq!(n, 3);
        assert!((fmax - 9.0 * f1).abs() < 1e-12 * fmax);
        // L = 40 m: f₁ = 1.388 Hz, f₃ = 12.5 Hz → f_max = 30 Hz: n² ≤ 21.6, modes 1–4.
        let (n, fmax, f1) = count(40.0, 10);
        assert!((f1 - 1.3884).abs() < 1e-4, "{f1}");
        assert_eq!((n, fmax), (4, 30.0));
        // L = 10 m: f₁ = 22.2 Hz, 1.5 f₁ = 33.3, f₃ = 200 Hz → modes 1–3.
        let (n, fmax, f1) = count(10.0, 10);
        assert_eq!(n, 3);
        assert!((fmax - 9.0 * f1).abs() < 1e-12 * fmax);
        // Fewer retained modes than the EN asks for: all of them.
        assert_eq!(count(25.0, 2).0, 2);
        // The truncated acceleration of all modes is the full one.
        let b = Bridge::new(&BridgeParams::default()).unwrap();
        let st: Vec<f64> = (0..20).map(|i| (i as f64 * 0.37).sin() * 1e-3).collect();
        let pf: Vec<f64> = (0..10).map(|i| (i as f64).cos()).collect();
        assert_eq!(
            b.acceleration_up_to(&st, &pf, 7.0, 10),
            b.acceleration(&st, &pf, 7.0)
        );
        let three: f64 = (1..=3)
            .map(|n| b.shape(n, 7.0) * b.modal_acceleration(&st, &pf, n))
            .sum();
        assert!((b.acceleration_up_to(&st, &pf, 7.0, 3) - three).abs() < 1e-12 * three.abs());
    }

    #[test]
    fn validation_names_the_parameter_and_value() {
        let bad = |p: BridgeParams| p.validate().unwrap_err().to_string();
        let d = BridgeParams::default();
        assert!(d.validate().is_ok());
        let e = bad(BridgeParams {
            l: -3.0,
            ..d.clone()
        });
        assert!(e.contains("L = -3"), "{e}");
        let e = bad(BridgeParams {
            ei: f64::NAN,
            ..d.clone()
        });
        assert!(e.contains("EI = NaN"), "{e}");
        let e = bad(BridgeParams {
            mu: 0.0,
            ..d.clone()
        });
        assert!(e.contains("mu = 0"), "{e}");
        let e = bad(BridgeParams {
            zeta: 1.0,
            ..d.clone()
        });
        assert!(e.contains("zeta = 1"), "{e}");
        let e = bad(BridgeParams {
            zeta: -0.01,
            ..d.clone()
        });
        assert!(e.contains("zeta = -0.01"), "{e}");
        let e = bad(BridgeParams {
            n_modes: 0,
            ..d.clone()
        });
        assert!(e.contains("n_modes = 0"), "{e}");
        let e = bad(BridgeParams {
            n_modes: 101,
            ..d.clone()
        });
        assert!(e.contains("n_modes = 101"), "{e}");
        assert!(Bridge::new(&d).unwrap().discretise(0.0).is_err());
    }

    #[test]
    fn recurrence_shapes_match_direct_sines() {
        let b = Bridge::new(&BridgeParams {
            n_modes: 100,
            ..Default::default()
        })
        .unwrap();
        let l = b.params().l;
        for x in [0.0, 0.37, 7.3, 12.5, 24.99, 25.0] {
            let mut worst = 0.0f64;
            b.for_each_shape(x, |n, phi, dphi| {
                let k = (n + 1) as f64 * PI / l;
                worst = worst.max((phi - (k * x).sin()).abs());
                worst = worst.max((dphi - k * (k * x).cos()).abs() / k);
            });
            assert!(worst < 1e-13, "x = {x}: {worst:e}");
        }
        // Off the span nothing acts.
        let mut p = vec![1.0; 100];
        b.modal_force(&[-0.1, 25.1, -5.0, 30.0], &[1e5; 4], &mut p);
        assert!(p.iter().all(|v| *v == 0.0));
    }

    /// The FEM-free check of the modal model: a static point load P at midspan, solved mode
    /// by mode (ωₙ²qₙ = pₙ), gives z(L/2) = −PL³/(48EI) to < 0.1 % with 100 modes (the series
    /// converges like 1/n⁴; measured 3e-7 relative).
    #[test]
    fn static_midspan_load_matches_beam_theory() {
        let p = BridgeParams {
            n_modes: 100,
            ..Default::default()
        };
        let b = Bridge::new(&p).unwrap();
        let load = 1.0e5;
        let mut f = vec![0.0; b.n_modes()];
        b.modal_force(
            &[p.l / 2.0, -1.0, -1.0, -1.0],
            &[load, 7e5, 7e5, 7e5],
            &mut f,
        );
        let state: Vec<f64> = (0..b.n_modes())
            .flat_map(|n| [f[n] / b.omega()[n].powi(2), 0.0])
            .collect();
        let z = b.displacement(&state, p.l / 2.0);
        let exact = -load * p.l.powi(3) / (48.0 * p.ei);
        let rel = (z / exact - 1.0).abs();
        assert!(rel < 1e-3, "z = {z}, PL³/48EI = {exact}, rel {rel:e}");
        assert!(rel < 1e-6, "rel {rel:e}");
        // Deflection line at the quarter point: z(L/4) = −11PL³/(768EI).
        let zq = b.displacement(&state, p.l / 4.0);
        let exact_q = -11.0 * load * p.l.powi(3) / (768.0 * p.ei);
        assert!((zq / exact_q - 1.0).abs() < 1e-5, "{zq} vs {exact_q}");
        // Static: no acceleration anywhere.
        assert!(b.acceleration(&state, &f, 0.3 * p.l).abs() < 1e-9);
    }

    /// Closed-form Φ, Γ0, Γ1 of a damped oscillator (written out here, independent of the
    /// matrix exponential used by `discretise`).
    fn closed_form(w: f64, zeta: f64, h: f64) -> ModeStep {
        let wd = w * (1.0 - zeta * zeta).sqrt();
        let e = (-zeta * w * h).exp();
        let (s, c) = (wd * h).sin_cos();
        let p11 = e * (c + zeta * w / wd * s);
        let p12 = e * s / wd;
        let p21 = -w * w * p12;
        let p22 = e * (c - zeta * w / wd * s);
        // Γ0 = A⁻¹(Φ − I)b, Γ1 = (A⁻²(Φ − I) − hA⁻¹)b with A⁻¹ = [−2ζ/ω, −1/ω²; 1, 0].
        let ainv = |x: [f64; 2]| [-2.0 * zeta / w * x[0] - x[1] / (w * w), x[0]];
        let g0 = ainv([p12, p22 - 1.0]);
        let a2 = ainv(g0);
        let g1 = [a2[0] + h / (w * w), a2[1]];
        ModeStep {
            phi: [p11, p12, p21, p22],
            gamma0: g0,
            gamma1: [g1[0], g1[1]],
        }
    }

    #[test]
    fn discretisation_matches_the_closed_form_oscillator() {
        // ωh from 0.02 (mode 1 at 1 ms) to 223 (mode 100 at 1 ms); the closed form's
        // cancellation in Γ1 is mild for ωh ≥ 0.2, so compare there to 1e-10, and mode 1 at
        // looser tolerance.
        let p = BridgeParams {
            n_modes: 100,
            ..Default::default()
        };
        let b = Bridge::new(&p).unwrap();
        for h in [1e-3, 1e-2] {
            let d = b.discretise(h).unwrap();
            for (i, m) in d.modes().iter().enumerate() {
                let w = b.omega()[i];
                let r = closed_form(w, p.zeta, h);
                let tol = if w * h >= 0.2 { 1e-10 } else { 1e-7 };
                let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= tol * scale;
                // Scales: Φ entries relative to [1, 1/ω, ω, 1]; Γ's to their small-h or
                // large-h magnitudes.
                let sc = [1.0, 1.0 / w, w, 1.0];
                for (k, scale) in sc.iter().enumerate() {
                    assert!(
                        close(m.phi[k], r.phi[k], *scale),
                        "h {h} mode {} phi[{k}]: {} vs {}",
                        i + 1,
                        m.phi[k],
                        r.phi[k]
                    );
                }
                let g0s = [(h * h).min(1.0 / (w * w)), h.min(1.0 / w)];
                let g1s = [(h * h * h).min(h / (w * w)), (h * h).min(h / w)];
                for k in 0..2 {
                    assert!(
                        close(m.gamma0[k], r.gamma0[k], g0s[k]),
                        "h {h} mode {} gamma0[{k}]: {} vs {}",
                        i + 1,
                        m.gamma0[k],
                        r.gamma0[k]
                    );
                    assert!(
                        close(m.gamma1[k], r.gamma1[k], g1s[k]),
                        "h {h} mode {} gamma1[{k}]: {} vs {}",
                        i + 1,
                        m.gamma1[k],
                        r.gamma1[k]
                    );
                }
            }
        }
    }

    /// Undamped single mode: the step is exactly the rotation by ωh, and the force terms are
    /// the oscillator's step and ramp responses (1 − cos ωh)/ω², (ωh − sin ωh)/ω³.
    #[test]
    fn undamped_single_mode_step_is_exact() {
        let p = BridgeParams {
            zeta: 0.0,
            n_modes: 1,
            ..Default::default()
        };
        let b = Bridge::new(&p).unwrap();
        let w = b.omega()[0];
        let h = 1e-3;
        let d = b.discretise(h).unwrap();
        let (s, c) = (w * h).sin_cos();
        let m = d.modes()[0];
        assert!((m.phi[0] - c).abs() < 1e-15);
        assert!((m.phi[1] - s / w).abs() < 1e-15 / w);
        assert!((m.phi[2] + w * s).abs() < 1e-15 * w);
        assert!((m.phi[3] - c).abs() < 1e-15);
        // 1 − cos and ωh − sin lose digits to cancellation here; compare via the series.
        let x = w * h;
        let one_minus_cos = 2.0 * (x / 2.0).sin().powi(2);
        assert!((m.gamma0[0] - one_minus_cos / (w * w)).abs() < 1e-14 * h * h);
        assert!((m.gamma0[1] - s / w).abs() < 1e-15 * h);
        let x_minus_sin = x.powi(3) / 6.0 - x.powi(5) / 120.0 + x.powi(7) / 5040.0;
        assert!((m.gamma1[0] - x_minus_sin / w.powi(3)).abs() < 1e-14 * h.powi(3));
        assert!((m.gamma1[1] - one_minus_cos / (w * w)).abs() < 1e-14 * h * h);

        // 10 000 steps of free vibration from q = 1: q = cos(ωt) to rounding.
        let mut st = [1.0, 0.0];
        for _ in 0..10_000 {
            d.step(&mut st, &[0.0], &[0.0]);
        }
        let t = 10.0;
        assert!((st[0] - (w * t).cos()).abs() < 1e-10, "{}", st[0]);
        assert!((st[1] + w * (w * t).sin()).abs() < 1e-10 * w, "{}", st[1]);
        // A constant force from rest: q = p(1 − cos ωt)/ω².
        let mut st = [0.0, 0.0];
        for _ in 0..1234 {
            d.step(&mut st, &[2.0], &[0.0]);
        }
        let t = 1.234;
        let exact = 2.0 * (1.0 - (w * t).cos()) / (w * w);
        assert!(
            (st[0] - exact).abs() < 1e-12 * 2.0 / (w * w),
            "{} {exact}",
            st[0]
        );
    }

    #[test]
    fn force_rate_is_the_derivative_of_the_modal_force() {
        let b = Bridge::new(&BridgeParams::default()).unwrap();
        let x = [3.0, 5.5, 20.0, 24.9];
        let xdot = [40.0; 4];
        let f = [1.1e5, 1.2e5, 1.0e5, 0.9e5];
        let fdot = [1e6, -2e6, 0.0, 3e5];
        let n = b.n_modes();
        let (mut p, mut pd) = (vec![0.0; n], vec![0.0; n]);
        b.modal_force_and_rate(&x, &xdot, &f, &fdot, &mut p, &mut pd);
        let dt = 1e-6;
        let shift = |s: f64| {
            let xs: [f64; 4] = std::array::from_fn(|j| x[j] + s * xdot[j]);
            let fs: [f64; 4] = std::array::from_fn(|j| f[j] + s * fdot[j]);
            let mut out = vec![0.0; n];
            b.modal_force(&xs, &fs, &mut out);
            out
        };
        let (pp, pm) = (shift(dt), shift(-dt));
        let p0 = shift(0.0);
        for i in 0..n {
            assert_eq!(p0[i], p[i]);
            let fd = (pp[i] - pm[i]) / (2.0 * dt);
            assert!(
                (fd - pd[i]).abs() < 1e-6 * pd[i].abs().max(1.0),
                "mode {}",
                i + 1
            );
        }
    }
}
