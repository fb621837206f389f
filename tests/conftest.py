"""Shared fixtures: where the built FMUs are. tests/run.sh builds them into target/test-fmus
(not dist/, which fmu-pack/run-experiments.sh fills with the documented FMUs); FMU_DIR points
elsewhere, e.g. FMU_DIR=dist to test the FMUs with their plots."""

import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# Every FMU, from the same source as the library's registry (build.rs): one table per
# modelDescription/*.xml but common.xml, in file-name order.
FMU_NAMES = sorted(p.stem for p in (ROOT / "modelDescription").glob("*.xml") if p.stem != "common")


def _mechanism(name: str) -> str:
    m = re.search(r'mechanism="([^"]*)"', (ROOT / "modelDescription" / f"{name}.xml").read_text())
    return m.group(1) if m else ""


# The roller screw FMUs (drive and load ports, threads, rollers). The companion FMUs (the
# non-dimensional gear pair, the servo motor, the controller, the load profile) are covered by
# the tests of the FMI contract with the others, and each by test files of its own.
ROLLER_MECHANISMS = ("standard", "inverted", "two-stage")
ROLLER_SCREWS = [n for n in FMU_NAMES if _mechanism(n) in ROLLER_MECHANISMS]


def fmu_dir() -> Path:
    # Absolute, so that a relative FMU_DIR holds in child processes run in other folders.
    return Path(os.environ.get("FMU_DIR", ROOT / "target" / "test-fmus")).resolve()


@pytest.fixture(scope="session")
def fmus():
    d = fmu_dir()
    paths = {n: d / f"{n}.fmu" for n in FMU_NAMES}
    missing = [str(p) for p in paths.values() if not p.exists()]
    if missing:
        pytest.fail(
            f"FMUs not built: {missing}; run `cargo run --release -p fmu-pack -- target/test-fmus` "
            "first (tests/run.sh does), or point FMU_DIR at the folder holding them"
        )
    return {n: str(p) for n, p in paths.items()}


# tests/run.sh prints, every 50 s, the tests still running (a module fixture can run for a
# minute or two before its first test reports): each worker names its current test in a file
# of PYTEST_RUNNING_DIR.
_RUNNING = os.environ.get("PYTEST_RUNNING_DIR")


def _running_file() -> Path:
    return Path(_RUNNING) / os.environ.get("PYTEST_XDIST_WORKER", "main")


def pytest_runtest_logstart(nodeid, location):
    if _RUNNING and "PYTEST_XDIST_WORKER" in os.environ:
        _running_file().write_text(nodeid + "\n")


def pytest_runtest_logfinish(nodeid, location):
    if _RUNNING and "PYTEST_XDIST_WORKER" in os.environ:
        _running_file().unlink(missing_ok=True)


def say(config, text: str) -> None:
    """A line on the terminal now, past pytest's capture (also from an xdist worker, whose
    stderr is the terminal's): for set-ups that take minutes."""
    import sys

    capman = config.pluginmanager.getplugin("capturemanager")
    with capman.global_and_fixture_disabled():
        sys.stderr.write(text + "\n")
        sys.stderr.flush()
