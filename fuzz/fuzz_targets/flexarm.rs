//! Random FMI call sequences on unit 0 of `flexarm::units::catalog` (see common.rs).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| flexarm_fuzz::run(0, data));
