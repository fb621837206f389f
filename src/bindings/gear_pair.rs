//! Binding of the `GearPair` FMU (`modelDescription/GearPair.xml`) to its plant,
//! [`physics::gear_pair`]: the non-dimensional gear pair with backlash.
//!
//! Variables: [`crate::generated::gear_pair`]; the excitation parameters are tunable, so the
//! plant reads them from the variable table at every step (no copy to keep in sync).

use crate::fmi::adapter::{Discard, FmuModel, Note, SolverNames};
use crate::generated::gear_pair::Values;
use crate::variables::{load_values, save_values};
use physics::gear_pair::{GearPairSim, Parameters, Settings};
use physics::ode::codec;

/// The settings that set the integrator's limits, for a discard's message.
const SOLVER_NAMES: SolverNames = SolverNames {
    min_step: "none (the step floor is where the time rounds)",
    max_steps: "solver.maxStepsPerCommunicationStep",
    max_wall_time: "solver.maxWallTimePerCommunicationStep",
    non_finite_hint: None,
};

/// A new model of the `GearPair` FMU at the start values of its table.
pub fn instantiate() -> Box<dyn FmuModel> {
    Box::new(GearPairModel::default())
}

/// The FMU's values and, once initialized, the plant.
#[derive(Clone, Debug, Default)]
pub struct GearPairModel {
    values: Values,
    sim: Option<GearPairSim>,
}

impl GearPairModel {
    fn parameters(&self) -> Parameters {
        let g = &self.values.gear_pair;
        Parameters {
            damping_ratio: g.damping_ratio,
            stiffness_variation: g.stiffness_variation,
            mean_force: g.mean_force,
            excitation_force: g.excitation_force,
            frequency_ratio: g.frequency_ratio,
        }
    }

    fn settings(&self) -> Settings {
        let s = &self.values.gear_pair_solver;
        Settings {
            relative_tolerance: s.relative_tolerance,
            max_steps: s.max_steps_per_communication_step.max(1) as u64,
            max_wall_time: s.max_wall_time_per_communication_step,
            ..Settings::default()
        }
    }
}

/// Integer outputs saturate rather than wrap.
fn count(n: u64) -> i32 {
    n.min(i32::MAX as u64) as i32
}

impl FmuModel for GearPairModel {
    crate::fmi::adapter::table_access!(Values);

    /// The ranges are the table's (checked on every set); what is left: finite values and
    /// a tolerance the integrator can meet.
    fn validate(&self) -> Result<Vec<Note>, String> {
        crate::variables::check_finite(&self.values)?;
        // All the gear pair needs is in the table's ranges: frequencyRatio >= 1e-3 > 0, and
        // stiffnessVariation <= 0.99 < 1 keeps the mesh stiffness 1 + eps cos phi positive.
        crate::variables::check_ranges(&self.values)?;
        Ok(Vec::new())
    }

    fn initialize(&mut self, start_time: f64) -> Result<Vec<Note>, String> {
        let notes = self.validate()?;
        let g = &self.values.gear_pair;
        self.sim = Some(GearPairSim::new(start_time, g.x0, g.v0, g.phase0));
        self.update_outputs();
        Ok(notes)
    }

    fn step(&mut self, t_end: f64) -> Result<(), Discard> {
        let (p, s) = (self.parameters(), self.settings());
        let sim = self.sim.as_mut().expect("step before initialize");
        let r = sim.step(&p, &s, t_end);
        self.update_outputs();
        r.map_err(|f| Discard::from_integrator(&f, &SOLVER_NAMES))
    }

    fn describe_state(&self) -> String {
        match &self.sim {
            Some(s) => format!(
                "x = {:.6}, v = {:.6}, phase {:.4} rad, contact {:?}",
                s.x(), s.v(), s.phase, s.contact
            ),
            None => "not initialized".into(),
        }
    }

    fn time(&self) -> f64 {
        self.sim.as_ref().map_or(0.0, |s| s.time())
    }

    fn update_outputs(&mut self) {
        let p = self.parameters();
        let Some(s) = &self.sim else { return };
        let g = &mut self.values.gear_pair;
        (g.x, g.v, g.excitation_phase) = (s.x(), s.v(), s.phase);
        g.mesh_force = s.mesh_force(&p);
        g.contact_state = s.contact as i32;
        let c = s.counters();
        let o = &mut self.values.gear_pair_solver;
        o.steps = count(c.accepted);
        o.rejected_steps = count(c.rejected);
        o.rhs_evaluations = count(c.rhs_evaluations);
        o.events = count(s.events);
    }

    fn save(&self, out: &mut Vec<u8>) {
        save_values(&self.values, out);
        codec::put(out, &self.sim.is_some());
        if let Some(s) = &self.sim {
            s.save(out);
        }
    }

    crate::fmi::adapter::self_contained_state!();
}

impl GearPairModel {
    /// A model from a state written by `save`; the restored values are validated.
    fn restored(&self, bytes: &mut &[u8]) -> Result<GearPairModel, String> {
        let mut m = GearPairModel::default();
        load_values(&mut m.values, bytes)?;
        m.validate()
            .map_err(|e| format!("restored parameters are invalid: {e}"))?;
        m.sim = match codec::take::<bool>(bytes)? {
            false => None,
            true => Some(GearPairSim::load(bytes)?),
        };
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::adapter::by_name::{get, set};
    use crate::variables::Store;
    use std::f64::consts::TAU;

    /// Poincare samples after whole forcing periods: the phase output returns to phase0, and
    /// the outputs are what the plant holds.
    #[test]
    fn outputs_after_whole_periods_are_stroboscopic_samples() {
        let mut m = GearPairModel::default();
        set(&mut m, "frequencyRatio", 0.8);
        set(&mut m, "phase0", 1.0);
        m.initialize(0.0).unwrap();
        let period = TAU / 0.8;
        for k in 1..=20 {
            m.step(k as f64 * period).unwrap();
            assert!((get(&m, "excitationPhase") - 1.0).abs() < 1e-11);
        }
        let s = m.sim.as_ref().unwrap();
        assert_eq!(get(&m, "x"), s.x());
        assert_eq!(get(&m, "contactState"), s.contact as i32 as f64);
        assert!(get(&m, "solver.events") > 0.0 && get(&m, "solver.steps") > 0.0);
        let f = (1.0 + 0.2 * 1f64.cos()) * physics::gear_pair::Contact::of(s.x()).restoring(s.x());
        assert!((get(&m, "meshForce") - f).abs() < 1e-12 * f.abs().max(1.0));
    }

    #[test]
    fn bad_parameters_are_refused_with_their_name() {
        let mut m = GearPairModel::default();
        set(&mut m, "stiffnessVariation", 1.0);
        assert!(m.validate().unwrap_err().contains("stiffnessVariation"));
        let mut m = GearPairModel::default();
        set(&mut m, "x0", f64::NAN);
        assert!(m.initialize(0.0).unwrap_err().contains("x0"));
    }

    #[test]
    fn a_saved_state_continues_bit_for_bit_and_corrupt_ones_are_refused() {
        let mut m = GearPairModel::default();
        set(&mut m, "excitationForce", 0.3);
        m.initialize(0.0).unwrap();
        m.step(37.0).unwrap();
        let mut bytes = Vec::new();
        m.save(&mut bytes);
        let mut copy = m.restore(&mut &bytes[..]).unwrap();
        m.step(80.0).unwrap();
        copy.step(80.0).unwrap();
        for v in Values::variables() {
            assert_eq!(
                m.real(v.vr).map(f64::to_bits),
                copy.real(v.vr).map(f64::to_bits),
                "{}",
                v.name
            );
        }
        for cut in 0..bytes.len() {
            let mut b = &bytes[..cut];
            let ok = m.restore(&mut b).map(|_| b.is_empty()).unwrap_or(false);
            assert!(!ok, "a state cut at {cut} bytes was taken whole");
        }
    }
}
