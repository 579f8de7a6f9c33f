//! Forward dynamics of the spatial arm for `f64`: Featherstone's articulated-body algorithm
//! (Rigid Body Dynamics Algorithms, 2008, table 7.1), O(N), allocation-free, with the plant's
//! elastic joints: an elastic joint's link is driven by its spring, a rigid joint's by the
//! motor torque less friction with the rotor's inertia on its pivot, as the planar kernel
//! ([`crate::arm::fast`]) does.
//!
//! Every quantity of body i is in body i's frame at its origin (the joint's). A spatial
//! inertia is kept as three 3×3 blocks, `f = (A ω + B v, Bᵀ ω + C v)`, and a force moves to the
//! parent frame as `n_p = R n + p × R f`, `f_p = R f` (R, p: the joint's rotation and offset).
use super::kinematics::hat;
use super::model::{SpatialArm, axis_rotation};
use crate::arm::ArmState;
use crate::arm::fast::FrictionLaw;
use crate::math::portable;
use nalgebra::{Matrix3, SVector, Vector3};

/// An articulated inertia: the symmetric 6×6 `[[A, B], [Bᵀ, C]]`.
#[derive(Clone, Copy)]
struct Articulated {
    a: Matrix3<f64>,
    b: Matrix3<f64>,
    c: Matrix3<f64>,
}

impl Articulated {
    #[inline]
    fn times(&self, angular: &Vector3<f64>, linear: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        (self.a * angular + self.b * linear, self.b.tr_mul(angular) + self.c * linear)
    }

    /// `Xᵀ M X`: the inertia seen from the parent frame, for the joint's rotation `r` and offset `p`.
    #[inline]
    fn to_parent(self, r: &Matrix3<f64>, p: &Vector3<f64>) -> Articulated {
        let a = r * self.a * r.transpose();
        let b = r * self.b * r.transpose();
        let c = r * self.c * r.transpose();
        let p_hat = hat(p);
        let p_b_t = p_hat * b.transpose();
        let p_c = p_hat * c;
        // A + p̂Bᵀ − B p̂ − p̂ C p̂, with −B p̂ = (p̂ Bᵀ)ᵀ.
        Articulated { a: a + p_b_t + p_b_t.transpose() - p_c * p_hat, b: b + p_c, c }
    }
}

/// Link and motor accelerations of the spatial arm under motor torques `tau` and a force
/// `tip_force` (base coordinates) on the tip point, with the given friction law; `None` if an
/// articulated inertia is not positive.
pub fn accelerations<const N: usize>(
    arm: &SpatialArm<N>,
    state: &ArmState<f64, N>,
    tau: &SVector<f64, N>,
    tip_force: &Vector3<f64>,
    law: FrictionLaw,
) -> Option<(SVector<f64, N>, SVector<f64, N>)> {
    let mut rotation = [Matrix3::<f64>::identity(); N]; // R_i: body i's axes in body i−1's frame
    let mut bias_acceleration = [(Vector3::<f64>::zeros(), Vector3::<f64>::zeros()); N];
    let mut inertia = [Articulated { a: Matrix3::zeros(), b: Matrix3::zeros(), c: Matrix3::zeros() }; N];
    let mut bias_force = [(Vector3::<f64>::zeros(), Vector3::<f64>::zeros()); N];
    let mut link_torque = [0.0; N];
    let mut spring = [0.0; N];
    let (mut omega, mut velocity) = (Vector3::<f64>::zeros(), Vector3::<f64>::zeros());
    let with_tip_force = *tip_force != Vector3::zeros();
    let mut world_rotation = Matrix3::<f64>::identity();
    // Outward: velocities, velocity-product accelerations, rigid inertias and bias forces.
    for i in 0..N {
        let joint = &arm.joints[i];
        let (sin, cos) = portable::sin_cos(state.q[i]);
        let r = joint.origin.rotation * axis_rotation(&joint.axis, sin, cos);
        let p = &joint.origin.translation;
        // Parent motion to this frame: ω' = Rᵀω, v' = Rᵀ(v + ω × p); then the joint's own rate.
        let parent_omega = r.tr_mul(&omega);
        let parent_velocity = r.tr_mul(&(velocity + omega.cross(p)));
        let joint_rate = joint.axis * state.dq[i];
        omega = parent_omega + joint_rate;
        velocity = parent_velocity;
        // c = v × s q̇: (ω × a q̇, v × a q̇).
        bias_acceleration[i] = (omega.cross(&joint_rate), velocity.cross(&joint_rate));
        let body = &joint.body;
        let h_hat = hat(&body.first_moment);
        let m = body.mass;
        // Rigid inertia [[I_O, ĥ], [ĥᵀ, m 1]]: momentum (I_O ω + h × v, m v − h × ω).
        let angular_momentum = body.rotational * omega + body.first_moment.cross(&velocity);
        let linear_momentum = velocity * m - body.first_moment.cross(&omega);
        // p = v ×* (I v) = (ω × H + v × L, ω × L).
        let mut force = (omega.cross(&angular_momentum) + velocity.cross(&linear_momentum), omega.cross(&linear_momentum));
        if with_tip_force {
            world_rotation *= r;
        }
        if i + 1 == N && with_tip_force {
            let f = world_rotation.tr_mul(tip_force);
            force.0 -= arm.tip.translation.cross(&f);
            force.1 -= f;
        }
        inertia[i] = Articulated { a: body.rotational, b: h_hat, c: Matrix3::from_diagonal_element(m) };
        bias_force[i] = force;
        rotation[i] = r;
        let drive = &joint.drive;
        if drive.elastic {
            spring[i] = drive.stiffness * (state.qm[i] - state.q[i]) + drive.damping * (state.dqm[i] - state.dq[i]);
            link_torque[i] = spring[i];
        } else {
            let friction = match law {
                FrictionLaw::Smooth => drive.smooth_friction(state.dq[i], arm.coulomb_velocity),
                FrictionLaw::StickSlip => drive.saturated_friction(state.dq[i], arm.coulomb_velocity),
            };
            link_torque[i] = tau[i] - friction;
        }
    }

    // Inward: articulated inertias and bias forces.
    let mut column = [(Vector3::<f64>::zeros(), Vector3::<f64>::zeros()); N]; // U = I^A s
    let mut inverse_pivot = [0.0; N];
    let mut projected = [0.0; N];
    for i in (0..N).rev() {
        let axis = &arm.joints[i].axis;
        let ia = inertia[i];
        let u_column = (ia.a * axis, ia.b.tr_mul(axis));
        let drive = &arm.joints[i].drive;
        let rotor = if drive.elastic { 0.0 } else { drive.motor_inertia };
        let pivot = axis.dot(&u_column.0) + rotor;
        if !(pivot > 0.0 && pivot.is_finite()) {
            return None;
        }
        let inv = 1.0 / pivot;
        let u = link_torque[i] - axis.dot(&bias_force[i].0);
        column[i] = u_column;
        inverse_pivot[i] = inv;
        projected[i] = u;
        if i > 0 {
            let (uw, uv) = u_column;
            let articulated = Articulated {
                a: ia.a - uw * uw.transpose() * inv,
                b: ia.b - uw * uv.transpose() * inv,
                c: ia.c - uv * uv.transpose() * inv,
            };
            let (cw, cv) = bias_acceleration[i];
            let (iw, iv) = articulated.times(&cw, &cv);
            let scale = u * inv;
            let n = bias_force[i].0 + iw + uw * scale;
            let f = bias_force[i].1 + iv + uv * scale;
            let (r, p) = (&rotation[i], &arm.joints[i].origin.translation);
            let f_parent = r * f;
            let parent = inertia[i - 1];
            let moved = articulated.to_parent(r, p);
            inertia[i - 1] = Articulated { a: parent.a + moved.a, b: parent.b + moved.b, c: parent.c + moved.c };
            bias_force[i - 1].0 += r * n + p.cross(&f_parent);
            bias_force[i - 1].1 += f_parent;
        }
    }

    // Outward: accelerations; gravity enters as an upward acceleration of the base.
    let (mut alpha, mut acceleration) = (Vector3::<f64>::zeros(), -arm.gravity);
    let mut link_acceleration = SVector::<f64, N>::zeros();
    let mut motor_acceleration = SVector::<f64, N>::zeros();
    for i in 0..N {
        let joint = &arm.joints[i];
        let r = &rotation[i];
        let (cw, cv) = bias_acceleration[i];
        let a_w = r.tr_mul(&alpha) + cw;
        let a_v = r.tr_mul(&(acceleration + alpha.cross(&joint.origin.translation))) + cv;
        let (uw, uv) = column[i];
        let ddq = (projected[i] - uw.dot(&a_w) - uv.dot(&a_v)) * inverse_pivot[i];
        alpha = a_w + joint.axis * ddq;
        acceleration = a_v;
        link_acceleration[i] = ddq;
        let drive = &joint.drive;
        motor_acceleration[i] = match (drive.elastic, law) {
            (false, _) => ddq,
            (true, FrictionLaw::Smooth) => (tau[i] - spring[i] - drive.smooth_friction(state.dqm[i], arm.coulomb_velocity)) / drive.motor_inertia,
            (true, FrictionLaw::StickSlip) => drive.stick_slip_motor_acceleration(tau[i], spring[i], state.dqm[i], arm.coulomb_velocity),
        };
    }
    Some((link_acceleration, motor_acceleration))
}
