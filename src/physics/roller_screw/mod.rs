//! The planetary roller screw: from its design to its equations of motion.
//!
//! Layers, from the formulas up (each uses only the ones before it):
//! - formulas: [`kinematics`] (rigid speeds and leads), [`ramp`] (the load ramp), [`elastic`]
//!   (thread compliance, Hertz), [`flank`] (the flank pair's geometry and slip), [`contact`]
//!   (penalty and friction laws), [`gear`] (the synchronizing gear mesh: stiffness, backlash,
//!   meshing impact, tolerances), [`engagement`] (threads entering and leaving the nut),
//!   [`member`] (the long member's compliance between support and engagement);
//! - the design and what is built from it: [`design`], [`threads`] (load distribution,
//!   force-deflection curves, strength and buckling), [`efficiency`] (the closed-form losses);
//! - the operating envelope: [`envelope`] (end stops, whirling speed, load ratings);
//! - equations of motion: [`drivetrain`] (lumped: the stage springs) and [`rollers`] (roller
//!   level: every roller's contacts), both offering the [`plant`] interface, and [`spectrum`]
//!   (the transmission error's orders);
//! - [`scale`]: the bounds no physical run passes, checked on every step;
//! - [`simulation`]: an assembly's plant on an [`crate::ode::trajectory::Trajectory`], with the
//!   transmission-error statistics.

pub mod contact;
pub mod design;
pub mod detrend;
pub mod drivetrain;
pub mod efficiency;
pub mod elastic;
pub mod engagement;
pub mod envelope;
pub(crate) mod exact;
pub mod flank;
pub mod gear;
pub mod kinematics;
pub mod member;
pub mod plant;
pub mod ramp;
pub mod rollers;
pub mod scale;
pub mod simulation;
pub mod spectrum;
pub mod stretch;
pub mod threads;
