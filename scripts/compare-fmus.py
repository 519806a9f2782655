#!/usr/bin/env python3
"""Compare two builds of the railvib FMUs bit for bit.

    python scripts/compare-fmus.py DIR_A DIR_B [--only SUBSTRING] [-j 1|2] [--keep DIR]

DIR_A and DIR_B are FMU directories as fmu-build writes them (target/fmu): RailVehicle.fmu,
RailBridge.fmu, fmi3/RailVehicle.fmu, fmi3/RailBridge.fmu. For each of the four FMUs:

1. modelDescription.xml of A and B, byte for byte (the other archive entries outside
   binaries/ are compared too, and reported as a note: they are not the FMU's behaviour).
2. Scenarios run with fmpy (its FMU2Slave/FMU2Model/FMU3Slave/FMU3Model classes, and its
   simulate_fmu for two of them) in a separate Python process per build, A and B side by
   side. Every recorded value of every step is compared as bits (float64 viewed as uint64):
   all Real/Float64 outputs and locals, Boolean and Integer outputs, in Co-Simulation the
   output derivatives (orders 1 and 2), in Model Exchange the continuous states, their
   derivatives and the event indicators, the serialized FMU state part-way (bytes) and the
   ride continued from it in a fresh instance with default parameters, the directional
   derivatives at the end, and the FMU's log messages.

   Co-Simulation (fixed communication step 1 ms, 1.5 s): RailVehicle on each track model
   (rigid, elastic, extended-rigid, extended-elastic, external) with harmonic eta[j] inputs
   (and their rates eta_rate[j]), with the internal irregularity generator, with rail_z[j]
   inputs on the external track (alone and with eta[j]); RailBridge with moving loads
   (force[j], x_load[j]), a 40-axle train and oscillating loads.
   Model Exchange: the same kinds of ride with a fixed-step classical Runge-Kutta (RK4,
   h = 0.1 ms, 0.5 s) driven here on fmpy's FMU classes, the inputs set at every evaluation
   of the right-hand side; and fmpy's own simulate_fmu (CVode, rtol 1e-8) on the rigid track.

The first differing value of each differing channel is reported with its step, time, name,
both values and the difference relative to the peak |value| of that variable over the run.
Prints `N scenarios, all bit-identical` and exits 0, or lists the differences and exits 1
(2 when the tool itself could not run).

Needs fmpy and numpy (tests/python/requirements.txt pins fmpy 0.3.32, the version this was
written against): e.g. `python3 -m venv venv && venv/bin/pip install fmpy==0.3.32 numpy`.
"""
from __future__ import annotations

import argparse
import math
import os
import pickle
import shutil
import subprocess
import sys
import tempfile
import zipfile

FMUS = [  # (label, path in the FMU directory, model identifier)
    ("FMI 2.0 RailVehicle", "RailVehicle.fmu", "RailVehicle"),
    ("FMI 2.0 RailBridge", "RailBridge.fmu", "RailBridge"),
    ("FMI 3.0 RailVehicle", "fmi3/RailVehicle.fmu", "RailVehicle"),
    ("FMI 3.0 RailBridge", "fmi3/RailBridge.fmu", "RailBridge"),
]

V = 200 / 3.6          # running speed, m/s
CS_STEP = 1e-3         # Co-Simulation communication step
CS_STOP = 1.5
ME_STEP = 1e-4         # Model Exchange RK4 step
ME_STOP = 0.5

# ---------------------------------------------------------------------------------------------
# Inputs as functions of time, by FMI 2.0 names (an FMI 3.0 array element is `name[j]`).


def harmonic_eta(t):
    """2 mm at 3.7 Hz under wheelset 1, delayed at 200 km/h for the others, and its rate."""
    out = {}
    w = 2 * math.pi * 3.7
    for j, d in enumerate((0.0, 2.5, 19.0, 21.5), start=1):
        s = t - d / V
        on = s > 0.0
        out[f"eta[{j}]"] = 2e-3 * math.sin(w * s) if on else 0.0
        out[f"eta_rate[{j}]"] = 2e-3 * w * math.cos(w * s) if on else 0.0
    return out


def rail_dip(t):
    """A rail sagging 1.5 mm under all wheels, smoothly, as a bridge would."""
    z = -1.5e-3 * (1.0 - math.exp(-((t / 0.2) ** 2)))
    return {f"rail_z[{j}]": z for j in range(1, 5)}


def rail_wave(t):
    """Harmonic eta[j] and a deck deflection travelling under the wheels (external track)."""
    out = harmonic_eta(t)
    for j, d in enumerate((0.0, 2.56, 19.0, 21.56), start=1):
        x = V * t - d
        out[f"rail_z[{j}]"] = -1e-3 * math.sin(math.pi * x / 25.0) if 0.0 < x < 25.0 else 0.0
    return out


AXLES = (0.0, 2.56, 19.0, 21.56)   # wheelset offsets behind the leading one, m


def moving_loads(t):
    """Four 80 kN axles entering the span at t = 0 at 200 km/h."""
    out = {}
    for j, d in enumerate(AXLES, start=1):
        out[f"force[{j}]"] = 80e3
        out[f"x_load[{j}]"] = V * t - d
    return out


def oscillating_loads(t):
    """Four axles whose loads oscillate around 100 kN (as a coupled vehicle's would), 1 m
    before the span at t = 0."""
    out = {}
    for j, d in enumerate(AXLES, start=1):
        out[f"force[{j}]"] = 100e3 + 8e3 * math.sin(2 * math.pi * 6.5 * t + j)
        out[f"x_load[{j}]"] = V * t - 1.0 - d
    return out


def forty_loads(t):
    """Ten coaches (26.4 m apart) of four 100 kN axles, for n_loads = 40: the first coaches
    cross the span, the others stand off it."""
    out = {}
    for c in range(10):
        for j, d in enumerate(AXLES):
            k = 4 * c + j + 1
            out[f"force[{k}]"] = 100e3
            out[f"x_load[{k}]"] = V * t - d - 26.4 * c
    return out


def no_inputs(t):
    return {}


INPUTS = {f.__name__: f for f in (harmonic_eta, rail_dip, rail_wave, moving_loads,
                                  oscillating_loads, forty_loads, no_inputs)}

# ---------------------------------------------------------------------------------------------
# Scenarios: (name, model, driver, start values, input function name). Drivers: cs (own
# stepping loop), me (own RK4 loop), fmpy-cs / fmpy-me (fmpy.simulate_fmu).

GEN = {"irregularity_source": 1}
SCENARIOS = [
    # Co-Simulation, 1 ms, the vehicle on every track model
    ("cs-rigid-harmonic", "RailVehicle", "cs", {"track_model": 1, "k_zc": 1.1e6}, "harmonic_eta"),
    ("cs-rigid-generator", "RailVehicle", "cs",
     dict(GEN, track_model=1, seed=11, spectrum="fra-4", speed=40.0, x_start=5.0,
          **{"generator.lines": 200, "generator.f_max": 60.0}), "no_inputs"),
    ("cs-elastic-harmonic", "RailVehicle", "cs", {"track_model": 2, "bending_modes": 2, "equipment": 1},
     "harmonic_eta"),
    ("cs-elastic-generator", "RailVehicle", "cs", dict(GEN, track_model=2, seed=7), "no_inputs"),
    ("cs-extended-rigid-harmonic", "RailVehicle", "cs", {"track_model": 3}, "harmonic_eta"),
    ("cs-extended-elastic-generator", "RailVehicle", "cs", dict(GEN, track_model=4, seed=3, equipment=2),
     "no_inputs"),
    ("cs-external-rail-dip", "RailVehicle", "cs", {"track_model": 5}, "rail_dip"),
    ("cs-external-rail-and-eta", "RailVehicle", "cs", {"track_model": 5, "x_start": -1.0}, "rail_wave"),
    # Co-Simulation, the bridge
    ("cs-bridge-moving-loads", "RailBridge", "cs", {"n_modes": 6, "L": 30.0}, "moving_loads"),
    ("cs-bridge-oscillating-loads", "RailBridge", "cs", {}, "oscillating_loads"),
    ("cs-bridge-forty-loads", "RailBridge", "cs", {"n_loads": 40}, "forty_loads"),
    # Model Exchange, RK4 at 0.1 ms
    ("me-rigid-harmonic", "RailVehicle", "me", {"track_model": 1}, "harmonic_eta"),
    ("me-elastic-generator", "RailVehicle", "me", dict(GEN, track_model=2, seed=7), "no_inputs"),
    ("me-extended-rigid-harmonic", "RailVehicle", "me", {"track_model": 3, "equipment": 2}, "harmonic_eta"),
    ("me-extended-elastic-generator", "RailVehicle", "me", dict(GEN, track_model=4, seed=3), "no_inputs"),
    ("me-external-rail-and-eta", "RailVehicle", "me", {"track_model": 5, "x_start": -1.0}, "rail_wave"),
    ("me-bridge-moving-loads", "RailBridge", "me", {"n_modes": 6, "L": 30.0}, "moving_loads"),
    # fmpy's own simulate_fmu, with its input table (interpolated) and its solvers
    ("fmpy-cs-rigid-harmonic", "RailVehicle", "fmpy-cs", {"track_model": 1}, "harmonic_eta"),
    ("fmpy-me-cvode-rigid-harmonic", "RailVehicle", "fmpy-me", {"track_model": 1}, "harmonic_eta"),
    ("fmpy-cs-bridge-moving-loads", "RailBridge", "fmpy-cs", {}, "moving_loads"),
]

# ---------------------------------------------------------------------------------------------
# The worker: runs every scenario on one FMU directory and pickles what it recorded.


class Edition:
    """One FMU (FMI 2.0 or 3.0) opened with fmpy: its variables by FMI 2.0 names."""

    def __init__(self, path, model):
        from fmpy import extract, read_model_description
        self.path = path
        self.model = model
        self.md = read_model_description(path)
        self.v3 = self.md.fmiVersion.startswith("3")
        self.unzip = extract(path)
        self.vars = {v.name: v for v in self.md.modelVariables}
        # element name -> (variable, index in its array or None)
        self.elem = {}
        self.size = {}
        for v in self.md.modelVariables:
            n = 1
            for d in v.dimensions:
                n *= int(d.start)
            self.size[v.name] = n
            if self.v3 and v.dimensions:
                for j in range(n):
                    self.elem[f"{v.name}[{j + 1}]"] = (v, j)
            else:
                self.elem[v.name] = (v, None)
        real = "Float64" if self.v3 else "Real"
        self.real_rec = [v for v in self.md.modelVariables
                         if v.type == real and v.causality in ("output", "local")]
        self.real_out = [v for v in self.real_rec if v.causality == "output"]
        self.disc_rec = [v for v in self.md.modelVariables
                         if v.causality == "output" and v.type != real]
        self.inputs = [v for v in self.md.modelVariables if v.causality == "input"]

    def names(self, variables):
        out = []
        for v in variables:
            n = self.size[v.name]
            out += [f"{v.name}[{j + 1}]" for j in range(n)] if (self.v3 and v.dimensions) else [v.name]
        return out

    def cleanup(self):
        shutil.rmtree(self.unzip, ignore_errors=True)

    # instances -------------------------------------------------------------------------
    def instance(self, kind, name, log):
        from fmpy.fmi2 import FMU2Model, FMU2Slave
        from fmpy.fmi3 import FMU3Model, FMU3Slave
        cls = {(False, "cs"): FMU2Slave, (False, "me"): FMU2Model,
               (True, "cs"): FMU3Slave, (True, "me"): FMU3Model}[(self.v3, kind)]
        f = cls(guid=self.md.guid, unzipDirectory=self.unzip, modelIdentifier=self.model,
                instanceName=name)
        if self.v3:
            def logger(env, status, category, message):
                log.append(f"{name} [{status}] {_s(category)}: {_s(message)}")
            f.instantiate(logMessage=logger)
        else:
            from ctypes import byref
            from fmpy import fmi2
            cb = fmi2.fmi2CallbackFunctions()
            def logger(env, inst, status, category, message):
                log.append(f"{name} [{status}] {_s(category)}: {_s(message)}")
            cb.logger = fmi2.fmi2CallbackLoggerTYPE(logger)
            cb.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(fmi2.calloc)
            cb.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(fmi2.free)
            try:
                from fmpy.logging import addLoggerProxy
                addLoggerProxy(byref(cb))
            except Exception:
                pass
            f._keep_callbacks = cb
            f.instantiate(callbacks=cb)
        return f

    def set_params(self, f, params):
        for name, value in params.items():
            v = self.vars[name]
            vr = [v.valueReference]
            if v.type in ("Real", "Float64"):
                (f.setFloat64 if self.v3 else f.setReal)(vr, [float(value)])
            elif v.type == "String":
                f.setString(vr, [value])
            elif v.type == "Enumeration" and self.v3:
                if isinstance(value, str):
                    value = next(int(i.value) for i in v.declaredType.items if i.name == value)
                f.setInt64(vr, [int(value)])
            elif v.type in ("Integer", "Enumeration"):
                f.setInteger(vr, [int(value)])
            elif v.type == "Int32":
                f.setInt32(vr, [int(value)])
            elif v.type == "Int64":
                f.setInt64(vr, [int(value)])
            else:
                raise ValueError(f"parameter {name}: type {v.type}")

    def initialize(self, f, params, stop=None):
        if self.v3:
            self.set_params(f, params)
            f.enterInitializationMode(startTime=0.0, stopTime=stop)
        else:
            self.set_params(f, params)
            f.setupExperiment(startTime=0.0, stopTime=stop)
            f.enterInitializationMode()
        f.exitInitializationMode()

    def set_inputs(self, f, values):
        if not values:
            return
        if self.v3:
            arrays = {}
            for k, x in values.items():
                v, j = self.elem[k]
                if j is None:
                    arrays[v.name] = (v, [x])
                else:
                    arrays.setdefault(v.name, (v, [0.0] * self.size[v.name]))[1][j] = x
            vrs, vals = [], []
            for v, a in arrays.values():
                vrs.append(v.valueReference)
                vals += a
            f.setFloat64(vrs, vals)
        else:
            f.setReal([self.vars[k].valueReference for k in values], list(values.values()))

    def get_reals(self, f, variables):
        vrs = [v.valueReference for v in variables]
        if self.v3:
            return f.getFloat64(vrs, sum(self.size[v.name] for v in variables))
        return f.getReal(vrs)

    def get_discrete(self, f):
        out = []
        for v in self.disc_rec:
            vr = [v.valueReference]
            n = self.size[v.name]
            if v.type == "Boolean":
                out += [int(bool(b)) for b in f.getBoolean(vr, n)] if self.v3 else list(f.getBoolean(vr))
            elif v.type in ("Integer", "Enumeration") and not self.v3:
                out += f.getInteger(vr)
            elif v.type in ("Int64", "Enumeration"):
                out += f.getInt64(vr, n)
            elif v.type == "Int32":
                out += f.getInt32(vr, n)
            else:
                out += [0]  # a type this tool does not read (none in these FMUs)
        return out


def _s(b):
    if b is None:
        return ""
    return b.decode("utf-8", "replace") if isinstance(b, bytes) else str(b)


def _record(store, key, fn):
    """store[key] = fn(), or the error it raised as a string (compared as such)."""
    try:
        store[key] = fn()
    except Exception as e:  # noqa: BLE001 - a failing call is a recorded behaviour
        store[key] = f"ERROR {type(e).__name__}: {e}"


def cs_run(ed, sc, np):
    name, _, _, params, inp = sc
    u = INPUTS[inp]
    n = int(round(CS_STOP / CS_STEP))
    state_at = n // 3
    log, rec = [], {}
    f = ed.instance("cs", "a", log)
    ed.initialize(f, params)
    real_vars = ed.real_rec
    try:
        ed.get_reals(f, real_vars)
    except Exception as e:  # locals not readable: outputs only
        rec["note: locals"] = f"ERROR {type(e).__name__}: {e}"
        real_vars = ed.real_out
    rec["names: reals"] = ed.names(real_vars)
    scalar_out = [v for v in ed.real_out if not v.dimensions] if ed.v3 else ed.real_out
    rec["names: output derivatives"] = ed.names(scalar_out)
    in_rates = [k for k in u(0.0) if k.startswith("eta[")] if not ed.v3 else []

    def ride(f, k0, k1, reals, discs, ders):
        for k in range(k0, k1):
            t = k * CS_STEP
            x = u(t)
            ed.set_inputs(f, x)
            if in_rates:  # FMI 2.0 input derivatives (canInterpolateInputs)
                f.setRealInputDerivatives([ed.vars[e].valueReference for e in in_rates], [1] * len(in_rates),
                                          [x[e.replace("eta[", "eta_rate[")] for e in in_rates])
            f.doStep(t, CS_STEP)
            reals.append(ed.get_reals(f, real_vars))
            discs.append(ed.get_discrete(f))
            vrs = [v.valueReference for v in scalar_out]
            d = []
            for order in (1, 2):
                d += (f.getOutputDerivatives if ed.v3 else f.getRealOutputDerivatives)(vrs, [order] * len(vrs))
            ders.append(d)
            if k + 1 == state_at and f is first:
                st = f.getFMUstate() if not ed.v3 else f.getFMUState()
                rec["serialized state"] = bytes(f.serializeFMUstate(st) if not ed.v3 else f.serializeFMUState(st))
                # a get/set round trip in place must not change the continuation
                (f.setFMUstate if not ed.v3 else f.setFMUState)(st)

    first = f
    reals = [ed.get_reals(f, real_vars)]
    discs = [ed.get_discrete(f)]
    ders = []
    ride(f, 0, n, reals, discs, ders)
    rec["reals"] = np.array(reals, dtype=np.float64)
    rec["discrete"] = np.array(discs, dtype=np.int64)
    rec["output derivatives"] = np.array(ders, dtype=np.float64)
    _record(rec, "directional derivatives", lambda: directional(ed, f, u, real_vars, np))
    _record(rec, "terminate", lambda: f.terminate() or "ok")
    f.freeInstance()

    # the state restored in a fresh instance with the default parameters, and ridden on
    def restored():
        g = ed.instance("cs", "b", log)
        ed.initialize(g, {})
        blob = rec["serialized state"]
        st = g.deSerializeFMUstate(blob) if not ed.v3 else g.deserializeFMUState(blob)
        (g.setFMUstate if not ed.v3 else g.setFMUState)(st)
        r, dd, de = [], [], []
        ride(g, state_at, n, r, dd, de)
        g.terminate()
        g.freeInstance()
        return np.hstack([np.array(r, dtype=np.float64), np.array(de, dtype=np.float64)])
    if isinstance(rec.get("serialized state"), bytes):
        _record(rec, "restored ride", restored)
        r = rec["restored ride"]
        if not isinstance(r, str):
            same = np.hstack([rec["reals"][state_at + 1:], rec["output derivatives"][state_at:]])
            rec["note: restored == original"] = bool(np.array_equal(r.view(np.uint64), same.view(np.uint64)))
    rec["log"] = log
    return rec


def directional(ed, f, u, _real_vars, np):
    """d(Real outputs)/d(each input of the scenario) at the end of the run."""
    # with respect to the scenario's inputs (not eta_rate[j]: the FMU provides none for it),
    # else the first input; a refused call leaves the instance in its error state, so this
    # is the last call on it before freeInstance
    knowns = [k for k in u(0.0) if not k.startswith("eta_rate")] or ed.names(ed.inputs)[:1]
    rows = []
    outs = ed.real_out
    for k in knowns:
        v, j = ed.elem[k]
        if ed.v3:
            seed = [0.0] * ed.size[v.name]
            seed[j if j is not None else 0] = 1.0
            rows.append(f.getDirectionalDerivative([o.valueReference for o in outs], [v.valueReference], seed,
                                                   sum(ed.size[o.name] for o in outs)))
        else:
            rows.append(f.getDirectionalDerivative([o.valueReference for o in outs], [v.valueReference], [1.0]))
    return np.array(rows, dtype=np.float64)


def me_run(ed, sc, np):
    from ctypes import c_double
    name, _, _, params, inp = sc
    u = INPUTS[inp]
    n = int(round(ME_STOP / ME_STEP))
    state_at = n // 3
    log, rec = [], {}
    f = ed.instance("me", "a", log)
    ed.initialize(f, params)
    if ed.v3:
        nx, nz = f.getNumberOfContinuousStates(), f.getNumberOfEventIndicators()
    else:
        nx, nz = ed.md.numberOfContinuousStates, ed.md.numberOfEventIndicators
    rec["sizes"] = np.array([nx, nz], dtype=np.int64)
    real_vars = ed.real_rec
    try:
        ed.get_reals(f, real_vars)
    except Exception as e:
        rec["note: locals"] = f"ERROR {type(e).__name__}: {e}"
        real_vars = ed.real_out
    rec["names: reals"] = ed.names(real_vars)
    events = []

    def event_iteration(t):
        if ed.v3:
            while True:
                need, term, *_ = f.updateDiscreteStates()
                if not need or term:
                    break
        else:
            while True:
                need, term, *_ = f.newDiscreteStates()
                if not need or term:
                    break
        f.enterContinuousTimeMode()

    event_iteration(0.0)
    X = (c_double * max(nx, 1))()
    DX = (c_double * max(nx, 1))()
    Z = (c_double * max(nz, 1))()
    deriv = f.getContinuousStateDerivatives if ed.v3 else f.getDerivatives

    def rhs(t, x):
        f.setTime(t)
        ed.set_inputs(f, u(t))
        X[:nx] = list(x)
        f.setContinuousStates(X, nx)
        deriv(DX, nx)
        return np.array(DX[:nx])

    f.setTime(0.0)
    ed.set_inputs(f, u(0.0))
    f.getContinuousStates(X, nx)
    x = np.array(X[:nx])
    states, ders, inds, reals, discs = [], [], [], [], []

    def sample():
        deriv(DX, nx)
        f.getEventIndicators(Z, nz)
        states.append(list(X[:nx]))
        ders.append(list(DX[:nx]))
        inds.append(list(Z[:nz]))
        reals.append(ed.get_reals(f, real_vars))
        discs.append(ed.get_discrete(f))

    sample()
    z_prev = list(Z[:nz])
    h = ME_STEP
    for k in range(n):
        t = k * h
        k1 = rhs(t, x)
        k2 = rhs(t + h / 2, x + h / 2 * k1)
        k3 = rhs(t + h / 2, x + h / 2 * k2)
        k4 = rhs(t + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t1 = (k + 1) * h
        f.setTime(t1)
        ed.set_inputs(f, u(t1))
        X[:nx] = list(x)
        f.setContinuousStates(X, nx)
        f.getEventIndicators(Z, nz)
        step_event, term = f.completedIntegratorStep()
        z = list(Z[:nz])
        crossed = any((a > 0) != (b > 0) for a, b in zip(z_prev, z))
        if step_event or crossed:
            events.append(t1)
            f.enterEventMode()
            event_iteration(t1)
            f.getContinuousStates(X, nx)
            x = np.array(X[:nx])
            f.getEventIndicators(Z, nz)
            z = list(Z[:nz])
        z_prev = z
        sample()
        if k + 1 == state_at:
            st = f.getFMUState() if ed.v3 else f.getFMUstate()
            rec["serialized state"] = bytes(f.serializeFMUState(st) if ed.v3 else f.serializeFMUstate(st))
    rec["states"] = np.array(states, dtype=np.float64)
    rec["state derivatives"] = np.array(ders, dtype=np.float64)
    rec["event indicators"] = np.array(inds, dtype=np.float64)
    rec["reals"] = np.array(reals, dtype=np.float64)
    rec["discrete"] = np.array(discs, dtype=np.int64)
    rec["event times"] = np.array(events, dtype=np.float64)

    def jacobian():
        """d(state derivatives)/d(each state) at the end of the run (FMI 2.0: the
        derivatives' and states' value references from ModelStructure)."""
        if ed.v3:
            return "not recorded for FMI 3.0"
        der_vrs = [d.variable.valueReference for d in ed.md.derivatives]
        st_vrs = [d.variable.derivative.valueReference for d in ed.md.derivatives]
        return np.array([f.getDirectionalDerivative(der_vrs, [s], [1.0]) for s in st_vrs], dtype=np.float64)
    _record(rec, "directional derivatives", lambda: directional(ed, f, u, ed.real_out, np))
    _record(rec, "jacobian", jacobian)
    _record(rec, "terminate", lambda: f.terminate() or "ok")
    f.freeInstance()
    rec["log"] = log
    return rec


def fmpy_run(ed, sc, np):
    """fmpy.simulate_fmu with the inputs as a table (1 ms samples, fmpy interpolates)."""
    from fmpy import simulate_fmu
    name, _, driver, params, inp = sc
    u = INPUTS[inp]
    t = np.round(np.arange(0, CS_STOP + CS_STEP / 2, CS_STEP), 12)
    keys = list(u(0.0))
    if ed.v3:
        groups = {}
        for k in keys:
            v, j = ed.elem[k]
            groups.setdefault(v.name, ed.size[v.name])
        dtype = [("time", np.float64)] + [(g, np.float64, (s,)) for g, s in groups.items()]
        table = np.zeros(len(t), dtype=dtype)
        for i, ti in enumerate(t):
            for k, x in u(float(ti)).items():
                v, j = ed.elem[k]
                table[v.name][i, j] = x
    else:
        dtype = [("time", np.float64)] + [(k, np.float64) for k in keys]
        table = np.zeros(len(t), dtype=dtype)
        for i, ti in enumerate(t):
            for k, x in u(float(ti)).items():
                table[k][i] = x
    table["time"] = t
    log = []
    kw = dict(fmi_type="CoSimulation")
    if driver == "fmpy-me":
        kw = dict(fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-8)
    start = dict(params)
    if ed.v3 and "spectrum" in start:
        start.pop("spectrum")
    res = simulate_fmu(ed.path, start_values=start, stop_time=CS_STOP, step_size=CS_STEP,
                       output_interval=CS_STEP, input=table if keys else None,
                       logger=lambda *a: log.append(" ".join(_s(x) for x in a[1:])), **kw)
    rec = {"names: reals": [], "log": log}
    cols = []
    for fld in res.dtype.names:
        a = np.asarray(res[fld])
        a = a.reshape(len(a), -1).astype(np.float64)
        cols.append(a)
        w = a.shape[1]
        rec["names: reals"] += [fld] if w == 1 else [f"{fld}[{j + 1}]" for j in range(w)]
    rec["reals"] = np.hstack(cols)
    return rec


def worker(fmu_dir, out, only):
    import numpy as np
    results = {}
    for label, rel, model in FMUS:
        path = os.path.join(fmu_dir, rel)
        if not os.path.exists(path):
            results[(label, "*")] = {"error": f"ERROR missing {path}"}
            continue
        try:
            ed = Edition(path, model)
        except Exception as e:
            results[(label, "*")] = {"error": f"ERROR {type(e).__name__}: {e}"}
            continue
        try:
            for sc in SCENARIOS:
                if sc[1] != model or (only and only not in sc[0]):
                    continue
                run = {"cs": cs_run, "me": me_run}.get(sc[2], fmpy_run)
                try:
                    results[(label, sc[0])] = run(ed, sc, np)
                except Exception as e:  # noqa: BLE001
                    results[(label, sc[0])] = {"error": f"ERROR {type(e).__name__}: {e}"}
                print(f"{os.path.basename(os.path.normpath(fmu_dir))}: {label} {sc[0]} done", flush=True)
        finally:
            ed.cleanup()
    with open(out, "wb") as fh:
        pickle.dump(results, fh, protocol=4)


# ---------------------------------------------------------------------------------------------
# Comparing


def compare_archives(dir_a, dir_b):
    """(differences, notes) of the archives: modelDescription.xml byte for byte; other
    entries outside binaries/ as notes."""
    diffs, notes = [], []
    for label, rel, _ in FMUS:
        pa, pb = os.path.join(dir_a, rel), os.path.join(dir_b, rel)
        if not (os.path.exists(pa) and os.path.exists(pb)):
            diffs.append(f"{label}: {rel} missing in " + " and ".join(
                d for d, p in (("A", pa), ("B", pb)) if not os.path.exists(p)))
            continue
        with zipfile.ZipFile(pa) as za, zipfile.ZipFile(pb) as zb:
            ma, mb = za.read("modelDescription.xml"), zb.read("modelDescription.xml")
            if ma != mb:
                i = next((k for k in range(min(len(ma), len(mb))) if ma[k] != mb[k]), min(len(ma), len(mb)))
                line = ma[:i].count(b"\n") + 1
                la = ma.splitlines()[line - 1] if line - 1 < len(ma.splitlines()) else b""
                lb = mb.splitlines()[line - 1] if line - 1 < len(mb.splitlines()) else b""
                diffs.append(f"{label}: modelDescription.xml differs ({len(ma)} vs {len(mb)} bytes), first at "
                             f"byte {i}, line {line}:\n      A: {la.decode(errors='replace').strip()[:200]}\n"
                             f"      B: {lb.decode(errors='replace').strip()[:200]}")
            else:
                print(f"{label}: modelDescription.xml identical ({len(ma)} bytes)")
            na = {i.filename for i in za.infolist() if not i.filename.startswith("binaries/")}
            nb = {i.filename for i in zb.infolist() if not i.filename.startswith("binaries/")}
            if na != nb:
                notes.append(f"{label}: archive entries outside binaries/ differ: only in A {sorted(na - nb)}, "
                             f"only in B {sorted(nb - na)}")
            for e in sorted(na & nb):
                if e != "modelDescription.xml" and not e.endswith("/") and za.read(e) != zb.read(e):
                    notes.append(f"{label}: archive entry {e} differs")
    return diffs, notes


def compare_value(key, a, b, names=None):
    """None when identical, else a description of the first difference."""
    import numpy as np
    if isinstance(a, str) or isinstance(b, str):
        if a == b:
            return None
        return f"{key}: A {_short(a)} / B {_short(b)}"
    if isinstance(a, bytes) or isinstance(b, bytes):
        if a == b:
            return None
        if not (isinstance(a, bytes) and isinstance(b, bytes)):
            return f"{key}: A {_short(a)} / B {_short(b)}"
        i = next((k for k in range(min(len(a), len(b))) if a[k] != b[k]), min(len(a), len(b)))
        return f"{key}: {len(a)} vs {len(b)} bytes, first difference at byte {i}"
    if isinstance(a, list) or isinstance(b, list):
        if a == b:
            return None
        if isinstance(a, list) and isinstance(b, list):
            i = next((k for k in range(min(len(a), len(b))) if a[k] != b[k]), min(len(a), len(b)))
            return (f"{key}: {len(a)} vs {len(b)} entries, first difference at #{i}: "
                    f"A {_short(a[i] if i < len(a) else None)} / B {_short(b[i] if i < len(b) else None)}")
        return f"{key}: A {_short(a)} / B {_short(b)}"
    if isinstance(a, bool) or isinstance(b, bool):
        return None if a == b else f"{key}: A {a} / B {b}"
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape or a.dtype != b.dtype:
        return f"{key}: shape/type {a.shape} {a.dtype} vs {b.shape} {b.dtype}"
    if a.dtype == np.float64:
        ua, ub = a.view(np.uint64), b.view(np.uint64)
    else:
        ua, ub = a, b
    if np.array_equal(ua, ub):
        return None
    bad = ua != ub
    idx = np.argwhere(bad)
    first = tuple(idx[0])
    desc = f"{key}: {int(bad.sum())} of {a.size} values differ"
    if a.ndim == 2:
        row, col = first
        name = names[col] if names is not None and col < len(names) else f"column {col}"
        where = f"first at row {row}, {name}"
    else:
        where = f"first at index {first}"
        col = None
    va, vb = a[first], b[first]
    if a.dtype == np.float64:
        with np.errstate(all="ignore"):
            peak = np.nanmax(np.abs(a[:, col])) if col is not None else np.nanmax(np.abs(a))
            d = abs(float(va) - float(vb))
            rel = d / peak if peak > 0 else d
            colrel = np.abs(a - b)
            if a.ndim == 2:
                peaks = np.nanmax(np.abs(a), axis=0)
                peaks[~(peaks > 0)] = 1.0
                colrel = colrel / peaks
            worst = float(np.nanmax(colrel)) if np.isfinite(colrel).any() else float("nan")
        desc += (f"; {where}: A {float(va)!r} / B {float(vb)!r}, difference {rel:.3e} of the variable's peak "
                 f"|value|; largest relative difference {worst:.3e}")
    else:
        desc += f"; {where}: A {va} / B {vb}"
    return desc


def _short(x, n=160):
    s = repr(x)
    return s if len(s) <= n else s[:n] + "…"


def row_time(scenario, key, row):
    """The time of a recorded row: Co-Simulation rows are communication points (row 0 the
    initial values where recorded), Model Exchange rows RK4 steps, fmpy's its output points."""
    n = int(round(CS_STOP / CS_STEP))
    if scenario.startswith("me-"):
        return f" (t = {row * ME_STEP:.4f} s)" if key not in ("jacobian", "directional derivatives") else ""
    if scenario.startswith("fmpy-"):
        return f" (t = {row * CS_STEP:.3f} s)"
    first = {"reals": 0, "discrete": 0, "output derivatives": 1, "restored ride": n // 3 + 1}.get(key)
    return "" if first is None else f" (t = {(row + first) * CS_STEP:.3f} s)"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("dir_a", nargs="?")
    ap.add_argument("dir_b", nargs="?")
    ap.add_argument("--only", help="run only the scenarios whose name contains this")
    ap.add_argument("-j", type=int, default=2, choices=(1, 2), help="builds run side by side (default 2)")
    ap.add_argument("--keep", help="keep the two workers' recordings (pickles) and logs in this directory")
    ap.add_argument("--list", action="store_true", help="list the scenarios and exit")
    ap.add_argument("--worker", nargs=2, metavar=("FMU_DIR", "OUT"), help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.worker:
        worker(a.worker[0], a.worker[1], a.only)
        return 0
    if a.list:
        for label, _, model in FMUS:
            for s in SCENARIOS:
                if s[1] == model:
                    print(f"{label}: {s[0]}")
        return 0
    if not (a.dir_a and a.dir_b):
        ap.error("DIR_A and DIR_B are required")
    for d in (a.dir_a, a.dir_b):
        if not os.path.isdir(d):
            print(f"compare-fmus: {d}: not a directory", file=sys.stderr)
            return 2

    diffs, notes = compare_archives(a.dir_a, a.dir_b)

    work = a.keep or tempfile.mkdtemp(prefix="compare-fmus-")
    os.makedirs(work, exist_ok=True)
    outs, procs = [], []
    for tag, d in (("A", a.dir_a), ("B", a.dir_b)):
        out = os.path.join(work, f"{tag}.pickle")
        logf = open(os.path.join(work, f"{tag}.log"), "w")
        cmd = [sys.executable, os.path.abspath(__file__), "--worker", d, out] + (["--only", a.only] if a.only else [])
        outs.append((tag, out, logf))
        p = subprocess.Popen(cmd, stdout=logf, stderr=subprocess.STDOUT)
        if a.j == 1:
            p.wait()
        procs.append(p)
    for p in procs:
        p.wait()
    results = {}
    for (tag, out, logf), p in zip(outs, procs):
        logf.close()
        if p.returncode != 0 or not os.path.exists(out):
            print(f"compare-fmus: the worker for {tag} failed (exit {p.returncode}); its output:", file=sys.stderr)
            with open(os.path.join(work, f"{tag}.log")) as fh:
                sys.stderr.write(fh.read()[-5000:])
            return 2
        with open(out, "rb") as fh:
            results[tag] = pickle.load(fh)
    if not a.keep:
        shutil.rmtree(work, ignore_errors=True)

    ra, rb = results["A"], results["B"]
    n_scen, n_values, failures = 0, 0, []
    for key in sorted(set(ra) | set(rb), key=lambda k: (k[0], k[1])):
        label, scen = key
        if key not in ra or key not in rb:
            failures.append(f"{label} {scen}: recorded only in {'A' if key in ra else 'B'}")
            continue
        xa, xb = ra[key], rb[key]
        n_scen += 1
        scen_diffs = []
        for ch in ("error",):
            if ch in xa or ch in xb:
                if xa.get(ch) == xb.get(ch):
                    scen_diffs.append(f"failed to run in both builds: {xa.get(ch)}")
                else:
                    scen_diffs.append(f"A: {xa.get(ch, 'ran')} / B: {xb.get(ch, 'ran')}")
        if not scen_diffs:
            names = xa.get("names: reals")
            for ch in sorted(set(xa) | set(xb)):
                if ch.startswith("note"):
                    continue
                if ch not in xa or ch not in xb:
                    scen_diffs.append(f"{ch}: recorded only in {'A' if ch in xa else 'B'}")
                    continue
                nm = names if ch in ("reals", "restored ride") else (
                    xa.get("names: output derivatives") if ch == "output derivatives" else None)
                if ch == "output derivatives" and nm is not None:
                    nm = [f"d/dt {x}" for x in nm] + [f"d2/dt2 {x}" for x in nm]
                d = compare_value(ch, xa[ch], xb[ch], nm)
                if d is not None:
                    if " row " in d:
                        try:
                            row = int(d.split(" row ")[1].split(",")[0])
                            d = d.replace(f"row {row},", f"row {row}{row_time(scen, ch, row)},", 1)
                        except ValueError:
                            pass
                    scen_diffs.append(d)
                v = xa[ch]
                if isinstance(v, str) and v.startswith("ERROR") and v == xb[ch]:
                    notes.append(f"{label} {scen}: {ch}: the same error in both builds: {v}")
                if hasattr(v, "size") and not isinstance(v, (str, bytes)):
                    n_values += int(v.size)
                elif isinstance(v, bytes):
                    n_values += len(v) // 8
            for tag, x in (("A", xa), ("B", xb)):
                if x.get("note: restored == original") is False:
                    notes.append(f"{label} {scen}: in {tag}, the ride restored from the serialized state "
                                 "differs from the original ride")
                if isinstance(x.get("note: locals"), str):
                    notes.append(f"{label} {scen}: in {tag}, the locals could not be read: {x['note: locals']}")
        if scen_diffs:
            failures.append(f"{label} {scen}:\n    " + "\n    ".join(scen_diffs))
    for n_ in notes:
        print(f"note: {n_}")
    for d in diffs:
        print(f"DIFFERENT {d}")
    for f_ in failures:
        print(f"DIFFERENT {f_}")
    if diffs or failures or n_scen == 0:
        bad = len(failures)
        print(f"{n_scen} scenarios, {bad} differ or failed; "
              f"{len(diffs)} of {len(FMUS)} modelDescription.xml differ")
        return 1
    print(f"{len(FMUS)} modelDescription.xml byte-identical; {n_values} values compared")
    print(f"{n_scen} scenarios, all bit-identical")
    return 0


if __name__ == "__main__":
    sys.exit(main())
