"""Mass or funnel flow from the radial stress field's kinematics (plane wedge).

Jenike's kinematic criterion: the velocity of coaxial isochoric flow on the radial
stress field (:mod:`fem_hopper.theory.radial`) must point inwards across the whole
section; it does while the major principal stress is within 45 deg of e_theta
everywhere, i.e. tan(mu) < sin(phi) in plane flow, whatever theta_w.

Example
-------
>>> from fem_hopper.theory.kinematics import flow_pattern
>>> fp = flow_pattern(30.0, 20.0, 40.0)       # tan 20 = 0.36 < sin 40 = 0.64
>>> fp["mass_flow"], round(fp["limit_wall_friction"], 2)
(True, 32.73)
"""

from __future__ import annotations

import math

import numpy as np

from .radial import RadialField, radial_field

KINEMATIC_LIMIT_DEG = 45.0   # sigma_1 at 45 deg from e_theta: the radial velocity vanishes


def velocity_factor(field: RadialField) -> np.ndarray:
    """f(theta)/f(0) of the radial velocity v_r = -f(theta)/r of the wedge field.

    Coaxial isochoric flow (strain-rate axes on the stress axes) with a radial
    velocity v_r = -f/r has eps_rr = f/r^2, eps_tt = -f/r^2, eps_rt = -f'/(2 r^2),
    so tan 2(90 deg + chi) = -f'/(2 f): f'/f = -2 tan 2chi. f stays positive (the
    material moves inwards everywhere) only while chi < 45 deg; it reaches 0 there.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        rate = -2 * np.tan(2 * field.chi)
    ok = field.chi < math.radians(KINEMATIC_LIMIT_DEG)
    out = np.zeros_like(field.chi)
    if ok.all():
        h = np.diff(field.theta)
        out = np.exp(np.concatenate([[0.0], np.cumsum(0.5 * h * (rate[1:] + rate[:-1]))]))
    else:
        stop = int(np.argmin(ok))
        h = np.diff(field.theta[:stop])
        out[:stop] = np.exp(np.concatenate([[0.0], np.cumsum(0.5 * h * (rate[1:stop]
                                                                         + rate[:stop - 1]))]))
    return out


def mass_flow(field: RadialField) -> bool:
    """True where the field's velocity points inwards across the whole section
    (sigma_1 within 45 deg of e_theta everywhere, :func:`velocity_factor`)."""
    return bool(field.exists and np.degrees(field.chi.max()) < KINEMATIC_LIMIT_DEG)


def flow_pattern(theta_w: float, wall_friction: float, phi: float) -> dict:
    """Mass or funnel flow of a plane wedge hopper (Jenike's kinematic criterion).

    In plane flow the radial stress field exists for every theta_w < 90 deg, so
    existence bounds nothing; the bound is kinematic: the field's radial velocity
    (:func:`velocity_factor`) must point inwards across the whole section, which
    needs sigma_1 within 45 deg of e_theta everywhere (chi < 45 deg). chi grows
    monotonically from the axis to omega at the wall, so the condition is
    omega < 45 deg, i.e. tan(mu) < sin(phi), whatever theta_w. Returns
    ``criterion``, ``mass_flow``, ``limit_wall_friction`` [deg] (the mu at which
    it is lost at this phi), ``max_chi`` [deg] and ``wall_velocity`` (f at the
    wall over f on the axis; 0 where the velocity vanishes before the wall).
    """
    limit = math.degrees(math.atan(math.sin(math.radians(phi))))
    out = {"criterion": "plane flow, kinematic: radial velocity inwards across the section "
                        "(tan(mu) < sin(phi))",
           "limit_wall_friction": limit}
    field = radial_field(theta_w, wall_friction, phi)
    if not field.exists:
        return dict(out, mass_flow=False, max_chi=math.nan, wall_velocity=0.0)
    return dict(out, mass_flow=mass_flow(field), max_chi=float(np.degrees(field.chi.max())),
                wall_velocity=float(velocity_factor(field)[-1]))
