"""Shared fixtures: where the built FMUs are (the test command builds them first)."""

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FMU_NAMES = ["RollerScrew", "InvertedRollerScrew", "TwoStageRollerScrew"]


def fmu_dir() -> Path:
    return Path(os.environ.get("FMU_DIR", ROOT / "dist"))


@pytest.fixture(scope="session")
def fmus():
    d = fmu_dir()
    paths = {n: d / f"{n}.fmu" for n in FMU_NAMES}
    missing = [str(p) for p in paths.values() if not p.exists()]
    if missing:
        pytest.fail(f"FMUs not built: {missing}; run `cargo run --release -p fmu-pack -- dist` first")
    return {n: str(p) for n, p in paths.items()}
