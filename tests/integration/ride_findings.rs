//! The seeds' qualitative findings, with this model's numbers (seed-001 vehicle and the thesis
//! vehicle on ORE B176 low irregularity, 0.1–100 Hz).
//!
//! * 001 §4 / Fig. 9: the elastic track raises the RMS at the carbody centre by no more than a
//!   few percent (001: ≤ 4 %) over 10–250 km/h;
//! * 001 Fig. 6: above the bogies the elastic track dominates near the wheelset-on-track mode
//!   (43 Hz): PSD ratio elastic/rigid ≫ 1 there, ≈ 1 below 10 Hz;
//! * 001 Fig. 8: the RMS does not grow monotonically with speed (geometric filtering);
//! * 004 ch. 6: Wz at the centre and above the bogie has an interior optimum in the secondary
//!   damping ratio, which moves with speed (towards less damping at the centre at high speed).

use railvib::model::TrackModel;
use railvib::params::preset;
use railvib::ride::response::{FrequencyBand, IntegrationOptions, RandomResponse, STANDARD_POINTS};
use railvib::ride::studies::{
    build_model, damping_sweep, falling_intervals, minimum, speed_sweep, StudySettings,
};

#[test]
fn elastic_track_raises_centre_rms_by_a_few_percent_at_most() {
    let p = preset("seed001").unwrap();
    let speeds: Vec<f64> = (0..=48).map(|i| 10.0 + 5.0 * i as f64).collect();
    let s = StudySettings::ore_b176_low();
    let rows = speed_sweep(
        &p,
        &[TrackModel::Rigid, TrackModel::Elastic],
        &speeds,
        &s,
        &mut || {},
    )
    .unwrap();
    let (rig, ela) = rows.split_at(speeds.len());
    let mut max_inc = f64::NEG_INFINITY;
    let mut min_inc = f64::INFINITY;
    for (a, b) in rig.iter().zip(ela) {
        assert_eq!(a.speed_kmh, b.speed_kmh);
        let inc = b.results[0].rms / a.results[0].rms - 1.0;
        max_inc = max_inc.max(inc);
        min_inc = min_inc.min(inc);
    }
    println!("centre RMS increase elastic/rigid: {min_inc:+.4} … {max_inc:+.4}");
    assert!(max_inc <= 0.04, "max increase {max_inc}");
    assert!(
        max_inc > 0.005,
        "the elastic track should raise the centre RMS somewhat"
    );
    assert!(min_inc > -0.005, "min {min_inc}");

    // not monotonic in speed: on the rigid track the centre RMS falls by more than 20 % over
    // some interval (001 Fig. 8; here ≈ 92→145 km/h where the bending mode at 8 Hz meets the
    // bogie wheelbase filter V = 4·a_b·f ≈ 149 km/h)
    let v: Vec<f64> = rig.iter().map(|r| r.speed_kmh).collect();
    let centre: Vec<f64> = rig.iter().map(|r| r.results[0].rms).collect();
    let falls = falling_intervals(&v, &centre, 0.2);
    println!("falling intervals: {falls:?}");
    assert!(!falls.is_empty());
    assert!(falls
        .iter()
        .any(|f| f.from > 80.0 && f.to < 160.0 && f.to > 130.0));
    // above bogie 2 too
    let b2: Vec<f64> = rig.iter().map(|r| r.results[2].rms).collect();
    assert!(!falling_intervals(&v, &b2, 0.2).is_empty());
}

#[test]
fn elastic_track_dominates_above_the_bogies_near_43_hz() {
    let p = preset("seed001").unwrap();
    let s = StudySettings::ore_b176_low();
    let v = 200.0 / 3.6;
    let r = |t| {
        RandomResponse::new(
            &build_model(&p, t).unwrap(),
            &s.spectrum,
            v,
            &STANDARD_POINTS,
        )
        .unwrap()
    };
    let (rig, ela) = (r(TrackModel::Rigid), r(TrackModel::Elastic));
    let ratio = |f: f64| -> Vec<f64> {
        let (a, b) = (rig.acceleration_psd(f), ela.acceleration_psd(f));
        (0..3).map(|i| b[i] / a[i]).collect()
    };
    let r43 = ratio(43.0);
    println!("PSD ratio elastic/rigid at 43 Hz: {r43:?}");
    assert!(r43[1] > 10.0 && r43[2] > 10.0, "{r43:?}");
    // the dominant modes are hardly touched: the mean square below 10 Hz changes by < 5 %
    // (single frequencies can differ more next to a geometric-filtering notch)
    let below = IntegrationOptions::with_band(FrequencyBand::new(0.1, 10.0).unwrap());
    let (a, b) = (rig.evaluate(&below).unwrap(), ela.evaluate(&below).unwrap());
    for i in 0..3 {
        let x = (b.points[i].rms / a.points[i].rms).powi(2);
        assert!((x - 1.0).abs() < 0.05, "point {i}: mean-square ratio {x}");
    }
    // above 20 Hz the elastic track raises the mean square above the bogies severalfold
    let above = IntegrationOptions::with_band(FrequencyBand::new(20.0, 100.0).unwrap());
    let (a, b) = (rig.evaluate(&above).unwrap(), ela.evaluate(&above).unwrap());
    for i in 1..3 {
        let x = (b.points[i].rms / a.points[i].rms).powi(2);
        println!("point {i}: mean-square ratio 20–100 Hz {x:.2}");
        assert!(x > 3.0, "point {i}: {x}");
    }
}

#[test]
fn secondary_damping_has_an_interior_optimum_that_moves_with_speed() {
    let p = preset("thesis").unwrap();
    let s = StudySettings::ore_b176_low();
    let xis: Vec<f64> = (1..=30).map(|i| 0.02 * i as f64).collect();
    let speeds = [50.0, 200.0];
    let rows = damping_sweep(&p, TrackModel::Rigid, &speeds, &xis, &s, &mut || {}).unwrap();
    let mut opt = Vec::new();
    for v in speeds {
        let rs: Vec<_> = rows.iter().filter(|r| r.speed_kmh == v).collect();
        let x: Vec<f64> = rs.iter().map(|r| r.xi).collect();
        for point in [0, 1] {
            let y: Vec<f64> = rs.iter().map(|r| r.results[point].wz.value).collect();
            let m = minimum(&x, &y);
            println!(
                "{v} km/h point {point}: Wz min {:.3} at ξ_s {:.3}",
                m.y, m.x
            );
            assert!(m.interior, "{v} km/h point {point}: {m:?}");
            // a real optimum: both ends of the range are clearly worse
            assert!(y[0] > m.y + 0.02 && y[y.len() - 1] > m.y + 0.01, "{y:?}");
            opt.push(m.x);
        }
    }
    // centre: the optimum moves to less damping at 200 km/h (004: more damping worsens the
    // centre at high speed)
    assert!(
        opt[0] - opt[2] > 0.05,
        "centre optimum {} → {}",
        opt[0],
        opt[2]
    );
    // above the bogie the optimum lies above the thesis's ξ_s = 0.12 at both speeds (004:
    // raising ξ from its design value helps above the bogie irrespective of speed)
    assert!(opt[1] > 0.15 && opt[3] > 0.15, "{opt:?}");
}
