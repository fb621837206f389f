"""The servo axis: `PositionController` -> `ServoMotor` -> `InvertedRollerScrew` <- `LoadProfile`.

Two causalities of the motor-screw coupling (the controller and the load are the same):

- "torque" (the recommended one, `ServoAxis.ssp`): the motor outputs `shaft.torque` (air-gap
  torque minus friction at the measured speed), the screw is torque-driven and integrates the
  drive inertia = nut + rotor (the motor's rotor is rigid on the nut and not integrated in the
  motor); the screw's `drive.speed` / `drive.angle` go back to the motor and to the controller
  (speed, encoder angle), its `load.position` to the controller (linear scale).
- "speed" (`ServoAxisSpeedCoupled.ssp`): the motor integrates rotor + `shaft.loadInertia` (the
  nut) and outputs `rotor.speed` / `rotor.angle`; the screw is speed-driven and returns the
  reaction `drive.torque` to the motor's `shaft.loadTorque`; the controller measures the motor.
- "split": the torque-output motor with a torsional coupling (`coupling.stiffness` > 0,
  `coupling.damping`): the motor integrates its own rotor, the screw only the nut; the
  controller measures the motor (its encoder: `rotor.speed` / `rotor.angle`), the coupling
  torque drives the screw.

The scenario (the closed-loop test): the load ramps to 20 kN resisting in 50 ms (LoadProfile's
default), the set point steps 0 -> 10 mm at 0.1 s (the controller's move list:
`setpoint.moves`, `setpoint.time[1]`, `setpoint.position[1]`, so that the system has no input
an engine would have to drive), the controller's double-S profile moves at the rated 90 mm/s
(1200 rpm x 4.5 mm lead), the run ends at 0.5 s. `moves=None` gives the layout with the set
point as a system input instead (`positionSetpoint`, driven by `signals`), for the master's
studies that hold the axis.

Every connected input starts at the value its source outputs at the start time
(`consistent_starts`): the master's propagating initialization, libcosim's (which iterates the
connections during the initialization as well) and fmpy's simulate_ssp (which copies nothing
then and starts every connection at 0 for the first step) all start from the same state.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .component import Component
from .master import Connection
from .system import ComponentSpec, SystemDescription, build_master

SETPOINT = 0.010  # m
SETPOINT_TIME = 0.1  # s
STOP_TIME = 0.5  # s
RATED_SPEED = 0.09  # m/s: 1200 rpm x 4.5 mm (the inverted screw's rated speed)
NAMES = ("ServoMotor", "PositionController", "LoadProfile", "InvertedRollerScrew")

# Gauss-Seidel orders: the component whose coupling outputs are states (no feedthrough
# within the step) first, the feedthrough components after it (see cosim.master).
GS_ORDER = {
    "torque": ["load", "screw", "controller", "motor"],
    "split": ["load", "screw", "motor", "controller"],
    "speed": ["load", "motor", "screw", "controller"],
}


class Setpoint:
    """The position set point: `initial` before SETPOINT_TIME, SETPOINT from it on (the
    comparison allows for the accumulated communication time t = k h being a few ulp off).

    `initial` is the screw's load position at the initialization (`initial_position`), about
    5e-47 m rather than 0 with the linear scale: the axis holds where it stands until the
    step, as a machine's set point would (PositionController takes a difference below a
    picometre as a step, so 0 would do as well); the move to SETPOINT is unchanged."""

    def __init__(self, initial=0.0):
        self.initial = float(initial)

    def __call__(self, t):
        return SETPOINT if t >= SETPOINT_TIME - 1e-9 else self.initial


setpoint = Setpoint(0.0)


def initial_position(desc) -> float:
    """The screw's load.position at the initialization of `desc` with the load profile's force
    at the start time (the controller's initial reference with the linear scale)."""
    screw = desc.components["screw"]
    params = dict(screw.parameters)
    params["load.force"] = 0.0  # LoadProfile's default starts at 0 N
    return calculated(screw.fmu, params, ["load.position"])["load.position"]


def setpoint_at(desc, t):
    """The set point of the controller's move list at the times `t` (numpy array): the initial
    fed-back position (the screw's, with the linear scale; feedback.positionOffset with the
    encoder) before the first move, then the position of the last move reached."""
    cp = desc.components["controller"].parameters
    if int(cp.get("feedback.positionSource", 0)) == 0:
        x0 = float(cp.get("feedback.positionOffset", 0.0))
    else:
        x0 = float(cp.get("position", 0.0))  # the input's start: the screw's initial position
    t = np.asarray(t, dtype=float)
    out = np.full(t.shape, x0)
    for k in range(1, int(cp.get("setpoint.moves", 0)) + 1):
        out[t >= cp[f"setpoint.time[{k}]"]] = cp[f"setpoint.position[{k}]"]
    return out


def consistent_starts(desc, rounds=4):
    """`desc` with the start value of every connected input set to what its source outputs at
    the start time: the master's propagating initialization run again on the starts found
    until they no longer change (a start such as the screw's load force changes the outputs
    of the initialization, e.g. its deflected load position); at most `rounds` times."""
    for _ in range(rounds):
        m = build_master(desc, signals=signals(desc))
        try:
            m.initialize(desc.start_time)
            found = {(c.dst, c.input): m.y[c.src][m._out[c.src].index(c.output)]
                     for c in desc.connections}
        finally:
            m.close()
        changed = False
        for (comp, var), value in found.items():
            params = desc.components[comp].parameters
            v = bool(value) if isinstance(value, (bool, np.bool_)) else float(value)
            if params.get(var) != v:
                params[var] = v
                changed = True
        if not changed:
            return desc
    raise RuntimeError(f"{desc.name}: the start values of the connected inputs did not settle "
                       f"in {rounds} initializations")


def signals(desc, initial_inputs="propagate") -> dict:
    """{"positionSetpoint": Setpoint(x0)} for `build_master`, x0 the controller's fed-back
    position at the initialization: the screw's initial load position with the linear scale,
    feedback.positionOffset (+ lead x the initial drive angle 0) with the encoder; with
    initial_inputs="zero" (fmpy's simulate_ssp) the controller initializes with its inputs'
    start values (0), so x0 = feedback.positionOffset either way. Empty when the set point
    comes from the controller's move list (no system input)."""
    if "positionSetpoint" not in desc.inputs:
        return {}
    cp = desc.components["controller"].parameters
    if int(cp.get("feedback.positionSource", 0)) == 0 or initial_inputs == "zero":
        x0 = float(cp.get("feedback.positionOffset", 0.0))
    else:
        x0 = initial_position(desc)
    return {"positionSetpoint": Setpoint(x0)}


def fmu_paths(fmu_dir) -> dict:
    d = Path(fmu_dir)
    paths = {n: str(d / f"{n}.fmu") for n in NAMES}
    missing = [p for p in paths.values() if not os.path.isfile(p)]
    if missing:
        raise FileNotFoundError(f"FMUs not found: {missing} (build them with "
                                "`cargo run --release -q -p fmu-pack -- <dir>`)")
    return paths


def _start(md_path, name):
    from .component import extract_fmu

    md = extract_fmu(md_path)[1]
    for v in md.modelVariables:
        if v.name == name:
            return float(v.start)
    raise KeyError(f"{md_path}: no variable {name}")


def calculated(fmu, parameters, names):
    """Calculated parameters of an FMU under `parameters` (instantiate, initialize, read)."""
    c = Component("probe", fmu, parameters)
    try:
        c.setup(0.0)
        c.exit_initialization()
        return dict(zip(names, c.get(tuple(names))))
    finally:
        c.close()


def servo_axis(fmus: dict, causality="torque", position_source=1, screw_model=0,
               coupling_stiffness=0.0, coupling_damping=0.0, step_size=1e-4, overrides=None,
               name=None, moves=((SETPOINT_TIME, SETPOINT),)) -> SystemDescription:
    """The servo axis as a SystemDescription. fmus: {modelIdentifier: path}. causality:
    "torque", "speed" or "split" (module docstring). position_source: 0 motor encoder
    (semi-closed loop), 1 linear scale. screw_model: the screw's dynamics.model (0 lumped,
    1 roller level). overrides: {component: {variable: value}} applied last. moves: the
    controller's move list ((time, position), ...), or None for the system input
    `positionSetpoint`. The connected inputs start consistent (`consistent_starts`)."""
    if causality not in GS_ORDER:
        raise ValueError(f"causality: one of {list(GS_ORDER)}, not {causality!r}")
    if causality == "split" and not coupling_stiffness > 0:
        raise ValueError("the split-inertia case needs coupling_stiffness > 0")
    screw_fmu, motor_fmu = fmus["InvertedRollerScrew"], fmus["ServoMotor"]
    nut = _start(screw_fmu, "drive.inertia")  # the nut's inertia (the screw's default)
    rotor = _start(motor_fmu, "rotor.inertia")
    if overrides and "rotor.inertia" in overrides.get("motor", {}):
        rotor = float(overrides["motor"]["rotor.inertia"])
    if overrides and "drive.inertia" in overrides.get("screw", {}) and causality == "speed":
        nut = float(overrides["screw"]["drive.inertia"])
    screw_p = {"drive.torqueDriven": causality != "speed", "ramp.duration": 0.0,
               "dynamics.model": int(screw_model)}
    motor_p = {"shaft.torqueOutput": causality != "speed"}
    if causality == "torque":
        screw_p["drive.inertia"] = nut + rotor  # the rotor rides rigidly on the nut
    elif causality == "split":
        screw_p["drive.inertia"] = nut
        motor_p["coupling.stiffness"] = float(coupling_stiffness)
        motor_p["coupling.damping"] = float(coupling_damping)
    else:
        motor_p["shaft.loadInertia"] = nut
    lead = calculated(screw_fmu, {"dynamics.model": int(screw_model)}, ["lead"])["lead"]
    ctrl_p = {"lead": lead, "feedback.positionSource": int(position_source),
              "profile.type": 2, "profile.maxSpeed": RATED_SPEED}
    if moves is not None:
        ctrl_p["setpoint.moves"] = len(moves)
        for k, (tk, xk) in enumerate(moves, 1):
            ctrl_p[f"setpoint.time[{k}]"] = float(tk)
            ctrl_p[f"setpoint.position[{k}]"] = float(xk)
    load_p = {}
    params = {"controller": ctrl_p, "motor": motor_p, "screw": screw_p, "load": load_p}
    for comp, values in (overrides or {}).items():
        params[comp].update(values)
    comps = {
        "load": ComponentSpec(fmus["LoadProfile"], params["load"]),
        "controller": ComponentSpec(fmus["PositionController"], params["controller"]),
        "motor": ComponentSpec(motor_fmu, params["motor"]),
        "screw": ComponentSpec(screw_fmu, params["screw"]),
    }
    C = Connection
    conns = [C("load", "force", "screw", "load.force"),
             C("controller", "torqueCommand", "motor", "torqueCommand"),
             C("screw", "load.position", "controller", "position")]
    if causality == "torque":
        conns += [C("motor", "shaft.torque", "screw", "drive.torqueCommand"),
                  C("screw", "drive.speed", "motor", "shaft.speed"),
                  C("screw", "drive.angle", "motor", "shaft.angle"),
                  C("screw", "drive.speed", "controller", "speed"),
                  C("screw", "drive.angle", "controller", "motorAngle")]
    elif causality == "split":
        conns += [C("motor", "shaft.torque", "screw", "drive.torqueCommand"),
                  C("screw", "drive.speed", "motor", "shaft.speed"),
                  C("screw", "drive.angle", "motor", "shaft.angle"),
                  C("motor", "rotor.speed", "controller", "speed"),
                  C("motor", "rotor.angle", "controller", "motorAngle")]
    else:
        conns += [C("motor", "rotor.speed", "screw", "drive.speedCommand"),
                  C("screw", "drive.torque", "motor", "shaft.loadTorque"),
                  C("motor", "rotor.speed", "controller", "speed"),
                  C("motor", "rotor.angle", "controller", "motorAngle")]
    outputs = {
        "screw": ["transmissionError", "rigidPosition", "load.velocity", "energy.driveWork",
                  "energy.loadWork", "energy.dissipated", "energy.stored"],
        "motor": ["electromagneticTorque", "current.q", "current.d", "voltageSaturated", "electricalPower",
                  "energy.electrical", "energy.copperLoss", "energy.frictionLoss",
                  "energy.mechanical", "energy.stored"],
        "controller": ["positionReference", "velocityReference", "trackingError"],
    }
    if causality != "speed":
        outputs["screw"].insert(0, "drive.torque")
    else:
        outputs["screw"][:0] = ["drive.speed", "drive.angle"]
        outputs["motor"].insert(0, "shaft.torque")
    # keep only the outputs the FMUs have (an older FMU may lack one)
    for comp, vars_ in outputs.items():
        from .component import extract_fmu

        names = {v.name for v in extract_fmu(comps[comp].fmu)[1].modelVariables}
        outputs[comp] = [v for v in vars_ if v in names]
    default = {"torque": "ServoAxis", "speed": "ServoAxisSpeedCoupled", "split": "ServoAxisSplitInertia"}
    descr = {
        "torque": "Servo axis, torque coupling: motor shaft.torque -> torque-driven inverted "
                  "roller screw (drive inertia = nut + rotor), drive speed/angle -> motor and controller",
        "speed": "Servo axis, speed coupling: motor rotor.speed (rotor + nut inertia) -> "
                 "speed-driven inverted roller screw, its drive.torque -> motor shaft.loadTorque",
        "split": "Servo axis, split inertia: motor rotor and screw nut joined by a torsional "
                 "coupling (stiffness, damping) computed in the motor",
    }
    inputs = {} if moves is not None else {"positionSetpoint": ("controller.positionSetpoint", "m")}
    desc = SystemDescription(name=name or default[causality], components=comps, connections=conns,
                             inputs=inputs, outputs=outputs, start_time=0.0, stop_time=STOP_TIME,
                             step_size=step_size, description=descr[causality])
    return consistent_starts(desc)


def run(desc: SystemDescription, h=None, scheme="jacobi", stop_time=None, causality=None,
        record=(), initial_inputs="propagate", signals=None):
    """Build, initialize, run fixed-step, close: (result array, master stats, doSteps)."""
    m = build_master(desc, signals=(globals()["signals"](desc, initial_inputs) if signals is None
                                    else signals),
                     record=record)
    try:
        m.initialize(desc.start_time, initial_inputs=initial_inputs)
        order = GS_ORDER[causality] if scheme != "jacobi" and causality else None
        if scheme != "jacobi" and order is None:
            raise ValueError("Gauss-Seidel needs the causality (for the order)")
        res = m.run_fixed(stop_time or desc.stop_time, h or desc.step_size, scheme, order)
        return res, dict(m.stats), m.do_steps()
    finally:
        m.close()
