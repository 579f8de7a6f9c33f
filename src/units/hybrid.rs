//! HybridCartesianJoint: the chapter-5 controller (all joints elastic, planar task m = 2) as a
//! co-simulation unit. See [`crate::control::hybrid`] for the law.
//!
//! Timing: `tau` and the `q_md` family are direct-feedthrough outputs, computed in
//! `update_outputs` from the current inputs and the controller state (q_ld, q̇_ld) at the same
//! instant. `step` integrates (q_ld, q̇_ld) over the communication step with classical RK4
//! (⌈h / generator.max_step⌉ substeps); inside the step the reference is the Taylor polynomial
//! of x_d built from the sampled x_d … x_d⁽⁴⁾ at the step's start (x_d error O(h⁵)): the inputs
//! are only known at communication points and the trajectory supplies the derivatives exactly.
//! After a step the FMI layer asks for `update_outputs` before the next getter, so the outputs
//! are computed once per communication point, from the inputs the master has just set.
use super::{DefaultExperiment, LogEntry, ModelSpec, TableBuilder, Unit, UnitDoc, UnitError, Values, table::standard_log_categories};
use super::arm_table::{ArmRole, ArmRow, ArmTable};
use super::checks::{choice, finite_nonneg, finite_positive};
use crate::arm::ArmState;
use crate::control::hybrid::{Command, Criterion, Gains, HybridLaw, Mode, integrate_generator};
use nalgebra::{SVector, Vector2};
use serde::{Deserialize, Serialize};

/// Value references of the table, kept from the function that builds it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Layout {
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
    /// The controller's own copy of the arm (`model.*`).
    pub model: ArmTable,
    pub q: Vec<u32>,
    pub dq: Vec<u32>,
    pub qm: Vec<u32>,
    pub dqm: Vec<u32>,
    /// `[x_d, ẋ_d, ẍ_d, x_d⁽³⁾, x_d⁽⁴⁾]`, each (x, y).
    pub xd: [[u32; 2]; 5],
    pub tau: Vec<u32>,
    pub e_x: [u32; 2],
    pub q_ld: Vec<u32>,
    pub dq_ld: Vec<u32>,
    pub q_md: Vec<u32>,
    pub dq_md: Vec<u32>,
    pub d2q_md: Vec<u32>,
}

/// The arm parameters the law uses; the model has no spring damping or friction and every
/// joint elastic (the missing rows take [`crate::arm::ArmParams::thesis`]).
const MODEL_ROWS: &[&[ArmRow]] = {
    use ArmRow::*;
    &[&[Length], &[Mass], &[Com], &[Inertia], &[Stiffness], &[MotorInertia], &[Gravity]]
};

/// Default link angles of the input start values: the thesis' [60°, −120°, 60°], 0 beyond.
fn start_angle(i: usize) -> f64 {
    [60.0f64, -120.0, 60.0].get(i).copied().unwrap_or(0.0).to_radians()
}

pub fn build(joints: usize) -> (ModelSpec, Layout) {
    let n = joints;
    let mut b = TableBuilder::new();
    let g = Gains::THESIS;
    let beta_p = b.parameter("beta_p", Some("1/s2"), g.beta_p, "Cartesian position gain β_p (5.5.4, 5.5.5)").min(0.0).vr();
    let beta_v = b.parameter("beta_v", Some("1/s"), g.beta_v, "Cartesian velocity gain β_v (5.5.4, 5.5.5)").min(0.0).vr();
    let kappa_p = b.parameter("kappa_p", Some("1/s2"), g.kappa_p, "Link position gain κ_p (5.5.5; unused in naive mode)").min(0.0).vr();
    let kappa_v = b.parameter("kappa_v", Some("1/s"), g.kappa_v, "Link velocity gain κ_v (5.5.5; unused in naive mode)").min(0.0).vr();
    let k_pm = b.parameter("K_pm", Some("1/s2"), g.k_pm, "Motor position gain K_pm (5.3.4)").min(0.0).vr();
    let k_vm = b.parameter("K_vm", Some("1/s"), g.k_vm, "Motor velocity gain K_vm (5.3.4)").min(0.0).vr();
    let criterion = b
        .integer_parameter("criterion", 1, "Redundancy criterion: 1 = minimum joint acceleration (xi = 0), 2 = joint range, xi = -lambda * grad(1/2 sum q^2) = -lambda q (5.8.1)")
        .min(1.0)
        .max(2.0)
        .vr();
    let lambda = b.parameter("lambda", Some("1/s2"), 0.2, "Gain λ of the joint-range criterion (criterion = 2)").min(0.0).vr();
    let mode = b.integer_parameter("mode", 1, "mode: 1 = hybrid (5.5.5), 2 = naive (5.5.2, kappa_p = kappa_v = 0)").min(1.0).max(2.0).vr();
    let max_step = b.parameter("generator.max_step", Some("s"), 2.5e-4, "Largest RK4 substep of the desired-link-motion integration inside doStep").min(0.0).vr();
    let model = ArmTable::add(&mut b, n, "model.", ArmRole::Model, MODEL_ROWS);

    let per_joint = |b: &mut TableBuilder, name: &str, unit: &'static str, start: &dyn Fn(usize) -> f64, what: &str| -> Vec<u32> {
        (0..n).map(|i| b.input(format!("{name}[{}]", i + 1), Some(unit), start(i), format!("{what} {}", i + 1)).vr()).collect()
    };
    let q = per_joint(&mut b, "q", "rad", &start_angle, "Measured link angle q_l of joint");
    let dq = per_joint(&mut b, "dq", "rad/s", &|_| 0.0, "Measured link rate of joint");
    let qm = per_joint(&mut b, "qm", "rad", &start_angle, "Measured motor angle q_m of joint");
    let dqm = per_joint(&mut b, "dqm", "rad/s", &|_| 0.0, "Measured motor rate of joint");
    // Default reference: the tip of the default start configuration with the default model.
    let (mut theta, mut tip) = (0.0, [0.0f64; 2]);
    for i in 0..n {
        theta += start_angle(i);
        tip[0] += theta.cos();
        tip[1] += theta.sin();
    }
    let names = ["xd", "dxd", "d2xd", "d3xd", "d4xd"];
    let units = ["m", "m/s", "m/s2", "m/s3", "m/s4"];
    let xd: [[u32; 2]; 5] = std::array::from_fn(|d| {
        std::array::from_fn(|k| {
            let start = if d == 0 { tip[k] } else { 0.0 };
            b.input(format!("{}[{}]", names[d], k + 1), Some(units[d]), start, format!("Desired tip path, time derivative {d}, {} component", ["x", "y"][k])).vr()
        })
    });
    let all_inputs: Vec<u32> = q.iter().chain(&dq).chain(&qm).chain(&dqm).copied().chain(xd.iter().flatten().copied()).collect();
    let ex_inputs: Vec<u32> = q.iter().copied().chain(xd[0]).collect();
    let out = |b: &mut TableBuilder, name: &str, unit: &'static str, what: &str, deps: Option<&[u32]>| -> Vec<u32> {
        (0..n)
            .map(|i| {
                let row = b.output(format!("{name}[{}]", i + 1), Some(unit), format!("{what} {}", i + 1));
                match deps {
                    Some(d) => row.depends_on(d).vr(),
                    None => row.vr(),
                }
            })
            .collect()
    };
    let tau = out(&mut b, "tau", "N.m", "Motor torque (5.3.4) of joint", Some(&all_inputs));
    let e_x = std::array::from_fn(|k| b.output(format!("e_x[{}]", k + 1), Some("m"), format!("Tip error x_d − Λ(q_l), {} component", ["x", "y"][k])).depends_on(&ex_inputs).vr());
    let q_ld = out(&mut b, "q_ld", "rad", "Desired link angle (state of 5.5.4) of joint", None);
    let dq_ld = out(&mut b, "dq_ld", "rad/s", "Desired link rate (state of 5.5.4) of joint", None);
    let q_md = out(&mut b, "q_md", "rad", "Desired motor angle (5.5.5) of joint", Some(&all_inputs));
    let dq_md = out(&mut b, "dq_md", "rad/s", "Desired motor rate (exact time derivative of 5.5.5) of joint", Some(&all_inputs));
    let d2q_md = out(&mut b, "d2q_md", "rad/s2", "Desired motor acceleration (exact 2nd time derivative of 5.5.5) of joint", Some(&all_inputs));

    let layout = Layout {
        beta_p, beta_v, kappa_p, kappa_v, k_pm, k_vm, criterion, lambda, mode, max_step,
        model,
        q, dq, qm, dqm, xd, tau, e_x, q_ld, dq_ld, q_md, dq_md, d2q_md,
    };
    let eq = |n: &str, f: &str, e: &str| (n.to_string(), f.to_string(), e.to_string());
    let spec = ModelSpec {
        model_identifier: "HybridCartesianJoint".into(),
        model_name: "HybridCartesianJoint".into(),
        description: "Hybrid Cartesian-joint control of a redundant planar arm with all joints elastic (Lin 1993, ch. 5)".into(),
        variables: b.finish(),
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 6.0, tolerance: 1e-8, step_size: 1e-3 },
        log_categories: standard_log_categories(false),
        tolerance_parameter: None,
        doc: UnitDoc {
            summary: "The controller of chapter 5 of Z. Lin's thesis for an N-joint planar arm whose joints are all elastic: \
                      a generator integrates the desired link motion q_ld (5.5.4) from q_ld(0) = q_l(0) (the inputs at \
                      fmi2ExitInitializationMode), q̇_ld(0) = 0; a link level gives the desired motor angle q_md (5.5.5) \
                      (or the naive 5.5.2 with mode = 2); a motor level gives the torque (5.3.4). q̇_md and q̈_md are exact: \
                      the model's q̈_l (5.7.4), q_l⁽³⁾ (5.7.5) and q_ld⁽³⁾ are propagated as dual-number jets through the \
                      same arm code the plant uses. The controller has its own copy of the model (model.*), so that model \
                      mismatch can be studied; it has no spring damping or friction. Inside doStep the reference is the \
                      Taylor polynomial of x_d from the sampled x_d…x_d⁽⁴⁾, and q_ld is integrated by RK4. Differences from \
                      the project's reading (control-laws.md): none in the law; the generator's ė_x, e_x are taken at the \
                      generator's own state (ẋ_d − J(q_ld) q̇_ld, x_d − Λ(q_ld)), as control-laws.md states, which the thesis \
                      prints ambiguously; the naive mode still integrates q_ld (scenarios.md)."
                .into(),
            equations: vec![
                eq("5.5.4", "q̈_ld = J⁺(ẍ_d + β_v(ẋ_d − J q̇_ld) + β_p(x_d − Λ(q_ld)) − J̇ q̇_ld) + N ξ(q_ld)", "desired link motion; J, J̇, N at (q_ld, q̇_ld); printed J⁻¹ read as J⁺ = Jᵀ(JJᵀ)⁻¹, N = I − J⁺J"),
                eq("5.5.5", "q_md = K⁻¹{D[J⁺(ẍ_d + β_v ė_x + β_p e_x − J̇ q̇_l) + N ξ(q_l) + κ_v(q̇_ld − q̇_l) + κ_p(q_ld − q_l)] + C + G + K q_l}", "e_x = x_d − Λ(q_l); D, C, G, J, J̇, N at the measured (q_l, q̇_l); printed D_p, e_v, K_v read as D_l, e_x, K"),
                eq("5.5.2", "q_md as 5.5.5 with κ_p = κ_v = 0", "naive baseline (mode = 2)"),
                eq("5.3.4", "τ = D_m(q̈_md + K_vm(q̇_md − q̇_m) + K_pm(q_md − q_m)) + K(q_m − q_l)", "gives ë_m + K_vm ė_m + K_pm e_m = 0, e_m = q_md − q_m (printed q̇_md read as q̈_md; spring term outside D_m)"),
                eq("5.7.4", "q̈_l = D⁻¹(K(q_m − q_l) − C − G)", "model link acceleration at the measured state"),
                eq("5.7.5", "q_l⁽³⁾ = d/dt of 5.7.4", "evaluated exactly on a first-order dual jet of (q_l, q̇_l, q_m)"),
                eq("5.8.1", "f = ½ Σ q_i², ξ = −λ ∇f = −λ q", "criterion = 2; criterion = 1: ξ = 0 (minimum joint acceleration)"),
            ],
            example: "# wire FlexArm (q, dq, qm, dqm) and CartesianTrajectory (xd … d4xd) to the inputs,\n\
                      # read tau right after setting the inputs (direct feedthrough), then doStep all units.\n\
                      # See examples/s5_line.py and examples/_scenario.py."
                .into(),
        },
    };
    (spec, layout)
}

pub fn spec(joints: usize) -> ModelSpec {
    build(joints).0
}

fn layout_for<const N: usize>() -> Layout {
    build(N).1
}

/// Most generator substeps in one doStep (a larger step is discarded).
const MAX_SUBSTEPS: usize = 100_000;

/// The controller unit for N joints.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct HybridCartesianJoint<const N: usize> {
    /// Derived from the table, so never part of a saved state (a corrupted copy could not
    /// then redirect reads and writes).
    #[serde(skip, default = "layout_for::<N>")]
    layout: Layout,
    law: Option<HybridLaw<N>>,
    max_step: f64,
    q_ld: SVector<f64, N>,
    dq_ld: SVector<f64, N>,
}

impl<const N: usize> HybridCartesianJoint<N> {
    fn read_law(&self, values: &Values) -> Result<(HybridLaw<N>, f64), UnitError> {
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
        let model = l.model.read::<N>(values)?;
        Ok((HybridLaw { model, gains, criterion, mode }, max_step))
    }

    /// The measured state and the reference from the inputs; a non-finite input is an error naming it.
    fn read_inputs(&self, values: &Values) -> Result<(ArmState<f64, N>, [Vector2<f64>; 5]), UnitError> {
        let l = &self.layout;
        for (name, vrs) in [("q", &l.q), ("dq", &l.dq), ("qm", &l.qm), ("dqm", &l.dqm)] {
            for (i, &vr) in vrs.iter().enumerate() {
                let x = values.get(vr);
                if !x.is_finite() {
                    return Err(UnitError::Error(format!("input {name}[{}] = {x} is not finite", i + 1)));
                }
            }
        }
        let names = ["xd", "dxd", "d2xd", "d3xd", "d4xd"];
        for d in 0..5 {
            for k in 0..2 {
                let x = values.get(l.xd[d][k]);
                if !x.is_finite() {
                    return Err(UnitError::Error(format!("input {}[{}] = {x} is not finite", names[d], k + 1)));
                }
            }
        }
        let v = |vrs: &[u32]| SVector::<f64, N>::from_fn(|i, _| values.get(vrs[i]));
        let state = ArmState { q: v(&l.q), dq: v(&l.dq), qm: v(&l.qm), dqm: v(&l.dqm) };
        let xd = std::array::from_fn(|d| Vector2::new(values.get(l.xd[d][0]), values.get(l.xd[d][1])));
        Ok((state, xd))
    }

    fn law(&self) -> Result<&HybridLaw<N>, UnitError> {
        self.law.as_ref().ok_or_else(|| UnitError::Error("the controller is not initialized".into()))
    }

    fn command(&self, values: &Values) -> Result<Command<N>, UnitError> {
        let (state, xd) = self.read_inputs(values)?;
        self.law()?.command(&state, &self.q_ld, &self.dq_ld, &xd).ok_or_else(|| {
            UnitError::Error(format!(
                "singular configuration: J Jᵀ or D not invertible at q = {:?} or q_ld = {:?}",
                state.q.as_slice(),
                self.q_ld.as_slice()
            ))
        })
    }

    fn write(&self, values: &mut Values, cmd: &Command<N>) {
        let l = &self.layout;
        for i in 0..N {
            values.set(l.tau[i], cmd.tau[i]);
            values.set(l.q_ld[i], self.q_ld[i]);
            values.set(l.dq_ld[i], self.dq_ld[i]);
            values.set(l.q_md[i], cmd.q_md[i]);
            values.set(l.dq_md[i], cmd.dq_md[i]);
            values.set(l.d2q_md[i], cmd.d2q_md[i]);
        }
        values.set(l.e_x[0], cmd.e_x[0]);
        values.set(l.e_x[1], cmd.e_x[1]);
    }

    /// The desired link state (q_ld, q̇_ld).
    pub fn desired_links(&self) -> (SVector<f64, N>, SVector<f64, N>) {
        (self.q_ld, self.dq_ld)
    }
}

impl<const N: usize> Unit for HybridCartesianJoint<N> {
    fn spec_for(joints: usize) -> ModelSpec {
        spec(joints)
    }
    fn new() -> Self {
        Self { layout: layout_for::<N>(), law: None, max_step: 2.5e-4, q_ld: SVector::zeros(), dq_ld: SVector::zeros() }
    }
    fn initialize(&mut self, values: &mut Values, _time: f64, _log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        let (law, max_step) = self.read_law(values)?;
        let (state, _) = self.read_inputs(values)?;
        let mut next = self.clone();
        next.law = Some(law);
        next.max_step = max_step;
        next.q_ld = state.q;
        next.dq_ld = SVector::zeros();
        let cmd = next.command(values)?;
        next.write(values, &cmd);
        *self = next;
        Ok(())
    }
    fn update_outputs(&mut self, values: &mut Values, _time: f64, _log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        let cmd = self.command(values)?;
        self.write(values, &cmd);
        Ok(())
    }
    fn step(&mut self, values: &mut Values, _time: f64, step_size: f64, _log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        let (_, xd) = self.read_inputs(values)?;
        let law = self.law()?;
        // Bounded, so that a tiny generator.max_step or a huge step cannot hang doStep.
        let substeps = (step_size / self.max_step).ceil();
        if !(substeps <= MAX_SUBSTEPS as f64) {
            return Err(UnitError::Discard(format!(
                "a step of {step_size} s needs {substeps} substeps of generator.max_step = {} s, more than {MAX_SUBSTEPS}",
                self.max_step
            )));
        }
        let substeps = (substeps as usize).max(1);
        let (q_ld, dq_ld) = integrate_generator(law, &self.q_ld, &self.dq_ld, &xd, step_size, substeps)
            .ok_or_else(|| UnitError::Error(format!("singular configuration of the desired links q_ld = {:?}", self.q_ld.as_slice())))?;
        if !(q_ld.iter().chain(dq_ld.iter()).all(|x| x.is_finite())) {
            return Err(UnitError::Error("the desired link motion q_ld became non-finite".into()));
        }
        self.q_ld = q_ld;
        self.dq_ld = dq_ld;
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
        bad.set(l.model.mass[1], -1.0);
        let e = HybridCartesianJoint::<3>::new().initialize(&mut bad, 0.0, &mut log).unwrap_err();
        assert!(format!("{e}").contains("model.link[2].mass"), "{e}");
        let mut bad = spec.start_values();
        bad.set(l.mode, 3.0);
        assert!(format!("{}", HybridCartesianJoint::<3>::new().initialize(&mut bad, 0.0, &mut log).unwrap_err()).contains("mode"));
        values.set(l.dqm[2], f64::NAN);
        let e = unit.update_outputs(&mut values, 1e-3, &mut log).unwrap_err();
        assert!(format!("{e}").contains("dqm[3]"), "{e}");
    }
}
