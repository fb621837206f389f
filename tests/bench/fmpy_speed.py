"""Benchmark through fmpy (prints figures, asserts nothing):

    .venv/bin/python tests/bench/fmpy_speed.py [FMU_DIR]

Wall time and real-time factor of each default experiment as `fmpy simulate` runs it
(communication step = the DefaultExperiment's stepSize), best of five, and the time of
instantiation plus initialization alone (which builds the thread model).
"""

import os
import platform
import sys
import time
from pathlib import Path

from fmpy import read_model_description, simulate_fmu

NAMES = ["InvertedRollerScrew", "RollerScrew", "TwoStageRollerScrew"]


def main():
    d = Path(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).resolve().parents[2] / "dist")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores; fmpy, one process")
    print(f"{'FMU':<22} {'profile':<10} {'sim [s]':>8} {'step [s]':>9} {'wall [ms]':>10} {'RT factor':>10} {'init [ms]':>10}")
    for name in NAMES:
        fmu = str(d / f"{name}.fmu")
        md = read_model_description(fmu)
        stop = float(md.defaultExperiment.stopTime)
        step = float(md.defaultExperiment.stepSize)
        for method, label in [(0, "adaptive"), (1, "real-time")]:
            best, init = float("inf"), float("inf")
            for _ in range(5):
                t = time.perf_counter()
                simulate_fmu(fmu, start_values={"solver.method": method}, stop_time=0.0, output_interval=step)
                init = min(init, time.perf_counter() - t)
                t = time.perf_counter()
                simulate_fmu(fmu, start_values={"solver.method": method}, output_interval=step)
                best = min(best, time.perf_counter() - t)
            print(f"{name:<22} {label:<10} {stop:>8.3f} {step:>9.0e} {best * 1e3:>10.1f} {stop / best:>10.1f} {init * 1e3:>10.1f}")


if __name__ == "__main__":
    main()
