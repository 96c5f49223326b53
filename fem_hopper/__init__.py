"""fem-hopper: wall pressure in a plane wedge hopper during filling and discharge.

The paper's slice theory (Sielamowicz & Mroz), a 1D finite-element slice model
and a 2D plane-strain wedge, with one Mohr-Coulomb law. **Compression is
positive** for stresses and strains throughout; w and u1 are positive downward;
``_bar`` values are the paper's normalised ones.

Layout (each room may import only the rooms above it in this list, and its own):

* ``errors``, ``state``, ``material/``, ``starters/``: exceptions, the State every
  model yields, the constitutive law, the starter case files of ``fem-hopper init``;
* ``case/``, ``solver/``, ``post/``: a validated case file; the nonlinear solution
  (Newton, the step controller, the recoveries, the load driver); what is read
  off States (wall forces, transitions, key results);
* ``theory/``: the closed-form references;
* ``model1d/``, ``wedge/``: the 1D slice model and the 2D plane-strain wedge;
* ``admission``: whether a case's model will run it (light: ``check`` reads it);
* ``run``: wires a case to its model and runs it;
* ``output/``: the files of a run (CSV, summary.json, VTU/PVD, PNG) and progress;
* ``checks/``: the studies that run a case again (the regularisation, the mesh);
* ``session``: one run of one case written into one folder (``run``, ``compare``);
* ``studies/``: compare and chart;
* ``verify/``: the verification suite;
* ``cli``: the command line, one module a command.

The models and the runner load scikit-fem and SciPy, so the package exports them
on first use (``fem_hopper.WedgeFE`` imports :mod:`fem_hopper.wedge.model` when
it is first read): ``fem-hopper --help`` and ``check`` start at once.

Example
-------
>>> import fem_hopper as fh
>>> from fem_hopper.run import run
>>> case = fh.case_from_dict({
...     "hopper": {"theta_w": 30.0, "wall_friction": 30.0, "z1": 1.0, "z2": 5.0},
...     "material": {"E": 1.0, "nu": 1/3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
...     "discharge": {"u1_bar_max": 1.0, "steps": 2}, "model": {"kind": "theory"}})
>>> [s.stage for s, _, _ in run(case)]
['filling', 'discharge-1', 'discharge-2']
>>> type(fh.WedgeFE).__name__
'type'
"""

from .admission import check_case
from .case import Case, case_from_dict, load_case, with_overrides
from .errors import CaseError, SolverError, TheoryInvalidError
from .state import State

__version__ = "0.1.0"
__all__ = ["Case", "CaseError", "MohrCoulomb", "SliceFE", "SliceTheory", "SolverError",
           "State", "TheoryInvalidError", "WedgeFE", "case_from_dict", "check_case",
           "load_case", "model_for", "with_overrides"]


def __getattr__(name):
    """The heavy exports, imported when first read (PEP 562)."""
    if name == "MohrCoulomb":
        from .material import MohrCoulomb
        return MohrCoulomb
    if name == "SliceFE":
        from .model1d import SliceFE
        return SliceFE
    if name == "SliceTheory":
        from .theory.slice_theory import SliceTheory
        return SliceTheory
    if name == "WedgeFE":
        from .wedge.model import WedgeFE
        return WedgeFE
    if name == "model_for":
        from .run import model_for
        return model_for
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
