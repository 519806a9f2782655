"""FMI cross-check bundles of RailVehicle.fmu and RailBridge.fmu, with references that are not
the FMUs' own output.

    .venv/bin/python python/railvib_crosscheck.py DIR [--fmu-dir target/fmu] [--railvib target/release/railvib]

writes DIR/<fmi-version>/<cs|me>/<platform>/railvib/<version>/<Model>/ with <Model>.fmu,
<Model>_in.csv, <Model>_ref.csv, <Model>_ref.opt, ReadMe.txt and scenario.json for every
scenario, interface and platform (FMI 2.0: linux64, win64; FMI 3.0: x86_64-linux,
x86_64-windows, aarch64-linux) whose binary the built archive carries; it says which platforms
it left out (aarch64-linux needs `fmu-build --all-platforms`). A cross-check FMU is a self-contained experiment: each bundle's
FMU is the built archive with the scenario's parameters written as start values into its
modelDescription.xml (binaries untouched).

References (independent of the FMUs' code):
* vehicle scenarios: the exact linear response computed in the frequency domain. For each
  wheelset j, the complex frequency response H_j(f) of the carbody accelerations to that
  wheelset's irregularity alone comes from `railvib frf --wheelset j --grid DF:N` (the library's
  dynamic-stiffness solve, not the FMU's time stepping); the input η_j(t) − η_j(0) (the FMU
  starts in static equilibrium with the inputs at t = 0), tapered smoothly to zero after the
  stop time and followed by a tail long enough for every mode to decay, is transformed with an
  FFT, multiplied by H_j and transformed back; the four responses add up.
* the random ride uses the FMU's internal generator; its profile under each wheelset comes
  from `railvib profile` (the library's generator: the input definition, not the response).
* the vehicle–bridge passage: the monolithic reference of the coupled system (`railvib
  passage`, vehicle and span as one linear system); its deck displacement under each wheelset
  is the vehicle FMU's input, its carbody accelerations the reference.
* the bridge scenario: four constant moving loads; the closed-form modal solution of the
  simply supported beam (each mode a damped oscillator under F·sin(nπx(t)/L) from rest, solved
  analytically, free vibration after the load leaves), summed over the FMU's modes.

Every bundle is checked against the FMU (on this machine's platform, with fmpy) when it is
made, in both of the kit's bands (below); a bundle whose FMU run misses its reference is not
written (the script fails). Each bundle's scenario.json carries its strict band: per signal the
reference's stated error, the FMU's discretisation error at the bundle's step (step doubling)
and the tolerance made of them.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import shutil
import subprocess
import sys
import zipfile
import xml.etree.ElementTree as ET

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
VERSION = "0.1.0"
TOOL = "railvib"
PLATFORMS = {"2.0": ["linux64", "win64"], "3.0": ["x86_64-linux", "x86_64-windows", "aarch64-linux"]}
HOST = {"2.0": "linux64", "3.0": "x86_64-linux"}
V = 200 / 3.6  # running speed of every scenario, m/s
ACC = ["acc_centre", "acc_bogie1", "acc_bogie2"]

# The two bands of the kit (docs/regression-testing.md, "Two bands").
#
# fmpy's cross-check band: fmpy.util.validate_signal's construction (the FMI cross-check's), with
# the band resampled at the reference's own samples, a horizontal tolerance of DX samples and a
# vertical one of DY times the reference's range; a run passes with no sample outside.
DX = 3
DY = 0.01
#
# The strict band (the kit's default): the reference ± tol·range at every reference sample, no
# horizontal widening, tol = the reference's stated error (REF_ERROR, a fraction of the range)
# + DISC_FACTOR × the FMU's discretisation error at the bundle's step. That error is estimated
# when the bundle is made by step doubling: the held input of each step makes it first order in
# h, so e(h) ≈ 2·max|y(h) − y(h/2)| / range (Richardson; in Model Exchange plus CVode's error,
# bounded by max|y(RelTol) − y(10·RelTol)|); DISC_FACTOR covers the estimate's own next-order
# term. Measured against the references it is 1.0–1.5 × the actual error.
# REF_ERROR: the bound test_regression.py's test_the_reference_methods_against_independent_results
# holds the frequency-domain method to (measured 3.0e-6); the monolithic passage (RK4 at 20 µs)
# and the bridge's closed form are below it (their bundles' whole error is the FMU's, to three
# digits of the step-doubling estimate).
REF_ERROR = 1e-4
DISC_FACTOR = 1.2
BANDS = ("strict", "fmpy")

# ---------------------------------------------------------------------------------------------
# Scenarios


def scenarios():
    """Every scenario: name, FMU, start values, stop time, step, outputs, input function."""
    out = []
    track_names = {1: "rigid", 2: "elastic", 3: "extended-rigid", 4: "extended-elastic"}
    for code, name in track_names.items():
        out.append(dict(
            name=f"RailVehicle_harmonic_{name.replace('-', '_')}", fmu="RailVehicle",
            kind="harmonic", track=name, start={"track_model": code, "speed": V},
            stop=6.0, step=5e-4, outputs=ACC, me=code == 1, tones=HARMONIC,
            about=f"harmonic track, {name} track model (track_model = {code}), 200 km/h: "
                  "eta(x) = 2 mm sin(2π·1.2 Hz·x/V) + 0.3 mm sin(2π·8 Hz·x/V) under each wheelset "
                  "at its position x = V·t + s_j"))
    out.append(dict(
        name="RailVehicle_antisymmetric_bending", fmu="RailVehicle", kind="harmonic", track="rigid",
        start={"track_model": 1, "speed": V, "bending_modes": 2}, params={"bending_modes": 2},
        stop=2.5, step=1e-4, outputs=ACC, me=False, tones=[(0.3e-3, 21.9)],
        no_me="25 000 output points at 0.1 ms: three ME runs would cost minutes; the CS bundles hold T_3",
        # 18 input samples per period: the table's linear interpolation departs from the tone
        # by (ωΔt)²/8 = 1.5e-4 of its amplitude
        input_dt=2.5e-4,
        about="the carbody's antisymmetric bending mode T_3 (bending_modes = 2, 21.93 Hz) excited at "
              "resonance: eta(x) = 0.3 mm sin(2π·21.9 Hz·x/V) under each wheelset, rigid track, "
              "200 km/h (the bogies 19 m apart see it in antiphase); the only bundle in which EI, "
              "the bending stiffness of the antisymmetric mode, shows"))
    out.append(dict(
        name="RailVehicle_random_generator", fmu="RailVehicle", kind="random", track="elastic",
        start={"track_model": 2, "speed": V, "irregularity_source": 1, "seed": 3},
        stop=6.0, step=5e-4, outputs=ACC, me=True,
        about="random ride with the internal generator (irregularity_source = 1), ORE B176 low, "
              "seed 3, 600 lines 0.2–100 Hz, elastic track, 200 km/h"))
    out.append(dict(
        name="RailVehicle_dipped_joint_external", fmu="RailVehicle", kind="dip", track="external",
        start={"track_model": 5, "speed": V},
        stop=2.0, step=1e-4, outputs=ACC, me=False, input_dt=2.5e-4,   # 10 input samples per metre
        about="a dipped joint (cosine dip 1 mm deep, 2.5 m long, starting 10 m ahead of wheelset 1) "
              "on the external track (track_model = 5, rail_z = 0: the wheelsets on the Hertz "
              "contact over a rigid rail), 200 km/h"))
    out.append(dict(
        name="RailVehicle_bridge_passage", fmu="RailVehicle", kind="passage", track="external",
        start={"track_model": 5, "speed": V, "x_start": -1.0},
        stop=1.5, step=1e-4, outputs=ACC, me=False,
        about="the vehicle–bridge passage: the vehicle on the external track (track_model = 5, "
              "x_start = -1 m) over the 25 m span of RailBridge.fmu's defaults at 200 km/h, its rail_z[j] "
              "(the deck under wheelset j) taken from the monolithic vehicle–bridge reference "
              "(railvib passage: vehicle and span as one linear system, RK4 at 20 µs)"))
    out.append(dict(
        name="RailBridge_moving_loads", fmu="RailBridge", kind="bridge",
        start={}, stop=1.5, step=1e-4, outputs=["z_midspan", "acc_midspan"], me=False,
        about="the bridge alone: four constant 100 kN loads at the seed001 axle spacing (2a_b = 2.56 m, "
              "2a_c = 19 m) crossing the 25 m span at 200 km/h, the leading one 1 m before it at t = 0"))
    return out


# the harmonic track of the RailVehicle_harmonic_* scenarios: (amplitude m, frequency Hz at V)
HARMONIC = [(2e-3, 1.2), (0.3e-3, 8.0)]


def wheelset_offsets(params=None):
    """s_j (m, from the carbody centre, + forwards) of the seed001 vehicle, or with the a_c, a_b
    of --param."""
    params = params or {}
    a_c, a_b = params.get("a_c", 9.5), params.get("a_b", 1.28)
    return np.array([a_c + a_b, a_c - a_b, -a_c + a_b, -a_c - a_b])


_PASSAGE = {}


def passage(railvib, sc):
    """The monolithic vehicle–bridge passage (`railvib passage`), every 0.1 ms."""
    key = (railvib, tuple(cli_params(sc)))
    if key not in _PASSAGE:
        out = subprocess.run([railvib, "passage", "--speed-kmh", repr(sc["start"]["speed"] * 3.6),
                              "--x-start", repr(sc["start"]["x_start"]), "--step", "1e-4", "--substeps", "5",
                              "--stop-time", repr(sc["stop"])] + cli_params(sc),
                             check=True, capture_output=True, text=True).stdout
        _PASSAGE[key] = np.genfromtxt(out.splitlines(), delimiter=",", names=True, deletechars="")
    return _PASSAGE[key]


def profile(sc, t, railvib):
    """η_j(t), shape (4, len(t)): what each wheelset sees."""
    s = wheelset_offsets(sc.get("params"))
    if sc["kind"] == "harmonic":
        x = V * t[None, :] + s[:, None]
        return sum(a * np.sin(2 * np.pi * f * x / V) for a, f in sc.get("tones", HARMONIC))
    if sc["kind"] == "dip":
        x = V * t[None, :] + (s[:, None] - s[0]) - 10.0  # from the dip's start
        lam, d = 2.5, 1e-3
        return np.where((x > 0) & (x < lam), -0.5 * d * (1 - np.cos(2 * np.pi * x / lam)), 0.0)
    if sc["kind"] == "random":
        st = sc["start"]
        dt = t[1] - t[0]
        out = subprocess.run([railvib, "profile", "--speed-kmh", repr(st["speed"] * 3.6), "--spectrum", "ore-b176-low",
                              "--seed", str(st["seed"]), "--step", repr(float(dt)), "--stop-time", repr(float(t[-1] + dt / 2))]
                             + cli_params(sc),
                             check=True, capture_output=True, text=True).stdout
        a = np.loadtxt(out.splitlines(), delimiter=",", skiprows=1)
        assert np.allclose(a[:, 0], t, atol=1e-9)
        return a[:, 1:5].T
    raise ValueError(sc["kind"])


# ---------------------------------------------------------------------------------------------
# References


FFT_DT = 5e-4     # sample interval of the frequency-domain solution (Nyquist 1 kHz)
FFT_N = 2 ** 17   # 65.5 s: the record, a 1-s taper and a tail of ≥ 57 s in which every mode decays


def cli_params(sc):
    """The scenario's --param overrides as railvib arguments (the same names as the FMU's)."""
    return [a for k, v in sc.get("params", {}).items() for a in ("--param", f"{k}={v!r}")]


def frf(railvib, sc, j, df, n):
    """Complex H_j(k·df), k = 1…n, of the three carbody accelerations to wheelset j alone."""
    out = subprocess.run([railvib, "frf", "--track", sc["track"], "--wheelset", str(j), "--grid", f"{df!r}:{n}", "--json"]
                         + cli_params(sc),
                         check=True, capture_output=True, text=True).stdout
    c = json.loads(out)["complex"]
    return {k: np.array(c[p]["re"]) + 1j * np.array(c[p]["im"])
            for k, p in zip(ACC, ("centre", "bogie1", "bogie2"))}


def vehicle_reference(sc, t_out, railvib):
    """The exact response of the carbody accelerations at t_out (see the module's docstring)."""
    t = np.arange(FFT_N) * FFT_DT
    stop = sc["stop"]
    eta = profile(sc, t[t <= stop + 1.0 + 1e-9], railvib)
    m = eta.shape[1]
    x = np.zeros((4, FFT_N))
    x[:, :m] = eta - eta[:, :1]
    # smooth taper to zero over the second after the stop time (causal: t ≤ stop is unaffected)
    tt = t[:m]
    w = np.where(tt <= stop, 1.0, 0.5 * (1 + np.cos(np.pi * np.clip(tt - stop, 0, 1))))
    x[:, :m] *= w
    X = np.fft.rfft(x, axis=1)
    df = 1.0 / (FFT_N * FFT_DT)
    nf = X.shape[1] - 1
    y = {k: np.zeros(X.shape[1], complex) for k in ACC}
    for j in range(4):
        H = frf(railvib, sc, j + 1, df, nf)
        for k in ACC:
            y[k][1:] += H[k] * X[j, 1:]   # H(0) of an acceleration is 0
    res = {k: np.interp(t_out, t, np.fft.irfft(y[k], n=FFT_N)) for k in ACC}
    return res, x


def bridge_params(md):
    v = {s.name: s.start for s in md.modelVariables}
    return dict(L=float(v["L"]), EI=float(v["EI"]), mu=float(v["mu"]), zeta=float(v["zeta"]), n=int(v["n_modes"]))


BRIDGE_F = 1e5
BRIDGE_X0 = -1.0 - np.array([0.0, 2.56, 19.0, 21.56])   # positions at t = 0, m


def bridge_loads(t):
    return np.full((4, len(t)), BRIDGE_F), BRIDGE_X0[:, None] + V * t[None, :]


def bridge_reference(p, t, speed=None, x0=None, force=None):
    """Closed-form modal solution for constant loads moving at V (module docstring).

    q̈ + 2ζωq̇ + ω²q = −(2/(μL))·F·sin(Ω(t − t_in)) while the load is on the span (Ω = nπV/L),
    from rest at t_in; free vibration after t_out. Returns z_midspan, rail_z[1], acc_midspan."""
    L, EI, mu, zeta, nm = p["L"], p["EI"], p["mu"], p["zeta"], p["n"]
    V_ = V if speed is None else speed
    X0 = BRIDGE_X0 if x0 is None else np.asarray(x0, dtype=float)
    F_ = BRIDGE_F if force is None else force
    z_mid = np.zeros_like(t)
    a_mid = np.zeros_like(t)
    z_r1 = np.zeros_like(t)
    x1 = X0[0] + V_ * t
    for n in range(1, nm + 1):
        w = (n * np.pi / L) ** 2 * np.sqrt(EI / mu)
        wd = w * np.sqrt(1 - zeta ** 2)
        Om = n * np.pi * V_ / L
        q = np.zeros_like(t)
        qd = np.zeros_like(t)
        qdd = np.zeros_like(t)
        for x0 in X0:
            t_in, t_out = -x0 / V_, (L - x0) / V_
            A = -2 * F_ / (mu * L)
            # particular solution of A·sin(Ω τ): Im(P e^{iΩτ}), P = A / (ω² − Ω² + 2iζωΩ)
            P = A / (w ** 2 - Om ** 2 + 2j * zeta * w * Om)
            def part(tau):
                e = np.exp(1j * Om * tau)
                return (P * e).imag, (1j * Om * P * e).imag
            # homogeneous part e^{−ζωτ}(c1 cos ωdτ + c2 sin ωdτ) cancels the particular at τ = 0
            q0, v0 = part(0.0)
            c1 = -q0
            c2 = (-v0 + zeta * w * c1) / wd
            def free(tau, a, b):
                e = np.exp(-zeta * w * tau)
                c, s = np.cos(wd * tau), np.sin(wd * tau)
                qq = e * (a * c + b * s)
                vv = e * ((-zeta * w * a + wd * b) * c + (-zeta * w * b - wd * a) * s)
                return qq, vv
            on = (t > t_in) & (t <= t_out)
            tau = t[on] - t_in
            qp, vp = part(tau)
            qh, vh = free(tau, c1, c2)
            q[on] += qp + qh
            qd[on] += vp + vh
            qdd[on] += A * np.sin(Om * tau)
            # after the exit: free vibration from the state at t_out
            T = t_out - t_in
            qp, vp = part(T)
            qh, vh = free(T, c1, c2)
            qe, ve = qp + qh, vp + vh
            after = t > t_out
            a2 = qe
            b2 = (ve + zeta * w * qe) / wd
            qf, vf = free(t[after] - t_out, a2, b2)
            q[after] += qf
            qd[after] += vf
        qdd += -2 * zeta * w * qd - w ** 2 * q
        z_mid += np.sin(n * np.pi / 2) * q
        a_mid += np.sin(n * np.pi / 2) * qdd
        on1 = (x1 > 0) & (x1 < L)
        z_r1 += np.where(on1, np.sin(n * np.pi * np.clip(x1, 0, L) / L), 0.0) * q
    return {"z_midspan": z_mid, "rail_z[1]": z_r1, "acc_midspan": a_mid}


# ---------------------------------------------------------------------------------------------
# Running an FMU with fmpy and comparing


def input_table(sc, fmi_version, railvib=None):
    """The scenario's input as a structured array in fmpy's layout (None: no inputs)."""
    if sc["kind"] == "random":
        return None
    dt = sc.get("input_dt", 1e-3)
    t = np.round(np.arange(0, sc["stop"] + dt / 2, dt), 12)
    if sc["kind"] == "bridge":
        f, x = bridge_loads(t)
        groups = [("force", f), ("x_load", x)]
    elif sc["kind"] == "passage":
        # 0.25 ms samples of the reference's deck displacement under each wheelset (the
        # cross-check's 1 MB limit on a CSV), linearly interpolated by the importer
        dt = 2.5e-4
        t = np.round(np.arange(0, sc["stop"] + dt / 2, dt), 12)
        m = passage(railvib, sc)
        groups = [("rail_z", np.array([np.interp(t, m["time"], m[f"rail_z[{j}]"]) for j in range(1, 5)]))]
    else:
        groups = [("eta", profile(sc, t, railvib))]
    if fmi_version == "3.0":
        # RailBridge's force and x_load are arrays of 64 (n_loads = 4 of them act): the
        # four loads, the others 0 (acting on nothing)
        size = {"force": 64, "x_load": 64}
        dtype = [("time", np.float64)] + [(g, np.float64, (size.get(g, 4),)) for g, _ in groups]
        a = np.zeros(len(t), dtype=dtype)
        for g, v in groups:
            a[g][:, :4] = v.T
    else:
        dtype = [("time", np.float64)] + [(f"{g}[{j}]", np.float64) for g, _ in groups for j in range(1, 5)]
        a = np.zeros(len(t), dtype=dtype)
        for g, v in groups:
            for j in range(4):
                a[f"{g}[{j + 1}]"] = v[j]
    a["time"] = t
    return a


def complete_inputs(fmu, inputs):
    """`inputs` with a column for every Real input variable it leaves out, held at the
    variable's start value: what fmpy does with a missing input anyway, without its warning
    for each of them (rail_z and eta_rate of the vehicle, the idle loads 5…64 of the bridge)."""
    if inputs is None:
        return None
    from fmpy import read_model_description
    extra = []
    for v in read_model_description(str(fmu)).modelVariables:
        if v.causality != "input" or v.name in inputs.dtype.names or v.type not in ("Real", "Float64"):
            continue
        dims = tuple(int(d.start) for d in v.dimensions if d.start is not None)
        if len(dims) != len(v.dimensions):
            continue   # sized by a structural parameter: left to fmpy
        start = np.array(str(v.start if v.start is not None else 0).split(), dtype=np.float64)
        if dims:
            start = np.broadcast_to(start, dims) if start.size == 1 else start.reshape(dims)
        extra.append((v.name, dims, start if dims else start[0]))
    if not extra:
        return inputs
    dtype = inputs.dtype.descr + [(name, np.float64, dims) if dims else (name, np.float64)
                                  for name, dims, _ in extra]
    out = np.zeros(len(inputs), dtype=dtype)
    for name in inputs.dtype.names:
        out[name] = inputs[name]
    for name, _, start in extra:
        out[name] = start
    return out


ME_RTOL = 1e-8   # CVode's relative tolerance in the Model Exchange runs (the bundles' RelTol)


def run_fmu(fmu, sc, fmi_type, inputs, start_values=None, rtol=ME_RTOL):
    """The scenario through fmpy's simulate_fmu (held inputs, as the cross-check importers)."""
    from fmpy import simulate_fmu
    sv = dict(start_values if start_values is not None else sc["start"])
    kw = {}
    if fmi_type == "ModelExchange":
        kw = dict(solver="CVode", relative_tolerance=rtol)
    return simulate_fmu(str(fmu), fmi_type=fmi_type, start_values=sv, stop_time=sc["stop"],
                        step_size=sc["step"], output_interval=sc["step"],
                        input=complete_inputs(fmu, inputs), output=sc["outputs"], **kw)


def compare(result, reference, band="strict", tolerance=None, dx=DX, dy=DY):
    """Each reference signal against the result in one of the kit's bands (BANDS). Per signal:
    the fraction of samples outside, the max error / range, the band (t, lo, hi), the samples
    outside (t, y) and the band's vertical tolerance (fraction of the range).

    * "strict": the reference ± tolerance[name] × its range at every reference sample (the
      result interpolated to the reference's times, which lie on its output grid);
    * "fmpy": fmpy.util.validate_signal's band (dx samples horizontally, dy × range vertically),
      judged at the result's samples.
    `result` and `reference` are structured arrays with 'time'."""
    t_ref = np.array(reference["time"], dtype=float)
    t = np.array(result["time"], dtype=float)
    out = {}
    for name in reference.dtype.names[1:]:
        y_ref = np.array(reference[name], dtype=float)
        y = np.array(result[name], dtype=float)
        rng = np.ptp(y_ref)
        dev = np.abs(np.interp(t_ref, t, y) - y_ref)
        err = np.max(dev) / rng
        if band == "strict":
            if tolerance is None or name not in tolerance:
                raise ValueError(f"no strict tolerance for {name}: a bundle made before the strict band "
                                 "(make the bundles again, or pass --band fmpy)")
            tol = float(tolerance[name])
            i_out = dev > tol * rng
            tb, lo, hi = t_ref, y_ref - tol * rng, y_ref + tol * rng
            pts = (t_ref[i_out], np.interp(t_ref, t, y)[i_out])
        elif band == "fmpy":
            from fmpy.util import validate_signal
            tb, lo, hi, i_out = validate_signal(t=t, y=y, t_ref=t_ref.copy(), y_ref=y_ref, num=len(t_ref), dx=dx, dy=dy)
            tol = dy
            pts = (t[i_out], y[i_out])
        else:
            raise ValueError(f"band {band!r}: one of {', '.join(BANDS)}")
        out[name] = dict(outliers=float(np.mean(i_out)), error=float(err), band=(tb, lo, hi), points=pts,
                         tolerance=tol)
    return out


def strict_tolerances(sc):
    """The strict band's tolerance of each signal from a bundle's scenario.json (None if the
    bundle predates it)."""
    st = sc.get("strict")
    return {k: v["tolerance"] for k, v in st.items()} if st else None


def discretisation_error(fmu, sc, fmi_type, inputs, res, reference):
    """The FMU's error at the bundle's step, per signal, as a fraction of the reference's range at
    its samples (module header, the strict band). Step doubling: the FMU again at half the step,
    e(h) ≈ 2·max|y(h) − y(h/2)|. In Model Exchange CVode's own error at RelTol 1e-8 dominates
    (2e-4 of the range, against 2e-5 for the inputs held over an output interval); a third run
    at 10 × RelTol adds max|y(rtol) − y(10·rtol)|, an upper bound of it while the error grows at
    least as rtol^0.3 (measured: as rtol^0.45, 2.2e-4 at 1e-8, 8.1e-5 at 1e-9; a tighter run
    costs minutes in fmpy)."""
    t_ref = np.array(reference["time"], dtype=float)

    def at_ref(r, name):
        return np.interp(t_ref, np.array(r["time"], float), np.array(r[name], float))

    half = run_fmu(fmu, dict(sc, step=sc["step"] / 2), fmi_type, inputs)
    loose = run_fmu(fmu, sc, fmi_type, inputs, rtol=ME_RTOL * 10) if fmi_type == "ModelExchange" else None
    out = {}
    for name in reference.dtype.names[1:]:
        y = at_ref(res, name)
        e = 2 * np.max(np.abs(y - at_ref(half, name)))
        if loose is not None:
            e += np.max(np.abs(y - at_ref(loose, name)))
        out[name] = float(e / np.ptp(np.array(reference[name], float)))
    return out


def strict_band(disc):
    """scenario.json's "strict" entry: per signal the reference's stated error, the estimated
    discretisation error and the tolerance REF_ERROR + DISC_FACTOR × it."""
    return {k: dict(reference_error=REF_ERROR, discretisation_error=float(f"{e:.3g}"),
                    tolerance=float(f"{REF_ERROR + DISC_FACTOR * e:.3g}")) for k, e in disc.items()}


def cross_check_verdict(result, reference):
    """The FMI cross-check's own criterion (fmpy.util.validate_result, default band): the largest
    fraction of samples outside the band; the cross-check passes below 0.1."""
    from fmpy.util import validate_result
    return float(validate_result(result=result, reference=reference))


def plot(path, result, reference, cmp, title, window=None):
    """Result, reference and the band of every signal, one panel each (PNG); `window` = (t0, t1)
    limits the time axis."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = list(cmp)
    fig, axes = plt.subplots(len(names), 1, figsize=(10, 2.6 * len(names)), sharex=True, squeeze=False)
    for ax, name in zip(axes[:, 0], names):
        tb, lo, hi = cmp[name]["band"]
        ax.fill_between(tb, lo, hi, color="tab:blue", alpha=0.3, lw=0, label="band")
        ax.plot(reference["time"], reference[name], "k-", lw=0.8, label="reference")
        ax.plot(result["time"], result[name], "r-", lw=0.6, label="result")
        t_out, y_out = cmp[name]["points"]
        if len(t_out):
            ax.plot(t_out, y_out, "r.", ms=2, label="outside the band")
        if window is not None:
            ax.set_xlim(*window)
        ax.set_ylabel(name)
        ax.set_title(f"{name}: {100 * cmp[name]['outliers']:.1f} % of samples outside the band "
                     f"(± {cmp[name]['tolerance']:.2g} of the range)", fontsize=9)
    axes[0, 0].legend(loc="lower left", bbox_to_anchor=(0, 1.12), ncol=4, fontsize=8, frameon=False)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


# ---------------------------------------------------------------------------------------------
# Writing bundles


def csv_write(path, table):
    """fmpy.util.write_csv's format (arrays as space-separated values) with %.12g numbers."""
    with open(path, "w") as f:
        f.write(",".join(f'"{n}"' for n in table.dtype.names) + "\n")
        for row in table:
            cells = []
            for n in table.dtype.names:
                v = row[n]
                cells.append(" ".join(f"{x:.12g}" for x in np.ravel(v)) if np.ndim(v) else f"{v:.12g}")
            f.write(",".join(cells) + "\n")


def scenario_fmu(src, dst, sc):
    """Copy of the FMU archive with the scenario's start values and DefaultExperiment in its
    modelDescription.xml (binaries untouched)."""
    with zipfile.ZipFile(src) as z:
        md = z.read("modelDescription.xml").decode()
        root = ET.fromstring(md)
        for sv in root.iter("ModelVariables"):
            for v in sv:
                if v.get("name") in sc["start"]:
                    val = sc["start"][v.get("name")]
                    el = v.find("./*") if len(v) else v  # 2.0: <Real start=…/>; 3.0: attributes on v
                    target = v if root.get("fmiVersion", "").startswith("3") else el
                    target.set("start", str(val) if not isinstance(val, float) else repr(val))
        de = root.find("DefaultExperiment")
        if de is None:
            de = ET.SubElement(root, "DefaultExperiment")
        de.set("startTime", "0.0")
        de.set("stopTime", repr(sc["stop"]))
        de.set("stepSize", repr(sc["step"]))
        de.attrib.pop("tolerance", None)
        new = ET.tostring(root, encoding="unicode", xml_declaration=False)
        new = '<?xml version="1.0" encoding="UTF-8"?>\n' + new
        with zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as out:
            for item in z.infolist():
                data = new.encode() if item.filename == "modelDescription.xml" else z.read(item.filename)
                out.writestr(item, data)


def archive_platforms(fmu):
    """The platforms whose binary the FMU archive carries (binaries/<platform>/ with a file)."""
    with zipfile.ZipFile(fmu) as z:
        return {n.split("/")[1] for n in z.namelist()
                if n.startswith("binaries/") and n.count("/") >= 2 and not n.endswith("/")}


def fmpy_version():
    import fmpy
    return fmpy.__version__


def readme(sc, fmi_version, fmi_type, platform, checks, fmpy_checks, strict):
    lines = [
        f"{sc['name']}: {sc['about']}.",
        "",
        f"FMU: railvib {VERSION} {sc['fmu']}.fmu (FMI {fmi_version}, {'Co-Simulation' if fmi_type == 'cs' else 'Model Exchange'}), platform {platform}.",
        "The archive is the built FMU with these start values in its modelDescription.xml: "
        + (", ".join(f"{k} = {v}" for k, v in sc["start"].items()) or "none (defaults)") + ".",
        f"Experiment: 0 … {sc['stop']} s, communication step {sc['step']} s, inputs (if any) from {sc['name']}_in.csv, "
        "linearly interpolated and held over each step.",
        "",
        "Reference (" + sc["name"] + "_ref.csv): not this FMU's output. "
        + {"bridge": "The closed-form modal solution of the simply supported beam under constant moving loads.",
           "passage": "The monolithic vehicle–bridge passage (railvib passage: vehicle and span as one "
                      "time-varying linear system, RK4 at 20 µs), whose deck displacement under each wheelset "
                      "is the input rail_z[j] (" + sc["name"] + "_in.csv) and whose carbody accelerations are the reference."
           }.get(sc["kind"],
                 "The exact linear response in the frequency domain: the library's complex FRF of each wheelset "
                 "(railvib frf --wheelset j) times the FFT of that wheelset's input, transformed back."),
        "",
        f"Checked against the FMU when this bundle was made (fmpy {fmpy_version()}, with the {HOST[fmi_version]} binary of "
        "this same archive; linux64, win64 and aarch64-linux give identical outputs bit for bit, README 'Platforms'): "
        "max |FMU − reference| / range of the reference, and the fraction of samples outside each of the kit's "
        "bands: the strict band (the kit's default: the reference ± tolerance × its range at every sample, the "
        f"tolerance = the reference's stated error {REF_ERROR:g} + {DISC_FACTOR:g} × the FMU's discretisation error "
        "at this step, estimated by step doubling: 2·max|y(h) − y(h/2)| / range"
        + (", plus CVode's error max|y(RelTol) − y(10·RelTol)| / range" if fmi_type == "me" else "")
        + ") and fmpy's cross-check band "
        f"(fmpy.util.validate_signal, dx = {DX} samples, dy = {DY} of the range):",
    ]
    for name, c in checks.items():
        st = strict[name]
        lines.append(f"  {name}: error {c['error']:.2e}; strict tolerance {st['tolerance']:.3g} (discretisation "
                     f"{st['discretisation_error']:.3g}), outside {100 * c['outliers']:.2f} %; fmpy band outside "
                     f"{100 * fmpy_checks[name]['outliers']:.2f} %")
    lines.append("")
    lines.append("Made by: .venv/bin/python python/railvib_crosscheck.py DIR (docs/regression-testing.md).")
    return "\n".join(lines) + "\n"


def bundle_dirs(root):
    """Every bundle directory under root (depth 6: version/type/platform/tool/version/model)."""
    root = pathlib.Path(root)
    return sorted(p for p in root.glob("*/*/*/*/*/*") if p.is_dir())


def validate(root):
    """fmpy's cross-check validation of every bundle: fmpy.cross_check.validate_vendor_repo's
    validate_repo on a vendor tree whose `fmus` is `root` (it walks FMI 1.0/2.0 only), and its
    validate_test_fmu on every bundle, FMI 3.0 included. Returns (count, problems)."""
    import tempfile
    from fmpy.cross_check.validate_vendor_repo import validate_repo, validate_test_fmu
    root = pathlib.Path(root).resolve()
    problems = []
    dirs = bundle_dirs(root)
    for d in dirs:
        problems += validate_test_fmu(str(d))
    with tempfile.TemporaryDirectory() as vendor:
        os.symlink(root, os.path.join(vendor, "fmus"))
        n2, _, p2 = validate_repo(vendor)
    problems += p2
    # validate_repo counts every bundle directory it walks (and validates the 1.0/2.0 ones)
    if n2 != len(dirs):
        problems.append(f"validate_repo walked {n2} bundle directories, expected {len(dirs)}")
    return len(dirs), problems


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", type=pathlib.Path)
    ap.add_argument("--fmu-dir", type=pathlib.Path, default=ROOT / "target" / "fmu")
    ap.add_argument("--railvib", default=str(ROOT / "target" / "release" / "railvib"))
    ap.add_argument("--only", help="comma-separated scenario names (default: all)")
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                    help="a vehicle parameter for every RailVehicle scenario (repeatable): a start value "
                         "of the bundle's FMU and a --param of the references' railvib calls")
    ap.add_argument("--validate-only", action="store_true", help="only run fmpy's cross-check validation of DIR")
    a = ap.parse_args(argv)
    if a.validate_only:
        n, problems = validate(a.dir)
        print(f"fmpy cross-check validation: {n} bundles, {len(problems)} problems")
        for p in problems:
            print("  " + p)
        return 1 if problems or n == 0 else 0
    from fmpy import read_model_description

    failures = []
    left_out = set()
    estimated = {}
    if not a.only:
        # a fresh kit: this tool's own subtrees only (other vendors' bundles in DIR stay)
        for v, plats in PLATFORMS.items():
            for t in ("cs", "me"):
                for pl in plats:
                    shutil.rmtree(a.dir / v / t / pl / TOOL / VERSION, ignore_errors=True)
    params = {}
    for p in a.param:
        k, _, v = p.partition("=")
        params[k.strip()] = float(v)
    for sc in scenarios():
        if a.only and sc["name"] not in a.only.split(","):
            continue
        if params and sc["fmu"] == "RailVehicle":
            sc["params"] = dict(sc.get("params", {}), **params)
            sc["start"] = dict(sc["start"], **params)
        # the reference, on the output grid of the step (subsampled for the CSV)
        # reference samples: 2 ms for the carbody (≤ 100 Hz of content), 0.25 ms for the
        # bridge, whose midspan acceleration carries its 10th mode (355 Hz)
        n_ref = int(round(sc["stop"] / (2.5e-4 if sc["kind"] == "bridge" else 2e-3)))
        t_ref = np.linspace(0, sc["stop"], n_ref + 1)
        if sc["kind"] == "bridge":
            md = read_model_description(str(a.fmu_dir / "RailBridge.fmu"))
            ref = bridge_reference(bridge_params(md), t_ref)
        elif sc["kind"] == "passage":
            m = passage(a.railvib, sc)
            ref = {k: np.interp(t_ref, m["time"], m[k]) for k in ACC}
        else:
            ref, _ = vehicle_reference(sc, t_ref, a.railvib)
        reference = np.zeros(len(t_ref), dtype=[("time", float)] + [(k, float) for k in sc["outputs"]])
        reference["time"] = t_ref
        for k in sc["outputs"]:
            reference[k] = ref[k]
        for fmi_version in ("2.0", "3.0"):
            src = a.fmu_dir / (f"{sc['fmu']}.fmu" if fmi_version == "2.0" else f"fmi3/{sc['fmu']}.fmu")
            inputs = input_table(sc, fmi_version, a.railvib)
            for fmi_type, ftype in (("cs", "CoSimulation"), ("me", "ModelExchange")):
                if fmi_type == "me" and not sc["me"]:
                    # fmpy 0.3.32's simulate_fmu applies a time-varying input to a Model Exchange
                    # FMU only at output points and root-function calls; with the stiff Hertz
                    # contact (elastic and external tracks) its CVode then stops with "mxstep
                    # steps taken" (README, Model Exchange); the same on the extended-rigid
                    # track (stiff longitudinal links); the bridge's moving loads then jump
                    # (measured: 1.2 of the range in acc_midspan): no ME bundle for these.
                    why = sc.get("no_me", "fmpy's ME input handling")
                    print(f"{sc['name']:36s} FMI {fmi_version} me: no bundle ({why})")
                    continue
                # the check on this machine's platform
                try:
                    res = run_fmu(src, sc, ftype, inputs)
                except Exception as e:
                    failures.append(f"{sc['name']} {fmi_version} {fmi_type}: {e}")
                    print(f"{sc['name']:36s} FMI {fmi_version} {fmi_type}: FAILED to run: {e}", flush=True)
                    continue
                # the FMI 3.0 edition's result equals the 2.0 one bit for bit (the same code):
                # then its discretisation error is the same and is not estimated again
                key = (sc["name"], fmi_type)
                if key in estimated and all(np.array_equal(res[k], estimated[key][0][k]) for k in sc["outputs"]):
                    disc = estimated[key][1]
                else:
                    disc = discretisation_error(src, sc, ftype, inputs, res, reference)
                    estimated[key] = (res, disc)
                strict = strict_band(disc)
                cmp = compare(res, reference, "strict", {k: v["tolerance"] for k, v in strict.items()})
                cmp_fmpy = compare(res, reference, "fmpy")
                verdict = cross_check_verdict(res, reference)
                bad = [n for n, c in cmp.items() if c["outliers"] > 0] + \
                      [f"{n} (fmpy band)" for n, c in cmp_fmpy.items() if c["outliers"] > 0]
                status = "ok" if not bad else "FAILED"
                print(f"{sc['name']:36s} FMI {fmi_version} {fmi_type}: " +
                      ", ".join(f"{n} {c['error']:.2e} (strict {strict[n]['tolerance']:.2e})" for n, c in cmp.items()) +
                      f"; cross-check criterion {verdict:.3f}; {status}", flush=True)
                if bad:
                    failures.append(f"{sc['name']} {fmi_version} {fmi_type}: {bad}")
                    a.dir.mkdir(parents=True, exist_ok=True)
                    plot(a.dir / f"FAILED_{sc['name']}_{fmi_version}_{fmi_type}.png", res, reference, cmp,
                         f"{sc['name']} FMI {fmi_version} {fmi_type}")
                    continue
                carried = archive_platforms(src)
                for platform in PLATFORMS[fmi_version]:
                    if platform not in carried:
                        # a bundle is a test of the archive on that platform: without its binary
                        # there is nothing to test
                        left_out.add((fmi_version, platform, str(src)))
                        continue
                    d = a.dir / fmi_version / fmi_type / platform / TOOL / VERSION / sc["name"]
                    if d.exists():
                        shutil.rmtree(d)
                    d.mkdir(parents=True)
                    scenario_fmu(src, d / f"{sc['name']}.fmu", sc)
                    if inputs is not None:
                        csv_write(d / f"{sc['name']}_in.csv", inputs)
                    csv_write(d / f"{sc['name']}_ref.csv", reference)
                    (d / f"{sc['name']}_ref.opt").write_text(
                        f"StartTime,0.0\nStopTime,{sc['stop']!r}\nStepSize,{sc['step']!r}\nRelTol,1e-08\n")
                    (d / "ReadMe.txt").write_text(readme(sc, fmi_version, fmi_type, platform, cmp, cmp_fmpy, strict))
                    (d / "scenario.json").write_text(json.dumps(
                        dict({k: sc[k] for k in ("name", "fmu", "kind", "start", "stop", "step", "outputs", "me", "about")},
                             strict=strict), indent=1))
    for version, platform, src in sorted(left_out):
        print(f"no bundles for FMI {version} {platform}: {src} carries no binaries/{platform}/ "
              "(build it with `cargo run --release -p fmu-build -- --all-platforms`)")
    n, problems = validate(a.dir)
    print(f"fmpy cross-check validation: {n} bundles, {len(problems)} problems")
    for p in problems:
        print("  " + p)
    if problems:
        return 1
    if failures:
        print("bundles not written, the FMU misses its reference:\n  " + "\n  ".join(failures), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
