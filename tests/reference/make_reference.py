"""Writes the reference trajectories tests/reference/<modelIdentifier>_ref.csv (as the Modelica
Reference FMUs ship <id>_ref.csv): each FMU's default experiment through fmpy, the outputs of
`columns()` at the communication points of `OUTPUT_INTERVAL`, every value in full precision
(Python's shortest round-trip repr), header quoted as fmpy's write_csv writes it.

How the committed files were made: FMUs built by `cargo run --release -p fmu-pack --
target/test-fmus` (as tests/run.sh does) from the commit that moved the transmission-error
statistics to every accepted integrator step (the only change since the first version, made
from e798066's model: every other column was bit-identical), then regenerated when the member
compliance between supports and engagement came on by default (with memberCompliance false,
every column of the files before it was reproduced bit for bit; five new outputs); GearPair_ref.csv
added with the gear pair FMU (`make_reference.py target/test-fmus GearPair`, the others left as they
were), ServoMotor_ref.csv with the servo motor FMU the same way (`... ServoMotor`);
PositionController_ref.csv and LoadProfile_ref.csv added with those FMUs
(`make_reference.py target/test-fmus PositionController LoadProfile`); the three roller screws'
files regenerated (`make_reference.py target/test-fmus InvertedRollerScrew RollerScrew
TwoStageRollerScrew`) when one evaluation of the roller-level equations was made 23 to 29 %
cheaper in instructions: the derivatives changed at rounding level (at most 6e-11 of a
component's scale at 16 stored states), which the adaptive steps amplify in the friction,
sliding-speed and transmission-error-order columns beyond this test's tolerances, exactly as
the model before it did under load.force x (1 + 1e-12) (tests/bench/reference_margin.py);
then regenerated (`make_reference.py target/test-fmus InvertedRollerScrew RollerScrew
TwoStageRollerScrew`) for issue 23's new outputs (transmissionErrorDrift,
transmissionErrorPer300mm, transmissionErrorDynamicPeakToPeak, transmissionErrorDynamicRms,
axialSecantStiffness): every column the files had before came out bit for bit the same;
rustc 1.95.0 release profile,
Debian 12 x86_64 (2-core Xeon), Python 3.11, fmpy 0.3.32, numpy 2.4.6; then

    .venv/bin/python tests/reference/make_reference.py target/test-fmus

tests/test_reference.py simulates the same way and compares. Regenerate only for an intended
change of behaviour, and say so in the commit.

The subset: every output except the per-thread load shares (nutThreadShare[i],
screwThreadShare[i]: 12 to 79 columns a stage), the per-roller outputs roller[k].* (the
default roller-level model simulates one representative roller, which they repeat) and the
solver counters and step size (solver.*: book-keeping of the integrator, not the model's
behaviour), and the gear meshes' DTE outputs (gearTransmissionError*, gearMeshPhase: the
first roller's mesh displacement over the backlash, formed from the states the other columns
already follow, added after the files were made; the phase jumps by 2 pi at each tooth mesh,
so a round-off shift of a wrap is no regression). Output interval: 0.25 ms for the 0.2 s
experiments (and the servo motor's 0.05 s), 5 ms for the two-stage 2.7 s (the default experiments' own 0.1 ms and 1 ms would
give 2 to 3 MB files).
"""

import re
import sys
from pathlib import Path

import numpy as np
from fmpy import read_model_description, simulate_fmu

HERE = Path(__file__).resolve().parent
FMU_NAMES = ["RollerScrew", "InvertedRollerScrew", "TwoStageRollerScrew", "GearPair", "ServoMotor", "PositionController", "LoadProfile"]
# GearPair: 16 points per forcing period of its default experiment (2 pi at Omega = 1).
OUTPUT_INTERVAL = {"RollerScrew": 2.5e-4, "InvertedRollerScrew": 2.5e-4, "TwoStageRollerScrew": 5e-3, "GearPair": 0.39269908169872414, "ServoMotor": 2.5e-4}
# The controller and the load profile: their default experiments' own 1 ms step (0.2 s each).
OUTPUT_INTERVAL.update({"PositionController": 1e-3, "LoadProfile": 1e-3})
EXCLUDED = re.compile(
    r"ThreadShare\[|(^|\.)roller\[\d+\]\.|^solver\.|^(stroke|speed|rating)\.|(^|\.)gear(TransmissionError\w*|MeshPhase)$"
)


def columns(md):
    """The outputs the reference holds, in model-description order (time not included)."""
    return [v.name for v in md.modelVariables if v.causality == "output" and not EXCLUDED.search(v.name)]


def reference_path(name):
    return HERE / f"{name}_ref.csv"


def simulate(path, name):
    """The default experiment (start, stop from DefaultExperiment) at OUTPUT_INTERVAL."""
    md = read_model_description(path)
    exp = md.defaultExperiment
    cols = columns(md)
    r = simulate_fmu(
        path,
        start_time=float(exp.startTime),
        stop_time=float(exp.stopTime),
        output_interval=OUTPUT_INTERVAL[name],
        output=cols,
    )
    return cols, r


def write(path, cols, r):
    with open(path, "w") as f:
        f.write(",".join(f'"{c}"' for c in ["time"] + cols) + "\n")
        for row in r:
            f.write(",".join(repr(float(row[c])) for c in ["time"] + cols) + "\n")


def read(path):
    """(column names, 2-D array) of a reference CSV."""
    with open(path) as f:
        header = [h.strip().strip('"') for h in f.readline().rstrip("\n").split(",")]
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return header, data


def main(fmu_dir, names=None):
    for name in names or FMU_NAMES:
        cols, r = simulate(str(Path(fmu_dir) / f"{name}.fmu"), name)
        out = reference_path(name)
        write(out, cols, r)
        print(f"wrote {out} ({len(r)} rows, {len(cols)} outputs, {out.stat().st_size} bytes)")


if __name__ == "__main__":
    # Optional further arguments: only these FMUs (e.g. a new one, leaving the others' files).
    main(sys.argv[1] if len(sys.argv) > 1 else "target/test-fmus", sys.argv[2:])
