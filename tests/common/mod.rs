//! What the FMU-level integration tests share: where the built FMUs are.
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The directory of the built `.fmu` files: `FLEXARM_FMU_DIR` (what `./dev test` builds), or
/// built here once per test binary into target/fmi-layer-test/dist.
pub fn fmu_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        if let Some(dir) = std::env::var_os("FLEXARM_FMU_DIR") {
            return PathBuf::from(dir);
        }
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let target = root.join("target").join("fmi-layer-test");
        let out = target.join("dist");
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let status = std::process::Command::new(cargo)
            .current_dir(root)
            .args(["run", "--release", "-p", "fmu_build", "--", "--joints", "3", "--out"])
            .arg(&out)
            .env("CARGO_TARGET_DIR", &target)
            .env_remove("FLEXARM_JOINTS")
            .status()
            .expect("cannot run cargo");
        assert!(status.success(), "fmu_build failed: {status}");
        out
    })
}
