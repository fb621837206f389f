"""RK4's stable step per roller screw and model (issue 25), from runs: RK4 (solver.method 1) at
the default solver.fixedStep on each roller screw FMU and dynamics.model 0 to 2, the step
fmi2ExitInitializationMode names when it refuses, and the default experiment at that step
against DOPRI5's (the transmission error's peak to peak after the ramp). Writes the table into
the block rk4-stable-steps of fmu-pack/doc/physics.md (--write) or prints it.

    .venv/bin/python tests/bench/rk4_steps.py [--write]

FMUs from $FMU_DIR (default target/test-fmus). Each run in a child process (fmpy's logger
proxy keeps its last logger globally).
"""

import json
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))
from conftest import ROLLER_SCREWS, fmu_dir  # noqa: E402

CHILD = r"""
import json, sys, math
from fmpy import simulate_fmu, read_model_description
path, start, stop = sys.argv[1], json.loads(sys.argv[2]), sys.argv[3]
md = read_model_description(path)
stop = float(md.defaultExperiment.stopTime) if stop == "default" else float(stop)
step = float(md.defaultExperiment.stepSize)
msgs = []
def logger(env, name, status, category, message):
    msgs.append((status, message.decode()))
try:
    r = simulate_fmu(path, start_values=start, stop_time=stop, output_interval=step, logger=logger,
                     output=["time", "transmissionErrorPeakToPeak"])
    out = {"ok": True, "time": float(r["time"][-1]), "te": float(r["transmissionErrorPeakToPeak"][-1])}
except Exception as e:
    out = {"ok": False, "error": str(e)}
out["messages"] = [m for s, m in msgs if s >= 2]
print(json.dumps(out))
"""


def run(path, start, stop):
    p = subprocess.run([sys.executable, "-c", CHILD, path, json.dumps(start), stop],
                       capture_output=True, text=True, timeout=3600)
    return json.loads(p.stdout.strip().splitlines()[-1])


def one(name, model):
    path = str(fmu_dir() / f"{name}.fmu")
    xml = (ROOT / "modelDescription" / f"{name}.xml").read_text()
    m = re.search(r'name="solver.fixedStep" start="([^"]+)"', xml)
    default = float(m.group(1)) if m else 2e-5
    start = {"solver.method": 1, "dynamics.model": model}
    first = run(path, start, "0.001")
    named = None
    if not first["ok"]:
        text = " ".join(first["messages"])
        m = re.search(r"the largest stable step is ([0-9.e+-]+) s", text)
        if not m:
            raise SystemExit(f"{name} model {model}: refused without a step: {text}")
        named = float(m.group(1))
    h = named or default
    rk4 = run(path, {**start, "solver.fixedStep": h}, "default")
    dopri = run(path, {"dynamics.model": model}, "default")
    return name, model, default, named, h, rk4, dopri


def main():
    jobs = [(n, m) for n in ROLLER_SCREWS for m in (0, 1, 2)]
    with ThreadPoolExecutor(2) as ex:
        rows = list(ex.map(lambda a: one(*a), jobs))
    lines = ["| FMU | `dynamics.model` | RK4 at the default `solver.fixedStep` | largest stable step named | default experiment with RK4 at that step | TE peak to peak, RK4 / DOPRI5 |",
             "|---|---|---|---|---|---|"]
    for name, model, default, named, h, rk4, dopri in rows:
        init = f"refused at {default:g} s" if named else f"runs at {default:g} s"
        step = f"{named:g} s" if named else "(none)"
        if rk4["ok"]:
            result = f"completes ({rk4['time']:g} s)"
            te = f"{rk4['te'] * 1e6:.4f} / {dopri['te'] * 1e6:.4f} µm"
        else:
            msg = " ".join(rk4["messages"])[:160]
            result = f"fails: {msg or rk4['error'][:160]}"
            te = "-"
        lines.append(f"| `{name}` | {model} | {init} | {step} | {result} | {te} |")
    table = "\n".join(lines) + "\n"
    print(table)
    if "--write" in sys.argv:
        doc = ROOT / "fmu-pack" / "doc" / "physics.md"
        text = doc.read_text()
        pat = re.compile(r"(<!-- generated:begin rk4-stable-steps -->\n)(.*?)(<!-- generated:end rk4-stable-steps -->)", re.S)
        assert pat.search(text), "block rk4-stable-steps not found"
        doc.write_text(pat.sub(lambda m: m.group(1) + table + m.group(3), text))


if __name__ == "__main__":
    main()
