//! Physics tests of the models: rigid limit, steady state against the seeds' formulas,
//! energy balance, convergence as the step shrinks.

use super::*;
use crate::generated::{
    inverted_roller_screw as inv, roller_screw as std_, two_stage_roller_screw as two,
};
use approx::assert_relative_eq;
use std::f64::consts::PI;

/// The lumped model (dynamics.model = 0): the tests of issues 2 and 3.
fn lumped<V: Mechanism>() -> Model<V> {
    let mut m = Model::<V>::new();
    m.values.dynamics_mut().model = 0;
    m
}

/// Communication steps of `h` from the current time to `t_end`, points at multiples of h.
fn run<V: Mechanism>(m: &mut Model<V>, t_end: f64, h: f64) {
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
    // Steady state: the threads carry the 20 kN load; the damper carries nothing (v = v_rigid).
    assert_relative_eq!(te, -curve.deflection(20e3), max_relative = 1e-3);
    assert_relative_eq!(m.values.stage.thread_axial_force, 20e3, max_relative = 1e-3);
    // The stiffness output against the static deflection of a second run 1 % heavier.
    let mut heavier = lumped::<inv::Values>();
    heavier.values.load.force *= 1.01;
    heavier.initialize(0.0).unwrap();
    run(&mut heavier, 0.2, 1e-4);
    let te2 = heavier.values.transmission.transmission_error;
    let secant = 0.01 * 20e3 / (te - te2);
    assert_relative_eq!(m.values.stage.axial_stiffness, secant, max_relative = 1e-2);
    // Drive torque of an ideal screw: T = F L / (2 pi).
    assert_relative_eq!(
        m.values.drive.torque,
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

#[test]
fn stiffness_rises_with_load_and_lies_in_the_reported_range() {
    // Published axial stiffness of roller screw nuts of 20 to 30 mm screws is of the order of
    // a few hundred to about 1500 N/um (catalogue values); ours at 20 kN:
    for k in [
        {
            let mut m = lumped::<inv::Values>();
            m.initialize(0.0).unwrap();
            let c = &m.elastic()[0].curve;
            (c.force(c.deflection(5e3)).1, c.force(c.deflection(20e3)).1)
        },
        {
            let mut m = lumped::<std_::Values>();
            m.initialize(0.0).unwrap();
            let c = &m.elastic()[0].curve;
            (c.force(c.deflection(5e3)).1, c.force(c.deflection(20e3)).1)
        },
    ] {
        assert!(k.1 > k.0, "stiffness must rise with load: {k:?}");
        assert!(k.1 > 200e6 && k.1 < 2000e6, "{} N/um", k.1 * 1e-6);
    }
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
fn energy_residual<V: Mechanism>(m: &mut Model<V>) -> f64 {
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
    // Above the 20 kN load torque F L / (2 pi) = 39.8 N m (lead 12.5 mm): accelerates.
    m.values.drive.torque_command = 50.0;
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

// ---- Roller level (dynamics.model 1 and 2) ----

fn roller<V: Mechanism>(model: i32) -> Model<V> {
    let mut m = Model::<V>::new();
    m.values.dynamics_mut().model = model;
    m
}

#[test]
fn roller_level_mean_speeds_are_the_kinematic_ones() {
    // Seed 001 Table 3: the paper's multibody model is within 2 %. Ours: the mean speeds over
    // the steady window are the rigid kinematics to 1e-4 (contacts hold the positions, so the
    // means differ from the formulas only by vibration over the window).
    let wn = 1200.0 * 2.0 * PI / 60.0;
    let mut m = roller::<inv::Values>(1);
    m.initialize(0.0).unwrap();
    let (w, orbit, spin, v) = averages(&mut m, 0.1, 0.2, 1e-4);
    assert_relative_eq!(w, wn, max_relative = 1e-12);
    assert_relative_eq!(orbit, 0.625 * wn, max_relative = 1e-4);
    assert_relative_eq!(spin, 1.875 * wn, max_relative = 1e-4);
    assert_relative_eq!(v, wn * 4.5e-3 / (2.0 * PI), max_relative = 1e-4);
    // Standard PRSM (27/9/45 mm): omega_c = omega_s d_s / (2 (d_s + d_r)), spin (d_n / d_r) omega_c.
    let mut m = roller::<std_::Values>(1);
    m.initialize(0.0).unwrap();
    let (w, orbit, spin, v) = averages(&mut m, 0.1, 0.2, 1e-4);
    assert_relative_eq!(orbit, w * 27.0 / 72.0, max_relative = 1e-4);
    assert_relative_eq!(spin, 5.0 * w * 27.0 / 72.0, max_relative = 1e-4);
    assert_relative_eq!(v, w * 12.5e-3 / (2.0 * PI), max_relative = 1e-4);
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
    for (o, sp) in [(o1, s1), (o2, s2)] {
        assert_relative_eq!((o / n).to_degrees(), 300.0, max_relative = 1e-3);
        assert_relative_eq!((sp / n).to_degrees(), 1500.0, max_relative = 1e-3);
    }
}

#[test]
fn roller_level_energy_balance_closes() {
    for torque_driven in [false, true] {
        let mut m = roller::<inv::Values>(1);
        if torque_driven {
            m.values.drive.torque_driven = true;
            m.values.drive.torque_command = 18.0;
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
        let expected = -m.elastic()[0].curve.deflection(20e3);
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
fn one_representative_roller_equals_every_roller_in_phase() {
    // 45 screw gear teeth on 9 rollers: every roller meshes in phase, so one roller standing
    // for nine is the same model.
    let mut a = roller::<inv::Values>(1);
    let mut b = roller::<inv::Values>(2);
    a.initialize(0.0).unwrap();
    b.initialize(0.0).unwrap();
    run(&mut a, 0.12, 1e-4);
    run(&mut b, 0.12, 1e-4);
    let (ta, tb) = (
        a.values.transmission.transmission_error,
        b.values.transmission.transmission_error,
    );
    assert!((ta - tb).abs() < 1e-8, "{ta} {tb}");
    let f = &b.roller_forces()[0];
    for r in f {
        assert_relative_eq!(r.screw_contact, f[0].screw_contact, max_relative = 1e-6);
        assert_relative_eq!(r.nut_contact, f[0].nut_contact, max_relative = 1e-6);
    }
    assert_relative_eq!(
        a.values.stage.nut_contact_force,
        b.values.stage.nut_contact_force,
        max_relative = 1e-5
    );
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
    // 001's coefficients the nut side slides axially (the screw side rolls), so the losses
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
    // Seed 001's friction at work: the nut side slides along its flank at sin(beta) times the
    // screw speed, so its friction is the creep law's steady sliding value
    // mu_d N |v| / (|v| + mu_d s0 V_roll / L) (2.7 % below mu_d N at this rolling speed); the
    // screw side rolls and carries only the traction it needs.
    let mut m = roller::<inv::Values>(1);
    m.initialize(0.0).unwrap();
    run(&mut m, 0.2, 1e-3);
    let s = &m.values.stage;
    let wn = 1200.0 * 2.0 * PI / 60.0;
    let slide = (PI / 4.0).sin() * wn * 4.5e-3 / (2.0 * PI);
    let (rn, rr) = (18.75e-3, 3.75e-3);
    let v_roll = 0.5 * (rn * (wn - 0.625 * wn) + rr * 1.875 * wn);
    let d = &m.values.dynamics;
    let v_c = d.dynamic_friction * d.creep_length * v_roll / d.rolling_length;
    let expected = d.dynamic_friction * s.nut_contact_force * slide / (slide + v_c);
    assert_relative_eq!(s.nut_friction_force, expected, max_relative = 5e-3);
    assert!(
        s.screw_friction_force < 0.02 * s.screw_contact_force,
        "{}",
        s.screw_friction_force
    );
}

#[test]
fn gears_that_cannot_mesh_are_refused() {
    // A ring gear with fewer teeth than the roller gear has no real contact ratio.
    let mut m = roller::<std_::Values>(1);
    m.values.stage.mating_gear_teeth = 10;
    let e = m.initialize(0.0).unwrap_err();
    assert!(e.contains("contact ratio"), "{e}");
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
