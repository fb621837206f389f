"""Benchmark through fmpy (prints figures, asserts nothing):

    cargo run --release -q -p fmu-pack -- dist      # build the FMUs first
    .venv/bin/python tests/bench/fmpy_speed.py [FMU_DIR]

InvertedRollerScrew's default experiment (0.2 s: three nut revolutions at 1200 rpm, 20 kN) as
fmpy.simulate_fmu runs it (output_interval = communication step = 1e-4 s, every output
recorded, default adaptive solver), for dynamics.model 0 (lumped stage springs), 1 (one
representative roller per stage, the default) and 2 (every roller): wall time of the whole
call (best of three, and the median), real-time factor (simulated time / best wall time), the
time of the same call with stop_time = 0 (extraction, loading, instantiation, initialization),
and solver.rhsEvaluations at the end as a check that the model was switched.
"""

import os
import statistics
import sys
import time
from pathlib import Path

from fmpy import read_model_description, simulate_fmu

NAME = "InvertedRollerScrew"
MODELS = [(0, "lumped"), (1, "1 roller/stage"), (2, "every roller")]
RUNS = 3
OUTPUT_INTERVAL = 1e-4


def cpu():
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        return "unknown CPU", os.cpu_count()
    names = [l.split(":", 1)[1].strip() for l in lines if l.startswith("model name")]
    cores = sum(1 for l in lines if l.startswith("processor"))
    return (names[0] if names else "unknown CPU"), cores


def main():
    d = Path(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).resolve().parents[2] / "dist")
    fmu = str(d / f"{NAME}.fmu")
    md = read_model_description(fmu)
    stop = float(md.defaultExperiment.stopTime)
    name, cores = cpu()
    print(f"machine: {name}, {cores} cores (/proc/cpuinfo); fmpy simulate_fmu, one process; "
          f"{NAME}, stop {stop:g} s, output_interval {OUTPUT_INTERVAL:g} s; best of {RUNS}")
    print(f"{'model':>5} {'':<15} {'best ms':>9} {'median ms':>10} {'RT x':>7} {'init ms':>8} {'rhs':>9}")
    for k, label in MODELS:
        walls, inits, rhs = [], [], None
        for _ in range(RUNS):
            t = time.perf_counter()
            simulate_fmu(fmu, start_values={"dynamics.model": k}, stop_time=0.0,
                         output_interval=OUTPUT_INTERVAL)
            inits.append(time.perf_counter() - t)
            t = time.perf_counter()
            r = simulate_fmu(fmu, start_values={"dynamics.model": k}, output_interval=OUTPUT_INTERVAL)
            walls.append(time.perf_counter() - t)
            if "solver.rhsEvaluations" in r.dtype.names:
                rhs = int(r["solver.rhsEvaluations"][-1])
        best = min(walls)
        print(f"{k:>5} {label:<15} {best * 1e3:>9.1f} {statistics.median(walls) * 1e3:>10.1f} "
              f"{stop / best:>7.2f} {min(inits) * 1e3:>8.1f} {rhs if rhs is not None else '-':>9}")
    print("RT x = simulated / best wall of the whole simulate_fmu call; init = the same call with stop_time = 0")


if __name__ == "__main__":
    main()
