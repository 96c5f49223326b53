"""The 2D model, plane-strain wedge or axisymmetric cone: one composed model and its parts.

Lives here: the triangular wedge mesh generator and reader (:mod:`.mesh`; a
cone's mesh is the same half trapezoid, its meridian half plane), the
plane-strain and axisymmetric P2 assemblies with the tensor return map
(:mod:`.assembly`), the dofs
and their constraints (:mod:`.dofs`), the wall friction folded into the wall rows
(:mod:`.walls`), the unilateral wall contact decided in every Newton iteration
(:mod:`.contact`), the regularised material at each load (:mod:`.regularisation`),
the linear solves of the reduced system (:mod:`.linear`: a fixed-pattern
reduction, SuperLU, and MKL Pardiso from the optional ``fast`` extra), the States
and fields of a converged state (:mod:`.states`) and the model that composes them
(:mod:`.model`), and what the model refuses in a case (:mod:`.refusals`, with
the light probe for the optional Pardiso, :mod:`.pardiso`). Normalised units,
compression positive. Import from the modules themselves: the package does not
load them, so that the refusals are read without the assembly.

May import: :mod:`fem_hopper.errors`, :mod:`fem_hopper.state`,
:mod:`fem_hopper.case`, :mod:`fem_hopper.material`, :mod:`fem_hopper.solver`
(its protocol and recoveries); never the driver's callers, the theory or the
writers.
"""
