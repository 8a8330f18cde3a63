"""Shared set-up of the Python API tests (run by ctest with PYTHONPATH=build/python, UAVP_BIN, UAVP_SOURCE_DIR;
by hand: PYTHONPATH=build/python /usr/bin/python3 -m pytest tests/python)."""
import os
import pathlib
import subprocess

import pytest

up = pytest.importorskip("uavpursuit", reason="the module is not built (PYTHONPATH=build/python)")

SOURCE_DIR = pathlib.Path(os.environ.get("UAVP_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))


def scenario_path(name):
    return str(SOURCE_DIR / "scenarios" / f"{name}.yaml")


@pytest.fixture(scope="session")
def uavp_bin():
    b = os.environ.get("UAVP_BIN") or str(SOURCE_DIR / "build" / "uavpursuit")
    if not os.path.exists(b):
        pytest.skip(f"the uavpursuit binary is not at {b} (set UAVP_BIN)")
    return b


def run_cli(uavp_bin, *args, expect=0):
    r = subprocess.run([uavp_bin, *args], capture_output=True, text=True, cwd=SOURCE_DIR, timeout=300)
    assert r.returncode == expect, f"{args}: exit {r.returncode}\n{r.stdout}\n{r.stderr}"
    return r


def policy_file(scenario, algo):
    p = SOURCE_DIR / "models" / scenario / algo / "policy.pt"
    if not up.have_torch:
        pytest.skip("built without LibTorch: no policy files")
    return str(p)
