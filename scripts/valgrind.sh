#!/usr/bin/env bash
# Leaks and memory errors of the FMU binary: CYCLES (default 10 000) life cycles of
# instantiate / setup / initialise / step / FMU state get, serialize, deserialize, set, free /
# terminate / reset / free, each cycle with one RailVehicle and one RailBridge instance, through
# the real shared libraries of RailVehicle.fmu and RailBridge.fmu (dlopen by the project's
# importer, examples/fmu_cycles.rs), under
#   valgrind --leak-check=full --error-exitcode=1
# Passes only with 0 errors and 0 bytes definitely lost (possible leaks count as errors too;
# scripts/valgrind.supp names the one block of the Rust runtime that is excused).
#   bash scripts/valgrind.sh [CYCLES]
# Uses $CARGO_TARGET_DIR (default target/); the valgrind log is left in
# $CARGO_TARGET_DIR/valgrind-fmu_cycles.log. Takes a few minutes for 10 000 cycles.
set -euo pipefail
cd "$(dirname "$0")/.."
CYCLES="${1:-10000}"
TARGET="${CARGO_TARGET_DIR:-$PWD/target}"
if ! command -v valgrind >/dev/null; then
  echo "valgrind is not installed (Debian: apt-get install valgrind)" >&2
  exit 2
fi
cargo run --release -q -p fmu-build
cargo build --release -q --example fmu_cycles
LOG="$TARGET/valgrind-fmu_cycles.log"
set +e
valgrind --leak-check=full --error-exitcode=1 --errors-for-leak-kinds=definite,possible \
  --suppressions=scripts/valgrind.supp --log-file="$LOG" \
  "$TARGET/release/examples/fmu_cycles" "$TARGET/fmu/RailVehicle.fmu" "$CYCLES" \
  "$TARGET/fmu/RailBridge.fmu"
rc=$?
set -e
grep -E "ERROR SUMMARY|definitely lost|indirectly lost|possibly lost|still reachable|total heap usage|All heap blocks" "$LOG" | sed 's/^==[0-9]*== */valgrind: /'
if [ "$rc" -ne 0 ]; then
  echo "valgrind: FAILED (exit $rc); full log: $LOG" >&2
  exit "$rc"
fi
echo "valgrind: OK ($CYCLES cycles, 0 errors, nothing definitely lost)"
