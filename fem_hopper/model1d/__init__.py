"""The 1D finite-element slice model in z: the slice theory's equilibrium and
kinematics solved by finite elements with the Mohr-Coulomb return map.

Lives here: the model (:mod:`.slice_fe`: the graded mesh, the reduced Gauss rule,
the slice forms and their vectorised evaluation, the zones of a State).
Normalised units, compression positive.

May import: :mod:`fem_hopper.errors`, :mod:`fem_hopper.state`,
:mod:`fem_hopper.case`, :mod:`fem_hopper.material`,
:mod:`fem_hopper.solver` (its protocol); never the driver's callers.
"""

from .slice_fe import DEFAULT_INTORDER, SliceFE, gauss_line, graded_nodes, slice_forms, zones

__all__ = ["DEFAULT_INTORDER", "SliceFE", "gauss_line", "graded_nodes", "slice_forms", "zones"]
