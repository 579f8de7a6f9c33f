//! Timing helpers shared by the benches (plain loops, harness = false): medians of batches, so
//! that the clock's resolution and a busy shared machine disturb the figures as little as possible.
#![allow(dead_code)]
use std::time::Instant;

/// Median and 90th percentile (ns per call) of `batches` batches of `per_batch` calls of `work`.
pub fn time_ns(batches: usize, per_batch: usize, mut work: impl FnMut()) -> (f64, f64) {
    for _ in 0..per_batch.max(100) {
        work();
    }
    let mut samples: Vec<f64> = (0..batches)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..per_batch {
                work();
            }
            start.elapsed().as_nanos() as f64 / per_batch as f64
        })
        .collect();
    samples.sort_by(f64::total_cmp);
    (samples[samples.len() / 2], samples[samples.len() * 9 / 10])
}

/// The machine's load, for the record (shared machines distort every absolute figure).
pub fn load() -> String {
    std::fs::read_to_string("/proc/loadavg").map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" ")).unwrap_or_else(|_| "unknown".into())
}
