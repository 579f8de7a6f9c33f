//! CartesianTrajectory: the desired tip path x_d(t) and its 1st–4th time derivatives, exact,
//! in D = 2 dimensions (the planar arm) or D = 3 (a spatial robot: the planar shapes parallel
//! to the base's xy plane, and a circle in any plane).
//! No inputs; the outputs are functions of time only (see [`crate::control::trajectory`]).
use super::{Causality, DefaultExperiment, Enumeration, LogEntry, ModelSpec, TableBuilder, Unit, UnitDoc, UnitError, Values, table::standard_log_categories};
use super::checks::{finite, finite_positive, invalid, item};
use crate::control::trajectory::{FrameError, Path, PathJet};
use crate::math::timing::TimingLaw;
use nalgebra::{SVector, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Value references of the table of a D-dimensional trajectory, kept from the function that
/// builds it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layout<const D: usize> {
    pub shape: u32,
    pub timing_law: u32,
    pub duration: u32,
    pub line_start: [u32; D],
    pub line_end: [u32; D],
    pub ellipse_center: [u32; D],
    /// Along x and along y (the ellipse is parallel to the base's xy plane).
    pub ellipse_semi_axis: [u32; 2],
    pub ellipse_start_angle: u32,
    pub ellipse_clockwise: u32,
    pub ellipse_loops: u32,
    pub ellipse_ramp: u32,
    pub circle_center: [u32; D],
    pub circle_radius: u32,
    pub circle_omega: u32,
    pub circle_phase: u32,
    /// The circle in any plane (shape 4): only in the 3-D table.
    pub circle_3d: Option<Circle3dLayout>,
    /// `[x_d, ẋ_d, ẍ_d, x_d⁽³⁾, x_d⁽⁴⁾]`, each (x, y[, z]).
    pub outputs: [[u32; D]; 5],
}

/// Value references of the `circle_3d.*` parameters.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Circle3dLayout {
    pub center: [u32; 3],
    pub normal: [u32; 3],
    pub radius: u32,
    pub start_direction: [u32; 3],
    pub loops: u32,
    pub ramp: u32,
}

const OUTPUT_NAMES: [&str; 5] = ["xd", "dxd", "d2xd", "d3xd", "d4xd"];
const OUTPUT_UNITS: [&str; 5] = ["m", "m/s", "m/s2", "m/s3", "m/s4"];
const OUTPUT_WORDS: [&str; 5] = ["desired tip position", "its 1st time derivative", "its 2nd time derivative", "its 3rd time derivative", "its 4th time derivative"];
const COMPONENTS: [&str; 3] = ["x", "y", "z"];

/// The enumeration value of the circle in any plane (3-D table only).
pub const CIRCLE_3D: i64 = 4;

/// The dimensions a trajectory is built for.
const fn check_dimension(d: usize) {
    assert!(d == 2 || d == 3, "a CartesianTrajectory has 2 or 3 dimensions");
}

/// The choices of path in D dimensions (`circle_3d` only for D = 3).
pub fn path_shape<const D: usize>() -> Enumeration {
    const { check_dimension(D) };
    let items = [
        ("line", 1, "straight line"),
        ("ellipse", 2, "ramped ellipse (S5-ellipse)"),
        ("circle", 3, "circle of the thesis (4.7.2)"),
        ("circle_3d", CIRCLE_3D, "circle in any plane: centre, normal, radius, start direction (ramped like the ellipse)"),
    ];
    Enumeration::new("PathShape", "Shape of the desired tip path", &items[..if D == 3 { 4 } else { 3 }])
}

/// The timing laws of a motion that starts and ends at rest.
pub fn timing_law() -> Enumeration {
    Enumeration::new(
        "TimingLaw",
        "Time scaling s(τ) of a rest-to-rest motion",
        &[("nonic", 1, "9th-order polynomial: derivatives 1-4 vanish at both ends (C4)"), ("quintic", 2, "5th-order polynomial: derivatives 1-2 vanish at both ends (C2)")],
    )
}

/// The parameters `name[1..N]`, "`what`, x|y|z component", starting at `start`.
fn components<const N: usize>(b: &mut TableBuilder, name: &str, unit: &'static str, start: [f64; N], what: &str) -> [u32; N] {
    std::array::from_fn(|k| b.parameter(format!("{name}[{}]", k + 1), Some(unit), start[k], format!("{what}, {} component", COMPONENTS[k])).vr())
}

/// A planar default point in D dimensions (z = 0).
fn point<const D: usize>(xy: [f64; 2]) -> [f64; D] {
    std::array::from_fn(|k| if k < 2 { xy[k] } else { 0.0 })
}

/// The table and its layout in D dimensions (the trajectory does not depend on the number of
/// joints). D = 2 is the planar arm's table; D = 3 adds the z components and `circle_3d`.
pub fn build<const D: usize>(_joints: usize) -> (ModelSpec, Layout<D>) {
    const { check_dimension(D) };
    let spatial = D == 3;
    let mut b = TableBuilder::new();
    // Struct-literal fields are evaluated in the order written: that order is the table's.
    let layout = Layout {
        shape: b.enumeration_parameter("shape", &path_shape::<D>(), 1, "Path").vr(),
        timing_law: b
            .enumeration_parameter(
                "timing_law",
                &timing_law(),
                1,
                if spatial { "Timing law of the line and of the rate ramps of the ellipse and of circle_3d" } else { "Timing law of the line and of the ellipse's rate ramps" },
            )
            .vr(),
        duration: b.parameter("duration", Some("s"), 4.0, "Duration T of the motion, from the experiment's start time (fmi2SetupExperiment startTime); the path holds its end afterwards").min(0.0).vr(),
        line_start: components(&mut b, "line.start", "m", point([2.0, 0.0]), "Line: start point"),
        line_end: components(&mut b, "line.end", "m", point([1.0, 0.5]), "Line: end point"),
        ellipse_center: components(&mut b, "ellipse.center", "m", point([1.6, 0.0]), if spatial { "Ellipse (parallel to the base's xy plane, at the centre's z): centre" } else { "Ellipse: centre" }),
        ellipse_semi_axis: components(&mut b, "ellipse.semi_axis", "m", [0.4, 0.25], "Ellipse: semi-axis along"),
        ellipse_start_angle: b.parameter("ellipse.start_angle", Some("rad"), 0.0, "Ellipse: angle φ(0) of the start point (at the experiment's start), x = c + (a cos φ, b sin φ)").display_unit("deg").vr(),
        ellipse_clockwise: b.boolean_parameter("ellipse.clockwise", true, "Ellipse: travel clockwise").vr(),
        ellipse_loops: b.parameter("ellipse.loops", Some("1"), 2.0, "Ellipse: number of turns within the duration").min(0.0).vr(),
        ellipse_ramp: b.parameter("ellipse.ramp", Some("s"), 1.0, "Ellipse: the phase rate ramps up over this time and down over the last (timing law), constant between").min(0.0).vr(),
        circle_center: components(&mut b, "circle.center", "m", point([1.5, 0.5]), if spatial { "Circle (4.7.2, parallel to the base's xy plane, at the centre's z): centre" } else { "Circle (4.7.2): centre" }),
        circle_radius: b.parameter("circle.radius", Some("m"), 0.5 * 2f64.sqrt(), "Circle: radius").min(0.0).vr(),
        circle_omega: b.parameter("circle.omega", Some("rad/s"), 1.0, "Circle: angular rate ω; x = c + r(cos(ωt + ψ), −sin(ωt + ψ)), t from the experiment's start, clockwise for ω > 0").display_unit("deg/s").vr(),
        circle_phase: b.parameter("circle.phase", Some("rad"), -PI / 4.0, "Circle: phase ψ").display_unit("deg").vr(),
        circle_3d: spatial.then(|| Circle3dLayout {
            center: components(&mut b, "circle_3d.center", "m", [1.6, 0.0, 0.0], "Circle in space (circle_3d): centre c"),
            normal: components(&mut b, "circle_3d.normal", "1", [0.0, 0.0, 1.0], "Circle in space: normal n of its plane (normalised; the tip turns counter-clockwise about n)"),
            radius: b.parameter("circle_3d.radius", Some("m"), 0.3, "Circle in space: radius r").min(0.0).vr(),
            start_direction: components(
                &mut b,
                "circle_3d.start_direction",
                "1",
                [1.0, 0.0, 0.0],
                "Circle in space: direction from the centre to the start point (its unit part u orthogonal to n is used: x = c + r(u cos φ + v sin φ), v = n × u)",
            ),
            loops: b.parameter("circle_3d.loops", Some("1"), 1.0, "Circle in space: number of turns within the duration").min(0.0).vr(),
            ramp: b.parameter("circle_3d.ramp", Some("s"), 1.0, "Circle in space: the phase rate ramps up over this time and down over the last (timing law), constant between").min(0.0).vr(),
        }),
        outputs: std::array::from_fn(|d| {
            std::array::from_fn(|k| {
                b.output(format!("{}[{}]", OUTPUT_NAMES[d], k + 1), Some(OUTPUT_UNITS[d]), format!("{}, {} component", OUTPUT_WORDS[d], COMPONENTS[k])).vr()
            })
        }),
    };
    let variables = b.finish();
    debug_assert!(variables.iter().all(|v| v.causality != Causality::Input));
    let spec = ModelSpec {
        model_identifier: "CartesianTrajectory".into(),
        model_name: "CartesianTrajectory".into(),
        description: if spatial {
            "Desired tip path in space (line, ramped ellipse, circle, circle in any plane) with exact 1st-4th time derivatives".into()
        } else {
            "Desired tip path (line, ramped ellipse, circle) with exact 1st-4th time derivatives".into()
        },
        variables,
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 6.0, tolerance: 1e-8, step_size: 1e-3 },
        log_categories: standard_log_categories(false),
        tolerance_parameter: None,
        doc: if spatial { doc_3d() } else { doc_2d() },
    };
    (spec, layout)
}

/// The timing laws' equations, the line's and Faà di Bruno's, the same in 2-D and 3-D.
fn common_equations() -> [(String, String, String); 4] {
    [
        ("nonic".into(), "s(τ) = 126τ⁵ − 420τ⁶ + 540τ⁷ − 315τ⁸ + 70τ⁹, τ = t/T ∈ [0, 1]".into(), "derivatives 1–4 vanish at both ends: x_d is C⁴".into()),
        ("quintic".into(), "s(τ) = 10τ³ − 15τ⁴ + 6τ⁵".into(), "derivatives 1–2 vanish at both ends".into()),
        ("line".into(), "x_d = a + (b − a) s(t/T),  x_d⁽ᵏ⁾ = (b − a) s⁽ᵏ⁾(t/T)/Tᵏ".into(), "shape = 1".into()),
        ("Faà di Bruno".into(), "d⁴/dt⁴ f(φ) = f⁗φ̇⁴ + 6f‴φ̇²φ̈ + f″(3φ̈² + 4φ̇φ⃛) + f′φ⁗".into(), "derivatives of cos φ(t), sin φ(t)".into()),
    ]
}

const TIMING: &str = "Path time t is the time since the experiment's start (fmi2SetupExperiment startTime t₀): the \
                      motion begins at t₀ and ends at t₀ + T, after which the path holds its end, whatever t₀ is; an \
                      experiment started at t₀ gives the outputs of one started at 0, t₀ later.";
const RAMPED_PHASE: &str = "θ̇ = ω s(t/T_r) on [0, T_r], ω on [T_r, T − T_r], ω s((T − t)/T_r) on [T − T_r, T]; ω = 2π·loops/(T − T_r)";

fn doc_2d() -> UnitDoc {
    let [nonic, quintic, line, faa] = common_equations();
    UnitDoc {
        summary: format!(
            "Outputs the desired tip path x_d(t) of a planar arm and its first four time derivatives, computed analytically (no \
             differencing), for the reference scenarios of chapter 5 (S5-line, S5-ellipse) and the circle of chapter 4. {TIMING}"
        ),
        equations: vec![
            nonic,
            quintic,
            line,
            (
                "ellipse".into(),
                format!("x_d = c + (r₁ cos φ, r₂ sin φ), φ = φ₀ ∓ θ(t); {RAMPED_PHASE}"),
                "shape = 2 (S5-ellipse: c = (1.6, 0), r = (0.4, 0.25), 2 loops clockwise in 10 s, T_r = 1 s, ω = 4π/9 rad/s)".into(),
            ),
            ("4.7.2".into(), "x_d = (c₁ + r cos(ωt + ψ), c₂ − r sin(ωt + ψ))".into(), "shape = 3 (thesis: c = (1.5, 0.5), r = 0.5√2, ω = 1 rad/s, ψ = −π/4); holds after T".into()),
            faa,
        ],
        example: "import fmpy\n\
                  r = fmpy.simulate_fmu('CartesianTrajectory.fmu', stop_time=6.0, output_interval=0.01,\n\
                  \x20   start_values={'shape': 1, 'duration': 4.0}, output=['xd[1]', 'xd[2]', 'd4xd[1]'])"
            .into(),
    }
}

fn doc_3d() -> UnitDoc {
    let [nonic, quintic, line, faa] = common_equations();
    UnitDoc {
        summary: format!(
            "Outputs the desired tip position x_d(t) = (x, y, z) of a spatial robot and its first four time derivatives, \
             computed analytically (no differencing): the straight line between two points in space, the ramped ellipse \
             of S5-ellipse and the circle of chapter 4, each in the plane z = its centre's z parallel to the base's xy plane, \
             and a circle in any plane (circle_3d), given by its centre, the normal of its plane (normalised), its radius and \
             the direction from the centre to its start point, travelled counter-clockwise about the normal with the \
             ellipse's ramped phase. {TIMING}"
        ),
        equations: vec![
            nonic,
            quintic,
            line,
            (
                "ellipse".into(),
                format!("x_d = c + (r₁ cos φ, r₂ sin φ, 0), φ = φ₀ ∓ θ(t); {RAMPED_PHASE}"),
                "shape = 2: parallel to the base's xy plane at the height c₃".into(),
            ),
            ("4.7.2".into(), "x_d = (c₁ + r cos(ωt + ψ), c₂ − r sin(ωt + ψ), c₃)".into(), "shape = 3; holds after T".into()),
            (
                "circle_3d".into(),
                format!(
                    "x_d = c + r (u cos φ + v sin φ), φ = θ(t); n = normal/|normal|, u = w/|w| with w = d − (d·n) n \
                     (d = start_direction), v = n × u; {RAMPED_PHASE}"
                ),
                "shape = 4: starts at c + r u, counter-clockwise about n; the normal must not be zero nor d parallel to it".into(),
            ),
            faa,
        ],
        example: "import fmpy\n\
                  r = fmpy.simulate_fmu('CartesianTrajectory.fmu', stop_time=6.0, output_interval=0.01,\n\
                  \x20   start_values={'shape': 4, 'duration': 4.0, 'circle_3d.normal[1]': 1.0, 'circle_3d.normal[3]': 1.0},\n\
                  \x20   output=['xd[1]', 'xd[2]', 'xd[3]', 'd4xd[3]'])"
            .into(),
    }
}

pub fn spec<const D: usize>(joints: usize) -> ModelSpec {
    build::<D>(joints).0
}

fn default_layout<const D: usize>() -> Layout<D> {
    build::<D>(crate::JOINTS).1
}

/// The trajectory unit in D = 2 (planar arm) or D = 3 (spatial robot) dimensions.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CartesianTrajectory<const D: usize> {
    /// Derived from the table, so never part of a saved state.
    #[serde(skip, default = "default_layout::<D>")]
    layout: Layout<D>,
    path: Option<Path<D>>,
}

/// The parameters `prefix[1..N]` as a vector; a non-finite one is an error naming it.
fn named<const N: usize>(values: &Values, prefix: &str, vrs: &[u32; N]) -> Result<SVector<f64, N>, UnitError> {
    for k in 0..N {
        finite(values, vrs[k], &format!("{prefix}[{}]", k + 1))?;
    }
    Ok(SVector::from_fn(|k, _| values.get(vrs[k])))
}

/// `(v₁, v₂, v₃)` for a message.
fn listed(v: &Vector3<f64>) -> String {
    format!("({}, {}, {})", v.x, v.y, v.z)
}

impl<const D: usize> CartesianTrajectory<D> {
    fn read_path(&self, values: &Values) -> Result<Path<D>, UnitError> {
        let l = &self.layout;
        let law = match item(values, l.timing_law, "timing_law", &timing_law())? {
            1 => TimingLaw::Nonic,
            _ => TimingLaw::Quintic,
        };
        let duration = finite_positive(values, l.duration, "duration")?;
        // Every shape's parameters are validated, not only the chosen one's: a forbidden value
        // is an error whether or not it is used.
        let shape = item(values, l.shape, "shape", &path_shape::<D>())?;
        let line = Path::Line { start: named(values, "line.start", &l.line_start)?, end: named(values, "line.end", &l.line_end)?, duration, law };
        let ellipse_axes: Vector2<f64> = named(values, "ellipse.semi_axis", &l.ellipse_semi_axis)?;
        for k in 0..2 {
            if !(ellipse_axes[k] > 0.0) {
                return Err(invalid(&format!("ellipse.semi_axis[{}]", k + 1), ellipse_axes[k], "> 0"));
            }
        }
        let (loops, ramp) = loops_and_ramp(values, l.ellipse_loops, l.ellipse_ramp, "ellipse", shape == 2, duration)?;
        let ellipse_center = named(values, "ellipse.center", &l.ellipse_center)?;
        let ellipse_start_angle = finite(values, l.ellipse_start_angle, "ellipse.start_angle")?;
        let radius = finite(values, l.circle_radius, "circle.radius")?;
        if !(radius > 0.0) {
            return Err(invalid("circle.radius", radius, "> 0"));
        }
        let circle_center = named(values, "circle.center", &l.circle_center)?;
        let omega = finite(values, l.circle_omega, "circle.omega")?;
        let phase = finite(values, l.circle_phase, "circle.phase")?;
        let circle_3d = match &l.circle_3d {
            Some(c) => Some(read_circle_3d(values, c, shape == CIRCLE_3D, duration, law)?),
            None => None,
        };
        let path = match shape {
            1 => line,
            2 => Path::ellipse(ellipse_center, ellipse_axes, ellipse_start_angle, values.flag(l.ellipse_clockwise), loops, duration, ramp, law),
            3 => Path::circle(circle_center, radius, omega, phase, duration),
            CIRCLE_3D => {
                let Some(Path::Tilted { center, axes, phase }) = circle_3d else { unreachable!("shape 4 is only in the 3-D table") };
                // D = 3 here: the same vectors, typed for the unit's dimension.
                let embed = |v: Vector3<f64>| SVector::<f64, D>::from_fn(|k, _| v[k]);
                Path::Tilted { center: embed(center), axes: axes.map(embed), phase }
            }
            _ => unreachable!("choice admits the enumeration's values only"),
        };
        path.validate().map_err(UnitError::Error)?;
        Ok(path)
    }

    fn write(&self, values: &mut Values, jet: &PathJet<D>) {
        for d in 0..5 {
            for k in 0..D {
                values.set(self.layout.outputs[d][k], jet[d][k]);
            }
        }
    }
}

/// `<shape>.loops` (finite, ≥ 0) and `<shape>.ramp` (≥ 0; less than half the duration when
/// `chosen`, so that the default ramp does not forbid a short line).
fn loops_and_ramp(values: &Values, loops: u32, ramp: u32, shape: &str, chosen: bool, duration: f64) -> Result<(f64, f64), UnitError> {
    let (loops_name, ramp_name) = (format!("{shape}.loops"), format!("{shape}.ramp"));
    let loops = finite(values, loops, &loops_name)?;
    if loops < 0.0 {
        return Err(invalid(&loops_name, loops, ">= 0"));
    }
    let ramp = finite(values, ramp, &ramp_name)?;
    if !(ramp >= 0.0 && (!chosen || 2.0 * ramp < duration)) {
        return Err(invalid(&ramp_name, ramp, &format!(">= 0 and less than half the duration ({duration})")));
    }
    Ok((loops, ramp))
}

/// The `circle_3d.*` parameters as a path (a [`Path::Tilted`]).
fn read_circle_3d(values: &Values, l: &Circle3dLayout, chosen: bool, duration: f64, law: TimingLaw) -> Result<Path<3>, UnitError> {
    let center = named(values, "circle_3d.center", &l.center)?;
    let normal = named(values, "circle_3d.normal", &l.normal)?;
    let radius = finite(values, l.radius, "circle_3d.radius")?;
    if !(radius > 0.0) {
        return Err(invalid("circle_3d.radius", radius, "> 0"));
    }
    let start_direction = named(values, "circle_3d.start_direction", &l.start_direction)?;
    let (loops, ramp) = loops_and_ramp(values, l.loops, l.ramp, "circle_3d", chosen, duration)?;
    Path::circle_3d(center, &normal, radius, &start_direction, loops, duration, ramp, law).map_err(|e| match e {
        FrameError::Normal => invalid("circle_3d.normal", listed(&normal), "a nonzero vector (it is normalised)"),
        FrameError::StartDirection => invalid(
            "circle_3d.start_direction",
            listed(&start_direction),
            &format!("a nonzero vector not parallel to circle_3d.normal = {} (its part orthogonal to the normal points to the start)", listed(&normal)),
        ),
    })
}

impl<const D: usize> Unit for CartesianTrajectory<D> {
    fn spec_for(joints: usize) -> ModelSpec {
        spec::<D>(joints)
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

    fn run<const D: usize>(values: &mut Values, times: impl IntoIterator<Item = f64>) -> Vec<[[f64; D]; 5]> {
        let layout = build::<D>(3).1;
        let mut unit = CartesianTrajectory::<D>::new();
        let mut log = Vec::new();
        unit.initialize(values, 0.0, &mut log).unwrap();
        let read = |values: &Values| layout.outputs.map(|vrs| values.array(&vrs));
        let mut outputs = vec![read(values)];
        let h = 1e-2;
        for t in times {
            unit.step(values, t, h, &mut log).unwrap();
            outputs.push(read(values));
        }
        assert!(log.is_empty(), "{log:?}");
        outputs
    }

    fn error<const D: usize>(edit: impl FnOnce(&mut Values, &Layout<D>)) -> String {
        let (spec, layout) = build::<D>(3);
        let mut values = spec.start_values();
        edit(&mut values, &layout);
        let e = CartesianTrajectory::<D>::new().initialize(&mut values, 0.0, &mut Vec::new()).unwrap_err();
        assert!(matches!(e, UnitError::Error(_)), "{e:?}");
        e.to_string()
    }

    #[test]
    fn table_and_outputs() {
        let (spec, layout) = build::<2>(3);
        assert_eq!(spec.by_name("d4xd[2]").unwrap().value_reference, layout.outputs[4][1]);
        assert_eq!(spec.by_name("line.end[1]").unwrap().start, Some(1.0));
        let mut unit = CartesianTrajectory::<2>::new();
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
        let e = CartesianTrajectory::<2>::new().initialize(&mut bad, 0.0, &mut log).unwrap_err();
        assert!(format!("{e}").contains("ellipse.ramp"), "{e}");
        let bytes = postcard::to_allocvec(&unit).unwrap();
        let back: CartesianTrajectory<2> = postcard::from_bytes(&bytes).unwrap();
        assert_eq!(postcard::to_allocvec(&back).unwrap(), bytes);
        // The planar table has neither z components nor circle_3d.
        assert!(layout.circle_3d.is_none());
        assert!(spec.variables.iter().all(|v| !v.name.contains("[3]") && !v.name.starts_with("circle_3d")));
        assert_eq!(path_shape::<2>().items.len(), 3);
        assert!(error::<2>(|v, l| v.set(l.shape, 4.0)).starts_with("shape = 4 is invalid"));
    }

    #[test]
    fn spatial_table() {
        let (spec, layout) = build::<3>(3);
        let names: Vec<&str> = spec.variables.iter().map(|v| v.name.as_str()).collect();
        let vector = |name: &'static str| (1..=3).map(move |k| format!("{name}[{k}]"));
        let mut expected: Vec<String> = ["shape", "timing_law", "duration"].map(String::from).into();
        expected.extend(vector("line.start").chain(vector("line.end")).chain(vector("ellipse.center")));
        expected.extend(["ellipse.semi_axis[1]", "ellipse.semi_axis[2]", "ellipse.start_angle", "ellipse.clockwise", "ellipse.loops", "ellipse.ramp"].map(String::from));
        expected.extend(vector("circle.center"));
        expected.extend(["circle.radius", "circle.omega", "circle.phase"].map(String::from));
        expected.extend(vector("circle_3d.center").chain(vector("circle_3d.normal")));
        expected.push("circle_3d.radius".into());
        expected.extend(vector("circle_3d.start_direction"));
        expected.extend(["circle_3d.loops", "circle_3d.ramp"].map(String::from));
        for name in OUTPUT_NAMES {
            expected.extend(vector(name));
        }
        assert_eq!(names, expected);
        assert_eq!(spec.by_name("d4xd[3]").unwrap().value_reference, layout.outputs[4][2]);
        assert_eq!(spec.by_name("xd[3]").unwrap().description, "desired tip position, z component");
        let c = layout.circle_3d.as_ref().unwrap();
        assert_eq!(spec.by_name("circle_3d.start_direction[2]").unwrap().value_reference, c.start_direction[1]);
        let shapes = path_shape::<3>();
        assert_eq!(shapes.items.last().map(|i| (i.name.as_str(), i.value)), Some(("circle_3d", 4)));
        assert_eq!(spec.model_identifier, "CartesianTrajectory");
        assert!(spec.doc.equations.iter().any(|(name, _, _)| name == "circle_3d"));
    }

    /// A line in the plane z = 0 of the 3-D unit gives the planar unit's x, y bit for bit.
    #[test]
    fn spatial_line_in_the_plane_is_the_planar_line() {
        for law in [1.0, 2.0] {
            let (planar, spatial) = (build::<2>(3), build::<3>(3));
            let mut values2 = <CartesianTrajectory<2> as Unit>::spec_for(3).start_values();
            let mut values3 = <CartesianTrajectory<3> as Unit>::spec_for(3).start_values();
            for (values, l) in [(&mut values2, planar.1.timing_law), (&mut values3, spatial.1.timing_law)] {
                values.set(l, law);
            }
            let times = (0..500).map(|k| k as f64 * 1e-2);
            let (a, b) = (run::<2>(&mut values2, times.clone()), run::<3>(&mut values3, times));
            assert_eq!(a.len(), 501);
            let mut moving = 0;
            for (a, b) in a.iter().zip(&b) {
                for d in 0..5 {
                    assert_eq!([a[d][0].to_bits(), a[d][1].to_bits()], [b[d][0].to_bits(), b[d][1].to_bits()]);
                    assert_eq!(b[d][2], 0.0);
                }
                moving += (a[1][0] != 0.0) as usize;
            }
            assert!(moving > 300, "{moving}");
        }
    }

    #[test]
    fn spatial_circle_through_the_unit() {
        let (spec, layout) = build::<3>(3);
        let c = layout.circle_3d.clone().unwrap();
        let mut values = spec.start_values();
        values.set(layout.shape, 4.0);
        values.set(layout.duration, 5.0);
        values.set_array(&c.center, &[0.5, 0.2, 0.8]);
        values.set_array(&c.normal, &[0.0, 2.0, 0.0]);
        values.set_array(&c.start_direction, &[1.0, 3.0, 1.0]);
        values.set(c.radius, 0.25);
        values.set(c.loops, 2.0);
        values.set(c.ramp, 0.5);
        let outputs = run::<3>(&mut values, (0..600).map(|k| k as f64 * 1e-2));
        // n = y, u = (1, 0, 1)/√2, v = n × u = (1, 0, −1)/√2.
        let u = Vector3::new(1.0, 0.0, 1.0).normalize();
        let expected = Path::circle_3d(Vector3::new(0.5, 0.2, 0.8), &Vector3::y(), 0.25, &u, 2.0, 5.0, 0.5, TimingLaw::Nonic).unwrap();
        for (k, jet) in outputs.iter().enumerate() {
            // The unit's time: the last step's start plus the step.
            let path = expected.sample(if k == 0 { 0.0 } else { (k - 1) as f64 * 1e-2 + 1e-2 });
            for d in 0..5 {
                assert!((Vector3::from(jet[d]) - path[d]).norm() <= 1e-14 * (1.0 + path[d].norm()), "k={k} d={d}: {:?} {:?}", jet[d], path[d]);
            }
            assert_eq!(jet[0][1], 0.2, "k={k}: in the plane y = 0.2");
        }
        assert!((Vector3::from(outputs[0][0]) - Vector3::new(0.5, 0.2, 0.8) - u * 0.25).norm() < 1e-15);
        assert!((Vector3::from(outputs[500][0]) - Vector3::from(outputs[0][0])).norm() < 1e-14, "two whole turns");
        assert!(outputs[500..].iter().all(|jet| jet[1..].iter().all(|x| x.iter().all(|&v| v == 0.0))), "rest after T");
        let unit = {
            let mut unit = CartesianTrajectory::<3>::new();
            unit.initialize(&mut values, 0.0, &mut Vec::new()).unwrap();
            unit
        };
        let bytes = postcard::to_allocvec(&unit).unwrap();
        let back: CartesianTrajectory<3> = postcard::from_bytes(&bytes).unwrap();
        assert_eq!(back.path, unit.path);
    }

    #[test]
    fn spatial_parameters_are_validated_by_name() {
        let c = |l: &Layout<3>| l.circle_3d.clone().unwrap();
        let cases: Vec<(String, &str)> = vec![
            (error::<3>(|v, l| v.set_array(&c(l).normal, &[0.0; 3])), "circle_3d.normal = (0, 0, 0) is invalid"),
            (error::<3>(|v, l| v.set(c(l).normal[1], f64::NAN)), "circle_3d.normal[2] = NaN is invalid"),
            (error::<3>(|v, l| v.set(c(l).center[2], f64::INFINITY)), "circle_3d.center[3] = inf is invalid"),
            (error::<3>(|v, l| v.set_array(&c(l).start_direction, &[0.0, 0.0, -3.0])), "circle_3d.start_direction = (0, 0, -3) is invalid"),
            (error::<3>(|v, l| v.set_array(&c(l).start_direction, &[0.0; 3])), "circle_3d.start_direction = (0, 0, 0) is invalid"),
            (error::<3>(|v, l| v.set(c(l).radius, 0.0)), "circle_3d.radius = 0 is invalid"),
            (error::<3>(|v, l| v.set(c(l).loops, -1.0)), "circle_3d.loops = -1 is invalid"),
            (error::<3>(|v, l| v.set(c(l).ramp, -0.1)), "circle_3d.ramp = -0.1 is invalid"),
            (
                error::<3>(|v, l| {
                    v.set(l.shape, 4.0);
                    v.set(c(l).ramp, 2.0);
                }),
                "circle_3d.ramp = 2 is invalid",
            ),
            (error::<3>(|v, l| v.set(l.line_end[2], f64::NAN)), "line.end[3] = NaN is invalid"),
            (error::<3>(|v, l| v.set(l.ellipse_center[2], f64::NAN)), "ellipse.center[3] = NaN is invalid"),
            (error::<3>(|v, l| v.set(l.circle_center[2], f64::NAN)), "circle.center[3] = NaN is invalid"),
        ];
        for (message, start) in cases {
            assert!(message.starts_with(start), "{message}");
        }
        // A long ramp is the ellipse's business only when the circle is not the path, and the
        // other way round.
        let (spec, layout) = build::<3>(3);
        let mut values = spec.start_values();
        values.set(layout.circle_3d.as_ref().unwrap().ramp, 3.0);
        CartesianTrajectory::<3>::new().initialize(&mut values, 0.0, &mut Vec::new()).unwrap();
    }
}
