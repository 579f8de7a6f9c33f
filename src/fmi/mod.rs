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
    macro_rules! entries {
        ($($unit:ty),* $(,)?) => {
            vec![$(Entry::of::<$unit>()),*]
        };
    }
    crate::with_units!(entries, crate::JOINTS)
}

/// A unit compiled into the library, with everything derived from its spec computed once.
pub(crate) struct Entry {
    pub spec: ModelSpec,
    pub guid: String,
    /// The spec's log category names, ready for the C logger.
    pub categories: Vec<CString>,
    pub make: fn() -> Box<dyn DynUnit>,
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
            spec,
            make: instance::make_unit::<U>,
        }
    }
}

/// The unit with this GUID, built for the instance that asks (no cache: the library holds no
/// global state, so an instance owns everything it uses and unloading the library frees all
/// of it); `Err` lists the units compiled in.
pub(crate) fn find_entry(guid: &str) -> Result<Arc<Entry>, Vec<(String, String)>> {
    let entries = registered();
    match entries.iter().position(|e| e.guid == guid) {
        Some(i) => Ok(Arc::new(entries.into_iter().nth(i).expect("found above"))),
        None => Err(entries.iter().map(|e| (e.spec.model_identifier.clone(), e.guid.clone())).collect()),
    }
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
