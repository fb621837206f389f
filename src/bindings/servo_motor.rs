//! Binding of the `ServoMotor` FMU (`modelDescription/ServoMotor.xml`) to its plant,
//! [`physics::servo_motor`]: the permanent-magnet synchronous motor with its current loops.
//!
//! Variables: [`crate::generated::servo_motor`]. The parameters are fixed but the solver
//! limits, which the plant reads from the table at every step; the shaft causality
//! (`shaft.torqueOutput`, `coupling.stiffness`) is structural: the plant is built for it at
//! initialization.

use crate::fmi::adapter::{Discard, FmuModel, Note, SolverNames};
use crate::generated::servo_motor::Values;
use crate::variables::{load_values, save_values};
use physics::servo_motor::{Inputs, Mechanics, Parameters, ServoMotorSim, Settings};
use physics::ode::codec;

/// The settings that set the integrator's limits, for a discard's message.
const SOLVER_NAMES: SolverNames = SolverNames {
    min_step: "none (the step floor is where the time rounds)",
    max_steps: "solver.maxStepsPerCommunicationStep",
    max_wall_time: "solver.maxWallTimePerCommunicationStep",
    non_finite_hint: None,
};

/// A new model of the `ServoMotor` FMU at the start values of its table.
pub fn instantiate() -> Box<dyn FmuModel> {
    let mut m = ServoMotorModel::default();
    m.update_calculated();
    Box::new(m)
}

/// The FMU's values and, once initialized, the plant.
#[derive(Clone, Debug, Default)]
pub struct ServoMotorModel {
    values: Values,
    sim: Option<ServoMotorSim>,
}

/// Integer outputs saturate rather than wrap.
fn count(n: u64) -> i32 {
    n.min(i32::MAX as u64) as i32
}

impl ServoMotorModel {
    fn parameters(&self) -> Parameters {
        let v = &self.values;
        let m = &v.servo_motor;
        let mechanics = if !v.servo_shaft.torque_output {
            Mechanics::SpeedOutput {
                load_inertia: v.servo_shaft.load_inertia,
            }
        } else if v.servo_coupling.stiffness > 0.0 {
            Mechanics::Compliant {
                stiffness: v.servo_coupling.stiffness,
                damping: v.servo_coupling.damping,
            }
        } else {
            Mechanics::Rigid
        };
        Parameters {
            pole_pairs: f64::from(m.pole_pairs),
            torque_constant: m.torque_constant,
            resistance: m.resistance,
            inductance_d: m.inductance_d,
            inductance_q: m.inductance_q,
            current_limit: m.current_limit,
            dc_link_voltage: m.dc_link_voltage,
            rotor_inertia: v.servo_rotor.inertia,
            viscous_friction: v.servo_friction.viscous,
            coulomb_friction: v.servo_friction.coulomb,
            coulomb_speed: v.servo_friction.coulomb_speed,
            bandwidth: v.servo_current_loop.bandwidth,
            decoupling: v.servo_current_loop.decoupling,
            anti_windup: true,
            command_is_current: m.command_is_current,
            mechanics,
        }
    }

    fn inputs(&self) -> Inputs {
        let v = &self.values;
        Inputs {
            torque_command: v.servo_motor.torque_command,
            current_command: v.servo_motor.current_command,
            speed: v.servo_shaft.speed,
            angle: v.servo_shaft.angle,
            load_torque: v.servo_shaft.load_torque,
        }
    }

    /// The solver settings; a tolerance from fmi2SetupExperiment (which may lie outside the
    /// table's range) is clamped to it.
    fn settings(&self) -> Settings {
        let s = &self.values.servo_solver;
        Settings {
            relative_tolerance: s.relative_tolerance.clamp(1e-14, 1e-3),
            max_steps: s.max_steps_per_communication_step.max(1) as u64,
            max_wall_time: s.max_wall_time_per_communication_step,
        }
    }

    /// The calculated parameters from the parameters (their formulas: the table).
    fn update_calculated(&mut self) {
        let p = self.parameters();
        let rated = self.values.servo_motor.rated_speed;
        let (kp_d, kp_q) = p.proportional_gains();
        let m = &mut self.values.servo_motor;
        m.flux_linkage = p.flux_linkage();
        m.voltage_limit = p.voltage_limit();
        // Steady state at the rated speed and the current limit, i_d = 0 (Krause et al.,
        // the PM machine in the rotor frame): v_d = -w_e L_q i_q, v_q = R i_q + w_e psi.
        let w_e = p.pole_pairs * rated;
        let i = p.current_limit;
        let v = (w_e * p.inductance_q * i).hypot(p.resistance * i + w_e * p.flux_linkage());
        m.rated_speed_voltage_margin = if v > 0.0 {
            p.voltage_limit() / v
        } else {
            0.0
        };
        let c = &mut self.values.servo_current_loop;
        c.proportional_gain_d = kp_d;
        c.proportional_gain_q = kp_q;
        c.integral_time_d = p.inductance_d / p.resistance;
        c.integral_time_q = p.inductance_q / p.resistance;
    }
}

impl FmuModel for ServoMotorModel {
    crate::fmi::adapter::table_access!(Values);

    /// The ranges are the table's (checked on every set); what is left: finite values, the
    /// quantities that must be positive, and what the causality needs.
    fn validate(&self) -> Result<Vec<Note>, String> {
        crate::variables::check_finite(&self.values)?;
        crate::variables::check_ranges(&self.values)?;
        let v = &self.values;
        let m = &v.servo_motor;
        // 0 is refused (no winding, no supply, no loop): behind the table's small positive
        // minimums, an exclusive bound the XML cannot express.
        let positive = [
            ("resistance", m.resistance),
            ("inductanceD", m.inductance_d),
            ("inductanceQ", m.inductance_q),
            ("currentLimit", m.current_limit),
            ("dcLinkVoltage", m.dc_link_voltage),
            ("currentLoop.bandwidth", v.servo_current_loop.bandwidth),
        ];
        for (name, x) in positive {
            if x <= 0.0 {
                return Err(format!("{name} = {x} must be positive"));
            }
        }
        let mut notes = Vec::new();
        match self.parameters().mechanics {
            Mechanics::Compliant { .. } if v.servo_rotor.inertia <= 0.0 => {
                return Err(format!(
                    "rotor.inertia = {} must be positive: with coupling.stiffness > 0 the rotor is integrated",
                    v.servo_rotor.inertia
                ));
            }
            Mechanics::SpeedOutput { load_inertia }
                if v.servo_rotor.inertia + load_inertia <= 0.0 =>
            {
                return Err(format!(
                    "rotor.inertia + shaft.loadInertia = {} must be positive: with shaft.torqueOutput = false the rotor is integrated",
                    v.servo_rotor.inertia + load_inertia
                ));
            }
            Mechanics::Rigid if v.servo_coupling.damping > 0.0 => {
                notes.push(Note::Info(format!(
                    "coupling.damping = {} has no effect with coupling.stiffness = 0 (rigid coupling)",
                    v.servo_coupling.damping
                )));
            }
            _ => {}
        }
        Ok(notes)
    }

    fn initialize(&mut self, start_time: f64) -> Result<Vec<Note>, String> {
        let notes = self.validate()?;
        self.update_calculated();
        self.sim = Some(ServoMotorSim::new(
            &self.parameters(),
            start_time,
            &self.inputs(),
        ));
        self.update_outputs();
        Ok(notes)
    }

    fn step(&mut self, t_end: f64) -> Result<(), Discard> {
        let (p, s, u) = (self.parameters(), self.settings(), self.inputs());
        let sim = self.sim.as_mut().expect("step before initialize");
        let r = sim.step(&p, &s, &u, t_end);
        self.update_outputs();
        r.map_err(|f| Discard::from_integrator(&f, &SOLVER_NAMES))
    }

    fn describe_state(&self) -> String {
        match &self.sim {
            Some(s) => {
                let o = s.outputs(&self.parameters(), &self.inputs());
                format!(
                    "i_d = {:.4} A, i_q = {:.4} A (reference {:.4} A), v_d = {:.2} V, v_q = {:.2} V{}, rotor speed {:.3} rad/s, shaft torque {:.4} N m",
                    o.current_d,
                    o.current_q,
                    o.current_reference,
                    o.voltage_d,
                    o.voltage_q,
                    if o.saturated { " (voltage limit)" } else { "" },
                    o.rotor_speed,
                    o.shaft_torque
                )
            }
            None => "not initialized".into(),
        }
    }

    fn time(&self) -> f64 {
        self.sim.as_ref().map_or(0.0, |s| s.time())
    }

    fn update_outputs(&mut self) {
        let (p, u) = (self.parameters(), self.inputs());
        let Some(s) = &self.sim else { return };
        let o = s.outputs(&p, &u);
        let (e_el, e_cu, e_fr, e_me) = s.energies(&p, &u);
        let c = s.counters();
        let v = &mut self.values;
        let m = &mut v.servo_motor;
        m.electromagnetic_torque = o.electromagnetic_torque;
        m.current_d = o.current_d;
        m.current_q = o.current_q;
        m.current_q_reference = o.current_reference;
        m.voltage_d = o.voltage_d;
        m.voltage_q = o.voltage_q;
        m.voltage_saturated = o.saturated as i32;
        m.electrical_power = o.electrical_power;
        m.copper_loss = o.copper_loss;
        m.friction_loss = o.friction_loss;
        m.mechanical_power = o.mechanical_power;
        v.servo_shaft.torque = o.shaft_torque;
        v.servo_rotor.speed = o.rotor_speed;
        v.servo_rotor.angle = o.rotor_angle;
        let e = &mut v.servo_energy;
        (e.electrical, e.copper_loss, e.friction_loss, e.mechanical) = (e_el, e_cu, e_fr, e_me);
        e.stored = o.stored_energy;
        let so = &mut v.servo_solver;
        so.steps = count(c.accepted);
        so.rejected_steps = count(c.rejected);
        so.rhs_evaluations = count(c.rhs_evaluations);
    }

    fn save(&self, out: &mut Vec<u8>) {
        save_values(&self.values, out);
        codec::put(out, &self.sim.is_some());
        if let Some(s) = &self.sim {
            s.save(out);
        }
    }

    crate::fmi::adapter::self_contained_state!();
}

impl ServoMotorModel {
    /// A model from a state written by `save`; the restored values are validated and the
    /// plant's causality must be the parameters'.
    fn restored(&self, bytes: &mut &[u8]) -> Result<ServoMotorModel, String> {
        let mut m = ServoMotorModel::default();
        load_values(&mut m.values, bytes)?;
        m.validate()
            .map_err(|e| format!("restored parameters are invalid: {e}"))?;
        m.update_calculated();
        m.sim = match codec::take::<bool>(bytes)? {
            false => None,
            true => {
                let s = ServoMotorSim::load(bytes)?;
                if !s.built_for(&m.parameters()) {
                    return Err("restored motor state does not match its shaft causality".into());
                }
                Some(s)
            }
        };
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::adapter::by_name::{self, get, set};
    use crate::variables::Store;

    fn vr(name: &str) -> u32 {
        by_name::vr(Values::variables(), name)
    }

    fn run(m: &mut ServoMotorModel, t_end: f64, dt: f64) {
        let t0 = m.time();
        let n = ((t_end - t0) / dt).round() as usize;
        for k in 1..=n {
            m.step(t0 + k as f64 * dt).unwrap();
        }
    }

    /// The calculated parameters, by hand from the defaults: psi = 2 K_t / (3 p),
    /// V_max = V_dc / sqrt 3, K_p = L w_c, T_i = L / R, and the voltage margin at 1200 rpm
    /// and 35 A: V_max / |(-w_e L_q I, R I + w_e psi)|.
    #[test]
    fn calculated_parameters_are_the_formulas_by_hand() {
        let m = instantiate();
        let r = |name: &str| {
            let v = Values::variables().iter().find(|v| v.name == name).unwrap();
            m.real(v.vr).unwrap()
        };
        let psi = 2.0 * 1.6 / 12.0;
        assert!((r("fluxLinkage") - psi).abs() < 1e-15);
        assert!((r("voltageLimit") - 560.0 / 3f64.sqrt()).abs() < 1e-12);
        let wc = 2.0 * std::f64::consts::PI * 1000.0;
        assert!((r("currentLoop.proportionalGainD") - 6e-3 * wc).abs() < 1e-12);
        assert!((r("currentLoop.proportionalGainQ") - 6e-3 * wc).abs() < 1e-12);
        assert!((r("currentLoop.integralTimeQ") - 6e-3 / 0.55).abs() < 1e-15);
        let w_e = 4.0 * 1200.0 * std::f64::consts::PI / 30.0;
        let v = (w_e * 6e-3 * 35.0).hypot(0.55 * 35.0 + w_e * psi);
        assert!((r("ratedSpeedVoltageMargin") - 560.0 / 3f64.sqrt() / v).abs() < 1e-12);
        // 186 V of 323 V: the default motor reaches its peak current at 1200 rpm.
        assert!(r("ratedSpeedVoltageMargin") > 1.7);
    }

    /// Torque output at a constant shaft speed through the binding: the steady shaft torque
    /// is K_t i_q - b w - T_c w / sqrt(w^2 + w_s^2); a new shaft.speed set after the step
    /// changes the torque at once by the friction difference (direct feedthrough), and the
    /// rotor outputs echo the inputs.
    #[test]
    fn rigid_torque_output_shaft_torque_and_its_feedthrough() {
        let mut m = ServoMotorModel::default();
        set(&mut m, "torqueCommand", 12.0);
        set(&mut m, "shaft.speed", 80.0);
        set(&mut m, "shaft.angle", 1.5);
        m.initialize(0.0).unwrap();
        run(&mut m, 0.01, 1e-4);
        let f = |w: f64| 1e-3 * w + 0.1 * w / (w * w + 0.25).sqrt();
        let i_q = get(&m, "current.q");
        assert!((i_q - 7.5).abs() < 1e-6, "{i_q}");
        assert!((get(&m, "shaft.torque") - (1.6 * i_q - f(80.0))).abs() < 1e-12);
        assert_eq!(get(&m, "rotor.speed"), 80.0);
        // Not set again: advanced with the held speed, 1.5 + 80 x 0.01.
        assert!((get(&m, "rotor.angle") - 2.3).abs() < 1e-12);
        set(&mut m, "shaft.angle", 2.0);
        set(&mut m, "shaft.speed", -20.0);
        m.update_outputs();
        assert!((get(&m, "shaft.torque") - (1.6 * i_q - f(-20.0))).abs() < 1e-12);
        assert!((get(&m, "mechanicalPower") - get(&m, "shaft.torque") * -20.0).abs() < 1e-12);
        assert_eq!(get(&m, "rotor.angle"), 2.0);
        assert!(get(&m, "solver.steps") > 0.0);
        assert!(m.describe_state().contains("i_q = 7.5000 A"), "{}", m.describe_state());
    }

    /// Speed output: the load torque is echoed as the shaft torque, the rotor accelerates.
    #[test]
    fn speed_output_integrates_the_rotor_against_the_load_torque() {
        let mut m = ServoMotorModel::default();
        *m.boolean_mut(vr("shaft.torqueOutput")).unwrap() = false;
        set(&mut m, "shaft.loadTorque", 3.0);
        set(&mut m, "shaft.loadInertia", 2e-4);
        set(&mut m, "friction.coulomb", 0.0);
        m.initialize(0.0).unwrap();
        run(&mut m, 0.02, 1e-4);
        assert_eq!(get(&m, "shaft.torque"), 3.0);
        // 2 N m net (less 1e-3 w and the current's 0.16 ms lag) on 1.4e-3 kg m2: 28.6 rad/s.
        let w = get(&m, "rotor.speed");
        assert!(w > 27.0 && w < 28.6, "{w}");
        assert!((get(&m, "mechanicalPower") - 3.0 * w).abs() < 1e-9);
        let residual = get(&m, "energy.electrical")
            - get(&m, "energy.copperLoss")
            - get(&m, "energy.frictionLoss")
            - get(&m, "energy.mechanical")
            - get(&m, "energy.stored");
        assert!(residual.abs() < 1e-8 * get(&m, "energy.electrical"), "{residual:e}");
    }

    #[test]
    fn bad_parameters_are_refused_with_their_name() {
        let cases: [(&str, f64, &str); 6] = [
            ("resistance", 0.0, "resistance"),
            ("inductanceQ", 0.0, "inductanceQ"),
            ("dcLinkVoltage", 0.0, "dcLinkVoltage"),
            ("currentLoop.bandwidth", 0.0, "bandwidth"),
            ("coupling.damping", -1.0, "coupling.damping"),
            ("torqueConstant", f64::NAN, "torqueConstant"),
        ];
        for (name, x, word) in cases {
            let mut m = ServoMotorModel::default();
            set(&mut m, name, x);
            let e = m.initialize(0.0).unwrap_err();
            assert!(e.contains(word), "{name}: {e}");
        }
        let mut m = ServoMotorModel::default();
        set(&mut m, "coupling.stiffness", 1e4);
        set(&mut m, "rotor.inertia", 0.0);
        let e = m.validate().unwrap_err();
        assert!(e.contains("rotor.inertia") && e.contains("coupling.stiffness"), "{e}");
        let mut m = ServoMotorModel::default();
        *m.boolean_mut(vr("shaft.torqueOutput")).unwrap() = false;
        set(&mut m, "rotor.inertia", 0.0);
        let e = m.validate().unwrap_err();
        assert!(e.contains("shaft.loadInertia"), "{e}");
        // The rigid coupling with zero inertia is fine: the rotor is not integrated.
        let mut m = ServoMotorModel::default();
        set(&mut m, "rotor.inertia", 0.0);
        assert!(m.validate().is_ok());
    }

    #[test]
    fn a_saved_state_continues_bit_for_bit_and_corrupt_ones_are_refused() {
        let mut m = ServoMotorModel::default();
        set(&mut m, "coupling.stiffness", 2e4);
        set(&mut m, "coupling.damping", 2.0);
        set(&mut m, "shaft.speed", 30.0);
        m.initialize(0.0).unwrap();
        run(&mut m, 0.005, 1e-4);
        set(&mut m, "shaft.angle", 0.2);
        m.update_outputs();
        let mut bytes = Vec::new();
        m.save(&mut bytes);
        let mut copy = m.restore(&mut &bytes[..]).unwrap();
        for k in 1..=30 {
            let t = 0.005 + k as f64 * 1e-4;
            m.step(t).unwrap();
            copy.step(t).unwrap();
        }
        for v in Values::variables() {
            assert_eq!(
                m.real(v.vr).map(f64::to_bits),
                copy.real(v.vr).map(f64::to_bits),
                "{}",
                v.name
            );
        }
        for cut in 0..bytes.len() {
            let mut b = &bytes[..cut];
            let ok = m.restore(&mut b).map(|_| b.is_empty()).unwrap_or(false);
            assert!(!ok, "a state cut at {cut} bytes was taken whole");
        }
    }

    /// The work limit ends a call with the last good state and a description of it.
    #[test]
    fn the_work_limit_ends_a_call_with_the_last_good_state() {
        let mut m = ServoMotorModel::default();
        *m.integer_mut(vr("solver.maxStepsPerCommunicationStep")).unwrap() = 5;
        m.initialize(0.0).unwrap();
        let e = m.step(0.05).unwrap_err();
        // The work limit's sentence, with the setting that sets it.
        assert!(
            e.cause.starts_with("the work limit of 5 steps per call was reached")
                && e.cause.ends_with(" (solver.maxStepsPerCommunicationStep)"),
            "{}",
            e.cause
        );
        assert!(m.time() > 0.0 && m.time() < 0.05 && m.time() == e.last_good_time);
        assert!(get(&m, "current.q").is_finite() && get(&m, "current.q") > 0.0);
        assert!(m.describe_state().contains("i_q = "), "{}", m.describe_state());
    }
}
