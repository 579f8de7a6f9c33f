"""S6-space (examples/scenarios/s6_space.toml, examples/s6_space.py): the chapter-6 law on arm4s6, a
4-joint arm in space with joints 1–3 rigid and joint 4 elastic, through every master: the fmpy
Gauss–Seidel loop of the script, the Rust master (the same numbers to the last digit) and libcosim
from the SSP packages of the arm4s6 build (Jacobi) and fmpy's SSP runner; the spatial
FlexCompensation's FMI-level checks.

The issue's figures (h = 1 ms, compensation case): max |A| ≥ 0.1 along the run, a lower peak torsion
than ξ = 0 with law 6.4.5, max |e_x| ≤ 1e-3 m; both reductions (against 6.4.5 and 6.4.4) are printed.
"""
import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from fmpy.validation import validate_fmu

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples"))

import masters  # noqa: E402
import s6_space  # noqa: E402
from _scenario import load_scenario  # noqa: E402
from conftest import robot_folder  # noqa: E402

SCENARIO = load_scenario("s6_space")
CASES = ["compensation", "baseline_645", "baseline_644"]


@pytest.fixture(scope="module")
def arm4s6(dist):
    return robot_folder(dist, "arm4s6")


@pytest.fixture(scope="module")
def summary(arm4s6, tmp_path_factory):
    out = tmp_path_factory.mktemp("s6_space")
    s6_space.run_scenario(str(arm4s6), str(out), plots=True, csv=True)
    return out, json.loads((out / "summary.json").read_text())


def test_the_arm4s6_build_has_the_spatial_controllers_and_validates(arm4s6):
    for name in ("FlexArm", "CartesianTrajectory", "HybridCartesianJoint", "FlexCompensation"):
        assert validate_fmu(str(arm4s6 / f"{name}.fmu")) == [], name
    assert sorted(p.name for p in (arm4s6 / "ssp").glob("*.ssp")) == sorted(f"s6_space_{case}.ssp" for case in CASES)


def test_the_compensation_lowers_the_peak_torsion_of_the_spatial_arm(summary):
    out, s = summary
    print(json.dumps(s, indent=1))
    compensation = s["compensation"]
    peak = {case: s6_space.peak_torsion_deg(s[case]) for case in CASES}
    reductions = s6_space.reductions(s)
    print(f"peak torsion [deg]: {peak}; lower by {100 * reductions['vs_645']:.1f} % against xi = 0 + 6.4.5, "
          f"by {100 * reductions['vs_644']:.1f} % against xi = 0 + 6.4.4")
    # The figures.
    assert compensation["max_abs_A"] >= 0.1, "the self-motion has no authority over the torsion"
    assert peak["compensation"] < peak["baseline_645"]
    assert compensation["max_abs_ex_m"] <= 1e-3
    # Only joint 4 is elastic; the baselines track as well (ξ = 0 changes the null space only).
    assert all(len(s[case]["max_abs_torsion_deg"]) == 1 for case in CASES)
    assert peak["compensation"] < peak["baseline_644"]
    for case in CASES:
        assert s[case]["max_abs_ex_m"] <= 1e-3, case
        for name in (f"{case}.png", f"{case}.csv"):
            assert (out / name).stat().st_size > 1000, name


@pytest.mark.parametrize("case", CASES)
def test_the_rust_master_equals_the_fmpy_loop_to_the_last_digit(arm4s6, summary, tmp_path, case):
    out, _ = summary
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "flexarm-master"], cwd=ROOT, check=True)
    csv = tmp_path / "rust.csv"
    run = subprocess.run([str(ROOT / "target" / "release" / "s5_master"), str(ROOT / "examples" / "scenarios" / "s6_space.toml"),
                          case, "--dist", str(arm4s6), "--csv", str(csv)], cwd=ROOT, check=True, capture_output=True, text=True)
    print(run.stdout)
    assert csv.read_text() == (out / f"{case}.csv").read_text()


def libcosim_figures(run):
    """max |e_x| and the peak torsion of joint 4 (deg) of a libcosim run."""
    torsion = np.degrees(np.abs(run["values"]["plant.qm[4]"] - run["values"]["plant.q[4]"])).max()
    return float(np.linalg.norm(run["xd"] - run["tip"], axis=1).max()), float(torsion)


def test_libcosim_from_the_ssp_agrees_with_the_gauss_seidel_loop(arm4s6, summary):
    """libcosim feeds every input one step late (the packages carry [jacobi]'s
    input_delay_steps = 1): the same figures within a few per cent, the same conclusion."""
    _, s = summary
    figures = {}
    for case in CASES:
        run = masters.run_libcosim(str(arm4s6 / "ssp" / f"s6_space_{case}.ssp"), SCENARIO["step"], SCENARIO["stop_time"],
                                   record=masters.RECORD_3D + ("plant.q[4]", "plant.qm[4]"))
        assert len(run["time"]) == round(SCENARIO["stop_time"] / SCENARIO["step"])
        figures[case] = libcosim_figures(run)
        gs = (s[case]["max_abs_ex_m"], s6_space.peak_torsion_deg(s[case]))
        print(f"libcosim S6-space {case}: max |e_x| = {figures[case][0]:.6e} m (Gauss-Seidel {gs[0]:.6e}), "
              f"peak torsion {figures[case][1]:.6f} deg (Gauss-Seidel {gs[1]:.6f})")
        assert figures[case][0] <= 2 * gs[0], case
        assert abs(figures[case][1] - gs[1]) <= 0.05 * gs[1], case
    assert figures["compensation"][1] < figures["baseline_645"][1]


def test_the_spatial_controller_names_a_non_finite_input_and_a_bad_model_parameter(arm4s6, load):
    """fmuCheck-style misuse of the spatial FlexCompensation, as the planar units refuse it: a NaN
    input is an fmi2Error naming the input; a model parameter the robot description cannot have
    (a negative link mass, an elastic joint without stiffness) is one naming `model.…`."""
    from fmpy.fmi1 import FMICallException

    fmu = load(arm4s6 / "FlexCompensation.fmu")
    q0 = [0.0, 0.5235987755982988, 2.0943951023931953, -1.0471975511965976]

    def started(values, pose=True):
        slave = fmu.slave()
        slave.setupExperiment(startTime=0.0)
        if pose:
            slave.setReal([fmu.vr[f"q[{i}]"] for i in range(1, 5)] + [fmu.vr[f"qm[{i}]"] for i in range(1, 5)], q0 + q0)
        for name, value in values.items():
            if isinstance(value, bool):
                slave.setBoolean([fmu.vr[name]], [value])
            else:
                slave.setReal([fmu.vr[name]], [value])
        slave.enterInitializationMode()
        return slave

    def error_naming(needle):
        """An fmi2Error (status 3) was logged with a message naming `needle`."""
        return any(status == 3 and needle in message for status, _, message in fmu.messages)

    # At the scenario's start pose it initializes and outputs a torque.
    slave = started({})
    slave.exitInitializationMode()
    assert all(np.isfinite(slave.getReal([fmu.vr[f"tau[{i}]"] for i in range(1, 5)])))
    slave.setReal([fmu.vr["dq[2]"]], [float("nan")])
    with pytest.raises(FMICallException):
        slave.getReal([fmu.vr["tau[1]"]])
    print(fmu.log_text())
    assert error_naming("dq[2]"), fmu.messages
    slave.freeInstance()

    for values, needle in [({"qm[3]": float("nan")}, "qm[3]"),
                           ({"model.link[2].mass": -1.0}, "model.link[2].mass"),
                           ({"model.joint[4].stiffness": 0.0}, "model.joint[4].stiffness"),
                           ({"model.joint[4].axis[1]": 0.0, "model.joint[4].axis[2]": 0.0, "model.joint[4].axis[3]": 0.0}, "model.joint[4]")]:
        fmu.messages.clear()
        slave = started(values)
        with pytest.raises(FMICallException):
            slave.exitInitializationMode()
        print(fmu.log_text())
        assert error_naming(needle), (needle, fmu.messages)
        slave.freeInstance()


def test_fmpys_ssp_runner_runs_the_compensation_package(arm4s6, summary):
    """fmpy's SSP runner runs the package to the end (S5-space's arm7 package ends in a clean
    fmi2Discard there: test_s5_space.py), with max |e_x| within twice the Gauss–Seidel figure."""
    _, s = summary
    run = masters.run_fmpy_ssp(str(arm4s6 / "ssp" / "s6_space_compensation.ssp"), SCENARIO["step"], SCENARIO["stop_time"])
    assert len(run["time"]) == round(SCENARIO["stop_time"] / SCENARIO["step"])
    error = masters.max_tip_error(run)
    print(f"fmpy SSP runner S6-space compensation: max |e_x| = {error:.6e} m, Gauss-Seidel {s['compensation']['max_abs_ex_m']:.6e} m")
    assert error <= 2 * s["compensation"]["max_abs_ex_m"]
