//! Binding of the `TwoStageRollerScrew` FMU (`modelDescription/TwoStageRollerScrew.xml`)
//! to its plant.
//!
//! One binding file per FMU, named after the snake-case model identifier: build.rs declares
//! this module and lists [`instantiate`] in the registry, [`crate::registry::FMUS`].
//! Variables: [`crate::generated::two_stage_roller_screw`];
//! model: `Model<two_stage_roller_screw::Values>`
//! (the `Mechanism` impl of `two_stage_roller_screw::Values`).

use crate::fmi::adapter::FmuModel;
use crate::generated::two_stage_roller_screw;
use super::roller_screws::mechanisms::{common_groups, standard_helix_note};
use super::roller_screws::{Mechanism, Model, Note, RollerLayout};
use crate::generated::groups;
use physics::roller_screw::kinematics::{self, RollerSpeeds};
use physics::roller_screw::rollers::{Axial, Coupling, Rotation};
use physics::roller_screw::threads;

/// A new model of the `TwoStageRollerScrew` FMU at the start values of its table.
pub fn instantiate() -> Box<dyn FmuModel> {
    Box::new(Model::<two_stage_roller_screw::Values>::new())
}

impl Mechanism for two_stage_roller_screw::Values {
    const STAGES: usize = 2;
    common_groups!();
    fn stage(&self, i: usize) -> &groups::Stage {
        if i == 0 {
            &self.stage1
        } else {
            &self.stage2
        }
    }
    fn stage_mut(&mut self, i: usize) -> &mut groups::Stage {
        if i == 0 {
            &mut self.stage1
        } else {
            &mut self.stage2
        }
    }
    fn stage_lead(&self, i: usize) -> f64 {
        // Both screws turn at the primary screw speed (hexagonal profile), each stage a standard
        // PRSM: v_N1 = v_N22 = omega_s n_s P / (2 pi), v_N2 = v_N1 + v_N22 (seed 003).
        let s = self.stage(i);
        kinematics::lead(s.screw_starts, s.pitch)
    }
    fn roller_speeds(&self, i: usize, drive_speed: f64) -> RollerSpeeds {
        let s = self.stage(i);
        kinematics::standard_roller_speeds(
            drive_speed,
            s.screw_pitch_diameter,
            s.roller_pitch_diameter,
        )
    }
    fn stage_mass(&self, i: usize) -> f64 {
        if i == 0 {
            // With the compliant bearing the secondary screw is a body of its own.
            match self.coupling() {
                Some(c) => self.intermediate.mass - c.screw_mass,
                None => self.intermediate.mass,
            }
        } else {
            self.load.mass
        }
    }
    fn mating_gear_pitch_diameter(&self, i: usize) -> f64 {
        self.stage(i).nut_pitch_diameter_value()
    }
    fn kinematic_notes(&self, i: usize, notes: &mut Vec<Note>) {
        standard_helix_note(&format!("stage{}.", i + 1), self.stage(i), notes);
    }
    fn roller_layout(&self, i: usize) -> RollerLayout {
        // Stage 1 moves the primary nut (member 0); the hexagonal profile turns the secondary
        // screw with the primary screw and the thrust bearing carries it with the primary nut
        // (both rigid couplings); stage 2 moves the secondary nut and push rod (member 1).
        if i == 0 {
            RollerLayout::standard(Rotation::Drive, Axial::Fixed, Axial::Member(0))
        } else if self.coupling().is_some() {
            RollerLayout::standard(Rotation::Coupled, Axial::Coupled, Axial::Member(1))
        } else {
            RollerLayout::standard(Rotation::Drive, Axial::Member(0), Axial::Member(1))
        }
    }
    fn coupling_outputs(&mut self, bearing_force: f64, hexagon_torque: f64) {
        self.intermediate.bearing_force = bearing_force;
        self.intermediate.hexagon_torque = hexagon_torque;
    }
    fn coupling(&self) -> Option<Coupling> {
        let m = &self.intermediate;
        let compliant =
            m.bearing_stiffness > 0.0 && m.hexagon_stiffness > 0.0 && self.dynamics.model != 0;
        compliant.then_some(Coupling {
            hexagon_stiffness: m.hexagon_stiffness,
            hexagon_damping: m.hexagon_damping,
            screw_inertia: m.secondary_screw_inertia,
            bearing_stiffness: m.bearing_stiffness,
            bearing_damping: m.bearing_damping,
            screw_mass: m.secondary_screw_mass,
        })
    }
    fn roller_outputs(&mut self, i: usize) -> &mut groups::Roller {
        if i == 0 {
            &mut self.roller1
        } else {
            &mut self.roller2
        }
    }
    fn rollers(&self, i: usize) -> &groups::Roller {
        if i == 0 {
            &self.roller1
        } else {
            &self.roller2
        }
    }
    fn write_members(&mut self, out: &physics::roller_screw::simulation::Outputs) {
        self.intermediate.position = out.member_position[0];
        self.intermediate.velocity = out.member_velocity[0];
    }
    fn column_segments(&self) -> (Vec<threads::Segment>, bool) {
        // Seed 003: the primary screw (stage 1) stands on the base, the secondary hollow screw
        // (stage 2) carries the push rod: a stepped fixed-free column, thin part at the base.
        let seg = |s: &groups::Stage| {
            threads::Segment::tube(
                s.screw_pitch_diameter - 2.0 * s.dedendum_ratio * s.pitch,
                s.screw_bore,
                s.screw_length,
            )
        };
        (vec![seg(&self.stage1), seg(&self.stage2)], true)
    }
}
