"""Shared fmpy master loop for the scenario scripts (any chapter).

Loads FMI 2.0 Co-Simulation FMUs with fmpy's low-level ``FMU2Slave``, wires outputs to inputs
by name, and runs the master loop of ``docs/scenarios.md``:

  at each communication point t_k, the units are visited in the given order; each unit first
  receives the inputs whose source unit comes *earlier* in the order (feed-forward wiring), so
  that its direct-feedthrough outputs reflect the current values; after all units were visited,
  the remaining (feedback) connections are set — e.g. the controller's torque into the plant —
  then the recorded variables are read, and every unit does ``doStep(t_k, h)``.

With the order [trajectory, plant, controller] this is exactly "read the plant's outputs, set
them and the trajectory's outputs as the controller's inputs, read the torque at once, set it
as the plant's input, step everything": no extra delay of one step.

Initialization follows the same order: each unit leaves initialization mode after its
feed-forward inputs were set from the already initialised units (so a controller can take its
initial state from the plant's initial outputs).

Usage, from a scenario file (examples/scenarios/<slug>.toml, format in examples/scenarios/README.md)::

    from _scenario import load_scenario, scenario_simulation
    scenario = load_scenario('examples/scenarios/s5_line.toml')
    sim = scenario_simulation(scenario, 'dist', case='hybrid')
    data = sim.run(t_end=scenario['stop_time'], record=['plant.q[1]', 'ctrl.tau[1]'])   # dict name -> np.ndarray

or wired by hand::

    sim = Simulation([Model('traj', 'dist/CartesianTrajectory.fmu', {'shape': 1}), ...],
                     connections=[('traj.xd[1]', 'ctrl.xd[1]'), ...], step=1e-3)
"""
from __future__ import annotations

import ctypes
import os
import shutil
import sys
import time as _time
import tomllib
from dataclasses import dataclass, field

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


@dataclass
class Model:
    """One FMU instance: a short name for wiring, the .fmu path and start values by variable name."""
    name: str
    path: str
    start: dict = field(default_factory=dict)


class _Instance:
    def __init__(self, model: Model):
        self.name = model.name
        self.md = read_model_description(model.path)
        self.dir = extract(model.path)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=model.name)
        self.start = dict(model.start)
        for key in self.start:
            if key not in self.vars:
                raise KeyError(f"{self.name}: no variable named {key!r} in {model.path}")

    def var(self, name: str):
        try:
            return self.vars[name]
        except KeyError:
            raise KeyError(f"{self.name}: no variable named {name!r}") from None

    def apply_start(self):
        for key, value in self.start.items():
            v = self.vars[key]
            if v.type == 'Real':
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type in ('Integer', 'Enumeration'):
                self.fmu.setInteger([v.valueReference], [int(value)])
            elif v.type == 'Boolean':
                self.fmu.setBoolean([v.valueReference], [bool(value)])
            else:
                raise TypeError(f"{self.name}.{key}: unsupported type {v.type}")

    def close(self):
        try:
            self.fmu.terminate()
        finally:
            self.fmu.freeInstance()
            shutil.rmtree(self.dir, ignore_errors=True)


class _RealBlock:
    """A fixed list of Real value references of one instance, with preallocated ctypes buffers."""

    def __init__(self, inst: _Instance, names):
        self.inst = inst
        self.n = len(names)
        self.vr = (ctypes.c_uint * self.n)(*[inst.var(n).valueReference for n in names])
        self.buf = (ctypes.c_double * self.n)()

    def get(self):
        f = self.inst.fmu
        status = f.fmi2GetReal(f.component, self.vr, self.n, self.buf)
        return self.buf

    def set(self, values):
        f = self.inst.fmu
        for i, x in enumerate(values):
            self.buf[i] = x
        f.fmi2SetReal(f.component, self.vr, self.n, self.buf)


class Progress:
    """A plain progress bar on stderr (no tqdm)."""

    def __init__(self, total: float, label: str = '', enabled: bool | None = True, width: int = 40, after: float = 2.0):
        # enabled=None: appear only once the run has taken longer than `after` seconds.
        self.total, self.label, self.enabled, self.width, self.after = total, label, enabled, width, after
        self.t0 = _time.perf_counter()
        self.last = -1.0
        self.shown = False

    def update(self, done: float):
        now = _time.perf_counter()
        if self.enabled is False or (self.enabled is None and now - self.t0 < self.after):
            return
        self.shown = True
        if now - self.last < 0.2 and done < self.total:
            return
        self.last = now
        frac = min(1.0, done / self.total) if self.total > 0 else 1.0
        elapsed = now - self.t0
        eta = elapsed * (1 - frac) / frac if frac > 0 else float('nan')
        bar = '#' * int(frac * self.width)
        sys.stderr.write(f"\r{self.label} [{bar:<{self.width}}] {100 * frac:5.1f}% {elapsed:6.1f}s elapsed, {eta:6.1f}s left")
        sys.stderr.flush()

    def close(self):
        if self.shown:
            self.update(self.total)
            sys.stderr.write('\n')
            sys.stderr.flush()


class Simulation:
    """Units (in evaluation order) and connections ('src.var', 'dst.var') between them."""

    def __init__(self, models, connections, step: float = 1e-3, start_time: float = 0.0):
        """start_time: the experiment's start time t_0, given to every unit by fmi2SetupExperiment
        (the units count their time from it: a motion starts at t_0)."""
        self.models = list(models)
        self.connections = list(connections)
        self.step = float(step)
        self.start_time = float(start_time)

    def run(self, t_end: float, record, progress: bool | None = None, label: str = ''):
        """Runs from the start time to t_end (absolute); returns {'time': array, '<unit>.<var>': array, ...} sampled at every
        communication point after the inputs were set. ``progress=None`` shows the bar only once
        the run has lasted more than 2 s."""
        h = self.step
        n_steps = int(round((t_end - self.start_time) / h))
        insts = [_Instance(m) for m in self.models]
        index = {inst.name: k for k, inst in enumerate(insts)}
        by_name = {inst.name: inst for inst in insts}
        try:
            # Connections grouped by (source, destination) pair into blocks.
            groups = {}
            for src, dst in self.connections:
                su, sv = src.split('.', 1)
                du, dv = dst.split('.', 1)
                if su not in by_name or du not in by_name:
                    raise KeyError(f"connection {src} -> {dst}: unknown unit")
                groups.setdefault((su, du), ([], []))
                groups[(su, du)][0].append(sv)
                groups[(su, du)][1].append(dv)
            links = [(index[s], index[d], _RealBlock(by_name[s], sv), _RealBlock(by_name[d], dv))
                     for (s, d), (sv, dv) in groups.items()]
            forward = {k: [l for l in links if l[1] == k and l[0] < k] for k in range(len(insts))}
            feedback = [l for l in links if l[0] >= l[1]]
            rec_blocks = {}
            rec_order = []
            for r in record:
                u, v = r.split('.', 1)
                rec_blocks.setdefault(u, []).append(v)
                rec_order.append(r)
            rec = [(u, _RealBlock(by_name[u], vs)) for u, vs in rec_blocks.items()]
            columns = [f"{u}.{v}" for u, vs in rec_blocks.items() for v in vs]
            data = np.empty((n_steps + 1, len(columns)))

            for inst in insts:
                inst.fmu.instantiate()
                inst.fmu.setupExperiment(startTime=self.start_time, stopTime=t_end + h)
                inst.apply_start()
                inst.fmu.enterInitializationMode()
            for k, inst in enumerate(insts):
                for _, _, src, dst in forward[k]:
                    dst.set(src.get())
                inst.fmu.exitInitializationMode()

            bar = Progress(t_end - self.start_time, label or 'simulating', enabled=progress)
            t = self.start_time
            for i in range(n_steps + 1):
                t = self.start_time + i * h
                for k in range(len(insts)):
                    for _, _, src, dst in forward[k]:
                        dst.set(src.get())
                for _, _, src, dst in feedback:
                    dst.set(src.get())
                col = 0
                for _, block in rec:
                    values = block.get()
                    data[i, col:col + block.n] = values[:block.n]
                    col += block.n
                if i == n_steps:
                    break
                for inst in insts:
                    status = inst.fmu.fmi2DoStep(inst.fmu.component, t, h, 1)
                    if status != 0:
                        raise RuntimeError(f"{inst.name}: fmi2DoStep({t}, {h}) returned status {status}")
                if i % 64 == 0:
                    bar.update(t - self.start_time)
            bar.close()
        finally:
            for inst in insts:
                try:
                    inst.close()
                except Exception:
                    pass
        out = {'time': self.start_time + h * np.arange(n_steps + 1)}
        for j, name in enumerate(columns):
            out[name] = data[:, j]
        return {k: out[k] for k in ['time'] + rec_order}


def save_csv(path, data: dict):
    """Writes a dict of equal-length arrays as CSV (header = keys; the comma of a matrix element's
    name, A[1,2], is written as ';' so that every name stays one column)."""
    keys = list(data)
    arr = np.column_stack([np.asarray(data[k], dtype=float) for k in keys])
    np.savetxt(path, arr, delimiter=',', header=','.join(k.replace(',', ';') for k in keys), comments='', fmt='%.12e')


def joints_of(fmu_path: str, prefix: str = 'q') -> int:
    """Number of joints of an FMU, counted from its variables prefix[1], prefix[2], …"""
    md = read_model_description(fmu_path)
    names = {v.name for v in md.modelVariables}
    n = 0
    while f"{prefix}[{n + 1}]" in names:
        n += 1
    return n


SCENARIOS = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'scenarios')


def load_scenario(path: str) -> dict:
    """Reads examples/scenarios/<slug>.toml (or a bare slug); adds 'slug' (the file stem)."""
    if not path.endswith('.toml'):
        path = os.path.join(SCENARIOS, f'{path}.toml')
    with open(path, 'rb') as f:
        scenario = tomllib.load(f)
    scenario['slug'] = os.path.splitext(os.path.basename(path))[0]
    for key in ('name', 'stop_time', 'step', 'component', 'connections'):
        if key not in scenario:
            raise KeyError(f"{path}: missing key {key!r}")
    names = [c['name'] for c in scenario['component']]
    for table in [scenario.get('jacobi', {})] + list(scenario.get('case', {}).values()):
        for component in table:
            if component not in names:
                raise KeyError(f"{path}: override for unknown component {component!r}")
    return scenario


def component(scenario: dict, name: str) -> dict:
    """The [[component]] table named name."""
    for c in scenario['component']:
        if c['name'] == name:
            return c
    raise KeyError(f"{scenario['slug']}: no component {name!r}")


def start_values(scenario: dict, case: str | None = None, jacobi: bool = False) -> dict:
    """{component: {variable: value}}: the components' start values, then the case's overrides,
    then (jacobi=True, for masters that feed every input one step late) the [jacobi] ones."""
    starts = {c['name']: dict(c.get('start', {})) for c in scenario['component']}
    layers = []
    if case is not None:
        cases = scenario.get('case', {})
        if case not in cases:
            raise KeyError(f"{scenario['slug']}: no case {case!r} (cases: {', '.join(cases)})")
        layers.append(cases[case])
    if jacobi:
        layers.append(scenario.get('jacobi', {}))
    for layer in layers:
        for component, values in layer.items():
            starts[component].update(values)
    return starts


def _indexed(names, base: str) -> int:
    """How many of base[1], base[2], … are in names (contiguous from 1)."""
    n = 0
    while f"{base}[{n + 1}]" in names:
        n += 1
    return n


def expand_connections(connections, variables: dict) -> list:
    """[('u.x', 'v.y'), …] with whole arrays expanded element-wise over the indices both sides have.
    variables: {component: set of variable names of its FMU}."""
    out = []
    for src, dst in connections:
        (su, sv), (du, dv) = src.split('.', 1), dst.split('.', 1)
        for unit in (su, du):
            if unit not in variables:
                raise KeyError(f"connection {src} -> {dst}: unknown component {unit!r}")
        if sv in variables[su] and dv in variables[du]:
            out.append((src, dst))
            continue
        n = min(_indexed(variables[su], sv), _indexed(variables[du], dv))
        if n == 0:
            raise KeyError(f"connection {src} -> {dst}: neither two scalars nor two arrays of these FMUs")
        out += [(f"{su}.{sv}[{i}]", f"{du}.{dv}[{i}]") for i in range(1, n + 1)]
    return out


def fmu_path(dist: str, component: dict) -> str:
    return os.path.join(dist, f"{component['fmu']}.fmu")


def scenario_simulation(scenario: dict, dist: str, case: str | None = None, step: float | None = None,
                        jacobi: bool = False, starts: dict | None = None, start_time: float = 0.0) -> Simulation:
    """The scenario's Simulation on the FMUs in dist (the file's step unless given). starts replaces
    start_values(scenario, case, jacobi) when given ({component: {variable: value}}). start_time is
    the experiment's start (fmi2SetupExperiment startTime); the units count time from it, so
    ``sim.run(start_time + scenario['stop_time'], ...)`` runs the scenario shifted by start_time."""
    starts = start_values(scenario, case, jacobi) if starts is None else starts
    paths = {c['name']: fmu_path(dist, c) for c in scenario['component']}
    variables = {name: {v.name for v in read_model_description(path).modelVariables} for name, path in paths.items()}
    models = [Model(c['name'], paths[c['name']], starts.get(c['name'], {})) for c in scenario['component']]
    return Simulation(models, expand_connections(scenario['connections'], variables),
                      step=scenario['step'] if step is None else step, start_time=start_time)


def plot_arm_path(ax, data, q, lengths, snapshot_every):
    """The thesis' figure of a run: the arm drawn every snapshot_every seconds (grey), the desired
    path x_d (dashed) and the tip (red), from the recorded traj.xd and plant.tip."""
    t = data['time']
    every = max(1, int(round(snapshot_every / (t[1] - t[0]))))
    for k in range(0, len(t), every):
        theta = np.cumsum(q[k])
        pts = np.vstack([[0.0, 0.0], np.cumsum(np.column_stack([lengths * np.cos(theta), lengths * np.sin(theta)]), axis=0)])
        ax.plot(pts[:, 0], pts[:, 1], '-o', color='0.6', lw=0.8, ms=2)
    ax.plot(data['traj.xd[1]'], data['traj.xd[2]'], 'b--', lw=1, label='desired $x_d$')
    ax.plot(data['plant.tip[1]'], data['plant.tip[2]'], 'r-', lw=1, label='tip')
    ax.set_aspect('equal')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')


def label_panels(axes, titles):
    """Titles, a time axis, a grid and a legend for each of the given subplots."""
    for a, title in zip(axes, titles):
        a.set_title(title)
        a.set_xlabel('t [s]')
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
