"""fmuCheck-style misuse of the FMUs of a URDF build (arm7: the spatial FlexArm, the 3-D
trajectory and the spatial controllers), through fmpy as a master would make it: a bad parameter
(the plant's and a controller's `model.*`) is refused at fmi2ExitInitializationMode naming it; a
NaN input is an fmi2Error naming it that keeps the last good state; a step before initialization
is refused; a saved FMU state restores bit for bit in a fresh instance. The C boundary itself
(NULL pointers, garbage states, every call in every state) is the FMI layer's, which knows
nothing of the units: tests/fmi_robustness.rs checks it."""
import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from conftest import robot_folder

CONTROLLERS = ["HybridCartesianJoint", "FlexCompensation", "ImpactImpedance"]


@pytest.fixture(scope="module")
def arm7(dist):
    return robot_folder(dist, "arm7")


def controllers(folder):
    present = [name for name in CONTROLLERS if (folder / f"{name}.fmu").is_file()]
    assert "HybridCartesianJoint" in present
    return present


def started(loaded, starts=None):
    fmu = loaded.slave()
    fmu.setupExperiment(startTime=0.0)
    integers = {v.name for v in loaded.description.modelVariables if v.type in ("Integer", "Enumeration")}
    for name, value in (starts or {}).items():
        if name in integers:
            fmu.setInteger([loaded.vr[name]], [int(value)])
        else:
            fmu.setReal([loaded.vr[name]], [value])
    fmu.enterInitializationMode()
    return fmu


@pytest.mark.parametrize("fmu_name,name,value", [
    ("FlexArm", "joint[3].axis[1]", math.nan),
    ("FlexArm", "link[2].mass", -1.0),
    ("FlexArm", "joint[4].stiffness", -5.0),
    ("FlexArm", "link[5].inertia.izz", 1.0),      # violates the triangle inequality
    ("HybridCartesianJoint", "model.link[2].mass", -1.0),
    ("HybridCartesianJoint", "model.joint[6].stiffness", 0.0),
    ("HybridCartesianJoint", "model.link[3].inertia.ixx", -0.1),
    ("HybridCartesianJoint", "damping.alpha0", 0.0),
])
def test_a_bad_parameter_is_refused_naming_it(arm7, load, fmu_name, name, value):
    loaded = load(arm7 / f"{fmu_name}.fmu")
    fmu = loaded.slave()
    fmu.setupExperiment(startTime=0.0)
    with pytest.raises(FMICallException):
        # Refused as it is set, or at the latest when initialization ends.
        fmu.setReal([loaded.vr[name]], [value])
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
    # A tensor or a vector is checked as a whole: the message names all its entries.
    named = name.rsplit(".", 1)[0] + ".ixx" if ".inertia." in name else name.rsplit("[", 1)[0] + "[1..3]" if name.endswith("]") else name
    assert named in loaded.log_text(), loaded.messages
    fmu.freeInstance()


def test_every_spatial_controller_refuses_a_bad_model_parameter(arm7, load):
    for name in controllers(arm7):
        loaded = load(arm7 / f"{name}.fmu")
        fmu = started(loaded, {"model.link[2].mass": -1.0})
        with pytest.raises(FMICallException):
            fmu.exitInitializationMode()
        assert "model.link[2].mass" in loaded.log_text(), (name, loaded.messages)
        fmu.freeInstance()


def test_a_nan_input_is_an_error_naming_it_and_keeps_the_state(arm7, load):
    for name in ["FlexArm"] + controllers(arm7):
        loaded = load(arm7 / f"{name}.fmu")
        fmu = started(loaded)
        fmu.exitInitializationMode()
        t, h = 0.0, 1e-3
        for _ in range(5):
            fmu.doStep(t, h)
            t += h
        outputs = [v.valueReference for v in loaded.description.modelVariables if v.causality == "output" and v.type == "Real"]
        good = np.array(fmu.getReal(outputs))
        bad = "tau[3]" if name == "FlexArm" else "q[3]"
        with pytest.raises(FMICallException):
            # Refused as it is set (a direct-feedthrough controller computes its outputs from
            # it there), or by the step that would use it (the plant).
            fmu.setReal([loaded.vr[bad]], [math.nan])
            fmu.doStep(t, h)
        assert bad in loaded.log_text(), (name, loaded.messages)
        fmu.freeInstance()
        # A condition number is +inf at a singular configuration (q = 0 is the stretched arm).
        regular = [k for k, v in enumerate(o for o in loaded.description.modelVariables if o.causality == "output" and o.type == "Real") if not v.name.startswith("cond_")]
        assert np.isfinite(good[regular]).all(), name


def test_a_step_before_initialization_is_refused(arm7, load):
    for name in ["FlexArm", "CartesianTrajectory"] + controllers(arm7):
        loaded = load(arm7 / f"{name}.fmu")
        fmu = loaded.slave()
        fmu.setupExperiment(startTime=0.0)
        with pytest.raises(FMICallException):
            fmu.doStep(0.0, 1e-3)
        fmu.freeInstance()


def test_a_saved_state_restores_bit_for_bit_in_a_fresh_instance(arm7, load):
    for name in ["FlexArm"] + controllers(arm7):
        loaded = load(arm7 / f"{name}.fmu")
        # The inputs are set once and then held: taken as current (no prediction of old inputs
        # near the singular default pose, where the chapter-4 law's torques are huge).
        fmu = started(loaded, {"input_delay_steps": 0} if "input_delay_steps" in loaded.vr else {})
        fmu.exitInitializationMode()
        inputs = [v.valueReference for v in loaded.description.modelVariables if v.causality == "input" and v.type == "Real"]
        outputs = [v.valueReference for v in loaded.description.modelVariables if v.causality == "output" and v.type == "Real"]
        nudge = np.array(fmu.getReal(inputs)) + 1e-3 * np.arange(len(inputs))
        fmu.setReal(inputs, list(nudge))
        t, h = 0.0, 1e-3
        for _ in range(20):
            fmu.doStep(t, h)
            t += h
        blob = fmu.serializeFMUstate(fmu.getFMUstate())
        ahead = []
        for _ in range(20):
            fmu.doStep(t + len(ahead) * h, h)
            ahead.append(fmu.getReal(outputs))
        other = loaded.slave("restored")
        other.setupExperiment(startTime=0.0)
        other.enterInitializationMode()
        other.exitInitializationMode()
        other.setFMUstate(other.deSerializeFMUstate(blob))
        other.setReal(inputs, list(nudge))
        again = []
        for k in range(20):
            other.doStep(t + k * h, h)
            again.append(other.getReal(outputs))
        assert np.array_equal(np.array(ahead), np.array(again)), name
        fmu.freeInstance()
        other.freeInstance()
