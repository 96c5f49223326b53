"""What the closed-form theories say of a case before any run.

``derived(case)`` is the case's own algebra (:meth:`fem_hopper.case.Case.derived`)
plus the design-code loads (EN 1991-4), the radial stress field and the flow
pattern it predicts; ``fem-hopper check`` prints it and
``summary.json`` stores it under ``derived``. Normalised units, compression
positive.

Example
-------
>>> from fem_hopper.case import case_from_dict
>>> from fem_hopper.theory.derived import derived
>>> case = case_from_dict({
...     "hopper": {"theta_w": 30.0, "wall_friction": 20.0, "z1": 1.0, "z2": 5.0},
...     "material": {"E": 1.0, "nu": 1/3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0}})
>>> d = derived(case)
>>> d["theory_valid"], d["en1991_4"]["steep"]
(True, True)
"""

from __future__ import annotations

import math

from ..case import Case
from .en1991 import en_loads
from .kinematics import flow_pattern
from .radial import radial_summary


def en_loads_of(case: Case) -> dict:
    """EN 1991-4 coefficients as a dict, or {"error": why} where they do not exist."""
    try:
        return en_loads(case.theta_w, case.wall_friction, case.phi, S=case.S).as_dict()
    except ValueError as exc:
        return {"error": str(exc)}


def derived(case: Case) -> dict:
    """Derived quantities of ``case`` for ``check`` and ``summary.json``.

    Besides the case's own: ``en1991_4``, ``radial_stress_field`` (the exact
    passive field of converging flow, :mod:`fem_hopper.theory.radial`) and
    ``flow_pattern`` (mass or funnel flow by its kinematics), each of the case's
    shape (a wedge's or a cone's).
    """
    th, mu, phi = case.theta_w, case.wall_friction, case.phi
    return {**case.derived(), "en1991_4": en_loads_of(case),
            "radial_stress_field": radial_summary(th, mu, phi, case.shape),
            "flow_pattern": flow_pattern(th, mu, phi, case.shape)}


def flow_warning(case: Case) -> str:
    """A one-line warning when the case is outside mass flow, else ""."""
    fp = flow_pattern(case.theta_w, case.wall_friction, case.phi, case.shape)
    if fp["mass_flow"]:
        return ""
    if case.shape == "cone" and case.wall_friction > case.phi:
        return (f"wall_friction = {case.wall_friction:g} deg > phi = {case.phi:g} deg: no "
                "radial stress field and no Jenike limit for the cone (the wall condition "
                "has no passive root), so mass flow is not established; the slice theory "
                "assumes the material slides along the whole wall")
    if case.shape == "cone" and math.isnan(fp["limit_theta_w"]):
        return (f"phi = {case.phi:g} deg is not above 19.47 deg (sin phi = 1/3): Jenike's "
                "cone criterion gives no limiting half-angle there, so mass flow is not "
                "established; the slice theory assumes the material slides along the whole "
                "wall")
    if case.shape == "cone":
        return (f"theta_w = {case.theta_w:g} deg is not below Jenike's limiting cone "
                f"half-angle {fp['limit_theta_w']:.4g} deg (wall_friction {case.wall_friction:g}"
                f" deg, phi {case.phi:g} deg): outside mass flow by the cone's radial stress "
                "field (funnel flow); the slice theory assumes the material slides along the "
                "whole wall")
    return (f"wall_friction = {case.wall_friction:g} deg is not below "
            f"{fp['limit_wall_friction']:.4g} deg (tan(mu) = sin(phi), phi = {case.phi:g} deg): "
            "outside mass flow by the radial stress field's kinematics, the material at the "
            "wall would not slide (funnel flow); the slice theory and the 2D model assume it "
            "slides along the whole wall")
