"""The README's speed figures, measured: runs the in-process benchmark (`cargo bench --bench
speed`), the fmpy benchmark (`tests/bench/fmpy_speed.py`) and the servo axis's closed loop
(`tests/bench/closed_loop_share.py`, screw models 1 and 3) several times each and writes the
ranges over the runs into fmu-pack/doc/benchmarks.md (with every raw output). With --commands
it first times the README's commands into its block `command-times`: the quick
`run-experiments.sh` as a new user meets it (a fresh `git clone` of this checkout's HEAD, no
`.venv`, no cargo target: the Python environment and the build from scratch included),
`run-experiments.sh --full` and `tests/run.sh` each with a fresh cargo target folder and the
Python environment in place.

usage: python fmu-pack/bench.py [--runs N] [--commands | --commands-only [--tests-only | --first-run-only]]
    (--commands-only: time the commands and rewrite their block only; with --tests-only the
    test command alone, with --first-run-only the fresh clone's quick run alone, the other
    figures kept from their last timing)
    (build the FMUs first: cargo run --release -q -p fmu-pack -- dist)
"""

import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from experiments import ROOT, DOC, rewrite_blocks  # noqa: E402

JSON = DOC / "benchmarks.json"
# The hand-written sections of benchmarks.md that follow the generated blocks (`cargo bench
# --bench rhs`, `cargo bench --bench states`): a rewrite keeps them, from the first on.
KEPT = ("## Cost of one right-hand-side evaluation", "## FMU states and outputs")

# `cargo bench --bench speed` rows (tests/bench/speed.rs)
ROW = re.compile(
    r"^(\(\w\))?\s*(\w+)\s+(\d)\s+(DOPRI5|RK4 \S+|TRBDF2 \S+|IMPL \S+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+"
    r"(\d+)\s+(\d+)\s+(\d+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+(-?[\d.]+)\s+(\d+)")
# `cargo bench --bench solvers` rows (tests/bench/solvers.rs): accuracy against a tight reference
SOLVER_ROW = re.compile(r"^(\d):(\d):(\S+)\s+([\d.]+)\s+([\d.]+)\s+(\d+)\s+(\d+)\s+(\d+)\s+(\d+)\s+([\d.]+)\s+"
                        r"([\d.]+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)(\s+FAILED)?$")
SOLVER_CONFIGS = {
    "InvertedRollerScrew": ["1:0:1e-6", "1:2:1e-3", "2:0:1e-6", "2:2:1e-3", "3:0:1e-6", "4:0:1e-6", "0:0:1e-6",
                            "0:1:1e-6:2e-5", "0:2:1e-4", "0:5:1e-6:1e-3"],
    "RollerScrew": ["1:0:1e-6", "1:2:1e-3", "3:0:1e-6", "0:2:1e-4"],
    "TwoStageRollerScrew": ["1:0:1e-6", "1:2:1e-3", "3:0:1e-6", "0:2:1e-4"],
}
METHOD = {"0": "DOPRI5", "1": "RK4", "2": "TR-BDF2", "5": "fixed-step implicit"}


def machine():
    lines = Path("/proc/cpuinfo").read_text().splitlines()
    name = next((l.split(":", 1)[1].strip() for l in lines if l.startswith("model name")), "unknown CPU")
    return f"{name}, {sum(1 for l in lines if l.startswith('processor'))} cores"


def in_process():
    out = subprocess.run(["cargo", "bench", "-q", "--bench", "speed"], cwd=ROOT, capture_output=True,
                         text=True, check=True).stdout
    rows = {}
    for line in out.splitlines():
        m = ROW.match(line)
        if m:
            key = f"{m.group(2)} model {m.group(3)} {m.group(4)}"
            rows[key] = {"rt": float(m.group(8)), "rhs": int(m.group(9)), "steps": int(m.group(10)),
                         "ns_rhs": float(m.group(12)), "worst_ms": float(m.group(14)) / 1e3,
                         "jac": int(m.group(16)), "sim": float(m.group(5)),
                         "failed": line.rstrip().endswith("FAILED")}
    return out, rows


def solver_accuracy():
    """Accuracy of each solver setting against a tight reference (deterministic: counts and
    deviations do not depend on the machine's speed)."""
    outs, rows = [], []
    for fmu, configs in SOLVER_CONFIGS.items():
        out = subprocess.run(["cargo", "bench", "-q", "--bench", "solvers", "--", fmu, *configs], cwd=ROOT,
                             capture_output=True, text=True, check=True).stdout
        outs.append(out)
        for line in out.splitlines():
            m = SOLVER_ROW.match(line.strip())
            if m:
                p = m.group(3).split(":")
                rows.append({"fmu": fmu, "model": int(m.group(1)), "method": METHOD.get(m.group(2), m.group(2)),
                             "rtol": p[0], "fixed": p[1] if len(p) > 1 else None, "rt": float(m.group(5)),
                             "rhs": int(m.group(6)), "jac": int(m.group(7)), "steps": int(m.group(8)),
                             "te": float(m.group(11)), "eff": float(m.group(12)), "fs": float(m.group(13)),
                             "fn": float(m.group(14)), "energy": float(m.group(15)),
                             "failed": m.group(16) is not None})
    return outs, rows


def through_fmpy():
    out = subprocess.run([sys.executable, str(ROOT / "tests" / "bench" / "fmpy_speed.py"), str(ROOT / "dist")],
                         capture_output=True, text=True, check=True).stdout
    rows = {}
    for line in out.splitlines():
        p = line.split()
        if len(p) >= 7 and p[0].isdigit():
            rows[f"model {p[0]}"] = {"rt": float(p[-3]), "best_ms": float(p[-5]), "init_ms": float(p[-2])}
    return out, rows


# `tests/bench/closed_loop_share.py` rows: the servo axis's closed loop, per screw model
LOOP_ROW = re.compile(r"^screw model (\d) run \d+: loop ([\d.]+) s for ([\d.]+) s .*? screw ([\d.]+) s "
                      r"\(.*?\); master's own ([\d.]+) s \(\d+%\); screw counters (\{.*\})$")


def closed_loop():
    """The servo axis's closed loop (0.5 s at 0.1 ms), screw models 1 and 3: the time inside
    the screw's fmi2DoStep, the master's own, and the screw's counts."""
    out = subprocess.run([sys.executable, str(ROOT / "tests" / "bench" / "closed_loop_share.py"),
                          "--fmu-dir", str(ROOT / "dist"), "--runs", "1", "--models", "1", "3"],
                         capture_output=True, text=True, check=True).stdout
    rows = {}
    for line in out.splitlines():
        m = LOOP_ROW.match(line.strip())
        if m:
            counts = json.loads(m.group(6).replace("'", '"'))
            rows[f"model {m.group(1)}"] = {"loop": float(m.group(2)), "sim": float(m.group(3)),
                                           "screw": float(m.group(4)), "master": float(m.group(5)),
                                           "steps": int(counts["solver.stepCount"]),
                                           "rhs": int(counts["solver.rhsEvaluations"]),
                                           "iterations": int(counts["solver.equilibriumIterations"])}
    return out, rows


def rng(values, fmt):
    lo, hi = min(values), max(values)
    return format(lo, fmt) if format(lo, fmt) == format(hi, fmt) else f"{format(lo, fmt)} to {format(hi, fmt)}"


def time_command(cmd, env, cwd=ROOT):
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, env=env, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def time_first_run():
    """The quick run-experiments.sh in a fresh clone of HEAD: no .venv, no target folder."""
    with tempfile.TemporaryDirectory() as tmp:
        clone = Path(tmp) / "clone"
        subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
        env = {k: v for k, v in os.environ.items() if k not in ("CARGO_TARGET_DIR", "VIRTUAL_ENV")}
        print(f"timing bash fmu-pack/run-experiments.sh in a fresh clone ({clone}) ...", flush=True)
        return time_command(["bash", "fmu-pack/run-experiments.sh"], env, cwd=clone)


def command_times(cm):
    s, d = cm["seconds"], cm.get("dates", {})

    def when(k):
        return f" ({d[k]})" if k in d and len(set(d.values())) > 1 else ""

    same = f" on {next(iter(d.values()))}" if d and len(set(d.values())) == 1 else ""
    return (
        f"Measured by `python fmu-pack/bench.py --commands`{same} ({cm['machine']}, shared with other jobs, "
        f"so the figures move with their load): the quick `run-experiments.sh` on a fresh clone, the "
        f"Python environment (downloads) and the cargo build from scratch included, "
        f"{s['first_run'] / 60:.1f} min{when('first_run')}; with a fresh cargo target folder and the "
        f"Python environment in place, `run-experiments.sh --full` {s['study'] / 60:.1f} min{when('study')} "
        f"and `tests/run.sh` {s['tests'] / 60:.1f} min{when('tests')}. Later runs rebuild only what "
        f"changed.")


def main():
    runs = int(sys.argv[sys.argv.index("--runs") + 1]) if "--runs" in sys.argv else 3
    data = json.loads(JSON.read_text()) if JSON.exists() else {}
    data["machine"] = machine()
    if "--commands" in sys.argv or "--commands-only" in sys.argv:
        # --tests-only / --first-run-only: time that command alone and keep the others'
        # figures measured before (the full study takes three times as long as the tests).
        only = "tests" if "--tests-only" in sys.argv else "first_run" if "--first-run-only" in sys.argv else None
        old = data.get("commands", {})
        times = dict(old.get("seconds", {})) if only else {}
        dates = dict(old.get("dates", {k: old["date"] for k in times} if "date" in old else {})) if only else {}
        # Before the quick run was split off, "experiments" timed the whole study (its stages
        # are those of --full).
        if "study" not in times and "experiments" in times:
            times["study"] = times.pop("experiments")
            dates["study"] = dates.pop("experiments", old.get("date"))
        commands = (("study", ["bash", "fmu-pack/run-experiments.sh", "--full", tempfile.mkdtemp()]),
                    ("tests", ["bash", "tests/run.sh"]))
        for name, cmd in commands:
            if only and name != only:
                continue
            with tempfile.TemporaryDirectory() as target:
                env = dict(os.environ, CARGO_TARGET_DIR=target)
                print(f"timing {' '.join(cmd)} with a fresh cargo target folder ...", flush=True)
                times[name] = time_command(cmd, env)
                dates[name] = time.strftime("%Y-%m-%d")
                print(f"  {times[name]:.0f} s", flush=True)
        if only in (None, "first_run"):
            times["first_run"] = time_first_run()
            dates["first_run"] = time.strftime("%Y-%m-%d")
            print(f"  {times['first_run']:.0f} s", flush=True)
        data["commands"] = {"seconds": times, "machine": data["machine"], "dates": dates}
        if "--commands-only" in sys.argv:
            JSON.write_text(json.dumps(data, indent=1))
            rewrite_blocks(ROOT / "README.md", {"command-times": command_times(data["commands"])})
            return
    raw, cargo, fmpy, loop = [], [], [], []
    for k in range(runs):
        print(f"in-process benchmark, run {k + 1}/{runs} (cargo bench --bench speed) ...", flush=True)
        out, rows = in_process()
        raw.append(out)
        cargo.append(rows)
        print(f"fmpy benchmark, run {k + 1}/{runs} (tests/bench/fmpy_speed.py) ...", flush=True)
        out, rows = through_fmpy()
        raw.append(out)
        fmpy.append(rows)
        print(f"closed loop, run {k + 1}/{runs} (tests/bench/closed_loop_share.py) ...", flush=True)
        out, rows = closed_loop()
        raw.append(out)
        loop.append(rows)
    print("solver accuracy (cargo bench --bench solvers) ...", flush=True)
    solver_raw, accuracy = solver_accuracy()
    raw += solver_raw
    data["runs"] = runs
    data["cargo"], data["fmpy"], data["accuracy"], data["loop"] = cargo, fmpy, accuracy, loop
    data["date"] = time.strftime("%Y-%m-%d")
    JSON.write_text(json.dumps(data, indent=1))

    def c(key, field, fmt):
        return rng([r[key][field] for r in cargo], fmt)

    def f(key, fmt=".2f"):
        return rng([r[key]["rt"] for r in fmpy], fmt)

    inv = "InvertedRollerScrew model"
    lines = [
        f"Measured by `python fmu-pack/bench.py` on {data['date']} ({data['machine']}; one core used per run), "
        f"ranges over {runs} runs of each benchmark; real-time factor = simulated time / wall time.",
        "",
        "In process (`cargo bench --bench speed`: `Model::step` as `fmi2DoStep` runs it, 1 ms communication step, best of 3 per run):",
        "",
        "| case | real-time factor | ns per evaluation | worst 1 ms step |",
        "|---|---|---|---|",
        f"| InvertedRollerScrew, roller level, 1 roller (default), adaptive | {c(inv + ' 1 DOPRI5', 'rt', '.2f')}× "
        f"({c(inv + ' 1 DOPRI5', 'rhs', 'd')} evaluations, {c(inv + ' 1 DOPRI5', 'steps', 'd')} steps) | "
        f"{c(inv + ' 1 DOPRI5', 'ns_rhs', '.0f')} | {c(inv + ' 1 DOPRI5', 'worst_ms', '.2f')} ms |",
        f"| InvertedRollerScrew, roller level, every roller (9), adaptive | {c(inv + ' 2 DOPRI5', 'rt', '.2f')}× | "
        f"{c(inv + ' 2 DOPRI5', 'ns_rhs', '.0f')} | {c(inv + ' 2 DOPRI5', 'worst_ms', '.2f')} ms |",
    ]
    # The quasi-static roller level (experimental), its rows when the benchmark has them.
    for model, what in (("3", "1 roller"), ("4", "every roller (9)")):
        key = f"{inv} {model} DOPRI5"
        if all(key in r for r in cargo):
            lines.append(
                f"| InvertedRollerScrew, quasi-static roller level ({model}), {what}, adaptive | "
                f"{c(key, 'rt', '.2f')}× ({c(key, 'rhs', 'd')} evaluations, {c(key, 'steps', 'd')} steps) | "
                f"{c(key, 'ns_rhs', '.0f')} | {c(key, 'worst_ms', '.2f')} ms |")
    rk4_1 = next(k for k in cargo[0] if k.startswith(inv + " 1 RK4"))
    rk4_0 = next(k for k in cargo[0] if k.startswith(inv + " 0 RK4"))
    # A run whose step failed (fmi2Discard) has no real-time factor: say so instead.
    failed = any(r[k]["failed"] for r in cargo for k in r)
    assert not any(r[k]["failed"] for r in cargo for k in r if k != rk4_1), "a benchmark case failed"
    rk4_rt = "fails (fmi2Discard)" if failed else f"{c(rk4_1, 'rt', '.2f')}×"
    lines += [
        f"| InvertedRollerScrew, roller level, 1 roller, {rk4_1.split()[-1]} s RK4 | {rk4_rt} | "
        f"{c(rk4_1, 'ns_rhs', '.0f')} | {c(rk4_1, 'worst_ms', '.2f')} ms |",
        f"| InvertedRollerScrew, lumped, {rk4_0.split()[-1]} s RK4 (real-time profile) | {c(rk4_0, 'rt', '.0f')}× | "
        f"{c(rk4_0, 'ns_rhs', '.0f')} | {c(rk4_0, 'worst_ms', '.2f')} ms |",
        f"| RollerScrew, roller level, 1 roller | {c('RollerScrew model 1 DOPRI5', 'rt', '.2f')}× | "
        f"{c('RollerScrew model 1 DOPRI5', 'ns_rhs', '.0f')} | {c('RollerScrew model 1 DOPRI5', 'worst_ms', '.2f')} ms |",
        f"| TwoStageRollerScrew, roller level, 1 roller per stage | {c('TwoStageRollerScrew model 1 DOPRI5', 'rt', '.2f')}× | "
        f"{c('TwoStageRollerScrew model 1 DOPRI5', 'ns_rhs', '.0f')} | "
        f"{c('TwoStageRollerScrew model 1 DOPRI5', 'worst_ms', '.2f')} ms |",
        f"| InvertedRollerScrew, roller level, 1 roller, TR-BDF2 rtol 1e-3 | {c(inv + ' 1 TRBDF2 1e-3', 'rt', '.2f')}× "
        f"({c(inv + ' 1 TRBDF2 1e-3', 'jac', 'd')} Jacobians) | {c(inv + ' 1 TRBDF2 1e-3', 'ns_rhs', '.0f')} | "
        f"{c(inv + ' 1 TRBDF2 1e-3', 'worst_ms', '.2f')} ms |",
        f"| InvertedRollerScrew, roller level, every roller (9), TR-BDF2 rtol 1e-3 | {c(inv + ' 2 TRBDF2 1e-3', 'rt', '.2f')}× "
        f"({c(inv + ' 2 TRBDF2 1e-3', 'jac', 'd')} Jacobians) | {c(inv + ' 2 TRBDF2 1e-3', 'ns_rhs', '.0f')} | "
        f"{c(inv + ' 2 TRBDF2 1e-3', 'worst_ms', '.2f')} ms |",
        f"| InvertedRollerScrew, lumped, TR-BDF2 rtol 1e-4 | {c(inv + ' 0 TRBDF2 1e-4', 'rt', '.0f')}× | "
        f"{c(inv + ' 0 TRBDF2 1e-4', 'ns_rhs', '.0f')} | {c(inv + ' 0 TRBDF2 1e-4', 'worst_ms', '.2f')} ms |",
        f"| InvertedRollerScrew, lumped, fixed-step implicit, one 1e-3 s substep per call (real-time profile) | "
        f"{c(inv + ' 0 IMPL 1e-3', 'rt', '.0f')}× | {c(inv + ' 0 IMPL 1e-3', 'ns_rhs', '.0f')} | "
        f"{c(inv + ' 0 IMPL 1e-3', 'worst_ms', '.2f')} ms |",
        "",
        "Through fmpy (`tests/bench/fmpy_speed.py`: the inverted default experiment as `simulate_fmu` runs it, "
        "output every 0.1 ms, default adaptive solver, best of 3 per run, extraction and initialization included):",
        "",
        "| `dynamics.model` | real-time factor | wall time of the call |",
        "|---|---|---|",
        f"| 1 (roller level, 1 roller, default) | {f('model 1')}× | {rng([r['model 1']['best_ms'] for r in fmpy], '.0f')} ms |",
        f"| 2 (every roller) | {f('model 2')}× | {rng([r['model 2']['best_ms'] for r in fmpy], '.0f')} ms |",
        f"| 0 (lumped: what fmpy itself costs) | {f('model 0')}× | {rng([r['model 0']['best_ms'] for r in fmpy], '.0f')} ms |",
    ]
    lines += [
        "",
        "The servo axis's closed loop (`tests/bench/closed_loop_share.py`: PositionController, ServoMotor, "
        "InvertedRollerScrew and LoadProfile through fmpy's FMI calls, the project's master, Jacobi, the 10 mm move "
        "against 20 kN, 0.5 s at the 0.1 ms communication step; one run per model and benchmark run):",
        "",
        "| screw `dynamics.model` | inside the screw's `fmi2DoStep` | real-time factor there | master's own | "
        "screw steps / evaluations / equilibrium iterations |",
        "|---|---|---|---|---|",
    ]
    for model in ("model 1", "model 3"):
        if all(model in r for r in loop):
            v = [r[model] for r in loop]
            lines.append(
                f"| {model.split()[1]} | {rng([x['screw'] for x in v], '.2f')} s | "
                f"{rng([x['sim'] / x['screw'] for x in v], '.2f')}× | {rng([x['master'] for x in v], '.2f')} s | "
                f"{v[0]['steps']} / {v[0]['rhs']} / {v[0]['iterations']} |")
    lines += [
        "",
        "Accuracy and counts (`cargo bench --bench solvers`: each FMU's default experiment, 1 ms communication "
        "step, against DOPRI5 at rtol 1e-9; the largest deviation over all communication points of the "
        "transmission error, and relative to the reference's largest value of the efficiency and the screw- and "
        "nut-side contact forces; the energy account's residual over the drive work; evaluations and Jacobians "
        "per simulated second, which machine noise cannot move):",
        "",
        "| FMU | model | solver | real-time factor | evaluations / s | Jacobians / s | TE deviation | efficiency | "
        "screw force | nut force | energy residual |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    stops = {"InvertedRollerScrew": 0.2, "RollerScrew": 0.2, "TwoStageRollerScrew": 2.7}
    for r in accuracy:
        setting = f"{r['method']} rtol {r['rtol']}" if r["method"] not in ("RK4", "fixed-step implicit") \
            else f"{r['method']} {r['fixed']} s"
        sim = stops[r["fmu"]]
        lines.append(
            f"| {r['fmu']} | {r['model']} | {setting} | "
            f"{'FAILED' if r['failed'] else format(r['rt'], '.2f') + '×'} | {r['rhs'] / sim:.3g} | {r['jac'] / sim:.3g} | "
            f"{r['te']:.4f} um | {r['eff']:.1e} | {r['fs']:.1e} | {r['fn']:.1e} | {r['energy']:.1e} |")
    perf = "\n".join(lines)
    # The sections written by hand below the generated ones (from the first of KEPT on).
    doc = DOC / "benchmarks.md"
    before = doc.read_text() if doc.exists() else ""
    starts = [before.index(k) for k in KEPT if k in before]
    kept = before[min(starts):] if starts else ""
    doc.write_text(
        "# Benchmarks\n\nWritten by `python fmu-pack/bench.py`.\n\n" + perf + "\n\n## Raw outputs\n\n"
        + "\n".join("```\n" + r.rstrip() + "\n```\n" for r in raw) + ("\n" + kept if kept else ""))
    # The figures live in benchmarks.md; the README links to it and quotes the command times.
    if "commands" in data:
        rewrite_blocks(ROOT / "README.md", {"command-times": command_times(data["commands"])})
    print(perf)


if __name__ == "__main__":
    main()
