//! Binding of the `RollerScrew` FMU (`modelDescription/RollerScrew.xml`)
//! to its plant.
//!
//! One binding file per FMU, named after the snake-case model identifier: build.rs declares
//! this module and lists [`instantiate`] in the registry, [`crate::registry::FMUS`].
//! Variables: [`crate::generated::roller_screw`];
//! plant: `Model<roller_screw::Values>`
//! (the `Mechanism` impl of `roller_screw::Values`).

use crate::fmi::adapter::FmuModel;
use crate::generated::roller_screw;
use crate::model::Model;

/// A new model of the `RollerScrew` FMU at the start values of its table.
pub fn instantiate() -> Box<dyn FmuModel> {
    Box::new(Model::<roller_screw::Values>::new())
}
