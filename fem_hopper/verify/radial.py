"""Check 8: the radial stress field against limits, residuals and a printed criterion.

None of these uses the shooting's own equations as its reference:

* narrow-wedge limits derived by hand: a rough wall carries the weight by
  friction, S_n = theta_w / tan(mu) (1 + O(theta_w)); a smooth wall gives
  S_n -> (1 + sin phi)/(3 sin phi - 1) + O(theta_w^2); the observed orders are
  measured;
* the equilibrium of the field rebuilt in Cartesian (wedge) or cylindrical
  (cone) components, by central finite differences, and its Mohr-Coulomb yield
  residual there (the ODEs were derived in polar coordinates);
* the vertical balance of the whole sector: weight against wall and arc tractions;
* Jenike's limiting cone half angle from the ODE against the closed form printed
  by Leung et al. (2019), for phi > 30 deg (at phi = 30 the zero-axis-stress
  solution starts on the singular line cos 2chi = -sin phi, and phi < 30 puts it
  past that line: no check is possible there, and none is claimed);
* the wedge's kinematic mass-flow limit (sigma_1 at 45 deg from the wall normal
  somewhere in the section) found on the numerical field against tan mu = sin phi;
* the convergence of S_n with the RK4 steps (order 4);
* the 2D model in steady discharge, plane wedges and axisymmetric cones, against
  the field of its geometry: the mean wall pressure over a window above the
  outlet corner, where the section is (nearly) fully plastic.

Normalised units (gamma = 1), compression positive.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import simpson
from scipy.optimize import brentq

from ..case import case_from_dict
from ..post.wall_forces import segment_forces
from ..run import model_for, run
from ..studies.compare import plastic_fraction_in
from ..theory.radial import closed_form_cone_limit, cone_limit, radial_field
from .common import observed_order
from .rows import Recorder

RESIDUAL_CASES = (("wedge", 15.0, 30.0, 40.0), ("wedge", 30.0, 20.0, 30.0),
                  ("cone", 20.0, 20.0, 40.0))
CONE_LIMIT_PHI = (35.0, 40.0, 45.0)
CONE_LIMIT_MU = (10.0, 20.0, 25.0, 30.0)


def cartesian(field, x, z):
    """sigma_xx, sigma_zz, sigma_xz, sigma_hoop of the field at (x, z) (gamma = 1)."""
    r, t = np.hypot(x, z), np.arctan2(x, z)
    s_r, s_t, s_rt, s_h = (r * v for v in field.stresses(t))
    c, s = np.cos(t), np.sin(t)
    sxx = s_r * s * s + s_t * c * c + 2 * s_rt * s * c
    szz = s_r * c * c + s_t * s * s - 2 * s_rt * s * c
    sxz = (s_r - s_t) * s * c + s_rt * (c * c - s * s)
    return sxx, szz, sxz, s_h


def residuals(field, delta=1e-4, n=9):
    """(max equilibrium residual / gamma, max yield residual / mean stress) at n^2
    interior points, r in [1, 2], |theta| < 0.9 theta_w, by central differences."""
    tw = math.radians(field.theta_w)
    r, t = np.meshgrid(np.linspace(1, 2, n), np.linspace(-0.9 * tw, 0.9 * tw, n))
    if field.geometry == "cone":   # rho > 0: one half-plane, off the axis
        t = np.abs(t) + 0.05 * tw
    x, z = r * np.sin(t), r * np.cos(t)
    d = delta

    def grad(i, dx, dz):
        return (cartesian(field, x + dx, z + dz)[i] - cartesian(field, x - dx, z - dz)[i]) / (2 * d)

    sxx, szz, sxz, sh = cartesian(field, x, z)
    ex = grad(0, d, 0) + grad(2, 0, d)
    ez = grad(2, d, 0) + grad(1, 0, d) + 1.0
    if field.geometry == "cone":
        ex = ex + (sxx - sh) / x
        ez = ez + sxz / x
    A = math.sin(math.radians(field.phi))
    p = 0.5 * (sxx + szz)
    f = np.hypot(0.5 * (sxx - szz), sxz) - A * p
    return float(max(np.abs(ex).max(), np.abs(ez).max())), float((np.abs(f) / p).max())


def vertical_balance(field):
    """(wall + arc - weight) / weight of the sector r < 1 (per unit thickness, or
    per radian of azimuth for the cone), Simpson's rule on the RK4 nodes."""
    tw = math.radians(field.theta_w)
    tan_mu = math.tan(math.radians(field.wall_friction))
    th = field.theta
    s_r, _, s_rt, _ = field.stresses(th)
    down = s_r * np.cos(th) - s_rt * np.sin(th)   # arc traction pushing down, per r
    wall_up = field.S_n * (math.sin(tw) + tan_mu * math.cos(tw))
    if field.geometry == "wedge":
        # two walls of int r dr = 1/2, the arc from -theta_w to theta_w, weight theta_w
        wall, arc, weight = wall_up, 2 * simpson(down, x=th), tw
    else:
        # per radian of azimuth: wall area r sin(theta_w) dr, arc r^2 sin(theta) d theta
        wall = wall_up * math.sin(tw) / 3
        arc = simpson(down * np.sin(th), x=th)
        weight = (1 - math.cos(tw)) / 3
    return (wall - arc - weight) / weight


def max_chi(theta_w, mu, phi):
    """Largest angle of sigma_1 from e_theta over the wedge section [deg]."""
    f = radial_field(theta_w, mu, phi)
    return float(np.degrees(f.chi.max())) if f.exists else math.nan


# steady discharge of the 2D model against the radial field: (theta_w, mu, phi), the
# two compare examples whose sections near the outlet are the most plastic, and three
# cones in mass flow (Jenike's limits 44.8, 27.6 and 38.2 deg) that no setting of the
# model was chosen on
DISCHARGE_CASES = ((15.0, 30.0, 40.0), (30.0, 30.0, 40.0))
DISCHARGE_CONES = ((10.0, 30.0, 40.0), (15.0, 20.0, 35.0), (25.0, 12.0, 38.0))
WINDOW = (1.2, 3.0)
# the cones' steady discharge: u1_bar = 60 in 60 increments (their window's ratio
# moves by less than 4 % from u1_bar = 30 to 60, where at 15 the wide cone's passive
# zone is still climbing through it), on half the default element size, (z2 - z1)/48:
# on the default mesh the wide cone reads 1.110 (its window 85 % plastic), on half
# of it 1.079, so the default mesh's discretisation error is of the bar's size there
CONE_U1_BAR, CONE_STEPS, CONE_H = 60.0, 60, 4.0 / 48


def discharge_against_radial(theta_w, mu, phi, h=None, u1_bar=15.0, steps=60,
                             shape="wedge"):
    """(2D mean wall pressure / the radial field's over WINDOW, 2D plastic fraction there)
    at u1_bar, from a 2D run with the model's default settings (its discharge
    viscosity, 0.004, included: rate independent these runs stop early); ``shape``
    "wedge" (plane strain) or "cone" (axisymmetric), against that geometry's field."""
    case = case_from_dict({
        "hopper": {"shape": shape, "theta_w": theta_w, "wall_friction": mu, "z1": 1.0,
                   "z2": 5.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": phi, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": u1_bar, "steps": steps}, "model": {"kind": "2d"}})
    last = None
    for state, _, _ in run(case, model_for(case, h=h)):
        last = state
    a, b = WINDOW
    n2d = segment_forces(last.z_bar, last.sigma_n_bar, True, a, b, 1, theta_w)[2][0]
    f = radial_field(theta_w, mu, phi, shape)
    n_radial = f.sigma_n_over_gamma_z * (b * b - a * a) / 2 / math.cos(math.radians(theta_w))
    return n2d / n_radial, plastic_fraction_in(last.fields, WINDOW)


def _cone_rows(rec, cone, quick):
    """The axisymmetric 2D model's steady discharge against the cone's radial field
    (on h = 0.25 in the quick suite); the default mesh's ratio as a note (full)."""
    tw, mu, phi = cone
    h = 0.25 if quick else CONE_H
    ratio, plastic = discharge_against_radial(tw, mu, phi, h, CONE_U1_BAR, CONE_STEPS, "cone")
    name = f"2D cone {tw:g}/{mu:g}/{phi:g}, u1_bar = {CONE_U1_BAR:g}, h = {h:.3g}"
    rec.add(name, "axisymmetric 2D mean wall pressure over 1.2 < z_bar < 3 / the cone's "
            "radial field's", ratio, 1.0, "radial.discharge_2d_cone")
    note = (f"{name}: 2D / radial mean wall pressure {ratio:.4f} with the section "
            f"{plastic:.0%} plastic there")
    if not quick:
        coarse, coarse_plastic = discharge_against_radial(tw, mu, phi, None, CONE_U1_BAR,
                                                          CONE_STEPS, "cone")
        note += (f"; on the default mesh (h = 0.167) {coarse:.4f}, "
                 f"{coarse_plastic:.0%} plastic")
    rec.notes.append(note)


def check_radial(thresholds, quick=False):
    rec = Recorder("8 radial stress field", thresholds)
    # narrow rough wedge: S_n tan(mu) / theta_w -> 1 at first order
    for mu, phi in ((20.0, 30.0), (30.0, 40.0)):
        tws = (0.25, 0.5, 1.0, 2.0)
        err = [radial_field(t, mu, phi).S_n * math.tan(math.radians(mu)) / math.radians(t) - 1
               for t in tws]
        name = f"wedge mu = {mu:g}, phi = {phi:g}"
        rec.add(name, "narrow rough wedge, theta_w = 0.25 deg: S_n tan(mu)/theta_w vs 1",
                1 + err[0], 1.0, "radial.narrow_limit")
        rec.add(name, "narrow rough wedge: observed order of S_n tan(mu)/theta_w - 1",
                observed_order(tws, np.abs(err)), 1.0, "radial.narrow_order")
    # narrow smooth wedge: S_n -> (1 + A)/(3A - 1) at second order
    for phi in (30.0, 40.0):
        A = math.sin(math.radians(phi))
        ref = (1 + A) / (3 * A - 1)
        tws = (1.0, 2.0, 4.0, 8.0)
        err = [radial_field(t, 0.0, phi).S_n / ref - 1 for t in tws]
        name = f"wedge mu = 0, phi = {phi:g}"
        rec.add(name, "narrow smooth wedge, theta_w = 1 deg: S_n vs (1 + sin phi)/(3 sin phi - 1)",
                1 + err[0], 1.0, "radial.narrow_limit")
        rec.add(name, "narrow smooth wedge: observed order of the S_n error",
                observed_order(tws, np.abs(err)), 2.0, "radial.smooth_order")
    for geometry, tw, mu, phi in RESIDUAL_CASES:
        f = radial_field(tw, mu, phi, geometry)
        name = f"{geometry} {tw:g}/{mu:g}/{phi:g}"
        eq, yf = residuals(f)
        rec.add(name, "equilibrium residual (Cartesian finite differences) / gamma", eq, 0.0,
                "radial.equilibrium", error=eq)
        rec.add(name, "yield residual |f| / mean stress", yf, 0.0, "radial.yield", error=yf)
        bal = vertical_balance(f)
        rec.add(name, "vertical balance of the sector: (walls - arc - weight)/weight", bal, 0.0,
                "radial.balance", error=abs(bal))
    for phi in CONE_LIMIT_PHI[1:2] if quick else CONE_LIMIT_PHI:
        for mu in CONE_LIMIT_MU:
            num, printed = cone_limit(mu, phi), closed_form_cone_limit(mu, phi)
            rec.add(f"cone mu = {mu:g}, phi = {phi:g}",
                    "Jenike's limiting half angle from the ODE vs Leung et al. eqs 5-6 [deg]",
                    num, printed, "radial.cone_limit", error=abs(num - printed))
    for phi in (30.0, 40.0):
        lim = brentq(lambda mu, p=phi: max_chi(30.0, mu, p) - 45.0, 5.0, phi - 1e-6,
                     xtol=1e-10)
        printed = math.degrees(math.atan(math.sin(math.radians(phi))))
        rec.add(f"wedge theta_w = 30, phi = {phi:g}",
                "kinematic mass-flow limit mu (sigma_1 at 45 deg) vs atan(sin phi) [deg]",
                lim, printed, "radial.kinematic_limit", error=abs(lim - printed))
    steps = (25, 50, 100, 200)
    ref = radial_field(15.0, 30.0, 40.0, steps=800).S_n
    err = [abs(radial_field(15.0, 30.0, 40.0, steps=n).S_n - ref) for n in steps]
    rec.add("wedge 15/30/40", "S_n at the default 200 RK4 steps vs 800", err[-1] / ref, 0.0,
            "radial.steps_error", error=err[-1] / ref)
    rec.add("wedge 15/30/40", "observed order of S_n in the RK4 step",
            observed_order([1 / n for n in steps], err), 4.0, "radial.steps_order")
    for tw, mu, phi in DISCHARGE_CASES:
        ratio, plastic = discharge_against_radial(tw, mu, phi, h=0.25 if quick else None)
        name = f"2D wedge {tw:g}/{mu:g}/{phi:g}, u1_bar = 15"
        rec.add(name, "2D mean wall pressure over 1.2 < z_bar < 3 / the radial field's",
                ratio, 1.0, "radial.discharge_2d")
        rec.notes.append(f"{name}: 2D / radial mean wall pressure {ratio:.4f} with the "
                         f"section {plastic:.0%} plastic there (not fully plastic: the "
                         "radial field is the limit of a fully plastic section)")
    for cone in DISCHARGE_CONES[:1] if quick else DISCHARGE_CONES:
        _cone_rows(rec, cone, quick)
    rec.notes.append("Jenike's cone limit is checked for phi > 30 deg only: at phi = 30 the "
                     "zero-axis-stress solution starts on the singular line cos 2chi = -sin phi "
                     "and below 30 it lies beyond it.")
    return rec
