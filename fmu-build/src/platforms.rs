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
//! zig is looked for as cargo-zigbuild looks for it, with one addition ([`find_zig`]): when
//! `CARGO_ZIGBUILD_PYTHON_PATH` is not set, the workspace's own `.venv` (where scripts/test.sh
//! installs `ziglang`) comes before `python3` on the PATH, and cargo-zigbuild is pointed at it.
//! The build log says which zig and which cargo-zigbuild it uses, or where it looked.
//!
//! Each built library is also written to `<target>/fmu/binaries/<FMI 3.0 platform>/` under its
//! cargo name (`librailvib.so`, `railvib.dll`; [`expose`]), a stable path for the tests that
//! load one platform's binary directly (the aarch64 one is in no FMI 2.0 archive).

use fmu_build::inspect;
use std::ffi::{OsStr, OsString};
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

/// The zig that cargo-zigbuild links with, as [`find_zig`] found it.
#[derive(Debug, Clone, PartialEq)]
pub struct Zig {
    /// `CARGO_ZIGBUILD_PYTHON_PATH` to give cargo-zigbuild: the project's `.venv` python, which
    /// its own search would not find; `None` when its own search finds this zig.
    pub python_for_zigbuild: Option<PathBuf>,
    /// Which zig, for the build log ("the ziglang module of …, zig 0.13.0").
    pub shown: String,
}

/// The project's venv python: `<root>/.venv/bin/python` (`.venv\Scripts\python.exe` on
/// Windows), where scripts/test.sh installs `ziglang` (scripts/requirements-build.txt).
pub fn venv_python(root: &Path) -> PathBuf {
    if cfg!(windows) {
        root.join(".venv").join("Scripts").join("python.exe")
    } else {
        root.join(".venv").join("bin").join("python")
    }
}

/// Finds zig where cargo-zigbuild will find it: the `ziglang` module of
/// `$CARGO_ZIGBUILD_PYTHON_PATH`, or, when that variable is not set, of the project's
/// `venv_python` (then handed to cargo-zigbuild in that variable) or else of `python3`; failing
/// those, `$CARGO_ZIGBUILD_ZIG_PATH` (default `zig`). `var` reads an environment variable and
/// `output` runs a program, giving its trimmed stdout when it succeeds. The error lists where it
/// looked.
pub fn find_zig(
    var: impl Fn(&str) -> Option<OsString>,
    venv_python: &Path,
    output: impl Fn(&OsStr, &[&str]) -> Option<String>,
) -> Result<Zig, String> {
    let ziglang = |python: &OsStr| output(python, &["-m", "ziglang", "version"]);
    let mut looked = Vec::new();
    let found = |python_for_zigbuild: Option<PathBuf>, what: String, version: String| Zig {
        python_for_zigbuild,
        shown: format!("{what}, zig {version}"),
    };
    match var("CARGO_ZIGBUILD_PYTHON_PATH") {
        Some(python) => {
            let shown = Path::new(&python).display().to_string();
            if let Some(v) = ziglang(&python) {
                let what = format!("the ziglang module of {shown} ($CARGO_ZIGBUILD_PYTHON_PATH)");
                return Ok(found(None, what, v));
            }
            looked.push(format!(
                "no ziglang module in $CARGO_ZIGBUILD_PYTHON_PATH ({shown})"
            ));
        }
        None => {
            if let Some(v) = ziglang(venv_python.as_os_str()) {
                let what = format!(
                    "the ziglang module of the project's venv, {} (scripts/test.sh installs it \
                     there)",
                    venv_python.display()
                );
                return Ok(found(Some(venv_python.to_path_buf()), what, v));
            }
            looked.push(format!(
                "no {} with the ziglang module (`python3 -m venv .venv && .venv/bin/pip install \
                 -r scripts/requirements-build.txt`)",
                venv_python.display()
            ));
            if let Some(v) = ziglang(OsStr::new("python3")) {
                let what = "the ziglang module of python3 on the PATH".to_string();
                return Ok(found(None, what, v));
            }
            looked.push("no ziglang module in python3".into());
        }
    }
    let (zig, what) = match var("CARGO_ZIGBUILD_ZIG_PATH") {
        Some(z) => {
            let what = format!("{} ($CARGO_ZIGBUILD_ZIG_PATH)", Path::new(&z).display());
            (z, what)
        }
        None => ("zig".into(), "zig on the PATH".to_string()),
    };
    if let Some(v) = output(&zig, &["version"]) {
        return Ok(found(None, what, v));
    }
    looked.push(format!("no {what}"));
    Err(looked.join("; "))
}

/// Runs `program args`; its trimmed stdout if it ran and succeeded.
fn output_of(program: &OsStr, args: &[&str]) -> Option<String> {
    let o = Command::new(program)
        .args(args)
        .stderr(std::process::Stdio::null())
        .output()
        .ok()?;
    o.status
        .success()
        .then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

/// Where `cargo zigbuild` runs cargo-zigbuild from: the first `cargo-zigbuild` in cargo's
/// own bin folder (`$CARGO_HOME/bin`, default `~/.cargo/bin`, where `cargo install` puts it)
/// or on the PATH, the folders cargo looks in for a subcommand.
fn cargo_zigbuild_path() -> Option<PathBuf> {
    let name = format!("cargo-zigbuild{}", std::env::consts::EXE_SUFFIX);
    let cargo_home = std::env::var_os("CARGO_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cargo")));
    let path = std::env::var_os("PATH").unwrap_or_default();
    cargo_home
        .map(|h| h.join("bin"))
        .into_iter()
        .chain(std::env::split_paths(&path))
        .map(|d| d.join(&name))
        .find(|p| p.is_file())
}

/// The toolchain of the glibc 2.17 builds: cargo-zigbuild and zig, or why there is none.
fn zig_toolchain(cargo: &str, root: &Path) -> Result<Zig, String> {
    let zig = find_zig(|v| std::env::var_os(v), &venv_python(root), output_of);
    let zigbuild = cargo_has_subcommand(cargo, "zigbuild");
    match (zig, zigbuild) {
        (Ok(mut z), true) => {
            let at = cargo_zigbuild_path()
                .map(|p| p.display().to_string())
                .unwrap_or_else(|| "cargo-zigbuild".into());
            z.shown = format!("{}; {at}", z.shown);
            Ok(z)
        }
        (Ok(z), false) => Err(format!(
            "{}, but no cargo-zigbuild (`cargo install --locked cargo-zigbuild`)",
            z.shown
        )),
        (Err(looked), true) => Err(format!("cargo-zigbuild, but no zig: {looked}")),
        (Err(looked), false) => Err(format!(
            "no cargo-zigbuild (`cargo install --locked cargo-zigbuild`) and no zig: {looked}"
        )),
    }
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

/// `cargo <sub> --release --lib -p railvib --no-default-features [--target <target>]`; with
/// `zig`, cargo-zigbuild is told where that zig's python is when its own search would miss it.
fn cargo_build(
    cargo: &str,
    root: &Path,
    sub: &str,
    target: Option<&str>,
    zig: Option<&Zig>,
) -> Result<(), String> {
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
    let mut cmd = Command::new(cargo);
    cmd.args(&args).current_dir(root);
    let mut shown = format!("{cargo} {}", args.join(" "));
    if let Some(python) = zig.and_then(|z| z.python_for_zigbuild.as_ref()) {
        cmd.env("CARGO_ZIGBUILD_PYTHON_PATH", python);
        shown = format!("CARGO_ZIGBUILD_PYTHON_PATH={} {shown}", python.display());
    }
    match cmd.status() {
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
fn linux64(
    cargo: &str,
    root: &Path,
    target_dir: &Path,
    zig: &Result<Zig, String>,
) -> Result<(Built, Option<String>), String> {
    let baseline = zig.is_ok();
    let lib: PathBuf = if let Ok(z) = zig {
        cargo_build(cargo, root, "zigbuild", Some(ZIG_TARGET), Some(z))?;
        // cargo-zigbuild drops the glibc suffix from the output folder.
        target_dir.join("x86_64-unknown-linux-gnu/release/librailvib.so")
    } else {
        cargo_build(cargo, root, "build", None, None)?;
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
        let why = zig.as_ref().err().map(String::as_str).unwrap_or_default();
        (
            format!("host build; needs {}", shown(&needs)),
            Some(format!(
                "binaries/linux64 is the host build and needs {} instead of {baseline}, since \
                 there is {why}",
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
        cargo_build(cargo, root, "build", None, None)?;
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
        cargo_build(cargo, root, "build", Some(WINDOWS_TARGET), None)?;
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
fn aarch64_linux(
    cargo: &str,
    root: &Path,
    target_dir: &Path,
    zig: &Result<Zig, String>,
) -> Result<Built, String> {
    let mut missing = Vec::new();
    if !rust_target_installed(AARCH64_TARGET) {
        missing.push(format!("`rustup target add {AARCH64_TARGET}`"));
    }
    if let Err(why) = zig {
        missing.push(format!("zig and cargo-zigbuild (there is {why})"));
    }
    if !missing.is_empty() {
        return Err(format!(
            "to cross-compile it, add {}",
            missing.join(" and ")
        ));
    }
    cargo_build(
        cargo,
        root,
        "zigbuild",
        Some(AARCH64_ZIG_TARGET),
        zig.as_ref().ok(),
    )?;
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
    // The glibc 2.17 builds' toolchain, said before the first build starts.
    let zig = if cfg!(target_os = "linux") {
        let zig = zig_toolchain(cargo, root);
        match &zig {
            Ok(z) => println!("fmu-build: the glibc 2.17 builds link with {}", z.shown),
            Err(why) => println!("fmu-build: no glibc 2.17 builds: there is {why}"),
        }
        zig
    } else {
        Err("no zig build on this host".into())
    };
    if linux_host {
        let (b, short_of_baseline) = linux64(cargo, root, target_dir, &zig)?;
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
        match aarch64_linux(cargo, root, target_dir, &zig) {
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
        cargo_build(cargo, root, "build", None, None)?;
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

#[cfg(test)]
mod tests {
    use super::*;

    const VENV: &str = "/ws/.venv/bin/python";

    /// [`find_zig`] with the environment `vars` and the programs `working` (each gives the
    /// version "0.13.0"; every other program fails).
    fn lookup(vars: &[(&str, &str)], working: &[&str]) -> Result<Zig, String> {
        find_zig(
            |name| {
                vars.iter()
                    .find(|(n, _)| *n == name)
                    .map(|(_, v)| OsString::from(v))
            },
            Path::new(VENV),
            |program, _args| {
                working
                    .iter()
                    .any(|w| OsStr::new(w) == program)
                    .then(|| "0.13.0".to_string())
            },
        )
    }

    #[test]
    fn without_the_variable_the_projects_venv_comes_first_and_is_handed_to_cargo_zigbuild() {
        let z = lookup(&[], &[VENV, "python3", "zig"]).unwrap();
        assert_eq!(z.python_for_zigbuild.as_deref(), Some(Path::new(VENV)));
        assert!(
            z.shown.contains("the project's venv, /ws/.venv/bin/python"),
            "{}",
            z.shown
        );
        assert!(z.shown.ends_with("zig 0.13.0"), "{}", z.shown);
    }

    #[test]
    fn the_variable_wins_over_the_venv_and_cargo_zigbuild_reads_it_itself() {
        let vars = [("CARGO_ZIGBUILD_PYTHON_PATH", "/opt/py")];
        let z = lookup(&vars, &[VENV, "/opt/py"]).unwrap();
        assert_eq!(z.python_for_zigbuild, None);
        assert!(
            z.shown.contains("/opt/py ($CARGO_ZIGBUILD_PYTHON_PATH)"),
            "{}",
            z.shown
        );
        // Set without ziglang: cargo-zigbuild goes on to zig, not to the venv.
        let z = lookup(&vars, &[VENV, "zig"]).unwrap();
        assert_eq!(z.python_for_zigbuild, None);
        assert!(z.shown.starts_with("zig on the PATH"), "{}", z.shown);
    }

    #[test]
    fn without_a_venv_python3_then_zig_as_cargo_zigbuild_finds_them() {
        let z = lookup(&[], &["python3", "zig"]).unwrap();
        assert_eq!(z.python_for_zigbuild, None);
        assert!(z.shown.contains("python3 on the PATH"), "{}", z.shown);
        let vars = [("CARGO_ZIGBUILD_ZIG_PATH", "/opt/zig/zig")];
        let z = lookup(&vars, &["/opt/zig/zig"]).unwrap();
        assert!(
            z.shown.contains("/opt/zig/zig ($CARGO_ZIGBUILD_ZIG_PATH)"),
            "{}",
            z.shown
        );
    }

    #[test]
    fn no_zig_says_everywhere_it_looked() {
        let e = lookup(&[], &[]).unwrap_err();
        assert!(
            e.contains("no /ws/.venv/bin/python with the ziglang module"),
            "{e}"
        );
        assert!(e.contains("no ziglang module in python3"), "{e}");
        assert!(e.contains("no zig on the PATH"), "{e}");
    }

    #[test]
    fn the_venv_python_is_under_the_workspace_root() {
        let p = venv_python(Path::new("/ws"));
        assert!(p.starts_with("/ws/.venv"), "{}", p.display());
    }
}
