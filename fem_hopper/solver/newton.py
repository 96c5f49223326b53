"""Newton's method on one step, with a backtracking line search; it returns a result.

Convergence of an iteration needs both

* ||equations|| <= tol * max(||load * weight||, ||R_prescribed||) (the residual
  relative to the load and the reaction scale), and
* ||dw|| <= sqrt(tol) * max(||w||, tiny) (the last correction is negligible;
  with quadratic convergence it is then ~tol as well).

A solve stops early when its residual grows to ten times its best after the
fourth iteration (diverging), or when six iterations have not halved its best
residual after the eighth (stalled): neither recovers, and the step controller
cuts the step at once instead of spending the remaining iterations.

Example
-------
A linear spring pulled by its load converges in two iterations (the second
only confirms that the correction vanished):

>>> import numpy as np
>>> from fem_hopper.solver.protocol import Evaluation
>>> class Spring:
...     weight, prescribed_dofs = np.ones(1), np.zeros(0, dtype=int)
...     def evaluate(self, w, state, load):
...         r = 2.0 * w - load * self.weight
...         return Evaluation(r, None, {}, r)
...     def correction(self, ev, dwb):
...         return -ev.residual / 2.0
...     def prescribed(self, u1):
...         return np.zeros(0)
>>> result = Newton(Spring(), 1e-10, 5).solve(np.zeros(1), {}, 1.0, 0.0)
>>> float(result.w[0]), result.iterations, result.converged
(0.5, 2, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse.linalg as spla

# An increment whose residual ends within this factor of the tolerance while its
# displacement correction will not settle has found equilibrium but not a unique
# displacement: reported as a mechanism (a sliding mode makes the tangent
# singular, and the corrections then wander along it)
MECHANISM_FACTOR = 10.0
# the line search's tries of a correction: whole, then halved; the better one is
# taken. More halvings seldom help where Newton stalls (a plateau of region
# changes) and each costs an evaluation: on a psi = 0 discharge of 700 triangles
# two tries took 4007 evaluations and 2736 solves where six took 7171 and 2984
LINE_SEARCH_STEPS = 2
# a solve is abandoned once its residual exceeds this factor of its best so far,
# from this iteration on
DIVERGENCE_FACTOR, DIVERGENCE_FROM = 10.0, 4
# ... or once its last STALL_WINDOW iterations have not brought the residual below
# STALL_FACTOR of its best before them, from iteration STALL_FROM on: a stalled
# Newton (points of the return map flipping between regions, the residual on a
# plateau) seldom recovers, and a shorter step costs fewer iterations than the
# rest of the limit. Measured on a psi = 0 discharge of 700 triangles in 200
# increments, this stopped the failing solves 1396 of their 2609 iterations
# earlier and 22 of the 329 converging ones, which then took a cut step
STALL_WINDOW, STALL_FACTOR, STALL_FROM = 6, 0.5, 8


@dataclass(frozen=True)
class Step:
    """One step for Newton or a recovery to solve: from the converged (w0, state0)
    at (load0, u1_0) to (load, u1). ``prev_state`` is the state the increment that
    reached w0 started from (the tangent there is the one that reached w0);
    ``guess`` a predictor of the answer (None: the outlet move through
    the tangent)."""

    w0: np.ndarray
    state0: dict
    prev_state: dict
    load0: float
    u1_0: float
    load: float
    u1: float
    guess: np.ndarray | None = None

    def solve(self, newton, predictor=None, max_iterations=None):
        """This step by ``newton`` from ``predictor`` (default: the guess)."""
        start = self.guess if predictor is None else predictor
        return newton.solve(self.w0, self.state0, self.load, self.u1, predictor=start,
                            max_iterations=max_iterations)


@dataclass(frozen=True)
class NewtonResult:
    """How one solve ended.

    ``w`` and ``trial`` are the last iterate's (the answer when ``converged``);
    ``residuals`` the relative residual of every iteration; ``reason`` says why
    it stopped; ``mechanism`` that it reached equilibrium but its displacement
    would not settle; ``settled`` that the model's constraint set (the wall
    contact) did not change in the last iteration; ``notes`` what a recovery
    says of the way it was reached, as State fields (empty for plain Newton).
    """

    w: np.ndarray
    trial: dict
    converged: bool
    iterations: int
    residuals: tuple
    reason: str
    mechanism: bool = False
    settled: bool = True
    notes: dict = field(default_factory=dict)

    def joined(self, before: NewtonResult) -> NewtonResult:
        """This result with the iterations and residuals of ``before`` counted in
        (the stages of a recovery that led to it)."""
        return replace(self, iterations=before.iterations + self.iterations,
                       residuals=before.residuals + self.residuals)


def _norm(x):
    """The 2-norm of a vector, summed by numpy itself: BLAS's dot spreads a long sum
    over threads, which makes its round-off depend on the machine's thread count (and
    so a converged iterate, and a non-associated run's branch) and, with the other
    cores busy, took milliseconds a call where this takes microseconds."""
    return math.sqrt(float(np.einsum("i,i->", x, x)))


def _stalled(residuals):
    """True when the last STALL_WINDOW residuals stay above STALL_FACTOR times the
    best one before them (from iteration STALL_FROM on)."""
    k = len(residuals)
    if k < STALL_FROM:
        return False
    return min(residuals[k - STALL_WINDOW:]) > STALL_FACTOR * min(residuals[:k - STALL_WINDOW])


class Newton:
    """Newton's method for a :class:`~fem_hopper.solver.protocol.Problem`.

    ``line_search`` is the number of tries of a correction (whole, then halved);
    ``stall`` whether a stalled solve stops early. The driver's Newton is the
    impatient one (two tries, stops on a stall): a failed step is cut, and a
    shorter one costs less than the rest of the limit. A caller that drives
    Newton in fixed steps with no cut-back (the verification's footings) asks
    for a patient one instead (six tries, no stall test).
    """

    def __init__(self, problem, tol, max_iterations, line_search=LINE_SEARCH_STEPS,
                 stall=True):
        self.problem, self.tol, self.max_iterations = problem, tol, max_iterations
        self.line_search, self.stall = line_search, stall

    def on(self, problem) -> Newton:
        """The same method, tolerance and limit, for another problem."""
        return Newton(problem, self.tol, self.max_iterations, self.line_search, self.stall)

    def patient(self) -> Newton:
        """The same method without the stall stop (it still stops on divergence)."""
        return Newton(self.problem, self.tol, self.max_iterations, self.line_search,
                      stall=False)

    def residual_scale(self, R, load):
        p = self.problem
        return max(_norm(load * p.weight), _norm(R[p.prescribed_dofs]), 1e-300)

    def solve(self, w0, state0, load, u1, predictor=None, max_iterations=None):
        """A :class:`NewtonResult` from the converged (w0, state0) to (load, u1).

        ``predictor`` is a first guess of w at the new load (it must carry the new
        outlet value); without it the first correction carries the prescribed
        outlet increment through the tangent. ``max_iterations`` overrides the
        method's limit.
        """
        p = self.problem
        limit = max_iterations or self.max_iterations
        w = w0.copy() if predictor is None else predictor.copy()
        ev = p.evaluate(w, state0, load)
        dwb = p.prescribed(u1) - w[p.prescribed_dofs]
        residuals = []
        for it in range(1, limit + 1):
            dw = p.correction(ev, dwb)
            dwb = 0.0 * dwb
            if not np.all(np.isfinite(dw)):
                return self._failed(w, ev, residuals, "non-finite correction")
            before = ev.active
            w, ev = self._line_search(w, dw, ev, state0, load,
                                      first=it == 1 and predictor is None)
            res = _norm(ev.equations) / self.residual_scale(ev.residual, load)
            residuals.append(res)
            if not math.isfinite(res):
                return self._failed(w, ev, residuals, "non-finite residual")
            if it >= DIVERGENCE_FROM and res > DIVERGENCE_FACTOR * min(residuals):
                return self._failed(w, ev, residuals,
                                    f"diverging at iteration {it} (relative residual {res:.3g})")
            if res <= self.tol and _norm(dw) <= math.sqrt(self.tol) * max(_norm(w), 1e-300):
                return NewtonResult(w, ev.trial, True, it, tuple(residuals), "converged",
                                    settled=ev.active == before)
            if self.stall and _stalled(residuals):
                return self._failed(w, ev, residuals, f"stalled at iteration {it} (relative "
                                                      f"residual {res:.3g})")
        if residuals[-1] <= MECHANISM_FACTOR * self.tol:
            return self._failed(w, ev, residuals,
                                f"equilibrium reached (relative residual {residuals[-1]:.3g}) "
                                f"but the displacement correction did not settle in {limit} "
                                "iterations: a mechanism", mechanism=True)
        return self._failed(w, ev, residuals, f"no convergence in {limit} iterations "
                                              f"(relative residual {residuals[-1]:.3g})")

    @staticmethod
    def _failed(w, ev, residuals, reason, mechanism=False):
        return NewtonResult(w, ev.trial, False, len(residuals), tuple(residuals), reason,
                            mechanism=mechanism)

    def _line_search(self, w, dw, ev, state0, load, first):
        """(w, evaluation) after backtracking on ||equations||; the first
        (load-carrying) correction is taken whole.

        A correction whose residual is already below the convergence floor is
        taken whole too: below it the residual is round-off and cannot guide a
        search.
        """
        p = self.problem
        floor = self.tol * self.residual_scale(ev.residual, load)
        r0 = _norm(ev.equations)
        alpha, best = 1.0, None
        for _ in range(self.line_search):
            wt = w + alpha * dw
            et = p.evaluate(wt, state0, load)
            rt = _norm(et.equations)
            if best is None or rt < best[0]:
                best = (rt, wt, et)
            if first or rt <= floor or rt <= (1 - 1e-4 * alpha) * r0:
                break
            alpha *= 0.5
        return best[1], best[2]


def sparse_correction(K, R, free, prescribed_dofs, dwb):
    """Newton correction for a scipy.sparse K: the free dofs solved, the prescribed
    ones moved by dwb."""
    dw = np.zeros_like(R)
    dw[prescribed_dofs] = dwb
    rhs = -R[free] - K[free][:, prescribed_dofs] @ dwb
    dw[free] = spla.spsolve(K[free][:, free].tocsc(), rhs)
    return dw
