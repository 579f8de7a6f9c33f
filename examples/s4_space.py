#!/usr/bin/env python3
"""S4-space (examples/scenarios/s4_space.toml): chapter 4 in space. panda_like (examples/robots/panda_like.urdf,
a rigid 7-joint arm of the Panda's proportions) descends along a vertical line and strikes a horizontal table at
0.5 m/s along its normal; a Hunt–Crossley table with k = 1e5 or 1e6 N/m and c = 0.2 s/m. The augmented simplified
impedance controller (ρ = 1), whose self-motion minimises the effective mass L along the normal before contact,
against the conventional impedance controller with ρ = 5 and ρ = 10, K fixed or K, B scaled by ρ: the spatial
counterpart of examples/s4_impact.py, with the same figures.

    python examples/s4_space.py [--dist dist/panda_like] [--out results/s4_space] [--step 1e-3] [--case rho1_k1e5 ...]

Needs the panda_like build: fmu_build --urdf examples/robots/panda_like.urdf --tip tool0 --out dist/panda_like.
The k = 1e6 cases run at h = 0.1 ms (STEPS below), as the planar S4's, unless --step is given.
Writes results/s4_space/{<case>.csv, <case>.png, summary.json} and prints a table.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _scenario import joints_of, label_panels, load_scenario, save_csv, scenario_simulation  # noqa: E402
from _spatial import SpatialChain, plot_arm_3d  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIO = load_scenario('s4_space')   # examples/scenarios/s4_space.toml
TASK = 3
# Communication step of each table stiffness (s): 0.1 ms for k = 1e6, as the planar S4.
STEPS = {1e5: 1e-3, 1e6: 1e-4}


def stiffness_of(case):
    return SCENARIO['case'][case]['plant']['surface.stiffness']


def step_of(case):
    return STEPS[stiffness_of(case)]


def record_list(n, m=TASK):
    """The same list as the Rust master's (examples/master/s4.rs)."""
    axes = lambda prefix: [f'{prefix}[{k}]' for k in range(1, m + 1)]  # noqa: E731
    rec = axes('traj.xd') + axes('plant.tip') + axes('plant.tip_velocity') + axes('plant.contact_force')
    rec += ['plant.peak_contact_force', 'plant.penetration']
    rec += [f'plant.q[{i}]' for i in range(1, n + 1)]
    rec += [f'ctrl.tau[{i}]' for i in range(1, n + 1)]
    rec += ['ctrl.L'] + [f'ctrl.z[{j}]' for j in range(1, n - m + 1)]
    rec += ['ctrl.contact_angle', 'ctrl.cond_Ja', 'ctrl.damping']
    return rec


def table_height():
    plant = next(c for c in SCENARIO['component'] if c['name'] == 'plant')
    return plant['start']['surface.point[3]']


def metrics(data, n, stiffness):
    """The S4 figures of s4_impact.metrics, along the table's normal (0, 0, 1): the first impact's peak from the
    plant's in-step maximum, the approach speed −n·ṗ and L at the sample before contact, v_n·sqrt(k·L); L at the
    start; the last link's angle to the table (the controller's contact_angle) before contact."""
    inside = data['plant.penetration'] > 0.0
    tau = np.column_stack([data[f'ctrl.tau[{i}]'] for i in range(1, n + 1)])
    common = {'L_at_start_kg': float(data['ctrl.L'][0]), 'peak_abs_tau_Nm': [float(x) for x in np.abs(tau).max(axis=0)],
              'max_damping': float(data['ctrl.damping'].max())}
    if not inside.any():
        return {**common, 'contact_angle_deg': None, 'peak_force_N': 0.0, 'rebound_m': 0.0, 'separations': 0}
    first = int(np.argmax(inside))
    leaves = np.flatnonzero(inside[first:-1] & ~inside[first + 1:])
    end_of_first = first + int(leaves[0]) + 1 if len(leaves) else len(inside)
    peak = float(data['plant.peak_contact_force'][first:end_of_first + 1].max())
    before = max(first - 1, 0)
    approach_speed = float(-data['plant.tip_velocity[3]'][before])
    effective_mass = float(data['ctrl.L'][before])
    estimate = approach_speed * float(np.sqrt(stiffness * effective_mass))
    return {
        **common,
        'contact_angle_deg': float(np.degrees(data['ctrl.contact_angle'][before])),
        'peak_force_N': peak,
        'rebound_m': float(max((data['plant.tip[3]'][first:] - table_height()).max(), 0.0)),
        'separations': int(len(leaves)),
        'first_contact_s': float(data['time'][first] - data['time'][0]),
        'approach_speed_mps': approach_speed,
        'L_at_contact_kg': effective_mass,
        # An undamped mass L meeting a spring k at speed v: F = v·sqrt(k·L).
        'impact_estimate_N': estimate,
        'peak_over_estimate': peak / estimate,
    }


def plot_case(data, n, chain, out_dir, case, title, snapshot_every=0.2, dpi=100):
    """<case>.png: the arm in 3-D with the table, the tip height, the joint angles, torques, contact force, L."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    t = data['time']
    q = np.column_stack([data[f'plant.q[{i}]'] for i in range(1, n + 1)])
    xd = np.column_stack([data[f'traj.xd[{k}]'] for k in (1, 2, 3)])
    tip = np.column_stack([data[f'plant.tip[{k}]'] for k in (1, 2, 3)])
    fig = plt.figure(figsize=(15, 8))
    ax = fig.add_subplot(2, 3, 1, projection='3d')
    reach = chain.reach
    plot_arm_3d(ax, chain, data, q, snapshot_every, limits=((-0.5 * reach, 0.5 * reach), (-0.5 * reach, 0.5 * reach), (0, 0.9 * reach)))
    h = table_height()
    corner = tip[0, :2]
    xs, ys = np.meshgrid(corner[0] + np.array([-0.25, 0.25]), corner[1] + np.array([-0.25, 0.25]))
    ax.plot_surface(xs, ys, np.full_like(xs, h), color='tan', alpha=0.4)
    ax.set_title(f'arm every {snapshot_every:g} s, table z = {h:.3f} m')
    ax.legend(fontsize=8)
    axes = [fig.add_subplot(2, 3, k) for k in range(2, 7)]
    axes[0].plot(t, tip[:, 2], label='tip z')
    axes[0].plot(t, xd[:, 2], 'k:', lw=0.8, label='$x_d$ z')
    axes[0].axhline(h, color='tan', label='table')
    for i in range(n):
        axes[1].plot(t, np.degrees(q[:, i]), label=f'q{i + 1}')
        axes[2].plot(t, data[f'ctrl.tau[{i + 1}]'], label=f'joint {i + 1}')
    axes[3].plot(t, data['plant.contact_force[3]'], label='normal force (sampled)')
    axes[3].plot(t, data['plant.peak_contact_force'], lw=0.8, label='peak within the step')
    axes[4].plot(t, data['ctrl.L'], label='L [kg]')
    label_panels(axes, ['tip height [m]', 'joint angles [deg]', 'torque [N·m]', 'contact force [N]', 'effective mass L along the normal'])
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, f'{case}.png'), dpi=dpi)
    plt.close(fig)


def run(dist, out_dir, step=None, t_end=None, cases=None, plots=True, csv=True, dpi=100, progress=None):
    """Runs the cases (all by default) for t_end (the scenario's stop_time unless given), each at its STEPS entry
    unless step is given."""
    cases = list(SCENARIO['case']) if cases is None else cases
    t_end = SCENARIO['stop_time'] if t_end is None else t_end
    os.makedirs(out_dir, exist_ok=True)
    plant = os.path.join(dist, 'FlexArm.fmu')
    n = joints_of(plant, 'q')
    chain = SpatialChain(plant) if plots else None
    summary = {}
    for case in cases:
        h = step if step is not None else step_of(case)
        sim = scenario_simulation(SCENARIO, dist, case=case, step=h)
        data = sim.run(t_end, record_list(n), progress=progress, label=f"{SCENARIO['name']} {case}")
        summary[case] = {**metrics(data, n, stiffness_of(case)), 'step_s': h}
        if csv:
            save_csv(os.path.join(out_dir, f'{case}.csv'), data)
        if plots:
            plot_case(data, n, chain, out_dir, case, f"{SCENARIO['name']}, {case} (h = {h:g} s)", dpi=dpi)
    with open(os.path.join(out_dir, 'summary.json'), 'w') as f:
        json.dump(summary, f, indent=2)
    return summary


def print_table(title, summary):
    print(f"\n{title}")
    print(f"{'case':18s} {'h [s]':>7s} {'peak F [N]':>11s} {'v·sqrt(kL)':>11s} {'ratio':>7s} {'v_n [m/s]':>10s} {'L contact':>10s} {'L start':>8s} "
          f"{'angle':>7s} {'separ.':>6s}")
    for case, m in summary.items():
        if m['contact_angle_deg'] is None:
            print(f"{case:18s} no contact")
            continue
        print(f"{case:18s} {m['step_s']:7.0e} {m['peak_force_N']:11.2f} {m['impact_estimate_N']:11.2f} {m['peak_over_estimate']:7.4f} "
              f"{m['approach_speed_mps']:10.4f} {m['L_at_contact_kg']:10.4f} {m['L_at_start_kg']:8.4f} {m['contact_angle_deg']:7.2f} {m['separations']:6d}")


def main(argv=None):
    p = argparse.ArgumentParser(description='S4-space: augmented simplified impedance control of a rigid 7-joint arm striking a table')
    p.add_argument('--dist', default=os.path.join(ROOT, 'dist', 'panda_like'))
    p.add_argument('--out', default=os.path.join(ROOT, 'results', SCENARIO['slug']))
    p.add_argument('--step', type=float, default=None, help='communication step h [s] of every case (default: STEPS)')
    p.add_argument('--t-end', type=float, default=None)
    p.add_argument('--case', action='append', help='run only these cases (repeatable)')
    p.add_argument('--no-plots', action='store_true')
    p.add_argument('--dpi', type=float, default=100)
    a = p.parse_args(argv)
    summary = run(a.dist, a.out, a.step, a.t_end, a.case, plots=not a.no_plots, dpi=a.dpi)
    print_table(SCENARIO['name'], summary)
    return summary


if __name__ == '__main__':
    main()
