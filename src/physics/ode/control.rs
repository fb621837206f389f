//! The step loops, written once for every method: the adaptive loop (`run_adaptive`: the
//! proposal against the floor and the call's budget, the last step cut to end on t1, events)
//! with its step-size control (`StepControl`, Hairer et al. II.4) and budget (`Budget`), and
//! the fixed-step loop (`run_fixed`: the call planned before any work, the wall clock read
//! every 64 substeps). A method supplies only its step (`AdaptiveMethod`, `FixedMethod`).
//! Both loops refuse a step whose state left physical scale ([`OdeSystem::physical`]) before
//! accepting it, and end the call with the last accepted state.

use super::*;

/// Sizes scratch vectors to n (allocates only when n changes: once per simulation).
pub(super) fn fit(n: usize, vs: &mut [&mut Vec<f64>]) {
    for v in vs.iter_mut() {
        if v.len() != n {
            **v = vec![0.0; n];
        }
    }
}

/// The limits of a fixed-step call: the longest substep \[s\], the substeps allowed, the
/// wall-clock limit \[s\] (0: none).
#[derive(Clone, Copy, Debug)]
pub(crate) struct FixedLimits {
    pub max_step: f64,
    pub max_substeps: u64,
    pub max_wall_time: f64,
}

/// One fixed-step method's substep; the loop around it is [`run_fixed`], written once.
pub(crate) trait FixedMethod<S: OdeSystem> {
    /// Sizes the scratch and prepares the call from (t0, y) (after the call was planned).
    fn begin(&mut self, sys: &S, t0: f64, y: &[f64]);
    /// Right-hand-side evaluations spent in this call after `substeps` substeps (for the
    /// wall-clock limit's message).
    fn evaluations_in_call(&self, substeps: u64) -> u64;
    /// Substep `i` of the call, from (t, y) to `t_end` (its size t_end - t), into `y`; on
    /// failure `y` is the substep's start.
    fn substep(
        &mut self,
        sys: &S,
        i: u64,
        t: f64,
        t_end: f64,
        y: &mut [f64],
    ) -> Result<(), FailureCause>;
}

/// The fixed-step loop of every fixed-step method: the call planned (refused before any
/// work when it needs more than `max_substeps`), equal substeps whose ends are computed from
/// t0 (not accumulated; the last one is t1 itself), the wall clock read every 64 substeps,
/// `observe(t, y)` after every substep.
pub(crate) fn run_fixed<S: OdeSystem, M: FixedMethod<S>>(
    m: &mut M,
    sys: &S,
    t0: f64,
    t1: f64,
    y: &mut [f64],
    limits: FixedLimits,
    observe: &mut dyn FnMut(f64, &[f64]),
) -> Result<u64, StepFailure> {
    let n = sys.dim();
    let (steps, hs) = Rk4::plan(t0, t1, limits.max_step, limits.max_substeps)?;
    m.begin(sys, t0, y);
    let clock = deadline(limits.max_wall_time);
    let mut start = [0.0; MAX_DIM];
    for i in 0..steps {
        let t = t0 + i as f64 * hs;
        let fail = |cause| StepFailure {
            last_good_time: t,
            substeps_done: i,
            cause,
        };
        past_deadline(clock, i, m.evaluations_in_call(i), hs).map_err(fail)?;
        let t_end = if i + 1 == steps {
            t1
        } else {
            t0 + (i + 1) as f64 * hs
        };
        // The substep's start, to roll back a substep that left physical scale.
        start[..n].copy_from_slice(&y[..n]);
        m.substep(sys, i, t, t_end, y).map_err(fail)?;
        if let Err(what) = sys.physical(t_end, &y[..n]) {
            y[..n].copy_from_slice(&start[..n]);
            return Err(fail(FailureCause::Unphysical {
                what,
                t: t_end,
                h: t_end - t,
            }));
        }
        observe(t_end, &y[..n]);
    }
    Ok(steps)
}

/// Step-size control shared by the adaptive integrators (Hairer et al. II.4): the first step,
/// the cut that makes the last step end exactly on t1, the weighted RMS error norm, and the
/// new step after an accepted or rejected step for a method whose error is O(h^(1/exponent)).
#[derive(Clone, Copy, Debug)]
pub(crate) struct StepControl {
    pub(crate) exponent: f64,
}

/// Rejections in a row after which a call gives up ([`FailureCause::TooManyRejections`]).
pub const MAX_REJECTIONS: u32 = 50;

/// How often (in steps) a call reads the clock for [`Settings::max_wall_time`].
pub(super) const CLOCK_EVERY: u64 = 64;

/// The wall-clock deadline of a call (None: no limit, also for a limit too far to represent).
pub(super) fn deadline(max_wall_time: f64) -> Option<(std::time::Instant, f64)> {
    // NaN and non-positive limits: none.
    if max_wall_time.is_nan() || max_wall_time <= 0.0 {
        return None;
    }
    let limit = std::time::Duration::try_from_secs_f64(max_wall_time).ok()?;
    let at = std::time::Instant::now().checked_add(limit)?;
    Some((at, max_wall_time))
}

/// Err once `steps` (a multiple of [`CLOCK_EVERY`], not 0) are done and the deadline passed.
pub(super) fn past_deadline(
    deadline: Option<(std::time::Instant, f64)>,
    steps: u64,
    rhs_evaluations: u64,
    h: f64,
) -> Result<(), FailureCause> {
    match deadline {
        Some((at, seconds))
            if steps > 0
                && steps.is_multiple_of(CLOCK_EVERY)
                && std::time::Instant::now() >= at =>
        {
            Err(FailureCause::WallTimeLimit {
                seconds,
                steps,
                rhs_evaluations,
                h,
            })
        }
        _ => Ok(()),
    }
}

/// What one call of an adaptive method may spend, and has spent: its steps (accepted plus
/// rejected) against [`Tolerance::max_steps`], its wall time against
/// [`Tolerance::max_wall_time`].
pub(crate) struct Budget {
    limit: u64,
    counters_at_start: Counters,
    deadline: Option<(std::time::Instant, f64)>,
}

impl Budget {
    pub(crate) fn new(tol: &Tolerance, counters: Counters) -> Budget {
        Budget {
            limit: tol.max_steps,
            counters_at_start: counters,
            deadline: deadline(tol.max_wall_time),
        }
    }

    /// Err once the call has taken `limit` steps or run past its deadline: no further step
    /// is tried.
    pub(crate) fn check(&self, counters: &Counters, h: f64) -> Result<(), FailureCause> {
        let c0 = self.counters_at_start;
        let steps = (counters.accepted - c0.accepted) + (counters.rejected - c0.rejected);
        let rhs_evaluations = counters.rhs_evaluations - c0.rhs_evaluations;
        if steps >= self.limit {
            return Err(FailureCause::WorkLimit {
                steps,
                rhs_evaluations,
                limit: self.limit,
                h,
            });
        }
        past_deadline(self.deadline, steps, rhs_evaluations, h)
    }
}

impl StepControl {
    pub(crate) fn first(proposal: f64, t0: f64, t1: f64, max_step: f64) -> f64 {
        if proposal > 0.0 {
            proposal
        } else {
            (1e-3 * (t1 - t0)).min(max_step)
        }
    }

    /// The step to take from t, and whether it is the last: a step that would end within a
    /// hair of t1, or past it, is cut to end exactly there (no sliver step follows).
    pub(crate) fn clip(h: f64, t: f64, t1: f64, max_step: f64) -> (f64, bool) {
        let h = h.min(max_step);
        if t + h * (1.0 + 1e-9) >= t1 {
            (t1 - t, true)
        } else {
            (h, false)
        }
    }

    /// sqrt(mean((err_i / (rtol (nominal_i + max(|y0_i|, |y1_i|))))^2)).
    pub(crate) fn norm<S: Nominal>(sys: &S, err: &[f64], y0: &[f64], y1: &[f64], rtol: f64) -> f64 {
        let mut sum = 0.0;
        for (i, e) in err.iter().enumerate() {
            let sc = rtol * (sys.nominal(i) + y0[i].abs().max(y1[i].abs()));
            sum += (e / sc).powi(2);
        }
        (sum / err.len() as f64).sqrt()
    }

    /// Step to retry with after rejecting h with error norm `err` (infinite: not finite).
    pub(crate) fn rejected(&self, h: f64, err: f64) -> f64 {
        let fac = if err.is_finite() {
            (0.9 * err.powf(-self.exponent)).clamp(0.1, 0.9)
        } else {
            0.1
        };
        h * fac
    }

    /// Book-keeping of a rejected step h (error norm `err`, `non_finite` if the step's
    /// values were not finite) at t: the step to retry with, or the failure.
    #[allow(clippy::too_many_arguments)] // the rejection's facts, passed as they are
    pub(crate) fn reject(
        &self,
        counters: &mut Counters,
        streak: &mut u32,
        h: f64,
        err: f64,
        non_finite: bool,
        t: f64,
        accepted: u64,
        min_step: f64,
    ) -> Result<f64, StepFailure> {
        counters.rejected += 1;
        *streak += 1;
        let h = self.rejected(h, err);
        StepControl::give_up(h, t, *streak, min_step, non_finite).map_err(|cause| StepFailure {
            last_good_time: t,
            substeps_done: accepted,
            cause,
        })?;
        Ok(h)
    }

    /// Err if the step `h` proposed at t lies below the floor.
    pub(crate) fn above_floor(h: f64, t: f64, min_step: f64) -> Result<(), FailureCause> {
        let floor = StepControl::floor(t, min_step);
        if h >= floor {
            Ok(())
        } else {
            Err(FailureCause::StepBelowFloor { h, floor })
        }
    }

    /// The floor of the step size at t: `min_step`, or where t + h would round to t.
    pub(crate) fn floor(t: f64, min_step: f64) -> f64 {
        min_step.max(1e-15 * t.abs().max(1e-3))
    }

    /// Err after `rejections` in a row or a step `h` to retry with below the floor; a
    /// failure whose last try was not finite is reported as such.
    pub(crate) fn give_up(
        h: f64,
        t: f64,
        rejections: u32,
        min_step: f64,
        non_finite: bool,
    ) -> Result<(), FailureCause> {
        let floor = StepControl::floor(t, min_step);
        // `!(h >= floor)`: a NaN step is below any floor.
        if rejections <= MAX_REJECTIONS && h >= floor {
            return Ok(());
        }
        Err(if non_finite {
            FailureCause::NonFiniteState { h }
        } else if rejections > MAX_REJECTIONS {
            FailureCause::TooManyRejections {
                count: rejections,
                h,
            }
        } else {
            FailureCause::StepBelowFloor { h, floor }
        })
    }
}

/// What a tried step of an adaptive method came to.
pub(crate) enum Tried {
    /// The step passed: its state is [`AdaptiveMethod::reached`].
    Passed,
    /// The step was rejected: try again with this step size \[s\].
    Retry(f64),
}

/// One adaptive method's step, its error test and its step-size control; the loop around it
/// is [`run_adaptive`], written once for every adaptive method.
pub(crate) trait AdaptiveMethod<S: OdeSystem + Nominal> {
    /// Sizes the scratch and evaluates f(t0, y) (counted): the start of every call, so that
    /// the inputs held over the call are used throughout.
    fn begin(&mut self, sys: &S, t0: f64, y: &[f64]);
    /// The counters since the start.
    fn counters(&self) -> Counters;
    /// The step proposed at the end of the last call (0: none yet).
    fn proposal(&self) -> f64;
    /// Tries the step h from (t, y): passed, rejected with the step to retry, or given up.
    /// `streak` counts the rejections in a row, `accepted` the steps accepted in this call
    /// (for a failure's report).
    #[allow(clippy::too_many_arguments)] // the step's facts, passed as they are
    fn try_step(
        &mut self,
        sys: &S,
        t: f64,
        h: f64,
        y: &[f64],
        tol: &Tolerance,
        streak: &mut u32,
        accepted: u64,
    ) -> Result<Tried, StepFailure>;
    /// The state at the end of the step that passed last.
    fn reached(&self) -> &[f64];
    /// Advances `y` from `t0` to exactly `t1` with local error control, calling
    /// `observe(t, y)` after every accepted step ([`run_adaptive`] with this method's step);
    /// returns the steps accepted.
    fn advance_observed(
        &mut self,
        sys: &S,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        tol: Tolerance,
        observe: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<u64, StepFailure>
    where
        Self: Sized,
    {
        run_adaptive(self, sys, t0, t1, y, tol, observe, None).map(|(_, _, accepted)| accepted)
    }
    /// [`AdaptiveMethod::advance_observed`] without an observer: the tests' entry.
    #[cfg(test)]
    fn advance(
        &mut self,
        sys: &S,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        tol: Tolerance,
    ) -> Result<u64, StepFailure>
    where
        Self: Sized,
    {
        self.advance_observed(sys, t0, t1, y, tol, &mut |_, _| {})
    }
    /// Book-keeping of the passed step h (`last`: it ends the call): the next step to try.
    fn accept(&mut self, h: f64, last: bool) -> f64;
    /// Where `guard` turns negative within the step just passed from (t, y) with h (ending at
    /// `t_end`, where it is negative); leaves in [`AdaptiveMethod::reached`] the state there.
    /// Only a method with a continuous extension offers it (DOPRI5); [`run_adaptive`] calls it
    /// only with a guard, which only the event entry of such a method passes.
    #[allow(clippy::too_many_arguments)]
    fn locate(
        &mut self,
        _sys: &S,
        _t: f64,
        _h: f64,
        _t_end: f64,
        _y: &[f64],
        _rtol: f64,
        _guard: Guard<'_>,
    ) -> f64 {
        unreachable!("event location needs a continuous extension (DOPRI5)")
    }
}

/// The step loop of every adaptive method, from `t0` to `t1`, or to the first event of
/// `guard` (see [`Integrator::advance_to_event`]): before each step the proposal against the
/// floor and the call's budget (steps, wall clock), the step cut to end exactly on t1, the
/// method's try, and after an accepted step `observe(t, y)`. Returns (time reached, event,
/// accepted steps).
#[allow(clippy::too_many_arguments)] // the entries' arguments, passed through
pub(crate) fn run_adaptive<S: OdeSystem + Nominal, M: AdaptiveMethod<S>>(
    m: &mut M,
    sys: &S,
    t0: f64,
    t1: f64,
    y: &mut [f64],
    tol: Tolerance,
    observe: &mut dyn FnMut(f64, &[f64]),
    guard: Option<Guard<'_>>,
) -> Result<(f64, bool, u64), StepFailure> {
    let n = sys.dim();
    let mut t = t0;
    let mut h = StepControl::first(m.proposal(), t0, t1, tol.max_step);
    let mut accepted = 0u64;
    let mut streak = 0u32;
    let budget = Budget::new(&tol, m.counters());
    m.begin(sys, t0, y);
    while t < t1 {
        // The proposal (not a last step cut to end on t1) against the floor, the budget.
        StepControl::above_floor(h, t, tol.min_step)
            .and_then(|_| budget.check(&m.counters(), h.min(tol.max_step)))
            .map_err(|cause| StepFailure {
                last_good_time: t,
                substeps_done: accepted,
                cause,
            })?;
        let (hc, last) = StepControl::clip(h, t, t1, tol.max_step);
        h = hc;
        if let Tried::Retry(next) = m.try_step(sys, t, h, y, &tol, &mut streak, accepted)? {
            h = next;
            continue;
        }
        let t_end = if last { t1 } else { t + h };
        // A step that passed its error test but left physical scale is refused, and the call
        // with it: `y` stays the last accepted state.
        sys.physical(t_end, &m.reached()[..n])
            .map_err(|what| StepFailure {
                last_good_time: t,
                substeps_done: accepted,
                cause: FailureCause::Unphysical { what, t: t_end, h },
            })?;
        if let Some(guard) = guard {
            if guard(t_end, &m.reached()[..n]) < 0.0 {
                let te = m.locate(sys, t, h, t_end, y, tol.relative, guard);
                y[..n].copy_from_slice(&m.reached()[..n]);
                m.accept(h, false);
                return Ok((te, true, accepted + 1));
            }
        }
        y[..n].copy_from_slice(&m.reached()[..n]);
        t = t_end;
        accepted += 1;
        streak = 0;
        observe(t, &y[..n]);
        h = m.accept(h, last);
    }
    Ok((t1, false, accepted))
}
