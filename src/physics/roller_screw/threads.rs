//! From a stage's parameters to its elastic thread model: the force-deflection curve of the
//! stage (all rollers), the load share of every thread along it, contact pressure and root
//! stress (formulas in [`crate::roller_screw::elastic`]), and strength and buckling of the screws
//! (seed 003; Timoshenko and Gere for the stepped column).

use crate::roller_screw::design::{self, StageDesign};
use crate::roller_screw::elastic::{self, Body, ContactLaw, Hertz, Material, RollerSector, Tooth};
use crate::roller_screw::kinematics;
use std::f64::consts::PI;

/// Points of the precomputed force-deflection curve.
pub(crate) const CURVE_POINTS: usize = 33;

/// Odd-symmetric force-deflection curve F(u) of a stage: cubic Hermite through solved points
/// (values and tangent stiffnesses), extended linearly beyond the last point. Both flanks
/// obey the same law, so reversing the load mirrors the curve.
#[derive(Clone, Debug, PartialEq)]
pub struct SpringCurve {
    /// Deflections of the curve points \[m\].
    pub u: Vec<f64>,
    /// Forces at the points \[N\].
    pub f: Vec<f64>,
    /// Tangent stiffnesses dF/du at the points \[N/m\].
    pub s: Vec<f64>,
    /// Elastic energy stored at each point \[J\].
    pub e: Vec<f64>,
    /// Segment lookup: bucket b of BUCKETS equal parts of [0, u_last] starts in this segment
    /// (the force is evaluated millions of times per run; a binary search cost a fifth of it).
    buckets: Vec<u16>,
    /// BUCKETS / u_last: the bucket of a deflection by one product \[1/m\].
    bucket_scale: f64,
    /// The segments in power form, what an evaluation reads (one bounds check and one
    /// Horner scheme per segment instead of the Hermite basis); built once from the fields
    /// above, which are the curve's definition and are not changed after it is built.
    segments: Vec<CurveSegment>,
    /// The last point, from which the curve goes on linearly.
    end: Node,
}

/// One point of a [`SpringCurve`]: deflection, force, tangent stiffness, energy.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Node {
    u: f64,
    f: f64,
    s: f64,
    e: f64,
}

/// One segment [u0, u1) of a [`SpringCurve`], its Hermite cubic and the cubic's integral
/// multiplied out in powers of t = (x - u0) / h (h = u1 - u0; the same polynomials as the
/// Hermite basis, rounded differently):
///   F(t) = f0 + t (f1 + t (f2 + t f3)),    F'(x) = d0 + t (d1 + t d2),
///   E(t) = e0 + t (e1 + t (e2 + t (e3 + t e4))),
/// with, from the end points (f_p, s_p), (f_q, s_q),
///   f0 = f_p, f1 = h s_p, f2 = 3 (f_q - f_p) - h (2 s_p + s_q), f3 = 2 (f_p - f_q) + h (s_p + s_q),
///   d = (f1, 2 f2, 3 f3) / h, e_k = h f_(k-1) / k for k = 1..4 (the integral over x = u0 + h t).
#[derive(Clone, Copy, Debug, PartialEq)]
struct CurveSegment {
    u0: f64,
    u1: f64,
    h: f64,
    f: [f64; 4],
    d: [f64; 3],
    e: [f64; 5],
}

impl CurveSegment {
    fn new(p: Node, q: Node) -> CurveSegment {
        let h = q.u - p.u;
        let f0 = p.f;
        let f1 = h * p.s;
        let f2 = 3.0 * (q.f - p.f) - h * (2.0 * p.s + q.s);
        let f3 = 2.0 * (p.f - q.f) + h * (p.s + q.s);
        CurveSegment {
            u0: p.u,
            u1: q.u,
            h,
            f: [f0, f1, f2, f3],
            d: [f1 / h, 2.0 * f2 / h, 3.0 * f3 / h],
            e: [p.e, h * f0, 0.5 * h * f1, h * f2 / 3.0, 0.25 * h * f3],
        }
    }

    /// t of deflection a in the segment.
    #[inline(always)]
    fn t(&self, a: f64) -> f64 {
        (a - self.u0) / self.h
    }

    #[inline(always)]
    fn force(&self, t: f64) -> f64 {
        let f = &self.f;
        f[0] + t * (f[1] + t * (f[2] + t * f[3]))
    }

    #[inline(always)]
    fn stiffness(&self, t: f64) -> f64 {
        let d = &self.d;
        d[0] + t * (d[1] + t * d[2])
    }

    #[inline(always)]
    fn energy(&self, t: f64) -> f64 {
        let e = &self.e;
        e[0] + t * (e[1] + t * (e[2] + t * (e[3] + t * e[4])))
    }
}

const BUCKETS: usize = 256;

impl SpringCurve {
    /// A linear spring (used before the thread model is built).
    pub fn linear(k: f64) -> SpringCurve {
        SpringCurve::indexed(vec![0.0, 1.0], vec![0.0, k], vec![k, k], vec![0.0, 0.5 * k])
    }

    fn indexed(u: Vec<f64>, f: Vec<f64>, s: Vec<f64>, e: Vec<f64>) -> SpringCurve {
        let nodes: Vec<Node> = (0..u.len())
            .map(|k| Node {
                u: u[k],
                f: f[k],
                s: s[k],
                e: e[k],
            })
            .collect();
        let segments = nodes
            .windows(2)
            .map(|w| CurveSegment::new(w[0], w[1]))
            .collect();
        let mut c = SpringCurve {
            u,
            f,
            s,
            e,
            buckets: Vec::new(),
            bucket_scale: 0.0,
            segments,
            end: nodes[nodes.len() - 1],
        };
        let last = *c.u.last().unwrap();
        c.buckets = (0..BUCKETS)
            .map(|b| c.search(last * b as f64 / BUCKETS as f64) as u16)
            .collect();
        c.bucket_scale = BUCKETS as f64 / last;
        c
    }

    pub(crate) fn with_energy(u: Vec<f64>, f: Vec<f64>, s: Vec<f64>) -> SpringCurve {
        let mut e = vec![0.0; u.len()];
        for k in 1..u.len() {
            let h = u[k] - u[k - 1];
            // Integral of the Hermite cubic over a whole segment.
            e[k] = e[k - 1] + h * (0.5 * (f[k - 1] + f[k]) + h * (s[k - 1] - s[k]) / 12.0);
        }
        SpringCurve::indexed(u, f, s, e)
    }

    /// Segment k with u\[k\] <= x < u[k+1] (0 <= x < u_last) from the bucket index.
    #[inline(always)]
    fn segment(&self, x: f64) -> usize {
        let segments = &self.segments[..];
        // 0 <= x < u_last: the product lies in [0, BUCKETS] (a u32 conversion, cheaper than
        // the saturating one to usize).
        let b = (x * self.bucket_scale) as u32 as usize;
        let mut k = self.buckets[b.min(BUCKETS - 1)] as usize;
        // The product may round across a bucket's edge: step back, then on.
        while k > 0 && segments[k].u0 > x {
            k -= 1;
        }
        while k + 1 < segments.len() && segments[k].u1 <= x {
            k += 1;
        }
        k
    }

    fn search(&self, x: f64) -> usize {
        match self
            .u
            .binary_search_by(|p| p.partial_cmp(&x).unwrap_or(std::cmp::Ordering::Less))
        {
            Ok(k) => k.min(self.u.len() - 2),
            Err(k) => k.saturating_sub(1).min(self.u.len() - 2),
        }
    }

    /// The segment of 0 <= x < u_last (see [`SpringCurve::segment`]).
    #[inline(always)]
    fn segment_of(&self, x: f64) -> &CurveSegment {
        &self.segments[self.segment(x)]
    }

    /// Force and tangent stiffness at deflection `x`.
    #[inline]
    pub fn force(&self, x: f64) -> (f64, f64) {
        let a = x.abs();
        let end = self.end;
        let (f, s) = if a >= end.u {
            (end.f + end.s * (a - end.u), end.s)
        } else {
            let g = self.segment_of(a);
            let t = g.t(a);
            (g.force(t), g.stiffness(t))
        };
        (f.copysign(x), s)
    }

    /// Elastic energy at deflection `x` (exact integral of [`SpringCurve::force`]).
    #[inline]
    pub fn energy(&self, x: f64) -> f64 {
        let a = x.abs();
        let end = self.end;
        if a >= end.u {
            let d = a - end.u;
            return end.e + end.f * d + 0.5 * end.s * d * d;
        }
        let g = self.segment_of(a);
        g.energy(g.t(a))
    }

    /// [`SpringCurve::force`]'s force and [`SpringCurve::energy`] at deflection `x` from one
    /// segment lookup (the same expressions: bit for bit the two calls).
    #[inline]
    pub fn force_energy(&self, x: f64) -> (f64, f64) {
        let a = x.abs();
        let end = self.end;
        if a >= end.u {
            let d = a - end.u;
            let f = end.f + end.s * d;
            return (f.copysign(x), end.e + end.f * d + 0.5 * end.s * d * d);
        }
        let g = self.segment_of(a);
        let t = g.t(a);
        (g.force(t).copysign(x), g.energy(t))
    }

    /// Deflection at force `f` (inverse of [`SpringCurve::force`]).
    pub fn deflection(&self, f: f64) -> f64 {
        let a = f.abs();
        let last = self.f.len() - 1;
        if a >= self.f[last] {
            return (self.u[last] + (a - self.f[last]) / self.s[last]).copysign(f);
        }
        let (mut lo, mut hi) = (0.0, self.u[last]);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if self.force(mid).0 < a {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-16 * hi.max(1e-30) {
                break;
            }
        }
        (0.5 * (lo + hi)).copysign(f)
    }

    /// [`SpringCurve::deflection`] by Newton's method on the curve's own tangent inside the
    /// knot interval that holds the force (bisection where a step would leave it), a few
    /// evaluations instead of the bisection's sixty: for outputs at every communication
    /// step (the secant stiffness). The same root to rounding (tested); the start states
    /// keep the bisection, whose figures the reference trajectories hold bit for bit.
    pub fn deflection_newton(&self, f: f64) -> f64 {
        let a = f.abs();
        let last = self.f.len() - 1;
        if a >= self.f[last] || last == 0 {
            return self.deflection(f);
        }
        let k = self
            .f
            .partition_point(|&fk| fk <= a)
            .saturating_sub(1)
            .min(last - 1);
        let (mut lo, mut hi) = (self.u[k], self.u[k + 1]);
        if !(self.force(lo).0 <= a && self.force(hi).0 >= a) {
            return self.deflection(f);
        }
        let span = self.f[k + 1] - self.f[k];
        let mut x = if span > 0.0 {
            lo + (hi - lo) * (a - self.f[k]) / span
        } else {
            lo
        };
        for _ in 0..100 {
            let (fx, stiffness) = self.force(x);
            if fx < a {
                lo = x;
            } else {
                hi = x;
            }
            let newton = x - (fx - a) / stiffness;
            let next = if newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            let done = (next - x).abs() <= 1e-15 * x.abs().max(1e-30) || hi - lo <= 1e-16 * hi;
            x = next;
            if done {
                break;
            }
        }
        x.copysign(f)
    }

    /// Force at the last curve point, the end of the solved range \[N\].
    pub fn max_force(&self) -> f64 {
        *self.f.last().unwrap()
    }
}

/// (share, station) of the two halves of a side's threads (see [`StageElastic::halves`]).
pub(crate) type Halves = [(f64, f64); 2];

/// The elastic model of one stage, built once from its parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct StageElastic {
    /// Force-deflection curve of the whole stage (all rollers) \[N(m)\].
    pub curve: SpringCurve,
    /// Stage loads of the curve points and the thread shares at each \[N\], \[-\].
    pub loads: Vec<f64>,
    /// Load share of each nut-side thread at each curve point \[-\].
    pub nut_shares: Vec<Vec<f64>>,
    /// Screw side \[-\].
    pub screw_shares: Vec<Vec<f64>>,
    /// Hertz contact of the screw-roller flanks.
    pub hertz_screw: Hertz,
    /// Hertz contact of the nut-roller flanks.
    pub hertz_nut: Hertz,
    /// Tooth proportions of the threads, loaded at the pitch line.
    pub tooth: Tooth,
    /// Number of rollers \[-\].
    pub rollers: usize,
    /// cos(beta) cos(lambda) of the screw and nut sides: axial to normal load.
    pub screw_axial_to_normal: f64,
    /// Nut side \[-\].
    pub nut_axial_to_normal: f64,
    /// Pitch diameter of the screw \[m\].
    pub screw_pitch_diameter: f64,
    /// Pitch diameter of the rollers \[m\].
    pub roller_pitch_diameter: f64,
    /// Pitch diameter of the nut \[m\].
    pub nut_pitch_diameter: f64,
    /// Screw core sections for the strength check \[m^2\], \[m\], \[m\].
    pub core_area_pitch: f64,
    /// Screw root diameter \[m\].
    pub root_diameter: f64,
    /// Screw bore (0: solid) \[m\].
    pub bore: f64,
    /// Force-deflection curves of one roller's screw side and nut side \[N(m)\]: the stage
    /// curve per roller, its deflection split between the sides in the ratio of their
    /// contact approaches (tooth + Hertz) at the mean thread load. In series they give the
    /// stage curve back exactly: n F_side(phi_s u) = F(u) with phi_s + phi_n = 1.
    pub screw_side: SpringCurve,
    /// Nut side \[N(m)\].
    pub nut_side: SpringCurve,
    /// Thread pitch P \[m\].
    pub pitch: f64,
}

/// What the stage's threads do at one load.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ThreadState {
    /// Tangent stiffness dF/du of the stage at the deflection \[N/m\].
    pub stiffness: f64,
    /// Largest Hertz peak pressure of the screw and nut flanks \[Pa\].
    pub max_contact_pressure: f64,
    /// Largest tooth root bending stress of screw, roller and nut \[Pa\].
    pub root_stress: f64,
}

/// The elastic constants of a design material.
pub fn material(m: &design::Material) -> Material {
    Material {
        youngs_modulus: m.youngs_modulus,
        poisson_ratio: m.poisson_ratio,
    }
}

/// Why a stage's thread model cannot be built: the quantity at fault with its values, in the
/// design's terms (the FMU bindings name the parameters).
#[derive(Clone, Debug, PartialEq)]
pub enum ThreadError {
    /// The tooth root, `root` \[m\] thick at the dedendum ratio `dedendum_ratio` (dedendum
    /// over pitch), is not thinner than the pitch `pitch` \[m\].
    ToothRootTooThick {
        /// Dedendum over pitch.
        dedendum_ratio: f64,
        /// Thickness of the tooth at its root \[m\].
        root: f64,
        /// Thread pitch \[m\].
        pitch: f64,
    },
    /// The screw's bore `bore` \[m\] is not smaller than its root diameter `root_diameter` \[m\].
    BoreTooLarge {
        /// Bore diameter \[m\].
        bore: f64,
        /// Screw root diameter \[m\].
        root_diameter: f64,
    },
    /// The nut's outer diameter `outer_diameter` \[m\] is not larger than its root diameter
    /// `root_diameter` \[m\].
    NutTooThin {
        /// Nut outer diameter \[m\].
        outer_diameter: f64,
        /// Nut root diameter \[m\].
        root_diameter: f64,
    },
    /// The load the force-deflection curve reaches, `max_load` \[N\], is not positive.
    MaxLoadNotPositive {
        /// The design's maximum load \[N\].
        max_load: f64,
    },
    /// The load distribution could not be solved at one of the curve's loads (what the
    /// solver says, without parameter names).
    LoadDistribution(String),
}

impl StageElastic {
    /// Builds the thread model and its force-deflection curve (Newton solves of the load
    /// distribution at `CURVE_POINTS` loads up to the design's maximum load).
    pub fn build(s: &StageDesign, mat: &design::Material) -> Result<StageElastic, ThreadError> {
        let g = Geometry::of(s, mat)?;
        let pts = CurvePoints::solve(&g, s.max_load)?;
        let (screw_side, nut_side) = pts.side_curves(&g, s.max_load);
        let area = |d_out: f64, d_in: f64| PI / 4.0 * (d_out * d_out - d_in * d_in);
        Ok(StageElastic {
            screw_side,
            nut_side,
            pitch: g.p,
            curve: SpringCurve::with_energy(pts.u, pts.f, pts.k),
            loads: pts.loads,
            nut_shares: pts.nut_shares,
            screw_shares: pts.screw_shares,
            hertz_screw: g.hertz_screw,
            hertz_nut: g.hertz_nut,
            tooth: g.tooth,
            rollers: g.n_rollers,
            screw_axial_to_normal: g.cs,
            nut_axial_to_normal: g.cn,
            screw_pitch_diameter: g.ds,
            roller_pitch_diameter: g.dr,
            nut_pitch_diameter: g.dn,
            core_area_pitch: area(g.ds, s.screw_bore),
            root_diameter: g.ds - 2.0 * g.hf,
            bore: s.screw_bore,
        })
    }
}

/// The geometry and compliances of one stage's threads: one roller's sector of the load
/// distribution and what the outputs need besides.
struct Geometry {
    sector: RollerSector,
    tooth: Tooth,
    hertz_screw: Hertz,
    hertz_nut: Hertz,
    /// Axial to normal force, cos(beta) cos(lambda), screw and nut side.
    cs: f64,
    cn: f64,
    p: f64,
    n_rollers: usize,
    threads: usize,
    ds: f64,
    dr: f64,
    dn: f64,
    hf: f64,
}

impl Geometry {
    /// Checks the tooth and body dimensions and builds the sector: teeth, radial dilation,
    /// Hertz contacts, bar segments, thread modifications.
    fn of(s: &StageDesign, mat: &design::Material) -> Result<Geometry, ThreadError> {
        let m = material(mat);
        let beta = s.flank_angle;
        let (p, n_rollers) = (s.pitch, s.roller_count.max(1) as usize);
        let (ds, dr) = (s.screw_pitch_diameter, s.roller_pitch_diameter);
        let dn = kinematics::nut_pitch_diameter(ds, dr);
        let hf = s.dedendum_ratio * p;
        let tooth = Tooth::at_pitch_line(p, beta, hf);
        check_dimensions(s, &tooth, dn, hf)?;
        let threads = s.engaged_threads.max(1) as usize;
        let teeth: f64 = tooth.compliances(&m).iter().sum();
        let screw_body = if s.screw_bore > 0.0 {
            Body::Hollow { bore: s.screw_bore }
        } else {
            Body::Solid
        };
        let radial = |body, d| elastic::radial_compliance(body, d, p, beta, &m);
        // Axial tooth compliance per contact: lambda W with W = c Q / (pi D) (module doc).
        let per_contact = |lambda: f64, contacts: f64, d: f64| lambda * contacts / (PI * d);
        let screw_tooth = per_contact(teeth + radial(screw_body, ds), n_rollers as f64, ds);
        let roller_tooth = per_contact(teeth + radial(Body::Solid, dr), 1.0, dr);
        let nut_tooth = per_contact(
            teeth
                + radial(
                    Body::Nut {
                        outer_diameter: s.nut_outer_diameter,
                    },
                    dn,
                ),
            n_rollers as f64,
            dn,
        );
        let e_prime = m.youngs_modulus / (1.0 - m.poisson_ratio * m.poisson_ratio);
        let (sum_s, f_s) = elastic::screw_roller_curvature(ds / 2.0, dr / 2.0, beta);
        let (sum_n, f_n) = elastic::nut_roller_curvature(dn / 2.0, dr / 2.0, beta);
        let hertz_screw = Hertz::new(sum_s, f_s, e_prime);
        let hertz_nut = Hertz::new(sum_n, f_n, e_prime);
        let cs = beta.cos() * kinematics::helix_angle(s.screw_starts, p, ds).cos();
        let cn = beta.cos() * kinematics::helix_angle(s.nut_starts, p, dn).cos();
        // Axial Hertz approach: normal approach of Q / c, projected: C (Q / c)^(2/3) / c.
        let hertz_axial = |h: &Hertz, c: f64| h.approach(1.0) * c.powf(-5.0 / 3.0);
        let (screw_gap, nut_gap) = thread_gaps(s, threads);
        let area = |d_out: f64, d_in: f64| PI / 4.0 * (d_out * d_out - d_in * d_in);
        let e = m.youngs_modulus;
        let sector = RollerSector {
            threads,
            screw_segment: e * area(ds - 2.0 * hf, s.screw_bore) / n_rollers as f64 / p,
            roller_segment: e * area(dr - 2.0 * hf, 0.0) / p,
            nut_segment: e * area(s.nut_outer_diameter, dn + 2.0 * hf) / n_rollers as f64 / p,
            same_side: s.same_side_loading,
            screw_contact: ContactLaw {
                tooth: screw_tooth + roller_tooth,
                hertz: hertz_axial(&hertz_screw, cs),
            },
            nut_contact: ContactLaw {
                tooth: nut_tooth + roller_tooth,
                hertz: hertz_axial(&hertz_nut, cn),
            },
            screw_gap,
            nut_gap,
        };
        Ok(Geometry {
            sector,
            tooth,
            hertz_screw,
            hertz_nut,
            cs,
            cn,
            p,
            n_rollers,
            threads,
            ds,
            dr,
            dn,
            hf,
        })
    }
}

/// The tooth and the bodies around it fit: the tooth root thinner than the pitch, the screw's
/// bore inside its root diameter, the nut's outer diameter outside its root diameter (nut
/// pitch diameter dn, dedendum hf).
fn check_dimensions(s: &StageDesign, tooth: &Tooth, dn: f64, hf: f64) -> Result<(), ThreadError> {
    let (p, ds) = (s.pitch, s.screw_pitch_diameter);
    if tooth.a >= p {
        return Err(ThreadError::ToothRootTooThick {
            dedendum_ratio: s.dedendum_ratio,
            root: tooth.a,
            pitch: p,
        });
    }
    if s.screw_bore >= ds - 2.0 * hf {
        return Err(ThreadError::BoreTooLarge {
            bore: s.screw_bore,
            root_diameter: ds - 2.0 * hf,
        });
    }
    if s.nut_outer_diameter <= dn + 2.0 * hf {
        return Err(ThreadError::NutTooThin {
            outer_diameter: s.nut_outer_diameter,
            root_diameter: dn + 2.0 * hf,
        });
    }
    Ok(())
}

/// The initial gaps of each engaged thread's contact, screw side and nut side \[m\]: the nut's
/// relief over the first thread_relief_threads threads and its pitch error, plus each side's
/// thread modification, less the side's smallest gap.
fn thread_gaps(s: &StageDesign, threads: usize) -> (Vec<f64>, Vec<f64>) {
    let mut nut_gap = vec![0.0; threads];
    for (i, g) in nut_gap.iter_mut().enumerate() {
        let r = s.thread_relief_threads.max(0) as usize;
        if i < r {
            *g += s.thread_relief * (1.0 - i as f64 / r as f64);
        }
        *g += i as f64 * s.pitch_error;
    }
    for (i, g) in nut_gap.iter_mut().enumerate() {
        *g += s.nut_thread_modification[i];
    }
    let mut screw_gap: Vec<f64> = (0..threads)
        .map(|i| s.screw_thread_modification[i])
        .collect();
    // Only differences between threads matter: the tightest contact of each side has none.
    for gaps in [&mut nut_gap, &mut screw_gap] {
        let gmin = gaps.iter().cloned().fold(f64::INFINITY, f64::min);
        gaps.iter_mut().for_each(|g| *g -= gmin);
    }
    (screw_gap, nut_gap)
}

/// Solved points of the stage's force-deflection curve, and the thread shares at each.
struct CurvePoints {
    u: Vec<f64>,
    f: Vec<f64>,
    k: Vec<f64>,
    loads: Vec<f64>,
    nut_shares: Vec<Vec<f64>>,
    screw_shares: Vec<Vec<f64>>,
}

impl CurvePoints {
    /// Newton solves of the load distribution at loads up to `f_max`, denser near zero.
    fn solve(g: &Geometry, f_max: f64) -> Result<CurvePoints, ThreadError> {
        let (sector, n_rollers) = (&g.sector, g.n_rollers);
        if f_max.is_nan() || f_max <= 0.0 {
            return Err(ThreadError::MaxLoadNotPositive { max_load: f_max });
        }
        let mut u = vec![0.0];
        let mut f = vec![0.0];
        let mut k = vec![0.0];
        let mut loads = vec![0.0];
        let mut nut_shares = Vec::new();
        let mut screw_shares = Vec::new();
        let mut guess = None;
        for j in 1..CURVE_POINTS {
            // Denser near zero, where Hertz makes the curve bend most.
            let load = f_max * (j as f64 / (CURVE_POINTS - 1) as f64).powi(2);
            let per_roller = load / n_rollers as f64;
            let (d, sol) = sector
                .solve(per_roller, guess.as_ref())
                .map_err(ThreadError::LoadDistribution)?;
            guess = Some(sol);
            u.push(d.displacement);
            f.push(load);
            k.push(d.stiffness * n_rollers as f64);
            loads.push(load);
            nut_shares.push(
                d.nut_side
                    .iter()
                    .map(|q| q / per_roller)
                    .collect::<Vec<_>>(),
            );
            screw_shares.push(
                d.screw_side
                    .iter()
                    .map(|q| q / per_roller)
                    .collect::<Vec<_>>(),
            );
        }
        // At zero load the shares are the limit of the smallest solved load.
        nut_shares.insert(0, nut_shares[0].clone());
        screw_shares.insert(0, screw_shares[0].clone());
        Ok(CurvePoints {
            u,
            f,
            k,
            loads,
            nut_shares,
            screw_shares,
        })
    }

    /// The per-roller side curves (screw side, nut side): the stage's deflection split by
    /// the sides' contact approaches, forces per roller.
    fn side_curves(&self, g: &Geometry, f_max: f64) -> (SpringCurve, SpringCurve) {
        let (sector, n_rollers, threads) = (&g.sector, g.n_rollers, g.threads);
        let (u, f, k) = (&self.u, &self.f, &self.k);
        // Per-side split of the deflection: phi_s(Q) = a_s / (a_s + a_n), a the contact
        // approaches of one thread at the mean thread load Q (elastic.rs ContactLaw).
        let phi = |load: f64| {
            let q = (load / n_rollers as f64 / threads as f64).max(1e-9 * f_max);
            let (a_s, a_n) = (
                sector.screw_contact.approach(q),
                sector.nut_contact.approach(q),
            );
            a_s / (a_s + a_n)
        };
        let (mut us, mut un, mut fs, mut ks, mut kn) = (vec![], vec![], vec![], vec![], vec![]);
        for j in 0..u.len() {
            let load = f[j];
            let ph = phi(load);
            let eps = 1e-4 * load.max(1e-6 * f_max);
            let dphi = (phi(load + eps) - phi((load - eps).max(0.0)))
                / (load + eps - (load - eps).max(0.0));
            us.push(ph * u[j]);
            un.push((1.0 - ph) * u[j]);
            fs.push(load / n_rollers as f64);
            // dF_side/du_side = 1 / (n (phi / k + u dphi/dF)), k the stage's tangent stiffness.
            let (dus, dun) = if k[j] > 0.0 {
                (ph / k[j] + u[j] * dphi, (1.0 - ph) / k[j] - u[j] * dphi)
            } else {
                (f64::INFINITY, f64::INFINITY)
            };
            ks.push(1.0 / (n_rollers as f64 * dus));
            kn.push(1.0 / (n_rollers as f64 * dun));
        }
        (
            SpringCurve::with_energy(us, fs.clone(), ks),
            SpringCurve::with_energy(un, fs, kn),
        )
    }
}

impl StageElastic {
    /// Interpolation weight of load `f` between curve points.
    fn bracket(&self, f: f64) -> (usize, f64) {
        let a = f.abs().min(*self.loads.last().unwrap());
        let j = match self.loads.binary_search_by(|p| p.partial_cmp(&a).unwrap()) {
            Ok(j) => j.min(self.loads.len() - 2),
            Err(j) => j.saturating_sub(1).min(self.loads.len() - 2),
        };
        (j, (a - self.loads[j]) / (self.loads[j + 1] - self.loads[j]))
    }

    /// The threads of each side split into the half towards the nut's supported end (+) and
    /// the other (-), at stage load `f`: [(share, station) of the - half, of the + half] for the
    /// screw side and the nut side; stations from the engagement's centre \[m\]. The middle
    /// thread of an odd count is shared by both halves.
    pub fn halves(&self, f: f64) -> (Halves, Halves) {
        let (j, w) = self.bracket(f);
        let split = |rows: &[Vec<f64>]| -> Halves {
            let n = rows[j].len();
            let mid = (n as f64 - 1.0) / 2.0;
            let p = self.pitch;
            let (mut wl, mut ml, mut wr, mut mr) = (0.0, 0.0, 0.0, 0.0);
            for (i, (a, b)) in rows[j].iter().zip(&rows[j + 1]).enumerate() {
                let q = a + w * (b - a);
                let xi = (mid - i as f64) * p;
                let right = if xi > 0.0 {
                    1.0
                } else if xi < 0.0 {
                    0.0
                } else {
                    0.5
                };
                wr += right * q;
                mr += right * q * xi;
                wl += (1.0 - right) * q;
                ml += (1.0 - right) * q * xi;
            }
            let total = (wl + wr).max(1e-300);
            let at = |m: f64, w: f64| if w > 0.0 { m / w } else { 0.0 };
            [(wl / total, at(ml, wl)), (wr / total, at(mr, wr))]
        };
        (split(&self.screw_shares), split(&self.nut_shares))
    }

    /// Thread shares at stage load `f`, written into the first elements of the outputs.
    pub fn shares(&self, f: f64, nut: &mut [f64], screw: &mut [f64]) {
        let (j, w) = self.bracket(f);
        for (i, x) in nut.iter_mut().enumerate() {
            *x = match (self.nut_shares[j].get(i), self.nut_shares[j + 1].get(i)) {
                (Some(a), Some(b)) => a + w * (b - a),
                _ => 0.0,
            };
        }
        for (i, x) in screw.iter_mut().enumerate() {
            *x = match (self.screw_shares[j].get(i), self.screw_shares[j + 1].get(i)) {
                (Some(a), Some(b)) => a + w * (b - a),
                _ => 0.0,
            };
        }
    }

    /// Stiffness, peak contact pressure and root stress at stage load `f`.
    pub fn state(&self, f: f64, deflection: f64) -> ThreadState {
        let (j, w) = self.bracket(f);
        let max_share = |v: &[Vec<f64>]| {
            let m0 = v[j].iter().cloned().fold(0.0, f64::max);
            let m1 = v[j + 1].iter().cloned().fold(0.0, f64::max);
            m0 + w * (m1 - m0)
        };
        let per_roller = f.abs() / self.rollers as f64;
        let q_screw = max_share(&self.screw_shares) * per_roller;
        let q_nut = max_share(&self.nut_shares) * per_roller;
        let pressure = self
            .hertz_screw
            .peak_pressure(q_screw / self.screw_axial_to_normal)
            .max(
                self.hertz_nut
                    .peak_pressure(q_nut / self.nut_axial_to_normal),
            );
        // Root bending of a tooth strip, sigma = 6 W c / a^2, W = contacts Q / (pi D).
        let n = self.rollers as f64;
        let w_line = (n * q_screw / (PI * self.screw_pitch_diameter))
            .max(q_screw.max(q_nut) / (PI * self.roller_pitch_diameter))
            .max(n * q_nut / (PI * self.nut_pitch_diameter));
        ThreadState {
            stiffness: self.curve.force(deflection).1,
            max_contact_pressure: pressure,
            root_stress: 6.0 * w_line * self.tooth.c / (self.tooth.a * self.tooth.a),
        }
    }

    /// Core stress (seed 003, pitch diameter) and von Mises stress at the root with torque.
    pub fn core_stresses(&self, force: f64, torque: f64) -> (f64, f64) {
        let sigma_seed = force.abs() / self.core_area_pitch;
        let (d, di) = (self.root_diameter, self.bore);
        let area = PI / 4.0 * (d * d - di * di);
        let polar = PI / 32.0 * (d.powi(4) - di.powi(4));
        let sigma = force.abs() / area;
        let tau = torque.abs() * (d / 2.0) / polar;
        (sigma_seed, (sigma * sigma + 3.0 * tau * tau).sqrt())
    }
}

/// Column buckling result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Column {
    /// Slenderness ratio lambda = mu_1 mu_2 L / i \[-\].
    pub slenderness: f64,
    /// Length factor mu_2 of a stepped column (1: uniform) \[-\].
    pub length_factor_ratio: f64,
    /// Critical load \[N\].
    pub critical_load: f64,
}

/// One column segment: second moment of area, area, length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Second moment of area \[m^4\].
    pub inertia: f64,
    /// Cross-section area \[m^2\].
    pub area: f64,
    /// Length \[m\].
    pub length: f64,
}

impl Segment {
    /// Tube (or rod, bore 0) of root diameter d.
    pub fn tube(d: f64, bore: f64, length: f64) -> Segment {
        Segment {
            inertia: PI / 64.0 * (d.powi(4) - bore.powi(4)),
            area: PI / 4.0 * (d * d - bore * bore),
            length,
        }
    }
}

/// Euler load of a fixed-free stepped column (Timoshenko and Gere, Theory of Elastic
/// Stability 2.9): segment 1 at the fixed end, segment 2 at the free end, load at the free
/// end. With v = tip deflection - y: v'' + k_i^2 v = 0, v(0) = delta, v'(0) = 0, v(L) = 0, so
/// cos(k1 l1) cos(k2 l2) - (k1 / k2) sin(k1 l1) sin(k2 l2) = 0, the smallest root.
/// (fmu-pack/doc/physics.md writes it for the thick part at the fixed end as
/// tan(k1 l1) tan(k2 l2) = k1/k2, the same equation with the segments' roles exchanged.)
pub(crate) fn stepped_fixed_free_euler(e: f64, fixed: Segment, free: Segment) -> f64 {
    let g = |p: f64| {
        let (k1, k2) = (
            (p / (e * fixed.inertia)).sqrt(),
            (p / (e * free.inertia)).sqrt(),
        );
        (k1 * fixed.length).cos() * (k2 * free.length).cos()
            - k1 / k2 * (k1 * fixed.length).sin() * (k2 * free.length).sin()
    };
    // Bracket the first sign change from the weaker uniform bound upwards.
    let weakest = fixed.inertia.min(free.inertia);
    let l = fixed.length + free.length;
    let mut lo = 0.25 * PI * PI * e * weakest / (l * l) * 0.5;
    let mut hi = lo;
    while g(hi) > 0.0 {
        lo = hi;
        hi *= 1.05;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Critical load over the three ranges of seed 003: sigma_l (short), a - b lambda
/// (intermediate), pi^2 E / lambda^2 (long), with lambda = mu_1 mu_2 L / i of the thinnest
/// segment; mu_2 relates a stepped column's Euler load to the uniform one,
/// F_c = pi^2 E I_1 / (mu_1 mu_2 L)^2 (seed 003).
pub fn column(
    mat: &design::Material,
    end_factor: f64,
    segments: &[Segment],
    fixed_free_stepped: bool,
) -> Column {
    let e = mat.youngs_modulus;
    let thin =
        segments.iter().cloned().fold(
            segments[0],
            |a, b| if b.inertia < a.inertia { b } else { a },
        );
    let total: f64 = segments.iter().map(|s| s.length).sum();
    let mu2 = if segments.len() == 2 && fixed_free_stepped {
        let p = stepped_fixed_free_euler(e, segments[0], segments[1]);
        // Fixed-free uniform: pi^2 E I / (2 L)^2; mu_2 from F_c = pi^2 E I_1 / (mu_1 mu_2 L)^2.
        PI / (end_factor * total) * (e * thin.inertia / p).sqrt()
    } else {
        1.0
    };
    let radius = (thin.inertia / thin.area).sqrt();
    let lambda = end_factor * mu2 * total / radius;
    let lambda_l = ((mat.buckling_a - mat.yield_strength) / mat.buckling_b).max(0.0);
    let sigma = if lambda > mat.proportional_slenderness {
        PI * PI * e / (lambda * lambda)
    } else if lambda >= lambda_l {
        mat.buckling_a - mat.buckling_b * lambda
    } else {
        mat.yield_strength
    };
    Column {
        slenderness: lambda,
        length_factor_ratio: mu2,
        critical_load: sigma * thin.area,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bucket_lookup_finds_the_binary_search_segment() {
        // Points dense near zero, as the thread curves are.
        let u: Vec<f64> = (0..33)
            .map(|j| (j as f64 / 32.0).powf(4.0 / 3.0) * 3e-5)
            .collect();
        let f: Vec<f64> = u.iter().map(|x| 1e10 * x.powf(1.5)).collect();
        let s: Vec<f64> = u.iter().map(|x| 1.5e10 * x.sqrt()).collect();
        let c = SpringCurve::with_energy(u.clone(), f, s);
        for i in 0..20_000 {
            let x = 3e-5 * i as f64 / 20_000.0;
            assert_eq!(c.segment(x), c.search(x), "x = {x}");
        }
        for x in u.iter().take(32) {
            assert_eq!(c.segment(*x), c.search(*x), "node {x}");
            assert_eq!(
                c.segment(x.next_down()),
                c.search(x.next_down()),
                "below {x}"
            );
        }
        // At and next to every bucket edge, where the bucket's product may round either way.
        let last = u[32];
        for b in 1..BUCKETS {
            let edge = last * b as f64 / BUCKETS as f64;
            for x in [edge.next_down(), edge, edge.next_up()] {
                assert_eq!(c.segment(x), c.search(x), "bucket edge {b}: x = {x}");
            }
        }
    }
    use approx::assert_relative_eq;

    #[test]
    fn force_energy_is_force_and_energy_bit_for_bit() {
        let u: Vec<f64> = (0..33)
            .map(|j| (j as f64 / 32.0).powf(4.0 / 3.0) * 3e-5)
            .collect();
        let f: Vec<f64> = u.iter().map(|x| 1e10 * x.powf(1.5)).collect();
        let s: Vec<f64> = u.iter().map(|x| 1.5e10 * x.sqrt()).collect();
        let c = SpringCurve::with_energy(u, f, s);
        for i in -500..5000 {
            let x = 4e-5 * i as f64 / 4000.0;
            let (f, e) = c.force_energy(x);
            assert_eq!(f.to_bits(), c.force(x).0.to_bits(), "x = {x}");
            assert_eq!(e.to_bits(), c.energy(x).to_bits(), "x = {x}");
        }
    }

    #[test]
    fn power_form_is_the_hermite_basis_to_rounding() {
        // The Hermite basis written out (the curve's definition) against the power form.
        let u: Vec<f64> = (0..33)
            .map(|j| (j as f64 / 32.0).powf(4.0 / 3.0) * 3e-5)
            .collect();
        let f: Vec<f64> = u.iter().map(|x| 1e10 * x.powf(1.5)).collect();
        let s: Vec<f64> = u.iter().map(|x| 1.5e10 * x.sqrt()).collect();
        let c = SpringCurve::with_energy(u.clone(), f.clone(), s.clone());
        let (f_max, e_max) = (f[32], c.e[32]);
        for i in 0..4000 {
            let x = 3e-5 * i as f64 / 4000.0;
            let k = c.search(x);
            let h = u[k + 1] - u[k];
            let t = (x - u[k]) / h;
            let (t2, t3, t4) = (t * t, t * t * t, t * t * t * t);
            let fh = (2.0 * t3 - 3.0 * t2 + 1.0) * f[k]
                + (t3 - 2.0 * t2 + t) * h * s[k]
                + (-2.0 * t3 + 3.0 * t2) * f[k + 1]
                + (t3 - t2) * h * s[k + 1];
            let sh = ((6.0 * t2 - 6.0 * t) * f[k]
                + (3.0 * t2 - 4.0 * t + 1.0) * h * s[k]
                + (-6.0 * t2 + 6.0 * t) * f[k + 1]
                + (3.0 * t2 - 2.0 * t) * h * s[k + 1])
                / h;
            let eh = c.e[k]
                + h * ((t - t3 + 0.5 * t4) * f[k]
                    + (0.5 * t2 - 2.0 / 3.0 * t3 + 0.25 * t4) * h * s[k]
                    + (t3 - 0.5 * t4) * f[k + 1]
                    + (-t3 / 3.0 + 0.25 * t4) * h * s[k + 1]);
            let (fp, sp) = c.force(x);
            assert!((fp - fh).abs() <= 1e-14 * f_max, "x = {x}: {fp} vs {fh}");
            assert!((sp - sh).abs() <= 1e-13 * s[32], "x = {x}: {sp} vs {sh}");
            let ep = c.energy(x);
            assert!((ep - eh).abs() <= 1e-14 * e_max, "x = {x}: {ep} vs {eh}");
        }
    }

    #[test]
    fn curve_is_consistent_force_energy_inverse() {
        let c = SpringCurve::with_energy(
            vec![0.0, 1.0, 2.0, 4.0],
            vec![0.0, 1.0, 3.0, 8.0],
            vec![0.0, 1.6, 2.2, 2.6],
        );
        for x in [0.3, 1.0, 1.7, 3.9, 5.0] {
            let (f, s) = c.force(x);
            assert_relative_eq!(c.force(-x).0, -f);
            // tangent matches a finite difference, energy derivative is the force
            let h = 1e-6;
            assert_relative_eq!(
                (c.force(x + h).0 - c.force(x - h).0) / (2.0 * h),
                s,
                max_relative = 1e-6
            );
            assert_relative_eq!(
                (c.energy(x + h) - c.energy(x - h)) / (2.0 * h),
                f,
                max_relative = 1e-6
            );
            assert_relative_eq!(c.deflection(f), x, max_relative = 1e-9);
            assert_relative_eq!(
                c.deflection_newton(f),
                c.deflection(f),
                max_relative = 1e-12
            );
        }
        assert_relative_eq!(c.energy(0.0), 0.0);
    }

    #[test]
    fn stepped_column_of_equal_segments_is_eulers() {
        let e = 210e9;
        let s = Segment::tube(0.05, 0.0, 0.8);
        let p = stepped_fixed_free_euler(e, s, Segment { length: 1.2, ..s });
        assert_relative_eq!(
            p,
            PI * PI * e * s.inertia / (4.0 * 2.0f64 * 2.0),
            max_relative = 1e-9
        );
    }

    #[test]
    fn stepped_column_lies_between_its_uniform_bounds() {
        let e = 210e9;
        let (thin, thick) = (
            Segment::tube(0.097, 0.0, 1.68),
            Segment::tube(0.148, 0.099, 1.557),
        );
        let p = stepped_fixed_free_euler(e, thin, thick);
        let l: f64 = 1.68 + 1.557;
        let lower = PI * PI * e * thin.inertia / (4.0 * l * l);
        let upper = PI * PI * e * thick.inertia / (4.0 * l * l);
        assert!(p > lower && p < upper, "{lower} < {p} < {upper}");
    }
}
