#!/usr/bin/env python3
"""S6-space (examples/scenarios/s6_space.toml): chapter 6 in space. arm4s6 (examples/robots/arm4s6.urdf:
a base yaw, two pitches and a tilted wrist, joints 1–3 rigid and joint 4 elastic, 10 kg mid-link, no
gravity), from q = [0, 30, 120, −60] deg at rest; the tip follows a straight 3-D line to (−0.5, 0.8,
−0.7) m, nonic over 4 s, then holds 2 s. The chapter-6 controller that resolves the redundancy
(r = 4 − 3 = 1) to cancel the torsion of joint 4 (indirect approach, law 6.4.5) against ξ = 0 with the
motor laws 6.4.5 and 6.4.4.

    python examples/s6_space.py [--dist dist/arm4s6] [--out results/s6_space] [--step 1e-3]

Needs the arm4s6 build: fmu_build --urdf examples/robots/arm4s6.urdf --tip tool0 --out dist/arm4s6.
Writes results/s6_space/{<case>.csv, <case>.png, summary.json} with the planar S6 scripts' figures
(examples/s6_line.py: max |e_x|, peak torsion, max |A|, max |ξ_p|, …), prints the table and how much
lower the compensation's peak torsion is than each baseline's.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np
from fmpy import read_model_description

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _scenario import joints_of, load_scenario, save_csv, scenario_simulation  # noqa: E402
from _spatial import SpatialChain, plot_arm_3d  # noqa: E402
from s6_line import columns, metrics, plot_time_panels, print_table, record_list  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIO = load_scenario('s6_space')   # examples/scenarios/s6_space.toml
TASK = 3


def elastic_joints(plant_fmu: str, n: int):
    """The plant's joint[i].elastic start values: the robot file's drives."""
    start = {v.name: v.start for v in read_model_description(plant_fmu).modelVariables}
    return np.array([str(start[f'joint[{i}].elastic']).lower() in ('true', '1') for i in range(1, n + 1)])


def peak_torsion_deg(case_summary) -> float:
    """The largest |q_m − q_l| over the elastic joints."""
    return max(case_summary['max_abs_torsion_deg'])


def reductions(summary) -> dict:
    """How much lower the compensation's peak torsion is than each baseline's (a fraction)."""
    ours = peak_torsion_deg(summary['compensation'])
    return {f'vs_{law}': 1 - ours / peak_torsion_deg(summary[f'baseline_{law}']) for law in ('645', '644') if f'baseline_{law}' in summary}


def plot_case(data, n, elastic, chain, out_dir, case, title, snapshot_every=1.0, dpi=100):
    """<case>.png: the arm in 3-D with x_d and the tip path, then the planar S6 figure's five time panels."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(16, 9))
    ax = fig.add_subplot(2, 3, 1, projection='3d')
    plot_arm_3d(ax, chain, data, columns(data, 'plant.q', n), snapshot_every)
    ax.view_init(elev=20, azim=120)   # from the far side of the line, which then runs across the view
    ax.set_title('tip path, arm every %g s' % snapshot_every)
    ax.legend(fontsize=8)
    plot_time_panels([fig.add_subplot(2, 3, k) for k in range(2, 7)], data, n, elastic, TASK)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, f'{case}.png'), dpi=dpi)
    plt.close(fig)


def run_scenario(dist, out_dir, step=None, cases=None, t_end=None, plots=True, csv=True, dpi=100, progress=None):
    os.makedirs(out_dir, exist_ok=True)
    t_end = SCENARIO['stop_time'] if t_end is None else t_end
    plant = os.path.join(dist, 'FlexArm.fmu')
    n = joints_of(plant, 'q')
    elastic = elastic_joints(plant, n)
    chain = SpatialChain(plant)
    summary = {}
    for case in (cases or list(SCENARIO['case'])):
        sim = scenario_simulation(SCENARIO, dist, case=case, step=step)
        data = sim.run(t_end, record_list(n, TASK), progress=progress, label=f"{SCENARIO['name']} {case}")
        summary[case] = metrics(data, n, elastic, TASK)
        if csv:
            save_csv(os.path.join(out_dir, f'{case}.csv'), data)
        if plots:
            plot_case(data, n, elastic, chain, out_dir, case, f"{SCENARIO['name']}, {case}", dpi=dpi)
    with open(os.path.join(out_dir, 'summary.json'), 'w') as f:
        json.dump(summary, f, indent=2)
    return summary


def print_reductions(summary):
    for key, value in reductions(summary).items():
        print(f"peak torsion of the compensation {100 * value:.1f} % below xi = 0 with law {key[3]}.{key[4]}.{key[5]}")


def main(argv=None):
    p = argparse.ArgumentParser(description='S6-space: redundancy that cancels the torsion of a 4-joint spatial arm vs the ξ = 0 baselines')
    p.add_argument('--dist', default=os.path.join(ROOT, 'dist', SCENARIO['robot']))
    p.add_argument('--out', default=os.path.join(ROOT, 'results', SCENARIO['slug']))
    p.add_argument('--step', type=float, default=SCENARIO['step'], help='communication step h [s]')
    p.add_argument('--t-end', type=float, default=SCENARIO['stop_time'])
    p.add_argument('--no-plots', action='store_true')
    p.add_argument('--dpi', type=float, default=100)
    a = p.parse_args(argv)
    summary = run_scenario(a.dist, a.out, a.step, t_end=a.t_end, plots=not a.no_plots, dpi=a.dpi)
    print_table(f"{SCENARIO['name']} (h = {a.step:g} s)", summary)
    print_reductions(summary)
    return summary


if __name__ == '__main__':
    main()
