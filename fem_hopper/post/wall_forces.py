"""Wall forces of a State: normal and tangential force on equal segments of the wall.

The wall height z1 <= z <= z2 is cut into ``SEGMENTS`` equal parts; on each, the
normal force N = integral of sigma_n ds and the tangential force T (the drag of
the material on the wall, down the wall, = tan(mu) N with fully mobilised
friction) per unit thickness, along the wall length ds = dz / cos(theta_w),
normalised by gamma z1^2 (``N_bar``, ``T_bar``). **Compression positive**: N > 0
pushes on the wall.

How sigma_n is integrated (never sampled at single nodes):

* the 2D model (``State.wall_p2``): its sigma_n is the P2 wall field recovered
  from the wall reactions by the boundary mass matrix, so on each wall edge it is
  the quadratic through (vertex, mid-side, vertex), integrated exactly (Gauss,
  3 points, on the part of the edge inside the segment). The outlet-corner node
  carries the outlet's reaction too and was left out of that recovery, so its
  value is 0 in the field, as the recovery represents it; the total over the wall
  is the sum of the wall nodes' normal reactions up to the corner node's share.
  The tangential force integrates tan(mu) g(u_t) sigma_n the same way, g the
  mobilised fraction (1 for the full wall law).
* the slice models: their sigma_n samples, joined linearly and held constant
  beyond the first and last sample (the 1D FE's values are at quadrature points
  just inside [z1, z2]).

Example
-------
A linear wall pressure sigma_n = z on a wall from z = 1 to 3, two segments:

>>> import numpy as np
>>> from fem_hopper.post.wall_forces import segment_forces
>>> z = np.linspace(1.0, 3.0, 5)
>>> [round(float(n), 12) for n in segment_forces(z, z, False, 1.0, 3.0, 2, 0.0)[2]]
[1.5, 2.5]
"""

from __future__ import annotations

import itertools
import math

import numpy as np

SEGMENTS = 10
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(3)


def _p2_edges(z, values):
    """(z_a, z_m, z_b) and (v_a, v_m, v_b) of consecutive P2 wall edges."""
    v = np.where(np.isfinite(values), values, 0.0)   # the corner node: 0 (see above)
    return (z[0:-1:2], z[1::2], z[2::2]), (v[0:-1:2], v[1::2], v[2::2])


def _integral_p2(z, values, lo, hi):
    """Integral over z in [lo, hi] of the P2 interpolant of ``values`` on the edges."""
    (za, _, zb), (va, vm, vb) = _p2_edges(z, values)
    a, b = np.maximum(za, lo), np.minimum(zb, hi)
    use = b > a
    a, b, za, zb, va, vm, vb = (x[use] for x in (a, b, za, zb, va, vm, vb))
    total = 0.0
    for x, w in zip(_GAUSS_X, _GAUSS_W):
        zz = 0.5 * (a + b) + 0.5 * (b - a) * x
        t = (zz - za) / (zb - za)                      # local coordinate on the edge
        v = va * (1 - t) * (1 - 2 * t) + vm * 4 * t * (1 - t) + vb * t * (2 * t - 1)
        total += float(np.sum(w * 0.5 * (b - a) * v))
    return total


def _integral_linear(z, values, lo, hi):
    """Integral over [lo, hi] of the samples joined linearly (held beyond the ends)."""
    ok = np.isfinite(values)
    zz = np.union1d(np.clip(z[ok], lo, hi), [lo, hi])
    return float(np.trapezoid(np.interp(zz, z[ok], values[ok]), zz))


def segment_forces(z_bar, sigma_n_bar, p2, z_lo, z_hi, segments=SEGMENTS, theta_w=0.0,
                   mobilised=None):
    """(z_bar_lo, z_bar_hi, N_bar, T_fraction) of equal segments of [z_lo, z_hi].

    N_bar integrates sigma_n_bar along the wall length (dz / cos theta_w, theta_w in
    degrees); the last array is the integral of ``mobilised`` sigma_n over the same
    length (``mobilised`` is tan(mu) g at the same points, or None for 0).
    """
    edges = np.linspace(z_lo, z_hi, segments + 1)
    integral = _integral_p2 if p2 else _integral_linear
    scale = 1.0 / math.cos(math.radians(theta_w))
    sn = np.asarray(sigma_n_bar, float)
    N = np.array([integral(z_bar, sn, a, b) for a, b in itertools.pairwise(edges)]) * scale
    if mobilised is None:
        T = np.zeros_like(N)
    else:
        tn = np.asarray(mobilised, float) * sn
        T = np.array([integral(z_bar, tn, a, b) for a, b in itertools.pairwise(edges)]) * scale
    return edges[:-1], edges[1:], N, T


def wall_forces(case, state):
    """The segment forces of one State of ``case``: (z_bar_lo, z_bar_hi, N_bar, T_bar)."""
    mobilised = state.wall_mobilised if state.wall_mobilised is not None else \
        np.full(len(state.z_bar), case.tan_mu)
    return segment_forces(state.z_bar, state.wall_pressure(case.wall_factor), state.wall_p2,
                          1.0, case.N, SEGMENTS, case.theta_w, mobilised)


def segment_mean_pressure(case, state):
    """(z_bar_lo, z_bar_hi, mean sigma_n_bar) of each segment: N_bar over its wall length.

    This is the 2D wall pressure to read (it converges under mesh refinement; the
    pointwise 2D sigma_n of non-associated flow is a saw-tooth that does not,
    docs/models.md). Compression positive.
    """
    return segment_means(case, wall_forces(case, state))


def segment_means(case, forces):
    """:func:`segment_mean_pressure` from a State's :func:`wall_forces` already at hand."""
    lo, hi, N = forces[:3]
    return lo, hi, N / ((hi - lo) / math.cos(math.radians(case.theta_w)))


def wall_totals(case, state):
    """(N_bar total, T_bar total, the largest segment mean sigma_n_bar, that segment's
    mid-height z_bar) of one State."""
    forces = wall_forces(case, state)
    N, T = forces[2], forces[3]
    lo, hi, mean = segment_means(case, forces)
    i = int(np.argmax(mean))
    return float(N.sum()), float(T.sum()), float(mean[i]), float(0.5 * (lo[i] + hi[i]))
