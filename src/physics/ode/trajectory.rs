//! Time, state and solver of a plant: what every simulation owns, whatever its equations.
//! A [`Trajectory`] advances a plant's state from its time to exactly a given end time with
//! the chosen [`Method`], counts the steps, and saves and restores all of it (the solver's
//! step control included, its scratch not). A plant whose equations change character over a
//! run (the quasi-static roller models' dynamic stretches) may carry a second integrator and
//! choose, call by call, which one advances ([`Trajectory::set_second`], [`Stepper`]).

use crate::ode::codec;
use crate::ode::implicit::{Esdirk, FixedImplicit, Tableau};
use crate::ode::{Counters, Dopri5, FailureCause, Integrator, Nominal};
use crate::ode::{OdeSystem, Rk4, Settings, StepFailure};
use serde::{Deserialize, Serialize};

/// The integration method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Method {
    /// Adaptive Dormand-Prince 5(4).
    Dopri5,
    /// Fixed-substep Runge-Kutta 4.
    Rk4,
    /// Adaptive implicit TR-BDF2 (order 2).
    TrBdf2,
    /// Adaptive implicit ESDIRK3(2)4L\[2\]SA (order 3).
    Esdirk3,
    /// Adaptive implicit ESDIRK4(3)6L\[2\]SA (order 4).
    Esdirk4,
    /// Fixed-step implicit TR-BDF2 with a fixed Newton count (real-time profile).
    ImplicitFixed,
}

/// The chosen integrator, whose step control state is part of the simulation state.
#[derive(Clone, Debug, Serialize, Deserialize)]
enum Solver {
    Dopri5(Dopri5),
    Rk4(Rk4),
    /// Adaptive ESDIRK.
    Implicit(Esdirk),
    /// Fixed-step ESDIRK with a fixed Newton count.
    ImplicitFixed(FixedImplicit),
}

/// `$body` with `$s` bound to the chosen integrator, whichever it is.
macro_rules! each {
    ($solver:expr, $s:ident => $body:expr) => {
        match $solver {
            Solver::Dopri5($s) => $body,
            Solver::Rk4($s) => $body,
            Solver::Implicit($s) => $body,
            Solver::ImplicitFixed($s) => $body,
        }
    };
}

impl Solver {
    fn new(method: Method) -> Solver {
        match method {
            Method::Dopri5 => Solver::Dopri5(Dopri5::default()),
            Method::Rk4 => Solver::Rk4(Rk4::default()),
            Method::TrBdf2 => Solver::Implicit(Esdirk::new(Tableau::TrBdf2)),
            Method::Esdirk3 => Solver::Implicit(Esdirk::new(Tableau::Esdirk3)),
            Method::Esdirk4 => Solver::Implicit(Esdirk::new(Tableau::Esdirk4)),
            Method::ImplicitFixed => Solver::ImplicitFixed(FixedImplicit::default()),
        }
    }
}

/// Which of a trajectory's integrators advances a call: the plant's [`Method`] or the second
/// one ([`Trajectory::set_second`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stepper {
    /// The trajectory's method.
    Main,
    /// The second integrator (the main one where there is none).
    Second,
}

/// A piecewise-smooth plant: smooth equations between events, a switch of its discrete
/// state at each ([`Trajectory::advance_switched`]; the gear pair's contact states).
pub(crate) trait Switched {
    /// The equations of the current segment (fixed by the discrete state).
    type Segment<'a>: OdeSystem + Nominal
    where
        Self: 'a;
    /// The current segment's equations.
    fn segment(&self) -> Self::Segment<'_>;
    /// Switching function of the current segment: positive while it holds.
    fn guard(&self, t: f64, y: &[f64]) -> f64;
    /// The discrete state entered at an event at (t, y).
    fn switch(&mut self, t: f64, y: &[f64]);
}

/// The state of a plant over time, with its solver. Saved (serde): the state vector, time,
/// steps, method and the solver's memory; the settings (the plant's, set at every call) and
/// the last call's stability figure are not, [`Trajectory::restore`] keeps the target's.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Trajectory {
    y: Vec<f64>,
    time: f64,
    steps: u64,
    method: Method,
    solver: Solver,
    /// The second integrator and its method, if the plant has one: its step control, memory
    /// and counts are saved with the main one's.
    second: Option<(Method, Solver)>,
    #[serde(skip, default = "not_saved")]
    settings: Settings,
    /// RK4: h |lambda| of the fastest mode at the start of the last call (0: not RK4).
    #[serde(skip)]
    stability: f64,
}

/// The settings of a deserialized [`Trajectory`], never used: [`Trajectory::restore`] keeps
/// the target's (a step of zero size, no steps allowed).
fn not_saved() -> Settings {
    Settings {
        relative_tolerance: 0.0,
        max_step: 0.0,
        fixed_step: 0.0,
        min_step: 0.0,
        max_steps: 0,
        max_wall_time: 0.0,
    }
}

impl Trajectory {
    /// A state of dimension `dim` at time 0, integrated with `method`.
    pub fn new(dim: usize, method: Method, settings: Settings) -> Trajectory {
        Trajectory {
            y: vec![0.0; dim],
            time: 0.0,
            steps: 0,
            method,
            solver: Solver::new(method),
            second: None,
            settings,
            stability: 0.0,
        }
    }

    /// Gives the trajectory a second integrator of `method` (None: takes it away), for the
    /// calls that ask for [`Stepper::Second`]; its control starts afresh.
    pub fn set_second(&mut self, method: Option<Method>) {
        self.second = method.map(|m| (m, Solver::new(m)));
    }

    /// Starts afresh at `t0`: state zero, no steps, the solver's control reset.
    pub fn restart(&mut self, t0: f64) {
        self.time = t0;
        self.steps = 0;
        self.solver = Solver::new(self.method);
        self.set_second(self.second.as_ref().map(|(m, _)| *m));
        self.y.iter_mut().for_each(|x| *x = 0.0);
    }

    /// The state vector.
    pub fn state(&self) -> &[f64] {
        &self.y
    }

    /// The state vector, to set a start state.
    pub fn state_mut(&mut self) -> &mut [f64] {
        &mut self.y
    }

    /// Current time \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The integrator settings.
    pub fn settings(&self) -> Settings {
        self.settings
    }

    /// The integrator settings (a tolerance from the importer, say).
    pub fn set_settings(&mut self, settings: Settings) {
        self.settings = settings;
    }

    /// Advances from the current time to exactly `t_end`, calling `observe(t, y)` after every
    /// accepted step; Ok(false) when `t_end` is not after the current time (time only moves
    /// forward; a NaN end time does nothing). On failure the state is the last good one and
    /// the time is where it was reached.
    pub(crate) fn advance<S: OdeSystem + Nominal>(
        &mut self,
        sys: &S,
        t_end: f64,
        observe: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<bool, StepFailure> {
        self.advance_with(Stepper::Main, sys, t_end, observe)
    }

    /// [`Trajectory::advance`] with the integrator `stepper` names.
    pub(crate) fn advance_with<S: OdeSystem + Nominal>(
        &mut self,
        stepper: Stepper,
        sys: &S,
        t_end: f64,
        observe: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<bool, StepFailure> {
        if t_end.partial_cmp(&self.time) != Some(std::cmp::Ordering::Greater) {
            return Ok(false);
        }
        let settings = self.settings;
        let solver = match (stepper, &mut self.second) {
            (Stepper::Second, Some((_, s))) => s,
            _ => &mut self.solver,
        };
        if let Solver::Rk4(s) = solver {
            // The fixed explicit step against its stability limit at every call (the thread
            // curves stiffen by orders of magnitude over the ramp); 13 evaluations more.
            let fastest = s.fastest_mode(sys, self.time, &self.y);
            let span = t_end - self.time;
            let h = span / Rk4::substeps(span, settings.fixed_step) as f64;
            self.stability = h * fastest;
        }
        let (t0, y) = (self.time, &mut self.y);
        match each!(solver, s => s.advance_to(sys, t0, t_end, y, &settings, observe)) {
            Ok(n) => {
                self.steps += n;
                self.time = t_end;
                Ok(true)
            }
            Err(e) => {
                self.steps += e.substeps_done;
                self.time = e.last_good_time;
                Err(e)
            }
        }
    }

    /// [`Trajectory::advance`] continuing the last call, which returned Ok(true), with the
    /// same equations (the same held inputs): DOPRI5 takes that call's final derivative as
    /// its first stage (first same as last) instead of evaluating it again; the other methods
    /// as [`Trajectory::advance`]. The quasi-static level's segments within one
    /// communication step (simulation.rs, mesh_segments).
    pub(crate) fn advance_continuing<S: OdeSystem + Nominal>(
        &mut self,
        sys: &S,
        t_end: f64,
        observe: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<bool, StepFailure> {
        if let (Solver::Dopri5(s), true) = (&mut self.solver, t_end > self.time) {
            s.continue_last_call();
        }
        self.advance(sys, t_end, observe)
    }

    /// Steps taken since the start (RK4: substeps), rejected steps and right-hand-side
    /// evaluations, and the current step size \[s\] (the fixed-step methods: the substep bound).
    /// Both integrators' counts together where there are two; the step size is the main one's.
    pub fn counters(&self) -> (Counters, f64) {
        let mut c = each!(&self.solver, s => s.control()).counters;
        if let Some((_, second)) = &self.second {
            let d = each!(second, s => s.control()).counters;
            c.rejected += d.rejected;
            c.rhs_evaluations += d.rhs_evaluations;
        }
        c.accepted = self.steps;
        (c, each!(&self.solver, s => s.step_size(&self.settings)))
    }

    /// Advances a piecewise-smooth plant from the current time to exactly `t_end`: segment by
    /// segment, each integrated until its guard turns negative (the event located on the
    /// step's continuous extension, DOPRI5 only), where the plant switches and the next
    /// segment starts. The work limit [`Settings::max_steps`] counts the steps (accepted plus
    /// rejected) and the events of the whole call. Returns the events located. On failure the
    /// state is the last good one and the time is where it was reached.
    pub(crate) fn advance_switched<P: Switched>(
        &mut self,
        plant: &mut P,
        t_end: f64,
    ) -> Result<u64, StepFailure> {
        let settings = self.settings;
        let steps = |s: &Solver| {
            let c = each!(s, s => s.control()).counters;
            c.accepted + c.rejected
        };
        let steps_at_start = steps(&self.solver);
        let mut events = 0u64;
        while self.time < t_end {
            let used = steps(&self.solver) - steps_at_start + events;
            let limited = Settings {
                max_steps: settings.max_steps.saturating_sub(used).max(1),
                ..settings
            };
            let (t0, y) = (self.time, &mut self.y);
            let result = {
                let seg = plant.segment();
                let guard = |t: f64, y: &[f64]| plant.guard(t, y);
                each!(&mut self.solver, s => Integrator::advance_to_event(s, &seg, t0, t_end, y, &limited, &guard))
            };
            match result {
                Ok((reached, event, n)) => {
                    self.steps += n;
                    self.time = reached;
                    if event {
                        plant.switch(reached, &self.y);
                        events += 1;
                        if used >= settings.max_steps {
                            return Err(StepFailure {
                                last_good_time: reached,
                                substeps_done: 0,
                                cause: FailureCause::WorkLimit {
                                    steps: used,
                                    rhs_evaluations: 0,
                                    limit: settings.max_steps,
                                    h: 0.0,
                                },
                            });
                        }
                    }
                }
                Err(e) => {
                    self.steps += e.substeps_done;
                    self.time = e.last_good_time;
                    return Err(e);
                }
            }
        }
        // The end time is assigned, not accumulated.
        self.time = t_end;
        Ok(events)
    }

    /// Moves the time to `t` without integrating, for a plant whose state changes only at
    /// samples (the sampled position controller); time only moves forward.
    pub fn jump_to(&mut self, t: f64) {
        if t > self.time {
            self.time = t;
        }
    }

    /// Appends the trajectory (the codec's format): state, time, steps, method, the solver's
    /// memory.
    pub fn save(&self, out: &mut Vec<u8>) {
        codec::put(out, self);
    }

    /// RK4: h |lambda| of the fastest mode at the start of the last call, against
    /// [`crate::ode::RK4_STABILITY`] (0 for the other methods).
    pub fn stability(&self) -> f64 {
        self.stability
    }

    /// The fixed-step implicit method: the last Newton iteration's largest contraction rate
    /// in the last call, if it was at least 1 in the call before too (persistent: the fixed
    /// count does not converge), else 0; 0 for the other methods.
    pub fn unconverged(&self) -> f64 {
        each!(&self.solver, s => s.unconverged())
    }

    /// Jacobian evaluations and factorizations of the implicit methods since the start.
    pub fn linear_algebra(&self) -> (u64, u64) {
        let (j, f) = each!(&self.solver, s => s.linear_algebra());
        let (j2, f2) = self
            .second
            .as_ref()
            .map_or((0, 0), |(_, s)| each!(s, s => s.linear_algebra()));
        (j + j2, f + f2)
    }

    /// Counts of the integrator `stepper` names alone: steps accepted and rejected and
    /// right-hand-side evaluations (Jacobians' included).
    pub fn counters_of(&self, stepper: Stepper) -> Counters {
        match (stepper, &self.second) {
            (Stepper::Second, Some((_, s))) => each!(s, s => s.control()).counters,
            _ => each!(&self.solver, s => s.control()).counters,
        }
    }

    /// Restores what [`Trajectory::save`] wrote for a plant of the same dimension and
    /// method; on error `self` is unchanged.
    pub fn load(&mut self, bytes: &mut &[u8]) -> Result<(), String> {
        self.restore(codec::take(bytes)?)
    }

    /// Takes the state of a deserialized trajectory (a plant's saved state holds one) after
    /// checking it: the same dimension and method, finite values, a valid step control. The
    /// solver is a new one of the method with the saved memory (its scratch rebuilt on first
    /// use); the settings and the stability figure stay `self`'s. On error `self` is
    /// unchanged.
    pub fn restore(&mut self, saved: Trajectory) -> Result<(), String> {
        if saved.y.len() != self.y.len() {
            return Err(format!(
                "state holds {} model states, this model has {}",
                saved.y.len(),
                self.y.len()
            ));
        }
        if saved.method != self.method {
            return Err(format!(
                "state was saved with {:?}, this model integrates with {:?}",
                saved.method, self.method
            ));
        }
        if !saved
            .y
            .iter()
            .chain([saved.time].iter())
            .all(|x| x.is_finite())
        {
            return Err("state holds non-finite values".into());
        }
        let solver = restored(self.method, &saved.solver)?;
        let second = match (&self.second, &saved.second) {
            (None, None) => None,
            (Some((m, _)), Some((n, d))) if m == n => Some((*m, restored(*m, d)?)),
            _ => return Err("state's second solver is not this model's".into()),
        };
        (self.y, self.time, self.steps) = (saved.y, saved.time, saved.steps);
        self.solver = solver;
        self.second = second;
        Ok(())
    }
}

/// A new integrator of `method` with the memory of the deserialized `saved`, checked.
fn restored(method: Method, saved: &Solver) -> Result<Solver, String> {
    Ok(match (Solver::new(method), saved) {
        (Solver::Dopri5(mut s), Solver::Dopri5(d)) => {
            if !(d.step.is_finite() && d.step >= 0.0) {
                return Err("state holds an invalid step size".into());
            }
            if !(d.last_error.is_finite() && d.last_error > 0.0) {
                return Err("state holds an invalid step-control error".into());
            }
            s.set_control(d.control());
            Solver::Dopri5(s)
        }
        (Solver::Rk4(mut s), Solver::Rk4(r)) => {
            s.set_control(r.control());
            Solver::Rk4(s)
        }
        (Solver::Implicit(e), Solver::Implicit(d)) => {
            Solver::Implicit(Esdirk::restored(d, e.tableau())?)
        }
        (Solver::ImplicitFixed(e), Solver::ImplicitFixed(d)) => {
            Solver::ImplicitFixed(FixedImplicit(Esdirk::restored(&d.0, e.0.tableau())?))
        }
        _ => return Err("state's solver is not its method's".into()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::explicit::tests::Osc;

    const METHODS: [Method; 6] = [
        Method::Dopri5,
        Method::Rk4,
        Method::TrBdf2,
        Method::Esdirk3,
        Method::Esdirk4,
        Method::ImplicitFixed,
    ];

    fn settings(max_wall_time: f64) -> Settings {
        Settings {
            relative_tolerance: 1e-6,
            max_step: 1e-3,
            fixed_step: 1e-3,
            min_step: 0.0,
            max_steps: u64::MAX,
            max_wall_time,
        }
    }

    /// Every method, through the one stepper, stops at the first clock reading past the
    /// wall-clock limit (after 64 steps: a nanosecond has passed by then), keeps the last
    /// good state at the time it reports, and completes the same call without the limit.
    #[test]
    fn every_method_stops_at_the_wall_clock_limit_with_the_last_good_state() {
        let sys = Osc(10.0);
        for method in METHODS {
            let mut traj = Trajectory::new(2, method, settings(1e-9));
            traj.state_mut().copy_from_slice(&[1.0, 0.0]);
            let e = traj.advance(&sys, 1.0, &mut |_, _| {}).unwrap_err();
            assert!(
                matches!(e.cause, FailureCause::WallTimeLimit { seconds, steps: 64, .. } if seconds == 1e-9),
                "{method:?}: {:?}",
                e.cause
            );
            assert!(
                e.last_good_time > 0.0 && e.last_good_time < 1.0,
                "{method:?}"
            );
            assert_eq!(traj.time(), e.last_good_time, "{method:?}");
            // The state is the solution at the time reached, to the method's accuracy.
            let x = traj.state()[0];
            let exact = (10.0 * e.last_good_time).cos();
            assert!((x - exact).abs() < 1e-2, "{method:?}: {x} against {exact}");
            traj.set_settings(settings(0.0));
            assert!(
                traj.advance(&sys, 1.0, &mut |_, _| {}).unwrap(),
                "{method:?}"
            );
            assert_eq!(traj.time(), 1.0);
        }
    }

    /// The oscillator with a bound on its position, x >= -0.5 (reached at t = 2 pi / 30).
    struct Bounded(Osc);
    impl OdeSystem for Bounded {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
            self.0.rhs(t, y, dy)
        }
        fn physical(&self, _t: f64, y: &[f64]) -> Result<(), crate::ode::Unphysical> {
            if y[0] >= -0.5 {
                Ok(())
            } else {
                Err(crate::ode::Unphysical {
                    quantity: "x [m]",
                    value: y[0],
                    bound: -0.5,
                })
            }
        }
    }
    impl Nominal for Bounded {
        fn nominal(&self, i: usize) -> f64 {
            self.0.nominal(i)
        }
    }

    /// Every method, through the one stepper, refuses the first step whose state leaves the
    /// plant's physical bounds, before observing it: the call fails with that cause, the
    /// state is the last accepted one (within the bound) at the time reported, and no
    /// observed state passed the bound.
    #[test]
    fn every_method_refuses_a_step_beyond_physical_scale() {
        let sys = Bounded(Osc(10.0));
        for method in METHODS {
            let mut traj = Trajectory::new(2, method, settings(0.0));
            traj.state_mut().copy_from_slice(&[1.0, 0.0]);
            let mut lowest = f64::INFINITY;
            let e = traj
                .advance(&sys, 1.0, &mut |_, y| lowest = lowest.min(y[0]))
                .unwrap_err();
            let FailureCause::Unphysical { what, t, h } = e.cause else {
                panic!("{method:?}: {:?}", e.cause);
            };
            assert!(
                what.value < -0.5 && what.bound == -0.5,
                "{method:?}: {what:?}"
            );
            assert!((t - h - e.last_good_time).abs() < 1e-12, "{method:?}");
            let crossing = 2.0 * std::f64::consts::PI / 30.0;
            assert!(
                e.last_good_time <= crossing && t > crossing - 1e-3,
                "{method:?}: {t}"
            );
            assert_eq!(traj.time(), e.last_good_time, "{method:?}");
            assert!(traj.state()[0] >= -0.5 && lowest >= -0.5, "{method:?}");
            assert!(format!("{}", e.cause).contains("x [m] = "), "{method:?}");
        }
    }

    /// With a second integrator: calls alternate between the two, each keeps its own step
    /// control, the counts add up, and the whole restores bit for bit; a state saved
    /// without the second integrator (or with another method) is refused.
    #[test]
    fn a_second_integrator_alternates_counts_and_restores() {
        let sys = Osc(10.0);
        let with_second = || {
            let mut t = Trajectory::new(2, Method::Dopri5, settings(0.0));
            t.set_second(Some(Method::Esdirk4));
            t.state_mut().copy_from_slice(&[1.0, 0.0]);
            t
        };
        let mut traj = with_second();
        for (k, stepper) in [Stepper::Main, Stepper::Second, Stepper::Main]
            .into_iter()
            .enumerate()
        {
            traj.advance_with(stepper, &sys, 0.1 * (k + 1) as f64, &mut |_, _| {})
                .unwrap();
        }
        let (main, second) = (
            traj.counters_of(Stepper::Main),
            traj.counters_of(Stepper::Second),
        );
        assert!(main.rhs_evaluations > 0 && second.rhs_evaluations > 0);
        let (all, _) = traj.counters();
        assert_eq!(
            all.rhs_evaluations,
            main.rhs_evaluations + second.rhs_evaluations
        );
        assert_eq!(all.accepted, main.accepted + second.accepted);
        assert!(traj.linear_algebra().0 > 0);
        // The solution is the oscillator's to both methods' accuracy.
        assert!((traj.state()[0] - 3.0f64.cos()).abs() < 1e-4);
        let mut bytes = Vec::new();
        traj.save(&mut bytes);
        let mut copy = with_second();
        copy.load(&mut &bytes[..]).unwrap();
        for t in [&mut traj, &mut copy] {
            t.advance_with(Stepper::Second, &sys, 0.5, &mut |_, _| {})
                .unwrap();
        }
        assert_eq!(traj.state(), copy.state());
        assert_eq!(traj.counters(), copy.counters());
        let mut plain = Trajectory::new(2, Method::Dopri5, settings(0.0));
        assert!(plain.load(&mut &bytes[..]).is_err());
        let mut other = Trajectory::new(2, Method::Dopri5, settings(0.0));
        other.set_second(Some(Method::TrBdf2));
        assert!(other.load(&mut &bytes[..]).is_err());
        let mut saved_plain = Vec::new();
        plain.save(&mut saved_plain);
        assert!(with_second().load(&mut &saved_plain[..]).is_err());
    }

    /// DOPRI5 continuing a call takes its final derivative as the next call's first stage:
    /// the same state to the bit as a fresh call (the oscillator does not depend on t), one
    /// evaluation fewer; the other methods as a fresh call.
    #[test]
    fn a_continued_call_reuses_the_last_derivative() {
        let sys = Osc(10.0);
        for method in METHODS {
            let run = |continued: bool| {
                let mut traj = Trajectory::new(2, method, settings(0.0));
                traj.state_mut().copy_from_slice(&[1.0, 0.0]);
                traj.advance(&sys, 0.3, &mut |_, _| {}).unwrap();
                if continued {
                    traj.advance_continuing(&sys, 0.7, &mut |_, _| {}).unwrap();
                } else {
                    traj.advance(&sys, 0.7, &mut |_, _| {}).unwrap();
                }
                let bits: Vec<u64> = traj.state().iter().map(|x| x.to_bits()).collect();
                (bits, traj.counters().0.rhs_evaluations)
            };
            let (fresh, continued) = (run(false), run(true));
            assert_eq!(fresh.0, continued.0, "{method:?}");
            let saved = u64::from(method == Method::Dopri5);
            assert_eq!(fresh.1, continued.1 + saved, "{method:?}");
        }
    }

    /// A saved trajectory restores to the same bits, and continues bit-identically, for
    /// every method (the step control and the implicit methods' Jacobian included).
    #[test]
    fn every_method_restores_bit_identically() {
        let sys = Osc(10.0);
        for method in METHODS {
            let mut traj = Trajectory::new(2, method, settings(0.0));
            traj.state_mut().copy_from_slice(&[1.0, 0.0]);
            traj.advance(&sys, 0.3, &mut |_, _| {}).unwrap();
            let mut bytes = Vec::new();
            traj.save(&mut bytes);
            let mut copy = Trajectory::new(2, method, settings(0.0));
            let mut b = &bytes[..];
            copy.load(&mut b).unwrap();
            assert!(b.is_empty(), "{method:?}");
            traj.advance(&sys, 0.7, &mut |_, _| {}).unwrap();
            copy.advance(&sys, 0.7, &mut |_, _| {}).unwrap();
            let bits = |t: &Trajectory| t.state().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&traj), bits(&copy), "{method:?}");
            assert_eq!(traj.counters(), copy.counters(), "{method:?}");
            for cut in 0..bytes.len() {
                assert!(copy.load(&mut &bytes[..cut]).is_err(), "{method:?} {cut}");
            }
        }
    }
}
