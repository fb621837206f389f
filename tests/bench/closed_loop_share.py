"""Benchmark (prints figures; asserts nothing): where the closed loop's time goes.

    .venv/bin/python tests/bench/closed_loop_share.py [--fmu-dir dist] [--runs 2] [--models 1 3]

Runs the servo axis of fmu-pack/closed_loop.py (torque coupling, linear scale, the 20 kN
load and the 10 mm move, 0.5 s at the 0.1 ms communication step, the project's master,
Jacobi) once per run and screw `dynamics.model`, timing every component's fmi2DoStep call
(the FMU's own work, fmpy's ctypes call included) and the whole run; prints per component
the time inside fmi2DoStep and its real-time factor, the master's own share (the run minus
every fmi2DoStep: input/output exchange through fmpy, recording), and the screw's counters
(steps, right-hand-side evaluations, equilibrium iterations), which noise cannot move.
"""

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "fmu-pack"))

from cosim import servo_axis as SA  # noqa: E402
from cosim.system import build_master  # noqa: E402

H = 1e-4
COUNTERS = ["solver.stepCount", "solver.rhsEvaluations", "solver.equilibriumIterations"]


def timed(comp, spent):
    """Wraps the component's fmi2DoStep so that its wall time adds to spent[name]."""
    fmu = comp._fmu
    inner = fmu.fmi2DoStep

    def do_step(*args):
        t0 = time.perf_counter()
        try:
            return inner(*args)
        finally:
            spent[comp.name] += time.perf_counter() - t0

    fmu.fmi2DoStep = do_step


def one_run(fmus, model):
    desc = SA.servo_axis(fmus, "torque", position_source=1, screw_model=model, step_size=H)
    m = build_master(desc, signals=SA.signals(desc))
    try:
        spent = {name: 0.0 for name in m.components}
        for c in m.components.values():
            timed(c, spent)
        m.initialize(0.0)
        t0 = time.perf_counter()
        m.run_fixed(desc.stop_time, H)
        wall = time.perf_counter() - t0
        screw = m.components["screw"]
        counts = {k: screw.get1(k) for k in COUNTERS}
        return desc.stop_time, wall, spent, counts
    finally:
        m.close()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--fmu-dir", default=str(ROOT / "dist"))
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--models", type=int, nargs="+", default=[1, 3])
    a = ap.parse_args()
    fmus = {p.stem: str(p) for p in Path(a.fmu_dir).glob("*.fmu")}
    cpu = next((l.split(":", 1)[1].strip() for l in Path("/proc/cpuinfo").read_text().splitlines()
                if l.startswith("model name")), "unknown CPU")
    print(f"closed loop (servo axis, torque coupling, 0.1 ms), {cpu}; {a.runs} runs per model",
          flush=True)
    for model in a.models:
        for run in range(a.runs):
            stop, wall, spent, counts = one_run(fmus, model)
            inside = sum(spent.values())
            parts = ", ".join(f"{k} {v:.3f} s ({stop / v:.1f}x RT)" for k, v in spent.items())
            print(f"screw model {model} run {run + 1}: loop {wall:.3f} s for {stop} s ({stop / wall:.2f}x RT); "
                  f"fmi2DoStep: {parts}; master's own {wall - inside:.3f} s ({(wall - inside) / wall:.0%}); "
                  f"screw counters {counts}", flush=True)


if __name__ == "__main__":
    main()
