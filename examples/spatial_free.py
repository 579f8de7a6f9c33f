#!/usr/bin/env python3
"""A URDF-built FlexArm released under gravity from rest: the Panda of PyPI's example-robot-data
with its elastic joints (examples/robots/panda.toml), from its "ready" pose with the springs
relaxed and no motor torque, for 2 s. Plots the tip's path in 3-D, the joint angles and the
energy (it falls, swings and loses energy to the joints' friction and spring damping).

    python examples/spatial_free.py [--fmu dist/panda/FlexArm.fmu] [--out results/spatial_free] [--t-end 2]

Build the FMU first (README, "Spatial arms"):
    cargo run --release -p fmu_build -- --urdf <robots>/panda_description/urdf/panda.urdf \\
        --tip panda_hand --robot examples/robots/panda.toml --out dist/panda

Writes results/spatial_free/{free_fall.csv, free_fall.png}.
"""
from __future__ import annotations

import argparse
import os

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
READY = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]  # the Panda's "ready" pose (franka_ros)


def simulate(fmu: str, t_end: float, step: float = 1e-3):
    from fmpy import read_model_description, simulate_fmu

    names = [v.name for v in read_model_description(fmu).modelVariables]
    joints = sum(1 for name in names if name.startswith("tau["))
    start = {f"q_start[{k + 1}]": READY[k] for k in range(min(joints, len(READY)))}
    output = [f"tip[{k}]" for k in (1, 2, 3)] + [f"q[{k}]" for k in range(1, joints + 1)] + ["energy"]
    return simulate_fmu(fmu, stop_time=t_end, output_interval=step, start_values=start, output=output), joints


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", default=os.path.join(ROOT, "dist", "panda", "FlexArm.fmu"))
    parser.add_argument("--out", default=os.path.join(ROOT, "results", "spatial_free"))
    parser.add_argument("--t-end", type=float, default=2.0)
    args = parser.parse_args()

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    result, joints = simulate(args.fmu, args.t_end)
    os.makedirs(args.out, exist_ok=True)
    names = result.dtype.names
    np.savetxt(os.path.join(args.out, "free_fall.csv"), np.column_stack([result[n] for n in names]), delimiter=",", header=",".join(names), comments="")

    figure = plt.figure(figsize=(12, 4.5))
    ax = figure.add_subplot(1, 3, 1, projection="3d")
    x, y, z = (result[f"tip[{k}]"] for k in (1, 2, 3))
    ax.plot(x, y, z, lw=1.2)
    ax.scatter([x[0]], [y[0]], [z[0]], color="tab:green", label="release")
    ax.scatter([x[-1]], [y[-1]], [z[-1]], color="tab:red", label=f"t = {args.t_end:g} s")
    ax.scatter([0], [0], [0], color="k", marker="s", label="base")
    ax.set(xlabel="x [m]", ylabel="y [m]", zlabel="z [m]", title="tip path")
    ax.legend(fontsize=7)
    ax = figure.add_subplot(1, 3, 2)
    for k in range(1, joints + 1):
        ax.plot(result["time"], result[f"q[{k}]"], lw=1, label=f"q[{k}]")
    ax.set(xlabel="t [s]", ylabel="joint angle [rad]", title="joints")
    ax.legend(fontsize=7, ncol=2)
    ax = figure.add_subplot(1, 3, 3)
    ax.plot(result["time"], result["energy"])
    ax.set(xlabel="t [s]", ylabel="energy [J]", title="mechanical energy")
    figure.tight_layout()
    path = os.path.join(args.out, "free_fall.png")
    figure.savefig(path, dpi=110)
    print(f"tip from ({x[0]:.3f}, {y[0]:.3f}, {z[0]:.3f}) m to ({x[-1]:.3f}, {y[-1]:.3f}, {z[-1]:.3f}) m; "
          f"energy {result['energy'][0]:.2f} -> {result['energy'][-1]:.2f} J; wrote {path}")


if __name__ == "__main__":
    main()
