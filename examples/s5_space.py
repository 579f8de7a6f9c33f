#!/usr/bin/env python3
"""S5-space (examples/scenarios/s5_space.toml): chapter 5 in space. arm7 (examples/robots/arm7.urdf,
every joint elastic), under gravity, from static equilibrium; the tip follows a 3-D circle of radius
0.1 m in 4 s, then holds 2 s; hybrid with ξ = −λq against the naive law (5.5.2) with the same ξ.

    python examples/s5_space.py [--dist dist/arm7] [--out results/s5_space] [--step 1e-3]

Needs the arm7 build: fmu_build --urdf examples/robots/arm7.urdf --tip tool0 --out dist/arm7.
Writes results/s5_space/{<case>.csv, <case>_path.png, <case>_errors.png, summary.json} and prints
a table. Besides the planar scripts' figures, summary.json has the link-side self-motion error
|N(q_l)(q_ld − q_l)| (N = I − J⁺J at the measured links) at the end and at its largest.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _scenario import joints_of, load_scenario, save_csv, scenario_simulation  # noqa: E402
from _spatial import SpatialChain, plot_arm_3d  # noqa: E402
from s5_line import arrays, metrics, plot_errors, print_table, record_list  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIO = load_scenario('s5_space')   # examples/scenarios/s5_space.toml
TASK = 3


def null_space_errors(chain: SpatialChain, q, q_ld):
    """|N(q_l)(q_ld − q_l)| at every sample."""
    return np.array([chain.null_space_error(q_i, q_ld_i) for q_i, q_ld_i in zip(q, q_ld)])


def spatial_metrics(data, n, chain):
    summary = metrics(data, n)
    t, ex, q, qm, q_ld, q_md, tau = arrays(data, n)
    # Every 10th sample for the largest (the Jacobian is by differences), the last exactly.
    errors = null_space_errors(chain, q[::10], q_ld[::10])
    summary['max_null_space_err_rad'] = float(errors.max())
    summary['final_null_space_err_rad'] = chain.null_space_error(q[-1], q_ld[-1])
    return summary


def plot_path_3d(data, n, chain, out_dir, case, title, snapshot_every=1.0, dpi=120):
    """<case>_path.png: the arm in 3-D every snapshot_every s, x_d and the tip path."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    t, ex, q, qm, q_ld, q_md, tau = arrays(data, n)
    fig = plt.figure(figsize=(7, 6.5))
    ax = fig.add_subplot(projection='3d')
    xd = np.column_stack([data[f'traj.xd[{k}]'] for k in (1, 2, 3)])
    tip = np.column_stack([data[f'plant.tip[{k}]'] for k in (1, 2, 3)])
    plot_arm_3d(ax, chain, t, q, xd, tip, snapshot_every)
    ax.set_title(f'{title}: the arm every {snapshot_every:g} s')
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, f'{case}_path.png'), dpi=dpi)
    plt.close(fig)


def run_scenario(dist, out_dir, step=None, cases=None, t_end=None, plots=True, csv=True, dpi=120, progress=None):
    os.makedirs(out_dir, exist_ok=True)
    t_end = SCENARIO['stop_time'] if t_end is None else t_end
    plant = os.path.join(dist, 'FlexArm.fmu')
    n = joints_of(plant, 'q')
    chain = SpatialChain(plant)
    summary = {}
    for case in (cases or list(SCENARIO['case'])):
        sim = scenario_simulation(SCENARIO, dist, case=case, step=step)
        data = sim.run(t_end, record_list(n, TASK), progress=progress, label=f"{SCENARIO['name']} {case}")
        summary[case] = spatial_metrics(data, n, chain)
        if csv:
            save_csv(os.path.join(out_dir, f'{case}.csv'), data)
        if plots:
            title = f"{SCENARIO['name']}, {case}"
            plot_path_3d(data, n, chain, out_dir, case, title, dpi=dpi)
            plot_errors(data, n, out_dir, case, title, dpi)
    with open(os.path.join(out_dir, 'summary.json'), 'w') as f:
        json.dump(summary, f, indent=2)
    return summary


def main(argv=None):
    p = argparse.ArgumentParser(description='S5-space: hybrid Cartesian-joint control of a 7-joint elastic arm in space vs the naive law')
    p.add_argument('--dist', default=os.path.join(ROOT, 'dist', 'arm7'))
    p.add_argument('--out', default=os.path.join(ROOT, 'results', SCENARIO['slug']))
    p.add_argument('--step', type=float, default=SCENARIO['step'], help='communication step h [s]')
    p.add_argument('--t-end', type=float, default=SCENARIO['stop_time'])
    p.add_argument('--no-plots', action='store_true')
    p.add_argument('--dpi', type=float, default=120)
    a = p.parse_args(argv)
    summary = run_scenario(a.dist, a.out, a.step, t_end=a.t_end, plots=not a.no_plots, dpi=a.dpi)
    print_table(f"{SCENARIO['name']} (h = {a.step:g} s)", summary)
    for case, m in summary.items():
        print(f"{case:8s} link-side self-motion error |N(q_ld - q_l)|: final {m['final_null_space_err_rad']:.3e} rad, largest {m['max_null_space_err_rad']:.3e} rad")
    return summary


if __name__ == '__main__':
    main()
