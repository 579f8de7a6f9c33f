//! Builds the FMU library for a number of joints and for each platform asked for (platforms.rs),
//! and packs one FMI 2.0 Co-Simulation FMU per unit of `flexarm::units::catalog(N)` holding
//! every platform's binary, then one SSP package per scenario case
//! (`<out>/ssp/<slug>_<case>.ssp`, see ssp.rs).
//!
//! `cargo run --release -p fmu_build -- [--out DIR] [--joints N] [--platforms LIST] [--write-model-descriptions]`
//! `cargo run --release -p fmu_build -- --program NAME --platforms LIST` builds a program of the
//! master package (examples/master: s5_master) for those platforms instead, and prints where each is.
//! `cargo run --release -p fmu_build -- --urdf FILE --tip LINK [--base LINK] [--tip-offset X,Y,Z] [--robot FILE]`
//! reads a serial chain from a URDF (urdf.rs, robot_file.rs) for the spatial FMUs.
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Parser;
use zip::write::SimpleFileOptions;

mod macos_sdk;
mod platforms;
mod robot_file;
mod ssp;
mod urdf;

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
    /// Build this program of the master package (examples/master, e.g. s5_master) for the
    /// platforms instead of the FMUs, and print the path of each.
    #[arg(long)]
    program: Option<String>,
    /// Also write modelDescription/<id>.xml (the committed copies, always for 3 joints).
    #[arg(long)]
    write_model_descriptions: bool,
    /// Build the spatial FMUs of a robot from this URDF: the serial chain from --base to --tip
    /// (the number of joints is the chain's).
    #[arg(long, requires = "tip", conflicts_with_all = ["joints", "program", "write_model_descriptions"])]
    urdf: Option<PathBuf>,
    /// The URDF link at the end of the chain (its frame is the tip frame).
    #[arg(long, requires = "urdf")]
    tip: Option<String>,
    /// The URDF link the chain starts from, fixed (default: the URDF's root link).
    #[arg(long, requires = "urdf")]
    base: Option<String>,
    /// Moves the tip frame's origin by X,Y,Z [m] along the tip frame's own axes.
    #[arg(long, requires = "urdf", value_parser = parse_offset, allow_hyphen_values = true, value_name = "X,Y,Z")]
    tip_offset: Option<[f64; 3]>,
    /// The robot file (drives, gravity; docs/robot-file.md); default: <URDF stem>.toml beside
    /// the URDF if it exists, else every joint rigid.
    #[arg(long, requires = "urdf")]
    robot: Option<PathBuf>,
}

fn parse_offset(text: &str) -> Result<[f64; 3], String> {
    let values: Vec<f64> = text
        .split(',')
        .map(|v| v.trim().parse::<f64>().map_err(|e| format!("{v:?}: {e}")))
        .collect::<Result<_, _>>()
        .map_err(|e| format!("--tip-offset wants X,Y,Z in metres: {e}"))?;
    let offset: [f64; 3] = values.try_into().map_err(|v: Vec<f64>| format!("--tip-offset wants 3 numbers X,Y,Z, not {}", v.len()))?;
    if offset.iter().all(|v| v.is_finite()) { Ok(offset) } else { Err("--tip-offset wants finite numbers".into()) }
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

/// `<root>/target/robots/<robot name>-<joints>.bin`: the description the library build embeds
/// (`FLEXARM_ROBOT`, see build.rs), written only when its bytes change (cargo then does not
/// rebuild the library for nothing).
fn write_robot_bin(root: &Path, robot: &flexarm::arm::spatial::RobotDescription) -> Result<PathBuf, String> {
    let dir = root.join("target").join("robots");
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let path = dir.join(format!("{}-{}.bin", platforms::file_name_of(&robot.name), robot.joints.len()));
    let bytes = robot.to_bytes();
    if std::fs::read(&path).ok().as_deref() != Some(bytes.as_slice()) {
        std::fs::write(&path, &bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    Ok(path)
}

/// `--urdf`: reads and checks the robot (nothing is written anywhere if that fails), writes its
/// description for the library build, then builds and packs its FMUs ([`build_robot_fmus`]).
fn run_robot(args: &Args, urdf_path: &Path, root: &Path) -> Result<(), String> {
    let tip = args.tip.as_deref().ok_or("--urdf needs --tip LINK")?;
    let robot = urdf::read_robot(urdf_path, tip, args.base.as_deref(), args.tip_offset.unwrap_or([0.0; 3]), args.robot.as_deref())?;
    // The library's own checks too: the plant it builds must accept its start values.
    robot.validate().map_err(|e| format!("{}: {e}", urdf_path.display()))?;
    let robot_file = robot_file::resolve(urdf_path, args.robot.as_deref())?;
    let elastic = robot.joints.iter().filter(|j| j.drive.elastic).count();
    eprintln!(
        "read {}: robot {:?}, {} joints from {:?} to {:?} ({elastic} elastic; robot file {})",
        urdf_path.display(),
        robot.name,
        robot.joints.len(),
        robot.base_link,
        robot.tip_link,
        robot_file.map_or("none: every joint rigid".to_string(), |p| p.display().to_string())
    );
    let bin = write_robot_bin(root, &robot)?;
    println!("wrote {}", bin.display());
    if std::env::consts::OS != "linux" || std::env::consts::ARCH != "x86_64" {
        return Err(format!("the FMUs are built on an x86_64 Linux host, not on {}/{}", std::env::consts::OS, std::env::consts::ARCH));
    }
    let tools = platforms::Tools::new(root)?;
    tools.check(&args.platforms)?;
    build_robot_fmus(&tools, args, &robot, &bin)
}

/// Builds the library for `robot` on each of `args.platforms` (with `FLEXARM_ROBOT` and
/// `FLEXARM_JOINTS` set, in its own target directory), packs the spatial catalog into
/// `args.out` (default `<workspace>/dist`) with the SSP packages of the scenarios for that robot.
fn build_robot_fmus(tools: &platforms::Tools, args: &Args, robot: &flexarm::arm::spatial::RobotDescription, bin_path: &Path) -> Result<(), String> {
    let joints = robot.joints.len();
    let robot_build = platforms::RobotBuild::new(&robot.name, bin_path);
    let out = args.out.clone().unwrap_or_else(|| workspace_root().join("dist"));
    build_and_pack(tools, &args.platforms, joints, false, Some(&robot_build), &flexarm::units::catalog_for(joints, Some(robot)), &out)?;
    // The description beside the FMUs, for tools that check them (examples/spatial_terms.rs).
    let copy = out.join("robot.bin");
    std::fs::copy(bin_path, &copy).map_err(|e| format!("cannot write {}: {e}", copy.display()))?;
    println!("wrote {}", copy.display());
    for path in ssp::write_all(&workspace_root().join("examples").join("scenarios"), &out, Some(&robot.name))? {
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// Builds the library on each platform and packs one FMU per spec into `out`.
fn build_and_pack(
    tools: &platforms::Tools,
    platforms: &[Platform],
    joints: usize,
    default_joints: bool,
    robot: Option<&platforms::RobotBuild>,
    specs: &[flexarm::units::ModelSpec],
    out: &Path,
) -> Result<(), String> {
    let mut libraries = Vec::new();
    for &platform in platforms {
        let clock = std::time::Instant::now();
        let path = tools.build(platform, joints, default_joints, None, robot)?;
        let bytes = std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        eprintln!("built {} in {:.0} s: {} bytes", platform.folder(), clock.elapsed().as_secs_f64(), bytes.len());
        libraries.push((platform, bytes));
    }
    let folders: Vec<&str> = platforms.iter().map(|p| p.folder()).collect();
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    for spec in specs {
        let path = out.join(format!("{}.fmu", spec.model_identifier));
        pack(&path, spec, &libraries)?;
        println!(
            "wrote {} ({joints} joints, {}, GUID {}, {} variables)",
            path.display(),
            folders.join(" "),
            flexarm::fmi::guid(spec),
            spec.variables.len()
        );
    }
    Ok(())
}

fn run(args: Args) -> Result<(), String> {
    let root = workspace_root();
    if let Some(urdf_path) = &args.urdf {
        return run_robot(&args, urdf_path, &root);
    }
    if args.joints < 2 {
        return Err(format!("--joints {}: the arm needs at least 2 joints (redundancy)", args.joints));
    }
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
    if let Some(name) = &args.program {
        for &platform in &args.platforms {
            let program = tools.build(platform, args.joints, default_joints, Some(name), None)?;
            println!("{} {}", platform.folder(), program.display());
        }
        return Ok(());
    }
    let out = args.out.unwrap_or_else(|| root.join("dist"));
    build_and_pack(&tools, &args.platforms, args.joints, default_joints, None, &flexarm::units::catalog(args.joints), &out)?;
    for path in ssp::write_all(&root.join("examples").join("scenarios"), &out, None)? {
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

#[cfg(test)]
mod tests {
    use super::*;

    const URDF: &str = r#"<robot name="two link/arm">
  <link name="base"/>
  <link name="a"><inertial><origin xyz="0 0 0.2"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/></inertial></link>
  <link name="b"><inertial><origin xyz="0 0 0.2"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/></inertial></link>
  <joint name="ja" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 1 0"/></joint>
  <joint name="jb" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 0.4"/><axis xyz="0 1 0"/></joint>
</robot>"#;

    fn temp_dir(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("fmu_build-main-{}-{tag}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn urdf_arguments() {
        let args = Args::try_parse_from(["fmu_build", "--urdf", "r.urdf", "--tip", "b", "--tip-offset", "-0.1,0,2e-2", "--robot", "r.toml", "--base", "a"]).unwrap();
        assert_eq!(args.urdf.as_deref(), Some(Path::new("r.urdf")));
        assert_eq!((args.tip.as_deref(), args.base.as_deref()), (Some("b"), Some("a")));
        assert_eq!(args.tip_offset, Some([-0.1, 0.0, 0.02]));
        assert_eq!(args.robot.as_deref(), Some(Path::new("r.toml")));
        for wrong in [
            &["fmu_build", "--urdf", "r.urdf"][..],                            // no --tip
            &["fmu_build", "--tip", "b"],                                       // no --urdf
            &["fmu_build", "--urdf", "r.urdf", "--tip", "b", "--joints", "4"],  // the chain says how many
            &["fmu_build", "--urdf", "r.urdf", "--tip", "b", "--tip-offset", "1,2"],
            &["fmu_build", "--urdf", "r.urdf", "--tip", "b", "--tip-offset", "1,2,x"],
        ] {
            assert!(Args::try_parse_from(wrong).is_err(), "{wrong:?}");
        }
    }

    #[test]
    fn nothing_is_written_when_reading_fails() {
        let dir = temp_dir("fails");
        let good = dir.join("arm.urdf");
        std::fs::write(&good, URDF).unwrap();
        let broken = dir.join("broken.urdf");
        std::fs::write(&broken, "<robot name=\"x\"><link name=\"a\"></robot>").unwrap();
        let bad_robot = dir.join("bad.toml");
        std::fs::write(&bad_robot, "[joints.nope]\nelastic = true\n").unwrap();
        let out = dir.join("out");
        let cases: [(&Path, &str, Option<&Path>, &str); 4] = [
            (&dir.join("missing.urdf"), "b", None, "missing.urdf"),
            (&broken, "a", None, "malformed XML"),
            (&good, "c", None, "tip link \"c\""),
            (&good, "b", Some(&bad_robot), "\"nope\" is not a moving joint"),
        ];
        for (urdf, tip, robot, says) in cases {
            let mut command = vec!["fmu_build".to_string(), "--urdf".into(), urdf.display().to_string(), "--tip".into(), tip.into(), "--out".into(), out.display().to_string()];
            if let Some(robot) = robot {
                command.extend(["--robot".into(), robot.display().to_string()]);
            }
            let error = run(Args::try_parse_from(&command).unwrap()).unwrap_err();
            assert!(error.contains(says), "{error:?} does not say {says:?}");
            assert!(!out.exists(), "{} was created although reading failed: {error}", out.display());
        }
    }

    #[test]
    fn the_description_is_written_for_the_library_build() {
        let root = temp_dir("bin");
        let urdf = root.join("arm.urdf");
        std::fs::write(&urdf, URDF).unwrap();
        let robot = urdf::read_robot(&urdf, "b", None, [0.0; 3], None).unwrap();
        let bin = write_robot_bin(&root, &robot).unwrap();
        assert_eq!(bin, root.join("target").join("robots").join("two_link_arm-2.bin"));
        assert_eq!(flexarm::arm::spatial::RobotDescription::from_bytes(&std::fs::read(&bin).unwrap()).unwrap(), robot);
        let build = platforms::RobotBuild::new(&robot.name, &bin);
        assert_eq!(platforms::target_base(&root, 2, false, Some(&build)), root.join("target").join("robot-two_link_arm-2"));
    }
}
