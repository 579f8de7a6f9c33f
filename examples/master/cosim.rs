//! The master loops. [`Method::GaussSeidel`] repeats `examples/_scenario.py` call for call:
//!
//! - initialization: for every unit in order instantiate, setupExperiment(t_0, t_end + h), set the
//!   start values one by one, enterInitializationMode; then in order: set the unit's forward
//!   inputs (sources earlier in the order), exitInitializationMode;
//! - at each communication point t_k: visit the units in order, each receiving its forward
//!   inputs; then set the feedback connections (source not earlier than the destination, e.g. the
//!   controller's torque into the plant); read the recorded variables; doStep(t_k, h) on every
//!   unit.
//!
//! Connections are grouped into one get/set block per (source, destination) pair, in order of
//! first appearance, and records into one get per unit — the blocks of `_scenario.py`, so that
//! both masters make the same calls in the same order and their results agree to the bit.
//!
//! [`Method::Jacobi`] initializes the same way, then at each point sets every input from the
//! outputs read after the previous step (after initialization at t_0), reads the records, steps
//! every unit and reads all connected outputs: every connection sees its source one step late
//! when the source's output depends on its inputs (the torque), otherwise at the current time.
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use fmi::fmi2::Fmi2Error;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::schema::{Causality, ScalarVariableElement};
use fmi::traits::FmiImport;
use toml::Value;

use super::scenario::{Scenario, split_endpoint};
use super::{MasterError, Result, Trajectory, invalid};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    GaussSeidel,
    Jacobi,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Enumeration,
    Boolean,
    String,
}

#[derive(Debug, Clone, Copy)]
pub struct Variable {
    pub value_reference: u32,
    pub kind: Kind,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum StartValue {
    Real(u32, f64),
    Integer(u32, i32),
    Boolean(u32, bool),
}

struct Unit {
    name: String,
    path: PathBuf,
    import: Fmi2Import,
    variables: HashMap<String, Variable>,
    start: Vec<StartValue>,
}

impl Unit {
    fn variable(&self, name: &str) -> Result<Variable> {
        self.variables.get(name).copied().ok_or_else(|| MasterError::Invalid(format!("{}: no variable named {name:?}", self.name)))
    }
}

/// One connection block: the Real outputs `from_refs` of unit `from` into the inputs `to_refs` of `to`.
#[derive(Clone)]
struct Link {
    from: usize,
    to: usize,
    from_refs: Vec<u32>,
    to_refs: Vec<u32>,
    values: Vec<f64>,
}

/// A scenario case with its FMUs loaded and every name resolved; [`Master::run`] simulates it.
pub struct Master {
    units: Vec<Unit>,
    links: Vec<Link>,
    method: Method,
    step: f64,
    /// The experiment's start time t_0 (fmi2SetupExperiment startTime); the run covers
    /// [t_0, t_0 + stop_time].
    start_time: f64,
    stop_time: f64,
    notes: Vec<String>,
}

/// Error context for a failed FMI call; builds its strings only when the call failed.
fn fmi_error<'a>(unit: &'a str, call: &'a str) -> impl FnOnce(Fmi2Error) -> MasterError + 'a {
    move |source| MasterError::Fmi { unit: unit.to_string(), call: call.to_string(), source }
}

fn start_value(unit: &str, name: &str, variable: Variable, value: &Value) -> Result<StartValue> {
    let vr = variable.value_reference;
    let mismatch = || MasterError::Invalid(format!("{unit}.{name}: {value} does not fit the FMU's {:?} variable", variable.kind));
    match (variable.kind, value) {
        (Kind::Real, Value::Float(x)) => Ok(StartValue::Real(vr, *x)),
        (Kind::Real, Value::Integer(i)) => Ok(StartValue::Real(vr, *i as f64)),
        (Kind::Integer | Kind::Enumeration, Value::Integer(i)) => Ok(StartValue::Integer(vr, i32::try_from(*i).map_err(|_| mismatch())?)),
        (Kind::Boolean, Value::Boolean(b)) => Ok(StartValue::Boolean(vr, *b)),
        _ => Err(mismatch()),
    }
}

impl Master {
    /// Loads `<dist>/<fmu>.fmu` for every component and resolves the start values of `case`
    /// (plus the `[jacobi]` overrides for a Jacobi master), the connections and their types.
    /// `step` and `stop_time` default to the scenario's.
    pub fn load(scenario: &Scenario, dist: &Path, case: &str, method: Method, step: Option<f64>, stop_time: Option<f64>) -> Result<Self> {
        scenario.check_case(case)?;
        let step = step.unwrap_or(scenario.step);
        let stop_time = stop_time.unwrap_or(scenario.stop_time);
        if !(step > 0.0 && step.is_finite() && stop_time > 0.0 && stop_time.is_finite()) {
            return invalid(format!("step {step} and stop time {stop_time} must be positive"));
        }
        let mut notes = Vec::new();
        let mut units = Vec::with_capacity(scenario.component.len());
        for component in &scenario.component {
            let path = dist.join(format!("{}.fmu", component.fmu));
            let import: Fmi2Import = fmi::import::from_path(&path).map_err(|source| MasterError::Import { path: path.clone(), source })?;
            let variables = import
                .model_description()
                .get_model_variables()
                .map(|v| {
                    let kind = match v.elem {
                        ScalarVariableElement::Real(_) => Kind::Real,
                        ScalarVariableElement::Integer(_) => Kind::Integer,
                        ScalarVariableElement::Enumeration => Kind::Enumeration,
                        ScalarVariableElement::Boolean(_) => Kind::Boolean,
                        ScalarVariableElement::String => Kind::String,
                    };
                    (v.name.clone(), Variable { value_reference: v.value_reference, kind })
                })
                .collect();
            let mut unit = Unit { name: component.name.clone(), path, import, variables, start: Vec::new() };
            for (name, value) in &scenario.start_values(&component.name, case)? {
                let variable = unit.variable(name)?;
                unit.start.push(start_value(&unit.name, name, variable, value)?);
            }
            if method == Method::Jacobi {
                for (name, value) in scenario.jacobi.get(&component.name).into_iter().flatten() {
                    // The overrides may name parameters that only newer FMUs have.
                    let Ok(variable) = unit.variable(name) else {
                        notes.push(format!("[jacobi] {}.{name} = {value} skipped: {} has no such variable", unit.name, component.fmu));
                        continue;
                    };
                    let value = start_value(&unit.name, name, variable, value)?;
                    match unit.start.iter_mut().find(|s| start_reference(s) == variable.value_reference) {
                        Some(existing) => *existing = value,
                        None => unit.start.push(value),
                    }
                }
            }
            units.push(unit);
        }
        let links = resolve_links(scenario, &units)?;
        Ok(Self { units, links, method, step, start_time: 0.0, stop_time, notes })
    }

    /// The same experiment started at `start_time` instead of 0: every unit counts its time
    /// from there, so the run is the one from 0, shifted.
    pub fn starting_at(mut self, start_time: f64) -> Result<Self> {
        if !start_time.is_finite() {
            return invalid(format!("start time {start_time} must be finite"));
        }
        self.start_time = start_time;
        Ok(self)
    }

    pub fn start_time(&self) -> f64 {
        self.start_time
    }

    /// Messages about overrides that were skipped.
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    pub fn step(&self) -> f64 {
        self.step
    }

    pub fn stop_time(&self) -> f64 {
        self.stop_time
    }

    /// The start values this master sets on unit `name` (value reference, value; Integers and
    /// Booleans as Reals, 1 for true), as resolved from the scenario case.
    pub fn start_values(&self, name: &str) -> Option<Vec<(u32, f64)>> {
        let unit = &self.units[self.unit_index(name)?];
        Some(
            unit.start
                .iter()
                .map(|value| match *value {
                    StartValue::Real(vr, x) => (vr, x),
                    StartValue::Integer(vr, i) => (vr, f64::from(i)),
                    StartValue::Boolean(vr, b) => (vr, f64::from(u8::from(b))),
                })
                .collect(),
        )
    }

    /// Every Real output of every unit, as `unit.name`: units in evaluation order, each unit's
    /// in its model description's order.
    pub fn outputs(&self) -> Vec<String> {
        self.units
            .iter()
            .flat_map(|u| {
                u.import
                    .model_description()
                    .get_model_variables()
                    .filter(|v| v.causality == Causality::Output && matches!(v.elem, ScalarVariableElement::Real(_)))
                    .map(move |v| format!("{}.{}", u.name, v.name))
            })
            .collect()
    }

    pub fn has_variable(&self, unit: &str, name: &str) -> bool {
        self.units.iter().any(|u| u.name == unit && u.variables.contains_key(name))
    }

    /// Number of elements `name[1]`, `name[2]`, … the unit has.
    pub fn array_len(&self, unit: &str, name: &str) -> usize {
        (1..).take_while(|i| self.has_variable(unit, &format!("{name}[{i}]"))).count()
    }

    /// Runs from the start time for the stop time's length and records the Real variables
    /// `record` (`unit.var`, a whole array `unit.var` standing for `unit.var[1..]`) after the
    /// inputs of each point were set.
    pub fn run(&self, record: &[String]) -> Result<Trajectory> {
        let h = self.step;
        let start_time = self.start_time;
        let n_steps = (self.stop_time / h).round() as usize;
        let (columns, reads) = self.resolve_records(record)?;
        let mut links = self.links.clone();
        let forward: Vec<Vec<usize>> =
            (0..self.units.len()).map(|k| (0..links.len()).filter(|&l| links[l].to == k && links[l].from < k).collect()).collect();
        let feedback: Vec<usize> = (0..links.len()).filter(|&l| links[l].from >= links[l].to).collect();

        let mut instances: Vec<InstanceCS> = Vec::with_capacity(self.units.len());
        for unit in &self.units {
            let mut instance = unit
                .import
                .instantiate_cs(&unit.name, false, false)
                .map_err(|source| MasterError::Import { path: unit.path.clone(), source })?;
            let name = unit.name.as_str();
            instance
                .setup_experiment(None, start_time, Some(start_time + self.stop_time + h))
                .map_err(fmi_error(name, "fmi2SetupExperiment"))?;
            for value in &unit.start {
                match *value {
                    StartValue::Real(vr, x) => instance.set_real(&[vr], &[x]).map(drop),
                    StartValue::Integer(vr, i) => instance.set_integer(&[vr], &[i]).map(drop),
                    StartValue::Boolean(vr, b) => instance.set_boolean(&[vr], &[b as i32]).map(drop),
                }
                .map_err(fmi_error(name, &format!("setting start value {value:?}")))?;
            }
            instance.enter_initialization_mode().map_err(fmi_error(name, "fmi2EnterInitializationMode"))?;
            instances.push(instance);
        }
        for k in 0..self.units.len() {
            for &l in &forward[k] {
                transfer(&mut instances, &self.units, &mut links[l])?;
            }
            instances[k].exit_initialization_mode().map_err(fmi_error(&self.units[k].name, "fmi2ExitInitializationMode"))?;
        }
        if self.method == Method::Jacobi {
            for link in &mut links {
                read_source(&mut instances, &self.units, link)?;
            }
        }

        let width = columns.len();
        let mut values = vec![0.0; (n_steps + 1) * width];
        let mut buffers: Vec<Vec<f64>> = reads.iter().map(|(_, refs, _)| vec![0.0; refs.len()]).collect();
        for i in 0..=n_steps {
            let t = start_time + i as f64 * h;
            match self.method {
                Method::GaussSeidel => {
                    // Units in order, each after its forward inputs: forward[k] lists unit k's.
                    for &l in forward.iter().flatten() {
                        transfer(&mut instances, &self.units, &mut links[l])?;
                    }
                    for &l in &feedback {
                        transfer(&mut instances, &self.units, &mut links[l])?;
                    }
                }
                Method::Jacobi => {
                    for link in &links {
                        write_destination(&mut instances, &self.units, link)?;
                    }
                }
            }
            let row = &mut values[i * width..(i + 1) * width];
            for ((unit, refs, positions), buffer) in reads.iter().zip(&mut buffers) {
                instances[*unit].get_real(refs, buffer).map_err(fmi_error(&self.units[*unit].name, "fmi2GetReal (records)"))?;
                for (x, &j) in buffer.iter().zip(positions) {
                    row[j] = *x;
                }
            }
            if i == n_steps {
                break;
            }
            for (instance, unit) in instances.iter_mut().zip(&self.units) {
                // As _scenario.py: anything but fmi2OK stops the run.
                match instance.do_step(t, h, true) {
                    Ok(fmi::fmi2::Fmi2Res::OK) => {}
                    Ok(other) => return invalid(format!("{}: fmi2DoStep({t}, {h}) returned {other:?}", unit.name)),
                    Err(source) => return Err(MasterError::Fmi { unit: unit.name.clone(), call: format!("fmi2DoStep({t}, {h})"), source }),
                }
            }
            if self.method == Method::Jacobi {
                for link in &mut links {
                    read_source(&mut instances, &self.units, link)?;
                }
            }
        }
        for (instance, unit) in instances.iter_mut().zip(&self.units) {
            instance.terminate().map_err(fmi_error(&unit.name, "fmi2Terminate"))?;
        }
        let time = (0..=n_steps).map(|i| start_time + h * i as f64).collect();
        Ok(Trajectory { columns, time, values })
    }

    /// Column names in the order asked, and one read per unit (in order of first appearance):
    /// (unit, value references, column of each).
    #[allow(clippy::type_complexity)]
    fn resolve_records(&self, record: &[String]) -> Result<(Vec<String>, Vec<(usize, Vec<u32>, Vec<usize>)>)> {
        let mut columns = Vec::new();
        let mut reads: Vec<(usize, Vec<u32>, Vec<usize>)> = Vec::new();
        for name in record {
            let (unit_name, var) = split_endpoint(name)?;
            let k = self.unit_index(unit_name).ok_or_else(|| MasterError::Invalid(format!("record {name}: no unit {unit_name:?}")))?;
            let unit = &self.units[k];
            let elements: Vec<String> = if unit.variables.contains_key(var) {
                vec![var.to_string()]
            } else {
                (1..).map(|i| format!("{var}[{i}]")).take_while(|e| unit.variables.contains_key(e)).collect()
            };
            if elements.is_empty() {
                return invalid(format!("record {name}: {unit_name} has no variable {var:?} nor {var}[1]"));
            }
            let read = match reads.iter().position(|(u, _, _)| *u == k) {
                Some(p) => p,
                None => {
                    reads.push((k, Vec::new(), Vec::new()));
                    reads.len() - 1
                }
            };
            for element in elements {
                let variable = unit.variable(&element)?;
                if variable.kind != Kind::Real {
                    return invalid(format!("record {unit_name}.{element}: only Real variables are recorded, it is {:?}", variable.kind));
                }
                reads[read].1.push(variable.value_reference);
                reads[read].2.push(columns.len());
                columns.push(format!("{unit_name}.{element}"));
            }
        }
        Ok((columns, reads))
    }

    fn unit_index(&self, name: &str) -> Option<usize> {
        self.units.iter().position(|u| u.name == name)
    }
}

fn start_reference(value: &StartValue) -> u32 {
    match *value {
        StartValue::Real(vr, _) | StartValue::Integer(vr, _) | StartValue::Boolean(vr, _) => vr,
    }
}

fn read_source(instances: &mut [InstanceCS], units: &[Unit], link: &mut Link) -> Result<()> {
    instances[link.from].get_real(&link.from_refs, &mut link.values).map_err(fmi_error(&units[link.from].name, "fmi2GetReal"))?;
    Ok(())
}

fn write_destination(instances: &mut [InstanceCS], units: &[Unit], link: &Link) -> Result<()> {
    instances[link.to].set_real(&link.to_refs, &link.values).map_err(fmi_error(&units[link.to].name, "fmi2SetReal"))?;
    Ok(())
}

fn transfer(instances: &mut [InstanceCS], units: &[Unit], link: &mut Link) -> Result<()> {
    read_source(instances, units, link)?;
    write_destination(instances, units, link)
}

/// Expands every connection to Real element pairs and groups them by (source, destination) unit
/// pair in order of first appearance. A name that is a variable of both ends connects directly;
/// otherwise `name[i]` connects for every i = 1, 2, … both ends have.
fn resolve_links(scenario: &Scenario, units: &[Unit]) -> Result<Vec<Link>> {
    let mut links: Vec<Link> = Vec::new();
    for [from, to] in scenario.connections() {
        let context = |message: String| MasterError::Invalid(format!("connection {from} -> {to}: {message}"));
        let (from_unit, from_var) = split_endpoint(from)?;
        let (to_unit, to_var) = split_endpoint(to)?;
        let (f, t) = (scenario.index_of(from_unit).expect("checked by Scenario"), scenario.index_of(to_unit).expect("checked by Scenario"));
        let (source, destination) = (&units[f], &units[t]);
        let pairs: Vec<(String, String)> = if source.variables.contains_key(from_var) && destination.variables.contains_key(to_var) {
            vec![(from_var.to_string(), to_var.to_string())]
        } else {
            (1..)
                .map(|i| (format!("{from_var}[{i}]"), format!("{to_var}[{i}]")))
                .take_while(|(a, b)| source.variables.contains_key(a) && destination.variables.contains_key(b))
                .collect()
        };
        if pairs.is_empty() {
            return Err(context(format!(
                "neither a variable of both {from_unit} and {to_unit} nor an array with element [1] in both"
            )));
        }
        let link = match links.iter().position(|l| l.from == f && l.to == t) {
            Some(p) => p,
            None => {
                links.push(Link { from: f, to: t, from_refs: Vec::new(), to_refs: Vec::new(), values: Vec::new() });
                links.len() - 1
            }
        };
        for (a, b) in pairs {
            let (va, vb) = (source.variable(&a)?, destination.variable(&b)?);
            if va.kind != Kind::Real || vb.kind != Kind::Real {
                return Err(context(format!("{a} is {:?} and {b} is {:?}; only Real variables are connected", va.kind, vb.kind)));
            }
            links[link].from_refs.push(va.value_reference);
            links[link].to_refs.push(vb.value_reference);
            links[link].values.push(0.0);
        }
    }
    Ok(links)
}
