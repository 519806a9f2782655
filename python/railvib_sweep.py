"""Sweeps of RailVehicle.fmu time-domain runs on Dask workers (`dask.distributed`).

    python python/railvib_sweep.py TABLE.csv|TABLE.toml -o results.csv [--scheduler tcp://HOST:8786]
                                   [--workers 2] [--serial]

A scenario table has one row per run. Columns (CSV header, or keys of each `[[run]]` in TOML):

    id          a name for the run (default: its row number)
    fmu         path of the FMU (default target/fmu/RailVehicle.fmu)
    speed_kmh   running speed, km/h
    spectrum    track spectrum of the internal generator (the names of `railvib ride --spectrum`)
    seed        the generator's seed
    stop_time   s;  step: communication step, s (default 1e-3);  settle: s left out (default 2)
    track_model 1 … 4 (default 1)
    param.NAME  any other start value, e.g. param.c_zc (the FMU's parameter names)

Each worker runs its row with fmpy (`irregularity_source = 1`) and reduces the series to, per
carbody point (centre, bogie1, bogie2): RMS, peak |a|, Sperling Wz = 4.42·a_B,rms^0.3 (B(f) of
`src/ride/weighting.rs`) and N_MV,z = 6·a_Wb,rms (EN 12299 Wb; a_ZP95 taken as the RMS, as
`railvib ride` does), the weightings applied to the record's Welch PSD as in
`railvib simulate --summary`. Only that row of numbers
travels back. A run that fails becomes a row with its `error`; the sweep goes on.

A row with `kind = passage` is a vehicle–bridge passage instead: the worker runs
`railvib cosim --json` (the project's co-simulation master coupling RailVehicle.fmu with
RailBridge.fmu; a train of `coaches` coaches by the monolithic model) and keeps its figures:

    speed_kmh, coaches (default 1), coach_length (m, default 26.4), step (s, default the
    command's 0.1 ms), bridge.NAME (a `--bridge-param NAME=VALUE`, e.g. bridge.L = 25),
    railvib (the program, default target/release/railvib; every worker must see it)

giving per row the value of every figure of the passage summary (peak_midspan_deflection,
peak_deck_acceleration_en, peak_deck_acceleration, max_end_rotation, the carbody peaks and
RMS, min/max wheel load; SI units) and the largest step-doubling error estimate of the
co-simulation (`est_rel_error_max`; empty for trains). A bridge check over speeds in steps of
10 km/h is a table of such rows (python/examples/bridge_sweep.csv).

Without --scheduler a LocalCluster of --workers processes (one thread each) is started; with it,
the sweep runs on that cluster (`dask scheduler` + `dask worker tcp://HOST:8786` on each
machine; every worker needs fmpy, numpy and this file's directory on its PYTHONPATH, and the
FMU at the same path, or give `fmu` as a path every worker sees).
"""
from __future__ import annotations

import argparse
import csv
import math
import os
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_FMU = str(ROOT / "target" / "fmu" / "RailVehicle.fmu")
POINTS = ("centre", "bogie1", "bogie2")
METRICS = ("rms", "peak", "wz", "nmv_z")
RESULT_COLUMNS = [f"{m}_{p}" for p in POINTS for m in METRICS] + ["error", "seconds"]
DEFAULT_RAILVIB = str(ROOT / "target" / "release" / ("railvib.exe" if os.name == "nt" else "railvib"))
#: The figures of `railvib cosim --json` a passage row keeps (its "figures" object).
PASSAGE_FIGURES = ("peak_midspan_deflection", "peak_deck_acceleration_en", "peak_deck_acceleration",
                   "max_end_rotation", "acc_centre_peak", "acc_centre_rms", "acc_bogie1_peak",
                   "acc_bogie1_rms", "acc_bogie2_peak", "acc_bogie2_rms", "min_wheel_load",
                   "max_wheel_load")
PASSAGE_COLUMNS = list(PASSAGE_FIGURES) + ["est_rel_error_max", "error", "seconds"]


# --- weightings (the formulas of src/ride/weighting.rs) ---------------------------------------

def sperling_b(f):
    """Sperling's vertical weighting B(f) as a complex transfer function (f in Hz)."""
    p = 1j * np.asarray(f, dtype=float)
    num = p * math.sqrt(1.911) + p * p * 0.25
    den = 1.0 + p * 1.563 + p * p * 0.277 + p ** 3 * 0.0368
    return 0.588 * num / den


def wb(f):
    """EN 12299 / ISO 2631-4 Wb (ISO 8041 parameters) as a complex transfer function."""
    s = 2j * np.pi * np.asarray(f, dtype=float)
    w = lambda x: 2 * np.pi * x  # noqa: E731
    q1 = q2 = 1 / math.sqrt(2)
    w1, w2, w3, w4, w5, w6 = w(0.4), w(100.0), w(16.0), w(16.0), w(2.5), w(4.0)
    h = 1.024 * s * s / (s * s + s * w1 / q1 + w1 * w1)
    h = h * w2 * w2 / (s * s + s * w2 / q2 + w2 * w2)
    h = h * (1 + s / w3) / (1 + s / (0.55 * w4) + s * s / (w4 * w4))
    h = h * (1 + s / (0.9 * w5) + s * s / (w5 * w5)) / (1 + s / (0.95 * w6) + s * s / (w6 * w6)) * (w5 * w5 / (w6 * w6))
    return h


def welch_psd(y, dt):
    """One-sided acceleration PSD of the record, (m/s²)²/Hz, the way `railvib simulate --summary`
    takes it: Welch, periodic Hann window, segments of (N/8) rounded up to a power of two
    (16 … 16384) samples, half overlap, each segment's mean removed."""
    from scipy.signal import welch
    n = len(y)
    nperseg = min(max(1 << max((n // 8) - 1, 0).bit_length(), 16), 1 << 14)
    return welch(np.asarray(y, dtype=float), fs=1.0 / dt, window="hann", nperseg=nperseg,
                 noverlap=nperseg // 2, detrend="constant", scaling="density")


def weighted_rms(f, psd, weighting):
    """√(∫|H_w(f)|²·G(f) df), trapezoid rule over the PSD's frequencies."""
    return float(np.sqrt(np.trapezoid(np.abs(weighting(f)) ** 2 * psd, f)))


def reduce_series(t, series, settle):
    """{metric_point: value} of the records after `settle` seconds."""
    keep = t >= t[0] + settle - 1e-12
    dt = float(t[1] - t[0])
    out = {}
    for p in POINTS:
        y = np.asarray(series[f"acc_{p}"], dtype=float)[keep]
        f, g = welch_psd(y, dt)
        out[f"rms_{p}"] = float(np.sqrt(np.mean(y * y)))
        out[f"peak_{p}"] = float(np.max(np.abs(y)))
        out[f"wz_{p}"] = 4.42 * weighted_rms(f, g, sperling_b) ** 0.3
        out[f"nmv_z_{p}"] = 6.0 * weighted_rms(f, g, wb)
    return out


# --- one run ------------------------------------------------------------------------------------

def _num(v):
    if isinstance(v, (int, float)):
        return v
    v = str(v).strip()
    try:
        return int(v)
    except ValueError:
        try:
            return float(v)
        except ValueError:
            return v


def start_values(row):
    sv = {"irregularity_source": 1, "speed": float(row["speed_kmh"]) / 3.6,
          "track_model": int(_num(row.get("track_model", 1) or 1))}
    if row.get("spectrum"):
        sv["spectrum"] = str(row["spectrum"])
    if row.get("seed") not in (None, ""):
        sv["seed"] = int(_num(row["seed"]))
    for k, v in row.items():
        if k.startswith("param.") and v not in (None, ""):
            sv[k[len("param."):]] = _num(v)
    return sv


_EXTRACTED = {}


def _unzipped(fmu):
    """The FMU extracted once per process (and again if the file changes): fmpy's simulate_fmu
    would otherwise unzip the archive for every run."""
    from fmpy import extract
    st = os.stat(fmu)
    key = (os.path.abspath(fmu), st.st_mtime_ns, st.st_size)
    if key not in _EXTRACTED:
        _EXTRACTED[key] = extract(fmu)
    return _EXTRACTED[key]


def passage_command(row):
    """The `railvib cosim` command line of a passage row."""
    # --option=value: a negative number is then a value (the command refuses it by name).
    cmd = [str(row.get("railvib") or DEFAULT_RAILVIB), "cosim", "--json",
           f"--speed-kmh={float(row['speed_kmh'])!r}"]
    if row.get("coaches") not in (None, ""):
        cmd.append(f"--coaches={int(_num(row['coaches']))}")
    if row.get("coach_length") not in (None, ""):
        cmd.append(f"--coach-length={float(row['coach_length'])!r}")
    if row.get("step") not in (None, ""):
        cmd.append(f"--step={float(row['step'])!r}")
    for k, v in row.items():
        if k.startswith("bridge.") and v not in (None, ""):
            cmd += ["--bridge-param", f"{k[len('bridge.'):]}={_num(v)}"]
    return cmd


def run_passage(row):
    """Runs one passage row with `railvib cosim` and returns the row with its figures."""
    import json
    import subprocess
    out = dict(row)
    for c in PASSAGE_COLUMNS:
        out[c] = ""
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(passage_command(row), capture_output=True, text=True)
        if proc.returncode != 0:
            lines = proc.stderr.strip().splitlines() or ["railvib cosim failed"]
            raise RuntimeError(next((ln for ln in lines if "error" in ln), lines[-1]))
        figures = json.loads(proc.stdout)["figures"]
        est = []
        for name in PASSAGE_FIGURES:
            fig = figures[name]
            out[name] = float(fig["value"])
            if fig.get("estimated_rel_error") is not None:
                est.append(abs(float(fig["estimated_rel_error"])))
        out["est_rel_error_max"] = max(est) if est else ""
    except Exception as e:  # a failed run is a row, not a lost sweep
        out["error"] = f"{type(e).__name__}: {e}".replace("\n", " ")
    out["seconds"] = time.perf_counter() - t0
    return out


def run_one(row):
    """Runs one scenario row (a ride with fmpy, or a passage with `railvib cosim`) and returns
    the row with its results (or its error)."""
    if str(row.get("kind") or "ride") == "passage":
        return run_passage(row)
    from fmpy import simulate_fmu
    out = dict(row)
    for c in RESULT_COLUMNS:
        out[c] = ""
    t0 = time.perf_counter()
    messages = []

    def logger(env, instance, status, category, message):
        # the FMU's own messages at fmi2Error and above go into the row's error
        if status >= 3:
            messages.append(message.decode(errors="replace") if isinstance(message, bytes) else str(message))

    try:
        step = float(row.get("step") or 1e-3)
        fmu = _unzipped(str(row.get("fmu") or DEFAULT_FMU))
        from fmpy import read_model_description
        fmi2 = read_model_description(fmu).fmiVersion == "2.0"
        res = simulate_fmu(fmu, start_values=start_values(row),
                           stop_time=float(row["stop_time"]), step_size=step, output_interval=step,
                           output=[f"acc_{p}" for p in POINTS], logger=logger if fmi2 else None)
        out.update(reduce_series(res["time"], res, float(row.get("settle") or 2.0)))
    except Exception as e:  # a failed run is a row, not a lost sweep
        out["error"] = " | ".join([f"{type(e).__name__}: {e}"] + messages).replace("\n", " ")
    out["seconds"] = time.perf_counter() - t0
    return out


# --- the sweep ----------------------------------------------------------------------------------

def read_table(path):
    """Rows (dicts of strings/numbers) of a CSV or TOML (`[[run]]`) scenario table."""
    path = pathlib.Path(path)
    if path.suffix == ".toml":
        import tomllib
        rows = tomllib.loads(path.read_text()).get("run", [])
        rows = [{k: v for k, v in r.items()} for r in rows]
    else:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(r for r in f if not r.startswith("#")))
    for i, r in enumerate(rows):
        r.setdefault("id", str(i))
        if r["id"] in ("", None):
            r["id"] = str(i)
    return rows


def run_serial(rows, progress=False):
    out = []
    for i, r in enumerate(rows):
        out.append(run_one(r))
        if progress:
            _bar(i + 1, len(rows))
    return out


def _bar(done, total, width=40):
    n = int(width * done / max(total, 1))
    sys.stderr.write(f"\r[{'#' * n}{'.' * (width - n)}] {done}/{total} runs")
    if done == total:
        sys.stderr.write("\n")
    sys.stderr.flush()


def run_dask(rows, client, progress=False):
    """Maps the rows over the client's workers; results in the rows' order."""
    from dask.distributed import as_completed
    futures = client.map(run_one, rows, pure=False)
    done = 0
    for _ in as_completed(futures):
        done += 1
        if progress:
            _bar(done, len(rows))
    return client.gather(futures)


def local_client(n_workers=2):
    """A LocalCluster of `n_workers` processes with one thread each, and its client."""
    from dask.distributed import Client, LocalCluster
    cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    client = Client(cluster)
    # the workers import this module by name
    client.run(lambda p: sys.path.insert(0, p) if p not in sys.path else None, str(pathlib.Path(__file__).parent))
    return client


def write_results(path, rows):
    results = [c for c in RESULT_COLUMNS if c not in ("error", "seconds")]
    if any(str(r.get("kind") or "ride") == "passage" for r in rows):
        results += [c for c in PASSAGE_COLUMNS if c not in ("error", "seconds")]
    results += ["error", "seconds"]
    cols = []
    for r in rows:
        for k in r:
            if k not in cols and k not in results:
                cols.append(k)
    cols += results
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items() if k in cols})


def main(argv=None):
    ap = argparse.ArgumentParser(description="RailVehicle.fmu sweeps on Dask")
    ap.add_argument("table")
    ap.add_argument("-o", "--output", default="results.csv")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes")
    ap.add_argument("--serial", action="store_true", help="no Dask: run the rows one after another here")
    a = ap.parse_args(argv)
    rows = read_table(a.table)
    t0 = time.perf_counter()
    if a.serial:
        res = run_serial(rows, progress=True)
    else:
        from dask.distributed import Client
        client = Client(a.scheduler) if a.scheduler else local_client(a.workers)
        try:
            res = run_dask(rows, client, progress=True)
        finally:
            client.close()
    dt = time.perf_counter() - t0
    write_results(a.output, res)
    failed = sum(1 for r in res if r["error"])
    print(f"{len(res)} runs ({failed} failed) in {dt:.1f} s, {len(res) / dt:.2f} runs/s -> {a.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
