#!/usr/bin/env python3
"""Speed of examples/sweep.py: the same 64 runs of the s5_mismatch study (S5-line, 6 s at h = 1 ms)
on a local Dask cluster of 1 worker and of 2 workers; prints both wall times and their ratio (the
issue's target on a 2-core machine: at least 1.7x), the load average around each, and how many
cores two processes could get just before and after (the same pure-Python loop in one process and
in two at once): on a shared machine that, not 2, bounds the speed-up.

The time is that of run_study on a cluster already started (the FMUs are sent, written and loaded
by each worker within it); the cluster's own start is printed apart. Not a test: nothing is asserted.

    python examples/bench_sweep.py [--dist dist] [--runs 64] [--workers 1 2] [--repeat 1]
"""
import argparse
import logging
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sweep  # noqa: E402
from _study import load_study  # noqa: E402


def load() -> str:
    return ' '.join(open('/proc/loadavg').read().split()[:3])


def _spin(n: int) -> float:
    start = time.perf_counter()
    s = 0
    for i in range(n):
        s += i
    return time.perf_counter() - start


def parallelism(n: int = 10_000_000) -> float:
    """How many cores two processes get at the moment: the same pure-Python loop run alone, then
    in two processes at once; 2 on an idle 2-core machine, 1 when others leave us one core."""
    import multiprocessing

    with multiprocessing.get_context('spawn').Pool(2) as pool:
        alone = pool.apply(_spin, (n,))
        together = max(pool.map(_spin, [n, n], chunksize=1))
    return 2 * alone / together


def main():
    from distributed import Client, LocalCluster

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--dist', default=os.environ.get('FLEXARM_DIST', os.path.join(sweep.ROOT, 'dist')))
    p.add_argument('--runs', type=int, default=64)
    p.add_argument('--workers', type=int, nargs='+', default=[1, 2])
    p.add_argument('--repeat', type=int, default=1, help='rounds over the worker counts, alternating; the best time of each counts')
    a = p.parse_args()
    study = load_study('s5_mismatch', a.dist)
    # Every n-th run, so that both cases and the whole grid are in the sample.
    stride = max(1, len(study.runs) // a.runs)
    ids = [r['run_id'] for r in study.runs[::stride]][:a.runs]
    print(f"## {len(ids)} runs of {study.name} ({study.scenario['name']}, {study.runs[0]['stop_time']:g} s at "
          f"h = {study.runs[0]['step']:g} s); {os.cpu_count()} cores")
    times = {}
    cores = parallelism()
    print(f"cores available to two processes now (a pure-Python loop in 1 and in 2 processes): {cores:.2f}; load average {load()}")
    with tempfile.TemporaryDirectory() as tmp:
        for n in [n for _ in range(a.repeat) for n in a.workers]:
            before = load()
            start = time.perf_counter()
            with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                              silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
                started = time.perf_counter() - start
                start = time.perf_counter()
                rows, _ = sweep.run_study(study, os.path.join(tmp, f'w{n}-{time.time_ns()}.parquet'), run_ids=ids,
                                          client=client, progress=False)
                elapsed = time.perf_counter() - start
                times[n] = min(times.get(n, elapsed), elapsed)
            ok = int((rows['status'] == 'ok').sum())
            per_run = rows['wall_time_s'].median()
            print(f"{n} worker(s): {elapsed:.2f} s for {len(rows)} runs ({ok} ok; median {per_run:.3f} s per run on a worker); "
                  f"cluster start {started:.2f} s; load average {before} before, {load()} after")
    if 1 in times:
        for n, t in times.items():
            if n != 1:
                print(f"speed-up with {n} workers: {times[1] / t:.2f}x" + (f" (best of {a.repeat} each)" if a.repeat > 1 else ''))
    print(f"cores available to two processes after: {parallelism():.2f} (before: {cores:.2f})")


if __name__ == '__main__':
    main()
