//! End-to-end tests of the importer against a small C FMU
//! (tests/mock_fmu/mock.c) that is compiled and zipped at test time.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use fmi_harness::{
    simulate, simulate_with_input_fn, Fmu, HarnessError, InputTable, SimulationOptions,
    SimulationResult, StartValue, Status, StatusKind,
};

const XML: &str = include_str!("mock_fmu/modelDescription.xml");
const GUID: &str = "{5a1f3c1e-mock-4d2b-9c3a-harness00001}";

/// Puts the mock FMU's binary at `out`: `build.rs` compiled `mock.c` with the target's C
/// compiler (mingw-w64 when the suite is cross-compiled for Windows and run under Wine, where
/// the test programs cannot start the Linux compiler), once per set of `extra` defines.
fn compile(out: &Path, extra: &[&str]) {
    let name = match extra {
        [] => "mock",
        ["-DOMIT_CANCEL_STEP"] => "mock_no_cancel_step",
        other => panic!("build.rs compiles no mock FMU with {other:?}"),
    };
    let built = Path::new(env!("MOCK_FMU_DIR")).join(format!(
        "{name}.{}",
        fmi_harness::shared_library_extension()
    ));
    std::fs::copy(&built, out)
        .unwrap_or_else(|e| panic!("cannot copy {} to {}: {e}", built.display(), out.display()));
}

/// Lays out an unpacked FMU in `dir`.
fn unpacked(dir: &Path, xml: &str, extra: &[&str]) {
    let bin = dir.join("binaries").join(fmi_harness::platform_folder());
    std::fs::create_dir_all(&bin).unwrap();
    std::fs::create_dir_all(dir.join("resources")).unwrap();
    std::fs::write(dir.join("resources/data.txt"), "resource\n").unwrap();
    std::fs::write(dir.join("modelDescription.xml"), xml).unwrap();
    compile(
        &bin.join(format!("Mock.{}", fmi_harness::shared_library_extension())),
        extra,
    );
}

/// Zips an unpacked FMU directory.
fn zip_dir(dir: &Path, out: &Path, extra_entry: Option<&str>) {
    let mut w = zip::ZipWriter::new(std::fs::File::create(out).unwrap());
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let rel = p
                .strip_prefix(dir)
                .unwrap()
                .to_str()
                .unwrap()
                .replace('\\', "/");
            if p.is_dir() {
                w.add_directory(rel, opts).unwrap();
                stack.push(p);
            } else {
                w.start_file(rel, opts).unwrap();
                w.write_all(&std::fs::read(&p).unwrap()).unwrap();
            }
        }
    }
    if let Some(name) = extra_entry {
        w.start_file(name, opts).unwrap();
        w.write_all(b"evil").unwrap();
    }
    w.finish().unwrap();
}

fn work_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("fmi-harness-mock")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Path of the mock .fmu (built once per test run).
fn mock_path() -> &'static Path {
    static P: OnceLock<PathBuf> = OnceLock::new();
    P.get_or_init(|| {
        let d = work_dir("main");
        let u = d.join("unpacked");
        unpacked(&u, XML, &[]);
        let fmu = d.join("Mock.fmu");
        zip_dir(&u, &fmu, None);
        fmu
    })
}

fn mock() -> Fmu {
    Fmu::open(mock_path()).expect("open mock FMU")
}

fn init(fmu: &Fmu, name: &str) -> fmi_harness::Instance {
    let inst = fmu.instantiate(name, true).unwrap();
    assert_eq!(inst.setup_experiment(None, 0.0, Some(1.0)), Status::Ok);
    assert_eq!(inst.enter_initialization_mode(), Status::Ok);
    assert_eq!(inst.exit_initialization_mode(), Status::Ok);
    inst
}

#[test]
fn opens_and_reports_metadata() {
    let fmu = mock();
    assert_eq!(fmu.version(), "2.0");
    assert_eq!(fmu.types_platform(), "default");
    let md = fmu.model_description();
    assert_eq!(md.guid, GUID);
    assert_eq!(fmu.vr("y").unwrap(), 3);
    assert!(fmu.unpack_dir().join("resources/data.txt").is_file());
    assert!(fmu.resource_uri().starts_with("file:///"));
    assert!(fmu.resource_uri().ends_with("/resources"));
    assert!(matches!(
        fmu.vr("nope"),
        Err(HarnessError::UnknownVariable(_))
    ));
}

#[test]
fn instantiate_passes_guid_uri_and_formats_log_messages() {
    let fmu = mock();
    let inst = fmu.instantiate("inst A", true).unwrap();
    let log = inst.log();
    assert_eq!(log.len(), 1, "{log:?}");
    assert_eq!(log[0].status, Status::Ok);
    assert_eq!(log[0].category, "logAll");
    assert_eq!(
        log[0].message,
        format!(
            "instantiated inst A, resources at {}, 100% done, pi=3.142",
            fmu.resource_uri()
        )
    );
    assert_eq!(
        inst.get_string(&[1]).unwrap(),
        vec![fmu.resource_uri().to_string()]
    );
    assert_eq!(inst.take_log().len(), 1);
    assert!(inst.log().is_empty());

    // Without loggingOn the mock logs nothing at instantiation.
    let quiet = fmu.instantiate("quiet", false).unwrap();
    assert!(quiet.log().is_empty());
    assert_eq!(fmu.live_instances(), 2);
    drop(inst);
    drop(quiet);
    assert_eq!(fmu.live_instances(), 0);
}

#[test]
fn wrong_guid_is_an_error_carrying_the_log() {
    let fmu = mock();
    match fmu.instantiate_with_guid("bad", "{not-the-guid}", false) {
        Err(HarnessError::InstantiateFailed { log }) => {
            assert_eq!(log.len(), 1);
            assert_eq!(log[0].status, Status::Error);
            assert_eq!(log[0].category, "logStatusError");
            assert!(
                log[0].message.contains("wrong GUID {not-the-guid}"),
                "{}",
                log[0].message
            );
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(fmu.live_instances(), 0);
    assert!(matches!(
        fmu.instantiate("nul\0name", false),
        Err(HarnessError::InvalidArgument(_))
    ));
}

#[test]
fn long_messages_use_the_heap_path_of_the_shim() {
    let fmu = mock();
    let inst = fmu.instantiate("long", false).unwrap();
    let label = "x".repeat(1500);
    assert_eq!(inst.set_string(&[0], &[&label]), Status::Ok);
    let log = inst.take_log();
    assert_eq!(log.len(), 1);
    assert_eq!(
        log[0].message,
        format!("label set to <{label}> (1500 chars)")
    );
    assert_eq!(inst.get_string(&[0]).unwrap(), vec![label]);
    assert_eq!(inst.set_string(&[0], &["a\0b"]), Status::Error);
    assert_eq!(inst.take_log()[0].category, "fmi-harness");
}

#[test]
fn manual_sequence_getters_setters_and_status() {
    let fmu = mock();
    let inst = fmu.instantiate("manual", false).unwrap();
    assert_eq!(inst.set_real(&[2, 5], &[2.0, 1.0]), Status::Ok); // k, x0
    assert_eq!(inst.set_integer(&[1], &[7]), Status::Ok);
    assert_eq!(inst.set_boolean(&[0], &[true]), Status::Ok);
    assert_eq!(
        inst.set_debug_logging(true, &["logAll", "logStatusError"]),
        Status::Ok
    );
    let msgs: Vec<_> = inst.take_log().into_iter().map(|r| r.message).collect();
    assert_eq!(
        msgs,
        [
            "category logAll enabled",
            "category logStatusError enabled",
            "debug logging on with 2 categories"
        ]
    );
    assert_eq!(inst.set_debug_logging(false, &[]), Status::Ok);
    assert_eq!(
        inst.take_log()[0].message,
        "debug logging off with 0 categories"
    );
    assert_eq!(inst.setup_experiment(Some(1e-6), 0.0, None), Status::Ok);
    assert_eq!(inst.enter_initialization_mode(), Status::Ok);
    assert_eq!(inst.exit_initialization_mode(), Status::Ok);
    assert_eq!(inst.get_real(&[1, 2]).unwrap(), vec![1.0, 2.0]);
    assert_eq!(inst.get_integer(&[1]).unwrap(), vec![7]);
    assert_eq!(inst.get_boolean(&[0, 1]).unwrap(), vec![true, true]);

    // k is fixed after initialisation: the FMU refuses.
    assert_eq!(inst.set_real(&[2], &[3.0]), Status::Error);
    assert!(inst.take_log()[0].message.contains("fixed"));

    assert_eq!(inst.set_real(&[0], &[1.0]), Status::Ok);
    assert_eq!(inst.do_step(0.0, 0.5, true), Status::Ok);
    let x = inst.get_real(&[1]).unwrap()[0];
    let exact = 0.5 + (1.0 - 0.5) * (-2.0f64 * 0.5).exp();
    assert!((x - exact).abs() < 1e-9, "{x} vs {exact}");
    let mut buf = [0.0; 2];
    assert_eq!(inst.get_real_into(&[3, 4], &mut buf), Status::Ok);
    assert_eq!(buf, [2.0 + x, 0.5]);
    assert_eq!(inst.get_integer(&[0]).unwrap(), vec![1]);

    let dx = inst.get_real_output_derivatives(&[1], &[1]).unwrap()[0];
    assert!((dx - (-2.0 * x + 1.0)).abs() < 1e-12);
    assert!(matches!(
        inst.get_real_output_derivatives(&[1], &[2]),
        Err(HarnessError::InvalidArgument(_))
    ));
    let dd = inst
        .get_directional_derivative(&[3], &[0, 1], &[1.0, 10.0])
        .unwrap();
    assert_eq!(dd, vec![2.0 + 10.0]);

    assert_eq!(
        inst.get_status(StatusKind::DoStepStatus).unwrap(),
        Status::Ok
    );
    assert_eq!(
        inst.get_real_status(StatusKind::LastSuccessfulTime)
            .unwrap(),
        0.5
    );
    assert!(!inst.get_boolean_status(StatusKind::Terminated).unwrap());
    let e = inst
        .get_integer_status(StatusKind::DoStepStatus)
        .unwrap_err();
    assert_eq!(e.status(), Some(Status::Discard));
    assert_eq!(
        inst.get_string_status(StatusKind::PendingStatus)
            .unwrap_err()
            .status(),
        Some(Status::Discard)
    );
    assert_eq!(inst.cancel_step(), Status::Error);

    assert_eq!(inst.terminate(), Status::Ok);
    assert!(inst.get_boolean_status(StatusKind::Terminated).unwrap());
    assert_eq!(inst.reset(), Status::Ok);
    assert_eq!(inst.get_real(&[2]).unwrap(), vec![1.0]);
}

#[test]
fn harness_rejects_bad_arguments_without_calling_the_fmu() {
    let fmu = mock();
    let inst = init(&fmu, "args");
    inst.take_log();
    assert_eq!(inst.set_real(&[0, 1], &[1.0]), Status::Error);
    let mut out = [0.0; 1];
    assert_eq!(inst.get_real_into(&[0, 1], &mut out), Status::Error);
    assert_eq!(
        inst.set_real_input_derivatives(&[0], &[0], &[1.0]),
        Status::Error
    );
    assert_eq!(
        inst.set_real_input_derivatives(&[0], &[1, 1], &[1.0]),
        Status::Error
    );
    let log = inst.take_log();
    assert_eq!(log.len(), 4);
    assert!(log
        .iter()
        .all(|r| r.category == "fmi-harness" && r.status == Status::Error));
    assert!(
        log[0].message.starts_with("fmi2SetReal not called"),
        "{}",
        log[0].message
    );
    // get_real with an FMU error yields an Fmi error with the log attached.
    let e = inst.get_real(&[99]).unwrap_err();
    assert_eq!(e.status(), Some(Status::Error));
    assert!(e
        .log()
        .unwrap()
        .iter()
        .any(|r| r.message.contains("bad vr 99")));
    assert!(
        e.to_string().contains("fmi2GetReal returned fmi2Error"),
        "{e}"
    );
}

#[test]
fn raw_access_allows_out_of_sequence_calls() {
    let fmu = mock();
    let inst = fmu.instantiate("raw", false).unwrap();
    // Through the wrapper: DoStep before initialisation is refused by the FMU.
    assert_eq!(inst.do_step(0.0, 0.1, true), Status::Error);
    assert!(inst.take_log()[0]
        .message
        .contains("fmi2DoStep called in state 0"));
    let raw = inst.raw();
    // SAFETY: a live component of this FMU and scalar arguments; the FMU
    // must cope with the call being out of sequence.
    let s = unsafe { (raw.functions.do_step)(raw.component, 0.0, 0.1, 1) };
    assert_eq!(Status::from_raw(s), Some(Status::Error));
    // SAFETY: as above.
    let s = unsafe { (raw.functions.exit_initialization_mode)(raw.component) };
    assert_eq!(Status::from_raw(s), Some(Status::Error));
    assert_eq!(
        fmu.functions().do_step as usize,
        raw.functions.do_step as usize
    );
}

#[test]
fn fmu_state_get_set_serialize() {
    let fmu = mock();
    let inst = init(&fmu, "state");
    assert_eq!(inst.set_real(&[0], &[1.0]), Status::Ok);
    assert_eq!(inst.do_step(0.0, 0.1, false), Status::Ok);
    let mut saved = inst.get_fmu_state().unwrap();
    let x1 = inst.get_real(&[1]).unwrap()[0];
    assert_eq!(inst.do_step(0.1, 0.1, false), Status::Ok);
    let x2 = inst.get_real(&[1]).unwrap()[0];
    assert_ne!(x1, x2);
    assert_eq!(inst.set_fmu_state(&saved), Status::Ok);
    assert_eq!(inst.get_real(&[1, 4]).unwrap(), vec![x1, 0.1]);
    // Redo the step: deterministic.
    assert_eq!(inst.do_step(0.1, 0.1, false), Status::Ok);
    assert_eq!(inst.get_real(&[1]).unwrap()[0], x2);

    let bytes = inst.serialize_fmu_state(&saved).unwrap();
    assert!(!bytes.is_empty());
    let restored = inst.deserialize_fmu_state(&bytes).unwrap();
    assert_eq!(inst.set_fmu_state(&restored), Status::Ok);
    assert_eq!(inst.get_real(&[1]).unwrap()[0], x1);
    let e = inst.deserialize_fmu_state(&bytes[1..]).unwrap_err();
    assert_eq!(e.status(), Some(Status::Error));

    // Update in place.
    assert_eq!(inst.do_step(0.1, 0.1, false), Status::Ok);
    assert_eq!(inst.update_fmu_state(&mut saved), Status::Ok);
    assert_eq!(inst.set_fmu_state(&saved), Status::Ok);
    assert_eq!(inst.get_real(&[4]).unwrap()[0], 0.2);

    // A state of another instance is refused.
    let other = init(&fmu, "other");
    assert_eq!(other.set_fmu_state(&saved), Status::Error);
    assert!(other.serialize_fmu_state(&saved).is_err());
    drop(restored);
    drop(saved);
}

fn constant_input_solution(k: f64, x0: f64, u: f64, t: f64) -> f64 {
    u / k + (x0 - u / k) * (-k * t).exp()
}

#[test]
fn simulate_with_defaults_records_all_outputs_on_an_exact_grid() {
    let fmu = mock();
    let r = simulate(&fmu, &SimulationOptions::default()).unwrap();
    assert_eq!(r.names, ["x", "y", "t_fmu", "steps", "flag_out"]);
    assert_eq!(r.time.len(), 11);
    for (k, &t) in r.time.iter().enumerate() {
        let expected = if k == 10 { 1.0 } else { k as f64 * 0.1 };
        assert_eq!(t, expected, "t[{k}]");
    }
    assert_eq!(r.column("steps").unwrap()[10], 10.0);
    assert!(r.column("x").unwrap().iter().all(|&x| x == 0.0));
    assert!(r.column("nope").is_none());
}

#[test]
fn simulate_with_start_values_and_table_inputs() {
    let fmu = mock();
    let table = InputTable::new(vec![0.0, 10.0], vec![("u".into(), vec![1.0, 1.0])]).unwrap();
    let opts = SimulationOptions {
        stop_time: Some(2.0),
        step_size: Some(0.05),
        start_values: vec![
            ("k".into(), StartValue::Real(2.0)),
            ("x0".into(), StartValue::Integer(1)),
            ("flag".into(), StartValue::Boolean(true)),
            ("label".into(), StartValue::String("run 1".into())),
            ("u".into(), StartValue::Real(5.0)),
        ],
        inputs: Some(table),
        outputs: vec!["x".into(), "u".into(), "flag_out".into(), "mode".into()],
        ..Default::default()
    };
    let r = simulate(&fmu, &opts).unwrap();
    assert_eq!(r.time.len(), 41);
    let x = r.column("x").unwrap();
    for (&t, &xv) in r.time.iter().zip(x) {
        let e = constant_input_solution(2.0, 1.0, 1.0, t);
        assert!((xv - e).abs() < 1e-9, "t={t}: {xv} vs {e}");
    }
    // The table overrides the input's start value at t0.
    assert_eq!(r.column("u").unwrap()[0], 1.0);
    assert!(r.column("flag_out").unwrap().iter().all(|&b| b == 1.0));
    assert!(r.column("mode").unwrap().iter().all(|&m| m == 1.0));

    // CSV round trip is exact.
    let dir = work_dir("csv");
    let p = dir.join("out put.csv");
    r.write_csv(&p).unwrap();
    let back = SimulationResult::read_csv(&p).unwrap();
    assert_eq!(back.time, r.time);
    assert_eq!(back.names, r.names);
    for (a, b) in back.columns.iter().zip(&r.columns) {
        assert_eq!(
            a.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            b.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
    }
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(
        text.starts_with("time,x,u,flag_out,mode\n0.0,1.0,1.0,1.0,1.0\n"),
        "{text}"
    );
    // The same file is usable as an input table.
    let t = InputTable::read_csv(&p).unwrap();
    assert_eq!(t.names(), ["x", "u", "flag_out", "mode"]);
}

#[test]
fn input_derivatives_improve_a_ramp_response() {
    let fmu = mock();
    // u(t) = t; exact x(t) = t - 1 + e^{-t} for k = 1, x0 = 0.
    let table = InputTable::new(vec![0.0, 1.0], vec![("u".into(), vec![0.0, 1.0])]).unwrap();
    let exact = |t: f64| t - 1.0 + (-t).exp();
    let run = |derivs: bool| {
        let opts = SimulationOptions {
            step_size: Some(0.25),
            inputs: Some(table.clone()),
            input_derivatives: derivs,
            outputs: vec!["x".into()],
            ..Default::default()
        };
        let r = simulate(&fmu, &opts).unwrap();
        (
            r.time.last().copied().unwrap(),
            *r.column("x").unwrap().last().unwrap(),
        )
    };
    let (t, with) = run(true);
    let (_, without) = run(false);
    assert_eq!(t, 1.0);
    assert!((with - exact(1.0)).abs() < 1e-9, "{with}");
    assert!((without - exact(1.0)).abs() > 1e-3, "{without}");
}

#[test]
fn input_function_alternative() {
    let fmu = mock();
    let mut calls = Vec::new();
    let mut f = |t: f64| {
        calls.push(t);
        (vec![t], vec![1.0])
    };
    let opts = SimulationOptions {
        step_size: Some(0.25),
        input_derivatives: true,
        outputs: vec!["x".into()],
        ..Default::default()
    };
    let r = simulate_with_input_fn(&fmu, &opts, &["u"], &mut f).unwrap();
    let x = *r.column("x").unwrap().last().unwrap();
    assert!((x - (-(1.0f64)).exp()).abs() < 1e-9, "{x}");
    assert_eq!(calls, [0.0, 0.0, 0.25, 0.5, 0.75]);
    // Boxed closures (InputFn) work too; wrong output lengths are errors.
    let mut boxed: fmi_harness::InputFn = Box::new(|_| (vec![1.0, 2.0], vec![]));
    let e = simulate_with_input_fn(&fmu, &opts, &["u"], &mut *boxed).unwrap_err();
    assert!(matches!(e, HarnessError::Simulation { .. }), "{e}");
}

#[test]
fn partial_last_step_and_option_errors() {
    let fmu = mock();
    let opts = SimulationOptions {
        stop_time: Some(0.25),
        step_size: Some(0.1),
        outputs: vec!["t_fmu".into()],
        ..Default::default()
    };
    let r = simulate(&fmu, &opts).unwrap();
    assert_eq!(r.time, [0.0, 0.1, 0.2, 0.25]);
    let tf = r.column("t_fmu").unwrap();
    assert!((tf[3] - 0.25).abs() < 1e-15);

    let bad = |o: SimulationOptions| simulate(&fmu, &o).unwrap_err();
    let e = bad(SimulationOptions {
        start_values: vec![("y".into(), StartValue::Real(1.0))],
        ..Default::default()
    });
    assert!(matches!(e, HarnessError::InvalidArgument(_)), "{e}");
    let e = bad(SimulationOptions {
        start_values: vec![("k".into(), StartValue::Boolean(true))],
        ..Default::default()
    });
    assert!(matches!(e, HarnessError::InvalidArgument(_)), "{e}");
    let e = bad(SimulationOptions {
        start_values: vec![("zz".into(), StartValue::Real(1.0))],
        ..Default::default()
    });
    assert!(matches!(e, HarnessError::UnknownVariable(_)), "{e}");
    let e = bad(SimulationOptions {
        step_size: Some(0.0),
        ..Default::default()
    });
    assert!(matches!(e, HarnessError::InvalidArgument(_)), "{e}");
    let e = bad(SimulationOptions {
        inputs: Some(InputTable::new(vec![0.0], vec![("x".into(), vec![1.0])]).unwrap()),
        ..Default::default()
    });
    assert!(matches!(e, HarnessError::InvalidArgument(_)), "{e}");
    let e = bad(SimulationOptions {
        outputs: vec!["label".into()],
        ..Default::default()
    });
    assert!(matches!(e, HarnessError::InvalidArgument(_)), "{e}");
    assert_eq!(fmu.live_instances(), 0);
}

#[test]
fn discard_from_do_step_aborts_with_the_log() {
    let fmu = mock();
    let table = InputTable::new(vec![0.0, 1.0], vec![("u".into(), vec![0.0, 4e6])]).unwrap();
    let opts = SimulationOptions {
        inputs: Some(table),
        ..Default::default()
    };
    let e = simulate(&fmu, &opts).unwrap_err();
    match &e {
        HarnessError::Simulation { time, source } => {
            assert!((time - 0.3).abs() < 1e-12, "{time}");
            assert!(matches!(
                **source,
                HarnessError::Fmi {
                    function: "fmi2DoStep",
                    status: Status::Discard,
                    ..
                }
            ));
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(e.status(), Some(Status::Discard));
    let log = e.log().unwrap();
    assert!(log.last().unwrap().message.contains("too large"), "{log:?}");
    assert!(e.to_string().contains("too large"), "{e}");
}

#[test]
fn instances_are_send_and_run_on_threads() {
    let fmu = std::sync::Arc::new(mock());
    let handles: Vec<_> = (0..4)
        .map(|i| {
            let inst = fmu.instantiate(&format!("thread {i}"), false).unwrap();
            std::thread::spawn(move || {
                assert_eq!(inst.set_real(&[5], &[i as f64]), Status::Ok);
                assert_eq!(inst.setup_experiment(None, 0.0, None), Status::Ok);
                assert_eq!(inst.enter_initialization_mode(), Status::Ok);
                assert_eq!(inst.exit_initialization_mode(), Status::Ok);
                for k in 0..100 {
                    assert_eq!(inst.do_step(k as f64 * 0.01, 0.01, true), Status::Ok);
                }
                inst.get_real(&[1]).unwrap()[0]
            })
        })
        .collect();
    for (i, h) in handles.into_iter().enumerate() {
        let x = h.join().unwrap();
        let e = constant_input_solution(1.0, i as f64, 0.0, 1.0);
        assert!((x - e).abs() < 1e-9);
    }
    let fmu2 = std::sync::Arc::clone(&fmu);
    let sims: Vec<_> = (0..2)
        .map(|_| {
            let f = std::sync::Arc::clone(&fmu2);
            std::thread::spawn(move || simulate(&f, &SimulationOptions::default()).unwrap())
        })
        .collect();
    let results: Vec<_> = sims.into_iter().map(|h| h.join().unwrap()).collect();
    assert_eq!(results[0], results[1]);
    assert_eq!(fmu.live_instances(), 0);
}

#[test]
fn instance_outlives_the_fmu_handle() {
    let inst = {
        let fmu = mock();
        init(&fmu, "orphan")
    };
    assert_eq!(inst.do_step(0.0, 0.1, true), Status::Ok);
    assert_eq!(inst.get_real(&[4]).unwrap(), vec![0.1]);
}

#[test]
fn open_unpacked_with_spaces_in_the_path() {
    let d = work_dir("spaces");
    let u = d.join("my fmu #1");
    unpacked(&u, XML, &[]);
    let fmu = Fmu::open_unpacked(&u).unwrap();
    assert!(
        fmu.resource_uri().ends_with("/my%20fmu%20%231/resources"),
        "{}",
        fmu.resource_uri()
    );
    let inst = fmu.instantiate("s", false).unwrap();
    assert_eq!(inst.get_string(&[1]).unwrap()[0], fmu.resource_uri());
    drop(inst);
    drop(fmu);
    assert!(
        u.join("modelDescription.xml").is_file(),
        "open_unpacked must not delete"
    );
}

#[test]
fn missing_symbol_is_named() {
    let d = work_dir("nocancel");
    unpacked(&d, XML, &["-DOMIT_CANCEL_STEP"]);
    match Fmu::open_unpacked(&d) {
        Err(HarnessError::MissingSymbol { name, .. }) => assert_eq!(name, "fmi2CancelStep"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn broken_archives_are_errors() {
    let d = work_dir("broken");
    let u = d.join("u");
    unpacked(&u, XML, &[]);
    let evil = d.join("evil.fmu");
    zip_dir(&u, &evil, Some("../../escape.txt"));
    assert!(matches!(
        Fmu::open(&evil),
        Err(HarnessError::UnsafeArchiveEntry(_))
    ));
    assert!(!d.join("escape.txt").exists());

    let junk = d.join("junk.fmu");
    std::fs::write(&junk, b"not a zip").unwrap();
    assert!(matches!(Fmu::open(&junk), Err(HarnessError::Zip { .. })));
    assert!(matches!(
        Fmu::open(&d.join("missing.fmu")),
        Err(HarnessError::Io { .. })
    ));

    // No binary for this platform.
    let nobin = d.join("nobin");
    std::fs::create_dir_all(&nobin).unwrap();
    std::fs::write(nobin.join("modelDescription.xml"), XML).unwrap();
    assert!(matches!(
        Fmu::open_unpacked(&nobin),
        Err(HarnessError::Io { .. })
    ));
    // Model-exchange-only description.
    let me = XML.replace("<CoSimulation", "<ModelExchange");
    std::fs::write(nobin.join("modelDescription.xml"), me).unwrap();
    assert!(matches!(
        Fmu::open_unpacked(&nobin),
        Err(HarnessError::NotCoSimulation)
    ));
}

#[test]
fn only_once_per_process_is_enforced() {
    let d = work_dir("once");
    let xml = XML.replace(
        "canBeInstantiatedOnlyOncePerProcess=\"false\"",
        "canBeInstantiatedOnlyOncePerProcess=\"true\"",
    );
    unpacked(&d, &xml, &[]);
    let fmu = Fmu::open_unpacked(&d).unwrap();
    let a = fmu.instantiate("a", false).unwrap();
    assert!(matches!(
        fmu.instantiate("b", false),
        Err(HarnessError::InvalidArgument(_))
    ));
    drop(a);
    assert!(fmu.instantiate("c", false).is_ok());
}
