"""Communication-step stability of the servo axis: a sweep on the FMUs and the linear estimate.

The sweep (`find_limit`) runs the closed-loop scenario (`servo_axis`, lumped screw) with a
fixed-step master at step h and classifies the run (`classify`):

- unstable: a component fails (fmi2Discard/fmi2Error, e.g. the screw's stroke end or its
  integrator's work limit), a value is not finite, or the coupling torque (the motor's
  `shaft.torque`, or the speed-driven screw's `drive.torque`) oscillates without decaying in
  the cruise of the move (0.145-0.175 s, then 0.175-0.205 s) or in the hold after it (0.3-0.4,
  then 0.4-0.5 s): its peak-to-peak over the second window of the pair is above
  `PTP_CEILING` (5 N m, a quarter of the move's torque), or above `PTP_FLOOR` (0.01 N m) and
  not below `DECAY` (0.95) times that of the first window (it grows, or it is a limit cycle
  in the torque limit). Both phases count: at speed the screw's friction is on its Coulomb
  plateau and damps nothing, at standstill its regularized slope (about 4 N m s/rad under
  20 kN) damps the nut and, fed back explicitly to a speed-output motor, destabilizes;
- stable otherwise (a constant torque in the cruise and in the hold).

`find_limit` scans h down by factors of 2 from h_hi until a run is stable, then bisects the
bracket (geometric mean) until h_unstable / h_stable <= ratio.

The estimate (`linear_estimate`) is the spectral radius of the exact amplification matrix of
the same co-simulation scheme over linear models of the components (`cosim.linear`): the
controller's PI speed loop and P position loop (its parameters), the motor's current loop as
a first-order lag (its bandwidth) with the friction's slope, the screw as a rigid inertia (or
the split-inertia coupling). Closed forms (the doc, fmu-pack/doc/cosimulation.md): a loop with
crossover w_c and phase margin phi_m tolerates a total delay phi_m / w_c; the explicit
coupling's delay is about n h (n: the exchanges around the loop, the zero-order hold adding
h / 2), so h_max ~ phi_m / (n w_c) (Kubler and Schiehlen 2000 for the loop view; Arnold and
Gunther 2001; Busch 2016 for the step-size bounds of constant extrapolation). For the split
inertia, the coupling spring acts on the screw's side with a delay d ~ 1.5 h, a negative
damping k d against the coupling's c: h_max ~ c / (1.5 k) = 2 zeta / (1.5 w_c) with
w_c = sqrt(k (1/J_m + 1/J_s)).
"""

from __future__ import annotations

import math
import time

import numpy as np

from . import linear
from .component import CosimError
from .servo_axis import GS_ORDER, servo_axis, signals
from .system import build_master

PTP_FLOOR = 1e-2  # N m: below it a hold counts as settled whatever the trend
PTP_CEILING = 5.0  # N m: above it (a quarter of the 20 N m of the move) a hold is never settled
DECAY = 0.95  # window-to-window ratio of the torque's peak-to-peak at or above which it does not decay
# Window pairs (s): the cruise of the move at 90 mm/s (the double S of the controller's
# defaults cruises from about 0.14 to 0.21 s) and the hold after it.
WINDOWS = (((0.145, 0.175), (0.175, 0.205)), ((0.3, 0.4), (0.4, 0.5)))


def coupling_torque_name(causality):
    return "screw.drive.torque" if causality == "speed" else "motor.shaft.torque"


def classify(result, causality, windows=WINDOWS):
    """(unstable?, details) of a finished run (see the module docstring)."""
    name = coupling_torque_name(causality)
    t, tq = result["time"], result[name]
    if not np.all(np.isfinite(tq)):
        return True, {"reason": "non-finite torque"}
    ptp, why = [], []
    for phase, pair in zip(("cruise", "hold"), windows):
        p = []
        for a, b in pair:
            sel = (t >= a) & (t <= b)
            p.append(float(np.ptp(tq[sel])) if sel.any() else float("nan"))
        ptp.append(p)
        if p[1] > PTP_CEILING or (p[1] > PTP_FLOOR and p[1] >= DECAY * p[0]):
            why.append(phase)
    unstable = bool(why)
    return unstable, {"reason": f"oscillating in the {' and the '.join(why)}" if unstable
                      else "settled", "ptp": ptp}


def run_case(fmus, causality, h, scheme="jacobi", screw_model=0, coupling_stiffness=0.0,
             coupling_damping=0.0, stop_time=0.5, overrides=None):
    """One closed-loop run at step h; returns (unstable?, details)."""
    desc = servo_axis(fmus, causality, position_source=1, screw_model=screw_model,
                      coupling_stiffness=coupling_stiffness, coupling_damping=coupling_damping,
                      overrides=overrides)
    desc.outputs = {}  # record only the coupling values
    m = build_master(desc, signals=signals(desc))
    t0 = time.perf_counter()
    try:
        m.initialize(0.0)
        order = GS_ORDER[causality] if scheme != "jacobi" else None
        r = m.run_fixed(stop_time, h, scheme, order)
    except CosimError as e:
        return True, {"reason": f"failed: {e}", "wall": time.perf_counter() - t0}
    finally:
        m.close()
    unstable, d = classify(r, causality)
    d["wall"] = time.perf_counter() - t0
    return unstable, d


def find_limit(fmus, causality, h_hi=8e-3, h_min=2e-6, ratio=1.15, scheme="jacobi", log=print,
               **kw):
    """(h_stable, h_unstable, runs) bracketing the communication-step limit (module docstring).
    runs: [(h, unstable, details)]."""
    runs = []

    def probe(h):
        u, d = run_case(fmus, causality, h, scheme, **kw)
        runs.append((h, u, d))
        if log:
            log(f"    {causality:6s} {scheme:12s} h = {h * 1e3:8.4f} ms: "
                f"{'unstable' if u else 'stable  '} ({d['reason']}"
                + (", torque ptp cruise {:.3g} -> {:.3g}, hold {:.3g} -> {:.3g} N m".format(
                    *d["ptp"][0], *d["ptp"][1]) if "ptp" in d else "")
                + f", {d['wall']:.1f} s)")
        return u

    h = h_hi
    if not probe(h):
        return h, None, runs
    hi = h
    while True:
        h = hi / 2
        if h < h_min:
            return None, hi, runs
        if probe(h):
            hi = h
        else:
            lo = h
            break
    while hi / lo > ratio:
        mid = math.sqrt(lo * hi)
        if probe(mid):
            hi = mid
        else:
            lo = mid
    return lo, hi, runs


# ---- linear estimate -----------------------------------------------------------------------
def _start(fmu, name, default=None):
    from .component import extract_fmu

    for v in extract_fmu(fmu)[1].modelVariables:
        if v.name == name:
            return float(v.start)
    if default is None:
        raise KeyError(name)
    return default


def loop_parameters(fmus, causality="torque", coupling_stiffness=0.0, coupling_damping=0.0):
    """The numbers of the linear models, from the FMUs' defaults (model descriptions)."""
    c, mo, s = fmus["PositionController"], fmus["ServoMotor"], fmus["InvertedRollerScrew"]
    p = {
        "kv": _start(c, "positionLoop.gain"), "kp": _start(c, "speedLoop.gain"),
        "ti": _start(c, "speedLoop.integralTime"), "w_cc": _start(mo, "currentLoop.bandwidth"),
        "j_rotor": _start(mo, "rotor.inertia"), "j_nut": _start(s, "drive.inertia"),
        "viscous": _start(mo, "friction.viscous"), "coulomb": _start(mo, "friction.coulomb"),
        "coulomb_speed": _start(mo, "friction.coulombSpeed"),
        "k": coupling_stiffness, "c": coupling_damping,
    }
    # the friction's slope through zero speed (T_c w / sqrt(w^2 + w_s^2): T_c / w_s), the hold
    p["friction_slope"] = p["viscous"] + p["coulomb"] / p["coulomb_speed"]
    p["screw_slope"] = screw_slope(s)
    return p


def screw_slope(screw_fmu, force=-20e3, dw=0.05, model=0):
    """The slope dT/dw of the speed-driven screw's drive torque at standstill under `force`
    (lumped model: its regularized friction, between the back-driven and the driving torque),
    from two steady runs at +-dw rad/s (0.1 s each): the damping the screw puts on the drive
    in the hold, where the speed oscillates about 0."""
    from .component import Component

    tq = []
    for w in (-dw, dw):
        c = Component("slope", screw_fmu, {"ramp.duration": 0.0, "dynamics.model": model,
                                           "load.force": force, "drive.speedCommand": w})
        try:
            c.setup(0.0)
            c.exit_initialization()
            for k in range(100):
                c.do_step(k * 1e-3, 1e-3)
            tq.append(c.get1("drive.torque"))
        finally:
            c.close()
    return (tq[1] - tq[0]) / (2 * dw)


def linear_system(p, causality):
    """(subsystems, connections, Gauss-Seidel order) of the linearized servo axis at the hold."""
    ctrl = linear.controller_lti(p["kv"], p["kp"], p["ti"])
    if causality == "torque":
        subs = [ctrl, linear.motor_torque_output_lti(p["w_cc"], p["friction_slope"]),
                linear.screw_torque_driven_lti(p["j_rotor"] + p["j_nut"], p["screw_slope"])]
        conns = [("controller.torqueCommand", "motor.torqueCommand"),
                 ("motor.shaft.torque", "screw.drive.torqueCommand"),
                 ("screw.drive.speed", "motor.shaft.speed"),
                 ("screw.drive.speed", "controller.speed"),
                 ("screw.drive.angle", "controller.motorAngle")]
        order = ["screw", "controller", "motor"]
    elif causality == "speed":
        subs = [ctrl, linear.motor_speed_output_lti(p["w_cc"], p["j_rotor"] + p["j_nut"],
                                                    p["friction_slope"]),
                linear.screw_speed_driven_lti(p.get("screw_slope", 0.0))]
        conns = [("controller.torqueCommand", "motor.torqueCommand"),
                 ("motor.shaft.speed", "screw.drive.speedCommand"),
                 ("screw.drive.torque", "motor.shaft.loadTorque"),
                 ("motor.shaft.speed", "controller.speed"),
                 ("motor.shaft.angle", "controller.motorAngle")]
        order = ["motor", "screw", "controller"]
    elif causality == "split":
        k, c, jm, js = p["k"], p["c"], p["j_rotor"], p["j_nut"]
        fs, w = p["friction_slope"], p["w_cc"]
        # motor: states (T_em, theta_m, w_m, psi); inputs (torqueCommand, shaft.angle,
        # shaft.speed). Within a step the motor advances the input angle with the held input
        # speed (ServoMotor: theta_in(t) = theta_in,k + w_in,k (t - t_k)): psi' = w_in, psi = 0
        # at every step's start; spring torque k (theta_m - theta_in - psi) + c (w_m - w_in).
        A = np.array([[-w, 0, 0, 0], [0, 0, 1, 0], [1 / jm, -k / jm, -(c + fs) / jm, k / jm],
                      [0, 0, 0, 0]])
        B = np.array([[w, 0, 0], [0, 0, 0], [0, k / jm, c / jm], [0, 0, 1]])
        C = np.array([[0, k, c, -k], [0, 1, 0, 0], [0, 0, 1, 0]])  # shaft.torque, rotor angle, speed
        D = np.array([[0, -k, -c], [0, 0, 0], [0, 0, 0]])
        motor = linear.Lti("motor", A, B, C, D, ("torqueCommand", "shaft.angle", "shaft.speed"),
                           ("shaft.torque", "shaft.angle", "shaft.speed"), reset=(3,))
        subs = [ctrl, motor, linear.screw_torque_driven_lti(js, p["screw_slope"])]
        conns = [("controller.torqueCommand", "motor.torqueCommand"),
                 ("motor.shaft.torque", "screw.drive.torqueCommand"),
                 ("screw.drive.angle", "motor.shaft.angle"), ("screw.drive.speed", "motor.shaft.speed"),
                 ("motor.shaft.speed", "controller.speed"), ("motor.shaft.angle", "controller.motorAngle")]
        order = ["screw", "motor", "controller"]
    else:
        raise ValueError(causality)
    return subs, conns, order


def linear_limits(p, causality, scheme="jacobi", h_lo=1e-6, h_hi=5e-2):
    """The step where the linear co-simulation's spectral radius first exceeds 1, at the two
    operating points the run passes: "moving" (the screw's friction on its Coulomb plateau,
    no slope) and "standstill" (the screw's slope `screw_slope`); "estimate": the smaller."""
    out = {}
    for regime, slope in (("moving", 0.0), ("standstill", p["screw_slope"])):
        q = dict(p, screw_slope=slope)
        subs, conns, order = linear_system(q, causality)
        out[regime] = linear.stability_limit(subs, conns, h_lo, h_hi, scheme,
                                             order if scheme != "jacobi" else None)
    out["estimate"] = min(v for v in out.values() if v is not None)
    return out


def linear_estimate(p, causality, scheme="jacobi"):
    return linear_limits(p, causality, scheme)["estimate"]


def closed_forms(p, causality, scheme="jacobi"):
    """Closed-form estimates (module docstring): the speed loop's crossover w_c = Kp / J, its
    phase margin with the PI, the current loop and the position loop, and h_max =
    phi_m / (n w_c) with n the delay in steps of the scheme; for the speed coupling the
    screw's standstill slope fed back late, h_max = J / c_s (Jacobi) or 2 J / c_s; for the
    split inertia h_max = c / (1.5 k); "h": the smallest."""
    j = p["j_rotor"] + p["j_nut"]
    wc = p["kp"] / j
    # phase of the open speed loop at w_c without delay: -90 (integrator) - PI lag - current lag
    # - the position loop's contribution (the P loop inside: Kv / (j w) extra lag ~ atan(Kv / w_c))
    phase_lag = (math.atan(1 / (wc * p["ti"])) + math.atan(wc / p["w_cc"]) + math.atan(p["kv"] / wc))
    pm = math.pi / 2 - phase_lag
    # delay in steps: Jacobi, torque coupling: screw -> controller -> motor -> screw, each
    # exchange one step, plus h / 2 of the hold: 2.5; speed coupling (controller measures the
    # motor): 1.5; Gauss-Seidel in the documented orders: 1.5 (torque) / 0.5 (speed) ... the
    # loop passes one lagging exchange less per component stepped after its source.
    n = {("torque", "jacobi"): 2.5, ("speed", "jacobi"): 1.5, ("split", "jacobi"): 1.5,
         ("torque", "gauss-seidel"): 0.5, ("speed", "gauss-seidel"): 0.5,
         ("split", "gauss-seidel"): 0.5}[(causality, scheme)]
    out = {"crossover": wc, "phase_margin_deg": math.degrees(pm), "delay_steps": n,
           "h_loop": pm / (n * wc)}
    if causality == "speed" and p.get("screw_slope", 0) > 0:
        # The screw's torque slope c_s fed back to the motor's inertia one exchange late:
        # w_{k+1} = w_k - (c_s h / J) w_{k-1} (Jacobi) is stable for c_s h / J < 1; with the
        # screw stepped after the motor (Gauss-Seidel) it is forward Euler: c_s h / J < 2.
        out["h_damping"] = (1.0 if scheme == "jacobi" else 2.0) * j / p["screw_slope"]
    if causality == "split" and p["k"] > 0:
        out["coupling_frequency"] = math.sqrt(p["k"] * (1 / p["j_rotor"] + 1 / p["j_nut"]))
        out["h_coupling"] = p["c"] / (1.5 * p["k"])
    out["h"] = min(v for k, v in out.items() if k.startswith("h_"))
    return out
