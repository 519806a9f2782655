"""python/railvib_sweep.py on a LocalCluster with 2 workers: the Dask results equal the serial
ones bit for bit (a failed run included, as a row with its error), the worker-side reduction
equals `railvib simulate --summary` on the same run, and a speed sweep of time-domain RMS agrees
with `railvib study speed`'s frequency-domain curve within the statistical scatter of the
record length."""
import csv
import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT, RAILVIB

sys.path.insert(0, str(ROOT / "python"))
import railvib_sweep as sweep  # noqa: E402

FMU = str(ROOT / "target" / "fmu" / "RailVehicle.fmu")
SPEEDS = [80, 120, 160, 200, 240]
RECORD = 60.0   # s after settling
SETTLE = 2.0


@pytest.fixture(scope="module")
def client():
    c = sweep.local_client(2)
    assert len(c.scheduler_info()["workers"]) == 2
    yield c
    c.close()
    c.cluster.close()


def speed_rows():
    return [dict(id=f"v{v}", fmu=FMU, speed_kmh=v, spectrum="ore-b176-low", seed=11 + i,
                 stop_time=SETTLE + RECORD, step=1e-3, settle=SETTLE, track_model=1)
            for i, v in enumerate(SPEEDS)]


@pytest.fixture(scope="module")
def dask_speed_sweep(client):
    rows = speed_rows() + [dict(id="bad", fmu=FMU, speed_kmh=200, spectrum="no-such-spectrum", seed=1,
                                stop_time=1.0, step=1e-3, settle=0.0, track_model=1)]
    return rows, sweep.run_dask(rows, client)


def test_dask_equals_serial_bit_for_bit(dask_speed_sweep):
    rows, par = dask_speed_sweep
    ser = sweep.run_serial(rows[:2] + rows[-1:])
    par = par[:2] + par[-1:]
    for a, b in zip(par, ser):
        for k in sweep.RESULT_COLUMNS:
            if k == "seconds":
                continue
            assert a[k] == b[k], (a["id"], k, a[k], b[k])   # == on floats: the same bits
    assert par[0]["rms_centre"] > 0.01
    # the unknown spectrum: the FMU refuses it at initialisation, the row keeps its columns
    bad = par[-1]
    assert bad["id"] == "bad" and bad["spectrum"] == "no-such-spectrum" and bad["rms_centre"] == ""
    assert "fmi2ExitInitializationMode" in bad["error"], bad["error"]
    assert "unknown track spectrum `no-such-spectrum`" in bad["error"], bad["error"]   # the FMU's message
    assert all(r["error"] == "" for r in par[:-1])


def test_reduction_equals_railvib_simulate_summary():
    """The worker's reduction against `railvib simulate --summary` (our own importer, the same FMU
    and run; its RMS is the record's, its Wz from a Welch PSD with Sperling's B(f) in Rust): RMS
    and Wz equal to 1e-9. N_MV,z (the same PSD with Wb) is checked against the library's
    frequency-domain value in the speed-sweep test below."""
    row = dict(id="x", fmu=FMU, speed_kmh=200, spectrum="", seed=5, stop_time=12.0, step=1e-3, settle=2.0,
               track_model=1)
    r = sweep.run_one(row)
    assert r["error"] == ""
    out = subprocess.run([str(RAILVIB), "simulate", "--fmu", FMU, "--stop-time", "12", "--step", "0.001",
                          "--set", "irregularity_source=1", "--set", f"speed={200 / 3.6!r}", "--set", "seed=5",
                          "--summary", "--settle", "2", "--json"], check=True, capture_output=True, text=True).stdout
    j = json.loads(out)
    for p in sweep.POINTS:
        s = j[f"acc_{p}"]
        print(f"{p}: RMS {r[f'rms_{p}']:.6f} / railvib {s['rms']:.6f}, Wz {r[f'wz_{p}']:.6f} / railvib {s['wz']:.6f}")
        assert abs(r[f"rms_{p}"] / s["rms"] - 1) < 1e-9, (p, r[f"rms_{p}"], s["rms"])
        assert abs(r[f"wz_{p}"] / s["wz"] - 1) < 1e-9, (p, r[f"wz_{p}"], s["wz"])
        assert r[f"peak_{p}"] > r[f"rms_{p}"] * 2
def equivalent_bandwidth(psd_csv, column, weighting=None):
    """B_e = (∫G)²/∫G² of the (weighted) frequency-domain acceleration PSD, Hz."""
    a = np.genfromtxt(psd_csv, delimiter=",", names=True, skip_header=1)
    f, g = a["frequency_hz"], a[column]
    if weighting is not None:
        g = g * np.abs(weighting(f)) ** 2
    return np.trapezoid(g, f) ** 2 / np.trapezoid(g * g, f)


def test_speed_sweep_rms_agrees_with_the_frequency_domain(dask_speed_sweep, tmp_path, record_property):
    """RMS and N_MV,z. Bound: for a stationary Gaussian response of equivalent bandwidth B_e = (∫G)²/∫G², the
    mean square of a record of length T scatters with a relative standard deviation of
    1/√(B_e·T), its RMS with σ = 1/(2√(B_e·T)); B_e comes from the frequency-domain PSD of the
    same speed (`railvib ride --psd-csv`). Each run must lie within 3σ (the generator's lines have
    fixed amplitudes and random phases, which scatters less than a Gaussian record: the bound is
    conservative). The five speeds use different seeds, so they are independent draws."""
    _, par = dask_speed_sweep
    subprocess.run([str(RAILVIB), "study", "speed", "--speed-kmh", ",".join(map(str, SPEEDS)),
                    "--band-hz", "0.2,100", "--out", str(tmp_path)], check=True, capture_output=True)
    with open(tmp_path / "speed.csv") as f:
        fd = [r for r in csv.DictReader(l for l in f if not l.startswith("#")) if r["track"] == "rigid"]
    fd = {float(r["speed_kmh"]): r for r in fd}
    dev = {"centre": [], "bogie1": []}
    for v, r in zip(SPEEDS, par):
        psd = tmp_path / f"psd{v}.csv"
        subprocess.run([str(RAILVIB), "ride", "--speed-kmh", str(v), "--spectrum", "ore-b176-low",
                        "--psd-csv", str(psd)], check=True, capture_output=True)
        for p in ("centre", "bogie1"):
            be = equivalent_bandwidth(psd, p)
            sigma = 1 / (2 * np.sqrt(be * RECORD))
            ratio = r[f"rms_{p}"] / float(fd[float(v)][f"rms_{p}"])
            record_property(f"{v} km/h {p}: td/fd - 1, 3 sigma", (float(ratio - 1), float(3 * sigma)))
            print(f"{v} km/h {p}: time/frequency domain RMS {ratio:.4f}, B_e {be:.2f} Hz, 3σ {3 * sigma:.3f}")
            assert abs(ratio - 1) < 3 * sigma, (v, p, ratio, sigma)
            dev[p].append((ratio - 1, sigma))
            # N_MV,z = 6·a_Wb,rms: the same bound with B_e of the Wb-weighted PSD
            be_w = equivalent_bandwidth(psd, p, sweep.wb)
            sigma_w = 1 / (2 * np.sqrt(be_w * RECORD))
            ratio_w = r[f"nmv_z_{p}"] / float(fd[float(v)][f"nmv_z_{p}"])
            print(f"{v} km/h {p}: N_MV,z time/frequency domain {ratio_w:.4f}, 3σ {3 * sigma_w:.3f}")
            assert abs(ratio_w - 1) < 3 * sigma_w, (v, p, ratio_w, sigma_w)
    # the five speeds are independent records: their mean deviation has σ = √(Σσᵢ²)/5, a bound
    # √5 times tighter than each run's (a bias common to all speeds would show here)
    for p, d in dev.items():
        mean = np.mean([x for x, _ in d])
        s_mean = np.sqrt(sum(sg * sg for _, sg in d)) / len(d)
        print(f"{p}: mean deviation over the speeds {mean:+.4f}, 3σ {3 * s_mean:.3f}")
        assert abs(mean) < 3 * s_mean, (p, mean, s_mean)


# --- vehicle–bridge passages (rows of kind "passage", run by `railvib cosim` on the worker) ----

def passage_rows():
    rows = [dict(id=f"p{v}", kind="passage", speed_kmh=v, railvib=str(RAILVIB))
            for v in (118, 128, 138, 300)]
    rows.append(dict(id="bad-speed", kind="passage", speed_kmh=-10, railvib=str(RAILVIB)))
    return rows


def test_passage_rows_on_dask(client):
    """Passages over the default 25-m span on 2 workers: the same bits as serially and as
    `railvib cosim --json` run directly, every figure converged (step-doubling estimate below
    1 %), the midspan deflection smallest at the cancellation speed 2·f₁·L/5 of the span (an
    independent closed form: a load crossing the span at that speed leaves no free vibration
    of the first mode), and a bad row kept with its error."""
    rows = passage_rows()
    par = sweep.run_dask(rows, client)
    ser = sweep.run_serial(rows)
    for a, b in zip(par, ser):
        for k in sweep.PASSAGE_COLUMNS:
            if k != "seconds":
                assert a[k] == b[k], (a["id"], k, a[k], b[k])
    direct = json.loads(subprocess.run([str(RAILVIB), "cosim", "--json", "--speed-kmh", "300.0"],
                                       check=True, capture_output=True, text=True).stdout)
    p300 = par[3]
    for name in sweep.PASSAGE_FIGURES:
        assert p300[name] == direct["figures"][name]["value"], name
    for r in par[:4]:
        assert r["error"] == "" and 0 < r["est_rel_error_max"] < 0.01, r
    # V = 2·f₁·L/(2i+1), i = 2: near 128 km/h for the default span
    f1, span = direct["bridge_f1_hz"], 25.0
    v_cancel = 2 * f1 * span / 5 * 3.6
    assert abs(v_cancel - 128.0) < 1.0
    z = {r["speed_kmh"]: r["peak_midspan_deflection"] for r in par[:3]}
    assert z[128] < z[118] and z[128] < z[138], z
    bad = par[4]
    assert bad["peak_midspan_deflection"] == "" and "speed" in bad["error"], bad
    out = ROOT / "target" / "passage_sweep_test.csv"
    sweep.write_results(out, par)
    with open(out) as f:
        written = list(csv.DictReader(f))
    assert [w["id"] for w in written] == [r["id"] for r in rows]
    assert float(written[1]["peak_deck_acceleration_en"]) == par[1]["peak_deck_acceleration_en"]
