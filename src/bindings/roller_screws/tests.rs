//! Physics tests of the models: rigid limit, steady state against the seeds' formulas,
//! energy balance, convergence as the step shrinks.

use super::*;
use crate::generated::{
    inverted_roller_screw as inv, roller_screw as std_, two_stage_roller_screw as two,
};
use crate::variables::{Slot, VarType};
use approx::assert_relative_eq;
use std::f64::consts::PI;

/// The lumped model (dynamics.model = 0): the tests of issues 2 and 3.
fn lumped<V: Mechanism>() -> Model<V> {
    let mut m = Model::<V>::new();
    m.values.dynamics_mut().model = 0;
    m
}

/// Communication steps of `h` from the current time to `t_end`, points at multiples of h.
pub(super) fn run<V: Mechanism>(m: &mut Model<V>, t_end: f64, h: f64) {
    let mut k = (m.time() / h).round() as u64;
    while m.time() < t_end - 1e-12 {
        k += 1;
        let t = (k as f64 * h).min(t_end);
        m.step(t).unwrap();
    }
}

/// Time averages of drive speed, roller speeds and load velocity over [t_a, t_b].
fn averages<V: Mechanism>(m: &mut Model<V>, t_a: f64, t_b: f64, h: f64) -> (f64, f64, f64, f64) {
    run(m, t_a, h);
    let (x0, phi0) = (m.values.load().position, m.values.drive().angle);
    let (mut orbit, mut spin, mut n) = (0.0, 0.0, 0.0);
    let mut k = 0u64;
    while m.time() < t_b - 1e-12 {
        k += 1;
        m.step((t_a + k as f64 * h).min(t_b)).unwrap();
        orbit += m.values.stage(0).roller_orbit_speed;
        spin += m.values.stage(0).roller_spin_speed;
        n += 1.0;
    }
    let dt = t_b - t_a;
    (
        (m.values.drive().angle - phi0) / dt,
        orbit / n,
        spin / n,
        (m.values.load().position - x0) / dt,
    )
}

#[test]
fn inverted_steady_state_matches_seed001_formulas() {
    let mut m = lumped::<inv::Values>();
    m.initialize(0.0).unwrap();
    let wn = 1200.0 * 2.0 * PI / 60.0;
    let (w, orbit, spin, v) = averages(&mut m, 0.1, 0.2, 1e-4);
    assert_relative_eq!(w, wn, max_relative = 1e-9);
    assert_relative_eq!(orbit, (3.0 + 2.0) / (2.0 * 4.0) * wn, max_relative = 1e-9);
    assert_relative_eq!(spin, 3.0 * 5.0 / 8.0 * wn, max_relative = 1e-9);
    // The compliance oscillation after the ramp decays; the mean speed is the kinematic one.
    assert_relative_eq!(v, wn * 4.5e-3 / (2.0 * PI), max_relative = 2e-3);
}

#[test]
fn rigid_limit_reproduces_kinematics_to_rounding() {
    // The rigid-body part of every output is the kinematic formula to rounding.
    let mut m = lumped::<inv::Values>();
    m.initialize(0.0).unwrap();
    run(&mut m, 0.2, 1e-3);
    let phi = m.values.drive.angle;
    assert_relative_eq!(
        m.values.transmission.rigid_position,
        4.5e-3 * phi / (2.0 * PI),
        max_relative = 1e-15
    );
    assert_relative_eq!(
        m.values.stage.roller_orbit_speed,
        0.625 * m.values.drive.speed,
        max_relative = 1e-15
    );
    // And the elastic part vanishes as the material stiffens: the static deflection under
    // 20 kN falls like E^-1 (teeth, bodies) to E^-2/3 (Hertz).
    let deflection = |e: f64| {
        let mut m = lumped::<inv::Values>();
        m.values.material.youngs_modulus = e;
        m.initialize(0.0).unwrap();
        m.elastic()[0].curve.deflection(20e3)
    };
    let (d1, d2) = (deflection(212e9), deflection(212e12));
    let ratio = d1 / d2;
    assert!(
        ratio > 1000f64.powf(2.0 / 3.0) * 0.99 && ratio < 1000.0 * 1.01,
        "ratio {ratio}"
    );
    assert!(d2 < 0.01 * d1);
}

#[test]
fn static_deflection_is_the_thread_models() {
    let mut m = lumped::<inv::Values>();
    m.initialize(0.0).unwrap();
    run(&mut m, 0.2, 1e-4);
    let te = m.values.transmission.transmission_error;
    let curve = &m.elastic()[0].curve;
    // Steady state: the threads carry the 20 kN load; the damper carries nothing (v = v_rigid);
    // the nut body between bearing and engagement adds F L / (E A).
    let ea = m.values.material.youngs_modulus * member_area_by_hand(&m.values.stage, false);
    let l = m.values.stroke.start_position + m.values.load.position
        - m.values.stage.member_support_position;
    assert_relative_eq!(
        te,
        -curve.deflection(20e3) - 20e3 * l / ea,
        max_relative = 1e-3
    );
    assert_relative_eq!(m.values.stage.thread_axial_force, 20e3, max_relative = 1e-3);
    // The stiffness output against the static deflection of a second run 1 % heavier.
    let mut heavier = lumped::<inv::Values>();
    heavier.values.load.force *= 1.01;
    heavier.initialize(0.0).unwrap();
    run(&mut heavier, 0.2, 1e-4);
    let te2 = heavier.values.transmission.transmission_error;
    let secant = 0.01 * 20e3 / (te - te2);
    // (the threads in series with the nut body between bearing and engagement: both runs
    // stand at the same position, the load's 1 % moves it by nanometres)
    assert_relative_eq!(m.values.stage.stage_stiffness, secant, max_relative = 1e-2);
    // Drive torque: the ideal screw's F L / (2 pi) over the lossy gear's efficiency, which
    // the energy account over the window measures independently.
    assert_relative_eq!(
        m.values.drive.torque * m.values.energy.efficiency,
        20e3 * 4.5e-3 / (2.0 * PI),
        max_relative = 1e-3
    );
    assert!(
        m.values.energy.efficiency < 0.9,
        "{}",
        m.values.energy.efficiency
    );
    // The lossy gear's efficiency is the closed form the FMU reports.
    assert_relative_eq!(
        m.values.energy.efficiency,
        m.values.energy.forward_efficiency,
        max_relative = 1e-3
    );
    // Without friction, the ideal screw.
    let mut ideal = lumped::<inv::Values>();
    ideal.values.dynamics.static_friction = 0.0;
    ideal.values.dynamics.dynamic_friction = 0.0;
    ideal.initialize(0.0).unwrap();
    run(&mut ideal, 0.2, 1e-4);
    assert_relative_eq!(
        ideal.values.drive.torque,
        20e3 * 4.5e-3 / (2.0 * PI),
        max_relative = 1e-3
    );
    // Load shares of the nut-side threads sum to one.
    let n = m.values.stage.engaged_threads as usize;
    assert_relative_eq!(
        m.values.stage.nut_thread_share[..n].iter().sum::<f64>(),
        1.0,
        max_relative = 1e-6
    );
    assert_relative_eq!(
        m.values.stage.screw_thread_share[..n].iter().sum::<f64>(),
        1.0,
        max_relative = 1e-6
    );
}

/// The complete elliptic integrals K(m), E(m) of parameter m < 1 by the arithmetic-geometric
/// mean (Abramowitz and Stegun 17.6.1-17.6.4).
fn agm_elliptic(m: f64) -> (f64, f64) {
    let (mut a, mut b) = (1.0f64, (1.0 - m).sqrt());
    let (mut sum, mut pow) = (0.5 * m, 0.5);
    for _ in 0..40 {
        let c = 0.5 * (a - b);
        (a, b) = (0.5 * (a + b), (a * b).sqrt());
        pow *= 2.0;
        sum += pow * c * c;
    }
    let k = PI / (2.0 * a);
    (k, k * (1.0 - sum))
}

/// Solves a x = b by Gaussian elimination with partial pivoting.
fn gauss_solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap();
        a.swap(c, p);
        b.swap(c, p);
        let pivot = a[c].clone();
        for r in c + 1..n {
            let f = a[r][c] / pivot[c];
            for (x, y) in a[r][c..].iter_mut().zip(&pivot[c..]) {
                *x -= f * y;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x
}

/// The stage's tangent axial stiffness dF/du \[N/m\] at the axial load `force` \[N\], solved here
/// from the stage's parameters alone with the equations of fmu-pack/doc/physics.md (Elastic
/// threads): Yamamoto's tooth terms d1..d4 and the radial term d5 of each body, smeared over
/// the thread turn (W = c Q / pi D); Harris's Hertz approach with the ellipticity solved from
/// F(rho) and K, E by the AGM, the normal load Q / (cos b cos l) projected back axially; one
/// roller's network of bars (E A / P, the screw and nut sections shared among the rollers) and
/// compression-only contacts, solved by Newton; all rollers alike. The page says the nut is
/// supported at its first thread; how (half a pitch of its body between the support face and
/// that thread) is taken from physics::roller_screw::elastic, the one detail not from the page. Written apart
/// from physics::roller_screw::elastic and physics::roller_screw::threads, so that the two agree only if the code computes
/// what the documentation says.
fn documented_thread_stiffness(s: &groups::Stage, mat: &groups::Material, force: f64) -> f64 {
    let (e, nu, beta, p) = (
        mat.youngs_modulus,
        mat.poisson_ratio,
        s.flank_angle,
        s.pitch,
    );
    let (ds, dr, d_out, bore) = (
        s.screw_pitch_diameter,
        s.roller_pitch_diameter,
        s.nut_outer_diameter,
        s.screw_bore,
    );
    let dn = ds + 2.0 * dr;
    let (rollers, threads) = (s.roller_count as f64, s.engaged_threads as usize);
    // The tooth at the pitch line: b = P/2, c = h_f, a = b + 2 c tan(beta).
    let (tb, hf) = (beta.tan(), s.dedendum_ratio * p);
    let (b, c) = (0.5 * p, hf);
    let a = b + 2.0 * c * tb;
    let k2 = 1.0 - nu * nu;
    let teeth = k2 * 3.0 / (4.0 * e)
        * ((1.0 - (2.0 - b / a).powi(2) + 2.0 * (a / b).ln()) / tb.powi(3)
            - 4.0 * (c / a).powi(2) * tb)
        + (1.0 + nu) * 6.0 / (5.0 * e) / tb * (a / b).ln()
        + k2 * 12.0 * c / (PI * e * a * a) * (c - 0.5 * b * tb)
        + k2 * 2.0 / (PI * e)
            * ((p / a) * ((p + 0.5 * a) / (p - 0.5 * a)).ln()
                + 0.5 * (4.0 * p * p / (a * a) - 1.0).ln());
    let radial = |factor: f64, d: f64| factor * 0.5 * tb * tb * (d / p) / e;
    let screw_factor = if bore > 0.0 {
        (ds * ds + bore * bore) / (ds * ds - bore * bore) - nu
    } else {
        1.0 - nu
    };
    let nut_factor = (d_out * d_out + dn * dn) / (d_out * d_out - dn * dn) + nu;
    // Axial compliance per point contact of axial load Q: W = contacts Q / (pi D).
    let screw_t = (teeth + radial(screw_factor, ds)) * rollers / (PI * ds);
    let roller_t = (teeth + radial(1.0 - nu, dr)) / (PI * dr);
    let nut_t = (teeth + radial(nut_factor, dn)) * rollers / (PI * dn);
    // Hertz: normal approach delta* (3 Q / (E' sum))^(2/3) sum / 2 at normal load Q; the axial
    // load Q_a is the normal load Q_a / c_x, whose approach is seen axially divided by c_x.
    let e_prime = e / k2;
    let hertz = |sum: f64, f_rho: f64, starts: i32, d: f64| {
        let f_of = |kappa: f64| {
            let (kk, ee) = agm_elliptic(1.0 - 1.0 / (kappa * kappa));
            ((kappa * kappa + 1.0) * ee - 2.0 * kk) / ((kappa * kappa - 1.0) * ee)
        };
        let (mut lo, mut hi) = (1.0 + 1e-9, 50.0);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if f_of(mid) < f_rho {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let kappa = 0.5 * (lo + hi);
        let (kk, ee) = agm_elliptic(1.0 - 1.0 / (kappa * kappa));
        let delta_star = 2.0 * kk / PI * (PI / (2.0 * kappa * kappa * ee)).cbrt();
        let cx = beta.cos() * (starts as f64 * p / (PI * d)).atan().cos();
        delta_star * (3.0 / (e_prime * sum)).powf(2.0 / 3.0) * 0.5 * sum * cx.powf(-5.0 / 3.0)
    };
    let (rs, rr, rn) = (0.5 * ds, 0.5 * dr, 0.5 * dn);
    let sin_b = beta.sin();
    // Contact laws w(Q) = t Q + h Q^(2/3), screw side and nut side, both with the roller tooth.
    let laws = [
        (
            screw_t + roller_t,
            hertz(
                sin_b * (2.0 / rr + 1.0 / rs),
                rr / (2.0 * rs + rr),
                s.screw_starts,
                ds,
            ),
        ),
        (
            nut_t + roller_t,
            hertz(
                sin_b * (2.0 / rr - 1.0 / rn),
                rr / (2.0 * rn - rr),
                s.nut_starts,
                dn,
            ),
        ),
    ];
    let load_of = |(t, h): (f64, f64), w: f64| -> (f64, f64) {
        if w <= 0.0 {
            return (0.0, 0.0);
        }
        // s = Q^(1/3): t s^3 + h s^2 = w.
        let mut x = (w / t).cbrt().min((w / h).sqrt());
        for _ in 0..100 {
            let dx = (t * x * x * x + h * x * x - w) / (3.0 * t * x * x + 2.0 * h * x);
            x -= dx;
            if dx.abs() <= 1e-15 * x {
                break;
            }
        }
        (x * x * x, 1.0 / (t + 2.0 / 3.0 * h / x))
    };
    let area = |o: f64, i: f64| PI / 4.0 * (o * o - i * i);
    let bars = [
        e * area(ds - 2.0 * hf, bore) / rollers / p,
        e * area(dr - 2.0 * hf, 0.0) / p,
        e * area(d_out, dn + 2.0 * hf) / rollers / p,
    ];
    // Nodes 3 i + body (screw 0, roller 1, nut 2) at thread i from the nut's supported end.
    let dim = 3 * threads;
    let load_node = if s.same_side_loading {
        0
    } else {
        3 * (threads - 1)
    };
    let per_roller = force / rollers;
    let assemble = |u: &[f64]| {
        let mut k = vec![vec![0.0; dim]; dim];
        let mut r = vec![0.0; dim];
        r[load_node] = per_roller;
        // A spring between nodes i and j (j None: ground) of tangent kt carrying tension f.
        let mut spring = |i: usize, j: Option<usize>, kt: f64, f: f64| {
            k[i][i] += kt;
            r[i] += f;
            if let Some(j) = j {
                k[j][j] += kt;
                k[i][j] -= kt;
                k[j][i] -= kt;
                r[j] -= f;
            }
        };
        for i in 0..threads {
            for (body, &kb) in bars.iter().enumerate() {
                let (n0, n1) = (3 * i + body, 3 * i + 3 + body);
                if i + 1 < threads {
                    spring(n0, Some(n1), kb, kb * (u[n1] - u[n0]));
                }
            }
            for (side, &law) in laws.iter().enumerate() {
                // screw flank pushes the roller, roller flank pushes the nut (in +x)
                let (hi, lo) = (3 * i + side, 3 * i + side + 1);
                let (q, dq) = load_of(law, u[hi] - u[lo]);
                spring(lo, Some(hi), dq, q);
            }
        }
        spring(2, None, 2.0 * bars[2], -2.0 * bars[2] * u[2]);
        (k, r)
    };
    // Start with every thread at the even share; Newton (a few steps).
    let even = per_roller / threads as f64;
    let approach = |(t, h): (f64, f64)| t * even + h * even.powf(2.0 / 3.0);
    let mut u = vec![0.0; dim];
    for i in 0..threads {
        u[3 * i + 1] = approach(laws[1]);
        u[3 * i] = u[3 * i + 1] + approach(laws[0]);
    }
    for iteration in 0.. {
        let (k, r) = assemble(&u);
        if r.iter().fold(0.0f64, |m, x| m.max(x.abs())) <= 1e-10 * per_roller {
            let mut unit = vec![0.0; dim];
            unit[load_node] = 1.0;
            return rollers / gauss_solve(k, unit)[load_node];
        }
        assert!(
            iteration < 50,
            "the documented load distribution did not converge"
        );
        let du = gauss_solve(k, r);
        u.iter_mut().zip(&du).for_each(|(x, d)| *x += d);
    }
    unreachable!()
}

#[test]
fn stiffness_is_the_documented_load_distributions() {
    // The stage's tangent stiffness at 20 kN as the models use it (the cubic Hermite curve of
    // physics::roller_screw::threads, built at initialization from Newton solves at 33 loads to maxLoad and
    // read at the curve's own deflection of 20 kN) against documented_thread_stiffness, the
    // same equations solved here from the parameters by separate code. Both solve to a residual
    // of 1e-10 of the load; what remains is the curve's interpolation between its solved loads
    // (4.75 and 5.86 kN, 18.98 and 21.15 kN at the default maxLoad of 60 kN): measured 1.2e-5
    // at 5 kN, 1e-6 at 20 kN (inverted 645.069 / 914.380 N/um, standard 744.504 / 1066.515).
    // 1e-4 breaks for any term of the model left out or misweighted: measured by changing the
    // separate solution, dropping the root tilt d3 (the smallest tooth term) moves the 20 kN
    // stiffness by 2e-4, dropping the bending d1 by 9e-4, the screw bar at the pitch instead of
    // the root diameter by 3e-3, the nut's section shared among one roller more by 3e-3.
    fn check<V: Mechanism>(name: &str) {
        let mut m = lumped::<V>();
        m.initialize(0.0).unwrap();
        let s = m.values.stage(0).clone();
        // The independent solution has no thread modifications: the defaults have none.
        assert!(
            s.thread_relief == 0.0
                && s.pitch_error == 0.0
                && s.nut_thread_modification.iter().all(|&g| g == 0.0)
                && s.screw_thread_modification.iter().all(|&g| g == 0.0),
            "{name}: thread modifications"
        );
        let c = &m.elastic()[0].curve;
        let (k5, k20) = (c.force(c.deflection(5e3)).1, c.force(c.deflection(20e3)).1);
        let (d5, d20) = (
            documented_thread_stiffness(&s, m.values.material(), 5e3),
            documented_thread_stiffness(&s, m.values.material(), 20e3),
        );
        eprintln!(
            "{name}: model {:.3} / {:.3} N/um, documented equations {:.3} / {:.3} N/um at 5 / 20 kN",
            k5 * 1e-6,
            k20 * 1e-6,
            d5 * 1e-6,
            d20 * 1e-6
        );
        assert_relative_eq!(k20, d20, max_relative = 1e-4);
        assert_relative_eq!(k5, d5, max_relative = 1e-4);
        // Hertz stiffens the contacts with load (Q^(2/3)).
        assert!(k20 > k5, "{name}: stiffness must rise with load");
    }
    check::<inv::Values>("inverted");
    check::<std_::Values>("standard");
}

#[test]
fn column_and_strength_at_the_baseline() {
    let mut m = lumped::<two::Values>();
    m.values.ramp.duration = 0.0;
    m.initialize(0.0).unwrap();
    m.step(1e-3).unwrap();
    let st = &m.values.strength;
    assert!(
        st.slenderness > m.values.material.proportional_slenderness,
        "a long column: Euler range"
    );
    assert!(st.length_factor_ratio > 0.5 && st.length_factor_ratio < 1.0);
    // The factor follows the applied load: half the load, twice the factor.
    let buckling = st.buckling_safety_factor;
    let mut half = lumped::<two::Values>();
    half.values.ramp.duration = 0.0;
    half.values.load.force *= 0.5;
    half.initialize(0.0).unwrap();
    half.step(1e-3).unwrap();
    assert_relative_eq!(
        half.values.strength.buckling_safety_factor,
        2.0 * buckling,
        max_relative = 1e-3
    );
    // Seed 003's core stresses from the applied 100 kN (started in static equilibrium):
    // sigma_1 = 4 F / (pi d01^2), sigma_2 = 4 F / (pi (d02^2 - d01^2)).
    let f = -m.values.load.force;
    assert_relative_eq!(
        m.values.stage1.core_stress,
        4.0 * f / (PI * 0.099f64.powi(2)),
        max_relative = 1e-3
    );
    assert_relative_eq!(
        m.values.stage2.core_stress,
        4.0 * f / (PI * (0.15f64.powi(2) - 0.099f64.powi(2))),
        max_relative = 1e-3
    );
    // A load beyond the critical one is reported as a warning, never refused.
    let mut m = lumped::<two::Values>();
    m.values.ramp.duration = 0.0;
    m.values.load.force = -290e3;
    m.initialize(0.0).unwrap();
    m.step(1e-3).unwrap();
    let notes = m.take_notes();
    assert!(
        notes
            .iter()
            .any(|n| matches!(n, Note::Warning(t) if t.contains("buckling"))),
        "{notes:?}"
    );
    assert!(m.take_notes().is_empty(), "warned once, not every step");
}

/// Relative residual of driveWork + loadWork = dissipated + (stored - stored at start),
/// read through the variable table to stay generic over the mechanism.
pub(super) fn energy_residual<V: Mechanism>(m: &mut Model<V>) -> f64 {
    let get = |name: &str| {
        let info = V::variables().iter().find(|i| i.name == name).unwrap();
        m.values.real(info.vr).unwrap()
    };
    let (wd, wl, d, s) = (
        get("energy.driveWork"),
        get("energy.loadWork"),
        get("energy.dissipated"),
        get("energy.stored"),
    );
    (wd + wl - d - (s - m.stored_at_start())) / wd.abs().max(1e-30)
}

#[test]
fn energy_balance_closes_speed_and_torque_driven() {
    let mut m = lumped::<inv::Values>();
    m.initialize(0.0).unwrap();
    run(&mut m, 0.2, 1e-4);
    let r = energy_residual(&mut m);
    assert!(r.abs() < 1e-6, "speed-driven relative residual {r}");

    let mut m = lumped::<std_::Values>();
    m.values.drive.torque_driven = true;
    // Above the 49.2 N m the 20 kN load takes, F L / (2 pi eta) with eta = 0.809 (lead
    // 12.5 mm): accelerates, from 1 mm before the backward end so that the 440 mm stroke
    // holds the 0.2 s run.
    m.values.drive.torque_command = 51.0;
    m.values.stroke.start_position = 1e-3;
    m.initialize(0.0).unwrap();
    run(&mut m, 0.2, 1e-4);
    assert!(
        m.values.drive.speed > 10.0,
        "accelerates: {}",
        m.values.drive.speed
    );
    let r = energy_residual(&mut m);
    assert!(r.abs() < 1e-6, "torque-driven relative residual {r}");

    let mut m = lumped::<two::Values>();
    m.initialize(0.0).unwrap();
    run(&mut m, 2.7, 1e-3);
    let r = energy_residual(&mut m);
    assert!(r.abs() < 1e-6, "two-stage relative residual {r}");
}

#[test]
fn two_stage_output_speed_is_sum_of_stages() {
    let mut m = lumped::<two::Values>();
    m.initialize(0.0).unwrap();
    run(&mut m, 0.9, 1e-3);
    let (x0, x10) = (m.values.load.position, m.values.intermediate.position);
    run(&mut m, 2.7, 1e-3);
    let v2 = (m.values.load.position - x0) / 1.8;
    let v1 = (m.values.intermediate.position - x10) / 1.8;
    assert_relative_eq!(v1 * 1e3, 44.444_444_444_444_44, max_relative = 1e-3); // seed 003 Table 2
    assert_relative_eq!(v2 * 1e3, 88.888_888_888_888_9, max_relative = 1e-3);
    assert_relative_eq!(
        m.values.stage1.roller_orbit_speed.to_degrees(),
        300.0,
        max_relative = 1e-12
    );
    assert_relative_eq!(
        m.values.stage2.roller_spin_speed.to_degrees(),
        1500.0,
        max_relative = 1e-12
    );
}

#[test]
fn converges_as_the_step_shrinks() {
    let pos = |max_step: f64| {
        let mut m = lumped::<inv::Values>();
        m.values.solver.method = 1; // fixed-step RK4: the real-time profile
        m.values.solver.fixed_step = max_step;
        m.values.ramp.duration = 0.0;
        m.values.load.force = 0.0;
        m.initialize(0.0).unwrap();
        // A 20 kN load step excites the thread compliance mode (w_n = sqrt(k / m) ~ 14000 rad/s).
        m.values.load.force = -20e3;
        run(&mut m, 1.5e-3, 5e-4);
        m.values.transmission.transmission_error
    };
    // Error against a fine reference in the asymptotic range (h w_n ~ 0.4 to 0.2).
    let reference = pos(1e-7);
    let (e1, e2) = (
        (pos(2.5e-5) - reference).abs(),
        (pos(1.25e-5) - reference).abs(),
    );
    let order = (e1 / e2).log2();
    assert!(
        e2 > 0.0 && order > 3.5,
        "errors {e1} {e2}: observed order {order}"
    );
}

#[test]
fn validation_refuses_bad_geometry() {
    let mut m = lumped::<inv::Values>();
    m.values.stage.roller_count = 12;
    assert!(m.initialize(0.0).unwrap_err().contains("do not fit"));
    let mut m = lumped::<inv::Values>();
    m.values.stage.pitch = f64::NAN;
    assert!(m.initialize(0.0).unwrap_err().contains("pitch"));
    let mut m = lumped::<std_::Values>();
    m.values.drive.torque_driven = true;
    m.values.drive.inertia = 0.0;
    assert!(m.initialize(0.0).unwrap_err().contains("inertia"));
    // The engagement window: a chamfer longer than half the threaded length, a window of
    // less than one pitch, no representative roller.
    let mut m = lumped::<inv::Values>();
    m.values.stage.thread_chamfer = 10e-3;
    assert!(m.initialize(0.0).unwrap_err().contains("threadChamfer"));
    let mut m = lumped::<inv::Values>();
    m.values.stage.roller_thread_length = 2e-3;
    m.values.stage.thread_chamfer = 0.9e-3;
    assert!(m.initialize(0.0).unwrap_err().contains("below one pitch"));
    let mut m = lumped::<inv::Values>();
    m.values.stage.max_phase_groups = 0;
    assert!(m.initialize(0.0).unwrap_err().contains("maxPhaseGroups"));
    // Off, the window is not checked.
    let mut m = lumped::<inv::Values>();
    m.values.stage.discrete_engagement = false;
    m.values.stage.thread_chamfer = 10e-3;
    assert!(m.initialize(0.0).is_ok());
    // Seed 000's design as printed: the nut and roller helix angles differ (reported, not
    // refused); our default (27/9/45 mm) is consistent and reports nothing.
    let mut m = lumped::<std_::Values>();
    assert!(m.initialize(0.0).unwrap().is_empty());
    let mut m = lumped::<std_::Values>();
    m.values.stage.screw_pitch_diameter = 25e-3;
    m.values.stage.roller_pitch_diameter = 10e-3;
    m.values.stage.roller_gear_teeth = 20;
    m.values.stage.roller_count = 9;
    let notes = m.initialize(0.0).unwrap();
    assert!(
        notes
            .iter()
            .any(|n| matches!(n, Note::Info(t) if t.contains("helix"))),
        "{notes:?}"
    );
}

#[test]
fn save_and_load_continue_bit_identically() {
    let mut a = lumped::<two::Values>();
    a.initialize(0.0).unwrap();
    run(&mut a, 0.5, 1e-3);
    let mut bytes = Vec::new();
    a.save(&mut bytes);
    let mut b = lumped::<two::Values>();
    b.load(&mut bytes.as_slice()).unwrap();
    a.step(0.7).unwrap();
    b.step(0.7).unwrap();
    assert_eq!(a.values, b.values);
    assert!(b.load(&mut &bytes[..bytes.len() - 3]).is_err());
}

#[test]
fn adaptive_integrator_converges_as_the_tolerance_tightens() {
    let te = |rtol: f64| {
        let mut m = lumped::<inv::Values>();
        m.values.solver.relative_tolerance = rtol;
        m.values.solver.max_step = 1.0;
        m.values.ramp.duration = 0.0;
        m.values.load.force = 0.0;
        m.initialize(0.0).unwrap();
        m.values.load.force = -20e3; // load step: rings the thread mode
        run(&mut m, 2e-3, 5e-4);
        (
            m.values.transmission.transmission_error,
            m.values.solver.rhs_evaluations,
        )
    };
    let reference = {
        let mut m = lumped::<inv::Values>();
        m.values.solver.method = 1;
        m.values.solver.fixed_step = 1e-7;
        m.values.ramp.duration = 0.0;
        m.values.load.force = 0.0;
        m.initialize(0.0).unwrap();
        m.values.load.force = -20e3;
        run(&mut m, 2e-3, 5e-4);
        m.values.transmission.transmission_error
    };
    let (a, na) = te(1e-5);
    let (b, nb) = te(1e-8);
    let (ea, eb) = ((a - reference).abs(), (b - reference).abs());
    assert!(eb < ea / 20.0, "errors {ea:e} at 1e-5, {eb:e} at 1e-8");
    assert!(ea < 1e-3 * reference.abs(), "{ea:e} against {reference:e}");
    assert!(
        nb > na,
        "tighter tolerance takes more evaluations: {na} {nb}"
    );
}

#[test]
fn transmission_error_statistics_after_the_ramp() {
    let mut m = lumped::<inv::Values>();
    m.initialize(0.0).unwrap();
    run(&mut m, 0.05, 1e-3);
    assert_eq!(
        m.values.transmission.transmission_error_peak_to_peak, 0.0,
        "nothing before the ramp ends"
    );
    // A load change after the ramp: the statistics cover every accepted step, the
    // communication points among them.
    run(&mut m, 0.15, 1e-3);
    let te_steady = m.values.transmission.transmission_error;
    m.values.load.force = -10e3;
    let mut seen = (f64::MAX, f64::MIN);
    let mut k = 150;
    while m.time() < 0.2 - 1e-12 {
        k += 1;
        m.step(k as f64 * 1e-3).unwrap();
        let te = m.values.transmission.transmission_error;
        seen = (seen.0.min(te), seen.1.max(te));
    }
    let t = &m.values.transmission;
    assert!(t.transmission_error_max >= seen.1.max(te_steady));
    assert!(t.transmission_error_min <= te_steady + 1e-15 && t.transmission_error_min <= seen.0);
    assert!(
        t.transmission_error_mean > t.transmission_error_min
            && t.transmission_error_mean < t.transmission_error_max
    );
}

#[test]
fn statistics_do_not_depend_on_the_output_interval() {
    // The inverted default experiment at roller level with communication steps of 1e-4, 1e-2
    // and 0.2 s (one step): statistics from every accepted integrator step agree; from the
    // communication points they did not (peak to peak 0.019 against 0.0255 um, efficiency 0
    // with a single step).
    let stats = |h: f64| {
        let mut m = roller::<inv::Values>(1);
        m.initialize(0.0).unwrap();
        run(&mut m, 0.2, h);
        let t = &m.values.transmission;
        (
            t.transmission_error_peak_to_peak,
            t.transmission_error_mean,
            m.values.energy.efficiency,
        )
    };
    let fine = stats(1e-4);
    assert!(fine.0 > 0.0 && fine.2 > 0.5, "{fine:?}");
    for h in [1e-2, 0.2] {
        let s = stats(h);
        assert_relative_eq!(s.0, fine.0, max_relative = 0.05);
        assert_relative_eq!(s.1, fine.1, max_relative = 1e-4);
        assert_relative_eq!(s.2, fine.2, max_relative = 1e-4);
    }
}

#[test]
fn per_thread_modification_moves_load_away_from_that_thread() {
    let first_share = |relief: f64, screw: bool| {
        let mut m = lumped::<inv::Values>();
        if screw {
            m.values.stage.screw_thread_modification[0] = relief;
        } else {
            m.values.stage.nut_thread_modification[0] = relief;
        }
        m.initialize(0.0).unwrap();
        let el = &m.elastic()[0];
        let (mut nut, mut scr) = ([0.0; 12], [0.0; 12]);
        el.shares(20e3, &mut nut, &mut scr);
        if screw {
            scr[0]
        } else {
            nut[0]
        }
    };
    for screw in [false, true] {
        let (plain, relieved) = (first_share(0.0, screw), first_share(3e-6, screw));
        assert!(
            relieved < 0.8 * plain,
            "side screw={screw}: {plain} -> {relieved}"
        );
    }
    // A negative modification of one thread is the same as a positive one of all the others.
    let mut a = lumped::<inv::Values>();
    a.values.stage.nut_thread_modification[0] = -2e-6;
    a.initialize(0.0).unwrap();
    let mut b = lumped::<inv::Values>();
    for i in 1..12 {
        b.values.stage.nut_thread_modification[i] = 2e-6;
    }
    b.initialize(0.0).unwrap();
    assert_eq!(a.elastic()[0].nut_shares, b.elastic()[0].nut_shares);
}

#[test]
fn passing_max_load_is_warned_once_and_the_curve_extends() {
    let mut m = lumped::<inv::Values>();
    m.values.ramp.duration = 0.0;
    m.values.load.force = -80e3; // maxLoad is 60 kN
    m.initialize(0.0).unwrap();
    let notes = m.take_notes();
    assert!(
        notes
            .iter()
            .any(|n| matches!(n, Note::Warning(t) if t.contains("maxLoad"))),
        "{notes:?}"
    );
    run(&mut m, 2e-3, 1e-3);
    assert!(m.take_notes().is_empty());
    // Beyond the last point the stiffness is the last tangent: the static deflection is linear.
    let c = &m.elastic()[0].curve;
    let (u60, k60) = (c.deflection(60e3), c.force(c.deflection(60e3)).1);
    assert_relative_eq!(c.deflection(80e3), u60 + 20e3 / k60, max_relative = 1e-12);
    assert!(m.values.stage.thread_axial_force.is_finite());
}

#[test]
fn implicit_integrator_agrees_and_restores_bit_identically() {
    let run_with = |method: i32| {
        let mut m = lumped::<inv::Values>();
        m.values.solver.method = method;
        m.values.solver.relative_tolerance = 1e-8;
        m.initialize(0.0).unwrap();
        run(&mut m, 0.12, 1e-3);
        m
    };
    let (a, b) = (run_with(0), run_with(2));
    // Both within their tolerance of the truth: the second-order implicit result drifts by a few
    // nm over 0.12 s (thousands of steps at 1e-8 local tolerance); TE agrees to 0.1 %.
    assert_relative_eq!(
        a.values.load.position,
        b.values.load.position,
        max_relative = 1e-6
    );
    assert_relative_eq!(
        a.values.transmission.transmission_error,
        b.values.transmission.transmission_error,
        max_relative = 1e-3
    );
    assert!(b.values.solver.step_count > 0);
    // Save mid-run, continue both: identical to the bit (the Jacobian is rebuilt from the state).
    let mut c = b.clone();
    let mut bytes = Vec::new();
    c.save(&mut bytes);
    let mut d = lumped::<inv::Values>();
    d.load(&mut bytes.as_slice()).unwrap();
    c.step(0.13).unwrap();
    d.step(0.13).unwrap();
    assert_eq!(c.values, d.values);
}

/// The fixed-step implicit real-time profile (solver.method 5) at one substep per 1 ms
/// communication step, over the whole default experiment including the ramp, where RK4 needs
/// 2e-5 s: finite at every point and within 0.05 um (transmission error) and 0.1 % (thread
/// force) of a tight DOPRI5 run everywhere (measured: 0.023 um, 2.3e-4 relative), with a cost
/// per step known in advance: one Jacobian and at most one factorization per call.
#[test]
fn fixed_step_implicit_profile_is_stable_over_the_default_experiment() {
    let trace = |method: i32, fixed_step: f64, rtol: f64| {
        let mut m = lumped::<inv::Values>();
        m.values.solver.method = method;
        m.values.solver.fixed_step = fixed_step;
        m.values.solver.relative_tolerance = rtol;
        m.initialize(0.0).unwrap();
        let mut out = Vec::new();
        for k in 1..=200 {
            m.step(k as f64 * 1e-3).unwrap();
            assert_eq!(warnings_with(&m.take_notes(), "do not converge"), 0);
            out.push((
                m.values.transmission.transmission_error,
                m.values.stage.thread_axial_force,
            ));
        }
        (out, m.values.solver.clone())
    };
    let (reference, _) = trace(0, 2e-5, 1e-9);
    let (fixed, solver) = trace(5, 1e-3, 1e-6);
    let force_scale = reference.iter().map(|r| r.1.abs()).fold(0.0, f64::max);
    for (k, (a, b)) in fixed.iter().zip(&reference).enumerate() {
        assert!(a.0.is_finite() && a.1.is_finite(), "step {k}");
        assert!(
            (a.0 - b.0).abs() < 0.05e-6,
            "step {k}: TE {} vs {}",
            a.0,
            b.0
        );
        assert!(
            (a.1 - b.1).abs() < 1e-3 * force_scale,
            "step {k}: {} vs {}",
            a.1,
            b.1
        );
    }
    // One substep per call; a Jacobian every 10 substeps and after a call whose Newton
    // contracted slower than 0.2 (measured: 40 in all, at most one per call).
    assert_eq!(solver.step_count, 200);
    assert!(
        (20..=60).contains(&solver.jacobian_evaluations),
        "{}",
        solver.jacobian_evaluations
    );
    assert!(solver.factorizations <= solver.jacobian_evaluations);
    // Its Jacobian and its last contraction rate decide the next call: both in the state, a
    // restored state continues to the bit.
    let mut a = lumped::<inv::Values>();
    a.values.solver.method = 5;
    a.values.solver.fixed_step = 1e-3;
    a.initialize(0.0).unwrap();
    run(&mut a, 0.037, 1e-3);
    let mut bytes = Vec::new();
    a.save(&mut bytes);
    let mut b = lumped::<inv::Values>();
    b.load(&mut bytes.as_slice()).unwrap();
    let c = a.clone();
    run(&mut a, 0.08, 1e-3);
    run(&mut b, 0.08, 1e-3);
    let mut c = c;
    run(&mut c, 0.08, 1e-3);
    assert_eq!(a.values, b.values);
    assert_eq!(a.values, c.values);
    // At roller level two Newton iterations do not hold the friction and contacts even at
    // 2e-5 s substeps (the run diverges within a few ms; measured contraction rates 0.1, 0.1,
    // 1.3, 26 in the first four communication steps, the lumped model's 1.3 in its first and
    // below 0.7 after): the FMU says so before it fails.
    let mut m = Model::<inv::Values>::new();
    m.values.dynamics.model = 1;
    m.values.solver.method = 5;
    m.values.solver.fixed_step = 2e-5;
    m.initialize(0.0).unwrap();
    let mut notes = Vec::new();
    let mut failed = false;
    for k in 1..=200 {
        failed = m.step(k as f64 * 1e-3).is_err();
        notes.extend(m.take_notes());
        if failed {
            break;
        }
    }
    assert_eq!(warnings_with(&notes, "do not converge"), 1, "{notes:?}");
    eprintln!("roller level, fixed-step implicit at 2e-5 s: failed {failed}; {notes:?}");
}

/// The adaptive implicit method at roller level keeps its Jacobian in the state: a state
/// saved mid-run, serialized and restored into a fresh model, continues to the bit.
#[test]
fn implicit_roller_level_restores_bit_identically_with_its_jacobian() {
    let mut a = Model::<inv::Values>::new();
    a.values.dynamics.model = 1;
    a.values.solver.method = 2;
    a.values.solver.relative_tolerance = 1e-3;
    a.initialize(0.0).unwrap();
    run(&mut a, 0.02, 1e-3);
    assert!(a.values.solver.jacobian_evaluations > 0);
    let mut bytes = Vec::new();
    a.save(&mut bytes);
    let mut b = Model::<inv::Values>::new();
    b.load(&mut bytes.as_slice()).unwrap();
    run(&mut a, 0.03, 1e-3);
    run(&mut b, 0.03, 1e-3);
    assert_eq!(a.values, b.values);
    // The Jacobian counts continue from the state: none was evaluated for the restore.
    assert_eq!(
        a.values.solver.jacobian_evaluations,
        b.values.solver.jacobian_evaluations
    );
}

/// RK4 says when its fixed step is beyond its stability limit: the lumped real-time profile at
/// its default 2e-5 s stays within it over the whole default experiment, the roller level at
/// 1e-5 s does not (its fastest modes, the rollers' contact-damped axial and radial motion,
/// near 7e5 1/s, allow about 4e-6 s) and is warned about once, naming the step and the limit.
/// (Such a step is refused at initialization, scale_tests.rs: here it is set after
/// initializing at a stable one, in process, to reach the warning of a later call.)
#[test]
fn rk4_warns_once_beyond_its_stability_limit() {
    let mut m = lumped::<inv::Values>();
    m.values.solver.method = 1;
    m.initialize(0.0).unwrap();
    let notes = run_collecting(&mut m, 0.2, 1e-3);
    assert_eq!(warnings_with(&notes, "stability limit"), 0, "{notes:?}");
    let rk4_at = |h: f64| {
        let mut m = roller::<inv::Values>(1);
        m.values.solver.method = 1;
        m.values.solver.fixed_step = h.min(4e-6);
        m.initialize(0.0).unwrap();
        m.values.solver.fixed_step = h;
        m
    };
    let mut m = rk4_at(1e-5);
    let mut notes = Vec::new();
    for k in 1..=30 {
        let r = m.step(k as f64 * 1e-3);
        notes.extend(m.take_notes());
        if r.is_err() {
            break;
        }
    }
    assert_eq!(warnings_with(&notes, "stability limit"), 1, "{notes:?}");
    let text = notes
        .iter()
        .find_map(|n| match n {
            Note::Warning(t) if t.contains("stability limit") => Some(t.clone()),
            _ => None,
        })
        .unwrap();
    assert!(text.contains("solver.fixedStep = 0.00001 s"), "{text}");
    // The limit it names lies where the explicit method is known to hold (4e-6 s: stable
    // after the ramp, 5e-6 s: diverges with the flank friction).
    let limit: f64 = text
        .split("limit about ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap();
    eprintln!("RK4 stability limit at roller level: {limit:e} s");
    assert!(limit > 1e-6 && limit < 1e-5, "{limit}");
    // 5e-6 s is beyond it from the start; 1e-6 s stays within it throughout (the estimate
    // peaks near 1.4e6 1/s during the ramp: a limit of 1.9e-6 s, where 2e-6 s is warned about;
    // power iteration on a non-normal Jacobian may err high, so the warning errs on the safe
    // side).
    for (h, warnings) in [(5e-6, 1), (1e-6, 0)] {
        let mut m = rk4_at(h);
        let mut notes = Vec::new();
        for k in 1..=120 {
            let r = m.step(k as f64 * 1e-3);
            notes.extend(m.take_notes());
            if r.is_err() {
                break;
            }
        }
        let found = warnings_with(&notes, "stability limit");
        eprintln!("fixedStep {h:e}: {found} warning(s) {notes:?}");
        assert_eq!(found, warnings, "fixedStep {h}");
    }
}

/// The implicit methods differentiate the roller level roller by roller (each roller's own
/// contacts, the border's columns by full evaluations): the same Jacobian as plain finite
/// differences over every column, to finite-difference accuracy, with the rollers coupled to
/// one another through the border only (the declared structure holds), mid-ramp and after.
#[test]
fn the_roller_by_roller_jacobian_is_the_full_one() {
    for model in [1, 2] {
        let mut m = Model::<inv::Values>::new();
        m.values.dynamics.model = model;
        m.initialize(0.0).unwrap();
        for t in [0.05, 0.15] {
            run(&mut m, t, 1e-3);
            let held = Model::<inv::Values>::held(&m.values);
            let (worst, structured) = m.sim.as_ref().unwrap().jacobian_check(&held).unwrap();
            eprintln!(
                "model {model} at {t} s: largest difference {worst:e} of the row's largest entry"
            );
            assert!(structured, "model {model}: rollers coupled directly");
            assert!(worst < 1e-5, "model {model} at {t} s: {worst:e}");
        }
    }
}

// ---- Roller level (dynamics.model 1 and 2) ----

fn roller<V: Mechanism>(model: i32) -> Model<V> {
    let mut m = Model::<V>::new();
    m.values.dynamics_mut().model = model;
    m
}

#[test]
fn roller_level_mean_speeds_are_the_kinematic_ones() {
    // Seed 001 Table 3: the paper's multibody model is within 2 %. Ours: the travel speed is
    // locked by the threads and the spin by the gears, so both follow the rigid kinematics to
    // 1e-4; the orbit is held only by friction at the rolling pitch points while the flanks
    // slide, and lags it slightly (the rollers creep circumferentially). Deviations printed
    // for the validation page.
    let wn = 1200.0 * 2.0 * PI / 60.0;
    let mut m = roller::<inv::Values>(1);
    m.initialize(0.0).unwrap();
    let (w, orbit, spin, v) = averages(&mut m, 0.1, 0.2, 1e-4);
    eprintln!(
        "inverted: orbit {:+.4} %, spin {:+.4} %, travel {:+.5} %",
        100.0 * (orbit / (0.625 * wn) - 1.0),
        100.0 * (spin / (1.875 * wn) - 1.0),
        100.0 * (v / (wn * 4.5e-3 / (2.0 * PI)) - 1.0)
    );
    assert_relative_eq!(w, wn, max_relative = 1e-12);
    assert!(orbit < 0.625 * wn && orbit > 0.995 * 0.625 * wn, "{orbit}");
    // The nut body between its bearing and the engagement stretches by F / (E A) per metre
    // the screw travels away from it: the travel speed is the kinematic one times
    // (1 - F / (E A)).
    let ea = m.values.material.youngs_modulus * member_area_by_hand(&m.values.stage, false);
    assert_relative_eq!(
        v,
        wn * 4.5e-3 / (2.0 * PI) * (1.0 - 20e3 / ea),
        max_relative = 1e-5
    );
    // The roller gear meshes with the screw's gear, which does not turn: spin = 3 orbit.
    assert_relative_eq!(spin, 3.0 * orbit, max_relative = 1e-4);
    // Standard PRSM (27/9/45 mm): omega_c = omega_s d_s / (2 (d_s + d_r)), spin (d_n / d_r) omega_c.
    let mut m = roller::<std_::Values>(1);
    m.initialize(0.0).unwrap();
    let (w, orbit, spin, v) = averages(&mut m, 0.1, 0.2, 1e-4);
    eprintln!(
        "standard: orbit {:+.4} %, spin {:+.4} %, travel {:+.5} %",
        100.0 * (orbit / (w * 27.0 / 72.0) - 1.0),
        100.0 * (spin / (5.0 * w * 27.0 / 72.0) - 1.0),
        100.0 * (v / (w * 12.5e-3 / (2.0 * PI)) - 1.0)
    );
    // The screw side slides here (the rollers travel with the nut), and the orbit lags more.
    assert!(
        orbit < w * 27.0 / 72.0 && orbit > 0.99 * w * 27.0 / 72.0,
        "{orbit}"
    );
    // The ring gear in the nut (not turning) rolls the roller: spin relative to the cage
    // (d_n / d_r) orbit, the seeds' magnitude.
    assert_relative_eq!(spin, 5.0 * orbit, max_relative = 1e-4);
    // The screw shaft between its thrust bearing and the nut stretches as the nut travels
    // away: (1 - F / (E A)) of the kinematic speed.
    let ea = m.values.material.youngs_modulus * member_area_by_hand(&m.values.stage, true);
    assert_relative_eq!(
        v,
        w * 12.5e-3 / (2.0 * PI) * (1.0 - 20e3 / ea),
        max_relative = 1e-5
    );
}

#[test]
fn roller_level_two_stage_matches_seed003_theory() {
    let mut m = roller::<two::Values>(1);
    m.initialize(0.0).unwrap();
    run(&mut m, 1.8, 1e-3);
    let (x1, x2) = (m.values.intermediate.position, m.values.load.position);
    let (mut o1, mut o2, mut s1, mut s2, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut k = 1800;
    while m.time() < 2.7 - 1e-12 {
        k += 1;
        m.step(k as f64 * 1e-3).unwrap();
        o1 += m.values.stage1.roller_orbit_speed;
        o2 += m.values.stage2.roller_orbit_speed;
        s1 += m.values.stage1.roller_spin_speed;
        s2 += m.values.stage2.roller_spin_speed;
        n += 1.0;
    }
    // Seed 003 Table 2, theoretical column: 44.44 and 88.89 mm/s, 300 and 1500 deg/s.
    assert_relative_eq!(
        (m.values.intermediate.position - x1) / 0.9,
        800.0 / 360.0 * 20e-3,
        max_relative = 1e-3
    );
    assert_relative_eq!(
        (m.values.load.position - x2) / 0.9,
        2.0 * 800.0 / 360.0 * 20e-3,
        max_relative = 1e-3
    );
    // The orbit creeps slightly behind the kinematics while the screw-side flanks slide (see
    // roller_level_mean_speeds_are_the_kinematic_ones); the ring gears fix spin = 5 orbit.
    for (o, sp) in [(o1, s1), (o2, s2)] {
        assert_relative_eq!((o / n).to_degrees(), 300.0, max_relative = 5e-3);
        assert_relative_eq!(sp / o, 5.0, max_relative = 1e-4);
    }
}

#[test]
fn roller_level_energy_balance_closes() {
    for torque_driven in [false, true] {
        let mut m = roller::<inv::Values>(1);
        if torque_driven {
            m.values.drive.torque_driven = true;
            // Above the 18.25 N m the mechanism takes at 20 kN, so that it drives the load.
            m.values.drive.torque_command = 20.0;
        }
        m.initialize(0.0).unwrap();
        run(&mut m, 0.15, 1e-4);
        let drive = m.values.energy.drive_work;
        assert!(drive > 10.0, "{drive}");
        let r = energy_residual(&mut m);
        assert!(r.abs() < 1e-6, "relative residual {r} of {drive} J");
    }
    let mut m = roller::<std_::Values>(2);
    m.initialize(0.0).unwrap();
    run(&mut m, 0.12, 1e-4);
    let r = energy_residual(&mut m);
    assert!(r.abs() < 1e-6, "{r}");
    let mut m = roller::<two::Values>(1);
    m.initialize(0.0).unwrap();
    run(&mut m, 1.2, 1e-3);
    let r = energy_residual(&mut m);
    assert!(r.abs() < 1e-6, "{r}");
}

#[test]
fn overload_closes_the_gear_backlash_and_still_runs() {
    // At 120 kN (six times the rated load) the rollers float so far that the centre distance
    // closes the gears' backlash: both flanks touch. With only one flank counted, the mesh
    // force flipped sign at zero mesh displacement and DOPRI5's step fell to 1e-9 s near
    // t = 0.097 s (more than 10 million evaluations by t = 0.1 s). Counted, not timed: the
    // run must finish 0.2 s with the evaluations of an ordinary run, and its energy close.
    let mut m = roller::<inv::Values>(1);
    m.values.load.force = -120e3;
    m.initialize(0.0).unwrap();
    let mut k = 0;
    while m.time() < 0.2 - 1e-12 {
        k += 1;
        m.step(k as f64 * 1e-3).unwrap();
        let n = m.values.solver.rhs_evaluations;
        assert!(n < 2_000_000, "{n} evaluations by t = {}", m.time());
    }
    assert!(m.values.stage.thread_axial_force > 110e3);
    let r = energy_residual(&mut m);
    assert!(r.abs() < 1e-6, "relative residual {r}");
}

#[test]
fn roller_level_static_deflection_is_the_thread_models() {
    // Full load from the start at rest: each side of each roller carries F / n, and the
    // screw sits at the stage curve's deflection, as in the lumped model, to rounding.
    for model in [1, 2] {
        let mut m = roller::<inv::Values>(model);
        m.values.ramp.duration = 0.0;
        m.values.drive.speed_command = 0.0;
        m.initialize(0.0).unwrap();
        // The threads' deflection plus the nut body's between its bearing and the
        // engagement, F L_0 / (E A).
        let ea = m.values.material.youngs_modulus * member_area_by_hand(&m.values.stage, false);
        let l0 = m.values.stroke.start_position - m.values.stage.member_support_position;
        let expected = -m.elastic()[0].curve.deflection(20e3) - 20e3 * l0 / ea;
        assert_relative_eq!(
            m.values.transmission.transmission_error,
            expected,
            max_relative = 1e-6
        );
        let n = 9.0 * m.elastic()[0].screw_axial_to_normal;
        assert_relative_eq!(
            m.values.stage.screw_contact_force,
            20e3 / n,
            max_relative = 1e-6
        );
        // At rest it stays there (the contacts' damping and friction settle what is left).
        run(&mut m, 0.01, 1e-4);
        assert_relative_eq!(
            m.values.transmission.transmission_error,
            expected,
            max_relative = 1e-3
        );
    }
}

#[test]
fn one_roller_per_phase_group_equals_every_roller() {
    // Nine rollers on three starts with 45 screw gear teeth: three phase groups (rollers j,
    // j + 3, j + 6 share screw, nut and mesh phase). With every roller simulated, the rollers
    // of a group carry the same forces and the groups differ (their engaged ridge counts
    // differ); one roller per group is the same model, so the transmission error and its
    // statistics agree.
    let mut a = roller::<inv::Values>(1);
    let mut b = roller::<inv::Values>(2);
    a.initialize(0.0).unwrap();
    b.initialize(0.0).unwrap();
    assert_eq!(a.values.stage.phase_groups, 3);
    assert_eq!(a.sim.as_ref().unwrap().roller_stages()[0].simulated, 3);
    run(&mut a, 0.2, 1e-4);
    run(&mut b, 0.2, 1e-4);
    let (ta, tb) = (&a.values.transmission, &b.values.transmission);
    eprintln!(
        "TE {:e} {:e}, peak to peak {:e} {:e}, mean {:e} {:e}, spin order {:e} {:e}, engagement order {:e} {:e}",
        ta.transmission_error,
        tb.transmission_error,
        ta.transmission_error_peak_to_peak,
        tb.transmission_error_peak_to_peak,
        ta.transmission_error_mean,
        tb.transmission_error_mean,
        ta.transmission_error_spin_order,
        tb.transmission_error_spin_order,
        ta.transmission_error_engagement_order,
        tb.transmission_error_engagement_order
    );
    assert!(
        (ta.transmission_error - tb.transmission_error).abs() < 1e-9,
        "{} {}",
        ta.transmission_error,
        tb.transmission_error
    );
    assert!((ta.transmission_error_mean - tb.transmission_error_mean).abs() < 1e-9);
    let (pa, pb) = (
        ta.transmission_error_peak_to_peak,
        tb.transmission_error_peak_to_peak,
    );
    assert!((pa - pb).abs() < 1e-3 * pb, "peak to peak {pa} {pb}");
    let f = &b.roller_forces()[0];
    let g = &a.roller_forces()[0];
    for (k, r) in f.iter().enumerate() {
        assert_relative_eq!(r.screw_contact, f[k % 3].screw_contact, max_relative = 1e-6);
        assert_relative_eq!(r.nut_contact, f[k % 3].nut_contact, max_relative = 1e-6);
        assert_relative_eq!(r.nut_contact, g[k % 3].nut_contact, max_relative = 1e-4);
    }
    let (lo, hi) = f[..3].iter().fold((f64::MAX, f64::MIN), |(l, h), r| {
        (l.min(r.nut_contact), h.max(r.nut_contact))
    });
    assert!(hi - lo > 0.01 * hi, "the groups share alike: {lo} {hi}");
    assert_relative_eq!(
        a.values.stage.nut_contact_force,
        b.values.stage.nut_contact_force,
        max_relative = 1e-5
    );
}

#[test]
fn a_sides_force_at_fixed_approach_follows_the_engaged_ridge_count() {
    // Roller 0 of the inverted default (every roller simulated) held at a fixed thread
    // approach d on both sides while its axial position z moves it through one pitch of
    // thread phase: u_s = -z + P_r psi / 2 pi = d with psi = 2 pi (d + z) / P_r, u_n = -d.
    // The phase of both members' helices in the roller's frame is -z, the ridges sit at
    // -z + k P. Independent estimate: the ridges' engagement counted in the window of the
    // roller's threaded length L = 12 P with the raised-cosine ramps over the c = 0.75 mm end
    // chamfers, written out here: the side's normal force over its mean is N_eff / mean.
    let mut m = roller::<inv::Values>(2);
    m.initialize(0.0).unwrap();
    let held = Model::<inv::Values>::held(&m.values);
    let sim = m.sim.as_ref().unwrap();
    let y0 = sim.state().to_vec();
    let o = sim.roller_state_offset(0, 0);
    let (p, d) = (1.5e-3, 8e-6);
    let (l, c) = (12.0 * p, 0.75e-3);
    let count = |phase: f64| -> f64 {
        (-40..40)
            .map(|k| {
                let xi = phase + k as f64 * p;
                let into = xi.abs() - (0.5 * l - c);
                if into <= 0.0 {
                    1.0
                } else if into >= c {
                    0.0
                } else {
                    0.5 * (1.0 + (PI * into / c).cos())
                }
            })
            .sum()
    };
    let samples = 48;
    let (mut screw, mut nut, mut ridges) = (vec![], vec![], vec![]);
    for i in 0..samples {
        let z = p * i as f64 / samples as f64;
        let mut y = y0.clone();
        y[o + physics::roller_screw::rollers::roller::AXIAL] = z;
        y[o + physics::roller_screw::rollers::roller::SPIN] = 2.0 * PI * (d + z) / p;
        let f = sim.roller_forces_at(&held, &y);
        screw.push(f[0][0].screw_contact);
        nut.push(f[0][0].nut_contact);
        ridges.push(count(-z));
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (ms, mn, mr) = (mean(&screw), mean(&nut), mean(&ridges));
    assert_relative_eq!(mr, 11.5, max_relative = 1e-9);
    for i in 0..samples {
        assert_relative_eq!(screw[i] / ms, ridges[i] / mr, max_relative = 1e-9);
        assert_relative_eq!(nut[i] / mn, ridges[i] / mr, max_relative = 1e-9);
    }
    let span = |v: &[f64]| {
        v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
    };
    eprintln!(
        "side force fluctuation {:.4} (model) {:.4} (ridge count), calculated {:.4}",
        span(&screw) / ms,
        span(&ridges) / mr,
        m.values.stage.engagement_fluctuation
    );
    assert!(span(&ridges) / mr > 0.05);
    assert_relative_eq!(
        m.values.stage.engagement_fluctuation,
        span(&ridges) / mr,
        max_relative = 1e-3
    );
    // Off: constant.
    let mut m = roller::<inv::Values>(2);
    m.values.stage.discrete_engagement = false;
    m.initialize(0.0).unwrap();
    let sim = m.sim.as_ref().unwrap();
    let f: Vec<f64> = (0..8)
        .map(|i| {
            let z = p * i as f64 / 8.0;
            let mut y = y0.clone();
            y[o + physics::roller_screw::rollers::roller::AXIAL] = z;
            y[o + physics::roller_screw::rollers::roller::SPIN] = 2.0 * PI * (d + z) / p;
            sim.roller_forces_at(&held, &y)[0][0].screw_contact
        })
        .collect();
    assert!(span(&f) < 1e-12 * f[0], "{f:?}");
}

#[test]
fn roller_level_converges_as_the_tolerance_tightens() {
    let te = |rtol: f64| {
        let mut m = roller::<inv::Values>(1);
        m.values.solver.relative_tolerance = rtol;
        m.initialize(0.0).unwrap();
        run(&mut m, 0.06, 1e-3);
        m.values.transmission.transmission_error
    };
    let reference = te(1e-10);
    let errors: Vec<f64> = [1e-5, 1e-7]
        .iter()
        .map(|&r| (te(r) - reference).abs())
        .collect();
    assert!(errors[1] < errors[0], "{errors:?}");
    assert!(errors[1] < 1e-9, "{errors:?}");
}

#[test]
fn roller_level_save_and_load_continue_bit_identically() {
    for method in [0, 2] {
        let mut a = roller::<inv::Values>(1);
        a.values.solver.method = method;
        a.initialize(0.0).unwrap();
        run(&mut a, 0.03, 1e-4);
        let mut bytes = Vec::new();
        a.save(&mut bytes);
        let mut b = roller::<inv::Values>(1);
        b.load(&mut bytes.as_slice()).unwrap();
        run(&mut a, 0.04, 1e-4);
        run(&mut b, 0.04, 1e-4);
        let bits = |m: &Model<inv::Values>| -> Vec<u64> {
            m.simulation()
                .unwrap()
                .state()
                .iter()
                .map(|x| x.to_bits())
                .collect()
        };
        assert_eq!(bits(&a), bits(&b));
    }
}

/// The generated in-order walks (`visit`, `visit_mut`) agree with the table and with the
/// value-reference access, for every FMU.
#[test]
fn visits_walk_the_table_in_order() {
    fn check<V: Mechanism>() {
        let mut v = V::default();
        // Distinct values through the value references, read back through the walks.
        let vars = V::variables();
        for (k, info) in vars.iter().enumerate() {
            match info.ty {
                VarType::Real => *v.real_mut(info.vr).unwrap() = k as f64 + 0.5,
                VarType::Integer => *v.integer_mut(info.vr).unwrap() = k as i32,
                VarType::Boolean => *v.boolean_mut(info.vr).unwrap() = k % 2 == 1,
            }
        }
        let mut k = 0;
        v.visit(|x, causality| {
            let info = &vars[k];
            assert_eq!(causality, info.causality, "{}", info.name);
            let expected = match info.ty {
                VarType::Real => Value::Real(k as f64 + 0.5),
                VarType::Integer => Value::Integer(k as i32),
                VarType::Boolean => Value::Boolean(k % 2 == 1),
            };
            assert_eq!(x, expected, "{}", info.name);
            k += 1;
        });
        assert_eq!(k, vars.len());
        let mut k = 0usize;
        v.visit_mut(|slot| {
            match slot {
                Slot::Real(p) => *p = -(k as f64),
                Slot::Integer(p) => *p = -(k as i32),
                Slot::Boolean(p) => *p = k.is_multiple_of(2),
            }
            k += 1;
        });
        for (k, info) in vars.iter().enumerate() {
            match info.ty {
                VarType::Real => assert_eq!(v.real(info.vr), Some(-(k as f64))),
                VarType::Integer => assert_eq!(v.integer(info.vr), Some(-(k as i32))),
                VarType::Boolean => assert_eq!(v.boolean(info.vr), Some(k.is_multiple_of(2))),
            }
        }
    }
    check::<inv::Values>();
    check::<std_::Values>();
    check::<two::Values>();
}

/// A restored state shares the built plant (elastic thread model, roller parameters) of the
/// model it is restored into exactly when its parameters are bitwise the ones that plant was
/// built from; otherwise the plant is built from the state's parameters. Either way the
/// restored model continues as the saved one does, bit for bit (compared through the saved
/// bytes: every variable and the whole simulation state).
#[test]
fn restored_states_share_the_plant_only_with_the_same_parameters() {
    let saved = |m: &Model<inv::Values>| {
        let mut bytes = Vec::new();
        m.save(&mut bytes);
        bytes
    };
    let plant = |m: &Model<inv::Values>, n: &Model<inv::Values>| {
        m.simulation()
            .unwrap()
            .shares_plant(n.simulation().unwrap())
    };
    let mut a = roller::<inv::Values>(1);
    a.initialize(0.0).unwrap();
    run(&mut a, 0.01, 1e-4);
    let bytes = saved(&a);

    // Into the model it came from: the plant is shared, nothing rebuilt.
    let mut b = a.restored(&mut bytes.as_slice()).unwrap();
    assert!(plant(&b, &a));
    assert_eq!(saved(&b), bytes);

    // Into a model built with another load mass and fewer engaged threads (another thread
    // model): the state's parameters win and the plant is built from them.
    let mut other = roller::<inv::Values>(1);
    other.values.load.mass = 8.0;
    other.values.stage.engaged_threads = 10;
    other.initialize(0.0).unwrap();
    run(&mut other, 0.01, 1e-4);
    let mut c = other.restored(&mut bytes.as_slice()).unwrap();
    assert!(!plant(&c, &other));
    assert_eq!(c.values.load.mass, 5.0);
    assert_eq!(c.values.stage.engaged_threads, 12);
    assert_eq!(saved(&c), bytes);
    // The other parameters do change the run (a plant wrongly shared would show below).
    assert_ne!(
        other.values.stage.thread_axial_force.to_bits(),
        a.values.stage.thread_axial_force.to_bits()
    );

    // A tunable parameter changed since the plant was built: not those parameters, so the
    // plant is built again (conservative: the rule is the exact parameters).
    let mut tuned = a.clone();
    tuned.values.strength.required_safety_factor += 0.5;
    let d = a.restored(&mut saved(&tuned).as_slice()).unwrap();
    assert!(!plant(&d, &a));

    // Into a model never initialized (no plant to share): built, and the same state.
    let fresh = roller::<inv::Values>(1);
    let mut e = fresh.restored(&mut bytes.as_slice()).unwrap();
    assert_eq!(saved(&e), bytes);

    for m in [&mut a, &mut b, &mut c, &mut e] {
        run(m, 0.015, 1e-4);
    }
    let end = saved(&a);
    assert_ne!(end, bytes);
    assert_eq!(saved(&b), end, "restored sharing the plant");
    assert_eq!(saved(&c), end, "restored into a model of other parameters");
    assert_eq!(saved(&e), end, "restored into a new model");

    // Non-finite values are refused on both paths: an input (the parameters being those of
    // a's plant, it would share it) and a parameter (it would be built).
    let mut bad = a.clone();
    bad.values.load.force = f64::NAN;
    let e = a.restored(&mut saved(&bad).as_slice()).err().unwrap();
    assert!(e.contains("load.force is not finite"), "{e}");
    let mut bad = a.clone();
    bad.values.stage.pitch = f64::INFINITY;
    let e = a.restored(&mut saved(&bad).as_slice()).err().unwrap();
    assert!(e.contains("pitch is not finite"), "{e}");

    // A state whose variable map claims one more value is refused (it runs out of bytes),
    // as is one that claims one fewer (bytes left over or misread flags).
    // The bitmap's bytes follow the table length and the bitmap's length (varints).
    let n = inv::VARIABLES.len();
    let mut prefix = Vec::new();
    physics::ode::codec::put(&mut prefix, &(n as u32, n.div_ceil(8)));
    let map = prefix.len();
    assert_eq!(bytes[..map], prefix[..]);
    let mut more = bytes.clone();
    let k = (0..inv::VARIABLES.len())
        .find(|&k| more[map + k / 8] & (1 << (k % 8)) == 0)
        .unwrap();
    more[map + k / 8] |= 1 << (k % 8);
    assert!(a.restored(&mut more.as_slice()).is_err());
    let mut fewer = bytes.clone();
    let k = (0..inv::VARIABLES.len())
        .find(|&k| fewer[map + k / 8] & (1 << (k % 8)) != 0)
        .unwrap();
    fewer[map + k / 8] &= !(1 << (k % 8));
    let mut rest = fewer.as_slice();
    assert!(a.restored(&mut rest).is_err() || !rest.is_empty());

    // A value moved to another kind's sequence (a Real saved as an Integer, the map and the
    // total count intact) is refused.
    use physics::ode::codec;
    type Saved = (u32, Vec<u8>, Vec<f64>, Vec<i32>, Vec<bool>);
    let mut rest = bytes.as_slice();
    let (len, changed, mut reals, mut integers, booleans): Saved = codec::take(&mut rest).unwrap();
    reals.pop().unwrap();
    integers.push(0);
    let mut kind = Vec::new();
    codec::put(&mut kind, &(len, changed, reals, integers, booleans));
    kind.extend_from_slice(rest);
    let e = a.restored(&mut kind.as_slice()).err().unwrap();
    assert!(e.contains("variable map is corrupt"), "{e}");
}

#[test]
fn implicit_and_explicit_agree_at_roller_level() {
    let te = |method: i32| {
        let mut m = roller::<inv::Values>(1);
        m.values.solver.method = method;
        m.values.solver.relative_tolerance = 1e-8;
        m.initialize(0.0).unwrap();
        run(&mut m, 0.03, 1e-3);
        m.values.transmission.transmission_error
    };
    let (a, b) = (te(0), te(2));
    assert!((a - b).abs() < 2e-9, "{a} {b}");
}

#[test]
fn friction_sets_the_efficiency() {
    // Without friction only the contact dampers take power: efficiency near one. With seed
    // 001's coefficients the nut side slides along its flank (the screw side rolls), so the losses
    // follow mu_d; a larger mu_d lowers the efficiency.
    let eff = |mu_s: f64, mu_d: f64| {
        let mut m = roller::<inv::Values>(1);
        m.values.dynamics.static_friction = mu_s;
        m.values.dynamics.dynamic_friction = mu_d;
        m.initialize(0.0).unwrap();
        run(&mut m, 0.2, 1e-3);
        m.values.energy.efficiency
    };
    let (none, seed, more) = (eff(0.0, 0.0), eff(0.15, 0.10), eff(0.2, 0.15));
    // (the window's ratio of works also holds the small change of stored energy: 1 to 1e-6)
    assert!(none > 0.99 && none < 1.0 + 1e-6, "{none}");
    assert!(
        seed < none - 0.05 && more < seed - 0.02,
        "{none} {seed} {more}"
    );
}

/// Efficiency over [t_a, t_b] from the works: out / in, forward or back-driven.
fn window_efficiency<V: Mechanism>(m: &mut Model<V>, t_a: f64, t_b: f64, h: f64) -> f64 {
    let works = |m: &Model<V>| {
        let get = |name: &str| {
            let info = V::variables().iter().find(|i| i.name == name).unwrap();
            m.values.real(info.vr).unwrap()
        };
        (get("energy.driveWork"), get("energy.loadWork"))
    };
    run(m, t_a, h);
    let (d0, l0) = works(m);
    run(m, t_b, h);
    let (d1, l1) = works(m);
    let (dd, dl) = (d1 - d0, l1 - l0);
    if dd > 0.0 {
        -dl / dd
    } else {
        -dd / dl
    }
}

/// The closed-form efficiency (physics::roller_screw::efficiency) of a model's stages, forward and back:
/// the stages in series share the load, so 1/eta = sum (v_i / v) / eta_i.
fn closed_form<V: Mechanism>(m: &Model<V>, w: f64, f: f64, mu: f64) -> (f64, f64) {
    let sim = m.sim.as_ref().unwrap();
    let es: Vec<_> = sim
        .roller_stages()
        .iter()
        .map(|st| physics::roller_screw::efficiency::stage_efficiency(st, w, f, mu, 1e-3))
        .collect();
    let v: f64 = es.iter().map(|e| e.speed).sum();
    let fwd = v / es.iter().map(|e| e.speed / e.forward).sum::<f64>();
    let back = es.iter().map(|e| e.speed * e.backward).sum::<f64>() / v;
    (fwd, back)
}

#[test]
fn efficiency_follows_the_closed_form_of_the_flank_kinematics() {
    // The roller level (every force from the contacts, the gears, journals and washers
    // included) against the closed form of physics::roller_screw::efficiency (the flank kinematics, the
    // friction law, the statics of one roller), driving forward and back-driven (speed
    // reversed, the load pushing), at seed 001's friction and at half of it. Printed for the
    // validation page.
    fn check<V: Mechanism>(name: &str, w: f64, f: f64, t_a: f64, t_b: f64, h: f64) {
        for mu in [0.1, 0.05] {
            let mut etas = [0.0; 2];
            let mut forms = (0.0, 0.0);
            for (k, sense) in [1.0, -1.0].into_iter().enumerate() {
                let mut m = roller::<V>(1);
                m.values.dynamics_mut().dynamic_friction = mu;
                m.values.dynamics_mut().static_friction = 1.5 * mu;
                m.values.drive_mut().speed_command *= sense;
                m.initialize(0.0).unwrap();
                etas[k] = window_efficiency(&mut m, t_a, t_b, h);
                forms = closed_form(&m, w, f, mu);
            }
            eprintln!(
                "{name} mu {mu}: forward {:.4} (closed form {:.4}), back-driven {:.4} ({:.4})",
                etas[0], forms.0, etas[1], forms.1
            );
            // What the closed form leaves out: the creep law's rolling reduction of the
            // sliding traction (1-3 % of the sliding loss), the gears, journals and washers,
            // and the vibration. Back-driven, both flanks of the sliding side carry load and
            // slide, and the blend of their geometry in the model adds to the difference.
            assert!(
                (etas[0] - forms.0).abs() < 4e-3,
                "{name} {mu}: {etas:?} {forms:?}"
            );
            assert!(
                (etas[1] - forms.1).abs() < 1e-2,
                "{name} {mu}: {etas:?} {forms:?}"
            );
        }
    }
    let rpm = 2.0 * PI / 60.0;
    check::<inv::Values>("inverted", 1200.0 * rpm, 20e3, 0.1, 0.2, 1e-3);
    check::<std_::Values>("standard", 1200.0 * rpm, 20e3, 0.1, 0.2, 1e-3);
    check::<two::Values>("two-stage", 800f64.to_radians(), 100e3, 0.9, 2.7, 1e-2);
}

#[test]
fn a_self_locking_screw_holds_its_load() {
    // With friction this high the closed form's back-driven efficiency is negative: the load
    // cannot turn the screw back. Torque-driven with no torque and the load pushing the way
    // it would back-drive, the lumped lossy gear and the roller level both hold the member
    // (it creeps at most at the friction law's static slip speed, 1 mm/s), where seed 001's
    // friction lets the same load run it back.
    for model in [0, 1] {
        let run_with = |mu: f64| {
            let mut m = Model::<inv::Values>::new();
            m.values.dynamics.model = model;
            m.values.drive.torque_driven = true;
            m.values.drive.torque_command = 0.0;
            m.values.load.force = 5e3;
            m.values.dynamics.static_friction = 1.2 * mu;
            m.values.dynamics.dynamic_friction = mu;
            m.initialize(0.0).unwrap();
            run(&mut m, 0.1, 1e-3);
            (
                m.values.load.velocity,
                m.values.energy.back_driven_efficiency,
                energy_residual_of_the_work(&mut m),
            )
        };
        let (v_lock, eta_lock, r_lock) = run_with(0.6);
        let (v_free, eta_free, _) = run_with(0.1);
        assert!(eta_lock < 0.0 && eta_free > 0.5, "{eta_lock} {eta_free}");
        assert!(v_lock.abs() < 1e-3, "model {model}: creeps at {v_lock} m/s");
        assert!(v_free > 0.01, "model {model}: back-driven at {v_free} m/s");
        assert!(
            r_lock.abs() < 1e-6,
            "model {model}: energy residual {r_lock}"
        );
    }
}

#[test]
fn back_driving_under_an_assisting_load() {
    // Torque-driven with no motor torque and the load pushing: the screw drives the nut
    // backwards through the threads (a PRSM is not self-locking); friction slows it.
    let run_for = |mu: f64| {
        let mut m = roller::<inv::Values>(1);
        m.values.drive.torque_driven = true;
        m.values.drive.torque_command = 0.0;
        m.values.load.force = 5e3;
        m.values.dynamics.static_friction = mu * 1.5;
        m.values.dynamics.dynamic_friction = mu;
        m.initialize(0.0).unwrap();
        run(&mut m, 0.02, 1e-3);
        let e = &m.values.energy;
        let residual = e.drive_work + e.load_work - e.dissipated - (e.stored - m.stored_at_start());
        (
            m.values.load.velocity,
            m.values.drive.speed,
            residual,
            e.load_work,
        )
    };
    let (v0, w0, _, _) = run_for(1e-4);
    let (v, w, r, load) = run_for(0.1);
    assert!(v > 0.0 && w > 0.0, "{v} {w}");
    assert!(v < v0 && w < w0, "friction slows back-driving: {v} < {v0}");
    assert!(r.abs() < 1e-6 * load, "{r} {load}");
}

#[test]
fn meshing_impact_excites_the_gears_and_the_transmission_error() {
    // Seed 000's meshing impact: a pulse at every tooth engagement raises the gear forces'
    // peaks and the transmission error's band; the energy it feeds in is in the account.
    let run_with = |v_m: f64| {
        let mut m = roller::<inv::Values>(1);
        m.values.stage.gear_impact_velocity = v_m;
        m.initialize(0.0).unwrap();
        let mut peak = 0.0f64;
        let mut k = 0;
        while m.time() < 0.2 - 1e-12 {
            k += 1;
            m.step(k as f64 * 1e-4).unwrap();
            if m.time() > 0.15 {
                peak = peak.max(
                    m.values
                        .stage
                        .gear_force_left
                        .abs()
                        .max(m.values.stage.gear_force_right.abs()),
                );
            }
        }
        (
            peak,
            m.values.transmission.transmission_error_peak_to_peak,
            energy_residual(&mut m),
        )
    };
    let (g0, te0, _) = run_with(0.0);
    let (g1, te1, r1) = run_with(0.05);
    assert!(g1 > g0 + 5.0, "gear force peak {g0} -> {g1}");
    assert!(te1 > te0, "TE band {te0} -> {te1}");
    assert!(r1.abs() < 1e-6, "{r1}");
}

#[test]
fn every_roller_of_the_two_stage_fits_and_runs() {
    // 11 + 10 rollers with their own states: 351 states.
    let mut m = roller::<two::Values>(2);
    m.initialize(0.0).unwrap();
    run(&mut m, 0.05, 1e-3);
    let r = energy_residual(&mut m);
    assert!(r.abs() < 1e-6, "{r}");
    assert_eq!(m.roller_forces()[0].len(), 11);
    assert_eq!(m.roller_forces()[1].len(), 10);
    // Too many rollers for the state vector: refused with a message, not a panic.
    let mut m = roller::<two::Values>(2);
    m.values.stage2.roller_count = 40;
    m.values.stage2.roller_pitch_diameter = 8e-3;
    m.values.stage2.roller_gear_teeth = 8;
    m.values.stage2.journal_diameter = 5e-3;
    let e = m.initialize(0.0).unwrap_err();
    assert!(e.contains("states"), "{e}");
}

#[test]
fn two_stage_couples_through_bearing_and_hexagon() {
    // Compliant coupling (default): the thrust bearing carries the load, the hexagon the
    // secondary stage's torque F L_2 / (2 pi) over its efficiency; the rigid coupling (both
    // stiffnesses 0) runs the same kinematics.
    let mut m = roller::<two::Values>(1);
    m.initialize(0.0).unwrap();
    run(&mut m, 1.8, 1e-3);
    let im = &m.values.intermediate;
    assert_relative_eq!(im.bearing_force, 100e3, max_relative = 0.02);
    let ideal = 100e3 * 20e-3 / (2.0 * PI);
    assert!(
        im.hexagon_torque > ideal && im.hexagon_torque < 1.25 * ideal,
        "{}",
        im.hexagon_torque
    );
    assert!(energy_residual(&mut m).abs() < 1e-6);
    let mut rigid = roller::<two::Values>(1);
    rigid.values.intermediate.bearing_stiffness = 0.0;
    rigid.values.intermediate.hexagon_stiffness = 0.0;
    rigid.initialize(0.0).unwrap();
    run(&mut rigid, 1.8, 1e-3);
    assert_eq!(rigid.values.intermediate.bearing_force, 0.0);
    let (a, b) = (m.values.load.position, rigid.values.load.position);
    // Same travel; the compliant bearing adds its deflection, 100 kN / 2000 N/um = 50 um.
    assert!((a - b).abs() < 80e-6 && (a - b).abs() > 20e-6, "{a} {b}");
}

#[test]
fn the_inverted_nut_side_slides_and_the_screw_side_rolls() {
    // The flank kinematics at work (physics.md, Thread contact kinematics): the nut side's
    // contact point sits 0.476 mm off the line of centres, and the nut side slides along its
    // flank at the screw speed over sin(beta), 127 mm/s; the screw side's helices are
    // parallel, its contact on the line of centres, and it rolls with spin only. The nut
    // side's friction is the creep law's steady sliding value
    // mu_d N |v| / (|v| + mu_d s0 V_roll / L) times Johnson's slide-and-spin factor phi_F.
    let mut m = roller::<inv::Values>(1);
    m.initialize(0.0).unwrap();
    run(&mut m, 0.2, 1e-3);
    let sim = m.sim.as_ref().unwrap();
    let st = &sim.roller_stages()[0];
    // The stage outputs are means over the representative rollers (one per phase group,
    // whose engaged ridge counts differ): compare with the same means.
    let forces = &sim.roller_forces()[0];
    let (out_nut, out_screw) = (
        ThreadSideForces::mean(forces.iter().map(|x| &x.nut)),
        ThreadSideForces::mean(forces.iter().map(|x| &x.screw)),
    );
    assert_relative_eq!(st.flanks[1][0].offset[1], 0.476e-3, max_relative = 2e-3);
    assert!(st.flanks[0][0].offset[1].abs() < 1e-9);
    let wn = 1200.0 * 2.0 * PI / 60.0;
    let e = physics::roller_screw::efficiency::stage_efficiency(st, wn, 20e3, 0.1, 1e-3);
    let v_screw = wn * 4.5e-3 / (2.0 * PI);
    assert_relative_eq!(
        e.sides[1].slip,
        v_screw / (PI / 4.0).sin(),
        max_relative = 2e-3
    );
    assert!(e.sides[0].slip < 1e-6, "{}", e.sides[0].slip);
    let (rn, rr) = (18.75e-3, 3.75e-3);
    let v_roll = 0.5 * (rn * (wn - 0.625 * wn) + rr * 1.875 * wn);
    let d = &m.values.dynamics;
    let slide = e.sides[1].slip;
    let v_c = d.dynamic_friction * d.creep_length * v_roll / d.rolling_length;
    let kappa = e.sides[1].kappa;
    let (phi_f, _) = physics::roller_screw::flank::SpinSlide::get().at(kappa);
    let n_nut = out_nut.normal;
    let expected = d.dynamic_friction * n_nut * slide / (slide + v_c) * phi_f;
    let s = &m.values.stage;
    assert_relative_eq!(s.nut_friction_force, expected, max_relative = 2e-2);
    // The screw side rolls: its translational traction is tiny, its spin moment is not.
    assert!(
        s.screw_friction_force < 0.002 * s.screw_contact_force,
        "{}",
        s.screw_friction_force
    );
    assert!(out_screw.spin_moment > 0.0);
    // The loaded flanks of the two sides are parallel, so the nut flank's friction, which
    // lies in that flank, is taken by the screw side's back flank: N_b = f / sin(2 beta).
    let back = out_screw.flanks[0].min(out_screw.flanks[1]);
    assert_relative_eq!(back, s.nut_friction_force, max_relative = 5e-2);
    // The closed form's normal forces (that statics) against the model's.
    assert_relative_eq!(e.sides[1].normal, n_nut, max_relative = 1e-2);
    // The same figures as FMU variables.
    assert_relative_eq!(s.nut_contact_offset, 0.476e-3, max_relative = 2e-3);
    assert!(s.screw_contact_offset < 1e-9, "{}", s.screw_contact_offset);
    assert_relative_eq!(s.screw_back_flank_force, back, max_relative = 1e-12);
    assert_relative_eq!(s.nut_sliding_speed, slide, max_relative = 1e-2);
    assert!(s.screw_sliding_speed < 1e-3, "{}", s.screw_sliding_speed);
    assert_relative_eq!(
        s.screw_spin_moment,
        out_screw.spin_moment,
        max_relative = 1e-12
    );
    let (fr, ft, fa) = (
        s.nut_friction_radial,
        s.nut_friction_tangential,
        s.nut_friction_axial,
    );
    // Along the flank: radial and axial alike at 45 deg, a little circumferential.
    assert_relative_eq!(fr.abs(), fa.abs(), max_relative = 2e-2);
    assert!(ft.abs() < 0.1 * fr.abs(), "{fr} {ft} {fa}");
}

#[test]
fn gears_that_cannot_mesh_are_refused() {
    // A ring gear with fewer teeth than the roller gear has no real contact ratio.
    let mut m = roller::<std_::Values>(1);
    m.values.stage.mating_gear_teeth = 10;
    let e = m.initialize(0.0).unwrap_err();
    assert!(e.contains("contact ratio"), "{e}");
}

// ----- Operating envelope (issue 9 item 3): stroke, speed, load -----

/// The warnings among `notes` that contain `what`.
fn warnings_with(notes: &[Note], what: &str) -> usize {
    notes
        .iter()
        .filter(|n| matches!(n, Note::Warning(t) if t.contains(what)))
        .count()
}

/// Runs to `t_end` in steps of `h`, collecting every note raised on the way.
fn run_collecting<V: Mechanism>(m: &mut Model<V>, t_end: f64, h: f64) -> Vec<Note> {
    let mut notes = m.take_notes();
    let mut k = (m.time() / h).round() as u64;
    while m.time() < t_end - 1e-12 {
        k += 1;
        m.step((k as f64 * h).min(t_end)).unwrap();
        notes.extend(m.take_notes());
    }
    notes
}

/// Energy residual against the larger of drive and load work (a back-driving run with no
/// torque command does no drive work).
fn energy_residual_of_the_work<V: Mechanism>(m: &mut Model<V>) -> f64 {
    let drive = m.values.energy_mut().drive_work;
    let load = m.values.energy_mut().load_work;
    let r = energy_residual(m) * drive.abs().max(1e-30);
    r / drive.abs().max(load.abs())
}

#[test]
fn back_driving_run_stops_at_the_backward_end_stop_and_warns_once() {
    // Inverted PRSM torque-driven with no torque: the 20 kN load back-drives it from 2 mm
    // before the backward stop; lumped (friction as a lossy gear) and roller level.
    for model in [0, 1] {
        let mut m = Model::<inv::Values>::new();
        m.values.dynamics.model = model;
        m.values.drive.torque_driven = true;
        m.values.drive.torque_command = 0.0;
        m.values.ramp.duration = 0.0;
        m.values.stroke.start_position = 2e-3;
        // Tight enough that the account's residual is the stop's, were it missing, and not
        // the integrator's (the member bounces on the stop at about 250 Hz).
        m.values.solver.relative_tolerance = 1e-10;
        m.initialize(0.0).unwrap();
        assert_eq!(m.values.stroke.stop_force, 0.0, "free at the start");
        let notes = run_collecting(&mut m, 0.3, 1e-3);
        assert_eq!(
            warnings_with(&notes, "end stop reached at the backward end"),
            1,
            "model {model}: {notes:?}"
        );
        assert_eq!(warnings_with(&notes, "forward end"), 0, "{notes:?}");
        let st = m.values.stroke.clone();
        // At rest against the stop: the stop carries the load, the member sits a few um in.
        assert!(
            st.remaining_backward < 0.0 && st.remaining_backward > -100e-6,
            "model {model}: remaining backward {}",
            st.remaining_backward
        );
        assert_relative_eq!(
            st.remaining_forward + st.remaining_backward,
            st.length,
            max_relative = 1e-12
        );
        assert!(
            st.stop_force > 10e3,
            "the stop pushes back: {}",
            st.stop_force
        );
        assert!(m.values.energy.load_work > 30.0, "the load did the work");
        assert!(
            m.values.energy.dissipated > 0.1 * m.values.energy.load_work,
            "the stop's damper took a good part of it: {}",
            m.values.energy.dissipated
        );
        let r = energy_residual_of_the_work(&mut m);
        assert!(r.abs() < 1e-6, "model {model}: energy residual {r}");
        // The stop's penetration is what the position lost beyond the stroke.
        let x = m.values.load.position;
        assert_relative_eq!(x, -2e-3 + st.remaining_backward, max_relative = 1e-12);
    }
}

#[test]
fn forward_stop_in_the_two_stage_and_the_standard_screw() {
    // Torque-driven forward into the forward stop from 1 mm before it (lumped): the warning
    // names the forward end, the stop's energy keeps the account closed.
    fn check<V: Mechanism>(torque: f64) {
        let mut m = lumped::<V>();
        m.values.drive_mut().torque_driven = true;
        m.values.drive_mut().torque_command = torque;
        m.values.load_mut().force = 0.0;
        m.values.ramp_mut().duration = 0.0;
        m.update_calculated();
        let length = m.values.stroke().length;
        m.values.stroke_mut().start_position = length - 1e-3;
        m.values.solver_mut().relative_tolerance = 1e-10;
        m.initialize(0.0).unwrap();
        let notes = run_collecting(&mut m, 0.3, 1e-3);
        assert_eq!(
            warnings_with(&notes, "end stop reached at the forward end"),
            1,
            "{notes:?}"
        );
        let fwd = m.values.stroke().remaining_forward;
        assert!(fwd < 0.0 && fwd > -1e-4, "remaining forward {fwd}");
        let r = energy_residual(&mut m);
        assert!(r.abs() < 1e-6, "energy residual {r}");
    }
    check::<std_::Values>(2.0);
    check::<two::Values>(200.0);
}

#[test]
fn default_runs_stay_inside_the_envelope() {
    // The control: the default experiments reach no stop, speed or load limit.
    fn check<V: Mechanism>(t_end: f64, h: f64) {
        let mut m = lumped::<V>();
        m.initialize(0.0).unwrap();
        let notes = run_collecting(&mut m, t_end, h);
        for what in [
            "end stop",
            "critical",
            "speed factor",
            "static load capacity",
        ] {
            assert_eq!(warnings_with(&notes, what), 0, "{what}: {notes:?}");
        }
        assert!(m.values.stroke().remaining_forward > 0.0);
        assert!(m.values.rating_mut().life > 1e6);
    }
    check::<inv::Values>(0.2, 1e-3);
    check::<std_::Values>(0.2, 1e-3);
    check::<two::Values>(2.7, 1e-2);
}

#[test]
fn speed_of_10000_rad_s_passes_the_permissible_speed_and_the_speed_factor_once() {
    fn check<V: Mechanism>() {
        let mut m = lumped::<V>();
        m.values.drive_mut().speed_command = 10_000.0;
        // A short ramp, so that the member stays inside the stroke over the run.
        m.values.ramp_mut().duration = 0.01;
        m.initialize(0.0).unwrap();
        let critical = m.values.speed().critical_speed;
        assert!(critical > 100.0 && critical < 10_000.0, "{critical}");
        let notes = run_collecting(&mut m, 0.008, 2e-4);
        // The whirl limit applies to a screw that turns: not the inverted PRSM's, whose
        // speed factor governs (issue 23).
        let turns = !matches!(
            m.values.roller_layout(0).screw.rotation,
            rollers::Rotation::Fixed
        );
        assert_eq!(
            warnings_with(&notes, "critical (whirling) speed"),
            usize::from(turns),
            "{notes:?}"
        );
        let sp = m.values.speed();
        let by_factor = sp.speed_factor_limit / m.values.stage(V::STAGES - 1).screw_pitch_diameter;
        let expected = if turns {
            (0.8 * critical).min(by_factor)
        } else {
            by_factor
        };
        assert_relative_eq!(sp.permissible_speed, expected, max_relative = 1e-12);
        assert_eq!(warnings_with(&notes, "speed factor"), 1, "{notes:?}");
        assert_eq!(warnings_with(&notes, "end stop"), 0, "{notes:?}");
        let s = m.values.stage(V::STAGES - 1).screw_pitch_diameter;
        assert_relative_eq!(
            m.values.speed().speed_factor,
            m.values.drive().speed.abs() * s,
            max_relative = 1e-12
        );
    }
    check::<inv::Values>();
    check::<std_::Values>();
    check::<two::Values>();
}

#[test]
fn critical_speed_is_the_beam_formula_of_the_root_section() {
    // Inverted default: d_root = 22.5 - 2 0.23 1.5 mm, L = 300 mm, pinned-pinned:
    // omega = pi^2 / L^2 (d_root / 4) sqrt(E / rho).
    let mut m = lumped::<inv::Values>();
    m.values.speed.support_factor = PI * PI;
    m.update_calculated();
    let d = 22.5e-3 - 2.0 * 0.23 * 1.5e-3;
    let hand = PI * PI / (0.3 * 0.3) * (d / 4.0) * (212e9f64 / 7850.0).sqrt();
    assert_relative_eq!(m.values.speed.critical_speed, hand, max_relative = 1e-12);
    // Fixed-fixed supports raise it by 22.373 / 9.870.
    m.values.speed.support_factor = 22.373;
    m.update_calculated();
    assert_relative_eq!(
        m.values.speed.critical_speed,
        hand * 22.373 / (PI * PI),
        max_relative = 1e-12
    );
}

#[test]
fn gear_natural_frequency_is_seed000s_omega_of_the_roller_gear() {
    // Inverted default, by hand: external 15/45 teeth, m 0.5 mm, 20 deg; the roller a steel
    // cylinder of the pitch diameter over threads and gears plus two journals.
    let mut m = lumped::<inv::Values>();
    m.update_calculated();
    let s = m.values.stage.clone();
    let (mm, a) = (0.5e-3, 20f64.to_radians());
    let (r1, r2) = (0.5 * 15.0 * mm, 0.5 * 45.0 * mm);
    let (rb1, rb2) = (r1 * a.cos(), r2 * a.cos());
    let eps = (((r1 + mm).powi(2) - rb1 * rb1).sqrt() + ((r2 + mm).powi(2) - rb2 * rb2).sqrt()
        - (r1 + r2) * a.sin())
        / (PI * mm * a.cos());
    let rho = m.values.material.density;
    let (r, rj) = (3.75e-3, 0.5 * s.journal_diameter);
    let body = rho * PI * r * r * (12.0 * 1.5e-3 + 2.0 * s.gear_face_width);
    let journals = 2.0 * rho * PI * rj * rj * s.journal_diameter;
    let polar = 0.5 * body * r * r + 0.5 * journals * rj * rj;
    let k = s.gear_tooth_stiffness * s.gear_face_width * eps;
    let hand = (k * rb1 * rb1 / polar).sqrt();
    assert_relative_eq!(s.gear_natural_frequency, hand, max_relative = 1e-12);
    // omega^2 goes with the tooth stiffness and against the density.
    m.values.stage.gear_tooth_stiffness *= 4.0;
    m.values.material.density *= 9.0;
    m.update_calculated();
    assert_relative_eq!(
        m.values.stage.gear_natural_frequency,
        hand * 2.0 / 3.0,
        max_relative = 1e-12
    );
}

#[test]
fn load_above_the_static_capacity_warns_once() {
    for model in [0, 1] {
        let mut m = Model::<inv::Values>::new();
        m.values.dynamics.model = model;
        m.values.drive.speed_command = 0.0;
        m.values.load.force = -60e3;
        m.values.ramp.duration = 0.01;
        m.initialize(0.0).unwrap();
        let capacity = m.values.rating.static_load;
        assert!(capacity > 20e3 && capacity < 60e3, "{capacity}");
        let notes = run_collecting(&mut m, 0.02, 1e-3);
        assert_eq!(
            warnings_with(&notes, "exceeds the static load capacity"),
            1,
            "model {model}: {notes:?}"
        );
        // The peak pressure output passes the allowable once the load passes the capacity.
        assert!(m.values.stage.max_contact_pressure > m.values.material.allowable_pressure);
    }
    // Consistency: at the capacity itself, the lumped model's peak pressure is the allowable.
    let mut m = lumped::<inv::Values>();
    m.values.drive.speed_command = 0.0;
    m.values.ramp.duration = 0.0;
    m.initialize(0.0).unwrap();
    let capacity = m.values.rating.static_load;
    let mut m = lumped::<inv::Values>();
    m.values.drive.speed_command = 0.0;
    m.values.ramp.duration = 0.0;
    m.values.load.force = -capacity;
    m.initialize(0.0).unwrap();
    assert_relative_eq!(
        m.values.stage.max_contact_pressure,
        m.values.material.allowable_pressure,
        max_relative = 1e-6
    );
}

#[test]
fn rating_life_follows_the_cubic_mean_load_of_the_run() {
    // No ramp, constant 20 kN at 1200 rpm: F_m = 20 kN, L10 = (C_a / F_m)^3 10^6, and the
    // life in time at the run's mean speed.
    let mut m = lumped::<inv::Values>();
    m.values.ramp.duration = 0.0;
    m.initialize(0.0).unwrap();
    run(&mut m, 0.1, 1e-3);
    let r = &m.values.rating;
    assert_relative_eq!(r.mean_load, 20e3, max_relative = 1e-9);
    assert_relative_eq!(
        r.life,
        (r.dynamic_load / 20e3).powi(3) * 1e6,
        max_relative = 1e-9
    );
    let rev_per_s = 1200.0 / 60.0;
    assert_relative_eq!(r.life_time, r.life / rev_per_s, max_relative = 1e-6);
    // Doubling the load divides the life by 8.
    let life = r.life;
    let mut m = lumped::<inv::Values>();
    m.values.ramp.duration = 0.0;
    m.values.load.force = -40e3;
    m.initialize(0.0).unwrap();
    run(&mut m, 0.1, 1e-3);
    assert_relative_eq!(m.values.rating.life, life / 8.0, max_relative = 1e-6);
}

#[test]
fn bad_envelope_parameters_are_refused() {
    let mut m = Model::<std_::Values>::new();
    m.values.stage.nut_length = 0.6;
    let e = m.initialize(0.0).unwrap_err();
    assert!(e.contains("screwLength - nutLength"), "{e}");
    let mut m = Model::<inv::Values>::new();
    m.values.stage.nut_length = 0.02;
    let e = m.initialize(0.0).unwrap_err();
    assert!(e.contains("nutLength - (engagedThreads"), "{e}");
    let mut m = Model::<inv::Values>::new();
    m.values.stroke.start_position = 0.2;
    let e = m.initialize(0.0).unwrap_err();
    assert!(e.contains("stroke.startPosition"), "{e}");
}

#[test]
fn envelope_statistics_restore_with_the_state() {
    let mut m = lumped::<inv::Values>();
    m.values.drive.torque_driven = true;
    m.values.ramp.duration = 0.0;
    m.values.stroke.start_position = 1e-3;
    m.initialize(0.0).unwrap();
    run(&mut m, 0.05, 1e-3);
    let mut saved = Vec::new();
    m.save(&mut saved);
    let mut a = m.clone();
    run(&mut a, 0.1, 1e-3);
    let mut b = Model::<inv::Values>::new();
    b.load(&mut &saved[..]).unwrap();
    run(&mut b, 0.1, 1e-3);
    assert_eq!(
        a.values.rating.mean_load.to_bits(),
        b.values.rating.mean_load.to_bits()
    );
    assert_eq!(
        a.values.stroke.remaining_backward.to_bits(),
        b.values.stroke.remaining_backward.to_bits()
    );
    let notes = b.take_notes();
    assert_eq!(
        warnings_with(&notes, "end stop"),
        0,
        "raised before the save: {notes:?}"
    );
}

#[test]
fn the_state_description_names_every_stage_and_the_load() {
    let mut m = lumped::<two::Values>();
    m.initialize(0.0).unwrap();
    run(&mut m, 0.5, 1e-3);
    let text = m.describe_state();
    let f = m.values.stage1.thread_axial_force;
    for needle in [
        "t = 0.5 s: load.force -100.0000 kN".to_string(),
        format!("stage1.threadAxialForce {:.4} kN", 1e-3 * f),
        "(stage1.maxLoad 300.0000 kN)".to_string(),
        "stage2.maxContactPressure".to_string(),
        format!(
            "drive.speedCommand {:.4} rad/s",
            m.values.drive.speed_command
        ),
    ] {
        assert!(text.contains(&needle), "{needle:?} not in {text}");
    }
    assert!(f.abs() > 1e3, "the load is on the threads: {f}");
    let mut s = lumped::<std_::Values>();
    s.initialize(0.0).unwrap();
    let text = s.describe_state();
    assert!(
        text.contains("; threadAxialForce") && !text.contains("stage1."),
        "{text}"
    );
}

#[test]
fn a_step_beyond_the_contact_law_is_not_started_and_the_model_stays() {
    // With material.pressureLimit at 1.5 GPa, the inverted default's load (3.4 GPa on the
    // most loaded flank at 20 kN) passes it during the ramp: the next step is refused with the
    // cause, the load and the pressure, and the model stays where it was; with the default
    // limit the same state steps on.
    let mut m = roller::<inv::Values>(1);
    m.values.material.pressure_limit = 1.5e9;
    m.initialize(0.0).unwrap();
    let mut k = 0;
    let failure = loop {
        k += 1;
        assert!(k < 200, "never refused");
        if let Err(f) = m.step(k as f64 * 1e-3) {
            break f;
        }
    };
    let t = m.time();
    match failure {
        StepError::BeyondContactLaw {
            time,
            load,
            pressure,
            limit,
        } => {
            assert_eq!(time, t);
            assert_eq!(limit, 1.5e9);
            assert!(pressure > limit && pressure == m.values.stage.max_contact_pressure);
            assert_relative_eq!(
                load,
                m.values.stage.thread_axial_force.abs(),
                max_relative = 1e-12
            );
        }
        other => panic!("{other:?}"),
    }
    let text = failure.to_string();
    assert!(
        text.contains("peak contact pressure") && text.contains("1500 MPa"),
        "{text}"
    );
    // Refused again, nothing moved; then, with the default limit, it goes on.
    assert!(m.step(t + 1e-3).is_err());
    assert_eq!(m.time(), t);
    m.values.material.pressure_limit = 8.4e9;
    m.step(t + 1e-3).unwrap();
    assert_relative_eq!(m.time(), t + 1e-3, max_relative = 1e-12);
}

// ---- Lead errors (issue 10 item 1) ----

/// The inverted default with its nut's lead errors set, in model `model`, run to the end of
/// the default experiment at 1e-3 s: (change of the transmission error after the ramp, the
/// travel after the ramp, the spectrum's roller-pass amplitude, the per-roller nut contact
/// forces at the end).
fn inverted_with_nut_error(
    model: i32,
    deviation: f64,
    amplitude: f64,
    order: i32,
) -> (f64, f64, f64, Vec<f64>) {
    let mut m = roller::<inv::Values>(model);
    // The engagement's own load sharing between the phase groups (7 % with the defaults)
    // would hide the lead error's: off, so that the rollers share evenly without errors.
    m.values.stage.discrete_engagement = false;
    m.values.stage.nut_lead_deviation = deviation;
    m.values.stage.nut_lead_error_amplitude = amplitude;
    m.values.stage.nut_lead_error_order = order;
    m.initialize(0.0).unwrap();
    let (te, x) = change_after_the_ramp(&mut m);
    let forces = m.values.roller.roller_nut_contact_force[..9].to_vec();
    (
        te,
        x,
        m.values.transmission.transmission_error_roller_pass_order,
        forces,
    )
}

/// Runs an initialized model of a 0.1 s ramp to 0.2 s at 1e-3 s: the change of the
/// transmission error and of the travel over the second half.
fn change_after_the_ramp<V: Mechanism>(m: &mut Model<V>) -> (f64, f64) {
    let te = |m: &Model<V>| {
        let info = V::variables()
            .iter()
            .find(|i| i.name == "transmissionError")
            .unwrap();
        m.values.real(info.vr).unwrap()
    };
    run(m, 0.1, 1e-3);
    let (te1, x1) = (te(m), m.values.load().position);
    run(m, 0.2, 1e-3);
    (te(m) - te1, m.values.load().position - x1)
}

#[test]
fn a_cumulative_lead_deviation_adds_its_share_of_the_travel() {
    // Independent estimate, rigid kinematics: a nut thread stretched by eps per unit length
    // moves the inverted screw (1 + eps) L per nut revolution instead of L, so the transmission
    // error grows by eps x over the travel x (here over the window after the ramp, at constant
    // load). The lumped model and the roller level both.
    let eps = 2e-4;
    for model in [0, 1] {
        let (te0, x0, _, _) = inverted_with_nut_error(model, 0.0, 0.0, 1);
        let (te, x, _, _) = inverted_with_nut_error(model, eps, 0.0, 1);
        assert_relative_eq!(x, x0, max_relative = 1e-3);
        assert_relative_eq!(te - te0, eps * x, max_relative = 1e-2);
    }
    // The standard PRSM's rollers travel with the nut: the screw's thread, which they move
    // along, carries the cumulative error there, with the same effect.
    for model in [0, 1] {
        let run_with = |deviation: f64| {
            let mut m = roller::<std_::Values>(model);
            m.values.stage.screw_lead_deviation = deviation;
            m.initialize(0.0).unwrap();
            change_after_the_ramp(&mut m)
        };
        let ((te0, _), (te, x)) = (run_with(0.0), run_with(eps));
        assert_relative_eq!(te - te0, eps * x, max_relative = 1e-2);
    }
}

#[test]
fn a_periodic_lead_error_at_a_multiple_of_the_roller_count_shows_at_the_roller_pass_order() {
    // A nut lead error A sin(9 chi) on the nine-roller inverted design: every roller meets the
    // same error at once, at the nut's material angle (c - 1) phi, so the screw follows it,
    // A at order 9 |1 - c| = 3.375 per drive revolution, the roller-pass order (quasi-static:
    // 67 Hz against the axial natural frequency of about 2 kHz). Order 1 instead averages out
    // over the rollers in the mean load path: the lumped model sees nothing of it, and with
    // every roller the transmission error moves far less than A while the rollers share the
    // load unevenly.
    let a = 1e-6;
    for model in [0, 1] {
        let (_, _, amp, _) = inverted_with_nut_error(model, 0.0, a, 9);
        assert_relative_eq!(amp, a, max_relative = 5e-2);
    }
    let (_, _, amp0, _) = inverted_with_nut_error(0, 0.0, a, 1);
    assert!(amp0 < 1e-3 * a, "{amp0}");
    let (_, _, _, even) = inverted_with_nut_error(2, 0.0, 0.0, 1);
    let (_, _, amp2, uneven) = inverted_with_nut_error(2, 0.0, 5.0 * a, 1);
    let spread = |f: &[f64]| {
        let (lo, hi) = f
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
        (hi - lo) / (hi + lo) * 2.0
    };
    assert!(spread(&even) < 0.02, "{even:?}");
    assert!(spread(&uneven) > 0.1, "{uneven:?}");
    assert!(amp2 < 0.2 * a, "{amp2}");
}

#[test]
fn lead_errors_keep_the_energy_account_closed() {
    // The errors enter the thread approach, and every generalized force is its gradient (the
    // lumped model's drive torque and member forces included): the account still closes.
    for model in [0, 1] {
        let mut m = roller::<inv::Values>(model);
        m.values.stage.nut_lead_deviation = 2e-4;
        m.values.stage.nut_lead_error_amplitude = 2e-6;
        m.values.stage.nut_lead_error_order = 9;
        m.values.stage.screw_lead_error_amplitude = 1e-6;
        m.values.stage.screw_lead_error_order = 18;
        m.initialize(0.0).unwrap();
        run(&mut m, 0.15, 1e-4);
        let r = energy_residual(&mut m);
        assert!(r.abs() < 1e-6, "model {model}: relative residual {r}");
    }
}

#[test]
fn an_iso_3408_class_sets_the_lead_errors() {
    // Class P3: v_300p = 12 um, so a cumulative deviation of -12 um / 300 mm on screw and nut
    // (short of nominal, the sign that adds to the compliance drift under the resisting load);
    // in the inverted PRSM the rollers travel with the screw, so only the nut's counts: the
    // transmission error changes by -4e-5 of the travel (lumped model). A class that ISO
    // 3408-3 does not have is refused.
    let run_with = |class: i32| {
        let mut m = lumped::<inv::Values>();
        m.values.stage.lead_accuracy_class = class;
        m.initialize(0.0).unwrap();
        change_after_the_ramp(&mut m)
    };
    let ((te0, _), (te, x)) = (run_with(0), run_with(3));
    assert_relative_eq!(te - te0, -12e-6 / 0.3 * x, max_relative = 1e-2);
    let mut m = lumped::<inv::Values>();
    m.values.stage.lead_accuracy_class = 4;
    let e = m.initialize(0.0).unwrap_err();
    assert!(e.contains("leadAccuracyClass 4"), "{e}");
}

/// The inverted default at roller level with gear accuracy grade `grade`, run through the
/// 0.1 s ramp to 0.2 s at 1e-3 s: (TE peak to peak, TE at the mesh order, energy residual).
fn inverted_with_grade(grade: i32) -> (f64, f64, f64) {
    let mut m = roller::<inv::Values>(1);
    // The gears' errors alone: continuous engagement with one representative roller and a
    // rigid member (the other sources have tests of their own; physics.md, Gear accuracy).
    m.values.stage.discrete_engagement = false;
    m.values.stage.max_phase_groups = 1;
    m.values.stage.member_compliance = false;
    m.values.stage.gear_accuracy_grade = grade;
    m.initialize(0.0).unwrap();
    run(&mut m, 0.2, 1e-3);
    // The impact velocity output at the rigid mesh rate (meshOrder per drive revolution at
    // 1200 rpm; the rollers creep behind it by far less than 1 %).
    let s = &m.values.stage;
    let rigid = s.gear_impact_velocity_per_mesh_rate * m.values.transmission.mesh_order * 20.0;
    assert_relative_eq!(s.gear_mesh_impact_velocity, rigid, max_relative = 1e-2);
    let t = &m.values.transmission;
    let (p2p, mesh) = (
        t.transmission_error_peak_to_peak,
        t.transmission_error_mesh_order,
    );
    (p2p, mesh, energy_residual(&mut m))
}

#[test]
fn a_gear_accuracy_grade_excites_the_mesh_order() {
    // ISO 1328-1:1995 grade 5 and 8 on the inverted default (roller gear d 7.5 mm, screw gear
    // d 22.5 mm, m 0.5 mm): the calculated deviations are the standard's table values, the
    // transmission error at the mesh order grows against perfect gears, the energy account
    // still closes (the error's phase derivative is in the generalized forces).
    // Hand estimate of the mesh-order TE from the profile error, quasi-static: the profile
    // part A = (F_a,R + F_a,M) / 2 on the line of action turns the roller against the screw
    // gear by at most A / r_b,R if the threads took all of it and the mesh none; the roller's
    // single-start thread turns that into at most p A / (2 pi r_b,R) axially. The share the
    // mesh's own compliance takes lowers it, so the model must stay below this bound.
    let (p2p0, mesh0, _) = inverted_with_grade(0);
    for (q, fpt, fa) in [
        (5, [4.7e-6, 5.0e-6], [4.6e-6, 5.0e-6]),
        (8, [13e-6, 14e-6], [13e-6, 15e-6]),
    ] {
        let mut m = roller::<inv::Values>(1);
        m.values.stage.gear_accuracy_grade = q;
        m.initialize(0.0).unwrap();
        let s = &m.values.stage;
        assert_relative_eq!(
            s.roller_gear_single_pitch_deviation,
            fpt[0],
            max_relative = 1e-9
        );
        assert_relative_eq!(
            s.mating_gear_single_pitch_deviation,
            fpt[1],
            max_relative = 1e-9
        );
        assert_relative_eq!(s.roller_gear_profile_deviation, fa[0], max_relative = 1e-9);
        assert_relative_eq!(s.mating_gear_profile_deviation, fa[1], max_relative = 1e-9);
        let rate = m.values.transmission.mesh_order * 1200.0 / 60.0;
        let v_m = s.gear_impact_velocity_per_mesh_rate * rate;
        let rb = 0.5 * s.gear_module * s.roller_gear_teeth as f64 * s.gear_pressure_angle.cos();
        let bound = s.pitch * 0.5 * (fa[0] + fa[1]) / (2.0 * PI * rb);
        // The literal shared estimate, reported only (see the documentation, Gear accuracy:
        // the rigid kinematics say the roller's turning does not reach the TE in series):
        // the threads' share k_m / (k_m + k_t) of the error, k_m two meshes of eps c' b, k_t
        // the screw side's creep spring N / s_0 at rest referred to the line of action
        // (/ cos^2 alpha), N the normal force of one roller's screw side, converted by the
        // roller lead p / (2 pi r_b).
        let pair = gear::SyncGears {
            module: s.gear_module,
            roller_teeth: s.roller_gear_teeth,
            mating_teeth: s.mating_gear_teeth,
            pressure_angle: s.gear_pressure_angle,
            internal: false,
        };
        let k_m = 2.0 * pair.contact_ratio() * s.gear_tooth_stiffness * s.gear_face_width;
        let lambda = (3.0 * s.pitch / (PI * s.screw_pitch_diameter)).atan();
        let normal = 20e3 / s.roller_count as f64 / (s.flank_angle.cos() * lambda.cos());
        let k_t = normal / m.values.dynamics().creep_length / s.gear_pressure_angle.cos().powi(2);
        let shared = k_m / (k_m + k_t) * bound;
        let (p2p, mesh, r) = inverted_with_grade(q);
        println!(
            "grade {q}: v_m {v_m:.4} m/s at 1200 rpm; TE p2p {:.4} um (perfect {:.4}), mesh \
             order {:.4} um (perfect {:.4}), hand bound {:.4} um, shared estimate {:.4} um \
             (k_m {k_m:.3e}, k_t {k_t:.3e} N/m)",
            p2p * 1e6,
            p2p0 * 1e6,
            mesh * 1e6,
            mesh0 * 1e6,
            bound * 1e6,
            shared * 1e6
        );
        assert!(mesh > 5.0 * mesh0, "grade {q}: {mesh} vs {mesh0}");
        assert!(mesh < bound, "grade {q}: {mesh} above the bound {bound}");
        assert!(r.abs() < 1e-6, "grade {q}: relative residual {r}");
    }
    // Grades the standard lacks, sizes outside it, and a grade with a fixed velocity set are
    // refused with the reason.
    let refuse = |f: &dyn Fn(&mut Model<inv::Values>)| {
        let mut m = roller::<inv::Values>(1);
        f(&mut m);
        m.initialize(0.0).unwrap_err()
    };
    let e = refuse(&|m| m.values.stage.gear_accuracy_grade = 13);
    assert!(
        e.contains("gearAccuracyGrade = 13 is above its maximum 12"),
        "{e}"
    );
    let e = refuse(&|m| {
        m.values.stage.gear_accuracy_grade = 5;
        m.values.stage.gear_module = 0.4e-3;
    });
    assert!(e.contains("outside ISO 1328-1"), "{e}");
    let e = refuse(&|m| {
        m.values.stage.gear_accuracy_grade = 5;
        m.values.stage.gear_impact_velocity = 0.05;
    });
    assert!(e.contains("set one of them only"), "{e}");
}

#[test]
fn gear_errors_keep_the_energy_account_closed() {
    // The standard design's internal ring gear (both ways round of the early engagement
    // differ from the external pair's) and the inverted design with every roller (each roller
    // meets its own mating teeth): the mesh force stays the gradient of its energy.
    let mut m = roller::<std_::Values>(1);
    m.values.stage.gear_accuracy_grade = 7;
    m.initialize(0.0).unwrap();
    assert!(m.values.stage.gear_impact_velocity_per_mesh_rate > 0.0);
    run(&mut m, 0.15, 1e-4);
    let r = energy_residual(&mut m);
    assert!(r.abs() < 1e-6, "standard: relative residual {r}");
    let mut m = roller::<inv::Values>(2);
    m.values.stage.gear_accuracy_grade = 7;
    m.initialize(0.0).unwrap();
    run(&mut m, 0.12, 1e-3);
    let r = energy_residual(&mut m);
    assert!(
        r.abs() < 1e-6,
        "inverted, every roller: relative residual {r}"
    );
}

/// Cross-section of the long member by hand from the parameters: the screw's root section
/// less its bore (standard: the rollers travel with the nut), or the nut body between its
/// root and outer diameters (inverted) \[m^2\].
fn member_area_by_hand(s: &groups::Stage, screw: bool) -> f64 {
    let hf = s.dedendum_ratio * s.pitch;
    if screw {
        let d = s.screw_pitch_diameter - 2.0 * hf;
        PI / 4.0 * (d * d - s.screw_bore * s.screw_bore)
    } else {
        let d = s.screw_pitch_diameter + 2.0 * s.roller_pitch_diameter + 2.0 * hf;
        PI / 4.0 * (s.nut_outer_diameter.powi(2) - d * d)
    }
}

/// The transmission error with the member compliance less the one without, and the travel,
/// at two times after the ramp: (delta TE at t_a, at t_b, load.position at t_a, at t_b).
fn member_share_of_te<V: Mechanism>(model: i32, t_a: f64, t_b: f64) -> (f64, f64, f64, f64) {
    let mut on = roller::<V>(model);
    let mut off = roller::<V>(model);
    off.values.stage_mut(0).member_compliance = false;
    on.initialize(0.0).unwrap();
    off.initialize(0.0).unwrap();
    let h = 1e-4;
    run(&mut on, t_a, h);
    run(&mut off, t_a, h);
    let te = |m: &mut Model<V>| {
        let info = V::variables()
            .iter()
            .find(|i| i.name == "transmissionError")
            .unwrap();
        m.values.real(info.vr).unwrap()
    };
    let (d_a, x_a) = (te(&mut on) - te(&mut off), on.values.load().position);
    run(&mut on, t_b, h);
    run(&mut off, t_b, h);
    let (d_b, x_b) = (te(&mut on) - te(&mut off), on.values.load().position);
    (d_a, d_b, x_a, x_b)
}

#[test]
fn transmission_error_slope_against_stroke_is_f_over_e_a() {
    // Under the constant 20 kN after the ramp the member between support and engagement
    // stretches by F L / (E A) more for every metre of travel away from the support: the
    // transmission error (the translating member lags) falls with the slope F / (E A), in
    // both models, for the screw shaft (standard) and the nut body (inverted). The rigid run
    // of the same model is subtracted so that the threads' ripple cancels.
    fn check<V: Mechanism>(screw: bool, model: i32, tol: f64) {
        let (d_a, d_b, x_a, x_b) = member_share_of_te::<V>(model, 0.1, 0.2);
        let v = V::default();
        let ea = v.material().youngs_modulus * member_area_by_hand(v.stage(0), screw);
        let slope = (d_b - d_a) / (x_b - x_a);
        let expected = -20e3 / ea;
        eprintln!(
            "{} model {model}: slope {slope:e} 1/1, F/(EA) {expected:e}, over {:.1} mm",
            if screw { "standard" } else { "inverted" },
            1e3 * (x_b - x_a)
        );
        assert_relative_eq!(slope, expected, max_relative = tol);
        // And the offset at the start is F L_0 / (E A), L_0 = |startPosition - support|.
        let l0 = (v.stroke().start_position - v.stage(0).member_support_position).abs();
        assert_relative_eq!(d_a, expected * (l0 + x_a), max_relative = tol);
    }
    check::<std_::Values>(true, 0, 1e-3);
    check::<inv::Values>(false, 0, 1e-3);
    check::<std_::Values>(true, 1, 3e-3);
    check::<inv::Values>(false, 1, 3e-3);
}

#[test]
fn stage_stiffness_is_threads_and_member_in_series_at_two_positions() {
    // The member's stiffness E A / L against the hand formula with L from the position, and
    // the stage's (and the single-stage actuator's) tangent stiffness against the series
    // formula 1 / (1 / k_threads + 1 / k_member), after the ramp at two positions 0.1 s apart.
    for model in [0, 1] {
        let mut m = roller::<std_::Values>(model);
        m.initialize(0.0).unwrap();
        let s = m.values.stage.clone();
        let ea = m.values.material.youngs_modulus * member_area_by_hand(&s, true);
        let mut lengths = Vec::new();
        for t in [0.12, 0.2] {
            run(&mut m, t, 1e-4);
            let l =
                m.values.stroke.start_position + m.values.load.position - s.member_support_position;
            lengths.push(l);
            let st = &m.values.stage;
            assert_relative_eq!(st.member_free_length, l, max_relative = 1e-9);
            assert_relative_eq!(st.member_stiffness, ea / l, max_relative = 1e-9);
            let series = 1.0 / (1.0 / st.axial_stiffness + 1.0 / (ea / l));
            assert_relative_eq!(st.stage_stiffness, series, max_relative = 1e-9);
            assert_relative_eq!(
                m.values.transmission.actuator_stiffness,
                series,
                max_relative = 1e-9
            );
            // The member's deflection: the thread force over its stiffness (threadAxialForce
            // holds the damper's c u' too, 2e-5 of it after the ramp; at roller level the
            // engagement body's displacement, which rings about that static value with the
            // rollers).
            let tol = if model == 0 { 1e-4 } else { 2e-2 };
            assert_relative_eq!(
                st.member_deflection,
                st.thread_axial_force * l / ea,
                max_relative = tol
            );
        }
        assert!(lengths[1] > lengths[0] + 0.01, "{lengths:?}");
    }
}

#[test]
fn two_stage_member_slope_is_the_sum_over_the_stages() {
    // Two-stage, both models: both screws stretch, each by F / (E A_i) per metre of its own
    // stage travel (stage 2's secondary screw from its thrust bearing in the primary nut);
    // stage i travels l_i / (l_1 + l_2) of the push rod's travel, so the transmission error's
    // slope against it is F (l_1 / (E A_1) + l_2 / (E A_2)) / (l_1 + l_2).
    two_stage_member_slope(0, 2e-3);
    two_stage_member_slope(1, 3e-3);
}

fn two_stage_member_slope(model: i32, tol: f64) {
    let mut on = roller::<two::Values>(model);
    let mut off = roller::<two::Values>(model);
    off.values.stage1.member_compliance = false;
    off.values.stage2.member_compliance = false;
    on.initialize(0.0).unwrap();
    off.initialize(0.0).unwrap();
    let f = -on.values.load.force;
    let mut d = Vec::new();
    for t in [1.5, 2.7] {
        run(&mut on, t, 1e-3);
        run(&mut off, t, 1e-3);
        d.push((
            on.values.transmission.transmission_error - off.values.transmission.transmission_error,
            on.values.load.position,
            on.values.stage1.thread_axial_force,
        ));
    }
    let e = on.values.material.youngs_modulus;
    let (a1, a2) = (
        member_area_by_hand(&on.values.stage1, true),
        member_area_by_hand(&on.values.stage2, true),
    );
    let (l1, l2) = (on.values.stage1.lead, on.values.stage2.lead);
    // Stage i travels l_i / (l_1 + l_2) of the push rod's travel.
    let expected = -f * (l1 / (e * a1) + l2 / (e * a2)) / (l1 + l2);
    let slope = (d[1].0 - d[0].0) / (d[1].1 - d[0].1);
    eprintln!(
        "two-stage model {model}: slope {slope:e}, expected {expected:e}, force {}",
        d[1].2
    );
    assert_relative_eq!(slope, expected, max_relative = tol);
}

#[test]
fn without_member_compliance_the_member_outputs_are_rigid() {
    let mut m = lumped::<inv::Values>();
    m.values.stage.member_compliance = false;
    m.initialize(0.0).unwrap();
    run(&mut m, 0.2, 1e-4);
    let st = &m.values.stage;
    assert_eq!(st.member_deflection, 0.0);
    assert_eq!(st.member_stiffness, 0.0);
    assert_eq!(st.stage_stiffness, st.axial_stiffness);
    // The transmission error is the thread curve's alone (the model before the member).
    let curve = &m.elastic()[0].curve;
    assert_relative_eq!(
        m.values.transmission.transmission_error,
        -curve.deflection(20e3),
        max_relative = 1e-3
    );
}

#[test]
fn a_support_inside_the_stroke_is_refused() {
    let mut m = Model::<std_::Values>::new();
    m.values.stage.member_support_position = 0.1;
    let e = m.initialize(0.0).unwrap_err();
    assert!(e.contains("memberSupportPosition"), "{e}");
    m.values.stage.member_compliance = false;
    m.initialize(0.0).unwrap();
}

#[test]
fn energy_closes_over_the_whole_stroke_with_the_member() {
    // The member's stored energy F^2 L(x) / (2 E A) grows eightfold between 55 mm and 430
    // mm of free length; its -dE/dx on the nut must keep the account closing (lumped,
    // standard, from the backward end to 10 mm before the forward end).
    let mut m = lumped::<std_::Values>();
    m.values.stroke.start_position = 0.0;
    m.initialize(0.0).unwrap();
    let stroke = m.values.stroke.length;
    let mut t = 0.0;
    while m.values.load.position < stroke - 0.01 {
        t += 1e-3;
        m.step(t).unwrap();
    }
    assert!(m.values.stage.member_free_length > 0.45);
    let r = energy_residual(&mut m);
    assert!(r.abs() < 1e-6, "relative residual {r}");
}

#[test]
fn the_stage_engagement_fluctuation_shows_at_the_engagement_order() {
    // Inverted default with a chamfer of 0.3 P: the nine rollers' helix phases sit 0, 1/3 and
    // 2/3 pitch apart, so their sum keeps the third harmonic of one side's N_eff, at three
    // times the spin order (engagementOrder 5.625). Its relative amplitude, from the window's
    // closed form (box of L - c = 11.7 P times the raised cosine's kernel, engagement.rs):
    //   a_3 = 2 |sinc(3 (L - c) / P)| |cos(3 pi c / P) / (1 - (6 c / P)^2)|.
    // Quasi-static (112 Hz against an axial natural frequency near 2 kHz) the deflection
    // answers a stiffness change by -u (F / (k_t u)) d kappa: the transmission error's
    // amplitude at that order is a_3 F / k_t, k_t the stage's tangent stiffness at F.
    let p = 1.5e-3;
    let c = 0.3 * p;
    let w = 12.0 - 0.3;
    let sinc = |x: f64| (PI * x).sin() / (PI * x);
    let a3 = 2.0
        * sinc(3.0 * w).abs()
        * ((3.0 * PI * c / p).cos() / (1.0 - (6.0 * c / p).powi(2))).abs();
    for model in [0, 1] {
        let mut m = roller::<inv::Values>(model);
        m.values.stage.thread_chamfer = c;
        m.initialize(0.0).unwrap();
        assert_relative_eq!(
            m.values.transmission.engagement_order,
            5.625,
            max_relative = 1e-12
        );
        run(&mut m, 0.2, 1e-4);
        let k_t = m.values.stage.axial_stiffness;
        let estimate = a3 * 20e3 / k_t;
        let t = &m.values.transmission;
        eprintln!(
            "model {model}: a_3 {a3:.5}, estimate {estimate:e} m, engagement order {:e} m, spin order {:e} m, peak to peak {:e} m",
            t.transmission_error_engagement_order,
            t.transmission_error_spin_order,
            t.transmission_error_peak_to_peak
        );
        assert_relative_eq!(
            t.transmission_error_engagement_order,
            estimate,
            max_relative = 0.1
        );
    }
}

#[test]
fn the_engagement_keeps_the_energy_account_closed() {
    // Three rollers on three starts with 45 gear teeth: one phase group, every roller in phase,
    // so the stage's stiffness swings with one roller's full engagement fluctuation (8.7 % peak
    // to peak) instead of cancelling between groups as with nine rollers. The energy stored in
    // the threads then moves by E d kappa, which the generalized forces must carry
    // (-E kappa' dphase/dq at roller level, E kappa_st' in the lumped drive torque). Both
    // models, speed- and torque-driven at roller level. Residuals: 1e-12 (lumped) to 4e-10 of
    // the drive work; without those terms 5e-7 (lumped) and 1.3e-5 (roller level), hence the
    // bound of 1e-8, tighter than the other energy tests' 1e-6.
    for (model, torque_driven) in [(0, false), (1, false), (1, true), (2, false)] {
        let mut m = roller::<inv::Values>(model);
        m.values.stage.roller_count = 3;
        if torque_driven {
            m.values.drive.torque_driven = true;
            m.values.drive.torque_command = 20.0;
        }
        m.initialize(0.0).unwrap();
        assert_eq!(m.values.stage.phase_groups, 1);
        run(&mut m, 0.15, 1e-4);
        let drive = m.values.energy.drive_work;
        let t = &m.values.transmission;
        // The fluctuation is there: at the spin order (the engagement order with one group).
        assert!(
            t.transmission_error_spin_order > 0.2e-6,
            "model {model}: {}",
            t.transmission_error_spin_order
        );
        let r = energy_residual(&mut m);
        assert!(
            r.abs() < 1e-8,
            "model {model} torque-driven {torque_driven}: relative residual {r} of {drive} J"
        );
    }
}

/// Transverse contact ratio of a spur pair by hand (ISO 21771 geometry, addendum m; the ring
/// gear's tip radius r_2 - m): the test's own, not gear.rs'.
fn contact_ratio_by_hand(s: &groups::Stage, internal: bool) -> f64 {
    let (m, a) = (s.gear_module, s.gear_pressure_angle);
    let r1 = 0.5 * m * s.roller_gear_teeth as f64;
    let r2 = 0.5 * m * s.mating_gear_teeth as f64;
    let (rb1, rb2) = (r1 * a.cos(), r2 * a.cos());
    let g1 = ((r1 + m).powi(2) - rb1 * rb1).sqrt();
    let line = if internal {
        g1 - ((r2 - m).powi(2) - rb2 * rb2).sqrt() + (r2 - r1) * a.sin()
    } else {
        g1 + ((r2 + m).powi(2) - rb2 * rb2).sqrt() - (r1 + r2) * a.sin()
    };
    line / (PI * m * a.cos())
}

/// One steady-run sample of the first stage's first roller for the DTE test: the stage's
/// DTE outputs and mesh phase, roller 1's gear forces (left, right), the half backlash its
/// float leaves at each end by the documented formula b = b_0 + kappa sin(alpha) (e +
/// gamma_r xi), xi = -+(engagedThreads pitch + gearFaceWidth) / 2, and roller[#]'s DTE.
#[derive(Clone, Copy, Debug)]
struct FlankSample {
    dte: [f64; 2],
    phase: f64,
    force: [f64; 2],
    backlash: [f64; 2],
    rollers: [[f64; 2]; 2],
}

fn flank_sample<V: Mechanism>(m: &mut Model<V>, internal: bool) -> FlankSample {
    let st = m.values.stage(0).clone();
    let sim = m.sim.as_ref().unwrap();
    let y = sim.roller_states(0, 0).unwrap();
    let (e, gr) = (
        y[physics::roller_screw::rollers::roller::FLOAT],
        y[physics::roller_screw::rollers::roller::TILT],
    );
    let xi = 0.5 * (st.engaged_threads as f64 * st.pitch + st.gear_face_width);
    let kappa = if internal { -1.0 } else { 1.0 };
    let b = |x: f64| 0.5 * st.gear_backlash + kappa * st.gear_pressure_angle.sin() * (e + gr * x);
    let g = sim.roller_forces()[0][0].gear;
    let r = m.values.rollers(0);
    FlankSample {
        dte: [
            st.gear_transmission_error_left,
            st.gear_transmission_error_right,
        ],
        phase: st.gear_mesh_phase,
        force: g,
        backlash: [b(-xi), b(xi)],
        rollers: [0, 1].map(|k| {
            [
                r.roller_gear_transmission_error_left[k],
                r.roller_gear_transmission_error_right[k],
            ]
        }),
    }
}

#[test]
fn gear_dte_of_the_loaded_flank_is_one_plus_the_mesh_deflection() {
    // Steady run at constant speed (after the ramp): the gears hold the rollers' spin, one
    // flank carries the gear force F, so the DTE x = delta / b is 1 + F / (k b) on that flank,
    // with the sign of gearForceLeft/Right: below -1 driving forward (F < 0 in both designs),
    // above +1 driving backwards (F > 0). k from the gear parameters: c' w times the tooth
    // pairs in contact, 2 over the first eps - 1 of each mesh period, else 1 (eps by hand, ISO
    // 21771); b from the float and tilt states by the documented formula (the float closes
    // about a third of the 10 um). Samples within the pair transitions (meshTransition / 2
    // each side) are left out. roller[1] is the stage's first roller, and roller[2] a roller
    // of another phase group (its own state, not the same number).
    fn samples<V: Mechanism>(mut m: Model<V>, internal: bool) -> (Vec<FlankSample>, groups::Stage) {
        m.initialize(0.0).unwrap();
        run(&mut m, 0.15, 1e-4);
        let mut v = Vec::new();
        for k in 1..=200 {
            m.step(0.15 + k as f64 * 2e-5).unwrap();
            v.push(flank_sample(&mut m, internal));
        }
        (v, m.values.stage(0).clone())
    }
    for (internal, forward) in [(false, true), (false, false), (true, true)] {
        let (samples, st) = if internal {
            samples(roller::<std_::Values>(1), internal)
        } else {
            let mut m = roller::<inv::Values>(1);
            if !forward {
                m.values.drive.speed_command = -m.values.drive.speed_command;
            }
            samples(m, internal)
        };
        // The stiffness's phase: the output advances for forward drive; with ring gears the
        // model's phase runs backwards (s = -1).
        let sign = if internal { -1.0 } else { 1.0 };
        let eps = contact_ratio_by_hand(&st, internal);
        let one_pair = st.gear_tooth_stiffness * st.gear_face_width;
        let b0 = 0.5 * st.gear_backlash;
        let half_width = 0.5 * 0.05;
        let (mut worst, mut used, mut doubles) = (0.0f64, 0, 0);
        let (mut b_min, mut b_max) = (f64::INFINITY, 0.0f64);
        for x in &samples {
            assert_eq!(x.rollers[0], x.dte, "roller[1] is the stage's first roller");
            assert_ne!(x.rollers[1], x.dte, "roller[2] has its own states");
            let c = sign * x.phase / (2.0 * PI);
            let frac = c - c.floor();
            let near = |e: f64| (frac - e).abs() < half_width;
            if near(0.0) || near(eps - 1.0) || near(1.0) {
                continue;
            }
            let k = one_pair * if frac < eps - 1.0 { 2.0 } else { 1.0 };
            doubles += usize::from(frac < eps - 1.0);
            for side in 0..2 {
                let f = x.force[side];
                assert!(f.abs() > 1.0, "internal {internal}: the gear carries {f} N");
                assert_eq!(f > 0.0, !forward, "{x:?}");
                // The sign convention: past +1 where the force is positive, below -1 where
                // it is negative.
                assert_eq!(x.dte[side].signum(), f.signum(), "{x:?}");
                let b = x.backlash[side];
                (b_min, b_max) = (b_min.min(b), b_max.max(b));
                let expected = 1.0 + f.abs() / (k * b);
                worst = worst.max((x.dte[side].abs() - expected).abs() / (expected - 1.0));
            }
            used += 1;
        }
        let f_mean = samples.iter().map(|x| x.force[0]).sum::<f64>() / samples.len() as f64;
        let x_mean = samples.iter().map(|x| x.dte[0]).sum::<f64>() / samples.len() as f64;
        println!(
            "internal {internal} forward {forward}: roller 1's mean left gear force {f_mean:.2} N, DTE {x_mean:.4}; eps {eps:.4}, {used} samples ({doubles} with two pairs), b / b0 {:.3} to {:.3}, worst |x| - 1 off by {:.3} % of F / (k b)",
            b_min / b0,
            b_max / b0,
            100.0 * worst
        );
        assert!(
            used > 100 && doubles > 10 && doubles + 10 < used,
            "{used} {doubles}"
        );
        assert!(worst < 0.01, "worst {worst}");
    }
}

#[test]
fn gear_dte_rate_is_the_derivative_of_the_dte() {
    // The rate outputs against central differences of the DTE outputs over 3000 communication
    // steps of 1 us (more than a mesh period: 1.8 ms in the inverted design, 2.7 ms in the
    // standard, so the window holds the pair transitions): |fd - rate| within 1e-3 of the
    // largest rate over the window plus the difference's own truncation, h^2 / 6 |x'''| (from
    // the rate's second difference).
    for internal in [false, true] {
        let mut a: Model<inv::Values> = roller(1);
        let mut b: Model<std_::Values> = roller(1);
        let h = 1e-6;
        let mut x: Vec<[f64; 2]> = Vec::new();
        let mut r: Vec<[f64; 2]> = Vec::new();
        let mut take = |st: &groups::Stage| {
            x.push([
                st.gear_transmission_error_left,
                st.gear_transmission_error_right,
            ]);
            r.push([
                st.gear_transmission_error_rate_left,
                st.gear_transmission_error_rate_right,
            ]);
        };
        if internal {
            b.initialize(0.0).unwrap();
            run(&mut b, 0.15, 1e-4);
            for k in 1..=3000 {
                b.step(0.15 + k as f64 * h).unwrap();
                take(&b.values.stage);
            }
        } else {
            a.initialize(0.0).unwrap();
            run(&mut a, 0.15, 1e-4);
            for k in 1..=3000 {
                a.step(0.15 + k as f64 * h).unwrap();
                take(&a.values.stage);
            }
        }
        let scale = r
            .iter()
            .flat_map(|v| v.iter())
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let mut worst = 0.0f64;
        for k in 1..x.len() - 1 {
            for side in 0..2 {
                let fd = (x[k + 1][side] - x[k - 1][side]) / (2.0 * h);
                // h^2 / 6 x''' with x''' ~ (r[k+1] - 2 r[k] + r[k-1]) / h^2.
                let trunc = (r[k + 1][side] - 2.0 * r[k][side] + r[k - 1][side]).abs() / 6.0;
                let err = (fd - r[k][side]).abs() - trunc;
                worst = worst.max(err / scale);
            }
        }
        println!(
            "internal {internal}: largest rate {scale:.3} 1/s, worst |fd - rate| {:.2e} of it",
            worst.max(0.0)
        );
        assert!(scale > 0.1, "{scale}");
        assert!(worst < 1e-3, "{worst}");
    }
}

#[test]
fn gear_mesh_phase_wraps_once_per_tooth_mesh() {
    // Over a run from rest through the ramp, gearMeshPhase wraps once per tooth mesh. The
    // mating gear is fixed in both designs, so the meshes are its teeth the roller passes,
    // z_mating times the roller's orbit revolutions: against the orbit state within +-1, and
    // against the rigid kinematics' orbit, inverted (nut driven) omega_c / omega = (d_s +
    // 2 d_r) / (2 (d_s + d_r)), standard (screw driven) d_s / (2 (d_s + d_r)), within +-1 plus
    // the rollers' circumferential creep (the orbit lags the rigid one by 0.06 % in the
    // inverted design, 0.55 % in the standard: roller_level_mean_speeds_are_the_kinematic_ones;
    // allowed: 1 %). Sampled every 0.1 ms (the mesh period at full speed: 1.8 ms, 2.7 ms).
    fn count<V: Mechanism>(mut m: Model<V>, t_end: f64) -> (groups::Stage, f64, f64, i64) {
        m.initialize(0.0).unwrap();
        let orbit = |m: &Model<V>| m.sim.as_ref().unwrap().roller_states(0, 0).unwrap()[0];
        let a0 = orbit(&m);
        let mut phase = vec![m.values.stage(0).gear_mesh_phase];
        let n = (t_end / 1e-4_f64).round() as usize;
        for k in 1..=n {
            m.step(k as f64 * 1e-4).unwrap();
            phase.push(m.values.stage(0).gear_mesh_phase);
        }
        assert!(phase.iter().all(|p| (0.0..2.0 * PI).contains(p)));
        let wraps = phase.windows(2).filter(|w| w[0] - w[1] > PI).count() as i64
            - phase.windows(2).filter(|w| w[1] - w[0] > PI).count() as i64;
        let st = m.values.stage(0).clone();
        (st, m.values.drive().angle, orbit(&m) - a0, wraps)
    }
    for internal in [false, true] {
        let (st, drive_angle, orbit_angle, counted) = if internal {
            count(roller::<std_::Values>(1), 0.3)
        } else {
            count(roller::<inv::Values>(1), 0.3)
        };
        assert_eq!(physics::roller_screw::rollers::roller::ORBIT, 0);
        let z = st.mating_gear_teeth as f64;
        let (ds, dr) = (st.screw_pitch_diameter, st.roller_pitch_diameter);
        let ratio = if internal {
            ds / (2.0 * (ds + dr))
        } else {
            (ds + 2.0 * dr) / (2.0 * (ds + dr))
        };
        let kinematic = z * ratio * drive_angle / (2.0 * PI);
        let from_orbit = z * orbit_angle / (2.0 * PI);
        println!(
            "internal {internal}: {counted} wraps; z_mating orbit revolutions {from_orbit:.2}; rigid kinematics {kinematic:.2} ({} per drive revolution)",
            z * ratio
        );
        assert!(kinematic > 100.0, "{kinematic}");
        assert!(
            (counted as f64 - from_orbit).abs() <= 1.0,
            "{counted} {from_orbit}"
        );
        assert!(
            (counted as f64 - kinematic).abs() <= 1.0 + 0.01 * kinematic,
            "{counted} {kinematic}"
        );
    }
}

#[test]
fn gear_dte_outputs_are_zero_with_the_lumped_model() {
    // No gears in the lumped model: the DTE, its rates and the mesh phase are 0 (as
    // documented), in every FMU and stage, also for the per-roller arrays.
    fn check<V: Mechanism>() {
        let mut m = lumped::<V>();
        m.initialize(0.0).unwrap();
        run(&mut m, 0.02, 1e-3);
        for i in 0..V::STAGES {
            let st = m.values.stage(i).clone();
            for v in [
                st.gear_transmission_error_left,
                st.gear_transmission_error_right,
                st.gear_transmission_error_rate_left,
                st.gear_transmission_error_rate_right,
                st.gear_mesh_phase,
            ] {
                assert_eq!(v, 0.0);
            }
            let r = m.values.rollers(i);
            assert!(r
                .roller_gear_transmission_error_left
                .iter()
                .all(|x| *x == 0.0));
            assert!(r
                .roller_gear_transmission_error_right
                .iter()
                .all(|x| *x == 0.0));
        }
    }
    check::<inv::Values>();
    check::<std_::Values>();
    check::<two::Values>();
}

#[test]
fn two_stage_reports_each_stages_own_gear_dte() {
    // Stage 2 has its own gears (stage2.gear*): its DTE follows its own roller's flank state
    // (|x| > 1 exactly when its gear carries a force, with the force's sign; |x| <= 1 in the
    // backlash), its phase is its own (33 / 165 teeth against stage 2's), and stage2.roller[1]
    // is stage 2's first roller.
    let mut m = roller::<two::Values>(1);
    m.initialize(0.0).unwrap();
    let (mut contact, mut free, mut differ) = (0, 0, 0);
    for k in 1..=1200 {
        m.step(k as f64 * 1e-3).unwrap();
        let sim = m.sim.as_ref().unwrap();
        for i in 0..2 {
            let st = m.values.stage(i).clone();
            let f = sim.roller_forces()[i][0].gear;
            let x = [
                st.gear_transmission_error_left,
                st.gear_transmission_error_right,
            ];
            for side in 0..2 {
                if f[side] == 0.0 {
                    assert!(x[side].abs() <= 1.0, "stage {i} side {side}: {x:?} {f:?}");
                    free += 1;
                } else {
                    assert!(x[side].abs() > 1.0, "stage {i} side {side}: {x:?} {f:?}");
                    assert_eq!(x[side].signum(), f[side].signum());
                    contact += 1;
                }
            }
            let r = &m.values.rollers(i);
            assert_eq!(r.roller_gear_transmission_error_left[0], x[0]);
            assert_eq!(r.roller_gear_transmission_error_right[0], x[1]);
        }
        differ += usize::from(m.values.stage1.gear_mesh_phase != m.values.stage2.gear_mesh_phase);
    }
    println!("two-stage: {contact} flank samples in contact, {free} in the backlash");
    assert!(contact > 100, "{contact}");
    assert!(differ > 1190, "{differ}");
}

#[test]
fn gear_dte_is_zero_where_the_centre_distance_closes_the_backlash() {
    // At 120 kN the inverted design's rollers float so far that the centre distance closes
    // the backlash (overload_closes_the_gear_backlash_and_still_runs): where b (from the float
    // and tilt states by the documented formula) is <= 0 the flanks no longer sit at +-1 and
    // the DTE and its rate are reported as 0, as documented; where b > 0 they are not.
    let mut m = roller::<inv::Values>(1);
    m.values.load.force = -120e3;
    m.initialize(0.0).unwrap();
    let (mut closed, mut open) = (0, 0);
    for k in 1..=200 {
        m.step(k as f64 * 1e-3).unwrap();
        let x = flank_sample(&mut m, false);
        let st = &m.values.stage;
        let rate = [
            st.gear_transmission_error_rate_left,
            st.gear_transmission_error_rate_right,
        ];
        for (side, &r) in rate.iter().enumerate() {
            if x.backlash[side] <= 0.0 {
                assert_eq!((x.dte[side], r), (0.0, 0.0), "{x:?}");
                closed += 1;
            } else {
                assert!(x.dte[side] != 0.0, "{x:?}");
                open += 1;
            }
        }
    }
    println!("120 kN: {closed} samples with the backlash closed, {open} open");
    assert!(closed > 10 && open > 10, "{closed} {open}");
}

#[test]
fn every_roller_reports_its_own_gear_dte() {
    // dynamics.model = 2 with 8 rollers on the 45 screw-gear teeth: roller j meshes o_j =
    // frac(45 j / 8) mesh periods ahead of roller 1, so at one instant the rollers sit at
    // different points of the stiffness's square wave. Each roller[j + 1]'s DTE on its loaded
    // flank is 1 + F_j / (k(phase + o_j) b_j): its own gear force, its own float (b_j by the
    // documented formula), k by hand as in
    // gear_dte_of_the_loaded_flank_is_one_plus_the_mesh_deflection.
    let mut m = roller::<inv::Values>(2);
    m.values.stage.roller_count = 8;
    m.initialize(0.0).unwrap();
    run(&mut m, 0.12, 1e-4);
    let st = m.values.stage.clone();
    let eps = contact_ratio_by_hand(&st, false);
    let one_pair = st.gear_tooth_stiffness * st.gear_face_width;
    let xi = 0.5 * (st.engaged_threads as f64 * st.pitch + st.gear_face_width);
    let (mut worst, mut used, mut levels) = (0.0f64, 0, [0usize; 2]);
    for step in 1..=50 {
        m.step(0.12 + step as f64 * 4e-5).unwrap();
        let c0 = m.values.stage.gear_mesh_phase / (2.0 * PI);
        let sim = m.sim.as_ref().unwrap();
        let r = m.values.roller.clone();
        for j in 0..8 {
            let o = 45.0 * j as f64 / 8.0;
            let c = c0 + o - o.floor();
            let frac = c - c.floor();
            let near = |e: f64| (frac - e).abs() < 0.03;
            if near(0.0) || near(eps - 1.0) || near(1.0) {
                continue;
            }
            let pairs = if frac < eps - 1.0 { 2.0 } else { 1.0 };
            levels[pairs as usize - 1] += 1;
            let y = sim.roller_states(0, j).unwrap();
            let (e, gr) = (
                y[physics::roller_screw::rollers::roller::FLOAT],
                y[physics::roller_screw::rollers::roller::TILT],
            );
            let f = sim.roller_forces()[0][j].gear;
            let x = [
                r.roller_gear_transmission_error_left[j],
                r.roller_gear_transmission_error_right[j],
            ];
            for (side, sx) in [(0usize, -xi), (1, xi)] {
                let b = 0.5 * st.gear_backlash + st.gear_pressure_angle.sin() * (e + gr * sx);
                assert!(f[side] < -1.0, "roller {j}: {f:?}");
                assert!(x[side] < -1.0, "roller {j}: {x:?}");
                let expected = 1.0 + f[side].abs() / (one_pair * pairs * b);
                worst = worst.max((x[side].abs() - expected).abs() / (expected - 1.0));
            }
            used += 1;
        }
    }
    println!(
        "8 rollers: {used} roller samples ({} one pair, {} two), worst |x| - 1 off by {:.3} % of F / (k b)",
        levels[0],
        levels[1],
        100.0 * worst
    );
    assert!(levels[0] > 20 && levels[1] > 20, "{levels:?}");
    assert!(worst < 0.01, "{worst}");
}

#[test]
fn ratings_of_the_defaults_static_above_dynamic_and_the_two_stage_truncated() {
    // Issue 23: the basic static rating above the dynamic one (as roller screw catalogues
    // give C0a above Ca) in the single-stage designs, their contacts inside the flanks; the
    // two-stage contacts reach the crests (seed 003's addenda) below the rating.
    fn ratings<V: Mechanism>() -> (groups::Rating, Vec<Note>) {
        let mut m = lumped::<V>();
        let notes = m.initialize(0.0).unwrap();
        // The figures physics.md quotes (Load ratings), per stage.
        for (i, x) in m.sim.as_ref().unwrap().ratings().iter().enumerate() {
            let kn = |f: f64| f / 1e3;
            eprintln!(
                "  stage {i}: Q_c screw {:.0} N nut {:.0} N (ball-groove formula {:.0}, {:.0} N: x{:.2}, x{:.2}); C_a {:.1} kN (ball-groove {:.1}); C_0a {:.1} kN, capacity {:.1} kN; Q_0 {:.0}, {:.0} N; flank semi-axes {:.3}, {:.3} mm, crest {:.3} mm; truncation {:.1} kN ({:.2} of C_0a)",
                x.contact_capacity[0],
                x.contact_capacity[1],
                x.contact_capacity_ball_groove[0],
                x.contact_capacity_ball_groove[1],
                x.contact_capacity_ball_groove[0] / x.contact_capacity[0],
                x.contact_capacity_ball_groove[1] / x.contact_capacity[1],
                kn(x.dynamic),
                kn(x.dynamic_ball_groove),
                kn(x.basic_static),
                kn(x.static_capacity),
                x.static_contact_load[0],
                x.static_contact_load[1],
                x.flank_semi_axis[0] * 1e3,
                x.flank_semi_axis[1] * 1e3,
                x.crest_distance * 1e3,
                kn(x.truncation_load),
                x.truncation_load / x.basic_static
            );
        }
        (m.values.rating_mut().clone(), notes)
    }
    for (name, (r, notes)) in [
        ("inverted", ratings::<inv::Values>()),
        ("standard", ratings::<std_::Values>()),
    ] {
        eprintln!(
            "{name}: C_a {:.1} kN, C_0a {:.1} kN, static capacity {:.1} kN, truncation {:.1} kN",
            r.dynamic_load / 1e3,
            r.basic_static_load / 1e3,
            r.static_load / 1e3,
            r.truncation_load / 1e3
        );
        assert!(r.basic_static_load > r.dynamic_load, "{name}: {r:?}");
        assert!(r.basic_static_load > r.static_load, "{name}: {r:?}");
        assert!(
            !r.truncated && r.truncation_load > r.basic_static_load,
            "{name}: {r:?}"
        );
        assert_eq!(warnings_with(&notes, "runs past the crest"), 0, "{notes:?}");
    }
    let (r, notes) = ratings::<two::Values>();
    eprintln!(
        "two-stage: C_a {:.1} kN, C_0a {:.1} kN, static capacity {:.1} kN, truncation {:.1} kN",
        r.dynamic_load / 1e3,
        r.basic_static_load / 1e3,
        r.static_load / 1e3,
        r.truncation_load / 1e3
    );
    assert!(
        r.truncated && r.truncation_load < r.basic_static_load,
        "{r:?}"
    );
    // Both stages carry the warning (stage 1 about 0.4 of its rating, issue 23).
    assert_eq!(warnings_with(&notes, "runs past the crest"), 2, "{notes:?}");
    assert!(notes
        .iter()
        .any(|n| matches!(n, Note::Warning(t) if t.starts_with("stage1."))));
}

#[test]
fn dynamic_transmission_error_does_not_grow_with_the_window() {
    // Issue 23: at constant speed and load the raw peak to peak is the load-induced change of
    // lead over the window's travel and grows with it; the TE minus its least-squares line
    // does not. Each FMU's default design, lumped model, two windows (the second three times
    // as long after the ramp).
    fn windows<V: Mechanism>(ramp_end: f64, window: f64, model: i32) {
        let stats = |t_end: f64| {
            let mut m = if model == 0 {
                lumped::<V>()
            } else {
                roller::<V>(model)
            };
            m.initialize(0.0).unwrap();
            run(&mut m, t_end, 1e-3);
            m.values.transmission_mut().clone()
        };
        let short = stats(ramp_end + window);
        let long = stats(ramp_end + 3.0 * window);
        eprintln!(
            "{}: raw {:.4e} / {:.4e} m, dynamic {:.4e} / {:.4e} m, rms {:.3e} / {:.3e}, drift {:.4e} / {:.4e} m, per 300 mm {:.4e} / {:.4e} m",
            std::any::type_name::<V>(),
            short.transmission_error_peak_to_peak,
            long.transmission_error_peak_to_peak,
            short.transmission_error_dynamic_peak_to_peak,
            long.transmission_error_dynamic_peak_to_peak,
            short.transmission_error_dynamic_rms,
            long.transmission_error_dynamic_rms,
            short.transmission_error_drift,
            long.transmission_error_drift,
            short.transmission_error_per300mm,
            long.transmission_error_per300mm
        );
        // The raw figure grows with the window (the drift: about three times).
        let raw = long.transmission_error_peak_to_peak / short.transmission_error_peak_to_peak;
        assert!(raw > 2.0, "raw peak to peak ratio {raw}");
        assert_relative_eq!(
            long.transmission_error_drift / short.transmission_error_drift,
            3.0,
            max_relative = 0.1
        );
        // The dynamic one stays well below the raw one; at roller level, where it is the
        // vibration (the lumped model's is a fraction of a nanometre, the integrator's
        // level), it does not grow with the window.
        assert!(
            long.transmission_error_dynamic_peak_to_peak
                < 0.1 * long.transmission_error_peak_to_peak,
            "{long:?}"
        );
        if model != 0 {
            let dynamic = long.transmission_error_dynamic_peak_to_peak
                / short.transmission_error_dynamic_peak_to_peak;
            assert!(
                dynamic > 0.7 && dynamic < 1.4,
                "dynamic peak to peak ratio {dynamic}"
            );
        }
        // The lead change per 300 mm is the same at the same load, whatever the window.
        assert_relative_eq!(
            long.transmission_error_per300mm,
            short.transmission_error_per300mm,
            max_relative = 0.05
        );
    }
    windows::<inv::Values>(0.1, 0.03, 0);
    windows::<std_::Values>(0.1, 0.03, 0);
    windows::<two::Values>(0.9, 0.5, 0);
    windows::<inv::Values>(0.1, 0.03, 1);
}

#[test]
fn the_lead_class_takes_the_sign_that_adds_to_the_compliance_drift() {
    // Issue 23: the class's cumulative deviation has the sign that adds to the members'
    // compliance drift under the default (resisting) load, the worst case over signs, in
    // every design; the other sign cancels part of it. Lumped model, default experiments.
    fn p2p<V: Mechanism>(t: f64, set: impl Fn(&mut groups::Stage)) -> f64 {
        let mut m = lumped::<V>();
        for i in 0..V::STAGES {
            set(m.values.stage_mut(i));
        }
        m.initialize(0.0).unwrap();
        run(&mut m, t, 1e-3);
        m.values.transmission_mut().transmission_error_peak_to_peak
    }
    fn check<V: Mechanism>(t: f64) {
        let class = p2p::<V>(t, |s| s.lead_accuracy_class = 3);
        let opposite = p2p::<V>(t, |s| {
            // Class P3's figures by hand with the other sign: +12 um / 300 mm, 6 um per rev.
            s.screw_lead_deviation = 12e-6 / 0.3;
            s.nut_lead_deviation = 12e-6 / 0.3;
            s.screw_lead_error_amplitude = 3e-6;
            s.nut_lead_error_amplitude = 3e-6;
        });
        let perfect = p2p::<V>(t, |_| {});
        eprintln!(
            "{}: class P3 {class:.4e} m, opposite sign {opposite:.4e} m, perfect {perfect:.4e} m",
            std::any::type_name::<V>()
        );
        assert!(
            class > perfect && perfect > opposite,
            "{class} {perfect} {opposite}"
        );
    }
    check::<inv::Values>(0.2);
    check::<std_::Values>(0.2);
    check::<two::Values>(2.7);
}

#[test]
fn secant_stiffness_is_below_the_tangent_under_load() {
    // Issue 23: inverted threads at 20 kN, tangent about 914 N/um, secant about 675 N/um
    // (the Hertz contacts stiffen with load, so the secant from no load is the lower).
    let mut m = lumped::<inv::Values>();
    m.values.ramp.duration = 0.0;
    m.initialize(0.0).unwrap();
    let st = &m.values.stage;
    let (k, ks) = (st.axial_stiffness, st.axial_secant_stiffness);
    eprintln!("tangent {:.1} N/um, secant {:.1} N/um", k / 1e6, ks / 1e6);
    assert!(ks < k && ks > 0.5 * k, "{k} {ks}");
    // By definition: the secant times the curve's deflection is the load.
    let el = &m.sim.as_ref().unwrap().elastic()[0];
    let f = m.values.stage.thread_axial_force;
    assert_relative_eq!(ks * el.curve.deflection(f), f, max_relative = 1e-9);
}
