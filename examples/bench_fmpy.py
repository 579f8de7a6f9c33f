"""S5-line (hybrid case, 6 s, h = 1 ms) closed loop in fmpy: wall time, real-time factor, and the
share of the wall time spent inside our FMUs' fmi2DoStep / fmi2SetReal / fmi2GetReal.

Two runs of the same loop (examples/_scenario.py): a plain one for the wall time, and one whose
FMI calls are timed one by one. The time inside the calls is their measured duration minus the
cost of timing a call into a C function that does nothing (measured here, the same ctypes
crossing), so the share counts our code, not fmpy's.

    python examples/bench_fmpy.py [--dist dist]
"""
import argparse
import ctypes
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _scenario  # noqa: E402

CALLS = ('fmi2DoStep', 'fmi2SetReal', 'fmi2GetReal')


def timing_overhead() -> float:
    """Seconds a timed ctypes call costs beyond the callee: perf_counter twice and a call into libc's abs."""
    libc_abs = ctypes.CDLL(None).labs
    libc_abs.argtypes, libc_abs.restype = [ctypes.c_long], ctypes.c_long
    n = 200_000
    start = time.perf_counter()
    for _ in range(n):
        t0 = time.perf_counter()
        libc_abs(-1)
        time.perf_counter() - t0
    return (time.perf_counter() - start) / n


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--dist', default=os.environ.get('FLEXARM_DIST', 'dist'))
    args = parser.parse_args()
    here = os.path.dirname(os.path.abspath(__file__))
    scenario = _scenario.load_scenario(os.path.join(here, 'scenarios', 's5_line.toml'))
    stop = scenario['stop_time']
    record = ['plant.q[1]']

    sim = _scenario.scenario_simulation(scenario, args.dist, case='hybrid')
    start = time.perf_counter()
    sim.run(t_end=stop, record=record, progress=False)
    wall = time.perf_counter() - start

    inside = {}
    calls = {}
    original_init = _scenario._Instance.__init__

    def timed_init(self, model, *args, **kwargs):
        original_init(self, model, *args, **kwargs)
        for name in CALLS:
            function = getattr(self.fmu, name)
            key = (self.name, name)
            inside.setdefault(key, 0.0)
            calls.setdefault(key, 0)

            def timed(*a, _f=function, _k=key):
                t0 = time.perf_counter()
                result = _f(*a)
                inside[_k] += time.perf_counter() - t0
                calls[_k] += 1
                return result
            setattr(self.fmu, name, timed)

    _scenario._Instance.__init__ = timed_init
    try:
        sim = _scenario.scenario_simulation(scenario, args.dist, case='hybrid')
        start = time.perf_counter()
        sim.run(t_end=stop, record=record, progress=False)
        timed_wall = time.perf_counter() - start
    finally:
        _scenario._Instance.__init__ = original_init
    overhead = timing_overhead()
    steps = int(round(stop / sim.step))
    own = {key: max(0.0, inside[key] - calls[key] * overhead) for key in inside}
    total_own = sum(own.values())
    load = ' '.join(open('/proc/loadavg').read().split()[:3])
    print(f"## S5-line closed loop in fmpy ({stop:g} s, h = {sim.step:g} s, {steps} steps; load {load})")
    print(f"wall time {wall:.2f} s: {stop / wall:.1f}x real time, {wall / steps * 1e6:.1f} us per step")
    print(f"inside our FMUs: {total_own / steps * 1e6:.2f} us per step, {100 * total_own / timed_wall:.1f}% of the wall time "
          f"(timed run {timed_wall:.2f} s; timing cost {overhead * 1e9:.0f} ns per call subtracted)")
    print("| unit | call | calls per step | us per step |")
    print("|---|---|---:|---:|")
    for (unit, name), seconds in sorted(own.items()):
        print(f"| {unit} | {name} | {calls[(unit, name)] / steps:.1f} | {seconds / steps * 1e6:.2f} |")


if __name__ == '__main__':
    main()
