//! The variable table of a unit: the single source from which the FMI layer generates
//! `modelDescription.xml`, the get/set dispatch and the documentation page.
//!
//! A value reference is the variable's position in the table, so it cannot be written by hand
//! in two places: units keep the `u32` handed back by the builder.
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
}

/// One row of the table. Values of every kind are stored as `f64` (Boolean as 0/1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub kind: Kind,
    pub causality: Causality,
    pub variability: Variability,
    /// `None` leaves the attribute out (FMI's default for the combination applies).
    pub initial: Option<Initial>,
    pub unit: Option<&'static str>,
    pub display_unit: Option<&'static str>,
    pub start: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub description: String,
    /// For outputs: the inputs (value references) it depends on directly; empty = only on
    /// states (written as `dependencies=""`). `None`: unknown dependency (attribute left out).
    pub dependencies: Option<Vec<u32>>,
    /// For an Integer that is a choice: its items (the allowed values, their names for messages
    /// and documentation). The model description declares it as an Integer with the items'
    /// range; see `model_description_xml` for why not as an FMI Enumeration.
    pub enumeration: Option<Enumeration>,
}

/// An enumeration type (FMI TypeDefinitions/SimpleType/Enumeration).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Enumeration {
    pub name: String,
    pub description: String,
    pub items: Vec<EnumItem>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnumItem {
    pub name: String,
    pub value: i64,
    pub description: String,
}

impl Enumeration {
    /// A type from (item name, value, description) triples.
    pub fn new(name: &str, description: &str, items: &[(&str, i64, &str)]) -> Self {
        Enumeration {
            name: name.into(),
            description: description.into(),
            items: items.iter().map(|&(n, value, d)| EnumItem { name: n.into(), value, description: d.into() }).collect(),
        }
    }

    /// "1 = line, 2 = ellipse, …", for descriptions and messages.
    pub fn listing(&self) -> String {
        self.items.iter().map(|i| format!("{} = {}", i.value, i.name)).collect::<Vec<_>>().join(", ")
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub tolerance: f64,
    pub step_size: f64,
}

/// Free-form documentation used for the FMU's `documentation/index.html`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UnitDoc {
    /// One paragraph: what the unit is.
    pub summary: String,
    /// Equations as (thesis number or label, plain-text/Unicode formula, explanation).
    pub equations: Vec<(String, String, String)>,
    /// A short usage example (Python with fmpy).
    pub example: String,
}

/// Everything the FMI layer needs to know about a unit.
/// Serialize only: `Variable` holds `&'static str` units, so a spec cannot be deserialised
/// from borrowed data (it is always built in code; serialisation feeds the GUID).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelSpec {
    pub model_identifier: String,
    pub model_name: String,
    pub description: String,
    pub variables: Vec<Variable>,
    pub default_experiment: DefaultExperiment,
    /// (name, description) of the log categories the unit writes to.
    pub log_categories: Vec<(String, String)>,
    /// The parameter that fmi2SetupExperiment's tolerance sets, unless the master set it itself.
    pub tolerance_parameter: Option<u32>,
    pub doc: UnitDoc,
}

impl ModelSpec {
    pub fn variable(&self, value_reference: u32) -> Option<&Variable> {
        self.variables.get(value_reference as usize)
    }
    pub fn by_name(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }
    /// Start values of every variable, indexed by value reference (0 where there is none).
    pub fn start_values(&self) -> Values {
        Values(self.variables.iter().map(|v| v.start.unwrap_or(0.0)).collect())
    }
}

/// The current value of every variable, indexed by value reference.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Values(pub Vec<f64>);

impl Values {
    #[inline]
    pub fn get(&self, vr: u32) -> f64 {
        self.0[vr as usize]
    }
    #[inline]
    pub fn set(&mut self, vr: u32, value: f64) {
        self.0[vr as usize] = value;
    }
    #[inline]
    pub fn flag(&self, vr: u32) -> bool {
        self.0[vr as usize] != 0.0
    }
    /// Read a fixed-size array of values.
    #[inline]
    pub fn array<const N: usize>(&self, vrs: &[u32; N]) -> [f64; N] {
        std::array::from_fn(|i| self.get(vrs[i]))
    }
    #[inline]
    pub fn set_array<const N: usize>(&mut self, vrs: &[u32; N], values: &[f64; N]) {
        for i in 0..N {
            self.set(vrs[i], values[i]);
        }
    }
}

/// The log categories of a unit; `logEvents` only for units that have events.
pub fn standard_log_categories(has_events: bool) -> Vec<(String, String)> {
    let events = [("logEvents", "Events located inside a step: contact onset and separation")];
    [
        ("logStatusError", "Errors: invalid parameters, non-finite inputs, failed calls"),
        ("logStatusWarning", "Warnings: the call succeeded with a caveat (it returns fmi2Warning)"),
        ("logStatusDiscard", "Steps that could not be taken (fmi2DoStep returns fmi2Discard)"),
    ]
    .iter()
    .chain(events.iter().filter(|_| has_events))
    .chain(&[("logAll", "Every call into the FMU")])
    .map(|(n, d)| (n.to_string(), d.to_string()))
    .collect()
}

/// Builds a table; every `add_*` returns the new variable's value reference.
#[derive(Default)]
pub struct TableBuilder {
    variables: Vec<Variable>,
}

/// Returned by the builder to refine the row just added.
pub struct Row<'a> {
    variable: &'a mut Variable,
}

impl Row<'_> {
    pub fn vr(&self) -> u32 {
        self.variable.value_reference
    }
    pub fn min(self, min: f64) -> Self {
        self.variable.min = Some(min);
        self
    }
    pub fn max(self, max: f64) -> Self {
        self.variable.max = Some(max);
        self
    }
    pub fn display_unit(self, display_unit: &'static str) -> Self {
        self.variable.display_unit = Some(display_unit);
        self
    }
    pub fn variability(self, variability: Variability) -> Self {
        self.variable.variability = variability;
        self
    }
    /// The output depends directly on these inputs (direct feedthrough).
    pub fn depends_on(self, inputs: &[u32]) -> Self {
        self.variable.dependencies = Some(inputs.to_vec());
        self
    }
}

impl TableBuilder {
    pub fn new() -> Self {
        Self::default()
    }

    fn push(&mut self, mut variable: Variable) -> Row<'_> {
        assert!(
            !self.variables.iter().any(|v| v.name == variable.name),
            "duplicate variable name {}",
            variable.name
        );
        variable.value_reference = self.variables.len() as u32;
        self.variables.push(variable);
        Row { variable: self.variables.last_mut().expect("just pushed") }
    }

    fn row(name: String, kind: Kind, causality: Causality, variability: Variability) -> Variable {
        Variable {
            name,
            value_reference: 0,
            kind,
            causality,
            variability,
            initial: None,
            unit: None,
            display_unit: None,
            start: None,
            min: None,
            max: None,
            description: String::new(),
            dependencies: None,
            enumeration: None,
        }
    }

    /// A fixed Real parameter with a start value.
    pub fn parameter(&mut self, name: impl Into<String>, unit: Option<&'static str>, start: f64, description: impl Into<String>) -> Row<'_> {
        let mut v = Self::row(name.into(), Kind::Real, Causality::Parameter, Variability::Fixed);
        v.unit = unit;
        v.start = Some(start);
        v.initial = Some(Initial::Exact);
        v.description = description.into();
        self.push(v)
    }

    /// A fixed Integer parameter (enumerations are encoded as integers, documented in the description).
    pub fn integer_parameter(&mut self, name: impl Into<String>, start: i32, description: impl Into<String>) -> Row<'_> {
        let mut v = Self::row(name.into(), Kind::Integer, Causality::Parameter, Variability::Fixed);
        v.start = Some(start as f64);
        v.initial = Some(Initial::Exact);
        v.description = description.into();
        self.push(v)
    }

    /// A fixed enumeration parameter (an Integer whose values are the type's items); the
    /// description is followed by the list of items.
    pub fn enumeration_parameter(&mut self, name: impl Into<String>, enumeration: &Enumeration, start: i64, description: impl Into<String>) -> Row<'_> {
        assert!(enumeration.items.iter().any(|i| i.value == start), "start value {start} is not an item of {}", enumeration.name);
        let mut v = Self::row(name.into(), Kind::Integer, Causality::Parameter, Variability::Fixed);
        v.start = Some(start as f64);
        v.initial = Some(Initial::Exact);
        v.description = format!("{} ({})", description.into(), enumeration.listing());
        v.min = enumeration.items.iter().map(|i| i.value).min().map(|m| m as f64);
        v.max = enumeration.items.iter().map(|i| i.value).max().map(|m| m as f64);
        v.enumeration = Some(enumeration.clone());
        self.push(v)
    }

    /// A fixed Boolean parameter.
    pub fn boolean_parameter(&mut self, name: impl Into<String>, start: bool, description: impl Into<String>) -> Row<'_> {
        let mut v = Self::row(name.into(), Kind::Boolean, Causality::Parameter, Variability::Fixed);
        v.start = Some(if start { 1.0 } else { 0.0 });
        v.initial = Some(Initial::Exact);
        v.description = description.into();
        self.push(v)
    }

    /// A continuous Real input with a start value.
    pub fn input(&mut self, name: impl Into<String>, unit: Option<&'static str>, start: f64, description: impl Into<String>) -> Row<'_> {
        let mut v = Self::row(name.into(), Kind::Real, Causality::Input, Variability::Continuous);
        v.unit = unit;
        v.start = Some(start);
        v.description = description.into();
        self.push(v)
    }

    /// A continuous Real output; by default it depends on no input (`dependencies=""`).
    pub fn output(&mut self, name: impl Into<String>, unit: Option<&'static str>, description: impl Into<String>) -> Row<'_> {
        let mut v = Self::row(name.into(), Kind::Real, Causality::Output, Variability::Continuous);
        v.unit = unit;
        v.initial = Some(Initial::Calculated);
        v.description = description.into();
        v.dependencies = Some(Vec::new());
        self.push(v)
    }

    /// A Boolean output (a discrete state such as "in contact"); it depends on no input.
    pub fn boolean_output(&mut self, name: impl Into<String>, description: impl Into<String>) -> Row<'_> {
        let mut v = Self::row(name.into(), Kind::Boolean, Causality::Output, Variability::Discrete);
        v.initial = Some(Initial::Calculated);
        v.description = description.into();
        v.dependencies = Some(Vec::new());
        self.push(v)
    }

    /// Changes the start value of a row added earlier (for a shared block whose defaults do not
    /// suit one unit).
    pub fn set_start(&mut self, value_reference: u32, start: f64) {
        self.variables[value_reference as usize].start = Some(start);
    }

    pub fn finish(self) -> Vec<Variable> {
        self.variables
    }
}
