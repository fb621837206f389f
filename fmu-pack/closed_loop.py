"""Closed-loop co-simulation of the servo axis: PositionController -> ServoMotor ->
InvertedRollerScrew <- LoadProfile, through the SSP ServoAxis.ssp and the master of
fmu-pack/cosim.

One command:

    .venv/bin/python fmu-pack/closed_loop.py [OUT_DIR] [--fmu-dir DIR] [--publish README.md]

(default OUT_DIR results/, FMUs from dist/). It

1. writes ServoAxis.ssp (torque coupling, the recommended one) and ServoAxisSpeedCoupled.ssp
   (speed coupling) into OUT_DIR, validates both against the SSP 1.0 schemas, runs
   ServoAxis.ssp through fmpy's simulate_ssp and through the master's Jacobi at the same
   step (the difference is printed and kept: bit-identical is expected), and runs both
   archives unchanged in libcosim (libcosimpy), fmpy's simulate_ssp and the master over the
   first 0.2 s (the move's start included): every output connector compared, the bound
   values read back from each engine;
2. reads ServoAxis.ssp back and runs the scenario (the 20 kN load ramped in over 50 ms, the
   set point 0 -> 10 mm at 0.1 s, the move at the rated 90 mm/s, to 0.5 s) with the
   roller-level screw and the linear scale, and again with the motor encoder (semi-closed
   loop): closed_loop.csv, closed_loop.png;
3. checks the energy balance across the three FMUs at two step sizes;
4. compares the variable-step master (step doubling with FMU-state rollback) with fixed steps
   on a 20 kN load step while holding position, against a Richardson-extrapolated fine
   fixed-step reference;
5. sweeps the communication step for both causalities and the split inertia (lumped screw)
   and compares the limits with the linear estimate: closed_loop_stability.png, .json;
6. writes closed_loop.json (the figures the README and fmu-pack/doc/cosimulation.md quote).

--publish README.md rewrites the block `closed-loop` of README.md, the block `cosim-results`
of fmu-pack/doc/cosimulation.md and the block `ssp-engines` of cosimulation.md and
fmu-pack/doc/import.md from that JSON, copies the two plots into
fmu-pack/doc/ and writes fmu-pack/doc/closed_loop_limits.json (the brackets the tests check).
--from-results skips the simulations and publishes OUT_DIR's JSON files.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import numpy as np  # noqa: E402

from cosim import engines  # noqa: E402
from cosim import servo_axis as SA  # noqa: E402
from cosim import ssp, stability  # noqa: E402
from cosim.system import build_master  # noqa: E402

H_MAIN = 1e-4  # s, the communication step of the closed-loop runs
BAND = 5e-6  # m, the settling band around the 10 mm target (linear scale)
RPM = 60 / (2 * math.pi)

# Nominal magnitudes of the coupling values for the variable-step master's error weights.
NOMINALS = {"motor.shaft.torque": 20.0, "controller.torqueCommand": 20.0,
            "screw.drive.speed": 10.0, "screw.drive.angle": 1.0,
            "screw.load.position": 1e-4, "load.force": 2e4}

# The split-inertia case of the sweep: a torsional coupling of 2000 N m/rad between the rotor
# (1.2e-3 kg m2) and the nut (2e-4 kg m2), damping 0.1 N m s/rad (damping ratio ~0.085).
SPLIT = {"coupling_stiffness": 2000.0, "coupling_damping": 0.1}
SWEEPS = [("torque", "jacobi", {}), ("torque", "gauss-seidel", {}), ("speed", "jacobi", {}),
          ("speed", "gauss-seidel", {}), ("split", "jacobi", SPLIT)]


def log(msg):
    print(msg, flush=True)


# ---- figures of a run ------------------------------------------------------------------------
def settling(r, target=SA.SETPOINT, band=BAND, t_from=SA.SETPOINT_TIME):
    """Time from the set-point step after which |load position - target| stays within band
    (None if it never settles), and the overshoot beyond the target."""
    t, x = r["time"], r["screw.load.position"]
    after = t >= t_from
    outside = after & (np.abs(x - target) > band)
    if not outside.any():
        ts = t_from
    else:
        k = np.nonzero(outside)[0][-1]
        ts = None if k == len(t) - 1 else float(t[k + 1])
    return (None if ts is None else ts - t_from), float(np.max(x[after]) - target)


def energy_balance(r):
    """The energy balance across motor and screw from each FMU's own integrals:
    electrical = copper + friction + screw dissipation - screw load work + the stored changes
    (motor + screw); residual = electrical - that sum, relative to the electrical energy. The
    part of it that is the coupling's: the motor's shaft work minus the screw's drive work
    (the same power at both ends in continuous time; a held torque against the actual speed,
    and a held speed against the actual torque, in the co-simulation)."""
    d = {k: float(r[k][-1] - r[k][0]) for k in r.dtype.names if ".energy." in k}
    el = d["motor.energy.electrical"]
    parts = {"copper": d["motor.energy.copperLoss"], "friction": d["motor.energy.frictionLoss"],
             "screw_dissipated": d["screw.energy.dissipated"],
             "load_work": -d["screw.energy.loadWork"],
             "stored_motor": d["motor.energy.stored"], "stored_screw": d["screw.energy.stored"]}
    res = el - sum(parts.values())
    return {"electrical": el, **parts, "residual": res, "relative": res / el,
            "coupling": d["motor.energy.mechanical"] - d["screw.energy.driveWork"],
            "motor_own": el - d["motor.energy.copperLoss"] - d["motor.energy.frictionLoss"]
            - d["motor.energy.mechanical"] - d["motor.energy.stored"],
            "screw_own": d["screw.energy.driveWork"] + d["screw.energy.loadWork"]
            - d["screw.energy.dissipated"] - d["screw.energy.stored"]}


def run_desc(desc, h=H_MAIN, stop=None, record=()):
    m = build_master(desc, signals=SA.signals(desc), record=record)
    try:
        m.initialize(0.0)
        t0 = time.perf_counter()
        r = m.run_fixed(stop or desc.stop_time, h)
        return r, time.perf_counter() - t0, m.do_steps()
    finally:
        m.close()


# ---- 1. SSP ----------------------------------------------------------------------------------
def write_ssps(fmus, out):
    paths = {}
    for cau, name in (("torque", "ServoAxis"), ("speed", "ServoAxisSpeedCoupled")):
        desc = SA.servo_axis(fmus, cau, position_source=1, screw_model=1, step_size=H_MAIN)
        p = ssp.write_ssp(desc, out / f"{name}.ssp")
        errors = ssp.validate_ssp(p)
        if errors:
            raise SystemExit(f"{p}: not valid SSP 1.0: {errors[:5]}")
        from fmpy.ssp.ssd import read_ssd

        read_ssd(p)  # fmpy's reader (validates too)
        log(f"  wrote {p} (valid against the SSP 1.0 schemas, read by fmpy.ssp.ssd.read_ssd)")
        paths[cau] = p
    return paths


def fmpy_comparison(path, stop, h):
    """fmpy's simulate_ssp and the master's Jacobi (coupling values starting at 0, as fmpy's
    connectors do) over the same SSP: the largest absolute difference of every connector."""
    desc = ssp.read_ssp(path)
    sig = SA.signals(desc, "zero")
    t0 = time.perf_counter()
    a = ssp.simulate_with_fmpy(path, stop, h, signals=sig)
    t_fmpy = time.perf_counter() - t0
    m = build_master(desc, signals=sig)
    try:
        m.initialize(0.0, initial_inputs="zero")
        r = m.run_fixed(stop, h)
    finally:
        m.close()
    n = min(len(a), len(r) - 1)  # fmpy's row k: after the step from k h; ours: row k + 1
    diffs = {k: float(np.max(np.abs(a[k][:n].astype(float) - r[k][1:n + 1].astype(float))))
             for k in a.dtype.names[1:] if k in r.dtype.names}
    return {"rows": n, "max_abs_difference": max(diffs.values()), "connectors": len(diffs),
            "fmpy_wall_s": t_fmpy}


ENGINES_STOP = 0.2  # s: the load ramp, the hold and the move's first 0.1 s


def engines_comparison(paths, stop=ENGINES_STOP, h=H_MAIN):
    """Each archive run unchanged by libcosim, fmpy's simulate_ssp and the master (Jacobi,
    propagating initialization): the largest difference of every output connector over the
    run relative to its range, libcosim and fmpy each against the master; the bound values
    read back from each engine after its initialization, against the archive's."""
    from importlib.metadata import version

    out = {"stop": stop, "step": h, "libcosimpy": version("libcosimpy"), "fmpy": version("fmpy")}
    for cau, path in paths.items():
        t0 = time.perf_counter()
        lc, lc_bound = engines.run_libcosim(path, stop, h)
        fp = engines.run_fmpy(path, stop, h)
        fp_init = engines.fmpy_initial(path, stop)
        ms, ms_init = engines.run_master(path, stop, h)
        bound = engines.bound_values(path)
        d_lc = engines.largest_differences(lc, ms, ms)
        d_fp = engines.largest_differences(fp, ms, ms, slice(1, None))
        starts = {k: float(lc[k][0]) for k in bound if k in lc.dtype.names}
        agree = {"libcosim": sum(lc_bound.get(k, starts.get(k)) == v for k, v in bound.items()),
                 "fmpy": sum(fp_init[k] == v for k, v in bound.items()),
                 "master": sum(ms_init[k] == v for k, v in bound.items())}
        k_lc, k_fp = max(d_lc, key=d_lc.get), max(d_fp, key=d_fp.get)
        out[cau] = {"archive": Path(path).name, "connectors": len(d_lc), "rows": len(ms),
                    "libcosim_vs_master": d_lc[k_lc], "libcosim_worst": k_lc,
                    "fmpy_vs_master": d_fp[k_fp], "fmpy_worst": k_fp,
                    "clock_offset": float(np.max(np.abs(lc["time"] - ms["time"]))),
                    "bound": len(bound), "starts": len(starts), "bound_read_back_equal": agree,
                    "wall_s": time.perf_counter() - t0}
        log(f"  {Path(path).name} in libcosim, fmpy and the master to {stop:g} s: {len(d_lc)} output "
            f"connectors, largest difference / range: libcosim {d_lc[k_lc]:.2g} ({k_lc}), fmpy "
            f"{d_fp[k_fp]:.2g} ({k_fp}); {len(bound)} bound values ({len(starts)} input starts) "
            f"read back equal: {agree}")
    return out


# ---- 2. the closed loop ----------------------------------------------------------------------
def closed_loop(ssp_path, fmus):
    desc = ssp.read_ssp(ssp_path)
    r, wall, steps = run_desc(desc)
    enc = SA.servo_axis(fmus, "torque", position_source=0, screw_model=1)
    r_enc, wall_enc, _ = run_desc(enc)
    ts, over = settling(r)
    t = r["time"]
    final = float(r["screw.load.position"][-1] - SA.SETPOINT)
    move = (t >= SA.SETPOINT_TIME)
    fig = {
        "step": H_MAIN, "stop": float(t[-1]), "wall_s": wall, "do_steps": steps["screw"],
        "settling_time": ts, "band": BAND, "overshoot": over, "final_error": final,
        "peak_torque": float(np.max(np.abs(r["motor.shaft.torque"]))),
        "peak_current_q": float(np.max(np.abs(r["motor.current.q"]))),
        "peak_speed_rpm": float(np.max(r["screw.drive.speed"]) * RPM),
        "max_tracking_error_move": float(np.max(np.abs(
            r["controller.positionReference"][move] - r["screw.load.position"][move]))),
        "hold_torque": float(r["motor.shaft.torque"][-1]),
        "final_te": float(r["screw.transmissionError"][-1]),
        "encoder_final_error": float(r_enc["screw.load.position"][-1] - SA.SETPOINT),
        "encoder_final_te": float(r_enc["screw.transmissionError"][-1]),
        "encoder_wall_s": wall_enc,
        "energy": energy_balance(r),
    }
    return r, r_enc, fig, SA.setpoint_at(desc, t)


def write_csv(r, r_enc, setpoint, path):
    cols = [
        ("time_s", r["time"]),
        ("setpoint_m", setpoint),
        ("reference_m", r["controller.positionReference"]),
        ("position_m", r["screw.load.position"]),
        ("velocity_m_s", r["screw.load.velocity"]),
        ("motor_speed_rad_s", r["screw.drive.speed"]),
        ("shaft_torque_Nm", r["motor.shaft.torque"]),
        ("electromagnetic_torque_Nm", r["motor.electromagneticTorque"]),
        ("current_q_A", r["motor.current.q"]),
        ("current_d_A", r["motor.current.d"]),
        ("load_force_N", r["load.force"]),
        ("transmission_error_m", r["screw.transmissionError"]),
        ("tracking_error_m", r["controller.positionReference"] - r["screw.load.position"]),
        ("encoder_position_m", r_enc["screw.load.position"]),
        ("encoder_tracking_error_m", r_enc["controller.positionReference"] - r_enc["screw.load.position"]),
    ]
    n = min(len(c) for _, c in cols)
    data = np.column_stack([c[:n].astype(float) for _, c in cols])
    np.savetxt(path, data, delimiter=",", header=",".join(n for n, _ in cols), comments="",
               fmt="%.9g")


def plot_closed_loop(r, r_enc, setpoint, path, lead):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = r["time"] * 1e3
    te = r_enc["time"] * 1e3
    fig, ax = plt.subplots(3, 2, figsize=(12, 10), sharex=True)
    a = ax[0, 0]
    a.plot(t, setpoint * 1e3, "k:", label="set point")
    a.plot(t, r["controller.positionReference"] * 1e3, "C1--", label="reference (double S)")
    a.plot(t, r["screw.load.position"] * 1e3, "C0", label="load position, linear scale")
    a.plot(te, r_enc["screw.load.position"] * 1e3, "C2", lw=0.8, label="load position, motor encoder")
    a.set_ylabel("position [mm]")
    a.legend(fontsize=8)
    a = ax[0, 1]
    a.plot(t, r["screw.drive.speed"] * RPM, "C0", label="motor speed")
    a.plot(t, r["controller.velocityReference"] * 2 * math.pi / lead * RPM, "C1--",
           label="reference (velocity x 2 pi / lead)")
    a.set_ylabel("speed [rpm]")
    a.legend(fontsize=8)
    a = ax[1, 0]
    a.plot(t, r["motor.shaft.torque"], "C0", label="shaft torque")
    a.plot(t, r["motor.electromagneticTorque"], "C3", lw=0.8, label="air-gap torque")
    a.set_ylabel("torque [N m]")
    b = a.twinx()
    b.plot(t, r["motor.current.q"], "C2", lw=0.6, alpha=0.7, label="q current")
    b.set_ylabel("q current [A]")
    # One legend for both axes, above the panel: inside, it covered the torque peaks.
    ha, la = a.get_legend_handles_labels()
    hb, lb = b.get_legend_handles_labels()
    a.legend(ha + hb, la + lb, fontsize=8, ncol=3, loc="lower left", bbox_to_anchor=(0, 1.01), frameon=False,
             borderaxespad=0)
    a = ax[1, 1]
    a.plot(t, r["load.force"] / 1e3, "C0")
    a.set_ylabel("load force [kN]")
    a = ax[2, 0]
    a.plot(t, r["screw.transmissionError"] * 1e6, "C0", label="linear scale run")
    a.plot(te, r_enc["screw.transmissionError"] * 1e6, "C2--", lw=0.8, label="encoder run")
    a.set_ylabel("transmission error [µm]")
    a.set_xlabel("time [ms]")
    a.legend(fontsize=8)
    a = ax[2, 1]
    a.plot(t, (r["controller.positionReference"] - r["screw.load.position"]) * 1e6, "C0",
           label="linear scale")
    a.plot(te, (r_enc["controller.positionReference"] - r_enc["screw.load.position"]) * 1e6,
           "C2", lw=0.8, label="motor encoder")
    a.set_ylabel("reference − load position [µm]")
    a.set_xlabel("time [ms]")
    a.set_ylim(-60, 60)
    a.legend(fontsize=8)
    for a in ax.flat:
        a.grid(alpha=0.3)
    fig.suptitle("Servo axis: 10 mm at 90 mm/s against 20 kN (InvertedRollerScrew roller level, "
                 f"Jacobi, h = {H_MAIN * 1e3:g} ms)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ---- 3. energy at two steps ------------------------------------------------------------------
def energy_study(fmus):
    out = {}
    for cau in ("torque", "speed"):
        rows = []
        for h in (2e-4, 1e-4, 5e-5):
            desc = SA.servo_axis(fmus, cau, position_source=1, screw_model=0)
            r, wall, _ = run_desc(desc, h)
            e = energy_balance(r)
            rows.append({"h": h, "relative": e["relative"], "residual": e["residual"],
                         "coupling": e["coupling"], "motor_own": e["motor_own"],
                         "screw_own": e["screw_own"], "electrical": e["electrical"]})
            log(f"  energy, {cau} coupling, lumped screw, h = {h * 1e3:g} ms: residual "
                f"{e['residual']:+.3e} J of {e['electrical']:.1f} J ({e['relative']:+.2e}); "
                f"motor's own {e['motor_own']:+.1e} J, screw's own {e['screw_own']:+.1e} J")
        out[cau] = rows
    return out


# ---- 4. variable step ------------------------------------------------------------------------
LOAD_STEP = {"load": {"points": 3, "profile.time[1]": 0.0, "profile.force[1]": 0.0,
                      "profile.time[2]": 0.02, "profile.force[2]": 0.0,
                      "profile.time[3]": 0.025, "profile.force[3]": -20000.0}}
LOAD_STEP_STOP = 0.3
LOAD_STEP_BREAKS = (0.02, 0.025)
VAR_NAMES = ("screw.load.position", "motor.shaft.torque", "screw.drive.speed")


def load_step_desc(fmus):
    """Holding position (linear scale, lumped screw) while a 20 kN load comes in over 5 ms at
    20 ms, to 0.3 s: a short transient in a long quiet phase."""
    return SA.servo_axis(fmus, "torque", position_source=1, screw_model=0, overrides=LOAD_STEP,
                         moves=None)


def hold_signals(desc):
    x0 = SA.initial_position(desc)
    return {"positionSetpoint": lambda t: x0}


def fixed_run(desc, h, stop=LOAD_STEP_STOP, signals=None):
    m = build_master(desc, signals=hold_signals(desc) if signals is None else signals)
    try:
        m.initialize(0.0)
        r = m.run_fixed(stop, h)
        return r, m.do_steps()["screw"]
    finally:
        m.close()


def variable_run(desc, rtol, h_max=4e-4, stop=LOAD_STEP_STOP, signals=None,
                 breakpoints=LOAD_STEP_BREAKS):
    m = build_master(desc, signals=hold_signals(desc) if signals is None else signals, nominals=NOMINALS)
    try:
        m.initialize(0.0)
        r = m.run_variable(stop, 1e-4, rtol=rtol, h_min=1e-6, h_max=h_max,
                           breakpoints=breakpoints)
        return r, dict(m.stats)
    finally:
        m.close()


def richardson_reference(desc, h=1e-5, stop=LOAD_STEP_STOP, signals=None):
    """2 y(h/2) - y(h) on the grid of h (the fixed-step Jacobi's error is O(h)): a reference
    with an O(h^2) error, and the size of the correction (the error of y(h/2) itself)."""
    a, _ = fixed_run(desc, h, stop, signals)
    b, _ = fixed_run(desc, h / 2, stop, signals)
    ref = {"time": a["time"]}
    corr = {}
    for k in VAR_NAMES:
        bb = b[k][::2][: len(a)]
        ref[k] = 2 * bb - a[k][: len(bb)]
        corr[k] = float(np.max(np.abs(bb - ref[k])))
    ref["time"] = a["time"][: len(bb)]
    return ref, corr


def errors_against(ref, r):
    out = {}
    for k in VAR_NAMES:
        x = np.interp(r["time"], ref["time"], ref[k])
        out[k] = float(np.max(np.abs(r[k] - x)))
    return out


def variable_study(fmus):
    desc = load_step_desc(fmus)
    t0 = time.perf_counter()
    ref, corr = richardson_reference(desc)
    log(f"  load step: Richardson reference from h = 10 and 5 us ({time.perf_counter() - t0:.1f} s); "
        f"its correction (the error of the 5 us run): " +
        ", ".join(f"{k.split('.', 1)[1]} {v:.2g}" for k, v in corr.items()))
    fixed = []
    for h in (4e-4, 2e-4, 1e-4, 5e-5):
        r, n = fixed_run(desc, h)
        fixed.append({"h": h, "do_steps": n, "errors": errors_against(ref, r)})
    var = []
    for rtol in (1e-2, 1e-3):
        r, st = variable_run(desc, rtol)
        n = st["do_steps"]["screw"]
        rf, _ = fixed_run(desc, LOAD_STEP_STOP / n)
        hs = np.array(st["h_accepted"])
        row = {"rtol": rtol, "do_steps": n, "accepted": st["accepted"], "rejected": st["rejected"],
               "h_min": float(hs.min()), "h_median": float(np.median(hs)), "h_max": float(hs.max()),
               "errors": errors_against(ref, r), "fixed_same_count_h": LOAD_STEP_STOP / n,
               "fixed_same_count_errors": errors_against(ref, rf)}
        var.append(row)
        log(f"  load step, variable step rtol {rtol:g}: {n} doSteps per FMU ({st['accepted']} "
            f"accepted, {st['rejected']} rejected, h {hs.min() * 1e6:.1f} .. {hs.max() * 1e6:.0f} us); "
            "errors " + ", ".join(f"{k.split('.', 1)[1]} {row['errors'][k]:.3g}" for k in VAR_NAMES)
            + f"; fixed h = {row['fixed_same_count_h'] * 1e6:.0f} us (the same count): "
            + ", ".join(f"{row['fixed_same_count_errors'][k]:.3g}" for k in VAR_NAMES))
    # The same on the closed-loop scenario (the move; lumped screw): busy for about half the run
    mv = SA.servo_axis(fmus, "torque", position_source=1, screw_model=0)
    sig = SA.signals(mv)
    mref, _ = richardson_reference(mv, 2e-5, mv.stop_time, sig)
    r, st = variable_run(mv, 1e-2, stop=mv.stop_time, signals=sig,
                         breakpoints=(0.05, SA.SETPOINT_TIME))
    n = st["do_steps"]["screw"]
    rf, _ = fixed_run(mv, mv.stop_time / n, mv.stop_time, sig)
    move = {"rtol": 1e-2, "do_steps": n, "rejected": st["rejected"],
            "errors": errors_against(mref, r), "fixed_same_count_h": mv.stop_time / n,
            "fixed_same_count_errors": errors_against(mref, rf)}
    log(f"  the move (0.5 s), variable step rtol 0.01: {n} doSteps per FMU; errors "
        + ", ".join(f"{k.split('.', 1)[1]} {move['errors'][k]:.3g}" for k in VAR_NAMES)
        + "; fixed with as many: " + ", ".join(f"{move['fixed_same_count_errors'][k]:.3g}"
                                                for k in VAR_NAMES))
    return {"reference_correction": corr, "fixed": fixed, "variable": var, "move": move,
            "stop": LOAD_STEP_STOP, "nominals": NOMINALS}


# ---- 5. stability ----------------------------------------------------------------------------
def stability_study(fmus):
    out = []
    for cau, scheme, kw in SWEEPS:
        t0 = time.perf_counter()
        lo, hi, runs = stability.find_limit(fmus, cau, scheme=scheme, log=log, **kw)
        p = stability.loop_parameters(fmus, cau, kw.get("coupling_stiffness", 0.0),
                                      kw.get("coupling_damping", 0.0))
        lim = stability.linear_limits(p, cau, scheme)
        lin = lim["estimate"]
        cf = stability.closed_forms(p, cau, scheme)
        out.append({"causality": cau, "scheme": scheme, **kw, "h_stable": lo, "h_unstable": hi,
                    "linear_estimate": lin, "linear_limits": lim, "closed_form": cf,
                    "screw_slope": p["screw_slope"],
                    "runs": [{"h": h, "unstable": u, **{k: v for k, v in d.items() if k != "wall"}}
                             for h, u, d in runs], "wall_s": time.perf_counter() - t0})
        log(f"  {cau} coupling, {scheme}: stable at {lo * 1e3 if lo else float('nan'):.4g} ms, "
            f"unstable at {hi * 1e3 if hi else float('nan'):.4g} ms; linear estimate "
            f"{lin * 1e3 if lin else float('nan'):.4g} ms; closed form "
            f"{cf['h'] * 1e3:.4g} ms")
    return out


def plot_stability(rows, fmus, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cosim import linear

    fig, ax = plt.subplots(1, 2, figsize=(13, 5))
    a = ax[0]
    hs = np.geomspace(1e-5, 1e-2, 120)
    for i, row in enumerate(rows):
        p = stability.loop_parameters(fmus, row["causality"], row.get("coupling_stiffness", 0.0),
                                      row.get("coupling_damping", 0.0))
        lim = row["linear_limits"]
        regime = "moving" if lim["moving"] == lim["estimate"] else "standstill"
        q = dict(p, screw_slope=0.0 if regime == "moving" else p["screw_slope"])
        subs, conns, order = stability.linear_system(q, row["causality"])
        rho = [linear.spectral_radius(subs, conns, h, row["scheme"],
                                      order if row["scheme"] != "jacobi" else None) for h in hs]
        label = f"{row['causality']}, {row['scheme']} ({regime})"
        a.loglog(hs * 1e3, rho, f"C{i}", label=label)
        if row["h_stable"] and row["h_unstable"]:
            a.axvspan(row["h_stable"] * 1e3, row["h_unstable"] * 1e3, color=f"C{i}", alpha=0.25)
    a.axhline(1, color="k", lw=0.8)
    a.set_xlabel("communication step h [ms]")
    a.set_ylabel("spectral radius of the linear co-simulation")
    a.set_ylim(0.5, 3)
    a.set_title("linear estimate (lines) and the FMU sweep's bracket (bands)")
    a.legend(fontsize=8)
    a.grid(alpha=0.3, which="both")
    a = ax[1]
    labels = [f"{r['causality']}\n{r['scheme']}" for r in rows]
    x = np.arange(len(rows))
    lo = [r["h_stable"] * 1e3 for r in rows]
    hi = [r["h_unstable"] * 1e3 for r in rows]
    a.bar(x - 0.2, lo, 0.2, label="FMUs: largest stable h")
    a.bar(x, hi, 0.2, label="FMUs: smallest unstable h")
    a.bar(x + 0.2, [r["linear_estimate"] * 1e3 for r in rows], 0.2, label="linear estimate")
    a.scatter(x + 0.2, [r["closed_form"]["h"] * 1e3 for r in rows], color="k", zorder=3,
              label="closed form")
    a.set_yscale("log")
    a.set_xticks(x)
    a.set_xticklabels(labels, fontsize=8)
    a.set_ylabel("communication step limit [ms]")
    a.legend(fontsize=8)
    a.grid(alpha=0.3, which="both", axis="y")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ---- publishing ------------------------------------------------------------------------------
def rewrite_blocks(path, blocks):
    """The generated blocks of `path` rewritten: experiments.py's function (the one format)."""
    from experiments import rewrite_blocks as rewrite

    return rewrite(path, blocks)


def _ms(x):
    return f"{x * 1e3:.3g} ms"


def _bracket(lo, hi):
    return f"{lo * 1e3:.3g}-{hi * 1e3:.3g} ms"


def _overshoot(x):
    return f"overshoot {x * 1e6:.2f} µm" if x > 0 else "no overshoot"


def readme_block(res, stab):
    cl = res["closed_loop"]
    e = cl["energy"]
    en = res["energy"]["torque"]
    v = res["variable_step"]["variable"][-1]
    lim = {(r["causality"], r["scheme"]): r for r in stab}
    tj, sj, pj = lim[("torque", "jacobi")], lim[("speed", "jacobi")], lim[("split", "jacobi")]
    return (
        f"`ServoAxis.ssp` (the torque-output motor driving the torque-driven inverted screw, the "
        f"roller-level model, the linear scale) run by the master at h = {_ms(cl['step'])} "
        f"(Jacobi): the load settles within ±{BAND * 1e6:.0f} µm of 10 mm "
        f"{cl['settling_time'] * 1e3:.0f} ms after the set-point step (the reference takes "
        f"151 ms), {_overshoot(cl['overshoot'])}, and ends {cl['final_error'] * 1e9:+.1f} nm off; "
        f"peak torque {cl['peak_torque']:.1f} N m (q current {cl['peak_current_q']:.1f} A) at "
        f"{cl['peak_speed_rpm']:.0f} rpm. With the motor encoder instead (semi-closed loop) the "
        f"load ends {cl['encoder_final_error'] * 1e6:+.2f} µm off: the screw's transmission "
        f"error ({cl['encoder_final_te'] * 1e6:+.2f} µm). Energy across the three FMUs: "
        f"residual {e['relative']:+.1e} of the {e['electrical']:.0f} J drawn (the lumped screw: "
        f"{en[1]['relative']:+.1e} at 0.1 ms, {en[2]['relative']:+.1e} at 0.05 ms: the "
        f"coupling's first-order error). fmpy's `simulate_ssp` and the master's Jacobi agree "
        f"bit for bit (largest difference {res['fmpy']['max_abs_difference']:.1g}) over "
        f"{res['fmpy']['rows']} steps. Communication-step limits (lumped screw, Jacobi): torque "
        f"coupling {_bracket(tj['h_stable'], tj['h_unstable'])} (linear estimate "
        f"{_ms(tj['linear_estimate'])}), speed coupling {_bracket(sj['h_stable'], sj['h_unstable'])} "
        f"({_ms(sj['linear_estimate'])}), split inertia at 2000 N m/rad "
        f"{_bracket(pj['h_stable'], pj['h_unstable'])} ({_ms(pj['linear_estimate'])}); with "
        f"Gauss-Seidel (screw first) the torque coupling takes "
        f"{_bracket(lim[('torque', 'gauss-seidel')]['h_stable'], lim[('torque', 'gauss-seidel')]['h_unstable'])}. The "
        f"variable-step master (step doubling, FMU-state rollback) on a 20 kN load step while "
        f"holding: {v['do_steps']} doSteps per FMU for a torque error of "
        f"{v['errors']['motor.shaft.torque']:.2g} N m, where the fixed step with as many reaches "
        f"{v['fixed_same_count_errors']['motor.shaft.torque']:.2g} N m. Command: "
        "`.venv/bin/python fmu-pack/closed_loop.py` (results/closed_loop.*); details in "
        "[fmu-pack/doc/cosimulation.md](fmu-pack/doc/cosimulation.md).\n\n"
        "![closed loop](fmu-pack/doc/closed_loop.png)"
    )


def doc_block(res, stab):
    cl = res["closed_loop"]
    rows = ["| coupling | scheme | largest stable h | smallest unstable h | linear estimate | "
            "closed form |", "|---|---|---|---|---|---|"]
    for r in stab:
        cf_h = r["closed_form"]["h"]
        cau = r["causality"] + (f" (k = {r['coupling_stiffness']:g} N m/rad, c = "
                                f"{r['coupling_damping']:g} N m s/rad)" if r["causality"] == "split" else "")
        rows.append(f"| {cau} | {r['scheme']} | {_ms(r['h_stable'])} | {_ms(r['h_unstable'])} | "
                    f"{_ms(r['linear_estimate'])} | {_ms(cf_h)} |")
    e = res["energy"]
    en_rows = ["| coupling | h | residual / electrical energy | motor shaft work - screw drive work |",
               "|---|---|---|---|"]
    for cau in ("torque", "speed"):
        for row in e[cau]:
            en_rows.append(f"| {cau} | {_ms(row['h'])} | {row['relative']:+.2e} | "
                           f"{row['coupling']:+.3e} J |")
    v = res["variable_step"]
    var_rows = ["| run | doSteps per FMU | position error | torque error | speed error |",
                "|---|---|---|---|---|"]
    for f in v["fixed"]:
        er = f["errors"]
        var_rows.append(f"| fixed h = {f['h'] * 1e6:.0f} µs | {f['do_steps']} | "
                        f"{er['screw.load.position'] * 1e6:.3f} µm | {er['motor.shaft.torque']:.3f} N m | "
                        f"{er['screw.drive.speed']:.3f} rad/s |")
    for x in v["variable"]:
        er = x["errors"]
        var_rows.append(f"| variable, rtol {x['rtol']:g} ({x['accepted']} accepted, {x['rejected']} "
                        f"rejected, h {x['h_min'] * 1e6:.1f}-{x['h_max'] * 1e6:.0f} µs) | {x['do_steps']} | "
                        f"{er['screw.load.position'] * 1e6:.3f} µm | {er['motor.shaft.torque']:.3f} N m | "
                        f"{er['screw.drive.speed']:.3f} rad/s |")
        ef = x["fixed_same_count_errors"]
        var_rows.append(f"| fixed, the same count (h = {x['fixed_same_count_h'] * 1e6:.1f} µs) | "
                        f"{x['do_steps']} | {ef['screw.load.position'] * 1e6:.3f} µm | "
                        f"{ef['motor.shaft.torque']:.3f} N m | {ef['screw.drive.speed']:.3f} rad/s |")
    mv = v.get("move")
    if mv:
        er, ef = mv["errors"], mv["fixed_same_count_errors"]
        var_rows.append(f"| the move (0.5 s), variable, rtol {mv['rtol']:g} | {mv['do_steps']} | "
                        f"{er['screw.load.position'] * 1e6:.3f} µm | {er['motor.shaft.torque']:.3f} N m | "
                        f"{er['screw.drive.speed']:.3f} rad/s |")
        var_rows.append(f"| the move, fixed, the same count (h = {mv['fixed_same_count_h'] * 1e6:.1f} µs) | "
                        f"{mv['do_steps']} | {ef['screw.load.position'] * 1e6:.3f} µm | "
                        f"{ef['motor.shaft.torque']:.3f} N m | {ef['screw.drive.speed']:.3f} rad/s |")
    cf0 = stab[0]["closed_form"]
    return (
        "Measured by `fmu-pack/closed_loop.py` (lumped screw for the sweeps and the energy and "
        "variable-step studies, the roller-level screw for the closed-loop figure). The speed "
        f"loop's crossover w_c = Kp / J = {cf0['crossover']:.0f} rad/s, its phase margin without "
        f"the co-simulation's delay {cf0['phase_margin_deg']:.0f}° with the PI, the current loop "
        "and the position loop inside it (the speed loop alone has more: PositionController.md).\n\n"
        + "\n".join(rows)
        + "\n\nEnergy balance across the three FMUs (electrical = copper + friction + screw "
        "dissipation - load work + stored changes), 0.5 s scenario, lumped screw:\n\n"
        + "\n".join(en_rows)
        + f"\n\nVariable against fixed step on the 20 kN load step while holding ({v['stop']:g} s; "
        "the largest error over the run against the Richardson-extrapolated fixed-step "
        "reference from 10 and 5 µs), and on the closed-loop move (reference from 20 and "
        "10 µs), where it does not pay:\n\n" + "\n".join(var_rows)
        + f"\n\nThe closed loop (roller-level screw, linear scale, h = {_ms(cl['step'])}): settled "
        f"within ±{BAND * 1e6:.0f} µm {cl['settling_time'] * 1e3:.0f} ms after the step, "
        f"{_overshoot(cl['overshoot'])}, final error {cl['final_error'] * 1e9:+.1f} nm, "
        f"largest tracking error during the move {cl['max_tracking_error_move'] * 1e6:.1f} µm; "
        f"with the encoder the final error {cl['encoder_final_error'] * 1e6:+.3f} µm against the "
        f"transmission error {cl['encoder_final_te'] * 1e6:+.3f} µm."
    )


def engines_block(res):
    e = res["engines"]
    rows = ["| archive | output connectors | libcosim vs master (largest difference / range) | "
            "fmpy vs master | bound values read back equal (libcosim, fmpy, master) |",
            "|---|---|---|---|---|"]
    for cau in ("torque", "speed"):
        x = e[cau]
        a = x["bound_read_back_equal"]
        rows.append(f"| `{x['archive']}` | {x['connectors']} | {x['libcosim_vs_master']:.1e} "
                    f"(`{x['libcosim_worst']}`) | {x['fmpy_vs_master']:.1e} | "
                    f"{a['libcosim']}, {a['fmpy']}, {a['master']} of {x['bound']} "
                    f"({x['starts']} of them input starts) |")
    return (
        f"Run here: libcosim through libcosimpy {e['libcosimpy']} (`CosimExecution.from_ssp_file`, "
        f"fixed step {e['step'] * 1e3:g} ms in integer nanoseconds), fmpy {e['fmpy']}'s "
        "`simulate_ssp` (the archive's values as its `parameter_set`) and the repository's "
        "master (Jacobi, propagating initialization), each on the archives as "
        f"`closed_loop.py` writes them (roller-level screw, linear scale), 0 .. {e['stop']:g} s "
        "(the load ramp, the hold and the move's first 0.1 s). Every output connector at "
        "every communication point; the clocks differ by at most "
        f"{max(e[c]['clock_offset'] for c in ('torque', 'speed')):.1g} s (libcosim's k h "
        "against the accumulated t + h).\n\n" + "\n".join(rows)
    )


def publish(out, readme):
    res = json.loads((out / "closed_loop.json").read_text())
    stab = json.loads((out / "closed_loop_stability.json").read_text())
    doc = HERE / "doc"
    for name in ("closed_loop.png", "closed_loop_stability.png"):
        if (out / name).exists():
            shutil.copy(out / name, doc / name)
    limits = {f"{r['causality']}/{r['scheme']}": {"h_stable": r["h_stable"],
                                                  "h_unstable": r["h_unstable"],
                                                  "linear_estimate": r["linear_estimate"],
                                                  **({"coupling_stiffness": r["coupling_stiffness"],
                                                      "coupling_damping": r["coupling_damping"]}
                                                     if r["causality"] == "split" else {})}
              for r in stab}
    (doc / "closed_loop_limits.json").write_text(json.dumps(limits, indent=1) + "\n")
    missing = rewrite_blocks(readme, {"closed-loop": readme_block(res, stab)})
    missing += rewrite_blocks(doc / "cosimulation.md", {"cosim-results": doc_block(res, stab),
                                                        "ssp-engines": engines_block(res)})
    missing += rewrite_blocks(doc / "import.md", {"ssp-engines": engines_block(res)})
    if missing:
        log(f"  blocks not found: {missing}")
    log(f"  published into {readme}, fmu-pack/doc/cosimulation.md, fmu-pack/doc/closed_loop_limits.json")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out_dir", nargs="?", default="results")
    ap.add_argument("--fmu-dir", default=str(ROOT / "dist"))
    ap.add_argument("--publish", metavar="README", help="rewrite the generated blocks")
    ap.add_argument("--from-results", action="store_true",
                    help="skip the simulations, publish OUT_DIR's JSON files")
    ap.add_argument("--no-stability", action="store_true", help="skip the sweeps (fast)")
    a = ap.parse_args(argv)
    out = Path(a.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if not a.from_results:
        t_all = time.perf_counter()
        fmus = SA.fmu_paths(a.fmu_dir)
        log(f"closed loop of the servo axis with the FMUs of {a.fmu_dir} -> {out}")
        log("== 1. SSP")
        paths = write_ssps(fmus, out)
        cmp_ = fmpy_comparison(paths["torque"], 0.1, H_MAIN)
        log(f"  fmpy simulate_ssp vs the master's Jacobi over ServoAxis.ssp, {cmp_['rows']} steps of "
            f"{H_MAIN * 1e3:g} ms: largest difference of {cmp_['connectors']} connectors "
            f"{cmp_['max_abs_difference']:.3g}")
        eng = engines_comparison(paths)
        log("== 2. closed loop (roller-level screw): linear scale, then the motor encoder")
        r, r_enc, cl, sp = closed_loop(paths["torque"], fmus)
        write_csv(r, r_enc, sp, out / "closed_loop.csv")
        lead = ssp.read_ssp(paths["torque"]).components["controller"].parameters["lead"]
        plot_closed_loop(r, r_enc, sp, out / "closed_loop.png", lead)
        log(f"  settled within {BAND * 1e6:g} um {cl['settling_time'] * 1e3:.1f} ms after the step, "
            f"overshoot {cl['overshoot'] * 1e6:.2f} um, final error {cl['final_error'] * 1e6:+.3f} um, "
            f"peak torque {cl['peak_torque']:.2f} N m, peak q current {cl['peak_current_q']:.1f} A "
            f"({cl['wall_s']:.1f} s wall)")
        log(f"  encoder: final error {cl['encoder_final_error'] * 1e6:+.3f} um, transmission error "
            f"{cl['encoder_final_te'] * 1e6:+.3f} um")
        log(f"  energy: residual {cl['energy']['residual']:+.3e} J of {cl['energy']['electrical']:.1f} J "
            f"({cl['energy']['relative']:+.2e})")
        log(f"  wrote {out / 'closed_loop.csv'}, {out / 'closed_loop.png'}")
        log("== 3. energy balance at three steps (lumped screw)")
        en = energy_study(fmus)
        log("== 4. variable step (step doubling, rollback) against fixed steps: a 20 kN load step")
        var = variable_study(fmus)
        res = {"fmpy": cmp_, "engines": eng, "closed_loop": cl, "energy": en, "variable_step": var}
        (out / "closed_loop.json").write_text(json.dumps(res, indent=1) + "\n")
        if not a.no_stability:
            log("== 5. communication-step stability (lumped screw)")
            stab = stability_study(fmus)
            (out / "closed_loop_stability.json").write_text(json.dumps(stab, indent=1) + "\n")
            plot_stability(stab, fmus, out / "closed_loop_stability.png")
            log(f"  wrote {out / 'closed_loop_stability.json'}, {out / 'closed_loop_stability.png'}")
        log(f"== done in {time.perf_counter() - t_all:.0f} s: {out / 'closed_loop.json'}")
    if a.publish:
        publish(out, Path(a.publish))


if __name__ == "__main__":
    main()
