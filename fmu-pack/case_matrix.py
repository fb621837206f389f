"""Case matrix of seed 002 (Table 4) for the InvertedRollerScrew FMU, side by side with the
paper's numbers (seeds 001/002, Tables 3, 5 and 6 and the thread force endpoints in the text).

Each case drives the nut at a constant speed with a constant resisting load on the screw, both
ramped in over the first nut revolution (ramp.duration = 4 pi / omega: the C1 ramp's mean factor
is 1/2, so the nut turns once during it), and runs two more revolutions (stop time
2 ramp.duration), like the paper (ramp over 0-360 deg, analysis from 360 to 1080 deg). Averages
and transmission error statistics are taken over the steady window t >= ramp.duration.

usage: python fmu-pack/case_matrix.py FMU_DIR OUT_DIR
    writes OUT_DIR/case_matrix.csv, OUT_DIR/case_matrix.md (the validation page,
    fmu-pack/doc/validation.md once published), OUT_DIR/case_matrix.json (the numbers the
    README quotes, filled in by `experiments.py --publish`) and
    OUT_DIR/InvertedRollerScrew_case_matrix.png; prints a line per case as it runs.

As a module: run_case(fmu_path, rpm, load_newton) -> dict, run_cases(fmu_path) -> list of dicts,
trends(cases) -> list of trend verdicts.
"""

import csv
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import accuracy  # noqa: E402
from fmpy_checked import simulate_fmu  # noqa: E402  (raises on a Discard)

NAME = "InvertedRollerScrew"

# seed 002 Table 4: (nut speed [rpm], screw axial load [N]); case 4 is the baseline of both series
CASES = [(300, 20000.0), (600, 20000.0), (900, 20000.0), (1200, 20000.0),
         (1200, 5000.0), (1200, 10000.0), (1200, 15000.0)]
SPEEDS = [300, 600, 900, 1200]  # at 20 kN
LOADS = [5000.0, 10000.0, 15000.0, 20000.0]  # at 1200 rpm

# seed 001 design: k_m = d_s / d_r = 22.5 / 7.5 = 3, n_n P = 3 x 1.5 mm
K_M = 3.0
LEAD = 4.5e-3
ORBIT_RATIO = (K_M + 2) / (2 * (K_M + 1))  # 0.625
SPIN_RATIO = K_M * (K_M + 2) / (2 * (K_M + 1))  # 1.875

# output_interval = BASE_INTERVAL * (1200 / rpm): 1e-5 s at 1200 rpm, 20000 communication
# points per run at every speed (10000 in the steady window)
BASE_INTERVAL = 1e-5

# ---- the paper's numbers (seed 002 Table 3, 5, 6; seed 001 text for the thread forces) ----
PAPER_KIN_SIM = {"orbit": 77.63, "spin": 232.79, "v_mm_s": 89.47}
PAPER_KIN_THEORY_PRINTED = {"orbit": 78.50, "spin": 235.50, "v_mm_s": 89.95}
PAPER_KIN_ERR_PRINTED = {"orbit": 1.1, "spin": 1.2, "v_mm_s": 0.5}  # percent
# thread contact force per roller [N]: only the endpoints of each series are given
PAPER_FRS_SPEED = {300: 3560.0, 1200: 3625.0}
PAPER_FRN_SPEED = {300: 3815.0, 1200: 3846.0}
PAPER_FRS_LOAD = {5000.0: 946.0, 20000.0: 3625.0}
PAPER_FRN_LOAD = {5000.0: 955.0, 20000.0: 3846.0}
# transmission error [um]: (min, max, peak to peak)
PAPER_TE_SPEED = {300: (-1.82, 1.23, 3.05), 600: (-2.10, 1.48, 3.58),
                  900: (-1.41, 2.41, 3.82), 1200: (-2.24, 1.66, 3.90)}
PAPER_TE_LOAD = {5000.0: (-1.48, 1.82, 3.30), 10000.0: (-1.81, 1.83, 3.64),
                 15000.0: (-1.63, 2.13, 3.76), 20000.0: (-2.24, 1.66, 3.90)}

OUTPUTS = [
    "screwContactForce", "nutContactForce", "screwBackFlankForce", "nutBackFlankForce",
    "nutFrictionForce", "gearForceLeft", "gearForceRight",
    "journalForceLeft", "journalForceRight", "rollerOrbitSpeed", "rollerSpinSpeed", "cageSpeed",
    "load.velocity", "drive.torque", "drive.speed", "transmissionError",
    "transmissionErrorMin", "transmissionErrorMax", "transmissionErrorPeakToPeak",
    "transmissionErrorDynamicPeakToPeak", "transmissionErrorMean", "transmissionErrorRollerPassOrder", "transmissionErrorSpinOrder",
    "transmissionErrorMeshOrder", "energy.efficiency", "energy.driveWork", "energy.loadWork",
    "energy.dissipated", "energy.stored", "ramp.factor",
]

# averaged signals: (key in the result dict, output name)
MEANS = [
    ("F_rs", "screwContactForce"), ("F_rn", "nutContactForce"),
    ("F_rs_back", "screwBackFlankForce"), ("F_rn_back", "nutBackFlankForce"),
    ("f_rn", "nutFrictionForce"),
    ("gear_left", "gearForceLeft"), ("gear_right", "gearForceRight"),
    ("journal_left", "journalForceLeft"), ("journal_right", "journalForceRight"),
    ("orbit", "rollerOrbitSpeed"), ("spin", "rollerSpinSpeed"), ("cage", "cageSpeed"),
    ("v", "load.velocity"), ("torque", "drive.torque"),
]


def base_back(cases):
    """The screw side's back-flank force at 1200 rpm and 20 kN [N]."""
    return find(cases, 1200, 20000.0)["F_rs_back"]


def _time_mean(t, y):
    """Trapezoidal time average of y(t) (the sampling is uniform, so it equals the sample mean
    up to the half weights of the end points)."""
    if len(t) < 2:
        return float(y[0])
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)) / (t[-1] - t[0]))


def simulate(fmu_path, rpm, load_newton, interval_scale=1.0, extra=None):
    """Raw fmpy result of one case and its ramp duration. interval_scale > 1 coarsens the
    communication step (fewer output points; the FMU's own TE statistics come from every
    accepted integrator step either way)."""
    omega = rpm * 2 * math.pi / 60
    ramp = 4 * math.pi / omega
    r = simulate_fmu(
        str(fmu_path),
        start_values={"drive.speedCommand": omega, "load.force": -float(load_newton),
                      "ramp.duration": ramp, **(extra or {})},
        stop_time=2 * ramp,
        output_interval=BASE_INTERVAL * (1200.0 / rpm) * interval_scale,
        output=OUTPUTS,
    )
    return r, ramp


def summarize(r, rpm, load_newton, ramp):
    """The case's dict of window averages, TE statistics, energy and kinematic errors."""
    omega = rpm * 2 * math.pi / 60
    t = r["time"]
    w = t >= ramp * (1 - 1e-9)
    tw = t[w]
    res = {"rpm": rpm, "load_N": float(load_newton), "omega_n": omega, "ramp_s": ramp,
           "stop_s": float(t[-1]), "points": int(len(t)), "window_points": int(w.sum())}
    for key, name in MEANS:
        res[key] = _time_mean(tw, r[name][w])
    for key in ("gear_left", "gear_right"):
        name = "gearForceLeft" if key == "gear_left" else "gearForceRight"
        res[key + "_abs"] = _time_mean(tw, np.abs(r[name][w]))
    # how much the thread forces still move across the window (end minus start of the window)
    for key, name in (("F_rs", "screwContactForce"), ("F_rn", "nutContactForce")):
        y = r[name][w]
        res[key + "_drift"] = float(y[-1] - y[0])
    te = r["transmissionError"][w] * 1e6
    res["te_min_um"] = float(te.min())
    res["te_max_um"] = float(te.max())
    res["te_p2p_um"] = float(te.max() - te.min())
    res["te_mean_um"] = _time_mean(tw, te)
    # the slow part: change across the window, and the fast part: what is left of the series
    # after a cubic fit over the window (mesh and contact vibrations)
    res["te_drift_um"] = float(te[-1] - te[0])
    x = (tw - tw[0]) / (tw[-1] - tw[0])
    res["te_osc_p2p_um"] = float(np.ptp(te - np.polyval(np.polyfit(x, te, 3), x)))
    res["te_fmu_min_um"] = float(r["transmissionErrorMin"][-1] * 1e6)
    res["te_fmu_max_um"] = float(r["transmissionErrorMax"][-1] * 1e6)
    res["te_fmu_p2p_um"] = float(r["transmissionErrorPeakToPeak"][-1] * 1e6)
    res["te_fmu_mean_um"] = float(r["transmissionErrorMean"][-1] * 1e6)
    # the FMU's dynamic TE: its least-squares line over the travel taken out (physics.md, Drift
    # and dynamic TE), the figure to compare with the paper's band and across speeds
    res["te_fmu_dynamic_p2p_um"] = float(r["transmissionErrorDynamicPeakToPeak"][-1] * 1e6)
    for key, name in (("te_pass_um", "RollerPass"), ("te_spin_um", "Spin"), ("te_mesh_um", "Mesh")):
        res[key] = float(r[f"transmissionError{name}Order"][-1] * 1e6)
    res["efficiency"] = float(r["energy.efficiency"][-1])
    drive = float(r["energy.driveWork"][-1])
    res["drive_work_J"] = drive
    res["load_work_J"] = float(r["energy.loadWork"][-1])
    res["dissipated_J"] = float(r["energy.dissipated"][-1])
    res["stored_J"] = float(r["energy.stored"][-1])
    res["energy_residual_J"] = (drive + res["load_work_J"] - res["dissipated_J"]
                                - (res["stored_J"] - float(r["energy.stored"][0])))
    res["energy_residual_rel"] = res["energy_residual_J"] / drive if drive else float("nan")
    res["orbit_theory"] = ORBIT_RATIO * omega
    res["spin_theory"] = SPIN_RATIO * omega
    res["v_theory"] = omega * LEAD / (2 * math.pi)
    for k in ("orbit", "spin", "v"):
        res[k + "_err"] = (res[k] - res[k + "_theory"]) / res[k + "_theory"]
    res["cage_err"] = (res["cage"] - res["orbit_theory"]) / res["orbit_theory"]
    return res


def run_case(fmu_path, rpm, load_newton, interval_scale=1.0, extra=None):
    """Simulates one case of the matrix and returns its summary dict (see summarize)."""
    r, ramp = simulate(fmu_path, rpm, load_newton, interval_scale, extra)
    return summarize(r, rpm, load_newton, ramp)


def settled_baseline(fmu_path, revolutions=10, last=2):
    """The baseline (1200 rpm, 20 kN) run on for `revolutions` nut revolutions after the ramp
    instead of two, with the statistics over the last `last` revolutions: shows whether the
    window of the paper's protocol is steady."""
    rpm, load = 1200, 20000.0
    omega = rpm * 2 * math.pi / 60
    ramp = 4 * math.pi / omega
    rev = 2 * math.pi / omega
    stop = ramp + revolutions * rev
    r = simulate_fmu(
        str(fmu_path),
        start_values={"drive.speedCommand": omega, "load.force": -load, "ramp.duration": ramp},
        stop_time=stop, output_interval=BASE_INTERVAL,
        output=["screwContactForce", "nutContactForce", "transmissionError"])
    t = r["time"]
    w = t >= stop - last * rev - 1e-12
    te = r["transmissionError"][w] * 1e6
    i_end = int(np.argmin(np.abs(t - 2 * ramp)))
    return {"revolutions": revolutions, "last": last, "stop_s": stop,
            "F_rs": _time_mean(t[w], r["screwContactForce"][w]),
            "F_rn": _time_mean(t[w], r["nutContactForce"][w]),
            "te_p2p_um": float(np.ptp(te)), "te_mean_um": _time_mean(t[w], te),
            "F_rs_at_paper_end": float(r["screwContactForce"][i_end]),
            "te_at_paper_end_um": float(r["transmissionError"][i_end] * 1e6)}


def run_cases(fmu_path, interval_scale=1.0, extra=None):
    """The seven cases of seed 002 Table 4, in its order, each with its wall time; `extra`
    start values on top (the accuracy-class variant)."""
    out = []
    for k, (rpm, load) in enumerate(CASES, 1):
        print(f"  case {k}/{len(CASES)}: {rpm} rpm, {load / 1e3:.0f} kN ...", end="", flush=True)
        t0 = time.perf_counter()
        c = run_case(fmu_path, rpm, load, interval_scale, extra)
        c["wall_s"] = time.perf_counter() - t0
        print(f" {c['wall_s']:.1f} s", flush=True)
        out.append(c)
    return out


def find(cases, rpm, load):
    return next(c for c in cases if c["rpm"] == rpm and c["load_N"] == load)


def speed_series(cases):
    return [find(cases, n, 20000.0) for n in SPEEDS]


def load_series(cases):
    return [find(cases, 1200, f) for f in LOADS]


# ------------------------------------------------------------------ trends (computed verdicts)

def _pct(a, b):
    return 100.0 * (a - b) / b


def _monotone(v):
    return all(b > a for a, b in zip(v, v[1:]))


def _fmt_list(v, f="{:.3f}"):
    return ", ".join(f.format(x) for x in v)


def trends(cases):
    """Each of the paper's trends with a verdict computed from the numbers: a list of dicts
    {trend, paper, ours, verdict} where verdict is 'reproduced', 'partly', 'not reproduced' or
    'apparent only (slow transient)' (the numbers show the trend, but only through the drift of
    a not yet settled contact across the window)."""
    sp, ld = speed_series(cases), load_series(cases)
    out = []

    def add(trend, paper, ours, verdict):
        out.append({"trend": trend, "paper": paper, "ours": ours, "verdict": verdict})

    # 1. thread forces linear in load
    lin = []
    for key in ("F_rs", "F_rn"):
        f = [c[key] for c in ld]
        slope = f[-1] / LOADS[-1]
        dev = [abs(fi - slope * L) / (slope * L) for fi, L in zip(f[1:3], LOADS[1:3])]
        lin.append((f[-1] / f[0], max(dev)))
    ok = all(abs(r - 4) <= 0.4 and d <= 0.1 for r, d in lin)
    add("thread forces linear in load",
        f"F_rs(20 kN)/F_rs(5 kN) = {3625 / 946:.2f}, F_rn: {3846 / 955:.2f} (4 for proportional)",
        f"F_rs ratio {lin[0][0]:.2f} (10/15 kN off the line through the origin by at most "
        f"{100 * lin[0][1]:.1f} %), F_rn ratio {lin[1][0]:.2f} (at most {100 * lin[1][1]:.1f} %)",
        "reproduced" if ok else "not reproduced")

    # 2. thread forces mildly rising with speed (paper: +1.8 % screw side, +0.8 % nut side).
    # A side counts as rising if it gains more than 0.1 % from 300 to 1200 rpm, by less than
    # 10 % ("mildly"), and by more than the side's own change across the 1200 rpm window (else
    # the rise is the not yet settled contact, not a speed effect).
    parts, sides = [], []
    for key, label in (("F_rs", "F_rs"), ("F_rn", "F_rn")):
        rise = sp[-1][key] - sp[0][key]
        pct = _pct(sp[-1][key], sp[0][key])
        drift = max(abs(c[key + "_drift"]) for c in sp)
        if pct <= 0.1:
            sides.append("flat")
            why = "no rise"
        elif pct >= 10:
            sides.append("strong")
            why = "more than mild"
        elif rise <= drift:
            sides.append("transient")
            why = (f"but the force itself still changes by up to {drift:.0f} N across a window, more than "
                   "the rise: the unsettled contact, not a speed effect")
        else:
            sides.append("rising")
            why = f"more than its largest change across a window, {drift:.1f} N"
        parts.append(f"{label} {sp[0][key]:.0f} -> {sp[-1][key]:.0f} N ({pct:+.2f} %; {why})")
    if all(x == "rising" for x in sides):
        verdict = "reproduced"
    elif "transient" in sides:
        verdict = "apparent only (slow transient)" if all(x in ("transient", "rising") for x in sides) else "not reproduced"
    else:
        verdict = "partly" if "rising" in sides else "not reproduced"
    add("thread forces mildly rising with speed (300 -> 1200 rpm)",
        f"F_rs {_pct(3625, 3560):+.1f} %, F_rn {_pct(3846, 3815):+.1f} %", "; ".join(parts), verdict)

    # 3. nut side above screw side in every case
    diffs = [c["F_rn"] - c["F_rs"] for c in cases]
    add("nut-side thread force above screw-side in every case",
        f"F_rn - F_rs = {3846 - 3625:.0f} N at 1200 rpm / 20 kN ({_pct(3846, 3625):+.1f} %), "
        f"{3815 - 3560:.0f} N at 300 rpm, {955 - 946:.0f} N at 5 kN",
        f"F_rn - F_rs between {min(diffs):.0f} and {max(diffs):.0f} N over the 7 cases "
        f"(baseline {find(cases, 1200, 20000.0)['F_rn'] - find(cases, 1200, 20000.0)['F_rs']:.0f} N, "
        f"{_pct(find(cases, 1200, 20000.0)['F_rn'], find(cases, 1200, 20000.0)['F_rs']):+.1f} %)",
        "reproduced" if min(diffs) > 0 else "not reproduced")
    loaded = [(c["F_rn"] - c["F_rn_back"]) - (c["F_rs"] - c["F_rs_back"]) for c in cases]
    share = min(d / (c["F_rn"] - c["F_rn_back"]) for d, c in zip(loaded, cases))
    add("  the same on the loaded flanks only (ours: both flanks of a side touch)",
        f"{_pct(3846, 3625):+.1f} % at the baseline",
        f"loaded flanks: F_rn - F_rs between {min(loaded):.0f} and {max(loaded):.0f} N (at least "
        f"{100 * share:+.2f} % of F_rn); the screw "
        f"side's back flank carries {base_back(cases):.0f} N at the baseline, the nut side's "
        f"flank friction {find(cases, 1200, 20000.0)['f_rn']:.0f} N (45 deg flanks: the loaded "
        f"flanks of both sides are parallel, so friction in the nut flank loads the screw "
        f"side's back flank)",
        # Equal to a fraction of a per cent is not the paper's 6 %: only the sign agrees.
        "reproduced" if share > 0.02 else ("partly" if min(loaded) > 0 else "not reproduced"))

    # 4. gear flanks unequal (left/right gear meshes)
    base = find(cases, 1200, 20000.0)
    gl, gr = base["gear_left_abs"], base["gear_right_abs"]
    big, small = max(gl, gr), min(gl, gr)
    unequal_all = all(abs(c["gear_left_abs"] - c["gear_right_abs"])
                      > 0.1 * max(c["gear_left_abs"], c["gear_right_abs"]) for c in cases)
    loaded = big > 1.0
    add("gear flank forces unequal left/right",
        "unequal, 'significant' (no numbers given)",
        f"mean abs(F) left {gl:.3g} N, right {gr:.3g} N at the baseline "
        f"({'only one gear carries load' if small < 1e-3 * max(big, 1e-30) else f'ratio {big / small:.2f}'}; "
        f"{100 * big / base['F_rn']:.2f} % of F_rn)",
        "reproduced" if unequal_all and loaded else ("partly" if unequal_all else "not reproduced"))

    # 5. gear force rising with speed
    g_sp = [c["gear_left_abs"] + c["gear_right_abs"] for c in sp]
    add("gear flank forces rising with speed",
        "increase slightly with nut speed (no numbers)",
        f"abs(left) + abs(right) at 300/600/900/1200 rpm: {_fmt_list(g_sp)} N",
        "reproduced" if _monotone(g_sp) else ("partly" if g_sp[-1] > g_sp[0] else "not reproduced"))

    # 6. gear force saturating with load: rises 5 -> 10 kN, then grows less
    g_ld = [c["gear_left_abs"] + c["gear_right_abs"] for c in ld]
    inc1, inc2 = g_ld[1] - g_ld[0], g_ld[3] - g_ld[1]
    sat = inc1 > 0 and inc2 < inc1
    add("gear flank forces saturating with load",
        "rise from 5 to 10 kN, then stabilise (no numbers)",
        f"abs(left) + abs(right) at 5/10/15/20 kN: {_fmt_list(g_ld)} N (5->10 kN {inc1:+.3f} N, "
        f"10->20 kN {inc2:+.3f} N)",
        "reproduced" if sat else "not reproduced")

    # 7. journals unequal (and meaningful: more than 1 N)
    jl, jr = base["journal_left"], base["journal_right"]
    jbig = max(jl, jr)
    j_unequal = abs(jl - jr) > 0.1 * jbig if jbig > 0 else False
    if jbig <= 1.0:
        verdict = "not reproduced"
        note = f" - both below 1 N, i.e. the journals carry practically no load ({100 * jbig / base['F_rn']:.1e} % of F_rn)"
    else:
        verdict = "reproduced" if j_unequal else "not reproduced"
        note = ""
    add("journal forces unequal left/right",
        "pronounced asymmetry (no numbers)",
        f"left {jl:.3g} N, right {jr:.3g} N at the baseline{note}", verdict)

    # 8. journal asymmetry growing with load
    asym = [abs(c["journal_left"] - c["journal_right"]) for c in ld]
    add("journal asymmetry growing with load",
        "more uneven as the load rises (no numbers)",
        f"abs(left - right) at 5/10/15/20 kN: {_fmt_list(asym, '{:.3g}')} N",
        "reproduced" if _monotone(asym) and max(jl, jr) > 1.0 else "not reproduced")

    # 9. / 10. TE p2p rising with speed / load (monotone over the four levels). The paper's band
    # comes from vibration; if our p2p is mostly the drift across the window (|drift| > p2p / 2
    # in most of the series), the rise is only the unsettled transient.
    for label, series, paper, levels in (
            ("speed", sp, PAPER_TE_SPEED, [f"{n} rpm" for n in SPEEDS]),
            ("load", ld, PAPER_TE_LOAD, [f"{L / 1e3:.0f} kN" for L in LOADS])):
        p = [c["te_p2p_um"] for c in series]
        d = [c["te_drift_um"] for c in series]
        o = [c["te_osc_p2p_um"] for c in series]
        pp = [paper[k][2] for k in (SPEEDS if label == "speed" else LOADS)]
        drift_dominated = sum(abs(di) > 0.5 * pi for di, pi in zip(d, p)) > len(p) / 2
        rising = _monotone(p)
        if rising and not drift_dominated:
            verdict = "reproduced"
        elif rising:
            verdict = "apparent only (slow transient)"
        else:
            verdict = "partly" if p[-1] > p[0] else "not reproduced"
        add(f"TE peak to peak rising with {label}",
            f"{_fmt_list(pp, '{:.2f}')} um at {'/'.join(levels)} ({pp[-1] / pp[0]:.2f}x)",
            f"p2p {_fmt_list(p)} um ({p[-1] / p[0]:.2f}x); of it the drift across the window "
            f"{_fmt_list(d)} um; left after a cubic fit (vibration) {_fmt_list(o, '{:.4f}')} um, "
            f"{'rising' if _monotone(o) else 'not monotone'}, at most {max(o) / min(pp):.1e} of the paper's band",
            verdict)

    # 11. kinematics: the paper's averages lie about 1 % below theory (slip, deformation)
    errs = [100 * base[k + "_err"] for k in ("orbit", "spin", "v")]
    below = all(e < -0.1 for e in errs)
    add("simulated kinematics slightly below theory (within 2 %)",
        f"orbit {_pct(77.63, ORBIT_RATIO * 40 * math.pi):+.2f} %, spin {_pct(232.79, SPIN_RATIO * 40 * math.pi):+.2f} %, "
        f"velocity {_pct(89.47, 90.0):+.2f} % at the baseline",
        f"orbit {errs[0]:+.4f} %, spin {errs[1]:+.4f} %, velocity {errs[2]:+.4f} %",
        "reproduced" if below else ("partly" if all(abs(e) < 2 for e in errs) else "not reproduced"))
    return out


# ------------------------------------------------------------------------------- outputs

CSV_FIELDS = [
    "rpm", "load_N", "omega_n", "ramp_s", "stop_s", "points", "window_points",
    "orbit", "orbit_theory", "orbit_err", "spin", "spin_theory", "spin_err",
    "v", "v_theory", "v_err", "cage", "cage_err",
    "F_rs", "F_rn", "F_rs_drift", "F_rn_drift",
    "gear_left", "gear_right", "gear_left_abs", "gear_right_abs",
    "journal_left", "journal_right", "torque",
    "te_min_um", "te_max_um", "te_p2p_um", "te_mean_um", "te_drift_um", "te_osc_p2p_um",
    "te_fmu_min_um", "te_fmu_max_um", "te_fmu_p2p_um", "te_fmu_mean_um", "te_fmu_dynamic_p2p_um",
    "efficiency", "drive_work_J", "load_work_J", "dissipated_J", "stored_J",
    "energy_residual_J", "energy_residual_rel", "wall_s",
]


def write_csv(cases, path):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS, extrasaction="ignore")
        w.writeheader()
        for c in cases:
            w.writerow({k: c.get(k, "") for k in CSV_FIELDS})


def _row(cells):
    return "| " + " | ".join(str(x) for x in cells) + " |"


def _table(header, rows):
    lines = [_row(header), _row(["---"] * len(header))]
    lines += [_row(r) for r in rows]
    return "\n".join(lines)


def _case_label(c):
    return f"{c['rpm']:.0f} rpm / {c['load_N'] / 1e3:.0f} kN"


def _span(cases, by):
    """'a to b µm' of the FMU's peak to peak across the speed series (20 kN) or the load series
    (1200 rpm)."""
    sel = ([c for c in cases if c["load_N"] == 20000.0] if by == "rpm" else
           [c for c in cases if c["rpm"] == 1200])
    sel.sort(key=lambda c: c["rpm"] if by == "rpm" else c["load_N"])
    return f"{sel[0]['te_fmu_p2p_um']:.3f} to {sel[-1]['te_fmu_p2p_um']:.3f} µm"


def _at(cases, rpm, load):
    return find(cases, rpm, load)["te_fmu_p2p_um"]


def accuracy_markdown(perfect, acc):
    """The transmission error of the matrix with perfect geometry and with the accuracy case
    (accuracy.py) beside the paper's Tables 5 and 6 (the FMU's statistics from every accepted
    step)."""
    rows = []
    for a, b in zip(perfect, acc):
        key = (a["rpm"], a["load_N"])
        paper = PAPER_TE_SPEED.get(a["rpm"]) if a["load_N"] == 20000.0 else None
        if a["rpm"] == 1200:
            paper = PAPER_TE_LOAD.get(a["load_N"], paper)
        orders = lambda c: f"{c['te_pass_um']:.1e} / {c['te_spin_um']:.1e} / {c['te_mesh_um']:.1e}"  # noqa: E731
        rows.append([f"{key[0]} rpm, {key[1] / 1e3:.0f} kN", f"{a['te_fmu_p2p_um']:.4f}", orders(a),
                     f"{b['te_fmu_p2p_um']:.4f}", orders(b), f"{b['te_fmu_mean_um']:.3f}",
                     f"{paper[2]:.2f}" if paper else "-"])
    text = ["## The transmission error with manufacturing errors (the accuracy case)", "",
            f"The seven cases again with the accuracy case: {accuracy.TEXT} (the FMU's statistics over every "
            "accepted integrator step after the ramp, communication step 4 times the one above; the default "
            "model, one representative roller per phase group, so the once-per-revolution lead error, the run-out "
            "and the rollers' spread mostly average out of the dynamics: every roller is simulated in the "
            "transmission-error budget, te_budget.md). The cumulative lead deviation of the nut thread the "
            "rollers move along drifts the transmission error by 4e-5 of the travel over the window, the member "
            "compliance (on in both columns) tilts it by F / (E A) per metre, the gears add the mesh order. "
            "Trends against speed and load: the paper's peak to peak grows mildly with both (3.05 to 3.90 µm from 300 to "
            "1200 rpm, x1.28; 3.30 to 3.90 µm from 5 to 20 kN, x1.18); ours with the accuracy case "
            f"{_span(acc, 'rpm')} from 300 to 1200 rpm and {_span(acc, 'load')} from 5 to 20 kN, with perfect geometry "
            f"{_span(perfect, 'rpm')} and {_span(perfect, 'load')}. Neither reproduces the paper: at 1200 rpm and "
            f"20 kN ours is {_at(acc, 1200, 20000.0) / 3.90:.2f} of the paper's 3.90 µm with the accuracy case. Ours is "
            "mostly the member compliance's tilt over the travel the window spans (F / (E A) times two nut "
            "revolutions, 9 mm, at every speed) and the nut's cumulative lead deviation, so it grows with the load "
            "in proportion and hardly with the speed; the amplitudes at the orders stay below 0.1 µm. The paper's band, which "
            "barely grows with a fourfold load, is probably numerical (physics.md, Transmission error spectrum).", "",
            _table(["case", "TE peak to peak, perfect [µm]", "orders: roller pass / spin / mesh, perfect [µm]",
                    "accuracy case [µm]", "orders, accuracy case [µm]", "mean, accuracy case [µm]",
                    "paper, Tables 5/6 [µm]"], rows), ""]
    return "\n".join(text) + "\n"


def markdown(cases, total_wall=None, settled=None):
    base = find(cases, 1200, 20000.0)
    sp, ld = speed_series(cases), load_series(cases)
    md = [f"# {NAME}: case matrix of seed 002 (Table 4) against the paper", ""]
    md.append(
        "Each case: nut speed ramped in with the load over the first nut revolution "
        "(ramp.duration = 4 pi / omega_n), then held for two revolutions (stop time = 2 ramp.duration); "
        "averages and transmission error (TE) statistics over the steady window t >= ramp.duration "
        "(360 to 1080 deg of nut rotation, as in the paper). Communication step "
        f"{BASE_INTERVAL:g} s x (1200 / rpm): {base['points']} points per run, "
        f"{base['window_points']} in the window. Load sign: load.force = -load (resisting). "
        "Theory from seed 001 with k_m = 3: omega_p = 0.625 omega_n, omega_r = 1.875 omega_n, "
        "v = omega_n n_n P / (2 pi), n_n P = 4.5 mm.")
    if total_wall is not None:
        md.append("")
        md.append(f"Wall time of the seven simulations: {total_wall:.1f} s "
                  f"({', '.join('%.2f' % c['wall_s'] for c in cases)} s).")
    md.append("")

    # (a) kinematics
    md.append("## (a) Kinematics at 1200 rpm / 20 kN (seed 002 Table 3)")
    md.append("")
    rows = []
    for key, label, scale, unit in (("orbit", "roller orbit omega_p", 1, "rad/s"),
                                    ("spin", "roller spin omega_r", 1, "rad/s"),
                                    ("v", "screw velocity v_sz", 1e3, "mm/s")):
        pk = "v_mm_s" if key == "v" else key
        theory = base[key + "_theory"] * scale
        rows.append([
            f"{label} [{unit}]", f"{base[key] * scale:.3f}", f"{theory:.2f}",
            f"{100 * base[key + '_err']:+.3f} %", f"{PAPER_KIN_SIM[pk]:.2f}",
            f"{100 * (PAPER_KIN_SIM[pk] - theory) / theory:+.2f} %",
            f"{PAPER_KIN_THEORY_PRINTED[pk]:.2f} / {PAPER_KIN_ERR_PRINTED[pk]:.1f} %"])
    md.append(_table(["quantity", "ours (mean)", "theory", "ours vs theory", "paper sim",
                      "paper vs theory", "paper's printed theory / error"], rows))
    md.append("")
    md.append(
        f"Cage speed (the rigid model's orbit speed): {base['cage']:.3f} rad/s "
        f"({100 * base['cage_err']:+.3f} % from theory). Worst kinematic error over all seven "
        f"cases: orbit {100 * max(abs(c['orbit_err']) for c in cases):.3f} %, spin "
        f"{100 * max(abs(c['spin_err']) for c in cases):.3f} %, velocity "
        f"{100 * max(abs(c['v_err']) for c in cases):.3f} % (paper: about 1 %, 'below 2 %'). "
        "The paper prints theoretical values 78.50 / 235.50 rad/s / 89.95 mm/s; the formulas give "
        f"{base['orbit_theory']:.2f} / {base['spin_theory']:.2f} rad/s / {base['v_theory'] * 1e3:.2f} mm/s.")
    md.append("")

    # (b) thread contact forces
    md.append("## (b) Thread contact force per roller (mean over the window)")
    md.append("")
    md.append("Versus nut speed at 20 kN (the paper gives only the 300 and 1200 rpm values):")
    md.append("")
    def force_row(label, c, prs, prn):
        return [label, f"{c['F_rs']:.1f}", f"{c['F_rn']:.1f}",
                f"{prs:.0f}" if prs else "-", f"{prn:.0f}" if prn else "-",
                f"{c['F_rs'] / prs:.3f}" if prs else "-", f"{c['F_rn'] / prn:.3f}" if prn else "-",
                f"{c['F_rs_drift']:+.1f} / {c['F_rn_drift']:+.1f}"]

    rows = [force_row(f"{c['rpm']}", c, PAPER_FRS_SPEED.get(c["rpm"]), PAPER_FRN_SPEED.get(c["rpm"]))
            for c in sp]
    hdr = ["nut speed [rpm]", "ours F_rs [N]", "ours F_rn [N]", "paper F_rs [N]", "paper F_rn [N]",
           "F_rs ours/paper", "F_rn ours/paper", "ours: change across the window F_rs / F_rn [N]"]
    md.append(_table(hdr, rows))
    md.append("")
    md.append("Versus screw load at 1200 rpm (the paper gives only the 5 and 20 kN values):")
    md.append("")
    rows = [force_row(f"{c['load_N']:.0f}", c, PAPER_FRS_LOAD.get(c["load_N"]), PAPER_FRN_LOAD.get(c["load_N"]))
            for c in ld]
    hdr[0] = "screw load [N]"
    md.append(_table(hdr, rows))
    md.append("")
    equal = base["load_N"] / (9 * math.cos(math.radians(45)))
    md.append(f"For reference, 20 kN shared equally by 9 rollers on 45 deg flanks is "
              f"{equal:.0f} N of normal force per roller and side (without the lead angle and friction).")
    md.append("")

    # (c) gear and journal forces
    md.append("## (c) Gear mesh and journal forces per roller (mean over the window)")
    md.append("")
    md.append("The paper gives no numbers, only trends: flanks unequal and rising slightly with speed, "
              "rising from 5 to 10 kN then saturating with load; journals unequal, left rising and right "
              "falling with speed, asymmetry growing with load. Gear forces are signed (positive: the "
              "flank that drives the roller forward); abs(F) is the mean of the absolute value.")
    md.append("")
    rows = [[_case_label(c), f"{c['gear_left']:.3f}", f"{c['gear_right']:.3f}",
             f"{c['gear_left_abs']:.3f}", f"{c['gear_right_abs']:.3f}",
             f"{c['journal_left']:.3g}", f"{c['journal_right']:.3g}"] for c in cases]
    md.append(_table(["case", "gear left [N]", "gear right [N]", "abs(gear left) [N]", "abs(gear right) [N]",
                      "journal left [N]", "journal right [N]"], rows))
    md.append("")

    # (d) transmission error
    md.append("## (d) Transmission error (seed 002 Tables 5 and 6)")
    md.append("")
    md.append("Ours: from the transmissionError series over the window (min, max, peak to peak, time "
              "mean); 'about mean' subtracts our mean (the static elastic offset under load), which is "
              "how the paper's band around zero compares; 'drift' is the change of the TE across the "
              "window and 'p2p after cubic fit' the peak to peak of what is left after a cubic fit "
              "over the window (the vibration part); 'FMU' is the FMU's own "
              "transmissionErrorMin/Max/PeakToPeak/Mean at the end; 'FMU dynamic p2p' its "
              "transmissionErrorDynamicPeakToPeak, the TE less its least-squares line over the travel "
              "(the load-induced change of lead taken out): the figure to compare with the paper's band "
              "and across speeds, the raw peak to peak growing with the window. All in um.")
    md.append("")
    hdr = ["case", "ours min", "ours max", "ours p2p", "ours mean", "ours min / max about mean",
           "ours drift (end - start)", "ours p2p after cubic fit",
           "FMU min / max / p2p / mean", "FMU dynamic p2p", "paper min", "paper max", "paper p2p", "p2p ours/paper"]
    for title, series, paper, keyf in (("Versus nut speed at 20 kN (Table 5):", sp, PAPER_TE_SPEED, "rpm"),
                                       ("Versus screw load at 1200 rpm (Table 6):", ld, PAPER_TE_LOAD, "load_N")):
        md.append(title)
        md.append("")
        rows = []
        for c in series:
            p = paper[c[keyf]]
            rows.append([_case_label(c), f"{c['te_min_um']:.3f}", f"{c['te_max_um']:.3f}",
                         f"{c['te_p2p_um']:.3f}", f"{c['te_mean_um']:.3f}",
                         f"{c['te_min_um'] - c['te_mean_um']:+.3f} / {c['te_max_um'] - c['te_mean_um']:+.3f}",
                         f"{c['te_drift_um']:+.3f}", f"{c['te_osc_p2p_um']:.4f}",
                         f"{c['te_fmu_min_um']:.3f} / {c['te_fmu_max_um']:.3f} / {c['te_fmu_p2p_um']:.3f} / "
                         f"{c['te_fmu_mean_um']:.3f}", f"{c['te_fmu_dynamic_p2p_um']:.4f}",
                         f"{p[0]:.2f}", f"{p[1]:.2f}", f"{p[2]:.2f}", f"{c['te_p2p_um'] / p[2]:.3f}"])
        md.append(_table(hdr, rows))
        md.append("")

    # (e) energy
    md.append("## (e) Efficiency and energy balance")
    md.append("")
    md.append("Residual = driveWork + loadWork - dissipated - (stored - stored(0)) at the end of the run; "
              "efficiency is the FMU's energy.efficiency (load work out over drive work in after the ramp). "
              "The paper reports no efficiency.")
    md.append("")
    rows = [[_case_label(c), f"{c['efficiency']:.4f}", f"{c['drive_work_J']:.3f}",
             f"{-c['load_work_J']:.3f}", f"{c['dissipated_J']:.3f}", f"{c['stored_J']:.4f}",
             f"{c['energy_residual_J']:.3e}", f"{c['energy_residual_rel']:.2e}",
             f"{c['torque']:.3f}"] for c in cases]
    md.append(_table(["case", "efficiency", "drive work [J]", "work against load [J]", "dissipated [J]",
                      "stored [J]", "residual [J]", "residual / drive work", "mean drive torque [N m]"],
                     rows))
    md.append("")

    # settling check
    if settled is not None:
        st = settled
        md.append("## (f) Is the paper's window steady? The baseline run on longer")
        md.append("")
        md.append(
            f"The baseline (1200 rpm, 20 kN) simulated for {st['revolutions']} nut revolutions after the ramp "
            f"instead of 2, statistics over the last {st['last']}:")
        md.append("")
        md.append(_table(
            ["quantity", "paper's window (rev. 2-3)", "end of the paper's window", f"last {st['last']} of {st['revolutions'] + 2} rev.", "paper"],
            [["F_rs [N]", f"{base['F_rs']:.1f}", f"{st['F_rs_at_paper_end']:.1f}", f"{st['F_rs']:.1f}", "3625"],
             ["F_rn [N]", f"{base['F_rn']:.1f}", "", f"{st['F_rn']:.1f}", "3846"],
             ["TE mean [um]", f"{base['te_mean_um']:.3f}", f"{st['te_at_paper_end_um']:.3f}", f"{st['te_mean_um']:.3f}", "about 0"],
             ["TE peak to peak [um]", f"{base['te_p2p_um']:.4f}", "", f"{st['te_p2p_um']:.4f}", "3.90"]]))
        md.append("")
        drift_share = abs(st["F_rs"] - base["F_rs"]) / st["F_rs"]
        md.append(
            f"The screw-side force of the paper's window is {100 * drift_share:.1f} % below its settled value, "
            f"and the settled TE peak to peak is {st['te_p2p_um']:.4f} um against {base['te_p2p_um']:.3f} um in "
            f"the window ({st['te_p2p_um'] / base['te_p2p_um']:.1%}): "
            + ("the window's TE band and the screw-side force are a slow settling transient, not "
               "steady vibration." if st["te_p2p_um"] < 0.5 * base["te_p2p_um"] else
               "the window is close to steady."))
        md.append("")

    # trends
    tr = trends(cases)
    md.append("## Which of the paper's trends the model reproduces")
    md.append("")
    md.append(_table(["trend", "paper", "ours", "verdict"],
                     [[t["trend"], t["paper"], t["ours"], t["verdict"]] for t in tr]))
    md.append("")
    yes = [t["trend"] for t in tr if t["verdict"] == "reproduced"]
    partly = [t["trend"] for t in tr if t["verdict"] == "partly"]
    apparent = [t["trend"] for t in tr if t["verdict"].startswith("apparent")]
    no = [t["trend"] for t in tr if t["verdict"] == "not reproduced"]
    md.append(f"Reproduced ({len(yes)}): " + ("; ".join(yes) if yes else "none") + ".")
    md.append("")
    if partly:
        md.append(f"Partly reproduced ({len(partly)}): " + "; ".join(partly) + ".")
        md.append("")
    if apparent:
        md.append(f"Apparent only, i.e. our numbers show the trend but only through a slow drift across "
                  f"the paper's window (the model still settling), not through steady vibration ({len(apparent)}): "
                  + "; ".join(apparent) + ".")
        md.append("")
    md.append(f"Not reproduced ({len(no)}): " + ("; ".join(no) if no else "none") + ".")
    md.append("")
    md.append(
        f"Magnitudes: at the baseline our thread forces are {base['F_rs']:.0f} N (screw side) and "
        f"{base['F_rn']:.0f} N (nut side) against the paper's 3625 and 3846 N "
        f"({_pct(base['F_rs'], 3625):+.1f} % and {_pct(base['F_rn'], 3846):+.1f} %); our TE peak to peak "
        f"is {base['te_p2p_um']:.3f} um against the paper's 3.90 um, around a static offset of "
        f"{base['te_mean_um']:.2f} um (the elastic axial deflection under load, which the paper's "
        "band around zero does not show).")
    md.append("")
    return "\n".join(md)


def plot(cases, path, settled=None):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sp, ld = speed_series(cases), load_series(cases)
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    # TE p2p vs speed
    a = ax[0, 0]
    a.plot(SPEEDS, [c["te_p2p_um"] for c in sp], "o-", label="ours (whole window)")
    a.plot(SPEEDS, [c["te_osc_p2p_um"] for c in sp], "o:", color="C0", mfc="none",
           label="ours after a cubic fit (vibration)")
    a.plot(SPEEDS, [PAPER_TE_SPEED[n][2] for n in SPEEDS], "s--", label="paper (Table 5)")
    a.set_xlabel("nut speed [rpm] (20 kN)")
    a.set_ylabel("TE peak to peak [µm]")
    a.set_title("transmission error vs speed")
    # TE p2p vs load
    a = ax[0, 1]
    kn = [L / 1e3 for L in LOADS]
    a.plot(kn, [c["te_p2p_um"] for c in ld], "o-", label="ours (whole window)")
    a.plot(kn, [c["te_osc_p2p_um"] for c in ld], "o:", color="C0", mfc="none",
           label="ours after a cubic fit (vibration)")
    a.plot(kn, [PAPER_TE_LOAD[L][2] for L in LOADS], "s--", label="paper (Table 6)")
    a.set_xlabel("screw load [kN] (1200 rpm)")
    a.set_ylabel("TE peak to peak [µm]")
    a.set_title("transmission error vs load")
    # thread forces vs speed
    a = ax[1, 0]
    a.plot(SPEEDS, [c["F_rs"] for c in sp], "o-", color="C0", label="ours F_rs (screw side)")
    a.plot(SPEEDS, [c["F_rn"] for c in sp], "o-", color="C1", label="ours F_rn (nut side)")
    a.plot(list(PAPER_FRS_SPEED), list(PAPER_FRS_SPEED.values()), "s--", color="C0", mfc="none",
           label="paper F_rs")
    a.plot(list(PAPER_FRN_SPEED), list(PAPER_FRN_SPEED.values()), "s--", color="C1", mfc="none",
           label="paper F_rn")
    if settled is not None:
        n = settled["revolutions"] + 2
        a.plot([1200], [settled["F_rs"]], "*", color="C0", ms=11, label=f"ours F_rs settled ({n} rev.)")
        a.plot([1200], [settled["F_rn"]], "*", color="C1", ms=11, label=f"ours F_rn settled ({n} rev.)")
    a.set_xlabel("nut speed [rpm] (20 kN)")
    a.set_ylabel("thread contact force per roller [N]")
    a.set_title("thread forces vs speed")
    # thread forces vs load
    a = ax[1, 1]
    a.plot(kn, [c["F_rs"] for c in ld], "o-", color="C0", label="ours F_rs (screw side)")
    a.plot(kn, [c["F_rn"] for c in ld], "o-", color="C1", label="ours F_rn (nut side)")
    a.plot([L / 1e3 for L in PAPER_FRS_LOAD], list(PAPER_FRS_LOAD.values()), "s--", color="C0",
           mfc="none", label="paper F_rs")
    a.plot([L / 1e3 for L in PAPER_FRN_LOAD], list(PAPER_FRN_LOAD.values()), "s--", color="C1",
           mfc="none", label="paper F_rn")
    a.set_xlabel("screw load [kN] (1200 rpm)")
    a.set_ylabel("thread contact force per roller [N]")
    a.set_title("thread forces vs load")
    for a in ax.ravel():
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8, loc="center right" if a is ax[1, 0] else "best")
    ax[0, 0].set_ylim(bottom=0)
    ax[0, 1].set_ylim(bottom=0)
    fig.suptitle(f"{NAME}: seed 002 case matrix, ours vs paper")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# Seed 003 Table 2 (two-stage, primary screw at 800 deg/s): theory and the paper's simulation.
SEED003 = [
    ("v_N1 [mm/s]", 44.44, 44.35),
    ("v_N2 [mm/s]", 88.88, 87.56),
    ("omega_c1 [deg/s]", 300.00, 293.40),
    ("omega_R1 [deg/s]", 1500.00, 1472.95),
    ("omega_c2 [deg/s]", 300.00, 296.92),
    ("omega_R2 [deg/s]", 1500.00, 1480.50),
]


def other_mechanisms(fmu_dir, data=None):
    """Markdown: the two-stage default against seed 003 Table 2 and the standard default
    against its kinematic formulas, means over the window after the ramp. The numbers go
    into `data` (a dict) if given."""
    data = {} if data is None else data
    deg = math.pi / 180
    r = simulate_fmu(str(fmu_dir / "TwoStageRollerScrew.fmu"), output_interval=1e-3)
    w = r["time"] >= 0.9 - 1e-9
    t = r["time"][w]

    def speed(name):
        x = r[name][w]
        return (x[-1] - x[0]) / (t[-1] - t[0])

    ours = [speed("intermediate.position") * 1e3, speed("load.position") * 1e3,
            _time_mean(t, r["stage1.rollerOrbitSpeed"][w]) / deg, _time_mean(t, r["stage1.rollerSpinSpeed"][w]) / deg,
            _time_mean(t, r["stage2.rollerOrbitSpeed"][w]) / deg, _time_mean(t, r["stage2.rollerSpinSpeed"][w]) / deg]
    md = ["## (g) Two-stage PRSM against seed 003 Table 2", "",
          "TwoStageRollerScrew default experiment (800 deg/s, 100 kN resisting, ramp 0.9 s), means over "
          "0.9 to 2.7 s; roller spin relative to the carrier. The paper's 'L_N in 1 s' rows are left out: "
          "they depend on its unstated start.", ""]
    rows = []
    for (name, theory, paper), x in zip(SEED003, ours):
        rows.append([name, f"{theory:.2f}", f"{x:.3f}", f"{_pct(x, theory):+.3f} %", f"{paper:.2f}",
                     f"{_pct(paper, theory):+.2f} %"])
    md.append(_table(["quantity", "theory", "ours", "ours vs theory", "paper sim", "paper vs theory"], rows))
    data["two_stage"] = [{"quantity": name, "theory": theory, "ours": x, "paper": paper}
                         for (name, theory, paper), x in zip(SEED003, ours)]
    data["two_stage_efficiency"] = float(r["energy.efficiency"][-1])
    md += ["", f"Efficiency over the window: {r['energy.efficiency'][-1]:.4f}; stage thread forces at the end "
           f"{r['stage1.threadAxialForce'][-1] / 1e3:.2f} / {r['stage2.threadAxialForce'][-1] / 1e3:.2f} kN.", ""]
    r = simulate_fmu(str(fmu_dir / "RollerScrew.fmu"), output_interval=1e-4)
    w = r["time"] >= 0.1 - 1e-9
    t = r["time"][w]
    ws = _time_mean(t, r["drive.speed"][w])
    ds, dr = 27.0, 9.0
    oc = ws * ds / (2 * (ds + dr))
    x = r["load.position"][w]
    data["standard"] = {
        "orbit_err": _pct(_time_mean(t, r["rollerOrbitSpeed"][w]), oc),
        "spin_err": _pct(_time_mean(t, r["rollerSpinSpeed"][w]), (ds + 2 * dr) / dr * oc),
        "v_err": _pct((x[-1] - x[0]) / (t[-1] - t[0]), ws * 5 * 2.5e-3 / (2 * math.pi)),
    }
    rows = [["carrier omega_c [rad/s]", f"{oc:.4f}", f"{_time_mean(t, r['rollerOrbitSpeed'][w]):.4f}"],
            ["roller spin omega_R [rad/s]", f"{(ds + 2 * dr) / dr * oc:.4f}", f"{_time_mean(t, r['rollerSpinSpeed'][w]):.4f}"],
            ["nut speed v [mm/s]", f"{ws * 5 * 2.5 / (2 * math.pi):.4f}", f"{(x[-1] - x[0]) / (t[-1] - t[0]) * 1e3:.4f}"]]
    md += ["## (h) Standard PRSM against its kinematics", "",
           "RollerScrew default experiment (1200 rpm, 20 kN resisting; seed 000's design made consistent, "
           "27/9/45 mm), means over 0.1 to 0.2 s; formulas of seed 003 for a single stage. Seed 000 reports no "
           "simulated kinematics to compare with.", "",
           _table(["quantity", "theory", "ours"], rows), "",
           f"Thread forces per roller, screw / nut side: {r['screwContactForce'][-1]:.0f} / "
           f"{r['nutContactForce'][-1]:.0f} N; efficiency {r['energy.efficiency'][-1]:.4f}.", ""]
    return "\n".join(md + catalogue_section())


def catalogue_section():
    """The comparison with catalogues: the text, and the markers of the block that
    fmu-pack/catalogue.py --publish fills with the FMUs' figures."""
    return ["## (i) Ratings, stiffness and life against roller screw catalogues", "",
            "The figures a catalogue lists for a size, from the two single-stage FMUs:", "",
            "<!-- generated:begin catalogue -->", "(written by `python fmu-pack/catalogue.py --publish RESULTS`)",
            "<!-- generated:end catalogue -->", "",
            "**What we can cite from catalogues: the definitions.** Creative Motion Control's roller screw "
            "selection page (references.md) defines the dynamic load rating as the constant axial load for an "
            "L10 life of 10^6 revolutions at 90 % reliability, as `rating.dynamicLoad` is defined, and the static "
            "load rating by a permanent deformation of 0.0001 of the rolling element's curvature diameter at the "
            "most heavily loaded contact, the ISO 76 convention `rating.basicStaticLoad` follows (4200 MPa, "
            "physics.md, Load ratings); it warns that a loaded stroke under 1.5 nut lengths shortens the life, as "
            "the FMU's `rating.life` description does. HIWIN and THK permit 0.8 of the critical speed, as "
            "`speed.permissibleSpeed` (physics.md, Operating envelope).", "",
            "**What is missing: a catalogue's numbers for a comparable size.** SKF's *Roller screws* catalogue "
            "(PUB MT/P1 14489 EN, 2014) tabulates C_a, C0a and the nut's stiffness per size, but the copies "
            "reachable to us when this page was written (searched 2026-12-25) showed only its cover and contents; "
            "the Rollvis and Exlar pages we found describe their screws without size tables. We therefore quote no "
            "catalogue figure: the number-by-number comparison of C_a, C0a, stiffness and life with a cited size "
            "of similar diameter, lead and roller count (the table's first rows give what to look up) is still "
            "open. The FMUs' C0a lies above their C_a in both designs (the table's ratio row), the relation "
            "roller screw catalogues are said to show, which we could not check against a table.", ""]


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    fmu_dir, out = Path(sys.argv[1]), Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    print(f"{NAME}: seed 002's case matrix, {len(CASES)} cases", flush=True)
    t0 = time.perf_counter()
    cases = run_cases(fmu_dir / f"{NAME}.fmu")
    wall = time.perf_counter() - t0
    print("  baseline run on for 10 revolutions (is the window steady?) ...", flush=True)
    settled = settled_baseline(fmu_dir / f"{NAME}.fmu")
    print(f"  again with the accuracy case ({accuracy.TEXT}) ...", flush=True)
    accurate = run_cases(fmu_dir / f"{NAME}.fmu", 4.0, accuracy.case(9))
    write_csv(cases, out / "case_matrix.csv")
    print("  TwoStageRollerScrew and RollerScrew against their kinematics ...", flush=True)
    data = {"cases": cases, "settled": settled, "trends": trends(cases), "wall_s": wall,
            "p3_cases": accurate}
    other = other_mechanisms(fmu_dir, data)
    # The wall time stays in the results folder (case_matrix.json, this script's output): the
    # page is published as fmu-pack/doc/validation.md, which changes only with a model figure.
    (out / "case_matrix.md").write_text(markdown(cases, None, settled) + "\n" + accuracy_markdown(cases, accurate)
                                        + "\n" + other)
    (out / "case_matrix.json").write_text(json.dumps(data, indent=1))
    plot(cases, out / f"{NAME}_case_matrix.png", settled)
    print(f"{NAME} case matrix: {len(CASES)} cases in {wall:.1f} s -> {out / 'case_matrix.csv'}, "
          f"{out / 'case_matrix.md'}, {out / 'case_matrix.json'}, {out / (NAME + '_case_matrix.png')}")
    for t in data["trends"]:
        print(f"  {t['verdict']:>15}: {t['trend']}")


if __name__ == "__main__":
    main()
