"""Outputs in Initialization Mode, as a master that exchanges values before fmi2ExitInitializationMode
(libcosim does) sees them: every output reads what it will be after exit, computed without side effects."""
import math
from ctypes import byref, c_double, c_uint

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

DERIVS = ["xd", "dxd", "d2xd", "d3xd", "d4xd"]
OK, WARNING, ERROR = 0, 1, 3


def reals(fmu, loaded, names):
    return np.array(fmu.getReal([loaded.vr[n] for n in names]))


def set_reals(fmu, loaded, values: dict):
    fmu.setReal([loaded.vr[n] for n in values], [float(v) for v in values.values()])


def raw_get(fmu, loaded, names):
    """fmi2GetReal as (status, values); fmpy raises on fmi2Error, which is turned back into the status."""
    n = len(names)
    vr = (c_uint * n)(*[loaded.vr[x] for x in names])
    out = (c_double * n)()
    try:
        status = fmu.fmi2GetReal(fmu.component, vr, n, out)
    except FMICallException as e:
        status = e.status
    return status, np.array(out[:])


class Chain:
    """Plant, trajectory and chapter-5 controller, each in Initialization Mode, wired as S5-line."""

    def __init__(self, dist, load, trajectory=None, plant=None):
        self.plant_l = load(dist / "FlexArm.fmu")
        self.traj_l = load(dist / "CartesianTrajectory.fmu")
        self.ctrl_l = load(dist / "HybridCartesianJoint.fmu")
        self.n = 3
        self.plant, self.traj, self.ctrl = (x.slave(name) for x, name in
                                            ((self.plant_l, "plant"), (self.traj_l, "traj"), (self.ctrl_l, "ctrl")))
        for fmu in (self.plant, self.traj, self.ctrl):
            fmu.setupExperiment(startTime=0.0)
        if plant:
            set_reals(self.plant, self.plant_l, plant)
        if trajectory:
            set_reals(self.traj, self.traj_l, trajectory)
        for fmu in (self.plant, self.traj, self.ctrl):
            fmu.enterInitializationMode()
        self.meas = [f"{s}[{i}]" for s in ("q", "dq", "qm", "dqm") for i in range(1, self.n + 1)]
        self.ref = [f"{d}[{k}]" for d in DERIVS for k in (1, 2)]
        self.tau = [f"tau[{i}]" for i in range(1, self.n + 1)]

    def exchange(self):
        """One round of get and set along every connection, as a Jacobi master iterates it."""
        meas = reals(self.plant, self.plant_l, self.meas)
        ref = reals(self.traj, self.traj_l, self.ref)
        set_reals(self.ctrl, self.ctrl_l, dict(zip(self.meas, meas)))
        set_reals(self.ctrl, self.ctrl_l, dict(zip(self.ref, ref)))
        tau = reals(self.ctrl, self.ctrl_l, self.tau)
        set_reals(self.plant, self.plant_l, dict(zip(self.tau, tau)))
        return meas, ref, tau

    def log_text(self):
        # fmpy's native logger proxy keeps one Python logger per process (the last one set up),
        # so the messages of all three instances may land in any one list.
        return "\n".join(x.log_text() for x in (self.plant_l, self.traj_l, self.ctrl_l))

    def exit(self):
        for fmu in (self.plant, self.traj, self.ctrl):
            fmu.exitInitializationMode()

    def close(self):
        # fmi2FreeInstance is legal in every state, Initialization Mode included.
        for fmu in (self.plant, self.traj, self.ctrl):
            fmu.freeInstance()


def tip(q):
    theta = np.cumsum(q)
    return np.array([np.cos(theta).sum(), np.sin(theta).sum()])


def test_outputs_read_their_post_exit_values(dist, load):
    start = np.radians([50.0, -100.0, 70.0])
    chain = Chain(dist, load, plant={f"q_start[{i + 1}]": start[i] for i in range(3)},
                  trajectory={"line.start[1]": float(tip(start)[0]), "line.start[2]": float(tip(start)[1])})
    names = chain.meas + ["tip[1]", "tip[2]", "energy"]
    before = reals(chain.plant, chain.plant_l, names)
    np.testing.assert_array_equal(before[:3], start)
    np.testing.assert_allclose(before[12:14], tip(start), rtol=0, atol=1e-15)
    assert before[14] == 0.0  # at rest, springs relaxed, no gravity
    # Several rounds, as libcosim iterates: values settle on the first and stay.
    rounds = [chain.exchange() for _ in range(3)]
    for meas, ref, tau in rounds[1:]:
        np.testing.assert_array_equal(meas, rounds[0][0])
        np.testing.assert_array_equal(tau, rounds[0][2])
    ref_before = reals(chain.traj, chain.traj_l, chain.ref)
    np.testing.assert_allclose(ref_before[:2], tip(start), atol=1e-15)
    # The controller at rest on the path with relaxed springs applies no torque.
    assert np.abs(rounds[0][2]).max() < 1e-9
    q_ld_im = reals(chain.ctrl, chain.ctrl_l, [f"q_ld[{i}]" for i in range(1, 4)])
    chain.exit()
    # Bit for bit what Initialization Mode showed.
    np.testing.assert_array_equal(reals(chain.plant, chain.plant_l, names), before)
    np.testing.assert_array_equal(reals(chain.traj, chain.traj_l, chain.ref), ref_before)
    np.testing.assert_array_equal(reals(chain.ctrl, chain.ctrl_l, chain.tau), rounds[-1][2])
    np.testing.assert_array_equal(reals(chain.ctrl, chain.ctrl_l, [f"q_ld[{i}]" for i in range(1, 4)]), q_ld_im)
    chain.close()


def test_start_values_changed_in_initialization_mode_show_at_once(dist, load):
    chain = Chain(dist, load)
    q1 = reals(chain.plant, chain.plant_l, ["q[1]", "tip[1]"])
    assert q1[0] == pytest.approx(math.radians(60.0), abs=0)
    set_reals(chain.plant, chain.plant_l, {"q_start[1]": math.radians(75.0)})
    q2 = reals(chain.plant, chain.plant_l, ["q[1]", "tip[1]"])
    assert q2[0] == math.radians(75.0) and q2[1] != q1[1]
    chain.close()


def test_controller_takes_its_initial_state_from_the_latest_inputs(dist, load):
    chain = Chain(dist, load)
    chain.exchange()
    # The master moves the measured links before exit: the desired links start there.
    later = np.radians([55.0, -115.0, 65.0])
    set_reals(chain.ctrl, chain.ctrl_l, {f"q[{i + 1}]": later[i] for i in range(3)})
    q_ld_im = reals(chain.ctrl, chain.ctrl_l, [f"q_ld[{i}]" for i in range(1, 4)])
    np.testing.assert_array_equal(q_ld_im, later)
    chain.ctrl.exitInitializationMode()
    np.testing.assert_array_equal(reals(chain.ctrl, chain.ctrl_l, [f"q_ld[{i}]" for i in range(1, 4)]), later)
    chain.plant.exitInitializationMode()
    chain.traj.exitInitializationMode()
    chain.close()


def test_bad_parameter_in_initialization_mode_is_an_error_naming_it(dist, load):
    chain = Chain(dist, load)
    set_reals(chain.plant, chain.plant_l, {"link[2].length": -1.0})
    status, _ = raw_get(chain.plant, chain.plant_l, ["q[1]"])
    assert status == ERROR
    assert "link[2].length" in chain.log_text()
    # Parameters still read back, and nothing was lost: a good value makes the outputs work again.
    status, length = raw_get(chain.plant, chain.plant_l, ["link[2].length"])
    assert status == OK and length[0] == -1.0
    set_reals(chain.plant, chain.plant_l, {"link[2].length": 1.0})
    status, q = raw_get(chain.plant, chain.plant_l, ["q[1]"])
    assert status == OK and q[0] == pytest.approx(math.radians(60.0), abs=0)
    chain.exit()
    chain.close()


def test_initialization_mode_reads_have_no_side_effects(dist, load):
    """Reading in Initialization Mode must not initialize: a later parameter change still counts."""
    chain = Chain(dist, load)
    chain.exchange()
    set_reals(chain.plant, chain.plant_l, {"link[1].length": 1.5, "q_start[2]": math.radians(-90.0)})
    chain.exit()
    q = reals(chain.plant, chain.plant_l, ["q[2]", "tip[1]", "tip[2]"])
    assert q[0] == math.radians(-90.0)
    theta = np.cumsum(np.radians([60.0, -90.0, 60.0]))
    lengths = np.array([1.5, 1.0, 1.0])
    np.testing.assert_allclose(q[1:], [(lengths * np.cos(theta)).sum(), (lengths * np.sin(theta)).sum()], atol=1e-15)
    chain.close()
