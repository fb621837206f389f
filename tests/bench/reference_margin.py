"""The reference test's verdict on the roller screws' default experiments, with an optional
rounding-sized perturbation (prints figures, asserts nothing):

    .venv/bin/python tests/bench/reference_margin.py <fmu-dir> [load-force-factor]

For RollerScrew, InvertedRollerScrew and TwoStageRollerScrew: the default experiment of the
FMU in <fmu-dir> (load.force times the factor, default 1), compared with
tests/reference/<id>_ref.csv by tests/test_reference.py's own `deviations`; prints the columns
out of tolerance with worst error / allowed, largest first (empty: the test would pass). With
a factor of 1 + 1e-12 on the commit the references were made from, it shows how far a
round-off-sized change moves the outputs against the tolerances (test_reference.py's
docstring: the stand-in for round-off differences).
"""

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "reference"))
sys.path.insert(0, str(HERE.parent))

import numpy as np  # noqa: E402
import make_reference as mr  # noqa: E402
import test_reference as tr  # noqa: E402
from fmpy import read_model_description, simulate_fmu  # noqa: E402


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    fmu_dir = Path(sys.argv[1])
    factor = float(sys.argv[2]) if len(sys.argv) == 3 else 1.0
    for name in ["RollerScrew", "InvertedRollerScrew", "TwoStageRollerScrew"]:
        path = str(fmu_dir / f"{name}.fmu")
        header, ref = mr.read(mr.reference_path(name))
        md = read_model_description(path)
        exp = md.defaultExperiment
        cols = mr.columns(md)
        force = next(v for v in md.modelVariables if v.name == "load.force")
        start = {"load.force": float(force.start) * factor} if factor != 1.0 else {}
        r = simulate_fmu(path, start_values=start, start_time=float(exp.startTime),
                         stop_time=float(exp.stopTime), output_interval=mr.OUTPUT_INTERVAL[name],
                         output=cols)
        new = np.column_stack([r[c].astype(float) for c in header])
        bad = tr.deviations(header, ref, new)
        worst = sorted(bad.items(), key=lambda kv: -kv[1])
        print(f"{name}: {len(bad)} columns out of tolerance"
              + "".join(f"\n  {k}: {v:.2f}" for k, v in worst))


if __name__ == "__main__":
    main()
