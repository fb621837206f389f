//! One binding per FMU: `src/bindings/<snake_id>.rs` for `modelDescription/<Id>.xml`
//! (`RollerScrew` -> `roller_screw`), holding `pub fn instantiate() -> Box<dyn FmuModel>`.
//!
//! There is no hand-written list here: build.rs finds the FMUs in `modelDescription/`,
//! declares one module per binding file in the generated code included below, and refuses to
//! build when an FMU has no binding file or a binding file has no FMU.

include!(concat!(env!("OUT_DIR"), "/bindings.rs"));
