//! Implicit integration for the stiff roller-level equations: L-stable, stiffly accurate
//! ESDIRK methods (an explicit first stage, then implicit stages that share one diagonal
//! coefficient gamma and therefore one iteration matrix M = I - h gamma J), solved by modified
//! Newton with the Jacobian and the factorization kept as long as they serve.
//!
//! Tableaus ([`Tableau`]):
//! - TR-BDF2 (Hosea and Shampine, Appl. Numer. Math. 20, 1996): order 2, embedded 3, two
//!   implicit stages;
//! - ESDIRK3(2)4L\[2\]SA (Kennedy and Carpenter, Appl. Numer. Math. 44, 2003, the implicit part
//!   of ARK3(2)4L\[2\]SA): order 3, embedded 2, three implicit stages;
//! - ESDIRK4(3)6L\[2\]SA (the same paper, ARK4(3)6L\[2\]SA): order 4, embedded 3, five implicit
//!   stages.
//!
//! One step, written once:
//! 1. the Jacobian J: kept from earlier steps and communication steps; evaluated anew (finite
//!    differences, one right-hand side per state) only when Newton converged slowly or failed
//!    with it (Hairer and Wanner, Solving ODEs II, IV.8: the strategy of RADAU5);
//! 2. the iteration matrix M = I - h gamma J: factored anew only when J is new or h moved more
//!    than `REFACTOR` away from the h it was factored with (a modified Newton converges with a
//!    slightly wrong M, a new factorization costs more than an iteration);
//! 3. stages: z_i = y + h sum_(j<i) a_ij k_j + h gamma k_i by modified Newton from the
//!    predictor z_i = base_i + h gamma k_(i-1), stopped by Hairer's rate test
//!    (eta ||dz|| <= `NEWTON_TOL`, eta = theta / (1 - theta)); the stage derivative is
//!    k_i = f(z_i), one evaluation more than (z_i - base_i) / (h gamma) but free of the Newton
//!    error divided by h gamma (with it, the error estimate had a floor no step lowers);
//! 4. error: h sum (b_j - b^_j) k_j filtered by M^-1 (Shampine's filter: bounded on stiff
//!    components), weighted RMS norm; PI step control (Gustafsson; Hairer and Wanner
//!    II.4 and IV.2, the PI form with exponents 0.7/k and 0.4/k) with h kept when the proposal
//!    grows it by less than 20 % (no new factorization), and after a Newton failure at a fresh
//!    Jacobian a cap on h that grows by 1.5 per step;
//! 5. the last step ends exactly on t1 (cut to it); the y of a stiffly accurate method is its
//!    last stage.
//!
//! The linear algebra follows the block structure the system declares
//! (`OdeSystem::block`: blocks of states coupled only to the border, the states in no block;
//! the rollers, coupled to one another only through screw, nut and cage): a block-bordered LU
//! (each block's LU, the Schur complement of the border), O(blocks x block^2 x border) instead
//! of O(n^3), and a solve O(n x (block + border)) instead of O(n^2). A Jacobian whose blocks turn
//! out coupled falls back to one dense border (checked at every evaluation).
//!
//! Fixed-step mode (`Esdirk::fixed`): equal substeps no longer than a given h, a fixed
//! number of Newton iterations per stage, the Jacobian refreshed every [`FIXED_JACOBIAN_EVERY`]
//! substeps: a cost per communication step known in advance, for real time.
//!
//! What carries over between calls (the Jacobian, the step of the factorization, the step
//! control) is part of the state: a restored state continues bit-identically. The factorization
//! and the stage vectors are scratch, rebuilt from the state.

use super::block_lu::{store_column, Arrow, BlockLu, Structure};
use crate::ode::{
    run_fixed, AdaptiveMethod, Control, Counters, FailureCause, FixedLimits, FixedMethod,
    Integrator, Nominal, OdeSystem, Settings, StepControl, StepFailure, Tolerance, Tried,
};
use serde::{Deserialize, Serialize};

/// Newton iterations per stage of the fixed-step implicit profile.
pub const FIXED_NEWTON_ITERATIONS: u32 = 2;

/// Largest relative change of h that reuses the factorization.
const REFACTOR: f64 = 0.2;
/// Newton's stopping test, in units of the error tolerance.
const NEWTON_TOL: f64 = 0.01;
/// Newton iterations per stage before the step counts as failed (adaptive mode).
const NEWTON_MAX: u32 = 10;
/// Convergence rate above which the next step evaluates a new Jacobian.
const SLOW_RATE: f64 = 0.3;
/// Fixed-step mode: the weights of the Newton increments' norm (1e-3 of each state's scale
/// plus its magnitude; only their ratio, the contraction rate, is used).
const FIXED_YARDSTICK: f64 = 1e-3;

/// Substeps between Jacobian evaluations in fixed-step mode, counted over calls (and one at
/// the start of a call after one whose Newton contracted slower than `FIXED_SLOW_RATE`: the
/// stiffness of the thread curves grows by orders of magnitude over the ramp).
pub const FIXED_JACOBIAN_EVERY: u64 = 10;
/// Contraction rate of the fixed Newton count above which the next call starts with a new
/// Jacobian (measured on the lumped default experiment at 1 ms: 40 Jacobians in 200 calls
/// instead of 200, the same transmission error to 1e-4 um).
const FIXED_SLOW_RATE: f64 = 0.2;

/// Which ESDIRK method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Tableau {
    /// TR-BDF2, order 2.
    TrBdf2,
    /// ESDIRK3(2)4L\[2\]SA, order 3.
    Esdirk3,
    /// ESDIRK4(3)6L\[2\]SA, order 4.
    Esdirk4,
}

/// The coefficients of an ESDIRK tableau (row-major lower triangle, a[0] = 0).
pub(crate) struct Coefficients {
    pub stages: usize,
    pub gamma: f64,
    pub c: &'static [f64],
    pub a: &'static [&'static [f64]],
    pub b_hat: &'static [f64],
    /// Order of the error estimate's leading term minus one: the step control's exponent is
    /// 1 / (order + 1).
    pub error_order: f64,
}

const TRBDF2_G: f64 = 1.0 - std::f64::consts::FRAC_1_SQRT_2;
const TRBDF2_W: f64 = std::f64::consts::SQRT_2 / 4.0;
const TRBDF2: Coefficients = Coefficients {
    stages: 3,
    gamma: TRBDF2_G,
    c: &[0.0, 2.0 * TRBDF2_G, 1.0],
    a: &[&[], &[TRBDF2_G, TRBDF2_G], &[TRBDF2_W, TRBDF2_W, TRBDF2_G]],
    b_hat: &[
        (1.0 - TRBDF2_W) / 3.0,
        (3.0 * TRBDF2_W + 1.0) / 3.0,
        TRBDF2_G / 3.0,
    ],
    error_order: 2.0,
};

const K3_G: f64 = 1767732205903.0 / 4055673282236.0;
const ESDIRK3: Coefficients = Coefficients {
    stages: 4,
    gamma: K3_G,
    c: &[0.0, 2.0 * K3_G, 3.0 / 5.0, 1.0],
    a: &[
        &[],
        &[K3_G, K3_G],
        &[
            2746238789719.0 / 10658868560708.0,
            -640167445237.0 / 6845629431997.0,
            K3_G,
        ],
        &[
            1471266399579.0 / 7840856788654.0,
            -4482444167858.0 / 7529755066697.0,
            11266239266428.0 / 11593286722821.0,
            K3_G,
        ],
    ],
    b_hat: &[
        2756255671327.0 / 12835298489170.0,
        -10771552573575.0 / 22201958757719.0,
        9247589265047.0 / 10645013368117.0,
        2193209047091.0 / 5459859503100.0,
    ],
    error_order: 2.0,
};

const ESDIRK4: Coefficients = Coefficients {
    stages: 6,
    gamma: 0.25,
    c: &[0.0, 0.5, 83.0 / 250.0, 31.0 / 50.0, 17.0 / 20.0, 1.0],
    a: &[
        &[],
        &[0.25, 0.25],
        &[8611.0 / 62500.0, -1743.0 / 31250.0, 0.25],
        &[
            5012029.0 / 34652500.0,
            -654441.0 / 2922500.0,
            174375.0 / 388108.0,
            0.25,
        ],
        &[
            15267082809.0 / 155376265600.0,
            -71443401.0 / 120774400.0,
            730878875.0 / 902184768.0,
            2285395.0 / 8070912.0,
            0.25,
        ],
        &[
            82889.0 / 524892.0,
            0.0,
            15625.0 / 83664.0,
            69875.0 / 102672.0,
            -2260.0 / 8211.0,
            0.25,
        ],
    ],
    b_hat: &[
        4586570599.0 / 29645900160.0,
        0.0,
        178811875.0 / 945068544.0,
        814220225.0 / 1159782912.0,
        -3700637.0 / 11593932.0,
        61727.0 / 225920.0,
    ],
    error_order: 3.0,
};

impl Tableau {
    pub(crate) fn coefficients(self) -> &'static Coefficients {
        match self {
            Tableau::TrBdf2 => &TRBDF2,
            Tableau::Esdirk3 => &ESDIRK3,
            Tableau::Esdirk4 => &ESDIRK4,
        }
    }
}

/// An ESDIRK integrator: the tableau, what carries over between calls (step control, the
/// Jacobian and the step it was factored at), and scratch. A clone copies the first two and
/// rebuilds the factorization from them when it next steps.
/// Saved (serde): the tableau, the step control, the Jacobian's values, the Newton memory and
/// the counts; the rest is scratch or lives within a call ([`Esdirk::restored`] rebuilds it).
#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct Esdirk {
    tableau: Tableau,
    /// Proposed next step (0: not started); part of the state.
    pub step: f64,
    /// Error norm and size of the last accepted step (predictive control; 0: none).
    last_error: f64,
    last_step: f64,
    pub counters: Counters,
    /// Jacobian evaluations, factorizations.
    pub jacobians: u64,
    pub factorizations: u64,
    /// The Jacobian (empty: none yet), its structure, and whether the next step must
    /// evaluate it anew (Newton converged slowly with it).
    #[serde(skip)]
    structure: Structure,
    /// The declared structure turned out coupled: dense from then on.
    dense: bool,
    jac: Arrow,
    jac_stale: bool,
    /// The h gamma the factorization is of (NaN: none) and the last Newton rate (eta memory).
    factored: f64,
    rate: f64,
    /// Fixed-step mode: the largest contraction rate of the last Newton iteration over the
    /// last call (part of the state: it decides the next call's Jacobian) and over the call
    /// before (at or above 1 in both: the fixed count does not converge).
    pub unconverged: f64,
    #[serde(skip)]
    pub previous_unconverged: f64,
    /// Within a call: the Jacobian is fresh (evaluated since the last accepted step), the
    /// step before was rejected, the cap on h after a Newton failure at a fresh Jacobian, the
    /// error norm and Newton rate of the step tried last, and the evaluations at the call's
    /// start.
    #[serde(skip)]
    fresh: bool,
    #[serde(skip)]
    rejected_last: bool,
    #[serde(skip)]
    newton_limit: f64,
    #[serde(skip)]
    tried: (f64, f64),
    #[serde(skip)]
    evaluations_at_start: u64,
    // Scratch.
    #[serde(skip)]
    lu: BlockLu,
    #[serde(skip)]
    lu_valid: bool,
    #[serde(skip)]
    k: Vec<Vec<f64>>,
    #[serde(skip)]
    z: Vec<f64>,
    #[serde(skip)]
    base: Vec<f64>,
    #[serde(skip)]
    delta: Vec<f64>,
    #[serde(skip)]
    f: Vec<f64>,
    #[serde(skip)]
    f0: Vec<f64>,
    #[serde(skip)]
    work: Vec<f64>,
    /// Each state's error scale (Nominal), read once per call.
    #[serde(skip)]
    nominal: Vec<f64>,
}

impl Clone for Esdirk {
    fn clone(&self) -> Self {
        Esdirk {
            structure: self.structure.clone(),
            jac: self.jac.clone(),
            ..Esdirk::new(self.tableau)
        }
        .with_control_of(self)
    }
}

impl Default for Esdirk {
    fn default() -> Self {
        Esdirk::new(Tableau::TrBdf2)
    }
}

/// How a stage's Newton iteration ended.
enum Newton {
    Converged {
        rate: f64,
    },
    /// Diverged, too slow, or out of iterations; `non_finite` if values turned non-finite.
    Failed {
        non_finite: bool,
    },
}

impl Esdirk {
    /// A fresh integrator with no Jacobian.
    pub fn new(tableau: Tableau) -> Esdirk {
        Esdirk {
            tableau,
            step: 0.0,
            last_error: 0.0,
            last_step: 0.0,
            counters: Counters::default(),
            jacobians: 0,
            factorizations: 0,
            structure: Structure::default(),
            dense: false,
            jac: Arrow::default(),
            jac_stale: true,
            factored: f64::NAN,
            rate: 1.0,
            unconverged: 0.0,
            previous_unconverged: 0.0,
            fresh: false,
            rejected_last: false,
            newton_limit: f64::INFINITY,
            tried: (0.0, 0.0),
            evaluations_at_start: 0,
            lu: BlockLu::default(),
            lu_valid: false,
            k: Vec::new(),
            z: Vec::new(),
            base: Vec::new(),
            delta: Vec::new(),
            f: Vec::new(),
            f0: Vec::new(),
            work: Vec::new(),
            nominal: Vec::new(),
        }
    }

    /// The method's tableau.
    pub(crate) fn tableau(&self) -> Tableau {
        self.tableau
    }

    fn with_control_of(mut self, o: &Esdirk) -> Esdirk {
        (self.step, self.last_error, self.last_step) = (o.step, o.last_error, o.last_step);
        (self.counters, self.jacobians, self.factorizations) =
            (o.counters, o.jacobians, o.factorizations);
        (self.jac_stale, self.factored, self.rate) = (o.jac_stale, o.factored, o.rate);
        self.dense = o.dense;
        self.unconverged = o.unconverged;
        self
    }

    /// Sizes the scratch to the system and builds its structure (after a restore, with the
    /// Jacobian values it brought).
    fn fit_to<S: OdeSystem + Nominal>(&mut self, sys: &S) {
        let n = sys.dim();
        self.fit(n);
        for (i, v) in self.nominal.iter_mut().enumerate() {
            *v = sys.nominal(i);
        }
        if self.structure.dim() != n {
            self.structure = if self.dense {
                Structure::dense(n)
            } else {
                Structure::of(sys)
            };
            let values = std::mem::take(&mut self.jac.values);
            self.jac = Arrow::new(&self.structure);
            if values.len() == self.jac.values.len() {
                self.jac.values = values;
            } else {
                self.jac.values.clear();
            }
            self.lu_valid = false;
        }
    }

    fn fit(&mut self, n: usize) {
        let stages = self.tableau.coefficients().stages;
        if self.k.len() != stages {
            self.k = vec![Vec::new(); stages];
        }
        for v in self.k.iter_mut().chain([
            &mut self.z,
            &mut self.base,
            &mut self.delta,
            &mut self.f,
            &mut self.f0,
            &mut self.work,
            &mut self.nominal,
        ]) {
            if v.len() != n {
                *v = vec![0.0; n];
            }
        }
    }

    #[allow(clippy::needless_range_loop)] // columns indexed with the state
    /// Finite-difference Jacobian at (t, y) with f(t, y) in `f0`, into the block layout. The
    /// border's columns take one evaluation each; a block's columns, when the system offers
    /// [`OdeSystem::rhs_block`], one evaluation of that block's terms each (a roller's share of
    /// the cost), else one full evaluation each. A coupling between blocks found in it turns
    /// the structure dense (and evaluates again).
    #[allow(clippy::needless_range_loop)] // columns indexed with the state
    fn jacobian<S: OdeSystem>(&mut self, sys: &S, t: f64, y: &[f64]) -> bool {
        let n = sys.dim();
        loop {
            if self.jac.values.len() != self.structure.stored() {
                self.jac = Arrow::new(&self.structure);
                self.lu = BlockLu::default();
            }
            let st = &self.structure;
            let mut coupled = false;
            self.work[..n].copy_from_slice(&y[..n]);
            // Block 0's own terms at y: whether the system offers them, and block 0's base.
            let masked = !st.blocks.is_empty() && sys.rhs_block(0, t, &y[..n], &mut self.base[..n]);
            let mut evaluations = masked as u64;
            for j in 0..n {
                if masked && st.owner[j].0 != usize::MAX {
                    continue;
                }
                let yj = y[j];
                // sqrt(eps) times the state's magnitude or, for a small one, its scale (a floor
                // of 1e-14 left a rate's damping force at rounding level).
                let dh = 1.5e-8 * yj.abs().max(self.nominal[j]);
                self.work[j] = yj + dh;
                sys.rhs(t, &self.work[..n], &mut self.f[..n]);
                evaluations += 1;
                self.work[j] = yj;
                coupled |= store_column(st, &mut self.jac, &self.f[..n], &self.f0[..n], j, dh);
            }
            if masked {
                for (k, &(start, len)) in st.blocks.iter().enumerate() {
                    if k > 0 {
                        sys.rhs_block(k, t, &self.work[..n], &mut self.base[..n]);
                        evaluations += 1;
                    }
                    for j in start..start + len {
                        let yj = y[j];
                        let dh = 1.5e-8 * yj.abs().max(self.nominal[j]);
                        self.work[j] = yj + dh;
                        sys.rhs_block(k, t, &self.work[..n], &mut self.f[..n]);
                        evaluations += 1;
                        self.work[j] = yj;
                        coupled |=
                            store_column(st, &mut self.jac, &self.f[..n], &self.base[..n], j, dh);
                    }
                }
            }
            self.counters.rhs_evaluations += evaluations;
            self.jacobians += 1;
            self.jac_stale = false;
            self.lu_valid = false;
            self.factored = f64::NAN;
            if !coupled {
                return self.jac.values.iter().all(|v| v.is_finite());
            }
            self.structure = Structure::dense(n);
            self.dense = true;
        }
    }

    /// Factors I - hg J unless it is factored at an hg within [`REFACTOR`] of it (a restored
    /// state rebuilds that factorization, at the same hg: the same bits, not counted).
    fn factor(&mut self, hg: f64) -> bool {
        if ((hg / self.factored) - 1.0).abs() <= REFACTOR {
            if !self.lu_valid {
                self.lu_valid = self.lu.factor(&self.structure, &self.jac, self.factored);
            }
            return self.lu_valid;
        }
        self.factorizations += 1;
        self.factored = hg;
        self.lu_valid = self.lu.factor(&self.structure, &self.jac, hg);
        self.lu_valid
    }

    /// A deserialized [`Esdirk`] checked and made a working one of `tableau`: the step
    /// control, the Jacobian's values (the structure follows at the next step from the
    /// system; a Jacobian whose size does not fit it is evaluated anew), the Newton memory and
    /// the counts from `saved`, the rest as [`Esdirk::new`] has it. Err for another tableau or
    /// invalid values.
    pub(crate) fn restored(saved: &Esdirk, tableau: Tableau) -> Result<Esdirk, String> {
        if saved.tableau != tableau {
            return Err(format!(
                "state was saved by {:?}, this model integrates with {tableau:?}",
                saved.tableau
            ));
        }
        let valid = saved.step.is_finite()
            && saved.step >= 0.0
            && saved.last_step.is_finite()
            && saved.last_step >= 0.0
            && saved.last_error.is_finite()
            && saved.last_error >= 0.0
            && (saved.factored.is_nan() || saved.factored.is_finite())
            && saved.rate.is_finite()
            && saved.rate >= 0.0
            && saved.unconverged.is_finite()
            && saved.unconverged >= 0.0
            && saved.jac.values.iter().all(|v| v.is_finite());
        if !valid {
            return Err("state holds an invalid implicit-solver state".into());
        }
        let mut e = Esdirk::new(tableau).with_control_of(saved);
        e.jac = Arrow {
            values: saved.jac.values.clone(),
            ..Arrow::default()
        };
        Ok(e)
    }

    /// Solves z = base + hg f(t, z) by modified Newton from the z in place, with at most
    /// `max_iter` iterations (`fixed`: exactly that many, no test).
    #[allow(clippy::too_many_arguments)]
    fn stage<S: OdeSystem + Nominal>(
        &mut self,
        sys: &S,
        t: f64,
        hg: f64,
        rtol: f64,
        max_iter: u32,
        fixed: bool,
    ) -> Newton {
        let n = sys.dim();
        let mut previous = f64::NAN;
        let mut eta = self.rate.max(1e-16).powf(0.8);
        for it in 0..max_iter {
            sys.rhs(t, &self.z[..n], &mut self.f[..n]);
            self.counters.rhs_evaluations += 1;
            for i in 0..n {
                self.delta[i] = self.base[i] + hg * self.f[i] - self.z[i];
            }
            self.lu.solve(&self.structure, &mut self.delta[..n]);
            let mut norm = 0.0;
            for i in 0..n {
                self.z[i] += self.delta[i];
                let sc = rtol * (self.nominal[i] + self.z[i].abs());
                norm += (self.delta[i] / sc).powi(2);
            }
            let norm = (norm / n as f64).sqrt();
            if !norm.is_finite() {
                return Newton::Failed { non_finite: true };
            }
            if fixed {
                // The contraction of the last iteration against the one before.
                if it + 1 == max_iter && it > 0 {
                    eta = norm / previous;
                }
                previous = norm;
                continue;
            }
            if it > 0 {
                let theta = norm / previous;
                if theta >= 0.99 {
                    return Newton::Failed { non_finite: false };
                }
                eta = theta / (1.0 - theta);
                // Would not converge within the iterations left (Hairer and Wanner IV.8).
                if theta.powi((max_iter - 1 - it) as i32) / (1.0 - theta) * norm > NEWTON_TOL
                    && it + 1 < max_iter
                    && theta > 0.5
                {
                    return Newton::Failed { non_finite: false };
                }
                self.rate = theta;
            }
            if eta * norm <= NEWTON_TOL || norm <= 1e-12 {
                return Newton::Converged {
                    rate: if it == 0 { 0.0 } else { self.rate },
                };
            }
            previous = norm;
        }
        if fixed {
            // The last contraction rate: at or above 1 the fixed count does not converge.
            Newton::Converged {
                rate: if max_iter > 1 && previous > 1e-12 {
                    eta
                } else {
                    0.0
                },
            }
        } else {
            Newton::Failed { non_finite: false }
        }
    }

    #[allow(clippy::needless_range_loop)] // stage arrays indexed together
    /// One step of size h from (t, y) with f(t, y) in f0 into z; Ok(error norm) or the Newton
    /// failure. `fixed`: Newton iterations per stage, no convergence test.
    fn attempt<S: OdeSystem + Nominal>(
        &mut self,
        sys: &S,
        t: f64,
        h: f64,
        y: &[f64],
        rtol: f64,
        fixed: Option<u32>,
    ) -> Result<(f64, f64), bool> {
        let n = sys.dim();
        let co = self.tableau.coefficients();
        let hg = h * co.gamma;
        if !self.factor(hg) {
            return Err(!self.jac.values.iter().all(|v| v.is_finite()));
        }
        self.k[0][..n].copy_from_slice(&self.f0[..n]);
        let mut worst_rate: f64 = 0.0;
        for s in 1..co.stages {
            let a = co.a[s];
            for i in 0..n {
                let mut acc = y[i];
                for (j, aj) in a.iter().enumerate().take(s) {
                    acc += h * aj * self.k[j][i];
                }
                self.base[i] = acc;
                self.z[i] = acc + hg * self.k[s - 1][i];
            }
            let (iters, is_fixed) = match fixed {
                Some(m) => (m, true),
                None => (NEWTON_MAX, false),
            };
            match self.stage(sys, t + co.c[s] * h, hg, rtol, iters, is_fixed) {
                Newton::Converged { rate } => worst_rate = worst_rate.max(rate),
                Newton::Failed { non_finite } => return Err(non_finite),
            }
            // k_i = f(z_i): an evaluation more than (z_i - base_i) / (h gamma), whose Newton
            // error, divided by h gamma, left an error estimate that no step size lowers
            // (measured: the steps collapsed below 1e-11 s on the roller level).
            sys.rhs(t + co.c[s] * h, &self.z[..n], &mut self.k[s][..n]);
            self.counters.rhs_evaluations += 1;
        }
        // Error estimate h sum (b - b^) k, b the last row of a (stiffly accurate), filtered.
        let b = co.a[co.stages - 1];
        for i in 0..n {
            let mut e = 0.0;
            for j in 0..co.stages {
                e += (b[j] - co.b_hat[j]) * self.k[j][i];
            }
            self.delta[i] = h * e;
        }
        self.lu.solve(&self.structure, &mut self.delta[..n]);
        let mut sum = 0.0;
        for i in 0..n {
            // StepControl::norm with the scales read once per call.
            let sc = rtol * (self.nominal[i] + y[i].abs().max(self.z[i].abs()));
            sum += (self.delta[i] / sc).powi(2);
        }
        let err = (sum / n as f64).sqrt();
        Ok((
            if err.is_finite() { err } else { f64::INFINITY },
            worst_rate,
        ))
    }

    /// Advances `y` from `t0` to exactly `t1` in equal substeps no longer than `max_step`,
    /// [`FIXED_NEWTON_ITERATIONS`] iterations per stage, no error control: a cost known in
    /// advance (a Jacobian every [`FIXED_JACOBIAN_EVERY`] substeps, counted over calls, and a
    /// factorization when it or the substep changes). Refuses a call of more than
    /// `max_substeps` substeps before any work, like RK4, and stops past the wall-clock limit
    /// like it; a non-finite state fails the substep ([`run_fixed`] with this method's
    /// substep).
    pub fn fixed<S: OdeSystem + Nominal>(
        &mut self,
        sys: &S,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        limits: FixedLimits,
        observe: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<u64, StepFailure> {
        run_fixed(self, sys, t0, t1, y, limits, observe)
    }

    /// PI control of the step after an accepted step h with error norm `err` (Gustafsson;
    /// Hairer and Wanner IV.2, eq. 2.43c with the exponents 0.7/k and 0.4/k, k = error order
    /// + 1), capped after a Newton failure, h kept when it would grow by less than 20 %.
    fn next_step(&mut self, h: f64, err: f64, last: bool) -> f64 {
        let exponent = 1.0 / (self.tableau.coefficients().error_order + 1.0);
        let e = err.max(1e-10);
        let mut quot = (e.powf(0.7 * exponent) / 0.9).clamp(0.2, 5.0);
        if self.last_error > 0.0 {
            quot = (quot / self.last_error.powf(0.4 * exponent)).clamp(0.2, 5.0);
        }
        let mut proposal = (h / quot).min(self.newton_limit);
        if self.rejected_last {
            proposal = proposal.min(h);
        }
        self.newton_limit *= 1.5;
        if proposal >= h && proposal <= 1.2 * h {
            proposal = h;
        }
        self.last_step = h;
        self.last_error = e.max(1e-4);
        self.step = if last {
            proposal.max(self.step)
        } else {
            proposal
        };
        self.step
    }
}

impl<S: OdeSystem + Nominal> AdaptiveMethod<S> for Esdirk {
    fn begin(&mut self, sys: &S, t0: f64, y: &[f64]) {
        let n = sys.dim();
        self.fit_to(sys);
        sys.rhs(t0, &y[..n], &mut self.f0[..n]);
        self.counters.rhs_evaluations += 1;
        self.fresh = false;
        self.rejected_last = false;
        // After a Newton failure at a fresh Jacobian, the step grows back by 1.5 per step.
        self.newton_limit = f64::INFINITY;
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
        let fail = |cause: FailureCause| StepFailure {
            last_good_time: t,
            substeps_done: accepted,
            cause,
        };
        if self.jac_stale || self.jac.values.is_empty() {
            if !self.jacobian(sys, t, y) {
                return Err(fail(FailureCause::NonFiniteState { h }));
            }
            self.fresh = true;
        }
        match self.attempt(sys, t, h, y, tol.relative, None) {
            Err(non_finite) => {
                // Newton failed: a new Jacobian first, then a smaller step.
                self.counters.rejected += 1;
                *streak += 1;
                let mut h = h;
                if self.fresh {
                    h *= 0.25;
                    self.newton_limit = h;
                } else {
                    self.jac_stale = true;
                }
                StepControl::give_up(h, t, *streak, tol.min_step, non_finite).map_err(fail)?;
                self.rejected_last = true;
                Ok(Tried::Retry(h))
            }
            Ok((err, rate)) if err <= 1.0 => {
                self.tried = (err, rate);
                Ok(Tried::Passed)
            }
            Ok((err, _)) => {
                let exponent = 1.0 / (self.tableau.coefficients().error_order + 1.0);
                let control = StepControl { exponent };
                let h = control.reject(
                    &mut self.counters,
                    streak,
                    h,
                    err,
                    !err.is_finite(),
                    t,
                    accepted,
                    tol.min_step,
                )?;
                self.step = h;
                self.rejected_last = true;
                // The error filter M^-1 needs a current J: with a stale one (a stiffness
                // from before a stick-slip or contact change) it leaves the stiff
                // components' estimate unfiltered (Hairer and Wanner IV.8: RADAU5 also
                // evaluates J anew after a rejection).
                if !self.fresh {
                    self.jac_stale = true;
                }
                Ok(Tried::Retry(h))
            }
        }
    }

    fn reached(&self) -> &[f64] {
        &self.z
    }

    fn accept(&mut self, h: f64, last: bool) -> f64 {
        let n = self.z.len();
        let stages = self.tableau.coefficients().stages;
        let (f0, k) = (&mut self.f0, &self.k);
        f0[..n].copy_from_slice(&k[stages - 1][..n]);
        self.counters.accepted += 1;
        self.fresh = false;
        let (err, rate) = self.tried;
        let next = self.next_step(h, err, last);
        self.rejected_last = false;
        if rate > SLOW_RATE {
            self.jac_stale = true;
        }
        next
    }
}

impl<S: OdeSystem + Nominal> FixedMethod<S> for Esdirk {
    fn begin(&mut self, sys: &S, t0: f64, y: &[f64]) {
        let n = sys.dim();
        self.fit_to(sys);
        sys.rhs(t0, &y[..n], &mut self.f0[..n]);
        self.counters.rhs_evaluations += 1;
        self.evaluations_at_start = self.counters.rhs_evaluations;
        self.previous_unconverged = self.unconverged;
        self.unconverged = 0.0;
    }

    fn evaluations_in_call(&self, _substeps: u64) -> u64 {
        self.counters.rhs_evaluations - self.evaluations_at_start
    }

    fn substep(
        &mut self,
        sys: &S,
        i: u64,
        t: f64,
        t_end: f64,
        y: &mut [f64],
    ) -> Result<(), FailureCause> {
        let n = sys.dim();
        let h = t_end - t;
        // A Jacobian every FIXED_JACOBIAN_EVERY substeps (counted over calls), and at a
        // call's start when Newton contracted slowly in the call before: a bounded cost.
        let refresh = self.jac.values.is_empty()
            || self.counters.accepted.is_multiple_of(FIXED_JACOBIAN_EVERY)
            || (i == 0 && self.previous_unconverged > FIXED_SLOW_RATE);
        if refresh && !self.jacobian(sys, t, y) {
            return Err(FailureCause::NonFiniteState { h });
        }
        let ok = match self.attempt(sys, t, h, y, FIXED_YARDSTICK, Some(FIXED_NEWTON_ITERATIONS)) {
            Ok((_, last_increment)) => {
                self.unconverged = self.unconverged.max(last_increment);
                self.z[..n].iter().all(|v| v.is_finite())
            }
            Err(_) => false,
        };
        if !ok {
            return Err(FailureCause::NonFiniteState { h });
        }
        y[..n].copy_from_slice(&self.z[..n]);
        let stages = self.tableau.coefficients().stages;
        let kl = &self.k[stages - 1];
        self.f0[..n].copy_from_slice(&kl[..n]);
        self.counters.accepted += 1;
        Ok(())
    }
}

impl Integrator for Esdirk {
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

    fn control(&self) -> Control {
        Control {
            step: self.step,
            last_error: if self.last_error > 0.0 {
                self.last_error
            } else {
                1e-4
            },
            counters: self.counters,
        }
    }

    fn set_control(&mut self, c: Control) {
        (self.step, self.counters) = (c.step, c.counters);
        self.last_error = if c.last_error == 1e-4 {
            0.0
        } else {
            c.last_error
        };
    }

    fn linear_algebra(&self) -> (u64, u64) {
        (self.jacobians, self.factorizations)
    }
}

/// The fixed-step implicit profile: TR-BDF2 in equal substeps with
/// [`FIXED_NEWTON_ITERATIONS`] Newton iterations per stage ([`Esdirk::fixed`]).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub(crate) struct FixedImplicit(pub(crate) Esdirk);

impl Integrator for FixedImplicit {
    fn advance_to<S: OdeSystem + Nominal>(
        &mut self,
        sys: &S,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        settings: &Settings,
        observe: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<u64, StepFailure> {
        let limits = FixedLimits {
            max_step: settings.fixed_step,
            max_substeps: settings.max_steps,
            max_wall_time: settings.max_wall_time,
        };
        self.0.fixed(sys, t0, t1, y, limits, observe)
    }

    fn control(&self) -> Control {
        self.0.control()
    }

    fn set_control(&mut self, c: Control) {
        self.0.set_control(c)
    }

    fn linear_algebra(&self) -> (u64, u64) {
        self.0.linear_algebra()
    }

    /// The substep bound, the counters of the substeps.
    fn step_size(&self, settings: &Settings) -> f64 {
        settings.fixed_step
    }

    fn unconverged(&self) -> f64 {
        if self.0.previous_unconverged >= 1.0 {
            self.0.unconverged
        } else {
            0.0
        }
    }
}

/// The Jacobian of `sys` at (t, y) as the implicit methods evaluate it (block by block where
/// the system offers its blocks' own terms) and by plain finite differences over every column,
/// both dense row-major: for tests of a system's block structure.
#[doc(hidden)]
pub(crate) fn jacobians_both_ways<S: OdeSystem + Nominal>(
    sys: &S,
    t: f64,
    y: &[f64],
) -> (Vec<f64>, Vec<f64>, bool) {
    /// The same system without its blocks' own terms.
    struct Plain<'a, S>(&'a S);
    impl<S: OdeSystem> OdeSystem for Plain<'_, S> {
        fn dim(&self) -> usize {
            self.0.dim()
        }
        fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
            self.0.rhs(t, y, dy)
        }
        fn block(&self, k: usize) -> Option<(usize, usize)> {
            self.0.block(k)
        }
    }
    impl<S: Nominal> Nominal for Plain<'_, S> {
        fn nominal(&self, i: usize) -> f64 {
            self.0.nominal(i)
        }
    }
    fn dense<S: OdeSystem + Nominal>(sys: &S, t: f64, y: &[f64]) -> (Vec<f64>, bool) {
        let n = sys.dim();
        let mut e = Esdirk::default();
        e.fit_to(sys);
        sys.rhs(t, y, &mut e.f0);
        assert!(e.jacobian(sys, t, y));
        let st = &e.structure;
        let s = st.border.len();
        let mut out = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let (bi, li) = st.owner[i];
                let (bj, lj) = st.owner[j];
                out[i * n + j] = if bi == usize::MAX {
                    e.jac.values[e.jac.border_offset + li * n + j]
                } else {
                    let (_, len) = st.blocks[bi];
                    let row = e.jac.offsets[bi] + li * (len + s);
                    if bj == usize::MAX {
                        e.jac.values[row + len + lj]
                    } else if bj == bi {
                        e.jac.values[row + lj]
                    } else {
                        0.0
                    }
                };
            }
        }
        (out, e.dense)
    }
    let (a, dense_a) = dense(sys, t, y);
    let (b, _) = dense(&Plain(sys), t, y);
    (a, b, dense_a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::explicit::tests::Osc;

    /// The order conditions of each tableau, to rounding: row sums equal c; b (the last row,
    /// stiffly accurate) to its order, b^ to the embedded order (Hairer, Norsett and Wanner I,
    /// II.2, Table 2.2).
    #[test]
    fn tableaus_meet_their_order_conditions() {
        for (t, p, q) in [
            (Tableau::TrBdf2, 2, 3),
            (Tableau::Esdirk3, 3, 2),
            (Tableau::Esdirk4, 4, 3),
        ] {
            let co = t.coefficients();
            let s = co.stages;
            let a = |i: usize, j: usize| co.a[i].get(j).copied().unwrap_or(0.0);
            for i in 1..s {
                let row: f64 = (0..=i).map(|j| a(i, j)).sum();
                assert!((row - co.c[i]).abs() < 1e-12, "{t:?} row {i}");
                assert!((a(i, i) - co.gamma).abs() < 1e-15, "{t:?} diagonal {i}");
            }
            let b: Vec<f64> = (0..s).map(|j| a(s - 1, j)).collect();
            let check = |w: &[f64], order: usize| -> Vec<f64> {
                let c = co.c;
                let ac: Vec<f64> = (0..s)
                    .map(|i| (0..s).map(|j| a(i, j) * c[j]).sum())
                    .collect();
                let ac2: Vec<f64> = (0..s)
                    .map(|i| (0..s).map(|j| a(i, j) * c[j] * c[j]).sum())
                    .collect();
                let aac: Vec<f64> = (0..s)
                    .map(|i| (0..s).map(|j| a(i, j) * ac[j]).sum())
                    .collect();
                let dot = |u: &dyn Fn(usize) -> f64| (0..s).map(|i| w[i] * u(i)).sum::<f64>();
                let mut r = vec![dot(&|_| 1.0) - 1.0];
                if order >= 2 {
                    r.push(dot(&|i| c[i]) - 0.5);
                }
                if order >= 3 {
                    r.push(dot(&|i| c[i] * c[i]) - 1.0 / 3.0);
                    r.push(dot(&|i| ac[i]) - 1.0 / 6.0);
                }
                if order >= 4 {
                    r.push(dot(&|i| c[i].powi(3)) - 0.25);
                    r.push(dot(&|i| c[i] * ac[i]) - 0.125);
                    r.push(dot(&|i| ac2[i]) - 1.0 / 12.0);
                    r.push(dot(&|i| aac[i]) - 1.0 / 24.0);
                }
                r
            };
            for (w, order, name) in [(&b[..], p, "b"), (co.b_hat, q, "b^")] {
                for (k, r) in check(w, order).iter().enumerate() {
                    assert!(r.abs() < 1e-10, "{t:?} {name} condition {k}: {r:e}");
                }
            }
        }
    }

    /// Global error against the tolerance on the harmonic oscillator: each method's error
    /// falls with the tolerance, and the higher orders need fewer steps at the same tolerance.
    #[test]
    fn every_tableau_converges_with_the_tolerance() {
        let mut steps = Vec::new();
        for t in [Tableau::TrBdf2, Tableau::Esdirk3, Tableau::Esdirk4] {
            let run = |rtol: f64| {
                let mut y = [1.0, 0.0];
                let mut s = Esdirk::new(t);
                let tol = Tolerance {
                    relative: rtol,
                    max_step: 1.0,
                    ..Default::default()
                };
                s.advance(&Osc(10.0), 0.0, 1.0, &mut y, tol).unwrap();
                ((y[0] - 10f64.cos()).abs(), s.counters.accepted)
            };
            let (e1, _) = run(1e-4);
            let (e2, n2) = run(1e-7);
            assert!(e2 < e1 / 30.0 && e2 < 1e-4, "{t:?}: {e1:e} {e2:e}");
            steps.push(n2);
        }
        assert!(steps[2] < steps[0], "{steps:?}");
    }
}
