//! One RailVehicle instance: the parameters, the exact discrete-time simulation and FMU
//! states, on the shared [`Core`] (call-sequence state machine, logging). Safe Rust only;
//! the editions reach it through [`crate::fmu::faces`].
//!
//! # What a communication step computes
//!
//! The model is linear, M q̈ + C q̇ + K q = K_u u + C_u u̇, in the state
//! x = [q; q̇ − M⁻¹C_u u] of [`crate::linear::statespace`]. `DoStep(t, h)` advances x
//! *exactly* (matrix exponential, cached per step size) under the input
//!
//! * **held** over the step, u(t + τ) = u(t) (the FMI default), or
//! * **linear** over the step, u(t + τ) = u(t) + τ·u̇, when `SetRealInputDerivatives` gave
//!   first derivatives (order 1) for this step; they are reset to 0 after each step.
//!
//! With `irregularity_source = 1` the inputs `eta[j]` are ignored: wheelset j sees
//! η(V·t + s_j) of one seeded realisation of the spectrum, and its exact rate V·dη/dx at the
//! start of the step is used as the input derivative (so the dampers of the rigid track see it).
//!
//! # The external track (`track_model = 5`) and the wheel loads
//!
//! On the external track the far end of wheelset j's Hertz contact is u_j = η_j + rail_z_j
//! (values and input derivatives add), `rail_z` coming from another model (a track or bridge
//! FMU). In track models 1–4 the rail is part of this model, so a non-zero `rail_z` (or
//! derivative) makes the next `DoStep` fail before anything changes. On every track
//! `wheel_load[j]` = Q_j0 + `contact_force[j]`, Q_j0 the static load of the model's own
//! equilibrium under gravity ([`Model::static_wheel_loads`]); `contact_lost[j]` is
//! `wheel_load[j] < 0` after the last step — the linear contact is then in tension, which a
//! real wheel cannot be: the onset is logged as a warning and that step returns Warning
//! (the simulation goes on, linearly). `x_wheelset[j]` = x_start + V·t − (s_1 − s_j).
//!
//! # Outputs are left limits
//!
//! At the end of each step the outputs are computed from the new state and the input that was
//! used *over that step*, evaluated at its end (u + h·u̇, or the held u), and stored in a
//! buffer that `GetReal` reads. They are the left limits y(t_{k+1}⁻). An input set at the
//! new communication point acts over the *next* step only, so it does not change the outputs
//! now: `ModelStructure/Outputs` honestly declares `dependencies=""`, a master needs no
//! algebraic loop through this FMU, and `GetDirectionalDerivative` of an output with respect
//! to an input returns 0 after initialisation (consistent with the declared dependencies).
//! For the carbody accelerations this is also the physical value: the carbody is not directly
//! coupled to the track, so its acceleration has no jump when an input jumps; a rigid-track
//! contact force (a damper on η) does jump, and its left limit is what the last step produced.
//!
//! At `ExitInitializationMode` the state starts in **static equilibrium** with the inputs
//! at the start time (K q = K_u u, q̇ = 0), and the outputs are computed from it. During
//! initialisation mode the outputs do depend on the inputs and the parameters (no
//! `dependencies` attribute in `InitialUnknowns`); there `GetDirectionalDerivative`
//! returns ∂y₀/∂u₀ of that equilibrium.
//!
//! # Allocation
//!
//! `DoStep`, `SetReal` and `GetReal` do not allocate after initialisation, with two
//! documented exceptions: the first step with a new step size computes and caches its
//! discretisation (an LRU of [`DISCRETE_CACHE`] entries keyed by the bits of h; masters that
//! compute communication points as t₀ + n·h produce a few step sizes that differ in the last
//! bits: fmpy's 10 000 steps of 1 ms use 13, i.e. 13 discretisations), and a call trace
//! (`logCalls`) formats into a preallocated buffer. Error messages also use that buffer. The model is built (and allocates) at
//! `ExitInitializationMode`, or when an output is read during initialisation mode.
//!

use super::generator::Generator;
use super::rates::{InputJet, OutputRates};
use super::snapshot::Snapshot;
use super::variables::{
    defaults, equipment_code, equipment_from_code, output_signals, variables, ExtraReal, IntParam,
    VarKind, COORDS, N_OUT, OUT_CONTACT,
};
use crate::fmu::base::Status;
use crate::fmu::base::{fail, Call, Core, Failure, Interface, Mode, Res, TIME_TOLERANCE};
use crate::fmu::faces::{Derivatives, DiscreteStep, ModelInstance, Snapshots, Variables};
use crate::fmu::log::Category;
use crate::fmu::log::LogTarget;
use crate::fmu::registry::StateData;
use crate::fmu::variable::VarIndex;
use crate::linear::statespace::{all_finite, ColumnMajor, Discrete, OutputMap, StateSpace};
use crate::linear::SecondOrder;
use crate::model::{Model, TrackModel, G, N_INPUTS};
use crate::params::{Params, PARAMS};
use nalgebra::DMatrix;
use std::ffi::c_char;
use std::ffi::{CStr, CString};
use std::fmt;

/// Number of step sizes whose discretisation is kept (least recently used is replaced).
pub const DISCRETE_CACHE: usize = 8;

/// Every parameter of the FMU (what the model is built from). Integers are kept as set, and
/// checked when the model is built.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// The [`PARAMS`] constants (`bending_modes` and `equipment` here are ignored: the Integer
    /// parameters below are used).
    pub params: Params,
    /// `speed`, m/s.
    pub speed: f64,
    /// `generator.f_min`, Hz.
    pub f_min: f64,
    /// `generator.f_max`, Hz.
    pub f_max: f64,
    /// `x_start`, m.
    pub x_start: f64,
    /// The Integer parameters, [`IntParam`] order.
    pub ints: [i32; 6],
    /// `spectrum`.
    pub spectrum: CString,
}

impl Default for Settings {
    fn default() -> Self {
        let params = Params::default();
        let mut ints = [0; 6];
        ints[IntParam::TrackModel as usize] = defaults::TRACK_MODEL;
        ints[IntParam::IrregularitySource as usize] = defaults::IRREGULARITY_SOURCE;
        ints[IntParam::BendingModes as usize] = params.bending_modes as i32;
        ints[IntParam::Equipment as usize] = equipment_code(params.equipment);
        ints[IntParam::Seed as usize] = defaults::SEED;
        ints[IntParam::GeneratorLines as usize] = defaults::LINES;
        Settings {
            params,
            speed: defaults::SPEED,
            f_min: defaults::F_MIN,
            f_max: defaults::F_MAX,
            x_start: defaults::X_START,
            ints,
            spectrum: CString::new(defaults::SPECTRUM).expect("no NUL in the default spectrum"),
        }
    }
}

impl Settings {
    /// Number of Real parameters in the serialized layout: [`PARAMS`], then speed, f_min,
    /// f_max, x_start.
    pub const N_REAL: usize = PARAMS.len() + 4;

    /// The Real parameters in serialized order (no allocation).
    pub fn real(&self, i: usize) -> f64 {
        match i.checked_sub(PARAMS.len()) {
            None => PARAMS[i].get(&self.params),
            Some(0) => self.speed,
            Some(1) => self.f_min,
            Some(2) => self.f_max,
            Some(_) => self.x_start,
        }
    }

    /// Sets a Real parameter by serialized index.
    pub fn set_real(&mut self, i: usize, v: f64) {
        match i.checked_sub(PARAMS.len()) {
            None => PARAMS[i].set(&mut self.params, v),
            Some(0) => self.speed = v,
            Some(1) => self.f_min = v,
            Some(2) => self.f_max = v,
            Some(_) => self.x_start = v,
        }
    }

    fn real_name(i: usize) -> &'static str {
        match i.checked_sub(PARAMS.len()) {
            None => PARAMS[i].name,
            Some(0) => "speed",
            Some(1) => "generator.f_min",
            Some(2) => "generator.f_max",
            Some(_) => "x_start",
        }
    }

    /// Feeds the settings' serialized bytes (the parameter block of an FMU state) to `f`.
    pub fn visit_bytes(&self, f: &mut dyn FnMut(&[u8])) {
        f(&(Self::N_REAL as u32).to_le_bytes());
        for i in 0..Self::N_REAL {
            f(&self.real(i).to_le_bytes());
        }
        f(&(self.ints.len() as u32).to_le_bytes());
        for v in self.ints {
            f(&v.to_le_bytes());
        }
        let s = self.spectrum.as_bytes();
        f(&(s.len() as u32).to_le_bytes());
        f(s);
    }

    /// FNV-1a (64 bit) of [`Settings::visit_bytes`]: equal settings, equal fingerprints.
    pub fn fingerprint(&self) -> u64 {
        let mut h = crate::fmu::state_bytes::Fnv1a::new();
        self.visit_bytes(&mut |b| h.write(b));
        h.finish()
    }

    /// Names the first parameter that differs (for error messages).
    pub fn first_difference(&self, other: &Settings) -> String {
        for i in 0..Self::N_REAL {
            let (a, b) = (self.real(i), other.real(i));
            if a.to_bits() != b.to_bits() {
                return format!("{} = {a} vs {b}", Self::real_name(i));
            }
        }
        for (k, ip) in IntParam::ALL.iter().enumerate() {
            if self.ints[k] != other.ints[k] {
                return format!("{} = {} vs {}", int_name(*ip), self.ints[k], other.ints[k]);
            }
        }
        format!(
            "spectrum = {:?} vs {:?}",
            self.spectrum.to_string_lossy(),
            other.spectrum.to_string_lossy()
        )
    }
}

fn int_name(ip: IntParam) -> &'static str {
    match ip {
        IntParam::TrackModel => "track_model",
        IntParam::IrregularitySource => "irregularity_source",
        IntParam::BendingModes => "bending_modes",
        IntParam::Equipment => "equipment",
        IntParam::Seed => "seed",
        IntParam::GeneratorLines => "generator.lines",
    }
}

/// The discretisations for the step sizes seen recently (LRU, keyed by the bits of h).
struct DiscreteCache {
    entries: Vec<(u64, u64, Discrete)>,
    tick: u64,
    #[cfg(test)]
    misses: usize,
}

impl DiscreteCache {
    fn new() -> Self {
        DiscreteCache {
            entries: Vec::with_capacity(DISCRETE_CACHE),
            tick: 0,
            #[cfg(test)]
            misses: 0,
        }
    }

    /// The discretisation for step h, computed on the first use of h; `None` if h is too
    /// large to discretise ([`StateSpace::max_step`]). That bound is checked on a miss only:
    /// a cached h passed it, and ‖[A B]‖₁ costs more than the step itself.
    fn get(&mut self, ss: &StateSpace, out: &DMatrix<f64>, h: f64) -> Option<&Discrete> {
        self.tick += 1;
        let key = h.to_bits();
        let slot = match self.entries.iter().position(|e| e.0 == key) {
            Some(i) => i,
            None => {
                if h > ss.max_step() {
                    return None;
                }
                #[cfg(test)]
                {
                    self.misses += 1;
                }
                let d = Discrete::with_outputs(ss, h, out);
                if self.entries.len() < DISCRETE_CACHE {
                    self.entries.push((key, 0, d));
                    self.entries.len() - 1
                } else {
                    let lru = (0..self.entries.len())
                        .min_by_key(|&i| self.entries[i].1)
                        .unwrap_or(0);
                    self.entries[lru] = (key, 0, d);
                    lru
                }
            }
        };
        self.entries[slot].1 = self.tick;
        Some(&self.entries[slot].2)
    }
}

/// Length of each of [`Simulation::maps`]: the 2n state entries (n ≤ every coordinate of every
/// model), at most N_OUT dense rows, 2·4 input values and a 0 fit, and u8 indices cover it.
const MAP_LEN: usize = 256;
/// Longest `GetReal` request that [`Simulation::repeat`] keeps (every output twice over).
const REPEAT_MAX: usize = 2 * N_OUT;

/// A request of outputs: value references and their places in a map buffer.
struct Request {
    vrs: Vec<u32>,
    places: Vec<u8>,
}

/// Length of the output gathers: 128 entries, so that an index below 0x80 (the fast path's
/// output codes) needs no bounds check.
const GATHER_LEN: usize = 128;
const _: () = assert!(N_OUT < GATHER_LEN);
/// The outputs in their own order (the gather of the instance's `outputs`).
const IN_ORDER: [u8; GATHER_LEN] = {
    let mut g = [0u8; GATHER_LEN];
    let mut i = 0;
    while i < N_OUT {
        g[i] = i as u8;
        i += 1;
    }
    g
};
const _: () = assert!(2 * COORDS.len() + N_OUT + 2 * N_INPUTS < MAP_LEN);

/// The output map y = C_x x + D_u u + D_u̇ u̇ over z = [x; u; u̇]: most outputs are one entry
/// 1 of z (displacements, velocities on the elastic track): copies; some are 0 (coordinates
/// the track model lacks); the others (carbody accelerations, contact forces, velocities on
/// the rigid track) are the rows of one dense matrix, multiplied by the state kernel's
/// column-wise fused multiply–adds.
pub(crate) struct SparseOutputs {
    /// (output, column in z): y = z[column].
    copies: Vec<(usize, usize)>,
    /// Outputs without entries (0).
    zeros: Vec<usize>,
    /// The outputs computed by `dense`, in its row order.
    dense_rows: Vec<usize>,
    /// Those rows of [C | D_u | D_u̇] (the step computes them with the state,
    /// [`Discrete::with_outputs`]).
    dense_m: DMatrix<f64>,
    dense: ColumnMajor,
}

impl SparseOutputs {
    fn new(out: &OutputMap) -> Self {
        let (n_rows, nx) = out.cx.shape();
        let mut copies = Vec::new();
        let mut zeros = Vec::new();
        let mut dense_rows = Vec::new();
        let z_row = |i: usize, c: usize| out.z_entry(i, c);
        let nz = nx + 2 * N_INPUTS;
        for i in 0..n_rows {
            let entries: Vec<(usize, f64)> = (0..nz)
                .map(|c| (c, z_row(i, c)))
                .filter(|&(_, v)| v != 0.0)
                .collect();
            match entries[..] {
                [] => zeros.push(i),
                [(c, 1.0)] => copies.push((i, c)),
                _ => dense_rows.push(i),
            }
        }
        let m = DMatrix::from_fn(dense_rows.len(), nz, |r, c| z_row(dense_rows[r], c));
        SparseOutputs {
            copies,
            zeros,
            dense: ColumnMajor::new(&m),
            dense_m: m,
            dense_rows,
        }
    }

    /// Where each output is in a [`Simulation::maps`] buffer (2n = `nx` state entries, the dense
    /// rows, u, u̇, 0).
    fn gather(&self, nx: usize) -> Result<[u8; GATHER_LEN], String> {
        let p = self.dense_rows.len();
        let zero = nx + p + 2 * N_INPUTS;
        let mut g = [zero; N_OUT];
        for &(i, c) in &self.copies {
            // z = [x; u; u̇]: x in front, the inputs after the dense rows.
            g[i] = if c < nx { c } else { c + p };
        }
        for (r, &i) in self.dense_rows.iter().enumerate() {
            g[i] = nx + r;
        }
        let mut out = [0u8; GATHER_LEN];
        for (o, v) in out.iter_mut().zip(g) {
            // u8 indices into a MAP_LEN = 256 buffer: the gather needs no bounds checks.
            *o = u8::try_from(v).map_err(|_| "internal: output map too large".to_string())?;
        }
        Ok(out)
    }

    /// The number of dense rows (the length of [`SparseOutputs::apply`]'s `work`).
    pub(crate) fn dense_len(&self) -> usize {
        self.dense_rows.len()
    }

    /// y = S·z into `y` (every output written; no allocation); `work` has one entry per
    /// dense row.
    pub(crate) fn apply(&self, z: &[f64], y: &mut [f64], work: &mut [f64]) {
        for &i in &self.zeros {
            y[i] = 0.0;
        }
        for &(i, c) in &self.copies {
            y[i] = z[c];
        }
        self.dense.mul(z, work);
        for (&i, &v) in self.dense_rows.iter().zip(work.iter()) {
            y[i] = v;
        }
    }
}

/// The Real inputs and the derivatives given for the next step (reset to 0 after each step).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inputs {
    /// `eta[j]`, m.
    pub eta: [f64; N_INPUTS],
    /// dη_j/dt for the next step, m/s.
    pub eta_der: [f64; N_INPUTS],
    /// `rail_z[j]`, m.
    pub rail_z: [f64; N_INPUTS],
    /// d rail_z_j/dt for the next step, m/s.
    pub rail_z_der: [f64; N_INPUTS],
    /// d²η_j/dt² for the next step, m/s² (order 2).
    pub eta_der2: [f64; N_INPUTS],
    /// d² rail_z_j/dt² for the next step, m/s² (order 2).
    pub rail_z_der2: [f64; N_INPUTS],
    /// `eta_rate[j]`, m/s (Model Exchange's rate of `eta[j]`).
    pub eta_rate: [f64; N_INPUTS],
}

/// The built model of an initialised instance and its preallocated work space.
pub(super) struct Simulation {
    fingerprint: u64,
    pub(super) ss: StateSpace,
    pub(super) sparse_out: SparseOutputs,
    /// The full output map y = C_x x + D_u u + D_u̇ u̇ (directional derivatives).
    pub(super) out_map: OutputMap,
    /// Model Exchange: the position in [`COORDS`] of each of the model's coordinates.
    pub(super) slot: Vec<usize>,
    /// Model Exchange: [A | B], multiplied by [x; u] for ẋ.
    pub(super) ab: ColumnMajor,
    /// Model Exchange: ẋ (work space of `GetDerivatives`).
    pub(super) ab_dx: Vec<f64>,
    /// x in static equilibrium per unit input: [K⁻¹K_u; −M⁻¹C_u] (2n×4).
    x_eq: DMatrix<f64>,
    /// ∂y₀/∂u₀ of the initial outputs (N_OUT×4).
    init_jacobian: DMatrix<f64>,
    /// The length 2n of the state x, which lives in `maps[front][..nx]` (a step writes
    /// x_{k+1} into the other buffer and swaps: no copy, issue 16).
    pub(super) nx: usize,
    /// z = [x; u; u̇] for the output map.
    z: Vec<f64>,
    /// The dense rows of the output map (work space of [`SparseOutputs::apply`]).
    dense_y: Vec<f64>,
    /// Two buffers for [`Discrete::map`]'s result: x_{k+1}, then the dense output rows; after
    /// them the input's value and rate at the end of the step, and a 0 (the rest unused).
    /// `maps[front]` holds the state x and the last step's outputs; a step writes the other
    /// and makes it the front only if it succeeds, so a refused step leaves the state and the
    /// outputs as they were. Their fixed
    /// length of 256 lets `gather`'s u8 indices read them without bounds checks.
    pub(super) maps: Box<[[f64; MAP_LEN]; 2]>,
    pub(super) front: usize,
    /// The outputs are those of the last step, still in `maps[front]` (gathered when read:
    /// a step alone does not copy 55 outputs, issue 16); false once anything else computed
    /// the instance's `outputs`.
    pub(super) outputs_in_map: bool,
    /// Where each output is in a map buffer (the rest 0).
    gather: [u8; GATHER_LEN],
    /// The last `GetReal` request of outputs only, resolved through `gather`.
    repeat: Request,
    /// The used length of each map buffer.
    map_len: usize,
    cache: DiscreteCache,
    pub(super) generator: Option<Generator>,
    positions: [f64; N_INPUTS],
    /// Static wheel loads Q_j0 (N) of the model under gravity [`G`].
    pub(super) static_loads: [f64; N_INPUTS],
    /// track_model = 5: the contact's far end is eta + rail_z.
    pub(super) external: bool,
    /// [A | B] for the output derivatives (used only when they are asked for).
    rates: OutputRates,
    /// The input the outputs were computed with, at the communication point: the last
    /// step's at its end, or the first step's at the start time ([`super::rates`]).
    pub(super) last: InputJet,
}

impl Simulation {
    /// Validates the settings and builds the model, its state space and output map.
    pub(super) fn build(s: &Settings) -> Result<Simulation, String> {
        let code = s.ints[IntParam::TrackModel as usize];
        let track = TrackModel::from_code(code).ok_or_else(|| {
            format!(
                "invalid parameter track_model = {code}: expected 1 (rigid, 7 DOF), 2 (elastic, 15 DOF), \
                 3 (extended-rigid, 18 DOF), 4 (extended-elastic, 22 DOF) or 5 (external track, 11 DOF)"
            )
        })?;
        let mut p = s.params.clone();
        let bm = s.ints[IntParam::BendingModes as usize];
        p.bending_modes = u32::try_from(bm)
            .map_err(|_| format!("invalid parameter bending_modes = {bm}: expected 1 or 2"))?;
        let eq = s.ints[IntParam::Equipment as usize];
        p.equipment = equipment_from_code(eq).ok_or_else(|| {
            format!(
                "invalid parameter equipment = {eq}: expected 0 (none), 1 (rigid) or 2 (elastic)"
            )
        })?;
        let source = s.ints[IntParam::IrregularitySource as usize];
        if !(0..=1).contains(&source) {
            return Err(format!(
                "invalid parameter irregularity_source = {source}: expected 0 (inputs eta[j]) or 1 (internal generator)"
            ));
        }
        if !(s.speed.is_finite() && s.speed > 0.0) {
            return Err(format!(
                "invalid parameter speed = {}: the running speed must be positive and finite (m/s)",
                s.speed
            ));
        }
        if !s.x_start.is_finite() {
            return Err(format!(
                "invalid parameter x_start = {}: must be finite (m)",
                s.x_start
            ));
        }
        let model = Model::build(&p, track).map_err(|e| e.to_string())?;
        let static_loads = model.static_wheel_loads(G);
        let sys = SecondOrder::assemble(&model);
        let ss = StateSpace::new(&sys);
        let n = ss.dof;

        let signals = output_signals(&model, track)?;
        let out = ss.outputs(&signals);

        // Static equilibrium K q = K_u u (minimum-norm where K is singular, e.g. a free
        // longitudinal chain of the extended models without a traction link), q̇ = 0.
        let svd = sys.k.clone().svd(true, true);
        let eps = 1e-12 * svd.singular_values.max();
        let q_eq = svd
            .solve(&sys.ku, eps)
            .map_err(|e| format!("internal: {e}"))?;
        let mut x_eq = DMatrix::zeros(2 * n, N_INPUTS);
        x_eq.view_mut((0, 0), (n, N_INPUTS)).copy_from(&q_eq);
        x_eq.view_mut((n, 0), (n, N_INPUTS))
            .copy_from(&(-&ss.minv_cu));
        let init_jacobian = &out.cx * &x_eq + &out.du;

        let generator = if source == 1 {
            let lines = s.ints[IntParam::GeneratorLines as usize];
            let lines = usize::try_from(lines)
                .ok()
                .filter(|l| (1..=100_000).contains(l))
                .ok_or_else(|| {
                    format!("invalid parameter generator.lines = {lines}: expected 1 … 100000")
                })?;
            let seed = u64::from(s.ints[IntParam::Seed as usize] as u32);
            let name = s.spectrum.to_string_lossy();
            Some(Generator::new(
                &name, s.speed, seed, s.f_min, s.f_max, lines,
            )?)
        } else {
            None
        };
        let sparse_out = SparseOutputs::new(&out);
        let slot = model
            .coords
            .iter()
            .map(|c| {
                COORDS
                    .iter()
                    .position(|k| k == c)
                    .ok_or_else(|| format!("internal: coordinate {} is not in COORDS", c.name()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut ab = DMatrix::zeros(2 * n, 2 * n + N_INPUTS);
        ab.view_mut((0, 0), (2 * n, 2 * n)).copy_from(&ss.a);
        ab.view_mut((0, 2 * n), (2 * n, N_INPUTS)).copy_from(&ss.b);
        Ok(Simulation {
            slot,
            ab: ColumnMajor::new(&ab),
            ab_dx: vec![0.0; 2 * n],
            out_map: out,
            fingerprint: s.fingerprint(),
            dense_y: vec![0.0; sparse_out.dense_rows.len()],
            maps: Box::new([[0.0; MAP_LEN]; 2]),
            front: 0,
            outputs_in_map: false,
            // Allocated here, so that no call on the step path allocates.
            repeat: Request {
                vrs: Vec::with_capacity(REPEAT_MAX),
                places: Vec::with_capacity(REPEAT_MAX),
            },
            map_len: 2 * n + sparse_out.dense_rows.len() + 2 * N_INPUTS + 1,
            gather: sparse_out.gather(2 * n)?,
            sparse_out,
            x_eq,
            init_jacobian,
            nx: 2 * n,
            z: vec![0.0; 2 * n + 2 * N_INPUTS],
            cache: DiscreteCache::new(),
            generator,
            positions: p.wheelset_positions(),
            static_loads,
            external: track == TrackModel::External,
            rates: OutputRates::new(&ss),
            last: InputJet::default(),
            ss,
        })
    }

    /// The state x (2n entries).
    #[inline(always)]
    pub(super) fn x(&self) -> &[f64] {
        &self.maps[self.front][..self.nx]
    }

    /// The state x, to be written.
    #[inline(always)]
    pub(super) fn x_mut(&mut self) -> &mut [f64] {
        &mut self.maps[self.front][..self.nx]
    }

    /// The input over the step starting at t: the generator's exact value and rate, or the
    /// inputs with the derivatives given for this step; on the external track (5) plus the
    /// rail displacement and its derivative.
    #[inline(always)]
    fn input_at(&self, t: f64, io: &Inputs) -> ([f64; N_INPUTS], [f64; N_INPUTS], [f64; N_INPUTS]) {
        let (mut u, mut du, mut ddu) = match &self.generator {
            Some(g) => {
                let mut u = [0.0; N_INPUTS];
                let mut du = [0.0; N_INPUTS];
                for j in 0..N_INPUTS {
                    (u[j], du[j]) = g.eval_time(t, self.positions[j]);
                }
                (u, du, [0.0; N_INPUTS])
            }
            None => (io.eta, io.eta_der, io.eta_der2),
        };
        if self.external {
            for j in 0..N_INPUTS {
                u[j] += io.rail_z[j];
                du[j] += io.rail_z_der[j];
                ddu[j] += io.rail_z_der2[j];
            }
        }
        (u, du, ddu)
    }

    /// Model Exchange's input at time t: the generator's exact value and rate, or `eta` with
    /// `eta_rate` (plus `rail_z` on the external track, whose contact has no damper, so its
    /// rate is not needed).
    pub(super) fn input_now(&self, t: f64, io: &Inputs) -> ([f64; N_INPUTS], [f64; N_INPUTS]) {
        let (mut u, du) = match &self.generator {
            Some(g) => {
                let mut u = [0.0; N_INPUTS];
                let mut du = [0.0; N_INPUTS];
                for j in 0..N_INPUTS {
                    (u[j], du[j]) = g.eval_time(t, self.positions[j]);
                }
                (u, du)
            }
            None => (io.eta, io.eta_rate),
        };
        if self.external {
            for (u, r) in u.iter_mut().zip(io.rail_z) {
                *u += r;
            }
        }
        (u, du)
    }

    /// y = C_x x + D_u u + D_u̇ u̇ into `outputs` (no allocation).
    pub(super) fn compute_outputs(
        &mut self,
        u: &[f64; N_INPUTS],
        du: &[f64; N_INPUTS],
        outputs: &mut [f64; N_OUT],
    ) {
        let nx = self.nx;
        let front = self.front;
        self.z[..nx].copy_from_slice(&self.maps[front][..nx]);
        self.z[nx..nx + N_INPUTS].copy_from_slice(u);
        self.z[nx + N_INPUTS..nx + 2 * N_INPUTS].copy_from_slice(du);
        self.sparse_out.apply(&self.z, outputs, &mut self.dense_y);
        self.outputs_in_map = false;
    }

    /// Completes the back map buffer with `u_end`, `du_end` (and the 0 after them) and says
    /// whether they are finite (those of the new state and the dense output rows before them
    /// are [`Discrete::map`]'s answer; every output is one of these).
    fn finish_map(&mut self, u_end: &[f64; N_INPUTS], du_end: &[f64; N_INPUTS]) -> bool {
        let tail = self.map_len - 2 * N_INPUTS - 1;
        let back = &mut self.maps[1 - self.front];
        back[tail..tail + N_INPUTS].copy_from_slice(u_end);
        back[tail + N_INPUTS..tail + 2 * N_INPUTS].copy_from_slice(du_end);
        all_finite(&back[tail..tail + 2 * N_INPUTS])
    }

    /// Whether every wheel load of the last step, Q_j0 + `contact_force[j]` as
    /// [`Instance::wheel_load`] computes it, is ≥ 0 (the step path's test of
    /// [`Instance::update_contact`]'s common case; valid while `outputs_in_map`).
    #[inline(always)]
    fn all_in_contact(&self) -> bool {
        let (map, gather) = self.step_outputs();
        (0..N_INPUTS).fold(true, |all, j| {
            all & (self.static_loads[j] + map[usize::from(gather[OUT_CONTACT + j])] >= 0.0)
        })
    }

    /// The front map buffer and where each output is in it.
    #[inline(always)]
    fn step_outputs(&self) -> (&[f64; MAP_LEN], &[u8; GATHER_LEN]) {
        (&self.maps[self.front], &self.gather)
    }

    /// The outputs of the last step, gathered from the front map buffer.
    fn gather_outputs(&self, y: &mut [f64; N_OUT]) {
        let (map, gather) = self.step_outputs();
        for (y, &k) in y.iter_mut().zip(gather) {
            *y = map[usize::from(k)];
        }
    }

    /// Static equilibrium with the input u, and the outputs there.
    fn equilibrium(
        &mut self,
        u: &[f64; N_INPUTS],
        du: &[f64; N_INPUTS],
        outputs: &mut [f64; N_OUT],
    ) {
        let front = self.front;
        let x = &mut self.maps[front][..self.nx];
        x.fill(0.0);
        for (j, &uj) in u.iter().enumerate() {
            if uj != 0.0 {
                for (xi, &e) in x.iter_mut().zip(self.x_eq.column(j).iter()) {
                    *xi += uj * e;
                }
            }
        }
        self.compute_outputs(u, du, outputs);
    }
}

/// One FMU instance.
pub struct Instance {
    /// Logger, call-sequence state, time.
    pub(crate) core: Core,
    /// The variable table, indexed by value reference.
    pub(super) vars: VarIndex<VarKind>,
    pub(super) settings: Settings,
    pub(super) io: Inputs,
    pub(super) outputs: [f64; N_OUT],
    /// `contact_lost[j]` at the end of the last step (or at initialisation; Model Exchange:
    /// at the last event).
    pub(super) contact_lost: [bool; N_INPUTS],
    pub(super) sim: Option<Box<Simulation>>,
    /// Model Exchange: the time, states or inputs changed since `outputs` were computed.
    pub(super) stale: bool,
    /// [`SLOW_STEP_KNOB`] was set at instantiation.
    slow_step: bool,
    /// The fast path of `GetReal` / `SetReal`, indexed by value reference (up to the
    /// last output): output index + 1 of an `Output`, `eta` index + 1 of an `Input` (as
    /// `0x80 | j`), 0 for anything else (the general path).
    fast_vr: Vec<u8>,
}

/// [`Instance::fast_vr`] of a variable table.
fn fast_vr_table(vars: &VarIndex<VarKind>) -> Vec<u8> {
    let mut t = Vec::new();
    for v in vars.table() {
        let code = match v.kind {
            VarKind::Output(i) => u8::try_from(i + 1).ok().filter(|c| *c < 0x80),
            VarKind::Input(j) => u8::try_from(j).ok().filter(|c| *c < 0x7f).map(|c| 0x80 | c),
            _ => None,
        };
        if let Some(code) = code {
            let vr = v.vr as usize;
            if t.len() <= vr {
                t.resize(vr + 1, 0);
            }
            t[vr] = code;
        }
    }
    t
}

/// Environment variable for the step-cost guard (`tests/step_cost.rs`): when it is set as an
/// instance is created, that instance's `DoStep` recomputes ‖[A B]‖₁ on every step, the
/// cost issue 16 removed, so that the guard can be shown to catch it. Read once, in
/// [`Instance::new`]; unset, a step pays one predictable branch.
pub const SLOW_STEP_KNOB: &str = "RAILVIB_TEST_SLOW_STEP";

impl Instance {
    /// A new Co-Simulation instance in state Instantiated with the default parameters (seed
    /// 001, rigid track, inputs as the irregularity source).
    pub fn new(name: CString, target: Box<dyn LogTarget>, logging_on: bool) -> Self {
        Self::with_interface(Interface::CoSimulation, name, target, logging_on)
    }

    /// A new instance for the interface, in state Instantiated with the default parameters.
    pub fn with_interface(
        interface: Interface,
        name: CString,
        target: Box<dyn LogTarget>,
        logging_on: bool,
    ) -> Self {
        let vars = VarIndex::new(variables());
        Instance {
            core: Core::new(interface, name, target, logging_on),
            stale: true,
            fast_vr: fast_vr_table(&vars),
            vars,
            settings: Settings::default(),
            io: Inputs::default(),
            outputs: [0.0; N_OUT],
            contact_lost: [false; N_INPUTS],
            sim: None,
            slow_step: std::env::var_os(SLOW_STEP_KNOB).is_some(),
        }
    }

    /// Number of discretisations computed so far (tests).
    #[cfg(test)]
    pub(crate) fn cache_misses(&self) -> usize {
        self.sim.as_ref().map_or(0, |s| s.cache.misses)
    }

    /// Builds the simulation if it is missing or the parameters changed.
    fn ensure_sim(&mut self, f: Call) -> Result<(), Failure> {
        let fingerprint = self.settings.fingerprint();
        if self
            .sim
            .as_ref()
            .is_some_and(|s| s.fingerprint == fingerprint)
        {
            return Ok(());
        }
        match Simulation::build(&self.settings) {
            Ok(sim) => {
                self.sim = Some(Box::new(sim));
                Ok(())
            }
            Err(msg) => {
                self.sim = None;
                Err(fail!(self.core, "{}: {msg}", f.name()))
            }
        }
    }

    /// Static equilibrium at the start time and the initial outputs (and contact flags).
    pub(super) fn initial_state(&mut self, f: Call) -> Result<(), Failure> {
        self.ensure_sim(f)?;
        let me = self.core.interface() == Interface::ModelExchange;
        if let Some(sim) = self.sim.as_mut() {
            let (u, du, ddu) = if me {
                let (u, du) = sim.input_now(self.core.time, &self.io);
                (u, du, [0.0; N_INPUTS])
            } else {
                sim.input_at(self.core.time, &self.io)
            };
            sim.equilibrium(&u, &du, &mut self.outputs);
            sim.last = InputJet { u, du, ddu };
            for j in 0..N_INPUTS {
                self.contact_lost[j] = sim.static_loads[j] + self.outputs[OUT_CONTACT + j] < 0.0;
            }
        }
        Ok(())
    }

    /// `wheel_load[j]` = Q_j0 + contact force (N); the contact force alone while no model is
    /// built.
    pub(super) fn wheel_load(&self, j: usize) -> f64 {
        self.sim.as_ref().map_or(0.0, |s| s.static_loads[j]) + self.output(OUT_CONTACT + j)
    }

    /// Output `i` (index into [`N_OUT`]): the last step's, read from its map buffer, or the
    /// instance's `outputs`.
    #[inline(always)]
    pub(super) fn output(&self, i: usize) -> f64 {
        let (src, index) = self.output_source();
        src[usize::from(index[i])]
    }

    /// Where the outputs are: the last step's map buffer and the output's place in it, or the
    /// instance's `outputs` in order.
    #[inline(always)]
    fn output_source(&self) -> (&[f64], &[u8; GATHER_LEN]) {
        match self.sim.as_deref() {
            Some(s) if s.outputs_in_map => {
                let (map, gather) = s.step_outputs();
                (map, gather)
            }
            _ => (&self.outputs, &IN_ORDER),
        }
    }

    /// Remembers a request of outputs only, as places in the map buffer (see
    /// [`Simulation::repeat`]); requests longer than [`REPEAT_MAX`] are not kept.
    fn remember_request(&mut self, vrs: &[u32]) {
        let Some(sim) = self.sim.as_deref_mut() else {
            return;
        };
        if vrs.len() > REPEAT_MAX || vrs == &sim.repeat.vrs[..] {
            return;
        }
        sim.repeat.vrs.clear();
        sim.repeat.places.clear();
        for &vr in vrs {
            match self.fast_vr.get(vr as usize) {
                Some(&code) if (1..0x80).contains(&code) => {
                    sim.repeat.vrs.push(vr);
                    sim.repeat.places.push(sim.gather[usize::from(code - 1)]);
                }
                _ => {
                    sim.repeat.vrs.clear();
                    sim.repeat.places.clear();
                    return;
                }
            }
        }
    }

    /// Copies the last step's outputs into `outputs` (before they are saved as a whole).
    fn settle_outputs(&mut self) {
        if let Some(s) = self.sim.as_deref_mut() {
            if s.outputs_in_map {
                s.gather_outputs(&mut self.outputs);
                s.outputs_in_map = false;
            }
        }
    }

    /// `x_wheelset[j]` = x_start + V·t − (s_1 − s_j) (m), at the instance's time.
    fn x_wheelset(&self, j: usize) -> f64 {
        let s = self.settings.params.wheelset_positions();
        self.settings.x_start + self.settings.speed * self.core.time - (s[0] - s[j])
    }

    /// Updates `contact_lost` from the wheel loads; logs the onset of each loss (a warning)
    /// and says whether there was one.
    pub(super) fn update_contact(&mut self, when: fmt::Arguments<'_>) -> Status {
        let mut status = Status::Ok;
        let loads: [f64; N_INPUTS] = std::array::from_fn(|j| self.wheel_load(j));
        // One test for the common case: every wheel in contact before and after.
        if loads.iter().all(|&q| q >= 0.0) && self.contact_lost == [false; N_INPUTS] {
            return status;
        }
        for (j, &q) in loads.iter().enumerate() {
            let lost = q < 0.0;
            if lost && !self.contact_lost[j] {
                status = Status::Warning;
                let x = self.x_wheelset(j);
                self.core.log.log(
                    Status::Warning,
                    Category::Warning,
                    format_args!(
                        "contact lost: wheelset {} {when} (t = {}, x_wheelset = {x} m): \
                         wheel_load = {q} N < 0, the linear contact carries a tensile force and \
                         the results are not physical (contact_lost[{}] = true)",
                        j + 1,
                        self.core.time,
                        j + 1
                    ),
                );
            }
            self.contact_lost[j] = lost;
        }
        status
    }

    /// `ExitInitializationMode`: validates the parameters, builds the model, starts in
    /// static equilibrium (Warning if a wheel load is tensile there).
    pub fn exit_initialization_mode(&mut self) -> Res {
        self.core.trace(format_args!("@ExitInitializationMode()"));
        self.initial_state(Call::ExitInitializationMode)?;
        self.core.state = self.core.initialized_state();
        self.stale = false;
        self.contact_lost = [false; N_INPUTS];
        Ok(self.update_contact(format_args!("in the initial static equilibrium")))
    }

    /// `Reset`: back to Instantiated with the default parameters (the logging switches are
    /// kept).
    pub fn reset(&mut self) -> Res {
        self.core.trace(format_args!("@Reset()"));
        self.core.state = Mode::Instantiated;
        self.settings = Settings::default();
        self.sim = None;
        self.core.start_time = 0.0;
        self.core.time = 0.0;
        self.io = Inputs::default();
        self.outputs = [0.0; N_OUT];
        self.contact_lost = [false; N_INPUTS];
        self.stale = true;
        Ok(Status::Ok)
    }

    /// `GetReal`.
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Res {
        self.core
            .trace(format_args!("@GetReal(nvr = {})", vrs.len()));
        if self.core.state == Mode::InitializationMode
            && vrs.iter().any(|vr| {
                matches!(
                    self.vars.kind_of(*vr),
                    Some(
                        VarKind::Output(_)
                            | VarKind::WheelLoad(_)
                            | VarKind::VState(_)
                            | VarKind::DerVState(_)
                    )
                )
            })
        {
            self.initial_state(Call::GetReal)?;
        }
        if self.stale && self.core.continuous_outputs() {
            self.refresh_outputs(Call::GetReal)?;
        }
        // A master asks for the same outputs after every step: that request, resolved once to
        // places in the step's map buffer, is answered by one comparison and a gather.
        if let Some(sim) = self.sim.as_deref() {
            if sim.outputs_in_map && vrs == &sim.repeat.vrs[..] {
                let map = &sim.maps[sim.front];
                for (out, &p) in values.iter_mut().zip(&sim.repeat.places) {
                    *out = map[usize::from(p)];
                }
                return Ok(Status::Ok);
            }
        }
        // The fast path while the value references are outputs, then the general one.
        let (src, index) = self.output_source();
        let mut fast = vrs.len();
        for (k, (vr, out)) in vrs.iter().zip(values.iter_mut()).enumerate() {
            // Output codes are 1..0x7f: code − 1 < 0x7f (0 and the input codes wrap above).
            let i = self
                .fast_vr
                .get(*vr as usize)
                .map_or(0, |&c| c)
                .wrapping_sub(1);
            if i >= 0x7f {
                fast = k;
                break;
            }
            *out = src[usize::from(index[usize::from(i)])];
        }
        if fast == vrs.len() {
            self.remember_request(vrs);
        }
        let mut unknown = None;
        for (vr, out) in vrs.iter().zip(values.iter_mut()).skip(fast) {
            *out = match self.vars.kind_of(*vr) {
                Some(VarKind::Input(j)) => self.io.eta[j],
                Some(VarKind::RailZ(j)) => self.io.rail_z[j],
                Some(VarKind::Output(i)) => self.output(i),
                Some(VarKind::WheelLoad(j)) => self.wheel_load(j),
                Some(VarKind::XWheelset(j)) => self.x_wheelset(j),
                Some(VarKind::RealParam(i)) => PARAMS[i].get(&self.settings.params),
                Some(VarKind::ExtraReal(ExtraReal::Speed)) => self.settings.speed,
                Some(VarKind::ExtraReal(ExtraReal::FMin)) => self.settings.f_min,
                Some(VarKind::ExtraReal(ExtraReal::FMax)) => self.settings.f_max,
                Some(VarKind::ExtraReal(ExtraReal::XStart)) => self.settings.x_start,
                Some(VarKind::EtaRate(j)) => self.io.eta_rate[j],
                Some(VarKind::VState(k)) => self.v_state(k),
                Some(VarKind::DerVState(k)) => self.der_v_state(k),
                _ => {
                    unknown = Some(*vr);
                    break;
                }
            };
        }
        if let Some(vr) = unknown {
            return Err(fail!(
                self.core,
                "@GetReal: no Real variable has value reference {vr}"
            ));
        }
        Ok(Status::Ok)
    }

    /// `SetReal`: inputs in Instantiated, InitializationMode and StepMode; parameters
    /// before `ExitInitializationMode` only. Non-finite values are refused.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Res {
        self.core
            .trace(format_args!("@SetReal(nvr = {})", vrs.len()));
        self.stale = true;
        for (&vr, &x) in vrs.iter().zip(values.iter()) {
            if let Some(&code) = self.fast_vr.get(vr as usize) {
                if code >= 0x80 && x.is_finite() {
                    self.io.eta[usize::from(code & 0x7f)] = x;
                    continue;
                }
            }
            let kind = self.vars.kind_of(vr);
            let is_param = matches!(kind, Some(VarKind::RealParam(_) | VarKind::ExtraReal(_)));
            if is_param && self.core.state.is_running() {
                return Err(fail!(
                    self.core,
                    "@SetReal: {} is a fixed parameter: it can only be set before \
                     @ExitInitializationMode (reset the instance to change it)",
                    self.vars.name(vr)
                ));
            }
            if matches!(
                kind,
                Some(
                    VarKind::Input(_)
                        | VarKind::RailZ(_)
                        | VarKind::EtaRate(_)
                        | VarKind::RealParam(_)
                        | VarKind::ExtraReal(_)
                )
            ) && !x.is_finite()
            {
                return Err(fail!(
                    self.core,
                    "@SetReal: {} = {x} is not a finite number",
                    self.vars.name(vr)
                ));
            }
            match kind {
                Some(VarKind::Input(j)) => self.io.eta[j] = x,
                Some(VarKind::RailZ(j)) => self.io.rail_z[j] = x,
                Some(VarKind::EtaRate(j)) => self.io.eta_rate[j] = x,
                Some(VarKind::RealParam(i)) => {
                    PARAMS[i].set(&mut self.settings.params, x);
                }
                Some(VarKind::ExtraReal(e)) => match e {
                    ExtraReal::Speed => self.settings.speed = x,
                    ExtraReal::FMin => self.settings.f_min = x,
                    ExtraReal::FMax => self.settings.f_max = x,
                    ExtraReal::XStart => self.settings.x_start = x,
                },
                Some(VarKind::Output(_) | VarKind::WheelLoad(_) | VarKind::XWheelset(_)) => {
                    return Err(fail!(
                        self.core,
                        "@SetReal: {} is an output and cannot be set",
                        self.vars.name(vr)
                    ))
                }
                Some(VarKind::VState(_) | VarKind::DerVState(_)) => {
                    return Err(fail!(
                        self.core,
                        "@SetReal: {} is computed by the model and cannot be set (Model \
                         Exchange sets the states with @SetContinuousStates)",
                        self.vars.name(vr)
                    ))
                }
                _ => {
                    return Err(fail!(
                        self.core,
                        "@SetReal: no Real variable has value reference {vr}"
                    ))
                }
            }
        }
        Ok(Status::Ok)
    }

    /// `GetInteger`.
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Res {
        self.core
            .trace(format_args!("@GetInteger(nvr = {})", vrs.len()));
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            match self.vars.kind_of(*vr) {
                Some(VarKind::Int(ip)) => *out = self.settings.ints[ip as usize],
                _ => {
                    return Err(fail!(
                        self.core,
                        "@GetInteger: no Integer variable has value reference {vr}"
                    ))
                }
            }
        }
        Ok(Status::Ok)
    }

    /// `SetInteger` (all Integer variables are fixed parameters; ranges are checked when
    /// the model is built).
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Res {
        self.core
            .trace(format_args!("@SetInteger(nvr = {})", vrs.len()));
        for (&vr, &x) in vrs.iter().zip(values.iter()) {
            match self.vars.kind_of(vr) {
                Some(VarKind::Int(_)) if self.core.state.is_running() => {
                    return Err(fail!(
                        self.core,
                        "@SetInteger: {} is a fixed parameter: it can only be set before \
                         @ExitInitializationMode (reset the instance to change it)",
                        self.vars.name(vr)
                    ))
                }
                Some(VarKind::Int(ip)) => {
                    self.settings.ints[ip as usize] = x;
                }
                _ => {
                    return Err(fail!(
                        self.core,
                        "@SetInteger: no Integer variable has value reference {vr}"
                    ))
                }
            }
        }
        Ok(Status::Ok)
    }

    /// `GetBoolean`: the outputs `contact_lost[j]`.
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Res {
        self.core
            .trace(format_args!("@GetBoolean(nvr = {})", vrs.len()));
        if self.core.state == Mode::InitializationMode && !vrs.is_empty() {
            self.initial_state(Call::GetBoolean)?;
        }
        if self.stale && self.core.continuous_outputs() {
            self.refresh_outputs(Call::GetBoolean)?;
        }
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            match self.vars.kind_of(*vr) {
                Some(VarKind::ContactLost(j)) => *out = self.contact_lost[j],
                _ => {
                    return Err(fail!(
                        self.core,
                        "@GetBoolean: no Boolean variable has value reference {vr}"
                    ))
                }
            }
        }
        Ok(Status::Ok)
    }

    /// `SetBoolean` (the only Boolean variables are outputs).
    pub fn set_boolean(&mut self, vrs: &[u32]) -> Res {
        match vrs.first() {
            None => Ok(Status::Ok),
            Some(&vr) => match self.vars.kind_of(vr) {
                Some(VarKind::ContactLost(_)) => Err(fail!(
                    self.core,
                    "@SetBoolean: {} is an output and cannot be set",
                    self.vars.name(vr)
                )),
                _ => Err(fail!(
                    self.core,
                    "@SetBoolean: no Boolean variable has value reference {vr}"
                )),
            },
        }
    }

    /// `GetString`: pointers to the instance's strings, valid until the string is set again
    /// or the instance is freed or reset.
    pub fn get_string(&mut self, vrs: &[u32], values: &mut [*const c_char]) -> Res {
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            match self.vars.kind_of(*vr) {
                Some(VarKind::Spectrum) => *out = self.settings.spectrum.as_ptr(),
                _ => {
                    return Err(fail!(
                        self.core,
                        "@GetString: no String variable has value reference {vr}"
                    ))
                }
            }
        }
        Ok(Status::Ok)
    }

    /// `SetString` (`None` = a NULL pointer was passed).
    pub fn set_string(&mut self, vrs: &[u32], values: &[Option<&CStr>]) -> Res {
        for (&vr, v) in vrs.iter().zip(values.iter()) {
            match self.vars.kind_of(vr) {
                Some(VarKind::Spectrum) if self.core.state.is_running() => {
                    return Err(fail!(
                        self.core,
                        "@SetString: spectrum is a fixed parameter: it can only be set before \
                         @ExitInitializationMode"
                    ))
                }
                Some(VarKind::Spectrum) => match v {
                    Some(s) if s.to_str().is_ok() => {
                        self.settings.spectrum = (*s).to_owned();
                    }
                    Some(_) => {
                        return Err(fail!(self.core, "@SetString: spectrum is not valid UTF-8"))
                    }
                    None => return Err(fail!(self.core, "@SetString: NULL string for spectrum")),
                },
                _ => {
                    return Err(fail!(
                        self.core,
                        "@SetString: no String variable has value reference {vr}"
                    ))
                }
            }
        }
        Ok(Status::Ok)
    }

    /// `SetRealInputDerivatives`: first (order 1) and second (order 2) derivatives of
    /// inputs at the start of the next step, which then integrates the input
    /// u + τu̇ + τ²ü/2 exactly; a higher order is ignored with Warning.
    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Res {
        self.core.trace(format_args!(
            "@SetRealInputDerivatives(nvr = {})",
            vrs.len()
        ));
        let mut status = Status::Ok;
        for ((&vr, &order), &x) in vrs.iter().zip(orders.iter()).zip(values.iter()) {
            let kind = self.vars.kind_of(vr);
            if !matches!(kind, Some(VarKind::Input(_) | VarKind::RailZ(_))) {
                return Err(fail!(
                    self.core,
                    "@SetRealInputDerivatives: value reference {vr} is not a Real input"
                ));
            }
            let name = self.vars.name(vr);
            let order = self
                .core
                .input_derivative_order(name, order, x, &mut status)?;
            match (kind, order) {
                (Some(VarKind::Input(j)), Some(1)) => self.io.eta_der[j] = x,
                (Some(VarKind::RailZ(j)), Some(1)) => self.io.rail_z_der[j] = x,
                (Some(VarKind::Input(j)), Some(2)) => self.io.eta_der2[j] = x,
                (Some(VarKind::RailZ(j)), Some(2)) => self.io.rail_z_der2[j] = x,
                _ => {}
            }
        }
        Ok(status)
    }

    /// `DoStep`: one exact step of size h from the current communication point.
    pub fn do_step(&mut self, t: f64, h: f64) -> Res {
        self.core.trace(format_args!(
            "@DoStep(currentCommunicationPoint = {t}, communicationStepSize = {h})"
        ));
        if !(h.is_finite() && h > 0.0) {
            return Err(fail!(
                self.core,
                "@DoStep: communicationStepSize = {h} must be positive and finite"
            ));
        }
        // A NaN on either side fails the check too.
        let off = (t - self.core.time).abs();
        if !t.is_finite() || off.is_nan() || off > TIME_TOLERANCE * t.abs().max(1.0) {
            let now = self.core.time;
            return Err(fail!(
                self.core,
                "@DoStep: currentCommunicationPoint = {t} is not the FMU's time {now} \
                 (steps must continue from the last communication point)"
            ));
        }
        // One branch while rail_z and its derivative are 0 (±0), the search only if not.
        let io = &self.io;
        let rail = || {
            io.rail_z
                .iter()
                .chain(&io.rail_z_der)
                .chain(&io.rail_z_der2)
        };
        let rail_bits = rail().fold(0u64, |a, r| a | (r.to_bits() << 1));
        if rail_bits != 0 && !self.sim.as_ref().is_some_and(|s| s.external) {
            if let Some((k, &value)) = rail().enumerate().find(|&(_, &r)| r != 0.0) {
                let what = [
                    "rail_z",
                    "the derivative of rail_z",
                    "the second derivative of rail_z",
                ];
                let (what, j) = (what[k / N_INPUTS], k % N_INPUTS);
                let code = self.settings.ints[IntParam::TrackModel as usize];
                return Err(fail!(
                    self.core,
                    "@DoStep: {what}[{}] = {value} is not 0, but track_model = {code} does not \
                     use the rail inputs: rail_z[j] is the rail displacement of the external \
                     track, track_model = 5 (set track_model = 5 to couple a track or bridge \
                     model, or keep rail_z = 0); the step was not made, the state before it is kept",
                    j + 1
                ));
            }
        }
        let Some(sim) = self.sim.as_mut() else {
            return Err(fail!(
                self.core,
                "@DoStep: internal: no model in state StepComplete"
            ));
        };
        if self.slow_step && h > std::hint::black_box(sim.ss.max_step()) {
            return Err(fail!(
                self.core,
                "@DoStep: {SLOW_STEP_KNOB}: step too large"
            ));
        }
        let (u, du, ddu) = sim.input_at(t, &self.io);
        let Some(d) = sim.cache.get(&sim.ss, &sim.sparse_out.dense_m, h) else {
            return Err(fail!(
                self.core,
                "@DoStep: communicationStepSize = {h:e} s is too large to discretise (at most \
                 {:e} s for this model: the matrix exponential would not finish); the state \
                 before the step is kept",
                sim.ss.max_step()
            ));
        };
        let rows = sim.nx + d.output_rows();
        let back = 1 - sim.front;
        let [m0, m1] = &mut *sim.maps;
        let (from, to) = if back == 1 { (m0, m1) } else { (m1, m0) };
        let finite = d.map(&from[..sim.nx], &u, &du, &ddu, &mut to[..rows]);
        // The input's value and rate at the end of the step, for the outputs that copy them.
        let mut u_end = u;
        let mut du_end = du;
        for j in 0..N_INPUTS {
            u_end[j] += h * du[j] + 0.5 * h * h * ddu[j];
            du_end[j] += h * ddu[j];
        }
        if !(sim.finish_map(&u_end, &du_end) && finite) {
            // An overflow (a step size whose exact discretisation does not exist in double
            // precision, e.g. h = 1e100 s, or inputs near the largest double): refuse the step
            // rather than go on with NaN; the state is not changed yet.
            return Err(fail!(
                self.core,
                "@DoStep: the step from t = {t} with communicationStepSize = {h} overflows \
                 (the new state or outputs would not be finite numbers): the step size or the \
                 inputs are too large; the state before the step is kept"
            ));
        }
        sim.front = back;
        sim.outputs_in_map = true;
        // For GetRealOutputDerivatives: the step's input at its end.
        sim.last = InputJet {
            u: u_end,
            du: du_end,
            ddu,
        };
        self.core.time = t + h;
        self.io.eta_der = [0.0; N_INPUTS];
        self.io.rail_z_der = [0.0; N_INPUTS];
        self.io.eta_der2 = [0.0; N_INPUTS];
        self.io.rail_z_der2 = [0.0; N_INPUTS];
        // The common case in four comparisons, without going through the output table.
        if self.contact_lost == [false; N_INPUTS] && sim.all_in_contact() {
            return Ok(Status::Ok);
        }
        Ok(self.update_contact(format_args!("in the step from t = {t}")))
    }

    /// `GetRealOutputDerivatives`: the exact first or second time derivative of Real
    /// outputs at the current communication point ([`super::rates`]): of the output buffer
    /// along the input the outputs were computed with; `wheel_load[j]` has those of
    /// `contact_force[j]`, `x_wheelset[j]` the speed and 0. Computed only when asked for.
    pub fn output_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &mut [f64]) -> Res {
        self.core.trace(format_args!(
            "@GetRealOutputDerivatives(nvr = {})",
            vrs.len()
        ));
        for (&vr, &order) in vrs.iter().zip(orders) {
            if !matches!(
                self.vars.kind_of(vr),
                Some(VarKind::Output(_) | VarKind::WheelLoad(_) | VarKind::XWheelset(_))
            ) {
                return Err(fail!(
                    self.core,
                    "@GetRealOutputDerivatives: {} (value reference {vr}) is not a Real output",
                    self.vars.name(vr)
                ));
            }
            self.core
                .check_output_derivative_order(order, self.vars.name(vr))?;
        }
        let Some(sim) = self.sim.as_mut() else {
            return Err(fail!(
                self.core,
                "@GetRealOutputDerivatives: the instance has no model (it failed before \
                 initialisation ended)"
            ));
        };
        // Each order is computed once per call, and only if asked for.
        let mut rates: [Option<[f64; N_OUT]>; 2] = [None, None];
        for ((&vr, &order), v) in vrs.iter().zip(orders).zip(values.iter_mut()) {
            let i = match self.vars.kind_of(vr) {
                Some(VarKind::Output(i)) => i,
                Some(VarKind::WheelLoad(j)) => OUT_CONTACT + j,
                _ => {
                    *v = if order == 1 { self.settings.speed } else { 0.0 };
                    continue;
                }
            };
            let k = (order - 1) as usize;
            let r = rates[k].get_or_insert_with(|| {
                let mut out = [0.0; N_OUT];
                let x = &sim.maps[sim.front][..sim.nx];
                sim.rates
                    .compute(order, x, &sim.last, &sim.sparse_out, &mut out);
                out
            });
            *v = r[i];
        }
        Ok(Status::Ok)
    }

    /// `GetDirectionalDerivative`: unknowns must be Real outputs and knowns inputs. In
    /// initialisation mode: ∂y₀/∂u₀ of the static equilibrium (`wheel_load` as
    /// `contact_force`, `x_wheelset` 0; `rail_z` as `eta` on the external track, else 0);
    /// afterwards 0 (outputs are left limits, `dependencies=""`); 0 with the internal
    /// generator (inputs `eta` ignored).
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Res {
        if self.core.continuous_outputs() {
            return self.me_directional_derivative(unknowns, knowns, dv_known, dv_unknown);
        }
        for &vr in unknowns {
            if !matches!(
                self.vars.kind_of(vr),
                Some(VarKind::Output(_) | VarKind::WheelLoad(_) | VarKind::XWheelset(_))
            ) {
                return Err(fail!(
                    self.core,
                    "@GetDirectionalDerivative: unknown {} (value reference {vr}) is not a Real output",
                    self.vars.name(vr)
                ));
            }
        }
        for &vr in knowns {
            if !matches!(
                self.vars.kind_of(vr),
                Some(VarKind::Input(_) | VarKind::RailZ(_))
            ) {
                return Err(fail!(
                    self.core,
                    "@GetDirectionalDerivative: known {} (value reference {vr}) is not an input; \
                     derivatives are provided with respect to the inputs eta[j] and rail_z[j] only",
                    self.vars.name(vr)
                ));
            }
        }
        dv_unknown.iter_mut().for_each(|d| *d = 0.0);
        if self.core.state != Mode::InitializationMode {
            return Ok(Status::Ok);
        }
        self.ensure_sim(Call::GetDirectionalDerivative)?;
        let Some(sim) = self.sim.as_ref() else {
            return Ok(Status::Ok);
        };
        for (&u, d) in unknowns.iter().zip(dv_unknown.iter_mut()) {
            let i = match self.vars.kind_of(u) {
                Some(VarKind::Output(i)) => i,
                Some(VarKind::WheelLoad(j)) => OUT_CONTACT + j,
                _ => continue,
            };
            for (&k, &dk) in knowns.iter().zip(dv_known.iter()) {
                let j = match self.vars.kind_of(k) {
                    Some(VarKind::Input(j)) if sim.generator.is_none() => j,
                    Some(VarKind::RailZ(j)) if sim.external => j,
                    _ => continue,
                };
                *d += sim.init_jacobian[(i, j)] * dk;
            }
        }
        Ok(Status::Ok)
    }

    /// Writes everything that determines the future into `s` (reusing its memory).
    fn fill_snapshot(&mut self, s: &mut Snapshot) -> Res {
        self.core.trace(format_args!("@GetFMUstate()"));
        s.machine = self.core.state;
        s.settings.clone_from(&self.settings);
        s.fingerprint = self.settings.fingerprint();
        s.start_time = self.core.start_time;
        s.time = self.core.time;
        s.io = self.io;
        self.settle_outputs();
        s.outputs = self.outputs;
        s.contact_lost = self.contact_lost;
        s.x.clear();
        s.last = InputJet::default();
        // In Error the state vector is kept if there is a model: it is the one the instance
        // had when the call failed (failing calls leave it unchanged).
        if self.core.state.has_model_state() {
            if let Some(sim) = self
                .sim
                .as_ref()
                .filter(|sim| sim.fingerprint == s.fingerprint)
            {
                s.x.extend_from_slice(sim.x());
                s.last = sim.last;
            }
        }
        Ok(Status::Ok)
    }

    /// `SetFMUstate`. The snapshot is everything needed to continue, its parameters
    /// included: they are adopted whatever this instance's own parameters are, and the model
    /// is rebuilt from them when they differ (the GUID and the layout version were checked
    /// when the state was made or deserialized). A state taken after initialisation brings
    /// its state vector; one taken in Error restores into Error (for debugging, as FMI 2.0
    /// allows). If the snapshot's parameters do not build a model (only a crafted blob can
    /// have such), or its state vector does not fit the model, it is refused and the
    /// instance's data are left as they were.
    fn restore_snapshot(&mut self, s: &Snapshot) -> Res {
        self.core.trace(format_args!("@SetFMUstate()"));
        self.core.check_snapshot_machine(s.machine)?;
        let with_model = match s.machine {
            Mode::Instantiated | Mode::InitializationMode => false,
            Mode::StepMode | Mode::EventMode | Mode::ContinuousTimeMode | Mode::Terminated => true,
            Mode::Error => !s.x.is_empty(),
            Mode::Fatal => {
                return Err(fail!(
                    self.core,
                    "@SetFMUstate: the FMU state is not restorable"
                ));
            }
        };
        if self.settings.fingerprint() != s.fingerprint {
            let diff = s.settings.first_difference(&self.settings);
            self.core.trace(format_args!(
                "@SetFMUstate: adopting the FMU state's parameters (first difference: {diff} \
                 in the state vs this instance)"
            ));
        }
        // Build the snapshot's model (unless this instance has it already) before anything
        // changes, so that a refusal leaves the instance's data as they were.
        if with_model {
            let reuse = self
                .sim
                .as_ref()
                .is_some_and(|sim| sim.fingerprint == s.fingerprint);
            let mut built = None;
            if !reuse {
                match Simulation::build(&s.settings) {
                    Ok(sim) => built = Some(Box::new(sim)),
                    Err(msg) => {
                        return Err(fail!(
                            self.core,
                            "@SetFMUstate: the FMU state's parameters do not build a model: {msg}"
                        ))
                    }
                }
            }
            let n = built.as_ref().or(self.sim.as_ref()).map_or(0, |sim| sim.nx);
            if n != s.x.len() {
                let len = s.x.len();
                return Err(fail!(
                    self.core,
                    "@SetFMUstate: the FMU state has {len} state variables, the model {n}"
                ));
            }
            if built.is_some() {
                self.sim = built;
            }
            if let Some(sim) = self.sim.as_mut() {
                sim.x_mut().copy_from_slice(&s.x);
                sim.last = s.last;
            }
        } else if s.machine == Mode::Error {
            self.sim = None;
        }
        self.settings.clone_from(&s.settings);
        self.core.state = s.machine;
        self.core.start_time = s.start_time;
        self.core.time = s.time;
        self.io = s.io;
        self.outputs = s.outputs;
        if let Some(sim) = self.sim.as_deref_mut() {
            sim.outputs_in_map = false;
        }
        self.contact_lost = s.contact_lost;
        self.stale = true;
        Ok(Status::Ok)
    }
}

impl ModelInstance for Instance {
    fn model_identifier(&self) -> &'static str {
        super::MODEL_IDENTIFIER
    }
    fn core(&self) -> &Core {
        &self.core
    }
    fn core_mut(&mut self) -> &mut Core {
        &mut self.core
    }
    fn exit_initialization_mode(&mut self) -> Res {
        Instance::exit_initialization_mode(self)
    }
    fn reset(&mut self) -> Res {
        Instance::reset(self)
    }
}

impl Variables for Instance {
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Res {
        Instance::get_real(self, vrs, values)
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Res {
        Instance::set_real(self, vrs, values)
    }
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Res {
        Instance::get_integer(self, vrs, values)
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Res {
        Instance::set_integer(self, vrs, values)
    }
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Res {
        Instance::get_boolean(self, vrs, values)
    }
    fn set_boolean(&mut self, vrs: &[u32], _values: &[bool]) -> Res {
        Instance::set_boolean(self, vrs)
    }
    fn get_string(&mut self, vrs: &[u32], values: &mut [*const c_char]) -> Res {
        Instance::get_string(self, vrs, values)
    }
    fn set_string(&mut self, vrs: &[u32], values: &[Option<&CStr>]) -> Res {
        Instance::set_string(self, vrs, values)
    }
}

impl DiscreteStep for Instance {
    fn set_real_input_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &[f64]) -> Res {
        Instance::set_real_input_derivatives(self, vrs, orders, values)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Res {
        Instance::do_step(self, t, h)
    }
}

impl Derivatives for Instance {
    fn output_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &mut [f64]) -> Res {
        Instance::output_derivatives(self, vrs, orders, values)
    }
    fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Res {
        Instance::directional_derivative(self, unknowns, knowns, dv_known, dv_unknown)
    }
}

impl Snapshots for Instance {
    fn empty_state(&self) -> StateData {
        StateData::Vehicle(Box::new(Snapshot::empty()))
    }
    fn fill_state(&mut self, s: &mut StateData) -> Res {
        if !matches!(s, StateData::Vehicle(_)) {
            *s = self.empty_state();
        }
        match s {
            StateData::Vehicle(snap) => self.fill_snapshot(snap),
            _ => Err(Failure),
        }
    }
    fn restore(&mut self, s: &StateData) -> Res {
        match s {
            StateData::Vehicle(snap) => self.restore_snapshot(snap),
            other => self.core.foreign_state(other, super::MODEL_IDENTIFIER),
        }
    }
    fn deserialize_state(&self, bytes: &[u8]) -> Result<StateData, String> {
        Snapshot::deserialize(bytes).map(|s| StateData::Vehicle(Box::new(s)))
    }
}
