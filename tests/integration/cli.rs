//! The command line as a user runs it: tables, JSON, errors.

use crate::common;
use common::railvib;

#[test]
fn modes_json_is_sorted_and_labelled() {
    let (ok, out, err) = railvib(&["modes", "--json", "--undamped"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let modes = v.as_array().unwrap();
    assert_eq!(modes.len(), 7);
    let f: Vec<f64> = modes
        .iter()
        .map(|m| m["frequency_hz"].as_f64().unwrap())
        .collect();
    assert!(f.windows(2).all(|w| w[0] <= w[1]));
    assert_eq!(modes[0]["label"], "carbody bounce");
    assert!((f[0] - 1.17).abs() < 0.02);
    for m in modes {
        assert_eq!(m["damping_ratio"].as_f64().unwrap(), 0.0);
    }
}

#[test]
fn damped_modes_table_for_elastic_track() {
    let (ok, out, err) = railvib(&["modes", "--track", "elastic"]);
    assert!(ok, "{err}");
    assert!(out.contains("15 DOF"), "{out}");
    assert!(out.contains("wheelset on track"), "{out}");
}

#[test]
fn frf_json_shape_and_values() {
    let (ok, out, err) = railvib(&[
        "frf",
        "--speed-kmh",
        "200",
        "--freq-hz",
        "0.01,1,8",
        "--json",
        "--track",
        "elastic",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in ["centre", "bogie1", "bogie2"] {
        let a = v[key].as_array().unwrap();
        assert_eq!(a.len(), 3);
        // At 0.01 Hz the carbody follows the track: |H| = ω².
        let w2 = (2.0 * std::f64::consts::PI * 0.01_f64).powi(2);
        assert!((a[0].as_f64().unwrap() / w2 - 1.0).abs() < 1e-3, "{key}");
    }
    assert_eq!(v["frequency_hz"][2], 8.0);
}

#[test]
fn frf_with_coordinate_and_point() {
    let (ok, out, err) = railvib(&[
        "frf",
        "--freq-hz",
        "1,2",
        "--coordinate",
        "z_b1",
        "--point",
        "13.2",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    // x = 13.2 m is the centre of the 26.4 m carbody.
    assert_eq!(v["point"]["magnitude"], v["centre"]);
    assert_eq!(v["coordinate"]["name"], "z_b1");
    let (ok, _, err) = railvib(&["frf", "--coordinate", "z_w1"]);
    assert!(!ok && err.contains("no coordinate 'z_w1'"), "{err}");
}

#[test]
fn invalid_parameters_are_reported_not_panicked() {
    let (ok, out, err) = railvib(&["modes", "--param", "m_c=-5"]);
    assert!(!ok);
    assert!(out.is_empty());
    assert!(err.contains("invalid parameter m_c = -5"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let (ok, _, err) = railvib(&["modes", "--track", "floating"]);
    assert!(
        !ok && err.contains("unknown track model 'floating'"),
        "{err}"
    );
    let (ok, _, err) = railvib(&["frf", "--freq-hz", "1,x"]);
    assert!(!ok && err.contains("'x' is not a number"), "{err}");
}

#[test]
fn preset_and_equipment_selection() {
    let (ok, out, err) = railvib(&["modes", "--preset", "seed003", "--undamped", "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        v.as_array().unwrap().len(),
        9,
        "seed003 carries elastically mounted equipment"
    );
    let (ok, out, _) = railvib(&[
        "modes",
        "--preset",
        "seed003",
        "--equipment",
        "none",
        "--json",
    ]);
    assert!(ok);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 7);
}

#[test]
fn params_table_lists_every_parameter() {
    let (ok, out, _) = railvib(&["params", "--json", "--preset", "seed002"]);
    assert!(ok);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let rows = v["params"].as_array().unwrap();
    assert_eq!(rows.len(), railvib::params::PARAMS.len());
    let jc = rows.iter().find(|r| r["name"] == "J_c").unwrap();
    assert_eq!(jc["value"], 1_963_840.0);
}
