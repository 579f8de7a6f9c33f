"""The chapter-5 controller on arms other than the thesis' (issue 9, part 1): gravity, COMs at
mid-link, link inertias, unequal lengths, N = 4 and N = 7. The plant and the controller's model
are the same arm, so S5-line (the same 4 s nonic line, from the arm's start tip by (−1, +0.5) or
a shorter move for longer arms) must track within 10× of the thesis arm's 2.03e-6 m."""
import pathlib
import sys

import numpy as np
import pytest
from fmpy import read_model_description

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples"
sys.path.insert(0, str(EXAMPLES))

from _scenario import Model, Simulation, expand_connections  # noqa: E402

THESIS_MAX_EX = 2.031e-6


def default_pose(n):
    return np.radians([60.0] + [(-120.0 if i % 2 == 1 else 60.0) for i in range(1, n)])


def s5_line_on(dist, joints, arm, move=(-1.0, 0.5), plant_extra=None):
    """S5-line's motion on an arm given as {parameter: value per joint or scalar}, same in plant and model."""
    q0 = default_pose(joints)
    lengths = np.array(arm.get("length", [1.0] * joints))
    theta = np.cumsum(q0)
    tip = np.array([(lengths * np.cos(theta)).sum(), (lengths * np.sin(theta)).sum()])
    plant = {"solver.rtol": 1e-11, "solver.atol": 1e-13, **(plant_extra or {})}
    ctrl = {"mode": 1, "criterion": 1}
    for key, values in arm.items():
        if key == "gravity":
            plant["gravity[2]"] = ctrl["model.gravity[2]"] = values
            continue
        for i, value in enumerate(values, start=1):
            plant[f"link[{i}].{key}"] = ctrl[f"model.link[{i}].{key}"] = value
    traj = {"shape": 1, "duration": 4.0, "line.start[1]": tip[0], "line.start[2]": tip[1],
            "line.end[1]": tip[0] + move[0], "line.end[2]": tip[1] + move[1]}
    models = [Model("traj", str(dist / "CartesianTrajectory.fmu"), traj), Model("plant", str(dist / "FlexArm.fmu"), plant),
              Model("ctrl", str(dist / "HybridCartesianJoint.fmu"), ctrl)]
    names = {m.name: {v.name for v in read_model_description(m.path).modelVariables} for m in models}
    wiring = [[f"traj.{d}", f"ctrl.{d}"] for d in ("xd", "dxd", "d2xd", "d3xd", "d4xd")]
    wiring += [[f"plant.{s}", f"ctrl.{s}"] for s in ("q", "dq", "qm", "dqm")] + [["ctrl.tau", "plant.tau"]]
    sim = Simulation(models, expand_connections(wiring, names), step=1e-3)
    data = sim.run(6.0, ["traj.xd[1]", "traj.xd[2]", "plant.tip[1]", "plant.tip[2]"])
    return np.hypot(data["traj.xd[1]"] - data["plant.tip[1]"], data["traj.xd[2]"] - data["plant.tip[2]"])


ARMS = {
    "com_mid_link": (3, {"com": [0.5, 0.5, 0.5]}),
    "link_inertia": (3, {"inertia": [0.8, 0.5, 0.3]}),
    "unequal_lengths": (3, {"length": [1.2, 0.9, 0.6], "com": [1.2, 0.9, 0.6]}),
}


@pytest.mark.parametrize("name", list(ARMS))
def test_general_arm_tracks_like_the_thesis_arm(dist, name):
    joints, arm = ARMS[name]
    ex = s5_line_on(dist, joints, arm)
    print(f"{name}: max|e_x| {ex.max():.3e} m, final {ex[-1]:.3e} m")
    assert ex.max() <= 10 * THESIS_MAX_EX


def test_gravity_with_a_static_start_tracks_like_the_thesis_arm(dist):
    """The thesis arm with gravity on: the plant starts with the motors that hold the links still
    (qm_start_static); from relaxed springs, which are no equilibrium, the arm falls first."""
    arm = {"gravity": -9.81}
    ex = s5_line_on(dist, 3, arm, plant_extra={"qm_start_static": True})
    relaxed = s5_line_on(dist, 3, arm)
    print(f"gravity: max|e_x| {ex.max():.3e} m with the static start, {relaxed.max():.3e} m from relaxed springs")
    assert ex.max() <= 10 * THESIS_MAX_EX
    assert relaxed.max() > 100 * ex.max(), "the relaxed start is not an equilibrium: it must show a transient"


@pytest.mark.parametrize("joints", [4, 7])
def test_more_joints_track(dist, joints):
    path = dist / f"joints{joints}"
    if not (path / "HybridCartesianJoint.fmu").is_file():
        pytest.skip(f"no {joints}-joint FMUs in {path}")
    # The folded default pose of a long arm reaches less far: a shorter move.
    ex = s5_line_on(path, joints, {}, move=(-0.5, 0.25))
    print(f"N = {joints}: max|e_x| {ex.max():.3e} m, final {ex[-1]:.3e} m")
    assert ex.max() <= 10 * THESIS_MAX_EX
