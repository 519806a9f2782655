//! `railvib profile`: the track profile under each wheelset that the FMU's internal
//! irregularity generator (`irregularity_source = 1`) produces for the same speed, spectrum,
//! seed and band, sampled at fixed times, as CSV (`time,eta[1],…,eta[4]`).
//!
//! The generator is the library's [`IrregularityGenerator`] built exactly as the FMU builds it
//! (log-spaced lines between `--f-min` and `--f-max` at the running speed); wheelset j sees it
//! at its offset from the carbody centre. The regression kit feeds this profile to an
//! independent frequency-domain solution to make the reference of a random ride.

use crate::common::{emit, outln, ModelArgs};
use railvib::ride::synthesis::{IrregularityGenerator, SynthesisBand};
use railvib::ride::TrackSpectrum;

/// Arguments of `railvib profile`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    model: ModelArgs,
    /// Running speed, km/h.
    #[arg(long, default_value_t = 200.0)]
    speed_kmh: f64,
    /// Track spectrum (the names of `railvib ride --spectrum`).
    #[arg(long, default_value = "ore-b176-low")]
    spectrum: String,
    /// The generator's seed (the FMU's `seed`).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Number of cosines (the FMU's `generator.lines`).
    #[arg(long, default_value_t = 600)]
    lines: usize,
    /// Lowest frequency at the running speed, Hz (the FMU's `generator.f_min`).
    #[arg(long, default_value_t = 0.2)]
    f_min: f64,
    /// Highest frequency at the running speed, Hz (the FMU's `generator.f_max`).
    #[arg(long, default_value_t = 100.0)]
    f_max: f64,
    /// Sample interval, s.
    #[arg(long, default_value_t = 0.001)]
    step: f64,
    /// Last sample time, s (samples at 0, step, 2·step, …).
    #[arg(long, default_value_t = 10.0)]
    stop_time: f64,
}

/// Prints the profile as CSV.
pub fn run(a: Args) -> Result<(), String> {
    let p = a.model.parameters()?;
    if !(a.speed_kmh.is_finite() && a.speed_kmh > 0.0) {
        return Err(format!("--speed-kmh must be positive, got {}", a.speed_kmh));
    }
    if !(a.step.is_finite() && a.step > 0.0 && a.stop_time.is_finite() && a.stop_time >= 0.0) {
        return Err("--step must be positive and --stop-time non-negative".into());
    }
    let spectrum = TrackSpectrum::by_name(&a.spectrum).map_err(|e| e.to_string())?;
    let band = SynthesisBand::frequency_hz(a.f_min, a.f_max, a.lines);
    let g = IrregularityGenerator::new(&spectrum, a.speed_kmh / 3.6, a.seed, band)
        .map_err(|e| e.to_string())?;
    let s = p.wheelset_positions();
    let n = (a.stop_time / a.step + 1e-9).floor() as u64;
    let mut o = String::with_capacity(64 * (n as usize + 2));
    outln!(o, "time,eta[1],eta[2],eta[3],eta[4]");
    for k in 0..=n {
        let t = k as f64 * a.step;
        let e: Vec<String> = s
            .iter()
            .map(|&sj| format!("{:e}", g.eval_time(t, sj).0))
            .collect();
        outln!(o, "{t},{}", e.join(","));
    }
    emit(&o)
}
