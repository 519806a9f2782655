//! Where the tests find the FMUs that `cargo run --release -p fmu-build` wrote, shared by the
//! integration tests (`tests/common/mod.rs`), the importer's tests (`tests/harness/tests`) and
//! the second importer's (`tests/second-importer/tests`), each through `#[path]`. Standard
//! library only.
//!
//! The tests that load a built FMU are `#[ignore]`d with the reason "needs target/fmu: …", so
//! that a plain `cargo test` tests the working tree and nothing built from an earlier one; they
//! run with `cargo test -- --ignored` after fmu-build (scripts/test.sh runs every test with
//! `--include-ignored`). Run without the FMUs, the first such test ends the test program at
//! once with one line that says what to run, instead of each test panicking on its own.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Once;
use std::time::SystemTime;

/// The workspace root: the nearest folder above this crate's manifest that holds
/// `fmu-build/` (the root package's own folder, or two levels above the importers').
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .find(|d| d.join("fmu-build/Cargo.toml").is_file())
        .expect("the tests live inside the railvib workspace")
        .to_path_buf()
}

/// The folder fmu-build writes to: `$CARGO_TARGET_DIR/fmu` (a relative `CARGO_TARGET_DIR` is
/// taken from the workspace root, as fmu-build takes it), else `<workspace>/target/fmu`.
pub fn fmu_dir() -> PathBuf {
    let root = workspace_root();
    let target = match std::env::var_os("CARGO_TARGET_DIR") {
        Some(d) => root.join(d), // `join` keeps an absolute path as it is
        None => root.join("target"),
    };
    target.join("fmu")
}

/// Writes one line to the test program's real stderr: libtest captures only the `print!`
/// family, so this line is shown even when the program then exits.
fn say(line: &str) {
    let _ = writeln!(std::io::stderr(), "{line}");
}

/// `fmu_dir()/rel`, which fmu-build must have written. When it is missing, the test program
/// exits at once (status 1) with one line saying what to run first. When it is older than a
/// file of `src/`, one warning line (once per program): the tests then run the FMU as built
/// before that edit.
pub fn require(rel: &str) -> PathBuf {
    let path = fmu_dir().join(rel);
    let Ok(meta) = std::fs::metadata(&path) else {
        say(&format!(
            "{} is missing: run `cargo run --release -p fmu-build` first (it builds the FMUs \
             these tests load)",
            path.display()
        ));
        std::process::exit(1);
    };
    static STALE: Once = Once::new();
    if let (Ok(built), Some((newest, edited))) = (meta.modified(), newest_source()) {
        if edited > built {
            STALE.call_once(|| {
                say(&format!(
                    "warning: {} is older than {}: these tests load the FMU built before that \
                     edit; rebuild it with `cargo run --release -p fmu-build`",
                    path.display(),
                    newest.display()
                ))
            });
        }
    }
    path
}

/// The most recently modified file under the workspace's `src/`, and when.
fn newest_source() -> Option<(PathBuf, SystemTime)> {
    fn walk(dir: &Path, newest: &mut Option<(PathBuf, SystemTime)>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, newest);
            } else if let Ok(t) = e.metadata().and_then(|m| m.modified()) {
                if newest.as_ref().map(|(_, n)| t > *n).unwrap_or(true) {
                    *newest = Some((p, t));
                }
            }
        }
    }
    let mut newest = None;
    walk(&workspace_root().join("src"), &mut newest);
    newest
}
