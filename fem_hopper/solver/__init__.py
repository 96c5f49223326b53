"""The nonlinear solution: Newton on one step, the step controller, the recoveries,
and the load driver that walks a model through its loading programme.

Lives here: what the solver asks of a model (:mod:`.protocol`: typed protocols and
the :class:`~.protocol.Evaluation` of one displacement), Newton's method with its
line search, returning a :class:`~.newton.NewtonResult` (:mod:`.newton`), the
loading programme and the step controller (:mod:`.steps`), the recoveries a model
may declare (:mod:`.recoveries`: a viscosity homotopy, a patient Newton) and the
driver with its checkpoint (:mod:`.driver`).

May import: :mod:`fem_hopper.errors`, :mod:`fem_hopper.state`; never a model (a
model hands the solver its equations and its recoveries).
"""

from .driver import Converged, Position, Settings, run_increments
from .newton import Newton, NewtonResult, Step, sparse_correction
from .protocol import Evaluation
from .recoveries import PatientNewton, ViscousHomotopy
from .steps import StepController, Target, loading_programme

__all__ = ["Converged", "Evaluation", "Newton", "NewtonResult", "PatientNewton", "Position", "Settings", "Step", "StepController", "Target",
           "ViscousHomotopy", "loading_programme", "run_increments", "sparse_correction"]
