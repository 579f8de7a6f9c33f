"""The worker side of examples/sweep.py: one closed-loop run of a study, and the metrics.

A worker process holds an FMUStore: the study's FMU files (sent as bytes, so that no shared file
system is needed) written to its own temporary directory and extracted once, and one set of loaded
units per scenario (_scenario.Units: each FMU's library opened and instantiated once, reset with
fmi2Reset between runs). Under Dask the store lives in a worker plugin (FMUPlugin), which the
scheduler also hands to a worker that joins later, e.g. one restarted after a crash.

A run never raises: a failed FMI call (fmi2Discard, fmi2Error) or any exception becomes a row with
status 'discard' or 'error' and the message; the metrics are then NaN.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import socket
import tempfile
import threading
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
from distributed.diagnostics.plugin import WorkerPlugin
from fmpy import extract

from _scenario import Model, RunFailed, Units, scenario_simulation


# ----------------------------------------------------------------------------------------- metrics

def _tip_error(data) -> np.ndarray:
    """|x_d − tip| at every communication point (the same expression as s5_line.metrics)."""
    ex = np.column_stack([data['traj.xd[1]'] - data['plant.tip[1]'], data['traj.xd[2]'] - data['plant.tip[2]']])
    return np.linalg.norm(ex, axis=1)


def _columns(data, name, n) -> np.ndarray:
    return np.column_stack([data[f'{name}[{i}]'] for i in range(1, n + 1)])


def _tip_record(n):
    return ['traj.xd[1]', 'traj.xd[2]', 'plant.tip[1]', 'plant.tip[2]']


def _torsion_record(n):
    return [f'plant.{s}[{i}]' for s in ('q', 'qm') for i in range(1, n + 1)]


def _torque_record(n):
    return [f'plant.tau[{i}]' for i in range(1, n + 1)]


@dataclass(frozen=True)
class Metric:
    description: str
    record: Callable[[int], list]          # the variables it needs, for n joints
    compute: Callable[[dict, int], float]


METRICS = {
    'max_abs_ex_m': Metric('max over t of |x_d − tip| [m]', _tip_record,
                           lambda d, n: float(_tip_error(d).max())),
    'final_abs_ex_m': Metric('|x_d − tip| at the end [m]', _tip_record,
                             lambda d, n: float(_tip_error(d)[-1])),
    'rms_ex_m': Metric('root mean square over t of |x_d − tip| [m]', _tip_record,
                       lambda d, n: float(np.sqrt(np.mean(_tip_error(d) ** 2)))),
    # A rigid joint's motor angle is its link angle: it adds no torsion.
    'max_torsion_deg': Metric('max over t and joints of |q_m − q| [deg]', _torsion_record,
                              lambda d, n: float(np.degrees(np.abs(_columns(d, 'plant.qm', n) - _columns(d, 'plant.q', n))).max())),
    'final_torsion_deg': Metric('max over joints of |q_m − q| at the end [deg]', _torsion_record,
                                lambda d, n: float(np.degrees(np.abs(_columns(d, 'plant.qm', n)[-1] - _columns(d, 'plant.q', n)[-1])).max())),
    'max_abs_tau_Nm': Metric('max over t and joints of |tau| applied to the plant [N·m]', _torque_record,
                             lambda d, n: float(np.abs(_columns(d, 'plant.tau', n)).max())),
}


def record_for(metrics, n) -> list:
    """The variables the metrics need, each once, in a fixed order."""
    names = []
    for m in metrics:
        for r in METRICS[m].record(n):
            if r not in names:
                names.append(r)
    return names


# ------------------------------------------------------------------------------------------ store

def digest(files: dict) -> str:
    """SHA-256 over the file names and bytes: the FMU set a study ran with."""
    h = hashlib.sha256()
    for name in sorted(files):
        h.update(name.encode() + b'\0' + hashlib.sha256(files[name]).digest())
    return h.hexdigest()


class FMUStore:
    """The study's FMUs in one process: {file name: bytes} written out to a temporary directory and
    extracted once; units loaded once per scenario and reset between runs."""

    def __init__(self, files: dict, parent_dir: str | None = None):
        self.digest = digest(files)
        self.dir = tempfile.mkdtemp(prefix=f'flexarm-sweep-{self.digest[:12]}-', dir=parent_dir)
        self.unzipped = {}
        for name, data in files.items():
            path = os.path.join(self.dir, name)
            with open(path, 'wb') as f:
                f.write(data)
            self.unzipped[name] = extract(path, os.path.join(self.dir, os.path.splitext(name)[0]))
        self.units = {}        # (thread, the scenario's (component, fmu) pairs) -> (Units, {component: variable names})

    def units_for(self, scenario: dict):
        # Per thread: a worker with several threads runs several studies' runs at once, each on
        # its own instances.
        key = (threading.get_ident(),) + tuple((c['name'], c['fmu']) for c in scenario['component'])
        if key not in self.units:
            models = [Model(c['name'], os.path.join(self.dir, f"{c['fmu']}.fmu")) for c in scenario['component']]
            units = Units(models, unzip_dirs={c['name']: self.unzipped[f"{c['fmu']}.fmu"] for c in scenario['component']},
                          echo=False, log_categories=('logStatusWarning',))
            variables = {name: set(inst.vars) for name, inst in units.instances.items()}
            self.units[key] = (units, variables)
        return self.units[key]

    def run(self, spec: dict) -> dict:
        """One run of a study (a spec from _study.Study.runs) as a result row."""
        start = time.perf_counter()
        row = {'run_id': spec['run_id'], **spec['params']}
        metrics = spec['metrics']
        row.update({m: np.nan for m in metrics})
        try:
            units, variables = self.units_for(spec['scenario'])
            sim = scenario_simulation(spec['scenario'], self.dir, starts=spec['starts'], step=spec['step'],
                                      master=spec['master'], variables=variables)
            n = sum(1 for name in variables['plant'] if name.startswith('q[') and name.endswith(']'))
            data = sim.run(spec['stop_time'], record_for(metrics, n), progress=False, units=units, stop_on_warning=False)
            for m in metrics:
                row[m] = METRICS[m].compute(data, n)
            warnings = [f'{name}: {text}' for name, inst in units.instances.items() for status, _, text in inst.log if status == 1]
            row['status'] = 'ok'
            row['message'] = _summary(warnings)
        except RunFailed as e:
            row['status'] = 'discard' if e.status == 'discard' else 'error'
            row['message'] = str(e)
        except Exception as e:   # any failure is this run's row, never the study's end
            row['status'] = 'error'
            row['message'] = f'{type(e).__name__}: {e}'
        row['wall_time_s'] = time.perf_counter() - start
        row['worker'] = f'{socket.gethostname()}:{os.getpid()}'
        return row

    def close(self, free_instances: bool = True):
        """Removes the files; frees the instances and closes the libraries unless free_instances is
        False (a closing worker: a cancelled task may still be inside an FMU call on the worker's
        executor thread, and freeing its instance under it would crash the process)."""
        if free_instances:
            for units, _ in self.units.values():
                units.close()
            self.units = {}
        shutil.rmtree(self.dir, ignore_errors=True)


def _summary(warnings, keep: int = 3) -> str:
    """'N warning(s): the first few distinct messages'."""
    if not warnings:
        return ''
    distinct = list(dict.fromkeys(warnings))
    text = '; '.join(distinct[:keep]) + (f' (+{len(distinct) - keep} more distinct)' if len(distinct) > keep else '')
    return f'{len(warnings)} warning(s): {text}'


class FMUPlugin(WorkerPlugin):
    """Carries the FMU files to every worker (also to one that joins or restarts later) and keeps
    the worker's FMUStore."""

    def __init__(self, files: dict, name: str):
        self.files = files
        self.name = name
        self.store = None

    def setup(self, worker):
        self.store = FMUStore(self.files, parent_dir=worker.local_directory)

    def teardown(self, worker):
        if self.store is not None:
            self.store.close(free_instances=False)
