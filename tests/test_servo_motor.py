"""The ServoMotor FMU through fmpy, against independent answers: the default experiment's current
response in closed form, refused bad parameters (with the message naming them), the energy
balance in each shaft causality, and both causalities run against closed forms. The FMI
contract tests of every FMU (validation, state round trip, binary hygiene, the fmi crate
importer, model structure, reference results) include it in the other files."""

import math
import subprocess
import sys

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

# The defaults of the table (modelDescription/common.xml, groups Servo*).
KT, P, R, L = 1.6, 4, 0.55, 6e-3
PSI = 2 * KT / (3 * P)
WC = 2 * math.pi * 1000
B, TC, WS = 1e-3, 0.1, 0.5
J = 1.2e-3
ENERGY = ["energy.electrical", "energy.copperLoss", "energy.frictionLoss", "energy.mechanical", "energy.stored"]


def friction(w):
    return B * w + TC * w / math.sqrt(w * w + WS * WS)


@pytest.fixture(scope="module")
def path(fmus):
    return fmus["ServoMotor"]


class Motor:
    """One ServoMotor instance on fmpy's FMU2Slave, by variable name."""

    def __init__(self, path, start=None):
        self.md = read_model_description(path)
        self.v = {v.name: v for v in self.md.modelVariables}
        self.s = FMU2Slave(guid=self.md.guid, unzipDirectory=extract(path), modelIdentifier="ServoMotor", instanceName="m")
        self.s.instantiate()
        self.s.setupExperiment(startTime=0.0)
        for k, x in (start or {}).items():
            self.set(k, x)
        self.s.enterInitializationMode()
        self.s.exitInitializationMode()
        self.t = 0.0

    def set(self, name, x):
        v = self.v[name]
        {"Real": self.s.setReal, "Integer": self.s.setInteger, "Boolean": self.s.setBoolean}[v.type]([v.valueReference], [x])

    def get(self, name):
        v = self.v[name]
        f = {"Real": self.s.getReal, "Integer": self.s.getInteger, "Boolean": self.s.getBoolean}[v.type]
        return float(f([v.valueReference])[0])

    def step(self, dt):
        self.s.doStep(self.t, dt)
        self.t += dt

    def residual(self, stored0=0.0):
        el, cu, fr, me, st = (self.get(n) for n in ENERGY)
        return el - cu - fr - me - (st - stored0), el

    def close(self):
        self.s.terminate()
        self.s.freeInstance()


def test_default_experiment_is_the_first_order_current_response(path):
    # Locked shaft, 5 N m at t = 0: with pole-zero cancellation and decoupling the closed
    # current loop is w_c / (s + w_c): i_q = i_ref (1 - exp(-w_c t)); the first voltage is
    # K_p i_ref = L w_c i_ref (no back-EMF at standstill); the shaft torque K_t i_q.
    r = simulate_fmu(path, output=["current.q", "current.d", "voltage.q", "shaft.torque", "voltageSaturated"] + ENERGY)
    md = read_model_description(path)
    assert float(md.defaultExperiment.stopTime) == 0.05
    i_ref = 5.0 / KT
    exact = i_ref * (1 - np.exp(-WC * r["time"]))
    assert np.max(np.abs(r["current.q"] - exact)) < 1e-7 * i_ref
    assert np.max(np.abs(r["current.d"])) < 1e-12
    assert r["voltage.q"][0] == pytest.approx(L * WC * i_ref, rel=1e-12)
    assert np.all(r["voltageSaturated"] == 0)
    assert np.max(np.abs(r["shaft.torque"] - KT * r["current.q"])) < 1e-12
    # Standstill: the electrical energy is copper loss and magnetic energy 3/4 L i_q^2.
    e = r[-1]
    assert e["energy.stored"] == pytest.approx(0.75 * L * i_ref**2, rel=1e-9)
    assert e["energy.mechanical"] == 0.0 and e["energy.frictionLoss"] == 0.0
    assert e["energy.electrical"] - e["energy.copperLoss"] - e["energy.stored"] == pytest.approx(0.0, abs=1e-9 * e["energy.electrical"])


@pytest.mark.parametrize(
    "start, word",
    [
        ({"resistance": 0.0}, "resistance"),
        ({"inductanceD": 0.0}, "inductanceD"),
        ({"currentLoop.bandwidth": 0.0}, "bandwidth"),
        ({"coupling.stiffness": 1e4, "rotor.inertia": 0.0}, "rotor.inertia"),
        ({"shaft.torqueOutput": False, "rotor.inertia": 0.0}, "shaft.loadInertia"),
    ],
)
def test_bad_parameters_are_refused_with_a_message_naming_them(path, start, word):
    # In a child process: fmpy 0.3.32's logger proxy keeps the last custom logger in a global
    # (see test_fmus.py, test_bad_parameter_is_refused_with_message).
    code = f"""
import sys
from fmpy import simulate_fmu
messages = []
def logger(env, name, status, category, message):
    messages.append((category.decode(), message.decode()))
try:
    simulate_fmu({path!r}, start_values={start!r}, logger=logger)
    sys.exit("not refused")
except Exception:
    pass
ok = any(c == "logStatusError" and {word!r} in m for c, m in messages)
print(messages)
sys.exit(0 if ok else 1)
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr


def test_rigid_torque_output_at_constant_speed_and_its_energy_balance(path):
    # Torque output, rigid: speed and angle from the shaft (here a constant 1200 rpm); after
    # the current loop settled, shaft.torque = K_t i_q - b w - T_c(w) and the steady voltages
    # are the machine's: v_q = R i_q + w_e psi, v_d = -w_e L_q i_q.
    w = 1200 * math.pi / 30
    m = Motor(path, {"torqueCommand": 18.3, "shaft.speed": w})
    dt = 1e-4
    for k in range(1, 201):
        m.set("shaft.angle", w * k * dt)
        m.step(dt)
    i_q = 18.3 / KT
    assert m.get("current.q") == pytest.approx(i_q, rel=1e-9)
    assert m.get("shaft.torque") == pytest.approx(KT * i_q - friction(w), rel=1e-9)
    assert m.get("voltage.q") == pytest.approx(R * i_q + P * w * PSI, rel=1e-7)
    assert m.get("voltage.d") == pytest.approx(-P * w * L * i_q, rel=1e-7)
    assert m.get("rotor.speed") == w
    res, el = m.residual()
    assert el > 40.0 and abs(res) < 1e-8 * el, (res, el)
    m.close()


def test_compliant_coupling_driven_at_constant_speed(path):
    # Split inertia: the rotor is integrated and coupled by k, c to a shaft turning at a
    # constant speed (angle = w t set every step); in the steady state the rotor turns with
    # the shaft and the coupling passes T_e - T_f(w): K_t i_q - b w - T_c(w). The energy
    # balance includes the rotor's kinetic and the spring's energy.
    w, k, c = 50.0, 2e4, 2.0
    m = Motor(path, {"torqueCommand": 10.0, "shaft.speed": w, "coupling.stiffness": k, "coupling.damping": c})
    stored0 = m.get("energy.stored")
    assert stored0 == pytest.approx(0.5 * J * w * w, rel=1e-12)
    dt = 1e-4
    for n in range(1, 1001):
        m.set("shaft.angle", w * n * dt)
        m.step(dt)
    assert m.get("rotor.speed") == pytest.approx(w, rel=1e-6)
    assert m.get("shaft.torque") == pytest.approx(10.0 - friction(w), rel=1e-6)
    res, el = m.residual(stored0)
    assert el > 10.0 and abs(res) < 1e-8 * el, (res, el)
    m.close()


def test_speed_output_against_the_closed_form_and_its_energy_balance(path):
    # Speed output with a load torque and the load inertia: (J + J_l) w' + b w = T (1 - e^-at)
    # - T_l (no Coulomb friction), so w = (T - T_l)/b (1 - e^-bt/J) + C (e^-at - e^-bt/J) with
    # C = T / (J (a - b/J)), J the total inertia.
    b, jl, t, tl = 0.05, 2e-4, 5.0, 1.0
    start = {"shaft.torqueOutput": False, "shaft.loadInertia": jl, "friction.viscous": b, "friction.coulomb": 0.0,
             "torqueCommand": t, "shaft.loadTorque": tl}
    m = Motor(path, start)
    jt = J + jl
    beta = b / jt
    c = t / (jt * (WC - beta))
    dt = 1e-3
    worst = 0.0
    for n in range(1, 101):
        m.step(dt)
        s = n * dt
        w = (t - tl) / b * (1 - math.exp(-beta * s)) + c * (math.exp(-WC * s) - math.exp(-beta * s))
        worst = max(worst, abs(m.get("rotor.speed") - w))
    assert worst < 1e-7 * (t - tl) / b, worst
    assert m.get("shaft.torque") == tl
    assert m.get("mechanicalPower") == pytest.approx(tl * m.get("rotor.speed"), rel=1e-12)
    res, el = m.residual()
    assert el > 10.0 and abs(res) < 1e-8 * el, (res, el)
    m.close()


def test_fmu_state_restores_the_motor_exactly(path):
    # A rollback (what a variable-step master does): get the state, step, restore, step again.
    m = Motor(path, {"torqueCommand": 12.0, "shaft.speed": 60.0, "coupling.stiffness": 1e4})
    m.step(1e-3)
    state = m.s.getFMUstate()
    m.set("shaft.angle", 0.06)
    m.step(1e-3)
    first = [m.get(n) for n in ["shaft.torque", "current.q", "rotor.angle"] + ENERGY]
    m.s.setFMUstate(state)
    m.t = 1e-3
    m.set("shaft.angle", 0.06)
    m.step(1e-3)
    again = [m.get(n) for n in ["shaft.torque", "current.q", "rotor.angle"] + ENERGY]
    assert first == again
    m.s.freeFMUstate(state)
    m.close()
