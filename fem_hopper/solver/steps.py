"""The loading programme and the step controller that walks it.

The programme is a list of :class:`Target` (gravity factor, u1_bar): the gravity
ramp of filling, then the discharge schedule. Every target is landed on exactly,
since the outputs compare runs state by state at the planned loads.

:class:`StepController` sizes the steps between targets in units of one planned
increment, as adaptive time steppers do (MOOSE's ``IterationAdaptiveDT``): a
failed step is cut in half, down to ``2**-max_cutbacks``; a step that converged
in at most ``GROW_ITERATIONS`` Newton iterations lets the next one double, up to
the whole increment, unless it was the step cut after a failure. At a new
target a cut controller tries the whole increment once (:meth:`new_target`) and,
if that fails, goes on from the size it had reached: the size that a failure
leaves is a poor guide to the next target, since on the non-associated material
short steps can stall where a whole one passes (points of the return map
flipping between regions while a step barely moves them), so a run that needed
cut-backs costs at most one failed whole increment a target to return to whole
increments.

Example
-------
>>> c = StepController.for_cutbacks(3)
>>> c.fraction(0.0), c.cut().cut().fraction(0.0)
(1.0, 0.25)
>>> c = c.cut().cut().accepted(4)      # the cut step converged: no growth yet
>>> c.fraction(0.25)
0.5
>>> c.accepted(4).fraction(0.5)        # an easy step: the next one doubles
1.0
>>> c.cut().cut() is None              # below 2^-3 of an increment
True
>>> p = c.new_target()                 # a new target: the whole increment first,
>>> p.fraction(0.0), p.cut().fraction(0.0)   # then the size reached before it
(1.0, 0.25)
"""

from __future__ import annotations

from dataclasses import dataclass, replace

# a step that converged in at most this many Newton iterations is easy: the next
# one may be twice as long. Whole discharge increments of the robustness grid
# take 5-8 iterations (verification/grid_2d.csv: iterations over increments), so
# a cut step that converges like them is followed by a longer one
GROW_ITERATIONS = 8


@dataclass(frozen=True)
class Target:
    """One planned increment's end: gravity factor ``load``, outlet ``u1`` (u1_bar),
    whether it is a ``filling`` one and whether its State is ``recorded``."""

    load: float
    u1: float
    filling: bool
    recorded: bool


def loading_programme(case) -> list[Target]:
    """The targets of ``case``: the gravity ramp, then the discharge schedule."""
    steps = case.filling_steps
    out = [Target((i + 1) / steps, 0.0, True, i + 1 == steps) for i in range(steps)]
    out += [Target(1.0, float(u), False, case.is_recorded(float(u)))
            for u in case.discharge_schedule()]
    return out


def towards(start: tuple[float, float], target: Target, frac: float) -> tuple[float, float]:
    """(load, u1) a fraction ``frac`` of the way from ``start`` to ``target``; the
    target itself, not a rounding of it, at frac = 1."""
    if frac == 1.0:
        return target.load, target.u1
    l0, u0 = start
    return l0 + frac * (target.load - l0), u0 + frac * (target.u1 - u0)


@dataclass(frozen=True)
class StepController:
    """Step sizes as fractions of one planned increment (powers of two, so that
    the fractions add up to exactly 1 at every target).

    ``size`` is the current step, ``smallest`` the smallest a cut may reach;
    ``cut_since`` says a cut came after the last accepted step; ``reached`` is
    the size to go back to when the whole increment tried at a new target fails
    (None when no such try is under way). Immutable:
    :meth:`cut` and :meth:`accepted` return the controller after the event, so
    that a checkpoint holds it as it is.
    """

    smallest: float
    size: float = 1.0
    cut_since: bool = False
    reached: float | None = None

    @classmethod
    def for_cutbacks(cls, max_cutbacks: int) -> StepController:
        """Whole increments, halved at most ``max_cutbacks`` times."""
        return cls(0.5 ** max_cutbacks)

    def fraction(self, done: float) -> float:
        """Where the next step ends, as the fraction of the current target done."""
        return min(1.0, done + self.size)

    def cut(self) -> StepController | None:
        """The controller after a failure: the step halved, or None when that would
        go below the smallest (the recoveries' turn, at the smallest step). After
        the whole increment tried at a new target, the size reached before it."""
        if self.reached is not None:
            return replace(self, size=self.reached, reached=None)
        if self.size / 2 < self.smallest:
            return None
        return replace(self, size=self.size / 2, cut_since=True)

    def accepted(self, iterations: int) -> StepController:
        """The controller after a converged step of ``iterations``: the next step
        doubled if this one was easy and was not itself the cut step of a failure
        (as MOOSE's IterationAdaptiveDT does after a cut-back: the size that just
        failed is not tried again at once)."""
        done = replace(self, reached=None)   # a step converged: no try under way
        if self.cut_since:
            return replace(done, cut_since=False)
        if iterations <= GROW_ITERATIONS:
            return replace(done, size=min(1.0, 2 * self.size))
        return done

    def new_target(self) -> StepController:
        """The controller on landing at a target: the whole increment tried first
        when the size is cut, the size reached kept for its failure."""
        if self.size == 1.0:
            return self
        return replace(self, size=1.0, reached=self.size, cut_since=False)
