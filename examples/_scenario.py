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

Many runs of the same units (a sweep) load the FMUs once and reset them between runs::

    with Units(sim.models) as units:
        for case in ('hybrid', 'naive'):
            data = scenario_simulation(scenario, 'dist', case=case).run(6.0, record, units=units)

``master='jacobi'`` runs a Jacobi master instead (see Simulation).

or wired by hand::

    sim = Simulation([Model('traj', 'dist/CartesianTrajectory.fmu', {'shape': 1}), ...],
                     connections=[('traj.xd[1]', 'ctrl.xd[1]'), ...], step=1e-3)
"""
from __future__ import annotations

import ctypes
import itertools
import os
import shutil
import tomllib
import weakref
from ctypes import byref
from dataclasses import dataclass, field

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi1 import printLogMessage as fmpy_print_log_message
from fmpy.fmi2 import (FMU2Slave, calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free)
from fmpy.logging import addLoggerProxy
from tqdm import tqdm


@dataclass
class Model:
    """One FMU instance: a short name for wiring, the .fmu path and start values by variable name."""
    name: str
    path: str
    start: dict = field(default_factory=dict)


STATUS_LABELS = ('ok', 'warning', 'discard', 'error', 'fatal', 'pending')


class RunFailed(RuntimeError):
    """An FMI call of one unit failed (or warned, where warnings stop the run): which unit, which
    call, the status label ('discard', 'error', …), the time and the unit's log messages."""

    def __init__(self, unit: str, call: str, status: str, time: float, log=()):
        self.unit, self.call, self.status, self.time = unit, call, status, time
        self.log = [message for _, _, message in log]
        detail = f": {self.log[-1]}" if self.log else ''
        super().__init__(f"{unit}: {call} at t = {time:g} returned {status}{detail}")


def _route_log(environment, instance_name, status, category, message):
    """The one logger callback of the process. fmpy's proxy (which formats the variadic message in
    C) keeps a single Python logger for the whole process, the last one registered; each of our
    instances passes its own componentEnvironment, by which the message finds its instance."""
    target = _LOG_TARGETS.get(environment or 0)
    if target is None:
        fmpy_print_log_message(environment, instance_name, status, category, message)
    else:
        target._logged(status, category, message)


_LOG_TARGETS: weakref.WeakValueDictionary = weakref.WeakValueDictionary()
_LOG_CALLBACK = fmi2CallbackLoggerTYPE(_route_log)
_environment_ids = itertools.count(1)


class _Instance:
    """One FMU: model description read, archive extracted (or given as unzip_dir, then kept), shared
    library opened. Its log messages are kept in .log as (status, category, message) and, with echo,
    printed as fmpy's default logger does."""

    def __init__(self, model: Model, unzip_dir: str | None = None, echo: bool = True, log_categories=()):
        self.name = model.name
        self.md = read_model_description(model.path)
        self.owns_dir = unzip_dir is None
        self.dir = extract(model.path) if unzip_dir is None else unzip_dir
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.log = []
        self.echo = echo
        declared = {c.name for c in self.md.logCategories}
        self.log_categories = [c for c in log_categories if c in declared]
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=model.name)
        self.environment = next(_environment_ids)
        _LOG_TARGETS[self.environment] = self
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.callbacks.componentEnvironment = self.environment
        self.instantiated = False
        self.start = dict(model.start)
        for key in self.start:
            if key not in self.vars:
                raise KeyError(f"{self.name}: no variable named {key!r} in {model.path}")

    def _logged(self, status, category, message):
        text = message.decode('utf-8', 'replace') if message else ''
        self.log.append((status, category.decode('utf-8', 'replace') if category else '', text))
        if self.echo:
            label = STATUS_LABELS[status].upper() if 0 <= status < len(STATUS_LABELS) else str(status)
            print(f"[{label}] {text}")

    def var(self, name: str):
        try:
            return self.vars[name]
        except KeyError:
            raise KeyError(f"{self.name}: no variable named {name!r}") from None

    def begin(self):
        """A fresh instance for a new run: instantiated the first time, then fmi2Reset (back to
        Instantiated with every start value of the model description)."""
        self.log.clear()
        # (Re)install the router as the proxy's logger: other code may have registered its own since.
        self.callbacks.logger = _LOG_CALLBACK
        addLoggerProxy(byref(self.callbacks))
        if self.instantiated:
            self.fmu.reset()
        else:
            self.fmu.instantiate(callbacks=self.callbacks)
            self.instantiated = True
        if self.log_categories:
            # FMI 2.0 leaves it to the FMU whether fmi2Reset keeps these: set them every time.
            self.fmu.setDebugLogging(True, self.log_categories)

    def apply_start(self, start: dict | None = None):
        for key, value in (self.start if start is None else start).items():
            v = self.var(key)
            if v.type == 'Real':
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type in ('Integer', 'Enumeration'):
                self.fmu.setInteger([v.valueReference], [int(value)])
            elif v.type == 'Boolean':
                self.fmu.setBoolean([v.valueReference], [bool(value)])
            else:
                raise TypeError(f"{self.name}.{key}: unsupported type {v.type}")

    def close(self):
        """Frees the instance (allowed in any state) and closes the library."""
        try:
            if self.instantiated:
                self.fmu.freeInstance()
            else:
                self.fmu.freeLibrary()
        finally:
            self.instantiated = False
            if self.owns_dir:
                shutil.rmtree(self.dir, ignore_errors=True)


class Units:
    """The FMUs of a Simulation loaded once for many runs: each is extracted and its library opened
    once, instantiated at the first run and reset (fmi2Reset) before each later one, then given that
    run's start values. unzip_dirs: {unit: directory holding the extracted FMU} to reuse (not
    deleted on close). log_categories: the FMUs' log categories to enable (those each declares),
    e.g. ('logStatusWarning',). Pass to Simulation.run(units=...); the models' paths must match."""

    def __init__(self, models, unzip_dirs: dict | None = None, echo: bool = True, log_categories=()):
        self.paths = {m.name: m.path for m in models}
        self.instances = {}
        try:
            for m in models:
                self.instances[m.name] = _Instance(Model(m.name, m.path), (unzip_dirs or {}).get(m.name), echo,
                                                   log_categories)
        except BaseException:
            self.close()
            raise

    def check(self, models):
        if {m.name: m.path for m in models} != self.paths:
            raise ValueError(f"these units were loaded for {self.paths}, not {[(m.name, m.path) for m in models]}")

    def close(self):
        for inst in self.instances.values():
            try:
                inst.close()
            except Exception:
                pass
        self.instances = {}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class _RealBlock:
    """A fixed list of Real value references of one instance, with preallocated ctypes buffers."""

    def __init__(self, inst: _Instance, names):
        self.inst = inst
        self.n = len(names)
        self.vr = (ctypes.c_uint * self.n)(*[inst.var(n).valueReference for n in names])
        self.buf = (ctypes.c_double * self.n)()

    def get(self):
        f = self.inst.fmu
        f.fmi2GetReal(f.component, self.vr, self.n, self.buf)
        return self.buf

    def set(self, values):
        f = self.inst.fmu
        for i, x in enumerate(values):
            self.buf[i] = x
        f.fmi2SetReal(f.component, self.vr, self.n, self.buf)


MASTERS = ('gauss-seidel', 'jacobi')
_EXCHANGES = ('setting its inputs in Initialization Mode', 'exchanging values', 'fmi2GetReal (records)',
              'fmi2GetReal (outputs)')


class Simulation:
    """Units (in evaluation order) and connections ('src.var', 'dst.var') between them.

    master='gauss-seidel': the loop of the module docstring (the torque of t_k drives [t_k, t_k + h]).
    master='jacobi': initialized the same way; then at each point every input is set from the
    outputs read after the previous step (after initialization at t_0), the records are read and
    every unit steps: an output that depends on its unit's inputs (the torque) arrives one step
    late. The Rust master's --jacobi makes the same calls (examples/master/cosim.rs)."""

    def __init__(self, models, connections, step: float = 1e-3, start_time: float = 0.0, master: str = 'gauss-seidel'):
        """start_time: the experiment's start time t_0, given to every unit by fmi2SetupExperiment
        (the units count their time from it: a motion starts at t_0)."""
        if master not in MASTERS:
            raise ValueError(f"master {master!r}: one of {', '.join(MASTERS)}")
        self.models = list(models)
        self.connections = list(connections)
        self.step = float(step)
        self.start_time = float(start_time)
        self.master = master

    def run(self, t_end: float, record, progress: bool | None = None, label: str = '', units: Units | None = None,
            stop_on_warning: bool = True):
        """Runs from the start time to t_end (absolute); returns {'time': array, '<unit>.<var>': array, ...} sampled at every
        communication point after the inputs were set. ``progress=None`` shows the bar only once
        the run has lasted more than 2 s. units: FMUs loaded before (reset here, kept loaded);
        by default they are loaded for this run and freed after it. A failing FMI call raises
        RunFailed; so does a doStep warning unless stop_on_warning is False."""
        if units is None:
            with Units(self.models) as own:
                return self._run(own, t_end, record, progress, label, stop_on_warning)
        units.check(self.models)
        return self._run(units, t_end, record, progress, label, stop_on_warning)

    def _run(self, units: Units, t_end, record, progress, label, stop_on_warning):
        h = self.step
        n_steps = int(round((t_end - self.start_time) / h))
        insts = [units.instances[m.name] for m in self.models]
        index = {inst.name: k for k, inst in enumerate(insts)}
        by_name = {inst.name: inst for inst in insts}
        for m in self.models:
            for key in m.start:
                by_name[m.name].var(key)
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
        jacobi = self.master == 'jacobi'
        rec_blocks = {}
        rec_order = []
        for r in record:
            u, v = r.split('.', 1)
            rec_blocks.setdefault(u, []).append(v)
            rec_order.append(r)
        rec = [(u, _RealBlock(by_name[u], vs)) for u, vs in rec_blocks.items()]
        columns = [f"{u}.{v}" for u, vs in rec_blocks.items() for v in vs]
        data = np.empty((n_steps + 1, len(columns)))

        inst, call, t = insts[0], 'fmi2Instantiate', self.start_time
        try:
            for m, inst in zip(self.models, insts):
                call = 'fmi2Instantiate' if not inst.instantiated else 'fmi2Reset'
                inst.begin()
                call = 'fmi2SetupExperiment'
                inst.fmu.setupExperiment(startTime=self.start_time, stopTime=t_end + h)
                call = 'setting the start values'
                inst.apply_start(m.start)
                call = 'fmi2EnterInitializationMode'
                inst.fmu.enterInitializationMode()
            for k, inst in enumerate(insts):
                call = 'setting its inputs in Initialization Mode'
                for _, _, src, dst in forward[k]:
                    dst.set(src.get())
                call = 'fmi2ExitInitializationMode'
                inst.fmu.exitInitializationMode()
            if jacobi:
                call = 'fmi2GetReal (outputs)'
                for _, _, src, _ in links:
                    src.get()

            with _progress_bar(t_end - self.start_time, label or 'simulating', progress) as bar:
                for i in range(n_steps + 1):
                    t = self.start_time + i * h
                    call = 'exchanging values'
                    if jacobi:
                        for _, _, src, dst in links:
                            dst.set(src.buf)
                    else:
                        for k in range(len(insts)):
                            for _, _, src, dst in forward[k]:
                                dst.set(src.get())
                        for _, _, src, dst in feedback:
                            dst.set(src.get())
                    col = 0
                    call = 'fmi2GetReal (records)'
                    for _, block in rec:
                        values = block.get()
                        data[i, col:col + block.n] = values[:block.n]
                        col += block.n
                    if i == n_steps:
                        break
                    call = 'fmi2DoStep'
                    for inst in insts:
                        status = inst.fmu.fmi2DoStep(inst.fmu.component, t, h, 1)
                        if status != 0 and stop_on_warning:
                            raise RunFailed(inst.name, f'fmi2DoStep({t:g}, {h:g})', STATUS_LABELS[status], t, inst.log)
                    if jacobi:
                        call = 'fmi2GetReal (outputs)'
                        for _, _, src, _ in links:
                            src.get()
                    if i % 64 == 0:
                        bar.update(t - self.start_time)
            for inst in insts:
                call = 'fmi2Terminate'
                inst.fmu.terminate()
        except FMICallException as e:
            label_ = STATUS_LABELS[e.status] if 0 <= e.status < len(STATUS_LABELS) else str(e.status)
            if call in _EXCHANGES:
                # A get or set between units: the unit that logged the failure is the culprit.
                inst = next((u for u in insts if any(s >= 2 for s, _, _ in u.log)), inst)
            raise RunFailed(inst.name, f'fmi2DoStep({t:g}, {h:g})' if call == 'fmi2DoStep' else call, label_, t,
                            inst.log) from e
        out = {'time': self.start_time + h * np.arange(n_steps + 1)}
        for j, name in enumerate(columns):
            out[name] = data[:, j]
        return {k: out[k] for k in ['time'] + rec_order}


class _progress_bar:
    """tqdm over simulated time; progress=None: shown only once the run has lasted 2 s."""

    def __init__(self, total: float, label: str, progress: bool | None):
        self.bar = tqdm(total=total, desc=label, unit='s', disable=progress is False,
                        delay=2.0 if progress is None else 0.0, leave=True,
                        bar_format='{desc}: {percentage:5.1f}%|{bar:40}| {n:.2f}/{total:.2f} s simulated [{elapsed}<{remaining}]')
        self.done = 0.0

    def update(self, done: float):
        self.bar.update(done - self.done)
        self.done = done

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *exc):
        if exc_type is None:
            self.update(self.bar.total)
        self.bar.close()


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
                        jacobi: bool = False, starts: dict | None = None, master: str = 'gauss-seidel',
                        variables: dict | None = None, start_time: float = 0.0) -> Simulation:
    """The scenario's Simulation on the FMUs in dist (the file's step unless given). starts replaces
    start_values(scenario, case, jacobi) when given ({component: {variable: value}}). master:
    'gauss-seidel' or 'jacobi' (the caller decides whether the [jacobi] overrides apply: jacobi=True).
    variables: {component: set of variable names}, read from the FMUs when not given. start_time is
    the experiment's start (fmi2SetupExperiment startTime); the units count time from it, so
    ``sim.run(start_time + scenario['stop_time'], ...)`` runs the scenario shifted by start_time."""
    starts = start_values(scenario, case, jacobi) if starts is None else starts
    paths = {c['name']: fmu_path(dist, c) for c in scenario['component']}
    if variables is None:
        variables = {name: {v.name for v in read_model_description(path).modelVariables} for name, path in paths.items()}
    models = [Model(c['name'], paths[c['name']], starts.get(c['name'], {})) for c in scenario['component']]
    return Simulation(models, expand_connections(scenario['connections'], variables),
                      step=scenario['step'] if step is None else step, master=master, start_time=start_time)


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
