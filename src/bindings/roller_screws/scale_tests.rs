//! Issue 25: no accepted step leaves physical scale, and RK4's fixed step is refused at
//! initialization, naming the largest stable step, when it is beyond its stability limit.

use super::*;
use crate::generated::{
    inverted_roller_screw as inv, roller_screw as std_, two_stage_roller_screw as two,
};

/// The largest stable step an RK4 refusal names \[s\].
fn stable_step(message: &str) -> f64 {
    message
        .split("the largest stable step is ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no stable step in {message}"))
}

/// Every output Real of the model finite.
fn outputs_finite<V: Mechanism>(m: &Model<V>) -> Result<(), String> {
    for v in V::variables() {
        if v.causality == Causality::Output {
            if let Some(x) = m.values.real(v.vr) {
                if !x.is_finite() {
                    return Err(format!("{} = {x}", v.name));
                }
            }
        }
    }
    Ok(())
}

/// RK4 at solver.fixedStep `h` on dynamics.model `model`: the refusal's stable step, or None
/// when it initializes; then at the named step (or `h`) a run of `t_end` in 0.1 ms steps:
/// the time reached and the failure, if any.
fn rk4_run<V: Mechanism>(model: i32, h: f64, t_end: f64) -> (Option<f64>, f64, Option<StepError>) {
    let mut m = Model::<V>::new();
    m.values.dynamics_mut().model = model;
    m.values.solver_mut().method = 1;
    m.values.solver_mut().fixed_step = h;
    let refused = match m.initialize(0.0) {
        Ok(_) => None,
        Err(e) => {
            assert!(e.contains("solver.fixedStep = "), "{e}");
            let s = stable_step(&e);
            m.values.solver_mut().fixed_step = s;
            m.initialize(0.0)
                .unwrap_or_else(|e| panic!("at the stable step {s}: {e}"));
            Some(s)
        }
    };
    let mut k = 0;
    while m.time() < t_end - 1e-12 {
        k += 1;
        if let Err(e) = m.step(k as f64 * 1e-4) {
            outputs_finite(&m).unwrap();
            return (refused, m.time(), Some(e));
        }
        outputs_finite(&m).unwrap();
    }
    (refused, m.time(), None)
}

/// RK4 at its default step (solver.fixedStep 2e-5 s; the two-stage's 5e-5 s) on all three
/// roller screws and every dynamic model either runs (the lumped model) or is refused at
/// initialization naming a smaller stable step (the roller level), at which it initializes
/// and runs; outputs finite throughout. Checked over the first 20 ms (the whole default experiment at the named
/// steps: fmu-pack/doc/physics.md, Physical scale, from tests/bench/rk4_steps.py).
#[test]
fn rk4_at_its_default_step_runs_or_is_refused_naming_a_stable_step() {
    fn check<V: Mechanism>(name: &str, default: f64) {
        for model in [0, 1, 2] {
            let (refused, reached, failure) = rk4_run::<V>(model, default, 0.02);
            eprintln!("{name} model {model}: refused naming {refused:?}, reached {reached} s");
            assert_eq!(failure, None, "{name} model {model}");
            assert!((reached - 0.02).abs() < 1e-12, "{name} model {model}");
            assert_eq!(
                refused.is_some(),
                model > 0,
                "{name} model {model}: {refused:?}"
            );
            if let Some(s) = refused {
                assert!(s < default && s > 1e-7, "{name} model {model}: {s}");
            }
        }
    }
    check::<inv::Values>("InvertedRollerScrew", 2e-5);
    check::<std_::Values>("RollerScrew", 2e-5);
    check::<two::Values>("TwoStageRollerScrew", 5e-5);
}

/// A fixed step that diverges (RK4 at 2e-5 s on the standard roller level, set after
/// initializing at the stable step: in process only, the FMI layer refuses it) is stopped
/// at the first substep whose state leaves physical scale: the step fails with that cause,
/// the model stays at the last accepted state, whose outputs are finite and whose load is
/// within its stroke. Without the bounds the same run accepts states far beyond them (the
/// issue's -7.6e29 m) or outputs that are not finite before the state turns non-finite.
#[test]
fn a_diverging_step_is_refused_before_any_output_shows_it() {
    let run = |bounded: bool| {
        let mut m = Model::<std_::Values>::new();
        m.values.solver_mut().method = 1;
        m.values.solver_mut().fixed_step = 7e-6;
        m.initialize(0.0).unwrap();
        if !bounded {
            m.sim.as_mut().unwrap().set_scale(Scale::default());
        }
        m.values.solver_mut().fixed_step = 2e-5;
        let mut k = 0;
        let mut worst = 0.0f64;
        loop {
            k += 1;
            let r = m.step(k as f64 * 1e-4);
            worst = worst.max(m.values.load().position.abs());
            if outputs_finite(&m).is_err() {
                worst = f64::INFINITY;
            }
            if let Err(e) = r {
                return (m.time(), worst, e, outputs_finite(&m));
            }
            assert!(k < 2000, "no failure in 0.2 s");
        }
    };
    let (t, worst, e, finite) = run(true);
    eprintln!("bounded: failed at {t} s: {e}; largest |load.position| {worst} m");
    assert!(
        matches!(
            e,
            StepError::Integrator(StepFailure {
                cause: physics::ode::FailureCause::Unphysical { .. },
                ..
            })
        ),
        "{e:?}"
    );
    assert_eq!(finite, Ok(()));
    // Within the stroke (0.22 m back, 0.22 m forward of the start by default) plus its margin.
    assert!(worst < 1.0, "{worst}");
    let (t_free, worst_free, e_free, _) = run(false);
    eprintln!("unbounded: failed at {t_free} s: {e_free}; largest |load.position| {worst_free} m");
    assert!(
        matches!(
            e_free,
            StepError::Integrator(StepFailure {
                cause: physics::ode::FailureCause::NonFiniteState { .. },
                ..
            })
        ),
        "{e_free:?}"
    );
    assert!(worst_free > 1.0, "{worst_free}");
}

/// The bounds of the default assemblies are far from any state the default experiment
/// reaches: each default run (adaptive, every model) completes with the bounds checked.
#[test]
fn default_runs_stay_within_physical_scale() {
    fn check<V: Mechanism>(name: &str) {
        for model in [0, 1, 3] {
            let mut m = Model::<V>::new();
            m.values.dynamics_mut().model = model;
            m.initialize(0.0).unwrap();
            let s = m.sim.as_ref().unwrap();
            let scale = s.scale();
            assert!(
                scale.deflection[0] > 0.0 && scale.deflection[0] < 1.0,
                "{scale:?}"
            );
            assert!(scale.critical_speed.is_finite(), "{scale:?}");
            for k in 1..=50 {
                m.step(k as f64 * 1e-3)
                    .unwrap_or_else(|e| panic!("{name} model {model}: {e}"));
            }
        }
    }
    check::<inv::Values>("InvertedRollerScrew");
    check::<std_::Values>("RollerScrew");
    check::<two::Values>("TwoStageRollerScrew");
}
