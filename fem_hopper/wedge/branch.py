"""The critical modes of the wedge's tangent, for a branch switch at a bifurcation.

With non-associated flow the outlet-driven discharge path can lose uniqueness:
the reduced tangent's eigenvalue nearest 0 crosses zero, and the mode that loses
its stiffness is not driven by the outlet.
:class:`~fem_hopper.solver.recoveries.BranchSwitch` pushes the converged state
along the mode found here. The eigen-analysis is of the reduced tangent on the
unknowns the contact set leaves free (the held normal displacements of the
nodes in contact are not unknowns of the mechanical problem).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla

# a switch is tried when the tangent's eigenvalue nearest 0 is real and below this
# fraction of the elastic one: past a bifurcation (negative), or so close before it
# that the increments cannot reach it
BRANCH_EIGEN_FRACTION = 0.2


def nearest_eigenpair(A):
    """The eigenvalue of the sparse matrix A nearest 0, and its vector.

    A fixed start vector: ARPACK's random one made the mode, and so the switch,
    differ from run to run.
    """
    vals, vecs = spla.eigs(A, k=1, sigma=0, v0=np.ones(A.shape[0]))
    return complex(vals[0]), vecs[:, 0]


def critical_modes(model, w, state, load, elastic_eigenvalue):
    """[(eigenvalue, mode)] of the tangent at w (evaluated from ``state``): one pair
    where its eigenvalue nearest 0 is real and below BRANCH_EIGEN_FRACTION of
    ``elastic_eigenvalue``, the mode a full displacement vector scaled to max 1;
    empty otherwise (or where ARPACK does not converge)."""
    ev = model.evaluate(w, state, load)
    A, keep, T = model.free_tangent(ev)
    try:
        lam, vec = nearest_eigenpair(A)
    except (RuntimeError, spla.ArpackError):
        return []
    if abs(lam.imag) > 1e-8 * abs(lam.real) or lam.real >= BRANCH_EIGEN_FRACTION * \
            elastic_eigenvalue:
        return []
    mode = np.real(T[:, keep] @ vec)
    return [(lam.real, mode / np.abs(mode).max())]
