//! Planetary roller screw physics and the companion plants of a servo axis, with no FMI in
//! sight. The folders follow the concepts:
//!
//! - [`ode`]: time integration, apart from the equations: the `Integrator` methods
//!   (RK4, Dormand-Prince 5(4) in `ode`, the implicit ESDIRK methods and their block LU in
//!   [`ode::implicit`]), their step control and limits, and [`ode::trajectory`], the one
//!   stepper that advances every plant (time, state, solver, events, save and restore) with
//!   the byte codec of saved states ([`ode::codec`]);
//! - [`roller_screw`]: the roller screw: its design, kinematics, threads and elasticity,
//!   flank contact, gears, efficiency, operating envelope, and the two plants (the lumped
//!   drive train and the roller level) with the simulation that runs them;
//! - one module per companion plant: [`gear_pair`] (the non-dimensional gear pair with
//!   backlash, for nonlinear analysis), [`servo_motor`] (a PMSM with its current loops),
//!   [`position_controller`] (profile generator and cascaded position and speed loops) and
//!   [`load_profile`] (a force over time).
//!
//! Sources are cited as in the repository's `fmu-pack/doc/references.md` (seed 000 to 003 are
//! the four papers the project implements). The plants use the ode layer; the ode layer knows
//! no plant.

#![warn(missing_docs)]

pub mod gear_pair;
pub mod load_profile;
pub mod ode;
pub mod position_controller;
pub mod roller_screw;
pub mod servo_motor;
