//! Deterministic GUIDs: a UUID v5 of the canonical (postcard) serialisation of the spec, so that
//! any change to the variable table, defaults or documentation yields a new GUID and a stale
//! FMU binary is refused at fmi2Instantiate.
use crate::units::ModelSpec;

/// Namespace of flexarm GUIDs (a fixed, arbitrary UUID).
const NAMESPACE: uuid::Uuid = uuid::Uuid::from_u128(0x5f1e_7a2c_93b4_4d61_8a0e_c3d2_b1f0_4e77);

/// The GUID of a spec, formatted `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}`.
pub fn guid(spec: &ModelSpec) -> String {
    // postcard encodes fields in declaration order with fixed-width f64: canonical.
    let bytes = postcard::to_allocvec(spec).unwrap_or_default();
    format!("{{{}}}", uuid::Uuid::new_v5(&NAMESPACE, &bytes).hyphenated())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guid_is_deterministic_and_braced() {
        for spec in crate::units::catalog(3) {
            let a = guid(&spec);
            assert_eq!(a, guid(&spec.clone()));
            assert_eq!(a.len(), 38);
            assert!(a.starts_with('{') && a.ends_with('}'));
            let mut other = spec.clone();
            other.description.push('!');
            assert_ne!(a, guid(&other));
        }
    }
}
