"""The accuracy case: one stated, realistic manufacturing quality used by the transmission-error
budget (te_budget.py) and the case matrix (case_matrix.py). Every parameter is documented in the
FMUs' variable tables and in fmu-pack/doc/physics.md.

- screw and nut lead errors of ISO 3408-3 class P3 (leadAccuracyClass = 3: 12 um per 300 mm
  cumulative, negative: the sign that adds to the compliance drift under the resisting load,
  the worst case over signs; 6 um once-per-revolution peak to peak);
- radial run-out of screw and nut thread of 10 um total indicated run-out (eccentricity 5 um,
  P3-like after the ball screw tables cited in references.md), both at phase 0;
- the rollers' pitch diameters spread evenly from -2 to +2 um (our assumption for a matched
  roller set: no standard tolerance is at hand);
- synchronizing gears of ISO 1328-1 grade 5.
"""

TEXT = ("screw and nut lead errors of ISO 3408-3 class P3 (12 µm per 300 mm cumulative, short of nominal: "
        "the sign that adds to the compliance drift under the resisting load; 6 µm "
        "once-per-revolution peak to peak), 10 µm total indicated radial run-out of screw and nut "
        "(eccentricity 5 µm each, phase 0), the rollers' pitch diameters spread evenly from −2 to +2 µm, "
        "ISO 1328-1 grade 5 gears")

# (label, stage parameters, per-roller parameters) of each manufacturing error alone
LEAD = {"leadAccuracyClass": 3}
RUNOUT = {"screwRunout": 5e-6, "nutRunout": 5e-6}
GEARS = {"gearAccuracyGrade": 5}


def roller_spread(rollers, prefix=""):
    """Pitch-diameter deviations from -2 to +2 um over the rollers (1-based outputs)."""
    n = max(rollers, 2)
    return {f"{prefix}roller[{k}].pitchDiameterDeviation": -2e-6 + 4e-6 * (k - 1) / (n - 1)
            for k in range(1, rollers + 1)}


def stage(values, prefix=""):
    return {prefix + k: v for k, v in values.items()}


def case(rollers, prefix=""):
    """Start values of the whole accuracy case for a stage with `rollers` rollers; `prefix` is
    the stage's name prefix ("stage1." in the two-stage FMU)."""
    return {**stage(LEAD, prefix), **stage(RUNOUT, prefix), **stage(GEARS, prefix),
            **roller_spread(rollers, prefix)}


def sources(rollers):
    """Each manufacturing error alone: (label, start values)."""
    return [("lead errors, ISO 3408-3 P3", stage(LEAD)),
            ("run-out 10 µm TIR, screw and nut", stage(RUNOUT)),
            ("roller pitch diameters ±2 µm", roller_spread(rollers)),
            ("gears ISO 1328-1 grade 5", stage(GEARS))]
