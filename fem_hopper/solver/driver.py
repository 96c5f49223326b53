"""The load driver: walks a model through its loading programme, one State per step.

For every step the driver

1. proposes the step's end (:class:`~fem_hopper.solver.steps.StepController`:
   whole planned increments, cut in half on a failure, grown again after easy
   steps, landing on every target);
2. solves it by Newton from the secant predictor (the last increment's
   displacement scaled to this one), or, for the first increment from the virgin
   state, by the model's ``start`` where it has one;
3. when Newton fails, cuts the step and tries again, down to the smallest step;
4. at the smallest step, tries the model's ``recoveries`` in their order;
5. when all fail, raises :class:`~fem_hopper.errors.SolverError`, every State
   before it already yielded.

After each yielded State, ``checkpoint(position)`` gets the driver's whole
position (a :class:`Position`); passing it back as ``resume`` continues the run
with the same arithmetic, so a resumed run equals an uninterrupted one to the
last bit.

Example
-------
A 1D run through filling and two discharge increments (normalised units):

>>> from fem_hopper.case import case_from_dict
>>> from fem_hopper.model1d import SliceFE
>>> case = case_from_dict({
...     "hopper": {"theta_w": 30.0, "wall_friction": 30.0, "z1": 1.0, "z2": 5.0},
...     "material": {"E": 1.0, "nu": 1/3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
...     "discharge": {"u1_bar_max": 1.0, "steps": 2}, "model": {"elements": 20}})
>>> states = [c.state for c in run_increments(SliceFE(case), loading_programme(case),
...                                           Settings.of(case))]
>>> [(s.load_factor, s.u1_bar) for s in states[-3:]]
[(1.0, 0.0), (1.0, 0.5), (1.0, 1.0)]
>>> all(s.residual <= 1e-10 for s in states)
True
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from ..errors import SolverError
from ..state import Increment, State
from .newton import Newton, NewtonResult, Step
from .steps import StepController, Target, loading_programme, towards

__all__ = ["Converged", "Position", "Settings", "loading_programme", "run_increments"]

# the layout of Position; a checkpoint of another layout is refused
CHECKPOINT_FORMAT = 3


@dataclass(frozen=True)
class Settings:
    """The case's ``[solver]`` values the driver uses, and the predictor:
    "secant" (the default) or "tangent" (plain Newton: the outlet move through
    the tangent, for the verification of quadratic convergence)."""

    tolerance: float
    max_iterations: int
    max_cutbacks: int
    predictor: str = "secant"

    @classmethod
    def of(cls, case, predictor: str = "secant") -> Settings:
        return cls(case.tolerance, case.max_iterations, case.max_cutbacks, predictor)


@dataclass(frozen=True)
class Secant:
    """The last converged increment, for the predictor of the next one."""

    dw: np.ndarray
    dload: float
    du1: float

    def extrapolate(self, w, dload, du1):
        """w plus this increment's displacement scaled to (dload, du1), when both
        move the same thing (both outlet-driven, or both gravity); else None.

        In discharge the field evolves smoothly with u1, so the scaled increment
        lands close to the answer, where the tangent predictor (the outlet jump
        pushed through a tangent with almost no deviatoric stiffness in the
        passive zone) overshoots.
        """
        if self.du1 != 0 and dload == 0 and self.dload == 0:
            return w + self.dw * (du1 / self.du1)
        if self.dload != 0 and du1 == 0 and self.du1 == 0:
            return w + self.dw * (dload / self.dload)
        return None


@dataclass(frozen=True)
class Position:
    """Where the driver stands after a converged step: all it needs to go on.

    ``increments`` converged so far; ``target`` the index of the target being
    walked to, from ``start`` (load, u1), ``done`` the fraction of the way
    covered; ``steps`` the step controller; ``cuts`` the cut-backs since the
    last target was landed on; ``last`` the last increment (None before the
    first); ``solver`` the model's :meth:`solver_state` (in checkpoints only).
    """

    format: int
    w: np.ndarray
    state: dict
    prev_state: dict
    load: float
    u1: float
    increments: int
    target: int
    start: tuple
    done: float
    steps: StepController
    cuts: int
    last: Secant | None
    solver: object = None

    @classmethod
    def initial(cls, model, settings: Settings) -> Position:
        state = model.initial_state()
        return cls(CHECKPOINT_FORMAT, np.zeros(model.ndofs), state, state, 0.0, 0.0, 0, 0,
                   (0.0, 0.0), 0.0, StepController.for_cutbacks(settings.max_cutbacks), 0,
                   None)


class Converged(NamedTuple):
    """One converged step: its State, whether it is a recorded one, and the
    cut-backs its target needed (on the step that lands on it, else 0)."""

    state: State
    recorded: bool
    cutbacks: int


def run_increments(model, targets: list[Target], settings: Settings,
                   resume: Position | None = None,
                   checkpoint: Callable | None = None) -> Iterator[Converged]:
    """Yield a :class:`Converged` for every converged step of ``model`` along
    ``targets``.

    Raises
    ------
    SolverError
        When a step fails at the smallest size and every recovery fails too.
    ValueError
        ``resume`` is a checkpoint of another layout.
    """
    pos = Position.initial(model, settings) if resume is None else resume
    if pos.format != CHECKPOINT_FORMAT:
        raise ValueError(f"checkpoint format {pos.format} is not {CHECKPOINT_FORMAT}")
    if resume is not None:
        model.restore_solver(pos.solver)
    newton = Newton(model, settings.tolerance, settings.max_iterations)
    while pos.target < len(targets):
        target = targets[pos.target]
        frac = pos.steps.fraction(pos.done)
        step = _step(pos, target, frac, settings.predictor)
        result = _first_try(newton, model, step, pos.increments == 0)
        if not result.converged:
            cut = pos.steps.cut()
            if cut is not None:
                pos = replace(pos, steps=cut, cuts=pos.cuts + 1)
                continue
            result = _recover(newton, model, step, result, pos, target, settings)
        landed = frac == 1.0
        made = _state(model, step, result, pos.increments + 1, target)
        yield Converged(made, landed and target.recorded, pos.cuts if landed else 0)
        pos = _advance(model, pos, step, result, landed, frac)
        if checkpoint is not None:
            checkpoint(replace(pos, solver=model.solver_state()))


def _step(pos, target, frac, predictor) -> Step:
    load, u1 = towards(pos.start, target, frac)
    guess = None
    if predictor == "secant" and pos.last is not None:
        guess = pos.last.extrapolate(pos.w, load - pos.load, u1 - pos.u1)
    return Step(pos.w, pos.state, pos.prev_state, pos.load, pos.u1, load, u1, guess)


def _first_try(newton, model, step, first) -> NewtonResult:
    """Newton from the predictor; the model's start for its first increment (its
    planned way in: no rescue, so no ``marks``)."""
    if first and model.start is not None:
        return model.start.attempt(newton, step)
    return step.solve(newton)


def _recover(newton, model, step, failed, pos, target, settings) -> NewtonResult:
    """The first converged recovery of a step at the smallest size, or SolverError."""
    for recovery in model.recoveries:
        result = recovery.attempt(newton, step)
        if result.converged:
            return replace(result, notes={**recovery.marks, **result.notes})
    tried = "".join(f" and {r.name}" for r in model.recoveries)
    raise SolverError(
        f"increment to load {step.load:.6g}, u1_bar {step.u1:.6g} failed after "
        f"{settings.max_cutbacks} cut-backs{tried}: {failed.reason}",
        where=f"step {pos.increments + 1}, from u1_bar {pos.u1:.6g} (load {pos.load:.6g}) "
              f"towards u1_bar {target.u1:.6g} (load {target.load:.6g})",
        kind="mechanism" if failed.mechanism else "solver", filling=target.filling)


def _state(model, step, result, number, target) -> State:
    inc = Increment(number, target.filling, step.u1, step.load, result.iterations,
                    result.residuals[-1], result.residuals, result.settled)
    made = model.make_state(result.w, result.trial, inc)
    return replace(made, **result.notes) if result.notes else made


def _advance(model, pos, step, result, landed, frac) -> Position:
    return replace(
        pos, w=result.w, state=model.commit(result.trial, step.u1), prev_state=pos.state,
        load=step.load, u1=step.u1, increments=pos.increments + 1,
        target=pos.target + landed, start=(step.load, step.u1) if landed else pos.start,
        done=0.0 if landed else frac, steps=_next_steps(pos.steps, result, landed),
        cuts=0 if landed else pos.cuts,
        last=Secant(result.w - pos.w, step.load - pos.load, step.u1 - pos.u1))


def _next_steps(steps, result, landed) -> StepController:
    grown = steps.accepted(result.iterations)
    return grown.new_target() if landed else grown
