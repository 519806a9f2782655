//! Invalid parameters give a clear error naming the parameter and the value, never a panic.

use railvib::model::{Model, TrackModel};
use railvib::params::{preset, ParamError, Params, PARAMS};

fn rejects(overrides: &[&str], name: &str, value_text: &str) {
    let err = preset("seed001")
        .unwrap()
        .with_overrides(overrides)
        .unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains(name), "'{msg}' should name {name}");
    assert!(
        msg.contains(value_text),
        "'{msg}' should show the value {value_text}"
    );
}

#[test]
fn non_positive_masses_inertias_lengths_stiffnesses() {
    rejects(&["m_c=0"], "m_c", "0");
    rejects(&["m_b=-3200"], "m_b", "-3200");
    rejects(&["J_c=-1"], "J_c", "-1");
    rejects(&["J_b=0"], "J_b", "0");
    rejects(&["l_c=0"], "l_c", "0");
    rejects(&["a_b=-1.28"], "a_b", "-1.28");
    rejects(&["k_zc=0"], "k_zc", "0");
    rejects(&["k_zb=-2"], "k_zb", "-2");
    rejects(&["EI=0"], "EI", "0");
    rejects(&["k_H=-1"], "k_H", "-1");
}

#[test]
fn negative_damping() {
    rejects(&["c_zb=-1"], "c_zb", "-1");
    rejects(&["c_zc=-0.5"], "c_zc", "-0.5");
    rejects(&["xi_c=-0.01"], "xi_c", "-0.01");
    // Zero damping is legal (the seeds' "undamped system").
    assert!(preset("seed001")
        .unwrap()
        .with_overrides(&["c_zb=0", "c_zc=0"])
        .is_ok());
}

#[test]
fn geometry_that_does_not_fit() {
    // a_c ≥ l_c/2: the bogies would be beyond the carbody ends.
    rejects(&["a_c=13.2"], "a_c", "13.2");
    // a_b ≥ a_c: the two bogies' wheelsets would overlap.
    rejects(&["a_b=9.5"], "a_b", "9.5");
    // Equipment mounts off the carbody.
    rejects(&["equipment=elastic", "x_e=12.9"], "x_e", "12.9");
}

#[test]
fn nan_and_infinity() {
    rejects(&["m_c=NaN"], "m_c", "NaN");
    rejects(&["k_zc=inf"], "k_zc", "inf");
    rejects(&["h_c=-inf"], "h_c", "-inf");
}

#[test]
fn every_real_parameter_rejects_nan() {
    for info in PARAMS {
        let mut p = Params::default();
        info.set(&mut p, f64::NAN);
        match p.validate() {
            Err(ParamError::Invalid { name, .. }) => assert_eq!(name, info.name),
            other => panic!("{}: {other:?}", info.name),
        }
        // Model::build validates too: no panic, the same error.
        assert!(Model::build(&p, TrackModel::Elastic).is_err());
    }
}

#[test]
fn unknown_names_and_bad_syntax() {
    let p = preset("seed001").unwrap();
    let e = p
        .clone()
        .with_overrides(&["m_x=1"])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("unknown parameter 'm_x'") && e.contains("m_c"),
        "{e}"
    );
    let e = p.clone().with_overrides(&["m_c"]).unwrap_err().to_string();
    assert!(e.contains("NAME=VALUE"), "{e}");
    let e = p
        .clone()
        .with_overrides(&["m_c=heavy"])
        .unwrap_err()
        .to_string();
    assert!(e.contains("m_c") && e.contains("heavy"), "{e}");
    let e = p
        .with_overrides(&["bending_modes=3"])
        .unwrap_err()
        .to_string();
    assert!(e.contains("bending_modes") && e.contains('3'), "{e}");
    assert!(preset("seed999")
        .unwrap_err()
        .to_string()
        .contains("seed001"));
    assert!(TrackModel::from_name("soft").is_err());
}

#[test]
fn parameter_files_toml_and_json() {
    // A preset plus overrides, in TOML.
    let p = Params::from_file_text(
        "preset = \"seed003\"\nm_e = 3000.0\nequipment = \"rigid\"\n",
        false,
    )
    .unwrap();
    assert_eq!(p.m_e, 3000.0);
    assert_eq!(p.m_c, 28_800.0);
    assert_eq!(p.equipment, railvib::params::EquipmentMount::Rigid);
    // A complete set in JSON round-trips.
    let full = serde_json::to_string(&preset("thesis").unwrap()).unwrap();
    assert_eq!(
        Params::from_file_text(&full, true).unwrap(),
        preset("thesis").unwrap()
    );
    // Invalid values in a file are caught with the name.
    let e = Params::from_file_text("preset = \"seed001\"\nc_zr = -4.0\n", false).unwrap_err();
    assert!(e.to_string().contains("c_zr"), "{e}");
    // Unknown fields are refused, not ignored.
    let e = Params::from_file_text("preset = \"seed001\"\nk_zcc = 1.0\n", false).unwrap_err();
    assert!(e.to_string().contains("k_zcc"), "{e}");
    // Incomplete sets without a preset are refused.
    assert!(Params::from_file_text("m_c = 1.0\n", false).is_err());
    // Broken syntax is an error, not a panic.
    assert!(Params::from_file_text("m_c = = 1", false).is_err());
    assert!(Params::from_file_text("{\"m_c\": }", true).is_err());
}
