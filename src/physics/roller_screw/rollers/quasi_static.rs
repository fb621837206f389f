//! The quasi-static roller level (`dynamics.model` 3: one representative roller per phase
//! group, 4: every roller): the roller-level equations of [`RollerTrain`] with massless
//! rollers and engagement bodies, each held in equilibrium under its thread, gear, journal and
//! washer forces at every evaluation of the equations (a singular perturbation of the dynamic
//! models 1 and 2: the rollers' own modes, 20 to 60 kHz and overdamped ones up to 6e5 1/s,
//! are taken as infinitely fast, so that only the members, the cages, the drive and the
//! friction memory are integrated).
//!
//! State: the dynamic models' layout, so that every reader of the state works unchanged, with
//! the rollers' slots holding their reference motion: the orbit angle, spin angle and axial
//! position of a roller's reference (differential), its skew, float, tilt and every rate slot
//! constant (unused), and each thread contact's creep anchor. The reference moves with the
//! rigid kinematics (orbit (r_s w_s + r_n w_n) / 2R, spin by the gears, axial with the member
//! the rollers travel with) plus its displacement over [`RELAXATION`], so that it follows the
//! roller's mean motion (the orbit's creep lag, a drifting spin or axial walk).
//!
//! Unknowns per roller, u = (da, dpsi, dz, gamma_t, e, gamma_r): the roller's displacements
//! from its reference in orbit, spin and axial position, its skew, float and tilt. The rates
//! of the full state are the reference's (the displacements' own rates are neglected:
//! quasi-static); the equations are the six generalized forces (orbit, spin, axial, skew,
//! float, tilt) at zero. Per stage with a compliant long member, the engagement body's
//! displacement from its reference (at the support's velocity) is one more unknown, its
//! equation the body's force balance. Kinetic energy: the members', the cages' and the drive's
//! (massless rollers).
//!
//! Friction (contacts.rs [`super::contacts::CreepMode`]): a rolling (gear) side's creep s is
//! s = g(u) - anchor, g the tangential displacement the roller's displacements make along the
//! contact's slip rows, and the anchor moves at -s' (s' the creep law's at the reference
//! rates: exactly the dynamic models' s' = v - rate s when the displacements do not move).
//! The creep spring N / s0 so holds the roller tangentially (stick, at any speed, and the
//! rolling contact's creepage), the anchor carries the slip. A sliding side does the same
//! while it slides slowly ([`Equilibria::stick`], simulation.rs STICK_BELOW / SLIDE_FROM:
//! the orbit unknown is then the orbit's displacement, held by both sides' creep springs);
//! faster it takes the creep law's steady state, and the orbit unknown is its rate.
//!
//! Solve: Newton on each stage's unknowns, warm-started from the last solution, with a
//! Jacobian by finite differences (each roller's 6 x 6 block from its own contacts only, the
//! engagement body as the border of an arrowhead matrix, solved by its Schur complement) kept
//! until the iteration slows; converged when the scaled increment is below [`TOLERANCE`].
//! The solutions and the Jacobian are part of the simulation's state (saved with it), so a
//! restored state continues bit for bit.

use super::{roller, RollerForces, RollerTrain};
use crate::ode::{Nominal, OdeSystem, MAX_DIM};
use crate::roller_screw::plant::Plant;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;

/// Unknowns per roller.
const UNKNOWNS: usize = 6;
/// The skew unknown, held at zero.
const SKEW: usize = 3;
/// Whether the skew is held at zero (its moment to the cage) rather than solved. Solved, the
/// inverted default loses its equilibrium at 42.2 ms, where the gears open their backlash
/// and the skew keeps only the journals' clearance and the friction at two load centres.
const HOLD_SKEW: bool = true;
/// The generalized force (residual) slot of each unknown.
const ROWS: [usize; UNKNOWNS] = [
    roller::ORBIT_RATE,
    roller::SPIN_RATE,
    roller::AXIAL_RATE,
    roller::SKEW_RATE,
    roller::FLOAT_RATE,
    roller::TILT_RATE,
];
/// Scale of each unknown for the convergence test and the difference steps: 1 urad, 1 urad,
/// 0.1 um, 1 urad, 0.1 um, 1 urad; the engagement body 0.1 um.
const SCALE: [f64; UNKNOWNS] = [1e-3, 1e-6, 1e-7, 1e-6, 1e-7, 1e-6];
/// Scale of the orbit unknown where the sliding sides stick: the orbit displacement, 1 urad.
const STICK_ORBIT_SCALE: f64 = 1e-6;

/// Scale of unknown `k` (its slot within a roller's six) in the mode `stick`.
#[inline(always)]
fn scale(stick: bool, k: usize) -> f64 {
    if stick && k == 0 {
        STICK_ORBIT_SCALE
    } else {
        SCALE[k]
    }
}
/// Time over which a roller's reference motion takes up its displacement \[s\]: slow against
/// the roller's modes (it adds a rate of displacement / RELAXATION to the reference's, well
/// below the creep's sliding threshold), fast against the run.
pub const RELAXATION: f64 = 1e-3;
const ENGAGEMENT_SCALE: f64 = 1e-7;
/// Converged when the largest scaled Newton increment is below this: 1e-16 m on the axial
/// displacement, 1e-7 N on a thread force, far below what the integrators resolve.
pub const TOLERANCE: f64 = 1e-6;
/// Residual forces (and moments over the roller's pitch radius) below which an equilibrium
/// is converged whatever its increment, relative to the held external force (at least 1 N).
const FORCE_FLOOR: f64 = 1e-6;
/// Newton iterations per solve (the Jacobian is refreshed once when they slow).
const MAX_ITERATIONS: usize = 24;
/// Largest Newton step in scaled units (0.1 mm axially, 1 mrad).
const MAX_STEP: f64 = 1e3;
/// Difference step of the Jacobian, times the unknown's scale.
const DIFFERENCE: f64 = 1e-4;
/// Penetration over which the thread flanks' and the gears' damping sets in at the
/// quasi-static level \[m\]: the dynamic models switch it on at contact, a jump in force that
/// no equilibrium could straddle; over 1 nm it changes the forces by less than the damping of
/// a 1 nm approach.
pub const DAMPING_ONSET: f64 = 1e-9;
/// Levenberg-Marquardt parameter relative to a block's largest scaled entry, and its floor
/// for a roller without any contact (N per scaled unit: 10 N/m axially).
const LEVENBERG: f64 = 1e-9;
const LEVENBERG_FLOOR: f64 = 1e-6;

/// The roller's displacements from its reference motion in the state `y` of the equilibrium
/// against the quasi-static state `reference`: orbit, spin, axial, skew, float, tilt.
#[inline(always)]
pub(super) fn deviations(y: &[f64], reference: &[f64], o: usize) -> [f64; 6] {
    [
        roller::ORBIT,
        roller::SPIN,
        roller::AXIAL,
        roller::SKEW,
        roller::FLOAT,
        roller::TILT,
    ]
    .map(|k| y[o + k] - reference[o + k])
}

/// Work counters of the equilibrium solves.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EquilibriumCounters {
    /// Equilibrium solves (one per evaluation of the equations) \[-\].
    pub solves: u64,
    /// Newton iterations, each one evaluation of every contact \[-\].
    pub iterations: u64,
    /// Jacobians formed \[-\].
    pub jacobians: u64,
    /// Evaluations of the contacts for the Jacobians, one roller's (or one stage's) each \[-\].
    pub jacobian_evaluations: u64,
    /// Solves that did not converge (the evaluation returned non-finite rates) \[-\].
    pub failures: u64,
}

/// One stage's unknowns and its arrowhead Jacobian.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
struct StageSolve {
    /// Per roller (alpha', dpsi, dz, gamma_t, e, gamma_r), then the engagement body's
    /// displacement (0 without a compliant member).
    u: Vec<f64>,
    /// Per roller the inverse of its 6 x 6 block D_j, row-major. The Jacobian is by the scaled
    /// unknowns (u / [`SCALE`], the engagement's by [`ENGAGEMENT_SCALE`]).
    inverse: Vec<f64>,
    /// Per roller dR_j / du_e (the border column) and D_j^-1 of it.
    column: Vec<f64>,
    /// Per roller dR_e / du_j (the border row).
    row: Vec<f64>,
    /// D_j^-1 dR_j / du_e.
    solved_column: Vec<f64>,
    /// Schur complement of the engagement unknown, dR_e/du_e - sum row . solved_column.
    schur: f64,
}

/// Every stage's equilibrium: the last solution (the next solve's start), the Jacobian, the
/// counters. Part of the simulation state.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Equilibria {
    stages: Vec<StageSolve>,
    /// The solution before the last, per stage, and the times of the last two solves: the
    /// next solve starts from their linear extrapolation.
    previous: Vec<Vec<f64>>,
    times: [f64; 2],
    /// Whether `stages` hold a Jacobian.
    valid: bool,
    /// Work counters.
    pub counters: EquilibriumCounters,
    /// Newton increments (scratch).
    #[serde(skip)]
    step: Vec<Vec<f64>>,
    /// The solution a failed solve returns to (scratch).
    #[serde(skip)]
    start: Vec<Vec<f64>>,
    /// The last Newton iterate and the increment taken from it (scratch).
    #[serde(skip)]
    back: Vec<Vec<f64>>,
    #[serde(skip)]
    last_step: Vec<Vec<f64>>,
    /// The skew solved instead of held (a copy's, for the hand-over to the dynamic equations:
    /// [`QuasiStatic::expand_free_skew`]).
    #[serde(skip)]
    free_skew: bool,
    /// Whether the sliding sides stick: their creep anchored like the rolling sides' (the
    /// creep law with its memory, the orbit held by the creep springs of both sides, so the
    /// orbit unknown is the orbit's displacement from its reference), rather than at the creep
    /// law's steady state (the orbit unknown its rate). Set by the sliding speed
    /// ([`QuasiStatic::set_sticking`]).
    pub stick: bool,
}

impl Equilibria {
    /// The start of a run: each roller at its reference (the dynamic models' start state,
    /// [`RollerTrain::initial`]), no Jacobian.
    pub(crate) fn start(train: &RollerTrain) -> Equilibria {
        let stages = train
            .stages
            .iter()
            .map(|st| StageSolve {
                u: vec![0.0; UNKNOWNS * st.simulated + 1],
                inverse: vec![0.0; UNKNOWNS * UNKNOWNS * st.simulated],
                column: vec![0.0; UNKNOWNS * st.simulated],
                row: vec![0.0; UNKNOWNS * st.simulated],
                solved_column: vec![0.0; UNKNOWNS * st.simulated],
                schur: 0.0,
            })
            .collect();
        Equilibria {
            stages,
            ..Default::default()
        }
    }

    /// [`Equilibria::start`] for a new stretch of the quasi-static level, the work counters
    /// carried on (they count the whole run, over every switch).
    pub(crate) fn restart(&self, train: &RollerTrain) -> Equilibria {
        Equilibria {
            counters: self.counters,
            ..Equilibria::start(train)
        }
    }

    /// No equilibrium held (the dynamic equations run), only the work counters kept.
    pub(crate) fn released(&self) -> Equilibria {
        Equilibria {
            counters: self.counters,
            ..Equilibria::default()
        }
    }

    /// Whether nothing but the work counters is held (a state of the dynamic equations).
    pub(crate) fn is_released(&self) -> bool {
        *self == self.released()
    }

    /// Whether a restored value fits the plant of `train` and holds finite numbers.
    pub(crate) fn check(&self, stages: &[super::Stage]) -> Result<(), String> {
        let fits = self.stages.len() == stages.len()
            && (self.previous.is_empty()
                || (self.previous.len() == self.stages.len()
                    && self
                        .previous
                        .iter()
                        .zip(&self.stages)
                        .all(|(p, s)| p.len() == s.u.len())))
            && self.times.iter().all(|t| t.is_finite())
            && self.stages.iter().zip(stages).all(|(s, st)| {
                let n = UNKNOWNS * st.simulated;
                s.u.len() == n + 1
                    && s.inverse.len() == UNKNOWNS * n
                    && [&s.column, &s.row, &s.solved_column]
                        .iter()
                        .all(|v| v.len() == n)
            });
        if !fits {
            return Err("the roller equilibria do not fit the plant".into());
        }
        let finite = self.stages.iter().all(|s| {
            s.schur.is_finite()
                && [&s.u, &s.inverse, &s.column, &s.row, &s.solved_column]
                    .iter()
                    .all(|v| v.iter().all(|x| x.is_finite()))
        });
        if !finite {
            return Err("the roller equilibria hold non-finite values".into());
        }
        Ok(())
    }

    /// Sizes the scratch (after a restore, which leaves it empty).
    fn scratch(&mut self) {
        if self.step.len() != self.stages.len() {
            self.step = self.stages.iter().map(|s| vec![0.0; s.u.len()]).collect();
            self.start = self.step.clone();
            self.back = self.step.clone();
            self.last_step = self.step.clone();
        }
    }
}

/// What a stage's reference motion takes from the members at one evaluation.
#[derive(Clone, Copy, Default)]
struct References {
    /// Rigid-body orbit rate, rolling at both pitch points \[rad/s\].
    orbit_rate: f64,
    /// Angular velocity of the mating gear's member \[rad/s\].
    mate_speed: f64,
    /// Axial velocity of the member the rollers travel with \[m/s\].
    carrier_velocity: f64,
    /// Axial velocity of the compliant member's support \[m/s\].
    support_velocity: f64,
}

/// The quasi-static roller level over one communication step: the roller train's equations
/// with the rollers in equilibrium ([`OdeSystem`] of the quasi-static state).
pub(crate) struct QuasiStatic<'a> {
    /// The roller train (its `quasi` is set per evaluation).
    pub train: RollerTrain<'a>,
    /// The equilibria, warm start and Jacobian, updated by every evaluation.
    pub equilibria: &'a RefCell<Equilibria>,
}

impl QuasiStatic<'_> {
    fn references(train: &RollerTrain, y: &[f64], omega: f64) -> [References; 2] {
        let mut r = [References::default(); 2];
        for (i, st) in train.stages.iter().enumerate() {
            let mate = if st.gears.internal {
                &st.nut
            } else {
                &st.screw
            };
            let (carrier, support) = if st.carrier_is_nut {
                (&st.nut, &st.screw)
            } else {
                (&st.screw, &st.nut)
            };
            let (ws, wn) = (
                train.member(&st.screw, y, omega).omega,
                train.member(&st.nut, y, omega).omega,
            );
            r[i] = References {
                orbit_rate: (st.screw_radius * ws + st.nut_radius * wn) / (2.0 * st.orbit_radius()),
                mate_speed: train.member(mate, y, omega).omega,
                carrier_velocity: train.member(carrier, y, omega).vz,
                support_velocity: train.member(support, y, omega).vz,
            };
        }
        r
    }

    /// The gears' kinematic spin rate at orbit rate `orbit` (contacts.rs mesh_end: the mesh
    /// displacement r_bG (th_G - a) + kappa r_br (psi - a) held constant).
    fn spin_rate(st: &super::Stage, orbit: f64, mate_speed: f64) -> f64 {
        let g = &st.gears;
        let kappa = if g.internal { -1.0 } else { 1.0 };
        orbit - g.mating_base_radius * (mate_speed - orbit) / (kappa * g.roller_base_radius)
    }

    /// The full state of the equilibrium `eq` at the quasi-static state `y`.
    fn write_full(
        train: &RollerTrain,
        refs: &[References; 2],
        y: &[f64],
        eq: &Equilibria,
        full: &mut [f64],
    ) {
        let n = train.dim();
        full[..n].copy_from_slice(&y[..n]);
        for (i, st) in train.stages.iter().enumerate() {
            let u = &eq.stages[i].u;
            let r = &refs[i];
            for j in 0..st.simulated {
                let o = train.roller_offset(i, j);
                let uj = &u[UNKNOWNS * j..UNKNOWNS * (j + 1)];
                // Sliding: the orbit is integrated at its own rate, the unknown uj[0] on the
                // rigid one. Sticking: uj[0] is the orbit's displacement from its reference,
                // which takes it up over RELAXATION as the spin's does.
                let orbit_rate = if eq.stick {
                    full[o + roller::ORBIT] = y[o + roller::ORBIT] + uj[0];
                    r.orbit_rate + uj[0] / RELAXATION
                } else {
                    r.orbit_rate + uj[0]
                };
                full[o + roller::ORBIT_RATE] = orbit_rate;
                full[o + roller::SPIN] = y[o + roller::SPIN] + uj[1];
                full[o + roller::SPIN_RATE] =
                    Self::spin_rate(st, orbit_rate, r.mate_speed) + uj[1] / RELAXATION;
                full[o + roller::AXIAL] = y[o + roller::AXIAL] + uj[2];
                full[o + roller::AXIAL_RATE] = r.carrier_velocity;
                full[o + roller::SKEW] = y[o + roller::SKEW] + uj[3];
                full[o + roller::SKEW_RATE] = 0.0;
                full[o + roller::FLOAT] = y[o + roller::FLOAT] + uj[4];
                full[o + roller::FLOAT_RATE] = 0.0;
                full[o + roller::TILT] = y[o + roller::TILT] + uj[5];
                full[o + roller::TILT_RATE] = 0.0;
            }
            let e = train.layout.engagement[i];
            if e != super::NO_SLOT {
                full[e] = y[e] + u[UNKNOWNS * st.simulated];
                full[e + 1] = r.support_velocity;
            }
        }
    }

    /// The equilibrium at the quasi-static state (t, y): the full state into `full`, its
    /// generalized forces into `dy`; returns the drive's generalized force and the dissipated
    /// power, None when Newton does not converge (`eq` then keeps its start).
    pub(crate) fn solve(
        &self,
        t: f64,
        y: &[f64],
        full: &mut [f64],
        dy: &mut [f64],
        eq: &mut Equilibria,
    ) -> Option<(f64, f64)> {
        if !y[..self.train.dim()].iter().all(|x| x.is_finite()) {
            return None;
        }
        let train = RollerTrain {
            quasi: Some(y),
            sticking: eq.stick,
            ..self.train.clone()
        };
        let omega = train.drive_speed(t, y);
        let refs = Self::references(&train, y, omega);
        eq.scratch();
        for (s, st) in eq.start.iter_mut().zip(&eq.stages) {
            s.copy_from_slice(&st.u);
        }
        Self::extrapolate(eq, t);
        eq.counters.solves += 1;
        // Damped Newton with the natural monotonicity test (Deuflhard): a trial point is
        // taken when its Newton increment (with the same Jacobian) is smaller than the last;
        // else the Jacobian is refreshed once, then the step halved.
        let mut refreshed = false;
        let mut last = f64::INFINITY;
        let mut damping = 1.0;
        for _ in 0..MAX_ITERATIONS {
            Self::write_full(&train, &refs, y, eq, full);
            let sums = train.generalized_forces(t, full, dy);
            eq.counters.iterations += 1;
            if !eq.valid {
                Self::jacobian(&train, &refs, t, y, eq, full, dy);
                refreshed = true;
            }
            let norm = Self::newton_step(&train, eq, dy);
            // Converged: the increment below the tolerance, or every residual force below
            // FORCE_FLOOR (at almost no load, where a nearly free roller's float and tilt are
            // barely held and their increments meaningless).
            let floor = FORCE_FLOOR * train.held.external_force.abs().max(1.0);
            if norm < TOLERANCE || Self::residual(&train, dy, HOLD_SKEW && !eq.free_skew) < floor {
                Self::remember(eq, t);
                return Some(sums);
            }
            // Not smaller (NaN included).
            if norm.partial_cmp(&last) != Some(std::cmp::Ordering::Less) {
                if last.is_finite() && !refreshed {
                    // Back to the last point with a fresh Jacobian.
                    eq.valid = false;
                    last = f64::INFINITY;
                    Self::retreat(eq, 0.0);
                    continue;
                }
                if last.is_finite() && damping > 1.0 / 64.0 {
                    damping *= 0.5;
                    Self::retreat(eq, damping);
                    continue;
                }
                if !norm.is_finite() || last.is_finite() {
                    break;
                }
            } else if norm > 0.5 * last && !refreshed {
                // Slow: a fresh Jacobian here.
                eq.valid = false;
                last = f64::INFINITY;
                continue;
            }
            // Take the step (at most MAX_STEP scaled units), remembering where from.
            damping = (MAX_STEP / norm).min(1.0);
            for k in 0..eq.stages.len() {
                eq.back[k].copy_from_slice(&eq.stages[k].u);
                eq.last_step[k].copy_from_slice(&eq.step[k]);
                for (u, d) in eq.stages[k].u.iter_mut().zip(&eq.step[k]) {
                    *u += damping * d;
                }
            }
            last = norm;
        }
        for (s, st) in eq.start.iter().zip(eq.stages.iter_mut()) {
            st.u.copy_from_slice(s);
        }
        eq.valid = false;
        eq.counters.failures += 1;
        None
    }

    /// The start of a solve at time t: the last solution extrapolated linearly from the one
    /// before (when t lies within twice their interval of the last; a solve at the same time,
    /// as a finite-difference column of the integrator's, starts from the last solution).
    fn extrapolate(eq: &mut Equilibria, t: f64) {
        let [last, before] = eq.times;
        let span = last - before;
        // False for NaN too.
        let near = span > 0.0 && (t - last).abs() <= 2.0 * span;
        if eq.previous.len() != eq.stages.len() || !near {
            return;
        }
        let f = (t - last) / span;
        for (s, p) in eq.stages.iter_mut().zip(&eq.previous) {
            for (u, q) in s.u.iter_mut().zip(p) {
                *u += f * (*u - q);
            }
        }
    }

    /// After a converged solve at time t: the solution it started from becomes the one before
    /// (its start, not the extrapolated value), the times shift.
    fn remember(eq: &mut Equilibria, t: f64) {
        if t == eq.times[0] && eq.previous.len() == eq.stages.len() {
            return;
        }
        if eq.previous.len() != eq.stages.len() {
            eq.previous = eq.start.clone();
        } else {
            for (p, s) in eq.previous.iter_mut().zip(&eq.start) {
                p.copy_from_slice(s);
            }
        }
        eq.times = [t, eq.times[0]];
    }

    /// The largest residual force of the equilibrium in `dy` \[N\] (moments over the roller's
    /// pitch radius).
    fn residual(train: &RollerTrain, dy: &[f64], hold_skew: bool) -> f64 {
        let mut r: f64 = 0.0;
        for (i, st) in train.stages.iter().enumerate() {
            let moment = 1.0 / st.roller_radius;
            for j in 0..st.simulated {
                let o = train.roller_offset(i, j);
                for (k, row) in ROWS.iter().enumerate() {
                    if hold_skew && k == SKEW {
                        continue;
                    }
                    // Orbit, spin and tilt are moments.
                    let s = if matches!(k, 0 | 1 | 3 | 5) {
                        moment
                    } else {
                        1.0
                    };
                    let f = (dy[o + row] * s).abs();
                    // NaN compares false: it must not pass as small.
                    r = if f <= r { r } else { f };
                }
            }
            let e = train.layout.engagement[i];
            if e != super::NO_SLOT {
                let f = dy[e + 1].abs();
                r = if f <= r { r } else { f };
            }
        }
        if r.is_nan() {
            f64::INFINITY
        } else {
            r
        }
    }

    /// Back to the last Newton iterate plus `fraction` of the increment taken from it.
    fn retreat(eq: &mut Equilibria, fraction: f64) {
        for k in 0..eq.stages.len() {
            for ((u, b), d) in eq.stages[k]
                .u
                .iter_mut()
                .zip(&eq.back[k])
                .zip(&eq.last_step[k])
            {
                *u = b + fraction * d;
            }
        }
    }

    /// The Newton increments of every stage into `eq.step` from the residuals in `dy`;
    /// returns the largest scaled increment.
    fn newton_step(train: &RollerTrain, eq: &mut Equilibria, dy: &[f64]) -> f64 {
        let hold_skew = HOLD_SKEW && !eq.free_skew;
        let mut norm: f64 = 0.0;
        for (i, st) in train.stages.iter().enumerate() {
            let s = &eq.stages[i];
            let step = &mut eq.step[i];
            let e = train.layout.engagement[i];
            let g = st.simulated;
            // x_j = D_j^-1 R_j.
            for j in 0..g {
                let o = train.roller_offset(i, j);
                let mut r: [f64; UNKNOWNS] = std::array::from_fn(|k| dy[o + ROWS[k]]);
                if hold_skew {
                    r[SKEW] = -s.u[UNKNOWNS * j + SKEW] / scale(eq.stick, SKEW);
                }
                let inv = &s.inverse[UNKNOWNS * UNKNOWNS * j..UNKNOWNS * UNKNOWNS * (j + 1)];
                for k in 0..UNKNOWNS {
                    step[UNKNOWNS * j + k] =
                        (0..UNKNOWNS).map(|l| inv[UNKNOWNS * k + l] * r[l]).sum();
                }
            }
            let de = if e != super::NO_SLOT {
                let coupled: f64 = (0..UNKNOWNS * g).map(|k| s.row[k] * step[k]).sum();
                -(dy[e + 1] - coupled) / s.schur
            } else {
                0.0
            };
            // NaN compares false: an unusable Jacobian or residual ends the solve.
            let mut usable = de.is_finite();
            // In the scaled unknowns, then back.
            for (k, (x, c)) in step.iter_mut().zip(&s.solved_column).enumerate() {
                *x = -*x - c * de;
                usable &= x.is_finite();
                norm = norm.max(x.abs());
                *x *= scale(eq.stick, k % UNKNOWNS);
            }
            norm = norm.max(de.abs());
            step[UNKNOWNS * g] = de * ENGAGEMENT_SCALE;
            if !usable {
                return f64::INFINITY;
            }
        }
        norm
    }

    /// The Jacobian of every stage's residuals by forward differences at `eq`'s solution,
    /// whose residuals `dy` holds (and keeps): each roller's block from its own contacts, the
    /// engagement column from the stage's.
    #[allow(clippy::too_many_arguments)]
    fn jacobian(
        train: &RollerTrain,
        refs: &[References; 2],
        t: f64,
        y: &[f64],
        eq: &mut Equilibria,
        full: &mut [f64],
        dy: &[f64],
    ) {
        let n = train.dim();
        let hold_skew = HOLD_SKEW && !eq.free_skew;
        let mut base = [0.0; MAX_DIM];
        let mut probe = [0.0; MAX_DIM];
        eq.counters.jacobians += 1;
        for i in 0..train.stages.len() {
            let g = train.stages[i].simulated;
            let e = train.layout.engagement[i];
            for j in 0..g {
                let o = train.roller_offset(i, j);
                let masked = RollerTrain {
                    only: Some((i, j)),
                    ..train.clone()
                };
                Self::write_full(train, refs, y, eq, full);
                masked.generalized_forces(t, full, &mut base[..n]);
                let mut block = [0.0; UNKNOWNS * UNKNOWNS];
                for k in 0..UNKNOWNS {
                    let h = DIFFERENCE * scale(eq.stick, k);
                    eq.stages[i].u[UNKNOWNS * j + k] += h;
                    Self::write_full(train, refs, y, eq, full);
                    masked.generalized_forces(t, full, &mut probe[..n]);
                    eq.stages[i].u[UNKNOWNS * j + k] -= h;
                    // Derivatives by the scaled unknowns u / SCALE.
                    for l in 0..UNKNOWNS {
                        block[UNKNOWNS * l + k] =
                            (probe[o + ROWS[l]] - base[o + ROWS[l]]) / DIFFERENCE;
                    }
                    if e != super::NO_SLOT {
                        eq.stages[i].row[UNKNOWNS * j + k] =
                            (probe[e + 1] - base[e + 1]) / DIFFERENCE;
                    }
                }
                eq.counters.jacobian_evaluations += 1 + UNKNOWNS as u64;
                // Levenberg-Marquardt: a roller free in some direction (in the thread
                // clearance at no load, its orbit without friction) has a singular block;
                // lambda keeps it at its last position there, and changes neither the solution
                // nor, at 1e-9 of the largest entry, the convergence where the block is regular.
                // The skew is held at zero (its moment goes to the cage): its row the identity.
                if hold_skew {
                    for k in 0..UNKNOWNS {
                        block[UNKNOWNS * SKEW + k] = if k == SKEW { -1.0 } else { 0.0 };
                    }
                    if e != super::NO_SLOT {
                        eq.stages[i].row[UNKNOWNS * j + SKEW] = 0.0;
                    }
                }
                let lambda = (LEVENBERG * block.iter().fold(0.0f64, |m, x| m.max(x.abs())))
                    .max(LEVENBERG_FLOOR);
                for k in 0..UNKNOWNS {
                    block[UNKNOWNS * k + k] -= lambda;
                }
                let inverse = invert(block).unwrap_or([f64::NAN; UNKNOWNS * UNKNOWNS]);
                eq.stages[i].inverse[UNKNOWNS * UNKNOWNS * j..UNKNOWNS * UNKNOWNS * (j + 1)]
                    .copy_from_slice(&inverse);
            }
            if e != super::NO_SLOT {
                let h = DIFFERENCE * ENGAGEMENT_SCALE;
                eq.stages[i].u[UNKNOWNS * g] += h;
                Self::write_full(train, refs, y, eq, full);
                train.generalized_forces(t, full, &mut probe[..n]);
                eq.stages[i].u[UNKNOWNS * g] -= h;
                eq.counters.jacobian_evaluations += 1;
                let s = &mut eq.stages[i];
                let corner = (probe[e + 1] - dy[e + 1]) / DIFFERENCE;
                let mut schur = corner;
                for j in 0..g {
                    let o = train.roller_offset(i, j);
                    for k in 0..UNKNOWNS {
                        s.column[UNKNOWNS * j + k] = if hold_skew && k == SKEW {
                            0.0
                        } else {
                            (probe[o + ROWS[k]] - dy[o + ROWS[k]]) / DIFFERENCE
                        };
                    }
                    let inv = &s.inverse[UNKNOWNS * UNKNOWNS * j..UNKNOWNS * UNKNOWNS * (j + 1)];
                    for k in 0..UNKNOWNS {
                        let w: f64 = (0..UNKNOWNS)
                            .map(|l| inv[UNKNOWNS * k + l] * s.column[UNKNOWNS * j + l])
                            .sum();
                        s.solved_column[UNKNOWNS * j + k] = w;
                        schur -= s.row[UNKNOWNS * j + k] * w;
                    }
                }
                s.schur = schur;
            }
        }
        Self::write_full(train, refs, y, eq, full);
        // An unusable Jacobian (a singular block, a non-finite difference) is formed again at
        // the next solve; this one fails.
        eq.valid = eq.stages.iter().all(|s| {
            s.schur.is_finite()
                && s.inverse
                    .iter()
                    .chain(&s.solved_column)
                    .all(|x| x.is_finite())
        });
    }

    /// The derivatives of the quasi-static state after a converged solve: the rest of the
    /// equations from the generalized forces in `dy` at the full state, then the rollers' and
    /// engagement bodies' slots: the reference motion's rates, zero for the constant slots.
    fn rates(
        &self,
        (t, y, stick): (f64, &[f64], bool),
        full: &[f64],
        dy: &mut [f64],
        sums: (f64, f64),
    ) {
        let train = RollerTrain {
            quasi: Some(y),
            sticking: stick,
            ..self.train.clone()
        };
        train.accelerations(t, full, dy, sums.0, sums.1);
        for (i, st) in train.stages.iter().enumerate() {
            for j in 0..st.simulated {
                let o = train.roller_offset(i, j);
                dy[o + roller::ORBIT] = full[o + roller::ORBIT_RATE];
                dy[o + roller::SPIN] = full[o + roller::SPIN_RATE];
                dy[o + roller::AXIAL] = full[o + roller::AXIAL_RATE];
                for k in [
                    roller::ORBIT_RATE,
                    roller::SPIN_RATE,
                    roller::AXIAL_RATE,
                    roller::SKEW,
                    roller::SKEW_RATE,
                    roller::FLOAT,
                    roller::FLOAT_RATE,
                    roller::TILT,
                    roller::TILT_RATE,
                ] {
                    dy[o + k] = 0.0;
                }
            }
            let e = train.layout.engagement[i];
            if e != super::NO_SLOT {
                dy[e] = full[e + 1];
                dy[e + 1] = 0.0;
            }
        }
    }

    /// The full state of the equilibrium at (t, y) with a copy of the equilibria (outputs:
    /// reading them never changes the run); None when it does not converge.
    pub(crate) fn expand(&self, t: f64, y: &[f64]) -> Option<Vec<f64>> {
        let mut eq = self.equilibria.borrow().clone();
        let n = self.train.dim();
        let mut full = vec![0.0; n];
        let mut dy = vec![0.0; n];
        self.solve(t, y, &mut full, &mut dy, &mut eq)?;
        Some(full)
    }

    /// [`QuasiStatic::expand`] with the skew solved rather than held, from a fresh Jacobian:
    /// the state handed to the dynamic equations. Held (at its value when the level took the
    /// rollers, its moment to the cage), it was -1.10e-4 rad at the servo axis's stop where
    /// its equilibrium is -2.83e-5 rad; handed over so, the dynamic equations went on to a
    /// drive at rest that drifted at a growing speed, to -1e-3 rad/s after 250 ms (model 1:
    /// at rest); handed over at its equilibrium, the drive comes to rest. None where that
    /// equilibrium is not found.
    pub(crate) fn expand_free_skew(&self, t: f64, y: &[f64]) -> Option<Vec<f64>> {
        let mut eq = self.equilibria.borrow().clone();
        eq.free_skew = true;
        eq.valid = false;
        let n = self.train.dim();
        let mut full = vec![0.0; n];
        let mut dy = vec![0.0; n];
        self.solve(t, y, &mut full, &mut dy, &mut eq)?;
        Some(full)
    }

    /// What the outputs read at (t, y): the full state of the equilibrium (the integrated one
    /// where the solve fails: the step that reached y converged) and the roller train that
    /// reads it against y.
    pub(crate) fn shown<'s>(&'s self, t: f64, y: &'s [f64]) -> (Vec<f64>, RollerTrain<'s>) {
        let full = self.expand(t, y).unwrap_or_else(|| y.to_vec());
        let train = RollerTrain {
            quasi: Some(y),
            sticking: self.sticking(),
            ..self.train.clone()
        };
        (full, train)
    }

    /// Whether the sliding sides stick ([`Equilibria::stick`]).
    pub(crate) fn sticking(&self) -> bool {
        self.equilibria.borrow().stick
    }

    /// Each simulated roller's sliding-side creep (per stage, the value its force came from)
    /// at the full state the equilibria's unknowns make at (t, y), solved first when `solve`;
    /// None where that solve fails.
    fn sliding_creeps(&self, t: f64, y: &[f64], solve: bool) -> Option<Vec<Vec<[f64; 2]>>> {
        let full = if solve {
            self.expand(t, y)?
        } else {
            let train = RollerTrain {
                quasi: Some(y),
                ..self.train.clone()
            };
            let refs = Self::references(&train, y, train.drive_speed(t, y));
            let mut full = vec![0.0; train.dim()];
            Self::write_full(&train, &refs, y, &self.equilibria.borrow(), &mut full);
            full
        };
        let train = RollerTrain {
            quasi: Some(y),
            sticking: self.sticking(),
            ..self.train.clone()
        };
        let mut forces: Vec<Vec<RollerForces>> = (train.stages.iter())
            .map(|st| vec![RollerForces::default(); st.simulated])
            .collect();
        train.outputs(t, &full, Some(&mut forces));
        let creeps = (train.stages.iter().zip(&forces))
            .map(|(st, f)| {
                let sliding = |r: &RollerForces| {
                    if st.gears.internal {
                        r.screw.creep
                    } else {
                        r.nut.creep
                    }
                };
                f.iter().take(st.simulated).map(sliding).collect()
            })
            .collect();
        Some(creeps)
    }

    /// Changes the sliding sides' mode at the level's state (t, y) to `stick`, each roller
    /// left where it is, at its orbit rate, with its sliding side's creep at the value its
    /// force came from: sticking, the orbit's rate departure eps becomes the displacement eps
    /// RELAXATION (the reference moved back by it) and the sliding side's anchor g - s (g of
    /// the new unknowns, contacts.rs CreepMode::Anchored); sliding, the displacement goes into
    /// the reference and its rate into the unknown, the creep takes its steady value. Then the
    /// equilibrium in the new mode from a fresh Jacobian. False, with y and the equilibria as
    /// they were, where either equilibrium is not found.
    pub(crate) fn set_sticking(&self, t: f64, y: &mut [f64], stick: bool) -> bool {
        if self.sticking() == stick {
            return true;
        }
        let (saved_y, saved) = (y.to_vec(), self.equilibria.borrow().clone());
        let Some(creep) = self.sliding_creeps(t, y, true) else {
            return false;
        };
        let slots: Vec<usize> = (self.train.stages.iter())
            .map(|st| {
                if st.gears.internal {
                    roller::SCREW_CREEP
                } else {
                    roller::NUT_CREEP
                }
            })
            .collect();
        {
            let mut eq = self.equilibria.borrow_mut();
            for (i, st) in self.train.stages.iter().enumerate() {
                for j in 0..st.simulated {
                    let o = self.train.roller_offset(i, j);
                    let u = &mut eq.stages[i].u[UNKNOWNS * j];
                    if stick {
                        *u *= RELAXATION;
                        y[o + roller::ORBIT] -= *u;
                    } else {
                        y[o + roller::ORBIT] += *u;
                        *u /= RELAXATION;
                    }
                    y[o + slots[i]..o + slots[i] + 2].fill(0.0);
                }
            }
            eq.stick = stick;
            eq.valid = false;
            eq.previous.clear();
        }
        // With the anchors at zero the creep the contacts report is g itself.
        let g = if stick {
            self.sliding_creeps(t, y, false)
        } else {
            Some(Vec::new())
        };
        if let (true, Some(g)) = (stick, &g) {
            for (i, st) in self.train.stages.iter().enumerate() {
                for j in 0..st.simulated {
                    let o = self.train.roller_offset(i, j) + slots[i];
                    y[o] = g[i][j][0] - creep[i][j][0];
                    y[o + 1] = g[i][j][1] - creep[i][j][1];
                }
            }
        }
        if g.is_some() && self.settle(t, y) {
            return true;
        }
        y.copy_from_slice(&saved_y);
        *self.equilibria.borrow_mut() = saved;
        false
    }

    /// Solves the equilibrium at (t, y) into the equilibria (the start of a run).
    pub(crate) fn settle(&self, t: f64, y: &[f64]) -> bool {
        let n = self.train.dim();
        let mut full = vec![0.0; n];
        let mut dy = vec![0.0; n];
        let mut eq = self.equilibria.borrow_mut();
        self.solve(t, y, &mut full, &mut dy, &mut eq).is_some()
    }

    /// The mesh phase of every simulated roller at the quasi-static state y, and its rate at
    /// time t, into `each(stage, phase, rate)`: contacts.rs mesh_phase, z_R (psi - alpha) / 2
    /// pi plus the roller's offset (mesh periods), psi the reference spin plus the last
    /// equilibrium's displacement; the rate from the reference motion's rates (`write_full`)
    /// with the drive speed at t (the ramp), the other members' at y \[periods/s\].
    fn mesh_phases(&self, t: f64, y: &[f64], each: &mut dyn FnMut(&super::Stage, f64, f64)) {
        let train = RollerTrain {
            quasi: Some(y),
            sticking: self.sticking(),
            ..self.train.clone()
        };
        let omega = train.drive_speed(t, y);
        let refs = Self::references(&train, y, omega);
        let eq = self.equilibria.borrow();
        for (i, st) in train.stages.iter().enumerate() {
            let Some(u) = eq.stages.get(i).map(|s| &s.u) else {
                continue;
            };
            let z = st.gears.roller_teeth / std::f64::consts::TAU;
            for j in 0..st.simulated {
                let o = train.roller_offset(i, j);
                let uj = &u[UNKNOWNS * j..UNKNOWNS * (j + 1)];
                let alpha = y[o + roller::ORBIT] - st.home_angle(j);
                let psi = y[o + roller::SPIN] + uj[1];
                let (alpha, orbit_rate) = if eq.stick {
                    (alpha + uj[0], refs[i].orbit_rate + uj[0] / RELAXATION)
                } else {
                    (alpha, refs[i].orbit_rate + uj[0])
                };
                let spin_rate =
                    Self::spin_rate(st, orbit_rate, refs[i].mate_speed) + uj[1] / RELAXATION;
                let phase = z * (psi - alpha) + st.mesh_offset(j);
                each(st, phase, z * (spin_rate - orbit_rate));
            }
        }
    }

    /// The first time after t, before `t_end`, at which a simulated roller's mesh phase
    /// reaches a breakpoint of its mesh stiffness ([`phase_to_breakpoint`]: the edges and the
    /// middle of each single/double pair transition), for a roller whose step `h` spans at
    /// least a whole transition; `t_end` when none comes first. Predicted from the phase and
    /// its rate at t and at that first prediction (the drive's ramp), with the mean rate
    /// (trapezoidal); the prediction's error (the members' accelerations, the equilibrium's
    /// drift) lands a segment a little off the breakpoint, which costs little where the step
    /// is that close to it.
    pub(crate) fn next_mesh_breakpoint(&self, t: f64, y: &[f64], t_end: f64, h: f64) -> f64 {
        // (phase to the breakpoint, rate at t) of every simulated roller, in the order
        // `mesh_phases` visits them (bounded: model 4 with more rollers than this follows the
        // first ones; their rates are the stage's).
        let mut ahead = [(f64::INFINITY, 0.0f64); MAX_FOLLOWED];
        let mut k = 0usize;
        let mut first = f64::INFINITY;
        self.mesh_phases(t, y, &mut |st, phase, rate| {
            if k < MAX_FOLLOWED {
                let d = phase_to_breakpoint(&st.gears, phase, rate, h);
                ahead[k] = (d, rate);
                first = first.min(d / rate.abs());
            }
            k += 1;
        });
        if first.is_nan() || first >= t_end - t {
            return t_end;
        }
        let mut k = 0usize;
        let mut best = f64::INFINITY;
        self.mesh_phases(t + first, y, &mut |_, _, rate| {
            if let Some(&(d, rate0)) = ahead.get(k) {
                let mean = 0.5 * (rate0.abs() + rate.abs());
                if d.is_finite() && mean > 0.0 {
                    best = best.min(d / mean);
                }
            }
            k += 1;
        });
        let dt = if best.is_finite() { best } else { first };
        if t + dt < t_end {
            t + dt
        } else {
            t_end
        }
    }
}

/// The simulated rollers [`QuasiStatic::next_mesh_breakpoint`] follows.
const MAX_FOLLOWED: usize = 64;

/// A breakpoint this close ahead (in transition widths) counts as reached: a prediction lands
/// within it, and no sliver of a segment follows.
const BREAKPOINT_MARGIN: f64 = 0.02;

/// A roller's stiffness breakpoints are followed only where the step spans at least this many
/// transition widths of its mesh phase: with shorter steps the error test resolves the
/// transitions unaided, and ending segments there only costs steps (the two-stage default's
/// first 0.5 s: steps of 0.35 widths, 18 of its 98 rejections across an edge; 0.25 and 0.5
/// cost it 1.4 and 0.4 % more evaluations, 1 and 2 none; on the inverted and standard
/// defaults 1 saved the most, 2 less; physics.md, Quasi-static roller level).
const SPAN_MIN: f64 = 1.0;

/// The mesh phase from `phase` to the next breakpoint of the stiffness in the direction of
/// `rate` (mesh periods, positive), infinite for a constant stiffness, no motion, or a step
/// `h` \[s\] shorter than [`SPAN_MIN`] transitions. The breakpoints of
/// `MeshStiffness::smooth` (gear.rs) in every period: the edges of its C1 cubics, -w/2, w/2
/// (a pair engages) and x - w/2, x + w/2 (one leaves), x = eps - floor(eps), w the width it
/// uses, where its second derivative jumps, and the middles 0 and x, which split a
/// transition into two steps (one step across the whole of it was rejected at the falling
/// transition of the inverted default, 0.58 to 0.63, in every mesh period).
fn phase_to_breakpoint(g: &super::Gears, phase: f64, rate: f64, h: f64) -> f64 {
    let eps = g.stiffness.contact_ratio;
    let extra = eps - crate::roller_screw::exact::floor(eps);
    let w = g.transition.min(0.5 * extra).min(0.5 * (1.0 - extra));
    if !(extra > 0.0 && w > 0.0 && phase.is_finite() && h * rate.abs() >= SPAN_MIN * w) {
        return f64::INFINITY;
    }
    let margin = BREAKPOINT_MARGIN * w;
    let points = [
        -0.5 * w,
        0.0,
        0.5 * w,
        extra - 0.5 * w,
        extra,
        extra + 0.5 * w,
    ];
    // Forward in the direction of motion: a falling phase mirrored.
    let sign = rate.signum();
    let p = sign * phase;
    let base = crate::roller_screw::exact::floor(p);
    let mut best = f64::INFINITY;
    for period in [-1.0, 0.0, 1.0, 2.0] {
        for b in points {
            let d = base + period + sign * b - p;
            if d > margin {
                best = best.min(d);
            }
        }
    }
    best
}

impl OdeSystem for QuasiStatic<'_> {
    fn dim(&self) -> usize {
        self.train.dim()
    }

    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.dim();
        let mut full = [0.0; MAX_DIM];
        let mut eq = self.equilibria.borrow_mut();
        match self.solve(t, y, &mut full[..n], dy, &mut eq) {
            Some(sums) => self.rates((t, y, eq.stick), &full[..n], dy, sums),
            // Non-finite rates make the integrator reject the step and try a shorter one.
            None => dy[..n].iter_mut().for_each(|d| *d = f64::NAN),
        }
    }
}

impl Nominal for QuasiStatic<'_> {
    fn nominal(&self, i: usize) -> f64 {
        self.train.nominal(i)
    }
}

/// The inverse of a 6 x 6 matrix (row-major) by Gauss-Jordan elimination with partial
/// pivoting; None when it is singular to working precision.
fn invert(mut a: [f64; UNKNOWNS * UNKNOWNS]) -> Option<[f64; UNKNOWNS * UNKNOWNS]> {
    const N: usize = UNKNOWNS;
    let mut inv = [0.0; N * N];
    for k in 0..N {
        inv[N * k + k] = 1.0;
    }
    let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for c in 0..N {
        let p = (c..N).max_by(|&r, &s| a[N * r + c].abs().total_cmp(&a[N * s + c].abs()))?;
        // Not larger (NaN included): singular.
        if a[N * p + c].abs().partial_cmp(&(1e-14 * scale)) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        if p != c {
            for k in 0..N {
                a.swap(N * p + k, N * c + k);
                inv.swap(N * p + k, N * c + k);
            }
        }
        let d = 1.0 / a[N * c + c];
        for k in 0..N {
            a[N * c + k] *= d;
            inv[N * c + k] *= d;
        }
        for r in 0..N {
            if r != c {
                let f = a[N * r + c];
                if f != 0.0 {
                    for k in 0..N {
                        a[N * r + k] -= f * a[N * c + k];
                        inv[N * r + k] -= f * inv[N * c + k];
                    }
                }
            }
        }
    }
    Some(inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The breakpoints of a mesh with contact ratio 1.6 and transitions 0.05 wide: the edges
    /// and middles of the transitions at 0 and 0.6 of each period, ahead in the direction of
    /// motion, the one just reached (within the margin) passed over; none for a step shorter
    /// than a transition or a constant stiffness; each one a point where the stiffness's
    /// second derivative jumps (an edge: flat on one side) or the middle of a transition.
    #[test]
    fn mesh_breakpoints_are_the_transitions_edges_and_middles() {
        let stiffness = crate::roller_screw::gear::MeshStiffness {
            single_pair: 1e8,
            contact_ratio: 1.6,
        };
        let g = super::super::Gears {
            internal: false,
            mating_base_radius: 0.01,
            roller_base_radius: 0.004,
            roller_teeth: 20.0,
            mating_teeth: 50.0,
            half_backlash: 1e-5,
            stiffness,
            transition: 0.05,
            damping: 0.0,
            sin_pressure_angle: 0.5,
            station: 0.01,
            impact_peak: 0.0,
            impact_duration: 0.0,
            impact_peak_per_rate: 0.0,
            errors: Default::default(),
        };
        let h = 1.0; // a step of one period at a rate of 1 period/s: every breakpoint taken
        let near = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(near(phase_to_breakpoint(&g, 0.1, 1.0, h), 0.475));
        assert!(near(phase_to_breakpoint(&g, 0.575, 1.0, h), 0.025));
        assert!(near(phase_to_breakpoint(&g, 0.5755, 1.0, h), 0.0245));
        assert!(near(phase_to_breakpoint(&g, 3.99, 1.0, h), 0.01));
        assert!(near(phase_to_breakpoint(&g, -2.3, 1.0, h), 0.275));
        // Falling: 0.7 of a period down to the falling transition's far edge 0.625.
        assert!(near(phase_to_breakpoint(&g, -0.3, -1.0, h), 0.075));
        assert!(near(phase_to_breakpoint(&g, 0.02, -1.0, h), 0.02));
        // A step shorter than a transition, no motion, a constant stiffness: none.
        assert_eq!(phase_to_breakpoint(&g, 0.1, 1.0, 0.04), f64::INFINITY);
        assert_eq!(phase_to_breakpoint(&g, 0.1, 0.0, h), f64::INFINITY);
        let whole = super::super::Gears {
            stiffness: crate::roller_screw::gear::MeshStiffness {
                contact_ratio: 2.0,
                ..stiffness
            },
            ..g
        };
        assert_eq!(phase_to_breakpoint(&whole, 0.1, 1.0, h), f64::INFINITY);
        // Against the stiffness itself: from 400 phases over two periods, forward and
        // backward, the breakpoint is an edge (the slope zero on one side, not on the other)
        // or a middle (the slope at its extreme, 1.5 pairs over the width), and the slope
        // changes smoothly on the way to it (no edge passed).
        let slope = |p: f64| stiffness.smooth(p, 0.05).1;
        let steepest = 1.5 * 1e8 / 0.05;
        for i in 0..400 {
            let p = -1.0 + i as f64 / 200.0;
            for dir in [1.0, -1.0] {
                let d = phase_to_breakpoint(&g, p, dir, h);
                assert!(d > 0.0 && d <= 0.55 + 1e-12, "{p} {dir}: {d}");
                let b = p + dir * d;
                let (before, after) = (slope(b - 1e-6), slope(b + 1e-6));
                let edge = (before == 0.0) != (after == 0.0);
                let middle = (slope(b).abs() - steepest).abs() < 1e-6 * steepest;
                assert!(edge || middle, "{p} {dir}: {b}");
                // No edge between: the slope is zero either nowhere or everywhere on the way
                // (sampled), except at the margin's end.
                let samples: Vec<f64> = (1..50)
                    .map(|k| slope(p + dir * d * k as f64 / 50.0))
                    .collect();
                let zeros = samples.iter().filter(|s| **s == 0.0).count();
                assert!(
                    zeros == 0 || zeros == samples.len() || d < 0.02,
                    "{p} {dir}"
                );
            }
        }
    }

    #[test]
    fn invert_gives_the_inverse_and_refuses_a_singular_matrix() {
        let mut a = [0.0; 36];
        for r in 0..6 {
            for c in 0..6 {
                a[6 * r + c] = 1.0 / (1.0 + r as f64 + c as f64) + if r == c { 2.0 } else { 0.0 };
            }
        }
        a.swap(0, 6);
        let inv = invert(a).expect("regular");
        for r in 0..6 {
            for c in 0..6 {
                let p: f64 = (0..6).map(|k| a[6 * r + k] * inv[6 * k + c]).sum();
                assert!((p - if r == c { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
        let mut s = a;
        for c in 0..6 {
            s[6 * 5 + c] = 2.0 * s[6 * 4 + c];
        }
        assert!(invert(s).is_none());
    }
}
