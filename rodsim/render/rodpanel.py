"""The rod in its channel, drawn with a vertical exaggeration and updated in place per step.

Lengths in L. The clearance 2h is small against L, so y is stretched by a factor k chosen from h
(``exaggeration``) through the axes' aspect ratio: the data stay in true units, ticks show true y.
"""
from __future__ import annotations

import math

import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Polygon, Rectangle

from . import style
from .rundata import RunData

FILL = 0.6                 # fraction of the panel height the clearance 2h should fill at most
NICE_MANTISSAS = (1, 1.5, 2, 2.5, 3, 4, 5, 6, 8)
PAD_LENGTH = 0.05          # [L] clamp pads, along x from x = 1
PAD_GAP = 0.08             # [h] between the rod's centreline and a pad
PAD_THICKNESS = 0.3        # [h]
SPRING_GROUND = 1.5        # [h] y of the transverse spring's anchor, above the channel
SPRING_WIDTH = 0.007       # [L] zigzag half-width of the transverse spring
SPRING_TEETH = 7
COIL_RADIUS = 0.016        # [L] rotational-spring spiral, radius in x (isotropic on screen)
COIL_TURNS = 2.25
FEED_LENGTH = 0.035        # [L] the feed sleeve at A, along x from x = 0
X_LEFT = -0.06             # [L] left edge of the panel
X_RIGHT_MARGIN = 0.035     # [L] space right of the clamp pads / protruding rod


def exaggeration(h: float, x_range: float, box_aspect: float, fill: float = FILL) -> float:
    """Vertical exaggeration k, a round number, so that 2h fills about ``fill`` of the panel.

    x_range [L] is the panel's x extent, box_aspect its height / width on screen; at aspect k the
    panel shows a y extent of x_range * box_aspect / k, so the ideal k is
    fill * x_range * box_aspect / (2h), rounded down to a 1-1.5-2-2.5-3-4-5-6-8 mantissa.
    """
    target = fill * x_range * box_aspect / (2.0 * h)
    decade = 10.0 ** math.floor(math.log10(target))
    mantissa = max(m for m in NICE_MANTISSAS if m * decade <= target * (1 + 1e-9))
    return mantissa * decade


def _rotate(dx, dy, theta: float) -> tuple[np.ndarray, np.ndarray]:
    c, s = math.cos(theta), math.sin(theta)
    dx, dy = np.asarray(dx, float), np.asarray(dy, float)
    return c * dx - s * dy, s * dx + c * dy


class RodPanel:
    """Walls, feed hole A, rod, contact nodes and the spring-mounted clamp B on one axes.

    ``update(i)`` moves the artists to load step i and returns them (for blitting); the static
    parts are drawn once at construction.
    """

    def __init__(self, ax: Axes, data: RunData):
        self.ax, self.data = ax, data
        h = self.h = data.h
        scene = data.scene
        dlB_max = max(float(np.max(data.history["dlB"])), 0.0)
        x_right = min(1.0 + PAD_LENGTH + dlB_max + X_RIGHT_MARGIN, 1.3)
        fig_w, fig_h = ax.figure.get_size_inches()
        box = ax.get_position()
        aspect = (box.height * fig_h) / (box.width * fig_w)
        x_range = x_right - X_LEFT
        self.k = exaggeration(h, x_range, aspect)
        y_top = x_range * aspect / (2.0 * self.k)
        ax.set_xlim(X_LEFT, x_right)
        ax.set_ylim(-y_top, y_top)
        ax.set_aspect(self.k, adjustable="box")
        scale = "true scale" if self.k == 1 else f"\u00d7 {self.k:g}"
        ax.set_ylabel(f"y  [L]  ({scale})")
        ax.set_xlabel("x  [L]", labelpad=1)
        ax.set_yticks([-h, 0.0, h], [f"{-h:.3g}", "0", f"{h:.3g}"])
        self._draw_static(y_top)

        self.rod, = ax.plot([], [], color=style.ROD, lw=1.8, solid_capstyle="butt", zorder=3)
        self.stub, = ax.plot([], [], color=style.ROD, lw=1.8, solid_capstyle="butt", zorder=3)
        marker = dict(ls="none", marker="o", ms=4.2, mec="white", mew=0.5, zorder=5)
        self.rolling, = ax.plot([], [], color=style.ROLLING, label="rolling", **marker)
        self.sliding, = ax.plot([], [], color=style.SLIDING, label="sliding", **marker)
        ax.legend(handles=[self.rolling, self.sliding], loc="lower left", fontsize="x-small",
                  frameon=False, ncol=2, handletextpad=0.2, borderaxespad=0.2)
        self.pads = [Polygon(np.zeros((4, 2)), closed=True, ec="none", zorder=4) for _ in range(2)]
        for pad in self.pads:
            ax.add_patch(pad)
        self.spring = ax.plot([], [], color=style.SPRING, lw=0.9, zorder=2)[0] \
            if np.isfinite(scene.get("alpha", np.inf)) else None
        self.coil = ax.plot([], [], color=style.SPRING, lw=0.9, zorder=2)[0] \
            if np.isfinite(scene.get("beta", np.inf)) else None
        self.slip_mark = ax.text(0, 0, "B slips \u2192", color=style.SLIDING, fontsize=7.5,
                                 fontweight="bold", ha="right", va="bottom", zorder=6)

    @property
    def artists(self) -> list:
        """Artists changed by ``update``."""
        moving = [self.rod, self.stub, self.rolling, self.sliding, *self.pads, self.slip_mark]
        return moving + [a for a in (self.spring, self.coil) if a is not None]

    def _draw_static(self, y_top: float) -> None:
        ax, h = self.ax, self.h
        for sign in (1, -1):
            ax.add_patch(Rectangle((0, sign * h), 1, sign * (y_top - h), fc=style.WALL_FILL,
                                   ec="none", zorder=0))
            ax.plot([0, 1], [sign * h, sign * h], color=style.WALL, lw=1.4, zorder=1)
            ax.add_patch(Rectangle((-FEED_LENGTH, sign * PAD_GAP * h), FEED_LENGTH,
                                   sign * 2 * PAD_THICKNESS * h, fc=style.CLAMP, ec="none", zorder=4))
        ax.plot([X_LEFT, 0], [0, 0], color=style.ROD, lw=1.8, solid_capstyle="butt", zorder=3)
        ax.text(-FEED_LENGTH / 2, -(PAD_GAP + 2 * PAD_THICKNESS + 0.1) * h, "A", ha="center",
                va="top", fontsize=8)
        ax.text(1 + PAD_LENGTH / 2, -y_top * 0.97, "B", ha="center", va="bottom", fontsize=8)
        if np.isfinite(self.data.scene.get("alpha", np.inf)):
            xc, yg = 1 + PAD_LENGTH / 2, SPRING_GROUND * h
            ax.plot([xc - 0.6 * PAD_LENGTH, xc + 0.6 * PAD_LENGTH], [yg, yg], color=style.SPRING, lw=1.2)
            ticks = np.linspace(xc - 0.55 * PAD_LENGTH, xc + 0.45 * PAD_LENGTH, 6)
            for t in ticks:
                ax.plot([t, t + 0.008], [yg, yg + 0.12 * h], color=style.SPRING, lw=0.7)

    def update(self, i: int) -> list:
        """Move the artists to load step i; return the artists changed."""
        s, h = self.data.shapes, self.h
        x, y = s["x"][i], s["y"][i]
        self.rod.set_data(x, y)
        contact = s["normal_force"][i] > 0        # (a dip between two contacts carries a negative correction)
        slip = contact & s["slipping"][i]
        xc, yc = s["contact_x"][i], s["wall"][i] * h   # where the contact forces act: on the wall
        self.rolling.set_data(xc[contact & ~slip], yc[contact & ~slip])
        self.sliding.set_data(xc[slip], yc[slip])

        xB, yB, theta = x[-1], y[-1], float(s["theta_B"][i])
        stub_length = PAD_LENGTH + max(float(self.data.history["dlB"][i]), 0.0)
        self.stub.set_data(xB + np.array([0, stub_length * math.cos(theta)]),
                           yB + np.array([0, stub_length * math.sin(theta)]))
        slipping = bool(s["B_slipping"][i])
        inner, outer = PAD_GAP * h, (PAD_GAP + PAD_THICKNESS) * h
        for pad, sign in zip(self.pads, (1, -1)):
            dx, dy = _rotate([0, PAD_LENGTH, PAD_LENGTH, 0], sign * np.array([inner, inner, outer, outer]), theta)
            pad.set_xy(np.column_stack([xB + dx, yB + dy]))
            pad.set_facecolor(style.SLIDING if slipping else style.CLAMP)
        self.slip_mark.set_visible(slipping)
        self.slip_mark.set_position((xB - 0.01, yB + outer))
        if self.spring is not None:
            self.spring.set_data(*self._spring(xB, yB, theta, outer))
        if self.coil is not None:
            self.coil.set_data(*self._coil(xB, yB, theta, outer))
        return self.artists

    def _spring(self, xB, yB, theta, outer):
        """Zigzag from the top of the upper pad to the anchor above the channel."""
        dx, dy = _rotate(PAD_LENGTH / 2, outer, theta)
        x0, y0, y1 = xB + dx, yB + dy, SPRING_GROUND * self.h
        t = np.linspace(0, 1, 2 * SPRING_TEETH + 3)
        wiggle = np.zeros_like(t)
        wiggle[2:-2] = SPRING_WIDTH * np.where(np.arange(len(t) - 4) % 2, 1, -1)
        return x0 + wiggle, y0 + (y1 - y0) * t

    def _coil(self, xB, yB, theta, outer):
        """Spiral under the lower pad, wound by theta_B; round on screen (y radius scaled by 1/k)."""
        ry = COIL_RADIUS / self.k
        dx, dy = _rotate(PAD_LENGTH / 2, -outer - 1.15 * ry, theta)
        xc, yc = xB + dx, yB + dy
        screen_angle = math.atan2(self.k * math.sin(theta), math.cos(theta))
        t = np.linspace(0, 1, 90)
        radius = COIL_RADIUS * (0.15 + 0.85 * t)
        phi = math.pi / 2 + screen_angle - 2 * math.pi * COIL_TURNS * (1 - t)
        return xc + radius * np.cos(phi), yc + radius * np.sin(phi) / self.k
