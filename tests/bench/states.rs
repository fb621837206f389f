//! Benchmark (prints figures; asserts nothing): `cargo bench --bench states`.
//!
//! FMU states and outputs through the exported FMI 2.0 functions, called in process as an
//! importer calls them through the shared library (no logger, debug logging off): for each
//! FMU of the registry (`rollerscrew::registry::FMUS`) at its defaults with dynamics.model 1,
//! and the InvertedRollerScrew with dynamics.model 2 and with solver.method 2 (TR-BDF2, whose
//! Jacobian is part of the state) too, initialized and three 1 ms `fmi2DoStep`s in:
//!
//! - round: fmi2GetFMUstate (into an existing state) + fmi2SerializedFMUstateSize +
//!   fmi2SerializeFMUstate + fmi2DeSerializeFMUstate (into an existing state) +
//!   fmi2SetFMUstate, µs per round; and each call on its own (get, serialize with its size
//!   query of a new snapshot, deserialize, set);
//! - the serialized state's size in bytes;
//! - the in-memory snapshot (fmi2GetFMUstate into a new state): bytes and blocks the heap
//!   hands out for it, counted by this binary's global allocator;
//!   of which the model struct (every variable's value, the simulation's fixed part) is
//!   `size_of::<Model<V>>()`, the rest the state vector and the solver's control state;
//! - ns per fmi2GetReal call for 3 outputs (drive.torque, load.position, the stage's
//!   threadAxialForce) and for every Real output;
//! - µs per fmi2SetReal of one input (load.force) after a step.
//!
//! Each figure is measured in 5 repetitions; min and median printed. `STATES_ONLY=<id>` runs
//! one FMU.

#[path = "machine.rs"]
mod machine;
use machine::cpu;
use rollerscrew::bindings::roller_screws::Model;
use rollerscrew::fmi::types::*;
use rollerscrew::fmi::*;
use rollerscrew::generated::{inverted_roller_screw, roller_screw, two_stage_roller_screw};
use rollerscrew::registry::{FmuEntry, FMUS};
use rollerscrew::variables::{Causality, VarType};
use std::alloc::{GlobalAlloc, Layout, System};
use std::ffi::CString;
use std::hint::black_box;
use std::ptr::null_mut;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
use std::time::Instant;

/// Counts what the heap hands out (bytes and blocks), for the snapshot's size.
struct Counting;
static BYTES: AtomicUsize = AtomicUsize::new(0);
static BLOCKS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        BYTES.fetch_add(l.size(), Relaxed);
        BLOCKS.fetch_add(1, Relaxed);
        System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        BYTES.fetch_add(n.saturating_sub(l.size()), Relaxed);
        BLOCKS.fetch_add(1, Relaxed);
        System.realloc(p, l, n)
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

const REPS: usize = 5;

struct Inst {
    c: Fmi2Component,
    e: &'static FmuEntry,
    _funcs: Box<Fmi2CallbackFunctions>,
}

impl Drop for Inst {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

impl Inst {
    fn new(e: &'static FmuEntry, model: i32, method: i32) -> Inst {
        let funcs = Box::new(Fmi2CallbackFunctions {
            logger: None,
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: null_mut(),
        });
        let name = CString::new("bench").unwrap();
        let guid = CString::new(e.guid).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                c"file:///nonexistent".as_ptr(),
                &*funcs,
                FMI2_FALSE,
                FMI2_FALSE,
            )
        };
        assert!(!c.is_null());
        let inst = Inst {
            c,
            e,
            _funcs: funcs,
        };
        // The companion FMUs (servo motor, controller, gear pair, load profile) have neither
        // variable: they run at their defaults.
        for (name, value) in [("dynamics.model", model), ("solver.method", method)] {
            if let Some(v) = inst.e.variables.iter().find(|v| v.name == name) {
                assert_eq!(unsafe { fmi2SetInteger(c, &v.vr, 1, &value) }, Status::Ok);
            }
        }
        unsafe {
            assert_eq!(
                fmi2SetupExperiment(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0),
                Status::Ok
            );
            assert_eq!(fmi2EnterInitializationMode(c), Status::Ok);
            assert!(fmi2ExitInitializationMode(c) <= Status::Warning);
            for k in 0..3 {
                assert!(fmi2DoStep(c, k as f64 * 1e-3, 1e-3, FMI2_TRUE) <= Status::Warning);
            }
        }
        inst
    }
}

fn min_median(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(|a, b| a.total_cmp(b));
    (v[0], v[v.len() / 2])
}

/// Mean time per call of `f` over `n` calls \[s\].
fn per_call(n: usize, mut f: impl FnMut()) -> f64 {
    let t = Instant::now();
    for _ in 0..n {
        f();
    }
    t.elapsed().as_secs_f64() / n as f64
}

fn fmt(x: (f64, f64), scale: f64) -> String {
    format!("{:.2} / {:.2}", scale * x.0, scale * x.1)
}

fn bench(e: &'static FmuEntry, model: i32, method: i32) {
    let inst = Inst::new(e, model, method);
    let c = inst.c;
    let mut s: Fmi2FmuState = null_mut();
    let mut s2: Fmi2FmuState = null_mut();
    let mut size = 0usize;
    unsafe {
        assert_eq!(fmi2GetFMUstate(c, &mut s), Status::Ok);
        assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut size), Status::Ok);
    }
    let mut buf = vec![0u8; size];
    unsafe {
        assert_eq!(
            fmi2SerializeFMUstate(c, s, buf.as_mut_ptr() as *mut Fmi2Byte, size),
            Status::Ok
        );
        assert_eq!(
            fmi2DeSerializeFMUstate(c, buf.as_ptr() as *const Fmi2Byte, size, &mut s2),
            Status::Ok
        );
    }
    // Calls per repetition: about 0.2 s of work at the slowest expected call.
    let probe = per_call(3, || unsafe {
        fmi2DeSerializeFMUstate(c, buf.as_ptr() as *const Fmi2Byte, size, &mut s2);
    });
    let n = ((0.1 / probe) as usize).clamp(3, 20000);

    // The states and the buffer through raw pointers, as an importer holds them.
    let (sp, s2p, bp) = (
        &mut s as *mut Fmi2FmuState,
        &mut s2 as *mut Fmi2FmuState,
        buf.as_mut_ptr(),
    );
    let get = || unsafe { black_box(fmi2GetFMUstate(c, sp)) };
    let ser = || unsafe {
        let mut m = 0usize;
        fmi2SerializedFMUstateSize(c, *sp, &mut m);
        black_box(fmi2SerializeFMUstate(c, *sp, bp as *mut Fmi2Byte, m))
    };
    let de = || unsafe { black_box(fmi2DeSerializeFMUstate(c, bp as *const Fmi2Byte, size, s2p)) };
    let set = || unsafe { black_box(fmi2SetFMUstate(c, *s2p)) };
    let mut rounds = Vec::new();
    let mut parts = [vec![], vec![], vec![], vec![]];
    for _ in 0..REPS {
        rounds.push(per_call(n, || {
            get();
            ser();
            de();
            set();
        }));
        parts[0].push(per_call(n, || {
            get();
        }));
        // A snapshot keeps its bytes once serialized: serialize a new one each time (the
        // time of get + serialize less that of get just before).
        let both = per_call(n, || {
            get();
            ser();
        });
        parts[1].push(both - parts[0].last().unwrap());
        parts[2].push(per_call(n, || {
            de();
        }));
        parts[3].push(per_call(n, || {
            set();
        }));
    }
    assert_eq!(unsafe { fmi2SetFMUstate(c, s2) }, Status::Ok);
    // The in-memory snapshot: what the heap hands out for a new state.
    let (b0, k0) = (BYTES.load(Relaxed), BLOCKS.load(Relaxed));
    let mut s3: Fmi2FmuState = null_mut();
    unsafe { assert_eq!(fmi2GetFMUstate(c, &mut s3), Status::Ok) };
    let (snap_bytes, snap_blocks) = (BYTES.load(Relaxed) - b0, BLOCKS.load(Relaxed) - k0);
    unsafe {
        fmi2FreeFMUstate(c, &mut s3);
        fmi2FreeFMUstate(c, &mut s);
        fmi2FreeFMUstate(c, &mut s2);
    }

    // Outputs.
    let stage = if e.variables.iter().any(|v| v.name == "threadAxialForce") {
        "threadAxialForce"
    } else {
        "stage2.threadAxialForce"
    };
    let three: Vec<u32> = ["drive.torque", "load.position", stage]
        .iter()
        .filter_map(|n| e.variables.iter().find(|v| v.name == *n).map(|v| v.vr))
        .collect();
    let all: Vec<u32> = e
        .variables
        .iter()
        .filter(|v| v.ty == VarType::Real && v.causality == Causality::Output)
        .map(|v| v.vr)
        .collect();
    // An input set in step-complete mode (the same value again: what it costs, not what it
    // changes).
    // The companion FMUs have no load.force: their first Real input instead.
    let force = e
        .variables
        .iter()
        .find(|v| v.name == "load.force")
        .or_else(|| {
            e.variables
                .iter()
                .find(|v| v.ty == VarType::Real && v.causality == Causality::Input)
        })
        .map(|v| v.vr);
    let mut f0 = 0.0;
    let mut sets = Vec::new();
    // The gear pair has no Real input: NaN for its figure.
    for _ in 0..REPS {
        let Some(force) = force else {
            sets.push(f64::NAN);
            continue;
        };
        unsafe { fmi2GetReal(c, &force, 1, &mut f0) };
        sets.push(per_call(2000, || unsafe {
            black_box(fmi2SetReal(c, &force, 1, &f0));
        }));
    }
    let mut out = vec![0.0; all.len()];
    let mut g3 = Vec::new();
    let mut ga = Vec::new();
    for _ in 0..REPS {
        g3.push(per_call(200_000, || unsafe {
            black_box(fmi2GetReal(
                c,
                three.as_ptr(),
                three.len(),
                out.as_mut_ptr(),
            ));
        }));
        ga.push(per_call(50_000, || unsafe {
            black_box(fmi2GetReal(c, all.as_ptr(), all.len(), out.as_mut_ptr()));
        }));
    }
    let label = match method {
        0 => format!("{} model {model}", e.model_identifier),
        m => format!("{} model {model} method {m}", e.model_identifier),
    };
    let model_struct = match e.model_identifier {
        "InvertedRollerScrew" => std::mem::size_of::<Model<inverted_roller_screw::Values>>(),
        "RollerScrew" => std::mem::size_of::<Model<roller_screw::Values>>(),
        "TwoStageRollerScrew" => std::mem::size_of::<Model<two_stage_roller_screw::Values>>(),
        _ => 0,
    };
    println!(
        "{label:<32} {:>17} {:>15} {:>15} {:>15} {:>15} {:>7} {:>9} {:>6} {:>9} {:>13} {:>13} {:>13} ({} Real outputs)",
        fmt(min_median(rounds), 1e6),
        fmt(min_median(parts[0].clone()), 1e6),
        fmt(min_median(parts[1].clone()), 1e6),
        fmt(min_median(parts[2].clone()), 1e6),
        fmt(min_median(parts[3].clone()), 1e6),
        size,
        snap_bytes,
        snap_blocks,
        model_struct,
        fmt(min_median(g3), 1e9),
        fmt(min_median(ga), 1e9),
        fmt(min_median(sets), 1e6),
        all.len(),
    );
}

fn main() {
    let (name, cores) = cpu();
    println!(
        "machine: {name}, {cores} cores (/proc/cpuinfo); in process through the fmi2* exports, no logger; {REPS} repetitions, min / median"
    );
    println!(
        "{:<32} {:>17} {:>15} {:>15} {:>15} {:>15} {:>7} {:>9} {:>6} {:>9} {:>13} {:>13} {:>13}",
        "FMU",
        "round µs",
        "get µs",
        "serialize µs",
        "deserialize µs",
        "set µs",
        "bytes",
        "snap B",
        "blocks",
        "model B",
        "get 3 ns",
        "get all ns",
        "set input µs"
    );
    // STATES_ONLY=<modelIdentifier> runs one FMU (for a profiler).
    let only = std::env::var("STATES_ONLY").ok();
    for e in FMUS {
        if only.as_deref().is_some_and(|o| o != e.model_identifier) {
            continue;
        }
        bench(e, 1, 0);
        if e.model_identifier == "InvertedRollerScrew" {
            bench(e, 2, 0);
            // TR-BDF2: its Jacobian is part of the state.
            bench(e, 1, 2);
        }
    }
}
