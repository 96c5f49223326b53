"""Elastic zone of the slice model: the general solution and the pure elastic problem.

All quantities are the paper's normalised ones (``_bar`` dropped): z in [1, N],
gamma = E = 1, compression positive, w (here ``u``) the downward displacement.
See docs/theory.md, The elastic zone.

The zone solution is

    sigma_z = C1 z^k1 + C2 z^k2 + p z + p1 z ln z
    sigma_x = C1 r1 z^k1 + C2 r2 z^k2 + q z + q1 z ln z,    r_i = (k_i + 1)/alpha1

with p1 = q1 = 0 away from the resonance D = 1 + a + b = 0, where k2 = 1 and the
particular solution needs the logarithm. The resonant form is used when
|D| < ``RESONANCE_TOL``; the general form is continuous with it to O(D).

Example
-------
>>> from fem_hopper.theory.elastic import ElasticBasis, elastic_solution
>>> basis = ElasticBasis(nu=1/3, alpha1=3.0)
>>> round(basis.k1, 6), round(basis.k2, 6), basis.p
(-2.302776, 1.302776, 2.5)
>>> zone = elastic_solution(basis, N=15.0, u1=0.0)
>>> bool(abs(zone.sigma_z(15.0)) < 1e-12 and abs(zone.u(1.0)) < 1e-12)
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

RESONANCE_TOL = 1e-6


@dataclass(frozen=True)
class ElasticBasis:
    """Roots and particular solution of the elastic-zone ODEs for (nu, alpha1)."""

    nu: float
    alpha1: float

    def __post_init__(self):
        nu, a1 = self.nu, self.alpha1
        c = (1 - nu * a1) / (1 - nu)
        d = nu / (1 - nu)
        a = 1 + c
        b = c - a1
        D = 1 + a + b
        disc = math.sqrt(a * a - 4 * b)
        object.__setattr__(self, "c", c)
        object.__setattr__(self, "d", d)
        object.__setattr__(self, "D", D)
        object.__setattr__(self, "resonant", abs(D) < RESONANCE_TOL)
        if self.resonant:
            k1, k2 = -3.0 / (1 + nu), 1.0
            q1 = -(1 + 2 * d) / (3 + c)
            p1 = (1 + c) * q1
            p, q = d + q1, 0.0
        else:
            k1, k2 = (-a - disc) / 2, (-a + disc) / 2
            # particular solution sigma = (p, q) z: 2p - alpha1 q = -1, p - (1+c) q = d
            det = -2 * (1 + c) + a1
            p = ((1 + c) + a1 * d) / det
            q = (2 * d + 1) / det
            p1 = q1 = 0.0
        for name, value in {"k1": k1, "k2": k2, "p": p, "q": q, "p1": p1, "q1": q1,
                                "r1": (k1 + 1) / a1, "r2": (k2 + 1) / a1}.items():
            object.__setattr__(self, name, value)

    def modes(self, z):
        """Homogeneous modes and particular parts at z (arrays broadcast).

        Returns ``(z^k1, z^k2, sz_p, sx_p)``.
        """
        z = np.asarray(z, dtype=float)
        lz = np.log(z)
        return (z ** self.k1, z ** self.k2,
                self.p * z + self.p1 * z * lz, self.q * z + self.q1 * z * lz)

    def mode_derivatives(self, z):
        """d/dz of :meth:`modes`."""
        z = np.asarray(z, dtype=float)
        lz = np.log(z)
        return (self.k1 * z ** (self.k1 - 1), self.k2 * z ** (self.k2 - 1),
                self.p + self.p1 * (lz + 1), self.q + self.q1 * (lz + 1))


@dataclass(frozen=True)
class ElasticZone:
    """One elastic zone: the basis and its two constants."""

    basis: ElasticBasis
    C1: float
    C2: float

    def sigma_z(self, z):
        m1, m2, sp, _ = self.basis.modes(z)
        return self.C1 * m1 + self.C2 * m2 + sp

    def sigma_x(self, z):
        b = self.basis
        m1, m2, _, xp = b.modes(z)
        return self.C1 * b.r1 * m1 + self.C2 * b.r2 * m2 + xp

    def dsigma_z(self, z):
        d1, d2, dp, _ = self.basis.mode_derivatives(z)
        return self.C1 * d1 + self.C2 * d2 + dp

    def dsigma_x(self, z):
        b = self.basis
        d1, d2, _, dq = b.mode_derivatives(z)
        return self.C1 * b.r1 * d1 + self.C2 * b.r2 * d2 + dq

    def sigma_y(self, z):
        return self.basis.nu * (self.sigma_x(z) + self.sigma_z(z))

    def u(self, z):
        """Displacement of never-yielded material: (1+nu) z [(1-nu) sx - nu sz]."""
        nu = self.basis.nu
        z = np.asarray(z, dtype=float)
        return (1 + nu) * z * ((1 - nu) * self.sigma_x(z) - nu * self.sigma_z(z))


def _solve2(rows, rhs):
    (a, b), (c, d) = rows
    det = a * d - b * c
    return (rhs[0] * d - b * rhs[1]) / det, (a * rhs[1] - c * rhs[0]) / det


def _u_row(basis, z):
    """Coefficients of (C1, C2) and the particular part in u(z)."""
    nu = basis.nu
    m1, m2, sp, xp = basis.modes(z)
    f = (1 + nu) * z
    return ((f * ((1 - nu) * basis.r1 - nu) * m1, f * ((1 - nu) * basis.r2 - nu) * m2),
            f * ((1 - nu) * xp - nu * sp))


def elastic_solution(basis, N, u1):
    """Pure elastic zone on [1, N] with sigma_z(N) = 0 and u(1) = u1."""
    m1, m2, sp, _ = basis.modes(N)
    urow, upart = _u_row(basis, 1.0)
    C1, C2 = _solve2([(float(m1), float(m2)), (float(urow[0]), float(urow[1]))],
                     (-float(sp), u1 - float(upart)))
    return ElasticZone(basis, C1, C2)


def zone_constants(basis, z0, sz0, sx0):
    """(C1, C2) of the elastic zone whose stresses at z0 are (sz0, sx0); arrays broadcast."""
    m1, m2, sp, xp = basis.modes(z0)
    return _solve2([(m1, m2), (basis.r1 * m1, basis.r2 * m2)], (sz0 - sp, sx0 - xp))


def zone_matching(basis, z0, sz0, sx0):
    """Elastic zone whose stresses at z0 are (sz0, sx0)."""
    C1, C2 = zone_constants(basis, float(z0), float(sz0), float(sx0))
    return ElasticZone(basis, float(C1), float(C2))
