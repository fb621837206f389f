"""Linear co-simulation analysis: the exact amplification matrix of a fixed-step Jacobi or
Gauss-Seidel co-simulation of linear time-invariant subsystems with zero-order-hold coupling,
and its spectral radius (the co-simulation is stable iff it is below 1).

Each subsystem i is x_i' = A_i x_i + B_i u_i, y_i = C_i x_i + D_i u_i, integrated exactly over
a step with its inputs held (the inputs set at the communication point t, as `cosim.master`
does): x_i(t+h) = Phi_i x_i(t) + Gamma_i u_i(t), Phi = e^{A h}, Gamma = int_0^h e^{A s} ds B
(both from one exponential of the block matrix [[A, B], [0, 0]] h; Van Loan 1978). The outputs
read after the step are y_i(t+h) = C_i x_i(t+h) + D_i u_i(t) (the held input). The coupling
u = S y (S: the connection matrix) closes the loop. Jacobi uses the outputs of t for every
subsystem; Gauss-Seidel those of t+h for the subsystems stepped before. The stability of such
schemes: Kubler and Schiehlen 2000; Arnold and Gunther 2001; Busch 2016 (full citations in
doc/references.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def expm(a: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring with a degree-16 Taylor polynomial (small,
    well-scaled matrices; Moler and Van Loan 2003, method 3)."""
    a = np.asarray(a, float)
    norm = np.max(np.sum(np.abs(a), axis=1)) if a.size else 0.0
    s = max(0, int(np.ceil(np.log2(norm / 0.5))) if norm > 0.5 else 0)
    x = a / 2.0**s
    term = np.eye(a.shape[0])
    out = term.copy()
    for k in range(1, 17):
        term = term @ x / k
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


@dataclass
class Lti:
    """A linear subsystem: names of inputs and outputs, matrices A (n x n), B (n x m),
    C (p x n), D (p x m)."""

    name: str
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    inputs: tuple
    outputs: tuple
    reset: tuple = ()  # states set to 0 at the start of every step (not carried over)

    def discrete(self, h):
        n, m = self.B.shape
        big = np.zeros((n + m, n + m))
        big[:n, :n], big[:n, n:] = self.A, self.B
        e = expm(big * h)
        return e[:n, :n], e[:n, n:]


def amplification(subsystems, connections, h, scheme="jacobi", order=None):
    """The matrix M of z(t+h) = M z(t), z = (all states, all outputs), of the fixed-step
    co-simulation. connections: ("a.out", "b.in") pairs; every input must be connected."""
    subs = list(subsystems)
    names = [s.name for s in subs]
    keep = [[k for k in range(s.A.shape[0]) if k not in s.reset] for s in subs]
    nx = [len(k) for k in keep]
    ny = [s.C.shape[0] for s in subs]
    xo = np.cumsum([0] + nx)
    yo = np.cumsum([0] + ny)
    NX, NY = xo[-1], yo[-1]
    # S: the input vector of each subsystem from the global output vector
    S = {}
    for i, s in enumerate(subs):
        S[s.name] = np.zeros((s.B.shape[1], NY))
    for a, b in connections:
        sa, oa = a.split(".", 1)
        sb, ib = b.split(".", 1)
        i, j = names.index(sa), names.index(sb)
        S[sb][subs[j].inputs.index(ib), yo[i] + subs[i].outputs.index(oa)] = 1.0
    for s in subs:
        missing = [n for k, n in enumerate(s.inputs) if not S[s.name][k].any()]
        if missing:
            raise ValueError(f"{s.name}: unconnected inputs {missing}")
    disc = [s.discrete(h) for s in subs]
    # Rows: map from z = (x, y) to the new z, built subsystem by subsystem.
    N = NX + NY
    new_rows = {}  # subsystem -> (rows of x_i(t+h), rows of y_i(t+h)) as functions of z(t)
    seq = order if scheme != "jacobi" else names
    if sorted(seq) != sorted(names):
        raise ValueError("order must name every subsystem once")
    # y_new: the global output vector being assembled as a linear map of z(t)
    y_map = np.zeros((NY, N))
    y_map[:, NX:] = np.eye(NY)  # start: the outputs of t
    M = np.zeros((N, N))
    for name in seq:
        i = names.index(name)
        s = subs[i]
        phi, gam = disc[i]
        src = y_map if scheme != "jacobi" else np.hstack([np.zeros((NY, NX)), np.eye(NY)])
        u_map = S[name] @ src  # u_i as a map of z(t)
        x_sel = np.zeros((s.A.shape[0], N))  # the full state at t: the reset ones 0
        x_sel[keep[i], xo[i] + np.arange(nx[i])] = 1.0
        x_new = phi @ x_sel + gam @ u_map
        y_new = s.C @ x_new + s.D @ u_map
        M[xo[i]:xo[i + 1]] = x_new[keep[i]]
        M[NX + yo[i]:NX + yo[i + 1]] = y_new
        if scheme != "jacobi":
            y_map = y_map.copy()
            y_map[yo[i]:yo[i + 1]] = y_new
    return M


def spectral_radius(subsystems, connections, h, scheme="jacobi", order=None) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(amplification(subsystems, connections, h,
                                                                  scheme, order)))))


def stability_limit(subsystems, connections, h_lo, h_hi, scheme="jacobi", order=None,
                    rel=1e-3, tol=1e-9):
    """The smallest h in [h_lo, h_hi] where the spectral radius exceeds 1 + tol, found by a
    scan on a log grid (60 points) and bisection of the first crossing; None if none."""
    grid = np.geomspace(h_lo, h_hi, 60)
    prev = None
    for h in grid:
        r = spectral_radius(subsystems, connections, h, scheme, order)
        if r > 1 + tol:
            if prev is None:
                return float(h)
            lo, hi = prev, h
            while hi / lo > 1 + rel:
                mid = np.sqrt(lo * hi)
                if spectral_radius(subsystems, connections, mid, scheme, order) > 1 + tol:
                    hi = mid
                else:
                    lo = mid
            return float(np.sqrt(lo * hi))
        prev = h
    return None


# ---- the servo axis as linear subsystems ---------------------------------------------------
def controller_lti(kv, kp, ti, name="controller"):
    """The cascade controller linearized about a hold (no profile, no limits), in motor
    angles: speed command w* = -Kv theta (the position loop, e = -theta lead / 2 pi converted
    by 2 pi / lead), torque command T* = Kp (w* - w) + Kp / Ti z, z' = w* - w (PI)."""
    A = np.zeros((1, 1))
    B = np.array([[-1.0, -kv]])  # inputs (speed, angle)
    C = np.array([[kp / ti]])
    D = np.array([[-kp, -kp * kv]])
    return Lti(name, A, B, C, D, ("speed", "motorAngle"), ("torqueCommand",))


def motor_torque_output_lti(w_cc, damping, name="motor"):
    """Torque-output motor, rigid: the current loop as a first-order lag of bandwidth w_cc
    (PI by pole-zero cancellation: the closed current loop is w_cc / (s + w_cc)), shaft torque
    = T_em - c w_in (c: the friction's slope at the operating speed)."""
    A = np.array([[-w_cc]])
    B = np.array([[w_cc, 0.0]])  # inputs (torqueCommand, shaft.speed)
    C = np.array([[1.0]])
    D = np.array([[0.0, -damping]])
    return Lti(name, A, B, C, D, ("torqueCommand", "shaft.speed"), ("shaft.torque",))


def screw_torque_driven_lti(inertia, damping=0.0, name="screw"):
    """Torque-driven screw as a rigid inertia (the load mass reflected through the lead
    included): J w' = T - c w; outputs angle and speed (states: no feedthrough)."""
    A = np.array([[0.0, 1.0], [0.0, -damping / inertia]])
    B = np.array([[0.0], [1.0 / inertia]])
    C = np.eye(2)
    D = np.zeros((2, 1))
    return Lti(name, A, B, C, D, ("drive.torqueCommand",), ("drive.angle", "drive.speed"))


def motor_speed_output_lti(w_cc, inertia, damping, name="motor"):
    """Speed-output motor: current lag, rotor + load inertia J w' = T_em - T_load - c w;
    outputs angle and speed (states)."""
    A = np.array([[-w_cc, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0 / inertia, 0.0, -damping / inertia]])
    B = np.array([[w_cc, 0.0], [0.0, 0.0], [0.0, -1.0 / inertia]])  # (torqueCommand, shaft.loadTorque)
    C = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    D = np.zeros((2, 2))
    return Lti(name, A, B, C, D, ("torqueCommand", "shaft.loadTorque"), ("shaft.angle", "shaft.speed"))


def screw_speed_driven_lti(damping, name="screw"):
    """Speed-driven screw, quasi-static: reaction torque = c w (c: the slope of the drive
    torque over the speed at the operating point; the load's reflected inertia neglected)."""
    A = np.zeros((1, 1))
    B = np.zeros((1, 1))
    C = np.zeros((1, 1))
    D = np.array([[damping]])
    return Lti(name, A, B, C, D, ("drive.speedCommand",), ("drive.torque",))


def split_inertia_lti(k, c, j_motor, j_screw):
    """The split-inertia coupling alone (no control): the motor integrates its rotor against
    the coupling torque k (th_m - th_s) + c (w_m - w_s) computed from the held screw angle and
    speed, and outputs that torque; the screw integrates its inertia under the held torque."""
    A = np.array([[0.0, 1.0], [-k / j_motor, -c / j_motor]])
    B = np.array([[0.0, 0.0], [k / j_motor, c / j_motor]])  # inputs (shaft.angle, shaft.speed)
    C = np.array([[k, c]])
    D = np.array([[-k, -c]])
    motor = Lti("motor", A, B, C, D, ("shaft.angle", "shaft.speed"), ("shaft.torque",))
    screw = Lti("screw", np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0 / j_screw]]),
                np.eye(2), np.zeros((2, 1)), ("drive.torqueCommand",), ("drive.angle", "drive.speed"))
    conns = [("motor.shaft.torque", "screw.drive.torqueCommand"),
             ("screw.drive.angle", "motor.shaft.angle"), ("screw.drive.speed", "motor.shaft.speed")]
    return [motor, screw], conns
