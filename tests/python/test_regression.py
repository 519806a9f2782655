"""The regression kit: any build of RailVehicle.fmu / RailBridge.fmu against the cross-check
bundles' references, compared the way the FMI cross-check compares results.

    python -m pytest tests/python/test_regression.py [--fmu PATH ...] [--bundles DIR] [--plots DIR]

For every bundle of the FMU's FMI version and interface (this machine's platform), the scenario
runs through fmpy's simulate_fmu with the bundle's start values and input table, and each output
is checked with fmpy.util.validate_signal's band around the bundle's reference (the FMI
cross-check's construction: the reference resampled, widened by a min/max filter of dx samples
and by dy of its range) at the kit's tolerances (dx = 3 samples, dy = 1 % of the range): a run
passes with no sample outside. On failure, a plot of result, reference and band is written to
--plots. The references are not the FMU's output (python/railvib_crosscheck.py).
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
    for fmu in _fmus(metafunc.config):
        md = read_model_description(str(fmu))
        version = "3.0" if md.fmiVersion.startswith("3") else "2.0"
        model = (md.coSimulation or md.modelExchange).modelIdentifier
        for fmi_type in ("cs", "me"):
            base = bundles / version / fmi_type / HOST[version] / kit.TOOL / kit.VERSION
            for d in sorted(base.glob(f"{model}_*")) if base.is_dir() else []:
                cases.append((fmu, version, fmi_type, d))
                ids.append(f"{version}-{fmi_type}-{d.name}")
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


def check(fmu, sc, fmi_type, inputs, reference, plots, tag, start_values=None):
    """Runs and compares; on failure writes the plot. Returns {signal: outlier fraction/error}."""
    ftype = "CoSimulation" if fmi_type == "cs" else "ModelExchange"
    result = kit.run_fmu(fmu, sc, ftype, inputs, start_values=start_values)
    cmp = kit.compare(result, reference)
    if any(c["outliers"] > 0 for c in cmp.values()):
        plots.mkdir(parents=True, exist_ok=True)
        png = plots / f"{tag}.png"
        kit.plot(png, result, reference, cmp, f"{tag}: {fmu}")
        cmp["plot"] = png
    return cmp


def failures(cmp):
    return {n: f"{100 * c['outliers']:.1f} % outside, max error {c['error']:.2e} of the range"
            for n, c in cmp.items() if n != "plot" and c["outliers"] > 0}


def test_scenario_matches_its_reference(case, request, record_property):
    fmu, version, fmi_type, bundle = case
    if fmu is None:
        pytest.fail(f"no cross-check bundles under {bundle}: make them with "
                    f"`python python/railvib_crosscheck.py {bundle}`")
    sc, inputs, reference = load(bundle)
    plots = pathlib.Path(request.config.getoption("--plots"))
    cmp = check(fmu, sc, fmi_type, inputs, reference, plots, f"{version}-{fmi_type}-{bundle.name}")
    for n, c in cmp.items():
        if n != "plot":
            record_property(f"{n} error", float(c["error"]))
    bad = failures(cmp)
    assert not bad, f"{bundle.name} ({fmu}): {bad}; plot: {cmp.get('plot')}"


def test_a_ten_percent_softer_secondary_damper_is_caught(request, tmp_path):
    """The worked example of docs/regression-testing.md: the harmonic ride on the rigid track with
    c_zc 10 % lower (a start value, as a user's changed parameter set would give) must fail the
    comparison and leave a plot; the same run with the bundle's values passes."""
    bundles = pathlib.Path(request.config.getoption("--bundles"))
    bundle = bundles / "2.0" / "cs" / "linux64" / kit.TOOL / kit.VERSION / "RailVehicle_harmonic_rigid"
    assert bundle.is_dir(), f"missing {bundle}: python python/railvib_crosscheck.py {bundles}"
    sc, inputs, reference = load(bundle)
    fmu = bundle / f"{bundle.name}.fmu"
    c_zc = float({v.name: v.start for v in read_model_description(str(fmu)).modelVariables}["c_zc"])
    same = check(fmu, sc, "cs", inputs, reference, tmp_path, "unchanged")
    assert not failures(same), failures(same)
    softer = dict(sc["start"], c_zc=0.9 * c_zc)
    changed = check(fmu, sc, "cs", inputs, reference, tmp_path, "softer", start_values=softer)
    bad = failures(changed)
    print("c_zc × 0.9:", bad)
    assert "acc_centre" in bad, changed
    assert changed["plot"].is_file() and changed["plot"].stat().st_size > 10_000


def test_bundles_pass_fmpy_cross_check_validation(request, tmp_path):
    """fmpy.cross_check.validate_vendor_repo over every bundle (all interfaces and platforms, FMI
    2.0 and 3.0): no problem. The same validation reports a bundle whose reference names a
    variable the FMU lacks (so "no problem" is a result)."""
    import shutil
    from fmpy.cross_check.validate_vendor_repo import validate_test_fmu
    bundles = pathlib.Path(request.config.getoption("--bundles"))
    n, problems = kit.validate(bundles)
    assert n == 50 and problems == [], (n, problems)
    good = bundles / "2.0" / "cs" / "linux64" / kit.TOOL / kit.VERSION / "RailVehicle_harmonic_rigid"
    bad = tmp_path / "2.0" / "cs" / "linux64" / kit.TOOL / kit.VERSION / good.name
    shutil.copytree(good, bad)
    ref = bad / f"{good.name}_ref.csv"
    ref.write_text(ref.read_text().replace('"acc_centre"', '"acc_center"', 1))
    found = validate_test_fmu(str(bad))
    assert len(found) == 1 and "acc_center" in found[0], found


def test_the_reference_methods_against_independent_results(railvib):
    """The references' own machinery, against results that share nothing with it:
    * the frequency-domain solution of a 1.2-Hz ride (the four per-wheelset FRFs, FFT of the
      inputs from rest), after 20 s, is the steady state A·Im(H·e^{iωt}) of `railvib frf` with the
      wheelset delays of the speed (one FRF of the whole vehicle, no FFT), amplitude and phase,
      to 1e-4 of its amplitude;
    * the bridge's closed form for one load crossing slowly (1 m/s, dynamic effects ~ (V/v_cr)²)
      gives, with the load at midspan, the static beam deflection F·L³/(48·EI) to 1e-3
      (ten modes hold 99.99 % of it)."""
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
