"""The measures of the robustness studies in verification/: each reads what it says.

The branch-noise study's noise ratio reads about 0.02 for a smooth rate effect and
about 1 for a jump between branches; the saw-tooth study's ratio to the radial
stress field reads 1 on the field itself and a ripple's own amplitude; the untuned
sample's draws span the ranges and shares its docstring states. The records these
scripts wrote are checked in test_records.py.
"""

import math
import sys
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import ROOT

from fem_hopper.case import case_from_dict
from fem_hopper.checks import force_change
from fem_hopper.run import check_case
from fem_hopper.theory.radial import radial_field

sys.path.insert(0, str(ROOT / "verification"))
import branch_noise
import sawtooth
import untuned_2d


def _loads(eta, branch=None):
    """Segment forces of 10 segments over 20 states, with a smooth rate effect
    (linear and quadratic in eta) and, given ``branch``, a jump of one segment's
    force that depends only on which side of 0.004 eta is."""
    u1 = np.arange(1.0, 21.0)
    base = np.outer(np.sqrt(u1), np.linspace(1.0, 0.2, 10))
    out = {}
    for k, f in zip(u1, base):
        f = f * (1 + 3.0 * eta + 40.0 * eta ** 2)
        if branch is not None and eta < 0.004 and k > 10:
            f = f.copy()
            f[4] += branch
        out[k] = f
    return out


def _ratio(branch=None):
    eta = 0.004
    base = _loads(eta, branch)
    c = {f: force_change(base, _loads(f * eta, branch))["segment_change_over_peak_wall_force"]
         for f in (0.5, 0.99, 1.01)}
    return branch_noise.noise_ratio(c[0.5], c[0.99], c[1.01])


def test_a_smooth_rate_effect_reads_two_hundredths_and_a_branch_jump_reads_one():
    # a 1 % change of a smooth effect is 2 % of a 50 % change to first order; the
    # quadratic term here moves it by 2.5 % (0.0205), so the bar is 5 %
    assert _ratio() == pytest.approx(0.02, rel=0.05)
    # a jump taken by any run below 0.004, whether 1 % or 50 % below; the smooth
    # effect rides along in both changes (here 3 % of the jump), so the bar is 10 %
    assert _ratio(branch=0.5) == pytest.approx(1.0, rel=0.1)


def _state(z, sigma_n):
    return SimpleNamespace(z_bar=z, sigma_n_bar=sigma_n)


def test_the_radial_field_itself_reads_one_and_a_ripple_reads_its_amplitude():
    tw, mu, phi = 15.0, 30.0, 40.0
    ref = radial_field(tw, mu, phi).sigma_n_over_gamma_z / math.cos(math.radians(tw))
    z = np.linspace(0.0, 5.0, 201)            # wall points, some outside the window
    zw, r = sawtooth.radial_ratio(_state(z, ref * z), ref)
    assert zw.min() > sawtooth.WINDOW[0] and zw.max() < sawtooth.WINDOW[1]
    out = sawtooth.spread([r], [ref * zw])
    # a linear profile: ratio 1 and no second difference, to round-off
    assert out["ratio_min"] == pytest.approx(1.0, abs=1e-12)
    assert out["ratio_max"] == pytest.approx(1.0, abs=1e-12)
    assert out["roughness"] < 1e-12
    # a +-20 % saw-tooth on alternate points: ratio 0.8 - 1.2, median 1
    ripple = 1.0 + 0.2 * (-1.0) ** np.arange(zw.size)
    out = sawtooth.spread([ripple], [ref * zw * ripple])
    assert (out["ratio_min"], out["ratio_max"]) == pytest.approx((0.8, 1.2), abs=1e-12)
    assert out["ratio_median"] == pytest.approx(1.0, abs=0.2)
    assert out["roughness"] > 0.5      # second differences of 0.8 ref z against max 1.2 ref z


def test_the_draws_span_the_stated_ranges_and_are_valid_cases():
    rng = np.random.default_rng(0)
    draws = [untuned_2d.draw(rng, i) for i in range(400)]
    cases = [case_from_dict(d) for d, _ in draws]
    for case in cases:
        check_case(case)    # every draw is a 2D case the CLI accepts
        assert 10 <= case.theta_w <= 35 and 25 <= case.phi <= 45
        assert 0 <= case.psi <= min(15, case.phi - 20)
        assert 3 <= case.z2 / case.z1 <= 16 and 2e6 <= case.E <= 5e7
        if case.wall_law == "full":
            assert 8 <= case.wall_friction <= case.phi - 3
        else:
            assert case.wall_friction == case.phi
        assert case.c <= 0.05 * case.gamma * case.z1
    n = len(cases)
    # each stated share, from 400 draws (seeded, so deterministic): a binomial's sigma
    # is at most 0.025 (p = 1/2), and 0.087 is 3.5 of it: a wrong share of 1/10 fails
    shares = {"full wall": (sum(c.wall_law == "full" for c in cases) / n, 2 / 3),
              "psi = 0": (sum(c.psi == 0 for c in cases) / n, 1 / 3),
              "c = 0": (sum(c.c == 0 for c in cases) / n, 3 / 4),
              "schema's discharge": (sum(c.discharge_steps == 200 and c.u1_bar_max == 300
                                         for c in cases) / n, 1 / 2),
              "default mesh": (sum(h is None for _, h in draws) / n, 3 / 4)}
    for name, (seen, stated) in shares.items():
        assert abs(seen - stated) < 0.087, name
    # a finer mesh is the default size over 1.5-3
    for case, (_, h) in zip(cases, draws):
        if h is not None:
            ratio = (case.z2 - case.z1) / 24 / h
            assert 1.5 <= ratio <= 3.0 and math.isfinite(ratio)


def test_the_draws_are_the_seeds():
    a, b = untuned_2d.jobs(6, 17), untuned_2d.jobs(6, 17)
    assert [j[1] for j in a] == [j[1] for j in b]
    assert [j[1] for j in a] != [j[1] for j in untuned_2d.jobs(6, 18)]


def test_the_answer_says_how_fine_the_2d_mesh_is():
    """Without --check-mesh the answer quotes the grid's default-density effect, and
    says whether the run's mesh is that density."""
    from fem_hopper.studies.compare_answer import answer

    lo = np.linspace(1.0, 4.6, 10)
    one = np.ones(10)
    table = [{"u1_bar": 1.0, "forces": {"1d": (lo, lo + 0.4, one),
                                        "2d": (lo, lo + 0.4, 1.02 * one)}}]
    case = type("C", (), {"N": 5.0, "shape": "wedge"})()
    default = " ".join(answer(case, table, None, 0.03, (1.0, 0.047)))
    assert "its mesh is the default density" in default and "4.7%" in default
    finer = " ".join(answer(case, table, None, 0.03, (0.5, 0.047)))
    assert "0.5 x the default element size" in finer
    assert "default density" not in " ".join(answer(case, table, None, 0.03, None))
