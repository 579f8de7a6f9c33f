//! Parameter checks shared by the units; every error names the variable and the rule it breaks.
use super::{UnitError, Values};
use std::fmt::Display;

/// "`name` = `value` is invalid: it must be `rule`".
pub fn invalid(name: &str, value: impl Display, rule: &str) -> UnitError {
    UnitError::Error(format!("{name} = {value} is invalid: it must be {rule}"))
}

pub fn finite(values: &Values, vr: u32, name: &str) -> Result<f64, UnitError> {
    let v = values.get(vr);
    if v.is_finite() { Ok(v) } else { Err(invalid(name, v, "finite")) }
}

pub fn finite_nonneg(values: &Values, vr: u32, name: &str) -> Result<f64, UnitError> {
    let v = values.get(vr);
    if v.is_finite() && v >= 0.0 { Ok(v) } else { Err(invalid(name, v, "finite and >= 0")) }
}

pub fn finite_positive(values: &Values, vr: u32, name: &str) -> Result<f64, UnitError> {
    let v = values.get(vr);
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err(invalid(name, v, "finite and > 0")) }
}

/// The inputs `name[1..N]` at `vrs` as a vector; a non-finite one is an error naming it.
pub fn finite_inputs<const N: usize>(values: &Values, vrs: &[u32], name: &str) -> Result<nalgebra::SVector<f64, N>, UnitError> {
    let mut v = nalgebra::SVector::<f64, N>::zeros();
    for i in 0..N {
        v[i] = values.get(vrs[i]);
        if !v[i].is_finite() {
            return Err(UnitError::Error(format!("input {name}[{}] = {} is not finite", i + 1, v[i])));
        }
    }
    Ok(v)
}

/// An Integer enumeration parameter: its value if it is one of `options` (value, meaning).
pub fn choice(values: &Values, vr: u32, name: &str, options: &[(i64, &str)]) -> Result<i64, UnitError> {
    let k = values.get(vr).round() as i64;
    if options.iter().any(|&(value, _)| value == k) {
        return Ok(k);
    }
    let listed: Vec<String> = options.iter().map(|(value, meaning)| format!("{value} ({meaning})")).collect();
    let rule = match listed.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => "one of no values".into(),
    };
    Err(invalid(name, k, &rule))
}

/// An enumeration parameter: its value if it is one of the type's items.
pub fn item(values: &Values, vr: u32, name: &str, enumeration: &super::table::Enumeration) -> Result<i64, UnitError> {
    let options: Vec<(i64, &str)> = enumeration.items.iter().map(|i| (i.value, i.name.as_str())).collect();
    choice(values, vr, name, &options)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages() {
        let values = Values(vec![3.0, -1.0, f64::NAN]);
        let e = choice(&values, 0, "shape", &[(1, "line"), (2, "ellipse"), (4, "circle")]).unwrap_err();
        assert_eq!(e.to_string(), "shape = 3 is invalid: it must be 1 (line), 2 (ellipse) or 4 (circle)");
        let e = choice(&values, 0, "mode", &[(1, "hybrid"), (2, "naive")]).unwrap_err();
        assert_eq!(e.to_string(), "mode = 3 is invalid: it must be 1 (hybrid) or 2 (naive)");
        assert_eq!(choice(&values, 0, "shape", &[(1, "line"), (3, "circle")]), Ok(3));
        assert_eq!(finite_nonneg(&values, 1, "beta_p").unwrap_err().to_string(), "beta_p = -1 is invalid: it must be finite and >= 0");
        assert_eq!(finite_positive(&values, 2, "duration").unwrap_err().to_string(), "duration = NaN is invalid: it must be finite and > 0");
        assert_eq!(finite(&values, 2, "circle.omega").unwrap_err().to_string(), "circle.omega = NaN is invalid: it must be finite");
    }
}
