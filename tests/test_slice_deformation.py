"""The paper's deformation-theory variant: its own strain relation (by finite
differences), continuity, and the u1 differences of docs/theory.md, Discharge."""

import numpy as np
import pytest

from fem_hopper.errors import TheoryInvalidError
from fem_hopper.theory.slice_theory import SliceTheory
from tests.test_slice_theory import CASES, NU, alpha1, fd


def pair(theta_w, N):
    a = alpha1(theta_w)
    return SliceTheory(NU, a, 3.0, N), SliceTheory(NU, a, 3.0, N, deformation=True)


def hencky_strains(sx, sy, sz, psi_bar, nu=NU):
    """eps = K sigma_m delta + psi s (normalised E = 1; psi = psi_bar (1 + nu))."""
    sm = (sx + sy + sz) / 3
    K, psi = (1 - 2 * nu), psi_bar * (1 + nu)
    return [K * sm + psi * (s - sm) for s in (sx, sy, sz)]


@pytest.mark.parametrize("theta_w,N", CASES)
def test_plastic_zones_satisfy_the_secant_relation(theta_w, N):
    """u/z = eps_x, u' = eps_z and eps_y = 0 from the Hencky relation itself.

    The zone computes psi_bar by inverting the eps_x relation, so the eps_x
    line is the ODE's anchor; eps_z (a finite difference of w) and eps_y = 0
    (the sigma_y formula) are independent of how the zone was built. Central
    differences with h = 1e-5 err by ~1e-10 relative: bar 1e-8.
    """
    _, th = pair(theta_w, N)
    us = [0.5 * th.u1_first_passive, 1.001 * th.u1_first_passive,
          0.3 * th.u1_fully_passive, 0.9 * th.u1_fully_passive, 1.2 * th.u1_fully_passive]
    for u1 in us:
        snap = th.snapshot(u1)
        for za, zb, label, part, ufun in snap.parts:
            if label == "elastic" or zb - za < 1e-3:
                continue
            z = np.linspace(za, zb, 41)[1:-1]
            sz, sx, sy = part.sigma_z(z), part.sigma_x(z), part.sigma_y(z)
            ex, ey, ez = hencky_strains(sx, sy, sz, part.psi_bar(z))
            scale = np.abs(ez).max()
            assert np.abs(ufun(z) / z - ex).max() <= 1e-12 * scale
            assert np.abs(fd(ufun, z) - ez).max() <= 1e-8 * scale, (snap.stage, label)
            assert np.abs(ey).max() <= 1e-12 * scale
            # plastic loading: the secant compliance is at least the elastic one
            assert part.psi_bar(z).min() >= 1 - 1e-9
        assert float(snap.parts[0][4](1.0)) == pytest.approx(u1, rel=1e-9)


@pytest.mark.parametrize("theta_w,N", CASES)
def test_same_stresses_and_elastic_at_the_interfaces(theta_w, N):
    flow, dfm = pair(theta_w, N)
    for xi in (1.5, 0.5 * (1 + flow.xi_fully_passive)):
        eta = flow.eta_of_xi(xi)
        a, b = flow._three_zone(xi, eta, 0.0), dfm._three_zone(xi, eta, 0.0)
        z = a.points(201)
        pa, pb = a.evaluate(z), b.evaluate(z)
        for f in ("sigma_z", "sigma_x"):
            np.testing.assert_array_equal(pa[f], pb[f])
        # w continuous with the elastic zone means psi_bar = 1 on the plastic side
        # (1e-10: psi_bar = p / sigma_z from the quadratic's root loses a few digits)
        bottom, top = b.parts[0][3], b.parts[2][3]
        assert float(bottom.psi_bar(xi)) == pytest.approx(1.0, abs=1e-10)
        assert float(top.psi_bar(eta)) == pytest.approx(1.0, abs=1e-10)
        # and the elastic sigma_y = nu (sigma_x + sigma_z) there
        s = float(bottom.sigma_z(xi))
        assert float(bottom.sigma_y(xi)) == pytest.approx(NU * 4 * s, rel=1e-10)


@pytest.mark.parametrize("theta_w", [15.0, 30.0])
def test_u1_lower_than_flow_theory_as_in_slice_theory_section_9(theta_w):
    """docs/theory.md, Discharge (an independent computation): for N = 15 the
    deformation-theory u1 is lower by 0.005 %, 1.1 %, 1.7 % and 2.4 % at
    xi = 1.01, 2, 6, 12. The bars are the rounding of the quoted digits plus
    the spread between theta_w = 15 and 30 deg (the text quotes one row)."""
    flow, dfm = pair(theta_w, 15.0)
    quoted = {1.01: (0.005, 0.001), 2.0: (1.1, 0.06), 6.0: (1.7, 0.05), 12.0: (2.4, 0.06)}
    for xi, (pct, bar) in quoted.items():
        a, b = flow.u1_of_xi(xi), dfm.u1_of_xi(xi)
        assert 100 * (a - b) / a == pytest.approx(pct, abs=bar), xi


def test_deformation_theory_refuses_dilatancy():
    with pytest.raises(TheoryInvalidError, match="psi = 0"):
        SliceTheory(NU, alpha1(15.0), 3.0, 15.0, psi=5.0, deformation=True)
