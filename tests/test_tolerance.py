"""The Monte Carlo tolerance analysis of the accuracy classes (fmu-pack/tolerance.py): every draw
within its class's bounds, draws reproducible from the seed whichever process runs them, the
looser class's screws not better than the tighter class's, and the statistics taken from the
output series agreeing with the FMU's own over every accepted step."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fmu-pack"))
import tolerance  # noqa: E402


def test_every_draw_lies_within_its_class():
    for cls, c in tolerance.CLASSES.items():
        for i in range(200):
            v, dd, (V, p) = tolerance.draw(cls, 3408, i)
            assert v["leadAccuracyClass"] == 0  # the drawn deviations, not the class's worst case
            for m in ("screw", "nut"):
                assert abs(v[f"{m}LeadDeviation"] * 0.3) <= c["v300"]
                assert 0 <= 2 * v[f"{m}LeadErrorAmplitude"] <= c["v2pi"]
                assert 0 <= 2 * v[f"{m}Runout"] <= c["tir"]
                assert 0 <= v[f"{m}LeadErrorPhase"] < 2 * math.pi
            assert 0 <= V <= c["v2pi"] and 0 <= p < 2 * math.pi
            assert len(dd) == tolerance.MAX_ROLLERS and max(abs(x) for x in dd) <= tolerance.ROLLER_DD
    # Signs drawn, not fixed: both signs of the cumulative deviation occur.
    eps = [tolerance.draw("P3", 3408, i)[0]["screwLeadDeviation"] for i in range(50)]
    assert min(eps) < 0 < max(eps)


def test_classes_share_their_random_numbers():
    """Draw k of P5 is draw k of P1 scaled to P5's bounds (common random numbers)."""
    a, dda, ta = tolerance.draw("P1", 7, 3)
    b, ddb, tb = tolerance.draw("P5", 7, 3)
    r = tolerance.CLASSES["P5"]["v300"] / tolerance.CLASSES["P1"]["v300"]
    assert b["screwLeadDeviation"] == pytest.approx(r * a["screwLeadDeviation"], rel=1e-12)
    assert b["nutRunoutPhase"] == a["nutRunoutPhase"] and dda == ddb and tb[1] == ta[1]
    assert tolerance.draw("P1", 8, 3)[0]["screwLeadDeviation"] != a["screwLeadDeviation"]


def test_metrics_of_a_synthetic_series():
    """A drift plus the travel variation over one whole revolution after the ramp, at the phase
    where the variation is orthogonal to the line over the window (cos phi): the dynamic peak to
    peak is the travel variation's V and the RMS V / (2 sqrt 2); the raw peak to peak holds the
    drift. (At other phases the least-squares line takes part of a once-per-revolution term out,
    as the FMU's dynamic TE does.)"""
    t = np.linspace(0, 0.2, 2001)
    phi = 2 * np.pi * 10 * t  # 10 rev/s: the window from 0.1 s is one revolution
    x = 1.5e-3 * phi / (2 * np.pi)
    r = {"time": t, "drive.angle": phi, "rigidPosition": x, "transmissionError": -1e-4 * x,
         "loadSharingFactor": np.ones_like(t), "transmissionErrorPeakToPeak": [0.0],
         "transmissionErrorDynamicPeakToPeak": [0.0], "transmissionErrorDynamicRms": [0.0]}
    m = tolerance.metrics(r, 0.1, (6e-6, math.pi / 2))
    assert m["dyn_p2p"] == pytest.approx(6e-6, rel=1e-3)
    assert m["dyn_rms"] == pytest.approx(6e-6 / (2 * math.sqrt(2)), rel=1e-3)
    # The drift (1e-4 over the window's 1.5 mm of travel) shows in the raw figure, by at most its own size.
    assert 6e-6 * (1 + 1e-3) < m["p2p"] <= 6e-6 + 1e-4 * 1.5e-3
    assert m["series_dyn_p2p"] < 1e-15


@pytest.fixture(scope="module")
def tiny(fmus):
    """Three lumped draws per class of the inverted screw, P1 and P5, on two worker processes."""
    fmu = fmus["InvertedRollerScrew"]
    todo = [(fmu, "InvertedRollerScrew", cls, i, 0, 11) for cls in ("P1", "P5") for i in range(3)]
    return todo, tolerance.run_all(todo, 2)


def test_draws_are_reproducible_from_the_seed(tiny):
    todo, res = tiny
    again = tolerance.run_one(todo[4])  # in this process, after the pool ran it in a worker
    for k in ("p2p", "dyn_p2p", "dyn_rms", "fmu_dyn_p2p", "load_sharing"):
        assert again[k] == res[4][k], k


def test_the_looser_class_is_not_the_better_one(tiny):
    """Draw by draw (common random numbers) and at the median: P5's screw, every error scaled
    up from P1's, has the larger dynamic TE and load-sharing factor."""
    _, res = tiny
    p1 = [r for r in res if r["class"] == "P1"]
    p5 = [r for r in res if r["class"] == "P5"]
    for key in ("dyn_p2p", "fmu_dyn_p2p", "load_sharing"):
        for a, b in zip(p1, p5):
            assert b[key] > a[key], (key, a[key], b[key])
        assert np.median([r[key] for r in p5]) > np.median([r[key] for r in p1])
    # Load sharing is uneven at all: the run-out and the rollers' diameters load them unevenly.
    assert min(r["load_sharing"] for r in res) > 1.01


def test_sampled_statistics_match_the_fmus_own(tiny):
    """The series at 0.1 ms against the FMU's statistic over every accepted step (the same
    least-squares line over the travel): the sampling misses little."""
    _, res = tiny
    for r in res:
        assert abs(r["series_dyn_p2p"] - r["fmu_dyn_p2p"]) <= 0.1 * r["fmu_dyn_p2p"] + 1e-10, r
