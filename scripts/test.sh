#!/usr/bin/env bash
# The README's test command: sets up what it needs on a fresh machine, then runs every test.
#   bash scripts/test.sh
# Steps: formatting, lints and docs; the FMUs for every platform (linux64 at the glibc 2.17
# baseline with zig, win64 cross-compiled with mingw-w64, and the aarch64-linux library at the
# same baseline with zig, for the FMI 3.0 FMUs); the Rust test suite on Linux (unit,
# integration, the project's own FMI importer, the `fmi` crate as a second importer); the
# library's tests and the FMU tests again as aarch64 programs under qemu-user against the
# aarch64 library (its rides compared bit for bit with the x86_64 binary's); the importer and
# the FMU suites again as Windows programs under Wine against the win64 DLLs; the external
# validation with fmpy in a Python venv, the cross-check bundles of the regression kit and its
# tests, and the kit's CI recipe run as a user runs it (docs/regression-testing.md).
set -euo pipefail
cd "$(dirname "$0")/.."

# Each step prints the seconds spent so far, so a CI log shows where the time goes.
step() { printf '\n==> [%d s] %s\n' "$SECONDS" "$*"; }
SECONDS=0
target_dir="${CARGO_TARGET_DIR:-target}"

# Disk. A run needs about 6 GB beside the system packages: the venv 1 GB, target/ 4.7 GB at its
# peak. Where space is short (under 12 GB free on the target directory's disk at the start), or
# under CI (a fresh machine each time, nothing to keep), each build is removed once its tests have
# run: target/debug (clippy's and cargo doc's) after the lints, the aarch64 build after qemu, the
# Windows build and the Wine prefix after Wine. The next run then builds them again.
mkdir -p "$target_dir"
free_kb=$(df -Pk "$target_dir" | awk 'NR == 2 { print $4 }')
if [ -n "${CI:-}" ] || [ "${free_kb:-0}" -lt $((12 * 1024 * 1024)) ]; then prune=1; else prune=0; fi
printf 'scripts/test.sh: %s GB free on the disk of %s; builds removed after their tests: %s\n' \
  "$((free_kb / 1024 / 1024))" "$target_dir" "$([ $prune = 1 ] && echo yes || echo no)"
# prune DIR...: remove build products no later step reads (only when `prune` is set)
prune() {
  [ "$prune" = 1 ] || return 0
  local d
  for d in "$@"; do
    [ -e "$d" ] || continue
    printf 'scripts/test.sh: removing %s (%s), no later step reads it\n' "$d" "$(du -sh "$d" | cut -f1)"
    rm -rf "$d"
  done
}

step "toolchain components (rustfmt, clippy, the x86_64-pc-windows-gnu and aarch64-unknown-linux-gnu standard libraries)"
rustup component add rustfmt clippy >/dev/null 2>&1 || true
rustup target add x86_64-pc-windows-gnu aarch64-unknown-linux-gnu >/dev/null

# System packages: libclang for the second importer (the `fmi` crate generates its bindings
# with bindgen); libatomic for libcosimpy, the second SSP master of tests/python; mingw-w64 to
# cross-compile the win64 DLL and the Windows test programs; Wine to run them; Debian's aarch64
# cross gcc and glibc (/usr/aarch64-linux-gnu) to link the aarch64 test programs, qemu-user to
# run them (.cargo/config.toml).
missing=()
ldconfig=$(command -v ldconfig || echo /sbin/ldconfig)
"$ldconfig" -p 2>/dev/null | grep -q 'libclang[-.0-9]*\.so' || missing+=(libclang-dev)
"$ldconfig" -p 2>/dev/null | grep -q 'libatomic\.so\.1' || missing+=(libatomic1)
# Debian's own python3 makes venvs only with python3-venv (ensurepip).
python3 -c 'import ensurepip' 2>/dev/null || missing+=(python3-venv)
command -v x86_64-w64-mingw32-gcc >/dev/null || missing+=(gcc-mingw-w64-x86-64)
command -v wine64 >/dev/null || [ -x /usr/lib/wine/wine64 ] || missing+=(wine64)
command -v wine >/dev/null || missing+=(wine)
command -v qemu-aarch64 >/dev/null || missing+=(qemu-user)
command -v aarch64-linux-gnu-gcc >/dev/null || missing+=(gcc-aarch64-linux-gnu)
[ -e /usr/aarch64-linux-gnu/lib/libc.so ] || missing+=(libc6-dev-arm64-cross)
if [ ${#missing[@]} -gt 0 ]; then
  step "installing ${missing[*]}"
  sudo_if_needed=()
  [ "$(id -u)" = 0 ] || sudo_if_needed=(sudo)
  "${sudo_if_needed[@]}" apt-get update -qq
  "${sudo_if_needed[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
  # the downloaded .deb files (several hundred MB with Wine and mingw-w64) are not needed again
  "${sudo_if_needed[@]}" apt-get clean
fi

step "Python venv (fmpy, libcosimpy for the tests; ziglang, the linker of the glibc 2.17 build)"
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/pip install -q --disable-pip-version-check -r scripts/requirements-build.txt -r tests/python/requirements.txt
export CARGO_ZIGBUILD_PYTHON_PATH="$PWD/.venv/bin/python"

if ! cargo zigbuild --help >/dev/null 2>&1; then
  step "cargo install cargo-zigbuild"
  cargo install --locked --quiet cargo-zigbuild@0.25.0
fi

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy --all-targets -- -D warnings (Linux, and the Windows build of the suite)"
cargo clippy --workspace --all-targets -- -D warnings
cargo clippy --target x86_64-pc-windows-gnu -p railvib -p fmi-harness -p fmu-build --all-targets -- -D warnings
cargo clippy --lib -p railvib --no-default-features -- -D warnings

step "the FMU's library depends on no CLI crate and no FMI importer (railvib without the cli feature)"
fmu_deps=$(cargo tree -p railvib --no-default-features -e normal --prefix none)
if grep -E '^(clap|fmi-harness|plotters|indicatif|rayon) ' <<<"$fmu_deps"; then
  echo "the FMU's dependency graph contains the crates above" >&2
  exit 1
fi

step "the import graph of src/ has no circle; the model layer names no FMI edition; fmi2 and fmi3 import nothing of each other"
python3 scripts/check-imports.py --rules

step "the relative links and #anchors of README.md and docs/*.md resolve"
python3 scripts/check-doc-links.py

step "cargo doc (warnings denied)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet
# every later build is --release: the dev profile's artifacts were the lints' and the docs'
prune "$target_dir/debug" "$target_dir/x86_64-pc-windows-gnu/debug"

step "modelDescription.xml files are what the variable tables generate"
cargo run --release -q -p fmu-build -- --check

step "build the FMUs (2.0: linux64 at glibc 2.17, win64; the 3.0 editions in target/fmu/fmi3 also aarch64-linux) and the SSP"
cargo run --release -q -p fmu-build -- --all-platforms

# `--include-ignored`: the tests that load the built FMUs are #[ignore]d, so that a plain
# `cargo test` on a fresh clone tests the working tree only (CONTRIBUTING.md); here, with the
# FMUs just built, every test runs. No test is ignored for another reason.
step "cargo test (workspace, Linux, against binaries/linux64; every test, the FMU ones included)"
cargo test --workspace --release -- --include-ignored

step "cargo test as aarch64 programs under qemu (the library's tests; the FMU tests against target/fmu/binaries/aarch64-linux)"
# Cross-compiled for aarch64-unknown-linux-gnu; .cargo/config.toml runs each program under
# qemu-aarch64. The library's unit tests (every fmi2 and fmi3 C function in-process, the models,
# the step kernel against its fused reference) and the integration tests that load the aarch64
# library through the importer (tests/common: FMI 2.0 names no aarch64 folder, so the 2.0
# archive's files with that library): harmonic response against the FRF and bad input
# (fmu_end_to_end), the bridge FMU (bridge_fmu), instances on several threads (fmu_threads), and
# cross_platform_state, which repeats the rides and the vehicle–bridge passage the x86_64 suite
# just recorded and requires the same bits; the importer's own tests (the variadic logger
# callback, Model Exchange through dlopen, and tests/harness/tests/fmi3.rs: the FMI 3.0
# editions, loaded from their own binaries/aarch64-linux, against 2.0 bit for bit). Left to
# x86_64, where they take seconds and here minutes each: four statistical tests of the library's
# analyses (a long profile's spectrum, the comfort P95 model, the generator's ride against the
# frequency domain, the parallel FRF sweep), whose arithmetic the bitwise comparison covers; the
# co-simulation master's error and order studies (cosim::, 90 s here; one such passage is
# compared bit for bit); the bridge FMU under trains of 40 loads (three tests of bridge_fmu::,
# 6 s on x86_64; cross_platform_state:: repeats a 40-load ride bit for bit); and the tests that
# start the `railvib` program (no binfmt registration for qemu here). The integration tests are
# one program (tests/integration), its modules chosen by name.
# The track model's closed-form checks (track::tests:: and the track layer's,
# track_on_span::tests::, 30 s on x86_64, minutes under qemu) stay on x86_64; RailTrack.fmu, which runs the track, is checked here by its unit tests (fmu::track::,
# the FMI call-sequence tests) and track_fmu::railtrack_fmu_… (its static deflection against the
# closed form, a passage, FMU states bit for bit, bad input), and RailBridge's track layer by
# bridge_track_fmu::railbridge_track_layer_… (the same checks for the track on the span), and
# RailBridgeTrack, RailBridge with the layer on by default, by bridge_track_fmu::railbridgetrack_fmu_….
cargo test --release --target aarch64-unknown-linux-gnu -p railvib --lib -- \
  --skip track::tests:: --skip track_on_span::tests:: \
  --skip long_profile_matches_spectrum --skip p95_model_against_simulation \
  --skip generator_ride_matches_the_frequency_domain_rms \
  --skip sweep_equals_pointwise_and_parallel_equals_serial
cargo test --release --target aarch64-unknown-linux-gnu -p railvib --test integration -- \
  --include-ignored cross_platform_state:: fmu_end_to_end:: bridge_fmu:: fmu_threads:: \
  track_fmu::railtrack_fmu bridge_track_fmu::railbridge_track_layer \
  bridge_track_fmu::railbridgetrack_fmu \
  --skip forty_moving_loads_match_frybas_series --skip a_train_of_forty_loads
cargo test --release --target aarch64-unknown-linux-gnu -p fmi-harness -- --include-ignored
prune "$target_dir/aarch64-unknown-linux-gnu"

step "cargo test as Windows programs under Wine (the importer and the FMU suites, against binaries/win64)"
# Every test of the library (but track::tests:: and track_layer::, as above, the 80-s
# co-simulations of a coach over RailBridge's track layer, with and without the wheelsets on
# it, by the importer and by `railvib cosim --track`, and their library twin
# partitioned::tests::, whose FMU checks and SSP run), the CLI and the
# importer, cross-compiled for x86_64-pc-windows-gnu;
# .cargo/config.toml runs each program with scripts/wine/run.sh. The second importer (the `fmi`
# crate) is left to Linux: its bindgen would need libclang with the mingw headers.
cargo test --release --target x86_64-pc-windows-gnu -p railvib -p fmi-harness -- --include-ignored \
  --skip track::tests:: --skip track_layer:: \
  --skip the_cosimulated_vehicle_on_railbridge_with_its_track_layer \
  --skip the_vehicle_on_railbridge_carrying_its_wheelsets --skip partitioned::tests:: \
  --skip railvib_cosim_on_the_track
scripts/wine/run.sh --stop
prune "$target_dir/x86_64-pc-windows-gnu"
[ -n "${RAILVIB_WINEPREFIX:-}" ] || prune "$target_dir/wine-prefix"  # only the default prefix

fmu_dir="$target_dir/fmu"
for fmu in RailVehicle RailBridge RailBridgeTrack RailTrack \
  fmi3/RailVehicle fmi3/RailBridge fmi3/RailBridgeTrack fmi3/RailTrack; do
  step "fmpy validate $fmu.fmu"
  .venv/bin/fmpy validate "$fmu_dir/$fmu.fmu"
done
step "cross-check bundles (python/railvib_crosscheck.py: every scenario, interface and platform; each reference checked against the FMU)"
.venv/bin/python python/railvib_crosscheck.py target/cross-check --fmu-dir "$fmu_dir" \
  --railvib "$target_dir/release/railvib"
step "Python tests (fmpy against the FMU and the library; the regression kit against the bundles; Dask sweeps)"
# On both cores, each test file on one worker (its module fixtures built once); the slowest
# tests listed, so a CI log shows where the time goes.
.venv/bin/python -m pytest -q -n 2 --dist loadfile --durations=12 tests/python
step "the regression kit's CI recipe as a user runs it (docs/regression-testing.md: a fresh venv, the kit copied out, 2.0/*/linux64; passes, then fails on c_zc 1 % softer)"
bash scripts/kit-recipe.sh target/cross-check "$fmu_dir"

printf '\nscripts/test.sh: %s GB free at the end\n' "$(($(df -Pk "$target_dir" | awk 'NR == 2 { print $4 }') / 1024 / 1024))"
printf '\nscripts/test.sh: all passed in %d min %d s\n' $((SECONDS / 60)) $((SECONDS % 60))
