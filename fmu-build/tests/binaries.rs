//! The packaged FMUs carry binaries that load where we promise: linux64 needing at most
//! GLIBC_2.17, win64 importing Windows system DLLs only and exporting every fmi2 function.
//! Read from the archives `fmu-build` wrote (scripts/test.sh builds them first, with
//! `--all-platforms`), so what is checked is what ships.

use fmu_build::inspect::{self, FMI2_FUNCTIONS};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

fn fmu_dir() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(|d| {
            let d = PathBuf::from(d);
            if d.is_absolute() {
                d
            } else {
                root.join(d)
            }
        })
        .unwrap_or_else(|| root.join("target"));
    target.join("fmu")
}

fn entry(fmu: &Path, name: &str) -> Vec<u8> {
    let file = std::fs::File::open(fmu).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; build it with `cargo run --release -p fmu-build -- --all-platforms` \
             (scripts/test.sh does)",
            fmu.display()
        )
    });
    let mut zip = zip::ZipArchive::new(file).expect("an FMU is a zip archive");
    let mut f = zip.by_name(name).unwrap_or_else(|_| {
        panic!(
            "{} has no {name}: fmu-build left that platform out (its output says why; \
             scripts/test.sh installs the cross toolchains)",
            fmu.display()
        )
    });
    let mut bytes = Vec::new();
    f.read_to_end(&mut bytes).unwrap();
    bytes
}

const MODELS: [&str; 2] = ["RailVehicle", "RailBridge"];

#[test]
fn linux64_binaries_need_at_most_glibc_2_17_and_export_every_fmi2_function() {
    for id in MODELS {
        let so = entry(
            &fmu_dir().join(format!("{id}.fmu")),
            &format!("binaries/linux64/{id}.so"),
        );
        // check_linux refuses any GLIBC_x.y above the baseline.
        let needs = inspect::check_linux(&so).unwrap_or_else(|e| panic!("{id}.so: {e}"));
        assert!(
            needs.newest_glibc().is_some(),
            "{id}.so links against no glibc version"
        );
        // Only libraries every glibc system has (no libstdc++, no libgcc_s beyond glibc's own).
        for lib in &needs.libraries {
            assert!(
                [
                    "libc.so.6",
                    "libm.so.6",
                    "libdl.so.2",
                    "libpthread.so.0",
                    "librt.so.1",
                    "libgcc_s.so.1",
                    "ld-linux-x86-64.so.2"
                ]
                .contains(&lib.as_str()),
                "{id}.so needs {lib}"
            );
        }
        let exports = elf_exports(&so);
        for f in FMI2_FUNCTIONS {
            assert!(
                exports.iter().any(|e| e == f),
                "{id}.so does not export {f}"
            );
        }
    }
}

#[test]
fn win64_binaries_import_only_system_dlls_and_export_every_fmi2_function() {
    for id in MODELS {
        let dll = entry(
            &fmu_dir().join(format!("{id}.fmu")),
            &format!("binaries/win64/{id}.dll"),
        );
        let t = inspect::check_windows(&dll).unwrap_or_else(|e| panic!("{id}.dll: {e}"));
        for bad in [
            "libgcc_s_seh-1.dll",
            "libwinpthread-1.dll",
            "libstdc++-6.dll",
        ] {
            assert!(
                !t.imported_dlls.iter().any(|d| d.eq_ignore_ascii_case(bad)),
                "{id}.dll imports {bad}"
            );
        }
        assert!(t
            .imported_dlls
            .iter()
            .any(|d| d.eq_ignore_ascii_case("kernel32.dll")));
        // Plain names: no stdcall decoration (`_fmi2DoStep@24`) and nothing missing.
        assert!(
            t.exports.iter().all(|e| !e.contains('@')),
            "{:?}",
            t.exports
        );
        assert_eq!(
            t.exports.iter().filter(|e| e.starts_with("fmi2")).count(),
            FMI2_FUNCTIONS.len(),
            "{:?}",
            t.exports
        );
    }
}

#[test]
fn both_fmus_carry_the_same_library_for_each_platform() {
    for (folder, ext) in [("linux64", "so"), ("win64", "dll")] {
        let [a, b] = MODELS.map(|id| {
            entry(
                &fmu_dir().join(format!("{id}.fmu")),
                &format!("binaries/{folder}/{id}.{ext}"),
            )
        });
        assert!(a == b, "{folder}: the two FMUs carry different libraries");
    }
}

fn elf_exports(so: &[u8]) -> Vec<String> {
    use object::Object;
    let file = object::File::parse(so).unwrap();
    file.exports()
        .unwrap()
        .iter()
        .map(|e| String::from_utf8_lossy(e.name()).into_owned())
        .collect()
}

/// The checks can fail: this test program is built against the host's glibc (2.34 or newer
/// for Rust's std on current Debian), which the baseline check must refuse.
#[test]
fn the_glibc_check_refuses_a_host_binary() {
    let exe = std::fs::read(std::env::current_exe().unwrap()).unwrap();
    let needs = inspect::elf_needs(&exe).unwrap();
    let newest = needs.newest_glibc().unwrap().to_vec();
    if newest.as_slice() > [2, 17].as_slice() {
        let err = inspect::check_linux(&exe).unwrap_err();
        assert!(err.contains(&inspect::glibc_name(&newest)), "{err}");
    } else {
        panic!(
            "this test program needs only {}: the negative check needs a newer host glibc",
            inspect::glibc_name(&newest)
        );
    }
}

/// The checks can fail: a DLL linked against mingw's shared winpthread, exporting no fmi2
/// function, is refused on both counts.
#[test]
fn the_windows_check_refuses_foreign_imports_and_missing_exports() {
    let dir = std::env::temp_dir().join(format!("fmu-build-pe-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let c = dir.join("t.c");
    std::fs::write(
        &c,
        "#include <pthread.h>\n__declspec(dllexport) int f(void) { return (int)pthread_self(); }\n",
    )
    .unwrap();
    let dll = dir.join("t.dll");
    let status = Command::new("x86_64-w64-mingw32-gcc")
        .args(["-shared", "-o"])
        .arg(&dll)
        .arg(&c)
        .args(["-Wl,-Bdynamic", "-lwinpthread"])
        .status()
        .expect("x86_64-w64-mingw32-gcc runs (scripts/test.sh installs gcc-mingw-w64-x86-64)");
    assert!(status.success());
    let bytes = std::fs::read(&dll).unwrap();
    let t = inspect::pe_tables(&bytes).unwrap();
    assert!(
        t.imported_dlls
            .iter()
            .any(|d| d.eq_ignore_ascii_case("libwinpthread-1.dll")),
        "{:?}",
        t.imported_dlls
    );
    let err = inspect::check_windows(&bytes).unwrap_err();
    assert!(err.contains("libwinpthread-1.dll"), "{err}");

    std::fs::write(
        &c,
        "__declspec(dllexport) int fmi2DoStep(void) { return 0; }\n",
    )
    .unwrap();
    let status = Command::new("x86_64-w64-mingw32-gcc")
        .args(["-shared", "-o"])
        .arg(&dll)
        .arg(&c)
        .status()
        .unwrap();
    assert!(status.success());
    let err = inspect::check_windows(&std::fs::read(&dll).unwrap()).unwrap_err();
    assert!(
        err.contains("does not export") && err.contains("fmi2GetReal"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
