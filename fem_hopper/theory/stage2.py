"""Stage 2 of the slice theory, vectorised over the interface xi.

In stage 2 the outlet passive zone P'' fills [1, xi], the elastic zone E fills
[xi, eta] and P' fills [eta, N] (docs/theory.md, Discharge). Key results and
charts scan stage 2 at many xi; these functions do a whole scan in one numpy
pass instead of one scalar root find per xi. Normalised units, compression
positive. :class:`fem_hopper.theory.slice_theory.SliceTheory` keeps the scalar forms,
which the tests use as the independent reference.

Example
-------
>>> import numpy as np
>>> from fem_hopper.theory.slice_theory import SliceTheory
>>> from fem_hopper.theory.stage2 import eta_of_xi
>>> th = SliceTheory(nu=1/3, alpha1=3.0, k=3.0, N=15.0)
>>> xi = np.array([1.0, 2.0, 4.0])
>>> bool(np.allclose(eta_of_xi(th, xi), [th.eta_of_xi(x) for x in xi], atol=1e-11))
True
"""

from __future__ import annotations

import numpy as np

from ..errors import TheoryInvalidError
from .elastic import ElasticZone, zone_constants
from .plastic import PlasticZone
from .slice_theory import _XTOL, NEAR_BAND


def elastic_zones(theory, eta):
    """The E zones continuous in both stresses with P' at each eta (array constants)."""
    s = theory.top.sigma_z(eta)
    C1, C2 = zone_constants(theory.basis, eta, s, theory.k * s)
    return ElasticZone(theory.basis, C1, C2)


def gap_quotient(theory, xi):
    """eta -> the yield gap k sigma_z^E - sigma_x^E at xi, divided by (eta - xi).

    E is the zone continuous with P' at eta; the root eta > xi is eta(xi). The
    trivial root eta = xi is divided out: at eta = xi the limit is minus the
    tangency of the E zone ending at xi, and within NEAR_BAND xi of it, where the
    division cancels, f is the straight line to the value at the band's edge (as
    SliceTheory._gap_quotient). Returns (f, f(xi)); f is a lean closure because
    the root finder calls it some 15 times per scan.
    """
    b, k = theory.basis, theory.k
    m1x, m2x, spx, xpx = b.modes(xi)
    g1, g2 = (k - b.r1) / (b.r2 - b.r1), (k - b.r2) / (b.r2 - b.r1)
    const = k * spx - xpx
    e = elastic_zones(theory, xi)
    f_xi = -(k * e.dsigma_z(xi) - e.dsigma_x(xi))
    band = NEAR_BAND * xi

    def gap(eta):
        m1, m2, sp, xp = b.modes(eta)
        s = theory.top.sigma_z(eta)
        u, v = s - sp, k * s - xp
        return g1 * (b.r2 * u - v) * (m1x / m1) + g2 * (v - b.r1 * u) * (m2x / m2) + const

    f_band = gap(xi + band) / band

    def f(eta):
        d = eta - xi
        near = d < band
        return np.where(near, f_xi + (f_band - f_xi) * (d / band),
                        gap(eta) / np.where(near, 1.0, d))
    return f, f_xi


def eta_of_xi(theory, xi, upper=None):
    """Lower end of P' for every xi of an array (vectorised SliceTheory.eta_of_xi).

    ``upper`` (a float) narrows the search to (xi, upper] where it brackets the
    root, e.g. eta at a smaller xi, since eta falls as P'' climbs; else (xi, N].
    """
    xi = np.asarray(xi, dtype=float)
    f, f_lo = gap_quotient(theory, xi)
    met = f_lo >= 0   # P'' and P' have met
    hi = np.full_like(xi, theory.N)
    f_hi = f(hi)
    if upper is not None:
        f_up = f(np.full_like(xi, upper))
        ok = (f_up > 0) & (upper > xi)
        hi, f_hi = np.where(ok, upper, hi), np.where(ok, f_up, f_hi)
    if np.any(~met & (f_hi <= 0)):
        bad = xi[~met & (f_hi <= 0)][0]
        raise TheoryInvalidError(f"slice theory: no eta(xi) in (xi, N] for xi = {bad:.6g}")
    return np.where(met, xi, illinois(f, xi, hi, f_lo, f_hi, _XTOL))


def illinois(f, a, b, fa, fb, xtol, maxiter=200):
    """Roots of the elementwise function f in the brackets [a, b], fa fb < 0.

    The Illinois variant of regula falsi (superlinear for a continuous f, never
    leaves the bracket); elements whose fa is already non-negative are left at a.
    A plain numpy loop: scipy's elementwise find_root costs 3x more here.
    """
    a, b, fa, fb = (np.array(v, dtype=float) for v in (a, b, fa, fb))
    side = np.zeros(a.shape, dtype=int)
    active = fa < 0
    for _ in range(maxiter):
        active &= (b - a > xtol)
        if not active.any():
            break
        secant = b - fb * (b - a) / np.where(active, fb - fa, 1.0)
        x = np.where(active, secant, a)
        fx = f(x)
        left = active & (np.sign(fx) == np.sign(fa))    # root in [x, b]
        right = active & ~left
        # Illinois: halve the stale end's value when the same end is kept twice
        fb = np.where(left & (side == 1), 0.5 * fb, fb)
        fa = np.where(right & (side == -1), 0.5 * fa, fa)
        a, fa = np.where(left, x, a), np.where(left, fx, fa)
        b, fb = np.where(right, x, b), np.where(right, fx, fb)
        side = np.where(left, 1, np.where(right, -1, side))
        active &= fx != 0
    else:
        raise TheoryInvalidError("slice theory: eta(xi) root finding did not converge")
    return np.where(np.abs(fa) <= np.abs(fb), a, b)


def sigma_x_profiles(theory, xi, eta, z):
    """sigma_x of the stage-2 states (xi_i, eta_i) at the points z: shape (len(xi), len(z)).

    Also returns sigma_x at xi and at eta (both continuous there), so that a
    maximum sitting on an interface is not missed between grid points.
    """
    e = elastic_zones(theory, eta)
    s_xi = e.sigma_z(xi)
    col = (slice(None), None)
    bottom = PlasticZone(theory.alpha1, theory.k, xi[col], s_xi[col], theory.nu, theory.M,
                         theory.S)
    Z = np.asarray(z, float)[None, :]
    elastic = ElasticZone(theory.basis, e.C1[col], e.C2[col]).sigma_x(Z)
    with np.errstate(over="ignore"):   # the bottom branch is discarded above xi
        sx = np.where(Z <= xi[col], bottom.sigma_x(Z),
                      np.where(Z <= eta[col], elastic, theory.top.sigma_x(Z)))
    return sx, theory.k * s_xi, theory.top.sigma_x(eta)


def peaks(theory, xi, eta, z):
    """Max over z of the stage-2 sigma_x at each xi, and the z where it sits."""
    sx, at_xi, at_eta = sigma_x_profiles(theory, xi, eta, z)
    cand = np.column_stack([sx, at_xi, at_eta])
    zc = np.column_stack([np.broadcast_to(z, sx.shape), xi, eta])
    j = np.argmax(cand, axis=1)
    rows = np.arange(len(xi))
    return cand[rows, j], zc[rows, j], sx
