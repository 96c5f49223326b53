"""Newton's method on one increment: line search, convergence, the mechanism test.

A model answers ``evaluate(w, state, load) -> (R, K, trial)``,
``correction(K, R, dwb) -> dw`` (the Newton correction with the prescribed dofs
moved by dwb), ``equations(R)`` (the residual components that must vanish) and
``prescribed(u1)``, and has ``weight`` (the gravity load vector) and
``prescribed_dofs``; :func:`sparse_correction` serves models with a sparse K and
plain Dirichlet dofs. The driver over the increments is
:mod:`fem_hopper.increments`.

Convergence of an iteration needs both

* ||equations(R)|| <= tol * max(||load * weight||, ||R_prescribed||) (residual
  relative to the load and reaction scale), and
* ||dw|| <= sqrt(tol) * max(||w||, tiny) (the last correction is negligible;
  with quadratic convergence it is then ~tol as well).

Example
-------
A linear spring pulled by its load converges in two iterations (the second
only confirms that the correction vanished):

>>> import numpy as np
>>> class Spring:
...     weight, prescribed_dofs = np.ones(1), np.zeros(0, dtype=int)
...     def evaluate(self, w, state, load):
...         return 2.0 * w - load * self.weight, None, {}
...     def correction(self, K, R, dwb):
...         return -R / 2.0
...     def equations(self, R):
...         return R
...     def prescribed(self, u1):
...         return np.zeros(0)
>>> w, _, its, res, _ = Newton(Spring(), 1e-10, 5).solve(np.zeros(1), {}, 1.0, 0.0)
>>> float(w[0]), its
(0.5, 2)
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse.linalg as spla

from .errors import DivergedError

# An increment whose residual ends within this factor of the tolerance while its
# displacement correction will not settle has found equilibrium but not a unique
# displacement: reported as a mechanism (a heuristic: a sliding mode makes the
# tangent singular, and the corrections then wander along it).
MECHANISM_FACTOR = 10.0


def _norm(x):
    return float(np.linalg.norm(x))


class Newton:
    def __init__(self, model, tol, max_iterations):
        self.model, self.tol, self.max_iterations = model, tol, max_iterations

    def residual_scale(self, R, load):
        m = self.model
        return max(_norm(load * m.weight), _norm(R[m.prescribed_dofs]), 1e-300)

    def solve(self, w0, state0, load, u1, predictor=None, max_iterations=None):
        """Newton from the converged (w0, state0) to (load, u1).

        ``predictor`` is a first guess of w at the new load (it must carry the new
        outlet value); without it the first correction carries the prescribed
        outlet increment through the tangent. ``max_iterations`` overrides the
        driver's limit. Returns w, trial, its, res, residuals.
        """
        m = self.model
        limit = max_iterations or self.max_iterations
        w = w0.copy() if predictor is None else predictor.copy()
        R, K, trial = m.evaluate(w, state0, load)
        dwb = m.prescribed(u1) - w[m.prescribed_dofs]
        residuals = []
        for it in range(1, limit + 1):
            dw = m.correction(K, R, dwb)
            dwb = 0.0 * dwb
            if not np.all(np.isfinite(dw)):
                raise DivergedError("non-finite correction")
            w, R, K, trial = self._line_search(w, dw, R, state0, load,
                                               first=it == 1 and predictor is None,
                                               floor=self.tol * self.residual_scale(R, load))
            res = _norm(m.equations(R)) / self.residual_scale(R, load)
            residuals.append(res)
            if not math.isfinite(res):
                raise DivergedError("non-finite residual")
            if it >= 4 and res > 10 * min(residuals):
                # growing again after the early iterations: cut back now rather than
                # spend the remaining iterations (stage 2 has almost no deviatoric
                # stiffness at the outlet, and a diverging start does not recover)
                raise DivergedError(f"diverging at iteration {it} (relative residual {res:.3g})")
            if res <= self.tol and _norm(dw) <= math.sqrt(self.tol) * max(_norm(w), 1e-300):
                return w, trial, it, res, residuals
        if residuals[-1] <= MECHANISM_FACTOR * self.tol:
            raise DivergedError(f"equilibrium reached (relative residual {residuals[-1]:.3g}) but "
                            f"the displacement correction did not settle in "
                            f"{limit} iterations: a mechanism", mechanism=True)
        raise DivergedError(f"no convergence in {limit} iterations "
                        f"(relative residual {residuals[-1]:.3g})")

    def _line_search(self, w, dw, R, state0, load, first, floor):
        """Backtracking on ||R_free||; the first (load-carrying) step is taken whole.

        A step whose residual is already below the convergence floor is taken
        whole too: below it the residual is round-off and cannot guide a search.
        """
        m = self.model
        r0 = _norm(m.equations(R))
        alpha, best = 1.0, None
        for _ in range(6):
            wt = w + alpha * dw
            Rt, Kt, trial = m.evaluate(wt, state0, load)
            rt = _norm(m.equations(Rt))
            if best is None or rt < best[0]:
                best = (rt, wt, Rt, Kt, trial)
            if first or rt <= floor or rt <= (1 - 1e-4 * alpha) * r0:
                break
            alpha *= 0.5
        _, wt, Rt, Kt, trial = best
        return wt, Rt, Kt, trial


def sparse_correction(K, R, free, prescribed_dofs, dwb):
    """Newton correction for a scipy.sparse K: free dofs solved, the prescribed
    ones moved by dwb."""
    dw = np.zeros_like(R)
    dw[prescribed_dofs] = dwb
    rhs = -R[free] - K[free][:, prescribed_dofs] @ dwb
    dw[free] = spla.spsolve(K[free][:, free].tocsc(), rhs)
    return dw
