//! One FMU instance: the FMI 2.0 Co-Simulation state machine, status, logging and FMU
//! states, around a model that knows nothing of FMI.

use super::adapter::Note;
use super::adapter::{model_for_guid, Discard, FmuModel};
use super::types::*;
use crate::variables::{Causality, VarInfo, VarType, Variability};
use std::collections::HashSet;
use std::ffi::{CStr, CString};

/// Marks a live instance (a cheap guard against stale or foreign pointers).
const INSTANCE_MAGIC: u64 = 0x5052_534d_494e_5354;
/// Marks a live FMU state.
const STATE_MAGIC: u64 = 0x5052_534d_5354_4154;
/// Serialized FMU state: magic and format version.
const SERIAL_MAGIC: &[u8; 8] = b"PRSMSTAT";
// 2: the model payload holds the simulation state at its own dimension (no fixed-size
// state vector, one solver's control state).
// 4: the model payload holds only the variables that differ from their start values (a
// bitmap over the variable table, then those values); the checksum goes a word at a time.
// 6: the model payload is encoded by the state codec (serde + postcard: varint integers and
// lengths, tagged values and enum variants; physics/ode/codec.rs).
// 7: the roller screws' simulation state holds the quasi-static level's equilibria and
// whether it holds the rollers (dynamics.model 3 and 4).
// 8: the trajectory holds a second integrator where the plant has one, and the roller
// screws' state which of the two advances the quasi-static models' dynamic stretches.
const SERIAL_VERSION: u32 = 9;

/// States of the FMI 2.0 Co-Simulation state machine (the standard's 4.2.4), as far as a
/// synchronous slave reaches them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
}

impl Phase {
    /// Every phase, in the order of their serialized codes.
    const ALL: [Phase; 6] = [
        Phase::Instantiated,
        Phase::InitializationMode,
        Phase::StepComplete,
        Phase::StepFailed,
        Phase::Terminated,
        Phase::Error,
    ];

    fn code(self) -> u8 {
        self as u8
    }

    fn from_code(c: u8) -> Option<Phase> {
        Phase::ALL.get(c as usize).copied()
    }
}

/// Where the standard's 4.2.4 table allows reading values, and restoring an FMU state.
const READABLE: &[Phase] = &[
    Phase::InitializationMode,
    Phase::StepComplete,
    Phase::StepFailed,
    Phase::Terminated,
    Phase::Error,
];
const RESTORABLE: &[Phase] = &Phase::ALL; // restoring a saved state is allowed in every phase

/// Log categories, in the order of modelDescription's LogCategories.
pub const CATEGORIES: [&str; 5] = [
    "logStatusError",
    "logStatusWarning",
    "logStatusDiscard",
    "logCalls",
    "logEvents",
];
pub const CAT_ERROR: usize = 0;
pub const CAT_WARNING: usize = 1;
pub const CAT_DISCARD: usize = 2;
pub const CAT_CALLS: usize = 3;
pub const CAT_EVENTS: usize = 4;

/// What an FMU state holds: everything that decides the instance's future.
pub struct Snapshot {
    magic: u64,
    model: Box<dyn FmuModel>,
    phase: Phase,
    start_time: f64,
    stop_time: Option<f64>,
    /// The serialized bytes once asked for (fmi2SerializedFMUstateSize, then
    /// fmi2SerializeFMUstate: serialized once); a state overwritten by fmi2GetFMUstate or
    /// fmi2DeSerializeFMUstate is a new snapshot without them.
    serialized: Option<Vec<u8>>,
}

/// The importer's logger with this instance's name and debug-logging settings.
pub struct Log {
    name: CString,
    logger: Fmi2CallbackLogger,
    env: Fmi2ComponentEnvironment,
    logging_on: bool,
    categories: [bool; 5],
}

impl Log {
    fn log(&self, status: Status, category: usize, msg: &str) {
        let Some(logger) = self.logger else { return };
        let debug = matches!(category, CAT_CALLS | CAT_EVENTS);
        if debug && !(self.logging_on && self.categories[category]) {
            return;
        }
        // The message is a printf format for the importer: escape '%'.
        let text = CString::new(msg.replace('%', "%%").replace('\0', "")).unwrap_or_default();
        let cat = CString::new(CATEGORIES[category]).unwrap();
        // SAFETY: the importer's logger, called with valid NUL-terminated strings.
        unsafe {
            logger(
                self.env,
                self.name.as_ptr(),
                status as i32,
                cat.as_ptr(),
                text.as_ptr(),
            )
        };
    }

    fn error(&self, msg: &str) {
        self.log(Status::Error, CAT_ERROR, msg);
    }
}

pub struct Instance {
    magic: u64,
    log: Log,
    pub phase: Phase,
    model: Box<dyn FmuModel>,
    start_time: f64,
    stop_time: Option<f64>,
    /// Initial outputs are stale after a set in initialization mode.
    init_dirty: bool,
    /// FMU states this instance handed out and has not freed.
    states: HashSet<usize>,
}

/// Result of a checked call: Ok(status) to return, or Err(message) for fmi2Error.
pub type CallResult = Result<Status, String>;

fn cstr_lossy(p: *const std::os::raw::c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: the caller passes a NUL-terminated string (FMI contract); checked non-null.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

/// The serialized state's checksum: FNV-1a's offset basis and prime over the bytes as 64-bit
/// little-endian words (the last, short one zero-padded) with a rotation after each word, so
/// that bits mix both ways. Every step is a bijection of the running sum, so a change
/// confined to one word always changes the sum. A word at a time: eight times fewer steps
/// than FNV-1a over bytes (the serialized state of an implicit solver holds its Jacobian).
pub fn checksum(data: &[u8]) -> u64 {
    let mut h = 0xcbf29ce484222325u64;
    let mut mix = |w: u64| h = (h ^ w).wrapping_mul(0x100000001b3).rotate_left(29);
    let mut words = data.chunks_exact(8);
    for w in &mut words {
        mix(u64::from_le_bytes(w.try_into().unwrap()));
    }
    let rest = words.remainder();
    if !rest.is_empty() {
        let mut last = [0u8; 8];
        last[..rest.len()].copy_from_slice(rest);
        mix(u64::from_le_bytes(last));
    }
    mix(data.len() as u64);
    h
}

impl Instance {
    /// fmi2Instantiate's checks; None after logging why (when a logger is given).
    ///
    /// # Safety
    /// `functions` is NULL or points to the importer's callback struct; the strings are NULL
    /// or NUL-terminated (the FMI 2.0 calling contract).
    pub unsafe fn new(
        name: Fmi2String,
        fmu_type: i32,
        guid: Fmi2String,
        functions: *const Fmi2CallbackFunctions,
        logging_on: bool,
    ) -> Option<Box<Instance>> {
        if functions.is_null() {
            return None;
        }
        // SAFETY: non-null pointer to the importer's callback struct (FMI contract).
        let f = unsafe { &*functions };
        let name_s = cstr_lossy(name).unwrap_or_default();
        let log = Log {
            name: CString::new(name_s.replace('\0', "")).unwrap_or_default(),
            logger: f.logger,
            env: f.component_environment,
            logging_on,
            categories: [true; 5],
        };
        if name.is_null() || name_s.is_empty() {
            log.error("fmi2Instantiate: instanceName must be a non-empty string");
            return None;
        }
        if fmu_type != FMI2_CO_SIMULATION {
            log.error(&format!(
                "fmi2Instantiate: fmuType {fmu_type} is not supported: this FMU implements Co-Simulation only (fmi2CoSimulation = 1)"
            ));
            return None;
        }
        let Some(guid_s) = cstr_lossy(guid) else {
            log.error("fmi2Instantiate: fmuGUID is NULL");
            return None;
        };
        let Some(model) = model_for_guid(&guid_s) else {
            log.error(&format!(
                "fmi2Instantiate: GUID {guid_s} matches none of this library's FMUs ({}): the modelDescription.xml and binary do not belong together",
                crate::registry::identifiers()
            ));
            return None;
        };
        let inst = Box::new(Instance {
            magic: INSTANCE_MAGIC,
            log,
            phase: Phase::Instantiated,
            model,
            start_time: 0.0,
            stop_time: None,
            init_dirty: true,
            states: HashSet::new(),
        });
        inst.event(&format!(
            "instantiated {} ({guid_s})",
            inst.model.model_identifier()
        ));
        Some(inst)
    }

    /// Checks that `c` points at a live instance.
    ///
    /// # Safety
    /// `c` must be NULL or a pointer returned by fmi2Instantiate.
    pub unsafe fn from_ptr<'a>(c: Fmi2Component) -> Option<&'a mut Instance> {
        if c.is_null() {
            return None;
        }
        let inst = &mut *(c as *mut Instance);
        if inst.magic != INSTANCE_MAGIC {
            return None;
        }
        Some(inst)
    }

    pub fn model(&self) -> &dyn FmuModel {
        self.model.as_ref()
    }

    // ---- logging -------------------------------------------------------------------------

    fn log(&self, status: Status, category: usize, msg: &str) {
        self.log.log(status, category, msg);
    }

    pub fn error(&self, msg: &str) {
        self.log(Status::Error, CAT_ERROR, msg);
    }
    pub fn warning(&self, msg: &str) {
        self.log(Status::Warning, CAT_WARNING, msg);
    }
    pub fn discard(&self, msg: &str) {
        self.log(Status::Discard, CAT_DISCARD, msg);
    }
    pub fn event(&self, msg: &str) {
        self.log(Status::Ok, CAT_EVENTS, msg);
    }
    pub fn call(&self, msg: &str) {
        if self.log.logging_on && self.log.categories[CAT_CALLS] {
            self.log(Status::Ok, CAT_CALLS, msg);
        }
    }

    /// Turns a checked call's result into the status to return: logs the message and enters
    /// the error state on failure (the standard: after fmi2Error only reset, free or a
    /// restore of a saved FMU state continue).
    pub fn finish(&mut self, func: &str, r: CallResult) -> Status {
        match r {
            Ok(s) => s,
            Err(msg) => {
                self.error(&format!("{func}: {msg}"));
                if self.phase != Phase::Error {
                    self.phase = Phase::Error;
                }
                Status::Error
            }
        }
    }

    /// fmi2Error without changing state, for a call the standard forbids in this state
    /// but whose refusal needs no recovery. Not used: every error enters the error state.
    pub fn require(&self, func: &str, allowed: &[Phase]) -> Result<(), String> {
        if allowed.contains(&self.phase) {
            Ok(())
        } else {
            Err(format!(
                "not allowed in state {:?} (allowed in {:?}) [{func}]",
                self.phase, allowed
            ))
        }
    }

    pub fn set_debug_logging(&mut self, on: bool, cats: &[String]) -> CallResult {
        self.log.logging_on = on;
        if cats.is_empty() {
            self.log.categories = [true; 5];
            return Ok(Status::Ok);
        }
        let mut enabled = [false; 5];
        let mut unknown = Vec::new();
        for c in cats {
            match CATEGORIES.iter().position(|k| k == c) {
                Some(i) => enabled[i] = true,
                None => unknown.push(c.clone()),
            }
        }
        self.log.categories = enabled;
        if unknown.is_empty() {
            Ok(Status::Ok)
        } else {
            self.warning(&format!(
                "fmi2SetDebugLogging: unknown categories {unknown:?} ignored; known: {CATEGORIES:?}"
            ));
            Ok(Status::Warning)
        }
    }

    // ---- life cycle ----------------------------------------------------------------------

    pub fn setup_experiment(
        &mut self,
        tolerance_defined: bool,
        tolerance: f64,
        start: f64,
        stop_defined: bool,
        stop: f64,
    ) -> CallResult {
        self.require("fmi2SetupExperiment", &[Phase::Instantiated])?;
        if !start.is_finite() {
            return Err(format!("startTime {start} is not finite"));
        }
        if stop_defined && !(stop.is_finite() && stop >= start) {
            return Err(format!(
                "stopTime {stop} must be finite and not before startTime {start}"
            ));
        }
        if tolerance_defined && !(tolerance.is_finite() && tolerance > 0.0) {
            return Err(format!("tolerance {tolerance} must be positive"));
        }
        self.start_time = start;
        self.stop_time = stop_defined.then_some(stop);
        self.init_dirty = true;
        if tolerance_defined {
            // The importer's tolerance replaces the adaptive integrator's relative tolerance.
            let tol = tolerance.clamp(1e-12, 0.1);
            if let Some(info) = self
                .model
                .variables()
                .iter()
                .find(|v| v.name == "solver.relativeTolerance")
            {
                if let Some(p) = self.model.real_mut(info.vr) {
                    *p = tol;
                }
            }
            self.event(&format!(
                "solver.relativeTolerance set to {tol:e} from fmi2SetupExperiment"
            ));
        }
        Ok(Status::Ok)
    }

    pub fn enter_initialization_mode(&mut self) -> CallResult {
        self.require("fmi2EnterInitializationMode", &[Phase::Instantiated])?;
        self.phase = Phase::InitializationMode;
        self.init_dirty = true;
        Ok(Status::Ok)
    }

    fn report_notes(&self, notes: &[Note]) -> Status {
        let mut status = Status::Ok;
        for n in notes {
            match n {
                Note::Info(t) => self.event(t),
                Note::Warning(t) => {
                    self.warning(t);
                    status = Status::Warning;
                }
            }
        }
        status
    }

    pub fn exit_initialization_mode(&mut self) -> CallResult {
        self.require("fmi2ExitInitializationMode", &[Phase::InitializationMode])?;
        let mut notes = self
            .model
            .initialize(self.start_time)
            .map_err(|e| format!("initialization failed: {e}"))?;
        notes.extend(self.model.take_notes());
        self.init_dirty = false;
        self.phase = Phase::StepComplete;
        let status = self.report_notes(&notes);
        self.event(&format!("initialized at t = {}", self.start_time));
        Ok(status)
    }

    pub fn terminate(&mut self) -> CallResult {
        self.require(
            "fmi2Terminate",
            &[Phase::StepComplete, Phase::StepFailed, Phase::Error],
        )?;
        self.phase = Phase::Terminated;
        Ok(Status::Ok)
    }

    pub fn reset(&mut self) -> CallResult {
        self.model = self.model.fresh();
        self.phase = Phase::Instantiated;
        self.start_time = 0.0;
        self.stop_time = None;
        self.init_dirty = true;
        self.event("reset to the state after instantiation");
        Ok(Status::Ok)
    }

    /// Releases every FMU state still registered and marks the instance dead.
    pub fn release(&mut self) {
        for p in self.states.drain() {
            // SAFETY: registered pointers come from Box::into_raw in this instance.
            let mut s = unsafe { Box::from_raw(p as *mut Snapshot) };
            s.magic = 0;
        }
        self.magic = 0;
    }

    // ---- step ----------------------------------------------------------------------------

    pub fn do_step(&mut self, t: f64, h: f64) -> CallResult {
        self.require("fmi2DoStep", &[Phase::StepComplete])?;
        if !(h.is_finite() && h > 0.0) {
            return Err(format!(
                "communicationStepSize must be positive and finite, is {h}"
            ));
        }
        let now = self.model.time();
        // Masters compute points as start + n * interval: allow a few ULPs of drift.
        let tol = 1e-9 * now.abs().max(h).max(1e-3);
        if !t.is_finite() || (t - now).abs() > tol {
            return Err(format!(
                "currentCommunicationPoint {t} does not match the FMU's time {now} (tolerance {tol:e})"
            ));
        }
        let t_end = t + h;
        if let Some(stop) = self.stop_time {
            if t_end > stop + 1e-9 * stop.abs().max(h).max(1e-3) {
                return Err(format!(
                    "a step to {t_end} passes the stop time {stop} given to fmi2SetupExperiment"
                ));
            }
        }
        let result = self.model.step(t_end);
        // Limits passed while running: logged warnings, never a failed step.
        let notes = self.model.take_notes();
        let noted = self.report_notes(&notes);
        match result {
            Ok(()) => Ok(noted),
            Err(f) => {
                self.phase = Phase::StepFailed;
                let msg = self.failure_message(t, t_end, &f);
                self.log(Status::Discard, CAT_DISCARD, &msg);
                Ok(Status::Discard)
            }
        }
    }

    /// The message of a discarded step: the model's cause (with the setting that sets its
    /// limit), where the model stays, its physical state there, and how to go on.
    fn failure_message(&self, t: f64, t_end: f64, f: &Discard) -> String {
        format!(
            "fmi2DoStep from {t} s to {t_end} s discarded: {} at t = {} s after {} accepted steps in this call. The FMU stays at its last successful time {} s (fmi2GetRealStatus(fmi2LastSuccessfulTime)), outputs there; {}. To go on: fmi2SetFMUstate to a state saved before (and a shorter communication step, other inputs or limits), fmi2Reset, or fmi2Terminate",
            f.cause,
            f.last_good_time,
            f.accepted_steps,
            f.last_good_time,
            self.model.describe_state(),
        )
    }

    pub fn last_successful_time(&self) -> CallResult {
        self.require(
            "fmi2GetRealStatus",
            &[Phase::StepComplete, Phase::StepFailed, Phase::Terminated],
        )?;
        Ok(Status::Ok)
    }

    pub fn time(&self) -> f64 {
        self.model.time()
    }

    // ---- values --------------------------------------------------------------------------

    fn info(&self, vr: u32) -> Result<&'static VarInfo, String> {
        let vars = self.model.variables();
        vars.get((vr as usize).wrapping_sub(1))
            .filter(|v| v.vr == vr)
            .ok_or_else(|| {
                format!(
                    "value reference {vr} does not exist in {}",
                    self.model.model_identifier()
                )
            })
    }

    fn check_type(&self, vr: u32, ty: VarType) -> Result<&'static VarInfo, String> {
        let info = self.info(vr)?;
        if info.ty != ty {
            return Err(format!(
                "value reference {vr} ({}) is a {:?}, not a {ty:?}",
                info.name, info.ty
            ));
        }
        Ok(info)
    }

    fn before_get(&mut self, func: &str) -> Result<(), String> {
        self.require(func, READABLE)?;
        if self.phase == Phase::InitializationMode && self.init_dirty {
            // Initial unknowns from the values set so far; errors surface at exit.
            let _ = self.model.initialize(self.start_time);
            self.init_dirty = false;
        }
        Ok(())
    }

    pub fn get<T>(
        &mut self,
        func: &str,
        ty: VarType,
        vrs: &[u32],
        out: &mut [T],
        read: impl Fn(&dyn FmuModel, u32) -> Option<T>,
    ) -> CallResult {
        self.before_get(func)?;
        for (i, &vr) in vrs.iter().enumerate() {
            self.check_type(vr, ty)?;
            out[i] = read(self.model.as_ref(), vr)
                .ok_or_else(|| format!("value reference {vr} is not readable"))?;
        }
        Ok(Status::Ok)
    }

    /// May `info` be set now? (The standard's 4.2.4 table and 2.2.7 causality rules.)
    fn settable(&self, info: &VarInfo) -> Result<(), String> {
        let ok = match self.phase {
            Phase::Instantiated | Phase::InitializationMode => {
                matches!(info.causality, Causality::Parameter | Causality::Input)
            }
            Phase::StepComplete => {
                info.causality == Causality::Input
                    || (info.causality == Causality::Parameter
                        && info.variability == Variability::Tunable)
            }
            _ => false,
        };
        if ok {
            Ok(())
        } else {
            Err(format!(
                "{} ({:?}, {:?}) cannot be set in state {:?}",
                info.name, info.causality, info.variability, self.phase
            ))
        }
    }

    fn check_range(info: &VarInfo, x: f64) -> Result<(), String> {
        if !x.is_finite() {
            return Err(format!("{} = {x}: not a finite number", info.name));
        }
        crate::variables::check_bounds(info, x)
    }

    /// Sets values atomically: everything is checked before anything changes.
    pub fn set<T: Copy>(
        &mut self,
        func: &str,
        ty: VarType,
        vrs: &[u32],
        vals: &[T],
        as_f64: impl Fn(T) -> f64,
        write: impl Fn(&mut dyn FmuModel, u32, T) -> bool,
    ) -> CallResult {
        self.require(
            func,
            &[
                Phase::Instantiated,
                Phase::InitializationMode,
                Phase::StepComplete,
            ],
        )?;
        let mut tunes_parameter = false;
        for (i, &vr) in vrs.iter().enumerate() {
            let info = self.check_type(vr, ty)?;
            self.settable(info)?;
            if ty != VarType::Boolean {
                Self::check_range(info, as_f64(vals[i]))?;
            }
            tunes_parameter |= info.causality == Causality::Parameter;
        }
        // Only a tunable parameter can make a running model inconsistent: keep a copy to
        // restore then. Inputs (set every communication step) are range-checked above and
        // cost no copy and no re-validation.
        let running = self.phase == Phase::StepComplete;
        let backup = (running && tunes_parameter).then(|| self.model.clone_box());
        for (i, &vr) in vrs.iter().enumerate() {
            if !write(self.model.as_mut(), vr, vals[i]) {
                return Err(format!("value reference {vr} is not writable"));
            }
        }
        if running {
            if let Some(b) = backup {
                if let Err(e) = self.model.validate() {
                    self.model = b;
                    return Err(format!(
                        "rejected, the values would make the model inconsistent: {e}"
                    ));
                }
            }
            self.model.update_outputs(); // direct feedthrough of inputs
        } else {
            self.init_dirty = true;
        }
        Ok(Status::Ok)
    }

    // ---- FMU state -----------------------------------------------------------------------

    fn snapshot(&self) -> Snapshot {
        Snapshot {
            magic: STATE_MAGIC,
            model: self.model.clone_box(),
            phase: self.phase,
            start_time: self.start_time,
            stop_time: self.stop_time,
            serialized: None,
        }
    }

    fn registered(&mut self, p: Fmi2FmuState) -> Result<&mut Snapshot, String> {
        if p.is_null() || !self.states.contains(&(p as usize)) {
            return Err(
                "the FMU state pointer was not created by this instance, or was freed".into(),
            );
        }
        // SAFETY: registered pointers are live boxes created by this instance.
        let s = unsafe { &mut *(p as *mut Snapshot) };
        if s.magic != STATE_MAGIC {
            return Err("the FMU state is corrupt".into());
        }
        Ok(s)
    }

    pub fn get_state(&mut self, state: &mut Fmi2FmuState) -> CallResult {
        self.require(
            "fmi2GetFMUstate",
            &[
                Phase::Instantiated,
                Phase::InitializationMode,
                Phase::StepComplete,
                Phase::StepFailed,
                Phase::Terminated,
            ],
        )?;
        let snap = self.snapshot();
        if state.is_null() {
            let p = Box::into_raw(Box::new(snap)) as Fmi2FmuState;
            self.states.insert(p as usize);
            *state = p;
        } else {
            *self.registered(*state)? = snap;
        }
        self.event(&format!("FMU state saved at t = {}", self.model.time()));
        Ok(Status::Ok)
    }

    pub fn set_state(&mut self, state: Fmi2FmuState) -> CallResult {
        self.require("fmi2SetFMUstate", RESTORABLE)?;
        let s = self.registered(state)?;
        let (model, phase, start, stop) = (s.model.clone_box(), s.phase, s.start_time, s.stop_time);
        if model.guid() != self.model.guid() {
            return Err("the FMU state belongs to another FMU".into());
        }
        self.model = model;
        self.phase = phase;
        self.start_time = start;
        self.stop_time = stop;
        self.init_dirty = phase != Phase::StepComplete;
        self.event(&format!("FMU state restored at t = {}", self.model.time()));
        Ok(Status::Ok)
    }

    pub fn free_state(&mut self, state: &mut Fmi2FmuState) -> CallResult {
        if state.is_null() {
            return Ok(Status::Ok);
        }
        self.registered(*state)?;
        self.states.remove(&(*state as usize));
        // SAFETY: registered pointer, now unregistered: freed exactly once.
        let mut s = unsafe { Box::from_raw(*state as *mut Snapshot) };
        s.magic = 0;
        *state = std::ptr::null_mut();
        Ok(Status::Ok)
    }

    /// Self-contained bytes: magic, version, GUID, instance fields, model payload, checksum.
    fn serialize_snapshot(s: &Snapshot) -> Vec<u8> {
        let mut out = Vec::with_capacity(4096);
        out.extend_from_slice(SERIAL_MAGIC);
        out.extend_from_slice(&SERIAL_VERSION.to_le_bytes());
        let guid = s.model.guid().as_bytes();
        out.extend_from_slice(&(guid.len() as u32).to_le_bytes());
        out.extend_from_slice(guid);
        out.push(s.phase.code());
        out.push(s.stop_time.is_some() as u8);
        out.extend_from_slice(&s.stop_time.unwrap_or(0.0).to_bits().to_le_bytes());
        out.extend_from_slice(&s.start_time.to_bits().to_le_bytes());
        let mut payload = Vec::new();
        s.model.save(&mut payload);
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&payload);
        let sum = checksum(&out);
        out.extend_from_slice(&sum.to_le_bytes());
        out
    }

    fn deserialize_snapshot(&self, bytes: &[u8]) -> Result<Snapshot, String> {
        let fixed = 8 + 4 + 4;
        if bytes.len() < fixed + 8 {
            return Err(format!(
                "serialized state of {} bytes is too short",
                bytes.len()
            ));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        if checksum(body) != u64::from_le_bytes(sum.try_into().unwrap()) {
            return Err("serialized state is corrupt (checksum mismatch)".into());
        }
        if &body[..8] != SERIAL_MAGIC {
            return Err("not a serialized state of this FMU (bad magic)".into());
        }
        let mut r = &body[8..];
        let mut take = |n: usize| -> Result<&[u8], String> {
            if r.len() < n {
                return Err("serialized state is truncated".into());
            }
            let (a, b) = r.split_at(n);
            r = b;
            Ok(a)
        };
        let version = u32::from_le_bytes(take(4)?.try_into().unwrap());
        if version != SERIAL_VERSION {
            return Err(format!("serialized state format version {version}; this FMU reads version {SERIAL_VERSION}"));
        }
        let glen = u32::from_le_bytes(take(4)?.try_into().unwrap()) as usize;
        let guid = take(glen)?;
        if guid != self.model.guid().as_bytes() {
            return Err(format!(
                "serialized state belongs to FMU {}, not {}",
                String::from_utf8_lossy(guid),
                self.model.guid()
            ));
        }
        let phase = Phase::from_code(take(1)?[0]).ok_or("serialized state has an unknown phase")?;
        let stop_defined = take(1)?[0];
        let stop = f64::from_bits(u64::from_le_bytes(take(8)?.try_into().unwrap()));
        let start = f64::from_bits(u64::from_le_bytes(take(8)?.try_into().unwrap()));
        let plen = u64::from_le_bytes(take(8)?.try_into().unwrap()) as usize;
        let mut payload = take(plen)?;
        if !r.is_empty() {
            return Err("serialized state has trailing bytes".into());
        }
        if phase == Phase::Error || stop_defined > 1 || !start.is_finite() || !stop.is_finite() {
            return Err("serialized state has invalid instance fields".into());
        }
        // Shares the instance's built plant when the state's parameters are those it was
        // built from; builds it from the restored parameters otherwise.
        let model = self.model.restore(&mut payload)?;
        if !payload.is_empty() {
            return Err("serialized model state has trailing bytes".into());
        }
        Ok(Snapshot {
            magic: STATE_MAGIC,
            model,
            phase,
            start_time: start,
            stop_time: (stop_defined == 1).then_some(stop),
            serialized: None,
        })
    }

    /// The snapshot's serialized bytes, serialized on the first request.
    fn serialized(&mut self, state: Fmi2FmuState) -> Result<&[u8], String> {
        let s = self.registered(state)?;
        if s.serialized.is_none() {
            s.serialized = Some(Self::serialize_snapshot(s));
        }
        Ok(s.serialized.as_deref().unwrap_or_default())
    }

    pub fn serialized_size(&mut self, state: Fmi2FmuState) -> Result<usize, String> {
        Ok(self.serialized(state)?.len())
    }

    pub fn serialize(&mut self, state: Fmi2FmuState, out: &mut [u8]) -> CallResult {
        let bytes = self.serialized(state)?;
        if out.len() < bytes.len() {
            return Err(format!(
                "buffer of {} bytes is too small for the state ({} bytes)",
                out.len(),
                bytes.len()
            ));
        }
        out[..bytes.len()].copy_from_slice(bytes);
        Ok(Status::Ok)
    }

    pub fn deserialize(&mut self, bytes: &[u8], state: &mut Fmi2FmuState) -> CallResult {
        let snap = self.deserialize_snapshot(bytes)?;
        if state.is_null() {
            let p = Box::into_raw(Box::new(snap)) as Fmi2FmuState;
            self.states.insert(p as usize);
            *state = p;
        } else {
            *self.registered(*state)? = snap;
        }
        Ok(Status::Ok)
    }
}

#[cfg(test)]
mod tests {
    use super::checksum;

    /// Every single-byte change, at every position and with every bit pattern of a few
    /// kinds, and every change of length by zero bytes, changes the checksum.
    #[test]
    fn checksum_sees_every_byte_change_and_every_length() {
        let mut x = 0x2545f4914f6cdd1du64;
        for len in [0usize, 1, 7, 8, 9, 16, 31, 257] {
            let data: Vec<u8> = (0..len)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    x as u8
                })
                .collect();
            let sum = checksum(&data);
            for pos in 0..len {
                for flip in [0x01u8, 0x80, 0x5a, 0xff] {
                    let mut bad = data.clone();
                    bad[pos] ^= flip;
                    assert_ne!(checksum(&bad), sum, "len {len}, byte {pos} ^ {flip:#x}");
                }
            }
            for extra in 1..9 {
                let mut longer = data.clone();
                longer.resize(len + extra, 0);
                assert_ne!(checksum(&longer), sum, "len {len} + {extra} zeros");
            }
        }
    }
}
