//! The packaged FMUs carry binaries that load where we promise: linux64 needing at most
//! GLIBC_2.17, win64 importing Windows system DLLs only and exporting every fmi2 function; and
//! the aarch64-linux library (in the FMI 3.0 editions only) is an aarch64 ELF object at the
//! same baseline exporting what the x86_64 one does. Read from the archives `fmu-build` wrote
//! and from the libraries it wrote beside them (`target/fmu/binaries/<FMI 3.0 platform>/`;
//! scripts/test.sh builds them first, with `--all-platforms`), so what is checked is what ships.

use fmu_build::inspect::{self, LinuxArch, FMI2_FUNCTIONS};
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

const MODELS: [&str; 4] = ["RailVehicle", "RailBridge", "RailBridgeTrack", "RailTrack"];

/// The library fmu-build wrote for one platform beside the archives.
fn exposed(platform: &str, file: &str) -> Vec<u8> {
    let path = fmu_dir().join("binaries").join(platform).join(file);
    std::fs::read(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; build it with `cargo run --release -p fmu-build -- --all-platforms` \
             (scripts/test.sh does; it installs the cross toolchains)",
            path.display()
        )
    })
}

#[test]
fn linux64_binaries_need_at_most_glibc_2_17_and_export_every_fmi2_function() {
    for id in MODELS {
        let so = entry(
            &fmu_dir().join(format!("{id}.fmu")),
            &format!("binaries/linux64/{id}.so"),
        );
        // check_linux refuses another CPU, any GLIBC_x.y above the baseline, a library beyond
        // glibc's own, libgcc_s and the loader (no libstdc++), and a missing fmi2 export.
        let needs =
            inspect::check_linux(&so, LinuxArch::X86_64).unwrap_or_else(|e| panic!("{id}.so: {e}"));
        assert!(
            needs.newest_glibc().is_some(),
            "{id}.so links against no glibc version"
        );
        assert!(
            needs.libraries.iter().any(|l| l == "libc.so.6"),
            "{needs:?}"
        );
        let exports = inspect::elf_exports(&so).unwrap();
        assert_eq!(
            exports.iter().filter(|e| e.starts_with("fmi2")).count(),
            FMI2_FUNCTIONS.len(),
            "{exports:?}"
        );
    }
}

#[test]
fn the_aarch64_library_needs_at_most_glibc_2_17_and_exports_every_fmi2_function() {
    let so = exposed("aarch64-linux", "librailvib.so");
    let needs = inspect::check_linux(&so, LinuxArch::Aarch64)
        .unwrap_or_else(|e| panic!("aarch64-linux/librailvib.so: {e}"));
    assert_eq!(needs.machine, object::elf::EM_AARCH64);
    // GLIBC_2.17 is the first glibc with aarch64: every versioned symbol is bound to it.
    assert_eq!(needs.newest_glibc(), Some(&[2, 17][..]), "{needs:?}");
    assert!(
        needs.libraries.iter().any(|l| l == "libc.so.6"),
        "{needs:?}"
    );
    let exports = inspect::elf_exports(&so).unwrap();
    assert_eq!(
        exports.iter().filter(|e| e.starts_with("fmi2")).count(),
        FMI2_FUNCTIONS.len(),
        "{exports:?}"
    );
    // The same C interface as the x86_64 build (fmi2* and fmi3*).
    let x86 = exposed("x86_64-linux", "librailvib.so");
    assert_eq!(exports, inspect::elf_exports(&x86).unwrap());
    // An x86_64 library is refused as aarch64, and the other way round.
    let err = inspect::check_linux(&x86, LinuxArch::Aarch64).unwrap_err();
    assert!(err.contains("machine"), "{err}");
    let err = inspect::check_linux(&so, LinuxArch::X86_64).unwrap_err();
    assert!(err.contains("machine"), "{err}");
}

#[test]
fn the_fmi2_archives_carry_linux64_and_win64_only() {
    for id in MODELS {
        let file = std::fs::File::open(fmu_dir().join(format!("{id}.fmu"))).unwrap();
        let zip = zip::ZipArchive::new(file).unwrap();
        let mut folders: Vec<&str> = zip
            .file_names()
            .filter_map(|n| n.strip_prefix("binaries/")?.split('/').next())
            .filter(|f| !f.is_empty())
            .collect();
        folders.sort();
        folders.dedup();
        // FMI 2.0 names no folder for aarch64 (fmpy would look in linux64 there).
        assert_eq!(folders, ["linux64", "win64"], "{id}.fmu");
    }
}

#[test]
fn the_fmi3_archives_carry_the_three_libraries_under_their_platform_tuples() {
    for id in MODELS {
        let fmu = fmu_dir().join(format!("fmi3/{id}.fmu"));
        for (platform, ext, file) in [
            ("x86_64-linux", "so", "librailvib.so"),
            ("x86_64-windows", "dll", "railvib.dll"),
            ("aarch64-linux", "so", "librailvib.so"),
        ] {
            let packaged = entry(&fmu, &format!("binaries/{platform}/{id}.{ext}"));
            assert!(
                packaged == exposed(platform, file),
                "fmi3/{id}.fmu: binaries/{platform} is not the library fmu-build built"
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
fn every_fmu_carries_the_same_library_for_each_platform() {
    for (folder, ext, platform, file) in [
        ("linux64", "so", "x86_64-linux", "librailvib.so"),
        ("win64", "dll", "x86_64-windows", "railvib.dll"),
    ] {
        let libraries = MODELS.map(|id| {
            entry(
                &fmu_dir().join(format!("{id}.fmu")),
                &format!("binaries/{folder}/{id}.{ext}"),
            )
        });
        let a = &libraries[0];
        assert!(
            libraries.iter().all(|l| l == a),
            "{folder}: the FMUs carry different libraries"
        );
        // The library beside the archives is the one packaged.
        assert!(
            exposed(platform, file) == *a,
            "{platform}/{file} is not the packaged binary"
        );
    }
}

/// The checks can fail: this test program is built against the host's glibc (2.34 or newer
/// for Rust's std on current Debian), which the baseline check must refuse.
#[test]
fn the_glibc_check_refuses_a_host_binary() {
    let exe = std::fs::read(std::env::current_exe().unwrap()).unwrap();
    let needs = inspect::elf_needs(&exe).unwrap();
    let newest = needs.newest_glibc().unwrap().to_vec();
    if newest.as_slice() > [2, 17].as_slice() {
        let err = inspect::check_linux(&exe, LinuxArch::X86_64).unwrap_err();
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
