"""Mass or funnel flow from the radial stress field (plane wedge or cone).

Wedge, Jenike's kinematic criterion: the velocity of coaxial isochoric flow on the
radial stress field (:mod:`fem_hopper.theory.radial`) must point inwards across
the whole section; it does while the major principal stress is within 45 deg of
e_theta everywhere, i.e. tan(mu) < sin(phi) in plane flow, whatever theta_w.

Cone, Jenike's limiting half-angle: the cone's radial field exists with a
positive axis stress only below theta_c = 90 - acos((1 - sin phi)/(2 sin phi))/2
- omega (:func:`fem_hopper.theory.radial.closed_form_cone_limit`, which the
field's own ODE meets as its axis stress falls to zero), so mass flow needs
theta_w < theta_c.

Example
-------
>>> from fem_hopper.theory.kinematics import flow_pattern
>>> fp = flow_pattern(30.0, 20.0, 40.0)       # tan 20 = 0.36 < sin 40 = 0.64
>>> fp["mass_flow"], round(fp["limit_wall_friction"], 2)
(True, 32.73)
>>> cone = flow_pattern(30.0, 20.0, 40.0, "cone")   # theta_c = 27.0 deg
>>> cone["mass_flow"], round(cone["limit_theta_w"], 2), round(cone["limit_wall_friction"], 2)
(False, 26.99, 17.78)
"""

from __future__ import annotations

import math

import numpy as np

from .radial import RadialField, closed_form_cone_limit, cone_fan_angle, radial_field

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


def flow_pattern(theta_w: float, wall_friction: float, phi: float,
                 shape: str = "wedge") -> dict:
    """Mass or funnel flow of a plane wedge hopper (Jenike's kinematic criterion),
    or of a cone (:func:`cone_flow_pattern`) when ``shape`` is "cone".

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
    if shape == "cone":
        return cone_flow_pattern(theta_w, wall_friction, phi)
    limit = math.degrees(math.atan(math.sin(math.radians(phi))))
    out = {"criterion": "plane flow, kinematic: radial velocity inwards across the section "
                        "(tan(mu) < sin(phi))",
           "limit_wall_friction": limit}
    field = radial_field(theta_w, wall_friction, phi)
    if not field.exists:
        return dict(out, mass_flow=False, max_chi=math.nan, wall_velocity=0.0)
    return dict(out, mass_flow=mass_flow(field), max_chi=float(np.degrees(field.chi.max())),
                wall_velocity=float(velocity_factor(field)[-1]))


def cone_flow_pattern(theta_w: float, wall_friction: float, phi: float) -> dict:
    """Mass or funnel flow of a cone: theta_w below Jenike's limiting half-angle.

    The keys of :func:`flow_pattern`, and ``limit_theta_w`` [deg], theta_c at this
    mu and phi; ``limit_wall_friction`` is the mu at which theta_c falls to theta_w
    (0 where even a smooth wall is past it); ``max_chi`` [deg] is that of the
    cone's field; ``wall_velocity`` is nan (the wedge's velocity integral does not
    carry over to the cone's field). Where phi <= 19.47 deg the criterion gives no
    limit (nan) and the cone is not called mass flow.
    """
    limit = closed_form_cone_limit(wall_friction, phi)
    field = radial_field(theta_w, wall_friction, phi, "cone")
    max_chi = float(np.degrees(field.chi.max())) if field.exists else math.nan
    return {"criterion": "cone, Jenike's limiting half-angle: theta_w < theta_c = 90 - "
                         "acos((1 - sin phi)/(2 sin phi))/2 - omega",
            "limit_wall_friction": _cone_limit_wall_friction(theta_w, phi),
            "limit_theta_w": limit, "mass_flow": bool(theta_w < limit), "max_chi": max_chi,
            "wall_velocity": math.nan}


def _cone_limit_wall_friction(theta_w, phi):
    """The mu [deg] whose limiting cone half-angle is theta_w: omega(mu) = T with T =
    fan - theta_w. omega = (mu + b)/2 with sin mu = sin(phi) sin b, so mu = 2T - b and
    sin(2T - b) = sin(phi) sin b, i.e. tan b = sin 2T / (sin phi + cos 2T). 0 where even
    a smooth wall is past theta_w, phi where no wall below phi is, nan where the
    criterion gives no limit."""
    fan = cone_fan_angle(phi)
    if math.isnan(fan):
        return math.nan
    T = math.radians(fan - theta_w)
    if T <= 0:
        return 0.0
    if T >= math.radians(0.5 * (phi + 90.0)):   # omega(phi), the largest omega there is
        return phi
    mu = math.degrees(2 * T - math.atan2(math.sin(2 * T),
                                         math.sin(math.radians(phi)) + math.cos(2 * T)))
    return min(mu, phi)
