//! Random FMI call sequences on unit 2 of `flexarm::units::catalog` (see common.rs).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| flexarm_fuzz::run(2, data));
