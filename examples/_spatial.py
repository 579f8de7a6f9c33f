"""The kinematics of a spatial FlexArm for the scenario scripts, from the FMU's own parameters
(joint[k].origin.xyz/rpy, joint[k].axis, tip.origin.*): joint origins and tip for a 3-D view,
the tip Jacobian and the null-space projector for the link-side self-motion error. Written
here in NumPy from the URDF conventions, independently of the Rust kinematics it is compared with.
"""
from __future__ import annotations

import numpy as np
from fmpy import read_model_description


def rotation_rpy(rpy):
    """URDF: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def rotation_axis(axis, angle):
    """Rodrigues' formula about the unit axis."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


class SpatialChain:
    """The chain a spatial FlexArm.fmu describes, at its parameters' start values (optionally
    replaced by `overrides`, a dict of parameter name -> value)."""

    def __init__(self, fmu_path: str, overrides: dict | None = None):
        md = read_model_description(fmu_path)
        start = {v.name: float(v.start) for v in md.modelVariables if v.causality == 'parameter' and v.type == 'Real'}
        start.update(overrides or {})
        self.joints = sum(1 for v in md.modelVariables if v.name.startswith('joint[') and v.name.endswith('.axis[1]'))

        def vec(name):
            return np.array([start[f'{name}[{k}]'] for k in (1, 2, 3)])

        self.origins = [(vec(f'joint[{i}].origin.xyz'), rotation_rpy(vec(f'joint[{i}].origin.rpy'))) for i in range(1, self.joints + 1)]
        self.axes = [vec(f'joint[{i}].axis') for i in range(1, self.joints + 1)]
        self.tip = (vec('tip.origin.xyz'), rotation_rpy(vec('tip.origin.rpy')))
        self.reach = sum(np.linalg.norm(p) for p, _ in self.origins[1:]) + np.linalg.norm(self.tip[0])

    def points(self, q):
        """The joint origins and the tip point in the base frame, (N + 1) x 3."""
        rotation, position, points = np.eye(3), np.zeros(3), []
        for (offset, turn), axis, angle in zip(self.origins, self.axes, q):
            position = position + rotation @ offset
            rotation = rotation @ turn @ rotation_axis(axis, angle)
            points.append(position)
        points.append(position + rotation @ self.tip[0])
        return np.array(points)

    def tip_position(self, q):
        return self.points(q)[-1]

    def jacobian(self, q, delta=1e-6):
        """∂tip/∂q by central differences (error ~ delta² ≈ 1e-12 m/rad)."""
        q = np.asarray(q, float)
        columns = []
        for i in range(len(q)):
            step = np.zeros_like(q)
            step[i] = delta
            columns.append((self.tip_position(q + step) - self.tip_position(q - step)) / (2 * delta))
        return np.column_stack(columns)

    def null_space_error(self, q, q_desired):
        """|N(q)(q_desired − q)|, N = I − J⁺J at q: the link-side self-motion error."""
        jac = self.jacobian(q)
        projector = np.eye(len(q)) - np.linalg.pinv(jac) @ jac
        return float(np.linalg.norm(projector @ (np.asarray(q_desired) - np.asarray(q))))


def plot_arm_3d(ax, chain: SpatialChain, t, q, xd, tip, snapshot_every=1.0, z_range=None):
    """A 3-D view on ax (a projection='3d' axes): the arm (base, joint origins, tip) every
    snapshot_every s, x_d dashed and the tip path; equal axes of the chain's reach, centred on
    the base in x and y, from z_range (default 0 to the reach) in z."""
    every = max(1, int(round(snapshot_every / (t[1] - t[0]))))
    for i in range(0, len(t), every):
        points = np.vstack([np.zeros(3), chain.points(q[i])])
        ax.plot(points[:, 0], points[:, 1], points[:, 2], '-o', color='0.55', markersize=2.5, linewidth=1.2)
    ax.plot(xd[:, 0], xd[:, 1], xd[:, 2], '--', color='k', label='$x_d$')
    ax.plot(tip[:, 0], tip[:, 1], tip[:, 2], color='tab:red', label='tip')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_zlabel('z [m]')
    ax.set_box_aspect((1, 1, 1))
    reach = chain.reach
    ax.set_xlim(-0.5 * reach, 0.5 * reach)
    ax.set_ylim(-0.5 * reach, 0.5 * reach)
    ax.set_zlim(*(z_range or (0, reach)))
