"""The Newton driver: increments, line search, cut-back, landing on recorded loads.

A model answers ``evaluate(w, state, load) -> (R, K, trial)``, ``correction(K,
R, dwb) -> dw`` (the Newton correction with the prescribed dofs moved by dwb; K
is whatever the model's evaluate returns), ``equations(R)`` (the residual
components that must vanish), ``prescribed(u1)`` (the values of the prescribed
dofs at outlet displacement u1), ``initial_state()``, ``commit(trial, u1)`` (the
converged material state that the next increment starts from: the model owns
what it holds) and ``make_state(w, trial, increment)`` (the
:class:`~fem_hopper.state.State` of a converged increment, from an
:class:`~fem_hopper.state.Increment`), and has ``ndofs``, ``weight`` (the
gravity load vector) and ``prescribed_dofs``; :func:`sparse_correction` serves
models with a sparse K and plain Dirichlet dofs. The driver walks a list of load
targets (gravity factor, u1_bar), halving an increment that fails up to
``max_cutbacks`` times and then continuing with the requested increments. When
the halvings are used up, a model with ``branch_predictors`` gets one more try:
a branch switch at a bifurcation (:func:`_branch_switch`); the State it yields
carries the critical eigenvalue in ``branch_eigenvalue``. Failing that, a model
with ``viscous_paths`` gets the failed step solved along a viscosity walk
(:func:`fem_hopper.walks.viscous_walk`; its State has ``viscous_walk`` set), and
the steps grow again after it (:func:`_after_cutbacks`); in filling, where that walk
would end the run, its last viscous stage is relaxed at the load
(:func:`fem_hopper.walks.relax_at_load`; the State's ``relaxation_steps``). A model whose
``self_similar_start`` is true gets no cut-backs of its first increment
(:func:`_self_similar`), only the walk; where that first increment was relaxed (or
left at a viscous stage), the rest of filling is its rescaling
(:func:`fem_hopper.walks.rescaled_increment`). A model may offer ``start_paths``:
families of models of the same problem (the 2D one from associated flow to its
own psi, say) that the first increment is solved along, each stage from the
last, the last stage the model's own solve
(:func:`fem_hopper.walks.start_walk`); the driver does the solving, the model
only hands over the paths. A model with ``contact_update`` (the 2D wall's
unilateral contact) is asked after each converged solve whether its active set
changes, and the increment is solved again with the model it returns
(:func:`fem_hopper.contact.settle_contact`). ``checkpoint`` and ``resume`` save and
restore the driver's whole position (:func:`run_increments`).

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

from .contact import CONTACT_CUTBACKS, settle_contact
from .errors import DivergedError, SolverError
from .newton import Newton, sparse_correction
from .state import Increment, State
from .walks import START_MIN_STEP, rescaled_increment, start_walk, viscous_walk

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


def _self_similar(model):
    """True when the model says its gravity problem scales with the load factor.

    Then the first increment from the virgin state at load l is l times the one
    at load 1, Newton iterates included (a cohesionless body, or a cohesion
    scaled with the load, under fully mobilised friction): halving it repeats
    the same failure, so the driver stops at once instead of spending
    ``max_cutbacks`` solves (10 minutes on 8k triangles) to learn nothing.
    """
    return bool(getattr(model, "self_similar_start", False))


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


def _after_cutbacks(newton, model, w, state, prev_state, at, start, target, done, ds, exc,
                    max_cutbacks, max_iterations, grow, step):
    """The last resorts of an increment whose cut-backs are used up (``ds`` already
    halved past the step that failed, from ``at`` = (load, u1)): a branch switch
    over BRANCH_FRACTION of the target, else the failed step along the model's
    viscosity walk. Returns (solution, load, u1, frac, ds, eigenvalue, q, relaxed):
    q the walk's ratio (None without a walk), relaxed its relaxation steps at the
    load (filling only, where the walk alone would end the run:
    :func:`fem_hopper.walks.relax_at_load`), eigenvalue that of a branch switch
    (None without one); None to halve a grown step again; raises SolverError when
    all failed.

    After a walk the next step is tried at the same size and the steps grow again
    (the driver doubles them while ``grow``): the cut-backs had shrunk them
    2^10-fold for the rest of the target (2048 filling increments to load 0.2 on
    grid row h/2 30/30/30/15/0). A grown step whose walk fails is halved again,
    down to the cut-backs' smallest.
    """
    failed_frac = min(1.0, done + 2 * ds)
    failed = _towards(start, target, failed_frac)
    frac = min(1.0, done + BRANCH_FRACTION)
    new_load, new_u1 = _towards(start, target, frac)
    found = _branch_switch(newton, model, w, state, prev_state, at[0], new_load, new_u1,
                           max_iterations)
    if found is not None:
        solution, eig = found
        return solution, new_load, new_u1, frac, BRANCH_FRACTION, eig, None, 0
    halve_again = grow and 2 * ds > 0.5 ** max_cutbacks
    solved = viscous_walk(newton, model, w, state, *failed, exc,
                          relax=target.filling and not halve_again)
    if solved is None and halve_again:
        return None
    if solved is None:
        walk = ""
        if getattr(model, "viscous_paths", ()):
            walk = (" and a viscosity walk and a relaxation at the load" if target.filling
                    else " and a viscosity walk")
        load, u1 = at
        raise SolverError(
            f"increment to load {failed[0]:.6g}, u1_bar {failed[1]:.6g} failed after "
            f"{max_cutbacks} cut-backs{walk}: {exc}",
            where=f"step {step + 1}, from u1_bar {u1:.6g} (load {load:.6g}) "
                  f"towards u1_bar {target.u1:.6g} (load {target.load:.6g})",
            kind="mechanism" if exc.mechanism else "solver", filling=target.filling) from None
    solution, q, relaxed = solved
    return solution, *failed, failed_frac, 2 * ds, None, q, relaxed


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
        grow = False
    else:
        r = resume
        w, state, load, u1, step = r["w"], r["state"], r["load"], r["u1"], r["step"]
        if r.get("released") is not None:
            model = model.with_contact(r["released"])
            newton = Newton(model, tolerance, max_iterations)
        last, prev_state = r["last"], r["prev_state"]
        first, start, done, ds, cuts = r["target"], r["start"], r["done"], r["ds"], r["cuts"]
        grow = r.get("grow", False)
    # (load, w, committed state, settled) of a self-similar first increment not the
    # model's own solve, whose rescalings the rest of filling is (rescaled_increment)
    scaled_from = None if resume is None else resume.get("scaled_from")
    branch, viscous, relaxed = None, None, 0
    contact_cuts = 0   # halvings made for the current step's contact set
    for index in range(first, len(targets)):
        target = targets[index]
        if not target.filling:
            scaled_from = None
        if index != first or resume is None:
            start = (load, u1)
            done, ds, cuts, grow = 0.0, 1.0, 0, False
        while done < 1.0:
            frac = min(1.0, done + ds)
            new_load, new_u1 = _towards(start, target, frac)
            guess = None if predictor == "tangent" else _secant(w, last, new_load - load,
                                                                new_u1 - u1)
            rescaled = False
            try:
                if step == 0:
                    # from the virgin state: the model's own way into the first
                    # increment, whose own solve gets twice the iterations (its
                    # start is the worst predictor, and with the 2D apex tangent
                    # its tail is linear)
                    w_new, trial, its, res, seq = start_walk(
                        newton, model, w, state, new_load, new_u1, guess,
                        2 * max_iterations, halve=_self_similar(model))
                elif scaled_from is not None and target.filling:
                    w_new, trial, its, res, seq = rescaled_increment(newton, model, scaled_from,
                                                                     new_load, new_u1)
                    rescaled = True
                else:
                    w_new, trial, its, res, seq = newton.solve(
                        w, state, new_load, new_u1, predictor=guess)
            except DivergedError as exc:
                if step == 0 and _self_similar(model):
                    # no cut-back (a smaller step repeats the same iterations
                    # scaled): only the walk
                    solved = viscous_walk(newton, model, w, state, new_load, new_u1, exc,
                                          relax=target.filling)
                    if solved is None:
                        walked = (f", and the start detour's steps were halved down to "
                                  f"{START_MIN_STEP:g} of the way"
                                  if getattr(model, "start_paths", ()) else "")
                        if getattr(model, "viscous_paths", ()):
                            walked += (", and a viscosity walk and a relaxation at "
                                       "the load did not reach it")
                        raise SolverError(
                            f"first increment to load {new_load:.6g} failed: {exc}; it "
                            "starts from the virgin state of a self-similar problem, so a "
                            "smaller increment repeats the same iterations scaled and "
                            f"cut-backs were not tried{walked}",
                            where="step 1, from the virgin state", kind="solver",
                            filling=True) from None
                    (w_new, trial, its, res, seq), viscous, relaxed = solved
                else:
                    cuts += 1
                    ds *= 0.5
                    if cuts <= max_cutbacks:
                        continue
                    resort = _after_cutbacks(newton, model, w, state, prev_state, (load, u1),
                                             start, target, done, ds, exc, max_cutbacks,
                                             2 * max_iterations, grow, step)
                    if resort is None:
                        continue        # a grown step: halved again
                    (w_new, trial, its, res, seq), new_load, new_u1, frac, ds, branch, \
                        viscous, relaxed = resort
                    grow = grow or viscous is not None
            if rescaled:
                # its wall reactions are the first increment's scaled: that contact
                # set, settled or not, is the answer again (a re-solve would leave
                # the rescaling)
                settled, wanted, walk_q = scaled_from[3], None, None
            else:
                # a relaxed self-similar first increment's contact set is kept by the
                # rest of filling: it may be relaxed to settle
                first_relaxed = step == 0 and _self_similar(model) and relaxed > 0
                model, newton, (w_new, trial, its, res, seq), settled, wanted, walk_q, \
                    contact_relaxed = settle_contact(newton, model, w, state, new_load, new_u1,
                                                     (w_new, trial, its, res, seq),
                                                     relax=first_relaxed and target.filling)
                relaxed += contact_relaxed
            if walk_q is not None:
                viscous = max(viscous or 0.0, walk_q)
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
                viscous, relaxed = None, 0      # the smaller step is solved afresh
                continue
            contact_cuts = 0
            last = (w_new - w, new_load - load, new_u1 - u1)
            prev_state = state
            w, load, u1, done = w_new, new_load, new_u1, frac
            if grow:
                ds = min(1.0, 2 * ds)
            state = model.commit(trial, u1)
            step += 1
            landed = frac == 1.0
            made = model.make_state(w, trial, Increment(step, target.filling, u1, load, its,
                                                        res, tuple(seq), settled))
            if branch is not None:
                made = replace(made, branch_eigenvalue=branch)
                branch = None
            if viscous is not None:
                made = replace(made, viscous_walk=True, walk_viscous_ratio=viscous,
                               relaxation_steps=relaxed)
                if (step == 1 and _self_similar(model) and (relaxed or viscous > 0)
                        and hasattr(model, "rescaled_state")):
                    scaled_from = (load, w, state, settled)
                viscous, relaxed = None, 0
            yield made, landed and target.recorded, cuts if landed else 0
            if checkpoint is not None:
                checkpoint({"w": w, "state": state, "load": load, "u1": u1, "step": step,
                            "last": last, "prev_state": prev_state, "target": index,
                            "start": start, "done": done, "ds": ds, "cuts": cuts, "grow": grow,
                            "released": getattr(model, "released", None),
                            "scaled_from": scaled_from})
