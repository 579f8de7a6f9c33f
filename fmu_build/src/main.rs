//! Builds `libflexarm.so` for a number of joints and packs one FMI 2.0 Co-Simulation FMU per
//! unit of `flexarm::units::catalog(N)`, then one SSP package per scenario case
//! (`<out>/ssp/<slug>_<case>.ssp`, see ssp.rs).
//!
//! `cargo run --release -p fmu_build -- [--out DIR] [--joints N] [--write-model-descriptions]`
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use clap::Parser;
use zip::write::SimpleFileOptions;

mod ssp;

#[derive(Parser)]
#[command(about = "Build the flexarm FMUs (FMI 2.0 Co-Simulation, linux64)")]
struct Args {
    /// Output directory for the .fmu files (default: <workspace>/dist).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Number of arm joints the FMUs are compiled for (at least 2).
    #[arg(long, default_value_t = 3)]
    joints: usize,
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

/// Runs `cargo build --release --lib -p flexarm` for `joints`; returns the built library.
fn build_library(root: &Path, joints: usize) -> Result<PathBuf, String> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut command = Command::new(cargo);
    // `-p fmu_build` too: the same package set as `cargo run -p fmu_build`, hence the same
    // feature unification, so the two builds do not invalidate each other's flexarm.
    command.current_dir(root).args(["build", "--release", "--lib", "-p", "flexarm", "-p", "fmu_build"]);
    let target_dir = if joints == DEFAULT_JOINTS {
        // Leave FLEXARM_JOINTS unset: setting it, even to 3, would rebuild the default target.
        command.env_remove("FLEXARM_JOINTS");
        std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target"))
    } else {
        let dir = root.join("target").join(format!("joints-{joints}"));
        command.env("FLEXARM_JOINTS", joints.to_string()).env("CARGO_TARGET_DIR", &dir);
        dir
    };
    let target_dir = if target_dir.is_absolute() { target_dir } else { root.join(target_dir) };
    eprintln!("building libflexarm for {joints} joints in {}", target_dir.display());
    let status = command.status().map_err(|e| format!("cannot run cargo: {e}"))?;
    if !status.success() {
        return Err(format!("cargo build failed ({status})"));
    }
    let library = target_dir.join("release").join(format!(
        "{}flexarm{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ));
    if !library.is_file() {
        return Err(format!("{} was not produced", library.display()));
    }
    Ok(library)
}

/// Platform folder of the FMI 2.0 binaries directory.
fn platform() -> Result<&'static str, String> {
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86_64") => Ok("linux64"),
        ("linux", "x86") => Ok("linux32"),
        ("linux", "aarch64") => Ok("linux64"), // common convention; FMI 2.0 has no aarch64 folder
        ("macos", _) => Ok("darwin64"),
        ("windows", "x86_64") => Ok("win64"),
        (os, arch) => Err(format!("no FMI 2.0 platform folder for {os}/{arch}")),
    }
}

fn pack(path: &Path, spec: &flexarm::units::ModelSpec, library: &[u8]) -> Result<(), String> {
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
    let binary = format!("binaries/{}/{id}{}", platform()?, std::env::consts::DLL_SUFFIX);
    let entries: [(&str, &[u8], u32); 3] = [
        ("modelDescription.xml", xml.as_bytes(), 0o644),
        (&binary, library, 0o755),
        ("documentation/index.html", html.as_bytes(), 0o644),
    ];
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
    let library_path = build_library(&root, args.joints)?;
    let library = std::fs::read(&library_path).map_err(|e| format!("cannot read {}: {e}", library_path.display()))?;
    let out = args.out.unwrap_or_else(|| root.join("dist"));
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    for spec in flexarm::units::catalog(args.joints) {
        let path = out.join(format!("{}.fmu", spec.model_identifier));
        pack(&path, &spec, &library)?;
        println!(
            "wrote {} ({} joints, GUID {}, {} variables)",
            path.display(),
            args.joints,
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
