//! What the three roller screw bindings share: a [`Model`] holds one FMU's values
//! (parameters, inputs, outputs: the generated `Values`) and, once initialized, the physics
//! [`Simulation`] built from them. It is the only layer that reads the variable groups.
//!
//! Step order, written once (the physics' own order is in `physics::roller_screw::simulation`):
//! 1. parameters -> design: [`Model::validate`] checks every parameter with a message naming
//!    it; the parameters become a [`physics::roller_screw::simulation::Assembly`] (stage designs, layouts,
//!    leads, masses, laws, model and method enums parsed once) and integrator settings;
//! 2. inputs -> held inputs: drive command and causality, load, ramp, tunable damping;
//! 3. [`Simulation::step`] advances to exactly t + h;
//! 4. physics outputs -> variables ([`Model::update_outputs`]): drive, load, transmission
//!    error and its statistics, energy account, stage and roller forces and speeds, thread
//!    stiffness, shares, stresses and safety factors, with warnings when a limit is passed.
//!
//! Each FMU's own mechanism (the [`Mechanism`] impl of its `Values`) is in its binding file.

pub mod mechanisms;
pub use physics::roller_screw::{
    contact, drivetrain, elastic, gear, kinematics, ramp, rollers, threads,
};

use crate::generated::groups;
use crate::variables::{load_values, save_values, Causality, Store, Value};
use drivetrain::{Snapshot, MAX_STAGES};
use kinematics::RollerSpeeds;
use physics::ode::codec;
use physics::ode::trajectory::Method;
use physics::ode::{Settings, StepFailure};
use physics::roller_screw::envelope::{self, EndStops};
use physics::roller_screw::scale::Scale;
use physics::roller_screw::simulation::{
    Assembly, BuildError, ModelKind, Outputs, Simulation, StageRollerOutputs, StageSetup,
};
use rollers::ThreadSideForces;
use std::sync::Arc;

pub use crate::fmi::adapter::Note;
use crate::fmi::adapter::{Discard, FmuModel, SolverNames};

/// What a mechanism adds to the common drive train: its leads, roller kinematics and masses.
/// Implemented for the generated `Values` of each roller screw FMU in its binding file.
pub trait Mechanism: Store + Default + Clone + Send + 'static {
    /// Stages in series (1, or 2 for the two-stage PRSM).
    const STAGES: usize;
    fn drive(&self) -> &groups::Drive;
    fn drive_mut(&mut self) -> &mut groups::Drive;
    fn load(&self) -> &groups::Load;
    fn load_mut(&mut self) -> &mut groups::Load;
    fn ramp(&self) -> &groups::Ramp;
    fn ramp_mut(&mut self) -> &mut groups::Ramp;
    fn solver(&self) -> &groups::Solver;
    fn solver_mut(&mut self) -> &mut groups::Solver;
    fn transmission_mut(&mut self) -> &mut groups::Transmission;
    fn energy_mut(&mut self) -> &mut groups::Energy;
    fn material(&self) -> &groups::Material;
    fn strength(&self) -> &groups::Strength;
    fn strength_mut(&mut self) -> &mut groups::Strength;
    fn dynamics(&self) -> &groups::Dynamics;
    fn dynamics_mut(&mut self) -> &mut groups::Dynamics;
    fn stroke(&self) -> &groups::Stroke;
    fn stroke_mut(&mut self) -> &mut groups::Stroke;
    fn speed(&self) -> &groups::Speed;
    fn speed_mut(&mut self) -> &mut groups::Speed;
    fn rating_mut(&mut self) -> &mut groups::Rating;
    /// Stroke of stage i \[m\]: how far its translating member can travel relative to the
    /// member it runs on. Standard PRSM (the default): the nut with its rollers along the
    /// screw's threaded length, screwLength - nutLength.
    fn stage_stroke(&self, i: usize) -> f64 {
        let s = self.stage(i);
        s.screw_length - s.nut_length
    }
    /// Which lengths set the stroke of stage i, for messages.
    fn stroke_rule(&self) -> &'static str {
        "screwLength - nutLength"
    }
    /// Which members of stage i turn and translate, and the thread hands (roller level).
    fn roller_layout(&self, i: usize) -> RollerLayout;
    /// Per-roller outputs of stage i.
    fn roller_outputs(&mut self, i: usize) -> &mut groups::Roller;
    /// Per-roller parameters (manufacturing errors) and outputs of stage i.
    fn rollers(&self, i: usize) -> &groups::Roller;
    fn stage(&self, i: usize) -> &groups::Stage;
    fn stage_mut(&mut self, i: usize) -> &mut groups::Stage;
    /// Lead of stage i \[m\]: travel of its translating member per drive revolution.
    fn stage_lead(&self, i: usize) -> f64;
    /// Roller orbit and spin of stage i at the drive speed \[rad/s\].
    fn roller_speeds(&self, i: usize, drive_speed: f64) -> RollerSpeeds;
    /// Mass moved by stage i \[kg\].
    fn stage_mass(&self, i: usize) -> f64;
    /// Pitch diameter the mating gear should have (module x teeth): the nut's for ring gears,
    /// the screw's for the inverted PRSM's screw gears.
    fn mating_gear_pitch_diameter(&self, i: usize) -> f64;
    /// Mechanism-specific kinematic consistency notes (helix angles).
    fn kinematic_notes(&self, i: usize, notes: &mut Vec<Note>);
    /// The two-stage's compliant coupling of the secondary screw (roller level), if any.
    fn coupling(&self) -> Option<rollers::Coupling> {
        None
    }
    /// The coupling's bearing force and hexagon torque (two-stage outputs).
    fn coupling_outputs(&mut self, _bearing_force: f64, _hexagon_torque: f64) {}
    /// Outputs beyond the common ones (the two-stage intermediate member).
    fn write_members(&mut self, _out: &Outputs) {}
    /// The screw as a column: its segments from the fixed end (root-diameter tubes) and
    /// whether it is the two-stage stepped fixed-free column.
    fn column_segments(&self) -> (Vec<threads::Segment>, bool) {
        let s = self.stage(0);
        let root = s.screw_pitch_diameter - 2.0 * s.dedendum_ratio * s.pitch;
        (
            vec![threads::Segment::tube(root, s.screw_bore, s.screw_length)],
            false,
        )
    }
}

pub use physics::roller_screw::rollers::{roller_inertia, RollerLayout};

/// The physics design of a stage from its parameters.
/// A member's lead error: a tolerance class, when chosen, stands for its own parameters.
fn lead_error(
    class: i32,
    deviation: f64,
    amplitude: f64,
    order: i32,
    phase: f64,
) -> physics::roller_screw::design::LeadError {
    physics::roller_screw::design::LeadError::of_class(class, phase).unwrap_or(
        physics::roller_screw::design::LeadError {
            deviation,
            amplitude,
            order,
            phase,
        },
    )
}

/// The manufacturing errors of stage `s`'s rollers from their per-roller parameters (the
/// first rollerCount; validation holds the rest at zero).
pub fn roller_errors(
    s: &groups::Stage,
    r: &groups::Roller,
) -> Vec<physics::roller_screw::design::RollerError> {
    let n = (s.roller_count.max(0) as usize).min(r.roller_pitch_diameter_deviation.len());
    (0..n)
        .map(|k| physics::roller_screw::design::RollerError {
            pitch_diameter_deviation: r.roller_pitch_diameter_deviation[k],
            pitch_deviation: r.roller_pitch_deviation[k],
        })
        .collect()
}

/// The physics design of a stage from its parameters and its rollers' (errors).
pub fn stage_design_with_rollers(
    s: &groups::Stage,
    r: &groups::Roller,
) -> physics::roller_screw::design::StageDesign {
    physics::roller_screw::design::StageDesign {
        roller_errors: roller_errors(s, r),
        ..stage_design(s)
    }
}

/// The physics design of a stage from its parameters (perfect rollers: the per-roller
/// errors are added by [`stage_design_with_rollers`]).
pub fn stage_design(s: &groups::Stage) -> physics::roller_screw::design::StageDesign {
    physics::roller_screw::design::StageDesign {
        screw_pitch_diameter: s.screw_pitch_diameter,
        roller_pitch_diameter: s.roller_pitch_diameter,
        pitch: s.pitch,
        screw_starts: s.screw_starts,
        roller_starts: s.roller_starts,
        nut_starts: s.nut_starts,
        flank_angle: s.flank_angle,
        roller_count: s.roller_count,
        gear_module: s.gear_module,
        roller_gear_teeth: s.roller_gear_teeth,
        mating_gear_teeth: s.mating_gear_teeth,
        axial_damping: s.axial_damping,
        engaged_threads: s.engaged_threads,
        dedendum_ratio: s.dedendum_ratio,
        addendum_ratio: s.addendum_ratio,
        nut_outer_diameter: s.nut_outer_diameter,
        screw_bore: s.screw_bore,
        screw_length: s.screw_length,
        same_side_loading: s.same_side_loading,
        thread_relief: s.thread_relief,
        thread_relief_threads: s.thread_relief_threads,
        pitch_error: s.pitch_error,
        nut_thread_modification: s.nut_thread_modification.to_vec(),
        screw_thread_modification: s.screw_thread_modification.to_vec(),
        thread_clearance: s.thread_clearance,
        gear_face_width: s.gear_face_width,
        gear_pressure_angle: s.gear_pressure_angle,
        gear_backlash: s.gear_backlash,
        gear_tooth_stiffness: s.gear_tooth_stiffness,
        gear_damping: s.gear_damping,
        gear_impact_velocity: s.gear_impact_velocity,
        gear_accuracy_grade: s.gear_accuracy_grade,
        gear_impact_duration: s.gear_impact_duration,
        journal_diameter: s.journal_diameter,
        journal_clearance: s.journal_clearance,
        washer_clearance: s.washer_clearance,
        cage_mass: s.cage_mass,
        cage_inertia: s.cage_inertia,
        max_load: s.max_load,
        screw_lead_error: lead_error(
            s.lead_accuracy_class,
            s.screw_lead_deviation,
            s.screw_lead_error_amplitude,
            s.screw_lead_error_order,
            s.screw_lead_error_phase,
        ),
        nut_lead_error: lead_error(
            s.lead_accuracy_class,
            s.nut_lead_deviation,
            s.nut_lead_error_amplitude,
            s.nut_lead_error_order,
            s.nut_lead_error_phase,
        ),
        screw_runout: physics::roller_screw::design::RadialRunout {
            eccentricity: s.screw_runout,
            phase: s.screw_runout_phase,
        },
        nut_runout: physics::roller_screw::design::RadialRunout {
            eccentricity: s.nut_runout,
            phase: s.nut_runout_phase,
        },
        roller_errors: Vec::new(),
        discrete_engagement: s.discrete_engagement,
        roller_thread_length: s.roller_thread_length,
        thread_chamfer: s.thread_chamfer,
        max_phase_groups: s.max_phase_groups,
    }
}

/// The physics material from its parameters.
pub fn material(m: &groups::Material) -> physics::roller_screw::design::Material {
    physics::roller_screw::design::Material {
        density: m.density,
        youngs_modulus: m.youngs_modulus,
        poisson_ratio: m.poisson_ratio,
        yield_strength: m.yield_strength,
        buckling_a: m.buckling_a,
        buckling_b: m.buckling_b,
        proportional_slenderness: m.proportional_slenderness,
        allowable_pressure: m.allowable_pressure,
    }
}

/// Safety factors are capped here (no load gives no finite factor).
pub const SAFETY_CAP: f64 = 1e6;

/// Warnings raised once per crossing of a limit while running.
const WARN_STRENGTH: usize = 0;
const WARN_BUCKLING: usize = 1;
const WARN_CURVE: usize = 2;
/// Envelope warnings, raised once per run: end stop reached (backward, forward), critical
/// speed, speed factor, static load capacity passed.
const WARN_STOP_BACK: usize = 3;
const WARN_STOP_FORWARD: usize = 4;
const WARN_CRITICAL_SPEED: usize = 5;
const WARN_SPEED_FACTOR: usize = 6;
const WARN_STATIC_LOAD: usize = 7;
/// RK4's fixed step beyond its stability limit, raised once per run.
const WARN_RK4_STABILITY: usize = 8;
/// The fixed-step implicit method's Newton count not converging, raised once per run.
const WARN_FIXED_NEWTON: usize = 9;
const WARNINGS: usize = 10;

/// Share of the critical speed a turning screw may run at (catalogue practice: HIWIN and THK
/// permit 0.8 of the critical speed).
const PERMISSIBLE_SHARE: f64 = 0.8;

/// A roller screw FMU's model: its values (parameters, inputs, outputs) and, once
/// initialized, the physics simulation built from them.
#[derive(Clone, Debug)]
pub struct Model<V: Mechanism> {
    pub values: V,
    sim: Option<Simulation>,
    /// The bits of every parameter (causality parameter) when the simulation's plant was
    /// built (empty before initialization), shared by the model's clones: a state restored
    /// with exactly these parameters shares the plant instead of building it again.
    plant_parameters: Arc<Vec<u64>>,
    warned: [bool; WARNINGS],
    notes: Vec<Note>,
}

impl<V: Mechanism> Default for Model<V> {
    fn default() -> Self {
        Self {
            values: V::default(),
            sim: None,
            plant_parameters: Arc::new(Vec::new()),
            warned: [false; WARNINGS],
            notes: Vec::new(),
        }
    }
}

/// The prefix of stage i's variable names ("stage1." in the two-stage FMU, "" otherwise).
fn stage_prefix<V: Mechanism>(i: usize) -> String {
    if V::STAGES > 1 {
        format!("stage{}.", i + 1)
    } else {
        String::new()
    }
}

/// Err unless `x` is positive and finite. For a variable whose table declares `min="0"`
/// while 0 itself is refused (a size, a mass, a limit): the XML cannot express an exclusive
/// bound, so the table declares the bound and this the exclusion (negative values are already
/// refused by [`crate::variables::check_ranges`], with the table's message).
fn positive(name: &str, x: f64) -> Result<(), String> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(format!("{name} must be positive and finite, is {x}"))
    }
}

impl<V: Mechanism> Model<V> {
    pub fn new() -> Self {
        Self::default()
    }

    /// Current time \[s\] (0 before initialization).
    pub fn time(&self) -> f64 {
        self.sim.as_ref().map_or(0.0, |s| s.time())
    }

    /// The physics simulation (None before initialization).
    pub fn simulation(&self) -> Option<&Simulation> {
        self.sim.as_ref()
    }

    /// The elastic thread model of each stage (empty before initialization).
    pub fn elastic(&self) -> &[threads::StageElastic] {
        self.sim.as_ref().map_or(&[], |s| s.elastic())
    }

    /// Per-roller forces at the current time (roller level; empty otherwise).
    pub fn roller_forces(&self) -> &[Vec<rollers::RollerForces>] {
        self.sim.as_ref().map_or(&[], |s| s.roller_forces())
    }

    /// The roller-level stages (empty before initialization or with the lumped model).
    pub fn roller_stages(&self) -> &[rollers::Stage] {
        self.sim.as_ref().map_or(&[], |s| s.roller_stages())
    }

    /// Energy at the start, for the balance driveWork + loadWork = dissipated + stored - this.
    pub fn stored_at_start(&self) -> f64 {
        self.sim.as_ref().map_or(0.0, |s| s.stored_at_start())
    }

    /// Warnings raised since the last call (limits passed while running).
    pub fn take_notes(&mut self) -> Vec<Note> {
        std::mem::take(&mut self.notes)
    }

    /// Whether the roller-level model runs (dynamics.model 1 or 2).
    pub fn roller_level(&self) -> bool {
        self.values.dynamics().model != 0
    }

    /// Contact and friction laws from the Dynamics parameters.
    fn laws(v: &V) -> contact::Laws {
        let d = v.dynamics();
        contact::Laws {
            penalty: contact::Penalty {
                stiffness: d.contact_stiffness,
                damping: d.contact_damping,
                m1: d.stiffness_exponent,
                m2: d.damping_exponent,
                m3: d.penetration_exponent,
            },
            friction: contact::Friction {
                static_coefficient: d.static_friction,
                dynamic_coefficient: d.dynamic_friction,
                static_velocity: d.static_velocity,
                dynamic_velocity: d.dynamic_velocity,
            },
            creep_length: d.creep_length,
            creep_damping: d.creep_damping,
            rolling_length: d.rolling_length,
        }
    }

    /// The held inputs this model steps with (benchmarks: `Simulation::rhs_loop`).
    #[doc(hidden)]
    pub fn held_inputs(&self) -> drivetrain::Held {
        Self::held(&self.values)
    }

    /// The held inputs, drive causality and ramp over a communication step.
    fn held(v: &V) -> drivetrain::Held {
        let mut stage_damping = [0.0; MAX_STAGES];
        for (i, c) in stage_damping.iter_mut().enumerate().take(V::STAGES) {
            *c = v.stage(i).axial_damping;
        }
        drivetrain::Held {
            inertia: v.drive().inertia,
            torque_driven: v.drive().torque_driven,
            speed_command: v.drive().speed_command,
            torque_command: v.drive().torque_command,
            external_force: v.load().force,
            start_time: 0.0,
            ramp_duration: v.ramp().duration,
            stage_damping,
        }
    }

    /// The physics assembly from the (validated) parameters.
    fn assembly(v: &V) -> Assembly {
        let d = v.dynamics();
        Assembly {
            stages: (0..V::STAGES)
                .map(|i| StageSetup {
                    design: stage_design_with_rollers(v.stage(i), v.rollers(i)),
                    layout: v.roller_layout(i),
                    lead: v.stage_lead(i),
                    moved_mass: v.stage_mass(i),
                    member: Self::member_spring(v, i),
                })
                .collect(),
            material: material(v.material()),
            laws: Self::laws(v),
            mesh_transition: d.mesh_transition,
            model: model_of(d.model).unwrap_or(ModelKind::Lumped),
            coupling: v.coupling(),
            method: method_of(v.solver().method).unwrap_or(Method::Dopri5),
            stops: Self::stops(v),
        }
    }

    /// Start position of stage i in its own stroke coordinate \[m\]: stroke.startPosition for a
    /// single stage; the two-stage's stages start at the same fraction of their strokes.
    fn stage_start(v: &V, i: usize) -> f64 {
        v.stroke().start_position * v.stage_stroke(i) / Self::stroke_length(v)
    }

    /// The long member of stage i between its support and the engagement as an axial spring
    /// (physics member.rs; None: memberCompliance off): E A with A the screw's root section
    /// less its bore where the rollers travel with the nut (standard stages: the screw is the
    /// long member) or the nut body between its root and outer diameters (inverted: the
    /// nut is); the free length's zero at the support, in the stage travel from the start.
    fn member_spring(v: &V, i: usize) -> Option<physics::roller_screw::member::MemberSpring> {
        let s = v.stage(i);
        if !s.member_compliance {
            return None;
        }
        let hf = s.dedendum_ratio * s.pitch;
        let ring =
            |d_out: f64, d_in: f64| std::f64::consts::PI / 4.0 * (d_out * d_out - d_in * d_in);
        let area = if v.roller_layout(i).carrier_is_nut {
            ring(s.screw_pitch_diameter - 2.0 * hf, s.screw_bore)
        } else {
            ring(
                s.nut_outer_diameter,
                s.nut_pitch_diameter_value() + 2.0 * hf,
            )
        };
        let start = Self::stage_start(v, i);
        let m = v.material();
        // Engaged length plus a third of the free length at the start (member.rs).
        let engaged = s.engaged_threads.max(1) as f64 * s.pitch;
        let free = (start - s.member_support_position).abs();
        Some(physics::roller_screw::member::MemberSpring {
            axial_rigidity: m.youngs_modulus * area,
            origin: s.member_support_position - start,
            mass: m.density * area * (engaged + free / 3.0),
            damping: s.axial_damping,
        })
    }

    /// Usable stroke of the translating member \[m\]: the stages' strokes add (the two-stage
    /// push rod travels with both).
    fn stroke_length(v: &V) -> f64 {
        (0..V::STAGES).map(|i| v.stage_stroke(i)).sum()
    }

    /// The end stops in the coordinate of load.position (zero at the start position).
    fn stops(v: &V) -> EndStops {
        let st = v.stroke();
        EndStops {
            back: -st.start_position,
            forward: Self::stroke_length(v) - st.start_position,
            stiffness: st.stop_stiffness,
            damping: st.stop_damping,
        }
    }

    /// The integrator's step floor: solver.minStepSize at relative tolerances of 1e-6 and
    /// above, proportionally lower at tighter ones (the steps an error-controlled method
    /// takes across a kink of the equations, a contact closing, shrink with the tolerance:
    /// at 1e-10 the inverted FMU steps below 1e-11 s near t = 2 ms and goes on).
    fn step_floor(s: &groups::Solver) -> f64 {
        s.min_step_size * (s.relative_tolerance / 1e-6).min(1.0)
    }

    fn settings(v: &V) -> Settings {
        let s = v.solver();
        Settings {
            relative_tolerance: s.relative_tolerance,
            max_step: s.max_step,
            fixed_step: s.fixed_step,
            min_step: Self::step_floor(s),
            // The XML's min="1" holds it positive; a smaller value would stop every step.
            max_steps: s.max_steps_per_communication_step.max(1) as u64,
            max_wall_time: s.max_wall_time_per_communication_step,
        }
    }

    /// Calculated parameters from the parameters.
    pub fn update_calculated(&mut self) {
        let orders = physics::roller_screw::spectrum::orders(
            &stage_design(self.values.stage(0)),
            &self.values.roller_layout(0),
        );
        let t = self.values.transmission_mut();
        [
            _,
            t.orbit_order,
            t.roller_pass_order,
            t.spin_order,
            t.mesh_order,
            t.engagement_order,
        ] = orders;
        for i in 0..V::STAGES {
            let layout = self.values.roller_layout(i);
            let design = stage_design(self.values.stage(i));
            let [screw, nut] = [true, false].map(|side| {
                rollers::flank_pair(&design, &layout, side)
                    .contact(1.0)
                    .point[1]
                    .abs()
            });
            let s = self.values.stage_mut(i);
            (s.screw_contact_offset, s.nut_contact_offset) = (screw, nut);
            let lead = self.values.stage_lead(i);
            let s = self.values.stage_mut(i);
            s.nut_pitch_diameter =
                kinematics::nut_pitch_diameter(s.screw_pitch_diameter, s.roller_pitch_diameter);
            s.lead = lead;
            let density = self.values.material().density;
            let internal = layout.internal_gears;
            let s = self.values.stage_mut(i);
            let (mass, polar, _) = roller_inertia(&stage_design(s), density);
            s.roller_mass = mass;
            s.gear_natural_frequency = gear_natural_frequency(s, polar, internal);
            let grade = gear::GradeErrors::of(&stage_design(s), internal);
            let [fr, fm, ar, am] = [
                grade.roller.map(|t| t.single_pitch),
                grade.mating.map(|t| t.single_pitch),
                grade.roller.map(|t| t.profile),
                grade.mating.map(|t| t.profile),
            ]
            .map(|v| v.unwrap_or(0.0));
            s.roller_gear_single_pitch_deviation = fr;
            s.mating_gear_single_pitch_deviation = fm;
            s.roller_gear_profile_deviation = ar;
            s.mating_gear_profile_deviation = am;
            s.gear_impact_velocity_per_mesh_rate = grade.impact_velocity_per_mesh_rate;
            let design = stage_design(s);
            s.phase_groups = design.phase_groups() as i32;
            let window = design.engagement();
            s.mean_engaged_ridges = if window.on {
                window.mean()
            } else {
                s.engaged_threads as f64
            };
            s.engagement_fluctuation = if window.on && window.chamfer > 0.0 {
                window.fluctuation()
            } else {
                0.0
            };
        }
        let length = Self::stroke_length(&self.values);
        self.values.stroke_mut().length = length;
        let critical = self.critical_speed();
        let permissible = self.permissible_speed(critical);
        let sp = self.values.speed_mut();
        sp.critical_speed = critical;
        sp.permissible_speed = permissible;
    }

    /// First critical (whirling) speed of the screw(s) \[rad/s\]: each column segment (a screw
    /// at its root diameter and bore, over its length) as a beam on the supports of
    /// speed.supportFactor, the lowest.
    fn critical_speed(&self) -> f64 {
        let (segments, _) = self.values.column_segments();
        let m = self.values.material();
        let factor = self.values.speed().support_factor;
        segments
            .iter()
            .map(|seg| envelope::whirl_speed(factor, m.youngs_modulus, m.density, *seg))
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether the screw of every stage turns (the whirl limit applies to a turning screw:
    /// the inverted PRSM's screw translates without turning).
    fn screw_turns(&self) -> bool {
        (0..V::STAGES).all(|i| {
            !matches!(
                self.values.roller_layout(i).screw.rotation,
                rollers::Rotation::Fixed
            )
        })
    }

    /// Permissible drive speed \[rad/s\]: 0.8 of the critical speed for a turning screw
    /// (catalogue practice: HIWIN, Ballscrews technical information, n_p = 0.8 n_k with
    /// n_k = 2.71e8 f_n d_r / l^2 rpm; THK, Ball Screw general catalog, the same 0.8) and the
    /// speed-factor limit over the largest screw pitch diameter, the lower.
    fn permissible_speed(&self, critical: f64) -> f64 {
        let d0 = (0..V::STAGES)
            .map(|i| self.values.stage(i).screw_pitch_diameter)
            .fold(0.0, f64::max);
        let by_factor = self.values.speed().speed_factor_limit / d0;
        if self.screw_turns() {
            (PERMISSIBLE_SHARE * critical).min(by_factor)
        } else {
            by_factor
        }
    }

    /// The ratings (calculated from the thread model): static capacity under the load
    /// distribution, basic static and dynamic ratings, and the truncated-contact check.
    fn write_ratings(&mut self, sim: &Simulation) {
        let r = self.values.rating_mut();
        let low = |f: &dyn Fn(&envelope::StageRating) -> f64| {
            sim.ratings().iter().map(f).fold(f64::INFINITY, f64::min)
        };
        r.static_load = low(&|x| x.static_capacity);
        r.basic_static_load = low(&|x| x.basic_static);
        r.truncation_load = low(&|x| x.truncation_load);
        r.truncated = sim.ratings().iter().any(|x| x.truncated());
        r.dynamic_load = envelope::combine_ratings(sim.dynamic_rating());
    }

    /// The warnings of the ratings' truncated-contact check, one per truncated stage.
    fn truncation_notes(&self, sim: &Simulation, notes: &mut Vec<Note>) {
        for (i, x) in sim.ratings().iter().enumerate() {
            if x.truncated() {
                let p = stage_prefix::<V>(i);
                let axis = x.flank_semi_axis[0].max(x.flank_semi_axis[1]);
                notes.push(Note::Warning(format!(
                    "{p}the thread contact ellipse at the basic static rating ({:.4e} N) runs past the crest: its semi-axis along the flank is {:.3} mm, the crest lies {:.3} mm from the pitch point (addendumRatio pitch / cos(flankAngle)); the contact is truncated from {:.4e} N ({:.2} of the rating) on, so rating.basicStaticLoad, rating.staticLoad and rating.dynamicLoad are not valid as standard ratings (rating.truncated)",
                    x.basic_static,
                    axis * 1e3,
                    x.crest_distance * 1e3,
                    x.truncation_load,
                    x.truncation_load / x.basic_static
                )));
            }
        }
    }

    /// Checks every parameter and input; Err names the first bad one: first that the Reals
    /// are finite, then the ranges the variable tables declare
    /// ([`crate::variables::check_ranges`]), then what the tables cannot say (bounds that are
    /// refused themselves, relations between variables, the geometry). Notes report
    /// questionable but legal designs.
    pub fn validate(&self) -> Result<Vec<Note>, String> {
        self.validate_globals()?;
        let mut notes = Vec::new();
        for i in 0..V::STAGES {
            self.validate_stage(i, &mut notes)?;
        }
        Ok(notes)
    }

    /// Every real parameter and input finite.
    fn validate_finite(&self) -> Result<(), String> {
        let (mut k, mut first) = (0, None);
        self.values.visit(|x, causality| {
            if let Value::Real(a) = x {
                if !a.is_finite() && causality != Causality::Output && first.is_none() {
                    first = Some(k);
                }
            }
            k += 1;
        });
        match first {
            Some(k) => {
                let info = &V::variables()[k];
                let x = self.values.real(info.vr).unwrap_or(f64::NAN);
                Err(format!("{} is not finite ({x})", info.name))
            }
            None => Ok(()),
        }
    }

    /// Every real parameter and input finite and within its declared range; drive, load,
    /// solver and contact laws. The codes of dynamics.model and solver.method are the
    /// tables' ranges (0 to 2, 0 to 5: [`model_of`], [`method_of`]).
    fn validate_globals(&self) -> Result<(), String> {
        let v = &self.values;
        self.validate_finite()?;
        crate::variables::check_ranges(v)?;
        positive("load.mass", v.load().mass)?;
        let d = v.dynamics();
        if d.dynamic_velocity <= d.static_velocity {
            return Err(format!(
                "dynamics.dynamicVelocity {} must exceed dynamics.staticVelocity {}",
                d.dynamic_velocity, d.static_velocity
            ));
        }
        if d.dynamic_friction > 0.0 && d.static_friction <= 0.0 {
            return Err("dynamics.staticFriction must be positive when dynamicFriction is".into());
        }
        if let Some(c) = v.coupling() {
            positive("intermediate.secondaryScrewMass", c.screw_mass)?;
            positive("intermediate.secondaryScrewInertia", c.screw_inertia)?;
        }
        let sv = v.solver();
        // min="0" is the table's; the bound above it is solver.maxStep, another variable
        // (both finite here).
        if sv.min_step_size >= sv.max_step {
            return Err(format!(
                "solver.minStepSize {} must lie in [0, solver.maxStep = {})",
                sv.min_step_size, sv.max_step
            ));
        }
        if v.drive().torque_driven {
            positive("drive.inertia (torque-driven)", v.drive().inertia)?;
        }
        // The quasi-static level with DOPRI5 only: the implicit methods' Newton iterations
        // meet the rollers' equilibrium at states far from the trajectory, where it need not
        // be the same one (measured: TR-BDF2 at 1e-4 off by 0.52 um in the TE on the inverted
        // default); RK4 has not been measured with it.
        if model_of(d.model).is_some_and(|m| m.quasi_static()) && sv.method != 0 {
            return Err(format!(
                "dynamics.model {} (the quasi-static roller level) runs with solver.method 0 \
                 (DOPRI5) only, is {}: the implicit methods meet the rollers' equilibrium away \
                 from the trajectory, where it need not be the same (see the documentation, \
                 Quasi-static roller level)",
                d.model, sv.method
            ));
        }
        self.validate_envelope()
    }

    /// Stroke, end stops, speed limits and the allowable pressure.
    fn validate_envelope(&self) -> Result<(), String> {
        let v = &self.values;
        for i in 0..V::STAGES {
            let stroke = v.stage_stroke(i);
            if stroke.is_nan() || stroke <= 0.0 {
                let p = stage_prefix::<V>(i);
                // The rule's variables by their names in this FMU (stage1.screwLength, ...).
                let rule = v
                    .stroke_rule()
                    .split(' ')
                    .map(|w| {
                        let name = w.trim_start_matches('(');
                        if name.starts_with(|c: char| c.is_ascii_lowercase()) {
                            format!("{}{p}{name}", &w[..w.len() - name.len()])
                        } else {
                            w.to_string()
                        }
                    })
                    .collect::<Vec<_>>()
                    .join(" ");
                return Err(format!(
                    "inconsistent geometry: {p}stroke {rule} = {stroke} m is not positive"
                ));
            }
        }
        let st = v.stroke();
        let length = Self::stroke_length(v);
        if !(st.start_position >= 0.0 && st.start_position <= length) {
            return Err(format!(
                "stroke.startPosition {} m lies outside the stroke 0 to {length} m",
                st.start_position
            ));
        }
        for i in 0..V::STAGES {
            let s = v.stage(i);
            let (support, stroke) = (s.member_support_position, v.stage_stroke(i));
            // The engagement never reaches the support: the spring E A / L stays finite.
            let outside = support <= -s.pitch || support >= stroke + s.pitch;
            if s.member_compliance && !(support.is_finite() && outside) {
                let p = stage_prefix::<V>(i);
                return Err(format!(
                    "{p}memberSupportPosition {support} m must lie at least one pitch ({} m) outside the stroke 0 to {stroke} m (or set {p}memberCompliance false)",
                    s.pitch
                ));
            }
        }
        positive("speed.speedFactorLimit", v.speed().speed_factor_limit)?;
        Ok(())
    }

    /// The parameters of stage i beyond their declared ranges (checked before, by
    /// [`crate::variables::check_ranges`]): positive sizes, consistent geometry; notes for
    /// designs that contradict the assembly conditions. The checks run in a fixed order (the
    /// first that fails names the error): sizes, manufacturing errors, gear accuracy,
    /// engagement, contacts and geometry.
    fn validate_stage(&self, i: usize, notes: &mut Vec<Note>) -> Result<(), String> {
        self.validate_stage_sizes(i)?;
        self.validate_stage_errors(i)?;
        self.validate_stage_gear_grade(i)?;
        self.validate_stage_engagement(i)?;
        self.validate_stage_contacts(i)?;
        self.validate_stage_geometry(i)?;
        self.stage_notes(i, notes);
        Ok(())
    }

    /// Stage i's sizes and masses: positive (each declared `min="0"` in the table, 0 itself
    /// refused: see [`positive`]).
    fn validate_stage_sizes(&self, i: usize) -> Result<(), String> {
        let v = &self.values;
        let s = v.stage(i);
        let p = stage_prefix::<V>(i);
        positive(&format!("{p}screwPitchDiameter"), s.screw_pitch_diameter)?;
        positive(&format!("{p}rollerPitchDiameter"), s.roller_pitch_diameter)?;
        positive(&format!("{p}pitch"), s.pitch)?;
        positive(&format!("{p}gearModule"), s.gear_module)?;
        positive(&format!("{p}maxLoad"), s.max_load)?;
        positive(&format!("{p}nutOuterDiameter"), s.nut_outer_diameter)?;
        positive(&format!("{p}screwLength"), s.screw_length)?;
        // The mass a stage moves is a parameter or, on the two-stage's compliant coupling,
        // intermediate.mass less intermediate.secondaryScrewMass: named by what sets it.
        let moved = if V::STAGES > 1 && i == 0 {
            "the mass stage1 moves (intermediate.mass, less intermediate.secondaryScrewMass at roller level)".to_string()
        } else {
            format!("{p}mass moved by this stage (load.mass)")
        };
        positive(&moved, v.stage_mass(i))?;
        positive(&format!("{p}gearFaceWidth"), s.gear_face_width)?;
        positive(&format!("{p}journalDiameter"), s.journal_diameter)?;
        positive(&format!("{p}cageMass"), s.cage_mass)?;
        positive(&format!("{p}cageInertia"), s.cage_inertia)?;
        Ok(())
    }

    /// Stage i's manufacturing errors (their ranges are the tables'): each roller's errors
    /// zero past rollerCount, the lead accuracy class one of ISO 3408-3's (a set the table's
    /// range 0 to 10 cannot express).
    fn validate_stage_errors(&self, i: usize) -> Result<(), String> {
        let v = &self.values;
        let s = v.stage(i);
        let p = stage_prefix::<V>(i);
        let r = v.rollers(i);
        let count = s.roller_count.max(0) as usize;
        for (name, values) in [
            (
                "pitchDiameterDeviation",
                &r.roller_pitch_diameter_deviation[..],
            ),
            ("pitchDeviation", &r.roller_pitch_deviation[..]),
        ] {
            for (k, &x) in values.iter().enumerate() {
                if k >= count && x != 0.0 {
                    return Err(format!(
                        "{p}roller[{}].{name} is {x}, but the stage has only rollerCount = {count} rollers: set it to 0 or raise rollerCount",
                        k + 1
                    ));
                }
            }
        }
        if s.lead_accuracy_class != 0
            && physics::roller_screw::design::iso3408_class(s.lead_accuracy_class).is_none()
        {
            return Err(format!(
                "{p}leadAccuracyClass {} is not an ISO 3408-3 class: 0 (the lead-error parameters as set), 1, 3, 5 (P) or 7, 9, 10 (T)",
                s.lead_accuracy_class
            ));
        }
        Ok(())
    }

    /// Stage i's gear accuracy grade (0, perfect gears, or an ISO 1328-1 grade 1 to 12: the
    /// table's range): gears within the standard's range, not set together with an impact
    /// velocity.
    fn validate_stage_gear_grade(&self, i: usize) -> Result<(), String> {
        let s = self.values.stage(i);
        let p = stage_prefix::<V>(i);
        if s.gear_accuracy_grade != 0 {
            for (what, teeth) in [
                ("roller gear", s.roller_gear_teeth),
                ("mating gear", s.mating_gear_teeth),
            ] {
                let d = s.gear_module * teeth as f64;
                if gear::iso1328_tolerances(s.gear_accuracy_grade, s.gear_module, d).is_none() {
                    return Err(format!(
                        "{p}gearAccuracyGrade {}: the {what} (module {} m, reference diameter {d} m) lies outside ISO 1328-1:1995 (module 0.5 to 70 mm, reference diameter 5 to 10000 mm); use grade 0 and gearImpactVelocity",
                        s.gear_accuracy_grade, s.gear_module
                    ));
                }
            }
            if s.gear_impact_velocity != 0.0 {
                return Err(format!(
                    "{p}gearImpactVelocity {} m/s is set together with {p}gearAccuracyGrade {}: the grade sets the meshing-impact velocity (gearImpactVelocityPerMeshRate); set one of them only",
                    s.gear_impact_velocity, s.gear_accuracy_grade
                ));
            }
        }
        Ok(())
    }

    /// Stage i's discrete engagement: the chamfer at most half the threaded length, at least
    /// one ridge fully engaged.
    fn validate_stage_engagement(&self, i: usize) -> Result<(), String> {
        let s = self.values.stage(i);
        let p = stage_prefix::<V>(i);
        if s.discrete_engagement {
            let w = stage_design(s).engagement();
            if !(s.thread_chamfer > 0.0 && 2.0 * s.thread_chamfer <= w.length) {
                return Err(format!(
                    "{p}threadChamfer {} m must be positive and at most half the roller's threaded length {} m (rollerThreadLength, or engagedThreads pitch when 0)",
                    s.thread_chamfer, w.length
                ));
            }
            if w.mean().is_nan() || w.mean() < 1.0 {
                return Err(format!(
                    "{p}rollerThreadLength {} m minus threadChamfer {} m is below one pitch {} m: no ridge would be fully engaged",
                    w.length, s.thread_chamfer, s.pitch
                ));
            }
        }
        Ok(())
    }

    /// Stage i's contacts: the gears' contact ratio, the journal inside the roller, the flank
    /// angle.
    fn validate_stage_contacts(&self, i: usize) -> Result<(), String> {
        let v = &self.values;
        let s = v.stage(i);
        let p = stage_prefix::<V>(i);
        let pair = gear::SyncGears {
            module: s.gear_module,
            roller_teeth: s.roller_gear_teeth,
            mating_teeth: s.mating_gear_teeth,
            pressure_angle: s.gear_pressure_angle,
            internal: v.roller_layout(i).internal_gears,
        };
        let eps = pair.contact_ratio();
        if !(eps.is_finite() && eps >= 1.0) {
            // NaN: a tip circle inside its base circle (an internal gear of few teeth at a
            // small pressure angle), where the involute does not exist.
            let why = if eps.is_nan() {
                "they have no contact ratio: a gear's tip circle lies inside its base circle, where it has no involute flank".to_string()
            } else {
                format!("they give a contact ratio of {eps}; below 1 the synchronizing gears cannot run")
            };
            return Err(format!(
                "inconsistent geometry: {p}rollerGearTeeth {} / {p}matingGearTeeth {} at {p}gearModule {} m and {p}gearPressureAngle {} rad: {why}",
                s.roller_gear_teeth, s.mating_gear_teeth, s.gear_module, s.gear_pressure_angle
            ));
        }
        if s.journal_diameter >= s.roller_pitch_diameter {
            return Err(format!(
                "inconsistent geometry: {p}journalDiameter {} m is not smaller than the roller pitch diameter {} m",
                s.journal_diameter, s.roller_pitch_diameter
            ));
        }
        // No thread, or one at right angles: the open interval behind the table's
        // [0.05, 1.45] (the XML cannot express exclusive bounds).
        if !(s.flank_angle > 0.0 && s.flank_angle < 1.5) {
            return Err(format!(
                "{p}flankAngle must lie in (0, 1.5) rad, is {}",
                s.flank_angle
            ));
        }
        Ok(())
    }

    /// The consistency of stage i's geometry (its counts, single-start rollers and the
    /// engaged threads within the model's arrays are the tables' ranges): a pitch below the
    /// roller diameter, rollers that fit on the orbit.
    fn validate_stage_geometry(&self, i: usize) -> Result<(), String> {
        let s = self.values.stage(i);
        let p = stage_prefix::<V>(i);
        if s.pitch >= s.roller_pitch_diameter {
            return Err(format!(
                "inconsistent geometry: {p}pitch {} m is not smaller than the roller pitch diameter {} m",
                s.pitch, s.roller_pitch_diameter
            ));
        }
        if !kinematics::rollers_fit(
            s.roller_count,
            s.screw_pitch_diameter,
            s.roller_pitch_diameter,
            s.gear_module,
        ) {
            return Err(format!(
                "inconsistent geometry: {p}rollerCount {} rollers do not fit on the orbit of diameter {} m ({p}screwPitchDiameter + {p}rollerPitchDiameter; roller gear tip circles of diameter {} m, with {p}gearModule, overlap)",
                s.roller_count,
                s.screw_pitch_diameter + s.roller_pitch_diameter,
                s.roller_pitch_diameter + 2.0 * s.gear_module
            ));
        }
        Ok(())
    }

    /// Notes for a legal design that contradicts the assembly conditions.
    fn stage_notes(&self, i: usize, notes: &mut Vec<Note>) {
        let v = &self.values;
        let s = v.stage(i);
        let p = stage_prefix::<V>(i);
        let roller_gear = s.gear_module * s.roller_gear_teeth as f64;
        if (roller_gear / s.roller_pitch_diameter - 1.0).abs() > 0.01 {
            notes.push(Note::Warning(format!(
                "{p}roller gear pitch diameter {roller_gear} m (module x teeth) differs from the roller thread pitch diameter {} m by more than 1 %: the rollers would migrate axially (Jones and Velinsky 2012)",
                s.roller_pitch_diameter
            )));
        }
        let mate = s.gear_module * s.mating_gear_teeth as f64;
        let mate_thread = v.mating_gear_pitch_diameter(i);
        if (mate / mate_thread - 1.0).abs() > 0.01 {
            notes.push(Note::Warning(format!(
                "{p}mating gear pitch diameter {mate} m (module x teeth) differs from the thread pitch diameter {mate_thread} m it should match by more than 1 %"
            )));
        }
        if s.mating_gear_teeth % s.roller_count != 0 {
            notes.push(Note::Info(format!(
                "{p}{} rollers cannot be equally spaced on a gear of {} teeth with identical rollers",
                s.roller_count, s.mating_gear_teeth
            )));
        }
        v.kinematic_notes(i, notes);
    }

    /// A load that aids the commanded travel (positive load.force with a forward command):
    /// said once, since a resisting load is negative and +50 kN meant as 50 kN resisting is
    /// an easy slip. The travel's direction is the command's sign (forward, +x, at a positive
    /// drive speed or torque).
    fn assisting_load_note(&self, notes: &mut Vec<Note>) {
        let (d, force) = (self.values.drive(), self.values.load().force);
        let command = if d.torque_driven {
            d.torque_command
        } else {
            d.speed_command
        };
        if force * command > 0.0 {
            let what = if d.torque_driven {
                "drive.torqueCommand"
            } else {
                "drive.speedCommand"
            };
            notes.push(Note::Info(format!(
                "load.force = {force} N aids the travel {what} = {command} commands (a resisting load is negative): the load back-drives the screw and the drive brakes it; if a resisting load was meant, give load.force = {} N",
                -force
            )));
        }
    }

    /// Sets the state for a start at `start_time`: drive angle zero, static equilibrium under
    /// the (ramped) load, then the outputs. Call after the parameters are final.
    pub fn initialize(&mut self, start_time: f64) -> Result<Vec<Note>, String> {
        let mut notes = self.validate()?;
        let mut sim = Simulation::new(Self::assembly(&self.values), Self::settings(&self.values))
            .map_err(|e| build_message(&e))?;
        self.write_column();
        self.write_ratings(&sim);
        self.truncation_notes(&sim, &mut notes);
        self.assisting_load_note(&mut notes);
        self.warned = [false; WARNINGS];
        self.notes.clear();
        self.update_calculated();
        let held = Self::held(&self.values);
        sim.set_scale(self.scale(&sim));
        sim.initialize(&held, start_time);
        self.rk4_stable(&sim, &held, start_time)?;
        self.sim = Some(sim);
        self.plant_parameters = Arc::new(Self::parameter_bits(&self.values));
        self.update_outputs();
        Ok(notes)
    }

    /// The bounds no physical run of this assembly passes (physics scale.rs), checked on
    /// every step: the stroke with its own length as a margin at each end, each stage's
    /// deflection within two leads plus twice its lead, pitch and radial errors plus twice the
    /// member's stretch under the load at material.pressureLimit, the rollers' float within a
    /// pitch plus twice their radial errors and clearances, the speeds within ten times the
    /// critical speed or the command.
    fn scale(&self, sim: &Simulation) -> Scale {
        let a = sim.assembly();
        let m = self.values.material();
        let stops = a.stops;
        let leads: f64 = a.stages.iter().map(|s| s.lead).sum();
        let stroke = (stops.forward - stops.back).abs().max(leads);
        // Hertz point contact: the peak pressure grows as F^(1/3) (Johnson, Contact
        // Mechanics, 4.2), so the load at the pressure limit is the static capacity (at the
        // allowable pressure) times (p_limit / p_allowable)^3.
        let pressure = (m.pressure_limit / m.allowable_pressure).powi(3);
        let mut scale = Scale {
            position: (stops.back - stroke, stops.forward + stroke),
            critical_speed: self.critical_speed(),
            tilt: physics::roller_screw::scale::MAX_TILT,
            ..Scale::default()
        };
        for (i, st) in a.stages.iter().enumerate() {
            let d = &st.design;
            let reach = d.screw_length + 3.0 * stroke;
            let lead_errors: f64 = [d.screw_lead_error, d.nut_lead_error]
                .iter()
                .map(|e| e.amplitude.abs() + e.deviation.abs() * reach)
                .sum();
            let rollers = d.roller_errors.iter().fold(0.0f64, |m, r| {
                m.max(r.pitch_deviation.abs() + r.pitch_diameter_deviation.abs())
            });
            let radial = d.screw_runout.eccentricity.abs()
                + d.nut_runout.eccentricity.abs()
                + rollers
                + d.journal_clearance
                + d.washer_clearance;
            // A radial error moves the flank contact axially by up to tan of the flank angle.
            let axial = lead_errors
                + d.pitch_error.abs() * d.engaged_threads.max(1) as f64
                + d.thread_clearance
                + d.thread_relief
                + radial * d.flank_angle.tan().abs().max(1.0);
            let stretch = st.member.map_or(0.0, |mem| {
                let capacity = sim.static_capacity().get(i).copied().unwrap_or(0.0);
                capacity * pressure * (mem.origin.abs() + reach) / mem.axial_rigidity
            });
            scale.deflection[i] = 2.0 * (st.lead + axial + stretch);
            scale.float[i] = d.pitch + 2.0 * radial;
        }
        scale
    }

    /// RK4 (solver.method = 1): Err naming the largest stable step when solver.fixedStep is
    /// beyond RK4's stability limit for the chosen model at the start, at the start state or
    /// at the static equilibrium under the full load (the threads stiffen over the ramp):
    /// refused rather than changed, so that a run never integrates with a step other than
    /// the one set, and refused rather than warned, since such a run diverges.
    fn rk4_stable(
        &self,
        sim: &Simulation,
        held: &drivetrain::Held,
        start_time: f64,
    ) -> Result<(), String> {
        if method_of(self.values.solver().method) != Some(Method::Rk4) {
            return Ok(());
        }
        let h = self.values.solver().fixed_step;
        const ITERATIONS: u32 = 200;
        let at_start = sim.fastest_mode(held, ITERATIONS);
        let loaded = drivetrain::Held {
            ramp_duration: 0.0,
            ..*held
        };
        let mut full = sim.clone();
        full.initialize(&loaded, start_time);
        let at_load = full.fastest_mode(&loaded, ITERATIONS);
        let fastest = at_start.max(at_load);
        let limit = physics::ode::RK4_STABILITY;
        if h * fastest <= limit {
            return Ok(());
        }
        // Named to three digits, rounded down: the step named is itself stable.
        let stable = limit / fastest;
        let unit = 10f64.powf(stable.log10().floor() - 2.0);
        let stable = (stable / unit).floor() * unit;
        Err(format!(
            "solver.fixedStep = {h} s is beyond the fixed-step Runge-Kutta 4's stability limit for dynamics.model {}: the fastest mode of the equations has |lambda| = {at_start:.4e} 1/s at the start and {at_load:.4e} 1/s at the static equilibrium under the full load, h |lambda| = {:.3} > {limit}; the largest stable step is {:.3e} s. Set solver.fixedStep to at most that, or use solver.method = 5 (fixed-step implicit, no such limit) or 0 (adaptive)",
            self.values.dynamics().model,
            h * fastest,
            stable,
        ))
    }

    /// The screw column's buckling figures (calculated from the parameters).
    fn write_column(&mut self) {
        let (segments, stepped) = self.values.column_segments();
        let c = threads::column(
            &material(self.values.material()),
            self.values.strength().end_factor,
            &segments,
            stepped,
        );
        let st = self.values.strength_mut();
        st.slenderness = c.slenderness;
        st.length_factor_ratio = c.length_factor_ratio;
        st.critical_load = c.critical_load;
    }

    fn warn_once(&mut self, which: usize, active: bool, text: impl FnOnce() -> String) {
        if active && !self.warned[which] {
            self.notes.push(Note::Warning(text()));
        }
        self.warned[which] = active;
    }

    /// Advances from the current time to exactly `t_end` with the inputs held.
    /// On failure the state is the last good one and the time is where it was reached.
    pub fn step(&mut self, t_end: f64) -> Result<(), StepError> {
        let held = Self::held(&self.values);
        // Past material.pressureLimit the flanks deform plastically and the elastic contact
        // law no longer holds: a run that has got there (a drive pressing the member into an
        // end stop, say) is not continued.
        let limit = self.values.material().pressure_limit;
        for i in 0..V::STAGES {
            let st = self.values.stage(i);
            if st.max_contact_pressure > limit {
                return Err(StepError::BeyondContactLaw {
                    time: self.time(),
                    load: st.thread_axial_force.abs(),
                    pressure: st.max_contact_pressure,
                    limit,
                });
            }
        }
        let Some(sim) = self.sim.as_mut() else {
            return Ok(());
        };
        sim.set_settings(Self::settings(&self.values));
        let t0 = sim.time();
        let (lost, was_quasi) = (sim.equilibrium_failures(), sim.quasi_static_active());
        let result = sim.step(&held, t_end);
        if was_quasi && result.is_ok() && sim.equilibrium_failures() > lost {
            let model = self.values.dynamics().model - 2;
            self.notes.push(Note::Info(format!(
                "t = {t0} s: the quasi-static level (dynamics.model {}) found no roller equilibrium within this communication step; the dynamic equations of dynamics.model {model} took the rollers from the last good state to its end (the level takes them again where it holds)",
                model + 2,
            )));
        }
        let margin = sim.rk4_stability();
        let unconverged = sim.fixed_step_unconverged();
        if margin > physics::ode::RK4_STABILITY {
            let h = self.values.solver().fixed_step;
            self.warn_latched(WARN_RK4_STABILITY, true, || {
                format!(
                    "t = {t0} s: solver.fixedStep = {h} s is beyond the fixed-step Runge-Kutta 4's stability limit here: the fastest mode of the equations (|lambda| = {:.4e} 1/s, estimated at the step's start) gives h |lambda| = {margin:.3} > {} (limit about {:.3e} s); the results may be wrong without turning non-finite. Use a smaller solver.fixedStep, or solver.method = 5 (fixed-step implicit, no such limit) or 2 (adaptive implicit)",
                    margin / h.min(t_end - t0),
                    physics::ode::RK4_STABILITY,
                    physics::ode::RK4_STABILITY * h.min(t_end - t0) / margin,
                )
            });
        }
        if unconverged >= 1.0 {
            let h = self.values.solver().fixed_step;
            self.warn_latched(WARN_FIXED_NEWTON, true, || {
                format!(
                    "t = {t0} s: the fixed-step implicit method's {} Newton iterations per stage do not converge at solver.fixedStep = {h} s (their last contraction rate is {unconverged:.3} in this communication step and at least 1 in the one before); the results may be wrong. Use a smaller solver.fixedStep or the adaptive solver.method = 2",
                    physics::ode::implicit::FIXED_NEWTON_ITERATIONS
                )
            });
        }
        self.update_outputs();
        result.map_err(StepError::Integrator)
    }

    /// The physical state at the current time in one line, from the inputs and the outputs
    /// (as last updated): load and drive, travel, and per stage the thread force against
    /// maxLoad, the largest flank contact pressure and the contact forces per roller.
    pub fn describe_state(&self) -> String {
        let v = &self.values;
        let (d, l) = (v.drive(), v.load());
        let drive = if d.torque_driven {
            format!(
                "torque-driven, drive.torqueCommand {:.4} N m",
                d.torque_command
            )
        } else {
            format!("drive.speedCommand {:.4} rad/s", d.speed_command)
        };
        let mut text = format!(
            "t = {} s: load.force {:.4} kN (ramp.factor {:.4}), {drive}, drive.speed {:.4} rad/s, drive.torque {:.4} N m, load.position {:.4} mm, load.velocity {:.4} m/s",
            self.time(),
            1e-3 * l.force,
            v.ramp().factor,
            d.speed,
            d.torque,
            1e3 * l.position,
            l.velocity,
        );
        for i in 0..V::STAGES {
            let s = v.stage(i);
            text += &format!(
                "; {p}threadAxialForce {:.4} kN ({p}maxLoad {:.4} kN), {p}maxContactPressure {:.4} GPa, contact force per roller {p}screwContactForce {:.4} kN, {p}nutContactForce {:.4} kN",
                1e-3 * s.thread_axial_force,
                1e-3 * s.max_load,
                1e-9 * s.max_contact_pressure,
                1e-3 * s.screw_contact_force,
                1e-3 * s.nut_contact_force,
                p = stage_prefix::<V>(i),
            );
        }
        text
    }

    /// Outputs from the state at the current time and the current inputs.
    pub fn update_outputs(&mut self) {
        let held = Self::held(&self.values);
        let Some(sim) = self.sim.as_mut() else {
            return;
        };
        let level = match (sim.quasi_static_active(), sim.quasi_static_sticking()) {
            (false, _) => 0,
            (true, false) => 1,
            (true, true) => 2,
        };
        let out = sim.outputs(&held);
        self.write_common(&out);
        self.values.solver_mut().quasi_static_level = level;
        self.write_stages(&out);
        self.values.write_members(&out);
        match &out.rollers {
            Some(stages) => self.write_roller_outputs(stages, out.coupling),
            None => self.write_lumped_roller_outputs(),
        }
        self.write_load_sharing(&out);
        self.values.energy_mut().efficiency = out.efficiency;
        self.write_strength(&out.snapshot);
        self.write_envelope(&out);
    }

    /// Remaining stroke, stop force, speed factor, cubic mean load and rating life, and the
    /// envelope's warnings (each once per run).
    fn write_envelope(&mut self, out: &Outputs) {
        let Some(sim) = self.sim.as_ref() else {
            return;
        };
        let n = V::STAGES;
        let stops = sim.stops();
        let (t, t0) = (sim.time(), sim.start_time());
        let capacity: Vec<f64> = sim.static_capacity().to_vec();
        let x = out.member_position[n - 1];
        let omega = out.snapshot.drive_speed;
        let d0 = (0..n)
            .map(|i| self.values.stage(i).screw_pitch_diameter)
            .fold(0.0, f64::max);
        let st = self.values.stroke_mut();
        st.remaining_forward = stops.forward - x;
        st.remaining_backward = x - stops.back;
        st.stop_force = out.stop.force;
        let (forward, backward) = (st.remaining_forward, st.remaining_backward);
        let speed_factor = omega.abs() * d0;
        self.values.speed_mut().speed_factor = speed_factor;
        let dynamic = self.values.rating_mut().dynamic_load;
        let mean = out.load.mean_load();
        let life = envelope::rating_life(dynamic, mean);
        let elapsed = t - t0;
        let rate = if elapsed > 0.0 {
            out.load.revolutions / elapsed
        } else {
            0.0
        };
        let r = self.values.rating_mut();
        r.mean_load = mean;
        r.life = life;
        r.life_time = if rate > 0.0 {
            (life / rate).min(envelope::LIFE_CAP)
        } else {
            envelope::LIFE_CAP
        };
        let mm = |x: f64| x * 1e3;
        for (k, which, end) in [
            (0, WARN_STOP_BACK, "backward"),
            (1, WARN_STOP_FORWARD, "forward"),
        ] {
            let hit = out.load.hit_time[k];
            let at = out.load.hit_position[k];
            self.warn_latched(which, !hit.is_nan(), || {
                format!(
                    "t = {t}: end stop reached at the {end} end of the stroke (at t = {hit} s, load.position {:.3} mm): remaining stroke forward {:.3} mm, backward {:.3} mm",
                    mm(at),
                    mm(forward),
                    mm(backward)
                )
            });
        }
        let critical = self.values.speed().critical_speed;
        let allowed = PERMISSIBLE_SHARE * critical;
        let whirl = self.screw_turns() && omega.abs() > allowed;
        self.warn_latched(WARN_CRITICAL_SPEED, whirl, || {
            format!(
                "t = {t}: drive speed {:.1} rpm exceeds 0.8 of the screw's critical (whirling) speed speed.criticalSpeed {:.1} rpm, the permissible speed of catalogue practice",
                omega.abs() * 60.0 / (2.0 * std::f64::consts::PI),
                critical * 60.0 / (2.0 * std::f64::consts::PI)
            )
        });
        let limit = self.values.speed().speed_factor_limit;
        let to_rpm_mm = 60.0 / (2.0 * std::f64::consts::PI) * 1e3;
        self.warn_latched(WARN_SPEED_FACTOR, speed_factor > limit, || {
            format!(
                "t = {t}: speed factor n d0 {:.0} rpm mm exceeds speed.speedFactorLimit {:.0} rpm mm",
                speed_factor * to_rpm_mm,
                limit * to_rpm_mm
            )
        });
        let over = (0..n).find(|&i| out.snapshot.thread_force[i].abs() > capacity[i]);
        if let Some(i) = over {
            let (f, c) = (out.snapshot.thread_force[i].abs(), capacity[i]);
            let p = stage_prefix::<V>(i);
            self.warn_latched(WARN_STATIC_LOAD, true, || {
                format!(
                    "t = {t}: {p}thread load {:.4e} N exceeds the static load capacity {c:.4e} N (the most heavily loaded thread contact passes material.allowablePressure)",
                    f
                )
            });
        }
    }

    fn warn_latched(&mut self, which: usize, active: bool, text: impl FnOnce() -> String) {
        if active && !self.warned[which] {
            self.notes.push(Note::Warning(text()));
            self.warned[which] = true;
        }
    }

    /// Drive, load, ramp, solver counters, transmission error and energy account.
    fn write_common(&mut self, out: &Outputs) {
        let (s, n) = (&out.snapshot, V::STAGES);
        let v = &mut self.values;
        v.drive_mut().angle = out.drive_angle;
        v.drive_mut().speed = s.drive_speed;
        v.drive_mut().torque = s.drive_torque;
        v.load_mut().position = out.member_position[n - 1];
        v.load_mut().velocity = out.member_velocity[n - 1];
        v.ramp_mut().factor = s.ramp;
        let sv = v.solver_mut();
        sv.step_count = out.counters.accepted.min(i32::MAX as u64) as i32;
        sv.rejected_steps = out.counters.rejected.min(i32::MAX as u64) as i32;
        sv.rhs_evaluations = out.counters.rhs_evaluations.min(i32::MAX as u64) as i32;
        sv.step_size = out.step_size;
        sv.jacobian_evaluations = out.linear_algebra.0.min(i32::MAX as u64) as i32;
        sv.factorizations = out.linear_algebra.1.min(i32::MAX as u64) as i32;
        let eq = &out.equilibrium;
        sv.equilibrium_solves = eq.solves.min(i32::MAX as u64) as i32;
        sv.equilibrium_iterations = eq.iterations.min(i32::MAX as u64) as i32;
        sv.equilibrium_jacobians = eq.jacobians.min(i32::MAX as u64) as i32;
        let t = v.transmission_mut();
        t.rigid_position = s.rigid_position;
        t.transmission_error = out.transmission_error;
        let te = out.te.unwrap_or_default();
        t.transmission_error_min = te.min;
        t.transmission_error_max = te.max;
        t.transmission_error_peak_to_peak = te.max - te.min;
        t.transmission_error_drift = te.detrend.drift;
        t.transmission_error_per300mm = te.detrend.slope * 0.3;
        t.transmission_error_dynamic_peak_to_peak = te.detrend.peak_to_peak;
        t.transmission_error_dynamic_rms = te.detrend.rms;
        t.transmission_error_mean = te.mean;
        [
            t.transmission_error_drive_order,
            t.transmission_error_orbit_order,
            t.transmission_error_roller_pass_order,
            t.transmission_error_spin_order,
            t.transmission_error_mesh_order,
            t.transmission_error_engagement_order,
        ] = te.orders;
        let e = v.energy_mut();
        e.drive_work = out.drive_work;
        e.load_work = out.load_work;
        e.dissipated = out.dissipated;
        e.stored = s.stored_energy;
        (e.forward_efficiency, e.back_driven_efficiency) = out.closed_form_efficiency;
    }

    /// Per stage: rigid roller speeds, thread force, deflection, equal-share contact force.
    fn write_stages(&mut self, out: &Outputs) {
        let s = &out.snapshot;
        let v = &mut self.values;
        for i in 0..V::STAGES {
            let speeds = v.roller_speeds(i, s.drive_speed);
            let st = v.stage_mut(i);
            st.roller_orbit_speed = speeds.orbit;
            st.roller_spin_speed = speeds.spin;
            st.thread_axial_force = s.thread_force[i];
            st.deflection = s.deflection[i];
            st.member_deflection = s.member_deflection[i];
            st.member_free_length = out.member_length[i];
            // Rigid (infinite) reported as 0, as the description says.
            let k = out.member_stiffness[i];
            st.member_stiffness = if k.is_finite() { k } else { 0.0 };
            // Normal load per roller and side from the axial load: Q = F_a / (n cos(beta)
            // cos(lambda)) (Hertz: axial component Q cos(beta) cos(lambda)); equal sharing.
            let lambda =
                kinematics::helix_angle(st.screw_starts, st.pitch, st.screw_pitch_diameter);
            st.thread_contact_force = s.thread_force[i].abs()
                / (st.roller_count.max(1) as f64 * st.flank_angle.cos() * lambda.cos());
        }
    }

    /// Load-sharing factor per stage and each roller's share (1 where all share equally;
    /// 0 for rollers the stage does not have).
    fn write_load_sharing(&mut self, out: &Outputs) {
        for i in 0..V::STAGES {
            let n = self.values.stage(i).roller_count.max(0) as usize;
            self.values.stage_mut(i).load_sharing_factor = out.load_sharing[i];
            let shares = &out.roller_shares[i];
            let r = self.values.roller_outputs(i);
            for (k, x) in r.roller_load_share.iter_mut().enumerate() {
                *x = if k >= n {
                    0.0
                } else {
                    shares.get(k).copied().unwrap_or(1.0)
                };
            }
        }
    }

    /// The lumped model has no roller forces: per-roller outputs zero, contact forces equal.
    fn write_lumped_roller_outputs(&mut self) {
        for i in 0..V::STAGES {
            let r = self.values.roller_outputs(i);
            for a in [
                &mut r.roller_screw_contact_force,
                &mut r.roller_nut_contact_force,
                &mut r.roller_orbit_speed,
                &mut r.roller_spin_speed,
                &mut r.roller_gear_transmission_error_left,
                &mut r.roller_gear_transmission_error_right,
            ] {
                a.iter_mut().for_each(|x| *x = 0.0);
            }
            let st = self.values.stage_mut(i);
            st.screw_contact_force = st.thread_contact_force;
            st.nut_contact_force = st.thread_contact_force;
            st.screw_friction_force = 0.0;
            st.nut_friction_force = 0.0;
            write_thread_side(st, true, &ThreadSideForces::default());
            write_thread_side(st, false, &ThreadSideForces::default());
            st.gear_force_left = 0.0;
            st.gear_force_right = 0.0;
            st.gear_transmission_error_left = 0.0;
            st.gear_transmission_error_right = 0.0;
            st.gear_transmission_error_rate_left = 0.0;
            st.gear_transmission_error_rate_right = 0.0;
            st.gear_mesh_phase = 0.0;
            st.gear_mesh_impact_velocity = 0.0;
            st.journal_force_left = 0.0;
            st.journal_force_right = 0.0;
            st.cage_speed = st.roller_orbit_speed;
        }
        self.values.coupling_outputs(0.0, 0.0);
    }

    /// Roller-level outputs: contact forces (mean and per roller), gear and journal forces,
    /// roller and cage speeds from the states.
    fn write_roller_outputs(&mut self, stages: &[StageRollerOutputs], coupling: (f64, f64)) {
        self.values.coupling_outputs(coupling.0, coupling.1);
        let Some(sim) = self.sim.as_ref() else {
            return;
        };
        for (i, o) in stages.iter().enumerate().take(V::STAGES) {
            let st = self.values.stage_mut(i);
            st.screw_contact_force = o.screw_contact;
            st.nut_contact_force = o.nut_contact;
            st.thread_contact_force = 0.5 * (o.screw_contact + o.nut_contact);
            st.screw_friction_force = o.screw_friction;
            st.nut_friction_force = o.nut_friction;
            write_thread_side(st, true, &o.screw);
            write_thread_side(st, false, &o.nut);
            st.gear_force_left = o.gear[0];
            st.gear_force_right = o.gear[1];
            // The first roller's mesh (not a mean; physics.md, Synchronizing gears).
            st.gear_transmission_error_left = o.mesh.transmission_error[0];
            st.gear_transmission_error_right = o.mesh.transmission_error[1];
            st.gear_transmission_error_rate_left = o.mesh.transmission_error_rate[0];
            st.gear_transmission_error_rate_right = o.mesh.transmission_error_rate[1];
            st.gear_mesh_phase = o.mesh.phase;
            st.journal_force_left = o.journal[0];
            st.journal_force_right = o.journal[1];
            (st.roller_orbit_speed, st.roller_spin_speed, st.cage_speed) =
                (o.orbit_speed, o.spin_speed, o.cage_speed);
            // The grade's v_m grows with the mesh rate z_R |spin relative to the carrier| / 2 pi
            // (physics.md, Gear accuracy); perfect gears use the fixed velocity.
            st.gear_mesh_impact_velocity = if st.gear_accuracy_grade != 0 {
                st.gear_impact_velocity_per_mesh_rate
                    * st.roller_gear_teeth as f64
                    * o.spin_speed.abs()
                    / std::f64::consts::TAU
            } else {
                st.gear_impact_velocity
            };
            let r = self.values.roller_outputs(i);
            for k in 0..r.roller_screw_contact_force.len() {
                let (fs, fnut, orbit, spin) = sim.roller(i, k);
                r.roller_screw_contact_force[k] = fs;
                r.roller_nut_contact_force[k] = fnut;
                r.roller_orbit_speed[k] = orbit;
                r.roller_spin_speed[k] = spin;
                let mesh = sim.roller_mesh(i, k);
                r.roller_gear_transmission_error_left[k] = mesh.transmission_error[0];
                r.roller_gear_transmission_error_right[k] = mesh.transmission_error[1];
            }
        }
    }

    /// Thread stiffness, shares, pressures and stresses at the current thread forces, safety
    /// factors, and the warnings of limits passed.
    fn write_strength(&mut self, s: &Snapshot) {
        let n = V::STAGES;
        let Some(sim) = self.sim.as_ref() else {
            return;
        };
        let elastic = sim.elastic();
        let mut min_strength = f64::INFINITY;
        let mut max_force = 0.0f64;
        let mut actuator_compliance = 0.0;
        for (i, el) in elastic.iter().enumerate().take(n) {
            let force = s.thread_force[i];
            let torque = self.values.stage_lead(i) * force / (2.0 * std::f64::consts::PI);
            let ts = el.state(force, s.deflection[i]);
            let (core, equivalent) = el.core_stresses(force, torque);
            let yield_strength = self.values.material().yield_strength;
            let st = self.values.stage_mut(i);
            let threads = (st.engaged_threads.max(0) as usize).min(st.nut_thread_share.len());
            el.shares(
                force,
                &mut st.nut_thread_share[..threads],
                &mut st.screw_thread_share[..threads],
            );
            st.axial_stiffness = ts.stiffness;
            // Secant: F / u(F) on the curve from no load (the tangent at no load itself).
            let u = el.curve.deflection_newton(force);
            st.axial_secant_stiffness = if u != 0.0 {
                force / u
            } else {
                el.curve.force(0.0).1
            };
            // Threads and member in series: 1 / k = 1 / k_threads + 1 / k_member.
            st.stage_stiffness = if st.member_stiffness > 0.0 {
                1.0 / (1.0 / ts.stiffness + 1.0 / st.member_stiffness)
            } else {
                ts.stiffness
            };
            actuator_compliance += 1.0 / st.stage_stiffness;
            st.max_contact_pressure = ts.max_contact_pressure;
            st.root_stress = ts.root_stress;
            st.core_stress = core;
            st.equivalent_stress = equivalent;
            st.strength_safety_factor = (yield_strength / equivalent).min(SAFETY_CAP);
            min_strength = min_strength.min(st.strength_safety_factor);
            max_force = max_force.max(force.abs());
        }
        // The stages in series.
        self.values.transmission_mut().actuator_stiffness = 1.0 / actuator_compliance;
        let over = (0..n).any(|i| s.thread_force[i].abs() > elastic[i].curve.max_force());
        let critical = self.values.strength().critical_load;
        let required = self.values.strength().required_safety_factor;
        let buckling = (critical / max_force).min(SAFETY_CAP);
        self.values.strength_mut().buckling_safety_factor = buckling;
        let t = self.time();
        self.warn_once(WARN_STRENGTH, min_strength < required, || {
            format!("t = {t}: strength safety factor {min_strength:.3} of the screw core is below the required {required}")
        });
        self.warn_once(WARN_BUCKLING, buckling < required, || {
            format!(
                "t = {t}: buckling safety factor {buckling:.3} (critical load {critical:.4e} N, load {max_force:.4e} N) is below the required {required}"
            )
        });
        self.warn_once(WARN_CURVE, over, || {
            format!("t = {t}: a stage load passes its maxLoad; the thread curve is extended with its last tangent stiffness")
        });
    }

    /// Appends the complete model state: every variable that differs from its start value
    /// (a bitmap over the table, then those values in table order; the others are the start
    /// values a new model has), the warnings, the simulation.
    pub fn save(&self, out: &mut Vec<u8>) {
        save_values(&self.values, out);
        codec::put(out, &(self.sim.is_some(), self.warned));
        if let Some(sim) = &self.sim {
            sim.save(out);
        }
    }

    /// Restores a state written by [`Model::save`]; on error `self` is unchanged. The plant
    /// is shared with `self`'s when the state's parameters are the ones it was built from
    /// ([`Model::restored`]).
    pub fn load(&mut self, bytes: &mut &[u8]) -> Result<(), String> {
        *self = self.restored(bytes)?;
        Ok(())
    }

    /// The bits of every parameter (causality parameter), in table order: what the built
    /// plant is a function of.
    fn parameter_bits(v: &V) -> Vec<u64> {
        let mut bits = Vec::with_capacity(V::variables().len());
        v.visit(|x, causality| {
            if causality == Causality::Parameter {
                bits.push(match x {
                    Value::Real(a) => a.to_bits(),
                    Value::Integer(i) => i as u32 as u64,
                    Value::Boolean(b) => b as u64,
                });
            }
        });
        bits
    }

    /// A model from a state written by [`Model::save`]. The elastic thread model and the
    /// roller parameters are a function of the parameters: when the state's parameters are
    /// bitwise those `self`'s plant was built from (and give an equal assembly), the new
    /// model shares `self`'s built plant; otherwise the plant is built from the restored
    /// parameters (milliseconds). Either way the restored parameters decide.
    pub fn restored(&self, bytes: &mut &[u8]) -> Result<Self, String> {
        let mut m = Self::new();
        load_values(&mut m.values, bytes)?;
        let (initialized, warned): (bool, [bool; WARNINGS]) = codec::take(bytes)?;
        m.warned = warned;
        if initialized {
            let invalid = |e: String| format!("restored parameters are invalid: {e}");
            let settings = Self::settings(&m.values);
            let same = self.sim.as_ref().filter(|s| {
                Self::parameter_bits(&m.values) == *self.plant_parameters
                    && *s.assembly() == Self::assembly(&m.values)
            });
            let mut sim = match same {
                Some(s) => {
                    // The parameters were validated when this plant was built from them;
                    // validation reads nothing else but that every Real is finite and every
                    // input within its declared range.
                    m.validate_finite().map_err(invalid)?;
                    crate::variables::check_ranges(&m.values).map_err(invalid)?;
                    m.plant_parameters = Arc::clone(&self.plant_parameters);
                    s.on_same_plant(settings)
                }
                None => {
                    m.validate().map_err(invalid)?;
                    m.plant_parameters = Arc::new(Self::parameter_bits(&m.values));
                    let mut sim = Simulation::new(Self::assembly(&m.values), settings)
                        .map_err(|e| build_message(&e))?;
                    sim.set_scale(m.scale(&sim));
                    sim
                }
            };
            sim.load(bytes)?;
            m.sim = Some(sim);
        }
        Ok(m)
    }
}

/// The integration method of the `solver.method` code (0 to 5).
pub fn method_of(code: i32) -> Option<Method> {
    match code {
        0 => Some(Method::Dopri5),
        1 => Some(Method::Rk4),
        2 => Some(Method::TrBdf2),
        3 => Some(Method::Esdirk3),
        4 => Some(Method::Esdirk4),
        5 => Some(Method::ImplicitFixed),
        _ => None,
    }
}

/// A simulation that cannot be built, in the FMU's terms: the stage's parameters by their
/// names (`stage1.dedendumRatio`, ... on the two-stage screw), the model by its parameter.
fn build_message(e: &BuildError) -> String {
    match e {
        BuildError::Stage {
            index,
            stages,
            error,
        } if *stages > 1 => thread_message(error, &format!("stage{}.", index + 1)),
        BuildError::Stage { error, .. } => thread_message(error, ""),
        BuildError::TooManyStates { dim } => format!(
            "the roller-level model needs {dim} states, more than the {} this build holds: use fewer rollers or dynamics.model = 1",
            physics::ode::MAX_DIM
        ),
    }
}

/// A thread model the physics refuses, in the FMU's terms: the stage parameter that sets the
/// quantity at fault (dedendumRatio for the tooth root, screwBore, nutOuterDiameter, maxLoad),
/// with the values; `p` the stage's prefix of the parameter names.
fn thread_message(e: &threads::ThreadError, p: &str) -> String {
    use threads::ThreadError as E;
    match e {
        E::ToothRootTooThick {
            dedendum_ratio,
            root,
            pitch,
        } => format!(
            "{p}dedendumRatio {dedendum_ratio} makes the tooth root {root:.3e} m (at {p}flankAngle) thicker than {p}pitch {pitch} m"
        ),
        E::BoreTooLarge {
            bore,
            root_diameter,
        } => format!(
            "{p}screwBore {bore} m is not smaller than the screw root diameter {root_diameter} m"
        ),
        E::NutTooThin {
            outer_diameter,
            root_diameter,
        } => format!(
            "{p}nutOuterDiameter {outer_diameter} m is not larger than the nut root diameter {root_diameter} m"
        ),
        E::MaxLoadNotPositive { max_load } => {
            format!("{p}maxLoad must be positive, is {max_load}")
        }
        // The load distribution's solve failing is the stage's thread design as a whole.
        E::LoadDistribution(cause) => format!(
            "the thread model of {p}pitch, {p}engagedThreads, {p}flankAngle and the diameters: {cause}"
        ),
    }
}

/// The model of the `dynamics.model` code (0 to 4).
pub fn model_of(code: i32) -> Option<ModelKind> {
    match code {
        0 => Some(ModelKind::Lumped),
        1 => Some(ModelKind::RepresentativeRoller),
        2 => Some(ModelKind::EveryRoller),
        3 => Some(ModelKind::QuasiStaticRepresentative),
        4 => Some(ModelKind::QuasiStaticEvery),
        _ => None,
    }
}

/// Why a roller screw's step failed: the integrator gave up, or the model was already past
/// the range of its contact law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepError {
    /// The integrator gave up (the state is the last good one).
    Integrator(StepFailure),
    /// The step was not started at `time` \[s\]: a stage's peak contact pressure `pressure`
    /// \[Pa\] (at thread load `load` \[N\]) already lay above `limit` \[Pa\]
    /// (material.pressureLimit), past which the elastic contact law does not hold.
    BeyondContactLaw {
        /// Time of the refused step's start \[s\].
        time: f64,
        /// Thread load of the stage \[N\].
        load: f64,
        /// Peak Hertz pressure on its flanks \[Pa\].
        pressure: f64,
        /// The limit \[Pa\].
        limit: f64,
    },
}

impl std::fmt::Display for StepError {
    /// A sentence without the parameter names (the discard adds them).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            StepError::Integrator(e) => write!(f, "{}", e.cause),
            StepError::BeyondContactLaw {
                load,
                pressure,
                limit,
                ..
            } => write!(
                f,
                "the step was not started: at a thread load of {:.1} kN the peak contact pressure {:.0} MPa lies above the limit {:.0} MPa, past which the flanks deform plastically and the elastic contact law does not hold",
                load * 1e-3,
                pressure * 1e-6,
                limit * 1e-6
            ),
        }
    }
}

impl<V: Mechanism> Model<V> {
    /// A failed step as the FMI layer reports it: the cause with the setting that sets its
    /// limit (the fixed-step profiles: their substep, the likely cause of a non-finite state).
    fn discard(&self, e: &StepError) -> Discard {
        match *e {
            StepError::Integrator(f) => {
                let solver = self.values.solver();
                let fixed = matches!(
                    method_of(solver.method),
                    Some(Method::Rk4 | Method::ImplicitFixed)
                );
                let names = SolverNames {
                    min_step: "solver.minStepSize, times relativeTolerance / 1e-6 below 1e-6",
                    max_steps: "solver.maxStepsPerCommunicationStep",
                    max_wall_time: "solver.maxWallTimePerCommunicationStep",
                    non_finite_hint: if fixed {
                        Some(format!(
                            "the fixed-step profile: solver.fixedStep = {} s may lie above the stability limit of the equations for RK4, which a warning names when it does (at roller level about 2e-6 s during the ramp), or beyond what the fixed-step implicit method's two Newton iterations follow (at roller level: use the adaptive solver.method = 2)",
                            solver.fixed_step
                        ))
                    } else if self.simulation().is_some_and(|s| s.quasi_static_active()) {
                        Some(format!(
                            "dynamics.model {}, the quasi-static roller level: the rollers' equilibrium was not found (it does not follow a drive at rest or nearly so, where the sliding side sticks, a load near zero or a reversal across the thread clearance); dynamics.model {} follows them",
                            self.values.dynamics().model,
                            self.values.dynamics().model - 2
                        ))
                    } else {
                        None
                    },
                };
                Discard::from_integrator(&f, &names)
            }
            StepError::BeyondContactLaw { time, .. } => Discard {
                last_good_time: time,
                accepted_steps: 0,
                cause: format!("{e} (material.pressureLimit)"),
            },
        }
    }
}

/// The FMI layer's view of a roller screw model.
impl<V: Mechanism> FmuModel for Model<V> {
    crate::fmi::adapter::table_access!(V);
    fn validate(&self) -> Result<Vec<Note>, String> {
        Model::validate(self)
    }
    fn initialize(&mut self, start_time: f64) -> Result<Vec<Note>, String> {
        Model::initialize(self, start_time)
    }
    fn step(&mut self, t_end: f64) -> Result<(), Discard> {
        Model::step(self, t_end).map_err(|e| self.discard(&e))
    }
    fn describe_state(&self) -> String {
        Model::describe_state(self)
    }
    fn time(&self) -> f64 {
        Model::time(self)
    }
    fn update_outputs(&mut self) {
        Model::update_outputs(self)
    }
    fn save(&self, out: &mut Vec<u8>) {
        Model::save(self, out)
    }
    fn load(&mut self, bytes: &mut &[u8]) -> Result<(), String> {
        Model::load(self, bytes)
    }
    fn restore(&self, bytes: &mut &[u8]) -> Result<Box<dyn FmuModel>, String> {
        Ok(Box::new(self.restored(bytes)?))
    }
    fn take_notes(&mut self) -> Vec<Note> {
        Model::take_notes(self)
    }
    fn clone_box(&self) -> Box<dyn FmuModel> {
        Box::new(self.clone())
    }
    fn fresh(&self) -> Box<dyn FmuModel> {
        Box::new(Model::<V>::new())
    }
}

#[cfg(test)]
mod error_tests;
#[cfg(test)]
mod quasi_static_tests;
#[cfg(test)]
mod scale_tests;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod validation_tests;

/// Seed 000's omega = sqrt(k_m (1/m_q + 1/m_n)) of a stage's roller gear mesh \[rad/s\]: the
/// mean mesh stiffness k_m = c' b eps_alpha (the single/double pair wave's mean), the roller
/// gear's equivalent mass m_q = I_r / r_b^2, the mating member not turning (1/m_n = 0).
fn gear_natural_frequency(s: &groups::Stage, roller_polar_inertia: f64, internal: bool) -> f64 {
    let pair = gear::SyncGears {
        module: s.gear_module,
        roller_teeth: s.roller_gear_teeth,
        mating_teeth: s.mating_gear_teeth,
        pressure_angle: s.gear_pressure_angle,
        internal,
    };
    let k_mean = s.gear_tooth_stiffness * s.gear_face_width * pair.contact_ratio();
    let base_radius =
        0.5 * s.gear_module * s.roller_gear_teeth as f64 * s.gear_pressure_angle.cos();
    let m_q = roller_polar_inertia / (base_radius * base_radius);
    (k_mean / m_q).sqrt()
}

/// One thread side's flank forces, friction components, spin moment and sliding speed.
fn write_thread_side(st: &mut groups::Stage, screw: bool, o: &ThreadSideForces) {
    let back = o.flanks[0].min(o.flanks[1]);
    let [radial, tangential, axial] = o.friction;
    if screw {
        st.screw_back_flank_force = back;
        st.screw_friction_radial = radial;
        st.screw_friction_tangential = tangential;
        st.screw_friction_axial = axial;
        st.screw_spin_moment = o.spin_moment;
        st.screw_sliding_speed = o.slip;
    } else {
        st.nut_back_flank_force = back;
        st.nut_friction_radial = radial;
        st.nut_friction_tangential = tangential;
        st.nut_friction_axial = axial;
        st.nut_spin_moment = o.spin_moment;
        st.nut_sliding_speed = o.slip;
    }
}
