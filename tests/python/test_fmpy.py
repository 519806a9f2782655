"""The FMU as fmpy sees it: validation, simulation with and without inputs, and the physics
checked against the library's frequency response (computed independently by `railvib frf`)."""
import pathlib
import subprocess
import sys

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from conftest import ROOT, RAILVIB

VENV_BIN = pathlib.Path(sys.executable).parent


def test_validate_reports_no_problem(fmu_path):
    problems = validate_fmu(fmu_path)
    assert problems == [], problems


def test_model_description_names_match_the_interface(fmu_path):
    md = read_model_description(fmu_path)
    names = {v.name: v for v in md.modelVariables}
    for j in range(1, 5):
        assert names[f"eta[{j}]"].causality == "input"
        assert names[f"eta[{j}]"].unit == "m"
    for out in ("acc_centre", "acc_bogie1", "acc_bogie2"):
        assert names[out].causality == "output"
        assert names[out].unit == "m/s2"
    for p in ("speed", "track_model", "irregularity_source", "spectrum", "seed", "m_c", "k_zc"):
        assert names[p].causality == "parameter", p
    assert md.coSimulation.canInterpolateInputs
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    # <ModelStructure> declares Model Exchange's dependencies (the Co-Simulation outputs are left
    # limits and depend on a subset): x_wheelset on the time only; contact_force[j] feeds
    # through from eta[j] and rail_z[j] (the Hertz spring); the carbody accelerations depend on
    # the states and, on the rigid track (whose bogie velocity states hold the dampers' c·η), on
    # eta, never on rail_z.
    deps = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs if u.dependencies is not None}
    states = {d.variable.derivative.name for d in md.derivatives}
    eta = {f"eta[{j}]" for j in range(1, 5)}
    for j in range(1, 5):
        assert deps[f"x_wheelset[{j}]"] == set()
        assert {f"eta[{j}]", f"rail_z[{j}]"} <= deps[f"contact_force[{j}]"]
    for out in ("acc_centre", "acc_bogie1", "acc_bogie2"):
        assert deps[out] <= states | eta, (out, deps[out] - states - eta)
        assert deps[out] & states, out


def test_default_ride_with_internal_generator(fmu_path):
    res = simulate_fmu(
        fmu_path,
        stop_time=5.0,
        output_interval=1e-3,
        start_values={"irregularity_source": 1, "speed": 200 / 3.6, "spectrum": "ore-b176-low", "seed": 7},
        output=["acc_centre", "acc_bogie1", "acc_bogie2"],
    )
    late = res[res["time"] > 2.0]
    for name in ("acc_centre", "acc_bogie1", "acc_bogie2"):
        rms = np.sqrt(np.mean(late[name] ** 2))
        # A realistic ride: some 0.05–2 m/s² RMS, never NaN.
        assert np.all(np.isfinite(res[name]))
        assert 0.01 < rms < 2.0, (name, rms)


def harmonic_input(f_hz, speed, positions, t_end, dt):
    """η_j(t) = A·cos(ω(t + s_j/V)): one harmonic profile passed at speed V (001/003 eq 18)."""
    t = np.arange(0.0, t_end + dt / 2, dt)
    w = 2 * np.pi * f_hz
    amp = 1e-3
    rows = [t] + [amp * np.cos(w * (t + s / speed)) for s in positions]
    dtype = [("time", np.float64)] + [(f"eta[{j}]", np.float64) for j in range(1, 5)]
    signal = np.zeros(len(t), dtype=dtype)
    for name, col in zip(signal.dtype.names, rows):
        signal[name] = col
    return signal, amp


def amplitude(t, y, f_hz, periods):
    """Least-squares amplitude of the harmonic at f over the last whole periods."""
    w = 2 * np.pi * f_hz
    keep = t >= t[-1] - periods / f_hz
    basis = np.column_stack([np.cos(w * t[keep]), np.sin(w * t[keep]), np.ones(keep.sum())])
    coef, *_ = np.linalg.lstsq(basis, y[keep], rcond=None)
    return float(np.hypot(coef[0], coef[1]))


def run_low_level(fmu_path, f_hz, speed, positions, t_end, h, track_code):
    """Steps the FMU with fmpy's FMU2Slave, passing each step's exact first-order input
    derivative (fmpy 0.3.32's simulate_fmu cannot: its derivative buffer has a fixed length of
    9 and fails for 4 inputs)."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(fmu_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipdir = extract(fmu_path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="RailVehicle", instanceName="lowlevel")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.setInteger([vr["track_model"]], [track_code])
    w = 2 * np.pi * f_hz
    amp = 1e-3
    eta_vrs = [vr[f"eta[{j}]"] for j in range(1, 5)]
    out_vrs = [vr["acc_centre"], vr["acc_bogie1"], vr["acc_bogie2"]]
    fmu.enterInitializationMode()
    fmu.setReal(eta_vrs, [amp * np.cos(w * (s / speed)) for s in positions])
    fmu.exitInitializationMode()
    n = int(round(t_end / h))
    times = np.arange(1, n + 1) * h
    ys = np.zeros((n, 3))
    for k in range(n):
        t = k * h
        fmu.setReal(eta_vrs, [amp * np.cos(w * (t + s / speed)) for s in positions])
        fmu.setRealInputDerivatives(eta_vrs, [1] * 4, [-amp * w * np.sin(w * (t + s / speed)) for s in positions])
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        ys[k] = fmu.getReal(out_vrs)
    fmu.terminate()
    fmu.freeInstance()
    return times, ys, amp


def test_steady_state_amplitude_matches_the_frequency_response(fmu_path, railvib):
    """Held inputs (fmpy's simulate_fmu) to 0.5 %, linear inputs (exact derivatives) to 0.1 %."""
    speed_kmh = 160.0
    speed = speed_kmh / 3.6
    a_c, a_b = 9.5, 1.28
    positions = [a_c + a_b, a_c - a_b, -a_c + a_b, -a_c - a_b]
    keys = (("centre", "acc_centre"), ("bogie1", "acc_bogie1"), ("bogie2", "acc_bogie2"))
    for track, code in (("rigid", 1), ("elastic", 2)):
        for f in (1.2, 8.0):
            frf = railvib("frf", "--track", track, "--speed-kmh", str(speed_kmh), "--freq-hz", str(f))
            t_end = 12.0 + 10.0 / f
            sig, amp = harmonic_input(f, speed, positions, t_end, 1e-3)
            res = simulate_fmu(
                fmu_path,
                stop_time=t_end,
                output_interval=1e-3,
                input=sig,
                start_values={"track_model": code},
                output=[name for _, name in keys],
            )
            for key, name in keys:
                got = amplitude(res["time"], res[name], f, periods=6) / amp
                want = frf[key][0]
                assert abs(got / want - 1) < 5e-3, (track, f, "held", name, got, want)
            t, ys, amp = run_low_level(fmu_path, f, speed, positions, t_end, 1e-3, code)
            for col, (key, name) in enumerate(keys):
                got = amplitude(t, ys[:, col], f, periods=6) / amp
                want = frf[key][0]
                assert abs(got / want - 1) < 1e-3, (track, f, "linear", name, got, want)


def test_fmpy_command_line_with_and_without_input(fmu_path, tmp_path):
    fmpy = str(VENV_BIN / "fmpy")
    out = tmp_path / "out.csv"
    subprocess.run([fmpy, "simulate", fmu_path, "--stop-time", "1", "--output-interval", "1e-3",
                    "--output-file", str(out)], check=True)
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert len(data) == 1001
    # With an input file: a 5 mm step under every wheelset; the carbody ends up 5 mm higher
    # and its acceleration is nonzero on the way.
    inp = tmp_path / "in.csv"
    inp.write_text('"time","eta[1]","eta[2]","eta[3]","eta[4]"\n0,0,0,0,0\n0.5,0,0,0,0\n0.5,0.005,0.005,0.005,0.005\n30,0.005,0.005,0.005,0.005\n')
    subprocess.run([fmpy, "simulate", fmu_path, "--stop-time", "30", "--output-interval", "1e-2",
                    "--input-file", str(inp), "--output-file", str(out),
                    "--output-variables", "acc_centre", "z_c"], check=True)
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert np.max(np.abs(data["acc_centre"])) > 0.01
    assert abs(data["z_c"][-1] - 0.005) < 2e-4


def test_fmpy_and_our_harness_give_the_same_outputs(fmu_path, tmp_path):
    """The same FMU, the same input table, held inputs: fmpy and `railvib simulate` (our own
    importer) must agree to 1e-9 relative."""
    speed = 120 / 3.6
    a_c, a_b = 9.5, 1.28
    positions = [a_c + a_b, a_c - a_b, -a_c + a_b, -a_c - a_b]
    sig, _ = harmonic_input(3.3, speed, positions, 4.0, 1e-3)
    inp = tmp_path / "in.csv"
    with open(inp, "w") as fh:
        fh.write(",".join(f'"{n}"' for n in sig.dtype.names) + "\n")
        for row in sig:
            fh.write(",".join(repr(float(v)) for v in row) + "\n")
    names = ["acc_centre", "acc_bogie1", "acc_bogie2", "z_b1", "contact_force[1]"]
    ref = simulate_fmu(fmu_path, stop_time=4.0, output_interval=1e-3, input=sig,
                       start_values={"track_model": 2}, output=names)
    out = tmp_path / "ours.csv"
    subprocess.run([str(RAILVIB), "simulate", "--fmu", fmu_path, "--stop-time", "4", "--step", "1e-3",
                    "--set", "track_model=2", "--input", str(inp), "--outputs", ",".join(names),
                    "--output", str(out)], check=True)
    ours = np.genfromtxt(out, delimiter=",", names=True, deletechars="")
    assert len(ours) == len(ref)
    assert np.allclose(ours["time"], ref["time"], rtol=0, atol=1e-12)
    for n in names:
        scale = np.max(np.abs(ref[n]))
        assert scale > 0, n
        assert np.max(np.abs(ours[n] - ref[n])) <= 1e-9 * scale, n
