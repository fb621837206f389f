//! The roller screw models, plain Rust with no FMI in sight: a [`Model`] holds its parameter,
//! input and output values (the generated `Values` of one FMU), its state, and advances with
//! [`Model::step`].
//!
//! Step order, written once:
//! 1. hold the inputs over the step, build the [`drivetrain::DriveTrain`] from the values
//!    (kinematics -> leads; geometry -> compliances; ramp);
//! 2. integrate the drive train from t to exactly t + h ([`crate::integrator::Rk4`]);
//! 3. compute the outputs at t + h from the state and the held inputs
//!    ([`Model::update_outputs`]): drive, load, transmission error, roller speeds, forces,
//!    energy account.

pub mod mechanisms;
pub use physics::{contact, drivetrain, elastic, gear, kinematics, ramp, rollers, threads};

use crate::generated::groups;
use physics::integrator::{Counters, Dopri5, Rk4, StepFailure, Tolerance, TrBdf2, MAX_DIM};
use crate::variables::{Causality, Store, VarType};
use drivetrain::{DriveTrain, Snapshot, MAX_STAGES};
use kinematics::RollerSpeeds;
use std::f64::consts::PI;

/// A message from parameter checks: information (logged under logEvents) or a warning.
#[derive(Clone, Debug, PartialEq)]
pub enum Note {
    Info(String),
    Warning(String),
}

/// What a mechanism adds to the common drive train: its leads, roller kinematics and masses.
/// Implemented for the generated `Values` of each FMU in [`mechanisms`].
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
    /// Which members of stage i turn and translate, and the thread hands (roller level).
    fn roller_layout(&self, i: usize) -> RollerLayout;
    /// Per-roller outputs of stage i.
    fn roller_outputs(&mut self, i: usize) -> &mut groups::Roller;
    fn stage(&self, i: usize) -> &groups::Stage;
    fn stage_mut(&mut self, i: usize) -> &mut groups::Stage;
    /// Lead of stage i [m]: travel of its translating member per drive revolution.
    fn stage_lead(&self, i: usize) -> f64;
    /// Roller orbit and spin of stage i at the drive speed [rad/s].
    fn roller_speeds(&self, i: usize, drive_speed: f64) -> RollerSpeeds;
    /// Mass moved by stage i [kg].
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
    fn write_members(&mut self, _y: &[f64]) {}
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

pub use physics::rollers::{roller_inertia, RollerLayout};

/// The physics design of a stage from its parameters.
pub fn stage_design(s: &groups::Stage) -> physics::design::StageDesign {
    physics::design::StageDesign {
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
        gear_impact_duration: s.gear_impact_duration,
        journal_diameter: s.journal_diameter,
        journal_clearance: s.journal_clearance,
        washer_clearance: s.washer_clearance,
        cage_mass: s.cage_mass,
        cage_inertia: s.cage_inertia,
        max_load: s.max_load,
    }
}

/// The physics material from its parameters.
pub fn material(m: &groups::Material) -> physics::design::Material {
    physics::design::Material {
        density: m.density,
        youngs_modulus: m.youngs_modulus,
        poisson_ratio: m.poisson_ratio,
        yield_strength: m.yield_strength,
        buckling_a: m.buckling_a,
        buckling_b: m.buckling_b,
        proportional_slenderness: m.proportional_slenderness,
    }
}

/// Safety factors are capped here (no load gives no finite factor).
pub const SAFETY_CAP: f64 = 1e6;

/// Warnings raised once per crossing of a limit while running.
const WARN_STRENGTH: usize = 0;
const WARN_BUCKLING: usize = 1;
const WARN_CURVE: usize = 2;

/// A roller screw model: values, state, integrator.
#[derive(Clone, Debug)]
pub struct Model<V: Mechanism> {
    pub values: V,
    y: [f64; MAX_DIM],
    time: f64,
    start_time: f64,
    stored_at_start: f64,
    steps: u64,
    rk: Rk4,
    dopri: Dopri5,
    implicit: TrBdf2,
    /// Elastic thread model of each stage, built at initialization from the parameters.
    elastic: Vec<threads::StageElastic>,
    /// Roller-level parameters of each stage and their per-roller forces (outputs).
    roller_stages: Vec<rollers::Stage>,
    roller_forces: Vec<Vec<rollers::RollerForces>>,
    /// Stands in for the thread curve before initialization.
    fallback: threads::SpringCurve,
    initialized: bool,
    warned: [bool; 3],
    notes: Vec<Note>,
    te: TeStats,
}

/// Transmission-error statistics over the communication points after the ramp.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct TeStats {
    count: u64,
    min: f64,
    max: f64,
    /// Integral of TE over the window [m s] and the window's length [s].
    integral: f64,
    span: f64,
    last_time: f64,
    last_value: f64,
    /// Drive and load work when the window opened [J].
    drive_work0: f64,
    load_work0: f64,
}

impl TeStats {
    fn add(&mut self, t: f64, te: f64, drive_work: f64, load_work: f64) {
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

    fn to_bytes(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.count.to_le_bytes());
        for x in [
            self.min,
            self.max,
            self.integral,
            self.span,
            self.last_time,
            self.last_value,
            self.drive_work0,
            self.load_work0,
        ] {
            out.extend_from_slice(&x.to_bits().to_le_bytes());
        }
    }

    fn from_bytes(bytes: &mut &[u8]) -> Result<TeStats, String> {
        let count = u64::from_le_bytes(take(bytes, 8)?.try_into().unwrap());
        let mut v = [0.0; 8];
        for x in v.iter_mut() {
            *x = take_f64(bytes)?;
        }
        if !v.iter().all(|x| x.is_finite()) {
            return Err("state holds non-finite statistics".into());
        }
        Ok(TeStats {
            count,
            min: v[0],
            max: v[1],
            integral: v[2],
            span: v[3],
            last_time: v[4],
            last_value: v[5],
            drive_work0: v[6],
            load_work0: v[7],
        })
    }
}

impl<V: Mechanism> Default for Model<V> {
    fn default() -> Self {
        Self {
            values: V::default(),
            y: [0.0; MAX_DIM],
            time: 0.0,
            start_time: 0.0,
            stored_at_start: 0.0,
            steps: 0,
            rk: Rk4::default(),
            dopri: Dopri5::default(),
            implicit: TrBdf2::default(),
            elastic: Vec::new(),
            roller_stages: Vec::new(),
            roller_forces: Vec::new(),
            fallback: threads::SpringCurve::linear(1e9),
            initialized: false,
            warned: [false; 3],
            notes: Vec::new(),
            te: TeStats::default(),
        }
    }
}

/// Err naming the first of `values` that is negative.
fn non_negative(prefix: &str, values: &[(&str, f64)]) -> Result<(), String> {
    match values.iter().find(|(_, x)| *x < 0.0) {
        Some((name, x)) => Err(format!("{prefix}{name} must not be negative, is {x}")),
        None => Ok(()),
    }
}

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

    pub fn time(&self) -> f64 {
        self.time
    }

    /// The elastic thread model of each stage (empty before initialization).
    pub fn elastic(&self) -> &[threads::StageElastic] {
        &self.elastic
    }

    /// Warnings raised since the last call (limits passed while running).
    pub fn take_notes(&mut self) -> Vec<Note> {
        std::mem::take(&mut self.notes)
    }

    /// Parameters to the drive train, inputs held.
    pub fn drive_train(&self) -> DriveTrain<'_> {
        Self::train(&self.values, &self.elastic, &self.fallback, self.start_time)
    }

    /// The drive train from disjoint parts of the model (so the state can be borrowed mutably).
    fn train<'a>(
        v: &'a V,
        elastic: &'a [threads::StageElastic],
        fallback: &'a threads::SpringCurve,
        start_time: f64,
    ) -> DriveTrain<'a> {
        let mut d = DriveTrain {
            stages: V::STAGES,
            lead: [0.0; MAX_STAGES],
            curve: [fallback; MAX_STAGES],
            damping: [0.0; MAX_STAGES],
            mass: [0.0; MAX_STAGES],
            held: Self::held(v, start_time),
        };
        for i in 0..V::STAGES {
            d.lead[i] = v.stage_lead(i);
            d.curve[i] = elastic.get(i).map(|e| &e.curve).unwrap_or(fallback);
            d.damping[i] = v.stage(i).axial_damping;
            d.mass[i] = v.stage_mass(i);
        }
        d
    }

    /// Whether the roller-level model runs (dynamics.model 1 or 2).
    pub fn roller_level(&self) -> bool {
        self.values.dynamics().model != 0
    }

    /// The roller-level stages (empty before initialization or with the lumped model).
    pub fn roller_stages(&self) -> &[rollers::Stage] {
        &self.roller_stages
    }

    /// Per-roller forces at the current time (roller level).
    pub fn roller_forces(&self) -> &[Vec<rollers::RollerForces>] {
        &self.roller_forces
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

    /// The roller-level drive train from disjoint parts of the model.
    fn roller_train<'a>(
        v: &'a V,
        stages: &'a [rollers::Stage],
        elastic: &'a [threads::StageElastic],
        fallback: &'a threads::SpringCurve,
        start_time: f64,
    ) -> rollers::RollerTrain<'a> {
        let mut curves = [(fallback, fallback); drivetrain::MAX_STAGES];
        let mut mass = [0.0; drivetrain::MAX_STAGES];
        let mut halves = [([(0.0, 0.0); 2], [(0.0, 0.0); 2]); drivetrain::MAX_STAGES];
        for i in 0..V::STAGES {
            if let Some(e) = elastic.get(i) {
                curves[i] = (&e.screw_side, &e.nut_side);
                // The thread stations and shares along the rollers follow the held load.
                halves[i] = e.halves(v.load().force);
            }
            mass[i] = v.stage_mass(i);
        }
        rollers::RollerTrain {
            stages,
            curves,
            halves,
            laws: Self::laws(v),
            members: V::STAGES,
            mass,
            held: Self::held(v, start_time),
            coupling: v.coupling(),
        }
    }

    /// The held inputs, drive causality and ramp over a communication step.
    fn held(v: &V, start_time: f64) -> drivetrain::Held {
        drivetrain::Held {
            inertia: v.drive().inertia,
            torque_driven: v.drive().torque_driven,
            speed_command: v.drive().speed_command,
            torque_command: v.drive().torque_command,
            external_force: v.load().force,
            start_time,
            ramp_duration: v.ramp().duration,
        }
    }

    /// Calculated parameters from the parameters.
    pub fn update_calculated(&mut self) {
        for i in 0..V::STAGES {
            let lead = self.values.stage_lead(i);
            let s = self.values.stage_mut(i);
            s.nut_pitch_diameter =
                kinematics::nut_pitch_diameter(s.screw_pitch_diameter, s.roller_pitch_diameter);
            s.lead = lead;
            let density = self.values.material().density;
            let s = self.values.stage_mut(i);
            s.roller_mass = roller_inertia(&stage_design(s), density).0;
        }
    }

    /// Checks every parameter and input; Err names the first bad one. Notes report
    /// questionable but legal designs.
    pub fn validate(&self) -> Result<Vec<Note>, String> {
        let v = &self.values;
        for info in V::variables() {
            if info.ty != VarType::Real || info.causality == Causality::Output {
                continue;
            }
            let x = v.real(info.vr).unwrap_or(f64::NAN);
            if !x.is_finite() {
                return Err(format!("{} is not finite ({x})", info.name));
            }
        }
        let mut notes = Vec::new();
        positive("load.mass", v.load().mass)?;
        let d = v.dynamics();
        if !(0..=2).contains(&d.model) {
            return Err(format!("dynamics.model must be 0, 1 or 2, is {}", d.model));
        }
        positive("dynamics.creepLength", d.creep_length)?;
        positive("dynamics.rollingLength", d.rolling_length)?;
        positive("dynamics.staticVelocity", d.static_velocity)?;
        positive("material.density", v.material().density)?;
        if d.dynamic_velocity <= d.static_velocity {
            return Err(format!(
                "dynamics.dynamicVelocity {} must exceed dynamics.staticVelocity {}",
                d.dynamic_velocity, d.static_velocity
            ));
        }
        non_negative(
            "dynamics.",
            &[
                ("contactStiffness", d.contact_stiffness),
                ("contactDamping", d.contact_damping),
                ("creepDamping", d.creep_damping),
                ("staticFriction", d.static_friction),
                ("dynamicFriction", d.dynamic_friction),
            ],
        )?;
        if d.dynamic_friction > 0.0 && d.static_friction <= 0.0 {
            return Err("dynamics.staticFriction must be positive when dynamicFriction is".into());
        }
        if let Some(c) = v.coupling() {
            positive("intermediate.secondaryScrewMass", c.screw_mass)?;
            positive("intermediate.secondaryScrewInertia", c.screw_inertia)?;
        }
        positive("solver.maxStep", v.solver().max_step)?;
        positive("solver.fixedStep", v.solver().fixed_step)?;
        if v.ramp().duration < 0.0 {
            return Err(format!(
                "ramp.duration must not be negative, is {}",
                v.ramp().duration
            ));
        }
        if v.drive().torque_driven {
            positive("drive.inertia (torque-driven)", v.drive().inertia)?;
        }
        for i in 0..V::STAGES {
            let s = v.stage(i);
            let p = if V::STAGES > 1 {
                format!("stage{}.", i + 1)
            } else {
                String::new()
            };
            positive(&format!("{p}screwPitchDiameter"), s.screw_pitch_diameter)?;
            positive(&format!("{p}rollerPitchDiameter"), s.roller_pitch_diameter)?;
            positive(&format!("{p}pitch"), s.pitch)?;
            positive(&format!("{p}gearModule"), s.gear_module)?;
            positive(&format!("{p}maxLoad"), s.max_load)?;
            positive(&format!("{p}nutOuterDiameter"), s.nut_outer_diameter)?;
            positive(&format!("{p}screwLength"), s.screw_length)?;
            positive(&format!("{p}mass moved by this stage"), v.stage_mass(i))?;
            positive(&format!("{p}gearFaceWidth"), s.gear_face_width)?;
            positive(&format!("{p}journalDiameter"), s.journal_diameter)?;
            positive(&format!("{p}cageMass"), s.cage_mass)?;
            positive(&format!("{p}cageInertia"), s.cage_inertia)?;
            positive(&format!("{p}gearImpactDuration"), s.gear_impact_duration)?;
            let pair = gear::GearPair {
                module: s.gear_module,
                roller_teeth: s.roller_gear_teeth,
                mating_teeth: s.mating_gear_teeth,
                pressure_angle: s.gear_pressure_angle,
                internal: v.roller_layout(i).internal_gears,
            };
            let eps = pair.contact_ratio();
            if !(eps.is_finite() && eps >= 1.0) {
                return Err(format!(
                    "inconsistent geometry: {p}gear teeth {} / {} at module {} m and pressure angle {} rad give a contact ratio of {eps}; below 1 the synchronizing gears cannot run",
                    s.roller_gear_teeth, s.mating_gear_teeth, s.gear_module, s.gear_pressure_angle
                ));
            }
            if s.journal_diameter >= s.roller_pitch_diameter {
                return Err(format!(
                    "inconsistent geometry: {p}journalDiameter {} m is not smaller than the roller pitch diameter {} m",
                    s.journal_diameter, s.roller_pitch_diameter
                ));
            }
            non_negative(
                &p,
                &[
                    ("gearBacklash", s.gear_backlash),
                    ("gearToothStiffness", s.gear_tooth_stiffness),
                    ("gearDamping", s.gear_damping),
                    ("journalClearance", s.journal_clearance),
                    ("washerClearance", s.washer_clearance),
                    ("gearImpactVelocity", s.gear_impact_velocity),
                    ("threadClearance", s.thread_clearance),
                ],
            )?;
            if s.axial_damping < 0.0 {
                return Err(format!(
                    "{p}axialDamping must not be negative, is {}",
                    s.axial_damping
                ));
            }
            if !(s.flank_angle > 0.0 && s.flank_angle < 1.5) {
                return Err(format!(
                    "{p}flankAngle must lie in (0, 1.5) rad, is {}",
                    s.flank_angle
                ));
            }
            for (name, n) in [
                ("screwStarts", s.screw_starts),
                ("nutStarts", s.nut_starts),
                ("rollerCount", s.roller_count),
                ("rollerGearTeeth", s.roller_gear_teeth),
                ("matingGearTeeth", s.mating_gear_teeth),
            ] {
                if n < 1 {
                    return Err(format!("{p}{name} must be at least 1, is {n}"));
                }
            }
            if s.engaged_threads as usize > s.nut_thread_share.len() {
                return Err(format!(
                    "{p}engagedThreads {} exceeds the model's {} threads",
                    s.engaged_threads,
                    s.nut_thread_share.len()
                ));
            }
            if s.roller_starts != 1 {
                return Err(format!("{p}rollerStarts must be 1, is {}", s.roller_starts));
            }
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
                    "inconsistent geometry: {} rollers do not fit on the orbit of diameter {} m (roller gear tip circles of diameter {} m overlap)",
                    s.roller_count,
                    s.screw_pitch_diameter + s.roller_pitch_diameter,
                    s.roller_pitch_diameter + 2.0 * s.gear_module
                ));
            }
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
            v.kinematic_notes(i, &mut notes);
        }
        Ok(notes)
    }

    /// Sets the state for a start at `start_time`: drive angle zero, static equilibrium under
    /// the (ramped) load, then the outputs. Call after the parameters are final.
    pub fn initialize(&mut self, start_time: f64) -> Result<Vec<Note>, String> {
        let notes = self.validate()?;
        self.build_elastic()?;
        self.start_time = start_time;
        self.time = start_time;
        self.steps = 0;
        self.dopri = Dopri5::default();
        self.implicit = TrBdf2::default();
        self.warned = [false; 3];
        self.te = TeStats::default();
        self.notes.clear();
        self.initialized = true;
        self.update_calculated();
        self.y = [0.0; MAX_DIM];
        self.roller_stages.clear();
        self.roller_forces.clear();
        if self.roller_level() {
            self.build_rollers()?;
            let d = Self::roller_train(
                &self.values,
                &self.roller_stages,
                &self.elastic,
                &self.fallback,
                self.start_time,
            );
            d.initial(start_time, &mut self.y);
            self.stored_at_start = d.snapshot(start_time, &self.y, None).stored_energy;
        } else {
            let d = Self::train(&self.values, &self.elastic, &self.fallback, self.start_time);
            d.equilibrium(start_time, 0.0, &mut self.y);
            self.stored_at_start = d.snapshot(start_time, &self.y).stored_energy;
        }
        self.update_outputs();
        Ok(notes)
    }

    /// Builds the roller-level stages (after the thread model) and checks the state fits.
    fn build_rollers(&mut self) -> Result<(), String> {
        let stages: Vec<rollers::Stage> = (0..V::STAGES)
            .map(|i| rollers::Stage::build(
                    &stage_design(self.values.stage(i)),
                    &self.values.roller_layout(i),
                    &self.elastic[i],
                    self.values.dynamics().model == 2,
                    self.values.material().density,
                    self.values.dynamics().mesh_transition,
                ))
            .collect();
        let dim = 5
            + 2 * V::STAGES
            + stages.iter().map(|s| s.dim()).sum::<usize>()
            + if self.values.coupling().is_some() {
                4
            } else {
                0
            };
        if dim > MAX_DIM {
            return Err(format!(
                "the roller-level model needs {dim} states, more than the {MAX_DIM} this build holds: use fewer rollers or dynamics.model = 1"
            ));
        }
        self.roller_forces = stages
            .iter()
            .map(|s| vec![rollers::RollerForces::default(); s.simulated])
            .collect();
        self.roller_stages = stages;
        Ok(())
    }

    /// Builds each stage's thread model and the column's buckling figures.
    fn build_elastic(&mut self) -> Result<(), String> {
        let mut el = Vec::with_capacity(V::STAGES);
        for i in 0..V::STAGES {
            let p = if V::STAGES > 1 {
                format!("stage{}: ", i + 1)
            } else {
                String::new()
            };
            el.push(
                threads::StageElastic::build(&stage_design(self.values.stage(i)), &material(self.values.material()))
                    .map_err(|e| format!("{p}{e}"))?,
            );
        }
        self.elastic = el;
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
        Ok(())
    }

    fn warn_once(&mut self, which: usize, active: bool, text: impl FnOnce() -> String) {
        if active && !self.warned[which] {
            self.notes.push(Note::Warning(text()));
        }
        self.warned[which] = active;
    }

    /// Advances from the current time to exactly `t_end` with the inputs held.
    /// On failure the state is the last good one and the time is where it was reached.
    pub fn step(&mut self, t_end: f64) -> Result<(), StepFailure> {
        // Time only moves forward (a NaN end time does nothing either).
        if t_end.partial_cmp(&self.time) != Some(std::cmp::Ordering::Greater) {
            return Ok(());
        }
        let solver = self.values.solver().clone();
        let tol = Tolerance {
            relative: solver.relative_tolerance,
            max_step: solver.max_step,
        };
        let (t0, y) = (self.time, &mut self.y);
        let (dopri, implicit, rk) = (&mut self.dopri, &mut self.implicit, &mut self.rk);
        let result = if self.values.dynamics().model != 0 {
            let d = Self::roller_train(
                &self.values,
                &self.roller_stages,
                &self.elastic,
                &self.fallback,
                self.start_time,
            );
            integrate(&d, solver, tol, dopri, implicit, rk, t0, t_end, y)
        } else {
            let d = Self::train(&self.values, &self.elastic, &self.fallback, self.start_time);
            integrate(&d, solver, tol, dopri, implicit, rk, t0, t_end, y)
        };
        match result {
            Ok(n) => {
                self.steps += n;
                self.time = t_end;
                // Statistics over the steady window after the ramp, at communication points.
                if self.time >= self.start_time + self.values.ramp().duration - 1e-12 {
                    let te = self.y[drivetrain::x(V::STAGES - 1)] - self.values_rigid_position();
                    let n = V::STAGES;
                    let (dw, lw) = (
                        self.y[drivetrain::drive_work(n)],
                        self.y[drivetrain::load_work(n)],
                    );
                    self.te.add(self.time, te, dw, lw);
                }
            }
            Err(e) => {
                self.steps += e.substeps_done;
                self.time = e.last_good_time;
            }
        }
        self.update_outputs();
        result.map(|_| ())
    }

    fn values_rigid_position(&self) -> f64 {
        (0..V::STAGES)
            .map(|i| self.values.stage_lead(i))
            .sum::<f64>()
            * self.y[drivetrain::PHI]
            / (2.0 * std::f64::consts::PI)
    }

    /// Outputs from the state at the current time and the current inputs.
    pub fn update_outputs(&mut self) {
        let roller_level = self.roller_level() && self.roller_stages.len() == V::STAGES;
        let s: Snapshot = if roller_level {
            self.roller_snapshot()
        } else {
            self.drive_train().snapshot(self.time, &self.y)
        };
        let n = V::STAGES;
        let y = self.y;
        let v = &mut self.values;
        let last = drivetrain::x(n - 1);
        v.drive_mut().angle = y[drivetrain::PHI];
        v.drive_mut().speed = s.drive_speed;
        v.drive_mut().torque = s.drive_torque;
        v.load_mut().position = y[last];
        v.load_mut().velocity = y[last + 1];
        v.ramp_mut().factor = s.ramp;
        let method = v.solver().method;
        let (counters, step) = match method {
            0 => (self.dopri.counters, self.dopri.step),
            2 => (self.implicit.counters, self.implicit.step),
            // RK4: four evaluations per substep, the substep bound.
            _ => (
                Counters {
                    accepted: self.steps,
                    rejected: 0,
                    rhs_evaluations: 4 * self.steps,
                },
                v.solver().fixed_step,
            ),
        };
        let sv = v.solver_mut();
        sv.step_count = self.steps.min(i32::MAX as u64) as i32;
        sv.rejected_steps = counters.rejected.min(i32::MAX as u64) as i32;
        sv.rhs_evaluations = counters.rhs_evaluations.min(i32::MAX as u64) as i32;
        sv.step_size = step;
        let t = v.transmission_mut();
        t.rigid_position = s.rigid_position;
        t.transmission_error = y[last] - s.rigid_position;
        let te = self.te;
        let t = v.transmission_mut();
        if te.count > 0 {
            t.transmission_error_min = te.min;
            t.transmission_error_max = te.max;
            t.transmission_error_peak_to_peak = te.max - te.min;
            t.transmission_error_mean = te.mean();
        } else {
            t.transmission_error_min = 0.0;
            t.transmission_error_max = 0.0;
            t.transmission_error_peak_to_peak = 0.0;
            t.transmission_error_mean = 0.0;
        }
        let e = v.energy_mut();
        e.drive_work = y[drivetrain::drive_work(n)];
        e.load_work = y[drivetrain::load_work(n)];
        e.dissipated = y[drivetrain::dissipated(n)];
        e.stored = s.stored_energy;
        for i in 0..n {
            let speeds = v.roller_speeds(i, s.drive_speed);
            let st = v.stage_mut(i);
            st.roller_orbit_speed = speeds.orbit;
            st.roller_spin_speed = speeds.spin;
            st.thread_axial_force = s.thread_force[i];
            st.deflection = s.deflection[i];
            // Normal load per roller and side from the axial load: Q = F_a / (n cos(beta) cos(lambda))
            // (physics.md, Hertz: axial component Q cos(beta) cos(lambda)); equal load sharing.
            let lambda =
                kinematics::helix_angle(st.screw_starts, st.pitch, st.screw_pitch_diameter);
            st.thread_contact_force = s.thread_force[i].abs()
                / (st.roller_count.max(1) as f64 * st.flank_angle.cos() * lambda.cos());
        }
        v.write_members(&y);
        if roller_level {
            self.write_roller_outputs();
        } else {
            for i in 0..n {
                let r = self.values.roller_outputs(i);
                for a in [
                    &mut r.roller_screw_contact_force,
                    &mut r.roller_nut_contact_force,
                    &mut r.roller_orbit_speed,
                    &mut r.roller_spin_speed,
                ] {
                    a.iter_mut().for_each(|x| *x = 0.0);
                }
                let st = self.values.stage_mut(i);
                st.screw_contact_force = st.thread_contact_force;
                st.nut_contact_force = st.thread_contact_force;
                st.screw_friction_force = 0.0;
                st.nut_friction_force = 0.0;
                st.gear_force_left = 0.0;
                st.gear_force_right = 0.0;
                st.journal_force_left = 0.0;
                st.journal_force_right = 0.0;
                st.cage_speed = st.roller_orbit_speed;
            }
            self.values.coupling_outputs(0.0, 0.0);
        }
        let te = self.te;
        let e = self.values.energy_mut();
        let drive = e.drive_work - te.drive_work0;
        e.efficiency = if te.count > 0 && drive > 0.0 {
            -(e.load_work - te.load_work0) / drive
        } else {
            0.0
        };
        if self.elastic.len() != n {
            return;
        }
        let mut min_strength = f64::INFINITY;
        let mut max_force = 0.0f64;
        for i in 0..n {
            let el = &self.elastic[i];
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
            st.max_contact_pressure = ts.max_contact_pressure;
            st.root_stress = ts.root_stress;
            st.core_stress = core;
            st.equivalent_stress = equivalent;
            st.strength_safety_factor = (yield_strength / equivalent).min(SAFETY_CAP);
            min_strength = min_strength.min(st.strength_safety_factor);
            max_force = max_force.max(force.abs());
        }
        let critical = self.values.strength().critical_load;
        let required = self.values.strength().required_safety_factor;
        let buckling = (critical / max_force).min(SAFETY_CAP);
        self.values.strength_mut().buckling_safety_factor = buckling;
        let t = self.time;
        self.warn_once(WARN_STRENGTH, min_strength < required, || {
            format!("t = {t}: strength safety factor {min_strength:.3} of the screw core is below the required {required}")
        });
        self.warn_once(WARN_BUCKLING, buckling < required, || {
            format!(
                "t = {t}: buckling safety factor {buckling:.3} (critical load {critical:.4e} N, load {max_force:.4e} N) is below the required {required}"
            )
        });
        let over = (0..n).any(|i| s.thread_force[i].abs() > self.elastic[i].curve.max_force());
        self.warn_once(WARN_CURVE, over, || {
            format!("t = {t}: a stage load passes its maxLoad; the thread curve is extended with its last tangent stiffness")
        });
    }

    /// Roller-level snapshot in the lumped model's terms, per-roller forces into
    /// `roller_forces`.
    fn roller_snapshot(&mut self) -> Snapshot {
        let d = Self::roller_train(
            &self.values,
            &self.roller_stages,
            &self.elastic,
            &self.fallback,
            self.start_time,
        );
        let r = d.snapshot(self.time, &self.y, Some(&mut self.roller_forces));
        let mut s = Snapshot {
            ramp: r.ramp,
            drive_speed: r.drive_speed,
            drive_torque: r.drive_torque,
            stored_energy: r.stored_energy,
            ..Default::default()
        };
        for (i, st) in self.roller_stages.iter().enumerate() {
            let w = st.weight();
            let f = &self.roller_forces[i];
            // Thread force on the member this stage translates (the lumped model's force).
            let nut_moves = st.nut.axial == rollers::Axial::Member(i);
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
            s.rigid_position += self.values.stage_lead(i) * self.y[drivetrain::PHI] / (2.0 * PI);
        }
        s
    }

    /// Roller-level outputs: contact forces (mean and per roller), gear and journal forces,
    /// roller and cage speeds from the states.
    fn write_roller_outputs(&mut self) {
        let d = Self::roller_train(
            &self.values,
            &self.roller_stages,
            &self.elastic,
            &self.fallback,
            self.start_time,
        );
        let (mut bearing, mut hexagon) = (0.0, 0.0);
        if let Some(cp) = &d.coupling {
            let (c, y) = (d.coupling_offset(), &self.y);
            let omega = self.values.drive().speed;
            bearing = cp.bearing_stiffness * (y[drivetrain::x(0)] - y[c + rollers::body::POSITION])
                + cp.bearing_damping * (y[drivetrain::v(0)] - y[c + rollers::body::VELOCITY]);
            hexagon = cp.hexagon_stiffness * (y[drivetrain::PHI] - y[c + rollers::body::ANGLE])
                + cp.hexagon_damping * (omega - y[c + rollers::body::SPEED]);
        }
        // Per stage: mean (orbit, spin, cage) speeds, the first roller's state index and the
        // spin sign (the seeds' convention: positive for forward drive).
        let mut speeds = [(0.0, 0.0, 0.0); drivetrain::MAX_STAGES];
        let mut first = [0usize; drivetrain::MAX_STAGES];
        let mut signs = [1.0; drivetrain::MAX_STAGES];
        for (i, st) in self.roller_stages.iter().enumerate() {
            signs[i] = if st.gears.internal { -1.0 } else { 1.0 };
            first[i] = d.roller_offset(i, 0);
            let c0 = d.stage_offset(i);
            let (mut orbit, mut spin) = (0.0, 0.0);
            for j in 0..st.simulated {
                let o = d.roller_offset(i, j);
                orbit += self.y[o + rollers::roller::ORBIT_RATE];
                spin += signs[i] * (self.y[o + rollers::roller::SPIN_RATE] - self.y[o + rollers::roller::ORBIT_RATE]);
            }
            let m = st.simulated as f64;
            speeds[i] = (orbit / m, spin / m, self.y[c0 + rollers::body::SPEED]);
        }
        let y = &self.y;
        self.values.coupling_outputs(bearing, hexagon);
        for i in 0..V::STAGES {
            let f = &self.roller_forces[i];
            let m = f.len().max(1) as f64;
            let mean = |g: &dyn Fn(&rollers::RollerForces) -> f64| f.iter().map(g).sum::<f64>() / m;
            let (screw, nut) = (mean(&|x| x.screw_contact), mean(&|x| x.nut_contact));
            let (gl, gr) = (mean(&|x| x.gear[0]), mean(&|x| x.gear[1]));
            let (fs_f, fn_f) = (mean(&|x| x.screw_friction), mean(&|x| x.nut_friction));
            let (jl, jr) = (mean(&|x| x.journal[0]), mean(&|x| x.journal[1]));
            let rollers = self.roller_stages[i].rollers;
            let simulated = self.roller_stages[i].simulated;
            let st = self.values.stage_mut(i);
            st.screw_contact_force = screw;
            st.nut_contact_force = nut;
            st.thread_contact_force = 0.5 * (screw + nut);
            st.screw_friction_force = fs_f;
            st.nut_friction_force = fn_f;
            st.gear_force_left = gl;
            st.gear_force_right = gr;
            st.journal_force_left = jl;
            st.journal_force_right = jr;
            (st.roller_orbit_speed, st.roller_spin_speed, st.cage_speed) = speeds[i];
            let r = self.values.roller_outputs(i);
            for k in 0..r.roller_screw_contact_force.len() {
                // A representative roller stands for every roller.
                let j = if simulated == 1 { 0 } else { k };
                let (fs, fnut, (orb, spn)) = if k < rollers && j < f.len() {
                    let o = first[i] + rollers::roller::LEN * j;
                    let speeds = (y[o + rollers::roller::ORBIT_RATE], signs[i] * (y[o + rollers::roller::SPIN_RATE] - y[o + rollers::roller::ORBIT_RATE]));
                    (f[j].screw_contact, f[j].nut_contact, speeds)
                } else {
                    (0.0, 0.0, (0.0, 0.0))
                };
                r.roller_screw_contact_force[k] = fs;
                r.roller_nut_contact_force[k] = fnut;
                r.roller_orbit_speed[k] = orb;
                r.roller_spin_speed[k] = spn;
            }
        }
    }

    /// Energy at the start, for the balance driveWork + loadWork = dissipated + stored - this.
    pub fn stored_at_start(&self) -> f64 {
        self.stored_at_start
    }

    /// Appends the complete model state (every variable and the internal state) to `out`.
    pub fn save(&self, out: &mut Vec<u8>) {
        let vars = V::variables();
        out.extend_from_slice(&(vars.len() as u32).to_le_bytes());
        for info in vars {
            match info.ty {
                VarType::Real => out.extend_from_slice(
                    &self
                        .values
                        .real(info.vr)
                        .unwrap_or(0.0)
                        .to_bits()
                        .to_le_bytes(),
                ),
                VarType::Integer => {
                    out.extend_from_slice(&self.values.integer(info.vr).unwrap_or(0).to_le_bytes())
                }
                VarType::Boolean => out.push(self.values.boolean(info.vr).unwrap_or(false) as u8),
            }
        }
        for x in self
            .y
            .iter()
            .chain([self.time, self.start_time, self.stored_at_start].iter())
        {
            out.extend_from_slice(&x.to_bits().to_le_bytes());
        }
        out.extend_from_slice(&self.steps.to_le_bytes());
        for (step, c) in [
            (self.dopri.step, self.dopri.counters),
            (self.implicit.step, self.implicit.counters),
        ] {
            out.extend_from_slice(&step.to_bits().to_le_bytes());
            for x in [c.accepted, c.rejected, c.rhs_evaluations] {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        out.extend_from_slice(&self.dopri.last_error.to_bits().to_le_bytes());
        self.te.to_bytes(out);
        out.push(self.initialized as u8);
        for w in self.warned {
            out.push(w as u8);
        }
    }

    /// Restores a state written by [`Model::save`]; on error `self` is unchanged.
    pub fn load(&mut self, bytes: &mut &[u8]) -> Result<(), String> {
        let mut m = self.clone();
        let vars = V::variables();
        let n = take_u32(bytes)? as usize;
        if n != vars.len() {
            return Err(format!(
                "state holds {n} variables, this FMU has {}",
                vars.len()
            ));
        }
        for info in vars {
            match info.ty {
                VarType::Real => *m.values.real_mut(info.vr).ok_or("bad table")? = take_f64(bytes)?,
                VarType::Integer => {
                    *m.values.integer_mut(info.vr).ok_or("bad table")? = take_u32(bytes)? as i32
                }
                VarType::Boolean => {
                    let b = take(bytes, 1)?[0];
                    if b > 1 {
                        return Err(format!("bad boolean {b} for {}", info.name));
                    }
                    *m.values.boolean_mut(info.vr).ok_or("bad table")? = b == 1;
                }
            }
        }
        for i in 0..MAX_DIM {
            m.y[i] = take_f64(bytes)?;
        }
        m.time = take_f64(bytes)?;
        m.start_time = take_f64(bytes)?;
        m.stored_at_start = take_f64(bytes)?;
        m.steps = u64::from_le_bytes(take(bytes, 8)?.try_into().unwrap());
        for which in 0..2 {
            let step = take_f64(bytes)?;
            if !(step.is_finite() && step >= 0.0) {
                return Err("state holds an invalid step size".into());
            }
            let mut c = Counters::default();
            for x in [&mut c.accepted, &mut c.rejected, &mut c.rhs_evaluations] {
                *x = u64::from_le_bytes(take(bytes, 8)?.try_into().unwrap());
            }
            if which == 0 {
                m.dopri.step = step;
                m.dopri.counters = c;
            } else {
                m.implicit.step = step;
                m.implicit.counters = c;
            }
        }
        let last_error = take_f64(bytes)?;
        if !(last_error.is_finite() && last_error > 0.0) {
            return Err("state holds an invalid step-control error".into());
        }
        m.dopri.last_error = last_error;
        m.te = TeStats::from_bytes(bytes)?;
        let mut flag = |name: &str| -> Result<bool, String> {
            match take(bytes, 1)?[0] {
                0 => Ok(false),
                1 => Ok(true),
                b => Err(format!("bad {name} flag {b}")),
            }
        };
        m.initialized = flag("initialized")?;
        for w in 0..3 {
            m.warned[w] = flag("warning")?;
        }
        m.notes.clear();
        if m.initialized {
            // The thread model is a function of the parameters: rebuilt, not stored.
            m.validate()
                .map_err(|e| format!("restored parameters are invalid: {e}"))?;
            m.build_elastic()?;
            m.roller_stages.clear();
            m.roller_forces.clear();
            if m.roller_level() {
                m.build_rollers()?;
            }
        }
        if !m
            .y
            .iter()
            .chain([m.time, m.start_time, m.stored_at_start].iter())
            .all(|x| x.is_finite())
        {
            return Err("state holds non-finite values".into());
        }
        *self = m;
        Ok(())
    }
}

/// One integration call with the chosen method.
#[allow(clippy::too_many_arguments)]
fn integrate<S: physics::integrator::OdeSystem + physics::integrator::Nominal>(
    d: &S,
    solver: groups::Solver,
    tol: Tolerance,
    dopri: &mut Dopri5,
    implicit: &mut TrBdf2,
    rk: &mut Rk4,
    t0: f64,
    t1: f64,
    y: &mut [f64],
) -> Result<u64, StepFailure> {
    match solver.method {
        0 => dopri.advance(d, t0, t1, y, tol),
        2 => implicit.advance(d, t0, t1, y, tol),
        _ => rk.advance(d, t0, t1, y, solver.fixed_step),
    }
}

fn take<'a>(bytes: &mut &'a [u8], n: usize) -> Result<&'a [u8], String> {
    if bytes.len() < n {
        return Err("state is truncated".into());
    }
    let (a, b) = bytes.split_at(n);
    *bytes = b;
    Ok(a)
}

fn take_u32(bytes: &mut &[u8]) -> Result<u32, String> {
    Ok(u32::from_le_bytes(take(bytes, 4)?.try_into().unwrap()))
}

fn take_f64(bytes: &mut &[u8]) -> Result<f64, String> {
    Ok(f64::from_bits(u64::from_le_bytes(
        take(bytes, 8)?.try_into().unwrap(),
    )))
}

#[cfg(test)]
mod tests;
