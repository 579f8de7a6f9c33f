#!/usr/bin/env python3
"""Parameter sweeps and Monte Carlo studies of the closed-loop scenarios, on Dask.

    python examples/sweep.py STUDY.toml [--dist dist] [--scheduler tcp://HOST:PORT] [--workers N]
                             [--out results/studies/<study>.parquet] [--resume] [--max-runs N] [--stop-time T]
    python examples/sweep.py plot STUDY.toml [--results results/studies/<study>.parquet] [--out DIR]

A study (examples/studies/*.toml, format in examples/studies/README.md) names a scenario, parameter
axes on the plant, the controller, its model or the step h (a grid, random draws with a seed, or
both), the metrics and the plots. Every run is the closed loop of examples/_scenario.py
(Gauss–Seidel, or its Jacobi master). The study is checked before any run starts.

By default a local dask.distributed cluster runs it, one single-threaded worker process per core;
--scheduler uses an existing cluster (the workers need fmpy, NumPy and tqdm; the FMU files and the
worker modules travel to them in plugins, so no shared file system is needed); --workers 0 runs in this
process, without Dask. Each worker loads each FMU once and resets the instances between runs.

Results: one Parquet row per run (run_id, the axis values, draw for random axes, the metrics,
status 'ok' / 'discard' / 'error', message, wall_time_s, worker). Rows are saved in part files
next to the output as they arrive, and merged into it when the study is complete; --resume
continues an interrupted study (runs already saved are not run again) and refuses results that
another study, other settings or other FMUs made.
"""
from __future__ import annotations

import argparse
import glob
import json
import logging
import math
import os
import shutil
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _scenario  # noqa: E402
import _sweep_task  # noqa: E402
import _sweep_worker  # noqa: E402
from _study import Study, StudyError, load_study  # noqa: E402
from _sweep_worker import FMUPlugin, FMUStore  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FIXED_COLUMNS = ('run_id', 'status', 'message', 'wall_time_s', 'worker')
FLUSH_ROWS, FLUSH_SECONDS = 16, 5.0
TASK_FILE = os.path.abspath(_sweep_task.__file__)   # before an upload to a local scheduler reloads it from elsewhere


# ----------------------------------------------------------------------------------------- results

class Results:
    """A study's rows: the Parquet file `out` once the study is complete; while it runs, part files
    in `out.parts/`, each written whole (temporary name, then renamed) as rows arrive. A run id is
    stored once: rows already saved are skipped. Each file records the study's fingerprint."""

    def __init__(self, out: str, study: Study, resume: bool):
        self.out = out
        self.parts = out + '.parts'
        self.study = study
        self.buffer = []
        self.last_flush = time.monotonic()
        existing = read_rows(out, fingerprint=study.fingerprint, what=f"{study.path}")
        if existing is not None and not resume:
            raise StudyError(f"{out} already holds {len(existing)} row(s) of this study: --resume continues it "
                             f"(or remove {out} and {self.parts})")
        self.saved = set() if existing is None else set(int(i) for i in existing['run_id'])
        self.next_part = 1 + max([int(os.path.basename(p)[5:10]) for p in self._part_files()] or [0])

    def _part_files(self):
        return sorted(glob.glob(os.path.join(self.parts, 'part-*.parquet')))

    def add(self, row: dict) -> bool:
        """Keeps the row unless its run is already saved; False for a duplicate."""
        if row['run_id'] in self.saved:
            return False
        self.saved.add(row['run_id'])
        self.buffer.append(row)
        if len(self.buffer) >= FLUSH_ROWS or time.monotonic() - self.last_flush >= FLUSH_SECONDS:
            self.flush()
        return True

    def flush(self):
        if self.buffer:
            os.makedirs(self.parts, exist_ok=True)
            _write(os.path.join(self.parts, f'part-{self.next_part:05d}.parquet'), self._frame(self.buffer), self.study)
            self.next_part += 1
            self.buffer = []
        self.last_flush = time.monotonic()

    def finish(self):
        """Flushes; when every run is saved, merges everything into `out` (sorted by run id)."""
        self.flush()
        if len(self.saved) < len(self.study.runs):
            return False
        rows = read_rows(self.out, fingerprint=self.study.fingerprint, what=self.study.path)
        _write(self.out, rows.sort_values('run_id').reset_index(drop=True), self.study)
        shutil.rmtree(self.parts, ignore_errors=True)
        return True

    def _frame(self, rows):
        import pandas as pd

        columns = ['run_id'] + [a.name for a in self.study.axes] + (['draw'] if any(a.distribution for a in self.study.axes) else [])
        columns += self.study.metrics + ['status', 'message', 'wall_time_s', 'worker']
        frame = pd.DataFrame(rows, columns=columns)
        frame['run_id'] = frame['run_id'].astype('int64')
        for m in self.study.metrics + ['wall_time_s']:
            frame[m] = frame[m].astype('float64')
        for c in ('status', 'message', 'worker'):
            frame[c] = frame[c].astype(str)
        return frame


def _write(path: str, frame, study: Study):
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(frame, preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta[b'flexarm.study'] = json.dumps({'study': os.path.abspath(study.path), 'name': study.name,
                                         'fingerprint': study.fingerprint, 'runs': len(study.runs)}).encode()
    tmp = f'{path}.tmp-{os.getpid()}'
    pq.write_table(table.replace_schema_metadata(meta), tmp)
    os.replace(tmp, path)


def read_rows(out: str, fingerprint: str | None = None, what: str = ''):
    """Every saved row of the study whose output is `out` (the merged file and any part files),
    one per run id; None when there is none. With fingerprint, files another study, other
    settings or other FMUs wrote are refused."""
    import pandas as pd
    import pyarrow.parquet as pq

    files = ([out] if os.path.exists(out) else []) + sorted(glob.glob(os.path.join(out + '.parts', 'part-*.parquet')))
    if not files:
        return None
    frames = []
    for f in files:
        table = pq.read_table(f)
        meta = json.loads((table.schema.metadata or {}).get(b'flexarm.study', b'{}'))
        if fingerprint is not None and meta.get('fingerprint') != fingerprint:
            raise StudyError(f"{f} was written by another study or with other settings or FMUs ({meta.get('study', '?')}); "
                             f"it cannot be resumed as {what}: use another --out or remove it")
        frames.append(table.to_pandas())
    rows = pd.concat(frames, ignore_index=True)
    # A crash between merging and removing the parts leaves rows twice: they are the same rows.
    return rows.drop_duplicates('run_id', keep='first').sort_values('run_id').reset_index(drop=True)


def fingerprints(out: str) -> set:
    """The study fingerprints recorded in the output's files."""
    import pyarrow.parquet as pq

    files = ([out] if os.path.exists(out) else []) + sorted(glob.glob(os.path.join(out + '.parts', 'part-*.parquet')))
    return {json.loads((pq.read_schema(f).metadata or {}).get(b'flexarm.study', b'{}')).get('fingerprint') for f in files}


def default_out(study: Study) -> str:
    return os.path.join(ROOT, 'results', 'studies', f'{study.slug}.parquet')


# ------------------------------------------------------------------------------------------ running

def run_study(study: Study, out: str, scheduler: str | None = None, workers: int | None = None, resume: bool = False,
              max_runs: int | None = None, run_ids=None, client=None, on_row=None, progress: bool = True):
    """Runs the study's runs not saved yet (those of run_ids only, when given; at most max_runs of
    them) and returns every saved row (a DataFrame). workers=0: serially in this process; client:
    an existing dask.distributed Client; scheduler: the address of a cluster; otherwise a local
    cluster of `workers` processes (default: one per core). on_row(row) is called for each new row
    after it is kept (an exception there stops the study; the rows so far are saved)."""
    from tqdm import tqdm

    results = Results(out, study, resume)
    wanted = study.runs if run_ids is None else [study.runs[i] for i in run_ids]
    pending = [r for r in wanted if r['run_id'] not in results.saved]
    if max_runs is not None:
        pending = pending[:max_runs]
    bar = tqdm(total=len(pending), desc=study.name, unit='run', disable=not progress or not pending, smoothing=0.1)
    counts = {}

    def consume(row):
        if results.add(row):
            counts[row['status']] = counts.get(row['status'], 0) + 1
            bar.update(1)
            bar.set_postfix({k: v for k, v in sorted(counts.items())}, refresh=False)
            if on_row is not None:
                on_row(row)

    try:
        if not pending:
            pass
        elif workers == 0 and client is None and scheduler is None:
            _run_serial(study, pending, consume)
        else:
            _run_dask(study, pending, consume, scheduler, workers, client)
    finally:
        bar.close()
        complete = results.finish()
    rows = read_rows(out, fingerprint=study.fingerprint, what=study.path)
    return rows, complete


def _run_serial(study, pending, consume):
    store = FMUStore(study.files)
    try:
        for spec in pending:
            consume(store.run(spec))
    finally:
        store.close()


def _run_dask(study, pending, consume, scheduler, workers, client):
    from distributed import Client, LocalCluster, as_completed
    from distributed.diagnostics.plugin import SchedulerUploadFile, UploadFile
    from distributed.scheduler import KilledWorker

    own = []
    if client is None:
        if scheduler is not None:
            client = Client(scheduler)
        else:
            cluster = LocalCluster(n_workers=workers or os.cpu_count(), threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.ERROR)
            own.append(cluster)
            client = Client(cluster)
        own.insert(0, client)
    futures = []
    try:
        # The worker code and the FMUs go to every worker, also to workers that join later; the
        # scheduler, which unpickles the tasks, gets the task's module only. (Not
        # client.upload_file: it loads every file into the scheduler, which is this process for a
        # local cluster, and would replace our own modules there.)
        task_file = TASK_FILE
        client.register_plugin(SchedulerUploadFile(task_file), name='flexarm-_sweep_task.py')
        for path in (task_file, _scenario.__file__, _sweep_worker.__file__):
            client.register_plugin(UploadFile(path), name=f'flexarm-{os.path.basename(path)}')
        name = f'flexarm-fmus-{study.fingerprint[:16]}'
        client.register_plugin(FMUPlugin(study.files, name), name=name)
        keys = [f'{study.slug}-{study.fingerprint[:10]}-run-{spec["run_id"]}-{time.time_ns()}' for spec in pending]
        # Looked up now: for a scheduler in this process, the upload has just reloaded the module.
        futures = client.map(_sweep_task.run_on_worker, pending, plugin_name=name, key=keys, retries=1)
        by_key = {f.key: spec for f, spec in zip(futures, pending)}
        for future, result in as_completed(futures, with_results=True, raise_errors=False):
            if future.status == 'error':
                spec = by_key[future.key]
                exc = result[1] if isinstance(result, tuple) else result
                if not isinstance(exc, KilledWorker):
                    # The run itself never raises: this is the cluster failing, for every run alike.
                    raise StudyError(f"run {spec['run_id']} failed on the cluster: {type(exc).__name__}: {exc}") from exc
                # Each worker that ran it died: the run's row says so, the study goes on.
                result = {'run_id': spec['run_id'], **spec['params'], **{m: math.nan for m in study.metrics},
                          'status': 'error', 'message': f'{type(exc).__name__}: {exc}', 'wall_time_s': math.nan,
                          'worker': ''}
            consume(result)
            future.release()
    finally:
        for f in futures:
            f.cancel()
        for thing in own:
            thing.close()


# ---------------------------------------------------------------------------------------- plotting

def _axis_values(study, name):
    return study.axis(name).values


def _fmt(x):
    """An axis value as a tick label: three significant digits, no exponent below 1e5."""
    if isinstance(x, str):
        return x
    if x != 0 and (abs(x) >= 1e5 or abs(x) < 1e-3):
        return f'{x:.3g}'
    if abs(x) >= 100:
        return f'{x:.0f}'
    return f'{x:.3g}'


def _tolerated(values, z, threshold, nominal_index):
    """The interval around values[nominal_index] where z ≤ threshold, its ends interpolated in
    log z between the last grid value inside and the first outside; (low, high, low_on_grid, high_on_grid)."""
    if not (z[nominal_index] <= threshold):
        return None

    def edge(step):
        i = nominal_index
        while 0 <= i + step < len(values) and z[i + step] <= threshold:
            i += step
        j = i + step
        if not (0 <= j < len(values)):
            return values[i], values[i], True          # the grid's end: at least that much
        if not np.isfinite(z[j]):
            return values[i], values[i], False
        a, b = math.log(max(z[i], 1e-300)), math.log(z[j])
        f = (math.log(threshold) - a) / (b - a) if b != a else 0.0
        return values[i] + f * (values[j] - values[i]), values[i], False

    low, low_grid, low_end = edge(-1)
    high, high_grid, high_end = edge(+1)
    return low, high, low_grid, high_grid, low_end, high_end


def plot_heatmap(study, rows, spec, out_dir):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm, Normalize

    x, y, value = spec['x'], spec['y'], spec['value']
    facet = spec.get('facet')
    threshold = spec.get('threshold')
    xs, ys = _axis_values(study, x), _axis_values(study, y)
    facets = _axis_values(study, facet) if facet else [None]
    grids = {}
    for f in facets:
        sel = rows if f is None else rows[rows[facet] == f]
        z = np.full((len(ys), len(xs)), np.nan)
        for _, r in sel.iterrows():
            if r['status'] == 'ok':
                z[ys.index(r[y]), xs.index(r[x])] = r[value]
        grids[f] = z
    finite = np.concatenate([g[np.isfinite(g)] for g in grids.values()]) if grids else np.array([])
    log = spec.get('log', False)
    if finite.size:
        lo, hi = float(finite.min()), float(finite.max())
        norm = LogNorm(vmin=max(lo, hi * 1e-12), vmax=hi) if log and lo > 0 else Normalize(vmin=lo, vmax=hi)
    else:
        norm = Normalize()
    fig, axes = plt.subplots(1, len(facets), figsize=(1.2 + 5.2 * len(facets), 4.8), squeeze=False, layout='constrained')
    image = None
    lines = []
    for ax, f in zip(axes[0], facets):
        z = grids[f]
        image = ax.pcolormesh(np.arange(len(xs) + 1) - 0.5, np.arange(len(ys) + 1) - 0.5, np.ma.masked_invalid(z),
                              norm=norm, cmap=spec.get('cmap', 'viridis'), shading='flat')
        failed = np.argwhere(~np.isfinite(z))
        if failed.size:
            ax.scatter(failed[:, 1], failed[:, 0], marker='x', color='red', s=25, label='failed run')
            ax.legend(loc='upper right', fontsize=7)
        if threshold is not None:
            _outline(ax, np.isfinite(z) & (z <= threshold))
        step_x = max(1, len(xs) // 9)
        step_y = max(1, len(ys) // 9)
        ax.set_xticks(range(0, len(xs), step_x), [_fmt(v) for v in xs[::step_x]], rotation=45, fontsize=8)
        ax.set_yticks(range(0, len(ys), step_y), [_fmt(v) for v in ys[::step_y]], fontsize=8)
        ax.set_xlabel(study.axis(x).label)
        ax.set_ylabel(study.axis(y).label)
        ax.set_title(f'{facet} = {f}' if f is not None else value, fontsize=10)
        lines += _heatmap_summary(study, spec, f, xs, ys, z)
    fig.colorbar(image, ax=axes[0].tolist(), label=spec.get('value_label', value))
    fig.suptitle(spec.get('title', study.name), fontsize=11)
    path = os.path.join(out_dir, spec.get('file', f'{study.slug}_{value}.png'))
    fig.savefig(path, dpi=spec.get('dpi', 90))
    plt.close(fig)
    return path, lines


def _outline(ax, inside):
    """The border of the cells marked inside (a grid of bools, rows = y), on the cells' edges: the
    axes are categories, so nothing is drawn between grid values."""
    rows, cols = inside.shape
    segments = []
    for i in range(rows):
        for j in range(cols):
            if not inside[i, j]:
                continue
            if i == 0 or not inside[i - 1, j]:
                segments.append([(j - 0.5, i - 0.5), (j + 0.5, i - 0.5)])
            if i == rows - 1 or not inside[i + 1, j]:
                segments.append([(j - 0.5, i + 0.5), (j + 0.5, i + 0.5)])
            if j == 0 or not inside[i, j - 1]:
                segments.append([(j - 0.5, i - 0.5), (j - 0.5, i + 0.5)])
            if j == cols - 1 or not inside[i, j + 1]:
                segments.append([(j + 0.5, i - 0.5), (j + 0.5, i + 0.5)])
    from matplotlib.collections import LineCollection
    ax.add_collection(LineCollection(segments, colors='white', linewidths=1.6))


def _heatmap_summary(study, spec, f, xs, ys, z):
    """Text: the grid's extremes and, with a threshold, the cells within it and the tolerated
    range along each axis through the axes' zero (the nominal point of an error axis)."""
    value, threshold = spec['value'], spec.get('threshold')
    head = f"{study.slug}, {spec.get('facet')} = {f}:" if f is not None else f"{study.slug}:"
    finite = z[np.isfinite(z)]
    out = [f"{head} {value} from {finite.min():.3e} to {finite.max():.3e} ({np.isfinite(z).sum()} ok runs of {z.size})"
           if finite.size else f"{head} no ok run"]
    if threshold is None or not finite.size:
        return out
    inside = int((z <= threshold).sum())
    out.append(f"  {inside} of {z.size} cells have {value} <= {_fmt(threshold)}")
    for name, values, other, other_values, line in (
            (spec['x'], xs, spec['y'], ys, lambda j: z[j, :]),
            (spec['y'], ys, spec['x'], xs, lambda j: z[:, j])):
        if 0 in values and 0 in other_values:
            interval = _tolerated(values, line(other_values.index(0)), threshold, values.index(0))
            if interval is None:
                out.append(f"  along {name} (at {other} = 0): already above {_fmt(threshold)} at 0")
                continue
            low, high, low_grid, high_grid, low_end, high_end = interval
            out.append(f"  along {name} (at {other} = 0): {value} <= {_fmt(threshold)} from "
                       f"{'<= ' if low_end else '~'}{low:+.4g} to {'>= ' if high_end else '~'}{high:+.4g} "
                       f"(interpolated; on the grid {low_grid:+g} .. {high_grid:+g})")
    return out


def plot_lines(study, rows, spec, out_dir):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    x, y = spec['x'], spec['y']
    group, facet = spec.get('group'), spec.get('facet')
    groups = _axis_values(study, group) if group else [None]
    facets = _axis_values(study, facet) if facet else [None]
    from matplotlib.ticker import NullFormatter

    fig, axes = plt.subplots(1, len(facets), figsize=(1 + 5.5 * len(facets), 4.4), squeeze=False, sharey=True,
                             layout='constrained')
    lines = []
    for ax, f in zip(axes[0], facets):
        for g in groups:
            sel = rows[rows['status'] == 'ok']
            if f is not None:
                sel = sel[sel[facet] == f]
            if g is not None:
                sel = sel[sel[group] == g]
            if sel.empty:
                continue
            stats = sel.groupby(x)[y].agg(['median', 'min', 'max', 'count']).sort_index()
            xv = stats.index.to_numpy(dtype=float)
            label = f'{g}' if g is not None else y
            slope = None
            if spec.get('slope', False) and len(xv) >= 2 and (stats['median'] > 0).all():
                slope = float(np.polyfit(np.log(xv), np.log(stats['median'].to_numpy()), 1)[0])
                label += f' (slope {slope:.2f})'
            (line,) = ax.plot(xv, stats['median'], 'o-', label=label)
            if (stats['count'] > 1).any():
                ax.fill_between(xv, stats['min'], stats['max'], color=line.get_color(), alpha=0.25)
            pairs = ', '.join(f'{_fmt(a)}: {b:.3e}' for a, b in zip(xv, stats['median']))
            where = ', '.join(s for s in (f'{facet} = {f}' if f is not None else '', f'{group} = {g}' if g is not None else '') if s)
            lines.append(f"{study.slug}{', ' + where if where else ''}: {y} at {x} = {pairs}"
                         + (f"; log-log slope {slope:.3f}" if slope is not None else ''))
            failed = rows[(rows['status'] != 'ok') & ((rows[facet] == f) if f is not None else True)
                          & ((rows[group] == g) if g is not None else True)]
            for _, r in failed.iterrows():
                lines.append(f"  failed: {x} = {_fmt(r[x])}: {r['status']}: {r['message'][:160]}")
        if spec.get('logx', True):
            ax.set_xscale('log')
            ax.xaxis.set_minor_formatter(NullFormatter())
        if study.axis(x).values is not None:     # a grid axis: a tick at each value
            xv = sorted(set(rows[x]))
            ax.set_xticks(xv, [_fmt(v) for v in xv], rotation=45 if len(xv) > 6 else 0, fontsize=8)
        if spec.get('logy', True):
            ax.set_yscale('log')
        ax.set_xlabel(study.axis(x).label)
        ax.set_ylabel(spec.get('value_label', y))
        ax.grid(True, which='both', alpha=0.3)
        ax.legend(fontsize=8)
        if f is not None:
            ax.set_title(f'{facet} = {f}', fontsize=10)
    fig.suptitle(spec.get('title', study.name), fontsize=11)
    path = os.path.join(out_dir, spec.get('file', f'{study.slug}_{y}.png'))
    fig.savefig(path, dpi=spec.get('dpi', 90))
    plt.close(fig)
    return path, lines


PLOTS = {'heatmap': plot_heatmap, 'lines': plot_lines}


def plot_study(study: Study, rows, out_dir: str):
    """Every [[plot]] of the study as PNG in out_dir; returns [(path, summary lines)]."""
    os.makedirs(out_dir, exist_ok=True)
    made = []
    for spec in study.plots:
        kind = spec.get('kind')
        if kind not in PLOTS:
            raise StudyError(f"{study.path}: plot kind {kind!r}: one of {', '.join(PLOTS)}")
        for key in [k for k in ('x', 'y', 'group', 'facet') if k in spec and not (kind == 'lines' and k == 'y')]:
            axis = study.axis(spec[key])
            if axis.values is None and (kind == 'heatmap' or key in ('group', 'facet')):
                raise StudyError(f"{study.path}: plot {kind}: {key} = {axis.name!r} is a random axis; "
                                 f"{'a heat map needs grid axes' if kind == 'heatmap' else 'groups and facets need grid axes'}")
        value = spec.get('value' if kind == 'heatmap' else 'y')
        if value not in study.metrics:
            raise StudyError(f"{study.path}: plot of {value!r}: not one of the study's metrics ({', '.join(study.metrics)})")
        made.append(PLOTS[kind](study, rows, spec, out_dir))
    return made


# -------------------------------------------------------------------------------------------- CLI

def run_main(argv):
    p = argparse.ArgumentParser(prog='sweep.py', description='Runs a study (examples/studies/*.toml).')
    p.add_argument('study', help='study file, or the name of one in examples/studies')
    p.add_argument('--dist', default=os.environ.get('FLEXARM_DIST', os.path.join(ROOT, 'dist')), help='directory of the built .fmu files')
    p.add_argument('--scheduler', help='address of a running dask scheduler, e.g. tcp://10.0.0.5:8786')
    p.add_argument('--workers', type=int, help='local cluster size (default: one per core); 0 = no Dask, in this process')
    p.add_argument('--out', help='Parquet file (default results/studies/<study>.parquet)')
    p.add_argument('--resume', action='store_true', help='continue a study interrupted before; runs already saved are skipped')
    p.add_argument('--max-runs', type=int, help='run at most this many of the runs not saved yet, then stop (--resume continues)')
    p.add_argument('--stop-time', type=float, help="override the study's stop time (a different study: its own results)")
    p.add_argument('--quiet', action='store_true', help='no progress bar')
    a = p.parse_args(argv)
    try:
        study = load_study(a.study, a.dist, stop_time=a.stop_time)
        out = a.out or default_out(study)
        os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
        sizes = ', '.join(f"{ax.name}: {len(ax.values) if ax.values else 'random'}" for ax in study.axes)
        print(f"{study.name}: {len(study.runs)} runs of {study.scenario['name']} ({sizes}) -> {out}")
        start = time.perf_counter()
        rows, complete = run_study(study, out, scheduler=a.scheduler, workers=a.workers, resume=a.resume,
                                   max_runs=a.max_runs, progress=not a.quiet)
    except StudyError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("\ninterrupted: the rows so far are saved; --resume continues", file=sys.stderr)
        return 130
    counts = rows['status'].value_counts().to_dict() if rows is not None else {}
    state = 'complete' if complete else f'{0 if rows is None else len(rows)} of {len(study.runs)} runs saved; --resume continues'
    print(f"{state}: {counts} in {time.perf_counter() - start:.1f} s -> {out if complete else out + '.parts/'}")
    return 0


def plot_main(argv):
    p = argparse.ArgumentParser(prog='sweep.py plot', description="Plots a study's results (PNG).")
    p.add_argument('study')
    p.add_argument('--dist', default=os.environ.get('FLEXARM_DIST', os.path.join(ROOT, 'dist')))
    p.add_argument('--results', help='Parquet file (default results/studies/<study>.parquet; part files of an unfinished study too)')
    p.add_argument('--out', help='directory for the PNG files (default: next to the results)')
    p.add_argument('--stop-time', type=float, help='the stop time the study ran with, if overridden')
    a = p.parse_args(argv)
    try:
        study = load_study(a.study, a.dist, stop_time=a.stop_time, validate=False)
        results = a.results or default_out(study)
        rows = read_rows(results)
        if rows is None:
            raise StudyError(f"no results in {results} (run the study first)")
        if fingerprints(results) != {study.fingerprint}:
            print(f"warning: {results} was made with other settings or FMUs than {study.path} has now", file=sys.stderr)
        for path, lines in plot_study(study, rows, a.out or os.path.dirname(os.path.abspath(results))):
            print(f"wrote {path}")
            for line in lines:
                print(f"  {line}")
    except StudyError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] == 'plot':
        return plot_main(argv[1:])
    if argv and argv[0] == 'run':
        argv = argv[1:]
    return run_main(argv)


if __name__ == '__main__':
    sys.exit(main())
