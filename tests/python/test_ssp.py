"""The vehicle–bridge SSP (target/fmu/VehicleBridge.ssp) as two SSP importers see it: the SSD
and the parameter sets validate against the SSP 1.0 schemas fmpy ships; fmpy's own
co-simulation master (`simulate_ssp`, given the system-level parameter set) gives the same
passage as `railvib cosim` run with fmpy's scheme; libcosim (the Open Simulation Platform's
master, through libcosimpy) applies the components' parameter bindings by itself and gives the
same passage as `railvib cosim` with held inputs and its default initialisation."""
import os
import pathlib
import subprocess
import zipfile

import numpy as np
import pytest
from lxml import etree
import fmpy.ssp
from fmpy import read_model_description
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd, read_ssv

from conftest import ROOT

TARGET = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
if not TARGET.is_absolute():
    TARGET = ROOT / TARGET
SSP = TARGET / "fmu" / "VehicleBridge.ssp"
RAILVIB = TARGET / "release" / "railvib"
SCHEMA = pathlib.Path(fmpy.ssp.__file__).parent / "schema"
SSV = "resources/parameters.ssv"
# the components' own parameter sets (unprefixed names), bound on each component
COMPONENT_SSV = {"vehicle": "resources/vehicle.ssv", "bridge": "resources/bridge.ssv"}
# fmpy's master holds the inputs: at 1 ms that coupling is unstable (see docs/coupling.md), at
# 0.1 ms it is stable (about 10 % from the monolithic reference), and fmpy runs it in seconds.
H = 1e-4


@pytest.fixture(scope="module")
def ssp_path():
    if not SSP.exists():
        pytest.fail(f"{SSP} is missing: build it with `cargo run --release -p fmu-build`")
    return str(SSP)


@pytest.mark.parametrize(
    "entry,xsd",
    [
        ("SystemStructure.ssd", "SystemStructureDescription.xsd"),
        (SSV, "SystemStructureParameterValues.xsd"),
        (COMPONENT_SSV["vehicle"], "SystemStructureParameterValues.xsd"),
        (COMPONENT_SSV["bridge"], "SystemStructureParameterValues.xsd"),
    ],
)
def test_documents_validate_against_the_ssp_schemas(ssp_path, entry, xsd):
    assert_valid(ssp_path, entry, xsd)


def assert_valid(ssp_path, entry, xsd):
    """The archive's document `entry` validates against fmpy's SSP 1.0 schema `xsd`."""
    schema = etree.XMLSchema(file=str(SCHEMA / xsd))
    with zipfile.ZipFile(ssp_path) as z:
        doc = etree.fromstring(z.read(entry))
    ok = schema.validate(doc)
    assert ok, [str(e) for e in schema.error_log]


def test_structure_components_connections_and_parameters(ssp_path, tmp_path):
    ssd = read_ssd(ssp_path)
    comps = {c.name: c for c in ssd.system.elements}
    assert {n: c.source for n, c in comps.items()} == {
        "vehicle": "resources/RailVehicle.fmu",
        "bridge": "resources/RailBridge.fmu",
    }
    conns = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    want = set()
    for j in range(1, 5):
        want |= {
            ("vehicle", f"wheel_load[{j}]", "bridge", f"force[{j}]"),
            ("vehicle", f"x_wheelset[{j}]", "bridge", f"x_load[{j}]"),
            ("bridge", f"rail_z[{j}]", "vehicle", f"rail_z[{j}]"),
        }
    assert conns == want
    assert [b.source for b in ssd.system.parameterBindings] == [SSV]
    for name, comp in comps.items():
        assert [b.source for b in comp.parameterBindings] == [COMPONENT_SSV[name]], name
    # Every connector names a variable of its FMU with the same causality.
    with zipfile.ZipFile(ssp_path) as z:
        for name, comp in comps.items():
            z.extract(comp.source, tmp_path)
            md = read_model_description(str(tmp_path / comp.source))
            vars_ = {v.name: v for v in md.modelVariables}
            for c in comp.connectors:
                assert c.name in vars_, f"{name}.{c.name}"
                assert vars_[c.name].causality == c.kind, f"{name}.{c.name}"
            # the bridge's parameters in the set are its FMU's defaults, written explicitly
            if name == "bridge":
                params = {p.name: p for p in read_ssv(ssp_path, resource=SSV).parameters}
                for v in ("L", "EI", "mu", "zeta", "n_modes"):
                    assert float(params[f"bridge.{v}"].value) == float(vars_[v].start), v
    params = {p.name: (p.type, p.value) for p in read_ssv(ssp_path, resource=SSV).parameters}
    assert params["vehicle.track_model"] == ("Integer", "5")
    assert float(params["vehicle.speed"][1]) == 200 / 3.6
    assert float(params["vehicle.x_start"][1]) == -1.0
    # the components' sets hold the same values under the FMUs' own names
    own = {}
    for name, res in COMPONENT_SSV.items():
        for p in read_ssv(ssp_path, resource=res).parameters:
            own[f"{name}.{p.name}"] = (p.type, p.value)
    assert own == params


def railvib_cosim_csv(tmp_path, *extra):
    """`railvib cosim` with held inputs, Jacobi, h = H (plus `extra`), as a record array."""
    if not RAILVIB.exists():
        pytest.fail(f"{RAILVIB} is missing: `cargo build --release`")
    out = tmp_path / "cosim.csv"
    fmu_dir = TARGET / "fmu"
    subprocess.run(
        [
            str(RAILVIB), "cosim",
            "--vehicle-fmu", str(fmu_dir / "RailVehicle.fmu"),
            "--bridge-fmu", str(fmu_dir / "RailBridge.fmu"),
            "--scheme", "jacobi", "--extrapolation", "none",
            "--step", str(H), "--csv", str(out), *extra,
        ],
        check=True, capture_output=True, text=True,
    )
    return np.genfromtxt(out, delimiter=",", names=True)


def test_fmpy_simulate_ssp_equals_railvib_cosim(ssp_path, tmp_path):
    t_end = 1.6
    ref = railvib_cosim_csv(tmp_path, "--fmpy-compatible", "--t-end", str(t_end))
    params = read_ssv(ssp_path, resource=SSV)
    res = simulate_ssp(ssp_path, stop_time=t_end, step_size=H, parameter_set=params)
    # fmpy stamps row k with the time at the start of the step that produced it: its row k is
    # our communication point k + 1 (our row 0 is the state after initialisation).
    n = min(len(res), len(ref) - 1)
    assert n > 15000
    assert np.allclose(res["time"][:n] + H, ref["time"][1 : n + 1], rtol=0, atol=1e-12)
    for fmpy_name, ours in (("bridge.z_midspan", "z_midspan"), ("vehicle.acc_centre", "acc_centre")):
        a = np.asarray(res[fmpy_name][:n], dtype=float)
        b = ref[ours][1 : n + 1]
        peak = np.max(np.abs(b))
        assert peak > 0
        err = np.max(np.abs(a - b)) / peak
        assert err < 1e-9, (fmpy_name, err)
    # a real passage: the midspan deflects by millimetres
    assert np.min(ref["z_midspan"]) < -1e-3


def default_experiment_stop_time(ssp_path):
    with zipfile.ZipFile(ssp_path) as z:
        ssd = etree.fromstring(z.read("SystemStructure.ssd"))
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription"}
    (exp,) = ssd.findall("ssd:DefaultExperiment", ns)
    return float(exp.get("stopTime"))


def test_libcosim_applies_the_bindings_and_equals_railvib_cosim(ssp_path, tmp_path):
    """libcosim's fixed-step master (held inputs, every slave stepped from the outputs of the
    last communication point, connections initialised from the outputs after initialisation)
    on the SSP as it is: no parameter is set by hand, the components' bindings must set them."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    # The DefaultExperiment covers the passage in a whole number of 0.1-ms steps, the number
    # `railvib cosim` runs by default (it rounds its end time up to whole steps).
    stop = default_experiment_stop_time(ssp_path)
    n = round(stop / H)
    assert abs(n * H - stop) < 1e-12, stop
    assert n > 18000

    log_output_level(CosimLogLevel.WARNING)
    step_ns = round(H * 1e9)
    ex = CosimExecution.from_ssp_file(ssp_path, step_size=step_ns)
    idx = {s.name.decode(): s.index for s in ex.slave_infos()}
    assert set(idx) == {"vehicle", "bridge"}
    vrs = {
        (comp, v.name.decode()): (v.reference, CosimVariableType(v.type))
        for comp, i in idx.items()
        for v in ex.slave_variables(i)
    }
    last = CosimObserver.create_last_value()
    # (the unbuffered time-series observer keeps the last 10 000 samples only)
    series = CosimObserver.create_time_series(buffer_size=n + 10)
    ex.add_observer(last)
    ex.add_observer(series)
    recorded = [("bridge", "z_midspan"), ("vehicle", "acc_centre")]
    for comp, var in recorded:
        ref_, ty = vrs[(comp, var)]
        assert ty == CosimVariableType.REAL
        assert series.start_time_series(idx[comp], ref_, ty), (comp, var)
    assert ex.step(n), "libcosim failed to step"
    assert ex.status().current_time == n * step_ns

    # the components' parameter bindings took effect (the FMUs' defaults differ for the
    # vehicle: track_model 1, x_start 0)
    def read(comp, var):
        ref_, ty = vrs[(comp, var)]
        if ty == CosimVariableType.INTEGER:
            return last.last_integer_values(idx[comp], [ref_])[0]
        return last.last_real_values(idx[comp], [ref_])[0]

    assert read("vehicle", "track_model") == 5
    assert read("vehicle", "speed") == 200 / 3.6
    assert read("vehicle", "x_start") == -1.0
    got = {v: read("bridge", v) for v in ("L", "EI", "mu", "zeta", "n_modes")}
    assert got == {"L": 25.0, "EI": 3e10, "mu": 15000.0, "zeta": 0.02, "n_modes": 10}

    ref = railvib_cosim_csv(tmp_path)  # default initialisation and end time
    assert len(ref) == n + 1  # row 0: after initialisation, row k: t = k h
    assert abs(ref["time"][-1] - stop) < 1e-12
    for (comp, var) in recorded:
        ref_, _ = vrs[(comp, var)]
        t_ns, steps, values = series.time_series_real_samples(
            idx[comp], ref_, from_step=1, sample_count=n + 1
        )
        # the samples are stamped with the time at the END of the step (communication point
        # k at k h): align them on time with railvib's rows
        t = np.asarray(t_ns, dtype=np.int64)
        assert len(t) == n, (var, len(t))
        assert np.array_equal(np.asarray(steps), np.arange(1, n + 1))
        assert np.array_equal(t, np.arange(1, n + 1, dtype=np.int64) * step_ns)
        k = t // step_ns
        assert np.allclose(ref["time"][k], t * 1e-9, rtol=0, atol=1e-12)
        a = np.asarray(values, dtype=float)
        b = ref[var][k]
        peak = np.max(np.abs(b))
        assert peak > 0
        err = np.max(np.abs(a - b)) / peak
        print(f"libcosim vs railvib cosim, {comp}.{var}: max |diff| = "
              f"{np.max(np.abs(a - b)):.3g}, {err:.3g} of the peak {peak:.4g}")
        assert err < 1e-9, (var, err)
    # a real passage: the midspan deflects by millimetres
    assert np.min(ref["z_midspan"]) < -1e-3
