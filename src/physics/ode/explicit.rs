//! The explicit methods: classical Runge-Kutta 4 in equal substeps (`Rk4`, the real-time
//! profile, with its stability estimate) and adaptive Dormand-Prince 5(4) with its continuous
//! extension and event location (`Dopri5`, Hairer, Norsett and Wanner, Solving ODEs I, II.4
//! to II.6), each implementing [`Integrator`] through the loops of `control.rs`.

use super::control::fit;
use super::*;

/// Fixed-substep RK4 with its scratch (sized to the system on first use; a clone starts
/// with none, so FMU-state snapshots do not copy it).
#[derive(Debug, Default, Serialize, Deserialize)]
pub(crate) struct Rk4 {
    #[serde(skip)]
    k1: Vec<f64>,
    #[serde(skip)]
    k2: Vec<f64>,
    #[serde(skip)]
    k3: Vec<f64>,
    #[serde(skip)]
    k4: Vec<f64>,
    #[serde(skip)]
    tmp: Vec<f64>,
    #[serde(skip)]
    start: Vec<f64>,
    /// Evaluations of the right-hand side since the start: four per completed substep and
    /// those of the stability estimates ([`Rk4::fastest_mode`]); part of the state.
    pub evaluations: u64,
}

impl Clone for Rk4 {
    fn clone(&self) -> Self {
        Self {
            evaluations: self.evaluations,
            ..Self::default()
        }
    }
}

impl Rk4 {
    /// Number of equal substeps for a step `h` with substeps no longer than `max_step`.
    /// A hair of rounding in h (a communication step k dt - (k - 1) dt) does not count as
    /// one substep more.
    pub fn substeps(h: f64, max_step: f64) -> u64 {
        let n = (h / max_step * (1.0 - 1e-12)).ceil();
        if n.is_finite() && n >= 1.0 {
            n as u64
        } else {
            1
        }
    }

    /// The equal substeps of a fixed-step call from `t0` to `t1`: their number and length, or
    /// the refusal, before any work, of a call that needs more than `max_substeps`
    /// ([`FailureCause::WorkLimit`]): its cost is known in advance.
    pub(crate) fn plan(
        t0: f64,
        t1: f64,
        max_step: f64,
        max_substeps: u64,
    ) -> Result<(u64, f64), StepFailure> {
        let steps = Self::substeps(t1 - t0, max_step);
        let hs = (t1 - t0) / steps as f64;
        if steps > max_substeps {
            return Err(StepFailure {
                last_good_time: t0,
                substeps_done: 0,
                cause: FailureCause::WorkLimit {
                    steps,
                    rhs_evaluations: 0,
                    limit: max_substeps,
                    h: hs,
                },
            });
        }
        Ok((steps, hs))
    }

    /// Advance `y` from `t0` to exactly `t1`; returns the substeps taken.
    /// Without an observer: the tests' entry.
    #[cfg(test)]
    pub fn advance<S: OdeSystem>(
        &mut self,
        sys: &S,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        max_step: f64,
    ) -> Result<u64, StepFailure> {
        self.advance_observed(sys, t0, t1, y, max_step, u64::MAX, 0.0, &mut |_, _| {})
    }

    /// Advances `y` from `t0` to exactly `t1` in equal substeps, calling `observe(t, y)` after
    /// every substep; returns the substeps taken. A call that would need more than
    /// `max_substeps` substeps is refused before any work ([`FailureCause::WorkLimit`], `y`
    /// unchanged): its cost is known in advance. One that runs past `max_wall_time` seconds
    /// (if positive) stops after a multiple of 64 substeps with that state.
    #[allow(clippy::too_many_arguments)] // the fixed-step loop's arguments, passed through
    pub fn advance_observed<S: OdeSystem>(
        &mut self,
        sys: &S,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        max_step: f64,
        max_substeps: u64,
        max_wall_time: f64,
        observe: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<u64, StepFailure> {
        let limits = FixedLimits {
            max_step,
            max_substeps,
            max_wall_time,
        };
        run_fixed(self, sys, t0, t1, y, limits, observe)
    }
}

impl<S: OdeSystem> FixedMethod<S> for Rk4 {
    fn begin(&mut self, sys: &S, _t0: f64, _y: &[f64]) {
        fit(
            sys.dim(),
            &mut [
                &mut self.k1,
                &mut self.k2,
                &mut self.k3,
                &mut self.k4,
                &mut self.tmp,
                &mut self.start,
            ],
        );
    }

    fn evaluations_in_call(&self, substeps: u64) -> u64 {
        4 * substeps
    }

    /// One classical Runge-Kutta 4 substep (Hairer et al. I, II.1, Table 1.2); a non-finite
    /// result rolls `y` back to the substep's start.
    #[allow(clippy::needless_range_loop)] // stage arrays indexed together
    fn substep(
        &mut self,
        sys: &S,
        _i: u64,
        t: f64,
        t_end: f64,
        y: &mut [f64],
    ) -> Result<(), FailureCause> {
        let n = sys.dim();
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
            return Err(FailureCause::NonFiniteState { h });
        }
        self.evaluations += 4;
        Ok(())
    }
}

/// RK4's stability boundary on the negative real axis (2.785) and the imaginary axis
/// (2.828), rounded down to cover the directions between: h |lambda| above it is beyond the
/// limit (Hairer and Wanner, Solving ODEs II, IV.2, Fig. 2.1).
pub const RK4_STABILITY: f64 = 2.6;

impl Rk4 {
    /// The largest eigenvalue magnitude |lambda| of the Jacobian at (t, y), estimated by 12
    /// power iterations on finite-difference Jacobian-vector products in the states' own
    /// scales (13 evaluations of the right-hand side, counted): what limits a fixed explicit
    /// step, h |lambda| < [`RK4_STABILITY`].
    pub fn fastest_mode<S: OdeSystem + Nominal>(&mut self, sys: &S, t: f64, y: &[f64]) -> f64 {
        self.fastest_mode_by(sys, t, y, 12)
    }

    /// [`Rk4::fastest_mode`] with `iterations` power iterations (`iterations` + 1
    /// evaluations): more converge closer to |lambda| from a start vector that mixes the
    /// fastest mode with slower ones of similar size.
    #[allow(clippy::needless_range_loop)] // state, scale and product indexed together
    pub fn fastest_mode_by<S: OdeSystem + Nominal>(
        &mut self,
        sys: &S,
        t: f64,
        y: &[f64],
        iterations: u32,
    ) -> f64 {
        let n = sys.dim();
        fit(
            n,
            &mut [&mut self.k1, &mut self.k2, &mut self.k3, &mut self.tmp],
        );
        sys.rhs(t, &y[..n], &mut self.k1[..n]);
        // A start vector with components in every state, in the states' scales.
        for i in 0..n {
            self.k2[i] = 1.0 + 0.37 * ((i * 7919) % 13) as f64 / 13.0;
        }
        let mut estimate = 0.0f64;
        for _ in 0..iterations {
            let norm = self.k2[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(norm.is_finite() && norm > 0.0) {
                break;
            }
            // y + eps D v, eps small against each state's scale.
            let eps = 1e-7 / norm;
            for i in 0..n {
                self.tmp[i] = y[i] + eps * sys.nominal(i) * self.k2[i];
            }
            sys.rhs(t, &self.tmp[..n], &mut self.k3[..n]);
            // w = D^-1 J D v.
            for i in 0..n {
                self.k2[i] = (self.k3[i] - self.k1[i]) / (eps * sys.nominal(i));
            }
            let w = self.k2[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
            estimate = w / norm;
            // Rescaled to unit length past the first iterations, so that many do not
            // overflow (the first twelve as they always ran).
            if iterations > 12 && w.is_finite() && w > 0.0 {
                self.k2[..n].iter_mut().for_each(|v| *v /= w);
            }
        }
        self.evaluations += 1 + u64::from(iterations);
        if estimate.is_finite() {
            estimate
        } else {
            f64::INFINITY
        }
    }
}

impl Integrator for Rk4 {
    fn advance_to<S: OdeSystem + Nominal>(
        &mut self,
        sys: &S,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        settings: &Settings,
        observe: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<u64, StepFailure> {
        self.advance_observed(
            sys,
            t0,
            t1,
            y,
            settings.fixed_step,
            settings.max_steps,
            settings.max_wall_time,
            observe,
        )
    }
    fn control(&self) -> Control {
        Control {
            step: 0.0,
            last_error: 1e-4,
            counters: Counters {
                rhs_evaluations: self.evaluations,
                ..Counters::default()
            },
        }
    }
    fn set_control(&mut self, c: Control) {
        self.evaluations = c.counters.rhs_evaluations;
    }
    /// The substep bound.
    fn step_size(&self, settings: &Settings) -> f64 {
        settings.fixed_step
    }
}

impl Integrator for Dopri5 {
    fn advance_to<S: OdeSystem + Nominal>(
        &mut self,
        sys: &S,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        settings: &Settings,
        observe: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<u64, StepFailure> {
        self.advance_observed(sys, t0, t1, y, settings.tolerance(), observe)
    }
    /// Advances `y` from `t0` towards `t1` like [`Integrator::advance_to`], but stops at an
    /// event: the first time the switching function `guard(t, y)` turns negative (a surface
    /// of a piecewise-smooth system; `guard` is positive, or taken as such, at t0). After each
    /// accepted step whose end lies past the surface, the crossing is bracketed on the
    /// step's continuous extension (Illinois regula falsi to rounding in t; Hairer et al.
    /// II.6 on event location with dense output), and the state at the bracket's far end is
    /// computed by a Dormand-Prince step from the step's start (5th order, not the 4th of the
    /// extension): so `y` lies on the surface to the local error, on its far side. The
    /// equations on the near side must be smooth a little past the surface (they are
    /// evaluated there). Returns the time reached (t1 when no event came first), whether it
    /// is an event, and the steps accepted. Crossings that enter and leave within one step are not seen: the step
    /// is bounded by `settings.max_step`.
    fn advance_to_event<S: OdeSystem + Nominal>(
        &mut self,
        sys: &S,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        settings: &Settings,
        guard: Guard<'_>,
    ) -> Result<(f64, bool, u64), StepFailure> {
        let tol = settings.tolerance();
        run_adaptive(self, sys, t0, t1, y, tol, &mut |_, _| {}, Some(guard))
    }
    fn control(&self) -> Control {
        Control {
            step: self.step,
            last_error: self.last_error,
            counters: self.counters,
        }
    }
    fn set_control(&mut self, c: Control) {
        (self.step, self.last_error, self.counters) = (c.step, c.last_error, c.counters);
    }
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

/// Coefficients of the continuous extension (dopri5's D1..D7, Hairer et al. II.6), D2 = 0.
const DENSE: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// Adaptive Dormand-Prince 5(4) with its step-size control state and its scratch (sized to
/// the system on first use; a clone copies the control state only).
#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct Dopri5 {
    #[serde(skip)]
    k: [Vec<f64>; 7],
    #[serde(skip)]
    tmp: Vec<f64>,
    #[serde(skip)]
    y_new: Vec<f64>,
    #[serde(skip)]
    err: Vec<f64>,
    /// Proposed next step (0: not started). Part of the state: a restore continues with it.
    pub step: f64,
    /// Error norm of the last accepted step (PI control). Part of the state.
    pub last_error: f64,
    pub counters: Counters,
    /// Within a call: the error norm of the step tried last, and whether the step before
    /// it was rejected (the PI control's memory of a rejection).
    #[serde(skip)]
    tried_error: f64,
    #[serde(skip)]
    rejected_last: bool,
    /// Whether the next call continues the last one, with the same equations, from where it
    /// ended: its first stage is then the last call's final derivative, already in `k[0]`
    /// (first same as last across the calls), not evaluated again. Set by
    /// [`Dopri5::continue_last_call`], cleared by the call.
    #[serde(skip)]
    continues: bool,
}

impl Default for Dopri5 {
    fn default() -> Self {
        Self {
            k: std::array::from_fn(|_| Vec::new()),
            tmp: Vec::new(),
            y_new: Vec::new(),
            err: Vec::new(),
            step: 0.0,
            last_error: 1e-4,
            counters: Counters::default(),
            tried_error: 0.0,
            rejected_last: false,
            continues: false,
        }
    }
}

impl Clone for Dopri5 {
    fn clone(&self) -> Self {
        Self {
            step: self.step,
            last_error: self.last_error,
            counters: self.counters,
            ..Self::default()
        }
    }
}

/// PI step control of Hairer's DOPRI5 (Hairer et al. IV.2, eq. 2.43c; beta = 0.04): on
/// stability-limited steps it rejects far fewer steps than the elementary controller.
const PI_BETA: f64 = 0.04;

const DOPRI5_CONTROL: StepControl = StepControl { exponent: 0.2 };

impl Dopri5 {
    /// The next call continues the last one, which ended with an accepted step where the
    /// next starts, with the same equations (held inputs): it takes that step's final
    /// derivative as its first stage instead of evaluating it again.
    pub(crate) fn continue_last_call(&mut self) {
        self.continues = true;
    }

    /// Sizes the scratch to the system.
    fn fit_scratch(&mut self, n: usize) {
        let [k0, k1, k2, k3, k4, k5, k6] = &mut self.k;
        fit(
            n,
            &mut [
                k0,
                k1,
                k2,
                k3,
                k4,
                k5,
                k6,
                &mut self.tmp,
                &mut self.y_new,
                &mut self.err,
            ],
        );
    }

    /// One try of a step h from (t, y), with `k[0]` = f(t, y): the stages, the solution in
    /// `y_new` (and its derivative in `k[6]`), the error norm (infinite when not finite).
    #[allow(clippy::needless_range_loop)] // stage arrays indexed together
    fn attempt<S: OdeSystem + Nominal>(
        &mut self,
        sys: &S,
        t: f64,
        h: f64,
        y: &[f64],
        rtol: f64,
    ) -> f64 {
        let n = sys.dim();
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
        self.counters.rhs_evaluations += 6;
        let mut finite = true;
        for i in 0..n {
            let mut e = 0.0;
            for (j, ej) in E.iter().enumerate() {
                e += ej * self.k[j][i];
            }
            self.err[i] = h * e;
            finite &= self.y_new[i].is_finite() && self.err[i].is_finite();
        }
        if finite {
            StepControl::norm(sys, &self.err[..n], y, &self.y_new[..n], rtol)
        } else {
            f64::INFINITY
        }
    }

    /// Book-keeping of an accepted step h with error norm `en` (FSAL: its last stage becomes
    /// the next step's first): the next step to try (PI control).
    fn accepted(&mut self, h: f64, en: f64, last: bool, rejected_last: bool) -> f64 {
        let n = self.tmp.len();
        self.counters.accepted += 1;
        let (k0, rest) = self.k.split_at_mut(1);
        k0[0][..n].copy_from_slice(&rest[5][..n]);
        let en = en.max(1e-10);
        let fac = (0.9 * en.powf(-(0.2 - 0.75 * PI_BETA)) * self.last_error.powf(PI_BETA))
            .clamp(0.2, if rejected_last { 1.0 } else { 10.0 });
        let proposal = h * fac;
        self.step = if last {
            proposal.max(self.step)
        } else {
            proposal
        };
        self.last_error = en.max(1e-4);
        self.step
    }

    /// Hairer's continuous extension of the step just tried from (t, y) with h (dopri5's
    /// CONTD5, Hairer et al. II.6, 4th order): the state at t + theta h into `out`. Needs
    /// `k[0]` = f(t, y) and the step's stages, i.e. call it before [`Dopri5::accepted`].
    #[allow(clippy::needless_range_loop)]
    fn dense(&self, h: f64, y: &[f64], theta: f64, out: &mut [f64]) {
        let t1 = 1.0 - theta;
        for i in 0..out.len() {
            let dy = self.y_new[i] - y[i];
            let bspl = h * self.k[0][i] - dy;
            let r4 = dy - h * self.k[6][i] - bspl;
            let mut r5 = 0.0;
            for (j, d) in DENSE.iter().enumerate() {
                r5 += d * self.k[j][i];
            }
            out[i] = y[i] + theta * (dy + t1 * (bspl + theta * (r4 + t1 * h * r5)));
        }
    }

    /// The time where `guard` turns negative within the step just tried from (t, y) with h
    /// (ending at `t_end`, where it is negative), and in `y_new` the state there: Illinois on
    /// G(theta) = guard(t + theta h, dense(theta)) with G(0) taken positive, then a step of
    /// its own from (t, y) to the bracket's far end (`k[0]` is still f(t, y)).
    #[allow(clippy::too_many_arguments)]
    fn locate<S: OdeSystem + Nominal>(
        &mut self,
        sys: &S,
        t: f64,
        h: f64,
        t_end: f64,
        y: &[f64],
        rtol: f64,
        guard: &dyn Fn(f64, &[f64]) -> f64,
    ) -> f64 {
        let n = sys.dim();
        let mut at = [0.0; MAX_DIM];
        let (mut a, mut b) = (0.0f64, 1.0f64);
        let g1 = guard(t_end, &self.y_new[..n]);
        let (mut ga, mut gb) = (guard(t, &y[..n]).max(f64::MIN_POSITIVE), g1);
        let mut side = 0i8;
        for _ in 0..100 {
            if (b - a) * h <= 4.0 * f64::EPSILON * t.abs().max(h) {
                break;
            }
            let c = ((a * gb - b * ga) / (gb - ga)).clamp(a, b);
            let c = if c <= a || c >= b { 0.5 * (a + b) } else { c };
            self.dense(h, y, c, &mut at[..n]);
            let gc = guard(t + c * h, &at[..n]);
            if gc < 0.0 {
                (b, gb) = (c, gc);
                if side == -1 {
                    ga *= 0.5;
                }
                side = -1;
            } else {
                (a, ga) = (c, gc);
                if side == 1 {
                    gb *= 0.5;
                }
                side = 1;
            }
        }
        if b >= 1.0 {
            return t_end;
        }
        self.attempt(sys, t, b * h, y, rtol);
        t + b * h
    }
}

impl<S: OdeSystem + Nominal> AdaptiveMethod<S> for Dopri5 {
    fn begin(&mut self, sys: &S, t0: f64, y: &[f64]) {
        let n = sys.dim();
        self.rejected_last = false;
        if std::mem::take(&mut self.continues) && self.k[0].len() == n {
            return;
        }
        self.fit_scratch(n);
        // First same as last: stage 7 of an accepted step is stage 1 of the next.
        sys.rhs(t0, &y[..n], &mut self.k[0][..n]);
        self.counters.rhs_evaluations += 1;
    }

    fn counters(&self) -> Counters {
        self.counters
    }

    fn proposal(&self) -> f64 {
        self.step
    }

    fn try_step(
        &mut self,
        sys: &S,
        t: f64,
        h: f64,
        y: &[f64],
        tol: &Tolerance,
        streak: &mut u32,
        accepted: u64,
    ) -> Result<Tried, StepFailure> {
        let en = self.attempt(sys, t, h, y, tol.relative);
        self.tried_error = en;
        // Written as the error test fails, so that a NaN norm passes as it always has.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(en > 1.0) {
            return Ok(Tried::Passed);
        }
        self.rejected_last = true;
        let h = DOPRI5_CONTROL.reject(
            &mut self.counters,
            streak,
            h,
            en,
            !en.is_finite(),
            t,
            accepted,
            tol.min_step,
        )?;
        self.step = h;
        Ok(Tried::Retry(h))
    }

    fn reached(&self) -> &[f64] {
        &self.y_new
    }

    fn accept(&mut self, h: f64, last: bool) -> f64 {
        let next = self.accepted(h, self.tried_error, last, self.rejected_last);
        self.rejected_last = false;
        next
    }

    fn locate(
        &mut self,
        sys: &S,
        t: f64,
        h: f64,
        t_end: f64,
        y: &[f64],
        rtol: f64,
        guard: Guard<'_>,
    ) -> f64 {
        Dopri5::locate(self, sys, t, h, t_end, y, rtol, guard)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    #[allow(unused_imports)]
    use crate::ode::implicit::Esdirk as TrBdf2;
    use approx::assert_relative_eq;

    /// Harmonic oscillator x'' = -w^2 x.
    pub(crate) struct Osc(pub(crate) f64);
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
                        ..Default::default()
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
                ..Default::default()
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
                    ..Default::default()
                },
            )
            .unwrap_err();
        assert!(e.last_good_time <= 0.5 && y[0].is_finite());
        // Every retry was non-finite: reported as such, not as the floor it ran into.
        assert!(
            matches!(e.cause, FailureCause::NonFiniteState { h } if h < 1e-12),
            "{:?}",
            e.cause
        );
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
        assert!(
            matches!(e.cause, FailureCause::NonFiniteState { h } if (h - 0.1).abs() < 1e-12),
            "{:?}",
            e.cause
        );
    }
}

#[cfg(test)]
mod stiff_tests {
    use super::*;
    use crate::ode::implicit::Esdirk as TrBdf2;
    use approx::assert_relative_eq;

    /// Prothero-Robinson: y' = -L (y - cos t) - sin t, exact y = cos t, stiff for large L.
    struct Prothero(f64);
    impl OdeSystem for Prothero {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = -self.0 * (y[0] - t.cos()) - t.sin();
        }
    }
    impl Nominal for Prothero {
        fn nominal(&self, _i: usize) -> f64 {
            1.0
        }
    }

    #[test]
    fn trbdf2_is_stable_and_accurate_on_a_very_stiff_problem() {
        let mut y = [1.0];
        let mut s = TrBdf2::default();
        s.advance(
            &Prothero(1e9),
            0.0,
            2.0,
            &mut y,
            Tolerance {
                relative: 1e-6,
                max_step: 1.0,
                ..Default::default()
            },
        )
        .unwrap();
        assert_relative_eq!(y[0], 2f64.cos(), max_relative = 1e-5);
        // An explicit method would need h < 3e-9: the implicit one takes a few hundred steps.
        assert!(s.counters.accepted < 2000, "{:?}", s.counters);
    }

    #[test]
    fn trbdf2_converges_at_second_order_with_the_tolerance() {
        let err = |rtol: f64| {
            let mut y = [1.0, 0.0];
            let mut s = TrBdf2::default();
            for k in 0..10 {
                let tol = Tolerance {
                    relative: rtol,
                    max_step: 1.0,
                    ..Default::default()
                };
                s.advance(
                    &super::tests::Osc(10.0),
                    k as f64 * 0.1,
                    (k + 1) as f64 * 0.1,
                    &mut y,
                    tol,
                )
                .unwrap();
            }
            (y[0] - 10f64.cos()).abs()
        };
        let (e1, e2) = (err(1e-4), err(1e-7));
        assert!(e2 < e1 / 30.0 && e2 < 1e-4, "{e1:e} {e2:e}");
    }

    /// A block on a moving belt with seed 001's friction law: m x'' = -k x - mu(x' - v_belt) N.
    /// mu's slope 225 s/m at zero slip makes it stiff: time constant m / (225 N) = 4.4e-7 s.
    struct StickSlip;
    impl OdeSystem for StickSlip {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
            let f = crate::roller_screw::contact::Friction::seed001();
            let (m, k, n, belt) = (1e-3, 1e3, 10.0, 0.01);
            dy[0] = y[1];
            dy[1] = (-k * y[0] - f.coefficient(y[1] - belt) * n) / m;
        }
    }
    impl Nominal for StickSlip {
        fn nominal(&self, i: usize) -> f64 {
            if i == 0 {
                1e-6
            } else {
                1e-3
            }
        }
    }

    #[test]
    fn trbdf2_handles_regularized_stick_slip() {
        let mut y = [0.0, 0.0];
        let mut s = TrBdf2::default();
        let tol = Tolerance {
            relative: 1e-6,
            max_step: 1e-3,
            ..Default::default()
        };
        // The block sticks to the belt (x' = belt) until the spring pulls mu_s N, then slips.
        s.advance(&StickSlip, 0.0, 0.1, &mut y, tol).unwrap();
        assert!(y.iter().all(|v| v.is_finite()));
        // Spring force never exceeds the static friction bound by more than the regularization allows.
        assert!(1e3 * y[0].abs() <= 0.15 * 10.0 * 1.05, "x = {}", y[0]);
        let explicit = {
            let mut z = [0.0, 0.0];
            Rk4::default()
                .advance(&StickSlip, 0.0, 0.1, &mut z, 1e-8)
                .unwrap();
            z
        };
        assert_relative_eq!(y[0], explicit[0], max_relative = 1e-2, epsilon = 1e-6);
        assert!(
            s.counters.rhs_evaluations < 1_000_000 / 50,
            "{:?}",
            s.counters
        );
    }
}

#[cfg(test)]
mod limit_tests {
    use super::*;
    use crate::ode::implicit::Esdirk as TrBdf2;
    use approx::assert_relative_eq;

    /// Prothero-Robinson as in stiff_tests: stiff, so an explicit method is stability-limited
    /// to h < 3.3 / L.
    struct Prothero(f64);
    impl OdeSystem for Prothero {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = -self.0 * (y[0] - t.cos()) - t.sin();
        }
    }
    impl Nominal for Prothero {
        fn nominal(&self, _i: usize) -> f64 {
            1.0
        }
    }

    fn tol(min_step: f64, max_steps: u64) -> Tolerance {
        Tolerance {
            relative: 1e-6,
            max_step: 1e-2,
            min_step,
            max_steps,
            max_wall_time: 0.0,
        }
    }

    #[test]
    fn a_call_past_its_wall_clock_limit_stops_after_a_whole_number_of_checks() {
        // A nanosecond has passed by the first check, after 64 steps.
        let sys = super::tests::Osc(10.0);
        let limit = Tolerance {
            max_wall_time: 1e-9,
            ..tol(0.0, u64::MAX)
        };
        let mut y = [1.0, 0.0];
        let mut d = Dopri5::default();
        let e = d.advance(&sys, 0.0, 10.0, &mut y, limit).unwrap_err();
        assert!(
            matches!(e.cause, FailureCause::WallTimeLimit { seconds, steps: 64, .. } if seconds == 1e-9),
            "{:?}",
            e.cause
        );
        assert_eq!(d.counters.accepted + d.counters.rejected, 64);
        assert_relative_eq!(y[0], (10.0 * e.last_good_time).cos(), epsilon = 1e-5);
        let mut y = [1.0, 0.0];
        let e = TrBdf2::default()
            .advance(&sys, 0.0, 10.0, &mut y, limit)
            .unwrap_err();
        assert!(
            matches!(e.cause, FailureCause::WallTimeLimit { steps: 64, .. }),
            "{:?}",
            e.cause
        );
        let mut y = [1.0, 0.0];
        let e = Rk4::default()
            .advance_observed(&sys, 0.0, 1.0, &mut y, 1e-3, u64::MAX, 1e-9, &mut |_, _| {})
            .unwrap_err();
        assert_eq!(e.substeps_done, 64);
        assert_relative_eq!(e.last_good_time, 0.064, max_relative = 1e-12);
        assert_relative_eq!(y[0], (10.0 * 0.064f64).cos(), epsilon = 1e-9);
        // No limit: the same calls complete.
        assert!(d
            .advance(&sys, e.last_good_time, 10.0, &mut y, tol(0.0, u64::MAX))
            .is_ok());
    }

    #[test]
    fn dopri5_stops_at_the_work_limit_with_the_last_good_state() {
        let sys = super::tests::Osc(10.0);
        let mut y = [1.0, 0.0];
        let mut d = Dopri5::default();
        let e = d.advance(&sys, 0.0, 1.0, &mut y, tol(0.0, 10)).unwrap_err();
        match e.cause {
            FailureCause::WorkLimit {
                steps,
                rhs_evaluations,
                limit,
                h,
            } => {
                assert_eq!((steps, limit), (10, 10));
                assert_eq!(steps, d.counters.accepted + d.counters.rejected);
                assert_eq!(rhs_evaluations, d.counters.rhs_evaluations);
                assert!(h > 0.0 && h <= 1e-2);
            }
            c => panic!("{c:?}"),
        }
        assert_eq!(e.substeps_done, d.counters.accepted);
        // y is the accepted state at the last good time: the exact solution to tolerance.
        let t = e.last_good_time;
        assert!(t > 0.0 && t < 1.0);
        assert_relative_eq!(y[0], (10.0 * t).cos(), epsilon = 1e-5);
        // Without the limit the same call completes (the limit changed nothing before).
        let mut z = [1.0, 0.0];
        Dopri5::default()
            .advance(&sys, 0.0, 1.0, &mut z, tol(0.0, u64::MAX))
            .unwrap();
        assert_relative_eq!(z[0], 10f64.cos(), epsilon = 1e-5);
    }

    #[test]
    fn dopri5_below_the_step_floor_reports_it() {
        // Stability limits DOPRI5 to about 3.3e-6 s at L = 1e6: a floor of 1e-5 s is hit.
        let mut y = [1.0];
        let e = Dopri5::default()
            .advance(&Prothero(1e6), 0.0, 0.1, &mut y, tol(1e-5, u64::MAX))
            .unwrap_err();
        match e.cause {
            FailureCause::StepBelowFloor { h, floor } => {
                assert_eq!(floor, 1e-5);
                assert!(h < floor, "{h}");
            }
            c => panic!("{c:?}"),
        }
        assert!(y[0].is_finite());
        // A floor below the stability limit lets it run.
        let mut y = [1.0];
        Dopri5::default()
            .advance(&Prothero(1e6), 0.0, 0.1, &mut y, tol(1e-7, u64::MAX))
            .unwrap();
        assert_relative_eq!(y[0], 0.1f64.cos(), max_relative = 1e-5);
    }

    #[test]
    fn trbdf2_stops_at_the_work_limit_and_the_floor() {
        let mut y = [1.0];
        let mut s = TrBdf2::default();
        let e = s
            .advance(&Prothero(1e9), 0.0, 2.0, &mut y, tol(0.0, 7))
            .unwrap_err();
        assert!(
            matches!(
                e.cause,
                FailureCause::WorkLimit {
                    steps: 7,
                    limit: 7,
                    ..
                }
            ),
            "{:?}",
            e.cause
        );
        assert_eq!(s.counters.accepted + s.counters.rejected, 7);
        // The implicit method is not stability-limited, so only its accuracy needs small
        // steps: at a tolerance of 1e-10 they fall below 5e-4 s (the first is 1e-3 s).
        let e = TrBdf2::default()
            .advance(
                &super::tests::Osc(10.0),
                0.0,
                1.0,
                &mut [1.0, 0.0],
                Tolerance {
                    relative: 1e-10,
                    max_step: 1e-2,
                    min_step: 5e-4,
                    max_steps: u64::MAX,
                    max_wall_time: 0.0,
                },
            )
            .unwrap_err();
        assert!(
            matches!(e.cause, FailureCause::StepBelowFloor { h, floor } if floor == 5e-4 && h < 5e-4),
            "{:?}",
            e.cause
        );
    }

    #[test]
    fn trbdf2_reports_a_non_finite_jacobian() {
        struct Inf;
        impl OdeSystem for Inf {
            fn dim(&self) -> usize {
                1
            }
            fn rhs(&self, _t: f64, _y: &[f64], dy: &mut [f64]) {
                dy[0] = f64::INFINITY;
            }
        }
        impl Nominal for Inf {
            fn nominal(&self, _i: usize) -> f64 {
                1.0
            }
        }
        let mut y = [0.5];
        let e = TrBdf2::default()
            .advance(&Inf, 0.0, 1.0, &mut y, tol(1e-10, u64::MAX))
            .unwrap_err();
        assert!(
            matches!(e.cause, FailureCause::NonFiniteState { .. }),
            "{:?}",
            e.cause
        );
        assert_eq!((y[0], e.last_good_time, e.substeps_done), (0.5, 0.0, 0));
    }

    #[test]
    fn rk4_refuses_a_call_over_the_work_limit_before_stepping() {
        let sys = super::tests::Osc(10.0);
        let mut y = [1.0, 0.0];
        let mut r = Rk4::default();
        // 0.1 s in substeps of at most 0.015 s: 7 substeps.
        let e = r
            .advance_observed(&sys, 0.0, 0.1, &mut y, 0.015, 6, 0.0, &mut |_, _| {})
            .unwrap_err();
        assert_eq!(
            e.cause,
            FailureCause::WorkLimit {
                steps: 7,
                rhs_evaluations: 0,
                limit: 6,
                h: 0.1 / 7.0
            }
        );
        assert_eq!((y, e.last_good_time, e.substeps_done), ([1.0, 0.0], 0.0, 0));
        assert_eq!(
            e.cause.to_string(),
            "the call needs 7 substeps of 1.429e-2 s, more than the work limit of 6 steps per call"
        );
        assert_eq!(
            r.advance_observed(&sys, 0.0, 0.1, &mut y, 0.015, 7, 0.0, &mut |_, _| {}),
            Ok(7)
        );
    }

    #[test]
    fn giving_up_names_the_cause() {
        let g = StepControl::give_up;
        assert_eq!(g(1e-9, 0.1, 3, 1e-10, false), Ok(()));
        assert_eq!(
            g(1e-11, 0.1, 3, 1e-10, false),
            Err(FailureCause::StepBelowFloor {
                h: 1e-11,
                floor: 1e-10
            })
        );
        // The relative floor where t + h rounds to t, above the absolute one at large t.
        assert_eq!(
            g(1e-10, 1e6, 3, 1e-10, false),
            Err(FailureCause::StepBelowFloor {
                h: 1e-10,
                floor: 1e-9
            })
        );
        assert_eq!(
            g(1e-6, 0.1, MAX_REJECTIONS + 1, 1e-10, false),
            Err(FailureCause::TooManyRejections {
                count: MAX_REJECTIONS + 1,
                h: 1e-6
            })
        );
        assert_eq!(
            g(1e-11, 0.1, 3, 1e-10, true),
            Err(FailureCause::NonFiniteState { h: 1e-11 })
        );
        assert_eq!(g(1e-11, 0.1, 3, 1e-10, true).map_err(|c| c.to_string()), Err("the state or its derivative turned non-finite (NaN or infinite), at the step size 1.000e-11 s tried last".into()));
    }
}
