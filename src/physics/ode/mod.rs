//! Time integration, apart from the equations. Every method implements `Integrator`,
//! owns only preallocated scratch, allocates nothing per step, and ends exactly on the
//! requested time (the last step is cut to it, the end time is assigned, not accumulated).
//!
//! - `Dopri5`: adaptive, error-controlled Dormand-Prince 5(4) (Hairer, Norsett, Wanner,
//!   Solving ODEs I, II.4 and II.5), with event location on its continuous extension: the
//!   default. Its step-size proposal carries over between communication steps and is part of
//!   the model state.
//! - `Rk4`: classical Runge-Kutta 4 in equal substeps no longer than `max_step`: the
//!   real-time profile, with a fixed cost per communication step.
//!   Both are in `explicit.rs`.
//! - the implicit ESDIRK methods (TR-BDF2 and higher orders, adaptive, and the fixed-step
//!   profile) are in [`implicit`], with their Newton iteration and block LU.
//!
//! The loops are written once, in `control.rs` with the step-size control and the per-call
//! budget: `run_adaptive` (every adaptive method: floor, budget, the
//! last step cut to t1, events) and `run_fixed` (every fixed-step method: the call planned
//! and refused before any work past its limit, the wall clock read every 64 substeps); a
//! method supplies only its step. [`trajectory::Trajectory`] drives every plant through
//! them; [`codec`] reads and writes saved states. Failures are the integrator's own
//! ([`FailureCause`]); a plant words its own causes and hints.

mod block_lu;
pub mod codec;
mod control;
mod explicit;
pub mod implicit;
pub mod trajectory;

pub use control::MAX_REJECTIONS;
pub(crate) use control::{
    run_adaptive, run_fixed, AdaptiveMethod, FixedLimits, FixedMethod, StepControl, Tried,
};
pub use explicit::RK4_STABILITY;
pub(crate) use explicit::{Dopri5, Rk4};

use serde::{Deserialize, Serialize};

/// Largest state dimension any model in this crate uses.
pub const MAX_DIM: usize = 512;

/// A first-order ODE system y' = f(t, y) of dimension `dim() <= MAX_DIM`.
pub(crate) trait OdeSystem {
    fn dim(&self) -> usize;
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]);
    /// Block k of the Jacobian's block structure (first state, length), None past the last:
    /// states of a block depend on no other block's states, only on their own and on the
    /// border's (the states in no block). The implicit methods factor block by block
    /// (implicit.rs); the default declares none (dense).
    fn block(&self, _k: usize) -> Option<(usize, usize)> {
        None
    }
    /// The equations with only block k's own contributions, such that `rhs` minus this does
    /// not depend on block k's states (false: not offered). Lets a Jacobian differentiate one
    /// block's columns at the cost of that block's terms, border rows included.
    fn rhs_block(&self, _k: usize, _t: f64, _y: &[f64], _dy: &mut [f64]) -> bool {
        false
    }
    /// Err with the quantity that left physical scale when the state `y` a step reached at
    /// `t` lies beyond bounds no physical run of the plant reaches (a diverging fixed step, an
    /// accepted step of nonsense): every method checks the state of every step before it
    /// accepts it ([`FailureCause::Unphysical`]). The default has no bounds.
    fn physical(&self, _t: f64, _y: &[f64]) -> Result<(), Unphysical> {
        Ok(())
    }
}

/// A state beyond physical scale: which quantity, its value and the bound it passed (in the
/// quantity's SI unit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unphysical {
    /// What left its bound, in words with its unit ("the load's position \[m\]", say).
    pub quantity: &'static str,
    /// Its value in the state.
    pub value: f64,
    /// The bound on its magnitude (or the edge of its range) it passed.
    pub bound: f64,
}

/// Why an integrator gave up on a call (the step sizes are the ones tried last).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FailureCause {
    /// The state or its derivative turned non-finite (NaN or infinite): at RK4's substep
    /// `h`, or at every step the adaptive methods tried down to `h`.
    NonFiniteState {
        /// Last step size tried \[s\].
        h: f64,
    },
    /// The step size `h` the control proposed (after a rejected step, or an accepted one)
    /// lies below the floor `floor` (the larger of [`Settings::min_step`] and 1e-15 |t|,
    /// below which t + h rounds to t). A last step cut to end on the call's end time may be
    /// shorter.
    StepBelowFloor {
        /// Step size the control proposed \[s\].
        h: f64,
        /// The floor \[s\].
        floor: f64,
    },
    /// More than [`MAX_REJECTIONS`] steps in a row were rejected (error test or, TR-BDF2,
    /// Newton failure); `h` is the step size that would have been tried next.
    TooManyRejections {
        /// Rejections in a row \[-\].
        count: u32,
        /// Step size proposed after the last rejection \[s\].
        h: f64,
    },
    /// The call would take more steps (accepted plus rejected; RK4: substeps) than
    /// [`Settings::max_steps`]: `steps` were taken (RK4: would be needed) with
    /// `rhs_evaluations` evaluations of the equations in this call.
    WorkLimit {
        /// Steps taken in this call (RK4: substeps the call would need) \[-\].
        steps: u64,
        /// Right-hand-side evaluations in this call \[-\].
        rhs_evaluations: u64,
        /// The limit \[-\].
        limit: u64,
        /// Step size at that point \[s\].
        h: f64,
    },
    /// The state a step reached lies beyond physical scale (the plant's bounds): the
    /// step was refused, at step size `h`.
    Unphysical {
        /// What left its bound.
        what: Unphysical,
        /// Time the refused step would have reached \[s\].
        t: f64,
        /// Its step size \[s\].
        h: f64,
    },
    /// The call ran longer than [`Settings::max_wall_time`] (read every 64 steps): the only
    /// limit that depends on the machine.
    WallTimeLimit {
        /// The limit \[s\].
        seconds: f64,
        /// Steps taken in this call (RK4: substeps) \[-\].
        steps: u64,
        /// Right-hand-side evaluations in this call \[-\].
        rhs_evaluations: u64,
        /// Step size at that point \[s\].
        h: f64,
    },
}

impl std::fmt::Display for FailureCause {
    /// A sentence without the parameter names (the FMI layer adds them).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            FailureCause::NonFiniteState { h } => write!(
                f,
                "the state or its derivative turned non-finite (NaN or infinite), at the step size {h:.3e} s tried last"
            ),
            FailureCause::StepBelowFloor { h, floor } => write!(
                f,
                "the step size {h:.3e} s fell below the floor {floor:.3e} s"
            ),
            FailureCause::TooManyRejections { count, h } => write!(
                f,
                "{count} steps in a row were rejected (step size down to {h:.3e} s)"
            ),
            FailureCause::Unphysical { what, t, h } => write!(
                f,
                "the step of {h:.3e} s to t = {t} s was refused: it left physical scale, {} = {:.4e} beyond its bound {:.4e} (no physical run gets there: the integration diverged)",
                what.quantity, what.value, what.bound
            ),
            // RK4's refusal before stepping: more substeps needed than allowed.
            FailureCause::WorkLimit {
                steps, limit, h, ..
            } if steps > limit => write!(
                f,
                "the call needs {steps} substeps of {h:.3e} s, more than the work limit of {limit} steps per call"
            ),
            FailureCause::WorkLimit {
                steps,
                rhs_evaluations,
                limit,
                h,
            } => write!(
                f,
                "the work limit of {limit} steps per call was reached ({steps} steps, {rhs_evaluations} evaluations of the equations, step size {h:.3e} s)"
            ),
            FailureCause::WallTimeLimit {
                seconds,
                steps,
                rhs_evaluations,
                h,
            } => write!(
                f,
                "the call ran past its wall-clock limit of {seconds} s ({steps} steps, {rhs_evaluations} evaluations of the equations, step size {h:.3e} s)"
            ),
        }
    }
}

/// The integrator could not continue. `y` holds the last good state, reached at
/// `last_good_time` (the last accepted step; the call's start time if none was).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepFailure {
    /// Time of the last good state \[s\].
    pub last_good_time: f64,
    /// Substeps completed before the failure \[-\].
    pub substeps_done: u64,
    /// Why the integrator gave up.
    pub cause: FailureCause,
}

/// What every integrator offers (RK4, DOPRI5, the adaptive ESDIRK methods, the fixed-step
/// implicit profile): advance a system from t0 to exactly t1 under the per-call limits of
/// [`Settings`], and the memory that carries over between calls (the step control, for the
/// implicit methods the Jacobian too: part of a simulation's state; the scratch is not).
/// [`crate::ode::trajectory::Trajectory`] drives every plant through it.
pub(crate) trait Integrator {
    /// Advances `y` from `t0` to exactly `t1`; returns the (sub)steps taken.
    /// `observe(t, y)` is called after every accepted step.
    fn advance_to<S: OdeSystem + Nominal>(
        &mut self,
        sys: &S,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        settings: &Settings,
        observe: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<u64, StepFailure>
    where
        Self: Sized;
    /// Advances `y` from `t0` towards `t1` and stops at the first event of `guard` (DOPRI5's
    /// implementation says how it is located): (time reached, event, accepted steps). Only a
    /// method with a continuous extension locates events; the plants that need it (the gear
    /// pair) choose DOPRI5.
    fn advance_to_event<S: OdeSystem + Nominal>(
        &mut self,
        _sys: &S,
        _t0: f64,
        _t1: f64,
        _y: &mut [f64],
        _settings: &Settings,
        _guard: Guard<'_>,
    ) -> Result<(f64, bool, u64), StepFailure>
    where
        Self: Sized,
    {
        unreachable!("event location needs a continuous extension (DOPRI5)")
    }
    /// The step control state.
    fn control(&self) -> Control;
    /// Restores a step control state from [`Integrator::control`].
    fn set_control(&mut self, c: Control);
    /// Jacobian evaluations and factorizations since the start (0 for explicit methods).
    fn linear_algebra(&self) -> (u64, u64) {
        (0, 0)
    }
    /// The current step size \[s\]: the proposal of the adaptive methods, the substep bound of
    /// the fixed-step ones.
    fn step_size(&self, _settings: &Settings) -> f64 {
        self.control().step
    }
    /// A fixed-step implicit method's persistent Newton contraction rate at or above 1 (see
    /// [`crate::ode::trajectory::Trajectory::unconverged`]); 0 for the others.
    fn unconverged(&self) -> f64 {
        0.0
    }
}

/// The step control state of an integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Control {
    /// Proposed next step \[s\] (0: not started).
    pub step: f64,
    /// Error norm of the last accepted step (DOPRI5's PI control; 1e-4 otherwise).
    pub last_error: f64,
    /// Counters since the start.
    pub counters: Counters,
}

/// Settings of every integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Relative tolerance of the adaptive methods.
    pub relative_tolerance: f64,
    /// Largest step of the adaptive methods \[s\].
    pub max_step: f64,
    /// Largest substep of RK4 \[s\].
    pub fixed_step: f64,
    /// Floor of the adaptive methods' step size \[s\]: a proposed step below it (after a
    /// rejection, or an accepted step) ends the call with [`FailureCause::StepBelowFloor`]
    /// (0: only the relative floor 1e-15 |t|, below which t + h rounds to t).
    pub min_step: f64,
    /// Work limit of one call (one communication step): steps, accepted plus rejected, of
    /// the adaptive methods, substeps of RK4 ([`FailureCause::WorkLimit`]).
    pub max_steps: u64,
    /// Wall-clock limit of one call \[s\], read every 64 steps (0: none;
    /// [`FailureCause::WallTimeLimit`]).
    pub max_wall_time: f64,
}

impl Settings {
    pub(crate) fn tolerance(&self) -> Tolerance {
        Tolerance {
            relative: self.relative_tolerance,
            max_step: self.max_step,
            min_step: self.min_step,
            max_steps: self.max_steps,
            max_wall_time: self.max_wall_time,
        }
    }
}

/// Error control settings and limits of the adaptive methods (see [`Settings`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Tolerance {
    pub relative: f64,
    pub max_step: f64,
    /// Step-size floor \[s\].
    pub min_step: f64,
    /// Steps, accepted plus rejected, per call.
    pub max_steps: u64,
    /// Wall-clock limit per call \[s\] (0: none).
    pub max_wall_time: f64,
}

#[cfg(test)]
impl Default for Tolerance {
    /// Relative 1e-6, no largest step, no absolute floor, no work limit.
    fn default() -> Self {
        Tolerance {
            relative: 1e-6,
            max_step: f64::INFINITY,
            min_step: 0.0,
            max_steps: u64::MAX,
            max_wall_time: 0.0,
        }
    }
}

/// Counters of an adaptive integration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counters {
    /// Accepted steps \[-\].
    pub accepted: u64,
    /// Rejected steps \[-\].
    pub rejected: u64,
    /// Evaluations of the right-hand side \[-\].
    pub rhs_evaluations: u64,
}

/// A switching function g(t, y) of a piecewise-smooth system: an event where it turns negative
/// ([`Integrator::advance_to_event`]).
pub(crate) type Guard<'a> = &'a dyn Fn(f64, &[f64]) -> f64;

/// Scale of each state component for the error norm: absolute tolerance = relative x scale.
pub(crate) trait Nominal {
    fn nominal(&self, i: usize) -> f64;
}
