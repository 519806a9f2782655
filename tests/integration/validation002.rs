//! Seed 002 §4: the 22-DOF model (seed002 preset, extended-elastic track) at 6 km/h against the
//! peaks of the measured rms acceleration spectra (centre and above the front bogie).
//!
//! What should hold, and is asserted: the peak frequencies of carbody bounce (1.17 Hz), of the
//! symmetric bending (≈ 8.2 Hz) and a bogie-pitch peak at 8.8–10 Hz above the bogie; the
//! ≈ 1.8 Hz "pitch" peak above the bogie, which this model reproduces as the carbody pitch
//! (eigenfrequency 1.46 Hz) seen through a lobe of the bogie-wheelbase filter. What does not
//! hold is pinned too: with ORE B176 the amplitudes are one to two orders of magnitude below
//! the measured ones (the measured track is unknown). Numbers in docs/ride.md.

use railvib::model::{CarbodyPoint, TrackModel};
use railvib::params::preset;
use railvib::ride::studies::{
    bogie_averaged_transfer, build_model, carbody_pitch_variants, fft_line_grid, line_rms,
    validation002, Validation002, ValidationRow, SEED002_RECORD_S, SEED002_SPEED_KMH,
};
use railvib::ride::TrackSpectrum;

fn run() -> Validation002 {
    let p = preset("seed002").unwrap();
    let m = build_model(&p, TrackModel::ExtendedElastic).unwrap();
    assert_eq!(m.dof(), 22);
    let spectra: Vec<(String, TrackSpectrum)> = ["ore-b176-low", "ore-b176-high"]
        .iter()
        .map(|n| (n.to_string(), TrackSpectrum::by_name(n).unwrap()))
        .collect();
    validation002(
        &m,
        &spectra,
        SEED002_SPEED_KMH,
        SEED002_RECORD_S,
        (0.5, 12.0),
    )
    .unwrap()
}

fn row<'a>(v: &'a Validation002, point: &str, label: &str) -> &'a ValidationRow {
    v.rows
        .iter()
        .find(|r| r.measured.point_name == point && r.measured.label == label)
        .unwrap_or_else(|| panic!("no row {point} / {label}"))
}

fn peak_hz(r: &ValidationRow) -> f64 {
    r.peak
        .as_ref()
        .unwrap_or_else(|| panic!("no modelled peak for {}", r.measured.description))
        .peak
        .f_hz
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b
}

#[test]
fn fft_lines_are_those_of_a_two_minute_record() {
    let g = fft_line_grid(SEED002_RECORD_S, 0.5, 12.0);
    assert_eq!(g.len(), 1381);
    assert!((g[0] - 0.5).abs() < 1e-12 && (g[g.len() - 1] - 12.0).abs() < 1e-12);
    assert!((g[1] - g[0] - 1.0 / 120.0).abs() < 1e-12);
    // a_rms = sqrt(G·Δf): a line carrying G = 1.2e-3 (m/s²)²/Hz over 1/120 Hz has 1e-5 (m/s²)²
    assert!((line_rms(1.2e-3, 1.0 / 120.0) - 1e-5f64.sqrt()).abs() < 1e-15);
}

#[test]
fn bounce_peak_at_1_17_hz_at_the_centre_and_above_the_bogie() {
    let v = run();
    let c = row(&v, "centre", "carbody bounce");
    let b = row(&v, "bogie1", "carbody bounce");
    // the mode itself
    assert!(rel(c.f_eigen_hz.unwrap(), 1.17) < 0.015);
    // the spectrum's peak: 1.197 Hz at the centre (+2.3 %); above the bogie 1.212 Hz (+3.6 %:
    // the carbody pitch at 1.46 Hz and the bogie-wheelbase lobe at V/(2a_b) = 1.30 Hz pull it
    // up), so 3 % holds at the centre only and the bogie point is held to 4 %.
    assert!(rel(peak_hz(c), 1.17) < 0.03, "centre {}", peak_hz(c));
    assert!(rel(peak_hz(b), 1.17) < 0.04, "bogie1 {}", peak_hz(b));
    for r in [c, b] {
        assert!(r.peak.as_ref().unwrap().symmetric_share > 0.5);
    }
}

#[test]
fn symmetric_bending_peak_near_8_2_hz() {
    let v = run();
    for point in ["centre", "bogie1"] {
        let r = row(&v, point, "carbody symmetric bending");
        let fe = r.f_eigen_hz.unwrap();
        assert!(rel(fe, 8.2) < 0.02, "eigen {fe}");
        let f = peak_hz(r);
        assert!(rel(f, 8.2) < 0.05, "{point}: {f}");
        assert!(r.peak.as_ref().unwrap().symmetric_share > 0.9);
    }
    // At exactly 6 km/h the bogie-wheelbase filter has a zero at 25·V/(4a_b) = 8.138 Hz, on the
    // bending frequency: the peak is split into two lobes either side of it at the centre.
    let lobes: Vec<f64> = v.peaks[0]
        .iter()
        .map(|p| p.peak.f_hz)
        .filter(|f| (7.6..8.6).contains(f))
        .collect();
    assert_eq!(lobes.len(), 2, "{lobes:?}");
    let zero = 25.0 * (SEED002_SPEED_KMH / 3.6) / (4.0 * 1.28);
    assert!(lobes[0] < zero && lobes[1] > zero);
}

#[test]
fn bogie_pitch_peak_between_8_8_and_10_hz_above_the_bogie() {
    let v = run();
    let r = row(&v, "bogie1", "bogie pitch");
    let fe = r.f_eigen_hz.unwrap();
    assert!((9.0..=9.8).contains(&fe), "eigen {fe}");
    let f = peak_hz(r);
    assert!((8.8..=10.0).contains(&f), "peak {f}");
    let n = v.peaks[1]
        .iter()
        .filter(|p| (8.8..=10.0).contains(&p.peak.f_hz))
        .filter(|p| p.mode.as_ref().is_some_and(|(l, _)| l == "bogie pitch"))
        .count();
    assert!(n >= 1);
}

#[test]
fn pitch_above_the_bogie_is_the_carbody_pitch_through_a_wheelbase_lobe() {
    let v = run();
    let r = row(&v, "bogie1", "carbody pitch");
    // eigenfrequency 1.46 Hz, not 002's 1.8 Hz
    let fe = r.f_eigen_hz.unwrap();
    assert!((fe - 1.464).abs() < 0.01, "{fe}");
    // but the spectrum's antisymmetric peak is at 1.865 Hz (within 5 % of 1.8 Hz) ...
    let pk = r.peak.as_ref().unwrap();
    assert!(rel(pk.peak.f_hz, 1.8) < 0.05, "{}", pk.peak.f_hz);
    assert!(pk.symmetric_share < 0.5);
    // ... and it moves with the speed, as a lobe of the bogie-wheelbase filter does (between
    // the zero 5V/(4a_b) = 1.63 Hz and the maximum 3V/(2a_b) = 1.95 Hz), a resonance would not
    assert!(pk.speed_exponent > 0.8, "{}", pk.speed_exponent);
    let bounce = row(&v, "centre", "carbody bounce").peak.as_ref().unwrap();
    assert!(bounce.speed_exponent < 0.5);
}

#[test]
fn carbody_pitch_in_the_22_dof_model_ignores_the_secondary_longitudinal_link() {
    let p = preset("seed002").unwrap();
    let cases = carbody_pitch_variants(&p).unwrap();
    let f: Vec<f64> = cases.iter().map(|c| c.1).collect();
    // 22 DOF as given, k_xc = 0, 10·k_xc: the bogie and wheelsets are free longitudinally
    assert!(
        rel(f[1], f[0]) < 0.01 && rel(f[2], f[0]) < 0.01,
        "{cases:?}"
    );
    // 7 DOF (bogie fixed longitudinally): the link adds pitch stiffness
    assert!(f[3] > f[4] * 1.02, "{cases:?}");
    assert!(rel(f[5], 1.8) < 0.02, "{cases:?}");
    // J_c = ½·m·i² (the thesis's convention) would give ≈ 2.04 Hz
    assert!(rel(f[6], f[0] * 2f64.sqrt()) < 0.05, "{cases:?}");
}

#[test]
fn amplitudes_on_ore_b176_are_far_below_the_measured_ones() {
    let v = run();
    let high_over_low = (1.080e-6f64 / 4.032e-7).sqrt();
    for r in &v.rows {
        let Some(a) = r.measured.a_rms else { continue };
        let (lo, hi) = (r.a_model[0], r.a_model[1]);
        // the two ORE levels differ by a factor only
        assert!(rel(hi / lo, high_over_low) < 1e-9);
        // the model on ORE B176 high is 5–110× below the measurement (002's track is rougher
        // at these 0.14–3.3 m wavelengths); pinned so that a change of convention shows up
        let ratio = hi / a;
        assert!(
            (0.005..0.2).contains(&ratio),
            "{} {}: {ratio}",
            r.measured.point_name,
            r.measured.description
        );
        // the plain one-profile spectrum peaks within a factor 1.5 of the bogie-averaged one
        let k = r.a_model_coherent_max[0] / lo;
        assert!((1.0..1.5).contains(&k), "{k}");
    }
}

#[test]
fn bogie_averaged_spectrum_keeps_the_mean_square_and_splits_by_symmetry() {
    let p = preset("seed002").unwrap();
    let m = build_model(&p, TrackModel::ExtendedElastic).unwrap();
    let f = fft_line_grid(SEED002_RECORD_S, 0.5, 12.0);
    let t = bogie_averaged_transfer(
        &m,
        SEED002_SPEED_KMH,
        &f,
        &[CarbodyPoint::Centre, CarbodyPoint::Bogie1],
    )
    .unwrap();
    for x in &t {
        // the cross term between the bogies oscillates with period V/(2a_c) and integrates out
        let coh: f64 = x.coherent.iter().sum();
        let avg: f64 = x.averaged.iter().sum();
        assert!(rel(coh, avg) < 0.02, "{coh} vs {avg}");
    }
    // only symmetric motions reach the centre
    for i in 0..f.len() {
        assert!(t[0].antisymmetric[i] <= 1e-20 * t[0].symmetric[i]);
        assert!(rel(t[0].symmetric[i], t[0].averaged[i]) < 1e-9);
    }
    // above the bogie both do
    assert!(t[1].antisymmetric.iter().sum::<f64>() > 0.2 * t[1].symmetric.iter().sum::<f64>());
}
