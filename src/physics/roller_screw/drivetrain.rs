//! Equations of the axial drive train: the drive (angle, speed) turns one or two roller screw
//! stages in series; each stage is a lumped axial spring-damper between the rigid-body
//! position its kinematics dictates and the member it moves.
//!
//! Stage i (1-based) of lead L_i moves member i; member 0 is the fixed frame:
//!   u_i  = x_{i-1} + L_i phi / (2 pi) - x_i                  (compliance deflection)
//!   F_i  = k_i(phi) f_i(u_i) + c_i u_i'                      (thread axial force on member i;
//!                                                             f_i the stage's elastic thread curve,
//!                                                             k_i the discrete engagement's mean
//!                                                             stiffness factor, LumpedEngagement)
//!   m_i x_i'' = F_i - F_{i+1},   m_S x_S'' = F_S + r(t) F_ext + F_stop  (S = last stage, the
//!                                                             load; F_stop the end stops,
//!                                                             envelope.rs)
//!   T_m  = sum_i [L_i F_i / (2 pi) + E_i(u_i) k_i' + T_loss,i] (torque the threads take; the
//!                                                             loss a lossy gear, loss_torque;
//!                                                             E_i the curve's energy)
//!   speed-driven:  phi' = r(t) omega_cmd
//!   torque-driven: J omega' = r(t) T_cmd - T_m
//! The single stage is the rigid kinematics of seeds 001/003 plus compliance; the two-stage
//! chain is seed 003's superposition (push rod = primary nut travel + secondary stage travel).
//! Energy: drive work + load work = dissipated + stored (the last three states integrate the
//! powers alongside the motion; the end stops' spring energy is stored, their damping
//! dissipated).
//!
//! Member compliance (member.rs): the long member between its support and the engagement is a
//! massless spring of compliance C_i(zeta_i) = L_i(zeta_i) / (E A) in series with f_i, zeta_i =
//! x_i - x_(i-1) the stage travel: u_i = w_i + C_i F_i with f_i(w_i) = F_i, stored
//! E_i = E_f(w_i) + C_i F_i^2 / 2. Its gradient: dE_i/du_i = F_i and, at fixed u_i,
//! dE_i/dzeta_i = -F_i^2 C_i' / 2, so member i feels F_i (1 - g_i) + F_i^2 C_i' / 2 and member
//! i - 1 the opposite of the second term.

use crate::ode::{Nominal, OdeSystem};
use crate::roller_screw::envelope::EndStops;
use crate::roller_screw::member::{series_share_near, MemberSpring};
use crate::roller_screw::plant::Plant;
use crate::roller_screw::threads::SpringCurve;
use std::f64::consts::PI;

pub(crate) use crate::roller_screw::plant::{
    dim, dissipated, drive_work, load_work, v, x, OMEGA, PHI,
};
pub use crate::roller_screw::plant::{Held, Snapshot, MAX_STAGES};

/// Parameters and held inputs of the drive train over one communication step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveTrain<'a> {
    /// Number of stages in series, 1 to [`MAX_STAGES`] \[-\].
    pub stages: usize,
    /// Lead of each stage \[m/rev\].
    pub lead: [f64; MAX_STAGES],
    /// Force-deflection curve of each stage's threads \[N(m)\].
    pub curve: [&'a SpringCurve; MAX_STAGES],
    /// Axial damping of each stage's threads \[N s/m\].
    pub damping: [f64; MAX_STAGES],
    /// Mass moved by each stage \[kg\]; the last is the payload.
    pub mass: [f64; MAX_STAGES],
    /// Thread friction of each stage as a lossy gear: forward and back-driven efficiency
    /// (closed form of [`crate::roller_screw::efficiency`], from the flank kinematics and the roller level's
    /// friction law; (1, 1) without friction) \[-\].
    pub efficiency: [(f64, f64); MAX_STAGES],
    /// Drive speed below which the loss torque fades to zero with the speed (the friction
    /// law's static slip speed, turned into drive speed through the lead) \[rad/s\].
    pub loss_speed: [f64; MAX_STAGES],
    /// Lead errors of each stage's threads as the lumped model sees them (none: perfect).
    pub errors: [Option<LumpedLeadErrors>; MAX_STAGES],
    /// Run-out and per-roller errors of each stage (none: perfect), with the lever
    /// x_n - x_s of the roller's pitch deviation at the held load \[m\].
    pub roller_errors: [Option<(&'a LumpedRollerErrors, f64)>; MAX_STAGES],
    /// Each stage's long member between support and engagement (none: rigid).
    pub member: [Option<MemberSpring>; MAX_STAGES],
    /// Discrete thread engagement of each stage as the lumped model sees it (none: off).
    pub engagement: [Option<&'a LumpedEngagement>; MAX_STAGES],
    /// A point (w, f(w), f'(w)) of each stage's curve near where it runs, at the deflection of
    /// the held load: where the compliant member's series solve starts (member.rs
    /// series_share_near; zeros: at the linear estimate) \[m\], \[N\], \[N/m\].
    pub operating: [(f64, f64, f64); MAX_STAGES],
    /// Drive and load inputs, held over the step.
    pub held: Held,
    /// End stops of the last member (the translating member) against the frame.
    pub stops: EndStops,
}

/// The lead errors of a stage in the lumped model's terms: the rollers' mean of each member's
/// error (design.rs LeadError::mean_over) at the rigid kinematics, the first roller at orbit
/// angle c phi, so that the member's material angle at the contact is (c - r_m) phi (r_m = 1
/// when the member turns with the drive) and its material axial position is the stage's
/// travel zeta = x_i - x_(i-1) for the member the rollers do not travel with (0 for the
/// carrier). The stage's rigid position moves by delta = s (e_N - e_S), s = +1 where the screw
/// translates, -1 where the nut does (the roller level's u_s + u_n = (z_S - z_N) - rigid +
/// e_S - e_N, fmu-pack/doc/physics.md, Lead errors).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LumpedLeadErrors {
    /// The screw's error, mean over the rollers.
    pub screw: crate::roller_screw::design::LeadError,
    /// The nut's.
    pub nut: crate::roller_screw::design::LeadError,
    /// Orbit per drive rotation c \[-\].
    pub orbit: f64,
    /// Rotation of screw and nut per drive rotation (1 or 0) \[-\].
    pub screw_turns: f64,
    /// Nut \[-\].
    pub nut_turns: f64,
    /// The rollers travel with the nut (standard) or with the screw (inverted).
    pub carrier_is_nut: bool,
    /// s: +1 where the screw translates, -1 where the nut does \[-\].
    pub sign: f64,
}

impl LumpedLeadErrors {
    /// delta \[m\], d delta / d phi \[m/rad\] and d delta / d zeta \[-\] at drive angle phi and
    /// stage travel zeta.
    pub fn at(&self, phi: f64, zeta: f64) -> (f64, f64, f64) {
        let (ws, wn) = if self.carrier_is_nut {
            (1.0, 0.0)
        } else {
            (0.0, 1.0)
        };
        let (cs, cn) = (self.orbit - self.screw_turns, self.orbit - self.nut_turns);
        let (es, es_chi, es_zeta) = self.screw.at(cs * phi, ws * zeta);
        let (en, en_chi, en_zeta) = self.nut.at(cn * phi, wn * zeta);
        (
            self.sign * (en - es),
            self.sign * (en_chi * cn - es_chi * cs),
            self.sign * (en_zeta * wn - es_zeta * ws),
        )
    }
}

/// Run-out and per-roller errors of a stage in the lumped model's terms (fmu-pack/doc/
/// physics.md, Manufacturing errors): the n rollers in parallel, each its own series of
/// screw-side and nut-side curves (the stage curve over n, threads.rs), offset by its errors
/// at the rigid kinematics (roller j at orbit angle h_j + c phi, h_j = 2 pi j / n):
///   radial interference, both flanks:  a_j = tan(beta) [Delta d_j + delta_S(chi_S,j) -
///                                        delta_N(chi_N,j)],  chi_m,j = h_j + (c - r_m) phi,
///   axial shift (pitch deviation):     b_j = -s eps'_j (x_n - x_s),
/// x_s, x_n the load centres of the screw-side and nut-side threads from the roller centre,
/// s as in [`LumpedLeadErrors`]; eps'_j = sgn(eps_j) max(0, |eps_j| - tan(beta) g_max) what
/// the roller's tilt g_r cannot take up: a tilt g_r = -eps / tan(beta) shifts the loaded
/// flanks of both sides by exactly -eps xi (the roller level's rho = +-(e + g_r xi)
/// tan(beta)), as far as the journals let it tilt, g_max = journal clearance / journal
/// station. Roller j carries f_j(u) = [F(u + b_j + a_j) - F(a_j - u -
/// b_j)] / n (F the stage curve on compression only: a flank with a gap carries nothing),
/// the stage the sum; the stored energy is the sum of the flanks' energies.
#[derive(Clone, Debug, PartialEq)]
pub struct LumpedRollerErrors {
    /// Number of rollers n \[-\].
    pub rollers: usize,
    /// tan(beta) \[-\].
    pub tan_beta: f64,
    /// Pitch diameter deviation Delta d_j of each roller \[m\].
    pub pitch_diameter_deviation: Vec<f64>,
    /// Pitch deviation eps_j of each roller \[-\].
    pub pitch_deviation: Vec<f64>,
    /// Pitch deviation the roller's tilt takes up, tan(beta) g_max \[-\].
    pub absorbed_pitch_deviation: f64,
    /// Radial run-out of screw and nut.
    pub runouts: [crate::roller_screw::design::RadialRunout; 2],
    /// Orbit per drive rotation c \[-\].
    pub orbit: f64,
    /// Rotation of screw and nut per drive rotation (1 or 0) \[-\].
    pub turns: [f64; 2],
    /// s: +1 where the screw translates, -1 where the nut does \[-\].
    pub sign: f64,
}

/// One roller's load in the lumped model (see [`LumpedRollerErrors`]): the net axial force
/// on its loaded flank \[N\], the sum of both flanks' forces (the weight of the interference's
/// rate in the power) \[N\] and its stored energy \[J\], at stage deflection u with offsets
/// (a, b) and the stage curve over n (`scale` = 1 / n).
#[inline(always)]
fn roller_flanks(curve: &SpringCurve, scale: f64, u: f64, a: f64, b: f64) -> (f64, f64, f64) {
    let (xp, xm) = (u + b + a, a - u - b);
    let (mut net, mut sum, mut en) = (0.0, 0.0, 0.0);
    if xp > 0.0 {
        let (f, e) = curve.force_energy(xp);
        net += f;
        sum += f;
        en += e;
    }
    if xm > 0.0 {
        let (f, e) = curve.force_energy(xm);
        net -= f;
        sum += f;
        en += e;
    }
    (scale * net, scale * sum, scale * en)
}

impl LumpedRollerErrors {
    /// Roller j's interference a_j \[m\], its rate along the drive angle d a_j / d phi \[m/rad\],
    /// and its axial shift b_j \[m\] at drive angle phi with the pitch lever x_n - x_s \[m\].
    pub fn offsets(&self, j: usize, phi: f64, lever: f64) -> (f64, f64, f64) {
        let h = TAU * j as f64 / self.rollers.max(1) as f64;
        let dd = self.pitch_diameter_deviation.get(j).copied().unwrap_or(0.0);
        let eps = self.pitch_deviation.get(j).copied().unwrap_or(0.0);
        let eps = eps.signum() * (eps.abs() - self.absorbed_pitch_deviation).max(0.0);
        let (mut a, mut da) = (dd, 0.0);
        for (k, sg) in [(0usize, 1.0), (1, -1.0)] {
            let rate = self.orbit - self.turns[k];
            let (d, d_chi) = self.runouts[k].at(h + rate * phi);
            a += sg * d;
            da += sg * d_chi * rate;
        }
        (
            self.tan_beta * a,
            self.tan_beta * da,
            -self.sign * eps * lever,
        )
    }

    /// The stage's elastic force \[N\], the torque of the interferences' rates on the drive
    /// (d E / d phi at fixed u) \[N m\] and the stored energy \[J\] at deflection u.
    pub fn stage(&self, curve: &SpringCurve, u: f64, phi: f64, lever: f64) -> (f64, f64, f64) {
        let scale = 1.0 / self.rollers.max(1) as f64;
        let (mut f, mut t, mut e) = (0.0, 0.0, 0.0);
        for j in 0..self.rollers {
            let (a, da, b) = self.offsets(j, phi, lever);
            let (net, sum, en) = roller_flanks(curve, scale, u, a, b);
            f += net;
            t += sum * da;
            e += en;
        }
        (f, t, e)
    }

    /// Each roller's load f_j(u) at deflection u \[N\].
    pub fn roller_loads(&self, curve: &SpringCurve, u: f64, phi: f64, lever: f64) -> Vec<f64> {
        let scale = 1.0 / self.rollers.max(1) as f64;
        (0..self.rollers)
            .map(|j| {
                let (a, _, b) = self.offsets(j, phi, lever);
                roller_flanks(curve, scale, u, a, b).0
            })
            .collect()
    }

    /// The quasi-static solve: the common deflection u at which the rollers in parallel
    /// carry the stage force `force` at drive angle phi (bisection; the sum rises with u),
    /// and each roller's load there.
    pub fn solve(&self, curve: &SpringCurve, force: f64, phi: f64, lever: f64) -> (f64, Vec<f64>) {
        let total = |u: f64| self.stage(curve, u, phi, lever).0;
        let u0 = curve.deflection(force);
        let mut span = u0.abs() + 1e-6;
        let (mut lo, mut hi) = (u0 - span, u0 + span);
        for _ in 0..60 {
            if total(lo) <= force {
                break;
            }
            span *= 2.0;
            lo = u0 - span;
        }
        for _ in 0..60 {
            if total(hi) >= force {
                break;
            }
            span *= 2.0;
            hi = u0 + span;
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if total(mid) < force {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-15 {
                break;
            }
        }
        let u = 0.5 * (lo + hi);
        (u, self.roller_loads(curve, u, phi, lever))
    }
}

/// The load-sharing factor of roller loads: the largest |load| over the mean |load| (1 with
/// equal sharing; 1 when nothing is loaded).
pub fn load_sharing_factor(loads: &[f64]) -> f64 {
    let n = loads.len() as f64;
    let mean = loads.iter().map(|f| f.abs()).sum::<f64>() / n.max(1.0);
    if mean > 0.0 {
        loads.iter().map(|f| f.abs()).fold(0.0, f64::max) / mean
    } else {
        1.0
    }
}

const TAU: f64 = 2.0 * PI;

/// The discrete thread engagement of a stage in the lumped model's terms (engagement.rs):
/// the stage curve scaled by the mean of kappa over all rollers and both sides at the rigid
/// kinematics, kappa_st(phi) = (1/2n) sum_j [kappa(o_s,j + r phi) + kappa(o_n,j + r phi)],
/// o_m,j = L_m j / n the phase of roller j's member helix at the start (drive angle 0, the
/// rollers at home) and r = -P_r s_spin / 2 pi the phases' common rate per drive radian (the
/// roller's helix, P_r (alpha - psi) / 2 pi, s_spin the spin minus orbit per drive rotation).
/// The mean of the two sides is the first-order stiffness of the two sides in series.
#[derive(Clone, Debug, PartialEq)]
pub struct LumpedEngagement {
    /// The window of one roller side.
    pub window: crate::roller_screw::engagement::Engagement,
    /// Phase of each roller's screw-side and nut-side member helix at drive angle 0 \[m\].
    pub offsets: Vec<f64>,
    /// d phase / d phi \[m/rad\].
    pub rate: f64,
    /// kappa_st and d kappa_st / d phase at TABLE nodes over one pitch of phase, from the
    /// exact sum (the sum over 2n offsets costs 2n window evaluations, 40 times the rest of
    /// the lumped model's right-hand side): a periodic cubic Hermite interpolant of them is
    /// the stiffness factor the model uses, and its own derivative the torque's, so the force
    /// stays the gradient of kappa E (tested against the exact sum in drivetrain's tests).
    table: Vec<(f64, f64)>,
}

impl LumpedEngagement {
    /// Nodes per pitch of the table.
    const TABLE: usize = 512;

    /// The stage's engagement from its window, the offsets and the phases' common rate.
    pub fn new(
        window: crate::roller_screw::engagement::Engagement,
        offsets: Vec<f64>,
        rate: f64,
    ) -> Self {
        let table = (0..Self::TABLE)
            .map(|k| window.mean_factor(window.pitch * k as f64 / Self::TABLE as f64, &offsets))
            .collect();
        LumpedEngagement {
            window,
            offsets,
            rate,
            table,
        }
    }

    /// kappa_st and d kappa_st / d phi \[1/rad\] at drive angle phi.
    pub fn at(&self, phi: f64) -> (f64, f64) {
        let s = self.rate * phi;
        if !s.is_finite() {
            return (f64::NAN, f64::NAN);
        }
        let p = self.window.pitch;
        let h = p / Self::TABLE as f64;
        let x = crate::roller_screw::engagement::rem_euclid(s, p) / h;
        // x >= 0: the conversion truncates, as floor would (without the library call).
        let i = (x as usize).min(Self::TABLE - 1);
        let t = x - i as f64;
        let (k0, d0) = self.table[i];
        let (k1, d1) = self.table[(i + 1) % Self::TABLE];
        // Cubic Hermite on [0, 1] with the nodes' slopes per unit t (d / d phase times h).
        let (t2, t3) = (t * t, t * t * t);
        let (h00, h10, h01, h11) = (
            2.0 * t3 - 3.0 * t2 + 1.0,
            t3 - 2.0 * t2 + t,
            -2.0 * t3 + 3.0 * t2,
            t3 - t2,
        );
        let k = h00 * k0 + h10 * h * d0 + h01 * k1 + h11 * h * d1;
        let (g00, g10, g01, g11) = (
            6.0 * t2 - 6.0 * t,
            3.0 * t2 - 4.0 * t + 1.0,
            -6.0 * t2 + 6.0 * t,
            3.0 * t2 - 2.0 * t,
        );
        let dk_ds = (g00 * k0 + g10 * h * d0 + g01 * k1 + g11 * h * d1) / h;
        (k, dk_ds * self.rate)
    }

    /// The exact mean factor and its derivative along phi (the table's source).
    pub fn exact(&self, phi: f64) -> (f64, f64) {
        let (k, dk) = self.window.mean_factor(self.rate * phi, &self.offsets);
        (k, dk * self.rate)
    }
}

/// Per stage: deflection u, its rate, the thread force, and the lead errors' d delta / d phi
/// and d delta / d zeta (zero for perfect threads); with a compliant member the threads'
/// share w of u, the elastic force, the member's compliance and its force term
/// F^2 C' / 2 on the stage travel; the threads' torque at fixed u (per-roller errors'
/// interferences and the engagement's kappa') and their stored energy.
struct StageForces {
    u: [f64; MAX_STAGES],
    ud: [f64; MAX_STAGES],
    f: [f64; MAX_STAGES],
    du_dphi: [f64; MAX_STAGES],
    g: [f64; MAX_STAGES],
    /// The threads' torque d E / d phi at fixed u (the per-roller errors' interferences,
    /// the engagement's E kappa') \[N m\] and their stored energy \[J\].
    t_err: [f64; MAX_STAGES],
    energy: [f64; MAX_STAGES],
    w: [f64; MAX_STAGES],
    elastic: [f64; MAX_STAGES],
    compliance: [f64; MAX_STAGES],
    travel_force: [f64; MAX_STAGES],
}

impl DriveTrain<'_> {
    /// Friction torque of stage i on the drive, a lossy gear (Pelchen, Schweiger and Otter):
    /// with the ideal torque T = L F / (2 pi), the loss is |T| sgn(omega) (1/eta - 1) while
    /// the drive drives (positive T omega) and |T| sgn(omega) (1 - eta') while the load drives
    /// back (eta' at most zero: self-locking, the loss is at least the load's torque). The
    /// sign of omega is smoothed by STEP below loss_speed; both branches meet where T omega
    /// changes sign, and the loss is zero there. Its power, never negative, is dissipated.
    pub fn loss_torque(&self, i: usize, ideal_torque: f64, omega: f64) -> f64 {
        let (eta_f, eta_b) = self.efficiency[i];
        let c = if ideal_torque * omega >= 0.0 {
            1.0 / eta_f - 1.0
        } else {
            1.0 - eta_b
        };
        let w = self.loss_speed[i];
        let sgn = crate::roller_screw::ramp::step(omega, -w, -1.0, w, 1.0);
        ideal_torque.abs() * sgn * c
    }

    /// Ramp factor r(t) of the held inputs at time `t` \[s\].
    pub fn ramp(&self, t: f64) -> f64 {
        self.held.ramp(t)
    }

    fn drive_speed(&self, t: f64, y: &[f64]) -> f64 {
        self.held.drive_speed(t, y)
    }

    /// Deflections, deflection rates and forces of the stages, and the lead errors' partial
    /// derivatives of the deflection, d delta / d phi and d delta / d zeta.
    fn stage_forces(&self, y: &[f64], omega: f64) -> StageForces {
        let mut sf = StageForces {
            u: [0.0; MAX_STAGES],
            ud: [0.0; MAX_STAGES],
            f: [0.0; MAX_STAGES],
            du_dphi: [0.0; MAX_STAGES],
            g: [0.0; MAX_STAGES],
            t_err: [0.0; MAX_STAGES],
            energy: [0.0; MAX_STAGES],
            w: [0.0; MAX_STAGES],
            elastic: [0.0; MAX_STAGES],
            compliance: [0.0; MAX_STAGES],
            travel_force: [0.0; MAX_STAGES],
        };
        let (mut x_prev, mut v_prev) = (0.0, 0.0);
        for i in 0..self.stages {
            let turn = self.lead[i] / (2.0 * PI);
            sf.u[i] = x_prev + turn * y[PHI] - y[x(i)];
            sf.ud[i] = v_prev + turn * omega - y[v(i)];
            if let Some(e) = &self.errors[i] {
                let (d, d_phi, g) = e.at(y[PHI], y[x(i)] - x_prev);
                sf.u[i] += d;
                sf.ud[i] += d_phi * omega + g * (y[v(i)] - v_prev);
                sf.du_dphi[i] = d_phi;
                sf.g[i] = g;
            }
            // The threads' force, torque at fixed deflection and energy at their share w of the
            // deflection: the rollers in parallel with their errors, or the stage curve; with
            // the discrete engagement V = kappa(phi) E(w), so the force kappa f(w) and the
            // torque kappa T + E kappa'.
            let (kappa, dkappa) = self.engagement[i].map_or((1.0, 0.0), |e| e.at(y[PHI]));
            let threads = |w: f64| -> (f64, f64, f64) {
                let (f, t, e) = match self.roller_errors[i] {
                    Some((re, lever)) => re.stage(self.curve[i], w, y[PHI], lever),
                    None => {
                        let (f, e) = self.curve[i].force_energy(w);
                        (f, 0.0, e)
                    }
                };
                (kappa * f, kappa * t + e * dkappa, kappa * e)
            };
            match &self.member[i] {
                Some(m) => {
                    let (c, dc) = m.compliance(y[x(i)] - x_prev);
                    // kappa f(w) = (u - w) / c is the curve's series with the compliance c kappa,
                    // solved by the curve's Newton iteration; the errors need the general one.
                    let w = if self.roller_errors[i].is_some() {
                        crate::roller_screw::member::series_by(|w| threads(w).0, c, sf.u[i])
                    } else {
                        series_share_near(self.curve[i], c * kappa, sf.u[i], self.operating[i])
                    };
                    // The member's energy C F^2 / 2 does not depend on phi at fixed u once w
                    // balances the two forces, so the threads' torque is theirs at w.
                    let (fe, t, e) = threads(w);
                    (sf.w[i], sf.elastic[i], sf.compliance[i]) = (w, fe, c);
                    (sf.t_err[i], sf.energy[i]) = (t, e);
                    sf.travel_force[i] = 0.5 * fe * fe * dc;
                }
                None => {
                    let (fe, t, e) = threads(sf.u[i]);
                    sf.w[i] = sf.u[i];
                    sf.elastic[i] = fe;
                    (sf.t_err[i], sf.energy[i]) = (t, e);
                }
            }
            sf.f[i] = sf.elastic[i] + self.damping[i] * sf.ud[i];
            x_prev = y[x(i)];
            v_prev = y[v(i)];
        }
        sf
    }

    /// The output quantities at time `t` \[s\] and state `y`.
    pub fn snapshot(&self, t: f64, y: &[f64]) -> Snapshot {
        let omega = self.drive_speed(t, y);
        let sf = self.stage_forces(y, omega);
        let (u, f) = (sf.u, sf.f);
        let mut s = Snapshot {
            ramp: self.ramp(t),
            drive_speed: omega,
            ..Default::default()
        };
        let n = self.stages;
        s.deflection[..n].copy_from_slice(&sf.w[..n]);
        s.thread_force[..n].copy_from_slice(&f[..n]);
        for i in 0..n {
            let ideal = self.lead[i] * f[i] / (2.0 * PI) + sf.du_dphi[i] * f[i] + sf.t_err[i];
            s.drive_torque += ideal + self.loss_torque(i, ideal, omega);
            s.rigid_position += self.lead[i] * y[PHI] / (2.0 * PI);
            s.stored_energy += sf.energy[i] + 0.5 * self.mass[i] * y[v(i)] * y[v(i)];
            if self.member[i].is_some() {
                let fe = sf.elastic[i];
                s.member_deflection[i] = u[i] - sf.w[i];
                s.stored_energy += 0.5 * sf.compliance[i] * fe * fe;
            }
        }
        if self.held.torque_driven {
            s.stored_energy += 0.5 * self.held.inertia * omega * omega;
        }
        if let Some(c) = self.stops.contact(y[x(n - 1)], y[v(n - 1)]) {
            s.stored_energy += c.potential;
        }
        s
    }

    /// State at static equilibrium under the ramped load at time t, at drive angle zero:
    /// every stage carries -r F_ext, the drive turns at its commanded (or given) speed.
    pub fn equilibrium(&self, t: f64, omega0: f64, y: &mut [f64]) {
        y[..self.dim()].iter_mut().for_each(|e| *e = 0.0);
        y[OMEGA] = omega0;
        let omega = self.drive_speed(t, y);
        y[OMEGA] = omega;
        let force = -self.ramp(t) * self.held.external_force;
        let mut x_prev = 0.0;
        for i in 0..self.stages {
            // kappa_i f_i(u_i) = force with the members at rest relative to the rigid motion;
            // a compliant member adds C_i(zeta_i) force, zeta_i = x_i - x_(i-1) (a fixed point:
            // C changes by a deflection over the free length, the iteration converges at once).
            let kappa = self.engagement[i].map_or(1.0, |e| e.at(y[PHI]).0);
            let rigid = x_prev + self.lead[i] * y[PHI] / (2.0 * PI)
                - self.curve[i].deflection(force / kappa);
            let mut xi = rigid;
            if let Some(m) = &self.member[i] {
                for _ in 0..4 {
                    xi = rigid - force * m.compliance(xi - x_prev).0;
                }
            }
            y[x(i)] = xi;
            y[v(i)] = omega * (0..=i).map(|j| self.lead[j]).sum::<f64>() / (2.0 * PI);
            x_prev = xi;
        }
    }
}

impl OdeSystem for DriveTrain<'_> {
    fn dim(&self) -> usize {
        dim(self.stages)
    }

    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let r = self.ramp(t);
        let omega = self.drive_speed(t, y);
        let sf = self.stage_forces(y, omega);
        let (ud, f) = (sf.ud, sf.f);
        let s = self.stages;
        let mut torque = 0.0;
        let mut dissipation = 0.0;
        for i in 0..s {
            // Stage i pushes member i with f_i (1 - g_i), stage i + 1 pulls it back with
            // f_(i+1) (1 - g_(i+1)) (g = 0 for perfect threads: the forces as before).
            let mut next = if i + 1 < s {
                f[i + 1] * (1.0 - sf.g[i + 1]) + sf.travel_force[i + 1]
            } else {
                -r * self.held.external_force
            };
            if i + 1 == s {
                // Only in contact, so that a free member's equations are bit for bit as before.
                if let Some(c) = self.stops.contact(y[x(i)], y[v(i)]) {
                    next -= c.force;
                    dissipation += c.dissipation;
                }
            }
            dy[x(i)] = y[v(i)];
            dy[v(i)] = (f[i] * (1.0 - sf.g[i]) + sf.travel_force[i] - next) / self.mass[i];
            let ideal = self.lead[i] * f[i] / (2.0 * PI) + sf.du_dphi[i] * f[i] + sf.t_err[i];
            let loss = self.loss_torque(i, ideal, omega);
            torque += ideal + loss;
            dissipation += self.damping[i] * ud[i] * ud[i] + loss * omega;
        }
        dy[PHI] = omega;
        let drive_power = if self.held.torque_driven {
            dy[OMEGA] = (r * self.held.torque_command - torque) / self.held.inertia;
            r * self.held.torque_command * omega
        } else {
            dy[OMEGA] = 0.0;
            torque * omega
        };
        dy[drive_work(s)] = drive_power;
        dy[load_work(s)] = r * self.held.external_force * y[v(s - 1)];
        dy[dissipated(s)] = dissipation;
    }
}

impl Nominal for DriveTrain<'_> {
    /// Error scales: 1 rad, 1 rad/s, 1 um, 1 mm/s, 1 J.
    fn nominal(&self, i: usize) -> f64 {
        match i {
            PHI | OMEGA => 1.0,
            i if i < drive_work(self.stages) => {
                if i % 2 == 0 {
                    1e-6
                } else {
                    1e-3
                }
            }
            _ => 1.0,
        }
    }
}

impl Plant for DriveTrain<'_> {
    /// Static equilibrium under the ramped load at drive angle zero.
    fn initial(&self, t: f64, y: &mut [f64]) {
        self.equilibrium(t, 0.0, y);
    }
    /// No detail beyond the snapshot.
    type Detail = ();
    fn outputs(&self, t: f64, y: &[f64], _detail: Option<&mut ()>) -> Snapshot {
        self.snapshot(t, y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_engagement_table_is_the_exact_sum_and_its_derivative_its_slope() {
        // The inverted default's window (P 1.5 mm, L 18 mm, c 0.3 P so that the stage's sum
        // keeps its third harmonic) and nine rollers' offsets L_m j / n on both sides.
        let window = crate::roller_screw::engagement::Engagement {
            on: true,
            pitch: 1.5e-3,
            length: 18e-3,
            chamfer: 0.45e-3,
        };
        let lead = 4.5e-3;
        let offsets: Vec<f64> = (0..9)
            .map(|j| lead * j as f64 / 9.0)
            .chain((0..9).map(|j| -lead * j as f64 / 9.0))
            .collect();
        let e = LumpedEngagement::new(window, offsets, 1.3e-4);
        let mut worst: f64 = 0.0;
        // The window's second derivative jumps where the ramps meet the flat part and the
        // ends, so the interpolant's slope is off by O(h) there: within 0.5 % of the largest
        // slope, the value within 1e-6.
        let scale = (0..2000)
            .map(|k| e.exact(0.0123 * k as f64).1.abs())
            .fold(0.0, f64::max);
        for k in 0..2000 {
            let phi = 0.0123 * k as f64;
            let (a, da) = e.at(phi);
            let (b, db) = e.exact(phi);
            worst = worst.max((a - b).abs());
            assert!(
                (da - db).abs() < 5e-3 * scale,
                "{da} {db} (largest {scale})"
            );
            // The model's own derivative is the slope of its own kappa (central difference).
            let h = 1e-6;
            let fd = (e.at(phi + h).0 - e.at(phi - h).0) / (2.0 * h);
            assert!((da - fd).abs() < 1e-6 * (da.abs() + 1e-3), "{da} {fd}");
        }
        // 1e-6 of kappa: below 1e-3 of this window's fluctuation (0.0024 relative amplitude).
        assert!(worst < 1e-6, "{worst}");
    }
}
