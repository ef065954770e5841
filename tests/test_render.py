"""Tests of rodsim.render on a synthetic run directory (no simulator involved).

The synthetic run follows the run-directory contract: a clamped-clamped buckle that grows into
point contact with the upper wall, then a flat segment that starts to slide while B slips and
protrudes, then unloads along a lower force curve (a hysteresis loop).
"""
from __future__ import annotations

import csv
import dataclasses
import json
import sys
from pathlib import Path

import imageio.v2 as imageio_v2
import imageio.v3 as iio
import numpy as np
import pytest

try:
    import rodsim.render  # noqa: F401
except ImportError:  # not installed and no rodsim/__init__.py yet: import from the checkout
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from rodsim.outdir import MARKER, read_marker, write_marker
from rodsim.render import load_run, plot_curves, render_animation
from rodsim.render import animation
from rodsim.render.curves import direction_runs
from rodsim.render.rodpanel import FILL, exaggeration

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
COLUMNS = ["step", "dlA", "dlB", "FA", "PA", "FB", "PB", "pattern", "B_state", "max_penetration",
           "residual", "iterations", "max_strain", "energy", "wall_work", "n_regions", "regions",
           "min_eigenvalue"]  # the last one stands for a column added later: read by name


def _shape(x, dlA, h):
    """Buckled shape for feed dlA: cosine buckle, then point contact, then a flat segment."""
    first_contact = np.pi ** 2 * h ** 2 / 4
    if dlA < first_contact:
        return np.sqrt(dlA / first_contact) * h * (1 - np.cos(2 * np.pi * x)) / 2
    flat = min(max(dlA / h ** 2 - 5.5, 0.0) * 0.15, 0.35)   # flat length [L]
    ramp = 0.5 - flat / 2
    u = np.clip(np.minimum(x, 1 - x) / ramp, 0, 1)
    return h * (1 - np.cos(np.pi * u)) / 2


def _force(dlA, h):
    """Loading F_A [EI/L^2]: free buckling, point contact, line contact, capped at F_Bmax."""
    knots = np.array([0, 0.3, np.pi ** 2 / 4, 5.5, 7.0]) * h ** 2
    return np.interp(dlA, knots, np.array([0, 0.97, 1, 4, 7.5]) * 4 * np.pi ** 2)


def make_run(run_dir: Path, n_load: int = 50, segments: int = 60, h: float = 0.02,
             alpha: float | str = 400.0, beta: float | str = 40.0) -> Path:
    """Write a synthetic run (2 * n_load steps, load then unload) to run_dir and return it."""
    run_dir.mkdir(parents=True, exist_ok=True)
    feed = 8 * h ** 2
    dlA = np.concatenate([np.linspace(feed / n_load, feed, n_load), np.linspace(feed, 0, n_load + 1)[1:]])
    loading = np.arange(2 * n_load) < n_load
    FBmax = 7.5 * 4 * np.pi ** 2
    x = np.linspace(0, 1, segments + 1)
    rows, shapes = [], {k: [] for k in ("x", "y", "contact_x", "normal_force", "wall", "slipping", "theta_B",
                                        "B_slipping")}
    dlB_now = 0.0
    for i, (a, up) in enumerate(zip(dlA, loading)):
        FA = _force(a, h) * (1.0 if up else 0.8)
        B_slip = bool(up and FA >= FBmax - 1e-9 and i > 0 and a > dlA[i - 1])
        if B_slip:
            dlB_now += a - dlA[i - 1]
        yB, theta_B = 0.06 * h * np.sin(np.pi * a / feed), 0.4 * h * np.sin(np.pi * a / feed)
        y = _shape(x, a, h) + yB * x ** 2 * (3 - 2 * x) + theta_B * (x ** 3 - x ** 2)
        wall = np.where(np.abs(_shape(x, a, h) - h) < 1e-12, 1, 0).astype(np.int8)
        y = np.where(wall == 1, h, y)
        n_contact = int(wall.sum())
        if n_contact == 0:
            pattern = "none"
        elif n_contact == 1:
            pattern = "rolling_point" if a < 4 * h ** 2 else "rolling_sliding_point"
        else:
            pattern = "rolling_line" if a < 7 * h ** 2 and up else "sliding_line"
        sliding = pattern in ("rolling_sliding_point", "sliding_line")
        normal = np.zeros_like(x)
        contact_nodes = np.flatnonzero(wall)
        if n_contact:
            normal[contact_nodes[[0, -1]]] = 0.1 * FA
        regions = ""
        if n_contact:
            regions = (f"upper:{x[contact_nodes[0]]:.6g}:{x[contact_nodes[-1]]:.6g}:{normal.sum():.6g}:"
                       f"{'sliding' if sliding else 'rolling'}")
        friction = 0.05 * FA if n_contact else 0.0
        FB = FA - friction if up else FA + friction
        kappa_A = 2 * np.pi ** 2 * min(np.sqrt(a / (np.pi ** 2 * h ** 2 / 4)), 1.0) * h
        rows.append(dict(step=i + 1, dlA=a, dlB=dlB_now, FA=FA, PA=FA + kappa_A ** 2 / 2, FB=FB, PB=FB,
                         pattern=pattern, B_state="slipping" if B_slip else "stuck",
                         max_penetration=1e-6 * n_contact, residual=1e-9, iterations=40 + n_contact,
                         max_strain=h * 10, energy=0.5 * FA * a, wall_work=friction * a,
                         n_regions=int(n_contact > 0), regions=regions, min_eigenvalue=1.0))
        for key, value in (("x", x), ("y", y), ("contact_x", x), ("normal_force", normal), ("wall", wall),
                           ("slipping", (wall != 0) & sliding), ("theta_B", theta_B), ("B_slipping", B_slip)):
            shapes[key].append(value)
    with open(run_dir / "history.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    np.savez(run_dir / "shapes.npz", **{k: np.array(v) for k, v in shapes.items()})
    transitions = [dict(step=rows[i]["step"], dlA=rows[i]["dlA"], FA=rows[i]["FA"],
                        **{"from": rows[i - 1]["pattern"], "to": rows[i]["pattern"]})
                   for i in range(1, len(rows)) if rows[i]["pattern"] != rows[i - 1]["pattern"]]
    scene = dict(h=h, alpha=alpha, beta=beta, F1=FBmax / 0.6, mu_B=0.3, mu1=0.2, FBmax=FBmax,
                 segments=segments)
    (run_dir / "summary.json").write_text(json.dumps(dict(scene=scene, transitions=transitions)))
    write_marker(run_dir, "run", ["history.csv", "shapes.npz", "summary.json"])
    return run_dir


def count_frames(path: Path) -> int:
    """Frames in a GIF (Pillow) or MP4 (ffmpeg), as read back by imageio."""
    if path.suffix == ".gif":
        return iio.improps(path, index=None).shape[0]
    with imageio_v2.get_reader(path, format="FFMPEG") as reader:
        return reader.count_frames()


def test_load_run_reads_columns_by_name_and_infinite_scene_values(tmp_path):
    data = load_run(make_run(tmp_path / "run", n_load=5, alpha="inf", beta="inf"))
    assert data.n_steps == 10
    assert data.history["step"].dtype.kind == "i"
    assert data.history["pattern"][0] == "none"
    assert data.history["min_eigenvalue"].dtype.kind == "f"
    assert data.scene["alpha"] == np.inf and data.scene["segments"] == 60
    assert data.shapes["x"].shape == (10, 61)
    assert data.step_index(int(data.transitions[0]["step"])) >= 1


def test_direction_runs_split_loading_from_unloading():
    runs = direction_runs(np.array([0, 1, 2, 2, 1, 0, 1.0]))
    assert [(r.start, r.stop, up) for r, up in runs] == [(0, 4, True), (3, 6, False), (5, 7, True)]


@pytest.mark.parametrize("h", [0.001, 0.005, 0.02, 0.1])
def test_exaggeration_fills_a_fixed_share_of_the_panel(h):
    k = exaggeration(h, x_range=1.2, box_aspect=0.2)
    fill = 2 * h * k / (1.2 * 0.2)
    assert FILL / 1.5 <= fill <= FILL


def test_frame_indices_are_exact_and_cover_the_run():
    shown = animation.frame_indices(100, 7)
    assert len(shown) == 7 and shown[0] == 0 and shown[-1] == 99 and np.all(np.diff(shown) > 0)
    assert len(animation.frame_indices(5, 12)) == 12
    assert len(animation.frame_indices(1000, None)) == animation.MAX_DEFAULT_FRAMES


def test_plot_curves_writes_a_png(tmp_path):
    run = make_run(tmp_path / "run")
    path = plot_curves(run)
    assert path == run / "curves.png"
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    assert iio.imread(path).shape[0] > 300
    assert not [p for p in run.iterdir() if p.name.startswith(".") and p.name != MARKER]   # no temporary left


def test_animation_frame_counts_match_request(tmp_path):
    run = make_run(tmp_path / "run")
    paths = render_animation(run, frames=7, fps=5, progress=False)
    assert paths == [run / "animation.gif", run / "animation.mp4"]
    for path in paths:
        assert count_frames(path) == 7, path.name
    assert iio.immeta(paths[0], index=0)["duration"] == 200   # ms, fps = 5
    with imageio_v2.get_reader(paths[1], format="FFMPEG") as reader:
        height, width = reader.get_data(0).shape[:2]
        assert reader.get_meta_data()["fps"] == 5
    assert (width, height) == animation.SIZE_PX and width % 2 == 0 and height % 2 == 0


def test_more_frames_than_steps_keeps_every_frame(tmp_path):
    """Repeated steps give identical pictures; the GIF must still hold every frame.
    Also a rigid clamp (alpha = beta = inf: no springs drawn)."""
    run = make_run(tmp_path / "run", n_load=2, alpha="inf", beta="inf")
    for path in render_animation(run, frames=12, fps=10, progress=False):
        assert count_frames(path) == 12, path.name


def test_gif_of_60_frames_is_under_2_MB(tmp_path):
    run = make_run(tmp_path / "run")
    gif, = render_animation(run, frames=60, mp4=False, progress=False)
    size = gif.stat().st_size
    print(f"\n60-frame GIF: {size / 1e6:.2f} MB")
    assert size < 2e6


@pytest.mark.slow
def test_100_frames_render_one_picture_per_step(tmp_path):
    """frames=100 on a run of 100 steps: the GIF and the MP4 each hold 100 full-size frames, and each
    frame shows its own step (Delta_lA differs at every step, so no two consecutive frames are alike)."""
    run = make_run(tmp_path / "run")            # 50 steps loading, 50 unloading
    gif, mp4 = render_animation(run, frames=100, progress=False)
    width, height = animation.SIZE_PX
    pictures = iio.imread(gif, index=None)
    assert pictures.shape[:3] == (100, height, width)
    same = [k for k in range(1, 100) if np.array_equal(pictures[k - 1], pictures[k])]
    assert not same, f"GIF frames identical to the one before: {same}"
    with imageio_v2.get_reader(mp4, format="FFMPEG") as reader:
        assert reader.count_frames() == 100
        assert reader.get_data(99).shape[:2] == (height, width)


def test_interrupted_render_leaves_no_partial_file(tmp_path, monkeypatch):
    run = make_run(tmp_path / "run")
    (run / "animation.mp4").write_bytes(b"previous render")
    write_marker(run, "run", [*read_marker(run)["files"], "animation.mp4"])   # rodsim's own, an earlier render
    original = animation.AnimationFigure.render

    def failing_render(self, i, frame, n_frames):
        if frame == 3:
            raise KeyboardInterrupt("interrupted at frame 3")
        return original(self, i, frame, n_frames)

    monkeypatch.setattr(animation.AnimationFigure, "render", failing_render)
    with pytest.raises(KeyboardInterrupt):
        render_animation(run, frames=10, progress=False)
    assert not (run / "animation.gif").exists()
    assert (run / "animation.mp4").read_bytes() == b"previous render"
    assert not [p for p in run.iterdir() if p.name.startswith(".") and p.name != MARKER]


# --- the curves figure: title, readable pattern names, the Delta_lB panel only when B moves, SI units --
def _texts(fig):
    return [t.get_text() for ax in fig.axes for t in ax.texts if t.get_text()]   # arrows have no text


def test_curves_figure_is_titled_and_names_the_patterns(tmp_path):
    from rodsim.render.curves import PATTERN_NAMES, curves_figure

    data = dataclasses.replace(load_run(make_run(tmp_path / "run")), name="protrusion")
    fig = curves_figure(data)
    assert fig.get_suptitle() == "protrusion"
    assert len(fig.axes) == 2                      # B slips in this run: the Delta_lB panel is shown
    labels = set(_texts(fig))
    assert labels and labels <= set(PATTERN_NAMES.values())
    assert "rolling+sliding point" in labels and "rolling_sliding_point" not in labels


def test_the_delta_lB_panel_is_left_out_when_B_never_moves(tmp_path):
    from rodsim.render.curves import curves_figure

    data = load_run(make_run(tmp_path / "run"))
    still = dataclasses.replace(data, history={**data.history, "dlB": np.zeros(data.n_steps)})
    fig = curves_figure(still)
    assert len(fig.axes) == 1 and fig.axes[0].get_ylabel().startswith("force")


def test_curves_are_plotted_in_SI_units_when_the_run_has_them(tmp_path):
    from rodsim.render.curves import curves_figure

    data = load_run(make_run(tmp_path / "run"))
    L, force = 0.3, 2.5                               # m, N (EI/L^2)
    h = data.history
    si = {f"{k} [m]": h[k] * L for k in ("dlA", "dlB")} | {f"{k} [N]": h[k] * force for k in ("FA", "FB", "PA")}
    physical = dataclasses.replace(data, history={**h, **si},
                                   scene={**data.scene, "physical": {"FBmax [N]": data.FBmax * force}})
    ax_force, ax_shift = curves_figure(physical).axes
    assert ax_force.get_xlabel().endswith("[m]") and ax_force.get_ylabel() == "force  [N]"
    assert ax_shift.get_ylabel().endswith("[m]")
    plotted = np.concatenate([line.get_ydata() for line in ax_force.lines if len(line.get_ydata()) > 2])
    assert np.max(plotted) == pytest.approx(np.max(si["PA [N]"]))
    assert any(np.allclose(line.get_ydata(), data.FBmax * force) for line in ax_force.lines
               if len(line.get_ydata()) == 2)      # the F_Bmax line, in N


def test_a_run_written_from_memory_plots_as_it_reads_back(tmp_path):
    """Result.write draws curves.png from the result in memory; drawn from the run directory it reads
    back (as rodsim.render does for a saved run), the picture is the same, byte for byte."""
    import rodsim
    from tests.helpers import scene

    result = rodsim.simulate(scene(**{"loading.steps": 15, "loading.feed": 0.008, "clamp.preload": 30.0}))
    out = dataclasses.replace(result, name="written").write(tmp_path / "run")
    assert (out / "curves.png").read_bytes() == plot_curves(out, tmp_path / "again.png").read_bytes()
