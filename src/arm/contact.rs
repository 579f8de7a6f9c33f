//! A compliant workpiece surface touched by the tip (thesis ch. 4): a half-plane (planar arm,
//! D = 2) or a half-space (spatial arm, D = 3) given by a point on it and its unit outward
//! normal n (pointing into free space).
//!
//! Penetration `d = (p − x)·n` (positive inside the material). For d > 0 the normal force is
//! Hunt–Crossley's `F_n = k d (1 + c ḋ)` with `ḋ = −ẋ·n`, clamped at F_n ≥ 0 so that the surface
//! never pulls (a fast separation would otherwise make 1 + c ḋ negative); for d ≤ 0 there is no
//! force. Coulomb friction along the surface opposes the tangential velocity,
//! `F_t = −μ F_n tanh(v_t / v_s)`, smoothed like the joint friction. F is continuous in d (it
//! vanishes at d = 0) but has a kink there: the plant locates the crossings as events.
use crate::math::portable;
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Surface<const D: usize = 2> {
    pub point: SVector<f64, D>,
    /// Unit outward normal.
    pub normal: SVector<f64, D>,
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
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact<const D: usize = 2> {
    /// Force of the surface on the tip.
    pub force: SVector<f64, D>,
    /// d, positive inside the material.
    pub penetration: f64,
}

impl<const D: usize> Default for Contact<D> {
    fn default() -> Self {
        Contact { force: SVector::zeros(), penetration: 0.0 }
    }
}

impl<const D: usize> Surface<D> {
    /// Penetration of a point: positive inside the material.
    pub fn penetration(&self, position: &SVector<f64, D>) -> f64 {
        (self.point - position).dot(&self.normal)
    }

    /// The force on a tip at `position` moving at `velocity`.
    pub fn contact(&self, position: &SVector<f64, D>, velocity: &SVector<f64, D>) -> Contact<D> {
        let penetration = self.penetration(position);
        if !(penetration > 0.0) {
            return Contact { force: SVector::zeros(), penetration };
        }
        let normal_velocity = velocity.dot(&self.normal);
        let normal_force = (self.stiffness * penetration * (1.0 - self.damping * normal_velocity)).max(0.0);
        let friction = if D == 2 {
            // The plane's one tangent direction t = (−n_y, n_x), the sliding speed signed along it.
            let tangent = SVector::<f64, D>::from_fn(|k, _| if k == 0 { -self.normal[1] } else { self.normal[0] });
            let sliding = velocity.dot(&tangent);
            tangent * (-self.friction * normal_force * portable::tanh(sliding / self.friction_velocity))
        } else {
            // Opposite the sliding velocity v_t = v − (v·n) n.
            let sliding = velocity - self.normal * normal_velocity;
            let speed = sliding.norm();
            if speed == 0.0 { SVector::zeros() } else { sliding * (-self.friction * normal_force * portable::tanh(speed / self.friction_velocity) / speed) }
        };
        Contact { force: self.normal * normal_force + friction, penetration }
    }

    /// Elastic energy stored in the surface, ½ k d² (the damping and friction only dissipate).
    pub fn energy(&self, position: &SVector<f64, D>) -> f64 {
        let d = self.penetration(position).max(0.0);
        0.5 * self.stiffness * d * d
    }

    /// Checks the parameters; the error names the variable after `prefix` ("surface.").
    pub fn validate(&self, prefix: &str) -> Result<(), String> {
        let bad = |name: &str, value: f64, rule: &str| Err(format!("{prefix}{name} = {value} is invalid: it must be {rule}"));
        for k in 0..D {
            if !self.point[k].is_finite() {
                return bad(&format!("point[{}]", k + 1), self.point[k], "finite");
            }
            if !self.normal[k].is_finite() {
                return bad(&format!("normal[{}]", k + 1), self.normal[k], "finite");
            }
        }
        let norm = self.normal.norm();
        if (norm - 1.0).abs() > 1e-9 {
            let components: Vec<String> = self.normal.iter().map(|v| v.to_string()).collect();
            return Err(format!("{prefix}normal = ({}) is invalid: it must be a unit vector (its length is {norm})", components.join(", ")));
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
    use nalgebra::{Vector2, Vector3};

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

    /// In space the friction opposes the sliding velocity, whatever its direction in the plane.
    #[test]
    fn in_space_friction_opposes_sliding() {
        let s = Surface::<3> { point: Vector3::zeros(), normal: Vector3::new(0.0, 0.0, 1.0), stiffness: 1e5, damping: 0.2, friction: 0.5, friction_velocity: 1e-3 };
        let c = s.contact(&Vector3::new(0.3, 0.1, -1e-3), &Vector3::new(3.0, -4.0, -1.0));
        assert!((c.force.z - 120.0).abs() < 1e-9, "{c:?}");
        let tangential = c.force.xy();
        assert!((tangential.norm() - 0.5 * 120.0 * (5e3f64).tanh()).abs() < 1e-9 && (tangential.normalize() + Vector2::new(0.6, -0.8)).norm() < 1e-12, "{c:?}");
        assert_eq!(s.contact(&Vector3::new(0.0, 0.0, -1e-3), &Vector3::new(0.0, 0.0, -1.0)).force.xy(), Vector2::zeros());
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
