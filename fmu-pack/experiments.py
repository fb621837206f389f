"""Runs each FMU's default experiment through fmpy and writes, per FMU, a CSV of every output
and a PNG plot into the results folder.

usage: python fmu-pack/experiments.py FMU_DIR RESULTS_DIR
"""

import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from fmpy import read_model_description, simulate_fmu  # noqa: E402
from fmpy.util import write_csv  # noqa: E402

NAMES = ["RollerScrew", "InvertedRollerScrew", "TwoStageRollerScrew"]
RPM = 60 / (2 * math.pi)


def stage_fields(r, field):
    """(label, name) of a per-stage output: one stage, or stage1/stage2."""
    if field in r.dtype.names:
        return [("", field)]
    return [(f"stage {i} ", f"stage{i}.{field}") for i in (1, 2) if f"stage{i}.{field}" in r.dtype.names]


def plot(name, r):
    t = r["time"]
    fig, ax = plt.subplots(4, 2, figsize=(11, 11), sharex=True)
    ax = ax.ravel()
    ax[0].plot(t, r["drive.speed"] * RPM, label="drive")
    for lbl, f in stage_fields(r, "rollerOrbitSpeed"):
        ax[0].plot(t, r[f] * RPM, label=f"{lbl}roller orbit")
    for lbl, f in stage_fields(r, "rollerSpinSpeed"):
        ax[0].plot(t, r[f] * RPM, "--", label=f"{lbl}roller spin")
    ax[0].set_ylabel("speed [rpm]")
    ax[0].legend(fontsize=8)
    ax[1].plot(t, r["load.position"] * 1e3, label="load (translating member)")
    ax[1].plot(t, r["rigidPosition"] * 1e3, ":", label="rigid-body position")
    if "intermediate.position" in r.dtype.names:
        ax[1].plot(t, r["intermediate.position"] * 1e3, label="primary nut")
    ax[1].set_ylabel("position [mm]")
    ax[1].legend(fontsize=8)
    ax[2].plot(t, r["transmissionError"] * 1e6)
    ax[2].set_ylabel("transmission error [µm]")
    for lbl, f in stage_fields(r, "threadAxialForce"):
        ax[3].plot(t, r[f] * 1e-3, label=f"{lbl}thread axial force")
    ax[3].set_ylabel("force [kN]")
    ax[3].legend(fontsize=8)
    # Seed 001's quantities per roller: thread contact forces, gear and journal forces.
    for lbl, f in stage_fields(r, "screwContactForce"):
        ax[4].plot(t, r[f], label=f"{lbl}screw side")
    for lbl, f in stage_fields(r, "nutContactForce"):
        ax[4].plot(t, r[f], "--", label=f"{lbl}nut side")
    ax[4].set_ylabel("thread contact force per roller [N]")
    ax[4].legend(fontsize=8)
    for side in ("Left", "Right"):
        for lbl, f in stage_fields(r, f"gearForce{side}"):
            ax[5].plot(t, r[f], label=f"{lbl}gear {side.lower()}")
        for lbl, f in stage_fields(r, f"journalForce{side}"):
            ax[5].plot(t, r[f], ":", label=f"{lbl}journal {side.lower()}")
    ax[5].set_ylabel("gear and journal force per roller [N]")
    ax[5].legend(fontsize=7, ncol=2)
    ax[6].plot(t, r["drive.torque"])
    ax[6].set_ylabel("drive torque [N m]")
    ax[7].plot(t, r["energy.driveWork"], label="drive work")
    ax[7].plot(t, -r["energy.loadWork"], label="work against the load")
    ax[7].plot(t, r["energy.dissipated"], label="dissipated")
    ax[7].set_ylabel("energy [J]")
    ax[7].legend(fontsize=8, title=f"efficiency after the ramp {r['energy.efficiency'][-1]:.3f}",
                 title_fontsize=8)
    for a in ax[6:]:
        a.set_xlabel("time [s]")
    for a in ax:
        a.grid(True, alpha=0.3)
    fig.suptitle(f"{name}: default experiment")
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


def main():
    fmu_dir, out = Path(sys.argv[1]), Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    for name in NAMES:
        fmu = fmu_dir / f"{name}.fmu"
        md = read_model_description(str(fmu))
        stop = float(md.defaultExperiment.stopTime)
        r = simulate_fmu(str(fmu), output_interval=stop / 2000)
        write_csv(str(out / f"{name}.csv"), r)
        fig = plot(name, r)
        fig.savefig(out / f"{name}.png", dpi=110)
        plt.close(fig)
        if (out / f"{name}_stiffness.csv").exists():
            plot_thread_figures(name, out)
        last = {f: r[f][-1] for f in ("drive.speed", "load.position", "transmissionError", "drive.torque")}
        print(
            f"{name}: t = {r['time'][-1]:.3f} s, drive {last['drive.speed'] * RPM:.1f} rpm, "
            f"position {last['load.position'] * 1e3:.3f} mm, TE {last['transmissionError'] * 1e6:.2f} um, "
            f"torque {last['drive.torque']:.2f} N m -> {out / (name + '.csv')}, {out / (name + '.png')}"
        )


if __name__ == "__main__":
    main()
