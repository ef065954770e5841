"""The peer model of benchmarks/peers/extensible_rod.py (the extensible node-position rod that
benchmarks/modelling_choices.py compares with rodsim's angles): its forces and F_A are the derivatives
of its energy, and its free-buckling F_A has the discrete chain's error against the exact elastica."""
import math

import numpy as np
import pytest

from benchmarks.peers import extensible_rod as ext
from rodsim.theory import elastica_curve

H = 0.05
EA = 1e8                              # EI/L^2: the stiffest EA of the benchmark's sweep
FEEDS_H2 = (0.5, 1.0)                 # Delta_lA / h^2: free buckling (first contact at ~2.5 h^2)
RESIDUAL_ALLOWANCE = 1e-6             # F_A (relative) left by ext.TOL: 10x tighter moves it by less here


def test_forces_and_FA_are_the_derivatives_of_the_energy():
    """Central differences (step 1e-7) of the energy on a stretched shape pressed into both walls, so
    every term (bending, stretching, walls) is active. Their truncation error is ~1e-14 and their
    rounding ~1e-16 E / 1e-7 ~ 1e-9 of the largest force; a wrong or missing term is 1e-2 .. 1."""
    check = ext.self_check()
    assert check["force_rel_error"] < 1e-6, check
    assert check["FA_rel_error"] < 1e-6, check


@pytest.mark.parametrize("n", [26, 50])
def test_free_buckling_FA_has_the_discrete_chains_error(n):
    """Without rodsim's dispersion correction, the hinges of n edges buckle at the discrete chain's
    Euler load (2/ds)^2 sin^2(q/2) EI, q = 2 pi/n the mode's wavenumber times ds, instead of
    (2 pi/L)^2 EI: a relative error (2 sin(q/2)/q)^2 - 1 = -q^2/12 + q^4/360 - ... (-4.9e-3 at n = 26,
    -1.3e-3 at n = 50). The other errors at small feeds: the rod's compression F_A/EA shortens the excess
    length, which raises F_A by at most |dF_A/dDelta_lA| / EA (relative; from the elastica), and the
    relaxation stops at a residual that leaves RESIDUAL_ALLOWANCE. The measured error must be the
    discrete chain's within those two."""
    dl = np.array(FEEDS_H2) * H * H
    steps = ext.path(n, EA, dl, H)
    assert all(s["status"] == ext.CONVERGED for s in steps), steps
    assert all(s["max_penetration_h"] == 0.0 for s in steps), "free buckling: no wall contact"
    err = np.array([s["FA"] for s in steps]) / elastica_curve(H, dl).FA - 1.0
    q = 2.0 * math.pi / n
    chain = (2.0 * math.sin(q / 2.0) / q) ** 2 - 1.0
    d = 1e-4 * H * H
    slope = np.abs(elastica_curve(H, dl + d).FA - elastica_curve(H, dl - d).FA) / (2 * d)
    allowed = slope / EA + RESIDUAL_ALLOWANCE
    assert np.all(np.abs(err - chain) <= allowed), (err, chain, allowed)
