"""What the 2D model refuses in a case, and what it warns of, before it is built.

Light (no assembly, no mesh): ``fem-hopper check`` asks it of every case.

Example
-------
>>> from fem_hopper.case import case_from_dict
>>> case = case_from_dict({
...     "hopper": {"theta_w": 30.0, "wall_friction": 28.0, "z1": 1.0, "z2": 3.0},
...     "material": {"E": 1.0, "nu": 0.3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
...     "model": {"kind": "2d"}})
>>> check_case(case)[0][:40]
'wall_friction = 28 deg is within 4 deg o'
"""

from __future__ import annotations

from ..case import Case
from ..errors import CaseError
from .pardiso import PARDISO_MISSING, pardiso_available

# below this margin (deg) between wall friction and phi the 2D model warns
FRICTION_MARGIN = 4.0


def check_case(case: Case) -> list[str]:
    """Warnings for a case the 2D model will run; CaseError for one it refuses.

    With fully mobilised wall friction (``wall_law = "full"``) a wall rougher
    than the material is a failure plane and no static solution exists; close
    to phi one may not exist either.
    """
    if case.linear_solver == "pardiso" and not pardiso_available():
        raise CaseError(f"{case.source}: {PARDISO_MISSING}")
    if case.wall_law != "full":
        return []
    if case.wall_friction >= case.phi:
        raise CaseError(
            f"{case.source}: [hopper] wall_friction = {case.wall_friction:g} deg is not < "
            f"[material] phi = {case.phi:g} deg: with fully mobilised wall friction the "
            "wall is a failure plane and the 2D model has no static solution (use "
            "[model] wall_law = \"regularised\")")
    if case.wall_friction > case.phi - FRICTION_MARGIN:
        return [(f"wall_friction = {case.wall_friction:g} deg is within "
                 f"{FRICTION_MARGIN:g} deg of phi = {case.phi:g} deg: a static solution with "
                 "fully mobilised friction may not exist")]
    return []
