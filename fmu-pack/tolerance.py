"""Accuracy classes as a tolerance analysis: a seeded Monte Carlo of screws drawn within each
ISO 3408-3 positioning class (P1, P3, P5), for the inverted and the standard roller screw FMU.

Each draw is one screw: its errors drawn uniformly within the class's bounds (the table CLASSES
below and fmu-pack/doc/te_budget.md, which states every bound's source or marks it as our
assumption), run through the FMU's default experiment (1200 rpm, 20 kN, the load ramped over
the first drive revolution, two more revolutions). The lumped model (`dynamics.model` = 0)
takes every draw; the first few draws of each class run again at roller level
(`dynamics.model` = 1, with the class's gear grade, which the lumped model has no gears for).

What the FMU cannot express: ISO 3408-3's v_2pi p bounds the travel variation of the
*assembled* screw within one revolution. The FMUs' periodic lead errors are flank errors of
each member, met by every roller at its own angle: a once-per-revolution flank error averages
out of the travel over the equally spaced rollers (physics.md, Lead errors) and only loads the
rollers unevenly. So each draw also carries an assembled travel variation of peak to peak
V <= v_2pi p at a drawn phase, added to the FMU's transmission error as V/2 sin(phi + p) of the
drive angle phi, after the run. It is kinematic: the load mass it would accelerate (5 kg at
omega^2 V/2, about 0.2 N at 1200 rpm) changes the deflection by far less than a nanometre, so
adding it after the run is exact to that.

Reported per design and class (median, 95th percentile, worst over the draws): the TE peak to
peak over the window after the ramp, the dynamic TE (TE minus its least-squares line over the
travel: peak to peak and RMS), both with the assembled travel variation, the FMU's own dynamic
peak to peak without it (the flank errors, run-out and rollers only), and the load-sharing
factor (its largest value over the window).

usage: python fmu-pack/tolerance.py FMU_DIR OUT_DIR [--draws N] [--roller-draws M] [--seed S]
                                    [--workers W]
           writes OUT_DIR/tolerance.md, OUT_DIR/tolerance.json, OUT_DIR/te_budget_tolerance.png
       python fmu-pack/tolerance.py --publish OUT_DIR
           rewrites the block `tolerance` of fmu-pack/doc/te_budget.md from OUT_DIR/tolerance.md
           and copies the plot into fmu-pack/doc/
"""

import argparse
import concurrent.futures as cf
import json
import math
import multiprocessing as mp
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

# ISO 3408-3 positioning classes. v300 (per 300 mm) and v2pi (within one revolution): the values
# ball screw catalogues reproduce from ISO 3408-3, as leadAccuracyClass uses them (physics.md,
# Lead errors; references.md, ISO 3408-3). tir: radial run-out Z1 of the shaft and Z2 of the
# nut (total indicated run-out) after DIN ISO 3408-3, Steinmeyer's geometric tolerances for
# ground ball screws, row 25-32 mm (references.md; the inverted screw's 22.5 mm lies between
# the rows 16-20 and 25-32, the standard's 27 mm in the latter: the larger row for both).
# gear: the ISO 1328-1 grade of the synchronizing gears, our assumption (no standard ties a gear
# grade to a screw class): one grade per class step, P3 with grade 5 as accuracy.py.
CLASSES = {
    "P1": {"v300": 6e-6, "v2pi": 4e-6, "tir": 7e-6, "gear": 4},
    "P3": {"v300": 12e-6, "v2pi": 6e-6, "tir": 10e-6, "gear": 5},
    "P5": {"v300": 23e-6, "v2pi": 8e-6, "tir": 13e-6, "gear": 6},
}
# Roller pitch-diameter scatter: each roller within +-2 um, our assumption for a matched roller
# set (accuracy.py; no standard tolerance at hand), the same in every class so that the classes
# differ only by what the standard and the gear grade set.
ROLLER_DD = 2e-6
DESIGNS = {"InvertedRollerScrew": 9, "RollerScrew": 10}
MAX_ROLLERS = max(DESIGNS.values())
OUTPUTS = ["drive.angle", "transmissionError", "rigidPosition", "loadSharingFactor",
           "transmissionErrorPeakToPeak", "transmissionErrorDynamicPeakToPeak",
           "transmissionErrorDynamicRms"]
INTERVAL = 1e-4  # 500 samples per drive revolution at 1200 rpm
QUANTITIES = [("p2p", "TE peak to peak, with v2πp [µm]", 1e6), ("dyn_p2p", "dynamic TE peak to peak, with v2πp [µm]", 1e6),
              ("dyn_rms", "dynamic TE RMS, with v2πp [µm]", 1e6),
              ("fmu_dyn_p2p", "dynamic TE peak to peak, the FMU's own (no v2πp) [µm]", 1e6),
              ("load_sharing", "load-sharing factor, largest over the window", 1.0)]


def draw(cls, seed, index):
    """The errors of draw `index` of class `cls`: a dict of the FMU's start values for up to
    MAX_ROLLERS rollers and the assembled travel variation (peak to peak, phase). Its own
    generator from (seed, class, index), so a draw does not depend on which worker runs it or
    on N; the same draw for both designs (the nine-roller design uses the first nine rollers')
    and for every class (common random numbers: draw k of P5 is draw k of P1 with every error
    scaled to P5's bounds, same signs and phases, so the classes differ by their bounds and not
    by the sampling)."""
    c = CLASSES[cls]
    rng = np.random.default_rng([seed, index])
    u = rng.uniform
    values = {"leadAccuracyClass": 0,
              # cumulative deviation, either sign, |eps 300 mm| <= v300p
              "screwLeadDeviation": u(-1, 1) * c["v300"] / 0.3, "nutLeadDeviation": u(-1, 1) * c["v300"] / 0.3,
              # each member's once-per-revolution flank error, peak to peak <= v2pi p (as leadAccuracyClass)
              "screwLeadErrorAmplitude": u(0, 0.5) * c["v2pi"], "screwLeadErrorPhase": u(0, 2 * math.pi),
              "nutLeadErrorAmplitude": u(0, 0.5) * c["v2pi"], "nutLeadErrorPhase": u(0, 2 * math.pi),
              # eccentricity e = TIR / 2 at most
              "screwRunout": u(0, 0.5) * c["tir"], "screwRunoutPhase": u(0, 2 * math.pi),
              "nutRunout": u(0, 0.5) * c["tir"], "nutRunoutPhase": u(0, 2 * math.pi)}
    dd = u(-ROLLER_DD, ROLLER_DD, MAX_ROLLERS)
    travel = (u(0, 1) * c["v2pi"], u(0, 2 * math.pi))
    return values, [float(x) for x in dd], travel


def start_values(cls, seed, index, rollers, model):
    values, dd, _ = draw(cls, seed, index)
    values = {k: float(v) if k != "leadAccuracyClass" else v for k, v in values.items()}
    values.update({f"roller[{k + 1}].pitchDiameterDeviation": dd[k] for k in range(rollers)})
    values["dynamics.model"] = model
    if model != 0:
        values["gearAccuracyGrade"] = CLASSES[cls]["gear"]
    return values


def metrics(r, ramp, travel):
    """The window's statistics from the output series (after the ramp), with the assembled
    travel variation V/2 sin(phi + p) added to the transmission error."""
    w = r["time"] >= ramp - 1e-12
    phi, x = r["drive.angle"][w], r["rigidPosition"][w]
    te = r["transmissionError"][w] + 0.5 * travel[0] * np.sin(phi + travel[1])
    # The least-squares line over the travel (the samples are evenly spaced in time and, at the
    # constant speed after the ramp, in travel: the same line as detrend.rs's integral fit).
    b, a = np.polyfit(x, te, 1)
    res = te - (a + b * x)
    # The same fit without the travel variation: the sampled series against the FMU's own
    # statistic over every accepted step (a check of the sampling, kept in the JSON).
    own = r["transmissionError"][w]
    own = own - np.polyval(np.polyfit(x, own, 1), x)
    return {"p2p": float(te.max() - te.min()), "dyn_p2p": float(res.max() - res.min()),
            "series_dyn_p2p": float(own.max() - own.min()),
            "dyn_rms": float(np.sqrt(np.mean(res ** 2))),
            "fmu_p2p": float(r["transmissionErrorPeakToPeak"][-1]),
            "fmu_dyn_p2p": float(r["transmissionErrorDynamicPeakToPeak"][-1]),
            "fmu_dyn_rms": float(r["transmissionErrorDynamicRms"][-1]),
            "load_sharing": float(r["loadSharingFactor"][w].max())}


_EXTRACTED = {}


def run_one(task):
    """One draw in a worker: (fmu path, design, class, index, model, seed) -> its metrics.
    Each worker unpacks an FMU once."""
    from fmpy import extract, read_model_description
    from fmpy_checked import simulate_fmu

    fmu, design, cls, index, model, seed = task
    if fmu not in _EXTRACTED:
        d = extract(fmu, unzipdir=tempfile.mkdtemp(prefix="tolerance-"))
        md = read_model_description(d)
        ramp = next(float(v.start) for v in md.modelVariables if v.name == "ramp.duration")
        _EXTRACTED[fmu] = (d, float(md.defaultExperiment.stopTime), ramp)
    d, stop, ramp = _EXTRACTED[fmu]
    t0 = time.perf_counter()
    r = simulate_fmu(d, stop_time=stop, output_interval=INTERVAL, output=OUTPUTS,
                     start_values=start_values(cls, seed, index, DESIGNS[design], model))
    out = metrics(r, ramp, draw(cls, seed, index)[2])
    out.update({"design": design, "class": cls, "index": index, "model": model,
                "wall_s": time.perf_counter() - t0})
    return out


def tasks(fmu_dir, draws, roller_draws, seed):
    out = []
    for design in DESIGNS:
        fmu = str(Path(fmu_dir) / f"{design}.fmu")
        for cls in CLASSES:
            out += [(fmu, design, cls, i, 0, seed) for i in range(draws)]
            out += [(fmu, design, cls, i, 1, seed) for i in range(roller_draws)]
    return out


def run_all(todo, workers):
    """Every task on `workers` processes (spawned: the FMU's library loads in each), with a
    progress bar; the results in the tasks' order."""
    from tqdm import tqdm

    res = [None] * len(todo)
    if workers <= 1:
        for k, t in enumerate(tqdm(todo, desc="tolerance draws", mininterval=5)):
            res[k] = run_one(t)
        return res
    with cf.ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as ex:
        futures = {ex.submit(run_one, t): k for k, t in enumerate(todo)}
        for f in tqdm(cf.as_completed(futures), total=len(todo), desc="tolerance draws", mininterval=5):
            res[futures[f]] = f.result()
    return res


def summary(rows):
    """Median, 95th percentile and worst (largest) of each quantity."""
    out = {}
    for key, _, _ in QUANTITIES:
        v = np.array([r[key] for r in rows])
        out[key] = {"median": float(np.median(v)), "p95": float(np.percentile(v, 95)), "worst": float(v.max())}
    return out


def tables(data):
    """Markdown: one table per design and model level."""
    from case_matrix import _table

    md = []
    for design in DESIGNS:
        for model, label in ((0, "lumped model"), (1, "roller level (`dynamics.model` = 1)")):
            groups = data["summary"][design].get(str(model))
            if not groups:
                continue
            rows = []
            for cls, s in groups.items():
                n = s["draws"]
                for key, name, scale in QUANTITIES:
                    q = s[key]
                    fmt = (lambda x: f"{x * scale:.3f}") if scale != 1.0 else (lambda x: f"{x:.3f}")
                    rows.append([f"{cls} ({n})", name, fmt(q["median"]), fmt(q["p95"]), fmt(q["worst"])])
            md += [f"**{design}, {label}**", "",
                   _table(["class (draws)", "quantity", "median", "95th percentile", "worst"], rows), ""]
    return md


def plot(data, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(DESIGNS), 2, figsize=(10, 3.2 * len(DESIGNS)), squeeze=False)
    for row, design in zip(axes, DESIGNS):
        for ax, (key, name, scale) in zip(row, (QUANTITIES[1], QUANTITIES[4])):
            for cls in CLASSES:
                v = np.sort([r[key] * scale for r in data["draws"] if r["design"] == design
                             and r["class"] == cls and r["model"] == 0])
                if len(v):
                    ax.step(v, np.arange(1, len(v) + 1) / len(v), where="post", label=cls)
            ax.set_xlabel(name)
            ax.set_ylabel("fraction of draws")
            ax.set_title(f"{design}, lumped model", fontsize=9)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def reading(data):
    """What the lumped distributions say, in figures computed from them."""
    out = []
    for design in DESIGNS:
        g = data["summary"].get(design, {}).get("0")
        if not g or not {"P1", "P5"} <= set(g):
            continue
        own = max(g[c]["fmu_dyn_p2p"]["median"] / g[c]["dyn_p2p"]["median"] for c in g)
        out.append(f"{design}, lumped: the FMU's own dynamic TE (flank errors, run-out, rollers) is at most "
                   f"{own:.1%} of the dynamic TE with the assembled travel variation at the median of any class, "
                   f"so v2πp governs the dynamic TE; from P1 to P5 the median dynamic TE grows "
                   f"{g['P5']['dyn_p2p']['median'] / g['P1']['dyn_p2p']['median']:.2f}× and the median load-sharing "
                   f"factor from {g['P1']['load_sharing']['median']:.3f} to {g['P5']['load_sharing']['median']:.3f}.")
    return [" ".join(out), ""] if out else []


def markdown(data):
    a = data["args"]
    head = [f"Generated by `fmu-pack/tolerance.py` (`bash fmu-pack/run-experiments.sh --full` runs it with "
            f"{a['draws']} draws per class and {a['roller_draws']} at roller level; seed {a['seed']}). "
            "Each draw is one screw with its errors drawn uniformly within the class, run through the FMU's "
            "default experiment (1200 rpm, 20 kN resisting, one drive revolution of ramp and two more). "
            "The classes share their random numbers: draw k of P5 is draw k of P1 with every error scaled to "
            "P5's bounds (the same signs and phases), so the classes differ by their bounds, not by the sampling. "
            "The bounds drawn within, per class (P1 / P3 / P5):", "",
            "| error | P1 | P3 | P5 | source |", "| --- | --- | --- | --- | --- |"]
    c = CLASSES
    um = lambda k, f=1.0: " | ".join(f"{c[x][k] * f * 1e6:g} µm" for x in c)  # noqa: E731
    head += [f"| cumulative lead deviation of screw and of nut, ε · 300 mm, either sign | ±{um('v300').replace(' | ', ' | ±')} | ISO 3408-3 v300p (as `leadAccuracyClass`) |",
             f"| once-per-revolution flank lead error of each member, peak to peak (amplitude ≤ v2πp / 2), any phase | {um('v2pi')} | ISO 3408-3 v2πp (as `leadAccuracyClass`) |",
             f"| travel variation of the assembled screw within one revolution, peak to peak, any phase | {um('v2pi')} | ISO 3408-3 v2πp, added to the TE after the run |",
             f"| radial run-out of screw and of nut, TIR (eccentricity ≤ TIR / 2), any phase | {um('tir')} | Steinmeyer after DIN ISO 3408-3, Z1 and Z2, 25–32 mm |",
             f"| each roller's pitch-diameter deviation | ±{ROLLER_DD * 1e6:g} µm | ±{ROLLER_DD * 1e6:g} µm | ±{ROLLER_DD * 1e6:g} µm | our assumption (accuracy.py) |",
             "| synchronizing gears, ISO 1328-1 grade (roller level only; the grade's deviations as the FMU applies them) | "
             + " | ".join(str(c[x]["gear"]) for x in c) + " | our assumption |", ""]
    body = ["The assembled travel variation is what the FMU cannot express itself: its periodic lead errors are "
            "flank errors that each roller meets at its own angle, and a once-per-revolution flank error averages "
            "out of the travel over the equally spaced rollers (physics.md, Lead errors), loading the rollers "
            "unevenly instead. ISO 3408-3's v2πp bounds the travel of the assembled screw, so each draw adds "
            "V/2 sin(φ + p) of the drive angle φ to the FMU's transmission error after the run (kinematic: the "
            "5 kg load it would accelerate changes the deflection by far less than a nanometre). The statistics are "
            "taken from the output series at 0.1 ms after the ramp; the dynamic TE is the TE minus its "
            "least-squares line over the travel (`transmissionErrorDynamicPeakToPeak`'s definition). The FMU's own "
            "dynamic peak to peak (every accepted step, without the assembled travel variation) shows what the "
            "flank errors, run-out and rollers alone leave. The roller-level rows rerun the first draws of each "
            "class with every error and the class's gear grade (one representative roller per phase group, whose "
            "dynamics sees the mean of its group's errors; the load-sharing factor from the rollers solved in "
            "parallel). The two-stage FMU is not drawn: its stage 2 turns at a speed of its own, and the "
            "assembled travel variation of that stage would need the angle of its rotating member, which the FMU "
            "does not output (and its lumped runs cost about twice the single-stage ones).", ""]
    cdf = reading(data) + ["![Monte Carlo: dynamic TE peak to peak and load-sharing factor per class](te_budget_tolerance.png)", "",
           "*The distribution over the lumped-model draws of the dynamic TE peak to peak (with the assembled "
           "travel variation) and of the load-sharing factor, per class.*"]
    return "\n".join(head + body + tables(data) + cdf) + "\n"


def analyse(fmu_dir, out, draws, roller_draws, seed, workers):
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    todo = tasks(fmu_dir, draws, roller_draws, seed)
    print(f"  tolerance analysis: {len(todo)} runs ({draws} lumped and {roller_draws} roller-level draws per class, "
          f"{len(CLASSES)} classes, {len(DESIGNS)} designs) on {workers} worker(s) ...", flush=True)
    rows = run_all(todo, workers)
    data = {"args": {"draws": draws, "roller_draws": roller_draws, "seed": seed, "workers": workers},
            "classes": CLASSES, "roller_dd": ROLLER_DD, "draws": rows, "summary": {}}
    for design in DESIGNS:
        for model in (0, 1):
            for cls in CLASSES:
                g = [r for r in rows if r["design"] == design and r["model"] == model and r["class"] == cls]
                if g:
                    data["summary"].setdefault(design, {}).setdefault(str(model), {})[cls] = {"draws": len(g), **summary(g)}
    plot(data, out / "te_budget_tolerance.png")
    # The wall time stays in tolerance.json, not in the published page.
    data["wall_s"] = time.perf_counter() - t0
    (out / "tolerance.md").write_text(markdown(data))
    (out / "tolerance.json").write_text(json.dumps(data, indent=1))
    print(f"tolerance analysis in {data['wall_s']:.0f} s -> {out / 'tolerance.md'}, {out / 'tolerance.json'}", flush=True)
    return data


def publish(out):
    """The page's block from the run's tolerance.json (rendered again, so the text is this
    script's; the numbers are the run's), and the plot."""
    import experiments

    doc = experiments.DOC
    data = json.loads((out / "tolerance.json").read_text())
    (out / "tolerance.md").write_text(markdown(data))
    missing = experiments.rewrite_blocks(doc / "te_budget.md", {"tolerance": (out / "tolerance.md").read_text()})
    if missing:
        sys.exit(f"{doc / 'te_budget.md'} has no block `tolerance` (te_budget.py writes its markers)")
    shutil.copy(out / "te_budget_tolerance.png", doc / "te_budget_tolerance.png")
    print(f"  {doc / 'te_budget.md'} (block tolerance) and te_budget_tolerance.png updated", flush=True)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--publish", metavar="OUT_DIR")
    p.add_argument("fmu_dir", nargs="?")
    p.add_argument("out", nargs="?")
    p.add_argument("--draws", type=int, default=200)
    p.add_argument("--roller-draws", type=int, default=5)
    p.add_argument("--seed", type=int, default=3408)
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args()
    if a.publish:
        return publish(Path(a.publish))
    if not (a.fmu_dir and a.out):
        p.error("FMU_DIR and OUT_DIR are required (or --publish OUT_DIR)")
    analyse(Path(a.fmu_dir), Path(a.out), a.draws, a.roller_draws, a.seed, a.workers)


if __name__ == "__main__":
    main()
