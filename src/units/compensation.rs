//! FlexCompensation: the chapter-6 controller (joints rigid or elastic; the redundancy resolved
//! to cancel the torsion of the elastic joints) as a co-simulation unit, for a planar arm (tip
//! task m = 2) or, in a URDF build, the robot's arm in space (the tip position, m = 3); one unit
//! over [`ControllerModel`], as [`super::hybrid`]. See [`crate::control::compensation`] for the law.
//!
//! `tau` and the diagnostics are direct-feedthrough outputs computed in `update_outputs` from
//! the current inputs and the controller state (γ, γ̇; in the direct approach ξ_p, ξ̇_p) at the
//! same instant. `step` advances that state over the communication step with the project's
//! DOPRI5, under the torque the unit last output (what the plant receives over the step).
//!
//! The table cannot depend on which joints are elastic (a parameter), so the per-elastic-joint
//! diagnostics are indexed by joint: `q_md[i]`, `gamma[i]`, `torsion[i]` are 0 for a rigid joint
//! i; `xi_p[k]` has one entry per redundant degree of freedom, k = 1 … N − m.
use super::arm_table::ArmRow;
use super::checks::{finite_inputs, finite_nonneg, item};
use super::controller_model::{ControllerModel, ModelKind, ModelTable, Planar};
use super::input_delay::{self, InputGroups, prediction_substeps};
use super::reference::{AXES, ReferenceInputs};
use super::table::standard_log_categories;
use super::{DefaultExperiment, Enumeration, LogEntry, ModelSpec, TableBuilder, Unit, UnitDoc, UnitError, Values, Variability};
use crate::arm::spatial::RobotDescription;
use crate::arm::{ArmParams, ArmState};
use crate::control::delay::{DelayState, InputDelay, ReferenceHistory, TorqueHold, predict_arm};
use crate::control::compensation::{AutoDamping, Compensation, CompensationCommand, CompensationLaw, CompensationState, Gains, JacobianDamping, MotorLaw, Options, Secondary};
use crate::solver::SolverOptions;
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// Value references of the table, kept from the function that builds it.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout<const M: usize = 2> {
    pub beta_p: u32,
    pub beta_v: u32,
    pub k_pm: u32,
    pub k_vm: u32,
    pub approach: u32,
    pub motor_law: u32,
    pub compensation: u32,
    pub alpha0: u32,
    pub h0: u32,
    pub jacobian_alpha0: u32,
    pub jacobian_w0: u32,
    pub jacobian_self_motion: u32,
    pub secondary: u32,
    pub lambda: u32,
    pub secondary_damping: u32,
    pub solver_rtol: u32,
    pub solver_atol: u32,
    pub input_delay_steps: u32,
    pub torque_hold: u32,
    /// The controller's own copy of the arm (`model.*`).
    pub model: ModelTable,
    pub q: Vec<u32>,
    pub dq: Vec<u32>,
    pub qm: Vec<u32>,
    pub dqm: Vec<u32>,
    pub reference: ReferenceInputs<M>,
    pub input_groups: InputGroups,
    pub tau: Vec<u32>,
    pub e_x: [u32; M],
    pub q_md: Vec<u32>,
    pub gamma: Vec<u32>,
    pub xi_p: Vec<u32>,
    /// `A[i,k]`, row-major over joints i and redundant coordinates k.
    pub coupling: Vec<u32>,
    pub damping: u32,
    pub measure: u32,
    pub torsion: Vec<u32>,
}

pub fn approach() -> Enumeration {
    Enumeration::new(
        "CompensationApproach",
        "How the self-motion that cancels the torsion is found",
        &[("indirect", 1, "γ from 6.4.18, ξ_p from the damped least squares 6.5.5"), ("direct", 2, "ξ_p from the differential equation 6.4.9-6.4.14")],
    )
}

pub fn motor_law() -> Enumeration {
    Enumeration::new(
        "MotorLaw",
        "The motor law of the elastic joints",
        &[("compensate", 1, "6.4.5: no spring term, the self-motion cancels the torsion"), ("cancel_spring", 2, "6.4.4: + K_t(q_m - q_l) cancels the spring torque (baseline)")],
    )
}

pub fn secondary() -> Enumeration {
    Enumeration::new(
        "SecondaryCriterion",
        "What the redundancy left over by the compensation (r > s) does (6.6.2)",
        &[("minimum_norm", 1, "σ = 0"), ("self_motion", 2, "σ = Pᵀ(−λ q − κ q̇): joint range and damping of the remaining self-motion")],
    )
}

/// The controller's model: which joints are elastic, their K_t and rotor inertias; no spring
/// damping or friction (the law's q_l⁽³⁾ assumes none). A spatial model has the robot's
/// geometry, inertia and gravity in place of the first and last groups, and these drive rows.
const MODEL_ROWS: &[&[ArmRow]] = {
    use ArmRow::*;
    &[&[Length, Mass, Com, Inertia], &[Elastic, Stiffness, MotorInertia], &[Gravity]]
};

/// The planar table.
pub fn build(joints: usize) -> (ModelSpec, Layout) {
    build_for::<2, Planar>(joints, None)
}

/// The table for a model of kind `K` (task dimension M); `robot` as in [`ModelKind`].
pub fn build_for<const M: usize, K: ModelKind<M>>(joints: usize, robot: Option<&RobotDescription>) -> (ModelSpec, Layout<M>) {
    let n = joints;
    // Degrees of redundancy: one ξ_p and one column of A each.
    let r = n.saturating_sub(M);
    // The parameter descriptions and the summary in the words of the model's kind; the planar
    // ones are those the planar FMU has always had.
    let planar = K::PLANAR;
    let reach_words = if planar { "the sum of the link lengths" } else { "the stretched chain's length" };
    let mut b = TableBuilder::new();
    let g = Gains::THESIS;
    let o = Options::default();
    let tunable = Variability::Tunable;
    let gain = |b: &mut TableBuilder, name: &str, unit: &'static str, start: f64, what: &str| b.parameter(name, Some(unit), start, what).min(0.0).variability(tunable).vr();
    let beta_p = gain(&mut b, "beta_p", "1/s2", g.beta_p, "Cartesian position gain β_p (6.4.1, 6.4.2)");
    let beta_v = gain(&mut b, "beta_v", "1/s", g.beta_v, "Cartesian velocity gain β_v (6.4.1, 6.4.2)");
    let k_pm = gain(&mut b, "K_pm", "1/s2", g.k_pm, "Motor position gain K_pm (6.4.5, 6.4.18)");
    let k_vm = gain(&mut b, "K_vm", "1/s", g.k_vm, "Motor velocity gain K_vm (6.4.5, 6.4.18)");
    let approach_vr = b.enumeration_parameter("approach", &approach(), 1, "Compensation approach").vr();
    let motor_law_vr = b.enumeration_parameter("motor_law", &motor_law(), 1, "Motor law").vr();
    let compensation = b.boolean_parameter("compensation", true, "true: the self-motion cancels the torsion; false: ξ = 0 (minimum joint acceleration), the baselines").vr();
    let alpha0 = gain(&mut b, "alpha0", "1", o.damping.alpha0, "Largest damping α₀ of the solve for ξ_p (2.3.14); 0 = plain pseudo-inverse");
    let h0 = gain(&mut b, "h0", "1", o.damping.h0, "The damping acts below this measure h₀ of A (h = sqrt(det(A Aᵀ)), or its smallest singular value for r < s)");
    let jacobian_alpha0 = gain(
        &mut b,
        "jacobian.alpha0",
        "1",
        o.jacobian_damping.alpha0_relative,
        &format!("Largest damping of J⁺ near a kinematic singularity, relative to the reach R ({reach_words}): α₀ = jacobian.alpha0·R² [m²] is added to J Jᵀ (default 0.01/9: 0.01 m² on the 3 m thesis arm)"),
    );
    let jacobian_w0 = gain(
        &mut b,
        "jacobian.w0",
        "1",
        o.jacobian_damping.w0_relative,
        &format!(
            "Kinematic singular region, relative to the reach R ({reach_words}): below the manipulability w₀ = (jacobian.w0·R)^m, w = sqrt(det(J Jᵀ)), m the task dimension, J⁺ is damped (jacobian.alpha0) and so is the self-motion (jacobian.self_motion) (default √0.35/3 = 0.1972: 0.35 m² on the 3 m thesis arm{}",
            if planar { "). At the defaults the S6 arm driven into its stretched pose keeps |tau| below 1e4 N.m" } else { " in the plane; for the tip position w and w₀ are in m³)" }
        ),
    );
    let jacobian_self_motion = gain(
        &mut b,
        "jacobian.self_motion",
        "1/s",
        o.jacobian_damping.self_motion,
        "Self-motion damping k_s in the kinematic singular region: the resolved acceleration gets −k_s(1 − w²/w₀²)²(I − J*J) q̇ (0: none)",
    );
    let secondary_vr = b.enumeration_parameter("secondary", &secondary(), 1, "Secondary criterion for r > s").vr();
    let lambda = gain(&mut b, "lambda", "1/s2", 0.0, "Gain λ of the joint-range term of the secondary criterion");
    let secondary_damping = gain(&mut b, "secondary.damping", "1/s", 5.0, "Damping κ of the remaining self-motion in the secondary criterion");
    let input_delay_steps = input_delay::add_parameter(&mut b);
    let torque_hold = input_delay::add_hold_parameter(&mut b);
    let model = K::add(&mut b, n, robot, MODEL_ROWS);
    // The planar default is the thesis' chapter-6 arm: joints 1 … N−1 rigid, the last elastic
    // (a robot's model has the robot file's drives).
    if let ModelTable::Planar(arm) = &model {
        for (i, &vr) in arm.elastic.iter().enumerate() {
            b.set_start(vr, if i + 1 == n { 1.0 } else { 0.0 });
        }
    }

    let (pose, start_tip) = K::start_pose(n, robot);
    let per_joint = |b: &mut TableBuilder, name: &str, unit: &'static str, display: &'static str, start: &dyn Fn(usize) -> f64, what: &str| -> Vec<u32> {
        (0..n).map(|i| b.input(format!("{name}[{}]", i + 1), Some(unit), start(i), format!("{what} {}", i + 1)).display_unit(display).vr()).collect()
    };
    let q = per_joint(&mut b, "q", "rad", "deg", &|i| pose[i], "Measured link angle of joint");
    let dq = per_joint(&mut b, "dq", "rad/s", "deg/s", &|_| 0.0, "Measured link rate of joint");
    let qm = per_joint(&mut b, "qm", "rad", "deg", &|i| pose[i], "Measured motor angle of joint");
    let dqm = per_joint(&mut b, "dqm", "rad/s", "deg/s", &|_| 0.0, "Measured motor rate of joint");
    let reference = ReferenceInputs::add(&mut b, start_tip);
    let measurements: Vec<u32> = q.iter().chain(&dq).chain(&qm).chain(&dqm).copied().collect();
    let references: Vec<u32> = reference.all().collect();
    let input_groups = InputGroups::new(&[&measurements, &references]);
    let inputs: Vec<u32> = measurements.iter().chain(&references).copied().collect();
    let out = |b: &mut TableBuilder, name: &str, count: usize, unit: &'static str, display: Option<&'static str>, what: &str| -> Vec<u32> {
        (1..=count)
            .map(|i| {
                let row = b.output(format!("{name}[{i}]"), Some(unit), format!("{what} {i}")).depends_on(&inputs);
                match display {
                    Some(d) => row.display_unit(d).vr(),
                    None => row.vr(),
                }
            })
            .collect()
    };
    let tau = out(&mut b, "tau", n, "N.m", None, "Torque: on the link for a rigid joint (6.4.1), of the motor for an elastic one (6.4.4/6.4.5); joint");
    let e_x = std::array::from_fn(|k| b.output(format!("e_x[{}]", k + 1), Some("m"), format!("Tip error x_d − Λ(q_l), {} component", AXES[k])).depends_on(&inputs).vr());
    let q_md = out(&mut b, "q_md", n, "rad", Some("deg"), "Desired motor angle (6.4.2; 0 for a rigid joint) of joint");
    let gamma = out(&mut b, "gamma", n, "rad", Some("deg"), "State γ of 6.4.18 (0 for a rigid joint) of joint");
    let xi_p = out(&mut b, "xi_p", r, "rad/s2", None, "Self-motion coordinate ξ_p (ξ = P ξ_p), component");
    let coupling = (1..=n)
        .flat_map(|i| (1..=r).map(move |k| (i, k)))
        .map(|(i, k)| {
            b.output(format!("A[{i},{k}]"), Some("kg.m2"), format!("Coupling A = [D21 D22] P, row of joint {i} (0 if rigid), column {k}: how self-motion k moves that joint's torque"))
                .depends_on(&inputs)
                .vr()
        })
        .collect();
    let damping = b.output("damping", Some("1"), "Damping α of the solve for ξ_p (2.3.14)").depends_on(&inputs).vr();
    let measure = b.output("measure", Some("1"), "Measure h of A = [D21 D22] P: sqrt(det(A Aᵀ)), or the smallest singular value for r < s").depends_on(&inputs).vr();
    let torsion = out(&mut b, "torsion", n, "rad", Some("deg"), "Torsion q_m − q_l (0 for a rigid joint) of joint");
    // Added after the rest, so that the earlier value references stay as they were.
    let solver_rtol = b
        .parameter("solver.rtol", Some("1"), o.solver.rtol, "Relative tolerance of the DOPRI5 that advances the controller states inside doStep, with the model's prediction of the plant under the held torque")
        .min(0.0)
        .vr();
    let solver_atol = b.parameter("solver.atol", Some("1"), o.solver.atol, "Absolute tolerance of that integration (on angles in rad and rates in rad/s alike)").min(0.0).vr();

    let layout = Layout {
        beta_p, beta_v, k_pm, k_vm, approach: approach_vr, motor_law: motor_law_vr, compensation, alpha0, h0, jacobian_alpha0, jacobian_w0, jacobian_self_motion,
        secondary: secondary_vr, lambda, secondary_damping, solver_rtol, solver_atol, input_delay_steps, torque_hold, model, q, dq, qm, dqm, reference, input_groups, tau, e_x, q_md, gamma, xi_p, coupling, damping, measure, torsion,
    };
    let eq = |n: &str, f: &str, e: &str| (n.to_string(), f.to_string(), e.to_string());
    let spec = ModelSpec {
        model_identifier: "FlexCompensation".into(),
        model_name: "FlexCompensation".into(),
        description: format!(
            "Redundancy resolution that cancels the torsion of the elastic joints of {} with rigid and elastic joints (Lin 1993, ch. 6)",
            if planar { "a planar arm".to_string() } else { format!("the {},", K::arm_words(n, robot)) }
        ),
        variables: b.finish(),
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 6.0, tolerance: o.solver.rtol, step_size: 1e-3 },
        log_categories: standard_log_categories(false),
        // The master's tolerance is for the FMU's own integration, as in the plant.
        tolerance_parameter: Some(layout.solver_rtol),
        doc: UnitDoc {
            summary: "The controller of chapter 6 of Z. Lin's thesis for {arm} whose joints are each rigid or \
                      elastic ({elastic}). Rigid joints get the link torque 6.4.1, elastic joints a desired motor \
                      angle 6.4.2 and the motor law 6.4.5 (or the baseline 6.4.4 that cancels the spring torque). The r = N − {m} \
                      redundant degrees of freedom are used to cancel the torsion: indirectly through the state γ of 6.4.18 and \
                      the damped least-squares solve 6.5.5 of A ξ_p = K_t γ with A = [D21 D22] P, or directly through 6.4.14. \
                      The damping α = α₀(1 − h/h₀) guards the algorithmic singularities A → 0. With rigid joints the model's \
                      q̈_l and q_l⁽³⁾ depend on the controller's own rigid-joint torque: it is computed on jets first and \
                      differentiated through exactly (6.7). {vanishes}See \
                      control::compensation for the proofs and the reading of the OCR's equations. Diagnostics per elastic \
                      joint are indexed by joint (0 for rigid joints). Near a kinematic singularity (w = sqrt(det(J Jᵀ)) < \
                      w₀ = (jacobian.w0·R)^m, R the reach, {reach}, m the task dimension) J⁺ becomes the DLS Jᵀ(J Jᵀ + α_J I)⁻¹ \
                      with α_J = jacobian.alpha0·R²·(1 − w²/w₀²)² and the \
                      resolved acceleration gets the self-motion damping −jacobian.self_motion·(1 − w²/w₀²)²(I − J*J) q̇_l: \
                      with ξ = 0 nothing else removes self-motion velocity, and an arm driven into a stretched pose would \
                      whirl round it{whirl}. This is reported with fmi2Warning, as is α₀ = 0 near A = 0. Master types: {rule} (measurement group q, dq, qm, dqm; \
                      reference group xd … d4xd; the prediction uses substeps of at most 0.25 ms)."
                .replace("{rule}", input_delay::RULE)
                .replace("{arm}", &if planar { "an N-joint planar arm".to_string() } else { format!("the {}, the tip position as the task,", K::arm_words(n, robot)) })
                .replace("{elastic}", if planar { "model.joint[i].elastic" } else { "model.joint[i].elastic; the defaults are the robot file's drives" })
                .replace("{m}", &M.to_string())
                .replace(
                    "{vanishes}",
                    if planar {
                        "On the thesis arm (link 3's mass at its tip) A vanishes identically (the elastic joint's inertia row is a \
                         combination of J's rows), so the compensation changes nothing there; it acts when the mass is away from \
                         the tip. A is also ∝ sin q₂. "
                    } else {
                        "A vanishes where an elastic joint's inertia row is a combination of J's rows (on the planar thesis arm, \
                         with link 3's mass at its tip, identically): the compensation needs mass away from the tips; the \
                         output A[i,k] shows its authority along a run. "
                    },
                )
                .replace("{reach}", reach_words)
                .replace(
                    "{whirl}",
                    if planar { " (|τ| reached 1e19 N·m with the former w₀ = 0.05 m²; at the defaults it stays below 1e4 N·m and the arm comes to rest)" } else { "" },
                ),
            equations: vec![
                eq("6.4.1", "τ_l1 = [D11 D12]{J⁺(ẍ_d + β_v ė + β_p e − J̇ q̇_l) + N ξ} + C_1 + G_1", "rigid joints"),
                eq("6.4.2", "q_md = K_t⁻¹{[D21 D22]{J⁺(…) + N ξ} + C_2 + G_2 + K_t q_l2}", "elastic joints; rows include the rigid rotors' D_mr"),
                eq("6.4.5", "τ_m = D_mf(q̈_md + K_vm(q̇_md − q̇_m) + K_pm(q_md − q_m))", "motor law, no spring term"),
                eq("6.4.4", "τ_m = 6.4.5 + K_t(q_m − q_l2)", "baseline that cancels the spring torque"),
                eq("6.4.18", "γ̈ + K_vm γ̇ + K_pm γ = D_mf⁻¹ K_t (q_m − q_l2)", "indirect approach"),
                eq("6.5.5", "ξ_p = (αI + AᵀA)⁻¹ Aᵀ K_t γ,  ξ = P ξ_p,  A = [D21 D22] P", "DLS; α = α₀(1 − h/h₀) for h < h₀"),
                eq("6.4.14", "Ψ₁ ξ̈_p + Ψ₂ ξ̇_p + Ψ₃ ξ_p = Γ", "direct approach, same DLS"),
            ],
            example: if planar {
                "# wire FlexArm (q, dq, qm, dqm) and CartesianTrajectory (xd ... d4xd) to the inputs; set the\n\
                 # model.joint[i].elastic flags like the plant's joint[i].elastic. See examples/s6_line.py."
                    .into()
            } else {
                "# wire FlexArm (q, dq, qm, dqm) and CartesianTrajectory (xd ... d4xd, in 3-D) of the same robot's build to\n\
                 # the inputs; the model.* start values are the robot's, as the plant's. See examples/s6_space.py."
                    .into()
            },
        },
    };
    (spec, layout)
}

pub fn spec(joints: usize) -> ModelSpec {
    build(joints).0
}

fn layout_for<const N: usize, const M: usize, A: ControllerModel<N, M>>() -> Layout<M> {
    build_for::<M, A::Kind>(N, None).1
}

/// The controller unit for N joints, with a model of type A (planar by default).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "A: ControllerModel<N, M>")]
pub struct FlexCompensation<const N: usize, const M: usize = 2, A = ArmParams<N>> {
    /// Derived from the table, so never part of a saved state.
    #[serde(skip, default = "layout_for::<N, M, A>")]
    layout: Layout<M>,
    law: Option<CompensationLaw<N, M, A>>,
    state: Option<CompensationState<N>>,
    inputs: DelayState<N>,
    reference_history: ReferenceHistory<M>,
    /// Warned about a damped J⁺ / an undamped A solve: warn again only after leaving.
    warned_jacobian: bool,
    warned_undamped: bool,
}

impl<const N: usize, const M: usize, A: ControllerModel<N, M>> FlexCompensation<N, M, A> {
    fn read_delay(&self, values: &Values) -> Result<DelayState<N>, UnitError> {
        Ok(DelayState::new(input_delay::read(values, self.layout.input_delay_steps)?, input_delay::read_hold(values, self.layout.torque_hold)?))
    }

    fn read_law(&self, values: &Values) -> Result<CompensationLaw<N, M, A>, UnitError> {
        let l = &self.layout;
        let model = A::read(&l.model, values)?;
        let gains = Gains {
            beta_p: finite_nonneg(values, l.beta_p, "beta_p")?,
            beta_v: finite_nonneg(values, l.beta_v, "beta_v")?,
            k_pm: finite_nonneg(values, l.k_pm, "K_pm")?,
            k_vm: finite_nonneg(values, l.k_vm, "K_vm")?,
        };
        let compensation = match (values.flag(l.compensation), item(values, l.approach, "approach", &approach())?) {
            (false, _) => Compensation::Off,
            (true, 1) => Compensation::Indirect,
            (true, _) => Compensation::Direct,
        };
        let motor_law = match item(values, l.motor_law, "motor_law", &motor_law())? {
            1 => MotorLaw::Compensate,
            _ => MotorLaw::CancelSpring,
        };
        // The gains are validated whether or not the criterion uses them.
        let (lambda, secondary_damping) = (finite_nonneg(values, l.lambda, "lambda")?, finite_nonneg(values, l.secondary_damping, "secondary.damping")?);
        let secondary = match item(values, l.secondary, "secondary", &secondary())? {
            1 => Secondary::Zero,
            _ => Secondary::SelfMotion { lambda, damping: secondary_damping },
        };
        let options = Options {
            compensation,
            motor_law,
            damping: AutoDamping { alpha0: finite_nonneg(values, l.alpha0, "alpha0")?, h0: finite_nonneg(values, l.h0, "h0")? },
            jacobian_damping: JacobianDamping {
                alpha0_relative: finite_nonneg(values, l.jacobian_alpha0, "jacobian.alpha0")?,
                w0_relative: finite_nonneg(values, l.jacobian_w0, "jacobian.w0")?,
                self_motion: finite_nonneg(values, l.jacobian_self_motion, "jacobian.self_motion")?,
            },
            secondary,
            solver: SolverOptions { rtol: finite_nonneg(values, l.solver_rtol, "solver.rtol")?, atol: finite_nonneg(values, l.solver_atol, "solver.atol")?, ..Options::default().solver },
            ..Options::default()
        };
        let law = CompensationLaw { model, gains, options };
        law.validate().map_err(UnitError::Error)?;
        Ok(law)
    }

    fn measured(&self, values: &Values) -> Result<ArmState<f64, N>, UnitError> {
        let l = &self.layout;
        Ok(ArmState {
            q: finite_inputs(values, &l.q, "q")?,
            dq: finite_inputs(values, &l.dq, "dq")?,
            qm: finite_inputs(values, &l.qm, "qm")?,
            dqm: finite_inputs(values, &l.dqm, "dqm")?,
        })
    }

    fn parts(&self) -> Result<(&CompensationLaw<N, M, A>, &CompensationState<N>), UnitError> {
        match (&self.law, &self.state) {
            (Some(law), Some(state)) => Ok((law, state)),
            _ => Err(UnitError::Error("the controller is not initialized".into())),
        }
    }

    fn command(&self, values: &Values) -> Result<CompensationCommand<N, M>, UnitError> {
        let (law, state) = self.parts()?;
        let mut meas = self.measured(values)?;
        let mut xd = self.layout.reference.read(values)?;
        // Inputs one step old (a Jacobi master) are predicted to the current time.
        if let Some(lag) = self.inputs.lag(MEASUREMENTS) {
            meas = predict_arm(&law.model, &meas, &self.inputs.held_tau, lag, prediction_substeps(lag)?)
                .map_err(|e| UnitError::Error(format!("cannot predict the measured arm state across the input lag of {lag} s: {e}")))?;
        }
        if let Some(lag) = self.inputs.lag(REFERENCE) {
            xd = self.reference_history.shift(&xd, lag);
        }
        law.command(state, &meas, &xd).map_err(|e| UnitError::Error(format!("{e} (q = {:?})", meas.q.as_slice())))
    }

    fn output(&mut self, values: &mut Values, log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        let mut cmd = self.command(values)?;
        cmd.tau = self.inputs.output(&cmd.tau);
        let (law, _) = self.parts()?;
        let alpha0 = law.options.damping.alpha0;
        let h0 = law.options.damping.h0;
        let compensating = law.options.compensation != Compensation::Off;
        let l = &self.layout;
        for i in 0..N {
            values.set(l.tau[i], cmd.tau[i]);
            let (q_md, gamma, torsion) = if law.model.drive(i).elastic { (cmd.q_md[i], cmd.gamma[i], cmd.torsion[i]) } else { (0.0, 0.0, 0.0) };
            values.set(l.q_md[i], q_md);
            values.set(l.gamma[i], gamma);
            values.set(l.torsion[i], torsion);
        }
        for (k, &vr) in l.xi_p.iter().enumerate() {
            values.set(vr, cmd.xi_p[k]);
        }
        let r = l.xi_p.len();
        for (index, &vr) in l.coupling.iter().enumerate() {
            values.set(vr, cmd.coupling[(index / r, index % r)]);
        }
        for (&vr, &e) in l.e_x.iter().zip(cmd.e_x.iter()) {
            values.set(vr, e);
        }
        values.set(l.damping, cmd.damping);
        values.set(l.measure, cmd.measure);
        if cmd.jacobian_damped && !self.warned_jacobian {
            log.push(LogEntry {
                category: "logStatusWarning",
                message: format!("near a kinematic singularity (manipulability {:.3e} m²): J⁺ damped with α = {:.3e}", cmd.manipulability, cmd.jacobian_damping),
            });
        }
        self.warned_jacobian = cmd.jacobian_damped;
        let undamped = alpha0 == 0.0 && cmd.measure < h0 && compensating;
        if undamped && !self.warned_undamped {
            log.push(LogEntry {
                category: "logStatusWarning",
                message: format!("alpha0 = 0: the solve for ξ_p is undamped near the algorithmic singularity A → 0 (h = {:.3e} < h0 = {h0})", cmd.measure),
            });
        }
        self.warned_undamped = undamped;
        Ok(())
    }
}

/// Input groups of [`InputGroups`]: their age decides whether they are predicted.
const MEASUREMENTS: usize = 0;
const REFERENCE: usize = 1;

impl<const N: usize, const M: usize, A: ControllerModel<N, M>> Unit for FlexCompensation<N, M, A> {
    fn spec_for(joints: usize) -> ModelSpec {
        build_for::<M, A::Kind>(joints, None).0
    }
    fn new() -> Self {
        Self { layout: layout_for::<N, M, A>(), law: None, state: None, inputs: DelayState::new(InputDelay::Auto, TorqueHold::StepStart), reference_history: ReferenceHistory::default(), warned_jacobian: false, warned_undamped: false }
    }
    fn initialize(&mut self, values: &mut Values, _start_time: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        let law = self.read_law(values)?;
        let delay = self.read_delay(values)?;
        let meas = self.measured(values)?;
        let state = law.initial_state(&meas.q).map_err(|e| UnitError::Error(format!("{e} at the start configuration")))?;
        let mut next = Self {
            layout: self.layout.clone(),
            law: Some(law),
            state: Some(state),
            reference_history: ReferenceHistory::new(delay.hold),
            inputs: delay,
            warned_jacobian: false,
            warned_undamped: false,
        };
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
        let law = self.read_law(values)?;
        self.law = Some(law);
        Ok(())
    }
    fn step(&mut self, values: &mut Values, _time: f64, step_size: f64, _log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        // At doStep the inputs are those of the step's start, for either kind of master.
        let meas = self.measured(values)?;
        let held = self.inputs.held_over_step(SVector::from_fn(|i, _| values.get(self.layout.tau[i])));
        let (law, state) = self.parts()?;
        let next = law.advance(state, &meas, &held, step_size).map_err(|e| UnitError::Discard(format!("{e}")))?;
        self.state = Some(next);
        self.inputs.stepped(step_size, held);
        let reference = &self.layout.reference;
        self.reference_history.stepped(|| reference.top(values), step_size);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn initializes_steps_and_names_bad_parameters() {
        let (spec, layout) = build(3);
        let mut values = spec.start_values();
        let mut unit = FlexCompensation::<3>::new();
        let mut log = Vec::new();
        unit.initialize(&mut values, 0.0, &mut log).unwrap();
        for &vr in &layout.tau {
            assert!(values.get(vr).abs() < 1e-9, "at rest on the path: tau = {}", values.get(vr));
        }
        unit.step(&mut values, 0.0, 1e-3, &mut log).unwrap();
        let bytes = postcard::to_allocvec(&unit).unwrap();
        let back: FlexCompensation<3> = postcard::from_bytes(&bytes).unwrap();
        assert_eq!(postcard::to_allocvec(&back).unwrap(), bytes);
        let mut bad = spec.start_values();
        bad.set(layout.k_pm, f64::NAN);
        let e = FlexCompensation::<3>::new().initialize(&mut bad, 0.0, &mut log).unwrap_err();
        assert!(e.to_string().contains("K_pm"), "{e}");
        let mut bad = spec.start_values();
        bad.set(layout.approach, 7.0);
        assert!(FlexCompensation::<3>::new().initialize(&mut bad, 0.0, &mut log).unwrap_err().to_string().contains("approach"));
        let mut bad = spec.start_values();
        bad.set(layout.solver_rtol, -1e-8);
        assert!(FlexCompensation::<3>::new().initialize(&mut bad, 0.0, &mut log).unwrap_err().to_string().contains("solver.rtol"));
        let mut bad = spec.start_values();
        bad.set(layout.solver_rtol, 0.0);
        bad.set(layout.solver_atol, 0.0);
        let e = FlexCompensation::<3>::new().initialize(&mut bad, 0.0, &mut log).unwrap_err().to_string();
        assert!(e.contains("solver.rtol") && e.contains("solver.atol"), "{e}");
    }
}
