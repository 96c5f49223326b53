"""Branch switching of the wedge model at a bifurcation of its discharge path.

A mixin of :class:`fem_hopper.wedge.model.WedgeFE` that answers the driver's
``branch_predictors`` (:func:`fem_hopper.increments._branch_switch`): with
non-associated flow the outlet-controlled path can lose uniqueness, the
reduced tangent's eigenvalue nearest 0 crosses zero, and the mode that loses
its stiffness is not driven by the outlet, so cut-back and arc-length on u1
cannot pass it. Uses the WedgeFE reduction (``reduced``) and its evaluate.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla

# a branch switch is tried when the tangent's eigenvalue nearest 0 is real and
# below this fraction of the elastic one: past a bifurcation (negative), or so
# close before it that the increments cannot reach it
BRANCH_EIGEN_FRACTION = 0.2


class WedgeBranch:
    """branch_predictors and the reduced-tangent eigen helpers."""

    # amplitudes of the push along the critical mode, in units of max |w|
    BRANCH_AMPLITUDES = (1e-3, -1e-3, 1e-2, -1e-2)

    def branch_predictors(self, w, prev_state, load, u1):
        """(eigenvalue, predictor) pairs for a branch switch at the converged w.

        The tangent of the increment that reached w (evaluated from prev_state)
        is reduced to the free, wall-tangential dofs. If its eigenvalue nearest 0
        is real and below ``BRANCH_EIGEN_FRACTION`` of the elastic one, the state
        is at a bifurcation (past it when negative): non-associated flow loses
        uniqueness under outlet control, and the critical mode is not driven by
        the outlet. The predictors push w along that mode by ``BRANCH_AMPLITUDES``
        times max |w| (1e-4 failed; 1e-3 and 1e-2 converged in 12-27 iterations
        on compare_t15_mu30_phi40), with the outlet at u1. Empty otherwise.
        """
        _, K, _ = self.evaluate(w, prev_state, load)
        try:
            lam, vec = self._nearest_eigenpair(K)
        except (RuntimeError, spla.ArpackError):
            return []
        # the reduction the eigenvector lives in: while the micro-rotations are held
        # it has no omega unknowns (taken before _elastic_eigenvalue evaluates again)
        T = self._linear()[2]
        if abs(lam.imag) > 1e-8 * abs(lam.real) or lam.real >= BRANCH_EIGEN_FRACTION * \
                self._elastic_eigenvalue():
            return []
        mode = np.real(T @ vec)
        mode /= np.abs(mode).max()
        out = []
        for a in self.BRANCH_AMPLITUDES:
            p = w + a * np.abs(w).max() * mode
            p[self.prescribed_dofs] = self.prescribed(u1)
            out.append((lam.real, p))
        return out

    def _nearest_eigenpair(self, K):
        """Eigenvalue nearest 0 of the reduced tangent P K T, and its (reduced) vector."""
        Kr = self.reduced(K)
        # a fixed start vector: ARPACK's random one made the mode, and so the
        # switch, differ from run to run
        vals, vecs = spla.eigs(Kr, k=1, sigma=0, v0=np.ones(Kr.shape[0]))
        return complex(vals[0]), vecs[:, 0]

    def _elastic_eigenvalue(self):
        """Eigenvalue nearest 0 of the reduced elastic tangent (the stiffness scale)."""
        if getattr(self, "_lam_el", None) is None:
            _, K, _ = self.evaluate(np.zeros(self.ndofs), self.initial_state(), 0.0)
            self._lam_el = abs(self._nearest_eigenpair(K)[0])
        return self._lam_el
