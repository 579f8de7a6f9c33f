//! HybridCartesianJoint: the chapter-5 controller (elastic joints; a rigid joint gets the link
//! level's torque directly, see [`crate::control::hybrid`]) as a co-simulation unit,
//! for a planar arm (tip task m = 2) or, in a URDF build, the robot's arm in space (the tip
//! position, m = 3); one unit over [`ControllerModel`]. See [`crate::control::hybrid`] for the law.
//!
//! Timing: `tau` and the `q_md` family are direct-feedthrough outputs, computed in
//! `update_outputs` from the current inputs and the controller state (q_ld, q̇_ld) at the same
//! instant. `step` integrates (q_ld, q̇_ld) over the communication step with classical RK4
//! (⌈h / generator.max_step⌉ substeps); inside the step the reference is the Taylor polynomial
//! of x_d built from the sampled x_d … x_d⁽⁴⁾ at the step's start (x_d error O(h⁵)): the inputs
//! are only known at communication points and the trajectory supplies the derivatives exactly.
//! After a step the FMI layer asks for `update_outputs` before the next getter, so the outputs
//! are computed once per communication point, from the inputs the master has just set — or,
//! for a Jacobi master, which reads them before setting any input, from the inputs of the
//! step's start predicted to its end (`input_delay_steps`, [`super::input_delay`]).
use super::{DefaultExperiment, LogEntry, ModelSpec, TableBuilder, Unit, UnitDoc, UnitError, Values, Variability, table::standard_log_categories};
use super::arm_table::ArmRow;
use super::controller_model::{ControllerModel, ModelKind, ModelTable, Planar};
use super::checks::{choice, finite_inputs, finite_nonneg, finite_positive};
use super::input_delay::{self, InputGroups};
use super::reference::{AXES, ReferenceInputs};
use super::singular::SingularRegion;
use crate::arm::spatial::RobotDescription;
use crate::arm::{ArmParams, ArmState};
use crate::control::delay::{DelayState, InputDelay, ReferenceHistory, TorqueHold, predict_arm};
use crate::control::hybrid::{Command, Criterion, DEFAULT_DAMPING, DEFAULT_SELF_MOTION_DAMPING, Gains, HybridLaw, Mode, integrate_generator};
use crate::math::linalg::RelativeDamping;
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// Value references of the table, kept from the function that builds it.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout<const M: usize = 2> {
    pub beta_p: u32,
    pub beta_v: u32,
    pub kappa_p: u32,
    pub kappa_v: u32,
    pub k_pm: u32,
    pub k_vm: u32,
    pub criterion: u32,
    pub lambda: u32,
    pub mode: u32,
    pub max_step: u32,
    pub input_delay_steps: u32,
    pub torque_hold: u32,
    pub damping_h0: u32,
    pub damping_alpha0: u32,
    pub damping_self_motion: u32,
    /// The controller's own copy of the arm (`model.*`).
    pub model: ModelTable,
    pub q: Vec<u32>,
    pub dq: Vec<u32>,
    pub qm: Vec<u32>,
    pub dqm: Vec<u32>,
    /// `[x_d, ẋ_d, ẍ_d, x_d⁽³⁾, x_d⁽⁴⁾]`, each with M components.
    pub xd: [[u32; M]; 5],
    /// [`MEASUREMENTS`] (q, dq, qm, dqm) and [`REFERENCE`] (xd … d4xd).
    pub input_groups: InputGroups,
    pub tau: Vec<u32>,
    pub e_x: [u32; M],
    pub q_ld: Vec<u32>,
    pub dq_ld: Vec<u32>,
    pub q_md: Vec<u32>,
    pub dq_md: Vec<u32>,
    pub d2q_md: Vec<u32>,
}

/// Input group of the arm's measurements, whose age decides whether they are predicted.
pub const MEASUREMENTS: usize = 0;
/// Input group of the reference jet.
pub const REFERENCE: usize = 1;

/// The arm parameters the law uses: which joints are elastic (by default every one), their
/// springs and rotors; the model has no spring damping or friction (the missing rows take
/// [`crate::arm::ArmParams::thesis`]'s values, zero).
const MODEL_ROWS: &[&[ArmRow]] = {
    use ArmRow::*;
    &[&[Length], &[Mass], &[Com], &[Inertia], &[Elastic], &[Stiffness], &[MotorInertia], &[Gravity]]
};

/// The planar table.
pub fn build(joints: usize) -> (ModelSpec, Layout) {
    build_for::<2, Planar>(joints, None)
}

/// The table for a model of kind `K` (task dimension M); `robot` as in [`ModelKind`].
pub fn build_for<const M: usize, K: ModelKind<M>>(joints: usize, robot: Option<&RobotDescription>) -> (ModelSpec, Layout<M>) {
    let n = joints;
    let mut b = TableBuilder::new();
    let g = Gains::THESIS;
    let tunable = Variability::Tunable;
    let beta_p = b.parameter("beta_p", Some("1/s2"), g.beta_p, "Cartesian position gain β_p (5.5.4, 5.5.5)").min(0.0).variability(tunable).vr();
    let beta_v = b.parameter("beta_v", Some("1/s"), g.beta_v, "Cartesian velocity gain β_v (5.5.4, 5.5.5)").min(0.0).variability(tunable).vr();
    let kappa_p = b.parameter("kappa_p", Some("1/s2"), g.kappa_p, "Link position gain κ_p (5.5.5; unused in naive mode)").min(0.0).variability(tunable).vr();
    let kappa_v = b.parameter("kappa_v", Some("1/s"), g.kappa_v, "Link velocity gain κ_v (5.5.5; unused in naive mode)").min(0.0).variability(tunable).vr();
    let k_pm = b.parameter("K_pm", Some("1/s2"), g.k_pm, "Motor position gain K_pm (5.3.4)").min(0.0).variability(tunable).vr();
    let k_vm = b.parameter("K_vm", Some("1/s"), g.k_vm, "Motor velocity gain K_vm (5.3.4)").min(0.0).variability(tunable).vr();
    let criterion = b
        .integer_parameter("criterion", 1, "Redundancy criterion: 1 = minimum joint acceleration (xi = 0), 2 = joint range, xi = -lambda * grad(1/2 sum q^2) = -lambda q (5.8.1)")
        .min(1.0)
        .max(2.0)
        .vr();
    let lambda = b.parameter("lambda", Some("1/s2"), 0.2, "Gain λ of the joint-range criterion (criterion = 2)").min(0.0).variability(tunable).vr();
    let mode = b.integer_parameter("mode", 1, "mode: 1 = hybrid (5.5.5), 2 = naive (5.5.2, kappa_p = kappa_v = 0)").min(1.0).max(2.0).vr();
    let max_step = b
        .parameter("generator.max_step", Some("s"), DEFAULT_GENERATOR_MAX_STEP, "Largest RK4 substep of the controller's integrations: the desired link motion inside doStep, and the prediction of old inputs")
        .min(0.0)
        .vr();
    let input_delay_steps = input_delay::add_parameter(&mut b);
    let torque_hold = input_delay::add_hold_parameter(&mut b);
    let damping_h0 = b
        .parameter(
            "damping.h0",
            None,
            DEFAULT_DAMPING.h0,
            "Singular region, relative to the model's reach R (the stretched chain's length): where the manipulability h = sqrt(det(J Jᵀ)) is below h₀ = (damping.h0·R)^m (m the task dimension), J⁺ is replaced by damped least squares with automatic damping (2.3.14) and the self-motion is damped, in the generator and the link level (0: never). The default 1/3 is h₀ = 1 m² on the thesis arm (R = 3 m); there the arm driven into its stretched pose keeps |tau| below 1e4 N.m",
        )
        .min(0.0)
        .variability(tunable)
        .vr();
    let damping_alpha0 = b
        .parameter("damping.alpha0", None, DEFAULT_DAMPING.alpha0, "Damping at a singular configuration, relative to R²: α = damping.alpha0·R²·(1 − h/h₀) for h < h₀ (2.3.14; the default 1/90 is 0.1 m² on the thesis arm); must be > 0")
        .min(0.0)
        .variability(tunable)
        .vr();
    let damping_self_motion = b
        .parameter(
            "damping.self_motion",
            Some("1/s"),
            DEFAULT_SELF_MOTION_DAMPING,
            "Self-motion damping k_s in the singular region: ξ gets −k_s(1 − h/h₀) q̇ (0: none). Without it the joint rate that unbends the arm stays as self-motion and the arm whirls round a stretched pose instead of coming to rest",
        )
        .min(0.0)
        .variability(tunable)
        .vr();
    let model = K::add(&mut b, n, robot, MODEL_ROWS);
    let (start_angles, start_tip) = K::start_pose(n, robot);

    let per_joint = |b: &mut TableBuilder, name: &str, unit: &'static str, display: &'static str, start: &dyn Fn(usize) -> f64, what: &str| -> Vec<u32> {
        (0..n).map(|i| b.input(format!("{name}[{}]", i + 1), Some(unit), start(i), format!("{what} {}", i + 1)).display_unit(display).vr()).collect()
    };
    // Start values: the plant's default start pose, at rest with relaxed springs.
    let start_angle = |i: usize| start_angles[i];
    let q = per_joint(&mut b, "q", "rad", "deg", &start_angle, "Measured link angle q_l of joint");
    let dq = per_joint(&mut b, "dq", "rad/s", "deg/s", &|_| 0.0, "Measured link rate of joint");
    let qm = per_joint(&mut b, "qm", "rad", "deg", &start_angle, "Measured motor angle q_m of joint");
    let dqm = per_joint(&mut b, "dqm", "rad/s", "deg/s", &|_| 0.0, "Measured motor rate of joint");
    // Default reference: the tip of that pose on the default model.
    let xd = ReferenceInputs::add(&mut b, start_tip).0;
    let measurements: Vec<u32> = q.iter().chain(&dq).chain(&qm).chain(&dqm).copied().collect();
    let reference: Vec<u32> = xd.iter().flatten().copied().collect();
    let mut groups: [&[u32]; 2] = [&[], &[]];
    groups[MEASUREMENTS] = &measurements;
    groups[REFERENCE] = &reference;
    let input_groups = InputGroups::new(&groups);
    let all_inputs: Vec<u32> = measurements.iter().chain(&reference).copied().collect();
    let ex_inputs: Vec<u32> = q.iter().copied().chain(xd[0]).collect();
    let out = |b: &mut TableBuilder, name: &str, unit: &'static str, display: Option<&'static str>, what: &str, deps: Option<&[u32]>| -> Vec<u32> {
        (0..n)
            .map(|i| {
                let mut row = b.output(format!("{name}[{}]", i + 1), Some(unit), format!("{what} {}", i + 1));
                if let Some(display) = display {
                    row = row.display_unit(display);
                }
                match deps {
                    Some(d) => row.depends_on(d).vr(),
                    None => row.vr(),
                }
            })
            .collect()
    };
    let tau = out(&mut b, "tau", "N.m", None, "Motor torque (5.3.4; the link torque T_i if rigid) of joint", Some(&all_inputs));
    let e_x = std::array::from_fn(|k| {
        b.output(format!("e_x[{}]", k + 1), Some("m"), format!("Tip error x_d − Λ(q_l), {} component (of the predicted values when the inputs are old)", AXES[k]))
            .depends_on(&ex_inputs)
            .vr()
    });
    let q_ld = out(&mut b, "q_ld", "rad", Some("deg"), "Desired link angle (state of 5.5.4) of joint", None);
    let dq_ld = out(&mut b, "dq_ld", "rad/s", Some("deg/s"), "Desired link rate (state of 5.5.4) of joint", None);
    let q_md = out(&mut b, "q_md", "rad", Some("deg"), "Desired motor angle (5.5.5; 0 for a rigid joint) of joint", Some(&all_inputs));
    let dq_md = out(&mut b, "dq_md", "rad/s", Some("deg/s"), "Desired motor rate (exact time derivative of 5.5.5) of joint", Some(&all_inputs));
    let d2q_md = out(&mut b, "d2q_md", "rad/s2", Some("deg/s2"), "Desired motor acceleration (exact 2nd time derivative of 5.5.5) of joint", Some(&all_inputs));

    let layout = Layout {
        beta_p, beta_v, kappa_p, kappa_v, k_pm, k_vm, criterion, lambda, mode, max_step,
        input_delay_steps, torque_hold, damping_h0, damping_alpha0, damping_self_motion,
        model,
        q, dq, qm, dqm, xd, input_groups, tau, e_x, q_ld, dq_ld, q_md, dq_md, d2q_md,
    };
    let eq = |n: &str, f: &str, e: &str| (n.to_string(), f.to_string(), e.to_string());
    let summary = format!(
        "The controller of chapter 5 of Z. Lin's thesis for the {arm} with elastic joints, the tip position as the task: \
         a generator integrates the desired link motion q_ld (5.5.4) from q_ld(0) = q_l(0) (the inputs at \
         fmi2ExitInitializationMode), q̇_ld(0) = 0; a link level gives the desired motor angle q_md (5.5.5) \
         (or the naive 5.5.2 with mode = 2); a motor level gives the torque (5.3.4). q̇_md and q̈_md are exact: \
         the model's q̈_l (5.7.4), q_l⁽³⁾ (5.7.5) and q_ld⁽³⁾ are propagated as dual-number jets through the \
         same arm code the plant uses. The controller has its own copy of the model (model.*), so that model \
         mismatch can be studied; it has no spring damping or friction. Rigid joints (model.joint[k].elastic = false; \
         the thesis' arm, and the default, has every joint elastic): the link level's bracket is the desired link \
         torque T = D a* + C + G (D with the rigid rotors); an elastic joint's spring delivers it (q_md = q_l + T_i/K_i \
         and 5.3.4), a rigid joint's motor directly (tau = T_i; q_md, dq_md, d2q_md are 0 there), and the model's \
         q̈_l and q_l⁽³⁾ carry the rigid joints' T and its exact rate. Inside doStep the reference is the \
         Taylor polynomial of x_d from the sampled x_d…x_d⁽⁴⁾, and q_ld is integrated by RK4. The gains, λ and \
         the damping parameters are tunable: set between steps, they act from the next output. \
         Master types: {rule} Input groups: the measurements q, dq, qm, dqm, and the reference xd … d4xd. \
         Singular configurations: where the manipulability h = sqrt(det(J Jᵀ)) at q_ld (generator) or at the \
         measured q_l (link level) is below h0 = (damping.h0·R)^m, R the model's reach, J⁺ there becomes Jᵀ(J Jᵀ + αI)⁻¹ with \
         α = damping.alpha0·R²·(1 − h/h0) (2.3.14), and ξ gets the self-motion damping \
         −damping.self_motion·(1 − h/h0)·q̇ (q̇_ld in the generator, q̇_l in the link level): the torque \
         stays bounded (no fmi2Error; a master that feeds all-zero inputs, i.e. a stretched arm and x_d = 0, \
         gets a finite torque), the tip then tracks only approximately. Why a region this wide and the \
         self-motion damping: with ξ = 0 or −λq nothing removes self-motion velocity, the rate that unbends \
         the arm turns into self-motion as the null space turns, and the arm whirls through the stretched \
         pose; with h0 = 0.05 m² the thesis arm driven from (2, 0) to (2.9999, 0) reached |τ| = 3e23 N·m while \
         h was still above 0.12 m². Entered at h0 = 1 m² the damped inverse bounds the torque (1.2e3 N·m) and the \
         self-motion damping stops the whirl: at the defaults (h0 = 1 m², alpha0 = 0.1 m² on the thesis arm, 20/s) |τ| stays below \
         200 N·m and the arm comes to rest. α and the damping gain are taken as constant in the jets (q̇_md, q̈_md omit their rates), so \
         that the torque is continuous at the region's edge and through the singularity, where h is not \
         differentiable. The call that first finds a level inside the region logs a warning and returns \
         fmi2Warning; the unit remembers per level whether its last evaluation was inside (the link level at \
         every output computation, the generator over the stages of every doStep) and warns again only after \
         an evaluation outside. Above h0 the law is exact. Differences from \
         the project's reading (control-laws.md): none in the law; the generator's ė_x, e_x are taken at the \
         generator's own state (ẋ_d − J(q_ld) q̇_ld, x_d − Λ(q_ld)), as control-laws.md states, which the thesis \
         prints ambiguously; the naive mode still integrates q_ld (scenarios.md).",
        rule = input_delay::RULE,
        arm = K::arm_words(n, robot),
    );
    let spec = ModelSpec {
        model_identifier: "HybridCartesianJoint".into(),
        model_name: "HybridCartesianJoint".into(),
        description: format!("Hybrid Cartesian-joint control of the redundant {} with elastic joints (Lin 1993, ch. 5; rigid joints take the link torque directly)", K::arm_words(n, robot)),
        variables: b.finish(),
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 6.0, tolerance: 1e-8, step_size: 1e-3 },
        log_categories: standard_log_categories(false),
        tolerance_parameter: None,
        doc: UnitDoc {
            summary,
            equations: vec![
                eq("5.5.4", "q̈_ld = J⁺(ẍ_d + β_v(ẋ_d − J q̇_ld) + β_p(x_d − Λ(q_ld)) − J̇ q̇_ld) + N ξ(q_ld)", "desired link motion; J, J̇, N at (q_ld, q̇_ld); printed J⁻¹ read as J⁺ = Jᵀ(JJᵀ)⁻¹, N = I − J⁺J"),
                eq("5.5.5", "q_md = K⁻¹{D[J⁺(ẍ_d + β_v ė_x + β_p e_x − J̇ q̇_l) + N ξ(q_l) + κ_v(q̇_ld − q̇_l) + κ_p(q_ld − q_l)] + C + G + K q_l}", "e_x = x_d − Λ(q_l); D, C, G, J, J̇, N at the measured (q_l, q̇_l); printed D_p, e_v, K_v read as D_l, e_x, K"),
                eq("5.5.2", "q_md as 5.5.5 with κ_p = κ_v = 0", "naive baseline (mode = 2)"),
                eq("5.3.4", "τ = D_m(q̈_md + K_vm(q̇_md − q̇_m) + K_pm(q_md − q_m)) + K(q_m − q_l)", "gives ë_m + K_vm ė_m + K_pm e_m = 0, e_m = q_md − q_m (printed q̇_md read as q̈_md; spring term outside D_m)"),
                eq("rigid", "τ_i = T_i = [D a* + C + G]_i, a* the bracket of 5.5.5", "a rigid joint (the project's extension): its motor gives the link level's torque directly; D with the rigid rotors (6.3.1)"),
                eq("5.7.4", "q̈_l = D⁻¹(u − C − G), u_i = K_i(q_m,i − q_l,i) elastic, T_i rigid", "model link acceleration at the measured state"),
                eq("5.7.5", "q_l⁽³⁾ = d/dt of 5.7.4", "evaluated exactly on a first-order dual jet of (q_l, q̇_l, q_m), with the rigid joints' Ṫ on the same jets"),
                eq("5.8.1", "f = ½ Σ q_i², ξ = −λ ∇f = −λ q", "criterion = 2; criterion = 1: ξ = 0 (minimum joint acceleration)"),
                eq("2.3.14", "J* = Jᵀ(J Jᵀ + αI)⁻¹, α = α₀(1 − h/h₀) for h = sqrt(det(J Jᵀ)) < h₀, else J⁺", "in place of J⁺ (and N = I − J*J) near singular configurations; h₀ = (damping.h0·R)^m, α₀ = damping.alpha0·R², R the model's reach"),
                eq("prediction", "q, q̇, q_m, q̇_m(t) from t − h by the model's dynamics under the held τ; x_d⁽ʲ⁾(t) = Σ_{i≥j} x_d⁽ⁱ⁾(t − h) hⁱ⁻ʲ/(i − j)!", "for inputs one communication step old (input_delay_steps)"),
            ],
            example: "# wire FlexArm (q, dq, qm, dqm) and CartesianTrajectory (xd … d4xd) to the inputs,\n\
                      # read tau right after setting the inputs (direct feedthrough), then doStep all units.\n\
                      # See examples/s5_line.py and examples/_scenario.py. A Jacobi master (set inputs,\n\
                      # doStep all, read outputs) works too: input_delay_steps = -1 (auto) or 1."
                .into(),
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

/// Most RK4 substeps in one integration (a larger doStep is discarded).
const MAX_SUBSTEPS: usize = 100_000;

/// Default largest RK4 substep (s): one RK4 step per communication step at h = 1 ms. The
/// generator is slow against 1 ms: its task-error poles (s² + β_v s + β_p) sit at −12.5 and
/// −16 /s, the self-motion damping at −20 /s, so |λh| ≤ 0.02 and RK4's error is ~(λh)⁵. On
/// S5-line and S5-ellipse hybrid, e_x differs from runs at 62.5 µs substeps by at most
/// 9e-12 m, against a largest |e_x| of 2e-6 m (3e-6 m), and the torque by at most 1e-9
/// relative (`tests/rust_master.rs::one_generator_substep_per_millisecond_is_converged`).
pub const DEFAULT_GENERATOR_MAX_STEP: f64 = 1e-3;

/// The parameters, read and validated together.
struct Settings<const N: usize, const M: usize, A> {
    law: HybridLaw<N, M, A>,
    max_step: f64,
    delay: InputDelay,
    hold: TorqueHold,
}

/// The generator at the state and reference of the last command (its first RK4 stage, if the
/// step starts from the same values).
#[derive(Clone, Copy, Debug, PartialEq)]
struct GeneratorStart<const N: usize, const M: usize> {
    q_ld: SVector<f64, N>,
    dq_ld: SVector<f64, N>,
    xd: [SVector<f64, M>; 3],
    ddq_ld: SVector<f64, N>,
    manipulability: f64,
}

impl<const N: usize, const M: usize> GeneratorStart<N, M> {
    /// `(q̈_ld, manipulability)` if this is the generator at exactly (q_ld, q̇_ld, x_d … ẍ_d).
    fn at(&self, q_ld: &SVector<f64, N>, dq_ld: &SVector<f64, N>, xd: &[SVector<f64, M>; 5]) -> Option<(SVector<f64, N>, f64)> {
        let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        let xd_same = (0..3).all(|k| same(self.xd[k].as_slice(), xd[k].as_slice()));
        (same(self.q_ld.as_slice(), q_ld.as_slice()) && same(self.dq_ld.as_slice(), dq_ld.as_slice()) && xd_same).then_some((self.ddq_ld, self.manipulability))
    }
}

/// The controller unit for N joints, with a model of type A (planar by default).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "A: ControllerModel<N, M>")]
pub struct HybridCartesianJoint<const N: usize, const M: usize = 2, A = ArmParams<N>> {
    /// Derived from the table, so never part of a saved state (a corrupted copy could not
    /// then redirect reads and writes).
    #[serde(skip, default = "layout_for::<N, M, A>")]
    layout: Layout<M>,
    law: Option<HybridLaw<N, M, A>>,
    max_step: f64,
    q_ld: SVector<f64, N>,
    dq_ld: SVector<f64, N>,
    /// The inputs' age and the torque the plant held (see [`DelayState`]).
    inputs: DelayState<N>,
    reference_history: ReferenceHistory<M>,
    /// Singular-region state of the link level (measured links) and of the generator (q_ld).
    singular_links: SingularRegion,
    singular_generator: SingularRegion,
    /// Saves the generator's first stage in the step after a command (not part of a saved
    /// state: without it the step evaluates the stage, to the same value).
    #[serde(skip)]
    generator_start: Option<GeneratorStart<N, M>>,
}

impl<const N: usize, const M: usize, A: ControllerModel<N, M>> HybridCartesianJoint<N, M, A> {
    fn read_settings(&self, values: &Values) -> Result<Settings<N, M, A>, UnitError> {
        let l = &self.layout;
        let gains = Gains {
            beta_p: finite_nonneg(values, l.beta_p, "beta_p")?,
            beta_v: finite_nonneg(values, l.beta_v, "beta_v")?,
            kappa_p: finite_nonneg(values, l.kappa_p, "kappa_p")?,
            kappa_v: finite_nonneg(values, l.kappa_v, "kappa_v")?,
            k_pm: finite_nonneg(values, l.k_pm, "K_pm")?,
            k_vm: finite_nonneg(values, l.k_vm, "K_vm")?,
        };
        let lambda = finite_nonneg(values, l.lambda, "lambda")?;
        let criterion = match choice(values, l.criterion, "criterion", &[(1, "minimum acceleration"), (2, "joint range")])? {
            1 => Criterion::MinimumAcceleration,
            _ => Criterion::JointRange { lambda },
        };
        let mode = match choice(values, l.mode, "mode", &[(1, "hybrid"), (2, "naive")])? {
            1 => Mode::Hybrid,
            _ => Mode::Naive,
        };
        let max_step = finite_positive(values, l.max_step, "generator.max_step")?;
        let delay = input_delay::read(values, l.input_delay_steps)?;
        let hold = input_delay::read_hold(values, l.torque_hold)?;
        let damping = RelativeDamping {
            h0: finite_nonneg(values, l.damping_h0, "damping.h0")?,
            alpha0: finite_positive(values, l.damping_alpha0, "damping.alpha0")?,
        };
        let self_motion_damping = finite_nonneg(values, l.damping_self_motion, "damping.self_motion")?;
        let model = A::read(&l.model, values)?;
        Ok(Settings { law: HybridLaw { model, gains, criterion, mode, damping, self_motion_damping }, max_step, delay, hold })
    }

    /// The measured state and the reference from the inputs; a non-finite input is an error naming it.
    fn read_inputs(&self, values: &Values) -> Result<(ArmState<f64, N>, [SVector<f64, M>; 5]), UnitError> {
        let l = &self.layout;
        let state = ArmState {
            q: finite_inputs(values, &l.q, "q")?,
            dq: finite_inputs(values, &l.dq, "dq")?,
            qm: finite_inputs(values, &l.qm, "qm")?,
            dqm: finite_inputs(values, &l.dqm, "dqm")?,
        };
        let xd = ReferenceInputs(l.xd).read(values)?;
        Ok((state, xd))
    }

    fn law(&self) -> Result<&HybridLaw<N, M, A>, UnitError> {
        self.law.as_ref().ok_or_else(|| UnitError::Error("the controller is not initialized".into()))
    }

    /// RK4 substeps of at most generator.max_step over `span`; bounded, so that a tiny
    /// max_step or a huge step cannot hang the call.
    fn substeps(&self, span: f64) -> Result<usize, UnitError> {
        let substeps = (span / self.max_step).ceil();
        if !(substeps <= MAX_SUBSTEPS as f64) {
            return Err(UnitError::Discard(format!(
                "a step of {span} s needs {substeps} substeps of generator.max_step = {} s, more than {MAX_SUBSTEPS}",
                self.max_step
            )));
        }
        Ok((substeps as usize).max(1))
    }

    /// The law at the current time: inputs that are one step old are predicted first.
    fn command(&self, values: &Values) -> Result<(Command<N, M>, GeneratorStart<N, M>), UnitError> {
        let (mut state, mut xd) = self.read_inputs(values)?;
        let law = self.law()?;
        if let Some(lag) = self.inputs.lag(MEASUREMENTS) {
            state = predict_arm(&law.model, &state, &self.inputs.held_tau, lag, self.substeps(lag)?)
                .map_err(|e| UnitError::Error(format!("cannot predict the measured arm state across the input lag of {lag} s: {e}")))?;
        }
        if let Some(lag) = self.inputs.lag(REFERENCE) {
            xd = self.reference_history.shift(&xd, lag);
        }
        let cmd = law.command(&state, &self.q_ld, &self.dq_ld, &xd).ok_or_else(|| {
            UnitError::Error(format!(
                "the law cannot be evaluated at q = {:?}, q_ld = {:?}: the model's inertia matrix is not positive definite or a value is not finite",
                state.q.as_slice(),
                self.q_ld.as_slice()
            ))
        })?;
        let start = GeneratorStart { q_ld: self.q_ld, dq_ld: self.dq_ld, xd: [xd[0], xd[1], xd[2]], ddq_ld: cmd.ddq_ld, manipulability: cmd.manipulability_ld };
        Ok((cmd, start))
    }

    /// Warns when the link level enters the singular region.
    fn watch_links(&mut self, cmd: &Command<N, M>, values: &Values, log: &mut Vec<LogEntry>) {
        let h0 = self.law.as_ref().map_or(0.0, |law| law.singular_region().h0);
        if self.singular_links.entered(cmd.manipulability, h0) {
            let q: Vec<f64> = self.layout.q.iter().map(|&vr| values.get(vr)).collect();
            log.push(LogEntry {
                category: "logStatusWarning",
                message: format!(
                    "the measured links q = {q:?} are near a singular configuration (manipulability {:.3e} < h0 = {h0:.3e}): \
                     damped least squares and self-motion damping in 5.5.5, the tip tracks x_d only approximately",
                    cmd.manipulability
                ),
            });
        }
    }

    fn write(&self, values: &mut Values, cmd: &Command<N, M>) {
        let l = &self.layout;
        for i in 0..N {
            values.set(l.tau[i], cmd.tau[i]);
            values.set(l.q_ld[i], self.q_ld[i]);
            values.set(l.dq_ld[i], self.dq_ld[i]);
            values.set(l.q_md[i], cmd.q_md[i]);
            values.set(l.dq_md[i], cmd.dq_md[i]);
            values.set(l.d2q_md[i], cmd.d2q_md[i]);
        }
        for (vr, e) in l.e_x.iter().zip(cmd.e_x.iter()) {
            values.set(*vr, *e);
        }
    }

    /// The state before initialization.
    fn fresh(layout: Layout<M>) -> Self {
        Self {
            layout,
            law: None,
            max_step: DEFAULT_GENERATOR_MAX_STEP,
            q_ld: SVector::zeros(),
            dq_ld: SVector::zeros(),
            inputs: DelayState::new(InputDelay::Auto, TorqueHold::StepStart),
            reference_history: ReferenceHistory::default(),
            singular_links: SingularRegion::default(),
            singular_generator: SingularRegion::default(),
            generator_start: None,
        }
    }

    /// The desired link state (q_ld, q̇_ld).
    pub fn desired_links(&self) -> (SVector<f64, N>, SVector<f64, N>) {
        (self.q_ld, self.dq_ld)
    }
}

impl<const N: usize, const M: usize, A: ControllerModel<N, M>> Unit for HybridCartesianJoint<N, M, A> {
    fn spec_for(joints: usize) -> ModelSpec {
        build_for::<M, A::Kind>(joints, None).0
    }
    fn new() -> Self {
        Self::fresh(layout_for::<N, M, A>())
    }
    fn initialize(&mut self, values: &mut Values, _start_time: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        let settings = self.read_settings(values)?;
        let (state, _) = self.read_inputs(values)?;
        // A fresh state, keeping the layout (rebuilding the table is not free).
        let mut next = Self::fresh(self.layout.clone());
        next.law = Some(settings.law);
        next.max_step = settings.max_step;
        next.inputs = DelayState::new(settings.delay, settings.hold);
        next.reference_history = ReferenceHistory::new(settings.hold);
        next.q_ld = state.q;
        let (mut cmd, start) = next.command(values)?;
        next.generator_start = Some(start);
        next.watch_links(&cmd, values, log);
        cmd.tau = next.inputs.output(&cmd.tau);
        next.write(values, &cmd);
        *self = next;
        Ok(())
    }
    fn update_outputs(&mut self, values: &mut Values, _time: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        let (mut cmd, start) = self.command(values)?;
        self.generator_start = Some(start);
        self.watch_links(&cmd, values, log);
        cmd.tau = self.inputs.output(&cmd.tau);
        self.write(values, &cmd);
        Ok(())
    }
    fn inputs_set(&mut self, value_references: &[u32]) {
        self.layout.input_groups.note(&mut self.inputs.age, value_references);
    }
    fn parameters_changed(&mut self, values: &Values) -> Result<(), UnitError> {
        // Only the tunable gains and damping can have changed; the rest re-reads to the same values.
        self.law = Some(self.read_settings(values)?.law);
        self.generator_start = None;
        Ok(())
    }
    fn step(&mut self, values: &mut Values, _time: f64, step_size: f64, log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        // At doStep the inputs are those of the step's start, for either kind of master.
        let (_, xd) = self.read_inputs(values)?;
        let law = self.law()?;
        let substeps = self.substeps(step_size)?;
        let start = self.generator_start.and_then(|start| start.at(&self.q_ld, &self.dq_ld, &xd));
        let next = integrate_generator(law, &self.q_ld, &self.dq_ld, &xd, step_size, substeps, start)
            .ok_or_else(|| UnitError::Error(format!("the desired link motion cannot be integrated from q_ld = {:?}", self.q_ld.as_slice())))?;
        if !(next.q_ld.iter().chain(next.dq_ld.iter()).all(|x| x.is_finite())) {
            return Err(UnitError::Error("the desired link motion q_ld became non-finite".into()));
        }
        let h0 = law.singular_region().h0;
        let held_tau = self.inputs.held_over_step(SVector::from_fn(|i, _| values.get(self.layout.tau[i])));
        if self.singular_generator.entered(next.min_manipulability, h0) {
            log.push(LogEntry {
                category: "logStatusWarning",
                message: format!(
                    "the desired links q_ld = {:?} are near a singular configuration (manipulability {:.3e} < h0 = {h0:.3e}): \
                     damped least squares and self-motion damping in the generator 5.5.4",
                    self.q_ld.as_slice(),
                    next.min_manipulability
                ),
            });
        }
        self.q_ld = next.q_ld;
        self.dq_ld = next.dq_ld;
        self.inputs.stepped(step_size, held_tau);
        self.reference_history.stepped(|| xd[4], step_size);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_names_and_dependencies() {
        let (spec, layout) = build(3);
        for name in ["beta_p", "K_vm", "lambda", "criterion", "mode", "model.link[2].length", "model.motor[3].inertia", "model.joint[1].stiffness", "q[1]", "dqm[3]", "d4xd[2]", "tau[3]", "e_x[2]", "q_ld[1]", "d2q_md[3]"] {
            assert!(spec.by_name(name).is_some(), "{name}");
        }
        let tau = spec.variable(layout.tau[0]).unwrap();
        assert_eq!(tau.dependencies.as_ref().unwrap().len(), 4 * 3 + 10);
        assert_eq!(spec.variable(layout.q_ld[0]).unwrap().dependencies, Some(vec![]));
    }

    #[test]
    fn initialize_validate_and_state_roundtrip() {
        let spec = spec(3);
        let mut values = spec.start_values();
        let mut unit = HybridCartesianJoint::<3>::new();
        let mut log = Vec::new();
        unit.initialize(&mut values, 0.0, &mut log).unwrap();
        // At rest on the path with relaxed springs: no torque.
        let l = unit.layout.clone();
        for i in 0..3 {
            assert!(values.get(l.tau[i]).abs() < 1e-9, "tau = {}", values.get(l.tau[i]));
        }
        unit.step(&mut values, 0.0, 1e-3, &mut log).unwrap();
        let bytes = postcard::to_allocvec(&unit).unwrap();
        let back: HybridCartesianJoint<3> = postcard::from_bytes(&bytes).unwrap();
        assert_eq!(postcard::to_allocvec(&back).unwrap(), bytes);

        let mut bad = spec.start_values();
        bad.set(l.model.planar().unwrap().mass[1], -1.0);
        let e = HybridCartesianJoint::<3>::new().initialize(&mut bad, 0.0, &mut log).unwrap_err();
        assert!(format!("{e}").contains("model.link[2].mass"), "{e}");
        let mut bad = spec.start_values();
        bad.set(l.mode, 3.0);
        assert!(format!("{}", HybridCartesianJoint::<3>::new().initialize(&mut bad, 0.0, &mut log).unwrap_err()).contains("mode"));
        values.set(l.dqm[2], f64::NAN);
        let e = unit.update_outputs(&mut values, 1e-3, &mut log).unwrap_err();
        assert!(format!("{e}").contains("dqm[3]"), "{e}");
    }

    #[test]
    fn table_attributes() {
        use crate::units::Variability;
        let (spec, layout) = build(7);
        let var = |name: &str| spec.by_name(name).unwrap_or_else(|| panic!("{name}"));
        for name in ["beta_p", "beta_v", "kappa_p", "kappa_v", "K_pm", "K_vm", "lambda", "damping.h0", "damping.alpha0"] {
            assert_eq!(var(name).variability, Variability::Tunable, "{name}");
        }
        for name in ["criterion", "mode", "generator.max_step", "input_delay_steps", "model.link[1].mass"] {
            assert_eq!(var(name).variability, Variability::Fixed, "{name}");
        }
        let delay = var("input_delay_steps");
        assert_eq!(delay.start, Some(-1.0), "auto");
        let items: Vec<(String, i64)> = delay.enumeration.as_ref().unwrap().items.iter().map(|i| (i.name.clone(), i.value)).collect();
        assert_eq!(items, [("auto".to_string(), -1), ("current".to_string(), 0), ("one_step".to_string(), 1)]);
        for (name, display) in [("q[7]", "deg"), ("qm[1]", "deg"), ("dq[2]", "deg/s"), ("dqm[3]", "deg/s"), ("q_ld[4]", "deg"), ("dq_ld[5]", "deg/s"), ("q_md[6]", "deg"), ("dq_md[1]", "deg/s"), ("d2q_md[2]", "deg/s2")] {
            assert_eq!(var(name).display_unit, Some(display), "{name}");
        }
        assert_eq!(var("tau[1]").display_unit, None);
        for name in ["model.link[3].length", "model.link[3].mass", "model.link[3].inertia", "model.joint[2].stiffness", "model.motor[2].inertia"] {
            assert_eq!(var(name).min, Some(0.0), "{name}");
        }
        // The plant's default start pose, for any N; x_d starts at its tip.
        let mut theta = 0.0;
        let mut tip = [0.0; 2];
        for i in 0..7 {
            assert_eq!(spec.variable(layout.q[i]).unwrap().start, Some(crate::units::plant::default_start_angle(i)));
            assert_eq!(spec.variable(layout.qm[i]).unwrap().start, Some(crate::units::plant::default_start_angle(i)));
            theta += crate::units::plant::default_start_angle(i);
            tip[0] += theta.cos();
            tip[1] += theta.sin();
        }
        for (vr, tip) in layout.xd[0].iter().zip(tip) {
            assert!((spec.variable(*vr).unwrap().start.unwrap() - tip).abs() < 1e-12);
        }
        // The 7-joint controller starts at rest on its path: no torque.
        let mut values = spec.start_values();
        let mut unit = HybridCartesianJoint::<7>::new();
        let mut log = Vec::new();
        unit.initialize(&mut values, 0.0, &mut log).unwrap();
        assert!(log.is_empty(), "{log:?}");
        assert!(layout.tau.iter().all(|&vr| values.get(vr).abs() < 1e-9));
    }

    #[test]
    fn tunable_gains_are_reread() {
        let (spec, l) = build(3);
        let mut log = Vec::new();
        // A deflected motor, so that K_pm acts.
        let mut values = spec.start_values();
        values.set(l.qm[1], values.get(l.qm[1]) + 0.01);
        let mut unit = HybridCartesianJoint::<3>::new();
        unit.initialize(&mut values, 0.0, &mut log).unwrap();
        let before: Vec<f64> = l.tau.iter().map(|&vr| values.get(vr)).collect();

        let mut tuned = values.clone();
        tuned.set(l.k_pm, 50.0);
        unit.parameters_changed(&tuned).unwrap();
        unit.update_outputs(&mut tuned, 0.0, &mut log).unwrap();
        // As a controller that started with K_pm = 50.
        let mut fresh_values = spec.start_values();
        fresh_values.set(l.qm[1], fresh_values.get(l.qm[1]) + 0.01);
        fresh_values.set(l.k_pm, 50.0);
        HybridCartesianJoint::<3>::new().initialize(&mut fresh_values, 0.0, &mut log).unwrap();
        for (i, &vr) in l.tau.iter().enumerate() {
            assert_eq!(tuned.get(vr), fresh_values.get(vr), "tau[{}]", i + 1);
        }
        assert_ne!(tuned.get(l.tau[1]), before[1]);

        // A refused value names the variable and changes nothing.
        for (vr, name) in [(l.beta_p, "beta_p"), (l.lambda, "lambda"), (l.k_vm, "K_vm")] {
            let mut bad = tuned.clone();
            bad.set(vr, -1.0);
            let e = unit.parameters_changed(&bad).unwrap_err();
            assert!(e.to_string().starts_with(&format!("{name} = -1")), "{e}");
        }
        let mut again = tuned.clone();
        unit.update_outputs(&mut again, 0.0, &mut log).unwrap();
        assert_eq!(again, tuned);
    }

    /// All-zero inputs (fmpy's SSP runner before the first transfer): a stretched arm, x_d = 0.
    #[test]
    fn singular_inputs_give_a_bounded_torque_and_one_warning() {
        let (spec, l) = build(3);
        let mut values = spec.start_values();
        let normal = values.clone();
        let mut unit = HybridCartesianJoint::<3>::new();
        let mut log = Vec::new();
        unit.initialize(&mut values, 0.0, &mut log).unwrap();
        assert!(log.is_empty());
        let inputs: Vec<u32> = [&l.q, &l.dq, &l.qm, &l.dqm].iter().flat_map(|v| v.iter().copied()).chain(ReferenceInputs(l.xd).all()).collect();
        let set = |unit: &mut HybridCartesianJoint<3>, values: &mut Values, from: &Values| {
            for &vr in &inputs {
                values.set(vr, from.get(vr));
            }
            unit.inputs_set(&inputs);
        };
        let zeros = Values(vec![0.0; values.0.len()]);
        let tau = |values: &Values| -> Vec<f64> { l.tau.iter().map(|&vr| values.get(vr)).collect() };
        let warnings = |log: &[LogEntry]| log.iter().filter(|e| e.category == "logStatusWarning").count();

        let healthy = tau(&values);
        set(&mut unit, &mut values, &zeros);
        unit.update_outputs(&mut values, 0.0, &mut log).unwrap();
        assert_eq!(warnings(&log), 1, "{log:?}");
        assert!(log[0].message.contains("singular"), "{}", log[0].message);
        assert!(tau(&values).iter().all(|t| t.is_finite() && t.abs() < 1e5), "{:?}", tau(&values));
        // Normal inputs again before any step: exactly the healthy torque, no new warning.
        set(&mut unit, &mut values, &normal);
        unit.update_outputs(&mut values, 0.0, &mut log).unwrap();
        assert_eq!(tau(&values), healthy);
        assert_eq!(warnings(&log), 1);
        // A new entry warns again; staying inside, also across a step, does not.
        set(&mut unit, &mut values, &zeros);
        unit.update_outputs(&mut values, 0.0, &mut log).unwrap();
        assert_eq!(warnings(&log), 2);
        unit.step(&mut values, 0.0, 1e-3, &mut log).unwrap();
        set(&mut unit, &mut values, &zeros);
        unit.update_outputs(&mut values, 1e-3, &mut log).unwrap();
        assert_eq!(warnings(&log), 2, "{log:?}");
        // Back to normal inputs after steps with x_d = 0 (the generator followed that reference
        // for 2 ms, so the torque is large but regular).
        unit.step(&mut values, 1e-3, 1e-3, &mut log).unwrap();
        set(&mut unit, &mut values, &normal);
        unit.update_outputs(&mut values, 2e-3, &mut log).unwrap();
        assert_eq!(warnings(&log), 2);
        assert!(tau(&values).iter().all(|t| t.is_finite() && t.abs() < 1e4), "{:?}", tau(&values));

        // Near the singularity the damped torque is continuous in q (no 1/σ blow-up).
        let mut at = |q2: f64| {
            let mut v = zeros.clone();
            v.set(l.q[1], q2);
            v.set(l.qm[1], q2);
            set(&mut unit, &mut values, &v);
            unit.update_outputs(&mut values, 2e-3, &mut log).unwrap();
            tau(&values)
        };
        let (exact, near) = (at(0.0), at(1e-7));
        for i in 0..3 {
            assert!((exact[i] - near[i]).abs() <= 1e-3 * (1.0 + exact[i].abs()), "{exact:?} vs {near:?}");
        }
    }
}
