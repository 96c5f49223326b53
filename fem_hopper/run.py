"""One place that wires a case to a model and runs it.

Every caller (the command line, ``compare``, the FE chart, the verification)
goes through here: :func:`check_case` says whether the case's model will run
(warnings, or the refusal as an exception; :mod:`fem_hopper.admission`),
:func:`model_for` builds the FE model for ``case.kind``, and :func:`run` yields
its converged States with the case's own solver settings. Normalised units,
compression positive.

Example
-------
>>> from fem_hopper.case import case_from_dict
>>> from fem_hopper.run import run
>>> case = case_from_dict({
...     "hopper": {"theta_w": 30.0, "wall_friction": 30.0, "z1": 1.0, "z2": 5.0},
...     "material": {"E": 1.0, "nu": 1/3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
...     "discharge": {"u1_bar_max": 1.0, "steps": 2, "record": [1.0]},
...     "model": {"kind": "1d", "elements": 20}})
>>> [(s.stage, s.u1_bar, recorded) for s, recorded, _ in run(case)][-2:]
[('discharge-1', 0.5, False), ('discharge-2', 1.0, True)]
"""

from __future__ import annotations

from collections.abc import Iterator

from .admission import check_case
from .case import Case
from .errors import CaseError
from .model1d import SliceFE
from .post.key_results import FEKeyResults
from .solver.driver import Settings, run_increments
from .solver.steps import loading_programme
from .state import State
from .theory.model import key_results as theory_key_results
from .theory.model import recorded_steps, run_theory
from .theory.slice_theory import SliceTheory
from .wedge.model import WedgeFE

__all__ = ["check_case", "key_results", "model_for", "planned_increments", "run"]

FEModel = SliceFE | WedgeFE


def model_for(case: Case, **options) -> FEModel | None:
    """The FE model for ``case.kind`` ("1d" or "2d"; None for "theory").

    ``options`` go to the model (the 2D ``h`` and ``half`` of a generated mesh).
    A mesh the 2D model cannot use is a CaseError.
    """
    if case.kind == "theory":
        return None
    if case.kind == "1d":
        return SliceFE(case, **options)
    try:
        return WedgeFE(case, **options)
    except ValueError as exc:
        raise CaseError(f"{case.source}: {exc}") from None


def run(case: Case, model: FEModel | None = None, predictor: str = "secant",
        resume: dict | None = None, checkpoint=None) -> Iterator[tuple[State, bool, int]]:
    """(State, recorded, cutbacks) of every converged increment of ``case``.

    The theory (kind "theory") yields its States at the same loads, with no
    cut-backs; every transition is found before the first State, so that a
    theory failure comes before anything is written. An FE run uses ``model``
    (default :func:`model_for`) and the case's ``[solver]`` settings;
    ``predictor``, ``resume`` and ``checkpoint`` as in
    :func:`fem_hopper.solver.driver.run_increments` (the theory has no checkpoints:
    it takes a second).
    """
    if case.kind == "theory":
        th = SliceTheory.from_case(case)
        if case.plasticity:
            _ = (th.eta_filling, th.u1_fully_passive)
        recorded = recorded_steps(case)
        return ((s, s.step in recorded, 0) for s in run_theory(case))
    model = model_for(case) if model is None else model
    return run_increments(model, loading_programme(case), Settings.of(case, predictor),
                          resume, checkpoint)


def planned_increments(case: Case) -> int:
    """The number of increments a run of ``case`` is planned with (no cut-backs)."""
    if case.kind == "theory":
        return len(case.discharge_schedule())
    return len(loading_programme(case))


def key_results(case: Case, fe: FEKeyResults | None = None) -> dict:
    """The key results of a completed run: the theory's in closed form, a 1D run's
    read off its States by ``fe`` (an :class:`FEKeyResults` fed during the run),
    none yet for the 2D model (its wall zones do not follow the slice stages)."""
    if case.kind == "theory":
        return theory_key_results(case)
    return fe.result() if fe is not None and case.kind == "1d" else {}
