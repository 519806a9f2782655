#!/usr/bin/env python3
"""Python baselines for railvib's benchmarks, and the combined table.

    baseline.py run --matrices M.json --fmu RailVehicle.fmu --out py.json
    baseline.py report --criterion target/criterion --python py.json

`run` times, in one process, the same systems the Rust benchmarks time (the matrices come from
`cargo run --release --example export_matrices`, i.e. the 15-DOF elastic-track model with the
FMU's default parameters):

* the discrete system x <- Phi x + Gamma0 u + Gamma1 du stepped by scipy.signal.dlsim and by a
  plain numpy loop (h = 1 ms and 0.1 ms, held input);
* the FRF sweep (carbody acceleration at the centre and above both bogies, nf log-spaced
  frequencies 0.1-100 Hz x nv speeds 10-100 m/s) by vectorised numpy solves of the stacked
  dynamic stiffnesses K - w^2 M + i w C, two ways: (a) every speed a right-hand side, (b) the
  algorithm of Frf::carbody_sweep (four unit-input right-hand sides, then combined per speed);
* our FMU's fmi2DoStep through fmpy's FMU2Slave (track_model = 2), for reference.

Each figure is the best of several repeats (least disturbed by other load on the machine).
`report` merges the Rust figures of criterion (benches/dostep.rs, benches/frf.rs) with these
into one table. benches/run.sh runs everything.
"""

import argparse
import glob
import json
import os
import platform
import sys
import time

import numpy as np


def best_time(fn, repeat):
    """Best wall time of `repeat` calls of fn (seconds)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


U = np.array([1e-3, -2e-3, 1.5e-3, 0.5e-3])  # the inputs of benches/dostep.rs
DU = np.zeros(4)


def freqs(nf):
    return 0.1 * 1000.0 ** (np.arange(nf) / max(nf - 1, 1))


def speeds(nv):
    return 10.0 + 90.0 * np.arange(nv) / max(nv - 1, 1)


def bench_steps(doc, nsteps, repeat):
    import scipy.signal

    out = []
    for d in doc["discrete"]:
        h = d["h"]
        phi, g0, g1 = (np.array(d[k]) for k in ("phi", "gamma0", "gamma1"))
        n2 = phi.shape[0]
        b = np.hstack([g0, g1])
        # dlsim computes y = C x + D u as well: one zero output row keeps that negligible.
        system = (phi, b, np.zeros((1, n2)), np.zeros((1, 8)), h)
        uu = np.tile(np.concatenate([U, DU]), (nsteps, 1))
        x0 = np.full(n2, 1e-4)
        t = best_time(lambda: scipy.signal.dlsim(system, uu, x0=x0), repeat)
        out.append({"name": f"dlsim/{h:g}", "h": h, "seconds_per_step": t / nsteps})

        def loop():
            x = x0.copy()
            for _ in range(nsteps):
                x = phi @ x + g0 @ U + g1 @ DU
            return x

        t = best_time(loop, repeat)
        out.append({"name": f"numpy_loop/{h:g}", "h": h, "seconds_per_step": t / nsteps})
    return out


def bench_frf(doc, nf, nv, repeat, block=500):
    m, c, k, ku, cu = (np.array(doc[x]) for x in ("m", "c", "k", "ku", "cu"))
    rows = np.array(doc["carbody_rows"])  # 3 x n
    s = np.array(doc["positions"])  # 4
    f = freqs(nf)
    v = speeds(nv)

    def stacked(w):
        return (k[None] - (w * w)[:, None, None] * m[None]) + 1j * w[:, None, None] * c[None]

    def phases(w):  # (block, 4, nv): u_j = exp(i w s_j / V)
        return np.exp(1j * w[:, None, None] * s[None, :, None] / v[None, None, :])

    def rhs_unit(w):  # (block, n, 4): K_u + i w C_u
        return ku[None] + 1j * w[:, None, None] * cu[None]

    def every_speed_a_rhs():
        out = np.empty((nf, 3, nv), complex)
        for a in range(0, nf, block):
            w = 2 * np.pi * f[a : a + block]
            b = rhs_unit(w) @ phases(w)  # (block, n, nv)
            q = np.linalg.solve(stacked(w), b)
            out[a : a + block] = -(w * w)[:, None, None] * (rows[None] @ q)
        return out

    def unit_inputs_then_combine():
        out = np.empty((nf, 3, nv), complex)
        for a in range(0, nf, block):
            w = 2 * np.pi * f[a : a + block]
            hmat = np.linalg.solve(stacked(w), rhs_unit(w))  # (block, n, 4)
            g = -(w * w)[:, None, None] * (rows[None] @ hmat)  # (block, 3, 4)
            out[a : a + block] = g @ phases(w)
        return out

    ra, rb = every_speed_a_rhs(), unit_inputs_then_combine()
    agree = float(np.max(np.abs(ra - rb)) / np.max(np.abs(ra)))
    res = []
    for name, fn in (("frf_numpy_rhs", every_speed_a_rhs), ("frf_numpy_unit", unit_inputs_then_combine)):
        t = best_time(fn, repeat)
        res.append({"name": f"{name}/{nf}x{nv}", "seconds": t, "points": nf * nv, "agree": agree})
    return res


def bench_fmpy(fmu_path, nsteps, repeat):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(fmu_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipdir = extract(fmu_path)
    out = []
    for h in (1e-3, 1e-4):
        slave = FMU2Slave(
            guid=md.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="fmpy-bench",
        )
        slave.instantiate()
        slave.setInteger([vr["track_model"]], [2])
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        slave.setReal([vr[f"eta[{j + 1}]"] for j in range(4)], list(U))
        state = {"t": 0.0}

        def run():
            t = state["t"]
            for _ in range(nsteps):
                slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                t += h
            state["t"] = t

        t = best_time(run, repeat)
        slave.terminate()
        slave.freeInstance()
        out.append({"name": f"fmpy_dostep/{h:g}", "h": h, "seconds_per_step": t / nsteps})
    return out


def machine():
    model = ""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    info = {"nproc": os.cpu_count(), "cpu": model, "python": platform.python_version(), "numpy": np.__version__}
    try:
        import scipy

        info["scipy"] = scipy.__version__
    except ImportError:
        pass
    try:
        from threadpoolctl import threadpool_info

        info["blas"] = [
            {k: p.get(k) for k in ("internal_api", "version", "architecture", "num_threads")}
            for p in threadpool_info()
        ]
    except ImportError:
        pass
    return info


def cmd_run(a):
    with open(a.matrices) as fh:
        doc = json.load(fh)
    res = {"machine": machine(), "dof": doc["dof"], "track": doc["track"], "results": []}
    res["results"] += bench_steps(doc, a.steps, a.repeat)
    res["results"] += bench_frf(doc, a.nf, a.nv, a.repeat)
    if a.fmu:
        res["results"] += bench_fmpy(a.fmu, a.fmpy_steps, a.repeat)
    with open(a.out, "w") as fh:
        json.dump(res, fh, indent=1)
    for r in res["results"]:
        if "seconds_per_step" in r:
            print(f"{r['name']:28s} {r['seconds_per_step'] * 1e9:12.1f} ns/step")
        else:
            print(f"{r['name']:28s} {r['seconds'] * 1e3:12.2f} ms  (a vs b: {r['agree']:.1e})")


# ---------------------------------------------------------------- report


def criterion(cdir, group, ident):
    """(median, best) seconds of one criterion benchmark's last run, or None."""
    base = os.path.join(cdir, group, *ident.split("/"), "new")
    try:
        with open(os.path.join(base, "estimates.json")) as fh:
            median = json.load(fh)["median"]["point_estimate"] * 1e-9
        with open(os.path.join(base, "sample.json")) as fh:
            s = json.load(fh)
        best = min(t / i for t, i in zip(s["times"], s["iters"])) * 1e-9
        return median, best
    except (OSError, KeyError, ValueError):
        return None


def ns(x):
    return f"{x * 1e9:,.0f} ns" if x < 1e-5 else (f"{x * 1e6:,.1f} µs" if x < 1e-2 else f"{x * 1e3:,.1f} ms")


def cmd_report(a):
    with open(a.python) as fh:
        py = json.load(fh)
    pyr = {r["name"]: r for r in py["results"]}
    cdir = a.criterion
    m = py["machine"]
    print(f"machine: {m.get('nproc')} × {m.get('cpu')}; Python {m.get('python')}, numpy {m.get('numpy')}, scipy {m.get('scipy')}")
    print("Times: median (best) of criterion's samples for Rust; best of repeats for Python.\n")

    print("fmi2DoStep through the C ABI vs the bare state update (Φx + Γ₀u + Γ₁u̇, nalgebra gemv)")
    print(f"| model | h | fmi2DoStep | steps/s | real-time factor | bare update | DoStep / bare | Discrete::step | set+step+get |")
    print("|---|---|---|---|---|---|---|---|---|")
    models = sorted({os.path.basename(p) for p in glob.glob(os.path.join(cdir, "dostep", "*"))} - {"report"},
                    key=lambda s: int(s.split("-")[-1].rstrip("dof")))
    for model in models:
        for h, hn in ((1e-3, "1ms"), (1e-4, "0.1ms")):
            d = criterion(cdir, "dostep", f"{model}/{hn}")
            b = criterion(cdir, "bare_gemv", f"{model}/{hn}")
            kk = criterion(cdir, "discrete_step", f"{model}/{hn}")
            cc = criterion(cdir, "cosim_cycle", f"{model}/{hn}")
            if not d:
                continue
            cell = lambda x: f"{ns(x[0])} ({ns(x[1])})" if x else "–"
            ratio = f"{d[0] / b[0]:.2f} ({d[1] / b[1]:.2f})" if b else "–"
            print(f"| {model} | {hn} | {cell(d)} | {1 / d[1]:,.0f} | {h / d[1]:,.0f} | {cell(b)} | {ratio} | {cell(kk)} | {cell(cc)} |")

    print("\nModel Exchange: fmi2GetDerivatives, an integrator's evaluation (fmi2SetTime + fmi2SetContinuousStates + fmi2GetDerivatives) vs the bare A·x + B·u (nalgebra)")
    print("| model | fmi2GetDerivatives | evaluation | bare A·x + B·u | GetDerivatives / bare |")
    print("|---|---|---|---|---|")
    for model in models:
        gd = criterion(cdir, "me_derivatives", f"fmi2GetDerivatives/{model}")
        ev = criterion(cdir, "me_derivatives", f"evaluation/{model}")
        bb = criterion(cdir, "me_derivatives", f"bare_ax_bu/{model}")
        if not gd:
            continue
        cell = lambda x: f"{ns(x[0])} ({ns(x[1])})" if x else "–"
        ratio = f"{gd[0] / bb[0]:.2f} ({gd[1] / bb[1]:.2f})" if bb else "–"
        print(f"| {model} | {cell(gd)} | {cell(ev)} | {cell(bb)} | {ratio} |")

    print(f"\n{py['track']} track, {py['dof']} DOF: one step, Rust vs Python (best times)")
    print("| h | fmi2DoStep (Rust, C ABI) | scipy dlsim | × | numpy loop | × | fmpy FMU2Slave.doStep (our FMU) | × | set + step + get (Rust, C ABI) | dlsim × cycle |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    dof_model = next((mm for mm in models if mm.endswith(f"-{py['dof']}dof") and mm.startswith(py["track"])), None)
    for h, hn in ((1e-3, "1ms"), (1e-4, "0.1ms")):
        d = criterion(cdir, "dostep", f"{dof_model}/{hn}") if dof_model else None
        if not d:
            continue
        dl = pyr.get(f"dlsim/{h:g}", {}).get("seconds_per_step")
        nl = pyr.get(f"numpy_loop/{h:g}", {}).get("seconds_per_step")
        fm = pyr.get(f"fmpy_dostep/{h:g}", {}).get("seconds_per_step")
        x = lambda p: f"{p / d[1]:.1f}×" if p else "–"
        t = lambda p: ns(p) if p else "–"
        # The whole co-simulation cycle (4 inputs set, the step, all 55 outputs read) against
        # dlsim stepping the same Φ, Γ (issue 16's goal: ≥ 30×).
        cc = criterion(cdir, "cosim_cycle", f"{dof_model}/{hn}")
        cyc = ns(cc[1]) if cc else "–"
        xc = f"{dl / cc[1]:.1f}×" if (cc and dl) else "–"
        print(f"| {hn} | {ns(d[1])} | {t(dl)} | {x(dl)} | {t(nl)} | {x(nl)} | {t(fm)} | {x(fm)} | {cyc} | {xc} |")

    print("\nFRF sweep (carbody accelerations at 3 points), frequencies × speeds")
    print("| grid | Rust carbody_sweep (2 threads) | Rust, 1 thread | Rust pointwise (baseline) | numpy (a) every speed a RHS | × vs (a) | numpy (b) same algorithm | × vs (b) |")
    print("|---|---|---|---|---|---|---|---|")
    for grid in sorted({os.path.basename(p) for p in glob.glob(os.path.join(cdir, "frf_sweep", "sweep", "*"))} - {"report"}):
        nf, nv = (int(x) for x in grid.split("x"))
        sw = criterion(cdir, "frf_sweep", f"sweep/{grid}")
        se = criterion(cdir, "frf_sweep", f"sweep_serial/{grid}")
        pw = criterion(cdir, "frf_sweep", f"pointwise/{grid}")
        na = pyr.get(f"frf_numpy_rhs/{grid}", {}).get("seconds")
        nb = pyr.get(f"frf_numpy_unit/{grid}", {}).get("seconds")
        cell = lambda x: f"{ns(x[0])} ({ns(x[1])})" if x else "–"
        best = min(v[1] for v in (sw, se) if v) if (sw or se) else None
        x = lambda p: f"{p / best:.1f}×" if (p and best) else "–"
        print(f"| {nf} × {nv} | {cell(sw)} | {cell(se)} | {cell(pw)} | {ns(na) if na else '–'} | {x(na)} | {ns(nb) if nb else '–'} | {x(nb)} |")

    print("\nFRF cost growth: Frf::carbody, one speed (time per frequency, best)")
    dofm = sorted({os.path.basename(p) for p in glob.glob(os.path.join(cdir, "frf_dof", "*"))} - {"report"},
                  key=lambda s: int(s.split("-")[-1].rstrip("dof")))
    nfs = [100, 1000, 10000]
    print("| model | " + " | ".join(f"{n} freqs" for n in nfs) + " |")
    print("|---|" + "---|" * len(nfs))
    for model in dofm:
        cells = []
        for n in nfs:
            r = criterion(cdir, "frf_dof", f"{model}/{n}")
            cells.append(f"{ns(r[1] / n)} ({ns(r[1])} total)" if r else "–")
        print(f"| {model} | " + " | ".join(cells) + " |")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="time the Python baselines")
    r.add_argument("--matrices", required=True, help="JSON from `cargo run --release --example export_matrices`")
    r.add_argument("--fmu", help="RailVehicle.fmu for the fmpy reference (optional)")
    r.add_argument("--out", required=True)
    r.add_argument("--steps", type=int, default=20000, help="steps per dlsim / numpy run")
    r.add_argument("--fmpy-steps", type=int, default=20000)
    r.add_argument("--nf", type=int, default=10000)
    r.add_argument("--nv", type=int, default=100)
    r.add_argument("--repeat", type=int, default=3)
    r.set_defaults(func=cmd_run)
    q = sub.add_parser("report", help="one table of the Rust (criterion) and Python figures")
    q.add_argument("--criterion", required=True, help="criterion's output folder (CARGO_TARGET_DIR/criterion)")
    q.add_argument("--python", required=True, help="the JSON written by `run`")
    q.set_defaults(func=cmd_report)
    a = p.parse_args()
    a.func(a)


if __name__ == "__main__":
    sys.exit(main())
