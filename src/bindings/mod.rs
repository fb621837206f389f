//! One binding per FMU: `src/bindings/<snake_id>.rs` for `modelDescription/<Id>.xml`
//! (`RollerScrew` -> `roller_screw`), holding `pub fn instantiate() -> Box<dyn FmuModel>`.
//!
//! There is no hand-written list here: build.rs finds the FMUs in `modelDescription/`,
//! declares one module per binding file in the generated code included below, and refuses to
//! build when an FMU has no binding file or a binding file has no FMU.
//!
//! The bindings are the only code that names the generated variable groups: they map the
//! parameters to the physics crate's design types (with the parameter checks and their
//! messages) and the physics outputs back to the variables. [`roller_screws`] holds what the
//! three roller screw FMUs share.

pub mod roller_screws;

include!(concat!(env!("OUT_DIR"), "/bindings.rs"));
