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

use crate::common::{emit, outln, ModelArgs};
use crate::plot::{Axis, Figure, LegendPos, Panel, Series};
use fmi_harness::cosim::{
    cosimulate, Component, Connection, CosimOptions, CosimResult, Extrapolation, Scheme,
};
use fmi_harness::me::{me_simulate, MeOptions, MeStats};
use fmi_harness::{Fmu, StartValue};
use railvib::bridge::analytic::static_midspan_envelope;
use railvib::bridge::coupled::{
    monolithic_passage, monolithic_train, Passage, PassageSpec, Train, TrainPassage,
};
use railvib::bridge::en1990::{Comfort, DECK_ACC_LIMIT_BALLASTED, DECK_ACC_LIMIT_DIRECT_FASTENED};
use railvib::bridge::{Bridge, BridgeParams};
use railvib::params::{Params, PARAMS};
use serde_json::json;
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

/// The FMU given, else `<exe dir>/../fmu/NAME` (the FMU built with this executable), else
/// `target/fmu/NAME` (relative to the working directory, as `railvib simulate`).
fn locate(given: &Option<PathBuf>, name: &str) -> Result<PathBuf, String> {
    if let Some(p) = given {
        return Ok(p.clone());
    }
    let mut tried = Vec::new();
    if let Some(dir) = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(Path::to_path_buf))
    {
        tried.push(dir.join("..").join("fmu").join(name));
    }
    tried.push(Path::new("target").join("fmu").join(name));
    let found = tried.iter().find(|p| p.is_file()).map(|p| {
        // Shown relative to the working directory where it lies below it
        // (`target/fmu/RailVehicle.fmu`, not `…/target/release/../fmu/RailVehicle.fmu`).
        let p = p.canonicalize().unwrap_or_else(|_| p.clone());
        std::env::current_dir()
            .ok()
            .and_then(|cwd| {
                p.strip_prefix(cwd.canonicalize().ok()?)
                    .ok()
                    .map(Path::to_path_buf)
            })
            .unwrap_or(p)
    });
    found.ok_or_else(|| {
        format!(
            "{name} not found (tried {}): build it with `cargo run --release -p fmu-build` or \
             pass its path",
            tried
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )
    })
}

/// The bridge constants with every `--bridge-param` applied, validated.
pub fn bridge_parameters(overrides: &[String]) -> Result<BridgeParams, String> {
    let mut b = BridgeParams::default();
    for s in overrides {
        let (name, value) = s
            .split_once('=')
            .ok_or_else(|| format!("--bridge-param {s}: expected NAME=VALUE"))?;
        let (name, value) = (name.trim(), value.trim());
        let x: f64 = value
            .parse()
            .map_err(|_| format!("--bridge-param {s}: '{value}' is not a number"))?;
        match name {
            "L" => b.l = x,
            "EI" => b.ei = x,
            "mu" => b.mu = x,
            "zeta" => b.zeta = x,
            "n_modes" => {
                if x.fract() != 0.0 || x < 0.0 {
                    return Err(format!(
                        "--bridge-param {s}: n_modes must be a whole number"
                    ));
                }
                b.n_modes = x as usize;
            }
            _ => {
                return Err(format!(
                    "--bridge-param {s}: unknown bridge parameter '{name}' (L, EI, mu, zeta, \
                     n_modes)"
                ))
            }
        }
    }
    b.validate().map_err(|e| e.to_string())?;
    Ok(b)
}

/// Default end time: the last wheelset has left the span, plus 1 s.
pub fn default_t_end(p: &Params, b: &BridgeParams, speed: f64, x_start: f64) -> f64 {
    let s = p.wheelset_positions();
    (b.l + (s[0] - s[3]) - x_start) / speed + 1.0
}

/// Errors against the monolithic reference: max error / reference peak of each series, and
/// the relative error of the summary values.
struct RefErrors {
    z_midspan: f64,
    acc_centre: f64,
    acc_midspan: f64,
    acc_midspan_en: f64,
    /// The largest of the four wheel loads' errors.
    wheel_load: f64,
    peak_deck_acceleration: f64,
    min_wheel_load: f64,
}

/// What one coupled run needs besides the FMUs.
#[derive(Clone)]
struct Setup {
    /// N — coaches (1 … 16), each a vehicle FMU instance.
    coaches: usize,
    /// d — coach length, m (coach c starts (c − 1)·d behind coach 1).
    coach_length: f64,
    params: Params,
    bridge: BridgeParams,
    speed: f64,
    x_start: f64,
    t_end: f64,
    options: CosimOptions,
    /// Gauss–Seidel order: the bridge steps first.
    bridge_first: bool,
}

/// The recorded variables of a train of `n` coaches, in CSV order, with their CSV names (the
/// last, the leading wheelset's position, is not written): for one coach the components
/// `vehicle` and `bridge` and the columns `acc_centre`, `rail_z_j`, …; for a train the carbody
/// accelerations of coach c as `vehicleC_acc_centre`, … and the loads numbered as the
/// bridge's, `rail_z_l`, `wheel_load_l`, `contact_lost_l` with l = 4(c − 1) + j.
fn recorded(n: usize) -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = [
        ("bridge.z_midspan", "z_midspan"),
        ("bridge.acc_midspan", "acc_midspan"),
        ("bridge.acc_midspan_en", "acc_midspan_en"),
        ("bridge.theta_left", "theta_left"),
        ("bridge.theta_right", "theta_right"),
    ]
    .iter()
    .map(|(a, b)| (a.to_string(), b.to_string()))
    .collect();
    for c in 1..=n {
        let veh = vehicle_name(c, n);
        for a in ["acc_centre", "acc_bogie1", "acc_bogie2"] {
            let csv = if n == 1 {
                a.to_string()
            } else {
                format!("{veh}_{a}")
            };
            v.push((format!("{veh}.{a}"), csv));
        }
    }
    for l in 1..=4 * n {
        v.push((format!("bridge.rail_z[{l}]"), format!("rail_z_{l}")));
    }
    for (var, csv) in [
        ("wheel_load", "wheel_load"),
        ("contact_lost", "contact_lost"),
    ] {
        for c in 1..=n {
            for j in 1..=4 {
                let l = 4 * (c - 1) + j;
                v.push((
                    format!("{}.{var}[{j}]", vehicle_name(c, n)),
                    format!("{csv}_{l}"),
                ));
            }
        }
    }
    v.push((
        format!("{}.x_wheelset[1]", vehicle_name(1, n)),
        "x_wheelset_1".into(),
    ));
    v
}

/// The component name of coach c (1-based) of n.
fn vehicle_name(c: usize, n: usize) -> String {
    railvib::bridge::system::vehicle_name(c, n)
}

/// The connections of a train of `n` coaches (n = 1: the spec's twelve).
fn connections(n: usize) -> Vec<Connection> {
    railvib::bridge::system::train_connections(n)
        .into_iter()
        .map(|l| {
            Connection::new(
                format!("{}.{}", l.from.0, l.from.1),
                format!("{}.{}", l.to.0, l.to.1),
            )
        })
        .collect()
}

/// Every vehicle constant of `p` as FMU parameters (so presets and overrides reach the FMU),
/// plus the external track, the speed and the start position.
fn vehicle_parameters(p: &Params, speed: f64, x_start: f64) -> Vec<(String, StartValue)> {
    let mut v: Vec<(String, StartValue)> = PARAMS
        .iter()
        .map(|info| (info.name.to_string(), StartValue::Real(info.get(p))))
        .collect();
    v.push((
        "bending_modes".into(),
        StartValue::Integer(p.bending_modes as i32),
    ));
    v.push((
        "equipment".into(),
        StartValue::Integer(railvib::fmu::vehicle::variables::equipment_code(
            p.equipment,
        )),
    ));
    v.push(("track_model".into(), StartValue::Integer(5)));
    v.push(("speed".into(), StartValue::Real(speed)));
    v.push(("x_start".into(), StartValue::Real(x_start)));
    v
}

/// The bridge FMU's parameters; `n_loads` = 4·coaches is set for a train only (one coach
/// is the FMU's default, 4).
fn bridge_fmu_parameters(b: &BridgeParams, coaches: usize) -> Vec<(String, StartValue)> {
    let mut v = vec![
        ("L".into(), StartValue::Real(b.l)),
        ("EI".into(), StartValue::Real(b.ei)),
        ("mu".into(), StartValue::Real(b.mu)),
        ("zeta".into(), StartValue::Real(b.zeta)),
        ("n_modes".into(), StartValue::Integer(b.n_modes as i32)),
    ];
    if coaches > 1 {
        v.push(("n_loads".into(), StartValue::Integer(4 * coaches as i32)));
    }
    v
}

/// The components of a run: the bridge, then the coaches (coach c's `x_start` is
/// `x_start − (c − 1)·d`), or the coaches first (`bridge_first` false).
fn components<'f>(vehicle: &'f Fmu, bridge: &'f Fmu, s: &Setup) -> Vec<Component<'f>> {
    let mut v = vec![Component {
        name: "bridge".into(),
        fmu: bridge,
        parameters: bridge_fmu_parameters(&s.bridge, s.coaches),
    }];
    for c in 1..=s.coaches {
        v.push(Component {
            name: vehicle_name(c, s.coaches),
            fmu: vehicle,
            parameters: vehicle_parameters(
                &s.params,
                s.speed,
                s.x_start - (c - 1) as f64 * s.coach_length,
            ),
        });
    }
    if !s.bridge_first {
        v.rotate_left(1);
    }
    v
}

/// Formats a harness error with the FMU log it carries.
fn with_log(e: fmi_harness::HarnessError) -> String {
    let log: Vec<String> = e
        .log()
        .unwrap_or(&[])
        .iter()
        .map(|r| format!("  [{}] {}", r.category, r.message))
        .collect();
    if log.is_empty() {
        e.to_string()
    } else {
        format!("{e}\nFMU log:\n{}", log.join("\n"))
    }
}

fn run_cosim(vehicle: &Fmu, bridge: &Fmu, s: &Setup) -> Result<CosimResult, String> {
    cosimulate(
        &components(vehicle, bridge, s),
        &connections(s.coaches),
        &s.options,
    )
    .map_err(with_log)
}

/// The passage with the Model-Exchange master: the same components, connections and
/// recorded variables, output every `--step`.
fn run_me(
    vehicle: &Fmu,
    bridge: &Fmu,
    s: &Setup,
    rtol: f64,
    atol: Option<f64>,
) -> Result<(CosimResult, MeStats), String> {
    let components = components(vehicle, bridge, s);
    let options = MeOptions {
        start_time: s.options.start_time,
        stop_time: s.options.stop_time,
        output_interval: s.options.step_size,
        rtol,
        atol,
        outputs: s.options.outputs.clone(),
        logging_on: s.options.logging_on,
        echo_log: s.options.echo_log,
        ..MeOptions::default()
    };
    let r = me_simulate(&components, &connections(s.coaches), &options).map_err(with_log)?;
    Ok((r.result, r.stats))
}

/// Reference substeps: the given number, else an RK4 step of at most 20 µs (the reference's
/// own default, ωh ≤ 0.05 for the fastest mode of the default system).
fn substeps(given: Option<usize>, h: f64) -> usize {
    given.unwrap_or_else(|| (h / 2e-5 - 1e-9).ceil().max(1.0) as usize)
}

/// The monolithic reference on the communication grid: [`monolithic_passage`] for one coach
/// (as a one-coach [`TrainPassage`]), [`monolithic_train`] for a train.
fn run_reference(s: &Setup, sub: usize) -> Result<TrainPassage, String> {
    let spec = PassageSpec {
        speed: s.speed,
        x_start: s.x_start,
        t_end: s.t_end,
        dt_out: s.options.step_size,
        substeps: sub,
    };
    if s.coaches == 1 {
        let p = monolithic_passage(&s.params, &s.bridge, &spec).map_err(|e| e.to_string())?;
        return Ok(one_coach(p));
    }
    let train = Train {
        coaches: s.coaches,
        coach_length: s.coach_length,
    };
    monolithic_train(&s.params, &train, &s.bridge, &spec).map_err(|e| e.to_string())
}

/// A one-coach passage in the train's layout.
fn one_coach(p: Passage) -> TrainPassage {
    let carbody = (0..p.time.len())
        .map(|k| vec![[p.acc_centre[k], p.acc_bogie1[k], p.acc_bogie2[k]]])
        .collect();
    TrainPassage {
        carbody,
        rail_z: p.rail_z.iter().map(|r| r.to_vec()).collect(),
        wheel_load: p.wheel_load.iter().map(|r| r.to_vec()).collect(),
        time: p.time,
        z_midspan: p.z_midspan,
        acc_midspan: p.acc_midspan,
        acc_midspan_en: p.acc_midspan_en,
        theta: p.theta,
    }
}

/// max |a − b| / max |b| over the common communication points.
fn rel_error(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let peak = b[..n].iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let err = (0..n).fold(0.0f64, |m, k| m.max((a[k] - b[k]).abs()));
    // A reference that stays 0 (e.g. no load ever on the span): report the absolute error.
    if peak > 0.0 {
        err / peak
    } else {
        err
    }
}

/// |a − b| / |b| (the absolute difference if b = 0).
fn rel_diff(a: f64, b: f64) -> f64 {
    if b != 0.0 {
        (a - b).abs() / b.abs()
    } else {
        (a - b).abs()
    }
}

fn min_of(y: impl Iterator<Item = f64>) -> f64 {
    y.fold(f64::INFINITY, f64::min)
}

fn peak_abs(y: &[f64]) -> f64 {
    y.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

fn rms(y: &[f64]) -> f64 {
    (y.iter().map(|x| x * x).sum::<f64>() / y.len().max(1) as f64).sqrt()
}

fn col<'a>(r: &'a CosimResult, name: &str) -> Result<&'a [f64], String> {
    r.column(name)
        .ok_or_else(|| format!("internal: {name} was not recorded"))
}

fn write_csv(r: &CosimResult, path: &Path, coaches: usize) -> Result<(), String> {
    let rec = recorded(coaches);
    let mut header = vec!["time"];
    header.extend(rec.iter().take(rec.len() - 1).map(|(_, c)| c.as_str()));
    let cols: Vec<&[f64]> = rec
        .iter()
        .take(rec.len() - 1)
        .map(|(n, _)| col(r, n))
        .collect::<Result<_, _>>()?;
    let rows =
        (0..r.time.len()).map(|k| std::iter::once(r.time[k]).chain(cols.iter().map(move |c| c[k])));
    let text = fmi_harness::csv::format(&header, rows);
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
    }
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The co-simulation's midspan deflection and coach 1's carbody accelerations (and the
/// reference's coach 1).
fn plot(
    r: &CosimResult,
    reference: Option<&TrainPassage>,
    over_position: bool,
    title: &str,
    path: &Path,
    coaches: usize,
) -> Result<(), String> {
    let lead = vehicle_name(1, coaches);
    let x: Vec<f64> = if over_position {
        col(r, &format!("{lead}.x_wheelset[1]"))?.to_vec()
    } else {
        r.time.clone()
    };
    let x_axis = if over_position {
        "leading wheelset position x₁ [m]"
    } else {
        "time t [s]"
    };
    let mm = |y: &[f64]| y.iter().map(|v| v * 1e3).collect::<Vec<_>>();
    let mut deflection = Panel::new(
        "Bridge midspan deflection (up positive)",
        Axis::linear(x_axis),
        Axis::linear("z_midspan [mm]"),
    )
    .legend(LegendPos::UpperRight)
    .with(Series::new("co-simulation", x.clone(), mm(col(r, "bridge.z_midspan")?)).color(0));
    if let Some(p) = reference {
        let n = p.z_midspan.len().min(x.len());
        deflection = deflection.with(
            Series::new(
                "monolithic reference",
                x[..n].to_vec(),
                mm(&p.z_midspan[..n]),
            )
            .color(1)
            .dashed(),
        );
    }
    let mut acc = Panel::new(
        "Carbody vertical acceleration",
        Axis::linear(x_axis),
        Axis::linear("acceleration [m/s²]"),
    )
    .legend(LegendPos::UpperRight);
    for (i, name) in ["acc_centre", "acc_bogie1", "acc_bogie2"]
        .iter()
        .enumerate()
    {
        acc = acc.with(
            Series::new(
                *name,
                x.clone(),
                col(r, &format!("{lead}.{name}"))?.to_vec(),
            )
            .color(i + 2),
        );
    }
    if let Some(p) = reference {
        let n = p.carbody.len().min(x.len());
        acc = acc.with(
            Series::new(
                "acc_centre (monolithic)",
                x[..n].to_vec(),
                p.carbody[..n].iter().map(|c| c[0][0]).collect(),
            )
            .color(1)
            .dashed(),
        );
    }
    Figure::new(title, 1)
        .with(deflection)
        .with(acc)
        .write_svg(path)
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
    if !(a.speed_kmh.is_finite() && a.speed_kmh > 0.0) {
        return Err(format!("--speed-kmh must be positive, got {}", a.speed_kmh));
    }
    if !(a.step.is_finite() && a.step > 0.0) {
        return Err(format!("--step must be positive, got {}", a.step));
    }
    if !a.x_start.is_finite() {
        return Err(format!("--x-start must be a number, got {}", a.x_start));
    }
    let speed = a.speed_kmh / 3.6;
    let coaches = a.coaches.max(1);
    let t_end = a.t_end.unwrap_or_else(|| {
        default_t_end(&params, &bridge_p, speed, a.x_start)
            + (coaches - 1) as f64 * a.coach_length / speed
    });
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(format!("--t-end must be positive, got {t_end}"));
    }
    // A whole number of steps, so the reference's output grid is the communication grid.
    let n_steps = (t_end / a.step - 1e-9).ceil().max(1.0);
    let t_end = n_steps * a.step;
    let (scheme, extrapolation) = (a.scheme, a.extrapolation);
    if a.fmpy_compatible && (scheme != Scheme::Jacobi || extrapolation != Extrapolation::None) {
        return Err(
            "--fmpy-compatible reproduces fmpy's master, which is Jacobi with held inputs: \
             use it with --scheme jacobi --extrapolation none"
                .into(),
        );
    }
    let options = CosimOptions {
        start_time: 0.0,
        stop_time: t_end,
        step_size: a.step,
        scheme,
        extrapolation,
        zero_initial_connectors: a.fmpy_compatible,
        accumulate_time: a.fmpy_compatible,
        outputs: recorded(coaches).into_iter().map(|(n, _)| n).collect(),
        logging_on: a.log,
        echo_log: a.log,
        output_derivatives: a.output_derivatives,
    };
    let setup = Setup {
        coaches,
        coach_length: a.coach_length,
        params,
        bridge: bridge_p,
        speed,
        x_start: a.x_start,
        bridge_first: a.order == "bridge-first",
        t_end,
        options,
    };

    let vehicle_path = locate(&a.vehicle_fmu, "RailVehicle.fmu")?;
    let bridge_path = locate(&a.bridge_fmu, "RailBridge.fmu")?;
    let vehicle =
        Fmu::open(&vehicle_path).map_err(|e| format!("{}: {e}", vehicle_path.display()))?;
    let bridge = Fmu::open(&bridge_path).map_err(|e| format!("{}: {e}", bridge_path.display()))?;
    let me = a.interface == "me";
    let train = Train {
        coaches: a.coaches,
        coach_length: a.coach_length,
    };
    let cosim_max = railvib::bridge::system::MAX_COSIM_COACHES;
    if a.coaches != 1 || a.monolithic {
        if !(1..=railvib::bridge::coupled::MAX_COACHES).contains(&a.coaches) {
            return Err(format!(
                "--coaches must be between 1 and 64, got {}",
                a.coaches
            ));
        }
        let monolithic = a.monolithic || (a.sweep.is_some() && a.coaches > 1);
        if !monolithic && a.coaches > cosim_max {
            return Err(format!(
                "--coaches {}: the bridge FMU carries at most 64 loads, {cosim_max} coaches; \
                 --monolithic computes trains of up to 64 coaches by the monolithic model",
                a.coaches
            ));
        }
        let spread = setup.params.wheelset_positions();
        let spread = spread[0] - spread[3];
        if !(a.coach_length.is_finite() && a.coach_length > spread) {
            return Err(format!(
                "--coach-length must exceed the coach's wheelset spread 2a_c + 2a_b = {spread} m, \
                 got {}",
                a.coach_length
            ));
        }
        if monolithic && (me || a.fmpy_compatible || a.reference) {
            return Err(
                "--monolithic (and --sweep with --coaches N > 1) runs the monolithic model \
                 only: --interface, --fmpy-compatible and --reference do not apply"
                    .into(),
            );
        }
    }
    if let Some(spec) = &a.sweep {
        if me || a.fmpy_compatible || a.t_end.is_some() {
            return Err(
                "--sweep runs co-simulated passages of the default length: it does not take \
                 --interface me, --fmpy-compatible or --t-end"
                    .into(),
            );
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
        return Err(
            "--fmpy-compatible and --output-derivatives are co-simulation options; \
             --interface me integrates the coupled system as one ODE"
                .into(),
        );
    }
    let started = std::time::Instant::now();
    let (res, me_stats) = if me {
        let (r, st) = run_me(&vehicle, &bridge, &setup, a.rtol, a.atol)?;
        (r, Some(st))
    } else {
        (run_cosim(&vehicle, &bridge, &setup)?, None)
    };
    let wall = started.elapsed().as_secs_f64();
    // Step doubling: the same passage at 2h, to at least the same end time.
    let estimate = if me || a.fmpy_compatible || a.no_error_estimate {
        None
    } else {
        let h2 = 2.0 * a.step;
        let mut coarse = Setup {
            options: CosimOptions {
                step_size: h2,
                stop_time: (t_end / h2 - 1e-9).ceil().max(1.0) * h2,
                ..setup.options.clone()
            },
            t_end: 0.0,
            ..setup.clone()
        };
        coarse.t_end = coarse.options.stop_time;
        let r = run_cosim(&vehicle, &bridge, &coarse)?;
        Some(figures_of_cosim(&r, t_end, coaches)?)
    };

    let reference = if a.reference {
        Some(run_reference(
            &setup,
            substeps(a.reference_substeps, setup.options.step_size),
        )?)
    } else {
        None
    };
    let errors = match &reference {
        Some(p) => {
            let n = p.time.len().min(res.time.len());
            if let Some(k) =
                (0..n).find(|&k| (p.time[k] - res.time[k]).abs() > 1e-9 * (1.0 + res.time[k]))
            {
                return Err(format!(
                    "internal: reference time {} ≠ communication point {} at index {k}",
                    p.time[k], res.time[k]
                ));
            }
            let deck = col(&res, "bridge.acc_midspan")?;
            let mut load_err = 0.0f64;
            let mut min_load = f64::INFINITY;
            let mut acc_err = 0.0f64;
            for c in 0..coaches {
                let veh = vehicle_name(c + 1, coaches);
                let r: Vec<f64> = p.carbody.iter().map(|a| a[c][0]).collect();
                acc_err = acc_err.max(rel_error(col(&res, &format!("{veh}.acc_centre"))?, &r));
                for j in 0..4 {
                    let w = col(&res, &format!("{veh}.wheel_load[{}]", j + 1))?;
                    let r: Vec<f64> = p.wheel_load.iter().map(|l| l[4 * c + j]).collect();
                    load_err = load_err.max(rel_error(w, &r));
                    min_load = min_load.min(min_of(w.iter().copied()));
                }
            }
            let n = p.time.len().min(res.time.len());
            let ref_min_load = min_of(p.wheel_load[..n].iter().flat_map(|l| l.iter().copied()));
            Some(RefErrors {
                z_midspan: rel_error(col(&res, "bridge.z_midspan")?, &p.z_midspan),
                acc_centre: acc_err,
                acc_midspan: rel_error(deck, &p.acc_midspan),
                acc_midspan_en: rel_error(col(&res, "bridge.acc_midspan_en")?, &p.acc_midspan_en),
                wheel_load: load_err,
                peak_deck_acceleration: rel_diff(
                    peak_abs(&deck[..n]),
                    peak_abs(&p.acc_midspan[..n]),
                ),
                min_wheel_load: rel_diff(min_load, ref_min_load),
            })
        }
        None => None,
    };

    if let Some(path) = &a.csv {
        write_csv(&res, path, coaches)?;
    }
    let scheme_name = match scheme {
        Scheme::GaussSeidel => format!("{} ({})", scheme.name(), a.order),
        _ => scheme.name().to_string(),
    };
    let title = if me {
        format!(
            "Vehicle–bridge, {} km/h: Model Exchange (DOP853, rtol = {:e}{}), output every {} ms",
            a.speed_kmh,
            a.rtol,
            a.atol
                .map(|t| format!(", atol = {t:e}"))
                .unwrap_or_else(|| ", atol = rtol × nominal".into()),
            a.step * 1e3
        )
    } else {
        // FMI 3.0 has no input derivatives: its FMUs' inputs are held whatever the option.
        let fmi3 = vehicle.fmi_major() == 3 || bridge.fmi_major() == 3;
        let held = if fmi3 && extrapolation == Extrapolation::Linear {
            " (FMI 3.0 FMUs: held, no input derivatives)"
        } else {
            ""
        };
        let what = if coaches > 1 {
            format!(
                "Train–bridge ({coaches} coaches of d = {} m: {coaches} vehicle FMU instances, \
                 bridge n_loads = {})",
                a.coach_length,
                4 * coaches
            )
        } else {
            "Vehicle–bridge".to_string()
        };
        format!(
            "{what}, {} km/h: {}/{}{held}, h = {} ms",
            a.speed_kmh,
            scheme_name,
            extrapolation.name(),
            a.step * 1e3
        )
    };
    if let Some(path) = &a.plot {
        plot(
            &res,
            reference.as_ref(),
            a.plot_over == "position",
            &title,
            path,
            coaches,
        )?;
    }

    // Summary: every figure, with its error against the reference when there is one.
    let fig = figures_of_cosim(&res, t_end, coaches)?;
    let ref_fig = reference
        .as_ref()
        .map(|p| figures_of_train(p, res.time.len()));
    let rows = summary_rows(&fig);
    let ref_rows = ref_fig.as_ref().map(summary_rows);
    let est_rows = estimate.as_ref().map(summary_rows);
    // |F(h) − F(2h)|/3 relative to F(h): the leading error term of a second-order scheme.
    let est = |i: usize| {
        est_rows
            .as_ref()
            .map(|er| rel_diff(rows[i].value, er[i].value) / 3.0)
    };
    let en = en_checks(&setup, &train, &fig)?;
    let lost = fig.contact_lost;
    let min_load = fig.min_load;
    let f1 = setup.bridge.omega(1) / (2.0 * std::f64::consts::PI);
    let f_n = setup.bridge.omega(setup.bridge.n_modes) / (2.0 * std::f64::consts::PI);
    let f_load = speed / (2.0 * setup.bridge.l);
    let f_axle_groups = speed / (2.0 * setup.params.a_c);
    let alpha = speed / setup.bridge.critical_speed();

    let mut o = String::new();
    if a.json {
        let figures: serde_json::Map<String, serde_json::Value> = rows
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let reference = ref_rows.as_ref().map(|rr| rr[i].value);
                (
                    r.key.to_string(),
                    json!({
                        "value": r.value,
                        "unit": r.unit,
                        "reference": reference,
                        "rel_error": reference.map(|v| signed_rel(r.value, v)),
                        "estimated_rel_error": est(i),
                    }),
                )
            })
            .collect();
        let carbody_json: serde_json::Map<String, serde_json::Value> =
            ["acc_centre", "acc_bogie1", "acc_bogie2"]
                .iter()
                .zip(&fig.carbody)
                .map(|(n, (p, r))| (n.to_string(), json!({"peak": p, "rms": r})))
                .collect();
        let worst_json = worst_figure(&rows, ref_rows.as_deref())
            .map(|(k, e)| json!({"figure": k, "rel_error": e}));
        let en_json = json!({
            "en1991_modes": en.n_en,
            "en1991_max_frequency_hz": en.f_max,
            "peak_deck_acceleration_en": fig.deck_acc_en,
            "deck_acceleration_limit_ballasted": DECK_ACC_LIMIT_BALLASTED,
            "deck_acceleration_limit_direct_fastened": DECK_ACC_LIMIT_DIRECT_FASTENED,
            "static_midspan_deflection_m": en.delta_stat,
            "dynamic_amplification": fig.z_down / en.delta_stat,
            "max_end_rotation_rad": fig.theta,
            "comfort_peak_carbody_acceleration": en.b_v,
            "comfort_level": format!("{:?}", Comfort::of(en.b_v)),
        });
        let cc = &fig.coach;
        let worst_coach = json!({
            "acc_centre_peak": cc.carbody[0].0, "acc_centre_rms": cc.carbody[0].1,
            "acc_bogie1_peak": cc.carbody[1].0, "acc_bogie1_rms": cc.carbody[1].1,
            "acc_bogie2_peak": cc.carbody[2].0, "acc_bogie2_rms": cc.carbody[2].1,
            "min_wheel_load": cc.min_load, "max_wheel_load": cc.max_load,
        });
        let mut v = json!({
            "en1990": en_json,
            "interface": a.interface,
            "rtol": me.then_some(a.rtol),
            "atol": if me { a.atol } else { None },
            "wall_time_s": wall,
            "me_stats": me_stats.as_ref().map(|st| json!({
                "states": st.states,
                "event_indicators": st.event_indicators,
                "accepted_steps": st.accepted_steps,
                "rejected_steps": st.rejected_steps,
                "rhs_evaluations": st.rhs_evaluations,
                "events": st.event_times.len(),
            })),
            "speed_kmh": a.speed_kmh,
            "step": a.step,
            "scheme": (!me).then(|| scheme.name()),
            "order": (!me).then_some(&a.order),
            "extrapolation": (!me).then(|| extrapolation.name()),
            "fmpy_compatible": a.fmpy_compatible,
            "t_end": t_end,
            "steps": res.time.len() - 1,
            "figures": figures,
            "peak_midspan_deflection_m": fig.z_down,
            "peak_deck_acceleration": fig.deck_acc,
            "peak_deck_acceleration_en": fig.deck_acc_en,
            "carbody": carbody_json,
            "min_wheel_load_n": min_load,
            "max_wheel_load_n": fig.max_load,
            "contact_lost": lost,
            "bridge_f1_hz": f1,
            "bridge_modes": setup.bridge.n_modes,
            "bridge_f_n_hz": f_n,
            "loading_frequency_hz": f_load,
            "axle_group_frequency_hz": f_axle_groups,
            "speed_parameter_alpha": alpha,
            "warnings": res.warnings.len(),
            "reference": errors.as_ref().map(|e| json!({
                "z_midspan_rel_error": e.z_midspan,
                "acc_centre_rel_error": e.acc_centre,
                "acc_midspan_rel_error": e.acc_midspan,
                "acc_midspan_en_rel_error": e.acc_midspan_en,
                "wheel_load_rel_error": e.wheel_load,
                "peak_deck_acceleration_rel_error": e.peak_deck_acceleration,
                "min_wheel_load_rel_error": e.min_wheel_load,
                "worst_figure": worst_json,
            })),
        });
        v["coaches"] = json!(coaches);
        v["coach_length_m"] = json!((coaches > 1).then_some(a.coach_length));
        v["worst_coach"] = worst_coach;
        outln!(
            o,
            "{}",
            serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?
        );
    } else {
        outln!(
            o,
            "{title}\n{} + {}: {} {} to t = {:.4} s{}",
            vehicle_path.display(),
            bridge_path.display(),
            res.time.len() - 1,
            if me { "output points" } else { "steps" },
            t_end,
            if a.fmpy_compatible {
                " (fmpy-compatible start)"
            } else {
                ""
            }
        );
        if let Some(st) = &me_stats {
            outln!(
                o,
                "DOP853: {} states, {} accepted / {} rejected steps, {} right-hand sides, {} \
                 events; {:.3} s",
                st.states,
                st.accepted_steps,
                st.rejected_steps,
                st.rhs_evaluations,
                st.event_times.len(),
                wall
            );
        }
        let mut head = format!("{:<52} {:>10}", "", if me { "ME" } else { "co-sim" });
        if est_rows.is_some() {
            head += &format!(" {:>10}", "est. error");
        }
        if ref_rows.is_some() {
            head += &format!(" {:>10} {:>10}", "reference", "error");
        }
        if est_rows.is_some() || ref_rows.is_some() {
            outln!(o, "{head}");
        }
        for (i, r) in rows.iter().enumerate() {
            let mut line = format!("{:<52} {:>10}", r.label(&en), r.show(r.value));
            if let Some(e) = est(i) {
                line += &format!(" {:>10}", format!("{:.3} %", 100.0 * e));
            }
            if let Some(rr) = &ref_rows {
                line += &format!(
                    " {:>10} {:>10}",
                    r.show(rr[i].value),
                    format!("{:+.3} %", 100.0 * signed_rel(r.value, rr[i].value))
                );
            }
            outln!(o, "{line}");
        }
        outln!(
            o,
            "{:<52} {:>10}",
            "contact lost",
            if lost { "yes" } else { "no" }
        );
        if coaches > 1 {
            outln!(o, "{}", worst_coach_line(&fig.coach, coaches));
        }
        let worst_est = (0..rows.len())
            .filter_map(|i| est(i).map(|e| (rows[i].key, e)))
            .max_by(|x, y| x.1.total_cmp(&y.1));
        for (what, worst) in [
            (
                "estimated error (step doubling, |F(h) − F(2h)|/3)",
                worst_est,
            ),
            (
                "error against the monolithic reference",
                worst_figure(&rows, ref_rows.as_deref()),
            ),
        ] {
            if let Some((k, e)) = worst {
                outln!(
                    o,
                    "largest {what}: {:.3} % ({k}){}",
                    100.0 * e,
                    if e > 0.01 {
                        " — above 1 %: reduce --step"
                    } else {
                        ""
                    }
                );
            }
        }
        outln!(o, "{:<52} {:>10}", "bridge f_1 [Hz]", format!("{f1:.3}"));
        outln!(
            o,
            "{:<52} {:>10}",
            "loading frequency V/(2L) [Hz]",
            format!("{f_load:.3}")
        );
        outln!(
            o,
            "{:<52} {:>10}",
            "bogie passage frequency V/(2a_c) [Hz]",
            format!("{f_axle_groups:.3}")
        );
        outln!(
            o,
            "{:<52} {:>10}",
            "speed parameter α = V/v_cr",
            format!("{alpha:.4}")
        );
        en.print(
            &mut o,
            &fig,
            if me {
                "Model-Exchange"
            } else {
                "co-simulation"
            },
        );
        if let Some(e) = &errors {
            outln!(
                o,
                "time series against the monolithic reference (max error / monolithic peak):"
            );
            for (name, v) in [
                ("  z_midspan", e.z_midspan),
                ("  acc_centre", e.acc_centre),
                ("  acc_midspan (all modes)", e.acc_midspan),
                ("  acc_midspan_en (EN 1991-2 modes)", e.acc_midspan_en),
                ("  wheel_load (worst of 4N)", e.wheel_load),
            ] {
                let name = if coaches == 1 {
                    name.replace("4N", "4")
                } else {
                    name.replace("4N", &(4 * coaches).to_string())
                };
                outln!(o, "{:<52} {:>10}", name, format!("{v:.3e}"));
            }
        }
        if !res.warnings.is_empty() {
            let first = &res.warnings[0];
            let edition = if first.component == "vehicle" {
                vehicle.fmi_major()
            } else {
                bridge.fmi_major()
            };
            outln!(
                o,
                "{} steps returned fmi{edition}Warning (first at t = {} s, {})",
                res.warnings.len(),
                first.time,
                first.component
            );
        }
    }
    emit(&o)
}

/// The figures the passage summary prints, from the co-simulation's record or the reference.
#[derive(Debug, Clone)]
struct Figures {
    /// Peak midspan deflection, m (downward, ≥ 0).
    z_down: f64,
    /// Largest end rotation |θ| at either support, rad.
    theta: f64,
    /// Peak |acc_midspan| (all modes), m/s².
    deck_acc: f64,
    /// Peak |acc_midspan_en| (EN 1991-2 modes), m/s².
    deck_acc_en: f64,
    /// (peak |a|, rms a) at the carbody centre, above bogie 1, above bogie 2, m/s².
    carbody: [(f64, f64); 3],
    /// Smallest and largest wheel load of the four wheelsets (of every coach), N.
    min_load: f64,
    max_load: f64,
    contact_lost: bool,
    /// The coach (1-based) whose figure it is: (peak, rms) of each carbody point, the
    /// smallest and the largest wheel load (all 1 for one coach).
    coach: Coaches,
}

/// "worst coach (of N): …" — which coach each carbody and wheel-load figure is from.
fn worst_coach_line(c: &Coaches, n: usize) -> String {
    let mut parts = Vec::new();
    for (i, name) in ["acc_centre", "acc_bogie1", "acc_bogie2"]
        .iter()
        .enumerate()
    {
        parts.push(format!(
            "{name} peak {} / rms {}",
            c.carbody[i].0, c.carbody[i].1
        ));
    }
    parts.push(format!("min wheel load {}", c.min_load));
    parts.push(format!("max wheel load {}", c.max_load));
    format!(
        "carbody and wheel-load figures are the worst coach's (1 = leading, of {n}): {}",
        parts.join(", ")
    )
}

/// Which coach (1-based) each worst-coach figure comes from.
#[derive(Debug, Clone, Copy, Default)]
struct Coaches {
    carbody: [(usize, usize); 3],
    min_load: usize,
    max_load: usize,
}

/// Folds coach `c`'s value into the worst (largest) so far, remembering the coach.
fn worst(acc: &mut (f64, usize), v: f64, c: usize) {
    if v > acc.0 || acc.1 == 0 {
        *acc = (v, c);
    }
}

/// The figures of a co-simulation record of `coaches` coaches over its samples up to `t_end`
/// (s): the carbody and wheel-load figures are the worst coach's.
fn figures_of_cosim<'a>(r: &'a CosimResult, t_end: f64, coaches: usize) -> Result<Figures, String> {
    let n = r
        .time
        .iter()
        .take_while(|&&t| t <= t_end * (1.0 + 1e-12) + 1e-12)
        .count();
    let col = |r: &'a CosimResult, name: &str| col(r, name).map(|c| &c[..n]);
    let mut carbody = [((0.0, 0), (0.0, 0)); 3];
    let (mut min_load, mut max_load, mut lost) =
        ((f64::INFINITY, 0), (f64::NEG_INFINITY, 0), false);
    for c in 1..=coaches {
        let veh = vehicle_name(c, coaches);
        for (w, name) in carbody
            .iter_mut()
            .zip(["acc_centre", "acc_bogie1", "acc_bogie2"])
        {
            let y = col(r, &format!("{veh}.{name}"))?;
            worst(&mut w.0, peak_abs(y), c);
            worst(&mut w.1, rms(y), c);
        }
        for j in 1..=4 {
            let w = col(r, &format!("{veh}.wheel_load[{j}]"))?;
            let lo = min_of(w.iter().copied());
            if lo < min_load.0 {
                min_load = (lo, c);
            }
            let hi = w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if hi > max_load.0 {
                max_load = (hi, c);
            }
            lost |= col(r, &format!("{veh}.contact_lost[{j}]"))?
                .iter()
                .any(|&b| b != 0.0);
        }
    }
    Ok(Figures {
        z_down: -min_of(col(r, "bridge.z_midspan")?.iter().copied()),
        theta: peak_abs(col(r, "bridge.theta_left")?).max(peak_abs(col(r, "bridge.theta_right")?)),
        deck_acc: peak_abs(col(r, "bridge.acc_midspan")?),
        deck_acc_en: peak_abs(col(r, "bridge.acc_midspan_en")?),
        carbody: carbody.map(|(p, r)| (p.0, r.0)),
        min_load: min_load.0,
        max_load: max_load.0,
        contact_lost: lost,
        coach: Coaches {
            carbody: carbody.map(|(p, r)| (p.1, r.1)),
            min_load: min_load.1,
            max_load: max_load.1,
        },
    })
}

/// One printed figure: its JSON key, label, value in SI units, display scale and decimals.
struct Row {
    key: &'static str,
    label: &'static str,
    unit: &'static str,
    value: f64,
    scale: f64,
    decimals: usize,
}

impl Row {
    fn show(&self, v: f64) -> String {
        format!("{:.*}", self.decimals, v * self.scale)
    }

    /// The label, with the EN 1991-2 mode range filled in for the deck accelerations.
    fn label(&self, en: &EnChecks) -> String {
        match self.key {
            "peak_deck_acceleration_en" => format!(
                "peak deck acc. EN 1991-2, modes 1–{} ≤ {:.0} Hz [m/s²]",
                en.n_en, en.f_max
            ),
            "peak_deck_acceleration" => format!(
                "peak deck acc. all {} modes ≤ {:.0} Hz [m/s²]",
                en.n_modes, en.f_n
            ),
            _ => self.label.to_string(),
        }
    }
}

fn summary_rows(f: &Figures) -> Vec<Row> {
    let row = |key, label, unit, value, scale, decimals| Row {
        key,
        label,
        unit,
        value,
        scale,
        decimals,
    };
    let mut v = vec![
        row(
            "peak_midspan_deflection",
            "peak midspan deflection [mm]",
            "m",
            f.z_down,
            1e3,
            4,
        ),
        row(
            "max_end_rotation",
            "max end rotation |θ| [mrad]",
            "rad",
            f.theta,
            1e3,
            4,
        ),
        row(
            "peak_deck_acceleration_en",
            "",
            "m/s2",
            f.deck_acc_en,
            1.0,
            4,
        ),
        row("peak_deck_acceleration", "", "m/s2", f.deck_acc, 1.0, 4),
    ];
    for (i, (key_p, key_r, lp, lr)) in [
        (
            "acc_centre_peak",
            "acc_centre_rms",
            "acc_centre peak [m/s²]",
            "acc_centre rms [m/s²]",
        ),
        (
            "acc_bogie1_peak",
            "acc_bogie1_rms",
            "acc_bogie1 peak [m/s²]",
            "acc_bogie1 rms [m/s²]",
        ),
        (
            "acc_bogie2_peak",
            "acc_bogie2_rms",
            "acc_bogie2 peak [m/s²]",
            "acc_bogie2 rms [m/s²]",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        v.push(row(key_p, lp, "m/s2", f.carbody[i].0, 1.0, 4));
        v.push(row(key_r, lr, "m/s2", f.carbody[i].1, 1.0, 4));
    }
    v.push(row(
        "min_wheel_load",
        "min wheel load [kN]",
        "N",
        f.min_load,
        1e-3,
        2,
    ));
    v.push(row(
        "max_wheel_load",
        "max wheel load [kN]",
        "N",
        f.max_load,
        1e-3,
        2,
    ));
    v
}

/// (a − b)/|b| (a − b if b = 0).
fn signed_rel(a: f64, b: f64) -> f64 {
    if b != 0.0 {
        (a - b) / b.abs()
    } else {
        a - b
    }
}

/// The figure with the largest relative error against the reference, and that error.
fn worst_figure(rows: &[Row], reference: Option<&[Row]>) -> Option<(&'static str, f64)> {
    let rr = reference?;
    rows.iter()
        .zip(rr)
        .map(|(a, b)| (a.key, rel_diff(a.value, b.value)))
        .max_by(|x, y| x.1.total_cmp(&y.1))
}

/// The EN 1990 A2 / EN 1991-2 figures of a passage.
struct EnChecks {
    /// N_EN modes counted, of n_modes; f_max = max(30 Hz, 1.5 f₁, f₃); f_N, Hz.
    n_en: usize,
    n_modes: usize,
    f_max: f64,
    f_n: f64,
    /// δ_stat — static envelope of the midspan deflection under the static wheel loads, m.
    delta_stat: f64,
    /// b_v — peak carbody vertical acceleration (worst of the three points), m/s².
    b_v: f64,
    /// The coach b_v is from (1-based), and the number of coaches.
    b_v_coach: (usize, usize),
    span: f64,
}

fn en_checks(s: &Setup, train: &Train, f: &Figures) -> Result<EnChecks, String> {
    let bridge = Bridge::new(&s.bridge).map_err(|e| e.to_string())?;
    let model = railvib::model::Model::build(&s.params, railvib::model::TrackModel::External)
        .map_err(|e| e.to_string())?;
    let q0 = model.static_wheel_loads(railvib::model::G);
    let pos = s.params.wheelset_positions();
    let loads: Vec<(f64, f64)> = (0..train.coaches)
        .flat_map(|c| (0..4).map(move |j| (q0[j], c as f64 * train.coach_length + pos[0] - pos[j])))
        .collect();
    Ok(EnChecks {
        n_en: bridge.en1991_modes(),
        n_modes: bridge.n_modes(),
        f_max: s.bridge.en1991_max_frequency_hz(),
        f_n: bridge.frequencies_hz()[bridge.n_modes() - 1],
        delta_stat: static_midspan_envelope(&loads, s.bridge.l, s.bridge.ei),
        b_v: f.carbody.iter().fold(0.0f64, |m, c| m.max(c.0)),
        b_v_coach: (
            (0..3)
                .max_by(|&i, &k| f.carbody[i].0.total_cmp(&f.carbody[k].0))
                .map_or(1, |i| f.coach.carbody[i].0),
            train.coaches,
        ),
        span: s.bridge.l,
    })
}

impl EnChecks {
    fn print(&self, o: &mut String, f: &Figures, source: &str) {
        let ok = |v: f64, lim: f64| if v <= lim { "ok" } else { "EXCEEDED" };
        outln!(o, "EN 1990 A2 / EN 1991-2 ({source} figures):");
        outln!(
            o,
            "  deck acceleration (EN-filtered) {:.3} m/s² vs {DECK_ACC_LIMIT_BALLASTED} \
             (ballasted): {}; vs {DECK_ACC_LIMIT_DIRECT_FASTENED} (direct fastening): {}",
            f.deck_acc_en,
            ok(f.deck_acc_en, DECK_ACC_LIMIT_BALLASTED),
            ok(f.deck_acc_en, DECK_ACC_LIMIT_DIRECT_FASTENED)
        );
        outln!(
            o,
            "  dynamic amplification δ_dyn/δ_stat {:.4} (δ_stat = {:.4} mm, static envelope of \
             the static wheel loads)",
            f.z_down / self.delta_stat,
            self.delta_stat * 1e3
        );
        outln!(
            o,
            "  deflection δ_dyn = L/{:.0}; end rotation {:.3e} rad",
            self.span / f.z_down,
            f.theta
        );
        let coach = if self.b_v_coach.1 > 1 {
            format!(" (coach {} of {})", self.b_v_coach.0, self.b_v_coach.1)
        } else {
            String::new()
        };
        outln!(
            o,
            "  passenger comfort: peak carbody acceleration {:.3} m/s²{coach}: {}",
            self.b_v,
            Comfort::of(self.b_v)
        );
    }
}

/// The sweep halves a speed's step until the step-doubling estimate of every figure is below
/// this (relative; the estimate has been 0.6–0.7 of the true error at 200 km/h, so that the
/// figures stay within 1 %).
const SWEEP_TARGET: f64 = 5e-3;

/// Parses FROM:TO:STEP (km/h) into the list of speeds FROM, FROM + STEP, … ≤ TO.
fn parse_sweep(spec: &str) -> Result<Vec<f64>, String> {
    let parts: Vec<&str> = spec.split(':').collect();
    let bad = |why: &str| {
        format!("--sweep {spec}: {why} (expected FROM:TO:STEP in km/h, e.g. 100:350:5)")
    };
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
    let (from, to, step) = (v[0], v[1], v[2]);
    if !(from.is_finite() && to.is_finite() && step.is_finite())
        || from <= 0.0
        || to < from
        || step <= 0.0
    {
        return Err(bad("need 0 < FROM <= TO and STEP > 0"));
    }
    let n = ((to - from) / step + 1e-9).floor() as usize + 1;
    if n > 10_000 {
        return Err(bad(&format!("{n} speeds: at most 10000")));
    }
    Ok((0..n).map(|i| from + i as f64 * step).collect())
}

/// One speed of a sweep: its figures, the step-doubling estimate of the worst figure, and
/// (with --reference) the worst error against the monolithic reference.
struct SweepRow {
    speed_kmh: f64,
    /// The communication step chosen, s.
    step: f64,
    fig: Figures,
    estimate: (&'static str, f64),
    reference: Option<(&'static str, f64)>,
}

fn sweep(
    a: &Args,
    spec: &str,
    base: &Setup,
    train: &Train,
    vehicle: &Fmu,
    bridge: &Fmu,
) -> Result<(), String> {
    use rayon::prelude::*;
    let speeds = parse_sweep(spec)?;
    let h = base.options.step_size;
    let one = |kmh: f64| -> Result<SweepRow, String> {
        let speed = kmh / 3.6;
        if train.coaches > 1 {
            let (fig, _) = run_train(base, train, speed)?;
            return Ok(SweepRow {
                speed_kmh: kmh,
                step: h,
                fig,
                estimate: ("", 0.0),
                reference: None,
            });
        }
        let t_end = default_t_end(&base.params, &base.bridge, speed, base.x_start);
        let at = |step: f64| {
            let stop = (t_end / step - 1e-9).ceil().max(1.0) * step;
            Setup {
                speed,
                t_end: stop,
                options: CosimOptions {
                    stop_time: stop,
                    step_size: step,
                    ..base.options.clone()
                },
                ..base.clone()
            }
        };
        // Step doubling, halving h (at most 3 times) until the estimate of every figure is
        // below SWEEP_TARGET; the coarse run of one try is the fine run of the last.
        let mut step = h;
        let mut coarse_fig =
            figures_of_cosim(&run_cosim(vehicle, bridge, &at(2.0 * h))?, t_end, 1)?;
        let (fine, res, fig, estimate) = loop {
            let fine = at(step);
            let res = run_cosim(vehicle, bridge, &fine)?;
            let fig = figures_of_cosim(&res, t_end, 1)?;
            let estimate = summary_rows(&fig)
                .iter()
                .zip(summary_rows(&coarse_fig))
                .map(|(r, c)| (r.key, rel_diff(r.value, c.value) / 3.0))
                .max_by(|x, y| x.1.total_cmp(&y.1))
                .unwrap_or(("", 0.0));
            if estimate.1 <= SWEEP_TARGET || step < h / 7.0 {
                break (fine, res, fig, estimate);
            }
            coarse_fig = fig;
            step /= 2.0;
        };
        let rows = summary_rows(&fig);
        let reference = if a.reference {
            let p = run_reference(&fine, substeps(a.reference_substeps, step))?;
            let rr = summary_rows(&figures_of_train(&p, res.time.len()));
            worst_figure(&rows, Some(&rr))
        } else {
            None
        };
        Ok(SweepRow {
            speed_kmh: kmh,
            step,
            fig,
            estimate,
            reference,
        })
    };
    let started = std::time::Instant::now();
    let rows: Vec<SweepRow> = speeds
        .par_iter()
        .map(|&v| one(v))
        .collect::<Result<_, _>>()?;
    let wall = started.elapsed().as_secs_f64();
    let en = en_checks(base, train, &rows[0].fig)?;
    let f1 = base.bridge.omega(1) / (2.0 * std::f64::consts::PI);
    let (lo, hi) = (speeds[0] / 3.6, speeds[speeds.len() - 1] / 3.6);
    let in_range =
        |v: &Vec<f64>| -> Vec<f64> { v.iter().copied().filter(|&x| x >= lo && x <= hi).collect() };
    // One coach: its axle groups (the bogies) repeat every 2a_c; a train: every coach length.
    let d = if train.coaches > 1 {
        train.coach_length
    } else {
        2.0 * base.params.a_c
    };
    let resonance = in_range(&railvib::bridge::en1990::resonance_speeds(f1, d, 20));
    let cancellation = in_range(&railvib::bridge::en1990::cancellation_speeds(
        f1,
        base.bridge.l,
        20,
    ));

    let header = [
        "speed_kmh",
        "peak_midspan_deflection_m",
        "dynamic_amplification",
        "max_end_rotation_rad",
        "peak_deck_acceleration_en",
        "peak_deck_acceleration",
        "peak_carbody_acceleration",
        "acc_centre_rms",
        "min_wheel_load_n",
        "max_wheel_load_n",
        "estimated_rel_error",
        "reference_rel_error",
        "step_s",
    ];
    let values = |r: &SweepRow| -> Vec<f64> {
        vec![
            r.speed_kmh,
            r.fig.z_down,
            r.fig.z_down / en.delta_stat,
            r.fig.theta,
            r.fig.deck_acc_en,
            r.fig.deck_acc,
            r.fig.carbody.iter().fold(0.0f64, |m, c| m.max(c.0)),
            r.fig.carbody[0].1,
            r.fig.min_load,
            r.fig.max_load,
            r.estimate.1,
            r.reference.map_or(f64::NAN, |x| x.1),
            r.step,
        ]
    };
    if let Some(path) = &a.csv {
        let text = fmi_harness::csv::format(&header, rows.iter().map(|r| values(r).into_iter()));
        if let Some(dir) = path.parent() {
            if !dir.as_os_str().is_empty() {
                std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            }
        }
        std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    if let Some(path) = &a.plot {
        sweep_plot(&rows, &resonance, &cancellation, &en, train, path)?;
    }
    let kmh = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{:.1}", x * 3.6))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut o = String::new();
    if a.json {
        let list: Vec<serde_json::Value> = rows
            .iter()
            .map(|r| {
                let v = values(r);
                serde_json::Value::Object(
                    header
                        .iter()
                        .zip(v)
                        .map(|(k, x)| {
                            (
                                k.to_string(),
                                json!(if x.is_nan() { None } else { Some(x) }),
                            )
                        })
                        .collect(),
                )
            })
            .collect();
        let v = json!({
            "step": h,
            "wall_time_s": wall,
            "bridge_f1_hz": f1,
            "en1991_modes": en.n_en,
            "static_midspan_deflection_m": en.delta_stat,
            "resonance_speeds_kmh": resonance.iter().map(|x| x * 3.6).collect::<Vec<_>>(),
            "cancellation_speeds_kmh": cancellation.iter().map(|x| x * 3.6).collect::<Vec<_>>(),
            "rows": list,
        });
        outln!(
            o,
            "{}",
            serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?
        );
        return emit(&o);
    }
    if train.coaches > 1 {
        outln!(
            o,
            "Speed sweep {spec} km/h: {} passages, {} threads, {wall:.2} s",
            rows.len(),
            rayon::current_num_threads()
        );
    } else {
        outln!(
            o,
            "Speed sweep {spec} km/h: {} passages, {}/{}, h = {} ms halved per speed until the \
             step-doubling estimate of every figure is below {} %, {} threads, {wall:.2} s",
            rows.len(),
            base.options.scheme.name(),
            base.options.extrapolation.name(),
            h * 1e3,
            100.0 * SWEEP_TARGET,
            rayon::current_num_threads()
        );
    }
    if train.coaches > 1 {
        outln!(
            o,
            "{} coaches of d = {} m, monolithic model (RK4 at ≤ 20 µs, sampled every {} ms; no \
             co-simulation, no error estimate)",
            train.coaches,
            train.coach_length,
            h * 1e3
        );
    }
    outln!(
        o,
        "resonance speeds f₁·d/i, d = {d} m [km/h]: {}",
        kmh(&resonance)
    );
    outln!(
        o,
        "cancellation speeds 2f₁L/(2i+1) [km/h]: {}",
        kmh(&cancellation)
    );
    outln!(
        o,
        "{:>7} {:>7} {:>9} {:>7} {:>9} {:>9} {:>9} {:>9} {:>8} {:>8} {:>9}{}",
        "km/h",
        "h [ms]",
        "δ [mm]",
        "φ",
        "θ [mrad]",
        "a_EN",
        "a_all",
        "b_v",
        "Qmin kN",
        "Qmax kN",
        "est.err",
        if a.reference { "   ref.err" } else { "" }
    );
    for r in &rows {
        let v = values(r);
        outln!(
            o,
            "{:>7.1} {:>7.4} {:>9.4} {:>7.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>8.2} {:>8.2} {:>9}{}",
            v[0],
            r.step * 1e3,
            v[1] * 1e3,
            v[2],
            v[3] * 1e3,
            v[4],
            v[5],
            v[6],
            v[8] / 1e3,
            v[9] / 1e3,
            if train.coaches > 1 {
                "–".to_string()
            } else {
                format!("{:.3}%", 100.0 * v[10])
            },
            r.reference
                .map(|x| format!(" {:>8.3}%", 100.0 * x.1))
                .unwrap_or_default()
        );
    }
    let worst = rows
        .iter()
        .max_by(|x, y| x.estimate.1.total_cmp(&y.estimate.1))
        .map(|r| (r.speed_kmh, r.estimate));
    if let Some((v, (k, e))) = worst.filter(|_| train.coaches == 1) {
        outln!(
            o,
            "largest estimated error (step doubling): {:.3} % ({k} at {v} km/h){}",
            100.0 * e,
            if e > 0.01 {
                " — above 1 %: reduce --step"
            } else {
                ""
            }
        );
    }
    if rows.iter().any(|r| r.fig.contact_lost) {
        outln!(
            o,
            "contact lost (a wheel load below 0) at {} km/h: the linear contact carries tension \
             there and the figures at those speeds are not physical",
            rows.iter()
                .filter(|r| r.fig.contact_lost)
                .map(|r| format!("{}", r.speed_kmh))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let peak = rows
        .iter()
        .max_by(|x, y| x.fig.deck_acc_en.total_cmp(&y.fig.deck_acc_en))
        .map(|r| (r.speed_kmh, r.fig.deck_acc_en));
    if let Some((v, acc)) = peak {
        outln!(
            o,
            "peak EN deck acceleration {acc:.3} m/s² at {v} km/h: {} the {DECK_ACC_LIMIT_BALLASTED} m/s² limit (ballasted), {} the {DECK_ACC_LIMIT_DIRECT_FASTENED} m/s² limit (direct fastening)",
            if acc <= DECK_ACC_LIMIT_BALLASTED { "within" } else { "ABOVE" },
            if acc <= DECK_ACC_LIMIT_DIRECT_FASTENED { "within" } else { "ABOVE" },
        );
    }
    emit(&o)
}

fn sweep_plot(
    rows: &[SweepRow],
    resonance: &[f64],
    cancellation: &[f64],
    en: &EnChecks,
    train: &Train,
    path: &Path,
) -> Result<(), String> {
    let v: Vec<f64> = rows.iter().map(|r| r.speed_kmh).collect();
    let res_label = if train.coaches > 1 {
        "resonance f₁·d/i"
    } else {
        "resonance f₁·2a_c/i"
    };
    let axis = "speed V [km/h]";
    // Vertical dashed markers at the resonance (colour 1) and cancellation (colour 4) speeds.
    let marks = |mut p: Panel, top: f64| {
        for (i, x) in resonance.iter().enumerate() {
            let name = if i == 0 { res_label } else { "" };
            p = p.with(
                Series::new(name, vec![x * 3.6; 2], vec![0.0, top])
                    .color(1)
                    .dashed(),
            );
        }
        for (i, x) in cancellation.iter().enumerate() {
            let name = if i == 0 {
                "cancellation 2f₁L/(2i+1)"
            } else {
                ""
            };
            p = p.with(
                Series::new(name, vec![x * 3.6; 2], vec![0.0, top])
                    .color(4)
                    .dashed(),
            );
        }
        p
    };
    let top = |y: &[f64]| 1.1 * y.iter().fold(0.0f64, |m, x| m.max(*x));
    let a_en: Vec<f64> = rows.iter().map(|r| r.fig.deck_acc_en).collect();
    let a_all: Vec<f64> = rows.iter().map(|r| r.fig.deck_acc).collect();
    let acc = marks(
        Panel::new(
            format!(
                "Peak deck acceleration at midspan (EN 1991-2: modes 1–{})",
                en.n_en
            ),
            Axis::linear(axis),
            Axis::linear("acceleration [m/s²]"),
        )
        .legend(LegendPos::UpperLeft)
        .with(Series::new("EN 1991-2 modes", v.clone(), a_en.clone()).color(0))
        .with(Series::new("all modes", v.clone(), a_all.clone()).color(2)),
        top(&a_all),
    );
    let z: Vec<f64> = rows.iter().map(|r| r.fig.z_down * 1e3).collect();
    let defl = marks(
        Panel::new(
            "Peak midspan deflection",
            Axis::linear(axis),
            Axis::linear("deflection [mm]"),
        )
        .legend(LegendPos::UpperLeft)
        .with(Series::new("dynamic", v.clone(), z.clone()).color(0))
        .with(
            Series::new(
                "static envelope",
                vec![v[0], v[v.len() - 1]],
                vec![en.delta_stat * 1e3; 2],
            )
            .color(3)
            .dashed(),
        ),
        top(&z),
    );
    let b: Vec<f64> = rows
        .iter()
        .map(|r| r.fig.carbody.iter().fold(0.0f64, |m, c| m.max(c.0)))
        .collect();
    let car = marks(
        Panel::new(
            "Peak carbody vertical acceleration (worst of centre, bogie 1, bogie 2, every coach)",
            Axis::linear(axis),
            Axis::linear("acceleration [m/s²]"),
        )
        .legend(LegendPos::UpperLeft)
        .with(Series::new("b_v", v.clone(), b.clone()).color(0)),
        top(&b),
    );
    let title = if train.coaches > 1 {
        format!(
            "Speed sweep, {} coaches of {} m (monolithic model)",
            train.coaches, train.coach_length
        )
    } else {
        "Speed sweep, one coach (co-simulation)".to_string()
    };
    Figure::new(title, 1)
        .with(acc)
        .with(defl)
        .with(car)
        .write_svg(path)
}

/// The monolithic passage of `train` at `speed` (m/s), sampled every `--step`, and its figures.
fn run_train(base: &Setup, train: &Train, speed: f64) -> Result<(Figures, TrainPassage), String> {
    let h = base.options.step_size;
    let t_end = default_t_end(&base.params, &base.bridge, speed, base.x_start)
        + (train.coaches - 1) as f64 * train.coach_length / speed;
    let spec = PassageSpec {
        speed,
        x_start: base.x_start,
        t_end: (t_end / h - 1e-9).ceil() * h,
        dt_out: h,
        substeps: substeps(None, h),
    };
    let t =
        monolithic_train(&base.params, train, &base.bridge, &spec).map_err(|e| e.to_string())?;
    Ok((figures_of_train(&t, usize::MAX), t))
}

/// The summary's figures of a train passage (the monolithic model, or the reference) over
/// its first `n` samples: carbody and wheel-load figures are the worst of every coach.
fn figures_of_train(t: &TrainPassage, n: usize) -> Figures {
    let n = n.min(t.time.len());
    let nc = t.carbody.first().map_or(0, |c| c.len());
    let mut carbody = [((0.0, 0), (0.0, 0)); 3];
    for (point, w) in carbody.iter_mut().enumerate() {
        for coach in 0..nc {
            let y: Vec<f64> = t.carbody[..n].iter().map(|a| a[coach][point]).collect();
            worst(&mut w.0, peak_abs(&y), coach + 1);
            worst(&mut w.1, rms(&y), coach + 1);
        }
    }
    let (mut min_load, mut max_load) = ((f64::INFINITY, 0), (f64::NEG_INFINITY, 0));
    for row in &t.wheel_load[..n] {
        for (l, &f) in row.iter().enumerate() {
            if f < min_load.0 {
                min_load = (f, l / 4 + 1);
            }
            if f > max_load.0 {
                max_load = (f, l / 4 + 1);
            }
        }
    }
    Figures {
        z_down: -min_of(t.z_midspan[..n].iter().copied()),
        theta: t.theta[..n]
            .iter()
            .fold(0.0f64, |m, x| m.max(x[0].abs()).max(x[1].abs())),
        deck_acc: peak_abs(&t.acc_midspan[..n]),
        deck_acc_en: peak_abs(&t.acc_midspan_en[..n]),
        carbody: carbody.map(|(p, r)| (p.0, r.0)),
        min_load: min_load.0,
        max_load: max_load.0,
        contact_lost: min_load.0 < 0.0,
        coach: Coaches {
            carbody: carbody.map(|(p, r)| (p.1, r.1)),
            min_load: min_load.1,
            max_load: max_load.1,
        },
    }
}

/// `railvib cosim --coaches N` (N > 1): the train's passage by the monolithic model.
fn train_summary(a: &Args, s: &Setup, train: &Train) -> Result<(), String> {
    let started = std::time::Instant::now();
    let (fig, t) = run_train(s, train, s.speed)?;
    let wall = started.elapsed().as_secs_f64();
    let en = en_checks(s, train, &fig)?;
    let f1 = s.bridge.omega(1) / (2.0 * std::f64::consts::PI);
    let rows = summary_rows(&fig);
    let resonance = railvib::bridge::en1990::resonance_speeds(f1, train.coach_length, 4);
    let mut o = String::new();
    if a.json {
        let figures: serde_json::Map<String, serde_json::Value> = rows
            .iter()
            .map(|r| (r.key.to_string(), json!({"value": r.value, "unit": r.unit})))
            .collect();
        let v = json!({
            "model": "monolithic",
            "coaches": train.coaches,
            "coach_length_m": train.coach_length,
            "speed_kmh": a.speed_kmh,
            "step": s.options.step_size,
            "t_end": t.time.last().copied().unwrap_or(0.0),
            "wall_time_s": wall,
            "figures": figures,
            "bridge_f1_hz": f1,
            "resonance_speeds_kmh": resonance.iter().map(|v| v * 3.6).collect::<Vec<_>>(),
            "static_midspan_deflection_m": en.delta_stat,
            "dynamic_amplification": fig.z_down / en.delta_stat,
            "en1991_modes": en.n_en,
        });
        outln!(
            o,
            "{}",
            serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?
        );
        return emit(&o);
    }
    outln!(
        o,
        "Train of {} coaches (d = {} m) over the span, {} km/h: monolithic model (RK4 at ≤ 20 µs, \
         sampled every {} ms; --monolithic), {:.2} s",
        train.coaches,
        train.coach_length,
        a.speed_kmh,
        s.options.step_size * 1e3,
        wall
    );
    for r in &rows {
        outln!(o, "{:<52} {:>10}", r.label(&en), r.show(r.value));
    }
    outln!(
        o,
        "{:<52} {:>10}",
        "contact lost",
        if fig.contact_lost { "yes" } else { "no" }
    );
    if train.coaches > 1 {
        outln!(o, "{}", worst_coach_line(&fig.coach, train.coaches));
    }
    outln!(
        o,
        "resonance speeds f₁·d/i [km/h]: {}",
        resonance
            .iter()
            .map(|v| format!("{:.1}", v * 3.6))
            .collect::<Vec<_>>()
            .join(", ")
    );
    en.print(&mut o, &fig, "monolithic");
    emit(&o)
}
