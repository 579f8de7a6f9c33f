//! The Rust master of `examples/master` (used by `examples/master/s5_master.rs`) on the packed FMUs:
//! the S5-line figures of `tests/python/test_ch5.py` with its Gauss–Seidel loop, what a Jacobi
//! master changes, and the scenario loader.
//!
//! The FMUs come from `FLEXARM_FMU_DIR`, or are built as in `tests/fmi_layer.rs` into
//! `target/fmi-layer-test/dist`.
#[path = "../examples/master/mod.rs"]
mod master;

mod common;
use common::fmu_dir;
use std::path::{Path, PathBuf};

use master::cosim::{Master, Method};
use master::scenario::Scenario;
use master::{MasterError, Trajectory, format_e12, s5};


fn scenario_file(family: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join("scenarios").join(format!("{family}.toml"))
}

fn s5_line() -> Scenario {
    Scenario::from_file(&scenario_file("s5_line")).expect("examples/scenarios/s5_line.toml loads")
}

fn run(scenario: &Scenario, case: &str, method: Method, stop_time: Option<f64>, record: &[String]) -> (Master, Trajectory) {
    let master = Master::load(scenario, fmu_dir(), case, method, None, stop_time).expect("scenario loads");
    let data = master.run(record).expect("run succeeds");
    (master, data)
}

fn s5_metrics(case: &str, method: Method) -> s5::Metrics {
    let (_, data) = run(&s5_line(), case, method, None, &s5::record_list(3, 2));
    s5::Metrics::of(&data, 3).expect("metrics")
}

/// S5-line with the controller's `input_delay_steps` for Jacobi runs set to `delay` (the
/// scenario file's `[jacobi]` override sets 1).
fn s5_line_with_delay(delay: i64) -> Scenario {
    let mut scenario = s5_line();
    scenario.jacobi.entry("ctrl".into()).or_default().insert("input_delay_steps".into(), toml::Value::Integer(delay));
    scenario
}

// ---------------------------------------------------------------- the S5-line figures

#[test]
fn s5_line_hybrid_gauss_seidel_tracks_to_micrometres() {
    let m = s5_metrics("hybrid", Method::GaussSeidel);
    assert!(m.max_abs_ex_m <= 5e-6, "{m:?}");
    assert!(m.final_abs_ex_m <= 1e-8, "{m:?}");
}

#[test]
fn s5_line_naive_gauss_seidel_tracks() {
    let m = s5_metrics("naive", Method::GaussSeidel);
    assert!(m.max_abs_ex_m <= 1e-5, "{m:?}");
}

/// The largest |a − b| over the points of column `name` of two runs, and the largest |b|.
fn largest_difference(a: &Trajectory, b: &Trajectory, name: &str) -> (f64, f64) {
    let (a, b) = (a.column(name).unwrap(), b.column(name).unwrap());
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    (a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max), scale)
}

#[test]
fn one_generator_substep_per_millisecond_is_converged() {
    // The default generator.max_step (1 ms: one RK4 step of the desired link motion per
    // communication step) against 16 substeps of 62.5 µs, on S5-line (ξ = 0) and S5-ellipse
    // (ξ = −λq) hybrid: the README quotes e_x within 9e-12 m (largest |e_x| 2e-6 / 3e-6 m) and
    // the torque within 1e-9 relative; the plant's own rtol-1e-11 noise is of the same order.
    let record: Vec<String> = ["ctrl.e_x", "ctrl.tau", "ctrl.q_ld"].map(String::from).to_vec();
    for family in ["s5_line", "s5_ellipse"] {
        let default = Scenario::from_file(&scenario_file(family)).expect("scenario loads");
        let mut fine = default.clone();
        fine.case.get_mut("hybrid").unwrap().entry("ctrl".into()).or_default().insert("generator.max_step".into(), toml::Value::Float(6.25e-5));
        let (_, coarse) = run(&default, "hybrid", Method::GaussSeidel, None, &record);
        let (_, fine) = run(&fine, "hybrid", Method::GaussSeidel, None, &record);
        let difference = |name: &str| largest_difference(&coarse, &fine, name);
        for name in ["ctrl.e_x[1]", "ctrl.e_x[2]"] {
            let (diff, _) = difference(name);
            assert!(diff > 0.0 && diff <= 9e-11, "{family} {name}: {diff:.3e} m");
        }
        for name in ["ctrl.tau[1]", "ctrl.tau[2]", "ctrl.tau[3]", "ctrl.q_ld[1]", "ctrl.q_ld[2]", "ctrl.q_ld[3]"] {
            let (diff, scale) = difference(name);
            assert!(diff <= 1e-8 * scale, "{family} {name}: {diff:.3e} of {scale:.3e}");
        }
    }
}

#[test]
fn the_compensation_in_step_tolerance_is_converged() {
    // FlexCompensation's default solver.rtol/atol (1e-8/1e-10) against 1e-12/1e-14 on
    // S6-line-midmass: the README quotes τ within 4.5e-11 relative (indirect) and 2.0e-8
    // (direct), ξ_p within 1.6e-9.
    let record: Vec<String> = ["ctrl.tau", "ctrl.gamma", "ctrl.xi_p", "plant.q"].map(String::from).to_vec();
    let scenario = Scenario::from_file(&scenario_file("s6_line_midmass")).expect("scenario loads");
    for (case, tau_bound, state_bound) in [("compensation", 4.5e-10, 4.5e-10), ("direct", 2e-7, 1.6e-8)] {
        let mut tight = scenario.clone();
        let ctrl = tight.case.get_mut(case).unwrap().entry("ctrl".into()).or_default();
        ctrl.insert("solver.rtol".into(), toml::Value::Float(1e-12));
        ctrl.insert("solver.atol".into(), toml::Value::Float(1e-14));
        let (_, default) = run(&scenario, case, Method::GaussSeidel, None, &record);
        let (_, tight) = run(&tight, case, Method::GaussSeidel, None, &record);
        let relative = |name: &str| {
            let (difference, scale) = largest_difference(&default, &tight, name);
            difference / scale
        };
        for i in 1..=3 {
            let tau = relative(&format!("ctrl.tau[{i}]"));
            assert!(tau <= tau_bound, "{case} tau[{i}]: {tau:.3e} relative");
        }
        let state = if case == "direct" { relative("ctrl.xi_p[1]") } else { relative("ctrl.gamma[3]") };
        assert!(state <= state_bound, "{case}: controller state {state:.3e} relative");
    }
}

#[test]
fn records_start_at_the_initial_pose_and_follow_the_step() {
    // S5-line starts at q = [60, -120, 60] deg with the tip at (2, 0); the desired path starts there.
    let record: Vec<String> = ["traj.xd", "plant.tip", "plant.q"].map(String::from).to_vec();
    let (master, data) = run(&s5_line(), "hybrid", Method::GaussSeidel, Some(0.5), &record);
    assert_eq!(data.columns, ["traj.xd[1]", "traj.xd[2]", "plant.tip[1]", "plant.tip[2]", "plant.q[1]", "plant.q[2]", "plant.q[3]"]);
    assert_eq!(data.time.len(), 501);
    assert_eq!(data.time[1], master.step());
    assert_eq!(*data.time.last().unwrap(), 0.5);
    let first = &data.values[..7];
    for (value, expected) in first.iter().zip([2.0, 0.0, 2.0, 0.0, 60f64.to_radians(), -120f64.to_radians(), 60f64.to_radians()]) {
        assert!((value - expected).abs() < 1e-12, "{first:?}");
    }
}

// ---------------------------------------------------------------- start times other than 0

#[test]
fn a_later_start_runs_the_same_loop_bit_for_bit() {
    // fmi2SetupExperiment(startTime = t_0): the trajectory's motion starts at t_0 and nothing else
    // depends on time, so every recorded value equals that of the run from 0, under both master
    // loops (Jacobi: the controllers' one-step prediction too), for all three controllers.
    let record: Vec<String> = ["traj.xd", "traj.d4xd", "plant.tip", "plant.q", "plant.dq", "plant.tau", "ctrl.tau"].map(String::from).to_vec();
    for (family, case) in [("s5_line", "hybrid"), ("s6_line_midmass", "compensation"), ("s4_impact", "rho1_k1e5")] {
        let scenario = Scenario::from_file(&scenario_file(family)).expect("scenario loads");
        for method in [Method::GaussSeidel, Method::Jacobi] {
            let master = |t0: f64| Master::load(&scenario, fmu_dir(), case, method, None, Some(1.8)).unwrap().starting_at(t0).unwrap();
            let from_zero = master(0.0).run(&record).expect("run from 0");
            for t0 in [100.0, -3.5] {
                let shifted = master(t0).run(&record).expect("run from t_0");
                let context = format!("{family} {case} {method:?} t_0 = {t0}");
                assert_eq!(shifted.columns, from_zero.columns);
                assert_eq!(shifted.values, from_zero.values, "{context}");
                assert_eq!(shifted.time[0], t0, "{context}");
                assert!((shifted.time.last().unwrap() - t0 - 1.8).abs() < 1e-12, "{context}");
            }
        }
    }
    assert!(Master::load(&s5_line(), fmu_dir(), "hybrid", Method::GaussSeidel, None, None).unwrap().starting_at(f64::NAN).is_err());
}

// ---------------------------------------------------------------- Jacobi against Gauss-Seidel

/// Over the first second of S5-line hybrid: the torque the plant was given (`plant.tau`, an input
/// reads back as set), the controller's output `ctrl.tau` at every point, and the controller's
/// inputs `ctrl.xd`, `ctrl.q` against their sources.
struct Torques {
    given: Vec<Vec<f64>>,
    output: Vec<Vec<f64>>,
    inputs_lag: f64,
}

fn torques(method: Method, input_delay_steps: i64) -> Torques {
    let record: Vec<String> = ["plant.tau", "ctrl.tau", "traj.xd", "ctrl.xd", "plant.q", "ctrl.q"].map(String::from).to_vec();
    let (_, data) = run(&s5_line_with_delay(input_delay_steps), "hybrid", method, Some(1.0), &record);
    let columns = |name: &str, n: usize| -> Vec<Vec<f64>> { (1..=n).map(|i| data.column(&format!("{name}[{i}]")).unwrap()).collect() };
    let lag = |a: Vec<Vec<f64>>, b: Vec<Vec<f64>>| a.iter().flatten().zip(b.iter().flatten()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    let inputs_lag = lag(columns("traj.xd", 2), columns("ctrl.xd", 2)).max(lag(columns("plant.q", 3), columns("ctrl.q", 3)));
    Torques { given: columns("plant.tau", 3), output: columns("ctrl.tau", 3), inputs_lag }
}

#[test]
fn gauss_seidel_gives_the_plant_the_torque_of_the_same_point() {
    let t = torques(Method::GaussSeidel, -1);
    assert_eq!(t.inputs_lag, 0.0);
    assert_eq!(t.given, t.output);
}

#[test]
fn jacobi_without_prediction_gives_the_plant_the_torque_of_the_previous_point() {
    // The plant gets the controller output read after the previous step, before the controller
    // received the current plant outputs: early in the run, while the loops have not drifted
    // apart, that is the output recorded one point earlier to far better than a step's change.
    let t = torques(Method::Jacobi, 0);
    assert_eq!(t.inputs_lag, 0.0, "sources without feedthrough reach the controller at the current point");
    for i in 0..3 {
        for k in 2..=10 {
            let step_change = (t.output[i][k] - t.output[i][k - 1]).abs();
            assert!(step_change > 1e-4, "joint {i} k {k}: {step_change}");
            assert!((t.given[i][k] - t.output[i][k - 1]).abs() < 0.01 * step_change, "joint {i} k {k}");
        }
    }
}

#[test]
fn jacobi_with_prediction_gives_the_plant_the_torque_of_the_same_point() {
    // Read right after the step, the controller still holds the inputs of the previous point and
    // predicts them to the current one (auto: they were not set since the step); the output
    // recorded after the master set the current inputs is computed from those. Summed over the
    // first second the torque the plant gets is far closer to the output of the same point than
    // to that of the previous one. What remains is the reference's Taylor prediction, which
    // stops at x_d⁽⁴⁾: at the start of the nonic law x_d⁽⁴⁾ grows linearly from 0 and its
    // prediction lags like the input itself (given − output ≈ 3e-3 N·m there, 1e-3 later).
    let t = torques(Method::Jacobi, -1);
    let distance = |lag: usize| -> f64 {
        (0..3).map(|i| (1..t.given[i].len()).map(|k| (t.given[i][k] - t.output[i][k - lag]).abs()).sum::<f64>()).sum()
    };
    let (same, previous) = (distance(0), distance(1));
    eprintln!("Σ|given − output| over 1 s: same point {same:.3e}, previous point {previous:.3e}");
    assert!(same < 0.2 * previous, "same point {same:.3e}, previous point {previous:.3e}");
    // input_delay_steps = 1 hands the plant exactly the same torques (its outputs read again after
    // the master set new inputs are predicted once more, but those do not reach the plant).
    assert_eq!(torques(Method::Jacobi, 1).given, t.given);
}

#[test]
fn jacobi_master_tracks_as_gauss_seidel_with_the_prediction() {
    let metrics = |delay: i64| {
        let (_, data) = run(&s5_line_with_delay(delay), "hybrid", Method::Jacobi, None, &s5::record_list(3, 2));
        s5::Metrics::of(&data, 3).expect("metrics")
    };
    let gauss_seidel = s5_metrics("hybrid", Method::GaussSeidel);
    let (predicted, one, lagged) = (metrics(-1), metrics(1), metrics(0));
    for m in [&predicted, &one] {
        assert!(m.max_abs_ex_m <= 1e-5 && m.max_abs_ex_m <= 1.5 * gauss_seidel.max_abs_ex_m, "{m:?} vs {gauss_seidel:?}");
    }
    assert!(lagged.max_abs_ex_m >= 1e-4 && lagged.max_abs_ex_m > 100.0 * gauss_seidel.max_abs_ex_m, "{lagged:?} vs {gauss_seidel:?}");
}

#[test]
fn jacobi_overrides_apply_or_are_skipped_with_a_note() {
    let scenario = s5_line();
    let gauss_seidel = Master::load(&scenario, fmu_dir(), "hybrid", Method::GaussSeidel, None, None).unwrap();
    assert!(gauss_seidel.notes().is_empty(), "{:?}", gauss_seidel.notes());
    let jacobi = Master::load(&scenario, fmu_dir(), "hybrid", Method::Jacobi, None, None).unwrap();
    if jacobi.has_variable("ctrl", "input_delay_steps") {
        assert!(jacobi.notes().is_empty(), "{:?}", jacobi.notes());
    } else {
        assert_eq!(jacobi.notes().len(), 1);
        assert!(jacobi.notes()[0].contains("ctrl.input_delay_steps"), "{:?}", jacobi.notes());
    }
}

// ---------------------------------------------------------------- the scenario loader

const BRIEF_LAYOUT: &str = r#"
name = "two units"
stop_time = 0.01
step = 1e-3
[[component]]
name = "traj"
fmu = "CartesianTrajectory"
start = { shape = 1, duration = 4.0, "line.end[1]" = 1 }
[[component]]
name = "ctrl"
fmu = "HybridCartesianJoint"
connections = [["traj.xd", "ctrl.xd"], ["traj.dxd", "ctrl.dxd"]]
[case.only]
traj = { duration = 2.0 }
"#;

#[test]
fn connections_may_sit_in_a_component_table() {
    let scenario = Scenario::from_toml(BRIEF_LAYOUT, Path::new("inline")).unwrap();
    let connections: Vec<[&String; 2]> = scenario.connections().collect();
    assert_eq!(connections.len(), 2);
    let record: Vec<String> = ["traj.xd", "ctrl.xd", "ctrl.dxd", "traj.dxd"].map(String::from).to_vec();
    let (_, data) = run(&scenario, "only", Method::GaussSeidel, None, &record);
    for i in 1..=2 {
        assert_eq!(data.column(&format!("traj.xd[{i}]")).unwrap(), data.column(&format!("ctrl.xd[{i}]")).unwrap());
        assert_eq!(data.column(&format!("traj.dxd[{i}]")).unwrap(), data.column(&format!("ctrl.dxd[{i}]")).unwrap());
    }
}

#[test]
fn case_overrides_replace_in_place_and_append() {
    let scenario = Scenario::from_toml(BRIEF_LAYOUT, Path::new("inline")).unwrap();
    let start = scenario.start_values("traj", "only").unwrap();
    let keys: Vec<&str> = start.keys().map(String::as_str).collect();
    assert_eq!(keys, ["shape", "duration", "line.end[1]"]);
    assert_eq!(start["duration"].as_float(), Some(2.0));
    let hybrid = s5_line().start_values("ctrl", "hybrid").unwrap();
    assert_eq!(hybrid["mode"].as_integer(), Some(1));
}

#[test]
fn the_integer_start_moves_the_line_end() {
    // `"line.end[1]" = 1` is a TOML integer for a Real variable: it is set as 1.0.
    let scenario = Scenario::from_toml(BRIEF_LAYOUT, Path::new("inline")).unwrap();
    let master = Master::load(&scenario, fmu_dir(), "only", Method::GaussSeidel, None, Some(3.0)).unwrap();
    let data = master.run(&["traj.xd".to_string()]).unwrap();
    assert!((data.column("traj.xd[1]").unwrap().last().unwrap() - 1.0).abs() < 1e-12);
}

#[test]
fn jacobi_overrides_replace_the_case_values_only_for_jacobi() {
    // The case makes the line 2 s long, the Jacobi override 2.5 s: at 2.2 s only the
    // Gauss-Seidel run has arrived at line.end[1] = 1.
    let text = format!("{BRIEF_LAYOUT}[jacobi]\ntraj = {{ duration = 2.5 }}\nctrl = {{ no_such_parameter = 1 }}\n");
    let scenario = Scenario::from_toml(&text, Path::new("inline")).unwrap();
    let end_of = |method| {
        let master = Master::load(&scenario, fmu_dir(), "only", method, None, Some(2.2)).unwrap();
        let x = master.run(&["traj.xd[1]".to_string()]).unwrap().column("traj.xd[1]").unwrap();
        (*x.last().unwrap(), master.notes().to_vec())
    };
    let (gauss_seidel, no_notes) = end_of(Method::GaussSeidel);
    let (jacobi, notes) = end_of(Method::Jacobi);
    assert!((gauss_seidel - 1.0).abs() < 1e-12, "{gauss_seidel}");
    assert!(jacobi - 1.0 > 1e-3, "{jacobi}");
    assert!(no_notes.is_empty());
    assert_eq!(notes.len(), 1);
    assert!(notes[0].contains("ctrl.no_such_parameter"), "{notes:?}");
}

fn load_error(text: &str, case: &str) -> String {
    let scenario = match Scenario::from_toml(text, Path::new("inline")) {
        Ok(s) => s,
        Err(e) => return e.to_string(),
    };
    match Master::load(&scenario, fmu_dir(), case, Method::GaussSeidel, None, None) {
        Ok(_) => panic!("loading should fail"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_scenarios_are_refused_with_a_reason() {
    let cases = [
        (BRIEF_LAYOUT.replace("duration = 2.0", "mode = 1"), "only", "no variable named \"mode\""),
        (BRIEF_LAYOUT.replace("shape = 1", "shape = 1.5"), "only", "traj.shape"),
        (BRIEF_LAYOUT.replace("shape = 1", "shape = true"), "only", "traj.shape"),
        (BRIEF_LAYOUT.to_string(), "hybrid", "no case \"hybrid\""),
        (BRIEF_LAYOUT.replace("\"traj.dxd\", \"ctrl.dxd\"", "\"traj.dxd\", \"ctrl.nothing\""), "only", "traj.dxd -> ctrl.nothing"),
        (BRIEF_LAYOUT.replace("\"traj.xd\", \"ctrl.xd\"", "\"trajectory.xd\", \"ctrl.xd\""), "only", "no component \"trajectory\""),
        (BRIEF_LAYOUT.replace("[case.only]\ntraj", "[case.only]\nplant"), "only", "[case.only]: no component \"plant\""),
        (BRIEF_LAYOUT.replace("step = 1e-3", "step = -1e-3"), "only", "step"),
        (BRIEF_LAYOUT.replace("name = \"ctrl\"", "name = \"traj\""), "only", "two components named"),
        (BRIEF_LAYOUT.replace("fmu = \"HybridCartesianJoint\"", "fmu = \"NoSuchUnit\""), "only", "NoSuchUnit.fmu"),
        (BRIEF_LAYOUT.replace("stop_time", "stop_tiem"), "only", "stop_tiem"),
    ];
    for (text, case, needle) in cases {
        let message = load_error(&text, case);
        assert!(message.contains(needle), "{needle:?} not in {message:?}");
    }
}

#[test]
fn unknown_records_are_refused() {
    let master = Master::load(&s5_line(), fmu_dir(), "hybrid", Method::GaussSeidel, None, Some(0.01)).unwrap();
    for (record, needle) in [("plant.nothing", "no variable"), ("nobody.q", "no unit"), ("ctrl.mode", "only Real")] {
        match master.run(&[record.to_string()]) {
            Err(MasterError::Invalid(message)) => assert!(message.contains(needle), "{needle:?} not in {message:?}"),
            other => panic!("{record}: {:?}", other.map(|d| d.columns)),
        }
    }
}

#[test]
fn the_ellipse_scenario_loads_with_its_boolean() {
    let scenario = Scenario::from_file(&scenario_file("s5_ellipse")).unwrap();
    assert_eq!(scenario.case_names(), ["hybrid", "naive"]);
    assert_eq!(scenario.start_values("traj", "naive").unwrap()["ellipse.clockwise"].as_bool(), Some(true));
    Master::load(&scenario, fmu_dir(), "naive", Method::GaussSeidel, None, None).expect("every start value fits its variable");
}

// ---------------------------------------------------------------- CSV

#[test]
fn numbers_are_written_as_printf_e12() {
    assert_eq!(format_e12(1e-3), "1.000000000000e-03");
    assert_eq!(format_e12(123.456), "1.234560000000e+02");
    assert_eq!(format_e12(-0.0), "-0.000000000000e+00");
    assert_eq!(format_e12(0.0), "0.000000000000e+00");
    assert_eq!(format_e12(-2.5e-300), "-2.500000000000e-300");
    assert_eq!(format_e12(f64::NAN), "nan");
    let data = Trajectory { columns: vec!["a.x".into(), "b.y[1]".into()], time: vec![0.0, 0.5], values: vec![1.0, -2.0, 3.0, 4.0] };
    assert_eq!(
        data.to_csv(),
        "time,a.x,b.y[1]\n0.000000000000e+00,1.000000000000e+00,-2.000000000000e+00\n5.000000000000e-01,3.000000000000e+00,4.000000000000e+00\n"
    );
}

