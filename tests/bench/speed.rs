//! Benchmark (prints figures; asserts nothing): `cargo bench --bench speed`.
//!
//! In process through `rollerscrew::bindings::roller_screws::Model` (what fmi2DoStep runs: `Model::step` and
//! the notes it collects), communication step 1 ms, each FMU's default experiment:
//!
//! - InvertedRollerScrew (0.2 s: three nut revolutions at 1200 rpm, 20 kN) with
//!   (a) dynamics.model 1, adaptive DOPRI5 (the default full model),
//!   (b) dynamics.model 2, adaptive (every roller),
//!   (c) dynamics.model 0, RK4 (the real-time profile: lumped model, solver.method = 1),
//!   (d) dynamics.model 1, RK4 at solver.fixedStep = 4e-6 (stable if its TE stays within
//!   0.05 um of (a)'s at every communication point),
//!   (e), (f) dynamics.model 1 and 2 with the adaptive implicit TR-BDF2 at rtol 1e-3,
//!   (g) dynamics.model 0 with TR-BDF2 at rtol 1e-4,
//!   (h) dynamics.model 0 with the fixed-step implicit profile (solver.method 5) at one 1 ms
//!   substep per call (stable if within 0.05 um of (c) everywhere);
//!   (i), (j) dynamics.model 3 and 4, adaptive DOPRI5 (the quasi-static roller level), with
//!   their equilibrium solves, Newton iterations and Jacobians;
//! - the other roller screw FMUs of the registry (`rollerscrew::registry::FMUS`, those with
//!   a `dynamics.model`) at their default experiments, model 1 adaptive, through the
//!   object-safe `FmuModel` the exports drive (the companion FMUs have no roller level nor
//!   transmission error; `cargo bench --bench states` times their calls).
//!
//! For each: wall time of the stepping loop (best of 3 and median; initialization excluded),
//! real-time factor (simulated time / best wall time), right-hand-side evaluations, accepted
//! and rejected steps, ns per evaluation, and the median and worst single 1 ms step over all
//! three runs. The TE column is the mean transmission error over the steady window; jac the
//! Jacobian evaluations of the implicit methods. The accuracy of each setting against a
//! tight reference run is `cargo bench --bench solvers`'s.

#[path = "machine.rs"]
mod machine;
use rollerscrew::bindings::roller_screws::{Mechanism, Model};
use rollerscrew::generated::inverted_roller_screw as inv;
use rollerscrew::registry::{FmuEntry, FMUS};
use std::time::Instant;

const H: f64 = 1e-3;
const RUNS: usize = 3;

struct Run {
    wall: f64,
    step_times: Vec<f64>,
    /// Transmission error at every communication point \[m\].
    trace: Vec<f64>,
    jacobians: i32,
    /// The quasi-static level's equilibrium solves, Newton iterations and Jacobians.
    solves: i32,
    iterations: i32,
    equilibrium_jacobians: i32,
    rhs: i32,
    steps: i32,
    rejected: i32,
    /// Mean transmission error over the steady window \[m\], and whether every step succeeded.
    te_mean: f64,
    ok: bool,
}

fn run_once<V: Mechanism>(stop: f64, setup: &dyn Fn(&mut V)) -> Run {
    let mut m = Model::<V>::new();
    setup(&mut m.values);
    m.initialize(0.0).expect("initialize");
    let n = (stop / H).round() as usize;
    let mut step_times = Vec::with_capacity(n);
    let mut ok = true;
    let mut trace = Vec::with_capacity(n);
    let t0 = Instant::now();
    for k in 1..=n {
        let s = Instant::now();
        let r = m.step(k as f64 * H);
        let _ = m.take_notes();
        step_times.push(s.elapsed().as_secs_f64());
        if r.is_err() {
            ok = false;
            break;
        }
        trace.push(m.values.transmission_mut().transmission_error);
    }
    let wall = t0.elapsed().as_secs_f64();
    let sv = m.values.solver();
    let jacobians = sv.jacobian_evaluations;
    let (solves, iterations, equilibrium_jacobians) = (
        sv.equilibrium_solves,
        sv.equilibrium_iterations,
        sv.equilibrium_jacobians,
    );
    let (rhs, steps, rejected) = (sv.rhs_evaluations, sv.step_count, sv.rejected_steps);
    let te_mean = m.values.transmission_mut().transmission_error_mean;
    Run {
        wall,
        step_times,
        trace,
        jacobians,
        solves,
        iterations,
        equilibrium_jacobians,
        rhs,
        steps,
        rejected,
        te_mean,
        ok: ok && te_mean.is_finite(),
    }
}

/// `run_once` for any FMU of the registry, by variable name: its start values but
/// dynamics.model and solver.method.
fn run_once_dyn(e: &FmuEntry, stop: f64, model: i32, method: i32) -> Run {
    let vr = |name: &str| {
        e.variables
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{} has no variable {name}", e.model_identifier))
            .vr
    };
    let mut m = (e.instantiate)();
    *m.integer_mut(vr("dynamics.model")).unwrap() = model;
    *m.integer_mut(vr("solver.method")).unwrap() = method;
    m.initialize(0.0).expect("initialize");
    let n = (stop / H).round() as usize;
    let mut step_times = Vec::with_capacity(n);
    let mut ok = true;
    let t0 = Instant::now();
    for k in 1..=n {
        let s = Instant::now();
        let r = m.step(k as f64 * H);
        let _ = m.take_notes();
        step_times.push(s.elapsed().as_secs_f64());
        if r.is_err() {
            ok = false;
            break;
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let int = |name: &str| m.integer(vr(name)).unwrap();
    let te_mean = m.real(vr("transmissionErrorMean")).unwrap();
    Run {
        wall,
        step_times,
        trace: Vec::new(),
        jacobians: int("solver.jacobianEvaluations"),
        solves: 0,
        iterations: 0,
        equilibrium_jacobians: 0,
        rhs: int("solver.rhsEvaluations"),
        steps: int("solver.stepCount"),
        rejected: int("solver.rejectedSteps"),
        te_mean,
        ok: ok && te_mean.is_finite(),
    }
}

struct Figures {
    best: Run,
    median_wall: f64,
    step_median: f64,
    step_worst: f64,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn bench<V: Mechanism>(stop: f64, setup: &dyn Fn(&mut V)) -> Figures {
    figures((0..RUNS).map(|_| run_once::<V>(stop, setup)).collect())
}

fn figures(mut runs: Vec<Run>) -> Figures {
    let mut walls: Vec<f64> = runs.iter().map(|r| r.wall).collect();
    let mut steps: Vec<f64> = runs.iter().flat_map(|r| r.step_times.clone()).collect();
    let median_wall = median(&mut walls);
    let step_median = median(&mut steps);
    let step_worst = *steps.last().unwrap();
    runs.sort_by(|a, b| a.wall.total_cmp(&b.wall));
    Figures {
        best: runs.swap_remove(0),
        median_wall,
        step_median,
        step_worst,
    }
}

fn row(case: &str, fmu: &str, model: i32, solver: &str, sim: f64, f: &Figures) {
    let b = &f.best;
    println!(
        "{:<4} {:<20} {:>5} {:<13} {:>5.2} {:>9.1} {:>9.1} {:>7.2} {:>9} {:>8} {:>5} {:>7.0} {:>8.1} {:>8.1} {:>9.3} {:>6}{}",
        case,
        fmu,
        model,
        solver,
        sim,
        b.wall * 1e3,
        f.median_wall * 1e3,
        sim / b.wall,
        b.rhs,
        b.steps,
        b.rejected,
        b.wall * 1e9 / b.rhs.max(1) as f64,
        f.step_median * 1e6,
        f.step_worst * 1e6,
        b.te_mean * 1e6,
        b.jacobians,
        if b.ok { "" } else { "  FAILED" }
    );
}

fn main() {
    let (cpu, cores) = machine::cpu();
    println!(
        "machine: {cpu}, {cores} cores (/proc/cpuinfo); one core used; in process (Model::step), \
         communication step 1 ms; best of {RUNS}"
    );
    println!(
        "{:<4} {:<20} {:>5} {:<13} {:>5} {:>9} {:>9} {:>7} {:>9} {:>8} {:>5} {:>7} {:>8} {:>8} {:>9} {:>6}",
        "case",
        "FMU",
        "model",
        "solver",
        "sim s",
        "best ms",
        "median ms",
        "RT x",
        "rhs",
        "steps",
        "rej",
        "ns/rhs",
        "med us",
        "worst us",
        "TE um",
        "jac"
    );
    let t_inv = inv::DEFAULT_EXPERIMENT.stop;
    let a = bench::<inv::Values>(t_inv, &|v| configure(v, 1, 0, None));
    row("(a)", "InvertedRollerScrew", 1, "DOPRI5", t_inv, &a);
    let b = bench::<inv::Values>(t_inv, &|v| configure(v, 2, 0, None));
    row("(b)", "InvertedRollerScrew", 2, "DOPRI5", t_inv, &b);
    // The quasi-static roller level (rollers held in equilibrium), models 3 and 4, and its
    // equilibrium work: Newton iterations (each one evaluation of every contact) per run.
    let q3 = bench::<inv::Values>(t_inv, &|v| configure(v, 3, 0, None));
    row("(i)", "InvertedRollerScrew", 3, "DOPRI5", t_inv, &q3);
    let q4 = bench::<inv::Values>(t_inv, &|v| configure(v, 4, 0, None));
    row("(j)", "InvertedRollerScrew", 4, "DOPRI5", t_inv, &q4);
    for (name, q) in [("(i)", &q3), ("(j)", &q4)] {
        println!(
            "{name}: {} equilibrium solves, {} Newton iterations, {} Jacobians; TE mean {:+.4} um \
             against (a)/(b)'s {:+.4}/{:+.4} um",
            q.best.solves,
            q.best.iterations,
            q.best.equilibrium_jacobians,
            q.best.te_mean * 1e6,
            a.best.te_mean * 1e6,
            b.best.te_mean * 1e6
        );
    }
    let c = bench::<inv::Values>(t_inv, &|v| configure(v, 0, 1, None));
    let fixed_c = {
        let v = inv::Values::default();
        v.solver.fixed_step
    };
    row(
        "(c)",
        "InvertedRollerScrew",
        0,
        &format!("RK4 {fixed_c:.0e}"),
        t_inv,
        &c,
    );
    let d = bench::<inv::Values>(t_inv, &|v| configure(v, 1, 1, Some(4e-6)));
    row("(d)", "InvertedRollerScrew", 1, "RK4 4e-6", t_inv, &d);
    // The adaptive implicit TR-BDF2 at the tolerances the solver comparison
    // (cargo bench --bench solvers) found to hold the TE within 0.01 um of a tight reference.
    let e1 = bench::<inv::Values>(t_inv, &|v| configure_implicit(v, 1, 2, 1e-3, None));
    row("(e)", "InvertedRollerScrew", 1, "TRBDF2 1e-3", t_inv, &e1);
    let e2 = bench::<inv::Values>(t_inv, &|v| configure_implicit(v, 2, 2, 1e-3, None));
    row("(f)", "InvertedRollerScrew", 2, "TRBDF2 1e-3", t_inv, &e2);
    let e0 = bench::<inv::Values>(t_inv, &|v| configure_implicit(v, 0, 2, 1e-4, None));
    row("(g)", "InvertedRollerScrew", 0, "TRBDF2 1e-4", t_inv, &e0);
    // The fixed-step implicit real-time profile: one 1 ms substep per call.
    let h0 = bench::<inv::Values>(t_inv, &|v| configure_implicit(v, 0, 5, 1e-6, Some(1e-3)));
    row("(h)", "InvertedRollerScrew", 0, "IMPL 1e-3", t_inv, &h0);
    for e in FMUS {
        if e.model_identifier == inv::MODEL_IDENTIFIER {
            continue; // its defaults are case (a)
        }
        if !e.variables.iter().any(|v| v.name == "dynamics.model") {
            continue; // a companion FMU
        }
        let t = e.default_experiment.stop;
        let f = figures((0..RUNS).map(|_| run_once_dyn(e, t, 1, 0)).collect());
        row("", e.model_identifier, 1, "DOPRI5", t, &f);
    }
    // Fixed-step runs against the adaptive one at every communication point (not only the
    // mean: an instability during the ramp that dies out later leaves the mean alone).
    for (name, fixed, adaptive) in [("(d)", &d, &a), ("(h)", &h0, &c)] {
        let dev = fixed
            .best
            .trace
            .iter()
            .zip(&adaptive.best.trace)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        let complete = fixed.best.trace.len() == adaptive.best.trace.len();
        println!(
            "{name}: largest TE deviation from the adaptive run over all {} communication points {:.4} um: {}",
            adaptive.best.trace.len(),
            dev * 1e6,
            if fixed.best.ok && complete && dev < 0.05e-6 {
                "stable (within 0.05 um everywhere)"
            } else if fixed.best.ok && complete {
                "finite but NOT within 0.05 um"
            } else {
                "UNSTABLE (step failed or TE not finite)"
            }
        );
    }
    println!(
        "RT x = simulated / best wall; ns/rhs = best wall / rhs; med/worst us = single 1 ms step \
         over all {RUNS} runs; TE = mean transmission error after the ramp; jac = Jacobian \
         evaluations (each also counted in rhs: one evaluation per state)"
    );
}

/// Sets dynamics.model, solver.method, solver.relativeTolerance and optionally
/// solver.fixedStep.
fn configure_implicit<V: Mechanism>(
    v: &mut V,
    model: i32,
    method: i32,
    rtol: f64,
    fixed: Option<f64>,
) {
    configure(v, model, method, fixed);
    v.solver_mut().relative_tolerance = rtol;
}

/// Sets dynamics.model, solver.method and optionally solver.fixedStep.
fn configure<V: Mechanism>(v: &mut V, model: i32, method: i32, fixed: Option<f64>) {
    v.dynamics_mut().model = model;
    let s = v.solver_mut();
    s.method = method;
    if let Some(h) = fixed {
        s.fixed_step = h;
    }
}
