//! The finite element track: assembly of M, C, K, the rail's shape functions at a load, the
//! point receptance and the time step under moving loads.

use super::banded::{Banded, BandedCholesky, BandedLu};
use super::params::{BeamTheory, Foundation, RailEnds, SupportParams, TrackParams};
use crate::params::ParamError;
use num_complex::Complex64;

/// One discrete support: where it is and its coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Support {
    /// x — position of the sleeper along the track, m.
    pub x: f64,
    /// The rail node above it.
    pub node: usize,
    /// Index of the sleeper displacement z_s.
    pub sleeper: usize,
    /// Index of the ballast mass displacement z_b.
    pub ballast: usize,
}

/// A finite length of track, assembled: M q̈ + C q̇ + K q = f.
///
/// Coordinates (all vertical displacements positive upwards, rotations positive when the
/// rail rises with x): per rail node w and θ (Euler–Bernoulli: θ = w′; Timoshenko: the
/// cross-section rotation ψ), then at a sleeper node its z_s and z_b. Numbered along the track,
/// so the matrices are banded.
#[derive(Debug, Clone)]
pub struct Track {
    params: TrackParams,
    /// x of every rail node, m.
    nodes: Vec<f64>,
    /// [w, θ] coordinate of every rail node (`None`: held at zero by the end condition).
    rail: Vec<[Option<usize>; 2]>,
    supports: Vec<Support>,
    /// The effective support constants of each sleeper (the variations applied).
    support_params: Vec<SupportParams>,
    m: Banded<f64>,
    c: Banded<f64>,
    k: Banded<f64>,
}

/// Entries (i, j, value) before the band is known.
#[derive(Default)]
struct Triplets(Vec<(usize, usize, f64)>);

impl Triplets {
    /// Adds the element matrix `e` over the coordinates `dofs` (a `None` coordinate is fixed).
    fn element<const N: usize>(&mut self, dofs: &[Option<usize>; N], e: &[[f64; N]; N]) {
        for (a, da) in dofs.iter().enumerate() {
            for (b, db) in dofs.iter().enumerate() {
                if let (Some(i), Some(j)) = (da, db) {
                    if e[a][b] != 0.0 {
                        self.0.push((*i, *j, e[a][b]));
                    }
                }
            }
        }
    }

    /// A spring (or damper) of constant `k` on the relative displacement z_a − z_b.
    fn spring(&mut self, a: Option<usize>, b: Option<usize>, k: f64) {
        self.element(&[a, b], &[[k, -k], [-k, k]]);
    }

    fn banded(&self, n: usize, half_band: usize) -> Banded<f64> {
        let mut out = Banded::zeros(n, half_band);
        for &(i, j, v) in &self.0 {
            out.add(i, j, v);
        }
        out
    }

    fn half_band(&self) -> usize {
        self.0
            .iter()
            .map(|&(i, j, _)| i.abs_diff(j))
            .max()
            .unwrap_or(0)
    }
}

/// Cubic Hermite element of an Euler–Bernoulli beam, length h: stiffness EI/h³·[…] and the
/// consistent matrix ∫NᵀN dx (times ρA for the mass, times k for a Winkler layer).
fn hermite(ei: f64, h: f64) -> ([[f64; 4]; 4], [[f64; 4]; 4]) {
    let s = ei / (h * h * h);
    let k = [
        [12.0 * s, 6.0 * h * s, -12.0 * s, 6.0 * h * s],
        [6.0 * h * s, 4.0 * h * h * s, -6.0 * h * s, 2.0 * h * h * s],
        [-12.0 * s, -6.0 * h * s, 12.0 * s, -6.0 * h * s],
        [6.0 * h * s, 2.0 * h * h * s, -6.0 * h * s, 4.0 * h * h * s],
    ];
    let q = h / 420.0;
    let n = [
        [156.0 * q, 22.0 * h * q, 54.0 * q, -13.0 * h * q],
        [
            22.0 * h * q,
            4.0 * h * h * q,
            13.0 * h * q,
            -3.0 * h * h * q,
        ],
        [54.0 * q, 13.0 * h * q, 156.0 * q, -22.0 * h * q],
        [
            -13.0 * h * q,
            -3.0 * h * h * q,
            -22.0 * h * q,
            4.0 * h * h * q,
        ],
    ];
    (k, n)
}

/// Scales a 4×4 matrix.
fn scaled(a: &[[f64; 4]; 4], s: f64) -> [[f64; 4]; 4] {
    a.map(|row| row.map(|v| v * s))
}

/// A 4×4 element matrix over (w_a, θ_a, w_b, θ_b).
type Element = [[f64; 4]; 4];

/// Linear Timoshenko element, length h, coordinates (w_a, ψ_a, w_b, ψ_b): bending EI∫ψ′²,
/// shear κGA∫(w′ − ψ)² taken at the midpoint (one-point rule: no shear locking), and the
/// consistent linear matrices for ρA (on w) and ρI (on ψ). Returns (K, ∫N_wᵀN_w, ∫N_ψᵀN_ψ).
fn timoshenko(ei: f64, kappa_ga: f64, h: f64) -> (Element, Element, Element) {
    let mut k = [[0.0; 4]; 4];
    let eb = ei / h;
    for (a, b, s) in [(1, 1, 1.0), (1, 3, -1.0), (3, 1, -1.0), (3, 3, 1.0)] {
        k[a][b] += eb * s;
    }
    // γ at the midpoint = bᵀ·q.
    let bvec = [-1.0 / h, -0.5, 1.0 / h, -0.5];
    for a in 0..4 {
        for b in 0..4 {
            k[a][b] += kappa_ga * h * bvec[a] * bvec[b];
        }
    }
    let (d, o) = (h / 3.0, h / 6.0);
    let nw = [[d, 0.0, o, 0.0], [0.0; 4], [o, 0.0, d, 0.0], [0.0; 4]];
    let npsi = [[0.0; 4], [0.0, d, 0.0, o], [0.0; 4], [0.0, o, 0.0, d]];
    (k, nw, npsi)
}

impl Track {
    /// Validates the parameters, lays out the mesh and assembles M, C and K.
    pub fn new(params: &TrackParams) -> Result<Self, ParamError> {
        params.validate()?;
        let p = params.clone();
        // The mesh: nodes every h, sleepers every `elements_per_bay` nodes.
        let (n_el, h, discrete) = match &p.foundation {
            Foundation::Discrete(s) => {
                let bays = (p.length / s.spacing).round() as usize;
                (
                    bays * p.elements_per_bay,
                    s.spacing / p.elements_per_bay as f64,
                    true,
                )
            }
            Foundation::Winkler { element_length, .. } => {
                let n = (p.length / element_length).round() as usize;
                (n, p.length / n as f64, false)
            }
        };
        let nodes: Vec<f64> = (0..=n_el).map(|i| i as f64 * h).collect();
        let mut rail = Vec::with_capacity(nodes.len());
        let mut supports = Vec::new();
        let mut next = 0usize;
        let mut take = || {
            next += 1;
            next - 1
        };
        for (i, &x_node) in nodes.iter().enumerate() {
            let end = i == 0 || i == n_el;
            let w = if end && p.ends == RailEnds::Pinned {
                None
            } else {
                Some(take())
            };
            rail.push([w, Some(take())]);
            if discrete && i % p.elements_per_bay == 0 {
                let sleeper = take();
                let ballast = take();
                supports.push(Support {
                    x: x_node,
                    node: i,
                    sleeper,
                    ballast,
                });
            }
        }
        let n = next;

        let (mut km, mut cm, mut mm) = (
            Triplets::default(),
            Triplets::default(),
            Triplets::default(),
        );
        let r = &p.rail;
        let winkler = match &p.foundation {
            Foundation::Winkler {
                k_per_m, c_per_m, ..
            } => Some((*k_per_m, *c_per_m)),
            Foundation::Discrete(_) => None,
        };
        for e in 0..n_el {
            let dofs = [rail[e][0], rail[e][1], rail[e + 1][0], rail[e + 1][1]];
            match r.theory {
                BeamTheory::EulerBernoulli => {
                    let (ke, ne) = hermite(r.ei, h);
                    km.element(&dofs, &ke);
                    mm.element(&dofs, &scaled(&ne, r.mass_per_m));
                    if let Some((kf, cf)) = winkler {
                        km.element(&dofs, &scaled(&ne, kf));
                        cm.element(&dofs, &scaled(&ne, cf));
                    }
                }
                BeamTheory::Timoshenko => {
                    let (ke, nw, npsi) = timoshenko(r.ei, r.kappa_ga, h);
                    km.element(&dofs, &ke);
                    mm.element(&dofs, &scaled(&nw, r.mass_per_m));
                    mm.element(&dofs, &scaled(&npsi, r.rho_i));
                    if let Some((kf, cf)) = winkler {
                        km.element(&dofs, &scaled(&nw, kf));
                        cm.element(&dofs, &scaled(&nw, cf));
                    }
                }
            }
        }
        // Each sleeper's own constants (the variations along the track applied).
        let support_params = p.sleeper_supports();
        debug_assert_eq!(support_params.len(), supports.len());
        for (j, (sup, s)) in supports.iter().zip(&support_params).enumerate() {
            let w = rail[sup.node][0];
            km.spring(w, Some(sup.sleeper), s.k_pad);
            cm.spring(w, Some(sup.sleeper), s.c_pad);
            mm.spring(Some(sup.sleeper), None, s.m_sleeper);
            // A hanging sleeper has k_b = c_b = 0: it hangs on the rail by its pad.
            if s.k_ballast > 0.0 {
                km.spring(Some(sup.sleeper), Some(sup.ballast), s.k_ballast);
            }
            if s.c_ballast > 0.0 {
                cm.spring(Some(sup.sleeper), Some(sup.ballast), s.c_ballast);
            }
            mm.spring(Some(sup.ballast), None, s.m_ballast);
            // The lower end is the ground here; a moving base (the deck) enters as a
            // force through `add_base_motion`.
            km.spring(Some(sup.ballast), None, s.k_subgrade);
            cm.spring(Some(sup.ballast), None, s.c_subgrade);
            // Zhai's shear coupling between neighbouring ballast masses (sleeper j's
            // k_w, c_w: the variations do not change them).
            if let Some(nb) = supports.get(j + 1) {
                if s.k_shear > 0.0 {
                    km.spring(Some(sup.ballast), Some(nb.ballast), s.k_shear);
                }
                if s.c_shear > 0.0 {
                    cm.spring(Some(sup.ballast), Some(nb.ballast), s.c_shear);
                }
            }
        }
        let b = km.half_band().max(cm.half_band()).max(mm.half_band());
        Ok(Self {
            params: p,
            nodes,
            rail,
            supports,
            support_params,
            m: mm.banded(n, b),
            c: cm.banded(n, b),
            k: km.banded(n, b),
        })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> &TrackParams {
        &self.params
    }

    /// Number of coordinates n.
    pub fn dof(&self) -> usize {
        self.m.size()
    }

    /// Half-bandwidth of M, C and K.
    pub fn half_band(&self) -> usize {
        self.m.half_band()
    }

    /// Length of the modelled track (the last rail node), m.
    pub fn length(&self) -> f64 {
        *self.nodes.last().expect("a track has nodes")
    }

    /// The discrete supports (empty on a Winkler foundation).
    pub fn supports(&self) -> &[Support] {
        &self.supports
    }

    /// The effective support constants of sleeper `j` (of [`supports`](Self::supports)): the
    /// [`Foundation::Discrete`] support with the track's
    /// [`variations`](TrackParams::variations) applied — a transition or soft spot scales
    /// k_b, c_b and/or k_f, c_f by its factor there (the dampings with the stiffnesses: the
    /// loss factor ωc/k of the layer is kept), a hanging sleeper has k_b = c_b = 0. These are
    /// the constants the matrices are assembled with and the base coupling uses.
    ///
    /// # Panics
    /// If `j` is not a support's index (there are none on a Winkler foundation).
    pub fn effective_support(&self, j: usize) -> SupportParams {
        self.support_params[j].clone()
    }

    /// M (banded).
    pub fn mass(&self) -> &Banded<f64> {
        &self.m
    }

    /// C (banded).
    pub fn damping(&self) -> &Banded<f64> {
        &self.c
    }

    /// K (banded).
    pub fn stiffness(&self) -> &Banded<f64> {
        &self.k
    }

    /// The rail displacement at x as a combination of coordinates: w(x) = Σ Nᵢ(x)·qᵢ over the element's coordinates
    /// (Hermite cubic for Euler–Bernoulli, linear for Timoshenko). Off the rail
    /// (x < 0 or x > length) it is empty: a load there acts on nothing and sees z = 0.
    pub fn rail_shape(&self, x: f64) -> [(usize, f64); 4] {
        let mut out = [(0usize, 0.0); 4];
        let len = self.length();
        if !(0.0..=len).contains(&x) || !x.is_finite() {
            return out;
        }
        let ne = self.nodes.len() - 1;
        let h = len / ne as f64;
        let e = ((x / h).floor() as usize).min(ne - 1);
        let xi = (x - self.nodes[e]) / h;
        let dofs = [
            self.rail[e][0],
            self.rail[e][1],
            self.rail[e + 1][0],
            self.rail[e + 1][1],
        ];
        let n = match self.params.rail.theory {
            BeamTheory::EulerBernoulli => [
                1.0 - 3.0 * xi * xi + 2.0 * xi * xi * xi,
                h * (xi - 2.0 * xi * xi + xi * xi * xi),
                3.0 * xi * xi - 2.0 * xi * xi * xi,
                h * (xi * xi * xi - xi * xi),
            ],
            BeamTheory::Timoshenko => [1.0 - xi, 0.0, xi, 0.0],
        };
        for (k, (d, nk)) in dofs.iter().zip(n).enumerate() {
            if let Some(d) = d {
                out[k] = (*d, nk);
            }
        }
        out
    }

    /// w(x) of a coordinate vector q, m.
    pub fn rail_z(&self, q: &[f64], x: f64) -> f64 {
        self.rail_shape(x).iter().map(|&(d, n)| n * q[d]).sum()
    }

    /// The point receptance w(x)/F at frequency f (F an upward harmonic force at x, w the
    /// rail's upward displacement there), m/N: solves (K − ω²M + iωC)·q = N(x)ᵀ·F.
    /// `None` if the dynamic stiffness is singular at f (an undamped mode exactly at f).
    pub fn receptance(&self, x: f64, f_hz: f64) -> Option<Complex64> {
        let w = 2.0 * std::f64::consts::PI * f_hz;
        let to_c = |a: &Banded<f64>| -> Banded<Complex64> {
            let mut o = Banded::zeros(a.size(), a.half_band());
            let b = a.half_band();
            for i in 0..a.size() {
                for j in i.saturating_sub(b)..=(i + b).min(a.size() - 1) {
                    o.add(i, j, Complex64::new(a.get(i, j), 0.0));
                }
            }
            o
        };
        let (k, m, c) = (to_c(&self.k), to_c(&self.m), to_c(&self.c));
        let d = Banded::combine(&[
            (Complex64::new(1.0, 0.0), &k),
            (Complex64::new(-w * w, 0.0), &m),
            (Complex64::new(0.0, w), &c),
        ]);
        let lu = d.factor()?;
        let shape = self.rail_shape(x);
        let mut q = vec![Complex64::new(0.0, 0.0); self.dof()];
        for &(dof, n) in &shape {
            q[dof] += n;
        }
        lu.solve(&mut q);
        Some(shape.iter().map(|&(dof, n)| q[dof] * n).sum())
    }

    /// Adds the forces of a moving base under the subgrade — on a bridge, the deck under each
    /// sleeper — to `f`: k_f·u_i + c_f·u̇_i on the ballast mass of support i, with its own k_f,
    /// c_f ([`effective_support`](Self::effective_support)) (`base_z[i]`, `base_v[i]` the
    /// base's upward displacement and velocity there; empty slices: the ground). This is the
    /// deck → track half of the coupling.
    pub fn add_base_motion(&self, base_z: &[f64], base_v: &[f64], f: &mut [f64]) {
        for (i, (sup, s)) in self.supports.iter().zip(&self.support_params).enumerate() {
            let u = base_z.get(i).copied().unwrap_or(0.0);
            let du = base_v.get(i).copied().unwrap_or(0.0);
            f[sup.ballast] += s.k_subgrade * u + s.c_subgrade * du;
        }
    }

    /// The downward force each support's subgrade puts on its base (positive in compression,
    /// as the loads), N: −(k_f·(z_b − u) + c_f·(ż_b − u̇)), with each support's own k_f, c_f,
    /// for the state q, q̇ and the base motion (empty slices: the ground). On a bridge these
    /// are the deck's loads at the sleepers: the track → deck half of the coupling.
    pub fn base_forces(
        &self,
        q: &[f64],
        v: &[f64],
        base_z: &[f64],
        base_v: &[f64],
        out: &mut [f64],
    ) {
        let sleepers = self.supports.iter().zip(&self.support_params);
        for (i, ((sup, s), o)) in sleepers.zip(out.iter_mut()).enumerate() {
            let u = base_z.get(i).copied().unwrap_or(0.0);
            let du = base_v.get(i).copied().unwrap_or(0.0);
            *o = -(s.k_subgrade * (q[sup.ballast] - u) + s.c_subgrade * (v[sup.ballast] - du));
        }
    }

    /// The generalised force vector of vertical loads: `loads` as (x, F) with F the downward
    /// load (positive in compression, as the bridge's `force[j]`); adds −F·N(x)ᵀ to `f`.
    pub fn add_loads(&self, loads: &[(f64, f64)], f: &mut [f64]) {
        for &(x, force) in loads {
            for (dof, n) in self.rail_shape(x) {
                f[dof] -= force * n;
            }
        }
    }
}

/// The track's response in time under moving loads: Newmark's average-acceleration rule
/// (trapezoidal, second order, unconditionally stable, no numerical damping) with the
/// effective stiffness K + (4/h²)M + (2/h)C factorised once (Cholesky: it is symmetric positive definite).
#[derive(Debug, Clone)]
pub struct MovingLoadStepper {
    h: f64,
    /// The Cholesky factor of K + (4/h²)M + (2/h)C (symmetric positive definite).
    lu: BandedCholesky,
    /// q, m / rad.
    pub q: Vec<f64>,
    /// q̇.
    pub v: Vec<f64>,
    /// q̈.
    pub a: Vec<f64>,
    work: Vec<f64>,
    rhs: Vec<f64>,
}

impl MovingLoadStepper {
    /// The Cholesky factor of K + (4/h²)M + (2/h)C, for a valid step h.
    fn effective(track: &Track, h: f64) -> Result<BandedCholesky, ParamError> {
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
        Banded::combine(&[
            (1.0, &track.k),
            (4.0 / (h * h), &track.m),
            (2.0 / h, &track.c),
        ])
        .cholesky()
        .ok_or_else(|| invalid("the effective stiffness could not be factorised"))
    }

    /// The stepper with step h (s), at rest in the static deflection under `loads` (x, F).
    pub fn new(track: &Track, h: f64, loads: &[(f64, f64)]) -> Result<Self, ParamError> {
        let lu = Self::effective(track, h)?;
        let n = track.dof();
        let mut q = vec![0.0; n];
        track.add_loads(loads, &mut q);
        track
            .k
            .factor()
            .ok_or_else(|| ParamError::Invalid {
                name: "h".into(),
                value: h,
                reason: "the effective stiffness could not be factorised".into(),
            })?
            .solve(&mut q);
        Ok(Self {
            h,
            lu,
            q,
            v: vec![0.0; n],
            a: vec![0.0; n],
            work: vec![0.0; n],
            rhs: vec![0.0; n],
        })
    }

    /// The step h, s.
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// The same state (q, q̇, q̈) with the step h instead: only the effective stiffness is
    /// factorised again.
    pub fn with_step(&self, track: &Track, h: f64) -> Result<Self, ParamError> {
        Ok(Self {
            h,
            lu: Self::effective(track, h)?,
            ..self.clone()
        })
    }

    /// Advances one step to the loads `loads_next` (x, F) at the end of the step (the
    /// trapezoidal rule takes the force at both ends of the step; no allocation), on the
    /// ground.
    pub fn step(&mut self, track: &Track, loads_next: &[(f64, f64)]) {
        self.step_on_base(track, loads_next, &[], &[]);
    }

    /// [`step`](Self::step) with the base under the supports moving: `base_z`, `base_v` its
    /// displacement and velocity at each support at the end of the step
    /// ([`Track::add_base_motion`]).
    pub fn step_on_base(
        &mut self,
        track: &Track,
        loads_next: &[(f64, f64)],
        base_z: &[f64],
        base_v: &[f64],
    ) {
        let h = self.h;
        let n = self.q.len();
        // Solved for the increment: S₀·Δq = f_{k+1} − K·q + C·v + M(4/h·v + a) (the same rule
        // rearranged; the new acceleration 4/h²·Δq − 4/h·v − a then carries no cancellation
        // of q's digits, so a very short step keeps it accurate). M, C and K in one pass.
        for i in 0..n {
            self.work[i] = 4.0 / h * self.v[i] + self.a[i];
        }
        track.m.mul_add_pair_sub(
            &self.work,
            (&track.c, &self.v),
            (&track.k, &self.q),
            &mut self.rhs,
        );
        track.add_loads(loads_next, &mut self.rhs);
        track.add_base_motion(base_z, base_v, &mut self.rhs);
        self.lu.solve(&mut self.rhs);
        let state = self
            .q
            .iter_mut()
            .zip(self.v.iter_mut())
            .zip(self.a.iter_mut());
        for (((q, v), a), dq) in state.zip(&self.rhs) {
            let v_new = 2.0 / h * dq - *v;
            *a = 4.0 / (h * h) * dq - 4.0 / h * *v - *a;
            *v = v_new;
            *q += dq;
        }
    }
}

/// The track's response in time under moving loads with the generalised-α rule (J. Chung,
/// G. M. Hulbert, J. Appl. Mech. 60 (1993) 371–375): second order, unconditionally stable, and
/// it damps the modes the step does not resolve — the spectral radius at ωh → ∞ is ρ∞
/// (α_m = (2ρ∞ − 1)/(ρ∞ + 1), α_f = ρ∞/(ρ∞ + 1), γ = ½ − α_m + α_f, β = ¼(1 − α_m + α_f)²).
/// The rail's own modes are undamped (the pads damp only what moves them), so with Newmark's
/// rule ([`MovingLoadStepper`]) the modes above ~1/(πh) ring on; this rule damps them. (On the
/// discrete track that alone does not make the step converge above ~5 µs: docs/track.md, c′.)
#[derive(Debug, Clone)]
pub struct AlphaStepper {
    h: f64,
    alpha_m: f64,
    alpha_f: f64,
    gamma: f64,
    beta: f64,
    lu: BandedLu<f64>,
    /// q, m / rad.
    pub q: Vec<f64>,
    /// q̇.
    pub v: Vec<f64>,
    /// q̈.
    pub a: Vec<f64>,
    f_prev: Vec<f64>,
    f_next: Vec<f64>,
    work: Vec<f64>,
    prod: Vec<f64>,
    rhs: Vec<f64>,
}

impl AlphaStepper {
    /// The stepper with step h (s) and high-frequency spectral radius ρ∞ (0 … 1; 1 is
    /// undamped), at rest in the static deflection under `loads` (x, F).
    pub fn new(
        track: &Track,
        h: f64,
        rho_inf: f64,
        loads: &[(f64, f64)],
    ) -> Result<Self, ParamError> {
        let bad = |name: &str, value: f64, reason: &str| ParamError::Invalid {
            name: name.into(),
            value,
            reason: reason.into(),
        };
        if !(h.is_finite() && h > 0.0) {
            return Err(bad(
                "h",
                h,
                "the step must be a positive finite number of seconds",
            ));
        }
        if !(0.0..=1.0).contains(&rho_inf) {
            return Err(bad(
                "rho_inf",
                rho_inf,
                "the spectral radius must be in 0 … 1",
            ));
        }
        let alpha_m = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0);
        let alpha_f = rho_inf / (rho_inf + 1.0);
        let gamma = 0.5 - alpha_m + alpha_f;
        let beta = 0.25 * (1.0 - alpha_m + alpha_f).powi(2);
        let s = Banded::combine(&[
            (1.0 - alpha_m, &track.m),
            ((1.0 - alpha_f) * gamma * h, &track.c),
            ((1.0 - alpha_f) * beta * h * h, &track.k),
        ]);
        let singular = || bad("h", h, "the step's matrix could not be factorised");
        let lu = s.factor().ok_or_else(singular)?;
        let n = track.dof();
        let mut f_prev = vec![0.0; n];
        track.add_loads(loads, &mut f_prev);
        let mut q = f_prev.clone();
        track.k.factor().ok_or_else(singular)?.solve(&mut q);
        Ok(Self {
            h,
            alpha_m,
            alpha_f,
            gamma,
            beta,
            lu,
            q,
            v: vec![0.0; n],
            a: vec![0.0; n],
            f_prev,
            f_next: vec![0.0; n],
            work: vec![0.0; n],
            prod: vec![0.0; n],
            rhs: vec![0.0; n],
        })
    }

    /// Advances one step to the loads `loads_next` (x, F) at the end of the step (no
    /// allocation).
    pub fn step(&mut self, track: &Track, loads_next: &[(f64, f64)]) {
        let (h, am, af, g, b) = (self.h, self.alpha_m, self.alpha_f, self.gamma, self.beta);
        self.f_next.iter_mut().for_each(|x| *x = 0.0);
        track.add_loads(loads_next, &mut self.f_next);
        for ((r, fn1), fp) in self.rhs.iter_mut().zip(&self.f_next).zip(&self.f_prev) {
            *r = (1.0 - af) * fn1 + af * fp;
        }
        // − M·α_m·a
        track.m.mul(&self.a, &mut self.prod);
        for (r, p) in self.rhs.iter_mut().zip(&self.prod) {
            *r -= am * p;
        }
        // − C·[(1 − α_f)(v + h(1 − γ)a) + α_f v]
        for ((w, v), a) in self.work.iter_mut().zip(&self.v).zip(&self.a) {
            *w = v + (1.0 - af) * h * (1.0 - g) * a;
        }
        track.c.mul(&self.work, &mut self.prod);
        for (r, p) in self.rhs.iter_mut().zip(&self.prod) {
            *r -= p;
        }
        // − K·[(1 − α_f)(q + h v + h²(½ − β)a) + α_f q]
        for (((w, q), v), a) in self.work.iter_mut().zip(&self.q).zip(&self.v).zip(&self.a) {
            *w = q + (1.0 - af) * (h * v + h * h * (0.5 - b) * a);
        }
        track.k.mul(&self.work, &mut self.prod);
        for (r, p) in self.rhs.iter_mut().zip(&self.prod) {
            *r -= p;
        }
        self.lu.solve(&mut self.rhs);
        let state = self
            .q
            .iter_mut()
            .zip(self.v.iter_mut())
            .zip(self.a.iter_mut());
        for (((q, v), a), a_new) in state.zip(&self.rhs) {
            *q += h * *v + h * h * ((0.5 - b) * *a + b * a_new);
            *v += h * ((1.0 - g) * *a + g * a_new);
            *a = *a_new;
        }
        std::mem::swap(&mut self.f_prev, &mut self.f_next);
    }
}
