//! Elastic threads: tooth deformation, Hertz point contact on the flanks, and the load
//! distribution over the engaged threads of a roller by deformation compatibility.
//!
//! Sources: Yamamoto's thread tooth deformation, Hertz point contact after Harris (Rolling
//! Bearing Analysis), the load distribution by deformation compatibility (collected in
//! `fmu-pack/doc/physics.md`), seed 000 (thread deformation modes, compatibility loops).
//!
//! Load convention: the tooth formulas take W, the axial load per unit circumferential length
//! of the thread. A thread turn of pitch diameter D that carries `c` point contacts of axial
//! load Q each is treated as a ring loaded by W = c Q / (pi D) (Yamamoto's smeared load; for
//! the screw and nut c is the roller count, for a roller 1). The local indentation at each
//! point contact is the Hertz approach, added in series. The smeared ring is stiffer than
//! the real tooth near a point load, so tooth deflection and root stress are lower bounds.
//!
//! Bending term: Yamamoto's form is used. Seed 000 prints
//! (1 - mu)^2 for (1 - nu^2), ln(b/a) for ln(a/b) and 4/(tan(beta) (b/a)^2) for
//! 4 (c/a)^2 tan(beta): at the tests' check point its bending term is -1.35e-6 against
//! Yamamoto's -3.37e-7 mm per N/mm (see the tests); the seed's form is not dimensionally
//! consistent in c and is taken as a typo.

use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// Elastic constants \[Pa\], \[-\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Young's modulus E \[Pa\].
    pub youngs_modulus: f64,
    /// Poisson's ratio nu \[-\].
    pub poisson_ratio: f64,
}

/// Straight-flank tooth proportions (Yamamoto): a root thickness, b thickness at the load
/// line, c root-to-load-line height, all axial or radial lengths \[m\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tooth {
    /// Thread pitch P \[m\].
    pub pitch: f64,
    /// Flank angle beta from the radial plane \[rad\].
    pub flank_angle: f64,
    /// Tooth thickness a at the root \[m\].
    pub a: f64,
    /// Tooth thickness b at the load line \[m\].
    pub b: f64,
    /// Height c from the root to the load line \[m\].
    pub c: f64,
}

impl Tooth {
    /// Tooth loaded at the pitch line, where it is P/2 thick, with dedendum h_f = c:
    /// a = b + 2 c tan(beta).
    pub(crate) fn at_pitch_line(pitch: f64, flank_angle: f64, dedendum: f64) -> Tooth {
        let b = 0.5 * pitch;
        Tooth {
            pitch,
            flank_angle,
            a: b + 2.0 * dedendum * flank_angle.tan(),
            b,
            c: dedendum,
        }
    }

    /// Bending, shear, root tilt and root shear displacements of the load point per unit W
    /// \[m per N/m\] (Yamamoto).
    pub fn compliances(&self, m: &Material) -> [f64; 4] {
        let (e, nu) = (m.youngs_modulus, m.poisson_ratio);
        let Tooth {
            pitch: p,
            flank_angle: beta,
            a,
            b,
            c,
        } = *self;
        let (t, cot) = (beta.tan(), 1.0 / beta.tan());
        let bending = (1.0 - nu * nu) * 3.0 / (4.0 * e)
            * ((1.0 - (2.0 - b / a).powi(2) + 2.0 * (a / b).ln()) * cot.powi(3)
                - 4.0 * (c / a).powi(2) * t);
        let shear = (1.0 + nu) * 6.0 / (5.0 * e) * cot * (a / b).ln();
        let tilt = (1.0 - nu * nu) * 12.0 * c / (PI * e * a * a) * (c - 0.5 * b * t);
        let root_shear = (1.0 - nu * nu) * 2.0 / (PI * e)
            * ((p / a) * ((p + 0.5 * a) / (p - 0.5 * a)).ln()
                + 0.5 * (4.0 * p * p / (a * a) - 1.0).ln());
        [bending, shear, tilt, root_shear]
    }
}

#[cfg(test)]
impl Tooth {
    /// Seed 000's printed bending term (kept only to document the difference; the tests
    /// compare it with Yamamoto's).
    pub(crate) fn seed000_bending(&self, m: &Material) -> f64 {
        let (e, mu) = (m.youngs_modulus, m.poisson_ratio);
        let Tooth {
            flank_angle: beta,
            a,
            b,
            ..
        } = *self;
        let t = beta.tan();
        3.0 * (1.0 - mu).powi(2) / (4.0 * e) * (1.0 - (2.0 - b / a).powi(2) + 2.0 * (b / a).ln())
            / t.powi(3)
            - 3.0 * (1.0 - mu).powi(2) / (4.0 * e * (b / a).powi(2)) * 4.0 / t
            + 6.0 * (1.0 + mu) / (5.0 * e * t.powi(3)) * (b / a).ln()
    }
}

/// The body behind the teeth, for the radial (dilation) term.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Body {
    /// Nut of outer diameter D_o.
    Nut { outer_diameter: f64 },
    /// Solid screw or roller.
    Solid,
    /// Hollow screw of bore D_i.
    Hollow { bore: f64 },
}

/// Axial displacement from radial dilation per unit W \[m per N/m\] (Yamamoto):
/// nut [(D_o^2 + D^2)/(D_o^2 - D^2) + nu], solid (1 - nu), hollow [(D^2 + D_i^2)/(D^2 - D_i^2) - nu],
/// times (tan^2(beta)/2)(D/P)/E. (Seed 000 writes 1/(2 tan^2 beta); the same at 45 deg.)
pub(crate) fn radial_compliance(
    body: Body,
    pitch_diameter: f64,
    pitch: f64,
    flank_angle: f64,
    m: &Material,
) -> f64 {
    let (d, nu) = (pitch_diameter, m.poisson_ratio);
    let factor = match body {
        Body::Nut { outer_diameter: o } => (o * o + d * d) / (o * o - d * d) + nu,
        Body::Solid => 1.0 - nu,
        Body::Hollow { bore: i } => (d * d + i * i) / (d * d - i * i) - nu,
    };
    factor * flank_angle.tan().powi(2) / 2.0 * (d / pitch) / m.youngs_modulus
}

/// Complete elliptic integrals K(m), E(m) of parameter m = e^2 < 1, by the AGM.
pub(crate) fn elliptic_ke(m: f64) -> (f64, f64) {
    let (mut a, mut b) = (1.0f64, (1.0 - m).sqrt());
    let mut c = m.sqrt();
    let mut sum = 0.5 * c * c; // 2^(n-1) c_n^2 for n = 0
    let mut pow = 0.5;
    for _ in 0..60 {
        if c.abs() < 1e-17 {
            break;
        }
        let an = 0.5 * (a + b);
        let bn = (a * b).sqrt();
        c = 0.5 * (a - b);
        a = an;
        b = bn;
        pow *= 2.0;
        sum += pow * c * c;
    }
    let k = PI / (2.0 * a);
    (k, k * (1.0 - sum))
}

/// Hertz point contact of two bodies (after Harris, Rolling Bearing Analysis), for a given
/// curvature sum and difference and effective modulus.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hertz {
    /// Curvature sum \[1/m\].
    pub sum_rho: f64,
    /// Curvature difference F(rho) in [0, 1).
    pub f_rho: f64,
    /// E' with 2/E' = (1 - nu1^2)/E1 + (1 - nu2^2)/E2 \[Pa\].
    pub e_prime: f64,
    /// Ellipticity a/b.
    pub kappa: f64,
    /// Semi-axis coefficient a* \[-\]: a = a* (3 Q / (E' sum_rho))^(1/3).
    pub a_star: f64,
    /// Semi-axis coefficient b* \[-\]: b = b* (3 Q / (E' sum_rho))^(1/3).
    pub b_star: f64,
    /// Approach coefficient delta* \[-\]: delta = delta* (3 Q / (E' sum_rho))^(2/3) sum_rho / 2.
    pub delta_star: f64,
}

impl Hertz {
    /// The contact of curvature sum `sum_rho` \[1/m\], curvature difference `f_rho` \[-\] and
    /// effective modulus `e_prime` \[Pa\]: solves the ellipticity kappa and the coefficients a*,
    /// b*, delta*.
    pub fn new(sum_rho: f64, f_rho: f64, e_prime: f64) -> Hertz {
        let kappa = Self::solve_kappa(f_rho);
        let (k, e) = elliptic_ke(1.0 - 1.0 / (kappa * kappa));
        Hertz {
            sum_rho,
            f_rho,
            e_prime,
            kappa,
            a_star: (2.0 * kappa * kappa * e / PI).cbrt(),
            b_star: (2.0 * e / (PI * kappa)).cbrt(),
            delta_star: 2.0 * k / PI * (PI / (2.0 * kappa * kappa * e)).cbrt(),
        }
    }

    /// F(rho) = [(k^2 + 1) E - 2 K] / [(k^2 - 1) E], e^2 = 1 - 1/k^2, solved for k >= 1.
    fn solve_kappa(f_rho: f64) -> f64 {
        if f_rho <= 1e-12 {
            return 1.0;
        }
        let f = |kappa: f64| {
            let (k, e) = elliptic_ke(1.0 - 1.0 / (kappa * kappa));
            ((kappa * kappa + 1.0) * e - 2.0 * k) / ((kappa * kappa - 1.0) * e)
        };
        let (mut lo, mut hi) = (0.0f64, 12.0f64); // ln(kappa)
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(mid.exp()) < f_rho {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo < 1e-14 {
                break;
            }
        }
        (0.5 * (lo + hi)).exp()
    }

    fn scale(&self, q: f64) -> f64 {
        3.0 * q / (self.e_prime * self.sum_rho)
    }

    /// Normal approach under normal load q \[m\].
    pub fn approach(&self, q: f64) -> f64 {
        self.delta_star * self.scale(q.max(0.0)).powf(2.0 / 3.0) * self.sum_rho / 2.0
    }

    /// Semi-axes (a, b) of the contact ellipse \[m\].
    pub(crate) fn semi_axes(&self, q: f64) -> (f64, f64) {
        let s = self.scale(q.max(0.0)).cbrt();
        (self.a_star * s, self.b_star * s)
    }

    /// Peak pressure 3 q / (2 pi a b) \[Pa\].
    pub(crate) fn peak_pressure(&self, q: f64) -> f64 {
        let (a, b) = self.semi_axes(q);
        if q <= 0.0 {
            0.0
        } else {
            3.0 * q / (2.0 * PI * a * b)
        }
    }
}

/// Screw-roller flank curvatures (fmu-pack/doc/physics.md): sum sin(beta)(2/r_r + 1/r_s),
/// F = r_r/(2 r_s + r_r).
pub(crate) fn screw_roller_curvature(r_s: f64, r_r: f64, beta: f64) -> (f64, f64) {
    (
        beta.sin() * (2.0 / r_r + 1.0 / r_s),
        r_r / (2.0 * r_s + r_r),
    )
}

/// Nut-roller flank curvatures (concave nut): sum sin(beta)(2/r_r - 1/r_n), F = r_r/(2 r_n - r_r).
pub(crate) fn nut_roller_curvature(r_n: f64, r_r: f64, beta: f64) -> (f64, f64) {
    (
        beta.sin() * (2.0 / r_r - 1.0 / r_n),
        r_r / (2.0 * r_n - r_r),
    )
}

/// Axial force-approach law of one thread contact, teeth and Hertz in series:
/// w(Q) = tooth Q + hertz Q^(2/3), with Q the axial load of the contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ContactLaw {
    /// Axial tooth compliance of both teeth per contact \[m/N\].
    pub tooth: f64,
    /// Hertz coefficient of the axial approach \[m / N^(2/3)\].
    pub hertz: f64,
}

impl ContactLaw {
    pub fn approach(&self, q: f64) -> f64 {
        if q <= 0.0 {
            0.0
        } else {
            self.tooth * q + self.hertz * q.powf(2.0 / 3.0)
        }
    }

    /// Axial load at axial approach w (zero when w <= 0: threads carry no tension) and dQ/dw.
    pub fn load(&self, w: f64) -> (f64, f64) {
        if w <= 0.0 {
            return (0.0, 0.0);
        }
        // s = Q^(1/3): tooth s^3 + hertz s^2 = w. Newton from the right converges monotonically.
        let mut s = (w / self.tooth).cbrt().min((w / self.hertz).sqrt());
        for _ in 0..60 {
            let f = self.tooth * s * s * s + self.hertz * s * s - w;
            let df = 3.0 * self.tooth * s * s + 2.0 * self.hertz * s;
            let ds = f / df;
            s -= ds;
            if ds.abs() <= 1e-15 * s {
                break;
            }
        }
        let q = s * s * s;
        (q, 1.0 / (self.tooth + 2.0 / 3.0 * self.hertz / s))
    }
}

/// One roller's share of a stage for the load distribution: bars between thread stations
/// and the thread contacts at each station.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct RollerSector {
    pub threads: usize,
    /// Axial stiffness of one pitch of the screw, roller and nut bodies, per roller share \[N/m\].
    pub screw_segment: f64,
    pub roller_segment: f64,
    pub nut_segment: f64,
    /// The screw's load enters at the end where the nut is supported (true) or at the other.
    pub same_side: bool,
    pub screw_contact: ContactLaw,
    pub nut_contact: ContactLaw,
    /// Initial axial clearance of each thread contact (modifications, pitch errors) \[m\].
    pub screw_gap: Vec<f64>,
    pub nut_gap: Vec<f64>,
}

/// Solution of the load distribution of one roller.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Distribution {
    /// Axial load of each thread contact, from the supported end of the nut \[N\].
    pub screw_side: Vec<f64>,
    pub nut_side: Vec<f64>,
    /// Axial displacement of the screw's load point relative to the nut support \[m\].
    pub displacement: f64,
    /// Tangent stiffness dF/du of the roller's share \[N/m\].
    pub stiffness: f64,
    pub iterations: usize,
}

impl RollerSector {
    /// Node index: station-major (screw, roller, nut) keeps the system banded.
    fn node(i: usize, body: usize) -> usize {
        3 * i + body
    }

    fn assemble(&self, u: &DVector<f64>, load: f64, k: &mut DMatrix<f64>, r: &mut DVector<f64>) {
        let n = self.threads;
        k.fill(0.0);
        // r = external - internal forces.
        r.fill(0.0);
        let load_node = Self::node(if self.same_side { 0 } else { n - 1 }, 0);
        r[load_node] += load;
        let reg = 1e-12 * self.roller_segment; // keeps the unloaded roller and screw determinate
        for i in 0..3 * n {
            k[(i, i)] += reg;
            r[i] -= reg * u[i];
        }
        let spring = |a: usize,
                      b: Option<usize>,
                      kk: f64,
                      f: f64,
                      k: &mut DMatrix<f64>,
                      r: &mut DVector<f64>| {
            // Force f pulls a toward b (tension positive), tangent kk.
            k[(a, a)] += kk;
            r[a] += f;
            if let Some(b) = b {
                k[(b, b)] += kk;
                k[(a, b)] -= kk;
                k[(b, a)] -= kk;
                r[b] -= f;
            }
        };
        for i in 0..n {
            for (body, ks) in [
                (0, self.screw_segment),
                (1, self.roller_segment),
                (2, self.nut_segment),
            ] {
                if i + 1 < n {
                    let (a, b) = (Self::node(i, body), Self::node(i + 1, body));
                    spring(a, Some(b), ks, ks * (u[b] - u[a]), k, r);
                }
            }
        }
        // The nut body from its support face to the first thread: half a pitch to ground.
        let n0 = Self::node(0, 2);
        spring(
            n0,
            None,
            2.0 * self.nut_segment,
            -2.0 * self.nut_segment * u[n0],
            k,
            r,
        );
        for i in 0..n {
            let (s, ro, nu) = (Self::node(i, 0), Self::node(i, 1), Self::node(i, 2));
            // Screw flank pushes the roller in +x: approach u_s - u_r - gap.
            let (q, dq) = self.screw_contact.load(u[s] - u[ro] - self.screw_gap[i]);
            k[(s, s)] += dq;
            k[(ro, ro)] += dq;
            k[(s, ro)] -= dq;
            k[(ro, s)] -= dq;
            r[s] -= q;
            r[ro] += q;
            // Roller flank pushes the nut in +x: approach u_r - u_n - gap.
            let (q, dq) = self.nut_contact.load(u[ro] - u[nu] - self.nut_gap[i]);
            k[(ro, ro)] += dq;
            k[(nu, nu)] += dq;
            k[(ro, nu)] -= dq;
            k[(nu, ro)] -= dq;
            r[ro] -= q;
            r[nu] += q;
        }
    }

    /// Solves for the axial load `load` (>= 0) of this roller by damped Newton; `guess` is a
    /// previous displacement vector to start from.
    pub(crate) fn solve(
        &self,
        load: f64,
        guess: Option<&DVector<f64>>,
    ) -> Result<(Distribution, DVector<f64>), String> {
        let n = self.threads;
        let dim = 3 * n;
        let mut k = DMatrix::zeros(dim, dim);
        let mut r = DVector::zeros(dim);
        let mut u = match guess {
            Some(g) if g.len() == dim => g.clone(),
            _ => self.linear_guess(load),
        };
        let tol = 1e-10 * load.max(1e-6);
        let mut iterations = 0;
        loop {
            self.assemble(&u, load, &mut k, &mut r);
            let norm = r.amax();
            if norm <= tol {
                break;
            }
            iterations += 1;
            if iterations > 100 {
                return Err(format!(
                    "load distribution did not converge (residual {norm:e} N at {load} N)"
                ));
            }
            let du = k
                .clone()
                .cholesky()
                .map(|c| c.solve(&r))
                .or_else(|| k.clone().lu().solve(&r))
                .ok_or("singular thread stiffness matrix")?;
            // Backtracking on the residual norm.
            let mut step = 1.0;
            let mut trial_r = DVector::zeros(dim);
            let mut trial_k = DMatrix::zeros(dim, dim);
            loop {
                let trial = &u + &du * step;
                self.assemble(&trial, load, &mut trial_k, &mut trial_r);
                if trial_r.amax() < norm || step < 1e-4 {
                    u = trial;
                    break;
                }
                step *= 0.5;
            }
        }
        // Tangent stiffness at the load node: K du = e_load.
        let load_node = Self::node(if self.same_side { 0 } else { n - 1 }, 0);
        let mut e = DVector::zeros(dim);
        e[load_node] = 1.0;
        let du = k
            .clone()
            .cholesky()
            .map(|c| c.solve(&e))
            .or_else(|| k.lu().solve(&e))
            .ok_or("singular thread stiffness matrix")?;
        let mut d = Distribution {
            screw_side: vec![0.0; n],
            nut_side: vec![0.0; n],
            displacement: u[load_node],
            stiffness: 1.0 / du[load_node],
            iterations,
        };
        for i in 0..n {
            d.screw_side[i] = self
                .screw_contact
                .load(u[Self::node(i, 0)] - u[Self::node(i, 1)] - self.screw_gap[i])
                .0;
            d.nut_side[i] = self
                .nut_contact
                .load(u[Self::node(i, 1)] - u[Self::node(i, 2)] - self.nut_gap[i])
                .0;
        }
        Ok((d, u))
    }

    /// Start: contacts as linear springs of their secant stiffness at an even share.
    fn linear_guess(&self, load: f64) -> DVector<f64> {
        let n = self.threads;
        let q = (load / n as f64).max(1e-9);
        let ks = q / self.screw_contact.approach(q);
        let kn = q / self.nut_contact.approach(q);
        let lin = RollerSector {
            screw_contact: ContactLaw {
                tooth: 1.0 / ks,
                hertz: 0.0,
            },
            nut_contact: ContactLaw {
                tooth: 1.0 / kn,
                hertz: 0.0,
            },
            screw_gap: vec![0.0; n],
            nut_gap: vec![0.0; n],
            ..self.clone()
        };
        let dim = 3 * n;
        // Linear springs with zero gap: one Newton step from zero is exact, except that the
        // contact law returns zero tangent at w = 0, so assemble with a tiny positive approach.
        let mut u = DVector::zeros(dim);
        for i in 0..n {
            u[Self::node(i, 0)] = 2e-15;
            u[Self::node(i, 1)] = 1e-15;
        }
        let mut k = DMatrix::zeros(dim, dim);
        let mut r = DVector::zeros(dim);
        lin.assemble(&u, load, &mut k, &mut r);
        match k.lu().solve(&r) {
            Some(du) => {
                let mut g = u + du;
                // Shift by the gaps so every contact starts engaged.
                let gmax = self
                    .screw_gap
                    .iter()
                    .chain(&self.nut_gap)
                    .fold(0.0f64, |m, g| m.max(*g));
                for i in 0..n {
                    g[Self::node(i, 0)] += 2.0 * gmax;
                    g[Self::node(i, 1)] += gmax;
                }
                g
            }
            None => DVector::zeros(dim),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const STEEL_CHECK: Material = Material {
        youngs_modulus: 212e3,
        poisson_ratio: 0.29,
    }; // N/mm^2

    #[test]
    fn tooth_compliances_match_physics_md_check_point() {
        // The check point of fmu-pack/doc/physics.md: E = 212 GPa, nu = 0.29, P = 2, a = 1.95, b = 0.85, c = 0.55 mm, beta = 45 deg,
        // in mm per N/mm: d1 = -3.37e-7, d2 = 6.06e-6, d3 = 2.98e-7, d4 = 4.61e-6.
        let t = Tooth {
            pitch: 2.0,
            flank_angle: PI / 4.0,
            a: 1.95,
            b: 0.85,
            c: 0.55,
        };
        let d = t.compliances(&STEEL_CHECK);
        assert_relative_eq!(d[0], -3.37e-7, max_relative = 2e-3);
        assert_relative_eq!(d[1], 6.06e-6, max_relative = 2e-3);
        assert_relative_eq!(d[2], 2.98e-7, max_relative = 2e-3);
        assert_relative_eq!(d[3], 4.61e-6, max_relative = 2e-3);
        // Seed 000's printed bending term differs by a factor of about 4 and is not used.
        let seed = t.seed000_bending(&STEEL_CHECK);
        assert!((seed / d[0]).abs() > 3.0, "seed 000 bending {seed:e}");
        // at_pitch_line builds the same tooth from P, beta and the dedendum when b = P/2.
        let t2 = Tooth::at_pitch_line(2.0, PI / 4.0, 0.5);
        assert_relative_eq!(t2.a, 1.0 + 1.0, max_relative = 1e-15);
    }

    #[test]
    fn si_units_scale_consistently() {
        // Same tooth in metres and pascals: delta per unit W in m per N/m is 1e-6 times mm per N/mm.
        let t = Tooth {
            pitch: 2e-3,
            flank_angle: PI / 4.0,
            a: 1.95e-3,
            b: 0.85e-3,
            c: 0.55e-3,
        };
        let d = t.compliances(&Material {
            youngs_modulus: 212e9,
            poisson_ratio: 0.29,
        });
        assert_relative_eq!(d[1], 6.06e-12, max_relative = 2e-3);
    }

    #[test]
    fn elliptic_integrals() {
        let (k, e) = elliptic_ke(0.0);
        assert_relative_eq!(k, PI / 2.0, max_relative = 1e-15);
        assert_relative_eq!(e, PI / 2.0, max_relative = 1e-15);
        let (k, e) = elliptic_ke(0.5);
        assert_relative_eq!(k, 1.854_074_677_301_372, max_relative = 1e-14);
        assert_relative_eq!(e, 1.350_643_881_047_675, max_relative = 1e-14);
        let (k, e) = elliptic_ke(0.99);
        assert_relative_eq!(k, 3.695_637_362_989_875, max_relative = 1e-13);
        assert_relative_eq!(e, 1.015_993_545_025_224, max_relative = 1e-13);
    }

    #[test]
    fn hertz_equal_curvatures_is_the_circular_contact() {
        // Sphere of radius R on a plane: a = (3 Q R / (4 E*))^(1/3), delta = a^2 / R.
        let (r, q, e, nu) = (5e-3, 1000.0, 212e9, 0.29);
        let e_star = e / (2.0 * (1.0 - nu * nu));
        let h = Hertz::new(2.0 / r, 0.0, 2.0 * e_star);
        assert_relative_eq!(h.kappa, 1.0);
        let a = (3.0 * q * r / (4.0 * e_star)).cbrt();
        let (ha, hb) = h.semi_axes(q);
        assert_relative_eq!(ha, a, max_relative = 1e-12);
        assert_relative_eq!(hb, a, max_relative = 1e-12);
        assert_relative_eq!(h.approach(q), a * a / r, max_relative = 1e-12);
        assert_relative_eq!(
            h.peak_pressure(q),
            3.0 * q / (2.0 * PI * a * a),
            max_relative = 1e-12
        );
    }

    #[test]
    fn hertz_agrees_with_hamrock_brewe_approximation() {
        // Screw-roller contact of the inverted design: R_y/R_x from the curvatures.
        let (sum, f) = screw_roller_curvature(11.25e-3, 3.75e-3, PI / 4.0);
        let h = Hertz::new(sum, f, 212e9 / (1.0 - 0.29f64.powi(2)));
        // Principal curvature sums: rho_x = 2 sin(b)/r_r... in x and y: A + B = sum/2, B - A = F sum/2.
        let (a_c, b_c) = (0.25 * sum * (1.0 - f), 0.25 * sum * (1.0 + f));
        let ratio = b_c / a_c; // R_y / R_x
        let kappa_hb = 1.0339 * ratio.powf(0.636);
        assert_relative_eq!(h.kappa, kappa_hb, max_relative = 0.03);
        assert!(h.kappa > 1.0);
    }

    #[test]
    fn contact_law_inverts() {
        let c = ContactLaw {
            tooth: 2e-10,
            hertz: 3e-8,
        };
        for q in [1e-3, 1.0, 100.0, 1e4] {
            let w = c.approach(q);
            let (q2, dq) = c.load(w);
            assert_relative_eq!(q2, q, max_relative = 1e-12);
            let h = 1e-7 * w;
            let fd = (c.load(w + h).0 - c.load(w - h).0) / (2.0 * h);
            assert_relative_eq!(dq, fd, max_relative = 1e-5);
        }
        assert_eq!(c.load(-1e-6), (0.0, 0.0));
    }

    fn sector(n: usize, same_side: bool) -> RollerSector {
        RollerSector {
            threads: n,
            screw_segment: 2e9,
            roller_segment: 3e9,
            nut_segment: 2.5e9,
            same_side,
            screw_contact: ContactLaw {
                tooth: 3e-9,
                hertz: 6e-8,
            },
            nut_contact: ContactLaw {
                tooth: 3e-9,
                hertz: 5e-8,
            },
            screw_gap: vec![0.0; n],
            nut_gap: vec![0.0; n],
        }
    }

    #[test]
    fn distribution_sums_to_the_load_and_decays_from_the_loaded_end() {
        let s = sector(12, true);
        let (d, _) = s.solve(2000.0, None).unwrap();
        assert_relative_eq!(
            d.screw_side.iter().sum::<f64>(),
            2000.0,
            max_relative = 1e-9
        );
        assert_relative_eq!(d.nut_side.iter().sum::<f64>(), 2000.0, max_relative = 1e-9);
        assert!(d.screw_side.iter().all(|&q| q >= 0.0) && d.nut_side.iter().all(|&q| q >= 0.0));
        // Same-side loading: the first thread carries most, decreasing away from the loaded end.
        for w in d.nut_side.windows(2) {
            assert!(w[0] > w[1], "{:?}", d.nut_side);
        }
        assert!(d.nut_side[0] > 2000.0 / 12.0 * 1.1);
        assert!(d.stiffness > 0.0 && d.displacement > 0.0);
    }

    #[test]
    fn distribution_converges_and_stiffness_rises_with_load() {
        let s = sector(12, true);
        let (d1, _) = s.solve(500.0, None).unwrap();
        let (d2, _) = s.solve(5000.0, None).unwrap();
        assert!(
            d2.stiffness > d1.stiffness,
            "{} {}",
            d1.stiffness,
            d2.stiffness
        );
        // Tangent stiffness matches the secant slope of the displacement curve.
        let (a, _) = s.solve(4990.0, None).unwrap();
        let (b, _) = s.solve(5010.0, None).unwrap();
        assert_relative_eq!(
            20.0 / (b.displacement - a.displacement),
            d2.stiffness,
            max_relative = 1e-4
        );
    }

    #[test]
    fn thread_relief_at_the_loaded_end_unloads_the_first_thread() {
        let plain = sector(12, true);
        let mut relieved = sector(12, true);
        relieved.nut_gap[0] = 2e-6;
        relieved.nut_gap[1] = 1e-6;
        let (a, _) = plain.solve(2000.0, None).unwrap();
        let (b, _) = relieved.solve(2000.0, None).unwrap();
        assert!(b.nut_side[0] < a.nut_side[0]);
        assert_relative_eq!(b.nut_side.iter().sum::<f64>(), 2000.0, max_relative = 1e-9);
        // A relief larger than the approach unloads the thread completely (no tension).
        relieved.nut_gap[0] = 1e-3;
        let (c, _) = relieved.solve(2000.0, None).unwrap();
        assert_eq!(c.nut_side[0], 0.0);
    }

    #[test]
    fn opposite_side_loading_is_more_even() {
        let (same, _) = sector(12, true).solve(2000.0, None).unwrap();
        let (opp, _) = sector(12, false).solve(2000.0, None).unwrap();
        let spread = |v: &[f64]| {
            v.iter().cloned().fold(0.0, f64::max) / v.iter().cloned().fold(f64::MAX, f64::min)
        };
        assert!(spread(&opp.nut_side) < spread(&same.nut_side));
    }
}
