//! Inputs the fuzzers (`fuzz/`) found, replayed through the same harness (`fuzz/common.rs`):
//! `tests/fuzz_regressions/<target>/<name>` is a libFuzzer input of target `<target>`. Each must
//! run to its end without a panic, an abort or an invalid status — and end at all: a found hang
//! is given a generous bound (it used to run forever; it now takes milliseconds).
#[allow(dead_code)]
#[path = "../fuzz/common.rs"]
mod harness;

use std::path::Path;
use std::sync::mpsc;
use std::time::Duration;

/// The fuzz targets, in the order of `flexarm::units::catalog` (fuzz/fuzz_targets/*.rs).
const TARGETS: [&str; 5] = ["flexarm", "trajectory", "hybrid", "compensation", "impact"];

#[test]
fn every_saved_fuzz_input_runs_to_its_end() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_regressions");
    let mut replayed = 0;
    for entry in std::fs::read_dir(&root).unwrap() {
        let dir = entry.unwrap().path();
        let target = dir.file_name().unwrap().to_str().unwrap().to_owned();
        let unit = TARGETS.iter().position(|t| *t == target).unwrap_or_else(|| panic!("{}: no fuzz target {target}", dir.display()));
        for input in std::fs::read_dir(&dir).unwrap() {
            let path = input.unwrap().path();
            let data = std::fs::read(&path).unwrap();
            let (done, finished) = mpsc::channel();
            std::thread::spawn(move || {
                harness::run(unit, &data);
                done.send(()).unwrap();
            });
            // A panic in the harness drops the sender: recv then fails at once, naming the input.
            match finished.recv_timeout(Duration::from_secs(300)) {
                Ok(()) => replayed += 1,
                Err(mpsc::RecvTimeoutError::Timeout) => panic!("{}: still running after 300 s (a hang)", path.display()),
                Err(mpsc::RecvTimeoutError::Disconnected) => panic!("{}: the harness failed (see the panic above)", path.display()),
            }
        }
    }
    assert!(replayed >= 1, "no saved input under {}", root.display());
}
