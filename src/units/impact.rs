//! ImpactImpedance: the chapter-4 augmented simplified impedance controller (rigid arm, r = N − M
//! redundant degrees of freedom used to minimise the impulsive force on a surface) as a
//! co-simulation unit, for a planar arm (tip task M = 2) or, in a URDF build, the robot's arm in
//! space (the tip position, M = 3); one unit over [`ControllerModel`]. See
//! [`crate::control::impact`] for the law.
//!
//! `tau` is a direct-feedthrough output computed in `update_outputs` from the current inputs.
//! The only controller state is the orientation of the null rows N_e, kept continuous from one
//! communication point to the next; it is committed by `step`, so that reading outputs twice, or
//! in Initialization Mode, changes nothing.
use super::arm_table::ArmRow;
use super::checks::{finite, finite_inputs, finite_nonneg};
use super::controller_model::{ControllerModel, ModelKind, ModelTable, Planar};
use super::input_delay::{self, InputGroups, prediction_substeps};
use super::reference::{AXES, ReferenceInputs};
use super::table::standard_log_categories;
use super::{DefaultExperiment, LogEntry, ModelSpec, TableBuilder, Unit, UnitDoc, UnitError, Values, Variability};
use crate::arm::spatial::RobotDescription;
use crate::arm::{ArmParams, ArmState};
use crate::control::delay::{DelayState, InputDelay, TorqueHold, predict_arm_with_force, taylor_shift};
use crate::control::impact::{Damping, ImpactCommand, ImpactGains, ImpactLaw, ImpactOptions, ImpactState};
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// Value references of the table.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout<const M: usize = 2> {
    pub stiffness: Vec<u32>,
    pub rho: u32,
    pub scale_with_rho: u32,
    pub normal: [u32; M],
    pub alpha0: u32,
    pub sigma0: u32,
    pub input_delay_steps: u32,
    /// The controller's own copy of the arm (`model.*`).
    pub model: ModelTable,
    pub q: Vec<u32>,
    pub dq: Vec<u32>,
    pub contact_force: [u32; M],
    pub reference: ReferenceInputs<M>,
    pub input_groups: InputGroups,
    pub tau: Vec<u32>,
    pub e_x: [u32; M],
    pub z: Vec<u32>,
    pub impulse_mass: u32,
    pub contact_angle: u32,
    pub cond_ja: u32,
    pub damping: u32,
}

/// The controller's model: a rigid arm (no spring rows); in the plane rotor inertia 0 by
/// default, as the thesis' chapter-4 arm, whose L at α = 0 is the tip mass. A spatial model
/// keeps the drive rows of these (rotor inertia, friction) with the robot's values.
const MODEL_ROWS: &[&[ArmRow]] = {
    use ArmRow::*;
    &[&[Length, Mass, Com, Inertia, MotorInertia, Viscous, Coulomb], &[CoulombVelocity], &[Gravity]]
};

/// Thesis K of the task coordinates (x, y) and of each z.
const K_TASK: f64 = 1000.0;
const K_SELF_MOTION: f64 = 28.1;

/// The planar table.
pub fn build(joints: usize) -> (ModelSpec, Layout) {
    build_for::<2, Planar>(joints, None)
}

/// The table for a model of kind `K` (task dimension M); `robot` as in [`ModelKind`].
pub fn build_for<const M: usize, K: ModelKind<M>>(joints: usize, robot: Option<&RobotDescription>) -> (ModelSpec, Layout<M>) {
    let n = joints;
    let planar = M == 2;
    let mut b = TableBuilder::new();
    let tunable = Variability::Tunable;
    let stiffness: Vec<u32> = (1..=n)
        .map(|i| {
            let (start, what) = if i <= M {
                (K_TASK, format!("Stiffness K of task coordinate {} (tip {})", i, AXES[i - 1]))
            } else {
                (K_SELF_MOTION, format!("Stiffness K of the self-motion coordinate z[{}]", i - M))
            };
            b.parameter(format!("K[{i}]"), Some("N/m"), start, what).min(0.0).variability(tunable).vr()
        })
        .collect();
    let rho = b.parameter("rho", Some("1"), 1.0, "ρ: desired inertia M = ρ W⁻¹; 1 = the simplified law (4.6.3), otherwise the conventional impedance baseline (4.3.6)").min(0.0).variability(tunable).vr();
    let scale_with_rho = b
        .boolean_parameter("scale_with_rho", false, "true: K and B scaled by ρ with the inertia; false: K fixed (B follows from M and K)")
        .variability(tunable)
        .vr();
    let normal = std::array::from_fn(|k| {
        let start = if k == M - 1 { 1.0 } else { 0.0 };
        b.parameter(format!("surface.normal[{}]", k + 1), Some("1"), start, format!("Unit normal n of the surface used by the objective L = 1/(nᵀJD⁻¹Jᵀn), {} component (as the plant's surface.normal: length 1)", AXES[k]))
            .variability(tunable)
            .vr()
    });
    // The reach R: Σ link lengths in the plane; in space the model's reach (TaskArm::reach).
    let (reach, thesis_reach) = if planar { ("(Σ link lengths)", " (1e-3 m² on the 3 m thesis arm)") } else { ("of the model", "") };
    let Damping::Automatic { alpha0: alpha0_start, sigma0: sigma0_start } = Damping::THESIS else { unreachable!("the thesis damping is automatic") };
    let alpha0 = b
        .parameter("damping.alpha0", Some("1"), alpha0_start, format!("Largest damping α₀ of the inverse of J_a near a singularity (2.3.14), relative to the reach R {reach}: α₀R² is added to J_a J_aᵀ{thesis_reach}; 0 = exact inverse"))
        .min(0.0)
        .variability(tunable)
        .vr();
    let sigma_thesis = if planar { " (σ₀R = 0.05 on the 3 m thesis arm)" } else { "" };
    let sigma0 = b
        .parameter("damping.sigma0", Some("1"), sigma0_start, format!("Damping starts below this smallest singular value of J_a, relative to the reach R {reach}: α = α₀R²(1 − σ_min/(σ₀R)) for σ_min < σ₀R{sigma_thesis}"))
        .min(0.0)
        .variability(tunable)
        .vr();
    let input_delay_steps = input_delay::add_parameter(&mut b);
    let model = K::add(&mut b, n, robot, MODEL_ROWS);
    if let ModelTable::Planar(arm) = &model {
        for &vr in &arm.motor_inertia {
            b.set_start(vr, 0.0);
        }
    }
    let (start_pose, start_tip) = K::start_pose(n, robot);

    let q: Vec<u32> = (1..=n).map(|i| b.input(format!("q[{i}]"), Some("rad"), start_pose[i - 1], format!("Measured angle of joint {i}")).display_unit("deg").vr()).collect();
    let dq: Vec<u32> = (1..=n).map(|i| b.input(format!("dq[{i}]"), Some("rad/s"), 0.0, format!("Measured rate of joint {i}")).display_unit("deg/s").vr()).collect();
    let contact_force = std::array::from_fn(|k| {
        b.input(format!("contact_force[{}]", k + 1), Some("N"), 0.0, format!("Measured force of the surface on the tip, {} component (used for ρ ≠ 1)", AXES[k])).vr()
    });
    let reference = ReferenceInputs::add(&mut b, start_tip);
    let measurements: Vec<u32> = q.iter().chain(&dq).chain(contact_force.iter()).copied().collect();
    let references: Vec<u32> = reference.all().collect();
    let input_groups = InputGroups::new(&[&measurements, &references]);
    let inputs: Vec<u32> = measurements.iter().chain(&references).copied().collect();
    let tau = (1..=n).map(|i| b.output(format!("tau[{i}]"), Some("N.m"), format!("Joint torque {i}")).depends_on(&inputs).vr()).collect();
    let e_x = std::array::from_fn(|k| b.output(format!("e_x[{}]", k + 1), Some("m"), format!("Tip error x_d − Λ(q), {} component", AXES[k])).depends_on(&inputs).vr());
    let z = (1..=n.saturating_sub(M)).map(|j| b.output(format!("z[{j}]"), Some("kg/rad"), format!("Self-motion coordinate z[{j}] = N_e ∂L/∂q (driven to 0)")).depends_on(&inputs).vr()).collect();
    let impulse_mass = b.output("L", Some("kg"), "Normalized impulsive force L = 1/(nᵀ J D⁻¹ Jᵀ n) (4.6.2): the effective mass along n at the tip").depends_on(&inputs).vr();
    let contact_angle = b.output("contact_angle", Some("rad"), "Angle between the last link and the surface (0: parallel)").display_unit("deg").depends_on(&inputs).vr();
    let cond_ja = b.output("cond_Ja", Some("1"), "Condition number of the augmented Jacobian J_a").depends_on(&inputs).vr();
    let damping = b.output("damping", Some("1"), "Damping α added to J_a J_aᵀ in its inverse, α₀R²(1 − σ_min/(σ₀R)) (0: exact inverse)").depends_on(&inputs).vr();

    let layout = Layout {
        stiffness, rho, scale_with_rho, normal, alpha0, sigma0, input_delay_steps, model, q, dq, contact_force, reference, input_groups,
        tau, e_x, z, impulse_mass, contact_angle, cond_ja, damping,
    };
    let eq = |n: &str, f: &str, e: &str| (n.to_string(), f.to_string(), e.to_string());
    let (arm, description) = if planar {
        ("an N-joint rigid planar arm".to_string(), "Augmented simplified impedance control of a rigid redundant planar arm that uses its self-motion to minimise the impact force on a surface (Lin 1993, ch. 4)".to_string())
    } else {
        let words = K::arm_words(n, robot);
        (
            format!("the {words}, rigid, with the tip position as the task (M = 3, r = N − 3)"),
            format!("Augmented simplified impedance control of the redundant {words}, rigid, that uses its self-motion to minimise the impact force on a surface (Lin 1993, ch. 4)"),
        )
    };
    let singular_words = if planar { "Near a singular J_a (the thesis circle near (1, 0))" } else { "Near a singular J_a" };
    let reach_words = if planar { "the arm's reach R (Σ link lengths)" } else { "the model's reach R" };
    let spec = ModelSpec {
        model_identifier: "ImpactImpedance".into(),
        model_name: "ImpactImpedance".into(),
        description,
        variables: b.finish(),
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 2.8, tolerance: 1e-8, step_size: 1e-3 },
        log_categories: standard_log_categories(false),
        tolerance_parameter: None,
        doc: UnitDoc {
            summary: "The controller of chapter 4 of Z. Lin's thesis for {arm} that is to touch a surface \
                      with unit normal n. The redundancy is used to minimise L = 1/(nᵀJD⁻¹Jᵀn), the tip's effective mass along n, \
                      which the impulsive force of an impact is proportional to: the augmentation z = N_e ∂L/∂q (N_e: orthonormal \
                      rows spanning the null space of J, kept continuous along a run) is driven to 0 with the task coordinates x. \
                      The desired inertia is M = ρ W⁻¹ with W = J_a D⁻¹ J_aᵀ; ρ = 1 gives the simplified law (no force \
                      measurement), ρ ≠ 1 the conventional impedance baseline, which uses the measured contact force. B makes \
                      every mode critically damped. Derivatives of L up to ∂²L/∂q² and J̇_a come from num-dual numbers through \
                      the arm model shared with the plant. {singular} the inverse is \
                      damped (2.3.11, 2.3.14), with the region and the damping relative to {reach}, \
                      so that the defaults suit an arm of any size; the call then returns fmi2Warning with a log line, once per entry into the damped \
                      region. Where the law is undefined (a stretched arm: J loses rank and the self-motion with it, as \
                      fmpy's SSP runner's all-zero first inputs give) the torque is the model's gravity and bias \
                      compensation C + G, with fmi2Warning. Differences from the project's reading (control-laws.md): B is \
                      evaluated as 2K^½(K^-½MK^-½)^½K^½, equal to 2M^½(M^-½KM^-½)^½M^½ but finite where M degenerates. \
                      Master types: {rule} (measurement group q, dq, contact_force, predicted with the contact force held; \
                      reference group xd … d4xd; prediction substeps of at most 0.25 ms)."
                .replace("{arm}", &arm)
                .replace("{singular}", singular_words)
                .replace("{reach}", reach_words)
                .replace("{rule}", input_delay::RULE),
            equations: vec![
                eq("4.6.2", "L(q) = 1 / (nᵀ J D⁻¹ Jᵀ n)", "normalized impulsive force along the surface normal n"),
                eq("4.4.1", "z = N_e ∂L/∂q,  y = [x; z],  J_a = [J; ∂z/∂q]", "augmented task; z_d = 0"),
                eq("4.6.3", "τ = J_aᵀ(B(ẏ_d − J_a q̇) + K(y_d − y)) + C + G + F_f + D J_a⁻¹(ÿ_d − J̇_a q̇)", "simplified law, ρ = 1 (printed J q̈ read as J̇_a q̇)"),
                eq("4.3.6", "τ = (1/ρ) J_aᵀ(B ė + K e) + C + G + F_f + D J_a⁻¹(ÿ_d − J̇_a q̇) + (1/ρ − 1) Jᵀ F_ext", "conventional impedance baseline, M = ρ W⁻¹; F_ext the measured contact force"),
                eq("B", "B = 2 M^½ (M^-½ K M^-½)^½ M^½", "critical damping of every mode; K and B × ρ when scale_with_rho"),
                eq(
                    "2.3.14",
                    "J_a⁻¹ → J_aᵀ(J_a J_aᵀ + αI)⁻¹,  α = α₀R²(1 − σ_min/(σ₀R)) for σ_min < σ₀R",
                    if planar { "damped inverse near a singular J_a; α₀, σ₀ relative to the reach R = Σ link lengths" } else { "damped inverse near a singular J_a; α₀, σ₀ relative to the model's reach R" },
                ),
            ],
            example: if planar {
                "# wire FlexArm (q, dq, contact_force) and CartesianTrajectory (xd ... d4xd, shape = circle) to the inputs,\n\
                 # read tau right after setting the inputs (direct feedthrough), then doStep all units.\n\
                 # See examples/s4_impact.py."
                    .into()
            } else {
                "# wire FlexArm (q, dq, contact_force) and CartesianTrajectory (xd ... d4xd, shape = line) to the inputs,\n\
                 # read tau right after setting the inputs (direct feedthrough), then doStep all units.\n\
                 # See examples/s4_space.py."
                    .into()
            },
        },
    };
    (spec, layout)
}

pub fn spec(joints: usize) -> ModelSpec {
    build(joints).0
}

/// Input groups of [`InputGroups`]: their age decides whether they are predicted.
const MEASUREMENTS: usize = 0;
const REFERENCE: usize = 1;

fn layout_for<const N: usize, const M: usize, A: ControllerModel<N, M>>() -> Layout<M> {
    build_for::<M, A::Kind>(N, None).1
}

/// The law's inputs at one instant: measured q, q̇, contact force and the reference jet x_d … x_d⁽⁴⁾.
type Inputs<const N: usize, const M: usize> = (SVector<f64, N>, SVector<f64, N>, SVector<f64, M>, [SVector<f64, M>; 5]);

/// The controller unit for N joints, with a model of type A (planar by default).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "A: ControllerModel<N, M>")]
pub struct ImpactImpedance<const N: usize, const M: usize = 2, A = ArmParams<N>> {
    #[serde(skip, default = "layout_for::<N, M, A>")]
    layout: Layout<M>,
    law: Option<ImpactLaw<N, M, A>>,
    /// The null rows accepted at the last communication point.
    state: ImpactState<N, M>,
    /// Those of the outputs computed since, committed by the next step.
    pending: Option<ImpactState<N, M>>,
    /// The damped inverse was in use at the last output: warn once per entry.
    damped: bool,
    /// The law was undefined at the last output (fallback torque): warn once per entry.
    undefined: bool,
    inputs: DelayState<N>,
}

impl<const N: usize, const M: usize, A: ControllerModel<N, M>> ImpactImpedance<N, M, A> {
    fn read_law(&self, values: &Values) -> Result<ImpactLaw<N, M, A>, UnitError> {
        let l = &self.layout;
        // A rigid model: the table has no spring rows to read the joint kinds from.
        let model = A::read_with(&l.model, values, &|arm: &mut ArmParams<N>| arm.elastic = SVector::repeat(false))?;
        let mut stiffness = SVector::<f64, N>::zeros();
        for i in 0..N {
            stiffness[i] = finite(values, l.stiffness[i], &format!("K[{}]", i + 1))?;
        }
        let mut normal = SVector::<f64, M>::zeros();
        for k in 0..M {
            normal[k] = finite(values, l.normal[k], &format!("surface.normal[{}]", k + 1))?;
        }
        let law = ImpactLaw {
            model,
            gains: ImpactGains { stiffness, rho: finite(values, l.rho, "rho")?, scale_with_rho: values.flag(l.scale_with_rho) },
            options: ImpactOptions {
                normal,
                damping: Damping::Automatic {
                    alpha0: finite_nonneg(values, l.alpha0, "damping.alpha0")?,
                    sigma0: finite_nonneg(values, l.sigma0, "damping.sigma0")?,
                },
            },
        };
        // Unit length, as the plant's surface.normal: a normal of another length is a slip
        // (a master wiring a different vector), not a choice of scale.
        let n = law.options.normal;
        if (n.norm() - 1.0).abs() > 1e-9 {
            return Err(UnitError::Error(format!("surface.normal = {} is invalid: it must be a unit vector (its length is {})", components(&n), n.norm())));
        }
        law.validate().map_err(UnitError::Error)?;
        Ok(law)
    }

    /// The measured (q, q̇), contact force and reference, predicted to the current time when they
    /// are one step old; a non-finite input is an error naming it.
    fn inputs_now(&self, values: &Values) -> Result<Inputs<N, M>, UnitError> {
        let l = &self.layout;
        let law = self.law.as_ref().ok_or_else(|| UnitError::Error("the controller is not initialized".into()))?;
        let (q, dq) = (finite_inputs::<N>(values, &l.q, "q")?, finite_inputs::<N>(values, &l.dq, "dq")?);
        let force = SVector::<f64, M>::from_fn(|k, _| values.get(l.contact_force[k]));
        if !force.iter().all(|x| x.is_finite()) {
            return Err(UnitError::Error(format!("input contact_force = {} is not finite", components(&force))));
        }
        let mut xd = l.reference.read(values)?;
        let (mut q, mut dq) = (q, dq);
        if let Some(lag) = self.inputs.lag(MEASUREMENTS) {
            let now = ArmState { q, dq, qm: q, dqm: dq };
            let predicted = predict_arm_with_force(&law.model, &now, &self.inputs.held_tau, &force, lag, prediction_substeps(lag)?)
                .map_err(|e| UnitError::Error(format!("cannot predict the measured arm state across the input lag of {lag} s: {e}")))?;
            (q, dq) = (predicted.q, predicted.dq);
        }
        if let Some(lag) = self.inputs.lag(REFERENCE) {
            xd = taylor_shift(&xd, lag);
        }
        Ok((q, dq, force, xd))
    }

    fn command(&self, law: &ImpactLaw<N, M, A>, inputs: &Inputs<N, M>) -> Result<ImpactCommand<N, M>, String> {
        let (q, dq, force, xd) = inputs;
        law.command(&self.state, q, dq, force, &[xd[0], xd[1], xd[2]])
    }

    fn write(&self, values: &mut Values, cmd: &ImpactCommand<N, M>) {
        let l = &self.layout;
        for i in 0..N {
            values.set(l.tau[i], cmd.tau[i]);
        }
        for k in 0..M {
            values.set(l.e_x[k], cmd.error[k]);
        }
        for (j, &vr) in l.z.iter().enumerate() {
            values.set(vr, cmd.y[j + M]);
        }
        values.set(l.impulse_mass, cmd.impulse_mass);
        values.set(l.contact_angle, cmd.contact_angle.to_radians());
        values.set(l.cond_ja, cmd.condition);
        values.set(l.damping, cmd.damping_factor);
    }

    /// Where the law is undefined: the model's C + G (bounded), no self-motion diagnostics.
    fn fallback(&self, values: &mut Values, law: &ImpactLaw<N, M, A>, q: &SVector<f64, N>, dq: &SVector<f64, N>, xd: &SVector<f64, M>) {
        let l = &self.layout;
        let tau = law.model.bias_and_gravity(q, dq);
        let tau = if tau.iter().all(|x| x.is_finite()) { tau } else { SVector::zeros() };
        for i in 0..N {
            values.set(l.tau[i], tau[i]);
        }
        let e = xd - law.model.tip(&law.model.pose(q));
        for k in 0..M {
            values.set(l.e_x[k], e[k]);
        }
        for &vr in &l.z {
            values.set(vr, 0.0);
        }
        values.set(l.impulse_mass, law.impulse_mass(q).filter(|m| m.is_finite()).unwrap_or(0.0));
        values.set(l.contact_angle, 0.0);
        values.set(l.cond_ja, f64::INFINITY);
        values.set(l.damping, 0.0);
    }

    /// Computes and writes the outputs; logs a warning when the damped inverse takes over, or
    /// when the law is undefined and the fallback torque is used.
    fn output(&mut self, values: &mut Values, log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        let law = self.law.clone().ok_or_else(|| UnitError::Error("the controller is not initialized".into()))?;
        let inputs = self.inputs_now(values)?;
        let cmd = match self.command(&law, &inputs) {
            Ok(cmd) => cmd,
            Err(why) => {
                self.fallback(values, &law, &inputs.0, &inputs.1, &inputs.3[0]);
                if !self.undefined {
                    log.push(LogEntry {
                        category: "logStatusWarning",
                        message: format!("the impedance law is undefined at q = {:?} ({why}): the torque compensates the model's C + G only", inputs.0.as_slice()),
                    });
                }
                self.undefined = true;
                let tau = SVector::from_fn(|i, _| values.get(self.layout.tau[i]));
                self.inputs.output_unheld(&tau);
                return Ok(());
            }
        };
        self.undefined = false;
        self.inputs.output(&cmd.tau);
        self.write(values, &cmd);
        if cmd.damped && !self.damped {
            log.push(LogEntry {
                category: "logStatusWarning",
                message: format!(
                    "the augmented Jacobian is near singular (smallest singular value {:.3e}, condition {:.3e}): damped inverse with α = {:.3e}",
                    cmd.sigma_min, cmd.condition, cmd.damping_factor
                ),
            });
        }
        self.damped = cmd.damped;
        self.pending = Some(cmd.state);
        Ok(())
    }

    /// The state before initialization.
    fn fresh(layout: Layout<M>) -> Self {
        Self { layout, law: None, state: ImpactState::default(), pending: None, damped: false, undefined: false, inputs: DelayState::new(InputDelay::Auto, TorqueHold::StepStart) }
    }
}

/// "(x, y, …)" of a vector, for error messages.
fn components<const M: usize>(v: &SVector<f64, M>) -> String {
    let parts: Vec<String> = v.iter().map(|x| x.to_string()).collect();
    format!("({})", parts.join(", "))
}

impl<const N: usize, const M: usize, A: ControllerModel<N, M>> Unit for ImpactImpedance<N, M, A> {
    fn spec_for(joints: usize) -> ModelSpec {
        build_for::<M, A::Kind>(joints, None).0
    }
    fn new() -> Self {
        Self::fresh(layout_for::<N, M, A>())
    }
    fn initialize(&mut self, values: &mut Values, _start_time: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        // A fresh state, keeping the layout (rebuilding the table is not free).
        let mut next = Self::fresh(self.layout.clone());
        next.law = Some(next.read_law(values)?);
        // The law's torque jumps at contact, which an extrapolated hold would overshoot.
        next.inputs = DelayState::new(input_delay::read(values, next.layout.input_delay_steps)?, TorqueHold::StepStart);
        next.output(values, log)?;
        *self = next;
        Ok(())
    }
    fn update_outputs(&mut self, values: &mut Values, _time: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        self.output(values, log)
    }
    fn inputs_set(&mut self, value_references: &[u32]) {
        self.layout.input_groups.note(&mut self.inputs.age, value_references);
    }
    fn parameters_changed(&mut self, values: &Values) -> Result<(), UnitError> {
        self.law = Some(self.read_law(values)?);
        Ok(())
    }
    fn step(&mut self, values: &mut Values, _time: f64, step_size: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        // The state committed below may come from the last read; inputs set since then are
        // checked all the same, so that a bad one fails this step as in the other controllers.
        self.inputs_now(values)?;
        if self.pending.is_none() {
            // The master stepped without reading: take the rows of this instant all the same.
            let mut scratch = values.clone();
            self.output(&mut scratch, log)?;
        }
        if let Some(state) = self.pending.take() {
            self.state = state;
        }
        let held = self.inputs.held_over_step(SVector::from_fn(|i, _| values.get(self.layout.tau[i])));
        self.inputs.stepped(step_size, held);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn initializes_at_the_default_pose_and_refuses_bad_parameters() {
        let (spec, layout) = build(3);
        let mut values = spec.start_values();
        let mut unit = ImpactImpedance::<3>::new();
        let mut log = Vec::new();
        unit.initialize(&mut values, 0.0, &mut log).unwrap();
        // At rest on the reference: no torque (g = 0), z and L finite.
        for &vr in &layout.tau {
            assert!(values.get(vr).abs() < 1e-6, "tau = {}", values.get(vr));
        }
        assert!(values.get(layout.impulse_mass) > 0.0);
        unit.step(&mut values, 0.0, 1e-3, &mut log).unwrap();
        // Near the singular J_a of the thesis circle (tip near (1, 0); a configuration the S4 run
        // passes at t = 3.1 s): the damped inverse takes over, with one warning, finite torques.
        let mut near = values.clone();
        for (i, q) in [3.120214181716, -3.094773444322, -0.04263884350559].into_iter().enumerate() {
            near.set(layout.q[i], q);
        }
        log.clear();
        unit.update_outputs(&mut near, 1e-3, &mut log).unwrap();
        assert!(near.get(layout.damping) > 0.0, "damping {}", near.get(layout.damping));
        assert!(layout.tau.iter().all(|&vr| near.get(vr).is_finite()));
        assert_eq!(log.iter().filter(|e| e.category == "logStatusWarning").count(), 1, "{log:?}");
        unit.update_outputs(&mut near, 1e-3, &mut log).unwrap();
        assert_eq!(log.len(), 1, "warned again without leaving the damped region: {log:?}");
        // fmpy's SSP runner's first step: every input 0 (a stretched arm, where the law is
        // undefined): a bounded torque and one warning, not an error.
        let mut zeros = values.clone();
        for vr in layout.q.iter().chain(&layout.dq).copied().chain(layout.reference.all()) {
            zeros.set(vr, 0.0);
        }
        log.clear();
        let mut exact = unit.clone();
        let all: Vec<u32> = layout.q.iter().chain(&layout.dq).copied().chain(layout.reference.all()).collect();
        exact.inputs_set(&all);
        exact.update_outputs(&mut zeros, 1e-3, &mut log).unwrap();
        assert!(layout.tau.iter().all(|&vr| zeros.get(vr).is_finite()));
        assert!(log.iter().any(|e| e.category == "logStatusWarning" && e.message.contains("undefined")), "{log:?}");
        // Read as one step old (a Jacobi master), the zeros are predicted just off the
        // singularity: the damped inverse (already warned about above), a bounded torque.
        unit.update_outputs(&mut zeros, 1e-3, &mut log).unwrap();
        let peak = layout.tau.iter().map(|&vr| zeros.get(vr).abs()).fold(0.0, f64::max);
        assert!(peak.is_finite() && peak < 1e5, "|tau| = {peak}");
        assert!(zeros.get(layout.damping) > 0.0);
        let mut bad = spec.start_values();
        bad.set(layout.rho, -1.0);
        let e = ImpactImpedance::<3>::new().initialize(&mut bad, 0.0, &mut log).unwrap_err();
        assert!(e.to_string().contains("rho"), "{e}");
        let mut bad = spec.start_values();
        bad.set(layout.model.planar().unwrap().mass[1], 0.0);
        let e = ImpactImpedance::<3>::new().initialize(&mut bad, 0.0, &mut log).unwrap_err();
        assert!(e.to_string().contains("model.link[2].mass"), "{e}");
    }
}
