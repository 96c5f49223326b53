"""Whether a case's model will run it: the refusals and warnings of each kind.

Light on purpose: ``fem-hopper check`` and every run ask it first, before any
model is built (nothing here imports an assembly, a mesh reader or a solver).

Example
-------
>>> from fem_hopper.case import case_from_dict, with_overrides
>>> case = case_from_dict({
...     "hopper": {"theta_w": 30.0, "wall_friction": 20.0, "z1": 1.0, "z2": 5.0},
...     "material": {"E": 1.0, "nu": 1/3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
...     "model": {"kind": "theory"}})
>>> check_case(case)
[]
>>> check_case(with_overrides(case, wall_friction=28.0))[0][:45]
'wall_friction = 28 deg is not below 26.57 deg'
"""

from __future__ import annotations

from .case import Case
from .errors import CaseError, TheoryInvalidError
from .theory.derived import flow_warning
from .wedge.refusals import check_case as wedge_refusals


def check_case(case: Case) -> list[str]:
    """Warnings for ``case`` under its model ``case.kind``; raises when it refuses.

    Every kind warns when the case is outside mass flow
    (:func:`fem_hopper.theory.derived.flow_warning`): the models then describe a
    flow that will not happen.

    Raises
    ------
    CaseError
        A surcharge (every model has a free surface), or a case the 2D model refuses
        (:func:`fem_hopper.wedge.refusals.check_case`).
    TheoryInvalidError
        The slice theory's assumptions fail (kind "theory").
    """
    if case.surcharge != 0:
        raise CaseError(f"{case.source}: [hopper] surcharge = {case.surcharge:g} Pa: the "
                        f"{case.kind} model has a free surface (surcharge 0); only the EN "
                        "1991-4 curves use a surcharge so far")
    warnings = [w for w in (flow_warning(case),) if w] + unit_warnings(case)
    if case.wall_friction > case.phi and case.kind != "2d":
        warnings.append(
            f"wall_friction = {case.wall_friction:g} deg > phi = {case.phi:g} deg: a wall "
            "rougher than the material makes the material shear on itself next to the "
            "wall (the friction there is phi, not mu); the slice theory and the 1D model "
            "still put mu at the wall")
    if case.kind == "theory":
        ok, why = case.theory_validity()
        if not ok:
            raise TheoryInvalidError(f"{case.source}: slice theory invalid: {why}")
    elif case.kind == "2d":
        warnings += wedge_refusals(case)
    return warnings


def unit_warnings(case: Case) -> list[str]:
    """Values that read as another unit: an angle below 1 deg that would be plausible
    in radians (a wall friction of 0, a smooth wall, is not one), and a Young's
    modulus below 1 kPa that is also below gamma z1, so that the material's own
    weight would strain it by more than 100 % (the normalised cases, E = gamma = z1 = 1,
    sit at the limit and do not warn)."""
    out = []
    for table, key, value in (("hopper", "theta_w", case.theta_w),
                              ("hopper", "wall_friction", case.wall_friction),
                              ("material", "phi", case.phi), ("material", "psi", case.psi)):
        if 0 < value < 1:
            out.append(f"[{table}] {key} = {value:g} deg is below 1 deg: angles are in "
                       f"degrees ({value:g} rad would be {value * 57.29577951308232:.3g} deg)")
    scale = case.gamma * case.z1
    if case.E < 1e3 and case.E < scale:
        out.append(f"[material] E = {case.E:g} Pa is below 1 kPa and below gamma z1 = "
                   f"{scale:.4g} Pa: the material's own weight would strain it by more "
                   f"than 100 % (E is in Pa: {case.E:g} MPa is {case.E:g}e6)")
    return out
