//! The synchronizing gear pair: contact ratio, time-varying mesh stiffness, backlash,
//! meshing impact (seed 000), and the non-dimensional gear-pair oscillator of Kahraman and
//! Singh (Non-linear dynamics of a spur gear pair, J. Sound Vib. 142, 1990) for the nonlinear
//! vibration studies (tested here; for a coming gear-pair FMU).

use crate::integrator::{Nominal, OdeSystem};
use std::f64::consts::PI;

/// A spur pair of module m and standard proportions (addendum m) at pressure angle alpha.
/// `internal`: the roller gear meshes inside a ring gear (standard PRSM) instead of on an
/// external gear (the inverted PRSM's screw gear).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GearPair {
    /// Module m [m].
    pub module: f64,
    /// Teeth of the roller gear z_1 [-].
    pub roller_teeth: i32,
    /// Teeth of the mating gear z_2 (ring gear or screw gear) [-].
    pub mating_teeth: i32,
    /// Pressure angle alpha [rad].
    pub pressure_angle: f64,
    /// true: the roller gear meshes inside a ring gear; false: on an external gear.
    pub internal: bool,
}

impl GearPair {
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
    /// Stiffness of one tooth pair [N/m].
    pub single_pair: f64,
    pub contact_ratio: f64,
}

/// The sharp square wave and its mean: the tests' reference for [`MeshStiffness::smooth`].
#[cfg(test)]
impl MeshStiffness {
    /// Stiffness at mesh phase `phase` (mesh periods; any real) [N/m].
    pub(crate) fn at(&self, phase: f64) -> f64 {
        let frac = phase - phase.floor();
        let pairs = self.contact_ratio.floor();
        let extra = self.contact_ratio - pairs;
        self.single_pair * if frac < extra { pairs + 1.0 } else { pairs }
    }

    /// Mean over a mesh period: eps times one pair [N/m].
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
        let frac = phase - phase.floor();
        let pairs = self.contact_ratio.floor();
        let extra = self.contact_ratio - pairs;
        let w = width.min(0.5 * extra).min(0.5 * (1.0 - extra));
        if extra <= 0.0 || w <= 0.0 {
            return (self.single_pair * pairs.max(1.0), 0.0);
        }
        // sigma rises 0 -> 1 over [-w/2, w/2] (ADAMS STEP).
        let sigma = |x: f64| -> (f64, f64) {
            let z = (x + 0.5 * w) / w;
            if z <= 0.0 {
                (0.0, 0.0)
            } else if z >= 1.0 {
                (1.0, 0.0)
            } else {
                (z * z * (3.0 - 2.0 * z), 6.0 * z * (1.0 - z) / w)
            }
        };
        let (a, da) = sigma(frac);
        let (b, db) = sigma(frac - extra);
        let (c, dc) = sigma(frac - 1.0);
        (
            self.single_pair * (pairs + a - b + c),
            self.single_pair * (da - db + dc),
        )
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
/// per face width. `impact_velocity` v_m [m/s], `face_width` b [m], `tooth_stiffness` c' per
/// face width [N/m^2], `roller_inertia` I1 [kg m^2], `roller_base_radius` r_R [m].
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
/// `peak` [N] over `duration` [s], zero outside.
pub(crate) fn impact_pulse(peak: f64, duration: f64, t: f64) -> f64 {
    if t <= 0.0 || t >= duration {
        0.0
    } else {
        peak * (PI * t / duration).sin()
    }
}

/// Kahraman and Singh's non-dimensional gear pair:
/// x'' + 2 zeta x' + k(tau) f(x) = F_m + F_h Omega^2 cos(Omega tau), x in half-backlashes,
/// k(tau) = 1 + eps cos(Omega tau), f the unit backlash function.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Oscillator {
    /// Damping ratio zeta [-].
    pub zeta: f64,
    /// Relative amplitude eps of the mesh stiffness variation [-].
    pub stiffness_variation: f64,
    /// Mean force F_m (non-dimensional) [-].
    pub mean_force: f64,
    /// Amplitude F_h of the alternating excitation (non-dimensional) [-].
    pub alternating_force: f64,
    /// Excitation frequency Omega, per unit of the natural frequency [-].
    pub frequency: f64,
}

impl OdeSystem for Oscillator {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, tau: f64, y: &[f64], dy: &mut [f64]) {
        let w = self.frequency;
        let k = 1.0 + self.stiffness_variation * (w * tau).cos();
        dy[0] = y[1];
        dy[1] = self.mean_force + self.alternating_force * w * w * (w * tau).cos()
            - 2.0 * self.zeta * y[1]
            - k * backlash(y[0], 1.0);
    }
}

impl Nominal for Oscillator {
    fn nominal(&self, _i: usize) -> f64 {
        1.0
    }
}

/// Impact regime of a steady response (Kahraman and Singh): no impact (x > 1 always), single-sided
/// (x dips below 1, never below -1), double-sided (x < -1 occurs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Regime {
    /// No impact: x > 1 throughout, the teeth stay in contact.
    NoImpact,
    /// Single-sided impact: x dips below 1 (contact lost), never below -1.
    SingleSided,
    /// Double-sided impact: x < -1 occurs (the back flanks hit).
    DoubleSided,
}

/// Impact regime of a steady response from its smallest displacement `min_x` [half-backlashes].
pub fn regime(min_x: f64) -> Regime {
    if min_x > 1.0 {
        Regime::NoImpact
    } else if min_x >= -1.0 {
        Regime::SingleSided
    } else {
        Regime::DoubleSided
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::{Dopri5, Tolerance};
    use approx::assert_relative_eq;

    #[test]
    fn contact_ratios_of_the_seed_designs() {
        let inv = GearPair {
            module: 0.5e-3,
            roller_teeth: 15,
            mating_teeth: 45,
            pressure_angle: 20f64.to_radians(),
            internal: false,
        };
        let std_ = GearPair {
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
        let big = GearPair {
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

    fn min_after_transient(osc: Oscillator) -> f64 {
        let mut y = [osc.mean_force + 1.0, 0.0];
        let period = 2.0 * PI / osc.frequency;
        let mut d = Dopri5::default();
        let tol = Tolerance {
            relative: 1e-9,
            max_step: period / 20.0,
            ..Default::default()
        };
        let mut t = 0.0;
        let mut min = f64::MAX;
        for k in 0..400 {
            let t1 = (k + 1) as f64 * period / 8.0;
            d.advance(&osc, t, t1, &mut y, tol).unwrap();
            t = t1;
            if k >= 320 {
                min = min.min(y[0]);
            }
        }
        min
    }

    #[test]
    fn oscillator_shows_the_three_impact_regimes() {
        let base = Oscillator {
            zeta: 0.05,
            stiffness_variation: 0.2,
            mean_force: 0.1,
            alternating_force: 0.0,
            frequency: 0.5,
        };
        // Static: settles at x = 1 + F_m / (1 + eps cos) ~ 1.1 > 1: no impact.
        assert_eq!(regime(min_after_transient(base)), Regime::NoImpact);
        // Growing alternating excitation near resonance: contact loss, then back-side impacts.
        let single = Oscillator {
            alternating_force: 0.1,
            frequency: 0.9,
            ..base
        };
        let double = Oscillator {
            alternating_force: 1.0,
            frequency: 0.9,
            ..base
        };
        let (m1, m2) = (min_after_transient(single), min_after_transient(double));
        assert_ne!(regime(m1), Regime::NoImpact, "min {m1}");
        assert_eq!(regime(m2), Regime::DoubleSided, "min {m2}");
    }
}
