"""EN 1991-4 wedge-hopper pressures against hand-derived values and the slice theory."""

import math

import numpy as np
import pytest

from fem_hopper.theory.en1991 import en_loads, exponent_n, vertical_stress
from fem_hopper.theory.slice_theory import SliceTheory

# Hand arithmetic (a calculator, 6 significant digits, so the bars are 1e-5 relative):
# A: beta = 15, mu = 20, phi = 30 deg. K = 1.1 (1 - 0.5) = 0.55; (1 - K)/(2 mu_h) =
#    0.45/0.727940 = 0.618183 > tan 15 = 0.267949: steep.
#    F_f = 1 - 0.2/(1 + 0.267949/0.363970) = 1 - 0.2/1.736185 = 0.884805.
#    eps = 20 + asin(0.342020/0.5) = 20 + 43.1602 = 63.1602 deg;
#    F_e = (1 + 0.5 * 0.451498)/(1 + 0.5 * 0.055128) = 1.225749/1.027564 = 1.192869;
#    n_f = 0.884805 (1 + 0.363970/0.267949) - 1 = 1.086684.
# B: beta = 30, mu = 25, phi = 40 deg. K = 1.1 (1 - 0.642788) = 0.392934; 0.607066/
#    0.932615 = 0.650929 > tan 30 = 0.577350: steep. F_f = 1 - 0.2/(1 + 1.238131) =
#    0.910640. eps = 25 + asin(0.422618/0.642788) = 25 + 41.1078 = 66.1078 deg;
#    F_e = (1 + 0.642788 * 0.405018)/(1 + 0.642788 * 0.589306) = 1.260341/1.378799 =
#    0.914086.
HAND = [((15.0, 20.0, 30.0), 0.884805, 1.192869, 1.086684),
        ((30.0, 25.0, 40.0), 0.910640, 0.914086, None)]


@pytest.mark.parametrize("args,F_f,F_e,n_f", HAND)
def test_steep_wedge_against_hand_values(args, F_f, F_e, n_f):
    loads = en_loads(*args)
    assert loads.steep
    assert loads.F_filling == pytest.approx(F_f, rel=1e-5)
    assert loads.F_discharge == pytest.approx(F_e, rel=1e-5)
    if n_f is not None:
        assert loads.n_filling == pytest.approx(n_f, rel=1e-5)


def test_steep_shallow_boundary():
    """tan(beta) = (1 - K)/(2 mu_h): beta = atan(0.618183) = 31.7236 deg for mu = 20,
    phi = 30 deg."""
    mu_h, K = math.tan(math.radians(20.0)), 0.55
    beta_b = math.degrees(math.atan((1 - K) / (2 * mu_h)))
    assert beta_b == pytest.approx(31.7236, abs=1e-4)
    below, above = en_loads(beta_b - 1e-6, 20.0, 30.0), en_loads(beta_b + 1e-6, 20.0, 30.0)
    assert below.steep and not above.steep
    # mu_heff = mu_h at the boundary, so the filling factor is continuous there
    assert above.mu_heff == pytest.approx(mu_h, rel=1e-6)
    assert above.F_filling == pytest.approx(below.F_filling, rel=1e-6)
    # shallow: one F for filling and discharge, and EN's own n = S (1 - b) mu_heff cot(beta)
    assert above.F_discharge == above.F_filling
    n_en = 0.8 * above.mu_heff / math.tan(math.radians(above.beta))
    assert above.n_filling == pytest.approx(n_en, rel=1e-12)


def test_a_smooth_wall_has_the_limits_of_a_vanishing_friction():
    """mu = 0: steep at every beta; F_f -> 1 (no wall friction carries no load), and
    F_e with phi_wh = 0: eps = 0, (1 + sin phi)/(1 - sin phi cos 2 beta)."""
    smooth = en_loads(30.0, 0.0, 30.0)
    assert smooth.steep and smooth.F_filling == 1.0
    assert smooth.F_discharge == pytest.approx(1.5 / (1 - 0.5 * 0.5), rel=1e-12)
    near = en_loads(30.0, 1e-7, 30.0)
    assert near.F_filling == pytest.approx(1.0, abs=1e-8)
    assert near.F_discharge == pytest.approx(smooth.F_discharge, rel=1e-8)


@pytest.mark.parametrize("theta_w,N", [(15.0, 15.0), (30.0, 15.0), (15.0, 5.0), (30.0, 5.0)])
def test_fully_passive_slice_state_is_the_en_form(theta_w, N):
    """With F the passive F of the slice model, F = k/(1 - tan(mu) tan(theta_w)), the EN
    p_v is the slice theory's fully passive sigma_z (the same ODE): agreement to 1e-10."""
    mu = 30.0
    alpha1 = math.tan(math.radians(mu + theta_w)) / math.tan(math.radians(theta_w))
    th = SliceTheory(1 / 3, alpha1, 3.0, N)
    tm, tt = math.tan(math.radians(mu)), math.tan(math.radians(theta_w))
    F = 3.0 / (1 - tm * tt)
    n = exponent_n(F, tm, theta_w)
    assert n == pytest.approx(th.top.m + 1, rel=1e-12)
    z = np.linspace(1.0, N, 301)
    pv = vertical_stress(z, N, 1.0, n)
    ref = th.top.sigma_z(z)
    assert np.abs(pv - ref).max() <= 1e-10 * np.abs(ref).max()
    # and its normal pressure is the slice sigma_n = sigma_x/(1 - tan mu tan theta_w)
    np.testing.assert_allclose(F * pv, th.top.sigma_x(z) / (1 - tm * tt), rtol=1e-10,
                               atol=1e-12)


def test_n_equal_one_is_the_log_limit_not_nan():
    z = np.linspace(1.0, 10.0, 50)
    at_one = vertical_stress(z, 10.0, 1.0, 1.0)
    assert np.all(np.isfinite(at_one))
    np.testing.assert_allclose(at_one, -z * np.log(z / 10.0), rtol=1e-14)
    for n in (1 - 1e-7, 1 + 1e-7):
        np.testing.assert_allclose(vertical_stress(z, 10.0, 1.0, n), at_one, rtol=1e-6,
                                   atol=1e-12)
    # the surcharge term: p_v(h_h) = p_vft
    assert float(vertical_stress(10.0, 10.0, 1.0, 1.7, p_vft=2.5)) == pytest.approx(2.5)


def test_F_e_refuses_wall_friction_above_phi():
    with pytest.raises(ValueError, match="wall friction angle 35 deg <= phi = 30 deg"):
        en_loads(10.0, 35.0, 30.0)
