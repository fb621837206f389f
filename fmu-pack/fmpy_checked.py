"""fmpy's simulate_fmu, for the project's scripts, with a Discard that surfaces.

When an FMU returns fmi2Discard (a step it cannot take: the stroke's end, a work or wall-clock
limit, the contact law's pressure limit) and reports fmi2Terminated, fmpy's `simulate_fmu`
stops there and returns the result so far, with no exception: only the FMU's log line says so.
`simulate_fmu` here raises `FmuDiscard` instead, naming the time reached, and prints a line
every 30 s of a long simulation; `write_csv` writes a result with the unit of each variable in
its column header.
"""

import csv
import time
from pathlib import Path

from fmpy import read_model_description
from fmpy import simulate_fmu as _simulate_fmu


class FmuDiscard(RuntimeError):
    """The simulation ended before its stop time: the FMU discarded a step."""

    def __init__(self, fmu, reached, stop):
        self.reached, self.stop = reached, stop
        super().__init__(
            f"{Path(str(fmu)).stem}: the simulation ended at t = {reached:.9g} s of {stop:.9g} s: the FMU "
            f"returned fmi2Discard (its message is in the log above); the result is truncated")


def simulate_fmu(filename, stop_time=None, **kw):
    """fmpy.simulate_fmu(filename, stop_time=..., **kw), raising FmuDiscard when the result
    ends before the stop time (the model description's default experiment if not given)."""
    if stop_time is None:
        stop_time = float(read_model_description(str(filename)).defaultExperiment.stopTime)
    if "step_finished" not in kw:
        kw["step_finished"] = _heartbeat(Path(str(filename)).stem, stop_time)
    r = _simulate_fmu(str(filename), stop_time=stop_time, **kw)
    reached = float(r["time"][-1])
    # fmpy lands on the stop time to rounding; a discard ends a communication step or more before.
    if reached < stop_time - 1e-9 * max(1.0, abs(stop_time)):
        raise FmuDiscard(filename, reached, stop_time)
    return r


def _heartbeat(name, stop, every=30.0):
    """fmpy's step_finished callback: a line every `every` s of wall time while one simulation
    runs (a roller-level case can take minutes), so that no minute passes without output."""
    t0 = last = time.monotonic()

    def step_finished(t, recorder):
        nonlocal last
        now = time.monotonic()
        if now - last >= every:
            last = now
            print(f"    ... {name}: t = {t:.4g} s of {stop:g} s ({now - t0:.0f} s)", flush=True)
        return True

    return step_finished


def units(md):
    """{variable name: unit} of a model description (the variable's or its declared type's)."""
    out = {}
    for v in md.modelVariables:
        u = v.unit or (v.declaredType.unit if v.declaredType is not None else None)
        if u:
            out[v.name] = u
    return out


def write_csv(path, r, md, time_header="time [s]"):
    """The result `r` as CSV, each column headed "name [unit]" (no bracket for a variable
    without a unit, such as a count, a flag or a non-dimensional quantity)."""
    u = units(md)
    names = r.dtype.names
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([time_header if n == "time" else f"{n} [{u[n]}]" if n in u else n for n in names])
        for row in r:
            w.writerow([repr(float(x)) if isinstance(x, float) else x for x in row.tolist()])
