//! Binding of the `PositionController` FMU (`modelDescription/PositionController.xml`) to its
//! plant, [`physics::position_controller`]: the cascaded position and speed loops with their
//! profile generator.
//!
//! Variables: [`crate::generated::position_controller`]. The parameters are fixed: the plant
//! takes a copy at initialization. The outputs at a communication point are computed from the
//! inputs present there (`update_outputs` runs after every input is set): a new setpoint shows
//! at once in the references, a new measurement in the loop outputs (continuous mode, or a
//! sample due at that instant).

use crate::fmi::adapter::{FmuModel, LimitNames, Note};
use crate::generated::position_controller::Values;
use crate::variables::{load_values, save_values, Store, Value};
use physics::integrator::StepFailure;
use physics::position_controller::{
    Controller, FeedbackSource, Inputs, Limits, Parameters, ProfileType,
};
use physics::trajectory::take_u8;

/// A new model of the `PositionController` FMU at the start values of its table.
pub fn instantiate() -> Box<dyn FmuModel> {
    Box::new(PositionControllerModel::default())
}

/// The FMU's values and, once initialized, the plant.
#[derive(Clone, Debug, Default)]
pub struct PositionControllerModel {
    values: Values,
    sim: Option<Controller>,
}

/// Integer outputs saturate rather than wrap.
fn count(n: u64) -> i32 {
    n.min(i32::MAX as u64) as i32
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
        let mut bad = None;
        let mut k = 0;
        self.values.visit(|x, _| {
            if let Value::Real(a) = x {
                if !a.is_finite() && bad.is_none() {
                    bad = Some(Values::variables()[k].name);
                }
            }
            k += 1;
        });
        if let Some(name) = bad {
            return Err(format!("{name} is not a finite number"));
        }
        let c = &self.values.position_controller;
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
        if !(0.0..=1.0).contains(&c.speed_loop_velocity_feedforward) {
            return Err(format!(
                "speedLoop.velocityFeedforward = {} must lie in [0, 1]",
                c.speed_loop_velocity_feedforward
            ));
        }
        if c.feedforward_inertia < 0.0 {
            return Err(format!(
                "feedforward.inertia = {} must not be negative",
                c.feedforward_inertia
            ));
        }
        if c.sampling_period < 0.0 {
            return Err(format!(
                "samplingPeriod = {} must not be negative (0: continuous)",
                c.sampling_period
            ));
        }
        if c.sampling_period > c.speed_loop_tracking_time {
            return Err(format!(
                "samplingPeriod = {} s exceeds speedLoop.trackingTime = {} s: the sampled back-calculation (forward Euler, factor 1 - T_s / T_t per sample while saturated) would overshoot; raise speedLoop.trackingTime or sample faster",
                c.sampling_period, c.speed_loop_tracking_time
            ));
        }
        if ProfileType::from_code(c.profile_type).is_none() {
            return Err(format!(
                "profile.type = {} must be 0 (none), 1 (trapezoidal) or 2 (double S)",
                c.profile_type
            ));
        }
        if !(0..=1).contains(&c.feedback_position_source) {
            return Err(format!(
                "feedback.positionSource = {} must be 0 (motor encoder) or 1 (linear scale)",
                c.feedback_position_source
            ));
        }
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
        self.sim = Some(Controller::new(self.parameters(), start_time, &inp));
        self.update_outputs();
        Ok(notes)
    }

    fn step(&mut self, t_end: f64) -> Result<(), StepFailure> {
        let inp = self.inputs();
        let sim = self.sim.as_mut().expect("step before initialize");
        let r = sim.step(&inp, t_end);
        self.update_outputs();
        r
    }

    fn describe_state(&self) -> String {
        match &self.sim {
            Some(s) => format!(
                "integral {:.6} N m, move from {:.6e} m to {:.6e} m at {:.6} s for {:.6} s, next sample {}",
                s.integral, s.plan.from, s.plan.to, s.plan.start_time, s.plan.duration, s.next_sample
            ),
            None => "not initialized".into(),
        }
    }

    fn limit_names(&self) -> LimitNames {
        LimitNames {
            min_step: "none (the step floor is where the time rounds)",
            max_steps: "none (an internal limit of 1e6 integrator steps per communication step)",
            max_wall_time: "none",
            overload: "none",
            fixed_step: None,
        }
    }

    fn time(&self) -> f64 {
        self.sim.as_ref().map_or(0.0, |s| s.time)
    }

    fn update_outputs(&mut self) {
        let inp = self.inputs();
        let Some(s) = &self.sim else { return };
        let (r, o, m) = s.outputs(&inp);
        let integral = s.integral;
        let _ = count(s.counters().accepted);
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
        out.push(self.sim.is_some() as u8);
        if let Some(s) = &self.sim {
            s.save(out);
        }
    }

    fn load(&mut self, bytes: &mut &[u8]) -> Result<(), String> {
        let m = self.restored(bytes)?;
        *self = m;
        Ok(())
    }

    fn restore(&self, bytes: &mut &[u8]) -> Result<Box<dyn FmuModel>, String> {
        Ok(Box::new(self.restored(bytes)?))
    }

    fn take_notes(&mut self) -> Vec<Note> {
        Vec::new()
    }

    fn clone_box(&self) -> Box<dyn FmuModel> {
        Box::new(self.clone())
    }

    fn fresh(&self) -> Box<dyn FmuModel> {
        instantiate()
    }
}

impl PositionControllerModel {
    /// A model from a state written by `save`; the restored values are validated.
    fn restored(&self, bytes: &mut &[u8]) -> Result<PositionControllerModel, String> {
        let mut m = PositionControllerModel::default();
        load_values(&mut m.values, bytes)?;
        m.validate()
            .map_err(|e| format!("restored parameters are invalid: {e}"))?;
        m.sim = match take_u8(bytes)? {
            0 => None,
            1 => Some(Controller::load(m.parameters(), bytes)?),
            b => return Err(format!("bad initialized flag {b}")),
        };
        Ok(m)
    }
}
