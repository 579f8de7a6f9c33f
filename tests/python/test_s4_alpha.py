"""S4 offline (examples/s4_alpha.py, thesis figure 4.3): over the self-motion of the rigid thesis arm
touching the floor at (2, 0), the normalized impulsive force L = 1/(nᵀ J D⁻¹ Jᵀ n) is smallest with
link 3 parallel to the floor (α = 0), where it is the tip mass, 10 kg; L(15°) ∈ [10.3, 10.5] kg."""
import math
import pathlib
import sys

import numpy as np

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples"
sys.path.insert(0, str(EXAMPLES))

import s4_alpha  # noqa: E402


def test_every_configuration_touches_the_contact_point():
    for elbow in (-1, 1):
        for alpha in np.radians([-60.0, -10.0, 0.0, 10.0, 15.0, 60.0]):
            q = s4_alpha.configuration(alpha, elbow)
            np.testing.assert_allclose(s4_alpha.tip(q), [2.0, 0.0], atol=1e-12)
            # Link 3 makes the requested angle with the floor, joint 3 above it for α > 0.
            theta3 = float(np.sum(q))
            assert math.isclose(math.asin(-math.sin(theta3)), alpha, abs_tol=1e-12)


def test_minimum_at_alpha_zero_is_the_tip_mass():
    analysis = s4_alpha.analyse(points=2001)
    for name in ("elbow_up", "elbow_down"):
        s = analysis["summary"][name]
        assert abs(s["alpha_min_deg"]) < 0.05, s
        assert math.isclose(s["L_min_kg"], 10.0, rel_tol=1e-9), s
        assert 10.3 <= s["L_15deg_kg"] <= 10.5, s
        assert 10.1 <= s["L_10deg_kg"] <= 10.2, s
        # Nowhere on the self-motion is it smaller than the tip mass.
        assert np.nanmin(analysis["curves"][name]) >= 10.0 - 1e-9


def test_tip_mass_alone_at_alpha_zero_for_other_masses(monkeypatch):
    # With link 3 parallel to the floor only the tip mass takes a normal impulse, whatever the others weigh.
    monkeypatch.setattr(s4_alpha, "MASSES", np.array([3.0, 25.0, 7.5]))
    for elbow in (-1, 1):
        assert math.isclose(s4_alpha.at(0.0, elbow), 7.5, rel_tol=1e-12)
        assert s4_alpha.at(15.0, elbow) > 7.5
