"""The declared ModelStructure is true: every initial unknown that changes when a known
(input or parameter) is perturbed declares that known among its dependencies, and every
output that changes when an input is set after initialization (with no step) declares that
input in <Outputs>. Black-box, through fmpy's FMI 2.0 wrapper.

Every known is perturbed, the 2 x 119 per-thread modification parameters of the two-stage FMU
included. A known that no value in its range could perturb (every candidate refused) is a
dependency the test could not check: the test fails and names it. A known whose declared
range holds a single value (rollerStarts, min = max = 1) counts as checked only if the FMU
refuses the values just outside it: then nothing can change with it."""

import math

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from conftest import FMU_NAMES


def candidates(v):
    """Different legal values for a known, to try in order."""
    if v.type == "Boolean":
        return [not (v.start in ("true", "1", True))]
    lo = float(v.min) if v.min is not None else -math.inf
    hi = float(v.max) if v.max is not None else math.inf
    if v.type == "Integer":
        # Two steps too: solver.method 1 (RK4 at the default fixedStep) is refused at roller
        # level, naming its stable step; 2 is accepted.
        x = int(v.start)
        return [y for y in (x + 1, x - 1, x + 2, x - 2) if lo <= y <= hi]
    x = float(v.start)
    ys = (x * 1.01, x * 0.99) if x != 0 else (1e-6, -1e-6)
    return [y for y in ys if lo <= y <= hi]


class Runner:
    def __init__(self, path):
        self.md = read_model_description(path)
        self.slave = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=extract(path),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName="structure",
        )
        self.slave.instantiate()
        self.by_name = {v.name: v for v in self.md.modelVariables}

    def set(self, v, x):
        s = self.slave
        {"Real": s.setReal, "Integer": s.setInteger, "Boolean": s.setBoolean}[v.type]([v.valueReference], [x])

    def get(self, variables):
        out = []
        for v in variables:
            f = {"Real": self.slave.getReal, "Integer": self.slave.getInteger, "Boolean": self.slave.getBoolean}[v.type]
            out.append(float(f([v.valueReference])[0]))
        return np.array(out)

    def initial(self, values, unknowns):
        self.slave.reset()  # also leaves the error state of a refused value
        self.slave.setupExperiment(startTime=0.0)
        for name, x in values.items():
            self.set(self.by_name[name], x)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        return self.get(unknowns)


def changed(a, b):
    return ~np.isclose(a, b, rtol=1e-12, atol=0.0)


def outside(v):
    """The values just outside a known's declared range (for a known fixed by its range)."""
    if v.type == "Boolean":
        return []
    out = []
    if v.min is not None:
        out.append(int(v.min) - 1 if v.type == "Integer" else float(v.min) - max(abs(float(v.min)), 1.0) * 1e-3)
    if v.max is not None:
        out.append(int(v.max) + 1 if v.type == "Integer" else float(v.max) + max(abs(float(v.max)), 1.0) * 1e-3)
    return out


# At the start of a ramp drive and load are zero, which hides what depends on them: the
# second configuration starts at full load (and perturbs ramp.duration from zero).
CONFIGS = {"ramped": {}, "no_ramp": {"ramp.duration": 0.0}}


@pytest.mark.parametrize("config", list(CONFIGS))
@pytest.mark.parametrize("name", FMU_NAMES)
def test_initial_unknown_dependencies_are_complete(fmus, name, config):
    r = Runner(fmus[name])
    if any(k not in r.by_name for k in CONFIGS[config]):
        pytest.skip(f"{name} has no {', '.join(CONFIGS[config])}: the configuration is the first one")
    config = CONFIGS[config]
    unknowns = [u.variable for u in r.md.initialUnknowns]
    declared = {u.variable.name: {d.name for d in (u.dependencies or [])} for u in r.md.initialUnknowns}
    knowns = [v for v in r.md.modelVariables if v.causality in ("input", "parameter")]
    known_names = {k.name for k in knowns}
    # A declared dependency on anything but a known cannot be checked by perturbing knowns.
    unchecked = sorted(
        f"{u} declares {d}, which is not an input or parameter"
        for u, ds in declared.items()
        for d in ds
        if d not in known_names
    )
    missing = []
    base = r.initial(config, unknowns)
    for k in knowns:
        if k.name in config:
            continue
        values = None
        tried = candidates(k)
        for x in tried:
            try:
                values = r.initial({**config, k.name: x}, unknowns)
                break
            except Exception:
                continue  # that value makes the design inconsistent: try the other
        if values is None and not tried:
            # Fixed by its declared range: checked if the FMU refuses every value outside it
            # (an accepted one perturbs it like any other value).
            for x in outside(k):
                try:
                    values = r.initial({**config, k.name: x}, unknowns)
                    break
                except Exception:
                    continue
            if values is None and outside(k):
                continue
        if values is None:
            unchecked.append(
                f"{k.name}: no value perturbs it (tried {tried or outside(k)}, all refused); "
                f"the dependencies of the initial unknowns on it are unchecked"
            )
            continue
        for u, c in zip(unknowns, changed(base, values)):
            if c and k.name not in declared[u.name]:
                missing.append(f"{u.name} depends on {k.name} (config {config})")
    problems = [f"unchecked: {m}" for m in unchecked] + missing
    assert not problems, f"{len(unchecked)} unchecked, {len(missing)} missing:\n" + "\n".join(problems[:60])


@pytest.mark.parametrize("name", FMU_NAMES)
def test_output_feedthrough_is_declared(fmus, name):
    r = Runner(fmus[name])
    outputs = [u.variable for u in r.md.outputs]
    declared = {u.variable.name: {d.name for d in (u.dependencies or [])} for u in r.md.outputs}
    inputs = [v for v in r.md.modelVariables if v.causality == "input"]
    missing = []
    start = {"ramp.duration": 0.0} if "ramp.duration" in r.by_name else {}
    base = r.initial(start, outputs)
    for i in inputs:
        r.initial(start, outputs)
        # Set the input after initialization, read the outputs without a step.
        r.set(i, float(i.start) * 1.01 + 1.0)
        after = r.get(outputs)
        for o, c in zip(outputs, changed(base, after)):
            if c and i.name not in declared[o.name]:
                missing.append(f"{o.name} feeds through from {i.name}")
    assert not missing, "\n".join(missing)
