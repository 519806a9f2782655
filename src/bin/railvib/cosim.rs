//! `railvib cosim`: the vehicle FMU (external track, `track_model = 5`) coupled with the bridge
//! FMU through the project's co-simulation master (`fmi_harness::cosim`), or with
//! `--interface me` through its Model-Exchange master (`fmi_harness::me`): both FMUs as one ODE
//! system integrated by DOP853 at `--rtol`, the connections evaluated in causal order at every
//! right-hand-side evaluation (no coupling error beyond the tolerance; `--step` is then only
//! the output interval).
//!
//! Connections (per wheelset j): `vehicle.wheel_load[j] → bridge.force[j]`,
//! `vehicle.x_wheelset[j] → bridge.x_load[j]`, `bridge.rail_z[j] → vehicle.rail_z[j]`.
//! A train (`--coaches N`, N ≤ 16) is N vehicle FMU instances `vehicle1` … `vehicleN` (coach
//! c's leading wheelset (c − 1)·d behind coach 1's, as the monolithic `Train`) on one bridge
//! instance with `n_loads = 4N`: coach c's wheelset j is the bridge's load 4(c − 1) + j
//! (`railvib::bridge::system::train_connections`).
//! With Gauss–Seidel the bridge steps first by default (`--order bridge-first`): it takes the
//! wheel loads and positions of the step start (extrapolated), and the vehicle then takes the
//! bridge's fresh rail displacements (interpolated over the step). With linear extrapolation
//! the other order, with the stiff wheel–rail contact on the extrapolated side, is several
//! times less accurate; with held inputs the order does not matter.
//! The analysis (figures, step-doubling estimates, EN checks, sweeps, summaries, plot data) is
//! [`railvib::passage`]'s; this module parses, runs the masters and prints.

use crate::common::{bridge_parameters, emit, harness_error, locate_fmu, write_file, ModelArgs};
use crate::plot::draw;
use fmi_harness::cosim::{cosimulate, Component, Connection, CosimOptions, CosimResult};
use fmi_harness::cosim::{Extrapolation, Scheme};
use fmi_harness::me::{me_simulate, MeOptions, MeStats};
use fmi_harness::{Fmu, StartValue};
use railvib::bridge::coupled::{PassageSpec, Train, MAX_COACHES};
use railvib::bridge::system::{recorded_outputs, vehicle_name, MAX_COSIM_COACHES};
use railvib::bridge::BridgeParams;
use railvib::params::{Params, PARAMS};
use railvib::passage::report::{train_json, train_table, PassageReport, SweepReport};
use railvib::passage::sweep::{marker_speeds, speed_count, speed_list, SWEEP_COLUMNS};
use railvib::passage::{chart, estimate, sweep::SWEEP_TARGET, SampledPassage, SweepRow};
use railvib::passage::{csv_columns, reference_passage, reference_substeps, train_passage};
use railvib::passage::{CoachSignals, EnChecks, PassageFigures, PassageSignals, ReferenceErrors};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// Arguments of `railvib cosim`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The vehicle FMU (default: `../fmu/RailVehicle.fmu` next to this executable's directory,
    /// else `target/fmu/RailVehicle.fmu`).
    #[arg(long, value_name = "FMU")]
    pub vehicle_fmu: Option<PathBuf>,
    /// The bridge FMU (default: found like the vehicle FMU, `RailBridge.fmu`).
    #[arg(long, value_name = "FMU")]
    pub bridge_fmu: Option<PathBuf>,
    /// Running speed, km/h.
    #[arg(long, default_value_t = 200.0)]
    pub speed_kmh: f64,
    /// Communication step, s. The default 0.1 ms keeps every figure of the summary within
    /// 0.5 % of the converged passage at 200 and 300 km/h with the default scheme (measured
    /// against the monolithic reference: worst 0.35 % / 0.41 %, the all-mode deck
    /// acceleration; docs/bridge.md). At 1 ms the midspan deflection and carbody
    /// accelerations are still within 0.3 %, but the deck acceleration is off by +139 % and the
    /// wheel loads by 8 %: the bridge evaluates its acceleration with the extrapolated wheel
    /// loads, whose 215 Hz contact oscillation the 1-ms extrapolation gets wrong by tens of
    /// kN. Held inputs (--extrapolation none) need a much smaller step (docs/coupling.md).
    #[arg(long, default_value_t = 1e-4)]
    pub step: f64,
    /// Do not run the passage a second time at 2h for the step-doubling error estimate of
    /// each figure (|F(h) − F(2h)|/3, the coupling being second order), printed as "est.
    /// error" (co-simulation only).
    #[arg(long)]
    pub no_error_estimate: bool,
    /// Coupling scheme: jacobi or gauss-seidel (in the order of --order).
    #[arg(long, default_value = "gauss-seidel", value_parser = parse_scheme)]
    pub scheme: Scheme,
    /// Which FMU steps first in gauss-seidel: vehicle-first or bridge-first (the second one
    /// gets the first one's outputs at the end of the step).
    /// With linear extrapolation the bridge first is several times more accurate: the vehicle,
    /// whose stiff contact turns any error of the rail position into a force, then
    /// interpolates the bridge's outputs. With held inputs the order makes no difference
    /// (the vehicle's outputs are the same, the bridge's shifted by one step).
    #[arg(long, default_value = "bridge-first", value_parser = ["vehicle-first", "bridge-first"])]
    pub order: String,
    /// Input extrapolation: none (held inputs) or linear (slopes via fmi2SetRealInputDerivatives).
    #[arg(long, default_value = "linear", value_parser = parse_extrapolation)]
    pub extrapolation: Extrapolation,
    /// With linear extrapolation, take the slope of a source not yet stepped from its exact
    /// output derivative (fmi2GetRealOutputDerivatives) instead of the backward difference of
    /// its last two outputs. Not the default: at 1 ms the tangent of the wheel loads (whose
    /// 215 Hz contact mode is at ωh ≈ 1.35) extrapolates worse than the secant, bridge first
    /// 0.95 % / 1.6 % instead of 0.26 % / 0.41 %; with the vehicle first it helps (0.95 % /
    /// 1.6 % instead of 1.7 % / 2.8 %).
    #[arg(long)]
    pub output_derivatives: bool,
    /// Position of the leading wheelset at t = 0, m from the left support (negative: before
    /// the span).
    #[arg(long, default_value_t = -1.0, allow_negative_numbers = true)]
    pub x_start: f64,
    /// End time, s (default: the last wheelset leaves the span, plus 1 s). Rounded up to a
    /// whole number of communication steps.
    #[arg(long)]
    pub t_end: Option<f64>,
    /// Vehicle parameter set: seed001, seed002, seed003, thesis.
    #[arg(long, default_value = "seed001")]
    pub preset: String,
    /// A TOML or JSON vehicle parameter file (all fields, or `preset = "NAME"` plus overrides).
    #[arg(long, value_name = "FILE", conflicts_with = "preset")]
    pub params_file: Option<PathBuf>,
    /// Suspended equipment: none, rigid, elastic (default: the preset's own).
    #[arg(long)]
    pub equipment: Option<String>,
    /// Override a vehicle parameter, NAME=VALUE (repeatable; names as in `railvib params`).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
    /// Override a bridge parameter, NAME=VALUE (repeatable): L [m], EI [N·m²], mu [kg/m],
    /// zeta [-], n_modes.
    #[arg(long = "bridge-param", value_name = "NAME=VALUE")]
    pub bridge_params: Vec<String>,
    /// Write the time series (CSV): time, z_midspan, acc_midspan, acc_centre, acc_bogie1,
    /// acc_bogie2, rail_z_j, wheel_load_j, contact_lost_j.
    #[arg(long, value_name = "CSV")]
    pub csv: Option<PathBuf>,
    /// Plot midspan deflection and carbody accelerations (SVG).
    #[arg(long, value_name = "SVG")]
    pub plot: Option<PathBuf>,
    /// Abscissa of the plot: time, or position of the leading wheelset.
    #[arg(long, default_value = "time", value_parser = ["time", "position"])]
    pub plot_over: String,
    /// Also run the monolithic reference (`railvib::bridge::coupled::monolithic_passage`) at
    /// the communication points and print the coupling error.
    #[arg(long)]
    pub reference: bool,
    /// RK4 steps of the reference per communication step (default: a step of at most 20 µs).
    #[arg(long)]
    pub reference_substeps: Option<usize>,
    /// Reproduce fmpy 0.3.32's simulate_ssp: connections start at 0 and communication points
    /// are accumulated (t ← t + h). Use with --scheme jacobi --extrapolation none.
    #[arg(long)]
    pub fmpy_compatible: bool,
    /// Interface: cs (co-simulation, the schemes above) or me (Model Exchange: one ODE system
    /// integrated by DOP853; --scheme, --order, --extrapolation and --output-derivatives do
    /// not apply, --step is the output interval).
    #[arg(long, default_value = "cs", value_parser = ["cs", "me"])]
    pub interface: String,
    /// Model Exchange: relative tolerance of DOP853.
    #[arg(long, default_value_t = 1e-8)]
    pub rtol: f64,
    /// Model Exchange: absolute tolerance of every state (default: rtol × the state's nominal).
    #[arg(long)]
    pub atol: Option<f64>,
    /// A speed sweep instead of one passage: FROM:TO:STEP in km/h (e.g. 100:350:5), one
    /// co-simulated passage per speed (all cores), each with its step-doubling error
    /// estimate; --csv writes one row per speed, --plot the deck acceleration, deflection and
    /// carbody acceleration against speed with the resonance speeds f₁·2a_c/i and the
    /// cancellation speeds 2f₁L/(2i+1) marked.
    #[arg(long, value_name = "FROM:TO:STEP", allow_negative_numbers = true)]
    pub sweep: Option<String>,
    /// A train of N identical coaches. Co-simulated (the default, 1 … 16 coaches): N vehicle
    /// FMU instances on one bridge FMU instance with n_loads = 4N, with the same summary,
    /// step-doubling estimate and --reference (the N-coach monolithic model) as one coach; the
    /// carbody and wheel-load figures are the worst coach's (the summary names it). With
    /// --monolithic (1 … 64 coaches) the monolithic model alone. --sweep with N > 1 always
    /// runs the monolithic model (one co-simulated train passage per speed and step halving
    /// would be too slow for a sweep).
    #[arg(long, default_value_t = 1)]
    pub coaches: usize,
    /// Compute the passage by the monolithic model only
    /// (`railvib::bridge::coupled::monolithic_train`: vehicles and span as one linear system,
    /// RK4 at ≤ 20 µs, sampled every --step), no FMUs: trains of up to 64 coaches.
    #[arg(long)]
    pub monolithic: bool,
    /// Coach length d, m: distance between corresponding wheelsets of neighbouring coaches
    /// (the resonance speeds of a train are f₁·d/i).
    #[arg(long, default_value_t = 26.4)]
    pub coach_length: f64,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// Echo the FMUs' logs to stderr.
    #[arg(long)]
    pub log: bool,
}

fn parse_scheme(s: &str) -> Result<Scheme, String> {
    Scheme::from_name(s).ok_or_else(|| format!("'{s}': expected jacobi or gauss-seidel"))
}

fn parse_extrapolation(s: &str) -> Result<Extrapolation, String> {
    Extrapolation::from_name(s).ok_or_else(|| format!("'{s}': expected none or linear"))
}

/// What one coupled run needs besides the FMUs.
#[derive(Clone)]
struct Setup {
    train: Train,
    params: Params,
    bridge: BridgeParams,
    speed: f64,
    x_start: f64,
    t_end: f64,
    options: CosimOptions,
    /// Gauss–Seidel order: the bridge steps first.
    bridge_first: bool,
}

impl Setup {
    /// The same passage with the communication step `h`, to the end time rounded up to it.
    fn with_step(&self, h: f64, t_end: f64) -> Setup {
        let stop = (t_end / h - 1e-9).ceil().max(1.0) * h;
        let options = CosimOptions {
            step_size: h,
            stop_time: stop,
            ..self.options.clone()
        };
        Setup {
            t_end: stop,
            options,
            ..self.clone()
        }
    }

    /// The monolithic reference on this run's communication grid.
    fn reference(
        &self,
        sub: Option<usize>,
    ) -> Result<railvib::bridge::coupled::TrainPassage, String> {
        let h = self.options.step_size;
        let spec = PassageSpec {
            speed: self.speed,
            x_start: self.x_start,
            t_end: self.t_end,
            dt_out: h,
            substeps: reference_substeps(sub, h),
        };
        reference_passage(&self.params, &self.bridge, &self.train, &spec).map_err(|e| e.to_string())
    }
}

/// The components: the bridge (`n_loads` = 4N for a train), then coach c with every vehicle
/// constant, the external track, the speed and `x_start − (c − 1)·d` (or the coaches first).
fn components<'f>(vehicle: &'f Fmu, bridge: &'f Fmu, s: &Setup) -> Vec<Component<'f>> {
    let (b, n) = (&s.bridge, s.train.coaches);
    let mut bp: Vec<(String, StartValue)> =
        [("L", b.l), ("EI", b.ei), ("mu", b.mu), ("zeta", b.zeta)]
            .iter()
            .map(|(k, v)| (k.to_string(), StartValue::Real(*v)))
            .collect();
    bp.push(("n_modes".into(), StartValue::Integer(b.n_modes as i32)));
    if n > 1 {
        bp.push(("n_loads".into(), StartValue::Integer(4 * n as i32)));
    }
    let mut v = vec![Component {
        name: "bridge".into(),
        fmu: bridge,
        parameters: bp,
    }];
    for c in 1..=n {
        let p = &s.params;
        let mut vp: Vec<(String, StartValue)> = PARAMS
            .iter()
            .map(|i| (i.name.to_string(), StartValue::Real(i.get(p))))
            .collect();
        let code = railvib::fmu::vehicle::variables::equipment_code(p.equipment);
        let x_start = s.x_start - (c - 1) as f64 * s.train.coach_length;
        for (k, x) in [
            ("bending_modes", StartValue::Integer(p.bending_modes as i32)),
            ("equipment", StartValue::Integer(code)),
            ("track_model", StartValue::Integer(5)),
            ("speed", StartValue::Real(s.speed)),
            ("x_start", StartValue::Real(x_start)),
        ] {
            vp.push((k.into(), x));
        }
        v.push(Component {
            name: vehicle_name(c, n),
            fmu: vehicle,
            parameters: vp,
        });
    }
    if !s.bridge_first {
        v.rotate_left(1);
    }
    v
}

fn connections(n: usize) -> Vec<Connection> {
    let links = railvib::bridge::system::train_connections(n);
    let name = |(c, v): &(String, String)| format!("{c}.{v}");
    links
        .iter()
        .map(|l| Connection::new(name(&l.from), name(&l.to)))
        .collect()
}

fn run_cosim(vehicle: &Fmu, bridge: &Fmu, s: &Setup) -> Result<CosimResult, String> {
    cosimulate(
        &components(vehicle, bridge, s),
        &connections(s.train.coaches),
        &s.options,
    )
    .map_err(harness_error)
}

/// The passage with the Model-Exchange master, output every `--step`.
fn run_me(
    vehicle: &Fmu,
    bridge: &Fmu,
    s: &Setup,
    a: &Args,
) -> Result<(CosimResult, MeStats), String> {
    let o = &s.options;
    let options = MeOptions {
        start_time: o.start_time,
        stop_time: o.stop_time,
        output_interval: o.step_size,
        rtol: a.rtol,
        atol: a.atol,
        outputs: o.outputs.clone(),
        logging_on: o.logging_on,
        echo_log: o.echo_log,
        ..MeOptions::default()
    };
    let r = me_simulate(
        &components(vehicle, bridge, s),
        &connections(s.train.coaches),
        &options,
    )
    .map_err(harness_error)?;
    Ok((r.result, r.stats))
}

/// The recorded signals of a run of `n` coaches.
fn signals(r: &CosimResult, n: usize) -> Result<PassageSignals<'_>, String> {
    let c = |name: &str| {
        r.column(name)
            .ok_or_else(|| format!("internal: {name} was not recorded"))
    };
    let coach = |k: usize| -> Result<CoachSignals, String> {
        let f = |a: &str| c(&format!("{}.{a}", vehicle_name(k, n)));
        let four = |a: &str| -> Result<[&[f64]; 4], String> {
            Ok([
                f(&format!("{a}[1]"))?,
                f(&format!("{a}[2]"))?,
                f(&format!("{a}[3]"))?,
                f(&format!("{a}[4]"))?,
            ])
        };
        Ok(CoachSignals {
            carbody: [f("acc_centre")?, f("acc_bogie1")?, f("acc_bogie2")?],
            wheel_load: four("wheel_load")?,
            contact_lost: four("contact_lost")?,
        })
    };
    Ok(PassageSignals {
        time: &r.time,
        z_midspan: c("bridge.z_midspan")?,
        acc_midspan: c("bridge.acc_midspan")?,
        acc_midspan_en: c("bridge.acc_midspan_en")?,
        theta: [c("bridge.theta_left")?, c("bridge.theta_right")?],
        rail_z: (1..=4 * n)
            .map(|l| c(&format!("bridge.rail_z[{l}]")))
            .collect::<Result<_, _>>()?,
        coaches: (1..=n).map(coach).collect::<Result<_, _>>()?,
    })
}

fn write_csv(path: &Path, s: &PassageSignals) -> Result<(), String> {
    let cols = csv_columns(s);
    let mut header = vec!["time"];
    header.extend(cols.iter().map(|(n, _)| n.as_str()));
    let rows = (0..s.time.len())
        .map(|k| std::iter::once(s.time[k]).chain(cols.iter().map(move |c| c.1[k])));
    write_file(path, &fmi_harness::csv::format(&header, rows))
}

fn pretty(v: &Value) -> Result<String, String> {
    serde_json::to_string_pretty(v)
        .map(|s| s + "\n")
        .map_err(|e| e.to_string())
}

pub fn run(a: Args) -> Result<(), String> {
    let model_args = ModelArgs {
        preset: a.preset.clone(),
        params_file: a.params_file.clone(),
        track: "external".into(),
        equipment: a.equipment.clone(),
        params: a.params.clone(),
        json: a.json,
    };
    let params = model_args.parameters()?;
    let bridge_p = bridge_parameters(&a.bridge_params)?;
    for (name, v, ok) in [
        ("speed-kmh", a.speed_kmh, a.speed_kmh > 0.0),
        ("step", a.step, a.step > 0.0),
    ] {
        if !(v.is_finite() && ok) {
            return Err(format!("--{name} must be positive, got {v}"));
        }
    }
    if !a.x_start.is_finite() {
        return Err(format!("--x-start must be a number, got {}", a.x_start));
    }
    let speed = a.speed_kmh / 3.6;
    let coaches = a.coaches.max(1);
    let train = Train {
        coaches,
        coach_length: a.coach_length,
    };
    let t_end = a.t_end.unwrap_or_else(|| {
        railvib::passage::train_end_time(&params, &bridge_p, &train, speed, a.x_start)
    });
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(format!("--t-end must be positive, got {t_end}"));
    }
    // A whole number of steps, so the reference's output grid is the communication grid.
    let t_end = (t_end / a.step - 1e-9).ceil().max(1.0) * a.step;
    let (scheme, extrapolation) = (a.scheme, a.extrapolation);
    if a.fmpy_compatible && (scheme != Scheme::Jacobi || extrapolation != Extrapolation::None) {
        return Err("--fmpy-compatible reproduces fmpy's master, which is Jacobi with held inputs: use it with --scheme jacobi --extrapolation none".into());
    }
    let options = CosimOptions {
        start_time: 0.0,
        stop_time: t_end,
        step_size: a.step,
        scheme,
        extrapolation,
        zero_initial_connectors: a.fmpy_compatible,
        accumulate_time: a.fmpy_compatible,
        outputs: recorded_outputs(coaches),
        logging_on: a.log,
        echo_log: a.log,
        output_derivatives: a.output_derivatives,
    };
    let setup = Setup {
        train: train.clone(),
        params,
        bridge: bridge_p,
        speed,
        x_start: a.x_start,
        bridge_first: a.order == "bridge-first",
        t_end,
        options,
    };
    let vehicle_path = locate_fmu(&a.vehicle_fmu, "RailVehicle.fmu")?;
    let bridge_path = locate_fmu(&a.bridge_fmu, "RailBridge.fmu")?;
    let vehicle =
        Fmu::open(&vehicle_path).map_err(|e| format!("{}: {e}", vehicle_path.display()))?;
    let bridge = Fmu::open(&bridge_path).map_err(|e| format!("{}: {e}", bridge_path.display()))?;
    let me = a.interface == "me";
    let train = Train {
        coaches: a.coaches,
        coach_length: a.coach_length,
    };
    if a.coaches != 1 || a.monolithic {
        if !(1..=MAX_COACHES).contains(&a.coaches) {
            return Err(format!(
                "--coaches must be between 1 and 64, got {}",
                a.coaches
            ));
        }
        let monolithic = a.monolithic || (a.sweep.is_some() && a.coaches > 1);
        if !monolithic && a.coaches > MAX_COSIM_COACHES {
            return Err(format!("--coaches {}: the bridge FMU carries at most 64 loads, {MAX_COSIM_COACHES} coaches; --monolithic computes trains of up to 64 coaches by the monolithic model", a.coaches));
        }
        let s = setup.params.wheelset_positions();
        let spread = s[0] - s[3];
        if !(a.coach_length.is_finite() && a.coach_length > spread) {
            return Err(format!("--coach-length must exceed the coach's wheelset spread 2a_c + 2a_b = {spread} m, got {}", a.coach_length));
        }
        if monolithic && (me || a.fmpy_compatible || a.reference) {
            return Err("--monolithic (and --sweep with --coaches N > 1) runs the monolithic model only: --interface, --fmpy-compatible and --reference do not apply".into());
        }
    }
    if let Some(spec) = &a.sweep {
        if me || a.fmpy_compatible || a.t_end.is_some() {
            return Err("--sweep runs co-simulated passages of the default length: it does not take --interface me, --fmpy-compatible or --t-end".into());
        }
        return sweep(&a, spec, &setup, &train, &vehicle, &bridge);
    }
    if a.monolithic {
        return train_summary(&a, &setup, &train);
    }
    if me && !(a.rtol.is_finite() && a.rtol > 0.0 && a.rtol < 1.0) {
        return Err(format!("--rtol must be in (0, 1), got {}", a.rtol));
    }
    if me && (a.fmpy_compatible || a.output_derivatives) {
        return Err("--fmpy-compatible and --output-derivatives are co-simulation options; --interface me integrates the coupled system as one ODE".into());
    }
    let started = std::time::Instant::now();
    let (res, me_stats) = if me {
        let (r, st) = run_me(&vehicle, &bridge, &setup, &a)?;
        (r, Some(st))
    } else {
        (run_cosim(&vehicle, &bridge, &setup)?, None)
    };
    let wall = started.elapsed().as_secs_f64();
    // Step doubling: the same passage at 2h, to at least the same end time.
    let coarse = if me || a.fmpy_compatible || a.no_error_estimate {
        None
    } else {
        let r = run_cosim(&vehicle, &bridge, &setup.with_step(2.0 * a.step, t_end))?;
        Some(PassageFigures::of_signals(&signals(&r, coaches)?, t_end))
    };
    let reference = if a.reference {
        Some(setup.reference(a.reference_substeps)?)
    } else {
        None
    };
    let sig = signals(&res, coaches)?;
    let errors = match &reference {
        Some(p) => Some(ReferenceErrors::between(&sig, p).map_err(|e| e.to_string())?),
        None => None,
    };
    if let Some(path) = &a.csv {
        write_csv(path, &sig)?;
    }
    let title = if me {
        let atol = a
            .atol
            .map(|t| format!(", atol = {t:e}"))
            .unwrap_or_else(|| ", atol = rtol × nominal".into());
        format!("Vehicle–bridge, {} km/h: Model Exchange (DOP853, rtol = {:e}{atol}), output every {} ms", a.speed_kmh, a.rtol, a.step * 1e3)
    } else {
        // FMI 3.0 has no input derivatives: its FMUs' inputs are held whatever the option.
        let fmi3 = vehicle.fmi_major() == 3 || bridge.fmi_major() == 3;
        let held = if fmi3 && extrapolation == Extrapolation::Linear {
            " (FMI 3.0 FMUs: held, no input derivatives)"
        } else {
            ""
        };
        let what = if coaches > 1 {
            format!("Train–bridge ({coaches} coaches of d = {} m: {coaches} vehicle FMU instances, bridge n_loads = {})", a.coach_length, 4 * coaches)
        } else {
            "Vehicle–bridge".to_string()
        };
        let scheme_name = match scheme {
            Scheme::GaussSeidel => format!("{} ({})", scheme.name(), a.order),
            _ => scheme.name().to_string(),
        };
        format!(
            "{what}, {} km/h: {scheme_name}/{}{held}, h = {} ms",
            a.speed_kmh,
            extrapolation.name(),
            a.step * 1e3
        )
    };
    if let Some(path) = &a.plot {
        let (x, x_label) = match a.plot_over.as_str() {
            "position" => (
                res.column(&format!("{}.x_wheelset[1]", vehicle_name(1, coaches)))
                    .ok_or("internal: x_wheelset[1] was not recorded")?
                    .to_vec(),
                "leading wheelset position x₁ [m]",
            ),
            _ => (res.time.clone(), "time t [s]"),
        };
        draw(
            &chart::passage_chart(
                &title,
                "co-simulation",
                &x,
                x_label,
                &sig,
                reference.as_ref(),
            ),
            path,
        )?;
    }
    let fig = PassageFigures::of_signals(&sig, t_end);
    let ref_fig = reference
        .as_ref()
        .map(|p| PassageFigures::of_train(p, res.time.len()));
    let en =
        EnChecks::new(&setup.params, &setup.bridge, &train, &fig).map_err(|e| e.to_string())?;
    let (column, source) = if me {
        ("ME", "Model-Exchange")
    } else {
        ("co-sim", "co-simulation")
    };
    let report = PassageReport {
        figures: &fig,
        coarse: coarse.as_ref(),
        reference: ref_fig.as_ref(),
        errors: errors.as_ref(),
        en: &en,
        bridge: &setup.bridge,
        vehicle: &setup.params,
        speed,
        coaches,
        column,
        source,
    };
    if a.json {
        let mut v = report.json();
        let me_json = me_stats.as_ref().map(|st| json!({"states": st.states, "event_indicators": st.event_indicators, "accepted_steps": st.accepted_steps, "rejected_steps": st.rejected_steps, "rhs_evaluations": st.rhs_evaluations, "events": st.event_times.len()}));
        for (k, x) in [
            ("interface", json!(a.interface)),
            ("rtol", json!(me.then_some(a.rtol))),
            ("atol", json!(if me { a.atol } else { None })),
            ("wall_time_s", json!(wall)),
            ("me_stats", json!(me_json)),
            ("speed_kmh", json!(a.speed_kmh)),
            ("step", json!(a.step)),
            ("scheme", json!((!me).then(|| scheme.name()))),
            ("order", json!((!me).then_some(&a.order))),
            ("extrapolation", json!((!me).then(|| extrapolation.name()))),
            ("fmpy_compatible", json!(a.fmpy_compatible)),
            ("t_end", json!(t_end)),
            ("steps", json!(res.time.len() - 1)),
            ("warnings", json!(res.warnings.len())),
            (
                "coach_length_m",
                json!((coaches > 1).then_some(a.coach_length)),
            ),
        ] {
            v[k] = x;
        }
        return emit(&pretty(&v)?);
    }
    let fmpy = if a.fmpy_compatible {
        " (fmpy-compatible start)"
    } else {
        ""
    };
    let mut o = format!(
        "{title}\n{} + {}: {} {} to t = {t_end:.4} s{fmpy}\n",
        vehicle_path.display(),
        bridge_path.display(),
        res.time.len() - 1,
        if me { "output points" } else { "steps" }
    );
    if let Some(st) = &me_stats {
        o += &format!("DOP853: {} states, {} accepted / {} rejected steps, {} right-hand sides, {} events; {wall:.3} s\n", st.states, st.accepted_steps, st.rejected_steps, st.rhs_evaluations, st.event_times.len());
    }
    o += &report.table();
    if let Some(first) = res.warnings.first() {
        let edition = if first.component == "vehicle" {
            vehicle.fmi_major()
        } else {
            bridge.fmi_major()
        };
        o += &format!(
            "{} steps returned fmi{edition}Warning (first at t = {} s, {})\n",
            res.warnings.len(),
            first.time,
            first.component
        );
    }
    emit(&o)
}

/// `--sweep FROM:TO:STEP`: one passage per speed on all cores, co-simulated with the step
/// halved until its estimate meets [`SWEEP_TARGET`] (one coach), or monolithic (a train).
fn sweep(
    a: &Args,
    spec: &str,
    base: &Setup,
    train: &Train,
    vehicle: &Fmu,
    bridge: &Fmu,
) -> Result<(), String> {
    use rayon::prelude::*;
    let bad = |why: &str| {
        format!("--sweep {spec}: {why} (expected FROM:TO:STEP in km/h, e.g. 100:350:5)")
    };
    let parts: Vec<&str> = spec.split(':').collect();
    if parts.len() != 3 {
        return Err(bad("three numbers separated by ':'"));
    }
    let v: Vec<f64> = parts
        .iter()
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .map_err(|_| bad(&format!("'{p}' is not a number")))
        })
        .collect::<Result<_, _>>()?;
    let speeds =
        speed_list(v[0], v[1], v[2]).ok_or_else(|| bad("need 0 < FROM <= TO and STEP > 0"))?;
    if speeds.len() > railvib::passage::sweep::MAX_SPEEDS {
        return Err(bad(&format!(
            "{} speeds: at most 10000",
            speed_count(v[0], v[1], v[2])
        )));
    }
    let h = base.options.step_size;
    let one = |kmh: f64| -> Result<SweepRow, String> {
        let speed = kmh / 3.6;
        if train.coaches > 1 {
            let (fig, _) = train_passage(&base.params, &base.bridge, train, speed, base.x_start, h)
                .map_err(|e| e.to_string())?;
            return Ok(SweepRow {
                speed_kmh: kmh,
                step: h,
                fig,
                estimate: ("", 0.0),
                reference: None,
            });
        }
        let t_end =
            railvib::passage::default_end_time(&base.params, &base.bridge, speed, base.x_start);
        let at = |step: f64| Setup {
            speed,
            ..base.with_step(step, t_end)
        };
        let c = estimate::halve_until_converged(h, SWEEP_TARGET, |step| {
            let res = run_cosim(vehicle, bridge, &at(step))?;
            Ok::<_, String>((
                PassageFigures::of_signals(&signals(&res, 1)?, t_end),
                res.time.len(),
            ))
        })?;
        let reference = if a.reference {
            let p = at(c.step).reference(a.reference_substeps)?;
            c.figures
                .worst_against(&PassageFigures::of_train(&p, c.record))
        } else {
            None
        };
        Ok(SweepRow {
            speed_kmh: kmh,
            step: c.step,
            fig: c.figures,
            estimate: c.estimate,
            reference,
        })
    };
    let started = std::time::Instant::now();
    let rows: Vec<SweepRow> = speeds
        .par_iter()
        .map(|&v| one(v))
        .collect::<Result<_, _>>()?;
    let wall = started.elapsed().as_secs_f64();
    let en = EnChecks::new(&base.params, &base.bridge, train, &rows[0].fig)
        .map_err(|e| e.to_string())?;
    let f1 = base.bridge.omega(1) / (2.0 * std::f64::consts::PI);
    // One coach: its axle groups (the bogies) repeat every 2a_c; a train: every coach length.
    let d = if train.coaches > 1 {
        train.coach_length
    } else {
        2.0 * base.params.a_c
    };
    let (lo, hi) = (speeds[0] / 3.6, speeds[speeds.len() - 1] / 3.6);
    let (resonance, cancellation) = marker_speeds(f1, d, base.bridge.l, lo, hi);
    let report = SweepReport {
        rows: &rows,
        resonance: &resonance,
        cancellation: &cancellation,
        d,
        coaches: train.coaches,
        with_reference: a.reference,
        en: &en,
    };
    if let Some(path) = &a.csv {
        let values = report.values();
        write_file(path, &fmi_harness::csv::format(&SWEEP_COLUMNS, values))?;
    }
    if let Some(path) = &a.plot {
        draw(
            &chart::sweep_chart(
                &rows,
                &resonance,
                &cancellation,
                &en,
                train.coaches,
                train.coach_length,
            ),
            path,
        )?;
    }
    if a.json {
        let mut v = report.json(f1);
        v["step"] = json!(h);
        v["wall_time_s"] = json!(wall);
        return emit(&pretty(&v)?);
    }
    let threads = rayon::current_num_threads();
    let n = rows.len();
    let mut o = if train.coaches > 1 {
        format!("Speed sweep {spec} km/h: {n} passages, {threads} threads, {wall:.2} s\n{} coaches of d = {} m, monolithic model (RK4 at ≤ 20 µs, sampled every {} ms; no co-simulation, no error estimate)\n", train.coaches, train.coach_length, h * 1e3)
    } else {
        let o = &base.options;
        format!("Speed sweep {spec} km/h: {n} passages, {}/{}, h = {} ms halved per speed until the step-doubling estimate of every figure is below {} %, {threads} threads, {wall:.2} s\n", o.scheme.name(), o.extrapolation.name(), h * 1e3, 100.0 * SWEEP_TARGET)
    };
    o += &report.table();
    emit(&o)
}

/// `--monolithic`: the train's passage by the monolithic model; `--csv` and `--plot` write
/// its time series as those of a co-simulated passage.
fn train_summary(a: &Args, s: &Setup, train: &Train) -> Result<(), String> {
    let started = std::time::Instant::now();
    let h = s.options.step_size;
    let (fig, t) = train_passage(&s.params, &s.bridge, train, s.speed, s.x_start, h)
        .map_err(|e| e.to_string())?;
    let wall = started.elapsed().as_secs_f64();
    let en = EnChecks::new(&s.params, &s.bridge, train, &fig).map_err(|e| e.to_string())?;
    let f1 = s.bridge.omega(1) / (2.0 * std::f64::consts::PI);
    let resonance = railvib::bridge::en1990::resonance_speeds(f1, train.coach_length, 4);
    let sampled = SampledPassage::of_train(&t);
    let sig = sampled.signals();
    if let Some(path) = &a.csv {
        write_csv(path, &sig)?;
    }
    if let Some(path) = &a.plot {
        let title = format!(
            "Train of {} coaches (d = {} m), {} km/h: monolithic model",
            train.coaches, train.coach_length, a.speed_kmh
        );
        let (x, x_label): (Vec<f64>, _) = match a.plot_over.as_str() {
            "position" => (
                t.time.iter().map(|t| s.x_start + s.speed * t).collect(),
                "leading wheelset position x₁ [m]",
            ),
            _ => (t.time.clone(), "time t [s]"),
        };
        draw(
            &chart::passage_chart(&title, "monolithic model", &x, x_label, &sig, None),
            path,
        )?;
    }
    if a.json {
        let mut v = train_json(&fig, &en, f1, &resonance);
        for (k, x) in [
            ("model", json!("monolithic")),
            ("coaches", json!(train.coaches)),
            ("coach_length_m", json!(train.coach_length)),
            ("speed_kmh", json!(a.speed_kmh)),
            ("step", json!(h)),
            ("t_end", json!(t.time.last().copied().unwrap_or(0.0))),
            ("wall_time_s", json!(wall)),
        ] {
            v[k] = x;
        }
        return emit(&pretty(&v)?);
    }
    let o = format!("Train of {} coaches (d = {} m) over the span, {} km/h: monolithic model (RK4 at ≤ 20 µs, sampled every {} ms; --monolithic), {wall:.2} s\n", train.coaches, train.coach_length, a.speed_kmh, h * 1e3);
    emit(&(o + &train_table(&fig, &en, train.coaches, &resonance)))
}
