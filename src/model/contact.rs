//! Penalty contact and velocity-dependent friction of seeds 001/002 (RecurDyn) with the
//! ADAMS STEP interpolation (physics.md, Penalty contact and friction). For the contact
//! pairs of the dynamic model: nut-roller and screw-roller threads, screw-roller gears,
//! roller journal-cage hole, cage face-washer.

use super::ramp::step;

/// f_n = k d^m1 + c (d'/|d'|) |d'|^m2 d^m3 for penetration d > 0, never pulling
/// (physics.md; seed 001 Table 2). SI units: k [N/m^m1], c [N (s/m)^m2 / m^m3].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Penalty {
    pub stiffness: f64,
    pub damping: f64,
    pub m1: f64,
    pub m2: f64,
    pub m3: f64,
}

impl Penalty {
    /// Seed 001 Table 2 in SI: k = 1e5 N/mm with m1 = 2 is 1e5 N/mm^2 = 1e11 N/m^2;
    /// c = 10 N/(m/s) with m2 = 1, m3 = 2 (the damping term then scales with d^2).
    pub fn seed001() -> Penalty {
        Penalty {
            stiffness: 1e5 * 1e6,
            damping: 10.0,
            m1: 2.0,
            m2: 1.0,
            m3: 2.0,
        }
    }

    /// Normal force at penetration `d` [m] and penetration rate `d_rate` [m/s].
    pub fn force(&self, d: f64, d_rate: f64) -> f64 {
        if d <= 0.0 {
            return 0.0;
        }
        let elastic = self.stiffness * d.powf(self.m1);
        let damping = self.damping * d_rate.signum() * d_rate.abs().powf(self.m2) * d.powf(self.m3);
        (elastic + damping).max(0.0)
    }
}

/// Velocity-dependent friction coefficient between static and dynamic values (seed 001
/// Table 2: mu_s 0.15, mu_d 0.10, v_s 1 mm/s, v_d 1.5 mm/s), in the ADAMS form of
/// physics.md (RecurDyn's exact interpolation is not published):
/// |v| > v_d: mu_d; v_s <= |v| <= v_d: STEP(|v|, v_s, mu_s, v_d, mu_d);
/// |v| < v_s: STEP(v, -v_s, -mu_s, v_s, mu_s), which passes through zero at v = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction {
    pub static_coefficient: f64,
    pub dynamic_coefficient: f64,
    pub static_velocity: f64,
    pub dynamic_velocity: f64,
}

impl Friction {
    pub fn seed001() -> Friction {
        Friction {
            static_coefficient: 0.15,
            dynamic_coefficient: 0.10,
            static_velocity: 1e-3,
            dynamic_velocity: 1.5e-3,
        }
    }

    /// Signed coefficient for slip velocity `v`: the friction force on the body whose slip is
    /// `v` is -coefficient(v) |N|.
    pub fn coefficient(&self, v: f64) -> f64 {
        let (ms, md, vs, vd) = (
            self.static_coefficient,
            self.dynamic_coefficient,
            self.static_velocity,
            self.dynamic_velocity,
        );
        let a = v.abs();
        if a > vd {
            md * v.signum()
        } else if a >= vs {
            step(a, vs, ms, vd, md) * v.signum()
        } else {
            step(v, -vs, -ms, vs, ms)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn penalty_law() {
        let p = Penalty::seed001();
        assert_eq!(p.force(-1e-6, 1.0), 0.0);
        // 10 um with no rate: 1e5 N/mm^2 * (0.01 mm)^2 = 10 N.
        assert_relative_eq!(p.force(10e-6, 0.0), 10.0, max_relative = 1e-12);
        // Approaching adds force, separating subtracts it, and it never pulls.
        assert!(p.force(10e-6, 0.1) > 10.0 && p.force(10e-6, -0.1) < 10.0);
        assert!(p.force(1e-9, -1e6) >= 0.0);
        // Continuous at first touch (m3 > 1 removes the sticky pull at small penetration).
        assert!(p.force(1e-12, 10.0) < 1e-9);
    }

    #[test]
    fn friction_law_between_static_and_dynamic() {
        let f = Friction::seed001();
        assert_eq!(f.coefficient(0.0), 0.0);
        assert_relative_eq!(f.coefficient(1e-3), 0.15, max_relative = 1e-12);
        assert_relative_eq!(f.coefficient(-1e-3), -0.15, max_relative = 1e-12);
        assert_relative_eq!(f.coefficient(1.5e-3), 0.10, max_relative = 1e-12);
        assert_relative_eq!(f.coefficient(0.1), 0.10, max_relative = 1e-12);
        assert_relative_eq!(f.coefficient(-0.1), -0.10, max_relative = 1e-12);
        // Odd and continuous.
        for v in [-2e-3, -1.2e-3, -0.5e-3, 0.3e-3, 1.25e-3] {
            assert_relative_eq!(f.coefficient(-v), -f.coefficient(v), max_relative = 1e-12);
            let h = 1e-9;
            assert!((f.coefficient(v + h) - f.coefficient(v - h)).abs() < 1e-3);
        }
    }
}
