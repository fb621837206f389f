//! Binding of the `LoadProfile` FMU (`modelDescription/LoadProfile.xml`) to its plant,
//! [`physics::load_profile`]: a piecewise-linear force-time table.
//!
//! Variables: [`crate::generated::load_profile`]. The table is fixed: the plant is built at
//! initialization from the first `points` points; the state is the time alone.

use crate::fmi::adapter::{Discard, FmuModel, Note};
use crate::generated::load_profile::Values;
use crate::variables::{load_values, save_values};
use physics::load_profile::{ForceProfile, MAX_POINTS};
use physics::ode::codec;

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
        // The table's range 1 to 16, which validation checks first: kept here as the guard
        // of the slices below.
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

    /// Finite values, within the table's ranges (points among them), the used times strictly
    /// increasing.
    fn validate(&self) -> Result<Vec<Note>, String> {
        crate::variables::check_finite(&self.values)?;
        crate::variables::check_ranges(&self.values)?;
        self.profile().map(|_| Vec::new())
    }

    fn initialize(&mut self, start_time: f64) -> Result<Vec<Note>, String> {
        let notes = self.validate()?;
        self.sim = Some((self.profile()?, start_time));
        self.update_outputs();
        Ok(notes)
    }

    fn step(&mut self, t_end: f64) -> Result<(), Discard> {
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
        // The profile follows from the parameters; the time is the state.
        codec::put(out, &self.sim.as_ref().map(|(_, t)| *t));
    }

    crate::fmi::adapter::self_contained_state!();
}

impl LoadProfileModel {
    /// A model from a state written by `save`; the restored values are validated.
    fn restored(&self, bytes: &mut &[u8]) -> Result<LoadProfileModel, String> {
        let mut m = LoadProfileModel::default();
        load_values(&mut m.values, bytes)?;
        m.validate()
            .map_err(|e| format!("restored parameters are invalid: {e}"))?;
        m.sim = match codec::take::<Option<f64>>(bytes)? {
            None => None,
            Some(t) => {
                if !t.is_finite() {
                    return Err("load profile state holds a non-finite time".into());
                }
                Some((m.profile()?, t))
            }
        };
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::adapter::by_name::{self, set};
    use crate::variables::Store;

    fn vr(name: &str) -> u32 {
        by_name::vr(Values::variables(), name)
    }

    fn force(m: &LoadProfileModel) -> f64 {
        m.real(vr("force")).unwrap()
    }

    /// The default: 0 N at 0 s, -20 kN at 50 ms, held; by hand -8 kN at 20 ms.
    #[test]
    fn the_default_ramps_in_20_kn_and_holds_it() {
        let mut m = LoadProfileModel::default();
        m.initialize(0.0).unwrap();
        assert_eq!(force(&m), 0.0);
        m.step(0.02).unwrap();
        assert!((force(&m) - -8e3).abs() < 1e-9);
        m.step(0.05).unwrap();
        assert_eq!(force(&m), -20e3);
        m.step(0.2).unwrap();
        assert_eq!(force(&m), -20e3);
    }

    #[test]
    fn three_points_interpolate_and_bad_tables_are_refused() {
        let mut m = LoadProfileModel::default();
        set(&mut m, "points", 3.0);
        set(&mut m, "profile.time[3]", 0.1);
        set(&mut m, "profile.force[3]", 10e3);
        m.initialize(0.0).unwrap();
        // Half way from -20 kN to +10 kN at 75 ms: -5 kN.
        m.step(0.075).unwrap();
        assert!((force(&m) - -5e3).abs() < 1e-9);
        m.step(1.0).unwrap();
        assert_eq!(force(&m), 10e3);
        let mut m = LoadProfileModel::default();
        set(&mut m, "points", 3.0); // profile.time[3] = 0 is not after 0.05
        let e = m.initialize(0.0).unwrap_err();
        assert!(e.contains("increase") && e.contains("point 3"), "{e}");
        let mut m = LoadProfileModel::default();
        set(&mut m, "profile.force[2]", f64::NAN);
        assert!(m.initialize(0.0).unwrap_err().contains("profile.force[2]"));
        let mut m = LoadProfileModel::default();
        set(&mut m, "points", 0.0);
        assert!(m.initialize(0.0).unwrap_err().contains("points"));
    }

    #[test]
    fn a_saved_state_continues_bit_for_bit_and_corrupt_ones_are_refused() {
        let mut m = LoadProfileModel::default();
        m.initialize(0.0).unwrap();
        m.step(0.0123).unwrap();
        let mut bytes = Vec::new();
        m.save(&mut bytes);
        let mut copy = m.restore(&mut &bytes[..]).unwrap();
        assert_eq!(copy.real(vr("force")).map(f64::to_bits), Some(force(&m).to_bits()));
        m.step(0.03).unwrap();
        copy.step(0.03).unwrap();
        assert_eq!(copy.real(vr("force")).map(f64::to_bits), Some(force(&m).to_bits()));
        for cut in 0..bytes.len() {
            let mut b = &bytes[..cut];
            let ok = m.restore(&mut b).map(|_| b.is_empty()).unwrap_or(false);
            assert!(!ok, "a state cut at {cut} bytes was taken whole");
        }
    }
}
