"""Chapter 4 through fmpy: ImpactImpedance validates and meets the S4-impact figures of issue 8 (contact
angle, first-impact peak force against v_n·sqrt(k·L), the ρ baselines, step independence) and passes the
singular augmented Jacobian near (1, 0) without NaN."""
import pathlib
import sys

import numpy as np
import pytest
from fmpy.validation import validate_fmu

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples"
sys.path.insert(0, str(EXAMPLES))

import s4_impact  # noqa: E402


@pytest.fixture(scope="module")
def at_1ms(dist, tmp_path_factory):
    return s4_impact.run(str(dist), str(tmp_path_factory.mktemp("s4")), 1e-3, plots=False, csv=False)


@pytest.fixture(scope="module")
def at_01ms(dist, tmp_path_factory):
    cases = ["rho1_k1e5", "rho1_k1e6", "rho5_scaled_k1e6", "rho10_scaled_k1e6"]
    return s4_impact.run(str(dist), str(tmp_path_factory.mktemp("s4fine")), 1e-4, cases=cases, plots=False, csv=False)


def test_fmu_validates(dist):
    assert validate_fmu(str(dist / "ImpactImpedance.fmu")) == []


@pytest.mark.parametrize("k", ["k1e5", "k1e6"])
def test_simplified_law_meets_the_floor_flat_with_the_predicted_force(at_1ms, k):
    m = at_1ms[f"rho1_{k}"]
    assert abs(m["contact_angle_deg"]) <= 2.0
    # Measured 1.2 % (k = 1e5) and 1.9 % (k = 1e6) from v_n·sqrt(k·L).
    assert abs(m["peak_force_N"] / m["impact_estimate_N"] - 1) <= 0.05, m


def test_scaled_impedance_baselines_hit_harder(at_1ms, at_01ms):
    for rho in (5, 10):
        ratio = at_1ms[f"rho{rho}_scaled_k1e5"]["peak_force_N"] / at_1ms["rho1_k1e5"]["peak_force_N"]
        assert ratio >= 2.0, (rho, ratio)
    # k = 1e6: the contact lasts about 10-30 ms, a few dozen samples of the controller's force feedback
    # at h = 1 ms, which then realizes less of the apparent inertia ρ·W⁻¹ (ρ = 5: 1.88× at 1 ms, see the
    # closing note); at h = 0.1 ms the ratio approaches its continuous value sqrt(ρ).
    for rho in (5, 10):
        ratio = at_01ms[f"rho{rho}_scaled_k1e6"]["peak_force_N"] / at_01ms["rho1_k1e6"]["peak_force_N"]
        assert ratio >= 2.0, (rho, ratio)
    assert at_1ms["rho10_scaled_k1e6"]["peak_force_N"] >= 2.0 * at_1ms["rho1_k1e6"]["peak_force_N"]


@pytest.mark.parametrize("k", ["k1e5", "k1e6"])
def test_peak_force_does_not_depend_on_the_step(at_1ms, at_01ms, k):
    coarse, fine = at_1ms[f"rho1_{k}"]["peak_force_N"], at_01ms[f"rho1_{k}"]["peak_force_N"]
    assert abs(coarse / fine - 1) < 0.01, (coarse, fine)


def test_passes_the_singular_augmented_jacobian(dist, tmp_path):
    """Extended to 4 s the circle passes the singular J_a near (1, 0): damped inverse, no NaN."""
    s4_impact.run(str(dist), str(tmp_path), 1e-3, t_end=4.0, cases=["rho1_k1e5"], plots=False)
    d = np.genfromtxt(tmp_path / "rho1_k1e5.csv", delimiter=",", names=True)
    assert np.all(np.isfinite(d.view((float, len(d.dtype.names)))))
    damped = d["ctrldamping"] > 0
    assert damped.any(), "the damped inverse never engaged"
    near = d[damped]
    assert np.all(np.hypot(near["planttip1"] - 1.0, near["planttip2"]) < 0.2), "damped away from (1, 0)"
