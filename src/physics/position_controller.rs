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
//! The anti-windup is the back-calculation of Astrom and Hagglund (Advanced PID Control,
//! integrator windup: back-calculation and tracking, time constant Tt): while the torque saturates, the integrator relaxes towards the
//! value at which the unlimited torque equals the limit plus the proportional part, with time
//! constant Tt, so it stays bounded.
//!
//! Continuous mode (`sampling_period` = 0): the integrator's equation is integrated within
//! each communication step with the measured inputs held and the reference a function of
//! time (Dormand-Prince 5(4), split at the profile's segment boundaries, where the
//! acceleration feedforward may jump). Sampled mode (`sampling_period` = T_s > 0): the law
//! above is evaluated at t_k = t_0 + k T_s with the integrator advanced by forward Euler,
//! I_{k+1} = I_k + T_s dI/dt (Astrom and Hagglund: the forward-difference approximation of
//! the integral term), and the outputs held between samples (zero-order hold). A sample that falls on a
//! communication point is taken with the inputs present there: the outputs after a step are
//! those of the last sample, and at a sample instant they follow the inputs.
//!
//! Profile generator (Biagiotti and Melchiorri, Trajectory Planning for Automatic Machines and
//! Robots, ch. 3: the trapezoidal velocity profile and, 3.4, the trajectory with double S
//! velocity profile), rest to rest. A new setpoint plans a move from the current reference target; a
//! setpoint that changes while a move runs is queued: the running move finishes at its
//! target, and the move to the newest setpoint starts when it ends.

use crate::ode::codec;
use crate::ode::trajectory::Method;
use crate::ode::trajectory::Trajectory;
use crate::ode::{FailureCause, Nominal, OdeSystem, Settings, StepFailure};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Which profile a move follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProfileType {
    /// No profile: the reference jumps to the setpoint.
    Step,
    /// Trapezoidal velocity: acceleration limited (Biagiotti and Melchiorri ch. 3).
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
    /// Largest speed \[m/s\].
    pub speed: f64,
    /// Largest acceleration \[m/s2\].
    pub acceleration: f64,
    /// Largest jerk \[m/s3\] (double S only).
    pub jerk: f64,
}

/// Position, velocity, acceleration and jerk of a reference at one time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reference {
    /// Position \[m\].
    pub position: f64,
    /// Velocity \[m/s\].
    pub velocity: f64,
    /// Acceleration \[m/s2\].
    pub acceleration: f64,
    /// Jerk \[m/s3\].
    pub jerk: f64,
}

/// One segment of a move: constant jerk from its start state (displacement along the move).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Segment {
    /// Start, relative to the move's start \[s\].
    t0: f64,
    s0: f64,
    v0: f64,
    a0: f64,
    jerk: f64,
}

/// A move from rest at `from` to rest at `to`, starting at `start_time`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Move {
    /// Start time \[s\].
    pub start_time: f64,
    /// Start position \[m\].
    pub from: f64,
    /// Target position \[m\].
    pub to: f64,
    /// Duration \[s\] (0: a step).
    pub duration: f64,
    /// Segment durations of the profile (trapezoid: accelerate, cruise, decelerate; double
    /// S: the 7 of Biagiotti and Melchiorri 3.4), for the tests and the documentation.
    pub segment_durations: [f64; 7],
    segments: [Segment; 7],
    n: usize,
}

/// Moves shorter than this \[m\] (a picometre, far below any encoder's resolution) are steps.
pub const MIN_MOVE: f64 = 1e-12;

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
        // A move below MIN_MOVE is taken as a step: its segments would last ~(h/j)^(1/3) or
        // less, down to where time rounds (a set point equal to the start position up to
        // rounding, 5e-47 m, planned 1e-17 s segments that no step could resolve).
        if h < MIN_MOVE || kind == ProfileType::Step {
            return m;
        }
        let (v, a, j) = (lim.speed, lim.acceleration, lim.jerk);
        // (duration, acceleration set at the segment's start or None: continued, jerk)
        let spec: Vec<(f64, Option<f64>, f64)> = match kind {
            ProfileType::Step => unreachable!(),
            ProfileType::Trapezoidal => {
                // Biagiotti and Melchiorri ch. 3, trapezoidal profile: v_max reached when
                // h >= v^2 / a (T_a = v / a), else triangular (T_a = sqrt(h / a)).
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

    /// End time \[s\].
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
        let tau = t - self.start_time;
        if tau < 0.0 {
            return Reference {
                position: self.from,
                ..Reference::default()
            };
        }
        if t >= self.end_time() || self.n == 0 {
            return Reference {
                position: self.to,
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
    // Case 1, v_max reached: a_max reached when v_max j_max >= a_max^2.
    let (tj, ta) = if v * j < a * a {
        let tj = (v / j).sqrt();
        (tj, 2.0 * tj)
    } else {
        (a / j, a / j + v / a)
    };
    // T_v = h / v_max - T_a / 2 - T_d / 2 with T_d = T_a.
    let tv = h / v - ta;
    if tv > 0.0 {
        return (tj, ta, tv);
    }
    // Case 2, v_max not reached: T_v = 0, h = a (T_a - T_j) T_a solved for T_a.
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
    /// Load position at motor angle 0 \[m\] (encoder feedback).
    pub position_offset: f64,
    /// Load travel per motor revolution \[m\].
    pub lead: f64,
    /// Profile generator.
    pub profile: ProfileType,
    /// Limits of the profile.
    pub limits: Limits,
    /// Position loop gain Kv \[1/s\].
    pub kv: f64,
    /// Velocity feedforward share \[-\].
    pub velocity_feedforward: f64,
    /// Speed command limit \[rad/s\].
    pub speed_limit: f64,
    /// Speed PI proportional gain Kp \[N m s/rad\].
    pub kp: f64,
    /// Integral time Ti \[s\].
    pub integral_time: f64,
    /// Back-calculation time constant Tt \[s\].
    pub tracking_time: f64,
    /// Acceleration feedforward inertia \[kg m2\].
    pub feedforward_inertia: f64,
    /// Constant torque feedforward \[N m\].
    pub feedforward_torque: f64,
    /// Torque command limit \[N m\].
    pub torque_limit: f64,
    /// Sampling period \[s\] (0: continuous).
    pub sampling_period: f64,
}

/// The measured inputs and the setpoint (held over a communication step).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Inputs {
    /// Position setpoint \[m\].
    pub setpoint: f64,
    /// Linear scale \[m\].
    pub position: f64,
    /// Motor angle \[rad\].
    pub motor_angle: f64,
    /// Motor speed \[rad/s\].
    pub speed: f64,
}

/// What the loops put out at one evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LoopOutput {
    /// Reference minus fed-back position \[m\].
    pub tracking_error: f64,
    /// Speed command, limited \[rad/s\].
    pub speed_command: f64,
    /// Speed command minus measured speed \[rad/s\].
    pub speed_error: f64,
    /// Unlimited torque command u \[N m\].
    pub torque_unlimited: f64,
    /// Torque command, limited \[N m\].
    pub torque_command: f64,
    /// |u| above the limit.
    pub saturated: bool,
}

impl Parameters {
    /// Motor angle per load travel, 2 pi / lead \[rad/m\].
    fn k(&self) -> f64 {
        TAU / self.lead
    }

    /// The fed-back position \[m\].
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

    /// dI/dt of the back-calculation PI (Astrom and Hagglund, integrator windup).
    pub fn integral_rate(&self, o: &LoopOutput) -> f64 {
        self.kp / self.integral_time * o.speed_error
            + (o.torque_command - o.torque_unlimited) / self.tracking_time
    }
}

/// Capacity of a move list (the FMU's `setpoint.time` and `setpoint.position` arrays).
pub const MAX_MOVES: usize = 8;

/// A set point given as a list of moves: from `times[k]` on the set point is `positions[k]`
/// (the last time reached wins). Before the first time the axis holds where it stands (the
/// controller's current target). A scenario then needs no set-point signal from outside: what
/// an SSP engine that drives no system input can run.
#[derive(Clone, Debug, PartialEq)]
pub struct MoveList {
    times: Vec<f64>,
    positions: Vec<f64>,
}

impl MoveList {
    /// The list of the moves (times\[k\], positions\[k\]): at most [`MAX_MOVES`], as many
    /// times as positions, finite, the times increasing strictly.
    pub fn new(times: &[f64], positions: &[f64]) -> Result<MoveList, String> {
        if times.len() > MAX_MOVES || times.len() != positions.len() {
            return Err(format!(
                "a move list takes 0 to {MAX_MOVES} moves with one time and one position each ({} times, {} positions given)",
                times.len(),
                positions.len()
            ));
        }
        if !times.iter().chain(positions).all(|x| x.is_finite()) {
            return Err("the move times and positions must be finite".into());
        }
        if let Some(k) = (1..times.len()).find(|&k| times[k] <= times[k - 1]) {
            return Err(format!(
                "the move times must increase strictly: time[{}] = {} s is not after time[{k}] = {} s",
                k + 1,
                times[k],
                times[k - 1]
            ));
        }
        Ok(MoveList {
            times: times.to_vec(),
            positions: positions.to_vec(),
        })
    }

    /// The set point \[m\] at `t` \[s\]: the position of the last move whose time is at or
    /// before `t`, `hold` before the first.
    pub fn setpoint(&self, t: f64, hold: f64) -> f64 {
        match self.times.iter().rposition(|&tk| tk <= t) {
            Some(k) => self.positions[k],
            None => hold,
        }
    }

    /// The move times strictly between `t` and `t_end` \[s\], in order.
    pub fn times_within(&self, t: f64, t_end: f64) -> impl Iterator<Item = f64> + '_ {
        self.times
            .iter()
            .copied()
            .filter(move |&tk| t < tk && tk < t_end)
    }
}

/// The controller: its integrator, its move and, sampled, its held outputs.
#[derive(Clone, Debug)]
pub struct Controller {
    /// Parameters (fixed over a run).
    pub params: Parameters,
    /// Time and the speed PI integrator \[N m\] (the state vector), with the integrator.
    traj: Trajectory,
    /// Start time \[s\] (the sampling grid's origin).
    pub start_time: f64,
    /// Current (or last) move.
    pub plan: Move,
    /// Index of the next sample not taken yet (sampled mode).
    pub next_sample: u64,
    /// Outputs of the last sample taken (sampled mode).
    pub held: LoopOutput,
}

/// A controller's saved state: the trajectory; the start time and the move's start time and
/// ends; the outputs of the last sample; the next sample's index.
type Saved = (Trajectory, [f64; 4], LoopOutput, u64);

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

/// The continuous integrator's settings: [`TOLERANCE`], [`MAX_STEPS`], no largest step, no
/// step floor but where the time rounds, no wall-clock limit.
const SETTINGS: Settings = Settings {
    relative_tolerance: TOLERANCE,
    max_step: f64::INFINITY,
    fixed_step: 0.0,
    min_step: 0.0,
    max_steps: MAX_STEPS,
    max_wall_time: 0.0,
};
/// Work limit of one sampled step (samples).
const MAX_SAMPLES: u64 = 10_000_000;

impl Controller {
    /// At rest at the fed-back position of `inp`, integrator 0, at `start_time`.
    pub fn new(params: Parameters, start_time: f64, inp: &Inputs) -> Controller {
        let x = params.feedback(inp);
        let mut traj = Trajectory::new(1, Method::Dopri5, SETTINGS);
        traj.restart(start_time);
        Controller {
            params,
            traj,
            start_time,
            plan: Move::rest(x, start_time),
            next_sample: 0,
            held: LoopOutput::default(),
        }
    }

    /// Current time \[s\].
    pub fn time(&self) -> f64 {
        self.traj.time()
    }

    /// Speed PI integrator \[N m\].
    pub fn integral(&self) -> f64 {
        self.traj.state()[0]
    }

    /// The move at the current time with setpoint `setpoint`: the current one while it runs
    /// or when the setpoint is its target, else a new one from its target, starting now.
    pub fn move_for(&self, setpoint: f64) -> Move {
        if self.time() >= self.plan.end_time() && setpoint != self.plan.to {
            Move::plan(
                self.params.profile,
                &self.params.limits,
                self.plan.to,
                setpoint,
                self.time(),
            )
        } else {
            self.plan
        }
    }

    /// Time of sample k \[s\].
    fn sample_time(&self, k: u64) -> f64 {
        self.start_time + k as f64 * self.params.sampling_period
    }

    /// A sample within this of a time is at that time \[s\].
    fn sample_tolerance(&self) -> f64 {
        1e-9 * self.params.sampling_period.max(self.time().abs() * 1e-6)
    }

    /// Whether a sample not taken yet falls on the current time (sampled mode).
    pub fn sample_pending(&self) -> bool {
        self.params.sampling_period > 0.0
            && (self.sample_time(self.next_sample) - self.time()).abs() <= self.sample_tolerance()
    }

    /// The references and the loop outputs at the current time with inputs `inp`, without
    /// changing the state: continuous, the law with the current integrator; sampled, the
    /// sample at this instant if one is due, else the held outputs.
    pub fn outputs(&self, inp: &Inputs) -> (Reference, LoopOutput, Move) {
        let m = self.move_for(inp.setpoint);
        let r = m.at(self.time());
        let o = if self.params.sampling_period == 0.0 || self.sample_pending() {
            self.params.law(&r, inp, self.integral())
        } else {
            self.held
        };
        (r, o, m)
    }

    /// Advances to `t_end` with the inputs `inp` held. On failure (continuous mode only: the
    /// integrator gave up) the state is that at the failure's last good time.
    pub fn step(&mut self, inp: &Inputs, t_end: f64) -> Result<(), StepFailure> {
        let t = self.time();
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
            // Refused before any work: a step that would take more than MAX_SAMPLES samples.
            let n = ((t_end - t) / self.params.sampling_period).ceil();
            if n.is_nan() || n > MAX_SAMPLES as f64 {
                return Err(StepFailure {
                    last_good_time: t,
                    substeps_done: 0,
                    cause: FailureCause::WorkLimit {
                        steps: if n.is_finite() { n as u64 } else { u64::MAX },
                        rhs_evaluations: 0,
                        limit: MAX_SAMPLES,
                        h: self.params.sampling_period,
                    },
                });
            }
            loop {
                let tk = self.sample_time(self.next_sample);
                if tk >= t_end - tol {
                    break;
                }
                let o = self
                    .params
                    .law(&sys.reference(tk), inp, self.traj.state()[0]);
                self.traj.state_mut()[0] +=
                    self.params.sampling_period * self.params.integral_rate(&o);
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
            // DOPRI5 accepts no step with a non-finite value (its error norm is infinite
            // then): the integrator stays finite, or the call fails with the last good state.
            for &t1 in &cuts {
                self.traj.advance(&sys, t1, &mut |_, _| {})?;
            }
        }
        self.traj.jump_to(t_end);
        if let Some(n) = next {
            if t_end >= n.start_time {
                self.plan = n;
            }
        }
        Ok(())
    }

    /// The set point at the current time: the input's, or with a move list the list's (the
    /// current target before its first move).
    pub fn setpoint(&self, inp: &Inputs, moves: Option<&MoveList>) -> f64 {
        moves.map_or(inp.setpoint, |m| m.setpoint(self.time(), self.plan.to))
    }

    /// Advances to `t_end` with the measured inputs of `inp` held and the set point of
    /// `moves`: the step is split at each move time within it, so a move starts at its time
    /// exactly whatever the communication points (an engine's clock in integer nanoseconds
    /// and one that accumulates t + h start it at the same instant).
    pub fn step_moves(
        &mut self,
        inp: &Inputs,
        moves: &MoveList,
        t_end: f64,
    ) -> Result<(), StepFailure> {
        let cuts: Vec<f64> = moves.times_within(self.time(), t_end).collect();
        for t1 in cuts.into_iter().chain(std::iter::once(t_end)) {
            let held = Inputs {
                setpoint: self.setpoint(inp, Some(moves)),
                ..*inp
            };
            self.step(&held, t1)?;
        }
        Ok(())
    }

    /// Appends the state (the codec's format): the trajectory (time, integrator and the step
    /// control), the start time, the move's start and ends, the sampling state. The move's
    /// profile is planned again from its ends at a restore.
    pub fn save(&self, out: &mut Vec<u8>) {
        let m = &self.plan;
        // The layout of `Saved` (a reference encodes as its value).
        let saved = (
            &self.traj,
            [self.start_time, m.start_time, m.from, m.to],
            &self.held,
            self.next_sample,
        );
        codec::put(out, &saved);
    }

    /// A state written by [`Controller::save`], with the run's parameters (the move is
    /// planned again from its ends: the same arithmetic, the same bits), checked: the
    /// trajectory's dimension and step control, finite values.
    pub fn load(params: Parameters, bytes: &mut &[u8]) -> Result<Controller, String> {
        let (saved, times, held, next_sample): Saved = codec::take(bytes)?;
        let mut traj = Trajectory::new(1, Method::Dopri5, SETTINGS);
        traj.restore(saved)?;
        let h = &held;
        let values = [
            h.tracking_error,
            h.speed_command,
            h.speed_error,
            h.torque_unlimited,
            h.torque_command,
        ];
        if !times.iter().chain(&values).all(|x| x.is_finite()) {
            return Err("controller state holds invalid values".into());
        }
        let [start_time, m_start, from, to] = times;
        let plan = if from == to {
            Move::rest(to, m_start)
        } else {
            Move::plan(params.profile, &params.limits, from, to, m_start)
        };
        Ok(Controller {
            params,
            traj,
            start_time,
            plan,
            next_sample,
            held,
        })
    }

    /// Counters of the continuous integrator.
    pub fn counters(&self) -> crate::ode::Counters {
        self.traj.counters().0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIM: Limits = Limits {
        speed: 0.09,
        acceleration: 3.0,
        jerk: 300.0,
    };

    /// The FMU's defaults, from the tuning rule: J = 1.4e-3 kg m2, w_s = 2 pi 100 rad/s.
    fn defaults() -> Parameters {
        let ws = TAU * 100.0;
        Parameters {
            source: FeedbackSource::Encoder,
            position_offset: 0.0,
            lead: 4.5e-3,
            profile: ProfileType::DoubleS,
            limits: LIM,
            kv: ws / 4.0,
            velocity_feedforward: 1.0,
            speed_limit: 1.2 * 1200.0 * TAU / 60.0,
            kp: 1.4e-3 * ws,
            integral_time: 4.0 / ws,
            tracking_time: 4.0 / ws,
            feedforward_inertia: 1.4e-3,
            feedforward_torque: 0.0,
            torque_limit: 50.0,
            sampling_period: 0.0,
        }
    }

    fn close(a: f64, b: f64, tol: f64, what: &str) {
        assert!(
            (a - b).abs() <= tol,
            "{what}: {a} against {b} (tolerance {tol})"
        );
    }

    /// Simpson's rule of f over [a, b] in n (even) intervals: an integration apart from the
    /// profile's own polynomials.
    fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        let h = (b - a) / n as f64;
        let mut s = f(a) + f(b);
        for i in 1..n {
            s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * h / 3.0
    }

    /// The checks every move passes: limits kept, position and velocity continuous (and the
    /// acceleration for a double S) across every segment boundary, the velocity integrating
    /// to the displacement segment by segment (Simpson, exact for the cubic position), the
    /// target exact from the end on.
    fn check_move(m: &Move, lim: &Limits, kind: ProfileType) {
        let n = 4000;
        for i in 0..=n {
            let r = m.at(m.start_time + m.duration * i as f64 / n as f64);
            assert!(r.velocity.abs() <= lim.speed * (1.0 + 1e-12), "{r:?}");
            assert!(
                r.acceleration.abs() <= lim.acceleration * (1.0 + 1e-12),
                "{r:?}"
            );
            if kind == ProfileType::DoubleS {
                assert!(r.jerk.abs() <= lim.jerk * (1.0 + 1e-12), "{r:?}");
            }
        }
        let mut bounds: Vec<f64> = vec![m.start_time];
        let mut t = m.start_time;
        for d in m.segment_durations {
            t += d;
            bounds.push(t);
        }
        let eps = 1e-9;
        for &b in &bounds {
            let (l, r) = (m.at(b - eps), m.at(b + eps));
            close(
                l.position,
                r.position,
                2.0 * eps * lim.speed + 1e-15,
                "position jump",
            );
            close(
                l.velocity,
                r.velocity,
                2.0 * eps * lim.acceleration + 1e-15,
                "velocity jump",
            );
            if kind == ProfileType::DoubleS {
                close(
                    l.acceleration,
                    r.acceleration,
                    2.0 * eps * lim.jerk + 1e-12,
                    "acceleration jump",
                );
            }
        }
        for w in bounds.windows(2) {
            if w[1] > w[0] {
                let ds = m.at(w[1] - 1e-13).position - m.at(w[0]).position;
                let iv = simpson(|t| m.at(t).velocity, w[0], w[1] - 1e-13, 8);
                close(ds, iv, 1e-13, "integral of the velocity over a segment");
                let dv = m.at(w[1] - 1e-13).velocity - m.at(w[0]).velocity;
                let ia = simpson(|t| m.at(t).acceleration, w[0], w[1] - 1e-13, 8);
                close(dv, ia, 1e-11, "integral of the acceleration over a segment");
            }
        }
        let end = m.at(m.end_time());
        assert_eq!(end.position, m.to);
        assert_eq!((end.velocity, end.acceleration), (0.0, 0.0));
        assert_eq!(m.at(m.end_time() + 1.0).position, m.to);
        close(
            m.at(m.end_time() - 1e-9).position,
            m.to,
            1e-12,
            "approach of the target",
        );
        assert_eq!(m.at(m.start_time - 1.0).position, m.from);
    }

    #[test]
    fn double_s_10_mm_move_matches_the_segment_times_and_positions_by_hand() {
        let m = Move::plan(ProfileType::DoubleS, &LIM, 0.0, 0.01, 0.1);
        // By hand: v j = 27 >= a^2 = 9: a_max reached, T_j = a/j = 10 ms, T_a = T_j + v/a =
        // 40 ms; cruise T_v = h/v - T_a = 111.11 - 40 = 71.11 ms; T = h/v + v/a + a/j.
        let (tj, ta, tv) = (0.01, 0.04, 0.01 / 0.09 - 0.04);
        close(m.duration, 0.01 / 0.09 + 0.03 + 0.01, 1e-15, "move time");
        close(m.duration, 0.151_111_111_111_111, 1e-14, "move time");
        let want = [tj, ta - 2.0 * tj, tj, tv, tj, ta - 2.0 * tj, tj];
        for (d, w) in m.segment_durations.iter().zip(want) {
            close(*d, w, 1e-15, "segment duration");
        }
        // At T_j: s = j T_j^3 / 6 = 50 um, v = j T_j^2 / 2 = 15 mm/s, a = a_max.
        let r = m.at(0.1 + tj);
        close(r.position, 5e-5, 1e-15, "s(T_j)");
        close(r.velocity, 0.015, 1e-15, "v(T_j)");
        close(r.acceleration, 3.0, 1e-12, "a(T_j)");
        // End of the acceleration: v_max, s = v T_a / 2 = 1.8 mm; end of the cruise: 8.2 mm.
        let r = m.at(0.1 + ta);
        close(r.position, 1.8e-3, 1e-15, "s(T_a)");
        close(r.velocity, 0.09, 1e-15, "v(T_a)");
        close(m.at(0.1 + ta + tv).position, 8.2e-3, 1e-15, "s(T_a + T_v)");
        // Half way: half the distance (the profile is antisymmetric about its middle).
        close(m.at(0.1 + m.duration / 2.0).position, 5e-3, 1e-15, "s(T/2)");
        check_move(&m, &LIM, ProfileType::DoubleS);
    }

    #[test]
    fn double_s_degenerate_cases_by_hand() {
        // v_max not reached, a_max reached (h = 2 mm): T_v = 0 and h = a (T_a - T_j) T_a,
        // T_a = (T_j + sqrt(T_j^2 + 4 h / a)) / 2 with T_j = a / j = 10 ms.
        let h = 2e-3;
        let m = Move::plan(ProfileType::DoubleS, &LIM, 0.0, h, 0.0);
        let ta = (0.01 + (1e-4f64 + 4.0 * h / 3.0).sqrt()) / 2.0;
        close(m.duration, 2.0 * ta, 1e-15, "move time, v_max not reached");
        close(m.at(ta).velocity, 3.0 * (ta - 0.01), 1e-15, "peak velocity");
        assert!(m.at(ta).velocity < 0.09);
        check_move(&m, &LIM, ProfileType::DoubleS);
        // Neither reached (h = 0.1 mm): h = 2 j T_j^3, T = 4 T_j, peak acceleration j T_j.
        let h = 1e-4;
        let m = Move::plan(ProfileType::DoubleS, &LIM, 0.0, h, 0.0);
        let tj = (h / 600.0).cbrt();
        close(
            m.duration,
            4.0 * tj,
            1e-15,
            "move time, neither limit reached",
        );
        close(
            m.at(tj).acceleration,
            300.0 * tj,
            1e-12,
            "peak acceleration",
        );
        assert!(300.0 * tj < 3.0);
        check_move(&m, &LIM, ProfileType::DoubleS);
        // v_max reached but not a_max (v = 20 mm/s: v j = 6 < a^2): T_j = sqrt(v / j),
        // T_a = 2 T_j, T = h / v + T_a, peak acceleration sqrt(v j).
        let lim = Limits { speed: 0.02, ..LIM };
        let m = Move::plan(ProfileType::DoubleS, &lim, 0.0, 0.01, 0.0);
        let tj = (0.02f64 / 300.0).sqrt();
        close(
            m.duration,
            0.5 + 2.0 * tj,
            1e-14,
            "move time, a_max not reached",
        );
        close(
            m.at(tj).acceleration,
            6f64.sqrt(),
            1e-12,
            "peak acceleration",
        );
        check_move(&m, &lim, ProfileType::DoubleS);
        // Backwards: the mirror image of the forward move.
        let f = Move::plan(ProfileType::DoubleS, &LIM, 0.0, 0.01, 0.0);
        let b = Move::plan(ProfileType::DoubleS, &LIM, 0.01, 0.0, 0.0);
        for t in [0.005, 0.03, 0.1, 0.15] {
            close(
                b.at(t).position,
                0.01 - f.at(t).position,
                1e-17,
                "mirror position",
            );
            close(b.at(t).velocity, -f.at(t).velocity, 0.0, "mirror velocity");
        }
        check_move(&b, &LIM, ProfileType::DoubleS);
    }

    #[test]
    fn trapezoid_and_triangle_by_hand() {
        // 10 mm: T_a = v / a = 30 ms, T = h / v + v / a = 141.11 ms.
        let m = Move::plan(ProfileType::Trapezoidal, &LIM, 0.0, 0.01, 0.0);
        close(m.duration, 0.01 / 0.09 + 0.03, 1e-15, "trapezoid time");
        close(m.at(0.03).position, 0.09 * 0.03 / 2.0, 1e-16, "s(T_a)");
        close(m.at(0.01).acceleration, 3.0, 0.0, "acceleration");
        close(m.at(0.1).velocity, 0.09, 1e-16, "cruise");
        close(
            m.at(m.duration - 0.01).acceleration,
            -3.0,
            0.0,
            "deceleration",
        );
        check_move(&m, &LIM, ProfileType::Trapezoidal);
        // 1 mm: h a = 3e-3 < v^2: triangular, T_a = sqrt(h / a), peak sqrt(h a).
        let m = Move::plan(ProfileType::Trapezoidal, &LIM, 0.0, 1e-3, 0.0);
        let ta = (1e-3f64 / 3.0).sqrt();
        close(m.duration, 2.0 * ta, 1e-15, "triangle time");
        close(m.at(ta).velocity, (3e-3f64).sqrt(), 1e-15, "triangle peak");
        check_move(&m, &LIM, ProfileType::Trapezoidal);
        // No profile: the setpoint at once.
        let m = Move::plan(ProfileType::Step, &LIM, 0.0, 1e-3, 0.2);
        assert_eq!(m.duration, 0.0);
        assert_eq!(m.at(0.2).position, 1e-3);
        assert_eq!(m.at(0.1).position, 0.0);
    }

    /// A controller run in steps of `h` to `t_end`, returning the outputs after each step.
    fn run(p: Parameters, inp: Inputs, h: f64, t_end: f64) -> Vec<(f64, LoopOutput, f64)> {
        let mut c = Controller::new(
            p,
            0.0,
            &Inputs {
                setpoint: 0.0,
                ..inp
            },
        );
        let mut out = vec![];
        let n = (t_end / h).round() as usize;
        for i in 1..=n {
            c.step(&inp, i as f64 * h).unwrap();
            out.push((c.time(), c.outputs(&inp).1, c.integral()));
        }
        out
    }

    #[test]
    fn with_constant_inputs_the_integral_grows_at_kp_over_ti_times_the_speed_error() {
        // No profile, a 1 um error held, motor at 0.1 rad/s: by hand the speed command is
        // k Kv e = (2 pi / 4.5 mm) 157.08 / s 1 um = 0.219325 rad/s, the error 0.119325 rad/s,
        // the integral rate Kp / Ti e_w = 138.17 / s x 0.119325 = 16.487 N m / s.
        let p = Parameters {
            profile: ProfileType::Step,
            ..defaults()
        };
        let inp = Inputs {
            setpoint: 1e-6,
            speed: 0.1,
            ..Inputs::default()
        };
        let w_c = TAU / 4.5e-3 * (TAU * 100.0 / 4.0) * 1e-6;
        let e_w = w_c - 0.1;
        let rate = (1.4e-3 * TAU * 100.0) / (4.0 / (TAU * 100.0)) * e_w;
        close(rate, 16.487, 1e-3, "rate by hand");
        for (t, o, i) in run(p, inp, 7e-3, 0.21) {
            close(i, rate * t, 1e-12 * (1.0 + rate * t), "integral");
            close(o.speed_error, e_w, 1e-15, "speed error");
            close(
                o.torque_command,
                1.4e-3 * TAU * 100.0 * e_w + rate * t,
                1e-11,
                "torque",
            );
            assert!(!o.saturated);
        }
        // Sampled at 1 ms: forward Euler of a constant is exact, I = k T_s rate after k
        // samples; a communication point on a sample shows that sample's torque.
        let ps = Parameters {
            sampling_period: 1e-3,
            ..p
        };
        for (t, o, i) in run(ps, inp, 1e-3, 0.05) {
            let k = (t / 1e-3).round();
            // Samples 0 .. k-1 taken; sample k, due at t, shows with the current integral.
            close(i, rate * 1e-3 * k, 1e-12, "sampled integral");
            close(
                o.torque_command,
                1.4e-3 * TAU * 100.0 * e_w + rate * 1e-3 * k,
                1e-12,
                "sampled torque",
            );
        }
    }

    #[test]
    fn the_continuous_integral_is_the_quadrature_of_the_speed_error_over_the_profile() {
        // A 5 um trapezoid (triangular: T_a = sqrt(h / a) = 1.29 ms) with the motor at rest and
        // unsaturated: I(t) = Ki int_0^t e_w(s) ds with e_w = k (Kv x_r + v_r), by Simpson's
        // rule on each profile segment (exact for its quadratic), apart from the integrator.
        // The communication points (every 1 ms) fall inside segments; the acceleration
        // feedforward jumps at the boundaries.
        let p = Parameters {
            profile: ProfileType::Trapezoidal,
            ..defaults()
        };
        let inp = Inputs {
            setpoint: 5e-6,
            ..Inputs::default()
        };
        let m = Move::plan(ProfileType::Trapezoidal, &LIM, 0.0, 5e-6, 0.0);
        let k = TAU / 4.5e-3;
        let e_w = |s: f64| {
            let r = m.at(s);
            k * (p.kv * r.position + r.velocity)
        };
        let mut cuts = vec![0.0];
        for d in m.segment_durations.iter().filter(|d| **d > 0.0) {
            cuts.push(cuts.last().unwrap() + d);
        }
        let ki = p.kp / p.integral_time;
        for (t, o, i) in run(p, inp, 1e-3, 0.006) {
            let mut q = 0.0;
            let mut a = 0.0;
            for &b in cuts.iter().skip(1).chain(std::iter::once(&f64::INFINITY)) {
                let b = b.min(t);
                if b > a {
                    q += simpson(e_w, a, b, 2);
                }
                a = b;
            }
            close(i, ki * q, 1e-9 * (ki * q).abs().max(1e-3), "integral");
            assert!(!o.saturated);
        }
    }

    #[test]
    fn the_torque_limit_holds_and_the_back_calculation_bounds_the_integrator() {
        // 10 mm error, no profile, motor at rest: the speed command sits at its limit w_max,
        // the torque at its limit, and dI/dt = Ki w_max + (T_max - Kp w_max - I) / Tt, so
        // I(t) = I* (1 - exp(-t / Tt)) with I* = T_max - Kp w_max + Tt Ki w_max = T_max for
        // Tt = Ti.
        let p = Parameters {
            profile: ProfileType::Step,
            ..defaults()
        };
        let inp = Inputs {
            setpoint: 0.01,
            ..Inputs::default()
        };
        let tt = p.tracking_time;
        for (t, o, i) in run(p, inp, 1e-3, 0.1) {
            assert_eq!(o.torque_command, 50.0);
            assert!(o.saturated);
            assert_eq!(o.speed_command, p.speed_limit);
            close(
                i,
                50.0 * (1.0 - (-t / tt).exp()),
                1e-8,
                "integral while saturated",
            );
            assert!(i <= 50.0);
        }
        // Recovery: from I = 50 N m (0.1 s of saturation, 16 Tt: within 6e-6 of 50) the motor
        // now overshoots at 10 rad/s with the error gone: u = -Kp 10 + I, I falling at
        // Ki 10 = 1381.7 N m/s, so the torque reverses after (50 - 8.796) / 1381.7 = 29.8 ms.
        // (Without anti-windup I would be Ki w_max 0.1 s = 2084 N m: 1.5 s to reverse.)
        let mut c = Controller::new(p, 0.0, &Inputs::default());
        c.step(&inp, 0.1).unwrap();
        let rec = Inputs {
            setpoint: 0.01,
            motor_angle: 0.01 * TAU / 4.5e-3,
            speed: 10.0,
            ..Inputs::default()
        };
        let ki = p.kp / p.integral_time;
        let t_rev = (c.integral() - p.kp * 10.0) / (ki * 10.0);
        close(t_rev, 0.0298, 1e-4, "reversal time by hand");
        let mut reversed = None;
        for k in 1..=40 {
            let t = 0.1 + k as f64 * 1e-3;
            c.step(&rec, t).unwrap();
            let o = c.outputs(&rec).1;
            if t - 0.1 < t_rev {
                assert!(!o.saturated, "{o:?} at {t}, integral {}", c.integral());
            }
            if reversed.is_none() && o.torque_command < 0.0 {
                reversed = Some(t - 0.1);
            }
        }
        let r = reversed.expect("the torque reverses");
        assert!(
            (r - t_rev).abs() <= 1e-3,
            "reversed after {r} s, by hand {t_rev} s"
        );
    }

    #[test]
    fn sampled_outputs_change_only_on_the_sampling_grid() {
        // A running double-S move of 2 um, the motor at 0.01 rad/s: the torque changes at every
        // sample (the integral grows, unsaturated); with samples every 0.7 ms and communication steps of 0.25 ms, the output may
        // change only across a step holding a sample time k T_s.
        let p = Parameters {
            sampling_period: 7e-4,
            ..defaults()
        };
        let inp = Inputs {
            setpoint: 2e-6,
            speed: 0.01,
            ..Inputs::default()
        };
        let mut c = Controller::new(p, 0.0, &Inputs::default());
        let mut last = c.outputs(&inp).1.torque_command;
        let mut changes = 0;
        for k in 1..=200 {
            let (t0, t1) = ((k - 1) as f64 * 2.5e-4, k as f64 * 2.5e-4);
            c.step(&inp, t1).unwrap();
            let o = c.outputs(&inp).1.torque_command;
            // Samples in (t0, t1]: those the step holds (the one at t1 shows already).
            let holds = (t0 / 7e-4 + 1e-9).floor() != (t1 / 7e-4 + 1e-9).floor();
            if o != last {
                assert!(
                    holds,
                    "torque changed across [{t0}, {t1}] with no sample in it"
                );
                changes += 1;
            }
            last = o;
        }
        // 50 ms / 0.7 ms: 71 samples after the first, each changing the torque.
        assert_eq!(changes, 71);
        // The held value is that of the last sample, t_71 = 49.7 ms: the recurrence
        // I_k+1 = I_k + T_s dI/dt(t_k) run apart from the controller over the same samples.
        let m = Move::plan(ProfileType::DoubleS, &LIM, 0.0, 2e-6, 0.0);
        let mut i = 0.0;
        let mut u = 0.0;
        for k in 0..=71 {
            let o = p.law(&m.at(k as f64 * 7e-4), &inp, i);
            i += 7e-4 * p.integral_rate(&o);
            u = o.torque_command;
            assert!(!o.saturated);
        }
        assert_eq!(
            last, u,
            "held torque against the recurrence at the last sample"
        );
        close(c.integral(), i, 0.0, "integral after the last sample");
    }

    #[test]
    fn a_sampled_step_over_the_sample_limit_is_refused_before_any_work() {
        let p = Parameters {
            sampling_period: 1e-6,
            ..defaults()
        };
        let mut c = Controller::new(p, 0.0, &Inputs::default());
        let e = c.step(&Inputs::default(), 100.0).unwrap_err();
        assert!(matches!(
            e.cause,
            FailureCause::WorkLimit {
                limit: MAX_SAMPLES,
                ..
            }
        ));
        assert_eq!((c.time(), c.next_sample, c.integral()), (0.0, 0, 0.0));
        c.step(&Inputs::default(), 1e-3).unwrap();
        assert_eq!(c.next_sample, 1000);
    }

    /// A set point off the start position by rounding only (the screw's load position at its
    /// start, 5e-47 m, fed back through the linear scale) is a step, not a move of 1e-17 s
    /// segments that no integrator step resolves: the controller steps on, and a real move
    /// after it is planned as usual.
    #[test]
    fn a_setpoint_off_by_rounding_is_a_step_and_the_loop_runs_on() {
        let p = Parameters {
            source: FeedbackSource::Scale,
            ..defaults()
        };
        let inp = Inputs {
            setpoint: 5e-47,
            position: 0.0,
            motor_angle: 0.0,
            speed: 0.0,
        };
        let mut c = Controller::new(p, 0.0, &inp);
        let tiny = Move::plan(ProfileType::DoubleS, &LIM, 0.0, 5e-47, 0.0);
        assert_eq!(tiny.end_time(), 0.0, "a rounding-size move takes no time");
        for i in 1..=100 {
            c.step(&inp, i as f64 * 1e-4)
                .expect("a step after a rounding-size set point");
        }
        let real = Move::plan(ProfileType::DoubleS, &LIM, 0.0, 0.01, 0.0);
        close(
            real.end_time(),
            0.01 / 0.09 + 0.09 / 3.0 + 3.0 / 300.0,
            1e-12,
            "10 mm move time",
        );
    }

    #[test]
    fn a_setpoint_changed_during_a_move_is_queued_after_it() {
        let p = defaults();
        let inp0 = Inputs::default();
        let mut c = Controller::new(p, 0.0, &inp0);
        let go = Inputs {
            setpoint: 0.01,
            ..inp0
        };
        c.step(&go, 0.05).unwrap();
        let back = Inputs {
            setpoint: -0.002,
            ..inp0
        };
        // The running move keeps its target and its end time (0.151111 s).
        let (_, _, m) = c.outputs(&back);
        assert_eq!((m.to, m.start_time), (0.01, 0.0));
        let t_end = m.end_time();
        c.step(&back, 0.3).unwrap();
        let (r, _, m) = c.outputs(&back);
        assert_eq!((m.from, m.to, m.start_time), (0.01, -0.002, t_end));
        // The move back: 12 mm double S, started at the end of the first.
        let want = Move::plan(ProfileType::DoubleS, &LIM, 0.01, -0.002, t_end);
        assert_eq!(r, want.at(0.3));
        close(
            m.duration,
            0.012 / 0.09 + 0.03 + 0.01,
            1e-15,
            "second move time",
        );
    }

    #[test]
    fn a_move_list_is_checked_and_gives_the_last_target_reached() {
        let m = MoveList::new(&[0.1, 0.3], &[0.01, -0.002]).unwrap();
        assert_eq!(m.setpoint(0.0, 7e-3), 7e-3);
        assert_eq!(m.setpoint(0.1, 7e-3), 0.01);
        assert_eq!(m.setpoint(0.2999, 7e-3), 0.01);
        assert_eq!(m.setpoint(0.5, 7e-3), -0.002);
        assert_eq!(m.times_within(0.1, 0.31).collect::<Vec<_>>(), vec![0.3]);
        assert_eq!(m.times_within(0.05, 0.1).count(), 0);
        for (t, x, says) in [
            (vec![0.1, 0.1], vec![0.0, 0.0], "increase strictly"),
            (vec![0.1], vec![0.0, 0.0], "one time and one position"),
            (vec![f64::NAN], vec![0.0], "finite"),
            (vec![0.0; 9], vec![0.0; 9], "0 to 8 moves"),
        ] {
            let e = MoveList::new(&t, &x).unwrap_err();
            assert!(e.contains(says), "{t:?}: {e}");
        }
    }

    /// A move of the list starts at its time exactly, inside a communication step or on its
    /// end, whether the communication points accumulate t + h (0.1 s reached as
    /// 0.09999999999999937 + h) or are exact multiples; before it the axis holds.
    #[test]
    fn a_move_of_the_list_starts_at_its_time_whatever_the_clock() {
        let list = MoveList::new(&[0.1, 0.12], &[0.01, 0.0]).unwrap();
        let inp = Inputs {
            setpoint: 0.5, // ignored with a move list
            ..Inputs::default()
        };
        let mut plans = Vec::new();
        for exact in [false, true] {
            let mut c = Controller::new(defaults(), 0.0, &inp);
            let mut t = 0.0;
            for k in 1..=3000 {
                let t1 = if exact { k as f64 / 10_000.0 } else { t + 1e-4 };
                if t1 <= 0.1 {
                    // Held at the initial position up to the move's time.
                    assert_eq!((c.plan.from, c.plan.to), (0.0, 0.0));
                }
                c.step_moves(&inp, &list, t1).unwrap();
                t = t1;
            }
            plans.push((c.plan.start_time, c.plan.from, c.plan.to));
        }
        // The second move (back to 0 at 0.12 s) was queued after the first (0.151111 s).
        let t_end = 0.1 + 0.01 / 0.09 + 0.03 + 0.01;
        for p in &plans {
            close(p.0, t_end, 1e-15, "queued move's start");
            assert_eq!((p.1, p.2), (0.01, 0.0));
        }
        // The first move started at 0.1 s exactly in both: its end is the same double.
        assert_eq!(plans[0].0, plans[1].0);
    }
}
