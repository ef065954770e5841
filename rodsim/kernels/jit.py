"""The Numba decorator of every kernel: ``@kernel``.

``cache=True``: the machine code is kept on disk (``NUMBA_CACHE_DIR``, else ``__pycache__``).
``no_cfunc_wrapper=True``: kernels are called from Python or from other kernels, never passed as
first-class function objects, so Numba need not build the C-callable wrapper it otherwise compiles
for each of them (several per cent of the cold compile time).
"""
from numba import njit

kernel = njit(cache=True, no_cfunc_wrapper=True)
