"""Whether MKL Pardiso, the optional ``fast`` extra, is there: a probe light enough
for ``fem-hopper check`` (it imports PyPardiso only when asked).

Example
-------
>>> isinstance(pardiso_available(), bool)
True
"""

from __future__ import annotations

import functools

PARDISO_MISSING = ("[solver] linear_solver = 'pardiso' needs the optional fast extra "
                   "(pip install 'fem-hopper[fast]'), which is not installed; allowed "
                   "without it: 'auto', 'superlu'")


def pardiso_available():
    """True when the optional ``fast`` extra (PyPardiso and MKL) imports and loads."""
    try:
        pardiso_library()
    except (ImportError, OSError):
        return False
    return True


@functools.lru_cache(maxsize=1)
def pardiso_library():
    """(pardiso, mkl_rt) from PyPardiso's own search for MKL's runtime library.

    Cached: the search globs the environment's library folders (0.15 s a call,
    1.5 s with the first import), and every availability check and every new
    solver asks for the library."""
    import pypardiso  # the optional extra; ImportError without it

    found = pypardiso.PyPardisoSolver()
    return found._mkl_pardiso, found.libmkl
