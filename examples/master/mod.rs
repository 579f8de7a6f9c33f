//! A small FMI 2.0 Co-Simulation master over the `fmi` crate, shared by `examples/master/s5_master.rs`
//! and `tests/rust_master.rs` (both include it with `#[path]`).
//!
//! - [`scenario`]: the scenario files `examples/scenarios/<family>.toml` (units in evaluation
//!   order, start values, connections, per-case and Jacobi overrides).
//! - [`cosim`]: loads the FMUs and runs the Gauss–Seidel loop of `examples/_scenario.py` call for
//!   call (so that both masters give the same numbers), or a Jacobi loop.
//! - [`s5`]: the chapter-5 record list, metrics and summary table of `examples/s5_line.py`.
//! - [`s6`]: the chapter-6 ones of `examples/s6_line.py`.
// Each includer uses only part of the module.
#![allow(dead_code)]

pub mod cosim;
pub mod s4;
pub mod s5;
pub mod s6;
pub mod scenario;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum MasterError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: {source}")]
    Toml { path: PathBuf, source: Box<toml::de::Error> },
    #[error("{path}: {source}")]
    Import { path: PathBuf, source: fmi::Error },
    #[error("{unit}: {call} failed: {source}")]
    Fmi { unit: String, call: String, source: fmi::fmi2::Fmi2Error },
    #[error("{0}")]
    Invalid(String),
}

pub type Result<T> = std::result::Result<T, MasterError>;

pub(crate) fn invalid<T>(message: impl Into<String>) -> Result<T> {
    Err(MasterError::Invalid(message.into()))
}

/// Recorded values at every communication point: `time` then one column per recorded variable.
#[derive(Debug, Clone)]
pub struct Trajectory {
    pub columns: Vec<String>,
    pub time: Vec<f64>,
    /// Row-major, `time.len()` rows of `columns.len()` values.
    pub values: Vec<f64>,
}

impl Trajectory {
    pub fn column(&self, name: &str) -> Result<Vec<f64>> {
        let j = self.columns.iter().position(|c| c == name).ok_or_else(|| MasterError::Invalid(format!("no recorded column {name}")))?;
        Ok(self.values.chunks_exact(self.columns.len()).map(|row| row[j]).collect())
    }

    /// The CSV of `_scenario.save_csv`: a `time,<columns>` header (the comma of a matrix
    /// element's name, `A[1,2]`, written as `;`), then numbers as C's `%.12e`.
    pub fn to_csv(&self) -> String {
        self.csv_with(format_e12)
    }

    /// The same table with every number in the shortest form that reads back to the same
    /// double: two runs agree to the bit exactly when these files are equal.
    pub fn to_exact_csv(&self) -> String {
        self.csv_with(|x| format!("{x:e}"))
    }

    fn csv_with(&self, format: impl Fn(f64) -> String) -> String {
        let mut out = String::with_capacity((self.columns.len() + 1) * 20 * (self.time.len() + 1));
        out.push_str("time");
        for c in &self.columns {
            out.push(',');
            out.push_str(&c.replace(',', ";"));
        }
        out.push('\n');
        for (t, row) in self.time.iter().zip(self.values.chunks_exact(self.columns.len().max(1))) {
            out.push_str(&format(*t));
            for x in row {
                out.push(',');
                out.push_str(&format(*x));
            }
            out.push('\n');
        }
        out
    }

    /// Writes [`Self::to_csv`] (or [`Self::to_exact_csv`]), creating the file's directory if needed.
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        write_file(path, &self.to_csv())
    }

    pub fn write_exact_csv(&self, path: &Path) -> Result<()> {
        write_file(path, &self.to_exact_csv())
    }
}

fn write_file(path: &Path, text: &str) -> Result<()> {
    let io = |source| MasterError::Io { path: path.to_path_buf(), source };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    std::fs::write(path, text).map_err(io)
}

/// `printf("%.12e", x)`.
pub fn format_e12(x: f64) -> String {
    format_c_exponent(x, 12)
}

/// `printf("%.<precision>e", x)`: Rust's `{:e}` writes the exponent without sign and padding
/// (`1e-3`), C and NumPy write a sign and at least two digits (`1e-03`).
pub fn format_c_exponent(x: f64, precision: usize) -> String {
    if x.is_nan() {
        return "nan".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    let rust = format!("{x:.precision$e}");
    let (mantissa, exponent) = rust.split_once('e').expect("{:e} always writes an exponent");
    let exponent: i32 = exponent.parse().expect("{:e} writes an integer exponent");
    let mut out = String::with_capacity(mantissa.len() + 5);
    out.push_str(mantissa);
    let sign = if exponent < 0 { '-' } else { '+' };
    let _ = write!(out, "e{sign}{:02}", exponent.abs());
    out
}
