//! A compliant workpiece surface touched by the tip (thesis ch. 4): a half-plane given by a
//! point on it and its unit outward normal n (pointing into free space).
//!
//! Penetration `d = (p − x)·n` (positive inside the material). For d > 0 the normal force is
//! Hunt–Crossley's `F_n = k d (1 + c ḋ)` with `ḋ = −ẋ·n`, clamped at F_n ≥ 0 so that the surface
//! never pulls (a fast separation would otherwise make 1 + c ḋ negative); for d ≤ 0 there is no
//! force. Coulomb friction along the surface opposes the tangential velocity,
//! `F_t = −μ F_n tanh(v_t / v_s)`, smoothed like the joint friction. F is continuous in d (it
//! vanishes at d = 0) but has a kink there: the plant locates the crossings as events.
use crate::math::portable;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Surface {
    pub point: Vector2<f64>,
    /// Unit outward normal.
    pub normal: Vector2<f64>,
    /// k [N/m].
    pub stiffness: f64,
    /// Hunt–Crossley c [s/m].
    pub damping: f64,
    /// Coulomb coefficient μ along the surface.
    pub friction: f64,
    /// Tangential speed v_s [m/s] of the tanh smoothing of the friction.
    pub friction_velocity: f64,
}

/// The contact at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Contact {
    /// Force of the surface on the tip.
    pub force: Vector2<f64>,
    /// d, positive inside the material.
    pub penetration: f64,
}

impl Surface {
    /// Penetration of a point: positive inside the material.
    pub fn penetration(&self, position: &Vector2<f64>) -> f64 {
        (self.point - position).dot(&self.normal)
    }

    /// The force on a tip at `position` moving at `velocity`.
    pub fn contact(&self, position: &Vector2<f64>, velocity: &Vector2<f64>) -> Contact {
        let penetration = self.penetration(position);
        if !(penetration > 0.0) {
            return Contact { force: Vector2::zeros(), penetration };
        }
        let rate = -velocity.dot(&self.normal);
        let normal_force = (self.stiffness * penetration * (1.0 + self.damping * rate)).max(0.0);
        let tangent = Vector2::new(-self.normal.y, self.normal.x);
        let sliding = velocity.dot(&tangent);
        let tangential_force = -self.friction * normal_force * portable::tanh(sliding / self.friction_velocity);
        Contact { force: self.normal * normal_force + tangent * tangential_force, penetration }
    }

    /// Elastic energy stored in the surface, ½ k d² (the damping and friction only dissipate).
    pub fn energy(&self, position: &Vector2<f64>) -> f64 {
        let d = self.penetration(position).max(0.0);
        0.5 * self.stiffness * d * d
    }

    /// Checks the parameters; the error names the variable after `prefix` ("surface.").
    pub fn validate(&self, prefix: &str) -> Result<(), String> {
        let bad = |name: &str, value: f64, rule: &str| Err(format!("{prefix}{name} = {value} is invalid: it must be {rule}"));
        for (k, axis) in ["1", "2"].iter().enumerate() {
            if !self.point[k].is_finite() {
                return bad(&format!("point[{axis}]"), self.point[k], "finite");
            }
            if !self.normal[k].is_finite() {
                return bad(&format!("normal[{axis}]"), self.normal[k], "finite");
            }
        }
        let norm = self.normal.norm();
        if (norm - 1.0).abs() > 1e-9 {
            return Err(format!(
                "{prefix}normal = ({}, {}) is invalid: it must be a unit vector (its length is {norm})",
                self.normal.x, self.normal.y
            ));
        }
        if !(self.stiffness > 0.0 && self.stiffness.is_finite()) {
            return bad("stiffness", self.stiffness, "finite and > 0");
        }
        if !(self.damping >= 0.0 && self.damping.is_finite()) {
            return bad("damping", self.damping, "finite and >= 0");
        }
        if !(self.friction >= 0.0 && self.friction.is_finite()) {
            return bad("friction", self.friction, "finite and >= 0");
        }
        if !(self.friction_velocity > 0.0 && self.friction_velocity.is_finite()) {
            return bad("friction_velocity", self.friction_velocity, "finite and > 0");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn floor() -> Surface {
        Surface { point: Vector2::zeros(), normal: Vector2::new(0.0, 1.0), stiffness: 1e5, damping: 0.2, friction: 0.5, friction_velocity: 1e-3 }
    }

    #[test]
    fn hunt_crossley_pushes_never_pulls() {
        let s = floor();
        // Above the floor: nothing.
        assert_eq!(s.contact(&Vector2::new(2.0, 1e-6), &Vector2::new(0.0, -1.0)).force, Vector2::zeros());
        // 1 mm deep, approaching at 1 m/s: k d (1 + c ḋ) = 1e5 · 1e-3 · 1.2.
        let c = s.contact(&Vector2::new(2.0, -1e-3), &Vector2::new(0.0, -1.0));
        assert!((c.force.y - 120.0).abs() < 1e-9 && c.force.x == 0.0, "{c:?}");
        assert_eq!(c.penetration, 1e-3);
        // Leaving faster than 1/c: the unclamped force would pull.
        let c = s.contact(&Vector2::new(2.0, -1e-3), &Vector2::new(0.0, 6.0));
        assert_eq!(c.force, Vector2::zeros());
        // Sliding in +x: friction along −x, at most μ F_n.
        let c = s.contact(&Vector2::new(2.0, -1e-3), &Vector2::new(1.0, 0.0));
        assert!(c.force.x < 0.0 && (c.force.x.abs() - 0.5 * c.force.y).abs() < 1e-9, "{c:?}");
        assert!((s.energy(&Vector2::new(0.0, -1e-3)) - 0.05).abs() < 1e-15);
    }

    #[test]
    fn a_normal_that_is_not_a_unit_vector_is_refused() {
        let mut s = floor();
        s.normal = Vector2::new(0.0, 2.0);
        let e = s.validate("surface.").unwrap_err();
        assert!(e.contains("surface.normal") && e.contains("unit vector"), "{e}");
        s.normal = Vector2::new(0.6, 0.8);
        assert!(s.validate("surface.").is_ok());
        s.stiffness = -1.0;
        assert!(s.validate("surface.").unwrap_err().contains("surface.stiffness"));
    }
}
