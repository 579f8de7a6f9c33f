#!/usr/bin/env python3
"""S5-line (shared/design/scenarios.md): all-elastic thesis arm from q = [60, −120, 60] deg (tip (2, 0))
straight to (1.0, 0.5) with the nonic law over 4 s, hold 2 s; hybrid Cartesian–joint control with
the thesis' chapter-5 gains and ξ = 0, and the naive baseline (5.5.2).

    python examples/s5_line.py [--dist dist] [--out results/s5_line] [--step 1e-3] [--start-time 0]

Writes results/<scenario>/{<case>.csv, <case>_*.png, summary.json} and prints a table.
This module also holds the chapter-5 wiring, metrics and plots that s5_ellipse.py reuses.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _scenario import plot_arm_path, component, joints_of, load_scenario, save_csv, scenario_simulation, start_values  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DERIVS = ['xd', 'dxd', 'd2xd', 'd3xd', 'd4xd']

SCENARIO = load_scenario('s5_line')   # examples/scenarios/s5_line.toml
LINE_TRAJECTORY = component(SCENARIO, 'traj')['start']
LINE_CONTROLLERS = {case: overrides['ctrl'] for case, overrides in SCENARIO['case'].items()}


def ch5_simulation(dist, trajectory, controller, step, plant=None):
    """S5-line's FlexArm + CartesianTrajectory + HybridCartesianJoint and wiring, with the given
    trajectory and controller start values (replacing the file's) and plant ones (added)."""
    starts = start_values(SCENARIO)
    starts['traj'] = dict(trajectory)
    starts['ctrl'] = dict(controller)
    starts['plant'].update(plant or {})
    return scenario_simulation(SCENARIO, dist, step=step, starts=starts), joints_of(os.path.join(dist, 'FlexArm.fmu'), 'q')


def record_list(n, m=2):
    """The variables a chapter-5 run records, for n joints and a task of m = 2 (plane) or 3 (space)."""
    axes = range(1, m + 1)
    rec = [f'traj.xd[{k}]' for k in axes] + [f'plant.tip[{k}]' for k in axes]
    for s in ('q', 'dq', 'qm'):
        rec += [f'plant.{s}[{i}]' for i in range(1, n + 1)]
    for s in ('tau', 'q_ld', 'q_md'):
        rec += [f'ctrl.{s}[{i}]' for i in range(1, n + 1)]
    rec += [f'ctrl.e_x[{k}]' for k in axes]
    return rec


def arrays(data, n):
    """Convenience views: tip error, link, motor and torsion errors (rows = time)."""
    t = data['time']
    m = sum(1 for name in data if name.startswith('traj.xd['))
    ex = np.column_stack([data[f'traj.xd[{k}]'] - data[f'plant.tip[{k}]'] for k in range(1, m + 1)])
    q = np.column_stack([data[f'plant.q[{i}]'] for i in range(1, n + 1)])
    qm = np.column_stack([data[f'plant.qm[{i}]'] for i in range(1, n + 1)])
    q_ld = np.column_stack([data[f'ctrl.q_ld[{i}]'] for i in range(1, n + 1)])
    q_md = np.column_stack([data[f'ctrl.q_md[{i}]'] for i in range(1, n + 1)])
    tau = np.column_stack([data[f'ctrl.tau[{i}]'] for i in range(1, n + 1)])
    return t, ex, q, qm, q_ld, q_md, tau


def metrics(data, n):
    t, ex, q, qm, q_ld, q_md, tau = arrays(data, n)
    exn = np.linalg.norm(ex, axis=1)
    link = np.abs(q_ld - q).max(axis=1)
    return {
        'max_abs_ex_m': float(exn.max()),
        'final_abs_ex_m': float(exn[-1]),
        'max_abs_link_err_rad': float(link.max()),
        'final_abs_link_err_rad': float(link[-1]),
        'max_abs_motor_err_rad': float(np.abs(q_md - qm).max()),
        'max_abs_tau_Nm': [float(x) for x in np.abs(tau).max(axis=0)],
        'max_abs_torsion_deg': [float(x) for x in np.degrees(np.abs(qm - q)).max(axis=0)],
    }


def plot_case(data, n, out_dir, case, title, snapshot_every=0.5, lengths=None, dpi=120):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    t, ex, q, qm, q_ld, q_md, tau = arrays(data, n)
    lengths = np.ones(n) if lengths is None else np.asarray(lengths)
    # Tip path with arm snapshots (thesis figures 5.9 / 5.29).
    fig, ax = plt.subplots(figsize=(7, 6))
    plot_arm_path(ax, data, q, lengths, snapshot_every)
    ax.set_title(f'{title}: tip path and arm every {snapshot_every} s')
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, f'{case}_path.png'), dpi=dpi)
    plt.close(fig)
    plot_errors(data, n, out_dir, case, title, dpi)


def plot_errors(data, n, out_dir, case, title, dpi=120):
    """<case>_errors.png: the tip, link and motor errors and the torques."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    t, ex, q, qm, q_ld, q_md, tau = arrays(data, n)
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for k in range(ex.shape[1]):
        axes[0, 0].plot(t, ex[:, k], label=f'$e_{"xyz"[k]}$')
    axes[0, 0].set_ylabel('tip error [m]')
    for i in range(n):
        axes[0, 1].plot(t, q_ld[:, i] - q[:, i], label=f'joint {i + 1}')
        axes[1, 0].plot(t, q_md[:, i] - qm[:, i], label=f'joint {i + 1}')
        axes[1, 1].plot(t, tau[:, i], label=f'joint {i + 1}')
    axes[0, 1].set_ylabel('link error $q_{ld} - q_l$ [rad]')
    axes[1, 0].set_ylabel('motor error $q_{md} - q_m$ [rad]')
    axes[1, 1].set_ylabel('torque [N·m]')
    for a in axes.flat:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
    for a in axes[1]:
        a.set_xlabel('t [s]')
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, f'{case}_errors.png'), dpi=dpi)
    plt.close(fig)


def print_table(scenario, summary):
    keys = ['max_abs_ex_m', 'final_abs_ex_m', 'max_abs_link_err_rad', 'final_abs_link_err_rad', 'max_abs_motor_err_rad']
    print(f"\n{scenario}")
    print(f"{'case':8s} " + ' '.join(f'{k:>24s}' for k in keys))
    for case, m in summary.items():
        print(f"{case:8s} " + ' '.join(f'{m[k]:24.3e}' for k in keys))
    for case, m in summary.items():
        print(f"{case:8s} max|tau| [N.m] = {np.round(m['max_abs_tau_Nm'], 3).tolist()}, "
              f"max|qm - q| [deg] = {np.round(m['max_abs_torsion_deg'], 3).tolist()}")


def run_scenario(scenario, dist, out_dir, step=None, cases=None, t_end=None, plots=True, progress=None, csv=True,
                 snapshot_every=0.5, start_time=0.0, dpi=120):
    """Runs the scenario's cases (all, or those named) on the FMUs in dist with the Gauss–Seidel
    master of _scenario.py; writes CSV, plots and summary.json. t_end is the duration from the
    experiment's start time start_time (the scenario's stop_time unless given)."""
    os.makedirs(out_dir, exist_ok=True)
    t_end = scenario['stop_time'] if t_end is None else t_end
    n = joints_of(os.path.join(dist, 'FlexArm.fmu'), 'q')
    summary = {}
    for case in (cases or list(scenario['case'])):
        sim = scenario_simulation(scenario, dist, case=case, step=step, start_time=start_time)
        data = sim.run(start_time + t_end, record_list(n), progress=progress, label=f"{scenario['name']} {case}")
        summary[case] = metrics(data, n)
        if csv:
            save_csv(os.path.join(out_dir, f'{case}.csv'), data)
        if plots:
            plot_case(data, n, out_dir, case, f"{scenario['name']}, {case}", snapshot_every=snapshot_every, dpi=dpi)
    with open(os.path.join(out_dir, 'summary.json'), 'w') as f:
        json.dump(summary, f, indent=2)
    return summary


def scenario_main(scenario, argv=None, **options):
    """Command line shared by the chapter-5 scenario scripts."""
    name, slug = scenario['name'], scenario['slug']
    p = argparse.ArgumentParser(description=f'{name}: hybrid Cartesian-joint control vs the naive baseline')
    p.add_argument('--dist', default=os.path.join(ROOT, 'dist'))
    p.add_argument('--out', default=os.path.join(ROOT, 'results', slug))
    p.add_argument('--step', type=float, default=scenario['step'], help='communication step h [s]')
    p.add_argument('--t-end', type=float, default=scenario['stop_time'], help='duration from the start time [s]')
    p.add_argument('--start-time', type=float, default=0.0, help='experiment start time t_0 [s] (the motion starts there)')
    p.add_argument('--no-plots', action='store_true')
    p.add_argument('--dpi', type=float, default=120, help='resolution of the PNG figures')
    a = p.parse_args(argv)
    summary = run_scenario(scenario, a.dist, a.out, a.step, t_end=a.t_end, plots=not a.no_plots,
                           start_time=a.start_time, dpi=a.dpi, **options)
    print_table(f'{name} (h = {a.step:g} s)', summary)
    return summary


def main(argv=None):
    return scenario_main(SCENARIO, argv)


if __name__ == '__main__':
    main()
