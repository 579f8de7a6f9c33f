"""Chapter 6 through fmpy: FlexCompensation validates and meets the S6-line / S6-line-midmass figures
of issue 7; the r > s and r < s cases close the loop; α₀ = 0 near A = 0 warns and stays bounded."""
import pathlib
import sys

import numpy as np
import pytest
from fmpy.validation import validate_fmu

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples"
sys.path.insert(0, str(EXAMPLES))

import s6_line  # noqa: E402
from _scenario import Model, Simulation, expand_connections, load_scenario, save_csv  # noqa: E402,F401


@pytest.fixture(scope="module")
def thesis(dist, tmp_path_factory):
    return s6_line.run("s6_line", str(dist), str(tmp_path_factory.mktemp("s6")), 1e-3, plots=False)


@pytest.fixture(scope="module")
def midmass(dist, tmp_path_factory):
    return s6_line.run("s6_line_midmass", str(dist), str(tmp_path_factory.mktemp("s6m")), 1e-3, plots=False)


def test_fmu_validates(dist):
    assert validate_fmu(str(dist / "FlexCompensation.fmu")) == []


def test_s6_line_thesis_arm_coupling_vanishes(thesis):
    # On the thesis arm (link 3's mass at its tip) A = [D21 D22] P ≡ 0 (measured and quoted in
    # README.md: 8e-15; asserted within 10×).
    assert thesis["compensation"]["max_abs_A"] <= 8e-14
    # Law 6.4.4 at h = 1 ms tracks the line (measured 2.29e-6 m).
    assert thesis["baseline_644"]["max_abs_ex_m"] <= 5e-6


def test_s6_line_compensation_equals_xi_zero(dist, tmp_path):
    """With A ≡ 0 the compensation can do nothing: every recorded output equals the ξ = 0 run with the
    same motor law to 1e-9 (rad, m, N·m)."""
    s6_line.run("s6_line", str(dist), str(tmp_path), 1e-3, plots=False, cases=["compensation", "baseline_645"])
    a = np.genfromtxt(tmp_path / "compensation.csv", delimiter=",", names=True)
    b = np.genfromtxt(tmp_path / "baseline_645.csv", delimiter=",", names=True)
    skip = {"ctrlgamma3"}  # γ is the compensation's own state: integrated in both, used in one
    worst = max(np.abs(a[n] - b[n]).max() for n in a.dtype.names if n not in skip and not n.startswith("ctrlxi_p"))
    assert worst <= 1e-9, worst


def test_s6_line_midmass(midmass):
    c, b645, b644 = midmass["compensation"], midmass["baseline_645"], midmass["baseline_644"]
    assert c["max_abs_A"] >= 0.5
    peak = c["max_abs_torsion_deg"][0]
    # Measured: 9.4 % below ξ = 0 with 6.4.5, 19.9 % below ξ = 0 with 6.4.4.
    assert peak <= (1 - 0.08) * b645["max_abs_torsion_deg"][0]
    assert peak <= (1 - 0.18) * b644["max_abs_torsion_deg"][0]
    assert c["max_abs_ex_m"] <= 1e-3


def test_direct_approach_lowers_the_torsion(midmass):
    assert midmass["direct"]["max_abs_torsion_deg"][0] < midmass["baseline_645"]["max_abs_torsion_deg"][0]
    assert midmass["direct"]["max_abs_ex_m"] <= 1e-3


def other_case(dist, joints, elastic, com, q0, end, controller, record_torsion, stop=6.0):
    """A closed loop of plant, trajectory and FlexCompensation built here (not from a scenario file)."""
    plant = {"solver.rtol": 1e-11, "solver.atol": 1e-13}
    ctrl = dict(controller)
    for i in range(1, joints + 1):
        plant[f"joint[{i}].elastic"] = i in elastic
        plant[f"link[{i}].com"] = com[i - 1]
        plant[f"q_start[{i}]"] = np.radians(q0[i - 1])
        ctrl[f"model.joint[{i}].elastic"] = i in elastic
        ctrl[f"model.link[{i}].com"] = com[i - 1]
    theta = np.cumsum(np.radians(q0))
    start = (float(np.cos(theta).sum()), float(np.sin(theta).sum()))
    traj = {"shape": 1, "duration": 4.0, "line.start[1]": start[0], "line.start[2]": start[1],
            "line.end[1]": end[0], "line.end[2]": end[1]}
    models = [Model("traj", str(dist / "CartesianTrajectory.fmu"), traj), Model("plant", str(dist / "FlexArm.fmu"), plant),
              Model("ctrl", str(dist / "FlexCompensation.fmu"), ctrl)]
    names = {m.name: {v.name for v in __import__("fmpy").read_model_description(m.path).modelVariables} for m in models}
    wiring = [[f"traj.{d}", f"ctrl.{d}"] for d in ("xd", "dxd", "d2xd", "d3xd", "d4xd")]
    wiring += [[f"plant.{s}", f"ctrl.{s}"] for s in ("q", "dq", "qm", "dqm")] + [["ctrl.tau", "plant.tau"]]
    sim = Simulation(models, expand_connections(wiring, names), step=1e-3)
    rec = ["traj.xd[1]", "traj.xd[2]", "plant.tip[1]", "plant.tip[2]"] + [f"plant.{s}[{i}]" for s in ("q", "qm") for i in record_torsion]
    data = sim.run(stop, rec)
    ex = np.hypot(data["traj.xd[1]"] - data["plant.tip[1]"], data["traj.xd[2]"] - data["plant.tip[2]"])
    torsion = max(np.degrees(np.abs(data[f"plant.qm[{i}]"] - data[f"plant.q[{i}]"])).max() for i in record_torsion)
    return ex.max(), torsion


def test_more_redundancy_than_elastic_joints(dist):
    """r > s: N = 4, joints 1–3 rigid, joint 4 elastic, masses at mid-link; the redundancy left over
    goes to the secondary criterion (damped self-motion)."""
    joints4 = dist / "joints4"
    if not (joints4 / "FlexCompensation.fmu").is_file():
        pytest.skip("no 4-joint FMUs in dist/joints4")
    args = dict(joints=4, elastic={4}, com=[0.5] * 4, q0=[60.0, -90.0, 30.0, -60.0], end=(1.0, -1.5), record_torsion=[4])
    ex, torsion = other_case(joints4, controller={"secondary": 2, "secondary.damping": 5.0}, **args)
    ex0, torsion0 = other_case(joints4, controller={"compensation": False, "secondary": 2, "secondary.damping": 5.0}, **args)
    print(f"r > s: max|e_x| {ex:.3e} m, peak torsion {torsion:.3f} deg (xi = 0: {ex0:.3e} m, {torsion0:.3f} deg)")
    assert ex <= 1e-3 and ex0 <= 1e-3


def test_fewer_redundancy_than_elastic_joints(dist):
    """r < s: N = 3 with joints 2 and 3 elastic (link 3's mass mid-link, as S6-line-midmass): least
    squares (6.6.4–6.6.5)."""
    args = dict(joints=3, elastic={2, 3}, com=[1.0, 1.0, 0.5], q0=[60.0, -120.0, 60.0], end=(0.0, -1.0), record_torsion=[2, 3])
    ex, torsion = other_case(dist, controller={}, **args)
    ex0, torsion0 = other_case(dist, controller={"compensation": False}, **args)
    print(f"r < s: max|e_x| {ex:.3e} m, peak torsion {torsion:.3f} deg (xi = 0: {ex0:.3e} m, {torsion0:.3f} deg)")
    assert ex <= 1e-3


def test_undamped_solve_near_a_zero_warns_and_stays_bounded(dist, load):
    """α₀ = 0 (plain pseudo-inverse) on the thesis arm, where A ≡ 0: fmi2Warning and a log line, finite
    bounded torques, never NaN or an error."""
    from ctypes import byref, c_double, c_uint

    ctrl_l = load(dist / "FlexCompensation.fmu")
    fmu = ctrl_l.slave("ctrl")
    fmu.setDebugLogging(True, ["logStatusWarning"])
    fmu.setupExperiment(startTime=0.0)
    fmu.setReal([ctrl_l.vr["alpha0"]], [0.0])
    fmu.enterInitializationMode()
    status = fmu.fmi2ExitInitializationMode(fmu.component)
    assert status == 1, f"exit returned {status}, expected fmi2Warning"
    assert "alpha0 = 0" in ctrl_l.log_text()
    taus = (c_uint * 3)(*[ctrl_l.vr[f"tau[{i}]"] for i in (1, 2, 3)])
    out = (c_double * 3)()
    q2 = ctrl_l.vr["q[2]"]
    for k in range(200):
        fmu.setReal([q2], [np.radians(-120.0) + 1e-3 * np.sin(0.05 * k)])
        assert fmu.fmi2GetReal(fmu.component, taus, 3, out) in (0, 1)
        assert np.all(np.isfinite(out[:])) and np.abs(out[:]).max() < 1e4
        fmu.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
    fmu.terminate()
    fmu.freeInstance()
