"""The regression kit: any build of RailVehicle.fmu / RailBridge.fmu against the cross-check
bundles' references.

    .venv/bin/python -m pytest tests/python/test_regression.py [--fmu PATH ...] [--bundles DIR]
        [--plots DIR] [--band strict|fmpy] [--set NAME=VALUE ...]

For every bundle of the FMU's FMI version and interface (this machine's platform), the scenario
runs through fmpy's simulate_fmu with the bundle's start values and input table, and each output
is checked against the bundle's reference in one of two bands; a run passes with no sample
outside:

* strict (the default): the reference ± tol × its range at every reference sample, tol from the
  bundle's scenario.json = the reference's stated error + 1.2 × the FMU's discretisation error at
  the bundle's step (estimated by step doubling when the bundle was made);
* fmpy: fmpy.util.validate_signal's band (the FMI cross-check's construction: the reference
  resampled, widened by a min/max filter of dx = 3 samples and by dy = 1 % of its range).

On failure, a plot of result, reference and band is written to --plots. The references are not
the FMU's output (python/railvib_crosscheck.py). Tests that need the project's own build
(target/fmu, target/release/railvib) or all of its bundles are skipped, saying so, in a kit
copied out of the repository.
"""
import json
import pathlib
import sys

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.util import read_csv

from conftest import ROOT

sys.path.insert(0, str(ROOT / "python"))
import railvib_crosscheck as kit  # noqa: E402

HOST = {"2.0": "linux64", "3.0": "x86_64-linux"}
# Without --fmu: the FMI 2.0 builds (CI time); the 3.0 editions with
# --fmu target/fmu/fmi3/RailVehicle.fmu --fmu target/fmu/fmi3/RailBridge.fmu
DEFAULT_FMUS = [ROOT / "target" / "fmu" / n for n in ("RailVehicle.fmu", "RailBridge.fmu")]


def _fmus(config):
    return [pathlib.Path(p) for p in config.getoption("--fmu")] or DEFAULT_FMUS


def pytest_generate_tests(metafunc):
    if "case" not in metafunc.fixturenames:
        return
    bundles = pathlib.Path(metafunc.config.getoption("--bundles"))
    cases, ids = [], []
    known = set()
    for fmu in _fmus(metafunc.config):
        md = read_model_description(str(fmu))
        known |= {v.name for v in md.modelVariables}
        version = "3.0" if md.fmiVersion.startswith("3") else "2.0"
        model = (md.coSimulation or md.modelExchange).modelIdentifier
        for fmi_type in ("cs", "me"):
            base = bundles / version / fmi_type / HOST[version] / kit.TOOL / kit.VERSION
            for d in sorted(base.glob(f"{model}_*")) if base.is_dir() else []:
                cases.append((fmu, version, fmi_type, d))
                ids.append(f"{version}-{fmi_type}-{d.name}")
    unknown = sorted(set(parse_sets(metafunc.config)) - known)
    if unknown:
        # a misspelt --set must not pass as an unchanged FMU
        raise pytest.UsageError(f"--set: no FMU under test has {', '.join(unknown)}")
    if not cases:
        # an empty kit must not pass silently
        cases, ids = [(None, None, None, bundles)], ["no-bundles"]
    metafunc.parametrize("case", cases, ids=ids)


def load(bundle):
    sc = json.loads((bundle / "scenario.json").read_text())
    inp = bundle / f"{bundle.name}_in.csv"
    inputs = read_csv(str(inp)) if inp.exists() else None
    reference = read_csv(str(bundle / f"{bundle.name}_ref.csv"))
    return sc, inputs, reference


def check(fmu, sc, fmi_type, inputs, reference, plots, tag, start_values=None, band="strict", result=None):
    """Runs (unless given the result) and compares in `band`; on failure writes the plot.
    Returns {signal: outlier fraction/error} (and "plot")."""
    ftype = "CoSimulation" if fmi_type == "cs" else "ModelExchange"
    if result is None:
        result = kit.run_fmu(fmu, sc, ftype, inputs, start_values=start_values)
    cmp = kit.compare(result, reference, band, kit.strict_tolerances(sc))
    if any(c["outliers"] > 0 for c in cmp.values()):
        plots.mkdir(parents=True, exist_ok=True)
        png = plots / f"{tag}.png"
        kit.plot(png, result, reference, cmp, f"{tag} ({band} band): {fmu}")
        cmp["plot"] = png
    return cmp


def parse_sets(config):
    out = {}
    for item in config.getoption("kit_set"):
        name, sep, value = item.partition("=")
        if not sep:
            raise pytest.UsageError(f"--set {item!r}: NAME=VALUE")
        out[name.strip()] = float(value)
    return out


def failures(cmp):
    return {n: f"{100 * c['outliers']:.1f} % outside, max error {c['error']:.2e} of the range "
               f"(band ± {c['tolerance']:.2e})"
            for n, c in cmp.items() if n != "plot" and c["outliers"] > 0}


def test_scenario_matches_its_reference(case, request, record_property):
    fmu, version, fmi_type, bundle = case
    if fmu is None:
        pytest.fail(f"no cross-check bundles under {bundle}: make them with "
                    f"`.venv/bin/python python/railvib_crosscheck.py {bundle}`")
    sc, inputs, reference = load(bundle)
    plots = pathlib.Path(request.config.getoption("--plots"))
    band = request.config.getoption("--band")
    names = {v.name for v in read_model_description(str(fmu)).modelVariables}
    start = dict(sc["start"], **{k: v for k, v in parse_sets(request.config).items() if k in names})
    cmp = check(fmu, sc, fmi_type, inputs, reference, plots, f"{version}-{fmi_type}-{bundle.name}",
                start_values=start, band=band)
    for n, c in cmp.items():
        if n != "plot":
            record_property(f"{n} error", float(c["error"]))
    bad = failures(cmp)
    assert not bad, f"{bundle.name} ({fmu}, {band} band): {bad}; plot: {cmp.get('plot')}"


def test_a_ten_percent_softer_secondary_damper_is_caught(request, tmp_path):
    """The worked example of docs/regression-testing.md: the harmonic ride on the rigid track with
    c_zc 10 % lower (a start value, as a user's changed parameter set would give) must fail the
    comparison in both bands and leave a plot; the same run with the bundle's values passes both."""
    bundle = host_bundle(request, "RailVehicle_harmonic_rigid")
    sc, inputs, reference = load(bundle)
    fmu = bundle / f"{bundle.name}.fmu"
    c_zc = float({v.name: v.start for v in read_model_description(str(fmu)).modelVariables}["c_zc"])
    same = kit.run_fmu(fmu, sc, "CoSimulation", inputs)
    softer = kit.run_fmu(fmu, sc, "CoSimulation", inputs, start_values=dict(sc["start"], c_zc=0.9 * c_zc))
    for band in kit.BANDS:
        ok = check(fmu, sc, "cs", inputs, reference, tmp_path, f"unchanged-{band}", band=band, result=same)
        assert not failures(ok), (band, failures(ok))
        changed = check(fmu, sc, "cs", inputs, reference, tmp_path, f"softer-{band}", band=band, result=softer)
        bad = failures(changed)
        print(f"c_zc × 0.9, {band} band:", bad)
        assert "acc_centre" in bad, (band, changed)
        assert changed["plot"].is_file() and changed["plot"].stat().st_size > 10_000


# The bundle whose strict band a ±1 % change of each parameter fails (the sensitivity table of
# docs/regression-testing.md, `python/railvib_sensitivity.py`): the internal generator's random
# ride (its input rate is exact, so the FMU's own error is 5e-5 of the range) for every
# parameter but EI, which enters only the antisymmetric bending mode T_3, whose nodes lie almost
# at the bogie pivots: only its resonant bundle shows it.
DETECTED_BY = {"c_zc": "RailVehicle_random_generator", "k_zc": "RailVehicle_random_generator",
               "k_zb": "RailVehicle_random_generator", "c_zb": "RailVehicle_random_generator",
               "k_m2": "RailVehicle_random_generator", "m_w": "RailVehicle_random_generator",
               "EI": "RailVehicle_antisymmetric_bending"}


@pytest.mark.parametrize("change", [-0.01, 0.01], ids=["-1%", "+1%"])
@pytest.mark.parametrize("param", list(DETECTED_BY))
def test_a_one_percent_change_fails_the_strict_band(request, tmp_path, param, change):
    """Each listed parameter 1 % off (a start value: the FMU builds its model from the parameter
    values at ExitInitializationMode, so this is what a build with that default gives) fails the
    strict band of its bundle (DETECTED_BY), by more than the band: the largest error at least
    1.5 × the tolerance of some signal."""
    bundle = host_bundle(request, DETECTED_BY[param])
    sc, inputs, reference = load(bundle)
    fmu = bundle / f"{bundle.name}.fmu"
    value = float({v.name: v.start for v in read_model_description(str(fmu)).modelVariables}[param])
    cmp = check(fmu, sc, "cs", inputs, reference, tmp_path, f"{param}{change:+}",
                start_values=dict(sc["start"], **{param: value * (1 + change)}))
    bad = failures(cmp)
    print(f"{param} {change:+.0%}:", bad)
    assert bad, cmp
    assert max(c["error"] / c["tolerance"] for n, c in cmp.items() if n != "plot") > 1.5, bad


def host_bundle(request, name, fmi_type="cs"):
    bundles = pathlib.Path(request.config.getoption("--bundles"))
    bundle = bundles / "2.0" / fmi_type / "linux64" / kit.TOOL / kit.VERSION / name
    assert bundle.is_dir(), f"missing {bundle}: .venv/bin/python python/railvib_crosscheck.py {bundles}"
    return bundle


def test_bundles_pass_fmpy_cross_check_validation(request, tmp_path):
    """fmpy.cross_check.validate_vendor_repo over every bundle given (all interfaces and platforms,
    FMI 2.0 and 3.0, in the project; a kit's subset in a user's CI): no problem, and every
    bundle's FMU carries the binary of its platform. The same validation reports a bundle whose
    reference names a variable the FMU lacks (so "no problem" is a result)."""
    import shutil
    from fmpy.cross_check.validate_vendor_repo import validate_test_fmu
    bundles = pathlib.Path(request.config.getoption("--bundles"))
    n, problems = kit.validate(bundles)
    assert n > 0 and problems == [], (n, problems)
    for d in kit.bundle_dirs(bundles):
        platform = d.relative_to(bundles).parts[2]
        assert platform in kit.archive_platforms(d / f"{d.name}.fmu"), f"{d}: no binaries/{platform}/"
    good = host_bundle(request, "RailVehicle_harmonic_rigid")
    bad = tmp_path / "2.0" / "cs" / "linux64" / kit.TOOL / kit.VERSION / good.name
    shutil.copytree(good, bad)
    ref = bad / f"{good.name}_ref.csv"
    ref.write_text(ref.read_text().replace('"acc_centre"', '"acc_center"', 1))
    found = validate_test_fmu(str(bad))
    assert len(found) == 1 and "acc_center" in found[0], found


def test_the_kit_holds_every_bundle_of_the_build(request):
    """In the project: target/cross-check holds exactly one bundle for every scenario, interface
    and platform whose binary the built archives in target/fmu carry (fmu-build --all-platforms:
    all of them), and none for a platform they lack."""
    bundles = pathlib.Path(request.config.getoption("--bundles"))
    fmu_dir = ROOT / "target" / "fmu"
    if bundles.resolve() != (ROOT / "target" / "cross-check").resolve() or not (fmu_dir / "RailVehicle.fmu").exists():
        pytest.skip("needs the project's build and all its bundles (target/fmu, target/cross-check): "
                    "a kit's subset in a user's CI has neither")
    expected = set()
    for sc in kit.scenarios():
        for version, sub in (("2.0", ""), ("3.0", "fmi3/")):
            carried = kit.archive_platforms(fmu_dir / f"{sub}{sc['fmu']}.fmu")
            for fmi_type in ("cs", "me") if sc["me"] else ("cs",):
                expected |= {(version, fmi_type, p, sc["name"]) for p in kit.PLATFORMS[version] if p in carried}
    found = {(d.relative_to(bundles).parts[0], d.relative_to(bundles).parts[1], d.relative_to(bundles).parts[2], d.name)
             for d in kit.bundle_dirs(bundles)}
    assert found == expected, (sorted(found - expected), sorted(expected - found))


def test_the_reference_methods_against_independent_results(railvib):
    """The references' own machinery, against results that share nothing with it:
    * the frequency-domain solution of a 1.2-Hz ride (the four per-wheelset FRFs, FFT of the
      inputs from rest), after 20 s, is the steady state A·Im(H·e^{iωt}) of `railvib frf` with the
      wheelset delays of the speed (one FRF of the whole vehicle, no FFT), amplitude and phase,
      to 1e-4 of its amplitude;
    * the bridge's closed form for one load crossing slowly (1 m/s, dynamic effects ~ (V/v_cr)²)
      gives, with the load at midspan, the static beam deflection F·L³/(48·EI) to 1e-3
      (ten modes hold 99.99 % of it).
    Needs the project's build (target/release/railvib, target/fmu): skipped without it."""
    for need in (ROOT / "target" / "release" / "railvib", ROOT / "target" / "fmu" / "RailBridge.fmu"):
        if not need.exists():
            pytest.skip(f"needs the project's build ({need.relative_to(ROOT)}): it checks how the references "
                        "were made, which the bundles carry made")
    sc = dict(kit.scenarios()[0], stop=25.0)
    orig = kit.profile

    def one_tone(sc_, t, rv):
        x = kit.V * t[None, :] + kit.wheelset_offsets()[:, None]
        return 2e-3 * np.sin(2 * np.pi * 1.2 * x / kit.V)

    kit.profile = one_tone
    try:
        t = np.linspace(0, 25, 50001)
        ref, _ = kit.vehicle_reference(sc, t, str(kit.ROOT / "target" / "release" / "railvib"))
    finally:
        kit.profile = orig
    frf = railvib("frf", "--freq-hz", "1.2", "--speed-kmh", "200")
    late = t > 20
    for k, p in zip(kit.ACC, ("centre", "bogie1", "bogie2")):
        # η₀(t) = A·sin(ωt) at the carbody centre → a(t) = A·Im(H·e^{iωt}), H with the delays
        h = frf["complex"][p]["re"][0] + 1j * frf["complex"][p]["im"][0]
        exact = 2e-3 * np.imag(h * np.exp(2j * np.pi * 1.2 * t[late]))
        assert np.max(np.abs(ref[k][late] - exact)) < 1e-4 * 2e-3 * abs(h), k
        assert abs(abs(h) - frf[p][0]) < 1e-12 * frf[p][0]

    md = read_model_description(str(ROOT / "target" / "fmu" / "RailBridge.fmu"))
    p = kit.bridge_params(md)
    t = np.array([(p["L"] / 2 + 0.0) / 1.0])
    z = kit.bridge_reference(p, t, speed=1.0, x0=[0.0], force=1e5)["z_midspan"][0]
    static = -1e5 * p["L"] ** 3 / (48 * p["EI"])
    assert abs(z / static - 1) < 1e-3, (z, static)
