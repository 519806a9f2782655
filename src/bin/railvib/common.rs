//! Options shared by every analysis: which vehicle, which track model, which overrides.

use clap::Args;
use railvib::bridge::BridgeParams;
use railvib::model::{Model, TrackModel};
use railvib::params::{preset, EquipmentMount, Params};
use railvib::ride::response::{FrequencyBand, RideReport};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// The model selection every analysis takes.
#[derive(Args, Debug, Clone)]
pub struct ModelArgs {
    /// Parameter set: seed001, seed002, seed003, thesis.
    #[arg(long, default_value = "seed001")]
    pub preset: String,
    /// A TOML or JSON parameter file (all fields, or `preset = "NAME"` plus overrides).
    #[arg(long, value_name = "FILE", conflicts_with = "preset")]
    pub params_file: Option<PathBuf>,
    /// Track model: rigid (7 DOF), elastic (15), extended-rigid (18), extended-elastic (22).
    #[arg(long, default_value = "rigid")]
    pub track: String,
    /// Suspended equipment: none, rigid, elastic (default: the preset's own).
    #[arg(long)]
    pub equipment: Option<String>,
    /// Override a parameter, NAME=VALUE (repeatable; names as in `railvib params`).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

impl ModelArgs {
    /// The validated parameters with every override applied.
    pub fn parameters(&self) -> Result<Params, String> {
        let mut p = match &self.params_file {
            Some(path) => Params::from_path(path).map_err(|e| e.to_string())?,
            None => preset(&self.preset).map_err(|e| e.to_string())?,
        };
        if let Some(e) = &self.equipment {
            p.equipment = EquipmentMount::from_name(e).map_err(|e| e.to_string())?;
        }
        p.with_overrides(&self.params).map_err(|e| e.to_string())
    }

    /// The chosen track model.
    pub fn track(&self) -> Result<TrackModel, String> {
        TrackModel::from_name(&self.track).map_err(|e| e.to_string())
    }

    /// The assembled model.
    pub fn model(&self) -> Result<Model, String> {
        Model::build(&self.parameters()?, self.track()?).map_err(|e| e.to_string())
    }

    /// One line saying what was built.
    pub fn describe(&self, m: &Model) -> String {
        format!(
            "{} vehicle, {} track ({} DOF), equipment {}",
            self.params_file
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_else(|| self.preset.clone()),
            m.track.name(),
            m.dof(),
            m.params.equipment.name()
        )
    }
}

/// Parses a comma-separated list of numbers.
pub fn parse_list(s: &str) -> Result<Vec<f64>, String> {
    s.split(',')
        .filter(|t| !t.trim().is_empty())
        .map(|t| {
            t.trim()
                .parse::<f64>()
                .map_err(|_| format!("'{t}' is not a number"))
        })
        .collect()
}

/// Appends formatted text to an output buffer.
macro_rules! out {
    ($o:expr, $($t:tt)*) => {{ use std::fmt::Write as _; let _ = write!($o, $($t)*); }};
}
/// Appends a formatted line to an output buffer.
macro_rules! outln {
    ($o:expr, $($t:tt)*) => {{ use std::fmt::Write as _; let _ = writeln!($o, $($t)*); }};
}
pub(crate) use {out, outln};

/// Writes a command's output to stdout; a closed pipe (`railvib … | head`) is not an error.
pub fn emit(text: &str) -> Result<(), String> {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    match stdout
        .write_all(text.as_bytes())
        .and_then(|_| stdout.flush())
    {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(format!("writing output: {e}")),
    }
}

/// The FMU given, else `<exe dir>/../fmu/NAME` (the FMU built with this executable), else
/// `target/fmu/NAME` (relative to the working directory, as `railvib simulate`).
pub fn locate_fmu(given: &Option<PathBuf>, name: &str) -> Result<PathBuf, String> {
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

/// Opens an FMU; an error names its path.
pub fn open_fmu(path: &Path) -> Result<fmi_harness::Fmu, String> {
    fmi_harness::Fmu::open(path).map_err(|e| format!("{}: {e}", path.display()))
}

/// Writes a JSON document to stdout, pretty-printed, with a final newline.
pub fn emit_json(v: &Value) -> Result<(), String> {
    emit(&(serde_json::to_string_pretty(v).map_err(|e| e.to_string())? + "\n"))
}

/// A harness error with the FMU log it carries.
pub fn harness_error(e: fmi_harness::HarnessError) -> String {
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

/// Writes a text file, creating its folder.
pub fn write_file(path: &Path, text: &str) -> Result<(), String> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
        }
    }
    std::fs::write(path, text).map_err(|e| format!("writing {}: {e}", path.display()))
}

/// Parses "LO,HI" into a checked band.
pub fn parse_band(s: &str) -> Result<FrequencyBand, String> {
    let v = parse_list(s)?;
    if v.len() != 2 {
        return Err(format!("--band-hz takes LO,HI (two numbers), got '{s}'"));
    }
    FrequencyBand::new(v[0], v[1]).map_err(|e| e.to_string())
}

/// The JSON of interface.md plus extra keys.
pub fn report_json(report: &RideReport) -> Value {
    let map = |f: &dyn Fn(&railvib::ride::response::RideResult) -> Value| -> Value {
        Value::Object(
            report
                .points
                .iter()
                .map(|r| (r.point.name.clone(), f(r)))
                .collect(),
        )
    };
    json!({
        "rms": map(&|r| json!(r.rms)),
        "wz": map(&|r| json!(r.wz.value)),
        "nmv_z": map(&|r| json!(r.nmv_z.value)),
        "wk_rms": map(&|r| json!(r.a_wk)),
        "sperling_rms": map(&|r| json!(r.a_sperling)),
        "wb_rms": map(&|r| json!(r.a_wb)),
        "nmv_z_p95": map(&|r| json!(r.nmv_z_p95)),
        "labels": {
            "wz": map(&|r| json!(r.wz.label)),
            "nmv_z": map(&|r| json!(r.nmv_z.label)),
            "wk": map(&|r| json!(r.wk_label)),
        },
        "x_m": map(&|r| json!(r.point.x_m)),
        "speed_m_s": report.speed_m_s,
        "integration": {
            "panels": report.stats.panels,
            "evaluations": report.stats.evaluations,
            "max_rel_error": report.stats.max_rel_error,
            "converged": report.stats.converged,
        },
        "units": {"rms": "m/s^2", "wz": "1", "nmv_z": "1", "wk_rms": "m/s^2"},
    })
}

/// Writes a passage's time series as CSV: `time`, then every recorded signal's column.
pub fn write_passage_csv(path: &Path, s: &railvib::passage::PassageSignals) -> Result<(), String> {
    let cols = railvib::passage::csv_columns(s);
    let header: Vec<&str> = std::iter::once("time")
        .chain(cols.iter().map(|(n, _)| n.as_str()))
        .collect();
    let rows = (0..s.time.len())
        .map(|k| std::iter::once(s.time[k]).chain(cols.iter().map(move |c| c.1[k])));
    write_file(path, &fmi_harness::csv::format(&header, rows))
}

/// What the wheel loads of a passage without `--track` are.
pub const BARE_DECK: &str =
    "wheel loads with the rail as the deck (no --track): its slope jumps at \
     the abutments\nand rings the wheelsets on their contacts; --track uic60 puts a ballasted \
     track between (docs/bridge.md)\n";
