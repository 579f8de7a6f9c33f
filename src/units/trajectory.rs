//! CartesianTrajectory: the desired tip path x_d(t) and its 1st–4th time derivatives, exact.
//! No inputs; the outputs are functions of time only (see [`crate::control::trajectory`]).
use super::{Causality, DefaultExperiment, Enumeration, LogEntry, ModelSpec, TableBuilder, Unit, UnitDoc, UnitError, Values, table::standard_log_categories};
use super::checks::{finite, finite_positive, invalid, item};
use crate::control::trajectory::{Path, PathJet};
use crate::math::timing::TimingLaw;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Value references of the table, kept from the function that builds it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Layout {
    pub shape: u32,
    pub timing_law: u32,
    pub duration: u32,
    pub line_start: [u32; 2],
    pub line_end: [u32; 2],
    pub ellipse_center: [u32; 2],
    pub ellipse_semi_axis: [u32; 2],
    pub ellipse_start_angle: u32,
    pub ellipse_clockwise: u32,
    pub ellipse_loops: u32,
    pub ellipse_ramp: u32,
    pub circle_center: [u32; 2],
    pub circle_radius: u32,
    pub circle_omega: u32,
    pub circle_phase: u32,
    /// `[x_d, ẋ_d, ẍ_d, x_d⁽³⁾, x_d⁽⁴⁾]`, each (x, y).
    pub outputs: [[u32; 2]; 5],
}

const OUTPUT_NAMES: [&str; 5] = ["xd", "dxd", "d2xd", "d3xd", "d4xd"];
const OUTPUT_UNITS: [&str; 5] = ["m", "m/s", "m/s2", "m/s3", "m/s4"];
const OUTPUT_WORDS: [&str; 5] = ["desired tip position", "its 1st time derivative", "its 2nd time derivative", "its 3rd time derivative", "its 4th time derivative"];

/// The choices of path.
pub fn path_shape() -> Enumeration {
    Enumeration::new(
        "PathShape",
        "Shape of the desired tip path",
        &[("line", 1, "straight line"), ("ellipse", 2, "ramped ellipse (S5-ellipse)"), ("circle", 3, "circle of the thesis (4.7.2)")],
    )
}

/// The timing laws of a motion that starts and ends at rest.
pub fn timing_law() -> Enumeration {
    Enumeration::new(
        "TimingLaw",
        "Time scaling s(τ) of a rest-to-rest motion",
        &[("nonic", 1, "9th-order polynomial: derivatives 1-4 vanish at both ends (C4)"), ("quintic", 2, "5th-order polynomial: derivatives 1-2 vanish at both ends (C2)")],
    )
}

/// The table and its layout (the trajectory does not depend on the number of joints).
pub fn build(_joints: usize) -> (ModelSpec, Layout) {
    let mut b = TableBuilder::new();
    let xy = |b: &mut TableBuilder, name: &str, unit: &'static str, start: [f64; 2], what: &str| -> [u32; 2] {
        std::array::from_fn(|k| b.parameter(format!("{name}[{}]", k + 1), Some(unit), start[k], format!("{what}, {} component", ["x", "y"][k])).vr())
    };
    // Struct-literal fields are evaluated in the order written: that order is the table's.
    let layout = Layout {
        shape: b.enumeration_parameter("shape", &path_shape(), 1, "Path").vr(),
        timing_law: b.enumeration_parameter("timing_law", &timing_law(), 1, "Timing law of the line and of the ellipse's rate ramps").vr(),
        duration: b.parameter("duration", Some("s"), 4.0, "Duration T of the motion, from the experiment's start time (fmi2SetupExperiment startTime); the path holds its end afterwards").min(0.0).vr(),
        line_start: xy(&mut b, "line.start", "m", [2.0, 0.0], "Line: start point"),
        line_end: xy(&mut b, "line.end", "m", [1.0, 0.5], "Line: end point"),
        ellipse_center: xy(&mut b, "ellipse.center", "m", [1.6, 0.0], "Ellipse: centre"),
        ellipse_semi_axis: xy(&mut b, "ellipse.semi_axis", "m", [0.4, 0.25], "Ellipse: semi-axis along"),
        ellipse_start_angle: b.parameter("ellipse.start_angle", Some("rad"), 0.0, "Ellipse: angle φ(0) of the start point (at the experiment's start), x = c + (a cos φ, b sin φ)").display_unit("deg").vr(),
        ellipse_clockwise: b.boolean_parameter("ellipse.clockwise", true, "Ellipse: travel clockwise").vr(),
        ellipse_loops: b.parameter("ellipse.loops", Some("1"), 2.0, "Ellipse: number of turns within the duration").min(0.0).vr(),
        ellipse_ramp: b.parameter("ellipse.ramp", Some("s"), 1.0, "Ellipse: the phase rate ramps up over this time and down over the last (timing law), constant between").min(0.0).vr(),
        circle_center: xy(&mut b, "circle.center", "m", [1.5, 0.5], "Circle (4.7.2): centre"),
        circle_radius: b.parameter("circle.radius", Some("m"), 0.5 * 2f64.sqrt(), "Circle: radius").min(0.0).vr(),
        circle_omega: b.parameter("circle.omega", Some("rad/s"), 1.0, "Circle: angular rate ω; x = c + r(cos(ωt + ψ), −sin(ωt + ψ)), t from the experiment's start, clockwise for ω > 0").display_unit("deg/s").vr(),
        circle_phase: b.parameter("circle.phase", Some("rad"), -PI / 4.0, "Circle: phase ψ").display_unit("deg").vr(),
        outputs: std::array::from_fn(|d| {
            std::array::from_fn(|k| {
                b.output(format!("{}[{}]", OUTPUT_NAMES[d], k + 1), Some(OUTPUT_UNITS[d]), format!("{}, {} component", OUTPUT_WORDS[d], ["x", "y"][k])).vr()
            })
        }),
    };
    let variables = b.finish();
    debug_assert!(variables.iter().all(|v| v.causality != Causality::Input));
    let spec = ModelSpec {
        model_identifier: "CartesianTrajectory".into(),
        model_name: "CartesianTrajectory".into(),
        description: "Desired tip path (line, ramped ellipse, circle) with exact 1st-4th time derivatives".into(),
        variables,
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 6.0, tolerance: 1e-8, step_size: 1e-3 },
        log_categories: standard_log_categories(false),
        tolerance_parameter: None,
        doc: UnitDoc {
            summary: "Outputs the desired tip path x_d(t) of a planar arm and its first four time derivatives, \
                      computed analytically (no differencing), for the reference scenarios of chapter 5 (S5-line, \
                      S5-ellipse) and the circle of chapter 4. Path time t is the time since the experiment's start \
                      (fmi2SetupExperiment startTime t₀): the motion begins at t₀ and ends at t₀ + T, after which \
                      the path holds its end, whatever t₀ is; an experiment started at t₀ gives the outputs of one \
                      started at 0, t₀ later."
                .into(),
            equations: vec![
                ("nonic".into(), "s(τ) = 126τ⁵ − 420τ⁶ + 540τ⁷ − 315τ⁸ + 70τ⁹, τ = t/T ∈ [0, 1]".into(), "derivatives 1–4 vanish at both ends: x_d is C⁴".into()),
                ("quintic".into(), "s(τ) = 10τ³ − 15τ⁴ + 6τ⁵".into(), "derivatives 1–2 vanish at both ends".into()),
                ("line".into(), "x_d = a + (b − a) s(t/T),  x_d⁽ᵏ⁾ = (b − a) s⁽ᵏ⁾(t/T)/Tᵏ".into(), "shape = 1".into()),
                (
                    "ellipse".into(),
                    "x_d = c + (r₁ cos φ, r₂ sin φ), φ = φ₀ ∓ θ(t); θ̇ = ω s(t/T_r) on [0, T_r], ω on [T_r, T − T_r], ω s((T − t)/T_r) on [T − T_r, T]; ω = 2π·loops/(T − T_r)".into(),
                    "shape = 2 (S5-ellipse: c = (1.6, 0), r = (0.4, 0.25), 2 loops clockwise in 10 s, T_r = 1 s, ω = 4π/9 rad/s)".into(),
                ),
                ("4.7.2".into(), "x_d = (c₁ + r cos(ωt + ψ), c₂ − r sin(ωt + ψ))".into(), "shape = 3 (thesis: c = (1.5, 0.5), r = 0.5√2, ω = 1 rad/s, ψ = −π/4); holds after T".into()),
                ("Faà di Bruno".into(), "d⁴/dt⁴ f(φ) = f⁗φ̇⁴ + 6f‴φ̇²φ̈ + f″(3φ̈² + 4φ̇φ⃛) + f′φ⁗".into(), "derivatives of cos φ(t), sin φ(t)".into()),
            ],
            example: "import fmpy\n\
                      r = fmpy.simulate_fmu('CartesianTrajectory.fmu', stop_time=6.0, output_interval=0.01,\n\
                      \x20   start_values={'shape': 1, 'duration': 4.0}, output=['xd[1]', 'xd[2]', 'd4xd[1]'])"
                .into(),
        },
    };
    (spec, layout)
}

pub fn spec(joints: usize) -> ModelSpec {
    build(joints).0
}

fn default_layout() -> Layout {
    build(crate::JOINTS).1
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CartesianTrajectory {
    /// Derived from the table, so never part of a saved state.
    #[serde(skip, default = "default_layout")]
    layout: Layout,
    path: Option<Path<2>>,
}

impl CartesianTrajectory {
    fn read_path(&self, values: &Values) -> Result<Path<2>, UnitError> {
        let l = &self.layout;
        let v2 = |vrs: &[u32; 2]| Vector2::new(values.get(vrs[0]), values.get(vrs[1]));
        let law = match item(values, l.timing_law, "timing_law", &timing_law())? {
            1 => TimingLaw::Nonic,
            _ => TimingLaw::Quintic,
        };
        let duration = finite_positive(values, l.duration, "duration")?;
        let named = |prefix: &str, vrs: &[u32; 2]| -> Result<Vector2<f64>, UnitError> {
            for k in 0..2 {
                finite(values, vrs[k], &format!("{prefix}[{}]", k + 1))?;
            }
            Ok(v2(vrs))
        };
        // Every shape's parameters are validated, not only the chosen one's: a forbidden value
        // is an error whether or not it is used.
        let shape = item(values, l.shape, "shape", &path_shape())?;
        let line = Path::Line { start: named("line.start", &l.line_start)?, end: named("line.end", &l.line_end)?, duration, law };
        let ellipse_axes = named("ellipse.semi_axis", &l.ellipse_semi_axis)?;
        for k in 0..2 {
            if !(ellipse_axes[k] > 0.0) {
                return Err(invalid(&format!("ellipse.semi_axis[{}]", k + 1), ellipse_axes[k], "> 0"));
            }
        }
        let loops = finite(values, l.ellipse_loops, "ellipse.loops")?;
        if loops < 0.0 {
            return Err(invalid("ellipse.loops", loops, ">= 0"));
        }
        let ramp = finite(values, l.ellipse_ramp, "ellipse.ramp")?;
        // Against the duration only when the ellipse is the path: the default ramp must not
        // forbid a short line.
        if !(ramp >= 0.0 && (shape != 2 || 2.0 * ramp < duration)) {
            return Err(invalid("ellipse.ramp", ramp, &format!(">= 0 and less than half the duration ({duration})")));
        }
        let ellipse_center = named("ellipse.center", &l.ellipse_center)?;
        let ellipse_start_angle = finite(values, l.ellipse_start_angle, "ellipse.start_angle")?;
        let radius = finite(values, l.circle_radius, "circle.radius")?;
        if !(radius > 0.0) {
            return Err(invalid("circle.radius", radius, "> 0"));
        }
        let circle_center = named("circle.center", &l.circle_center)?;
        let omega = finite(values, l.circle_omega, "circle.omega")?;
        let phase = finite(values, l.circle_phase, "circle.phase")?;
        let path = match shape {
            1 => line,
            2 => Path::ellipse(ellipse_center, ellipse_axes, ellipse_start_angle, values.flag(l.ellipse_clockwise), loops, duration, ramp, law),
            3 => Path::circle(circle_center, radius, omega, phase, duration),
            _ => unreachable!("choice admits 1, 2, 3 only"),
        };
        path.validate().map_err(UnitError::Error)?;
        Ok(path)
    }

    fn write(&self, values: &mut Values, jet: &PathJet<2>) {
        for d in 0..5 {
            for k in 0..2 {
                values.set(self.layout.outputs[d][k], jet[d][k]);
            }
        }
    }
}

impl Unit for CartesianTrajectory {
    fn spec_for(joints: usize) -> ModelSpec {
        spec(joints)
    }
    fn new() -> Self {
        Self { layout: default_layout(), path: None }
    }
    fn initialize(&mut self, values: &mut Values, _start_time: f64, _log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        let path = self.read_path(values)?;
        // Path time is the time since the experiment's start: 0 here.
        self.write(values, &path.sample(0.0));
        self.path = Some(path);
        Ok(())
    }
    fn step(&mut self, values: &mut Values, time: f64, step_size: f64, _log: &mut Vec<LogEntry>) -> Result<(), UnitError> {
        let path = self.path.as_ref().ok_or_else(|| UnitError::Error("step before initialization".into()))?;
        let jet = path.sample(time + step_size);
        self.write(values, &jet);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_and_outputs() {
        let (spec, layout) = build(3);
        assert_eq!(spec.by_name("d4xd[2]").unwrap().value_reference, layout.outputs[4][1]);
        assert_eq!(spec.by_name("line.end[1]").unwrap().start, Some(1.0));
        let mut unit = CartesianTrajectory::new();
        let mut values = spec.start_values();
        let mut log = Vec::new();
        unit.initialize(&mut values, 0.0, &mut log).unwrap();
        assert_eq!(values.get(layout.outputs[0][0]), 2.0);
        unit.step(&mut values, 0.0, 2.0, &mut log).unwrap();
        let mid = Path::Line { start: Vector2::new(2.0, 0.0), end: Vector2::new(1.0, 0.5), duration: 4.0, law: TimingLaw::Nonic }.sample(2.0);
        assert_eq!(values.get(layout.outputs[1][1]), mid[1].y);
        // Validation names the variable.
        let mut bad = spec.start_values();
        bad.set(layout.shape, 2.0);
        bad.set(layout.ellipse_ramp, 3.0);
        let e = CartesianTrajectory::new().initialize(&mut bad, 0.0, &mut log).unwrap_err();
        assert!(format!("{e}").contains("ellipse.ramp"), "{e}");
        let bytes = postcard::to_allocvec(&unit).unwrap();
        let back: CartesianTrajectory = postcard::from_bytes(&bytes).unwrap();
        assert_eq!(postcard::to_allocvec(&back).unwrap(), bytes);
    }
}
