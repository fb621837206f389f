"""Benchmark through fmpy (prints figures, asserts nothing):

    cargo run --release -q -p fmu-pack -- target/test-fmus      # build the FMUs first
    .venv/bin/python tests/bench/fmpy_outputs.py [FMU_DIR]

What fmpy's FMU2Slave adds per call to what the FMU itself costs (`cargo bench --bench states`
measures the FMU in process): the InvertedRollerScrew at its defaults, initialized and three
1 ms doSteps in, then

- `fmu.getReal(vrs)` for 3 outputs (drive.torque, load.position, threadAxialForce) and for
  every Real output, µs per call;
- get + serialize + deserialize + set of the FMU state through fmpy
  (getFMUstate, serializeFMUstate, deSerializeFMUstate, setFMUstate, freeFMUstate), µs
  per round.

Each figure in 5 repetitions, min and median.
"""

import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from fmpy_speed import cpu  # the machine line, as the other fmpy benchmark prints it

NAME = "InvertedRollerScrew"
REPS = 5


def per_call(n, f):
    t = time.perf_counter()
    for _ in range(n):
        f()
    return (time.perf_counter() - t) / n


def min_median(v):
    return min(v), statistics.median(v)


def main():
    d = Path(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).resolve().parents[2] / "target/test-fmus")
    path = str(d / f"{NAME}.fmu")
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    three = [vr["drive.torque"], vr["load.position"], vr["threadAxialForce"]]
    every = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    tmp = tempfile.mkdtemp()
    try:
        unzipdir = extract(path, unzipdir=tmp)
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        for k in range(3):
            fmu.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)

        g3, ga, rounds = [], [], []
        for _ in range(REPS):
            g3.append(per_call(20000, lambda: fmu.getReal(three)))
            ga.append(per_call(5000, lambda: fmu.getReal(every)))

            def round_trip():
                s = fmu.getFMUstate()
                b = fmu.serializeFMUstate(s)
                s2 = fmu.deSerializeFMUstate(b)
                fmu.setFMUstate(s2)
                fmu.freeFMUstate(s)
                fmu.freeFMUstate(s2)

            rounds.append(per_call(2000, round_trip))
        fmu.terminate()
        fmu.freeInstance()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    name, cores = cpu()
    print(f"machine: {name}, {cores} cores (/proc/cpuinfo); fmpy FMU2Slave, {NAME} at its defaults, "
          f"three 1 ms doSteps in; {REPS} repetitions, min / median")
    for label, v in [("getReal, 3 outputs", g3), (f"getReal, all {len(every)} Real outputs", ga),
                     ("get + serialize + deserialize + set state (with 2 frees)", rounds)]:
        lo, med = min_median(v)
        print(f"{label:<58} {1e6 * lo:9.2f} / {1e6 * med:9.2f} µs per call")


if __name__ == "__main__":
    main()
