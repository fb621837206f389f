//! What the roller screw bindings share in implementing [`super::Mechanism`]: the accessors
//! of the common variable groups, the standard PRSM's helix check, the nut pitch diameter.
//! Each FMU's own mechanism (which member is driven, which translates, leads, roller
//! kinematics) is in its binding file.

use super::Note;
use crate::generated::groups;
use physics::roller_screw::kinematics;

/// The accessors of the variable groups every roller screw FMU has.
macro_rules! common_groups {
    () => {
        fn drive(&self) -> &groups::Drive {
            &self.drive
        }
        fn drive_mut(&mut self) -> &mut groups::Drive {
            &mut self.drive
        }
        fn load(&self) -> &groups::Load {
            &self.load
        }
        fn load_mut(&mut self) -> &mut groups::Load {
            &mut self.load
        }
        fn ramp(&self) -> &groups::Ramp {
            &self.ramp
        }
        fn ramp_mut(&mut self) -> &mut groups::Ramp {
            &mut self.ramp
        }
        fn solver(&self) -> &groups::Solver {
            &self.solver
        }
        fn solver_mut(&mut self) -> &mut groups::Solver {
            &mut self.solver
        }
        fn transmission_mut(&mut self) -> &mut groups::Transmission {
            &mut self.transmission
        }
        fn energy_mut(&mut self) -> &mut groups::Energy {
            &mut self.energy
        }
        fn material(&self) -> &groups::Material {
            &self.material
        }
        fn strength(&self) -> &groups::Strength {
            &self.strength
        }
        fn strength_mut(&mut self) -> &mut groups::Strength {
            &mut self.strength
        }
        fn dynamics(&self) -> &groups::Dynamics {
            &self.dynamics
        }
        fn dynamics_mut(&mut self) -> &mut groups::Dynamics {
            &mut self.dynamics
        }
        fn stroke(&self) -> &groups::Stroke {
            &self.stroke
        }
        fn stroke_mut(&mut self) -> &mut groups::Stroke {
            &mut self.stroke
        }
        fn speed(&self) -> &groups::Speed {
            &self.speed
        }
        fn speed_mut(&mut self) -> &mut groups::Speed {
            &mut self.speed
        }
        fn rating_mut(&mut self) -> &mut groups::Rating {
            &mut self.rating
        }
    };
}

pub(crate) use common_groups;

/// The accessors of a single-stage FMU: its one stage, its roller outputs, the payload as
/// the stage's moved mass.
macro_rules! single_stage {
    () => {
        fn stage(&self, _i: usize) -> &groups::Stage {
            &self.stage
        }
        fn stage_mut(&mut self, _i: usize) -> &mut groups::Stage {
            &mut self.stage
        }
        fn stage_mass(&self, _i: usize) -> f64 {
            self.load.mass
        }
        fn roller_outputs(&mut self, _i: usize) -> &mut groups::Roller {
            &mut self.roller
        }
        fn rollers(&self, _i: usize) -> &groups::Roller {
            &self.roller
        }
    };
}
pub(crate) use single_stage;

/// Standard PRSM: the nut's helix should equal the roller's (n_n / d_n = n_r / d_r,
/// physics.md); seed 000's design does not meet this (5 starts on 45 mm against 1 on 10 mm).
pub(crate) fn standard_helix_note(prefix: &str, s: &groups::Stage, notes: &mut Vec<Note>) {
    let nut = kinematics::helix_angle(s.nut_starts, s.pitch, s.nut_pitch_diameter_value());
    let roller = kinematics::helix_angle(s.roller_starts, s.pitch, s.roller_pitch_diameter);
    if (nut / roller - 1.0).abs() > 1e-3 {
        notes.push(Note::Info(format!(
            "{prefix}nut helix angle {:.3} deg differs from the roller helix angle {:.3} deg: a real nut and roller would slip or the rollers migrate; the rigid kinematics assume neither",
            nut.to_degrees(),
            roller.to_degrees()
        )));
    }
}

impl groups::Stage {
    /// d_n from the assembly condition (not the stored calculated parameter, which may not
    /// be updated yet during checks).
    pub fn nut_pitch_diameter_value(&self) -> f64 {
        kinematics::nut_pitch_diameter(self.screw_pitch_diameter, self.roller_pitch_diameter)
    }
}
