//! SSP 1.0 packages of the scenarios in `examples/scenarios/<slug>.toml`, one per case:
//! `<out>/ssp/<slug>_<case>.ssp`, for masters that load SSP (libcosim, fmpy's SSP runner).
//!
//! Layout of each package (a zip, fixed timestamps):
//!
//! ```text
//! SystemStructure.ssd        System with one Component per [[component]], its Connectors
//!                            (connected inputs/outputs and `record` outputs, typed as in the FMU's
//!                            modelDescription.xml), the Connections, and a DefaultExperiment
//!                            (start 0, stop = stop_time; the step in an OSP FixedStepAlgorithm
//!                            annotation, which libcosim reads)
//! resources/<Model>.fmu      the FMUs just built, byte for byte
//! resources/<component>.ssv  that component's start values (file, then case, then [jacobi]),
//!                            bound by a component-level ParameterBinding with names relative to
//!                            the component: libcosim reads bindings only there and only so
//! ```
//!
//! Model descriptions are read back from the packed FMUs, so the connectors and parameter types
//! are those a master sees, whatever the unit tables look like.
use std::collections::HashMap;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use indexmap::IndexMap;
use quick_xml::events::{BytesDecl, Event};
use quick_xml::{Writer, XmlVersion};
use serde::Deserialize;
use zip::write::SimpleFileOptions;

const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
const NS_OSP: &str = "http://opensimulationplatform.com/SSP/OSPAnnotations";
/// The annotation type libcosim looks for under DefaultExperiment.
const OSP_ANNOTATION: &str = "com.opensimulationplatform";
const GENERATION_TOOL: &str = concat!("flexarm fmu_build ", env!("CARGO_PKG_VERSION"));

/// Start values by variable name, in file order.
type Values = toml::Table;
/// Per-component overrides: component name → values.
type Overrides = IndexMap<String, Values>;

/// One scenario file (format: examples/scenarios/README.md).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    pub stop_time: f64,
    pub step: f64,
    pub connections: Vec<(String, String)>,
    pub component: Vec<Component>,
    #[serde(default)]
    pub case: IndexMap<String, Overrides>,
    #[serde(default)]
    pub jacobi: Overrides,
    /// The cases packaged as SSP files (default: every case).
    #[serde(default)]
    pub ssp: Option<Vec<String>>,
    /// The robot (its URDF name) whose `--urdf` build the scenario is packaged with; none: the
    /// planar builds.
    #[serde(default)]
    pub robot: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Component {
    pub name: String,
    /// Model identifier: the FMU is `<dist>/<fmu>.fmu`.
    pub fmu: String,
    #[serde(default)]
    pub start: Values,
    /// Outputs to expose as connectors even if unconnected (whole arrays or scalars).
    #[serde(default)]
    pub record: Vec<String>,
}

impl Scenario {
    pub fn from_file(path: &Path) -> Result<Scenario, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let scenario: Scenario = toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        scenario.check().map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(scenario)
    }

    fn check(&self) -> Result<(), String> {
        if !(self.stop_time.is_finite() && self.stop_time > 0.0) {
            return Err(format!("stop_time = {}: must be a positive number", self.stop_time));
        }
        if !(self.step.is_finite() && self.step > 0.0 && self.step <= self.stop_time) {
            return Err(format!("step = {}: must be positive and at most stop_time", self.step));
        }
        let mut seen = Vec::new();
        for c in &self.component {
            if seen.contains(&c.name.as_str()) {
                return Err(format!("two components named {:?}", c.name));
            }
            seen.push(c.name.as_str());
        }
        let tables = self.case.iter().map(|(name, o)| (format!("[case.{name}]"), o));
        for (table, overrides) in tables.chain(std::iter::once(("[jacobi]".to_string(), &self.jacobi))) {
            if let Some(unknown) = overrides.keys().find(|k| !seen.contains(&k.as_str())) {
                return Err(format!("{table}: no component named {unknown:?}"));
            }
        }
        if self.case.is_empty() {
            return Err("no [case.<name>] table: an SSP file is written per case".into());
        }
        if let Some(unknown) = self.ssp.iter().flatten().find(|c| !self.case.contains_key(c.as_str())) {
            return Err(format!("ssp = [..., {unknown:?}]: no such case"));
        }
        // Case names go into file names, component names into dotted variable paths.
        let plain = |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        if let Some(bad) = self.case.keys().map(String::as_str).chain(seen.iter().copied()).find(|s| !plain(s)) {
            return Err(format!("{bad:?}: case and component names take letters, digits, '_' and '-' only"));
        }
        Ok(())
    }
}

/// What a master sees of one FMU variable.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelVariable {
    pub name: String,
    pub causality: String,
    /// The type element of the ScalarVariable: Real, Integer, Boolean, String or Enumeration.
    pub kind: String,
}

/// The variables of a modelDescription.xml, in file (value-reference) order.
pub struct ModelDescription {
    pub variables: Vec<ModelVariable>,
    index: HashMap<String, usize>,
}

impl ModelDescription {
    pub fn parse(xml: &str) -> Result<ModelDescription, String> {
        let mut reader = quick_xml::Reader::from_str(xml);
        let mut variables = Vec::new();
        let mut current: Option<(String, String)> = None;
        loop {
            let event = reader.read_event().map_err(|e| format!("modelDescription.xml: {e}"))?;
            match event {
                Event::Start(ref e) | Event::Empty(ref e) => {
                    let tag = e.name();
                    let tag: &str = tag.as_ref();
                    if tag == "ScalarVariable" {
                        let mut name = None;
                        let mut causality = "local".to_string();
                        for attribute in e.attributes() {
                            let attribute = attribute.map_err(|e| format!("modelDescription.xml: {e}"))?;
                            let value = attribute
                                .normalized_value(XmlVersion::Explicit1_0)
                                .map_err(|e| format!("modelDescription.xml: {e}"))?;
                            match attribute.key.as_ref() {
                                "name" => name = Some(value.into_owned()),
                                "causality" => causality = value.into_owned(),
                                _ => {}
                            }
                        }
                        let name = name.ok_or("modelDescription.xml: a ScalarVariable without a name")?;
                        current = Some((name, causality));
                    } else if let Some((name, causality)) = current.take() {
                        variables.push(ModelVariable { name, causality, kind: tag.to_string() });
                    }
                }
                Event::End(ref e) if e.name().as_ref() == "ScalarVariable" => {
                    if let Some((name, _)) = current.take() {
                        return Err(format!("modelDescription.xml: variable {name:?} has no type element"));
                    }
                }
                Event::Eof => break,
                _ => {}
            }
        }
        let index = variables.iter().enumerate().map(|(i, v)| (v.name.clone(), i)).collect();
        Ok(ModelDescription { variables, index })
    }

    pub fn get(&self, name: &str) -> Option<&ModelVariable> {
        self.index.get(name).map(|&i| &self.variables[i])
    }

    /// How many of base[1], base[2], … exist (contiguous from 1).
    fn array_len(&self, base: &str) -> usize {
        (1..).take_while(|i| self.index.contains_key(&format!("{base}[{i}]"))).count()
    }
}

/// A packed FMU: its bytes and what its model description declares.
pub struct Fmu {
    pub bytes: Vec<u8>,
    pub description: ModelDescription,
}

impl Fmu {
    pub fn read(path: &Path) -> Result<Fmu, String> {
        let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let mut archive =
            zip::ZipArchive::new(std::io::Cursor::new(&bytes)).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut xml = String::new();
        archive
            .by_name("modelDescription.xml")
            .map_err(|e| format!("{}: modelDescription.xml: {e}", path.display()))?
            .read_to_string(&mut xml)
            .map_err(|e| format!("{}: modelDescription.xml: {e}", path.display()))?;
        let description = ModelDescription::parse(&xml).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(Fmu { bytes, description })
    }
}

/// One scalar connection: (start component, its output) → (end component, its input).
#[derive(Clone, Debug, PartialEq)]
pub struct Connection {
    pub start: (String, String),
    pub end: (String, String),
}

fn split_endpoint(endpoint: &str) -> Result<(&str, &str), String> {
    endpoint.split_once('.').ok_or_else(|| format!("connection endpoint {endpoint:?}: expected <component>.<variable>"))
}

/// The scenario's connections with whole arrays expanded element-wise over the indices both FMUs
/// have; scalars connect directly.
pub fn expand_connections(
    scenario: &Scenario,
    descriptions: &HashMap<&str, &ModelDescription>,
) -> Result<Vec<Connection>, String> {
    let mut out = Vec::new();
    for (start, end) in &scenario.connections {
        let (su, sv) = split_endpoint(start)?;
        let (du, dv) = split_endpoint(end)?;
        let lookup = |unit: &str| {
            descriptions.get(unit).copied().ok_or_else(|| format!("connection {start} -> {end}: no component {unit:?}"))
        };
        let (source, target) = (lookup(su)?, lookup(du)?);
        let pair = |s: String, d: String| Connection { start: (su.to_string(), s), end: (du.to_string(), d) };
        if source.get(sv).is_some() && target.get(dv).is_some() {
            out.push(pair(sv.to_string(), dv.to_string()));
            continue;
        }
        let n = source.array_len(sv).min(target.array_len(dv));
        if n == 0 {
            return Err(format!("connection {start} -> {end}: neither two scalars nor two arrays of these FMUs"));
        }
        out.extend((1..=n).map(|i| pair(format!("{sv}[{i}]"), format!("{dv}[{i}]"))));
    }
    for c in &out {
        for ((unit, name), wanted) in [(&c.start, "output"), (&c.end, "input")] {
            let causality = &descriptions[unit.as_str()].get(name).expect("expanded from the description").causality;
            if causality != wanted {
                return Err(format!(
                    "connection {}.{} -> {}.{}: {unit}.{name} is {causality}, not {wanted}",
                    c.start.0, c.start.1, c.end.0, c.end.1
                ));
            }
        }
    }
    Ok(out)
}

/// A parameter value as written into an .ssv file.
#[derive(Clone, Debug, PartialEq)]
pub enum ParameterValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl ParameterValue {
    /// The TOML value as the type the FMU declares for `variable`.
    fn convert(variable: &ModelVariable, value: &toml::Value) -> Result<ParameterValue, String> {
        let wrong = || format!("{} is {} in the model description; {value} does not fit", variable.name, variable.kind);
        Ok(match (variable.kind.as_str(), value) {
            ("Real", toml::Value::Float(x)) if x.is_finite() => ParameterValue::Real(*x),
            ("Real", toml::Value::Integer(i)) => ParameterValue::Real(*i as f64),
            // Enumerations are set with fmi2SetInteger: their value is the item's integer.
            ("Integer" | "Enumeration", toml::Value::Integer(i)) => {
                ParameterValue::Integer(i32::try_from(*i).map_err(|_| wrong())?)
            }
            ("Boolean", toml::Value::Boolean(b)) => ParameterValue::Boolean(*b),
            ("String", toml::Value::String(s)) => ParameterValue::String(s.clone()),
            _ => return Err(wrong()),
        })
    }

    /// The ssv element and its `value` attribute. xs:double takes Rust's shortest round-trip
    /// form (`{:?}`: "0.001", "1e-11"), so values are exact.
    fn element(&self) -> (&'static str, String) {
        match self {
            ParameterValue::Real(x) => ("ssv:Real", format!("{x:?}")),
            // ssv:Integer also for Enumeration variables: libcosim aborts on ssv:Enumeration.
            ParameterValue::Integer(i) => ("ssv:Integer", i.to_string()),
            ParameterValue::Boolean(b) => ("ssv:Boolean", b.to_string()),
            ParameterValue::String(s) => ("ssv:String", s.clone()),
        }
    }
}

/// One start value of a component, and where in the scenario file it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    pub name: String,
    pub value: ParameterValue,
    /// "[[component]] start", "[case.<name>]" or "[jacobi]"
    pub origin: String,
}

const JACOBI: &str = "[jacobi]";

/// The start values of `component` for `case`: the component's own, then the case's overrides,
/// then the [jacobi] ones. A name the FMU lacks is an error, except in [jacobi] (returned in
/// `skipped`): those overrides name parameters that older builds of the FMUs do not have.
pub fn parameters(
    scenario: &Scenario,
    component: &Component,
    case: &str,
    description: &ModelDescription,
) -> Result<(Vec<Parameter>, Vec<String>), String> {
    let layers = [
        ("[[component]] start".to_string(), Some(&component.start)),
        (format!("[case.{case}]"), scenario.case.get(case).and_then(|o| o.get(&component.name))),
        (JACOBI.to_string(), scenario.jacobi.get(&component.name)),
    ];
    let mut out: Vec<Parameter> = Vec::new();
    let mut skipped = Vec::new();
    for (origin, values) in layers {
        for (name, value) in values.into_iter().flatten() {
            let Some(variable) = description.get(name) else {
                if origin == JACOBI {
                    skipped.push(name.clone());
                    continue;
                }
                return Err(format!("{origin}: {} has no variable {name:?}", component.fmu));
            };
            if !matches!(variable.causality.as_str(), "parameter" | "input") {
                return Err(format!(
                    "{origin}: {}.{name} is {}, which has no start value to set",
                    component.name, variable.causality
                ));
            }
            let value =
                ParameterValue::convert(variable, value).map_err(|e| format!("{origin}: {}.{e}", component.name))?;
            let parameter = Parameter { name: name.clone(), value, origin: origin.clone() };
            match out.iter_mut().find(|p| p.name == *name) {
                Some(existing) => *existing = parameter,
                None => out.push(parameter),
            }
        }
    }
    Ok((out, skipped))
}

type XmlResult = std::io::Result<()>;

fn xml_writer() -> Result<Writer<Vec<u8>>, String> {
    let mut writer = Writer::new_with_indent(Vec::new(), b' ', 2);
    writer.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None))).map_err(|e| e.to_string())?;
    Ok(writer)
}

/// The .ssv file of one component.
pub fn parameter_set_xml(set_name: &str, parameters: &[Parameter]) -> Result<Vec<u8>, String> {
    let mut writer = xml_writer()?;
    writer
        .create_element("ssv:ParameterSet")
        .with_attributes([
            ("xmlns:ssv", NS_SSV),
            ("version", "1.0"),
            ("name", set_name),
            ("generationTool", GENERATION_TOOL),
        ])
        .write_inner_content(|w| {
            w.create_element("ssv:Parameters").write_inner_content(|w| {
                for p in parameters {
                    let (element, value) = p.value.element();
                    let description = format!("scenario file: {}", p.origin);
                    w.create_element("ssv:Parameter")
                        .with_attributes([("name", p.name.as_str()), ("description", description.as_str())])
                        .write_inner_content(|w| {
                            w.create_element(element).with_attribute(("value", value.as_str())).write_empty()?;
                            Ok(())
                        })?;
                }
                Ok(())
            })?;
            Ok(())
        })
        .map_err(|e| e.to_string())?;
    Ok(writer.into_inner())
}

/// Everything one SystemStructure.ssd describes.
pub struct SystemStructure<'a> {
    pub title: String,
    pub system_name: String,
    pub stop_time: f64,
    pub step: f64,
    pub components: Vec<SsdComponent<'a>>,
    pub connections: &'a [Connection],
}

pub struct SsdComponent<'a> {
    pub name: &'a str,
    /// Model identifier: the FMU is resources/<fmu>.fmu.
    pub fmu: &'a str,
    pub connectors: Vec<&'a ModelVariable>,
    /// The .ssv file of its start values, if it has any.
    pub parameter_file: Option<String>,
}

fn connector_type(variable: &ModelVariable) -> Result<&'static str, String> {
    match variable.kind.as_str() {
        "Real" => Ok("ssc:Real"),
        "Integer" => Ok("ssc:Integer"),
        "Boolean" => Ok("ssc:Boolean"),
        "String" => Ok("ssc:String"),
        // ssc:Enumeration would need an ssd:Enumerations table, and libcosim aborts on it.
        other => Err(format!("connector {}: {other} connectors are not supported", variable.name)),
    }
}

type XmlWriter = Writer<Vec<u8>>;

pub fn system_structure_xml(ssd: &SystemStructure) -> Result<Vec<u8>, String> {
    // Checked before writing: the writer's closures can only fail with I/O errors.
    let types = ssd
        .components
        .iter()
        .map(|c| c.connectors.iter().map(|v| connector_type(v)).collect::<Result<Vec<_>, _>>())
        .collect::<Result<Vec<_>, _>>()?;
    let mut writer = xml_writer()?;
    writer
        .create_element("ssd:SystemStructureDescription")
        // Every namespace on the root: libcosim's parser matches prefixed tag names literally
        // and would take an xmlns attribute on an inner element for a child.
        .with_attributes([
            ("xmlns:ssd", NS_SSD),
            ("xmlns:ssc", NS_SSC),
            ("xmlns:osp", NS_OSP),
            ("version", "1.0"),
            ("name", ssd.title.as_str()),
            ("generationTool", GENERATION_TOOL),
        ])
        .write_inner_content(|w| {
            w.create_element("ssd:System").with_attribute(("name", ssd.system_name.as_str())).write_inner_content(
                |w| {
                    w.create_element("ssd:Elements").write_inner_content(|w| {
                        for (component, types) in ssd.components.iter().zip(&types) {
                            write_component(w, component, types)?;
                        }
                        Ok(())
                    })?;
                    w.create_element("ssd:Connections").write_inner_content(|w| {
                        for c in ssd.connections {
                            w.create_element("ssd:Connection")
                                .with_attributes([
                                    ("startElement", c.start.0.as_str()),
                                    ("startConnector", c.start.1.as_str()),
                                    ("endElement", c.end.0.as_str()),
                                    ("endConnector", c.end.1.as_str()),
                                ])
                                .write_empty()?;
                        }
                        Ok(())
                    })?;
                    Ok(())
                },
            )?;
            write_default_experiment(w, ssd.stop_time, ssd.step)
        })
        .map_err(|e| e.to_string())?;
    Ok(writer.into_inner())
}

fn write_component(w: &mut XmlWriter, component: &SsdComponent, types: &[&str]) -> XmlResult {
    let source = format!("resources/{}.fmu", component.fmu);
    w.create_element("ssd:Component")
        .with_attributes([
            ("name", component.name),
            ("type", "application/x-fmu-sharedlibrary"),
            ("source", source.as_str()),
        ])
        .write_inner_content(|w| {
            w.create_element("ssd:Connectors").write_inner_content(|w| {
                for (v, type_element) in component.connectors.iter().zip(types) {
                    w.create_element("ssd:Connector")
                        .with_attributes([("name", v.name.as_str()), ("kind", v.causality.as_str())])
                        .write_inner_content(|w| {
                            w.create_element(*type_element).write_empty()?;
                            Ok(())
                        })?;
                }
                Ok(())
            })?;
            if let Some(ssv) = &component.parameter_file {
                w.create_element("ssd:ParameterBindings").write_inner_content(|w| {
                    w.create_element("ssd:ParameterBinding").with_attribute(("source", ssv.as_str())).write_empty()?;
                    Ok(())
                })?;
            }
            Ok(())
        })?;
    Ok(())
}

/// SSP 1.0 has no step in DefaultExperiment: the communication step goes into OSP's annotation,
/// which libcosim uses when it is given none; other masters take it as an argument.
fn write_default_experiment(w: &mut XmlWriter, stop_time: f64, step: f64) -> XmlResult {
    let (stop_time, step) = (format!("{stop_time:?}"), format!("{step:?}"));
    w.create_element("ssd:DefaultExperiment")
        .with_attributes([("startTime", "0.0"), ("stopTime", stop_time.as_str())])
        .write_inner_content(|w| {
            w.create_element("ssd:Annotations").write_inner_content(|w| {
                w.create_element("ssc:Annotation").with_attribute(("type", OSP_ANNOTATION)).write_inner_content(
                    |w| {
                        w.create_element("osp:Algorithm").write_inner_content(|w| {
                            w.create_element("osp:FixedStepAlgorithm")
                                .with_attribute(("baseStepSize", step.as_str()))
                                .write_empty()?;
                            Ok(())
                        })?;
                        Ok(())
                    },
                )?;
                Ok(())
            })?;
            Ok(())
        })?;
    Ok(())
}

/// The connectors of `component`: its ends of connections and its `record` outputs, in the
/// model description's order.
fn connectors<'a>(
    component: &Component,
    description: &'a ModelDescription,
    connections: &[Connection],
) -> Result<Vec<&'a ModelVariable>, String> {
    let mut names: Vec<String> = connections
        .iter()
        .flat_map(|c| [&c.start, &c.end])
        .filter(|(unit, _)| *unit == component.name)
        .map(|(_, name)| name.clone())
        .collect();
    for base in &component.record {
        let expanded: Vec<String> = if description.get(base).is_some() {
            vec![base.clone()]
        } else {
            (1..=description.array_len(base)).map(|i| format!("{base}[{i}]")).collect()
        };
        if expanded.is_empty() {
            return Err(format!("{}.record: {} has no variable or array {base:?}", component.name, component.fmu));
        }
        for name in expanded {
            let causality = &description.get(&name).expect("expanded from the description").causality;
            if causality != "output" {
                return Err(format!("{}.record: {name} is {causality}, not output", component.name));
            }
            names.push(name);
        }
    }
    Ok(description.variables.iter().filter(|v| names.contains(&v.name)).collect())
}

fn zip_bytes(entries: &[(String, &[u8])]) -> Result<Vec<u8>, String> {
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    // Fixed timestamps, as for the FMUs: the same inputs give the same archive.
    let options = SimpleFileOptions::default().last_modified_time(zip::DateTime::default()).unix_permissions(0o644);
    for (name, bytes) in entries {
        // The FMUs are zips already.
        let method =
            if name.ends_with(".fmu") { zip::CompressionMethod::Stored } else { zip::CompressionMethod::Deflated };
        zip.start_file(name.as_str(), options.compression_method(method))
            .and_then(|()| zip.write_all(bytes).map_err(Into::into))
            .map_err(|e| format!("cannot write {name}: {e}"))?;
    }
    Ok(zip.finish().map_err(|e| e.to_string())?.into_inner())
}

/// The .ssp archive of `scenario` (slug `slug`) for `case`, with the FMUs in `fmus` (by model
/// identifier). Returns the archive and the [jacobi] overrides left out for want of the variable.
pub fn package(
    scenario: &Scenario,
    slug: &str,
    case: &str,
    fmus: &HashMap<String, Fmu>,
) -> Result<(Vec<u8>, Vec<String>), String> {
    let fmu_of =
        |c: &Component| fmus.get(&c.fmu).ok_or_else(|| format!("component {}: no FMU {:?} was built", c.name, c.fmu));
    let mut descriptions = HashMap::new();
    for c in &scenario.component {
        descriptions.insert(c.name.as_str(), &fmu_of(c)?.description);
    }
    let connections = expand_connections(scenario, &descriptions)?;
    let set_name = format!("{slug}_{case}");
    let mut components = Vec::new();
    let mut entries: Vec<(String, Vec<u8>)> = Vec::new();
    let mut skipped = Vec::new();
    for c in &scenario.component {
        let description = descriptions[c.name.as_str()];
        let (parameters, left_out) = parameters(scenario, c, case, description)?;
        skipped.extend(left_out.into_iter().map(|name| format!("{}.{name}", c.name)));
        let parameter_file = if parameters.is_empty() {
            None
        } else {
            let path = format!("resources/{}.ssv", c.name);
            entries.push((path.clone(), parameter_set_xml(&set_name, &parameters)?));
            Some(path)
        };
        components.push(SsdComponent {
            name: &c.name,
            fmu: &c.fmu,
            connectors: connectors(c, description, &connections)?,
            parameter_file,
        });
    }
    let ssd = SystemStructure {
        title: format!("{} ({case})", scenario.name),
        system_name: set_name.clone(),
        stop_time: scenario.stop_time,
        step: scenario.step,
        components,
        connections: &connections,
    };
    let ssd_xml = system_structure_xml(&ssd)?;
    let mut archive: Vec<(String, &[u8])> = vec![("SystemStructure.ssd".to_string(), &ssd_xml)];
    let mut packed = Vec::new();
    for c in &scenario.component {
        if !packed.contains(&c.fmu) {
            packed.push(c.fmu.clone());
        }
    }
    for fmu in &packed {
        archive.push((format!("resources/{fmu}.fmu"), &fmus[fmu].bytes));
    }
    archive.extend(entries.iter().map(|(name, bytes)| (name.clone(), bytes.as_slice())));
    Ok((zip_bytes(&archive)?, skipped))
}

/// Writes `<out>/ssp/<slug>_<case>.ssp` for every `<slug>.toml` in `scenarios` that is for
/// `robot` (a URDF build's robot name; `None`: the planar build), with the FMUs built into
/// `out`. Returns the files written.
pub fn write_all(scenarios: &Path, out: &Path, robot: Option<&str>) -> Result<Vec<PathBuf>, String> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(scenarios)
        .map_err(|e| format!("cannot read {}: {e}", scenarios.display()))?
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    let dir = out.join("ssp");
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let mut fmus: HashMap<String, Fmu> = HashMap::new();
    let mut written = Vec::new();
    for file in files {
        let scenario = Scenario::from_file(&file)?;
        if scenario.robot.as_deref() != robot {
            continue;
        }
        let slug =
            file.file_stem().and_then(|s| s.to_str()).ok_or_else(|| format!("{}: bad file name", file.display()))?;
        for c in &scenario.component {
            if !fmus.contains_key(&c.fmu) {
                fmus.insert(c.fmu.clone(), Fmu::read(&out.join(format!("{}.fmu", c.fmu)))?);
            }
        }
        let packaged = |case: &&String| scenario.ssp.as_ref().is_none_or(|list| list.contains(case));
        for case in scenario.case.keys().filter(packaged) {
            let (bytes, skipped) =
                package(&scenario, slug, case, &fmus).map_err(|e| format!("{} case {case}: {e}", file.display()))?;
            if !skipped.is_empty() {
                eprintln!(
                    "fmu_build: {slug}_{case}.ssp: [jacobi] {} left out: these FMUs have no such variable",
                    skipped.join(", ")
                );
            }
            let path = dir.join(format!("{slug}_{case}.ssp"));
            std::fs::write(&path, bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            written.push(path);
        }
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MODEL: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{x}">
  <ModelVariables>
    <ScalarVariable name="k" valueReference="0" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="1" causality="parameter" variability="fixed"><Enumeration declaredType="Mode" start="1"/></ScalarVariable>
    <ScalarVariable name="on" valueReference="2" causality="parameter" variability="fixed"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="u[1]" valueReference="3" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="u[2]" valueReference="4" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y[1]" valueReference="5" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="y[2]" valueReference="6" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="y[3]" valueReference="7" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="s" valueReference="8" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="v" valueReference="9" causality="input"><Real start="0"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;

    fn scenario(text: &str) -> Scenario {
        let s: Scenario = toml::from_str(text).unwrap();
        s.check().unwrap();
        s
    }

    const SCENARIO: &str = r#"
name = "T"
stop_time = 2.0
step = 1e-3
connections = [["a.y", "b.u"], ["a.s", "b.v"]]
[[component]]
name = "a"
fmu = "M"
start = { k = 2 }
record = ["y"]
[[component]]
name = "b"
fmu = "M"
start = { k = 0.5, on = false }
[case.one]
b = { mode = 3, k = 1e-11 }
[jacobi]
b = { lag = 1, on = true }
"#;

    #[test]
    fn parses_model_variables_and_their_types() {
        let md = ModelDescription::parse(MODEL).unwrap();
        assert_eq!(md.variables.len(), 10);
        assert_eq!(md.get("mode").unwrap().kind, "Enumeration");
        assert_eq!(md.get("y[2]").unwrap().causality, "output");
        assert_eq!(md.array_len("y"), 3);
        assert_eq!(md.array_len("k"), 0);
    }

    #[test]
    fn arrays_connect_over_the_common_indices_and_scalars_directly() {
        let md = ModelDescription::parse(MODEL).unwrap();
        let s = scenario(SCENARIO);
        let descriptions = HashMap::from([("a", &md), ("b", &md)]);
        let c = expand_connections(&s, &descriptions).unwrap();
        let names: Vec<String> =
            c.iter().map(|c| format!("{}.{}>{}.{}", c.start.0, c.start.1, c.end.0, c.end.1)).collect();
        assert_eq!(names, ["a.y[1]>b.u[1]", "a.y[2]>b.u[2]", "a.s>b.v"]);
        // Record outputs join the connectors, in model-description order.
        let a: Vec<&str> = connectors(&s.component[0], &md, &c).unwrap().iter().map(|v| v.name.as_str()).collect();
        assert_eq!(a, ["y[1]", "y[2]", "y[3]", "s"]);
    }

    #[test]
    fn wrong_direction_or_unknown_variable_is_an_error() {
        let md = ModelDescription::parse(MODEL).unwrap();
        let descriptions = HashMap::from([("a", &md), ("b", &md)]);
        let reversed = scenario(&SCENARIO.replace(r#"["a.y", "b.u"]"#, r#"["b.u", "a.y"]"#));
        assert!(expand_connections(&reversed, &descriptions).unwrap_err().contains("is input, not output"));
        let unknown = scenario(&SCENARIO.replace(r#"["a.s", "b.v"]"#, r#"["a.w", "b.v"]"#));
        assert!(expand_connections(&unknown, &descriptions).unwrap_err().contains("neither two scalars"));
    }

    #[test]
    fn start_then_case_then_jacobi_typed_by_the_model_description() {
        let md = ModelDescription::parse(MODEL).unwrap();
        let s = scenario(SCENARIO);
        let (p, skipped) = parameters(&s, &s.component[1], "one", &md).unwrap();
        let got: Vec<(&str, &ParameterValue, &str)> =
            p.iter().map(|p| (p.name.as_str(), &p.value, p.origin.as_str())).collect();
        assert_eq!(
            got,
            [
                ("k", &ParameterValue::Real(1e-11), "[case.one]"),
                ("on", &ParameterValue::Boolean(true), "[jacobi]"),
                ("mode", &ParameterValue::Integer(3), "[case.one]"),
            ]
        );
        assert_eq!(skipped, ["lag"]);
        // An integer in the file is a Real where the FMU says Real.
        let (p, _) = parameters(&s, &s.component[0], "one", &md).unwrap();
        assert_eq!(p[0].value, ParameterValue::Real(2.0));
        // A typo outside [jacobi] is an error, and so is a value of the wrong type.
        let typo = scenario(&SCENARIO.replace("mode = 3", "mdoe = 3"));
        assert!(parameters(&typo, &typo.component[1], "one", &md).unwrap_err().contains("no variable \"mdoe\""));
        let wrong = scenario(&SCENARIO.replace("mode = 3", "mode = 1.5"));
        assert!(parameters(&wrong, &wrong.component[1], "one", &md).unwrap_err().contains("Enumeration"));
    }

    #[test]
    fn real_values_are_written_exactly() {
        for x in [1e-11, 0.1, 1.0 / 3.0, 4.0, -2.5e300] {
            let (_, text) = ParameterValue::Real(x).element();
            assert_eq!(text.parse::<f64>().unwrap(), x, "{text}");
        }
    }

    #[test]
    fn unknown_keys_and_components_are_rejected() {
        assert!(toml::from_str::<Scenario>(&SCENARIO.replace("step = 1e-3", "step = 1e-3\nstpo = 1")).is_err());
        let s: Scenario = toml::from_str(&SCENARIO.replace("[jacobi]\nb =", "[jacobi]\nc =")).unwrap();
        assert!(s.check().unwrap_err().contains("no component named \"c\""));
        let s: Scenario = toml::from_str(&SCENARIO.replace("[case.one]", "[case.\"../one\"]")).unwrap();
        assert!(s.check().unwrap_err().contains("letters, digits"));
    }
}
