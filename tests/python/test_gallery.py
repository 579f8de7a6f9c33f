"""The pieces of the figure gallery (examples/gallery.py), each on a short run; the whole gallery
(`./dev figures`, minutes) is not run here."""
import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "examples"))

import gallery  # noqa: E402


def first_and_last_frame(path):
    with Image.open(path) as gif:
        assert gif.format == "GIF"
        count = gif.n_frames
        gif.seek(0)
        first = np.asarray(gif.convert("RGB"), dtype=int)
        gif.seek(count - 1)
        last = np.asarray(gif.convert("RGB"), dtype=int)
    return count, first, last


def test_the_arm_animation_is_a_gif_of_the_moving_arm(dist, tmp_path):
    data = gallery.simulate_arm(str(dist), t_end=2.0)
    moving, still = tmp_path / "arm.gif", tmp_path / "still.gif"
    assert gallery.write_arm_animation(data, str(moving), "S5-ellipse, first 2 s", max_frames=6, dpi=40) == 6
    # The same run with the arm held at its start: only the clock changes from frame to frame.
    held = {k: (np.full_like(v, v[0]) if k.startswith(("plant.q[", "plant.tip[")) else v) for k, v in data.items()}
    gallery.write_arm_animation(held, str(still), "S5-ellipse, first 2 s", max_frames=6, dpi=40)
    count, first, last = first_and_last_frame(moving)
    _, still_first, still_last = first_and_last_frame(still)
    assert count == 6
    changed = (first != last).any(axis=-1).sum()
    clock_only = (still_first != still_last).any(axis=-1).sum()
    assert changed > 2 * clock_only > 0, (changed, clock_only)
    assert moving.stat().st_size < 100_000


def test_joint_positions_of_a_known_pose():
    # q = [90, -90, 0] deg: up one link, then two links along x (the S4 start, tip (2, 1)).
    points = gallery.joint_positions(np.radians([[90.0, -90.0, 0.0]]), np.ones(3))
    np.testing.assert_allclose(points[0], [[0, 0], [0, 1], [1, 1], [2, 1]], atol=1e-15)


def test_compact_png_keeps_the_picture_in_fewer_bytes(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    t = np.linspace(0, 6, 600)
    for k in range(3):
        ax.plot(t, np.sin(t + k), label=f"joint {k + 1}")
    ax.legend()
    ax.grid(True, alpha=0.3)
    source, target = tmp_path / "plot.png", tmp_path / "small.png"
    fig.savefig(source, dpi=90)
    plt.close(fig)
    size = gallery.compact_png(str(source), str(target))
    assert size == target.stat().st_size < 0.6 * source.stat().st_size
    with Image.open(source) as a, Image.open(target) as b:
        assert b.mode == "P" and b.size == a.size
        before, after = np.asarray(a.convert("RGB"), dtype=int), np.asarray(b.convert("RGB"), dtype=int)
    assert np.abs(before - after).mean() < 1.0
    # The same plot gives the same bytes.
    gallery.compact_png(str(source), str(tmp_path / "again.png"))
    assert (tmp_path / "again.png").read_bytes() == target.read_bytes()


def test_a_scenario_entry_lands_in_the_gallery_compacted(tmp_path, capsys):
    # The offline S4 figure (no FMUs) on a coarse grid, through the gallery's runner.
    entry = gallery.ScenarioFigures("s4_alpha", "s4_alpha.py", ("--points", "301"), uses_fmus=False)
    written = gallery.scenario_figures(entry, "unused", str(tmp_path), dpi=60)
    assert [os.path.basename(p) for p in written] == ["s4_alpha.png"]
    with Image.open(written[0]) as image:
        assert image.mode == "P" and image.size == (420, 270)   # 7 x 4.5 in at 60 dpi
    assert os.path.getsize(written[0]) < gallery.SIZE_LIMITS[".png"]
    assert gallery.gallery_name("s5_line", "hybrid_path.png") == "s5_line_hybrid_path.png"


@pytest.mark.parametrize("entry", gallery.SCENARIO_FIGURES, ids=lambda e: e.name)
def test_every_scenario_script_takes_the_gallery_options(entry):
    command = entry.command("dist", "out", 90)
    assert os.path.exists(command[1]), command[1]
    usage = subprocess.run([sys.executable, command[1], "--help"], capture_output=True, text=True, check=True).stdout
    for option in [c for c in command[2:] if c.startswith("--")]:
        assert option in usage, f"{entry.script} has no {option}"


def test_study_plots_run_the_sweep_tool_or_wait_for_results(tmp_path, capsys):
    study = gallery.StudyPlot("s5_mismatch", str(tmp_path / "missing.parquet"))
    command = study.command("WORK")
    assert command[1:] == [os.path.join(ROOT, "examples", "sweep.py"), "plot", os.path.join(ROOT, "examples", "studies", "s5_mismatch.toml"),
                           "--results", str(tmp_path / "missing.parquet"), "--out", "WORK"]
    assert gallery.study_plots(study, str(tmp_path)) is None
    assert "s5_mismatch: no " in capsys.readouterr().out
    assert os.listdir(tmp_path) == []


def test_the_readme_shows_committed_figures_within_their_size_limits():
    import re
    with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as f:
        shown = set(re.findall(r"examples/figures/[\w.-]+\.(?:png|gif)", f.read()))
    assert f"examples/figures/{gallery.ANIMATION}.gif" in shown
    for entry in gallery.SCENARIO_FIGURES:
        assert any(name.startswith(f"examples/figures/{entry.name}") for name in shown), entry.name
    for name in shown:
        path = os.path.join(ROOT, name)
        assert os.path.exists(path), name
        assert os.path.getsize(path) < gallery.SIZE_LIMITS[os.path.splitext(name)[1]], name
