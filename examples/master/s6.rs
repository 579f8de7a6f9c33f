//! Chapter-6 scenarios (S6-line, S6-line-midmass, S6-space): the units `traj`, `plant`, `ctrl` of
//! `examples/scenarios/s6_*.toml`, the record list and the metrics of `examples/s6_line.py`, for a
//! planar (m = 2) or spatial (m = 3) tip task.
use super::cosim::Master;
use super::{Result, Trajectory};

/// Whether the controller is FlexCompensation's (it has the state γ of 6.4.18).
pub fn is_chapter6(master: &Master) -> bool {
    master.has_variable("ctrl", "gamma[1]")
}

/// `s6_line.record_list(n, m)`: r = n − m redundant coordinates ξ_p and columns of A.
pub fn record_list(n: usize, m: usize) -> Vec<String> {
    let r = n.saturating_sub(m);
    let mut record: Vec<String> = (1..=m).map(|k| format!("traj.xd[{k}]")).chain((1..=m).map(|k| format!("plant.tip[{k}]"))).collect();
    for s in ["q", "qm"] {
        record.extend((1..=n).map(|i| format!("plant.{s}[{i}]")));
    }
    for s in ["tau", "q_md", "gamma"] {
        record.extend((1..=n).map(|i| format!("ctrl.{s}[{i}]")));
    }
    record.extend((1..=r).map(|k| format!("ctrl.xi_p[{k}]")));
    record.extend((1..=n).flat_map(|i| (1..=r).map(move |k| format!("ctrl.A[{i},{k}]"))));
    record.extend(["ctrl.damping".to_string(), "ctrl.measure".to_string()]);
    record
}

/// `s6_line.metrics`. The elastic joints are those whose motor angle differs from the link angle
/// somewhere (the plant outputs q_m = q_l for a rigid joint); the script reads the flags instead.
#[derive(Debug, Clone, PartialEq)]
pub struct Metrics {
    pub max_abs_ex_m: f64,
    pub final_abs_ex_m: f64,
    pub max_abs_motor_err_rad: f64,
    pub max_abs_tau_nm: Vec<f64>,
    /// Per elastic joint.
    pub max_abs_torsion_deg: Vec<f64>,
    pub max_abs_a: f64,
    pub max_abs_xi_p: f64,
}

impl Metrics {
    pub fn of(data: &Trajectory, n: usize, m: usize) -> Result<Self> {
        let r = n.saturating_sub(m);
        let series = |name: String| data.column(&name);
        let joint = |unit: &str, var: &str| -> Result<Vec<Vec<f64>>> { (1..=n).map(|i| series(format!("{unit}.{var}[{i}]"))).collect() };
        let xd: Vec<Vec<f64>> = (1..=m).map(|k| series(format!("traj.xd[{k}]"))).collect::<Result<_>>()?;
        let tip: Vec<Vec<f64>> = (1..=m).map(|k| series(format!("plant.tip[{k}]"))).collect::<Result<_>>()?;
        let (q, qm, q_md, tau) = (joint("plant", "q")?, joint("plant", "qm")?, joint("ctrl", "q_md")?, joint("ctrl", "tau")?);
        let coupling: Vec<Vec<f64>> = (1..=n).flat_map(|i| (1..=r).map(move |k| format!("ctrl.A[{i},{k}]"))).map(series).collect::<Result<_>>()?;
        let xi_p: Vec<Vec<f64>> = (1..=r).map(|k| series(format!("ctrl.xi_p[{k}]"))).collect::<Result<_>>()?;
        let rows = data.time.len();
        let tip_error: Vec<f64> = (0..rows).map(|k| (0..m).map(|i| (xd[i][k] - tip[i][k]).powi(2)).sum::<f64>().sqrt()).collect();
        let max = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let difference = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(a, b)| a - b).collect::<Vec<f64>>();
        let elastic: Vec<usize> = (0..n).filter(|&i| qm[i] != q[i]).collect();
        Ok(Self {
            max_abs_ex_m: max(&tip_error),
            final_abs_ex_m: tip_error[rows - 1],
            max_abs_motor_err_rad: elastic.iter().map(|&i| max(&difference(&q_md[i], &qm[i]))).fold(0.0, f64::max),
            max_abs_tau_nm: tau.iter().map(|t| max(t)).collect(),
            max_abs_torsion_deg: elastic.iter().map(|&i| max(&difference(&qm[i], &q[i])).to_degrees()).collect(),
            max_abs_a: coupling.iter().map(|a| max(a)).fold(0.0, f64::max),
            max_abs_xi_p: xi_p.iter().map(|x| max(x)).fold(0.0, f64::max),
        })
    }
}

/// The summary of `s6_line.print_table`, one case.
pub fn summary(case: &str, m: &Metrics) -> String {
    let keys = ["max_abs_ex_m", "final_abs_ex_m", "max_abs_motor_err_rad", "max_abs_A", "max_abs_xi_p"];
    let values = [m.max_abs_ex_m, m.final_abs_ex_m, m.max_abs_motor_err_rad, m.max_abs_a, m.max_abs_xi_p];
    let list = |v: &[f64], digits: usize| v.iter().map(|x| format!("{x:.digits$}")).collect::<Vec<_>>().join(", ");
    let mut out = format!("{:14} {}\n", "case", keys.map(|k| format!("{k:>22}")).join(" "));
    out += &format!("{case:14} {}\n", values.map(|x| format!("{:>22}", super::format_c_exponent(x, 3))).join(" "));
    out += &format!("{case:14} max torsion [deg] = [{}], max|tau| [N.m] = [{}]", list(&m.max_abs_torsion_deg, 4), list(&m.max_abs_tau_nm, 2));
    out
}
