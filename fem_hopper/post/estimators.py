"""Estimators that read a slice state's transitions off FE samples.

The 1D FE gives its stresses at quadrature points and its states at increments;
these turn them into the outlet's yield gap at z = 1 and the outlet
displacement at which the outlet first yields passively. Shared by the
verification (check 3) and the FE chart. Normalised units, compression positive.

Example
-------
>>> import numpy as np
>>> z = np.array([1.1, 1.2])
>>> round(outlet_gap(3.0, z, np.array([1.0, 1.0]), np.array([2.0, 2.5])), 12)  # gaps 1, 0.5
1.5
"""

from __future__ import annotations


def at_outlet(z, values):
    """``values`` extrapolated linearly to z = 1 from the two lowest points."""
    return float(values[0] + (1.0 - z[0]) * (values[1] - values[0]) / (z[1] - z[0]))


def outlet_gap(k, z, sigma_z, sigma_x):
    """k sigma_z - sigma_x extrapolated to z = 1 from the two lowest points."""
    return at_outlet(z, k * sigma_z[:2] - sigma_x[:2])


def at_switch(u1_switch, samples):
    """The last two stage-1 samples (u1, value) extrapolated linearly to u1_switch."""
    if len(samples) < 2:
        return float("nan")
    (ua, va), (ub, vb) = samples[-2:]
    return va + (u1_switch - ua) * (vb - va) / (ub - ua)


def u1_first_passive(k, samples):
    """u1 where the outlet gap reaches 0, extrapolated linearly from the last two
    stage-1 samples (u1, z, sigma_z, sigma_x); sigma_z(1) is nearly linear in u1."""
    if len(samples) < 2:
        return float("nan")
    (ua, *a), (ub, *b) = samples[-2:]
    ga, gb = outlet_gap(k, *a), outlet_gap(k, *b)
    return ua + ga * (ub - ua) / (ga - gb) if ga != gb else float("nan")
