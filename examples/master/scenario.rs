//! Scenario files: `examples/scenarios/<family>.toml`.
//!
//! ```toml
//! name = "S5-line"
//! stop_time = 6.0
//! step = 1e-3
//! connections = [["traj.xd", "ctrl.xd"], ["ctrl.tau", "plant.tau"]]   # source -> destination
//! [[component]]                 # in Gauss-Seidel evaluation order
//! name = "traj"
//! fmu = "CartesianTrajectory"   # model identifier: <dist>/<fmu>.fmu
//! start = { shape = 1, "line.end[1]" = 1.0 }
//! [case.hybrid]                 # start-value overrides per case, by component
//! ctrl = { mode = 1 }
//! [jacobi]                      # overrides only for Jacobi masters
//! ctrl = { input_delay_steps = 1 }
//! ```
//!
//! `connections` may also be written inside a `[[component]]` table (as a key after the last
//! component's `fmu`, which is where TOML puts it); both lists are used, the top-level one first.
//! The value types are checked against the FMU's model description by [`super::cosim`].
use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;
use toml::Table;

use super::{MasterError, Result, invalid};

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    pub stop_time: f64,
    pub step: f64,
    #[serde(default)]
    connections: Vec<[String; 2]>,
    pub component: Vec<Component>,
    /// Case name → component name → start values replacing or adding to the component's.
    #[serde(default)]
    pub case: BTreeMap<String, BTreeMap<String, Table>>,
    /// Component name → start values applied on top of the case for Jacobi masters.
    #[serde(default)]
    pub jacobi: BTreeMap<String, Table>,
    /// The cases fmu_build packages as SSP files (not used by this master).
    #[serde(default)]
    pub ssp: Option<Vec<String>>,
    /// The robot (its URDF name) whose build the scenario is for; none: the planar builds.
    #[serde(default)]
    pub robot: Option<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Component {
    pub name: String,
    pub fmu: String,
    /// Variable name → start value, in file order (it is the order of the set calls).
    #[serde(default)]
    pub start: Table,
    #[serde(default)]
    connections: Vec<[String; 2]>,
    /// Outputs that masters recording only connectors (SSP) should also record; this master
    /// records what it is asked to.
    #[serde(default)]
    pub record: Vec<String>,
}

/// `"unit.variable"` → (`unit`, `variable`); variable names may contain dots themselves.
pub fn split_endpoint(endpoint: &str) -> Result<(&str, &str)> {
    match endpoint.split_once('.') {
        Some((unit, var)) if !unit.is_empty() && !var.is_empty() => Ok((unit, var)),
        _ => invalid(format!("{endpoint:?} is not of the form \"unit.variable\"")),
    }
}

impl Scenario {
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| MasterError::Io { path: path.to_path_buf(), source })?;
        Self::from_toml(&text, path)
    }

    /// Parses and checks the scenario's own consistency; `origin` names it in error messages.
    pub fn from_toml(text: &str, origin: &Path) -> Result<Self> {
        let scenario: Scenario =
            toml::from_str(text).map_err(|source| MasterError::Toml { path: origin.to_path_buf(), source: Box::new(source) })?;
        scenario.check().map_err(|e| MasterError::Invalid(format!("{}: {e}", origin.display())))?;
        Ok(scenario)
    }

    fn check(&self) -> Result<()> {
        if !(self.step > 0.0 && self.step.is_finite()) {
            return invalid(format!("step = {} must be positive", self.step));
        }
        if !(self.stop_time > 0.0 && self.stop_time.is_finite()) {
            return invalid(format!("stop_time = {} must be positive", self.stop_time));
        }
        if self.component.is_empty() {
            return invalid("no [[component]]");
        }
        for (i, c) in self.component.iter().enumerate() {
            if c.name.is_empty() || c.name.contains('.') {
                return invalid(format!("component name {:?} must be non-empty and without '.'", c.name));
            }
            if self.component[..i].iter().any(|d| d.name == c.name) {
                return invalid(format!("two components named {:?}", c.name));
            }
        }
        for [from, to] in self.connections() {
            for endpoint in [from, to] {
                let (unit, _) = split_endpoint(endpoint)?;
                self.index_of(unit).ok_or_else(|| MasterError::Invalid(format!("connection {from} -> {to}: no component {unit:?}")))?;
            }
        }
        let overrides = self.case.iter().map(|(case, o)| (format!("[case.{case}]"), o)).chain([("[jacobi]".to_string(), &self.jacobi)]);
        for (table, by_component) in overrides {
            for unit in by_component.keys() {
                if self.index_of(unit).is_none() {
                    return invalid(format!("{table}: no component {unit:?}"));
                }
            }
        }
        Ok(())
    }

    pub fn index_of(&self, unit: &str) -> Option<usize> {
        self.component.iter().position(|c| c.name == unit)
    }

    /// Every connection (source, destination), the top-level list first.
    pub fn connections(&self) -> impl Iterator<Item = [&String; 2]> {
        self.connections.iter().chain(self.component.iter().flat_map(|c| c.connections.iter())).map(|[a, b]| [a, b])
    }

    pub fn case_names(&self) -> Vec<&str> {
        self.case.keys().map(String::as_str).collect()
    }

    pub fn check_case(&self, case: &str) -> Result<()> {
        if self.case.contains_key(case) {
            Ok(())
        } else {
            invalid(format!("scenario {} has no case {case:?}; its cases: {}", self.name, self.case_names().join(", ")))
        }
    }

    /// The component's start values with the case's overrides applied (a replaced value keeps
    /// its place, a new one is appended — as Python's `{**start, **case}`).
    pub fn start_values(&self, unit: &str, case: &str) -> Result<Table> {
        self.check_case(case)?;
        let index = self.index_of(unit).ok_or_else(|| MasterError::Invalid(format!("no component {unit:?}")))?;
        let mut start = self.component[index].start.clone();
        if let Some(extra) = self.case[case].get(unit) {
            for (k, v) in extra {
                start.insert(k.clone(), v.clone());
            }
        }
        Ok(start)
    }
}
