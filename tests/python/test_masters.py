"""The scenario SSP files that fmu_build writes (<dist>/ssp/<slug>_<case>.ssp), checked against the
SSP 1.0 schemas and against the scenario files, and run in libcosim and in fmpy's SSP runner, the
two Jacobi masters at hand.

The closed-loop runs in those masters need the controller's input_delay_steps, outputs computed in
Initialization Mode (libcosim exchanges values there) and a bounded torque for the all-zero inputs of
fmpy's first step; they are expected to fail on FMUs without input_delay_steps (strict xfail: they
turn into plain asserts as soon as the parameter exists)."""
import math
import pathlib
import sys
import tomllib
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from lxml import etree

import fmpy.ssp

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples"))

import masters  # noqa: E402

SCENARIO_DIR = ROOT / "examples" / "scenarios"
SCHEMAS = pathlib.Path(fmpy.ssp.__file__).parent / "schema"
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}


def _scenarios():
    out = {}
    for path in sorted(SCENARIO_DIR.glob("*.toml")):
        with open(path, "rb") as f:
            out[path.stem] = tomllib.load(f)
    return out


# The planar scenarios: those of a robot (`robot = …`, packaged with its URDF build) are run by
# their own tests (test_s5_space.py).
SCENARIOS = {slug: s for slug, s in _scenarios().items() if "robot" not in s}
# The cases fmu_build packages (a scenario's `ssp` list, else all of them).
CASES = [(slug, case) for slug, s in SCENARIOS.items() for case in s.get("ssp", list(s["case"]))]
CASE_IDS = [f"{slug}_{case}" for slug, case in CASES]


def _dists(dist):
    return [d for d in (dist, dist / "joints7") if (d / "ssp").is_dir()]


def _ssp(dist, slug, case) -> pathlib.Path:
    path = dist / "ssp" / f"{slug}_{case}.ssp"
    assert path.is_file(), f"{path} missing: fmu_build writes it next to the FMUs"
    return path


def _variables(fmu_path):
    return {v.name: v for v in read_model_description(str(fmu_path)).modelVariables}


def _expected_starts(scenario, case, fmus):
    """{component: {variable: value}}: start, then case, then the [jacobi] values the FMU has."""
    out = {c["name"]: dict(c.get("start", {})) for c in scenario["component"]}
    for component, values in scenario["case"][case].items():
        out[component].update(values)
    for component, values in scenario.get("jacobi", {}).items():
        out[component].update({k: v for k, v in values.items() if k in fmus[component]})
    return out


def _expected_connections(scenario, fmus):
    """Scalar (start, end) pairs: arrays element-wise over the indices both FMUs have."""
    out = []
    for start, end in scenario["connections"]:
        (su, sv), (du, dv) = start.split(".", 1), end.split(".", 1)
        if sv in fmus[su]:
            out.append(((su, sv), (du, dv)))
            continue
        i = 1
        while f"{sv}[{i}]" in fmus[su] and f"{dv}[{i}]" in fmus[du]:
            out.append(((su, f"{sv}[{i}]"), (du, f"{dv}[{i}]")))
            i += 1
        assert i > 1, (start, end)
    return out


def _fmus(dist, scenario):
    return {c["name"]: _variables(dist / f"{c['fmu']}.fmu") for c in scenario["component"]}


def _controller_has(dist, name):
    return name in _variables(dist / "HybridCartesianJoint.fmu")


# ----------------------------------------------------------------------------------------------
# The files


def test_every_ssd_and_ssv_validates_against_the_ssp_1_0_schemas(dist):
    ssd_schema = etree.XMLSchema(file=str(SCHEMAS / "SystemStructureDescription.xsd"))
    ssv_schema = etree.XMLSchema(file=str(SCHEMAS / "SystemStructureParameterValues.xsd"))
    checked = 0
    for d in _dists(dist):
        for slug, case in CASES:
            with zipfile.ZipFile(_ssp(d, slug, case)) as z:
                for name in z.namelist():
                    schema = ssd_schema if name == "SystemStructure.ssd" else ssv_schema if name.endswith(".ssv") else None
                    if schema is None:
                        continue
                    tree = etree.fromstring(z.read(name))
                    assert schema.validate(tree), f"{d.name}/{slug}_{case}.ssp {name}: {schema.error_log}"
                    checked += 1
    assert checked >= 4 * len(CASES)   # one SSD and three SSVs each


@pytest.mark.parametrize("slug,case", CASES, ids=CASE_IDS)
def test_ssp_holds_the_fmus_built_and_fixed_timestamps(dist, slug, case):
    scenario = SCENARIOS[slug]
    with zipfile.ZipFile(_ssp(dist, slug, case)) as z:
        names = z.namelist()
        assert names[0] == "SystemStructure.ssd"
        for c in scenario["component"]:
            assert z.read(f"resources/{c['fmu']}.fmu") == (dist / f"{c['fmu']}.fmu").read_bytes()
        assert {n for n in names if n.endswith(".ssv")} == {f"resources/{c['name']}.ssv" for c in scenario["component"]}
        assert {info.date_time for info in z.infolist()} == {(1980, 1, 1, 0, 0, 0)}


@pytest.mark.parametrize("slug,case", CASES, ids=CASE_IDS)
def test_ssd_describes_the_scenario(dist, slug, case):
    scenario = SCENARIOS[slug]
    fmus = _fmus(dist, scenario)
    with zipfile.ZipFile(_ssp(dist, slug, case)) as z:
        root = etree.fromstring(z.read("SystemStructure.ssd"))
    components = root.findall("ssd:System/ssd:Elements/ssd:Component", NS)
    assert [(c.get("name"), c.get("source"), c.get("type")) for c in components] == [
        (c["name"], f"resources/{c['fmu']}.fmu", "application/x-fmu-sharedlibrary") for c in scenario["component"]]

    connections = _expected_connections(scenario, fmus)
    got = [((c.get("startElement"), c.get("startConnector")), (c.get("endElement"), c.get("endConnector")))
           for c in root.findall("ssd:System/ssd:Connections/ssd:Connection", NS)]
    assert got == connections

    # Connectors: every connected variable, plus the plant's tip (recorded by fmpy's runner), each
    # with the FMU's causality and type.
    wanted = {end for pair in connections for end in pair} | {("plant", "tip[1]"), ("plant", "tip[2]")}
    seen = set()
    for c in components:
        for connector in c.findall("ssd:Connectors/ssd:Connector", NS):
            name = connector.get("name")
            variable = fmus[c.get("name")][name]
            assert connector.get("kind") == variable.causality, name
            assert [etree.QName(t).localname for t in connector] == [variable.type], name
            seen.add((c.get("name"), name))
        binding = c.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS)
        assert [b.get("source") for b in binding] == [f"resources/{c.get('name')}.ssv"]
    assert seen == wanted

    experiment = root.find("ssd:DefaultExperiment", NS)
    assert float(experiment.get("startTime")) == 0.0
    assert float(experiment.get("stopTime")) == scenario["stop_time"]
    annotation = experiment.find("ssd:Annotations/ssc:Annotation", NS)
    assert annotation.get("type") == "com.opensimulationplatform"
    step = annotation.find("osp:Algorithm/osp:FixedStepAlgorithm", NS)
    assert float(step.get("baseStepSize")) == scenario["step"]


@pytest.mark.parametrize("slug,case", CASES, ids=CASE_IDS)
def test_ssv_files_hold_the_scenario_start_values_exactly(dist, slug, case):
    scenario = SCENARIOS[slug]
    fmus = _fmus(dist, scenario)
    expected = _expected_starts(scenario, case, fmus)
    with zipfile.ZipFile(_ssp(dist, slug, case)) as z:
        for component, values in expected.items():
            root = etree.fromstring(z.read(f"resources/{component}.ssv"))
            assert root.get("name") == f"{slug}_{case}"
            got = {}
            for p in root.findall("ssv:Parameters/ssv:Parameter", NS):
                (element,) = list(p)
                kind, text = etree.QName(element).localname, element.get("value")
                variable = fmus[component][p.get("name")]
                # Integer for Enumeration variables too (set with fmi2SetInteger).
                assert kind == {"Enumeration": "Integer"}.get(variable.type, variable.type), p.get("name")
                got[p.get("name")] = {"Real": float, "Integer": int, "Boolean": lambda s: s == "true"}[kind](text)
            assert got == values
            assert [type(got[k]) for k in values] == [
                {"Real": float, "Integer": int, "Enumeration": int, "Boolean": bool}[fmus[component][k].type] for k in values]


# ----------------------------------------------------------------------------------------------
# libcosim reads the files as meant


def _rewrite_ssd(source, target, edit):
    with zipfile.ZipFile(source) as z, zipfile.ZipFile(target, "w") as out:
        for info in z.infolist():
            data = z.read(info.filename)
            if info.filename == "SystemStructure.ssd":
                root = etree.fromstring(data)
                edit(root)
                data = etree.tostring(root, xml_declaration=True, encoding="UTF-8")
            out.writestr(info, data)
    return str(target)


def _drop_connections(root):
    system = root.find("ssd:System", NS)
    system.remove(system.find("ssd:Connections", NS))


def _nonic(tau):
    tau = np.clip(tau, 0.0, 1.0)
    return 126 * tau ** 5 - 420 * tau ** 6 + 540 * tau ** 7 - 315 * tau ** 8 + 70 * tau ** 9


@pytest.mark.parametrize("slug,case", CASES, ids=CASE_IDS)
def test_libcosim_applies_the_parameter_bindings_and_the_step(dist, tmp_path, slug, case):
    """Without its connections (so that no unit depends on another's initial outputs), libcosim runs
    the .ssp with the step of its OSP annotation, every bound start value reads back, and the
    trajectory follows the path those values describe."""
    scenario = SCENARIOS[slug]
    fmus = _fmus(dist, scenario)
    expected = _expected_starts(scenario, case, fmus)
    ssp = _rewrite_ssd(_ssp(dist, slug, case), tmp_path / "open.ssp", _drop_connections)
    record = ["traj.xd[1]", "traj.xd[2]"] + [f"{c}.{v}" for c, values in expected.items() for v in values]
    run = masters.run_libcosim(ssp, scenario["step"], scenario["stop_time"], record=record, step_from_file=True)
    h_ns = round(scenario["step"] * 1e9)
    n = round(scenario["stop_time"] / scenario["step"])
    assert run["time_ns"].tolist() == [k * h_ns for k in range(1, n + 1)]
    for component, values in expected.items():
        for variable, value in values.items():
            got = run["values"][f"{component}.{variable}"]
            assert np.all(got == float(value)), (component, variable, got[:3], value)
    t, x, y = run["time"], run["values"]["traj.xd[1]"], run["values"]["traj.xd[2]"]
    traj = next(c for c in scenario["component"] if c["name"] == "traj")["start"]
    if traj["shape"] == 1:
        s = _nonic(t / traj["duration"])
        for k, value in ((1, x), (2, y)):
            a, b = traj[f"line.start[{k}]"], traj[f"line.end[{k}]"]
            assert np.abs(value - (a + (b - a) * s)).max() < 1e-12
    elif traj["shape"] == 3:
        c1, c2, r, w, psi = (traj[k] for k in ("circle.center[1]", "circle.center[2]", "circle.radius", "circle.omega", "circle.phase"))
        assert np.abs(x - (c1 + r * np.cos(w * t + psi))).max() < 1e-12
        assert np.abs(y - (c2 - r * np.sin(w * t + psi))).max() < 1e-12
    else:
        c1, c2 = traj["ellipse.center[1]"], traj["ellipse.center[2]"]
        a, b = traj["ellipse.semi_axis[1]"], traj["ellipse.semi_axis[2]"]
        assert np.abs(((x - c1) / a) ** 2 + ((y - c2) / b) ** 2 - 1).max() < 1e-10
        assert (y[100:300] < c2).all() == traj["ellipse.clockwise"]   # from angle 0 clockwise: y falls first
        assert x.min() < c1 - 0.99 * a and y.max() > c2 + 0.99 * b


def test_fmpy_ssp_runner_steps_the_plant_as_simulate_fmu_does(dist, tmp_path):
    """The plant alone from an .ssp (its torque inputs left at their start, 0) and released with a
    motor 10° off, in fmpy's runner with ssp_parameter_set() plus a Boolean and a Real override,
    against fmpy's simulate_fmu on the FlexArm FMU itself."""
    def plant_only(root):
        _drop_connections(root)
        elements = root.find("ssd:System/ssd:Elements", NS)
        for component in elements.findall("ssd:Component", NS):
            if component.get("name") != "plant":
                elements.remove(component)
            else:
                connectors = component.find("ssd:Connectors", NS)
                for c in connectors.findall("ssd:Connector", NS):
                    if c.get("kind") != "output":
                        connectors.remove(c)

    ssp = _rewrite_ssd(_ssp(dist, "s5_line", "hybrid"), tmp_path / "plant.ssp", plant_only)
    q1 = math.radians(60.0)
    overrides = {"plant.qm_start_relaxed": False, "plant.qm_start[1]": q1 + math.radians(10.0)}
    h, stop = 1e-3, 1.0
    run = masters.run_fmpy_ssp(ssp, h, stop, overrides)
    start = {"solver.rtol": 1e-11, "solver.atol": 1e-13, "qm_start_relaxed": False, "qm_start[1]": overrides["plant.qm_start[1]"]}
    reference = simulate_fmu(str(dist / "FlexArm.fmu"), stop_time=stop, step_size=h, output_interval=h,
                             start_values=start, output=["tip[1]", "tip[2]"])
    # The runner labels a row with its step's start; masters.run_fmpy_ssp shifts it to the end.
    n = min(len(run["time"]), len(reference["time"]) - 1)
    assert n >= round(stop / h) - 1
    assert np.abs(run["time"][:n] - reference["time"][1:n + 1]).max() < 1e-9
    tip = np.column_stack([reference["tip[1]"], reference["tip[2]"]])[1:n + 1]
    assert np.abs(tip[-1] - tip[0]).max() > 1e-3    # the arm does move
    got = np.column_stack([run["values"]["plant.tip[1]"], run["values"]["plant.tip[2]"]])[:n]
    assert np.abs(got - tip).max() < 1e-12
    assert "[ERROR]" not in run["log"]


@pytest.mark.parametrize("slug,case", CASES, ids=CASE_IDS)
def test_ssp_parameter_set_gives_fmpys_runner_every_bound_value(dist, slug, case):
    """fmpy's runner ignores ParameterBindings; masters.ssp_parameter_set() reads them with fmpy's
    own SSD reader into the '<component>.<variable>' names its parameter_set takes."""
    scenario = SCENARIOS[slug]
    expected = _expected_starts(scenario, case, _fmus(dist, scenario))
    got = masters.ssp_parameter_set(str(_ssp(dist, slug, case)), {"ctrl.mode": 2}).parameters
    flat = [(f"{c}.{k}", v) for c, values in expected.items() for k, v in values.items()] + [("ctrl.mode", 2)]
    assert [(p.name, p.value) for p in got] == flat
    assert [type(p.value) for p in got] == [type(v) for _, v in flat]


# ----------------------------------------------------------------------------------------------
# The closed loops in the Jacobi masters

THRESHOLDS = {("s5_line", "hybrid"): 1e-5, ("s5_line", "naive"): 5e-6, ("s5_ellipse", "hybrid"): 2e-5,
              ("s6_line_midmass", "compensation"): 1e-3}


@pytest.mark.parametrize("slug,case", CASES, ids=CASE_IDS)
def test_libcosim_tracks_the_scenario(dist, slug, case):
    scenario = SCENARIOS[slug]
    h = 1e-3
    run = masters.run_libcosim(str(_ssp(dist, slug, case)), h, scenario["stop_time"])
    assert len(run["time"]) == round(scenario["stop_time"] / h)
    error = np.linalg.norm(run["xd"] - run["tip"], axis=1).max()
    print(f"libcosim {slug}_{case}, h = 1 ms: max |e_x| = {error:.3e} m")
    if (slug, case) in THRESHOLDS:
        assert error <= THRESHOLDS[(slug, case)]


@pytest.mark.parametrize("slug,case", CASES, ids=CASE_IDS)
def test_fmpy_ssp_runner_runs_to_the_end_without_fmi_error(dist, slug, case):
    scenario = SCENARIOS[slug]
    h = 1e-3
    run = masters.run_fmpy_ssp(str(_ssp(dist, slug, case)), h, scenario["stop_time"])
    assert run["time"][-1] >= scenario["stop_time"] - 1e-9
    assert "[ERROR]" not in run["log"] and "[FATAL]" not in run["log"], run["log"][-2000:]
    # Its first step sees every input at 0.0: count from the second.
    error = np.linalg.norm(run["xd"] - run["tip"], axis=1)[1:].max()
    print(f"fmpy SSP runner {slug}_{case}, h = 1 ms: max |e_x| after the first step = {error:.3e} m")
