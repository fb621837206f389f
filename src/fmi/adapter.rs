//! The object-safe face a model shows the FMI layer, and the factory that picks the
//! mechanism by GUID (from [`crate::registry`]).

use crate::variables::VarInfo;
use physics::ode::{FailureCause, StepFailure, MAX_REJECTIONS};

/// A message from parameter checks: information (logged under logEvents) or a warning.
#[derive(Clone, Debug, PartialEq)]
pub enum Note {
    Info(String),
    Warning(String),
}

/// A step the model could not complete, as the model tells it: the FMI layer adds the call,
/// the state and how to go on (fmi2Discard's message).
#[derive(Clone, Debug, PartialEq)]
pub struct Discard {
    /// Time of the last good state, where the model stays \[s\].
    pub last_good_time: f64,
    /// Steps accepted in the call before it stopped \[-\].
    pub accepted_steps: u64,
    /// The cause in one sentence, with the setting that sets its limit in brackets.
    pub cause: String,
}

/// The settings that set an integrator's limits, named for a discard's message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SolverNames {
    /// The step-size floor.
    pub min_step: &'static str,
    /// The work limit per communication step.
    pub max_steps: &'static str,
    /// The wall-clock limit per communication step.
    pub max_wall_time: &'static str,
    /// What most likely turned the state non-finite, when the plant knows (its fixed-step
    /// profile's stability limit, say).
    pub non_finite_hint: Option<String>,
}

impl Discard {
    /// The integrator gave up: its cause, with the setting that sets the limit it met.
    pub fn from_integrator(f: &StepFailure, names: &SolverNames) -> Discard {
        let limit = match f.cause {
            FailureCause::StepBelowFloor { .. } => format!(" ({})", names.min_step),
            FailureCause::WorkLimit { .. } => format!(" ({})", names.max_steps),
            FailureCause::WallTimeLimit { .. } => format!(" ({})", names.max_wall_time),
            FailureCause::TooManyRejections { .. } => format!(" (at most {MAX_REJECTIONS})"),
            FailureCause::NonFiniteState { .. } | FailureCause::Unphysical { .. } => names
                .non_finite_hint
                .as_ref()
                .map_or_else(String::new, |hint| format!(" ({hint})")),
        };
        Discard {
            last_good_time: f.last_good_time,
            accepted_steps: f.substeps_done,
            cause: format!("{}{limit}", f.cause),
        }
    }
}

/// What the FMI layer needs of a model: value access by reference, the parameter checks,
/// initialization, the step, outputs, state save and restore. Each FMU's binding implements
/// it (`src/bindings/`); the FMI layer knows nothing else of the model.
pub trait FmuModel: Send {
    fn guid(&self) -> &'static str;
    fn model_identifier(&self) -> &'static str;
    fn variables(&self) -> &'static [VarInfo];
    fn real(&self, vr: u32) -> Option<f64>;
    fn real_mut(&mut self, vr: u32) -> Option<&mut f64>;
    fn integer(&self, vr: u32) -> Option<i32>;
    fn integer_mut(&mut self, vr: u32) -> Option<&mut i32>;
    fn boolean(&self, vr: u32) -> Option<bool>;
    fn boolean_mut(&mut self, vr: u32) -> Option<&mut bool>;
    fn validate(&self) -> Result<Vec<Note>, String>;
    fn initialize(&mut self, start_time: f64) -> Result<Vec<Note>, String>;
    /// Advances to exactly `t_end` with the inputs held; on failure the model stays at the
    /// discard's last good time.
    fn step(&mut self, t_end: f64) -> Result<(), Discard>;
    /// The physical state at the current time in one line (load, speeds, thread forces and
    /// contact pressures), for the message of a failed step.
    fn describe_state(&self) -> String;
    fn time(&self) -> f64;
    fn update_outputs(&mut self);
    fn save(&self, out: &mut Vec<u8>);
    fn load(&mut self, bytes: &mut &[u8]) -> Result<(), String>;
    /// A new model of this FMU from a state written by `save`; it shares this model's built
    /// plant when the state's parameters are the ones that plant was built from.
    fn restore(&self, bytes: &mut &[u8]) -> Result<Box<dyn FmuModel>, String>;
    fn take_notes(&mut self) -> Vec<Note>;
    fn clone_box(&self) -> Box<dyn FmuModel>;
    fn fresh(&self) -> Box<dyn FmuModel>;
}

/// The [`FmuModel`] methods that only read the table's identity and read or write its values,
/// for a model whose variables are `self.values` of the generated type `$V` (a
/// [`crate::variables::Store`]).
macro_rules! table_access {
    ($V:ty) => {
        fn guid(&self) -> &'static str {
            <$V as $crate::variables::Store>::guid()
        }
        fn model_identifier(&self) -> &'static str {
            <$V as $crate::variables::Store>::model_identifier()
        }
        fn variables(&self) -> &'static [$crate::variables::VarInfo] {
            <$V as $crate::variables::Store>::variables()
        }
        fn real(&self, vr: u32) -> Option<f64> {
            $crate::variables::Store::real(&self.values, vr)
        }
        fn real_mut(&mut self, vr: u32) -> Option<&mut f64> {
            $crate::variables::Store::real_mut(&mut self.values, vr)
        }
        fn integer(&self, vr: u32) -> Option<i32> {
            $crate::variables::Store::integer(&self.values, vr)
        }
        fn integer_mut(&mut self, vr: u32) -> Option<&mut i32> {
            $crate::variables::Store::integer_mut(&mut self.values, vr)
        }
        fn boolean(&self, vr: u32) -> Option<bool> {
            $crate::variables::Store::boolean(&self.values, vr)
        }
        fn boolean_mut(&mut self, vr: u32) -> Option<&mut bool> {
            $crate::variables::Store::boolean_mut(&mut self.values, vr)
        }
    };
}
pub(crate) use table_access;

/// The [`FmuModel`] methods of a model that is one value holding its whole state (no plant
/// shared between instances, no notes): `load`, `restore`, `take_notes`, `clone_box` and
/// `fresh`, for a `Clone` type with `fn restored(&self, bytes: &mut &[u8]) -> Result<Self,
/// String>` (a model from a state written by `save`, validated) and an `instantiate()` in scope.
macro_rules! self_contained_state {
    () => {
        fn load(&mut self, bytes: &mut &[u8]) -> Result<(), String> {
            *self = self.restored(bytes)?;
            Ok(())
        }
        fn restore(
            &self,
            bytes: &mut &[u8],
        ) -> Result<Box<dyn $crate::fmi::adapter::FmuModel>, String> {
            Ok(Box::new(self.restored(bytes)?))
        }
        fn take_notes(&mut self) -> Vec<$crate::fmi::adapter::Note> {
            Vec::new()
        }
        fn clone_box(&self) -> Box<dyn $crate::fmi::adapter::FmuModel> {
            Box::new(self.clone())
        }
        fn fresh(&self) -> Box<dyn $crate::fmi::adapter::FmuModel> {
            instantiate()
        }
    };
}
pub(crate) use self_contained_state;

/// A new model of the FMU whose GUID this is (looked up in the registry), or None.
pub fn model_for_guid(guid: &str) -> Option<Box<dyn FmuModel>> {
    crate::registry::find_by_guid(guid).map(|e| (e.instantiate)())
}

/// Access by variable name for the bindings' in-process tests.
#[cfg(test)]
pub(crate) mod by_name {
    use super::FmuModel;
    use crate::variables::VarInfo;

    /// The value reference of `name` in `vars`.
    pub fn vr(vars: &[VarInfo], name: &str) -> u32 {
        vars.iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("no variable {name}"))
            .vr
    }

    /// Sets a Real, an Integer (`x` truncated) or a Boolean (`x` != 0) by name.
    pub fn set<M: FmuModel + ?Sized>(m: &mut M, name: &str, x: f64) {
        let r = vr(m.variables(), name);
        if let Some(v) = m.real_mut(r) {
            *v = x;
        } else if let Some(v) = m.integer_mut(r) {
            *v = x as i32;
        } else {
            *m.boolean_mut(r).unwrap() = x != 0.0;
        }
    }

    /// A Real, Integer or Boolean (0 or 1) by name.
    pub fn get<M: FmuModel + ?Sized>(m: &M, name: &str) -> f64 {
        let r = vr(m.variables(), name);
        m.real(r)
            .or_else(|| m.integer(r).map(f64::from))
            .or_else(|| m.boolean(r).map(|b| f64::from(u8::from(b))))
            .unwrap()
    }
}
