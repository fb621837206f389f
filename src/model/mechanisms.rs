//! The three mechanisms: which member is driven, which translates, their leads and roller
//! kinematics (formulas in [`super::kinematics`]).

use super::kinematics::{self, RollerSpeeds};
use super::rollers::{Axial, Coupling, Member, Rotation};
use super::{threads, Mechanism, Note, RollerLayout};
use crate::generated::{groups, inverted_roller_screw, roller_screw, two_stage_roller_screw};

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
    };
}

/// Standard PRSM: the nut's helix should equal the roller's (n_n / d_n = n_r / d_r,
/// physics.md); seed 000's design does not meet this (5 starts on 45 mm against 1 on 10 mm).
fn standard_helix_note(prefix: &str, s: &groups::Stage, notes: &mut Vec<Note>) {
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

impl Mechanism for roller_screw::Values {
    const STAGES: usize = 1;
    common_groups!();
    fn stage(&self, _i: usize) -> &groups::Stage {
        &self.stage
    }
    fn stage_mut(&mut self, _i: usize) -> &mut groups::Stage {
        &mut self.stage
    }
    fn stage_lead(&self, _i: usize) -> f64 {
        // Screw driven, nut translates: v_N = omega_s n_s P / (2 pi) (seed 003).
        kinematics::lead(self.stage.screw_starts, self.stage.pitch)
    }
    fn roller_speeds(&self, _i: usize, drive_speed: f64) -> RollerSpeeds {
        kinematics::standard_roller_speeds(
            drive_speed,
            self.stage.screw_pitch_diameter,
            self.stage.roller_pitch_diameter,
        )
    }
    fn stage_mass(&self, _i: usize) -> f64 {
        self.load.mass
    }
    fn mating_gear_pitch_diameter(&self, _i: usize) -> f64 {
        self.stage.nut_pitch_diameter_value()
    }
    fn kinematic_notes(&self, _i: usize, notes: &mut Vec<Note>) {
        standard_helix_note("", &self.stage, notes);
    }
    fn roller_layout(&self, _i: usize) -> RollerLayout {
        // Screw driven, nut translates; rollers travel with the nut and mesh with its ring
        // gears; all threads left-hand so that a positive screw speed moves the nut in +x.
        RollerLayout::standard(Rotation::Drive, Axial::Fixed, Axial::Member(0))
    }
    fn roller_outputs(&mut self, _i: usize) -> &mut groups::Roller {
        &mut self.roller
    }
}

impl Mechanism for inverted_roller_screw::Values {
    const STAGES: usize = 1;
    common_groups!();
    fn stage(&self, _i: usize) -> &groups::Stage {
        &self.stage
    }
    fn stage_mut(&mut self, _i: usize) -> &mut groups::Stage {
        &mut self.stage
    }
    fn stage_lead(&self, _i: usize) -> f64 {
        // Nut driven, screw translates: v_sz = omega_n n_n P / (2 pi) (seed 001).
        kinematics::lead(self.stage.nut_starts, self.stage.pitch)
    }
    fn roller_speeds(&self, _i: usize, drive_speed: f64) -> RollerSpeeds {
        kinematics::inverted_roller_speeds(
            drive_speed,
            self.stage.screw_pitch_diameter,
            self.stage.roller_pitch_diameter,
        )
    }
    fn stage_mass(&self, _i: usize) -> f64 {
        self.load.mass
    }
    fn mating_gear_pitch_diameter(&self, _i: usize) -> f64 {
        self.stage.screw_pitch_diameter
    }
    fn kinematic_notes(&self, _i: usize, notes: &mut Vec<Note>) {
        // Rollers do not move axially relative to the screw when the screw's helix equals the
        // roller's (seed 002: "the screw and rollers have the same helix angle").
        let s = &self.stage;
        let screw = kinematics::helix_angle(s.screw_starts, s.pitch, s.screw_pitch_diameter);
        let roller = kinematics::helix_angle(s.roller_starts, s.pitch, s.roller_pitch_diameter);
        if (screw / roller - 1.0).abs() > 1e-3 {
            notes.push(Note::Info(format!(
                "screw helix angle {:.3} deg differs from the roller helix angle {:.3} deg",
                screw.to_degrees(),
                roller.to_degrees()
            )));
        }
    }
    fn roller_layout(&self, _i: usize) -> RollerLayout {
        // Nut driven, screw translates without turning; rollers and cage travel with the
        // screw and mesh with its gears; screw and nut left-hand, rollers right-hand.
        RollerLayout {
            screw: Member {
                rotation: Rotation::Fixed,
                axial: Axial::Member(0),
            },
            nut: Member {
                rotation: Rotation::Drive,
                axial: Axial::Fixed,
            },
            carrier_is_nut: false,
            internal_gears: false,
            member_hand: -1.0,
            roller_hand: 1.0,
        }
    }
    fn roller_outputs(&mut self, _i: usize) -> &mut groups::Roller {
        &mut self.roller
    }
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
    fn write_members(&mut self, out: &physics::simulation::Outputs) {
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
