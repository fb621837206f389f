"""Efficiency of the three roller screw FMUs from the flank friction, and its dependence on the
lead: every figure a run of the FMUs through fmpy.

Per design (roller level, dynamics.model = 1, the default experiment's speed and load):
driving forward and back-driven (the drive speed reversed, the load pushing), at the default
friction (seed 001: mu_d 0.10, mu_s 0.15) and at half of it: the efficiency over the window
after the ramp from the works (out over in), the FMU's closed form (energy.forwardEfficiency,
energy.backDrivenEfficiency), the drive torque, the flank forces (loaded and back flank per
side), the friction components, spin moments and sliding speeds, and the lumped model's drive
torque against the roller level's. Then a lead sweep on the inverted design (pitch 1 to 3 mm,
lead 3 P).

usage: python fmu-pack/efficiency.py FMU_DIR OUT_DIR
    writes OUT_DIR/efficiency.json, OUT_DIR/efficiency.md (published into
    fmu-pack/doc/physics.md by experiments.py --publish) and OUT_DIR/efficiency_lead.png.
"""

import json
import math
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from fmpy import read_model_description  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fmpy_checked import simulate_fmu  # noqa: E402  (raises on a Discard)

NAMES = ["RollerScrew", "InvertedRollerScrew", "TwoStageRollerScrew"]
LABEL = {"RollerScrew": "standard", "InvertedRollerScrew": "inverted",
         "TwoStageRollerScrew": "two-stage"}
SIDES = ("screw", "nut")
FIELDS = ["ContactForce", "BackFlankForce", "FrictionRadial", "FrictionTangential",
          "FrictionAxial", "SpinMoment", "SlidingSpeed"]
PITCHES = [1.0e-3, 1.5e-3, 2.0e-3, 2.5e-3, 3.0e-3]


def start(md, name):
    return next(float(v.start) for v in md.modelVariables if v.name == name)


def prefixes(md):
    names = {v.name for v in md.modelVariables}
    return [""] if "screwContactForce" in names else ["stage1.", "stage2."]


def run(fmu, md, values, outputs):
    stop = float(md.defaultExperiment.stopTime)
    return simulate_fmu(str(fmu), start_values=values, output=outputs,
                        output_interval=stop / 400)


def window(r, t0):
    return r["time"] >= t0 - 1e-12


def efficiency_of(r, t0):
    """Out over in over the window, forward or back-driven, from the works."""
    w = window(r, t0)
    dd = r["energy.driveWork"][w][-1] - r["energy.driveWork"][w][0]
    dl = r["energy.loadWork"][w][-1] - r["energy.loadWork"][w][0]
    return float(-dl / dd) if dd > 0 else float(-dd / dl)


def mean(r, name, t0):
    w = window(r, t0)
    t, y = r["time"][w], r[name][w]
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)) / (t[-1] - t[0]))


def design(fmu, md, mu):
    ramp = start(md, "ramp.duration")
    pre = prefixes(md)
    outs = ["energy.driveWork", "energy.loadWork", "energy.forwardEfficiency",
            "energy.backDrivenEfficiency", "drive.torque", "lead" if pre == [""] else "stage1.lead"]
    for p in pre:
        outs += [p + s + f for s in SIDES for f in FIELDS] + [p + "screwContactOffset", p + "nutContactOffset"]
    friction = {"dynamics.dynamicFriction": mu, "dynamics.staticFriction": 1.5 * mu}
    res = {"mu": mu}
    for sense, key in ((1.0, "forward"), (-1.0, "back")):
        values = dict(friction)
        values["drive.speedCommand"] = sense * start(md, "drive.speedCommand")
        r = run(fmu, md, values, outs)
        res[key] = efficiency_of(r, ramp)
        res[key + "_closed_form"] = float(r["energy.forwardEfficiency" if sense > 0 else "energy.backDrivenEfficiency"][-1])
        res[key + "_torque"] = mean(r, "drive.torque", ramp)
        if sense > 0:
            res["stages"] = []
            for p in pre:
                st = {s + f: mean(r, p + s + f, ramp) for s in SIDES for f in FIELDS}
                st["screwContactOffset"] = float(r[p + "screwContactOffset"][-1])
                st["nutContactOffset"] = float(r[p + "nutContactOffset"][-1])
                res["stages"].append(st)
    lumped = run(fmu, md, dict(friction, **{"dynamics.model": 0}), ["drive.torque", "energy.driveWork", "energy.loadWork"])
    res["lumped_torque"] = mean(lumped, "drive.torque", ramp)
    res["lumped_forward"] = efficiency_of(lumped, ramp)
    return res


def lead_sweep(fmu, md):
    ramp = start(md, "ramp.duration")
    rows = []
    for p in PITCHES:
        row = {"pitch": p, "lead": 3 * p}
        for sense, key in ((1.0, "forward"), (-1.0, "back")):
            values = {"pitch": p, "drive.speedCommand": sense * start(md, "drive.speedCommand")}
            r = run(fmu, md, values, ["energy.driveWork", "energy.loadWork", "energy.forwardEfficiency",
                                      "energy.backDrivenEfficiency", "nutSlidingSpeed", "nutContactOffset",
                                      "load.velocity", "nutSpinMoment", "screwSpinMoment"])
            row[key] = efficiency_of(r, ramp)
            row[key + "_closed_form"] = float(r["energy.forwardEfficiency" if sense > 0 else "energy.backDrivenEfficiency"][-1])
            if sense > 0:
                row["slip_over_speed"] = mean(r, "nutSlidingSpeed", ramp) / mean(r, "load.velocity", ramp)
                row["nut_offset"] = float(r["nutContactOffset"][-1])
        rows.append(row)
        print(f"  inverted, pitch {p * 1e3:.1f} mm (lead {3 * p * 1e3:.1f} mm): forward {row['forward']:.4f}, "
              f"back-driven {row['back']:.4f}", flush=True)
    return rows


def markdown(designs, sweep):
    lines = ["| design (lead) | mu_d | forward: FMU run | closed form | back-driven: FMU run | closed form "
             "| drive torque, roller level | lumped | difference |",
             "|---|---|---|---|---|---|---|---|---|"]
    for name, ds in designs.items():
        for d in ds:
            lines.append(
                f"| {LABEL[name]} ({' + '.join(f'{x * 1e3:.1f}' for x in d['leads'])} mm) | {d['mu']:.2f} | {d['forward']:.4f} | "
                f"{d['forward_closed_form']:.4f} | {d['back']:.4f} | {d['back_closed_form']:.4f} | "
                f"{d['forward_torque']:.2f} N m | {d['lumped_torque']:.2f} N m | "
                f"{100 * (d['lumped_torque'] / d['forward_torque'] - 1):+.2f} % |")
    lines += ["", "Per roller and side at the default friction, driving forward (means over the window "
              "after the ramp; normal forces of the loaded and the back flank, friction on the roller "
              "radial / tangential / axial, spin moment, sliding speed at the contact point, the contact "
              "point's distance from the line of centres):", "",
              "| design, side | loaded flank | back flank | friction r / t / a | spin moment | sliding speed | contact offset |",
              "|---|---|---|---|---|---|---|"]
    for name, ds in designs.items():
        d = ds[0]
        for k, st in enumerate(d["stages"]):
            stage = f" stage {k + 1}" if len(d["stages"]) > 1 else ""
            for s in SIDES:
                lines.append(
                    f"| {LABEL[name]}{stage}, {s} side | {st[s + 'ContactForce'] - st[s + 'BackFlankForce']:.0f} N | "
                    f"{st[s + 'BackFlankForce']:.0f} N | {st[s + 'FrictionRadial']:.1f} / "
                    f"{st[s + 'FrictionTangential']:.1f} / {st[s + 'FrictionAxial']:.1f} N | "
                    f"{st[s + 'SpinMoment'] * 1e3:.2f} N mm | {st[s + 'SlidingSpeed'] * 1e3:.1f} mm/s | "
                    f"{st[s + 'ContactOffset'] * 1e3:.3f} mm |")
    lines += ["", "Lead sweep on the inverted design (pitch changed, everything else the default; "
              "seed 001's friction):", "",
              "| pitch | lead | forward: FMU run | closed form | back-driven: FMU run | closed form "
              "| nut-side sliding / screw speed | nut-side contact offset |",
              "|---|---|---|---|---|---|---|---|"]
    for r in sweep:
        lines.append(
            f"| {r['pitch'] * 1e3:.1f} mm | {r['lead'] * 1e3:.1f} mm | {r['forward']:.4f} | "
            f"{r['forward_closed_form']:.4f} | {r['back']:.4f} | {r['back_closed_form']:.4f} | "
            f"{r['slip_over_speed']:.3f} | {r['nut_offset'] * 1e3:.3f} mm |")
    return "\n".join(lines) + "\n"


def plot(sweep, path):
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    lead = [r["lead"] * 1e3 for r in sweep]
    ax.plot(lead, [r["forward"] for r in sweep], "o-", label="forward, FMU run")
    ax.plot(lead, [r["forward_closed_form"] for r in sweep], "k--", lw=0.8, label="forward, closed form")
    ax.plot(lead, [r["back"] for r in sweep], "s-", label="back-driven, FMU run")
    ax.plot(lead, [r["back_closed_form"] for r in sweep], "k:", lw=0.8, label="back-driven, closed form")
    ax.set_xlabel("lead [mm]")
    ax.set_ylabel("efficiency [-]")
    ax.set_title("InvertedRollerScrew: efficiency against lead (mu_d = 0.10)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    fmu_dir, out = Path(sys.argv[1]), Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    designs = {}
    for name in NAMES:
        fmu = fmu_dir / f"{name}.fmu"
        md = read_model_description(str(fmu))
        designs[name] = []
        for mu in (0.10, 0.05):
            d = design(fmu, md, mu)
            pre = prefixes(md)
            d["leads"] = [start(md, p + "pitch") * start(md, p + "screwStarts") for p in pre]
            designs[name].append(d)
            print(f"  {name}, mu_d {mu:.2f}: forward {d['forward']:.4f} (closed form {d['forward_closed_form']:.4f}), "
                  f"back-driven {d['back']:.4f} ({d['back_closed_form']:.4f}), torque {d['forward_torque']:.2f} N m, "
                  f"lumped {d['lumped_torque']:.2f} N m", flush=True)
    fmu = fmu_dir / "InvertedRollerScrew.fmu"
    sweep = lead_sweep(fmu, read_model_description(str(fmu)))
    wall = time.perf_counter() - t0
    (out / "efficiency.json").write_text(json.dumps({"designs": designs, "lead_sweep": sweep, "wall_s": wall}, indent=1))
    (out / "efficiency.md").write_text(markdown(designs, sweep))
    plot(sweep, out / "efficiency_lead.png")
    print(f"efficiency of the three designs and the lead sweep in {wall:.1f} s -> {out / 'efficiency.md'}, "
          f"{out / 'efficiency.json'}, {out / 'efficiency_lead.png'}", flush=True)


if __name__ == "__main__":
    main()
