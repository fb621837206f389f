"""Regression against the committed reference trajectories tests/reference/<id>_ref.csv (made
by tests/reference/make_reference.py, which says how): a fresh run of each default experiment
must reproduce them within the tolerances below, with exactly the reference's columns.

Tolerances, per column, |new - ref| <= rtol |ref| + atol:
- kinematic quantities computed in closed form from time and the ramp (drive.angle,
  drive.speed, ramp.factor, rigidPosition): rtol 1e-9, atol 1e-9 x scale;
- contact-event quantities (gear, journal and friction forces, transmissionErrorPeakToPeak):
  they switch with the backlash, the clearance and stick-slip, rtol 0.03, atol 0.03 x scale
  with scale = max |ref|;
- everything else (positions, speeds, torques, thread and contact forces, stresses, stiffness,
  deflection, transmission error and its statistics, energies, efficiency, safety factors):
  rtol 3e-4, atol 3e-4 x scale with scale = median |ref| (the safety factors' cap of 1e6 at
  no load must not set an absolute tolerance).
Why these: a relative change of 1e-12 in load.force or drive.speedCommand, a stand-in for
round-off differences between platforms (the adaptive integrator's step decisions amplify
both alike), moved the smooth quantities by up to 4e-5 of their scale (two-stage stage 2
contact forces) and the contact-event forces by up to 1.3e-2 (stage2.gearForceRight); with
these tolerances such runs (load.force and drive.speedCommand x (1 + 1e-12), load.mass x
(1 + 1e-9)) used at most 0.41 of the allowance (stage2.gearForceRight), the single-stage FMUs
at most 0.007. A change of 10 % in any one column fails
(test_a_10_percent_change_in_any_column_fails).
Measured again when the roller screws' files were regenerated (2026-12-25, see
make_reference.py): the same perturbations now move the roller screws' friction,
sliding-speed and transmission-error-order columns beyond these tolerances (up to about 360
times the allowance, tests/bench/reference_margin.py), so for those columns the test guards
the same build on the same platform, not round-off, until their tolerances are set anew.
"""

import re
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from conftest import FMU_NAMES

sys.path.insert(0, str(Path(__file__).resolve().parent / "reference"))
import make_reference as mr  # noqa: E402

KINEMATIC = re.compile(r"^(drive\.angle|drive\.speed|ramp\.factor|rigidPosition)$")
CONTACT = re.compile(r"(gearForce|journalForce|FrictionForce)(Left|Right)?$|^transmissionErrorPeakToPeak$")


def tolerance(name, ref):
    a = np.abs(ref)
    if KINEMATIC.search(name):
        return 1e-9, 1e-9 * a.max()
    if CONTACT.search(name):
        return 0.03, 0.03 * a.max()
    return 3e-4, 3e-4 * np.median(a)


def deviations(header, ref, new):
    """Columns (besides time) out of tolerance: name -> worst |new - ref| / (rtol |ref| + atol)."""
    bad = {}
    for j, name in enumerate(header[1:], start=1):
        rtol, atol = tolerance(name, ref[:, j])
        bound = rtol * np.abs(ref[:, j]) + atol
        err = np.abs(new[:, j] - ref[:, j])
        if name == "excitationPhase":
            # A phase in [0, 2 pi): a hair below 2 pi and a hair above 0 are the same phase.
            err = np.minimum(err, 2 * np.pi - err)
        with np.errstate(divide="ignore", invalid="ignore"):
            worst = np.max(np.where(bound > 0, err / bound, np.where(err > 0, np.inf, 0.0)))
        if not worst <= 1.0:
            bad[name] = float(worst)
    return bad


@pytest.fixture(scope="module", params=FMU_NAMES)
def reference(request):
    name = request.param
    path = mr.reference_path(name)
    assert path.is_file(), f"{path} is missing: run tests/reference/make_reference.py"
    header, data = mr.read(path)
    return name, header, data


def test_reference_columns_are_the_current_outputs(fmus, reference):
    name, header, _ = reference
    expected = ["time"] + mr.columns(read_model_description(fmus[name]))
    assert header == expected, (
        f"{name}_ref.csv columns differ from the FMU's outputs: "
        f"only in the CSV {sorted(set(header) - set(expected))}, "
        f"only in the FMU {sorted(set(expected) - set(header))}"
        + ("" if set(header) != set(expected) else " (order differs)")
    )


def test_fresh_run_reproduces_the_reference(fmus, reference):
    name, header, ref = reference
    cols, r = mr.simulate(fmus[name], name)
    assert ["time"] + cols == header, "column set differs: see test_reference_columns_are_the_current_outputs"
    new = np.column_stack([r[c].astype(float) for c in header])
    assert new.shape == ref.shape, (new.shape, ref.shape)
    assert np.max(np.abs(new[:, 0] - ref[:, 0])) <= 1e-12, "communication points differ"
    bad = deviations(header, ref, new)
    assert not bad, f"{name}: out of tolerance (worst error / allowed): {bad}"


def test_a_10_percent_change_in_any_column_fails(reference):
    # The tolerances must not hide a silent 10 % change of any quantity.
    name, header, ref = reference
    missed = []
    for j, col in enumerate(header[1:], start=1):
        changed = ref.copy()
        if np.any(ref[:, j]):
            changed[:, j] *= 1.1
        else:
            # A column that is zero throughout (the back flank of a side that never touches):
            # 10 % of it is nothing, and any value at all must fail.
            changed[:, j] += 1e-9
        if col not in deviations(header, ref, changed):
            missed.append(col)
    assert not missed, f"{name}: a 10 % change passes in {missed}"
