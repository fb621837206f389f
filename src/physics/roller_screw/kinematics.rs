//! Rigid-body kinematics of the three mechanisms (no slip, no deformation).
//!
//! Sources: seeds 001/002 (inverted PRSM, Eqs. for omega_p, omega_r, v_sz), seed 003
//! (standard stage: omega_c, omega_R, v_N; two-stage superposition v_N2 = v_N1 + v_N22),
//! `fmu-pack/doc/physics.md` (Kinematics). Angles in rad, speeds in rad/s, lengths in m.

use std::f64::consts::PI;

/// Roller orbit and spin speeds of one stage at a given drive speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RollerSpeeds {
    /// Orbit (revolution) speed of the roller axes about the screw axis \[rad/s\].
    pub orbit: f64,
    /// Spin of the roller about its own axis relative to the carrier or cage \[rad/s\],
    /// positive for positive drive speed (the seeds' magnitude convention).
    pub spin: f64,
}

/// Standard PRSM, screw driven at `screw_speed`, nut not rotating (seed 003):
/// omega_c = omega_s d_s / (2 (d_s + d_r)),  omega_R = (d_s + 2 d_r) / d_r * omega_c.
pub fn standard_roller_speeds(
    screw_speed: f64,
    screw_pitch_diameter: f64,
    roller_pitch_diameter: f64,
) -> RollerSpeeds {
    let (ds, dr) = (screw_pitch_diameter, roller_pitch_diameter);
    let orbit = screw_speed * ds / (2.0 * (ds + dr));
    RollerSpeeds {
        orbit,
        spin: (ds + 2.0 * dr) / dr * orbit,
    }
}

/// Inverted PRSM, nut driven at `nut_speed`, screw not rotating (seeds 001/002, k_m = d_s/d_r):
/// omega_p = (k_m + 2) / (2 (k_m + 1)) omega_n,  omega_r = k_m (k_m + 2) / (2 (k_m + 1)) omega_n.
pub fn inverted_roller_speeds(
    nut_speed: f64,
    screw_pitch_diameter: f64,
    roller_pitch_diameter: f64,
) -> RollerSpeeds {
    let km = screw_pitch_diameter / roller_pitch_diameter;
    RollerSpeeds {
        orbit: (km + 2.0) / (2.0 * (km + 1.0)) * nut_speed,
        spin: km * (km + 2.0) / (2.0 * (km + 1.0)) * nut_speed,
    }
}

/// Lead: axial travel per revolution of the driven member, n P (seed 001 v_sz = omega_n n_n P / 2 pi;
/// seed 003 v_N = omega_s n_s P / 2 pi).
pub fn lead(starts: i32, pitch: f64) -> f64 {
    starts as f64 * pitch
}

/// Helix (lead) angle of a thread: lambda = atan(n P / (pi d)) (fmu-pack/doc/physics.md,
/// Kinematics).
pub fn helix_angle(starts: i32, pitch: f64, pitch_diameter: f64) -> f64 {
    (starts as f64 * pitch / (PI * pitch_diameter)).atan()
}

/// Nut pitch diameter from the assembly condition d_n = d_s + 2 d_r (fmu-pack/doc/physics.md).
pub fn nut_pitch_diameter(screw_pitch_diameter: f64, roller_pitch_diameter: f64) -> f64 {
    screw_pitch_diameter + 2.0 * roller_pitch_diameter
}

/// Whether `count` rollers fit on their orbit: neighbouring roller gear tip circles
/// (diameter d_r + 2 m) must not overlap on the orbit circle of diameter d_s + d_r.
pub fn rollers_fit(
    count: i32,
    screw_pitch_diameter: f64,
    roller_pitch_diameter: f64,
    gear_module: f64,
) -> bool {
    if count < 1 {
        return false;
    }
    if count == 1 {
        return true;
    }
    let chord = (screw_pitch_diameter + roller_pitch_diameter) * (PI / count as f64).sin();
    chord > roller_pitch_diameter + 2.0 * gear_module
}

/// Largest roller count that fits and spaces equally on a gear of `mating_teeth` teeth
/// (all rollers identical, equally spaced: mating_teeth divisible by the count). This is the
/// rule the defaults follow (the tests check the FMUs' default counts against it).
#[cfg(test)]
pub(crate) fn default_roller_count(
    screw_pitch_diameter: f64,
    roller_pitch_diameter: f64,
    gear_module: f64,
    mating_teeth: i32,
) -> i32 {
    (1..=40)
        .rev()
        .find(|&n| {
            rollers_fit(n, screw_pitch_diameter, roller_pitch_diameter, gear_module)
                && mating_teeth % n == 0
        })
        .unwrap_or(1)
}

/// Rates of change of the axial thread approaches of one roller. A thread flank at space
/// angle a of a member of lead L (signed by hand, right-hand positive) turned by theta lies
/// at z + L (a - theta) / (2 pi); the roller's
/// single-start flank at its inner (screw) and outer (nut) contacts both vary as
/// P (alpha - psi) / (2 pi) with its orbit alpha and absolute spin psi. So
///   u_s = z_S - z_r + [L_s (alpha - theta_S) - P (alpha - psi)] / (2 pi)   (screw side)
///   u_n = z_r - z_N + [P (alpha - psi) - L_n (alpha - theta_N)] / (2 pi)   (nut side)
/// and their rates for given speeds are returned (screw side, nut side) \[m/s\]. The thread
/// phases of the roller-level contacts (rollers/contacts.rs) follow this relation; its test
/// checks which thread hands the seeds' designs need.
#[cfg(test)]
pub(crate) struct ThreadRates {
    pub screw_side: f64,
    pub nut_side: f64,
}

#[cfg(test)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn thread_approach_rates(
    signed_screw_lead: f64,
    signed_nut_lead: f64,
    pitch: f64,
    screw_speed: f64,
    nut_speed: f64,
    orbit: f64,
    spin: f64,
    screw_axial: f64,
    roller_axial: f64,
    nut_axial: f64,
) -> ThreadRates {
    let tau = 2.0 * PI;
    ThreadRates {
        screw_side: screw_axial - roller_axial
            + (signed_screw_lead * (orbit - screw_speed) - pitch * (orbit - spin)) / tau,
        nut_side: roller_axial - nut_axial
            + (pitch * (orbit - spin) - signed_nut_lead * (orbit - nut_speed)) / tau,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn inverted_seed001_theoretical_column() {
        // Seed 001 Table 3 theoretical values at 1200 rpm: 78.50 rad/s, 235.50 rad/s, 89.95 mm/s
        // (the paper rounds; the exact values are 78.540, 235.619, 90.000).
        let wn = 1200.0 * 2.0 * PI / 60.0;
        let s = inverted_roller_speeds(wn, 22.5e-3, 7.5e-3);
        assert_relative_eq!(s.orbit, 0.625 * wn, max_relative = 1e-15);
        assert_relative_eq!(s.spin, 1.875 * wn, max_relative = 1e-15);
        assert_relative_eq!(s.orbit, 78.50, max_relative = 1e-3);
        assert_relative_eq!(s.spin, 235.50, max_relative = 1e-3);
        let v = wn * lead(3, 1.5e-3) / (2.0 * PI);
        assert_relative_eq!(v, 0.090, max_relative = 1e-14);
        assert_relative_eq!(v, 89.95e-3, max_relative = 1e-3);
    }

    #[test]
    fn two_stage_seed003_theoretical_column() {
        let ws = 800f64.to_radians();
        let s1 = standard_roller_speeds(ws, 99e-3, 33e-3);
        let s2 = standard_roller_speeds(ws, 150e-3, 50e-3);
        assert_relative_eq!(s1.orbit.to_degrees(), 300.0, max_relative = 1e-14);
        assert_relative_eq!(s1.spin.to_degrees(), 1500.0, max_relative = 1e-14);
        assert_relative_eq!(s2.orbit.to_degrees(), 300.0, max_relative = 1e-14);
        assert_relative_eq!(s2.spin.to_degrees(), 1500.0, max_relative = 1e-14);
        let v1 = ws * lead(5, 4e-3) / (2.0 * PI);
        assert_relative_eq!(v1 * 1e3, 800.0 / 360.0 * 20.0, max_relative = 1e-14); // 44.44 mm/s
        assert_relative_eq!(2.0 * v1 * 1e3, 88.888_888_888_888_9, max_relative = 1e-14);
    }

    #[test]
    fn standard_spin_equals_nut_rolling_condition() {
        // Rolling without slip on the screw and on the (non-rotating) nut at the pitch circles:
        // screw contact: (omega_s - omega_c) r_s = spin r_r ; nut contact: omega_c r_n = spin r_r.
        let (ws, ds, dr) = (100.0, 25e-3, 10e-3);
        let s = standard_roller_speeds(ws, ds, dr);
        let dn = nut_pitch_diameter(ds, dr);
        assert_relative_eq!((ws - s.orbit) * ds, s.spin * dr, max_relative = 1e-14);
        assert_relative_eq!(s.orbit * dn, s.spin * dr, max_relative = 1e-14);
    }

    #[test]
    fn inverted_spin_equals_rolling_condition() {
        // Screw fixed: omega_p r_s = spin r_r; nut contact: (omega_n - omega_p) r_n = spin r_r.
        let (wn, ds, dr) = (100.0, 22.5e-3, 7.5e-3);
        let s = inverted_roller_speeds(wn, ds, dr);
        let dn = nut_pitch_diameter(ds, dr);
        assert_relative_eq!(s.orbit * ds, s.spin * dr, max_relative = 1e-14);
        assert_relative_eq!((wn - s.orbit) * dn, s.spin * dr, max_relative = 1e-14);
    }

    #[test]
    fn default_roller_counts_follow_the_rule() {
        assert_eq!(default_roller_count(25e-3, 10e-3, 0.5e-3, 90), 9); // standard, seed 000
        assert_eq!(default_roller_count(22.5e-3, 7.5e-3, 0.5e-3, 45), 9); // inverted, seed 001
        assert_eq!(default_roller_count(99e-3, 33e-3, 1e-3, 165), 11); // two-stage stage 1
        assert_eq!(default_roller_count(150e-3, 50e-3, 1e-3, 250), 10); // two-stage stage 2
        assert!(!rollers_fit(10, 25e-3, 10e-3, 0.5e-3));
        assert!(rollers_fit(10, 22.5e-3, 7.5e-3, 0.5e-3));
    }

    #[test]
    fn thread_phases_reproduce_the_seeds_kinematics_with_the_right_hands() {
        // Standard PRSM: screw turns, nut fixed, rollers travel with the nut. With all threads
        // of one hand and n_n = d_n / d_r the nut side stays locked and the screw side gives
        // the nut speed omega_s n_s P / (2 pi) for n_s = n_n.
        let (p, ds, dr) = (2.5e-3, 25e-3, 25e-3 / 3.0);
        let (k, ws) = (ds / dr, 100.0);
        let (n_s, n_n) = (k + 2.0, k + 2.0); // 5 and 5 starts for d_s = 3 d_r
        let s = standard_roller_speeds(ws, ds, dr);
        let spin_abs = s.orbit - s.spin; // spin relative to the carrier is opposite to the orbit
        let v_nut = -ws * n_s * p / (2.0 * PI);
        let r = thread_approach_rates(
            n_s * p,
            n_n * p,
            p,
            ws,
            0.0,
            s.orbit,
            spin_abs,
            0.0,
            v_nut,
            v_nut,
        );
        assert!(
            r.screw_side.abs() < 1e-15 && r.nut_side.abs() < 1e-15,
            "{} {}",
            r.screw_side,
            r.nut_side
        );
        // Inverted PRSM (seed 001): nut turns, screw fixed in rotation, rollers travel with the
        // screw. Locked screw side needs the roller of the opposite hand to screw and nut; the
        // nut side then gives v_sz = omega_n n_n P / (2 pi) for n_s = n_n = d_s / d_r.
        let (p, ds, dr) = (1.5e-3, 22.5e-3, 7.5e-3);
        let wn = 125.0;
        let s = inverted_roller_speeds(wn, ds, dr);
        let spin_abs = s.orbit + s.spin;
        let v_screw = wn * 3.0 * p / (2.0 * PI);
        let r = thread_approach_rates(
            -3.0 * p,
            -3.0 * p,
            p,
            0.0,
            wn,
            s.orbit,
            spin_abs,
            v_screw,
            v_screw,
            0.0,
        );
        assert!(
            r.screw_side.abs() < 1e-15 && r.nut_side.abs() < 1e-15,
            "{} {}",
            r.screw_side,
            r.nut_side
        );
        // Seed 000's design (n_n = 5 on d_n / d_r = 4.5) cannot keep the nut side locked: the
        // rollers would have to migrate along the nut at this rate (documented, and why the
        // roller-level dynamics cannot take seed 000's table as printed).
        let (p, ds, dr) = (2.5e-3, 25e-3, 10e-3);
        let s = standard_roller_speeds(ws, ds, dr);
        let r = thread_approach_rates(
            5.0 * p,
            5.0 * p,
            p,
            ws,
            0.0,
            s.orbit,
            s.orbit - s.spin,
            0.0,
            0.0,
            0.0,
        );
        assert!(
            r.nut_side.abs() > 1e-3 * ws * p,
            "nut-side drift {}",
            r.nut_side
        );
    }
}
