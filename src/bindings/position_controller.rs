//! Binding of the `PositionController` FMU (`modelDescription/PositionController.xml`) to its
//! plant, [`physics::position_controller`]: the cascaded position and speed loops with their
//! profile generator.
//!
//! Variables: [`crate::generated::position_controller`]. The parameters are fixed: the plant
//! takes a copy at initialization. The outputs at a communication point are computed from the
//! inputs present there (`update_outputs` runs after every input is set): a new setpoint shows
//! at once in the references, a new measurement in the loop outputs (continuous mode, or a
//! sample due at that instant).

use crate::fmi::adapter::{Discard, FmuModel, Note, SolverNames};
use crate::generated::position_controller::Values;
use crate::variables::{load_values, save_values};
use physics::position_controller::{
    Controller, FeedbackSource, Inputs, Limits, MoveList, Parameters, ProfileType, MAX_MOVES,
};
use physics::ode::codec;

/// The settings that set the integrator's limits, for a discard's message.
const SOLVER_NAMES: SolverNames = SolverNames {
    min_step: "none (the step floor is where the time rounds)",
    max_steps: "none (internal limits per communication step: 1e6 integrator steps, continuous; 1e7 samples, sampled)",
    max_wall_time: "none",
    non_finite_hint: None,
};

/// A new model of the `PositionController` FMU at the start values of its table.
pub fn instantiate() -> Box<dyn FmuModel> {
    Box::new(PositionControllerModel::default())
}

/// The FMU's values and, once initialized, the plant and its move list (`setpoint.moves` >
/// 0).
#[derive(Clone, Debug, Default)]
pub struct PositionControllerModel {
    values: Values,
    sim: Option<Controller>,
    moves: Option<MoveList>,
}

impl PositionControllerModel {
    /// The plant's parameters (call after `validate`: the codes are then known).
    fn parameters(&self) -> Parameters {
        let c = &self.values.position_controller;
        Parameters {
            source: if c.feedback_position_source == 1 {
                FeedbackSource::Scale
            } else {
                FeedbackSource::Encoder
            },
            position_offset: c.feedback_position_offset,
            lead: c.lead,
            profile: ProfileType::from_code(c.profile_type).unwrap_or(ProfileType::DoubleS),
            limits: Limits {
                speed: c.profile_max_speed,
                acceleration: c.profile_max_acceleration,
                jerk: c.profile_max_jerk,
            },
            kv: c.position_loop_gain,
            velocity_feedforward: c.speed_loop_velocity_feedforward,
            speed_limit: c.speed_loop_speed_limit,
            kp: c.speed_loop_gain,
            integral_time: c.speed_loop_integral_time,
            tracking_time: c.speed_loop_tracking_time,
            feedforward_inertia: c.feedforward_inertia,
            feedforward_torque: c.feedforward_torque,
            torque_limit: c.torque_limit,
            sampling_period: c.sampling_period,
        }
    }

    /// The move list of the first `setpoint.moves` entries (none for 0), or why it is none.
    fn move_list(&self) -> Result<Option<MoveList>, String> {
        let c = &self.values.position_controller;
        let n = c.setpoint_moves;
        // The table's range 0 to MAX_MOVES, which validation checks first: kept here as the
        // guard of the slices below.
        if !(0..=MAX_MOVES as i32).contains(&n) {
            return Err(format!("setpoint.moves = {n} must lie in 0 .. {MAX_MOVES}"));
        }
        let n = n as usize;
        if n == 0 {
            return Ok(None);
        }
        MoveList::new(&c.setpoint_time[..n], &c.setpoint_position[..n])
            .map(Some)
            .map_err(|e| format!("setpoint.time[k], setpoint.position[k], k = 1 .. {n}: {e}"))
    }

    /// The inputs with the set point in effect: the input's, or the move list's at the
    /// current time.
    fn effective(&self, inp: Inputs) -> Inputs {
        match (&self.sim, &self.moves) {
            (Some(s), Some(m)) => Inputs {
                setpoint: s.setpoint(&inp, Some(m)),
                ..inp
            },
            _ => inp,
        }
    }

    fn inputs(&self) -> Inputs {
        let c = &self.values.position_controller;
        Inputs {
            setpoint: c.position_setpoint,
            position: c.position,
            motor_angle: c.motor_angle,
            speed: c.speed,
        }
    }
}

impl FmuModel for PositionControllerModel {
    crate::fmi::adapter::table_access!(Values);

    /// Finite values; positive gains, limits and lead; a sampling period the back-calculation
    /// can follow; the codes in range (checked again for restored states).
    fn validate(&self) -> Result<Vec<Note>, String> {
        crate::variables::check_finite(&self.values)?;
        // The table's ranges hold speedLoop.velocityFeedforward in [0, 1], feedforward.inertia
        // and samplingPeriod (0: continuous) non-negative, profile.type and
        // feedback.positionSource to their codes.
        crate::variables::check_ranges(&self.values)?;
        let c = &self.values.position_controller;
        // 0 is refused (no lead, no motion, no loop): behind the table's small positive
        // minimums, an exclusive bound the XML cannot express.
        for (name, x) in [
            ("lead", c.lead),
            ("profile.maxSpeed", c.profile_max_speed),
            ("profile.maxAcceleration", c.profile_max_acceleration),
            ("profile.maxJerk", c.profile_max_jerk),
            ("positionLoop.gain", c.position_loop_gain),
            ("speedLoop.speedLimit", c.speed_loop_speed_limit),
            ("speedLoop.gain", c.speed_loop_gain),
            ("speedLoop.integralTime", c.speed_loop_integral_time),
            ("speedLoop.trackingTime", c.speed_loop_tracking_time),
            ("torqueLimit", c.torque_limit),
        ] {
            if x <= 0.0 {
                return Err(format!("{name} = {x} must be positive"));
            }
        }
        if c.sampling_period > c.speed_loop_tracking_time {
            return Err(format!(
                "samplingPeriod = {} s exceeds speedLoop.trackingTime = {} s: the sampled back-calculation (forward Euler, factor 1 - T_s / T_t per sample while saturated) would overshoot; raise speedLoop.trackingTime or sample faster",
                c.sampling_period, c.speed_loop_tracking_time
            ));
        }
        self.move_list()?;
        Ok(Vec::new())
    }

    fn initialize(&mut self, start_time: f64) -> Result<Vec<Note>, String> {
        let notes = self.validate()?;
        let inp = self.inputs();
        if ![inp.setpoint, inp.position, inp.motor_angle, inp.speed]
            .iter()
            .all(|x| x.is_finite())
        {
            return Err("the inputs must be finite numbers".into());
        }
        self.moves = self.move_list()?;
        self.sim = Some(Controller::new(self.parameters(), start_time, &inp));
        self.update_outputs();
        Ok(notes)
    }

    fn step(&mut self, t_end: f64) -> Result<(), Discard> {
        let inp = self.inputs();
        let sim = self.sim.as_mut().expect("step before initialize");
        let r = match &self.moves {
            Some(m) => sim.step_moves(&inp, m, t_end),
            None => sim.step(&inp, t_end),
        };
        self.update_outputs();
        r.map_err(|f| Discard::from_integrator(&f, &SOLVER_NAMES))
    }

    fn describe_state(&self) -> String {
        match &self.sim {
            Some(s) => format!(
                "integral {:.6} N m, move from {:.6e} m to {:.6e} m at {:.6} s for {:.6} s, next sample {}",
                s.integral(), s.plan.from, s.plan.to, s.plan.start_time, s.plan.duration, s.next_sample
            ),
            None => "not initialized".into(),
        }
    }

    fn time(&self) -> f64 {
        self.sim.as_ref().map_or(0.0, |s| s.time())
    }

    fn update_outputs(&mut self) {
        let inp = self.effective(self.inputs());
        let Some(s) = &self.sim else { return };
        let (r, o, m) = s.outputs(&inp);
        let integral = s.integral();
        let c = &mut self.values.position_controller;
        c.torque_command = o.torque_command;
        c.tracking_error = o.tracking_error;
        c.speed_command = o.speed_command;
        c.speed_error = o.speed_error;
        c.torque_saturated = o.saturated;
        c.speed_loop_integral = integral;
        c.position_reference = r.position;
        c.velocity_reference = r.velocity;
        c.acceleration_reference = r.acceleration;
        c.profile_move_start_time = m.start_time;
        c.profile_move_time = m.duration;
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

impl PositionControllerModel {
    /// A model from a state written by `save`; the restored values are validated.
    fn restored(&self, bytes: &mut &[u8]) -> Result<PositionControllerModel, String> {
        let mut m = PositionControllerModel::default();
        load_values(&mut m.values, bytes)?;
        m.validate()
            .map_err(|e| format!("restored parameters are invalid: {e}"))?;
        m.moves = m.move_list()?;
        m.sim = match codec::take::<bool>(bytes)? {
            false => None,
            true => Some(Controller::load(m.parameters(), bytes)?),
        };
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::adapter::by_name::{get, set};
    use crate::variables::Store;

    /// The default experiment's move: 10 mm double S, 0.151111 s (h / v + v / a + a / j by
    /// hand), the reference at the target exactly at its end.
    #[test]
    fn the_default_move_ends_on_its_target_at_the_time_by_hand() {
        let mut m = PositionControllerModel::default();
        m.initialize(0.0).unwrap();
        let t_move = 0.01 / 0.09 + 0.03 + 0.01;
        assert!((get(&m, "profile.moveTime") - t_move).abs() < 1e-15);
        for k in 1..=200 {
            m.step(k as f64 * 1e-3).unwrap();
        }
        assert_eq!(get(&m, "positionReference"), 0.01);
        assert_eq!(get(&m, "velocityReference"), 0.0);
        // Measured position 0: the torque command sits at its limit.
        assert_eq!(get(&m, "torqueCommand"), 50.0);
        assert_eq!(get(&m, "torqueSaturated"), 1.0);
    }

    #[test]
    fn bad_parameters_are_refused_with_their_name() {
        for (name, x, says) in [
            ("positionLoop.gain", 0.0, "positionLoop.gain"),
            ("speedLoop.gain", 0.0, "speedLoop.gain"),
            ("speedLoop.integralTime", 0.0, "speedLoop.integralTime"),
            ("torqueLimit", 0.0, "torqueLimit"),
            ("speedLoop.speedLimit", 0.0, "speedLoop.speedLimit"),
            ("profile.maxJerk", 0.0, "profile.maxJerk"),
            ("lead", 0.0, "lead"),
            ("samplingPeriod", -1e-3, "samplingPeriod"),
            ("samplingPeriod", 0.01, "trackingTime"),
            ("speedLoop.velocityFeedforward", 1.5, "velocityFeedforward"),
            ("profile.type", 3.0, "profile.type"),
            ("feedback.positionSource", 2.0, "positionSource"),
            ("feedforward.inertia", f64::NAN, "feedforward.inertia"),
            ("setpoint.moves", 9.0, "setpoint.moves"),
            // two moves at time 0: not increasing
            ("setpoint.moves", 2.0, "setpoint.time[k]"),
        ] {
            let mut m = PositionControllerModel::default();
            set(&mut m, name, x);
            let e = m.initialize(0.0).unwrap_err();
            assert!(e.contains(says), "{name} = {x}: {e}");
        }
        let mut m = PositionControllerModel::default();
        set(&mut m, "speed", f64::NAN);
        assert!(m.initialize(0.0).unwrap_err().contains("speed"));
    }

    /// With a move list the input positionSetpoint is ignored: the move to
    /// setpoint.position[1] starts at setpoint.time[1] (within a communication step), the
    /// axis holds its initial position before; the state carries on across a save.
    #[test]
    fn the_move_list_sets_the_target_and_the_input_is_ignored() {
        let mut m = PositionControllerModel::default();
        set(&mut m, "setpoint.moves", 1.0);
        set(&mut m, "setpoint.time[1]", 0.0105);
        set(&mut m, "setpoint.position[1]", 0.01);
        set(&mut m, "positionSetpoint", 0.5);
        set(&mut m, "position", 1e-3);
        set(&mut m, "motorAngle", 0.0);
        m.initialize(0.0).unwrap();
        assert_eq!(get(&m, "profile.moveTime"), 0.0);
        assert_eq!(get(&m, "positionReference"), 0.0); // encoder feedback: offset 0
        for k in 1..=10 {
            m.step(k as f64 * 1e-3).unwrap();
            assert_eq!(get(&m, "positionReference"), 0.0);
        }
        let mut bytes = Vec::new();
        m.save(&mut bytes);
        let mut copy = m.restore(&mut &bytes[..]).unwrap();
        m.step(0.011).unwrap();
        copy.step(0.011).unwrap();
        let t_move = 0.01 / 0.09 + 0.03 + 0.01;
        assert_eq!(get(&m, "profile.moveStartTime"), 0.0105);
        assert!((get(&m, "profile.moveTime") - t_move).abs() < 1e-15);
        assert!(get(&m, "positionReference") > 0.0);
        for name in ["profile.moveStartTime", "positionReference", "torqueCommand"] {
            assert_eq!(get(&m, name), get(copy.as_ref(), name), "{name}");
        }
    }

    #[test]
    fn a_saved_state_continues_bit_for_bit_and_corrupt_ones_are_refused() {
        for ts in [0.0, 7e-4] {
            let mut m = PositionControllerModel::default();
            set(&mut m, "samplingPeriod", ts);
            set(&mut m, "profile.type", 1.0);
            m.initialize(0.0).unwrap();
            // A closed loop by hand: the measured state follows half the reference.
            let mut t = 0.0;
            let mut drive = |m: &mut PositionControllerModel, t_end: f64| {
                while t < t_end - 1e-12 {
                    let x = get(m, "positionReference") * 0.5;
                    set(m, "motorAngle", x * std::f64::consts::TAU / 4.5e-3);
                    set(m, "speed", get(m, "speedCommand") * 0.5);
                    m.update_outputs();
                    t += 1e-3;
                    m.step(t).unwrap();
                }
            };
            drive(&mut m, 0.05);
            let mut bytes = Vec::new();
            m.save(&mut bytes);
            let mut copy = m.restore(&mut &bytes[..]).unwrap();
            m.step(0.08).unwrap();
            copy.step(0.08).unwrap();
            for v in Values::variables() {
                assert_eq!(
                    m.real(v.vr).map(f64::to_bits),
                    copy.real(v.vr).map(f64::to_bits),
                    "{} (T_s = {ts})",
                    v.name
                );
                assert_eq!(m.boolean(v.vr), copy.boolean(v.vr), "{}", v.name);
            }
            for cut in 0..bytes.len() {
                let mut b = &bytes[..cut];
                let ok = m.restore(&mut b).map(|_| b.is_empty()).unwrap_or(false);
                assert!(!ok, "a state cut at {cut} bytes was taken whole");
            }
        }
    }
}
