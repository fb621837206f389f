//! Benchmark (prints figures; asserts nothing): `cargo bench --bench rhs`.
//!
//! The cost of one right-hand-side evaluation (`OdeSystem::rhs`) of each FMU's plant at a
//! steady state, in process: the model is built through
//! `rollerscrew::bindings::roller_screws::Model` with its start values and the given
//! `dynamics.model`, stepped (1 ms communication steps) to 16 ms past the end of the ramp, and
//! the states after the last 16 steps are kept; `Simulation::rhs_loop` then evaluates the
//! plant's right-hand side over and over, cycling through those states, with the view over a
//! step built once as the integrators use it. Each case is timed in `REPEATS` repeats of
//! about 0.2 s; the table gives the minimum, median and maximum ns per evaluation.
//!
//! Cases: InvertedRollerScrew at dynamics.model 0 (lumped, stepped with RK4 as the
//! real-time profile), 1 (one representative roller, default) and 2 (every roller);
//! RollerScrew and TwoStageRollerScrew at model 1 and 2.
//!
//! Environment (optional):
//! - `RHS_BENCH_CASES=inv0,inv1,...`: only these cases;
//! - `RHS_BENCH_STATES=<dir>`: take the states from `<dir>/<case>.txt` if it is there (exact
//!   bit patterns), else compute and write them there: the same states before and after a
//!   change of the code, and no stepping under valgrind;
//!   The derivatives at those states are compared with `<dir>/<case>.dy.txt` in the same way
//!   (bit for bit; written when absent) and the last column says how they differ;
//! - `RHS_BENCH_EVALS=<n>`: n evaluations per repeat instead of about 0.2 s (instruction
//!   counts: `valgrind --tool=callgrind --toggle-collect='*rhs_loop*'` on the bench binary
//!   built with symbols, `CARGO_PROFILE_BENCH_STRIP=none`, then Ir / n;
//!   tests/bench/instructions.sh does this for each case, from the difference of two n);
//! - `RHS_BENCH_REPEATS=<k>`: k repeats (default 5).

#[path = "machine.rs"]
mod machine;
use rollerscrew::bindings::roller_screws::{Mechanism, Model};
use rollerscrew::generated::{
    inverted_roller_screw as inv, roller_screw as std_rs, two_stage_roller_screw as two,
};
use std::time::Instant;

const H: f64 = 1e-3;
/// States kept (one after each of the last communication steps).
const STATES: usize = 16;
/// Target wall time of one repeat \[s\].
const REPEAT_TIME: f64 = 0.2;

type States = Vec<(f64, Vec<f64>)>;

fn env_usize(name: &str) -> Option<usize> {
    std::env::var(name).ok().and_then(|s| s.parse().ok())
}

/// The model with its start values at `model` (and `method`), initialized.
fn build<V: Mechanism>(model: i32, method: i32) -> Model<V> {
    let mut m = Model::<V>::new();
    m.values.dynamics_mut().model = model;
    m.values.solver_mut().method = method;
    m.initialize(0.0).expect("initialize");
    m
}

/// Steps the model to STATES steps past the ramp's end plus one and keeps the states after the
/// last STATES steps.
fn steady_states<V: Mechanism>(m: &mut Model<V>) -> States {
    let ramp = m.values.ramp().duration;
    let n = (ramp / H).ceil() as usize + STATES;
    let mut out = Vec::with_capacity(STATES);
    for k in 1..=n {
        m.step(k as f64 * H).expect("step");
        let _ = m.take_notes();
        if k + STATES > n {
            let sim = m.simulation().expect("initialized");
            out.push((sim.time(), sim.state().to_vec()));
        }
    }
    out
}

fn write_states(path: &std::path::Path, states: &States) {
    let text: String = states
        .iter()
        .map(|(t, y)| {
            let mut line = format!("{:016x}", t.to_bits());
            for v in y {
                line.push_str(&format!(" {:016x}", v.to_bits()));
            }
            line + "\n"
        })
        .collect();
    std::fs::write(path, text).expect("write states");
}

fn read_states(path: &std::path::Path) -> Option<States> {
    let text = std::fs::read_to_string(path).ok()?;
    let bits = |s: &str| f64::from_bits(u64::from_str_radix(s, 16).expect("hex"));
    Some(
        text.lines()
            .map(|l| {
                let mut w = l.split_whitespace();
                let t = bits(w.next().expect("time"));
                (t, w.map(bits).collect())
            })
            .collect(),
    )
}

struct Figures {
    dim: usize,
    evaluations: usize,
    ns: Vec<f64>,
    /// The derivatives against the stored ones (RHS_BENCH_STATES), if any.
    check: String,
}

/// The derivatives at `states` against those stored in `path` (written there when absent):
/// "identical", or how many components differ and the largest difference relative to the
/// component's largest magnitude over the states (an acceleration is a small residual of large
/// forces: its own relative change says little).
fn compare(path: Option<&std::path::Path>, dys: &States) -> String {
    let Some(path) = path else {
        return String::new();
    };
    let Some(old) = read_states(path) else {
        write_states(path, dys);
        return "stored".into();
    };
    let n = old[0].1.len();
    let scale: Vec<f64> = (0..n)
        .map(|j| old.iter().map(|(_, b)| b[j].abs()).fold(0.0, f64::max))
        .collect();
    let (mut differ, mut worst) = (0usize, 0.0f64);
    for ((_, a), (_, b)) in dys.iter().zip(&old) {
        for (j, (x, y)) in a.iter().zip(b).enumerate() {
            if x.to_bits() != y.to_bits() {
                differ += 1;
                worst = worst.max((x - y).abs() / scale[j].max(f64::MIN_POSITIVE));
            }
        }
    }
    if differ == 0 {
        "identical".into()
    } else {
        format!(
            "{differ} of {} differ, by at most {worst:.1e} of their scale",
            n * old.len()
        )
    }
}

fn case<V: Mechanism>(key: &str, model: i32, method: i32) -> Figures {
    let mut m = build::<V>(model, method);
    let dir = std::env::var("RHS_BENCH_STATES").ok();
    let path = dir.map(|d| std::path::Path::new(&d).join(format!("{key}.txt")));
    let states = match path.as_ref().and_then(|p| read_states(p)) {
        Some(s) => s,
        None => {
            let s = steady_states(&mut m);
            if let Some(p) = &path {
                std::fs::create_dir_all(p.parent().unwrap()).expect("states dir");
                write_states(p, &s);
            }
            s
        }
    };
    let held = m.held_inputs();
    let sim = m.simulation().expect("initialized");
    let evaluations = env_usize("RHS_BENCH_EVALS").unwrap_or_else(|| {
        // Calibrate: about 20 ms, then scale to the repeat's target time.
        let mut n = 100;
        loop {
            let t0 = Instant::now();
            std::hint::black_box(sim.rhs_loop(&held, &states, n));
            let dt = t0.elapsed().as_secs_f64();
            if dt > 0.02 {
                break ((n as f64 * REPEAT_TIME / dt) as usize).max(1);
            }
            n *= 4;
        }
    });
    let repeats = env_usize("RHS_BENCH_REPEATS").unwrap_or(5);
    let ns = (0..repeats)
        .map(|_| {
            let t0 = Instant::now();
            std::hint::black_box(sim.rhs_loop(&held, &states, evaluations));
            t0.elapsed().as_secs_f64() * 1e9 / evaluations as f64
        })
        .collect();
    let dys: States = (0..states.len())
        .map(|k| (states[k].0, sim.rhs_loop(&held, &states[k..k + 1], 1)))
        .collect();
    let dy_path = path.as_ref().map(|p| p.with_extension("dy.txt"));
    Figures {
        dim: states[0].1.len(),
        evaluations,
        ns,
        check: compare(dy_path.as_deref(), &dys),
    }
}

fn main() {
    let (cpu, _) = machine::cpu();
    let only: Option<Vec<String>> = std::env::var("RHS_BENCH_CASES")
        .ok()
        .map(|s| s.split(',').map(|c| c.trim().to_string()).collect());
    println!(
        "machine: {cpu}; one core; ns per right-hand-side evaluation at {STATES} steady states \
         (after the ramp), repeats of about {REPEAT_TIME} s"
    );
    println!(
        "{:<5} {:<20} {:>5} {:>5} {:>10} {:>9} {:>9} {:>9}  derivatives",
        "case", "FMU", "model", "dim", "evals", "min ns", "median ns", "max ns"
    );
    type Runner = fn(&str, i32, i32) -> Figures;
    let cases: [(&str, &str, i32, i32, Runner); 7] = [
        ("inv0", inv::MODEL_IDENTIFIER, 0, 1, case::<inv::Values>),
        ("inv1", inv::MODEL_IDENTIFIER, 1, 0, case::<inv::Values>),
        ("inv2", inv::MODEL_IDENTIFIER, 2, 0, case::<inv::Values>),
        (
            "std1",
            std_rs::MODEL_IDENTIFIER,
            1,
            0,
            case::<std_rs::Values>,
        ),
        (
            "std2",
            std_rs::MODEL_IDENTIFIER,
            2,
            0,
            case::<std_rs::Values>,
        ),
        ("two1", two::MODEL_IDENTIFIER, 1, 0, case::<two::Values>),
        ("two2", two::MODEL_IDENTIFIER, 2, 0, case::<two::Values>),
    ];
    for (key, fmu, model, method, run) in cases {
        if only.as_ref().is_some_and(|o| !o.iter().any(|c| c == key)) {
            continue;
        }
        let f = run(key, model, method);
        let mut ns = f.ns.clone();
        ns.sort_by(f64::total_cmp);
        println!(
            "{:<5} {:<20} {:>5} {:>5} {:>10} {:>9.1} {:>9.1} {:>9.1}  {}",
            key,
            fmu,
            model,
            f.dim,
            f.evaluations,
            ns[0],
            ns[ns.len() / 2],
            ns[ns.len() - 1],
            f.check
        );
    }
}
