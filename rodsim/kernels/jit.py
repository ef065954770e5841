"""The Numba decorator of every kernel: ``@kernel``.

``cache=True``: the machine code is kept on disk, in :func:`cache_dir`: ``NUMBA_CACHE_DIR`` when the
user set it, else a per-user cache directory (``$XDG_CACHE_HOME/rodsim/numba``, by default
``~/.cache/rodsim/numba``). Never inside the installed package: a ``__pycache__`` that Numba fills in
``site-packages/rodsim/kernels`` survives ``pip uninstall`` and leaves ``site-packages/rodsim`` behind
as a namespace package that shadows a later editable install. Numba keeps one subdirectory per source
directory (named after its path) and checks each entry against its source file's contents, so an
installed copy and a working tree never share machine code.

Numba reads ``NUMBA_CACHE_DIR`` into ``numba.config.CACHE_DIR`` once, when numba is imported, and
chooses a function's cache location when the function is decorated; so the decorator sets
``numba.config.CACHE_DIR`` for the moment it decorates a kernel and restores it afterwards (other
Numba code in the process keeps its own setting).

Kernels hold the GIL while they run (no ``nogil``): with ``nogil=True`` a SIGINT or SIGTERM that
lands during a run can crash the process (a segmentation fault) instead of ending it cleanly
(tests/test_interrupt.py).

``no_cfunc_wrapper=True``: kernels are called from Python or from other kernels, never passed as
first-class function objects, so Numba need not build the C-callable wrapper it otherwise compiles
for each of them (several per cent of the cold compile time). The option is not in Numba's public
documentation (its CPU target has it in 0.58-0.68); where a Numba lacks it, kernels are compiled
without it rather than failing at their first call.
"""
import contextlib
import os
import sys
import threading
from pathlib import Path

from numba import config, njit


def _has_option(name: str) -> bool:
    try:
        from numba.core.cpu import CPUTargetOptions
    except ImportError:
        return False
    return hasattr(CPUTargetOptions, name)


def cache_dir() -> Path:
    """The directory of rodsim's Numba cache: ``NUMBA_CACHE_DIR`` (from the environment, or as numba
    read it at import), else ``$XDG_CACHE_HOME/rodsim/numba``, else ``~/.cache/rodsim/numba``."""
    chosen = os.environ.get("NUMBA_CACHE_DIR") or config.CACHE_DIR
    if chosen:
        return Path(chosen)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg and os.path.isabs(xdg) else Path.home() / ".cache"   # XDG: relative is invalid
    return base / "rodsim" / "numba"


#: seconds after which a compilation still running is announced: loading every kernel from a warm
#: cache ends well before it, even on a loaded machine; compiling them takes tens of seconds
COMPILE_NOTICE_S = 3.0

_njit = njit(cache=True, **({"no_cfunc_wrapper": True} if _has_option("no_cfunc_wrapper") else {}))


def kernel(func):
    """``numba.njit(cache=True)`` with its cache in :func:`cache_dir` (see the module docstring)."""
    saved = config.CACHE_DIR
    config.CACHE_DIR = str(cache_dir())
    try:
        return _njit(func)
    finally:
        config.CACHE_DIR = saved


@contextlib.contextmanager
def compile_notice(enabled: bool = True, after: float = COMPILE_NOTICE_S):
    """Around the kernels' first calls: print one line to stderr if they are still compiling ``after``
    seconds on (a cold cache); loading them from a warm cache ends sooner and prints nothing."""
    def notice():
        print(f"rodsim: compiling kernels, first run only (cached in {cache_dir()}) ...", file=sys.stderr, flush=True)

    timer = threading.Timer(after, notice)
    timer.daemon = True
    if enabled:
        timer.start()
    try:
        yield
    finally:
        timer.cancel()
