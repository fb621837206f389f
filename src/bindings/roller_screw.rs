//! Binding of the `RollerScrew` FMU (`modelDescription/RollerScrew.xml`)
//! to its plant.
//!
//! One binding file per FMU, named after the snake-case model identifier: build.rs declares
//! this module and lists [`instantiate`] in the registry, [`crate::registry::FMUS`].
//! Variables: [`crate::generated::roller_screw`];
//! model: `Model<roller_screw::Values>`
//! (the `Mechanism` impl of `roller_screw::Values`).

use crate::fmi::adapter::FmuModel;
use crate::generated::roller_screw;
use super::roller_screws::mechanisms::{common_groups, single_stage, standard_helix_note};
use super::roller_screws::{Mechanism, Model, Note, RollerLayout};
use crate::generated::groups;
use physics::roller_screw::kinematics::{self, RollerSpeeds};
use physics::roller_screw::rollers::{Axial, Rotation};

/// A new model of the `RollerScrew` FMU at the start values of its table.
pub fn instantiate() -> Box<dyn FmuModel> {
    Box::new(Model::<roller_screw::Values>::new())
}

impl Mechanism for roller_screw::Values {
    const STAGES: usize = 1;
    common_groups!();
    single_stage!();
    fn stage_lead(&self, _i: usize) -> f64 {
        // Screw driven, nut translates: v_N = omega_s n_s P / (2 pi) (seed 003).
        kinematics::lead(self.stage.screw_starts, self.stage.pitch)
    }
    fn roller_speeds(&self, _i: usize, drive_speed: f64) -> RollerSpeeds {
        kinematics::standard_roller_speeds(
            drive_speed,
            self.stage.screw_pitch_diameter,
            self.stage.roller_pitch_diameter,
        )
    }
    fn mating_gear_pitch_diameter(&self, _i: usize) -> f64 {
        self.stage.nut_pitch_diameter_value()
    }
    fn kinematic_notes(&self, _i: usize, notes: &mut Vec<Note>) {
        standard_helix_note("", &self.stage, notes);
    }
    fn roller_layout(&self, _i: usize) -> RollerLayout {
        // Screw driven, nut translates; rollers travel with the nut and mesh with its ring
        // gears; all threads left-hand so that a positive screw speed moves the nut in +x.
        RollerLayout::standard(Rotation::Drive, Axial::Fixed, Axial::Member(0))
    }
}
