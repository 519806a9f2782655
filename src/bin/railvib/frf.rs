//! `railvib frf`.

use crate::common::{emit, out, outln};
use crate::common::{parse_list, ModelArgs};
use railvib::linear::frf::{Excitation, Frf};
use railvib::model::CarbodyPoint;
use serde_json::json;

/// Arguments of `railvib frf`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    model: ModelArgs,
    /// Running speed, km/h (sets the wheelset delays: geometric filtering).
    #[arg(long, default_value_t = 200.0)]
    speed_kmh: f64,
    /// Frequencies, Hz, comma-separated.
    #[arg(
        long,
        value_name = "F1,F2,...",
        default_value = "0.5,1,1.17,1.5,2,4,6.65,8,9.6,12,20,43"
    )]
    freq_hz: String,
    /// Frequencies k·DF, k = 1…N, instead of --freq-hz (e.g. an FFT's grid).
    #[arg(long, value_name = "DF:N")]
    grid: Option<String>,
    /// Excite all wheelsets in phase instead (no geometric filtering).
    #[arg(long, conflicts_with = "wheelset")]
    in_phase: bool,
    /// Excite wheelset J alone (1 = leading), the others at rest: the FRF of one input.
    #[arg(long, value_name = "J")]
    wheelset: Option<usize>,
    /// Also report the carbody acceleration at this x (m from the rear end).
    #[arg(long, value_name = "X")]
    point: Option<f64>,
    /// Also report the acceleration of this coordinate (e.g. z_b1, T_2, z_w1).
    #[arg(long, value_name = "NAME")]
    coordinate: Option<String>,
    /// Damping removed (the seeds' "undamped system").
    #[arg(long)]
    undamped: bool,
}

pub fn run(a: Args) -> Result<(), String> {
    let mut o = String::new();
    let model = a.model.model()?;
    let freqs = match &a.grid {
        Some(g) => {
            let (df, n) = g
                .split_once(':')
                .ok_or_else(|| format!("--grid {g}: expected DF:N"))?;
            let df: f64 = df
                .parse()
                .map_err(|_| format!("--grid: '{df}' is not a number"))?;
            let n: usize = n
                .parse()
                .map_err(|_| format!("--grid: '{n}' is not a count"))?;
            (1..=n).map(|k| k as f64 * df).collect()
        }
        None => parse_list(&a.freq_hz)?,
    };
    if freqs.is_empty() || freqs.iter().any(|f| !f.is_finite() || *f <= 0.0) {
        return Err("--freq-hz needs positive frequencies".into());
    }
    if !(a.speed_kmh.is_finite() && a.speed_kmh > 0.0) {
        return Err(format!("--speed-kmh must be positive, got {}", a.speed_kmh));
    }
    let frf = if a.undamped {
        let sys = railvib::linear::SecondOrder::assemble(&model).undamped();
        Frf::with_system(&model, sys)
    } else {
        Frf::new(&model)
    };
    let exc = if let Some(j) = a.wheelset {
        if !(1..=4).contains(&j) {
            return Err(format!("--wheelset {j}: expected 1 … 4"));
        }
        Excitation::Single(j - 1)
    } else if a.in_phase {
        Excitation::InPhase
    } else {
        Excitation::Track {
            speed: a.speed_kmh / 3.6,
        }
    };
    let coord_index = match &a.coordinate {
        Some(name) => Some(
            model
                .coords
                .iter()
                .position(|c| c.name() == *name)
                .ok_or_else(|| {
                    format!(
                        "no coordinate '{name}' in this model (has: {})",
                        model
                            .coords
                            .iter()
                            .map(|c| c.name())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                })?,
        ),
        None => None,
    };
    let res = frf.carbody(&freqs, exc);
    let extra_point: Option<Vec<f64>> = a.point.map(|x| {
        freqs
            .iter()
            .map(|&f| frf.carbody_acceleration(CarbodyPoint::At(x), f, exc).norm())
            .collect()
    });
    let extra_coord: Option<Vec<f64>> = coord_index.map(|i| {
        freqs
            .iter()
            .map(|&f| frf.coordinate_acceleration(i, f, exc).norm())
            .collect()
    });
    let mag = |v: &Vec<num_complex::Complex64>| v.iter().map(|c| c.norm()).collect::<Vec<f64>>();
    // The complex values (JSON `complex`): the response to η₁(t) = Re(e^{iωt}) is
    // Re(H·e^{iωt}), the other wheelsets delayed by their distance over V.
    let re = |v: &Vec<num_complex::Complex64>| v.iter().map(|c| c.re).collect::<Vec<f64>>();
    let im = |v: &Vec<num_complex::Complex64>| v.iter().map(|c| c.im).collect::<Vec<f64>>();
    if a.model.json {
        let mut out = json!({
            "frequency_hz": freqs,
            "centre": mag(&res.centre),
            "bogie1": mag(&res.bogie1),
            "bogie2": mag(&res.bogie2),
            "speed_kmh": a.speed_kmh,
            "in_phase": a.in_phase,
            "wheelset": a.wheelset,
            "units": "(m/s^2)/m",
            "complex": {
                "centre": {"re": re(&res.centre), "im": im(&res.centre)},
                "bogie1": {"re": re(&res.bogie1), "im": im(&res.bogie1)},
                "bogie2": {"re": re(&res.bogie2), "im": im(&res.bogie2)},
            },
        });
        if let Some(p) = &extra_point {
            out["point"] = json!({"x_m": a.point, "magnitude": p});
        }
        if let (Some(c), Some(name)) = (&extra_coord, &a.coordinate) {
            out["coordinate"] = json!({"name": name, "magnitude": c});
        }
        outln!(
            o,
            "{}",
            serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?
        );
        return emit(&o);
    }
    outln!(
        o,
        "{} — carbody acceleration FRF, (m/s²)/m, {}",
        a.model.describe(&model),
        if a.in_phase {
            "wheelsets in phase".to_string()
        } else {
            format!("{} km/h", a.speed_kmh)
        }
    );
    out!(
        o,
        "{:>10}  {:>12}  {:>12}  {:>12}",
        "f [Hz]",
        "centre",
        "bogie 1",
        "bogie 2"
    );
    if let Some(x) = a.point {
        out!(o, "  {:>12}", format!("x={x}"));
    }
    if let Some(n) = &a.coordinate {
        out!(o, "  {:>12}", n);
    }
    outln!(o,);
    for (i, f) in freqs.iter().enumerate() {
        out!(
            o,
            "{:>10.3}  {:>12.4}  {:>12.4}  {:>12.4}",
            f,
            res.centre[i].norm(),
            res.bogie1[i].norm(),
            res.bogie2[i].norm()
        );
        if let Some(p) = &extra_point {
            out!(o, "  {:>12.4}", p[i]);
        }
        if let Some(c) = &extra_coord {
            out!(o, "  {:>12.4}", c[i]);
        }
        outln!(o,);
    }
    emit(&o)
}
