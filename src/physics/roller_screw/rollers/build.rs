//! From a stage's design to its roller-level parameters: the layout of its members, the
//! roller's mass and inertias, the gears and journals.

use super::{Axial, FlankKinematics, Gears, Member, Rotation, Stage};
use crate::roller_screw::design::StageDesign;
use crate::roller_screw::elastic;
use crate::roller_screw::flank::FlankPair;
use crate::roller_screw::gear;
use crate::roller_screw::kinematics;
use crate::roller_screw::threads::StageElastic;
use std::f64::consts::PI;

/// How a stage sits in the roller-level model: members, gear type, thread hands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RollerLayout {
    /// How the screw turns and translates.
    pub screw: Member,
    /// How the nut turns and translates.
    pub nut: Member,
    /// The rollers and cage travel with the nut (standard) or the screw (inverted).
    pub carrier_is_nut: bool,
    /// The roller gears mesh with ring gears in the nut (standard) or the screw's gears.
    pub internal_gears: bool,
    /// Hand of the screw and nut threads (+1 right).
    pub member_hand: f64,
    /// Hand of the roller thread (+1 right).
    pub roller_hand: f64,
}

/// A stage's rigid speeds per drive rotation, as its layout turns them: the orbit c, the
/// rollers' absolute spin minus the orbit (-spin with the standard stage's ring gears, +spin
/// with the inverted stage's screw gears, as the rollers' initial state sets them), and
/// whether screw, nut and the gear member turn with the drive (1) or not (0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidRatios {
    /// Orbit per drive rotation \[-\].
    pub orbit: f64,
    /// Absolute spin minus orbit per drive rotation \[-\].
    pub spin: f64,
    /// Screw rotation per drive rotation \[-\].
    pub screw_turns: f64,
    /// Nut rotation per drive rotation \[-\].
    pub nut_turns: f64,
    /// Gear member rotation per drive rotation \[-\].
    pub gear_turns: f64,
}

impl RollerLayout {
    /// The rigid speeds of stage `s` per drive rotation (seeds 001/003's kinematics).
    pub fn ratios(&self, s: &StageDesign) -> RigidRatios {
        let (ds, dr) = (s.screw_pitch_diameter, s.roller_pitch_diameter);
        let inverted = self.screw.rotation == Rotation::Fixed;
        let k = if inverted {
            kinematics::inverted_roller_speeds(1.0, ds, dr)
        } else {
            kinematics::standard_roller_speeds(1.0, ds, dr)
        };
        let turns = |r: Rotation| if r == Rotation::Fixed { 0.0 } else { 1.0 };
        let gear_member = if self.internal_gears {
            self.nut.rotation
        } else {
            self.screw.rotation
        };
        RigidRatios {
            orbit: k.orbit,
            spin: if inverted { k.spin } else { -k.spin },
            screw_turns: turns(self.screw.rotation),
            nut_turns: turns(self.nut.rotation),
            gear_turns: turns(gear_member),
        }
    }

    /// A standard stage: nut fixed in rotation, ring gears in the nut, all threads left-hand.
    pub fn standard(
        screw_rotation: Rotation,
        screw_axial: Axial,
        nut_axial: Axial,
    ) -> RollerLayout {
        RollerLayout {
            screw: Member {
                rotation: screw_rotation,
                axial: screw_axial,
            },
            nut: Member {
                rotation: Rotation::Fixed,
                axial: nut_axial,
            },
            carrier_is_nut: true,
            internal_gears: true,
            member_hand: -1.0,
            roller_hand: -1.0,
        }
    }
}

/// The flank pair of one side of a stage for the contact search, with the layout's hands.
pub fn flank_pair(s: &StageDesign, lay: &RollerLayout, screw: bool) -> FlankPair {
    let (radius, starts) = if screw {
        (0.5 * s.screw_pitch_diameter, s.screw_starts)
    } else {
        (0.5 * s.nut_pitch_diameter(), s.nut_starts)
    };
    FlankPair {
        screw_side: screw,
        member_radius: radius,
        roller_radius: 0.5 * s.roller_pitch_diameter,
        member_lead: lay.member_hand * kinematics::lead(starts, s.pitch),
        roller_lead: lay.roller_hand * s.pitch,
        flank_angle: s.flank_angle,
    }
}

/// Roller mass and inertias \[kg\], \[kg m^2\]: a cylinder of the roller pitch diameter over the
/// threads and both gears, and two journals one diameter long.
pub fn roller_inertia(s: &StageDesign, density: f64) -> (f64, f64, f64) {
    let r = 0.5 * s.roller_pitch_diameter;
    let body_length = s.engaged_threads.max(1) as f64 * s.pitch + 2.0 * s.gear_face_width;
    let rj = 0.5 * s.journal_diameter;
    let body = density * PI * r * r * body_length;
    let journals = 2.0 * density * PI * rj * rj * s.journal_diameter;
    let m = body + journals;
    let polar = 0.5 * body * r * r + 0.5 * journals * rj * rj;
    let length = body_length + 2.0 * s.journal_diameter;
    let transverse = m * (3.0 * r * r + length * length) / 12.0;
    (m, polar, transverse)
}

impl Stage {
    /// The roller-level parameters of a stage from its design, layout and thread model:
    /// every roller simulated, or representatives (`simulated_all` false): one per phase
    /// group (rollers 0 to G - 1, roller j standing for j, j + G, ...), or one for the whole
    /// stage above `max_phase_groups` (StageDesign::representatives).
    pub fn build(
        s: &StageDesign,
        lay: &RollerLayout,
        el: &StageElastic,
        simulated_all: bool,
        density: f64,
        mesh_transition: f64,
    ) -> Stage {
        let n = s.roller_count.max(1) as usize;
        let simulated = if simulated_all {
            n
        } else {
            s.representatives()
        };
        let screw_lead = lay.member_hand * kinematics::lead(s.screw_starts, s.pitch);
        let nut_lead = lay.member_hand * kinematics::lead(s.nut_starts, s.pitch);
        let (m, polar, transverse) = roller_inertia(s, density);
        let threaded = s.engaged_threads.max(1) as f64 * s.pitch;
        let errors = SimulatedErrors::of(s, n, simulated, simulated_all);
        Stage {
            rollers: n,
            simulated,
            screw: lay.screw,
            nut: lay.nut,
            carrier_is_nut: lay.carrier_is_nut,
            screw_radius: 0.5 * s.screw_pitch_diameter,
            roller_radius: 0.5 * s.roller_pitch_diameter,
            nut_radius: 0.5 * s.nut_pitch_diameter(),
            screw_lead,
            nut_lead,
            roller_lead: lay.roller_hand * s.pitch,
            sin_beta: s.flank_angle.sin(),
            screw_axial_to_normal: el.screw_axial_to_normal,
            nut_axial_to_normal: el.nut_axial_to_normal,
            // Two sides in series per roller, rollers in parallel: 2 c / n per contact gives
            // the stage damping c of the lumped model.
            thread_damping: 2.0 * s.axial_damping / n as f64,
            tan_beta: s.flank_angle.tan(),
            thread_clearance: s.thread_clearance,
            lead_errors: errors.lead,
            runouts: errors.runout,
            roller_errors: errors.roller,
            engagement: s.engagement(),
            phase_offsets: [screw_lead, nut_lead].map(|lead| phase_offsets(s, n, simulated, lead)),
            flanks: flank_kinematics(s, lay),
            spin_radius: spin_radii(s, el),
            gears: gears(s, lay, polar, threaded, mesh_transition),
            journal_station: 0.5 * threaded + s.gear_face_width + 0.5 * s.journal_diameter,
            journal_radius: 0.5 * s.journal_diameter,
            journal_clearance: s.journal_clearance,
            washer_clearance: s.washer_clearance,
            washer_radius: 0.5 * (s.screw_pitch_diameter + s.roller_pitch_diameter),
            roller_mass: m,
            roller_polar_inertia: polar,
            roller_transverse_inertia: transverse,
            cage_mass: s.cage_mass,
            cage_inertia: s.cage_inertia,
        }
    }
}

/// The manufacturing errors the simulated rollers see: the members' lead errors and run-outs
/// and each simulated roller's own errors, as designed with every roller simulated, else the
/// means over the rollers each representative stands for.
struct SimulatedErrors {
    lead: [crate::roller_screw::design::LeadError; 2],
    runout: [crate::roller_screw::design::RadialRunout; 2],
    roller: Vec<crate::roller_screw::design::RollerError>,
}

impl SimulatedErrors {
    /// The errors of `simulated` of the stage's `n` rollers.
    fn of(s: &StageDesign, n: usize, simulated: usize, simulated_all: bool) -> SimulatedErrors {
        if simulated_all {
            return SimulatedErrors {
                lead: [s.screw_lead_error, s.nut_lead_error],
                runout: [s.screw_runout, s.nut_runout],
                roller: (0..n)
                    .map(|j| s.roller_errors.get(j).copied().unwrap_or_default())
                    .collect(),
            };
        }
        // The rollers representative 0 stands for: every simulated-th (its phase group, or
        // all of them when one stands for the stage).
        let members: Vec<usize> = (0..n).step_by(simulated).collect();
        SimulatedErrors {
            lead: [s.screw_lead_error, s.nut_lead_error].map(|e| e.mean_over_group(n, &members, 0)),
            runout: [s.screw_runout, s.nut_runout].map(|r| {
                // Representative 0 (home angle 0) stands for `members`; the others' groups
                // are the same set turned, and each meets the mean at its own angle (as the
                // lead errors).
                let homes: Vec<f64> = members
                    .iter()
                    .map(|&j| 2.0 * PI * j as f64 / n as f64)
                    .collect();
                r.mean_over(&homes, 0.0)
            }),
            // Representative j stands for rollers j, j + simulated, ...
            roller: (0..simulated)
                .map(|j| {
                    let group: Vec<usize> = (j..n).step_by(simulated).collect();
                    crate::roller_screw::design::RollerError::mean_over(&s.roller_errors, &group)
                })
                .collect(),
        }
    }
}

/// The phase offsets \[m\] of the rollers a simulated roller stands for on a member of this
/// signed lead (Stage::phase_offsets): \[0\], or the offset of every roller when one roller
/// stands for a stage of several phase groups.
fn phase_offsets(s: &StageDesign, n: usize, simulated: usize, lead: f64) -> Vec<f64> {
    if simulated == 1 && n > 1 && s.phase_groups() > 1 {
        // Roller k's helix phase: L_m (2 pi k / n) / 2 pi further.
        (0..n).map(|k| lead * k as f64 / n as f64).collect()
    } else {
        vec![0.0]
    }
}

/// The flank contact kinematics of the screw side and the nut side, flank +1 and flank -1
/// (flank.rs' contact search on the layout's flank pairs), offsets from the pitch point.
fn flank_kinematics(s: &StageDesign, lay: &RollerLayout) -> [[FlankKinematics; 2]; 2] {
    [true, false].map(|screw| {
        let pair = flank_pair(s, lay, screw);
        [1.0, -1.0].map(|sg| {
            let c = pair.contact(sg);
            let pitch_point = if screw {
                0.5 * s.screw_pitch_diameter
            } else {
                0.5 * s.nut_pitch_diameter()
            };
            FlankKinematics {
                offset: [c.point[0] - pitch_point, c.point[1]],
                rows: pair.rows(&c),
                normal_axial: c.normal[2],
            }
        })
    })
}

/// Spin friction patch radius per cube root of the side's normal force, screw side and nut
/// side (Stage::spin_radius), from the thread model's Hertz contacts.
fn spin_radii(s: &StageDesign, el: &StageElastic) -> [f64; 2] {
    [&el.hertz_screw, &el.hertz_nut].map(|h| {
        // a = a* (3 Q / (E' sum_rho))^(1/3) per contact at Q = N / threads (Harris).
        let (_, e) = elastic::elliptic_ke(1.0 - 1.0 / (h.kappa * h.kappa));
        let per_thread = 3.0 / (h.e_prime * h.sum_rho * s.engaged_threads.max(1) as f64);
        2.0 * e / PI * h.a_star * per_thread.cbrt()
    })
}

/// The synchronizing gears of a stage (seed 000's mesh, gear.rs): base radii, backlash, the
/// time-varying stiffness, damping, the meshing impact and the grade's transmission errors;
/// `polar` is the roller's polar inertia (the impact's), `threaded` the threaded length
/// between the two gears \[m\].
fn gears(
    s: &StageDesign,
    lay: &RollerLayout,
    polar: f64,
    threaded: f64,
    mesh_transition: f64,
) -> Gears {
    let pair = gear::SyncGears {
        module: s.gear_module,
        roller_teeth: s.roller_gear_teeth,
        mating_teeth: s.mating_gear_teeth,
        pressure_angle: s.gear_pressure_angle,
        internal: lay.internal_gears,
    };
    let cos_a = s.gear_pressure_angle.cos();
    let gear_errors = gear::GradeErrors::of(s, lay.internal_gears);
    Gears {
        internal: lay.internal_gears,
        mating_base_radius: 0.5 * s.gear_module * s.mating_gear_teeth as f64 * cos_a,
        roller_base_radius: 0.5 * s.gear_module * s.roller_gear_teeth as f64 * cos_a,
        roller_teeth: s.roller_gear_teeth as f64,
        mating_teeth: s.mating_gear_teeth as f64,
        half_backlash: 0.5 * s.gear_backlash,
        stiffness: gear::MeshStiffness {
            single_pair: s.gear_tooth_stiffness * s.gear_face_width,
            contact_ratio: pair.contact_ratio(),
        },
        transition: mesh_transition,
        damping: s.gear_damping,
        sin_pressure_angle: s.gear_pressure_angle.sin(),
        station: 0.5 * threaded + 0.5 * s.gear_face_width,
        // The mating gear does not turn relative to the carrier's drive here.
        impact_peak: gear::impact_peak_force(
            s.gear_impact_velocity,
            s.gear_face_width,
            s.gear_tooth_stiffness,
            polar,
            0.5 * s.gear_module * s.roller_gear_teeth as f64 * cos_a,
        ),
        impact_duration: s.gear_impact_duration,
        impact_peak_per_rate: gear::impact_peak_force(
            gear_errors.impact_velocity_per_mesh_rate,
            s.gear_face_width,
            s.gear_tooth_stiffness,
            polar,
            0.5 * s.gear_module * s.roller_gear_teeth as f64 * cos_a,
        ),
        errors: gear_errors.mesh,
    }
}
