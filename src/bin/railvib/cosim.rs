//! `railvib cosim`: the vehicle FMU (external track) coupled with the bridge FMU through the
//! project's co-simulation master (`fmi_harness::cosim`), or with `--interface me` through its
//! Model-Exchange master (`fmi_harness::me`: both FMUs as one ODE system, DOP853 at `--rtol`).
//! A train (`--coaches N`) is N vehicle instances `vehicle1` … `vehicleN` on one bridge with
//! `n_loads = 4N` (`railvib::bridge::system`). The FMUs are driven by [`crate::coupled`];
//! the checks, titles, figures, estimates, EN checks, sweeps, summaries and plot data are
//! [`railvib::passage`]'s. This module parses, calls them and prints.

use crate::common::{bridge_parameters, emit, emit_json, locate_fmu, open_fmu};
use crate::common::{write_file, write_passage_csv};
use crate::common::{ModelArgs, BARE_DECK};
use crate::coupled::{signals, Setup};
use crate::monolithic::{train_summary, Outputs};
use crate::plot::{draw, passage_plot};
use fmi_harness::cosim::{CosimOptions, Extrapolation, Scheme};
use fmi_harness::Fmu;
use railvib::bridge::coupled::Train;
use railvib::bridge::system::{recorded_outputs, vehicle_name};
use railvib::passage::report::{SweepSummary, TrackPreset};
use railvib::passage::run::RunOptions;
use railvib::passage::run::{warnings_line, Computation, Master, PassageOutcome, PassageRun};
use railvib::passage::sweep::{parse_speeds, SWEEP_COLUMNS};
use railvib::passage::SweepRow;
use std::path::PathBuf;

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
    /// Communication step, s. The default keeps every figure within 0.5 % of the converged
    /// passage at 200 and 300 km/h with the default scheme; at 1 ms the deck acceleration is
    /// off by +139 % (docs/bridge.md). Held inputs need a much smaller step (docs/coupling.md).
    #[arg(long, default_value_t = 1e-4)]
    pub step: f64,
    /// Do not run the passage again at 2h for the step-doubling error estimate |F(h) − F(2h)|/3
    /// of each figure ("est. error"; co-simulation only).
    #[arg(long)]
    pub no_error_estimate: bool,
    /// Coupling scheme: jacobi or gauss-seidel (in the order of --order).
    #[arg(long, default_value = "gauss-seidel", value_parser = parse_scheme)]
    pub scheme: Scheme,
    /// Which FMU steps first in gauss-seidel: vehicle-first or bridge-first. With linear
    /// extrapolation the bridge first is several times more accurate (the vehicle's stiff
    /// contact then interpolates the bridge's outputs); with held inputs the order does not
    /// matter.
    #[arg(long, default_value = "bridge-first", value_parser = ["vehicle-first", "bridge-first"])]
    pub order: String,
    /// Input extrapolation: none (held inputs) or linear (slopes via fmi2SetRealInputDerivatives).
    #[arg(long, default_value = "linear", value_parser = parse_extrapolation)]
    pub extrapolation: Extrapolation,
    /// With linear extrapolation, slopes of a source not yet stepped from its exact output
    /// derivatives instead of the backward difference of its last two outputs (worse bridge
    /// first, better vehicle first: docs/coupling.md).
    #[arg(long)]
    pub output_derivatives: bool,
    /// Position of the leading wheelset at t = 0, m from the left support (negative: before
    /// the span).
    #[arg(long, default_value_t = -1.0, allow_negative_numbers = true)]
    pub x_start: f64,
    /// End time, s (default: the last wheelset leaves the span, plus 1 s), rounded up to a
    /// whole number of steps.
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
    /// Write the time series (CSV; with --sweep one row per speed).
    #[arg(long, value_name = "CSV")]
    pub csv: Option<PathBuf>,
    /// Plot deflection and carbody accelerations (SVG; with --sweep against speed).
    #[arg(long, value_name = "SVG")]
    pub plot: Option<PathBuf>,
    /// Abscissa of the plot: time, or position of the leading wheelset.
    #[arg(long, default_value = "time", value_parser = ["time", "position"])]
    pub plot_over: String,
    /// Also run the monolithic reference at the communication points and print the errors.
    #[arg(long)]
    pub reference: bool,
    /// Steps of the reference per communication step (RK4, on a track Newmark; default: a
    /// step of at most 20 µs, on a track 10 µs).
    #[arg(long)]
    pub reference_substeps: Option<usize>,
    /// Reproduce fmpy 0.3.32's simulate_ssp (connections start at 0, accumulated time). Use
    /// with --scheme jacobi --extrapolation none.
    #[arg(long)]
    pub fmpy_compatible: bool,
    /// Interface: cs (co-simulation) or me (Model Exchange: one ODE system integrated by
    /// DOP853; --step is the output interval).
    #[arg(long, default_value = "cs", value_parser = ["cs", "me"])]
    pub interface: String,
    /// Model Exchange: relative tolerance of DOP853.
    #[arg(long, default_value_t = 1e-8)]
    pub rtol: f64,
    /// Model Exchange: absolute tolerance of every state (default: rtol × the state's nominal).
    #[arg(long)]
    pub atol: Option<f64>,
    /// A speed sweep FROM:TO:STEP in km/h (e.g. 100:350:5): one co-simulated passage per
    /// speed (all cores), its step halved until the step-doubling estimate is met; marks the
    /// resonance and cancellation speeds.
    #[arg(long, value_name = "FROM:TO:STEP", allow_negative_numbers = true)]
    pub sweep: Option<String>,
    /// A train of N identical coaches: co-simulated up to 16 (the carbody and wheel-load
    /// figures are the worst coach's), with --monolithic up to 64. --sweep with N > 1 runs
    /// the monolithic model.
    #[arg(long, default_value_t = 1)]
    pub coaches: usize,
    /// The monolithic model only (vehicles and span as one linear system, RK4 at ≤ 20 µs,
    /// sampled every --step).
    #[arg(long)]
    pub monolithic: bool,
    /// The track between the wheels and the deck, laid over the approaches and the span —
    /// none (the rail is the deck), uic60 (UIC60 on Zhai's supports) or ttb2d (TTB-2D's
    /// track). Co-simulated, RailBridge carries the wheelsets on it (track_layer = 2, internal
    /// steps of at most 10 µs) and the coaches run on the rigid track, coupled at the primary
    /// suspension (--reference: Newmark at ≤ 10 µs); with --monolithic, Newmark at ≤ 20 µs.
    #[arg(long, default_value = "none")]
    pub track: String,
    /// Coach length d, m: distance between corresponding wheelsets of neighbouring coaches.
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
    Extrapolation::from_name(s)
        .ok_or_else(|| format!("'{s}': expected none, linear, highest-order or all-orders"))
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
    let (scheme, extrapolation) = (a.scheme, a.extrapolation);
    let me = a.interface == "me";
    let opts = RunOptions {
        speed_kmh: a.speed_kmh,
        step: a.step,
        x_start: a.x_start,
        t_end: a.t_end,
        coaches: a.coaches,
        coach_length: a.coach_length,
        monolithic: a.monolithic,
        sweep: a.sweep.is_some(),
        model_exchange: me,
        rtol: a.rtol,
        fmpy_compatible: a.fmpy_compatible,
        jacobi_held: scheme == Scheme::Jacobi && extrapolation == Extrapolation::None,
        output_derivatives: a.output_derivatives,
        reference: a.reference,
        track: a.track != "none",
    };
    let t_end = opts
        .end_time(&params, &bridge_p)
        .map_err(|e| e.to_string())?;
    let (speed, train) = (a.speed_kmh / 3.6, opts.train());
    let options = CosimOptions {
        start_time: 0.0,
        stop_time: t_end,
        step_size: a.step,
        scheme,
        extrapolation,
        zero_initial_connectors: a.fmpy_compatible,
        accumulate_time: a.fmpy_compatible,
        outputs: recorded_outputs(train.coaches),
        logging_on: a.log,
        echo_log: a.log,
        output_derivatives: a.output_derivatives,
        ..CosimOptions::default()
    };
    let bridge_first = a.order == "bridge-first";
    let (x_start, bridge) = (a.x_start, bridge_p);
    let track = TrackPreset::from_name(&a.track).map_err(|e| e.to_string())?;
    let setup = Setup {
        train,
        params,
        bridge,
        speed,
        x_start,
        options,
        bridge_first,
        track,
    };
    let vehicle_path = locate_fmu(&a.vehicle_fmu, "RailVehicle.fmu")?;
    let bridge_path = locate_fmu(&a.bridge_fmu, "RailBridge.fmu")?;
    let (vehicle, bridge) = (open_fmu(&vehicle_path)?, open_fmu(&bridge_path)?);
    let (coaches, train) = (setup.train.coaches, setup.train.clone());
    let computation = opts.computation(&setup.params).map_err(|e| e.to_string())?;
    match computation {
        Computation::Sweep => return sweep(&a, &setup, &train, &vehicle, &bridge),
        Computation::Monolithic => {
            let out = Outputs {
                csv: a.csv.as_deref(),
                plot: a.plot.as_deref(),
                over_position: plot_over(&a),
                json: a.json,
                track: &a.track,
                speed_kmh: a.speed_kmh,
            };
            return train_summary(&out, &setup, &train);
        }
        _ => {}
    }
    let run = || {
        let started = std::time::Instant::now();
        let r = if me {
            setup
                .me(&vehicle, &bridge, (a.rtol, a.atol))
                .map(|(r, st)| (r, Some(st)))
        } else {
            setup.cosim(&vehicle, &bridge).map(|r| (r, None))
        };
        r.map(|r| (r, started.elapsed().as_secs_f64()))
    };
    // Step doubling: the same passage at 2h, to at least the same end time.
    let coarse = || {
        (!(me || a.fmpy_compatible || a.no_error_estimate))
            .then(|| setup.figures(&vehicle, &bridge, speed, 2.0 * a.step, t_end))
            .transpose()
    };
    let reference = || {
        a.reference
            .then(|| setup.reference(a.reference_substeps))
            .transpose()
    };
    // Three independent runs, on as many cores as there are (on a track each takes tens of
    // seconds).
    let (main_run, (coarse, reference)) = rayon::join(run, || rayon::join(coarse, reference));
    let ((res, stats), wall) = main_run?;
    let (coarse, reference) = (coarse?.map(|f| f.0), reference?);
    let sig = signals(&res, coaches)?;
    let (p, b) = (&setup.params, &setup.bridge);
    let outcome = PassageOutcome::new(p, b, &train, &sig, t_end, coarse, reference.as_ref())
        .map_err(|e| e.to_string())?;
    if let Some(path) = &a.csv {
        write_passage_csv(path, &sig)?;
    }
    let master = match stats {
        Some(stats) => Master::ModelExchange {
            rtol: a.rtol,
            atol: a.atol,
            stats,
        },
        None => Master::CoSimulation {
            scheme: scheme.name(),
            gauss_seidel: scheme == Scheme::GaussSeidel,
            order: &a.order,
            extrapolation: extrapolation.name(),
            // An FMI 3.0 FMU without `der(…)` inputs holds its inputs whatever the option.
            held_fmi3: [&vehicle, &bridge].iter().any(|f| {
                f.fmi_major() == 3
                    && !f
                        .model_description()
                        .co_simulation()
                        .is_ok_and(|cs| cs.can_interpolate_inputs)
            }) && extrapolation == Extrapolation::Linear,
            fmpy_compatible: a.fmpy_compatible,
        },
    };
    let (steps, warnings) = (res.time.len() - 1, res.warnings.len());
    let (speed_kmh, step, coach_length) = (a.speed_kmh, a.step, a.coach_length);
    let run = PassageRun {
        speed_kmh,
        step,
        t_end,
        steps,
        warnings,
        wall,
        coaches,
        coach_length,
        master,
        track: setup.track.as_ref().map(|t| t.name),
    };
    let x1 = format!("{}.x_wheelset[1]", vehicle_name(1, coaches));
    let positions = || res.column(&x1).map(<[f64]>::to_vec);
    let (title, time) = (run.title(), &res.time);
    let over = plot_over(&a);
    passage_plot(
        a.plot.as_deref(),
        over,
        &title,
        "co-simulation",
        time,
        positions,
        &sig,
        reference.as_ref(),
    )?;
    let report = run.report(&outcome, p, b);
    if a.json {
        let mut v = report.json();
        run.add_json(&mut v);
        return emit_json(&v);
    }
    let (vp, bp) = (vehicle_path.display(), bridge_path.display());
    let mut o = run.header(&vp.to_string(), &bp.to_string()) + &report.table();
    if setup.track.is_none() {
        o += BARE_DECK;
    }
    if let Some(first) = res.warnings.first() {
        let fmu = if first.component == "vehicle" {
            &vehicle
        } else {
            &bridge
        };
        o += &warnings_line(warnings, first.time, &first.component, fmu.fmi_major());
    }
    emit(&o)
}

/// `--sweep FROM:TO:STEP`: one passage per speed on all cores, co-simulated with the step
/// halved until its estimate meets its target (one coach), or monolithic (a train).
fn sweep(a: &Args, base: &Setup, train: &Train, vehicle: &Fmu, bridge: &Fmu) -> Result<(), String> {
    use rayon::prelude::*;
    let spec = a.sweep.as_deref().unwrap_or_default();
    let speeds = parse_speeds(spec).map_err(|e| e.to_string())?;
    let (h, (p, b)) = (base.options.step_size, (&base.params, &base.bridge));
    let one = |kmh: f64| -> Result<SweepRow, String> {
        if train.coaches > 1 {
            return SweepRow::monolithic(p, b, train, kmh, base.x_start, h)
                .map_err(|e| e.to_string());
        }
        let (speed, sub) = (kmh / 3.6, a.reference_substeps);
        let t_end = railvib::passage::default_end_time(p, b, speed, base.x_start);
        let at = |step| base.figures(vehicle, bridge, speed, step, t_end);
        let reference = |step| base.with_step(speed, step, t_end).reference(sub);
        SweepRow::converged(kmh, h, at, a.reference.then_some(reference))
    };
    let started = std::time::Instant::now();
    let rows: Vec<SweepRow> = speeds
        .par_iter()
        .map(|&v| one(v))
        .collect::<Result<_, _>>()?;
    let wall = started.elapsed().as_secs_f64();
    let summary = SweepSummary::new(rows, p, b, train, a.reference).map_err(|e| e.to_string())?;
    if let Some(path) = &a.csv {
        write_file(
            path,
            &fmi_harness::csv::format(&SWEEP_COLUMNS, summary.report().values()),
        )?;
    }
    if let Some(path) = &a.plot {
        draw(&summary.chart(), path)?;
    }
    if a.json {
        return emit_json(&summary.json(h, wall));
    }
    let (o, threads) = (&base.options, rayon::current_num_threads());
    let names = (o.scheme.name(), o.extrapolation.name());
    let head = summary.header(spec, names, h, threads, wall);
    emit(&(head + &summary.report().table()))
}

/// Whether `--plot-over position` was asked for.
fn plot_over(a: &Args) -> bool {
    a.plot_over == "position"
}
