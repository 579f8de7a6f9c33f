//! The spatial FlexArm through the `Unit` trait: a planar arm given as a spatial one moves as
//! the planar plant does, a free elastic arm keeps its energy, bad parameters are refused.
use flexarm::units::plant::Plant;
use flexarm::units::spatial_plant::SpatialPlant;
use flexarm::units::{ModelSpec, Unit, Values};

fn set(spec: &ModelSpec, values: &mut Values, name: &str, value: f64) {
    let vr = spec.by_name(name).unwrap_or_else(|| panic!("no variable {name}")).value_reference;
    values.set(vr, value);
}

fn get(spec: &ModelSpec, values: &Values, name: &str) -> f64 {
    values.get(spec.by_name(name).unwrap_or_else(|| panic!("no variable {name}")).value_reference)
}

/// Runs a unit for `steps` steps of 1 ms under held torques and returns its values.
fn run<U: Unit>(setup: &dyn Fn(&ModelSpec, &mut Values), steps: usize) -> (ModelSpec, Values) {
    let spec = U::spec_for(3);
    let mut values = spec.start_values();
    setup(&spec, &mut values);
    let mut unit = U::new();
    unit.initialize(&mut values, 0.0, &mut Vec::new()).expect("initialize");
    for k in 0..steps {
        unit.step(&mut values, k as f64 * 1e-3, 1e-3, &mut Vec::new()).expect("step");
    }
    (spec, values)
}

/// Without an embedded robot the spatial plant is the thesis arm with its axes along z: under
/// gravity in its plane, with mixed joints and a torque, it follows the planar plant (another
/// kernel, the same tolerance: they agree to the integrator's accuracy).
#[test]
fn the_thesis_arm_in_space_moves_as_the_planar_plant() {
    let common = |spec: &ModelSpec, values: &mut Values, spatial: bool| {
        for (name, value) in [("joint[2].elastic", 0.0), ("tau[1]", 3.0), ("tau[2]", -1.0), ("solver.rtol", 1e-12), ("solver.atol", 1e-14)] {
            set(spec, values, name, value);
        }
        set(spec, values, "gravity[2]", -9.81);
        for (k, angle) in [(1, 1.0), (2, -2.0), (3, 1.0)] {
            set(spec, values, &format!("q_start[{k}]"), angle);
        }
        if spatial {
            set(spec, values, "qm_start_relaxed", 1.0);
        }
    };
    let (planar_spec, planar) = run::<Plant<3>>(&|s, v| common(s, v, false), 1000);
    let (spatial_spec, spatial) = run::<SpatialPlant<3>>(&|s, v| common(s, v, true), 1000);
    for name in ["q[1]", "q[2]", "q[3]", "qm[1]", "qm[3]", "dq[1]", "dq[3]", "tip[1]", "tip[2]", "energy", "spring_torque[1]"] {
        let (a, b) = (get(&planar_spec, &planar, name), get(&spatial_spec, &spatial, name));
        assert!((a - b).abs() < 1e-8 * (1.0 + a.abs()), "{name}: planar {a}, spatial {b}");
    }
    assert!(get(&spatial_spec, &spatial, "tip[3]").abs() < 1e-15);
    // The tip turns about z alone: its quaternion is (cos θ/2, 0, 0, sin θ/2), θ = q1 + q2 + q3.
    let theta: f64 = (1..=3).map(|k| get(&spatial_spec, &spatial, &format!("q[{k}]"))).sum();
    let (w, z) = (get(&spatial_spec, &spatial, "tip_orientation[1]"), get(&spatial_spec, &spatial, "tip_orientation[4]"));
    assert!((w.abs() - (theta / 2.0).cos().abs()).abs() < 1e-12 && (z.abs() - (theta / 2.0).sin().abs()).abs() < 1e-12, "{w} {z} {theta}");
}

/// A free elastic arm in space, out of its plane under gravity, without damping or friction.
#[test]
fn a_free_elastic_arm_keeps_its_energy() {
    let setup = |spec: &ModelSpec, values: &mut Values| {
        for (name, value) in [("gravity[1]", 0.0), ("gravity[2]", 0.0), ("gravity[3]", -9.81), ("joint[2].axis[2]", 1.0), ("joint[2].axis[3]", 0.0), ("q_start[2]", 0.5), ("solver.rtol", 1e-12), ("solver.atol", 1e-14)] {
            set(spec, values, name, value);
        }
    };
    let spec = SpatialPlant::<3>::spec_for(3);
    let mut values = spec.start_values();
    setup(&spec, &mut values);
    let mut plant = SpatialPlant::<3>::new();
    plant.initialize(&mut values, 0.0, &mut Vec::new()).unwrap();
    let start = get(&spec, &values, "energy");
    let mut worst = 0.0f64;
    for k in 0..2000 {
        plant.step(&mut values, k as f64 * 1e-3, 1e-3, &mut Vec::new()).unwrap();
        worst = worst.max((get(&spec, &values, "energy") - start).abs());
    }
    assert!(get(&spec, &values, "tip[3]") < -0.1, "it falls out of its plane");
    assert!(worst < 1e-9 * start.abs().max(1.0), "energy drift {worst:e} of {start}");
}

#[test]
fn bad_parameters_are_refused_by_name() {
    for (name, value, expected) in [
        ("link[2].mass", -1.0, "link[2].mass"),
        ("link[1].inertia.ixx", -0.5, "link[1].inertia"),
        ("joint[3].axis[3]", 0.0, "joint[3].axis"),
        ("joint[1].stiffness", 0.0, "joint[1].stiffness"),
        ("surface.normal[3]", 2.0, "surface.normal"),
        ("gravity[2]", f64::NAN, "gravity"),
    ] {
        let spec = SpatialPlant::<3>::spec_for(3);
        let mut values = spec.start_values();
        set(&spec, &mut values, name, value);
        let error = SpatialPlant::<3>::new().initialize(&mut values, 0.0, &mut Vec::new()).unwrap_err().to_string();
        assert!(error.contains(expected), "{name} = {value}: {error}");
    }
}
