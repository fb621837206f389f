//! The object-safe face a model shows the FMI layer, and the factory that picks the
//! mechanism by GUID (from [`crate::registry`]).

use physics::integrator::StepFailure;
use crate::model::{Mechanism, Model, Note};
use crate::variables::VarInfo;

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
    fn step(&mut self, t_end: f64) -> Result<(), StepFailure>;
    fn time(&self) -> f64;
    fn update_outputs(&mut self);
    fn save(&self, out: &mut Vec<u8>);
    fn load(&mut self, bytes: &mut &[u8]) -> Result<(), String>;
    fn take_notes(&mut self) -> Vec<Note>;
    fn clone_box(&self) -> Box<dyn FmuModel>;
    fn fresh(&self) -> Box<dyn FmuModel>;
}

impl<V: Mechanism> FmuModel for Model<V> {
    fn guid(&self) -> &'static str {
        V::guid()
    }
    fn model_identifier(&self) -> &'static str {
        V::model_identifier()
    }
    fn variables(&self) -> &'static [VarInfo] {
        V::variables()
    }
    fn real(&self, vr: u32) -> Option<f64> {
        self.values.real(vr)
    }
    fn real_mut(&mut self, vr: u32) -> Option<&mut f64> {
        self.values.real_mut(vr)
    }
    fn integer(&self, vr: u32) -> Option<i32> {
        self.values.integer(vr)
    }
    fn integer_mut(&mut self, vr: u32) -> Option<&mut i32> {
        self.values.integer_mut(vr)
    }
    fn boolean(&self, vr: u32) -> Option<bool> {
        self.values.boolean(vr)
    }
    fn boolean_mut(&mut self, vr: u32) -> Option<&mut bool> {
        self.values.boolean_mut(vr)
    }
    fn validate(&self) -> Result<Vec<Note>, String> {
        Model::validate(self)
    }
    fn initialize(&mut self, start_time: f64) -> Result<Vec<Note>, String> {
        Model::initialize(self, start_time)
    }
    fn step(&mut self, t_end: f64) -> Result<(), StepFailure> {
        Model::step(self, t_end)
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

/// A new model of the FMU whose GUID this is (looked up in the registry), or None.
pub fn model_for_guid(guid: &str) -> Option<Box<dyn FmuModel>> {
    crate::registry::find_by_guid(guid).map(|e| (e.instantiate)())
}
