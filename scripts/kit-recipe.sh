#!/usr/bin/env bash
# docs/regression-testing.md's "The recipe for your CI", run the way a user's CI runs it:
#   bash scripts/kit-recipe.sh [BUNDLES] [FMU_DIR]      (default target/cross-check, target/fmu)
# In a fresh temporary directory, outside the repository: the kit's three files copied into
# railvib-kit/ (the recipe's comment), the recommended subset of the bundles (2.0/*/linux64)
# into regression/cross-check, the shipped FMUs into fmus/; a fresh venv stands for
# actions/setup-python (its bin/ first on the PATH, so `python` and `pip` are the venv's); then
# every `run:` command of the recipe's YAML block, taken from the document itself, exactly as
# written. No project build is used: the copied kit cannot see target/. It must pass.
# Then the same pytest command with one deliberately changed FMU parameter (`--set c_zc=…`,
# the secondary damper 1 % softer; a start value, which is what a build with that default
# gives) must fail, in test_scenario_matches_its_reference only, and leave a plot for each
# failure.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD
bundles=$(realpath "${1:-target/cross-check}")
fmu_dir=$(realpath "${2:-target/fmu}")
doc=$repo/docs/regression-testing.md
SECONDS=0

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The recipe's commands: every `run:` of the YAML block under "The recipe for your CI" (a
# folded `run: >` block joined into one line, as YAML folds it).
mapfile -t commands < <(python3 - "$doc" <<'EOF'
import re, sys
text = open(sys.argv[1], encoding="utf-8").read()
block = re.search(r"### The recipe for your CI.*?```yaml\n(.*?)```", text, re.S).group(1)
lines = block.splitlines()
i = 0
while i < len(lines):
    m = re.match(r"^(\s*)- run: (.*)$", lines[i])
    i += 1
    if not m:
        continue
    if m.group(2).strip() == ">":
        parts = []
        while i < len(lines) and (lines[i].startswith(m.group(1) + "    ") or not lines[i].strip()):
            parts.append(lines[i].strip())
            i += 1
        print(" ".join(p for p in parts if p))
    else:
        print(m.group(2).strip())
EOF
)
[ ${#commands[@]} -ge 2 ] || { echo "kit-recipe: no run: commands found in $doc" >&2; exit 1; }
pytest_cmd=
for c in "${commands[@]}"; do [[ $c == *"-m pytest"* ]] && pytest_cmd=$c; done
[ -n "$pytest_cmd" ] || { echo "kit-recipe: the recipe has no pytest command" >&2; exit 1; }

cd "$work"
# the user's repository: the kit (the recipe's comment names its files), the committed subset of
# the bundles, the FMUs under test
mkdir -p railvib-kit/tests/python railvib-kit/python regression/cross-check/2.0 fmus
cp "$repo/tests/python/conftest.py" "$repo/tests/python/test_regression.py" railvib-kit/tests/python/
cp "$repo/python/railvib_crosscheck.py" railvib-kit/python/
for t in cs me; do
  mkdir -p "regression/cross-check/2.0/$t"
  cp -r "$bundles/2.0/$t/linux64" "regression/cross-check/2.0/$t/"
done
cp "$fmu_dir/RailVehicle.fmu" "$fmu_dir/RailBridge.fmu" fmus/
echo "kit-recipe: in $work: railvib-kit/, $(find regression/cross-check -name scenario.json | wc -l) bundles, fmus/"

python3 -m venv venv
export PATH="$work/venv/bin:$PATH"
unset PYTHONPATH VIRTUAL_ENV
for c in "${commands[@]}"; do
  echo "kit-recipe \$ $c"
  if [[ $c == pip* ]]; then
    bash -c "$c -q --disable-pip-version-check"
  else
    bash -c "$c -rs" | tee pass.log
  fi
done
# the two tests that need the project's own build or all its bundles say so and are skipped
grep -q "SKIPPED .*needs the project's build (target/release/railvib)" pass.log
grep -q "SKIPPED .*needs the project's build and all its bundles" pass.log
[ "$(grep -c '^SKIPPED' pass.log)" = 2 ] || { echo "kit-recipe: other tests were skipped" >&2; exit 1; }
echo "kit-recipe: the recipe passes on the shipped FMUs ($SECONDS s so far)"

# The deliberately changed FMU: c_zc 1 % lower.
c_zc=$(python -c "
from fmpy import read_model_description
print(0.99 * float({v.name: v.start for v in read_model_description('fmus/RailVehicle.fmu').modelVariables}['c_zc']))")
rm -rf regression-plots
set +e
# (the 8 CS bundles of the vehicle run first; --maxfail 8 leaves out the two ME runs, 30 s of
# CVode, which the passing half ran)
bash -c "$pytest_cmd --set c_zc=$c_zc -k matches_its_reference --maxfail 8" > changed.log
rc=$?
set -e
tail -n 15 changed.log
failed=$(grep -c '^FAILED' changed.log || true)
if [ $rc != 1 ] || [ "$failed" = 0 ] || grep '^FAILED' changed.log | grep -qv 'test_scenario_matches_its_reference'; then
  echo "kit-recipe: with c_zc = $c_zc (1 % softer) the recipe must fail its scenarios (exit $rc, $failed failed)" >&2
  exit 1
fi
[ "$(find regression-plots -name '*.png' | wc -l)" = "$failed" ] || { echo "kit-recipe: a failure without its plot" >&2; exit 1; }
echo "kit-recipe: c_zc 1 % softer fails $failed bundles, each with its plot; $SECONDS s in all"
