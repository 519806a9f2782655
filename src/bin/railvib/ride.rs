//! `railvib ride`: random response and ride comfort at one speed on one track spectrum.

use crate::common::{emit, outln, parse_band, report_json, write_file, ModelArgs};
use crate::plot::{Axis, Figure, LegendPos, Panel, Series};
use railvib::model::CarbodyPoint;
use railvib::ride::response::{IntegrationOptions, RandomResponse, STANDARD_POINTS};
use railvib::ride::spectrum::SPECTRUM_NAMES;
use railvib::ride::timedomain::{simulate, TimeDomainOptions};
use railvib::ride::TrackSpectrum;
use serde_json::{json, Map, Value};
use std::path::{Path, PathBuf};

/// Arguments of `railvib ride`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    model: ModelArgs,
    /// Running speed, km/h.
    #[arg(long, default_value_t = 200.0)]
    speed_kmh: f64,
    /// Track irregularity spectrum (see `--help` for the names).
    #[arg(long, default_value = "ore-b176-low", long_help = spectrum_help())]
    spectrum: String,
    /// Integration band, Hz (RMS and comfort indices are integrals over it).
    #[arg(long, value_name = "LO,HI", default_value = "0.1,100")]
    band_hz: String,
    /// Relative tolerance of the adaptive integration on every mean square.
    #[arg(long, default_value_t = 1e-6)]
    rel_tol: f64,
    /// Also evaluate the carbody point at this x (m from the rear end); repeatable.
    #[arg(long = "point", value_name = "X")]
    points: Vec<f64>,
    /// Write the acceleration PSD (and the track PSD) on a log grid to this CSV file.
    #[arg(long, value_name = "FILE")]
    psd_csv: Option<PathBuf>,
    /// Plot the acceleration PSD and FRF to this SVG file.
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
    /// Number of frequencies of the CSV and the plot.
    #[arg(long, default_value_t = 1500)]
    grid_points: usize,
    /// Also simulate the ride in the time domain and compare its RMS (takes a few seconds).
    #[arg(long)]
    time_domain: bool,
}

fn spectrum_help() -> String {
    format!(
        "Track irregularity spectrum: {}.\nore-b176-low/-high are ORE B176's vertical levels; \
         seed001-good/-poor the coefficients seed 001 uses (ORE's lateral ones); fra-1…6 the FRA \
         classes (6 = best); seed004-class4…6 the thesis's table.",
        SPECTRUM_NAMES.join(", ")
    )
}

pub fn run(a: Args) -> Result<(), String> {
    let model = a.model.model()?;
    if !(a.speed_kmh.is_finite() && a.speed_kmh > 0.0) {
        return Err(format!("--speed-kmh must be positive, got {}", a.speed_kmh));
    }
    let spectrum = TrackSpectrum::by_name(&a.spectrum).map_err(|e| e.to_string())?;
    let band = parse_band(&a.band_hz)?;
    let v = a.speed_kmh / 3.6;
    let mut points: Vec<CarbodyPoint> = STANDARD_POINTS.to_vec();
    for &x in &a.points {
        if !(x.is_finite() && x >= 0.0 && x <= model.params.l_c) {
            return Err(format!(
                "--point {x}: x must lie on the carbody, 0 ≤ x ≤ l_c = {} m",
                model.params.l_c
            ));
        }
        points.push(CarbodyPoint::At(x));
    }
    let resp = RandomResponse::new(&model, &spectrum, v, &points).map_err(|e| e.to_string())?;
    let opts = IntegrationOptions {
        band,
        rel_tol: a.rel_tol,
        ..IntegrationOptions::default()
    };
    let report = resp.evaluate(&opts).map_err(|e| e.to_string())?;
    let grid = band.log_grid(a.grid_points.max(2));
    if let Some(path) = &a.psd_csv {
        write_psd_csv(path, &resp, &grid)?;
    }
    if let Some(path) = &a.plot {
        plot(path, &a, &resp, &grid, &model)?;
    }
    let td = if a.time_domain {
        let o = TimeDomainOptions::lines_for(band, 0.03, 0.002, 1);
        let sim = simulate(&model, &spectrum, v, &points, &o).map_err(|e| e.to_string())?;
        Some((sim.rms(), o.duration_s, sim.lines))
    } else {
        None
    };
    let mut o = String::new();
    if a.model.json {
        let mut j = report_json(&report);
        j["speed_kmh"] = json!(a.speed_kmh);
        j["spectrum"] = json!(a.spectrum);
        j["track"] = json!(model.track.name());
        j["band_hz"] = json!([band.lo_hz, band.hi_hz]);
        if let Some((rms, dur, lines)) = &td {
            let m: Map<String, Value> = report
                .points
                .iter()
                .zip(rms)
                .map(|(p, r)| (p.point.name.clone(), json!(r)))
                .collect();
            j["time_domain"] = json!({"rms": m, "duration_s": dur, "lines": lines, "dt_s": 0.002});
        }
        outln!(
            o,
            "{}",
            serde_json::to_string_pretty(&j).map_err(|e| e.to_string())?
        );
        return emit(&o);
    }
    outln!(
        o,
        "{} — ride at {} km/h on {}, band {}–{} Hz",
        a.model.describe(&model),
        a.speed_kmh,
        a.spectrum,
        band.lo_hz,
        band.hi_hz
    );
    outln!(
        o,
        "{:<8} {:>7} {:>11} {:>6}  {:<38} {:>7}  {:<18} {:>11}  {}",
        "point",
        "x [m]",
        "RMS [m/s²]",
        "Wz",
        "Sperling class",
        "N_MV,z",
        "EN 12299 class",
        "Wk [m/s²]",
        "ISO 2631-1 reaction"
    );
    for r in &report.points {
        outln!(
            o,
            "{:<8} {:>7.2} {:>11.4} {:>6.3}  {:<38} {:>7.3}  {:<18} {:>11.4}  {}",
            r.point.name,
            r.point.x_m,
            r.rms,
            r.wz.value,
            r.wz.label,
            r.nmv_z.value,
            r.nmv_z.label,
            r.a_wk,
            r.wk_label
        );
    }
    if let Some((rms, dur, lines)) = &td {
        outln!(
            o,
            "time domain ({lines} cosines, {dur:.0} s, step 2 ms): {}",
            report
                .points
                .iter()
                .zip(rms)
                .map(|(p, r)| format!(
                    "{} {:.4} m/s² ({:+.2} %)",
                    p.point.name,
                    r,
                    100.0 * (r / p.rms - 1.0)
                ))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    outln!(
        o,
        "Wz = 4.42·a_B,rms^0.3 (Sperling B weighting); N_MV,z = 6·a_Wb,rms (a_ZP95 taken as the long-run \
         RMS; χ² estimate of the P95: {}); integration: {} panels, {} evaluations, error ≤ {:.1e}{}",
        report
            .points
            .iter()
            .map(|r| format!("{} {:.3}", r.point.name, r.nmv_z_p95))
            .collect::<Vec<_>>()
            .join(", "),
        report.stats.panels,
        report.stats.evaluations,
        report.stats.max_rel_error,
        if report.stats.converged {
            ""
        } else {
            " (NOT converged: raise the tolerance)"
        }
    );
    emit(&o)
}

fn write_psd_csv(path: &Path, resp: &RandomResponse, grid: &[f64]) -> Result<(), String> {
    let psd = resp.psd_grid(grid);
    let mut s = String::from("# one-sided PSDs: track m^2/Hz, carbody acceleration (m/s^2)^2/Hz\n");
    s.push_str("frequency_hz,track_psd");
    for p in resp.points() {
        s.push(',');
        s.push_str(&p.name);
    }
    s.push('\n');
    for (i, f) in grid.iter().enumerate() {
        s.push_str(&format!("{f:.6e},{:.6e}", resp.track_psd(*f)));
        for col in &psd {
            s.push_str(&format!(",{:.6e}", col[i]));
        }
        s.push('\n');
    }
    write_file(path, &s)
}

fn plot(
    path: &Path,
    a: &Args,
    resp: &RandomResponse,
    grid: &[f64],
    model: &railvib::model::Model,
) -> Result<(), String> {
    let psd = resp.psd_grid(grid);
    let frf: Vec<Vec<f64>> = {
        let mut out = vec![Vec::new(); resp.points().len()];
        for &f in grid {
            for (p, h) in resp.frf(f).iter().enumerate() {
                out[p].push(h.norm());
            }
        }
        out
    };
    let f_axis = || Axis::log("frequency f [Hz]");
    let mut p1 = Panel::new(
        "carbody acceleration PSD",
        f_axis(),
        Axis::log("PSD [(m/s²)²/Hz]").decades(6.0),
    )
    .legend(LegendPos::UpperRight);
    let mut p2 = Panel::new(
        "acceleration per unit irregularity",
        f_axis(),
        Axis::log("|H_a| [(m/s²)/m]").decades(5.0),
    )
    .legend(LegendPos::UpperLeft);
    for (i, p) in resp.points().iter().enumerate() {
        p1 = p1.with(Series::new(p.name.clone(), grid.to_vec(), psd[i].clone()));
        p2 = p2.with(Series::new(p.name.clone(), grid.to_vec(), frf[i].clone()));
    }
    Figure::new(
        format!(
            "{} vehicle, {} track, {} km/h, {}",
            model_name(a),
            model.track.name(),
            a.speed_kmh,
            a.spectrum
        ),
        2,
    )
    .with(p1)
    .with(p2)
    .write_svg(path)
}

fn model_name(a: &Args) -> String {
    a.model
        .params_file
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| a.model.preset.clone())
}
