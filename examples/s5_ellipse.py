#!/usr/bin/env python3
"""S5-ellipse (shared/design/scenarios.md): ellipse centre (1.6, 0), semi-axes 0.4 × 0.25, from (2, 0),
clockwise, 2 loops in 10 s (phase rate ramps up over 1 s and down over the last 1 s with nonic
ramps, 4π/9 rad/s between), hold 2 s; hybrid with ξ = −λq, λ = 0.2 s⁻², and the naive baseline
with the same ξ (self-motion drift, thesis figure 5.2).

    python examples/s5_ellipse.py [--dist dist] [--out results/s5_ellipse] [--step 1e-3]
"""
from __future__ import annotations

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _scenario import component, load_scenario  # noqa: E402
from s5_line import scenario_main  # noqa: E402

SCENARIO = load_scenario('s5_ellipse')   # examples/scenarios/s5_ellipse.toml
ELLIPSE_TRAJECTORY = component(SCENARIO, 'traj')['start']
ELLIPSE_CONTROLLERS = {case: overrides['ctrl'] for case, overrides in SCENARIO['case'].items()}


def main(argv=None):
    return scenario_main(SCENARIO, argv, snapshot_every=0.5)


if __name__ == '__main__':
    main()
