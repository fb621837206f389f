"""The PositionController and LoadProfile FMUs through fmpy, each against an independent answer:

- the default experiment's reference (10 mm double S at 90 mm/s, 3 m/s2, 300 m/s3) against the
  closed-form segments of Biagiotti and Melchiorri (3.4, rest to rest), written here apart
  from the Rust code (which chains constant-jerk segments);
- bad parameters refused at initialization, with the offending name in the message;
- the sampled mode: the torque command changes only at the samples k T_s, held between;
- a closed loop with a rigid inertia integrated here (the master's plant): with an exact
  inertia feedforward the move is followed within a few micrometres, and at rest against a
  constant load torque the speed PI's integral settles on that torque (the force balance);
- the load profile: interpolation and hold by hand.
"""

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

H, V, A, J = 0.01, 0.09, 3.0, 300.0


def double_s(t):
    """Position and velocity of the rest-to-rest double S (Biagiotti and Melchiorri 3.4, segment by segment,
    q0 = 0, q1 = H, v0 = v1 = 0) for the case where a_max and v_max are both reached."""
    tj = A / J
    ta = tj + V / A
    tv = H / V - ta
    T = 2 * ta + tv
    alim, vlim = J * tj, (ta - tj) * A
    q = np.empty_like(t)
    v = np.empty_like(t)
    for i, x in enumerate(t):
        if x < 0:
            q[i], v[i] = 0.0, 0.0
        elif x < tj:
            q[i], v[i] = J * x**3 / 6, J * x**2 / 2
        elif x < ta - tj:
            q[i], v[i] = alim / 6 * (3 * x**2 - 3 * tj * x + tj**2), alim * (x - tj / 2)
        elif x < ta:
            q[i], v[i] = vlim * ta / 2 - vlim * (ta - x) + J * (ta - x) ** 3 / 6, vlim - J * (ta - x) ** 2 / 2
        elif x < ta + tv:
            q[i], v[i] = vlim * ta / 2 + vlim * (x - ta), vlim
        elif x < T - tj:
            tau = x - ta - tv
            if tau < tj:
                q[i] = H - vlim * ta / 2 + vlim * tau - J * tau**3 / 6
                v[i] = vlim - J * tau**2 / 2
            else:
                q[i] = H - vlim * ta / 2 + vlim * tau - alim / 6 * (3 * tau**2 - 3 * tj * tau + tj**2)
                v[i] = vlim - alim * (tau - tj / 2)
        elif x < T:
            q[i], v[i] = H - J * (T - x) ** 3 / 6, J * (T - x) ** 2 / 2
        else:
            q[i], v[i] = H, 0.0
    return q, v, T


def test_default_experiment_reference_is_the_closed_form_double_s(fmus):
    r = simulate_fmu(fmus["PositionController"], output=["positionReference", "velocityReference", "profile.moveTime"])
    q, v, T = double_s(r["time"])
    assert abs(T - 0.15111111111111111) < 1e-15  # h/v + v/a + a/j by hand
    assert np.max(np.abs(r["positionReference"] - q)) < 1e-15
    assert np.max(np.abs(r["velocityReference"] - v)) < 1e-13
    assert np.all(np.abs(r["profile.moveTime"] - T) < 1e-15)
    assert r["positionReference"][-1] == H  # the target exactly after the move


@pytest.mark.parametrize(
    "name, values, says",
    [
        ("PositionController", {"positionLoop.gain": 0.0}, "positionLoop.gain"),
        ("PositionController", {"speedLoop.integralTime": 0.0}, "speedLoop.integralTime"),
        ("PositionController", {"torqueLimit": 0.0}, "torqueLimit"),
        ("PositionController", {"samplingPeriod": 0.01}, "trackingTime"),
        ("LoadProfile", {"points": 3}, "increase"),
        ("LoadProfile", {"profile.time[2]": 0.0}, "increase"),
    ],
)
def test_bad_parameters_are_refused(fmus, name, values, says, capfd):
    # Through an instance of our own, freed at the end: a failed simulate_fmu leaves its instance
    # and the logger it registered behind, which later log calls in the process would reach.
    path = fmus[name]
    md = read_model_description(path)
    vr = {v.name: v for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=name, instanceName="bad")
    s.instantiate()
    try:
        s.setupExperiment(startTime=0.0)
        # Refused at fmi2SetReal when the table's range excludes the value (zero gains and
        # times: their minimums are small positive values), else at initialization.
        with pytest.raises(Exception):
            for k, x in values.items():
                (s.setInteger if vr[k].type == "Integer" else s.setReal)([vr[k].valueReference], [x])
            s.enterInitializationMode()
            s.exitInitializationMode()
    finally:
        s.freeInstance()
    out = capfd.readouterr()
    assert says in out.out + out.err, out


def test_sampled_torque_changes_only_at_the_samples(fmus):
    # A 2 um move with the motor at 0.01 rad/s: unsaturated, the integral grows every sample.
    ts = 2.5e-3
    r = simulate_fmu(
        fmus["PositionController"],
        stop_time=0.05,
        output_interval=5e-4,
        start_values={"samplingPeriod": ts, "positionSetpoint": 2e-6, "speed": 0.01},
        output=["torqueCommand", "torqueSaturated"],
    )
    t, u = r["time"], r["torqueCommand"]
    assert not np.any(r["torqueSaturated"])
    k = np.floor(t / ts + 1e-9)
    for i in range(1, len(t)):
        if k[i] == k[i - 1]:
            assert u[i] == u[i - 1], f"changed between samples at {t[i]}"
        else:
            assert u[i] != u[i - 1], f"no change at the sample {k[i]} ({t[i]} s)"


class Slave:
    def __init__(self, path, start=None):
        md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.s = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier, instanceName="c")
        self.s.instantiate()
        self.s.setupExperiment(startTime=0.0)
        for k, x in (start or {}).items():
            self.set(k, x)
        self.s.enterInitializationMode()
        self.s.exitInitializationMode()

    def set(self, name, x):
        if isinstance(x, int) and not isinstance(x, bool):
            self.s.setInteger([self.vr[name]], [x])
        else:
            self.s.setReal([self.vr[name]], [float(x)])

    def get(self, name):
        return self.s.getReal([self.vr[name]])[0]


def closed_loop(fmus, load_torque, t_end, h=1e-4, setpoint_at=0.0):
    """The controller on a rigid inertia J = 1.4e-3 kg m2 (the motor and the nut), integrated
    here exactly over each step with the torque held (the co-simulation master's plant)."""
    c = Slave(fmus["PositionController"], {"positionSetpoint": 0.0})
    jm, theta, w = 1.4e-3, 0.0, 0.0
    lead = 4.5e-3
    out = []
    t = 0.0
    n = int(round(t_end / h))
    for i in range(n):
        c.set("positionSetpoint", H if t >= setpoint_at - 1e-12 else 0.0)
        c.set("motorAngle", theta)
        c.set("speed", w)
        u = c.get("torqueCommand")
        out.append((t, c.get("positionReference"), theta * lead / (2 * np.pi), c.get("speedLoop.integral")))
        c.s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        acc = (u - load_torque) / jm
        theta += w * h + acc * h * h / 2
        w += acc * h
        t = (i + 1) * h
    return np.array(out)


def test_closed_loop_follows_the_move_and_the_integral_takes_the_load(fmus):
    # No load, exact inertia feedforward: the move is followed within 10 um (the 0.1 ms
    # co-simulation delay of the torque is all that is left) and ends within 0.1 um.
    r = closed_loop(fmus, 0.0, 0.3)
    err = r[:, 1] - r[:, 2]
    assert np.max(np.abs(err)) < 10e-6, np.max(np.abs(err))
    assert abs(err[-1]) < 1e-7
    assert abs(r[-1, 2] - H) < 1e-7
    # At rest against 18.3 N m (20 kN through the screw): the force balance at standstill
    # needs a torque of 18.3 N m with no speed and no position error: the integral.
    r = closed_loop(fmus, 18.3, 0.3, setpoint_at=1.0)
    assert abs(r[-1, 3] - 18.3) < 1e-3 * 18.3, r[-1, 3]
    assert abs(r[-1, 1] - r[-1, 2]) < 1e-7


def test_load_profile_interpolates_and_holds(fmus):
    r = simulate_fmu(
        fmus["LoadProfile"],
        stop_time=0.4,
        output_interval=0.01,
        start_values={"points": 3, "profile.time[1]": 0.1, "profile.force[1]": 1000.0, "profile.time[2]": 0.2, "profile.force[2]": -3000.0, "profile.time[3]": 0.3, "profile.force[3]": -3000.0},
        output=["force"],
    )
    t, f = r["time"], r["force"]
    # By hand: 1 kN held before 0.1 s, -4 kN per 0.1 s down to -3 kN at 0.2 s, held after.
    want = np.where(t <= 0.1, 1000.0, np.where(t >= 0.2, -3000.0, 1000.0 - 4000.0 * (t - 0.1) / 0.1))
    assert np.max(np.abs(f - want)) < 1e-9
