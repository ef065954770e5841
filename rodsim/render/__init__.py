"""Rendering of saved runs: force-feed curves (PNG) and animations (GIF, MP4).

Reads a run directory written by the simulator (``history.csv``, ``shapes.npz``,
``summary.json``) and never runs the simulator itself.
"""
from .animation import render_animation
from .curves import plot_curves
from .rundata import RunData, load_run

__all__ = ["RunData", "load_run", "plot_curves", "render_animation"]
