//! Tests of the manufacturing errors besides the lead errors (fmu-pack/doc/physics.md,
//! Manufacturing errors): radial run-out, per-roller pitch-diameter and pitch deviations,
//! the load-sharing factor; each against an estimate from the thread model's side curves,
//! solved here on its own.

use super::tests::energy_residual;
use super::*;
use crate::generated::{
    inverted_roller_screw as inv, roller_screw as std_, two_stage_roller_screw as two,
};
use std::f64::consts::PI;

use super::tests::run;

fn inverted(model: i32) -> Model<inv::Values> {
    let mut m = Model::<inv::Values>::new();
    m.values.dynamics_mut().model = model;
    // The discrete thread engagement loads the phase groups unevenly by itself (engagement.rs);
    // off here so that each test sees its manufacturing error alone against the side curves.
    m.values.stage.discrete_engagement = false;
    m
}

/// Net axial load of a roller: the mean of its screw-side and nut-side axial forces \[N\].
fn roller_load(f: &rollers::RollerForces) -> f64 {
    0.5 * (f.screw_axial.abs() + f.nut_axial.abs())
}

/// Root of an increasing function g on [lo, hi] by bisection.
fn bisect(g: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..90 {
        let mid = 0.5 * (lo + hi);
        if g(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The independent quasi-static estimate: each roller j a series of its screw side and nut
/// side, each side's two flanks closed by the radial interference gaps[j] (axial, [screw
/// side, nut side]), a flank carrying the side curve's force of its approach (nothing with a
/// gap); the sides carry the same net force, their approaches add to the roller's total
/// U + d_j on the loaded flank (d_j an axial offset); all rollers at one common U carrying
/// `total` together. Returns each roller's net load \[N\].
fn parallel_rollers(
    screw: &threads::SpringCurve,
    nut: &threads::SpringCurve,
    gaps: &[[f64; 2]],
    offsets: &[f64],
    total: f64,
) -> Vec<f64> {
    let net = |c: &threads::SpringCurve, x: f64, gap: f64| {
        let on = |z: f64| if z > 0.0 { c.force(z).0 } else { 0.0 };
        on(x + gap) - on(gap - x)
    };
    let span = 1e-3;
    let side =
        |c: &threads::SpringCurve, f: f64, gap: f64| bisect(|x| net(c, x, gap) - f, -span, span);
    let approach = |f: f64, g: [f64; 2]| side(screw, f, g[0]) + side(nut, f, g[1]);
    let load = |u: f64, j: usize| {
        let target = u + offsets[j];
        bisect(|f| approach(f, gaps[j]) - target, -1e6, 1e6)
    };
    let n = gaps.len();
    let u = bisect(
        |u| (0..n).map(|j| load(u, j)).sum::<f64>() - total,
        -span,
        span,
    );
    (0..n).map(|j| load(u, j)).collect()
}

/// Largest over mean.
fn factor(loads: &[f64]) -> f64 {
    let mean = loads.iter().sum::<f64>() / loads.len() as f64;
    loads.iter().cloned().fold(0.0, f64::max) / mean
}

#[test]
fn a_larger_roller_takes_the_load_share_the_side_curves_give() {
    // Roller 1 of the inverted default 2 um over its pitch diameter: its flanks stand 1 um
    // further into screw and nut, 1 um tan(45 deg) axially per side. Estimate: the rollers in
    // parallel, each the series of its side curves with that interference, solved here.
    let dd = 2e-6;
    let with = |model: i32, friction: bool| {
        let mut m = inverted(model);
        m.values.roller.roller_pitch_diameter_deviation[0] = dd;
        if !friction {
            m.values.dynamics.static_friction = 0.0;
            m.values.dynamics.dynamic_friction = 0.0;
        }
        m.initialize(0.0).unwrap();
        run(&mut m, 0.2, 1e-3);
        m
    };
    let m = with(2, false);
    let tb = m.values.stage.flank_angle.tan();
    let mut gaps = vec![[0.0; 2]; 9];
    gaps[0] = [0.5 * dd * tb; 2];
    let el = &m.elastic()[0];
    let loads: Vec<f64> = m.roller_forces()[0].iter().map(roller_load).collect();
    let total: f64 = loads.iter().sum();
    let est = parallel_rollers(&el.screw_side, &el.nut_side, &gaps, &[0.0; 9], total);
    // Without friction the roller level agrees with the estimate roller by roller (2404.3 N
    // against 2404.3 N, the others 2199.47 N against 2199.46 N).
    for (a, b) in loads.iter().zip(&est) {
        assert!((a - b).abs() < 1e-3 * b, "{loads:?} against {est:?}");
    }
    assert!((m.values.stage.load_sharing_factor - factor(&est)).abs() < 1e-4);
    assert!((m.values.roller.roller_load_share[0] - factor(&est)).abs() < 1e-4);
    // With friction the rollers' axial thread forces carry the friction too (mean 2341 N
    // against 20 kN / 9 = 2222 N); the factor stays within 0.5 % of the estimate (1.0757
    // against 1.0796).
    let m = with(2, true);
    let loads: Vec<f64> = m.roller_forces()[0].iter().map(roller_load).collect();
    let total: f64 = loads.iter().sum();
    let est = parallel_rollers(&el.screw_side, &el.nut_side, &gaps, &[0.0; 9], total);
    let f = m.values.stage.load_sharing_factor;
    assert!(
        (f - factor(&est)).abs() < 5e-3 * factor(&est),
        "{f} against {}",
        factor(&est)
    );
    // The lumped model and the representative roller take the same solve from the stage
    // curve (the stage curve over n is the side curves in series): at the stage's thread
    // force they agree with the estimate to rounding (1.08195).
    for model in [0, 1] {
        let m = with(model, true);
        let force = m.values.stage.thread_axial_force.abs();
        let est = parallel_rollers(&el.screw_side, &el.nut_side, &gaps, &[0.0; 9], force);
        let f = m.values.stage.load_sharing_factor;
        assert!(
            (f - factor(&est)).abs() < 1e-5,
            "model {model}: {f} against {}",
            factor(&est)
        );
        assert!(f > 1.05);
    }
}

/// Least-squares fit of a0 + a cos(theta) + b sin(theta) to samples (theta, y): (a, b).
fn fit_harmonic(samples: &[(f64, f64)]) -> (f64, f64) {
    // Normal equations of the three basis functions.
    let mut m = [[0.0; 3]; 3];
    let mut r = [0.0; 3];
    for &(th, y) in samples {
        let basis = [1.0, th.cos(), th.sin()];
        for i in 0..3 {
            r[i] += basis[i] * y;
            for k in 0..3 {
                m[i][k] += basis[i] * basis[k];
            }
        }
    }
    // Gaussian elimination.
    for c in 0..3 {
        for i in c + 1..3 {
            let f = m[i][c] / m[c][c];
            let pivot = m[c];
            for (a, b) in m[i].iter_mut().zip(pivot).skip(c) {
                *a -= f * b;
            }
            r[i] -= f * r[c];
        }
    }
    let mut x = [0.0; 3];
    for i in (0..3).rev() {
        let s: f64 = (i + 1..3).map(|k| m[i][k] * x[k]).sum();
        x[i] = (r[i] - s) / m[i][i];
    }
    (x[1], x[2])
}

/// Samples of (drive angle, each roller's load).
type Samples = Vec<(f64, Vec<f64>)>;

/// The inverted default (every roller) with the screw's or the nut's run-out e, run to the
/// end of the default experiment: the model, samples after the ramp, the load-sharing
/// factor's largest value over them.
fn runout_run(screw: bool, e: f64) -> (Model<inv::Values>, Samples, f64) {
    let mut m = inverted(2);
    // The member's compliance tilts the transmission error with the stroke (F / (E A) per
    // metre, member.rs); it is a source of its own, off here so the run-out stands alone.
    m.values.stage.member_compliance = false;
    if screw {
        m.values.stage.screw_runout = e;
    } else {
        m.values.stage.nut_runout = e;
    }
    m.initialize(0.0).unwrap();
    run(&mut m, 0.1, 1e-3);
    let mut samples = Vec::new();
    let mut lsf = 0.0f64;
    let mut k = 0;
    while m.time() < 0.2 - 1e-12 {
        k += 1;
        m.step(0.1 + k as f64 * 1e-3).unwrap();
        let loads: Vec<f64> = m.roller_forces()[0].iter().map(roller_load).collect();
        samples.push((m.values.drive.angle, loads));
        lsf = lsf.max(m.values.stage.load_sharing_factor);
    }
    (m, samples, lsf)
}

#[test]
fn run_out_varies_each_roller_once_per_relative_revolution_and_cancels_in_the_travel() {
    // The screw's thread surface at material angle chi lies e cos(chi) further out (phase 0):
    // roller j, at orbit angle h_j + c phi on the inverted PRSM's fixed screw, meets it at
    // chi = h_j + c phi, a screw-side interference e tan(beta) cos(chi); the nut's (turning
    // with the drive) at chi = h_j + (c - 1) phi lies further out, away from the roller: -e
    // tan(beta) cos(chi) on the nut side. Estimate: the rollers in parallel with these
    // interferences, solved at each sample from the side curves; the fitted first harmonic
    // of roller 1's load is compared with the estimate's.
    let e = 5e-6;
    for screw in [true, false] {
        let (m, samples, lsf) = runout_run(screw, e);
        let design = stage_design(&m.values.stage);
        let c = m.values.roller_layout(0).ratios(&design).orbit;
        let rate = if screw { c } else { c - 1.0 };
        let tb = m.values.stage.flank_angle.tan();
        let el = &m.elastic()[0];
        let mut model = Vec::new();
        let mut est = Vec::new();
        for (phi, loads) in samples.iter().step_by(5) {
            let total: f64 = loads.iter().sum();
            let gaps: Vec<[f64; 2]> = (0..9)
                .map(|j| {
                    let d = e * tb * (2.0 * PI * j as f64 / 9.0 + rate * phi).cos();
                    if screw {
                        [d, 0.0]
                    } else {
                        [0.0, -d]
                    }
                })
                .collect();
            let q = parallel_rollers(&el.screw_side, &el.nut_side, &gaps, &[0.0; 9], total);
            model.push((rate * phi, loads[0]));
            est.push((rate * phi, q[0]));
        }
        let (a, b) = fit_harmonic(&model);
        let (a0, b0) = fit_harmonic(&est);
        let sign = if screw { 1.0 } else { -1.0 };
        println!("screw {screw}: model {a} {b}, estimate {a0} {b0}, factor {lsf}");
        // In phase with the interference (its cos term, sign by side), the amplitude of the
        // estimate.
        assert!(sign * a > 0.0 && sign * a0 > 0.0, "{a} {a0}");
        assert!(
            (a - a0).abs() < 0.05 * a0.abs(),
            "model {a} N against {a0} N"
        );
        assert!(b.abs() < 0.1 * a.abs(), "out of phase part {b} N of {a} N");
        // The rollers' interferences sum to zero at every angle (sum_j cos(h_j + x) = 0 for
        // n >= 2, and every power of them at order 1 too): the travel has no once-per-
        // revolution term, only a constant shift of second order. Against e tan(beta) = 5 um,
        // the amplitude a single roller would move the screw by:
        // The screw's run-out would show at the orbit order c (the spectrum's), the nut's at
        // |1 - c|; over the window the whole transmission error moves by less than 1 % of it.
        let t = &m.values.transmission;
        if screw {
            assert!(
                t.transmission_error_orbit_order < 1e-3 * e * tb,
                "{}",
                t.transmission_error_orbit_order
            );
        }
        assert!(
            t.transmission_error_peak_to_peak < 1e-2 * e * tb,
            "{}",
            t.transmission_error_peak_to_peak
        );
        assert!(lsf > 1.1);
    }
}

#[test]
fn a_roller_pitch_deviation_is_taken_up_by_its_tilt_within_the_journal_clearance() {
    // Roller 1's thread stretched by eps: its flank at station xi lies eps xi off axially,
    // -eps xi in the screw side's approach and +eps xi in the nut side's. A tilt g_r of the
    // roller in its radial-axial plane changes the loaded flanks' approaches by -g_r xi
    // tan(beta) on the screw side and +g_r xi tan(beta) on the nut side: g_r = -eps / tan(beta)
    // cancels the pitch deviation on both sides at every station. The journals let the roller
    // tilt by up to clearance / station = 5 um / 14.5 mm (eps up to 3.4e-4 at 45 deg): within
    // that the roller keeps its load. Beyond, the rest acts as a rigid roller's would: to first
    // order the total approach shifts by eps' (x_n - x_s), x_s, x_n the load centres of the
    // sides from the thread model's stations at the held load (estimate from the side
    // curves, with rigid journals). The journals' penalty contact is far softer than the
    // threads, so the roller level tilts on past the clearance and keeps most of its load
    // (measured at eps = 1e-3: +0.49 N, against +11.8 N with rigid journals and +18.0 N for a
    // rigid roller): it lies between. The lumped model takes the rigid-journal rule, a bound.
    // Without friction, to compare loads directly.
    let with = |model: i32, eps: f64| {
        let mut m = inverted(model);
        m.values.roller.roller_pitch_deviation[0] = eps;
        m.values.dynamics.static_friction = 0.0;
        m.values.dynamics.dynamic_friction = 0.0;
        m.initialize(0.0).unwrap();
        run(&mut m, 0.2, 1e-3);
        m
    };
    let m = with(2, 2e-4);
    let loads: Vec<f64> = m.roller_forces()[0].iter().map(roller_load).collect();
    let mean = loads.iter().sum::<f64>() / 9.0;
    assert!((loads[0] - mean).abs() < 1e-6 * mean, "{loads:?}");
    let l = with(0, 2e-4);
    assert!((l.values.stage.load_sharing_factor - 1.0).abs() < 1e-9);
    // Past the clearance.
    let eps = 1e-3;
    let m = with(2, eps);
    let el = &m.elastic()[0];
    let s = &m.values.stage;
    let station =
        0.5 * s.engaged_threads as f64 * s.pitch + s.gear_face_width + 0.5 * s.journal_diameter;
    let rest = eps - s.flank_angle.tan() * s.journal_clearance / station;
    let (hs, hn) = el.halves(m.values.load.force);
    let centre = |h: &[(f64, f64); 2]| h.iter().map(|(w, xi)| w * xi).sum::<f64>();
    let lever = centre(&hn) - centre(&hs);
    let forces = &m.roller_forces()[0];
    let loaded = forces[1].deflection.signum();
    let loads: Vec<f64> = forces.iter().map(roller_load).collect();
    let total: f64 = loads.iter().sum();
    let mean = total / 9.0;
    let mut offsets = vec![0.0; 9];
    offsets[0] = loaded * rest * lever;
    let est = parallel_rollers(
        &el.screw_side,
        &el.nut_side,
        &[[0.0; 2]; 9],
        &offsets,
        total,
    );
    let full = {
        let mut o = vec![0.0; 9];
        o[0] = loaded * eps * lever;
        parallel_rollers(&el.screw_side, &el.nut_side, &[[0.0; 2]; 9], &o, total)
    };
    let (d_model, d_est, d_full) = (loads[0] - mean, est[0] - mean, full[0] - mean);
    assert!(d_full > d_est && d_est > 5.0, "{d_full} {d_est}");
    assert!(
        d_model > 0.0 && d_model < d_est,
        "model {d_model} N, rigid journals {d_est} N"
    );
    let l = with(0, eps);
    let force = l.values.stage.thread_axial_force.abs();
    let lumped = parallel_rollers(
        &el.screw_side,
        &el.nut_side,
        &[[0.0; 2]; 9],
        &offsets,
        force,
    );
    let share = lumped[0] / (lumped.iter().sum::<f64>() / 9.0);
    let f = l.values.roller.roller_load_share[0];
    assert!((f - share).abs() < 1e-6, "lumped {f} against {share}");
}

#[test]
fn manufacturing_errors_keep_the_energy_account_closed() {
    // Run-out (its rate along the material angle enters the orbit, skew and member rotation
    // at roller level and the drive torque in the lumped model), per-roller pitch-diameter and
    // pitch deviations: every force stays the gradient of the stored energy.
    for model in [0, 1, 2] {
        let mut m = inverted(model);
        m.values.stage.screw_runout = 5e-6;
        m.values.stage.screw_runout_phase = 0.3;
        m.values.stage.nut_runout = 4e-6;
        m.values.stage.nut_runout_phase = -1.0;
        for k in 0..9 {
            m.values.roller.roller_pitch_diameter_deviation[k] = 1e-6 * (k as f64 - 4.0) / 2.0;
            m.values.roller.roller_pitch_deviation[k] = 1e-4 * ((k % 3) as f64 - 1.0);
        }
        m.initialize(0.0).unwrap();
        run(&mut m, 0.15, 1e-4);
        let r = energy_residual(&mut m);
        assert!(r.abs() < 1e-6, "model {model}: relative residual {r}");
    }
    // The two-stage: errors on each stage (its own per-roller group), lumped and roller level.
    for model in [0, 1] {
        let mut m = Model::<two::Values>::new();
        m.values.dynamics_mut().model = model;
        m.values.stage1.screw_runout = 5e-6;
        m.values.roller1.roller_pitch_diameter_deviation[2] = 2e-6;
        m.values.stage2.nut_runout = 5e-6;
        m.values.roller2.roller_pitch_deviation[0] = 5e-4;
        m.initialize(0.0).unwrap();
        run(&mut m, 0.3, 1e-3);
        let r = energy_residual(&mut m);
        assert!(
            r.abs() < 1e-6,
            "two-stage model {model}: relative residual {r}"
        );
        assert!(m.values.stage1.load_sharing_factor > 1.01);
        assert!(m.values.stage2.load_sharing_factor > 1.01);
    }
}

#[test]
fn bad_error_parameters_are_refused() {
    let refused = |set: &dyn Fn(&mut Model<inv::Values>), what: &str| {
        let mut m = inverted(1);
        set(&mut m);
        let e = m.initialize(0.0).unwrap_err();
        assert!(e.contains(what), "{e}");
    };
    refused(&|m| m.values.stage.screw_runout = f64::NAN, "screwRunout");
    refused(&|m| m.values.stage.nut_runout = -1e-6, "nutRunout");
    refused(
        &|m| m.values.stage.nut_runout_phase = f64::INFINITY,
        "nutRunoutPhase",
    );
    refused(
        &|m| m.values.roller.roller_pitch_diameter_deviation[3] = 1e-3,
        "roller[4].pitchDiameterDeviation",
    );
    refused(
        &|m| m.values.roller.roller_pitch_deviation[0] = f64::NAN,
        "roller[1].pitchDeviation",
    );
    // A roller the stage does not have: refused rather than ignored.
    refused(
        &|m| {
            m.values.stage.roller_count = 8;
            m.values.roller.roller_pitch_diameter_deviation[8] = 1e-6;
        },
        "only rollerCount = 8",
    );
    // Perfect geometry stays the default: one roller per phase in step with the others.
    let mut m = inverted(2);
    m.initialize(0.0).unwrap();
    run(&mut m, 0.05, 1e-3);
    assert!((m.values.stage.load_sharing_factor - 1.0).abs() < 1e-6);
}

#[test]
fn two_run_outs_leave_a_second_order_once_per_drive_revolution_term() {
    // Derivation: the rollers in parallel on rigid members, roller j's interference a_j =
    // tan(beta) [e_S cos(h_j + c phi) + e_N cos(h_j + (c - 1) phi)] (phases 0), sum_j G(U +
    // a_j) = F. To first order sum_j a_j = 0 (n >= 2); to second order the common deflection
    // moves by dU = -(G'' / 2 G') mean_j a_j^2, and mean_j a_j^2 = tan^2(beta) [e_S^2 / 2 +
    // e_N^2 / 2 + e_S e_N cos(phi)] for n >= 3: the cross term of the two run-outs is once
    // per drive revolution (the relative angle of screw and nut), of amplitude
    //   (G'' / 2 G') tan^2(beta) e_S e_N   (G''/G' = F''/F' of the stage curve at the load).
    // One run-out alone leaves only a constant.
    let e = 5e-6;
    for model in [0, 2] {
        let mut m = inverted(model);
        m.values.stage.screw_runout = e;
        m.values.stage.nut_runout = e;
        m.initialize(0.0).unwrap();
        run(&mut m, 0.2, 1e-3);
        let curve = &m.elastic()[0].curve;
        let u0 = curve.deflection(20e3);
        let h = 1e-8;
        let (k0, k1) = (curve.force(u0 - h).1, curve.force(u0 + h).1);
        let ratio = (k1 - k0) / (2.0 * h) / curve.force(u0).1;
        let tb = m.values.stage.flank_angle.tan();
        let expected = 0.5 * ratio * tb * tb * e * e;
        let got = m.values.transmission.transmission_error_drive_order;
        println!("model {model}: drive order {got} m, estimate {expected} m (G''/G' {ratio} 1/m)");
        assert!(
            (got - expected).abs() < 0.15 * expected,
            "model {model}: {got} against {expected}"
        );
    }
}

#[test]
fn run_out_of_the_standard_screw_loads_the_rollers_it_faces() {
    // Standard PRSM (screw driven, nut fixed, ring gears): roller j at orbit angle h_j + c phi
    // meets the turning screw at chi = h_j + (c - 1) phi; its run-out e cos(chi) pushes into
    // the roller where chi = 0. The fitted first harmonic of roller 1's load against the
    // side-curve estimate, as for the inverted design.
    let e = 5e-6;
    let mut m = Model::<std_::Values>::new();
    m.values.dynamics_mut().model = 2;
    m.values.stage.discrete_engagement = false;
    m.values.stage.screw_runout = e;
    m.initialize(0.0).unwrap();
    let t_end = 0.2;
    let ramp = m.values.ramp.duration;
    run(&mut m, ramp, 1e-3);
    let n = m.values.stage.roller_count as usize;
    let design = stage_design(&m.values.stage);
    let rate = m.values.roller_layout(0).ratios(&design).orbit - 1.0;
    let tb = m.values.stage.flank_angle.tan();
    let (mut model, mut est) = (Vec::new(), Vec::new());
    let mut k = 0;
    while m.time() < t_end - 1e-12 {
        k += 1;
        m.step(ramp + k as f64 * 1e-3).unwrap();
        if k % 5 != 0 {
            continue;
        }
        let phi = m.values.drive.angle;
        let loads: Vec<f64> = m.roller_forces()[0].iter().map(roller_load).collect();
        let total: f64 = loads.iter().sum();
        let gaps: Vec<[f64; 2]> = (0..n)
            .map(|j| {
                [
                    e * tb * (2.0 * PI * j as f64 / n as f64 + rate * phi).cos(),
                    0.0,
                ]
            })
            .collect();
        let el = &m.elastic()[0];
        let q = parallel_rollers(&el.screw_side, &el.nut_side, &gaps, &vec![0.0; n], total);
        model.push((rate * phi, loads[0]));
        est.push((rate * phi, q[0]));
    }
    let (a, b) = fit_harmonic(&model);
    let (a0, _) = fit_harmonic(&est);
    println!("standard: model {a} {b}, estimate {a0}");
    assert!(a > 0.0 && a0 > 0.0, "{a} {a0}");
    assert!((a - a0).abs() < 0.05 * a0, "model {a} N against {a0} N");
    assert!(b.abs() < 0.1 * a, "out of phase part {b} N of {a} N");
}
