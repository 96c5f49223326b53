"""Plastic zones of the slice model (docs/theory.md, Plastic zones).

In a plastic zone sigma_x = kappa sigma_z (kappa = k passive, 1/k active) and the
equilibrium ODE z sigma_z' + S (1 - alpha1 kappa) sigma_z = -z (S = 1 wedge, 2
cone) is solved through an anchor point (z0, s0):

    sigma_z(z) = s0 (z/z0)^(m+1) - z expm1(m ln(z/z0))/m,     m = S alpha1 kappa - (S + 1),

which is the closed form C z^(m+1) + z/m written so that m -> 0 gives the
logarithmic case z (C - ln z) without cancellation.

The displacement follows from compatibility with the plastic strain ratio of a
Mohr-Coulomb potential with dilatancy psi (fixed principal axes, no unloading),
M = (1 + sin psi)/(1 - sin psi): in a passive zone eps_z^p = -S M eps_x^p, in
an active one eps_x^p = -(M/S) eps_z^p (in the cone both the radial and the hoop
planes of the pyramid's edge flow, equally). That gives the linear ODE

    u' + (a/z) u = eps_z^e + a eps_x^e,     a = S M (passive), S/M (active),

so z^a u(z) = z0^a u(z0) + c_M * integral_{z0}^{z} s^a sigma_z(s) ds. For psi = 0
this is the volumetric identity (z^S u)' = z^S eps_v^e.

Example
-------
>>> from fem_hopper.theory.plastic import PlasticZone
>>> zone = PlasticZone(alpha1=3.0, kappa=3.0, z0=15.0, s0=0.0, nu=1/3, M=1.0)
>>> round(float(zone.sigma_z(1.0)), 6)   # (1/7)(1 - 15^-7)
0.142857
>>> PlasticZone(alpha1=3.0, kappa=3.0, z0=15.0, s0=0.0, nu=1/3, S=2).m   # 2 alpha1 k - 3
15.0
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .elastic import WEDGE, compliance, third_stress

_GL_X, _GL_W = np.polynomial.legendre.leggauss(64)


@dataclass(frozen=True)
class PlasticZone:
    """A plastic zone anchored at (z0, s0): sigma_x = kappa sigma_z."""

    alpha1: float
    kappa: float
    z0: float
    s0: float
    nu: float
    M: float = 1.0
    S: int = WEDGE

    @property
    def m(self):
        return self.S * self.alpha1 * self.kappa - (self.S + 1)

    @property
    def passive(self):
        return self.kappa >= 1

    def sigma_z(self, z):
        z = np.asarray(z, dtype=float)
        m = self.m
        t = np.log(z / self.z0)
        part = -z * t if m == 0 else -z * np.expm1(m * t) / m
        return self.s0 * np.exp((m + 1) * t) + part

    def sigma_x(self, z):
        return self.kappa * self.sigma_z(z)

    def sigma_y(self, z):
        # the wedge: eps_y^p = 0 while sigma_y is intermediate, so plane-strain
        # elasticity holds; the cone: the hoop stress, equal to sigma_x
        sz = self.sigma_z(z)
        return third_stress(self.nu, self.S, sz, self.kappa * sz)

    def dsigma_z(self, z):
        z = np.asarray(z, dtype=float)
        return ((self.m + 1) * self.sigma_z(z) - z) / z

    def stationary_z(self):
        """z where sigma_z' = 0, i.e. (m + 1) sigma_z = z, or nan if there is none.

        From the closed form, (z/z0)^m = 1 / ((m + 1)(1 - m s0/z0)); for m -> 0
        this tends to ln(z/z0) = s0/z0 - 1.
        """
        m, r = self.m, self.s0 / self.z0
        if abs(m) < 1e-12:
            return self.z0 * np.exp(r - 1.0)
        q = (m + 1) * (1 - m * r)
        return self.z0 * q ** (-1.0 / m) if q > 0 else float("nan")

    @property
    def flow_ratio(self):
        """Exponent a of the displacement ODE (z^a u)' = z^a c_M sigma_z."""
        return self.S * self.M if self.passive else self.S / self.M

    @property
    def c_M(self):
        """(eps_z^e + a eps_x^e)/sigma_z for the zone's fixed stress ratio."""
        Azz, Azx, Axz, Axx = compliance(self.nu, self.S)
        a, kap = self.flow_ratio, self.kappa
        return (Azz + Azx * kap) + a * (Axz + Axx * kap)

    def moment(self, za, zb, a):
        """integral_{za}^{zb} s^a sigma_z(s) ds (closed form, quadrature near m = 0)."""
        m = self.m
        if abs(m) < 1e-6:
            return self._moment_quadrature(za, zb, a)
        A = self.s0 * self.z0 ** -(m + 1)
        B = self.z0 ** -m / m

        def prim(s):
            return (A - B) * s ** (a + m + 2) / (a + m + 2) + s ** (a + 2) / (m * (a + 2))
        return prim(zb) - prim(za)

    def _moment_quadrature(self, za, zb, a):
        zb = np.asarray(zb, dtype=float)
        half = 0.5 * (zb - za)
        s = half[..., None] * _GL_X + 0.5 * (zb + za)[..., None]
        return half * np.sum(_GL_W * s ** a * self.sigma_z(s), axis=-1)

    def u_from(self, z_start, u_start, z):
        """Displacement at z, integrating the flow ODE from (z_start, u_start)."""
        a = self.flow_ratio
        z = np.asarray(z, dtype=float)
        return (z_start ** a * u_start + self.c_M * self.moment(z_start, z, a)) / z ** a


def top_passive_zone(alpha1, k, N, nu, M=1.0, S=WEDGE):
    """The passive zone reaching the free surface: sigma_z(N) = 0."""
    return PlasticZone(alpha1=alpha1, kappa=k, z0=N, s0=0.0, nu=nu, M=M, S=S)
