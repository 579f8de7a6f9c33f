#!/usr/bin/env python3
"""The figure gallery: regenerates the thesis-style figures of every scenario, the study plots and
an animation of the arm on S5-ellipse into examples/figures/ (committed; the README shows them).

    python examples/gallery.py [--dist dist] [--out examples/figures] [--dpi 90] [--only NAME ...]
    ./dev figures                # builds the FMUs into dist/ first

- SCENARIO_FIGURES: each entry runs one scenario script (examples/s5_line.py, …) into a scratch
  directory and takes the PNGs it drew, as <entry>_<png> (s5_line_hybrid_path.png, …).
- STUDY_PLOTS: the studies of examples/sweep.py. Each entry first brings its results up to date
  (``sweep.py <study> --resume``: nothing to do when they are complete and were made by these
  FMUs; results of other FMUs or settings are refused, removed and the study is run anew), then
  runs ``python examples/sweep.py plot examples/studies/<name>.toml --results <parquet> --out <dir>``
  and takes every PNG it draws (names as the sweep tool chooses them).
- ANIMATION: S5-ellipse, hybrid: the arm's links, the desired and the actual tip path, as a GIF.

Every PNG is re-encoded as a 256-colour palette image without metadata: matplotlib's line plots
have few colours, so this loses nothing visible and takes a third of the size, and the same plot
gives the same bytes (regenerating unchanged figures changes nothing in git).
"""
from __future__ import annotations

import argparse
import glob
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass

import numpy as np

EXAMPLES = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(EXAMPLES)
sys.path.insert(0, EXAMPLES)

DEFAULT_DPI = 90
# A gallery file above its size limit is reported (the README loads every one of them).
SIZE_LIMITS = {'.png': 200_000, '.gif': 2_000_000}


@dataclass(frozen=True)
class ScenarioFigures:
    """One scenario script's run: `name` prefixes its PNGs in the gallery."""
    name: str
    script: str
    options: tuple = ()
    uses_fmus: bool = True

    def command(self, dist: str, work: str, dpi: float) -> list:
        command = [sys.executable, os.path.join(EXAMPLES, self.script), *self.options, '--out', work, '--dpi', str(dpi)]
        return command + (['--dist', dist] if self.uses_fmus else [])


SCENARIO_FIGURES = [
    ScenarioFigures('s5_line', 's5_line.py'),
    ScenarioFigures('s5_ellipse', 's5_ellipse.py'),
    ScenarioFigures('s6_line', 's6_line.py'),
    ScenarioFigures('s6_line_midmass', 's6_line.py', ('--link3-com', '0.5')),
    ScenarioFigures('s4_impact', 's4_impact.py'),
    ScenarioFigures('s4_alpha', 's4_alpha.py', uses_fmus=False),
]


@dataclass(frozen=True)
class StudyPlot:
    """The plots of one study of examples/sweep.py, from its results (a Parquet file, relative to
    the repository unless absolute)."""
    name: str
    results: str

    def study_file(self) -> str:
        return os.path.join(EXAMPLES, 'studies', f'{self.name}.toml')

    def results_file(self) -> str:
        return self.results if os.path.isabs(self.results) else os.path.join(ROOT, self.results)

    def command(self, work: str) -> list:
        return [sys.executable, os.path.join(EXAMPLES, 'sweep.py'), 'plot', self.study_file(),
                '--results', self.results_file(), '--out', work]

    def run_command(self, dist: str, resume: bool) -> list:
        return [sys.executable, os.path.join(EXAMPLES, 'sweep.py'), self.study_file(), '--dist', dist,
                '--out', self.results_file(), '--quiet'] + (['--resume'] if resume else [])


# One line per study whose plots belong in the gallery.
STUDY_PLOTS: list[StudyPlot] = [
    StudyPlot('s5_mismatch', 'results/studies/s5_mismatch.parquet'),
    StudyPlot('s6_gains', 'results/studies/s6_gains.parquet'),
    StudyPlot('step_size', 'results/studies/step_size.parquet'),
]

ANIMATION = 's5_ellipse_arm'


def compact_png(source: str, target: str, colors: int = 256) -> int:
    """Writes `source` as a `colors`-colour palette PNG without metadata; returns its size."""
    from PIL import Image

    with Image.open(source) as image:
        palette = image.convert('RGB').quantize(colors=colors, dither=Image.Dither.NONE)
    palette.save(target, optimize=True)
    return os.path.getsize(target)


def gallery_name(entry: str, png: str) -> str:
    """<entry>_<png>, or <png> alone if it is named after the entry already (s4_alpha.png)."""
    return png if png == f'{entry}.png' or png.startswith(f'{entry}_') else f'{entry}_{png}'


def collect_pngs(work: str, out: str, entry: str | None = None) -> list:
    """Every PNG in `work`, compacted into `out` (named by gallery_name if an entry is given);
    the paths written."""
    written = []
    for source in sorted(glob.glob(os.path.join(work, '*.png'))):
        name = os.path.basename(source)
        target = os.path.join(out, name if entry is None else gallery_name(entry, name))
        compact_png(source, target)
        written.append(target)
    return written


def run_command(command: list) -> None:
    shown = [os.path.relpath(c, ROOT) if os.path.isabs(c) and c.startswith(ROOT + os.sep) else c for c in command]
    print('==', ' '.join(shown), flush=True)
    subprocess.run(command, cwd=ROOT, check=True)


def scenario_figures(entry: ScenarioFigures, dist: str, out: str, dpi: float) -> list:
    with tempfile.TemporaryDirectory(prefix=f'gallery-{entry.name}-') as work:
        run_command(entry.command(dist, work, dpi))
        return collect_pngs(work, out, entry.name)


def update_study(entry: StudyPlot, dist: str) -> None:
    """Completes the study's results on the FMUs in dist; results that another study, other
    settings or other FMUs made are removed and the study runs anew."""
    results = entry.results_file()
    if os.path.exists(results) or os.path.isdir(results + '.parts'):
        try:
            run_command(entry.run_command(dist, resume=True))
            return
        except subprocess.CalledProcessError:
            print(f"note: {entry.name}: the saved results cannot be resumed; running the study anew", flush=True)
            if os.path.exists(results):
                os.remove(results)
            shutil.rmtree(results + '.parts', ignore_errors=True)
    os.makedirs(os.path.dirname(results), exist_ok=True)
    run_command(entry.run_command(dist, resume=False))


def study_plots(entry: StudyPlot, out: str, dist: str | None = None) -> list | None:
    """The study's plots (its results brought up to date first when dist is given), or None
    (with a note) while its results do not exist."""
    if dist is not None and os.path.exists(entry.study_file()):
        update_study(entry, dist)
    for path, what in ((entry.study_file(), 'study file'), (entry.results_file(), 'results')):
        if not os.path.exists(path):
            print(f"note: {entry.name}: no {what} {os.path.relpath(path, ROOT)}; its plots are left as they are")
            return None
    with tempfile.TemporaryDirectory(prefix=f'gallery-{entry.name}-') as work:
        run_command(entry.command(work))
        return collect_pngs(work, out)


# ---------------------------------------------------------------- the animation

def simulate_arm(dist: str, slug: str = 's5_ellipse', case: str = 'hybrid', t_end: float | None = None) -> dict:
    """A scenario run with what the animation draws: x_d, the tip and the link angles."""
    from _scenario import joints_of, load_scenario, scenario_simulation

    scenario = load_scenario(slug)
    n = joints_of(os.path.join(dist, 'FlexArm.fmu'), 'q')
    record = ['traj.xd[1]', 'traj.xd[2]', 'plant.tip[1]', 'plant.tip[2]'] + [f'plant.q[{i}]' for i in range(1, n + 1)]
    sim = scenario_simulation(scenario, dist, case=case)
    return sim.run(scenario['stop_time'] if t_end is None else t_end, record, progress=False)


def joint_positions(q: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """(frames, N + 1, 2): the base and the distal end of every link, q relative joint angles."""
    theta = np.cumsum(q, axis=1)
    ends = np.cumsum(np.stack([lengths * np.cos(theta), lengths * np.sin(theta)], axis=-1), axis=1)
    return np.concatenate([np.zeros((len(q), 1, 2)), ends], axis=1)


def write_arm_animation(data: dict, path: str, title: str, lengths=None, max_frames: int = 240, fps: int = 20,
                        dpi: float = 72) -> int:
    """A GIF of the arm: its links at each frame, the desired path x_d (dashed) and the tip's path
    so far (red). Frames are spread evenly over the run (at most max_frames); returns their number."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    t = np.asarray(data['time'])
    n = sum(1 for key in data if key.startswith('plant.q['))
    q = np.column_stack([data[f'plant.q[{i}]'] for i in range(1, n + 1)])
    lengths = np.ones(n) if lengths is None else np.asarray(lengths, dtype=float)
    frames = np.unique(np.linspace(0, len(t) - 1, min(max_frames, len(t))).round().astype(int))
    arm = joint_positions(q[frames], lengths)
    desired = np.column_stack([data['traj.xd[1]'], data['traj.xd[2]']])
    tip = np.column_stack([data['plant.tip[1]'], data['plant.tip[2]']])
    error = np.linalg.norm(desired - tip, axis=1)

    fig, ax = plt.subplots(figsize=(4.4, 3.8))
    points = np.concatenate([arm.reshape(-1, 2), desired])
    low, high = points.min(axis=0) - 0.15, points.max(axis=0) + 0.15
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])
    ax.set_aspect('equal')
    ax.grid(True, alpha=0.3)
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_title(title, fontsize=10)
    ax.plot(desired[:, 0], desired[:, 1], 'b--', lw=1, label='desired $x_d$')
    (trace,) = ax.plot([], [], 'r-', lw=1.2, label='tip')
    (links,) = ax.plot([], [], '-o', color='0.25', lw=2.5, ms=4, mfc='white')
    ax.plot([0], [0], 'ks', ms=6)
    clock = ax.text(0.02, 0.97, '', transform=ax.transAxes, va='top', fontsize=8)
    ax.legend(loc='lower right', fontsize=7)
    fig.tight_layout()

    def draw(k):
        i = frames[k]
        links.set_data(arm[k, :, 0], arm[k, :, 1])
        trace.set_data(tip[:i + 1, 0], tip[:i + 1, 1])
        clock.set_text(f't = {t[i] - t[0]:5.2f} s   |e_x| = {error[i] * 1e6:6.2f} µm')
        return links, trace, clock

    FuncAnimation(fig, draw, frames=len(frames), blit=False).save(path, writer=PillowWriter(fps=fps), dpi=dpi)
    plt.close(fig)
    return len(frames)


def animation(dist: str, out: str) -> list:
    print(f'== {ANIMATION}: S5-ellipse, hybrid, through examples/_scenario.py', flush=True)
    data = simulate_arm(dist)
    path = os.path.join(out, f'{ANIMATION}.gif')
    write_arm_animation(data, path, 'S5-ellipse, hybrid Cartesian–joint control')
    return [path]


# ---------------------------------------------------------------- command line

def names() -> list:
    return [e.name for e in SCENARIO_FIGURES] + [ANIMATION] + [s.name for s in STUDY_PLOTS]


def main(argv=None) -> list:
    p = argparse.ArgumentParser(description='Regenerates the figure gallery (examples/figures)')
    p.add_argument('--dist', default=os.path.join(ROOT, 'dist'), help='directory of the built FMUs')
    p.add_argument('--out', default=os.path.join(EXAMPLES, 'figures'))
    p.add_argument('--dpi', type=float, default=DEFAULT_DPI)
    p.add_argument('--only', action='append', choices=names(), help='regenerate only these (repeatable)')
    a = p.parse_args(argv)
    chosen = set(a.only or names())
    os.makedirs(a.out, exist_ok=True)
    dist = os.path.abspath(a.dist)
    written = []
    for entry in SCENARIO_FIGURES:
        if entry.name in chosen:
            written += scenario_figures(entry, dist, a.out, a.dpi)
    if ANIMATION in chosen:
        written += animation(dist, a.out)
    for entry in STUDY_PLOTS:
        if entry.name in chosen:
            written += study_plots(entry, a.out, a.dist) or []
    print(f'\n{len(written)} files in {os.path.relpath(a.out, ROOT)}:')
    for path in written:
        size, limit = os.path.getsize(path), SIZE_LIMITS.get(os.path.splitext(path)[1], 0)
        print(f"  {os.path.basename(path):44s} {size / 1e3:7.1f} kB{'   (above the size limit)' if size > limit else ''}")
    return written


if __name__ == '__main__':
    main()
