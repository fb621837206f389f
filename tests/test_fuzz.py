"""Property test over the parameter space (issue 25): for every FMU a fixed-seed sample of
random parameter sets within the declared ranges (three or four at a time, uniform, sometimes
exactly min, max or 0; tests/fuzz.py), a short default experiment each (cut to 20 ms). Every
run finishes with finite outputs inside the physical envelope, is refused with a message
naming a parameter, or is discarded with its cause and finite outputs; none crashes, hangs or
shows a NaN. Each case runs in a worker process (a crash cannot take the suite down). The
larger sample with the counts per outcome: tests/bench/fuzz.py."""

import pytest
from fmpy import read_model_description

import fuzz
from conftest import FMU_NAMES

CASES = 10
STOP = 0.02
# The sample of each FMU is fixed by its seed (tests/bench/fuzz.py samples others).
SEED = 2025

# The runs of issue 25 that accepted a diverging RK4 before: refused now, naming the step.
ISSUE_CASES = {
    "RollerScrew": [{"solver.method": 1}],
    "InvertedRollerScrew": [{"solver.method": 1}, {"solver.method": 1, "screwRunout": 2e-5,
                                                   "roller[3].pitchDiameterDeviation": 1e-5}],
}


@pytest.fixture
def pool():
    p = fuzz.Pool(timeout=120)
    yield p
    p.close()


@pytest.mark.parametrize("name", FMU_NAMES)
def test_random_parameters_run_or_are_refused_by_name(fmus, pool, name):
    md = read_model_description(fmus[name])
    sample = fuzz.cases(md, CASES, SEED + FMU_NAMES.index(name))
    results = [(params, *pool.run(fmus[name], params, STOP)) for params in sample]
    failed = [f"{outcome}: {params}: {text[:300]}" for params, outcome, text, _ in results
              if outcome not in fuzz.GOOD]
    assert not failed, "\n".join(failed)
    # The sample is not all refusals: most random sets within the ranges run.
    ran = sum(outcome != "refused" for _, outcome, _, _ in results)
    assert ran >= CASES // 2, [(p, o, t[:200]) for p, o, t, _ in results]


@pytest.mark.parametrize("name", sorted(ISSUE_CASES))
def test_rk4_at_its_default_step_is_refused_naming_the_stable_step(fmus, pool, name):
    for params in ISSUE_CASES[name]:
        outcome, text, _ = pool.run(fmus[name], params, STOP)
        assert outcome == "refused", (params, outcome, text)
        assert "solver.fixedStep = 0.00002 s is beyond" in text and "the largest stable step is" in text, text
