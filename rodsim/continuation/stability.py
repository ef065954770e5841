"""Stability of an equilibrium on a branch: the Morse index of the constrained stiffness.

At fixed feed an equilibrium is stable when the Hessian of the Lagrangian restricted to the
constraint tangent space, ``Z^T H Z`` (Z an orthonormal basis of ker J), is positive definite; the
number of its negative eigenvalues is the Morse index (the count of independent directions that
lower the energy). It changes by one where an eigenvalue crosses zero: at a fold of the branch or at
a bifurcation (continuation.events tells them apart by the tangent). Counted here densely from the
eigenvalues; the O(n) alternative is the inertia of a banded LDL^T of the KKT matrix
``[[H, J^T], [J, 0]]``, whose negative count is the Morse index + k (Haynsworth / Sylvester).

A flat (line contact) is not decided by this count: in the continuum it is neutral at second order
and unstable at fourth (the peel), and the mesh pins it with a barrier that vanishes under
refinement (model.md); :func:`decide` therefore never reports a line contact as stable.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .model import RodModel

LINE_RULE = "line_contact_rule"   # decided_by of a flat: unstable (model.md), the peel not measured
ZERO_EIG = 1e-9   # an eigenvalue of Z^T H Z below -ZERO_EIG * (1/ds) counts as negative (H ~ 1/ds)


@dataclass(frozen=True)
class Spectrum:
    """Eigenvalues (ascending, EI/L^3 ds units of Z^T H Z) and eigenvectors (angles, dof x m) of the
    constrained stiffness, and its Morse index."""
    values: np.ndarray
    modes: np.ndarray
    morse_index: int


def spectrum(model: RodModel, z, l, count: int = 4) -> Spectrum:
    """The ``count`` lowest eigenpairs of Z^T H Z at (z, l) and the Morse index (all eigenvalues)."""
    H = model.hessian(z, l)
    Z = scipy.linalg.null_space(model.constraint_jacobian(z, l))
    Hz = Z.T @ H @ Z
    values, vecs = scipy.linalg.eigh(0.5 * (Hz + Hz.T))
    scale = model.n / l
    index = int(np.sum(values < -ZERO_EIG * scale))
    return Spectrum(values[:count], Z @ vecs[:, :count], index)


def decide(pattern: str, morse_index: int) -> tuple[bool, str]:
    """(stable, what decided it): a line contact is not stable whatever the count (module
    docstring; the peel test that would measure it is not implemented); otherwise Morse index 0."""
    if pattern.endswith("_line"):
        return False, LINE_RULE
    return morse_index == 0, "morse_index"
