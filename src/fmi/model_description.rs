//! `modelDescription.xml` generated from a [`ModelSpec`]: deterministic (same spec, same
//! bytes), comment-free, elements in FMI 2.0 XSD order.
use std::fmt::Write;

use super::guid::guid;
use super::instance::{causality_name, variability_name};
use crate::units::{Causality, Initial, Kind, ModelSpec, Variable};

/// A unit definition: name, SI base-unit exponents (kg, m, s, rad), display units (name, factor).
struct UnitDef {
    name: &'static str,
    kg: i32,
    m: i32,
    s: i32,
    rad: i32,
    display: &'static [(&'static str, f64)],
}

const DEG: f64 = 57.29577951308232;

const fn def(name: &'static str, kg: i32, m: i32, s: i32, rad: i32) -> UnitDef {
    UnitDef { name, kg, m, s, rad, display: &[] }
}

/// Every unit the FMUs may use, in the order they are written.
const UNITS: &[UnitDef] = &[
    UnitDef { display: &[("deg", DEG)], ..def("rad", 0, 0, 0, 1) },
    UnitDef { display: &[("deg/s", DEG)], ..def("rad/s", 0, 0, -1, 1) },
    UnitDef { display: &[("deg/s2", DEG)], ..def("rad/s2", 0, 0, -2, 1) },
    def("rad/s3", 0, 0, -3, 1),
    def("rad/s4", 0, 0, -4, 1),
    def("N.m", 1, 2, -2, 0),
    UnitDef { display: &[("mm", 1000.0)], ..def("m", 0, 1, 0, 0) },
    def("m/s", 0, 1, -1, 0),
    def("m/s2", 0, 1, -2, 0),
    def("m/s3", 0, 1, -3, 0),
    def("m/s4", 0, 1, -4, 0),
    def("m2", 0, 2, 0, 0),
    def("N", 1, 1, -2, 0),
    def("J", 1, 2, -2, 0),
    def("W", 1, 2, -3, 0),
    def("N/m", 1, 0, -2, 0),
    def("N.s/m", 1, 0, -1, 0),
    def("kg", 1, 0, 0, 0),
    def("kg/rad", 1, 0, 0, -1),
    def("kg.m2", 1, 2, 0, 0),
    def("s", 0, 0, 1, 0),
    def("1/s", 0, 0, -1, 0),
    def("1/s2", 0, 0, -2, 0),
    def("N.m/rad", 1, 2, -2, -1),
    def("N.m.s/rad", 1, 2, -1, -1),
    def("s/m", 0, -1, 1, 0),
    def("1", 0, 0, 0, 0),
];

fn unit_def(name: &str) -> Option<&'static UnitDef> {
    UNITS.iter().find(|u| u.name == name)
}

/// XML attribute/text escaping.
pub(crate) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for ch in text.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            '\t' => out.push_str("&#9;"),
            c if (c as u32) < 0x20 => {}
            c => out.push(c),
        }
    }
    out
}

/// An xs:double that parses back to the same f64 (Rust's shortest round-trip repr).
pub(crate) fn real(value: f64) -> String {
    if value.is_nan() {
        "NaN".into()
    } else if value.is_infinite() {
        if value > 0.0 { "INF".into() } else { "-INF".into() }
    } else {
        format!("{value:?}")
    }
}

fn value(kind: Kind, v: f64) -> String {
    match kind {
        Kind::Real => real(v),
        Kind::Integer => format!("{}", v as i64),
        Kind::Boolean => (if v != 0.0 { "true" } else { "false" }).into(),
    }
}

fn initial_name(initial: Initial) -> &'static str {
    match initial {
        Initial::Exact => "exact",
        Initial::Approx => "approx",
        Initial::Calculated => "calculated",
    }
}

/// FMI 2.0 default of `initial` when the attribute is absent (table in section 2.2.7).
fn effective_initial(v: &Variable) -> Option<Initial> {
    v.initial.or(match v.causality {
        Causality::Parameter => Some(Initial::Exact),
        Causality::CalculatedParameter => Some(Initial::Calculated),
        Causality::Output | Causality::Local => {
            if v.variability == crate::units::Variability::Constant { Some(Initial::Exact) } else { Some(Initial::Calculated) }
        }
        Causality::Input | Causality::Independent => None,
    })
}

/// Whether the variable carries a start value in the XML.
fn has_start(v: &Variable) -> bool {
    v.start.is_some() && v.causality != Causality::Independent && effective_initial(v) != Some(Initial::Calculated)
}

/// The units used by the spec, in [`UNITS`] order, then unknown ones by name.
fn used_units(spec: &ModelSpec) -> Vec<&'static str> {
    let mut names: Vec<&'static str> = spec.variables.iter().filter_map(|v| v.unit).collect();
    names.sort_by_key(|n| (UNITS.iter().position(|u| u.name == *n).unwrap_or(usize::MAX), *n));
    names.dedup();
    names
}

/// Units used by `spec` that have no definition here, and display units not defined for their
/// unit (both are bugs in the spec or in [`UNITS`]).
pub fn undefined_units(spec: &ModelSpec) -> Vec<String> {
    let mut missing = Vec::new();
    for v in &spec.variables {
        match (v.unit, v.display_unit) {
            (Some(u), d) => match unit_def(u) {
                None => missing.push(format!("{}: unit {u}", v.name)),
                Some(def) => {
                    if let Some(d) = d
                        && !def.display.iter().any(|(n, _)| *n == d)
                    {
                        missing.push(format!("{}: display unit {d} of {u}", v.name));
                    }
                }
            },
            (None, Some(d)) => missing.push(format!("{}: display unit {d} without a unit", v.name)),
            (None, None) => {}
        }
    }
    missing
}

/// Index (1-based position in ModelVariables) of a value reference.
fn index(vr: u32) -> u32 {
    vr + 1
}

fn unknown(out: &mut String, v: &Variable, with_dependencies: bool) {
    let _ = write!(out, "      <Unknown index=\"{}\"", index(v.value_reference));
    if with_dependencies && let Some(deps) = &v.dependencies {
        let list: Vec<String> = deps.iter().map(|&d| index(d).to_string()).collect();
        let _ = write!(out, " dependencies=\"{}\"", list.join(" "));
    }
    out.push_str("/>\n");
}

/// Model-level metadata written into every model description.
pub const AUTHOR: &str = "The flexarm developers";
pub const LICENSE: &str = "MIT OR Apache-2.0";
pub const COPYRIGHT: &str = "Copyright (c) 2026 the flexarm developers";
/// When this version of the model descriptions was generated. A fixed value of the release,
/// not the build time: the same sources give the same bytes (and the committed copies under
/// modelDescription/ stay comparable). Bump it with the version.
pub const GENERATION_DATE_AND_TIME: &str = "2026-12-15T00:00:00Z";

/// The complete modelDescription.xml of a unit.
pub fn model_description_xml(spec: &ModelSpec) -> String {
    let mut x = String::with_capacity(64 * 1024);
    let e = escape;
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = write!(
        x,
        "<fmiModelDescription\n  fmiVersion=\"2.0\"\n  modelName=\"{}\"\n  guid=\"{}\"\n  description=\"{}\"\n  \
         author=\"{}\"\n  version=\"{}\"\n  copyright=\"{}\"\n  license=\"{}\"\n  \
         generationTool=\"flexarm {}\"\n  generationDateAndTime=\"{}\"\n  variableNamingConvention=\"structured\"\n  numberOfEventIndicators=\"0\">\n",
        e(&spec.model_name),
        guid(spec),
        e(&spec.description),
        e(AUTHOR),
        env!("CARGO_PKG_VERSION"),
        e(COPYRIGHT),
        e(LICENSE),
        env!("CARGO_PKG_VERSION"),
        GENERATION_DATE_AND_TIME,
    );
    let _ = write!(
        x,
        "  <CoSimulation\n    modelIdentifier=\"{}\"\n    needsExecutionTool=\"false\"\n    \
         canHandleVariableCommunicationStepSize=\"true\"\n    canInterpolateInputs=\"false\"\n    \
         maxOutputDerivativeOrder=\"0\"\n    canRunAsynchronuously=\"false\"\n    canBeInstantiatedOnlyOncePerProcess=\"false\"\n    \
         canNotUseMemoryManagementFunctions=\"true\"\n    canGetAndSetFMUstate=\"true\"\n    canSerializeFMUstate=\"true\"\n    \
         providesDirectionalDerivative=\"false\"/>\n",
        e(&spec.model_identifier)
    );

    let units = used_units(spec);
    if !units.is_empty() {
        x.push_str("  <UnitDefinitions>\n");
        for name in units {
            let Some(u) = unit_def(name) else {
                let _ = writeln!(x, "    <Unit name=\"{}\"/>", e(name));
                continue;
            };
            let _ = write!(x, "    <Unit name=\"{}\">\n      <BaseUnit", e(u.name));
            for (attr, exp) in [("kg", u.kg), ("m", u.m), ("s", u.s), ("rad", u.rad)] {
                if exp != 0 {
                    let _ = write!(x, " {attr}=\"{exp}\"");
                }
            }
            x.push_str("/>\n");
            for (d, factor) in u.display {
                let _ = writeln!(x, "      <DisplayUnit name=\"{}\" factor=\"{}\"/>", e(d), real(*factor));
            }
            x.push_str("    </Unit>\n");
        }
        x.push_str("  </UnitDefinitions>\n");
    }

    if !spec.log_categories.is_empty() {
        x.push_str("  <LogCategories>\n");
        for (name, description) in &spec.log_categories {
            let _ = writeln!(x, "    <Category name=\"{}\" description=\"{}\"/>", e(name), e(description));
        }
        x.push_str("  </LogCategories>\n");
    }

    let d = &spec.default_experiment;
    let _ = writeln!(
        x,
        "  <DefaultExperiment startTime=\"{}\" stopTime=\"{}\" tolerance=\"{}\" stepSize=\"{}\"/>",
        real(d.start_time),
        real(d.stop_time),
        real(d.tolerance),
        real(d.step_size)
    );

    x.push_str("  <ModelVariables>\n");
    for v in &spec.variables {
        let _ = write!(
            x,
            "    <ScalarVariable name=\"{}\" valueReference=\"{}\"",
            e(&v.name),
            v.value_reference
        );
        if !v.description.is_empty() {
            let _ = write!(x, " description=\"{}\"", e(&v.description));
        }
        let _ = write!(
            x,
            " causality=\"{}\" variability=\"{}\"",
            causality_name(v.causality),
            variability_name(v.variability)
        );
        if let Some(initial) = v.initial {
            let _ = write!(x, " initial=\"{}\"", initial_name(initial));
        }
        x.push_str(">\n      <");
        // A choice (`v.enumeration`) is written as an Integer with the range of its items, not as
        // an FMI Enumeration: libcosim (libcosimpy 0.0.6) drops Enumeration variables from the
        // model ("FMI 2.0 Enumeration variable type not supported ... will be ignored") and aborts
        // on an Enumeration value in an SSP parameter set, so no SSP could select a case there.
        x.push_str(match v.kind {
            Kind::Real => "Real",
            Kind::Integer => "Integer",
            Kind::Boolean => "Boolean",
        });
        if v.kind == Kind::Real
            && let Some(u) = v.unit
        {
            let _ = write!(x, " unit=\"{}\"", e(u));
            if let Some(du) = v.display_unit {
                let _ = write!(x, " displayUnit=\"{}\"", e(du));
            }
        }
        if v.kind != Kind::Boolean {
            if let Some(min) = v.min {
                let _ = write!(x, " min=\"{}\"", value(v.kind, min));
            }
            if let Some(max) = v.max {
                let _ = write!(x, " max=\"{}\"", value(v.kind, max));
            }
        }
        if has_start(v)
            && let Some(start) = v.start
        {
            let _ = write!(x, " start=\"{}\"", value(v.kind, start));
        }
        x.push_str("/>\n    </ScalarVariable>\n");
    }
    x.push_str("  </ModelVariables>\n");

    x.push_str("  <ModelStructure>\n");
    let outputs: Vec<&Variable> = spec.variables.iter().filter(|v| v.causality == Causality::Output).collect();
    if !outputs.is_empty() {
        x.push_str("    <Outputs>\n");
        for v in &outputs {
            unknown(&mut x, v, true);
        }
        x.push_str("    </Outputs>\n");
    }
    // FMI 2.0 (2.2.8) for CS: outputs with initial approx/calculated, and calculated parameters.
    // Their dependencies in Initialization Mode include parameters, which the spec does not
    // list, so the attribute is left out ("depends on all knowns").
    let initial: Vec<&Variable> = spec
        .variables
        .iter()
        .filter(|v| match v.causality {
            Causality::Output => matches!(effective_initial(v), Some(Initial::Approx | Initial::Calculated)),
            Causality::CalculatedParameter => true,
            _ => false,
        })
        .collect();
    if !initial.is_empty() {
        x.push_str("    <InitialUnknowns>\n");
        for v in &initial {
            unknown(&mut x, v, false);
        }
        x.push_str("    </InitialUnknowns>\n");
    }
    x.push_str("  </ModelStructure>\n");
    x.push_str("</fmiModelDescription>\n");
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_round_trip() {
        for v in [1.0, 0.5, 1e-6, 57.29577951308232, -3.25e12, 0.1 + 0.2, f64::MIN_POSITIVE] {
            assert_eq!(real(v).parse::<f64>().unwrap(), v);
        }
        assert_eq!(real(1.0), "1.0");
    }

    #[test]
    fn escapes_markup() {
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }

    /// Every unit's table, and those of a URDF build (here the 4-joint thesis arm in space: the
    /// spatial plant, the trajectory in 3-D and the controllers with the robot as their model).
    fn every_table() -> Vec<ModelSpec> {
        let mut specs = crate::units::catalog(3);
        specs.extend(crate::units::catalog_for(4, Some(&crate::units::spatial_plant::default_robot(4))));
        specs
    }

    #[test]
    fn every_unit_is_defined() {
        for spec in every_table() {
            assert_eq!(undefined_units(&spec), Vec::<String>::new(), "{}", spec.model_identifier);
        }
    }

    #[test]
    fn deterministic_and_well_formed() {
        for spec in every_table() {
            let a = model_description_xml(&spec);
            assert_eq!(a, model_description_xml(&spec.clone()));
            assert!(!a.contains("<!--"));
            assert!(a.contains(&format!("guid=\"{}\"", guid(&spec))));
            // Every output is listed in Outputs.
            let n_outputs = spec.variables.iter().filter(|v| v.causality == Causality::Output).count();
            let section = a.split("<Outputs>").nth(1).and_then(|s| s.split("</Outputs>").next()).unwrap_or("");
            assert_eq!(section.matches("<Unknown ").count(), n_outputs);
        }
    }

    /// The committed copies under modelDescription/ must match what the code generates.
    #[test]
    fn committed_model_descriptions_are_current() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("modelDescription");
        let regenerate = "regenerate with `cargo run --release -p fmu_build -- --write-model-descriptions`";
        for spec in crate::units::catalog(3) {
            let path = dir.join(format!("{}.xml", spec.model_identifier));
            let committed = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("cannot read {}: {e}; {regenerate}", path.display()));
            let generated = model_description_xml(&spec);
            if committed != generated {
                let line = committed.lines().zip(generated.lines()).position(|(a, b)| a != b).map_or(0, |i| i + 1);
                panic!("{} differs from the generated model description (first difference near line {line}); {regenerate}", path.display());
            }
        }
    }
}
