"""Seed 002's case matrix (Table 4) on the InvertedRollerScrew FMU: the claims of the paper
that a rigid-kinematics, elastic-thread model must reproduce whatever its vibration content.

The seven cases run once (module fixture, about 3 s in all at the full resolution of
fmu-pack/case_matrix.py: 1e-5 s x 1200/rpm, 10000 points in each steady window). The paper's
TE trends with speed and load are deliberately not asserted: case_matrix.md reports whether
the model reproduces them.
"""

import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fmu-pack"))
import case_matrix as cm  # noqa: E402


# One worker runs the module, so the cases run once under pytest-xdist too.
pytestmark = pytest.mark.xdist_group("case_matrix")


@pytest.fixture(scope="module")
def cases(fmus):
    return cm.run_cases(fmus["InvertedRollerScrew"])


def test_matrix_is_table_4(cases):
    assert [(c["rpm"], c["load_N"]) for c in cases] == cm.CASES
    for c in cases:
        # at least 2000 communication points in the steady window of every case
        assert c["window_points"] >= 2000
        assert c["ramp_s"] == pytest.approx(4 * math.pi / (c["rpm"] * 2 * math.pi / 60))


def test_kinematics_within_2_percent_of_theory(cases):
    for c in cases:
        for key in ("orbit", "spin", "v"):
            assert abs(c[key + "_err"]) < 0.02, (c["rpm"], c["load_N"], key, c[key], c[key + "_theory"])


def test_thread_forces_linear_in_load(cases):
    series = cm.load_series(cases)
    for key in ("F_rs", "F_rn"):
        f = [c[key] for c in series]
        assert f[-1] / f[0] == pytest.approx(4.0, abs=0.4), (key, f)
        slope = f[-1] / cm.LOADS[-1]
        for fi, load in zip(f[1:3], cm.LOADS[1:3]):
            assert fi == pytest.approx(slope * load, rel=0.1), (key, load, fi)


def test_thread_forces_follow_the_flank_statics(cases):
    # Seed 002 has the nut side 6 % above the screw side (3846 / 3625 N); ours differs, and
    # case_matrix.md says so. What our physics must give: the loaded flanks of the two sides
    # are parallel, so with 45 deg flanks they carry the same normal force (to the helix
    # angles' cos(lambda)), and the nut flank's friction, which lies in that flank, is taken
    # by the screw side's back flank (fmu-pack/doc/physics.md, Thread contact kinematics).
    for c in cases:
        key = (c["rpm"], c["load_N"])
        loaded_s, loaded_n = c["F_rs"] - c["F_rs_back"], c["F_rn"] - c["F_rn_back"]
        assert loaded_n == pytest.approx(loaded_s, rel=1e-2), key
        assert c["F_rs_back"] == pytest.approx(c["f_rn"], rel=5e-2), key
        assert c["F_rn_back"] < 1e-3 * loaded_n, key


def test_energy_balance(cases):
    for c in cases:
        assert c["drive_work_J"] > 0
        assert abs(c["energy_residual_J"]) < 1e-4 * c["drive_work_J"], (c["rpm"], c["load_N"], c["energy_residual_J"])


def test_efficiency(cases):
    for c in cases:
        assert 0.5 < c["efficiency"] < 1.0, (c["rpm"], c["load_N"], c["efficiency"])


def test_te_peak_to_peak_bounded(cases):
    for c in cases:
        for key in ("te_p2p_um", "te_fmu_p2p_um"):
            assert 0 < c[key] < 20.0, (c["rpm"], c["load_N"], key, c[key])
