//! Eigenfrequencies against the seeds' published values (physics.md, "Reference numbers").

use railvib::linear::modes::{damped_modes, undamped_modes, Mode};
use railvib::linear::SecondOrder;
use railvib::model::{Model, TrackModel};
use railvib::params::{preset, EquipmentMount, Params};
use std::f64::consts::PI;

fn modes(p: &Params, t: TrackModel) -> Vec<Mode> {
    let m = Model::build(p, t).unwrap();
    undamped_modes(&m, &SecondOrder::assemble(&m))
}

fn with_label<'a>(modes: &'a [Mode], label: &str) -> Vec<&'a Mode> {
    modes.iter().filter(|m| m.label == label).collect()
}

fn assert_close(what: &str, got: f64, want: f64, rel: f64) {
    assert!(
        (got / want - 1.0).abs() <= rel,
        "{what}: got {got:.4} Hz, published {want} Hz (tolerance {:.1} %)",
        rel * 100.0
    );
}

#[test]
fn seed001_table2_rigid_track() {
    let p = preset("seed001").unwrap();
    let m = modes(&p, TrackModel::Rigid);
    assert_eq!(m.len(), 7);
    let bounce = with_label(&m, "carbody bounce");
    assert_eq!(bounce.len(), 1);
    assert_close("carbody bounce", bounce[0].frequency_hz, 1.17, 0.015);
    // Both bogie bounce modes (in phase / anti-phase) and both pitch modes.
    let bb = with_label(&m, "bogie bounce");
    assert_eq!(bb.len(), 2);
    for b in bb {
        assert_close("bogie bounce", b.frequency_hz, 6.65, 0.015);
    }
    let bp = with_label(&m, "bogie pitch");
    assert_eq!(bp.len(), 2);
    for b in bp {
        assert_close("bogie pitch", b.frequency_hz, 9.63, 0.015);
    }
    // 8.00 Hz in Table 2 is the uncoupled modal frequency √(k_mc/m_mc) of the given modal values.
    let f_uncoupled = (p.k_m2 / p.m_m2).sqrt() / (2.0 * PI);
    assert_close("uncoupled bending", f_uncoupled, 8.00, 0.002);
    // Coupled to the secondary suspension the bending mode is stiffer, but stays near 8 Hz.
    let bend = with_label(&m, "carbody symmetric bending");
    assert_eq!(bend.len(), 1);
    assert!(bend[0].frequency_hz > f_uncoupled && bend[0].frequency_hz < 1.03 * f_uncoupled);
}

#[test]
fn seed001_pitch_coupled_and_clamped() {
    // Table 2's 1.73 Hz is the pitch with the bogies clamped (physics.md errata):
    // √((2·2k_zc·a_c² + 2·2k_xc·h_c²)/J_c); the coupled model gives ≈ 1.53 Hz.
    let p = preset("seed001").unwrap();
    let k_pitch = 2.0 * p.k_zc * p.a_c.powi(2) + 2.0 * p.k_xc * p.h_c.powi(2);
    let clamped = (k_pitch / p.J_c).sqrt() / (2.0 * PI);
    assert_close("clamped pitch", clamped, 1.73, 0.005);
    let m = modes(&p, TrackModel::Rigid);
    let pitch = with_label(&m, "carbody pitch");
    assert_eq!(pitch.len(), 1);
    assert_close("coupled pitch", pitch[0].frequency_hz, 1.53, 0.015);
    // The clamped value is the limit of immovable bogies.
    let clamped_model = p
        .clone()
        .with_overrides(&["k_zb=1e12", "J_b=1e12", "m_b=1e12"])
        .unwrap();
    let m = modes(&clamped_model, TrackModel::Rigid);
    let pitch = with_label(&m, "carbody pitch")[0].frequency_hz;
    assert_close("pitch on clamped bogies", pitch, clamped, 1e-3);
}

#[test]
fn seed001_elastic_track_wheelset_mode_near_43_hz() {
    let p = preset("seed001").unwrap();
    let m = modes(&p, TrackModel::Elastic);
    assert_eq!(m.len(), 15);
    let ws = with_label(&m, "wheelset on track");
    assert_eq!(ws.len(), 4, "one wheelset-on-track mode per wheelset");
    for w in ws {
        assert_close("wheelset on track", w.frequency_hz, 43.0, 0.03);
    }
    // The vehicle's own modes barely move from the rigid-track values.
    let rigid = modes(&p, TrackModel::Rigid);
    for label in [
        "carbody bounce",
        "carbody pitch",
        "carbody symmetric bending",
    ] {
        let a = with_label(&m, label)[0].frequency_hz;
        let b = with_label(&rigid, label)[0].frequency_hz;
        assert!(
            (a / b - 1.0).abs() < 0.01,
            "{label}: elastic {a}, rigid {b}"
        );
    }
    // Damped: the wheelset mode keeps a track damping of the order the paper states.
    let model = Model::build(&p, TrackModel::Elastic).unwrap();
    let d = damped_modes(&model, &SecondOrder::assemble(&model));
    let wd = with_label(&d, "wheelset on track");
    assert_eq!(wd.len(), 4);
    for w in wd {
        assert!(
            w.damping_ratio > 0.03 && w.damping_ratio < 0.2,
            "ξ = {}",
            w.damping_ratio
        );
    }
}

fn seed003(eq: EquipmentMount) -> Vec<Mode> {
    let mut p = preset("seed003").unwrap();
    p.equipment = eq;
    modes(&p, TrackModel::Rigid)
}

#[test]
fn seed003_no_equipment() {
    let m = seed003(EquipmentMount::None);
    assert_close(
        "pitch",
        with_label(&m, "carbody pitch")[0].frequency_hz,
        1.52,
        0.015,
    );
    assert_close(
        "bending",
        with_label(&m, "carbody symmetric bending")[0].frequency_hz,
        10.0,
        0.015,
    );
    // 003's 1.14 Hz bounce is read off curves that include the equipment mass: without it the
    // same suspension carries 28 800 kg instead of 32 800 kg, so bounce rises by √(32.8/28.8).
    let p = preset("seed003").unwrap();
    let expected = 1.14 * ((p.m_c + p.m_e) / p.m_c).sqrt();
    assert_close(
        "bounce without equipment",
        with_label(&m, "carbody bounce")[0].frequency_hz,
        expected,
        0.01,
    );
}

#[test]
fn seed003_rigid_equipment() {
    let m = seed003(EquipmentMount::Rigid);
    assert_eq!(m.len(), 7);
    assert_close(
        "bounce",
        with_label(&m, "carbody bounce")[0].frequency_hz,
        1.14,
        0.01,
    );
    assert_close(
        "pitch",
        with_label(&m, "carbody pitch")[0].frequency_hz,
        1.52,
        0.015,
    );
    assert_close(
        "bending",
        with_label(&m, "carbody symmetric bending")[0].frequency_hz,
        9.3,
        0.015,
    );
}

#[test]
fn seed003_elastic_equipment() {
    let m = seed003(EquipmentMount::Elastic);
    assert_eq!(m.len(), 9);
    assert_close(
        "bounce",
        with_label(&m, "carbody bounce")[0].frequency_hz,
        1.14,
        0.01,
    );
    assert_close(
        "pitch",
        with_label(&m, "carbody pitch")[0].frequency_hz,
        1.52,
        0.015,
    );
    // In-phase (equipment-dominated) and anti-phase (bending-dominated) pair.
    let low = with_label(&m, "equipment bounce");
    assert_eq!(low.len(), 1);
    assert_close("in-phase bending", low[0].frequency_hz, 7.64, 0.005);
    let high = with_label(&m, "carbody symmetric bending");
    assert_eq!(high.len(), 1);
    assert_close("anti-phase bending", high[0].frequency_hz, 11.44, 0.005);
    // In phase / anti-phase: the sign of z_e relative to T_2's deflection at the centre.
    let phase = |mode: &Mode| {
        let get = |n: &str| mode.shape.iter().find(|(k, _)| k == n).unwrap().1.re;
        get("z_e") * get("T_2") * 1.237 // X_2(L/2) > 0 for the seeds' normalisation
    };
    assert!(
        phase(low[0]) > 0.0,
        "7.64 Hz: equipment and carbody in phase"
    );
    assert!(
        phase(high[0]) < 0.0,
        "11.44 Hz: equipment and carbody in anti-phase"
    );
}

#[test]
fn damped_and_undamped_agree_for_light_damping() {
    // With damping scaled down 1000×, damped frequencies tend to the undamped ones.
    let p = preset("seed001").unwrap();
    let model = Model::build(&p, TrackModel::Elastic).unwrap();
    let mut sys = SecondOrder::assemble(&model);
    sys.c *= 1e-3;
    let d = damped_modes(&model, &sys);
    let u = undamped_modes(&model, &sys);
    assert_eq!(d.len(), u.len());
    for (a, b) in d.iter().zip(&u) {
        assert!(
            (a.frequency_hz / b.frequency_hz - 1.0).abs() < 1e-5,
            "{} vs {}",
            a.frequency_hz,
            b.frequency_hz
        );
        assert_eq!(a.label, b.label);
    }
}
