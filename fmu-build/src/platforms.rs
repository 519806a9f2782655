//! Building the one cdylib for every FMI platform this machine can build, and checking each
//! binary before it is packaged ([`fmu_build::inspect`]).
//!
//! * **linux64** (FMI 3.0 `x86_64-linux`) on an x86_64 Linux host: with `cargo zigbuild` for
//!   `x86_64-unknown-linux-gnu.2.17`, so the `.so` loads on glibc ≥ 2.17 (RHEL 7 and every
//!   later enterprise Linux); without cargo-zigbuild, the host build, which needs the host's
//!   glibc (said so, and refused by `--all-platforms`).
//! * **win64** (`x86_64-windows`): cross-compiled for `x86_64-pc-windows-gnu` with mingw-w64
//!   (on a Windows host, the host build). Rust links mingw's runtime statically, so the DLL
//!   imports Windows system DLLs only; [`fmu_build::inspect::check_windows`] makes sure.
//! * **aarch64-linux** (FMI 3.0 only: FMI 2.0 names no folder for 64-bit Arm, and importers of
//!   2.0 such as fmpy look in `linux64` there): on a Linux host, cross-compiled with `cargo
//!   zigbuild` for `aarch64-unknown-linux-gnu.2.17`, the same glibc baseline (the first glibc
//!   with aarch64). Required by `--all-platforms` on an x86_64 Linux host, where the test suite
//!   runs it under qemu (scripts/test.sh).
//! * darwin64: on a macOS host, the host build. Nothing here can build or test it for macOS from
//!   Linux, so a Linux build leaves it out (docs/fmu.md, "Building for a Mac").
//!
//! Each built library is also written to `<target>/fmu/binaries/<FMI 3.0 platform>/` under its
//! cargo name (`librailvib.so`, `railvib.dll`; [`expose`]), a stable path for the tests that
//! load one platform's binary directly (the aarch64 one is in no FMI 2.0 archive).

use fmu_build::inspect;
use std::path::{Path, PathBuf};
use std::process::Command;

/// One platform's binary, checked and ready to package.
pub struct Built {
    /// FMI 3.0 platform tuple, the folder under `binaries/` of an FMI 3.0 FMU
    /// (`x86_64-linux`, `x86_64-windows`, `aarch64-linux`, `x86_64-darwin`, `aarch64-darwin`).
    pub fmi3_platform: &'static str,
    /// FMI 2.0 platform folder under `binaries/` (`linux64`, `win64`, `darwin64`), or `None`
    /// where FMI 2.0 names none (aarch64 Linux): such a binary goes into FMI 3.0 FMUs only.
    pub fmi2_folder: Option<&'static str>,
    /// Shared-library extension (`so`, `dll`, `dylib`).
    pub extension: &'static str,
    /// The library.
    pub bytes: Vec<u8>,
    /// What it needs of the loading machine, for the build log.
    pub note: String,
}

/// A platform that was not built, and how to add it.
pub struct LeftOut {
    /// The platform's name (its FMI 2.0 folder, or the FMI 3.0 tuple where 2.0 has none).
    pub folder: &'static str,
    /// Why, and what to install.
    pub why: String,
    /// `--all-platforms` fails when this is left out (what CI must build on its Linux host).
    pub required: bool,
}

/// The outcome of [`build_all`].
pub struct Builds {
    /// The binaries to package.
    pub built: Vec<Built>,
    /// The platforms left out.
    pub left_out: Vec<LeftOut>,
}

const ZIG_TARGET: &str = "x86_64-unknown-linux-gnu.2.17";
/// The aarch64 Linux target at the same glibc baseline (cargo-zigbuild's `.2.17` suffix).
const AARCH64_ZIG_TARGET: &str = "aarch64-unknown-linux-gnu.2.17";
const AARCH64_TARGET: &str = "aarch64-unknown-linux-gnu";
const WINDOWS_TARGET: &str = "x86_64-pc-windows-gnu";
const MINGW_GCC: &str = "x86_64-w64-mingw32-gcc";

fn succeeds(cmd: &mut Command) -> bool {
    cmd.stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false)
}

fn cargo_has_subcommand(cargo: &str, sub: &str) -> bool {
    Command::new(cargo)
        .arg("--list")
        .output()
        .map(|o| {
            String::from_utf8_lossy(&o.stdout)
                .lines()
                .any(|l| l.split_whitespace().next() == Some(sub))
        })
        .unwrap_or(false)
}

/// cargo-zigbuild finds zig as the `ziglang` package of `$CARGO_ZIGBUILD_PYTHON_PATH`
/// (default `python3`) or as `$CARGO_ZIGBUILD_ZIG_PATH` (default `zig`) on the PATH.
fn zig_available() -> bool {
    let var = |name: &str, default: &str| std::env::var(name).unwrap_or_else(|_| default.into());
    succeeds(
        Command::new(var("CARGO_ZIGBUILD_PYTHON_PATH", "python3"))
            .args(["-m", "ziglang", "version"]),
    ) || succeeds(Command::new(var("CARGO_ZIGBUILD_ZIG_PATH", "zig")).arg("version"))
}

fn rust_target_installed(target: &str) -> bool {
    // Without rustup (a distribution's Rust), assume the standard library may be there and
    // let the build say otherwise.
    match Command::new("rustup")
        .args(["target", "list", "--installed"])
        .output()
    {
        Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout)
            .lines()
            .any(|l| l.trim() == target),
        _ => true,
    }
}

fn cargo_build(cargo: &str, root: &Path, sub: &str, target: Option<&str>) -> Result<(), String> {
    // Without the CLI's crates (feature `cli`): the FMU links what the model needs only.
    let mut args = vec![
        sub,
        "--release",
        "--lib",
        "-p",
        "railvib",
        "--no-default-features",
    ];
    if let Some(t) = target {
        args.extend(["--target", t]);
    }
    let shown = format!("{cargo} {}", args.join(" "));
    match Command::new(cargo).args(&args).current_dir(root).status() {
        Ok(s) if s.success() => Ok(()),
        Ok(s) => Err(format!("`{shown}` failed ({s})")),
        Err(e) => Err(format!("cannot run `{shown}`: {e}")),
    }
}

fn read(path: &Path) -> Result<Vec<u8>, String> {
    std::fs::read(path)
        .map_err(|e| format!("cannot read the built library {}: {e}", path.display()))
}

/// The Linux build: at the glibc baseline with zig when it is installed, else the host's. The
/// second value says why a host build misses the baseline.
fn linux64(cargo: &str, root: &Path, target_dir: &Path) -> Result<(Built, Option<String>), String> {
    let baseline = cargo_has_subcommand(cargo, "zigbuild") && zig_available();
    let lib: PathBuf = if baseline {
        cargo_build(cargo, root, "zigbuild", Some(ZIG_TARGET))?;
        // cargo-zigbuild drops the glibc suffix from the output folder.
        target_dir.join("x86_64-unknown-linux-gnu/release/librailvib.so")
    } else {
        cargo_build(cargo, root, "build", None)?;
        target_dir.join("release/librailvib.so")
    };
    let bytes = read(&lib)?;
    let shown = |needs: &inspect::ElfNeeds| {
        needs
            .newest_glibc()
            .map(inspect::glibc_name)
            .unwrap_or_else(|| "no glibc version".into())
    };
    let (note, short_of_baseline) = if baseline {
        let needs = inspect::check_linux(&bytes, inspect::LinuxArch::X86_64)
            .map_err(|e| format!("{}: {e}", lib.display()))?;
        (
            format!(
                "{ZIG_TARGET} with zig; needs {} at most; libraries {}",
                shown(&needs),
                needs.libraries.join(" ")
            ),
            None,
        )
    } else {
        let needs = inspect::elf_needs(&bytes).map_err(|e| format!("{}: {e}", lib.display()))?;
        let baseline = inspect::glibc_name(&[inspect::GLIBC_BASELINE.0, inspect::GLIBC_BASELINE.1]);
        (
            format!("host build; needs {}", shown(&needs)),
            Some(format!(
                "cargo-zigbuild or zig not found, so binaries/linux64 is the host build and \
                 needs {} instead of {baseline}; for the baseline: `pip install ziglang` and \
                 `cargo install cargo-zigbuild`",
                shown(&needs)
            )),
        )
    };
    let built = Built {
        fmi3_platform: "x86_64-linux",
        fmi2_folder: Some("linux64"),
        extension: "so",
        bytes,
        note,
    };
    Ok((built, short_of_baseline))
}

/// The Windows build, cross-compiled with mingw-w64 (or native on a Windows host).
fn win64(cargo: &str, root: &Path, target_dir: &Path, native: bool) -> Result<Built, String> {
    let lib = if native {
        cargo_build(cargo, root, "build", None)?;
        target_dir.join("release/railvib.dll")
    } else {
        let mut missing = Vec::new();
        if !rust_target_installed(WINDOWS_TARGET) {
            missing.push(format!("`rustup target add {WINDOWS_TARGET}`"));
        }
        if !succeeds(Command::new(MINGW_GCC).arg("--version")) {
            missing.push(format!(
                "{MINGW_GCC} (Debian/Ubuntu: `apt-get install gcc-mingw-w64-x86-64`)"
            ));
        }
        if !missing.is_empty() {
            return Err(format!(
                "to cross-compile it, add {}",
                missing.join(" and ")
            ));
        }
        cargo_build(cargo, root, "build", Some(WINDOWS_TARGET))?;
        target_dir.join(format!("{WINDOWS_TARGET}/release/railvib.dll"))
    };
    let bytes = read(&lib)?;
    let t = inspect::check_windows(&bytes).map_err(|e| format!("{}: {e}", lib.display()))?;
    Ok(Built {
        fmi3_platform: "x86_64-windows",
        fmi2_folder: Some("win64"),
        extension: "dll",
        bytes,
        note: format!(
            "{WINDOWS_TARGET}; imports {}; exports all {} fmi2 functions",
            t.imported_dlls.join(" "),
            inspect::FMI2_FUNCTIONS.len()
        ),
    })
}

/// The aarch64 Linux build, cross-compiled with cargo-zigbuild at the glibc 2.17 baseline.
fn aarch64_linux(cargo: &str, root: &Path, target_dir: &Path) -> Result<Built, String> {
    let mut missing = Vec::new();
    if !rust_target_installed(AARCH64_TARGET) {
        missing.push(format!("`rustup target add {AARCH64_TARGET}`"));
    }
    if !(cargo_has_subcommand(cargo, "zigbuild") && zig_available()) {
        missing.push(
            "zig and cargo-zigbuild (`pip install ziglang`, `cargo install cargo-zigbuild`)".into(),
        );
    }
    if !missing.is_empty() {
        return Err(format!(
            "to cross-compile it, add {}",
            missing.join(" and ")
        ));
    }
    cargo_build(cargo, root, "zigbuild", Some(AARCH64_ZIG_TARGET))?;
    // cargo-zigbuild drops the glibc suffix from the output folder (which `cargo test --target
    // aarch64-unknown-linux-gnu` shares, so the library is read right away).
    let lib = target_dir.join(format!("{AARCH64_TARGET}/release/librailvib.so"));
    let bytes = read(&lib)?;
    let needs = inspect::check_linux(&bytes, inspect::LinuxArch::Aarch64)
        .map_err(|e| format!("{}: {e}", lib.display()))?;
    Ok(Built {
        fmi3_platform: "aarch64-linux",
        fmi2_folder: None,
        extension: "so",
        bytes,
        note: format!(
            "{AARCH64_ZIG_TARGET} with zig; needs {} at most; libraries {}; FMI 3.0 only",
            needs
                .newest_glibc()
                .map(inspect::glibc_name)
                .unwrap_or_else(|| "no glibc version".into()),
            needs.libraries.join(" ")
        ),
    })
}

/// Writes each built library to `<target_dir>/fmu/binaries/<fmi3_platform>/` under its cargo
/// name (`librailvib.so`, `railvib.dll`, `librailvib.dylib`), the path tests load one
/// platform's binary from. Returns the paths written.
pub fn expose(built: &[Built], target_dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut paths = Vec::new();
    for b in built {
        let name = match b.extension {
            "dll" => "railvib.dll".to_string(),
            ext => format!("librailvib.{ext}"),
        };
        let dir = target_dir.join("fmu/binaries").join(b.fmi3_platform);
        let path = dir.join(name);
        std::fs::create_dir_all(&dir)
            .and_then(|()| std::fs::write(&path, &b.bytes))
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        paths.push(path);
    }
    Ok(paths)
}

/// Builds every platform this machine can build; a platform that cannot be built here is
/// left out with the reason, a build or check that fails is an error.
pub fn build_all(cargo: &str, root: &Path, target_dir: &Path) -> Result<Builds, String> {
    let mut built = Vec::new();
    let mut left_out = Vec::new();
    let linux_host = cfg!(all(target_os = "linux", target_arch = "x86_64"));
    let windows_host = cfg!(all(target_os = "windows", target_arch = "x86_64"));
    if linux_host {
        let (b, short_of_baseline) = linux64(cargo, root, target_dir)?;
        built.push(b);
        if let Some(why) = short_of_baseline {
            left_out.push(LeftOut {
                folder: "linux64 at the glibc 2.17 baseline",
                why,
                required: true,
            });
        }
    } else {
        left_out.push(LeftOut {
            folder: "linux64",
            why: "build it on an x86_64 Linux machine".into(),
            required: false,
        });
    }
    if linux_host || windows_host {
        match win64(cargo, root, target_dir, windows_host) {
            Ok(b) => built.push(b),
            Err(why) if why.starts_with("to cross-compile") => left_out.push(LeftOut {
                folder: "win64",
                why,
                required: true,
            }),
            Err(e) => return Err(e),
        }
    }
    if cfg!(target_os = "linux") {
        match aarch64_linux(cargo, root, target_dir) {
            Ok(b) => built.push(b),
            Err(why) if why.starts_with("to cross-compile") => left_out.push(LeftOut {
                folder: "aarch64-linux",
                why,
                required: linux_host,
            }),
            Err(e) => return Err(e),
        }
    } else {
        left_out.push(LeftOut {
            folder: "aarch64-linux",
            why: "build it on a Linux machine with zig and cargo-zigbuild".into(),
            required: false,
        });
    }
    if cfg!(target_os = "macos") {
        cargo_build(cargo, root, "build", None)?;
        built.push(Built {
            fmi3_platform: if cfg!(target_arch = "aarch64") {
                "aarch64-darwin"
            } else {
                "x86_64-darwin"
            },
            fmi2_folder: Some("darwin64"),
            extension: "dylib",
            bytes: read(&target_dir.join("release/librailvib.dylib"))?,
            note: "host build".into(),
        });
    } else {
        left_out.push(LeftOut {
            folder: "darwin64",
            why: "needs a Mac (no macOS SDK here): run fmu-build there (docs/fmu.md)".into(),
            required: false,
        });
    }
    expose(&built, target_dir)?;
    Ok(Builds { built, left_out })
}
