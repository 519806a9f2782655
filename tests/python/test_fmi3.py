"""The FMI 3.0 editions (target/fmu/fmi3/*.fmu) as fmpy sees them: validation, the variable
table (arrays, enumerations, time), simulate_fmu in Co-Simulation and Model Exchange against
the FMI 2.0 editions, the harmonic response against the library's frequency response, and what
holding the inputs over a Co-Simulation step (FMI 3.0 has no input derivatives) costs at 1 ms
against the 2.0 edition with input derivatives."""
import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from conftest import ROOT
from me_driver import simulate_me
from test_fmpy import amplitude
from test_model_exchange import KEYS, POSITIONS, SPEED, SPEED_KMH, harmonic

FMI3 = ROOT / "target" / "fmu" / "fmi3"
FMI2 = ROOT / "target" / "fmu"
MODELS = ("RailVehicle", "RailBridge", "RailBridgeTrack", "RailTrack")


@pytest.fixture(scope="module", params=MODELS)
def model(request):
    path = FMI3 / f"{request.param}.fmu"
    if not path.exists():
        pytest.fail(f"{path} is missing: build it with `cargo run --release -p fmu-build`")
    return request.param


def test_validate_reports_no_problem(model):
    assert validate_fmu(str(FMI3 / f"{model}.fmu")) == []


def test_variables_use_what_fmi3_adds():
    md = read_model_description(str(FMI3 / "RailVehicle.fmu"))
    assert md.fmiVersion == "3.0"
    assert md.coSimulation is not None and md.modelExchange is not None
    assert md.coSimulation.providesAdjointDerivatives and md.coSimulation.maxOutputDerivativeOrder == 1
    assert not md.coSimulation.hasEventMode and not md.coSimulation.providesIntermediateUpdate
    assert md.coSimulation.fixedInternalStepSize is None
    v = {x.name: x for x in md.modelVariables}
    assert v["time"].causality == "independent" and v["time"].valueReference == 0
    for name in ("eta", "rail_z", "eta_rate", "contact_force", "wheel_load", "x_wheelset", "contact_lost"):
        assert [int(d.start) for d in v[name].dimensions] == [4], name
    assert v["contact_lost"].type == "Boolean"
    items = {t.name: [i.name for i in t.items] for t in md.typeDefinitions}
    assert items["TrackModel"] == ["rigid", "elastic", "extended-rigid", "extended-elastic", "external"]
    assert items["Equipment"] == ["none", "rigid", "elastic"]
    assert "fra-3" in items["Spectrum"]
    for name, ty in (("track_model", "TrackModel"), ("equipment", "Equipment"), ("spectrum", "Spectrum")):
        assert v[name].type == "Enumeration" and v[name].declaredType.name == ty
    assert v["speed"].displayUnit == "km/h"
    assert [e.variable.name for e in md.eventIndicators] == ["wheel_load"]
    with __import__("zipfile").ZipFile(FMI3 / "RailVehicle.fmu") as z:
        names = set(z.namelist())
    assert "binaries/x86_64-linux/RailVehicle.so" in names
    assert "binaries/x86_64-windows/RailVehicle.dll" in names


@pytest.mark.parametrize("code", [1, 2, 3, 4])
@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_simulate_fmu_equals_the_fmi2_edition(code, fmi_type):
    """The internal generator's ride (no inputs): fmpy makes the same calls of both editions,
    and every sample of the carbody accelerations and wheel loads is equal bit for bit."""
    out = ["acc_centre", "acc_bogie1", "acc_bogie2"]
    sv = {"irregularity_source": 1, "track_model": code}
    r3 = simulate_fmu(str(FMI3 / "RailVehicle.fmu"), fmi_type=fmi_type, stop_time=1.5, output_interval=1e-3,
                      start_values=sv, output=out + ["wheel_load"])
    r2 = simulate_fmu(str(FMI2 / "RailVehicle.fmu"), fmi_type=fmi_type, stop_time=1.5, output_interval=1e-3,
                      start_values=sv, output=out + [f"wheel_load[{j}]" for j in range(1, 5)])
    assert np.array_equal(r3["time"], r2["time"])
    for name in out:
        assert np.array_equal(r3[name], r2[name]), name
        assert np.abs(r3[name]).max() > 1e-3
    for j in range(4):
        assert np.array_equal(r3["wheel_load"][:, j], r2[f"wheel_load[{j + 1}]"])


def cs_run(path, v3, track, inputs, t_end, h, derivatives):
    """Steps a CS edition with fmpy's FMU2Slave/FMU3Slave, the inputs set at each communication
    point (and, for 2.0 with `derivatives`, their exact rates). Returns (t, {acc: array})."""
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    cls = FMU3Slave if v3 else FMU2Slave
    fmu = cls(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier="RailVehicle", instanceName="cs")
    fmu.instantiate()
    if v3:
        fmu.setInt64([vr["track_model"]], [track])
        fmu.enterInitializationMode(startTime=0.0)
    else:
        fmu.setInteger([vr["track_model"]], [track])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
    eta_vrs = [vr["eta"]] if v3 else [vr[f"eta[{j}]"] for j in range(1, 5)]
    out_vrs = [vr[name] for _, name in KEYS]

    def set_eta(t):
        u = inputs(t)
        values = [u[f"eta[{j}]"] for j in range(1, 5)]
        if v3:
            fmu.setFloat64(eta_vrs, values)
        else:
            fmu.setReal(eta_vrs, values)
            if derivatives:
                fmu.setRealInputDerivatives(eta_vrs, [1] * 4, [u[f"eta_rate[{j}]"] for j in range(1, 5)])

    set_eta(0.0)
    fmu.exitInitializationMode()
    n = int(round(t_end / h))
    ys = np.zeros((n + 1, len(out_vrs)))
    get = (lambda: fmu.getFloat64(out_vrs)) if v3 else (lambda: fmu.getReal(out_vrs))
    ys[0] = get()
    for k in range(n):
        t = k * h
        set_eta(t)
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        ys[k + 1] = get()
    fmu.terminate()
    fmu.freeInstance()
    return np.arange(n + 1) * h, {name: ys[:, i] for i, (_, name) in enumerate(KEYS)}


@pytest.mark.parametrize("track,code", [("rigid", 1), ("elastic", 2)])
def test_harmonic_response_matches_the_frequency_response(railvib, track, code):
    """FMI 3.0 ME through fmpy's CVode (rtol 1e-8, inputs set at every evaluation), and 3.0 CS
    at h = 0.1 ms with the inputs held over each step: the steady-state carbody accelerations
    are the FRF's within 1e-4 (ME) and 2e-3 (CS: the hold is a half-step delay and a
    sinc(ωh/2) gain, ~1e-5 here, plus the start transient's residue)."""
    for f in (1.2, 8.0):
        frf = railvib("frf", "--track", track, "--speed-kmh", str(SPEED_KMH), "--freq-hz", str(f))
        inputs, amp = harmonic(f)
        t_end = 12.0 + 10.0 / f
        t, res = simulate_me(str(FMI3 / "RailVehicle.fmu"), {"track_model": code}, inputs, t_end,
                             [n for _, n in KEYS])
        tc, rc = cs_run(FMI3 / "RailVehicle.fmu", True, code, inputs, t_end, 1e-4, False)
        for key, name in KEYS:
            want = frf[key][0]
            got = amplitude(t, res[name], f, periods=6) / amp
            assert abs(got / want - 1) < 1e-4, ("ME", track, f, name, got, want)
            got = amplitude(tc, rc[name], f, periods=6) / amp
            assert abs(got / want - 1) < 2e-3, ("CS", track, f, name, got, want)


@pytest.mark.parametrize("track,code", [("rigid", 1), ("elastic", 2)])
def test_held_inputs_at_1ms_against_the_fmi2_edition_with_input_derivatives(track, code, record_property):
    """What a 3.0 CS master gets at h = 1 ms: the same harmonic input (8 Hz, wheelset delays of
    160 km/h) held over each step (3.0) and linear over each step with its exact rate (2.0 with
    fmi2SetRealInputDerivatives, the exact solution for this input up to the cubic term). The
    3.0 result lags by about half a step: its largest error against 2.0, relative to the
    acceleration's peak, is of the order of ω·h/2 (0.025 at 8 Hz, 0.0038 at 1.2 Hz); measured
    (printed): between 0.3 and 1.3 times that, the bogies' less than the centre's."""
    for f in (1.2, 8.0):
        inputs, _ = harmonic(f)
        t_end = 4.0 + 10.0 / f
        t3, r3 = cs_run(FMI3 / "RailVehicle.fmu", True, code, inputs, t_end, 1e-3, False)
        t2, r2 = cs_run(FMI2 / "RailVehicle.fmu", False, code, inputs, t_end, 1e-3, True)
        late = t3 > t_end - 6.0 / f
        for _, name in KEYS:
            peak = np.abs(r2[name][late]).max()
            err = np.abs(r3[name][late] - r2[name][late]).max() / peak
            expected = 2 * np.pi * f * 1e-3 / 2
            print(f"{track} {f} Hz {name}: 3.0 held vs 2.0 with derivatives {err:.4f} (ωh/2 = {expected:.4f})")
            record_property(f"{track}-{f}-{name}", float(err))
            assert 0.3 * expected < err < 1.3 * expected, (track, f, name, err, expected)


def test_bridge_editions_agree():
    """RailBridge 3.0 (arrays force, x_load set as start values) against 2.0 with four loads
    applied at once on the span (free vibration about the static deflection): CS bit for bit,
    ME with the same CVode settings bit for bit."""
    out = ["z_midspan", "acc_midspan"]
    for fmi_type in ("CoSimulation", "ModelExchange"):
        sv2 = {f"x_load[{j}]": 5.0 + 2.5 * (j - 1) for j in range(1, 5)}
        sv2.update({f"force[{j}]": 80e3 for j in range(1, 5)})
        # the 3.0 arrays have 64 elements (n_loads = 4 of them act; the rest act on nothing)
        sv3 = {"x_load": [5.0 + 2.5 * j for j in range(4)] + [0.0] * 60,
               "force": [80e3] * 4 + [0.0] * 60}
        try:
            r3 = simulate_fmu(str(FMI3 / "RailBridge.fmu"), fmi_type=fmi_type, stop_time=0.5,
                              output_interval=1e-3, start_values=sv3, output=out)
        except Exception as e:  # noqa: BLE001 - report what fmpy refused
            pytest.fail(f"fmpy could not set the 3.0 arrays: {e}")
        r2 = simulate_fmu(str(FMI2 / "RailBridge.fmu"), fmi_type=fmi_type, stop_time=0.5,
                          output_interval=1e-3, start_values=sv2, output=out)
        for name in out:
            assert np.array_equal(r3[name], r2[name]), (fmi_type, name)
        assert np.abs(r3["z_midspan"]).max() > 1e-5


def test_railtrack_editions_agree_and_give_the_static_deflection():
    """RailTrack (Co-Simulation only) through fmpy: 100 kN set as a start value above a sleeper of
    TTB-2D's track (track = 2) stays in its static deflection, within 1 % of the beam on elastic
    foundation P*beta/(2k) with the support chain smeared (above a sleeper the discrete track is
    0.1 % stiffer); the 3.0 edition gives the 2.0 edition's numbers bit for bit."""
    p, d, ei = 100e3, 0.6, 2.059e11 * 2 * 3.217e-5
    k = 1.0 / (1.0 / 65e6 + 1.0 / 137.75e6 + 1.0 / 77.5e6) / d
    beta = (k / (4.0 * ei)) ** 0.25
    closed = p * beta / (2.0 * k)
    x = 84 * d
    sv2 = {"track": 2, "force[1]": p, "x_load[1]": x}
    sv2.update({f"x_load[{j}]": -1.0 for j in range(2, 5)})
    sv3 = {"track": 2, "force": [p] + [0.0] * 63, "x_load": [x] + [-1.0] * 63}
    out = ["rail_z[1]"]
    r2 = simulate_fmu(str(FMI2 / "RailTrack.fmu"), fmi_type="CoSimulation", stop_time=0.01,
                      output_interval=1e-4, start_values=sv2, output=out)
    r3 = simulate_fmu(str(FMI3 / "RailTrack.fmu"), fmi_type="CoSimulation", stop_time=0.01,
                      output_interval=1e-4, start_values=sv3, output=["rail_z"])
    assert np.array_equal(r2["rail_z[1]"], np.asarray(r3["rail_z"])[:, 0])
    w = -r2["rail_z[1]"]
    print(f"RailTrack via fmpy: {w[0] * 1e3:.4f} mm, closed form {closed * 1e3:.4f} mm")
    assert abs(w[0] / closed - 1) < 0.01, (w[0], closed)
    assert np.abs(w - w[0]).max() < 1e-6 * w[0]
    # No Model Exchange: fmpy is told so by the model description.
    md = read_model_description(str(FMI2 / "RailTrack.fmu"))
    assert md.modelExchange is None and md.coSimulation is not None


def test_railbridgetrack_runs_its_default_experiment_carrying_a_wheelset_in_equilibrium():
    """RailBridgeTrack (RailBridge with the track layer and the wheelsets on by default,
    Co-Simulation only) through fmpy, nothing set but one wheelset's 110-kN preload at midspan:
    over the default experiment (1 s at 1 ms, 10-us internal steps) the wheelset stays in its
    static start, carrying the load (wheel_load[1] within 1e-9), and the deck deflects within
    0.5 % of P*L^3/(48*EI); the 3.0 edition gives the 2.0 edition's numbers bit for bit."""
    p, span, ei = 110e3, 25.0, 3.0e10
    beam = p * span**3 / (48.0 * ei)
    md = read_model_description(str(FMI2 / "RailBridgeTrack.fmu"))
    assert md.modelExchange is None and md.coSimulation is not None
    assert float(md.defaultExperiment.stopTime) == 1.0
    sv2 = {"force[1]": p, "x_load[1]": span / 2}
    sv2.update({f"x_load[{j}]": -1e3 for j in range(2, 5)})
    sv3 = {"force": [p] + [0.0] * 63, "x_load": [span / 2] + [-1e3] * 63}
    r2 = simulate_fmu(str(FMI2 / "RailBridgeTrack.fmu"), start_values=sv2,
                      output=["wheel_load[1]", "z_midspan"])
    r3 = simulate_fmu(str(FMI3 / "RailBridgeTrack.fmu"), start_values=sv3, stop_time=0.02,
                      output=["wheel_load", "z_midspan"])
    n3 = len(r3)
    assert np.array_equal(r2["z_midspan"][:n3], r3["z_midspan"])
    assert np.array_equal(r2["wheel_load[1]"][:n3], np.asarray(r3["wheel_load"])[:, 0])
    q, z = r2["wheel_load[1]"], -r2["z_midspan"]
    print(f"RailBridgeTrack via fmpy, {r2['time'][-1]:.3f} s: wheel load {q.min():.6f} .. {q.max():.6f} N, "
          f"deck {z[0] * 1e3:.4f} mm (P L^3/48EI {beam * 1e3:.4f})")
    assert r2["time"][-1] == pytest.approx(1.0)
    assert np.abs(q - p).max() < 1e-9 * p
    assert -0.005 < z[0] / beam - 1 < 0, (z[0], beam)
    assert np.abs(z - z[0]).max() < 1e-6 * z[0]


def test_railbridge_track_layer_editions_agree_and_bend_the_deck_as_the_beam_formula():
    """RailBridge with its track layer (track_layer = 1, Co-Simulation only) through fmpy: 100 kN
    set as a start value at midspan stays in its static state; the deck deflects within 0.5 % of
    P*L^3/(48*EI) (the track spreads the load: a little less) and the rail sinks into the track
    below it; the 3.0 edition gives the 2.0 edition's numbers bit for bit."""
    p, span, ei = 100e3, 25.0, 3.0e10
    beam = p * span**3 / (48.0 * ei)
    sv2 = {"track_layer": 1, "force[1]": p, "x_load[1]": span / 2}
    sv2.update({f"x_load[{j}]": -1e3 for j in range(2, 5)})
    sv3 = {"track_layer": 1, "force": [p] + [0.0] * 63, "x_load": [span / 2] + [-1e3] * 63}
    out = ["z_midspan", "rail_z[1]"]
    kw = dict(fmi_type="CoSimulation", stop_time=2e-3, output_interval=1e-4)
    r2 = simulate_fmu(str(FMI2 / "RailBridge.fmu"), start_values=sv2, output=out, **kw)
    r3 = simulate_fmu(str(FMI3 / "RailBridge.fmu"), start_values=sv3, output=["z_midspan", "rail_z"], **kw)
    assert np.array_equal(r2["z_midspan"], r3["z_midspan"])
    assert np.array_equal(r2["rail_z[1]"], np.asarray(r3["rail_z"])[:, 0])
    z, w = -r2["z_midspan"], -r2["rail_z[1]"]
    print(f"RailBridge track layer via fmpy: deck {z[0] * 1e3:.4f} mm (P L^3/48EI {beam * 1e3:.4f}), "
          f"rail {w[0] * 1e3:.4f} mm")
    assert -0.005 < z[0] / beam - 1 < 0, (z[0], beam)
    assert w[0] > z[0] + 2e-4
    assert np.abs(z - z[0]).max() < 1e-6 * z[0]
