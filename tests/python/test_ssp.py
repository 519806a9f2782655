"""The vehicle–bridge SSP (target/fmu/VehicleBridge.ssp) as fmpy sees it: the SSD and the
parameter set validate against the SSP 1.0 schemas fmpy ships, and fmpy's own co-simulation
master (`simulate_ssp`) gives the same passage as `railvib cosim` run with fmpy's scheme."""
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
# fmpy's master holds the inputs: at 1 ms that coupling is unstable (see the README), at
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
    ],
)
def test_documents_validate_against_the_ssp_schemas(ssp_path, entry, xsd):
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


def railvib_cosim_csv(tmp_path, t_end):
    if not RAILVIB.exists():
        pytest.fail(f"{RAILVIB} is missing: `cargo build --release`")
    out = tmp_path / "cosim.csv"
    fmu_dir = TARGET / "fmu"
    subprocess.run(
        [
            str(RAILVIB), "cosim",
            "--vehicle-fmu", str(fmu_dir / "RailVehicle.fmu"),
            "--bridge-fmu", str(fmu_dir / "RailBridge.fmu"),
            "--scheme", "jacobi", "--extrapolation", "none", "--fmpy-compatible",
            "--step", str(H), "--t-end", str(t_end), "--csv", str(out),
        ],
        check=True, capture_output=True, text=True,
    )
    return np.genfromtxt(out, delimiter=",", names=True)


def test_fmpy_simulate_ssp_equals_railvib_cosim(ssp_path, tmp_path):
    t_end = 1.6
    ref = railvib_cosim_csv(tmp_path, t_end)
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
