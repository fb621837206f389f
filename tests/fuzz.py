"""Parameter-space fuzz of the FMUs (issue 25), shared by the property test
(tests/test_fuzz.py) and the benchmark (tests/bench/fuzz.py).

A case is a random parameter set within the declared ranges: three or four parameters or
inputs at a time, each uniform in [min, max], sometimes exactly min, max or 0 (where declared
and inside the range); a side without a declared bound is sampled within a decade of the
start value. Each case runs a short experiment (the default experiment's step size, the stop
time cut to `stop`) in a worker process, through fmpy's FMU2Slave, and ends in one outcome:

- ok: every step completed, every output finite and inside the physical envelope;
- refused: fmi2SetXXX or fmi2ExitInitializationMode answered fmi2Error with a message naming
  a variable of the FMU;
- discarded: a step ended in fmi2Discard with a message, the outputs at the FMU's last
  successful time finite and inside the envelope;

and the failures the property test forbids: refused-unnamed (an error whose message names no
variable), nan (a non-finite output, at any step or after a discard), envelope (an output
outside the physical envelope), step-error (fmi2Error or worse from fmi2DoStep), crash (the
worker process died), hang (no answer within the timeout).
"""

import math
import multiprocessing as mp
import random
import re
import time
from ctypes import byref

GOOD = ("ok", "refused", "discarded")
BAD = ("refused-unnamed", "nan", "envelope", "step-error", "crash", "hang")


def candidates(md):
    """The variables a user sets: parameters and inputs (not constants, not calculated)."""
    return [v for v in md.modelVariables
            if v.causality in ("parameter", "input") and v.variability != "constant"
            and v.type in ("Real", "Integer", "Boolean", "Enumeration")]


def _bound(x):
    return None if x in (None, "") else float(x)


def sample_value(v, rng):
    """One value of variable v within its declared range."""
    if v.type == "Boolean":
        return rng.random() < 0.5
    lo, hi = _bound(v.min), _bound(v.max)
    start = float(v.start) if v.start not in (None, "") else 0.0
    r = rng.random()
    if r < 0.12 and lo is not None:
        x = lo
    elif r < 0.24 and hi is not None:
        x = hi
    elif r < 0.32 and (lo is None or lo <= 0) and (hi is None or hi >= 0):
        x = 0.0
    elif lo is not None and hi is not None:
        x = rng.uniform(lo, hi)
    else:
        # An open side: within a decade of the start value (of 1 where it is 0), its sign kept.
        scale = abs(start) if start != 0 else 1.0
        sign = -1.0 if start < 0 else 1.0
        if start == 0 and lo is None and rng.random() < 0.5:
            sign = -1.0
        x = sign * scale * 10 ** rng.uniform(-1, 1)
        if lo is not None:
            x = max(x, lo)
        if hi is not None:
            x = min(x, hi)
    if v.type in ("Integer", "Enumeration"):
        x = int(math.floor(x)) if lo is None or x > lo else int(lo)
        if hi is not None:
            x = min(x, int(hi))
    return x


def cases(md, n, seed):
    """n parameter sets for the FMU of model description md, from `seed`."""
    rng = random.Random(seed)
    pool = candidates(md)
    out = []
    for _ in range(n):
        k = rng.choice((3, 4))
        chosen = rng.sample(pool, k)
        out.append({v.name: sample_value(v, rng) for v in chosen})
    return out


def envelope(values):
    """The first output outside the physical envelope, or None. Roller screws: the load
    within its stroke plus the stroke's length at each end, the drive within ten times the
    larger of the critical speed and the commanded speed (the bounds the FMUs check on every
    step, physics scale.rs); the other FMUs: finite outputs only."""
    if "stroke.length" in values and "stroke.remainingForward" in values:
        length = values["stroke.length"]
        for side in ("stroke.remainingForward", "stroke.remainingBackward"):
            if values[side] < -max(length, 1e-3) * 1.000001:
                return f"{side} = {values[side]} beyond the stroke of {length} m"
        crit = values.get("speed.criticalSpeed", math.inf)
        bound = 10 * max(crit, abs(values.get("drive.speedCommand", 0.0)))
        if abs(values.get("drive.speed", 0.0)) > bound * 1.000001:
            return f"drive.speed = {values['drive.speed']} beyond {bound}"
    return None


class _Runner:
    """The worker's side: FMUs extracted once, one case at a time."""

    def __init__(self):
        from fmpy import read_model_description, extract
        self.read, self.extract = read_model_description, extract
        self.fmus = {}
        self.messages = []
        from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, \
            fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
        from fmpy import calloc, free

        def logger(env, name, status, category, message):
            self.messages.append((status, message.decode("utf-8", "replace")))

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            from fmpy.logging import addLoggerProxy
            addLoggerProxy(byref(cb))
        except Exception:
            pass
        # Kept alive for the process's life (fmpy's proxy holds the last logger globally).
        self.callbacks, self._logger = cb, logger

    def fmu(self, path):
        if path not in self.fmus:
            md = self.read(path)
            self.fmus[path] = (md, self.extract(path))
        return self.fmus[path]

    def run(self, path, params, stop):
        from fmpy.fmi2 import FMU2Slave
        md, d = self.fmu(path)
        bases = {re.sub(r"\[\d+\]$", "", v.name) for v in md.modelVariables}
        by_name = {v.name: v for v in md.modelVariables}
        outputs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
        watch = [by_name[n] for n in ("stroke.length", "speed.criticalSpeed", "drive.speedCommand")
                 if n in by_name]
        exp = md.defaultExperiment
        step = float(exp.stepSize)
        stop = min(float(exp.stopTime), stop)
        self.messages.clear()
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=d,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fuzz")
        fmu.instantiate(callbacks=self.callbacks, loggingOn=False)

        def errors():
            return " | ".join(m for s, m in self.messages if s >= 3)

        def refused():
            text = errors()
            # A name, an array's element by any index (profile.time[k] names profile.time[2]).
            named = any(re.search(r"(?<![\w.\[])" + re.escape(n) + r"(\[[^\]]*\])?(?![\w\[])", text)
                        for n in bases)
            return ("refused" if named else "refused-unnamed"), text

        def read():
            vals = fmu.getReal([v.valueReference for v in outputs + watch])
            return {v.name: x for v, x in zip(outputs + watch, vals)}

        def check(vals):
            bad = [n for n, x in vals.items() if not math.isfinite(x)]
            if bad:
                return "nan", f"{bad[0]} = {vals[bad[0]]}"
            e = envelope(vals)
            return ("envelope", e) if e else None

        try:
            fmu.setupExperiment(startTime=0.0, stopTime=stop)
            fmu.enterInitializationMode()
            try:
                for name, x in params.items():
                    v = by_name[name]
                    if v.type == "Real":
                        fmu.setReal([v.valueReference], [float(x)])
                    elif v.type == "Boolean":
                        fmu.setBoolean([v.valueReference], [bool(x)])
                    else:
                        fmu.setInteger([v.valueReference], [int(x)])
                fmu.exitInitializationMode()
            except Exception:
                return refused()
            bad = check(read())
            if bad:
                return bad
            n = int(round(stop / step))
            for k in range(n):
                t = k * step
                try:
                    fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
                    status = 0
                except Exception as e:
                    # fmpy raises on a status above fmi2Warning, naming it.
                    m = re.search(r"status (\d+)", str(e))
                    status = int(m.group(1)) if m else -1
                    if status != 2:
                        return "step-error", f"{e}: {errors()}"
                if status == 2:  # fmi2Discard
                    bad = check(read())
                    if bad:
                        return bad[0], f"after the discard: {bad[1]}"
                    text = " | ".join(m for s, m in self.messages if s == 2)
                    return "discarded", text[:600]
                if status not in (0, 1):
                    return "step-error", f"status {status}: {errors()}"
                bad = check(read())
                if bad:
                    return bad[0], f"t = {t + step}: {bad[1]}"
            return "ok", ""
        finally:
            try:
                fmu.terminate()
            except Exception:
                pass
            fmu.freeInstance()


def _worker(conn):
    runner = _Runner()
    while True:
        job = conn.recv()
        if job is None:
            return
        try:
            conn.send(runner.run(*job))
        except Exception as e:  # the harness's own failure, reported as such
            conn.send(("step-error", f"harness: {e!r}"))


class Pool:
    """One worker process running cases one at a time; a worker that dies (crash) or does not
    answer within `timeout` seconds (hang) is replaced."""

    def __init__(self, timeout):
        self.timeout = timeout
        self.ctx = mp.get_context("spawn")
        self.proc = None

    def _start(self):
        self.conn, child = self.ctx.Pipe()
        self.proc = self.ctx.Process(target=_worker, args=(child,), daemon=True)
        self.proc.start()
        child.close()

    def run(self, path, params, stop):
        """(outcome, message, seconds)."""
        if self.proc is None or not self.proc.is_alive():
            self._start()
        t0 = time.monotonic()
        self.conn.send((path, params, stop))
        # The first case of a worker also imports fmpy and extracts the FMU.
        if self.conn.poll(self.timeout):
            try:
                outcome, text = self.conn.recv()
                return outcome, text, time.monotonic() - t0
            except EOFError:
                pass
            self.proc.join(1)
            code = self.proc.exitcode
            self.proc = None
            return "crash", f"worker exit code {code}", time.monotonic() - t0
        self.proc.kill()
        self.proc.join()
        self.proc = None
        return "hang", f"no answer in {self.timeout} s", time.monotonic() - t0

    def close(self):
        if self.proc is not None and self.proc.is_alive():
            self.conn.send(None)
            self.proc.join(5)
            if self.proc.is_alive():
                self.proc.kill()
        self.proc = None
