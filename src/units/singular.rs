//! Warnings about singular configurations, once per entry into the singular region: a unit
//! keeps one [`SingularRegion`] per place it inverts a Jacobian and warns when
//! [`SingularRegion::entered`] says so, not at every evaluation inside.
use serde::{Deserialize, Serialize};

/// Whether the last evaluation was inside the singular region (manipulability below h₀).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SingularRegion {
    inside: bool,
}

impl SingularRegion {
    /// Records an evaluation at manipulability `manipulability`; true if it is inside the
    /// region (`< h0`) and the previous one was not: the moment to warn.
    pub fn entered(&mut self, manipulability: f64, h0: f64) -> bool {
        let inside = manipulability < h0;
        let entered = inside && !self.inside;
        self.inside = inside;
        entered
    }

    pub fn inside(&self) -> bool {
        self.inside
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn once_per_entry() {
        let mut region = SingularRegion::default();
        let seen: Vec<bool> = [1.0, 0.01, 0.0, 0.02, 0.5, 0.03, 0.03].iter().map(|&w| region.entered(w, 0.05)).collect();
        assert_eq!(seen, [false, true, false, false, false, true, false]);
        assert!(region.inside());
    }
}
