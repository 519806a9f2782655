//! `railvib study NAME`: parameter studies written as CSV + SVG (default folder docs/studies).

use crate::common::{emit, outln, parse_band, parse_list, write_file};
use crate::plot::{Axis, Figure, LegendPos, Panel, Series};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use railvib::linear::{modes, SecondOrder};
use railvib::model::TrackModel;
use railvib::params::{preset, EquipmentMount, Params};
use railvib::ride::response::{FrequencyBand, IntegrationOptions};
use railvib::ride::studies::{
    self, build_model, equipment_damping_ratio, falling_intervals, minimum, peaks,
    secondary_damping_ratio, set_equipment_damping_ratio, SpeedRow, StudySettings, POINT_NAMES,
};
use railvib::ride::TrackSpectrum;
use serde_json::{json, Value};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// The studies.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum StudyName {
    /// RMS and Wz vs speed 10–250 km/h, rigid and elastic track, seed001 vehicle (001 Fig. 8).
    Speed,
    /// Wz vs secondary damping ratio at several speeds, thesis vehicle (004 ch. 6).
    Damping,
    /// Rigid vs elastic track: PSD at 200 km/h (001 Fig. 6), RMS increase vs speed (Fig. 9).
    Track,
    /// FRF at 350 km/h vs equipment mass and mount damping, seed003 vehicle (003 Figs 7–8).
    Equipment,
    /// FRF at the speeds of --speed-kmh.
    Frf,
    /// Acceleration PSD (and ride numbers) at the speeds of --speed-kmh.
    Psd,
    /// 002 §4 validation: rms acceleration spectra at 6 km/h (seed002, 22 DOF, ORE B176 low
    /// and high) vs the measured peaks, centre and above bogie 1.
    Validation002,
    /// Every study above.
    All,
}

/// Arguments of `railvib study`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Which study.
    #[arg(value_enum)]
    name: StudyName,
    /// Output folder for the CSV and SVG files.
    #[arg(long, default_value = "docs/studies")]
    out: PathBuf,
    /// Print a JSON summary (files, findings, numbers) instead of text.
    #[arg(long)]
    json: bool,
    /// Track irregularity spectrum (names as for `railvib ride`); validation002 always uses
    /// ore-b176-low and ore-b176-high.
    #[arg(long, default_value = "ore-b176-low")]
    spectrum: String,
    /// Speeds, km/h: frf, psd (default 80,200), damping (50,120,200), track PSD (200),
    /// equipment (350), validation002 (6).
    #[arg(long, value_name = "V1,V2,...")]
    speed_kmh: Option<String>,
    /// Speed step of the speed and track sweeps, km/h.
    #[arg(long, default_value_t = 2.5)]
    step_kmh: f64,
    /// Parameter set (default: seed001; damping: thesis; equipment: seed003; validation002:
    /// seed002).
    #[arg(long)]
    preset: Option<String>,
    /// Track model of the damping, equipment, frf and psd studies (default rigid; validation002:
    /// extended-elastic).
    #[arg(long)]
    track: Option<String>,
    /// Override a parameter, NAME=VALUE (repeatable).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    params: Vec<String>,
    /// Integration band, Hz.
    #[arg(long, value_name = "LO,HI", default_value = "0.1,100")]
    band_hz: String,
}

/// What a study produced.
struct Outcome {
    name: &'static str,
    files: Vec<PathBuf>,
    findings: Vec<String>,
    numbers: Value,
}

struct Ctx<'a> {
    a: &'a Args,
    settings: StudySettings,
    band: FrequencyBand,
}

impl Ctx<'_> {
    fn params(&self, default_preset: &str) -> Result<Params, String> {
        let p = preset(self.a.preset.as_deref().unwrap_or(default_preset))
            .map_err(|e| e.to_string())?;
        p.with_overrides(&self.a.params).map_err(|e| e.to_string())
    }

    fn track(&self) -> Result<TrackModel, String> {
        TrackModel::from_name(self.a.track.as_deref().unwrap_or("rigid")).map_err(|e| e.to_string())
    }

    fn speeds(&self, default: &[f64]) -> Result<Vec<f64>, String> {
        let v = match &self.a.speed_kmh {
            Some(s) => parse_list(s)?,
            None => default.to_vec(),
        };
        if v.is_empty() || v.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
            return Err("--speed-kmh needs positive speeds".into());
        }
        Ok(v)
    }

    fn sweep_speeds(&self) -> Result<Vec<f64>, String> {
        let step = self.a.step_kmh;
        if !(step.is_finite() && step > 0.0) {
            return Err(format!("--step-kmh must be positive, got {step}"));
        }
        let n = ((250.0 - 10.0) / step).round() as usize;
        Ok((0..=n).map(|i| 10.0 + i as f64 * step).collect())
    }

    fn path(&self, file: &str) -> PathBuf {
        self.a.out.join(file)
    }
}

pub fn run(a: Args) -> Result<(), String> {
    let spectrum = TrackSpectrum::by_name(&a.spectrum).map_err(|e| e.to_string())?;
    let band = parse_band(&a.band_hz)?;
    let ctx = Ctx {
        a: &a,
        settings: StudySettings {
            spectrum,
            integration: IntegrationOptions::with_band(band),
        },
        band,
    };
    let names: Vec<StudyName> = match a.name {
        StudyName::All => vec![
            StudyName::Speed,
            StudyName::Damping,
            StudyName::Track,
            StudyName::Equipment,
            StudyName::Frf,
            StudyName::Psd,
            StudyName::Validation002,
        ],
        n => vec![n],
    };
    let mut outcomes = Vec::new();
    for n in names {
        outcomes.push(match n {
            StudyName::Speed => speed(&ctx)?,
            StudyName::Damping => damping(&ctx)?,
            StudyName::Track => track(&ctx)?,
            StudyName::Equipment => equipment(&ctx)?,
            StudyName::Frf => frf_or_psd(&ctx, false)?,
            StudyName::Psd => frf_or_psd(&ctx, true)?,
            StudyName::Validation002 => validation002(&ctx)?,
            StudyName::All => unreachable!(),
        });
    }
    let mut o = String::new();
    if a.json {
        let v: Vec<Value> = outcomes
            .iter()
            .map(|x| {
                json!({
                    "study": x.name,
                    "files": x.files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>(),
                    "findings": x.findings,
                    "numbers": x.numbers,
                })
            })
            .collect();
        let v = if v.len() == 1 {
            v.into_iter().next().unwrap()
        } else {
            Value::Array(v)
        };
        outln!(
            o,
            "{}",
            serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?
        );
        return emit(&o);
    }
    for x in &outcomes {
        outln!(o, "study {} ({}):", x.name, a.spectrum);
        for f in &x.findings {
            outln!(o, "  - {f}");
        }
        for f in &x.files {
            outln!(o, "  wrote {}", f.display());
        }
    }
    emit(&o)
}

/// A progress bar on stderr, hidden when stderr is not a terminal.
fn progress(len: usize, what: &str) -> ProgressBar {
    let pb = if std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(len as u64), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) =
        ProgressStyle::with_template("{prefix:>10} [{bar:36}] {pos}/{len} {elapsed_precise}")
    {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_prefix(what.to_string());
    pb
}

/// A CSV table: a header and rows of already formatted cells.
struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Csv {
    fn new(header: Vec<String>) -> Self {
        Csv {
            header,
            rows: Vec::new(),
        }
    }

    fn push_numbers(&mut self, prefix: Vec<String>, values: &[f64]) {
        let mut r = prefix;
        r.extend(values.iter().map(|v| format!("{v:.6e}")));
        self.rows.push(r);
    }

    fn write(&self, path: &Path, comment: &str) -> Result<(), String> {
        let mut s = String::new();
        for line in comment.lines() {
            s.push_str("# ");
            s.push_str(line);
            s.push('\n');
        }
        s.push_str(&self.header.join(","));
        s.push('\n');
        for r in &self.rows {
            s.push_str(&r.join(","));
            s.push('\n');
        }
        write_file(path, &s)
    }
}

fn col(rows: &[&SpeedRow], f: impl Fn(&SpeedRow) -> f64) -> Vec<f64> {
    rows.iter().map(|r| f(r)).collect()
}

fn speed(ctx: &Ctx) -> Result<Outcome, String> {
    let params = ctx.params("seed001")?;
    let speeds = ctx.sweep_speeds()?;
    let tracks = [TrackModel::Rigid, TrackModel::Elastic];
    let pb = progress(speeds.len() * tracks.len(), "speed");
    let rows = studies::speed_sweep(&params, &tracks, &speeds, &ctx.settings, &mut || pb.inc(1))
        .map_err(|e| e.to_string())?;
    pb.finish_and_clear();
    let mut csv = Csv::new(
        ["track", "speed_kmh"]
            .iter()
            .map(|s| s.to_string())
            .chain(
                ["rms", "wz", "nmv_z", "wk_rms"]
                    .iter()
                    .flat_map(|q| POINT_NAMES.iter().map(move |p| format!("{q}_{p}"))),
            )
            .collect(),
    );
    for r in &rows {
        let mut v = Vec::new();
        for q in 0..4 {
            for res in &r.results {
                v.push(match q {
                    0 => res.rms,
                    1 => res.wz.value,
                    2 => res.nmv_z.value,
                    _ => res.a_wk,
                });
            }
        }
        csv.push_numbers(
            vec![r.track.name().to_string(), format!("{}", r.speed_kmh)],
            &v,
        );
    }
    let csv_path = ctx.path("speed.csv");
    csv.write(
        &csv_path,
        &format!(
            "railvib study speed: seed001-type vehicle ({}), spectrum {}, band {}-{} Hz\n\
             rms, wk_rms in m/s^2; wz, nmv_z dimensionless",
            ctx.a.preset.as_deref().unwrap_or("seed001"),
            ctx.a.spectrum,
            ctx.band.lo_hz,
            ctx.band.hi_hz
        ),
    )?;
    let by = |t: TrackModel| -> Vec<&SpeedRow> { rows.iter().filter(|r| r.track == t).collect() };
    let (rig, ela) = (by(TrackModel::Rigid), by(TrackModel::Elastic));
    let v = col(&rig, |r| r.speed_kmh);
    let q = |rs: &[&SpeedRow], p: usize, wz: bool| -> Vec<f64> {
        col(rs, |r| {
            if wz {
                r.results[p].wz.value
            } else {
                r.results[p].rms
            }
        })
    };
    let vx = || Axis::linear("speed V [km/h]").range(0.0, 255.0);
    let mk = |title: &str, y: &str, wz: bool, pts: &[usize]| -> Panel {
        let mut p = Panel::new(title, vx(), Axis::linear(y)).legend(LegendPos::UpperLeft);
        for (c, &i) in pts.iter().enumerate() {
            p = p
                .with(
                    Series::new(
                        format!("{} rigid", POINT_NAMES[i]),
                        v.clone(),
                        q(&rig, i, wz),
                    )
                    .color(c),
                )
                .with(
                    Series::new(
                        format!("{} elastic", POINT_NAMES[i]),
                        v.clone(),
                        q(&ela, i, wz),
                    )
                    .color(c)
                    .dashed(),
                );
        }
        p
    };
    let svg = ctx.path("speed.svg");
    Figure::new(
        format!(
            "Carbody acceleration vs speed — seed001 vehicle, {}, rigid (solid) and elastic (dashed) track",
            ctx.a.spectrum
        ),
        2,
    )
    .with(mk("RMS at the carbody centre", "RMS acceleration [m/s²]", false, &[0]))
    .with(mk("RMS above the bogies", "RMS acceleration [m/s²]", false, &[1, 2]))
    .with(mk("Sperling Wz at the centre", "Wz [–]", true, &[0]))
    .with(mk("Sperling Wz above the bogies", "Wz [–]", true, &[1, 2]))
    .write_svg(&svg)?;
    let mut findings = Vec::new();
    let mut falls = serde_json::Map::new();
    for (i, name) in POINT_NAMES.iter().enumerate() {
        let f = falling_intervals(&v, &q(&rig, i, false), 0.01);
        findings.push(format!(
            "rigid track, {name}: RMS falls over {}",
            f.iter()
                .map(|x| format!(
                    "{:.1}→{:.1} km/h (−{:.1} %)",
                    x.from,
                    x.to,
                    100.0 * x.drop()
                ))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        falls.insert(
            name.to_string(),
            json!(f
                .iter()
                .map(|x| json!({"from_kmh": x.from, "to_kmh": x.to, "drop": x.drop()}))
                .collect::<Vec<_>>()),
        );
    }
    let at = |kmh: f64, p: usize| -> (f64, f64) {
        let i = v.iter().position(|x| (*x - kmh).abs() < 1e-9);
        i.map(|i| (rig[i].results[p].rms, rig[i].results[p].wz.value))
            .unwrap_or((f64::NAN, f64::NAN))
    };
    let (r200, w200) = at(200.0, 0);
    findings.push(format!(
        "at 200 km/h (rigid): centre RMS {r200:.4} m/s², Wz {w200:.2}; bogie 1 {:.4} m/s², Wz {:.2}",
        at(200.0, 1).0,
        at(200.0, 1).1
    ));
    Ok(Outcome {
        name: "speed",
        files: vec![csv_path, svg],
        findings,
        numbers: json!({"falling_intervals_rigid": falls}),
    })
}

fn damping(ctx: &Ctx) -> Result<Outcome, String> {
    let params = ctx.params("thesis")?;
    let track = ctx.track()?;
    let speeds = ctx.speeds(&[50.0, 120.0, 200.0])?;
    let xis: Vec<f64> = (2..=60).map(|i| i as f64 * 0.01).collect();
    let pb = progress(speeds.len() * xis.len(), "damping");
    let rows = studies::damping_sweep(&params, track, &speeds, &xis, &ctx.settings, &mut || {
        pb.inc(1)
    })
    .map_err(|e| e.to_string())?;
    pb.finish_and_clear();
    let mut csv = Csv::new(
        ["speed_kmh", "xi_s"]
            .iter()
            .map(|s| s.to_string())
            .chain(
                ["wz", "rms"]
                    .iter()
                    .flat_map(|q| POINT_NAMES.iter().map(move |p| format!("{q}_{p}"))),
            )
            .collect(),
    );
    for r in &rows {
        let mut v: Vec<f64> = r.results.iter().map(|x| x.wz.value).collect();
        v.extend(r.results.iter().map(|x| x.rms));
        csv.push_numbers(vec![format!("{}", r.speed_kmh), format!("{:.3}", r.xi)], &v);
    }
    let xi0 = secondary_damping_ratio(&params);
    let csv_path = ctx.path("damping.csv");
    csv.write(
        &csv_path,
        &format!(
            "railvib study damping: {} vehicle, {} track, spectrum {}\n\
             xi_s = c_zc/sqrt(2 k_zc m_c) (004 eq 11 with the vehicle totals 4c_zc, 4k_zc); preset value {xi0:.3}",
            ctx.a.preset.as_deref().unwrap_or("thesis"),
            track.name(),
            ctx.a.spectrum
        ),
    )?;
    let mut findings = Vec::new();
    let mut optima = Vec::new();
    let mut p_c = Panel::new(
        "Sperling Wz at the carbody centre",
        Axis::linear("secondary damping ratio ξ_s [–]").range(0.0, 0.62),
        Axis::linear("Wz [–]"),
    );
    let mut p_b = Panel::new(
        "Sperling Wz above bogie 1 (solid) and bogie 2 (dashed)",
        Axis::linear("secondary damping ratio ξ_s [–]").range(0.0, 0.62),
        Axis::linear("Wz [–]"),
    );
    let wz_all: Vec<f64> = rows
        .iter()
        .flat_map(|r| r.results.iter().map(|x| x.wz.value))
        .collect();
    let lo = wz_all.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = wz_all.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // headroom above the curves for the legend
    let y_range = (lo - 0.05 * (hi - lo), hi + 0.45 * (hi - lo));
    p_c.y = p_c.y.clone().range(y_range.0, y_range.1);
    p_b.y = p_b.y.clone().range(y_range.0, y_range.1);
    for (c, &v) in speeds.iter().enumerate() {
        let rs: Vec<_> = rows.iter().filter(|r| r.speed_kmh == v).collect();
        let x: Vec<f64> = rs.iter().map(|r| r.xi).collect();
        let wz = |p: usize| -> Vec<f64> { rs.iter().map(|r| r.results[p].wz.value).collect() };
        for (p, name) in POINT_NAMES.iter().enumerate() {
            let y = wz(p);
            let m = minimum(&x, &y);
            optima.push(json!({"speed_kmh": v, "point": name, "xi_opt": m.x, "wz_min": m.y, "interior": m.interior}));
            findings.push(format!(
                "{v} km/h, {name}: Wz minimum {:.3} at ξ_s = {:.3}{} (preset ξ_s = {xi0:.2}: Wz {:.3})",
                m.y,
                m.x,
                if m.interior {
                    ""
                } else {
                    " (at the range end)"
                },
                studies::interpolate(&x, &y, xi0)
            ));
        }
        p_c = p_c.with(Series::new(format!("{v} km/h"), x.clone(), wz(0)).color(c));
        p_b = p_b
            .with(Series::new(format!("{v} km/h"), x.clone(), wz(1)).color(c))
            .with(
                Series::new(String::new(), x.clone(), wz(2))
                    .color(c)
                    .dashed(),
            );
    }
    let marker = Series::new(
        format!("preset ξ_s = {xi0:.2}"),
        vec![xi0, xi0],
        vec![y_range.0, hi + 0.05 * (hi - lo)],
    )
    .color(7)
    .dashed();
    p_c = p_c.with(marker.clone());
    p_b = p_b.with(marker);
    let svg = ctx.path("damping.svg");
    Figure::new(
        format!(
            "Ride index vs secondary damping — {} vehicle, {} track, {}",
            ctx.a.preset.as_deref().unwrap_or("thesis"),
            track.name(),
            ctx.a.spectrum
        ),
        2,
    )
    .with(p_c)
    .with(p_b)
    .write_svg(&svg)?;
    Ok(Outcome {
        name: "damping",
        files: vec![csv_path, svg],
        findings,
        numbers: json!({"xi_preset": xi0, "optima": optima}),
    })
}

fn track(ctx: &Ctx) -> Result<Outcome, String> {
    let params = ctx.params("seed001")?;
    let v_psd = ctx.speeds(&[200.0])?[0];
    let speeds = ctx.sweep_speeds()?;
    let tracks = [TrackModel::Rigid, TrackModel::Elastic];
    let pb = progress(speeds.len() * 2 + 2, "track");
    let grid = ctx.band.log_grid(2000);
    let mut psd = Vec::new();
    for t in tracks {
        let m = build_model(&params, t).map_err(|e| e.to_string())?;
        psd.push(
            studies::psd_curves(&m, &ctx.settings.spectrum, v_psd, &grid)
                .map_err(|e| e.to_string())?,
        );
        pb.inc(1);
    }
    let rows = studies::speed_sweep(&params, &tracks, &speeds, &ctx.settings, &mut || pb.inc(1))
        .map_err(|e| e.to_string())?;
    pb.finish_and_clear();
    // PSD ratio at 43 Hz, exactly there
    let at = |f: f64| -> Result<Vec<f64>, String> {
        let mut r = Vec::new();
        for t in tracks {
            let m = build_model(&params, t).map_err(|e| e.to_string())?;
            r.push(
                studies::psd_curves(&m, &ctx.settings.spectrum, v_psd, &[f])
                    .map_err(|e| e.to_string())?,
            );
        }
        Ok((0..3).map(|p| r[1][p][0] / r[0][p][0]).collect())
    };
    let r43 = at(43.0)?;
    let ratio: Vec<Vec<f64>> = (0..3)
        .map(|p| {
            (0..grid.len())
                .map(|i| psd[1][p][i] / psd[0][p][i])
                .collect()
        })
        .collect();
    let mut csv = Csv::new(
        std::iter::once("frequency_hz".to_string())
            .chain(POINT_NAMES.iter().flat_map(|p| {
                [
                    format!("rigid_{p}"),
                    format!("elastic_{p}"),
                    format!("ratio_{p}"),
                ]
            }))
            .collect(),
    );
    for (i, f) in grid.iter().enumerate() {
        let mut v = Vec::new();
        for p in 0..3 {
            v.extend([psd[0][p][i], psd[1][p][i], ratio[p][i]]);
        }
        csv.push_numbers(vec![format!("{f:.6e}")], &v);
    }
    let psd_csv = ctx.path("track_psd.csv");
    csv.write(
        &psd_csv,
        &format!(
            "railvib study track: carbody acceleration PSD (one-sided, (m/s^2)^2/Hz) at {v_psd} km/h, \
             {} vehicle, spectrum {}; ratio = elastic/rigid",
            ctx.a.preset.as_deref().unwrap_or("seed001"),
            ctx.a.spectrum
        ),
    )?;
    let fx = || Axis::log("frequency f [Hz]").range(0.3, ctx.band.hi_hz);
    let py = || Axis::log("acceleration PSD [(m/s²)²/Hz]").decades(7.0);
    let mut pc = Panel::new("centre", fx(), py());
    pc = pc
        .with(Series::new("rigid track", grid.clone(), psd[0][0].clone()).color(0))
        .with(
            Series::new("elastic track", grid.clone(), psd[1][0].clone())
                .color(1)
                .dashed(),
        );
    let mut pbg = Panel::new("above the bogies", fx(), py());
    for p in 1..3 {
        pbg = pbg
            .with(
                Series::new(
                    format!("{} rigid", POINT_NAMES[p]),
                    grid.clone(),
                    psd[0][p].clone(),
                )
                .color(2 * p - 2),
            )
            .with(
                Series::new(
                    format!("{} elastic", POINT_NAMES[p]),
                    grid.clone(),
                    psd[1][p].clone(),
                )
                .color(2 * p - 1)
                .dashed(),
            );
    }
    let mut pr = Panel::new(
        "elastic / rigid PSD ratio",
        fx(),
        Axis::log("PSD ratio [–]").decades(4.0),
    )
    .legend(LegendPos::UpperLeft);
    for p in 0..3 {
        pr = pr.with(Series::new(POINT_NAMES[p], grid.clone(), ratio[p].clone()).color(p));
    }
    let psd_svg = ctx.path("track_psd.svg");
    Figure::new(
        format!(
            "Rigid vs elastic track: carbody acceleration PSD at {v_psd} km/h — seed001 vehicle, {}",
            ctx.a.spectrum
        ),
        3,
    )
    .with(pc)
    .with(pbg)
    .with(pr)
    .write_svg(&psd_svg)?;
    // RMS increase vs speed (001 Fig. 9)
    let rig: Vec<&SpeedRow> = rows
        .iter()
        .filter(|r| r.track == TrackModel::Rigid)
        .collect();
    let ela: Vec<&SpeedRow> = rows
        .iter()
        .filter(|r| r.track == TrackModel::Elastic)
        .collect();
    let v: Vec<f64> = rig.iter().map(|r| r.speed_kmh).collect();
    let inc: Vec<Vec<f64>> = (0..3)
        .map(|p| {
            rig.iter()
                .zip(&ela)
                .map(|(a, b)| 100.0 * (b.results[p].rms / a.results[p].rms - 1.0))
                .collect()
        })
        .collect();
    let mut csv = Csv::new(
        std::iter::once("speed_kmh".to_string())
            .chain(POINT_NAMES.iter().flat_map(|p| {
                [
                    format!("rms_rigid_{p}"),
                    format!("rms_elastic_{p}"),
                    format!("increase_pct_{p}"),
                ]
            }))
            .collect(),
    );
    for (i, s) in v.iter().enumerate() {
        let mut vals = Vec::new();
        for (p, inc_p) in inc.iter().enumerate() {
            vals.extend([rig[i].results[p].rms, ela[i].results[p].rms, inc_p[i]]);
        }
        csv.push_numbers(vec![format!("{s}")], &vals);
    }
    let rms_csv = ctx.path("track_rms.csv");
    csv.write(
        &rms_csv,
        "railvib study track: RMS carbody acceleration (m/s^2), rigid and elastic track, and the \
         increase (elastic/rigid - 1) in percent",
    )?;
    let mut p = Panel::new(
        "increase of the RMS acceleration, elastic vs rigid track",
        Axis::linear("speed V [km/h]").range(0.0, 255.0),
        Axis::linear("RMS increase [%]"),
    )
    .legend(LegendPos::UpperLeft);
    for i in 0..3 {
        p = p.with(Series::new(POINT_NAMES[i], v.clone(), inc[i].clone()).color(i));
    }
    let rms_svg = ctx.path("track_rms.svg");
    let mut fig = Figure::new(
        format!(
            "Elastic vs rigid track — seed001 vehicle, {}",
            ctx.a.spectrum
        ),
        1,
    )
    .with(p);
    fig.panel_size = (860, 500);
    fig.write_svg(&rms_svg)?;
    let mut findings = Vec::new();
    for p in 0..3 {
        let pk = peaks(&grid, &ratio[p], 20.0, 80.0);
        findings.push(format!(
            "{} at {v_psd} km/h: PSD elastic/rigid = {:.1} at 43 Hz (largest {:.1} at {:.1} Hz)",
            POINT_NAMES[p],
            r43[p],
            pk.first().map(|x| x.1).unwrap_or(f64::NAN),
            pk.first().map(|x| x.0).unwrap_or(f64::NAN)
        ));
    }
    let mut max_inc = Vec::new();
    for p in 0..3 {
        let (k, m) = inc[p]
            .iter()
            .enumerate()
            .fold(
                (0, f64::NEG_INFINITY),
                |b, (i, x)| if *x > b.1 { (i, *x) } else { b },
            );
        let mn = inc[p].iter().copied().fold(f64::INFINITY, f64::min);
        findings.push(format!(
            "{}: RMS increase elastic vs rigid between {mn:+.2} % and {m:+.2} % (max at {} km/h)",
            POINT_NAMES[p], v[k]
        ));
        max_inc.push(json!({"point": POINT_NAMES[p], "max_pct": m, "at_kmh": v[k], "min_pct": mn}));
    }
    Ok(Outcome {
        name: "track",
        files: vec![psd_csv, psd_svg, rms_csv, rms_svg],
        findings,
        numbers: json!({"psd_ratio_43hz": r43, "rms_increase": max_inc, "speed_kmh": v_psd}),
    })
}

fn equipment(ctx: &Ctx) -> Result<Outcome, String> {
    let mut base = ctx.params("seed003")?;
    if base.equipment == EquipmentMount::None {
        base.equipment = EquipmentMount::Elastic;
    }
    let track = ctx.track()?;
    let v = ctx.speeds(&[350.0])?[0];
    let grid: Vec<f64> = (1..=1000).map(|i| i as f64 * 0.02).collect();
    let zeta_preset = equipment_damping_ratio(&base);
    // 003 Table 1 prints 2c_ze = 50.26 kN·s/m (ζ_ze = 0.25), but its Fig. 8 spans
    // ζ_ze = 0.01–0.075 and its Fig. 2 shows two distinct bending peaks, which only a light
    // damping gives: the mass study uses ζ_ze = 0.025 (c_ze = 5.03 kN·s/m at 4000 kg, kept
    // fixed while m_e varies) unless c_ze is given with --param.
    let c_ze_given = ctx
        .a
        .params
        .iter()
        .any(|p| p.trim_start().starts_with("c_ze="));
    if !c_ze_given {
        set_equipment_damping_ratio(&mut base, 0.025);
    }
    let zeta0 = equipment_damping_ratio(&base);
    let masses = [1000.0, 2000.0, 3000.0, 4000.0];
    let zetas = [0.01, 0.025, 0.05, 0.075];
    let pb = progress(masses.len() + zetas.len(), "equipment");
    let mut cases: Vec<Case> = Vec::new();
    let mut add = |label: String, key: String, p: &Params| -> Result<(), String> {
        let model = build_model(p, track).map_err(|e| e.to_string())?;
        let curves = studies::frf_curves(&model, v, &grid);
        // the coupled bending/equipment resonances, from the damped modes
        let sys = SecondOrder::assemble(&model);
        let mut res = Vec::new();
        for m in modes::damped_modes(&model, &sys) {
            let relevant = m.label == "carbody symmetric bending" || m.label == "equipment bounce";
            if relevant && m.frequency_hz > 4.0 && m.frequency_hz < 30.0 {
                let h = studies::frf_curves(&model, v, &[m.frequency_hz]);
                res.push((m.frequency_hz, [h[0][0], h[1][0], h[2][0]]));
            }
        }
        cases.push(Case {
            label,
            key,
            curves,
            resonances: res,
        });
        pb.inc(1);
        Ok(())
    };
    for m in masses {
        let mut p = base.clone();
        p.m_e = m;
        add(format!("m_e = {m:.0} kg"), format!("me{m:.0}"), &p)?;
    }
    for z in zetas {
        let mut p = base.clone();
        set_equipment_damping_ratio(&mut p, z);
        add(format!("ζ_ze = {z}"), format!("zeta{z}"), &p)?;
    }
    pb.finish_and_clear();
    let mut files = Vec::new();
    let mut findings = Vec::new();
    let mut numbers = serde_json::Map::new();
    let mass_what = format!("equipment mass (c_ze = {:.0} N·s/m)", base.c_ze);
    for (part, range, what) in [
        ("mass", 0..4, mass_what.as_str()),
        ("damping", 4..8, "mount damping ratio ζ_ze (m_e = 4000 kg)"),
    ] {
        let sel = &cases[range];
        let mut csv = Csv::new(
            std::iter::once("frequency_hz".to_string())
                .chain(
                    sel.iter()
                        .flat_map(|c| POINT_NAMES.iter().map(move |p| format!("{p}_{}", c.key))),
                )
                .collect(),
        );
        for (i, f) in grid.iter().enumerate() {
            let vals: Vec<f64> = sel
                .iter()
                .flat_map(|c| (0..3).map(move |p| c.curves[p][i]))
                .collect();
            csv.push_numbers(vec![format!("{f:.3}")], &vals);
        }
        let csv_path = ctx.path(&format!("equipment_{part}.csv"));
        csv.write(
            &csv_path,
            &format!(
                "railvib study equipment: |carbody acceleration FRF| in (m/s^2)/m at {v} km/h, {} vehicle, \
                 {} track, varying the {what}; zeta_ze = c_ze/sqrt(2 k_ze m_e) (003 eq 30); reference zeta_ze = {zeta0:.3} (preset {zeta_preset:.3})",
                ctx.a.preset.as_deref().unwrap_or("seed003"),
                track.name()
            ),
        )?;
        let mut fig = Figure::new(
            format!("Influence of the {what} — seed003 vehicle, {v} km/h"),
            3,
        );
        for p in 0..3 {
            let mut panel = Panel::new(
                match p {
                    0 => "carbody centre",
                    1 => "above the front bogie (1)",
                    _ => "above the rear bogie (2)",
                },
                Axis::linear("frequency f [Hz]").range(0.0, 20.0),
                Axis::linear("|H_a| [(m/s²)/m]"),
            );
            for (c, case) in sel.iter().enumerate() {
                panel = panel.with(
                    Series::new(case.label.clone(), grid.clone(), case.curves[p].clone()).color(c),
                );
            }
            fig = fig.with(panel);
        }
        let svg = ctx.path(&format!("equipment_{part}.svg"));
        fig.write_svg(&svg)?;
        files.push(csv_path);
        files.push(svg);
        let mut list = Vec::new();
        for case in sel {
            findings.push(format!(
                "{part}: {}: |H_a| centre/bogie1/bogie2 at the coupled bending–equipment modes: {}",
                case.label,
                case.resonances
                    .iter()
                    .map(|(f, h)| format!("{f:.2} Hz → {:.0}/{:.0}/{:.0}", h[0], h[1], h[2]))
                    .collect::<Vec<_>>()
                    .join("; ")
            ));
            list.push(json!({"case": case.label, "resonances": case.resonances.iter().map(|(f, h)| json!({"frequency_hz": f, "centre": h[0], "bogie1": h[1], "bogie2": h[2]})).collect::<Vec<_>>()}));
        }
        numbers.insert(part.to_string(), Value::Array(list));
    }
    findings.push(format!(
        "the seed003 preset's mounts have ζ_ze = {zeta_preset:.3} (003 Table 1's 2c_ze = 50.26 kN·s/m), outside 003 Fig. 8's \
         0.01–0.075; the mass study used ζ_ze = {zeta0:.3}"
    ));
    numbers.insert("zeta_preset".into(), json!(zeta_preset));
    numbers.insert("zeta_reference".into(), json!(zeta0));
    Ok(Outcome {
        name: "equipment",
        files,
        findings,
        numbers: Value::Object(numbers),
    })
}

/// One curve set of the equipment study.
struct Case {
    label: String,
    key: String,
    curves: Vec<Vec<f64>>,
    /// (frequency, |H_a| at centre, bogie 1, bogie 2) at the coupled modes.
    resonances: Vec<(f64, [f64; 3])>,
}

fn frf_or_psd(ctx: &Ctx, psd: bool) -> Result<Outcome, String> {
    let params = ctx.params("seed001")?;
    let track = ctx.track()?;
    let speeds = ctx.speeds(&[80.0, 200.0])?;
    let model = build_model(&params, track).map_err(|e| e.to_string())?;
    let grid = ctx.band.log_grid(1500);
    let pb = progress(speeds.len(), if psd { "psd" } else { "frf" });
    let mut curves = Vec::new();
    let mut findings = Vec::new();
    let mut numbers = Vec::new();
    for &v in &speeds {
        curves.push(if psd {
            studies::psd_curves(&model, &ctx.settings.spectrum, v, &grid)
                .map_err(|e| e.to_string())?
        } else {
            studies::frf_curves(&model, v, &grid)
        });
        if psd {
            let r = railvib::ride::response::RandomResponse::new(
                &model,
                &ctx.settings.spectrum,
                v / 3.6,
                &railvib::ride::response::STANDARD_POINTS,
            )
            .and_then(|r| r.evaluate(&ctx.settings.integration))
            .map_err(|e| e.to_string())?;
            findings.push(format!(
                "{v} km/h: {}",
                r.points
                    .iter()
                    .map(|x| format!(
                        "{} RMS {:.4} m/s², Wz {:.2}, N_MV,z {:.2}",
                        x.point.name, x.rms, x.wz.value, x.nmv_z.value
                    ))
                    .collect::<Vec<_>>()
                    .join("; ")
            ));
            numbers.push(crate::common::report_json(&r));
        } else {
            let pk = peaks(&grid, &curves.last().unwrap()[0], 0.5, 20.0);
            findings.push(format!(
                "{v} km/h: centre FRF peaks {}",
                pk.iter()
                    .take(3)
                    .map(|(f, h)| format!("{f:.2} Hz ({h:.1})"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        pb.inc(1);
    }
    pb.finish_and_clear();
    let name = if psd { "psd" } else { "frf" };
    let mut csv = Csv::new(
        std::iter::once("frequency_hz".to_string())
            .chain(
                speeds
                    .iter()
                    .flat_map(|v| POINT_NAMES.iter().map(move |p| format!("{p}_{v}kmh"))),
            )
            .collect(),
    );
    for (i, f) in grid.iter().enumerate() {
        let vals: Vec<f64> = curves
            .iter()
            .flat_map(|c| (0..3).map(move |p| c[p][i]))
            .collect();
        csv.push_numbers(vec![format!("{f:.6e}")], &vals);
    }
    let csv_path = ctx.path(&format!("{name}.csv"));
    let preset_name = ctx.a.preset.as_deref().unwrap_or("seed001");
    csv.write(
        &csv_path,
        &if psd {
            format!(
                "railvib study psd: one-sided carbody acceleration PSD ((m/s^2)^2/Hz), {preset_name} vehicle, {} track, spectrum {}",
                track.name(),
                ctx.a.spectrum
            )
        } else {
            format!(
                "railvib study frf: |carbody acceleration per unit irregularity| ((m/s^2)/m), {preset_name} vehicle, {} track",
                track.name()
            )
        },
    )?;
    let mut fig = Figure::new(
        if psd {
            format!(
                "Carbody acceleration PSD — {preset_name} vehicle, {} track, {}",
                track.name(),
                ctx.a.spectrum
            )
        } else {
            format!(
                "Carbody acceleration FRF with geometric filtering — {preset_name} vehicle, {} track",
                track.name()
            )
        },
        3,
    );
    for (p, title) in ["carbody centre", "above bogie 1 (leading)", "above bogie 2"]
        .into_iter()
        .enumerate()
    {
        let y = if psd {
            Axis::log("acceleration PSD [(m/s²)²/Hz]").decades(7.0)
        } else {
            Axis::log("|H_a| [(m/s²)/m]").decades(5.0)
        };
        let mut panel = Panel::new(title, Axis::log("frequency f [Hz]"), y).legend(if psd {
            LegendPos::UpperRight
        } else {
            LegendPos::UpperLeft
        });
        for (c, v) in speeds.iter().enumerate() {
            panel = panel.with(
                Series::new(format!("{v} km/h"), grid.clone(), curves[c][p].clone()).color(c),
            );
        }
        fig = fig.with(panel);
    }
    let svg = ctx.path(&format!("{name}.svg"));
    fig.write_svg(&svg)?;
    Ok(Outcome {
        name: if psd { "psd" } else { "frf" },
        files: vec![csv_path, svg],
        findings,
        numbers: Value::Array(numbers),
    })
}

/// A closed diamond around (x, y) on a linear-x, log-y chart, followed by a NaN (line break).
fn diamond(x: f64, y: f64, dx: f64, ky: f64) -> [(f64, f64); 6] {
    [
        (x - dx, y),
        (x, y * ky),
        (x + dx, y),
        (x, y / ky),
        (x - dx, y),
        (f64::NAN, f64::NAN),
    ]
}

fn validation002(ctx: &Ctx) -> Result<Outcome, String> {
    let preset_name = ctx.a.preset.as_deref().unwrap_or("seed002");
    let params = ctx.params("seed002")?;
    let track = TrackModel::from_name(ctx.a.track.as_deref().unwrap_or("extended-elastic"))
        .map_err(|e| e.to_string())?;
    let v = ctx.speeds(&[studies::SEED002_SPEED_KMH])?[0];
    let model = build_model(&params, track).map_err(|e| e.to_string())?;
    let names = ["ore-b176-low", "ore-b176-high"];
    let spectra: Vec<(String, TrackSpectrum)> = names
        .iter()
        .map(|n| Ok((n.to_string(), TrackSpectrum::by_name(n)?)))
        .collect::<Result<_, railvib::ride::RideError>>()
        .map_err(|e| e.to_string())?;
    let band = (0.5, 12.0);
    let r = studies::validation002(&model, &spectra, v, studies::SEED002_RECORD_S, band)
        .map_err(|e| e.to_string())?;
    let df = r.df_hz;
    let pts = ["centre", "bogie1"];
    // spectra on the FFT lines
    let mut header = vec![
        "frequency_hz".to_string(),
        "track_psd_low".to_string(),
        "track_psd_high".to_string(),
    ];
    for p in pts {
        for q in [
            "psd_low",
            "psd_high",
            "arms_low",
            "arms_high",
            "arms_one_profile_low",
            "symmetric_share",
        ] {
            header.push(format!("{q}_{p}"));
        }
    }
    let mut csv = Csv::new(header);
    for (i, f) in r.freqs_hz.iter().enumerate() {
        let mut vals = vec![r.spectra[0].track_psd[i], r.spectra[1].track_psd[i]];
        for p in 0..pts.len() {
            let (lo, hi) = (
                r.spectra[0].averaged_psd[p][i],
                r.spectra[1].averaged_psd[p][i],
            );
            vals.extend([
                lo,
                hi,
                studies::line_rms(lo, df),
                studies::line_rms(hi, df),
                studies::line_rms(r.spectra[0].coherent_psd[p][i], df),
                r.transfer[p].symmetric_share(i),
            ]);
        }
        csv.push_numbers(vec![format!("{f:.6}")], &vals);
    }
    let csv_path = ctx.path("validation002.csv");
    csv.write(
        &csv_path,
        &format!(
            "railvib study validation002: {preset_name} vehicle, {} track ({} DOF), {v} km/h; FFT lines of a \
             {:.0}-s record (df = 1/{:.0} Hz), 0.5-12 Hz\n\
             psd_*: one-sided carbody acceleration PSD ((m/s^2)^2/Hz) averaged over the phase between the two \
             bogies' excitations (|H_A|^2+|H_B|^2, see docs/ride.md); track_psd_*: one-sided track PSD (m^2/Hz)\n\
             arms_*: rms per FFT line sqrt(G*df) (m/s^2); arms_one_profile_low: the same for one profile under all \
             four wheelsets (no averaging); symmetric_share: sym/(sym+antisym) of the averaged spectrum\n\
             low/high: ORE B176 vertical, low (A = 4.032e-7) and high (A = 1.080e-6) irregularity",
            track.name(),
            model.dof(),
            studies::SEED002_RECORD_S,
            studies::SEED002_RECORD_S
        ),
    )?;
    // the comparison table
    let mut table = Csv::new(
        [
            "point",
            "mode_002",
            "f_measured_hz",
            "label",
            "symmetry",
            "f_eigen_damped_hz",
            "damping_ratio",
            "f_eigen_undamped_hz",
            "f_peak_hz",
            "f_peak_symmetric_share",
            "f_peak_speed_exponent",
            "a_measured",
            "a_model_low",
            "a_model_high",
            "ratio_low",
            "ratio_high",
            "a_one_profile_max_low",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
    );
    let num = |x: Option<f64>| x.map(|v| format!("{v:.6e}")).unwrap_or_default();
    let mut findings = Vec::new();
    let mut rows_json = Vec::new();
    for row in &r.rows {
        let m = &row.measured;
        let pk = row.peak.as_ref();
        let a = |k: usize| row.a_model.get(k).copied();
        let ratio = |k: usize| match (a(k), m.a_rms) {
            (Some(x), Some(y)) => Some(x / y),
            _ => None,
        };
        table.rows.push(vec![
            m.point_name.to_string(),
            m.description.to_string(),
            format!("{}", m.f_hz),
            m.label.to_string(),
            m.symmetry.to_string(),
            num(row.f_eigen_hz),
            num(row.damping_ratio),
            num(row.f_undamped_hz),
            num(pk.map(|p| p.peak.f_hz)),
            num(pk.map(|p| p.symmetric_share)),
            num(pk.map(|p| p.speed_exponent)),
            num(m.a_rms),
            num(a(0)),
            num(a(1)),
            num(ratio(0)),
            num(ratio(1)),
            num(row.a_model_coherent_max.first().copied()),
        ]);
        let fmt = |x: Option<f64>, d: usize| {
            x.map(|v| format!("{v:.d$}", d = d))
                .unwrap_or_else(|| "–".into())
        };
        let sci = |x: Option<f64>| x.map(|v| format!("{v:.2e}")).unwrap_or_else(|| "–".into());
        findings.push(format!(
            "{} {} (002: {} Hz, {} m/s²): eigen {} Hz, peak {} Hz (d ln f/d ln V = {}); model {} / {} m/s² (ORE low/high), ratio {} / {}",
            m.point_name,
            m.description,
            m.f_hz,
            sci(m.a_rms),
            fmt(row.f_eigen_hz, 3),
            fmt(pk.map(|p| p.peak.f_hz), 3),
            fmt(pk.map(|p| p.speed_exponent), 2),
            sci(a(0)),
            sci(a(1)),
            fmt(ratio(0), 3),
            fmt(ratio(1), 3),
        ));
        rows_json.push(json!({
            "point": m.point_name, "mode_002": m.description, "f_measured_hz": m.f_hz,
            "label": m.label, "symmetry": m.symmetry, "f_eigen_hz": row.f_eigen_hz,
            "damping_ratio": row.damping_ratio, "f_undamped_hz": row.f_undamped_hz,
            "f_peak_hz": pk.map(|p| p.peak.f_hz), "speed_exponent": pk.map(|p| p.speed_exponent),
            "symmetric_share": pk.map(|p| p.symmetric_share),
            "a_measured": m.a_rms, "a_model": row.a_model, "a_one_profile_max": row.a_model_coherent_max,
        }));
    }
    let table_path = ctx.path("validation002_table.csv");
    table.write(
        &table_path,
        &format!(
            "railvib study validation002: 002 section 4 measured peaks vs the model ({preset_name}, {} track, {v} km/h)\n\
             f_peak: local maximum of the bogie-averaged spectrum attributed to the mode, nearest to its damped \
             eigenfrequency; a_*: rms per FFT line (m/s^2), df = 1/{:.0} Hz; ratio = model/measured\n\
             speed exponent d ln f_peak / d ln V: ~0 resonance, ~1 lobe of the wheelbase filter",
            track.name(),
            studies::SEED002_RECORD_S
        ),
    )?;
    // every modelled peak
    let mut all = Csv::new(
        [
            "point",
            "f_peak_hz",
            "a_model_low",
            "a_model_high",
            "symmetric_share",
            "nearest_mode",
            "f_mode_hz",
            "speed_exponent",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
    );
    let mut peaks_json = Vec::new();
    for (p, list) in r.peaks.iter().enumerate() {
        for a in list {
            let i = a.peak.index;
            let (lo, hi) = (
                studies::line_rms(r.spectra[0].averaged_psd[p][i], df),
                studies::line_rms(r.spectra[1].averaged_psd[p][i], df),
            );
            let (label, fm) = a
                .mode
                .clone()
                .map(|(l, f)| (l, Some(f)))
                .unwrap_or_default();
            all.rows.push(vec![
                pts[p].to_string(),
                format!("{:.4}", a.peak.f_hz),
                format!("{lo:.4e}"),
                format!("{hi:.4e}"),
                format!("{:.3}", a.symmetric_share),
                label.clone(),
                num(fm),
                format!("{:.3}", a.speed_exponent),
            ]);
            peaks_json.push(
                json!({"point": pts[p], "f_hz": a.peak.f_hz, "a_low": lo, "a_high": hi,
                "symmetric_share": a.symmetric_share, "mode": label, "f_mode_hz": fm,
                "speed_exponent": a.speed_exponent}),
            );
        }
    }
    let peaks_path = ctx.path("validation002_peaks.csv");
    all.write(
        &peaks_path,
        "railvib study validation002: every local maximum of the bogie-averaged modelled spectrum in 0.5-12 Hz, \
         with the nearest damped mode of its dominant symmetry; a_* in m/s^2 per FFT line",
    )?;
    // why the pitch frequency is what it is
    let pitch = studies::carbody_pitch_variants(&params).map_err(|e| e.to_string())?;
    findings.push(format!(
        "carbody pitch (damped): {}",
        pitch
            .iter()
            .map(|(c, f)| format!("{c}: {f:.3} Hz"))
            .collect::<Vec<_>>()
            .join("; ")
    ));
    // the plot
    let arms = |s: usize, p: usize, coherent: bool| -> Vec<f64> {
        let g = if coherent {
            &r.spectra[s].coherent_psd[p]
        } else {
            &r.spectra[s].averaged_psd[p]
        };
        g.iter().map(|g| studies::line_rms(*g, df)).collect()
    };
    let (y_lo, y_hi) = (1e-6, 1.0);
    let mut fig = Figure::new(
        format!(
            "002 §4: carbody rms acceleration per FFT line (Δf = 1/120 Hz), {v} km/h — {preset_name}, {} DOF",
            model.dof()
        ),
        1,
    );
    fig.panel_size = (1100, 480);
    for (p, title) in ["carbody centre", "above the front bogie (bogie 1)"]
        .into_iter()
        .enumerate()
    {
        let measured: Vec<_> = studies::SEED002_MEASURED
            .iter()
            .filter(|m| m.point_name == pts[p])
            .collect();
        let mut lx = Vec::new();
        let mut ly = Vec::new();
        for m in &measured {
            lx.extend([m.f_hz, m.f_hz, f64::NAN]);
            ly.extend([y_lo, y_hi, f64::NAN]);
        }
        // short ticks at the bottom: the model's eigenfrequencies of the same modes
        let (mut ex, mut ey) = (Vec::new(), Vec::new());
        for row in r.rows.iter().filter(|x| x.measured.point_name == pts[p]) {
            if let Some(f) = row.f_eigen_hz {
                ex.extend([f, f, f64::NAN]);
                ey.extend([y_lo, y_lo * 10f64.powf(0.7), f64::NAN]);
            }
        }
        let (mut dx, mut dy) = (Vec::new(), Vec::new());
        for m in &measured {
            if let Some(a) = m.a_rms {
                for (x, y) in diamond(m.f_hz, a, 0.1, 10f64.powf(0.09)) {
                    dx.push(x);
                    dy.push(y);
                }
            }
        }
        let panel = Panel::new(
            title,
            Axis::linear("frequency f [Hz]").range(band.0, band.1),
            Axis::log("rms acceleration per FFT line [m/s²]").range(y_lo, y_hi),
        )
        .with(
            Series::new(
                format!("model, {}, one profile at exactly {v} km/h", names[0]),
                r.freqs_hz.clone(),
                arms(0, p, true),
            )
            .color(8),
        )
        .with(
            Series::new(
                format!("model, {} (bogie-averaged)", names[0]),
                r.freqs_hz.clone(),
                arms(0, p, false),
            )
            .color(0),
        )
        .with(
            Series::new(
                format!("model, {} (bogie-averaged)", names[1]),
                r.freqs_hz.clone(),
                arms(1, p, false),
            )
            .color(1),
        )
        .with(
            Series::new("002 measured peak frequencies", lx, ly)
                .color(4)
                .dashed(),
        )
        .with(Series::new("model eigenfrequencies of those modes", ex, ey).color(2))
        .with(Series::new("002 measured peak (f, a_rms)", dx, dy).color(3));
        fig = fig.with(panel);
    }
    let svg = ctx.path("validation002.svg");
    fig.write_svg(&svg)?;
    Ok(Outcome {
        name: "validation002",
        files: vec![csv_path, table_path, peaks_path, svg],
        findings,
        numbers: json!({
            "speed_kmh": v, "df_hz": df, "spectra": names, "rows": rows_json,
            "peaks": peaks_json,
            "carbody_pitch_variants": pitch.iter().map(|(c, f)| json!({"case": c, "f_hz": f})).collect::<Vec<_>>(),
        }),
    })
}
