"""The three FMUs through a second, independent importer: the `fmi` crate from crates.io.

tests/fmi-crate-importer is a standalone cargo project (not in the workspace) that parses
modelDescription.xml with the fmi crate's strict FMI 2.0 schema, checks the description
(fmiVersion, CoSimulation modelIdentifier vs binaries/linux64, ModelStructure/Outputs, units),
runs the default experiment through the crate's Co-Simulation API reading every Real output
each step, and checks one physics figure per FMU. It catches what fmpy tolerates.

Building it needs Debian's libclang-dev (bindgen of the fmi crate); tests/run.sh installs it.
"""

import os
import re
import shutil
import subprocess
import time
from pathlib import Path

import pytest

from conftest import FMU_NAMES, say

ROOT = Path(__file__).resolve().parents[1]
IMPORTER = ROOT / "tests" / "fmi-crate-importer"
BUILD_TIMEOUT = 20 * 60  # first build compiles the fmi crate and bindgen: 1.5 min on 2 cores
RUN_TIMEOUT = 5 * 60


def _tail(text: str, n: int = 60) -> str:
    return "\n".join(text.splitlines()[-n:])


@pytest.fixture(scope="module")
def fmu_paths(fmus):
    return [Path(fmus[n]) for n in FMU_NAMES]


@pytest.fixture(scope="module")
def importer(pytestconfig):
    """Build the importer once (module scope: this is its only user) and return its path."""
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.skip("cargo is not on PATH: the fmi crate importer is a Rust program")
    # Pin the target dir so the binary is where we look, whatever CARGO_TARGET_DIR or
    # build.target-dir say elsewhere.
    target = IMPORTER / "target"
    env = dict(os.environ, CARGO_TARGET_DIR=str(target))
    # tests/run.sh starts this build in the background; here cargo waits for it to end, up to
    # a few minutes on a first run.
    say(pytestconfig, "  test_fmi_crate: building the fmi crate importer (cargo build; a first build takes "
                      "minutes, log of tests/run.sh's build: target/fmi-crate-importer-build.log)")
    t0 = time.monotonic()
    try:
        r = subprocess.run(
            # The dev profile: it builds in about two thirds of the release build's time, and
            # the importer only calls into the FMUs' (release) binaries.
            [cargo, "build", "--manifest-path", str(IMPORTER / "Cargo.toml")],
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
            timeout=BUILD_TIMEOUT,
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"building the fmi crate importer took over {BUILD_TIMEOUT} s")
    if r.returncode != 0:
        hint = ""
        if "libclang" in r.stderr:
            hint = "\nbindgen needs libclang: apt-get install libclang-dev (tests/run.sh does)"
        pytest.fail(f"building the fmi crate importer failed:\n{_tail(r.stderr)}{hint}")
    say(pytestconfig, f"  test_fmi_crate: the importer is built ({time.monotonic() - t0:.0f} s)")
    exe = target / "debug" / "fmi-crate-importer"
    assert exe.is_file(), f"cargo build succeeded but {exe} is missing"
    return exe


def test_fmi_crate_imports_and_simulates_every_fmu(fmu_paths, importer):
    r = subprocess.run(
        [str(importer), *map(str, fmu_paths)],
        capture_output=True,
        text=True,
        timeout=RUN_TIMEOUT,
    )
    report = f"stdout:\n{r.stdout}\nstderr:\n{_tail(r.stderr)}"
    assert r.returncode == 0, f"the fmi crate importer found problems (exit {r.returncode})\n{report}"
    ok = [m for m in map(re.compile(r"^ok (\S+) (\d+) steps$").match, r.stdout.splitlines()) if m]
    assert [m.group(1) for m in ok] == FMU_NAMES, report
    assert all(int(m.group(2)) > 0 for m in ok), report
