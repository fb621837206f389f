//! What the roller level reports: the plant interface (start state, outputs in the lumped
//! model's terms), the means over each stage's rollers, the two-stage coupling's forces.

use super::{body, roller, Axial, RollerForces, RollerTrain, Stage, ThreadSideForces};
use crate::roller_screw::plant::Plant;
use crate::roller_screw::plant::{v, x, Snapshot, MAX_STAGES, PHI};
use std::f64::consts::PI;

/// Roller-level quantities of one stage: means over the rollers.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageRollerOutputs {
    /// Normal thread contact force per roller, screw and nut side \[N\].
    pub screw_contact: f64,
    /// Nut side \[N\].
    pub nut_contact: f64,
    /// Friction force magnitude per roller, screw and nut side \[N\].
    pub screw_friction: f64,
    /// Nut side \[N\].
    pub nut_friction: f64,
    /// Gear forces at the left and right roller ends, signed by the flank \[N\].
    pub gear: [f64; 2],
    /// Journal forces, left and right \[N\].
    pub journal: [f64; 2],
    /// The first simulated roller's gear meshes (not a mean): transmission error over the half
    /// backlash, its rate, the mesh phase.
    pub mesh: super::GearMesh,
    /// Mean orbit and spin speeds of the simulated rollers, and the cage speed \[rad/s\].
    pub orbit_speed: f64,
    /// Spin relative to the carrier frame, positive for forward drive \[rad/s\].
    pub spin_speed: f64,
    /// Cage speed \[rad/s\].
    pub cage_speed: f64,
    /// The screw side's flank forces, friction and sliding, mean over the rollers.
    pub screw: ThreadSideForces,
    /// The nut side's.
    pub nut: ThreadSideForces,
}

impl Stage {
    /// Sign that makes the spin relative to the carrier positive for forward drive (the
    /// seeds' convention): -1 with ring gears, +1 with screw gears.
    pub(crate) fn spin_sign(&self) -> f64 {
        if self.gears.internal {
            -1.0
        } else {
            1.0
        }
    }
}

impl RollerTrain<'_> {
    /// Means over each stage's rollers of their forces (from `forces`, as written by
    /// [`Plant::outputs`]) and of their speeds (from the state).
    pub(crate) fn stage_outputs(
        &self,
        y: &[f64],
        forces: &[Vec<RollerForces>],
    ) -> [StageRollerOutputs; MAX_STAGES] {
        let mut out = [StageRollerOutputs::default(); MAX_STAGES];
        for (i, st) in self.stages.iter().enumerate() {
            let sign = st.spin_sign();
            let (mut orbit, mut spin) = (0.0, 0.0);
            for j in 0..st.simulated {
                let o = self.roller_offset(i, j);
                orbit += y[o + roller::ORBIT_RATE];
                spin += sign * (y[o + roller::SPIN_RATE] - y[o + roller::ORBIT_RATE]);
            }
            let simulated = st.simulated as f64;
            let f = &forces[i];
            let m = f.len().max(1) as f64;
            let mean = |g: &dyn Fn(&RollerForces) -> f64| f.iter().map(g).sum::<f64>() / m;
            out[i] = StageRollerOutputs {
                screw_contact: mean(&|x| x.screw_contact),
                nut_contact: mean(&|x| x.nut_contact),
                screw_friction: mean(&|x| x.screw_friction),
                nut_friction: mean(&|x| x.nut_friction),
                gear: [mean(&|x| x.gear[0]), mean(&|x| x.gear[1])],
                journal: [mean(&|x| x.journal[0]), mean(&|x| x.journal[1])],
                // Not a mean: the first roller's (the representative with dynamics.model 1).
                mesh: f.first().map_or_else(Default::default, |x| x.mesh),
                screw: ThreadSideForces::mean(f.iter().map(|x| &x.screw)),
                nut: ThreadSideForces::mean(f.iter().map(|x| &x.nut)),
                orbit_speed: orbit / simulated,
                spin_speed: spin / simulated,
                cage_speed: y[self.stage_offset(i) + body::SPEED],
            };
        }
        out
    }

    /// The two-stage coupling at drive speed `omega`: thrust bearing force \[N\] and hexagon
    /// torque \[N m\] (zero without a coupling).
    pub(crate) fn coupling_forces(&self, y: &[f64], omega: f64) -> (f64, f64) {
        let Some(cp) = &self.coupling else {
            return (0.0, 0.0);
        };
        let c = self.coupling_offset();
        let bearing = cp.bearing_stiffness * (y[x(0)] - y[c + body::POSITION])
            + cp.bearing_damping * (y[v(0)] - y[c + body::VELOCITY]);
        let hexagon = cp.hexagon_stiffness * (y[PHI] - y[c + body::ANGLE])
            + cp.hexagon_damping * (omega - y[c + body::SPEED]);
        (bearing, hexagon)
    }

    /// The lumped terms from the roller forces: each stage's thread force on the member it
    /// translates, its mean deflection, the rigid-body position.
    fn lumped_terms(&self, y: &[f64], forces: &[Vec<RollerForces>], s: &mut Snapshot) {
        for (i, st) in self.stages.iter().enumerate() {
            let w = st.weight();
            let f = &forces[i];
            let nut_moves = st.nut.axial == Axial::Member(i);
            s.thread_force[i] = -w
                * f.iter()
                    .map(|x| {
                        if nut_moves {
                            x.nut_axial
                        } else {
                            x.screw_axial
                        }
                    })
                    .sum::<f64>();
            s.deflection[i] = f.iter().map(|x| x.deflection).sum::<f64>() / f.len().max(1) as f64;
            if self.member_springs[i].is_some() {
                // The engagement body's displacement from the member's own position, q, against
                // the thread force on the translating member (the sense of the deflection: the
                // lumped model's C F).
                let base = if st.carrier_is_nut { st.screw } else { st.nut };
                let zb = match base.axial {
                    Axial::Fixed => 0.0,
                    Axial::Member(k) => y[x(k)],
                    Axial::Coupled => y[self.coupling_offset() + body::POSITION],
                };
                s.member_deflection[i] = zb - y[self.layout.engagement[i]];
            }
            s.rigid_position += self.lead[i] * y[PHI] / (2.0 * PI);
        }
    }
}

impl Plant for RollerTrain<'_> {
    fn initial(&self, t: f64, y: &mut [f64]) {
        RollerTrain::initial(self, t, y);
    }

    /// Each simulated roller's forces.
    type Detail = [Vec<RollerForces>];
    fn outputs(&self, t: f64, y: &[f64], forces: Option<&mut [Vec<RollerForces>]>) -> Snapshot {
        let mut local: Vec<Vec<RollerForces>>;
        let forces = match forces {
            Some(f) => f,
            None => {
                local = self
                    .stages
                    .iter()
                    .map(|s| vec![RollerForces::default(); s.simulated])
                    .collect();
                &mut local[..]
            }
        };
        let r = self.snapshot(t, y, Some(&mut *forces));
        self.gear_mesh_outputs(y, r.drive_speed, forces);
        let mut s = Snapshot {
            ramp: r.ramp,
            drive_speed: r.drive_speed,
            drive_torque: r.drive_torque,
            stored_energy: r.stored_energy,
            ..Default::default()
        };
        self.lumped_terms(y, forces, &mut s);
        s
    }
}
