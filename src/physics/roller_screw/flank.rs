//! Contact geometry of the thread flanks: where a roller's flank touches the screw's or the
//! nut's, the common normal there, and how the bodies' velocities make the sliding velocity
//! at that point; plus the friction of a contact that slides and spins at once.
//!
//! Sources: Jones and Velinsky (2013), contact kinematics in the roller screw (the contact
//! point lies off the line of centres wherever the two helices cross); Velinsky, Chu and
//! Lasky (2009) for the sliding it causes; Harris and Kotzalas (2007) for the spin (pivoting)
//! friction moment of a Hertz contact, 3 mu Q a E(e) / 8 under full sliding; Johnson, *Contact
//! Mechanics* (1985), §8.2 (Coulomb traction over a Hertz patch that slides and spins). Full
//! citations in `fmu-pack/doc/references.md`; the derivation in `fmu-pack/doc/physics.md`
//! (Thread contact kinematics).
//!
//! Frame: the roller's local frame, x radial from the member axis through the roller axis
//! (at the orbit radius R), y tangential in the sense of positive orbit angle, z axial. The
//! member (screw or nut) has its axis on z. Flanks:
//! - the member's are straight in its axial section, at flank angle beta from the radial
//!   plane, swept along a helix of signed lead L_m;
//! - the roller's have the convex arc profile of radius rho = r_r / sin(beta) centred on the
//!   roller axis (the profile that puts the Hertz contact at the pitch radius), swept along
//!   the roller's helix of signed lead P_r.
//!
//! Flank `sg` (+1 or -1, the two flanks of `contacts.rs`' thread_side) of a side penetrates
//! by
//!   pen(x, y) = sg u(x, y) + h_m(r) + t_r(r') + const,
//!   u = s (c_m - c_r),  c_m = L_m phi / 2 pi,  c_r = P_r chi / 2 pi,
//! with s = +1 on the screw side and -1 on the nut side (the approach u of `kinematics.rs`
//! written at every point instead of the line of centres), phi the angle about the member
//! axis, chi about the roller axis from the line of centres, h_m the member ridge's half
//! thickness (screw: -(r - r_s) tan(beta), nut: (r - r_n) tan(beta)) and t_r =
//! sqrt(rho^2 - r'^2) the roller ridge's. The contact point is the maximum of pen: there the
//! two flank surfaces z_m = c_m + sg s h_m and z_r = c_r - sg s t_r have one tangent plane.
//! On the line of centres the radial slopes match by the choice of rho; the tangential slopes
//! differ by (L_m / r_m -/+ P_r / r_r) / 2 pi wherever the helices cross, and the maximum
//! moves off the line of centres until the flanks' curvatures make up the difference.

use std::f64::consts::{PI, TAU};
use std::sync::OnceLock;

/// One thread side of a roller (screw side or nut side) for the contact search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlankPair {
    /// The screw side (external member) or the nut side (internal member).
    pub screw_side: bool,
    /// Pitch radius of the member \[m\].
    pub member_radius: f64,
    /// Pitch radius of the roller \[m\].
    pub roller_radius: f64,
    /// Signed lead of the member (right hand positive) \[m/rev\].
    pub member_lead: f64,
    /// Signed lead of the roller \[m/rev\].
    pub roller_lead: f64,
    /// Flank angle beta from the radial plane \[rad\].
    pub flank_angle: f64,
}

/// The contact of one flank: point, normal and tangent basis in the roller's local frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlankContact {
    /// Contact point (x, y) in the plane of the axes' normal \[m\]; the axial coordinate
    /// follows the thread phase and does not enter the velocities.
    pub point: [f64; 2],
    /// Unit normal of the flanks there, oriented with a positive axial component.
    pub normal: [f64; 3],
    /// Unit tangents: t1 along the circumference (e_y projected on the tangent plane), t2 =
    /// sg n x t1 along the flank in its axial section.
    pub tangents: [[f64; 3]; 2],
}

impl FlankPair {
    fn sign(&self) -> f64 {
        if self.screw_side {
            1.0
        } else {
            -1.0
        }
    }

    /// Orbit radius R: the roller axis' distance from the member axis \[m\].
    fn orbit_radius(&self) -> f64 {
        if self.screw_side {
            self.member_radius + self.roller_radius
        } else {
            self.member_radius - self.roller_radius
        }
    }

    /// Profile radius of the roller flank, r_r / sin(beta) \[m\].
    fn roller_profile_radius(&self) -> f64 {
        self.roller_radius / self.flank_angle.sin()
    }

    /// Angle about the roller axis of (x, y), measured from the line of centres on this side
    /// (towards the member axis on the screw side, away from it on the nut side).
    fn roller_angle(&self, x: f64, y: f64) -> f64 {
        let d = x - self.orbit_radius();
        if self.screw_side {
            (-y).atan2(-d)
        } else {
            y.atan2(d)
        }
    }

    /// Axial heights of the member flank surface and of the roller flank surface of flank
    /// `sg` at (x, y), both from the thread phase origin (module documentation) \[m\].
    pub fn surfaces(&self, sg: f64, x: f64, y: f64) -> (f64, f64) {
        let s = self.sign();
        let tb = self.flank_angle.tan();
        let r = x.hypot(y);
        let rr = (x - self.orbit_radius()).hypot(y);
        let rho = self.roller_profile_radius();
        let c_m = self.member_lead * y.atan2(x) / TAU;
        let c_r = self.roller_lead * self.roller_angle(x, y) / TAU;
        let h_m = if self.screw_side {
            -(r - self.member_radius) * tb
        } else {
            (r - self.member_radius) * tb
        };
        let t_r = (rho * rho - rr * rr).max(0.0).sqrt();
        (c_m + sg * s * h_m, c_r - sg * s * t_r)
    }

    /// Penetration of flank `sg` at (x, y) up to a constant \[m\].
    pub fn penetration(&self, sg: f64, x: f64, y: f64) -> f64 {
        let (zm, zr) = self.surfaces(sg, x, y);
        sg * self.sign() * (zm - zr)
    }

    /// The contact of flank `sg`: Newton's method on the gradient of the penetration (its
    /// maximum), from the pitch point on the line of centres, with central differences.
    pub fn contact(&self, sg: f64) -> FlankContact {
        let scale = self.roller_radius;
        let hd = 1e-5 * scale;
        let f = |x: f64, y: f64| self.penetration(sg, x, y);
        let grad = |x: f64, y: f64| {
            [
                (f(x + hd, y) - f(x - hd, y)) / (2.0 * hd),
                (f(x, y + hd) - f(x, y - hd)) / (2.0 * hd),
            ]
        };
        let (mut x, mut y) = (self.member_radius, 0.0);
        for _ in 0..50 {
            let g = grad(x, y);
            let gx = [grad(x + hd, y), grad(x - hd, y)];
            let gy = [grad(x, y + hd), grad(x, y - hd)];
            let hxx = (gx[0][0] - gx[1][0]) / (2.0 * hd);
            let hxy = 0.5 * ((gx[0][1] - gx[1][1]) + (gy[0][0] - gy[1][0])) / (2.0 * hd);
            let hyy = (gy[0][1] - gy[1][1]) / (2.0 * hd);
            let det = hxx * hyy - hxy * hxy;
            let dx = -(hyy * g[0] - hxy * g[1]) / det;
            let dy = -(hxx * g[1] - hxy * g[0]) / det;
            // A step at most a tenth of the roller radius keeps Newton on the near maximum.
            let step = dx.hypot(dy);
            let cut = (0.1 * scale / step).min(1.0);
            x += cut * dx;
            y += cut * dy;
            if step < 1e-13 * scale {
                break;
            }
        }
        self.contact_at(sg, x, y, hd)
    }

    /// Normal and tangents of the member flank at (x, y).
    fn contact_at(&self, sg: f64, x: f64, y: f64, hd: f64) -> FlankContact {
        let zm = |x: f64, y: f64| self.surfaces(sg, x, y).0;
        let dzx = (zm(x + hd, y) - zm(x - hd, y)) / (2.0 * hd);
        let dzy = (zm(x, y + hd) - zm(x, y - hd)) / (2.0 * hd);
        let n = unit([-dzx, -dzy, 1.0]);
        let ey = [0.0, 1.0, 0.0];
        let d = dot(ey, n);
        let t1 = unit([-d * n[0], 1.0 - d * n[1], -d * n[2]]);
        // The flanks mirror each other: with t2 = sg n x t1, the same relative motion of the
        // bodies gives both flanks the same sign of slip along t2, so that a side's creep
        // state can drive the friction of both flanks (contacts.rs blends them by load).
        let t2 = cross(n, t1).map(|c| sg * c);
        FlankContact {
            point: [x, y],
            normal: n,
            tangents: [t1, t2],
        }
    }

    /// Velocity coefficients of the contact (see [`SlipRow`]).
    pub fn rows(&self, c: &FlankContact) -> [SlipRow; 2] {
        let r_orb = self.orbit_radius();
        let [x, y] = c.point;
        // Roller material at P: axis velocity (e', R alpha', z') + psi' z x (P - A); member
        // material: theta_m' z x P + z_m' e_z. Sliding = roller minus member.
        let spin = [-y, x - r_orb, 0.0];
        let member_rotation = [y, -x, 0.0];
        std::array::from_fn(|k| {
            let t = c.tangents[k];
            SlipRow {
                float: t[0],
                orbit: r_orb * t[1],
                spin: dot(t, spin),
                axial: t[2],
                member_rotation: dot(t, member_rotation),
                member_axial: -t[2],
            }
        })
    }
}

/// One component of the sliding velocity (roller relative to member) at a contact, along a
/// tangent t: v_t = float e' + orbit alpha' + spin psi' + axial z' + member_rotation
/// theta_m' + member_axial z_m' (the roller's tilt and skew enter through the axis velocity
/// at the station, e' + gamma_r' xi and R alpha' + gamma_t' xi). Each coefficient is also the
/// generalized force per unit friction force along t on that coordinate.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SlipRow {
    /// Per radial float rate of the roller axis \[m/s per m/s\].
    pub float: f64,
    /// Per orbit rate \[m/s per rad/s\].
    pub orbit: f64,
    /// Per absolute spin rate of the roller \[m/s per rad/s\].
    pub spin: f64,
    /// Per axial velocity of the roller \[-\].
    pub axial: f64,
    /// Per rotation rate of the member \[m/s per rad/s\].
    pub member_rotation: f64,
    /// Per axial velocity of the member \[-\].
    pub member_axial: f64,
}

impl SlipRow {
    /// The weighted sum a self + b other (blending the two flanks of a side by their loads).
    pub fn blend(&self, a: f64, o: &SlipRow, b: f64) -> SlipRow {
        SlipRow {
            float: a * self.float + b * o.float,
            orbit: a * self.orbit + b * o.orbit,
            spin: a * self.spin + b * o.spin,
            axial: a * self.axial + b * o.axial,
            member_rotation: a * self.member_rotation + b * o.member_rotation,
            member_axial: a * self.member_axial + b * o.member_axial,
        }
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

/// Coulomb friction over a Hertz patch that slides with speed v and spins with omega about its
/// normal (Johnson 1985, §8.2, full sliding; the patch circular of radius a, pressure
/// p0 sqrt(1 - r^2/a^2)): each point slides at v e_x + omega e_z x r and carries mu p against
/// its own slip. The net force is along -v with magnitude mu N phi_F(kappa), the moment about
/// the normal mu N a phi_M(kappa), for the spin ratio kappa = |omega| a / |v|. phi_F(0) = 1,
/// phi_F(inf) = 0, phi_M(0) = 0, phi_M(inf) = 3 pi / 16 (the pure-spin moment).
#[derive(Debug)]
pub struct SpinSlide {
    force: Vec<f64>,
    moment: Vec<f64>,
}

/// Table points in s = kappa / (1 + kappa) over [0, 1].
const SPIN_TABLE: usize = 257;

impl SpinSlide {
    /// The shared table (computed once per process, about 10 ms).
    pub fn get() -> &'static SpinSlide {
        static TABLE: OnceLock<SpinSlide> = OnceLock::new();
        TABLE.get_or_init(SpinSlide::compute)
    }

    fn compute() -> SpinSlide {
        let mut force = Vec::with_capacity(SPIN_TABLE);
        let mut moment = Vec::with_capacity(SPIN_TABLE);
        for i in 0..SPIN_TABLE {
            let s = i as f64 / (SPIN_TABLE - 1) as f64;
            let (f, m) = Self::integrate(s);
            force.push(f);
            moment.push(m);
        }
        SpinSlide { force, moment }
    }

    /// (phi_F, phi_M) at s = kappa / (1 + kappa) by quadrature over the unit disk: r = sin(t)
    /// makes the Hertz weight (3 / 2 pi) sqrt(1 - r^2) r dr = (3 / 2 pi) sin t cos^2 t dt
    /// smooth; midpoint rule, 160 x 320 points. Slip scaled by 1 / (|v| + |omega| a): (1 - s) e_x
    /// + s e_z x r.
    pub fn integrate(s: f64) -> (f64, f64) {
        let (nt, nf) = (160usize, 320usize);
        let (mut f, mut m) = (0.0, 0.0);
        for i in 0..nt {
            let t = (i as f64 + 0.5) * (0.5 * PI) / nt as f64;
            let (r, w) = (t.sin(), t.sin() * t.cos() * t.cos());
            for j in 0..nf {
                let ph = (j as f64 + 0.5) * TAU / nf as f64;
                let (x, y) = (r * ph.cos(), r * ph.sin());
                let (sx, sy) = ((1.0 - s) - s * y, s * x);
                let len = sx.hypot(sy);
                if len < 1e-300 {
                    continue;
                }
                f += w * sx / len;
                m += w * (x * sy - y * sx) / len;
            }
        }
        let scale = 3.0 / (2.0 * PI) * (0.5 * PI / nt as f64) * (TAU / nf as f64);
        (f * scale, m * scale)
    }

    /// (phi_F, phi_M) at spin ratio kappa >= 0 (linear interpolation in s).
    #[inline(always)]
    pub fn at(&self, kappa: f64) -> (f64, f64) {
        let s = (kappa / (1.0 + kappa)).clamp(0.0, 1.0);
        let u = s * (SPIN_TABLE - 1) as f64;
        let j = (u as usize).min(SPIN_TABLE - 2);
        let w = u - j as f64;
        (
            self.force[j] + w * (self.force[j + 1] - self.force[j]),
            self.moment[j] + w * (self.moment[j + 1] - self.moment[j]),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn spin_slide_limits() {
        let t = SpinSlide::get();
        let (f0, m0) = t.at(0.0);
        assert_relative_eq!(f0, 1.0, max_relative = 1e-3);
        assert!(m0.abs() < 1e-9, "{m0}");
        let (fi, mi) = SpinSlide::integrate(1.0);
        assert!(fi.abs() < 1e-9, "{fi}");
        assert_relative_eq!(mi, 3.0 * PI / 16.0, max_relative = 1e-3);
        // Both decrease / increase monotonically with the spin ratio.
        let mut last = (2.0, -1.0);
        for i in 0..=100 {
            let (f, m) = t.at(i as f64 * 0.2);
            assert!(f <= last.0 + 1e-12 && m >= last.1 - 1e-12, "{i}: {f} {m}");
            last = (f, m);
        }
    }

    /// The sides of the three default designs: (name, pair) for both sides of each stage,
    /// the hands of `RollerLayout` (standard stages left-hand throughout; the inverted
    /// design's roller of the opposite hand to screw and nut).
    pub(crate) fn default_pairs() -> Vec<(String, FlankPair)> {
        let beta = PI / 4.0;
        let stages = [
            ("standard", 27e-3, 9e-3, 2.5e-3, 5.0, 5.0, -1.0, -1.0),
            ("inverted", 22.5e-3, 7.5e-3, 1.5e-3, 3.0, 3.0, -1.0, 1.0),
            ("two-stage 1", 99e-3, 33e-3, 4e-3, 5.0, 5.0, -1.0, -1.0),
            ("two-stage 2", 150e-3, 50e-3, 4e-3, 5.0, 5.0, -1.0, -1.0),
        ];
        let mut out = Vec::new();
        for (name, ds, dr, p, ns, nn, hm, hr) in stages {
            for screw in [true, false] {
                out.push((
                    format!("{name} {}", if screw { "screw side" } else { "nut side" }),
                    FlankPair {
                        screw_side: screw,
                        member_radius: if screw { 0.5 * ds } else { 0.5 * ds + dr },
                        roller_radius: 0.5 * dr,
                        member_lead: hm * if screw { ns } else { nn } * p,
                        roller_lead: hr * p,
                        flank_angle: beta,
                    },
                ));
            }
        }
        out
    }

    /// The two flank surfaces as parametric surfaces, built by turning their axial profiles
    /// about their own axes and sweeping them along their helices (independent of the
    /// graph form the model searches on): member (r, phi), roller (r', chi).
    struct Surfaces {
        pair: FlankPair,
        sg: f64,
        shift: f64,
    }

    impl Surfaces {
        fn member(&self, r: f64, phi: f64) -> [f64; 3] {
            let p = &self.pair;
            let s = if p.screw_side { 1.0 } else { -1.0 };
            // Axial profile of the member ridge: half thickness falls outward on the screw,
            // inward on the nut, at the flank angle.
            let profile = -s * (r - p.member_radius) * p.flank_angle.tan();
            let z = p.member_lead * phi / TAU + self.sg * s * profile;
            [r * phi.cos(), r * phi.sin(), z]
        }
        fn roller(&self, rr: f64, chi: f64) -> [f64; 3] {
            let p = &self.pair;
            let s = if p.screw_side { 1.0 } else { -1.0 };
            let rho = p.roller_radius / p.flank_angle.sin();
            let r_orb = p.member_radius + s * p.roller_radius;
            // chi from the line of centres, towards the member axis on the screw side.
            let (x, y) = (r_orb - s * rr * chi.cos(), -s * rr * chi.sin());
            let z = p.roller_lead * chi / TAU - self.sg * s * (rho * rho - rr * rr).sqrt();
            [x, y, z + self.shift]
        }
        /// Closest points by Levenberg-Marquardt on |M(a) - R(b)|^2 over (r, phi, r', chi),
        /// from the pitch points on the line of centres.
        fn closest(&self) -> ([f64; 3], [f64; 3]) {
            let p = &self.pair;
            let mut q = nalgebra::Vector4::new(p.member_radius, 0.0, p.roller_radius, 0.0);
            let res = |q: &nalgebra::Vector4<f64>| {
                let a = self.member(q[0], q[1]);
                let b = self.roller(q[2], q[3]);
                nalgebra::Vector3::new(a[0] - b[0], a[1] - b[1], a[2] - b[2])
            };
            let mut lambda = 1e-3;
            for _ in 0..500 {
                let r0 = res(&q);
                let mut j = nalgebra::Matrix3x4::zeros();
                for k in 0..4 {
                    let h = 1e-7 * if k % 2 == 0 { p.roller_radius } else { 1e-2 };
                    let mut qp = q;
                    let mut qm = q;
                    qp[k] += h;
                    qm[k] -= h;
                    j.set_column(k, &((res(&qp) - res(&qm)) / (2.0 * h)));
                }
                let jtj = j.transpose() * j;
                let g = j.transpose() * r0;
                let a = jtj + nalgebra::Matrix4::from_diagonal(&jtj.diagonal()) * lambda;
                let dq = a.lu().solve(&(-g)).unwrap();
                let qn = q + dq;
                if res(&qn).norm() < r0.norm() {
                    q = qn;
                    lambda = (lambda * 0.3).max(1e-12);
                } else {
                    lambda *= 10.0;
                }
                if dq.norm() < 1e-16 {
                    break;
                }
            }
            (self.member(q[0], q[1]), self.roller(q[2], q[3]))
        }
    }

    #[test]
    fn contact_point_and_normal_agree_with_a_distance_search_on_the_helicoids() {
        for (name, pair) in default_pairs() {
            for sg in [1.0, -1.0] {
                let c = pair.contact(sg);
                // Separate the flanks by 10 nm beyond touching at the model's point, then let
                // the independent search find the closest points.
                let pen0 = pair.penetration(sg, c.point[0], c.point[1]);
                let s = if pair.screw_side { 1.0 } else { -1.0 };
                let surf = Surfaces {
                    pair,
                    sg,
                    shift: sg * s * (pen0 + 1e-8),
                };
                let (a, b) = surf.closest();
                eprintln!(
                    "{name} flank {sg}: contact at x - r_m = {:.4} mm, y = {:.4} mm, search y = {:.4} mm",
                    (c.point[0] - pair.member_radius) * 1e3,
                    c.point[1] * 1e3,
                    0.5 * (a[1] + b[1]) * 1e3
                );
                let gap =
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
                let mid = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
                let dist = (mid[0] - c.point[0]).hypot(mid[1] - c.point[1]);
                assert!(
                    dist < 1e-7,
                    "{name} flank {sg}: model point {:?}, search {mid:?} ({dist:e} m apart)",
                    c.point
                );
                let nrm = [
                    (b[0] - a[0]) / gap,
                    (b[1] - a[1]) / gap,
                    (b[2] - a[2]) / gap,
                ];
                let cosang =
                    (nrm[0] * c.normal[0] + nrm[1] * c.normal[1] + nrm[2] * c.normal[2]).abs();
                assert!(
                    1.0 - cosang < 1e-8,
                    "{name} flank {sg}: normals {nrm:?} {:?}",
                    c.normal
                );
                assert_relative_eq!(gap, 1e-8 * (c.normal[2]), max_relative = 1e-3);
            }
        }
    }

    #[test]
    fn sliding_velocity_is_tangent_and_matches_rigid_motions_of_the_bodies() {
        // Speeds that keep the side's thread approach constant (kinematics.rs):
        // z' = z_m' + [L_m (alpha' - th_m') - P_r (alpha' - psi')] / 2 pi. The two flanks then
        // stay in contact, so the relative velocity at the contact point must lie in their
        // tangent plane: a check of the contact point, the normal and the thread phases
        // together. The sliding velocity itself is recomputed by moving both bodies rigidly
        // (rotation matrices about their axes, the roller axis orbiting) and differencing the
        // positions of the material points at the contact.
        let rot = |a: f64, p: [f64; 3]| {
            [
                a.cos() * p[0] - a.sin() * p[1],
                a.sin() * p[0] + a.cos() * p[1],
                p[2],
            ]
        };
        for (name, pair) in default_pairs() {
            let r_orb = pair.orbit_radius();
            for (orbit, spin, w_m, z_m) in [
                (1.3, -2.1, 0.7, 0.01),
                (-0.4, 5.0, 0.0, -0.02),
                (2.0, 0.5, 3.0, 0.0),
            ] {
                let z = z_m
                    + (pair.member_lead * (orbit - w_m) - pair.roller_lead * (orbit - spin)) / TAU;
                for sg in [1.0, -1.0] {
                    let c = pair.contact(sg);
                    let (zm, _) = pair.surfaces(sg, c.point[0], c.point[1]);
                    let p0 = [c.point[0], c.point[1], zm];
                    let a0 = [r_orb, 0.0, 0.0];
                    let material = |t: f64| {
                        let m = rot(w_m * t, p0);
                        let m = [m[0], m[1], m[2] + z_m * t];
                        let axis = rot(orbit * t, a0);
                        let rel = rot(spin * t, [p0[0] - a0[0], p0[1] - a0[1], 0.0]);
                        let r = [axis[0] + rel[0], axis[1] + rel[1], p0[2] + z * t];
                        (m, r)
                    };
                    let h = 1e-6;
                    let ((m1, r1), (m0, r0)) = (material(h), material(-h));
                    let v: [f64; 3] =
                        std::array::from_fn(|k| ((r1[k] - r0[k]) - (m1[k] - m0[k])) / (2.0 * h));
                    let scale = dot(v, v).sqrt().max(1e-3 * r_orb);
                    let vn = dot(v, c.normal);
                    assert!(
                        vn.abs() < 1e-6 * scale,
                        "{name} flank {sg}: normal slip {vn:e} of {scale:e}"
                    );
                    let rows = pair.rows(&c);
                    for (k, r) in rows.iter().enumerate() {
                        let model = r.orbit * orbit
                            + r.spin * spin
                            + r.axial * z
                            + r.member_rotation * w_m
                            + r.member_axial * z_m;
                        let direct = dot(v, c.tangents[k]);
                        assert!(
                            (model - direct).abs() < 1e-7 * scale,
                            "{name} flank {sg} t{}: model {model:e}, rigid motions {direct:e}",
                            k + 1
                        );
                    }
                }
            }
        }
    }
}
