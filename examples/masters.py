#!/usr/bin/env python3
"""The S5 scenarios in every master we have: max |e_x| = max |x_d − tip| per master, step and
compensation variant.

    python examples/masters.py [--dist dist] [--scenario s5_line s5_ellipse] [--steps 0.5e-3 1e-3 2e-3]
                               [--masters gauss-seidel libcosim fmpy-ssp rust] [--cases hybrid naive]

Masters:
  gauss-seidel  the fmpy loop of _scenario.py (inputs current: the torque of t_k drives [t_k, t_k + h])
  libcosim      libcosimpy's CosimExecution.from_ssp_file on <dist>/ssp/<slug>_<case>.ssp (Jacobi),
                in a subprocess: an FMU error aborts libcosim's process
  fmpy-ssp      fmpy.ssp.simulation.simulate_ssp on the same file (Jacobi; all inputs 0.0 in its first step)
  rust          `cargo run --release -p flexarm-master -- <toml> <case> --dist D --step H --csv F` (Gauss–Seidel)

Variants: "as built" (the .ssp with its [jacobi] overrides for the SSP masters, the case alone for the
others), and the controller's input_delay_steps forced to 0 (inputs current) and to 1 (inputs one step
late, the controller predicts across it). The forced variants are skipped while the controller has no
input_delay_steps. e_x is computed from traj.xd and plant.tip, not from the controller's e_x output.

The same functions serve tests/python/test_masters.py; ssp_parameter_set() is the call that gives
fmpy's SSP runner the parameter values that libcosim takes from the .ssp's ParameterBindings.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import os
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _scenario import SCENARIOS, load_scenario, scenario_simulation, start_values  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STEPS = (0.5e-3, 1e-3, 2e-3)
MASTERS = ('gauss-seidel', 'libcosim', 'fmpy-ssp', 'rust')
DELAY = 'input_delay_steps'
RECORD = ('traj.xd[1]', 'traj.xd[2]', 'plant.tip[1]', 'plant.tip[2]')
# The same in space (a URDF build's scenarios).
RECORD_3D = RECORD + ('traj.xd[3]', 'plant.tip[3]')


class MasterFailed(RuntimeError):
    """The master stopped before the end; the message carries its log."""


def ssp_path(dist: str, slug: str, case: str) -> str:
    return os.path.join(dist, 'ssp', f'{slug}_{case}.ssp')


def _typed(kind: str, text: str):
    # fmpy's runner sets a Boolean with `value != 0.0`: the string "false" would read as true.
    if kind == 'Real':
        return float(text)
    if kind in ('Integer', 'Enumeration'):
        return int(text)
    if kind == 'Boolean':
        if text not in ('true', 'false', '1', '0'):
            raise ValueError(f"not an xs:boolean: {text!r}")
        return text in ('true', '1')
    return text


def ssp_parameter_set(ssp: str, overrides: dict | None = None):
    """The parameter values bound to the .ssp's components (resources/<component>.ssv), as the
    parameter_set of fmpy.ssp.simulation.simulate_ssp, which ignores bindings itself: names become
    '<component>.<variable>' and values typed. overrides: {'ctrl.input_delay_steps': 0, …}, applied last."""
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    parameters = []
    for element in read_ssd(ssp).system.elements:
        for binding in element.parameterBindings:
            for parameter_set in binding.parameterValues:
                for p in parameter_set.parameters:
                    parameters.append(Parameter(name=f'{element.name}.{p.name}', type=p.type, value=_typed(p.type, p.value)))
    for name, value in (overrides or {}).items():
        kind = 'Boolean' if isinstance(value, bool) else 'Integer' if isinstance(value, int) else 'Real'
        parameters.append(Parameter(name=name, type=kind, value=value))
    return ParameterSet(parameters=parameters)


def run_fmpy_ssp(ssp: str, step: float, stop_time: float, overrides: dict | None = None) -> dict:
    """fmpy's SSP runner. Returns {'time', 'values': {connector path: array}, 'xd', 'tip', 'log'};
    each row holds the outputs at the end of the step the runner labels with its start time, so
    'time' is that end. Raises MasterFailed with the FMUs' log on an FMI error."""
    from fmpy.ssp.simulation import simulate_ssp

    log = io.StringIO()
    try:
        with contextlib.redirect_stdout(log):   # fmpy's default FMU logger prints
            result = simulate_ssp(ssp, stop_time=stop_time, step_size=step,
                                  parameter_set=ssp_parameter_set(ssp, overrides))
    except Exception as e:
        raise MasterFailed(f"{log.getvalue()}{type(e).__name__}: {e}") from None
    values = {name: result[name] for name in result.dtype.names if name != 'time'}
    return _with_tip_error_columns({'time': result['time'] + step, 'values': values, 'log': log.getvalue()})


def _with_tip_error_columns(run: dict) -> dict:
    """Adds 'xd' and 'tip' (rows × m: 2 in the plane, 3 if the run recorded the z components)
    when the run recorded traj.xd and plant.tip."""
    values = run['values']
    if all(r in values for r in RECORD):
        m = 3 if 'traj.xd[3]' in values and 'plant.tip[3]' in values else 2
        run['xd'] = np.column_stack([values[f'traj.xd[{k}]'] for k in range(1, m + 1)])
        run['tip'] = np.column_stack([values[f'plant.tip[{k}]'] for k in range(1, m + 1)])
    return run


def _libcosim_worker(ssp: str, step: float, step_from_file: bool, stop_time: float, out: str, record: list[str],
                     overrides: list[str]) -> int:
    """Runs in its own process: an FMU error makes libcosim terminate it."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    # libcosim's times are integer nanoseconds; without a step it takes the .ssp's OSP annotation.
    execution = CosimExecution.from_ssp_file(ssp, step_size=None if step_from_file else int(round(step * 1e9)))
    slaves = {s.name.decode(): s.index for s in execution.slave_infos()}
    variables = {name: {v.name.decode(): v for v in execution.slave_variables(i)} for name, i in slaves.items()}

    def lookup(name):
        unit, variable = name.split('.', 1)
        v = variables.get(unit, {}).get(variable)
        if v is None:
            # libcosim also drops FMI 2.0 Enumeration variables: they are missing here too.
            print(f"libcosim: no variable {name!r} (Enumeration variables are not supported)", file=sys.stderr)
        return slaves.get(unit), v

    setters = {CosimVariableType.REAL: (execution.real_initial_value, float),
               CosimVariableType.INTEGER: (execution.integer_initial_value, int),
               CosimVariableType.BOOLEAN: (execution.boolean_initial_value, lambda text: text == 'true')}
    for item in overrides:
        name, value = item.split('=', 1)
        slave, v = lookup(name)
        if v is None:
            return 3
        setter, parse = setters[CosimVariableType(v.type)]
        if not setter(slave, v.reference, parse(value)):
            print(f"libcosim: cannot set {name}", file=sys.stderr)
            return 4
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    getters = {CosimVariableType.REAL: observer.last_real_values,
               CosimVariableType.INTEGER: observer.last_integer_values,
               CosimVariableType.BOOLEAN: observer.last_boolean_values}
    columns = []
    for name in record:
        slave, v = lookup(name)
        if v is None:
            return 3
        columns.append((getters[CosimVariableType(v.type)], slave, v.reference))
    n = int(round(stop_time / step))
    data = np.empty((n, len(columns)))
    times = np.empty(n, dtype=np.int64)
    for k in range(n):
        if not execution.step(1):
            print(f"libcosim: step {k} failed: {execution.status()}", file=sys.stderr)
            return 5
        times[k] = execution.status().current_time
        for j, (get, slave, reference) in enumerate(columns):
            data[k, j] = get(slave, [reference])[0]
    np.savez(out, time_ns=times, data=data)
    return 0


def run_libcosim(ssp: str, step: float, stop_time: float, overrides: dict | None = None, record=RECORD,
                 step_from_file: bool = False, timeout: float = 1800) -> dict:
    """libcosim in a subprocess for round(stop_time / step) steps of h = step (step_from_file: let
    libcosim take h from the .ssp instead), overrides set as initial values. Returns {'time_ns', 'time',
    'values': {name: array}, 'xd', 'tip' (if recorded), 'log'} after every step (k·h, k ≥ 1); raises
    MasterFailed with libcosim's log if the process ends early."""
    with tempfile.TemporaryDirectory(prefix='flexarm-libcosim-') as tmp:
        out = os.path.join(tmp, 'record.npz')
        items = [f'{k}={str(v).lower() if isinstance(v, bool) else v}' for k, v in (overrides or {}).items()]
        cmd = [sys.executable, os.path.abspath(__file__), '--libcosim-worker', ssp, repr(step),
               'file' if step_from_file else 'given', repr(stop_time), out, ','.join(record), *items]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=tmp)
        log = (proc.stdout + proc.stderr).strip()   # libcosim logs to stdout
        if proc.returncode != 0:
            raise MasterFailed(f"libcosim exited with {proc.returncode}\n{log}")
        saved = np.load(out)
        values = {name: saved['data'][:, j] for j, name in enumerate(record)}
    return _with_tip_error_columns({'time_ns': saved['time_ns'], 'time': saved['time_ns'] * 1e-9, 'values': values,
                                    'log': log})


def run_gauss_seidel(scenario: dict, dist: str, case: str, step: float, overrides: dict | None = None) -> dict:
    """The Gauss–Seidel loop of _scenario.py with the case's start values (no [jacobi] ones)."""
    starts = start_values(scenario, case)
    for name, value in (overrides or {}).items():
        unit, variable = name.split('.', 1)
        starts[unit][variable] = value
    sim = scenario_simulation(scenario, dist, step=step, starts=starts)
    try:
        data = sim.run(scenario['stop_time'], list(RECORD), progress=False)
    except Exception as e:
        raise MasterFailed(f"{type(e).__name__}: {e}") from None
    return _with_tip_error_columns({'time': data['time'], 'values': {r: data[r] for r in RECORD}, 'log': ''})


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (int, float)):
        return repr(value)
    raise TypeError(f"cannot write {value!r} into a scenario file")


def rust_master_available() -> bool:
    return os.path.isfile(os.path.join(ROOT, 'examples', 'master', 's5_master.rs'))


def run_rust(scenario: dict, dist: str, case: str, step: float, overrides: dict | None = None) -> dict:
    """The Rust master on the scenario file; overrides go into a copy of the file as an extra case."""
    source = os.path.join(SCENARIOS, f"{scenario['slug']}.toml")
    with tempfile.TemporaryDirectory(prefix='flexarm-rust-') as tmp:
        toml_path, run_case = source, case
        if overrides:
            # A new case table appended to a copy: the case's own table stays as the file has it.
            run_case = f'{case}_variant'
            values = dict(scenario['case'][case])
            for name, value in overrides.items():
                unit, variable = name.split('.', 1)
                values[unit] = {**values.get(unit, {}), variable: value}
            lines = [f'\n[case.{run_case}]']
            for unit, table in values.items():
                inner = ', '.join(f'"{k}" = {_toml_value(v)}' for k, v in table.items())
                lines.append(f'{unit} = {{ {inner} }}')
            toml_path = os.path.join(tmp, f"{scenario['slug']}.toml")
            with open(source) as f, open(toml_path, 'w') as g:
                g.write(f.read() + '\n'.join(lines) + '\n')
        csv = os.path.join(tmp, 'out.csv')
        cmd = ['cargo', 'run', '--release', '-q', '-p', 'flexarm-master', '--', toml_path, run_case,
               '--dist', dist, '--step', repr(step), '--csv', csv]
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        if proc.returncode != 0:
            raise MasterFailed(f"s5_master exited with {proc.returncode}\n{proc.stderr.strip()}")
        with open(csv) as f:
            header = f.readline().strip().split(',')
        missing = [r for r in RECORD if r not in header]
        if missing:
            raise MasterFailed(f"s5_master's CSV has no column {', '.join(missing)} (columns: {', '.join(header)})")
        data = np.loadtxt(csv, delimiter=',', skiprows=1, ndmin=2)
        values = {name: data[:, j] for j, name in enumerate(header)}
        return _with_tip_error_columns({'time': values.get('time'), 'values': values, 'log': proc.stderr})


def max_tip_error(run: dict, skip: int = 0) -> float:
    """max over rows ≥ skip of |x_d − tip|."""
    e = np.linalg.norm(run['xd'] - run['tip'], axis=1)
    return float(e[skip:].max())


def controller_has(dist: str, scenario: dict, variable: str) -> bool:
    from fmpy import read_model_description

    fmu = next(c['fmu'] for c in scenario['component'] if c['name'] == 'ctrl')
    return any(v.name == variable for v in read_model_description(os.path.join(dist, f'{fmu}.fmu')).modelVariables)


def run_master(master: str, scenario: dict, dist: str, case: str, step: float, overrides: dict | None = None) -> dict:
    if master == 'gauss-seidel':
        return run_gauss_seidel(scenario, dist, case, step, overrides)
    ssp = ssp_path(dist, scenario['slug'], case)
    if master == 'libcosim':
        return run_libcosim(ssp, step, scenario['stop_time'], overrides)
    if master == 'fmpy-ssp':
        return run_fmpy_ssp(ssp, step, scenario['stop_time'], overrides)
    if master == 'rust':
        return run_rust(scenario, dist, case, step, overrides)
    raise ValueError(f"unknown master {master!r}")


def _first_error_line(message: str) -> str:
    """The FMU's own error message if the log has one, else the first line."""
    lines = message.splitlines() or ['?']
    fmu = [line for line in lines if 'fmi2' in line and 'rror' in line.lower()]
    line = (fmu or lines)[0].strip()
    return line[line.find('fmi2'):] if fmu else line


def main(argv=None):
    p = argparse.ArgumentParser(description='max |e_x| of the S5 scenarios in every master')
    p.add_argument('--dist', default=os.path.join(ROOT, 'dist'))
    p.add_argument('--scenario', nargs='+', default=['s5_line', 's5_ellipse'])
    p.add_argument('--steps', nargs='+', type=float, default=list(STEPS))
    p.add_argument('--masters', nargs='+', default=list(MASTERS), choices=MASTERS)
    p.add_argument('--cases', nargs='+', default=None, help='default: every case of the scenario')
    a = p.parse_args(argv)
    variants = [('as built', None), (f'{DELAY}=0', 0), (f'{DELAY}=1', 1)]
    failures = []
    for slug in a.scenario:
        scenario = load_scenario(slug)
        has_delay = controller_has(a.dist, scenario, DELAY)
        print(f"\n{scenario['name']}: max |x_d - tip| [m]" + ('' if has_delay else f"  (no {DELAY} in these FMUs)"))
        print(f"{'master':13s} {'case':7s} {'h [ms]':>6s}  " + '  '.join(f'{name:>20s}' for name, _ in variants))
        for master in a.masters:
            if master == 'rust' and not rust_master_available():
                print(f"{master:13s} (examples/master/s5_master.rs does not exist yet)")
                continue
            for case in a.cases or list(scenario['case']):
                for step in a.steps:
                    cells = []
                    for _, delay in variants:
                        if delay is not None and not has_delay:
                            cells.append('n/a')
                            continue
                        try:
                            run = run_master(master, scenario, a.dist, case, step,
                                             None if delay is None else {f'ctrl.{DELAY}': delay})
                            cells.append(f'{max_tip_error(run, skip=1 if master == "fmpy-ssp" else 0):.3e}')
                        except MasterFailed as e:
                            failures.append(f"{scenario['name']} {master} {case} h = {step * 1e3:g} ms: "
                                            f"{_first_error_line(str(e))}")
                            cells.append(f'failed [{len(failures)}]')
                    print(f"{master:13s} {case:7s} {step * 1e3:6g}  " + '  '.join(f'{c:>20s}' for c in cells), flush=True)
    for k, failure in enumerate(failures, 1):
        print(f"[{k}] {failure}")


if __name__ == '__main__':
    if len(sys.argv) > 1 and sys.argv[1] == '--libcosim-worker':
        ssp, step, step_source, stop_time, out, record, *items = sys.argv[2:]
        sys.exit(_libcosim_worker(ssp, float(step), step_source == 'file', float(stop_time), out, record.split(','), items))
    main()
