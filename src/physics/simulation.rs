//! A simulation of one roller screw assembly: it owns time, state, the transmission-error
//! statistics and the solver, and advances from t to exactly t + h with the inputs held.
//!
//! Step order, written once:
//! 1. [`Simulation::new`] builds, from the [`Assembly`], each stage's elastic thread model
//!    (threads.rs) and, at roller level, each stage's roller parameters (rollers/build.rs);
//! 2. [`Simulation::initialize`] sets the start state of the chosen `Plant` (static
//!    equilibrium under the ramped load, kinematic speeds);
//! 3. [`Simulation::step`] builds the plant's view over the step from the held inputs (thread
//!    stations follow the held load), integrates it with the chosen [`Method`] to exactly the
//!    end time, and adds the transmission error to the statistics once the ramp is over;
//! 4. [`Simulation::outputs`] evaluates the plant at the current state: the lumped terms
//!    (drive torque, thread forces, deflections, energy) and, at roller level, every roller's
//!    contact forces and speeds.

use crate::contact::Laws;
use crate::design::{Material, StageDesign};
use crate::drivetrain::{self, DriveTrain, Held, Snapshot, MAX_STAGES};
use crate::integrator::{Counters, Dopri5, Integrator, Nominal, OdeSystem, Rk4, StepFailure};
use crate::integrator::{Settings, TrBdf2, MAX_DIM};
use crate::plant::Plant;
use crate::rollers::{self, roller, Coupling, RollerForces, RollerLayout, RollerTrain};
use crate::threads::{SpringCurve, StageElastic};
use std::f64::consts::PI;
use std::sync::Arc;

/// Which equations of motion run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelKind {
    /// One load-dependent spring per stage (the real-time profile).
    Lumped,
    /// Roller level with one representative roller per stage standing for all.
    RepresentativeRoller,
    /// Roller level with every roller.
    EveryRoller,
}

impl ModelKind {
    /// From the code of the `dynamics.model` parameter (0, 1, 2).
    pub fn from_code(code: i32) -> Option<ModelKind> {
        match code {
            0 => Some(ModelKind::Lumped),
            1 => Some(ModelKind::RepresentativeRoller),
            2 => Some(ModelKind::EveryRoller),
            _ => None,
        }
    }
}

/// The integration method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Adaptive Dormand-Prince 5(4).
    Dopri5,
    /// Fixed-substep Runge-Kutta 4.
    Rk4,
    /// Adaptive implicit TR-BDF2.
    TrBdf2,
}

impl Method {
    /// From the code of the `solver.method` parameter (0, 1, 2).
    pub fn from_code(code: i32) -> Option<Method> {
        match code {
            0 => Some(Method::Dopri5),
            1 => Some(Method::Rk4),
            2 => Some(Method::TrBdf2),
            _ => None,
        }
    }
}

/// One stage of an assembly: its design, how it sits, its lead and the mass it moves.
#[derive(Clone, Debug, PartialEq)]
pub struct StageSetup {
    /// Thread and gear geometry.
    pub design: StageDesign,
    /// Which members turn and translate, thread hands, gear type.
    pub layout: RollerLayout,
    /// Travel of the stage's translating member per drive revolution [m].
    pub lead: f64,
    /// Mass the stage moves [kg].
    pub moved_mass: f64,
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
    /// Width of the gear mesh stiffness transitions [mesh periods].
    pub mesh_transition: f64,
    /// Which equations run.
    pub model: ModelKind,
    /// The two-stage's compliant coupling of the secondary screw (roller level), if any.
    pub coupling: Option<Coupling>,
    /// The integrator and its settings.
    pub method: Method,
}

/// What is built once from the assembly and shared by every snapshot of a simulation.
#[derive(Debug)]
struct Built {
    assembly: Assembly,
    elastic: Vec<StageElastic>,
    rollers: Vec<rollers::Stage>,
    /// Where the roller level's states sit (unused by the lumped model).
    layout: rollers::Layout,
}

/// The chosen integrator, whose step control state is part of the simulation state.
#[derive(Clone, Debug)]
enum Solver {
    Dopri5(Dopri5),
    Rk4(Rk4),
    TrBdf2(TrBdf2),
}

impl Solver {
    fn new(method: Method) -> Solver {
        match method {
            Method::Dopri5 => Solver::Dopri5(Dopri5::default()),
            Method::Rk4 => Solver::Rk4(Rk4::default()),
            Method::TrBdf2 => Solver::TrBdf2(TrBdf2::default()),
        }
    }

    fn advance<S: OdeSystem + Nominal>(
        &mut self,
        sys: &S,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        settings: &Settings,
    ) -> Result<u64, StepFailure> {
        match self {
            Solver::Dopri5(s) => s.advance_to(sys, t0, t1, y, settings),
            Solver::Rk4(s) => s.advance_to(sys, t0, t1, y, settings),
            Solver::TrBdf2(s) => s.advance_to(sys, t0, t1, y, settings),
        }
    }

    fn integrator(&self) -> &dyn Integrator {
        match self {
            Solver::Dopri5(s) => s,
            Solver::Rk4(s) => s,
            Solver::TrBdf2(s) => s,
        }
    }

    fn integrator_mut(&mut self) -> &mut dyn Integrator {
        match self {
            Solver::Dopri5(s) => s,
            Solver::Rk4(s) => s,
            Solver::TrBdf2(s) => s,
        }
    }
}

/// Transmission-error statistics over the communication points after the ramp, and the
/// work done when the window opened (efficiency over the window).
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
    /// Smallest and largest transmission error at the communication points [m].
    pub min: f64,
    /// Largest transmission error [m].
    pub max: f64,
    /// Time average (trapezoidal) [m].
    pub mean: f64,
}

/// Roller-level quantities of one stage: means over the rollers.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageRollerOutputs {
    /// Normal thread contact force per roller, screw and nut side [N].
    pub screw_contact: f64,
    /// Nut side [N].
    pub nut_contact: f64,
    /// Friction force magnitude per roller, screw and nut side [N].
    pub screw_friction: f64,
    /// Nut side [N].
    pub nut_friction: f64,
    /// Gear forces at the left and right roller ends, signed by the flank [N].
    pub gear: [f64; 2],
    /// Journal forces, left and right [N].
    pub journal: [f64; 2],
    /// Mean orbit and spin speeds of the simulated rollers, and the cage speed [rad/s].
    pub orbit_speed: f64,
    /// Spin relative to the carrier frame, positive for forward drive [rad/s].
    pub spin_speed: f64,
    /// Cage speed [rad/s].
    pub cage_speed: f64,
}

/// Outputs of a simulation at its current time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outputs {
    /// The plant in the lumped model's terms.
    pub snapshot: Snapshot,
    /// Drive angle [rad].
    pub drive_angle: f64,
    /// Position and velocity of each axial member (the last is the load) [m], [m/s].
    pub member_position: [f64; MAX_STAGES],
    /// Velocity of each axial member [m/s].
    pub member_velocity: [f64; MAX_STAGES],
    /// Drive work, load work and dissipated energy since the start [J].
    pub drive_work: f64,
    /// Load work [J].
    pub load_work: f64,
    /// Dissipated energy [J].
    pub dissipated: f64,
    /// Transmission error: last member's position minus the rigid-body position [m].
    pub transmission_error: f64,
    /// Statistics after the ramp, if the window has opened.
    pub te: Option<TeSummary>,
    /// Efficiency over the window after the ramp (0 before it has work to compare).
    pub efficiency: f64,
    /// Integration steps taken since the start, rejected steps, right-hand-side evaluations.
    pub counters: Counters,
    /// The integrator's current step size [s].
    pub step_size: f64,
    /// Roller level: per stage.
    pub rollers: Option<[StageRollerOutputs; MAX_STAGES]>,
    /// Two-stage roller level: thrust bearing force [N] and hexagon torque [N m].
    pub coupling: (f64, f64),
}

/// A simulation: the built plant (shared, immutable), the state, the solver.
#[derive(Clone, Debug)]
pub struct Simulation {
    built: Arc<Built>,
    y: Vec<f64>,
    time: f64,
    start_time: f64,
    stored_at_start: f64,
    steps: u64,
    solver: Solver,
    settings: Settings,
    te: TeStats,
    forces: Vec<Vec<RollerForces>>,
}

/// Stands in for a stage's thread curve where a view needs one for an absent stage.
fn fallback() -> &'static SpringCurve {
    static CURVE: std::sync::OnceLock<SpringCurve> = std::sync::OnceLock::new();
    CURVE.get_or_init(|| SpringCurve::linear(1e9))
}

impl Simulation {
    /// Builds the thread model of every stage and, at roller level, the roller parameters;
    /// Err names the stage whose design cannot be built, or a state too large.
    pub fn new(assembly: Assembly, settings: Settings) -> Result<Simulation, String> {
        let n = assembly.stages.len();
        let mut elastic = Vec::with_capacity(n);
        for (i, st) in assembly.stages.iter().enumerate() {
            let prefix = if n > 1 {
                format!("stage{}: ", i + 1)
            } else {
                String::new()
            };
            elastic.push(
                StageElastic::build(&st.design, &assembly.material)
                    .map_err(|e| format!("{prefix}{e}"))?,
            );
        }
        let rollers: Vec<rollers::Stage> = if assembly.model == ModelKind::Lumped {
            Vec::new()
        } else {
            assembly
                .stages
                .iter()
                .zip(&elastic)
                .map(|(st, el)| {
                    rollers::Stage::build(
                        &st.design,
                        &st.layout,
                        el,
                        assembly.model == ModelKind::EveryRoller,
                        assembly.material.density,
                        assembly.mesh_transition,
                    )
                })
                .collect()
        };
        let layout = rollers::Layout::new(n, &rollers, assembly.coupling.is_some());
        let dim = if rollers.is_empty() {
            drivetrain::dim(n)
        } else {
            layout.dim
        };
        if dim > MAX_DIM {
            return Err(format!(
                "the roller-level model needs {dim} states, more than the {MAX_DIM} this build holds: use fewer rollers or dynamics.model = 1"
            ));
        }
        let forces = rollers
            .iter()
            .map(|s| vec![RollerForces::default(); s.simulated])
            .collect();
        let method = assembly.method;
        Ok(Simulation {
            built: Arc::new(Built {
                assembly,
                elastic,
                rollers,
                layout,
            }),
            y: vec![0.0; dim],
            time: 0.0,
            start_time: 0.0,
            stored_at_start: 0.0,
            steps: 0,
            solver: Solver::new(method),
            settings,
            te: TeStats::default(),
            forces,
        })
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
        &self.y
    }

    /// Current time [s].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Energy stored at the start, for the balance drive work + load work = dissipated +
    /// stored - this [J].
    pub fn stored_at_start(&self) -> f64 {
        self.stored_at_start
    }

    /// The integrator settings, changed for example by a tolerance from the importer.
    pub fn set_settings(&mut self, settings: Settings) {
        self.settings = settings;
    }

    fn roller_level(&self) -> bool {
        !self.built.rollers.is_empty()
    }

    /// The lumped drive train over a step with the held inputs.
    pub(crate) fn drive_train(&self, held: &Held) -> DriveTrain<'_> {
        let a = &self.built.assembly;
        let mut d = DriveTrain {
            stages: a.stages.len(),
            lead: [0.0; MAX_STAGES],
            curve: [fallback(); MAX_STAGES],
            damping: [0.0; MAX_STAGES],
            mass: [0.0; MAX_STAGES],
            held: Held {
                start_time: self.start_time,
                ..*held
            },
        };
        for (i, st) in a.stages.iter().enumerate() {
            d.lead[i] = st.lead;
            d.curve[i] = &self.built.elastic[i].curve;
            d.damping[i] = held.stage_damping[i];
            d.mass[i] = st.moved_mass;
        }
        d
    }

    /// The roller-level drive train over a step with the held inputs: the thread stations
    /// and shares along the rollers follow the held load.
    pub(crate) fn roller_train(&self, held: &Held) -> RollerTrain<'_> {
        let a = &self.built.assembly;
        let mut curves = [(fallback(), fallback()); MAX_STAGES];
        let mut mass = [0.0; MAX_STAGES];
        let mut lead = [0.0; MAX_STAGES];
        let mut halves = [([(0.0, 0.0); 2], [(0.0, 0.0); 2]); MAX_STAGES];
        for (i, st) in a.stages.iter().enumerate() {
            let e = &self.built.elastic[i];
            curves[i] = (&e.screw_side, &e.nut_side);
            halves[i] = e.halves(held.external_force);
            mass[i] = st.moved_mass;
            lead[i] = st.lead;
        }
        RollerTrain {
            stages: &self.built.rollers,
            layout: self.built.layout,
            curves,
            halves,
            laws: a.laws,
            members: a.stages.len(),
            mass,
            lead,
            held: Held {
                start_time: self.start_time,
                ..*held
            },
            coupling: a.coupling,
        }
    }

    /// Sets the start state at `start_time` with the held inputs: drive angle zero, static
    /// equilibrium under the (ramped) load, kinematic speeds.
    pub fn initialize(&mut self, held: &Held, start_time: f64) {
        self.start_time = start_time;
        self.time = start_time;
        self.steps = 0;
        self.solver = Solver::new(self.built.assembly.method);
        self.te = TeStats::default();
        self.y.iter_mut().for_each(|x| *x = 0.0);
        let mut y = std::mem::take(&mut self.y);
        self.stored_at_start = if self.roller_level() {
            let d = self.roller_train(held);
            d.initial(start_time, &mut y);
            d.outputs(start_time, &y, None).stored_energy
        } else {
            let d = self.drive_train(held);
            d.initial(start_time, &mut y);
            d.outputs(start_time, &y, None).stored_energy
        };
        self.y = y;
    }

    /// Advances from the current time to exactly `t_end` with the inputs held. On failure
    /// the state is the last good one and the time is where it was reached.
    pub fn step(&mut self, held: &Held, t_end: f64) -> Result<(), StepFailure> {
        // Time only moves forward (a NaN end time does nothing either).
        if t_end.partial_cmp(&self.time) != Some(std::cmp::Ordering::Greater) {
            return Ok(());
        }
        let (t0, settings) = (self.time, self.settings);
        let mut y = std::mem::take(&mut self.y);
        // Moved out so that the plant's view can borrow the rest of the simulation.
        let mut solver = std::mem::replace(&mut self.solver, Solver::Rk4(Rk4::default()));
        let result = if self.roller_level() {
            solver.advance(&self.roller_train(held), t0, t_end, &mut y, &settings)
        } else {
            solver.advance(&self.drive_train(held), t0, t_end, &mut y, &settings)
        };
        self.solver = solver;
        self.y = y;
        match result {
            Ok(n) => {
                self.steps += n;
                self.time = t_end;
                // Statistics over the steady window after the ramp, at communication points.
                if self.time >= self.start_time + held.ramp_duration - 1e-12 {
                    let members = self.built.assembly.stages.len();
                    let leads: f64 = self.built.assembly.stages.iter().map(|s| s.lead).sum();
                    let rigid = leads * self.y[drivetrain::PHI] / (2.0 * PI);
                    let te = self.y[drivetrain::x(members - 1)] - rigid;
                    let (dw, lw) = (
                        self.y[drivetrain::drive_work(members)],
                        self.y[drivetrain::load_work(members)],
                    );
                    self.te.add(self.time, te, dw, lw);
                }
            }
            Err(e) => {
                self.steps += e.substeps_done;
                self.time = e.last_good_time;
            }
        }
        result.map(|_| ())
    }

    /// Outputs at the current state with the held inputs.
    pub fn outputs(&mut self, held: &Held) -> Outputs {
        let n = self.built.assembly.stages.len();
        let mut forces = std::mem::take(&mut self.forces);
        let (snapshot, rollers, coupling) = if self.roller_level() {
            let d = self.roller_train(held);
            let s = d.outputs(self.time, &self.y, Some(&mut forces));
            (
                s,
                Some(d.stage_outputs(&self.y, &forces)),
                d.coupling_forces(&self.y, s.drive_speed),
            )
        } else {
            (
                self.drive_train(held).outputs(self.time, &self.y, None),
                None,
                (0.0, 0.0),
            )
        };
        self.forces = forces;
        let y = &self.y;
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
        }
        let te = self.te;
        if te.count > 0 {
            out.te = Some(TeSummary {
                min: te.min,
                max: te.max,
                mean: te.mean(),
            });
        }
        let drive = out.drive_work - te.drive_work0;
        out.efficiency = if te.count > 0 && drive > 0.0 {
            -(out.load_work - te.load_work0) / drive
        } else {
            0.0
        };
        let integrator = self.solver.integrator();
        (out.counters, out.step_size) = match &self.solver {
            // RK4: four evaluations per substep, the substep bound.
            Solver::Rk4(_) => (
                Counters {
                    accepted: self.steps,
                    rejected: 0,
                    rhs_evaluations: 4 * self.steps,
                },
                self.settings.fixed_step,
            ),
            _ => (integrator.counters(), integrator.step_size()),
        };
        out.counters.accepted = self.steps;
        out
    }

    /// Per-roller outputs of stage i, roller k (a representative roller stands for every
    /// roller): screw and nut contact forces [N], orbit and spin speeds [rad/s]; zero for a
    /// roller the stage does not have.
    pub fn roller(&self, i: usize, k: usize) -> (f64, f64, f64, f64) {
        let Some(st) = self.built.rollers.get(i) else {
            return (0.0, 0.0, 0.0, 0.0);
        };
        let f = &self.forces[i];
        let j = if st.simulated == 1 { 0 } else { k };
        if k >= st.rollers || j >= f.len() {
            return (0.0, 0.0, 0.0, 0.0);
        }
        let o = self.built.layout.roller_offset(i, j);
        let sign = st.spin_sign();
        let y = &self.y;
        (
            f[j].screw_contact,
            f[j].nut_contact,
            y[o + roller::ORBIT_RATE],
            sign * (y[o + roller::SPIN_RATE] - y[o + roller::ORBIT_RATE]),
        )
    }

    /// Appends the simulation state (not the built plant, which follows from the assembly).
    pub fn save(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&(self.y.len() as u32).to_le_bytes());
        for x in self
            .y
            .iter()
            .chain([self.time, self.start_time, self.stored_at_start].iter())
        {
            out.extend_from_slice(&x.to_bits().to_le_bytes());
        }
        out.extend_from_slice(&self.steps.to_le_bytes());
        let c = self.solver.integrator().control();
        for x in [c.step, c.last_error] {
            out.extend_from_slice(&x.to_bits().to_le_bytes());
        }
        for x in [
            c.counters.accepted,
            c.counters.rejected,
            c.counters.rhs_evaluations,
        ] {
            out.extend_from_slice(&x.to_le_bytes());
        }
        out.extend_from_slice(&self.te.count.to_le_bytes());
        for x in self.te.values() {
            out.extend_from_slice(&x.to_bits().to_le_bytes());
        }
    }

    /// Restores a state written by [`Simulation::save`] for the same assembly; on error
    /// `self` is unchanged.
    pub fn load(&mut self, bytes: &mut &[u8]) -> Result<(), String> {
        let dim = take_u32(bytes)? as usize;
        if dim != self.y.len() {
            return Err(format!(
                "state holds {dim} model states, this model has {}",
                self.y.len()
            ));
        }
        let mut y = vec![0.0; dim];
        for x in y.iter_mut() {
            *x = take_f64(bytes)?;
        }
        let (time, start_time, stored) = (take_f64(bytes)?, take_f64(bytes)?, take_f64(bytes)?);
        if !y
            .iter()
            .chain([time, start_time, stored].iter())
            .all(|x| x.is_finite())
        {
            return Err("state holds non-finite values".into());
        }
        let steps = take_u64(bytes)?;
        let (step, last_error) = (take_f64(bytes)?, take_f64(bytes)?);
        if !(step.is_finite() && step >= 0.0) {
            return Err("state holds an invalid step size".into());
        }
        if !(last_error.is_finite() && last_error > 0.0) {
            return Err("state holds an invalid step-control error".into());
        }
        let counters = Counters {
            accepted: take_u64(bytes)?,
            rejected: take_u64(bytes)?,
            rhs_evaluations: take_u64(bytes)?,
        };
        let count = take_u64(bytes)?;
        let mut v = [0.0; 8];
        for x in v.iter_mut() {
            *x = take_f64(bytes)?;
        }
        if !v.iter().all(|x| x.is_finite()) {
            return Err("state holds non-finite statistics".into());
        }
        self.y = y;
        (self.time, self.start_time, self.stored_at_start, self.steps) =
            (time, start_time, stored, steps);
        self.solver
            .integrator_mut()
            .set_control(crate::integrator::Control {
                step,
                last_error,
                counters,
            });
        let [min, max, integral, span, last_time, last_value, drive_work0, load_work0] = v;
        self.te = TeStats {
            count,
            min,
            max,
            integral,
            span,
            last_time,
            last_value,
            drive_work0,
            load_work0,
        };
        Ok(())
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

/// Reads a little-endian u32 from the front of `bytes`.
pub fn take_u32(bytes: &mut &[u8]) -> Result<u32, String> {
    Ok(u32::from_le_bytes(take(bytes, 4)?.try_into().unwrap()))
}

/// Reads a little-endian u64 from the front of `bytes`.
pub(crate) fn take_u64(bytes: &mut &[u8]) -> Result<u64, String> {
    Ok(u64::from_le_bytes(take(bytes, 8)?.try_into().unwrap()))
}

/// Reads a little-endian f64 from the front of `bytes`.
pub fn take_f64(bytes: &mut &[u8]) -> Result<f64, String> {
    Ok(f64::from_bits(take_u64(bytes)?))
}

/// Reads one byte from the front of `bytes`.
pub fn take_u8(bytes: &mut &[u8]) -> Result<u8, String> {
    Ok(take(bytes, 1)?[0])
}
