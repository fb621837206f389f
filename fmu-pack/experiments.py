"""Runs each FMU's default experiment through fmpy and writes, per FMU, a CSV of every output
and a PNG plot into the results folder, plus experiments.json with the numbers the README and
the documentation quote. With --publish, copies a finished run into the repository: the plots
and the validation page into fmu-pack/doc/, and every generated number into the blocks
between `<!-- generated:begin NAME -->` and `<!-- generated:end NAME -->` of README.md and
fmu-pack/doc/*.md (nothing between the markers is typed by hand).

usage: python fmu-pack/experiments.py FMU_DIR RESULTS_DIR
       python fmu-pack/experiments.py --publish RESULTS_DIR
"""

import json
import math
import re
import shutil
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from fmpy import read_model_description  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fmpy_checked import simulate_fmu, write_csv  # noqa: E402  (a Discard raises; units in the CSV header)

NAMES = ["RollerScrew", "InvertedRollerScrew", "TwoStageRollerScrew"]  # and GearPair, apart
# The companion FMUs of the closed loop, and the outputs their default-experiment plots show
# (each panel a list of outputs sharing an axis).
COMPANIONS = {
    "ServoMotor": [["current.qReference", "current.q", "current.d"], ["electromagneticTorque", "shaft.torque"],
                   ["voltage.q", "voltage.d"], ["electricalPower", "copperLoss", "mechanicalPower"]],
    "PositionController": [["positionReference"], ["velocityReference"], ["accelerationReference"],
                           ["torqueCommand"]],
    "LoadProfile": [["force"]],
}
# Words for the companion plots' legends (the variable name follows) and y axes.
LABELS = {
    "current.qReference": "q current reference", "current.q": "q current", "current.d": "d current",
    "electromagneticTorque": "air-gap torque", "shaft.torque": "shaft torque", "voltage.q": "q voltage",
    "voltage.d": "d voltage", "electricalPower": "electrical power", "copperLoss": "copper loss",
    "mechanicalPower": "mechanical power", "positionReference": "position reference",
    "velocityReference": "velocity reference", "accelerationReference": "acceleration reference",
    "torqueCommand": "torque command", "force": "force on the load",
}
PANEL_LABELS = {"current.qReference": "current", "electromagneticTorque": "torque", "voltage.q": "voltage",
                "electricalPower": "power"}
N_FMUS = len(NAMES) + 1 + len(COMPANIONS)  # the default experiments this script runs
RPM = 60 / (2 * math.pi)
ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "fmu-pack" / "doc"


def rewrite_blocks(path, blocks):
    """Replaces the text between `<!-- generated:begin NAME -->` and
    `<!-- generated:end NAME -->` in `path` by blocks[NAME]; returns the names not found."""
    path = Path(path)
    text = path.read_text()
    missing = []
    for name, body in blocks.items():
        pat = re.compile(r"(<!-- generated:begin %s -->\n)(.*?)(<!-- generated:end %s -->)"
                         % (re.escape(name), re.escape(name)), re.S)
        if not pat.search(text):
            missing.append(name)
            continue
        text = pat.sub(lambda m: m.group(1) + body.rstrip("\n") + "\n" + m.group(3), text)
    path.write_text(text)
    return missing


def stage_fields(r, field):
    """(label, name) of a per-stage output: one stage, or stage1/stage2."""
    if field in r.dtype.names:
        return [("", field)]
    return [(f"stage {i} ", f"stage{i}.{field}") for i in (1, 2) if f"stage{i}.{field}" in r.dtype.names]


def legend_above(a, ncol=3, **kw):
    """The panel's legend above it, outside the data (tight_layout leaves room for it)."""
    a.legend(fontsize=7, ncol=ncol, loc="lower left", bbox_to_anchor=(0, 1.01), frameon=False,
             borderaxespad=0, handlelength=2.5, **kw)


def stage_width(lbl):
    """Stage 1's lines drawn wider, under stage 2's: where the two coincide both stay visible."""
    return 2.4 if lbl.startswith("stage 1") else 1.2


def gears_engage(r):
    """The first time either gear of the first roller carries load (the backlash used up), or None."""
    names = [f for side in ("Left", "Right") for _, f in stage_fields(r, f"gearForce{side}")]
    if not names:
        return None
    loaded = np.any([np.abs(r[f]) > 1e-6 for f in names], axis=0)
    return float(r["time"][np.argmax(loaded)]) if loaded.any() else None


def plot(name, r):
    t = r["time"]
    fig, ax = plt.subplots(4, 2, figsize=(11, 12.5), sharex=True)
    ax = ax.ravel()
    ax[0].plot(t, r["drive.speed"] * RPM, label="drive")
    for lbl, f in stage_fields(r, "rollerOrbitSpeed"):
        ax[0].plot(t, r[f] * RPM, lw=stage_width(lbl), label=f"{lbl}roller orbit")
    for lbl, f in stage_fields(r, "rollerSpinSpeed"):
        ax[0].plot(t, r[f] * RPM, "--", lw=stage_width(lbl), label=f"{lbl}roller spin")
    ax[0].set_ylabel("speed [rpm]")
    legend_above(ax[0])
    ax[1].plot(t, r["load.position"] * 1e3, label="load (translating member)")
    ax[1].plot(t, r["rigidPosition"] * 1e3, ":", label="rigid-body position")
    if "intermediate.position" in r.dtype.names:
        ax[1].plot(t, r["intermediate.position"] * 1e3, label="primary nut")
    ax[1].set_ylabel("position [mm]")
    legend_above(ax[1], 2)
    ax[2].plot(t, r["transmissionError"] * 1e6)
    ax[2].set_ylabel("transmission error [µm]")
    for lbl, f in stage_fields(r, "threadAxialForce"):
        ax[3].plot(t, r[f] * 1e-3, lw=stage_width(lbl), label=f"{lbl}thread axial force")
    ax[3].set_ylabel("force [kN]")
    legend_above(ax[3], 2)
    # Seed 001's quantities per roller: thread contact forces, gear and journal forces.
    for lbl, f in stage_fields(r, "screwContactForce"):
        ax[4].plot(t, r[f], lw=stage_width(lbl), label=f"{lbl}screw side")
    for lbl, f in stage_fields(r, "nutContactForce"):
        ax[4].plot(t, r[f], "--", lw=stage_width(lbl), label=f"{lbl}nut side")
    ax[4].set_ylabel("thread contact force per roller [N]")
    legend_above(ax[4], 2)
    for side in ("Left", "Right"):
        for lbl, f in stage_fields(r, f"gearForce{side}"):
            ax[5].plot(t, r[f], lw=stage_width(lbl), label=f"{lbl}gear {side.lower()}")
        for lbl, f in stage_fields(r, f"journalForce{side}"):
            ax[5].plot(t, r[f], ":", lw=stage_width(lbl), label=f"{lbl}journal {side.lower()}")
    ax[5].set_ylabel("gear and journal force per roller [N]")
    legend_above(ax[5], 2)
    ax[6].plot(t, r["drive.torque"])
    ax[6].set_ylabel("drive torque [N m]")
    # The gears carry nothing until the rolling contacts' creep has used up their backlash;
    # when they engage, the drive torque jumps (the spike of the inverted default at 0.045 s).
    t_gear = gears_engage(r)
    if t_gear is not None and t_gear > t[1]:
        for a in (ax[5], ax[6]):
            a.axvline(t_gear, color="k", lw=0.7, ls=":")
        ax[6].annotate(f"gears engage (backlash used up), t = {t_gear:.3f} s", (t_gear, 0.04),
                       xycoords=("data", "axes fraction"), xytext=(4, 0), textcoords="offset points",
                       fontsize=7)
    ax[7].plot(t, r["energy.driveWork"], label="drive work")
    ax[7].plot(t, -r["energy.loadWork"], label="work against the load")
    ax[7].plot(t, r["energy.dissipated"], label="dissipated")
    ax[7].set_ylabel("energy [J]")
    legend_above(ax[7])
    ax[7].set_title(f"efficiency after the ramp {r['energy.efficiency'][-1]:.3f}", fontsize=8, loc="right",
                    pad=16)
    for a in ax[6:]:
        a.set_xlabel("time [s]")
    for a in ax:
        a.grid(True, alpha=0.3)
    fig.suptitle(f"{name}: default experiment")
    fig.tight_layout()
    return fig


ORDER_OUTPUTS = [("drive", "transmissionErrorDriveOrder", None), ("orbit", "transmissionErrorOrbitOrder", "orbitOrder"),
                 ("roller pass", "transmissionErrorRollerPassOrder", "rollerPassOrder"),
                 ("spin", "transmissionErrorSpinOrder", "spinOrder"), ("mesh", "transmissionErrorMeshOrder", "meshOrder"),
                 ("engagement", "transmissionErrorEngagementOrder", "engagementOrder")]


def plot_te(name, r, ramp):
    """The transmission error after the ramp and its amplitude spectrum over the drive angle
    (the series resampled on an even grid of drive angle, mean and linear trend removed, Hann
    window, amplitudes corrected for the window), with the FMU's own amplitudes at its orders
    (from every accepted integrator step) marked."""
    t = r["time"]
    w = t >= ramp - 1e-12
    phi, te = r["drive.angle"][w], r["transmissionError"][w] * 1e6
    grid = np.linspace(phi[0], phi[-1], len(phi))
    e = np.interp(grid, phi, te)
    e = e - np.polyval(np.polyfit(grid, e, 1), grid)
    hann = np.hanning(len(e))
    amp = 2 * np.abs(np.fft.rfft(e * hann)) / hann.sum()
    order = np.fft.rfftfreq(len(e), d=(grid[1] - grid[0]) / (2 * math.pi))
    fig, ax = plt.subplots(2, 1, figsize=(10, 7))
    ax[0].plot(t[w], te)
    ax[0].set_xlabel("time [s]")
    ax[0].set_ylabel("transmission error [µm]")
    ax[0].set_title(f"after the ramp: peak to peak {r['transmissionErrorPeakToPeak'][-1] * 1e6:.4f} µm, "
                    f"mean {r['transmissionErrorMean'][-1] * 1e6:.3f} µm", fontsize=9)
    ax[1].semilogy(order[1:], np.maximum(amp[1:], 1e-9), lw=0.8, label="FFT of the output series")
    for label, out, ord_name in ORDER_OUTPUTS:
        k = 1.0 if ord_name is None else float(r[ord_name][-1])
        a = float(r[out][-1]) * 1e6
        ax[1].plot([k], [max(a, 1e-9)], "o", label=f"{label} order {k:.4g}: {a:.2e} µm (FMU)")
    ax[1].set_xlim(0, max(1.2 * float(r["meshOrder"][-1]), 10))
    ax[1].set_xlabel("order (per drive revolution)")
    ax[1].set_ylabel("amplitude [µm]")
    ax[1].grid(True, alpha=0.3, which="both")
    # Outside the axes, to the right: the spectrum's peaks stay visible.
    ax[1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1), borderaxespad=0)
    fig.suptitle(f"{name}\ntransmission error after the ramp and its spectrum", fontsize=11)
    fig.tight_layout()
    return fig


def plot_thread_figures(name, out):
    """Stiffness against load and the load share per thread, from `fmu-pack figures`."""
    stiff = np.genfromtxt(out / f"{name}_stiffness.csv", delimiter=",", names=True)
    shares = np.genfromtxt(out / f"{name}_shares.csv", delimiter=",", names=True)
    stages = sorted(set(int(s) for s in np.atleast_1d(stiff["stage"])))
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for s in stages:
        m = stiff["stage"] == s
        ax.plot(stiff["load_N"][m] * 1e-3, stiff["stiffness_N_per_m"][m] * 1e-6, "o-", ms=3,
                label=f"stage {s}" if len(stages) > 1 else "threads of all rollers")
    ax.set_xlabel("axial load [kN]")
    ax.set_ylabel("tangent axial stiffness [N/µm]")
    ax.set_title(f"{name}: axial stiffness against load")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / f"{name}_stiffness.png", dpi=110)
    plt.close(fig)
    fig, axes = plt.subplots(1, len(stages), figsize=(6.5 * len(stages), 4), squeeze=False)
    for a, s in zip(axes[0], stages):
        m = shares["stage"] == s
        t = shares["thread"][m]
        a.bar(t - 0.2, shares["nut_share"][m], 0.4, label="nut side")
        a.bar(t + 0.2, shares["screw_share"][m], 0.4, label="screw side")
        a.axhline(1.0 / len(t), color="k", lw=0.8, ls=":", label="even share")
        a.set_xlabel("thread, from the nut's supported end")
        a.set_ylabel("share of a roller's load")
        a.set_title(f"{name}" + (f" stage {s}" if len(stages) > 1 else "") + ": load share per thread")
        a.legend(fontsize=8)
        a.grid(True, alpha=0.3, axis="y")
    fig.tight_layout()
    fig.savefig(out / f"{name}_shares.png", dpi=110)
    plt.close(fig)


def start_value(md, name):
    v = next(v for v in md.modelVariables if v.name == name)
    return float(v.start)


def window_mean(t, y, t0):
    w = t >= t0 - 1e-12
    tw, yw = t[w], y[w]
    return float(np.sum(0.5 * (yw[1:] + yw[:-1]) * np.diff(tw)) / (tw[-1] - tw[0]))


def summary(name, md, r):
    """The numbers of one default experiment that the README and documentation quote."""
    t = r["time"]
    ramp = start_value(md, "ramp.duration")
    out = {
        "stop_s": float(t[-1]),
        "step_s": float(md.defaultExperiment.stepSize),
        "ramp_s": ramp,
        "drive_speed_command_rad_s": start_value(md, "drive.speedCommand"),
        "load_force_N": start_value(md, "load.force"),
        "revolutions": float(r["drive.angle"][-1] / (2 * math.pi)),
        "ramp_revolutions": float(np.interp(ramp, t, r["drive.angle"]) / (2 * math.pi)),
        "efficiency": float(r["energy.efficiency"][-1]),
        "te_mean_m": float(r["transmissionErrorMean"][-1]),
        "te_end_m": float(r["transmissionError"][-1]),
    }
    names = r.dtype.names
    prefixes = [""] if "deflection" in names else ["stage1.", "stage2."]
    for p in prefixes:
        key = p.rstrip(".") or "stage"
        st = {f: float(r[p + f][-1]) for f in ("deflection", "axialStiffness", "threadAxialForce")
              if p + f in names}
        for f in ("rollerOrbitSpeed", "rollerSpinSpeed", "screwContactForce", "nutContactForce",
                  "screwBackFlankForce", "nutBackFlankForce"):
            if p + f in names:
                st[f] = window_mean(t, r[p + f], ramp)
        sides = [p + f for f in ("gearForceLeft", "gearForceRight") if p + f in names]
        if sides:
            on = []
            for f in sides:
                g = np.abs(r[f])
                i = np.nonzero(g > 0.1)[0]
                on.append(int(i[0]) if len(i) else None)
                st[f[len(p):] + "_onset_s"] = float(t[i[0]]) if len(i) else None
                st[f[len(p):] + "_mean_abs"] = window_mean(t, g, ramp)
            if all(o is not None for o in on):
                both = np.concatenate([np.abs(r[f])[max(on):] for f in sides])
                st["gear_p10"] = float(np.percentile(both, 10))
                st["gear_p90"] = float(np.percentile(both, 90))
        out[key] = st
    out["drive_speed_mean_rad_s"] = window_mean(t, r["drive.speed"], ramp)
    return out


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--publish":
        return publish(Path(sys.argv[2]))
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    fmu_dir, out = Path(sys.argv[1]), Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    results = {}
    for k, name in enumerate(NAMES, 1):
        fmu = fmu_dir / f"{name}.fmu"
        md = read_model_description(str(fmu))
        stop = float(md.defaultExperiment.stopTime)
        print(f"  [{k}/{N_FMUS}] {name}: default experiment, {stop:g} s simulated ...", flush=True)
        t0 = time.perf_counter()
        # Every output, and the calculated orders of the transmission error's spectrum.
        outputs = [v.name for v in md.modelVariables if v.causality == "output"]
        r = simulate_fmu(str(fmu), output_interval=stop / 2000,
                         output=outputs + [o for _, _, o in ORDER_OUTPUTS if o])
        wall = time.perf_counter() - t0
        write_csv(out / f"{name}.csv", r, md)
        fig = plot(name, r)
        fig.savefig(out / f"{name}.png", dpi=110)
        plt.close(fig)
        fig = plot_te(name, r, start_value(md, "ramp.duration"))
        fig.savefig(out / f"{name}_te.png", dpi=110)
        plt.close(fig)
        if (out / f"{name}_stiffness.csv").exists():
            plot_thread_figures(name, out)
        results[name] = summary(name, md, r)
        results[name]["wall_s"] = wall
        last = {f: r[f][-1] for f in ("drive.speed", "load.position", "transmissionError", "drive.torque")}
        print(
            f"  {name}: {wall:.1f} s wall, t = {r['time'][-1]:.3f} s, drive {last['drive.speed'] * RPM:.1f} rpm, "
            f"position {last['load.position'] * 1e3:.3f} mm, TE {last['transmissionError'] * 1e6:.2f} µm, "
            f"torque {last['drive.torque']:.2f} N m -> {out / (name + '.csv')}, {out / (name + '.png')}",
            flush=True,
        )
    results["GearPair"] = gear_pair(fmu_dir, out)
    for name, panels in COMPANIONS.items():
        if (fmu_dir / f"{name}.fmu").exists():
            results[name] = companion(fmu_dir, out, name, panels)
    # The inverted default in the lumped model too: the sign conventions of `deflection`.
    name = "InvertedRollerScrew"
    print(f"  {name} again with dynamics.model = 0 (lumped), for the sign conventions ...", flush=True)
    fmu = fmu_dir / f"{name}.fmu"
    md = read_model_description(str(fmu))
    r = simulate_fmu(str(fmu), start_values={"dynamics.model": 0},
                     output_interval=float(md.defaultExperiment.stopTime) / 2000)
    results[name + "_lumped"] = summary(name, md, r)
    (out / "experiments.json").write_text(json.dumps(results, indent=1))
    print(f"  numbers -> {out / 'experiments.json'}", flush=True)


def gear_pair(fmu_dir, out):
    """The GearPair FMU's default experiment: time history and phase portrait, and what the
    README's FMU table says of it (its parameters, read from the FMU, and the response)."""
    name = "GearPair"
    fmu = fmu_dir / f"{name}.fmu"
    md = read_model_description(str(fmu))
    exp = md.defaultExperiment
    step = float(exp.stepSize)
    print(f"  [{len(NAMES) + 1}/{N_FMUS}] {name}: default experiment, tau = {float(exp.stopTime):g} ...", flush=True)
    t0 = time.perf_counter()
    r = simulate_fmu(str(fmu), output_interval=step)
    wall = time.perf_counter() - t0
    write_csv(out / f"{name}.csv", r, md, time_header="time (non-dimensional, tau)")
    start = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter" and v.start is not None}
    period = 2 * math.pi / start["frequencyRatio"]
    per = round(period / step)
    last = r[-per - 1:]
    # Stroboscopic samples: every `per`-th point from the start (whole forcing periods).
    sec = r[::per]
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    ax[0].plot(r["time"], r["x"], lw=0.8)
    for y in (-1, 1):
        ax[0].axhline(y, color="grey", lw=0.6, ls=":")
    ax[0].set_xlabel("time tau")
    ax[0].set_ylabel("x [half-backlashes]")
    ax[0].set_title("dynamic transmission error")
    ax[1].plot(last["x"], last["v"], lw=0.8, label="last forcing period")
    ax[1].plot(sec["x"][-20:], sec["v"][-20:], "o", ms=4, label="Poincaré samples (last 20)")
    ax[1].set_xlabel("x")
    ax[1].set_ylabel("x'")
    ax[1].legend(fontsize=8)
    ax[1].set_title("phase portrait")
    fig.suptitle(f"{name} default experiment: " + ", ".join(
        f"{k} {start[k]:g}" for k in ("dampingRatio", "stiffnessVariation", "meanForce", "excitationForce", "frequencyRatio")))
    fig.tight_layout()
    fig.savefig(out / f"{name}.png", dpi=110)
    plt.close(fig)
    spread = float(max(np.ptp(sec["x"][-20:]), np.ptp(sec["v"][-20:])))
    res = {
        "parameters": {k: start[k] for k in ("dampingRatio", "stiffnessVariation", "meanForce", "excitationForce", "frequencyRatio", "x0", "v0")},
        "stop": float(exp.stopTime), "periods": float(exp.stopTime) / period,
        "x_min": float(last["x"].min()), "x_max": float(last["x"].max()),
        "section_spread": spread, "events": int(r["solver.events"][-1]), "wall_s": wall,
    }
    print(f"  {name}: {wall:.2f} s wall, {res['periods']:.0f} forcing periods, x in [{res['x_min']:.3f}, "
          f"{res['x_max']:.3f}] over the last period, Poincaré spread {spread:.1e}, {res['events']} transitions "
          f"-> {out / (name + '.csv')}, {out / (name + '.png')}", flush=True)
    return res


def companion(fmu_dir, out, name, panels):
    """A companion FMU's default experiment (motor, controller, load profile): every output to
    CSV, the panels' outputs plotted, and the parameters and final outputs the FMU table quotes."""
    fmu = fmu_dir / f"{name}.fmu"
    md = read_model_description(str(fmu))
    exp = md.defaultExperiment
    stop, step = float(exp.stopTime), float(exp.stepSize or float(exp.stopTime) / 1000)
    k = len(NAMES) + 2 + list(COMPANIONS).index(name)
    print(f"  [{k}/{N_FMUS}] {name}: default experiment, {stop:g} s simulated ...", flush=True)
    t0 = time.perf_counter()
    r = simulate_fmu(str(fmu), output_interval=step)
    wall = time.perf_counter() - t0
    write_csv(out / f"{name}.csv", r, md)
    units = {v.name: v.unit or v.declaredType and v.declaredType.unit or "" for v in md.modelVariables}
    panels = [[n for n in p if n in r.dtype.names] for p in panels]
    panels = [p for p in panels if p]
    fig, ax = plt.subplots(len(panels), 1, figsize=(11, 2.4 * len(panels) + 0.6), sharex=True, squeeze=False)
    for a, p in zip(ax[:, 0], panels):
        for n in p:
            a.plot(r["time"], r[n], lw=0.9, label=f"{LABELS[n]} ({n})" if n in LABELS else n)
        unit = (units.get(p[0]) or "-").replace(".", " ").replace("s2", "s²")  # FMI's "N.m" as "N m"
        a.set_ylabel(f"{PANEL_LABELS.get(p[0], LABELS.get(p[0], p[0]))} [{unit}]")
        a.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1), borderaxespad=0)
        a.grid(alpha=0.3)
    ax[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"{name}: default experiment")
    fig.tight_layout()
    fig.savefig(out / f"{name}.png", dpi=110)
    plt.close(fig)
    params = {v.name: v.start for v in md.modelVariables
              if v.causality in ("parameter", "input") and v.start is not None}
    final = {n: float(r[n][-1]) for p in panels for n in p}
    print(f"  {name}: {wall:.2f} s wall; at the end " + ", ".join(f"{k} {v:.6g}" for k, v in final.items())
          + f" -> {out / (name + '.csv')}, {out / (name + '.png')}", flush=True)
    return {"description": md.description, "model_name": md.modelName, "stop_s": stop, "step_s": step,
            "parameters": params, "final": final, "wall_s": wall}


# ------------------------------------------------------------------ publishing

def _um(x, sign=False):
    return f"{x * 1e6:+.2f} µm".replace("-", "−") if sign else f"{abs(x) * 1e6:.2f} µm"


def _m(x, fmt):
    """A number with a typographic minus."""
    return format(x, fmt).replace("-", "−")


def fmu_table(e):
    inv, std, two = e["InvertedRollerScrew"], e["RollerScrew"], e["TwoStageRollerScrew"]

    def exp(x, speed):
        return (f"{speed}, {abs(x['load_force_N']) / 1e3:.0f} kN resisting, both ramped in over "
                f"{x['ramp_s']:g} s ({x['ramp_revolutions']:.2f} drive revolution); "
                f"{x['revolutions']:.2f} drive revolutions in {x['stop_s']:g} s")

    rows = [
        "| FMU (`modelIdentifier`) | mechanism | default design | default experiment |",
        "|---|---|---|---|",
        "| `RollerScrew` | standard PRSM: screw driven, nut translates; ring gears in the nut | "
        "Coupled Excitation's design made consistent: d_s/d_r/d_n 27/9/45 mm (the paper prints 25/10/45, whose nut and "
        "roller helices differ), P 2.5 mm, starts 5/1/5, 45°, module 0.5 mm, gears 90/18, 10 rollers | "
        + exp(std, f"{std['drive_speed_command_rad_s'] * RPM:.0f} rpm screw") + " |",
        "| `InvertedRollerScrew` | inverted PRSM: nut driven, screw translates without rotating; gears "
        "on the screw | Inverted Assemblies / Inverted Comprehensive Table 1: 22.5/7.5/37.5 mm, P 1.5 mm, starts 3/1/3, gears 45/15, "
        "9 rollers | " + exp(inv, f"{inv['drive_speed_command_rad_s'] * RPM:.0f} rpm nut") + " |",
        "| `TwoStageRollerScrew` | two-stage PRSM: primary screw driven, hexagon turns the secondary "
        "hollow screw, thrust bearing, push rod | Two-Stage Table 1 (both stages), 11 and 10 rollers | "
        + exp(two, f"{math.degrees(two['drive_speed_command_rad_s']):.0f} °/s") + " |",
    ]
    g = e.get("GearPair")
    if g:
        p = g["parameters"]
        kind = "period 1" if g["section_spread"] < 1e-6 else "not period 1"
        contact = ("loses contact every period" if g["x_min"] < 1 else "stays in mesh") + (
            ", hits the back flanks" if g["x_min"] < -1 else "")
        rows.append(
            "| `GearPair` | non-dimensional gear pair with backlash and mesh-stiffness variation "
            "(Kahraman and Singh; the roller gear subsystem of Coupled Excitation), for nonlinear vibration analysis | "
            f"ζ {p['dampingRatio']:g}, ε {p['stiffnessVariation']:g}, F<sub>m</sub> {p['meanForce']:g}, "
            f"F<sub>h</sub> {p['excitationForce']:g}, Ω {p['frequencyRatio']:g}, from x = {p['x0']:g} at rest | "
            f"{g['periods']:.0f} forcing periods (τ = {g['stop']:.1f}); the response is {kind} and {contact} "
            f"(x from {g['x_min']:.3f} to {g['x_max']:.3f}) |")
    rows += companion_rows(e)
    return "\n".join(rows)


def companion_rows(e):
    """The FMU table's rows of the closed loop's companion FMUs, from their default experiments
    (parameters as the FMU declares them, final outputs as it computed them)."""
    rows = []
    m = e.get("ServoMotor")
    if m:
        p, f = m["parameters"], m["final"]
        rows.append(
            "| `ServoMotor` | permanent-magnet synchronous servo motor in the dq frame with PI current loops "
            "(decoupling, voltage limit, anti-windup), friction; torque output (rigid or through a compliant "
            "coupling) or speed output | "
            f"{int(p['polePairs'])} pole pairs, K<sub>t</sub> {float(p['torqueConstant']):g} N m/A, "
            f"R {float(p['resistance']):g} Ω, L<sub>d</sub>/L<sub>q</sub> {float(p['inductanceD']) * 1e3:g}/"
            f"{float(p['inductanceQ']) * 1e3:g} mH, {float(p['currentLimit']):g} A, "
            f"{float(p['dcLinkVoltage']):g} V DC link, rotor inertia {float(p['rotor.inertia']):g} kg m², "
            f"current-loop bandwidth "
            f"{float(p['currentLoop.bandwidth']) / (2 * math.pi):.0f} Hz | "
            f"a {float(p['torqueCommand']):g} N m command step against a locked shaft for {m['stop_s']:g} s: "
            f"q current {f['current.q']:.4g} A, torque {f['electromagneticTorque']:.4g} N m at the end |")
    c = e.get("PositionController")
    if c:
        p, f = c["parameters"], c["final"]
        kind = {0: "no profile", 1: "trapezoidal profile", 2: "jerk-limited (double S) profile"}.get(
            int(p["profile.type"]), "profile")
        rows.append(
            "| `PositionController` | cascaded position (P, velocity feedforward) and speed (PI, acceleration "
            "feedforward) loops, limits, anti-windup, profile generator, optional sampling | "
            f"K<sub>v</sub> {float(p['positionLoop.gain']):g} 1/s, speed gain {float(p['speedLoop.gain']):.4g} N m s/rad, "
            f"T<sub>i</sub> {float(p['speedLoop.integralTime']) * 1e3:.3g} ms, {kind} at "
            f"{float(p['profile.maxSpeed']) * 1e3:g} mm/s, {float(p['profile.maxAcceleration']):g} m/s², "
            f"{float(p['profile.maxJerk']):g} m/s³, torque limit {float(p['torqueLimit']):g} N m | "
            f"the reference of a move to {float(p['positionSetpoint']) * 1e3:g} mm with the measurements at rest "
            f"(open loop) for {c['stop_s']:g} s: reference {f['positionReference'] * 1e3:.4f} mm at the end |")
    lp = e.get("LoadProfile")
    if lp:
        p, f = lp["parameters"], lp["final"]
        n = int(p["points"])
        pts = ", ".join(f"{float(p[f'profile.time[{k}]']) * 1e3:g} ms: {_m(float(p[f'profile.force[{k}]']) / 1e3, 'g')} kN"
                        for k in range(1, n + 1))
        rows.append(
            "| `LoadProfile` | a force as a piecewise-linear time table (up to 16 points, held outside): "
            f"the closed loop's load | {n} points ({pts}) | {lp['stop_s']:g} s; force "
            f"{_m(f['force'] / 1e3, '.4g')} kN at the end |")
    return rows


def sign_table(e):
    lu, rl = e["InvertedRollerScrew_lumped"]["stage"], e["InvertedRollerScrew"]["stage"]
    lt, rt = e["InvertedRollerScrew_lumped"]["te_end_m"], e["InvertedRollerScrew"]["te_end_m"]
    return "\n".join([
        "| output | lumped (`dynamics.model` = 0) | roller level (`dynamics.model` = 1) |",
        "| --- | --- | --- |",
        f"| `deflection` | {_um(lu['deflection'], True)} | {_um(rl['deflection'], True)} |",
        f"| `transmissionError` | {_um(lt, True)} | {_um(rt, True)} |",
        f"| `threadAxialForce` | {lu['threadAxialForce'] / 1e3:.2f} kN | {rl['threadAxialForce'] / 1e3:.2f} kN |",
        f"| `axialStiffness` | {lu['axialStiffness'] / 1e6:.0f} N/µm | {rl['axialStiffness'] / 1e6:.0f} N/µm |",
    ])


def inverted_paragraph(e, cm):
    x = e["InvertedRollerScrew"]
    lumped = e["InvertedRollerScrew_lumped"]
    st = x["stage"]
    w = x["drive_speed_mean_rad_s"]
    left, right = st.get("gearForceLeft_onset_s"), st.get("gearForceRight_onset_s")
    lm, rm = st["gearForceLeft_mean_abs"], st["gearForceRight_mean_abs"]
    gears = (f"The gears carry nothing at first: the rolling contacts' creep lets the rollers' spin "
             f"phase drift until it has used up the backlash, after {left:.3f} s at the left end and "
             f"{right:.3f} s at the right; from then on the gears carry {st['gear_p10']:.1f} to "
             f"{st['gear_p90']:.1f} N (10th to 90th percentile of both ends), pulsing at the mesh "
             f"frequency; mean after the ramp {lm:.1f} N left, {rm:.1f} N right."
             ) if left is not None and right is not None else "The gears carry no load in this run."
    return (
        f"The inverted default experiment: the nut ramps to {x['drive_speed_command_rad_s'] * RPM:.0f} rpm "
        f"over its first revolution and turns {x['revolutions']:.2f} revolutions in "
        f"{x['stop_s']:g} s; after the ramp the rollers orbit at {st['rollerOrbitSpeed'] / w:.4f} and spin "
        f"at {st['rollerSpinSpeed'] / w:.4f} times the nut speed (Inverted Assemblies' formulas: 0.625 and 1.875), "
        f"the screw lags its rigid-body position by {_um(x['te_end_m'])} under "
        f"{abs(x['load_force_N']) / 1e3:.0f} kN (the elastic deflection of its threads with friction on "
        f"the flanks; {_um(lumped['te_end_m'])} in the lumped model, whose friction acts at the drive), "
        f"and each roller carries {st['screwContactForce']:.0f} N on the screw side (both flanks; "
        f"{st['screwBackFlankForce']:.0f} N of it on the back flank, which takes the nut flank's friction) "
        f"and {st['nutContactForce']:.0f} N on the nut side (means after the ramp). {gears} "
        f"Efficiency after the ramp: {x['efficiency']:.3f}.")


def validation_summary(cm):
    base = next(c for c in cm["cases"] if c["rpm"] == 1200 and c["load_N"] == 20000.0)
    five = next(c for c in cm["cases"] if c["rpm"] == 1200 and c["load_N"] == 5000.0)
    worst_res = max(abs(c["energy_residual_rel"]) for c in cm["cases"])
    rows = [
        "| quantity | ours | papers (Inverted Assemblies / Comprehensive) |",
        "|---|---|---|",
        f"| orbit, spin, screw speed against theory (Table 3) | {_m(100 * base['orbit_err'], '+.3f')} %, "
        f"{_m(100 * base['spin_err'], '+.3f')} %, {_m(100 * base['v_err'], '+.3f')} % | −1.2 %, −1.2 %, −0.6 % |",
        f"| thread force per roller, screw / nut side | {base['F_rs']:.0f} / {base['F_rn']:.0f} N | 3625 / 3846 N |",
        f"| the same at 5 kN | {five['F_rs']:.0f} / {five['F_rn']:.0f} N | 946 / 955 N |",
        f"| gear forces, left / right end | {base['gear_left_abs']:.1f} / {base['gear_right_abs']:.1f} N | unequal (no numbers) |",
        f"| journal forces, left / right | {base['journal_left']:.2f} / {base['journal_right']:.2f} N | unequal (no numbers) |",
        f"| transmission error peak to peak (Table 5) | {base['te_p2p_um']:.3f} µm about a mean of "
        f"{_m(base['te_mean_um'], '.2f')} µm | 3.90 µm about a mean near 0 |",
        f"| efficiency | {base['efficiency']:.3f} | not reported |",
        f"| energy account residual, worst of the 7 cases | {worst_res:.1e} of the drive work | not reported |",
    ]
    two = {d["quantity"]: d for d in cm["two_stage"]}
    std = cm["standard"]
    # seed 003 Table 2 prints its theory rounded (44.44, 88.88 mm/s); the exact values at 800 deg/s:
    # v_N1 = 800/360 rev/s x 5 starts x 4 mm, v_N2 twice that, carrier 300 and spin 1500 deg/s
    v1 = 800 / 360 * 5 * 4.0
    exact = {"v_N1 [mm/s]": v1, "v_N2 [mm/s]": 2 * v1, "omega_c1 [deg/s]": 300.0,
             "omega_R1 [deg/s]": 1500.0, "omega_c2 [deg/s]": 300.0, "omega_R2 [deg/s]": 1500.0}
    worst = max(max(abs(d["ours"] - exact[d["quantity"]]) / exact[d["quantity"]] for d in cm["two_stage"]),
                max(abs(v) / 100 for v in std.values()))
    paper_dev = [abs(d["paper"] - d["theory"]) / d["theory"] * 100 for d in cm["two_stage"]]
    text = (
        "\n".join(rows) + "\n\n"
        f"The two-stage FMU against Two-Stage Table 2 (at 800 °/s, means after the ramp): v_N1 "
        f"{two['v_N1 [mm/s]']['ours']:.3f} and v_N2 {two['v_N2 [mm/s]']['ours']:.3f} mm/s, carrier "
        f"{two['omega_c1 [deg/s]']['ours']:.3f} °/s and roller spin {two['omega_R1 [deg/s]']['ours']:.3f} / "
        f"{two['omega_R2 [deg/s]']['ours']:.3f} °/s (stage 1 / 2), where the paper's simulation sits "
        f"{min(paper_dev):.1f} to {max(paper_dev):.1f} % below the theory; the standard FMU against its "
        f"kinematic formulas: orbit {_m(std['orbit_err'], '+.4f')} %, spin {_m(std['spin_err'], '+.4f')} %, "
        f"nut speed {_m(std['v_err'], '+.4f')} %: both within {_m(worst * 100, '.4f')} % of the exact "
        f"theory. Nut-side minus screw-side thread force at the baseline: "
        f"{base['F_rn'] - base['F_rs']:+.0f} N over both flanks of each side, "
        f"{(base['F_rn'] - base['F_rn_back']) - (base['F_rs'] - base['F_rs_back']):+.0f} N on the loaded "
        f"flanks alone, the screw side's back flank carrying {base['F_rs_back']:.0f} N (the paper: "
        f"3846 − 3625 = +221 N; see [physics](physics.md#thread-contact-kinematics-where-the-flanks-touch-and-how-they-slide) "
        f"for why a back flank carries load).")
    return text


def thread_table(rows):
    def f(r, k):
        return float(r[k])
    label = {"RollerScrew": "standard (Coupled Excitation, made consistent)", "InvertedRollerScrew": "inverted (Inverted Assemblies)",
             "TwoStageRollerScrew": "two-stage (Two-Stage)"}
    out = ["| design | load | axial stiffness | first-thread share (nut / screw side; even share) | "
           "peak Hertz pressure | buckling safety factor |", "|---|---|---|---|---|---|"]
    for r in rows:
        two = r["fmu"] == "TwoStageRollerScrew"
        name = label[r["fmu"]] + (f", stage {r['stage']}" if two else "")
        first = (not two) or r["stage"] == "1"
        buck = ""
        if first:
            buck = f"{f(r, 'buckling_safety_factor'):.3g}"
            if abs(f(r, "length_factor_ratio") - 1) > 1e-9:
                buck += f" (stepped column, {f(r, 'critical_load_N') / 1e3:.1f} kN critical)"
        stiff = f"{f(r, 'stiffness_N_per_m') / 1e6:.0f} N/µm"
        if not two:
            stiff += f" ({f(r, 'half_load_stiffness_N_per_m') / 1e6:.0f} at {f(r, 'load_N') / 2e3:.0f} kN)"
        out.append(
            f"| {name}, {r['rollers']} rollers × {r['threads']} threads | {f(r, 'load_N') / 1e3:.0f} kN | {stiff} | "
            f"{f(r, 'first_nut_share'):.3f} / {f(r, 'first_screw_share'):.3f} ({f(r, 'even_share'):.3f}) | "
            f"{f(r, 'peak_pressure_Pa') / 1e6:.0f} MPa | {buck} |")
    return "\n".join(out)


def efficiency_summary(eff):
    """One sentence per design: forward and back-driven efficiency at seed 001's friction."""
    label = {"RollerScrew": "standard", "InvertedRollerScrew": "inverted",
             "TwoStageRollerScrew": "two-stage"}
    parts = []
    for name, ds in eff["designs"].items():
        d = ds[0]
        parts.append(f"{label[name]} {d['forward']:.3f} forward and {d['back']:.3f} back-driven "
                     f"(closed form {d['forward_closed_form']:.3f} / {d['back_closed_form']:.3f})")
    sweep = eff["lead_sweep"]
    lumped = max(abs(ds[0]["lumped_torque"] / ds[0]["forward_torque"] - 1) for ds in eff["designs"].values())
    return (f"Efficiency at Inverted Assemblies' friction (μ<sub>d</sub> 0.10), roller level: {'; '.join(parts)}. "
            f"On the inverted design it rises with the lead from {sweep[0]['forward']:.3f} at "
            f"{sweep[0]['lead'] * 1e3:.1f} mm to {sweep[-1]['forward']:.3f} at {sweep[-1]['lead'] * 1e3:.1f} mm. "
            f"The lumped model's lossy gear gives the roller level's drive torque within "
            f"{100 * lumped:.2f} %.")


def two_stage_paragraph(e):
    x = e["TwoStageRollerScrew"]
    return (f"Default experiment as run by `fmu-pack/experiments.py`: {math.degrees(x['drive_speed_command_rad_s']):.0f} °/s, "
            f"{abs(x['load_force_N']) / 1e3:.0f} kN resisting, ramp {x['ramp_s']:g} s "
            f"({x['ramp_revolutions']:.2f} revolution), {x['revolutions']:.2f} drive revolutions in "
            f"{x['stop_s']:g} s; transmission error at the end {_m(x['te_end_m'] * 1e6, '.2f')} µm, "
            f"efficiency after the ramp {x['efficiency']:.3f}.")


def two_stage_errors(tb):
    """How the two stages' errors add, from te_budget.json."""
    ts = tb["two_stage"]
    p = ts["perfect"]
    rows = ["| case | TE peak to peak [µm] | mean shift from perfect [µm] |", "|---|---|---|"]
    for k, v in ts.items():
        rows.append(f"| {k} | {v['p2p_um']:.4f} | {v['mean_um'] - p['mean_um']:+.4f} |")
    s1, s2 = ts["stage 1 accuracy case"], ts["stage 2 accuracy case"]
    rows.append(f"| sum of the two stages alone | {s1['p2p_um'] + s2['p2p_um'] - p['p2p_um']:.4f} | "
                f"{s1['mean_um'] + s2['mean_um'] - 2 * p['mean_um']:+.4f} |")
    return ("How the stages' errors add (the accuracy case, fmu-pack/accuracy.py, on one stage or both; the "
            "default experiment, `fmu-pack/te_budget.py`): the push rod's transmission error is the sum of the two "
            "stages' deflections, each stage moving its translating member by its own lead, so each stage's errors "
            "enter with that stage's orders and their shifts and drifts add.\n\n" + "\n".join(rows))


def publish(res):
    """Copies the run in `res` into the repository (see the module docstring)."""
    import csv

    print(f"publishing {res} into README.md and fmu-pack/doc/ ...", flush=True)
    e = json.loads((res / "experiments.json").read_text())
    cm = json.loads((res / "case_matrix.json").read_text())
    with open(res / "thread_figures.csv") as fh:
        rows = list(csv.DictReader(fh))
    for p in sorted(res.glob("*.png")):
        if p.name.startswith("InvertedRollerScrew") or p.name in ("efficiency_lead.png", "GearPair.png") or p.name.endswith(("_te.png", "_te_accuracy.png")):
            shutil.copy(p, DOC / p.name)
    eff = json.loads((res / "efficiency.json").read_text())
    shutil.copy(res / "case_matrix.md", DOC / "validation.md")
    shutil.copy(res / "te_budget.md", DOC / "te_budget.md")
    inv = e["InvertedRollerScrew"]
    lu = e["InvertedRollerScrew_lumped"]["stage"]
    blocks = {
        "fmu-table": fmu_table(e),
        "inverted-default": inverted_paragraph(e, cm),
        "validation-summary": validation_summary(cm),
        "thread-figures": thread_table(rows),
        "sign-conventions": sign_table(e),
        "efficiency-table": (res / "efficiency.md").read_text().rstrip("\n"),
        "efficiency-summary": efficiency_summary(eff),
        "deflection-numbers": (
            f"In the inverted default experiment `deflection` ends at {_um(lu['deflection'], True)} "
            f"in the lumped model and at {_um(inv['stage']['deflection'], True)} at roller level, and "
            f"`axialStiffness` at {lu['axialStiffness'] / 1e6:.0f} and "
            f"{inv['stage']['axialStiffness'] / 1e6:.0f} N/µm."),
    }
    for path in [ROOT / "README.md", *sorted(DOC.glob("*.md"))]:
        rewrite_blocks(path, {k: v for k, v in blocks.items()})
    tb = json.loads((res / "te_budget.json").read_text())
    rewrite_blocks(DOC / "TwoStageRollerScrew.md", {"two-stage-default": two_stage_paragraph(e),
                                                    "two-stage-errors": two_stage_errors(tb)})
    print("  README.md, fmu-pack/doc/validation.md, fmu-pack/doc/*.png updated", flush=True)


if __name__ == "__main__":
    main()
