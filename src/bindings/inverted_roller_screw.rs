//! Binding of the `InvertedRollerScrew` FMU (`modelDescription/InvertedRollerScrew.xml`)
//! to its plant.
//!
//! One binding file per FMU, named after the snake-case model identifier: build.rs declares
//! this module and lists [`instantiate`] in the registry, [`crate::registry::FMUS`].
//! Variables: [`crate::generated::inverted_roller_screw`];
//! model: `Model<inverted_roller_screw::Values>`
//! (the `Mechanism` impl of `inverted_roller_screw::Values`).

use crate::fmi::adapter::FmuModel;
use crate::generated::inverted_roller_screw;
use super::roller_screws::mechanisms::{common_groups, single_stage};
use super::roller_screws::{Mechanism, Model, Note, RollerLayout};
use crate::generated::groups;
use physics::roller_screw::kinematics::{self, RollerSpeeds};
use physics::roller_screw::rollers::{Axial, Member, Rotation};

/// A new model of the `InvertedRollerScrew` FMU at the start values of its table.
pub fn instantiate() -> Box<dyn FmuModel> {
    Box::new(Model::<inverted_roller_screw::Values>::new())
}

impl Mechanism for inverted_roller_screw::Values {
    const STAGES: usize = 1;
    common_groups!();
    single_stage!();
    fn stage_lead(&self, _i: usize) -> f64 {
        // Nut driven, screw translates: v_sz = omega_n n_n P / (2 pi) (seed 001).
        kinematics::lead(self.stage.nut_starts, self.stage.pitch)
    }
    fn roller_speeds(&self, _i: usize, drive_speed: f64) -> RollerSpeeds {
        kinematics::inverted_roller_speeds(
            drive_speed,
            self.stage.screw_pitch_diameter,
            self.stage.roller_pitch_diameter,
        )
    }
    fn mating_gear_pitch_diameter(&self, _i: usize) -> f64 {
        self.stage.screw_pitch_diameter
    }
    fn kinematic_notes(&self, _i: usize, notes: &mut Vec<Note>) {
        // Rollers do not move axially relative to the screw when the screw's helix equals the
        // roller's (seed 002: "the screw and rollers have the same helix angle").
        let s = &self.stage;
        let screw = kinematics::helix_angle(s.screw_starts, s.pitch, s.screw_pitch_diameter);
        let roller = kinematics::helix_angle(s.roller_starts, s.pitch, s.roller_pitch_diameter);
        if (screw / roller - 1.0).abs() > 1e-3 {
            notes.push(Note::Info(format!(
                "screw helix angle {:.3} deg differs from the roller helix angle {:.3} deg",
                screw.to_degrees(),
                roller.to_degrees()
            )));
        }
    }
    fn stage_stroke(&self, _i: usize) -> f64 {
        // The rollers travel with the screw inside the nut's threaded length: the stroke is
        // that length minus the roller's (its threads and both gears).
        let s = &self.stage;
        s.nut_length - (s.engaged_threads as f64 * s.pitch + 2.0 * s.gear_face_width)
    }
    fn stroke_rule(&self) -> &'static str {
        "nutLength - (engagedThreads pitch + 2 gearFaceWidth)"
    }
    fn roller_layout(&self, _i: usize) -> RollerLayout {
        // Nut driven, screw translates without turning; rollers and cage travel with the
        // screw and mesh with its gears; screw and nut left-hand, rollers right-hand.
        RollerLayout {
            screw: Member {
                rotation: Rotation::Fixed,
                axial: Axial::Member(0),
            },
            nut: Member {
                rotation: Rotation::Drive,
                axial: Axial::Fixed,
            },
            carrier_is_nut: false,
            internal_gears: false,
            member_hand: -1.0,
            roller_hand: 1.0,
        }
    }
}
