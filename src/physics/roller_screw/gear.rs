//! The synchronizing gears of a roller screw (each roller's gear with the ring gear or the
//! screw gear): contact ratio, time-varying mesh stiffness, backlash, meshing impact (seed
//! 000), ISO 1328 tolerances and early engagement. The non-dimensional gear pair of the
//! `GearPair` FMU is a plant of its own ([`crate::gear_pair`]).

use std::f64::consts::PI;

/// A spur pair of module m and standard proportions (addendum m) at pressure angle alpha.
/// `internal`: the roller gear meshes inside a ring gear (standard PRSM) instead of on an
/// external gear (the inverted PRSM's screw gear).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SyncGears {
    /// Module m \[m\].
    pub module: f64,
    /// Teeth of the roller gear z_1 \[-\].
    pub roller_teeth: i32,
    /// Teeth of the mating gear z_2 (ring gear or screw gear) \[-\].
    pub mating_teeth: i32,
    /// Pressure angle alpha \[rad\].
    pub pressure_angle: f64,
    /// true: the roller gear meshes inside a ring gear; false: on an external gear.
    pub internal: bool,
}

impl SyncGears {
    /// Transverse contact ratio (ISO 21771 geometry):
    /// external: [sqrt(ra1^2 - rb1^2) + sqrt(ra2^2 - rb2^2) - a sin(alpha)] / (pi m cos(alpha));
    /// internal: [sqrt(ra1^2 - rb1^2) - sqrt(ra2^2 - rb2^2) + a sin(alpha)] / (pi m cos(alpha)),
    /// ring tip radius r2 - m, centre distance r2 - r1.
    pub fn contact_ratio(&self) -> f64 {
        let (m, a) = (self.module, self.pressure_angle);
        let r1 = 0.5 * m * self.roller_teeth as f64;
        let r2 = 0.5 * m * self.mating_teeth as f64;
        let (rb1, rb2) = (r1 * a.cos(), r2 * a.cos());
        let pb = PI * m * a.cos();
        let s1 = ((r1 + m).powi(2) - rb1 * rb1).sqrt();
        if self.internal {
            let s2 = ((r2 - m).powi(2) - rb2 * rb2).sqrt();
            (s1 - s2 + (r2 - r1) * a.sin()) / pb
        } else {
            let s2 = ((r2 + m).powi(2) - rb2 * rb2).sqrt();
            (s1 + s2 - (r1 + r2) * a.sin()) / pb
        }
    }
}

/// Mesh stiffness as the single/double tooth-pair square wave the contact ratio sets: over
/// each mesh period the fraction eps - 1 has two pairs in contact (fmu-pack/doc/physics.md).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct MeshStiffness {
    /// Stiffness of one tooth pair \[N/m\].
    pub single_pair: f64,
    pub contact_ratio: f64,
}

/// The sharp square wave and its mean: the tests' reference for [`MeshStiffness::smooth`].
#[cfg(test)]
impl MeshStiffness {
    /// Stiffness at mesh phase `phase` (mesh periods; any real) \[N/m\].
    pub(crate) fn at(&self, phase: f64) -> f64 {
        let frac = phase - phase.floor();
        let pairs = self.contact_ratio.floor();
        let extra = self.contact_ratio - pairs;
        self.single_pair * if frac < extra { pairs + 1.0 } else { pairs }
    }

    /// Mean over a mesh period: eps times one pair \[N/m\].
    pub(crate) fn mean(&self) -> f64 {
        self.single_pair * self.contact_ratio
    }
}

impl MeshStiffness {
    /// The square wave with C1 cubic transitions of width `width` (mesh periods), and its
    /// derivative with respect to the phase: the roller-level dynamics derive the mesh force
    /// from the energy k(phase) f(x)^2 / 2, so the stiffness must be differentiable for the
    /// energy balance to close. Tends to [`MeshStiffness::at`] as the width goes to zero.
    pub fn smooth(&self, phase: f64, width: f64) -> (f64, f64) {
        let frac = phase - crate::roller_screw::exact::floor(phase);
        let pairs = crate::roller_screw::exact::floor(self.contact_ratio);
        let extra = self.contact_ratio - pairs;
        let w = width.min(0.5 * extra).min(0.5 * (1.0 - extra));
        if extra <= 0.0 || w <= 0.0 {
            return (self.single_pair * pairs.max(1.0), 0.0);
        }
        let sigma = |x: f64| pair_transition(x, w);
        let (a, da) = sigma(frac);
        let (b, db) = sigma(frac - extra);
        let (c, dc) = sigma(frac - 1.0);
        (
            self.single_pair * (pairs + a - b + c),
            self.single_pair * (da - db + dc),
        )
    }
}

/// The tooth-pair transition sigma(x) rising 0 -> 1 over [-w/2, w/2] (the ADAMS STEP cubic)
/// and its derivative: the mesh stiffness's single/double pair switch and the mesh errors'
/// pair weights.
#[inline(always)]
fn pair_transition(x: f64, w: f64) -> (f64, f64) {
    let z = (x + 0.5 * w) / w;
    if z <= 0.0 {
        (0.0, 0.0)
    } else if z >= 1.0 {
        (1.0, 0.0)
    } else {
        (z * z * (3.0 - 2.0 * z), 6.0 * z * (1.0 - z) / w)
    }
}

/// Backlash: f(x) = x - b (x > b), 0 (|x| <= b), x + b (x < -b); total backlash 2b
/// (Kahraman and Singh).
pub fn backlash(x: f64, half_backlash: f64) -> f64 {
    if x > half_backlash {
        x - half_backlash
    } else if x < -half_backlash {
        x + half_backlash
    } else {
        0.0
    }
}

/// Seed 000's meshing impact, F_max = v_m sqrt(b I1 I2 / ((I1 r_R^2 + I2 r_G^2) l)), in the
/// limit where the mating gear does not turn relative to the carrier's drive (I2 -> infinity):
/// F_max = v_m sqrt(b I1 / (r_R^2 l)) = v_m sqrt(b c' I1) / r_R with l = 1 / c' the compliance
/// per face width. `impact_velocity` v_m \[m/s\], `face_width` b \[m\], `tooth_stiffness` c' per
/// face width \[N/m^2\], `roller_inertia` I1 \[kg m^2\], `roller_base_radius` r_R \[m\].
pub(crate) fn impact_peak_force(
    impact_velocity: f64,
    face_width: f64,
    tooth_stiffness: f64,
    roller_inertia: f64,
    roller_base_radius: f64,
) -> f64 {
    impact_velocity * (face_width * tooth_stiffness * roller_inertia).sqrt() / roller_base_radius
}

/// The meshing-impact pulse at time `t` after a tooth pair engages: a half sine of height
/// `peak` \[N\] over `duration` \[s\], zero outside.
pub(crate) fn impact_pulse(peak: f64, duration: f64, t: f64) -> f64 {
    if t <= 0.0 || t >= duration {
        0.0
    } else {
        peak * (PI * t / duration).sin()
    }
}

/// The transmission-error excitation of a mesh from its gears' errors, added to the mesh
/// displacement on the line of action (fmu-pack/doc/physics.md, Gear accuracy): a profile
/// part, the first mesh harmonic A sin(2 pi phase), and a pitch part, the tooth pairs' errors
/// weighted by their share of the mesh stiffness. Each tooth of each gear sits off its place
/// by an alternating +-p (tooth i: +p for even i, -p for odd i; the single pitch deviation
/// 2 p, the worst case), pair n (engaging at phase n) meets roller tooth n mod z_R and mating
/// tooth (n + offset) mod z_M; with the contact ratio eps in [1, 2) pair n carries half the
/// mesh while it shares it (phase n to n + eps - 1), all of it alone, half again after pair
/// n + 1 engages, the steps smoothed as the stiffness's so that e is C1 in the phase.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct MeshErrors {
    /// Amplitude A of the profile part on the line of action \[m\].
    pub profile_amplitude: f64,
    /// Tooth place deviation p of the roller gear's teeth on the line of action \[m\].
    pub roller_pitch: f64,
    /// Tooth place deviation p of the mating gear's teeth on the line of action \[m\].
    pub mating_pitch: f64,
    /// Teeth of the roller gear and of the mating gear \[-\].
    pub roller_teeth: i64,
    /// Teeth of the mating gear \[-\].
    pub mating_teeth: i64,
}

impl MeshErrors {
    /// Error e of tooth pair n \[m\].
    fn pair(&self, n: i64, mating_offset: i64) -> f64 {
        let alt = |i: i64, z: i64| {
            if i.rem_euclid(z.max(1)) % 2 == 0 {
                1.0
            } else {
                -1.0
            }
        };
        self.roller_pitch * alt(n, self.roller_teeth)
            + self.mating_pitch * alt(n + mating_offset, self.mating_teeth)
    }

    /// e \[m\] and de/dphase \[m per mesh period\] at mesh phase `phase` (mesh periods), contact
    /// ratio `contact_ratio`, transitions `width` wide (mesh periods), for a roller whose pair 0
    /// meets the mating gear's tooth `mating_offset`.
    /// Inlined for its first test: the perfect gears' zeros cost no call (and no spilling of
    /// the caller's registers around one).
    #[inline(always)]
    pub fn at(&self, phase: f64, contact_ratio: f64, width: f64, mating_offset: i64) -> (f64, f64) {
        if self.profile_amplitude == 0.0 && self.roller_pitch == 0.0 && self.mating_pitch == 0.0 {
            // Perfect gears (grade 0, the default): no sine to evaluate (A sin, A cos would be
            // zeros; only their signs could differ, which no sum they enter can tell).
            return (0.0, 0.0);
        }
        self.at_imperfect(phase, contact_ratio, width, mating_offset)
    }

    /// [`MeshErrors::at`] for gears with errors.
    #[inline(never)]
    fn at_imperfect(
        &self,
        phase: f64,
        contact_ratio: f64,
        width: f64,
        mating_offset: i64,
    ) -> (f64, f64) {
        let (s, c) = (2.0 * PI * phase).sin_cos();
        let mut e = self.profile_amplitude * s;
        let mut de = 2.0 * PI * self.profile_amplitude * c;
        if self.roller_pitch == 0.0 && self.mating_pitch == 0.0 {
            return (e, de);
        }
        let extra = contact_ratio - crate::roller_screw::exact::floor(contact_ratio);
        let mut w = width.min(0.5 * extra).min(0.5 * (1.0 - extra));
        if w <= 0.0 {
            w = width.clamp(1e-6, 0.25);
        }
        // The stiffness's transitions, so that the errors switch with the pairs.
        let sigma = |x: f64| pair_transition(x, w);
        let base = crate::roller_screw::exact::floor(phase) as i64;
        for n in base - 2..=base + 1 {
            let x = phase - n as f64;
            // w_n = [s(x) + s(x - extra) - s(x - 1) - s(x - 1 - extra)] / 2; sum over n is 1.
            let parts = [
                (x, 0.5),
                (x - extra, 0.5),
                (x - 1.0, -0.5),
                (x - 1.0 - extra, -0.5),
            ];
            let (mut wn, mut dwn) = (0.0, 0.0);
            for (arg, f) in parts {
                let (v, d) = sigma(arg);
                wn += f * v;
                dwn += f * d;
            }
            if wn != 0.0 || dwn != 0.0 {
                let en = self.pair(n, mating_offset);
                e += en * wn;
                de += en * dwn;
            }
        }
        (e, de)
    }
}

/// What a stage's gear accuracy grade sets: both gears' ISO 1328-1:1995 tolerances, the
/// mesh's transmission-error excitation and seed 000's impact velocity.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GradeErrors {
    /// Tolerances of the roller gear (reference diameter m z_R) \[m\].
    pub roller: Option<GearTolerances>,
    /// Tolerances of the mating gear (screw gear or ring gear, m z_M) \[m\].
    pub mating: Option<GearTolerances>,
    /// The next flank's lead on the line of action that makes a pair engage early:
    /// (f_pt,R + f_pt,M) cos(alpha), the two base pitch deviations (f_pb ~ f_pt cos(alpha))
    /// adding in the worst case \[m\].
    pub engagement_lead: f64,
    /// Impact velocity v_m per unit mesh rate \[m/s per 1/s\] ([`SyncGears::early_engagement`]).
    pub impact_velocity_per_mesh_rate: f64,
    pub(crate) mesh: MeshErrors,
}

impl GradeErrors {
    /// From a stage design's `gear_accuracy_grade` (0 or a size outside ISO 1328-1: all zero;
    /// the bindings reject those with a message).
    pub fn of(s: &crate::roller_screw::design::StageDesign, internal: bool) -> GradeErrors {
        let q = s.gear_accuracy_grade;
        let roller =
            iso1328_tolerances(q, s.gear_module, s.gear_module * s.roller_gear_teeth as f64);
        let mating =
            iso1328_tolerances(q, s.gear_module, s.gear_module * s.mating_gear_teeth as f64);
        let (Some(r), Some(m)) = (roller, mating) else {
            return GradeErrors::default();
        };
        let cos_a = s.gear_pressure_angle.cos();
        let pair = SyncGears {
            module: s.gear_module,
            roller_teeth: s.roller_gear_teeth,
            mating_teeth: s.mating_gear_teeth,
            pressure_angle: s.gear_pressure_angle,
            internal,
        };
        let lead = (r.single_pitch + m.single_pitch) * cos_a;
        GradeErrors {
            roller,
            mating,
            engagement_lead: lead,
            impact_velocity_per_mesh_rate: pair.impact_velocity_per_mesh_rate(lead),
            mesh: MeshErrors {
                // Both profiles' total deviations in phase: peak to peak F_a,R + F_a,M.
                profile_amplitude: 0.5 * (r.profile + m.profile),
                // Alternating tooth places +-f_pt / 2 along the pitch circle, on the line of
                // action times cos(alpha).
                roller_pitch: 0.5 * r.single_pitch * cos_a,
                mating_pitch: 0.5 * m.single_pitch * cos_a,
                roller_teeth: s.roller_gear_teeth as i64,
                mating_teeth: s.mating_gear_teeth as i64,
            },
        }
    }
}

/// Tolerances of one gear from its ISO 1328-1:1995 flank tolerance grade \[m\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GearTolerances {
    /// Single pitch deviation f_pt (the limit of +-f_pt) \[m\].
    pub single_pitch: f64,
    /// Total profile deviation F_alpha \[m\].
    pub profile: f64,
}

/// ISO 1328-1:1995 range limits of the reference diameter d \[mm\] (upper limits inclusive).
const ISO1328_DIAMETERS_MM: [f64; 13] = [
    5.0, 20.0, 50.0, 125.0, 280.0, 560.0, 1000.0, 1600.0, 2500.0, 4000.0, 6000.0, 8000.0, 10000.0,
];
/// ISO 1328-1:1995 range limits of the module m \[mm\] (upper limits inclusive).
const ISO1328_MODULES_MM: [f64; 9] = [0.5, 2.0, 3.5, 6.0, 10.0, 16.0, 25.0, 40.0, 70.0];

/// Geometric mean of the ISO 1328-1:1995 range holding `x` (limits inclusive at the top, the
/// first range also at the bottom); None outside the standard's scope.
fn iso1328_range_mean(x: f64, limits: &[f64]) -> Option<f64> {
    let tol = 1e-9;
    if x.is_nan() || x < limits[0] * (1.0 - tol) {
        return None;
    }
    limits
        .windows(2)
        .find(|w| x <= w[1] * (1.0 + tol))
        .map(|w| (w[0] * w[1]).sqrt())
}

/// ISO 1328-1:1995's rounding of a tolerance \[um\]: above 10 um to whole micrometres, from 5 to
/// 10 um to 0.5 um, below 5 um to 0.1 um.
pub fn iso1328_round(um: f64) -> f64 {
    if um > 10.0 {
        um.round()
    } else if um >= 5.0 {
        (2.0 * um).round() / 2.0
    } else {
        (10.0 * um).round() / 10.0
    }
}

/// The grades ISO 1328-1:1995 defines besides 0 (which here means perfect gears).
pub const ISO1328_GRADES: std::ops::RangeInclusive<i32> = 1..=12;

/// Tolerances of a gear of flank tolerance grade `grade` (ISO 1328-1:1995, grades 1..12),
/// module `module` \[m\] and reference diameter `diameter` \[m\]: the grade-5 formulas
/// f_pt = 0.3 (m + 0.4 sqrt(d)) + 4 and F_alpha = 3.2 sqrt(m) + 0.22 sqrt(d) + 0.7 \[um, m and
/// d in mm, each the geometric mean of its range's limits\], times the step sqrt(2) per grade,
/// 2^((Q - 5) / 2), then rounded ([`iso1328_round`]). None for a grade or size outside the
/// standard (m 0.5 to 70 mm, d 5 to 10000 mm).
pub fn iso1328_tolerances(grade: i32, module: f64, diameter: f64) -> Option<GearTolerances> {
    if !ISO1328_GRADES.contains(&grade) {
        return None;
    }
    let m = iso1328_range_mean(module * 1e3, &ISO1328_MODULES_MM)?;
    let d = iso1328_range_mean(diameter * 1e3, &ISO1328_DIAMETERS_MM)?;
    let step = 2f64.powf(0.5 * (grade - 5) as f64);
    let fpt = (0.3 * (m + 0.4 * d.sqrt()) + 4.0) * step;
    let fa = (3.2 * m.sqrt() + 0.22 * d.sqrt() + 0.7) * step;
    Some(GearTolerances {
        single_pitch: iso1328_round(fpt) * 1e-6,
        profile: iso1328_round(fa) * 1e-6,
    })
}

/// Where and how fast a tooth pair engages early: the driven gear's tip corner meets the
/// driver's flank off the line of action because the driver's next flank runs ahead of its
/// ideal place by `lead` on the line of action (a base pitch deviation or a deflection).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EarlyEngagement {
    /// Impact velocity: the normal relative velocity of the two flanks at the first contact
    /// point \[m/s\] per unit mesh rate \[1/s\] (m).
    pub velocity: f64,
    /// The first contact point, in a frame with the roller gear's centre at the origin and the
    /// pitch point at (r_roller, 0) \[m\].
    pub point: [f64; 2],
    /// Centre of the driver and of the driven gear in that frame \[m\].
    pub driver_centre: [f64; 2],
    /// Centre of the driven gear \[m\].
    pub driven_centre: [f64; 2],
    /// Angular velocities of driver and driven gear per unit mesh rate \[rad\] (signed,
    /// counter-clockwise positive).
    pub driver_speed: f64,
    /// Driven gear \[rad\].
    pub driven_speed: f64,
    /// Time of the first contact before the ideal engagement, in mesh periods (negative).
    pub time: f64,
    /// Base radius of the driver \[m\].
    pub driver_base_radius: f64,
    /// The ideal engagement point on the line of action \[m\].
    pub ideal_point: [f64; 2],
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}
fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
fn rot(a: [f64; 2], phi: f64) -> [f64; 2] {
    let (s, c) = phi.sin_cos();
    [c * a[0] - s * a[1], s * a[0] + c * a[1]]
}
fn wrap(phi: f64) -> f64 {
    (phi + PI).rem_euclid(2.0 * PI) - PI
}

impl SyncGears {
    /// The meshing-in impact of rigid involute gears (the early engagement off the line of
    /// action: Li and Wang's meshing-in impact, fmu-pack/doc/physics.md): the driven gear's tip
    /// corner C, turning about its centre, meets the driver's flank advanced by `lead` at the
    /// first time t < 0 (t = 0 the ideal engagement A, where the driven tip circle crosses the
    /// line of action) with r_b,D [xi(C(t)) - xi(A) - omega_D t] = lead, xi the involute's
    /// angle coordinate (base tangent point's angle minus the unwound length over r_b,D); the
    /// impact velocity is the relative velocity normal to the flank there, for gears rolling
    /// on their pitch circles |omega_N - omega_D| h, h the distance of the pitch point from
    /// the flank normal through the contact point. `roller_drives`: the roller gear drives.
    /// Speeds per unit mesh rate: omega = 2 pi / z.
    pub fn early_engagement(&self, lead: f64, roller_drives: bool) -> EarlyEngagement {
        let (m, a) = (self.module, self.pressure_angle);
        let r1 = 0.5 * m * self.roller_teeth as f64;
        let r2 = 0.5 * m * self.mating_teeth as f64;
        let (c_r, c_m, ra_r, ra_m) = if self.internal {
            ([0.0, 0.0], [-(r2 - r1), 0.0], r1 + m, r2 - m)
        } else {
            ([0.0, 0.0], [r1 + r2, 0.0], r1 + m, r2 + m)
        };
        let p = [r1, 0.0];
        let u = [-a.sin(), a.cos()];
        let (c_d, c_n, rb_d, ra_n, z_d) = if roller_drives {
            (c_r, c_m, r1 * a.cos(), ra_m, self.roller_teeth)
        } else {
            (c_m, c_r, r2 * a.cos(), ra_r, self.mating_teeth)
        };
        // A: the driven tip circle on the line of action P + s u, the crossing nearest P.
        let w = sub(p, c_n);
        let (bq, cq) = (dot(w, u), dot(w, w) - ra_n * ra_n);
        let root = (bq * bq - cq).max(0.0).sqrt();
        let s = [-bq - root, -bq + root]
            .into_iter()
            .min_by(|x, y| x.abs().total_cmp(&y.abs()))
            .unwrap_or(0.0);
        let a_pt = [p[0] + s * u[0], p[1] + s * u[1]];
        // The contact moves from A through P: the driver's sense of turning.
        let along = dot(rot(sub(a_pt, c_d), 0.5 * PI), sub(p, a_pt));
        let omega_d = 2.0 * PI / z_d as f64 * if along >= 0.0 { 1.0 } else { -1.0 };
        let omega_n = omega_d * (p[0] - c_d[0]) / (p[0] - c_n[0]);
        // Base tangent point of A (the foot from the driver's centre on the line of action)
        // and the side of it the involute unwinds to.
        let t_a = {
            let v = sub(p, c_d);
            let k = dot(v, u);
            [p[0] - k * u[0], p[1] - k * u[1]]
        };
        let side = dot(rot(sub(t_a, c_d), 0.5 * PI), sub(a_pt, t_a));
        // Tangent point of a point X: its radius turned by chi acos(r_b / |X|), the sign chi
        // that gives T_A at X = A.
        let chi = {
            let v = sub(a_pt, c_d);
            let beta = (rb_d / v_norm(v)).min(1.0).acos();
            let ta = sub(t_a, c_d);
            if dot(rot(v, beta), ta) >= dot(rot(v, -beta), ta) {
                1.0
            } else {
                -1.0
            }
        };
        let sigma = if side > 0.0 { -1.0 } else { 1.0 };
        let xi = |x: [f64; 2]| -> f64 {
            let v = sub(x, c_d);
            let r = v_norm(v);
            let beta = (rb_d / r).min(1.0).acos();
            let t = rot(v, chi * beta);
            let l = (r * r - rb_d * rb_d).max(0.0).sqrt();
            t[1].atan2(t[0]) - sigma * l / rb_d
        };
        let xi_a = xi(a_pt);
        let corner = |t: f64| -> [f64; 2] {
            let v = rot(sub(a_pt, c_n), omega_n * t);
            [c_n[0] + v[0], c_n[1] + v[1]]
        };
        let gap = |t: f64| rb_d * wrap(xi(corner(t)) - xi_a - omega_d * t);
        // Step back from A until the gap reaches the lead, then bisect.
        let dt = 1e-4;
        let mut hi = 0.0;
        let mut lo = -dt;
        while gap(lo).abs() < lead && lo > -1.0 {
            hi = lo;
            lo -= dt;
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if gap(mid).abs() < lead {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let t = 0.5 * (lo + hi);
        let x = corner(t);
        // Flank normal at X: the tangent from X to the driver's base circle.
        let v = sub(x, c_d);
        let beta = (rb_d / v_norm(v)).min(1.0).acos();
        let tx = rot(v, chi * beta);
        let tx = [
            c_d[0] + tx[0] * rb_d / v_norm(v),
            c_d[1] + tx[1] * rb_d / v_norm(v),
        ];
        let n = sub(x, tx);
        let n = [n[0] / v_norm(n), n[1] / v_norm(n)];
        let h = (sub(p, x)[0] * n[1] - sub(p, x)[1] * n[0]).abs();
        EarlyEngagement {
            velocity: (omega_n - omega_d).abs() * h,
            point: x,
            driver_centre: c_d,
            driven_centre: c_n,
            driver_speed: omega_d,
            driven_speed: omega_n,
            time: t,
            driver_base_radius: rb_d,
            ideal_point: a_pt,
        }
    }

    /// Seed 000's impact velocity per unit mesh rate \[m/s per 1/s = m\] for a lead of the next
    /// flank `lead` \[m\]: the larger of the two ways round (roller gear driving or driven).
    pub fn impact_velocity_per_mesh_rate(&self, lead: f64) -> f64 {
        if lead <= 0.0 {
            return 0.0;
        }
        [true, false]
            .map(|d| self.early_engagement(lead, d).velocity)
            .into_iter()
            .fold(0.0, f64::max)
    }
}

fn v_norm(v: [f64; 2]) -> f64 {
    dot(v, v).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn contact_ratios_of_the_seed_designs() {
        let inv = SyncGears {
            module: 0.5e-3,
            roller_teeth: 15,
            mating_teeth: 45,
            pressure_angle: 20f64.to_radians(),
            internal: false,
        };
        let std_ = SyncGears {
            module: 0.5e-3,
            roller_teeth: 20,
            mating_teeth: 90,
            pressure_angle: 20f64.to_radians(),
            internal: true,
        };
        let (ei, es) = (inv.contact_ratio(), std_.contact_ratio());
        // Standard 20 deg gears: 1.2 to 2; an internal mesh overlaps longer than an external one
        // of similar size.
        assert!(ei > 1.2 && ei < 2.0, "{ei}");
        assert!(es > 1.2 && es < 2.0, "{es}");
        // Rack limit check: two large equal external gears approach the rack value ~1.9 at 20 deg.
        let big = SyncGears {
            module: 1e-3,
            roller_teeth: 2000,
            mating_teeth: 2000,
            pressure_angle: 20f64.to_radians(),
            internal: false,
        };
        let rack = 2.0 * (1.0 / 20f64.to_radians().sin()) / (PI * 20f64.to_radians().cos());
        assert_relative_eq!(big.contact_ratio(), rack, max_relative = 0.02);
    }

    #[test]
    fn mesh_stiffness_square_wave_averages_to_eps_pairs() {
        let k = MeshStiffness {
            single_pair: 1.0,
            contact_ratio: 1.6,
        };
        assert_eq!(k.at(0.1), 2.0);
        assert_eq!(k.at(0.7), 1.0);
        assert_eq!(k.at(-0.7), 2.0); // phase 0.3
        let n = 100_000;
        let mean = (0..n)
            .map(|i| k.at((i as f64 + 0.5) / n as f64))
            .sum::<f64>()
            / n as f64;
        assert_relative_eq!(mean, k.mean(), max_relative = 1e-4);
    }

    #[test]
    fn backlash_and_impact() {
        assert_eq!(backlash(0.5, 1.0), 0.0);
        assert_eq!(backlash(1.5, 1.0), 0.5);
        assert_eq!(backlash(-1.5, 1.0), -0.5);
        // Seed 000's two-inertia formula, effective mass I_R I_G / (I_G r_R^2 + I_R r_G^2) of
        // roller R and mating gear G, tends to ours as the mating gear's inertia grows.
        let (v, b, c, i_r, r_r, r_g) = (0.01, 3e-3, 14e9, 1e-7, 3.75e-3, 11.25e-3);
        let f = impact_peak_force(v, b, c, i_r, r_r);
        let seed = |i_g: f64| v * (b * c * i_r * i_g / (i_g * r_r * r_r + i_r * r_g * r_g)).sqrt();
        assert!(
            (seed(1e-6) / f - 1.0).abs() > 0.1,
            "a light mating gear lowers the peak"
        );
        assert_relative_eq!(seed(1e6), f, max_relative = 1e-9);
        assert_relative_eq!(
            impact_peak_force(2.0 * v, b, c, i_r, r_r),
            2.0 * f,
            max_relative = 1e-12
        );
        assert_eq!(impact_pulse(f, 1e-4, 2e-4), 0.0);
        assert_relative_eq!(impact_pulse(f, 1e-4, 0.5e-4), f, max_relative = 1e-12);
    }

    /// ISO 1328-1:1995 Tables 1 (+-f_pt) and 2 (F_alpha), grades 0 to 12, for 5 <= d <= 20 mm
    /// and 20 < d <= 50 mm at 0.5 <= m <= 2 mm \[um\], as printed in the standard (quoted from
    /// the printed tables: no public copy was found to check them against).
    #[test]
    fn iso1328_formulas_reproduce_the_printed_tables() {
        let fpt_5_20 = [
            0.8, 1.2, 1.7, 2.3, 3.3, 4.7, 6.5, 9.5, 13.0, 19.0, 26.0, 37.0, 53.0,
        ];
        let fpt_20_50 = [
            0.9, 1.2, 1.8, 2.5, 3.5, 5.0, 7.0, 10.0, 14.0, 20.0, 28.0, 40.0, 56.0,
        ];
        let fa_5_20 = [
            0.8, 1.1, 1.6, 2.3, 3.2, 4.6, 6.5, 9.0, 13.0, 18.0, 26.0, 37.0, 52.0,
        ];
        let fa_20_50 = [
            0.9, 1.3, 1.8, 2.6, 3.6, 5.0, 7.5, 10.0, 15.0, 21.0, 29.0, 41.0, 58.0,
        ];
        for q in 1..=12 {
            let i = q as usize;
            // Both gears of the inverted design: d 7.5 and 22.5 mm at m 0.5 mm; the standard
            // design's ring gear d 45 mm and a 1.5 mm module in the same ranges.
            for (m, d, fpt, fa) in [
                (0.5e-3, 7.5e-3, fpt_5_20[i], fa_5_20[i]),
                (1.5e-3, 20e-3, fpt_5_20[i], fa_5_20[i]),
                (0.5e-3, 22.5e-3, fpt_20_50[i], fa_20_50[i]),
                (2e-3, 45e-3, fpt_20_50[i], fa_20_50[i]),
            ] {
                let t = iso1328_tolerances(q, m, d).unwrap();
                assert_relative_eq!(t.single_pitch * 1e6, fpt, max_relative = 1e-9);
                assert_relative_eq!(t.profile * 1e6, fa, max_relative = 1e-9);
            }
        }
        // Outside the standard: grade 0 (here: perfect gears) and 13, m below 0.5 mm, d
        // below 5 mm.
        assert!(iso1328_tolerances(0, 0.5e-3, 10e-3).is_none());
        assert!(iso1328_tolerances(13, 0.5e-3, 10e-3).is_none());
        assert!(iso1328_tolerances(5, 0.4e-3, 10e-3).is_none());
        assert!(iso1328_tolerances(5, 0.5e-3, 4e-3).is_none());
        // The next range up: d 50 to 125 mm, m 2 to 3.5 mm.
        let t = iso1328_tolerances(5, 3e-3, 100e-3).unwrap();
        let (m, d) = ((2.0f64 * 3.5).sqrt(), (50.0f64 * 125.0).sqrt());
        assert_relative_eq!(
            t.single_pitch * 1e6,
            iso1328_round(0.3 * (m + 0.4 * d.sqrt()) + 4.0)
        );
    }

    /// The impact velocity of the closed formula |omega_N - omega_D| h against the relative
    /// velocity of the driven tip corner and the driver's material point at the contact point,
    /// both differenced in time from their rotated positions, projected on the normal of the
    /// driver's flank taken from an explicitly drawn involute (not the tangent construction of
    /// the formula); and the contact point lies on the driven tip circle and on the driver's
    /// drawn involute advanced by the lead.
    #[test]
    fn early_engagement_velocity_by_differenced_positions() {
        for internal in [false, true] {
            let pair = SyncGears {
                module: 0.5e-3,
                roller_teeth: if internal { 20 } else { 15 },
                mating_teeth: if internal { 90 } else { 45 },
                pressure_angle: 20f64.to_radians(),
                internal,
            };
            for roller_drives in [true, false] {
                for lead in [1e-6, 5e-6, 20e-6] {
                    let e = pair.early_engagement(lead, roller_drives);
                    let (m, a) = (pair.module, pair.pressure_angle);
                    let r1 = 0.5 * m * pair.roller_teeth as f64;
                    let r2 = 0.5 * m * pair.mating_teeth as f64;
                    let ra_n = match (roller_drives, internal) {
                        (true, false) => r2 + m,
                        (true, true) => r2 - m,
                        (false, _) => r1 + m,
                    };
                    let x = e.point;
                    let dn = sub(x, e.driven_centre);
                    assert_relative_eq!(v_norm(dn), ra_n, max_relative = 1e-9);
                    // The driver's involute through A at t = 0, drawn as a polyline of both
                    // hands; the one passing through A with its normal on the line of action.
                    let rb = e.driver_base_radius;
                    let cd = e.driver_centre;
                    let draw = |hand: f64, theta0: f64, th: f64| -> [f64; 2] {
                        // x = rb (cos(th0 + h th) + th sin(th0 + h th), ...) unwound by th.
                        let ang = theta0 + hand * th;
                        [
                            cd[0] + rb * (ang.cos() + th * hand * ang.sin()),
                            cd[1] + rb * (ang.sin() - th * hand * ang.cos()),
                        ]
                    };
                    // Fit theta0 of each hand so that the involute passes through A.
                    let ia = e.ideal_point;
                    let ra = v_norm(sub(ia, cd));
                    let th_a = ((ra / rb).powi(2) - 1.0).sqrt();
                    let pol_a = sub(ia, cd)[1].atan2(sub(ia, cd)[0]);
                    let mut best = (f64::MAX, 0.0, 0.0);
                    for hand in [1.0, -1.0] {
                        let pa0 = draw(hand, 0.0, th_a);
                        let th0 = pol_a - sub(pa0, cd)[1].atan2(sub(pa0, cd)[0]);
                        // Tangent of the drawn involute at A against the line of action
                        // (the normal of the involute is the line of action).
                        let h = 1e-7;
                        let d = sub(draw(hand, th0, th_a + h), draw(hand, th0, th_a - h));
                        let loa = [-a.sin(), a.cos()];
                        let c = dot(d, loa).abs() / v_norm(d);
                        if c < best.0 {
                            best = (c, hand, th0);
                        }
                    }
                    let (_, hand, th0) = best;
                    // At the contact time the flank, turned by omega_D t and advanced by the
                    // lead (lead / rb more turning), passes through the contact point.
                    let turn = e.driver_speed * e.time;
                    let flank = |th: f64, extra: f64| -> [f64; 2] {
                        let p = sub(draw(hand, th0, th), cd);
                        let q = rot(p, turn + extra);
                        [cd[0] + q[0], cd[1] + q[1]]
                    };
                    // Closest point of the drawn flank to X, both advance signs; keep the one
                    // that passes through X.
                    let closest = |extra: f64| -> (f64, f64, f64) {
                        let (mut lo, mut hi) = (0.0, 3.0 * th_a + 0.5);
                        for _ in 0..200 {
                            let m1 = lo + (hi - lo) / 3.0;
                            let m2 = hi - (hi - lo) / 3.0;
                            if v_norm(sub(flank(m1, extra), x)) < v_norm(sub(flank(m2, extra), x)) {
                                hi = m2;
                            } else {
                                lo = m1;
                            }
                        }
                        let th = 0.5 * (lo + hi);
                        (v_norm(sub(flank(th, extra), x)), th, extra)
                    };
                    let (dist, th, extra) = [lead / rb, -lead / rb]
                        .map(closest)
                        .into_iter()
                        .min_by(|p, q| p.0.total_cmp(&q.0))
                        .unwrap();
                    assert!(dist < 1e-3 * lead, "contact off the flank by {dist} m");
                    let tang = sub(flank(th + 1e-6, extra), flank(th - 1e-6, extra));
                    let n = [-tang[1] / v_norm(tang), tang[0] / v_norm(tang)];
                    // Positions differenced in time: the driven corner and the driver's
                    // material point at X.
                    let dt = 1e-7;
                    let corner = |t: f64| {
                        let q = rot(sub(x, e.driven_centre), e.driven_speed * t);
                        [e.driven_centre[0] + q[0], e.driven_centre[1] + q[1]]
                    };
                    let driver = |t: f64| {
                        let q = rot(sub(x, cd), e.driver_speed * t);
                        [cd[0] + q[0], cd[1] + q[1]]
                    };
                    let rel = [
                        (corner(dt)[0] - corner(-dt)[0] - driver(dt)[0] + driver(-dt)[0])
                            / (2.0 * dt),
                        (corner(dt)[1] - corner(-dt)[1] - driver(dt)[1] + driver(-dt)[1])
                            / (2.0 * dt),
                    ];
                    let v = dot(rel, n).abs();
                    assert_relative_eq!(e.velocity, v, max_relative = 1e-5);
                    assert!(e.time < 0.0 && e.velocity > 0.0);
                    println!(
                        "internal {internal} roller drives {roller_drives} lead {lead:e}: \
                         v = {:.4e} m per mesh rate (differenced {v:.4e}), t = {:.4} mesh periods",
                        e.velocity, e.time
                    );
                }
            }
        }
        // v grows with the lead, less than in proportion: the corner's path touches the flank
        // at A (conjugate action: no normal relative velocity on the line of action).
        let pair = SyncGears {
            module: 0.5e-3,
            roller_teeth: 15,
            mating_teeth: 45,
            pressure_angle: 20f64.to_radians(),
            internal: false,
        };
        let r = pair.impact_velocity_per_mesh_rate(4e-6) / pair.impact_velocity_per_mesh_rate(1e-6);
        assert!(r > 1.2 && r < 2.5, "{r}");
        assert_eq!(pair.impact_velocity_per_mesh_rate(0.0), 0.0);
    }

    /// The mesh error: the weights of the pairs sum to one (a constant pair error passes
    /// unchanged), the single-pair stretch carries that pair's error, the shared stretch the
    /// mean of the two, and de/dphase is the derivative of e (central differences).
    #[test]
    fn mesh_errors_share_the_pairs_and_differentiate() {
        let eps = 1.6;
        let only_roller = MeshErrors {
            profile_amplitude: 0.0,
            roller_pitch: 1e-6,
            mating_pitch: 0.0,
            roller_teeth: 15,
            mating_teeth: 45,
        };
        // Pair 4 (even tooth: +p) alone at phase 4.8; pairs 3 (-p) and 4 share at 4.3.
        assert_relative_eq!(
            only_roller.at(4.8, eps, 0.05, 0).0,
            1e-6,
            max_relative = 1e-12
        );
        assert!(only_roller.at(4.3, eps, 0.05, 0).0.abs() < 1e-18);
        assert_relative_eq!(
            only_roller.at(5.8, eps, 0.05, 0).0,
            -1e-6,
            max_relative = 1e-12
        );
        // Same sign patterns on both gears (offset 0): they add.
        let both = MeshErrors {
            mating_pitch: 2e-6,
            ..only_roller
        };
        assert_relative_eq!(both.at(4.8, eps, 0.05, 0).0, 3e-6, max_relative = 1e-12);
        assert_relative_eq!(both.at(4.8, eps, 0.05, 1).0, -1e-6, max_relative = 1e-12);
        let all = MeshErrors {
            profile_amplitude: 0.7e-6,
            ..both
        };
        for i in 0..4000 {
            let ph = -3.0 + i as f64 * 0.00517;
            let h = 1e-6;
            let (_, de) = all.at(ph, eps, 0.05, 3);
            let num = (all.at(ph + h, eps, 0.05, 3).0 - all.at(ph - h, eps, 0.05, 3).0) / (2.0 * h);
            assert!(
                (de - num).abs() < 1e-4 * 1e-6 * 100.0,
                "phase {ph}: {de} vs {num}"
            );
        }
    }
}
