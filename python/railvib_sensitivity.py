"""What the regression kit detects: vehicle parameters changed by a few percent, run against the
cross-check bundles' unchanged references, and which bundles then fail in each band.

    .venv/bin/python python/railvib_sensitivity.py [--bundles target/cross-check] [--version 2.0]
        [--params c_zc,k_zc,k_zb,c_zb,k_m2,EI,m_w] [--changes -5,-2,-1,-0.5,0.5,1,2,5]
        [--interface cs] [--jobs 2]

A changed parameter is a start value of the bundle's FMU (fmpy's start_values) with the
bundle's reference kept. That is exactly what a build with that default gives: the FMU keeps
the parameter values it is given before ExitInitializationMode and builds its model from them
there (src/fmu/vehicle/instance.rs), so a value set as a start value and a value that was the
default are the same number in the same place. Every RailVehicle bundle of the FMI version
and interface (this machine's platform; CS by default) runs once per change, the unchanged FMU first; prints a
Markdown table (docs/regression-testing.md, "What the kit detects").
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time
from concurrent.futures import ProcessPoolExecutor

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
import railvib_crosscheck as kit  # noqa: E402

HOST = {"2.0": "linux64", "3.0": "x86_64-linux"}
PARAMS = ["c_zc", "k_zc", "k_zb", "c_zb", "k_m2", "EI", "m_w"]
CHANGES = [-5.0, -2.0, -1.0, -0.5, 0.5, 1.0, 2.0, 5.0]


def bundles_of(root, version, interfaces):
    out = []
    for fmi_type in interfaces:
        base = pathlib.Path(root) / version / fmi_type / HOST[version] / kit.TOOL / kit.VERSION
        out += [(fmi_type, d) for d in sorted(base.glob("RailVehicle_*")) if d.is_dir()]
    return out


def one(task):
    """Runs one bundle with one parameter changed (None: unchanged); which bands it fails."""
    from fmpy import read_model_description
    from fmpy.util import read_csv
    fmi_type, bundle, param, change = task
    bundle = pathlib.Path(bundle)
    sc = json.loads((bundle / "scenario.json").read_text())
    inp = bundle / f"{bundle.name}_in.csv"
    inputs = read_csv(str(inp)) if inp.exists() else None
    reference = read_csv(str(bundle / f"{bundle.name}_ref.csv"))
    fmu = bundle / f"{bundle.name}.fmu"
    start = dict(sc["start"])
    if param is not None:
        default = {v.name: v.start for v in read_model_description(str(fmu)).modelVariables}[param]
        start[param] = float(default) * (1 + change / 100)
    res = kit.run_fmu(fmu, sc, "CoSimulation" if fmi_type == "cs" else "ModelExchange", inputs, start_values=start)
    out = {}
    for band in kit.BANDS:
        cmp = kit.compare(res, reference, band, kit.strict_tolerances(sc))
        out[band] = dict(failed=any(c["outliers"] > 0 for c in cmp.values()),
                         ratio=max(c["error"] / c["tolerance"] for c in cmp.values()))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bundles", type=pathlib.Path, default=ROOT / "target" / "cross-check")
    ap.add_argument("--version", default="2.0", choices=sorted(HOST))
    ap.add_argument("--params", default=",".join(PARAMS))
    ap.add_argument("--changes", default=",".join(f"{c:g}" for c in CHANGES), help="percent, comma-separated")
    ap.add_argument("--interface", default="cs", help="cs, me or cs,me (an ME run takes fmpy 8–30 s)")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args(argv)
    params = a.params.split(",")
    changes = [float(c) for c in a.changes.split(",")]
    bundles = bundles_of(a.bundles, a.version, a.interface.split(","))
    if not bundles:
        print(f"no RailVehicle bundles under {a.bundles}/{a.version}", file=sys.stderr)
        return 1
    t0 = time.time()
    rows = [(None, 0.0)] + [(p, c) for p in params for c in changes]
    tasks = [(t, str(d), p, c) for p, c in rows for t, d in bundles]
    with ProcessPoolExecutor(a.jobs) as pool:
        results = list(pool.map(one, tasks))
    by = {}
    for (t, d, p, c), r in zip(tasks, results):
        by.setdefault((p, c), []).append(r)
    labels = [f"{i + 1}" for i in range(len(bundles))]
    print(f"FMI {a.version} {a.interface}, {HOST[a.version]}, {len(bundles)} RailVehicle bundles, "
          f"{len(tasks)} runs in {time.time() - t0:.0f} s ({a.jobs} processes):\n")
    for i, (t, d) in enumerate(bundles):
        print(f"{labels[i]}. {t} {d.name}")
    print("\n| parameter | change | strict band: fails | bundles failed | fmpy band: fails | bundles failed |")
    print("|---|---|---|---|---|---|")
    unchanged_ok = True
    for p, c in rows:
        cells = []
        for band in kit.BANDS:
            failed = [labels[i] for i, r in enumerate(by[(p, c)]) if r[band]["failed"]]
            cells += [f"{len(failed)} of {len(bundles)}", " ".join(failed) or "—"]
        if p is None:
            unchanged_ok = cells[0].startswith("0 ") and cells[2].startswith("0 ")
        print(f"| {p or 'none (the FMU as built)'} | {'' if p is None else f'{c:+g} %'} | " + " | ".join(cells) + " |")
    return 0 if unchanged_ok else 1


if __name__ == "__main__":
    sys.exit(main())
