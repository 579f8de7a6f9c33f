//! The platforms an FMU carries a binary for, and how each is built on an x86_64 Linux host.
//!
//! | platform        | Rust target(s)                                    | toolchain                                   |
//! |-----------------|---------------------------------------------------|---------------------------------------------|
//! | `linux64`       | `x86_64-unknown-linux-gnu` (glibc 2.17 floor)      | rustup's, `cargo zigbuild`                  |
//! | `win64`         | `x86_64-pc-windows-gnu`                           | Debian's Rust + std source, MinGW-w64 ld    |
//! | `darwin64`      | `x86_64-apple-darwin` + `aarch64-apple-darwin`     | Debian's Rust + std source, `cargo zigbuild` with LLVM's `ld64.lld` as linker, `llvm-lipo` |
//! | `aarch64-linux` | `aarch64-unknown-linux-gnu` (glibc 2.17 floor)     | Debian's Rust + std source, `cargo zigbuild` |
//!
//! rustup cannot download other targets' standard libraries here, so every target but the host's
//! is built with Debian's `rustc-web` (Rust 1.96) and `-Zbuild-std`, which compiles std from
//! Debian's `rust-web-src`. Its builds go to `<target dir>/cross`, apart from rustup's: the two
//! compilers would otherwise keep invalidating each other's host artifacts.
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Platform {
    Linux64,
    Win64,
    Darwin64,
    Aarch64Linux,
}

pub const ALL: [Platform; 4] = [Platform::Linux64, Platform::Win64, Platform::Darwin64, Platform::Aarch64Linux];

/// Lowest macOS each slice runs on (without it the linker stamps the SDK's, macOS 15).
const MACOS_X86_64_MIN: &str = "10.12";
const MACOS_ARM64_MIN: &str = "11.0";

/// One Rust target of a platform and the `cargo` that builds it.
#[derive(Debug, Clone, Copy)]
struct Slice {
    /// What cargo-zigbuild (or cargo) gets as `--target`, with a glibc suffix for zig.
    target: &'static str,
    macos_min: Option<&'static str>,
}

impl Slice {
    /// The Rust target triple (the folder under the target directory).
    fn triple(&self) -> &'static str {
        self.target.split_once('.').map_or(self.target, |(triple, _glibc)| triple)
    }
}

impl Platform {
    pub fn parse_list(text: &str) -> Result<Vec<Platform>, String> {
        let mut list = Vec::new();
        for name in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            match name {
                "all" => list.extend(ALL),
                _ => list.push(
                    ALL.into_iter()
                        .find(|p| p.folder() == name)
                        .ok_or_else(|| format!("unknown platform {name:?}: choose from linux64, win64, darwin64, aarch64-linux or all"))?,
                ),
            }
        }
        list.sort();
        list.dedup();
        if list.is_empty() {
            return Err("--platforms names no platform".into());
        }
        Ok(list)
    }

    /// The folder under `binaries/`: FMI 2.0's names, and FMI 3.0's platform tuple for 64-bit
    /// ARM Linux, which FMI 2.0 does not name.
    pub fn folder(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
            Platform::Darwin64 => "darwin64",
            Platform::Aarch64Linux => "aarch64-linux",
        }
    }

    pub fn library_suffix(self) -> &'static str {
        match self {
            Platform::Linux64 | Platform::Aarch64Linux => ".so",
            Platform::Win64 => ".dll",
            Platform::Darwin64 => ".dylib",
        }
    }

    pub fn executable_suffix(self) -> &'static str {
        if self == Platform::Win64 { ".exe" } else { "" }
    }

    fn slices(self) -> &'static [Slice] {
        match self {
            Platform::Linux64 => &[Slice { target: "x86_64-unknown-linux-gnu.2.17", macos_min: None }],
            Platform::Win64 => &[Slice { target: "x86_64-pc-windows-gnu", macos_min: None }],
            Platform::Darwin64 => &[
                Slice { target: "x86_64-apple-darwin", macos_min: Some(MACOS_X86_64_MIN) },
                Slice { target: "aarch64-apple-darwin", macos_min: Some(MACOS_ARM64_MIN) },
            ],
            Platform::Aarch64Linux => &[Slice { target: "aarch64-unknown-linux-gnu.2.17", macos_min: None }],
        }
    }

    /// The file cargo writes for the library (or the master's program `program`).
    fn artifact(self, program: Option<&str>) -> String {
        match (program, self) {
            (Some(name), _) => format!("{name}{}", self.executable_suffix()),
            (None, Platform::Win64) => "flexarm.dll".into(),
            (None, _) => format!("libflexarm{}", self.library_suffix()),
        }
    }
}

/// The package of the Rust master's programs (examples/master).
const MASTER_PACKAGE: &str = "flexarm-master";

/// A library build for a robot read from a URDF (`fmu_build --urdf`): the file of its
/// description (`RobotDescription::to_bytes`), which the build embeds through `FLEXARM_ROBOT`.
#[derive(Debug, Clone)]
pub struct RobotBuild {
    /// The robot's name, file-name-safe (its target directory's name).
    pub name: String,
    pub bin: PathBuf,
}

impl RobotBuild {
    pub fn new(name: &str, bin: &Path) -> Self {
        Self { name: file_name_of(name), bin: bin.to_path_buf() }
    }
}

/// A file-name-safe form of a robot's name: ASCII letters, digits, `-` and `_`, the rest `_`.
pub fn file_name_of(name: &str) -> String {
    let safe: String = name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect();
    if safe.is_empty() { "robot".into() } else { safe }
}

/// Where the build tools are: the project venv (cargo-zigbuild, zig) and Debian's packages.
pub struct Tools {
    root: PathBuf,
    venv_bin: PathBuf,
}

/// Debian's Rust, which builds std for any target from `rust-web-src`.
const DEBIAN_CARGO: &str = "/usr/bin/cargo";
const DEBIAN_RUSTC: &str = "/usr/bin/rustc";
const DEBIAN_STD_SOURCE: &str = "/usr/lib/rustlib/src/rust/library/std";

fn setup_hint() -> &'static str {
    "set up with `./dev dist` (it installs what is missing), or see the README's platform table"
}

impl Tools {
    pub fn new(root: &Path) -> Result<Self, String> {
        let venv_bin = root.join(".venv").join("bin");
        let zig = Command::new(venv_bin.join("python")).args(["-m", "ziglang", "version"]).output();
        match zig {
            Ok(output) if output.status.success() && venv_bin.join("cargo-zigbuild").is_file() => {}
            _ => {
                return Err(format!(
                    "cargo-zigbuild and zig (Python package ziglang) are not installed in {}.\n\
                     The FMU libraries are linked by `cargo zigbuild` (Linux against glibc 2.17, so they \
                     load on older Linux). Set up with `./dev demo`, or by hand:\n  \
                     python3 -m venv .venv && .venv/bin/pip install -r fmu_build/requirements.txt",
                    venv_bin.parent().unwrap_or(&venv_bin).display()
                ));
            }
        }
        Ok(Self { root: root.to_path_buf(), venv_bin })
    }

    /// Checks, before any long build, that every platform's tools are there.
    pub fn check(&self, platforms: &[Platform]) -> Result<(), String> {
        let cross = platforms.iter().any(|&p| p != Platform::Linux64);
        let mut missing = Vec::new();
        if cross {
            for (path, package) in [(DEBIAN_CARGO, "cargo-web"), (DEBIAN_RUSTC, "rustc-web"), (DEBIAN_STD_SOURCE, "rust-web-src")] {
                if !Path::new(path).exists() {
                    missing.push(format!("{path} (Debian package {package})"));
                }
            }
        }
        if platforms.contains(&Platform::Win64) && find_program("x86_64-w64-mingw32-gcc").is_none() {
            missing.push("x86_64-w64-mingw32-gcc (Debian package gcc-mingw-w64-x86-64)".into());
        }
        if platforms.contains(&Platform::Win64) && clang_resource_dir().is_none() {
            missing.push("clang (Debian package clang: bindgen needs its resource directory for Windows headers)".into());
        }
        if platforms.contains(&Platform::Darwin64) {
            for tool in ["llvm-lipo", "llvm-objcopy"] {
                if llvm_tool(tool).is_none() {
                    missing.push(format!("{tool} (Debian package llvm)"));
                }
            }
            if ld64_lld().is_none() {
                missing.push("ld64.lld-22 (Debian package lld-22)".into());
            }
        }
        if missing.is_empty() { Ok(()) } else { Err(format!("missing build tools: {}; {}", missing.join(", "), setup_hint())) }
    }

    /// Builds the FMU library (or the program `program` of the master package, which needs no
    /// flexarm) for `platform` and `joints`,
    /// and for `robot` if given (the spatial build); returns the file (for darwin64 the
    /// universal binary).
    pub fn build(&self, platform: Platform, joints: usize, default_joints: bool, program: Option<&str>, robot: Option<&RobotBuild>) -> Result<PathBuf, String> {
        let base = target_base(&self.root, joints, default_joints, robot);
        let target_dir = if platform == Platform::Linux64 { base } else { base.join("cross") };
        let mut outputs = Vec::new();
        for slice in platform.slices() {
            let mut command = self.cargo(platform, slice, &target_dir, joints, default_joints, robot)?;
            match program {
                Some(name) => command.args(["-p", MASTER_PACKAGE, "--bin", name]),
                // `-p fmu_build` too: the same package set as `cargo run -p fmu_build`, hence the
                // same feature unification: the library's dependencies get the features the host rlib has.
                None => command.args(["-p", "flexarm", "-p", "fmu_build", "--lib"]),
            };
            let what = program.map_or("libflexarm".to_string(), |e| format!("program {e}"));
            let robot_name = robot.map_or(String::new(), |r| format!(" of robot {}", r.name));
            eprintln!("building {what} for {joints} joints{robot_name}, {} ({}), in {}", platform.folder(), slice.target, target_dir.display());
            let status = command.status().map_err(|e| format!("cannot run the build of {}: {e}", slice.target))?;
            if !status.success() {
                return Err(format!("the build for {} failed ({status})", slice.target));
            }
            let built = target_dir.join(slice.triple()).join("release").join(platform.artifact(program));
            if !built.is_file() {
                return Err(format!("{} was not produced", built.display()));
            }
            outputs.push(built);
        }
        if outputs.len() == 1 {
            return Ok(outputs.pop().expect("one output"));
        }
        // darwin64: one universal binary of the x86_64 and arm64 slices.
        let universal = target_dir.join("universal-apple-darwin").join(platform.artifact(program));
        std::fs::create_dir_all(universal.parent().expect("a file in a folder")).map_err(|e| format!("cannot create {}: {e}", universal.display()))?;
        let lipo = llvm_tool("llvm-lipo").ok_or("llvm-lipo is missing (Debian package llvm)")?;
        let status = Command::new(lipo)
            .arg("-create")
            .args(&outputs)
            .arg("-output")
            .arg(&universal)
            .status()
            .map_err(|e| format!("cannot run llvm-lipo: {e}"))?;
        if !status.success() {
            return Err(format!("llvm-lipo failed ({status})"));
        }
        Ok(universal)
    }

    /// The cargo invocation of one slice, with everything but the packages and `--lib`/`--bin`.
    fn cargo(&self, platform: Platform, slice: &Slice, target_dir: &Path, joints: usize, default_joints: bool, robot: Option<&RobotBuild>) -> Result<Command, String> {
        let manifest = self.root.join("Cargo.toml");
        let python = self.venv_bin.join("python");
        let mut command = if platform == Platform::Win64 {
            // MinGW's gcc compiles and links; no glibc to pin, so no zig.
            let mut cargo = Command::new(DEBIAN_CARGO);
            cargo.arg("build");
            cargo
        } else {
            let mut zigbuild = Command::new(self.venv_bin.join("cargo-zigbuild"));
            zigbuild.arg("zigbuild").env("CARGO_ZIGBUILD_PYTHON_PATH", &python);
            zigbuild
        };
        // Not from the root: zig reports its include directories relative to the working
        // directory when they lie below it (.venv/lib/...), and cargo-zigbuild hands them so to
        // bindgen, which runs in fmi-sys's source directory and then cannot find stddef.h.
        command.current_dir(self.root.join("fmu_build"));
        command.args(["--release", "--target", slice.target]).arg("--manifest-path").arg(&manifest);
        command.env("CARGO_TARGET_DIR", target_dir);
        if let Some(robot) = robot {
            // Its own target directory: FLEXARM_JOINTS set even to 3 costs no rebuild there.
            command.env("FLEXARM_ROBOT", &robot.bin).env("FLEXARM_JOINTS", joints.to_string());
        } else if default_joints {
            // Leave FLEXARM_JOINTS unset: setting it, even to 3, would rebuild the default target.
            command.env_remove("FLEXARM_JOINTS").env_remove("FLEXARM_ROBOT");
        } else {
            command.env("FLEXARM_JOINTS", joints.to_string()).env_remove("FLEXARM_ROBOT");
        }
        if platform == Platform::Linux64 {
            return Ok(command);
        }
        // Debian's Rust, building std from its source; panic_unwind because every FMI entry
        // point relies on catch_unwind.
        command.args(["-Zbuild-std=std,panic_unwind"]);
        command.env("RUSTC_BOOTSTRAP", "1").env("RUSTC", DEBIAN_RUSTC).env("CARGO", DEBIAN_CARGO).env_remove("RUSTUP_TOOLCHAIN");
        command.env("PATH", self.cross_path()?);
        let triple_env = slice.triple().to_uppercase().replace('-', "_");
        let mut rustflags: Vec<String> = Vec::new();
        match platform {
            Platform::Win64 => {
                let linker = self.root.join("fmu_build").join("linkers").join("mingw-fmi2-exports");
                command.env(format!("CARGO_TARGET_{triple_env}_LINKER"), linker);
                let resource_dir = clang_resource_dir().ok_or("clang is missing (Debian package clang)")?;
                // bindgen parses fmi-sys's headers for Windows with the host's libclang, which
                // finds its own headers (mm_malloc.h) only when told where they are.
                command.env(format!("BINDGEN_EXTRA_CLANG_ARGS_{}", slice.triple().replace('-', "_")), format!("-resource-dir={}", resource_dir.display()));
            }
            Platform::Darwin64 => {
                let min = slice.macos_min.expect("a macOS slice has a minimum version");
                command.env("MACOSX_DEPLOYMENT_TARGET", min);
                // zig compiles fmi-sys's C and hands bindgen its headers; ld64.lld links, as it
                // honours the export list (zig's Mach-O linker ignores it) and signs the arm64
                // slice ad hoc (macos_sdk.rs).
                let linker = self.root.join("fmu_build").join("linkers").join("darwin-fmi2-exports");
                command.env(format!("CARGO_TARGET_{triple_env}_LINKER"), linker);
                command.env("FLEXARM_LD64", ld64_lld().ok_or("ld64.lld 22 is missing (Debian package lld-22)")?);
                command.env("SDKROOT", self.macos_sdk()?);
                // The library's own name is its file name, not a path of this machine.
                rustflags.extend(["-Clinker-flavor=ld64.lld".into(), "-Clink-arg=-install_name".into(), "-Clink-arg=libflexarm.dylib".into()]);
            }
            Platform::Linux64 | Platform::Aarch64Linux => {}
        }
        // Paths of this machine stay out of the binaries (panic messages name source files).
        let home = std::env::var("CARGO_HOME").map(PathBuf::from).ok().or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cargo")));
        rustflags.push(format!("--remap-path-prefix={}=/flexarm", self.root.display()));
        if let Some(home) = home {
            rustflags.push(format!("--remap-path-prefix={}=/cargo", home.display()));
        }
        rustflags.push("--remap-path-prefix=/usr/lib/rustlib/src/rust=/rust".into());
        command.env(format!("CARGO_TARGET_{triple_env}_RUSTFLAGS"), rustflags.join(" "));
        Ok(command)
    }

    /// The SDK of libSystem stubs ld64.lld links the macOS slices against (macos_sdk.rs), from
    /// the stubs zig ships.
    fn macos_sdk(&self) -> Result<PathBuf, String> {
        let found = Command::new(self.venv_bin.join("python"))
            .args(["-c", "import ziglang, os; print(os.path.join(os.path.dirname(ziglang.__file__), 'lib', 'libc', 'darwin', 'libSystem.tbd'))"])
            .output()
            .map_err(|e| format!("cannot ask Python where zig is: {e}"))?;
        let stubs = PathBuf::from(String::from_utf8_lossy(&found.stdout).trim());
        if !stubs.is_file() {
            return Err(format!("zig's libSystem.tbd is not at {}; {}", stubs.display(), setup_hint()));
        }
        crate::macos_sdk::prepare(&self.root.join("target").join("cross-tools"), &stubs)
    }

    /// PATH with Debian's cargo and rustc ahead of rustup's proxies, and `rust-objcopy` (which
    /// cargo-zigbuild runs for Apple targets) as a link to Debian's `llvm-objcopy`.
    fn cross_path(&self) -> Result<OsString, String> {
        let shims = self.root.join("target").join("cross-tools");
        std::fs::create_dir_all(&shims).map_err(|e| format!("cannot create {}: {e}", shims.display()))?;
        if let Some(llvm_objcopy) = llvm_tool("llvm-objcopy") {
            let objcopy = shims.join("rust-objcopy");
            if std::fs::read_link(&objcopy).ok().as_deref() != Some(llvm_objcopy.as_path()) {
                let _ = std::fs::remove_file(&objcopy);
                std::os::unix::fs::symlink(&llvm_objcopy, &objcopy).map_err(|e| format!("cannot link {}: {e}", objcopy.display()))?;
            }
        }
        let mut paths = vec![shims, PathBuf::from("/usr/bin")];
        paths.extend(std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()));
        std::env::join_paths(paths).map_err(|e| format!("PATH: {e}"))
    }
}

/// The target directory of a joint count: the ordinary one for the default count, so that
/// `cargo test` and fmu_build share it, and `target/joints-N` for the others; for a robot
/// `target/robot-<name>-N`, so that builds of different robots do not invalidate each other.
pub fn target_base(root: &Path, joints: usize, default_joints: bool, robot: Option<&RobotBuild>) -> PathBuf {
    let dir = if let Some(robot) = robot {
        root.join("target").join(format!("robot-{}-{joints}", robot.name))
    } else if default_joints {
        std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target"))
    } else {
        root.join("target").join(format!("joints-{joints}"))
    };
    if dir.is_absolute() { dir } else { root.join(dir) }
}

fn find_program(name: &str) -> Option<PathBuf> {
    std::env::split_paths(&std::env::var_os("PATH")?).map(|dir| dir.join(name)).find(|path| path.is_file())
}

/// An LLVM tool by its plain name or Debian's versioned one (`llvm-lipo-14`).
fn llvm_tool(name: &str) -> Option<PathBuf> {
    if let Some(path) = find_program(name) {
        return Some(path);
    }
    let mut versioned: Vec<PathBuf> = std::fs::read_dir("/usr/bin")
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.strip_prefix(name).and_then(|v| v.strip_prefix('-')).is_some_and(|v| v.chars().all(|c| c.is_ascii_digit()))))
        .collect();
    // By version number, not as text (llvm-lipo-9 < llvm-lipo-14).
    versioned.sort_by_key(|p| p.file_name().and_then(|n| n.to_str()).and_then(|n| n.rsplit('-').next()).and_then(|v| v.parse::<u32>().ok()));
    versioned.pop()
}

/// LLVM 22's ld64.lld: LLVM 14's (Debian 12's default lld) cannot read the stubs' format.
fn ld64_lld() -> Option<PathBuf> {
    find_program("ld64.lld-22")
}

fn clang_resource_dir() -> Option<PathBuf> {
    let output = Command::new(find_program("clang")?).arg("-print-resource-dir").output().ok()?;
    let dir = PathBuf::from(String::from_utf8(output.stdout).ok()?.trim());
    dir.join("include").join("stddef.h").is_file().then_some(dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env_of(command: &Command, name: &str) -> Option<Option<String>> {
        command.get_envs().find(|(key, _)| *key == name).map(|(_, value)| value.map(|v| v.to_string_lossy().into_owned()))
    }

    #[test]
    fn a_robot_build_gets_its_description_and_its_own_target_directory() {
        let root = Path::new("/flexarm");
        let tools = Tools { root: root.to_path_buf(), venv_bin: root.join(".venv").join("bin") };
        let slice = &Platform::Linux64.slices()[0];
        let robot = RobotBuild::new("my robot", Path::new("/flexarm/target/robots/my_robot-7.bin"));
        assert_eq!(target_base(root, 7, false, Some(&robot)), root.join("target").join("robot-my_robot-7"));
        let command = tools.cargo(Platform::Linux64, slice, Path::new("/t"), 7, false, Some(&robot)).unwrap();
        assert_eq!(env_of(&command, "FLEXARM_ROBOT"), Some(Some("/flexarm/target/robots/my_robot-7.bin".into())));
        assert_eq!(env_of(&command, "FLEXARM_JOINTS"), Some(Some("7".into())));
        // The planar builds never embed a robot, whatever the caller's environment says.
        for (joints, default) in [(3, true), (5, false)] {
            let command = tools.cargo(Platform::Linux64, slice, Path::new("/t"), joints, default, None).unwrap();
            assert_eq!(env_of(&command, "FLEXARM_ROBOT"), Some(None), "{joints} joints");
        }
        assert_eq!(target_base(root, 5, false, None), root.join("target").join("joints-5"));
    }
}
