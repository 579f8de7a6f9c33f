"""Study files for examples/sweep.py: the format, the runs it expands to, and their validation.

A study is one TOML file (format in examples/studies/README.md): a scenario of
examples/scenarios/, parameter axes (a grid, random draws with a seed, or both), the metrics, and
the plots. load_study() reads it, expands it into runs (each a plain dict for a worker: the start
values of every component, the step, the master, the stop time) and validates everything before
any run starts: unknown keys, components, variables or metrics, and values the FMUs refuse (each
distinct start-value set of a component is given to an instance of its FMU, initialized, and the
FMU's status and log checked).
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import re
import tomllib
from dataclasses import dataclass, field

import numpy as np

from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from _scenario import MASTERS, Model, Units, component, fmu_path, load_scenario, start_values
from _sweep_worker import METRICS

STUDIES = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'studies')
TOP_KEYS = {'name', 'description', 'scenario', 'case', 'master', 'step', 'stop_time', 'metrics', 'draws', 'seed',
            'start', 'axis', 'plot'}
AXIS_KEYS = {'name', 'set', 'relative', 'values', 'linspace', 'logspace', 'choices', 'uniform', 'loguniform', 'normal',
             'label'}
GRID_KINDS = ('values', 'linspace', 'logspace', 'choices')
RANDOM_KINDS = ('uniform', 'loguniform', 'normal')
SPECIAL = ('case', 'master', 'step')     # targets that are not FMU variables


class StudyError(ValueError):
    """A study file that cannot run; the message names the file and what is wrong."""


@dataclass
class Axis:
    name: str                 # the results column
    label: str                # for plots
    targets: list             # 'case' | 'master' | 'step' | 'component.variable' (wildcards expanded)
    relative: bool            # targets set to nominal × (1 + value)
    values: list | None       # grid values (choices: their labels)
    choices: list | None      # choices: [{target: value}] per value
    distribution: tuple | None   # random: (kind, a, b)


@dataclass
class Study:
    path: str
    name: str
    slug: str
    scenario: dict
    dist: str
    axes: list
    metrics: list
    runs: list                # one dict per run, run_id = position
    plots: list
    fingerprint: str          # changes whenever any run would change (not the plots)
    files: dict = field(repr=False, default_factory=dict)   # FMU file name -> bytes

    def axis(self, name: str) -> Axis:
        for a in self.axes:
            if a.name == name:
                return a
        raise StudyError(f"{self.path}: no axis {name!r} (axes: {', '.join(a.name for a in self.axes)})")


def _fail(path, message):
    raise StudyError(f"{path}: {message}")


def _unknown_keys(path, where, table, allowed):
    unknown = sorted(set(table) - allowed)
    if unknown:
        _fail(path, f"{where}: unknown key(s) {', '.join(map(repr, unknown))} (allowed: {', '.join(sorted(allowed))})")


def _scenario_path(path, name):
    if name.endswith('.toml'):
        candidate = os.path.join(os.path.dirname(os.path.abspath(path)), name)
        return candidate if os.path.exists(candidate) else name
    return name          # a slug of examples/scenarios/


_INDEX = re.compile(r'\[\*\]')


def _expand_target(path, scenario, variables, where, target):
    """'ctrl.model.link[*].mass' -> ['ctrl.model.link[1].mass', …] over the indices the FMU has."""
    if target in SPECIAL:
        return [target]
    if '.' not in target:
        _fail(path, f"{where}: {target!r} is neither {', '.join(SPECIAL)} nor component.variable")
    unit, name = target.split('.', 1)
    if unit not in variables:
        _fail(path, f"{where}: {target!r}: no component {unit!r} in scenario {scenario['slug']} "
                    f"(components: {', '.join(variables)})")
    if '[*]' not in name:
        if name not in variables[unit]:
            _fail(path, f"{where}: unknown parameter {target!r}: {component(scenario, unit)['fmu']} has no variable {name!r}")
        return [target]
    if name.count('[*]') > 1:
        _fail(path, f"{where}: {target!r}: one [*] at most")
    out = []
    for i in itertools.count(1):
        candidate = _INDEX.sub(f'[{i}]', name)
        if candidate not in variables[unit]:
            break
        out.append(f'{unit}.{candidate}')
    if not out:
        _fail(path, f"{where}: unknown parameter {target!r}: {component(scenario, unit)['fmu']} has no variable "
                    f"{_INDEX.sub('[1]', name)!r}")
    return out


def _grid_values(path, where, spec):
    kinds = [k for k in GRID_KINDS + RANDOM_KINDS if k in spec]
    if len(kinds) != 1:
        _fail(path, f"{where}: give exactly one of {', '.join(GRID_KINDS + RANDOM_KINDS)} (got {kinds or 'none'})")
    kind = kinds[0]
    value = spec[kind]
    if kind == 'values':
        if not isinstance(value, list) or not value:
            _fail(path, f"{where}: values must be a non-empty list")
        return kind, list(value)
    if kind in ('linspace', 'logspace'):
        if not (isinstance(value, list) and len(value) == 3 and isinstance(value[2], int) and value[2] >= 1):
            _fail(path, f"{where}: {kind} = [first, last, count]")
        a, b, n = float(value[0]), float(value[1]), value[2]
        if kind == 'logspace':
            if not (a > 0 and b > 0):
                _fail(path, f"{where}: logspace needs positive ends")
            return kind, [float(x) for x in np.geomspace(a, b, n)]
        return kind, [float(x) for x in np.linspace(a, b, n)]
    if kind == 'choices':
        if not isinstance(value, list) or not value or not all(isinstance(c, dict) and 'label' in c for c in value):
            _fail(path, f"{where}: choices must be a list of tables, each with a label")
        return kind, list(value)
    if not (isinstance(value, list) and len(value) == 2 and all(isinstance(x, (int, float)) for x in value)):
        _fail(path, f"{where}: {kind} = [{'mean, sd' if kind == 'normal' else 'low, high'}]")
    a, b = float(value[0]), float(value[1])
    if kind == 'loguniform' and not (0 < a < b):
        _fail(path, f"{where}: loguniform needs 0 < low < high")
    if kind == 'uniform' and not a < b:
        _fail(path, f"{where}: uniform needs low < high")
    if kind == 'normal' and not b > 0:
        _fail(path, f"{where}: normal needs sd > 0")
    return kind, (kind, a, b)


def _draw(rng, distribution):
    kind, a, b = distribution
    if kind == 'uniform':
        return float(rng.uniform(a, b))
    if kind == 'loguniform':
        return float(math.exp(rng.uniform(math.log(a), math.log(b))))
    return float(rng.normal(a, b))


def _typed(path, where, target, variable, value):
    """value converted to the variable's type, or a StudyError naming it."""
    kind = variable.type
    if kind == 'Real':
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            _fail(path, f"{where}: {target} is Real, not {value!r}")
        return float(value)
    if kind in ('Integer', 'Enumeration'):
        if isinstance(value, bool) or not (isinstance(value, int) or (isinstance(value, float) and value.is_integer())):
            _fail(path, f"{where}: {target} is an Integer, not {value!r}")
        return int(value)
    if kind == 'Boolean':
        if not isinstance(value, bool):
            _fail(path, f"{where}: {target} is a Boolean (true/false), not {value!r}")
        return value
    _fail(path, f"{where}: {target} has type {kind}, which a study cannot set")


def load_study(path: str, dist: str, stop_time: float | None = None, validate: bool = True) -> Study:
    """Reads, expands and (validate=True) checks a study against the FMUs in dist. stop_time
    overrides the file's (and the scenario's)."""
    if not os.path.exists(path) and not path.endswith('.toml'):
        path = os.path.join(STUDIES, f'{path}.toml')
    try:
        with open(path, 'rb') as f:
            raw = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise StudyError(f"{path}: {e}") from None
    _unknown_keys(path, 'study', raw, TOP_KEYS)
    for key in ('scenario', 'metrics', 'axis'):
        if key not in raw:
            _fail(path, f"missing key {key!r}")
    try:
        scenario = load_scenario(_scenario_path(path, raw['scenario']))
    except (OSError, KeyError, tomllib.TOMLDecodeError) as e:
        _fail(path, f"scenario {raw['scenario']!r}: {e}")
    slug = os.path.splitext(os.path.basename(path))[0]
    cases = list(scenario.get('case', {}))
    default_case = raw.get('case', cases[0] if cases else None)
    default_master = raw.get('master', 'gauss-seidel')
    default_step = float(raw.get('step', scenario['step']))
    t_end = float(stop_time if stop_time is not None else raw.get('stop_time', scenario['stop_time']))

    paths = {c['name']: fmu_path(dist, c) for c in scenario['component']}
    for name, p in paths.items():
        if not os.path.exists(p):
            _fail(path, f"component {name}: {p} not found (build the FMUs: cargo run --release -p fmu_build -- --out {dist})")
    descriptions = {name: read_model_description(p) for name, p in paths.items()}
    variables = {name: {v.name: v for v in md.modelVariables} for name, md in descriptions.items()}

    metrics = raw['metrics']
    if not isinstance(metrics, list) or not metrics:
        _fail(path, "metrics: a non-empty list")
    for m in metrics:
        if m not in METRICS:
            _fail(path, f"unknown metric {m!r} (known: {', '.join(METRICS)})")
    for unit in ('traj', 'plant'):
        if unit not in variables:
            _fail(path, f"the metrics need components 'traj' and 'plant'; scenario {scenario['slug']} has {', '.join(variables)}")

    study_start = raw.get('start', {})
    if not isinstance(study_start, dict):
        _fail(path, "start: a table of component = { variable = value }")
    for unit, values in study_start.items():
        for name in values:
            _expand_target(path, scenario, variables, 'start', f'{unit}.{name}')

    # ---- axes
    axes = []
    if not isinstance(raw['axis'], list) or not raw['axis']:
        _fail(path, "axis: give at least one [[axis]]")
    for k, spec in enumerate(raw['axis']):
        where = f"axis {k + 1}" + (f" ({spec['name']!r})" if 'name' in spec else '')
        _unknown_keys(path, where, spec, AXIS_KEYS)
        if 'name' not in spec:
            _fail(path, f"{where}: missing name")
        name = spec['name']
        if name in {a.name for a in axes} or name in ('run_id', 'status', 'message', 'wall_time_s', 'worker', 'draw') \
                or name in metrics:
            _fail(path, f"{where}: the name {name!r} is taken")
        if 'set' in spec and 'relative' in spec:
            _fail(path, f"{where}: set or relative, not both")
        kind, values = _grid_values(path, where, spec)
        relative = 'relative' in spec
        targets_raw = spec.get('relative', spec.get('set', [] if kind == 'choices' else [name]))
        if isinstance(targets_raw, str):
            targets_raw = [targets_raw]
        targets = [t for raw_t in targets_raw for t in _expand_target(path, scenario, variables, where, raw_t)]
        if relative and any(t in SPECIAL for t in targets):
            _fail(path, f"{where}: relative applies to FMU variables only")
        choices = None
        if kind == 'choices':
            if targets:
                _fail(path, f"{where}: choices name their own targets; drop set/relative")
            choices = []
            for c in values:
                settings = {}
                for t, v in c.items():
                    if t == 'label':
                        continue
                    for expanded in _expand_target(path, scenario, variables, f"{where}, choice {c['label']!r}", t):
                        settings[expanded] = v
                choices.append(settings)
            values = [c['label'] for c in values]
        distribution = values if kind in RANDOM_KINDS else None
        axes.append(Axis(name, spec.get('label', name), targets, relative,
                         None if distribution else values, choices, distribution))

    random_axes = [a for a in axes if a.distribution]
    if random_axes and 'draws' not in raw:
        _fail(path, f"random axes ({', '.join(a.name for a in random_axes)}) need draws = N (and seed)")
    draws = int(raw.get('draws', 1)) if random_axes else 1
    if 'draws' in raw and not random_axes:
        _fail(path, "draws is set but no axis is random (uniform, loguniform, normal)")
    if draws < 1:
        _fail(path, "draws must be at least 1")
    rng = np.random.default_rng(int(raw.get('seed', 0)))
    drawn = [[_draw(rng, a.distribution) for a in random_axes] for _ in range(draws)]

    # ---- runs: the grid in file order (first axis slowest), the draws innermost
    grid_axes = [a for a in axes if not a.distribution]
    runs = []
    for combination in itertools.product(*[range(len(a.values)) for a in grid_axes]):
        for d in range(draws):
            params, settings = {}, []
            for a, i in zip(grid_axes, combination):
                params[a.name] = a.values[i]
                settings.append((a, a.values[i], a.choices[i] if a.choices else None))
            for a, x in zip(random_axes, drawn[d]):
                params[a.name] = x
                settings.append((a, x, None))
            if random_axes:
                params['draw'] = d
            settings.sort(key=lambda s: axes.index(s[0]))
            runs.append(_run(path, scenario, variables, len(runs), params, settings, study_start,
                             default_case, default_master, default_step, t_end, metrics))

    plots = raw.get('plot', [])
    plots = [plots] if isinstance(plots, dict) else list(plots)
    study = Study(path=path, name=raw.get('name', slug), slug=slug, scenario=scenario, dist=dist, axes=axes,
                  metrics=list(metrics), runs=runs, plots=plots, fingerprint='')
    for p in sorted(set(paths.values())):
        with open(p, 'rb') as f:
            study.files[os.path.basename(p)] = f.read()
    study.fingerprint = _fingerprint(study)
    if validate:
        validate_starts(study)
    return study


def _run(path, scenario, variables, run_id, params, settings, study_start, case, master, step, t_end, metrics):
    """One run's spec: start values by precedence scenario → case → [jacobi] (Jacobi master) →
    the study's [start] → the axes in file order."""
    where = f"run {run_id} ({', '.join(f'{k} = {v}' for k, v in params.items())})"
    # The case and master first: they decide the base start values.
    for axis, value, choice in settings:
        items = choice.items() if choice is not None else [(t, value) for t in axis.targets]
        for target, v in items:
            if target == 'case':
                case = v
            elif target == 'master':
                master = v
    cases = scenario.get('case', {})
    if case is not None and case not in cases:
        _fail(path, f"{where}: scenario {scenario['slug']} has no case {case!r} (cases: {', '.join(cases)})")
    if master not in MASTERS:
        _fail(path, f"{where}: master {master!r}: one of {', '.join(MASTERS)}")
    starts = start_values(scenario, case, jacobi=(master == 'jacobi'))
    for unit, values in study_start.items():
        starts[unit].update(values)
    for axis, value, choice in settings:
        items = choice.items() if choice is not None else [(t, value) for t in axis.targets]
        for target, v in items:
            if target in ('case', 'master'):
                continue
            if target == 'step':
                step = v
                continue
            unit, name = target.split('.', 1)
            if axis.relative:
                variable = variables[unit][name]
                nominal = starts[unit].get(name, variable.start)
                if variable.type != 'Real' or nominal is None:
                    _fail(path, f"{where}: relative needs a Real with a start value; {target} is not")
                starts[unit][name] = float(nominal) * (1.0 + float(v))
            else:
                starts[unit][name] = v
    for unit, values in starts.items():
        for name, v in values.items():
            if name not in variables[unit]:
                _fail(path, f"{where}: {unit}.{name}: no such variable")
            values[name] = _typed(path, where, f'{unit}.{name}', variables[unit][name], v)
    if isinstance(step, bool) or not isinstance(step, (int, float)) or not (step > 0 and math.isfinite(step)):
        _fail(path, f"{where}: step {step!r} must be a positive number")
    steps = t_end / step
    if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
        _fail(path, f"{where}: step {step:g} does not divide the stop time {t_end:g}")
    return {'run_id': run_id, 'params': params, 'scenario': scenario, 'case': case, 'master': master,
            'step': float(step), 'stop_time': t_end, 'starts': starts, 'metrics': list(metrics)}


def _fingerprint(study: Study) -> str:
    """SHA-256 of everything that decides the results: every run's settings and the FMU bytes."""
    h = hashlib.sha256()
    for run in study.runs:
        h.update(json.dumps({k: run[k] for k in ('run_id', 'params', 'case', 'master', 'step', 'stop_time', 'starts', 'metrics')},
                            sort_keys=True, default=str).encode())
        h.update(json.dumps(run['scenario']['connections']).encode())
    for name in sorted(study.files):
        h.update(name.encode() + hashlib.sha256(study.files[name]).digest())
    return h.hexdigest()


def validate_starts(study: Study):
    """Gives every distinct start-value set of each component to an instance of its FMU (reset,
    set, initialize) and fails with the FMU's message when it refuses one."""
    scenario = study.scenario
    models = [Model(c['name'], fmu_path(study.dist, c)) for c in scenario['component']]
    with Units(models, echo=False) as units:
        for c in scenario['component']:
            name = c['name']
            inst = units.instances[name]
            seen = {}
            for run in study.runs:
                start = run['starts'][name]
                key = json.dumps(start, sort_keys=True)
                if key in seen:
                    continue
                seen[key] = run['run_id']
                problem = _refusal(inst, start, run['stop_time'])
                if problem:
                    axis_values = ', '.join(f'{k} = {v}' for k, v in run['params'].items())
                    own = [f'{name}.{n} = {start[n]}' for n in start if _names_axis_target(study, name, n)]
                    raise StudyError(f"{study.path}: {c['fmu']} ({name}) refuses the start values of run {run['run_id']} "
                                     f"({axis_values}{'; ' + ', '.join(own) if own else ''}): {problem}")


def _names_axis_target(study, unit, name):
    target = f'{unit}.{name}'
    return any(target in a.targets or any(target in c for c in (a.choices or [])) for a in study.axes)


def _refusal(inst, start, stop_time):
    """None if the FMU accepts the start values and initializes with them, else its message."""
    try:
        inst.begin()
        inst.fmu.setupExperiment(startTime=0.0, stopTime=stop_time)
        inst.apply_start(start)
        inst.fmu.enterInitializationMode()
        inst.fmu.exitInitializationMode()
    except FMICallException as e:
        errors = [text for status, _, text in inst.log if status >= 3]
        return errors[-1] if errors else str(e)
    return None
