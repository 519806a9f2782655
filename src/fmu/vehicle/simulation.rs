//! The built model of an initialised RailVehicle instance ([`Simulation`]): the state space,
//! its exact discretisations per step size (an LRU cache), the output map, the internal
//! irregularity generator, and the work space of a step; the static equilibrium and the
//! inputs over a step.

use super::generator::Generator;
use super::outputs::output_signals;
use super::outputs::{SparseOutputs, GATHER_LEN, MAP_LEN};
use super::rates::{InputJet, OutputRates};
use super::settings::{Inputs, Settings};
use super::variables::{equipment_from_code, IntParam, COORDS, N_OUT, OUT_CONTACT};
use crate::linear::statespace::{all_finite, ColumnMajor, Discrete, OutputMap, StateSpace};
use crate::linear::SecondOrder;
use crate::model::{Model, TrackModel, G, N_INPUTS};
use nalgebra::DMatrix;

/// Number of step sizes whose discretisation is kept (least recently used is replaced).
pub const DISCRETE_CACHE: usize = 8;

/// The discretisations for the step sizes seen recently (LRU, keyed by the bits of h).
pub(super) struct DiscreteCache {
    pub(super) entries: Vec<(u64, u64, Discrete)>,
    pub(super) tick: u64,
    #[cfg(test)]
    pub(super) misses: usize,
}

impl DiscreteCache {
    pub(super) fn new() -> Self {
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
    pub(super) fn get(&mut self, ss: &StateSpace, out: &DMatrix<f64>, h: f64) -> Option<&Discrete> {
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

/// Longest `GetReal` request that [`Simulation::repeat`] keeps (every output twice over).
pub(super) const REPEAT_MAX: usize = 2 * N_OUT;

/// A request of outputs: value references and their places in a map buffer.
pub(super) struct Request {
    pub(super) vrs: Vec<u32>,
    pub(super) places: Vec<u8>,
}

/// The built model of an initialised instance and its preallocated work space.
pub(super) struct Simulation {
    pub(super) fingerprint: u64,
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
    pub(super) x_eq: DMatrix<f64>,
    /// ∂y₀/∂u₀ of the initial outputs (N_OUT×4).
    pub(super) init_jacobian: DMatrix<f64>,
    /// The length 2n of the state x, which lives in `maps[front][..nx]` (a step writes
    /// x_{k+1} into the other buffer and swaps: no copy, issue 16).
    pub(super) nx: usize,
    /// z = [x; u; u̇] for the output map.
    pub(super) z: Vec<f64>,
    /// The dense rows of the output map (work space of [`SparseOutputs::apply`]).
    pub(super) dense_y: Vec<f64>,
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
    pub(super) gather: [u8; GATHER_LEN],
    /// The last `GetReal` request of outputs only, resolved through `gather`.
    pub(super) repeat: Request,
    /// The used length of each map buffer.
    pub(super) map_len: usize,
    pub(super) cache: DiscreteCache,
    pub(super) generator: Option<Generator>,
    /// The generator's η and η̇ under each wheelset at the last time they were evaluated for
    /// a step's end (the bits of t): the next step starts there, so each step evaluates the
    /// generator once.
    pub(super) generator_memo: Option<(u64, [f64; N_INPUTS], [f64; N_INPUTS])>,
    pub(super) positions: [f64; N_INPUTS],
    /// Static wheel loads Q_j0 (N) of the model under gravity [`G`].
    pub(super) static_loads: [f64; N_INPUTS],
    /// track_model = 5: the contact's far end is eta + rail_z.
    pub(super) external: bool,
    /// [A | B] for the output derivatives (used only when they are asked for).
    pub(super) rates: OutputRates,
    /// The input the outputs were computed with, at the communication point: the last
    /// step's at its end, or the first step's at the start time ([`super::rates`]).
    pub(super) last: InputJet,
    /// Co-Simulation's communication point: what its outputs were computed from, for the
    /// inputs set there afterwards ([`Point`]).
    pub(super) point: Point,
}

/// What the outputs at a Co-Simulation communication point were computed from (after
/// initialisation, each step and a restored FMU state), so that an input set there afterwards
/// feeds through to them as `<Outputs>` declares (`Instance::feed_through`): y = C_x·x +
/// D_u·u + D_u̇·u̇ with that input's new value in u.
#[derive(Debug, Clone, Copy)]
pub(super) struct Point {
    /// Whether there is one (Co-Simulation after initialisation).
    pub(super) valid: bool,
    /// `eta` and `rail_z` as the importer had set them.
    pub(super) set: [[f64; N_INPUTS]; 2],
    /// Their values at the point in the outputs: the step's input polynomial at its end.
    pub(super) at: [[f64; N_INPUTS]; 2],
    /// The input u and rate u̇ of the model the outputs were computed with.
    pub(super) u: [f64; N_INPUTS],
    /// The rate.
    pub(super) du: [f64; N_INPUTS],
    /// The point's own outputs are in the front map buffer (after a step), not in `base`.
    pub(super) in_map: bool,
    /// The point's own outputs where they are not in the map.
    pub(super) base: [f64; N_OUT],
    /// The instance's outputs are fed through: they are not the point's own.
    pub(super) fed: bool,
}

impl Default for Point {
    fn default() -> Self {
        Point {
            valid: false,
            set: [[0.0; N_INPUTS]; 2],
            at: [[0.0; N_INPUTS]; 2],
            u: [0.0; N_INPUTS],
            du: [0.0; N_INPUTS],
            in_map: false,
            base: [0.0; N_OUT],
            fed: false,
        }
    }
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
            generator_memo: None,
            positions: p.wheelset_positions(),
            static_loads,
            external: track == TrackModel::External,
            rates: OutputRates::new(&ss),
            last: InputJet::default(),
            point: Point::default(),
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
    /// inputs with the derivatives given for this step (`eta`'s first derivative, where
    /// `SetRealInputDerivatives` gave none, is `eta_rate`: a track that carries the wheelsets
    /// hands their rate there); on the external track (5) plus the rail displacement and its
    /// derivative.
    #[inline(always)]
    pub(super) fn input_at(
        &self,
        t: f64,
        io: &Inputs,
    ) -> ([f64; N_INPUTS], [f64; N_INPUTS], [f64; N_INPUTS]) {
        let (mut u, mut du, mut ddu) = match &self.generator {
            Some(g) => {
                let mut u = [0.0; N_INPUTS];
                let mut du = [0.0; N_INPUTS];
                for j in 0..N_INPUTS {
                    (u[j], du[j]) = g.eval_time(t, self.positions[j]);
                }
                (u, du, [0.0; N_INPUTS])
            }
            None => {
                let mut du = io.eta_der;
                for (d, &r) in du.iter_mut().zip(&io.eta_rate) {
                    if *d == 0.0 {
                        *d = r;
                    }
                }
                (io.eta, du, io.eta_der2)
            }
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

    /// The internal generator's η and η̇ under each wheelset at time t (`None` without the
    /// generator), remembered for the next call at the same t.
    pub(super) fn generator_at(&mut self, t: f64) -> Option<([f64; N_INPUTS], [f64; N_INPUTS])> {
        let g = self.generator.as_ref()?;
        if let Some((bits, u, du)) = self.generator_memo {
            if bits == t.to_bits() {
                return Some((u, du));
            }
        }
        let mut u = [0.0; N_INPUTS];
        let mut du = [0.0; N_INPUTS];
        for j in 0..N_INPUTS {
            (u[j], du[j]) = g.eval_time(t, self.positions[j]);
        }
        self.generator_memo = Some((t.to_bits(), u, du));
        Some((u, du))
    }

    /// The input over the step from t to t + h as Co-Simulation integrates it, and its value
    /// and rate at the end. With the internal generator: the quadratic through η(t), η̇(t) and
    /// η̇(t + h), and the exact η(t + h), η̇(t + h) at the end (so the outputs that copy the
    /// input, the contact forces, have no chord error); otherwise [`Simulation::input_at`]'s
    /// polynomial and its end.
    #[allow(clippy::type_complexity)]
    pub(super) fn step_input(
        &mut self,
        t: f64,
        h: f64,
        io: &Inputs,
    ) -> (
        [f64; N_INPUTS],
        [f64; N_INPUTS],
        [f64; N_INPUTS],
        [f64; N_INPUTS],
        [f64; N_INPUTS],
    ) {
        let polynomial_end = |u: &[f64; N_INPUTS], du: &[f64; N_INPUTS], ddu: &[f64; N_INPUTS]| {
            let mut u_end = *u;
            let mut du_end = *du;
            for j in 0..N_INPUTS {
                u_end[j] += h * du[j] + 0.5 * h * h * ddu[j];
                du_end[j] += h * ddu[j];
            }
            (u_end, du_end)
        };
        let Some((g0, dg0)) = self.generator_at(t) else {
            let (u, du, ddu) = self.input_at(t, io);
            let (u_end, du_end) = polynomial_end(&u, &du, &ddu);
            return (u, du, ddu, u_end, du_end);
        };
        let (g1, dg1) = self.generator_at(t + h).unwrap_or((g0, dg0));
        let (mut u, mut du, mut ddu) = (g0, dg0, [0.0; N_INPUTS]);
        for j in 0..N_INPUTS {
            ddu[j] = (dg1[j] - dg0[j]) / h;
        }
        let (mut u_end, mut du_end) = (g1, dg1);
        if self.external {
            // The rail's part as given: its polynomial over the step and that polynomial's end.
            let (r, dr, ddr) = (io.rail_z, io.rail_z_der, io.rail_z_der2);
            let (r_end, dr_end) = polynomial_end(&r, &dr, &ddr);
            for j in 0..N_INPUTS {
                u[j] += r[j];
                du[j] += dr[j];
                ddu[j] += ddr[j];
                u_end[j] += r_end[j];
                du_end[j] += dr_end[j];
            }
        }
        (u, du, ddu, u_end, du_end)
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
    pub(super) fn finish_map(&mut self, u_end: &[f64; N_INPUTS], du_end: &[f64; N_INPUTS]) -> bool {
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
    pub(super) fn all_in_contact(&self) -> bool {
        let (map, gather) = self.step_outputs();
        (0..N_INPUTS).fold(true, |all, j| {
            all & (self.static_loads[j] + map[usize::from(gather[OUT_CONTACT + j])] >= 0.0)
        })
    }

    /// The front map buffer and where each output is in it.
    #[inline(always)]
    pub(super) fn step_outputs(&self) -> (&[f64; MAP_LEN], &[u8; GATHER_LEN]) {
        (&self.maps[self.front], &self.gather)
    }

    /// The outputs of the last step, gathered from the front map buffer.
    pub(super) fn gather_outputs(&self, y: &mut [f64; N_OUT]) {
        let (map, gather) = self.step_outputs();
        for (y, &k) in y.iter_mut().zip(gather) {
            *y = map[usize::from(k)];
        }
    }

    /// Static equilibrium with the input u, and the outputs there.
    pub(super) fn equilibrium(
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
