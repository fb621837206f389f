//! Planetary roller screw physics, with no FMI in sight: value types describe a design
//! ([`design`]), the models turn it into equations ([`drivetrain`]: the lumped stage springs;
//! [`rollers`]: every roller's contacts), and the integrators ([`integrator`]) advance them.
//! Sources are cited as in the repository's `fmu-pack/doc/references.md` (seed 000 to 003 are
//! the four papers the project implements).
//!
//! Layers inside, each using only those listed before it:
//! - formulas: [`kinematics`], [`ramp`], [`elastic`] (thread compliance, Hertz), [`contact`]
//!   (penalty and friction laws), [`gear`] (mesh stiffness);
//! - the design and what is built from it: [`design`], [`threads`] (load distribution,
//!   force-deflection curves, strength and buckling);
//! - equations of motion: [`drivetrain`], [`rollers`];
//! - time integration: [`integrator`].

#![warn(missing_docs)]

pub mod contact;
pub mod design;
pub mod drivetrain;
pub mod elastic;
pub mod gear;
pub mod integrator;
pub mod kinematics;
pub mod plant;
pub mod ramp;
pub mod rollers;
pub mod simulation;
pub mod threads;
