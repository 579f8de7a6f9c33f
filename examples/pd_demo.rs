//! Closed-loop demo: the FlexArm plant FMU under a joint-space PD law on the motor angles,
//! driven from Rust through the `fmi` crate as any FMI master would.
//!
//! `cargo run --release --example pd_demo -- dist/FlexArm.fmu`
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiImport;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).unwrap_or_else(|| "dist/FlexArm.fmu".into());
    let import: Fmi2Import = fmi::import::from_path(&path)?;
    let names: Vec<(String, u32)> =
        import.model_description().get_model_variables().map(|v| (v.name.clone(), v.value_reference)).collect();
    let vr = |name: &str| -> Result<u32, String> {
        names.iter().find(|(n, _)| n == name).map(|(_, r)| *r).ok_or(format!("{path} has no variable {name}"))
    };
    let joints = (1..).take_while(|i| vr(&format!("tau[{i}]")).is_ok()).count();
    let index = |prefix: &str| -> Result<Vec<u32>, String> { (1..=joints).map(|i| vr(&format!("{prefix}[{i}]"))).collect() };
    let (tau, q, qm, dqm) = (index("tau")?, index("q")?, index("qm")?, index("dqm")?);
    let tip = [vr("tip[1]")?, vr("tip[2]")?];

    let mut arm = import.instantiate_cs("pd_demo", false, false)?;
    arm.setup_experiment(None, 0.0, None)?;
    arm.enter_initialization_mode()?;
    arm.exit_initialization_mode()?;

    let mut start = vec![0.0; joints];
    arm.get_real(&q, &mut start)?;
    // Target: every joint 20° away from its start. The PD acts on the motor (collocated, hence
    // passive and stable whatever the springs); the heavy links on K = 100 N·m/rad springs make
    // the loop slow (link modes near 1 rad/s), so strong motor damping and 10 s.
    let target: Vec<f64> = start.iter().map(|a| a + 20f64.to_radians()).collect();
    let (kp, kd) = (200.0, 300.0);
    let (step, stop) = (1e-3, 10.0);
    let steps = (stop / step) as usize;
    let (mut motor_angle, mut motor_rate, mut link_angle) = (vec![0.0; joints], vec![0.0; joints], vec![0.0; joints]);
    let mut torque = vec![0.0; joints];
    let mut position = [0.0; 2];
    println!("{:>6} {:>10} {:>10} {:>10}  link error [deg]", "t [s]", "tip x [m]", "tip y [m]", "max |τ|");
    for k in 0..=steps {
        let time = k as f64 * step;
        arm.get_real(&qm, &mut motor_angle)?;
        arm.get_real(&dqm, &mut motor_rate)?;
        for i in 0..joints {
            torque[i] = kp * (target[i] - motor_angle[i]) - kd * motor_rate[i];
        }
        if k % 1000 == 0 {
            arm.get_real(&q, &mut link_angle)?;
            arm.get_real(&tip, &mut position)?;
            let errors: Vec<String> = (0..joints).map(|i| format!("{:7.3}", (target[i] - link_angle[i]).to_degrees())).collect();
            let peak = torque.iter().fold(0.0f64, |m, t| m.max(t.abs()));
            println!("{time:6.2} {:10.5} {:10.5} {peak:10.3}  {}", position[0], position[1], errors.join(" "));
        }
        if k == steps {
            break;
        }
        arm.set_real(&tau, &torque)?;
        arm.do_step(time, step, true)?;
    }
    arm.terminate()?;
    arm.get_real(&q, &mut link_angle)?;
    let worst = (0..joints).map(|i| (target[i] - link_angle[i]).abs()).fold(0.0, f64::max);
    println!("after {stop} s the largest link error is {:.2e} rad", worst);
    Ok(())
}
