//! Binding of the `TwoStageRollerScrew` FMU (`modelDescription/TwoStageRollerScrew.xml`)
//! to its plant.
//!
//! One binding file per FMU, named after the snake-case model identifier: build.rs declares
//! this module and lists [`instantiate`] in the registry, [`crate::registry::FMUS`].
//! Variables: [`crate::generated::two_stage_roller_screw`];
//! plant: `Model<two_stage_roller_screw::Values>`
//! (the `Mechanism` impl of `two_stage_roller_screw::Values`).

use crate::fmi::adapter::FmuModel;
use crate::generated::two_stage_roller_screw;
use crate::model::Model;

/// A new model of the `TwoStageRollerScrew` FMU at the start values of its table.
pub fn instantiate() -> Box<dyn FmuModel> {
    Box::new(Model::<two_stage_roller_screw::Values>::new())
}
