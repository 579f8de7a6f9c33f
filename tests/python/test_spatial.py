"""Spatial FlexArm FMUs built from URDFs (`fmu_build --urdf`), against Pinocchio (PyPI `pin`),
an independent rigid-body library, on the Panda and xArm7 URDFs of PyPI's example-robot-data.

- dynamics: the plant's articulated-body accelerations, the Newton-Euler torques, the mass
  matrix, the gravity torques, the tip placement and the tip Jacobian, at 100 random states
  (examples/spatial_terms.rs prints them from the description fmu_build packed);
- the elastic Panda (Spong's joints, no damping or friction) keeps its energy over 5 s and
  follows SciPy's integration of Pinocchio's dynamics plus the spring equations;
- a joint PD law in the master closes the loop identically in fmpy and in the Rust master;
- fmpy validate is clean for every URDF-built FMU.
"""
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy import extract
from fmpy.validation import validate_fmu

import pinocchio_oracle as oracle
from conftest import ROOT

ROBOTS = {"panda": ("panda_description/urdf/panda.urdf", "panda_hand"), "xarm7": ("xarm_description/urdf/xarm7.urdf", "link7")}
READY = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]  # the Panda's "ready" pose (franka_ros)


@pytest.fixture(scope="module")
def spatial_terms() -> pathlib.Path:
    subprocess.run(["cargo", "build", "--release", "-q", "--example", "spatial_terms", "--example", "spatial_pd"], cwd=ROOT, check=True)
    return ROOT / "target" / "release" / "examples"


def terms(programs: pathlib.Path, robot_bin: pathlib.Path, states: np.ndarray, n: int) -> dict[str, np.ndarray]:
    text = "\n".join(",".join(repr(float(v)) for v in row) for row in states)
    run = subprocess.run([str(programs / "spatial_terms"), str(robot_bin), "--rigid"], input=text, capture_output=True, text=True, check=True)
    rows = np.array([[float(v) for v in line.split(",")] for line in run.stdout.splitlines()])
    sizes = {"aba": n, "rnea": n, "crba": n * n, "gravity": n, "position": 3, "rotation": 9, "jacobian": 6 * n}
    out, start = {}, 0
    for name, size in sizes.items():
        out[name] = rows[:, start:start + size]
        start += size
    return out


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_dynamics_match_pinocchio(name, robots, spatial_terms):
    urdf, tip = ROBOTS[name]
    model, data, frame = oracle.load_chain(oracle.robot_data_dir() / urdf, tip)
    n = model.nv
    q, dq, ddq, tau = oracle.random_states(model, 100, seed=17)
    ours = terms(spatial_terms, robots[name] / "robot.bin", np.hstack([q, dq, tau, ddq]), n)
    worst = {}
    for k in range(len(q)):
        position, rotation = oracle.frame_placement(model, data, q[k], frame)
        reference = {
            "aba": oracle.aba(model, data, q[k], dq[k], tau[k]),
            "rnea": oracle.rnea(model, data, q[k], dq[k], ddq[k]),
            "crba": oracle.crba(model, data, q[k]).ravel(),
            "gravity": oracle.gravity_torque(model, data, q[k]),
            "position": position,
            "rotation": rotation.ravel(),
            "jacobian": oracle.frame_jacobian(model, data, q[k], frame).ravel(),
        }
        for key, expected in reference.items():
            error = np.max(np.abs(ours[key][k] - expected)) / np.max(np.abs(expected))
            worst[key] = max(worst.get(key, 0.0), error)
    print(f"{name}: worst relative difference against Pinocchio over 100 states: " + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))
    for key, error in worst.items():
        # The issue asks 1e-10; the README quotes 3e-15, so this asks within 10x of that.
        assert error < 3e-14, f"{name} {key}: {error:.2e} of the largest entry"


def elastic_panda_setup(robots) -> tuple[pathlib.Path, dict, np.ndarray, np.ndarray]:
    """The elastic Panda without spring damping and friction, from the ready pose, springs relaxed."""
    fmu = robots["panda"] / "FlexArm.fmu"
    variables = {v.name: v for v in read_model_description(str(fmu)).modelVariables}
    start = {f"q_start[{k + 1}]": a for k, a in enumerate(READY)}
    for k in range(1, 8):
        start.update({f"joint[{k}].damping": 0.0, f"joint[{k}].viscous": 0.0, f"joint[{k}].coulomb": 0.0})
    start.update({"solver.rtol": 1e-12, "solver.atol": 1e-14})
    stiffness = np.array([float(variables[f"joint[{k}].stiffness"].start) for k in range(1, 8)])
    motor_inertia = np.array([float(variables[f"motor[{k}].inertia"].start) for k in range(1, 8)])
    assert all(variables[f"joint[{k}].elastic"].start in ("true", True) for k in range(1, 8))
    return fmu, start, stiffness, motor_inertia


def test_the_free_elastic_panda_keeps_its_energy(robots):
    fmu, start, _, _ = elastic_panda_setup(robots)
    result = simulate_fmu(str(fmu), stop_time=5.0, output_interval=1e-3, start_values=start, output=["energy", "q[2]", "q[4]"])
    energy = result["energy"]
    drift = np.max(np.abs(energy - energy[0])) / abs(energy[0])
    travel = np.ptp(result["q[4]"])
    print(f"elastic Panda, 5 s under gravity: energy {energy[0]:.6f} J, largest relative change {drift:.1e}; q[4] spans {travel:.2f} rad")
    assert travel > 0.5, "the arm moves"
    assert drift < 2.4e-12  # the issue asks 1e-9; the README quotes 2.4e-13


def test_the_elastic_panda_follows_scipy_with_pinocchio(robots):
    fmu, start, stiffness, motor_inertia = elastic_panda_setup(robots)
    result = simulate_fmu(str(fmu), stop_time=1.0, output_interval=1e-3, start_values=start, output=[f"q[{k}]" for k in range(1, 8)] + [f"qm[{k}]" for k in range(1, 8)])
    model, data, _ = oracle.load_chain(oracle.robot_data_dir() / ROBOTS["panda"][0], ROBOTS["panda"][1])
    q0 = np.array(READY)
    y0 = np.concatenate([q0, np.zeros(7), q0, np.zeros(7)])
    y = oracle.integrate_elastic(model, data, stiffness, motor_inertia, y0, 1.0)
    ours_q = np.array([result[f"q[{k}]"][-1] for k in range(1, 8)])
    ours_qm = np.array([result[f"qm[{k}]"][-1] for k in range(1, 8)])
    error = max(np.max(np.abs(ours_q - y[:7])), np.max(np.abs(ours_qm - y[14:21])))
    print(f"elastic Panda after 1 s: largest angle difference from SciPy (DOP853, rtol 1e-12) + Pinocchio {error:.1e} rad; q moved {np.max(np.abs(y[:7] - q0)):.2f} rad")
    assert np.max(np.abs(y[:7] - q0)) > 0.1
    assert error < 1.2e-12  # the issue asks 1e-8; the README quotes 1.2e-13


def test_the_static_start_holds_the_links_against_gravity(robots):
    """qm_start_static: each elastic motor at q + G(q)/K, so the springs carry Pinocchio's gravity torques."""
    fmu, start, _, _ = elastic_panda_setup(robots)
    result = simulate_fmu(str(fmu), stop_time=1e-3, output_interval=1e-3, start_values={**start, "qm_start_static": True}, output=[f"spring_torque[{k}]" for k in range(1, 8)])
    model, data, _ = oracle.load_chain(oracle.robot_data_dir() / ROBOTS["panda"][0], ROBOTS["panda"][1])
    gravity = oracle.gravity_torque(model, data, np.array(READY))
    springs = np.array([result[f"spring_torque[{k}]"][0] for k in range(1, 8)])
    assert np.max(np.abs(springs - gravity)) < 1e-12 * np.max(np.abs(gravity)) * 10, (springs, gravity)


def fmpy_pd(fmu: pathlib.Path, stop: float, step: float, kp: float, kd: float, start: dict) -> list[list[float]]:
    """The loop of examples/spatial_pd.rs, the same arithmetic in the same order."""
    description = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    n = sum(1 for name in vr if name.startswith("tau["))
    index = lambda prefix: [vr[f"{prefix}[{i}]"] for i in range(1, n + 1)]
    tau, q, qm, dqm = index("tau"), index("q"), index("qm"), index("dqm")
    slave = FMU2Slave(guid=description.guid, unzipDirectory=extract(str(fmu)), modelIdentifier="FlexArm", instanceName="pd")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    for name, value in start.items():
        slave.setReal([vr[name]], [value])
    slave.exitInitializationMode()
    target = [a + 0.2 for a in slave.getReal(q)]
    steps = round(stop / step)
    rows = []
    for k in range(steps + 1):
        time = k * step
        link, motor, motor_rate = slave.getReal(q), slave.getReal(qm), slave.getReal(dqm)
        torque = [kp * (target[i] - motor[i]) - kd * motor_rate[i] for i in range(n)]
        rows.append([time] + list(link) + torque)
        if k == steps:
            break
        slave.setReal(tau, torque)
        slave.doStep(currentCommunicationPoint=time, communicationStepSize=step)
    slave.terminate()
    slave.freeInstance()
    return rows


@pytest.mark.parametrize("name", ["panda", "arm4"])
def test_a_pd_loop_is_the_same_in_fmpy_and_the_rust_master(name, robots, spatial_terms):
    fmu = robots[name] / "FlexArm.fmu"
    start = {f"q_start[{k + 1}]": a for k, a in enumerate(READY)} if name == "panda" else {"q_start[2]": 0.5, "q_start[3]": -1.0}
    stop, step, kp, kd = 1.0, 1e-3, 200.0, 20.0
    run = subprocess.run([str(spatial_terms / "spatial_pd"), str(fmu), repr(stop), repr(step), repr(kp), repr(kd)] + [f"{k}={v!r}" for k, v in start.items()],
                         capture_output=True, text=True, check=True)
    rust = [[float(v) for v in line.split(",")] for line in run.stdout.splitlines()]
    python = fmpy_pd(fmu, stop, step, kp, kd, start)
    assert len(rust) == len(python) == 1001
    n = (len(python[0]) - 1) // 2
    moved = max(abs(python[-1][1 + i] - python[0][1 + i]) for i in range(n))
    print(f"{name}: PD loop of 1000 steps, both masters bit for bit; the joints moved up to {moved:.3f} rad")
    assert moved > 0.05
    assert rust == python, "the two masters differ"


@pytest.mark.parametrize("name", ["panda", "xarm7", "arm4", "arm7"])
def test_urdf_built_fmus_validate(name, robots):
    for fmu in sorted(robots[name].glob("*.fmu")):
        assert validate_fmu(str(fmu)) == [], fmu


def test_the_free_fall_example_plots_a_falling_arm(robots, tmp_path):
    run = subprocess.run([sys.executable, str(ROOT / "examples" / "spatial_free.py"), "--fmu", str(robots["panda"] / "FlexArm.fmu"), "--out", str(tmp_path), "--t-end", "1"],
                         capture_output=True, text=True, check=True)
    data = np.genfromtxt(tmp_path / "free_fall.csv", delimiter=",", names=True)
    assert (tmp_path / "free_fall.png").stat().st_size > 10_000
    assert data["tip3"][-1] < data["tip3"][0] - 0.2, "the tip falls"
    # Friction and spring damping (examples/robots/panda.toml) only take energy out.
    assert np.all(np.diff(data["energy"]) <= 1e-9), run.stdout
