"""examples/sweep.py: studies on a local Dask cluster against the same runs made serially and against
the scenario script; a worker killed mid-sweep; validation before any run; resume; failed runs as rows."""
import os
import pathlib
import signal
import sys
import textwrap

import numpy as np
import pyarrow.parquet as pq
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples"))

import s5_line  # noqa: E402
import sweep  # noqa: E402
from _study import StudyError, load_study  # noqa: E402

METRICS = ["max_abs_ex_m", "final_abs_ex_m", "max_torsion_deg", "max_abs_tau_Nm"]


def write_study(tmp_path, text, name="study.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return str(path)


def one_axis_study(tmp_path, axis):
    """An S5-line study of max |e_x| with the one axis given by its TOML lines."""
    return write_study(tmp_path, 'scenario = "s5_line"\nmetrics = ["max_abs_ex_m"]\n[[axis]]\n' + textwrap.dedent(axis))


def assert_refused_before_any_run(path, dist, tmp_path, capsys, needle):
    """The sweep tool exits with 2 naming `needle` and writes no results."""
    out = tmp_path / "never.parquet"
    assert sweep.main([path, "--dist", str(dist), "--out", str(out), "--workers", "0"]) == 2
    assert needle in capsys.readouterr().err
    assert not out.exists() and not (tmp_path / "never.parquet.parts").exists()


def ids_where(study, **wanted):
    """Run ids whose axis values are in the given lists."""
    return [r["run_id"] for r in study.runs if all(r["params"][k] in v for k, v in wanted.items())]


def bits(frame, column):
    return frame[column].to_numpy(dtype=np.float64).view(np.uint64)


@pytest.fixture(scope="module")
def mismatch(dist):
    return load_study("s5_mismatch", str(dist))


def test_dask_equals_serial_and_the_scenario_script(dist, mismatch, tmp_path):
    """16 runs of the real s5_mismatch study (6 s, h = 1 ms) on a 2-worker local cluster give the bits
    of the same runs made one after the other in this process; the zero-mismatch rows give the
    bits of examples/s5_line.py's summary (fresh instances, no sweep code)."""
    ids = ids_where(mismatch, mass_error=[-0.1, 0.0, 0.1, 0.2], stiffness_error=[0.0, 0.3])
    assert len(ids) == 16
    serial, complete = sweep.run_study(mismatch, str(tmp_path / "serial.parquet"), workers=0, run_ids=ids, progress=False)
    assert not complete and len(serial) == 16
    parallel, _ = sweep.run_study(mismatch, str(tmp_path / "dask.parquet"), workers=2, run_ids=ids, progress=False)
    assert list(parallel["run_id"]) == sorted(ids)
    assert (serial["status"] == "ok").all() and (parallel["status"] == "ok").all(), parallel["message"].tolist()
    assert parallel["worker"].nunique() == 2, "both workers ran"
    for m in METRICS:
        assert np.array_equal(bits(serial, m), bits(parallel, m)), m

    summary = s5_line.run_scenario(s5_line.SCENARIO, str(dist), str(tmp_path / "script"), plots=False, csv=False, progress=False)
    for case in ("hybrid", "naive"):
        row = parallel[(parallel["case"] == case) & (parallel["mass_error"] == 0.0) & (parallel["stiffness_error"] == 0.0)]
        assert len(row) == 1
        expected = {"max_abs_ex_m": summary[case]["max_abs_ex_m"], "final_abs_ex_m": summary[case]["final_abs_ex_m"],
                    "max_torsion_deg": max(summary[case]["max_abs_torsion_deg"]),
                    "max_abs_tau_Nm": max(summary[case]["max_abs_tau_Nm"])}
        got = {m: float(row[m].iloc[0]) for m in METRICS}
        print(case, got)
        assert got == expected, (case, got, expected)
    # The mismatch matters: no two rows of a case agree.
    assert serial.groupby("case")["max_abs_ex_m"].nunique().min() == 8


def test_reset_instances_give_the_bits_of_fresh_ones(dist, mismatch):
    """One store runs A, B, A: both A rows equal, and equal A on a store whose instances are new."""
    from _sweep_worker import FMUStore

    a, b = mismatch.runs[ids_where(mismatch, case=["naive"], mass_error=[0.1], stiffness_error=[-0.2])[0]], mismatch.runs[0]
    short = lambda spec: {**spec, "stop_time": 2.0}   # noqa: E731
    used, fresh = FMUStore(mismatch.files), FMUStore(mismatch.files)
    try:
        first, _, again = used.run(short(a)), used.run(short(b)), used.run(short(a))
        new = fresh.run(short(a))
    finally:
        used.close()
        fresh.close()
    for m in METRICS:
        assert first[m] == again[m] == new[m], m
    assert first["status"] == "ok"


def test_a_worker_killed_mid_sweep_loses_nothing(dist, tmp_path):
    """SIGKILL of a worker process while runs are in flight: Dask reruns its tasks on the other
    worker and on the one the nanny restarts; every run is saved once, with the serial bits."""
    from distributed import Client, LocalCluster
    import logging

    study = load_study("s5_mismatch", str(dist), stop_time=2.0)
    ids = ids_where(study, case=["hybrid"], mass_error=[-0.1, 0.0, 0.1], stiffness_error=[-0.1, 0.0, 0.1, 0.2])
    assert len(ids) == 12
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.CRITICAL) as cluster, Client(cluster) as client:
        pids = client.run(os.getpid)
        killed = []

        def kill_the_other_worker(row):
            if killed:
                return
            producer = int(row["worker"].rsplit(":", 1)[1])
            address, victim = next((a, pid) for a, pid in pids.items() if pid != producer)
            in_flight = len(client.processing()[address])
            os.kill(victim, signal.SIGKILL)
            killed.append((victim, in_flight))

        rows, complete = sweep.run_study(study, str(tmp_path / "killed.parquet"), run_ids=ids, client=client,
                                         on_row=kill_the_other_worker, progress=False)
        assert killed, "a worker was killed"
        alive = client.run(os.getpid)
    victim, in_flight = killed[0]
    print(f"killed worker {victim} with {in_flight} run(s) assigned; rows by worker: {rows['worker'].value_counts().to_dict()}")
    assert in_flight >= 1, "the killed worker had runs in flight"
    assert victim not in alive.values()
    assert sorted(rows["run_id"]) == sorted(ids) and rows["run_id"].is_unique
    assert (rows["status"] == "ok").all(), rows["message"].tolist()
    serial, _ = sweep.run_study(study, str(tmp_path / "serial.parquet"), workers=0, run_ids=ids, progress=False)
    for m in METRICS:
        assert np.array_equal(bits(rows, m), bits(serial, m)), m


def test_an_existing_cluster_needs_no_shared_files(dist, tmp_path):
    """--scheduler: a scheduler and a 2-thread worker started elsewhere, whose Python path has neither
    examples/ nor the FMUs; the worker code and the FMUs reach them through the plugins."""
    import socket
    import subprocess

    from distributed import Client

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "FLEXARM_DIST")}
    logs = open(tmp_path / "cluster.log", "w")
    scheduler = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                  "--port", str(port), "--no-dashboard"], cwd=elsewhere, env=env, stdout=logs, stderr=logs)
    worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "1",
                               "--nthreads", "2", "--no-dashboard", "--local-directory", str(elsewhere)],
                              cwd=elsewhere, env=env, stdout=logs, stderr=logs)
    try:
        with Client(address, timeout=60) as client:
            client.wait_for_workers(1, timeout=60)
        study = load_study("s5_mismatch", str(dist), stop_time=0.5)
        ids = list(range(0, 60, 10))
        rows, _ = sweep.run_study(study, str(tmp_path / "remote.parquet"), scheduler=address, run_ids=ids, progress=False)
    finally:
        for process in (worker, scheduler):
            process.terminate()
        for process in (worker, scheduler):
            process.wait(timeout=30)
        logs.close()
    assert (rows["status"] == "ok").all(), rows["message"].tolist()
    assert rows["worker"].nunique() == 1
    serial, _ = sweep.run_study(study, str(tmp_path / "serial.parquet"), workers=0, run_ids=ids, progress=False)
    for m in METRICS:
        assert np.array_equal(bits(rows, m), bits(serial, m)), m


def test_an_unknown_parameter_fails_before_any_run(dist, tmp_path, capsys):
    path = one_axis_study(tmp_path, """\
        name = "mass"
        set = ["ctrl.model.link[*].masss"]
        values = [9.0, 11.0]
        """)
    with pytest.raises(StudyError, match=r"unknown parameter 'ctrl\.model\.link\[\*\]\.masss'"):
        load_study(path, str(dist))
    assert_refused_before_any_run(path, dist, tmp_path, capsys, "ctrl.model.link[*].masss")
    # A misspelt axis key and an unknown component are named too.
    with pytest.raises(StudyError, match=r"unknown key\(s\) 'value'"):
        load_study(one_axis_study(tmp_path, 'name = "ctrl.K_pm"\nvalue = [1.0]\n'), str(dist))
    with pytest.raises(StudyError, match=r"'robot.K_pm': no component 'robot'"):
        load_study(one_axis_study(tmp_path, 'name = "robot.K_pm"\nvalues = [1.0]\n'), str(dist))


def test_a_value_the_fmu_refuses_fails_before_any_run(dist, tmp_path, capsys):
    path = one_axis_study(tmp_path, """\
        name = "plant_mass"
        set = ["plant.link[2].mass"]
        values = [10.0, 12.0, -1.0]
        """)
    with pytest.raises(StudyError) as refused:
        load_study(path, str(dist))
    message = str(refused.value)
    print(message)
    assert "FlexArm (plant) refuses" in message and "plant.link[2].mass = -1.0" in message
    assert "link[2].mass = -1 is invalid" in message, "the FMU's own message"
    assert_refused_before_any_run(path, dist, tmp_path, capsys, "link[2].mass = -1 is invalid")
    # A value of the wrong type is refused by the study loader itself.
    with pytest.raises(StudyError, match=r"ctrl\.mode is an Integer, not 1\.5"):
        load_study(one_axis_study(tmp_path, 'name = "ctrl.mode"\nvalues = [1, 1.5]\n'), str(dist))


SMALL = """\
    name = "small"
    scenario = "s5_line"
    stop_time = 0.5
    metrics = ["max_abs_ex_m", "max_abs_tau_Nm"]
    [[axis]]
    name = "K_pm"
    set = ["ctrl.K_pm"]
    linspace = [80.0, 120.0, 10]
    [[plot]]
    kind = "lines"
    x = "K_pm"
    y = "max_abs_ex_m"
    logx = false
    """


def test_an_interrupted_study_resumes_where_it_stopped(dist, tmp_path):
    path = write_study(tmp_path, SMALL)
    study = load_study(path, str(dist))
    out = tmp_path / "small.parquet"
    seen = []

    def interrupt_after_four(row):
        seen.append(row["run_id"])
        if len(seen) == 4:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep.run_study(study, str(out), workers=2, on_row=interrupt_after_four, progress=False)
    parts = sorted((tmp_path / "small.parquet.parts").glob("part-*.parquet"))
    saved = [i for p in parts for i in pq.read_table(p).column("run_id").to_pylist()]
    assert sorted(saved) == sorted(seen) and not out.exists()

    with pytest.raises(StudyError, match="--resume continues it"):
        sweep.run_study(study, str(out), workers=0, progress=False)
    resumed = []
    rows, complete = sweep.run_study(study, str(out), workers=0, resume=True, on_row=lambda r: resumed.append(r["run_id"]),
                                     progress=False)
    assert complete and out.exists() and not (tmp_path / "small.parquet.parts").exists()
    assert sorted(resumed) == sorted(set(range(10)) - set(seen)), "only the runs not saved"
    on_disk = pq.read_table(out).column("run_id").to_pylist()
    assert on_disk == list(range(10)), "every run id once"
    assert (rows["status"] == "ok").all()
    # The rows of the resumed study are those of one made in one go.
    whole, _ = sweep.run_study(study, str(tmp_path / "whole.parquet"), workers=0, progress=False)
    assert np.array_equal(bits(whole, "max_abs_ex_m"), bits(rows, "max_abs_ex_m"))

    # Other settings are another study: their results are not mixed with these.
    other = load_study(path, str(dist), stop_time=0.25)
    with pytest.raises(StudyError, match="another study or with other settings"):
        sweep.run_study(other, str(out), workers=0, resume=True, progress=False)
    # The plot command reads the file.
    assert sweep.main(["plot", path, "--dist", str(dist), "--results", str(out), "--out", str(tmp_path / "plots")]) == 0
    assert (tmp_path / "plots" / "study_max_abs_ex_m.png").stat().st_size > 1000


def test_a_failed_run_is_a_row(dist, tmp_path):
    """One integrator step allowed per doStep is too few for h = 1 ms at rtol 1e-11: fmi2Discard."""
    path = write_study(tmp_path, """\
        scenario = "s5_line"
        stop_time = 0.2
        metrics = ["max_abs_ex_m"]
        [[axis]]
        name = "plant.solver.max_steps"
        values = [100000, 1]
        [[axis]]
        name = "master"
        values = ["gauss-seidel", "jacobi"]
        """)
    study = load_study(path, str(dist))
    rows, complete = sweep.run_study(study, str(tmp_path / "failed.parquet"), workers=0, progress=False)
    assert complete and len(rows) == 4
    ok = rows[rows["plant.solver.max_steps"] == 100000]
    failed = rows[rows["plant.solver.max_steps"] == 1]
    assert (ok["status"] == "ok").all() and ok["max_abs_ex_m"].notna().all()
    assert (failed["status"] == "discard").all() and failed["max_abs_ex_m"].isna().all()
    for message in failed["message"]:
        assert message.startswith("plant: fmi2DoStep(") and "step discarded" in message, message


def test_step_size_study_expands_masters_and_overrides(dist):
    """The Jacobi choices carry the scenario's [jacobi] table (input_delay_steps = 1) unless they
    override it; the Gauss–Seidel runs do not; h is the step of the run."""
    study = load_study("step_size", str(dist))
    assert len(study.runs) == 3 * 2 * 7
    for run in study.runs:
        delay = run["starts"]["ctrl"].get("input_delay_steps")
        expected = {"gauss-seidel": None, "jacobi": 1, "jacobi, no prediction": 0}[run["params"]["master"]]
        assert delay == expected
        assert run["master"] == ("gauss-seidel" if run["params"]["master"] == "gauss-seidel" else "jacobi")
        assert run["step"] == run["params"]["step"]


MONTE_CARLO = """\
    scenario = "s5_line"
    stop_time = 0.3
    metrics = ["max_abs_ex_m"]
    draws = 4
    seed = {seed}
    [[axis]]
    name = "case"
    values = ["hybrid", "naive"]
    [[axis]]
    name = "mass_error"
    relative = ["ctrl.model.link[*].mass"]
    normal = [0.0, 0.05]
    [[axis]]
    name = "K_pm"
    set = ["ctrl.K_pm"]
    loguniform = [50.0, 200.0]
    [[plot]]
    kind = "lines"
    x = "K_pm"
    y = "max_abs_ex_m"
    group = "case"
    """


def test_random_draws_are_seeded_and_paired_across_the_grid(dist, tmp_path):
    one = load_study(write_study(tmp_path, MONTE_CARLO.format(seed=7), "a.toml"), str(dist))
    same = load_study(write_study(tmp_path, MONTE_CARLO.format(seed=7), "b.toml"), str(dist))
    other = load_study(write_study(tmp_path, MONTE_CARLO.format(seed=8), "c.toml"), str(dist))
    assert len(one.runs) == 2 * 4
    draws = [(r["params"]["draw"], r["params"]["mass_error"], r["params"]["K_pm"]) for r in one.runs]
    assert draws == [(r["params"]["draw"], r["params"]["mass_error"], r["params"]["K_pm"]) for r in same.runs]
    assert draws != [(r["params"]["draw"], r["params"]["mass_error"], r["params"]["K_pm"]) for r in other.runs]
    assert draws[:4] == draws[4:], "hybrid and naive get the same draws"
    for r in one.runs:
        assert 50.0 <= r["params"]["K_pm"] <= 200.0 and r["starts"]["ctrl"]["K_pm"] == r["params"]["K_pm"]
        assert r["starts"]["ctrl"]["model.link[3].mass"] == 10.0 * (1.0 + r["params"]["mass_error"])
    rows, complete = sweep.run_study(one, str(tmp_path / "mc.parquet"), workers=0, progress=False)
    assert complete and (rows["status"] == "ok").all() and list(rows["draw"]) == [0, 1, 2, 3] * 2
    assert sweep.main(["plot", str(tmp_path / "a.toml"), "--dist", str(dist), "--results", str(tmp_path / "mc.parquet"),
                       "--out", str(tmp_path)]) == 0
