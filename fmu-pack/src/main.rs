//! fmu-pack: builds the release library and writes one FMU per mechanism.
//!
//! Usage: `cargo run --release -p fmu-pack -- [OUT_DIR] [--no-build] [--assets DIR]`, or
//! `cargo run --release -p fmu-pack -- figures DIR` for the elastic thread figures (CSV).
//! (OUT_DIR defaults to `dist`). Each `<modelIdentifier>.fmu` holds `modelDescription.xml`,
//! `binaries/linux64/<modelIdentifier>.so` and `documentation/index.html`; PNG plots named
//! `<modelIdentifier>*.png` found in the assets folder go into `documentation/` too.

mod docs;
mod figures;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn release_library() -> Result<PathBuf, String> {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target"));
    Ok(target.join("release").join("librollerscrew.so"))
}

fn build_library() -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    // Select fmu-pack too: features are resolved over the selected packages, and fmu-pack's
    // zip enables syn features that rollerscrew alone does not, so `-p rollerscrew` alone
    // would rebuild syn, nalgebra and the library that `cargo run -p fmu-pack` just built.
    let status = Command::new(cargo)
        .args([
            "build",
            "--release",
            "-p",
            "rollerscrew",
            "-p",
            "fmu-pack",
            "--lib",
        ])
        .current_dir(workspace_root())
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if !status.success() {
        return Err("cargo build --release of the library failed".into());
    }
    Ok(())
}

fn write_fmu(
    out: &Path,
    id: &str,
    xml: &str,
    so: &[u8],
    html: &str,
    assets: &[(String, Vec<u8>)],
) -> Result<(), String> {
    let path = out.join(format!("{id}.fmu"));
    let file = std::fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let exe = opts.unix_permissions(0o755);
    let mut add = |name: &str, data: &[u8], o| -> Result<(), String> {
        zip.start_file(name, o).map_err(|e| e.to_string())?;
        zip.write_all(data).map_err(|e| e.to_string())
    };
    add("modelDescription.xml", xml.as_bytes(), opts)?;
    add(&format!("binaries/linux64/{id}.so"), so, exe)?;
    add("documentation/index.html", html.as_bytes(), opts)?;
    for (name, data) in assets {
        add(&format!("documentation/{name}"), data, opts)?;
    }
    zip.finish().map_err(|e| e.to_string())?;
    println!("wrote {}", path.display());
    Ok(())
}

fn run() -> Result<(), String> {
    let mut out = PathBuf::from("dist");
    let mut build = true;
    let mut assets_dir: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1).peekable();
    if args.peek().map(String::as_str) == Some("figures") {
        args.next();
        let dir = PathBuf::from(args.next().unwrap_or_else(|| "results".into()));
        return figures::run(&dir);
    }
    while let Some(a) = args.next() {
        match a.as_str() {
            "--no-build" => build = false,
            "--assets" => assets_dir = Some(args.next().ok_or("--assets needs a folder")?.into()),
            "-h" | "--help" => {
                println!("usage: fmu-pack [OUT_DIR] [--no-build] [--assets DIR]");
                return Ok(());
            }
            _ => out = PathBuf::from(a),
        }
    }
    if build {
        build_library()?;
    }
    let lib = release_library()?;
    let so = std::fs::read(&lib)
        .map_err(|e| format!("{}: {e} (build the release library first)", lib.display()))?;
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    for fmu in rollerscrew::registry::FMUS {
        let (id, xml) = (fmu.model_identifier, fmu.model_description);
        let mut assets = Vec::new();
        if let Some(dir) = &assets_dir {
            if let Ok(rd) = std::fs::read_dir(dir) {
                let mut names: Vec<_> = rd.flatten().map(|e| e.path()).collect();
                names.sort();
                for p in names {
                    let name = p.file_name().unwrap().to_string_lossy().into_owned();
                    let ours = name
                        .strip_prefix(id)
                        .is_some_and(|rest| rest.starts_with(['_', '.']));
                    if ours && name.ends_with(".png") {
                        assets.push((name, std::fs::read(&p).map_err(|e| e.to_string())?));
                    }
                }
            }
        }
        let names: Vec<String> = assets.iter().map(|(n, _)| n.clone()).collect();
        let html = docs::index_html(id, &names);
        write_fmu(&out, id, xml, &so, &html, &assets)?;
    }
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("fmu-pack: {e}");
        std::process::exit(1);
    }
}
