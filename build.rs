//! Generates, from the variable tables in `modelDescription/`, each FMU's
//! `modelDescription.xml` and the Rust code the library dispatches on (value references,
//! typed parameter structs, get/set accessors, variable metadata for the docs). The GUID
//! is a hash of the generated description, so any change to a table changes the GUID.
//!
//! The FMUs are the files of `modelDescription/` (every `*.xml` but `common.xml`, sorted by
//! file name). Each needs a binding, `src/bindings/<snake_id>.rs`; this script declares the
//! binding modules (`bindings.rs`) and writes the registry of all FMUs (`FMUS`, with the
//! variables), so no list of FMUs is typed out anywhere.

use serde::Deserialize;
use std::collections::{BTreeSet, HashMap};
use std::fmt::Write as _;
use std::path::Path;

#[derive(Deserialize)]
struct Tables {
    #[serde(rename = "UnitDefinitions")]
    units: UnitDefs,
    #[serde(rename = "Group", default)]
    groups: Vec<Group>,
}

#[derive(Deserialize)]
struct UnitDefs {
    #[serde(rename = "Unit", default)]
    units: Vec<Unit>,
}

#[derive(Deserialize)]
struct Unit {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@kg")]
    kg: Option<i32>,
    #[serde(rename = "@m")]
    m: Option<i32>,
    #[serde(rename = "@s")]
    s: Option<i32>,
    #[serde(rename = "@rad")]
    rad: Option<i32>,
    /// Ampere (the servo motor's currents, voltages, inductances).
    #[serde(rename = "@A")]
    a: Option<i32>,
    #[serde(rename = "Display", default)]
    displays: Vec<Display>,
}

#[derive(Deserialize)]
struct Display {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@factor")]
    factor: f64,
}

#[derive(Deserialize)]
struct Group {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@doc")]
    doc: String,
    #[serde(rename = "Var", default)]
    vars: Vec<Var>,
}

#[derive(Deserialize, Clone)]
struct Var {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@type")]
    ty: String,
    #[serde(rename = "@causality")]
    causality: String,
    #[serde(rename = "@variability")]
    variability: String,
    #[serde(rename = "@unit")]
    unit: Option<String>,
    #[serde(rename = "@displayUnit")]
    display_unit: Option<String>,
    #[serde(rename = "@min")]
    min: Option<String>,
    #[serde(rename = "@max")]
    max: Option<String>,
    #[serde(rename = "@start")]
    start: Option<String>,
    #[serde(rename = "@description")]
    description: String,
    #[serde(rename = "@inputs")]
    inputs: Option<String>,
    #[serde(rename = "@initial")]
    initial: Option<String>,
    /// Capacity of an array variable (the Rust field is `[T; array]`).
    #[serde(rename = "@array")]
    array: Option<usize>,
}

#[derive(Deserialize)]
struct Fmu {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: String,
    #[serde(rename = "@mechanism")]
    mechanism: String,
    #[serde(rename = "@modelName")]
    model_name: String,
    #[serde(rename = "@description")]
    description: String,
    #[serde(rename = "DefaultExperiment")]
    experiment: Experiment,
    #[serde(rename = "Use", default)]
    uses: Vec<Use>,
    #[serde(rename = "Set", default)]
    sets: Vec<Set>,
}

#[derive(Deserialize)]
struct Experiment {
    #[serde(rename = "@startTime")]
    start: f64,
    #[serde(rename = "@stopTime")]
    stop: f64,
    #[serde(rename = "@stepSize")]
    step: f64,
}

#[derive(Deserialize)]
struct Use {
    #[serde(rename = "@group")]
    group: String,
    #[serde(rename = "@prefix")]
    prefix: String,
    #[serde(rename = "@field")]
    field: Option<String>,
    /// Elements of the group's array variables this FMU exposes (at most their capacity).
    #[serde(rename = "@size")]
    size: Option<usize>,
}

#[derive(Deserialize)]
struct Set {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@start")]
    start: Option<String>,
    #[serde(rename = "@description")]
    description: Option<String>,
    #[serde(rename = "@initial")]
    initial: Option<String>,
    #[serde(rename = "@max")]
    max: Option<String>,
}

/// One variable of one FMU after the group is placed and the FMU's settings applied.
struct Flat {
    var: Var,
    full_name: String,
    group: String,
    field: String,
    prefix: String,
    /// Element of an array variable (0-based).
    index: Option<usize>,
    vr: u32,
}

impl Flat {
    /// Rust place expression of this variable inside `Values`.
    fn place(&self) -> String {
        match self.index {
            Some(k) => format!("{}.{}[{k}]", self.field, ident(&self.var.name)),
            None => format!("{}.{}", self.field, ident(&self.var.name)),
        }
    }
}

/// Rust field of a variable: its name in snake case; a structured array name such as
/// `roller[#].screwContactForce` becomes `roller_screw_contact_force`.
fn ident(name: &str) -> String {
    snake(&name.replace("[#]", "").replace('.', "_"))
}

fn snake(name: &str) -> String {
    let mut s = String::new();
    for (i, c) in name.chars().enumerate() {
        if c.is_ascii_uppercase() {
            if i > 0 {
                s.push('_');
            }
            s.push(c.to_ascii_lowercase());
        } else {
            s.push(c);
        }
    }
    s
}

fn read(path: &Path) -> String {
    println!("cargo:rerun-if-changed={}", path.display());
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// "1200 rpm" -> SI value via the display unit's factor (display = factor * SI).
fn parse_value(text: &str, units: &UnitDefs, what: &str) -> f64 {
    let mut it = text.split_whitespace();
    let num: f64 = it
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{what}: bad number {text:?}"));
    match it.next() {
        None => num,
        Some(du) => {
            let f = units
                .units
                .iter()
                .flat_map(|u| u.displays.iter())
                .find(|d| d.name == du)
                .unwrap_or_else(|| panic!("{what}: unknown display unit {du}"))
                .factor;
            num / f
        }
    }
}

fn fmt_f64(x: f64) -> String {
    // Shortest representation that round-trips; always a valid xs:double and Rust literal.
    format!("{x:?}")
}

fn hash64(data: &[u8], seed: u64) -> u64 {
    // FNV-1a, seeded; two seeds make the 128-bit GUID.
    let mut h = 0xcbf29ce484222325u64 ^ seed;
    for &b in data {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

fn xml_escape(s: &str) -> String {
    quick_xml::escape::escape(s).into_owned()
}

/// The FMUs: the model identifiers of every `*.xml` in `dir` but `common.xml`, sorted.
fn discover_fmus(dir: &Path) -> Vec<String> {
    let mut ids: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| {
            e.unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
                .path()
        })
        .filter(|p| p.extension().is_some_and(|x| x == "xml"))
        .map(|p| {
            p.file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or_else(|| panic!("{}: file name is not UTF-8", p.display()))
                .to_string()
        })
        .filter(|id| id != "common")
        .collect();
    ids.sort();
    assert!(
        !ids.is_empty(),
        "{}: no FMU tables (*.xml besides common.xml)",
        dir.display()
    );
    ids
}

/// The binding file of each FMU (`src/bindings/<snake_id>.rs`), checked both ways: every
/// FMU has one, and every binding file (but mod.rs) belongs to an FMU.
fn binding_files(dir: &Path, ids: &[String]) -> Vec<(String, std::path::PathBuf)> {
    let mut out = Vec::new();
    for id in ids {
        let m = snake(id);
        let path = dir.join(format!("{m}.rs"));
        assert!(
            path.is_file(),
            "modelDescription/{id}.xml has no binding: create src/bindings/{m}.rs with \
             `pub fn instantiate() -> Box<dyn crate::fmi::adapter::FmuModel>` (see the \
             other files in src/bindings/)"
        );
        out.push((m, path));
    }
    let known: BTreeSet<String> = out.iter().map(|(m, _)| format!("{m}.rs")).collect();
    for e in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        if let Some(m) = name.strip_suffix(".rs").filter(|m| *m != "mod") {
            let camel: String = m.split('_').map(camel).collect();
            assert!(
                known.contains(&name),
                "src/bindings/{name} belongs to no FMU: there is no modelDescription/{camel}.xml \
                 (remove the binding or add the table)"
            );
        }
    }
    out
}

fn main() {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let root = manifest.join("modelDescription");
    let bindings_dir = manifest.join("src").join("bindings");
    println!("cargo:rerun-if-changed={}", root.display());
    println!("cargo:rerun-if-changed={}", bindings_dir.display());
    let fmus = discover_fmus(&root);
    let bindings = binding_files(&bindings_dir, &fmus);
    let common: Tables = quick_xml::de::from_str(&read(&root.join("common.xml")))
        .expect("modelDescription/common.xml");
    let groups: HashMap<&str, &Group> =
        common.groups.iter().map(|g| (g.name.as_str(), g)).collect();
    let out_dir = std::env::var("OUT_DIR").unwrap();
    let out_dir = Path::new(&out_dir);
    let mut rs = String::new();
    writeln!(
        rs,
        "// Generated by build.rs from modelDescription/*.xml. Do not edit."
    )
    .unwrap();
    write_groups(&mut rs, &common);
    write_units(&mut rs, &common);
    for id in &fmus {
        let fmu = read_fmu(&root, id);
        let flat = flatten(&fmu, &groups);
        let (guid, xml) = guid_and_xml(&fmu, &flat, &common.units);
        std::fs::write(out_dir.join(format!("{id}.xml")), &xml).unwrap();
        write_fmu_module(&mut rs, &fmu, &flat, &guid, &common.units);
    }
    write_registry(&mut rs, &fmus);
    std::fs::write(out_dir.join("variables.rs"), rs).unwrap();
    write_bindings(out_dir, &bindings);
    println!("cargo:rerun-if-changed=build.rs");
}

/// Text for a generated doc comment: the brackets escaped, so rustdoc reads a unit such as
/// `[m]` or a name such as `roller[#]` as text, not as an intra-doc link.
fn doc_text(s: &str) -> String {
    s.replace('[', "\\[").replace(']', "\\]")
}

/// Writes `mod groups`: one struct per group of `common.xml`, with its `Default` (the starts).
fn write_groups(rs: &mut String, common: &Tables) {
    writeln!(rs, "pub mod groups {{").unwrap();
    for g in &common.groups {
        writeln!(rs, "    /// {}", doc_text(&g.doc)).unwrap();
        writeln!(
            rs,
            "    #[derive(Clone, Debug, PartialEq)]\n    pub struct {} {{",
            g.name
        )
        .unwrap();
        for v in &g.vars {
            let unit = v.unit.as_deref().unwrap_or("1");
            writeln!(
                rs,
                "        /// {} \\[{}\\] ({}, {})",
                doc_text(&v.description),
                doc_text(unit),
                v.causality,
                v.variability
            )
            .unwrap();
            match v.array {
                Some(n) => writeln!(
                    rs,
                    "        pub {}: [{}; {n}],",
                    ident(&v.name),
                    rust_type(&v.ty)
                )
                .unwrap(),
                None => {
                    writeln!(rs, "        pub {}: {},", ident(&v.name), rust_type(&v.ty)).unwrap()
                }
            }
        }
        writeln!(rs, "    }}\n    impl Default for {} {{\n        fn default() -> Self {{\n            Self {{", g.name).unwrap();
        for v in &g.vars {
            let value = rust_value(v, v.start.as_deref(), &common.units);
            match v.array {
                Some(n) => {
                    writeln!(rs, "                {}: [{value}; {n}],", ident(&v.name)).unwrap()
                }
                None => writeln!(rs, "                {}: {value},", ident(&v.name)).unwrap(),
            }
        }
        writeln!(rs, "            }}\n        }}\n    }}").unwrap();
    }
    writeln!(rs, "}}").unwrap();
}

/// The capability flags of `<CoSimulation>`, the same for every FMU, in the order written:
/// one list for modelDescription.xml and, as `COSIMULATION`, for the documentation page.
const COSIMULATION: [(&str, &str); 10] = [
    ("needsExecutionTool", "false"),
    ("canHandleVariableCommunicationStepSize", "true"),
    ("canInterpolateInputs", "false"),
    ("maxOutputDerivativeOrder", "0"),
    ("canRunAsynchronuously", "false"),
    ("canBeInstantiatedOnlyOncePerProcess", "false"),
    ("canNotUseMemoryManagementFunctions", "true"),
    ("canGetAndSetFMUstate", "true"),
    ("canSerializeFMUstate", "true"),
    ("providesDirectionalDerivative", "false"),
];

/// Writes `UNITS` (each unit's display units and factors), `GROUP_DOCS` and `COSIMULATION`
/// (the capability flags of every modelDescription.xml), for the docs.
fn write_units(rs: &mut String, common: &Tables) {
    writeln!(rs, "pub static UNITS: &[(&str, &[(&str, f64)])] = &[").unwrap();
    for u in &common.units.units {
        let d: Vec<String> = u
            .displays
            .iter()
            .map(|d| format!("({:?}, {})", d.name, fmt_f64(d.factor)))
            .collect();
        writeln!(rs, "    ({:?}, &[{}]),", u.name, d.join(", ")).unwrap();
    }
    writeln!(rs, "];").unwrap();
    writeln!(rs, "pub static GROUP_DOCS: &[(&str, &str)] = &[").unwrap();
    for g in &common.groups {
        writeln!(rs, "    ({:?}, {:?}),", g.name, g.doc).unwrap();
    }
    writeln!(rs, "];").unwrap();
    writeln!(
        rs,
        "pub static COSIMULATION: &[(&str, &str)] = &{COSIMULATION:?};"
    )
    .unwrap();
}

/// Reads `modelDescription/<id>.xml`, whose modelIdentifier must be `id`.
fn read_fmu(root: &Path, id: &str) -> Fmu {
    let fmu: Fmu = quick_xml::de::from_str(&read(&root.join(format!("{id}.xml"))))
        .unwrap_or_else(|e| panic!("modelDescription/{id}.xml: {e}"));
    assert_eq!(
        fmu.model_identifier, id,
        "modelDescription/{id}.xml: modelIdentifier must be the file name"
    );
    fmu
}

/// An FMU's variables in value-reference order: its groups placed, its Sets applied, numbered.
fn flatten(fmu: &Fmu, groups: &HashMap<&str, &Group>) -> Vec<Flat> {
    let id = fmu.model_identifier.as_str();
    let mut flat: Vec<Flat> = Vec::new();
    for u in &fmu.uses {
        let g = groups
            .get(u.group.as_str())
            .unwrap_or_else(|| panic!("{id}: no group {}", u.group));
        let field = u.field.clone().unwrap_or_else(|| snake(&u.group));
        for v in &g.vars {
            let elements: Vec<Option<usize>> = match v.array {
                Some(cap) => {
                    let n = u
                        .size
                        .unwrap_or_else(|| panic!("{id}: group {} has arrays: give size=", g.name));
                    assert!(
                        n >= 1 && n <= cap,
                        "{id}: size {n} exceeds the capacity {cap} of {}",
                        v.name
                    );
                    (0..n).map(Some).collect()
                }
                None => vec![None],
            };
            for index in elements {
                let full_name = match index {
                    Some(k) if v.name.contains('#') => {
                        format!("{}{}", u.prefix, v.name.replace('#', &(k + 1).to_string()))
                    }
                    Some(k) => format!("{}{}[{}]", u.prefix, v.name, k + 1),
                    None => format!("{}{}", u.prefix, v.name),
                };
                flat.push(Flat {
                    var: v.clone(),
                    full_name,
                    group: g.name.clone(),
                    field: field.clone(),
                    prefix: u.prefix.clone(),
                    index,
                    vr: 0,
                });
            }
        }
    }
    apply_sets(fmu, &mut flat);
    for (i, f) in flat.iter_mut().enumerate() {
        f.vr = i as u32 + 1;
    }
    let mut seen = BTreeSet::new();
    for f in &flat {
        assert!(
            seen.insert(f.full_name.clone()),
            "{id}: duplicate name {}",
            f.full_name
        );
    }
    flat
}

/// Applies the FMU's Sets (start, description, initial, max) to its flattened variables.
fn apply_sets(fmu: &Fmu, flat: &mut [Flat]) {
    let id = fmu.model_identifier.as_str();
    for s in &fmu.sets {
        let f = flat
            .iter_mut()
            .find(|f| f.full_name == s.name)
            .unwrap_or_else(|| panic!("{id}: Set of unknown variable {}", s.name));
        if let Some(st) = &s.start {
            assert!(
                f.var.start.is_some(),
                "{id}: {} takes no start value",
                s.name
            );
            f.var.start = Some(st.clone());
        }
        if let Some(d) = &s.description {
            f.var.description = d.clone();
        }
        if let Some(i) = &s.initial {
            f.var.initial = Some(i.clone());
        }
        if let Some(m) = &s.max {
            f.var.max = Some(m.clone());
        }
    }
}

/// The FMU's GUID (a hash of its description) and its modelDescription.xml with the GUID in.
fn guid_and_xml(fmu: &Fmu, flat: &[Flat], units: &UnitDefs) -> (String, String) {
    let xml_body = model_description(fmu, flat, units);
    let h1 = hash64(xml_body.as_bytes(), 0);
    let h2 = hash64(xml_body.as_bytes(), 0x9e3779b97f4a7c15);
    let guid = format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        h1 >> 32,
        (h1 >> 16) & 0xffff,
        h1 & 0xffff,
        h2 >> 48,
        h2 & 0xffff_ffff_ffff
    );
    let xml = xml_body.replace("@GUID@", &guid);
    (guid, xml)
}

/// Writes the FMU's module: its constants and the Values struct, then its table and Store.
fn write_fmu_module(rs: &mut String, fmu: &Fmu, flat: &[Flat], guid: &str, units: &UnitDefs) {
    let id = fmu.model_identifier.as_str();
    let m = snake(id);
    writeln!(
        rs,
        "\n/// Variables of the `{id}` FMU ({}).",
        doc_text(&fmu.model_name)
    )
    .unwrap();
    writeln!(
        rs,
        "pub mod {m} {{\n    use super::groups;\n    use crate::variables::*;"
    )
    .unwrap();
    writeln!(rs, "    pub const MODEL_IDENTIFIER: &str = {id:?};").unwrap();
    writeln!(rs, "    pub const MODEL_NAME: &str = {:?};", fmu.model_name).unwrap();
    writeln!(
        rs,
        "    pub const DESCRIPTION: &str = {:?};",
        fmu.description
    )
    .unwrap();
    writeln!(rs, "    pub const MECHANISM: &str = {:?};", fmu.mechanism).unwrap();
    writeln!(rs, "    pub const GUID: &str = {guid:?};").unwrap();
    writeln!(
        rs,
        "    pub const MODEL_DESCRIPTION: &str = include_str!(concat!(env!(\"OUT_DIR\"), \"/{id}.xml\"));"
    )
    .unwrap();
    writeln!(
        rs,
        "    pub const DEFAULT_EXPERIMENT: DefaultExperiment = DefaultExperiment {{ start: {}, stop: {}, step: {} }};",
        fmt_f64(fmu.experiment.start),
        fmt_f64(fmu.experiment.stop),
        fmt_f64(fmu.experiment.step)
    )
    .unwrap();
    let mut fields: Vec<(String, String)> = Vec::new();
    for u in &fmu.uses {
        let field = u.field.clone().unwrap_or_else(|| snake(&u.group));
        fields.push((field, u.group.clone()));
    }
    writeln!(
        rs,
        "    /// All variable values of the FMU, grouped as in the tables."
    )
    .unwrap();
    writeln!(
        rs,
        "    #[derive(Clone, Debug, PartialEq)]\n    pub struct Values {{"
    )
    .unwrap();
    for (f, g) in &fields {
        writeln!(rs, "        pub {f}: groups::{g},").unwrap();
    }
    // `mut` only when the FMU overrides start values (a table without <Set> has none).
    let mutable = if fmu.sets.iter().any(|s| s.start.is_some()) {
        "mut "
    } else {
        ""
    };
    writeln!(rs, "    }}\n    impl Default for Values {{\n        fn default() -> Self {{\n            let {mutable}v = Self {{").unwrap();
    for (f, g) in &fields {
        writeln!(rs, "                {f}: groups::{g}::default(),").unwrap();
    }
    writeln!(rs, "            }};").unwrap();
    for s in &fmu.sets {
        if let Some(st) = &s.start {
            let f = flat.iter().find(|f| f.full_name == s.name).unwrap();
            writeln!(
                rs,
                "            v.{} = {};",
                f.place(),
                rust_value(&f.var, Some(st), units)
            )
            .unwrap();
        }
    }
    writeln!(rs, "            v\n        }}\n    }}").unwrap();
    write_variable_table(rs, flat, units);
    write_store(rs, flat);
    writeln!(rs, "}}").unwrap();
}

/// Writes `VARIABLES`: the VarInfo of each variable, in value-reference order.
fn write_variable_table(rs: &mut String, flat: &[Flat], units: &UnitDefs) {
    writeln!(
        rs,
        "    pub static VARIABLES: [VarInfo; {}] = [",
        flat.len()
    )
    .unwrap();
    for f in flat {
        let v = &f.var;
        let num = |o: &Option<String>| match o {
            Some(t) => format!("Some({})", fmt_f64(parse_value(t, units, &f.full_name))),
            None => "None".to_string(),
        };
        let start = match &v.start {
            Some(s) => format!("Some({:?})", start_text(v, s, units)),
            None => "None".into(),
        };
        writeln!(
            rs,
            "        VarInfo {{ vr: {}, name: {:?}, group: {:?}, ty: VarType::{}, causality: Causality::{}, variability: Variability::{}, unit: {:?}, display_unit: {:?}, description: {:?}, min: {}, max: {}, start: {} }},",
            f.vr,
            f.full_name,
            f.group,
            v.ty,
            camel(&v.causality),
            camel(&v.variability),
            v.unit.as_deref().unwrap_or(""),
            v.display_unit.as_deref().unwrap_or(""),
            v.description,
            num(&v.min),
            num(&v.max),
            start
        )
        .unwrap();
    }
    writeln!(rs, "    ];").unwrap();
}

/// Writes `impl Store for Values`: the get/set dispatch on value references, per type.
fn write_store(rs: &mut String, flat: &[Flat]) {
    writeln!(rs, "    impl Store for Values {{").unwrap();
    writeln!(
        rs,
        "        fn variables() -> &'static [VarInfo] {{ &VARIABLES }}"
    )
    .unwrap();
    writeln!(rs, "        fn guid() -> &'static str {{ GUID }}").unwrap();
    writeln!(
        rs,
        "        fn model_identifier() -> &'static str {{ MODEL_IDENTIFIER }}"
    )
    .unwrap();
    for (ty, rty) in [("Real", "f64"), ("Integer", "i32"), ("Boolean", "bool")] {
        let lower = ty.to_lowercase();
        writeln!(
            rs,
            "        fn {lower}(&self, vr: u32) -> Option<{rty}> {{\n            match vr {{"
        )
        .unwrap();
        for f in flat.iter().filter(|f| f.var.ty == ty) {
            writeln!(rs, "                {} => Some(self.{}),", f.vr, f.place()).unwrap();
        }
        writeln!(rs, "                _ => None,\n            }}\n        }}").unwrap();
        writeln!(
            rs,
            "        fn {lower}_mut(&mut self, vr: u32) -> Option<&mut {rty}> {{\n            match vr {{"
        )
        .unwrap();
        for f in flat.iter().filter(|f| f.var.ty == ty) {
            writeln!(
                rs,
                "                {} => Some(&mut self.{}),",
                f.vr,
                f.place()
            )
            .unwrap();
        }
        writeln!(rs, "                _ => None,\n            }}\n        }}").unwrap();
    }
    // Every variable in table order (with its causality), straight-line code: no dispatch
    // on the value reference, no look-up in the table; what saving and restoring a whole
    // state walk.
    writeln!(
        rs,
        "        fn visit<F: FnMut(crate::variables::Value, Causality)>(&self, mut f: F) {{"
    )
    .unwrap();
    for f in flat {
        writeln!(
            rs,
            "            f(crate::variables::Value::{}(self.{}), Causality::{});",
            f.var.ty,
            f.place(),
            camel(&f.var.causality)
        )
        .unwrap();
    }
    writeln!(rs, "        }}").unwrap();
    writeln!(
        rs,
        "        fn visit_mut<F: FnMut(crate::variables::Slot<'_>)>(&mut self, mut f: F) {{"
    )
    .unwrap();
    for f in flat {
        writeln!(
            rs,
            "            f(crate::variables::Slot::{}(&mut self.{}));",
            f.var.ty,
            f.place()
        )
        .unwrap();
    }
    writeln!(rs, "        }}").unwrap();
    writeln!(rs, "    }}").unwrap();
}

/// Writes `FMUS`, the registry: one entry per FMU, in the order found.
fn write_registry(rs: &mut String, fmus: &[String]) {
    writeln!(
        rs,
        "\n/// Every FMU of this library, one per `modelDescription/*.xml` but `common.xml`, \
         sorted by file name.\npub static FMUS: &[crate::registry::FmuEntry] = &["
    )
    .unwrap();
    for id in fmus {
        let m = snake(id);
        writeln!(
            rs,
            "    crate::registry::FmuEntry {{\n        model_identifier: {m}::MODEL_IDENTIFIER,\n        model_name: {m}::MODEL_NAME,\n        mechanism: {m}::MECHANISM,\n        description: {m}::DESCRIPTION,\n        guid: {m}::GUID,\n        model_description: {m}::MODEL_DESCRIPTION,\n        variables: &{m}::VARIABLES,\n        default_experiment: {m}::DEFAULT_EXPERIMENT,\n        instantiate: crate::bindings::{m}::instantiate,\n    }},"
        )
        .unwrap();
    }
    writeln!(rs, "];").unwrap();
}

/// Writes `bindings.rs`, the binding modules declared by path (src/bindings/mod.rs includes it).
fn write_bindings(out_dir: &Path, bindings: &[(String, std::path::PathBuf)]) {
    let mut b =
        String::from("// Generated by build.rs from the files in src/bindings/. Do not edit.\n");
    for (m, path) in bindings {
        let path = path
            .to_str()
            .unwrap_or_else(|| panic!("{}: path is not UTF-8", path.display()));
        writeln!(b, "#[path = {path:?}]\npub mod {m};").unwrap();
    }
    std::fs::write(out_dir.join("bindings.rs"), b).unwrap();
}

fn camel(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_ascii_uppercase().to_string() + c.as_str(),
        None => String::new(),
    }
}

fn rust_type(ty: &str) -> &'static str {
    match ty {
        "Real" => "f64",
        "Integer" => "i32",
        "Boolean" => "bool",
        t => panic!("unsupported type {t}"),
    }
}

fn rust_value(v: &Var, start: Option<&str>, units: &UnitDefs) -> String {
    match (v.ty.as_str(), start) {
        ("Real", Some(s)) => fmt_f64(parse_value(s, units, &v.name)),
        ("Real", None) => "0.0".into(),
        ("Integer", Some(s)) => s.trim().parse::<i32>().expect("integer start").to_string(),
        ("Integer", None) => "0".into(),
        ("Boolean", Some(s)) => (s.trim() == "true").to_string(),
        ("Boolean", None) => "false".into(),
        (t, _) => panic!("unsupported type {t}"),
    }
}

/// The start value as written in modelDescription.xml (SI, canonical).
fn start_text(v: &Var, s: &str, units: &UnitDefs) -> String {
    match v.ty.as_str() {
        "Real" => fmt_f64(parse_value(s, units, &v.name)),
        _ => s.trim().to_string(),
    }
}

fn resolve(tokens: &str, owner: &Flat, flat: &[Flat], fmu: &str) -> BTreeSet<usize> {
    let mut out = BTreeSet::new();
    for t in tokens.split_whitespace() {
        if let Some(g) = t.strip_prefix('@') {
            let mut any = false;
            for (i, f) in flat.iter().enumerate() {
                if f.group == g && f.var.causality == "parameter" {
                    out.insert(i + 1);
                    any = true;
                }
            }
            assert!(
                any,
                "{fmu}: {}: no parameters in group {g}",
                owner.full_name
            );
            continue;
        }
        let full = match t.strip_prefix('/') {
            Some(n) => n.to_string(),
            None => format!("{}{}", owner.prefix, t),
        };
        let i = flat
            .iter()
            .position(|f| f.full_name == full)
            .unwrap_or_else(|| panic!("{fmu}: {}: unknown dependency {full}", owner.full_name));
        let c = flat[i].var.causality.as_str();
        assert!(
            c == "input" || c == "parameter",
            "{fmu}: {}: {full} is not a known",
            owner.full_name
        );
        out.insert(i + 1);
    }
    out
}

fn join(s: &BTreeSet<usize>) -> String {
    s.iter()
        .map(|i| i.to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

/// The FMU's modelDescription.xml, with `@GUID@` in place of the GUID.
fn model_description(fmu: &Fmu, flat: &[Flat], units: &UnitDefs) -> String {
    let id = &fmu.model_identifier;
    let mut x = String::new();
    let e = xml_escape;
    writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#).unwrap();
    writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="@GUID@" description="{}" generationTool="rollerscrew build.rs" variableNamingConvention="structured" numberOfEventIndicators="0">"#,
        e(&fmu.model_name),
        e(&fmu.description)
    )
    .unwrap();
    write!(x, r#"  <CoSimulation modelIdentifier="{id}""#).unwrap();
    for (k, v) in COSIMULATION {
        write!(x, r#" {k}="{v}""#).unwrap();
    }
    writeln!(x, "/>").unwrap();
    xml_unit_definitions(&mut x, units);
    xml_log_categories(&mut x);
    writeln!(
        x,
        r#"  <DefaultExperiment startTime="{}" stopTime="{}" stepSize="{}"/>"#,
        fmt_f64(fmu.experiment.start),
        fmt_f64(fmu.experiment.stop),
        fmt_f64(fmu.experiment.step)
    )
    .unwrap();
    xml_model_variables(&mut x, id, flat, units);
    xml_model_structure(&mut x, id, flat);
    writeln!(x, "</fmiModelDescription>").unwrap();
    x
}

/// Writes `<UnitDefinitions>`: each unit's base-unit exponents and display units.
fn xml_unit_definitions(x: &mut String, units: &UnitDefs) {
    let e = xml_escape;
    writeln!(x, "  <UnitDefinitions>").unwrap();
    for u in &units.units {
        let mut base = String::new();
        for (k, v) in [
            ("kg", u.kg),
            ("m", u.m),
            ("s", u.s),
            ("A", u.a),
            ("rad", u.rad),
        ] {
            if let Some(v) = v {
                write!(base, r#" {k}="{v}""#).unwrap();
            }
        }
        writeln!(x, r#"    <Unit name="{}">"#, e(&u.name)).unwrap();
        writeln!(x, "      <BaseUnit{base}/>").unwrap();
        for d in &u.displays {
            writeln!(
                x,
                r#"      <DisplayUnit name="{}" factor="{}"/>"#,
                e(&d.name),
                fmt_f64(d.factor)
            )
            .unwrap();
        }
        writeln!(x, "    </Unit>").unwrap();
    }
    writeln!(x, "  </UnitDefinitions>").unwrap();
}

/// Writes `<LogCategories>`: the log categories every FMU offers.
fn xml_log_categories(x: &mut String) {
    writeln!(x, "  <LogCategories>").unwrap();
    for (n, d) in [
        (
            "logStatusError",
            "Errors: bad calls, bad values, failed initialization",
        ),
        (
            "logStatusWarning",
            "Warnings: questionable parameters, limits passed",
        ),
        ("logStatusDiscard", "Discarded steps: solver failures"),
        ("logCalls", "Every FMI function call (debug logging)"),
        (
            "logEvents",
            "Model events: initialization, ramp end, state save and restore",
        ),
    ] {
        writeln!(x, r#"    <Category name="{n}" description="{d}"/>"#).unwrap();
    }
    writeln!(x, "  </LogCategories>").unwrap();
}

/// Writes `<ModelVariables>`: one ScalarVariable per variable, with unit, bounds and start.
fn xml_model_variables(x: &mut String, id: &str, flat: &[Flat], units: &UnitDefs) {
    let e = xml_escape;
    writeln!(x, "  <ModelVariables>").unwrap();
    for (i, f) in flat.iter().enumerate() {
        let v = &f.var;
        let initial = match v.causality.as_str() {
            "output" | "calculatedParameter" => r#" initial="calculated""#,
            _ => "",
        };
        writeln!(
            x,
            r#"    <!-- index {} -->
    <ScalarVariable name="{}" valueReference="{}" description="{}" causality="{}" variability="{}"{initial}>"#,
            i + 1,
            e(&f.full_name),
            f.vr,
            e(&v.description),
            v.causality,
            v.variability
        )
        .unwrap();
        let mut attrs = String::new();
        if let Some(u) = &v.unit {
            write!(attrs, r#" unit="{}""#, e(u)).unwrap();
        }
        if let Some(u) = &v.display_unit {
            write!(attrs, r#" displayUnit="{}""#, e(u)).unwrap();
        }
        for (k, o) in [("min", &v.min), ("max", &v.max)] {
            if let Some(t) = o {
                let val = parse_value(t, units, &f.full_name);
                if v.ty == "Integer" {
                    write!(attrs, r#" {k}="{}""#, val as i64).unwrap();
                } else {
                    write!(attrs, r#" {k}="{}""#, fmt_f64(val)).unwrap();
                }
            }
        }
        let needs_start = matches!(v.causality.as_str(), "parameter" | "input");
        assert_eq!(
            needs_start,
            v.start.is_some(),
            "{id}: {}: start value presence",
            f.full_name
        );
        if let Some(s) = &v.start {
            write!(attrs, r#" start="{}""#, start_text(v, s, units)).unwrap();
        }
        writeln!(x, "      <{}{attrs}/>\n    </ScalarVariable>", v.ty).unwrap();
    }
    writeln!(x, "  </ModelVariables>").unwrap();
}

/// Writes `<ModelStructure>`: the outputs and initial unknowns with their dependencies.
fn xml_model_structure(x: &mut String, id: &str, flat: &[Flat]) {
    writeln!(x, "  <ModelStructure>").unwrap();
    writeln!(x, "    <Outputs>").unwrap();
    for (i, f) in flat
        .iter()
        .enumerate()
        .filter(|(_, f)| f.var.causality == "output")
    {
        let deps = resolve(
            f.var.inputs.as_deref().expect("outputs declare inputs"),
            f,
            flat,
            id,
        );
        for d in &deps {
            assert_eq!(
                flat[d - 1].var.causality,
                "input",
                "{id}: {}: inputs= lists a non-input",
                f.full_name
            );
        }
        writeln!(
            x,
            r#"      <Unknown index="{}" dependencies="{}"/>"#,
            i + 1,
            join(&deps)
        )
        .unwrap();
    }
    writeln!(x, "    </Outputs>").unwrap();
    writeln!(x, "    <InitialUnknowns>").unwrap();
    for (i, f) in flat
        .iter()
        .enumerate()
        .filter(|(_, f)| matches!(f.var.causality.as_str(), "output" | "calculatedParameter"))
    {
        let mut deps = resolve(f.var.inputs.as_deref().unwrap_or(""), f, flat, id);
        deps.extend(resolve(
            f.var
                .initial
                .as_deref()
                .expect("initial unknowns declare initial"),
            f,
            flat,
            id,
        ));
        writeln!(
            x,
            r#"      <Unknown index="{}" dependencies="{}"/>"#,
            i + 1,
            join(&deps)
        )
        .unwrap();
    }
    writeln!(x, "    </InitialUnknowns>").unwrap();
    writeln!(x, "  </ModelStructure>").unwrap();
}
