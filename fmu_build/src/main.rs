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

/// What the library is built for: x86_64 Linux against glibc 2.17 (`cargo zigbuild` links it
/// with zig's glibc stubs of that version), so that it loads on RHEL 8 (glibc 2.28), Ubuntu 20.04
/// (2.31) and newer, whatever glibc the build machine has.
const LIBRARY_TARGET: &str = "x86_64-unknown-linux-gnu.2.17";

/// The build tools, from the project venv only (`./dev` installs fmu_build/requirements.txt
/// there): the pinned cargo-zigbuild and zig link the same way on every machine, and no silent
/// fallback to the host linker produces a library that needs the host's newer glibc.
fn zigbuild_tools(root: &Path) -> Result<(PathBuf, PathBuf), String> {
    let bin = root.join(".venv").join("bin");
    let (zigbuild, python) = (bin.join("cargo-zigbuild"), bin.join("python"));
    let zig = Command::new(&python).args(["-m", "ziglang", "version"]).output();
    match zig {
        Ok(output) if output.status.success() && zigbuild.is_file() => Ok((zigbuild, python)),
        _ => Err(format!(
            "cargo-zigbuild and zig (Python package ziglang) are not installed in {}.\n\
             The FMU library is linked by `cargo zigbuild` against glibc 2.17 so that it loads on \
             older Linux. Set up with `./dev demo`, or by hand:\n  \
             python3 -m venv .venv && .venv/bin/pip install -r fmu_build/requirements.txt",
            bin.parent().unwrap_or(&bin).display()
        )),
    }
}

/// Runs `cargo zigbuild --release --lib -p flexarm --target LIBRARY_TARGET` for `joints`;
/// returns the built library.
fn build_library(root: &Path, joints: usize) -> Result<PathBuf, String> {
    platform()?; // before a long build that could not be packed
    let (zigbuild, python) = zigbuild_tools(root)?;
    let mut command = Command::new(zigbuild);
    // Not from `root`: zig reports its include directories relative to the working directory
    // when they lie below it (.venv/lib/...), and cargo-zigbuild hands them so to bindgen, which
    // runs in fmi-sys's source directory and then cannot find stddef.h. fmu_build/ is inside the
    // workspace (same cargo configuration) but not above .venv.
    command.current_dir(root.join("fmu_build")).env("CARGO_ZIGBUILD_PYTHON_PATH", &python);
    // `-p fmu_build` too: the same package set as `cargo run -p fmu_build`, hence the same
    // feature unification: the library's dependencies get the features the host rlib has.
    command.args(["zigbuild", "--release", "--lib", "-p", "flexarm", "-p", "fmu_build"]);
    command.args(["--target", LIBRARY_TARGET]).arg("--manifest-path").arg(root.join("Cargo.toml"));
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
    // cargo-zigbuild passes the target to cargo without the glibc suffix.
    let rust_target = LIBRARY_TARGET.split_once('.').map_or(LIBRARY_TARGET, |(triple, _glibc)| triple);
    eprintln!("building libflexarm for {joints} joints, {LIBRARY_TARGET}, in {}", target_dir.display());
    let status = command.status().map_err(|e| format!("cannot run cargo-zigbuild: {e}"))?;
    if !status.success() {
        return Err(format!("cargo zigbuild failed ({status})"));
    }
    let library = target_dir.join(rust_target).join("release").join("libflexarm.so");
    if !library.is_file() {
        return Err(format!("{} was not produced", library.display()));
    }
    Ok(library)
}

/// Platform folder of the FMI 2.0 binaries directory, for LIBRARY_TARGET. Only an x86_64 Linux
/// host builds it (its Rust toolchain has that target's std, and the tests can load the result);
/// elsewhere this is an error rather than a binary filed under a wrong folder (FMI 2.0 names only
/// win32, win64, linux32, linux64, darwin32 and darwin64: none fits aarch64).
fn platform() -> Result<&'static str, String> {
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86_64") => Ok("linux64"),
        (os, arch) => Err(format!(
            "the FMUs are built for {LIBRARY_TARGET} (binaries/linux64) on an x86_64 Linux host only, \
             not on {os}/{arch}"
        )),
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
