"""Walks to an increment that Newton cannot reach from the driver's predictor.

A walk solves one increment of a model along paths of other models of the same
problem, each stage from the last one's answer: ``path(s)`` for s from 1 (an easy
problem) to 0 (the model itself). :func:`start_walk` enters the first increment
from the virgin state along the model's ``start_paths`` (the 2D model: from
associated flow to its own psi); :func:`viscous_walk` is the driver's last resort
for an increment whose cut-backs failed, along the model's ``viscous_paths`` (a
Duvaut-Lions viscosity walked down to none). The answer is the model's own solve
at the end of the walk; the walk changes Newton's path, not the increment (with
the one exception :func:`viscous_walk` states). Where a filling increment's walk
stalls, :func:`relax_at_load` holds the load while the last viscous stage relaxes,
until the model's own solve converges from it: that changes the load path (a
viscous step, held, then a rate-independent one), and is tried only where no
answer was found; when that was the first increment of a self-similar problem,
:func:`rescaled_increment` takes the rest of filling as its rescaling. The driver
is :mod:`fem_hopper.increments`.

Example
-------
A model whose answer, 10, Newton finds only from within 2 of it, walked from a
stage whose answer is 0:

>>> import numpy as np
>>> from fem_hopper.newton import Newton
>>> class Stage:
...     ndofs, weight, prescribed_dofs = 1, np.ones(1), np.zeros(0, dtype=int)
...     def __init__(self, a):
...         self.a = a
...     def prescribed(self, u1):
...         return np.zeros(0)
...     def evaluate(self, w, state, load):
...         r = w - self.a
...         return (r if abs(r[0]) <= 2 else np.full(1, np.nan)), None, {}
...     def correction(self, K, R, dwb):
...         return -R
...     def equations(self, R):
...         return R
>>> model = Stage(10.0)
>>> model.start_paths = ((lambda s: model if s == 0 else Stage(10 * (1 - s)), 0.25),)
>>> w, *_ = start_walk(Newton(model, 1e-10, 5), model, np.zeros(1), {}, 1.0, 0.0,
...                    np.zeros(1), 10)
>>> float(w[0])
10.0
"""

from __future__ import annotations

from .errors import DivergedError
from .newton import Newton

# the start detour's walks: the smallest step (a fraction of a path) that a
# failing step is halved down to. Steps of half the way from psi = phi (40 -> 20
# -> 0) failed on 8k triangles (grid row h/4 30/10/40/5/0, residual 0.98 at
# psi 0) where quarter steps converged
START_MIN_STEP = 1.0 / 16


def start_walk(newton, model, w0, state0, load, u1, guess, max_iterations, halve=True,
                paths=None, failed=None, reached=None):
    """The first increment, (w, trial, its, res, residuals), along the model's ``start_paths``.

    ``start_paths`` is ((path, first step), ...): ``path(s)`` a model of the same
    problem for s from 1 (easy: associated flow, say) to 0, each path's 0 the
    next one's 1, the last one's 0 the model itself. The increment is solved at
    the first path's s = 1, then each path is walked down to s = 0 in its steps,
    every stage from the same converged start (w0, state0) and from the last
    stage's answer; the last stage is the model's own solve (with
    ``max_iterations``), which alone defines the new state. Every stage solves
    the same one-step problem from the virgin state, so the walk changes
    Newton's path, not the answer.

    First the walk in the paths' own steps, as the fixed detour that preceded it (psi =
    phi with 10x the cohesion, psi = phi, psi halfway, the model): when a stage
    fails, the model's solve starts from ``guess``. Only if the model's solve then
    fails, and with ``halve``, the walk goes again (reusing every solve made) and
    halves a step that fails, down to ``START_MIN_STEP``, going on from the last
    stage that converged. So every run that entered the first increment before
    enters it with the same solves and keeps its digits. The driver halves only for
    a self-similar model, whose first increment cannot be cut back: in a problem
    that does not scale (the regularised wall law, a real cohesion) the cut-back
    stays the remedy, as a smaller first step follows the loading path more closely
    (a first increment of 0.1 reached by halving made grid row 30/40/40/5/0,
    regularised, fail at load 0.125; it fills from one of 0.0125).

    ``paths`` walks other paths than the model's ``start_paths`` (the viscosity
    walk of :func:`viscous_walk`); ``failed``, the DivergedError of the model's
    solve from ``guess`` when the caller has made it already, is not repeated.
    ``reached``, a list, gets (path, s, solution) of every stage that converged,
    in the order walked.

    Raises
    ------
    DivergedError
        From the model's own solve.
    """
    paths = getattr(model, "start_paths", ()) if paths is None else paths
    if not paths:
        return newton.solve(w0, state0, load, u1, predictor=guess,
                            max_iterations=max_iterations)
    last = len(paths) - 1
    # every solve's answer or DivergedError, so that the second walk repeats none
    # of the first's: a stage by (path, from s, to s), the model's own solve by
    # the stage whose answer it starts from ("guess" for the driver's guess)
    done = {} if failed is None else {("model", "guess"): failed}

    def cached(key, solve):
        if key not in done:
            try:
                done[key] = solve()
            except DivergedError as exc:
                done[key] = exc
        return done[key]

    def real(key, w):
        return cached(("model", key), lambda: newton.solve(
            w0, state0, load, u1, predictor=w, max_iterations=max_iterations))

    def stage(k, s_from, s_to, w):
        return cached((k, s_from, s_to), lambda: Newton(
            paths[k][0](s_to), newton.tol, newton.max_iterations).solve(
            w0, state0, load, u1, predictor=w))

    def walk(halving):
        first = stage(0, None, 1.0, guess)
        if isinstance(first, DivergedError):
            return real("guess", guess)
        w = first[0]
        if reached is not None:
            reached.append((0, 1.0, first))
        for k, (_, ds) in enumerate(paths):
            s = 1.0
            while s > 0.0:
                s_to = max(0.0, s - ds)
                final = (k, s_to) == (last, 0.0)
                out = real((k, s), w) if final else stage(k, s, s_to, w)
                if not isinstance(out, DivergedError):
                    if final:
                        return out
                    w, s = out[0], s_to
                    if reached is not None:
                        reached.append((k, s, out))
                    continue
                ds *= 0.5
                if halving and ds >= START_MIN_STEP:
                    continue
                # given up: the model's solve from the last answer (the failure
                # itself when that was the step that failed), or from the guess
                return real((k, s), w) if final or halving else real("guess", guess)

    out = walk(False)
    if isinstance(out, DivergedError) and halve:
        out = walk(True)
    if isinstance(out, DivergedError):
        raise out
    return out


def viscous_walk(newton, model, w, state, load, u1, failed, relax=False):
    """An increment whose plain solve and cut-backs failed, solved along the model's
    ``viscous_paths`` (the 2D model: a Duvaut-Lions viscosity walked down to none),
    as :func:`start_walk` walks the start: ((w, trial, its, res, residuals), q,
    relaxed), or None (no such paths, or no answer). ``failed`` is the plain
    solve's DivergedError (not repeated).

    Each stage ``path(s)`` of the paths tells its ratio in ``walk_viscous_ratio``.
    The answer is the model's own rate-independent solve at the end of the walk
    (q = 0) when it converges (relaxed 0). When it does not, the last viscous stage
    reached stands as the increment if its ratio q is at most the model's
    ``viscous_accept``: its stress then lies outside the yield surface by q/(1 + q)
    of that increment's plastic correction, which the next increment's return
    takes back. Failing that, and with ``relax`` (the driver's filling increments
    that would otherwise end the run), that stage is relaxed at the same load
    (:func:`relax_at_load`); relaxed is then the number of relaxation steps and q 0.
    The State says which (``viscous_walk``, ``walk_viscous_ratio``,
    ``relaxation_steps``).

    Why: on grid row h/2 30/30/30/15/0 (regularised wall) the filling increment to
    load 0.0104 failed at every cut-back, one point flipping between elastic and
    plastic, and was read as having no solution; from the viscous increment's
    answer, q walked down by quarters, the same rate-independent increment
    converged. On rows h/4 15/40/40/5/10 and 30/30/30/15/0 the walk converged down
    to q = 0.0039 and no further (q = 0.00098 stalled at relative residuals of
    1e-5 and 3e-4).
    """
    paths = getattr(model, "viscous_paths", ())
    if not paths:
        return None
    reached = []
    try:
        return start_walk(newton, model, w, state, load, u1, None, newton.max_iterations,
                           paths=paths, failed=failed, reached=reached), 0.0, 0
    except DivergedError:
        pass
    if not reached:
        return None
    k, s, solved = reached[-1]
    path, ds = paths[k]
    q = path(s).walk_viscous_ratio
    if q <= getattr(model, "viscous_accept", 0.0):
        return solved, q, 0
    if relax:
        relaxed = relax_at_load(newton, model, path, s, ds, solved, load, u1)
        if relaxed is not None:
            return relaxed[0], 0.0, relaxed[1]
    return None


# the most viscous steps a relaxation at a fixed load takes before it gives up.
# Measured (psi = 0; docs/models.md, "In filling, where the walk stalls"): 6 and 9
# steps (30/30/40/5/0 on 2016 and 8064 triangles), 3 (15/30/40/5/0 on 14976)
RELAX_STEPS = 40


def relax_at_load(newton, model, path, s, ds, solved, load, u1):
    """((w, trial, its, res, residuals), steps): a viscous increment relaxed at its
    load until the model's own rate-independent solve converges from it, or None.

    ``solved`` is the answer of the viscous stage ``path(s)`` at the increment's
    load, from the increment's start (the last stage a walk in steps ``ds`` of s
    reached). Each relaxation step commits the last answer as the material state
    and first tries the model's own solve from it at the same load (the answer
    when it converges: a rate-independent increment from an admissible state at
    that load); else the stage takes one more viscous step from it, which moves its
    stress towards the yield surface. A viscous step that fails is tried again one
    stage more viscous (s + ds: q four times larger in the 2D walk), and so on up
    to s = 1. Up to RELAX_STEPS steps. The load path is then: the load applied to a
    Duvaut-Lions material, held while it relaxes, the last step rate independent.
    Where the direct increment has a solution this is another path to a state of
    the same load; it is tried only where none was found.

    Why: the filling of a cohesionless psi = 0 hopper on fine meshes (30/30/40/5/0
    on 2016 triangles) stopped in its first increment: the start walk failed at
    psi 10, the viscosity walk converged down to q = 0.0625 and no further.
    Relaxed at q = 0.0625 the model's own solve converged after 6 steps (13
    iterations), and the run filled and discharged. On 30294 triangles (30/20/30/5/0)
    the walk reached q = 0.0156, whose first relaxation step did not converge.
    """
    w, trial = solved[0], solved[1]
    viscous = Newton(path(s), newton.tol, newton.max_iterations)
    for steps in range(1, RELAX_STEPS + 1):
        state = model.commit(trial, u1)
        try:
            return newton.solve(w, state, load, u1, predictor=w), steps
        except DivergedError:
            pass
        while True:
            try:
                w, trial = viscous.solve(w, state, load, u1, predictor=w)[:2]
                break
            except DivergedError:
                if s >= 1.0:
                    return None
                s = min(1.0, s + ds)
                viscous = Newton(path(s), newton.tol, newton.max_iterations)
    return None


def rescaled_increment(newton, model, scaled_from, load, u1):
    """A filling increment of a self-similar model as the rescaling of its first one.

    ``scaled_from`` is (load0, w0, state0, settled), the first increment's load,
    answer, committed state and contact flag. The increment at ``load`` starts
    from state0 scaled by f = load/load0 (``model.rescaled_state``) with f w0 as
    its predictor, and the model's own solve confirms it (one iteration: the
    scaled stress is in equilibrium with the scaled load and on the yield surface
    of the scaled cohesion). Its wall reactions are the first's scaled, so the
    driver keeps the first's contact set (and says whether it had settled).

    Why: a self-similar first increment answered by the model's own solve has
    its later filling increments as exact rescalings (the secant predictor lands
    on them). One relaxed at its load (:func:`relax_at_load`) or
    left at a viscous stage has not: its plastic strains were not laid down along
    the flow rule at its final stress, so the rate-independent increments from it
    are genuine solves, and they crawled (30/30/40/5/0 on 2058 triangles: 35
    filling increments, 338 s, against 93 s for the first; on 30294 triangles the
    filling was at load 0.203 after 1700 s). Their end differed from this
    rescaling by 0.17 % of the total wall force in a segment and 0.09 % in the
    total, less than that relaxation's own mesh effect (0.58 %), and filling took
    114 s. The filling is then the relaxed one-step filling to each load.
    """
    load0, w0, state0, _ = scaled_from
    f = load / load0
    w = f * w0
    return newton.solve(w, model.rescaled_state(state0, f), load, u1, predictor=w)
