"""The catalogue figures of the validation page (fmu-pack/catalogue.py), from the FMUs' default
experiments: the relations a catalogue's figures obey, which the page's table relies on."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fmu-pack"))
import catalogue  # noqa: E402


@pytest.mark.parametrize("name", catalogue.DESIGNS)
def test_catalogue_figures_of_the_defaults(fmus, name):
    f = catalogue.figures(fmus[name])
    ca, c0a, cap = f["rating.dynamicLoad"], f["rating.basicStaticLoad"], f["rating.staticLoad"]
    # The standards' static rating lies above the dynamic one, the model's own static capacity
    # (uneven shares over the threads) below the standards' equal-share rating.
    assert c0a > ca and cap < c0a, (ca, c0a, cap)
    # A hardening contact: at the load the secant stiffness lies below the tangent one, and the
    # long member in series makes the stage softer than its threads.
    assert f["axialSecantStiffness"] < f["axialStiffness"] and f["stageStiffness"] < f["axialStiffness"]
    # The life at the constant load from C_a, and the FMU's own at its cubic mean load (the
    # ramp included, so a lower mean load and a longer life).
    load = abs(f["load.force"])
    assert f["life_at_load_rev"] == pytest.approx((ca / load) ** 3 * 1e6, rel=1e-12)
    assert f["rating.meanLoad"] < load and f["rating.life"] > f["life_at_load_rev"]
    assert f["rating.life"] == pytest.approx((ca / f["rating.meanLoad"]) ** 3 * 1e6, rel=1e-6)
    md = catalogue.markdown({d: f for d in catalogue.DESIGNS})
    assert f"{ca / 1e3:.1f}" in md and "C<sub>0a</sub> / C<sub>a</sub>" in md
