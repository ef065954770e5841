"""The result record shared by the elastica and the small-deformation theory.

Units (nondimensional, EI = 1, L = 1 = distance A to B): lengths by L, forces by EI/L^2,
curvatures by 1/L, energies by EI/L. Compression is positive.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Contact-pattern labels (model.md), plus the label of states the theory does not compute.
PATTERNS = ("none", "rolling_point", "rolling_sliding_point", "rolling_line", "sliding_line", "multiple")
NOT_COMPUTED = "not_computed"


@dataclass(frozen=True)
class TheoryCurve:
    """F_A(Delta_lA) and the state along a quasi-static load path; every array has shape (n,).

    Fields
    ------
    dlA, dlB : fed length at A and protruded length at B (l = 1 + dlA - dlB inside the channel).
    FA : thrust at A, F_A = P_A - kappa_A^2 / 2 = dW/d(dlA) (EI/L^2, compression positive).
    PA : internal axial (horizontal) compressive force just inside A.
    kappaA : curvature just inside A (1/L; positive = bending toward +y).
    FB, PB : thrust-like force at B, F_B = P_B - kappa_B^2/2, and the axial compression P_B
        (tangential component at B; horizontal for the rigid clamp).
    energy : stored elastic energy (bending + clamp springs), EI/L.
    pattern : contact-pattern label per step (see PATTERNS; NOT_COMPUTED beyond the theory's range).
    contact_x : shape (n, 2); x of the contact point ([x_c, nan]) or of the flat segment's ends
        ([x_1, x_2]); nan when absent.
    contact_N : shape (n, 2); normal forces at those points (>= 0; wall pushes the rod back).
    friction : friction force f = P_left - P_right at the point contact (0 if frictionless).
    residual : max-norm of the shooting residual (0 for closed forms).
    penetration : max over the rod of |y| - h (<= 0 up to round-off for an admissible state).
    slip : cumulative slip of the material at the wall contact along the wall, + toward B (L):
        the sum of the increments of u = x_c - S_c (S_c = s_c - dlA, the material label at the
        contact), constant while rolling and without contact; 0 for frictionless walls.
    B_state : "stuck" or "slipping" per step (slipping: F_B = +-F_Bmax, dlB changes).
    transitions : list of dicts with keys dlA, FA, from, to, event (located exactly, not at a step;
        the event 'not_found' marks where a computed range stops without a located end).
    """

    dlA: np.ndarray
    dlB: np.ndarray
    FA: np.ndarray
    PA: np.ndarray
    kappaA: np.ndarray
    FB: np.ndarray
    PB: np.ndarray
    energy: np.ndarray
    pattern: np.ndarray
    contact_x: np.ndarray
    contact_N: np.ndarray
    friction: np.ndarray
    residual: np.ndarray
    penetration: np.ndarray
    slip: np.ndarray
    B_state: np.ndarray
    transitions: list = field(default_factory=list)

    def transition(self, event: str) -> dict:
        """The first transition with the given event name (KeyError if none)."""
        for t in self.transitions:
            if t["event"] == event:
                return t
        raise KeyError(event)


def empty_rows(n: int) -> dict:
    """Per-step arrays of a TheoryCurve, filled with nan / NOT_COMPUTED, to be filled in."""
    nan = np.full(n, np.nan)
    return dict(
        dlB=np.zeros(n), FA=nan.copy(), PA=nan.copy(), kappaA=nan.copy(), FB=nan.copy(),
        PB=nan.copy(), energy=nan.copy(), pattern=np.full(n, NOT_COMPUTED, dtype=object),
        contact_x=np.full((n, 2), np.nan), contact_N=np.full((n, 2), np.nan),
        friction=np.zeros(n), residual=nan.copy(), penetration=nan.copy(), slip=np.zeros(n),
        B_state=np.full(n, "stuck", dtype=object),
    )


def clamp_weights(alpha: float, beta: float) -> tuple[float, float]:
    """Weights (t_a, t_b) = (alpha/(1+alpha), beta/(1+beta)) in [0, 1]; 1 is the rigid limit.

    A spring condition Q + alpha*y = 0 is used as (1-t_a) Q + t_a y = 0 (finite for alpha = inf).
    """
    for name, v in (("alpha", alpha), ("beta", beta)):
        if not v >= 0:
            raise ValueError(f"{name} must be >= 0 (inf for a rigid clamp), got {v}")
    ta = 1.0 if np.isinf(alpha) else alpha / (1.0 + alpha)
    tb = 1.0 if np.isinf(beta) else beta / (1.0 + beta)
    return ta, tb


def transition(dlA: float, FA: float, frm: str, to: str, event: str) -> dict:
    return {"dlA": float(dlA), "FA": float(FA), "from": frm, "to": to, "event": event}
