"""The Numba decorator of every kernel: ``@kernel``.

``cache=True``: the machine code is kept on disk (``NUMBA_CACHE_DIR``, else ``__pycache__``).
``nogil=True``: kernels are pure functions on arrays, so they release the GIL while they run (a
thread pool or a Dask worker's event loop keeps running beside a solve).
``no_cfunc_wrapper=True``: kernels are called from Python or from other kernels, never passed as
first-class function objects, so Numba need not build the C-callable wrapper it otherwise compiles
for each of them (several per cent of the cold compile time). The option is not in Numba's public
documentation (its CPU target has it in 0.58-0.68); where a Numba lacks it, kernels are compiled
without it rather than failing at their first call.
"""
from numba import njit


def _has_option(name: str) -> bool:
    try:
        from numba.core.cpu import CPUTargetOptions
    except ImportError:
        return False
    return hasattr(CPUTargetOptions, name)


kernel = njit(cache=True, nogil=True, **({"no_cfunc_wrapper": True} if _has_option("no_cfunc_wrapper") else {}))
