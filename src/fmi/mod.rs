//! The exported FMI 2.0 C API (every function of `fmi2Functions.h`).
//!
//! Each export is thin: check the pointers, catch panics, hand over to [`Instance`], which
//! owns the state machine, status and logging, and which drives the model. Model-Exchange
//! functions and capabilities this FMU does not declare answer fmi2Error with a message.
//!
//! # Safety
//! Every export follows the FMI 2.0 calling contract: a component is NULL or a pointer from
//! fmi2Instantiate not yet freed, and every (pointer, length) pair is valid for that length.
//! Within that contract nothing the importer passes can cause undefined behaviour: NULL
//! pointers, bad lengths, unknown value references and stale FMU states are refused.
#![allow(clippy::missing_safety_doc)] // the contract above, once for all exports

pub mod adapter;
pub mod instance;
pub mod types;

use instance::{CallResult, Instance, Phase};
use std::os::raw::{c_char, c_int};
use std::panic::{catch_unwind, AssertUnwindSafe};
use types::*;

use crate::variables::VarType;

/// Runs `f` on the instance behind `c` with panics caught; errors are logged and returned.
fn with_instance(
    c: Fmi2Component,
    func: &str,
    f: impl FnOnce(&mut Instance) -> CallResult,
) -> Status {
    let outer = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: NULL or a pointer from fmi2Instantiate (checked by the magic field).
        let Some(inst) = (unsafe { Instance::from_ptr(c) }) else {
            return Status::Error;
        };
        inst.call(func);
        let p: *mut Instance = inst;
        // SAFETY: `p` is the live instance; the closure's borrow ends before the next use.
        let r = catch_unwind(AssertUnwindSafe(|| f(unsafe { &mut *p })));
        let inst = unsafe { &mut *p };
        match r {
            Ok(r) => inst.finish(func, r),
            Err(_) => inst.finish(
                func,
                Err("internal error (caught panic); the instance is in the error state".into()),
            ),
        }
    }));
    outer.unwrap_or(Status::Error)
}

/// A slice from an importer's (pointer, length); NULL is fine for length zero.
unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(format!("{what} is NULL but its length is {n}"));
    }
    if n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        return Err(format!("{what}: length {n} is impossible"));
    }
    Ok(std::slice::from_raw_parts(p, n))
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    slice(p as *const T, n, what)?;
    if n == 0 {
        return Ok(&mut []);
    }
    Ok(std::slice::from_raw_parts_mut(p, n))
}

fn unsupported(name: &str) -> CallResult {
    Err(format!("{name} is not supported by this Co-Simulation FMU"))
}

// ---- inquire, logging ------------------------------------------------------------------------

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n_categories: Fmi2Size,
    categories: *const Fmi2String,
) -> Status {
    with_instance(c, "fmi2SetDebugLogging", |inst| {
        let cats = slice(categories, n_categories, "categories")?;
        let mut names = Vec::with_capacity(cats.len());
        for &p in cats {
            if p.is_null() {
                return Err("a category name is NULL".into());
            }
            names.push(std::ffi::CStr::from_ptr(p).to_string_lossy().into_owned());
        }
        inst.set_debug_logging(logging_on != FMI2_FALSE, &names)
    })
}

// ---- creation and destruction ----------------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: Fmi2String,
    fmu_type: c_int,
    fmu_guid: Fmi2String,
    _fmu_resource_location: Fmi2String,
    functions: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    let r = catch_unwind(AssertUnwindSafe(|| {
        match Instance::new(
            instance_name,
            fmu_type,
            fmu_guid,
            functions,
            logging_on != FMI2_FALSE,
        ) {
            Some(b) => Box::into_raw(b) as Fmi2Component,
            None => std::ptr::null_mut(),
        }
    }));
    r.unwrap_or(std::ptr::null_mut())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        if let Some(inst) = Instance::from_ptr(c) {
            inst.call("fmi2FreeInstance");
            inst.release();
            drop(Box::from_raw(c as *mut Instance));
        }
    }));
}

// ---- initialization, termination, reset ------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    tolerance_defined: Fmi2Boolean,
    tolerance: Fmi2Real,
    start_time: Fmi2Real,
    stop_time_defined: Fmi2Boolean,
    stop_time: Fmi2Real,
) -> Status {
    with_instance(c, "fmi2SetupExperiment", |inst| {
        inst.setup_experiment(
            tolerance_defined != 0,
            tolerance,
            start_time,
            stop_time_defined != 0,
            stop_time,
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Status {
    with_instance(c, "fmi2EnterInitializationMode", |inst| {
        inst.enter_initialization_mode()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Status {
    with_instance(c, "fmi2ExitInitializationMode", |inst| {
        inst.exit_initialization_mode()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Status {
    with_instance(c, "fmi2Terminate", |inst| inst.terminate())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Status {
    with_instance(c, "fmi2Reset", |inst| inst.reset())
}

// ---- get and set -----------------------------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: Fmi2Size,
    value: *mut Fmi2Real,
) -> Status {
    with_instance(c, "fmi2GetReal", |inst| {
        let (vrs, out) = (slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?);
        inst.get("fmi2GetReal", VarType::Real, vrs, out, |m, r| m.real(r))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: Fmi2Size,
    value: *mut Fmi2Integer,
) -> Status {
    with_instance(c, "fmi2GetInteger", |inst| {
        let (vrs, out) = (slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?);
        inst.get("fmi2GetInteger", VarType::Integer, vrs, out, |m, r| {
            m.integer(r)
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: Fmi2Size,
    value: *mut Fmi2Boolean,
) -> Status {
    with_instance(c, "fmi2GetBoolean", |inst| {
        let (vrs, out) = (slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?);
        inst.get("fmi2GetBoolean", VarType::Boolean, vrs, out, |m, r| {
            m.boolean(r).map(|b| b as Fmi2Boolean)
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: Fmi2Size,
    value: *mut Fmi2String,
) -> Status {
    with_instance(c, "fmi2GetString", |inst| {
        let (vrs, _out) = (slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?);
        match vrs.first() {
            None => {
                inst.get::<Fmi2String>("fmi2GetString", VarType::Real, &[], &mut [], |_, _| None)
            }
            Some(r) => Err(format!(
                "value reference {r}: this FMU has no String variables"
            )),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: Fmi2Size,
    value: *const Fmi2Real,
) -> Status {
    with_instance(c, "fmi2SetReal", |inst| {
        let (vrs, vals) = (slice(vr, nvr, "vr")?, slice(value, nvr, "value")?);
        inst.set(
            "fmi2SetReal",
            VarType::Real,
            vrs,
            vals,
            |x| x,
            |m, r, x| m.real_mut(r).map(|p| *p = x).is_some(),
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: Fmi2Size,
    value: *const Fmi2Integer,
) -> Status {
    with_instance(c, "fmi2SetInteger", |inst| {
        let (vrs, vals) = (slice(vr, nvr, "vr")?, slice(value, nvr, "value")?);
        inst.set(
            "fmi2SetInteger",
            VarType::Integer,
            vrs,
            vals,
            |x| x as f64,
            |m, r, x| m.integer_mut(r).map(|p| *p = x).is_some(),
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: Fmi2Size,
    value: *const Fmi2Boolean,
) -> Status {
    with_instance(c, "fmi2SetBoolean", |inst| {
        let (vrs, vals) = (slice(vr, nvr, "vr")?, slice(value, nvr, "value")?);
        inst.set(
            "fmi2SetBoolean",
            VarType::Boolean,
            vrs,
            vals,
            |x| x as f64,
            |m, r, x| m.boolean_mut(r).map(|p| *p = x != FMI2_FALSE).is_some(),
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: Fmi2Size,
    value: *const Fmi2String,
) -> Status {
    with_instance(c, "fmi2SetString", |inst| {
        let (vrs, _vals) = (slice(vr, nvr, "vr")?, slice(value, nvr, "value")?);
        match vrs.first() {
            None => inst.set::<f64>(
                "fmi2SetString",
                VarType::Real,
                &[],
                &[],
                |x| x,
                |_, _, _| true,
            ),
            Some(r) => Err(format!(
                "value reference {r}: this FMU has no String variables"
            )),
        }
    })
}

// ---- FMU state -------------------------------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Fmi2Component, state: *mut Fmi2FmuState) -> Status {
    with_instance(c, "fmi2GetFMUstate", |inst| {
        let s = state.as_mut().ok_or("FMUstate is NULL")?;
        inst.get_state(s)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Fmi2Component, state: Fmi2FmuState) -> Status {
    with_instance(c, "fmi2SetFMUstate", |inst| inst.set_state(state))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: Fmi2Component, state: *mut Fmi2FmuState) -> Status {
    with_instance(c, "fmi2FreeFMUstate", |inst| {
        let s = state.as_mut().ok_or("FMUstate is NULL")?;
        inst.free_state(s)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Fmi2Component,
    state: Fmi2FmuState,
    size: *mut Fmi2Size,
) -> Status {
    with_instance(c, "fmi2SerializedFMUstateSize", |inst| {
        let out = size.as_mut().ok_or("size is NULL")?;
        *out = inst.serialized_size(state)?;
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Fmi2Component,
    state: Fmi2FmuState,
    serialized: *mut Fmi2Byte,
    size: Fmi2Size,
) -> Status {
    with_instance(c, "fmi2SerializeFMUstate", |inst| {
        let out = slice_mut(serialized as *mut u8, size, "serializedState")?;
        inst.serialize(state, out)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Fmi2Component,
    serialized: *const Fmi2Byte,
    size: Fmi2Size,
    state: *mut Fmi2FmuState,
) -> Status {
    with_instance(c, "fmi2DeSerializeFMUstate", |inst| {
        let bytes = slice(serialized as *const u8, size, "serializedState")?;
        let s = state.as_mut().ok_or("FMUstate is NULL")?;
        inst.deserialize(bytes, s)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: Fmi2Component,
    _unknown: *const Fmi2ValueReference,
    _n_unknown: Fmi2Size,
    _known: *const Fmi2ValueReference,
    _n_known: Fmi2Size,
    _dv_known: *const Fmi2Real,
    _dv_unknown: *mut Fmi2Real,
) -> Status {
    with_instance(c, "fmi2GetDirectionalDerivative", |_| {
        unsupported("fmi2GetDirectionalDerivative (providesDirectionalDerivative = false)")
    })
}

// ---- Co-Simulation ---------------------------------------------------------------------------

/// A status kind this slave cannot deliver: fmi2Discard, not fmi2Error (FMI 2.0, 2.1.3 and
/// 4.2.3: "If a status is required which cannot be retrieved by the slave it returns
/// fmi2Discard"), so the instance stays usable.
fn unavailable_status(inst: &mut Instance, func: &str, msg: &str) -> CallResult {
    inst.require(
        func,
        &[Phase::StepComplete, Phase::StepFailed, Phase::Terminated],
    )?;
    inst.discard(msg);
    Ok(Status::Discard)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: Fmi2Size,
    _order: *const Fmi2Integer,
    _value: *const Fmi2Real,
) -> Status {
    with_instance(c, "fmi2SetRealInputDerivatives", |_| {
        unsupported("fmi2SetRealInputDerivatives (canInterpolateInputs = false)")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: Fmi2Size,
    _order: *const Fmi2Integer,
    _value: *mut Fmi2Real,
) -> Status {
    with_instance(c, "fmi2GetRealOutputDerivatives", |_| {
        unsupported("fmi2GetRealOutputDerivatives (maxOutputDerivativeOrder = 0)")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: Fmi2Component,
    current_communication_point: Fmi2Real,
    communication_step_size: Fmi2Real,
    _no_set_fmu_state_prior: Fmi2Boolean,
) -> Status {
    with_instance(c, "fmi2DoStep", |inst| {
        inst.do_step(current_communication_point, communication_step_size)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Status {
    with_instance(c, "fmi2CancelStep", |_| {
        unsupported("fmi2CancelStep (canRunAsynchronuously = false)")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: Fmi2Component,
    kind: c_int,
    _value: *mut Status,
) -> Status {
    with_instance(c, "fmi2GetStatus", |inst| {
        if kind != FMI2_DO_STEP_STATUS {
            return Err(format!("fmi2GetStatus: status kind {kind} is not an fmi2Status status (fmi2DoStepStatus = 0)"));
        }
        unavailable_status(
            inst,
            "fmi2GetStatus",
            "fmi2GetStatus: no fmi2DoStepStatus is ever pending (this FMU steps synchronously)",
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Real,
) -> Status {
    with_instance(c, "fmi2GetRealStatus", |inst| {
        let out = value.as_mut().ok_or("value is NULL")?;
        if kind != FMI2_LAST_SUCCESSFUL_TIME {
            return Err(format!("fmi2GetRealStatus: status kind {kind} is not a Real status (fmi2LastSuccessfulTime = 2)"));
        }
        inst.last_successful_time()?;
        *out = inst.time();
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: Fmi2Component,
    kind: c_int,
    _value: *mut Fmi2Integer,
) -> Status {
    with_instance(c, "fmi2GetIntegerStatus", |_| {
        Err(format!(
            "fmi2GetIntegerStatus: no Integer status kind {kind} is defined"
        ))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Boolean,
) -> Status {
    with_instance(c, "fmi2GetBooleanStatus", |inst| {
        let out = value.as_mut().ok_or("value is NULL")?;
        if kind != FMI2_TERMINATED {
            return Err(format!("fmi2GetBooleanStatus: status kind {kind} is not a Boolean status (fmi2Terminated = 3)"));
        }
        inst.require(
            "fmi2GetBooleanStatus",
            &[Phase::StepComplete, Phase::StepFailed, Phase::Terminated],
        )?;
        // After a failed step the slave cannot go on with the same inputs: ask to terminate.
        *out = (inst.phase == Phase::StepFailed) as Fmi2Boolean;
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: Fmi2Component,
    kind: c_int,
    _value: *mut Fmi2String,
) -> Status {
    with_instance(c, "fmi2GetStringStatus", |inst| {
        if kind != FMI2_PENDING_STATUS {
            return Err(format!("fmi2GetStringStatus: status kind {kind} is not a String status (fmi2PendingStatus = 1)"));
        }
        unavailable_status(
            inst,
            "fmi2GetStringStatus",
            "fmi2GetStringStatus: no fmi2PendingStatus: no asynchronous step is ever pending",
        )
    })
}

// ---- Model Exchange: not provided -----------------------------------------------------------

macro_rules! model_exchange_only {
    ($($name:ident($($arg:ident: $ty:ty),*);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: Fmi2Component $(, $arg: $ty)*) -> Status {
            $(let _ = $arg;)*
            with_instance(c, stringify!($name), |_| {
                Err(concat!(stringify!($name), " is a Model Exchange function; this FMU implements Co-Simulation only").into())
            })
        }
    )*};
}

model_exchange_only! {
    fmi2EnterEventMode();
    fmi2NewDiscreteStates(info: *mut std::ffi::c_void);
    fmi2EnterContinuousTimeMode();
    fmi2CompletedIntegratorStep(no_set_prior: Fmi2Boolean, enter_event: *mut Fmi2Boolean, terminate: *mut Fmi2Boolean);
    fmi2SetTime(time: Fmi2Real);
    fmi2SetContinuousStates(x: *const Fmi2Real, nx: Fmi2Size);
    fmi2GetDerivatives(dx: *mut Fmi2Real, nx: usize);
    fmi2GetEventIndicators(z: *mut Fmi2Real, nz: usize);
    fmi2GetContinuousStates(x: *mut Fmi2Real, nx: usize);
    fmi2GetNominalsOfContinuousStates(x: *mut Fmi2Real, nx: usize);
}
