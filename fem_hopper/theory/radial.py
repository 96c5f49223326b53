"""The radial stress field: the exact plasticity solution of converging flow.

Jenike's radial stress field (Jenike 1961; Sokolovskii; Nedderman, *Statics and
Kinematics of Granular Materials*, 1992): a cohesionless Mohr-Coulomb material
(phi) at yield everywhere in a wedge (plane strain) or a cone (axisymmetric,
Haar-von Karman: the hoop stress is the major principal stress), half angle
theta_w, wall friction mu fully mobilised against the material sliding down,
with the stresses gamma r times functions of the polar angle alone (r from the
apex). It is the field near the outlet of a mass-flow hopper, and the reference
the slice theory's vertical-flow assumption is held against. **Compression
positive.**

Notes
-----
Polar coordinates (r, theta) with z up from the apex and theta from the axis;
e_r = (sin theta, cos theta), e_theta = (cos theta, -sin theta) in (x, z).
Gravity b = (0, -gamma) has b_r = -gamma cos theta, b_theta = gamma sin theta.
With sigma = -T (compression positive) equilibrium is div sigma = b:

    wedge:  d_r s_r + (1/r) d_t s_rt + (s_r - s_t)/r = b_r
            d_r s_rt + (1/r) d_t s_t + 2 s_rt / r = b_theta
    cone:   d_r s_r + (1/r) d_t s_rt + (2 s_r - s_t - s_h + s_rt cot theta)/r = b_r
            d_r s_rt + (1/r) d_t s_t + ((s_t - s_h) cot theta + 3 s_rt)/r = b_theta

(s_h the hoop stress). At yield, with p the mean in-plane stress, A = sin phi
and chi the angle of the major principal stress sigma_1 from e_theta
(positive towards -e_r):

    sigma_r = p (1 - A cos 2chi),  sigma_theta = p (1 + A cos 2chi),
    sigma_rtheta = -p A sin 2chi,  sigma_hoop = p (1 + A)  (cone),

and p = gamma r s(theta). Each d_r gives gamma s-terms, so the two equations
become two linear equations in s' and chi'. For the wedge their solution is::

    s'   = (sin(theta + 2chi) + s sin 2chi) / (cos 2chi + A),
    chi' = (cos theta + A cos(theta + 2chi) + s (1 - 2A cos 2chi - 3A^2))
           / (2 A s (cos 2chi + A));

for the cone, with c = -cos 2chi, S = -sin 2chi,
R1 = -cos theta - s (1 - 4A cos 2chi - A) + s A sin 2chi cot theta and
R2 = sin theta + 4 s A sin 2chi + 2 s A sin^2 chi cot theta,

    s' = (c R2 - S R1)/(c - A),  chi' = ((1 - A c) R1 - A S R2) / (2 A s (c - A)),

whose axis limit (chi ~ chi'(0) theta) is chi'(0) = (1 + s (1 - 5A))/(4 A s)
(the wedge's is (1 + s (1 - 3A))/(2 A s)). The axis is a line of symmetry:
chi(0) = 0 (sigma_1 horizontal, the passive state of converging flow) and
s'(0) = 0. At the wall the friction on the material points up the wall, so
sigma_rtheta = -tan(mu) sigma_theta, which puts sigma_1 at

    chi_w = omega = (mu + asin(sin mu / sin phi)) / 2

from the wall normal (the passive root; the same omega the 2D wall zones use).
The unknown axis value s0 = s(0) is found by shooting: the ODEs are integrated
by classical RK4 on ``steps`` equal steps, vectorised over all trial values, and
s0 is the root of chi(theta_w; s0) = omega, bracketed by a scan of ``SCAN``
values and polished by Newton with a complex-step derivative. Where the scan
has several roots (the cone just past Jenike's limit) the one at the largest
s0 is taken, the branch that continues the narrow-hopper solution.

Outputs: S_n = sigma_n/(gamma r) at the wall; sigma_n/(gamma z) = S_n / cos
theta_w along the wall (z = r cos theta_w); axis_sigma_z = sigma_zz/(gamma z)
on the axis = s0 (1 - A).

Limits (derived here, tested): a narrow rough wedge carries its weight by
wall friction, S_n = theta_w / tan(mu) (1 + O(theta_w)); with a smooth wall
(mu = 0) S_n -> (1 + A)/(3A - 1) with an O(theta_w^2) error (chi vanishes on
both sides, s varies by O(theta_w^2)).

The cone has a limiting half angle (Jenike's criterion): as s0 -> 0 the
solutions collapse onto one with sigma_1 at a fixed angle to the horizontal,
theta + chi = 90 - acos((1 - A)/(2A))/2, so the wall condition can be met with
zero stress on the axis only at theta_c = 90 - acos((1 - A)/(2A))/2 - omega,
the closed form printed by Leung et al., J. Pharm. Sci. 108 (2019) 464, eqs
5-6. :func:`cone_limit` computes it from the ODE. (Past theta_c a second root
at a larger s0 survives up to a fold a fraction of a degree higher.)

Example
-------
>>> from fem_hopper.theory.radial import radial_field
>>> f = radial_field(15.0, 30.0, 40.0)
>>> f.exists, round(f.S_n, 6), round(f.omega, 4)
(True, 0.434203, 40.5326)
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

import numpy as np

GEOMETRIES = ("wedge", "cone")
STEPS = 200
MAX_STEPS = 3200
# trial axis values s0, in units of max(theta_w, 0.05) (the narrow-wedge root is
# ~theta_w / tan mu): small enough that the smallest stays resolved by the RK4 steps
SCAN = np.geomspace(0.05, 2e4, 28)
SCAN_STEPS = 40        # the scan only brackets; Newton then uses the full steps
NEWTON_ITERATIONS = 20
NEWTON_TOL = 1e-13     # relative change of s0 (the RK4 error at 200 steps is ~1e-11)
COMPLEX_STEP = 1e-30


def wall_angle(wall_friction: float, phi: float) -> float:
    """omega [rad]: sigma_1 from the wall normal at a wall with friction fully
    mobilised in the passive state, (mu + asin(sin mu / sin phi))/2."""
    mu, p = math.radians(wall_friction), math.radians(phi)
    return 0.5 * (mu + math.asin(math.sin(mu) / math.sin(p)))


def _rhs(geometry, A, t, s, chi, m=np):
    """(s', chi') of the radial field at polar angle t (a float).

    ``m`` supplies cos and sin: numpy for arrays of trial values, cmath for one
    (possibly complex-step) trajectory; the formulas are the module Notes'.
    """
    c2, s2 = m.cos(2 * chi), m.sin(2 * chi)
    if geometry == "wedge":
        den = c2 + A
        ds = (m.sin(t + 2 * chi) + s * s2) / den
        dchi = (math.cos(t) + A * m.cos(t + 2 * chi) + s * (1 - 2 * A * c2 - 3 * A * A)) \
            / (2 * A * s * den)
        return ds, dchi
    if t == 0.0:   # the axis: sin 2chi cot theta -> 2 chi'(0), sin^2 chi cot theta -> 0
        sin2cot, sinsqcot = (1 + s * (1 - 5 * A)) / (2 * A * s), 0.0 * s
    else:
        cot = math.cos(t) / math.sin(t)
        sin2cot, sinsqcot = s2 * cot, m.sin(chi) ** 2 * cot
    c, S = -c2, -s2
    R2 = math.sin(t) + 4 * s * A * s2 + 2 * s * A * sinsqcot
    R1 = -math.cos(t) - s * (1 - 4 * A * c2 - A) + s * A * sin2cot
    return (c * R2 - S * R1) / (c - A), ((1 - A * c) * R1 - A * S * R2) / (2 * A * s * (c - A))


def _rk4(geometry, A, theta_w, s0, steps, m, keep=False):
    """Classical RK4 from the axis (s = s0, chi = 0) to theta_w.

    Returns (s_w, chi_w), or with ``keep`` the nodes (theta, s, chi, s', chi').
    A trajectory that meets the singular line cos 2chi = -A (where chi' is
    infinite) ends as nan.
    """
    h = theta_w / steps
    s, chi = s0, 0.0 * s0
    path = []
    for i in range(steps):
        t = i * h
        k1 = _rhs(geometry, A, t, s, chi, m)
        if keep:
            path.append((t, s, chi, *k1))
        k2 = _rhs(geometry, A, t + h / 2, s + h / 2 * k1[0], chi + h / 2 * k1[1], m)
        k3 = _rhs(geometry, A, t + h / 2, s + h / 2 * k2[0], chi + h / 2 * k2[1], m)
        k4 = _rhs(geometry, A, t + h, s + h * k3[0], chi + h * k3[1], m)
        s = s + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        chi = chi + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        if m is np:
            bad = ~(np.real(np.cos(2 * chi)) + A > 0)
            s, chi = np.where(bad, np.nan, s), np.where(bad, np.nan, chi)
        elif not (m.cos(2 * chi).real + A > 0):
            return (math.nan, math.nan) if not keep else None
    if keep:
        path.append((theta_w, s, chi, *_rhs(geometry, A, theta_w, s, chi, m)))
        return [np.array(col, dtype=float) for col in zip(*path)]
    return s, chi


def _scan(geometry, A, theta_w, trial, steps):
    """chi_w of every trial s0 (numpy, all at once; nan past the singular line)."""
    with np.errstate(all="ignore"):
        return _rk4(geometry, A, theta_w, trial, steps, np)[1]


def _chi_w(geometry, A, theta_w, s0, steps):
    """chi_w and d chi_w / d s0 of one trajectory (complex step: exact to round-off)."""
    z = complex(s0, COMPLEX_STEP * s0)
    try:
        chi = _rk4(geometry, A, theta_w, z, steps, cmath)[1]
    except (ZeroDivisionError, OverflowError, ValueError):
        return math.nan, math.nan
    if not isinstance(chi, complex):
        return math.nan, math.nan
    return chi.real, chi.imag / (COMPLEX_STEP * s0)


@dataclass(frozen=True)
class RadialField:
    """One radial stress field (compression positive; stresses per gamma r).

    ``S_n`` is sigma_n/(gamma r) at the wall, ``sigma_n_over_gamma_z`` the same
    per gamma z along the wall, ``axis_sigma_z`` sigma_zz/(gamma z) on the axis,
    ``omega`` the wall angle of sigma_1 in degrees; nan where no field exists.
    ``theta``, ``s``, ``chi`` (and their derivatives) sample the solution.
    """

    geometry: str
    theta_w: float
    wall_friction: float
    phi: float
    exists: bool
    s0: float
    S_n: float
    omega: float
    axis_sigma_z: float
    sigma_n_over_gamma_z: float
    theta: np.ndarray | None = None
    s: np.ndarray | None = None
    chi: np.ndarray | None = None
    ds: np.ndarray | None = None
    dchi: np.ndarray | None = None

    def stresses(self, theta):
        """(s_r, s_theta, s_rtheta, s_hoop) per gamma r at polar angles |theta|.

        The profile is a cubic Hermite interpolant of the RK4 nodes (with their
        ODE slopes), so it is smooth enough to be differentiated. s_rtheta is
        odd in theta; s_hoop is the cone's hoop stress (the wedge's sigma_yy is
        not a radial-field unknown and is returned as nan).
        """
        from scipy.interpolate import CubicHermiteSpline
        sign = np.sign(theta)
        a = np.abs(theta)
        s = CubicHermiteSpline(self.theta, self.s, self.ds)(a)
        chi = CubicHermiteSpline(self.theta, self.chi, self.dchi)(a)
        A = math.sin(math.radians(self.phi))
        s_r = s * (1 - A * np.cos(2 * chi))
        s_t = s * (1 + A * np.cos(2 * chi))
        s_rt = -sign * s * A * np.sin(2 * chi)
        s_h = s * (1 + A) if self.geometry == "cone" else np.full_like(s, np.nan)
        return s_r, s_t, s_rt, s_h

    def as_dict(self) -> dict:
        """The summary.json / check values."""
        return {"exists": self.exists, "S_n": self.S_n, "omega": self.omega,
                "axis_sigma_z": self.axis_sigma_z,
                "sigma_n_over_gamma_z": self.sigma_n_over_gamma_z}


def _root(geometry, A, theta_w, omega, steps):
    """s0 of the largest-s0 root of chi(theta_w; s0) = omega, or nan.

    A coarse scan (``SCAN_STEPS`` RK4 steps, all trial values at once) brackets
    the root; Newton on the full ``steps`` trajectory, with the complex-step
    derivative, polishes it inside the bracket (bisection where a Newton step
    would leave it).
    """
    trial = SCAN * max(theta_w, 0.05)
    chi = _scan(geometry, A, theta_w, trial, SCAN_STEPS)
    g = np.where(np.isfinite(chi), chi - omega, np.inf)
    change = np.flatnonzero((g[:-1] > 0) & (g[1:] <= 0))
    if change.size == 0:
        return math.nan
    j = change[-1]
    # one scan value either side: the coarse scan's root may sit a little off
    lo, hi = trial[max(j - 1, 0)], trial[min(j + 2, trial.size - 1)]
    x = float(trial[j] + (trial[j + 1] - trial[j]) * g[j] / (g[j] - g[j + 1])) \
        if math.isfinite(g[j]) else float(trial[j + 1])
    for _ in range(NEWTON_ITERATIONS):
        c, dc = _chi_w(geometry, A, theta_w, x, steps)
        if not math.isfinite(c):          # past the singular line: s0 too small
            lo = x
            x = 0.5 * (lo + hi)
            continue
        if c - omega > 0:
            lo = x
        else:
            hi = x
        new = x - (c - omega) / dc if dc != 0 else math.nan
        if abs(new - x) <= NEWTON_TOL * x:
            return new
        x = new if lo < new < hi else 0.5 * (lo + hi)
    return math.nan


def radial_field(theta_w: float, wall_friction: float, phi: float, geometry: str = "wedge",
                 steps: int = STEPS) -> RadialField:
    """The passive radial stress field for a hopper of half angle ``theta_w``.

    Angles in degrees; ``geometry`` "wedge" (plane strain) or "cone"
    (axisymmetric, Haar-von Karman). Returns a :class:`RadialField` whose
    ``exists`` is false (values nan) where no radial field satisfies the wall
    condition, among them every mu >= phi (the wall condition has no passive
    root there: sin mu / sin phi >= 1).
    """
    if geometry not in GEOMETRIES:
        raise ValueError(f"geometry {geometry!r} is not one of {', '.join(GEOMETRIES)}")
    nan = math.nan
    if wall_friction >= phi:
        return RadialField(geometry, theta_w, wall_friction, phi, False, nan, nan, nan, nan, nan)
    A = math.sin(math.radians(phi))
    tw = math.radians(theta_w)
    om = wall_angle(wall_friction, phi)
    # a root next to the trajectories that meet the singular line (omega close to
    # it, mu close to phi) needs finer steps: doubled up to MAX_STEPS
    while True:
        s0 = _root(geometry, A, tw, om, steps)
        path = _rk4(geometry, A, tw, s0, steps, math, keep=True) if math.isfinite(s0) else None
        if path is not None or steps >= MAX_STEPS:
            break
        steps *= 2
    if path is None:
        return RadialField(geometry, theta_w, wall_friction, phi, False, nan, nan,
                           math.degrees(om), nan, nan)
    t, s, chi, ds, dchi = path
    S_n = float(s[-1] * (1 + A * math.cos(2 * chi[-1])))
    return RadialField(geometry, theta_w, wall_friction, phi, True, float(s0), S_n,
                       math.degrees(om), float(s0 * (1 - A)), S_n / math.cos(tw),
                       t, s, chi, ds, dchi)


def cone_fan_angle(phi: float) -> float:
    """theta + chi of the cone's zero-axis-stress solution, 90 - acos((1 - sin phi)/(2 sin
    phi))/2 [deg]: the angle of sigma_1 to the horizontal that the cone solutions
    collapse onto; nan where sin phi <= 1/3 (phi <= 19.47 deg), where the acos has no
    argument in range."""
    A = math.sin(math.radians(phi))
    if (1 - A) / (2 * A) > 1:
        return math.nan
    return 90.0 - 0.5 * math.degrees(math.acos((1 - A) / (2 * A)))


def closed_form_cone_limit(wall_friction: float, phi: float) -> float:
    """Jenike's limiting cone half angle as printed by Leung et al. (2019), eqs 5-6 [deg]:
    :func:`cone_fan_angle` - omega; nan where sin phi <= 1/3 (phi <= 19.47 deg), where
    the form gives no limit, and where mu > phi, where omega does not exist (the wall
    condition has no passive root)."""
    if wall_friction > phi:
        return math.nan
    return cone_fan_angle(phi) - math.degrees(wall_angle(wall_friction, phi))


def cone_limit(wall_friction: float, phi: float, s0: float = 1e-9,
               rtol: float = 1e-12) -> float:
    """The cone half angle [deg] at which the radial field's axis stress falls to 0.

    Computed from the ODE, not the closed form: the cone equations are
    integrated adaptively (DOP853) from the axis with an axis stress ``s0`` -> 0,
    which resolves the thin layer at the axis, and theta_c is where chi = omega
    on that trajectory. nan if chi never reaches omega before 89.9 deg.
    """
    # SciPy's integrators cost half a second to import, and the wedge field and
    # ``fem-hopper check`` need none of them: only this cross-check of the cone
    from scipy.integrate import solve_ivp

    A = math.sin(math.radians(phi))
    om = wall_angle(wall_friction, phi)

    def f(t, y):
        return list(_rhs("cone", A, t, y[0], y[1], math))

    def hit(t, y):
        return y[1] - om

    # chi overshoots omega inside the thin axis layer and then falls: the limit
    # is the downward crossing
    hit.terminal, hit.direction = True, -1
    sol = solve_ivp(f, (0.0, math.radians(89.9)), [s0, 0.0], method="DOP853", rtol=rtol,
                    atol=1e-15, events=hit, dense_output=True)
    if not sol.t_events[0].size:
        return math.nan
    return math.degrees(float(sol.t_events[0][0]))


def radial_summary(theta_w: float, wall_friction: float, phi: float,
                   shape: str = "wedge") -> dict:
    """derived.radial_stress_field: the values of the hopper's own ``shape`` at the
    top level, the other geometry's beside them (under its name), the cone's with
    Jenike's limiting half angle (ODE and printed closed form) when phi > 30."""
    wedge = radial_field(theta_w, wall_friction, phi).as_dict()
    cone = radial_field(theta_w, wall_friction, phi, "cone").as_dict()
    if wall_friction < phi:
        cone["jenike_theta_c"] = cone_limit(wall_friction, phi) if phi > 30 else math.nan
        cone["jenike_theta_c_printed"] = closed_form_cone_limit(wall_friction, phi)
    if shape == "cone":
        return dict(cone, geometry="cone", wedge=wedge)
    return dict(wedge, geometry="wedge", cone=cone)
