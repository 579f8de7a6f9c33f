"""An experiment that starts at t_0 != 0 (fmi2SetupExperiment startTime) runs the same closed loop as
one that starts at 0, t_0 later: the trajectory's motion is timed from the experiment's start, and
the plant and the controllers do not depend on time.

The closed loops of the scenario scripts (examples/_scenario.py, Gauss–Seidel, through fmpy) at
t_0 = 100 s and t_0 = -3.5 s against t_0 = 0. The agreement is exact, not approximate: the FMI
layer hands every unit the time since the start, summed from the step sizes alone (n·h), so the
units compute with the same numbers whatever t_0 is. Only the master's own time column differs,
by t_0 (t_0 + n·h is rounded once more). libcosim, started at 100 s from an SSP file, runs the same
loop to rounding: the step sizes it passes are differences of its time points in doubles."""
import os
import re
import sys
import zipfile

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "examples"))

from _scenario import load_scenario, scenario_simulation  # noqa: E402
import masters  # noqa: E402
import s4_impact  # noqa: E402
import s5_line  # noqa: E402
import s6_line  # noqa: E402

START_TIMES = [100.0, -3.5]

# (scenario file, case, what to record)
LOOPS = {
    "s5_line-hybrid": ("s5_line", "hybrid", s5_line.record_list(3)),
    "s5_line-naive": ("s5_line", "naive", s5_line.record_list(3)),
    "s6_line-compensation": ("s6_line", "compensation", s6_line.record_list(3)),
    "s6_line_midmass-compensation": ("s6_line_midmass", "compensation", s6_line.record_list(3)),
    "s4_impact-rho1_k1e5": ("s4_impact", "rho1_k1e5", s4_impact.record_list()),
}

_runs = {}


def run(dist, loop, start_time):
    key = (loop, start_time)
    if key not in _runs:
        slug, case, record = LOOPS[loop]
        scenario = load_scenario(slug)
        sim = scenario_simulation(scenario, str(dist), case=case, start_time=start_time)
        _runs[key] = sim.run(start_time + scenario["stop_time"], record, progress=False)
    return _runs[key]


def max_tip_error(data):
    return float(np.hypot(data["traj.xd[1]"] - data["plant.tip[1]"], data["traj.xd[2]"] - data["plant.tip[2]"]).max())


@pytest.mark.parametrize("start_time", START_TIMES)
@pytest.mark.parametrize("loop", list(LOOPS))
def test_a_later_start_runs_the_same_loop(dist, loop, start_time):
    at_zero, shifted = run(dist, loop, 0.0), run(dist, loop, start_time)
    assert shifted["time"][0] == start_time
    np.testing.assert_allclose(shifted["time"] - start_time, at_zero["time"], rtol=0, atol=1e-12)
    assert max_tip_error(shifted) == max_tip_error(at_zero)
    for name in at_zero:
        if name != "time":
            assert np.array_equal(shifted[name], at_zero[name]), f"{name} differs at t_0 = {start_time}"


def test_the_motion_starts_at_the_start_time(dist):
    # The loop started at 100 s tracks as the thesis figures say (not a line that ended long ago).
    data = run(dist, "s5_line-hybrid", 100.0)
    assert max_tip_error(data) < 5e-6
    assert (data["traj.xd[1]"][0], data["traj.xd[2]"][0]) == (2.0, 0.0)
    halfway = np.searchsorted(data["time"], 102.0)
    assert 1.0 < data["traj.xd[1]"][halfway] < 2.0


def contact_events(load, dist, start_time):
    """The plant dropped onto a floor from start_time for 1 s: its logged contact events."""
    fmu_file = load(dist / "FlexArm.fmu")
    fmu = fmu_file.slave("drop")
    fmu.setDebugLogging(True, ["logEvents"])
    fmu.setupExperiment(startTime=start_time)
    vr = fmu_file.vr
    fmu.setBoolean([vr["surface.enabled"]] + [vr[f"joint[{i}].elastic"] for i in (1, 2, 3)], [True, False, False, False])
    # test_contact.py's drop: the tip starts just above the floor y = -1.5 and bounces.
    fmu.setReal([vr["surface.point[2]"], vr["gravity[2]"]] + [vr[f"q_start[{i}]"] for i in (1, 2, 3)],
                [-1.5, -9.81] + list(np.radians([-10.0, -20.0, -20.0])))
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    h = 1e-3
    for k in range(1000):
        fmu.doStep(start_time + k * h, h)
    fmu.terminate()
    fmu.freeInstance()
    return [(float(t), kind) for t, kind in re.findall(r"t = (\S+): contact (\w+)", fmu_file.log_text())]


def test_contact_events_are_logged_at_the_masters_time(load, dist):
    # The plant integrates in time since the start but names the master's time: the same
    # events, 100 s later (the log prints 12 decimals).
    at_zero, shifted = contact_events(load, dist, 0.0), contact_events(load, dist, 100.0)
    assert len(at_zero) >= 2 and [kind for _, kind in shifted] == [kind for _, kind in at_zero]
    for (t, _), (t_shifted, _) in zip(at_zero, shifted):
        assert 0.0 < t < 1.0 and abs(t_shifted - 100.0 - t) < 2e-12, (t, t_shifted)


def ssp_starting_at(source, target, start_time):
    """A copy of the SSP file whose DefaultExperiment starts at start_time (same duration)."""
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "SystemStructure.ssd":
                text, count = re.subn(r'<ssd:DefaultExperiment startTime="0\.0" stopTime="([0-9.]+)"',
                                      lambda m: f'<ssd:DefaultExperiment startTime="{start_time!r}" stopTime="{start_time + float(m.group(1))!r}"',
                                      data.decode())
                assert count == 1, "the SSD has no DefaultExperiment from 0"
                data = text.encode()
            zout.writestr(item, data)
    return target


def test_libcosim_runs_the_loop_from_a_later_start(dist, tmp_path):
    # libcosim takes the start time from the SSP's DefaultExperiment and counts time in integer
    # nanoseconds: at t = 100 s the step sizes it passes are differences of doubles,
    # 0.0010000000000047748 or 0.000999999999990564 s instead of 0.001 (its logAll trace), so the
    # run is the same loop to rounding, not bit for bit. Measured: the reference within 1.2e-13 m,
    # e_x within 1.9e-12 m, max |e_x| 1.8560764e-6 against 1.8560761e-6 m (1.2e-7 relative).
    source = dist / "ssp" / "s5_line_hybrid.ssp"
    at_zero = masters.run_libcosim(str(source), 1e-3, 6.0)
    shifted = masters.run_libcosim(ssp_starting_at(str(source), str(tmp_path / "later.ssp"), 100.0), 1e-3, 6.0)
    np.testing.assert_allclose(shifted["time"], at_zero["time"] + 100.0, rtol=0, atol=1e-9)
    assert abs(np.abs(at_zero["xd"] - shifted["xd"]).max()) <= 1.2e-12
    error = lambda run: np.linalg.norm(run["xd"] - run["tip"], axis=1)  # noqa: E731
    assert np.abs(error(at_zero) - error(shifted)).max() <= 1.9e-11
    assert error(at_zero).max() < 5e-6
    assert abs(error(shifted).max() / error(at_zero).max() - 1.0) <= 1.2e-6
