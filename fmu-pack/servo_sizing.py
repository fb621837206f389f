"""The default servo motor's sizing against the inverted roller screw at its rated point
(1200 rpm, 20 kN), computed from the FMUs rather than typed: the screw's drive torque from its
own FMU (the lumped model, dynamics.model = 0, speed-driven at 1200 rpm against 20 kN, the end
of its default experiment), the motor's parameters from the ServoMotor FMU's start values, the
steady-state formulas of the PMSM in the rotor frame (Krause et al. ch. 15; i_d = 0):

    I = T / K_t,  E = p w psi,  v_q = R I + p w psi,  v_d = -p w L_q I,  |v| = hypot(v_d, v_q),
    margin = (V_dc / sqrt 3) / |v|,  P_cu = 3/2 R I^2,

and, as a check of the formulas, the ServoMotor FMU itself run at that speed and torque
(rigid torque output), whose steady outputs must agree.

usage: python fmu-pack/servo_sizing.py FMU_DIR [OUT_DIR] [--publish]
       (writes OUT_DIR/servo_sizing.json, OUT_DIR by default results/; --publish rewrites the block `servo-sizing` of
       fmu-pack/doc/ServoMotor.md)
"""

import json
import math
import sys
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fmpy_checked import simulate_fmu  # noqa: E402  (raises on a Discard)

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "fmu-pack" / "doc" / "ServoMotor.md"
RPM = 30 / math.pi


def starts(path):
    """Start values of the parameters by name (floats; Booleans as 0/1)."""
    out = {}
    for v in read_model_description(path).modelVariables:
        if v.start is not None and v.causality in ("parameter", "input"):
            s = v.start
            out[v.name] = float({"true": 1, "false": 0}.get(s, s)) if isinstance(s, str) else float(s)
    return out


def screw_torque(path):
    """The inverted screw's drive torque and speed at the end of its default experiment (1200 rpm,
    20 kN), lumped model; and its lead."""
    r = simulate_fmu(path, start_values={"dynamics.model": 0}, output=["drive.torque", "drive.speed", "load.velocity", "lead"])
    e = r[-1]
    return float(e["drive.torque"]), float(e["drive.speed"]), float(e["load.velocity"]), float(e["lead"])


def motor_check(path, speed, torque_command):
    """The ServoMotor FMU at a constant shaft speed and torque command: the steady outputs."""
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier="ServoMotor", instanceName="sizing")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.setReal([vr["torqueCommand"], vr["shaft.speed"]], [torque_command, speed])
    s.enterInitializationMode()
    s.exitInitializationMode()
    t, dt = 0.0, 1e-4
    for k in range(1, 201):
        s.setReal([vr["shaft.angle"]], [speed * k * dt])
        s.doStep(t, dt)
        t += dt
    names = ["current.q", "voltage.d", "voltage.q", "copperLoss", "frictionLoss", "shaft.torque", "voltageLimit",
             "ratedSpeedVoltageMargin", "fluxLinkage"]
    out = dict(zip(names, s.getReal([vr[n] for n in names])))
    s.terminate()
    s.freeInstance()
    return out


def sizing(fmu_dir):
    fmu_dir = Path(fmu_dir)
    m = starts(str(fmu_dir / "ServoMotor.fmu"))
    torque, w, velocity, lead = screw_torque(str(fmu_dir / "InvertedRollerScrew.fmu"))
    p, kt, r, lq = m["polePairs"], m["torqueConstant"], m["resistance"], m["inductanceQ"]
    psi = 2 * kt / (3 * p)
    vmax = m["dcLinkVoltage"] / math.sqrt(3)
    b, tc, ws = m["friction.viscous"], m["friction.coulomb"], m["friction.coulombSpeed"]
    friction = b * w + tc * w / math.sqrt(w * w + ws * ws)
    # The motor supplies the screw's torque plus its own friction: T_e = T_screw + T_f.
    te = torque + friction
    i = te / kt
    we = p * w
    vq, vd = r * i + we * psi, -we * lq * i
    v = math.hypot(vd, vq)
    ilim = m["currentLimit"]
    vpk = math.hypot(we * lq * ilim, r * ilim + we * psi)
    check = motor_check(str(fmu_dir / "ServoMotor.fmu"), w, te)
    # The speed at which the voltage at this current reaches the limit (the base speed):
    # (w_e L_q I)^2 + (R I + w_e psi)^2 = V_max^2, solved for w_e.
    a2, a1, a0 = (lq * i) ** 2 + psi**2, 2 * r * i * psi, (r * i) ** 2 - vmax**2
    base = (-a1 + math.sqrt(a1 * a1 - 4 * a2 * a0)) / (2 * a2) / p
    jt = m["rotor.inertia"] + 2e-4
    out = {
        "screw_torque": torque,
        "speed": w,
        "speed_rpm": w * RPM,
        "linear_speed": velocity,
        "lead": lead,
        "friction_torque": friction,
        "airgap_torque": te,
        "current": i,
        "current_share": i / ilim,
        "flux_linkage": psi,
        "back_emf": we * psi,
        "voltage_d": vd,
        "voltage_q": vq,
        "voltage": v,
        "voltage_limit": vmax,
        "voltage_margin": vmax / v,
        "peak_current_voltage": vpk,
        "peak_current_margin": vmax / vpk,
        "base_speed_rpm": base * RPM,
        "copper_loss": 1.5 * r * i * i,
        "friction_loss": friction * w,
        "mechanical_power": torque * w,
        "efficiency": torque * w / (torque * w + 1.5 * r * i * i + friction * w),
        "peak_torque": kt * ilim,
        "acceleration_time": w * jt / (kt * ilim - te),
        "fmu": check,
    }
    # The formulas against the FMU's steady state (the same equations by another path).
    for key, name in [("current", "current.q"), ("voltage_d", "voltage.d"), ("voltage_q", "voltage.q"),
                      ("copper_loss", "copperLoss"), ("friction_loss", "frictionLoss"), ("screw_torque", "shaft.torque"),
                      ("peak_current_margin", "ratedSpeedVoltageMargin")]:
        assert math.isclose(out[key], check[name], rel_tol=1e-6), (key, out[key], check[name])
    return out


def block(s):
    return "\n".join([
        f"The screw's FMU (lumped model, end of its default experiment): {s['screw_torque']:.2f} N m at "
        f"{s['speed_rpm']:.0f} rpm against 20 kN ({s['linear_speed'] * 1e3:.1f} mm/s, lead {s['lead'] * 1e3:.2f} mm); "
        f"with the motor's own friction {s['friction_torque']:.3f} N m the air-gap torque is "
        f"{s['airgap_torque']:.2f} N m.",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| q current I = T<sub>e</sub> / K<sub>t</sub> | {s['current']:.2f} A ({100 * s['current_share']:.0f} % of `currentLimit`) |",
        f"| flux linkage ψ = 2 K<sub>t</sub> / (3p) | {s['flux_linkage']:.4f} Wb |",
        f"| back-EMF p ω ψ | {s['back_emf']:.1f} V |",
        f"| v<sub>q</sub> = R I + p ω ψ | {s['voltage_q']:.1f} V |",
        f"| v<sub>d</sub> = −p ω L<sub>q</sub> I | {s['voltage_d']:.1f} V |",
        f"| voltage amplitude against V<sub>dc</sub>/√3 | {s['voltage']:.1f} V of {s['voltage_limit']:.1f} V (margin {s['voltage_margin']:.2f}) |",
        f"| voltage amplitude at `currentLimit` | {s['peak_current_voltage']:.1f} V (margin {s['peak_current_margin']:.2f}: `ratedSpeedVoltageMargin`) |",
        f"| base speed at this current (amplitude = V<sub>dc</sub>/√3) | {s['base_speed_rpm']:.0f} rpm |",
        f"| copper loss 3/2 R I² | {s['copper_loss']:.1f} W |",
        f"| friction loss | {s['friction_loss']:.1f} W |",
        f"| shaft power | {s['mechanical_power']:.0f} W (motor efficiency {100 * s['efficiency']:.1f} %) |",
        f"| peak torque K<sub>t</sub> I<sub>max</sub> | {s['peak_torque']:.0f} N m |",
        f"| 0 to {s['speed_rpm']:.0f} rpm at peak torque against the load (rotor + nut) | {1e3 * s['acceleration_time']:.1f} ms |",
        "",
        "The ServoMotor FMU run at this speed and torque (rigid torque output) gives the same current, "
        "voltages and losses to 1e-6 (checked by the generator).",
    ])


def main(argv):
    pos = [a for a in argv if not a.startswith("--")]
    fmu_dir = pos[0] if pos else "target/test-fmus"
    s = sizing(fmu_dir)
    out = Path(pos[1]) if len(pos) > 1 else ROOT / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "servo_sizing.json").write_text(json.dumps(s, indent=1))
    print(block(s))
    if "--publish" in argv:
        sys.path.insert(0, str(ROOT / "fmu-pack"))
        from experiments import rewrite_blocks

        missing = rewrite_blocks(DOC, {"servo-sizing": block(s)})
        assert not missing, missing
        print(f"rewrote the servo-sizing block of {DOC}")


if __name__ == "__main__":
    main(sys.argv[1:])
