//! Which integrator advances the quasi-static models' dynamic stretches (`dynamics.model` 3
//! and 4 below their switching conditions: the start from rest, a drive at rest or creeping,
//! a reversal): DOPRI5, the models' method, or ESDIRK4, whichever costs fewer evaluations of
//! the equations per simulated second, measured call by call.
//!
//! Why two: the dynamic equations there are model 1's (model 2's), whose fastest modes are
//! the rollers' own (to 6e5 1/s). DOPRI5 then steps at its stability limit, about 5 us; an
//! implicit method steps at the accuracy the tolerance asks. Which is cheaper depends on the
//! motion, measured on the closed loop of the servo axis (model 1, rtol 1e-6, 0.1 ms
//! communication steps, evaluations per ms of simulated time, Jacobians' included):
//! - drive at rest under the load: DOPRI5 about 1 330, ESDIRK4 110 to 170 (one step per call);
//! - the start from rest on the speed ramp (inverted default, to 8 ms): DOPRI5 1 350, ESDIRK4
//!   about 980 (568 steps against 1 749);
//! - the drive creeping at 0.3 to 1.2 rad/s under a load that rises (stick-slip at the flanks):
//!   DOPRI5 about 1 500, ESDIRK4 about 4 300 (accuracy-bound steps of a few us, each with its
//!   Newton iterations).
//!
//! No a-priori criterion separates these, so the choice measures: each call in a dynamic
//! stretch runs the integrator with the lower measured cost; the other one is tried again
//! after [`PROBE_FIRST`] calls (ESDIRK4 for [`TRY_CALLS`] calls, DOPRI5 for one), and the
//! interval doubles (to [`PROBE_LAST`]) each time the try confirms the choice; a try comes at
//! once when the cost in use has risen to [`RISE`] times its value when chosen. ESDIRK4 is
//! tried first, and again after each stretch of the quasi-static level (the costs measured
//! before it were another motion: on the servo axis's closed loop, the stop after the move
//! then kept DOPRI5 from 255 to 425 ms on the creep before the move's figures, about 5 700
//! evaluations per 25 ms against ESDIRK4's 3 200; reset, the loop takes 217 086 evaluations
//! instead of 225 318). The choice is part of the simulation state, so that a restored state
//! continues bit for bit.
//!
//! The cost counts evaluations, not ESDIRK4's linear algebra: a back-substitution per Newton
//! iteration with the 64 states' factors (inverted, model 3) costs about as much again, and a
//! factorization at a new step size more. So where the evaluations are close the wall time
//! is not: on the inverted default's start (1 749 DOPRI5 steps against 568 of ESDIRK4, 10 820
//! evaluations against 7 841) the wall time did not change within the noise, where at rest
//! (a tenth of the evaluations) it falls with them.

use crate::ode::trajectory::Stepper;
use serde::{Deserialize, Serialize};

/// Dynamic-stretch calls after which the integrator not in use is tried again at first.
pub const PROBE_FIRST: u32 = 16;
/// The longest interval between tries, in calls: a try costs a drive at rest about one
/// DOPRI5 call per try call (some 130 evaluations at 0.1 ms against ESDIRK4's 10 to 20), so
/// at 64 calls the tries add about a tenth; 512 kept DOPRI5 for 85 ms of a drive at rest
/// after a stop whose tries had found ESDIRK4 dearer (measured on the servo axis's closed
/// loop).
pub const PROBE_LAST: u32 = 64;
/// Calls per try of ESDIRK4; the last one's cost decides. Tried after a stretch of DOPRI5 it
/// starts with a stale Jacobian and a step grown elsewhere: measured at rest after a stop,
/// single-call tries took 271, 171 and 143 evaluations at three successive tries (each judged
/// dearer than DOPRI5's 133), the fourth 41. A try of DOPRI5 is one call: its step, bound by
/// stability, is found within a few steps (three-call tries cost the drive at rest 16 % more
/// evaluations for the same choice).
pub const TRY_CALLS: u32 = 3;
/// The rise of the cost in use, over its value when chosen, that brings a try forward: the
/// start from rest on the speed ramp, back-driven, costs ESDIRK4 1.3e6 evaluations per
/// second in the first ms and 4.4e6 from the fourth on, where DOPRI5 costs 1.6e6 to 2.1e6.
pub const RISE: f64 = 2.0;

/// The measured costs and the trying schedule.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StretchChoice {
    /// Evaluations of the equations per simulated second in the dynamic stretches (the
    /// Jacobians' included), of DOPRI5 and of ESDIRK4, averaged over their last calls
    /// (0: not measured yet) \[1/s\].
    cost: [f64; 2],
    /// Dynamic-stretch calls since the integrator not in use was last tried.
    since_try: u32,
    /// Calls between tries now.
    interval: u32,
    /// Calls left of the current try (0: none), and whether it tries ESDIRK4.
    try_left: u32,
    tried_esdirk: bool,
    /// The cost of the integrator in use when it was last chosen or confirmed \[1/s\]: a
    /// rise to [`RISE`] times it brings the next try forward (the motion changed).
    reference: f64,
}

impl Default for StretchChoice {
    fn default() -> Self {
        StretchChoice {
            cost: [0.0; 2],
            since_try: 0,
            interval: PROBE_FIRST,
            try_left: 0,
            tried_esdirk: false,
            reference: 0.0,
        }
    }
}

fn slot(s: Stepper) -> usize {
    match s {
        Stepper::Main => 0,
        Stepper::Second => 1,
    }
}

fn other(s: Stepper) -> Stepper {
    match s {
        Stepper::Main => Stepper::Second,
        Stepper::Second => Stepper::Main,
    }
}

impl StretchChoice {
    /// The integrator with the lower measured cost (ESDIRK4 while neither is measured).
    fn best(&self) -> Stepper {
        let [dopri, esdirk] = self.cost.map(|c| if c > 0.0 { c } else { f64::INFINITY });
        if dopri < esdirk {
            Stepper::Main
        } else {
            Stepper::Second
        }
    }

    fn tried(&self) -> Stepper {
        if self.tried_esdirk {
            Stepper::Second
        } else {
            Stepper::Main
        }
    }

    /// The integrator of the next dynamic-stretch call.
    pub fn pick(&mut self) -> Stepper {
        if self.try_left > 0 {
            return self.tried();
        }
        let best = self.best();
        let risen = self.reference > 0.0 && self.cost[slot(best)] > RISE * self.reference;
        if self.since_try >= self.interval || risen {
            self.since_try = 0;
            self.tried_esdirk = other(best) == Stepper::Second;
            self.try_left = if self.tried_esdirk { TRY_CALLS } else { 1 };
            self.tried()
        } else {
            self.since_try += 1;
            best
        }
    }

    /// Records a call of `stepper` over `span` seconds that took `evaluations`: a try's
    /// calls replace the method's figure (its last measurement may be from another motion),
    /// a regular call's is averaged with it; a try that confirms the choice doubles the
    /// interval, one that overturns it restarts it.
    pub fn record(&mut self, stepper: Stepper, evaluations: u64, span: f64) {
        if span.is_nan() || span <= 1e-9 {
            return;
        }
        let k = slot(stepper);
        let c = evaluations as f64 / span;
        if self.try_left > 0 && stepper == self.tried() {
            self.cost[k] = c;
            self.try_left -= 1;
            if self.try_left == 0 {
                let kept = self.best() == other(self.tried());
                self.interval = if kept {
                    (2 * self.interval).min(PROBE_LAST)
                } else {
                    PROBE_FIRST
                };
                self.reference = self.cost[slot(self.best())];
            }
        } else if self.cost[k] == 0.0 {
            self.cost[k] = c;
            self.reference = c;
        } else {
            self.cost[k] = 0.5 * (self.cost[k] + c);
        }
    }

    /// Checks a deserialized choice.
    pub fn checked(self) -> Result<StretchChoice, String> {
        if self.cost.iter().all(|c| c.is_finite() && *c >= 0.0)
            && (PROBE_FIRST..=PROBE_LAST).contains(&self.interval)
            && self.since_try <= PROBE_LAST
            && self.try_left <= TRY_CALLS
            && self.reference.is_finite()
            && self.reference >= 0.0
        {
            Ok(self)
        } else {
            Err("state holds an invalid integrator choice".into())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs `calls` calls at the given costs per call (evaluations over 0.1 ms) and returns
    /// the integrator of each.
    fn calls(c: &mut StretchChoice, n: usize, esdirk: u64, dopri: u64) -> Vec<Stepper> {
        (0..n)
            .map(|_| {
                let s = c.pick();
                c.record(s, if s == Stepper::Second { esdirk } else { dopri }, 1e-4);
                s
            })
            .collect()
    }

    /// ESDIRK4 first; DOPRI5 tried after the first interval; the cheaper kept, the tries
    /// spaced out while they confirm it; a rise of the cost in use brings a try forward, a
    /// fall of the other's is found at the next scheduled try.
    #[test]
    fn keeps_the_cheaper_and_tries_the_other_less_often_while_it_confirms() {
        let mut c = StretchChoice::default();
        let first = |seen: &[Stepper], s: Stepper| seen.iter().position(|&x| x == s);
        // A drive at rest: ESDIRK4 10 evaluations per call, DOPRI5 100.
        let seen = calls(&mut c, 200, 10, 100);
        let tries: Vec<usize> = (0..seen.len())
            .filter(|&i| seen[i] == Stepper::Main && (i == 0 || seen[i - 1] != Stepper::Main))
            .collect();
        // Each try of DOPRI5 one call, after 16, 32, 64 and 64 calls.
        assert_eq!(tries, vec![16, 49, 114, 179], "{tries:?}");
        assert_eq!(seen.iter().filter(|&&x| x == Stepper::Main).count(), 4);
        // The drive moves: ESDIRK4 now 50, DOPRI5 12. The rise (5x) brings the try to the
        // next call, which overturns the choice.
        let seen = calls(&mut c, 100, 50, 12);
        assert_eq!(first(&seen, Stepper::Main), Some(1));
        assert_eq!(c.best(), Stepper::Main);
        // ESDIRK4 falls to 5, DOPRI5 stays: found at a scheduled try, within the longest
        // interval.
        let seen = calls(&mut c, 200, 5, 12);
        // (a try of ESDIRK4 is three calls).
        let back = seen
            .windows(2)
            .position(|w| w == [Stepper::Second; 2])
            .unwrap();
        assert!(back <= PROBE_LAST as usize + 1, "{back}");
        assert_eq!(seen[back..back + 4], [Stepper::Second; 4]);
        assert_eq!(c.best(), Stepper::Second);
        // No measurement from an empty span.
        let before = c;
        c.record(Stepper::Second, 5, 0.0);
        assert_eq!(c, before);
    }

    #[test]
    fn refuses_corrupt_values() {
        let good = StretchChoice::default();
        assert!(good.checked().is_ok());
        for bad in [
            StretchChoice {
                cost: [f64::NAN, 0.0],
                ..good
            },
            StretchChoice {
                cost: [-1.0, 0.0],
                ..good
            },
            StretchChoice {
                interval: 0,
                ..good
            },
            StretchChoice {
                since_try: u32::MAX,
                ..good
            },
            StretchChoice {
                reference: f64::INFINITY,
                ..good
            },
        ] {
            assert!(bad.checked().is_err(), "{bad:?}");
        }
    }
}
