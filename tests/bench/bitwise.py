"""Bit-for-bit behaviour check for refactorings (prints figures, asserts nothing by itself):

    cargo run --release -q -p fmu-pack -- target/base-fmus     # FMUs of the commit before
    .venv/bin/python tests/bench/bitwise.py dump target/base-fmus target/bitwise-before
    ... change the code, build the FMUs again into target/test-fmus ...
    .venv/bin/python tests/bench/bitwise.py dump target/test-fmus target/bitwise-after
    .venv/bin/python tests/bench/bitwise.py compare target/bitwise-before target/bitwise-after

`dump` runs every FMU's default experiment and the non-default modes the tests use (every
solver method of the roller screws, the lumped and roller-level models, the servo motor's
three shaft causalities and its current command, the controller's sampled mode, its three
profiles and its linear-scale feedback, three gear pair regimes) through fmpy, and writes
every output, the solver counters included, at every communication point as hex floats
(Python's float.hex: exact), one file per case. A run that fmpy ends with an exception
(an fmi2Discard, say) records the exception's text and the rows up to it. `compare` prints,
per case, identical or the first differing column and row, and the count of cases that
differ (exit status 1 if any does).
"""

import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

SCREWS = ["RollerScrew", "InvertedRollerScrew", "TwoStageRollerScrew"]


def cases():
    """(case name, FMU name, start values, stop time or None for the default, output interval
    or None for the default experiment's step)."""
    out = []
    for name in ["RollerScrew", "InvertedRollerScrew", "TwoStageRollerScrew", "GearPair",
                 "ServoMotor", "PositionController", "LoadProfile"]:
        out.append((f"{name}-default", name, {}, None, None))
    for name in SCREWS:
        for method in range(1, 6):
            out.append((f"{name}-method{method}", name, {"solver.method": method}, 0.02, None))
        for model in (0, 2):
            out.append((f"{name}-model{model}", name, {"dynamics.model": model}, 0.01, None))
    for model in (0, 2):
        for method in (2, 5):
            out.append((f"RollerScrew-model{model}-method{method}", "RollerScrew",
                        {"dynamics.model": model, "solver.method": method}, 0.01, None))
    out.append(("ServoMotor-speedOutput", "ServoMotor", {"shaft.torqueOutput": False}, None, None))
    out.append(("ServoMotor-coupling", "ServoMotor", {"coupling.stiffness": 2e4}, None, None))
    out.append(("ServoMotor-current", "ServoMotor", {"commandIsCurrent": True, "currentCommand": 5.0}, None, None))
    out.append(("PositionController-sampled", "PositionController", {"samplingPeriod": 0.001}, None, None))
    for profile in (0, 1):
        out.append((f"PositionController-profile{profile}", "PositionController", {"profile.type": profile}, None, None))
    out.append(("PositionController-scale", "PositionController", {"feedback.positionSource": 1}, None, None))
    out.append(("GearPair-period2", "GearPair", {"frequencyRatio": 1.5, "excitationForce": 0.2}, 200.0, None))
    out.append(("GearPair-chaotic", "GearPair", {"frequencyRatio": 2.0, "excitationForce": 0.5,
                                                  "dampingRatio": 0.02}, 200.0, None))
    return out


def run(args):
    case, name, start, stop, interval, fmu_dir, out_dir = args
    from fmpy import read_model_description, simulate_fmu

    path = str(Path(fmu_dir) / f"{name}.fmu")
    md = read_model_description(path)
    names = {v.name for v in md.modelVariables}
    unknown = set(start) - names
    if unknown:
        raise SystemExit(f"{case}: {name} has no variables {sorted(unknown)}")
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    exp = md.defaultExperiment
    rows = []
    error = ""

    try:
        r = simulate_fmu(path, start_values=start,
                         stop_time=stop if stop is not None else float(exp.stopTime),
                         output_interval=interval, output=outputs)
        rows = r
    except Exception as e:  # a discard ends fmpy's run: recorded, not hidden
        error = f"{type(e).__name__}: {e}"
    lines = [f"# {case}: {name} {sorted(start.items())}", f"# error: {error}",
             ",".join(["time"] + outputs)]
    for row in rows:
        lines.append(",".join(float(x).hex() for x in row))
    Path(out_dir, f"{case}.txt").write_text("\n".join(lines) + "\n")
    return case, len(rows), error


def dump(fmu_dir, out_dir):
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    jobs = [c + (fmu_dir, out_dir) for c in cases()]
    with ProcessPoolExecutor(2) as pool:
        for case, n, error in pool.map(run, jobs):
            print(f"{case}: {n} rows{' (' + error[:80] + ')' if error else ''}", flush=True)


def compare(a, b):
    differ = 0
    for fa in sorted(Path(a).glob("*.txt")):
        fb = Path(b) / fa.name
        if not fb.exists():
            print(f"{fa.stem}: missing in {b}")
            differ += 1
            continue
        la, lb = fa.read_text().splitlines(), fb.read_text().splitlines()
        if la == lb:
            print(f"{fa.stem}: identical ({len(la) - 3} rows)")
            continue
        differ += 1
        head = la[2].split(",")
        for k, (x, y) in enumerate(zip(la, lb)):
            if x != y:
                if k < 3:
                    print(f"{fa.stem}: header line {k} differs: {x[:100]!r} / {y[:100]!r}")
                else:
                    cols = [h for h, u, v in zip(head, x.split(","), y.split(",")) if u != v]
                    print(f"{fa.stem}: row {k - 3} differs in {len(cols)} columns: {cols[:6]}")
                break
        else:
            print(f"{fa.stem}: {len(la) - 3} rows against {len(lb) - 3}")
    print(f"{differ} cases differ")
    return differ


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "dump":
        dump(sys.argv[2], sys.argv[3])
    elif len(sys.argv) == 4 and sys.argv[1] == "compare":
        sys.exit(1 if compare(sys.argv[2], sys.argv[3]) else 0)
    else:
        sys.exit(__doc__)
