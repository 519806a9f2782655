//! The symmetric/antisymmetric decomposition (000 Table 2, eq 14) reproduces the full model.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use railvib::linear::frf::{coordinate_response, Excitation, Frf};
use railvib::linear::symmetry::{Decomposition, Part};
use railvib::linear::SecondOrder;
use railvib::model::{Model, TrackModel};
use railvib::params::{preset, EquipmentMount};

/// Damped eigenvalues (upper half plane and real), sorted by modulus then imaginary part.
fn eigenvalues(s: &SecondOrder) -> Vec<Complex64> {
    let n = s.dof();
    if n == 0 {
        return vec![];
    }
    let minv = s.m.clone().try_inverse().unwrap();
    let mut a = DMatrix::<f64>::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).fill_with_identity();
    a.view_mut((n, 0), (n, n)).copy_from(&(-&minv * &s.k));
    a.view_mut((n, n), (n, n)).copy_from(&(-&minv * &s.c));
    let mut e: Vec<Complex64> = a.complex_eigenvalues().iter().copied().collect();
    e.sort_by(|x, y| x.norm().total_cmp(&y.norm()).then(x.im.total_cmp(&y.im)));
    e
}

fn cases() -> Vec<(&'static str, Model)> {
    let p1 = preset("seed001").unwrap();
    let p2 = preset("seed002").unwrap();
    let p3 = preset("seed003").unwrap();
    let mut p3r = p3.clone();
    p3r.equipment = EquipmentMount::Rigid;
    let two = p1.clone().with_overrides(&["bending_modes=2"]).unwrap();
    vec![
        ("001 rigid", Model::build(&p1, TrackModel::Rigid).unwrap()),
        (
            "001 elastic, two bending modes",
            Model::build(&two, TrackModel::Elastic).unwrap(),
        ),
        (
            "002 extended rigid",
            Model::build(&p2, TrackModel::ExtendedRigid).unwrap(),
        ),
        (
            "002 extended elastic",
            Model::build(&p2, TrackModel::ExtendedElastic).unwrap(),
        ),
        (
            "003 elastic equipment",
            Model::build(&p3, TrackModel::Rigid).unwrap(),
        ),
        (
            "003 rigid equipment",
            Model::build(&p3r, TrackModel::Elastic).unwrap(),
        ),
    ]
}

#[test]
fn part_sizes_follow_the_seeds() {
    let p2 = preset("seed002").unwrap();
    let d = Decomposition::new(&Model::build(&p2, TrackModel::ExtendedRigid).unwrap()).unwrap();
    // 000: 18 equations → two independent systems of 8, plus 2 relative-longitudinal ones.
    assert_eq!(
        (d.symmetric.dof(), d.antisymmetric.dof(), d.decoupled.dof()),
        (8, 8, 2)
    );
    let d = Decomposition::new(&Model::build(&p2, TrackModel::ExtendedElastic).unwrap()).unwrap();
    // 002: 22 → 10 + 10 + 2.
    assert_eq!(
        (d.symmetric.dof(), d.antisymmetric.dof(), d.decoupled.dof()),
        (10, 10, 2)
    );
    let p1 = preset("seed001").unwrap();
    let d = Decomposition::new(&Model::build(&p1, TrackModel::Rigid).unwrap()).unwrap();
    assert_eq!(
        (d.symmetric.dof(), d.antisymmetric.dof(), d.decoupled.dof()),
        (4, 3, 0)
    );
    // 000 Table 2 symmetric set starts with carbody bounce and symmetric bending.
    let names: Vec<&str> = d
        .indices(Part::Symmetric)
        .iter()
        .map(|&i| d.coords[i].name.as_str())
        .collect();
    assert_eq!(
        names,
        ["z_c", "T_2", "(z_b1 + z_b2)/2", "(theta_b1 - theta_b2)/2"]
    );
}

#[test]
fn subsystem_eigenvalues_together_equal_the_full_models() {
    for (name, model) in cases() {
        let d = Decomposition::new(&model).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(d.coupling < 1e-12, "{name}: coupling {}", d.coupling);
        let full = eigenvalues(&SecondOrder::assemble(&model));
        let mut parts: Vec<Complex64> = [&d.symmetric, &d.antisymmetric, &d.decoupled]
            .iter()
            .flat_map(|s| eigenvalues(s))
            .collect();
        parts.sort_by(|x, y| x.norm().total_cmp(&y.norm()).then(x.im.total_cmp(&y.im)));
        assert_eq!(full.len(), parts.len(), "{name}");
        for (a, b) in full.iter().zip(&parts) {
            assert!(
                (a - b).norm() <= 1e-9 * a.norm().max(1e-6),
                "{name}: full {a} vs parts {b}"
            );
        }
    }
}

#[test]
fn recombined_frequency_response_equals_the_full_models() {
    for (name, model) in cases() {
        let d = Decomposition::new(&model).unwrap();
        let full = Frf::new(&model);
        let s = model.params.wheelset_positions();
        for v_kmh in [60.0, 220.0] {
            let exc = Excitation::Track { speed: v_kmh / 3.6 };
            for f in [0.8, 1.5, 6.0, 8.3, 11.0, 43.0] {
                let w = 2.0 * std::f64::consts::PI * f;
                let u = exc.amplitudes(w, &s);
                let uv = DVector::from_row_slice(&u);
                // η' = W_η η: the four excitation modes of 000 eq 14.
                let eta_p = d
                    .t_eta
                    .clone()
                    .try_inverse()
                    .unwrap()
                    .map(|x| Complex64::new(x, 0.0))
                    * uv;
                let ps = coordinate_response(
                    &d.symmetric,
                    w,
                    &[eta_p[0], eta_p[1], 0.0.into(), 0.0.into()],
                )
                .unwrap();
                let pa = coordinate_response(
                    &d.antisymmetric,
                    w,
                    &[eta_p[2], eta_p[3], 0.0.into(), 0.0.into()],
                )
                .unwrap();
                let mut p = DVector::from_element(model.dof(), Complex64::new(0.0, 0.0));
                for (k, &i) in d.indices(Part::Symmetric).iter().enumerate() {
                    p[i] = ps[k];
                }
                for (k, &i) in d.indices(Part::Antisymmetric).iter().enumerate() {
                    p[i] = pa[k];
                }
                let q = d.t.map(|x| Complex64::new(x, 0.0)) * p;
                let q_full = full.coordinates(f, exc).unwrap();
                let scale = q_full.norm();
                assert!(
                    (&q - &q_full).norm() <= 1e-9 * scale,
                    "{name} {v_kmh} km/h {f} Hz"
                );
            }
        }
    }
}

#[test]
fn symmetric_excitation_excites_no_antisymmetric_coordinate() {
    for (name, model) in cases() {
        let d = Decomposition::new(&model).unwrap();
        let frf = Frf::new(&model);
        // η₁⁺ = 1, η₂⁺ = 0.3i, no antisymmetric part.
        let eta = &d.t_eta * DVector::from_row_slice(&[1.0, 0.0, 0.0, 0.0]);
        let eta2 = &d.t_eta * DVector::from_row_slice(&[0.0, 1.0, 0.0, 0.0]);
        let u: [Complex64; 4] = std::array::from_fn(|j| Complex64::new(eta[j], 0.3 * eta2[j]));
        let w_inv = d.t.clone().try_inverse().unwrap();
        for f in [1.0, 7.7, 9.6, 30.0] {
            let q = frf.coordinates(f, Excitation::Custom(u)).unwrap();
            let p = w_inv.map(|x| Complex64::new(x, 0.0)) * &q;
            let sym: f64 = d
                .indices(Part::Symmetric)
                .iter()
                .map(|&i| p[i].norm())
                .fold(0.0, f64::max);
            for i in d
                .indices(Part::Antisymmetric)
                .into_iter()
                .chain(d.indices(Part::Decoupled))
            {
                assert!(
                    p[i].norm() <= 1e-12 * sym,
                    "{name} {f} Hz: {} = {}",
                    d.coords[i].name,
                    p[i]
                );
            }
            // And the carbody pitch, a physical antisymmetric coordinate, is at rest.
            let ip = model.index(railvib::model::Coord::CarbodyPitch).unwrap();
            assert!(q[ip].norm() <= 1e-12 * sym);
        }
    }
}

#[test]
fn an_asymmetric_vehicle_is_reported() {
    let p = preset("seed003")
        .unwrap()
        .with_overrides(&["x_e=3.0"])
        .unwrap();
    let m = Model::build(&p, TrackModel::Rigid).unwrap();
    let e = Decomposition::new(&m).unwrap_err().to_string();
    assert!(e.contains("not fore-aft symmetric"), "{e}");
    assert!(m.mirror().is_none());
}

#[test]
fn extended_frequencies_reduce_to_the_vertical_models_without_longitudinal_links() {
    // 002's 22-DOF model with the longitudinal elements removed (k_xc, k_xb, k_θc and their
    // dampers) is the 15-DOF elastic-track model plus T_3 plus six free longitudinal bodies
    // (zero frequency). The 15-DOF model here carries T_3 too (bending_modes = 2).
    let p = preset("seed002")
        .unwrap()
        .with_overrides(&["k_xc=0", "c_xc=0", "k_thc=0", "c_thc=0", "k_xb=0", "c_xb=0"])
        .unwrap();
    let undamped = |m: &Model| -> Vec<f64> {
        railvib::linear::modes::undamped_modes(m, &SecondOrder::assemble(m))
            .iter()
            .map(|m| m.frequency_hz)
            .collect()
    };
    let ext = undamped(&Model::build(&p, TrackModel::ExtendedElastic).unwrap());
    let vertical = undamped(&Model::build(&p, TrackModel::Elastic).unwrap());
    assert_eq!(ext.len(), 22);
    assert_eq!(vertical.len(), 16);
    let zeros = ext.iter().filter(|f| **f < 0.05).count();
    assert_eq!(zeros, 6, "x_b1, x_b2, x_w1..4 are free: {ext:?}");
    let rest: Vec<f64> = ext.iter().copied().filter(|f| *f >= 0.05).collect();
    for (a, b) in rest.iter().zip(&vertical) {
        assert!(
            (a / b - 1.0).abs() < 1e-8,
            "extended {a} Hz vs vertical {b} Hz"
        );
    }
    // On the rigid track the extended model keeps its Hertz contact: with a very stiff contact
    // and light wheelsets its vehicle modes are the 7(+1)-DOF model's.
    let q = p.clone().with_overrides(&["k_H=3e11", "m_w=1e-2"]).unwrap();
    let ext = undamped(&Model::build(&q, TrackModel::ExtendedRigid).unwrap());
    let rigid = undamped(&Model::build(&q, TrackModel::Rigid).unwrap());
    let vehicle: Vec<f64> = ext
        .iter()
        .copied()
        .filter(|f| *f >= 0.05 && *f < 1e3)
        .collect();
    assert_eq!(vehicle.len(), rigid.len(), "{ext:?}");
    for (a, b) in vehicle.iter().zip(&rigid) {
        assert!(
            (a / b - 1.0).abs() < 1e-4,
            "extended-rigid {a} Hz vs rigid {b} Hz"
        );
    }
}
