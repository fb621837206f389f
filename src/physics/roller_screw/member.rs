//! The axial compliance of a stage's long member between its support and the thread
//! engagement: the screw shaft of a standard stage (the rotating screw on its thrust bearing,
//! the nut with its rollers travelling along it), the nut body of an inverted stage (the long
//! driven nut on its bearing, the screw with its rollers travelling inside it).
//!
//! The member between the support and the engagement is a prismatic bar in tension or
//! compression, delta = F L / (E A), k = E A / L (Gere and Timoshenko, Mechanics of
//! Materials, axially loaded members).
//! L is the free length from the support to the engagement's end that faces it: the elastic
//! thread model (threads.rs, elastic.rs `RollerSector`) already holds the member's own
//! deformation within the engaged length, with the member's load entering at one end thread
//! (sameSideLoading: the nut's supported end, else the other) and the nut supported at its
//! first thread. The load path from the support reaches the engagement at the end facing the
//! support, so measuring L to the centre of the engagement would count half the engaged
//! length twice. L changes with the stage travel zeta (the translating member's position
//! against the long member, from the start): L = |zeta - zeta_0|, zeta_0 the travel at which
//! the engagement's near end would reach the support.
//!
//! In the lumped model the bar is a massless spring in series with the thread curve; at
//! roller level the long member's engagement region is a body of its own on that spring
//! (rollers/mod.rs), with a lumped mass (see [`MemberSpring::mass`]).

use crate::roller_screw::threads::SpringCurve;

/// The long member of a stage between its support and the engagement as an axial spring.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MemberSpring {
    /// Axial rigidity E A of the member's section \[N\].
    pub axial_rigidity: f64,
    /// Stage travel zeta_0 at which the free length is zero \[m\] (the support's position
    /// minus the stage's start position, in the stroke coordinate).
    pub origin: f64,
    /// Mass of the engagement region on the spring (roller level) \[kg\]: the member over the
    /// engaged length plus a third of the free length at the start (Rayleigh's energy method
    /// with the static, linear displacement of a bar fixed at one end: its kinetic energy is
    /// that of a third of its mass moving with the loaded end; Rayleigh, The Theory of Sound;
    /// Timoshenko, Vibration Problems in Engineering, Rayleigh's method), held constant so
    /// that the kinetic energy does not depend on the position.
    pub mass: f64,
    /// Damping parallel to the spring at roller level \[N s/m\]: the stage's axial damping
    /// (the lumped model's damper spans threads and member alike; without it the engagement
    /// body, the rollers and the translating member would ring on the member spring with
    /// nothing to damp them).
    pub damping: f64,
}

impl MemberSpring {
    /// Free length L = |zeta - zeta_0| at stage travel `zeta` \[m\].
    pub fn length(&self, zeta: f64) -> f64 {
        (zeta - self.origin).abs()
    }

    /// Compliance C = L / (E A) \[m/N\] and dC / dzeta \[1/N\] at stage travel `zeta`.
    pub fn compliance(&self, zeta: f64) -> (f64, f64) {
        let d = zeta - self.origin;
        (
            d.abs() / self.axial_rigidity,
            d.signum() / self.axial_rigidity,
        )
    }

    /// Stiffness k = E A / L \[N/m\] at stage travel `zeta` (infinite at the support).
    pub fn stiffness(&self, zeta: f64) -> f64 {
        self.axial_rigidity / self.length(zeta)
    }
}

/// The thread curve f in series with a linear spring of compliance `c` >= 0, at the total
/// deflection `u`: the thread deflection w with f(w) = (u - w) / c (the node between them in
/// equilibrium, massless), the force F = f(w) and the series tangent stiffness
/// 1 / (1 / f'(w) + c). The stored energy E(u) = E_f(w) + c F^2 / 2 has dE/du = F (the
/// minimum over w) and, at fixed u, dE/dc = -F^2 / 2.
pub fn series(curve: &SpringCurve, c: f64, u: f64) -> (f64, f64, f64) {
    if c <= 0.0 {
        let (f, k) = curve.force(u);
        return (u, f, k);
    }
    let w = series_share(curve, c, u);
    let k = curve.force(w).1;
    let kc = if k > 0.0 { 1.0 / (1.0 / k + c) } else { 0.0 };
    (w, (u - w) / c, kc)
}

/// The thread deflection w of [`series`] alone (what the lumped model's right-hand side needs:
/// it evaluates the curve at w itself).
pub fn series_share(curve: &SpringCurve, c: f64, u: f64) -> f64 {
    if c <= 0.0 {
        return u;
    }
    // Newton from the end that is closer in the linear estimate.
    let k_u = curve.force(u).1;
    newton_share(curve, c, u, u / (1.0 + c * k_u.max(0.0)), f64::INFINITY)
}

/// [`series_share`] with Newton started from a point `near` = (w_p, f(w_p), f'(w_p)) of the
/// curve close to the root (the lumped model's: the deflection of the held load): the first
/// iterate is Newton's step from that point, which needs no evaluation, and the step's size
/// is the last step of the convergence test, so that near the operating point one evaluation
/// confirms the root. Where that step leaves the bracket, [`series_share`]'s start.
pub fn series_share_near(curve: &SpringCurve, c: f64, u: f64, near: (f64, f64, f64)) -> f64 {
    if c <= 0.0 {
        return u;
    }
    let (wp, fp, kp) = near;
    let w0 = wp - (fp - (u - wp) / c) / (kp + 1.0 / c);
    let inside = if u >= 0.0 {
        w0 > 0.0 && w0 < u
    } else {
        w0 > u && w0 < 0.0
    };
    if !inside {
        return series_share(curve, c, u);
    }
    newton_share(curve, c, u, w0, (w0 - wp).abs())
}

/// Newton's iteration on g(w) = f(w) - (u - w) / c from w (inside the bracket between 0 and
/// u), `last_step` the step that led to it (infinite: none).
fn newton_share(curve: &SpringCurve, c: f64, u: f64, w: f64, last_step: f64) -> f64 {
    // g rises monotonically (f' >= 0): the root lies between 0 and u; Newton's points are
    // kept inside the bracket.
    let (mut lo, mut hi) = if u >= 0.0 { (0.0, u) } else { (u, 0.0) };
    let (mut w, mut last_step) = (w, last_step);
    let tol = 1e-15 * u.abs();
    for _ in 0..60 {
        let (f, k) = curve.force(w);
        let g = f - (u - w) / c;
        if g > 0.0 {
            hi = w;
        } else {
            lo = w;
        }
        let newton = w - g / (k + 1.0 / c);
        let inside = newton > lo && newton < hi;
        let step = (newton - w).abs();
        // Converged: the Newton step is below the tolerance. (Testing this before the bracket
        // keeps a converged iterate that sits on the bracket's end, where Newton's next point
        // rounds onto it, from falling back to bisection across the whole bracket.)
        if step <= tol {
            return if inside { newton } else { w };
        }
        // Or it will be: in Newton's quadratic convergence (the step shrinking by more than a
        // hundredfold) the next step is about K step^2 with K = step / last_step^2 from the
        // last two, so when that is below the tolerance this step's point is the root to
        // within it, and the evaluation that would only confirm it is saved.
        if inside
            && last_step.is_finite()
            && step < 1e-2 * last_step
            && step * (step / last_step).powi(2) <= tol
        {
            return newton;
        }
        last_step = step;
        let next = if inside { newton } else { 0.5 * (lo + hi) };
        let done = (next - w).abs() <= tol || hi - lo <= tol;
        w = next;
        if done {
            break;
        }
    }
    w
}

/// The threads' share w of the deflection u with a general thread force f(w) (the rollers in
/// parallel with their errors, which need not vanish at w = 0) in series with the member's
/// compliance c: the root of g(w) = f(w) - (u - w) / c, which rises strictly with w (f is
/// non-decreasing), bracketed by expanding from the linear estimate, then by regula falsi with
/// the Illinois modification (Dowell and Jarratt 1971) to rounding.
pub fn series_by(f: impl Fn(f64) -> f64, c: f64, u: f64) -> f64 {
    if c <= 0.0 {
        return u;
    }
    let g = |w: f64| f(w) - (u - w) / c;
    let mut span = u.abs().max(1e-9);
    let (mut lo, mut hi) = (u - span, u + span);
    let (mut g_lo, mut g_hi) = (g(lo), g(hi));
    for _ in 0..200 {
        if g_lo <= 0.0 && g_hi >= 0.0 {
            break;
        }
        span *= 2.0;
        if g_lo > 0.0 {
            lo -= span;
            g_lo = g(lo);
        }
        if g_hi < 0.0 {
            hi += span;
            g_hi = g(hi);
        }
    }
    let mut side = 0;
    for _ in 0..200 {
        let w = if g_hi != g_lo {
            (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
        } else {
            0.5 * (lo + hi)
        };
        let w = if w > lo && w < hi { w } else { 0.5 * (lo + hi) };
        let gw = g(w);
        if gw == 0.0 || hi - lo <= 1e-15 * (u.abs() + hi.abs()) {
            return w;
        }
        if gw > 0.0 {
            (hi, g_hi) = (w, gw);
            if side == 1 {
                g_lo *= 0.5;
            }
            side = 1;
        } else {
            (lo, g_lo) = (w, gw);
            if side == -1 {
                g_hi *= 0.5;
            }
            side = -1;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn hertz_like() -> SpringCurve {
        // F = a u^1.5 sampled as the thread curves are: dense near zero.
        let a = 2e15;
        let u: Vec<f64> = (0..33).map(|j| 4e-5 * (j as f64 / 32.0).powi(2)).collect();
        let f: Vec<f64> = u.iter().map(|x| a * x.powf(1.5)).collect();
        let s: Vec<f64> = u.iter().map(|x| 1.5 * a * x.sqrt()).collect();
        SpringCurve::with_energy(u, f, s)
    }

    #[test]
    fn series_deflections_add_and_stiffnesses_combine_in_series() {
        let curve = SpringCurve::linear(3e8);
        let c = 1.0 / 1e8;
        let (w, f, k) = series(&curve, c, 4e-6);
        // Two linear springs 3e8 and 1e8 in series: 7.5e7 N/m; the thread takes a quarter.
        assert_relative_eq!(f, 7.5e7 * 4e-6, max_relative = 1e-12);
        assert_relative_eq!(w, 1e-6, max_relative = 1e-12);
        assert_relative_eq!(k, 7.5e7, max_relative = 1e-12);
        let (w, f, _) = series(&curve, c, -4e-6);
        assert_relative_eq!(f, -300.0, max_relative = 1e-12);
        assert_relative_eq!(w, -1e-6, max_relative = 1e-12);
    }

    #[test]
    fn series_of_a_hardening_curve_inverts_the_sum_of_deflections() {
        let curve = hertz_like();
        let c = 2.5e-9;
        for force in [10.0, 1e3, 2e4, 5e4] {
            // Independent: the total deflection of a given force is the sum of both.
            let u = curve.deflection(force) + force * c;
            let (w, f, _) = series(&curve, c, u);
            assert_relative_eq!(f, force, max_relative = 1e-9);
            assert_relative_eq!(w, curve.deflection(force), max_relative = 1e-9);
        }
    }

    #[test]
    fn series_share_is_the_root_to_rounding_over_a_dense_sweep() {
        // Independent: bisection on g(w) = f(w) - (u - w) / c to the last bit, against the
        // Newton iteration (whose converged iterate can sit on its bracket's end, where it
        // used to fall back to bisection over the whole bracket).
        let curve = hertz_like();
        let c = 5.6e-10;
        let mut worst: f64 = 0.0;
        for k in 1..2000 {
            let u = 5e-5 * k as f64 / 2000.0;
            let g = |w: f64| curve.force(w).0 - (u - w) / c;
            let (mut lo, mut hi) = (0.0, u);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if g(mid) > 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            let root = 0.5 * (lo + hi);
            let w = series_share(&curve, c, u);
            worst = worst.max((w - root).abs() / u);
            // Started near the root (the operating point of a held load), far from it, from
            // beyond the bracket and from the curve's origin.
            for wp in [root * (1.0 + 1e-7), root * 0.9, 3e-5, 2.0 * u, 0.0] {
                let (fp, kp) = curve.force(wp);
                let w = series_share_near(&curve, c, u, (wp, fp, kp));
                worst = worst.max((w - root).abs() / u);
            }
        }
        assert!(worst < 1e-14, "{worst:e}");
    }

    #[test]
    fn general_series_agrees_with_the_curve_series_and_takes_offsets() {
        let curve = hertz_like();
        let c = 2.5e-9;
        for u in [1e-7, 3e-6, 2e-5, -1e-6] {
            let w0 = series(&curve, c, u).0;
            let w1 = series_by(|w| curve.force(w).0, c, u);
            assert_relative_eq!(w1, w0, max_relative = 1e-9, epsilon = 1e-18);
        }
        // An interference a: f(w) = curve(w + a); independent check: the total deflection of the
        // force it finds is the threads' plus the member's.
        let a = 2e-6;
        let u = 5e-6;
        let w = series_by(|w| curve.force(w + a).0, c, u);
        let force = curve.force(w + a).0;
        assert_relative_eq!(w + force * c, u, max_relative = 1e-9);
    }

    #[test]
    fn series_energy_gradient_is_the_force() {
        let curve = hertz_like();
        let c = 2.5e-9;
        let energy = |u: f64, c: f64| {
            let (w, f, _) = series(&curve, c, u);
            curve.energy(w) + 0.5 * c * f * f
        };
        for u in [2e-6, 1e-5, 3e-5] {
            let h = 1e-10;
            let (_, f, _) = series(&curve, c, u);
            assert_relative_eq!(
                (energy(u + h, c) - energy(u - h, c)) / (2.0 * h),
                f,
                max_relative = 1e-6
            );
            let dc = 1e-13;
            assert_relative_eq!(
                (energy(u, c + dc) - energy(u, c - dc)) / (2.0 * dc),
                -0.5 * f * f,
                max_relative = 1e-5
            );
        }
    }

    #[test]
    fn member_spring_is_e_a_over_the_free_length() {
        let m = MemberSpring {
            axial_rigidity: 7.8e7,
            origin: -0.03,
            mass: 0.1,
            damping: 0.0,
        };
        assert_relative_eq!(m.stiffness(0.2), 7.8e7 / 0.23, max_relative = 1e-12);
        assert_relative_eq!(m.compliance(0.2).0, 0.23 / 7.8e7, max_relative = 1e-12);
        assert_relative_eq!(m.compliance(0.2).1, 1.0 / 7.8e7, max_relative = 1e-12);
        assert_relative_eq!(m.compliance(-0.1).1, -1.0 / 7.8e7, max_relative = 1e-12);
    }
}
