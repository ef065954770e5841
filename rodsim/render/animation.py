"""Animate a saved run: rod in the channel above, force-feed curves below, one frame per sampled step.

Reads the run directory only (never re-runs the simulator). Frames are drawn by moving artists on
a single Agg figure and blitting them over a cached background, so hundreds of frames take seconds.
Units: lengths in L, forces in EI/L^2 (the curves and the caption in m and N when the scenario has
``[units]``; the rod panel stays in L).
"""
from __future__ import annotations

import contextlib
import os
import sys
from pathlib import Path

import imageio.v2 as imageio_v2
import imageio.v3 as iio
import numpy as np
from matplotlib import rc_context
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from PIL import Image
from tqdm import tqdm

from ..outdir import OutputError, claim_run_files
from . import style
from .atomic import atomic_path
from .curves import Curves, draw_curves, pattern_name
from .rodpanel import RodPanel
from .rundata import RunData, load_run

MAX_DEFAULT_FRAMES = 300   # frames=None renders every step, but at most this many
MAX_FRAMES = 10_000        # frames asked for at most (8 minutes at 20 fps)
MIN_FPS, MAX_FPS = 0.01, 100.0   # a GIF stores frame durations in 1/100 s, as 16 bits: 0.01 s to 655 s
SIZE_PX = (800, 480)       # frame width, height; multiples of 16 so ffmpeg never resizes
DPI = 100
ROD_BOX = (0.075, 0.535, 0.905, 0.36)      # figure fractions: left, bottom, width, height
FORCE_BOX = (0.075, 0.095, 0.40, 0.33)
SHIFT_BOX = (0.58, 0.095, 0.40, 0.33)
FORCE_BOX_ALONE = (0.075, 0.095, 0.905, 0.33)   # when B never moves: no Delta_lB panel
WHITE_BLENDS = (1.0, 0.75, 0.5, 0.25)      # GIF palette: each colour mixed with white


def frame_indices(n_steps: int, frames: int | None) -> np.ndarray:
    """Indices of the steps shown: ``frames`` of them spread evenly over 0..n_steps-1.

    frames=None shows every step, or MAX_DEFAULT_FRAMES evenly spread if there are more. Asking
    for more frames than steps repeats steps (the output still has exactly ``frames`` frames).
    """
    if frames is None:
        frames = min(n_steps, MAX_DEFAULT_FRAMES)
    if not 1 <= frames <= MAX_FRAMES:
        raise ValueError(f"frames must be in 1..{MAX_FRAMES}, got {frames}")
    return np.rint(np.linspace(0, n_steps - 1, frames)).astype(int)


def gif_palette() -> Image.Image:
    """A fixed 'P' palette image: greys plus the style colours and their blends with white.

    Mapping every frame to one flat palette (no dithering) keeps the GIF small and lets
    consecutive frames share a colour table.
    """
    colours = {tuple(int(round(255 * g)) for g in (v, v, v)) for v in np.linspace(0, 1, 17)}
    for c in style.ALL:
        rgb = np.array(to_rgb(c))
        for w in WHITE_BLENDS:
            colours.add(tuple(int(round(255 * v)) for v in w * rgb + (1 - w)))
    flat = [v for c in sorted(colours) for v in c]
    palette = Image.new("P", (1, 1))
    palette.putpalette(flat)
    return palette


class AnimationFigure:
    """One figure whose artists are moved to a load step by ``render``."""

    def __init__(self, data: RunData):
        self.data = data
        self.fig = Figure(figsize=(SIZE_PX[0] / DPI, SIZE_PX[1] / DPI), dpi=DPI)
        self.canvas = FigureCanvasAgg(self.fig)
        with _small_fonts():
            self.rod = RodPanel(self.fig.add_axes(ROD_BOX), data)
            b_moves = Curves.of(data).b_moves
            ax_force = self.fig.add_axes(FORCE_BOX if b_moves else FORCE_BOX_ALONE)
            ax_shift = self.fig.add_axes(SHIFT_BOX) if b_moves else None
            self.curves = draw_curves(ax_force, ax_shift, data, label_transitions=False)
            point = dict(marker="o", ms=6, color=style.CURRENT, mec="white", mew=1.0, zorder=6)
            self.points = [(ax.plot([], [], **point)[0], y) for ax, y in
                           ((ax_force, self.curves.FA), (ax_shift, self.curves.dlB)) if ax is not None]
            self.info = self.fig.text(0.075, 0.975, "", ha="left", va="top", fontsize=9)
            self.counter = self.fig.text(0.995, 0.005, "", ha="right", va="bottom", fontsize=6,
                                         color=style.MUTED)
        self.artists = [*self.rod.artists, *(p for p, _ in self.points), self.info, self.counter]
        for artist in self.artists:
            artist.set_animated(True)
        self.canvas.draw()
        self.background = self.canvas.copy_from_bbox(self.fig.bbox)

    def render(self, i: int, frame: int, n_frames: int) -> np.ndarray:
        """RGB image (height, width, 3) uint8 of load step i, as frame ``frame`` of ``n_frames``.

        The frame counter makes every frame differ from the previous one, so GIF writers that
        merge identical consecutive frames (Pillow does, unconditionally) keep them all.
        """
        h, c = self.data.history, self.curves
        self.rod.update(i)
        for point, y in self.points:
            point.set_data([c.dlA[i]], [y[i]])
        self.info.set_text(
            f"step {h['step'][i]} / {h['step'][-1]}    "
            rf"$\Delta l_A$ = {c.dlA[i]:.4g} {c.length_unit}    $F_A$ = {c.FA[i]:.4g} {c.force_unit}    "
            f"pattern: {pattern_name(h['pattern'][i])}    B: {h['B_state'][i]}"
            rf" ($\Delta l_B$ = {c.dlB[i]:.3g} {c.length_unit})")
        self.counter.set_text(f"frame {frame + 1}/{n_frames}")
        self.canvas.restore_region(self.background)
        for artist in self.artists:
            self.fig.draw_artist(artist)
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()


def _small_fonts():
    """Font sizes for an 800 x 480 px frame."""
    return rc_context({"font.size": 8, "axes.labelsize": 8, "xtick.labelsize": 7,
                       "ytick.labelsize": 7, "axes.labelpad": 2})


def render_animation(run_dir: str | os.PathLike, frames: int | None = None, fps: float = 20,
                     gif: bool = True, mp4: bool = True, progress: bool = True) -> list[Path]:
    """Render the run saved in ``run_dir`` to ``animation.gif`` and/or ``animation.mp4`` there.

    frames: number of frames (steps sampled evenly, see ``frame_indices``); fps: frames per
    second, from MIN_FPS to MAX_FPS; frames at most MAX_FRAMES. ``run_dir`` must be a run directory rodsim wrote, and an
    existing animation file is replaced only if rodsim wrote it (rodsim.outdir.claim_run_files).
    Each file is written to a temporary file and renamed when complete, so an interrupted render
    leaves neither a partial file nor a stray temporary. Returns the paths written.
    """
    if not MIN_FPS <= fps <= MAX_FPS:
        raise ValueError(f"fps must be a number from {MIN_FPS:g} to {MAX_FPS:g}, got {fps!r}")
    run_dir = Path(run_dir)
    targets = [run_dir / name for name, wanted in (("animation.gif", gif), ("animation.mp4", mp4)) if wanted]
    if not targets:
        return []
    claim_run_files(run_dir, [t.name for t in targets])
    try:
        data = load_run(run_dir)
    except (OSError, ValueError, KeyError) as exc:
        raise OutputError(run_dir, f"cannot be read as a run ({exc})") from None
    steps = frame_indices(data.n_steps, frames)
    figure = AnimationFigure(data)
    palette = gif_palette()
    with contextlib.ExitStack() as stack:
        tmp = {t.suffix: stack.enter_context(atomic_path(t)) for t in targets}
        gif_writer = stack.enter_context(iio.imopen(tmp[".gif"], "w", plugin="pillow")) if gif else None
        mp4_writer = stack.enter_context(imageio_v2.get_writer(
            tmp[".mp4"], format="FFMPEG", fps=fps, codec="libx264", pixelformat="yuv420p",
            macro_block_size=2, ffmpeg_log_level="error")) if mp4 else None
        for k, i in enumerate(tqdm(steps, desc="animation", unit="frame", file=sys.stderr,
                                   disable=not progress)):
            rgb = figure.render(int(i), k, len(steps))
            if mp4_writer is not None:
                mp4_writer.append_data(rgb)
            if gif_writer is not None:
                indexed = Image.fromarray(rgb).quantize(palette=palette, dither=Image.Dither.NONE)
                gif_writer.write(np.asarray(indexed), mode="P", is_batch=False,
                                 palette=palette.getpalette(), duration=1000.0 / fps, loop=0,
                                 optimize=True)
    return targets
