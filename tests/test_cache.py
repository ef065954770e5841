"""Numba's cache of rodsim's kernels lives outside the package (issue 14, item 1): a cache written into
``site-packages/rodsim/kernels/__pycache__`` survives ``pip uninstall`` and turns the leftover folder
into a namespace package that shadows a later editable install."""
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

import rodsim

PACKAGE = Path(rodsim.__file__).resolve().parent

# compile one small kernel (a fraction of a second) in a fresh interpreter; ``numba`` is imported before
# the variable is set, the order in which a user's own script may do it
PROGRAM = """
import os, sys
import numba, numpy as np
if len(sys.argv) > 1:
    os.environ["NUMBA_CACHE_DIR"] = sys.argv[1]
from rodsim.kernels.geometry import end_point
end_point(np.zeros(3), 3, 0.1)
"""


def _compile_one_kernel(tmp_path, numba_cache_dir=None):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path / "xdg")
    args = [sys.executable, "-c", PROGRAM] + ([str(numba_cache_dir)] if numba_cache_dir else [])
    proc = subprocess.run(args, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr


def _index_files(root: Path, since: float) -> list[Path]:
    return [p for p in root.rglob("geometry.end_point-*.nbi") if p.stat().st_mtime >= since]


@pytest.mark.parametrize("user_dir", [False, True], ids=["xdg-default", "NUMBA_CACHE_DIR"])
def test_the_kernel_cache_is_written_outside_the_package(tmp_path, user_dir):
    start = time.time() - 1.0
    numba_cache_dir = tmp_path / "user-numba-cache" if user_dir else None
    _compile_one_kernel(tmp_path, numba_cache_dir)
    expected = numba_cache_dir if user_dir else tmp_path / "xdg" / "rodsim" / "numba"
    assert _index_files(expected, start), f"no cache entry under {expected}"
    assert not _index_files(PACKAGE, start), "a cache entry was written inside the package"


def test_a_long_compilation_is_announced_once_and_a_short_one_not(capsys):
    from rodsim.kernels.jit import compile_notice

    with compile_notice(True, after=0.05):
        time.sleep(0.5)                          # still "compiling" when the notice is due
    err = capsys.readouterr().err
    assert err.count("compiling kernels, first run only") == 1 and err.endswith("...\n")
    with compile_notice(True, after=0.5):
        pass                                     # done (a warm cache) before it is due
    with compile_notice(False, after=0.05):
        time.sleep(0.5)                          # no progress output asked for (--quiet)
    time.sleep(0.7)
    assert capsys.readouterr().err == ""
