//! A simulation of one roller screw assembly: it owns the plant built from the assembly, a
//! [`Trajectory`] (time, state, the chosen solver: what any plant's simulation shares), and
//! the transmission-error statistics, and advances from t to exactly t + h with the inputs
//! held.
//!
//! Step order, written once:
//! 1. [`Simulation::new`] builds, from the [`Assembly`], each stage's elastic thread model
//!    (threads.rs) and, at roller level, each stage's roller parameters (rollers/build.rs);
//! 2. [`Simulation::initialize`] sets the start state of the chosen `Plant` (static
//!    equilibrium under the ramped load, kinematic speeds);
//! 3. [`Simulation::step`] builds the plant's view over the step from the held inputs (thread
//!    stations follow the held load), integrates it with the chosen [`Method`] to exactly the
//!    end time, and adds the transmission error to the statistics once the ramp is over and,
//!    from the start, the axial load to the cubic-mean load over the drive revolutions
//!    (rating life) and the first contact with each end stop;
//! 4. [`Simulation::outputs`] evaluates the plant at the current state: the lumped terms
//!    (drive torque, thread forces, deflections, energy) and, at roller level, every roller's
//!    contact forces and speeds.

use crate::ode::{Counters, FailureCause, Settings, StepFailure, MAX_DIM};
use crate::roller_screw::contact::Laws;
use crate::roller_screw::design::{Material, StageDesign};
use crate::roller_screw::detrend::{Detrend, DetrendSummary};
use crate::roller_screw::drivetrain::{
    self, DriveTrain, Held, LumpedEngagement, LumpedLeadErrors, LumpedRollerErrors, Snapshot,
    MAX_STAGES,
};
use crate::roller_screw::efficiency;
use crate::roller_screw::envelope::{self, EndStops, LoadStats, StopContact};
use crate::roller_screw::member::MemberSpring;
use crate::roller_screw::plant::Plant;
pub use crate::roller_screw::rollers::StageRollerOutputs;
use crate::roller_screw::rollers::{
    self, roller, Coupling, RollerForces, RollerLayout, RollerTrain,
};
use crate::roller_screw::spectrum::{self, Spectrum};
use crate::roller_screw::threads::{SpringCurve, StageElastic, ThreadError};
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use crate::ode::codec;
use crate::ode::trajectory::{Method, Trajectory};
use crate::roller_screw::rollers::quasi_static::{Equilibria, EquilibriumCounters, QuasiStatic};
use crate::roller_screw::scale::{Bounded, Scale};
use crate::roller_screw::stretch::StretchChoice;
use std::cell::RefCell;

/// Which equations of motion run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelKind {
    /// One load-dependent spring per stage (the real-time profile).
    Lumped,
    /// Roller level with one representative roller per stage standing for all.
    RepresentativeRoller,
    /// Roller level with every roller.
    EveryRoller,
    /// Quasi-static roller level (rollers in equilibrium, rollers/quasi_static.rs) with one
    /// representative roller per phase group.
    QuasiStaticRepresentative,
    /// Quasi-static roller level with every roller.
    QuasiStaticEvery,
}

impl ModelKind {
    /// Whether the rollers are held in equilibrium (rollers/quasi_static.rs).
    pub fn quasi_static(self) -> bool {
        matches!(
            self,
            ModelKind::QuasiStaticRepresentative | ModelKind::QuasiStaticEvery
        )
    }

    /// Whether every roller is simulated.
    pub fn every_roller(self) -> bool {
        matches!(self, ModelKind::EveryRoller | ModelKind::QuasiStaticEvery)
    }
}

/// One stage of an assembly: its design, how it sits, its lead and the mass it moves.
#[derive(Clone, Debug, PartialEq)]
pub struct StageSetup {
    /// Thread and gear geometry.
    pub design: StageDesign,
    /// Which members turn and translate, thread hands, gear type.
    pub layout: RollerLayout,
    /// Travel of the stage's translating member per drive revolution \[m\].
    pub lead: f64,
    /// Mass the stage moves \[kg\].
    pub moved_mass: f64,
    /// The long member between its support and the engagement (member.rs; None: rigid).
    pub member: Option<MemberSpring>,
}

/// Everything a simulation is built from.
#[derive(Clone, Debug, PartialEq)]
pub struct Assembly {
    /// The stages in series from the drive (one, or two for the two-stage PRSM).
    pub stages: Vec<StageSetup>,
    /// Material of screws, rollers and nuts.
    pub material: Material,
    /// Contact and friction laws of the roller level.
    pub laws: Laws,
    /// Width of the gear mesh stiffness transitions \[mesh periods\].
    pub mesh_transition: f64,
    /// Which equations run.
    pub model: ModelKind,
    /// The two-stage's compliant coupling of the secondary screw (roller level), if any.
    pub coupling: Option<Coupling>,
    /// The integrator and its settings.
    pub method: Method,
    /// End stops of the translating member (the last axial member) against the frame.
    pub stops: EndStops,
}

/// Why a simulation cannot be built from an assembly.
#[derive(Clone, Debug, PartialEq)]
pub enum BuildError {
    /// Stage `index` (from 0) of `stages` has a design its thread model refuses.
    Stage {
        /// The stage, from 0.
        index: usize,
        /// Stages of the assembly.
        stages: usize,
        /// What the thread model says.
        error: ThreadError,
    },
    /// The roller-level model needs `dim` states, more than [`MAX_DIM`].
    TooManyStates {
        /// States needed.
        dim: usize,
    },
}

/// Each stage's thread elasticity (load distribution and force-deflection curves).
fn elastic_stages(assembly: &Assembly) -> Result<Vec<StageElastic>, BuildError> {
    let stages = assembly.stages.len();
    let mut elastic = Vec::with_capacity(stages);
    for (index, st) in assembly.stages.iter().enumerate() {
        elastic.push(
            StageElastic::build(&st.design, &assembly.material).map_err(|error| {
                BuildError::Stage {
                    index,
                    stages,
                    error,
                }
            })?,
        );
    }
    Ok(elastic)
}

/// The roller-level parameters of every stage: every roller, or one representative.
fn roller_stages(
    assembly: &Assembly,
    elastic: &[StageElastic],
    every_roller: bool,
) -> Vec<rollers::Stage> {
    assembly
        .stages
        .iter()
        .zip(elastic)
        .map(|(st, el)| {
            rollers::Stage::build(
                &st.design,
                &st.layout,
                el,
                every_roller,
                assembly.material.density,
                assembly.mesh_transition,
            )
        })
        .collect()
}

/// Each stage's lead errors as the lumped model takes them (means over the rollers), None
/// for a stage without.
fn lumped_lead_errors(assembly: &Assembly) -> [Option<LumpedLeadErrors>; MAX_STAGES] {
    let mut lumped_errors = [None; MAX_STAGES];
    for (i, st) in assembly.stages.iter().enumerate() {
        let d = &st.design;
        if d.screw_lead_error.is_zero() && d.nut_lead_error.is_zero() {
            continue;
        }
        let n = d.roller_count.max(1) as usize;
        let lay = &st.layout;
        let r = lay.ratios(d);
        lumped_errors[i] = Some(LumpedLeadErrors {
            screw: d.screw_lead_error.mean_over(n),
            nut: d.nut_lead_error.mean_over(n),
            orbit: r.orbit,
            screw_turns: r.screw_turns,
            nut_turns: r.nut_turns,
            carrier_is_nut: lay.carrier_is_nut,
            // The member the rollers travel with is the one that translates against the
            // other (standard: the nut, inverted: the screw).
            sign: if lay.carrier_is_nut { -1.0 } else { 1.0 },
        });
    }
    lumped_errors
}

/// Each stage's roller errors and run-outs as the lumped model takes them, None for a stage
/// without.
fn lumped_roller_errors(assembly: &Assembly) -> [Option<LumpedRollerErrors>; MAX_STAGES] {
    std::array::from_fn(|i| {
        let st = assembly.stages.get(i)?;
        let d = &st.design;
        if d.screw_runout.is_zero()
            && d.nut_runout.is_zero()
            && d.roller_errors.iter().all(|e| e.is_zero())
        {
            return None;
        }
        let n = d.roller_count.max(1) as usize;
        let r = st.layout.ratios(d);
        let err = |j: usize| d.roller_errors.get(j).copied().unwrap_or_default();
        Some(LumpedRollerErrors {
            rollers: n,
            tan_beta: d.flank_angle.tan(),
            pitch_diameter_deviation: (0..n).map(|j| err(j).pitch_diameter_deviation).collect(),
            pitch_deviation: (0..n).map(|j| err(j).pitch_deviation).collect(),
            // The journals' station as the roller level places them (rollers/build.rs).
            absorbed_pitch_deviation: d.flank_angle.tan() * d.journal_clearance
                / (0.5 * d.engaged_threads.max(1) as f64 * d.pitch
                    + d.gear_face_width
                    + 0.5 * d.journal_diameter),
            runouts: [d.screw_runout, d.nut_runout],
            orbit: r.orbit,
            turns: [r.screw_turns, r.nut_turns],
            sign: if st.layout.carrier_is_nut { -1.0 } else { 1.0 },
        })
    })
}

/// Each stage's discrete engagement as the lumped model takes it, None where it is off.
fn lumped_engagements(assembly: &Assembly) -> [Option<LumpedEngagement>; 2] {
    let mut lumped_engagement = [None, None];
    for (i, st) in assembly.stages.iter().enumerate() {
        let d = &st.design;
        let window = d.engagement();
        if !window.on {
            continue;
        }
        let n = d.roller_count.max(1) as usize;
        let lay = &st.layout;
        let r = lay.ratios(d);
        let (rs, rr) = (0.5 * d.screw_pitch_diameter, 0.5 * d.roller_pitch_diameter);
        let rn = 0.5 * d.nut_pitch_diameter();
        let orbit = (rs * r.screw_turns + rn * r.nut_turns) / (2.0 * (rs + rr));
        let spin = (rn * r.nut_turns - rs * r.screw_turns) / (2.0 * rr);
        let lead =
            |starts: i32| lay.member_hand * crate::roller_screw::kinematics::lead(starts, d.pitch);
        let (ls, ln) = (lead(d.screw_starts), lead(d.nut_starts));
        let offsets = (0..n)
            .map(|j| ls * j as f64 / n as f64)
            .chain((0..n).map(|j| ln * j as f64 / n as f64))
            .collect();
        lumped_engagement[i] = Some(LumpedEngagement::new(
            window,
            offsets,
            // P_r (alpha - psi) / 2 pi per drive radian, the rates the roller level starts
            // from (rollers/mod.rs initial): R alpha' = (r_s w_S + r_n w_N) / 2,
            // r_r psi' = (r_n w_N - r_s w_S) / 2.
            lay.roller_hand * d.pitch * (orbit - spin) / TAU,
        ));
    }
    lumped_engagement
}

/// Each stage's curve point (w, f(w), f'(w)) at the held load (DriveTrain::operating).
type OperatingPoints = [(f64, f64, f64); MAX_STAGES];

/// What is built once from the assembly and shared by every snapshot of a simulation.
#[derive(Debug)]
struct Built {
    assembly: Assembly,
    elastic: Vec<StageElastic>,
    rollers: Vec<rollers::Stage>,
    /// Each stage's representative-roller parameters, for the lumped model's lossy gear (the
    /// closed-form efficiency of the flank kinematics).
    friction: Vec<rollers::Stage>,
    /// Where the roller level's states sit (unused by the lumped model).
    layout: rollers::Layout,
    /// Static load capacity of each stage \[N\] (envelope::static_capacity).
    static_capacity: Vec<f64>,
    /// Dynamic load rating of each stage \[N\] (envelope::dynamic_rating).
    dynamic_rating: Vec<f64>,
    /// Each stage's ratings in full (envelope::StageRating).
    ratings: Vec<envelope::StageRating>,
    /// The last load the stages' closed-form efficiencies were evaluated at, and them: the
    /// load is held over a communication step, so the lumped model evaluates them once per
    /// load, not once per step and output (a pure function of the load: sharing it between
    /// snapshots changes no result).
    efficiency_cache: std::sync::Mutex<(f64, [(f64, f64); MAX_STAGES])>,
    /// The last load the stages' operating points were found at, and them (the lumped
    /// model's series start, DriveTrain::operating: a pure function of the load, like the
    /// efficiencies).
    operating_cache: std::sync::Mutex<(f64, OperatingPoints)>,
    /// Each stage's lead errors in the lumped model's terms (None: perfect threads).
    lumped_errors: [Option<LumpedLeadErrors>; MAX_STAGES],
    /// Each stage's run-out and per-roller errors in the lumped model's terms (None: none);
    /// the lumped model's stage force and the load-sharing solve of models 0 and 1.
    roller_errors: [Option<LumpedRollerErrors>; MAX_STAGES],
    /// Each stage's discrete engagement in the lumped model's terms (None: off).
    lumped_engagement: [Option<LumpedEngagement>; MAX_STAGES],
}

impl Built {
    /// Forward and back-driven closed-form efficiency of each stage at the held load: the
    /// closed form at a sliding speed of 0.1 m/s, far above the friction law's transition
    /// (the efficiency does not depend on speed there).
    fn efficiencies(&self, external_force: f64) -> [(f64, f64); MAX_STAGES] {
        let mut cache = self
            .efficiency_cache
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        if cache.0.to_bits() == external_force.to_bits() {
            return cache.1;
        }
        let f = &self.assembly.laws.friction;
        let mut out = [(1.0, 1.0); MAX_STAGES];
        for (i, st) in self.assembly.stages.iter().enumerate() {
            let e = efficiency::stage_efficiency(
                &self.friction[i],
                TAU * 0.1 / st.lead,
                external_force.abs().max(1.0),
                f.dynamic_coefficient,
                f.static_velocity,
            );
            out[i] = (e.forward, e.backward);
        }
        *cache = (external_force, out);
        out
    }

    /// Each stage's curve point (w, f(w), f'(w)) at the deflection of the held load: the
    /// stages carry -F_ext in series (DriveTrain::equilibrium), the engagement's mean factor 1.
    fn operating_points(&self, external_force: f64) -> OperatingPoints {
        let mut cache = self
            .operating_cache
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        if cache.0.to_bits() == external_force.to_bits() {
            return cache.1;
        }
        let mut out = [(0.0, 0.0, 0.0); MAX_STAGES];
        for (o, e) in out.iter_mut().zip(&self.elastic) {
            let w = e.curve.deflection(-external_force);
            let (f, k) = e.curve.force(w);
            *o = (w, f, k);
        }
        *cache = (external_force, out);
        out
    }
}

/// Transmission-error statistics over the accepted integrator steps after the ramp, and the
/// work done when the window opened (efficiency over the window).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
struct TeStats {
    count: u64,
    min: f64,
    max: f64,
    /// Integral of TE over the window \[m s\] and the window's length \[s\].
    integral: f64,
    span: f64,
    last_time: f64,
    last_value: f64,
    /// Drive and load work when the window opened \[J\].
    drive_work0: f64,
    load_work0: f64,
    /// The TE's least-squares line over the travel and what is left (detrend.rs).
    detrend: Detrend,
}

impl TeStats {
    /// Adds an accepted step at time `t` with transmission error `te` at rigid-body travel
    /// `travel` \[m\].
    fn add(&mut self, t: f64, te: f64, travel: f64, drive_work: f64, load_work: f64) {
        self.detrend.add(travel, te);
        if self.count == 0 {
            self.min = te;
            self.max = te;
            self.drive_work0 = drive_work;
            self.load_work0 = load_work;
        } else {
            self.min = self.min.min(te);
            self.max = self.max.max(te);
            self.integral += 0.5 * (te + self.last_value) * (t - self.last_time);
            self.span += t - self.last_time;
        }
        self.count += 1;
        self.last_time = t;
        self.last_value = te;
    }

    fn mean(&self) -> f64 {
        if self.span > 0.0 {
            self.integral / self.span
        } else if self.count > 0 {
            self.last_value
        } else {
            0.0
        }
    }

    fn values(&self) -> [f64; 8] {
        [
            self.min,
            self.max,
            self.integral,
            self.span,
            self.last_time,
            self.last_value,
            self.drive_work0,
            self.load_work0,
        ]
    }
}

/// Transmission-error statistics after the ramp (zero before the window opens).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TeSummary {
    /// Smallest transmission error over the accepted steps after the ramp \[m\].
    pub min: f64,
    /// Largest transmission error \[m\].
    pub max: f64,
    /// Time average (trapezoidal) \[m\].
    pub mean: f64,
    /// Amplitudes at the orders of [`Simulation::spectrum_orders`] \[m\].
    pub orders: [f64; spectrum::ORDERS],
    /// The least-squares drift over the travel and the dynamic TE left (detrend.rs).
    pub detrend: DetrendSummary,
}

/// Outputs of a simulation at its current time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outputs {
    /// The plant in the lumped model's terms.
    pub snapshot: Snapshot,
    /// Drive angle \[rad\].
    pub drive_angle: f64,
    /// Position and velocity of each axial member (the last is the load) \[m\], \[m/s\].
    pub member_position: [f64; MAX_STAGES],
    /// Velocity of each axial member \[m/s\].
    pub member_velocity: [f64; MAX_STAGES],
    /// Free length of each stage's long member from its support to the engagement \[m\] (0:
    /// rigid member).
    pub member_length: [f64; MAX_STAGES],
    /// Axial stiffness E A / L of each stage's long member \[N/m\] (infinite: rigid).
    pub member_stiffness: [f64; MAX_STAGES],
    /// Drive work, load work and dissipated energy since the start \[J\].
    pub drive_work: f64,
    /// Load work \[J\].
    pub load_work: f64,
    /// Dissipated energy \[J\].
    pub dissipated: f64,
    /// Transmission error: last member's position minus the rigid-body position \[m\].
    pub transmission_error: f64,
    /// Statistics after the ramp, if the window has opened.
    pub te: Option<TeSummary>,
    /// Efficiency over the window after the ramp (0 before it has work to compare).
    pub efficiency: f64,
    /// Closed-form efficiency of the assembly at the held load, forward and back-driven
    /// ([`crate::roller_screw::efficiency`]; the stages in series share the load).
    pub closed_form_efficiency: (f64, f64),
    /// Integration steps taken since the start, rejected steps, right-hand-side evaluations.
    pub counters: Counters,
    /// The integrator's current step size \[s\].
    pub step_size: f64,
    /// Jacobian evaluations and factorizations of the iteration matrix (implicit methods).
    pub linear_algebra: (u64, u64),
    /// The quasi-static level's equilibrium solves (zero for the other models).
    pub equilibrium: EquilibriumCounters,
    /// Roller level: per stage.
    pub rollers: Option<[StageRollerOutputs; MAX_STAGES]>,
    /// Two-stage roller level: thrust bearing force \[N\] and hexagon torque \[N m\].
    pub coupling: (f64, f64),
    /// The end stop the translating member touches, if any.
    pub stop: StopContact,
    /// Load-sharing factor of each stage: the largest roller's thread load over the mean
    /// (1: equal sharing) \[-\].
    pub load_sharing: [f64; MAX_STAGES],
    /// Each roller's thread load over the mean, per stage (empty: all equal) \[-\].
    pub roller_shares: [Vec<f64>; MAX_STAGES],
    /// Cubic-mean load statistics over the drive revolutions and the first stop contacts.
    pub load: LoadStats,
}

/// A simulation: the built plant (shared, immutable), the state, the solver.
#[derive(Debug)]
pub struct Simulation {
    built: Arc<Built>,
    traj: Trajectory,
    start_time: f64,
    stored_at_start: f64,
    te: TeStats,
    /// The transmission error's spectrum over the same window.
    spectrum: Spectrum,
    load: LoadStats,
    /// Every simulated roller's forces at the last output evaluation: output scratch, not
    /// state (a clone starts empty; [`Simulation::outputs`] sizes it again).
    forces: Vec<Vec<RollerForces>>,
    /// The quasi-static level's roller equilibria (warm start, Jacobian, counters): state.
    equilibria: RefCell<Equilibria>,
    /// The quasi-static models: whether the rollers are held in equilibrium yet (the dynamic
    /// equations run until the load reaches [`quasi_static_load`]): state.
    quasi_active: bool,
    /// The quasi-static models: which integrator advances their dynamic stretches
    /// (stretch.rs): state.
    stretch: StretchChoice,
    /// The quasi-static level's full state (the rollers in equilibrium) at the last output
    /// evaluation: output scratch like `forces`.
    shown: Vec<f64>,
    /// The bounds no physical run passes, checked on every step (scale.rs; set by the
    /// binding, default none).
    scale: Scale,
}

/// A clone shares the built plant and copies the state; the output scratch (`forces`) is
/// not copied, so an FMU state (a clone) holds only what decides the future.
impl Clone for Simulation {
    fn clone(&self) -> Self {
        Simulation {
            built: Arc::clone(&self.built),
            traj: self.traj.clone(),
            start_time: self.start_time,
            stored_at_start: self.stored_at_start,
            te: self.te.clone(),
            spectrum: self.spectrum,
            load: self.load,
            forces: Vec::new(),
            equilibria: self.equilibria.clone(),
            quasi_active: self.quasi_active,
            stretch: self.stretch,
            shown: Vec::new(),
            scale: self.scale,
        }
    }
}

/// Stands in for a stage's thread curve where a view needs one for an absent stage.
fn fallback() -> &'static SpringCurve {
    static CURVE: std::sync::OnceLock<SpringCurve> = std::sync::OnceLock::new();
    CURVE.get_or_init(|| SpringCurve::linear(1e9))
}

impl Simulation {
    /// Builds the thread model of every stage and, at roller level, the roller parameters;
    /// Err names the stage whose design cannot be built, or a state too large.
    pub fn new(assembly: Assembly, settings: Settings) -> Result<Simulation, BuildError> {
        let n = assembly.stages.len();
        let elastic = elastic_stages(&assembly)?;
        // The roller-level parameters: every roller or one representative; the lumped model's
        // lossy gear needs the representative's flank kinematics too.
        let rollers = if assembly.model == ModelKind::Lumped {
            Vec::new()
        } else {
            roller_stages(&assembly, &elastic, assembly.model.every_roller())
        };
        // The representative-roller model's stages already are what the lossy gear needs.
        let friction = if matches!(
            assembly.model,
            ModelKind::RepresentativeRoller | ModelKind::QuasiStaticRepresentative
        ) {
            rollers.clone()
        } else {
            roller_stages(&assembly, &elastic, false)
        };
        let springs =
            std::array::from_fn(|i| assembly.stages.get(i).is_some_and(|st| st.member.is_some()));
        let layout = rollers::Layout::new(n, &rollers, assembly.coupling.is_some(), springs);
        let dim = if rollers.is_empty() {
            drivetrain::dim(n)
        } else {
            layout.dim
        };
        if dim > MAX_DIM {
            return Err(BuildError::TooManyStates { dim });
        }
        let lumped_errors = lumped_lead_errors(&assembly);
        let roller_errors = lumped_roller_errors(&assembly);
        let lumped_engagement = lumped_engagements(&assembly);
        let allowable = assembly.material.allowable_pressure;
        let ratings: Vec<envelope::StageRating> = assembly
            .stages
            .iter()
            .zip(&elastic)
            .map(|(st, e)| envelope::StageRating::of(&st.design, e, allowable))
            .collect();
        let static_capacity = ratings.iter().map(|r| r.static_capacity).collect();
        let dynamic_rating = ratings.iter().map(|r| r.dynamic).collect();
        let built = Arc::new(Built {
            assembly,
            elastic,
            rollers,
            friction,
            layout,
            static_capacity,
            dynamic_rating,
            ratings,
            efficiency_cache: std::sync::Mutex::new((f64::NAN, [(1.0, 1.0); MAX_STAGES])),
            operating_cache: std::sync::Mutex::new((f64::NAN, [(0.0, 0.0, 0.0); MAX_STAGES])),
            lumped_errors,
            roller_errors,
            lumped_engagement,
        });
        Ok(Self::on_plant(built, dim, settings))
    }

    /// A new simulation (the state as [`Simulation::new`] leaves it) of the plant this one
    /// was built from: the built plant is shared, nothing is rebuilt. What restoring a saved
    /// state of the same assembly needs (the plant is a function of the assembly).
    pub fn on_same_plant(&self, settings: Settings) -> Simulation {
        let mut s = Self::on_plant(Arc::clone(&self.built), self.traj.state().len(), settings);
        s.scale = self.scale;
        s
    }

    /// Sets the bounds no physical run passes (scale.rs), checked on every step.
    pub fn set_scale(&mut self, scale: Scale) {
        self.scale = scale;
    }

    /// The bounds no physical run passes, checked on every step.
    pub fn scale(&self) -> &Scale {
        &self.scale
    }

    /// The assembly the plant was built from.
    pub fn assembly(&self) -> &Assembly {
        &self.built.assembly
    }

    /// Whether `self` and `other` share one built plant (not merely equal ones).
    pub fn shares_plant(&self, other: &Simulation) -> bool {
        Arc::ptr_eq(&self.built, &other.built)
    }

    /// A simulation of `built` at its start: state of dimension `dim` zero at t = 0.
    fn on_plant(built: Arc<Built>, dim: usize, settings: Settings) -> Simulation {
        let a = &built.assembly;
        // The orders of the first stage (the two-stage's stages share their kinematics).
        let orders = spectrum::orders(&a.stages[0].design, &a.stages[0].layout);
        let method = a.method;
        let mut traj = Trajectory::new(dim, method, settings);
        if a.model.quasi_static() {
            // The dynamic stretches' implicit integrator (stretch.rs).
            traj.set_second(Some(Method::Esdirk4));
        }
        Simulation {
            traj,
            start_time: 0.0,
            stored_at_start: 0.0,
            te: TeStats::default(),
            spectrum: Spectrum::new(orders),
            load: LoadStats::start(0.0, 0.0),
            forces: Self::force_buffers(&built),
            equilibria: RefCell::new(Equilibria::default()),
            quasi_active: false,
            stretch: StretchChoice::default(),
            shown: Vec::new(),
            scale: Scale::default(),
            built,
        }
    }

    /// Whether the rollers are held in equilibrium now (a quasi-static model above its
    /// switching load).
    fn quasi_static(&self) -> bool {
        self.built.assembly.model.quasi_static() && self.quasi_active
    }

    /// Whether the quasi-static level holds the rollers (for tests and diagnostics).
    pub fn quasi_static_active(&self) -> bool {
        self.quasi_static()
    }

    /// Whether the quasi-static level holds the rollers with their sliding sides sticking
    /// ([`STICK_BELOW`]; for tests and diagnostics).
    pub fn quasi_static_sticking(&self) -> bool {
        self.quasi_static() && self.equilibria.borrow().stick
    }

    /// Equilibrium solves of the quasi-static level that found none, since the start \[-\].
    pub fn equilibrium_failures(&self) -> u64 {
        self.equilibria.borrow().counters.failures
    }

    /// The quasi-static level over a step with the held inputs.
    fn quasi_view(&self, held: &Held) -> QuasiStatic<'_> {
        QuasiStatic {
            train: roller_view(&self.built, self.start_time, held),
            equilibria: &self.equilibria,
        }
    }

    /// The state the outputs read: the quasi-static level's full state with the rollers in
    /// equilibrium (as last formed by [`Simulation::outputs`]), else the integrated one.
    fn shown_state(&self) -> &[f64] {
        if self.quasi_static() && self.shown.len() == self.traj.state().len() {
            &self.shown
        } else {
            self.traj.state()
        }
    }

    /// The output scratch: one force record per simulated roller of each stage.
    fn force_buffers(built: &Built) -> Vec<Vec<RollerForces>> {
        built
            .rollers
            .iter()
            .map(|s| vec![RollerForces::default(); s.simulated])
            .collect()
    }

    /// The closed-form efficiency of the assembly at the held load, forward and back-driven:
    /// each stage's from the flank kinematics and the friction law at a sliding speed far
    /// above the friction law's transition, combined for stages in series that share the
    /// load, 1 / eta = sum (v_i / v) / eta_i and eta' = sum (v_i / v) eta'_i.
    pub fn closed_form_efficiency(&self, held: &Held) -> (f64, f64) {
        let d = drive_view(&self.built, self.start_time, held);
        let leads: f64 = d.lead[..d.stages].iter().sum();
        let mut inv = 0.0;
        let mut back = 0.0;
        for i in 0..d.stages {
            let share = d.lead[i] / leads;
            inv += share / d.efficiency[i].0;
            back += share * d.efficiency[i].1;
        }
        (1.0 / inv, back)
    }

    /// Static load capacity of each stage \[N\]: the axial load at which the most heavily
    /// loaded thread contact reaches the material's allowable Hertz pressure.
    pub fn static_capacity(&self) -> &[f64] {
        &self.built.static_capacity
    }

    /// Dynamic load rating of each stage \[N\] (10^6 drive revolutions, 90 % reliability).
    pub fn dynamic_rating(&self) -> &[f64] {
        &self.built.dynamic_rating
    }

    /// Each stage's ratings in full: dynamic and static by the standards' convention and
    /// under the load distribution, and the truncated-contact check (envelope::StageRating).
    pub fn ratings(&self) -> &[envelope::StageRating] {
        &self.built.ratings
    }

    /// Time the simulation was initialized at \[s\].
    pub fn start_time(&self) -> f64 {
        self.start_time
    }

    /// The end stops of the translating member.
    pub fn stops(&self) -> EndStops {
        self.built.assembly.stops
    }

    /// The orders of the transmission error's spectrum, per drive revolution
    /// ([`spectrum::orders`]: drive, orbit, roller pass, roller spin, gear mesh).
    pub fn spectrum_orders(&self) -> [f64; spectrum::ORDERS] {
        self.spectrum.orders()
    }

    /// The elastic thread model of each stage.
    pub fn elastic(&self) -> &[StageElastic] {
        &self.built.elastic
    }

    /// The roller-level stages (empty with the lumped model).
    pub fn roller_stages(&self) -> &[rollers::Stage] {
        &self.built.rollers
    }

    /// Per-roller forces at the last output evaluation (roller level).
    pub fn roller_forces(&self) -> &[Vec<RollerForces>] {
        &self.forces
    }

    /// The state vector.
    pub fn state(&self) -> &[f64] {
        self.traj.state()
    }

    /// Current time \[s\].
    pub fn time(&self) -> f64 {
        self.traj.time()
    }

    /// Energy stored at the start, for the balance drive work + load work = dissipated +
    /// stored - this \[J\].
    pub fn stored_at_start(&self) -> f64 {
        self.stored_at_start
    }

    /// Roller level: the largest difference between the Jacobian the implicit methods evaluate
    /// at the current state (roller by roller) and plain finite differences over every column,
    /// relative to each row's largest entry, and whether the declared block structure held
    /// (for tests; None for the lumped model).
    #[doc(hidden)]
    pub fn jacobian_check(&self, held: &Held) -> Option<(f64, bool)> {
        if !self.roller_level() {
            return None;
        }
        let d = self.roller_train(held);
        let n = self.traj.state().len();
        let (a, b, dense) =
            crate::ode::implicit::jacobians_both_ways(&d, self.traj.time(), self.traj.state());
        let mut worst: f64 = 0.0;
        for i in 0..n {
            let row = &b[i * n..(i + 1) * n];
            let scale = row.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if scale > 0.0 {
                for j in 0..n {
                    worst = worst.max((a[i * n + j] - row[j]).abs() / scale);
                }
            }
        }
        Some((worst, !dense))
    }

    /// The fixed-step implicit method: the last Newton iteration's contraction rate in the last
    /// step when it was at least 1 in the step before too (else 0; 0 for the other methods).
    pub fn fixed_step_unconverged(&self) -> f64 {
        self.traj.unconverged()
    }

    /// RK4: h |lambda| of the fastest mode at the start of the last step, against
    /// [`crate::ode::RK4_STABILITY`] (0 for the other methods).
    pub fn rk4_stability(&self) -> f64 {
        self.traj.stability()
    }

    /// |lambda| of the fastest mode of the equations at the current state with the held
    /// inputs \[1/s\] (RK4's estimate by `iterations` power iterations,
    /// [`crate::ode::RK4_STABILITY`] over it is the largest stable RK4 step there), whatever
    /// the method.
    pub fn fastest_mode(&self, held: &Held, iterations: u32) -> f64 {
        let mut rk4 = crate::ode::Rk4::default();
        let (t, y) = (self.traj.time(), self.traj.state());
        if self.quasi_static() {
            rk4.fastest_mode_by(&self.quasi_view(held), t, y, iterations)
        } else if self.roller_level() {
            rk4.fastest_mode_by(&self.roller_train(held), t, y, iterations)
        } else {
            rk4.fastest_mode_by(&self.drive_train(held), t, y, iterations)
        }
    }

    /// The integrator settings, changed for example by a tolerance from the importer.
    pub fn set_settings(&mut self, settings: Settings) {
        self.traj.set_settings(settings);
    }

    fn roller_level(&self) -> bool {
        !self.built.rollers.is_empty()
    }

    /// The lumped drive train over a step with the held inputs.
    pub(crate) fn drive_train(&self, held: &Held) -> DriveTrain<'_> {
        drive_view(&self.built, self.start_time, held)
    }

    /// The roller-level drive train over a step with the held inputs: the thread stations
    /// and shares along the rollers follow the held load.
    pub(crate) fn roller_train(&self, held: &Held) -> RollerTrain<'_> {
        roller_view(&self.built, self.start_time, held)
    }

    /// The contact forces of every simulated roller at the state `y` with the held inputs
    /// (roller level; empty for the lumped model): the force laws evaluated at a given pose,
    /// for tests and diagnostics.
    pub fn roller_forces_at(&self, held: &Held, y: &[f64]) -> Vec<Vec<RollerForces>> {
        if !self.roller_level() {
            return Vec::new();
        }
        let mut f: Vec<Vec<RollerForces>> = self
            .built
            .rollers
            .iter()
            .map(|s| vec![RollerForces::default(); s.simulated])
            .collect();
        self.roller_train(held)
            .outputs(self.start_time, y, Some(&mut f));
        f
    }

    /// Benchmark helper (`cargo bench --bench rhs`): evaluates the plant's right-hand side
    /// `evaluations` times with the inputs `held`, cycling over `states` (time, state; each of
    /// the plant's dimension), the plant's view built once as for a step; returns the last
    /// derivative (the derivatives pass through `black_box`, so nothing is optimized away).
    #[doc(hidden)]
    pub fn rhs_loop(
        &self,
        held: &Held,
        states: &[(f64, Vec<f64>)],
        evaluations: usize,
    ) -> Vec<f64> {
        fn run<P: crate::ode::OdeSystem>(
            p: &P,
            states: &[(f64, Vec<f64>)],
            evaluations: usize,
        ) -> Vec<f64> {
            let n = p.dim();
            assert!(states.iter().all(|(_, y)| y.len() == n), "state dimension");
            let mut dy = vec![0.0; n];
            for k in 0..evaluations {
                let (t, y) = &states[k % states.len()];
                p.rhs(*t, std::hint::black_box(y), &mut dy);
                std::hint::black_box(&mut dy);
            }
            dy
        }
        if self.quasi_static() {
            run(&self.quasi_view(held), states, evaluations)
        } else if self.roller_level() {
            run(&self.roller_train(held), states, evaluations)
        } else {
            run(&self.drive_train(held), states, evaluations)
        }
    }

    /// The first state of simulated roller j of stage i (its slots: [`rollers::roller`]).
    pub fn roller_state_offset(&self, i: usize, j: usize) -> usize {
        self.built.layout.roller_offset(i, j)
    }

    /// Sets the start state at `start_time` with the held inputs: drive angle zero, static
    /// equilibrium under the (ramped) load, kinematic speeds.
    pub fn initialize(&mut self, held: &Held, start_time: f64) {
        self.start_time = start_time;
        self.traj.restart(start_time);
        self.te = TeStats::default();
        self.spectrum = Spectrum::new(self.spectrum.orders());
        let stops = self.built.assembly.stops;
        self.quasi_active = false;
        self.stretch = StretchChoice::default();
        *self.equilibria.borrow_mut() = Equilibria::default();
        self.stored_at_start = if self.roller_level() {
            let d = roller_view(&self.built, start_time, held);
            d.initial(start_time, self.traj.state_mut());
            d.outputs(start_time, self.traj.state(), None).stored_energy
        } else {
            let d = drive_view(&self.built, start_time, held);
            d.initial(start_time, self.traj.state_mut());
            d.outputs(start_time, self.traj.state(), None).stored_energy
        };
        // A quasi-static model whose level holds at the start takes the rollers there, where
        // their equilibrium is found.
        if self.built.assembly.model.quasi_static()
            && switch_time(&self.built, held, start_time, start_time, self.traj.state())
                == Some(start_time)
        {
            let (built, equilibria) = (&self.built, &self.equilibria);
            let entered = enter_quasi_static_at(
                built,
                (start_time, held),
                start_time,
                &mut self.traj,
                equilibria,
            );
            if let Some(change) = entered {
                self.stored_at_start += change;
                self.quasi_active = true;
            }
        }
        let (t, y) = (start_time, self.traj.state());
        let last = self.built.assembly.stages.len() - 1;
        let (xm, vm) = (y[drivetrain::x(last)], y[drivetrain::v(last)]);
        let contact = stops.contact(xm, vm);
        let load = held.ramp(t) * held.external_force + contact.map_or(0.0, |c| c.force);
        self.load = LoadStats::start(y[drivetrain::PHI], load);
        if let Some(c) = contact {
            self.load.touch(&c, t, xm);
        }
    }

    /// Advances from the current time to exactly `t_end` with the inputs held. On failure
    /// the state is the last good one and the time is where it was reached.
    ///
    /// At the quasi-static level, a step whose equilibrium is lost (Newton finds none, so
    /// that the integrator shrinks the step to nothing: a reversal's transient, say) hands the
    /// rollers back to the dynamic equations at the last good state, which finish the call;
    /// the level takes them again at a later call where its conditions hold.
    pub fn step(&mut self, held: &Held, t_end: f64) -> Result<(), StepFailure> {
        let failures = self.equilibria.borrow().counters.failures;
        match self.advance_held(held, t_end, true) {
            Err(e)
                if self.quasi_active
                    && matches!(e.cause, FailureCause::NonFiniteState { .. })
                    && self.equilibria.borrow().counters.failures > failures =>
            {
                self.leave_quasi_static(held);
                self.advance_held(held, t_end, false)
            }
            r => r,
        }
    }

    /// [`Simulation::step`]'s body; `may_enter`: whether the quasi-static level may take the
    /// rollers within this call.
    fn advance_held(
        &mut self,
        held: &Held,
        t_end: f64,
        may_enter: bool,
    ) -> Result<(), StepFailure> {
        // The quasi-static level gives the rollers back to the dynamic equations where it no
        // longer holds (half the switching load or sliding: no toggling at the threshold).
        if self.quasi_static()
            && !quasi_static_holds(&self.built, held, self.traj.time(), self.traj.state(), 0.5)
        {
            self.leave_quasi_static(held);
        }
        let (built, start, scale) = (&self.built, self.start_time, &self.scale);
        let held_now = Held {
            start_time: start,
            ..*held
        };
        let mut observe = observer(
            built,
            held_now,
            &mut self.te,
            &mut self.spectrum,
            &mut self.load,
        );
        if built.assembly.model.quasi_static() {
            // The dynamic equations until the load reaches the switching load, then the
            // quasi-static ones (physics.md, Quasi-static roller level).
            if !self.quasi_active {
                let t_switch = switch_time(built, held, self.traj.time(), t_end, self.traj.state())
                    .filter(|_| may_enter);
                let t_dynamic = t_switch.unwrap_or(t_end);
                let view = roller_view(built, start, held);
                let view = bounded(built, scale, held, &view, true);
                dynamic_stretch(
                    &mut self.traj,
                    &mut self.stretch,
                    &view,
                    t_dynamic,
                    &mut observe,
                )?;
                if let Some(t) = t_switch {
                    match enter_quasi_static_at(
                        built,
                        (start, held),
                        t,
                        &mut self.traj,
                        &self.equilibria,
                    ) {
                        Some(change) => {
                            // The rollers' kinetic energy and the settling of their elastic
                            // energy leave the balance at the switch.
                            self.stored_at_start += change;
                            self.quasi_active = true;
                        }
                        // No equilibrium there (a reversal's transient, say): the dynamic
                        // equations on; the level is tried again at the next call.
                        None => {
                            dynamic_stretch(
                                &mut self.traj,
                                &mut self.stretch,
                                &view,
                                t_end,
                                &mut observe,
                            )?;
                        }
                    }
                }
            }
            if self.quasi_active {
                let plant = (&**built, start, scale, held);
                let (traj, equilibria) = (&mut self.traj, &self.equilibria);
                let stored = &mut self.stored_at_start;
                level_call(traj, equilibria, plant, (t_end, stored), &mut observe)?;
            }
        } else if built.rollers.is_empty() {
            let view = drive_view(built, start, held);
            let view = bounded(built, scale, held, &view, false);
            self.traj.advance(&view, t_end, &mut observe)?;
        } else {
            let view = roller_view(built, start, held);
            let view = bounded(built, scale, held, &view, true);
            self.traj.advance(&view, t_end, &mut observe)?;
        }
        Ok(())
    }

    /// The quasi-static state as the dynamic models' at the same instant: the rollers at their
    /// equilibrium with the reference's rates, every creep at the value its force came from;
    /// the change of stored energy (the rollers' kinetic energy) leaves the account.
    fn leave_quasi_static(&mut self, held: &Held) {
        let t = self.traj.time();
        let q = self.quasi_view(held);
        let y = self.traj.state().to_vec();
        let Some(held_skew) = q.expand(t, &y) else {
            return;
        };
        let train = RollerTrain {
            quasi: Some(&y),
            sticking: q.sticking(),
            ..q.train.clone()
        };
        let before = train.outputs(t, &held_skew, None).stored_energy;
        // The dynamic equations take the rollers with their skew in equilibrium (the level
        // holds it at zero; quasi_static.rs, expand_free_skew), where it is found.
        let mut full = q.expand_free_skew(t, &y).unwrap_or(held_skew);
        let mut forces = Self::force_buffers(&self.built);
        train.outputs(t, &full, Some(&mut forces));
        for (i, st) in self.built.rollers.iter().enumerate() {
            for (j, f) in forces[i].iter().enumerate().take(st.simulated) {
                let o = self.built.layout.roller_offset(i, j);
                full[o + roller::SCREW_CREEP..o + roller::SCREW_CREEP + 2]
                    .copy_from_slice(&f.screw.creep);
                full[o + roller::NUT_CREEP..o + roller::NUT_CREEP + 2]
                    .copy_from_slice(&f.nut.creep);
            }
        }
        let after = q.train.outputs(t, &full, None).stored_energy;
        self.traj.state_mut().copy_from_slice(&full);
        self.stored_at_start += after - before;
        self.quasi_active = false;
        let released = self.equilibria.borrow().released();
        *self.equilibria.borrow_mut() = released;
        // What the dynamic stretches cost before the level took the rollers was another motion.
        self.stretch = StretchChoice::default();
        self.shown.clear();
    }

    /// Outputs at the current state with the held inputs.
    pub fn outputs(&mut self, held: &Held) -> Outputs {
        let n = self.built.assembly.stages.len();
        let mut forces = std::mem::take(&mut self.forces);
        if forces.len() != self.built.rollers.len() {
            forces = Self::force_buffers(&self.built);
        }
        let (t, y) = (self.traj.time(), self.traj.state());
        let (snapshot, rollers, coupling) = if self.quasi_static() {
            let q = self.quasi_view(held);
            // Outputs of the rollers in equilibrium (a solve that fails shows the integrated
            // state's slots; the step that reached it converged).
            let (full, d) = q.shown(t, y);
            let s = d.outputs(t, &full, Some(&mut forces));
            let out = (
                s,
                Some(d.stage_outputs(&full, &forces)),
                d.coupling_forces(&full, s.drive_speed),
            );
            self.shown = full;
            out
        } else if self.roller_level() {
            let d = self.roller_train(held);
            let s = d.outputs(t, y, Some(&mut forces));
            (
                s,
                Some(d.stage_outputs(y, &forces)),
                d.coupling_forces(y, s.drive_speed),
            )
        } else {
            (self.drive_train(held).outputs(t, y, None), None, (0.0, 0.0))
        };
        self.forces = forces;
        let y = self.traj.state();
        let mut out = Outputs {
            snapshot,
            drive_angle: y[drivetrain::PHI],
            drive_work: y[drivetrain::drive_work(n)],
            load_work: y[drivetrain::load_work(n)],
            dissipated: y[drivetrain::dissipated(n)],
            transmission_error: y[drivetrain::x(n - 1)] - snapshot.rigid_position,
            rollers,
            coupling,
            ..Default::default()
        };
        for i in 0..n {
            out.member_position[i] = y[drivetrain::x(i)];
            out.member_velocity[i] = y[drivetrain::v(i)];
            let travel = y[drivetrain::x(i)] - if i > 0 { y[drivetrain::x(i - 1)] } else { 0.0 };
            (out.member_length[i], out.member_stiffness[i]) =
                match &self.built.assembly.stages[i].member {
                    Some(m) => (m.length(travel), m.stiffness(travel)),
                    None => (0.0, f64::INFINITY),
                };
        }
        out.stop = self
            .built
            .assembly
            .stops
            .contact(y[drivetrain::x(n - 1)], y[drivetrain::v(n - 1)])
            .unwrap_or_default();
        out.load = self.load;
        for i in 0..n {
            let loads = self.roller_loads(i, &out, held);
            out.load_sharing[i] = drivetrain::load_sharing_factor(&loads);
            let mean = loads.iter().map(|f| f.abs()).sum::<f64>() / loads.len().max(1) as f64;
            out.roller_shares[i] = if mean > 0.0 {
                loads.iter().map(|f| f.abs() / mean).collect()
            } else {
                Vec::new()
            };
        }
        let te = &self.te;
        if te.count > 0 {
            out.te = Some(TeSummary {
                min: te.min,
                max: te.max,
                mean: te.mean(),
                orders: self.spectrum.amplitudes(),
                detrend: te.detrend.summary(),
            });
        }
        let drive = out.drive_work - te.drive_work0;
        out.closed_form_efficiency = self.closed_form_efficiency(held);
        out.efficiency = if te.count > 0 && drive > 0.0 {
            -(out.load_work - te.load_work0) / drive
        } else {
            0.0
        };
        (out.counters, out.step_size) = self.traj.counters();
        out.equilibrium = self.equilibria.borrow().counters;
        out.linear_algebra = self.traj.linear_algebra();
        out
    }

    /// Each roller's thread load of stage i \[N\] (fmu-pack/doc/physics.md, Manufacturing
    /// errors): with every roller simulated, the mean of its screw-side and nut-side axial
    /// thread forces; with the lumped model, each roller's load at the stage deflection;
    /// with representative rollers, the quasi-static solve of the rollers in parallel at
    /// the stage's thread force and the drive angle when the stage has per-roller errors or
    /// run-out, else the representatives' forces (the phase groups' sharing). Empty when all
    /// rollers share equally.
    fn roller_loads(&self, i: usize, out: &Outputs, held: &Held) -> Vec<f64> {
        let from_forces = || -> Vec<f64> {
            self.forces[i]
                .iter()
                .map(|f| 0.5 * (f.screw_axial.abs() + f.nut_axial.abs()))
                .collect()
        };
        // Every roller simulated: its own forces. Representatives (one per phase group) see
        // only their group's mean errors, so with per-roller errors or run-out the parallel
        // solve below stands for the rollers; without, the representatives' forces (each
        // group's rollers carry the same) give the groups' uneven sharing.
        let re = self.built.roller_errors[i].as_ref();
        if let Some(st) = self.built.rollers.get(i) {
            if st.simulated > 1 && (st.simulated == st.rollers || re.is_none()) {
                return from_forces();
            }
        }
        let Some(re) = re else {
            return Vec::new();
        };
        let el = &self.built.elastic[i];
        let lever = pitch_lever(el, held.external_force);
        if self.roller_level() {
            re.solve(
                &el.curve,
                out.snapshot.thread_force[i],
                out.drive_angle,
                lever,
            )
            .1
        } else {
            re.roller_loads(
                &el.curve,
                out.snapshot.deflection[i],
                out.drive_angle,
                lever,
            )
        }
    }

    /// Per-roller outputs of stage i, roller k (a representative roller stands for every
    /// roller): screw and nut contact forces \[N\], orbit and spin speeds \[rad/s\]; zero for a
    /// roller the stage does not have.
    pub fn roller(&self, i: usize, k: usize) -> (f64, f64, f64, f64) {
        let Some(st) = self.built.rollers.get(i) else {
            return (0.0, 0.0, 0.0, 0.0);
        };
        let f = &self.forces[i];
        // Roller k's phase group is k mod G (G simulated; one: all; every roller: k).
        let j = k % st.simulated.max(1);
        if k >= st.rollers || j >= f.len() {
            return (0.0, 0.0, 0.0, 0.0);
        }
        let o = self.built.layout.roller_offset(i, j);
        let sign = st.spin_sign();
        let y = self.shown_state();
        (
            f[j].screw_contact,
            f[j].nut_contact,
            y[o + roller::ORBIT_RATE],
            sign * (y[o + roller::SPIN_RATE] - y[o + roller::ORBIT_RATE]),
        )
    }

    /// The states of simulated roller j of stage i ([`roller`] slots; None for the lumped
    /// model or a roller that is not simulated): for tests and diagnostics.
    pub fn roller_states(&self, i: usize, j: usize) -> Option<&[f64]> {
        let st = self.built.rollers.get(i)?;
        if j >= st.simulated {
            return None;
        }
        let o = self.built.layout.roller_offset(i, j);
        self.shown_state().get(o..o + roller::LEN)
    }

    /// The gear meshes of stage i, roller k at the last output evaluation (a representative
    /// roller stands for every roller, as in [`Simulation::roller`]): transmission error over
    /// the half backlash, its rate, the mesh phase; zero for a roller the stage does not have
    /// and with the lumped model.
    pub fn roller_mesh(&self, i: usize, k: usize) -> rollers::GearMesh {
        let Some(st) = self.built.rollers.get(i) else {
            return rollers::GearMesh::default();
        };
        let j = k % st.simulated.max(1);
        match self.forces.get(i).and_then(|f| f.get(j)) {
            Some(f) if k < st.rollers => f.mesh,
            _ => rollers::GearMesh::default(),
        }
    }

    /// Appends the simulation state (the codec's format: the trajectory, start time, stored
    /// energy, the statistics, the spectrum; not the built plant, which follows from the
    /// assembly).
    pub fn save(&self, out: &mut Vec<u8>) {
        // The layout of `Saved` (a reference encodes as its value).
        let saved = (
            &self.traj,
            [self.start_time, self.stored_at_start],
            &self.te,
            &self.load,
            &self.spectrum,
            (&*self.equilibria.borrow(), self.quasi_active),
            &self.stretch,
        );
        codec::put(out, &saved);
    }

    /// Restores a state written by [`Simulation::save`] for the same assembly, checked (the
    /// trajectory's dimension, method and step control; finite values); on error `self` is
    /// unchanged.
    pub fn load(&mut self, bytes: &mut &[u8]) -> Result<(), String> {
        let (saved, [start_time, stored], te, load, spectrum, (equilibria, quasi_active), stretch): Saved =
            codec::take(bytes)?;
        let stretch = stretch.checked()?;
        if quasi_active && self.built.assembly.model.quasi_static() {
            equilibria.check(&self.built.rollers)?;
        } else if quasi_active || !equilibria.is_released() {
            return Err("state holds roller equilibria the model does not have".into());
        }
        let mut traj = self.traj.clone();
        traj.restore(saved)?;
        if !(start_time.is_finite() && stored.is_finite()) {
            return Err("state holds non-finite values".into());
        }
        if !(te.values().iter().all(|x| x.is_finite()) && te.detrend.is_finite()) {
            return Err("state holds non-finite statistics".into());
        }
        let load = load.checked()?;
        let spectrum = spectrum.restored(self.spectrum.orders())?;
        self.traj = traj;
        self.spectrum = spectrum;
        self.load = load;
        (self.start_time, self.stored_at_start) = (start_time, stored);
        self.te = te;
        *self.equilibria.borrow_mut() = equilibria;
        self.quasi_active = quasi_active;
        self.stretch = stretch;
        self.shown.clear();
        Ok(())
    }
}

/// A simulation's saved state: the trajectory; start time and stored energy at the start;
/// the transmission-error and load statistics; the spectrum's sums.
type Saved = (
    Trajectory,
    [f64; 2],
    TeStats,
    LoadStats,
    Spectrum,
    (Equilibria, bool),
    StretchChoice,
);

/// Share of the first stage's static load capacity from which the quasi-static models hold
/// the rollers in equilibrium: below it (a ramp from no load, a light load) a massless
/// roller is barely held in its thread clearance and the dynamic equations run.
pub const QUASI_STATIC_LOAD_SHARE: f64 = 0.01;

/// The axial load from which the quasi-static models hold the rollers in equilibrium \[N\].
pub fn quasi_static_load(static_capacity: f64) -> f64 {
    QUASI_STATIC_LOAD_SHARE * static_capacity
}

/// Whether the quasi-static level holds the rollers at (t, y): the ramped external force
/// resisting the travel (against the drive's direction of rotation: the screw driven, not
/// back-driven) at least `share` times the switching load, and the flanks sliding at least
/// `share` times [`QUASI_STATIC_SLIDING`]. Back-driven (a load aiding the travel) the level does not hold:
/// measured on the inverted default with +20 kN, its thread forces drift 3 % from model 1's
/// by 19 ms of the ramp and the equilibrium is lost at 19.4 ms (physics.md, Quasi-static
/// roller level).
fn quasi_static_holds(built: &Built, held: &Held, t: f64, y: &[f64], share: f64) -> bool {
    let threshold = quasi_static_load(built.static_capacity.first().copied().unwrap_or(0.0));
    let speed = held.drive_speed(t, y);
    // Forward travel (+x) at a positive drive speed; a resisting load is then negative.
    let resisting = -held.ramp(t) * held.external_force * speed.signum();
    resisting >= share * threshold
        && sliding_speed(built, held, t, y) >= share * QUASI_STATIC_SLIDING
}

/// The sliding speed, in dynamic velocities of the friction law, from which the quasi-static
/// level holds the rollers; it gives them back below half of it. Below it the flanks slide on
/// the friction law's steep branches (the limit rising to its static value at the static
/// velocity, falling to the dynamic one at the dynamic velocity), where the dynamic model's
/// rollers stick and slip (its steps there are a few us whatever the integrator) and the
/// massless rollers of the level, sliding smoothly, take less friction: measured on the servo
/// axis's closed loop (model 3 against model 1, 0.5 s at 0.1 ms), the level taken from 0.25
/// dynamic velocities drove the axis creeping before the move 12 % faster (0.659 against
/// 0.588 rad/s at 13 ms) and left the load position 3.2 um from model 1's (from 0.5: 0.94 um),
/// against 0.32 um from 1, for 47 % (23 %) fewer evaluations; the rollers' axial, float and
/// tilt displacements taken up by their references over `RELAXATION` too (so that their
/// rates enter the slip) made it 4.3 um. At rest its steps are held besides by the cage's
/// axial motion on the journals' friction (0.03 kg on the steep friction law below its
/// static velocity): about 15 000 evaluations per 25 ms, where the dynamic equations on the
/// implicit integrator take one step per call (about 3 300).
pub const QUASI_STATIC_SLIDING: f64 = 1.0;

/// The flanks' sliding speed at (t, y) in dynamic velocities of the friction law: about lead
/// w / (2 pi sin beta) (the member the rollers do not travel with slides along its flank at
/// the travel speed over sin beta), the first stage's.
fn sliding_speed(built: &Built, held: &Held, t: f64, y: &[f64]) -> f64 {
    sliding_at(built, held.drive_speed(t, y))
}

/// [`sliding_speed`] at the drive speed `omega` \[rad/s\].
fn sliding_at(built: &Built, omega: f64) -> f64 {
    let a = &built.assembly;
    let sin_beta = built.rollers.first().map_or(1.0, |st| st.sin_beta);
    let sliding = a.stages[0].lead * omega.abs() / (TAU * sin_beta);
    sliding / a.laws.friction.dynamic_velocity
}

/// The sliding speed, in dynamic velocities of the friction law, below which the quasi-static
/// level's sliding sides stick (their creep anchored, with its memory)
/// and from which they take the creep law's steady state; the band between keeps the mode it
/// has (no toggling). Anchored, a sliding side relaxes at |v| / (mu s0) plus the rolling
/// speed over the rolling length, 1 500 1/s at the dynamic velocity with the defaults
/// (0.1, 10 um), about 1.2e4 1/s at 8 of them: the steps the level takes (about 0.1 ms) do
/// not feel it there; steady, it is taken as infinitely fast, which at 1.3e5 1/s (the inverted
/// default at speed) it nearly is, and which near the dynamic velocity it is not: on the servo
/// axis's closed loop (model 3 against model 1) the steady sliding sides from the level's
/// entry at 1 dynamic velocity left the load position up to 1.6 um from model 1's before
/// the move and the transmission error at rest 0.33 um, the sticking ones 0.32 um and 10 nm,
/// for the same evaluations.
pub const STICK_BELOW: f64 = 4.0;
/// See [`STICK_BELOW`].
pub const SLIDE_FROM: f64 = 8.0;

/// The switch to the quasi-static level at time t of the trajectory's dynamic state (run
/// started at `start`, held inputs `held`): the state becomes the level's, its equilibria start afresh (the work
/// counters carried on) and are settled; returns the change of stored energy, or None, with
/// the state and the equilibria as they were, where no equilibrium is found.
fn enter_quasi_static_at(
    built: &Built,
    (start, held): (f64, &Held),
    t: f64,
    traj: &mut Trajectory,
    equilibria: &RefCell<Equilibria>,
) -> Option<f64> {
    let train = roller_view(built, start, held);
    let before = train.outputs(t, traj.state(), None).stored_energy;
    let dynamic = traj.state().to_vec();
    enter_quasi_static(&train, traj.state_mut());
    let mut restarted = equilibria.borrow().restart(&train);
    // The dynamic creep becomes every side's anchor (enter_quasi_static), so a sticking
    // sliding side takes it up as it is.
    restarted.stick = sliding_speed(built, held, t, traj.state()) < SLIDE_FROM;
    *equilibria.borrow_mut() = restarted;
    let q = QuasiStatic { train, equilibria };
    if !q.settle(t, traj.state()) {
        traj.state_mut().copy_from_slice(&dynamic);
        let released = equilibria.borrow().released();
        *equilibria.borrow_mut() = released;
        return None;
    }
    let (full, train) = q.shown(t, traj.state());
    Some(train.outputs(t, &full, None).stored_energy - before)
}

/// The observer of every accepted step of a call with the held inputs `held_now` (its start
/// time the run's): the load statistics over the drive angle, and over the steady window
/// after the ramp the transmission-error statistics and spectrum, from every accepted step so
/// that they do not depend on the communication (output) interval.
fn observer<'a>(
    built: &'a Built,
    held_now: Held,
    te: &'a mut TeStats,
    spectrum: &'a mut Spectrum,
    load: &'a mut LoadStats,
) -> impl FnMut(f64, &[f64]) + 'a {
    let window = held_now.start_time + held_now.ramp_duration - 1e-12;
    let members = built.assembly.stages.len();
    let leads: f64 = built.assembly.stages.iter().map(|s| s.lead).sum();
    // At roller level the orders follow the first roller's orbit and spin (spectrum.rs).
    let roller0 = (!built.rollers.is_empty()).then(|| {
        let a = &built.assembly.stages[0];
        (
            built.layout.roller_offset(0, 0),
            spectrum::angles(&a.design, &a.layout),
        )
    });
    let stops = built.assembly.stops;
    move |t: f64, y: &[f64]| {
        // The axial load the screw carries (quasi-static: the external force plus the end
        // stops' reaction; see physics.md, Operating envelope) over the drive angle.
        let (xm, vm) = (y[drivetrain::x(members - 1)], y[drivetrain::v(members - 1)]);
        let contact = stops.contact(xm, vm);
        let axial = held_now.ramp(t) * held_now.external_force + contact.map_or(0.0, |c| c.force);
        load.add(y[drivetrain::PHI], axial);
        if let Some(c) = contact {
            load.touch(&c, t, xm);
        }
        if t >= window {
            let rigid = leads * y[drivetrain::PHI] / (2.0 * PI);
            let e = y[drivetrain::x(members - 1)] - rigid;
            te.add(
                t,
                e,
                rigid,
                y[drivetrain::drive_work(members)],
                y[drivetrain::load_work(members)],
            );
            let phi = y[drivetrain::PHI];
            match roller0 {
                Some((o, basis)) => {
                    let angles = basis.at(phi, y[o + roller::ORBIT], y[o + roller::SPIN]);
                    spectrum.add_at(phi, angles, e)
                }
                None => spectrum.add(phi, e),
            }
        }
    }
}

/// Advances a quasi-static model's dynamic stretch to `t_end` with the integrator `choice`
/// picks, and records what the call cost (stretch.rs).
fn dynamic_stretch<S: crate::ode::OdeSystem + crate::ode::Nominal>(
    traj: &mut Trajectory,
    choice: &mut StretchChoice,
    sys: &S,
    t_end: f64,
    observe: &mut dyn FnMut(f64, &[f64]),
) -> Result<bool, StepFailure> {
    let stepper = choice.pick();
    let (t0, before) = (traj.time(), traj.counters_of(stepper).rhs_evaluations);
    let r = traj.advance_with(stepper, sys, t_end, observe);
    let spent = traj.counters_of(stepper).rhs_evaluations - before;
    choice.record(stepper, spent, traj.time() - t0);
    r
}

/// The first time in [t0, t1] at which the quasi-static level holds ([`quasi_static_holds`]
/// from the state y0 at t0): by bisection when the drive is speed-driven (load and speed
/// follow the monotonic ramp), else only at t0 (the speed is a state); None when not within
/// the step.
fn switch_time(built: &Built, held: &Held, t0: f64, t1: f64, y0: &[f64]) -> Option<f64> {
    let reached = |t: f64| quasi_static_holds(built, held, t, y0, 1.0);
    if reached(t0) {
        return Some(t0);
    }
    if held.torque_driven {
        return None;
    }
    first_time(t0, t1, reached)
}

/// The first time in [t0, t1] at which `reached` (false at t0, monotonic over the interval)
/// holds, by bisection to the resolution of the time; None when not at t1.
fn first_time(t0: f64, t1: f64, reached: impl Fn(f64) -> bool) -> Option<f64> {
    if !reached(t1) {
        return None;
    }
    let (mut a, mut b) = (t0, t1);
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if reached(m) {
            b = m;
        } else {
            a = m;
        }
    }
    Some(b)
}

/// One call of the quasi-static level (its `equilibria`; the plant of `built` from `start`
/// with the `held` inputs, within its `scale`) to exactly `t_end`: the sliding sides' mode
/// set at the call's start ([`STICK_BELOW`], [`SLIDE_FROM`]) and, speed-driven, switched to
/// sliding at the instant the ramp reaches [`SLIDE_FROM`] (the communication step does not
/// move it), the segments of [`mesh_segments`] between, within the call's one work and
/// wall-clock budget. The switches' change of stored energy leaves the account (`stored`, the
/// stored energy at the start), also where a later segment fails.
fn level_call(
    traj: &mut Trajectory,
    equilibria: &RefCell<Equilibria>,
    plant: (&Built, f64, &Scale, &Held),
    (t_end, stored): (f64, &mut f64),
    observe: &mut dyn FnMut(f64, &[f64]),
) -> Result<(), StepFailure> {
    let (built, _, _, held) = plant;
    let t0 = traj.time();
    let speed0 = held.drive_speed(t0, traj.state());
    let budget = (traj.counters().0, std::time::Instant::now());
    let stick = equilibria.borrow().stick;
    let limit = if stick { SLIDE_FROM } else { STICK_BELOW };
    if (sliding_at(built, speed0) < limit) != stick {
        *stored += switch_sticking(plant, traj, equilibria, !stick).unwrap_or(0.0);
    }
    // Speed-driven, the drive speed is the ramped command (no state).
    let reaches = |t: f64| sliding_at(built, held.ramp(t) * held.speed_command) >= SLIDE_FROM;
    let t_slide = (equilibria.borrow().stick && !held.torque_driven)
        .then(|| first_time(t0, t_end, reaches))
        .flatten();
    if let Some(t) = t_slide {
        mesh_segments(traj, equilibria, plant, t, observe, budget)?;
        *stored += switch_sticking(plant, traj, equilibria, false).unwrap_or(0.0);
    }
    mesh_segments(traj, equilibria, plant, t_end, observe, budget)
}

/// The quasi-static level's sliding sides switched to `stick` at the trajectory's time
/// ([`QuasiStatic::set_sticking`]); returns the change of stored energy, None (nothing
/// changed) where no equilibrium is found in the new mode.
fn switch_sticking(
    (built, start, _, held): (&Built, f64, &Scale, &Held),
    traj: &mut Trajectory,
    equilibria: &RefCell<Equilibria>,
    stick: bool,
) -> Option<f64> {
    let q = QuasiStatic {
        train: roller_view(built, start, held),
        equilibria,
    };
    let t = traj.time();
    let stored = |y: &[f64]| {
        let (full, train) = q.shown(t, y);
        train.outputs(t, &full, None).stored_energy
    };
    let before = stored(traj.state());
    if !q.set_sticking(t, traj.state_mut(), stick) {
        return None;
    }
    Some(stored(traj.state()) - before)
}

/// The dynamic models' state `y` as the quasi-static level's at the same instant: the
/// rollers' positions become their references (no displacement), every creep s its anchor
/// -s (so that s = g(0) - anchor holds on).
fn enter_quasi_static(train: &RollerTrain, y: &mut [f64]) {
    for (i, st) in train.stages.iter().enumerate() {
        for j in 0..st.simulated {
            let o = train.roller_offset(i, j);
            for k in [roller::SCREW_CREEP, roller::NUT_CREEP] {
                y[o + k] = -y[o + k];
                y[o + k + 1] = -y[o + k + 1];
            }
        }
    }
}

/// The lumped drive train of `built` over a step with the held inputs.
fn drive_view<'a>(built: &'a Built, start_time: f64, held: &Held) -> DriveTrain<'a> {
    let a = &built.assembly;
    let mut d = DriveTrain {
        stages: a.stages.len(),
        lead: [0.0; MAX_STAGES],
        curve: [fallback(); MAX_STAGES],
        damping: [0.0; MAX_STAGES],
        mass: [0.0; MAX_STAGES],
        efficiency: [(1.0, 1.0); MAX_STAGES],
        loss_speed: [1.0; MAX_STAGES],
        errors: built.lumped_errors,
        roller_errors: [None; MAX_STAGES],
        member: [None; MAX_STAGES],
        engagement: [0, 1].map(|i| built.lumped_engagement[i].as_ref()),
        operating: [(0.0, 0.0, 0.0); MAX_STAGES],
        held: Held {
            start_time,
            ..*held
        },
        stops: a.stops,
    };
    let f = &a.laws.friction;
    d.efficiency = built.efficiencies(held.external_force);
    if a.stages.iter().any(|st| st.member.is_some()) {
        d.operating = built.operating_points(held.external_force);
    }
    for (i, st) in a.stages.iter().enumerate() {
        d.loss_speed[i] = TAU * f.static_velocity / st.lead;
        d.lead[i] = st.lead;
        d.curve[i] = &built.elastic[i].curve;
        d.damping[i] = held.stage_damping[i];
        d.mass[i] = st.moved_mass;
        if let Some(re) = &built.roller_errors[i] {
            d.roller_errors[i] = Some((re, pitch_lever(&built.elastic[i], held.external_force)));
        }
        d.member[i] = st.member;
    }
    d
}

/// The lever x_n - x_s of a roller's pitch deviation in the lumped model: the load centres
/// of the nut-side and screw-side threads from the roller centre at the held load \[m\].
fn pitch_lever(e: &StageElastic, external_force: f64) -> f64 {
    let (hs, hn) = e.halves(external_force);
    let centre = |h: &[(f64, f64); 2]| h.iter().map(|(w, xi)| w * xi).sum::<f64>();
    centre(&hn) - centre(&hs)
}

/// A breakpoint closer to the call's end than this share of the step size is not taken: the
/// call's last step straddles it near its own end, where the jump of the stiffness's second
/// derivative costs little, and no sliver of a step follows.
const BREAKPOINT_SLIVER: f64 = 0.1;

/// The quasi-static level (its `equilibria`; the plant built from `start` with the `held`
/// inputs, within its `scale`) from the trajectory's time to exactly `t_end`: DOPRI5 in
/// segments that end where a simulated roller's mesh phase reaches a breakpoint of its mesh stiffness,
/// the edges and middles of the single/double pair transitions
/// ([`QuasiStatic::next_mesh_breakpoint`], predicted from the state at each segment's start).
/// The stiffness is C1 at the edges, its second derivative jumps: a step across an edge fails
/// its error test far more often than one that ends on it (physics.md, Quasi-static roller
/// level, with the counts). The step size carries across the segment ends (a call's clipped
/// last step keeps its proposal), and so does DOPRI5's first same as last stage (the
/// equations are the same within the call, the stiffness C1 at the breakpoints: no
/// evaluation is spent on a segment's start). The call's work and wall-clock limits bound
/// the whole call, as for one segment, counted from `budget` (the counters and the clock at
/// the call's start: a call that switches the sliding sides' mode runs this twice); the state
/// saved at a communication point
/// decides the segments that follow it (restored, a run continues bit for bit).
fn mesh_segments(
    traj: &mut Trajectory,
    equilibria: &RefCell<Equilibria>,
    (built, start, scale, held): (&Built, f64, &Scale, &Held),
    t_end: f64,
    observe: &mut dyn FnMut(f64, &[f64]),
    budget: (Counters, std::time::Instant),
) -> Result<(), StepFailure> {
    let (at_start, clock) = budget;
    let q = &QuasiStatic {
        train: roller_view(built, start, held),
        equilibria,
    };
    let sys = &bounded(built, scale, held, q, false);
    let settings = traj.settings();
    let mut first = true;
    while traj.time() < t_end {
        let (c, h) = traj.counters();
        let steps = (c.accepted - at_start.accepted) + (c.rejected - at_start.rejected);
        let rhs_evaluations = c.rhs_evaluations - at_start.rhs_evaluations;
        let elapsed = clock.elapsed().as_secs_f64();
        let cause = if steps >= settings.max_steps {
            Some(FailureCause::WorkLimit {
                steps,
                rhs_evaluations,
                limit: settings.max_steps,
                h,
            })
        } else if settings.max_wall_time > 0.0 && elapsed >= settings.max_wall_time {
            Some(FailureCause::WallTimeLimit {
                seconds: settings.max_wall_time,
                steps,
                rhs_evaluations,
                h,
            })
        } else {
            None
        };
        if let Some(cause) = cause {
            return Err(StepFailure {
                last_good_time: traj.time(),
                substeps_done: 0,
                cause,
            });
        }
        let t = traj.time();
        let at = q.next_mesh_breakpoint(t, traj.state(), t_end, h);
        // A breakpoint that does not move the time (a rate too slow to tell) is not taken.
        let t_next = if t_end - at < BREAKPOINT_SLIVER * h || at <= t {
            t_end
        } else {
            at
        };
        traj.set_settings(Settings {
            max_steps: settings.max_steps - steps,
            max_wall_time: if settings.max_wall_time > 0.0 {
                settings.max_wall_time - elapsed
            } else {
                settings.max_wall_time
            },
            ..settings
        });
        // The first segment evaluates its first stage (the inputs held from this call on);
        // the others continue the last with its final derivative.
        let r = if first {
            traj.advance(sys, t_next, observe)
        } else {
            traj.advance_continuing(sys, t_next, observe)
        };
        first = false;
        traj.set_settings(settings);
        r?;
    }
    Ok(())
}

/// `plant` of `built` with the run's physical scale checked on every step (scale.rs), the
/// rollers' slots too when `rollers`.
fn bounded<'a, P>(
    built: &'a Built,
    scale: &'a Scale,
    held: &Held,
    plant: &'a P,
    rollers: bool,
) -> Bounded<'a, P> {
    let a = &built.assembly;
    Bounded {
        plant,
        scale,
        held: *held,
        stages: a.stages.len(),
        lead: std::array::from_fn(|i| a.stages.get(i).map_or(0.0, |s| s.lead)),
        rollers: rollers.then_some((&built.rollers[..], &built.layout)),
    }
}

/// The roller-level drive train of `built` over a step with the held inputs.
fn roller_view<'a>(built: &'a Built, start_time: f64, held: &Held) -> RollerTrain<'a> {
    let a = &built.assembly;
    let mut curves = [(fallback(), fallback()); MAX_STAGES];
    let mut mass = [0.0; MAX_STAGES];
    let mut lead = [0.0; MAX_STAGES];
    let mut halves = [([(0.0, 0.0); 2], [(0.0, 0.0); 2]); MAX_STAGES];
    for (i, st) in a.stages.iter().enumerate() {
        let e = &built.elastic[i];
        curves[i] = (&e.screw_side, &e.nut_side);
        halves[i] = e.halves(held.external_force);
        mass[i] = st.moved_mass;
        lead[i] = st.lead;
    }
    RollerTrain {
        stages: &built.rollers,
        layout: built.layout,
        curves,
        halves,
        laws: a.laws,
        members: a.stages.len(),
        mass,
        lead,
        held: Held {
            start_time,
            ..*held
        },
        coupling: a.coupling,
        stops: a.stops,
        member_springs: std::array::from_fn(|i| a.stages.get(i).and_then(|st| st.member)),
        only: None,
        quasi: None,
        sticking: false,
    }
}
