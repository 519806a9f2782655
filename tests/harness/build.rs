//! Builds the C-variadic FMI logger shim (csrc/logger.c) into a static library, and the mock
//! FMU of the end-to-end tests (tests/mock_fmu/mock.c) into shared libraries.
//!
//! Stable Rust can declare but not define C-variadic functions, and the FMI 2.0
//! `fmi2CallbackLogger` is variadic, so a tiny C function does the `vsnprintf`
//! formatting and forwards the finished message to Rust.
//!
//! The mock FMU is compiled here, with the target's C compiler, rather than by the tests: when
//! the suite is cross-compiled for Windows and run under Wine, a test program cannot start the
//! Linux cross-compiler. `tests/mock_fmu.rs` finds the libraries in `$MOCK_FMU_DIR`.

use std::path::PathBuf;
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=csrc/logger.c");
    cc::Build::new()
        .file("csrc/logger.c")
        .warnings(true)
        .extra_warnings(true)
        .compile("fmi_harness_logger");
    mock_fmus();
}

/// `mock.{so,dll,dylib}` and `mock_no_cancel_step.*` (without `fmi2CancelStep`, for the
/// missing-symbol test).
fn mock_fmus() {
    let src = "tests/mock_fmu/mock.c";
    println!("cargo:rerun-if-changed={src}");
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap()).join("mock_fmu");
    std::fs::create_dir_all(&out).unwrap();
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap();
    let ext = match os.as_str() {
        "windows" => "dll",
        "macos" => "dylib",
        _ => "so",
    };
    let compiler = cc::Build::new().get_compiler();
    for (name, defines) in [
        ("mock", &[][..]),
        ("mock_no_cancel_step", &["-DOMIT_CANCEL_STEP"][..]),
    ] {
        let lib = out.join(format!("{name}.{ext}"));
        let mut cmd: Command = compiler.to_command();
        cmd.args(["-shared", "-O1", "-Wall", "-Wextra", "-Werror"]);
        if os == "windows" {
            // No libgcc DLL beside the mock (mock.c's dllexport picks the exports).
            cmd.arg("-static-libgcc");
        } else {
            cmd.args(["-fPIC", "-fvisibility=hidden"]);
        }
        let status = cmd
            .args(defines)
            .arg("-o")
            .arg(&lib)
            .arg(src)
            .status()
            .unwrap_or_else(|e| panic!("cannot run the C compiler for the mock FMU: {e}"));
        assert!(status.success(), "compiling the mock FMU {name} failed");
    }
    println!("cargo:rustc-env=MOCK_FMU_DIR={}", out.display());
}
