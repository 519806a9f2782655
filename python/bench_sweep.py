"""Runs per second of python/railvib_sweep.py: the same scenario table serially in this process
and on a LocalCluster of 1, 2, … workers (a benchmark, not a test).

    python python/bench_sweep.py [--runs 16] [--stop-time 10] [--workers 2]

Each run: RailVehicle.fmu with the internal generator (ORE B176 low, its own seed), rigid track,
speeds 80 … 240 km/h, 1 ms steps, reduced on the worker to RMS, Wz, N_MV,z and peaks. Prints the
machine's load average before and after: on a shared machine the figure moves with it.
"""
import argparse
import os
import pathlib
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).parent))
import railvib_sweep as sweep  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=16)
    ap.add_argument("--stop-time", type=float, default=10.0)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    rows = [dict(id=f"r{i}", speed_kmh=80 + 160 * i / max(a.runs - 1, 1), spectrum="ore-b176-low", seed=100 + i,
                 stop_time=a.stop_time, step=1e-3, settle=2.0, track_model=1) for i in range(a.runs)]
    print(f"{a.runs} runs of {a.stop_time} s at 1 ms ({int(a.stop_time * 1000)} steps each); "
          f"{os.cpu_count()} CPUs; load average {os.getloadavg()[0]:.2f}")
    sweep.run_one(rows[0])  # warm-up: imports, page cache
    t0 = time.perf_counter()
    ser = sweep.run_serial(rows)
    ts = time.perf_counter() - t0
    print(f"serial:    {ts:6.1f} s, {a.runs / ts:.2f} runs/s")
    client = sweep.local_client(a.workers)
    try:
        sweep.run_dask(rows[:a.workers], client)  # warm-up of each worker
        t0 = time.perf_counter()
        par = sweep.run_dask(rows, client)
        tp = time.perf_counter() - t0
    finally:
        client.close()
        client.cluster.close()
    same = all(p[k] == s[k] for p, s in zip(par, ser) for k in sweep.RESULT_COLUMNS if k != "seconds")
    print(f"{a.workers} workers: {tp:6.1f} s, {a.runs / tp:.2f} runs/s ({ts / tp:.2f}× serial); "
          f"results equal to serial bit for bit: {same}; load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
