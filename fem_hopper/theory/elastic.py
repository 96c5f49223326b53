"""Elastic zone of the slice model: the general solution and the pure elastic problem.

All quantities are the paper's normalised ones (``_bar`` dropped): z in [1, N],
gamma = E = 1, compression positive, w (here ``u``) the downward displacement.
``S`` is the hopper's shape: 1 for the plane wedge (plane strain, eps_y = 0),
2 for the cone (eps_r = eps_theta = u/z, so sigma_theta = sigma_r = sigma_x).
See docs/theory.md, The elastic zone.

With the compliance eps_z = A_zz sigma_z + A_zx sigma_x, eps_x = A_xz sigma_z +
A_xx sigma_x (:func:`compliance`), equilibrium z sigma_z' = -S sigma_z + S alpha1
sigma_x - z and compatibility (z eps_x)' = eps_z are the Euler system
z sigma' = M sigma + f z, whose solution is

    sigma_z = C1 z^k1 + C2 z^k2 + p z + p1 z ln z
    sigma_x = C1 r1 z^k1 + C2 r2 z^k2 + q z + q1 z ln z,    r_i = (k_i + S)/(S alpha1)

with k1 < 0 < k2 the eigenvalues of M, and p1 = q1 = 0 away from the resonance
D = det(I - M) = 0, where k2 = 1 and the particular solution needs the
logarithm. The resonant form is used when |D| < ``RESONANCE_TOL``; the general
form is continuous with it to O(D).

Example
-------
>>> from fem_hopper.theory.elastic import ElasticBasis, elastic_solution
>>> basis = ElasticBasis(nu=1/3, alpha1=3.0)
>>> round(basis.k1, 6), round(basis.k2, 6), round(basis.p, 12)
(-2.302776, 1.302776, 2.5)
>>> zone = elastic_solution(basis, N=15.0, u1=0.0)
>>> bool(abs(zone.sigma_z(15.0)) < 1e-12 and abs(zone.u(1.0)) < 1e-12)
True
>>> cone = ElasticBasis(nu=1/3, alpha1=3.0, S=2)
>>> round(cone.k1 * cone.k2, 12)                  # det M = 2 (1 + nu)(1 - alpha1)/(1 - nu)
-8.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

RESONANCE_TOL = 1e-6
WEDGE, CONE = 1, 2


def compliance(nu: float, S: int) -> tuple[float, float, float, float]:
    """(A_zz, A_zx, A_xz, A_xx): the elastic strains (eps_z, eps_x) per unit E of
    the stresses (sigma_z, sigma_x) in the slice's kinematics.

    Wedge (plane strain, sigma_y = nu (sigma_x + sigma_z)): (1 - nu^2, -nu (1 + nu),
    -nu (1 + nu), 1 - nu^2). Cone (sigma_theta = sigma_x): (1, -2 nu, -nu, 1 - nu).
    """
    if S == WEDGE:
        a, b = 1 - nu * nu, -nu * (1 + nu)
        return a, b, b, a
    if S == CONE:
        return 1.0, -2 * nu, -nu, 1 - nu
    raise ValueError(f"shape exponent S = {S!r} is not 1 (wedge) or 2 (cone)")


def third_stress(nu: float, S: int, sigma_z, sigma_x):
    """sigma_y of the wedge (plane strain, elastic or plastic with sigma_y
    intermediate: nu (sigma_x + sigma_z)), or the cone's hoop stress (= sigma_x)."""
    if S == CONE:
        return sigma_x
    return nu * (sigma_x + sigma_z)


@dataclass(frozen=True)
class ElasticBasis:
    """Roots and particular solution of the elastic-zone ODEs for (nu, alpha1, S)."""

    nu: float
    alpha1: float
    S: int = WEDGE

    def __post_init__(self):
        S, a1 = self.S, self.alpha1
        Azz, Azx, Axz, Axx = compliance(self.nu, S)
        M = np.array([[-S, S * a1],
                      [(Azz + (S - 1) * Axz) / Axx, (Azx - Axx - S * a1 * Axz) / Axx]])
        f = np.array([-1.0, Axz / Axx])
        tr = float(M[0, 0] + M[1, 1])
        det = float(M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0])
        D = 1 - tr + det
        disc = math.sqrt(tr * tr - 4 * det)
        values = {"A": (Azz, Azx, Axz, Axx), "D": D, "resonant": abs(D) < RESONANCE_TOL}
        if values["resonant"]:
            k1, k2 = tr - 1, 1.0
            p, q, p1, q1 = _resonant_particular(M, f, S, a1)
        else:
            k1, k2 = (tr - disc) / 2, (tr + disc) / 2
            # particular solution sigma = (p, q) z: (I - M)(p, q) = f
            p, q = np.linalg.solve(np.eye(2) - M, f)
            p1 = q1 = 0.0
        values.update(k1=k1, k2=k2, p=float(p), q=float(q), p1=float(p1), q1=float(q1),
                      r1=(k1 + S) / (S * a1), r2=(k2 + S) / (S * a1))
        for name, value in values.items():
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


def _resonant_particular(M, f, S, alpha1):
    """(p, q, p1, q1) of sigma = (p + p1 ln z, q + q1 ln z) z when 1 is an
    eigenvalue of M: (p1, q1) = beta (1, r2) is on its eigenvector, beta makes
    (M - I)(p, q) = (p1, q1) - f solvable (the left null vector l of M - I
    annihilates the right side), and q = 0 fixes the part along the eigenvector,
    which the C2 mode carries."""
    r2 = (1 + S) / (S * alpha1)
    left = np.array([M[1, 0], 1 - M[0, 0]])
    beta = float(left @ f) / float(left @ np.array([1.0, r2]))
    return (beta - f[0]) / (M[0, 0] - 1), 0.0, beta, beta * r2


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
        """The wedge's sigma_y, or the cone's hoop stress (:func:`third_stress`)."""
        return third_stress(self.basis.nu, self.basis.S, self.sigma_z(z), self.sigma_x(z))

    def u(self, z):
        """Displacement of never-yielded material: z eps_x = z (A_xz sz + A_xx sx)."""
        _, _, Axz, Axx = self.basis.A
        z = np.asarray(z, dtype=float)
        return z * (Axz * self.sigma_z(z) + Axx * self.sigma_x(z))


def _solve2(rows, rhs):
    (a, b), (c, d) = rows
    det = a * d - b * c
    return (rhs[0] * d - b * rhs[1]) / det, (a * rhs[1] - c * rhs[0]) / det


def _u_row(basis, z):
    """Coefficients of (C1, C2) and the particular part in u(z)."""
    _, _, Axz, Axx = basis.A
    m1, m2, sp, xp = basis.modes(z)
    return ((z * (Axz + Axx * basis.r1) * m1, z * (Axz + Axx * basis.r2) * m2),
            z * (Axz * sp + Axx * xp))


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
