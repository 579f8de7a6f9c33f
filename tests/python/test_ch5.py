"""Chapter 5 through fmpy: CartesianTrajectory and HybridCartesianJoint validate; their jets agree
with central differences (error ∝ δ²); the motor error obeys ë_m + K_vm ė_m + K_pm e_m = 0 in the
continuous limit; and the S5-line / S5-ellipse figures of the issue."""
import math
import pathlib
import sys

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples"
sys.path.insert(0, str(EXAMPLES))

import s5_ellipse  # noqa: E402
import s5_line  # noqa: E402
from _scenario import Model, Simulation  # noqa: E402


@pytest.mark.parametrize("name", ["CartesianTrajectory", "HybridCartesianJoint"])
def test_fmu_validates(dist, name):
    path = dist / f"{name}.fmu"
    assert path.is_file(), f"{path} missing"
    assert validate_fmu(str(path)) == []


def test_torque_declares_direct_feedthrough(dist):
    from fmpy import read_model_description

    md = read_model_description(str(dist / "HybridCartesianJoint.fmu"))
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    outputs = {u.variable.name: u for u in md.outputs}
    tau = outputs["tau[1]"]
    assert {d.name for d in tau.dependencies} == inputs
    assert outputs["q_ld[1]"].dependencies == []


def _fd_errors(t, values, rates, deltas_in_steps, where):
    """max |central difference of values − rates| near the sample indices `where`, per δ."""
    out = []
    for m in deltas_in_steps:
        dt = t[m] - t[0]
        idx = np.asarray(where)
        fd = (values[idx + m] - values[idx - m]) / (2 * dt)
        out.append(np.abs(fd - rates[idx]).max())
    return out


@pytest.mark.parametrize("shape", [1, 2, 3])
def test_trajectory_jets_match_central_differences(dist, shape):
    h = 1e-4
    start = {"shape": shape, "duration": 10.0 if shape == 2 else 4.0}
    result = simulate_fmu(str(dist / "CartesianTrajectory.fmu"), stop_time=4.0, step_size=h, output_interval=h,
                          start_values=start, output=[f"{d}[{k}]" for d in s5_line.DERIVS for k in (1, 2)])
    t = result["time"]
    where = [int(0.35 / h), int(1.7 / h), int(3.1 / h)]
    for d in range(4):
        for k in (1, 2):
            e = _fd_errors(t, result[f"{s5_line.DERIVS[d]}[{k}]"], result[f"{s5_line.DERIVS[d + 1]}[{k}]"], [20, 10], where)
            scale = 1 + np.abs(result[f"{s5_line.DERIVS[d + 1]}[{k}]"]).max()
            assert e[1] < 1e-4 * scale, (d, k, e)
            if e[0] > 1e-8 * scale:
                assert 3.5 < e[0] / e[1] < 4.5, (d, k, e)


def _ch5_run(dist, trajectory, controller, t_end, h, plant=None, extra=()):
    sim, n = s5_line.ch5_simulation(str(dist), trajectory, controller, h, plant=plant)
    rec = s5_line.record_list(n) + [f"ctrl.{s}[{i}]" for s in ("dq_md", "d2q_md") for i in range(1, n + 1)]
    rec += [f"plant.dqm[{i}]" for i in range(1, n + 1)] + list(extra)
    return sim.run(t_end, rec, progress=False), n


def test_controller_jets_match_central_differences(dist):
    # Along a closed-loop run: d/dt q_md = dq_md and d/dt dq_md = d2q_md, to O(δ²).
    h = 1e-4
    traj = s5_ellipse.ELLIPSE_TRAJECTORY
    data, n = _ch5_run(dist, traj, s5_ellipse.ELLIPSE_CONTROLLERS["hybrid"], 2.0, h)
    t = data["time"]
    where = [int(0.6 / h), int(1.3 / h), int(1.8 / h)]
    for i in range(1, n + 1):
        for a, b in (("q_md", "dq_md"), ("dq_md", "d2q_md")):
            e = _fd_errors(t, data[f"ctrl.{a}[{i}]"], data[f"ctrl.{b}[{i}]"], [40, 20], where)
            scale = np.abs(data[f"ctrl.{b}[{i}]"]).max()
            assert e[1] < 1e-4 * scale, (a, i, e)
            assert 3.3 < e[0] / e[1] < 4.7, (a, i, e)


def test_motor_error_obeys_its_second_order_dynamics(dist):
    # Motors start off their desired values; e_m = q_md − q_m should follow
    # ë + K_vm ė + K_pm e = 0 (ω_n = 10, ζ = 0.5). The zero-order hold of τ adds O(h): check that
    # the deviation from the analytic solution is small and halves with h.
    q0 = np.radians([60.0, -120.0, 60.0])
    offset = np.array([0.01, -0.02, 0.015])
    plant = {"qm_start_relaxed": False, **{f"qm_start[{i + 1}]": q0[i] + offset[i] for i in range(3)}}
    deviations = []
    for h in (2e-4, 1e-4):
        data, n = _ch5_run(dist, s5_line.LINE_TRAJECTORY, s5_line.LINE_CONTROLLERS["hybrid"], 1.5, h, plant=plant)
        t = data["time"]
        worst = 0.0
        for i in range(1, n + 1):
            e = data[f"ctrl.q_md[{i}]"] - data[f"plant.qm[{i}]"]
            de0 = data[f"ctrl.dq_md[{i}]"][0] - data[f"plant.dqm[{i}]"][0]
            wn, zeta = 10.0, 0.5
            wd = wn * math.sqrt(1 - zeta ** 2)
            b = (de0 + e[0] * zeta * wn) / wd
            analytic = (e[0] * np.cos(wd * t) + b * np.sin(wd * t)) * np.exp(-zeta * wn * t)
            worst = max(worst, np.abs(e - analytic).max() / np.abs(e).max())
        deviations.append(worst)
    assert deviations[1] < 2e-3, deviations
    assert 1.6 < deviations[0] / deviations[1] < 2.4, deviations


@pytest.fixture(scope="module")
def line_summaries(dist, tmp_path_factory):
    out = {}
    for h in (5e-3, 1e-3):
        d = tmp_path_factory.mktemp(f"s5_line_{h:g}")
        out[h] = s5_line.run_scenario(s5_line.SCENARIO, str(dist), str(d), h, plots=(h == 1e-3), progress=False)
    d = tmp_path_factory.mktemp("s5_line_0.1ms")
    out[1e-4] = s5_line.run_scenario(s5_line.SCENARIO, str(dist), str(d), 1e-4, cases=["hybrid"], plots=False, csv=False,
                                     progress=False)
    return out


def test_s5_line_hybrid_1ms(line_summaries):
    m = line_summaries[1e-3]["hybrid"]
    assert m["max_abs_ex_m"] <= 5e-6, m
    assert m["final_abs_ex_m"] <= 1e-8, m
    assert set(line_summaries[1e-3]) == {"hybrid", "naive"}
    for key in ("max_abs_ex_m", "final_abs_ex_m", "max_abs_link_err_rad", "final_abs_link_err_rad", "max_abs_motor_err_rad",
                "max_abs_tau_Nm", "max_abs_torsion_deg"):
        assert key in m


def test_s5_line_hybrid_5ms(line_summaries):
    assert line_summaries[5e-3]["hybrid"]["max_abs_ex_m"] <= 2e-5


def test_s5_line_error_proportional_to_h(line_summaries):
    e = [line_summaries[h]["hybrid"]["max_abs_ex_m"] for h in (5e-3, 1e-3, 1e-4)]
    assert e[2] < e[1] < e[0]
    assert 7.0 < e[1] / e[2] < 13.0, e   # h ratio 10
    assert 3.5 < e[0] / e[1] < 6.5, e    # h ratio 5


def test_s5_ellipse(dist, tmp_path):
    s = s5_line.run_scenario(s5_ellipse.SCENARIO, str(dist), str(tmp_path), 1e-3, plots=True, progress=False)
    assert s["hybrid"]["final_abs_link_err_rad"] <= 1e-6, s["hybrid"]
    assert s["naive"]["final_abs_link_err_rad"] >= 0.1, s["naive"]
    for case in ("hybrid", "naive"):
        assert s[case]["max_abs_ex_m"] <= 1e-4, s[case]
    assert (tmp_path / "summary.json").is_file()
    assert (tmp_path / "hybrid_path.png").is_file()


def test_seven_joint_closed_loop_tracks(dist):
    """The arm-size-dependent FMUs built with --joints 7 close the loop: a 0.58 m line from the
    7-joint arm's start tip, hybrid law with the joint-range criterion."""
    q = np.radians([60, -120, 60, -120, 60, -120, 60])  # the plant's default start for 7 joints
    theta = np.cumsum(q)
    tip = np.array([np.cos(theta).sum(), np.sin(theta).sum()])
    trajectory = {"shape": 1, "timing_law": 1, "duration": 4.0, "line.start[1]": tip[0], "line.start[2]": tip[1],
                  "line.end[1]": tip[0] - 0.5, "line.end[2]": tip[1] + 0.3}
    sim, n = s5_line.ch5_simulation(str(dist / "joints7"), trajectory, {"mode": 1, "criterion": 2, "lambda": 0.2}, 1e-3)
    assert n == 7
    m = s5_line.metrics(sim.run(5.0, s5_line.record_list(n)), n)
    print(m)
    assert m["max_abs_ex_m"] <= 1e-4
    assert m["final_abs_ex_m"] <= 1e-6
    assert m["final_abs_link_err_rad"] <= 1e-5
