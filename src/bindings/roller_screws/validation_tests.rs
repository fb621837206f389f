//! Tests of the parameter validation: the ranges come from the variable tables
//! (`crate::variables::check_ranges`, worded as the FMI layer's set calls word them), the
//! bounds a table cannot express are refused by hand, and the thread model's typed refusals
//! are worded with the parameter at fault.

use super::*;
use crate::generated::{
    inverted_roller_screw as inv, roller_screw as std_, two_stage_roller_screw as two,
};
use crate::variables::VarInfo;

fn refusal<V: Mechanism>(set: impl Fn(&mut V)) -> String {
    let mut m = Model::<V>::new();
    set(&mut m.values);
    m.validate().unwrap_err()
}

#[test]
fn the_tables_ranges_are_refused_with_the_variable_its_value_and_the_bound() {
    assert_eq!(
        refusal::<std_::Values>(|v| v.solver.method = 6),
        "solver.method = 6 is above its maximum 5"
    );
    assert_eq!(
        refusal::<std_::Values>(|v| v.dynamics.model = -1),
        "dynamics.model = -1 is below its minimum 0"
    );
    assert_eq!(
        refusal::<std_::Values>(|v| v.stage.axial_damping = -1.0),
        "axialDamping = -1 is below its minimum 0"
    );
    assert_eq!(
        refusal::<inv::Values>(|v| v.roller.roller_pitch_deviation[1] = 2e-3),
        "roller[2].pitchDeviation = 0.002 is above its maximum 0.001"
    );
    assert_eq!(
        refusal::<two::Values>(|v| v.stage2.gear_backlash = -1e-6),
        "stage2.gearBacklash = -0.000001 is below its minimum 0"
    );
    assert_eq!(
        refusal::<inv::Values>(|v| v.stage.gear_accuracy_grade = 13),
        "gearAccuracyGrade = 13 is above its maximum 12"
    );
    // Every code the table allows is a method (the old hand-written message offered 0 to 2).
    for code in 0..=5 {
        let mut m = Model::<std_::Values>::new();
        m.values.solver.method = code;
        assert!(m.validate().is_ok(), "solver.method = {code}");
    }
}

#[test]
fn bounds_the_tables_cannot_exclude_are_refused_by_hand() {
    // A bound that is never valid is not declared (issue 25): the tables' minimum of a
    // quantity that must be positive is a small positive value, so zero is refused with the
    // table's message; the hand-written checks stay behind it.
    assert_eq!(
        refusal::<std_::Values>(|v| v.stage.screw_pitch_diameter = -1e-3),
        "screwPitchDiameter = -0.001 is below its minimum 0.001"
    );
    assert_eq!(
        refusal::<std_::Values>(|v| v.stage.screw_pitch_diameter = 0.0),
        "screwPitchDiameter = 0 is below its minimum 0.001"
    );
    assert_eq!(
        refusal::<std_::Values>(|v| v.load.mass = 0.0),
        "load.mass = 0 is below its minimum 0.001"
    );
    // (0, 1.5) refused by hand, [0.05, 1.45] in the table.
    assert_eq!(
        refusal::<inv::Values>(|v| v.stage.flank_angle = 0.0),
        "flankAngle = 0 is below its minimum 0.05"
    );
    assert_eq!(
        refusal::<inv::Values>(|v| v.stage.flank_angle = 1.5),
        "flankAngle = 1.5 is above its maximum 1.45"
    );
}

/// The model indexes its per-thread arrays (shares, thread modifications) up to
/// engagedThreads: every FMU's table must keep it within their capacity, as no hand-written
/// check does any more.
#[test]
fn the_tables_hold_engaged_threads_within_the_arrays() {
    let capacity = groups::Stage::default().nut_thread_share.len();
    assert_eq!(
        capacity,
        groups::Stage::default().screw_thread_modification.len()
    );
    let tables: [&[VarInfo]; 3] = [
        std_::Values::variables(),
        inv::Values::variables(),
        two::Values::variables(),
    ];
    let mut seen = 0;
    for info in tables
        .iter()
        .flat_map(|t| t.iter())
        .filter(|i| i.name.ends_with("engagedThreads"))
    {
        let max = info.max.expect("engagedThreads declares a max");
        assert!(max <= capacity as f64, "{}: max {max}", info.name);
        assert_eq!(info.min, Some(1.0), "{}", info.name);
        seen += 1;
    }
    assert_eq!(seen, 4);
}

/// The thread model's refusals (physics `ThreadError`) in the words shown before physics
/// returned a typed error: the parameter, its value, the dimension it contradicts.
#[test]
fn thread_model_refusals_name_the_parameter() {
    let initialize = |m: &mut Model<std_::Values>| m.initialize(0.0).unwrap_err();
    let fresh = || {
        let mut m = Model::<std_::Values>::new();
        m.values.dynamics.model = 0;
        m
    };
    let s = fresh().values.stage.clone();
    let hf = s.dedendum_ratio * s.pitch;

    let mut m = fresh();
    m.values.stage.screw_bore = s.screw_pitch_diameter;
    assert_eq!(
        initialize(&mut m),
        format!(
            "screwBore {} m is not smaller than the screw root diameter {} m",
            s.screw_pitch_diameter,
            s.screw_pitch_diameter - 2.0 * hf
        )
    );

    let mut m = fresh();
    let dn = kinematics::nut_pitch_diameter(s.screw_pitch_diameter, s.roller_pitch_diameter);
    m.values.stage.nut_outer_diameter = dn;
    assert_eq!(
        initialize(&mut m),
        format!(
            "nutOuterDiameter {dn} m is not larger than the nut root diameter {} m",
            dn + 2.0 * hf
        )
    );

    // At 45 degrees a dedendum of 0.3 pitch makes the root p/2 + 2 hf tan(beta) = 1.1 p.
    let mut m = fresh();
    m.values.stage.dedendum_ratio = 0.3;
    let root = 0.5 * s.pitch + 2.0 * (0.3 * s.pitch) * s.flank_angle.tan();
    assert_eq!(
        initialize(&mut m),
        format!(
            "dedendumRatio 0.3 makes the tooth root {root:.3e} m (at flankAngle) thicker than pitch {} m",
            s.pitch
        )
    );

    // The two-stage screw names the stage as its variables' prefix.
    let mut m = Model::<two::Values>::new();
    m.values.dynamics.model = 0;
    let d = m.values.stage2.screw_pitch_diameter;
    m.values.stage2.screw_bore = d;
    let e = m.initialize(0.0).unwrap_err();
    assert!(
        e.starts_with(&format!("stage2.screwBore {d} m is not smaller than")),
        "{e}"
    );

    // Refusals validation forestalls (maxLoad) or that come from the solver, worded alike.
    assert_eq!(
        thread_message(
            &threads::ThreadError::MaxLoadNotPositive { max_load: 0.0 },
            ""
        ),
        "maxLoad must be positive, is 0"
    );
    assert_eq!(
        thread_message(
            &threads::ThreadError::LoadDistribution("singular thread stiffness matrix".into()),
            ""
        ),
        "the thread model of pitch, engagedThreads, flankAngle and the diameters: singular thread stiffness matrix"
    );
}
