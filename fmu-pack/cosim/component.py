"""One FMI 2.0 co-simulation FMU as a component of a co-simulation (fmpy's FMU2Slave).

`Component(name, fmu_path, start_values)` extracts the FMU (once per process and file content),
instantiates it with a plain logger callback that records the FMU's messages in `messages`
(not fmpy's logger proxy, `fmpy.logging.addLoggerProxy`: it keeps one logger in a C global for
the whole process and crashes it once the instance that registered it is freed; the same
choice as `nonlinear/system.py`), and offers:

- `setup(start_time, stop_time)`: fmi2SetupExperiment, the start values by name (Real, Integer,
  Boolean; before the initialization mode, as FMI 2.0 requires for fixed parameters), then
  fmi2EnterInitializationMode; `exit_initialization()` leaves it (the master exchanges the
  coupling values in between);
- `get(names)` / `set(names, values)` by name, the value references and the ctypes buffers
  cached per tuple of names (`plan(names)`), `get1` / `set1` for single values;
- `do_step(t, h)`: fmi2DoStep, counted in `do_steps`; a status above fmi2Warning raises
  `CosimError` with the FMU's last messages;
- `get_state()` / `set_state(s)` / `free_state(s)`: fmi2GetFMUstate / fmi2SetFMUstate /
  fmi2FreeFMUstate (the rollback of the variable-step master);
- `close()`: fmi2Terminate + fmi2FreeInstance (idempotent).
"""

from __future__ import annotations

import collections
import ctypes
import difflib
import hashlib
import math
import shutil
import tempfile
import threading
import atexit
from pathlib import Path

_LOCK = threading.Lock()
_EXTRACTED: dict[str, tuple[str, object]] = {}  # sha256 -> (unzip dir, modelDescription)
_TEMP_DIRS: list[str] = []


def _cleanup():
    for d in _TEMP_DIRS:
        shutil.rmtree(d, ignore_errors=True)


atexit.register(_cleanup)


class CosimError(RuntimeError):
    """An FMI call of a component failed (status fmi2Discard, fmi2Error or fmi2Fatal)."""


def _sha256(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def extract_fmu(path):
    """(unzip dir, modelDescription) of an FMU, extracted once per process and file content."""
    from fmpy import extract, read_model_description

    sha = _sha256(path)
    with _LOCK:
        hit = _EXTRACTED.get(sha)
        if hit is None:
            unzip = extract(str(path), unzipdir=tempfile.mkdtemp(prefix="cosim-fmu-"))
            _TEMP_DIRS.append(unzip)
            hit = _EXTRACTED[sha] = (unzip, read_model_description(str(path)))
    return hit


class _Plan:
    """Value references and ctypes buffers of one tuple of names, grouped by type."""

    __slots__ = ("names", "groups")

    def __init__(self, names, groups):
        self.names, self.groups = names, groups  # groups: (type, positions, vr array, buffer, n)


class Component:
    """One FMU instance of a co-simulation (see the module docstring)."""

    def __init__(self, name: str, fmu_path, start_values: dict | None = None,
                 logging_on: bool = False, max_messages: int = 200):
        from fmpy.fmi2 import FMU2Slave

        self.name = name
        self.fmu_path = str(fmu_path)
        if not Path(self.fmu_path).is_file():
            raise FileNotFoundError(f"component {name}: FMU not found: {self.fmu_path}")
        self.unzip, self.md = extract_fmu(self.fmu_path)
        if self.md.coSimulation is None:
            raise ValueError(f"{self.fmu_path}: not a co-simulation FMU")
        self.model_identifier = self.md.coSimulation.modelIdentifier
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.can_get_set_state = bool(self.md.coSimulation.canGetAndSetFMUstate)
        self.start_values = dict(start_values or {})
        for n in self.start_values:
            v = self.variable(n)
            if v.causality not in ("parameter", "input") and v.initial != "exact":
                raise ValueError(f"component {name}: {n!r} ({v.causality}) has no settable start value")
        self.messages = collections.deque(maxlen=max_messages)
        self.do_steps = 0
        self.time = None
        self._plans: dict[tuple, _Plan] = {}
        self._callbacks = self._make_callbacks()
        self._fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzip,
                              modelIdentifier=self.model_identifier, instanceName=name)
        self._fmu.instantiate(callbacks=self._callbacks, loggingOn=logging_on)
        self._closed = False

    # ---- names ---------------------------------------------------------------------------
    def variable(self, name):
        v = self.variables.get(name)
        if v is None:
            close = difflib.get_close_matches(name, self.variables, n=4, cutoff=0.5)
            hint = f"; close names: {', '.join(close)}" if close else ""
            raise KeyError(f"component {self.name} ({self.model_identifier}): no variable "
                           f"{name!r}{hint}")
        return v

    def plan(self, names) -> _Plan:
        """The cached value references and buffers of a tuple of names."""
        key = tuple(names)
        p = self._plans.get(key)
        if p is not None:
            return p
        by_type: dict[str, list] = {}
        for i, n in enumerate(key):
            v = self.variable(n)
            t = {"Enumeration": "Integer"}.get(v.type, v.type)
            if t not in ("Real", "Integer", "Boolean"):
                raise TypeError(f"component {self.name}: {n!r} is a {v.type}")
            by_type.setdefault(t, []).append((i, v.valueReference))
        groups = []
        ctype = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int}
        for t, items in by_type.items():
            k = len(items)
            vrs = (ctypes.c_uint * k)(*[vr for _, vr in items])
            groups.append((t, [i for i, _ in items], vrs, (ctype[t] * k)(), k))
        p = self._plans[key] = _Plan(key, groups)
        return p

    # ---- values --------------------------------------------------------------------------
    def get(self, names) -> list:
        """Values of the named variables (float, int, or bool by type)."""
        p = self.plan(names)
        out = [None] * len(p.names)
        fmu = self._fmu
        for t, pos, vrs, buf, k in p.groups:
            try:
                if t == "Real":
                    fmu.fmi2GetReal(fmu.component, vrs, k, buf)
                elif t == "Integer":
                    fmu.fmi2GetInteger(fmu.component, vrs, k, buf)
                else:
                    fmu.fmi2GetBoolean(fmu.component, vrs, k, buf)
            except Exception as e:
                raise self._fail(f"fmi2Get{t}", e) from None
            if t == "Boolean":
                for j, i in enumerate(pos):
                    out[i] = buf[j] != 0
            else:
                for j, i in enumerate(pos):
                    out[i] = buf[j]
        return out

    def get1(self, name):
        return self.get((name,))[0]

    def set(self, names, values):
        """Set the named variables (parameters before initialization, inputs, tunables)."""
        p = self.plan(names)
        fmu = self._fmu
        for t, pos, vrs, buf, k in p.groups:
            for j, i in enumerate(pos):
                x = values[i]
                if t == "Real":
                    x = float(x)
                    if math.isnan(x):
                        raise ValueError(f"component {self.name}: {p.names[i]} = NaN")
                    buf[j] = x
                elif t == "Boolean":
                    buf[j] = 1 if _as_bool(x) else 0
                else:
                    buf[j] = int(x)
            try:
                if t == "Real":
                    fmu.fmi2SetReal(fmu.component, vrs, k, buf)
                elif t == "Integer":
                    fmu.fmi2SetInteger(fmu.component, vrs, k, buf)
                else:
                    fmu.fmi2SetBoolean(fmu.component, vrs, k, buf)
            except Exception as e:
                raise self._fail(f"fmi2Set{t}({', '.join(p.names)})", e) from None

    def set1(self, name, value):
        self.set((name,), (value,))

    # ---- life cycle ----------------------------------------------------------------------
    def setup(self, start_time=0.0, stop_time=None, tolerance=None):
        """fmi2SetupExperiment, the start values, fmi2EnterInitializationMode."""
        try:
            self._fmu.setupExperiment(tolerance=tolerance, startTime=start_time, stopTime=stop_time)
            if self.start_values:
                names = tuple(self.start_values)
                self.set(names, [self.start_values[n] for n in names])
            self._fmu.enterInitializationMode()
        except CosimError:
            raise
        except Exception as e:
            raise self._fail("initialization", e) from None
        self.time = float(start_time)

    def exit_initialization(self):
        try:
            self._fmu.exitInitializationMode()
        except Exception as e:
            raise self._fail("fmi2ExitInitializationMode", e) from None

    def do_step(self, t: float, h: float, no_rollback: bool = False):
        """fmi2DoStep(t, h); no_rollback is fmi2's noSetFMUStatePriorToCurrentPoint."""
        self.do_steps += 1
        try:
            self._fmu.fmi2DoStep(self._fmu.component, t, h, 1 if no_rollback else 0)
        except Exception as e:
            raise self._fail(f"fmi2DoStep(t={t!r}, h={h!r})", e) from None
        self.time = t + h

    def get_state(self):
        try:
            return self._fmu.getFMUstate()
        except Exception as e:
            raise self._fail("fmi2GetFMUstate", e) from None

    def set_state(self, state):
        try:
            self._fmu.setFMUstate(state)
        except Exception as e:
            raise self._fail("fmi2SetFMUstate", e) from None

    def free_state(self, state):
        try:
            self._fmu.freeFMUstate(state)
        except Exception as e:
            raise self._fail("fmi2FreeFMUstate", e) from None

    def close(self):
        if self._closed:
            return
        self._closed = True
        try:
            self._fmu.terminate()
        except Exception:
            pass
        self._fmu.freeInstance()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass

    # ---- logging -------------------------------------------------------------------------
    def _make_callbacks(self):
        from fmpy import calloc, free
        from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

        messages = self.messages

        def logger(env, instance, status, category, message):
            # The message is a printf format; this project's FMUs pass no varargs ("%%" = "%").
            text = message.decode("utf-8", "replace").replace("%%", "%") if message else ""
            cat = category.decode("utf-8", "replace") if category else ""
            messages.append((int(status), cat, text))

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._logger_ref = logger  # keep the Python callable alive with the instance
        return cb

    def _fail(self, call, exc):
        msgs = " | ".join(m for _, _, m in list(self.messages)[-5:] if m)
        status = getattr(exc, "status", None)
        label = {1: "warning", 2: "fmi2Discard", 3: "fmi2Error", 4: "fmi2Fatal"}.get(status, exc)
        return CosimError(f"component {self.name} ({self.model_identifier}): {call} returned "
                          f"{label}" + (f": {msgs}" if msgs else ""))


def _as_bool(x) -> bool:
    if isinstance(x, str):
        s = x.strip().lower()
        if s in ("true", "1"):
            return True
        if s in ("false", "0"):
            return False
        raise ValueError(f"not a Boolean: {x!r}")
    return bool(x)
