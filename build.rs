// Export only the fmi2* symbols from the shared library (see fmi2.map).
fn main() {
    let map = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fmi2.map");
    println!("cargo:rerun-if-changed={}", map.display());
    println!("cargo:rerun-if-env-changed=FLEXARM_JOINTS");
    println!("cargo:rerun-if-env-changed=CARGO_ZIGBUILD_TARGET");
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
