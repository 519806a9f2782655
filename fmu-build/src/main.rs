//! `cargo run -p fmu-build --release [-- --check | --all-platforms]`
//!
//! Builds `target/fmu/RailVehicle.fmu`, `target/fmu/RailBridge.fmu` and `target/fmu/RailTrack.fmu`
//! from the one cdylib:
//! 1. builds the library for every platform this machine can build ([`platforms`]: linux64 at
//!    the glibc 2.17 baseline with cargo-zigbuild, win64 with mingw-w64), checks each binary
//!    ([`fmu_build::inspect`]) and says which platforms it left out and how to add them
//!    (`--all-platforms` fails then);
//! 2. writes each model's generated modelDescription.xml (checked in:
//!    `modelDescription/modelDescription.xml` for RailVehicle,
//!    `modelDescription/RailBridge/modelDescription.xml` for RailBridge);
//! 3. generates each `documentation/index.html` from the same tables;
//! 4. stages each FMU layout in `target/fmu/<modelIdentifier>/` and zips it (deflate, forward
//!    slashes, fixed timestamps) into `target/fmu/<modelIdentifier>.fmu`:
//!    `modelDescription.xml`, `binaries/<platform>/<modelIdentifier>.<ext>` (the same library
//!    under each name: `fmi2Instantiate` picks the model by the GUID), `resources/README.txt`,
//!    `documentation/index.html`;
//!
//!    The FMI 3.0 editions (same library, which exports the `fmi3*` functions too) go to
//!    `target/fmu/fmi3/<modelIdentifier>.fmu`, with `binaries/<platform tuple>/`
//!    (`x86_64-linux`, `x86_64-windows`, `aarch64-linux`) and the modelDescription.xml checked in under
//!    `modelDescription/fmi3/<modelIdentifier>/`;
//! 5. packs both FMI 2.0 FMUs with the vehicle–bridge system structure into
//!    `target/fmu/VehicleBridge.ssp` ([`ssp`]);
//! 6. packs RailVehicle and RailTrack (FMI 2.0) with the vehicle–track system structure into
//!    `target/fmu/VehicleTrack.ssp`, and RailVehicle and RailBridge with its track layer into
//!    `target/fmu/VehicleTrackBridge.ssp` ([`ssp_track`]).
//!
//! `--check` builds nothing: it fails (exit 1) when a checked-in modelDescription.xml is not
//! what the code generates.
//!
//! The target directory is `$CARGO_TARGET_DIR` if set, else `<workspace>/target`.

mod doc;
mod platforms;
mod ssp;
mod ssp_track;

use railvib::fmi2;
use railvib::fmi3;
use railvib::fmu::{bridge, track, vehicle};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

/// One FMU to build: its modelIdentifier, generated modelDescription.xml (and where it is
/// checked in, relative to the workspace), documentation page.
struct FmuSpec {
    id: &'static str,
    /// 2 or 3: the FMI edition (3.0's go to `target/fmu/fmi3/`, with 3.0's platform tuples).
    fmi: u8,
    xml: String,
    checked_in: &'static str,
    doc: String,
}

fn fmus() -> Vec<FmuSpec> {
    vec![
        FmuSpec {
            id: vehicle::MODEL_IDENTIFIER,
            fmi: 2,
            xml: fmi2::vehicle_model_description_xml(),
            checked_in: "modelDescription/modelDescription.xml",
            doc: doc::vehicle_html(),
        },
        FmuSpec {
            id: bridge::MODEL_IDENTIFIER,
            fmi: 2,
            xml: fmi2::bridge_model_description_xml(),
            checked_in: "modelDescription/RailBridge/modelDescription.xml",
            doc: doc::bridge_html(),
        },
        FmuSpec {
            id: bridge::TRACK_MODEL_IDENTIFIER,
            fmi: 2,
            xml: fmi2::bridge_track_model_description_xml(),
            checked_in: "modelDescription/RailBridgeTrack/modelDescription.xml",
            doc: doc::bridge_track_html(),
        },
        FmuSpec {
            id: track::MODEL_IDENTIFIER,
            fmi: 2,
            xml: fmi2::track_model_description_xml(),
            checked_in: "modelDescription/RailTrack/modelDescription.xml",
            doc: doc::track_html(),
        },
        FmuSpec {
            id: vehicle::MODEL_IDENTIFIER,
            fmi: 3,
            xml: fmi3::vehicle_model_description_xml(),
            checked_in: "modelDescription/fmi3/RailVehicle/modelDescription.xml",
            doc: doc::fmi3_html(doc::vehicle_html(), vehicle::GUID, fmi3::vehicle_view()),
        },
        FmuSpec {
            id: bridge::MODEL_IDENTIFIER,
            fmi: 3,
            xml: fmi3::bridge_model_description_xml(),
            checked_in: "modelDescription/fmi3/RailBridge/modelDescription.xml",
            doc: doc::fmi3_html(doc::bridge_html(), bridge::GUID, fmi3::bridge_view()),
        },
        FmuSpec {
            id: bridge::TRACK_MODEL_IDENTIFIER,
            fmi: 3,
            xml: fmi3::bridge_track_model_description_xml(),
            checked_in: "modelDescription/fmi3/RailBridgeTrack/modelDescription.xml",
            doc: doc::fmi3_html(
                doc::bridge_track_html(),
                bridge::TRACK_GUID,
                fmi3::bridge_track_view(),
            ),
        },
        FmuSpec {
            id: track::MODEL_IDENTIFIER,
            fmi: 3,
            xml: fmi3::track_model_description_xml(),
            checked_in: "modelDescription/fmi3/RailTrack/modelDescription.xml",
            doc: doc::fmi3_html(doc::track_html(), track::GUID, fmi3::track_view()),
        },
    ]
}

fn resources_readme(id: &str) -> String {
    format!(
        "{id} needs no resource files: every constant is a parameter (see \
         documentation/index.html). This folder exists because importers pass its location to \
         fmi2Instantiate / fmi3Instantiate….\n"
    )
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("fmu-build lives inside the workspace")
        .to_path_buf()
}

fn target_dir(root: &Path) -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(d) => {
            let d = PathBuf::from(d);
            if d.is_absolute() {
                d
            } else {
                root.join(d)
            }
        }
        None => root.join("target"),
    }
}

fn fail(msg: impl std::fmt::Display) -> ExitCode {
    eprintln!("fmu-build: {msg}");
    ExitCode::FAILURE
}

fn check(root: &Path) -> ExitCode {
    let mut status = ExitCode::SUCCESS;
    for f in fmus() {
        let path = root.join(f.checked_in);
        match fs::read_to_string(&path) {
            Ok(s) if s == f.xml => println!("fmu-build: {} is up to date", path.display()),
            Ok(_) => {
                status = fail(format!(
                    "{} differs from the generated modelDescription.xml of {}: run `cargo run -p fmu-build --release`",
                    path.display(),
                    f.id
                ))
            }
            Err(e) => status = fail(format!("cannot read {}: {e}", path.display())),
        }
    }
    status
}

fn write_file(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        fs::create_dir_all(dir)?;
    }
    fs::write(path, bytes)
}

fn zip_fmu(fmu: &Path, entries: &[(String, Vec<u8>, u32)]) -> zip::result::ZipResult<()> {
    let file = fs::File::create(fmu)?;
    let mut zip = ZipWriter::new(file);
    let base = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default());
    let mut dirs: Vec<String> = Vec::new();
    for (name, _, _) in entries {
        for (i, _) in name.match_indices('/') {
            let dir = name[..=i].to_string();
            if !dirs.contains(&dir) {
                dirs.push(dir);
            }
        }
    }
    for d in &dirs {
        zip.add_directory(d.as_str(), base.unix_permissions(0o755))?;
    }
    for (name, bytes, mode) in entries {
        debug_assert!(!name.contains('\\'));
        zip.start_file(name.as_str(), base.unix_permissions(*mode))?;
        zip.write_all(bytes)?;
    }
    zip.finish()?;
    Ok(())
}

const USAGE: &str = "usage: cargo run -p fmu-build --release [-- --check | --all-platforms]
  (none)           build the FMUs with every platform this machine can build, and say which
                   were left out and how to add them
  --all-platforms  the same, but fail unless linux64 (at the glibc 2.17 baseline), win64 and,
                   on an x86_64 Linux host, aarch64-linux are all built (CI)
  --check          only verify that the checked-in modelDescription.xml files are current
  --ssp-coaches N FILE
                   write the SSP of a train of N coaches (1 … 16: vehicle1 … vehicleN on one
                   bridge with n_loads = 4N) to FILE from the FMUs already built in
                   target/fmu (build them first)";

/// `--ssp-coaches N FILE`: the N-coach SSP from the FMUs in `target/fmu`.
fn train_ssp(root: &Path, n: &str, out: &Path) -> ExitCode {
    let Ok(coaches) = n.parse::<usize>() else {
        return fail(format!(
            "--ssp-coaches {n}: not a number of coaches\n{USAGE}"
        ));
    };
    let dir = target_dir(root).join("fmu");
    let setup = ssp::SystemSetup {
        coaches,
        ..ssp::SystemSetup::default()
    };
    if let Err(e) = ssp::write_ssp(
        out,
        &dir.join("RailVehicle.fmu"),
        &dir.join("RailBridge.fmu"),
        &setup,
    ) {
        return fail(format!("cannot write {}: {e}", out.display()));
    }
    println!("fmu-build: wrote {} ({coaches} coaches)", out.display());
    ExitCode::SUCCESS
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let root = workspace_root();
    let require_all = match args
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>()
        .as_slice()
    {
        [] => false,
        ["--all-platforms"] => true,
        ["--check"] => return check(&root),
        ["--ssp-coaches", n, file] => return train_ssp(&root, n, Path::new(file)),
        _ => return fail(USAGE),
    };

    // 1. The shared library, once per platform.
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let target = target_dir(&root);
    let builds = match platforms::build_all(&cargo, &root, &target) {
        Ok(b) => b,
        Err(e) => return fail(e),
    };
    for b in &builds.built {
        println!("fmu-build: {}: {}", b.fmi3_platform, b.note);
    }
    for l in &builds.left_out {
        println!("fmu-build: left out {}: {}", l.folder, l.why);
    }
    if require_all && builds.left_out.iter().any(|l| l.required) {
        return fail("--all-platforms: a platform was left out (above)");
    }
    if builds.built.is_empty() {
        return fail("no platform could be built");
    }

    let out_dir = target.join("fmu");
    for f in fmus() {
        // 2. modelDescription.xml (checked in).
        let md_path = root.join(f.checked_in);
        if fs::read_to_string(&md_path).ok().as_deref() != Some(f.xml.as_str()) {
            if let Err(e) = write_file(&md_path, f.xml.as_bytes()) {
                return fail(format!("cannot write {}: {e}", md_path.display()));
            }
            println!("fmu-build: wrote {}", md_path.display());
        }

        // 3. + 4. Stage and zip.
        let id = f.id;
        let mut entries: Vec<(String, Vec<u8>, u32)> = vec![
            ("modelDescription.xml".into(), f.xml.into_bytes(), 0o644),
            (
                "resources/README.txt".into(),
                resources_readme(id).into_bytes(),
                0o644,
            ),
            ("documentation/index.html".into(), f.doc.into_bytes(), 0o644),
        ];
        // The same library under each model's name: fmi2Instantiate picks the model by GUID,
        // fmi3Instantiate… by the instantiation token. FMI 2.0 names no folder for some
        // platforms (aarch64-linux): those binaries go into the FMI 3.0 archives only.
        for b in &builds.built {
            let folder = if f.fmi == 3 {
                b.fmi3_platform
            } else if let Some(folder) = b.fmi2_folder {
                folder
            } else {
                continue;
            };
            entries.push((
                format!("binaries/{folder}/{id}.{}", b.extension),
                b.bytes.clone(),
                0o755,
            ));
        }
        let edition_dir = if f.fmi == 3 {
            out_dir.join("fmi3")
        } else {
            out_dir.clone()
        };
        let stage = edition_dir.join(id);
        let _ = fs::remove_dir_all(&stage);
        for (name, bytes, _) in &entries {
            if let Err(e) = write_file(&stage.join(name), bytes) {
                return fail(format!("cannot stage {name}: {e}"));
            }
        }
        let fmu = edition_dir.join(format!("{id}.fmu"));
        if let Err(e) = zip_fmu(&fmu, &entries) {
            return fail(format!("cannot write {}: {e}", fmu.display()));
        }
        println!("fmu-build: wrote {}", fmu.display());
    }

    // 5. The SSP of the coupled vehicle–bridge system, holding both FMUs.
    let ssp_path = out_dir.join("VehicleBridge.ssp");
    if let Err(e) = ssp::write_ssp(
        &ssp_path,
        &out_dir.join("RailVehicle.fmu"),
        &out_dir.join("RailBridge.fmu"),
        &ssp::SystemSetup::default(),
    ) {
        return fail(format!("cannot write {}: {e}", ssp_path.display()));
    }
    println!("fmu-build: wrote {}", ssp_path.display());
    // 6. The SSP of the vehicle on the plain line (RailTrack).
    let ssp_path = out_dir.join("VehicleTrack.ssp");
    if let Err(e) = ssp_track::write_ssp(
        &ssp_path,
        &out_dir.join("RailVehicle.fmu"),
        &out_dir.join("RailTrack.fmu"),
        &ssp_track::TrackSetup::default(),
    ) {
        return fail(format!("cannot write {}: {e}", ssp_path.display()));
    }
    println!("fmu-build: wrote {}", ssp_path.display());
    // 7. The SSP of the vehicle over the bridge on its track layer.
    let ssp_path = out_dir.join("VehicleTrackBridge.ssp");
    if let Err(e) = ssp_track::write_ssp(
        &ssp_path,
        &out_dir.join("RailVehicle.fmu"),
        &out_dir.join("RailBridgeTrack.fmu"),
        &ssp_track::TrackSetup::on_bridge(),
    ) {
        return fail(format!("cannot write {}: {e}", ssp_path.display()));
    }
    println!("fmu-build: wrote {}", ssp_path.display());
    ExitCode::SUCCESS
}
