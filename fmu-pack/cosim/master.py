"""A co-simulation master for FMI 2.0 co-simulation components (`cosim.component.Component`).

A `Master` holds components and connections (an output of one component -> an input of
another) and runs them with

- `run_fixed(stop, h, scheme="jacobi")`: fixed-step Jacobi: every component steps from the
  same communication point with the inputs exchanged there (zero-order hold of the coupling
  values over the step), then all outputs are exchanged. The order of the components does not
  matter. This is what `fmpy.ssp.simulation.simulate_ssp` does.
- `run_fixed(stop, h, scheme="gauss-seidel", order=[...])`: fixed-step Gauss-Seidel: the
  components step one after the other in `order`; each one first reads the outputs of the
  components before it at the new communication point t + h (and of the others at t). The
  order should follow the feedthrough: a component whose coupling outputs do not depend on its
  inputs within the step (a state-space plant such as the torque-driven screw: `drive.angle`,
  `drive.speed` are states) goes first; the components whose outputs feed through from their
  inputs (the controller, the motor's `shaft.torque`) then see the plant's measurement of the
  same communication point, and only the plant's own inputs lag by one step. For the servo
  axis: load profile (a function of time), screw, controller, motor (`servo_axis.GS_ORDER`).
- `run_variable(stop, h0, rtol, ...)`: a variable-step master with step doubling (Richardson's
  local error estimate on the coupling variables). From a communication point t, every
  component's state is saved (fmi2GetFMUstate); the macro step h is taken once, the states are
  restored (fmi2SetFMUstate) and the same interval is taken as two steps h/2. The coupling
  outputs of the two answers differ by about the local error of the half-step answer (the
  coupling error of a zero-order hold is C h^2 per step, two half steps make 2 C (h/2)^2, so
  y_h - y_{h/2} = C h^2 / 2 = the error of y_{h/2}); the half-step answer is kept when the
  largest weighed difference (weights 1 / (rtol (nominal_i + |y_i|))) is at most 1, or its
  RMS with norm="rms". Otherwise the step is rejected: every component is restored to t and h
  shrinks. The next step is h (safety / err)^(1/2), limited to [0.2, 4] h and [h_min, h_max]
  (Hairer, Norsett, Wanner, "Solving Ordinary Differential Equations I", II.4: the standard
  controller for a local error O(h^2)). A failed doStep (fmi2Discard/fmi2Error of one
  component) counts as a rejection with h / 4. Counters: `stats` (accepted, rejected, failed,
  macro steps, doSteps per component). One attempt costs three macro steps, so it pays where
  the demands differ by more than that factor: a short transient in a long quiet phase (the
  load-step study of closed_loop.py), not a run that is busy a third of its time.

Results are numpy structured arrays: field `time` and one field per recorded variable
`"component.variable"` (`to_dataframe` gives a pandas DataFrame).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .component import CosimError


@dataclass(frozen=True)
class Connection:
    """output `src`.`output` -> input `dst`.`input`."""

    src: str
    output: str
    dst: str
    input: str

    @classmethod
    def parse(cls, spec):
        """From ("a.out", "b.in") or a Connection."""
        if isinstance(spec, Connection):
            return spec
        a, b = spec
        sa, oa = a.split(".", 1)
        sb, ib = b.split(".", 1)
        return cls(sa, oa, sb, ib)


def to_dataframe(result):
    import pandas as pd

    return pd.DataFrame({n: result[n] for n in result.dtype.names})


class Master:
    """Components + connections; see the module docstring.

    components: Components (their names are the `name` attributes). connections: Connections
    or ("src.output", "dst.input") pairs. record: extra "component.variable" names to record
    (the connected outputs are always recorded). nominals: {"component.variable": scale} for the
    error norm of the variable-step master (default 1 per variable).
    """

    def __init__(self, components, connections, record=(), nominals=None, signals=None):
        self.components = {c.name: c for c in components}
        if len(self.components) != len(components):
            raise ValueError("component names must be unique")
        self.connections = [Connection.parse(c) for c in connections]
        seen = {}
        for c in self.connections:
            for comp, var, kind in ((c.src, c.output, "output"), (c.dst, c.input, "input")):
                if comp not in self.components:
                    raise KeyError(f"connection {c}: no component {comp!r}")
                v = self.components[comp].variable(var)
                if v.causality != kind:
                    raise ValueError(f"connection {c}: {comp}.{var} is a {v.causality}, not an {kind}")
            key = (c.dst, c.input)
            if key in seen:
                raise ValueError(f"input {c.dst}.{c.input} connected twice ({seen[key]} and {c})")
            seen[key] = c
        # Outputs read after each step per component: connected outputs, then recorded ones.
        self._out = {n: [] for n in self.components}
        for c in self.connections:
            if c.output not in self._out[c.src]:
                self._out[c.src].append(c.output)
        self.record_names = []
        for spec in record:
            comp, var = spec.split(".", 1)
            if comp not in self.components:
                raise KeyError(f"record {spec!r}: no component {comp!r}")
            self.components[comp].variable(var)
            if var not in self._out[comp]:
                self._out[comp].append(var)
        for n, outs in self._out.items():
            for var in outs:
                self.record_names.append(f"{n}.{var}")
        self._out = {n: tuple(v) for n, v in self._out.items()}
        self._n_coupled = {n: 0 for n in self.components}
        for c in self.connections:
            self._n_coupled[c.src] = max(self._n_coupled[c.src], self._out[c.src].index(c.output) + 1)
        # Inputs set before each step per component, with the (source, index) they come from.
        self._in = {n: [] for n in self.components}
        self._in_src = {n: [] for n in self.components}
        for c in self.connections:
            self._in[c.dst].append(c.input)
            self._in_src[c.dst].append((c.src, self._out[c.src].index(c.output)))
        self._in = {n: tuple(v) for n, v in self._in.items()}
        # External signals: "component.input" -> f(t), set to f(t) before the step from t
        # (held over the step, like a coupling value).
        self._sig = {n: ((), ()) for n in self.components}
        by_comp = {}
        for spec, f in (signals or {}).items():
            comp, var = spec.split(".", 1)
            if comp not in self.components:
                raise KeyError(f"signal {spec!r}: no component {comp!r}")
            if self.components[comp].variable(var).causality != "input":
                raise ValueError(f"signal {spec!r} is not an input")
            if var in self._in[comp]:
                raise ValueError(f"signal {spec!r}: the input is also connected")
            by_comp.setdefault(comp, []).append((var, f))
        for comp, items in by_comp.items():
            self._sig[comp] = (tuple(v for v, _ in items), tuple(f for _, f in items))
        nominals = dict(nominals or {})
        self._nominal = []  # per coupled output, in the order of `_coupled_values`
        for n in self.components:
            for var in self._out[n][: self._n_coupled[n]]:
                self._nominal.append(float(nominals.get(f"{n}.{var}", 1.0)))
        self._nominal = np.array(self._nominal)
        self.y = None  # current output values per component (lists, in `_out` order)
        self.time = None
        self.stats = {}

    # ---- initialization ------------------------------------------------------------------
    def initialize(self, start_time=0.0, stop_time=None, initial_inputs="propagate"):
        """Set up every component (start values, initialization mode), then the inputs:
        "propagate": in the initialization mode the connected outputs are copied to the inputs
        in as many sweeps as there are components (enough for an acyclic chain of
        feedthrough; a loop settles to its fixed point only if the sweeps converge), so the
        first step starts from consistent values; "zero": the coupling values start at 0 for
        the first step (what fmpy's simulate_ssp does: its connectors start at 0.0)."""
        if initial_inputs not in ("propagate", "zero"):
            raise ValueError(f"initial_inputs: 'propagate' or 'zero', not {initial_inputs!r}")
        for c in self.components.values():
            c.setup(start_time, stop_time)
        if initial_inputs == "propagate":
            for _ in range(len(self.components)):
                y = {n: c.get(self._out[n]) for n, c in self.components.items()}
                for n in self.components:
                    self._set_inputs(n, y, start_time)
        for c in self.components.values():
            c.exit_initialization()
        self.y = {n: c.get(self._out[n]) for n, c in self.components.items()}
        self.time = float(start_time)
        self.initial_row = self._row()
        if initial_inputs == "zero":
            for n in self.components:
                for k in range(self._n_coupled[n]):
                    v = self.y[n][k]
                    self.y[n][k] = False if isinstance(v, bool) else 0 * v
        self.stats = {"accepted": 0, "rejected": 0, "failed": 0, "macro_steps": 0}

    def _row(self):
        row = [self.time]
        for n in self.components:
            row.extend(self.y[n])
        return row

    def _dtype(self):
        dt = [("time", np.float64)]
        for n, c in self.components.items():
            for var in self._out[n]:
                t = c.variable(var).type
                dt.append((f"{n}.{var}", {"Real": np.float64, "Boolean": np.bool_}.get(t, np.int64)))
        return np.dtype(dt)

    def _result(self, rows):
        return np.array([tuple(r) for r in rows], dtype=self._dtype())

    # ---- one macro step ------------------------------------------------------------------
    def _set_inputs(self, n, y, t):
        if self._in[n]:
            self.components[n].set(self._in[n], [y[s][i] for s, i in self._in_src[n]])
        names, fs = self._sig[n]
        if names:
            self.components[n].set(names, [f(t) for f in fs])

    def step(self, h, scheme="jacobi", order=None, no_rollback=False):
        """One macro step t -> t + h (the outputs in self.y, the time in self.time)."""
        t = self.time
        comps = self.components
        if scheme == "jacobi":
            y = self.y
            for n in comps:
                self._set_inputs(n, y, t)
            for n, c in comps.items():
                c.do_step(t, h, no_rollback)
            self.y = {n: c.get(self._out[n]) for n, c in comps.items()}
        elif scheme in ("gauss-seidel", "gs"):
            y = dict(self.y)
            for n in order or comps:
                c = comps[n]
                self._set_inputs(n, y, t)
                c.do_step(t, h, no_rollback)
                y[n] = c.get(self._out[n])
            self.y = y
        else:
            raise ValueError(f"scheme: 'jacobi' or 'gauss-seidel', not {scheme!r}")
        self.time = t + h
        self.stats["macro_steps"] = self.stats.get("macro_steps", 0) + 1

    def _check_order(self, scheme, order):
        if scheme in ("gauss-seidel", "gs"):
            order = list(order or self.components)
            if sorted(order) != sorted(self.components):
                raise ValueError(f"order {order} must name every component once: {list(self.components)}")
        return order

    # ---- fixed step ----------------------------------------------------------------------
    def run_fixed(self, stop_time, h, scheme="jacobi", order=None, record_every=1):
        """Fixed-step run to stop_time (the time accumulates t += h, as in fmpy's simulate_ssp;
        the last step ends within h / 1e6 of stop_time). Returns the structured array of the
        initial row and every `record_every`-th communication point."""
        order = self._check_order(scheme, order)
        h = float(h)
        if not (h > 0 and math.isfinite(h)):
            raise ValueError(f"step size {h}")
        rows = [self.initial_row] if self.stats.get("macro_steps", 0) == 0 else [self._row()]
        k = 0
        while self.time < stop_time - 1e-6 * h:
            self.step(h, scheme, order, no_rollback=True)
            k += 1
            if k % record_every == 0:
                rows.append(self._row())
        self.stats["accepted"] += k
        return self._result(rows)

    # ---- variable step -------------------------------------------------------------------
    def _coupled_values(self, y):
        out = []
        for n in self.components:
            out.extend(float(v) for v in y[n][: self._n_coupled[n]])
        return np.array(out)

    def _save(self):
        return {n: c.get_state() for n, c in self.components.items()}, \
            {n: list(v) for n, v in self.y.items()}, self.time

    def _restore(self, saved):
        states, y, t = saved
        for n, c in self.components.items():
            c.set_state(states[n])
        self.y = {n: list(v) for n, v in y.items()}
        self.time = t

    def _free(self, saved):
        for n, c in self.components.items():
            c.free_state(saved[0][n])

    def run_variable(self, stop_time, h0, rtol=1e-3, h_min=1e-7, h_max=None, safety=0.9,
                     scheme="jacobi", order=None, breakpoints=(), norm="max"):
        """Variable-step run with step doubling and rollback (see the module docstring).

        rtol: the relative tolerance; the error of a coupling value is weighed by
        1 / (rtol (nominal + |y|)). norm: "max" (the largest weighed error of the coupling
        values, the default) or "rms". h_min, h_max: the step limits (h_max below the scheme's
        stability limit: in a quiet phase the local error is tiny, and an unstable mode grows
        from round-off before the estimate sees it). breakpoints: times the steps land on (a
        set-point step, the corners of a load ramp), so a kink or jump of an input is not
        smeared over a step. Returns the structured array of the accepted communication points;
        `stats` counts accepted/rejected/failed steps and doSteps (per component) and keeps
        the accepted step sizes."""
        if norm not in ("rms", "max"):
            raise ValueError(f"norm: 'rms' or 'max', not {norm!r}")
        order = self._check_order(scheme, order)
        for c in self.components.values():
            if not c.can_get_set_state:
                raise ValueError(f"component {c.name}: no fmi2GetFMUstate/SetFMUstate, no rollback")
        h = float(h0)
        h_max = float(h_max or (stop_time - self.time))
        bps = sorted(b for b in breakpoints if b > self.time)
        rows = [self.initial_row]
        steps0 = {n: c.do_steps for n, c in self.components.items()}
        order_exp = 0.5  # the local error of the zero-order hold: O(h^2)
        self.stats.setdefault("h_accepted", [])
        while self.time < stop_time - 1e-9 * h_max:
            t = self.time
            h = min(h, h_max, stop_time - t)
            while bps and bps[0] <= t + 1e-12:
                bps.pop(0)
            if bps and t + h > bps[0] - 1e-12:
                h = bps[0] - t
            saved = self._save()
            try:
                self.step(h, scheme, order)
                a = self._coupled_values(self.y)
                self._restore(saved)
                self.step(h / 2, scheme, order)
                self.step(h / 2, scheme, order)
                b = self._coupled_values(self.y)
            except CosimError:
                self._restore(saved)
                self._free(saved)
                self.stats["failed"] += 1
                if h / 4 < h_min:
                    raise
                h /= 4
                continue
            scale = rtol * (self._nominal + np.maximum(np.abs(a), np.abs(b)))
            if not a.size:
                err = 0.0
            elif norm == "rms":
                err = float(np.sqrt(np.mean(((b - a) / scale) ** 2)))
            else:
                err = float(np.max(np.abs((b - a) / scale)))
            if not math.isfinite(err):
                err = 1e6
            fac = 4.0 if err == 0 else min(4.0, max(0.2, safety * err ** -order_exp))
            if err <= 1.0 or h <= h_min * (1 + 1e-9):
                self._free(saved)
                self.stats["accepted"] += 1
                self.stats["h_accepted"].append(h)
                rows.append(self._row())
                h = max(h_min, h * fac)
            else:
                self._restore(saved)
                self._free(saved)
                self.stats["rejected"] += 1
                h = max(h_min, h * min(fac, 0.9))
        self.stats["do_steps"] = {n: c.do_steps - steps0[n] for n, c in self.components.items()}
        return self._result(rows)

    def do_steps(self):
        return {n: c.do_steps for n, c in self.components.items()}

    def close(self):
        for c in self.components.values():
            c.close()
