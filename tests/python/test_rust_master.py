"""The Rust master (examples/master/s5_master.rs over examples/master) against the fmpy master loop of
examples/_scenario.py: the same scenario file at h = 1 ms, every recorded output of s5_line.record_list."""
import pathlib
import re
import subprocess
import sys
import tomllib

import numpy as np
import pytest
from fmpy import read_model_description

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples"))

import s5_line  # noqa: E402
from _scenario import Model, Simulation, load_scenario, save_csv, scenario_simulation  # noqa: E402

SCENARIOS = ROOT / "examples" / "scenarios"


def fmpy_simulation(path, case, dist):
    """The scenario file as a _scenario.Simulation: start values with the case's overrides, whole
    arrays connected element-wise over the indices both ends have."""
    spec = tomllib.loads(path.read_text())
    models, names = [], {}
    for c in spec["component"]:
        fmu = str(dist / f"{c['fmu']}.fmu")
        models.append(Model(c["name"], fmu, {**c.get("start", {}), **spec["case"][case].get(c["name"], {})}))
        names[c["name"]] = {v.name for v in read_model_description(fmu).modelVariables}
    connections = []
    pairs = spec.get("connections", []) + [p for c in spec["component"] for p in c.get("connections", [])]
    for src, dst in pairs:
        (su, sv), (du, dv) = src.split(".", 1), dst.split(".", 1)
        if sv in names[su] and dv in names[du]:
            connections.append((src, dst))
            continue
        i = 1
        while f"{sv}[{i}]" in names[su] and f"{dv}[{i}]" in names[du]:
            connections.append((f"{src}[{i}]", f"{dst}[{i}]"))
            i += 1
        assert i > 1, (src, dst)
    return Simulation(models, connections, step=spec["step"]), spec["stop_time"]


def rust_csv(dist, tmp_path, scenario, case, jacobi=False):
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "flexarm-master"], cwd=ROOT, check=True)
    out = tmp_path / "rust.csv"
    run = subprocess.run([str(ROOT / "target" / "release" / "s5_master"), str(scenario), case,
                          "--dist", str(dist), "--csv", str(out)] + (["--jacobi"] if jacobi else []),
                         cwd=ROOT, check=True, capture_output=True, text=True)
    print(run.stdout)
    return out


@pytest.mark.parametrize("family, case", [("s5_line", "hybrid"), ("s5_line", "naive"), ("s5_ellipse", "hybrid")])
def test_rust_master_equals_fmpy_master(dist, tmp_path, family, case):
    scenario = SCENARIOS / f"{family}.toml"
    csv = rust_csv(dist, tmp_path, scenario, case)
    header = csv.read_text().splitlines()[0].split(",")
    rust = np.loadtxt(csv, delimiter=",", skiprows=1)

    sim, stop_time = fmpy_simulation(scenario, case, dist)
    data = sim.run(stop_time, s5_line.record_list(3), progress=False)

    assert header == list(data), "the same columns in the same order"
    assert rust.shape == (round(stop_time / sim.step) + 1, len(header))
    worst = {name: float(np.abs(rust[:, j] - data[name]).max()) for j, name in enumerate(header)}
    assert max(worst.values()) <= 1e-9, worst
    # The Rust values went through the CSV's 13 digits; written the same way, fmpy's compare exactly.
    save_csv(tmp_path / "fmpy.csv", data)
    as_written = np.abs(rust - np.loadtxt(tmp_path / "fmpy.csv", delimiter=",", skiprows=1)).max()
    print(f"max |Rust - fmpy|: {max(worst.values()):.3e} against fmpy's doubles, {as_written:.3e} as both CSVs write them"
          f" (files identical: {csv.read_text() == (tmp_path / 'fmpy.csv').read_text()})")
    assert as_written <= 1e-9
    # The CSV format of _scenario.save_csv.
    lines = csv.read_text().splitlines()
    for line in (lines[1], lines[len(lines) // 2], lines[-1]):
        assert all(re.fullmatch(r"-?\d\.\d{12}e[+-]\d{2,3}", f) for f in line.split(",")), line



def test_rust_jacobi_master_equals_fmpy_jacobi_master(dist, tmp_path):
    """_scenario.Simulation(master='jacobi') with the [jacobi] overrides makes the calls of the Rust
    master's --jacobi: the CSVs are the same file."""
    scenario = SCENARIOS / "s5_line.toml"
    csv = rust_csv(dist, tmp_path, scenario, "hybrid", jacobi=True)
    spec = load_scenario(str(scenario))
    data = scenario_simulation(spec, str(dist), case="hybrid", jacobi=True, master="jacobi").run(
        spec["stop_time"], s5_line.record_list(3), progress=False)
    save_csv(tmp_path / "fmpy.csv", data)
    assert csv.read_text() == (tmp_path / "fmpy.csv").read_text()
