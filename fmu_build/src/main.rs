//! Builds the FMU library for a number of joints and for each platform asked for (platforms.rs),
//! and packs one FMI 2.0 Co-Simulation FMU per unit of `flexarm::units::catalog(N)` holding
//! every platform's binary, then one SSP package per scenario case
//! (`<out>/ssp/<slug>_<case>.ssp`, see ssp.rs).
//!
//! `cargo run --release -p fmu_build -- [--out DIR] [--joints N] [--platforms LIST] [--write-model-descriptions]`
//! `cargo run --release -p fmu_build -- --example NAME --platforms LIST` builds an example
//! program (a master) for those platforms instead, and prints where each is.
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Parser;
use zip::write::SimpleFileOptions;

mod macos_sdk;
mod platforms;
mod ssp;

use platforms::Platform;

#[derive(Parser)]
#[command(about = "Build the flexarm FMUs (FMI 2.0 Co-Simulation) for linux64, win64, darwin64 and aarch64-linux")]
struct Args {
    /// Output directory for the .fmu files (default: <workspace>/dist).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Number of arm joints the FMUs are compiled for (at least 2).
    #[arg(long, default_value_t = 3)]
    joints: usize,
    /// Platforms to put binaries in each FMU for, comma-separated: linux64, win64, darwin64
    /// (universal: x86_64 and arm64), aarch64-linux, or all.
    #[arg(long, default_value = "linux64", value_parser = Platform::parse_list)]
    platforms: std::vec::Vec<Platform>,
    /// Build this example program (a master, from examples/) for the platforms instead of the
    /// FMUs, and print the path of each.
    #[arg(long)]
    example: Option<String>,
    /// Also write modelDescription/<id>.xml (the committed copies, always for 3 joints).
    #[arg(long)]
    write_model_descriptions: bool,
}

/// Default number of joints: builds for it share the ordinary target directory.
const DEFAULT_JOINTS: usize = 3;

fn workspace_root() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest.parent().unwrap_or(manifest).to_path_buf()
}

/// Writes the FMU: its model description, one binary per platform
/// (`binaries/<platform>/<modelIdentifier>.<ext>`, as the FMI standard places them) and its
/// documentation page.
fn pack(path: &Path, spec: &flexarm::units::ModelSpec, libraries: &[(Platform, Vec<u8>)]) -> Result<(), String> {
    let id = &spec.model_identifier;
    let file = std::fs::File::create(path).map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    // Fixed timestamps: the same inputs give the same archive.
    let options = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    let xml = flexarm::fmi::model_description_xml(spec);
    let html = flexarm::fmi::documentation_html(spec);
    let binaries: Vec<(String, &[u8])> =
        libraries.iter().map(|(platform, bytes)| (format!("binaries/{}/{id}{}", platform.folder(), platform.library_suffix()), bytes.as_slice())).collect();
    let mut entries: Vec<(&str, &[u8], u32)> = vec![("modelDescription.xml", xml.as_bytes(), 0o644)];
    entries.extend(binaries.iter().map(|(name, bytes)| (name.as_str(), *bytes, 0o755)));
    entries.push(("documentation/index.html", html.as_bytes(), 0o644));
    for (name, bytes, mode) in entries {
        zip.start_file(name, options.unix_permissions(mode))
            .and_then(|()| zip.write_all(bytes).map_err(Into::into))
            .map_err(|e| format!("{}: cannot write {name}: {e}", path.display()))?;
    }
    zip.finish().map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(())
}

fn run(args: Args) -> Result<(), String> {
    if args.joints < 2 {
        return Err(format!("--joints {}: the arm needs at least 2 joints (redundancy)", args.joints));
    }
    let root = workspace_root();
    if args.write_model_descriptions {
        let dir = root.join("modelDescription");
        std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        for spec in flexarm::units::catalog(DEFAULT_JOINTS) {
            let path = dir.join(format!("{}.xml", spec.model_identifier));
            std::fs::write(&path, flexarm::fmi::model_description_xml(&spec))
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            println!("wrote {}", path.display());
        }
        let readme_path = root.join("README.md");
        let readme = std::fs::read_to_string(&readme_path).map_err(|e| format!("cannot read {}: {e}", readme_path.display()))?;
        let specs = flexarm::units::catalog(DEFAULT_JOINTS);
        let updated = flexarm::fmi::readme_with_tables(&readme, &specs)
            .ok_or_else(|| format!("{} lacks the generated-table markers", readme_path.display()))?;
        std::fs::write(&readme_path, updated).map_err(|e| format!("cannot write {}: {e}", readme_path.display()))?;
        println!("wrote the variable tables into {}", readme_path.display());
    }
    if std::env::consts::OS != "linux" || std::env::consts::ARCH != "x86_64" {
        return Err(format!("the FMUs are built on an x86_64 Linux host, not on {}/{}", std::env::consts::OS, std::env::consts::ARCH));
    }
    let tools = platforms::Tools::new(&root)?;
    tools.check(&args.platforms)?; // before a long build that could not be finished
    let default_joints = args.joints == DEFAULT_JOINTS;
    if let Some(example) = &args.example {
        for &platform in &args.platforms {
            let program = tools.build(platform, args.joints, default_joints, Some(example))?;
            println!("{} {}", platform.folder(), program.display());
        }
        return Ok(());
    }
    let mut libraries = Vec::new();
    for &platform in &args.platforms {
        let clock = std::time::Instant::now();
        let path = tools.build(platform, args.joints, default_joints, None)?;
        let bytes = std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        eprintln!("built {} in {:.0} s: {} bytes", platform.folder(), clock.elapsed().as_secs_f64(), bytes.len());
        libraries.push((platform, bytes));
    }
    let folders: Vec<&str> = args.platforms.iter().map(|p| p.folder()).collect();
    let out = args.out.unwrap_or_else(|| root.join("dist"));
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    for spec in flexarm::units::catalog(args.joints) {
        let path = out.join(format!("{}.fmu", spec.model_identifier));
        pack(&path, &spec, &libraries)?;
        println!(
            "wrote {} ({} joints, {}, GUID {}, {} variables)",
            path.display(),
            args.joints,
            folders.join(" "),
            flexarm::fmi::guid(&spec),
            spec.variables.len()
        );
    }
    for path in ssp::write_all(&root.join("examples").join("scenarios"), &out)? {
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("fmu_build: {message}");
            ExitCode::FAILURE
        }
    }
}
