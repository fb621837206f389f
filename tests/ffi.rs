//! In-process tests of the exported FMI 2.0 functions, called through the rlib exactly as an
//! importer calls them through the shared library: C types, raw pointers, a C logger.
//!
//! The logger is declared non-variadic and transmuted into `fmi2CallbackLogger`, as fmpy's
//! ctypes logger is; it records every message into a per-instance collector reached through
//! componentEnvironment, never a global, so tests running in parallel cannot see each other's
//! messages.

use rollerscrew::fmi::instance::checksum;
use rollerscrew::fmi::types::*;
use rollerscrew::fmi::*;
use rollerscrew::registry::{self, FmuEntry};
use rollerscrew::variables::{Causality, DefaultExperiment, VarInfo, VarType};
use std::f64::consts::PI;
use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int, c_void};
use std::ptr::{null, null_mut};
use std::sync::Mutex;

// ---- logger and collector --------------------------------------------------------------------

#[derive(Clone, Debug)]
struct Entry {
    env: usize,
    instance: String,
    status: c_int,
    category: String,
    /// The message with the printf escape `%%` undone.
    message: String,
}

#[derive(Default)]
struct Log {
    entries: Mutex<Vec<Entry>>,
}

impl Log {
    fn addr(&self) -> usize {
        self as *const Log as usize
    }
    fn entries(&self) -> Vec<Entry> {
        self.entries.lock().unwrap().clone()
    }
    fn clear(&self) {
        self.entries.lock().unwrap().clear();
    }
    /// Asserts that a message with this status and category containing every needle was
    /// logged, and that it came back with this collector as componentEnvironment.
    #[track_caller]
    fn expect(&self, status: Status, category: &str, needles: &[&str]) -> Entry {
        let all = self.entries();
        let hit = all.iter().find(|e| {
            e.status == status as c_int
                && e.category == category
                && needles.iter().all(|n| e.message.contains(n))
        });
        match hit {
            Some(e) => {
                assert_eq!(e.env, self.addr(), "componentEnvironment did not come back");
                e.clone()
            }
            None => panic!(
                "no {status:?} message in category {category} containing {needles:?}; logged: {all:#?}"
            ),
        }
    }
    #[track_caller]
    fn expect_error(&self, needles: &[&str]) -> Entry {
        self.expect(Status::Error, "logStatusError", needles)
    }
    fn count_errors(&self) -> usize {
        self.entries()
            .iter()
            .filter(|e| e.status == Status::Error as c_int)
            .count()
    }
}

unsafe fn string(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        CStr::from_ptr(p).to_string_lossy().into_owned()
    }
}

/// The logger as a non-variadic C function (the FMU passes no variadic arguments: its
/// messages are preformatted, with '%' escaped).
extern "C" fn record_log(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    if env.is_null() {
        return; // nothing is recorded: a test expecting the message fails
    }
    // SAFETY: every test passes a live `Log` as componentEnvironment.
    let log = unsafe { &*(env as *const Log) };
    let e = unsafe {
        Entry {
            env: env as usize,
            instance: string(instance),
            status,
            category: string(category),
            message: string(message).replace("%%", "%"),
        }
    };
    if let Ok(mut v) = log.entries.lock() {
        v.push(e);
    }
}

type PlainLogger = extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char);
/// `fmi2CallbackLogger` without the Option.
type CLogger =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);
/// A named call for table-driven tests.
type Case<'a> = (&'static str, Box<dyn Fn() -> Status + 'a>);

fn logger() -> Fmi2CallbackLogger {
    let f: PlainLogger = record_log;
    // SAFETY: same ABI for the fixed arguments; the FMU passes no variadic ones (how fmpy's
    // ctypes logger works too).
    Some(unsafe { std::mem::transmute::<PlainLogger, CLogger>(f) })
}

fn callbacks(log: &Log) -> Box<Fmi2CallbackFunctions> {
    Box::new(Fmi2CallbackFunctions {
        logger: logger(),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: log as *const Log as *mut c_void,
    })
}

// ---- the FMUs, from the registry ---------------------------------------------------------

#[derive(Clone, Copy)]
struct Fmu {
    id: &'static str,
    guid: &'static str,
    vars: &'static [VarInfo],
    exp: DefaultExperiment,
}

impl From<&'static FmuEntry> for Fmu {
    fn from(e: &'static FmuEntry) -> Fmu {
        Fmu {
            id: e.model_identifier,
            guid: e.guid,
            vars: e.variables,
            exp: e.default_experiment,
        }
    }
}

/// Every FMU of the library, in registry order.
fn all() -> impl Iterator<Item = Fmu> {
    registry::FMUS.iter().map(Fmu::from)
}

/// The FMU with this modelIdentifier (for the tests of one mechanism).
#[track_caller]
fn fmu(id: &str) -> Fmu {
    registry::find_by_identifier(id)
        .unwrap_or_else(|| panic!("no FMU {id} in the registry"))
        .into()
}
fn standard() -> Fmu {
    fmu("RollerScrew")
}
fn inverted() -> Fmu {
    fmu("InvertedRollerScrew")
}
fn two_stage() -> Fmu {
    fmu("TwoStageRollerScrew")
}

impl Fmu {
    #[track_caller]
    fn info(&self, name: &str) -> &'static VarInfo {
        self.vars
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{} has no variable {name}", self.id))
    }
    fn vr(&self, name: &str) -> u32 {
        self.info(name).vr
    }
    /// Value references of every output of type `ty`.
    fn outputs(&self, ty: VarType) -> Vec<u32> {
        self.vars
            .iter()
            .filter(|v| v.ty == ty && v.causality == Causality::Output)
            .map(|v| v.vr)
            .collect()
    }
}

// ---- an instance -----------------------------------------------------------------------------

struct Inst {
    c: Fmi2Component,
    fmu: Fmu,
    // Both outlive the instance: `Drop::drop` frees it before the fields are dropped.
    _funcs: Box<Fmi2CallbackFunctions>,
    log: Box<Log>,
}

impl Drop for Inst {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

impl Inst {
    #[track_caller]
    fn new(fmu: Fmu) -> Inst {
        Self::named(fmu, "instance")
    }

    #[track_caller]
    fn named(fmu: Fmu, name: &str) -> Inst {
        let log = Box::<Log>::default();
        let funcs = callbacks(&log);
        let name = CString::new(name).unwrap();
        let guid = CString::new(fmu.guid).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                c"file:///nonexistent/resources".as_ptr(),
                &*funcs,
                FMI2_FALSE,
                FMI2_FALSE,
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate failed: {:#?}", log.entries());
        Inst {
            c,
            fmu,
            _funcs: funcs,
            log,
        }
    }

    fn setup(&self, stop: Option<f64>) -> Status {
        unsafe {
            fmi2SetupExperiment(
                self.c,
                FMI2_FALSE,
                0.0,
                self.fmu.exp.start,
                stop.is_some() as Fmi2Boolean,
                stop.unwrap_or(0.0),
            )
        }
    }

    /// setupExperiment, enter and exit initialization mode, each fmi2OK.
    #[track_caller]
    fn init(&self, stop: Option<f64>) {
        assert_eq!(self.setup(stop), Status::Ok, "{:#?}", self.log.entries());
        assert_eq!(
            unsafe { fmi2EnterInitializationMode(self.c) },
            Status::Ok,
            "{:#?}",
            self.log.entries()
        );
        // The two-stage defaults warn at initialization that their thread contacts are
        // truncated at the rated load (issue 23, seed 003's crest heights): fmi2Warning,
        // with no other warning.
        let status = unsafe { fmi2ExitInitializationMode(self.c) };
        let entries = self.log.entries();
        let truncation_only = entries
            .iter()
            .filter(|e| e.status == Status::Warning as c_int)
            .all(|e| e.message.contains("runs past the crest"));
        assert!(
            status == Status::Ok || (status == Status::Warning && truncation_only),
            "{status:?}: {entries:#?}"
        );
    }

    fn step(&self, t: f64, h: f64) -> Status {
        unsafe { fmi2DoStep(self.c, t, h, FMI2_TRUE) }
    }

    /// `n` steps of `dt` from `t0`, communication points `t0 + k dt` as fmpy computes them.
    #[track_caller]
    fn run(&self, t0: f64, n: usize, dt: f64) {
        for k in 0..n {
            let t = t0 + k as f64 * dt;
            assert_eq!(
                self.step(t, dt),
                Status::Ok,
                "step {k} at {t}: {:#?}",
                self.log.entries()
            );
        }
    }

    fn get_real_vr(&self, vr: u32) -> (Status, f64) {
        let mut x = f64::NAN;
        let s = unsafe { fmi2GetReal(self.c, &vr, 1, &mut x) };
        (s, x)
    }

    #[track_caller]
    fn real(&self, name: &str) -> f64 {
        let (s, x) = self.get_real_vr(self.fmu.vr(name));
        assert_eq!(s, Status::Ok, "get {name}: {:#?}", self.log.entries());
        x
    }

    #[track_caller]
    fn integer(&self, name: &str) -> i32 {
        let vr = self.fmu.vr(name);
        let mut x = -12345;
        let s = unsafe { fmi2GetInteger(self.c, &vr, 1, &mut x) };
        assert_eq!(s, Status::Ok, "get {name}: {:#?}", self.log.entries());
        x
    }

    fn set_real(&self, name: &str, x: f64) -> Status {
        let vr = self.fmu.vr(name);
        unsafe { fmi2SetReal(self.c, &vr, 1, &x) }
    }

    fn set_integer(&self, name: &str, x: i32) -> Status {
        let vr = self.fmu.vr(name);
        unsafe { fmi2SetInteger(self.c, &vr, 1, &x) }
    }

    fn set_boolean(&self, name: &str, x: bool) -> Status {
        let vr = self.fmu.vr(name);
        let b = x as Fmi2Boolean;
        unsafe { fmi2SetBoolean(self.c, &vr, 1, &b) }
    }

    /// fmi2GetRealStatus(fmi2LastSuccessfulTime).
    #[track_caller]
    fn time(&self) -> f64 {
        let mut t = f64::NAN;
        let s = unsafe { fmi2GetRealStatus(self.c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) };
        assert_eq!(s, Status::Ok, "{:#?}", self.log.entries());
        t
    }

    /// Every Real and Integer output, as bits (for bit-identity comparisons).
    #[track_caller]
    fn outputs(&self) -> Vec<u64> {
        let rv = self.fmu.outputs(VarType::Real);
        let iv = self.fmu.outputs(VarType::Integer);
        let mut r = vec![f64::NAN; rv.len()];
        let mut i = vec![0; iv.len()];
        unsafe {
            assert_eq!(
                fmi2GetReal(self.c, rv.as_ptr(), rv.len(), r.as_mut_ptr()),
                Status::Ok
            );
            assert_eq!(
                fmi2GetInteger(self.c, iv.as_ptr(), iv.len(), i.as_mut_ptr()),
                Status::Ok
            );
        }
        assert!(r.iter().all(|x| x.is_finite()), "{r:?}");
        r.iter()
            .map(|x| x.to_bits())
            .chain(i.iter().map(|&x| x as u64))
            .collect()
    }

    /// `n` steps of `dt` from `t0`, the outputs after each.
    #[track_caller]
    fn trajectory(&self, t0: f64, n: usize, dt: f64) -> Vec<Vec<u64>> {
        (0..n)
            .map(|k| {
                let t = t0 + k as f64 * dt;
                assert_eq!(self.step(t, dt), Status::Ok, "{:#?}", self.log.entries());
                self.outputs()
            })
            .collect()
    }

    #[track_caller]
    fn reset(&self) {
        assert_eq!(unsafe { fmi2Reset(self.c) }, Status::Ok);
        self.log.clear();
    }

    #[track_caller]
    fn get_state(&self) -> Fmi2FmuState {
        let mut s: Fmi2FmuState = null_mut();
        assert_eq!(
            unsafe { fmi2GetFMUstate(self.c, &mut s) },
            Status::Ok,
            "{:#?}",
            self.log.entries()
        );
        assert!(!s.is_null());
        s
    }

    #[track_caller]
    fn serialize(&self, s: Fmi2FmuState) -> Vec<u8> {
        let mut n = 0usize;
        assert_eq!(
            unsafe { fmi2SerializedFMUstateSize(self.c, s, &mut n) },
            Status::Ok
        );
        assert!(n > 0);
        let mut buf = vec![0u8; n];
        assert_eq!(
            unsafe { fmi2SerializeFMUstate(self.c, s, buf.as_mut_ptr() as *mut Fmi2Byte, n) },
            Status::Ok,
            "{:#?}",
            self.log.entries()
        );
        buf
    }

    fn deserialize(&self, bytes: &[u8], s: &mut Fmi2FmuState) -> Status {
        unsafe {
            fmi2DeSerializeFMUstate(self.c, bytes.as_ptr() as *const Fmi2Byte, bytes.len(), s)
        }
    }
}

fn rpm(x: f64) -> f64 {
    x * 2.0 * PI / 60.0
}

#[track_caller]
fn assert_rel(actual: f64, expected: f64, rel: f64, what: &str) {
    let err = (actual - expected).abs() / expected.abs().max(f64::MIN_POSITIVE);
    assert!(
        err <= rel,
        "{what}: {actual} vs {expected} (relative error {err:e} > {rel:e})"
    );
}

/// Runs the default experiment like fmpy: points start + n dt up to the stop time.
#[track_caller]
fn run_default_experiment(inst: &Inst) -> usize {
    let e = inst.fmu.exp;
    inst.init(Some(e.stop));
    let mut n = 0usize;
    let mut t = e.start;
    while t + 0.5 * e.step < e.stop {
        assert_eq!(
            inst.step(t, e.step),
            Status::Ok,
            "step {n} at {t}: {:#?}",
            inst.log.entries()
        );
        n += 1;
        t = e.start + n as f64 * e.step;
    }
    assert_rel(inst.time(), e.stop, 1e-12, "last successful time");
    n
}

// ---- 1. fmi2Instantiate refuses what it cannot serve -----------------------------------------

unsafe fn instantiate_raw(
    name: *const c_char,
    ty: c_int,
    guid: *const c_char,
    funcs: *const Fmi2CallbackFunctions,
) -> Fmi2Component {
    fmi2Instantiate(name, ty, guid, null(), funcs, FMI2_FALSE, FMI2_FALSE)
}

#[test]
fn instantiate_refuses_wrong_guid_type_functions_and_name() {
    let log = Box::<Log>::default();
    let funcs = callbacks(&log);
    let guid = CString::new(inverted().guid).unwrap();

    // Wrong GUID: NULL and an error naming the GUID.
    let wrong = c"{00000000-1111-2222-3333-444444444444}";
    let c =
        unsafe { instantiate_raw(c"fmu".as_ptr(), FMI2_CO_SIMULATION, wrong.as_ptr(), &*funcs) };
    assert!(c.is_null());
    let e = log.expect_error(&["{00000000-1111-2222-3333-444444444444}", "GUID"]);
    assert_eq!(e.instance, "fmu");
    for fmu in all() {
        assert!(e.message.contains(fmu.id), "{}: {}", fmu.id, e.message);
    }

    // Model Exchange: NULL, with a reason.
    log.clear();
    let c =
        unsafe { instantiate_raw(c"fmu".as_ptr(), FMI2_MODEL_EXCHANGE, guid.as_ptr(), &*funcs) };
    assert!(c.is_null());
    log.expect_error(&["fmuType", "Co-Simulation"]);

    // An unknown fmuType.
    log.clear();
    let c = unsafe { instantiate_raw(c"fmu".as_ptr(), 7, guid.as_ptr(), &*funcs) };
    assert!(c.is_null());
    log.expect_error(&["fmuType 7"]);

    // NULL callback struct: NULL, no crash (and nobody to tell).
    let c = unsafe { instantiate_raw(c"fmu".as_ptr(), FMI2_CO_SIMULATION, guid.as_ptr(), null()) };
    assert!(c.is_null());

    // Empty and NULL instance names.
    log.clear();
    let c = unsafe { instantiate_raw(c"".as_ptr(), FMI2_CO_SIMULATION, guid.as_ptr(), &*funcs) };
    assert!(c.is_null());
    log.expect_error(&["instanceName"]);
    log.clear();
    let c = unsafe { instantiate_raw(null(), FMI2_CO_SIMULATION, guid.as_ptr(), &*funcs) };
    assert!(c.is_null());
    log.expect_error(&["instanceName"]);

    // NULL GUID.
    log.clear();
    let c = unsafe { instantiate_raw(c"fmu".as_ptr(), FMI2_CO_SIMULATION, null(), &*funcs) };
    assert!(c.is_null());
    log.expect_error(&["fmuGUID"]);

    // No logger at all: refusals and errors still must not crash.
    let silent = Fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: null_mut(),
    };
    let c =
        unsafe { instantiate_raw(c"fmu".as_ptr(), FMI2_CO_SIMULATION, wrong.as_ptr(), &silent) };
    assert!(c.is_null());
    let c = unsafe { instantiate_raw(c"fmu".as_ptr(), FMI2_CO_SIMULATION, guid.as_ptr(), &silent) };
    assert!(!c.is_null());
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 1e-3, FMI2_TRUE), Status::Error);
        fmi2FreeInstance(c);
    }

    // Each GUID of the registry instantiates its own model.
    let mut n = 0;
    for fmu in all() {
        let inst = Inst::new(fmu);
        assert_eq!(inst.log.count_errors(), 0);
        n += 1;
    }
    assert_eq!(n, registry::FMUS.len());
}

#[test]
fn every_registered_fmu_runs_through_the_exports() {
    // What an importer sees of any FMU of the registry: its GUID instantiates it, a short
    // run from its default start time succeeds, every output is readable and finite.
    for fmu in all() {
        let inst = Inst::new(fmu);
        inst.init(None);
        inst.run(fmu.exp.start, 5, 1e-3);
        assert_eq!(inst.outputs().len(), {
            let o = |ty| fmu.outputs(ty).len();
            o(VarType::Real) + o(VarType::Integer)
        });
        assert_eq!(
            inst.log.count_errors(),
            0,
            "{}: {:#?}",
            fmu.id,
            inst.log.entries()
        );
    }
}

#[test]
fn messages_reach_the_right_instance_environment_and_debug_categories() {
    let a = Inst::named(inverted(), "a");
    let b = Inst::named(inverted(), "b");
    assert_eq!(a.step(0.0, 1e-3), Status::Error);
    let e = a.log.expect_error(&["fmi2DoStep", "Instantiated"]);
    assert_eq!(e.instance, "a");
    assert!(b.log.entries().is_empty(), "{:#?}", b.log.entries());

    // logCalls is off unless loggingOn and the category are enabled.
    b.init(None);
    assert!(b.log.entries().is_empty(), "{:#?}", b.log.entries());
    let cats = [c"logCalls".as_ptr()];
    assert_eq!(
        unsafe { fmi2SetDebugLogging(b.c, FMI2_TRUE, cats.len(), cats.as_ptr()) },
        Status::Ok
    );
    assert_eq!(b.step(0.0, 1e-3), Status::Ok);
    let e = b.log.expect(Status::Ok, "logCalls", &["fmi2DoStep"]);
    assert_eq!(e.instance, "b");
    // Unknown categories: a warning that names them.
    let cats = [c"logNoSuchThing".as_ptr()];
    assert_eq!(
        unsafe { fmi2SetDebugLogging(b.c, FMI2_TRUE, 1, cats.as_ptr()) },
        Status::Warning
    );
    b.log
        .expect(Status::Warning, "logStatusWarning", &["logNoSuchThing"]);
    // n > 0 with a NULL array is an error, not a crash.
    assert_eq!(
        unsafe { fmi2SetDebugLogging(b.c, FMI2_TRUE, 2, null()) },
        Status::Error
    );
    b.log.expect_error(&["fmi2SetDebugLogging", "NULL"]);
}

// ---- 2. the default experiment of each FMU ---------------------------------------------------

#[test]
fn happy_path_inverted() {
    let inst = Inst::new(inverted());
    run_default_experiment(&inst);
    let w = inst.real("drive.speed");
    assert_rel(w, rpm(1200.0), 1e-9, "drive.speed");
    // Seed 001: omega_p = (k_m + 2) / (2 (k_m + 1)) omega_n with k_m = d_s / d_r = 3. The
    // roller-level model's speeds are states: the orbit creeps a little behind the kinematics
    // while the nut-side flanks slide (0.06 %; means: src/bindings/roller_screws/tests.rs); the
    // gears hold spin = 3 orbit.
    let orbit = inst.real("rollerOrbitSpeed");
    assert_rel(orbit, 0.625 * w, 2e-3, "orbit");
    assert_rel(inst.real("rollerSpinSpeed"), 3.0 * orbit, 1e-4, "spin");
    // The cage floats in the journal clearance: its speed wanders about the orbit speed.
    assert_rel(inst.real("cageSpeed"), 0.625 * w, 1e-2, "cage");
    // Seed 001's thread forces, 3625 N screw side and 3846 N nut side in the paper; ours on
    // both flanks of a side (the comparison: fmu-pack/doc/validation.md).
    let (fs, fnut) = (inst.real("screwContactForce"), inst.real("nutContactForce"));
    assert!(
        fs > 2500.0 && fnut > 2500.0 && fs < 4500.0 && fnut < 4500.0,
        "{fs} {fnut}"
    );
    // One roller per phase group (three): roller 9 is in roller 3's group, and the stage's
    // force is the groups' mean.
    assert_rel(
        inst.real("roller[9].nutContactForce"),
        inst.real("roller[3].nutContactForce"),
        1e-12,
        "roller 9",
    );
    let groups: f64 = (1..=3)
        .map(|k| inst.real(&format!("roller[{k}].nutContactForce")))
        .sum();
    assert_rel(groups / 3.0, fnut, 1e-9, "mean of the groups");
    // A ramp of 0.1 s turns w T / 2, then 0.1 s at full speed.
    assert_rel(inst.real("drive.angle"), w * 0.15, 1e-9, "drive.angle");
    let lead = inst.real("lead");
    assert_rel(lead, 4.5e-3, 1e-12, "lead");
    let (x, xr, e) = (
        inst.real("load.position"),
        inst.real("rigidPosition"),
        inst.real("transmissionError"),
    );
    assert_rel(xr, lead * w * 0.15 / (2.0 * PI), 1e-9, "rigidPosition");
    assert!(x > 0.01, "load.position {x}");
    // The nut body between its bearing and the engagement stretches by F L / (E A), A the
    // ring between the nut's root and outer diameters, L from the support to the position.
    let member = inst.real("memberDeflection");
    let hf = inst.real("dedendumRatio") * inst.real("pitch");
    let d_root =
        inst.real("screwPitchDiameter") + 2.0 * inst.real("rollerPitchDiameter") + 2.0 * hf;
    let area = PI / 4.0 * (inst.real("nutOuterDiameter").powi(2) - d_root * d_root);
    let l = inst.real("stroke.startPosition") + x - inst.real("memberSupportPosition");
    let by_hand = 20e3 * l / (inst.real("material.youngsModulus") * area);
    assert_rel(member, by_hand, 2e-2, "memberDeflection");
    // The screw lags by that and by the threads' deflection under the 20 kN applied: for a
    // curve F ~ u^p with 1 <= p <= 3/2 (linear teeth and bodies, Hertz), u = p F / k_tangent.
    let lag = -(e + member) * inst.real("axialStiffness") / 20e3;
    assert!(
        (1.0..=1.5).contains(&lag),
        "transmissionError {e}: {lag} F / k"
    );
    assert!(x < xr, "load.position {x} vs rigidPosition {xr}");
    assert_eq!(unsafe { fmi2Terminate(inst.c) }, Status::Ok);
    // Values stay readable after termination.
    assert_rel(inst.real("drive.speed"), w, 0.0, "after terminate");
    let mut terminated = -1;
    assert_eq!(
        unsafe { fmi2GetBooleanStatus(inst.c, FMI2_TERMINATED, &mut terminated) },
        Status::Ok
    );
    assert_eq!(terminated, FMI2_FALSE);
    assert_eq!(inst.log.count_errors(), 0, "{:#?}", inst.log.entries());
}

#[test]
fn happy_path_standard() {
    let inst = Inst::new(standard());
    run_default_experiment(&inst);
    let w = inst.real("drive.speed");
    assert_rel(w, inst.real("drive.speedCommand"), 1e-9, "drive.speed");
    assert_rel(w, rpm(1200.0), 1e-9, "drive.speed");
    let (ds, dr) = (
        inst.real("screwPitchDiameter"),
        inst.real("rollerPitchDiameter"),
    );
    // Seed 003: omega_c = omega_s d_s / (2 (d_s + d_r)), the orbit lagging by the rollers'
    // creep while the screw-side flanks slide (0.55 %, src/bindings/roller_screws/tests.rs).
    assert_rel(
        inst.real("rollerOrbitSpeed"),
        w * ds / (2.0 * (ds + dr)),
        1e-2,
        "orbit",
    );
    let (x, xr, e) = (
        inst.real("load.position"),
        inst.real("rigidPosition"),
        inst.real("transmissionError"),
    );
    assert!(x > 0.0, "load.position {x}");
    // Rigid kinematics of the nut: lead = screw starts x pitch per screw turn; a ramp of
    // 0.1 s turns w T / 2, then 0.1 s at full speed.
    let lead = inst.integer("screwStarts") as f64 * inst.real("pitch");
    assert_rel(inst.real("drive.angle"), w * 0.15, 1e-9, "drive.angle");
    assert_rel(xr, lead * w * 0.15 / (2.0 * PI), 1e-9, "rigidPosition");
    // The nut lags by the threads' deflection under the 20 kN applied (u = p F / k, 1 <= p <=
    // 3/2), more by the flank friction: the sliding screw side's friction loads the nut side's
    // back flank and raises the flank forces by up to (1 + mu) / (1 - mu), mu = 0.1.
    // The screw shaft between its thrust bearing and the nut adds F L / (E A), A its root
    // section (solid), L from the support to the position.
    let member = inst.real("memberDeflection");
    let d_root = ds - 2.0 * inst.real("dedendumRatio") * inst.real("pitch");
    let area = PI / 4.0 * d_root * d_root;
    let l = inst.real("stroke.startPosition") + x - inst.real("memberSupportPosition");
    let by_hand = 20e3 * l / (inst.real("material.youngsModulus") * area);
    assert_rel(member, by_hand, 2e-2, "memberDeflection");
    let lag = -(e + member) * inst.real("axialStiffness") / 20e3;
    assert!(
        (1.0..=1.5 * 1.1 / 0.9).contains(&lag),
        "transmissionError {e}: {lag} F / k"
    );
    assert!(inst.integer("solver.stepCount") > 0);
    assert_eq!(unsafe { fmi2Terminate(inst.c) }, Status::Ok);
    assert_eq!(inst.log.count_errors(), 0, "{:#?}", inst.log.entries());
}

#[test]
fn happy_path_two_stage() {
    let inst = Inst::new(two_stage());
    run_default_experiment(&inst);
    let w = inst.real("drive.speed");
    assert_rel(w, 800f64.to_radians(), 1e-9, "drive.speed");
    // Seed 003: stage 1 carrier at 300 deg/s for a screw at 800 deg/s.
    // (the orbit creeps behind it by 0.1 % while the screw-side flanks slide).
    assert_rel(
        inst.real("stage1.rollerOrbitSpeed"),
        300f64.to_radians(),
        5e-3,
        "stage1 orbit",
    );
    let (x, x1) = (
        inst.real("load.position"),
        inst.real("intermediate.position"),
    );
    assert!(x > x1 && x1 > 0.0, "load {x}, intermediate {x1}");
    let (xr, e) = (inst.real("rigidPosition"), inst.real("transmissionError"));
    // Rigid kinematics: the push rod advances by both stages' leads per primary turn; the
    // 0.9 s ramp turns w T / 2, then 1.8 s at full speed.
    let leads: f64 = ["stage1.", "stage2."]
        .iter()
        .map(|s| inst.integer(&format!("{s}screwStarts")) as f64 * inst.real(&format!("{s}pitch")))
        .sum();
    assert_rel(
        inst.real("drive.angle"),
        w * (2.7 - 0.45),
        1e-9,
        "drive.angle",
    );
    assert_rel(
        xr,
        leads * w * (2.7 - 0.45) / (2.0 * PI),
        1e-9,
        "rigidPosition",
    );
    // The push rod lags at least by both stages' thread deflections in series under the
    // 100 kN applied (u >= F / k_tangent for F ~ u^p, p >= 1); bearing and hexagon add more.
    let threads =
        100e3 / inst.real("stage1.axialStiffness") + 100e3 / inst.real("stage2.axialStiffness");
    assert!(-e >= threads, "transmissionError {e} vs threads {threads}");
    assert_eq!(unsafe { fmi2Terminate(inst.c) }, Status::Ok);
    assert_eq!(inst.log.count_errors(), 0, "{:#?}", inst.log.entries());
}

// ---- 3. the state machine --------------------------------------------------------------------

/// After an illegal call: fmi2Reset, then a clean run from scratch.
#[track_caller]
fn reset_and_run_again(inst: &Inst) {
    inst.reset();
    inst.init(Some(0.01));
    inst.run(0.0, 10, 1e-3);
    assert_rel(inst.time(), 0.01, 1e-12, "time after rerun");
    assert!(inst.real("drive.angle") > 0.0);
    assert_eq!(inst.log.count_errors(), 0, "{:#?}", inst.log.entries());
}

#[test]
fn illegal_call_order_is_an_error_with_a_message() {
    let inst = Inst::new(inverted());

    // fmi2DoStep before initialization.
    assert_eq!(inst.step(0.0, 1e-3), Status::Error);
    inst.log.expect_error(&["fmi2DoStep", "Instantiated"]);
    reset_and_run_again(&inst);

    // fmi2ExitInitializationMode without fmi2EnterInitializationMode.
    inst.reset();
    assert_eq!(inst.setup(None), Status::Ok);
    assert_eq!(unsafe { fmi2ExitInitializationMode(inst.c) }, Status::Error);
    inst.log
        .expect_error(&["fmi2ExitInitializationMode", "Instantiated"]);
    reset_and_run_again(&inst);

    // fmi2SetupExperiment after initialization (in initialization mode and after).
    inst.reset();
    assert_eq!(inst.setup(None), Status::Ok);
    assert_eq!(unsafe { fmi2EnterInitializationMode(inst.c) }, Status::Ok);
    assert_eq!(inst.setup(None), Status::Error);
    inst.log
        .expect_error(&["fmi2SetupExperiment", "InitializationMode"]);
    reset_and_run_again(&inst);
    assert_eq!(inst.setup(None), Status::Error);
    inst.log
        .expect_error(&["fmi2SetupExperiment", "StepComplete"]);
    reset_and_run_again(&inst);

    // fmi2EnterInitializationMode twice.
    inst.reset();
    assert_eq!(unsafe { fmi2EnterInitializationMode(inst.c) }, Status::Ok);
    assert_eq!(
        unsafe { fmi2EnterInitializationMode(inst.c) },
        Status::Error
    );
    inst.log.expect_error(&["fmi2EnterInitializationMode"]);
    reset_and_run_again(&inst);

    // A fixed parameter after initialization.
    let pitch = inst.real("pitch");
    assert_eq!(inst.set_real("pitch", 2e-3), Status::Error);
    inst.log.expect_error(&["fmi2SetReal", "pitch", "Fixed"]);
    assert_eq!(inst.real("pitch"), pitch, "refused set changed the value");
    reset_and_run_again(&inst);

    // A fixed Integer and Boolean parameter after initialization.
    assert_eq!(inst.set_integer("rollerCount", 8), Status::Error);
    inst.log.expect_error(&["fmi2SetInteger", "rollerCount"]);
    reset_and_run_again(&inst);
    assert_eq!(inst.set_boolean("drive.torqueDriven", true), Status::Error);
    inst.log
        .expect_error(&["fmi2SetBoolean", "drive.torqueDriven"]);
    reset_and_run_again(&inst);

    // An output, after initialization and before.
    assert_eq!(inst.set_real("load.position", 1.0), Status::Error);
    inst.log.expect_error(&["load.position", "Output"]);
    reset_and_run_again(&inst);
    inst.reset();
    assert_eq!(inst.set_real("drive.speed", 1.0), Status::Error);
    inst.log.expect_error(&["drive.speed", "Output"]);
    // A calculated parameter.
    inst.reset();
    assert_eq!(inst.set_real("lead", 1.0), Status::Error);
    inst.log.expect_error(&["lead", "CalculatedParameter"]);

    // A get in the Instantiated state.
    inst.reset();
    let (s, _) = inst.get_real_vr(inst.fmu.vr("load.position"));
    assert_eq!(s, Status::Error);
    inst.log.expect_error(&["fmi2GetReal", "Instantiated"]);
    reset_and_run_again(&inst);

    // After fmi2Terminate no more steps.
    assert_eq!(unsafe { fmi2Terminate(inst.c) }, Status::Ok);
    assert_eq!(inst.step(0.01, 1e-3), Status::Error);
    inst.log.expect_error(&["fmi2DoStep", "Terminated"]);
    reset_and_run_again(&inst);

    // Wrong type for a value reference, and a value reference that does not exist.
    let vr = inst.fmu.vr("rollerCount");
    let mut x = 0.0;
    assert_eq!(
        unsafe { fmi2GetReal(inst.c, &vr, 1, &mut x) },
        Status::Error
    );
    inst.log.expect_error(&["rollerCount", "Integer"]);
    reset_and_run_again(&inst);
    let vr = 9999;
    assert_eq!(
        unsafe { fmi2GetReal(inst.c, &vr, 1, &mut x) },
        Status::Error
    );
    inst.log.expect_error(&["9999"]);
    reset_and_run_again(&inst);
    let vr = 0;
    assert_eq!(
        unsafe { fmi2GetReal(inst.c, &vr, 1, &mut x) },
        Status::Error
    );
    inst.log.expect_error(&["value reference 0"]);
    reset_and_run_again(&inst);
}

#[test]
fn an_error_is_sticky_until_reset() {
    let inst = Inst::new(inverted());
    inst.init(None);
    assert_eq!(inst.set_real("load.position", 1.0), Status::Error);
    // The standard: after fmi2Error the simulation cannot go on without a reset or restore.
    assert_eq!(inst.step(0.0, 1e-3), Status::Error);
    inst.log.expect_error(&["fmi2DoStep", "Error"]);
    // Values remain readable for diagnosis.
    let _ = inst.real("load.position");
    reset_and_run_again(&inst);
}

// ---- 4. NULL pointers and zero lengths -------------------------------------------------------

#[test]
fn zero_length_calls_with_null_pointers_are_ok() {
    let inst = Inst::new(inverted());
    // Setters are allowed from instantiation on.
    unsafe {
        assert_eq!(fmi2SetReal(inst.c, null(), 0, null()), Status::Ok);
        assert_eq!(fmi2SetInteger(inst.c, null(), 0, null()), Status::Ok);
        assert_eq!(fmi2SetBoolean(inst.c, null(), 0, null()), Status::Ok);
        assert_eq!(fmi2SetString(inst.c, null(), 0, null()), Status::Ok);
    }
    inst.init(None);
    inst.run(0.0, 5, 1e-3);
    let before = inst.outputs();
    unsafe {
        assert_eq!(fmi2GetReal(inst.c, null(), 0, null_mut()), Status::Ok);
        assert_eq!(fmi2GetInteger(inst.c, null(), 0, null_mut()), Status::Ok);
        assert_eq!(fmi2GetBoolean(inst.c, null(), 0, null_mut()), Status::Ok);
        assert_eq!(fmi2GetString(inst.c, null(), 0, null_mut()), Status::Ok);
        assert_eq!(fmi2SetReal(inst.c, null(), 0, null()), Status::Ok);
        assert_eq!(fmi2SetInteger(inst.c, null(), 0, null()), Status::Ok);
        assert_eq!(fmi2SetBoolean(inst.c, null(), 0, null()), Status::Ok);
        assert_eq!(fmi2SetString(inst.c, null(), 0, null()), Status::Ok);
        assert_eq!(
            fmi2SetDebugLogging(inst.c, FMI2_FALSE, 0, null()),
            Status::Ok
        );
    }
    assert_eq!(inst.outputs(), before);
    assert_eq!(inst.log.count_errors(), 0, "{:#?}", inst.log.entries());
    inst.run(0.005, 5, 1e-3);
}

#[test]
fn nonzero_length_with_null_pointers_is_an_error() {
    let inst = Inst::new(inverted());
    inst.init(None);
    let vr = inst.fmu.vr("load.position");
    let mut x = 0.0;
    let cases: Vec<Case> = vec![
        (
            "fmi2GetReal",
            Box::new(|| unsafe { fmi2GetReal(inst.c, null(), 1, &mut 0.0) }),
        ),
        (
            "fmi2GetReal",
            Box::new(|| unsafe { fmi2GetReal(inst.c, &vr, 1, null_mut()) }),
        ),
        (
            "fmi2GetInteger",
            Box::new(|| unsafe { fmi2GetInteger(inst.c, null(), 2, null_mut()) }),
        ),
        (
            "fmi2GetBoolean",
            Box::new(|| unsafe { fmi2GetBoolean(inst.c, null(), 1, null_mut()) }),
        ),
        (
            "fmi2GetString",
            Box::new(|| unsafe { fmi2GetString(inst.c, null(), 1, null_mut()) }),
        ),
        (
            "fmi2SetReal",
            Box::new(|| unsafe { fmi2SetReal(inst.c, null(), 1, &1.0) }),
        ),
        (
            "fmi2SetReal",
            Box::new(|| unsafe { fmi2SetReal(inst.c, &vr, 1, null()) }),
        ),
        (
            "fmi2SetInteger",
            Box::new(|| unsafe { fmi2SetInteger(inst.c, null(), 3, null()) }),
        ),
        (
            "fmi2SetBoolean",
            Box::new(|| unsafe { fmi2SetBoolean(inst.c, null(), 1, null()) }),
        ),
        (
            "fmi2SetString",
            Box::new(|| unsafe { fmi2SetString(inst.c, null(), 1, null()) }),
        ),
        (
            "fmi2GetFMUstate",
            Box::new(|| unsafe { fmi2GetFMUstate(inst.c, null_mut()) }),
        ),
        (
            "fmi2FreeFMUstate",
            Box::new(|| unsafe { fmi2FreeFMUstate(inst.c, null_mut()) }),
        ),
        (
            "fmi2GetRealStatus",
            Box::new(|| unsafe {
                fmi2GetRealStatus(inst.c, FMI2_LAST_SUCCESSFUL_TIME, null_mut())
            }),
        ),
        (
            "fmi2GetBooleanStatus",
            Box::new(|| unsafe { fmi2GetBooleanStatus(inst.c, FMI2_TERMINATED, null_mut()) }),
        ),
        (
            "fmi2DeSerializeFMUstate",
            Box::new(|| unsafe { fmi2DeSerializeFMUstate(inst.c, null(), 100, &mut null_mut()) }),
        ),
    ];
    for (name, call) in &cases {
        inst.reset();
        inst.init(None);
        assert_eq!(call(), Status::Error, "{name}");
        inst.log.expect_error(&[name, "NULL"]);
    }
    // The string variables that do not exist.
    inst.reset();
    inst.init(None);
    let mut sv: Fmi2String = null();
    assert_eq!(
        unsafe { fmi2GetString(inst.c, &vr, 1, &mut sv) },
        Status::Error
    );
    inst.log.expect_error(&["no String variables"]);
    inst.reset();
    inst.init(None);
    assert_eq!(unsafe { fmi2GetReal(inst.c, &vr, 1, &mut x) }, Status::Ok);
}

#[test]
fn null_component_is_an_error_everywhere() {
    let c: Fmi2Component = null_mut();
    let vr = 1u32;
    let mut x = 0.0;
    let mut i = 0;
    let mut s: Fmi2FmuState = null_mut();
    let mut n = 0usize;
    let mut st = Status::Ok;
    let mut buf = [0 as Fmi2Byte; 16];
    unsafe {
        let all = [
            fmi2SetDebugLogging(c, FMI2_TRUE, 0, null()),
            fmi2SetupExperiment(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0),
            fmi2EnterInitializationMode(c),
            fmi2ExitInitializationMode(c),
            fmi2DoStep(c, 0.0, 1e-3, FMI2_TRUE),
            fmi2CancelStep(c),
            fmi2Terminate(c),
            fmi2Reset(c),
            fmi2GetReal(c, &vr, 1, &mut x),
            fmi2GetInteger(c, &vr, 1, &mut i),
            fmi2GetBoolean(c, &vr, 1, &mut i),
            fmi2GetString(c, null(), 0, null_mut()),
            fmi2SetReal(c, &vr, 1, &x),
            fmi2SetInteger(c, &vr, 1, &i),
            fmi2SetBoolean(c, &vr, 1, &i),
            fmi2SetString(c, null(), 0, null()),
            fmi2GetFMUstate(c, &mut s),
            fmi2SetFMUstate(c, s),
            fmi2FreeFMUstate(c, &mut s),
            fmi2SerializedFMUstateSize(c, s, &mut n),
            fmi2SerializeFMUstate(c, s, buf.as_mut_ptr(), buf.len()),
            fmi2DeSerializeFMUstate(c, buf.as_ptr(), buf.len(), &mut s),
            fmi2GetDirectionalDerivative(c, null(), 0, null(), 0, null(), null_mut()),
            fmi2SetRealInputDerivatives(c, null(), 0, null(), null()),
            fmi2GetRealOutputDerivatives(c, null(), 0, null(), null_mut()),
            fmi2GetStatus(c, FMI2_DO_STEP_STATUS, &mut st),
            fmi2GetRealStatus(c, FMI2_LAST_SUCCESSFUL_TIME, &mut x),
            fmi2GetIntegerStatus(c, 0, &mut i),
            fmi2GetBooleanStatus(c, FMI2_TERMINATED, &mut i),
            fmi2GetStringStatus(c, FMI2_PENDING_STATUS, null_mut()),
            fmi2SetTime(c, 0.0),
            fmi2GetDerivatives(c, null_mut(), 0),
        ];
        for (k, r) in all.iter().enumerate() {
            assert_eq!(*r, Status::Error, "call {k}");
        }
        assert!(s.is_null());
        fmi2FreeInstance(null_mut());
    }
    // Instances are unaffected by all that.
    let inst = Inst::new(inverted());
    inst.init(None);
    inst.run(0.0, 2, 1e-3);
}

// ---- 5. refused inputs change nothing --------------------------------------------------------

#[test]
fn nan_and_out_of_range_values_are_refused_atomically() {
    let inst = Inst::new(inverted());
    inst.init(None);
    inst.run(0.0, 10, 1e-3);
    let cmd = inst.real("drive.speedCommand");
    let force = inst.real("load.force");
    let saved = inst.get_state();

    // NaN input: refused, value unchanged (readable in the error state, and via the state).
    assert_eq!(inst.set_real("drive.speedCommand", f64::NAN), Status::Error);
    inst.log
        .expect_error(&["fmi2SetReal", "drive.speedCommand", "NaN"]);
    assert_eq!(inst.real("drive.speedCommand").to_bits(), cmd.to_bits());
    assert_eq!(unsafe { fmi2SetFMUstate(inst.c, saved) }, Status::Ok);
    assert_eq!(inst.real("drive.speedCommand").to_bits(), cmd.to_bits());
    inst.run(0.01, 2, 1e-3);
    assert!(inst.real("drive.speed").is_finite());

    // Infinity too.
    assert_eq!(
        inst.set_real("load.force", f64::NEG_INFINITY),
        Status::Error
    );
    inst.log.expect_error(&["load.force", "inf"]);
    assert_eq!(unsafe { fmi2SetFMUstate(inst.c, saved) }, Status::Ok);

    // An array whose second value is bad changes nothing, not even the first.
    let vrs = [inst.fmu.vr("drive.speedCommand"), inst.fmu.vr("load.force")];
    let vals = [50.0, f64::NAN];
    assert_eq!(
        unsafe { fmi2SetReal(inst.c, vrs.as_ptr(), 2, vals.as_ptr()) },
        Status::Error
    );
    assert_eq!(inst.real("drive.speedCommand").to_bits(), cmd.to_bits());
    assert_eq!(inst.real("load.force").to_bits(), force.to_bits());
    assert_eq!(unsafe { fmi2SetFMUstate(inst.c, saved) }, Status::Ok);
    // ... and likewise when the second value reference is wrong.
    let vrs = [
        inst.fmu.vr("drive.speedCommand"),
        inst.fmu.vr("load.position"),
    ];
    let vals = [50.0, 1.0];
    assert_eq!(
        unsafe { fmi2SetReal(inst.c, vrs.as_ptr(), 2, vals.as_ptr()) },
        Status::Error
    );
    assert_eq!(inst.real("drive.speedCommand").to_bits(), cmd.to_bits());
    assert_eq!(unsafe { fmi2SetFMUstate(inst.c, saved) }, Status::Ok);

    // A tunable parameter out of its range is refused and keeps its value; a valid tunable
    // change is accepted and takes effect. (No tunable parameter can make the model
    // inconsistent within its range today; Instance::set re-validates after every tunable
    // change all the same.)
    let c = inst.real("axialDamping");
    assert_eq!(inst.set_real("axialDamping", -1.0), Status::Error);
    inst.log
        .expect_error(&["fmi2SetReal", "axialDamping", "minimum"]);
    assert_eq!(inst.real("axialDamping").to_bits(), c.to_bits());
    assert_eq!(unsafe { fmi2SetFMUstate(inst.c, saved) }, Status::Ok);
    assert_eq!(inst.set_real("axialDamping", 2.0 * c), Status::Ok);
    assert_eq!(inst.real("axialDamping"), 2.0 * c);
    inst.run(0.01, 2, 1e-3);

    // Integers above their maximum, below their minimum; reals below their minimum.
    inst.reset();
    assert_eq!(inst.set_integer("rollerCount", 100), Status::Error);
    inst.log.expect_error(&["rollerCount", "100", "maximum"]);
    inst.reset();
    assert_eq!(inst.set_integer("rollerCount", 0), Status::Error);
    inst.log.expect_error(&["rollerCount", "minimum"]);
    inst.reset();
    assert_eq!(inst.set_real("load.mass", -1.0), Status::Error);
    inst.log.expect_error(&["load.mass", "minimum"]);
    // An array of integers with the bad value second, in the Instantiated state: nothing
    // changes (read back in the error state, where getters are allowed for diagnosis).
    inst.reset();
    let vrs = [inst.fmu.vr("rollerGearTeeth"), inst.fmu.vr("rollerCount")];
    let vals = [16, 100];
    assert_eq!(
        unsafe { fmi2SetInteger(inst.c, vrs.as_ptr(), 2, vals.as_ptr()) },
        Status::Error
    );
    assert_eq!(inst.integer("rollerGearTeeth"), 15);
    assert_eq!(inst.integer("rollerCount"), 9);
    // ... and after reset and a fresh initialization the defaults are in force.
    inst.reset();
    inst.init(None);
    assert_eq!(inst.integer("rollerGearTeeth"), 15);
    assert_eq!(inst.integer("rollerCount"), 9);
    let mut saved = saved;
    assert_eq!(unsafe { fmi2FreeFMUstate(inst.c, &mut saved) }, Status::Ok);
    assert!(saved.is_null());
}

// ---- 6. the fmi2DoStep contract --------------------------------------------------------------

#[test]
fn do_step_contract() {
    let inst = Inst::new(inverted());

    // A communication point that is not the FMU's time.
    inst.init(None);
    assert_eq!(inst.step(1e-3, 1e-3), Status::Error);
    inst.log
        .expect_error(&["fmi2DoStep", "currentCommunicationPoint"]);
    inst.reset();
    inst.init(None);
    inst.run(0.0, 3, 1e-3);
    assert_eq!(inst.step(2e-3, 1e-3), Status::Error, "a step repeated");
    inst.log.expect_error(&["does not match"]);
    inst.reset();
    inst.init(None);
    assert_eq!(inst.step(f64::NAN, 1e-3), Status::Error);
    inst.log.expect_error(&["currentCommunicationPoint"]);

    // Non-positive or non-finite step sizes.
    for h in [0.0, -1e-3, f64::NAN, f64::INFINITY, -0.0] {
        inst.reset();
        inst.init(None);
        assert_eq!(inst.step(0.0, h), Status::Error, "h = {h}");
        inst.log.expect_error(&["communicationStepSize"]);
    }

    // Past a defined stop time, and exactly onto it.
    inst.reset();
    inst.init(Some(0.01));
    assert_eq!(inst.step(0.0, 0.02), Status::Error);
    inst.log.expect_error(&["stop time"]);
    inst.reset();
    inst.init(Some(0.01));
    inst.run(0.0, 9, 1e-3);
    assert_eq!(inst.step(0.009, 1.01e-3), Status::Error);
    inst.log.expect_error(&["stop time"]);
    inst.reset();
    inst.init(Some(0.01));
    inst.run(0.0, 10, 1e-3);
    assert_eq!(inst.step(0.01, 1e-3), Status::Error, "beyond the stop time");
    // Without a stop time there is no limit.
    inst.reset();
    inst.init(None);
    assert_eq!(inst.step(0.0, 0.05), Status::Ok);

    // Drift of a few ULPs in the communication point is accepted.
    inst.reset();
    inst.init(None);
    inst.run(0.0, 1, 1e-3);
    let t = inst.time();
    let drifted = t * (1.0 + 1e-15);
    assert_ne!(drifted, t);
    assert_eq!(
        inst.step(drifted, 1e-3),
        Status::Ok,
        "{:#?}",
        inst.log.entries()
    );
    let t = inst.time();
    let drifted = t * (1.0 - 1e-15);
    assert_ne!(drifted, t);
    assert_eq!(
        inst.step(drifted, 1e-3),
        Status::Ok,
        "{:#?}",
        inst.log.entries()
    );

    // Variable step sizes; the time lands exactly on t + h.
    inst.reset();
    inst.init(None);
    let mut t = inst.time();
    assert_eq!(t, 0.0);
    for h in [1e-4, 3.7e-4, 1e-3, 7e-6, 2.5e-3, 1e-9, 4.2e-4, 1e-2] {
        assert_eq!(inst.step(t, h), Status::Ok, "h = {h}");
        let now = inst.time();
        assert_eq!(now.to_bits(), (t + h).to_bits(), "time after a step of {h}");
        t = now;
    }
    assert!(inst.real("drive.angle") > 0.0);
    let mut x = 0.0;
    assert_eq!(
        unsafe { fmi2GetRealStatus(inst.c, FMI2_DO_STEP_STATUS, &mut x) },
        Status::Error
    );
    inst.log
        .expect_error(&["fmi2GetRealStatus", "fmi2LastSuccessfulTime"]);

    // A start time other than zero.
    inst.reset();
    unsafe {
        assert_eq!(
            fmi2SetupExperiment(inst.c, FMI2_TRUE, 1e-6, 10.0, FMI2_TRUE, 10.01),
            Status::Ok
        );
        assert_eq!(fmi2EnterInitializationMode(inst.c), Status::Ok);
        assert_eq!(fmi2ExitInitializationMode(inst.c), Status::Ok);
    }
    assert_eq!(inst.time(), 10.0);
    inst.run(10.0, 10, 1e-3);
    assert_rel(inst.time(), 10.01, 1e-12, "time");
    assert_eq!(inst.step(10.01, 1e-3), Status::Error);

    // Invalid experiments.
    inst.reset();
    assert_eq!(
        unsafe { fmi2SetupExperiment(inst.c, FMI2_FALSE, 0.0, 1.0, FMI2_TRUE, 0.5) },
        Status::Error
    );
    inst.log.expect_error(&["stopTime"]);
    inst.reset();
    assert_eq!(
        unsafe { fmi2SetupExperiment(inst.c, FMI2_FALSE, 0.0, f64::NAN, FMI2_FALSE, 0.0) },
        Status::Error
    );
    inst.reset();
    assert_eq!(
        unsafe { fmi2SetupExperiment(inst.c, FMI2_TRUE, -1.0, 0.0, FMI2_FALSE, 0.0) },
        Status::Error
    );
    inst.log.expect_error(&["tolerance"]);
}

// ---- 7. FMU state ----------------------------------------------------------------------------

#[test]
fn fmu_state_get_set_restores_bit_identically() {
    let inst = Inst::new(inverted());
    inst.init(Some(0.2));
    let dt = 1e-4;
    // Into the ramp, where everything moves.
    inst.run(0.0, 100, dt);
    let t0 = inst.time();
    let s = inst.get_state();
    let at_save = inst.outputs();
    let first = inst.trajectory(t0, 50, dt);
    assert_ne!(first.last().unwrap(), &at_save);

    assert_eq!(unsafe { fmi2SetFMUstate(inst.c, s) }, Status::Ok);
    assert_eq!(inst.time().to_bits(), t0.to_bits());
    assert_eq!(inst.outputs(), at_save);
    let second = inst.trajectory(t0, 50, dt);
    assert_eq!(first, second, "restored continuation differs");

    // A state is reusable, and can be overwritten in place by fmi2GetFMUstate.
    assert_eq!(unsafe { fmi2SetFMUstate(inst.c, s) }, Status::Ok);
    assert_eq!(inst.trajectory(t0, 50, dt), first);
    let mut s2 = s;
    assert_eq!(unsafe { fmi2GetFMUstate(inst.c, &mut s2) }, Status::Ok);
    assert_eq!(
        s2, s,
        "fmi2GetFMUstate with a non-NULL state must overwrite it"
    );
    let t1 = inst.time();
    let third = inst.trajectory(t1, 10, dt);
    assert_eq!(unsafe { fmi2SetFMUstate(inst.c, s) }, Status::Ok);
    assert_eq!(inst.trajectory(t1, 10, dt), third);

    // Restoring across fmi2Terminate and fmi2Reset.
    assert_eq!(unsafe { fmi2Terminate(inst.c) }, Status::Ok);
    assert_eq!(unsafe { fmi2SetFMUstate(inst.c, s) }, Status::Ok);
    assert_eq!(inst.trajectory(t1, 10, dt), third);
    assert_eq!(unsafe { fmi2Reset(inst.c) }, Status::Ok);
    assert_eq!(unsafe { fmi2SetFMUstate(inst.c, s) }, Status::Ok);
    assert_eq!(inst.trajectory(t1, 10, dt), third);

    // fmi2FreeFMUstate sets the pointer to NULL; a stale copy is refused, not dereferenced.
    let stale = s;
    let mut s = s;
    assert_eq!(unsafe { fmi2FreeFMUstate(inst.c, &mut s) }, Status::Ok);
    assert!(s.is_null());
    assert_eq!(
        unsafe { fmi2FreeFMUstate(inst.c, &mut s) },
        Status::Ok,
        "freeing NULL"
    );
    assert_eq!(unsafe { fmi2SetFMUstate(inst.c, stale) }, Status::Error);
    inst.log.expect_error(&["fmi2SetFMUstate", "FMU state"]);
    assert_eq!(inst.log.count_errors(), 1, "{:#?}", inst.log.entries());
}

#[test]
fn fmu_state_serializes_into_a_fresh_instance() {
    let dt = 1e-4;
    let a = Inst::new(inverted());
    a.init(Some(0.2));
    a.run(0.0, 800, dt);
    let t0 = a.time();
    let s = a.get_state();
    let bytes = a.serialize(s);
    let first = a.trajectory(t0, 50, dt);

    // A fresh instance, initialized on its own, then given the state.
    let b = Inst::new(inverted());
    b.init(None);
    b.run(0.0, 3, 1e-3);
    let mut sb: Fmi2FmuState = null_mut();
    assert_eq!(
        b.deserialize(&bytes, &mut sb),
        Status::Ok,
        "{:#?}",
        b.log.entries()
    );
    assert!(!sb.is_null());
    assert_eq!(unsafe { fmi2SetFMUstate(b.c, sb) }, Status::Ok);
    assert_eq!(b.time().to_bits(), t0.to_bits());
    assert_eq!(
        b.trajectory(t0, 50, dt),
        first,
        "continuation after deserialize differs"
    );
    // The stop time came with the state.
    let t = b.time();
    let n_left = ((0.2 - t) / dt).round() as usize;
    b.run(t, n_left, dt);
    assert_eq!(
        b.step(b.time(), dt),
        Status::Error,
        "stop time restored with the state"
    );
    // Re-serializing gives the same bytes.
    assert_eq!(b.serialize(sb), bytes);
    assert_eq!(b.log.count_errors(), 1);

    // A buffer too small for the state.
    let c = Inst::new(inverted());
    c.init(None);
    let sc = c.get_state();
    let mut small = vec![0u8; 8];
    assert_eq!(
        unsafe { fmi2SerializeFMUstate(c.c, sc, small.as_mut_ptr() as *mut Fmi2Byte, small.len()) },
        Status::Error
    );
    c.log.expect_error(&["fmi2SerializeFMUstate", "too small"]);
    // Sizes and serialization of pointers this instance did not hand out.
    c.reset();
    let mut n = 0;
    assert_eq!(
        unsafe { fmi2SerializedFMUstateSize(c.c, sb, &mut n) },
        Status::Error,
        "another instance's state"
    );
    c.log.expect_error(&["fmi2SerializedFMUstateSize"]);
}

#[test]
fn corrupt_truncated_or_foreign_serialized_states_are_refused() {
    let a = Inst::new(inverted());
    a.init(None);
    a.run(0.0, 20, 1e-3);
    let s = a.get_state();
    let bytes = a.serialize(s);
    let good = a.outputs();

    let b = Inst::new(inverted());
    b.init(None);
    let mut sb: Fmi2FmuState = null_mut();

    // One byte flipped anywhere: refused with a message, no crash.
    for pos in [0, 9, 20, bytes.len() / 2, bytes.len() - 9, bytes.len() - 1] {
        let mut bad = bytes.clone();
        bad[pos] ^= 0x5a;
        b.log.clear();
        assert_eq!(b.deserialize(&bad, &mut sb), Status::Error, "byte {pos}");
        assert!(sb.is_null());
        b.log.expect_error(&["fmi2DeSerializeFMUstate", "corrupt"]);
    }
    // Truncated, at every length that matters, and empty.
    for len in [
        0,
        1,
        8,
        23,
        24,
        40,
        bytes.len() / 2,
        bytes.len() - 8,
        bytes.len() - 1,
    ] {
        b.log.clear();
        assert_eq!(
            b.deserialize(&bytes[..len], &mut sb),
            Status::Error,
            "length {len}"
        );
        assert!(sb.is_null());
        b.log.expect_error(&["fmi2DeSerializeFMUstate"]);
    }
    b.log.clear();
    assert_eq!(
        unsafe { fmi2DeSerializeFMUstate(b.c, null(), 0, &mut sb) },
        Status::Error
    );
    b.log.expect_error(&["too short"]);
    // Trailing bytes.
    let mut long = bytes.clone();
    long.push(0);
    assert_eq!(b.deserialize(&long, &mut sb), Status::Error);

    // Consistent checksum, but invalid contents: still refused (not trusted blindly).
    let reseal = |mut body: Vec<u8>| {
        let sum = checksum(&body);
        body.extend_from_slice(&sum.to_le_bytes());
        body
    };
    let body = bytes[..bytes.len() - 8].to_vec();
    assert_eq!(
        b.deserialize(&reseal(body.clone()), &mut sb),
        Status::Ok,
        "resealed original"
    );
    assert_eq!(unsafe { fmi2FreeFMUstate(b.c, &mut sb) }, Status::Ok);
    assert!(sb.is_null());
    let glen = u32::from_le_bytes(body[12..16].try_into().unwrap()) as usize;
    let phase_at = 16 + glen;
    let mut m = body.clone();
    m[phase_at] = 200; // unknown phase
    b.log.clear();
    assert_eq!(b.deserialize(&reseal(m), &mut sb), Status::Error);
    b.log.expect_error(&["phase"]);
    let mut m = body.clone();
    m[8..12].copy_from_slice(&99u32.to_le_bytes()); // format version
    b.log.clear();
    assert_eq!(b.deserialize(&reseal(m), &mut sb), Status::Error);
    b.log.expect_error(&["version"]);
    let mut m = body.clone();
    let plen_at = phase_at + 1 + 1 + 8 + 8;
    m[plen_at..plen_at + 8].copy_from_slice(&u64::MAX.to_le_bytes()); // absurd payload length
    b.log.clear();
    assert_eq!(b.deserialize(&reseal(m), &mut sb), Status::Error);
    b.log.expect_error(&["truncated"]);
    let mut m = body.clone();
    m[12..16].copy_from_slice(&u32::MAX.to_le_bytes()); // absurd GUID length
    assert_eq!(b.deserialize(&reseal(m), &mut sb), Status::Error);
    assert!(sb.is_null());

    // After all those errors, the good bytes still restore the good state in `b`.
    assert_eq!(
        b.deserialize(&bytes, &mut sb),
        Status::Ok,
        "{:#?}",
        b.log.entries()
    );
    assert_eq!(unsafe { fmi2SetFMUstate(b.c, sb) }, Status::Ok);
    assert_eq!(b.outputs(), good);
    b.run(0.02, 2, 1e-3);

    // A state of the inverted FMU, serialized or in memory, refused by the standard FMU.
    let std_ = Inst::new(standard());
    std_.init(None);
    let mut ss: Fmi2FmuState = null_mut();
    assert_eq!(std_.deserialize(&bytes, &mut ss), Status::Error);
    assert!(ss.is_null());
    std_.log
        .expect_error(&["fmi2DeSerializeFMUstate", inverted().guid]);
    std_.reset();
    std_.init(None);
    assert_eq!(unsafe { fmi2SetFMUstate(std_.c, s) }, Status::Error);
    std_.log.expect_error(&["fmi2SetFMUstate"]);

    // Garbage and NULL state pointers.
    for p in [0xdead_beef_usize as Fmi2FmuState, null_mut(), a.c] {
        a.log.clear();
        assert_eq!(unsafe { fmi2SetFMUstate(a.c, p) }, Status::Error, "{p:?}");
        a.log.expect_error(&["fmi2SetFMUstate"]);
        assert_eq!(unsafe { fmi2SetFMUstate(a.c, s) }, Status::Ok);
    }
    let mut garbage = 0x1234_5678_usize as Fmi2FmuState;
    assert_eq!(
        unsafe { fmi2FreeFMUstate(a.c, &mut garbage) },
        Status::Error
    );
    assert_eq!(garbage as usize, 0x1234_5678);
    let mut n = 0;
    assert_eq!(
        unsafe { fmi2SerializedFMUstateSize(a.c, 0xdead_beef_usize as Fmi2FmuState, &mut n) },
        Status::Error
    );
    let mut g = 0xdead_beef_usize as Fmi2FmuState;
    assert_eq!(unsafe { fmi2GetFMUstate(a.c, &mut g) }, Status::Error);
}

#[test]
fn fmu_state_deserializes_into_a_new_instance_and_its_parameters_win() {
    let dt = 1e-4;
    let a = Inst::new(inverted());
    a.init(Some(0.2));
    a.run(0.0, 100, dt);
    let t0 = a.time();
    let s = a.get_state();
    let bytes = a.serialize(s);
    let at_save = a.outputs();
    let first = a.trajectory(t0, 50, dt);

    // Into an instance only instantiated (no plant yet): built from the state, and on
    // bit for bit.
    let b = Inst::new(inverted());
    let mut sb: Fmi2FmuState = null_mut();
    assert_eq!(
        b.deserialize(&bytes, &mut sb),
        Status::Ok,
        "{:#?}",
        b.log.entries()
    );
    assert_eq!(unsafe { fmi2SetFMUstate(b.c, sb) }, Status::Ok);
    assert_eq!(b.time().to_bits(), t0.to_bits());
    assert_eq!(b.outputs(), at_save);
    assert_eq!(
        b.trajectory(t0, 50, dt),
        first,
        "restored into a new instance"
    );

    // Into the same instance after its parameters were changed (reset, another load mass
    // and fewer engaged threads, initialized and run): the state's parameters win, the plant
    // is built from them, and the run goes on as the saved one did.
    a.reset();
    assert_eq!(a.set_real("load.mass", 8.0), Status::Ok);
    assert_eq!(a.set_integer("engagedThreads", 10), Status::Ok);
    a.init(Some(0.2));
    a.run(0.0, 100, dt);
    assert_ne!(
        a.outputs(),
        at_save,
        "the changed parameters change the run"
    );
    let mut sa: Fmi2FmuState = null_mut();
    assert_eq!(
        a.deserialize(&bytes, &mut sa),
        Status::Ok,
        "{:#?}",
        a.log.entries()
    );
    assert_eq!(unsafe { fmi2SetFMUstate(a.c, sa) }, Status::Ok);
    assert_eq!(a.real("load.mass"), 5.0);
    assert_eq!(a.integer("engagedThreads"), 12);
    assert_eq!(a.outputs(), at_save);
    assert_eq!(
        a.trajectory(t0, 50, dt),
        first,
        "restored over changed parameters"
    );
    // And again into that instance, whose plant is now the state's: the same.
    assert_eq!(a.deserialize(&bytes, &mut sa), Status::Ok);
    assert_eq!(unsafe { fmi2SetFMUstate(a.c, sa) }, Status::Ok);
    assert_eq!(
        a.trajectory(t0, 50, dt),
        first,
        "restored sharing the plant"
    );

    // A variable map claiming one value more or one fewer, resealed with a valid
    // checksum: refused with a message.
    let glen = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let n = inverted().vars.len();
    // The values' table length and bitmap length (varints of the state codec).
    let mut prefix = Vec::new();
    physics::ode::codec::put(&mut prefix, &(n as u32, n.div_ceil(8)));
    // magic, version, GUID, phase, stop flag, stop, start, payload length, the two lengths.
    let map = 16 + glen + 1 + 1 + 8 + 8 + 8 + prefix.len();
    assert_eq!(bytes[map - prefix.len()..map], prefix[..]);
    for set in [true, false] {
        let mut body = bytes[..bytes.len() - 8].to_vec();
        let k = (0..n)
            .find(|&k| (body[map + k / 8] & (1 << (k % 8)) != 0) != set)
            .unwrap();
        body[map + k / 8] ^= 1 << (k % 8);
        let sum = checksum(&body);
        body.extend_from_slice(&sum.to_le_bytes());
        b.log.clear();
        let mut sx: Fmi2FmuState = null_mut();
        assert_eq!(
            b.deserialize(&body, &mut sx),
            Status::Error,
            "bit set: {set}"
        );
        assert!(sx.is_null());
        b.log.expect_error(&["fmi2DeSerializeFMUstate"]);
    }
}

// ---- 8. many instances on many threads -------------------------------------------------------

fn inverted_to_50ms() -> Vec<u64> {
    let inst = Inst::new(inverted());
    inst.init(Some(0.05));
    inst.run(0.0, 500, 1e-4);
    assert_rel(inst.time(), 0.05, 1e-12, "time");
    assert_eq!(inst.log.count_errors(), 0);
    inst.outputs()
}

#[test]
fn many_instances_on_many_threads_agree() {
    let reference = inverted_to_50ms();
    let barrier = std::sync::Barrier::new(8);
    let results: Vec<Vec<u64>> = std::thread::scope(|sc| {
        let handles: Vec<_> = (0..8)
            .map(|k| {
                let barrier = &barrier;
                sc.spawn(move || {
                    // Interleave errors on other instances: they must not leak into ours.
                    let noisy = Inst::named(inverted(), &format!("noisy{k}"));
                    barrier.wait();
                    let _ = noisy.step(1.0, -1.0);
                    let r = inverted_to_50ms();
                    noisy.log.expect_error(&["fmi2DoStep"]);
                    assert!(noisy
                        .log
                        .entries()
                        .iter()
                        .all(|e| e.instance == format!("noisy{k}")));
                    r
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (k, r) in results.iter().enumerate() {
        assert_eq!(r, &reference, "thread {k}");
    }
}

/// A GearPair continuation sweep in its chaotic range (seed 000 study's parameters): the
/// frequency ratio tuned between steps, every output bitwise; chaos amplifies any cross-talk.
fn gear_pair_sweep() -> Vec<u64> {
    let inst = Inst::new(fmu("GearPair"));
    for (name, x) in [
        ("dampingRatio", 0.03),
        ("stiffnessVariation", 0.0),
        ("meanForce", 0.15),
        ("excitationForce", 0.3),
    ] {
        assert_eq!(inst.set_real(name, x), Status::Ok);
    }
    inst.init(None);
    let mut t = 0.0;
    for k in 0..8 {
        let w = 0.9 + 0.02 * k as f64;
        assert_eq!(inst.set_real("frequencyRatio", w), Status::Ok);
        let period = 2.0 * std::f64::consts::PI / w;
        for _ in 0..20 {
            assert_eq!(
                inst.step(t, period),
                Status::Ok,
                "{:#?}",
                inst.log.entries()
            );
            t += period;
        }
    }
    assert!(inst.integer("solver.events") > 100);
    inst.outputs()
}

#[test]
fn gear_pair_instances_on_many_threads_agree_and_refuse_bad_tuning() {
    let reference = gear_pair_sweep();
    let results: Vec<Vec<u64>> = std::thread::scope(|sc| {
        let handles: Vec<_> = (0..6).map(|_| sc.spawn(gear_pair_sweep)).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (k, r) in results.iter().enumerate() {
        assert_eq!(r, &reference, "thread {k}");
    }
    // Tuning while stepping: an excitation out of its range and a fixed parameter are errors
    // with the variable's name; the instance then takes only reads, reset and free.
    let inst = Inst::new(fmu("GearPair"));
    inst.init(None);
    assert_eq!(inst.step(0.0, 1.0), Status::Ok);
    assert_eq!(inst.set_real("stiffnessVariation", 1.0), Status::Error);
    inst.log.expect_error(&["stiffnessVariation"]);
    assert_eq!(inst.step(1.0, 1.0), Status::Error);
    inst.reset();
    inst.init(None);
    assert_eq!(inst.step(0.0, 1.0), Status::Ok);
    assert_eq!(inst.set_real("x0", 0.0), Status::Error);
    inst.log.expect_error(&["x0"]);
}

// ---- 9. capabilities this FMU does not have --------------------------------------------------

#[test]
fn model_exchange_and_undeclared_functions_are_errors_with_a_message() {
    let inst = Inst::new(inverted());
    let (mut b, mut b2, mut x, mut i, mut st) = (0, 0, [0.0; 4], 0, Status::Ok);
    let (bp, b2p, xp, ip, stp) = (
        &mut b as *mut Fmi2Boolean,
        &mut b2 as *mut Fmi2Boolean,
        x.as_mut_ptr(),
        &mut i as *mut Fmi2Integer,
        &mut st as *mut Status,
    );
    let me: Vec<Case> = vec![
        (
            "fmi2SetTime",
            Box::new(|| unsafe { fmi2SetTime(inst.c, 0.0) }),
        ),
        (
            "fmi2GetDerivatives",
            Box::new(|| unsafe { fmi2GetDerivatives(inst.c, xp, 4) }),
        ),
        (
            "fmi2EnterEventMode",
            Box::new(|| unsafe { fmi2EnterEventMode(inst.c) }),
        ),
        (
            "fmi2NewDiscreteStates",
            Box::new(|| unsafe { fmi2NewDiscreteStates(inst.c, null_mut()) }),
        ),
        (
            "fmi2EnterContinuousTimeMode",
            Box::new(|| unsafe { fmi2EnterContinuousTimeMode(inst.c) }),
        ),
        (
            "fmi2CompletedIntegratorStep",
            Box::new(|| unsafe { fmi2CompletedIntegratorStep(inst.c, FMI2_TRUE, bp, b2p) }),
        ),
        (
            "fmi2SetContinuousStates",
            Box::new(|| unsafe { fmi2SetContinuousStates(inst.c, xp, 4) }),
        ),
        (
            "fmi2GetEventIndicators",
            Box::new(|| unsafe { fmi2GetEventIndicators(inst.c, xp, 0) }),
        ),
        (
            "fmi2GetContinuousStates",
            Box::new(|| unsafe { fmi2GetContinuousStates(inst.c, xp, 4) }),
        ),
        (
            "fmi2GetNominalsOfContinuousStates",
            Box::new(|| unsafe { fmi2GetNominalsOfContinuousStates(inst.c, xp, 4) }),
        ),
    ];
    for (name, call) in &me {
        inst.reset();
        inst.init(None);
        assert_eq!(call(), Status::Error, "{name}");
        inst.log.expect_error(&[name, "Model Exchange"]);
    }
    let cs: Vec<Case> = vec![
        (
            "fmi2GetDirectionalDerivative",
            Box::new(|| unsafe {
                fmi2GetDirectionalDerivative(inst.c, null(), 0, null(), 0, null(), null_mut())
            }),
        ),
        (
            "fmi2SetRealInputDerivatives",
            Box::new(|| unsafe { fmi2SetRealInputDerivatives(inst.c, null(), 0, null(), null()) }),
        ),
        (
            "fmi2GetRealOutputDerivatives",
            Box::new(|| unsafe {
                fmi2GetRealOutputDerivatives(inst.c, null(), 0, null(), null_mut())
            }),
        ),
        (
            "fmi2CancelStep",
            Box::new(|| unsafe { fmi2CancelStep(inst.c) }),
        ),
        (
            "fmi2GetIntegerStatus",
            Box::new(|| unsafe { fmi2GetIntegerStatus(inst.c, 0, ip) }),
        ),
        // Status kinds of the wrong type for the function.
        (
            "fmi2GetStatus",
            Box::new(|| unsafe { fmi2GetStatus(inst.c, FMI2_LAST_SUCCESSFUL_TIME, stp) }),
        ),
        (
            "fmi2GetStringStatus",
            Box::new(|| unsafe { fmi2GetStringStatus(inst.c, FMI2_TERMINATED, null_mut()) }),
        ),
        (
            "fmi2GetBooleanStatus",
            Box::new(|| unsafe { fmi2GetBooleanStatus(inst.c, FMI2_DO_STEP_STATUS, bp) }),
        ),
    ];
    for (name, call) in &cs {
        inst.reset();
        inst.init(None);
        assert_eq!(call(), Status::Error, "{name}");
        inst.log.expect_error(&[name]);
    }
    // The instance still works after a reset.
    reset_and_run_again(&inst);

    // A status that exists but that the slave cannot give (no asynchronous step is ever
    // pending) is fmi2Discard, not fmi2Error (FMI 2.0, 2.1.3 and 4.2.3: "If a status is
    // required which cannot be retrieved by the slave it returns fmi2Discard"); the instance
    // goes on stepping.
    inst.reset();
    inst.init(None);
    inst.run(0.0, 3, 1e-3);
    let t = inst.time();
    assert_eq!(
        unsafe { fmi2GetStatus(inst.c, FMI2_DO_STEP_STATUS, stp) },
        Status::Discard
    );
    inst.log.expect(
        Status::Discard,
        "logStatusDiscard",
        &["fmi2GetStatus", "fmi2DoStepStatus"],
    );
    let mut pending: Fmi2String = null();
    assert_eq!(
        unsafe { fmi2GetStringStatus(inst.c, FMI2_PENDING_STATUS, &mut pending) },
        Status::Discard
    );
    inst.log.expect(
        Status::Discard,
        "logStatusDiscard",
        &["fmi2GetStringStatus"],
    );
    assert_eq!(inst.log.count_errors(), 0, "{:#?}", inst.log.entries());
    assert_eq!(inst.step(t, 1e-3), Status::Ok, "{:#?}", inst.log.entries());
    // ... but in a state where status queries are not allowed it is an error.
    inst.reset();
    assert_eq!(
        unsafe { fmi2GetStatus(inst.c, FMI2_DO_STEP_STATUS, stp) },
        Status::Error
    );
    inst.log.expect_error(&["fmi2GetStatus", "Instantiated"]);

    let platform = unsafe { CStr::from_ptr(fmi2GetTypesPlatform()) };
    assert_eq!(platform.to_str().unwrap(), "default");
    let version = unsafe { CStr::from_ptr(fmi2GetVersion()) };
    assert_eq!(version.to_str().unwrap(), "2.0");
}

// ---- 10. torque-driven -----------------------------------------------------------------------

#[test]
fn torque_driven_run_accelerates_against_the_load() {
    let inst = Inst::new(inverted());
    // The unbounded acceleration passes the default envelope (stroke, whirling speed, speed
    // factor), whose warnings would turn the steps' status into fmi2Warning: a long nut and
    // limits out of the way (the envelope has tests of its own).
    let roomy = |inst: &Inst| {
        assert_eq!(inst.set_real("nutLength", 1.0), Status::Ok);
        assert_eq!(inst.set_real("stroke.startPosition", 0.5), Status::Ok);
        assert_eq!(inst.set_real("speed.supportFactor", 100.0), Status::Ok);
        assert_eq!(inst.set_real("speed.speedFactorLimit", 1e4), Status::Ok);
    };
    roomy(&inst);
    assert_eq!(inst.set_boolean("drive.torqueDriven", true), Status::Ok);
    assert_eq!(inst.set_real("drive.torqueCommand", 20.0), Status::Ok);
    inst.init(Some(0.2));
    let vr = inst.fmu.vr("drive.torqueDriven");
    let mut b = -1;
    assert_eq!(
        unsafe { fmi2GetBoolean(inst.c, &vr, 1, &mut b) },
        Status::Ok
    );
    assert_eq!(b, FMI2_TRUE);
    // Which way the drive must run: the load torque at the nut F L / 2 pi, with the lead
    // L = n_n P of the threads (computed here, not read), takes F L / (2 pi eta) of drive
    // torque forward with the flank friction and gives back F L eta' / (2 pi) when it drives
    // the screw back (eta, eta' the closed-form efficiencies the FMU reports). 20 N m is above
    // the first, so the drive accelerates forward; 5 N m (below) is under the second, so the
    // load runs it back.
    let lead = inst.integer("nutStarts") as f64 * inst.real("pitch");
    assert_rel(inst.real("lead"), lead, 1e-15, "lead = nutStarts pitch");
    let load_torque = -inst.real("load.force") * lead / (2.0 * PI);
    let (eta, eta_back) = (
        inst.real("energy.forwardEfficiency"),
        inst.real("energy.backDrivenEfficiency"),
    );
    assert!(
        load_torque / eta < 20.0 && load_torque * eta_back > 5.0,
        "forward {} N m, back-driven {} N m",
        load_torque / eta,
        load_torque * eta_back
    );
    eprintln!(
        "torque needed forward {:.3} N m, given back {:.3} N m",
        load_torque / eta,
        load_torque * eta_back
    );
    // The default dynamics.model is the roller level (1): in torque causality it applies to
    // the drive the command times the ramp factor (the cubic STEP 3 z^2 - 2 z^3 of the 0.1 s
    // ramp), and reports it as drive.torque. What the drive receives is checked through the
    // work: energy.driveWork, integrated inside the FMU at every integrator step, against the
    // work of the command times that STEP computed here over the sampled drive.speed
    // (trapezoidal rule on the 1e-4 s points: measured 3.4e-7 from the FMU's, so 1e-5; a
    // command applied without the ramp, or 1 % off, is far outside). The mid-ramp point checks
    // ramp.factor itself.
    assert_eq!(inst.integer("dynamics.model"), 1);
    let duration = inst.real("ramp.duration");
    assert_rel(duration, 0.1, 0.0, "ramp.duration");
    let applied = |t: f64| {
        let z = (t / duration).clamp(0.0, 1.0);
        20.0 * z * z * (3.0 - 2.0 * z)
    };
    let (dt, mut work, mut reported) = (1e-4, 0.0, 0.0);
    let (mut power, mut reported_power) = (0.0, 0.0);
    for k in 0..2000 {
        let t = k as f64 * dt;
        assert_eq!(inst.step(t, dt), Status::Ok, "{:#?}", inst.log.entries());
        let w = inst.real("drive.speed");
        let (p, q) = (applied(t + dt) * w, inst.real("drive.torque") * w);
        work += 0.5 * (power + p) * dt;
        reported += 0.5 * (reported_power + q) * dt;
        (power, reported_power) = (p, q);
        if k + 1 == 300 {
            let z = 0.03 / duration;
            assert_rel(
                inst.real("ramp.factor"),
                z * z * (3.0 - 2.0 * z),
                1e-12,
                "ramp.factor mid-ramp",
            );
        }
    }
    let drive_work = inst.real("energy.driveWork");
    eprintln!(
        "drive work: FMU {drive_work} J, command times STEP over the speed {work} J, \
         drive.torque over the speed {reported} J"
    );
    assert_rel(drive_work, work, 1e-5, "drive work of the ramped command");
    // drive.torque reports that torque: its work over the same points is the same.
    assert_rel(drive_work, reported, 1e-5, "drive work of drive.torque");
    let (w, v) = (inst.real("drive.speed"), inst.real("load.velocity"));
    assert!(w > 0.0, "drive.speed {w}");
    assert!(v > 0.0, "load.velocity {v}");
    assert!(inst.real("drive.angle") > 0.0);
    assert!(inst.real("load.position") > 0.0);
    // After the ramp: the full command.
    assert_rel(
        inst.real("ramp.factor"),
        1.0,
        0.0,
        "ramp.factor after the ramp",
    );
    assert_eq!(inst.log.count_errors(), 0, "{:#?}", inst.log.entries());

    // The same with 5 N m, below the torque the load gives back: the drive runs backwards.
    inst.reset();
    roomy(&inst);
    assert_eq!(inst.set_boolean("drive.torqueDriven", true), Status::Ok);
    assert_eq!(inst.set_real("drive.torqueCommand", 5.0), Status::Ok);
    inst.init(Some(0.2));
    inst.run(0.0, 2000, 1e-4);
    assert!(inst.real("drive.speed") < 0.0);
}

// ---- bounded steps: a step the integrator cannot finish is discarded, the instance recovers ---

/// How one test case makes the integrator give up in the step after t = 0.02 s.
struct GiveUp {
    what: &'static str,
    torque_driven: bool,
    /// solver.method (0 DOPRI5, 1 RK4, 2 TR-BDF2).
    method: i32,
    /// Applied after the state is saved (Real variables).
    set: &'static [(&'static str, f64)],
    set_integer: &'static [(&'static str, i32)],
    /// The cause's text and the setting it names.
    needles: &'static [&'static str],
    /// Steps (accepted plus rejected) the failed call takes, if the cause fixes them.
    steps: Option<i32>,
}

const GIVE_UPS: [GiveUp; 6] = [
    GiveUp {
        what: "RK4 work limit",
        torque_driven: false,
        method: 1,
        set: &[],
        set_integer: &[("solver.maxStepsPerCommunicationStep", 100)],
        // 0.01 s in substeps of at most solver.fixedStep = 1e-6 s (the roller level's stable
        // substep; to_20ms sets it for RK4): 10000, refused up front.
        needles: &[
            "the call needs 10000 substeps of 1.000e-6 s, more than the work limit of 100 steps per call",
            "(solver.maxStepsPerCommunicationStep)",
        ],
        steps: Some(0),
    },
    GiveUp {
        what: "TR-BDF2 work limit",
        torque_driven: false,
        method: 2,
        set: &[],
        set_integer: &[("solver.maxStepsPerCommunicationStep", 50)],
        needles: &[
            "the work limit of 50 steps per call was reached (50 steps",
            "(solver.maxStepsPerCommunicationStep)",
        ],
        steps: Some(50),
    },
    GiveUp {
        what: "work limit",
        torque_driven: false,
        method: 0,
        set: &[],
        set_integer: &[("solver.maxStepsPerCommunicationStep", 50)],
        needles: &[
            "the work limit of 50 steps per call was reached (50 steps",
            "(solver.maxStepsPerCommunicationStep)",
        ],
        steps: Some(50),
    },
    GiveUp {
        what: "step floor",
        torque_driven: false,
        method: 0,
        set: &[("solver.minStepSize", 1e-4)],
        set_integer: &[],
        needles: &["fell below the floor 1.000e-4 s (solver.minStepSize"],
        // The proposal carried over from the last step is below it: no step is tried.
        steps: Some(0),
    },
    GiveUp {
        what: "wall-clock limit",
        torque_driven: false,
        method: 0,
        set: &[("solver.maxWallTimePerCommunicationStep", 1e-9)],
        set_integer: &[],
        needles: &[
            "ran past its wall-clock limit of 0.000000001 s (64 steps",
            "(solver.maxWallTimePerCommunicationStep)",
        ],
        steps: Some(64),
    },
    GiveUp {
        what: "non-finite state",
        // A finite torque whose acceleration overflows: the input's range check passes it.
        torque_driven: true,
        method: 0,
        set: &[("drive.torqueCommand", 1e308)],
        set_integer: &[],
        needles: &["turned non-finite (NaN or infinite)"],
        steps: None,
    },
];

/// The inverted FMU initialized (torque-driven at 50 N m if asked, with this solver.method)
/// and run to 0.02 s.
fn to_20ms(torque_driven: bool, method: i32) -> Inst {
    let inst = Inst::new(inverted());
    assert_eq!(inst.setup(None), Status::Ok);
    assert_eq!(unsafe { fmi2EnterInitializationMode(inst.c) }, Status::Ok);
    assert_eq!(inst.set_integer("solver.method", method), Status::Ok);
    if method == 1 {
        // Within RK4's stability limit at roller level throughout (its estimate falls to
        // about 2e-6 s during the ramp; beyond it every step would warn).
        assert_eq!(inst.set_real("solver.fixedStep", 1e-6), Status::Ok);
    }
    if torque_driven {
        assert_eq!(inst.set_boolean("drive.torqueDriven", true), Status::Ok);
        assert_eq!(inst.set_real("drive.torqueCommand", 50.0), Status::Ok);
    }
    assert_eq!(unsafe { fmi2ExitInitializationMode(inst.c) }, Status::Ok);
    inst.run(0.0, 200, 1e-4);
    inst
}

#[test]
fn a_step_the_integrator_gives_up_is_discarded_with_its_cause_and_the_instance_recovers() {
    for case in &GIVE_UPS {
        let what = case.what;
        let inst = to_20ms(case.torque_driven, case.method);
        let t0 = inst.time();
        let saved = inst.get_state();
        let at_save = inst.outputs();
        let position = inst.real("load.position");
        let steps_before = inst.integer("solver.stepCount") + inst.integer("solver.rejectedSteps");
        for &(name, x) in case.set {
            assert_eq!(inst.set_real(name, x), Status::Ok, "{what}: {name}");
        }
        for &(name, x) in case.set_integer {
            assert_eq!(inst.set_integer(name, x), Status::Ok, "{what}: {name}");
        }
        inst.log.clear();
        assert_eq!(inst.step(t0, 0.01), Status::Discard, "{what}");
        let mut needles = case.needles.to_vec();
        needles.extend([
            "fmi2DoStep from 0.02 s to 0.03 s discarded",
            "load.force -20.0000 kN",
            "maxLoad 60.0000 kN",
            "maxContactPressure",
            "drive.speed",
            "threadAxialForce",
            "fmi2SetFMUstate",
        ]);
        let msg = inst
            .log
            .expect(Status::Discard, "logStatusDiscard", &needles)
            .message;
        // The model stays at the last good state, which fmi2LastSuccessfulTime reports.
        let t_ok = inst.time();
        assert!((t0..t0 + 0.01).contains(&t_ok), "{what}: {t_ok}");
        assert!(
            msg.contains(&format!("last successful time {t_ok} s")),
            "{what}: {msg}"
        );
        let mut terminated = FMI2_FALSE;
        assert_eq!(
            unsafe { fmi2GetBooleanStatus(inst.c, FMI2_TERMINATED, &mut terminated) },
            Status::Ok
        );
        assert_eq!(terminated, FMI2_TRUE, "{what}: fmpy stops on this");
        let after = inst.outputs(); // every output readable and finite
        let steps = inst.integer("solver.stepCount") + inst.integer("solver.rejectedSteps");
        match case.steps {
            // Nothing moved (only the evaluation at the start was counted).
            Some(0) => assert!(
                steps == steps_before
                    && t_ok == t0
                    && inst.real("load.position").to_bits() == position.to_bits(),
                "{what}: nothing moved"
            ),
            Some(n) => {
                assert_eq!(steps - steps_before, n, "{what}");
                assert!(t_ok > t0 && after != at_save, "{what}: progress is kept");
            }
            None => assert!(steps > steps_before, "{what}: no step was tried"),
        }
        assert_eq!(
            inst.log.count_errors(),
            0,
            "{what}: {:#?}",
            inst.log.entries()
        );

        // Back to the state saved before (its limits and inputs with it): the step runs and
        // gives what an instance that never failed gives.
        assert_eq!(
            unsafe { fmi2SetFMUstate(inst.c, saved) },
            Status::Ok,
            "{what}"
        );
        assert_eq!(inst.time().to_bits(), t0.to_bits());
        assert_eq!(inst.outputs(), at_save, "{what}: restored outputs");
        assert_eq!(
            inst.step(t0, 0.01),
            Status::Ok,
            "{what}: {:#?}",
            inst.log.entries()
        );
        let clean = to_20ms(case.torque_driven, case.method);
        assert_eq!(clean.step(t0, 0.01), Status::Ok);
        assert_eq!(inst.outputs(), clean.outputs(), "{what}: after the restore");

        // And from a second failure: fmi2Reset, a fresh run, fmi2Terminate.
        for &(name, x) in case.set {
            assert_eq!(inst.set_real(name, x), Status::Ok);
        }
        for &(name, x) in case.set_integer {
            assert_eq!(inst.set_integer(name, x), Status::Ok);
        }
        assert_eq!(inst.step(t0 + 0.01, 0.01), Status::Discard, "{what}");
        inst.reset();
        inst.init(None);
        inst.run(0.0, 10, 1e-4);
        assert_eq!(unsafe { fmi2Terminate(inst.c) }, Status::Ok);
        // fmi2Terminate right after a discarded step.
        let other = to_20ms(case.torque_driven, case.method);
        for &(name, x) in case.set {
            assert_eq!(other.set_real(name, x), Status::Ok);
        }
        for &(name, x) in case.set_integer {
            assert_eq!(other.set_integer(name, x), Status::Ok);
        }
        assert_eq!(other.step(t0, 0.01), Status::Discard, "{what}");
        assert_eq!(unsafe { fmi2Terminate(other.c) }, Status::Ok, "{what}");
        let mut s = saved;
        assert_eq!(unsafe { fmi2FreeFMUstate(inst.c, &mut s) }, Status::Ok);
    }
}

#[test]
fn limits_that_would_stop_every_step_are_refused() {
    let inst = Inst::new(inverted());
    inst.init(None);
    // minStepSize must stay below maxStep (1e-3 s): at it, no step could ever be retried.
    assert_eq!(inst.set_real("solver.minStepSize", 1e-3), Status::Error);
    inst.log
        .expect_error(&["solver.minStepSize", "solver.maxStep"]);
    let inst = Inst::new(inverted());
    inst.init(None);
    assert_eq!(
        inst.set_integer("solver.maxStepsPerCommunicationStep", 0),
        Status::Error
    );
    inst.log
        .expect_error(&["solver.maxStepsPerCommunicationStep"]);
    let inst = Inst::new(inverted());
    inst.init(None);
    assert_eq!(
        inst.set_real("solver.maxWallTimePerCommunicationStep", -1.0),
        Status::Error
    );
}

#[test]
fn rk4_above_the_roller_levels_stability_limit_is_refused_naming_the_stable_step() {
    // The fixed-step profile's default substep (2e-5 s) suits the lumped model; at roller
    // level the explicit method would diverge within a few substeps: fmi2ExitInitializationMode
    // refuses it, naming the largest stable step.
    let inst = Inst::new(inverted());
    assert_eq!(inst.setup(None), Status::Ok);
    assert_eq!(unsafe { fmi2EnterInitializationMode(inst.c) }, Status::Ok);
    assert_eq!(inst.set_integer("solver.method", 1), Status::Ok);
    assert_eq!(unsafe { fmi2ExitInitializationMode(inst.c) }, Status::Error);
    inst.log.expect(
        Status::Error,
        "logStatusError",
        &[
            "solver.fixedStep = 0.00002 s is beyond the fixed-step Runge-Kutta 4's stability limit for dynamics.model 1",
            "the largest stable step is 4.440e-6 s",
        ],
    );
    // At the named step it initializes and runs (the per-step estimate may warn: the states
    // early in the ramp are stiffer than the start's and the full load's, physics.md,
    // Physical scale).
    let inst = Inst::new(inverted());
    assert_eq!(inst.setup(None), Status::Ok);
    assert_eq!(unsafe { fmi2EnterInitializationMode(inst.c) }, Status::Ok);
    assert_eq!(inst.set_integer("solver.method", 1), Status::Ok);
    assert_eq!(inst.set_real("solver.fixedStep", 4.44e-6), Status::Ok);
    assert_eq!(unsafe { fmi2ExitInitializationMode(inst.c) }, Status::Ok);
    for k in 0..100 {
        let s = inst.step(k as f64 * 1e-4, 1e-4);
        assert!(matches!(s, Status::Ok | Status::Warning), "step {k}: {s:?}");
    }
    assert!(inst.time() > 0.0099);
    // With a smaller substep it runs too.
    let inst = to_20ms(false, 1);
    assert!(inst.time() > 0.0199);
}
