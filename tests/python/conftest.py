"""Shared fixtures: where the built FMU and the railvib CLI are."""
import json
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU = ROOT / "target" / "fmu" / "RailVehicle.fmu"
RAILVIB = ROOT / "target" / "release" / "railvib"


@pytest.fixture(scope="session")
def fmu_path():
    if not FMU.exists():
        pytest.fail(f"{FMU} is missing: build it first with `cargo run --release -p fmu-build`")
    return str(FMU)


def railvib_json(*args):
    """Runs the railvib CLI (the Rust library's frequency-domain side) and parses its JSON."""
    if not RAILVIB.exists():
        pytest.fail(f"{RAILVIB} is missing: `cargo build --release`")
    out = subprocess.run([str(RAILVIB), *args, "--json"], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


@pytest.fixture(scope="session")
def railvib():
    return railvib_json


def pytest_addoption(parser):
    """Options of the regression kit (tests/python/test_regression.py); the other tests ignore them."""
    group = parser.getgroup("railvib regression kit")
    group.addoption("--fmu", action="append", default=[], metavar="PATH",
                    help="an FMU to test against the cross-check bundles (repeatable; default: "
                         "target/fmu/RailVehicle.fmu and RailBridge.fmu and their FMI 3.0 editions)")
    group.addoption("--bundles", default=str(ROOT / "target" / "cross-check"), metavar="DIR",
                    help="the cross-check bundles (.venv/bin/python python/railvib_crosscheck.py DIR)")
    group.addoption("--plots", default=str(ROOT / "target" / "regression-plots"), metavar="DIR",
                    help="where a failing comparison writes its plot of result, reference and band")
    group.addoption("--band", choices=("strict", "fmpy"), default="strict",
                    help="strict (default): each bundle's reference ± its stated error plus the FMU's "
                         "discretisation error at the bundle's step; fmpy: fmpy.util.validate_signal's "
                         "cross-check band, 3 samples × 1 %% of the range")
    group.addoption("--set", action="append", default=[], metavar="NAME=VALUE", dest="kit_set",
                    help="a start value for every bundle whose FMU has that variable (repeatable), "
                         "run against the bundles' unchanged references: what a build with that "
                         "default would give (a deliberately changed FMU, e.g. to see the kit fail)")
