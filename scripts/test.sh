#!/usr/bin/env bash
# The README's test command: sets up what it needs on a fresh machine, then runs every test.
#   bash scripts/test.sh
# Steps: formatting and lints; the FMU build; the Rust test suite (unit, integration, the
# project's own FMI importer); the external validation with fmpy in a Python venv.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "toolchain components"
rustup component add rustfmt clippy >/dev/null 2>&1 || true

# System libraries: libclang for the second importer (the `fmi` crate generates its bindings
# with bindgen); libatomic for libcosimpy, the second SSP master of tests/python (it comes with
# gcc on most machines).
missing=()
ldconfig -p 2>/dev/null | grep -q 'libclang[-.0-9]*\.so' || missing+=(libclang-dev)
ldconfig -p 2>/dev/null | grep -q 'libatomic\.so\.1' || missing+=(libatomic1)
if [ ${#missing[@]} -gt 0 ]; then
  step "installing ${missing[*]}"
  sudo_if_needed=()
  [ "$(id -u)" = 0 ] || sudo_if_needed=(sudo)
  "${sudo_if_needed[@]}" apt-get update -qq
  "${sudo_if_needed[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
fi

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy --all-targets -- -D warnings"
cargo clippy --workspace --all-targets -- -D warnings

step "modelDescription/modelDescription.xml is what the variable table generates"
cargo run --release -q -p fmu-build -- --check

step "build the FMU (target/fmu/RailVehicle.fmu)"
cargo run --release -q -p fmu-build

step "cargo test (workspace)"
cargo test --workspace --release

step "Python venv with fmpy"
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/pip install -q --disable-pip-version-check -r tests/python/requirements.txt
fmu_dir="${CARGO_TARGET_DIR:-target}/fmu"
for fmu in RailVehicle RailBridge; do
  step "fmpy validate $fmu.fmu"
  .venv/bin/fmpy validate "$fmu_dir/$fmu.fmu"
done
step "Python tests (fmpy against the FMU and the library)"
.venv/bin/python -m pytest -q tests/python
