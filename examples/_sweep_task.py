"""The Dask task of examples/sweep.py, alone in a module that imports nothing at the top: the
scheduler unpickles task graphs, so it imports this module too, and needs neither fmpy nor NumPy
for it. The run itself is the worker's FMUStore (examples/_sweep_worker.py, in a worker plugin)."""


def run_on_worker(spec: dict, plugin_name: str) -> dict:
    from distributed import get_worker

    return get_worker().plugins[plugin_name].store.run(spec)
