//! Solver comparison (prints figures; asserts nothing):
//! `cargo bench --bench solvers -- [FMU] [model:method:rtol[:fixedStep] ...]`.
//!
//! Runs an FMU's default experiment in process (what fmi2DoStep runs) with a 1 ms
//! communication step, once with a tight-tolerance reference (DOPRI5 at rtol 1e-9) and once
//! per given configuration, and prints, per configuration: the wall time (best of 3), the
//! real-time factor, right-hand-side and Jacobian evaluations, steps, and the largest deviation
//! from the reference over every communication point of the transmission error \[um\], the
//! efficiency and the screw- and nut-side contact forces [relative to the reference's largest
//! value]. The quasi-static models 3 and 4 are compared with the dynamic models 1 and 2 they
//! reduce (their tight reference). Default: the inverted FMU, models 1 and 2 with every
//! method at the default tolerance.

use rollerscrew::registry::{FmuEntry, FMUS};
use std::time::Instant;

const H: f64 = 1e-3;
const OUTPUTS: [&str; 4] = [
    "transmissionError",
    "energy.efficiency",
    "screwContactForce",
    "nutContactForce",
];

struct Run {
    /// Energy account's residual at the end over the drive work \[-\].
    energy: f64,
    wall: f64,
    worst_step: f64,
    trace: Vec<[f64; 4]>,
    counts: [i32; 4],
    ok: bool,
}

fn vr(e: &FmuEntry, name: &str) -> u32 {
    // The two-stage FMU names its stage outputs with a prefix: the last stage's.
    let staged = format!("stage2.{name}");
    e.variables
        .iter()
        .find(|v| v.name == name)
        .or_else(|| e.variables.iter().find(|v| v.name == staged))
        .unwrap_or_else(|| panic!("{} has no variable {name}", e.model_identifier))
        .vr
}

fn run(e: &FmuEntry, model: i32, method: i32, rtol: f64, fixed: Option<f64>) -> Run {
    let mut m = (e.instantiate)();
    *m.integer_mut(vr(e, "dynamics.model")).unwrap() = model;
    *m.integer_mut(vr(e, "solver.method")).unwrap() = method;
    *m.real_mut(vr(e, "solver.relativeTolerance")).unwrap() = rtol;
    if let Some(h) = fixed {
        *m.real_mut(vr(e, "solver.fixedStep")).unwrap() = h;
    }
    // Other parameters: SOLVERS_SET="name=value,name=value" (reals, or integers and booleans
    // by their number).
    if let Ok(set) = std::env::var("SOLVERS_SET") {
        for kv in set.split(',').filter(|s| !s.is_empty()) {
            let (k, v) = kv.split_once('=').expect("name=value");
            let x: f64 = v.parse().expect("a number");
            let r = vr(e, k);
            if let Some(p) = m.real_mut(r) {
                *p = x;
            } else if let Some(p) = m.integer_mut(r) {
                *p = x as i32;
            } else if let Some(p) = m.boolean_mut(r) {
                *p = x != 0.0;
            }
        }
    }
    m.initialize(0.0).expect("initialize");
    let energy_vrs: Vec<u32> = [
        "energy.driveWork",
        "energy.loadWork",
        "energy.dissipated",
        "energy.stored",
    ]
    .iter()
    .map(|n| vr(e, n))
    .collect();
    let stored0 = m.real(energy_vrs[3]).unwrap();
    let stop = e.default_experiment.stop;
    let n = (stop / H).round() as usize;
    let vrs: Vec<u32> = OUTPUTS.iter().map(|o| vr(e, o)).collect();
    let mut trace = Vec::with_capacity(n);
    let mut ok = true;
    let mut worst_step: f64 = 0.0;
    let t0 = Instant::now();
    for k in 1..=n {
        let s = Instant::now();
        let r = m.step(k as f64 * H);
        worst_step = worst_step.max(s.elapsed().as_secs_f64());
        let _ = m.take_notes();
        if let Err(e) = r {
            if std::env::var("SOLVERS_VERBOSE").is_ok() {
                eprintln!("step to {} s failed: {e:?}", k as f64 * H);
            }
            ok = false;
            break;
        }
        if std::env::var("SOLVERS_STEPS").is_ok() && k % 10 == 0 {
            let steps = e
                .variables
                .iter()
                .find(|v| v.name == "solver.stepCount")
                .unwrap()
                .vr;
            let jac = e
                .variables
                .iter()
                .find(|v| v.name == "solver.jacobianEvaluations")
                .unwrap()
                .vr;
            let rej = e
                .variables
                .iter()
                .find(|v| v.name == "solver.rejectedSteps")
                .unwrap()
                .vr;
            eprintln!(
                "t {:.3} steps {} jac {} rej {}",
                k as f64 * H,
                m.integer(steps).unwrap(),
                m.integer(jac).unwrap(),
                m.integer(rej).unwrap()
            );
        }
        let mut row = [0.0; 4];
        for (x, v) in row.iter_mut().zip(&vrs) {
            *x = m.real(*v).unwrap();
        }
        trace.push(row);
    }
    let wall = t0.elapsed().as_secs_f64();
    let ev: Vec<f64> = energy_vrs.iter().map(|v| m.real(*v).unwrap()).collect();
    let energy = (ev[0] + ev[1] - ev[2] - (ev[3] - stored0)) / ev[0].abs().max(1e-300);
    let int = |name: &str| {
        e.variables
            .iter()
            .find(|v| v.name == name)
            .map_or(-1, |v| m.integer(v.vr).unwrap())
    };
    Run {
        energy,
        wall,
        worst_step,
        counts: [
            int("solver.rhsEvaluations"),
            int("solver.jacobianEvaluations"),
            int("solver.stepCount"),
            int("solver.rejectedSteps"),
        ],
        trace,
        ok,
    }
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let id = args
        .first()
        .filter(|a| !a.contains(':'))
        .cloned()
        .unwrap_or_else(|| "InvertedRollerScrew".into());
    let e = FMUS
        .iter()
        .find(|e| e.model_identifier == id)
        .unwrap_or_else(|| panic!("no FMU {id}"));
    let mut configs: Vec<String> = args.iter().filter(|a| a.contains(':')).cloned().collect();
    if configs.is_empty() {
        configs = vec![
            "1:0:1e-6".into(),
            "1:2:1e-3".into(),
            "2:0:1e-6".into(),
            "2:2:1e-3".into(),
        ];
    }
    let stop = e.default_experiment.stop;
    println!(
        "{id}, default experiment ({stop} s), communication step 1 ms; reference DOPRI5 rtol 1e-9"
    );
    println!(
        "{:<22} {:>9} {:>7} {:>9} {:>7} {:>8} {:>6} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "model:method:rtol",
        "best ms",
        "RT x",
        "rhs",
        "jac",
        "steps",
        "rej",
        "worst ms",
        "dTE um",
        "d eff",
        "d Fs",
        "d Fn",
        "energy"
    );
    let mut references = std::collections::HashMap::new();
    for c in &configs {
        let p: Vec<&str> = c.split(':').collect();
        let model: i32 = p[0].parse().unwrap();
        let method: i32 = p[1].parse().unwrap();
        let rtol: f64 = p[2].parse().unwrap();
        let fixed: Option<f64> = p.get(3).map(|s| s.parse().unwrap());
        // The quasi-static level (3, 4) against the dynamic model it reduces (1, 2).
        let dynamic = match model {
            3 => 1,
            4 => 2,
            m => m,
        };
        let reference = references
            .entry(dynamic)
            .or_insert_with(|| run(e, dynamic, 0, 1e-9, None));
        let runs: Vec<Run> = (0..3).map(|_| run(e, model, method, rtol, fixed)).collect();
        let worst = runs.iter().map(|r| r.worst_step).fold(0.0, f64::max);
        let best = runs
            .into_iter()
            .min_by(|a, b| a.wall.total_cmp(&b.wall))
            .unwrap();
        let mut dev = [0.0f64; 4];
        let mut scale = [0.0f64; 4];
        for (a, b) in best.trace.iter().zip(&reference.trace) {
            for i in 0..4 {
                dev[i] = dev[i].max((a[i] - b[i]).abs());
                scale[i] = scale[i].max(b[i].abs());
            }
        }
        let complete = best.ok && best.trace.len() == reference.trace.len();
        println!(
            "{:<22} {:>9.1} {:>7.2} {:>9} {:>7} {:>8} {:>6} {:>9.2} {:>9.4} {:>9.1e} {:>9.1e} {:>9.1e} {:>9.1e}{}",
            c,
            best.wall * 1e3,
            stop / best.wall,
            best.counts[0],
            best.counts[1],
            best.counts[2],
            best.counts[3],
            worst * 1e3,
            dev[0] * 1e6,
            dev[1] / scale[1].max(1e-300),
            dev[2] / scale[2].max(1e-300),
            dev[3] / scale[3].max(1e-300),
            best.energy.abs(),
            if complete { "" } else { "  FAILED" }
        );
    }
}
