"""An independent oracle for the spatial rigid/elastic-joint dynamics: Pinocchio (the `pin` wheel).

Importable helpers only (no tests here): a URDF reduced to the serial chain from the root to a
tip frame, reproducible random states, Pinocchio's ABA / RNEA / CRBA, frame kinematics, gravity,
and an all-elastic (Spong) arm integrated with SciPy's DOP853 together with its total energy.

Conventions, all Pinocchio's:
- gravity is the model's default (0, 0, -9.81) along the base z axis;
- ABA and RNEA ignore the URDF's <dynamics damping friction> (Pinocchio parses them into
  model.damping / model.friction but no algorithm used here reads them) and model.armature (0);
- a fixed URDF joint merges its child link's inertia into the moving body it hangs from (so the
  Panda's link7 body carries link8, the hand, the tcp and, once locked, both fingers); the fixed
  links stay available as frames;
- q, dq, ddq and tau are numpy arrays; the state functions below take one state (1-D arrays).
"""
from __future__ import annotations

import math
import pathlib
from typing import Callable

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp


def _cmeel_prefix() -> pathlib.Path:
    """The cmeel prefix the `pin` wheel installed into (site-packages/cmeel.prefix)."""
    # pinocchio lives in <prefix>/lib/pythonX.Y/site-packages/pinocchio/__init__.py
    for parent in pathlib.Path(pin.__file__).resolve().parents:
        if parent.name == "cmeel.prefix":
            return parent
    try:  # a pinocchio outside the prefix (e.g. a symlinked install): ask cmeel itself
        import cmeel

        prefix = pathlib.Path(cmeel.__file__).resolve().parents[1] / "cmeel.prefix"
        if prefix.is_dir():
            return prefix
    except ImportError:
        pass
    raise FileNotFoundError(f"no cmeel.prefix above pinocchio at {pin.__file__}: is the `pin` wheel installed?")


def robot_data_dir() -> pathlib.Path:
    """The `robots` directory of the installed example-robot-data (in the `pin` wheel's cmeel prefix)."""
    robots = _cmeel_prefix() / "share" / "example-robot-data" / "robots"
    if not robots.is_dir():
        raise FileNotFoundError(f"{robots} is missing: pip install example-robot-data (the cmeel wheel)")
    return robots


def load_chain(urdf_path, tip_frame: str) -> tuple[pin.Model, pin.Data, int]:
    """Pinocchio model of the serial chain from the root to `tip_frame`.

    Every joint not on that chain is locked at zero (its neutral configuration) with
    pin.buildReducedModel, its bodies merged into the body it hangs from. Returns
    (model, data, tip_frame_id) with the frame id in the reduced model.
    """
    full = pin.buildModelFromUrdf(str(urdf_path))
    if not full.existFrame(tip_frame):
        names = ", ".join(frame.name for frame in full.frames)
        raise KeyError(f"no frame {tip_frame!r} in {urdf_path}; frames: {names}")
    tip_joint = full.frames[full.getFrameId(tip_frame)].parentJoint
    chain = set(full.supports[tip_joint])  # joint ids from the universe (0) to tip_joint
    lock = [j for j in range(1, full.njoints) if j not in chain]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    return model, model.createData(), model.getFrameId(tip_frame)


def _finite(value: float) -> bool:
    # Pinocchio marks an unlimited coordinate with +-max double (or inf).
    return math.isfinite(value) and abs(value) < 1e300


def random_states(model: pin.Model, count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """`count` reproducible random states (q, dq, ddq, tau), arrays of shape (count, nq) / (count, nv).

    q is uniform within the joint limits where both are finite, else in [-pi, pi] (a continuous
    joint, nq = 2, gets a uniform angle as (cos, sin)); dq is uniform in [-2, 2]; ddq and tau in
    [-5, 5]. Drawn with numpy's default_rng(seed) in that order: q, dq, ddq, tau.
    """
    rng = np.random.default_rng(seed)
    q = np.empty((count, model.nq))
    for j in range(1, model.njoints):
        joint = model.joints[j]
        iq, nq, nv = joint.idx_q, joint.nq, joint.nv
        if nq == nv:
            for k in range(iq, iq + nq):
                lo, hi = model.lowerPositionLimit[k], model.upperPositionLimit[k]
                if not (_finite(lo) and _finite(hi)):
                    lo, hi = -math.pi, math.pi
                q[:, k] = rng.uniform(lo, hi, count)
        elif nq == 2 and nv == 1:  # revolute unbounded: (cos, sin)
            angle = rng.uniform(-math.pi, math.pi, count)
            q[:, iq] = np.cos(angle)
            q[:, iq + 1] = np.sin(angle)
        else:
            raise NotImplementedError(f"joint {model.names[j]} ({joint.shortname()}): nq={nq}, nv={nv}")
    dq = rng.uniform(-2.0, 2.0, (count, model.nv))
    ddq = rng.uniform(-5.0, 5.0, (count, model.nv))
    tau = rng.uniform(-5.0, 5.0, (count, model.nv))
    return q, dq, ddq, tau


def aba(model: pin.Model, data: pin.Data, q, dq, tau) -> np.ndarray:
    """Forward dynamics: ddq = M(q)^-1 (tau - C(q, dq) dq - g(q))."""
    return np.array(pin.aba(model, data, np.asarray(q, float), np.asarray(dq, float), np.asarray(tau, float)))


def rnea(model: pin.Model, data: pin.Data, q, dq, ddq) -> np.ndarray:
    """Inverse dynamics: tau = M(q) ddq + C(q, dq) dq + g(q)."""
    return np.array(pin.rnea(model, data, np.asarray(q, float), np.asarray(dq, float), np.asarray(ddq, float)))


def crba(model: pin.Model, data: pin.Data, q) -> np.ndarray:
    """The joint-space inertia matrix M(q), full and symmetric (Pinocchio fills only its upper triangle)."""
    upper = np.triu(pin.crba(model, data, np.asarray(q, float)))
    return upper + np.triu(upper, 1).T


def frame_placement(model: pin.Model, data: pin.Data, q, frame_id: int) -> tuple[np.ndarray, np.ndarray]:
    """(position (3,), rotation (3, 3)) of the frame in base coordinates."""
    pin.framesForwardKinematics(model, data, np.asarray(q, float))
    placement = data.oMf[frame_id]
    return np.array(placement.translation), np.array(placement.rotation)


def frame_jacobian(model: pin.Model, data: pin.Data, q, frame_id: int) -> np.ndarray:
    """6 x nv Jacobian in LOCAL_WORLD_ALIGNED: rows 0-2 the linear velocity of the frame's origin,
    rows 3-5 the angular velocity, both in base coordinates."""
    return np.array(pin.computeFrameJacobian(model, data, np.asarray(q, float), frame_id, pin.LOCAL_WORLD_ALIGNED))


def gravity_torque(model: pin.Model, data: pin.Data, q) -> np.ndarray:
    """g(q): the joint torques that hold the arm still against gravity."""
    return np.array(pin.computeGeneralizedGravity(model, data, np.asarray(q, float)))


def _elastic_parameters(model: pin.Model, stiffness, motor_inertia) -> tuple[int, np.ndarray, np.ndarray]:
    if model.nq != model.nv:
        raise NotImplementedError("the elastic-arm state y = [q, dq, qm, dqm] needs nq == nv")
    n = model.nv
    k = np.broadcast_to(np.asarray(stiffness, float), (n,)).copy()
    jm = np.broadcast_to(np.asarray(motor_inertia, float), (n,)).copy()
    return n, k, jm


def elastic_rhs(model: pin.Model, data: pin.Data, stiffness, motor_inertia) -> Callable[[float, np.ndarray], np.ndarray]:
    """f(t, y) of an all-elastic arm (Spong's reduced model), y = [q, dq, qm, dqm].

    Link side: ddq = aba(q, dq, K (qm - q)); motor side: ddqm = (tau_m - K (qm - q)) / J_m with
    tau_m = 0: no damping, no friction, no input. stiffness K and motor_inertia J_m are scalars
    or arrays of nv values.
    """
    n, k, jm = _elastic_parameters(model, stiffness, motor_inertia)

    def f(_t: float, y: np.ndarray) -> np.ndarray:
        q, dq, qm, dqm = y[:n], y[n : 2 * n], y[2 * n : 3 * n], y[3 * n :]
        spring = k * (qm - q)
        ddq = pin.aba(model, data, q, dq, spring)
        return np.concatenate((dq, ddq, dqm, -spring / jm))

    return f


def integrate_elastic(
    model: pin.Model, data: pin.Data, stiffness, motor_inertia, y0, t_end: float, rtol: float = 1e-12, atol: float = 1e-14
) -> np.ndarray:
    """y(t_end) of the all-elastic arm from y(0) = y0, by solve_ivp's DOP853."""
    f = elastic_rhs(model, data, stiffness, motor_inertia)
    solution = solve_ivp(f, (0.0, t_end), np.asarray(y0, float), method="DOP853", rtol=rtol, atol=atol)
    if not solution.success:
        raise RuntimeError(f"solve_ivp: {solution.message}")
    return solution.y[:, -1].copy()


def energy(model: pin.Model, data: pin.Data, stiffness, motor_inertia, y) -> float:
    """Total energy of the all-elastic arm at y = [q, dq, qm, dqm]: kinetic (links + rotors),
    gravity potential (pin.computePotentialEnergy: -m g . c summed over the bodies, zero at the base
    origin) and the springs' 1/2 K (qm - q)^2."""
    n, k, jm = _elastic_parameters(model, stiffness, motor_inertia)
    y = np.asarray(y, float)
    q, dq, qm, dqm = y[:n], y[n : 2 * n], y[2 * n : 3 * n], y[3 * n :]
    links = pin.computeKineticEnergy(model, data, q, dq)
    rotors = 0.5 * float(np.sum(jm * dqm**2))
    gravity = pin.computePotentialEnergy(model, data, q)
    springs = 0.5 * float(np.sum(k * (qm - q) ** 2))
    return float(links + rotors + gravity + springs)
