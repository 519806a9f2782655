//! The frequency-domain RMS is a converged integral: tolerance halving, a brute-force grid,
//! the band's tails, and the comfort functions of `ride::comfort` on the same PSD agree.

use railvib::model::{CarbodyPoint, Model, TrackModel};
use railvib::params::preset;
use railvib::ride::comfort;
use railvib::ride::response::{
    FrequencyBand, IntegrationOptions, RandomResponse, RideReport, STANDARD_POINTS,
};
use railvib::ride::TrackSpectrum;

fn response(track: TrackModel, kmh: f64) -> RandomResponse {
    let m = Model::build(&preset("seed001").unwrap(), track).unwrap();
    let s = TrackSpectrum::by_name("ore-b176-low").unwrap();
    RandomResponse::new(&m, &s, kmh / 3.6, &STANDARD_POINTS).unwrap()
}

/// Largest relative difference of every reported quantity between two reports.
fn max_rel_diff(a: &RideReport, b: &RideReport) -> f64 {
    a.points
        .iter()
        .zip(&b.points)
        .flat_map(|(x, y)| {
            [
                (x.rms, y.rms),
                (x.a_sperling, y.a_sperling),
                (x.a_wb, y.a_wb),
                (x.a_wk, y.a_wk),
                (x.wz.value, y.wz.value),
            ]
        })
        .map(|(p, q)| ((p - q) / q).abs())
        .fold(0.0, f64::max)
}

#[test]
fn halving_the_tolerance_changes_nothing_visible() {
    for track in [TrackModel::Rigid, TrackModel::Elastic] {
        for kmh in [40.0, 120.0, 250.0] {
            let r = response(track, kmh);
            let mut prev: Option<RideReport> = None;
            for tol in [1e-3, 5e-4, 2.5e-4, 1e-6, 5e-7] {
                let o = IntegrationOptions {
                    rel_tol: tol,
                    ..IntegrationOptions::default()
                };
                let rep = r.evaluate(&o).unwrap();
                assert!(rep.stats.converged, "{track:?} {kmh} tol {tol}");
                if let Some(p) = &prev {
                    let d = max_rel_diff(&rep, p);
                    assert!(
                        d < 1e-3,
                        "{track:?} {kmh} km/h: tol {tol} changes the results by {d:e}"
                    );
                }
                prev = Some(rep);
            }
        }
    }
}

#[test]
fn adaptive_integral_agrees_with_a_brute_force_grid() {
    for (track, kmh) in [
        (TrackModel::Rigid, 30.0),
        (TrackModel::Rigid, 200.0),
        (TrackModel::Elastic, 160.0),
    ] {
        let r = response(track, kmh);
        let adaptive = r.evaluate(&IntegrationOptions::default()).unwrap();
        // 200 000 log-spaced points, 0.1–100 Hz: ≈ 4·10⁻⁵ relative spacing, ≥ 30 points per
        // half-power bandwidth of the bending mode; trapezoid rule in `comfort::evaluate`
        let grid = FrequencyBand::DEFAULT.log_grid(200_000);
        let brute = r.evaluate_on_grid(&grid).unwrap();
        let d = max_rel_diff(&adaptive, &brute);
        assert!(d < 1e-4, "{track:?} {kmh} km/h: adaptive vs grid {d:e}");
        // a coarse grid of the same kind is visibly wrong, so the check has teeth
        let coarse = r
            .evaluate_on_grid(&FrequencyBand::DEFAULT.log_grid(60))
            .unwrap();
        assert!(max_rel_diff(&coarse, &brute) > 1e-3);
        // N_MV statistics from the integrals match the grid version (χ² model)
        for (a, b) in adaptive.points.iter().zip(&brute.points) {
            assert!(((a.nmv_z.value - b.nmv_z.value) / b.nmv_z.value).abs() < 1e-4);
            assert!(((a.dof_5s - b.dof_5s) / b.dof_5s).abs() < 1e-3);
            assert!(((a.nmv_z_p95 - b.nmv_z_p95) / b.nmv_z_p95).abs() < 1e-3);
            assert_eq!(a.wz.label, b.wz.label);
        }
        // it needs far fewer evaluations
        assert!(adaptive.stats.evaluations < 5_000, "{:?}", adaptive.stats);
    }
}

#[test]
fn band_tails_are_negligible_and_the_band_is_an_option() {
    for track in [TrackModel::Rigid, TrackModel::Elastic] {
        let r = response(track, 200.0);
        let default = r.evaluate(&IntegrationOptions::default()).unwrap();
        let wide = r
            .evaluate(&IntegrationOptions::with_band(
                FrequencyBand::new(0.01, 1000.0).unwrap(),
            ))
            .unwrap();
        for (a, b) in default.points.iter().zip(&wide.points) {
            assert!(((a.rms - b.rms) / b.rms).abs() < 1e-3, "{track:?}");
        }
        // a narrow band gives a smaller mean square, and the parts add up
        let lo = r
            .evaluate(&IntegrationOptions::with_band(
                FrequencyBand::new(0.1, 5.0).unwrap(),
            ))
            .unwrap();
        let hi = r
            .evaluate(&IntegrationOptions::with_band(
                FrequencyBand::new(5.0, 100.0).unwrap(),
            ))
            .unwrap();
        for p in 0..3 {
            let sum = lo.points[p].rms.powi(2) + hi.points[p].rms.powi(2);
            let whole = default.points[p].rms.powi(2);
            assert!(((sum - whole) / whole).abs() < 1e-5);
            assert!(lo.points[p].rms < default.points[p].rms);
        }
    }
}

#[test]
fn convention_matches_001_eq_42_and_the_comfort_module() {
    // a_rms² = (1/π)∫|H_a|²G dω with G = S(ω/V)/V (001 eq 41–42), integrated independently
    // here by Simpson on ω, equals the module's one-sided-in-Hz integral.
    let r = response(TrackModel::Rigid, 120.0);
    let v = 120.0 / 3.6;
    let s = TrackSpectrum::by_name("ore-b176-low").unwrap();
    let rep = r.evaluate(&IntegrationOptions::default()).unwrap();
    let n = 200_000;
    let (w0, w1) = (
        2.0 * std::f64::consts::PI * 0.1,
        2.0 * std::f64::consts::PI * 100.0,
    );
    let (u0, u1) = (w0.ln(), w1.ln());
    let h = (u1 - u0) / n as f64;
    let mut acc = [0.0; 3];
    for i in 0..=n {
        let w = (u0 + i as f64 * h).exp();
        let g = s.psd_temporal(w, v).unwrap();
        let hs = r.frf(w / (2.0 * std::f64::consts::PI));
        let c = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        for (a, hp) in acc.iter_mut().zip(&hs) {
            *a += c * hp.norm_sqr() * g * w;
        }
    }
    for (sum, point) in acc.iter().zip(&rep.points) {
        let a = (sum * h / 3.0 / std::f64::consts::PI).sqrt();
        assert!(((a - point.rms) / a).abs() < 1e-5, "{a} vs {}", point.rms);
    }
    // Wz from the report equals comfort::sperling_wz on a fine grid of the same PSD, and
    // 004 eq 31's spectral form within 0.2 %
    let grid = FrequencyBand::DEFAULT.log_grid(100_000);
    let psd = r.psd_grid(&grid);
    let wz = comfort::sperling_wz(&grid, &psd[0]).unwrap();
    let wz31 = comfort::sperling_wz_spectral(&grid, &psd[0]).unwrap();
    assert!((wz - rep.points[0].wz.value).abs() < 1e-4);
    assert!(((wz31 - wz) / wz).abs() < 2e-3);
}

#[test]
fn any_carbody_point_by_its_abscissa() {
    let m = Model::build(&preset("seed001").unwrap(), TrackModel::Rigid).unwrap();
    let s = TrackSpectrum::by_name("ore-b176-low").unwrap();
    let x1 = m.point_x(CarbodyPoint::Bogie1);
    let xc = m.point_x(CarbodyPoint::Centre);
    let r = RandomResponse::new(
        &m,
        &s,
        50.0,
        &[
            CarbodyPoint::Bogie1,
            CarbodyPoint::At(x1),
            CarbodyPoint::Centre,
            CarbodyPoint::At(xc),
            CarbodyPoint::At(2.0),
        ],
    )
    .unwrap();
    let rep = r.evaluate(&IntegrationOptions::default()).unwrap();
    assert_eq!(rep.points[1].point.name, format!("x={x1}"));
    assert!((rep.points[0].rms - rep.points[1].rms).abs() < 1e-12);
    assert!((rep.points[2].rms - rep.points[3].rms).abs() < 1e-12);
    assert!(rep.points[4].rms > 0.0 && rep.points[4].wz.value > 0.0);
    assert!(rep.get("bogie1").is_some() && rep.get("nowhere").is_none());
}
