"""What the solver asks of a model, as typed protocols, and what one evaluation returns.

Newton needs :class:`Problem` (evaluate a displacement, correct it); the load
driver needs :class:`Model` (a Problem that also starts, commits and reports
States, and declares how it is entered and rescued). Models implement these
by having the attributes; nothing inherits from here, and the driver never
probes for optional attributes: a model with no start or no recoveries says
``start = None`` and ``recoveries = ()``.

Compression positive; ``w`` is the model's displacement vector (its own sign
convention: the 1D w is downward, the 2D u has u_z < 0 downward).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..state import Increment, State


@dataclass(frozen=True)
class Evaluation:
    """A model evaluated at one displacement.

    Attributes
    ----------
    residual : ndarray
        R = internal - external force at every dof; on the prescribed dofs it
        is their reaction.
    tangent : object
        dR/dw in whatever form the model's ``correction`` reads.
    trial : dict
        The trial material state at this displacement (what ``commit`` and
        ``make_state`` read).
    equations : ndarray
        The components that vanish at the solution (the free dofs' balance,
        and any constraint functions, such as the contact's complementarity).
    active : bytes or None
        The constraint set this evaluation chose (the wall nodes in contact),
        None for a model without one; Newton reports whether it changed in the
        last iteration.
    """

    residual: np.ndarray
    tangent: Any
    trial: dict
    equations: np.ndarray
    active: bytes | None = None


@runtime_checkable
class Problem(Protocol):
    """What Newton asks: one increment's equations and their linearisation."""

    weight: np.ndarray            # the gravity load vector at load factor 1
    prescribed_dofs: np.ndarray

    def prescribed(self, u1: float) -> np.ndarray:
        """The values of the prescribed dofs at outlet displacement ``u1``."""

    def evaluate(self, w: np.ndarray, state: dict, load: float) -> Evaluation:
        """The model at displacement ``w`` from the committed ``state``."""

    def correction(self, ev: Evaluation, dwb: np.ndarray) -> np.ndarray:
        """The Newton correction at ``ev`` with the prescribed dofs moved by ``dwb``."""


@runtime_checkable
class Model(Problem, Protocol):
    """What the load driver asks beyond a Problem."""

    ndofs: int
    start: Any                    # a Recovery that enters the first increment, or None
    recoveries: tuple             # Recoveries tried in turn after the cut-backs

    def initial_state(self) -> dict:
        """The virgin material state."""

    def commit(self, trial: dict, u1: float) -> dict:
        """The material state the next increment starts from."""

    def make_state(self, w: np.ndarray, trial: dict, inc: Increment) -> State:
        """The State of a converged increment."""

    def solver_state(self) -> Any:
        """What a checkpoint keeps of the model beyond its material state (the
        linear solver's, where its answers depend on its history), or None."""

    def restore_solver(self, state: Any) -> None:
        """Continue from a :meth:`solver_state`."""


@runtime_checkable
class Recovery(Protocol):
    """One way to reach a step that Newton from the predictor did not reach."""

    name: str                     # said in the error message when every one failed
    marks: dict                   # State fields a step it rescued gets

    def attempt(self, newton, step) -> Any:
        """A :class:`~fem_hopper.solver.newton.NewtonResult` for ``step`` (a
        :class:`~fem_hopper.solver.newton.Step`), converged or not."""
