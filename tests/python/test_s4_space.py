"""S4-space (examples/scenarios/s4_space.toml, examples/s4_space.py): the chapter-4 law on panda_like, a rigid
7-joint arm of the Panda's proportions, striking a horizontal table at 0.5 m/s, through every master: the fmpy
Gauss–Seidel loop of the script, the Rust master (the same numbers to the last digit), libcosim from the SSP
package of the panda_like build. Acceptance (issue 18): ρ = 1 meets v_n·sqrt(k·L) within 5 % with L at contact at
most L at the start; ρ = 5 and 10 with K and B scaled hit at least 2× harder.

Every case runs here, but only to 0.85 s (the first impact ends by 0.77 s), to keep the file under a minute (the
law costs ~0.3 ms per command on 7 joints, and the k = 1e6 cases take 10 000 steps of 0.1 ms); the full table to
the scenario's stop time is `python examples/s4_space.py`.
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
import s4_space  # noqa: E402
from _scenario import load_scenario  # noqa: E402
from conftest import robot_folder  # noqa: E402

SCENARIO = load_scenario("s4_space")
K1E5 = ["rho1_k1e5", "rho5_k1e5", "rho5_scaled_k1e5", "rho10_k1e5", "rho10_scaled_k1e5"]
K1E6 = ["rho1_k1e6", "rho5_k1e6", "rho5_scaled_k1e6", "rho10_k1e6", "rho10_scaled_k1e6"]
T_END = 0.85


@pytest.fixture(scope="module")
def panda_like(dist):
    return robot_folder(dist, "panda_like")


@pytest.fixture(scope="module")
def summary(panda_like, tmp_path_factory):
    out = tmp_path_factory.mktemp("s4_space")
    s4_space.run(str(panda_like), str(out), cases=K1E5 + K1E6, t_end=T_END, plots=False, csv=True)
    s4_space.run(str(panda_like), str(out / "plot"), cases=["rho1_k1e5"], t_end=T_END, plots=True, csv=False)
    return out, json.loads((out / "summary.json").read_text())


def test_the_build_has_the_impact_controller_and_validates(panda_like):
    for name in ("FlexArm", "CartesianTrajectory", "HybridCartesianJoint", "ImpactImpedance"):
        assert validate_fmu(str(panda_like / f"{name}.fmu")) == [], name
    assert (panda_like / "ssp" / "s4_space_rho1_k1e5.ssp").is_file()


@pytest.mark.parametrize("k", ["k1e5", "k1e6"])
def test_the_simplified_law_meets_the_table_with_the_predicted_force(summary, k):
    out, s = summary
    m = s[f"rho1_{k}"]
    print(json.dumps(m, indent=1))
    # The tip meets the table 5 ms after the reference (at its peak speed 0.5 m/s), at 0.508 m/s.
    assert abs(m["approach_speed_mps"] - 0.5) <= 0.03 * 0.5, m
    assert abs(m["peak_over_estimate"] - 1) <= 0.05, m
    assert m["L_at_contact_kg"] <= m["L_at_start_kg"], m
    assert (out / "plot" / "rho1_k1e5.png").stat().st_size > 10000


@pytest.mark.parametrize("k", ["k1e5", "k1e6"])
def test_the_scaled_impedance_baselines_hit_at_least_twice_as_hard(summary, k):
    _, s = summary
    for rho in (5, 10):
        ratio = s[f"rho{rho}_scaled_{k}"]["peak_force_N"] / s[f"rho1_{k}"]["peak_force_N"]
        print(f"{k} rho = {rho}, K and B scaled: {ratio:.2f}x the simplified law's peak")
        assert ratio >= 2.0, (rho, ratio)


@pytest.mark.parametrize("case", ["rho1_k1e5", "rho10_scaled_k1e6"])
def test_the_rust_master_equals_the_fmpy_loop_to_the_last_digit(panda_like, summary, tmp_path, case):
    out, _ = summary
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "flexarm-master"], cwd=ROOT, check=True)
    csv = tmp_path / "rust.csv"
    step = s4_space.step_of(case)
    subprocess.run([str(ROOT / "target" / "release" / "s5_master"), str(ROOT / "examples" / "scenarios" / "s4_space.toml"),
                    case, "--dist", str(panda_like), "--step", repr(step), "--csv", str(csv)], cwd=ROOT, check=True, capture_output=True)
    rust = csv.read_text().splitlines()
    fmpy = (out / f"{case}.csv").read_text().splitlines()
    # The Rust master runs to the scenario's stop time, the fmpy loop here to T_END.
    assert rust[:len(fmpy)] == fmpy


def test_libcosim_from_the_ssp_strikes_as_the_gauss_seidel_loop(panda_like, summary):
    """libcosim (Jacobi, the [jacobi] input_delay_steps = 1 of the package) from s4_space_rho1_k1e5.ssp."""
    _, s = summary
    record = masters.RECORD_3D + ("plant.peak_contact_force", "plant.penetration", "plant.tip_velocity[3]", "ctrl.L")
    run = masters.run_libcosim(str(panda_like / "ssp" / "s4_space_rho1_k1e5.ssp"), SCENARIO["step"], SCENARIO["stop_time"], record=record)
    v = run["values"]
    assert run["xd"].shape[1] == 3 and len(run["time"]) == round(SCENARIO["stop_time"] / SCENARIO["step"])
    inside = v["plant.penetration"] > 0
    first = int(np.argmax(inside))
    leaves = np.flatnonzero(inside[first:-1] & ~inside[first + 1:])
    end = first + int(leaves[0]) + 1 if len(leaves) else len(inside)
    peak = v["plant.peak_contact_force"][first:end + 1].max()
    speed, mass = -v["plant.tip_velocity[3]"][first - 1], v["ctrl.L"][first - 1]
    estimate = speed * np.sqrt(1e5 * mass)
    gs = s["rho1_k1e5"]
    print(f"libcosim S4-space rho1_k1e5: peak {peak:.2f} N, v_n sqrt(kL) {estimate:.2f} N; Gauss-Seidel {gs['peak_force_N']:.2f} N")
    assert abs(peak / estimate - 1) <= 0.05
    assert abs(peak / gs["peak_force_N"] - 1) <= 0.05
