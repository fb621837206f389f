//! Time integration, apart from the equations.
//!
//! Classical Runge-Kutta 4 with equal substeps: a communication step of length `h` is split
//! into `n = ceil(h / max_step)` substeps of `h / n`, and the last substep ends exactly at
//! `t + h` (the end time is `t + h`, not an accumulated sum). The integrator owns only
//! preallocated scratch and allocates nothing per step.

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
