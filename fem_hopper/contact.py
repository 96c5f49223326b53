"""The unilateral wall contact's active set, settled after each converged solve.

The driver (:mod:`fem_hopper.increments`) hands every converged solve of a model
with ``contact_update`` (the 2D wall: Signorini contact) to :func:`settle_contact`,
which solves the increment again with the contact set the solution asks for, along
the viscosity walk where a re-solve fails (:mod:`fem_hopper.walks`).
"""

from __future__ import annotations

from .errors import DivergedError
from .newton import Newton
from .walks import viscous_walk

# active-set passes of the unilateral wall contact per increment
CONTACT_PASSES = 6
# halvings of a discharge increment whose contact re-solve failed, retried with
# the contact set that re-solve wanted, before the increment keeps its unsettled set
CONTACT_CUTBACKS = 3


def settle_contact(newton, model, w, state, load, u1, solved, relax=False):
    """(model, newton, solution, settled, wanted, q, relaxed) after the model's contact
    active set.

    A model with ``contact_update`` (the 2D wall: Signorini contact) is asked, after
    each converged solve, whether the solution releases or re-contacts a node; if so
    the increment is solved again from the same start with the model it returns
    (predictor: the last solution, projected onto its contact), up to CONTACT_PASSES
    times; a re-solve that fails is tried once more along the set's viscosity walk
    (:func:`fem_hopper.walks.viscous_walk`), and q is then the walk's ratio (None
    without a walk); with ``relax`` (a self-similar first increment that was itself
    relaxed, whose contact set its rescalings keep through filling) that walk may
    relax at the load, and relaxed counts its steps. A re-solve that fails, or a set
    that has not settled by then, keeps the last converged model and solution: a
    node that flips every pass stays as it was. ``wanted`` is the model whose
    re-solve failed (None otherwise): the driver may retry a smaller increment with
    it.
    """
    if not hasattr(model, "contact_update"):
        return model, newton, solved, True, None, None, 0
    walk_q, relaxed = None, 0
    for _ in range(CONTACT_PASSES):
        other = model.contact_update(solved[0], solved[1], load)
        if other is None:
            return model, newton, solved, True, None, walk_q, relaxed
        trial_newton = Newton(other, newton.tol, newton.max_iterations)
        try:
            again = trial_newton.solve(w, state, load, u1,
                                       predictor=other.contact_project(solved[0]))
        except DivergedError as exc:
            # the set's own increment along the viscosity walk
            walked = viscous_walk(trial_newton, other, w, state, load, u1, exc, relax=relax)
            if walked is None:
                return model, newton, solved, False, other, walk_q, relaxed
            again, walk_q = walked[0], max(walk_q or 0.0, walked[1])
            relaxed += walked[2]
        model, newton = other, trial_newton
        solved = (again[0], again[1], solved[2] + again[2], again[3],
                  list(solved[4]) + list(again[4]))
    settled = model.contact_update(solved[0], solved[1], load) is None
    return model, newton, solved, settled, None, walk_q, relaxed
