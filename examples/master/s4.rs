//! Chapter-4 scenarios (S4-impact, S4-space): the units `traj`, `plant`, `ctrl` (ImpactImpedance)
//! of `examples/scenarios/s4_*.toml`, the record list of `examples/s4_space.py` and the first
//! impact's figures of `s4_impact.py`/`s4_space.py`, in the plane or in space: the surface normal
//! is taken as the last axis, (0, 1) for the planar floor and (0, 0, 1) for the table, as both
//! scenarios have it.
use super::cosim::Master;
use super::{Result, Trajectory};

/// Whether the scenario's controller is the chapter-4 one.
pub fn is_impact(master: &Master) -> bool {
    master.has_variable("ctrl", "L") && master.has_variable("ctrl", "contact_angle") && master.has_variable("plant", "peak_contact_force")
}

/// `s4_space.record_list(n, m)`.
pub fn record_list(n: usize, m: usize) -> Vec<String> {
    let axes = |prefix: &'static str| (1..=m).map(move |k| format!("{prefix}[{k}]"));
    let mut record: Vec<String> = axes("traj.xd").chain(axes("plant.tip")).chain(axes("plant.tip_velocity")).chain(axes("plant.contact_force")).collect();
    record.extend(["plant.peak_contact_force".to_string(), "plant.penetration".to_string()]);
    record.extend((1..=n).map(|i| format!("plant.q[{i}]")));
    record.extend((1..=n).map(|i| format!("ctrl.tau[{i}]")));
    record.push("ctrl.L".into());
    record.extend((1..=n.saturating_sub(m)).map(|j| format!("ctrl.z[{j}]")));
    record.extend(["ctrl.contact_angle", "ctrl.cond_Ja", "ctrl.damping"].map(String::from));
    record
}

/// The first impact: from the sample that first finds the tip inside the surface through the
/// one that first finds it out again.
#[derive(Debug, Clone, PartialEq)]
pub struct Metrics {
    pub first_contact_s: f64,
    /// The plant's in-step maximum of the contact force over the first impact.
    pub peak_force_n: f64,
    /// −n·ṗ and L at the sample before contact; L at the start.
    pub approach_speed_mps: f64,
    pub l_at_contact_kg: f64,
    pub l_at_start_kg: f64,
    /// v_n·√(k·L): an undamped mass L meeting a spring k at speed v_n.
    pub impact_estimate_n: f64,
}

impl Metrics {
    /// `None` if the tip never reached the surface.
    pub fn of(data: &Trajectory, m: usize, stiffness: f64) -> Result<Option<Self>> {
        let depth = data.column("plant.penetration")?;
        let Some(first) = depth.iter().position(|&d| d > 0.0) else { return Ok(None) };
        let end = (first..depth.len() - 1).find(|&k| depth[k + 1] <= 0.0).map_or(depth.len(), |k| k + 1);
        let peak = data.column("plant.peak_contact_force")?[first..(end + 1).min(depth.len())].iter().fold(0.0f64, |a, &b| a.max(b));
        let before = first.saturating_sub(1);
        let speed = -data.column(&format!("plant.tip_velocity[{m}]"))?[before];
        let l = data.column("ctrl.L")?;
        Ok(Some(Self {
            first_contact_s: data.time[first] - data.time[0],
            peak_force_n: peak,
            approach_speed_mps: speed,
            l_at_contact_kg: l[before],
            l_at_start_kg: l[0],
            impact_estimate_n: speed * (stiffness * l[before]).sqrt(),
        }))
    }
}

/// One line per case.
pub fn summary(case: &str, m: Option<&Metrics>) -> String {
    match m {
        None => format!("{case}: the tip never reached the surface"),
        Some(m) => format!(
            "{case}: first contact at {:.4} s, peak {:.2} N, v_n·sqrt(kL) {:.2} N ({:+.2} %), v_n {:.4} m/s, L {:.4} kg at contact, {:.4} kg at the start",
            m.first_contact_s,
            m.peak_force_n,
            m.impact_estimate_n,
            100.0 * (m.peak_force_n / m.impact_estimate_n - 1.0),
            m.approach_speed_mps,
            m.l_at_contact_kg,
            m.l_at_start_kg
        ),
    }
}
