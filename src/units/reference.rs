//! The desired tip path as controller inputs: `xd[1..M]` and its time derivatives `dxd`,
//! `d2xd`, `d3xd`, `d4xd`, wired from CartesianTrajectory (M = 2 in the plane, 3 in space). One
//! block shared by every controller unit.
use super::{TableBuilder, UnitError, Values};
use nalgebra::SVector;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

pub const NAMES: [&str; 5] = ["xd", "dxd", "d2xd", "d3xd", "d4xd"];
const UNITS: [&str; 5] = ["m", "m/s", "m/s2", "m/s3", "m/s4"];
/// The components' names.
pub const AXES: [&str; 3] = ["x", "y", "z"];

/// Value references `[derivative][axis]` of the reference inputs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReferenceInputs<const M: usize = 2>(pub [[u32; M]; 5]);

impl<const M: usize> ReferenceInputs<M> {
    /// Adds the 5·M inputs; `start` is the default tip position (the derivatives start at 0).
    pub fn add(b: &mut TableBuilder, start: [f64; M]) -> Self {
        ReferenceInputs(std::array::from_fn(|d| {
            std::array::from_fn(|k| {
                let value = if d == 0 { start[k] } else { 0.0 };
                let what = format!("Desired tip path, time derivative {d}, {} component", AXES[k]);
                b.input(format!("{}[{}]", NAMES[d], k + 1), Some(UNITS[d]), value, what).vr()
            })
        }))
    }

    /// Every value reference, derivative by derivative.
    pub fn all(&self) -> impl Iterator<Item = u32> + '_ {
        self.0.iter().flatten().copied()
    }

    /// x_d⁽⁴⁾ as set, unchecked (a non-finite one fails the next [`Self::read`]).
    pub fn top(&self, values: &Values) -> SVector<f64, M> {
        SVector::from_fn(|k, _| values.get(self.0[4][k]))
    }

    /// `[x_d, ẋ_d, ẍ_d, x_d⁽³⁾, x_d⁽⁴⁾]`; a non-finite input is an error naming it.
    pub fn read(&self, values: &Values) -> Result<[SVector<f64, M>; 5], UnitError> {
        for (d, row) in self.0.iter().enumerate() {
            for (k, &vr) in row.iter().enumerate() {
                let x = values.get(vr);
                if !x.is_finite() {
                    return Err(UnitError::Error(format!("input {}[{}] = {x} is not finite", NAMES[d], k + 1)));
                }
            }
        }
        Ok(std::array::from_fn(|d| SVector::from_fn(|k, _| values.get(self.0[d][k]))))
    }
}

// serde has no impls for arrays of a generic length: the block goes through a list of rows.
impl<const M: usize> Serialize for ReferenceInputs<M> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.0.iter().map(|row| row.to_vec()).collect::<Vec<_>>().serialize(serializer)
    }
}

impl<'de, const M: usize> Deserialize<'de> for ReferenceInputs<M> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let rows = Vec::<Vec<u32>>::deserialize(deserializer)?;
        let row = |d: usize| -> Result<[u32; M], D::Error> {
            rows.get(d).and_then(|row| <[u32; M]>::try_from(row.as_slice()).ok()).ok_or_else(|| serde::de::Error::custom(format!("expected 5 rows of {M} value references")))
        };
        Ok(ReferenceInputs([row(0)?, row(1)?, row(2)?, row(3)?, row(4)?]))
    }
}
