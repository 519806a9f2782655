//! A simulated ride reproduces the frequency-domain random response.
//!
//! For two speeds (120, 200 km/h) and both track models (rigid 7 DOF, elastic 15 DOF) of the
//! seed-001 vehicle on ORE B176 low irregularity: the ORE profile is synthesised by
//! `ride::synthesis` (same spectrum, same PSD convention), fed to the four wheelsets with their
//! delays through the exact discretisation, and
//!
//! * the RMS of the simulated carbody acceleration at the centre and above both bogies agrees
//!   with the frequency-domain RMS (adaptive integration, 0.1–100 Hz) within 3 %;
//! * the Welch PSD of the simulated signal, integrated over bands that hold the bounce/pitch,
//!   bogie, bending and wheelset regions, agrees with the frequency-domain PSD integrated over
//!   the same bands.
//!
//! Settings (see `ride::timedomain`): lines 0.03 Hz apart up to 20 Hz (log-spaced above),
//! record 10/Δf = 333 s after a 15-s warm-up, step 2 ms (chord hold).

use railvib::model::{Model, TrackModel};
use railvib::params::preset;
use railvib::ride::response::{FrequencyBand, IntegrationOptions, RandomResponse, STANDARD_POINTS};
use railvib::ride::timedomain::{simulate, InputHold, TimeDomainOptions};
use railvib::ride::welch::welch;
use railvib::ride::TrackSpectrum;

/// Frequency bands (Hz) of the PSD comparison; edges kept away from the resonances.
const BANDS: [(f64, f64); 6] = [
    (0.5, 2.5),
    (2.5, 5.5),
    (5.5, 7.5),
    (7.5, 12.0),
    (12.0, 30.0),
    (30.0, 60.0),
];

fn check_case(track: TrackModel, speed_kmh: f64, seed: u64) -> Vec<String> {
    let model = Model::build(&preset("seed001").unwrap(), track).unwrap();
    let spectrum = TrackSpectrum::by_name("ore-b176-low").unwrap();
    let v = speed_kmh / 3.6;
    let band = FrequencyBand::DEFAULT;
    let resp = RandomResponse::new(&model, &spectrum, v, &STANDARD_POINTS).unwrap();
    let fd = resp.evaluate(&IntegrationOptions::with_band(band)).unwrap();
    let opts = TimeDomainOptions::lines_for(band, 0.03, 0.002, seed);
    let sim = simulate(&model, &spectrum, v, &STANDARD_POINTS, &opts).unwrap();
    let td = sim.rms();
    let mut failures = Vec::new();
    for (i, r) in fd.points.iter().enumerate() {
        let err = td[i] / r.rms - 1.0;
        println!(
            "{:>7} {speed_kmh:>5} km/h {:>6}: time {:.5} freq {:.5} m/s² ({:+.2} %)",
            track.name(),
            r.point.name,
            td[i],
            r.rms,
            100.0 * err
        );
        if err.abs() > 0.03 {
            failures.push(format!(
                "{} {speed_kmh} km/h {}: RMS {:+.2} %",
                track.name(),
                r.point.name,
                100.0 * err
            ));
        }
    }
    // Band-wise PSD: Welch estimate vs the model, both integrated over each band.
    let fs = 1.0 / sim.dt_s;
    for (p, signal) in sim.signals.iter().enumerate() {
        let (f, psd) = welch(signal, fs, 8192).unwrap();
        let df = f[1] - f[0];
        let total = fd.points[p].rms.powi(2);
        for &(lo, hi) in &BANDS {
            let est: f64 = f
                .iter()
                .zip(&psd)
                .filter(|(fk, _)| **fk >= lo && **fk < hi)
                .map(|(_, g)| g * df)
                .sum();
            let model_band = resp
                .evaluate(&IntegrationOptions::with_band(
                    FrequencyBand::new(lo, hi).unwrap(),
                ))
                .unwrap()
                .points[p]
                .rms
                .powi(2);
            let share = model_band / total;
            let ratio = est / model_band;
            println!(
                "        {:>6} {lo:>5}–{hi:<5} Hz: share {:6.2} %, Welch/model {ratio:.3}",
                sim.points[p].name,
                100.0 * share
            );
            // bands that carry at least 1 % of the mean square: within 10 %
            if share >= 0.01 && (ratio - 1.0).abs() > 0.10 {
                failures.push(format!(
                    "{} {speed_kmh} km/h {} band {lo}–{hi} Hz: Welch/model {ratio:.3}",
                    track.name(),
                    sim.points[p].name
                ));
            }
        }
    }
    failures
}

#[test]
fn rigid_track_time_domain_matches_frequency_domain() {
    let mut f = check_case(TrackModel::Rigid, 120.0, 11);
    f.extend(check_case(TrackModel::Rigid, 200.0, 12));
    assert!(f.is_empty(), "{f:#?}");
}

#[test]
fn elastic_track_time_domain_matches_frequency_domain() {
    let mut f = check_case(TrackModel::Elastic, 120.0, 13);
    f.extend(check_case(TrackModel::Elastic, 200.0, 14));
    assert!(f.is_empty(), "{f:#?}");
}

/// The tangent hold (the generator's exact dη/dt as the slope over each step, what an FMU has
/// in `fmi2DoStep`) reproduces the frequency-domain RMS as well.
#[test]
fn tangent_hold_with_the_exact_rate_matches_too() {
    let model = Model::build(&preset("seed001").unwrap(), TrackModel::Elastic).unwrap();
    let spectrum = TrackSpectrum::by_name("ore-b176-low").unwrap();
    let v = 160.0 / 3.6;
    let fd = RandomResponse::new(&model, &spectrum, v, &STANDARD_POINTS)
        .unwrap()
        .evaluate(&IntegrationOptions::default())
        .unwrap();
    let mut opts = TimeDomainOptions::lines_for(FrequencyBand::DEFAULT, 0.03, 0.002, 21);
    opts.hold = InputHold::Tangent;
    let td = simulate(&model, &spectrum, v, &STANDARD_POINTS, &opts)
        .unwrap()
        .rms();
    for (r, t) in fd.points.iter().zip(&td) {
        let err = t / r.rms - 1.0;
        println!(
            "tangent hold, elastic 160 km/h {}: {:+.2} %",
            r.point.name,
            100.0 * err
        );
        assert!(err.abs() < 0.03, "{}: {err}", r.point.name);
    }
}
