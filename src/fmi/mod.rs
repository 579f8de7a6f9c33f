//! The only code that knows FMI 2.0 Co-Simulation: the exported C ABI ([`abi`]), the state
//! machine ([`state`]), the instance ([`instance`]), and the generated `modelDescription.xml`
//! and documentation page. It sees units only through [`ModelSpec`], [`Values`] and [`Unit`].
//!
//! [`Values`]: crate::units::Values
pub mod abi;
pub mod docs;
pub mod guid;
mod instance;
pub mod model_description;
pub mod state;

use std::ffi::CString;
use std::sync::Arc;

use crate::units::{ModelSpec, Unit};
use instance::DynUnit;

pub use docs::{documentation_html, readme_with_tables, variables_markdown};
pub use guid::guid;
pub use model_description::model_description_xml;

/// An FMI 2.0 status code.
pub(crate) type Status = fmi_sys::fmi2::fmi2Status;

/// The units this library can instantiate: the units layer's one list, for the compiled
/// joint count.
fn registered() -> Vec<Entry> {
    constructors().iter().map(|make| make()).collect()
}

/// How to build each registered entry (building one costs its table and its GUID's hash, so
/// [`find_entry`] builds them one at a time until the GUID matches).
fn constructors() -> Vec<fn() -> Entry> {
    macro_rules! entries {
        ($($unit:ty),* $(,)?) => {
            vec![$(Entry::of::<$unit> as fn() -> Entry),*]
        };
    }
    if crate::embedded_robot().is_some() { crate::with_spatial_units!(entries, crate::JOINTS) } else { crate::with_units!(entries, crate::JOINTS) }
}

/// A unit compiled into the library, with everything derived from its spec computed once.
pub(crate) struct Entry {
    pub spec: ModelSpec,
    pub guid: String,
    /// The spec's log category names, ready for the C logger.
    pub categories: Vec<CString>,
    pub make: fn() -> Box<dyn DynUnit>,
    /// Per value reference, what the getters and setters check on every call.
    pub access: Vec<instance::Access>,
}

impl Entry {
    fn of<U: Unit>() -> Entry {
        let spec = U::spec_for(crate::JOINTS);
        Entry {
            guid: guid(&spec),
            categories: spec
                .log_categories
                .iter()
                .map(|(name, _)| CString::new(name.as_str()).unwrap_or_default())
                .collect(),
            access: spec.variables.iter().map(instance::Access::of).collect(),
            spec,
            make: instance::make_unit::<U>,
        }
    }
}

/// The unit with this GUID, built for the instance that asks (no cache: the library holds no
/// global state, so an instance owns everything it uses and unloading the library frees all
/// of it); `Err` lists the units compiled in.
pub(crate) fn find_entry(guid: &str) -> Result<Arc<Entry>, Vec<(String, String)>> {
    let mut known = Vec::new();
    for make in constructors() {
        let entry = make();
        if entry.guid == guid {
            return Ok(Arc::new(entry));
        }
        known.push((entry.spec.model_identifier.clone(), entry.guid.clone()));
    }
    Err(known)
}

/// GUIDs of the units compiled into this library (for tests and tools).
pub fn compiled_guids() -> Vec<(String, String)> {
    registered().iter().map(|e| (e.spec.model_identifier.clone(), e.guid.clone())).collect()
}

#[cfg(test)]
mod tests {
    /// Every unit fmu_build packs must be instantiable: same list, same GUIDs.
    #[test]
    fn registry_matches_catalog() {
        let compiled = super::compiled_guids();
        let catalog: Vec<(String, String)> = crate::units::catalog(crate::JOINTS)
            .iter()
            .map(|s| (s.model_identifier.clone(), super::guid(s)))
            .collect();
        assert_eq!(compiled, catalog);
    }
}
