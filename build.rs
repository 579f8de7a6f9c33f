// Export only the fmi2* symbols from the shared library (see fmi2.map).
fn main() {
    let map = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fmi2.map");
    println!("cargo:rerun-if-changed={}", map.display());
    println!("cargo:rerun-if-env-changed=FLEXARM_JOINTS");
    println!("cargo:rerun-if-env-changed=CARGO_ZIGBUILD_TARGET");
    embed_robot();
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,--version-script={}", map.display());
        // rustc's own version script exports every #[no_mangle] symbol of every dependency
        // (fmi-sys exports `callback_log`). rustup's toolchain with GNU ld, and lld, merge it with
        // ours, so hide all symbols coming from dependency archives. (Debian's rustc 1.96 with GNU
        // ld 2.40 rejects the pair, "anonymous version tag cannot be combined": fmu_build links
        // Linux targets with that toolchain only through zig.) `zig cc` (fmu_build links through `cargo zigbuild`)
        // rejects --exclude-libs but needs no such thing: it keeps only the last version script
        // given, which is ours. tests/python/test_library.py checks the exported set either way.
        if std::env::var_os("CARGO_ZIGBUILD_TARGET").is_none() {
            println!("cargo:rustc-cdylib-link-arg=-Wl,--exclude-libs=ALL");
        }
    }
}

/// `FLEXARM_ROBOT`: the file of a robot description (`RobotDescription::to_bytes`, written by
/// `fmu_build --urdf`) that this library is built for; copied to `$OUT_DIR/robot.bin`, empty
/// without one (the planar build).
fn embed_robot() {
    println!("cargo:rerun-if-env-changed=FLEXARM_ROBOT");
    let out = std::path::Path::new(&std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR")).join("robot.bin");
    let bytes = match std::env::var_os("FLEXARM_ROBOT") {
        Some(path) if !path.is_empty() => {
            println!("cargo:rerun-if-changed={}", std::path::Path::new(&path).display());
            std::fs::read(&path).unwrap_or_else(|e| panic!("FLEXARM_ROBOT={}: {e}", std::path::Path::new(&path).display()))
        }
        _ => Vec::new(),
    };
    // Rewrite only on change, so that cargo does not rebuild the crate for nothing.
    if std::fs::read(&out).ok().as_deref() != Some(bytes.as_slice()) {
        std::fs::write(&out, bytes).expect("OUT_DIR is writable");
    }
}
