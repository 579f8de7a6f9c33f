//! The drive of one joint, planar or spatial: rigid, or elastic with Spong's spring between
//! motor and link, and the friction laws on its driven shaft.
use crate::math::{Scalar, c, portable, tanh};
use serde::{Deserialize, Serialize};

/// Time constant with which a stuck motor's residual rate decays (see
/// [`JointDrive::stick_slip_motor_acceleration`]). Slow next to a 1 ms step (h/T = 0.1) so that a
/// stuck motor is not a stiff equation.
pub const STICK_RELAXATION_TIME: f64 = 0.01;

/// The drive of one joint: rigid, or elastic with Spong's spring between motor and link, and
/// its friction. The URDF's `<dynamics damping friction>` gives `viscous` and `coulomb`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointDrive {
    pub elastic: bool,
    /// Spring stiffness K [N·m/rad] (elastic joints).
    pub stiffness: f64,
    /// Damping of the spring, in parallel with it [N·m·s/rad] (elastic joints).
    pub damping: f64,
    /// Rotor inertia [kg·m²]: its own coordinate for an elastic joint, added to the link's for a rigid one.
    pub motor_inertia: f64,
    /// Viscous friction [N·m·s/rad], on the motor shaft (on the joint if rigid).
    pub viscous: f64,
    /// Coulomb friction torque [N·m], on the motor shaft (on the joint if rigid).
    pub coulomb: f64,
}

impl JointDrive {
    /// The smooth friction of the controllers' models: viscous + `coulomb·tanh(rate/coulomb_velocity)`.
    #[inline]
    pub fn smooth_friction(&self, rate: f64, coulomb_velocity: f64) -> f64 {
        let coulomb = if self.coulomb == 0.0 { 0.0 } else { self.coulomb * portable::tanh(rate / coulomb_velocity) };
        self.viscous * rate + coulomb
    }

    /// The plant's friction for a rigid joint: viscous plus Coulomb saturated linearly,
    /// `viscous·w + coulomb·clamp(w/coulomb_velocity, −1, 1)`. Unlike `tanh`, it reaches the full
    /// Coulomb torque at |w| = coulomb_velocity, so a torque below breakaway makes the joint creep
    /// at `coulomb_velocity·τ/coulomb` at most: under `coulomb_velocity` however close τ is.
    #[inline]
    pub fn saturated_friction(&self, rate: f64, coulomb_velocity: f64) -> f64 {
        self.viscous * rate + self.coulomb * (rate / coulomb_velocity).clamp(-1.0, 1.0)
    }

    /// The acceleration of the motor of an elastic joint under its torque `tau`, the spring
    /// torque `spring` on the link and stick–slip friction at the motor `rate` (a Karnopp model):
    /// while |rate| < coulomb_velocity the Coulomb friction takes whatever value up to `coulomb`
    /// holds the motor, leaving the residual rate to decay with [`STICK_RELAXATION_TIME`]; at
    /// larger rates it is `coulomb·sign(rate)`.
    #[inline]
    pub fn stick_slip_motor_acceleration(&self, tau: f64, spring: f64, rate: f64, coulomb_velocity: f64) -> f64 {
        let driving = tau - spring - self.viscous * rate;
        let coulomb = if rate.abs() >= coulomb_velocity {
            self.coulomb * rate.signum()
        } else {
            (driving + self.motor_inertia * rate / STICK_RELAXATION_TIME).clamp(-self.coulomb, self.coulomb)
        };
        (driving - coulomb) / self.motor_inertia
    }

    /// [`Self::smooth_friction`] on any scalar (the laws' jets), with the jet-safe tanh.
    #[inline]
    pub fn smooth_friction_of<T: Scalar>(&self, rate: T, coulomb_velocity: f64) -> T {
        let coulomb = if self.coulomb == 0.0 { T::zero() } else { tanh(rate / c::<T>(coulomb_velocity)) * self.coulomb };
        rate * self.viscous + coulomb
    }

    /// [`Self::spring_torque`] on any scalar.
    #[inline]
    pub fn spring_torque_of<T: Scalar>(&self, q: T, dq: T, qm: T, dqm: T) -> T {
        if self.elastic { (qm - q) * self.stiffness + (dqm - dq) * self.damping } else { T::zero() }
    }

    /// Torque of the spring-damper on the link, K(q_m − q) + d(q̇_m − q̇); 0 if rigid.
    #[inline]
    pub fn spring_torque(&self, q: f64, dq: f64, qm: f64, dqm: f64) -> f64 {
        if self.elastic { self.stiffness * (qm - q) + self.damping * (dqm - dq) } else { 0.0 }
    }

    /// Checks the drive's numbers; the error names the parameter of joint `k` (1-based) after
    /// `prefix`, in the FMUs' naming (`joint[k].stiffness`, `motor[k].inertia`, …).
    pub fn validate(&self, prefix: &str, k: usize) -> Result<(), String> {
        let rule = |ok: bool, name: &str, value: f64, rule: &str| if ok && value.is_finite() { Ok(()) } else { Err(format!("{prefix}{name} = {value} is invalid: it must be {rule}")) };
        rule(self.viscous >= 0.0, &format!("joint[{k}].viscous"), self.viscous, "finite and >= 0")?;
        rule(self.coulomb >= 0.0, &format!("joint[{k}].coulomb"), self.coulomb, "finite and >= 0")?;
        rule(self.damping >= 0.0, &format!("joint[{k}].damping"), self.damping, "finite and >= 0")?;
        if self.elastic {
            rule(self.stiffness > 0.0, &format!("joint[{k}].stiffness"), self.stiffness, "finite and > 0 for an elastic joint")?;
            rule(self.motor_inertia > 0.0, &format!("motor[{k}].inertia"), self.motor_inertia, "finite and > 0 for an elastic joint")
        } else {
            rule(self.stiffness >= 0.0, &format!("joint[{k}].stiffness"), self.stiffness, "finite and >= 0")?;
            rule(self.motor_inertia >= 0.0, &format!("motor[{k}].inertia"), self.motor_inertia, "finite and >= 0")
        }
    }

    /// A rigid joint without rotor inertia or friction (the default of a robot file).
    pub const RIGID: JointDrive = JointDrive { elastic: false, stiffness: 0.0, damping: 0.0, motor_inertia: 0.0, viscous: 0.0, coulomb: 0.0 };
}

