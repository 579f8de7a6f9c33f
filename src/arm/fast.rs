//! O(N) forward dynamics of the planar chain for `f64`: Featherstone's articulated-body
//! algorithm in planar spatial algebra, allocation-free (fixed-size arrays over `const N`).
//!
//! It solves exactly the model of [`super::dynamics::accelerations`] (the dense, generic
//! version that the jets use and that the tests take as the oracle), without forming D(q).
//!
//! Planar spatial vectors have three components: a motion vector is (ω, v_x, v_y), the angular
//! rate and the velocity of the body-fixed point at the reference point; a force vector is
//! (n, f_x, f_y), the moment about the reference point and the force. Every joint's quantities
//! are taken at the joint's own point with world-fixed axes, so that its motion subspace is the
//! constant (1, 0, 0) and the transforms between neighbours are pure translations along a link.
//! Short names follow Featherstone (Rigid Body Dynamics Algorithms, 2008, table 7.1).
use crate::math::portable;
use super::ArmParams;
use super::ArmState;
use nalgebra::{SVector, Vector2, Vector3};

/// Friction torque opposing `rate` (viscous + smoothed Coulomb), as in the dense model.
#[inline]
fn friction<const N: usize>(arm: &ArmParams<N>, i: usize, rate: f64) -> f64 {
    arm.drive(i).smooth_friction(rate, arm.coulomb_velocity)
}

/// A symmetric 3×3 spatial inertia, the six distinct entries (rotation r, x, y).
#[derive(Clone, Copy, Default)]
struct Inertia {
    rr: f64,
    rx: f64,
    ry: f64,
    xx: f64,
    xy: f64,
    yy: f64,
}

impl Inertia {
    #[inline]
    fn times(&self, v: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(
            self.rr * v.x + self.rx * v.y + self.ry * v.z,
            self.rx * v.x + self.xx * v.y + self.xy * v.z,
            self.ry * v.x + self.xy * v.y + self.yy * v.z,
        )
    }

    #[inline]
    fn add(&mut self, other: &Inertia) {
        self.rr += other.rr;
        self.rx += other.rx;
        self.ry += other.ry;
        self.xx += other.xx;
        self.xy += other.xy;
        self.yy += other.yy;
    }

    /// `Tᵀ M T` with T = [[1, 0, 0], [−d_y, 1, 0], [d_x, 0, 1]], the translation of motion
    /// vectors by `d`: the inertia seen from the point `d` before this one's reference point.
    #[inline]
    fn shifted(&self, d: &Vector2<f64>) -> Inertia {
        let w0 = self.rr - self.rx * d.y + self.ry * d.x;
        let rx = self.rx - self.xx * d.y + self.xy * d.x;
        let ry = self.ry - self.xy * d.y + self.yy * d.x;
        Inertia { rr: w0 - rx * d.y + ry * d.x, rx, ry, xx: self.xx, xy: self.xy, yy: self.yy }
    }
}

/// Moves a force vector's reference point back by `d`: the moment gains d × f.
#[inline]
fn shift_force(f: &Vector3<f64>, d: &Vector2<f64>) -> Vector3<f64> {
    Vector3::new(f.x + d.x * f.z - d.y * f.y, f.y, f.z)
}

/// The friction law of a kernel call: the smooth one of the controllers' models, or the plant's
/// stick–slip law.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrictionLaw {
    /// As [`super::dynamics::accelerations`].
    Smooth,
    /// As [`super::dynamics::stick_slip_accelerations`].
    StickSlip,
}

/// Link and motor accelerations of the arm under motor torques `tau` and the force
/// `tip_force` on the tip — the same as [`super::dynamics::accelerations`] at O(N) cost.
/// `None` if an articulated inertia is not positive (the inertia matrix is singular).
pub fn accelerations<const N: usize>(
    arm: &ArmParams<N>,
    state: &ArmState<f64, N>,
    tau: &SVector<f64, N>,
    tip_force: &Vector2<f64>,
) -> Option<(SVector<f64, N>, SVector<f64, N>)> {
    accelerations_with(arm, state, tau, tip_force, FrictionLaw::Smooth)
}

/// The plant's accelerations: [`super::dynamics::stick_slip_accelerations`] at O(N) cost.
pub fn plant_accelerations<const N: usize>(
    arm: &ArmParams<N>,
    state: &ArmState<f64, N>,
    tau: &SVector<f64, N>,
    tip_force: &Vector2<f64>,
) -> Option<(SVector<f64, N>, SVector<f64, N>)> {
    accelerations_with(arm, state, tau, tip_force, FrictionLaw::StickSlip)
}

/// The articulated-body recursion with the given friction law.
pub fn accelerations_with<const N: usize>(
    arm: &ArmParams<N>,
    state: &ArmState<f64, N>,
    tau: &SVector<f64, N>,
    tip_force: &Vector2<f64>,
    law: FrictionLaw,
) -> Option<(SVector<f64, N>, SVector<f64, N>)> {
    // Outward pass: velocities, velocity-product accelerations, rigid-body inertias and bias forces.
    let mut offset = [Vector2::<f64>::zeros(); N]; // from joint i to joint i+1: l_i e_i
    let mut bias_acceleration = [Vector3::<f64>::zeros(); N]; // c_i
    let mut inertia = [Inertia::default(); N]; // I^A_i, at joint i
    let mut bias_force = [Vector3::<f64>::zeros(); N]; // p^A_i, at joint i
    let mut link_torque = [0.0; N];
    let mut spring = [0.0; N];
    let mut theta = 0.0;
    let mut omega = 0.0;
    let mut joint_velocity = Vector2::<f64>::zeros(); // velocity of joint i's point
    for i in 0..N {
        theta += state.q[i];
        let (sin, cos) = portable::sin_cos(theta);
        let e = Vector2::new(cos, sin);
        if i > 0 {
            // Joint i rides on link i−1, turning at the previous ω.
            let d = offset[i - 1];
            joint_velocity += Vector2::new(-d.y, d.x) * omega;
        }
        omega += state.dq[i];
        offset[i] = e * arm.length[i];
        // c_i = (v_i ×m s_i) q̇_i with s_i = (1, 0, 0).
        bias_acceleration[i] = Vector3::new(0.0, joint_velocity.y, -joint_velocity.x) * state.dq[i];

        let (m, r) = (arm.mass[i], e * arm.com[i]);
        let body = Inertia { rr: arm.inertia[i] + m * r.norm_squared(), rx: -m * r.y, ry: m * r.x, xx: m, xy: 0.0, yy: m };
        let v = Vector3::new(omega, joint_velocity.x, joint_velocity.y);
        let h = body.times(&v);
        // p = v ×f (I v) = (v_x h_y − v_y h_x, −ω h_y, ω h_x).
        let mut p = Vector3::new(v.y * h.z - v.z * h.y, -omega * h.z, omega * h.y);
        if i == N - 1 {
            let tip = offset[i];
            p -= Vector3::new(tip.x * tip_force.y - tip.y * tip_force.x, tip_force.x, tip_force.y);
        }
        inertia[i] = body;
        bias_force[i] = p;

        if arm.elastic[i] {
            spring[i] = arm.stiffness[i] * (state.qm[i] - state.q[i]) + arm.spring_damping[i] * (state.dqm[i] - state.dq[i]);
            link_torque[i] = spring[i];
        } else {
            let friction = match law {
                FrictionLaw::Smooth => friction(arm, i, state.dq[i]),
                FrictionLaw::StickSlip => super::dynamics::saturated_friction(arm, i, state.dq[i]),
            };
            link_torque[i] = tau[i] - friction;
        }
    }

    // Inward pass: articulated inertias and bias forces, each joint's projection.
    let mut column = [Vector3::<f64>::zeros(); N]; // U_i = I^A_i s_i
    let mut inverse_pivot = [0.0; N]; // 1 / D_i
    let mut projected = [0.0; N]; // u_i
    for i in (0..N).rev() {
        let a = inertia[i];
        let u_column = Vector3::new(a.rr, a.rx, a.ry);
        let rotor = if arm.elastic[i] { 0.0 } else { arm.motor_inertia[i] };
        let pivot = u_column.x + rotor;
        if !(pivot > 0.0 && pivot.is_finite()) {
            return None;
        }
        let inv = 1.0 / pivot;
        let u = link_torque[i] - bias_force[i].x;
        column[i] = u_column;
        inverse_pivot[i] = inv;
        projected[i] = u;
        if i > 0 {
            let articulated = Inertia {
                rr: a.rr - a.rr * a.rr * inv,
                rx: a.rx - a.rr * a.rx * inv,
                ry: a.ry - a.rr * a.ry * inv,
                xx: a.xx - a.rx * a.rx * inv,
                xy: a.xy - a.rx * a.ry * inv,
                yy: a.yy - a.ry * a.ry * inv,
            };
            let force = bias_force[i] + articulated.times(&bias_acceleration[i]) + u_column * (u * inv);
            let d = offset[i - 1];
            inertia[i - 1].add(&articulated.shifted(&d));
            bias_force[i - 1] += shift_force(&force, &d);
        }
    }

    // Outward pass: accelerations. Gravity enters as an upward acceleration of the base.
    let mut acceleration = Vector3::new(0.0, -arm.gravity.x, -arm.gravity.y);
    let mut link_acceleration = SVector::<f64, N>::zeros();
    let mut motor_acceleration = SVector::<f64, N>::zeros();
    for i in 0..N {
        if i > 0 {
            let d = offset[i - 1];
            acceleration.y -= acceleration.x * d.y;
            acceleration.z += acceleration.x * d.x;
        }
        acceleration += bias_acceleration[i];
        let ddq = (projected[i] - column[i].dot(&acceleration)) * inverse_pivot[i];
        acceleration.x += ddq;
        link_acceleration[i] = ddq;
        motor_acceleration[i] = match (arm.elastic[i], law) {
            (false, _) => ddq,
            (true, FrictionLaw::Smooth) => (tau[i] - spring[i] - friction(arm, i, state.dqm[i])) / arm.motor_inertia[i],
            (true, FrictionLaw::StickSlip) => super::dynamics::stick_slip_motor_acceleration(arm, i, tau[i], spring[i], state.dqm[i]),
        };
    }
    Some((link_acceleration, motor_acceleration))
}

/// Tip position, tip velocity and mechanical energy in one O(N) pass: what an output refresh
/// needs, without the dense model's Jacobians (they are the same quantities as
/// [`super::tip`], `J q̇` and [`super::energy`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TipAndEnergy {
    pub tip: Vector2<f64>,
    pub tip_velocity: Vector2<f64>,
    /// Kinetic (links and rotors) plus potential (gravity and springs) energy.
    pub energy: f64,
}

/// Tip position and velocity alone (for the contact force at every stage).
#[inline]
pub fn tip_motion<const N: usize>(arm: &ArmParams<N>, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> (Vector2<f64>, Vector2<f64>) {
    let (mut theta, mut omega) = (0.0, 0.0);
    let (mut point, mut velocity) = (Vector2::<f64>::zeros(), Vector2::<f64>::zeros());
    for i in 0..N {
        theta += q[i];
        omega += dq[i];
        let (sin, cos) = portable::sin_cos(theta);
        point += Vector2::new(cos, sin) * arm.length[i];
        velocity += Vector2::new(-sin, cos) * (omega * arm.length[i]);
    }
    (point, velocity)
}

/// See [`TipAndEnergy`].
pub fn tip_and_energy<const N: usize>(arm: &ArmParams<N>, state: &ArmState<f64, N>) -> TipAndEnergy {
    let (mut theta, mut omega) = (0.0, 0.0);
    // Position and velocity of joint i.
    let (mut joint, mut joint_velocity) = (Vector2::<f64>::zeros(), Vector2::<f64>::zeros());
    let mut energy = 0.0;
    for i in 0..N {
        theta += state.q[i];
        omega += state.dq[i];
        let (sin, cos) = portable::sin_cos(theta);
        let (along, across) = (Vector2::new(cos, sin), Vector2::new(-sin, cos) * omega);
        let centre = joint + along * arm.com[i];
        let centre_velocity = joint_velocity + across * arm.com[i];
        energy += 0.5 * (arm.mass[i] * centre_velocity.norm_squared() + arm.inertia[i] * omega * omega);
        energy -= arm.mass[i] * arm.gravity.dot(&centre);
        if arm.elastic[i] {
            energy += 0.5 * (arm.motor_inertia[i] * state.dqm[i] * state.dqm[i] + arm.stiffness[i] * (state.qm[i] - state.q[i]).powi(2));
        } else {
            // The rotor of a rigid joint turns with the joint's relative rate (D_ii + J_m).
            energy += 0.5 * arm.motor_inertia[i] * state.dq[i] * state.dq[i];
        }
        joint += along * arm.length[i];
        joint_velocity += across * arm.length[i];
    }
    TipAndEnergy { tip: joint, tip_velocity: joint_velocity, energy }
}
