"""Seed 000's nonlinear vibration study, reproduced as far as our models allow, with the
`nonlinear` package on the FMUs:

1. the GearPair FMU: bifurcation diagram over the frequency ratio (up and down sweeps with
   continuation, and fresh starts from several initial conditions: the global diagram), the
   responses at a periodic, a period-2 and a chaotic point (time history, spectrum, phase
   portrait, Poincare section, largest Lyapunov exponent), and the basins of attraction by
   simple cell mapping at a point where attractors coexist;
2. the standard FMU at roller level: the roller gears' dynamic transmission error against the
   drive speed, with the frequency ratios that correspond (see roller_study below).

Writes figures, tables (Parquet and CSV) and nonlinear_study.json into the results folder;
with --publish, copies the figures into fmu-pack/doc/ and rewrites the generated blocks of
fmu-pack/doc/nonlinear.md from a finished run.

usage: python fmu-pack/nonlinear_study.py FMU_DIR RESULTS_DIR [--workers N]
       python fmu-pack/nonlinear_study.py --publish RESULTS_DIR
"""

import argparse
import json
import math
import shutil
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import experiments  # noqa: E402  (rewrite_blocks)
from nonlinear import SystemSpec, bifurcation, cellmap, plots, analysis  # noqa: E402
from nonlinear.cli import _cell_images, plot_bifurcation  # noqa: E402
from nonlinear.parallel import map_tasks, worker_system  # noqa: E402

DOC = HERE / "doc"

# The gear pair's parameters for the study (seed 000 gives none in non-dimensional form):
# chosen by a scan of zeta 0.01-0.1, eps 0-0.3, F_m 0.05-1, F_h / F_m 0.3-4 over Omega 0.6-1.5
# for the closest match to seed 000's route (documented in nonlinear.md).
GEAR = {"dampingRatio": 0.03, "stiffnessVariation": 0.0, "meanForce": 0.15, "excitationForce": 0.3}
OMEGA = np.round(np.linspace(0.5, 1.6, 221), 6)  # 0.005 apart
# Fresh starts of the global diagram: at rest in mesh, in the backlash, on the back flanks, and
# moving fast through the backlash.
STARTS = [(1.2, 0.0), (0.0, 0.0), (-1.2, 0.0), (0.0, 1.5)]
OMEGA_GLOBAL = np.round(np.linspace(0.5, 1.6, 56), 6)
# Seed 000 shows a chaotic response at omega_e 0.96 and a period-2 one at 1.15; we show the
# same kinds where our diagram has them, and a periodic one.
POINTS = {"periodic": 0.70, "period-2": 0.82, "chaotic": 0.96}
CELLS = (200, 200)
BOX = (-2.5, 2.5, -2.5, 2.5)  # x, x' of the cell map
# An image outside the box is followed for up to this many more periods before it counts as
# leaving (cellmap.images): the flight through the backlash swings wide.
OUTSIDE_PERIODS = 3


def gear_spec(fmu_dir):
    return SystemSpec(str(Path(fmu_dir) / "GearPair.fmu"), dict(
        state=("x", "v"), initial=("x0", "v0"), phase_output="excitationPhase",
        phase_parameter="phase0", period="2*pi/frequencyRatio", parameters=GEAR))


def summary_rows(r):
    """Per branch: the motions found and where (runs of equal labels over the parameter)."""
    out = {}
    s = r.summary.sort_values(["branch", r.parameter])
    for b, d in s.groupby("branch", sort=False):
        runs, last = [], None
        for w, m in zip(d[r.parameter], d["motion"]):
            if m != last:
                runs.append([m, float(w), float(w)])
                last = m
            else:
                runs[-1][2] = float(w)
        out[b] = runs
    return out


def coexisting(g):
    """Omega values of the global diagram where fresh starts end on different attractors: a
    different motion, or the same period with other section points (more than 1e-3 apart)."""
    out = []
    s = g.samples
    motion = {(b, w): m for b, w, m in zip(g.summary["branch"], g.summary["frequencyRatio"], g.summary["motion"])}
    for w, d in s.groupby("frequencyRatio"):
        keys = set()
        for b, db in d.groupby("branch"):
            m = motion[(b, w)]
            if m.startswith("P"):
                k = int(m[1:])
                pts = db.sort_values("sample")[["x", "v"]].to_numpy()[-k:]
                keys.add((m, tuple(np.round(np.sort(pts[:, 0]), 3))))
            else:
                keys.add((m,))
        if len(keys) > 1:
            out.append(float(w))
    return out


def lyapunov_labels(spec, r, branch):
    """The largest Lyapunov exponent at the points of `branch` the sample test could not call
    periodic (quasi-periodic or chaotic), from the point's last section state: the spectral
    test alone mistakes banded chaos for a closed curve (analysis.detect_period)."""
    d = r.samples[r.samples.branch == branch]
    summ = r.summary[r.summary.branch == branch]
    out = []
    with worker_system(spec) as s:
        for w, m in zip(summ["frequencyRatio"], summ["motion"]):
            if m.startswith("P"):
                continue
            last = d[d.frequencyRatio == w].sort_values("sample").iloc[-1]
            s.start(state=(float(last["x"]), float(last["v"])), time=0.0, phase=0.0,
                    parameters={"frequencyRatio": float(w)})
            ly = analysis.largest_lyapunov(s, periods=300, transient=20)
            label = "chaotic" if ly.per_period > 1e-3 else ("quasi-periodic" if ly.per_period > -1e-3 else "periodic (slow)")
            out.append({"omega": float(w), "samples": m, "lyapunov_per_period": ly.per_period, "label": label})
    n = {}
    for o in out:
        n[(o["samples"], o["label"])] = n.get((o["samples"], o["label"]), 0) + 1
    print("  Lyapunov check of the up sweep's non-periodic points: " +
          ", ".join(f"{a} -> {b}: {c}" for (a, b), c in sorted(n.items())), flush=True)
    return out


def gear_bifurcation(spec, out, workers):
    t0 = time.perf_counter()
    r = bifurcation(spec, "frequencyRatio", OMEGA, transient=300, samples=100, direction="both",
                    down_from="fresh", executor=workers, counters=("solver.steps", "solver.events",
                                                                  "solver.rhsEvaluations"))
    wall = time.perf_counter() - t0
    r.save(out / "GearPair_bifurcation.parquet")
    plot_bifurcation(r, out / "GearPair_bifurcation.png", states=["x"],
                     title="GearPair: Poincaré samples of x against Ω (up: blue, down: red)")
    g = bifurcation(spec, "frequencyRatio", OMEGA_GLOBAL, transient=300, samples=100,
                    continuation=False, initial_states=STARTS, executor=workers)
    g.save(out / "GearPair_global.parquet")
    plot_bifurcation(g, out / "GearPair_global.png", states=["x"],
                     title="GearPair: global diagram, fresh starts " +
                     ", ".join(f"ic{k} ({x:g}, {v:g})" for k, (x, v) in enumerate(STARTS)))
    coexist = coexisting(g)
    relabelled = lyapunov_labels(spec, r, "up")
    # The non-periodic points of the up sweep by their exponent (chaotic or quasi-periodic).
    fix = {c["omega"]: c["label"] for c in relabelled}
    up_rows = r.summary["branch"] == "up"
    r.summary.loc[up_rows, "motion"] = [fix.get(float(w), m) for w, m in zip(
        r.summary.loc[up_rows, "frequencyRatio"], r.summary.loc[up_rows, "motion"])]
    r.summary.to_csv(out / "GearPair_bifurcation.summary.csv", index=False)
    runs = summary_rows(r)
    up = runs["up"]
    counts = {k: float(v) for k, v in r.counts.items() if isinstance(v, (int, float))}
    res = {
        "parameters": GEAR, "omega": [float(OMEGA[0]), float(OMEGA[-1]), len(OMEGA)],
        "wall_s": wall, "counts": counts, "runs": runs,
        "global_starts": STARTS, "global_omega": [float(OMEGA_GLOBAL[0]), float(OMEGA_GLOBAL[-1]), len(OMEGA_GLOBAL)],
        "coexisting_omega": coexist,
        "motions_up": r.summary[r.summary.branch == "up"]["motion"].value_counts().to_dict(),
        "lyapunov_checked": relabelled,
    }
    print(f"  bifurcation: {len(OMEGA)} points x 2 directions in {wall:.1f} s; up sweep: " +
          "; ".join(f"{m} {lo:.3f}-{hi:.3f}" for m, lo, hi in up), flush=True)
    print(f"  global diagram: {len(OMEGA_GLOBAL)} points x {len(STARTS)} starts; attractors differ at "
          f"{len(coexist)} of them", flush=True)
    return res


def gear_point(spec, out, name, omega):
    with worker_system(spec) as s:
        s.start(state=(1.2, 0.0), time=0.0, phase=0.0, parameters={"frequencyRatio": omega})
        sec = analysis.poincare(s, transient=500, samples=400)
        traj = analysis.trajectory(s, periods=64, points_per_period=64)
        spec_ = analysis.spectrum(traj.states[:-1, 0], traj.time[1] - traj.time[0], forcing_period=s.period())
        ly = analysis.largest_lyapunov(s, periods=400, transient=0)
        per = analysis.detect_period(sec.points, lyapunov=ly.per_period)
        period = s.period()
    tag = f"GearPair_{name.replace('-', '')}"
    plots.response_panels(traj, sec, spec_, out / f"{tag}.png", period=period, max_order=4,
                          title=f"GearPair at Ω = {omega:g}: {per.label}, largest Lyapunov exponent "
                                f"{ly.per_period:+.3f} per forcing period")
    res = {"omega": omega, "label": per.label, "period": per.period, "converged": per.converged,
           "lyapunov_per_period": ly.per_period, "lyapunov_per_time": ly.per_time,
           "spread": per.spread, "x_range": [float(traj.states[:, 0].min()), float(traj.states[:, 0].max())]}
    print(f"  Omega {omega:g} ({name}): {per.label}, exponent {ly.per_period:+.4f} per period, "
          f"x in [{res['x_range'][0]:.3f}, {res['x_range'][1]:.3f}] -> {out / (tag + '.png')}", flush=True)
    return res


def gear_basins(spec, out, omega, workers):
    t0 = time.perf_counter()
    grid = cellmap.Grid((BOX[0], BOX[2]), (BOX[1], BOX[3]), CELLS, phase=0.0)
    params = {"frequencyRatio": omega}
    cells = np.arange(grid.ncells)
    chunks = [cells[i:i + 2000] for i in range(0, cells.size, 2000)]
    res = map_tasks(_cell_images, chunks, executor=workers, shared=(spec, grid, params, OUTSIDE_PERIODS),
                    desc="cell images", weights=[len(c) for c in chunks])
    image = cellmap.assemble(res, grid)
    un = cellmap.unravel(image)
    with worker_system(spec) as system:
        at = cellmap.merge_groups(system, grid, un, transient=300, samples=60, parameters=params)
        attractor = at.attractor_of_group[un.group]
        fr = cellmap.basin_fractions(attractor, grid.ncells)
        m = cellmap.CellMap(grid, image, un, at, attractor, fr,
                            sum(c.advance_calls for c in res) + at.advance_calls)
    wall = time.perf_counter() - t0
    plots.basins(m, out / "GearPair_basins.png", names=("x", "v"),
                 title=f"GearPair basins at Ω = {omega:g} ({CELLS[0]} x {CELLS[1]} cells)")
    labels = [str(at.labels[k]) if k < len(at.labels) else "" for k in range(1, at.count + 1)]
    r = {"omega": omega, "cells": list(CELLS), "box": list(BOX), "attractors": at.count,
         "labels": labels, "fractions": [float(f) for f in fr], "wall_s": wall,
         "groups": int(un.ngroups), "advance_calls": int(m.advance_calls)}
    print(f"  basins at Omega {omega:g}: {at.count} attractor(s) {labels}, fractions "
          + ", ".join(f"{f:.3f}" for f in fr) + f" (0 = leaves the box), {wall:.1f} s", flush=True)
    return r


# The standard FMU at roller level (its default model 1): the drive speed swept up and down
# with continuation; sections where the left roller gear's mesh phase wraps.
RPM = 2 * math.pi / 60
SPEEDS = np.round(np.linspace(600, 3000, 50), 6) * RPM
MESH_PERIOD = ("2*pi*2*(screwPitchDiameter+rollerPitchDiameter)"
               "/(matingGearTeeth*drive.speedCommand*screwPitchDiameter)")
ROLLER_STATE = ("gearTransmissionErrorLeft", "gearTransmissionErrorRateLeft")


def roller_spec(fmu_dir):
    # A short ramp: the first point's transient covers it.
    return SystemSpec(str(Path(fmu_dir) / "RollerScrew.fmu"), dict(
        state=ROLLER_STATE, phase_output="gearMeshPhase", period=MESH_PERIOD,
        parameters={"ramp.duration": 0.02}))


def roller_study(fmu_dir, out, workers):
    """The roller gears' dynamic transmission error against the drive speed, with seed 000's
    frequency ratio omega_e = omega_s / omega and the mesh frequency over omega (the gear
    pair's Omega), omega = gearNaturalFrequency."""
    from fmpy_checked import simulate_fmu  # raises on a Discard

    spec = roller_spec(fmu_dir)
    fmu = str(Path(fmu_dir) / "RollerScrew.fmu")
    probe = simulate_fmu(fmu, stop_time=1e-4, output=["gearNaturalFrequency", "cageSpeed", "drive.speed"],
                         start_values={"ramp.duration": 0.0, "drive.speedCommand": 1200 * RPM})
    omega_n = float(probe["gearNaturalFrequency"][-1])
    from fmpy import read_model_description

    md = read_model_description(fmu)
    start = {v.name: v.start for v in md.modelVariables}
    z_n = float(start["matingGearTeeth"])
    d_s, d_r = float(start["screwPitchDiameter"]), float(start["rollerPitchDiameter"])
    carrier = d_s / (2 * (d_s + d_r))  # omega_c / omega_s (seed 003's standard kinematics)
    t0 = time.perf_counter()
    # Fresh starts at every speed: continuation cannot cover the sweep, since every point's
    # 140 mesh periods move the nut 140 / (z_n omega_c / omega_s) leads (about 52 mm) whatever
    # the speed, and 50 points would run far past the 440 mm stroke.
    r = bifurcation(spec, "drive.speedCommand", SPEEDS, transient=100, samples=40,
                    continuation=False, sampling="phase", steps_per_period=16, executor=workers,
                    chunk_points=5, counters=("solver.stepCount", "solver.rhsEvaluations"),
                    classify=False)
    wall = time.perf_counter() - t0
    r.save(out / "RollerScrew_gear_dte.parquet")
    d = r.samples
    x = d["gearTransmissionErrorLeft"].to_numpy()
    w = d["drive.speedCommand"].to_numpy()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 3.6))
    ax.plot(w / omega_n, x, ".", ms=1.5, color="tab:blue", label="sections (fresh start at each speed)")
    ax.set_xlabel("seed 000's frequency ratio ω_e = ω_s / ω")
    ax.set_ylabel("DTE at the left gear / half backlash")
    sec = ax.secondary_xaxis("top", functions=(lambda u: u * z_n * carrier, lambda v: v / (z_n * carrier)))
    sec.set_xlabel("mesh frequency / ω (the gear pair's Ω)")
    ax.legend(markerscale=6, fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "RollerScrew_gear_dte.png", dpi=130)
    plt.close(fig)
    per_point = d.groupby(["branch", "drive.speedCommand"])["gearTransmissionErrorLeft"]
    spread = per_point.agg(lambda v: float(v.max() - v.min()))
    mean = per_point.mean()
    inside = float(np.mean(np.abs(x) < 1.0))
    counts = {k: float(v) for k, v in r.counts.items() if isinstance(v, (int, float))}
    res = {
        # 140 mesh periods of travel: 140 / (z_n omega_c / omega_s) drive revolutions of n_s P.
        "travel_per_point_mm": 140 * float(start["screwStarts"]) * float(start["pitch"]) * 1e3 / (z_n * carrier),
        "speeds_rpm": [float(SPEEDS[0] / RPM), float(SPEEDS[-1] / RPM), len(SPEEDS)],
        "omega_n": omega_n, "mesh_teeth": z_n, "carrier_ratio": carrier,
        "omega_e": [float(SPEEDS[0] / omega_n), float(SPEEDS[-1] / omega_n)],
        "omega_mesh": [float(SPEEDS[0] / omega_n * z_n * carrier), float(SPEEDS[-1] / omega_n * z_n * carrier)],
        "speed_for_mesh_ratio_1_rpm": omega_n / (z_n * carrier) / RPM,
        "dte_mean": [float(mean.min()), float(mean.max())],
        "dte_section_spread": [float(spread.min()), float(spread.max())],
        "fraction_in_backlash": inside,
        "wall_s": wall, "counts": counts,
    }
    on = f"{workers} worker(s)" if isinstance(workers, int) else type(workers).__name__
    print(f"  roller level: {len(SPEEDS)} speeds in {wall:.1f} s on {on}; omega = {omega_n:.0f} rad/s, "
          f"omega_e {res['omega_e'][0]:.2e}-{res['omega_e'][1]:.2e}, mesh ratio {res['omega_mesh'][0]:.3f}-"
          f"{res['omega_mesh'][1]:.3f}; DTE mean {res['dte_mean'][0]:.4f} to {res['dte_mean'][1]:.4f}, section "
          f"spread {res['dte_section_spread'][0]:.4f}-{res['dte_section_spread'][1]:.4f}, "
          f"{100 * inside:.1f} % of the sections inside the backlash", flush=True)
    return res


def main_run(fmu_dir, out, workers):
    out.mkdir(parents=True, exist_ok=True)
    spec = gear_spec(fmu_dir)
    res = {"gear": gear_bifurcation(spec, out, workers)}
    res["points"] = {k: gear_point(spec, out, k, w) for k, w in POINTS.items()}
    # The basins where the global diagram shows coexisting attractors (the lowest such Omega
    # of the periodic range, else the seed's region).
    co = [w for w in res["gear"]["coexisting_omega"] if w < POINTS["period-2"]]
    res["basins"] = gear_basins(spec, out, co[len(co) // 2] if co else 0.58, workers)
    res["roller"] = roller_study(fmu_dir, out, workers)
    (out / "nonlinear_study.json").write_text(json.dumps(res, indent=1))
    print(f"  numbers -> {out / 'nonlinear_study.json'}", flush=True)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--publish", action="store_true")
    p.add_argument("paths", nargs="+")
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args()
    if a.publish:
        return publish(Path(a.paths[0]))
    if len(a.paths) != 2:
        sys.exit(__doc__)
    main_run(Path(a.paths[0]), Path(a.paths[1]), a.workers)


def _runs_text(runs, lo=None, what=None):
    sel = [r for r in runs if (lo is None or r[1] >= lo) and (what is None or what(r[0]))]
    return ", ".join(f"{m} {a:.3f}" + (f"–{b:.3f}" if b > a else "") for m, a, b in sel)


def gear_blocks(e):
    g, pts, bas = e["gear"], e["points"], e["basins"]
    p = g["parameters"]
    up = g["runs"]["up"]
    checked = g["lyapunov_checked"]
    n_chaos = sum(1 for c in checked if c["label"] == "chaotic")
    # The cascade: the first doubling, then the first chaos after it (a chaotic point below
    # the doubling sits where the branch jumps, not at the end of a cascade).
    doubling = next((r[1] for r in up if r[0] == "P2"), None)
    chaos = next((r[1] for r in up if r[0] == "chaotic" and doubling is not None and r[1] > doubling), None)
    p2_late = [r for r in up if r[0] == "P2" and chaos is not None and r[1] > chaos]
    last = up[-1]
    tail = (f"{last[0]} from Ω = {last[1]:.3f} to the end of the sweep ({last[2]:.3f})"
            if last[0].startswith("P") else f"{last[0]} up to the end of the sweep")
    coex = g["coexisting_omega"]
    rows = [
        "| | seed 000 (roller gear δ<sub>rn</sub> against ω<sub>e</sub>) | `GearPair`, up sweep (this run) |",
        "|---|---|---|",
        f"| period doubling | into chaos around 0.76 | first P2 at Ω = {doubling:.3f}, then " + ", ".join(r[0] for r in up if doubling < r[1] < chaos and r[0].startswith("P") and r[0] != "P2") + f" up to the first chaos after it at {chaos:.3f} |",
        f"| chaos | chaotic at 0.96 | chaotic at Ω = {POINTS['chaotic']:g}: largest Lyapunov exponent {pts['chaotic']['lyapunov_per_period']:+.3f} per forcing period; {n_chaos} of the {len(checked)} points the samples could not call periodic have a positive exponent |",
        f"| period 2 | near 1.08, P2 at 1.15 | P2 windows after the first chaos: {_runs_text(p2_late) or 'none'} |",
        f"| periodic motion | above 1.20 | {tail} |",
        f"| coexisting attractors | P3 and chaos in (0.89, 0.96), more in (0.96, 1.09) | fresh starts from {len(g['global_starts'])} initial conditions end on different attractors at {len(coex)} of {g['global_omega'][2]} values of Ω |",
    ]
    diagram = (
        f"Parameters: ζ = {p['dampingRatio']:g}, ε = {p['stiffnessVariation']:g}, F<sub>m</sub> = "
        f"{p['meanForce']:g}, F<sub>h</sub> = {p['excitationForce']:g}; Ω from {g['omega'][0]:g} to "
        f"{g['omega'][1]:g} in {g['omega'][2]} points, 300 transient and 100 sampled forcing periods per "
        f"point, swept up and down with continuation (the down sweep from a fresh start). Up sweep, "
        f"periodic points by the samples' period test, the others by their largest Lyapunov exponent: "
        f"{_runs_text(up)}.\n\n" + "\n".join(rows))
    prow = ["| point | Ω | motion (samples and exponent) | largest Lyapunov exponent per forcing period | x range |",
            "|---|---|---|---|---|"]
    for k, v in pts.items():
        prow.append(f"| {k} | {v['omega']:g} | {v['label']} | {v['lyapunov_per_period']:+.4f} | "
                    f"{v['x_range'][0]:.3f} to {v['x_range'][1]:.3f} |")
    fr = bas["fractions"]
    basins = (
        f"At Ω = {bas['omega']:g}, a {bas['cells'][0]} × {bas['cells'][1]} cell map of x, x′ ∈ "
        f"[{bas['box'][0]:g}, {bas['box'][1]:g}] × [{bas['box'][2]:g}, {bas['box'][3]:g}] finds "
        f"{bas['attractors']} attractor(s) ({', '.join(bas['labels'])}) from {bas['groups']} periodic "
        f"groups; basin fractions " + ", ".join(f"{f:.3f}" for f in fr[1:]) +
        f", and {fr[0]:.3f} of the cells leave the box; {bas['advance_calls']} advance calls.")
    return {"nonlinear-gear-diagram": diagram, "nonlinear-gear-points": "\n".join(prow),
            "nonlinear-gear-basins": basins}


# The blocks hold no wall time (it stays in nonlinear_study.json, in the results folder): the
# page changes only where a model figure changed.
def roller_block(e):
    r = e["roller"]
    return (
        f"The standard FMU at its default roller level, 20 kN resisting, the drive speed from "
        f"{r['speeds_rpm'][0]:.0f} to {r['speeds_rpm'][1]:.0f} rpm in {r['speeds_rpm'][2]} points, each a "
        f"fresh start (a continuation would move the nut about {r['travel_per_point_mm']:.0f} mm per "
        f"point, past the stroke), 100 transient and 40 sampled mesh periods, sections where the left "
        f"roller gear's `gearMeshPhase` wraps. `gearNaturalFrequency` ω = {r['omega_n']:.0f} rad/s, so "
        f"seed 000's ratio ω<sub>e</sub> = ω<sub>s</sub>/ω runs from {r['omega_e'][0]:.2e} to "
        f"{r['omega_e'][1]:.2e}, and the mesh frequency z<sub>n</sub> ω<sub>c</sub> over ω (the gear "
        f"pair's Ω, with z<sub>n</sub> = {r['mesh_teeth']:.0f} and ω<sub>c</sub>/ω<sub>s</sub> = "
        f"{r['carrier_ratio']:.3f}) from {r['omega_mesh'][0]:.3f} to {r['omega_mesh'][1]:.3f}: Ω = 1 "
        f"would need {r['speed_for_mesh_ratio_1_rpm']:.0f} rpm. The DTE stays on one flank: its mean "
        f"at the sections lies between {r['dte_mean'][0]:.4f} and {r['dte_mean'][1]:.4f} half-backlashes, "
        f"the sections spread over {r['dte_section_spread'][0]:.4f} to {r['dte_section_spread'][1]:.4f}, "
        f"and {100 * r['fraction_in_backlash']:.1f} % of them lie inside the backlash. "
        f"{r['counts'].get('doSteps', 0):.0f} doSteps, {r['counts'].get('solver.stepCount', 0):.0f} "
        f"integrator steps.")


def publish(res):
    e = json.loads((res / "nonlinear_study.json").read_text())
    for p in sorted(res.glob("GearPair_*.png")) + sorted(res.glob("RollerScrew_gear_dte.png")):
        shutil.copy(p, DOC / p.name)
    blocks = gear_blocks(e)
    blocks["nonlinear-roller"] = roller_block(e)
    experiments.rewrite_blocks(DOC / "nonlinear.md", blocks)
    print("  fmu-pack/doc/nonlinear.md and its figures updated", flush=True)


if __name__ == "__main__":
    main()
