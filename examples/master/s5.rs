//! Chapter-5 scenarios (S5-line, S5-ellipse, S5-space): the units `traj`, `plant`, `ctrl` of
//! `examples/scenarios/s5_*.toml`, the record list and the metrics of `examples/s5_line.py`.
use super::cosim::Master;
use super::{Result, Trajectory, invalid};

/// Joints of the plant, counted from its outputs `q[1]`, `q[2]`, …
pub fn joints(master: &Master) -> Result<usize> {
    for (unit, variable) in [("traj", "xd[1]"), ("plant", "tip[1]"), ("ctrl", "tau[1]")] {
        if !master.has_variable(unit, variable) {
            return invalid(format!("not a chapter-5 scenario: no unit {unit:?} with a variable {variable}"));
        }
    }
    match master.array_len("plant", "q") {
        0 => invalid("plant has no output q[1]"),
        n => Ok(n),
    }
}

/// The dimension of the tip task: 2 in the plane, 3 in space (the trajectory's `xd[k]`).
pub fn task_dimension(master: &Master) -> usize {
    master.array_len("traj", "xd")
}

/// `s5_line.record_list(n, m)`.
pub fn record_list(n: usize, m: usize) -> Vec<String> {
    let mut record: Vec<String> = (1..=m).map(|k| format!("traj.xd[{k}]")).chain((1..=m).map(|k| format!("plant.tip[{k}]"))).collect();
    for s in ["q", "dq", "qm"] {
        record.extend((1..=n).map(|i| format!("plant.{s}[{i}]")));
    }
    for s in ["tau", "q_ld", "q_md"] {
        record.extend((1..=n).map(|i| format!("ctrl.{s}[{i}]")));
    }
    record.extend((1..=m).map(|k| format!("ctrl.e_x[{k}]")));
    record
}

/// `s5_line.metrics`: e_x = traj.xd − plant.tip, the link error q_ld − q, the motor error q_md − q_m.
#[derive(Debug, Clone, PartialEq)]
pub struct Metrics {
    pub max_abs_ex_m: f64,
    pub final_abs_ex_m: f64,
    pub max_abs_link_err_rad: f64,
    pub final_abs_link_err_rad: f64,
    pub max_abs_motor_err_rad: f64,
    pub max_abs_tau_nm: Vec<f64>,
    pub max_abs_torsion_deg: Vec<f64>,
}

impl Metrics {
    pub fn of(data: &Trajectory, n: usize) -> Result<Self> {
        let series = |name: String| data.column(&name);
        let joint = |unit: &str, var: &str| -> Result<Vec<Vec<f64>>> { (1..=n).map(|i| series(format!("{unit}.{var}[{i}]"))).collect() };
        let m = if data.column("traj.xd[3]").is_ok() { 3 } else { 2 };
        let xd: Vec<Vec<f64>> = (1..=m).map(|k| series(format!("traj.xd[{k}]"))).collect::<Result<_>>()?;
        let tip: Vec<Vec<f64>> = (1..=m).map(|k| series(format!("plant.tip[{k}]"))).collect::<Result<_>>()?;
        let (q, qm, q_ld, q_md, tau) = (joint("plant", "q")?, joint("plant", "qm")?, joint("ctrl", "q_ld")?, joint("ctrl", "q_md")?, joint("ctrl", "tau")?);
        let rows = data.time.len();
        // As NumPy's norm along rows: √(Σ e²) summed in order (for m = 2 the hypot of before, the
        // same to an ulp).
        let tip_error: Vec<f64> = (0..rows)
            .map(|k| if m == 2 { (xd[0][k] - tip[0][k]).hypot(xd[1][k] - tip[1][k]) } else { (0..m).map(|i| (xd[i][k] - tip[i][k]).powi(2)).sum::<f64>().sqrt() })
            .collect();
        let link_error: Vec<f64> = (0..rows).map(|k| (0..n).map(|i| (q_ld[i][k] - q[i][k]).abs()).fold(0.0, f64::max)).collect();
        let max = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let difference = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(a, b)| a - b).collect::<Vec<f64>>();
        Ok(Self {
            max_abs_ex_m: max(&tip_error),
            final_abs_ex_m: tip_error[rows - 1],
            max_abs_link_err_rad: max(&link_error),
            final_abs_link_err_rad: link_error[rows - 1],
            max_abs_motor_err_rad: (0..n).map(|i| max(&difference(&q_md[i], &qm[i]))).fold(0.0, f64::max),
            max_abs_tau_nm: tau.iter().map(|t| max(t)).collect(),
            max_abs_torsion_deg: (0..n).map(|i| max(&difference(&qm[i], &q[i])).to_degrees()).collect(),
        })
    }
}

/// The summary of `s5_line.print_table`, one case.
pub fn summary(case: &str, m: &Metrics) -> String {
    let keys = ["max_abs_ex_m", "final_abs_ex_m", "max_abs_link_err_rad", "final_abs_link_err_rad", "max_abs_motor_err_rad"];
    let values = [m.max_abs_ex_m, m.final_abs_ex_m, m.max_abs_link_err_rad, m.final_abs_link_err_rad, m.max_abs_motor_err_rad];
    let list = |v: &[f64]| v.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(", ");
    let mut out = format!("{:8} {}\n", "case", keys.map(|k| format!("{k:>24}")).join(" "));
    out += &format!("{case:8} {}\n", values.map(|x| format!("{:>24}", super::format_c_exponent(x, 3))).join(" "));
    out += &format!("{case:8} max|tau| [N.m] = [{}], max|qm - q| [deg] = [{}]", list(&m.max_abs_tau_nm), list(&m.max_abs_torsion_deg));
    out
}
