"""The radial stress field: independent integrator, limits, criteria, outputs.

Every reference here is independent of the module's RK4 shooting: scipy's
adaptive DOP853 with Brent's method, closed forms derived or printed, the slice
theory's own passive limit, and the 2D model's filling.
"""

import csv
import json
import math

import numpy as np
import pytest
from conftest import ROOT, cli
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from fem_hopper.case import case_from_dict
from fem_hopper.errors import SolverError
from fem_hopper.theory.kinematics import flow_pattern, velocity_factor
from fem_hopper.theory.radial import (
    _rhs,
    closed_form_cone_limit,
    cone_limit,
    radial_field,
    wall_angle,
)
from fem_hopper.verify.radial import residuals, vertical_balance


def adaptive_S_n(geometry, theta_w, mu, phi, lo, hi):
    """S_n by DOP853 (rtol 1e-12) and Brent on s0 in [lo, hi]: another integrator
    and another root finder than the module's."""
    A = math.sin(math.radians(phi))
    om = wall_angle(mu, phi)

    def shoot(s0):
        sol = solve_ivp(lambda t, y: list(_rhs(geometry, A, t, y[0], y[1], math)),
                        (0.0, math.radians(theta_w)), [s0, 0.0], method="DOP853",
                        rtol=1e-12, atol=1e-14)
        return sol.y[:, -1]

    s0 = brentq(lambda x: shoot(x)[1] - om, lo, hi, xtol=1e-15)
    s, chi = shoot(s0)
    return s * (1 + A * math.cos(2 * chi))


@pytest.mark.parametrize("geometry, args", [("wedge", (15.0, 30.0, 40.0)),
                                            ("wedge", (30.0, 20.0, 30.0)),
                                            ("cone", (20.0, 20.0, 40.0))])
def test_shooting_agrees_with_an_adaptive_integrator(geometry, args):
    f = radial_field(*args, geometry=geometry)
    ref = adaptive_S_n(geometry, *args, 0.5 * f.s0, 2 * f.s0)
    # RK4 at 200 steps is ~1e-11 relative (the step study); the adaptive one ~1e-12
    assert f.S_n == pytest.approx(ref, rel=1e-9)


def test_the_slice_theory_passive_limit_sits_below_the_radial_field():
    """The slice theory's fully passive sigma_n/(gamma z) tends to F/(n - 1) at the
    apex, F = k/(1 - tan mu tan theta_w), n = F (1 + tan mu / tan theta_w) - 1: 0.798
    of the radial field for 15/30/40, the three digits docs/findings.md quotes."""
    th, mu, phi = 15.0, 30.0, 40.0
    k = (1 + math.sin(math.radians(phi))) / (1 - math.sin(math.radians(phi)))
    tm, tt = math.tan(math.radians(mu)), math.tan(math.radians(th))
    F = k / (1 - tm * tt)
    n = F * (1 + tm / tt) - 1
    assert F / (n - 1) / radial_field(th, mu, phi).sigma_n_over_gamma_z == \
        pytest.approx(0.798, abs=5e-4)


def test_narrow_wedge_limits():
    # rough: the wall friction carries the weight, S_n = theta_w / tan mu (1 + O(theta_w));
    # at 0.5 deg the O(theta_w) term is measured 3.4e-3, bar 5e-3
    f = radial_field(0.5, 20.0, 30.0)
    assert f.S_n * math.tan(math.radians(20.0)) / math.radians(0.5) == pytest.approx(1, abs=5e-3)
    # smooth: S_n -> (1 + A)/(3A - 1) = 3 at phi = 30 with an O(theta_w^2) error
    # (6.8e-5 measured at 2 deg; bar 1e-4)
    assert radial_field(2.0, 0.0, 30.0).S_n == pytest.approx(3.0, rel=1e-4)


def test_field_is_in_equilibrium_and_at_yield_in_cartesian_components():
    # central differences of the rebuilt field: 1e-8 measured, bar 1e-6 (the
    # verification's threshold); the balance of the whole sector to 1e-8
    for geometry, args in (("wedge", (15.0, 30.0, 40.0)), ("cone", (20.0, 20.0, 40.0))):
        f = radial_field(*args, geometry=geometry)
        eq, yf = residuals(f)
        assert eq <= 1e-6 and yf <= 1e-12
        assert abs(vertical_balance(f)) <= 1e-8


def test_a_wrong_wall_pressure_breaks_the_balance():
    # the balance check can fail: the same field with half its wall pressure no
    # longer carries the sector's weight
    f = radial_field(15.0, 30.0, 40.0)
    flipped = type(f)(**{**f.__dict__, "S_n": 0.5 * f.S_n})
    assert abs(vertical_balance(flipped)) > 0.1


@pytest.mark.parametrize("mu", [10.0, 20.0, 25.0, 30.0])
def test_jenike_cone_limit_from_the_ode_matches_the_printed_form(mu):
    # Leung et al. (2019) eqs 5-6; the required accuracy 1e-4 deg (measured <= 7e-12)
    assert cone_limit(mu, 40.0) == pytest.approx(closed_form_cone_limit(mu, 40.0), abs=1e-4)


def test_wedge_mass_flow_limit_is_kinematic():
    # tan(mu) = sin(phi): 26.565 deg at phi = 30, whatever theta_w
    for theta_w in (10.0, 30.0, 60.0):
        assert flow_pattern(theta_w, 26.5, 30.0)["mass_flow"]
        assert not flow_pattern(theta_w, 26.7, 30.0)["mass_flow"]
    fp = flow_pattern(30.0, 20.0, 30.0)
    assert fp["limit_wall_friction"] == pytest.approx(26.565051, abs=1e-6)
    # the velocity factor falls from the axis to the wall but stays positive
    v = velocity_factor(radial_field(30.0, 20.0, 30.0))
    assert v[0] == 1.0 and np.all(np.diff(v) < 0) and v[-1] > 0 and fp["wall_velocity"] > 0


def _filling_2d(mu):
    from fem_hopper.run import run
    from fem_hopper.solver import loading_programme
    case = case_from_dict({
        "hopper": {"theta_w": 30.0, "wall_friction": mu, "z1": 1.0, "z2": 5.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 1.0, "steps": 1}, "model": {"kind": "2d"}})
    steps = sum(t.filling for t in loading_programme(case))
    try:
        states = [s for s, _, _ in run(case) if s.u1_bar == 0.0]
    except SolverError:
        return False
    return len(states) == steps


def test_the_kinematic_limit_is_one_of_flow_not_of_statics():
    """The kinematic criterion (tan mu = sin phi: 26.565 deg at phi = 30) says where the
    material stops sliding along the wall in discharge, not where a static state stops
    existing: the 2D model's filling with fully mobilised friction (theta_w = phi = 30)
    converges on both sides of it, at mu = 26 and 27 deg (a wall state is admissible
    while tan(mu) <= tan(phi))."""
    lim = flow_pattern(30.0, 20.0, 30.0)["limit_wall_friction"]
    assert 26.0 < lim < 27.0
    assert _filling_2d(26.0)
    assert _filling_2d(27.0)


def test_check_and_summary_report_the_field_and_warn_outside_mass_flow(tmp_path):
    seed = ROOT / "examples" / "seed.toml"            # mu = phi = 30: funnel flow
    r = cli("check", seed)
    assert r.returncode == 0
    assert "FUNNEL FLOW" in r.stdout and "warning: wall_friction = 30" in r.stderr
    good = ROOT / "examples" / "compare_t15_mu30_phi40.toml"
    r = cli("check", good)
    assert "mass flow" in r.stdout and "warning" not in r.stderr
    assert "sigma_n/(gamma z) = 0.44952" in r.stdout
    r = cli("run", good, "--model", "theory", "--out", tmp_path / "t", "--quiet")
    assert r.returncode == 0, r.stderr
    d = json.loads((tmp_path / "t" / "summary.json").read_text())["derived"]
    assert d["flow_pattern"]["mass_flow"] is True
    assert d["radial_stress_field"]["S_n"] == pytest.approx(0.434203, abs=1e-6)
    assert d["radial_stress_field"]["sigma_n_over_gamma_z"] == pytest.approx(
        d["radial_stress_field"]["S_n"] / math.cos(math.radians(15.0)), rel=1e-14)
    r = cli("run", seed, "--model", "theory", "--out", tmp_path / "s", "--quiet")
    assert r.returncode == 0 and "outside mass flow" in r.stderr


def test_chart_rows_carry_the_radial_column(tmp_path):
    sweep = tmp_path / "s.toml"
    sweep.write_text("[sweep]\ntheta_w = [15.0]\nwall_friction = [20.0, 30.0]\n"
                     "phi = [30.0]\nN = [5.0, 15.0]\n")
    r = cli("chart", sweep, "--out", tmp_path / "c", "--quiet")
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader((tmp_path / "c" / "chart.csv").read_text().splitlines()))
    by_mu = {(x["wall_friction"], x["N"]): x for x in rows}
    ref = radial_field(15.0, 20.0, 30.0).sigma_n_over_gamma_z
    for N in ("5.0", "15.0"):   # the radial field does not depend on N
        # the chart uses 100 RK4 steps: 2e-10 relative against the default 200
        assert float(by_mu[("20.0", N)]["radial_sigma_n_over_gamma_z"]) == \
            pytest.approx(ref, rel=1e-9)
        assert by_mu[("20.0", N)]["mass_flow"] == "True"
        assert by_mu[("30.0", N)]["mass_flow"] == "False"

