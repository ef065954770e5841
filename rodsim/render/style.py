"""Flat colours shared by the curves and the animation (few, so GIF palettes stay small)."""
from __future__ import annotations

LOADING = "#1f5fae"     # curves while Delta_lA grows
UNLOADING = "#e07b16"   # curves while Delta_lA shrinks
ROLLING = "#2e9e44"     # contact node that sticks (rolling contact)
SLIDING = "#d62728"     # contact node that slips, and the clamp B when it slips
ROD = "#1a1a1a"
WALL = "#5a5a5a"
WALL_FILL = "#e2e2e2"
CLAMP = "#7a7a7a"
SPRING = "#3d3d3d"
MUTED = "#8c8c8c"       # F_Bmax line, transition markers, frame counter
CURRENT = "#000000"     # the moving point on the curves

#: every colour above; the GIF palette is built from these and their blends with white
ALL = (LOADING, UNLOADING, ROLLING, SLIDING, ROD, WALL, WALL_FILL, CLAMP, SPRING, MUTED, CURRENT)
