//! A second, independent FMI 2.0 Co-Simulation importer for the roller screw FMUs.
//!
//! fmpy already validates and simulates the FMUs; this importer goes through the
//! `fmi` crate from the Rust package registry instead, whose model description schema is strict
//! (unknown attributes and elements are parse errors) and whose bindings load the
//! binary through libloading. It catches the class of problems fmpy tolerates.
//!
//! Usage: `fmi-crate-importer FMU...`. For each FMU it prints `ok <name> <steps> steps`,
//! or `FAIL <path>` followed by the problems found. Exit code 0 if every FMU passed,
//! 1 if any failed, 2 on bad usage.

use std::{
    collections::{HashMap, HashSet},
    f64::consts::PI,
    panic::{catch_unwind, AssertUnwindSafe},
    path::Path,
    process::ExitCode,
};

use fmi::{
    fmi2::{
        import::Fmi2Import,
        instance::{CoSimulation, Common, InstanceCS},
        schema::{Causality, Fmi2ModelDescription, ScalarVariableElement, SimpleTypeElement},
    },
    traits::FmiImport,
};
use hard_xml::xmlparser::{ElementEnd, Token, Tokenizer};

/// Relative tolerance of the physics checks.
const REL_TOL: f64 = 1e-9;
/// Roller speeds are states of the roller-level model: the orbit creeps behind the rigid
/// kinematics while the thread flanks slide (0.06 % inverted, 0.1 % two-stage, 0.55 %
/// standard at the default experiments), so 1 %.
const SPEED_TOL: f64 = 1e-2;
/// At most this many non-finite readings are reported per FMU.
const MAX_NONFINITE_REPORTS: usize = 10;

/// Prints the FMU's log messages (the fmi crate routes its logger callback to `log`).
struct StderrLogger;

impl log::Log for StderrLogger {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        metadata.level() <= log::Level::Warn
    }
    fn log(&self, record: &log::Record) {
        // The fmi crate calls `log::logger().log(..)` directly, bypassing the level filter.
        if self.enabled(record.metadata()) {
            eprintln!(
                "  [{} {}] {}",
                record.level(),
                record.target(),
                record.args()
            );
        }
    }
    fn flush(&self) {}
}

static LOGGER: StderrLogger = StderrLogger;

fn main() -> ExitCode {
    let _ = log::set_logger(&LOGGER).map(|()| log::set_max_level(log::LevelFilter::Warn));

    let paths: Vec<String> = std::env::args().skip(1).collect();
    if paths.is_empty() {
        eprintln!("usage: fmi-crate-importer FMU...");
        return ExitCode::from(2);
    }

    let mut failed = false;
    for path in &paths {
        let outcome =
            catch_unwind(AssertUnwindSafe(|| check_fmu(Path::new(path)))).unwrap_or_else(|panic| {
                let msg = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "unknown panic".to_owned());
                Err(vec![format!("panic while importing: {msg}")])
            });
        match outcome {
            Ok((name, steps)) => println!("ok {name} {steps} steps"),
            Err(problems) => {
                failed = true;
                println!("FAIL {path}");
                for p in problems {
                    println!("  - {p}");
                }
            }
        }
    }
    if failed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}

/// Display an error with its whole `source()` chain.
fn chain(err: &dyn std::error::Error) -> String {
    let mut s = err.to_string();
    let mut cur = err.source();
    while let Some(e) = cur {
        let t = e.to_string();
        if !s.contains(&t) {
            s.push_str(": ");
            s.push_str(&t);
        }
        cur = e.source();
    }
    s
}

/// Import, check and simulate one FMU. Returns (model identifier, steps) or the problems.
fn check_fmu(path: &Path) -> Result<(String, usize), Vec<String>> {
    // 1. Open, extract, and parse modelDescription.xml with the crate's FMI 2.0 schema.
    let import: Fmi2Import = fmi::import::from_path(path).map_err(|e| {
        vec![format!(
            "fmi crate could not import the FMU (modelDescription.xml rejected or archive \
             unreadable): {} [{e:?}]",
            chain(&e)
        )]
    })?;
    let md = import.model_description();
    let mut problems = Vec::new();

    // 2. Static checks of the model description.
    check_description(&import, md, &mut problems);
    let Some(cs) = md.co_simulation.as_ref() else {
        return Err(problems);
    };
    let name = cs.model_identifier.clone();
    let Some(de) = md.default_experiment.as_ref() else {
        problems.push("no DefaultExperiment".to_owned());
        return Err(problems);
    };
    let start = de.start_time.unwrap_or(0.0);
    let (Some(stop), Some(step)) = (de.stop_time, de.step_size) else {
        problems.push(format!(
            "DefaultExperiment must give stopTime and stepSize (got stopTime={:?}, stepSize={:?})",
            de.stop_time, de.step_size
        ));
        return Err(problems);
    };
    if !(step > 0.0 && step.is_finite() && stop > start && stop.is_finite()) {
        problems.push(format!(
            "DefaultExperiment unusable: startTime={start}, stopTime={stop}, stepSize={step}"
        ));
        return Err(problems);
    }

    // 3. Simulate through the crate's Co-Simulation API.
    let steps = match simulate(&import, md, de.tolerance, start, stop, step, &mut problems) {
        Ok(steps) => steps,
        Err(e) => {
            problems.push(e);
            return Err(problems);
        }
    };

    if problems.is_empty() {
        Ok((name, steps))
    } else {
        Err(problems)
    }
}

/// One ScalarVariable's unit attributes, read from the raw XML.
#[derive(Debug, Default)]
struct RawVar {
    name: String,
    type_elem: String,
    unit: Option<String>,
    display_unit: Option<String>,
    declared_type: Option<String>,
}

/// fmi-schema 0.8 drops `unit`/`displayUnit` of a ScalarVariable's `<Real>` (that struct is
/// not strict and has no such fields), so they are read here with the XML tokenizer that
/// hard-xml (and so fmi-schema) uses.
fn raw_variables(xml: &str) -> Result<Vec<RawVar>, String> {
    let mut vars: Vec<RawVar> = Vec::new();
    // Element stack of local names.
    let mut stack: Vec<String> = Vec::new();
    let mut current: Option<String> = None; // element whose attributes are being read
    for token in Tokenizer::from(xml) {
        let token = token.map_err(|e| format!("XML tokenizer: {e}"))?;
        match token {
            Token::ElementStart { local, .. } => {
                let local = local.as_str().to_owned();
                let parent = stack.last().map(String::as_str);
                if local == "ScalarVariable" && parent == Some("ModelVariables") {
                    vars.push(RawVar::default());
                } else if parent == Some("ScalarVariable")
                    && stack.len() >= 2
                    && stack[stack.len() - 2] == "ModelVariables"
                {
                    if let Some(v) = vars.last_mut() {
                        v.type_elem = local.clone();
                    }
                }
                current = Some(local.clone());
                stack.push(local);
            }
            Token::Attribute { local, value, .. } => {
                let in_var = stack.len() >= 2 && stack[stack.len() - 2] == "ModelVariables";
                let in_type = stack.len() >= 3
                    && stack[stack.len() - 3] == "ModelVariables"
                    && stack[stack.len() - 2] == "ScalarVariable";
                let Some(v) = vars.last_mut() else { continue };
                let (key, value) = (local.as_str(), value.as_str().to_owned());
                if in_var && current.as_deref() == Some("ScalarVariable") && key == "name" {
                    v.name = value;
                } else if in_type {
                    match key {
                        "unit" => v.unit = Some(value),
                        "displayUnit" => v.display_unit = Some(value),
                        "declaredType" => v.declared_type = Some(value),
                        _ => {}
                    }
                }
            }
            Token::ElementEnd { end, .. } => match end {
                ElementEnd::Open => {}
                ElementEnd::Empty | ElementEnd::Close(..) => {
                    stack.pop();
                }
            },
            _ => {}
        }
    }
    Ok(vars)
}

fn check_description(import: &Fmi2Import, md: &Fmi2ModelDescription, problems: &mut Vec<String>) {
    // fmiVersion
    if md.fmi_version != "2.0" {
        problems.push(format!(
            "fmiModelDescription@fmiVersion is {:?}, expected \"2.0\"",
            md.fmi_version
        ));
    }

    // CoSimulation element and its binary.
    match md.co_simulation.as_ref() {
        None => problems.push("no <CoSimulation> element".to_owned()),
        Some(cs) => {
            let id = &cs.model_identifier;
            let bin_dir = import.archive_path().join("binaries").join("linux64");
            let mut libs: Vec<String> = std::fs::read_dir(&bin_dir)
                .map(|rd| {
                    rd.filter_map(|e| e.ok())
                        .map(|e| e.file_name().to_string_lossy().into_owned())
                        .filter(|n| n.ends_with(".so"))
                        .collect()
                })
                .unwrap_or_default();
            libs.sort();
            let expected = format!("{id}.so");
            if libs != [expected.clone()] {
                problems.push(format!(
                    "CoSimulation@modelIdentifier={id:?} but binaries/linux64 holds {libs:?} \
                     (expected exactly [{expected:?}])"
                ));
            }
            match import.shared_lib_path(id) {
                Ok(p) if import.archive_path().join(&p).is_file() => {}
                Ok(p) => problems.push(format!(
                    "fmi crate looks for {} but it is missing",
                    p.display()
                )),
                Err(e) => problems.push(format!("fmi crate has no library path: {}", chain(&e))),
            }
        }
    }

    // ModelStructure/Outputs lists exactly the causality="output" variables.
    let vars = &md.model_variables.variables;
    let output_indices: HashSet<u32> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| i as u32 + 1)
        .collect();
    let mut listed: HashSet<u32> = HashSet::new();
    for u in &md.model_structure.outputs.unknowns {
        if !listed.insert(u.index) {
            problems.push(format!(
                "ModelStructure/Outputs lists index {} twice",
                u.index
            ));
        }
        match vars.get((u.index as usize).wrapping_sub(1)) {
            None => problems.push(format!(
                "ModelStructure/Outputs/Unknown@index={} is out of range (1..={})",
                u.index,
                vars.len()
            )),
            Some(v) if v.causality != Causality::Output => problems.push(format!(
                "ModelStructure/Outputs/Unknown@index={} is {:?} with causality {}, not an output",
                u.index, v.name, v.causality
            )),
            Some(_) => {}
        }
        for d in &u.dependencies {
            if *d == 0 || *d as usize > vars.len() {
                problems.push(format!(
                    "ModelStructure/Outputs/Unknown@index={} depends on out-of-range index {d}",
                    u.index
                ));
            }
        }
    }
    let mut missing: Vec<u32> = output_indices.difference(&listed).copied().collect();
    missing.sort();
    for i in missing {
        problems.push(format!(
            "output {:?} (index {i}) is not listed in ModelStructure/Outputs",
            vars[i as usize - 1].name
        ));
    }

    // Units: every unit used is declared in UnitDefinitions (display units under their unit).
    let units: HashMap<&str, HashSet<&str>> = md
        .unit_definitions
        .as_ref()
        .map(|ud| {
            ud.units
                .iter()
                .map(|u| {
                    (
                        u.name.as_str(),
                        u.display_unit.iter().map(|d| d.name.as_str()).collect(),
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    let check_unit =
        |problems: &mut Vec<String>, what: &str, unit: Option<&str>, display: Option<&str>| {
            if let Some(unit) = unit {
                match units.get(unit) {
                    None => problems.push(format!(
                        "{what}: unit {unit:?} is not declared in UnitDefinitions"
                    )),
                    Some(displays) => {
                        if let Some(d) = display {
                            if !displays.contains(d) {
                                problems.push(format!(
                                "{what}: displayUnit {d:?} is not a DisplayUnit of unit {unit:?} \
                                 in UnitDefinitions"
                            ));
                            }
                        }
                    }
                }
            } else if let Some(d) = display {
                problems.push(format!("{what}: displayUnit {d:?} without a unit"));
            }
        };
    let mut simple_types: HashMap<&str, Option<&str>> = HashMap::new();
    if let Some(td) = md.type_definitions.as_ref() {
        for t in &td.types {
            let unit = match &t.elem {
                SimpleTypeElement::Real(r) => {
                    check_unit(
                        problems,
                        &format!("SimpleType {:?}", t.name),
                        r.unit.as_deref(),
                        r.display_unit.as_deref(),
                    );
                    r.unit.as_deref()
                }
                _ => None,
            };
            simple_types.insert(t.name.as_str(), unit);
        }
    }
    let xml = match std::fs::read_to_string(import.archive_path().join("modelDescription.xml")) {
        Ok(x) => x,
        Err(e) => {
            problems.push(format!("cannot re-read modelDescription.xml: {e}"));
            return;
        }
    };
    match raw_variables(&xml) {
        Err(e) => problems.push(e),
        Ok(raw) => {
            let parsed: Vec<&str> = vars.iter().map(|v| v.name.as_str()).collect();
            let scanned: Vec<&str> = raw.iter().map(|v| v.name.as_str()).collect();
            if parsed != scanned {
                problems.push(format!(
                    "unit scan out of step with the fmi crate's ModelVariables \
                     ({} vs {} variables)",
                    scanned.len(),
                    parsed.len()
                ));
            }
            for v in &raw {
                let what = format!("ScalarVariable {:?} <{}>", v.name, v.type_elem);
                let mut unit = v.unit.as_deref();
                if let Some(dt) = v.declared_type.as_deref() {
                    match simple_types.get(dt) {
                        None => problems.push(format!(
                            "{what}: declaredType {dt:?} is not in TypeDefinitions"
                        )),
                        Some(t_unit) => unit = unit.or(*t_unit),
                    }
                }
                check_unit(problems, &what, unit, v.display_unit.as_deref());
                if v.type_elem == "Real" && unit.is_none() {
                    problems.push(format!("{what}: Real variable without a unit"));
                }
            }
        }
    }
}

/// Instantiate, initialize and step to the stop time; check outputs and physics.
fn simulate(
    import: &Fmi2Import,
    md: &Fmi2ModelDescription,
    tolerance: Option<f64>,
    start: f64,
    stop: f64,
    step: f64,
    problems: &mut Vec<String>,
) -> Result<usize, String> {
    let mut inst: InstanceCS = import
        .instantiate_cs("fmi-crate-importer", false, false)
        .map_err(|e| format!("fmi2Instantiate (CoSimulation) failed: {}", chain(&e)))?;

    let version = Common::get_version(&inst).to_owned();
    if version != "2.0" {
        problems.push(format!(
            "fmi2GetVersion returned {version:?}, expected \"2.0\""
        ));
    }
    let platform = Common::get_types_platform(&inst).to_owned();
    if platform != "default" {
        problems.push(format!(
            "fmi2GetTypesPlatform returned {platform:?}, expected \"default\""
        ));
    }

    Common::setup_experiment(&mut inst, tolerance, start, Some(stop))
        .map_err(|e| format!("fmi2SetupExperiment({tolerance:?}, {start}, {stop}): {e}"))?;
    Common::enter_initialization_mode(&mut inst)
        .map_err(|e| format!("fmi2EnterInitializationMode: {e}"))?;
    Common::exit_initialization_mode(&mut inst)
        .map_err(|e| format!("fmi2ExitInitializationMode: {e}"))?;

    // Every Real output, by value reference from the parsed description.
    let outputs: Vec<(&str, u32)> = md
        .model_variables
        .variables
        .iter()
        .filter(|v| {
            v.causality == Causality::Output && matches!(v.elem, ScalarVariableElement::Real(_))
        })
        .map(|v| (v.name.as_str(), v.value_reference))
        .collect();
    if outputs.is_empty() {
        problems.push("no Real outputs".to_owned());
    }
    let vrs: Vec<u32> = outputs.iter().map(|(_, vr)| *vr).collect();
    let mut values = vec![0.0; vrs.len()];
    let mut nonfinite = 0usize;
    let mut read =
        |inst: &mut InstanceCS, t: f64, problems: &mut Vec<String>| -> Result<(), String> {
            Common::get_real(inst, &vrs, &mut values).map_err(|e| {
                format!(
                    "fmi2GetReal of the {} Real outputs at t={t}: {e}",
                    vrs.len()
                )
            })?;
            for ((name, _), v) in outputs.iter().zip(&values) {
                if !v.is_finite() {
                    nonfinite += 1;
                    if nonfinite <= MAX_NONFINITE_REPORTS {
                        problems.push(format!("output {name:?} = {v} at t={t}"));
                    }
                }
            }
            Ok(())
        };
    read(&mut inst, start, problems)?;

    // Step with the DefaultExperiment stepSize to the stop time (a shorter last step only if
    // stopTime - startTime is not a whole number of steps).
    let n_steps = (((stop - start) / step) - 1e-9).ceil().max(1.0) as usize;
    let mut t = start;
    for i in 0..n_steps {
        let t_next = if i + 1 == n_steps {
            stop
        } else {
            start + (i + 1) as f64 * step
        };
        let h = t_next - t;
        CoSimulation::do_step(&inst, t, h, true)
            .map_err(|e| format!("fmi2DoStep(t={t}, h={h}) step {} of {n_steps}: {e}", i + 1))?;
        t = t_next;
        read(&mut inst, t, problems)?;
    }
    if nonfinite > MAX_NONFINITE_REPORTS {
        problems.push(format!("... {nonfinite} non-finite output readings in all"));
    }

    // 4. Physics figures by name, at the stop time.
    let name = md
        .co_simulation
        .as_ref()
        .map(|cs| cs.model_identifier.as_str())
        .unwrap_or("");
    check_physics(name, md, &mut inst, problems);

    // 5. Terminate, then free (fmi2FreeInstance runs when the instance is dropped).
    Common::terminate(&mut inst).map_err(|e| format!("fmi2Terminate: {e}"))?;
    drop(inst);
    Ok(n_steps)
}

fn real_by_name(
    md: &Fmi2ModelDescription,
    inst: &mut InstanceCS,
    name: &str,
) -> Result<f64, String> {
    let var = md
        .model_variable_by_name(name)
        .map_err(|e| format!("physics check: {e}"))?;
    if !matches!(var.elem, ScalarVariableElement::Real(_)) {
        return Err(format!("physics check: {name:?} is not a Real"));
    }
    let mut v = [0.0];
    Common::get_real(inst, &[var.value_reference], &mut v)
        .map_err(|e| format!("fmi2GetReal({name:?}): {e}"))?;
    Ok(v[0])
}

fn expect_close(problems: &mut Vec<String>, what: &str, got: f64, want: f64) {
    expect_close_to(problems, what, got, want, REL_TOL);
}

fn expect_close_to(problems: &mut Vec<String>, what: &str, got: f64, want: f64, tol: f64) {
    let ok = got.is_finite() && (got - want).abs() <= tol * want.abs().max(f64::MIN_POSITIVE);
    if !ok {
        problems.push(format!(
            "physics: final {what} = {got:.17e}, expected {want:.17e} (rel. error {:.3e}, \
             tolerance {tol:e})",
            (got - want).abs() / want.abs()
        ));
    }
}

fn check_physics(
    model: &str,
    md: &Fmi2ModelDescription,
    inst: &mut InstanceCS,
    problems: &mut Vec<String>,
) {
    let mut get = |name: &str, problems: &mut Vec<String>| match real_by_name(md, inst, name) {
        Ok(v) => Some(v),
        Err(e) => {
            problems.push(e);
            None
        }
    };
    match model {
        "InvertedRollerScrew" => {
            // 1200 rpm.
            let speed = 1200.0 * 2.0 * PI / 60.0;
            if let Some(v) = get("drive.speed", problems) {
                expect_close(problems, "drive.speed", v, speed);
            }
            if let Some(v) = get("rollerOrbitSpeed", problems) {
                expect_close_to(problems, "rollerOrbitSpeed", v, 0.625 * speed, SPEED_TOL);
            }
        }
        "TwoStageRollerScrew" => {
            if let Some(v) = get("drive.speed", problems) {
                expect_close(problems, "drive.speed", v, 800.0 * PI / 180.0);
            }
            if let Some(v) = get("stage1.rollerOrbitSpeed", problems) {
                expect_close_to(
                    problems,
                    "stage1.rollerOrbitSpeed",
                    v,
                    300.0 * PI / 180.0,
                    SPEED_TOL,
                );
            }
        }
        "RollerScrew" => {
            let speed = get("drive.speed", problems);
            let orbit = get("rollerOrbitSpeed", problems);
            if let (Some(speed), Some(orbit)) = (speed, orbit) {
                if speed == 0.0 || !speed.is_finite() {
                    problems.push(format!(
                        "physics: final drive.speed = {speed}, so the orbit ratio check is void"
                    ));
                } else {
                    // 27/9 mm (seed 000's design made helix-consistent).
                    expect_close_to(
                        problems,
                        "rollerOrbitSpeed",
                        orbit,
                        speed * 27.0 / (2.0 * 36.0),
                        SPEED_TOL,
                    );
                }
            }
        }
        // The servo motor's arm goes here.
        "ServoMotor" => {
            // Default experiment: locked shaft, a 5 N m torque step at t = 0 with K_t =
            // 1.6 N m/A; after 0.05 s = 314 current-loop time constants the q current is on
            // its reference 5 / 1.6 A, the shaft torque K_t i_q (no friction at standstill),
            // and the electrical energy went into copper loss and the magnetic field only.
            if let Some(v) = get("current.q", problems) {
                expect_close_to(problems, "current.q", v, 5.0 / 1.6, 1e-9);
            }
            if let Some(v) = get("shaft.torque", problems) {
                expect_close_to(problems, "shaft.torque", v, 5.0, 1e-9);
            }
            let el = get("energy.electrical", problems);
            let cu = get("energy.copperLoss", problems);
            let stored = get("energy.stored", problems);
            if let (Some(el), Some(cu), Some(stored)) = (el, cu, stored) {
                expect_close_to(
                    problems,
                    "energy.copperLoss + energy.stored",
                    cu + stored,
                    el,
                    1e-8,
                );
            }
        }
        "GearPair" => {
            // The default experiment ends after 100 forcing periods at Omega = 1: the phase
            // phi = Omega tau is back at 0 (mod 2 pi, so either side of the wrap).
            if let Some(phase) = get("excitationPhase", problems) {
                let off = phase.min(2.0 * PI - phase);
                if !(off.abs() < 1e-9) {
                    problems.push(format!(
                        "physics: final excitationPhase = {phase:.17e}, expected 0 mod 2 pi"
                    ));
                }
            }
        }
        // The position controller's and the load profile's arms go here.
        "PositionController" => {
            // The default experiment's 10 mm double-S move (90 mm/s, 3 m/s2, 300 m/s3) takes
            // h/v + v/a + a/j = 0.151111 s by hand and ends at its target exactly, before the
            // stop time 0.2 s.
            if let Some(t) = get("profile.moveTime", problems) {
                expect_close_to(
                    problems,
                    "profile.moveTime",
                    t,
                    0.01 / 0.09 + 0.03 + 0.01,
                    1e-12,
                );
            }
            if let Some(x) = get("positionReference", problems) {
                if x != 0.01 {
                    problems.push(format!(
                        "physics: final positionReference = {x:.17e}, expected the target 0.01 exactly"
                    ));
                }
            }
        }
        "LoadProfile" => {
            // The default table ramps to -20 kN at 50 ms and holds it.
            if let Some(f) = get("force", problems) {
                expect_close_to(problems, "force", f, -20e3, 1e-15);
            }
        }
        other => problems.push(format!(
            "no physics reference for modelIdentifier {other:?} (known: GearPair, RollerScrew, \
             InvertedRollerScrew, TwoStageRollerScrew, ServoMotor, PositionController, \
             LoadProfile)"
        )),
    }
}
