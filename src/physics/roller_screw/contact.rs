//! Penalty contact and velocity-dependent friction of seeds 001/002 (RecurDyn) with the
//! ADAMS STEP interpolation ([`crate::roller_screw::ramp::step`]), which the roller-level dynamics
//! ([`crate::roller_screw::rollers`]) use for the roller journal-cage hole and cage face-washer contacts;
//! and the thread contacts' creep law (LuGre form with seed 001's mu(v) as its sliding limit
//! and Kalker's rolling renewal). The threads' normal forces come from the elastic thread
//! model ([`crate::roller_screw::threads`]), the gears' from [`crate::roller_screw::gear`].

use crate::roller_screw::ramp::step;

/// f_n = k d^m1 + c (d'/|d'|) |d'|^m2 d^m3 for penetration d > 0, never pulling
/// (seed 001 Table 2). SI units: k \[N/m^m1\], c \[N (s/m)^m2 / m^m3\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Penalty {
    /// Contact stiffness k \[N/m^m1\].
    pub stiffness: f64,
    /// Damping coefficient c \[N (s/m)^m2 / m^m3\].
    pub damping: f64,
    /// Exponent m1 of the penetration in the elastic term \[-\].
    pub m1: f64,
    /// Exponent m2 of the penetration rate in the damping term \[-\].
    pub m2: f64,
    /// Exponent m3 of the penetration in the damping term \[-\].
    pub m3: f64,
}

#[cfg(test)]
impl Penalty {
    /// Seed 001 Table 2 in SI: k = 1e5 N/mm with m1 = 2 is 1e5 N/mm^2 = 1e11 N/m^2;
    /// c = 10 N/(m/s) with m2 = 1, m3 = 2 (the damping term then scales with d^2).
    /// The tests' contact law (the FMUs take theirs from parameters).
    pub(crate) fn seed001() -> Penalty {
        Penalty {
            stiffness: 1e5 * 1e6,
            damping: 10.0,
            m1: 2.0,
            m2: 1.0,
            m3: 2.0,
        }
    }

    /// Normal force at penetration `d` \[m\] and penetration rate `d_rate` \[m/s\].
    /// The law written out, the reference for [`penalty_energy`]'s force.
    fn force(&self, d: f64, d_rate: f64) -> f64 {
        if d <= 0.0 {
            return 0.0;
        }
        let elastic = self.stiffness * d.powf(self.m1);
        let damping = self.damping * d_rate.signum() * d_rate.abs().powf(self.m2) * d.powf(self.m3);
        (elastic + damping).max(0.0)
    }
}

/// Velocity-dependent friction coefficient between static and dynamic values (seed 001
/// Table 2: mu_s 0.15, mu_d 0.10, v_s 1 mm/s, v_d 1.5 mm/s), in the ADAMS STEP form
/// (RecurDyn's exact interpolation is not published):
/// |v| > v_d: mu_d; v_s <= |v| <= v_d: STEP(|v|, v_s, mu_s, v_d, mu_d);
/// |v| < v_s: STEP(v, -v_s, -mu_s, v_s, mu_s), which passes through zero at v = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction {
    /// Static friction coefficient mu_s \[-\].
    pub static_coefficient: f64,
    /// Dynamic friction coefficient mu_d \[-\].
    pub dynamic_coefficient: f64,
    /// Slip speed v_s at which the static coefficient is reached \[m/s\].
    pub static_velocity: f64,
    /// Slip speed v_d from which the dynamic coefficient holds \[m/s\].
    pub dynamic_velocity: f64,
}

#[cfg(test)]
impl Friction {
    /// Seed 001 Table 2's friction law in SI; the tests' law (the FMUs take theirs from
    /// parameters).
    pub(crate) fn seed001() -> Friction {
        Friction {
            static_coefficient: 0.15,
            dynamic_coefficient: 0.10,
            static_velocity: 1e-3,
            dynamic_velocity: 1.5e-3,
        }
    }
}

impl Friction {
    /// Signed coefficient for slip velocity `v`: the friction force on the body whose slip is
    /// `v` is -coefficient(v) |N|.
    pub(crate) fn coefficient(&self, v: f64) -> f64 {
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

/// Contact laws shared by all stages (seed 001/002 Table 2 defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Laws {
    /// Penalty law of the journal-cage hole and cage face-washer contacts.
    pub penalty: Penalty,
    /// Friction law of those contacts, and the sliding limit of the thread contacts' creep law.
    pub friction: Friction,
    /// Creep (presliding) displacement scale s0 of the thread contacts \[m\]: the stick
    /// stiffness is N / s0.
    pub creep_length: f64,
    /// Damping time of the creep spring \[s\].
    pub creep_damping: f64,
    /// Rolling length over which a rolling contact renews its surface and forgets its creep
    /// (about the contact width) \[m\].
    pub rolling_length: f64,
}

impl Laws {
    /// Sliding limit of the thread friction coefficient at slip speed a >= 0: mu_s up to v_s,
    /// ADAMS STEP to mu_d at v_d (seed 001 Table 2 form, as a magnitude).
    pub fn limit(&self, a: f64) -> f64 {
        let f = &self.friction;
        if a <= f.static_velocity {
            f.static_coefficient
        } else {
            step(
                a,
                f.static_velocity,
                f.static_coefficient,
                f.dynamic_velocity,
                f.dynamic_coefficient,
            )
        }
    }
}

/// Creep friction of a thread contact (LuGre form, Canudas de Wit et al. 1995, with
/// sigma0 = N / s0 and the sliding limit g = mu(|v|) N of seed 001's coefficients), with the
/// rolling renewal of a rolling contact (the surface passes through the contact in L / V_roll,
/// Kalker's creep: a steady creep force needs a steady creepage v / V_roll):
///   s' = v - [|v| / (mu(|v|) s0) + V_roll / L] s,   F = (N / s0) (s + tau s')
/// Steady sliding gives F = mu(|v|) N along v; at rest it is a spring of stiffness N / s0;
/// rolling at small slip gives F = (N L / (s0 V_roll)) v, linear in the creepage.
/// Returns the friction force components acting against the slip (on the roller: -F) and s'.
pub fn creep(
    laws: &Laws,
    normal: f64,
    s1: f64,
    s2: f64,
    v1: f64,
    v2: f64,
    rolling_speed: f64,
) -> (f64, f64, f64, f64) {
    let speed = norm2(v1, v2);
    let limit = laws.limit(speed);
    if limit <= 0.0 {
        // No friction: the creep state only decays.
        let r = rolling_speed / laws.rolling_length;
        return (0.0, 0.0, -r * s1, -r * s2);
    }
    let rate = speed / (limit * laws.creep_length) + rolling_speed / laws.rolling_length;
    let (sd1, sd2) = (v1 - rate * s1, v2 - rate * s2);
    let k = normal / laws.creep_length;
    (
        k * (s1 + laws.creep_damping * sd1),
        k * (s2 + laws.creep_damping * sd2),
        sd1,
        sd2,
    )
}

/// The creep law's steady state (s' = 0 in [`creep`]): s = v / rate, F = (N / s0) s along the
/// slip, so mu(|v|) N in steady sliding and (N L / (s0 V_roll)) v rolling at small slip.
/// Returns the force components against the slip (on the roller: -F); none without slip and
/// rolling.
pub fn creep_steady(laws: &Laws, normal: f64, v1: f64, v2: f64, rolling_speed: f64) -> (f64, f64) {
    let speed = norm2(v1, v2);
    let limit = laws.limit(speed);
    let rate = speed / (limit * laws.creep_length) + rolling_speed / laws.rolling_length;
    // False for NaN too.
    let resists = limit > 0.0 && rate > 0.0;
    if !resists {
        return (0.0, 0.0);
    }
    let k = normal / (laws.creep_length * rate);
    (k * v1, k * v2)
}

/// sqrt(a^2 + b^2) without libm's hypot, which is slow and guards against overflows these
/// magnitudes (forces, velocities, microns) never reach.
#[inline]
pub(crate) fn norm2(a: f64, b: f64) -> f64 {
    (a * a + b * b).sqrt()
}

/// Seed 001's penalty law at penetration p > 0 and rate: (force, elastic energy, damping force).
pub(crate) fn penalty_energy(law: &Penalty, p: f64, rate: f64) -> (f64, f64, f64) {
    // x^m, with the common integer exponents (seed 001: 2, 1, 2) without powf.
    let pow = |x: f64, m: f64| {
        if m == 2.0 {
            x * x
        } else if m == 1.0 {
            x
        } else {
            x.powf(m)
        }
    };
    let pm1 = pow(p, law.m1);
    let elastic = law.stiffness * pm1;
    let damping = law.damping * rate.signum() * pow(rate.abs(), law.m2) * pow(p, law.m3);
    let f = (elastic + damping).max(0.0);
    (f, law.stiffness * pm1 * p / (law.m1 + 1.0), f - elastic)
}

/// Sliding friction (seed 001's law in the ADAMS form, [`Friction`]) against the slip
/// (v1, v2) under normal force n: the force components opposing the slip.
pub fn sliding(f: &Friction, n: f64, v1: f64, v2: f64) -> (f64, f64) {
    let speed = norm2(v1, v2);
    if speed == 0.0 {
        return (0.0, 0.0);
    }
    let mu = f.coefficient(speed);
    (mu * n * v1 / speed, mu * n * v2 / speed)
}

/// The cube root of x, within 0.667 ulp (FreeBSD's s_cbrt.c, Bruce D. Evans, after Sun
/// Microsystems' fdlibm 1993): a first guess to 5 bits from the exponent bits divided by three
/// (with its bias B1), a polynomial to 23 bits (|1/cbrt(x) - p(x)| < 2^-23.5), rounded to 22
/// bits so that the square is exact, and one Newton step to 53 bits. For normal finite x;
/// zero, subnormal and non-finite arguments go to the library, whose correctly rounded cube
/// root costs about four times as much (the thread friction's contact radius takes one per
/// thread side and evaluation).
#[inline(always)]
pub(crate) fn cbrt(x: f64) -> f64 {
    const B1: u32 = 715_094_163;
    const P0: f64 = 1.87595182427177;
    const P1: f64 = -1.8849797954337717;
    const P2: f64 = 1.6214297201053545;
    const P3: f64 = -0.758397934778766;
    const P4: f64 = 0.14599619288661245;
    let bits = x.to_bits();
    let hx = (bits >> 32) as u32 & 0x7fff_ffff;
    if !(0x0010_0000..0x7ff0_0000).contains(&hx) {
        return x.cbrt();
    }
    let sign = bits & (1 << 63);
    let t = f64::from_bits(sign | (u64::from(hx / 3 + B1) << 32));
    let r = (t * t) * (t / x);
    let t = t * ((P0 + r * (P1 + r * P2)) + ((r * r) * r) * (P3 + r * P4));
    // Rounded away from zero to 22 bits: t * t is exact, and t is larger than the root.
    let t = f64::from_bits((t.to_bits() + 0x8000_0000) & 0xffff_ffff_c000_0000);
    let s = t * t;
    let r = x / s;
    let r = (r - t) / ((t + t) + r);
    t + t * r
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn laws() -> Laws {
        Laws {
            penalty: Penalty::seed001(),
            friction: Friction::seed001(),
            creep_length: 10e-6,
            creep_damping: 0.0,
            rolling_length: 0.5e-3,
        }
    }

    #[test]
    fn creep_law_sticks_slides_and_creeps() {
        let l = laws();
        let n = 1000.0;
        // At rest, a spring of stiffness N / s0.
        let (f1, f2, d1, d2) = creep(&l, n, 2e-6, -1e-6, 0.0, 0.0, 0.0);
        assert_relative_eq!(f1, n / 10e-6 * 2e-6, max_relative = 1e-12);
        assert_relative_eq!(f2, -n / 10e-6 * 1e-6, max_relative = 1e-12);
        assert_eq!((d1, d2), (0.0, 0.0));
        // Steady state s' = 0 at slip v and rolling speed V: F = mu N |v| / (|v| + mu s0 V / L),
        // mu N in pure sliding, (N L / (s0 V)) v at small slip while rolling (Kalker).
        for (v, roll) in [(0.1, 0.0), (0.1, 0.9), (1e-4, 0.9)] {
            let mu = l.limit(v);
            let rate = v / (mu * l.creep_length) + roll / l.rolling_length;
            let (f, _, d, _) = creep(&l, n, v / rate, 0.0, v, 0.0, roll);
            assert!(d.abs() < 1e-12 * v.max(1e-9) / rate + 1e-18, "{d}");
            let expected = mu * n * v / (v + mu * l.creep_length * roll / l.rolling_length);
            assert_relative_eq!(f, expected, max_relative = 1e-12);
        }
        assert_relative_eq!(l.limit(0.1), 0.10, max_relative = 1e-15);
        assert_relative_eq!(l.limit(0.5e-3), 0.15, max_relative = 1e-15);
        // No friction: nothing but decay of the creep state.
        let mut off = l;
        off.friction.static_coefficient = 0.0;
        off.friction.dynamic_coefficient = 0.0;
        let (f, _, d, _) = creep(&off, n, 1e-6, 0.0, 0.1, 0.0, 1.0);
        assert_eq!(f, 0.0);
        assert!(d < 0.0);
    }

    #[test]
    fn penalty_energy_is_the_integral_of_the_elastic_force() {
        let law = Penalty::seed001();
        let (f, e, damp) = penalty_energy(&law, 20e-6, 0.0);
        assert_relative_eq!(f, law.force(20e-6, 0.0), max_relative = 1e-12);
        assert_relative_eq!(
            e,
            law.stiffness * (20e-6f64).powi(3) / 3.0,
            max_relative = 1e-12
        );
        assert_eq!(damp, 0.0);
        let (f, _, damp) = penalty_energy(&law, 20e-6, 0.1);
        assert!(damp > 0.0 && (f - damp - law.stiffness * 4e-10).abs() < 1e-9);
    }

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

    #[test]
    fn cbrt_is_the_library_to_an_ulp() {
        let mut worst = 0.0f64;
        let mut x = 1e-300;
        while x < 1e300 {
            for y in [x, x * 1.000_000_3, x * 0.999_999_7, -x, 1.37 * x] {
                let (a, b) = (cbrt(y), y.cbrt());
                worst = worst.max((a - b).abs() / (b.abs() * f64::EPSILON));
            }
            x *= 1.013;
        }
        // The dense sweep of the contact's loads (N): a few decades either side.
        for i in 1..100_000 {
            let y = i as f64 * 0.173;
            let (a, b) = (cbrt(y), y.cbrt());
            worst = worst.max((a - b).abs() / (b.abs() * f64::EPSILON));
        }
        assert!(worst <= 1.0, "{worst} ulp");
        for y in [0.0, -0.0, 5e-324, -1e-310, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(cbrt(y).to_bits(), y.cbrt().to_bits(), "{y}");
        }
        assert!(cbrt(f64::NAN).is_nan());
    }
}
