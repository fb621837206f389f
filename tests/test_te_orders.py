"""The transmission-error orders (spectrum.rs) are those of the dynamic, detrended TE already.

spectrum.rs takes out the least-squares line of the TE over the drive angle, detrend.rs (the
dynamic TE outputs) the line over the travel `rigidPosition`. The rigid travel is an affine
function of the drive angle, and both fits weigh the same accepted steps by dphi and |dx|, which
are proportional: the two lines are the same, so the orders need no outputs of their own. Checked
here on the FMUs: the travel is affine in the angle, and a cumulative lead deviation that moves
the drift by about a micrometre leaves every order within a nanometre, where a windowed DFT of
the TE with only its mean taken out leaks a sizeable fraction of the drift into order 1."""

import numpy as np
import pytest
from fmpy import simulate_fmu

ORDERS = ["transmissionErrorDriveOrder", "transmissionErrorOrbitOrder", "transmissionErrorRollerPassOrder",
          "transmissionErrorSpinOrder", "transmissionErrorMeshOrder", "transmissionErrorEngagementOrder"]
OUT = ORDERS + ["transmissionErrorDrift", "transmissionError", "drive.angle", "rigidPosition"]
# The member the rollers travel along: its cumulative deviation drifts the TE (physics.md, Lead errors).
DEVIATION = {"InvertedRollerScrew": "nutLeadDeviation", "RollerScrew": "screwLeadDeviation"}
RAMP = 0.1  # both defaults ramp over their first drive revolution, 0.1 s


@pytest.mark.parametrize("model", [0, 1])
@pytest.mark.parametrize("name", list(DEVIATION))
def test_a_drift_leaves_the_orders_alone(fmus, name, model):
    runs = {eps: simulate_fmu(fmus[name], start_values={"dynamics.model": model, DEVIATION[name]: eps},
                              output_interval=1e-4, output=OUT) for eps in (0.0, 1e-4)}
    for r in runs.values():
        x, phi = r["rigidPosition"], r["drive.angle"]
        line = np.polyval(np.polyfit(phi, x, 1), phi)
        assert np.abs(x - line).max() <= 1e-12 * np.ptp(x)
    drift = abs(runs[1e-4]["transmissionErrorDrift"][-1] - runs[0.0]["transmissionErrorDrift"][-1])
    assert drift > 0.5e-6, drift  # the deviation moved the drift by 1e-4 times the window's travel
    for o in ORDERS:
        change = abs(runs[1e-4][o][-1] - runs[0.0][o][-1])
        assert change < 1e-3 * drift, (o, change, drift)
    # Without the line (the mean only) the drift leaks into order 1: far more than the bound above.
    r = runs[1e-4]
    w = r["time"] >= RAMP
    e, phi = r["transmissionError"][w], r["drive.angle"][w]
    e = e - np.trapezoid(e, phi) / np.ptp(phi)
    leak = 2 * abs(np.trapezoid(e * np.exp(-1j * phi), phi)) / np.ptp(phi)
    assert leak > 0.05 * abs(r["transmissionErrorDrift"][-1]), leak
