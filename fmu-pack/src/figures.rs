//! `fmu-pack figures DIR`: the elastic thread figures of each FMU's default design, computed
//! with the library itself: stiffness against load, load share per thread at the baseline
//! load, safety factors. Writes CSV files for the plots, `thread_figures.csv` (one row per
//! stage: the numbers the README and the documentation quote, filled in by
//! `fmu-pack/experiments.py --publish`) and prints a summary as each design is done.
//!
//! The figures need each mechanism's typed values (stages, elastic thread models), which the
//! registry's object-safe models do not show, so the mechanisms are listed here by type; an
//! FMU of the registry missing from the list is named in a note.

use rollerscrew::bindings::roller_screws::{Mechanism, Model};
use rollerscrew::generated::{
    inverted_roller_screw as inv, roller_screw as std_, two_stage_roller_screw as two,
};
use rollerscrew::registry::FMUS;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// Header of `thread_figures.csv`.
const SUMMARY_HEADER: &str = "fmu,stage,rollers,threads,load_N,stiffness_N_per_m,half_load_stiffness_N_per_m,deflection_m,first_nut_share,first_screw_share,even_share,peak_pressure_Pa,root_stress_Pa,slenderness,length_factor_ratio,critical_load_N,buckling_safety_factor,core_stress_Pa,equivalent_stress_Pa,strength_safety_factor\n";

fn one<V: Mechanism>(dir: &Path, rows: &mut String) -> Result<(&'static str, String), String> {
    let id = V::model_identifier();
    let mut m = Model::<V>::new();
    let t0 = Instant::now();
    m.initialize(0.0)?;
    let build = t0.elapsed().as_secs_f64();
    let baseline = -m.values.load().force;
    let mut summary = format!("{id}: thread model built in {:.3} s\n", build);
    let mut stiff = String::from("stage,load_N,stiffness_N_per_m,deflection_m\n");
    let mut share = String::from("stage,thread,nut_share,screw_share\n");
    let mut stage_rows = Vec::new();
    for (i, el) in m.elastic().iter().enumerate() {
        let c = &el.curve;
        for k in 0..c.u.len() {
            writeln!(stiff, "{},{},{},{}", i + 1, c.f[k], c.s[k], c.u[k]).unwrap();
        }
        let n = m.values.stage(i).engaged_threads as usize;
        let (mut nut, mut screw) = (vec![0.0; n], vec![0.0; n]);
        el.shares(baseline, &mut nut, &mut screw);
        for t in 0..n {
            writeln!(share, "{},{},{},{}", i + 1, t + 1, nut[t], screw[t]).unwrap();
        }
        let u = c.deflection(baseline);
        let state = el.state(baseline, u);
        let k_half = c.force(c.deflection(0.5 * baseline)).1;
        stage_rows.push(format!(
            "{id},{},{},{n},{baseline},{},{k_half},{u},{},{},{},{},{}",
            i + 1,
            m.values.stage(i).roller_count,
            state.stiffness,
            nut[0],
            screw[0],
            1.0 / n as f64,
            state.max_contact_pressure,
            state.root_stress
        ));
        writeln!(
            summary,
            "  stage {}: at {:.1} kN: stiffness {:.0} N/µm (at half load {:.0} N/µm), deflection {:.2} µm, first-thread share nut {:.3} screw {:.3} (even share {:.3}), peak Hertz pressure {:.0} MPa, root stress {:.0} MPa",
            i + 1,
            baseline * 1e-3,
            state.stiffness * 1e-6,
            k_half * 1e-6,
            u * 1e6,
            nut[0],
            screw[0],
            1.0 / n as f64,
            state.max_contact_pressure * 1e-6,
            state.root_stress * 1e-6
        )
        .unwrap();
    }
    std::fs::write(dir.join(format!("{id}_stiffness.csv")), stiff).map_err(|e| e.to_string())?;
    std::fs::write(dir.join(format!("{id}_shares.csv")), share).map_err(|e| e.to_string())?;
    // Strength and buckling at the baseline load: static figures, from the lumped model
    // started in static equilibrium (the roller level starts without friction and rings).
    m.values.ramp_mut().duration = 0.0;
    m.values.dynamics_mut().model = 0;
    m.initialize(0.0)?;
    m.step(1e-3).map_err(|e| format!("{e:?}"))?;
    let st = m.values.strength();
    writeln!(
        summary,
        "  column: slenderness {:.1}, mu2 {:.3}, critical load {:.1} kN, buckling safety factor {:.2} at {:.1} kN",
        st.slenderness,
        st.length_factor_ratio,
        st.critical_load * 1e-3,
        st.buckling_safety_factor,
        baseline * 1e-3
    )
    .unwrap();
    for (i, row) in stage_rows.iter().enumerate() {
        let s = m.values.stage(i);
        writeln!(
            rows,
            "{row},{},{},{},{},{},{},{}",
            st.slenderness,
            st.length_factor_ratio,
            st.critical_load,
            st.buckling_safety_factor,
            s.core_stress,
            s.equivalent_stress,
            s.strength_safety_factor
        )
        .unwrap();
    }
    for i in 0..V::STAGES {
        let s = m.values.stage(i);
        writeln!(
            summary,
            "  stage {} screw core: axial stress (Two-Stage) {:.1} MPa, von Mises {:.1} MPa, strength safety factor {:.2}",
            i + 1,
            s.core_stress * 1e-6,
            s.equivalent_stress * 1e-6,
            s.strength_safety_factor
        )
        .unwrap();
    }
    Ok((id, summary))
}

pub fn run(dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    let mut rows = String::from(SUMMARY_HEADER);
    type Figure = fn(&Path, &mut String) -> Result<(&'static str, String), String>;
    let designs: [Figure; 3] = [one::<std_::Values>, one::<inv::Values>, one::<two::Values>];
    let mut done = Vec::new();
    for f in designs {
        let (id, summary) = f(dir, &mut rows)?;
        print!("thread figures of {id}:\n{summary}");
        done.push(id);
    }
    for e in FMUS {
        if !matches!(e.mechanism, "standard" | "inverted" | "two-stage") {
            println!(
                "{}: no thread figures (a {} has no threads)",
                e.model_identifier, e.mechanism
            );
        } else if !done.contains(&e.model_identifier) {
            println!(
                "{}: no figures (not in the list of fmu-pack/src/figures.rs)",
                e.model_identifier
            );
        }
    }
    let path = dir.join("thread_figures.csv");
    std::fs::write(&path, rows).map_err(|e| e.to_string())?;
    println!("thread figures -> {}", path.display());
    Ok(())
}
