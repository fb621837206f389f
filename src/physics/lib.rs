//! Planetary roller screw physics, with no FMI in sight: value types describe a design
//! ([`design`]), the models turn it into equations ([`drivetrain`]: the lumped stage springs;
//! [`rollers`]: every roller's contacts), and the integrators ([`integrator`]) advance them.
//! Sources are cited as in the repository's `fmu-pack/doc/references.md` (seed 000 to 003 are
//! the four papers the project implements).
//!
//! Layers inside, from the formulas up:
//! - formulas: [`kinematics`], [`ramp`], [`elastic`] (thread compliance, Hertz), [`contact`]
//!   (penalty and friction laws), [`gear`] (mesh stiffness, backlash, meshing impact, and the
//!   non-dimensional gear pair's oscillator);
//! - the design and what is built from it: [`design`], [`threads`] (load distribution,
//!   force-deflection curves, strength and buckling);
//! - the operating envelope: [`envelope`] (end stops, whirling speed, load ratings);
//! - equations of motion: [`drivetrain`] (lumped) and [`rollers`] (roller level), both
//!   offering the [`plant`] interface; [`gear_pair`], the non-dimensional gear pair with
//!   backlash as a plant of its own, with its transitions located;
//! - time integration: [`integrator`] (RK4, Dormand-Prince, TR-BDF2), [`trajectory`] (time,
//!   state and solver of any plant, with its save and restore) and [`simulation`] (a roller
//!   screw assembly's plant, trajectory and transmission-error statistics).
//!
//! The formulas and the design use only the layers before them (gear's oscillator also
//! implements the integrator's equation-system traits); the equations of motion, the plant
//! interface and the simulation share types with one another.

#![warn(missing_docs)]

pub mod contact;
pub mod design;
pub mod drivetrain;
pub mod efficiency;
pub mod elastic;
pub mod engagement;
pub mod envelope;
mod exact;
pub mod flank;
pub mod gear;
pub mod gear_pair;
pub mod implicit;
pub mod integrator;
pub mod kinematics;
pub mod load_profile;
pub mod member;
pub mod plant;
pub mod position_controller;
pub mod ramp;
pub mod rollers;
pub mod servo_motor;
pub mod simulation;
pub mod spectrum;
pub mod threads;
pub mod trajectory;
