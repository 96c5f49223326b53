"""The paper's slice-element solution for filling and every stage of discharge.

Normalised units throughout (gamma = E = 1, z in [1, N]); compression positive,
u (``w``) downward. docs/theory.md (Filling, Discharge) gives the equations:

* filling and stage 1: elastic E on [1, eta] below passive P' on [eta, N], eta
  from u^E(1; eta) = u1;
* stage 2: passive P'' on [1, xi], E on [xi, eta], P' on [eta, N], with eta(xi)
  the non-trivial root of k sigma_z^E(xi; eta) = sigma_x^E(xi; eta) and u1(xi)
  from the plastic-zone flow rule;
* stage 3: fully passive, once xi meets eta. The meeting point is where the
  E-zone stress path is tangent to the passive limit at eta.

Every transition is found by root finding, never assumed.

Example
-------
>>> from fem_hopper.theory.slice_theory import SliceTheory
>>> th = SliceTheory(nu=1/3, alpha1=3.0, k=3.0, N=15.0)
>>> round(th.eta_filling, 6), round(th.u1_first_passive, 6)
(14.385663, 1.142001)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.optimize import brentq

from ..errors import TheoryInvalidError
from .deformation import DeformationZone
from .elastic import CONE, WEDGE, ElasticBasis, elastic_solution, zone_matching
from .plastic import PlasticZone, top_passive_zone

_XTOL = 1e-13
# what an active outlet after filling breaks besides the zone sequence
_ACTIVE_OUTLET = {WEDGE: " and sigma_y leaves the intermediate position", CONE: ""}
# relative width of the band next to eta = xi where the gap quotient is linearised
NEAR_BAND = 1e-7


@dataclass(frozen=True)
class Snapshot:
    """The zones of one state, bottom first: a tuple of (za, zb, label, zone, u)."""

    u1: float
    stage: str
    parts: tuple
    eta: float = float("nan")
    xi: float = float("nan")

    def evaluate(self, z):
        """Profiles at the sorted points z: dict of u, sigma_z, sigma_x, sigma_y, zone."""
        z = np.asarray(z, dtype=float)
        out = {name: np.empty_like(z) for name in ("u", "sigma_z", "sigma_x", "sigma_y")}
        zone = np.empty(z.shape, dtype=object)
        for za, zb, label, part, ufun in self.parts:
            sel = (z >= za) & (z <= zb)
            if not sel.any():
                continue
            zs = z[sel]
            out["sigma_z"][sel] = part.sigma_z(zs)
            out["sigma_x"][sel] = part.sigma_x(zs)
            out["sigma_y"][sel] = part.sigma_y(zs)
            out["u"][sel] = ufun(zs)
            zone[sel] = label
        out["zone"] = zone
        return out

    def points(self, n=401):
        """n evenly spaced points on [1, N] plus both sides of every interface."""
        z = np.linspace(self.parts[0][0], self.parts[-1][1], n)
        cuts = [p[1] for p in self.parts[:-1]]
        return np.unique(np.concatenate([z, cuts]))


class SliceTheory:
    """Closed-form slice solution for one parameter set (normalised units).

    Parameters
    ----------
    nu, alpha1, k, N : float
        Poisson's ratio, wall factor, passive coefficient, z2/z1.
    psi : float
        Dilatancy angle [deg] of the plastic potential (0: isochoric flow).
    plasticity : bool
        False gives the pure elastic closed form.
    deformation : bool
        Plastic-zone displacements from the paper's deformation theory
        (:mod:`fem_hopper.theory.deformation`, psi = 0 only) instead of the flow
        rule. The stresses are the same; w, sigma_y and u1(xi) differ. The
        plane wedge only.
    S : int
        1 for the plane wedge, 2 for the cone (``[hopper] shape``): the slice's
        area grows as z^S.
    """

    def __init__(self, nu, alpha1, k, N, psi=0.0, plasticity=True, deformation=False,
                 S=WEDGE):
        self.nu, self.alpha1, self.k, self.N, self.S = nu, alpha1, k, N, S
        s = math.sin(math.radians(psi))
        self.M = (1 + s) / (1 - s)
        self.plasticity = plasticity
        if deformation and psi != 0:
            raise TheoryInvalidError(
                f"deformation theory needs psi = 0 (it has no dilatancy), got psi = {psi:g}")
        if deformation and S != WEDGE:
            raise TheoryInvalidError("deformation theory is the plane wedge's (S = 1), "
                                     f"got S = {S}")
        self.deformation = deformation
        self.basis = ElasticBasis(nu, alpha1, S)
        self.top = top_passive_zone(alpha1, k, N, nu, self.M, S)
        if plasticity and nu * (1 + k) < 1:
            raise TheoryInvalidError(
                f"slice theory invalid: k = {k:.6g} < (1 - nu)/nu = {(1 - nu) / nu:.6g}, "
                f"the outlet is active after filling{_ACTIVE_OUTLET[S]} (use the 1D FE model)")

    @classmethod
    def from_case(cls, case) -> SliceTheory:
        return cls(case.nu, case.alpha1, case.k, case.N, case.psi, case.plasticity,
                   case.deformation_theory, case.S)

    def _plastic(self, zone, z0, u0, z_end):
        """(part, u) of a plastic zone anchored at w(z0) = u0, wanted up to z_end."""
        if self.deformation:
            part = DeformationZone(zone, z0, u0, z_end)
            return part, part.u
        return zone, lambda z: zone.u_from(z0, u0, z)

    # -- elastic zone below P' -------------------------------------------------
    def elastic_below(self, eta):
        """E zone continuous in sigma_z and sigma_x with P' at eta."""
        s = float(self.top.sigma_z(eta))
        return zone_matching(self.basis, eta, s, self.k * s)

    def _yield_gap(self, z, eta):
        """k sigma_z^E - sigma_x^E at z for the E zone ending at eta (>= 0 inside)."""
        e = self.elastic_below(eta)
        return self.k * float(e.sigma_z(z)) - float(e.sigma_x(z))

    def _tangency(self, eta):
        e = self.elastic_below(eta)
        return self.k * float(e.dsigma_z(eta)) - float(e.dsigma_x(eta))

    def _gap_quotient(self, eta, xi):
        # divide out the trivial root eta = xi; its limit there is -tangency(xi).
        # Within NEAR_BAND xi the division cancels digits: there take the straight
        # line from the limit to the band edge, so that f stays continuous
        band = NEAR_BAND * xi
        d = eta - xi
        if d < band:
            f0 = -self._tangency(xi)
            return f0 + (self._yield_gap(xi, xi + band) / band - f0) * (d / band)
        return self._yield_gap(xi, eta) / d

    def eta_of_xi(self, xi):
        """Lower end of P' when the outlet passive zone P'' reaches xi."""
        if self._gap_quotient(xi, xi) >= 0:
            return xi  # at or past the tangency: P'' and P' have met
        return brentq(self._gap_quotient, xi, self.N, args=(xi,), xtol=_XTOL)

    # -- transitions -----------------------------------------------------------
    @cached_property
    def eta_first_passive(self):
        """eta when the outlet first yields passively (end of stage 1)."""
        if self._gap_quotient(1.0, 1.0) >= 0:
            raise TheoryInvalidError("slice theory invalid: the outlet is passive at once")
        return self.eta_of_xi(1.0)

    @cached_property
    def u1_first_passive(self):
        """u1_bar at which the outlet first yields passively."""
        return float(self.elastic_below(self.eta_first_passive).u(1.0))

    @cached_property
    def eta_filling(self):
        """eta at the end of filling (u1 = 0)."""
        if self.u1_first_passive <= 0:
            raise TheoryInvalidError(
                "slice theory invalid: the outlet yields passively during filling")
        return self.eta_of_u1_stage1(0.0)

    def eta_of_u1_stage1(self, u1):
        return brentq(lambda eta: float(self.elastic_below(eta).u(1.0)) - u1,
                      self.eta_first_passive, self.N, xtol=_XTOL)

    @cached_property
    def xi_fully_passive(self):
        """Where P'' meets P': the E-zone stress path is tangent to the limit."""
        return brentq(self._tangency, 1.0, self.eta_first_passive, xtol=_XTOL)

    @cached_property
    def u1_fully_passive(self):
        """u1_bar at which the hopper becomes fully passive."""
        return self.u1_of_xi(self.xi_fully_passive, self.xi_fully_passive)

    # -- stage 2 ---------------------------------------------------------------
    def _bottom_zone(self, xi, e):
        s = float(e.sigma_z(xi))
        return PlasticZone(self.alpha1, self.k, xi, s, self.nu, self.M, self.S)

    def u1_of_xi(self, xi, eta=None):
        """Outlet displacement when P'' reaches xi (integrating down from xi)."""
        eta = self.eta_of_xi(xi) if eta is None else eta
        e = self.elastic_below(eta)
        bottom, ue = self._bottom_zone(xi, e), float(e.u(xi))
        if self.deformation:
            return DeformationZone(bottom, xi, ue, 1.0, dense=False).u_end
        return float(bottom.u_from(xi, ue, 1.0))

    @cached_property
    def stage2_table(self):
        """(xi, eta, u1) on a grid through stage 2, for bracketing and peaks."""
        xi = 1.0 + (self.xi_fully_passive - 1.0) * np.linspace(0, 1, 41) ** 1.5
        eta = np.array([self.eta_of_xi(x) for x in xi[:-1]] + [self.xi_fully_passive])
        u1 = np.array([self.u1_of_xi(x, h) for x, h in zip(xi, eta)])
        u1[0] = self.u1_first_passive
        return xi, eta, u1

    def xi_of_u1(self, u1):
        xi, _, u = self.stage2_table
        i = int(np.clip(np.searchsorted(u, u1), 1, len(u) - 1))
        lo, hi = xi[i - 1], xi[i]
        if self.deformation:
            # each u1(xi) is an ODE solve: narrow the table bracket around the
            # log-linear guess first (u1 grows like a power of xi)
            t = math.log(u1 / u[i - 1]) / math.log(u[i] / u[i - 1])
            guess, d = lo + t * (hi - lo), 0.02 * (hi - lo)
            a, b = max(lo, guess - d), min(hi, guess + d)
            if (self.u1_of_xi(a) - u1) * (self.u1_of_xi(b) - u1) < 0:
                lo, hi = a, b
        return brentq(lambda x: self.u1_of_xi(x) - u1, lo, hi, xtol=_XTOL)

    # -- states ----------------------------------------------------------------
    def snapshot(self, u1: float) -> Snapshot:
        """The zones at outlet displacement u1_bar >= 0."""
        if not self.plasticity:
            e = elastic_solution(self.basis, self.N, u1)
            return Snapshot(u1, "filling" if u1 == 0 else "discharge-1",
                            ((1.0, self.N, "elastic", e, e.u),))
        if u1 <= self.u1_first_passive:
            return self._two_zone(u1)
        if u1 < self.u1_fully_passive:
            xi = self.xi_of_u1(u1)
            return self._three_zone(xi, self.eta_of_xi(xi), u1)
        return self._fully_passive(u1)

    def _two_zone(self, u1):
        eta = self.eta_of_u1_stage1(u1) if u1 > 0 else self.eta_filling
        e = self.elastic_below(eta)
        top, u_top = self._plastic(self.top, eta, float(e.u(eta)), self.N)
        return Snapshot(u1, "filling" if u1 == 0 else "discharge-1", (
            (1.0, eta, "elastic", e, e.u),
            (eta, self.N, "passive", top, u_top)),
            eta=eta)

    def _three_zone(self, xi, eta, u1):
        e = self.elastic_below(eta)
        bottom, u_bottom = self._plastic(self._bottom_zone(xi, e), xi, float(e.u(xi)), 1.0)
        top, u_top = self._plastic(self.top, eta, float(e.u(eta)), self.N)
        return Snapshot(u1, "discharge-2", (
            (1.0, xi, "passive", bottom, u_bottom),
            (xi, eta, "elastic", e, e.u),
            (eta, self.N, "passive", top, u_top)),
            eta=eta, xi=xi)

    def _fully_passive(self, u1):
        top, u_top = self._plastic(self.top, 1.0, u1, self.N)
        return Snapshot(u1, "discharge-3", ((1.0, self.N, "passive", top, u_top),))

