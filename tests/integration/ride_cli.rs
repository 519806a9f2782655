//! `railvib ride` and `railvib study` as a user runs them.

use crate::common;
use common::railvib;

#[test]
fn ride_json_follows_the_interface() {
    let (ok, out, err) = railvib(&[
        "ride",
        "--speed-kmh",
        "200",
        "--spectrum",
        "ore-b176-low",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in ["rms", "wz", "nmv_z", "wk_rms"] {
        for p in ["centre", "bogie1", "bogie2"] {
            let x = v[key][p]
                .as_f64()
                .unwrap_or_else(|| panic!("{key}.{p}: {out}"));
            assert!(x.is_finite() && x > 0.0);
        }
    }
    // Wz = 4.42·a^0.3 needs the B-weighted RMS, which is below the plain one here
    let rms = v["rms"]["centre"].as_f64().unwrap();
    assert!((0.03..0.3).contains(&rms), "{rms}");
    assert!(v["labels"]["wz"]["centre"].is_string());
    assert_eq!(v["integration"]["converged"], true);
}

#[test]
fn ride_table_csv_plot_band_and_errors() {
    let dir = std::env::temp_dir().join(format!("railvib-ride-cli-{}", std::process::id()));
    let csv = dir.join("psd.csv");
    let svg = dir.join("psd.svg");
    let (ok, out, err) = railvib(&[
        "ride",
        "--speed-kmh",
        "120",
        "--spectrum",
        "fra-5",
        "--track",
        "elastic",
        "--band-hz",
        "0.5,80",
        "--point",
        "3.0",
        "--psd-csv",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
        "--grid-points",
        "200",
    ]);
    assert!(ok, "{err}");
    assert!(
        out.contains("Wz") && out.contains("N_MV,z") && out.contains("x=3"),
        "{out}"
    );
    assert!(out.contains("15 DOF"), "{out}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(lines[0], "frequency_hz,track_psd,centre,bogie1,bogie2,x=3");
    assert_eq!(lines.len(), 201);
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(svg_text.starts_with("<svg") && svg_text.contains("frequency f [Hz]"));
    let _ = std::fs::remove_dir_all(&dir);
    // errors are named
    let (ok, _, err) = railvib(&["ride", "--spectrum", "ore-b176-medium"]);
    assert!(!ok && err.contains("unknown track spectrum"), "{err}");
    let (ok, _, err) = railvib(&["ride", "--band-hz", "10,1"]);
    assert!(!ok && err.contains("band"), "{err}");
    let (ok, _, err) = railvib(&["ride", "--speed-kmh", "0"]);
    assert!(!ok && err.contains("speed"), "{err}");
}

#[test]
fn study_writes_csv_and_svg() {
    let dir = std::env::temp_dir().join(format!("railvib-study-cli-{}", std::process::id()));
    let (ok, out, err) = railvib(&[
        "study",
        "psd",
        "--out",
        dir.to_str().unwrap(),
        "--speed-kmh",
        "80,160",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["study"], "psd");
    for f in ["psd.csv", "psd.svg"] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let csv = std::fs::read_to_string(dir.join("psd.csv")).unwrap();
    assert!(csv.contains("centre_80kmh") && csv.contains("bogie2_160kmh"));
    // no progress bar on a non-terminal stderr
    assert!(!err.contains('['), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
    let (ok, _, err) = railvib(&["study", "nonsense"]);
    assert!(!ok && err.contains("invalid value"), "{err}");
}
