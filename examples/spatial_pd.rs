//! A joint PD law on the motor angles, written in the master, closing the loop around a
//! FlexArm FMU (planar or URDF-built) through the `fmi` crate; prints every step exactly.
//!
//! `spatial_pd FMU STOP STEP KP KD [name=value …]`: start values as given (Real parameters),
//! target = the start angles + 0.2 rad, τ_i = KP (target_i − qm_i) − KD dqm_i, held over each
//! step. Output: one CSV line per communication point, `t, q[1..N], tau[1..N]`, each number in
//! the shortest form that reads back to the same f64 (tests/python/test_spatial.py runs the same
//! loop in fmpy and asks for every bit).
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiImport;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [path, stop, step, kp, kd] = args.get(..5).ok_or("usage: spatial_pd FMU STOP STEP KP KD [name=value …]")? else { unreachable!() };
    let (stop, step, kp, kd): (f64, f64, f64, f64) = (stop.parse()?, step.parse()?, kp.parse()?, kd.parse()?);
    let import: Fmi2Import = fmi::import::from_path(path)?;
    let names: Vec<(String, u32)> = import.model_description().get_model_variables().map(|v| (v.name.clone(), v.value_reference)).collect();
    let vr = |name: &str| -> Result<u32, String> { names.iter().find(|(n, _)| n == name).map(|(_, r)| *r).ok_or(format!("{path} has no variable {name}")) };
    let joints = (1..).take_while(|i| vr(&format!("tau[{i}]")).is_ok()).count();
    let index = |prefix: &str| -> Result<Vec<u32>, String> { (1..=joints).map(|i| vr(&format!("{prefix}[{i}]"))).collect() };
    let (tau, q, qm, dqm) = (index("tau")?, index("q")?, index("qm")?, index("dqm")?);

    let mut arm = import.instantiate_cs("spatial_pd", false, false)?;
    arm.setup_experiment(None, 0.0, None)?;
    arm.enter_initialization_mode()?;
    for pair in &args[5..] {
        let (name, value) = pair.split_once('=').ok_or(format!("{pair}: expected name=value"))?;
        arm.set_real(&[vr(name)?], &[value.parse()?])?;
    }
    arm.exit_initialization_mode()?;

    let mut start = vec![0.0; joints];
    arm.get_real(&q, &mut start)?;
    let target: Vec<f64> = start.iter().map(|a| a + 0.2).collect();
    let steps = (stop / step).round() as usize;
    let (mut link, mut motor, mut motor_rate, mut torque) = (vec![0.0; joints], vec![0.0; joints], vec![0.0; joints], vec![0.0; joints]);
    let mut out = String::new();
    for k in 0..=steps {
        let time = k as f64 * step;
        arm.get_real(&q, &mut link)?;
        arm.get_real(&qm, &mut motor)?;
        arm.get_real(&dqm, &mut motor_rate)?;
        for i in 0..joints {
            torque[i] = kp * (target[i] - motor[i]) - kd * motor_rate[i];
        }
        let fields: Vec<String> = std::iter::once(time).chain(link.iter().copied()).chain(torque.iter().copied()).map(|v| format!("{v:?}")).collect();
        out.push_str(&fields.join(","));
        out.push('\n');
        if k == steps {
            break;
        }
        arm.set_real(&tau, &torque)?;
        arm.do_step(time, step, true)?;
    }
    print!("{out}");
    Ok(())
}
