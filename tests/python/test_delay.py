"""HybridCartesianJoint under a Jacobi master, through fmpy's FMU2Slave: every unit gets its
inputs, every unit steps, every output is read (libcosim; fmpy's SSP runner), so the torque read
after a step was computed while the controller still held the inputs of the step's start.
input_delay_steps = 1 (and auto, the default) predicts across that step; 0 does not.

Also the all-zero first step of fmpy's SSP runner: a stretched, singular arm and x_d = 0 give a
finite torque with fmi2Warning and one log line, not fmi2Error."""
import ctypes
import math
import shutil

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

H = 1e-3
FMI2_OK, FMI2_WARNING = 0, 1

LINE = {"shape": 1, "duration": 4.0}
ELLIPSE = {"shape": 2, "duration": 10.0}
DERIVS = ["xd", "dxd", "d2xd", "d3xd", "d4xd"]


class Unit:
    """One FMU instance with preallocated buffers for fixed lists of Real variables."""

    def __init__(self, path, name, start):
        self.md = read_model_description(str(path))
        self.dir = extract(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        for key, value in start.items():
            v = self.vars[key]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            else:
                self.fmu.setInteger([v.valueReference], [int(value)])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def block(self, names):
        vr = (ctypes.c_uint * len(names))(*[self.vars[n].valueReference for n in names])
        return vr, (ctypes.c_double * len(names))()

    def get(self, block):
        vr, buf = block
        status = self.fmu.fmi2GetReal(self.fmu.component, vr, len(vr), buf)
        return status, list(buf)

    def set(self, block, values):
        vr, buf = block
        for i, x in enumerate(values):
            buf[i] = x
        assert self.fmu.fmi2SetReal(self.fmu.component, vr, len(vr), buf) == FMI2_OK

    def step(self, t):
        status = self.fmu.fmi2DoStep(self.fmu.component, t, H, 1)
        assert status in (FMI2_OK, FMI2_WARNING), status
        return status

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def jacobi(dist, trajectory, controller, t_end, zero_start=False):
    """Plant, trajectory and controller under a Jacobi master: each unit gets the values its
    inputs' connections hold, steps, and gives its outputs to the connections. The connections
    start with the outputs after initialization (libcosim), or at 0 (fmpy's SSP runner)."""
    plant = Unit(dist / "FlexArm.fmu", "plant", {"solver.rtol": 1e-11, "solver.atol": 1e-13})
    traj = Unit(dist / "CartesianTrajectory.fmu", "traj", trajectory)
    ctrl = Unit(dist / "HybridCartesianJoint.fmu", "ctrl", controller)
    try:
        n = sum(1 for name in plant.vars if name.startswith("tau["))
        joint = lambda s: [f"{s}[{i}]" for i in range(1, n + 1)]  # noqa: E731
        measured = joint("q") + joint("dq") + joint("qm") + joint("dqm")
        reference = [f"{d}[{k}]" for d in DERIVS for k in (1, 2)]
        out = {"plant": plant.block(measured + ["tip[1]", "tip[2]"]), "traj": traj.block(reference),
               "ctrl": ctrl.block(joint("tau"))}
        inp = {"plant": plant.block(joint("tau")), "ctrl": ctrl.block(measured + reference)}
        if zero_start:
            values = {"plant": [0.0] * (len(measured) + 2), "traj": [0.0] * 10, "ctrl": [0.0] * n}
        else:
            values = {name: unit.get(out[name])[1] for name, unit in (("plant", plant), ("traj", traj), ("ctrl", ctrl))}
        statuses = []
        steps = int(round(t_end / H))
        max_ex, taus = 0.0, []
        for k in range(steps):
            t = k * H
            # Inputs from the connections, step, outputs; the connections take the new outputs
            # only after every unit stepped.
            plant.set(inp["plant"], values["ctrl"])
            ctrl.set(inp["ctrl"], values["plant"][:len(measured)] + values["traj"])
            plant.step(t)
            traj.step(t)
            ctrl.step(t)
            status, tau = ctrl.get(out["ctrl"])
            values = {"plant": plant.get(out["plant"])[1], "traj": traj.get(out["traj"])[1], "ctrl": tau}
            statuses.append(status)
            taus.append(tau)
            tip, xd = values["plant"][-2:], values["traj"][:2]
            max_ex = max(max_ex, math.hypot(xd[0] - tip[0], xd[1] - tip[1]))
        return max_ex, np.array(taus), statuses
    finally:
        for unit in (plant, traj, ctrl):
            unit.close()


@pytest.fixture(scope="module")
def line_runs(dist):
    return {delay: jacobi(dist, LINE, {"input_delay_steps": delay}, 6.0) for delay in (-1, 0, 1)}


def test_s5_line_hybrid_under_jacobi(line_runs):
    (auto, tau_auto, st_auto), (lagged, _, _), (one, tau_one, _) = line_runs[-1], line_runs[0], line_runs[1]
    print(f"S5-line hybrid, Jacobi, h = 1 ms: auto {auto:.3e}, 1 {one:.3e}, 0 {lagged:.3e}")
    # README.md quotes 1.86e-6 m with the prediction and 1.44e-3 m without; asserted within 10×.
    assert 1.44e-4 <= lagged <= 1.44e-2, lagged
    assert one <= 1.86e-5, one
    assert np.array_equal(tau_auto, tau_one), "auto differs from input_delay_steps = 1 under a Jacobi master"
    assert auto <= 1.86e-5
    assert set(st_auto) == {FMI2_OK}


def test_s5_naive_and_ellipse_under_jacobi(dist):
    naive, _, _ = jacobi(dist, LINE, {"mode": 2}, 6.0)
    ellipse, _, _ = jacobi(dist, ELLIPSE, {"criterion": 2, "lambda": 0.2}, 12.0)
    print(f"Jacobi auto, h = 1 ms: S5-line naive {naive:.3e}, S5-ellipse hybrid {ellipse:.3e}")
    assert naive <= 5e-6, naive
    assert ellipse <= 2e-5, ellipse


def test_zero_inputs_warn_and_recover(dist, load):
    """fmpy's SSP runner sets every input to 0 before the first doStep: q = 0 is the stretched,
    singular arm (J Jᵀ not invertible) and x_d = 0 the base."""
    loaded = load(dist / "HybridCartesianJoint.fmu")
    fmu = loaded.slave()
    fmu.setDebugLogging(True, ["logStatusWarning"])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    vr = loaded.vr
    inputs = [v for v in loaded.description.modelVariables if v.causality == "input"]
    n = sum(1 for v in inputs if v.name.startswith("q["))
    in_vr = (ctypes.c_uint * len(inputs))(*[v.valueReference for v in inputs])
    start = (ctypes.c_double * len(inputs))(*[float(v.start) for v in inputs])
    zeros = (ctypes.c_double * len(inputs))()
    tau_vr = (ctypes.c_uint * n)(*[vr[f"tau[{i}]"] for i in range(1, n + 1)])
    tau = (ctypes.c_double * n)()

    def get_tau():
        return fmu.fmi2GetReal(fmu.component, tau_vr, n, tau), list(tau)

    status, healthy = get_tau()
    assert status == FMI2_OK
    warnings = lambda: [m for s, c, m in loaded.messages if c == "logStatusWarning"]  # noqa: E731

    # The SSP runner's first step: zero inputs, doStep, read.
    assert fmu.fmi2SetReal(fmu.component, in_vr, len(inputs), zeros) == FMI2_OK
    assert fmu.fmi2DoStep(fmu.component, 0.0, H, 1) == FMI2_OK
    status, singular = get_tau()
    print("torque after the all-zero step:", singular)
    assert status == FMI2_WARNING
    assert all(math.isfinite(x) for x in singular)
    assert len(warnings()) == 1 and "singular" in warnings()[0], loaded.messages
    # Still inside the region: no second warning.
    assert fmu.fmi2DoStep(fmu.component, H, H, 1) == FMI2_OK
    assert get_tau()[0] == FMI2_OK
    assert len(warnings()) == 1

    # Normal inputs: a regular torque, no warning; the torque is that of a healthy controller
    # whose generator followed x_d = 0 for 2 ms (large, but finite).
    assert fmu.fmi2SetReal(fmu.component, in_vr, len(inputs), start) == FMI2_OK
    status, recovered = get_tau()
    assert status == FMI2_OK
    assert all(math.isfinite(x) and abs(x) < 1e4 for x in recovered), recovered
    assert len(warnings()) == 1
    fmu.terminate()
    fmu.freeInstance()


def test_ssp_runner_zero_start_completes(dist):
    """The whole S5-line under fmpy's SSP runner's connector semantics (every connection 0
    before the first transfer): no fmi2Error, one warning, a finite result. The first step's
    torque, computed from the zeros, kicks the arm, so the tracking is not the Jacobi figure."""
    max_ex, taus, statuses = jacobi(dist, LINE, {}, 6.0, zero_start=True)
    print(f"S5-line hybrid, SSP-runner start (all inputs 0 in the first step): max |e_x| = {max_ex:.3e}")
    assert np.isfinite(taus).all()
    assert statuses[0] == FMI2_WARNING and set(statuses[1:]) == {FMI2_OK}
    # README.md quotes 1.5e-2 m; asserted within 10×.
    assert 1.5e-3 <= max_ex <= 1.5e-1, max_ex
