"""Ways to reach a step that Newton from the predictor does not reach.

A model declares the ones that fit its physics, in the order the driver tries
them once the step controller has cut a step down to its smallest
(``Model.recoveries``), and may name one as the way into its first increment
(``Model.start``). Each is a small class with one method, ``attempt(newton,
step)``, that returns a :class:`~fem_hopper.solver.newton.NewtonResult` whose
``notes`` are State fields that say how its answer was reached; ``marks`` are
the State fields it sets when it rescued a step. The answer is always the
model's own solve: a recovery changes the path Newton takes to the step, not
the equations of the step.

Example
-------
A problem whose answer, 10, Newton finds only from within 2 of it, reached
along a family whose stage q has its answer at 10 (1 - q):

>>> import numpy as np
>>> from fem_hopper.solver.newton import Newton, Step
>>> from fem_hopper.solver.protocol import Evaluation
>>> class Far:
...     weight, prescribed_dofs = np.ones(1), np.zeros(0, dtype=int)
...     def __init__(self, q=0.0):
...         self.a = 10.0 * (1.0 - q)
...     def prescribed(self, u1):
...         return np.zeros(0)
...     def evaluate(self, w, state, load):
...         r = w - self.a
...         return Evaluation(r if abs(r[0]) <= 2 else np.full(1, np.nan), None, {}, r)
...     def correction(self, ev, dwb):
...         return -ev.residual
>>> model = Far()
>>> step = Step(np.zeros(1), {}, {}, 0.0, 0.0, 1.0, 0.0)
>>> step.solve(Newton(model, 1e-10, 5)).converged
False
>>> homotopy = ViscousHomotopy(lambda q: Far(q) if q > 0 else model, lambda t, u1: {})
>>> result = homotopy.attempt(Newton(model, 1e-10, 5), step)
>>> result.converged, float(result.w[0])
(True, 10.0)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from types import MappingProxyType

from .newton import NewtonResult, Step

# the viscosity homotopy's stages: the Duvaut-Lions ratio q from START_RATIO down
# by STAGE_FACTOR per stage to LAST_RATIO, then the model itself (q = 0). A stage
# that fails is retried with the square root of the factor, at most
# STAGE_HALVINGS times (the ratio between stages is then 4^(1/16) = 1.09)
START_RATIO = 1.0
STAGE_FACTOR = 4.0
LAST_RATIO = 4.0 ** -7
STAGE_HALVINGS = 4
# the most viscous steps a relaxation at the load takes before it gives up
RELAX_STEPS = 40


class ViscousHomotopy:
    """The step solved along a Duvaut-Lions viscosity walked down to none, and
    relaxed at its load where the walk stalls.

    ``regularised(q)`` is the model with the viscous ratio q added to its own
    (``regularised(0)`` the model itself); ``commit(trial, u1)`` the model's
    committed state of a trial. With q > 0 the increment's stress lies between
    the elastic trial and the return, so the viscous problem is smoother than the
    rate-independent one, and for q of order 1 its answer is near the elastic
    one. The stages go from ``START_RATIO`` down to ``LAST_RATIO``, each from the
    last one's answer, and the last solve is the model's own.

    Where a stage fails at the smallest ratio between stages, or the model's own
    solve fails at the end, and the step does not move the outlet (filling), the
    last viscous answer is relaxed at the step's load, as the viscoplastic
    algorithm of Zienkiewicz and Cormeau finds a plastic solution: it is
    committed, and the model's own solve is tried from it; failing that, one
    more viscous step from it at the same load (the stage's q, or a four times
    larger one where that fails) moves the stress towards the yield surface, up
    to ``RELAX_STEPS`` times. The load path is then: the load applied to the
    viscous material, held while it relaxes, the last step rate independent. In
    discharge a held load would also hold the outlet, where the model's own
    viscosity, whose pseudo-time is the outlet displacement, does not act: there
    the walk's failure stands.

    Why: a non-associated Mohr-Coulomb increment has more than one answer where
    a mechanism forms, and Newton from the predictor can wander between them
    (the first filling increment on a fine mesh, whose whole free surface yields
    at once; a discharge increment where the passive zone jumps). From the
    viscous end of the family Newton starts where the problem is well posed.
    """

    name = "a viscosity homotopy"
    marks = MappingProxyType({"viscous_walk": True})

    def __init__(self, regularised: Callable[[float], object], commit: Callable):
        self.regularised, self.commit = regularised, commit

    def attempt(self, newton, step: Step) -> NewtonResult:
        """The model's own answer at the end of the walk (or of the relaxation), or
        the failure that ended it."""
        q, walked, failed = self._walk(newton, step)
        if failed is None:
            final = step.solve(newton, predictor=walked.w).joined(walked)
            if final.converged or step.u1 != step.u1_0:
                return final
            failed = final
        if walked is None or step.u1 != step.u1_0:
            return failed
        return self._relax(newton, step, q, walked, failed)

    def _walk(self, newton, step):
        """(q, the answer at q, None) at the walk's last stage, or (q, the last
        answer, the failed stage) where it stalled (the answer None: the first
        stage failed)."""
        q = START_RATIO
        walked = step.solve(newton.on(self.regularised(q)))
        if not walked.converged:
            return q, None, walked
        factor = STAGE_FACTOR
        while q > LAST_RATIO:
            nxt = max(q / factor, LAST_RATIO)
            stage = step.solve(newton.on(self.regularised(nxt)), predictor=walked.w)
            if stage.converged:
                q, walked = nxt, stage.joined(walked)
            elif factor > STAGE_FACTOR ** (0.5 ** STAGE_HALVINGS):
                factor = math.sqrt(factor)
            else:
                return q, walked, stage.joined(walked)
        return q, walked, None

    def _relax(self, newton, step, q, walked, failed):
        """The viscous answer ``walked`` at ratio q relaxed at the step's load."""
        w, trial, spent = walked.w, walked.trial, walked
        for steps in range(1, RELAX_STEPS + 1):
            state = self.commit(trial, step.u1)
            final = newton.solve(w, state, step.load, step.u1, predictor=w)
            if final.converged:
                return replace(final.joined(spent), notes={"relaxation_steps": steps})
            viscous = newton.on(self.regularised(q)).solve(w, state, step.load, step.u1,
                                                           predictor=w)
            while not viscous.converged and q < START_RATIO:
                q = min(START_RATIO, STAGE_FACTOR * q)
                viscous = newton.on(self.regularised(q)).solve(w, state, step.load, step.u1,
                                                               predictor=w)
            if not viscous.converged:
                return failed
            w, trial, spent = viscous.w, viscous.trial, viscous.joined(final.joined(spent))
        return failed


class PatientNewton:
    """The step solved by Newton without its stall stop.

    Why: the driver's Newton gives up on a solve whose residual sits on a plateau
    (points of the return map changing region from one iteration to the next)
    because a shorter step costs less than the rest of its iteration limit. At the
    smallest step there is no shorter one, and such a solve may still leave its
    plateau within the limit: on seed-2026 case 2 of ``verification/untuned_2d.py``
    (a regularised wall at mu = phi on 2592 triangles) Newton without the stall stop
    fills the hopper where the stopped solves left the run at 87 % of gravity. It is
    the last recovery: a patient solve that fails costs the whole iteration limit.
    """

    name = "a patient Newton"
    marks = MappingProxyType({"patient_newton": True})

    def attempt(self, newton, step: Step) -> NewtonResult:
        return step.solve(newton.patient())
