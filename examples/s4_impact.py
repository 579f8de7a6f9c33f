#!/usr/bin/env python3
"""S4-impact (shared/design/scenarios.md): the rigid thesis arm from q = [90, −90, 0] deg (tip (2, 1)) along the
circle (4.7.2) at ω = 1 rad/s, which dips below the floor y ≤ 0 after t = π/2 (at (2, 0)); a Hunt–Crossley
floor with k = 1e5 or 1e6 N/m and c = 0.2 s/m. The augmented simplified impedance controller (ρ = 1), which
uses the self-motion to meet the floor with the smallest effective mass, against the conventional impedance
controller with ρ = 5 and ρ = 10, K fixed or K, B scaled by ρ (thesis figures 4.8–4.26).

    python examples/s4_impact.py [--dist dist] [--out results/s4_impact] [--step 1e-3] [--t-end 2.8] [--start-time 0]

Writes results/s4_impact/{<case>.csv, <case>.png, summary.json} and prints a table.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _scenario import label_panels, load_scenario, plot_arm_path, save_csv, scenario_simulation  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
N = 3


def record_list():
    rec = ['traj.xd[1]', 'traj.xd[2]', 'plant.tip[1]', 'plant.tip[2]', 'plant.tip_velocity[1]', 'plant.tip_velocity[2]',
           'plant.contact_force[1]', 'plant.contact_force[2]', 'plant.peak_contact_force', 'plant.penetration']
    rec += [f'plant.q[{i}]' for i in range(1, N + 1)]
    rec += [f'ctrl.tau[{i}]' for i in range(1, N + 1)]
    rec += ['ctrl.L', 'ctrl.z[1]', 'ctrl.contact_angle', 'ctrl.cond_Ja', 'ctrl.damping']
    return rec


def metrics(data, stiffness):
    """The S4 figures, from the plant's outputs (the controller's own diagnostics only for L)."""
    inside = data['plant.penetration'] > 0.0
    if not inside.any():
        return {'contact_angle_deg': None, 'peak_force_N': 0.0, 'rebound_m': 0.0, 'separations': 0,
                'peak_abs_tau_Nm': [float(x) for x in np.abs(np.column_stack([data[f'ctrl.tau[{i}]'] for i in range(1, N + 1)])).max(axis=0)]}
    first = int(np.argmax(inside))
    leaves = np.flatnonzero(inside[first:-1] & ~inside[first + 1:])
    end_of_first = first + int(leaves[0]) + 1 if len(leaves) else len(inside)
    q = np.column_stack([data[f'plant.q[{i}]'] for i in range(1, N + 1)])
    theta_last = q[first].sum()
    # Angle between the last link and the floor, positive with the link pointing into it.
    contact_angle = np.degrees(np.arcsin(np.clip(-np.sin(theta_last), -1.0, 1.0)))
    # The first impact's peak, from the plant's in-step maximum (independent of the step).
    peak = float(data['plant.peak_contact_force'][first:end_of_first + 1].max())
    before = max(first - 1, 0)
    approach_speed = float(-data['plant.tip_velocity[2]'][before])
    effective_mass = float(data['ctrl.L'][before])
    tau = np.column_stack([data[f'ctrl.tau[{i}]'] for i in range(1, N + 1)])
    return {
        'contact_angle_deg': float(contact_angle),
        'peak_force_N': peak,
        'rebound_m': float(max(data['plant.tip[2]'][first:].max(), 0.0)),
        'separations': int(len(leaves)),
        'peak_abs_tau_Nm': [float(x) for x in np.abs(tau).max(axis=0)],
        'first_contact_s': float(data['time'][first] - data['time'][0]),   # since the start
        'approach_speed_mps': approach_speed,
        'L_at_contact_kg': effective_mass,
        # An undamped mass L meeting a spring k at speed v: F = v·sqrt(k·L).
        'impact_estimate_N': approach_speed * float(np.sqrt(stiffness * effective_mass)),
    }


def plot_case(data, out_dir, case, title, snapshot_every=0.2, dpi=100):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    t = data['time']
    q = np.column_stack([data[f'plant.q[{i}]'] for i in range(1, N + 1)])
    fig, axes = plt.subplots(2, 3, figsize=(15, 8))
    ax = axes[0, 0]
    ax.axhspan(-0.4, 0.0, color='tan', alpha=0.5)
    plot_arm_path(ax, data, q, np.ones(N), snapshot_every)
    ax.set_title('arm every %g s, floor y ≤ 0' % snapshot_every)
    ax.legend(fontsize=8)
    axes[0, 1].plot(t, data['plant.tip[1]'], label='x')
    axes[0, 1].plot(t, data['plant.tip[2]'], label='y')
    axes[0, 1].plot(t, data['traj.xd[1]'], 'k:', lw=0.8)
    axes[0, 1].plot(t, data['traj.xd[2]'], 'k:', lw=0.8)
    for i in range(N):
        axes[0, 2].plot(t, np.degrees(q[:, i]), label=f'q{i + 1}')
        axes[1, 0].plot(t, data[f'ctrl.tau[{i + 1}]'], label=f'joint {i + 1}')
    axes[1, 1].plot(t, data['plant.contact_force[2]'], label='normal force (sampled)')
    axes[1, 1].plot(t, data['plant.peak_contact_force'], lw=0.8, label='peak within the step')
    axes[1, 2].plot(t, data['ctrl.L'], label='L [kg]')
    axes[1, 2].plot(t, data['ctrl.contact_angle'] * 180 / np.pi, label='link 3 angle [deg]')
    label_panels(axes.flat[1:], ['tip position [m]', 'joint angles [deg]', 'torque [N·m]', 'contact force [N]', 'L and contact angle'])
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, f'{case}.png'), dpi=dpi)
    plt.close(fig)


def run(dist, out_dir, step, t_end=None, cases=None, plots=True, csv=True, start_time=0.0, dpi=100):
    """Runs the cases from the experiment start time start_time for t_end (the scenario's
    stop_time unless given)."""
    scenario = load_scenario('s4_impact')
    cases = list(scenario['case']) if cases is None else cases
    t_end = scenario['stop_time'] if t_end is None else t_end
    os.makedirs(out_dir, exist_ok=True)
    summary = {}
    for case in cases:
        stiffness = scenario['case'][case]['plant']['surface.stiffness']
        sim = scenario_simulation(scenario, dist, case=case, step=step, start_time=start_time)
        data = sim.run(start_time + t_end, record_list(), label=f'S4 {case}')
        summary[case] = metrics(data, stiffness)
        if csv:
            save_csv(os.path.join(out_dir, f'{case}.csv'), data)
        if plots:
            plot_case(data, out_dir, case, f'S4-impact, {case} (h = {step:g} s)', dpi=dpi)
    with open(os.path.join(out_dir, 'summary.json'), 'w') as f:
        json.dump(summary, f, indent=2)
    return summary


def print_table(title, summary):
    print(f"\n{title}")
    print(f"{'case':18s} {'angle [deg]':>12s} {'peak F [N]':>12s} {'v·sqrt(kL)':>12s} {'rebound [m]':>12s} {'separations':>12s}  max|tau| [N.m]")
    for case, m in summary.items():
        angle = m['contact_angle_deg']
        print(f"{case:18s} {angle if angle is not None else float('nan'):12.3f} {m['peak_force_N']:12.2f} "
              f"{m.get('impact_estimate_N', float('nan')):12.2f} {m['rebound_m']:12.3e} {m['separations']:12d}  "
              f"{np.round(m['peak_abs_tau_Nm'], 1).tolist()}")


def main(argv=None):
    p = argparse.ArgumentParser(description='S4-impact: augmented simplified impedance control vs conventional impedance')
    p.add_argument('--dist', default=os.path.join(ROOT, 'dist'))
    p.add_argument('--out', default=os.path.join(ROOT, 'results', 's4_impact'))
    p.add_argument('--step', type=float, default=1e-3)
    p.add_argument('--t-end', type=float, default=None)
    p.add_argument('--case', action='append', help='run only these cases (repeatable)')
    p.add_argument('--start-time', type=float, default=0.0, help='experiment start time t_0 [s] (the motion starts there)')
    p.add_argument('--no-plots', action='store_true')
    p.add_argument('--dpi', type=float, default=100, help='resolution of the PNG figures')
    a = p.parse_args(argv)
    summary = run(a.dist, a.out, a.step, a.t_end, a.case, plots=not a.no_plots, start_time=a.start_time, dpi=a.dpi)
    print_table(f'S4-impact (h = {a.step:g} s)', summary)
    return summary


if __name__ == '__main__':
    main()
