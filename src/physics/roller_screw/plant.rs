//! The interface every model of the drive train offers a simulation: equations (through
//! `OdeSystem`), error scales (`Nominal`), an initial state, and outputs from a state.
//! Implemented by the lumped drive train ([`crate::roller_screw::drivetrain::DriveTrain`]) and the roller
//! train (`rollers::RollerTrain`); a new mechanism adds a plant of its own.

use crate::ode::{Nominal, OdeSystem};
use crate::roller_screw::drivetrain::Snapshot;
use crate::roller_screw::rollers::RollerForces;

/// A model of the drive train over one communication step (its inputs held).
pub(crate) trait Plant: OdeSystem + Nominal {
    /// Writes the start state at time t into `y` (length [`OdeSystem::dim`]).
    fn initial(&self, t: f64, y: &mut [f64]);
    /// Outputs at (t, y) in the lumped model's terms; a roller-level plant also writes the
    /// forces of each simulated roller into `forces` when given.
    fn outputs(&self, t: f64, y: &[f64], forces: Option<&mut [Vec<RollerForces>]>) -> Snapshot;
}
