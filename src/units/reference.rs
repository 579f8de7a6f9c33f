//! The desired tip path as controller inputs: `xd[1..2]` and its time derivatives `dxd`, `d2xd`,
//! `d3xd`, `d4xd`, wired from CartesianTrajectory. One block shared by every controller unit.
use super::{TableBuilder, UnitError, Values};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

pub const NAMES: [&str; 5] = ["xd", "dxd", "d2xd", "d3xd", "d4xd"];
const UNITS: [&str; 5] = ["m", "m/s", "m/s2", "m/s3", "m/s4"];

/// Value references `[derivative][axis]` of the reference inputs.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ReferenceInputs(pub [[u32; 2]; 5]);

impl ReferenceInputs {
    /// Adds the ten inputs; `start` is the default tip position (the derivatives start at 0).
    pub fn add(b: &mut TableBuilder, start: [f64; 2]) -> Self {
        ReferenceInputs(std::array::from_fn(|d| {
            std::array::from_fn(|k| {
                let value = if d == 0 { start[k] } else { 0.0 };
                let what = format!("Desired tip path, time derivative {d}, {} component", ["x", "y"][k]);
                b.input(format!("{}[{}]", NAMES[d], k + 1), Some(UNITS[d]), value, what).vr()
            })
        }))
    }

    /// Every value reference, derivative by derivative.
    pub fn all(&self) -> impl Iterator<Item = u32> + '_ {
        self.0.iter().flatten().copied()
    }

    /// `[x_d, ẋ_d, ẍ_d, x_d⁽³⁾, x_d⁽⁴⁾]`; a non-finite input is an error naming it.
    pub fn read(&self, values: &Values) -> Result<[Vector2<f64>; 5], UnitError> {
        for (d, pair) in self.0.iter().enumerate() {
            for (k, &vr) in pair.iter().enumerate() {
                let x = values.get(vr);
                if !x.is_finite() {
                    return Err(UnitError::Error(format!("input {}[{}] = {x} is not finite", NAMES[d], k + 1)));
                }
            }
        }
        Ok(std::array::from_fn(|d| Vector2::new(values.get(self.0[d][0]), values.get(self.0[d][1]))))
    }
}
