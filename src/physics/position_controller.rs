//! Cascaded position and speed controller of a servo axis, with its profile generator: the
//! plant of the `PositionController` FMU (no FMI here).
//!
//! Structure (Ellis, Control System Design Guide, ch. 17 "Position control loops"; Schroeder,
//! Elektrische Antriebe - Regelung von Antriebssystemen, the cascade of position, speed and
//! current loops):
//!
//! ```text
//!  setpoint -> profile (x_r, v_r, a_r)
//!  speed command   w_c = sat_wmax( k (Kv (x_r - x_fb) + k_v v_r) ),   k = 2 pi / lead
//!  speed error     e_w = w_c - w
//!  torque          u   = Kp e_w + I + J_ff k a_r + T_ff,    T = sat_Tmax(u)
//!  integrator      dI/dt = (Kp / Ti) e_w + (T - u) / Tt     (back-calculation anti-windup)
//! ```
//!
//! The anti-windup is the back-calculation of Astrom and Hagglund (Advanced PID Control, 3.5,
//! "tracking time constant" Tt): while the torque saturates, the integrator relaxes towards the
//! value at which the unlimited torque equals the limit plus the proportional part, with time
//! constant Tt, so it stays bounded.
//!
//! Continuous mode (`sampling_period` = 0): the integrator's equation is integrated within
//! each communication step with the measured inputs held and the reference a function of
//! time (Dormand-Prince 5(4), split at the profile's segment boundaries, where the
//! acceleration feedforward may jump). Sampled mode (`sampling_period` = T_s > 0): the law
//! above is evaluated at t_k = t_0 + k T_s with the integrator advanced by forward Euler,
//! I_{k+1} = I_k + T_s dI/dt (Astrom and Hagglund 3.6, the discretization of the integral
//! part), and the outputs held between samples (zero-order hold). A sample that falls on a
//! communication point is taken with the inputs present there: the outputs after a step are
//! those of the last sample, and at a sample instant they follow the inputs.
//!
//! Profile generator (Biagiotti and Melchiorri, Trajectory Planning for Automatic Machines and
//! Robots, 3.2.2 "trapezoidal velocity profile" and 3.4 "trajectory with double S velocity
//! profile"), rest to rest. A new setpoint plans a move from the current reference target; a
//! setpoint that changes while a move runs is queued: the running move finishes at its
//! target, and the move to the newest setpoint starts when it ends.

use crate::integrator::{Dopri5, FailureCause, Nominal, OdeSystem, StepFailure, Tolerance};
use crate::trajectory::{take_f64, take_u64, take_u8};
use std::f64::consts::TAU;

/// Which profile a move follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProfileType {
    /// No profile: the reference jumps to the setpoint.
    Step,
    /// Trapezoidal velocity: acceleration limited (Biagiotti and Melchiorri 3.2.2).
    Trapezoidal,
    /// Double S: jerk limited, 7 segments (Biagiotti and Melchiorri 3.4).
    DoubleS,
}

impl ProfileType {
    /// The type of the FMU's code (0, 1, 2).
    pub fn from_code(c: i32) -> Option<ProfileType> {
        match c {
            0 => Some(ProfileType::Step),
            1 => Some(ProfileType::Trapezoidal),
            2 => Some(ProfileType::DoubleS),
            _ => None,
        }
    }
}

/// Kinematic limits of a move (magnitudes, positive).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Largest speed [m/s].
    pub speed: f64,
    /// Largest acceleration [m/s2].
    pub acceleration: f64,
    /// Largest jerk [m/s3] (double S only).
    pub jerk: f64,
}

/// Position, velocity, acceleration and jerk of a reference at one time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reference {
    /// Position [m].
    pub position: f64,
    /// Velocity [m/s].
    pub velocity: f64,
    /// Acceleration [m/s2].
    pub acceleration: f64,
    /// Jerk [m/s3].
    pub jerk: f64,
}

/// One segment of a move: constant jerk from its start state (displacement along the move).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Segment {
    /// Start, relative to the move's start [s].
    t0: f64,
    s0: f64,
    v0: f64,
    a0: f64,
    jerk: f64,
}

/// A move from rest at `from` to rest at `to`, starting at `start_time`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Move {
    /// Start time [s].
    pub start_time: f64,
    /// Start position [m].
    pub from: f64,
    /// Target position [m].
    pub to: f64,
    /// Duration [s] (0: a step).
    pub duration: f64,
    /// Segment durations of the profile (trapezoid: accelerate, cruise, decelerate; double
    /// S: the 7 of Biagiotti and Melchiorri fig. 3.18), for the tests and the documentation.
    pub segment_durations: [f64; 7],
    segments: [Segment; 7],
    n: usize,
}

impl Move {
    /// At rest at `position` (the last move ended before `time`).
    pub fn rest(position: f64, time: f64) -> Move {
        Move {
            start_time: time,
            from: position,
            to: position,
            duration: 0.0,
            segment_durations: [0.0; 7],
            segments: [Segment::default(); 7],
            n: 0,
        }
    }

    /// Plans the move from `from` to `to` starting at `start_time`.
    pub fn plan(kind: ProfileType, lim: &Limits, from: f64, to: f64, start_time: f64) -> Move {
        let h = (to - from).abs();
        let mut m = Move::rest(from, start_time);
        m.to = to;
        if h == 0.0 || kind == ProfileType::Step {
            return m;
        }
        let (v, a, j) = (lim.speed, lim.acceleration, lim.jerk);
        // (duration, acceleration set at the segment's start or None: continued, jerk)
        let spec: Vec<(f64, Option<f64>, f64)> = match kind {
            ProfileType::Step => unreachable!(),
            ProfileType::Trapezoidal => {
                // Biagiotti and Melchiorri eq. 3.9 (v_max reached: h >= v^2 / a) and 3.10
                // (triangular: T_a = sqrt(h / a)).
                let (ta, tv) = if h * a >= v * v {
                    (v / a, h / v - v / a)
                } else {
                    ((h / a).sqrt(), 0.0)
                };
                vec![
                    (ta, Some(a), 0.0),
                    (tv, Some(0.0), 0.0),
                    (ta, Some(-a), 0.0),
                ]
            }
            ProfileType::DoubleS => {
                let (tj, ta, tv) = double_s_times(h, v, a, j);
                vec![
                    (tj, Some(0.0), j),
                    (ta - 2.0 * tj, None, 0.0),
                    (tj, None, -j),
                    (tv, Some(0.0), 0.0),
                    (tj, None, -j),
                    (ta - 2.0 * tj, None, 0.0),
                    (tj, None, j),
                ]
            }
        };
        let (mut t, mut s, mut vv, mut aa) = (0.0, 0.0, 0.0, 0.0);
        for (k, &(d, a_set, jerk)) in spec.iter().enumerate() {
            let d = d.max(0.0);
            if let Some(x) = a_set {
                aa = x;
            }
            m.segments[k] = Segment {
                t0: t,
                s0: s,
                v0: vv,
                a0: aa,
                jerk,
            };
            m.segment_durations[k] = d;
            // Constant jerk: the polynomial's end state.
            s += vv * d + aa * d * d / 2.0 + jerk * d * d * d / 6.0;
            vv += aa * d + jerk * d * d / 2.0;
            aa += jerk * d;
            t += d;
        }
        m.n = spec.len();
        m.duration = t;
        m
    }

    /// End time [s].
    pub fn end_time(&self) -> f64 {
        self.start_time + self.duration
    }

    /// Segment boundaries in absolute time strictly inside (t0, t1).
    fn boundaries(&self, t0: f64, t1: f64, out: &mut Vec<f64>) {
        for k in 0..self.n {
            let b = self.start_time + self.segments[k].t0;
            if b > t0 && b < t1 {
                out.push(b);
            }
        }
        let e = self.end_time();
        if e > t0 && e < t1 {
            out.push(e);
        }
    }

    /// The reference at time `t`: the start position before the start, the target exactly
    /// from the end on, the segment polynomials between (each segment from its start on:
    /// where the trapezoid's acceleration jumps, the value after the jump).
    pub fn at(&self, t: f64) -> Reference {
        if t >= self.end_time() || self.n == 0 {
            return Reference {
                position: self.to,
                ..Reference::default()
            };
        }
        let tau = t - self.start_time;
        if tau < 0.0 {
            return Reference {
                position: self.from,
                ..Reference::default()
            };
        }
        let mut k = 0;
        while k + 1 < self.n && tau >= self.segments[k + 1].t0 {
            k += 1;
        }
        let g = &self.segments[k];
        let d = tau - g.t0;
        let sign = if self.to >= self.from { 1.0 } else { -1.0 };
        let s = g.s0 + g.v0 * d + g.a0 * d * d / 2.0 + g.jerk * d * d * d / 6.0;
        Reference {
            position: self.from + sign * s,
            velocity: sign * (g.v0 + g.a0 * d + g.jerk * d * d / 2.0),
            acceleration: sign * (g.a0 + g.jerk * d),
            jerk: sign * g.jerk,
        }
    }
}

/// Jerk time T_j, acceleration time T_a (= deceleration time) and cruise time T_v of a double-S
/// move of length h from rest to rest (Biagiotti and Melchiorri 3.4.2, v_0 = v_1 = 0).
pub fn double_s_times(h: f64, v: f64, a: f64, j: f64) -> (f64, f64, f64) {
    // Case 1, v_max reached (eq. 3.19): a_max reached when v_max j_max >= a_max^2.
    let (tj, ta) = if v * j < a * a {
        let tj = (v / j).sqrt();
        (tj, 2.0 * tj)
    } else {
        (a / j, a / j + v / a)
    };
    // Eq. 3.25 with T_d = T_a: T_v = h / v_max - T_a.
    let tv = h / v - ta;
    if tv > 0.0 {
        return (tj, ta, tv);
    }
    // Case 2, v_max not reached (T_v = 0, eq. 3.26-3.27 with v_0 = v_1 = 0).
    let tj = a / j;
    let delta = a.powi(4) / (j * j) + 4.0 * a * h;
    let ta = (a * a / j + delta.sqrt()) / (2.0 * a);
    if ta >= 2.0 * tj {
        return (tj, ta, 0.0);
    }
    // Neither a_max nor v_max reached: h = 2 j T_j^3.
    let tj = (h / (2.0 * j)).cbrt();
    (tj, 2.0 * tj, 0.0)
}

/// Where the fed-back position comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FeedbackSource {
    /// Motor encoder: offset + angle lead / 2 pi (semi-closed loop).
    Encoder,
    /// Linear scale: the position input.
    Scale,
}

/// The controller's parameters (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parameters {
    /// Position feedback.
    pub source: FeedbackSource,
    /// Load position at motor angle 0 [m] (encoder feedback).
    pub position_offset: f64,
    /// Load travel per motor revolution [m].
    pub lead: f64,
    /// Profile generator.
    pub profile: ProfileType,
    /// Limits of the profile.
    pub limits: Limits,
    /// Position loop gain Kv [1/s].
    pub kv: f64,
    /// Velocity feedforward share [-].
    pub velocity_feedforward: f64,
    /// Speed command limit [rad/s].
    pub speed_limit: f64,
    /// Speed PI proportional gain Kp [N m s/rad].
    pub kp: f64,
    /// Integral time Ti [s].
    pub integral_time: f64,
    /// Back-calculation time constant Tt [s].
    pub tracking_time: f64,
    /// Acceleration feedforward inertia [kg m2].
    pub feedforward_inertia: f64,
    /// Constant torque feedforward [N m].
    pub feedforward_torque: f64,
    /// Torque command limit [N m].
    pub torque_limit: f64,
    /// Sampling period [s] (0: continuous).
    pub sampling_period: f64,
}

/// The measured inputs and the setpoint (held over a communication step).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Inputs {
    /// Position setpoint [m].
    pub setpoint: f64,
    /// Linear scale [m].
    pub position: f64,
    /// Motor angle [rad].
    pub motor_angle: f64,
    /// Motor speed [rad/s].
    pub speed: f64,
}

/// What the loops put out at one evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoopOutput {
    /// Reference minus fed-back position [m].
    pub tracking_error: f64,
    /// Speed command, limited [rad/s].
    pub speed_command: f64,
    /// Speed command minus measured speed [rad/s].
    pub speed_error: f64,
    /// Unlimited torque command u [N m].
    pub torque_unlimited: f64,
    /// Torque command, limited [N m].
    pub torque_command: f64,
    /// |u| above the limit.
    pub saturated: bool,
}

impl Parameters {
    /// Motor angle per load travel, 2 pi / lead [rad/m].
    fn k(&self) -> f64 {
        TAU / self.lead
    }

    /// The fed-back position [m].
    pub fn feedback(&self, inp: &Inputs) -> f64 {
        match self.source {
            FeedbackSource::Encoder => self.position_offset + inp.motor_angle / self.k(),
            FeedbackSource::Scale => inp.position,
        }
    }

    /// The cascade's law (module documentation) with integrator state `integral`.
    pub fn law(&self, r: &Reference, inp: &Inputs, integral: f64) -> LoopOutput {
        let k = self.k();
        let e = r.position - self.feedback(inp);
        let w_c = (k * (self.kv * e + self.velocity_feedforward * r.velocity))
            .clamp(-self.speed_limit, self.speed_limit);
        let e_w = w_c - inp.speed;
        let u = self.kp * e_w
            + integral
            + self.feedforward_inertia * k * r.acceleration
            + self.feedforward_torque;
        let t = u.clamp(-self.torque_limit, self.torque_limit);
        LoopOutput {
            tracking_error: e,
            speed_command: w_c,
            speed_error: e_w,
            torque_unlimited: u,
            torque_command: t,
            saturated: u.abs() > self.torque_limit,
        }
    }

    /// dI/dt of the back-calculation PI (Astrom and Hagglund 3.5).
    pub fn integral_rate(&self, o: &LoopOutput) -> f64 {
        self.kp / self.integral_time * o.speed_error
            + (o.torque_command - o.torque_unlimited) / self.tracking_time
    }
}

/// The controller: its integrator, its move and, sampled, its held outputs.
#[derive(Clone, Debug)]
pub struct Controller {
    /// Parameters (fixed over a run).
    pub params: Parameters,
    /// Current time [s].
    pub time: f64,
    /// Start time [s] (the sampling grid's origin).
    pub start_time: f64,
    /// Speed PI integrator [N m].
    pub integral: f64,
    /// Current (or last) move.
    pub plan: Move,
    /// Index of the next sample not taken yet (sampled mode).
    pub next_sample: u64,
    /// Outputs of the last sample taken (sampled mode).
    pub held: LoopOutput,
    dopri: Dopri5,
}

/// The integrator's equation over a step with held inputs (continuous mode).
struct Loop<'a> {
    p: &'a Parameters,
    inp: Inputs,
    plan: Move,
    next: Option<Move>,
}

impl Loop<'_> {
    fn reference(&self, t: f64) -> Reference {
        match self.next {
            Some(n) if t >= n.start_time => n.at(t),
            _ => self.plan.at(t),
        }
    }
}

impl OdeSystem for Loop<'_> {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let o = self.p.law(&self.reference(t), &self.inp, y[0]);
        dy[0] = self.p.integral_rate(&o);
    }
}

impl Nominal for Loop<'_> {
    fn nominal(&self, _: usize) -> f64 {
        1.0 // N m
    }
}

/// Relative (and, on 1 N m, absolute) tolerance of the continuous integrator.
const TOLERANCE: f64 = 1e-10;
/// Work limit of one continuous step (integrator steps).
const MAX_STEPS: u64 = 1_000_000;

impl Controller {
    /// At rest at the fed-back position of `inp`, integrator 0, at `start_time`.
    pub fn new(params: Parameters, start_time: f64, inp: &Inputs) -> Controller {
        let x = params.feedback(inp);
        Controller {
            params,
            time: start_time,
            start_time,
            integral: 0.0,
            plan: Move::rest(x, start_time),
            next_sample: 0,
            held: LoopOutput::default(),
            dopri: Dopri5::default(),
        }
    }

    /// The move at the current time with setpoint `setpoint`: the current one while it runs
    /// or when the setpoint is its target, else a new one from its target, starting now.
    pub fn move_for(&self, setpoint: f64) -> Move {
        if self.time >= self.plan.end_time() && setpoint != self.plan.to {
            Move::plan(
                self.params.profile,
                &self.params.limits,
                self.plan.to,
                setpoint,
                self.time,
            )
        } else {
            self.plan
        }
    }

    /// Time of sample k [s].
    fn sample_time(&self, k: u64) -> f64 {
        self.start_time + k as f64 * self.params.sampling_period
    }

    /// A sample within this of a time is at that time [s].
    fn sample_tolerance(&self) -> f64 {
        1e-9 * self.params.sampling_period.max(self.time.abs() * 1e-6)
    }

    /// Whether a sample not taken yet falls on the current time (sampled mode).
    pub fn sample_pending(&self) -> bool {
        self.params.sampling_period > 0.0
            && (self.sample_time(self.next_sample) - self.time).abs() <= self.sample_tolerance()
    }

    /// The references and the loop outputs at the current time with inputs `inp`, without
    /// changing the state: continuous, the law with the current integrator; sampled, the
    /// sample at this instant if one is due, else the held outputs.
    pub fn outputs(&self, inp: &Inputs) -> (Reference, LoopOutput, Move) {
        let m = self.move_for(inp.setpoint);
        let r = m.at(self.time);
        let o = if self.params.sampling_period == 0.0 || self.sample_pending() {
            self.params.law(&r, inp, self.integral)
        } else {
            self.held
        };
        (r, o, m)
    }

    /// Advances to `t_end` with the inputs `inp` held. On failure (continuous mode only: the
    /// integrator gave up) the state is that at the failure's last good time.
    pub fn step(&mut self, inp: &Inputs, t_end: f64) -> Result<(), StepFailure> {
        let t = self.time;
        self.plan = self.move_for(inp.setpoint);
        // A setpoint that differs from a running move's target: queued after it.
        let next = (inp.setpoint != self.plan.to).then(|| {
            Move::plan(
                self.params.profile,
                &self.params.limits,
                self.plan.to,
                inp.setpoint,
                self.plan.end_time(),
            )
        });
        let sys = Loop {
            p: &self.params,
            inp: *inp,
            plan: self.plan,
            next,
        };
        if self.params.sampling_period > 0.0 {
            let tol = self.sample_tolerance();
            loop {
                let tk = self.sample_time(self.next_sample);
                if tk >= t_end - tol {
                    break;
                }
                let o = self.params.law(&sys.reference(tk), inp, self.integral);
                self.integral += self.params.sampling_period * self.params.integral_rate(&o);
                self.held = o;
                self.next_sample += 1;
            }
        } else {
            // Split at the profile's segment boundaries (the acceleration may jump there).
            let mut cuts = Vec::with_capacity(16);
            self.plan.boundaries(t, t_end, &mut cuts);
            if let Some(n) = &next {
                n.boundaries(t, t_end, &mut cuts);
            }
            cuts.sort_by(f64::total_cmp);
            cuts.push(t_end);
            let tol = Tolerance {
                relative: TOLERANCE,
                max_step: f64::INFINITY,
                min_step: 0.0,
                max_steps: MAX_STEPS,
                max_wall_time: 0.0,
            };
            let mut y = [self.integral];
            let mut t0 = t;
            for &t1 in &cuts {
                if t1 <= t0 {
                    continue;
                }
                if let Err(f) =
                    self.dopri
                        .advance_observed(&sys, t0, t1, &mut y, tol, &mut |_, _| {})
                {
                    self.integral = y[0];
                    self.time = f.last_good_time;
                    return Err(f);
                }
                t0 = t1;
            }
            if !y[0].is_finite() {
                return Err(StepFailure {
                    last_good_time: t,
                    substeps_done: 0,
                    cause: FailureCause::NonFiniteState { h: t_end - t },
                });
            }
            self.integral = y[0];
        }
        self.time = t_end;
        if let Some(n) = next {
            if t_end >= n.start_time {
                self.plan = n;
            }
        }
        Ok(())
    }

    /// Appends the state (time, start time, integrator, the move, the sampling state, the
    /// integrator's step control).
    pub fn save(&self, out: &mut Vec<u8>) {
        let h = &self.held;
        for x in [
            self.time,
            self.start_time,
            self.integral,
            self.plan.start_time,
            self.plan.from,
            self.plan.to,
            h.tracking_error,
            h.speed_command,
            h.speed_error,
            h.torque_unlimited,
            h.torque_command,
            self.dopri.step,
            self.dopri.last_error,
        ] {
            out.extend_from_slice(&x.to_bits().to_le_bytes());
        }
        out.push(h.saturated as u8);
        out.extend_from_slice(&self.next_sample.to_le_bytes());
        let c = self.dopri.counters;
        for n in [c.accepted, c.rejected, c.rhs_evaluations] {
            out.extend_from_slice(&n.to_le_bytes());
        }
    }

    /// A state written by [`Controller::save`], with the run's parameters (the move is
    /// planned again from its ends: the same arithmetic, the same bits).
    pub fn load(params: Parameters, bytes: &mut &[u8]) -> Result<Controller, String> {
        let mut v = [0.0; 13];
        for x in v.iter_mut() {
            *x = take_f64(bytes)?;
        }
        if !v.iter().all(|x| x.is_finite()) || v[11] < 0.0 {
            return Err("controller state holds invalid values".into());
        }
        let saturated = match take_u8(bytes)? {
            0 => false,
            1 => true,
            b => return Err(format!("bad saturation flag {b}")),
        };
        let next_sample = take_u64(bytes)?;
        let mut n = [0u64; 3];
        for k in n.iter_mut() {
            *k = take_u64(bytes)?;
        }
        let [time, start_time, integral, m_start, from, to, te, sc, se, tu, tc, step, last_error] =
            v;
        let mut dopri = Dopri5::default();
        dopri.step = step;
        dopri.last_error = last_error;
        dopri.counters = crate::integrator::Counters {
            accepted: n[0],
            rejected: n[1],
            rhs_evaluations: n[2],
        };
        let plan = if from == to {
            Move::rest(to, m_start)
        } else {
            Move::plan(params.profile, &params.limits, from, to, m_start)
        };
        Ok(Controller {
            params,
            time,
            start_time,
            integral,
            plan,
            next_sample,
            held: LoopOutput {
                tracking_error: te,
                speed_command: sc,
                speed_error: se,
                torque_unlimited: tu,
                torque_command: tc,
                saturated,
            },
            dopri,
        })
    }

    /// Counters of the continuous integrator.
    pub fn counters(&self) -> crate::integrator::Counters {
        self.dopri.counters
    }
}
