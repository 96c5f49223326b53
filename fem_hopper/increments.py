"""The Newton driver: increments, line search, cut-back, landing on recorded loads.

A model answers ``evaluate(w, state, load) -> (R, K, trial)``,
``correction(K, R, dwb) -> dw`` (the Newton correction with the prescribed dofs
moved by dwb; K is whatever the model's evaluate returns), ``equations(R)``
(the residual components that must vanish), ``prescribed(u1)`` (the values of
the prescribed dofs at outlet displacement u1), ``initial_state()``,
``commit(trial, u1)`` (the converged material state that the next increment
starts from: the model owns what it holds) and ``make_state(w, trial,
increment)`` (the :class:`~fem_hopper.state.State` of a converged increment,
from an :class:`~fem_hopper.state.Increment`), and has ``ndofs``, ``weight``
(the gravity load vector) and ``prescribed_dofs``; :func:`sparse_correction`
serves models with a sparse K and plain Dirichlet dofs. The driver walks a list
of load targets (gravity factor, u1_bar), halving an increment that fails up to
``max_cutbacks`` times and then continuing with the requested increments. When
the halvings are used up, a model with ``branch_predictors`` gets one more try: a
branch switch at a bifurcation (:func:`_branch_switch`); the State it yields
carries the critical eigenvalue in ``branch_eigenvalue``. A model whose
``self_similar_start`` is true gets no cut-backs of its first increment
(:func:`_self_similar`). A model may offer ``start_paths``: families of models
of the same problem (the 2D one from associated flow to its own psi, say) that
the first increment is solved along, each stage from the last, the last stage
the model's own solve (:func:`_start_walk`); the driver does the solving, the
model only hands over the paths. A model with ``contact_update`` (the 2D wall's
unilateral contact) is asked after each converged solve whether its active set
changes, and the increment is solved again with the model it returns
(:func:`_contact`). ``checkpoint`` and ``resume`` save and restore the driver's
whole position (:func:`run_increments`).

Each increment is solved by :class:`fem_hopper.newton.Newton` (its convergence
criteria are there).

Example
-------
A 1D run through filling and two discharge increments (normalised units):

>>> from fem_hopper.case import case_from_dict
>>> from fem_hopper.model1d import SliceFE
>>> case = case_from_dict({
...     "hopper": {"theta_w": 30.0, "wall_friction": 30.0, "z1": 1.0, "z2": 5.0},
...     "material": {"E": 1.0, "nu": 1/3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
...     "discharge": {"u1_bar_max": 1.0, "steps": 2}, "model": {"elements": 20}})
>>> states = [s for s, _, _ in run_increments(SliceFE(case), loading_programme(case),
...                                           case.tolerance, case.max_iterations,
...                                           case.max_cutbacks)]
>>> [(s.load_factor, s.u1_bar) for s in states[-3:]]
[(1.0, 0.0), (1.0, 0.5), (1.0, 1.0)]
>>> all(s.residual <= 1e-10 for s in states)
True
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np

from .errors import DivergedError, SolverError
from .newton import Newton, sparse_correction
from .state import Increment, State

__all__ = ["Newton", "Target", "loading_programme", "run_increments", "sparse_correction"]


@dataclass(frozen=True)
class Target:
    load: float
    u1: float
    filling: bool
    recorded: bool


def loading_programme(case) -> list[Target]:
    """Targets: gravity ramp, then the discharge schedule (u1_bar), recorded flags."""
    steps = case.filling_steps
    out = [Target((i + 1) / steps, 0.0, True, i + 1 == steps) for i in range(steps)]
    out += [Target(1.0, float(u), False, case.is_recorded(float(u)))
            for u in case.discharge_schedule()]
    return out


# after the cut-backs, a branch switch is tried over this fraction of the target
BRANCH_FRACTION = 0.25


def _branch_switch(newton, model, w, state, prev_state, load, new_load, new_u1,
                   max_iterations):
    """((w, trial, its, res, residuals), eigenvalue) past a bifurcation, or None.

    A model with ``branch_predictors(w, prev_state, load, u1)`` offers
    (eigenvalue, predictor) pairs: the converged state (w, reached from
    prev_state) pushed along the critical mode of its tangent, where that tangent
    is (nearly) singular. Each is tried from the converged (w, state) in turn.
    Plain cut-back cannot pass a bifurcation: the mode that loses its stiffness
    is not driven by the outlet, so arc-length on u1 would not help either.
    """
    if not hasattr(model, "branch_predictors"):
        return None
    for eig, pred in model.branch_predictors(w, prev_state, load, new_u1):
        try:
            return newton.solve(w, state, new_load, new_u1, predictor=pred,
                                max_iterations=max_iterations), eig
        except DivergedError:
            continue
    return None


# active-set passes of the unilateral wall contact per increment
CONTACT_PASSES = 6
# halvings of a discharge increment whose contact re-solve failed, retried with
# the contact set that re-solve wanted, before the increment keeps its unsettled set
CONTACT_CUTBACKS = 3


def _contact(newton, model, w, state, load, u1, solved):
    """(model, newton, solution, settled, wanted) after the model's contact active set.

    A model with ``contact_update`` (the 2D wall: Signorini contact) is asked,
    after each converged solve, whether the solution releases or re-contacts a
    node; if so the increment is solved again from the same start with the
    model it returns (predictor: the last solution, projected onto its
    contact), up to CONTACT_PASSES times. A re-solve that fails, or a set that
    has not settled by then, keeps the last converged model and solution: a
    node that flips every pass stays as it was. ``wanted`` is the model whose
    re-solve failed (None otherwise): the driver may retry a smaller increment
    with it.
    """
    if not hasattr(model, "contact_update"):
        return model, newton, solved, True, None
    for _ in range(CONTACT_PASSES):
        other = model.contact_update(solved[0], solved[1], load)
        if other is None:
            return model, newton, solved, True, None
        trial_newton = Newton(other, newton.tol, newton.max_iterations)
        try:
            again = trial_newton.solve(w, state, load, u1,
                                       predictor=other.contact_project(solved[0]))
        except DivergedError:
            return model, newton, solved, False, other
        model, newton = other, trial_newton
        solved = (again[0], again[1], solved[2] + again[2], again[3],
                  list(solved[4]) + list(again[4]))
    return model, newton, solved, model.contact_update(solved[0], solved[1], load) is None, None


def _self_similar(model):
    """True when the model says its gravity problem scales with the load factor.

    Then the first increment from the virgin state at load l is l times the one
    at load 1, Newton iterates included (a cohesionless body, or a cohesion
    scaled with the load, under fully mobilised friction): halving it repeats
    the same failure, so the driver stops at once instead of spending
    ``max_cutbacks`` solves (10 minutes on 8k triangles) to learn nothing.
    """
    return bool(getattr(model, "self_similar_start", False))


# the start detour's walks: the smallest step (a fraction of a path) that a
# failing step is halved down to. Steps of half the way from psi = phi (40 -> 20
# -> 0) failed on 8k triangles (grid row h/4 30/10/40/5/0, residual 0.98 at
# psi 0) where quarter steps converged
START_MIN_STEP = 1.0 / 16


def _start_walk(newton, model, w0, state0, load, u1, guess, max_iterations, halve=True):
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

    First the walk in the paths' own steps, as the fixed detour that preceded
    it (psi = phi with 10x the cohesion, psi = phi, psi halfway, the model):
    when a stage fails, the model's solve starts from ``guess``. Only if the
    model's solve then fails, and with ``halve``, the walk goes again (reusing
    every solve made) and halves a step that fails, down to
    ``START_MIN_STEP``, going on from the last stage that converged. So every run that entered the first increment before enters it
    with the same solves and keeps its digits. The driver halves only for a
    self-similar model, whose first increment cannot be cut back: in a problem
    that does not scale (the regularised wall law, a real cohesion) the
    cut-back stays the remedy, as a smaller first step follows the loading path
    more closely (a first increment of 0.1 reached by halving made grid row
    30/40/40/5/0, regularised, fail at load 0.125; it fills from one of 0.0125).

    Raises
    ------
    DivergedError
        From the model's own solve.
    """
    paths = getattr(model, "start_paths", ())
    if not paths:
        return newton.solve(w0, state0, load, u1, predictor=guess,
                            max_iterations=max_iterations)
    last = len(paths) - 1
    # every solve's answer or DivergedError, so that the second walk repeats none
    # of the first's: a stage by (path, from s, to s), the model's own solve by
    # the stage whose answer it starts from ("guess" for the driver's guess)
    done = {}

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
            w0, state0, load, u1, predictor=w)[0])

    def walk(halving):
        w = stage(0, None, 1.0, guess)
        if isinstance(w, DivergedError):
            return real("guess", guess)
        for k, (_, ds) in enumerate(paths):
            s = 1.0
            while s > 0.0:
                s_to = max(0.0, s - ds)
                final = (k, s_to) == (last, 0.0)
                out = real((k, s), w) if final else stage(k, s, s_to, w)
                if not isinstance(out, DivergedError):
                    if final:
                        return out
                    w, s = out, s_to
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


def _towards(start, target, frac):
    """(load, u1) a fraction ``frac`` of the way from ``start`` to ``target``;
    the target itself, not a rounding of it, at frac = 1."""
    if frac == 1.0:
        return target.load, target.u1
    l0, u0 = start
    return l0 + frac * (target.load - l0), u0 + frac * (target.u1 - u0)


def _secant(w, last, dload, du1):
    """Extrapolate the last increment's displacement shape to the next one.

    In discharge the field evolves smoothly with u1, so scaling the previous
    increment to the new outlet increment lands close to the solution, where
    the tangent predictor (the outlet jump pushed through a tangent with almost
    no deviatoric stiffness in the passive zone) overshoots. Used only when the
    last increment was of the same kind (both outlet-driven, or both gravity).
    """
    if last is None:
        return None
    dw, dl, du = last
    if du != 0 and dload == 0 and dl == 0:
        return w + dw * (du1 / du)
    if dl != 0 and du1 == 0 and du == 0:
        return w + dw * (dload / dl)
    return None


def run_increments(model, targets, tolerance, max_iterations, max_cutbacks,
                   predictor="secant", resume: dict | None = None,
                   checkpoint=None) -> Iterator[tuple[State, bool, int]]:
    """Yield (State, recorded, cutbacks) for every converged increment.

    ``tolerance``, ``max_iterations`` and ``max_cutbacks`` are the case's
    ``[solver]`` values (their defaults live in the case schema alone).
    ``predictor`` is "secant" (extrapolate the last increment, the default) or
    "tangent" (the outlet increment pushed through the tangent: plain Newton,
    used by the verification to show its quadratic convergence).

    ``checkpoint(position)``, when given, is called after each yielded State has
    been taken (the caller has written it) with the driver's whole position: a
    dict of the displacement, the committed and previous material states, the
    load, u1, step, predictor data and where in ``targets`` the driver is. Passing
    that dict back as ``resume`` continues the run from there with the same
    arithmetic, so a resumed run equals an uninterrupted one to the last bit.

    Raises
    ------
    SolverError
        When an increment still fails after ``max_cutbacks`` halvings; every
        increment before it has already been yielded.
    """
    newton = Newton(model, tolerance, max_iterations)
    if resume is None:
        w = np.zeros(model.ndofs)
        state = model.initial_state()
        load, u1, step = 0.0, 0.0, 0
        last = None  # (dw, dload, du1) of the last converged increment, for the predictor
        prev_state = state   # the state the last increment started from
        first, start, done, ds, cuts = 0, (0.0, 0.0), 1.0, 1.0, 0
    else:
        r = resume
        w, state, load, u1, step = r["w"], r["state"], r["load"], r["u1"], r["step"]
        if r.get("released") is not None:
            model = model.with_contact(r["released"])
            newton = Newton(model, tolerance, max_iterations)
        last, prev_state = r["last"], r["prev_state"]
        first, start, done, ds, cuts = r["target"], r["start"], r["done"], r["ds"], r["cuts"]
    branch = None
    contact_cuts = 0   # halvings made for the current step's contact set
    for index in range(first, len(targets)):
        target = targets[index]
        if index != first or resume is None:
            start = (load, u1)
            done, ds, cuts = 0.0, 1.0, 0
        while done < 1.0:
            frac = min(1.0, done + ds)
            new_load, new_u1 = _towards(start, target, frac)
            guess = None if predictor == "tangent" else _secant(w, last, new_load - load,
                                                                new_u1 - u1)
            try:
                if step == 0:
                    # from the virgin state: the model's own way into the first
                    # increment, whose own solve gets twice the iterations (its
                    # start is the worst predictor, and with the 2D apex tangent
                    # its tail is linear)
                    w_new, trial, its, res, seq = _start_walk(
                        newton, model, w, state, new_load, new_u1, guess,
                        2 * max_iterations, halve=_self_similar(model))
                else:
                    w_new, trial, its, res, seq = newton.solve(
                        w, state, new_load, new_u1, predictor=guess)
            except DivergedError as exc:
                cuts += 1
                ds *= 0.5
                if step == 0 and _self_similar(model):
                    walked = (f", and the start detour's steps were halved down to "
                              f"{START_MIN_STEP:g} of the way"
                              if getattr(model, "start_paths", ()) else "")
                    raise SolverError(
                        f"first increment to load {new_load:.6g} failed: {exc}; it starts "
                        "from the virgin state of a self-similar problem, so a smaller "
                        "increment repeats the same iterations scaled and cut-backs "
                        f"were not tried{walked}", where="step 1, from the virgin state",
                        kind="solver") from None
                if cuts <= max_cutbacks:
                    continue
                failed = (new_load, new_u1)
                frac = min(1.0, done + BRANCH_FRACTION)
                new_load, new_u1 = _towards(start, target, frac)
                found = _branch_switch(newton, model, w, state, prev_state, load, new_load,
                                       new_u1, 2 * max_iterations)
                if found is None:
                    raise SolverError(
                        f"increment to load {failed[0]:.6g}, u1_bar {failed[1]:.6g} failed "
                        f"after {max_cutbacks} cut-backs: {exc}",
                        where=f"step {step + 1}, from u1_bar {u1:.6g} (load {load:.6g}) "
                              f"towards u1_bar {target.u1:.6g} (load {target.load:.6g})",
                        kind="mechanism" if exc.mechanism else "solver") from None
                (w_new, trial, its, res, seq), branch = found
                ds = BRANCH_FRACTION
            model, newton, (w_new, trial, its, res, seq), settled, wanted = _contact(
                newton, model, w, state, new_load, new_u1, (w_new, trial, its, res, seq))
            if wanted is not None and contact_cuts < CONTACT_CUTBACKS and not target.filling:
                # the set this solution wants did not converge over the whole
                # step (a released free-surface corner node, whose neighbours
                # are at the apex): retry half of it with that set from the start.
                # Discharge only: in filling the retries changed the path of grid
                # row 30/40/40/5/0 (regularised wall), which then failed at load
                # 0.024 (it fills as before without them). Not counted against
                # max_cutbacks, which bound the halvings the material asks for
                model, newton = wanted, Newton(wanted, tolerance, max_iterations)
                contact_cuts += 1
                ds *= 0.5
                continue
            contact_cuts = 0
            last = (w_new - w, new_load - load, new_u1 - u1)
            prev_state = state
            w, load, u1, done = w_new, new_load, new_u1, frac
            state = model.commit(trial, u1)
            step += 1
            landed = frac == 1.0
            made = model.make_state(w, trial, Increment(step, target.filling, u1, load, its,
                                                        res, tuple(seq), settled))
            if branch is not None:
                made = replace(made, branch_eigenvalue=branch)
                branch = None
            yield made, landed and target.recorded, cuts if landed else 0
            if checkpoint is not None:
                checkpoint({"w": w, "state": state, "load": load, "u1": u1, "step": step,
                            "last": last, "prev_state": prev_state, "target": index,
                            "start": start, "done": done, "ds": ds, "cuts": cuts,
                            "released": getattr(model, "released", None)})
