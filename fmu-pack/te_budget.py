"""Transmission-error budget: what each modelled source contributes, for every roller screw FMU.

For the standard and the inverted FMU, at 300 and 1200 rpm and at 5 and 20 kN, the
transmission error (peak to peak and the amplitudes at the main orders, the FMU's own
statistics over every accepted integrator step after the ramp) with perfect geometry and with
the accuracy case of accuracy.py; at the baseline (1200 rpm, 20 kN) also each source alone.
For the two-stage FMU, at its default operating point: each stage's errors alone and both
together, to show how the stages' errors add. Each run ramps speed and load in over the first
drive revolution and runs for as long again, two more revolutions (case_matrix.py's protocol); the two-stage runs
its default experiment.

usage: python fmu-pack/te_budget.py FMU_DIR OUT_DIR
    writes OUT_DIR/te_budget.md (published into fmu-pack/doc/validation.md's companion page
    fmu-pack/doc/te_budget.md), OUT_DIR/te_budget.json and, per FMU, OUT_DIR/<id>_te_accuracy.png
    (the default experiment with the accuracy case: transmission error and its spectrum).
"""

import json
import math
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
from fmpy import read_model_description  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import accuracy  # noqa: E402
from fmpy_checked import simulate_fmu  # noqa: E402  (raises on a Discard)
from case_matrix import _table  # noqa: E402
import experiments  # noqa: E402

# Every roller simulated: with one representative per phase group the run-out and the rollers'
# own errors average out of the dynamics (physics.md, Manufacturing errors).
MODEL = {"dynamics.model": 2}
ROLLERS = {"InvertedRollerScrew": 9, "RollerScrew": 10}
# The modelled physics that is not a manufacturing error, switched off one at a time against
# the default (both on).
PHYSICS = [("neither (continuous engagement, rigid member)", {"discreteEngagement": False, "memberCompliance": False}),
           ("discrete engagement only", {"memberCompliance": False}),
           ("member compliance only", {"discreteEngagement": False})]
POINTS = [(300, 5000.0), (300, 20000.0), (1200, 5000.0), (1200, 20000.0)]
FMUS = ["InvertedRollerScrew", "RollerScrew"]
ORDERS = [("1", "transmissionErrorDriveOrder"), ("orbit", "transmissionErrorOrbitOrder"),
          ("roller pass", "transmissionErrorRollerPassOrder"), ("spin", "transmissionErrorSpinOrder"),
          ("mesh", "transmissionErrorMeshOrder"), ("engagement", "transmissionErrorEngagementOrder")]
STATS = ["transmissionErrorPeakToPeak", "transmissionErrorMean", "loadSharingFactor"] + [o for _, o in ORDERS]


def _check(fmu, values):
    names = {v.name for v in read_model_description(str(fmu)).modelVariables}
    missing = [k for k in values if k not in names]
    if missing:
        raise SystemExit(f"{fmu.name} has no variable {', '.join(missing)}")


def run(fmu, rpm=None, load=None, extra=None, output=None, interval=None, model=None):
    """One run; with rpm and load, case_matrix.py's protocol, else the default experiment."""
    start = {**(MODEL if model is None else model), **(extra or {})}
    kw = {}
    if rpm is not None:
        omega = rpm * 2 * math.pi / 60
        ramp = 4 * math.pi / omega
        start.update({"drive.speedCommand": omega, "load.force": -float(load), "ramp.duration": ramp})
        kw["stop_time"] = 2 * ramp
        kw["output_interval"] = interval or ramp / 20
    elif interval:
        kw["output_interval"] = interval
    _check(fmu, start)
    return simulate_fmu(str(fmu), start_values=start, output=output or STATS, **kw)


def stats(r, prefix=""):
    out = {"p2p_um": float(r[prefix + "transmissionErrorPeakToPeak"][-1] * 1e6),
           "mean_um": float(r[prefix + "transmissionErrorMean"][-1] * 1e6)}
    if prefix + "loadSharingFactor" in r.dtype.names:
        out["load_sharing"] = float(r[prefix + "loadSharingFactor"][-1])
    for label, name in ORDERS:
        out[label] = float(r[prefix + name][-1] * 1e6)
    return out


def _orders(s):
    return " / ".join(f"{s[label]:.2g}" for label, _ in ORDERS)


def two_stage(fmu, data, out):
    """Markdown lines: the two-stage default with each stage's accuracy case alone and both; also
    writes its accuracy-case spectrum plot. The default model (one representative roller per
    phase group), as every roller of both stages would take minutes."""
    print("  TwoStageRollerScrew: default experiment, perfect, each stage's accuracy case, both ...", flush=True)
    one = accuracy.case(11, "stage1.")
    two = accuracy.case(10, "stage2.")
    cases = [("perfect", {}), ("stage 1 accuracy case", one), ("stage 2 accuracy case", two),
             ("both stages", {**one, **two})]
    res = {}
    for label, values in cases:
        res[label] = stats(run(fmu, extra=values, interval=0.01, model={}))
    data["two_stage"] = res
    p, s1, s2, b = (res[k] for k, _ in cases)
    rows = [[label, f"{r['p2p_um']:.4f}", _orders(r), f"{r['mean_um'] - p['mean_um']:+.4f}"] for label, r in res.items()]
    rows.append(["sum of the two stages' shifts", "", "", f"{s1['mean_um'] + s2['mean_um'] - 2 * p['mean_um']:+.4f}"])
    r = run(fmu, extra=cases[-1][1], interval=1e-4, model={},
            output=["drive.angle", "transmissionError", "orbitOrder", "rollerPassOrder", "spinOrder", "meshOrder", "engagementOrder",
                    *STATS])
    experiments.plot_te("TwoStageRollerScrew, accuracy case on both stages", r, _ramp(fmu)).savefig(
        out / "TwoStageRollerScrew_te_accuracy.png", dpi=110)
    return ["## TwoStageRollerScrew: how the stages' errors add", "",
            "Default experiment (800 deg/s, 100 kN, statistics from the end of the ramp to 2.7 s), the default "
            "model (one representative roller per phase group: the run-out and the rollers' own errors average out "
            "of its dynamics, so what shows here is the lead errors and the gears). The push rod's transmission "
            "error is the sum of the two stages' deflections (the stages are in series, each moving its translating "
            "member by its own lead), so each stage's errors enter with their own orders and the shifts of the mean "
            "add:", "",
            _table(["case", "p2p [µm]", "orders of stage 1: 1 / orbit / pass / spin / mesh / engagement [µm]",
                    "mean shift from perfect [µm]"], rows), ""]


def _ramp(fmu):
    return float(next(v.start for v in read_model_description(str(fmu)).modelVariables if v.name == "ramp.duration"))


def _src_row(label, s):
    return [label, f"{s['p2p_um']:.4f}", _orders(s), f"{s['mean_um']:.3f}", f"{s.get('load_sharing', 1.0):.3f}"]


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    fmu_dir, out = Path(sys.argv[1]), Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    data = {"accuracy": accuracy.TEXT, "points": {}, "sources": {}}
    md = ["# Transmission-error budget", "",
          "Generated by `fmu-pack/te_budget.py` from today's FMUs, every roller simulated (`dynamics.model` = 2). "
          "The FMU's statistics over every accepted integrator step after the ramp (one drive revolution of ramp, "
          "two more revolutions). Orders are per drive revolution: 1, roller orbit, roller pass, roller spin (one "
          "thread ridge passes each contact per roller revolution), gear mesh, thread engagement (physics.md, Transmission error "
          "spectrum). Perfect geometry means the defaults: discrete thread engagement and member compliance on, "
          "no manufacturing errors. The accuracy case: " + accuracy.TEXT + ".", ""]
    for name in FMUS:
        fmu = fmu_dir / f"{name}.fmu"
        n = ROLLERS[name]
        full = accuracy.case(n)
        rows, pts = [], []
        for rpm, load in POINTS:
            print(f"  {name}: {rpm} rpm, {load / 1e3:.0f} kN, perfect and accuracy case ...", flush=True)
            p = stats(run(fmu, rpm, load))
            a = stats(run(fmu, rpm, load, full))
            pts.append({"rpm": rpm, "load_N": load, "perfect": p, "accuracy": a})
            rows.append([f"{rpm} rpm, {load / 1e3:.0f} kN", f"{p['p2p_um']:.4f}", _orders(p),
                         f"{a['p2p_um']:.4f}", _orders(a), f"{a['mean_um'] - p['mean_um']:+.3f}",
                         f"{a.get('load_sharing', 1.0):.3f}"])
        data["points"][name] = pts
        md += [f"## {name}", "",
               _table(["operating point", "p2p, perfect [µm]", "orders 1 / orbit / pass / spin / mesh / engagement, perfect [µm]",
                       "p2p, accuracy case [µm]", "orders, accuracy case [µm]", "mean shift [µm]",
                       "load-sharing factor, accuracy case"], rows), ""]
        rows, src = [], []
        base = next(x["perfect"] for x in pts if x["rpm"] == 1200 and x["load_N"] == 20000.0)
        rows.append(_src_row("defaults (perfect geometry)", base))
        for label, values in PHYSICS + accuracy.sources(n):
            print(f"  {name}: baseline with {label} ...", flush=True)
            s = stats(run(fmu, 1200, 20000.0, values))
            src.append({"source": label, "values": values, **s})
            rows.append(_src_row(label, s))
        rows.append(_src_row("accuracy case (all four errors)",
                             next(x["accuracy"] for x in pts if x["rpm"] == 1200 and x["load_N"] == 20000.0)))
        data["sources"][name] = src
        md += ["What each source contributes at 1200 rpm, 20 kN: the physics switched off against the defaults, "
               "then each manufacturing error alone on top of the defaults. The member's compliance tilts the "
               "transmission error with the stroke and a cumulative lead deviation drifts it, so both show in the peak "
               "to peak but not in the orders (the spectrum takes out the line over the window).", "",
               _table(["source", "p2p [µm]", "orders 1 / orbit / pass / spin / mesh / engagement [µm]", "mean [µm]",
                       "load-sharing factor"], rows), ""]
        print(f"  {name}: default experiment with the accuracy case (spectrum plot) ...", flush=True)
        r = run(fmu, extra=full, interval=1e-5,
                output=["drive.angle", "transmissionError", "orbitOrder", "rollerPassOrder", "spinOrder",
                        "meshOrder", "engagementOrder", *STATS])
        fig = experiments.plot_te(f"{name}, accuracy case, every roller", r, _ramp(fmu))
        fig.savefig(out / f"{name}_te_accuracy.png", dpi=110)
        data.setdefault("default_accuracy", {})[name] = stats(r)
    md += two_stage(fmu_dir / "TwoStageRollerScrew.fmu", data, out)
    # The Monte Carlo of the accuracy classes: fmu-pack/tolerance.py --publish fills the block.
    md += ["## Accuracy classes as a tolerance analysis", "", "<!-- generated:begin tolerance -->",
           "(written by `python fmu-pack/tolerance.py --publish RESULTS`)", "<!-- generated:end tolerance -->", ""]
    # The wall time stays in te_budget.json (the results folder): te_budget.md is published as
    # fmu-pack/doc/te_budget.md, which changes only with a model figure.
    data["wall_s"] = time.perf_counter() - t0
    (out / "te_budget.md").write_text("\n".join(md) + "\n")
    (out / "te_budget.json").write_text(json.dumps(data, indent=1))
    print(f"te budget in {data['wall_s']:.0f} s -> {out / 'te_budget.md'}, {out / 'te_budget.json'}")


if __name__ == "__main__":
    main()
