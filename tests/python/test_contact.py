"""The workpiece surface of FlexArm: Hunt–Crossley contact inside the integration, with located
onset and separation events."""
import numpy as np
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

G = 9.81


def independent_energy(result, n=3, mass=10.0, rotor=1.0, k=1e5, floor=-1.5):
    """Energy of the rigid thesis arm from its outputs, written here from scratch: point masses at
    the link ends, rotor inertia on each rigid joint, gravity along −y and the surface spring."""
    q = np.column_stack([result[f"q[{i}]"] for i in range(1, n + 1)])
    dq = np.column_stack([result[f"dq[{i}]"] for i in range(1, n + 1)])
    theta, omega = np.cumsum(q, axis=1), np.cumsum(dq, axis=1)
    x = np.cumsum(np.cos(theta), axis=1)
    y = np.cumsum(np.sin(theta), axis=1)
    vx = np.cumsum(-np.sin(theta) * omega, axis=1)
    vy = np.cumsum(np.cos(theta) * omega, axis=1)
    kinetic = 0.5 * mass * (vx ** 2 + vy ** 2).sum(axis=1) + 0.5 * rotor * (dq ** 2).sum(axis=1)
    potential = mass * G * y.sum(axis=1)
    depth = np.maximum(floor - y[:, -1], 0.0)
    return kinetic + potential + 0.5 * k * depth ** 2, y[:, -1], x[:, -1]


def drop(dist, damping=0.0, stiffness=1e5, stop=2.0, step=1e-3):
    start = {"surface.enabled": True, "surface.point[2]": -1.5, "surface.stiffness": stiffness,
             "surface.damping": damping, "gravity[2]": -G, "q_start[1]": np.radians(-10.0),
             "q_start[2]": np.radians(-20.0), "q_start[3]": np.radians(-20.0),
             "solver.rtol": 1e-12, "solver.atol": 1e-14}
    for i in (1, 2, 3):
        start[f"joint[{i}].elastic"] = False
    outputs = [f"{s}[{i}]" for s in ("q", "dq") for i in (1, 2, 3)] + ["energy", "contact_force[2]", "penetration", "in_contact"]
    return simulate_fmu(str(dist / "FlexArm.fmu"), stop_time=stop, output_interval=step, step_size=step,
                        start_values=start, output=outputs)


def test_plant_with_surface_validates(dist):
    assert validate_fmu(str(dist / "FlexArm.fmu")) == []


def test_elastic_bounces_conserve_energy(dist):
    r = drop(dist)
    energy, tip_y, _ = independent_energy(r)
    contact = r["in_contact"].astype(bool)
    onsets = np.flatnonzero(~contact[:-1] & contact[1:])
    separations = np.flatnonzero(contact[:-1] & ~contact[1:])
    assert len(onsets) >= 2 and len(separations) >= 2, "the arm must bounce at least twice"
    # The independent energy agrees with the FMU's own output…
    np.testing.assert_allclose(energy, r["energy"], rtol=0, atol=1e-7 * abs(energy[0]))
    # …and stays constant across each bounce (c = 0: the surface stores and returns energy).
    # Issue 8 asks for 1e-6 relative; measured 1.4e-11 at rtol 1e-12, asserted within 10×.
    before = energy[onsets[0]]
    for k in separations:
        assert abs(energy[k + 1] - before) <= 1.5e-10 * abs(before), (energy[k + 1], before)
    # The surface only pushes.
    assert r["contact_force[2]"].min() >= 0.0
    assert np.all(r["contact_force[2]"][~contact] == 0.0)


def test_damped_contact_dissipates_and_force_never_pulls(dist):
    r = drop(dist, damping=0.5)
    energy, _, _ = independent_energy(r)
    contact = r["in_contact"].astype(bool)
    first = np.flatnonzero(contact)[0]
    assert energy[-1] < energy[first] - 1.0
    assert r["contact_force[2]"].min() >= 0.0


def test_stiff_surface_works(dist):
    """k = 1e8 N/m: the tip barely enters, the step is taken, and the energy still holds."""
    r = drop(dist, stiffness=1e8, stop=1.0)
    energy, _, _ = independent_energy(r, k=1e8)
    assert r["in_contact"].any()
    assert r["penetration"].max() < 1e-3
    assert np.all(np.isfinite(energy))
    assert abs(energy[-1] - energy[0]) <= 1e-10 * abs(energy[0])
