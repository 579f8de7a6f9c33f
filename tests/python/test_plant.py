"""FlexArm plant FMU through fmpy: validation, default experiment, error handling, FMU state,
and agreement with an independent Euler–Lagrange integration in SciPy."""
import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp


def all_fmus(dist):
    fmus = sorted(dist.glob("*.fmu")) + sorted((dist / "joints7").glob("*.fmu"))
    assert any(p.name == "FlexArm.fmu" for p in fmus), f"no FlexArm.fmu in {dist}"
    return fmus


def test_every_fmu_validates(dist):
    for path in all_fmus(dist):
        problems = validate_fmu(str(path))
        assert problems == [], f"{path.name}: {problems}"


@pytest.mark.parametrize("subdir", ["", "joints7"])
def test_default_experiment_runs_with_call_logger(dist, subdir):
    calls = []
    path = dist / subdir / "FlexArm.fmu"
    result = simulate_fmu(str(path), fmi_call_logger=calls.append)
    assert len(result) > 10
    assert any(c.startswith("fmi2DoStep") for c in calls)
    assert any(c.startswith("fmi2ExitInitializationMode") for c in calls)
    # No call may report anything but OK.
    assert not [c for c in calls if c.rstrip().endswith(("-> 3", "-> 4", "-> fmi2Error", "-> fmi2Fatal"))]
    assert np.all(np.isfinite(result["q[1]"]))


def start(fmu, loaded, values: dict):
    for name, value in values.items():
        if isinstance(value, bool):
            fmu.setBoolean([loaded.vr[name]], [value])
        else:
            fmu.setReal([loaded.vr[name]], [float(value)])


def real(fmu, loaded, *names):
    return np.array(fmu.getReal([loaded.vr[n] for n in names]))


@pytest.mark.parametrize(
    "name,value",
    [("link[2].length", -1.0), ("link[1].mass", 0.0), ("motor[3].inertia", -0.5), ("joint[2].stiffness", -3.0),
     ("joint[1].viscous", -1.0), ("link[3].inertia", -1.0), ("joint[2].coulomb", -2.0)],
)
def test_invalid_parameter_is_refused_naming_it(dist, load, name, value):
    loaded = load(dist / "FlexArm.fmu")
    fmu = loaded.slave()
    fmu.setupExperiment(startTime=0.0)
    start(fmu, loaded, {name: value})
    fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        fmu.exitInitializationMode()
    assert name in loaded.log_text(), loaded.messages
    fmu.freeInstance()


def test_nan_input_is_an_error_and_keeps_last_good_state(dist, load):
    loaded = load(dist / "FlexArm.fmu")
    fmu = loaded.slave()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    tau = [loaded.vr[f"tau[{i}]"] for i in (1, 2, 3)]
    fmu.setReal(tau, [1.0, -0.5, 0.2])
    t, h = 0.0, 1e-3
    for _ in range(10):
        fmu.doStep(t, h)
        t += h
    good = real(fmu, loaded, "q[1]", "q[2]", "q[3]", "qm[1]", "dq[2]")
    fmu.setReal([tau[1]], [math.nan])
    with pytest.raises(FMICallException):
        fmu.doStep(t, h)
    assert "tau[2]" in loaded.log_text()
    after = real(fmu, loaded, "q[1]", "q[2]", "q[3]", "qm[1]", "dq[2]")
    assert np.array_equal(good, after)
    fmu.freeInstance()


def run(fmu, loaded, t, steps, h=1e-3):
    out = []
    for _ in range(steps):
        fmu.doStep(t, h)
        t += h
        out.append(real(fmu, loaded, "q[1]", "q[2]", "q[3]", "qm[1]", "qm[2]", "qm[3]", "dq[1]", "dqm[3]"))
    return t, np.array(out)


def test_serialized_state_restores_bit_for_bit(dist, load):
    loaded = load(dist / "FlexArm.fmu")
    fmu = loaded.slave()
    fmu.setupExperiment(startTime=0.0)
    start(fmu, loaded, {"dq_start[1]": 0.3, "dq_start[3]": -0.4})
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.setReal([loaded.vr["tau[1]"], loaded.vr["tau[3]"]], [2.0, -1.0])
    t, _ = run(fmu, loaded, 0.0, 100)
    state = fmu.getFMUstate()
    blob = fmu.serializeFMUstate(state)
    fmu.freeFMUstate(state)
    t_saved = t
    _, original = run(fmu, loaded, t, 200)

    # A second, fresh instance continues from the serialized bytes.
    other = loaded.slave("restored")
    other.setupExperiment(startTime=0.0)
    other.enterInitializationMode()
    other.exitInitializationMode()
    restored_state = other.deSerializeFMUstate(blob)
    other.setFMUstate(restored_state)
    other.freeFMUstate(restored_state)
    _, restored = run(other, loaded, t_saved, 200)
    assert np.array_equal(original, restored)
    fmu.freeInstance()
    other.freeInstance()


# ---- independent reference: Euler–Lagrange of the rigid point-mass arm, in NumPy -----------

def _inertia(q, lengths, masses, rotor):
    """D(q) = Σ m_i J_iᵀ J_i + diag(rotor), J_i of the point mass at the end of link i.
    Written for complex q so that ∂D/∂q comes from the complex step."""
    theta = np.cumsum(q)
    n = len(q)
    d = np.zeros((n, n), dtype=complex)
    for i in range(n):
        jac = np.zeros((2, n), dtype=complex)
        for k in range(i + 1):
            for j in range(k, i + 1):
                jac[0, k] -= lengths[j] * np.sin(theta[j])
                jac[1, k] += lengths[j] * np.cos(theta[j])
        d += masses[i] * jac.T @ jac
    return d + np.diag(rotor)


def _rigid_rhs(lengths, masses, rotor, tau):
    n = len(lengths)

    def rhs(_t, y):
        q, dq = y[:n], y[n:]
        d = _inertia(q.astype(complex), lengths, masses, rotor).real
        step = 1e-30
        d_partial = [(_inertia(q + 1j * step * np.eye(n)[k], lengths, masses, rotor)).imag / step for k in range(n)]
        d_dot = sum(d_partial[k] * dq[k] for k in range(n))
        dT_dq = np.array([0.5 * dq @ d_partial[k] @ dq for k in range(n)])
        ddq = np.linalg.solve(d, tau - d_dot @ dq + dT_dq)
        return np.concatenate([dq, ddq])

    return rhs


def test_torque_driven_rigid_arm_matches_independent_integration(dist, load):
    """The rigid thesis arm under constant torques τ = [1, −2, 0.5] N·m (not free: driven)."""
    q0 = np.radians([60.0, -120.0, 60.0])
    dq0 = np.array([0.1, -0.2, 0.3])
    tau = np.array([1.0, -2.0, 0.5])
    loaded = load(dist / "FlexArm.fmu")
    fmu = loaded.slave()
    fmu.setupExperiment(startTime=0.0)
    values = {}
    for i in range(3):
        values[f"joint[{i + 1}].elastic"] = False
        values[f"q_start[{i + 1}]"] = q0[i]
        values[f"dq_start[{i + 1}]"] = dq0[i]
    start(fmu, loaded, values)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.setReal([loaded.vr[f"tau[{i}]"] for i in (1, 2, 3)], list(tau))
    h, steps = 1e-3, 1000
    t, times, fmu_q = 0.0, [], []
    for k in range(steps):
        fmu.doStep(k * h, h)
        times.append((k + 1) * h)
        fmu_q.append(real(fmu, loaded, "q[1]", "q[2]", "q[3]"))
    fmu.freeInstance()

    rhs = _rigid_rhs(np.ones(3), np.full(3, 10.0), np.ones(3), tau)
    ref = solve_ivp(rhs, (0.0, 1.0), np.concatenate([q0, dq0]), method="DOP853", rtol=1e-13, atol=1e-14,
                    t_eval=np.array(times), dense_output=False)
    assert ref.success
    error = np.max(np.abs(np.array(fmu_q) - ref.y[:3].T))
    print(f"max |q_fmu - q_scipy| over 1 s: {error:.3e} rad")
    # README.md quotes 1.3e-13 rad; asserted within 10×.
    assert error <= 1.3e-12


def test_free_elastic_arm_conserves_energy_output(dist, load):
    loaded = load(dist / "FlexArm.fmu")
    fmu = loaded.slave()
    fmu.setupExperiment(startTime=0.0)
    start(fmu, loaded, {"qm_start_relaxed": False, "dq_start[1]": 0.5, "qm_start[2]": -1.9, "dqm_start[3]": 1.0})
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    e0 = real(fmu, loaded, "energy")[0]
    assert e0 > 1.0
    h = 1e-2
    for k in range(500):
        fmu.doStep(k * h, h)
    e1 = real(fmu, loaded, "energy")[0]
    fmu.freeInstance()
    assert abs(e1 - e0) / e0 <= 1e-9


def test_seven_joint_fmu_has_seven_joints(dist, load):
    loaded = load(dist / "joints7" / "FlexArm.fmu")
    assert "tau[7]" in loaded.vr and "tau[8]" not in loaded.vr
    fmu = loaded.slave()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.setReal([loaded.vr["tau[7]"]], [0.5])
    for k in range(100):
        fmu.doStep(k * 1e-3, 1e-3)
    assert np.all(np.isfinite(real(fmu, loaded, *[f"q[{i}]" for i in range(1, 8)])))
    fmu.freeInstance()
