#!/usr/bin/env python3
"""S6-line (shared/design/scenarios.md): joints 1, 2 rigid and joint 3 elastic, from q = [60, −120, 60] deg
(tip (2, 0)) straight to (0, −1) with the nonic law over 4 s, hold 2 s; the chapter-6 controller that
resolves the redundancy to cancel the joint torsion, against ξ = 0 with the motor laws 6.4.5 and 6.4.4.

    python examples/s6_line.py [--link3-com 0.5] [--dist dist] [--out results/s6_line] [--step 1e-3] [--start-time 0]

--link3-com 0.5 runs S6-line-midmass (link 3's mass at 0.5 m from joint 3, in the plant and in the
controller's model), the variant where the scheme acts: on the thesis arm A = [D21 D22] P ≡ 0.
Writes results/<scenario>/{<case>.csv, <case>_*.png, summary.json} and prints a table.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _scenario import label_panels, joints_of, plot_arm_path, load_scenario, save_csv, scenario_simulation  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = ['compensation', 'direct', 'baseline_645', 'baseline_644']


def record_list(n, m=2):
    """What the scripts record for n joints and a tip task of m coordinates (2: planar, 3: in
    space); r = n − m redundant coordinates ξ_p and columns of A. examples/master/s6.rs has the
    same list."""
    rec = [f'traj.xd[{k}]' for k in range(1, m + 1)] + [f'plant.tip[{k}]' for k in range(1, m + 1)]
    for s in ('q', 'qm'):
        rec += [f'plant.{s}[{i}]' for i in range(1, n + 1)]
    for s in ('tau', 'q_md', 'gamma'):
        rec += [f'ctrl.{s}[{i}]' for i in range(1, n + 1)]
    rec += [f'ctrl.xi_p[{k}]' for k in range(1, n - m + 1)]
    rec += [f'ctrl.A[{i},{k}]' for i in range(1, n + 1) for k in range(1, n - m + 1)]
    rec += ['ctrl.damping', 'ctrl.measure']
    return rec


def columns(data, prefix, count):
    return np.column_stack([data[f'{prefix}[{i}]'] for i in range(1, count + 1)])


def metrics(data, n, elastic, m=2):
    ex = np.column_stack([data[f'traj.xd[{k}]'] - data[f'plant.tip[{k}]'] for k in range(1, m + 1)])
    exn = np.linalg.norm(ex, axis=1)
    q, qm = columns(data, 'plant.q', n), columns(data, 'plant.qm', n)
    q_md, tau = columns(data, 'ctrl.q_md', n), columns(data, 'ctrl.tau', n)
    a = np.column_stack([data[f'ctrl.A[{i},{k}]'] for i in range(1, n + 1) for k in range(1, n - m + 1)])
    xi_p = columns(data, 'ctrl.xi_p', n - m)
    torsion = np.degrees(np.abs(qm - q)).max(axis=0)
    return {
        'max_abs_ex_m': float(exn.max()),
        'final_abs_ex_m': float(exn[-1]),
        # The chapter-6 law has no desired link motion (no q_ld generator): no link error.
        'max_abs_link_err_rad': None,
        'final_abs_link_err_rad': None,
        'max_abs_motor_err_rad': float(np.abs(q_md - qm)[:, elastic].max()),
        'max_abs_tau_Nm': [float(x) for x in np.abs(tau).max(axis=0)],
        'max_abs_torsion_deg': [float(torsion[i]) for i in range(n) if elastic[i]],
        'max_abs_A': float(np.abs(a).max()),
        'max_abs_xi_p': float(np.abs(xi_p).max()),
    }


def plot_time_panels(panels, data, n, elastic, m=2):
    """The five time panels of a case's figure: torsion, torque, γ, ξ_p, and α with h."""
    t = data['time']
    q, qm = columns(data, 'plant.q', n), columns(data, 'plant.qm', n)
    tau = columns(data, 'ctrl.tau', n)
    for i in range(n):
        if elastic[i]:
            panels[0].plot(t, np.degrees(qm[:, i] - q[:, i]), label=f'joint {i + 1}')
        panels[1].plot(t, tau[:, i], label=f'joint {i + 1}')
        if elastic[i]:
            panels[2].plot(t, data[f'ctrl.gamma[{i + 1}]'], label=f'γ, joint {i + 1}')
    for k in range(1, n - m + 1):
        panels[3].plot(t, data[f'ctrl.xi_p[{k}]'], label=f'ξ_p[{k}]')
    panels[4].plot(t, data['ctrl.damping'], label='α')
    panels[4].plot(t, data['ctrl.measure'], label='h')
    label_panels(panels, ['torsion $q_m - q_l$ [deg]', 'torque [N·m]', 'γ [rad]', 'ξ_p', 'damping α, measure h'])


def plot_case(data, n, elastic, lengths, out_dir, case, title, snapshot_every=0.5, dpi=100):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    q = columns(data, 'plant.q', n)
    fig, axes = plt.subplots(2, 3, figsize=(15, 8))
    ax = axes[0, 0]
    plot_arm_path(ax, data, q, lengths, snapshot_every)
    ax.set_title('tip path, arm every %g s' % snapshot_every)
    ax.legend(fontsize=8)
    plot_time_panels(list(axes.flat[1:]), data, n, elastic)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, f'{case}.png'), dpi=dpi)
    plt.close(fig)


def run(scenario_name, dist, out_dir, step, plots=True, cases=CASES, csv=True, start_time=0.0, dpi=100):
    """Runs the cases from the experiment start time start_time for the scenario's stop_time."""
    scenario = load_scenario(scenario_name)
    os.makedirs(out_dir, exist_ok=True)
    n = joints_of(os.path.join(dist, 'FlexArm.fmu'), 'q')
    plant_start = {c['name']: c for c in scenario['component']}['plant']['start']
    elastic = np.array([bool(plant_start.get(f'joint[{i}].elastic', True)) for i in range(1, n + 1)])
    lengths = np.array([plant_start.get(f'link[{i}].length', 1.0) for i in range(1, n + 1)])
    summary = {}
    for case in cases:
        sim = scenario_simulation(scenario, dist, case=case, step=step, start_time=start_time)
        data = sim.run(start_time + scenario['stop_time'], record_list(n), label=f"{scenario['name']} {case}")
        summary[case] = metrics(data, n, elastic)
        if csv:
            save_csv(os.path.join(out_dir, f'{case}.csv'), data)
        if plots:
            plot_case(data, n, elastic, lengths, out_dir, case, f"{scenario['name']}, {case}", dpi=dpi)
    with open(os.path.join(out_dir, 'summary.json'), 'w') as f:
        json.dump(summary, f, indent=2)
    return summary


def print_table(title, summary):
    print(f"\n{title}")
    keys = ['max_abs_ex_m', 'final_abs_ex_m', 'max_abs_motor_err_rad', 'max_abs_A', 'max_abs_xi_p']
    print(f"{'case':14s} " + ' '.join(f'{k:>22s}' for k in keys) + '   max torsion [deg]   max|tau| [N.m]')
    for case, m in summary.items():
        print(f"{case:14s} " + ' '.join(f'{m[k]:22.3e}' for k in keys)
              + f"   {np.round(m['max_abs_torsion_deg'], 4).tolist()}   {np.round(m['max_abs_tau_Nm'], 2).tolist()}")


def main(argv=None):
    p = argparse.ArgumentParser(description='S6-line: redundancy that cancels the joint torsion vs the ξ = 0 baselines')
    p.add_argument('--link3-com', type=float, default=1.0, help="link 3's centre of mass from joint 3 [m]: 1 (thesis) or 0.5 (S6-line-midmass)")
    p.add_argument('--dist', default=os.path.join(ROOT, 'dist'))
    p.add_argument('--out', default=None)
    p.add_argument('--step', type=float, default=1e-3)
    p.add_argument('--start-time', type=float, default=0.0, help='experiment start time t_0 [s] (the motion starts there)')
    p.add_argument('--no-plots', action='store_true')
    p.add_argument('--dpi', type=float, default=100, help='resolution of the PNG figures')
    a = p.parse_args(argv)
    if a.link3_com not in (1.0, 0.5):
        p.error('--link3-com: the scenario files define 1.0 (s6_line) and 0.5 (s6_line_midmass)')
    slug = 's6_line' if a.link3_com == 1.0 else 's6_line_midmass'
    out = a.out or os.path.join(ROOT, 'results', slug)
    summary = run(slug, a.dist, out, a.step, plots=not a.no_plots, start_time=a.start_time, dpi=a.dpi)
    print_table(f'{slug} (h = {a.step:g} s)', summary)
    return summary


if __name__ == '__main__':
    main()
