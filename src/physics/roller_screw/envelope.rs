//! The operating envelope of a roller screw: stroke (end stops on the translating member),
//! speed (whirling of the screw, speed factor n d_0) and load (static capacity from the
//! allowable Hertz pressure, dynamic load rating and rating life). Sources are cited as in
//! `fmu-pack/doc/references.md`; the formulas and their assumptions are in
//! `fmu-pack/doc/physics.md`, section "Operating envelope".

use crate::roller_screw::design::StageDesign;
use crate::roller_screw::elastic::Hertz;
use crate::roller_screw::threads::{Segment, StageElastic};
use serde::{Deserialize, Serialize};

/// The two end stops of the translating member against the fixed frame: a penalty contact
/// (linear spring and damper, the force never pulling) at each end of the stroke.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EndStops {
    /// Position of the translating member at the backward (-x) end of its stroke \[m\].
    pub back: f64,
    /// Position at the forward (+x) end \[m\].
    pub forward: f64,
    /// Stiffness k of each stop \[N/m\] (0: no stop force).
    pub stiffness: f64,
    /// Damping c of each stop while in contact \[N s/m\].
    pub damping: f64,
}

/// Penetration over which an end stop's damping fades in \[m\]: 1 um, a small part of the
/// static penetration under a full load at the default stiffness (20 um at 20 kN).
pub const DAMPING_DEPTH: f64 = 1e-6;

/// What an end stop does at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StopContact {
    /// Force of the stops on the translating member, positive in +x \[N\].
    pub force: f64,
    /// Elastic energy stored in the stop, k delta^2 / 2 \[J\].
    pub potential: f64,
    /// Power dissipated by the stop's damper \[W\] (never negative).
    pub dissipation: f64,
    /// Penetration delta into the stop it touches \[m\] (0: free).
    pub penetration: f64,
    /// Which stop: -1 backward, +1 forward, 0 none.
    pub end: i8,
}

impl EndStops {
    /// Stops that never act (infinitely far away).
    pub fn none() -> EndStops {
        EndStops {
            back: f64::NEG_INFINITY,
            forward: f64::INFINITY,
            stiffness: 0.0,
            damping: 0.0,
        }
    }

    /// The stop contact of the member at position `x` \[m\] and velocity `v` \[m/s\]: `None` when
    /// it touches neither stop (so that a free member's equations are not changed by a
    /// single bit).
    ///
    /// Law (Kelvin-Voigt penalty contact without tension, e.g. Gilardi and Sharf 2002, with
    /// the damper faded in over the first [`DAMPING_DEPTH`] of penetration so that the force
    /// is continuous at first contact): penetration delta >= 0 and its rate delta',
    /// F = max(0, k delta + c w(delta) delta'), w = min(1, delta / DAMPING_DEPTH), against
    /// the penetration; stored k delta^2 / 2; dissipated power (F - k delta) delta' >= 0, so
    /// that the energy account closes exactly: the power the member gives the stop,
    /// F delta', is the rate of the stored energy plus the dissipation.
    pub fn contact(&self, x: f64, v: f64) -> Option<StopContact> {
        let (delta, rate, sign, end) = if x > self.forward {
            (x - self.forward, v, -1.0, 1)
        } else if x < self.back {
            (self.back - x, -v, 1.0, -1)
        } else {
            return None;
        };
        let spring = self.stiffness * delta;
        let fade = (delta / DAMPING_DEPTH).min(1.0);
        let f = (spring + fade * self.damping * rate).max(0.0);
        Some(StopContact {
            force: sign * f,
            potential: 0.5 * spring * delta,
            dissipation: (f - spring) * rate,
            penetration: delta,
            end,
        })
    }
}

/// Coefficient (beta_1 L)^2 of the first bending mode of a uniform beam for the four
/// classical supports (Blevins, Formulas for Natural Frequency and Mode Shape, Table 8-1):
/// clamped-free 3.5160, pinned-pinned pi^2 = 9.8696, clamped-pinned 15.418, clamped-clamped
/// 22.373.
pub const SUPPORT_FIXED_FREE: f64 = 3.5160;
/// Pinned-pinned (simply supported) \[-\].
pub const SUPPORT_SIMPLE: f64 = std::f64::consts::PI * std::f64::consts::PI;
/// Clamped-pinned \[-\].
pub const SUPPORT_FIXED_SIMPLE: f64 = 15.418;
/// Clamped-clamped \[-\].
pub const SUPPORT_FIXED_FIXED: f64 = 22.373;

/// First critical (whirling) speed of a rotating screw as a uniform Euler-Bernoulli beam
/// \[rad/s\]: omega_1 = (beta_1 L)^2 sqrt(E I / (rho A L^4)) (Blevins Table 8-1; Timoshenko,
/// Vibration Problems in Engineering, 5.3), with `support_factor` = (beta_1 L)^2, the
/// section of `segment` (root diameter and bore), E \[Pa\] and rho \[kg/m^3\].
pub fn whirl_speed(
    support_factor: f64,
    youngs_modulus: f64,
    density: f64,
    segment: Segment,
) -> f64 {
    let l2 = segment.length * segment.length;
    support_factor / l2 * (youngs_modulus * segment.inertia / (density * segment.area)).sqrt()
}

/// Static load capacity of a stage \[N\]: the stage axial load at which the Hertz peak
/// pressure of the most heavily loaded thread contact (screw or nut side, with the load
/// distribution over the threads) reaches `allowable_pressure` \[Pa\] (the ISO 76 criterion
/// of the basic static load rating: 4200 MPa for point contact of bearing steel). Solved by
/// bisection on the elastic model's [`StageElastic::state`], whose peak pressure rises
/// monotonically with the load.
pub fn static_capacity(el: &StageElastic, allowable_pressure: f64) -> f64 {
    let pressure = |f: f64| el.state(f, 0.0).max_contact_pressure;
    let mut hi = el.curve.max_force().max(1.0);
    let mut grow = 0;
    while pressure(hi) < allowable_pressure && grow < 200 {
        hi *= 2.0;
        grow += 1;
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if pressure(mid) < allowable_pressure {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-13 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// Lundberg-Palmgren's basic dynamic capacity of one point contact of a ball bearing raceway
/// \[N\], their closed-form fit (Lundberg and Palmgren 1947; Harris and Kotzalas 2007, fatigue
/// life, Q_c; the basis of ISO 281's b_m f_c): Q_c = 98.1
/// (2 f / (2 f - 1))^0.41 (1 -+ gamma)^1.39 / (1 +- gamma)^(1/3) (gamma / cos alpha)^0.3
/// D^1.8 Z^(-1/3), N with D in mm; upper signs for the convex (inner) raceway, f = r / D the
/// groove conformity. The factors of f and gamma are L-P's power-law fit of their stress
/// criterion over ball-bearing grooves (f about 0.515 to 0.54); outside that range, and for
/// the roller screw's flanks, [`contact_capacity`] evaluates the criterion itself.
pub fn ball_groove_capacity(
    diameter: f64,
    gamma: f64,
    cos_alpha: f64,
    z: f64,
    conformity: f64,
    convex: bool,
) -> f64 {
    let geometry = if convex {
        (1.0 - gamma).powf(1.39) / (1.0 + gamma).cbrt()
    } else {
        (1.0 + gamma).powf(1.39) / (1.0 - gamma).cbrt()
    };
    // f -> infinity (a flank straight in the axial section): the factor tends to 1.
    let conformity_factor = if conformity.is_finite() {
        (2.0 * conformity / (2.0 * conformity - 1.0)).powf(0.41)
    } else {
        1.0
    };
    98.1 * conformity_factor
        * geometry
        * (gamma / cos_alpha).powf(0.3)
        * (diameter * 1e3).powf(1.8)
        * z.powf(-1.0 / 3.0)
}

/// The principal curvature sums of a point contact in the rolling direction and across it
/// \[1/m\] (both bodies' curvatures added, concave negative), and what a rating needs of
/// the raceway: its length per revolution l \[m\] and the stress cycles u one of its points
/// sees per revolution \[-\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RatedContact {
    /// Curvature sum in the rolling direction \[1/m\].
    pub rolling: f64,
    /// Curvature sum across the rolling direction \[1/m\].
    pub across: f64,
    /// Raceway length l of the rated member per revolution \[m\].
    pub raceway_length: f64,
    /// Stress cycles u per revolution at a point of the raceway \[-\].
    pub cycles: f64,
}

impl RatedContact {
    /// Hertz contact of the curvatures (unit modulus: only the shape coefficients are used).
    fn hertz(&self) -> Hertz {
        let sum = self.rolling + self.across;
        Hertz::new(sum, (self.rolling - self.across).abs() / sum, 1.0)
    }

    /// Semi-axis coefficients (in the rolling direction, across it) \[-\]: the ellipse's minor
    /// axis lies along the direction of the larger curvature sum.
    fn axes(&self) -> (f64, f64) {
        let h = self.hertz();
        if self.rolling >= self.across {
            (h.b_star, h.a_star)
        } else {
            (h.a_star, h.b_star)
        }
    }

    /// Lundberg-Palmgren's stress criterion without its material constant: Q_c / K =
    /// (sum rho)^-2.1 a*^2.8 b*^3.5 T^-3.1 zeta^0.4 l^-0.3 u^(-1/3), lengths in mm (derived
    /// in physics.md, Load ratings, from ln(1/S) ~ tau_0^c N^e z_0^-h V with c = 31/3,
    /// h = 7/3, e = 10/9, V = a z_0 l; Lundberg and Palmgren 1947; Harris and Kotzalas
    /// 2007). a* across the rolling direction, b* along it; T = tau_0 / p_0 and
    /// zeta = z_0 / b from Lundberg's orthogonal shear stress, with b / a = sqrt((t^2 - 1)
    /// (2 t - 1)): T = sqrt(2 t - 1) / (2 t (t + 1)), zeta = 1 / ((t + 1) sqrt(2 t - 1)).
    fn criterion(&self) -> f64 {
        let (b, a) = self.axes();
        let t = orthogonal_shear_t(b / a);
        let root = (2.0 * t - 1.0).sqrt();
        let tau = root / (2.0 * t * (t + 1.0));
        let zeta = 1.0 / ((t + 1.0) * root);
        let sum_mm = (self.rolling + self.across) * 1e-3;
        sum_mm.powf(-2.1)
            * a.powf(2.8)
            * b.powf(3.5)
            * tau.powf(-3.1)
            * zeta.powf(0.4)
            * (self.raceway_length * 1e3).powf(-0.3)
            * self.cycles.powf(-1.0 / 3.0)
    }
}

/// Lundberg's parameter t > 1 of the orthogonal shear stress, from b / a = sqrt((t^2 - 1)
/// (2 t - 1)) (b along the rolling direction, a across it): bisection, the right side rises
/// monotonically from 0 at t = 1.
fn orthogonal_shear_t(b_over_a: f64) -> f64 {
    let target = b_over_a * b_over_a;
    let (mut lo, mut hi) = (1.0f64, 2.0f64);
    while (hi * hi - 1.0) * (2.0 * hi - 1.0) < target {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (mid * mid - 1.0) * (2.0 * mid - 1.0) < target {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-15 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// A ball of diameter D in a groove of conformity f at gamma = D cos(alpha) / d_m, Z balls:
/// the curvatures of Harris and Kotzalas 2007 (contact geometry: ball 2/D both ways,
/// raceway +-2 gamma / (D (1 -+ gamma)) along the rolling direction, -1 / (f D) across it),
/// raceway length pi d_m (1 -+ gamma), cycles Z (1 +- gamma) / 2 (upper signs: inner ring),
/// for a radial contact (alpha = 0, d_m = D / gamma).
pub fn ball_groove_contact(
    diameter: f64,
    gamma: f64,
    z: f64,
    conformity: f64,
    convex: bool,
) -> RatedContact {
    let d_m = diameter / gamma;
    let sign = if convex { 1.0 } else { -1.0 };
    RatedContact {
        rolling: 2.0 / diameter + sign * 2.0 * gamma / (diameter * (1.0 - sign * gamma)),
        across: 2.0 / diameter - 1.0 / (conformity * diameter),
        raceway_length: std::f64::consts::PI * d_m * (1.0 - sign * gamma),
        cycles: z * (1.0 + sign * gamma) / 2.0,
    }
}

/// L-P's material constant K of `RatedContact::criterion` for bearing steel \[N\]: the
/// value at which the criterion gives their fitted formula [`ball_groove_capacity`] back, as
/// the geometric mean over ball-bearing grooves (f 0.515 to 0.54, gamma 0.1 to 0.3, inner and
/// outer rings, alpha = 0), where the fit holds (tested: within 4 % over that range).
fn material_constant() -> f64 {
    static K: std::sync::OnceLock<f64> = std::sync::OnceLock::new();
    *K.get_or_init(|| {
        let (mut sum, mut n) = (0.0, 0.0);
        for (f, g, convex) in calibration_grid() {
            let (d, z) = (10e-3, 10.0);
            let fit = ball_groove_capacity(d, g, 1.0, z, f, convex);
            sum += (fit / ball_groove_contact(d, g, z, f, convex).criterion()).ln();
            n += 1.0;
        }
        (sum / n).exp()
    })
}

/// Ball-bearing grooves where L-P fitted their formula: conformities f 0.515 to 0.54, gamma
/// 0.1 to 0.3, inner and outer rings.
pub(crate) fn calibration_grid() -> Vec<(f64, f64, bool)> {
    let mut grid = Vec::new();
    for i in 0..6 {
        for j in 0..5 {
            for convex in [true, false] {
                grid.push((0.515 + 0.005 * i as f64, 0.1 + 0.05 * j as f64, convex));
            }
        }
    }
    grid
}

/// Basic dynamic capacity Q_c of one point contact \[N\] by Lundberg-Palmgren's stress
/// criterion at the contact's own curvatures (`RatedContact::criterion` times the material
/// constant of bearing steel fixed by their ball-groove formula).
pub fn contact_capacity(c: &RatedContact) -> f64 {
    material_constant() * c.criterion()
}

/// Combines ratings of parts in series (each carrying the whole load, their lives
/// Weibull-distributed with slope e = 10/9 as Lundberg-Palmgren's point contacts):
/// L^(-e) = sum L_i^(-e) with L_i = (C_i / F)^3 gives C = (sum C_i^(-10/3))^(-3/10).
pub fn combine_ratings(ratings: &[f64]) -> f64 {
    ratings
        .iter()
        .map(|c| c.powf(-10.0 / 3.0))
        .sum::<f64>()
        .powf(-0.3)
}

/// The rated contacts of a stage's screw and nut flanks (the curvatures the Hertz model uses,
/// elastic::screw_roller_curvature): the roller flank's arc profile of radius r_r / sin(beta)
/// is spherical at the pitch point, sin(beta) / r_r both ways; the screw's flank is straight
/// across the rolling direction and curved sin(beta) / r_s along it, the nut's concave
/// -sin(beta) / r_n. The stage is read as a thrust bearing whose balls are the rollers on the
/// orbit d_m = d_s + d_r, gamma = d_r / d_m: the screw's raceway pi d_s, the nut's pi d_n,
/// cycles Z (1 +- gamma) / 2 per relative revolution of screw and nut.
pub fn stage_contacts(design: &StageDesign, el: &StageElastic) -> [RatedContact; 2] {
    let (r_r, r_s, r_n) = (
        el.roller_pitch_diameter / 2.0,
        el.screw_pitch_diameter / 2.0,
        el.nut_pitch_diameter / 2.0,
    );
    let sb = design.flank_angle.sin();
    let gamma = r_r / (r_s + r_r);
    let z = el.rollers as f64;
    let pi = std::f64::consts::PI;
    [
        RatedContact {
            rolling: sb / r_r + sb / r_s,
            across: sb / r_r,
            raceway_length: 2.0 * pi * r_s,
            cycles: z * (1.0 + gamma) / 2.0,
        },
        RatedContact {
            rolling: sb / r_r - sb / r_n,
            across: sb / r_r,
            raceway_length: 2.0 * pi * r_n,
            cycles: z * (1.0 - gamma) / 2.0,
        },
    ]
}

/// Basic dynamic axial load rating C_a of a stage \[N\]: the axial load for a rating life of
/// 10^6 drive revolutions (relative revolutions of screw and nut) with 90 % reliability.
///
/// The stage is read as a thrust bearing (assumption, see physics.md) whose rolling
/// elements are the rollers ([`stage_contacts`]); each thread turn is a row of
/// Z = rollerCount contacts of capacity Q_c ([`contact_capacity`], L-P's criterion at the
/// flanks' own curvatures). A side's rows carry the shares s_j of the load distribution: its
/// rating is Z Q_c cos(beta) cos(lambda) / (sum s_j^(10/3))^0.3 (for equal shares over i
/// rows the i^0.7 of ISO 281's multi-row bearings), evaluated with the shares at the rating
/// itself (a fixed point); the screw and nut sides combine by [`combine_ratings`].
pub fn dynamic_rating(design: &StageDesign, el: &StageElastic) -> f64 {
    let [screw, nut] = stage_contacts(design, el);
    let (q_screw, q_nut) = (contact_capacity(&screw), contact_capacity(&nut));
    shared_rating(el, q_screw, q_nut)
}

/// The fixed point of [`dynamic_rating`] for the contact capacities `q_screw`, `q_nut` \[N\].
pub(crate) fn shared_rating(el: &StageElastic, q_screw: f64, q_nut: f64) -> f64 {
    let z = el.rollers as f64;
    let threads = el.screw_shares.first().map_or(1, |r| r.len()).max(1);
    let mut screw = vec![0.0; threads];
    let mut nut = vec![0.0; threads];
    let side = |q: f64, axial: f64, shares: &[f64]| {
        let sum: f64 = shares.iter().map(|s| s.max(0.0).powf(10.0 / 3.0)).sum();
        z * q * axial / sum.powf(0.3)
    };
    // Start from equal shares, then the shares at the rating (they vary slowly with load).
    let equal = vec![1.0 / threads as f64; threads];
    let mut c = combine_ratings(&[
        side(q_screw, el.screw_axial_to_normal, &equal),
        side(q_nut, el.nut_axial_to_normal, &equal),
    ]);
    for _ in 0..30 {
        el.shares(c, &mut nut, &mut screw);
        let next = combine_ratings(&[
            side(q_screw, el.screw_axial_to_normal, &screw),
            side(q_nut, el.nut_axial_to_normal, &nut),
        ]);
        let done = (next - c).abs() <= 1e-12 * c;
        c = next;
        if done {
            break;
        }
    }
    c
}

/// What the rating of one stage is made of, for the outputs, the warnings and the docs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StageRating {
    /// Basic dynamic axial load rating C_a \[N\] ([`dynamic_rating`]).
    pub dynamic: f64,
    /// The same with L-P's ball-groove formula at f -> infinity (this model's rating before
    /// issue 23; for comparison only) \[N\].
    pub dynamic_ball_groove: f64,
    /// Basic static axial load rating C_0a by the standards' convention \[N\]
    /// ([`basic_static_rating`]).
    pub basic_static: f64,
    /// Static capacity under the model's own load distribution \[N\] ([`static_capacity`]).
    pub static_capacity: f64,
    /// Contact capacities Q_c of the screw and nut sides by L-P's criterion \[N\].
    pub contact_capacity: [f64; 2],
    /// The same by the ball-groove formula at f -> infinity \[N\].
    pub contact_capacity_ball_groove: [f64; 2],
    /// Contact normal load at the allowable pressure, screw and nut side \[N\].
    pub static_contact_load: [f64; 2],
    /// Semi-axis of the contact ellipse along the flank at that load, each side \[m\].
    pub flank_semi_axis: [f64; 2],
    /// Distance along the flank from the pitch point to the nearest crest \[m\].
    pub crest_distance: f64,
    /// Stage axial load (the standards' equal shares) at which a side's ellipse reaches the
    /// crest, the lower side's \[N\].
    pub truncation_load: f64,
}

impl StageRating {
    /// The rating of a stage at allowable pressure `allowable` \[Pa\].
    pub fn of(design: &StageDesign, el: &StageElastic, allowable: f64) -> StageRating {
        let contacts = stage_contacts(design, el);
        let q = contacts.map(|c| contact_capacity(&c));
        let old = ball_groove_sides(design, el);
        let hertz = [&el.hertz_screw, &el.hertz_nut];
        let q0 = hertz.map(|h| (allowable / h.peak_pressure(1.0)).powi(3));
        // Along the flank is across the rolling direction.
        let flank = [0, 1].map(|k| {
            let (a, b) = hertz[k].semi_axes(q0[k]);
            if contacts[k].rolling >= contacts[k].across {
                a
            } else {
                b
            }
        });
        let crest = design.addendum_ratio * design.pitch / design.flank_angle.cos();
        let rows = (el.rollers * equal_rows(el)) as f64;
        let axial = [el.screw_axial_to_normal, el.nut_axial_to_normal];
        // a ~ Q^(1/3): the ellipse reaches the crest at Q_0 (crest / a_0)^3.
        let truncation = [0, 1]
            .map(|k| rows * axial[k] * q0[k] * (crest / flank[k]).powi(3))
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        StageRating {
            dynamic: shared_rating(el, q[0], q[1]),
            dynamic_ball_groove: shared_rating(el, old[0], old[1]),
            basic_static: basic_static_rating(el, allowable),
            static_capacity: static_capacity(el, allowable),
            contact_capacity: q,
            contact_capacity_ball_groove: old,
            static_contact_load: q0,
            flank_semi_axis: flank,
            crest_distance: crest,
            truncation_load: truncation,
        }
    }

    /// Whether the contact ellipse at the basic static rating runs past a crest (ISO 76
    /// excludes truncated contacts from its rating).
    pub fn truncated(&self) -> bool {
        self.truncation_load < self.basic_static
    }
}

/// The contact capacities of the screw and nut sides by L-P's ball-groove formula with the
/// conformity factor at f -> infinity (the flank straight in the axial section), the rollers
/// read as balls of diameter D = d_r / sin(beta), cos(alpha) = sin(beta): this model's reading
/// before issue 23, outside the formula's range (kept to show the difference).
fn ball_groove_sides(design: &StageDesign, el: &StageElastic) -> [f64; 2] {
    let (d_r, d_s) = (el.roller_pitch_diameter, el.screw_pitch_diameter);
    let sb = design.flank_angle.sin();
    let gamma = d_r / (d_s + d_r);
    let z = el.rollers as f64;
    [true, false].map(|convex| ball_groove_capacity(d_r / sb, gamma, sb, z, f64::INFINITY, convex))
}

/// Rows of contacts per roller and side: the engaged threads of the load distribution.
fn equal_rows(el: &StageElastic) -> usize {
    el.screw_shares.first().map_or(1, |r| r.len()).max(1)
}

/// Basic static axial load rating C_0a of a stage \[N\] by the standards' convention (ISO 76
/// for thrust bearings under centric axial load, ISO 3408-5 for ball screws: the ideal
/// geometry, every contact of every loaded turn carrying an equal share): Z i Q_0
/// cos(beta) cos(lambda), Q_0 the normal contact load at which the Hertz peak pressure
/// reaches `allowable` \[Pa\] (4200 MPa: ISO 76 for point contact of bearing steel), the
/// lower of the screw and nut sides. Q_0 comes from the Hertz contact at the flanks' own
/// curvatures rather than from ISO 76's factor f_0, which is tabulated for ball grooves.
pub fn basic_static_rating(el: &StageElastic, allowable: f64) -> f64 {
    let rows = (el.rollers * equal_rows(el)) as f64;
    let side = |h: &Hertz, axial: f64| rows * axial * (allowable / h.peak_pressure(1.0)).powi(3);
    side(&el.hertz_screw, el.screw_axial_to_normal).min(side(&el.hertz_nut, el.nut_axial_to_normal))
}

/// Largest rating life reported (no load, or no revolutions) \[rev\] or \[s\].
pub const LIFE_CAP: f64 = 1e20;

/// Basic rating life L10 = (C_a / F_m)^3 10^6 revolutions (Lundberg-Palmgren, ISO 281 for
/// point contact, ISO 3408-5 for ball screws) at the cubic mean load F_m \[N\]; capped at
/// [`LIFE_CAP`].
pub fn rating_life(dynamic_rating: f64, mean_load: f64) -> f64 {
    if mean_load <= 0.0 {
        return LIFE_CAP;
    }
    ((dynamic_rating / mean_load).powi(3) * 1e6).min(LIFE_CAP)
}

/// The cubic mean load over the drive revolutions, F_m = (int |F|^3 dn / int dn)^(1/3)
/// (ISO 3408-5 7.1, ISO 281 for varying load), accumulated from every accepted integrator
/// step by the trapezoidal rule in the drive angle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LoadStats {
    /// Integral of |F|^3 over the drive revolutions \[N^3 rev\].
    pub integral: f64,
    /// Drive revolutions, |dphi| / (2 pi) summed \[rev\].
    pub revolutions: f64,
    /// Drive angle \[rad\] and |F|^3 \[N^3\] at the last accepted step.
    pub last_angle: f64,
    /// |F|^3 at the last accepted step \[N^3\].
    pub last_cube: f64,
    /// First contact with the backward and the forward stop: time \[s\] (NaN: none yet).
    pub hit_time: [f64; 2],
    /// The member's position at that contact \[m\].
    pub hit_position: [f64; 2],
}

impl LoadStats {
    /// Statistics at the start: no revolutions, the load and the angle of the start state.
    pub fn start(angle: f64, load: f64) -> LoadStats {
        LoadStats {
            last_angle: angle,
            last_cube: load.abs().powi(3),
            hit_time: [f64::NAN; 2],
            hit_position: [0.0; 2],
            ..Default::default()
        }
    }

    /// Adds an accepted step ending at drive angle `angle` \[rad\] with load `load` \[N\].
    pub fn add(&mut self, angle: f64, load: f64) {
        let cube = load.abs().powi(3);
        let dn = (angle - self.last_angle).abs() / (2.0 * std::f64::consts::PI);
        self.integral += 0.5 * (cube + self.last_cube) * dn;
        self.revolutions += dn;
        self.last_angle = angle;
        self.last_cube = cube;
    }

    /// Records a stop contact at time `t` and position `x` if it is the first at that end.
    pub fn touch(&mut self, contact: &StopContact, t: f64, x: f64) {
        let k = if contact.end < 0 { 0 } else { 1 };
        if self.hit_time[k].is_nan() {
            self.hit_time[k] = t;
            self.hit_position[k] = x;
        }
    }

    /// F_m \[N\] (0 before the drive has turned).
    pub fn mean_load(&self) -> f64 {
        if self.revolutions > 0.0 {
            (self.integral / self.revolutions).cbrt()
        } else {
            0.0
        }
    }

    /// The values to save, in order.
    pub fn values(&self) -> [f64; 8] {
        [
            self.integral,
            self.revolutions,
            self.last_angle,
            self.last_cube,
            self.hit_time[0],
            self.hit_time[1],
            self.hit_position[0],
            self.hit_position[1],
        ]
    }

    /// A deserialized state checked; Err for non-finite values (the hit times may be NaN: no
    /// contact).
    pub fn checked(self) -> Result<LoadStats, String> {
        let v = self.values();
        let finite = v[..4].iter().chain(&v[6..]).all(|x| x.is_finite());
        if !finite || v[4] == f64::INFINITY || v[5] == f64::INFINITY {
            return Err("state holds non-finite load statistics".into());
        }
        Ok(self)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    fn stops() -> EndStops {
        EndStops {
            back: -0.1,
            forward: 0.2,
            stiffness: 1e9,
            damping: 1e4,
        }
    }

    #[test]
    fn a_free_member_feels_no_stop() {
        let s = stops();
        assert_eq!(s.contact(0.0, 1.0), None);
        assert_eq!(s.contact(0.2, 1.0), None);
        assert_eq!(s.contact(-0.1, -1.0), None);
        assert_eq!(EndStops::none().contact(1e300, 1e10), None);
    }

    #[test]
    fn stop_force_is_spring_plus_damper_against_the_penetration() {
        let s = stops();
        // 10 um into the forward stop, moving on at 1 mm/s.
        let c = s.contact(0.2 + 1e-5, 1e-3).unwrap();
        assert_relative_eq!(c.force, -(1e9 * 1e-5 + 1e4 * 1e-3), max_relative = 1e-9);
        assert_relative_eq!(c.potential, 0.5 * 1e9 * 1e-10, max_relative = 1e-9);
        assert_relative_eq!(c.dissipation, 1e4 * 1e-6, max_relative = 1e-9);
        assert_eq!(c.end, 1);
        // The backward stop pushes in +x.
        let b = s.contact(-0.1 - 2e-5, -1e-3).unwrap();
        assert_relative_eq!(b.force, 1e9 * 2e-5 + 1e4 * 1e-3, max_relative = 1e-9);
        assert_eq!(b.end, -1);
        // Leaving fast: the damper would pull, the force stays at zero and the spring's
        // energy is what is dissipated.
        let l = s.contact(0.2 + 1e-6, -1.0).unwrap();
        assert_eq!(l.force, 0.0);
        assert_relative_eq!(l.dissipation, 1e9 * 1e-6 * 1.0, max_relative = 1e-9);
    }

    #[test]
    fn stop_energy_closes_over_a_bounce() {
        // A mass hits the forward stop and bounces off: kinetic energy in = kinetic out +
        // dissipated, with the stop's stored energy zero before and after. Semi-implicit
        // integration of m x'' = F with the dissipation integrated alongside.
        let s = stops();
        let m = 5.0;
        let (mut x, mut v) = (0.2 - 1e-6, 0.1);
        // (Penetrations here pass DAMPING_DEPTH: the fade-in is covered by the bounce.)
        let (mut dissipated, e0) = (0.0, 0.5 * m * 0.1 * 0.1);
        let h = 1e-8;
        let mut touched = false;
        for _ in 0..2_000_000 {
            let c = s.contact(x, v).unwrap_or_default();
            touched |= c.end != 0;
            // Midpoint-ish: dissipation at the current state.
            dissipated += c.dissipation * h;
            v += h * c.force / m;
            x += h * v;
            if touched && x < 0.2 - 1e-6 {
                break;
            }
        }
        assert!(touched && v < 0.0, "bounced back: v = {v}");
        let e1 = 0.5 * m * v * v;
        assert!(dissipated > 0.0 && e1 < e0);
        assert_relative_eq!(e1 + dissipated, e0, max_relative = 1e-3);
    }

    #[test]
    fn whirl_speed_of_a_simply_supported_rod_by_hand() {
        // Steel rod d = 20 mm, L = 1 m, pinned-pinned: omega = pi^2 / L^2 sqrt(E I / (rho A))
        // with I / A = d^2 / 16: pi^2 * 0.005 m * sqrt(210e9 / 7850) = 255.25 rad/s.
        let seg = Segment::tube(0.02, 0.0, 1.0);
        let w = whirl_speed(SUPPORT_SIMPLE, 210e9, 7850.0, seg);
        let hand = PI * PI * 0.005 * (210e9f64 / 7850.0).sqrt();
        assert_relative_eq!(w, hand, max_relative = 1e-12);
        assert_relative_eq!(w, 255.25, max_relative = 1e-4);
        // Quadratic in 1/L, ordered by the supports.
        let long = whirl_speed(
            SUPPORT_SIMPLE,
            210e9,
            7850.0,
            Segment { length: 2.0, ..seg },
        );
        assert_relative_eq!(long, w / 4.0, max_relative = 1e-12);
        let ws: Vec<f64> = [
            SUPPORT_FIXED_FREE,
            SUPPORT_SIMPLE,
            SUPPORT_FIXED_SIMPLE,
            SUPPORT_FIXED_FIXED,
        ]
        .iter()
        .map(|f| whirl_speed(*f, 210e9, 7850.0, seg))
        .collect();
        assert!(ws.windows(2).all(|p| p[0] < p[1]), "{ws:?}");
        // A hollow screw of the same outer diameter has the larger radius of gyration.
        let hollow = whirl_speed(
            SUPPORT_SIMPLE,
            210e9,
            7850.0,
            Segment::tube(0.02, 0.01, 1.0),
        );
        assert!(hollow > w);
    }

    #[test]
    fn ratings_combine_and_life_is_cubic() {
        assert_relative_eq!(combine_ratings(&[5e4]), 5e4, max_relative = 1e-12);
        // Two equal parts: 2^(-0.3) of one.
        assert_relative_eq!(
            combine_ratings(&[5e4, 5e4]),
            5e4 * 2f64.powf(-0.3),
            max_relative = 1e-12
        );
        assert!(combine_ratings(&[5e4, 1e5]) < 5e4);
        assert_relative_eq!(rating_life(5e4, 5e4), 1e6, max_relative = 1e-12);
        assert_relative_eq!(rating_life(5e4, 2.5e4), 8e6, max_relative = 1e-12);
        assert_eq!(rating_life(5e4, 0.0), LIFE_CAP);
    }

    #[test]
    fn ball_groove_formula_is_lundberg_palmgrens() {
        // The inner ring of a 6205 (D 7.94 mm, Z 9, d_m 38.5 mm, alpha 0) at f = 0.52:
        // Q_c about 3.16 kN by hand.
        let gamma = 7.94 / 38.5;
        let q = ball_groove_capacity(7.94e-3, gamma, 1.0, 9.0, 0.52, true);
        assert_relative_eq!(q, 3162.0, max_relative = 5e-3);
        // The concave ring carries more than the convex one.
        assert!(
            ball_groove_capacity(7.94e-3, gamma, 1.0, 9.0, 0.52, false)
                > ball_groove_capacity(7.94e-3, gamma, 1.0, 9.0, 0.52, true)
        );
    }

    #[test]
    fn orthogonal_shear_of_line_and_circular_contacts() {
        // Line contact (b / a -> 0): t -> 1, tau_0 = p_0 / 4 at z_0 = b / 2.
        let t = orthogonal_shear_t(1e-6);
        assert_relative_eq!(t, 1.0, max_relative = 1e-6);
        // Circular contact: (t^2 - 1)(2 t - 1) = 1, tau_0 about 0.21 p_0 at 0.35 a.
        let t = orthogonal_shear_t(1.0);
        assert_relative_eq!((t * t - 1.0) * (2.0 * t - 1.0), 1.0, max_relative = 1e-12);
        let tau = (2.0 * t - 1.0).sqrt() / (2.0 * t * (t + 1.0));
        let zeta = 1.0 / ((t + 1.0) * (2.0 * t - 1.0).sqrt());
        assert!(
            (tau - 0.215).abs() < 0.01 && (zeta - 0.35).abs() < 0.01,
            "{tau} {zeta}"
        );
    }

    #[test]
    fn stress_criterion_reproduces_the_conformity_fit_within_its_range() {
        // L-P's power-law fit and their criterion agree over the ball grooves the fit was
        // made for (one constant for inner and outer rings, every f and gamma of the range).
        let mut worst: f64 = 0.0;
        for (f, g, convex) in calibration_grid() {
            let fit = ball_groove_capacity(10e-3, g, 1.0, 10.0, f, convex);
            let exact = contact_capacity(&ball_groove_contact(10e-3, g, 10.0, f, convex));
            worst = worst.max((exact / fit - 1.0).abs());
        }
        // Measured: 3.7 % at most (f 0.54, gamma 0.3, outer ring), the fit's own accuracy.
        assert!(worst < 0.04, "largest deviation from the fit {worst}");
        // And the scaling the fit has built in: D^1.8 and Z^(-1/3) at fixed f, gamma.
        let c = |d: f64, z: f64| contact_capacity(&ball_groove_contact(d, 0.2, z, 0.52, true));
        assert_relative_eq!(
            c(20e-3, 10.0) / c(10e-3, 10.0),
            2f64.powf(1.8),
            max_relative = 1e-9
        );
        assert_relative_eq!(
            c(10e-3, 20.0) / c(10e-3, 10.0),
            0.5f64.cbrt(),
            max_relative = 1e-9
        );
        // Outside the range the fit departs from the criterion: at f = 0.6 the fit's
        // (2f/(2f-1))^0.41 no longer follows the contact's curvatures.
        let fit = ball_groove_capacity(10e-3, 0.2, 1.0, 10.0, 0.6, true);
        let exact = contact_capacity(&ball_groove_contact(10e-3, 0.2, 10.0, 0.6, true));
        assert!(exact < 0.95 * fit, "f = 0.6: criterion {exact}, fit {fit}");
    }

    /// Seed 001's inverted design (the InvertedRollerScrew defaults; rollers/contacts.rs'
    /// tests build their stage from it too).
    pub(crate) fn inverted() -> (StageDesign, crate::roller_screw::design::Material) {
        let design = StageDesign {
            screw_pitch_diameter: 22.5e-3,
            roller_pitch_diameter: 7.5e-3,
            pitch: 1.5e-3,
            screw_starts: 3,
            roller_starts: 1,
            nut_starts: 3,
            flank_angle: PI / 4.0,
            roller_count: 9,
            gear_module: 0.5e-3,
            roller_gear_teeth: 15,
            mating_gear_teeth: 45,
            axial_damping: 7.7e3,
            engaged_threads: 12,
            dedendum_ratio: 0.23,
            addendum_ratio: 0.23,
            nut_outer_diameter: 50e-3,
            screw_bore: 0.0,
            screw_length: 0.3,
            same_side_loading: true,
            thread_relief: 0.0,
            thread_relief_threads: 0,
            pitch_error: 0.0,
            nut_thread_modification: vec![0.0; 80],
            screw_thread_modification: vec![0.0; 80],
            thread_clearance: 0.0,
            gear_face_width: 3e-3,
            gear_pressure_angle: 20f64.to_radians(),
            gear_backlash: 20e-6,
            gear_tooth_stiffness: 14e9,
            gear_damping: 40.0,
            gear_impact_velocity: 0.0,
            gear_accuracy_grade: 0,
            gear_impact_duration: 1e-4,
            journal_diameter: 5e-3,
            journal_clearance: 5e-6,
            washer_clearance: 50e-6,
            cage_mass: 0.03,
            cage_inertia: 7e-6,
            max_load: 60e3,
            screw_lead_error: Default::default(),
            nut_lead_error: Default::default(),
            screw_runout: Default::default(),
            nut_runout: Default::default(),
            roller_errors: Vec::new(),
            discrete_engagement: true,
            roller_thread_length: 0.0,
            thread_chamfer: 0.75e-3,
            max_phase_groups: 4,
        };
        let material = crate::roller_screw::design::Material {
            density: 7850.0,
            youngs_modulus: 212e9,
            poisson_ratio: 0.29,
            yield_strength: 930e6,
            buckling_a: 980.7e6,
            buckling_b: 5.296e6,
            proportional_slenderness: 55.0,
            allowable_pressure: 4200e6,
        };
        (design, material)
    }

    #[test]
    fn static_capacity_is_where_the_peak_pressure_reaches_the_allowable() {
        let (d, m) = inverted();
        let el = StageElastic::build(&d, &m).unwrap();
        let c = static_capacity(&el, 4200e6);
        // The Hertz peak pressure of the most heavily loaded thread at that load.
        assert_relative_eq!(
            el.state(c, 0.0).max_contact_pressure,
            4200e6,
            max_relative = 1e-9
        );
        // 3333 MPa at 20 kN (README thread figures), p ~ F^(1/3): about 40 kN.
        assert!(c > 35e3 && c < 45e3, "{c}");
        // Monotonic in the allowable pressure, and p ~ F^(1/3) for a Hertz contact with
        // nearly constant shares: capacity ratio about the cube of the pressure ratio.
        let c2 = static_capacity(&el, 3000e6);
        assert!(c2 < c);
        assert_relative_eq!(c / c2, (4200.0f64 / 3000.0).powi(3), max_relative = 0.05);
        // Below the capacity the pressure stays below the allowable.
        assert!(el.state(0.99 * c, 0.0).max_contact_pressure < 4200e6);
    }

    #[test]
    fn dynamic_rating_at_equal_shares_and_below_it_for_the_real_ones() {
        let (d, m) = inverted();
        let el = StageElastic::build(&d, &m).unwrap();
        let c = dynamic_rating(&d, &el);
        let [screw, nut] = stage_contacts(&d, &el);
        // The screw side: the flank straight across the rolling direction, the roller's
        // sphere sin(45) / 3.75 mm both ways; curvature sum along rolling adds the screw's.
        let sb = (PI / 4.0).sin();
        assert_relative_eq!(screw.across, sb / 3.75e-3, max_relative = 1e-12);
        assert_relative_eq!(
            screw.rolling,
            sb / 3.75e-3 + sb / 11.25e-3,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            nut.rolling,
            sb / 3.75e-3 - sb / 18.75e-3,
            max_relative = 1e-12
        );
        let (qs, qn) = (contact_capacity(&screw), contact_capacity(&nut));
        let rows = 12f64.powf(0.7);
        let z = 9.0;
        let equal = combine_ratings(&[
            z * qs * rows * el.screw_axial_to_normal,
            z * qn * rows * el.nut_axial_to_normal,
        ]);
        assert!(c < equal, "uneven shares lower the rating: {c} < {equal}");
        assert!(c > 0.85 * equal, "{c} against {equal}");
        // A fixed point: the shares at the rating give the rating back.
        let mut sshare = vec![0.0; 12];
        let mut nshare = vec![0.0; 12];
        el.shares(c, &mut nshare, &mut sshare);
        let side = |q: f64, a: f64, s: &[f64]| {
            z * q * a / s.iter().map(|x| x.powf(10.0 / 3.0)).sum::<f64>().powf(0.3)
        };
        let again = combine_ratings(&[
            side(qs, el.screw_axial_to_normal, &sshare),
            side(qn, el.nut_axial_to_normal, &nshare),
        ]);
        assert_relative_eq!(again, c, max_relative = 1e-9);
        // The ball-groove formula at f -> infinity (the rating before) overstates both sides:
        // its conformity factor tends to 1 where the criterion's curvature terms do not
        // (measured 1.27 screw side, 1.31 nut side; issue 23's audit estimated 2.2 and 3.0).
        let r = StageRating::of(&d, &el, 4200e6);
        let over = [0, 1].map(|k| r.contact_capacity_ball_groove[k] / r.contact_capacity[k]);
        assert!(over[0] > 1.15 && over[0] < 1.4, "screw side {}", over[0]);
        assert!(over[1] > 1.15 && over[1] < 1.5, "nut side {}", over[1]);
        assert!(r.dynamic < r.dynamic_ball_groove);
        assert_relative_eq!(r.dynamic, c, max_relative = 1e-12);
    }

    #[test]
    fn static_ratings_above_the_dynamic_and_the_standards_above_the_distributions() {
        let (d, m) = inverted();
        let el = StageElastic::build(&d, &m).unwrap();
        let r = StageRating::of(&d, &el, 4200e6);
        // Catalogues give C0a above Ca for roller screws: so do both static figures.
        assert!(r.basic_static > r.dynamic, "{r:?}");
        // Equal shares load the most loaded contact less than the real distribution does.
        assert!(r.basic_static > r.static_capacity, "{r:?}");
        // By hand: at the standards' equal shares each contact carries C0 / (Z i cos b cos l)
        // and the lower side's Hertz pressure is then the allowable.
        let q = r.basic_static / (9.0 * 12.0);
        let p = (el.hertz_screw.peak_pressure(q / el.screw_axial_to_normal))
            .max(el.hertz_nut.peak_pressure(q / el.nut_axial_to_normal));
        assert_relative_eq!(p, 4200e6, max_relative = 1e-9);
    }

    #[test]
    fn truncation_where_the_ellipse_reaches_the_crest() {
        let (mut d, m) = inverted();
        let el = StageElastic::build(&d, &m).unwrap();
        let r = StageRating::of(&d, &el, 4200e6);
        // The inverted default: symmetric teeth 0.23 P = 0.345 mm, 0.488 mm along the flank.
        assert_relative_eq!(
            r.crest_distance,
            0.345e-3 / (PI / 4.0).cos(),
            max_relative = 1e-12
        );
        assert!(!r.truncated(), "{r:?}");
        // At the truncation load (equal shares) the limiting side's ellipse reaches the crest
        // along the flank: the screw's major axis a lies along it (the straight flank is the
        // flatter direction), the nut's minor axis b (its concave curvature flattens the
        // rolling direction more).
        let rows = 9.0 * 12.0;
        let (a_s, _) = el
            .hertz_screw
            .semi_axes(r.truncation_load / rows / el.screw_axial_to_normal);
        let (_, b_n) = el
            .hertz_nut
            .semi_axes(r.truncation_load / rows / el.nut_axial_to_normal);
        assert_relative_eq!(a_s.max(b_n), r.crest_distance, max_relative = 1e-9);
        assert!(r.truncation_load > r.basic_static);
        // A low crest truncates.
        d.addendum_ratio = 0.05;
        let low = StageRating::of(&d, &el, 4200e6);
        assert!(low.truncated() && low.truncation_load < r.truncation_load);
    }

    #[test]
    fn cubic_mean_load_of_a_constant_and_of_two_levels() {
        let mut s = LoadStats::start(0.0, 1000.0);
        for k in 1..=100 {
            s.add(k as f64 * 0.1, 1000.0);
        }
        assert_relative_eq!(s.mean_load(), 1000.0, max_relative = 1e-12);
        assert_relative_eq!(s.revolutions, 10.0 / (2.0 * PI), max_relative = 1e-12);
        // Half the revolutions at 2 kN, half at 0 (steps short enough for the trapezoid):
        // F_m = (8e9 / 2)^(1/3).
        let mut s = LoadStats::start(0.0, 2000.0);
        for k in 1..=1000 {
            s.add(k as f64 * 1e-3, 2000.0);
        }
        s.add(1.0 + 1e-12, 0.0);
        for k in 1..=1000 {
            s.add(1.0 + 1e-12 + k as f64 * 1e-3, 0.0);
        }
        assert_relative_eq!(s.mean_load(), (4e9f64).cbrt(), max_relative = 1e-6);
        // Backward turning counts alike.
        let mut b = LoadStats::start(0.0, 500.0);
        b.add(-3.0, 500.0);
        assert_relative_eq!(b.mean_load(), 500.0, max_relative = 1e-12);
        let mut bytes = Vec::new();
        crate::ode::codec::put(&mut bytes, &b);
        let saved: LoadStats = crate::ode::codec::take(&mut &bytes[..]).unwrap();
        let restored = saved.checked().unwrap();
        assert!(LoadStats {
            revolutions: f64::INFINITY,
            ..b
        }
        .checked()
        .is_err());
        assert_eq!(
            restored.values().map(f64::to_bits),
            b.values().map(f64::to_bits)
        );
    }
}
