"""fem-hopper: wall pressure in a plane wedge hopper during filling and discharge.

The paper's slice theory (Sielamowicz & Mroz), a 1D finite-element slice model
and a 2D plane-strain wedge, with one Mohr-Coulomb law. **Compression is
positive** for stresses and strains throughout; w and u1 are positive downward;
``_bar`` values are the paper's normalised ones.

Layout (each room may import only the rooms above it in this list, and its own):

* ``errors``, ``state``, ``material/``, ``estimators``, ``progress``: exceptions, the
  State every model yields, the constitutive law, transitions read off FE samples,
  progress on stderr (a bar on a terminal);
* ``case``, ``newton``: a validated case file; Newton's method on one increment;
* ``walks``: the walks to an increment that Newton cannot reach from its predictor
  (the first one from associated flow; the driver's last resort along a viscosity,
  and in filling a relaxation at the load);
* ``contact``: the 2D wall contact's active set, settled after each converged solve;
* ``theory/``, ``increments``, ``model1d``, ``wedge/``, ``fe_key_results``: the
  closed-form references, the driver over the increments, the 1D and the 2D model,
  the key results of a 1D run;
* ``run``, ``wall_forces``: wires a case to its model and runs it; the segment
  forces on the wall of a State;
* ``vtk_files``: the VTU/PVD files of a State, for ParaView;
* ``output``, ``plots``, ``regularisation``: the files of a run; the measured
  effect of the 2D discharge viscosity on a run's wall loads;
* ``session``: one run of one case written into one folder (``run``, ``compare``);
* ``studies/``: compare and chart;
* ``verify/``: the verification suite;
* ``cli``: the command line.

Example
-------
>>> import fem_hopper as fh
>>> case = fh.case_from_dict({
...     "hopper": {"theta_w": 30.0, "wall_friction": 30.0, "z1": 1.0, "z2": 5.0},
...     "material": {"E": 1.0, "nu": 1/3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
...     "discharge": {"u1_bar_max": 1.0, "steps": 2}, "model": {"kind": "theory"}})
>>> [s.stage for s, _, _ in fh.run(case)]
['filling', 'discharge-1', 'discharge-2']
"""

from .case import Case, case_from_dict, load_case, with_overrides
from .errors import CaseError, DivergedError, SolverError, TheoryInvalidError
from .material import MohrCoulomb
from .model1d import SliceFE
from .run import check_case, model_for, run
from .state import State
from .theory import SliceTheory
from .wedge import WedgeFE

__version__ = "0.1.0"
__all__ = ["Case", "CaseError", "DivergedError", "MohrCoulomb", "SliceFE", "SliceTheory",
           "SolverError", "State", "TheoryInvalidError", "WedgeFE", "case_from_dict",
           "check_case", "load_case", "model_for", "run", "with_overrides"]
