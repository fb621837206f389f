//! Benchmark (prints figures; asserts nothing): `cargo bench --bench speed`.
//!
//! For each FMU's default experiment, in process through the exported FMI functions (as an
//! importer calls them, communication step 1 ms): wall time, real-time factor, equations-of-
//! motion evaluations and cost per evaluation, for the adaptive default and the fixed-step
//! real-time profile; for the real-time profile also the worst single fmi2DoStep.

use rollerscrew::fmi::types::*;
use rollerscrew::fmi::*;
use rollerscrew::generated::{
    inverted_roller_screw as inv, roller_screw as std_, two_stage_roller_screw as two,
};
use rollerscrew::variables::VarInfo;
use std::ffi::CString;
use std::time::Instant;

fn vr(vars: &[VarInfo], name: &str) -> u32 {
    vars.iter().find(|v| v.name == name).unwrap().vr
}

struct Figures {
    wall: f64,
    worst_step: f64,
    rhs: i32,
    steps: i32,
    simulated: f64,
}

fn run(guid: &str, vars: &[VarInfo], stop: f64, method: i32, h: f64) -> Figures {
    let name = CString::new("bench").unwrap();
    let guid = CString::new(guid).unwrap();
    let cb = Fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    };
    unsafe {
        let c = fmi2Instantiate(
            name.as_ptr(),
            FMI2_CO_SIMULATION,
            guid.as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(!c.is_null());
        let m = vr(vars, "solver.method");
        fmi2SetInteger(c, &m, 1, &method);
        fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, stop);
        fmi2EnterInitializationMode(c);
        fmi2ExitInitializationMode(c);
        let n = (stop / h).round() as usize;
        let mut worst = 0.0f64;
        let t0 = Instant::now();
        for k in 0..n {
            let s = Instant::now();
            let st = fmi2DoStep(c, k as f64 * h, h, 1);
            worst = worst.max(s.elapsed().as_secs_f64());
            assert_eq!(st, Status::Ok);
        }
        let wall = t0.elapsed().as_secs_f64();
        let (mut rhs, mut steps) = (0, 0);
        let (vr_rhs, vr_steps) = (
            vr(vars, "solver.rhsEvaluations"),
            vr(vars, "solver.stepCount"),
        );
        fmi2GetInteger(c, &vr_rhs, 1, &mut rhs);
        fmi2GetInteger(c, &vr_steps, 1, &mut steps);
        fmi2Terminate(c);
        fmi2FreeInstance(c);
        Figures {
            wall,
            worst_step: worst,
            rhs,
            steps,
            simulated: stop,
        }
    }
}

fn main() {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    println!("machine: {cpu}, {cores} cores; one core used; communication step 1 ms");
    println!(
        "{:<22} {:<10} {:>9} {:>8} {:>10} {:>9} {:>12} {:>14}",
        "FMU", "profile", "sim [s]", "wall [ms]", "RT factor", "steps", "rhs evals", "ns per eval"
    );
    let cases: [(&str, &str, &[VarInfo], f64); 3] = [
        (
            "InvertedRollerScrew",
            inv::GUID,
            &inv::VARIABLES,
            inv::DEFAULT_EXPERIMENT.stop,
        ),
        (
            "RollerScrew",
            std_::GUID,
            &std_::VARIABLES,
            std_::DEFAULT_EXPERIMENT.stop,
        ),
        (
            "TwoStageRollerScrew",
            two::GUID,
            &two::VARIABLES,
            two::DEFAULT_EXPERIMENT.stop,
        ),
    ];
    for (id, guid, vars, stop) in cases {
        for (method, label) in [(0, "adaptive"), (1, "real-time"), (2, "implicit")] {
            // Best of 5 against noise.
            let f = (0..5)
                .map(|_| run(guid, vars, stop, method, 1e-3))
                .min_by(|a, b| a.wall.total_cmp(&b.wall))
                .unwrap();
            println!(
                "{:<22} {:<10} {:>9.3} {:>8.2} {:>10.1} {:>9} {:>12} {:>14.1}",
                id,
                label,
                f.simulated,
                f.wall * 1e3,
                f.simulated / f.wall,
                f.steps,
                f.rhs,
                f.wall * 1e9 / f.rhs as f64
            );
            if method == 1 {
                println!("{:<22} {:<10} worst fmi2DoStep of 1 ms: {:.1} us ({:.0} x faster than the step)", "", "", f.worst_step * 1e6, 1e-3 / f.worst_step);
            }
        }
    }
}
