//! Time, state and solver of a plant: what every simulation owns, whatever its equations.
//! A [`Trajectory`] advances a plant's state from its time to exactly a given end time with
//! the chosen [`Method`], counts the steps, and saves and restores all of it (the solver's
//! step control included, its scratch not).

use crate::implicit::{Esdirk, Tableau};
use crate::integrator::{Control, Counters, Dopri5, Integrator, Nominal, OdeSystem, Rk4};
use crate::integrator::{Settings, StepFailure};
use crate::simulation::Method;

/// Newton iterations per stage of the fixed-step implicit profile.
pub const FIXED_NEWTON_ITERATIONS: u32 = 2;

/// The chosen integrator, whose step control state is part of the simulation state.
#[derive(Clone, Debug)]
enum Solver {
    Dopri5(Dopri5),
    Rk4(Rk4),
    /// Adaptive ESDIRK.
    Implicit(Esdirk),
    /// Fixed-step ESDIRK with a fixed Newton count.
    ImplicitFixed(Esdirk),
}

impl Solver {
    fn new(method: Method) -> Solver {
        match method {
            Method::Dopri5 => Solver::Dopri5(Dopri5::default()),
            Method::Rk4 => Solver::Rk4(Rk4::default()),
            Method::TrBdf2 => Solver::Implicit(Esdirk::new(Tableau::TrBdf2)),
            Method::Esdirk3 => Solver::Implicit(Esdirk::new(Tableau::Esdirk3)),
            Method::Esdirk4 => Solver::Implicit(Esdirk::new(Tableau::Esdirk4)),
            Method::ImplicitFixed => Solver::ImplicitFixed(Esdirk::new(Tableau::TrBdf2)),
        }
    }

    fn advance<S: OdeSystem + Nominal>(
        &mut self,
        sys: &S,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        settings: &Settings,
        observe: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<u64, StepFailure> {
        match self {
            Solver::Dopri5(s) => s.advance_to(sys, t0, t1, y, settings, observe),
            Solver::Rk4(s) => s.advance_to(sys, t0, t1, y, settings, observe),
            Solver::Implicit(s) => {
                s.advance_observed(sys, t0, t1, y, settings.tolerance(), observe)
            }
            Solver::ImplicitFixed(s) => s.fixed(
                sys,
                t0,
                t1,
                y,
                settings.fixed_step,
                FIXED_NEWTON_ITERATIONS,
                settings.max_steps,
                observe,
            ),
        }
    }

    fn control(&self) -> Control {
        match self {
            Solver::Dopri5(s) => s.control(),
            Solver::Rk4(s) => s.control(),
            Solver::Implicit(s) | Solver::ImplicitFixed(s) => s.control(),
        }
    }

    fn set_control(&mut self, c: Control) {
        match self {
            Solver::Dopri5(s) => s.set_control(c),
            Solver::Rk4(s) => s.set_control(c),
            Solver::Implicit(s) | Solver::ImplicitFixed(s) => s.set_control(c),
        }
    }

    /// Jacobian evaluations and factorizations (0 for the explicit methods).
    fn linear_algebra(&self) -> (u64, u64) {
        match self {
            Solver::Implicit(s) | Solver::ImplicitFixed(s) => (s.jacobians, s.factorizations),
            _ => (0, 0),
        }
    }
}

/// The state of a plant over time, with its solver.
#[derive(Clone, Debug)]
pub struct Trajectory {
    y: Vec<f64>,
    time: f64,
    steps: u64,
    method: Method,
    solver: Solver,
    settings: Settings,
    /// RK4: h |lambda| of the fastest mode at the start of the last call (0: not RK4).
    stability: f64,
}

impl Trajectory {
    /// A state of dimension `dim` at time 0, integrated with `method`.
    pub fn new(dim: usize, method: Method, settings: Settings) -> Trajectory {
        Trajectory {
            y: vec![0.0; dim],
            time: 0.0,
            steps: 0,
            method,
            solver: Solver::new(method),
            settings,
            stability: 0.0,
        }
    }

    /// Starts afresh at `t0`: state zero, no steps, the solver's control reset.
    pub fn restart(&mut self, t0: f64) {
        self.time = t0;
        self.steps = 0;
        self.solver = Solver::new(self.method);
        self.y.iter_mut().for_each(|x| *x = 0.0);
    }

    /// The state vector.
    pub fn state(&self) -> &[f64] {
        &self.y
    }

    /// The state vector, to set a start state.
    pub fn state_mut(&mut self) -> &mut [f64] {
        &mut self.y
    }

    /// Current time \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The integrator settings (a tolerance from the importer, say).
    pub fn set_settings(&mut self, settings: Settings) {
        self.settings = settings;
    }

    /// Advances from the current time to exactly `t_end`, calling `observe(t, y)` after every
    /// accepted step; Ok(false) when `t_end` is not after the current time (time only moves
    /// forward; a NaN end time does nothing). On failure the state is the last good one and
    /// the time is where it was reached.
    pub(crate) fn advance<S: OdeSystem + Nominal>(
        &mut self,
        sys: &S,
        t_end: f64,
        observe: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<bool, StepFailure> {
        if t_end.partial_cmp(&self.time) != Some(std::cmp::Ordering::Greater) {
            return Ok(false);
        }
        let settings = self.settings;
        if let Solver::Rk4(s) = &mut self.solver {
            // The fixed explicit step against its stability limit at every call (the thread
            // curves stiffen by orders of magnitude over the ramp); 13 evaluations more.
            let fastest = s.fastest_mode(sys, self.time, &self.y);
            let span = t_end - self.time;
            let h = span / Rk4::substeps(span, settings.fixed_step) as f64;
            self.stability = h * fastest;
        }
        match self
            .solver
            .advance(sys, self.time, t_end, &mut self.y, &settings, observe)
        {
            Ok(n) => {
                self.steps += n;
                self.time = t_end;
                Ok(true)
            }
            Err(e) => {
                self.steps += e.substeps_done;
                self.time = e.last_good_time;
                Err(e)
            }
        }
    }

    /// Steps taken since the start (RK4: substeps), rejected steps and right-hand-side
    /// evaluations, and the current step size \[s\].
    pub fn counters(&self) -> (Counters, f64) {
        let (mut c, h) = match &self.solver {
            // RK4: four evaluations per substep, the substep bound.
            Solver::Rk4(s) => (
                Counters {
                    accepted: self.steps,
                    rejected: 0,
                    rhs_evaluations: 4 * self.steps + s.extra_evaluations,
                },
                self.settings.fixed_step,
            ),
            Solver::ImplicitFixed(s) => (s.counters, self.settings.fixed_step),
            s => (s.control().counters, s.control().step),
        };
        c.accepted = self.steps;
        (c, h)
    }

    /// Appends the trajectory: dimension, state, time, steps, the solver's step control.
    pub fn save(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&(self.y.len() as u32).to_le_bytes());
        for x in self.y.iter().chain([self.time].iter()) {
            out.extend_from_slice(&x.to_bits().to_le_bytes());
        }
        out.extend_from_slice(&self.steps.to_le_bytes());
        let c = self.solver.control();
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
        if let Solver::Implicit(s) | Solver::ImplicitFixed(s) = &self.solver {
            s.save(out);
        }
    }

    /// RK4: h |lambda| of the fastest mode at the start of the last call, against
    /// [`crate::integrator::RK4_STABILITY`] (0 for the other methods).
    pub fn stability(&self) -> f64 {
        self.stability
    }

    /// The fixed-step implicit method: the last Newton iteration's largest contraction rate
    /// in the last call, if it was at least 1 in the call before too (persistent: the fixed
    /// count does not converge), else 0; 0 for the other methods.
    pub fn unconverged(&self) -> f64 {
        match &self.solver {
            Solver::ImplicitFixed(s) if s.previous_unconverged >= 1.0 => s.unconverged,
            _ => 0.0,
        }
    }

    /// Jacobian evaluations and factorizations of the implicit methods since the start.
    pub fn linear_algebra(&self) -> (u64, u64) {
        self.solver.linear_algebra()
    }

    /// Restores what [`Trajectory::save`] wrote for a plant of the same dimension; on error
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
        let time = take_f64(bytes)?;
        if !y.iter().chain([time].iter()).all(|x| x.is_finite()) {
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
        let mut solver = self.solver.clone();
        solver.set_control(Control {
            step,
            last_error,
            counters,
        });
        if let Solver::Implicit(s) | Solver::ImplicitFixed(s) = &mut solver {
            s.load(bytes)?;
        }
        self.y = y;
        (self.time, self.steps) = (time, steps);
        self.solver = solver;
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
pub fn take_u64(bytes: &mut &[u8]) -> Result<u64, String> {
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
