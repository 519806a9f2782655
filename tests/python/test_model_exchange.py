"""Model Exchange of RailVehicle.fmu and RailBridge.fmu, driven by fmpy: the harmonic response
against the library's frequency response (railvib frf), fmpy's simulate_fmu (CVode and its
explicit Euler) against the exact Co-Simulation step, and the bridge against its CS edition."""
import pathlib

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from me_driver import simulate_me
from test_fmpy import amplitude

ROOT = pathlib.Path(__file__).resolve().parents[2]
BRIDGE = ROOT / "target" / "fmu" / "RailBridge.fmu"

SPEED_KMH = 160.0
SPEED = SPEED_KMH / 3.6
A_C, A_B = 9.5, 1.28
POSITIONS = [A_C + A_B, A_C - A_B, -A_C + A_B, -A_C - A_B]
KEYS = (("centre", "acc_centre"), ("bogie1", "acc_bogie1"), ("bogie2", "acc_bogie2"))


def test_both_fmus_declare_model_exchange(fmu_path):
    for path, nx, nz in ((fmu_path, 48, 4), (str(BRIDGE), 200, 0)):
        md = read_model_description(path)
        assert md.modelExchange is not None and md.coSimulation is not None
        assert md.numberOfContinuousStates == nx
        assert md.numberOfEventIndicators == nz
        assert md.modelExchange.providesDirectionalDerivative and md.coSimulation.providesDirectionalDerivative
        # Every state derivative points at its state.
        for d in md.derivatives:
            assert d.variable.derivative is not None, d.variable.name


def harmonic(f_hz, amp=1e-3):
    """η_j(t) = A·cos(ω(t + s_j/V)) and its exact rate, for the inputs eta and eta_rate."""
    w = 2 * np.pi * f_hz

    def inputs(t):
        d = {}
        for j, s in enumerate(POSITIONS, start=1):
            d[f"eta[{j}]"] = amp * np.cos(w * (t + s / SPEED))
            d[f"eta_rate[{j}]"] = -amp * w * np.sin(w * (t + s / SPEED))
        return d

    return inputs, amp


@pytest.mark.parametrize(
    "track,code", [("rigid", 1), ("elastic", 2), ("extended-rigid", 3), ("extended-elastic", 4)]
)
def test_harmonic_response_matches_the_frequency_response(fmu_path, railvib, track, code):
    """fmpy's CVode (rtol 1e-8) on the FMU's derivatives, the harmonic input set at every
    evaluation: the steady-state carbody accelerations are the FRF's within 1e-4 (measured:
    ≤ 1.1e-5 at these lengths, the residue of the start transient; 1e-9 with 12 s more)."""
    for f in (1.2, 8.0):
        frf = railvib("frf", "--track", track, "--speed-kmh", str(SPEED_KMH), "--freq-hz", str(f))
        inputs, amp = harmonic(f)
        t, res = simulate_me(fmu_path, {"track_model": code}, inputs, 12.0 + 10.0 / f, [n for _, n in KEYS])
        for key, name in KEYS:
            got = amplitude(t, res[name], f, periods=6) / amp
            want = frf[key][0]
            assert abs(got / want - 1) < 1e-4, (track, f, name, got, want)


@pytest.mark.parametrize("code", [1, 2, 3, 4])
def test_simulate_fmu_model_exchange_is_the_limit_of_the_co_simulation_steps(fmu_path, code):
    """With the internal generator (the input a function of time) fmpy's own simulate_fmu
    integrates the ME FMU with CVode; the CS FMU's error against it falls at least as h² (its
    input over a step is the quadratic through the generator's η(t), η̇(t), η̇(t + h), a third-
    order error, until CVode's own error at rtol 1e-8 shows: measured ratios 79–377 between
    1 ms and 0.1 ms for the accelerations; z_c reaches CVode's 1e-8 at 0.1 ms) and is below 2e-4 at 1 ms and 2e-5 at 0.1 ms: the ME result is the
    converged one."""
    sv = {"irregularity_source": 1, "track_model": code}
    outs = ["acc_centre", "acc_bogie1", "z_c"]
    me = simulate_fmu(fmu_path, fmi_type="ModelExchange", start_values=sv, stop_time=2.0,
                      output_interval=1e-3, relative_tolerance=1e-8, output=outs)
    errs = {}
    for h in (1e-3, 1e-4):
        cs = simulate_fmu(fmu_path, fmi_type="CoSimulation", start_values=sv, stop_time=2.0,
                          output_interval=h, output=outs)
        k = int(round(1e-3 / h))
        errs[h] = {n: np.max(np.abs(me[n] - cs[n][::k])) / np.max(np.abs(cs[n])) for n in outs}
    for n in outs:
        assert errs[1e-3][n] < 2e-4, (code, n, errs)
        assert errs[1e-4][n] < 2e-5, (code, n, errs)
        # At least second order, unless the 0.1-ms error is CVode's own (z_c: 9.5e-9).
        assert 50 < errs[1e-3][n] / errs[1e-4][n] or errs[1e-4][n] < 2e-8, (code, n, errs)


def test_explicit_euler_converges_at_first_order(fmu_path):
    """fmpy's explicit Euler on the rigid track: the error against CVode halves with the step
    (first order) and is below 1 % at 40 µs. (On the elastic track the stiff Hertz contact
    made explicit Euler diverge at every step tried, 10–40 µs: use an implicit solver there.)"""
    sv = {"irregularity_source": 1, "track_model": 1}
    outs = ["acc_centre", "acc_bogie1", "z_c"]
    ref = simulate_fmu(fmu_path, fmi_type="ModelExchange", start_values=sv, stop_time=0.5,
                       output_interval=1e-3, relative_tolerance=1e-10, output=outs)
    errs = []
    for h in (4e-5, 2e-5):
        e = simulate_fmu(fmu_path, fmi_type="ModelExchange", solver="Euler", step_size=h,
                         start_values=sv, stop_time=0.5, output_interval=h, output=outs,
                         record_events=False)
        k = int(round(1e-3 / h))
        errs.append({n: np.max(np.abs(e[n][::k] - ref[n])) / np.max(np.abs(ref[n])) for n in outs})
    for n in outs:
        assert errs[0][n] < 1e-2, (n, errs)
        assert 1.8 < errs[0][n] / errs[1][n] < 2.2, (n, errs)


def test_bridge_model_exchange_matches_its_co_simulation(fmu_path):
    """One 100 kN load crossing the span at 50 m/s: the ME bridge under CVode and the CS bridge
    stepped with the load's exact velocity as input derivative agree on the midspan deflection
    and acceleration and the rail under the load, the CS error falling as h² (its modal force
    is the chord over a step)."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    path = str(BRIDGE)
    v, force, t_end, h = 50.0, 1e5, 0.7, 1e-3
    off = -100.0

    def inputs(t):
        d = {f"x_load[{j}]": off for j in range(2, 5)}
        d["x_load[1]"] = v * t
        d["force[1]"] = force
        return d

    outs = ["z_midspan", "acc_midspan", "rail_z[1]"]
    t, me = simulate_me(path, {}, inputs, t_end, outs, rtol=1e-10, model="RailBridge")
    md = read_model_description(path)
    vr = {x.name: x.valueReference for x in md.modelVariables}

    def run_cs(h):
        cs = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier="RailBridge", instanceName="cs")
        cs.instantiate()
        cs.setupExperiment(startTime=0.0)
        cs.enterInitializationMode()
        u = inputs(0.0)
        cs.setReal([vr[k] for k in u], list(u.values()))
        cs.exitInitializationMode()
        n = int(round(t_end / h))
        ys = np.zeros((n + 1, len(outs)))
        ys[0] = cs.getReal([vr[o] for o in outs])
        for k in range(n):
            u = inputs(k * h)
            cs.setReal([vr[x] for x in u], list(u.values()))
            cs.setRealInputDerivatives([vr["x_load[1]"]], [1], [v])
            cs.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            ys[k + 1] = cs.getReal([vr[o] for o in outs])
        cs.terminate()
        cs.freeInstance()
        return ys[:: int(round(1e-3 / h))]

    # Measured: 3.6e-6 (z_midspan, rail_z) and 1.2e-3 (acc_midspan: the high modes) at 1 ms,
    # a quarter of that at 0.5 ms. CVode at rtol 1e-10: at 1e-8 its absolute tolerance (rtol
    # times the nominal 1 mm) is what limits the high modes' accelerations.
    errs = []
    for h in (1e-3, 5e-4):
        ys = run_cs(h)
        errs.append({
            name: np.max(np.abs(me[name] - ys[:, i])) / np.max(np.abs(ys[:, i]))
            for i, name in enumerate(outs)
        })
    for name in outs:
        assert errs[0][name] < (1e-5 if name != "acc_midspan" else 2e-3), (name, errs)
        assert errs[0][name] / errs[1][name] > 3.0, (name, errs)
