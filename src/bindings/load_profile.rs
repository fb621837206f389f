//! Binding of the `LoadProfile` FMU (`modelDescription/LoadProfile.xml`) to its plant,
//! [`physics::load_profile`]: a piecewise-linear force-time table.
//!
//! Variables: [`crate::generated::load_profile`]. The table is fixed: the plant is built at
//! initialization from the first `points` points; the state is the time alone.

use crate::fmi::adapter::{FmuModel, LimitNames, Note};
use crate::generated::load_profile::Values;
use crate::variables::{load_values, save_values, Store, Value};
use physics::integrator::StepFailure;
use physics::load_profile::{ForceProfile, MAX_POINTS};
use physics::trajectory::{take_f64, take_u8};

/// A new model of the `LoadProfile` FMU at the start values of its table.
pub fn instantiate() -> Box<dyn FmuModel> {
    Box::new(LoadProfileModel::default())
}

/// The FMU's values and, once initialized, the profile and the time.
#[derive(Clone, Debug, Default)]
pub struct LoadProfileModel {
    values: Values,
    sim: Option<(ForceProfile, f64)>,
}

impl LoadProfileModel {
    /// The profile of the table's first `points` points, or why it is none.
    fn profile(&self) -> Result<ForceProfile, String> {
        let g = &self.values.load_profile;
        let n = g.points;
        if !(1..=MAX_POINTS as i32).contains(&n) {
            return Err(format!("points = {n} must lie in 1 .. {MAX_POINTS}"));
        }
        let n = n as usize;
        ForceProfile::new(&g.profile_time[..n], &g.profile_force[..n])
            .map_err(|e| format!("profile.time[k], profile.force[k], k = 1 .. {n}: {e}"))
    }
}

impl FmuModel for LoadProfileModel {
    crate::fmi::adapter::table_access!(Values);

    /// Finite values, points in range, the used times strictly increasing.
    fn validate(&self) -> Result<Vec<Note>, String> {
        let mut bad = None;
        let mut k = 0;
        self.values.visit(|x, _| {
            if let Value::Real(a) = x {
                if !a.is_finite() && bad.is_none() {
                    bad = Some(Values::variables()[k].name);
                }
            }
            k += 1;
        });
        if let Some(name) = bad {
            return Err(format!("{name} is not a finite number"));
        }
        self.profile().map(|_| Vec::new())
    }

    fn initialize(&mut self, start_time: f64) -> Result<Vec<Note>, String> {
        let notes = self.validate()?;
        self.sim = Some((self.profile()?, start_time));
        self.update_outputs();
        Ok(notes)
    }

    fn step(&mut self, t_end: f64) -> Result<(), StepFailure> {
        let sim = self.sim.as_mut().expect("step before initialize");
        sim.1 = t_end;
        self.update_outputs();
        Ok(())
    }

    fn describe_state(&self) -> String {
        match &self.sim {
            Some((p, t)) => format!("t = {t} s, force {} N", p.force(*t)),
            None => "not initialized".into(),
        }
    }

    fn limit_names(&self) -> LimitNames {
        LimitNames {
            min_step: "none",
            max_steps: "none",
            max_wall_time: "none",
            overload: "none",
            fixed_step: None,
        }
    }

    fn time(&self) -> f64 {
        self.sim.as_ref().map_or(0.0, |s| s.1)
    }

    fn update_outputs(&mut self) {
        if let Some((p, t)) = &self.sim {
            self.values.load_profile.force = p.force(*t);
        }
    }

    fn save(&self, out: &mut Vec<u8>) {
        save_values(&self.values, out);
        out.push(self.sim.is_some() as u8);
        if let Some((_, t)) = &self.sim {
            out.extend_from_slice(&t.to_bits().to_le_bytes());
        }
    }

    fn load(&mut self, bytes: &mut &[u8]) -> Result<(), String> {
        let m = self.restored(bytes)?;
        *self = m;
        Ok(())
    }

    fn restore(&self, bytes: &mut &[u8]) -> Result<Box<dyn FmuModel>, String> {
        Ok(Box::new(self.restored(bytes)?))
    }

    fn take_notes(&mut self) -> Vec<Note> {
        Vec::new()
    }

    fn clone_box(&self) -> Box<dyn FmuModel> {
        Box::new(self.clone())
    }

    fn fresh(&self) -> Box<dyn FmuModel> {
        instantiate()
    }
}

impl LoadProfileModel {
    /// A model from a state written by `save`; the restored values are validated.
    fn restored(&self, bytes: &mut &[u8]) -> Result<LoadProfileModel, String> {
        let mut m = LoadProfileModel::default();
        load_values(&mut m.values, bytes)?;
        m.validate()
            .map_err(|e| format!("restored parameters are invalid: {e}"))?;
        m.sim = match take_u8(bytes)? {
            0 => None,
            1 => {
                let t = take_f64(bytes)?;
                if !t.is_finite() {
                    return Err("load profile state holds a non-finite time".into());
                }
                Some((m.profile()?, t))
            }
            b => return Err(format!("bad initialized flag {b}")),
        };
        Ok(m)
    }
}
