//! Time integration, apart from the equations. Both integrators own only preallocated
//! scratch, allocate nothing per step, and end exactly on the requested time (the last step
//! is cut to it, the end time is assigned, not accumulated).
//!
//! - [`Dopri5`]: adaptive, error-controlled Dormand-Prince 5(4) (Hairer, Norsett, Wanner,
//!   Solving ODEs I, II.4 and II.5): the default. Its step-size proposal carries over between
//!   communication steps and is part of the model state.
//! - [`Rk4`]: classical Runge-Kutta 4 in equal substeps no longer than `max_step`: the
//!   real-time profile, with a fixed cost per communication step.

/// Largest state dimension any model in this crate uses.
pub const MAX_DIM: usize = 16;

/// A first-order ODE system y' = f(t, y) of dimension `dim() <= MAX_DIM`.
pub trait OdeSystem {
    fn dim(&self) -> usize;
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]);
}

/// The integrator could not continue: the state turned non-finite. `y` holds the last good
/// state, reached at `last_good_time`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepFailure {
    pub last_good_time: f64,
    pub substeps_done: u64,
}

/// Fixed-substep RK4 with its scratch.
#[derive(Clone, Debug)]
pub struct Rk4 {
    k1: [f64; MAX_DIM],
    k2: [f64; MAX_DIM],
    k3: [f64; MAX_DIM],
    k4: [f64; MAX_DIM],
    tmp: [f64; MAX_DIM],
    start: [f64; MAX_DIM],
}

impl Default for Rk4 {
    fn default() -> Self {
        Self {
            k1: [0.0; MAX_DIM],
            k2: [0.0; MAX_DIM],
            k3: [0.0; MAX_DIM],
            k4: [0.0; MAX_DIM],
            tmp: [0.0; MAX_DIM],
            start: [0.0; MAX_DIM],
        }
    }
}

impl Rk4 {
    /// Number of equal substeps for a step `h` with substeps no longer than `max_step`.
    pub fn substeps(h: f64, max_step: f64) -> u64 {
        let n = (h / max_step).ceil();
        if n.is_finite() && n >= 1.0 {
            n as u64
        } else {
            1
        }
    }

    /// Advance `y` from `t0` to exactly `t1`; returns the substeps taken.
    #[allow(clippy::needless_range_loop)] // stage arrays indexed together
    pub fn advance<S: OdeSystem>(
        &mut self,
        sys: &S,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        max_step: f64,
    ) -> Result<u64, StepFailure> {
        let n = sys.dim();
        let h_total = t1 - t0;
        let steps = Self::substeps(h_total, max_step);
        let hs = h_total / steps as f64;
        for i in 0..steps {
            let t = t0 + i as f64 * hs;
            let t_end = if i + 1 == steps {
                t1
            } else {
                t0 + (i + 1) as f64 * hs
            };
            let h = t_end - t;
            self.start[..n].copy_from_slice(&y[..n]);
            sys.rhs(t, &y[..n], &mut self.k1[..n]);
            for j in 0..n {
                self.tmp[j] = y[j] + 0.5 * h * self.k1[j];
            }
            sys.rhs(t + 0.5 * h, &self.tmp[..n], &mut self.k2[..n]);
            for j in 0..n {
                self.tmp[j] = y[j] + 0.5 * h * self.k2[j];
            }
            sys.rhs(t + 0.5 * h, &self.tmp[..n], &mut self.k3[..n]);
            for j in 0..n {
                self.tmp[j] = y[j] + h * self.k3[j];
            }
            sys.rhs(t_end, &self.tmp[..n], &mut self.k4[..n]);
            let mut finite = true;
            for j in 0..n {
                y[j] += h / 6.0 * (self.k1[j] + 2.0 * self.k2[j] + 2.0 * self.k3[j] + self.k4[j]);
                finite &= y[j].is_finite();
            }
            if !finite {
                y[..n].copy_from_slice(&self.start[..n]);
                return Err(StepFailure {
                    last_good_time: t,
                    substeps_done: i,
                });
            }
        }
        Ok(steps)
    }
}

/// Error control settings of [`Dopri5`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    pub relative: f64,
    pub max_step: f64,
}

/// Counters of an adaptive integration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    pub accepted: u64,
    pub rejected: u64,
    pub rhs_evaluations: u64,
}

// Dormand-Prince 5(4) tableau (Hairer et al., Table II.5.2).
const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// 5th-order weights minus the embedded 4th-order ones.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// Scale of each state component for the error norm: absolute tolerance = relative x scale.
pub trait Nominal {
    fn nominal(&self, i: usize) -> f64;
}

/// Adaptive Dormand-Prince 5(4) with its scratch and step-size proposal.
#[derive(Clone, Debug)]
pub struct Dopri5 {
    k: [[f64; MAX_DIM]; 7],
    tmp: [f64; MAX_DIM],
    y_new: [f64; MAX_DIM],
    /// Proposed next step (0: not started). Part of the state: a restore continues with it.
    pub step: f64,
    pub counters: Counters,
}

impl Default for Dopri5 {
    fn default() -> Self {
        Self {
            k: [[0.0; MAX_DIM]; 7],
            tmp: [0.0; MAX_DIM],
            y_new: [0.0; MAX_DIM],
            step: 0.0,
            counters: Counters::default(),
        }
    }
}

impl Dopri5 {
    #[allow(clippy::needless_range_loop)]
    fn norm<S: OdeSystem + Nominal>(
        sys: &S,
        n: usize,
        err: &[f64],
        y0: &[f64],
        y1: &[f64],
        rtol: f64,
    ) -> f64 {
        let mut sum = 0.0;
        for i in 0..n {
            let sc = rtol * (sys.nominal(i) + y0[i].abs().max(y1[i].abs()));
            let e = err[i] / sc;
            sum += e * e;
        }
        (sum / n as f64).sqrt()
    }

    /// Advance `y` from `t0` to exactly `t1` with local error control.
    #[allow(clippy::needless_range_loop)] // stage arrays indexed together
    pub fn advance<S: OdeSystem + Nominal>(
        &mut self,
        sys: &S,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        tol: Tolerance,
    ) -> Result<u64, StepFailure> {
        let n = sys.dim();
        let rtol = tol.relative;
        let mut t = t0;
        let mut h = if self.step > 0.0 {
            self.step
        } else {
            (1e-3 * (t1 - t0)).min(tol.max_step)
        };
        let mut accepted = 0u64;
        let mut fail_streak = 0u32;
        while t < t1 {
            h = h.min(tol.max_step);
            let last = t + h >= t1 - 1e-12 * t1.abs().max(1e-3) * 1e-3;
            if last || t + h > t1 {
                h = t1 - t;
            }
            // Stages.
            sys.rhs(t, &y[..n], &mut self.k[0][..n]);
            for s in 1..7 {
                for i in 0..n {
                    let mut acc = y[i];
                    for (j, a) in A[s].iter().enumerate().take(s) {
                        acc += h * a * self.k[j][i];
                    }
                    self.tmp[i] = acc;
                }
                let ts = if s >= 5 { t + h } else { t + C[s] * h };
                sys.rhs(ts, &self.tmp[..n], &mut self.k[s][..n]);
                if s == 6 {
                    self.y_new[..n].copy_from_slice(&self.tmp[..n]);
                }
            }
            self.counters.rhs_evaluations += 7;
            let mut err = [0.0; MAX_DIM];
            let mut finite = true;
            for i in 0..n {
                let mut e = 0.0;
                for (j, ej) in E.iter().enumerate() {
                    e += ej * self.k[j][i];
                }
                err[i] = h * e;
                finite &= self.y_new[i].is_finite() && err[i].is_finite();
            }
            let en = if finite {
                Self::norm(sys, n, &err, y, &self.y_new, rtol)
            } else {
                f64::INFINITY
            };
            if en <= 1.0 {
                y[..n].copy_from_slice(&self.y_new[..n]);
                t = if last { t1 } else { t + h };
                accepted += 1;
                self.counters.accepted += 1;
                fail_streak = 0;
                let fac = if en > 0.0 { 0.9 * en.powf(-0.2) } else { 5.0 };
                let proposal = h * fac.clamp(0.2, 5.0);
                // The cut last step says nothing about the next one: keep the larger.
                self.step = if last {
                    proposal.max(self.step)
                } else {
                    proposal
                };
                h = self.step;
            } else {
                self.counters.rejected += 1;
                fail_streak += 1;
                let fac = if en.is_finite() {
                    (0.9 * en.powf(-0.2)).clamp(0.1, 0.9)
                } else {
                    0.1
                };
                h *= fac;
                self.step = h;
                if h < 1e-15 * t.abs().max(1e-3) || fail_streak > 60 {
                    return Err(StepFailure {
                        last_good_time: t,
                        substeps_done: accepted,
                    });
                }
            }
        }
        Ok(accepted)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Harmonic oscillator x'' = -w^2 x.
    struct Osc(f64);
    impl OdeSystem for Osc {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = y[1];
            dy[1] = -self.0 * self.0 * y[0];
        }
    }

    impl Nominal for Osc {
        fn nominal(&self, _i: usize) -> f64 {
            1.0
        }
    }

    #[test]
    fn dopri5_meets_its_tolerance_and_converges() {
        let w = 10.0;
        let exact = (w * 1.0f64).cos();
        let err = |rtol: f64| {
            let mut y = [1.0, 0.0];
            let mut d = Dopri5::default();
            // Many communication steps, as a master would call.
            for k in 0..10 {
                d.advance(
                    &Osc(w),
                    k as f64 * 0.1,
                    (k + 1) as f64 * 0.1,
                    &mut y,
                    Tolerance {
                        relative: rtol,
                        max_step: 1.0,
                    },
                )
                .unwrap();
            }
            ((y[0] - exact).abs(), d.counters)
        };
        let (e1, c1) = err(1e-6);
        let (e2, c2) = err(1e-9);
        assert!(e1 < 1e-4 && e2 < 1e-7, "{e1} {e2}");
        assert!(e2 < e1 / 50.0);
        assert!(c2.accepted > c1.accepted);
    }

    #[test]
    fn dopri5_lands_exactly_and_reports_failure() {
        struct Clock;
        impl OdeSystem for Clock {
            fn dim(&self) -> usize {
                1
            }
            fn rhs(&self, _t: f64, _y: &[f64], dy: &mut [f64]) {
                dy[0] = 1.0;
            }
        }
        impl Nominal for Clock {
            fn nominal(&self, _i: usize) -> f64 {
                1.0
            }
        }
        let mut y = [0.1];
        let mut d = Dopri5::default();
        d.advance(
            &Clock,
            0.1,
            0.3,
            &mut y,
            Tolerance {
                relative: 1e-8,
                max_step: 0.07,
            },
        )
        .unwrap();
        assert_relative_eq!(y[0], 0.3, max_relative = 1e-15);
        struct Blow;
        impl OdeSystem for Blow {
            fn dim(&self) -> usize {
                1
            }
            fn rhs(&self, t: f64, _y: &[f64], dy: &mut [f64]) {
                dy[0] = if t > 0.5 { f64::NAN } else { 1.0 };
            }
        }
        impl Nominal for Blow {
            fn nominal(&self, _i: usize) -> f64 {
                1.0
            }
        }
        let mut y = [0.0];
        let e = Dopri5::default()
            .advance(
                &Blow,
                0.0,
                1.0,
                &mut y,
                Tolerance {
                    relative: 1e-6,
                    max_step: 0.1,
                },
            )
            .unwrap_err();
        assert!(e.last_good_time <= 0.5 && y[0].is_finite());
    }

    #[test]
    fn fourth_order_convergence() {
        let w = 10.0;
        let exact = (w * 1.0f64).cos();
        let err = |max_step: f64| {
            let mut y = [1.0, 0.0];
            Rk4::default()
                .advance(&Osc(w), 0.0, 1.0, &mut y, max_step)
                .unwrap();
            (y[0] - exact).abs()
        };
        let (e1, e2) = (err(1e-2), err(5e-3));
        let order = (e1 / e2).log2();
        assert!((order - 4.0).abs() < 0.2, "observed order {order}");
    }

    #[test]
    fn lands_on_end_time_exactly_and_counts_substeps() {
        struct Clock;
        impl OdeSystem for Clock {
            fn dim(&self) -> usize {
                1
            }
            fn rhs(&self, _t: f64, _y: &[f64], dy: &mut [f64]) {
                dy[0] = 1.0;
            }
        }
        let mut y = [0.1];
        let n = Rk4::default()
            .advance(&Clock, 0.1, 0.3, &mut y, 0.03)
            .unwrap();
        assert_eq!(n, 7);
        assert_relative_eq!(y[0], 0.3, max_relative = 1e-15);
    }

    #[test]
    fn non_finite_state_is_reported_and_rolled_back() {
        struct Blow;
        impl OdeSystem for Blow {
            fn dim(&self) -> usize {
                1
            }
            fn rhs(&self, t: f64, _y: &[f64], dy: &mut [f64]) {
                dy[0] = if t > 0.5 { f64::NAN } else { 1.0 };
            }
        }
        let mut y = [0.0];
        let e = Rk4::default()
            .advance(&Blow, 0.0, 1.0, &mut y, 0.1)
            .unwrap_err();
        assert!(e.last_good_time <= 0.5 + 1e-12 && e.last_good_time > 0.3);
        assert!(y[0].is_finite());
        assert_relative_eq!(y[0], e.last_good_time, max_relative = 1e-12);
    }
}
