"""Closed-form and semi-analytic references: what a case gives before any FE run.

Lives here: the paper's slice theory (:mod:`.slice_theory` with its elastic and
plastic zones, stage 2 vectorised in :mod:`.stage2`, the deformation-theory
variant), the theory run as a model that yields States (:mod:`.model`), the
EN 1991-4 design-code loads (:mod:`.en1991`), the radial stress field
(:mod:`.radial`) and the flow pattern its kinematics gives (:mod:`.kinematics`),
and :mod:`.derived`, the quantities ``check`` and ``summary.json`` show.
Normalised units, compression positive. Import from the modules themselves: the
package does not load them all, so that ``fem-hopper check`` reads the light
ones (:mod:`.derived` and what it needs) without the slice theory's root finders.

May import: :mod:`fem_hopper.errors`, :mod:`fem_hopper.state`,
:mod:`fem_hopper.case`; never the FE models, the driver or the writers.
"""
