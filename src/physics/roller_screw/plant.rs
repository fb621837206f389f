//! The interface every model of the drive train offers a simulation: equations (through
//! `OdeSystem`), error scales (`Nominal`), an initial state, and outputs from a state; and
//! what the models share: the held inputs ([`Held`]), the state vector's common prefix (drive
//! angle and speed, each member's position and velocity, the energy integrals) and the
//! outputs at an instant ([`Snapshot`]). Implemented by the lumped drive train
//! ([`crate::roller_screw::drivetrain::DriveTrain`]) and the roller train
//! (`rollers::RollerTrain`), each of which uses this module and not the other: a new
//! mechanism adds a plant of its own.

use crate::ode::{Nominal, OdeSystem};
use crate::roller_screw::ramp::ramp_factor;

/// Most stages in series (the two-stage PRSM).
pub const MAX_STAGES: usize = 2;

/// A model of the drive train over one communication step (its inputs held).
pub(crate) trait Plant: OdeSystem + Nominal {
    /// Writes the start state at time t into `y` (length [`OdeSystem::dim`]).
    fn initial(&self, t: f64, y: &mut [f64]);
    /// What a plant reports beyond the snapshot (the roller level: each simulated roller's
    /// forces; the lumped model: nothing).
    type Detail: ?Sized;
    /// Outputs at (t, y) in the lumped model's terms; the plant also writes its detail into
    /// `detail` when given.
    fn outputs(&self, t: f64, y: &[f64], detail: Option<&mut Self::Detail>) -> Snapshot;
}

/// Drive and load over one communication step: inputs held, the drive's causality and
/// inertia, the ramp. Shared by the lumped and the roller-level drive trains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Held {
    /// Drive-side inertia \[kg m^2\] (torque-driven only).
    pub inertia: f64,
    /// true: the drive is torque-driven (its speed a state); false: speed-driven.
    pub torque_driven: bool,
    /// Commanded drive speed omega_cmd (speed-driven) \[rad/s\].
    pub speed_command: f64,
    /// Commanded drive torque T_cmd (torque-driven) \[N m\].
    pub torque_command: f64,
    /// External axial force F_ext on the last member (the load), positive in +x \[N\].
    pub external_force: f64,
    /// Time the ramp starts at \[s\].
    pub start_time: f64,
    /// Duration of the ramp r(t) from 0 to 1 \[s\] (0: no ramp).
    pub ramp_duration: f64,
    /// Axial damping of each stage (tunable while running; the lumped model reads it every
    /// step) \[N s/m\].
    pub stage_damping: [f64; MAX_STAGES],
}

impl Held {
    /// Ramp factor r(t) in [0, 1] at time `t` \[s\]: scales the commands and the external force.
    pub fn ramp(&self, t: f64) -> f64 {
        ramp_factor(t - self.start_time, self.ramp_duration)
    }

    /// Drive speed: the state when torque-driven, else the ramped command.
    pub fn drive_speed(&self, t: f64, y: &[f64]) -> f64 {
        if self.torque_driven {
            y[OMEGA]
        } else {
            self.ramp(t) * self.speed_command
        }
    }
}

/// State dimension of the lumped drive train with this many stages: drive angle and speed,
/// position and velocity per axial member, three energy integrals.
pub(crate) const fn dim(stages: usize) -> usize {
    5 + 2 * stages
}

/// State index of the drive angle phi \[rad\] (the indices below place the rest).
pub(crate) const PHI: usize = 0;
/// State index of the drive speed omega \[rad/s\].
pub(crate) const OMEGA: usize = 1;
/// State index of the position of the axial member that stage i (0-based) moves \[m\].
pub(crate) const fn x(i: usize) -> usize {
    2 + 2 * i
}
/// State index of the velocity of the axial member that stage i (0-based) moves \[m/s\].
pub(crate) const fn v(i: usize) -> usize {
    3 + 2 * i
}
/// State index of the drive work integral \[J\].
pub(crate) const fn drive_work(stages: usize) -> usize {
    2 + 2 * stages
}
/// State index of the load work integral (work of the external force) \[J\].
pub(crate) const fn load_work(stages: usize) -> usize {
    3 + 2 * stages
}
/// State index of the energy dissipated by the dampers \[J\].
pub(crate) const fn dissipated(stages: usize) -> usize {
    4 + 2 * stages
}

/// Everything the outputs need at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Snapshot {
    /// Ramp factor r(t) \[-\].
    pub ramp: f64,
    /// Drive speed omega \[rad/s\].
    pub drive_speed: f64,
    /// Torque the threads take from the drive, T_m = sum L_i F_i / (2 pi) \[N m\].
    pub drive_torque: f64,
    /// Deflection of each stage's threads \[m\] (the whole compliance u_i less the member's).
    pub deflection: [f64; MAX_STAGES],
    /// Deflection of each stage's long member between support and engagement, C_i F_i \[m\], in
    /// the sense of the thread deflection (roller level: the engagement body's displacement
    /// on its spring, against the thread force on the translating member).
    pub member_deflection: [f64; MAX_STAGES],
    /// Thread axial force F_i of each stage on the member it moves (spring plus damping) \[N\].
    pub thread_force: [f64; MAX_STAGES],
    /// Position of the last member on the rigid kinematics, sum L_i phi / (2 pi) \[m\].
    pub rigid_position: f64,
    /// Stored energy: the threads' elastic energy, the axial members' kinetic energy and,
    /// torque-driven, the drive inertia's \[J\].
    pub stored_energy: f64,
}
