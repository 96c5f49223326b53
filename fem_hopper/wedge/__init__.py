"""The 2D plane-strain wedge model: mesh, assembly, wall conditions, States.

Lives here: the triangular wedge mesh generator and reader (:mod:`.mesh`), the
plane-strain P2 assembly with the tensor return map (:mod:`.assembly`), the
optional micro-rotations that give it an internal length (:mod:`.cosserat`), the
wedge model that answers the Newton driver (:mod:`.model`: constraints, outlet,
what it refuses), its regularisations and start detour (:mod:`.regularised`), its
walls (:mod:`.walls`: friction, unilateral contact, the wall pressure), its linear
solves (:mod:`.linear`: the reduced tangent on a fixed pattern, SuperLU, and MKL
Pardiso from the optional ``fast`` extra), what it reports of a converged state
(:mod:`.states`) and its branch switch at bifurcations (:mod:`.branch`).
Normalised units, compression positive.

May import: :mod:`fem_hopper.errors`, :mod:`fem_hopper.state`,
:mod:`fem_hopper.case`, :mod:`fem_hopper.material`; never the driver (it hands
the driver values, it does not call it), the theory or the writers.
"""

from .assembly import PlaneStrainFE
from .mesh import wedge_mesh, wedge_mesh_for_case, write_mesh
from .model import WedgeFE, check_case, load_mesh

__all__ = ["PlaneStrainFE", "WedgeFE", "check_case", "load_mesh", "wedge_mesh",
           "wedge_mesh_for_case", "write_mesh"]
