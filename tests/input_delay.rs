//! The controller under the two kinds of master, driven through the `Unit` trait as the FMI
//! layer drives it (inputs_set after every set, update_outputs before a read after a set or a
//! step): FlexArm + CartesianTrajectory + HybridCartesianJoint on S5-line.
//!
//! - Gauss–Seidel (examples/_scenario.py): after the step, set the controller's inputs, read τ,
//!   set it into the plant, step every unit.
//! - Jacobi (libcosim, fmpy's SSP runner): step every unit, read every output, then set every
//!   input: τ is read while the controller still holds the inputs of the step's start.
//!
//! input_delay_steps = -1 (auto) must behave exactly as 0 under the first and exactly as 1
//! under the second; with the prediction the Jacobi loop tracks as well as the Gauss–Seidel one.
//! A Jacobi master that reads the outputs again after setting the inputs gives the plant the
//! same torques.
use flexarm::units::hybrid::{self, HybridCartesianJoint};
use flexarm::units::plant::{self, Plant};
use flexarm::units::trajectory::{self, CartesianTrajectory};
use flexarm::units::{LogEntry, Unit, Values};

/// One unit with its values, as an FMU instance holds them.
struct Slave<U: Unit> {
    unit: U,
    values: Values,
    /// Outputs must be recomputed before the next read (set or step since).
    dirty: bool,
    time: f64,
    log: Vec<LogEntry>,
}

impl<U: Unit> Slave<U> {
    fn new(setup: impl FnOnce(&mut Values)) -> Self {
        let mut values = U::spec_for(3).start_values();
        setup(&mut values);
        Slave { unit: U::new(), values, dirty: false, time: 0.0, log: Vec::new() }
    }
    fn set(&mut self, vrs: &[u32], values: &[f64]) {
        for (&vr, &x) in vrs.iter().zip(values) {
            self.values.set(vr, x);
        }
        self.unit.inputs_set(vrs);
        self.dirty = true;
    }
    fn get(&mut self, vrs: &[u32]) -> Vec<f64> {
        if self.dirty {
            self.unit.update_outputs(&mut self.values, self.time, &mut self.log).expect("update_outputs");
            self.dirty = false;
        }
        vrs.iter().map(|&vr| self.values.get(vr)).collect()
    }
    fn initialize(&mut self) {
        self.unit.initialize(&mut self.values, self.time, &mut self.log).expect("initialize");
        self.unit.update_outputs(&mut self.values, self.time, &mut self.log).expect("update_outputs");
        self.dirty = false;
    }
    fn step(&mut self, h: f64) {
        self.unit.step(&mut self.values, self.time, h, &mut self.log).expect("step");
        self.time += h;
        self.dirty = true;
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Master {
    GaussSeidel,
    Jacobi,
    /// Jacobi, and the outputs read once more after the inputs were set (a master recording
    /// them, as examples/master's Jacobi loop does).
    JacobiRereading,
}

struct Trace {
    /// τ as the plant received it, at every communication point.
    tau: Vec<[f64; 3]>,
    max_ex: f64,
    warnings: usize,
}

/// A scenario for `t_end` at step `h` with the controller's input_delay_steps = `delay`, after
/// `setup` edited the trajectory's and the controller's start values.
fn run_with(master: Master, delay: i32, t_end: f64, h: f64, setup: impl FnOnce(&mut Values, &trajectory::Layout<2>, &mut Values, &hybrid::Layout)) -> Trace {
    let pl = plant::layout(3);
    let (_, tl) = trajectory::build::<2>(3);
    let (_, cl) = hybrid::build(3);
    let mut plant = Slave::<Plant<3>>::new(|v| {
        v.set(pl.solver.rtol, 1e-11);
        v.set(pl.solver.atol, 1e-13);
    });
    let mut traj = Slave::<CartesianTrajectory<2>>::new(|_| {});
    let mut ctrl = Slave::<HybridCartesianJoint<3>>::new(|v| v.set(cl.input_delay_steps, delay as f64));
    setup(&mut traj.values, &tl, &mut ctrl.values, &cl);

    let measured: Vec<u32> = [&pl.q, &pl.dq, &pl.qm, &pl.dqm].iter().flat_map(|v| v.iter().copied()).collect();
    let measured_in: Vec<u32> = [&cl.q, &cl.dq, &cl.qm, &cl.dqm].iter().flat_map(|v| v.iter().copied()).collect();
    let reference: Vec<u32> = tl.outputs.iter().flatten().copied().collect();
    let reference_in: Vec<u32> = cl.xd.iter().flatten().copied().collect();
    let tip = pl.tip.to_vec();

    // Initialization: every unit leaves it after its inputs were set from the others.
    plant.initialize();
    traj.initialize();
    let xd = traj.get(&reference);
    let state = plant.get(&measured);
    ctrl.set(&reference_in, &xd);
    ctrl.set(&measured_in, &state);
    ctrl.initialize();
    let tau = ctrl.get(&cl.tau);
    plant.set(&pl.tau, &tau);

    let steps = (t_end / h).round() as usize;
    let mut trace = Trace { tau: Vec::new(), max_ex: 0.0, warnings: 0 };
    for k in 0..=steps {
        match master {
            Master::GaussSeidel if k > 0 => {
                let xd = traj.get(&reference);
                let state = plant.get(&measured);
                ctrl.set(&reference_in, &xd);
                ctrl.set(&measured_in, &state);
                let tau = ctrl.get(&cl.tau);
                plant.set(&pl.tau, &tau);
            }
            Master::Jacobi | Master::JacobiRereading if k > 0 => {
                // Every output first, then every input.
                let tau = ctrl.get(&cl.tau);
                let xd = traj.get(&reference);
                let state = plant.get(&measured);
                plant.set(&pl.tau, &tau);
                ctrl.set(&reference_in, &xd);
                ctrl.set(&measured_in, &state);
                if master == Master::JacobiRereading {
                    ctrl.get(&cl.tau);
                }
            }
            _ => {}
        }
        let held = plant.get(&pl.tau);
        trace.tau.push([held[0], held[1], held[2]]);
        let (x, p) = (traj.get(&reference[..2]), plant.get(&tip));
        trace.max_ex = trace.max_ex.max(((x[0] - p[0]).powi(2) + (x[1] - p[1]).powi(2)).sqrt());
        if k == steps {
            break;
        }
        plant.step(h);
        traj.step(h);
        ctrl.step(h);
    }
    trace.warnings = ctrl.log.iter().filter(|e| e.category == "logStatusWarning").count();
    trace
}

/// S5-line, hybrid.
fn run(master: Master, delay: i32, t_end: f64, h: f64) -> Trace {
    run_with(master, delay, t_end, h, |_, _, _, _| {})
}

fn identical(a: &Trace, b: &Trace) -> bool {
    a.tau.len() == b.tau.len() && a.tau.iter().zip(&b.tau).all(|(x, y)| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()))
}

#[test]
fn auto_follows_the_master() {
    let h = 1e-3;
    let gs_auto = run(Master::GaussSeidel, -1, 6.0, h);
    let gs_current = run(Master::GaussSeidel, 0, 6.0, h);
    let jacobi_auto = run(Master::Jacobi, -1, 6.0, h);
    let jacobi_one = run(Master::Jacobi, 1, 6.0, h);
    let jacobi_current = run(Master::Jacobi, 0, 6.0, h);
    eprintln!(
        "S5-line hybrid through the units, h = 1 ms: Gauss-Seidel {:.3e}; Jacobi auto {:.3e}, Jacobi without prediction {:.3e}",
        gs_auto.max_ex, jacobi_auto.max_ex, jacobi_current.max_ex
    );
    assert!(identical(&gs_auto, &gs_current), "Gauss-Seidel: auto differs from input_delay_steps = 0");
    assert!(identical(&jacobi_auto, &jacobi_one), "Jacobi: auto differs from input_delay_steps = 1");
    assert!(!identical(&jacobi_auto, &jacobi_current), "the prediction changed nothing");
    // A read after the inputs were set does not reach the plant before the next step: the plant
    // gets the same torques, with auto and with 1.
    assert!(identical(&run(Master::JacobiRereading, -1, 6.0, h), &jacobi_auto), "re-reading changed the torques (auto)");
    assert!(identical(&run(Master::JacobiRereading, 1, 6.0, h), &jacobi_auto), "re-reading changed the torques (1)");
    // The same figures as the law-level loops in control::hybrid's tests.
    assert!(gs_auto.max_ex <= 5e-6, "Gauss-Seidel: {}", gs_auto.max_ex);
    assert!(jacobi_current.max_ex >= 1e-4, "Jacobi without prediction: {}", jacobi_current.max_ex);
    assert!(jacobi_auto.max_ex <= 1e-5, "Jacobi with prediction: {}", jacobi_auto.max_ex);
    for trace in [&gs_auto, &jacobi_auto, &jacobi_current] {
        assert_eq!(trace.warnings, 0, "no singular configuration on S5-line");
    }
}

/// The other S5 cases under a Jacobi master with auto: the thresholds of the law-level loops.
#[test]
fn jacobi_master_tracks_s5_naive_and_ellipse() {
    let naive = run_with(Master::Jacobi, -1, 6.0, 1e-3, |_, _, c, cl| c.set(cl.mode, 2.0));
    // S5-ellipse: the trajectory's shape 2 defaults, ξ = −0.2 q.
    let ellipse = |mode: f64| {
        run_with(Master::Jacobi, -1, 12.0, 1e-3, |t, tl, c, cl| {
            t.set(tl.shape, 2.0);
            t.set(tl.duration, 10.0);
            c.set(cl.criterion, 2.0);
            c.set(cl.lambda, 0.2);
            c.set(cl.mode, mode);
        })
    };
    let (ellipse_hybrid, ellipse_naive) = (ellipse(1.0), ellipse(2.0));
    eprintln!(
        "Jacobi auto, h = 1 ms: S5-line naive {:.3e}; S5-ellipse hybrid {:.3e}, naive {:.3e}",
        naive.max_ex, ellipse_hybrid.max_ex, ellipse_naive.max_ex
    );
    assert!(naive.max_ex <= 5e-6, "S5-line naive: {}", naive.max_ex);
    assert!(ellipse_hybrid.max_ex <= 2e-5, "S5-ellipse hybrid: {}", ellipse_hybrid.max_ex);
    assert!(ellipse_naive.max_ex <= 1e-4, "S5-ellipse naive: {}", ellipse_naive.max_ex);
}
