//! fmu-pack: builds the release library and writes one FMU per mechanism.
//!
//! Usage: `cargo run --release -p fmu-pack -- [OUT_DIR] [--no-build] [--assets DIR]
//! [--extra-binary PLATFORM=LIBRARY]...`, or `cargo run --release -p fmu-pack -- figures DIR`
//! for the elastic thread figures (CSV). (OUT_DIR defaults to `dist`). Each
//! `<modelIdentifier>.fmu` holds `modelDescription.xml`, `binaries/linux64/<modelIdentifier>.so`
//! and `documentation/index.html`; PNG plots named `<modelIdentifier>*.png` found in the assets
//! folder go into `documentation/` too. Each `--extra-binary` adds the library built for another
//! platform (cargo's `--target`) to every FMU as `binaries/PLATFORM/<modelIdentifier>.<ext>`
//! (`.dll` for `win*`, `.dylib` for `darwin*`, `.so` otherwise): one library serves every FMU,
//! which the GUID in modelDescription.xml selects, as for linux64.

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

/// The platform folders FMI 2.0 standardizes for `binaries/` (FMI 2.0.x, section 2.3 "FMU
/// Distribution": "win32", "win64", "linux32", "linux64", "darwin32", "darwin64"; "Further names
/// can be introduced by vendors"). The FMI 3.0 tuples such as `aarch64-linux` are not FMI 2.0
/// names.
const FMI2_PLATFORMS: [&str; 6] = [
    "win32", "win64", "linux32", "linux64", "darwin32", "darwin64",
];

/// A library for another platform, packed into every FMU next to the linux64 one.
#[derive(Clone, Debug, PartialEq)]
struct ExtraBinary {
    /// The folder under `binaries/`.
    platform: String,
    /// The library's file name extension on that platform, without the dot.
    ext: &'static str,
    bytes: Vec<u8>,
}

/// The shared library's extension in a platform folder: `<modelIdentifier>.dll` on Windows and
/// `.so` on Linux (FMI 2.0.x, section 2.3), `.dylib` on macOS (the platform's convention, which
/// importers such as fmpy look for).
fn library_extension(platform: &str) -> &'static str {
    if platform.starts_with("win") || platform.ends_with("-windows") {
        "dll"
    } else if platform.starts_with("darwin") || platform.ends_with("-darwin") {
        "dylib"
    } else {
        "so"
    }
}

/// The file format a library's first bytes show: PE ("MZ"), ELF or Mach-O (64-bit, either
/// byte order, or a universal binary), as its extension must be.
fn library_format(bytes: &[u8]) -> Option<&'static str> {
    let head = bytes.get(..4)?;
    if head[..2] == *b"MZ" {
        Some("dll")
    } else if head == b"\x7fELF" {
        Some("so")
    } else if [
        [0xcf, 0xfa, 0xed, 0xfe],
        [0xfe, 0xed, 0xfa, 0xcf],
        [0xce, 0xfa, 0xed, 0xfe],
        [0xca, 0xfe, 0xba, 0xbe],
    ]
    .iter()
    .any(|m| head == m)
    {
        Some("dylib")
    } else {
        None
    }
}

/// Parses `PLATFORM=LIBRARY` and reads the library, refusing what cannot be right: a platform
/// folder name that is empty or not a plain name, `linux64` (fmu-pack packs its own), a file
/// whose format does not fit the platform, or a file that does not export the FMI functions.
/// A name FMI 2.0 does not define is accepted with a note (some importers look for FMI 3.0
/// style folders), printed by the caller.
fn parse_extra_binary(arg: &str) -> Result<(ExtraBinary, Option<String>), String> {
    let (platform, path) = arg
        .split_once('=')
        .ok_or_else(|| format!("--extra-binary {arg}: expected PLATFORM=LIBRARY"))?;
    if platform.is_empty()
        || !platform
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        return Err(format!(
            "--extra-binary {arg}: the platform must be a folder name such as win64"
        ));
    }
    if platform == "linux64" {
        return Err(
            "--extra-binary linux64: fmu-pack packs the linux64 library it builds itself".into(),
        );
    }
    let bytes = std::fs::read(path).map_err(|e| format!("--extra-binary {path}: {e}"))?;
    let ext = library_extension(platform);
    match library_format(&bytes) {
        Some(f) if f == ext => {}
        Some(f) => {
            return Err(format!(
                "--extra-binary {arg}: the file is a .{f} library, but {platform} needs a .{ext}"
            ))
        }
        None => {
            return Err(format!(
                "--extra-binary {arg}: not a shared library (neither PE, ELF nor Mach-O)"
            ))
        }
    }
    // The exported names stand in the dynamic symbol table even of a stripped library.
    if !bytes.windows(10).any(|w| w == b"fmi2DoStep") {
        return Err(format!(
            "--extra-binary {arg}: the library does not export fmi2DoStep: not this crate's FMU library"
        ));
    }
    let note = (!FMI2_PLATFORMS.contains(&platform)).then(|| {
        format!(
            "note: {platform} is not a platform folder FMI 2.0 defines ({}); importers that follow FMI 2.0 will not look there",
            FMI2_PLATFORMS.join(", ")
        )
    });
    Ok((
        ExtraBinary {
            platform: platform.to_string(),
            ext,
            bytes,
        },
        note,
    ))
}

fn write_fmu(
    out: &Path,
    id: &str,
    xml: &str,
    so: &[u8],
    extra: &[ExtraBinary],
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
    for b in extra {
        add(
            &format!("binaries/{}/{id}.{}", b.platform, b.ext),
            &b.bytes,
            exe,
        )?;
    }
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
    let mut extra: Vec<ExtraBinary> = Vec::new();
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
            "--extra-binary" => {
                let arg = args.next().ok_or("--extra-binary needs PLATFORM=LIBRARY")?;
                let (b, note) = parse_extra_binary(&arg)?;
                if extra.iter().any(|e| e.platform == b.platform) {
                    return Err(format!("--extra-binary: {} given twice", b.platform));
                }
                if let Some(n) = note {
                    println!("{n}");
                }
                extra.push(b);
            }
            "-h" | "--help" => {
                println!("usage: fmu-pack [OUT_DIR] [--no-build] [--assets DIR] [--extra-binary PLATFORM=LIBRARY]...");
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
        let html = docs::index_html(fmu, &names);
        write_fmu(&out, id, xml, &so, &extra, &html, &assets)?;
    }
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("fmu-pack: {e}");
        std::process::exit(1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    /// A scratch folder of its own per test.
    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("fmu-pack-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// A stand-in library: the given magic, filler, and the exported name fmi2DoStep.
    fn fake_library(dir: &Path, file: &str, magic: &[u8]) -> PathBuf {
        let mut bytes = magic.to_vec();
        bytes.extend_from_slice(&[0u8; 60]);
        bytes.extend_from_slice(b"fmi2DoStep\0fmi2Instantiate\0");
        let p = dir.join(file);
        std::fs::write(&p, bytes).unwrap();
        p
    }

    #[test]
    fn an_extra_binary_is_packed_under_its_platform_and_the_model_identifier() {
        let dir = scratch("pack");
        let dll = fake_library(&dir, "rollerscrew.dll", b"MZ\x90\0");
        let (win, note) = parse_extra_binary(&format!("win64={}", dll.display())).unwrap();
        assert_eq!(note, None, "win64 is an FMI 2.0 platform name");
        let so = fake_library(&dir, "librollerscrew.so", b"\x7fELF");
        let (arm, note) = parse_extra_binary(&format!("aarch64-linux={}", so.display())).unwrap();
        assert!(note
            .unwrap()
            .contains("not a platform folder FMI 2.0 defines"));
        let native = b"\x7fELF native".to_vec();
        write_fmu(
            &dir,
            "InvertedRollerScrew",
            "<fmiModelDescription/>",
            &native,
            &[win, arm],
            "<html/>",
            &[],
        )
        .unwrap();
        let file = std::fs::File::open(dir.join("InvertedRollerScrew.fmu")).unwrap();
        let mut zip = zip::ZipArchive::new(file).unwrap();
        let mut read = |name: &str| -> Vec<u8> {
            let mut f = zip
                .by_name(name)
                .unwrap_or_else(|e| panic!("{name} missing: {e}"));
            let mut v = Vec::new();
            f.read_to_end(&mut v).unwrap();
            v
        };
        assert_eq!(
            read("binaries/win64/InvertedRollerScrew.dll"),
            std::fs::read(&dll).unwrap()
        );
        assert_eq!(
            read("binaries/aarch64-linux/InvertedRollerScrew.so"),
            std::fs::read(&so).unwrap()
        );
        assert_eq!(read("binaries/linux64/InvertedRollerScrew.so"), native);
        let mut names: Vec<String> = zip.file_names().map(|n| n.unwrap().into_owned()).collect();
        names.sort();
        assert_eq!(
            names,
            [
                "binaries/aarch64-linux/InvertedRollerScrew.so",
                "binaries/linux64/InvertedRollerScrew.so",
                "binaries/win64/InvertedRollerScrew.dll",
                "documentation/index.html",
                "modelDescription.xml",
            ]
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_library_extension_follows_the_platform() {
        for (p, e) in [
            ("win32", "dll"),
            ("win64", "dll"),
            ("x86_64-windows", "dll"),
            ("linux32", "so"),
            ("aarch64-linux", "so"),
            ("darwin64", "dylib"),
            ("aarch64-darwin", "dylib"),
        ] {
            assert_eq!(library_extension(p), e, "{p}");
        }
    }

    #[test]
    fn wrong_extra_binaries_are_refused_with_a_reason() {
        let dir = scratch("refuse");
        let elf = fake_library(&dir, "lib.so", b"\x7fELF");
        let pe = fake_library(&dir, "lib.dll", b"MZ\x90\0");
        let macho = fake_library(&dir, "lib.dylib", &[0xcf, 0xfa, 0xed, 0xfe]);
        let text = dir.join("notes.txt");
        std::fs::write(&text, "fmi2DoStep, but not a library").unwrap();
        let other = dir.join("other.dll");
        std::fs::write(&other, b"MZ\x90\0 some other DLL").unwrap();
        let err = |arg: String| parse_extra_binary(&arg).unwrap_err();
        assert!(err(format!("win64={}", elf.display())).contains("needs a .dll"));
        assert!(err(format!("linux32={}", pe.display())).contains("needs a .so"));
        assert!(err(format!("darwin64={}", pe.display())).contains("needs a .dylib"));
        assert!(err(format!("win64={}", text.display())).contains("not a shared library"));
        assert!(err(format!("win64={}", other.display())).contains("does not export fmi2DoStep"));
        assert!(err(format!("linux64={}", elf.display())).contains("packs the linux64 library"));
        assert!(err(format!("../win64={}", pe.display())).contains("folder name"));
        assert!(err(format!("={}", pe.display())).contains("folder name"));
        assert!(err(pe.display().to_string()).contains("PLATFORM=LIBRARY"));
        assert!(err(format!("win64={}", dir.join("missing.dll").display())).contains("missing.dll"));
        assert!(parse_extra_binary(&format!("darwin64={}", macho.display())).is_ok());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
