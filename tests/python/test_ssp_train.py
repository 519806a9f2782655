"""The N-coach SSP (`fmu-build --ssp-coaches N FILE`, here N = 3) through the same importers
as the one-coach VehicleBridge.ssp (tests/python/test_ssp.py): its SSD and parameter sets
validate against the SSP 1.0 schemas; its structure is vehicle1 … vehicleN and one bridge
with n_loads = 4N, coach c's wheelset j wired to the bridge's load 4(c − 1) + j
(`railvib::bridge::system::train_connections`), coach c starting (c − 1)·d behind coach 1;
fmpy's `simulate_ssp` (given the system-level parameter set) and libcosim (applying the
components' own bindings) give the same passage as an independent `railvib cosim --coaches N`
run (its own FMU master, its own parameter setting), with fmpy's scheme and libcosim's
respectively.

The SSP is written by the fmu-build program into a temporary directory from the FMUs in
$CARGO_TARGET_DIR/fmu: `cargo run --release -p fmu-build` builds both first."""
import subprocess
import time
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd, read_ssv

from test_ssp import H, SSV, TARGET, assert_valid, default_experiment_stop_time, railvib_cosim_csv

COACHES = 3
# `railvib cosim --coach-length` (default) and `--x-start` (default), which the SSP's
# SystemSetup shares: coach c's leading wheelset starts at X_START − (c − 1)·D.
D = 26.4
X_START = -1.0
VEHICLES = [f"vehicle{c}" for c in range(1, COACHES + 1)]
FMU_BUILD = TARGET / "release" / "fmu-build"


@pytest.fixture(scope="module")
def train_ssp(tmp_path_factory):
    """Writes the N-coach SSP with the fmu-build program that built the FMUs."""
    fmu_dir = TARGET / "fmu"
    missing = [p for p in (FMU_BUILD, fmu_dir / "RailVehicle.fmu", fmu_dir / "RailBridge.fmu")
               if not p.exists()]
    if missing:
        pytest.fail(f"{missing} missing: build them with `cargo run --release -p fmu-build`")
    out = tmp_path_factory.mktemp("ssp") / f"Train{COACHES}.ssp"
    subprocess.run([str(FMU_BUILD), "--ssp-coaches", str(COACHES), str(out)],
                   check=True, capture_output=True, text=True)
    return str(out)


def component_ssv(name):
    return f"resources/{name}.ssv"


@pytest.mark.parametrize(
    "entry,xsd",
    [("SystemStructure.ssd", "SystemStructureDescription.xsd"),
     (SSV, "SystemStructureParameterValues.xsd")]
    + [(component_ssv(n), "SystemStructureParameterValues.xsd") for n in VEHICLES + ["bridge"]],
)
def test_train_documents_validate_against_the_ssp_schemas(train_ssp, entry, xsd):
    assert_valid(train_ssp, entry, xsd)


def test_train_structure_components_connections_and_parameters(train_ssp, tmp_path):
    ssd = read_ssd(train_ssp)
    comps = {c.name: c for c in ssd.system.elements}
    want_comps = {v: "resources/RailVehicle.fmu" for v in VEHICLES}
    want_comps["bridge"] = "resources/RailBridge.fmu"
    assert {n: c.source for n, c in comps.items()} == want_comps
    # train_connections, written out: coach c's wheelset j is the bridge's load 4(c − 1) + j
    conns = [(c.startElement, c.startConnector, c.endElement, c.endConnector)
             for c in ssd.system.connections]
    want = set()
    for c, v in enumerate(VEHICLES, start=1):
        for j in range(1, 5):
            lo = 4 * (c - 1) + j
            want |= {
                (v, f"wheel_load[{j}]", "bridge", f"force[{lo}]"),
                (v, f"x_wheelset[{j}]", "bridge", f"x_load[{lo}]"),
                ("bridge", f"rail_z[{lo}]", v, f"rail_z[{j}]"),
            }
    assert len(conns) == 12 * COACHES == len(set(conns))
    assert set(conns) == want
    # every input of every component is driven by exactly one connection
    ends = [(e, c) for (_, _, e, c) in conns]
    assert len(ends) == len(set(ends))
    assert [b.source for b in ssd.system.parameterBindings] == [SSV]
    for name, comp in comps.items():
        assert [b.source for b in comp.parameterBindings] == [component_ssv(name)], name
    with zipfile.ZipFile(train_ssp) as z:
        for name, comp in comps.items():
            if name not in ("vehicle1", "bridge"):
                continue  # the same FMU as vehicle1
            z.extract(comp.source, tmp_path)
            md = read_model_description(str(tmp_path / comp.source))
            vars_ = {v.name: v for v in md.modelVariables}
            for cn in comp.connectors:
                assert cn.name in vars_, f"{name}.{cn.name}"
                assert vars_[cn.name].causality == cn.kind, f"{name}.{cn.name}"
        for name in VEHICLES[1:]:
            cs = [(cn.name, cn.kind) for cn in comps[name].connectors]
            assert cs == [(cn.name, cn.kind) for cn in comps["vehicle1"].connectors], name
        inputs = {cn.name for cn in comps["bridge"].connectors if cn.kind == "input"}
        assert inputs == {f"{b}[{lo}]" for b in ("force", "x_load")
                          for lo in range(1, 4 * COACHES + 1)}
    params = {p.name: (p.type, p.value) for p in read_ssv(train_ssp, resource=SSV).parameters}
    assert params["bridge.n_loads"] == ("Integer", str(4 * COACHES))
    for c, v in enumerate(VEHICLES, start=1):
        assert params[f"{v}.track_model"] == ("Integer", "5")
        assert float(params[f"{v}.speed"][1]) == 200 / 3.6
        # to the ulp: the SSV prints the shortest decimal of X_START − (c − 1)·D
        assert float(params[f"{v}.x_start"][1]) == X_START - (c - 1) * D, v
    assert float(params["vehicle3.x_start"][1]) == -53.8
    # the components' sets hold the same values under the FMUs' own names
    own = {}
    for name in comps:
        for p in read_ssv(train_ssp, resource=component_ssv(name)).parameters:
            own[f"{name}.{p.name}"] = (p.type, p.value)
    assert own == params


# (name in the importer, column of `railvib cosim --coaches N --csv`)
COMPARED = [("bridge.z_midspan", "z_midspan"), ("bridge.acc_midspan", "acc_midspan")] + [
    (f"{v}.acc_centre", f"{v}_acc_centre") for v in VEHICLES
] + [
    (f"{v}.wheel_load[{j}]", f"wheel_load_{4 * (c - 1) + j}")
    for c, v in enumerate(VEHICLES, start=1) for j in range(1, 5)
]


def train_cosim_csv(tmp_path, *extra):
    """`railvib cosim --coaches N` at its default coach length (D), plus `extra`."""
    return railvib_cosim_csv(tmp_path, "--coaches", str(COACHES), *extra)


def test_fmpy_simulate_ssp_runs_the_train_as_railvib_cosim(train_ssp, tmp_path):
    # 1.4 s: coach 3 (leading wheelset at −53.8 m, 200 km/h) is on the span from 0.99 s, all
    # its wheelsets from 1.33 s
    t_end = 1.4
    ref = train_cosim_csv(tmp_path, "--fmpy-compatible", "--t-end", str(t_end))
    params = read_ssv(train_ssp, resource=SSV)
    started = time.perf_counter()
    res = simulate_ssp(train_ssp, stop_time=t_end, step_size=H, parameter_set=params)
    print(f"fmpy simulate_ssp, {COACHES} coaches, {len(res)} steps: "
          f"{time.perf_counter() - started:.1f} s")
    # fmpy's row k is our communication point k + 1 (see test_ssp.py)
    n = min(len(res), len(ref) - 1)
    assert n >= 13999
    assert np.allclose(res["time"][:n] + H, ref["time"][1 : n + 1], rtol=0, atol=1e-12)
    worst = (0.0, "")
    for fmpy_name, ours in COMPARED:
        a = np.asarray(res[fmpy_name][:n], dtype=float)
        b = ref[ours][1 : n + 1]
        peak = np.max(np.abs(b))
        assert peak > 0, ours
        err = np.max(np.abs(a - b)) / peak
        worst = max(worst, (err, fmpy_name))
        assert err < 1e-9, (fmpy_name, err)
    print(f"fmpy vs railvib cosim --fmpy-compatible, {len(COMPARED)} series: worst max |diff| / "
          f"peak = {worst[0]:.3g}" + (f" ({worst[1]})" if worst[0] > 0 else " (bit for bit)"))
    # a real train passage: the deck deflects by millimetres, and the last coach's last wheel
    # load (constant while the rail before the span is at rest) varies by over 1 kN
    assert np.min(ref["z_midspan"]) < -1e-3
    w = ref["wheel_load_12"][1 : n + 1]
    assert np.max(w) - np.min(w) > 1e3


def test_libcosim_runs_the_train_with_its_bindings_as_railvib_cosim(train_ssp, tmp_path):
    """libcosim on the N-coach SSP as it is (no parameter set by hand: each component's
    binding sets it), over its whole DefaultExperiment, against `railvib cosim --coaches N`
    with held inputs, its default initialisation and end time."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    stop = default_experiment_stop_time(train_ssp)
    n = round(stop / H)
    assert abs(n * H - stop) < 1e-12, stop
    # the train is 2d longer than one coach: (2 · 26.4 m) / (200 km/h) = 0.95 s more
    assert n > 27000

    log_output_level(CosimLogLevel.WARNING)
    step_ns = round(H * 1e9)
    ex = CosimExecution.from_ssp_file(train_ssp, step_size=step_ns)
    idx = {s.name.decode(): s.index for s in ex.slave_infos()}
    assert set(idx) == set(VEHICLES) | {"bridge"}
    vrs = {
        (comp, v.name.decode()): (v.reference, CosimVariableType(v.type))
        for comp, i in idx.items()
        for v in ex.slave_variables(i)
    }
    last = CosimObserver.create_last_value()
    series = CosimObserver.create_time_series(buffer_size=n + 10)
    ex.add_observer(last)
    ex.add_observer(series)
    recorded = [tuple(name.split(".", 1)) + (ours,) for name, ours in COMPARED]
    for comp, var, _ in recorded:
        ref_, ty = vrs[(comp, var)]
        assert ty == CosimVariableType.REAL
        assert series.start_time_series(idx[comp], ref_, ty), (comp, var)
    started = time.perf_counter()
    assert ex.step(n), "libcosim failed to step"
    print(f"libcosim, {COACHES} coaches, {n} steps: {time.perf_counter() - started:.1f} s")
    assert ex.status().current_time == n * step_ns

    def read(comp, var):
        ref_, ty = vrs[(comp, var)]
        if ty == CosimVariableType.INTEGER:
            return last.last_integer_values(idx[comp], [ref_])[0]
        return last.last_real_values(idx[comp], [ref_])[0]

    # the bindings took effect: the FMUs' defaults are track_model 1, x_start 0, n_loads 4
    assert read("bridge", "n_loads") == 4 * COACHES
    for c, v in enumerate(VEHICLES, start=1):
        assert read(v, "track_model") == 5, v
        assert read(v, "speed") == 200 / 3.6, v
        assert read(v, "x_start") == X_START - (c - 1) * D, v

    ref = train_cosim_csv(tmp_path)  # default initialisation and end time
    assert len(ref) == n + 1
    assert abs(ref["time"][-1] - stop) < 1e-12
    worst = (0.0, "")
    for comp, var, ours in recorded:
        ref_, _ = vrs[(comp, var)]
        t_ns, steps, values = series.time_series_real_samples(
            idx[comp], ref_, from_step=1, sample_count=n + 1
        )
        t = np.asarray(t_ns, dtype=np.int64)
        assert len(t) == n, (var, len(t))
        assert np.array_equal(np.asarray(steps), np.arange(1, n + 1))
        assert np.array_equal(t, np.arange(1, n + 1, dtype=np.int64) * step_ns)
        k = t // step_ns
        a = np.asarray(values, dtype=float)
        b = ref[ours][k]
        peak = np.max(np.abs(b))
        assert peak > 0, ours
        err = np.max(np.abs(a - b)) / peak
        worst = max(worst, (err, f"{comp}.{var}"))
        assert err < 1e-9, (comp, var, err)
    print(f"libcosim vs railvib cosim, {len(recorded)} series: worst max |diff| / peak = "
          f"{worst[0]:.3g} ({worst[1]})")
    assert np.min(ref["z_midspan"]) < -1e-3
