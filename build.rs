// Export only the fmi2* symbols from the shared library (see fmi2.map).
fn main() {
    let map = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fmi2.map");
    println!("cargo:rerun-if-changed={}", map.display());
    println!("cargo:rerun-if-env-changed=FLEXARM_JOINTS");
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,--version-script={}", map.display());
        // rustc's own version script exports every #[no_mangle] symbol of every dependency
        // (fmi-sys exports `callback_log`); hide all symbols coming from dependency archives.
        println!("cargo:rustc-cdylib-link-arg=-Wl,--exclude-libs=ALL");
    }
}
