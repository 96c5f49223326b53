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
(:func:`_self_similar`). A model may offer ``start_variants``: models of the
same problem (the 2D one with associated flow, say) that the first increment is
solved with in turn, each from the last, to make the predictor of the real
solve (:func:`_start_detour`); the driver does the solving, the model only
hands over the variants. A model with ``contact_update`` (the 2D wall's
unilateral contact) is asked after each converged solve whether its active set
changes, and the increment is solved again with the model it returns
(:func:`_contact`). ``checkpoint`` and ``resume`` save and restore the driver's
whole position (:func:`run_increments`).

Convergence of an iteration needs both

* ||equations(R)|| <= tol * max(||load * weight||, ||R_prescribed||) (residual
  relative to the load and reaction scale), and
* ||dw|| <= sqrt(tol) * max(||w||, tiny) (the last correction is negligible;
  with quadratic convergence it is then ~tol as well).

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

import math
from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse.linalg as spla

from .errors import DivergedError, SolverError
from .state import Increment, State

# An increment whose residual ends within this factor of the tolerance while its
# displacement correction will not settle has found equilibrium but not a unique
# displacement: reported as a mechanism (a heuristic: a sliding mode makes the
# tangent singular, and the corrections then wander along it).
MECHANISM_FACTOR = 10.0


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


def _start_detour(newton, model, w0, state0, load, u1, guess):
    """The predictor of the first increment, from the model's ``start_variants``.

    Each variant solves the same increment from the same converged start
    (w0, state0), each from the last one's answer; the last answer is the
    predictor of the real solve, which alone defines the new state. ``guess``
    when the model has no variants or one of them fails.
    """
    variants = getattr(model, "start_variants", ())
    w = guess
    try:
        for variant in variants:
            w, *_ = Newton(variant, newton.tol, newton.max_iterations).solve(
                w0, state0, load, u1, predictor=w)
    except DivergedError:
        return guess
    return w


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
            if step == 0:
                # from the virgin state: the model's own way into the first increment
                guess = _start_detour(newton, model, w, state, new_load, new_u1, guess)
            try:
                # the virgin-state increment gets twice the iterations: its start is
                # the worst predictor, and with the 2D apex tangent its tail is linear
                w_new, trial, its, res, seq = newton.solve(
                    w, state, new_load, new_u1, predictor=guess,
                    max_iterations=2 * max_iterations if step == 0 else None)
            except DivergedError as exc:
                cuts += 1
                ds *= 0.5
                if step == 0 and _self_similar(model):
                    raise SolverError(
                        f"first increment to load {new_load:.6g} failed: {exc}; it starts "
                        "from the virgin state of a self-similar problem, so a smaller "
                        "increment repeats the same iterations scaled and cut-backs "
                        "were not tried", where="step 1, from the virgin state",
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
