//! Roller-level dynamics: every roller (or one representative roller) of every stage with its
//! own degrees of freedom, coupled to screw, nut and cage only through contact forces, as in
//! seeds 001/002's multibody model, with seed 000's gear mesh (time-varying stiffness,
//! backlash) and the elastic thread model's curves ([`crate::roller_screw::threads`]).
//!
//! Degrees of freedom. Global: drive angle and speed, the axial members (positions,
//! velocities), three energy integrals (the prefix is [`crate::roller_screw::plant`]'s layout). Per
//! stage: the cage (rotation, axial position) and per simulated roller its orbit angle
//! alpha, absolute spin psi, axial position z, skew gamma_t (rotation about the radial axis:
//! the tangential position at axial station xi is R alpha + gamma_t xi), radial float e and
//! tilt gamma_r in the radial-axial plane (radial position e + gamma_r xi), each with its
//! rate, and the two-component tangential creep state of its screw-side and nut-side thread
//! contacts. Gyroscopic moments of the spinning, tilting roller are neglected. After the
//! stages (and the coupling), per stage with a compliant long member (member.rs): the axial
//! position and velocity of that member's engagement region, a lumped mass on the spring
//! E A / L(zeta) to the member's support; its thread contacts act on it instead of on the
//! member.
//!
//! Step order of one evaluation, per stage and roller, written once:
//! 1. geometry: members' and roller's positions and rates -> thread approaches (thread phase
//!    kinematics with hands, kinematics.rs), sliding velocities and spins at the flanks'
//!    contact points (flank.rs, off the line of centres where the helices cross), gear mesh
//!    displacements and phases at both roller ends, journal offsets in the cage holes, cage
//!    face gaps to the washers;
//! 2. force laws: the elastic thread model's side curves (threads.rs) plus damping; creep
//!    friction (LuGre form with seed 001's mu(v) as the sliding limit) shared with the spin
//!    moment over the Hertz patch (flank.rs' slide and spin); mesh stiffness
//!    k(phase) f(delta) with backlash plus damping; seed 001's penalty law with the ADAMS
//!    friction law for journals and washers;
//! 3. dynamics: each contact's force times the partial derivatives of its gap (or slip) is
//!    its generalized force (so the forces are exact gradients of the stored energy and the
//!    energy balance closes); Newton-Euler per roller, cage and member; the reactions of a
//!    representative roller count as many times as the rollers it stands for (one per phase
//!    group, engagement.rs: rollerCount / groups each).
//!
//! Signs: a positive drive speed advances the translating member in +x. Standard PRSM: all
//! threads left-hand; inverted PRSM: screw and nut left-hand, rollers right-hand (the only
//! hands that keep the rolling side locked, kinematics.rs).
//!
//! Files: this one holds the state layout ([`roller`], [`body`]), the parameter types and the
//! equations' assembly (the right-hand side, kinetic energy, snapshot, start state); build.rs
//! the parameters of a stage from its design; contacts.rs every contact (steps 1 to 3 per
//! kind); outputs.rs the plant interface and the outputs (means over the rollers, the
//! two-stage coupling's forces).

mod build;
mod contacts;
mod outputs;
pub(crate) mod quasi_static;

pub use build::{flank_pair, roller_inertia, RigidRatios, RollerLayout};
pub use outputs::StageRollerOutputs;

use crate::ode::{Nominal, OdeSystem};
use crate::roller_screw::contact::Laws;
use crate::roller_screw::envelope::EndStops;
use crate::roller_screw::gear::MeshStiffness;
use crate::roller_screw::member::MemberSpring;
use crate::roller_screw::plant::{dissipated, drive_work, load_work, v, x, Held};
use crate::roller_screw::threads::SpringCurve;
use std::f64::consts::PI;

/// The state slots of one simulated roller, from its first state.
pub mod roller {
    /// Orbit angle alpha about the screw axis \[rad\] and its rate \[rad/s\].
    pub const ORBIT: usize = 0;
    /// Rate of [`ORBIT`].
    pub const ORBIT_RATE: usize = 1;
    /// Absolute spin angle psi about the roller's own axis \[rad\].
    pub const SPIN: usize = 2;
    /// Rate of [`SPIN`].
    pub const SPIN_RATE: usize = 3;
    /// Axial position z \[m\].
    pub const AXIAL: usize = 4;
    /// Rate of [`AXIAL`].
    pub const AXIAL_RATE: usize = 5;
    /// Skew gamma_t, rotation about the radial axis \[rad\].
    pub(crate) const SKEW: usize = 6;
    /// Rate of [`SKEW`].
    pub(crate) const SKEW_RATE: usize = 7;
    /// Tangential creep state of the screw-side thread contact (two components) \[m\].
    pub(crate) const SCREW_CREEP: usize = 8;
    /// Tangential creep state of the nut-side thread contact (two components) \[m\].
    pub(crate) const NUT_CREEP: usize = 10;
    /// Radial float e \[m\].
    pub const FLOAT: usize = 12;
    /// Rate of [`FLOAT`].
    pub(crate) const FLOAT_RATE: usize = 13;
    /// Tilt gamma_r in the radial-axial plane \[rad\].
    pub const TILT: usize = 14;
    /// Rate of [`TILT`].
    pub(crate) const TILT_RATE: usize = 15;
    /// States per simulated roller.
    pub(crate) const LEN: usize = 16;
    /// Error scale of each slot: 1 mrad, 1 rad/s for angles; 1 um, 1 mm/s axially; 1e-4 rad
    /// for skew and tilt; 1 um for creep states.
    pub(crate) const NOMINAL: [f64; LEN] = [
        1e-3, 1.0, 1e-3, 1.0, 1e-6, 1e-3, 1e-4, 1.0, 1e-6, 1e-6, 1e-6, 1e-6, 1e-6, 1e-3, 1e-4, 1.0,
    ];
}

/// The state slots of a rigid body that turns and slides on the screw axis (a cage, or the
/// two-stage's secondary screw), from its first state.
pub mod body {
    /// Angle \[rad\].
    pub(crate) const ANGLE: usize = 0;
    /// Angular velocity \[rad/s\].
    pub(crate) const SPEED: usize = 1;
    /// Axial position \[m\].
    pub(crate) const POSITION: usize = 2;
    /// Axial velocity \[m/s\].
    pub(crate) const VELOCITY: usize = 3;
    /// States per body.
    pub(crate) const LEN: usize = 4;
    /// Error scale of each slot: 1 mrad, 1 rad/s, 1 um, 1 mm/s.
    pub(crate) const NOMINAL: [f64; LEN] = [1e-3, 1.0, 1e-6, 1e-3];
}
const TAU: f64 = 2.0 * PI;

/// How a member's rotation is given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rotation {
    /// Does not turn.
    Fixed,
    /// Turns with the drive (state 0 and the drive speed).
    Drive,
    /// The two-stage's secondary screw: turned by the drive through the hexagon's torsion.
    Coupled,
}

/// How a member's axial position is given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Axial {
    /// Does not move axially.
    Fixed,
    /// Axial member k of the global state.
    Member(usize),
    /// The two-stage's secondary screw: pushed by axial member 0 through the thrust bearing.
    Coupled,
}

/// Compliant coupling of the two-stage's secondary screw (seed 003: the hexagonal profile
/// turns it with the primary screw, the primary nut pushes it through a thrust bearing): its
/// own rotation and axial position, a torsion spring to the drive and an axial spring to
/// axial member 0. States at the end of the vector: angle, speed, position, velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coupling {
    /// Torsional stiffness of the hexagon between drive and secondary screw \[N m/rad\].
    pub hexagon_stiffness: f64,
    /// Torsional damping of the hexagon \[N m s/rad\].
    pub hexagon_damping: f64,
    /// Polar moment of inertia of the secondary screw \[kg m^2\].
    pub screw_inertia: f64,
    /// Axial stiffness of the thrust bearing \[N/m\].
    pub bearing_stiffness: f64,
    /// Axial damping of the thrust bearing \[N s/m\].
    pub bearing_damping: f64,
    /// Mass of the secondary screw \[kg\].
    pub screw_mass: f64,
}

/// A screw or nut of a stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Member {
    /// How the member turns.
    pub rotation: Rotation,
    /// How the member moves axially.
    pub axial: Axial,
}

/// The synchronizing gears of a stage: roller gears at both roller ends meshing with the
/// screw's gears (inverted PRSM, external) or the nut's ring gears (standard PRSM, internal).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Gears {
    /// true: mating gear is the nut's ring gear; false: the screw's gear.
    pub internal: bool,
    /// Base radius of the mating gear \[m\].
    pub mating_base_radius: f64,
    /// Base radius of the roller gear \[m\].
    pub roller_base_radius: f64,
    /// Teeth of the roller gear \[-\].
    pub roller_teeth: f64,
    /// Teeth of the mating gear \[-\].
    pub mating_teeth: f64,
    /// Half the total backlash on the line of action \[m\].
    pub half_backlash: f64,
    /// Time-varying mesh stiffness on the line of action.
    pub stiffness: MeshStiffness,
    /// Width of the single/double pair transitions \[mesh periods\].
    pub transition: f64,
    /// Mesh damping on the line of action \[N s/m\].
    pub damping: f64,
    /// sin(alpha) of the pressure angle alpha \[-\].
    pub sin_pressure_angle: f64,
    /// Axial station of the two gears from the roller centre (left -, right +) \[m\].
    pub station: f64,
    /// Seed 000's meshing impact: peak force F_max \[N\] and duration t_m \[s\] of the half-sine
    /// pulse at each tooth engagement (0: off).
    pub impact_peak: f64,
    /// Duration t_m of the pulse \[s\].
    pub impact_duration: f64,
    /// Peak force of the pulse per unit mesh rate \[N s\] from the gear accuracy grade (the
    /// grade's impact velocity grows with the mesh rate; 0: off).
    pub impact_peak_per_rate: f64,
    /// Transmission-error excitation of the mesh from the gear accuracy grade.
    pub errors: crate::roller_screw::gear::MeshErrors,
}

/// Parameters of one stage's roller-level model (value type; built from the stage's design by
/// [`Stage::build`], rollers/build.rs).
#[derive(Clone, Debug, PartialEq)]
pub struct Stage {
    /// Number of rollers of the stage \[-\].
    pub rollers: usize,
    /// Rollers with their own states: all of them, one per phase group (the first G rollers,
    /// G = phase groups), or one.
    pub simulated: usize,
    /// The stage's screw.
    pub screw: Member,
    /// The stage's nut.
    pub nut: Member,
    /// The member the rollers and the cage travel with (the gear member), carrying the
    /// washers that bound the cage axially.
    pub carrier_is_nut: bool,
    /// Pitch radius of the screw \[m\].
    pub screw_radius: f64,
    /// Pitch radius of the rollers \[m\].
    pub roller_radius: f64,
    /// Pitch radius of the nut \[m\].
    pub nut_radius: f64,
    /// Signed leads \[m/rev\]: screw, nut, roller (right hand positive).
    pub screw_lead: f64,
    /// Nut lead, signed \[m/rev\].
    pub nut_lead: f64,
    /// Roller lead (single start: the pitch), signed \[m/rev\].
    pub roller_lead: f64,
    /// sin(beta) of the flank angle beta \[-\].
    pub sin_beta: f64,
    /// Axial to normal force: cos(beta) cos(lambda) of the screw and nut sides.
    pub screw_axial_to_normal: f64,
    /// Nut side \[-\].
    pub nut_axial_to_normal: f64,
    /// Damping of each thread contact (one roller, one side) \[N s/m\].
    pub thread_damping: f64,
    /// tan(beta) of the flank angle beta \[-\].
    pub tan_beta: f64,
    /// Axial play of each thread contact between its two flanks \[m\].
    pub thread_clearance: f64,
    /// Lead errors of the screw's and the nut's thread; with representative rollers, their
    /// mean over the rollers each stands for (design.rs LeadError::mean_over_group: the same
    /// for every phase group, whose rollers are equally spaced).
    pub lead_errors: [crate::roller_screw::design::LeadError; 2],
    /// Radial run-out of the screw's and the nut's thread; with a representative roller, the
    /// mean the rollers it stands for see (design.rs RadialRunout::mean_over).
    pub runouts: [crate::roller_screw::design::RadialRunout; 2],
    /// Errors of each simulated roller; with a representative roller, the mean of the rollers
    /// it stands for (design.rs RollerError::mean_over).
    pub roller_errors: Vec<crate::roller_screw::design::RollerError>,
    /// The engagement window of each roller side (engagement.rs).
    pub engagement: crate::roller_screw::engagement::Engagement,
    /// Phase offsets \[m\] of the rollers each simulated roller stands for, relative to its own
    /// phase, screw side and nut side: \[0\] for every roller simulated or one per phase group
    /// (the group's rollers share the phase), the offsets L_m (k - j) / n of every roller k
    /// when one roller stands for a stage with more groups than the cap (its stiffness is the
    /// exact mean of theirs).
    pub phase_offsets: [Vec<f64>; 2],
    /// Flank contact kinematics: screw side, nut side; flank +1, flank -1.
    pub flanks: [[FlankKinematics; 2]; 2],
    /// Radius of one thread contact's patch for the spin friction per cube root of the
    /// side's normal force, screw side and nut side \[m / N^(1/3)\]: 2 a E(e) / pi of the Hertz
    /// ellipse (the circle with the same pure-spin moment) at the mean load per thread.
    pub spin_radius: [f64; 2],
    pub(crate) gears: Gears,
    /// Journals: axial station (left -, right +), radius, radial clearance in the cage hole.
    pub journal_station: f64,
    /// Journal radius \[m\].
    pub journal_radius: f64,
    /// Radial clearance of a journal in its cage hole \[m\].
    pub journal_clearance: f64,
    /// Axial clearance between the cage faces and the washers \[m\].
    pub washer_clearance: f64,
    /// Radius at which the cage-washer contacts act (the orbit radius) \[m\].
    pub washer_radius: f64,
    /// Mass of one roller with its journals \[kg\].
    pub roller_mass: f64,
    /// Polar moment of inertia of one roller about its own axis \[kg m^2\].
    pub roller_polar_inertia: f64,
    /// Moment of inertia of one roller about a transverse axis through its centre \[kg m^2\].
    pub roller_transverse_inertia: f64,
    /// Mass of the cage \[kg\].
    pub cage_mass: f64,
    /// Polar moment of inertia of the cage \[kg m^2\].
    pub cage_inertia: f64,
}

impl Stage {
    pub(crate) fn orbit_radius(&self) -> f64 {
        self.screw_radius + self.roller_radius
    }
    pub(crate) fn dim(&self) -> usize {
        body::LEN + roller::LEN * self.simulated
    }
    /// Reactions of each simulated roller count this many times (the phase groups are of
    /// equal size, engagement.rs).
    pub(crate) fn weight(&self) -> f64 {
        self.rollers as f64 / self.simulated as f64
    }
    /// Nominal orbit angle of simulated roller j.
    pub(crate) fn home_angle(&self, j: usize) -> f64 {
        TAU * j as f64 / self.rollers as f64
    }
    /// Mesh phase offset of roller j: the mating gear's teeth passed between roller 0 and j.
    pub(crate) fn mesh_offset(&self, j: usize) -> f64 {
        let t = self.gears.mating_teeth * j as f64 / self.rollers as f64;
        t - crate::roller_screw::exact::floor(t)
    }
    /// The mating gear's tooth that roller j's pair 0 meets (whole teeth passed between
    /// roller 0 and j).
    pub(crate) fn mesh_tooth_offset(&self, j: usize) -> i64 {
        crate::roller_screw::exact::floor(self.gears.mating_teeth * j as f64 / self.rollers as f64)
            as i64
    }
}

/// The whole roller-level drive train over one communication step (inputs held).
#[derive(Clone, Debug)]
pub(crate) struct RollerTrain<'a> {
    pub stages: &'a [Stage],
    /// Per-roller side curves of each stage (screw, nut).
    pub curves: [(&'a SpringCurve, &'a SpringCurve); 2],
    /// The two thread stations of each side of each stage, screw side then nut side: (share
    /// of the side's load, axial station from the roller centre towards the nut's supported
    /// end \[m\]), from the elastic model's load distribution at the held load.
    pub halves: [Halves; 2],
    pub laws: Laws,
    /// Axial members: masses; the last carries the external force.
    pub members: usize,
    pub mass: [f64; 2],
    /// Lead of each stage \[m/rev\] (the rigid-body position).
    pub lead: [f64; 2],
    pub held: Held,
    pub coupling: Option<Coupling>,
    /// Where each body's states sit.
    pub layout: Layout,
    /// End stops of the last axial member (the translating member) against the frame.
    pub stops: EndStops,
    /// Each stage's long member between support and engagement (None: rigid).
    pub member_springs: [Option<MemberSpring>; 2],
    /// Evaluate only this simulated roller's contacts (stage, roller), the others' left out:
    /// what [`OdeSystem::rhs_block`] differentiates (None: every roller).
    pub only: Option<(usize, usize)>,
    /// The quasi-static level (quasi_static.rs): its state, which holds the rollers' reference
    /// motion and the rolling sides' creep anchors, while `y` holds the rollers in
    /// equilibrium; the rollers and the engagement bodies are massless (None: the dynamic
    /// models).
    pub quasi: Option<&'a [f64]>,
    /// At the quasi-static level: whether the sliding sides stick (their creep anchored like
    /// the rolling sides', the orbit held as a displacement) rather than slide at the creep
    /// law's steady state (quasi_static.rs, [`super::quasi_static::Equilibria`]).
    pub sticking: bool,
}

/// Where each body's states sit in the state vector, computed once from the stages: the
/// drive train's prefix (drive, axial members, energy integrals), then per stage the cage
/// ([`body`]) and the simulated rollers ([`roller`]), then the two-stage coupling's secondary
/// screw ([`body`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Layout {
    /// States before the first stage.
    pub prefix: usize,
    /// First state of each stage (its cage).
    pub stage: [usize; 2],
    /// First state of the coupling (the end of the stages when there is none).
    pub coupling: usize,
    /// First state (position, then velocity) of each stage's engagement body on its member
    /// spring ([`NO_SLOT`]: rigid member).
    pub engagement: [usize; 2],
    /// State dimension.
    pub dim: usize,
}

impl Layout {
    /// The layout of `members` axial members, these stages, an optional coupling and the
    /// stages' compliant members (`springs`).
    pub fn new(members: usize, stages: &[Stage], coupling: bool, springs: [bool; 2]) -> Layout {
        let prefix = crate::roller_screw::plant::dim(members);
        let mut stage = [0; 2];
        let mut next = prefix;
        for (i, st) in stages.iter().enumerate() {
            stage[i] = next;
            next += st.dim();
        }
        let coupling_at = next;
        next += if coupling { body::LEN } else { 0 };
        let mut engagement = [NO_SLOT; 2];
        for (i, e) in engagement.iter_mut().enumerate().take(stages.len()) {
            if springs[i] {
                *e = next;
                next += 2;
            }
        }
        Layout {
            prefix,
            stage,
            coupling: coupling_at,
            engagement,
            dim: next,
        }
    }

    /// First state of simulated roller j of stage i.
    pub(crate) fn roller_offset(&self, i: usize, j: usize) -> usize {
        self.stage[i] + body::LEN + roller::LEN * j
    }
}

/// The two thread stations of a stage's screw side and nut side.
pub(crate) type Halves = ([(f64, f64); 2], [(f64, f64); 2]);

/// Forces of one roller at one instant (outputs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RollerForces {
    /// Normal thread contact forces \[N\].
    pub screw_contact: f64,
    /// Nut side \[N\].
    pub nut_contact: f64,
    /// Axial thread forces, signed (on the roller from the screw / nut side) \[N\].
    pub screw_axial: f64,
    /// Nut side \[N\].
    pub nut_axial: f64,
    /// Gear forces on the line of action at the left and right roller ends, signed by flank \[N\].
    pub gear: [f64; 2],
    /// Journal contact forces, left and right \[N\].
    pub journal: [f64; 2],
    /// The gear meshes' transmission error and phase (formed by the outputs only).
    pub mesh: GearMesh,
    /// Mean axial thread deflection of the roller: screw-side plus nut-side approach \[m\].
    pub deflection: f64,
    /// Friction forces of the thread contacts (magnitudes) \[N\].
    pub screw_friction: f64,
    /// Nut side \[N\].
    pub nut_friction: f64,
    /// The screw side's flank forces and friction in detail.
    pub screw: ThreadSideForces,
    /// The nut side's.
    pub nut: ThreadSideForces,
}

/// The synchronizing gear meshes of one roller (outputs; contacts.rs gear_mesh_outputs):
/// seed 000's dynamic transmission error, the relative displacement on the line of action
/// over the half backlash, at the left and right roller ends, its rate, and the mesh phase.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GearMesh {
    /// delta / b at the left and right ends: the flanks close at +-1, positive past +1 on
    /// the flank that drives the roller forward (gearForceLeft/Right positive) \[-\].
    pub transmission_error: [f64; 2],
    /// Rate of [`GearMesh::transmission_error`] \[1/s\].
    pub transmission_error_rate: [f64; 2],
    /// Mesh phase in [0, 2 pi), advancing for forward drive (both ends share it) \[rad\].
    pub phase: f64,
}

/// One thread side of one roller in detail (outputs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ThreadSideForces {
    /// Normal force of the side, both flanks \[N\].
    pub normal: f64,
    /// Normal forces of flank +1 (the one the approach u loads) and of flank -1 \[N\].
    pub flanks: [f64; 2],
    /// Friction force on the roller: radial (outward), tangential (sense of the orbit),
    /// axial \[N\].
    pub friction: [f64; 3],
    /// Spin (pivoting) friction moment about the contact normal \[N m\].
    pub spin_moment: f64,
    /// Sliding speed at the contact point, in the tangent plane \[m/s\].
    pub slip: f64,
    /// The creep state s of the side's friction (two components; the quasi-static level's
    /// anchored or steady value) \[m\].
    pub creep: [f64; 2],
}

impl ThreadSideForces {
    /// The mean of a side over rollers.
    pub fn mean<'a>(sides: impl Iterator<Item = &'a ThreadSideForces>) -> ThreadSideForces {
        let mut m = ThreadSideForces::default();
        let mut n = 0.0;
        for s in sides {
            m.normal += s.normal;
            for k in 0..2 {
                m.flanks[k] += s.flanks[k];
            }
            for k in 0..3 {
                m.friction[k] += s.friction[k];
            }
            m.spin_moment += s.spin_moment;
            m.slip += s.slip;
            n += 1.0;
        }
        if n > 0.0 {
            m.normal /= n;
            m.flanks.iter_mut().for_each(|x| *x /= n);
            m.friction.iter_mut().for_each(|x| *x /= n);
            m.spin_moment /= n;
            m.slip /= n;
        }
        m
    }
}

/// The flank contact of one thread flank in the model's terms (from [`crate::roller_screw::flank`]): the
/// sliding velocity's components along the two tangents and the normal's axial component
/// (the spin about the normal is n_z (psi' - th_m')).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlankKinematics {
    /// Offset of the contact point from the pitch point on the line of centres: radial,
    /// tangential \[m\].
    pub offset: [f64; 2],
    /// Sliding velocity coefficients along t1 (circumferential) and t2 (up the flank).
    pub rows: [crate::roller_screw::flank::SlipRow; 2],
    /// Axial component n_z of the unit normal \[-\].
    pub normal_axial: f64,
}

/// Everything the outputs need at one instant.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Snapshot {
    /// Ramp factor r(t) \[-\].
    pub ramp: f64,
    /// Drive speed omega \[rad/s\].
    pub drive_speed: f64,
    /// Drive torque: the ramped command (torque-driven) or the torque the mechanism takes \[N
    /// m\].
    pub drive_torque: f64,
    /// Stored energy, elastic and kinetic \[J\].
    pub stored_energy: f64,
    /// Load power (external force times velocity) and drive power \[W\].
    pub load_power: f64,
    /// Drive power \[W\].
    pub drive_power: f64,
}

/// Accumulates generalized forces: index -> force.
struct Acc<'b> {
    dy: &'b mut [f64],
}

/// Member coordinate: (angle, speed, axial, axial velocity, angle index, axial index).
#[derive(Clone, Copy, Default)]
struct MemberState {
    theta: f64,
    omega: f64,
    z: f64,
    vz: f64,
    /// State slot of the rotation's rate (DRIVE_SLOT: the drive angle; NO_SLOT: fixed) and
    /// of the axial velocity (NO_SLOT: fixed). Plain integers: valgrind flags branches on the
    /// payload of a None that LLVM compares speculatively.
    rot: usize,
    ax: usize,
}

/// Generalized force slots: the drive angle's torque lives in a separate accumulator.
const DRIVE_SLOT: usize = usize::MAX;
const NO_SLOT: usize = usize::MAX - 1;

impl RollerTrain<'_> {
    pub fn ramp(&self, t: f64) -> f64 {
        self.held.ramp(t)
    }

    fn drive_speed(&self, t: f64, y: &[f64]) -> f64 {
        self.held.drive_speed(t, y)
    }

    fn prefix(&self) -> usize {
        self.layout.prefix
    }

    /// First state index of stage i.
    pub(crate) fn stage_offset(&self, i: usize) -> usize {
        self.layout.stage[i]
    }

    /// First state index of simulated roller j of stage i.
    pub(crate) fn roller_offset(&self, i: usize, j: usize) -> usize {
        self.layout.roller_offset(i, j)
    }

    /// First state of the coupling (after the stages).
    pub(crate) fn coupling_offset(&self) -> usize {
        self.layout.coupling
    }

    fn member(&self, m: &Member, y: &[f64], omega: f64) -> MemberState {
        let mut s = MemberState {
            rot: NO_SLOT,
            ax: NO_SLOT,
            ..Default::default()
        };
        let c = self.coupling_offset();
        match m.rotation {
            Rotation::Drive => {
                s.theta = y[crate::roller_screw::plant::PHI];
                s.omega = omega;
                s.rot = DRIVE_SLOT;
            }
            Rotation::Coupled => {
                s.theta = y[c + body::ANGLE];
                s.omega = y[c + body::SPEED];
                s.rot = c + body::SPEED;
            }
            Rotation::Fixed => {}
        }
        match m.axial {
            Axial::Member(k) => {
                s.z = y[x(k)];
                s.vz = y[v(k)];
                s.ax = v(k);
            }
            Axial::Coupled => {
                s.z = y[c + body::POSITION];
                s.vz = y[c + body::VELOCITY];
                s.ax = c + body::VELOCITY;
            }
            Axial::Fixed => {}
        }
        s
    }

    /// Kinetic energy of rollers, cages, members (and the drive when torque-driven).
    fn kinetic(&self, y: &[f64], omega: f64) -> f64 {
        let (reflected, carried) = self.carried_rollers();
        let mut e = 0.0;
        for (i, st) in self.stages.iter().enumerate() {
            let c0 = self.stage_offset(i);
            let r = st.orbit_radius();
            e += 0.5 * st.cage_inertia * y[c0 + body::SPEED].powi(2)
                + 0.5 * st.cage_mass * y[c0 + body::VELOCITY].powi(2);
            let mut er = 0.0;
            // Massless rollers at the quasi-static level.
            let simulated = if self.quasi.is_some() {
                0
            } else {
                st.simulated
            };
            for j in 0..simulated {
                let o = self.roller_offset(i, j);
                let ro = r + y[o + roller::FLOAT];
                er += 0.5
                    * st.roller_mass
                    * (ro * ro * y[o + roller::ORBIT_RATE].powi(2)
                        + y[o + roller::AXIAL_RATE].powi(2)
                        + y[o + roller::FLOAT_RATE].powi(2))
                    + 0.5 * st.roller_polar_inertia * y[o + roller::SPIN_RATE].powi(2)
                    + 0.5
                        * st.roller_transverse_inertia
                        * (y[o + roller::SKEW_RATE].powi(2) + y[o + roller::TILT_RATE].powi(2));
            }
            e += st.weight() * er;
        }
        for k in 0..self.members {
            e += 0.5 * (self.mass[k] + carried[k]) * y[v(k)].powi(2);
        }
        if let Some(cp) = &self.coupling {
            let c = self.coupling_offset();
            e += 0.5 * cp.screw_inertia * y[c + body::SPEED].powi(2)
                + 0.5 * cp.screw_mass * y[c + body::VELOCITY].powi(2);
        }
        for (i, m) in self.member_springs.iter().enumerate() {
            if let (Some(m), None) = (m, self.quasi) {
                e += 0.5 * m.mass * y[self.layout.engagement[i] + 1].powi(2);
            }
        }
        if self.held.torque_driven {
            e += 0.5 * (self.held.inertia + reflected) * omega * omega;
        }
        e
    }

    pub fn snapshot(
        &self,
        t: f64,
        y: &[f64],
        forces: Option<&mut [Vec<RollerForces>]>,
    ) -> Snapshot {
        let omega = self.drive_speed(t, y);
        let sums = self.contacts(y, omega, None, forces, true);
        let (drive_q, potential) = (sums.drive_q, sums.potential);
        let r = self.ramp(t);
        let drive_torque = if self.held.torque_driven {
            r * self.held.torque_command
        } else {
            -drive_q
        };
        let last = self.members - 1;
        let stop = self
            .stops
            .contact(y[x(last)], y[v(last)])
            .map_or(0.0, |c| c.potential);
        let mut stored_energy = potential + self.kinetic(y, omega);
        if stop != 0.0 {
            stored_energy += stop;
        }
        Snapshot {
            ramp: r,
            drive_speed: omega,
            drive_torque,
            stored_energy,
            load_power: r * self.held.external_force * y[v(self.members - 1)],
            drive_power: drive_torque * omega,
        }
    }

    /// Static state for a start with the held load (the full load when there is no ramp):
    /// stage by stage from the fixed end, each roller side carries F / n, the members and
    /// rollers sit at the deflections of the side curves, rollers at home, cages centred on
    /// the member they travel with.
    pub fn initial(&self, t: f64, y: &mut [f64]) {
        y[..self.dim()].iter_mut().for_each(|e| *e = 0.0);
        let omega = self.drive_speed(t, y);
        y[crate::roller_screw::plant::OMEGA] = omega;
        for (i, st) in self.stages.iter().enumerate() {
            for j in 0..st.simulated {
                y[self.roller_offset(i, j)] = st.home_angle(j);
            }
        }
        let force = self.ramp(t) * self.held.external_force;
        let c = self.coupling_offset();
        let axial = |a: Axial, y: &[f64]| match a {
            Axial::Fixed => 0.0,
            Axial::Member(k) => y[x(k)],
            Axial::Coupled => y[c + body::POSITION],
        };
        let velocity = |a: Axial, y: &[f64]| match a {
            Axial::Fixed => 0.0,
            Axial::Member(k) => y[v(k)],
            Axial::Coupled => y[c + body::VELOCITY],
        };
        for (i, st) in self.stages.iter().enumerate() {
            if let (Some(cp), Axial::Coupled) = (&self.coupling, st.screw.axial) {
                // The bearing carries the load: k (x_0 - x_2) = -F; the hexagon turns with the
                // drive (its static twist settles in the first steps).
                y[c + body::ANGLE] = y[crate::roller_screw::plant::PHI];
                y[c + body::SPEED] = omega;
                y[c + body::POSITION] = y[x(0)] + force / cp.bearing_stiffness;
                y[c + body::VELOCITY] = y[v(0)];
            }
            // The long member's engagement region sits where its spring carries the load the
            // threads pass on to it (the whole stage load F): q = C(0) F (the travel is zero
            // at the start, up to the deflections). Its axial position then stands for the
            // member's in the thread geometry below.
            let e0 = self.layout.engagement[i];
            let supported = if st.carrier_is_nut { st.screw } else { st.nut };
            let member_z = |y: &[f64]| match self.member_springs[i] {
                Some(_) => y[e0],
                None => axial(supported.axial, y),
            };
            if let Some(m) = &self.member_springs[i] {
                y[e0] = axial(supported.axial, y) + force * m.compliance(0.0).0;
                y[e0 + 1] = velocity(supported.axial, y);
            }
            let (screw_z, nut_z) = if st.carrier_is_nut {
                (member_z(y), axial(st.nut.axial, y))
            } else {
                (axial(st.screw.axial, y), member_z(y))
            };
            let (cs, cn) = self.curves[i];
            let n = st.rollers as f64;
            // Signs from the generalized forces in `contacts`: a translating nut needs
            // n F_n(u_n) = -F, a translating screw n F_s(u_s) = F; the roller F_s = F_n.
            let roller_z = if let Axial::Member(k) = st.nut.axial {
                let f = -force / n;
                let z = screw_z - cs.deflection(f);
                y[x(k)] = z - cn.deflection(f);
                z
            } else if let Axial::Member(k) = st.screw.axial {
                let f = force / n;
                let z = nut_z + cn.deflection(f);
                y[x(k)] = z + cs.deflection(f);
                z
            } else {
                0.0
            };
            // Rigid-body speeds at the drive speed: rolling at both pitch points,
            // R a' -/+ r_r psi' = r_s w_S, r_n w_N; the translating member at the lead.
            let turn = |r: Rotation| if r == Rotation::Fixed { 0.0 } else { omega };
            let (ws, wn) = (turn(st.screw.rotation), turn(st.nut.rotation));
            let (rs, rr, rn) = (st.screw_radius, st.roller_radius, st.nut_radius);
            let orbit = (rs * ws + rn * wn) / (2.0 * st.orbit_radius());
            let spin = (rn * wn - rs * ws) / (2.0 * rr);
            if let Axial::Member(k) = st.nut.axial {
                y[v(k)] = velocity(st.screw.axial, y) + st.screw_lead.abs() * omega / TAU;
            } else if let Axial::Member(k) = st.screw.axial {
                y[v(k)] = velocity(st.nut.axial, y) + st.nut_lead.abs() * omega / TAU;
            }
            let carrier = if st.carrier_is_nut {
                st.nut.axial
            } else {
                st.screw.axial
            };
            for j in 0..st.simulated {
                let o = self.roller_offset(i, j);
                y[o + roller::ORBIT_RATE] = orbit;
                y[o + roller::SPIN_RATE] = spin;
                y[o + roller::AXIAL] = roller_z;
                y[o + roller::AXIAL_RATE] = velocity(carrier, y);
            }
            let c0 = self.stage_offset(i);
            y[c0 + body::SPEED] = orbit;
            y[c0 + body::POSITION] = axial(carrier, y);
            y[c0 + body::VELOCITY] = velocity(carrier, y);
        }
    }
}

impl OdeSystem for RollerTrain<'_> {
    fn dim(&self) -> usize {
        self.layout.dim
    }

    /// Each simulated roller is a block: its contacts couple it to screw, nut, cage and the
    /// energy integrals (the border), never to another roller.
    fn block(&self, k: usize) -> Option<(usize, usize)> {
        let mut k = k;
        for (i, st) in self.stages.iter().enumerate() {
            if k < st.simulated {
                return Some((self.layout.roller_offset(i, k), roller::LEN));
            }
            k -= st.simulated;
        }
        None
    }

    /// The equations with only block k's roller contacts (every other term as in `rhs`):
    /// `rhs` minus this does not depend on block k's states, since the rollers act on the
    /// rest only through their contact forces, which the equations sum.
    fn rhs_block(&self, k: usize, t: f64, y: &[f64], dy: &mut [f64]) -> bool {
        let mut k = k;
        for (i, st) in self.stages.iter().enumerate() {
            if k < st.simulated {
                let masked = RollerTrain {
                    only: Some((i, k)),
                    ..self.clone()
                };
                masked.rhs(t, y, dy);
                return true;
            }
            k -= st.simulated;
        }
        false
    }

    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let (drive_q, dissipation) = self.generalized_forces(t, y, dy);
        self.accelerations(t, y, dy, drive_q, dissipation);
    }
}

impl RollerTrain<'_> {
    /// The quasi-static level's massless rollers still move with the rigid kinematics: their
    /// inertia at the kinematic orbit and spin, reflected to the drive (a torque-driven drive
    /// accelerates it; speed-driven, the command holds the speed) \[kg m^2\], and their mass on
    /// the axial member they travel with \[kg\]. Zero in the dynamic models, where the rollers
    /// carry their own inertia.
    fn carried_rollers(&self) -> (f64, [f64; 2]) {
        let mut reflected = 0.0;
        let mut carried = [0.0; 2];
        if self.quasi.is_none() {
            return (reflected, carried);
        }
        let turns = |m: &Member| {
            if m.rotation == Rotation::Fixed {
                0.0
            } else {
                1.0
            }
        };
        for st in self.stages {
            let n = st.rollers as f64;
            let (ws, wn) = (turns(&st.screw), turns(&st.nut));
            let r_orb = st.orbit_radius();
            // Orbit and spin per unit drive speed (quasi_static.rs, the reference motion).
            let orbit = (st.screw_radius * ws + st.nut_radius * wn) / (2.0 * r_orb);
            let g = &st.gears;
            let kappa = if g.internal { -1.0 } else { 1.0 };
            let mate = if g.internal { wn } else { ws };
            let spin =
                orbit - g.mating_base_radius * (mate - orbit) / (kappa * g.roller_base_radius);
            if self.held.torque_driven {
                reflected += n
                    * (st.roller_mass * r_orb * r_orb * orbit * orbit
                        + st.roller_polar_inertia * spin * spin);
            }
            let carrier = if st.carrier_is_nut { st.nut } else { st.screw };
            if let Axial::Member(k) = carrier.axial {
                carried[k] += n * st.roller_mass;
            }
        }
        (reflected, carried)
    }

    /// Step 1 to 3 of the module documentation: dy zeroed, then every contact's generalized
    /// forces in the rate slots and the creep rates; returns the drive's generalized force
    /// and the dissipated power.
    pub(crate) fn generalized_forces(&self, t: f64, y: &[f64], dy: &mut [f64]) -> (f64, f64) {
        let n = self.dim();
        dy[..n].iter_mut().for_each(|e| *e = 0.0);
        let omega = self.drive_speed(t, y);
        let mut acc = Acc { dy: &mut *dy };
        let sums = self.contacts(y, omega, Some(&mut acc), None, false);
        (sums.drive_q, sums.dissipation)
    }

    /// The equations of motion from the generalized forces in dy: accelerations, the
    /// kinematic rates, the drive and the energy integrals. At the quasi-static level the
    /// rollers' and the engagement bodies' slots keep their generalized forces (their
    /// equilibrium's residuals; quasi_static.rs sets their rates).
    pub(crate) fn accelerations(
        &self,
        t: f64,
        y: &[f64],
        dy: &mut [f64],
        drive_q: f64,
        dissipation: f64,
    ) {
        let mut dissipation = dissipation;
        let r = self.ramp(t);
        let omega = self.drive_speed(t, y);
        let massless = self.quasi.is_some();
        let (reflected, carried) = self.carried_rollers();
        // Accelerations from generalized forces (stored in the rate slots).
        for k in 0..self.members {
            let mut f = dy[v(k)];
            if k + 1 == self.members {
                f += r * self.held.external_force;
                // Only in contact, so that a free member's equations are bit for bit as before.
                if let Some(c) = self.stops.contact(y[x(k)], y[v(k)]) {
                    f += c.force;
                    dissipation += c.dissipation;
                }
            }
            dy[x(k)] = y[v(k)];
            dy[v(k)] = f / (self.mass[k] + carried[k]);
        }
        for (i, st) in self.stages.iter().enumerate() {
            let c0 = self.stage_offset(i);
            dy[c0 + body::ANGLE] = y[c0 + body::SPEED];
            dy[c0 + body::SPEED] /= st.cage_inertia;
            dy[c0 + body::POSITION] = y[c0 + body::VELOCITY];
            dy[c0 + body::VELOCITY] /= st.cage_mass;
            let r_orb = st.orbit_radius();
            let simulated = if massless { 0 } else { st.simulated };
            for j in 0..simulated {
                let o = self.roller_offset(i, j);
                // Orbit and radial float (Lagrange with T = m ((R + e)^2 a'^2 + e'^2) / 2):
                // d/dt (m (R + e)^2 a') = Q_a,  m e'' = Q_e + m (R + e) a'^2.
                let ro = r_orb + y[o + roller::FLOAT];
                let m_r = st.roller_mass;
                dy[o + roller::ORBIT] = y[o + roller::ORBIT_RATE];
                dy[o + roller::ORBIT_RATE] = (dy[o + roller::ORBIT_RATE]
                    - 2.0 * m_r * ro * y[o + roller::FLOAT_RATE] * y[o + roller::ORBIT_RATE])
                    / (m_r * ro * ro);
                dy[o + roller::FLOAT] = y[o + roller::FLOAT_RATE];
                dy[o + roller::FLOAT_RATE] = (dy[o + roller::FLOAT_RATE]
                    + m_r * ro * y[o + roller::ORBIT_RATE] * y[o + roller::ORBIT_RATE])
                    / m_r;
                dy[o + roller::TILT] = y[o + roller::TILT_RATE];
                dy[o + roller::TILT_RATE] /= st.roller_transverse_inertia;
                dy[o + roller::SPIN] = y[o + roller::SPIN_RATE];
                dy[o + roller::SPIN_RATE] /= st.roller_polar_inertia;
                dy[o + roller::AXIAL] = y[o + roller::AXIAL_RATE];
                dy[o + roller::AXIAL_RATE] /= st.roller_mass;
                dy[o + roller::SKEW] = y[o + roller::SKEW_RATE];
                dy[o + roller::SKEW_RATE] /= st.roller_transverse_inertia;
            }
        }
        if let Some(cp) = &self.coupling {
            let c = self.coupling_offset();
            dy[c + body::ANGLE] = y[c + body::SPEED];
            dy[c + body::SPEED] /= cp.screw_inertia;
            dy[c + body::POSITION] = y[c + body::VELOCITY];
            dy[c + body::VELOCITY] /= cp.screw_mass;
        }
        for (i, m) in self.member_springs.iter().enumerate() {
            if let (Some(m), false) = (m, massless) {
                let e = self.layout.engagement[i];
                dy[e] = y[e + 1];
                dy[e + 1] /= m.mass;
            }
        }
        dy[crate::roller_screw::plant::PHI] = omega;
        let m = self.members;
        let drive_power = if self.held.torque_driven {
            dy[crate::roller_screw::plant::OMEGA] =
                (r * self.held.torque_command + drive_q) / (self.held.inertia + reflected);
            r * self.held.torque_command * omega
        } else {
            dy[crate::roller_screw::plant::OMEGA] = 0.0;
            -drive_q * omega
        };
        dy[drive_work(m)] = drive_power;
        dy[load_work(m)] = r * self.held.external_force * y[v(m - 1)];
        dy[dissipated(m)] = dissipation;
    }
}

impl Nominal for RollerTrain<'_> {
    /// Error scales: 1 rad, 1 rad/s for the drive; 1 um, 1 mm/s axially; 1 mrad, 1 rad/s for
    /// roller angles; 1 um for creep states; 1 J for energies.
    fn nominal(&self, i: usize) -> f64 {
        let p = self.prefix();
        if i < 2 {
            return 1.0;
        }
        if i < p {
            let m = self.members;
            if i >= drive_work(m) {
                return 1.0;
            }
            return if i.is_multiple_of(2) { 1e-6 } else { 1e-3 };
        }
        let mut k = i - p;
        for st in self.stages {
            if k < st.dim() {
                if k < body::LEN {
                    return body::NOMINAL[k];
                }
                return roller::NOMINAL[(k - body::LEN) % roller::LEN];
            }
            k -= st.dim();
        }
        for e in self.layout.engagement {
            if e != NO_SLOT && (i == e || i == e + 1) {
                return if i == e { 1e-6 } else { 1e-3 };
            }
        }
        1.0
    }
}
