"""The slice theory against its own ODEs (finite differences), BCs and the
reference values of docs/theory.md (an independent solver's)."""

import math

import numpy as np
import pytest

from fem_hopper.errors import TheoryInvalidError
from fem_hopper.theory.elastic import ElasticBasis, elastic_solution
from fem_hopper.theory.slice_theory import SliceTheory


def alpha1(theta_w, mu=30.0):
    return math.tan(math.radians(mu + theta_w)) / math.tan(math.radians(theta_w))


NU = 1 / 3
CASES = [(15.0, 15.0), (30.0, 15.0), (15.0, 5.0), (30.0, 5.0)]


def theory(theta_w, N, psi=0.0):
    return SliceTheory(NU, alpha1(theta_w), 3.0, N, psi=psi)


def fd(f, z, h=1e-5):
    return (f(z + h) - f(z - h)) / (2 * h)


def elastic_strains(sz, sx, nu=NU):
    d = nu / (1 - nu)
    return (1 - nu ** 2) * (sx - d * sz), (1 - nu ** 2) * (sz - d * sx)


def check_zone_odes(th, part, ufun, za, zb, passive):
    """Residuals of equilibrium, compatibility / flow rule, relative to their scale."""
    z = np.linspace(za, zb, 41)[1:-1]
    if len(z) == 0 or zb - za < 1e-3:
        return 0.0
    z = z[(z - za > 2e-5) & (zb - z > 2e-5)]
    sz, sx = part.sigma_z(z), part.sigma_x(z)
    eq = fd(lambda s: s * part.sigma_z(s), z) - (th.alpha1 * sx - z)
    scale = np.max(np.abs(th.alpha1 * sx)) + np.max(z)
    res = [np.max(np.abs(eq)) / scale]
    u, du = ufun(z), fd(ufun, z)
    ex_e, ez_e = elastic_strains(sz, sx)
    uscale = np.max(np.abs(du)) + np.max(np.abs(u / z)) + 1e-300
    if passive is None:   # elastic: u/z = eps_x, u' = eps_z
        res += [np.max(np.abs(u / z - ex_e)) / uscale, np.max(np.abs(du - ez_e)) / uscale]
    else:                  # plastic: eps_z^p = -M eps_x^p
        res += [np.max(np.abs((du - ez_e) + th.M * (u / z - ex_e))) / uscale]
        res += [np.max(np.abs(sx - th.k * sz)) / np.max(np.abs(sx))]
    return max(res)


def states_through_discharge(th):
    u = [0.0, 0.5 * th.u1_first_passive, th.u1_first_passive * 1.001,
         0.3 * th.u1_fully_passive, 0.9 * th.u1_fully_passive,
         1.2 * th.u1_fully_passive]
    return [th.snapshot(x) for x in u]


@pytest.mark.parametrize("theta_w,N", CASES)
@pytest.mark.parametrize("psi", [0.0, 10.0])
def test_every_zone_satisfies_its_odes_and_conditions(theta_w, N, psi):
    th = theory(theta_w, N, psi)
    for snap in states_through_discharge(th):
        for za, zb, label, part, ufun in snap.parts:
            r = check_zone_odes(th, part, ufun, za, zb, None if label == "elastic" else label)
            # central differences with h = 1e-5 err by ~h^2 |f'''| ~ 1e-9 relative
            assert r <= 1e-8, (snap.stage, label, r)
        # boundary conditions: sigma_z(N) = 0, u(1) = u1
        top, bottom = snap.parts[-1], snap.parts[0]
        assert abs(float(top[3].sigma_z(N))) <= 1e-12 * N
        assert float(bottom[4](1.0)) == pytest.approx(snap.u1, rel=1e-9, abs=1e-9)
        # continuity of sigma_z, sigma_x, u, and yield at every interface
        for lo, hi in zip(snap.parts[:-1], snap.parts[1:]):
            z0 = lo[1]
            for f in ("sigma_z", "sigma_x"):
                a, b = float(getattr(lo[3], f)(z0)), float(getattr(hi[3], f)(z0))
                assert a == pytest.approx(b, rel=1e-10, abs=1e-12)
            assert float(lo[4](z0)) == pytest.approx(float(hi[4](z0)), rel=1e-9, abs=1e-12)
            e = lo[3] if lo[2] == "elastic" else hi[3]
            assert float(e.sigma_x(z0)) == pytest.approx(3.0 * float(e.sigma_z(z0)),
                                                         rel=1e-9)


@pytest.mark.parametrize("theta_w,N", CASES)
def test_yield_function_inside_elastic_on_plastic(theta_w, N):
    th = theory(theta_w, N)
    for snap in states_through_discharge(th):
        for za, zb, label, part, _ in snap.parts:
            z = np.linspace(za, zb, 200)[:-1] if zb == N else np.linspace(za, zb, 200)
            sz, sx, sy = part.sigma_z(z), part.sigma_x(z), part.sigma_y(z)
            s = np.sort(np.stack([sz, sx, sy]), axis=0)
            f = (s[2] - s[0]) - (s[2] + s[0]) * 0.5   # sin 30 = 0.5
            scale = s[2] + 1e-300
            if label == "elastic":
                assert np.all(f / scale <= 1e-9), (snap.stage, np.max(f / scale))
            else:
                assert np.max(np.abs(f / scale)) <= 1e-9
                # sigma_y intermediate (the formulation's assumption)
                assert np.all((sy <= np.maximum(sx, sz) * (1 + 1e-12))
                              & (sy >= np.minimum(sx, sz) * (1 - 1e-12)))


# docs/theory.md, Reference values (independent zone solver and FE)
REFERENCE = {
    (15.0, 15.0): {"eta_f": 14.475021, "sz1": 1.189598, "u1s": 0.680155, "eta2": 14.473955,
                       "xi_end": 12.543, "u1_end": 263.8},
    (30.0, 15.0): {"eta_f": 14.385663, "sz1": 1.888939, "u1s": 1.142001, "eta2": 14.383523,
                       "xi_end": 12.227, "u1_end": 298.0},
    (15.0, 5.0): {"eta_f": 4.829201, "sz1": 0.971190, "u1s": 0.556100},
    (30.0, 5.0): {"eta_f": 4.802000, "sz1": 1.329410, "u1s": 0.806328},
}


@pytest.mark.parametrize("key", REFERENCE)
def test_reference_values(key):
    th, ref = theory(*key), REFERENCE[key]
    assert th.eta_filling == pytest.approx(ref["eta_f"], abs=1e-6)   # 6 digits quoted
    assert float(th.snapshot(0.0).parts[0][3].sigma_z(1.0)) == pytest.approx(ref["sz1"],
                                                                             abs=1e-6)
    assert th.u1_first_passive == pytest.approx(ref["u1s"], abs=1e-6)
    if "eta2" in ref:
        assert th.eta_first_passive == pytest.approx(ref["eta2"], abs=1e-6)
        assert th.xi_fully_passive == pytest.approx(ref["xi_end"], abs=1e-3)
        assert th.u1_fully_passive == pytest.approx(ref["u1_end"], abs=0.1)


def test_key_results_match_reference():
    from fem_hopper.case import case_from_dict
    from fem_hopper.theory.model import key_results
    for theta_w, peak, z_peak, local in ((15.0, 4.3326, 9.15, 2.81), (30.0, 6.8201, 8.15, 3.60)):
        case = case_from_dict({
            "hopper": {"theta_w": theta_w, "wall_friction": 30.0, "z1": 1.0, "z2": 15.0},
            "material": {"E": 1.0, "nu": NU, "phi": 30.0, "psi": 0.0, "c": 0.0,
                         "gamma": 1.0}})
        kr = key_results(case)
        assert kr["sigma_n_bar_peak"] == pytest.approx(peak, abs=1e-4)
        assert kr["z_bar_at_sigma_n_peak"] == pytest.approx(z_peak, abs=0.01)
        assert kr["overpressure_local"] == pytest.approx(local, abs=0.005)


@pytest.mark.parametrize("theta_w,N", CASES)
def test_continuous_across_stage_transitions(theta_w, N):
    th = theory(theta_w, N)
    z = np.linspace(1, N, 301)
    for u_star in (th.u1_first_passive, th.u1_fully_passive):
        d = 1e-7 * u_star
        a, b = th.snapshot(u_star - d).evaluate(z), th.snapshot(u_star + d).evaluate(z)
        for f in ("sigma_z", "sigma_x", "u"):
            scale = np.max(np.abs(a[f]))
            # a jump would be O(1); smooth dependence gives ~ d * slope
            assert np.max(np.abs(a[f] - b[f])) <= 1e-5 * scale, (u_star, f)


def resonant_alpha1(nu):
    return (4 - 2 * nu) / (1 + nu)


def test_resonance_is_finite_and_continuous():
    a_res = resonant_alpha1(NU)
    N, z = 10.0, np.linspace(1, 10.0, 101)
    sols = {}
    for a in (a_res - 1e-6, a_res, a_res + 1e-6):
        basis = ElasticBasis(NU, a)
        e = elastic_solution(basis, N, 0.7)
        sols[a] = np.concatenate([e.sigma_z(z), e.sigma_x(z), e.u(z)])
        assert np.all(np.isfinite(sols[a]))
    assert ElasticBasis(NU, a_res).resonant
    ref = sols[a_res]
    for a, s in sols.items():
        assert np.max(np.abs(s - ref)) <= 1e-5 * np.max(np.abs(ref))


def test_resonant_solution_satisfies_odes():
    a = resonant_alpha1(NU)
    th = SliceTheory(NU, a, 3.0, 10.0, plasticity=False)
    snap = th.snapshot(0.4)
    za, zb, _label, part, ufun = snap.parts[0]
    assert check_zone_odes(th, part, ufun, za, zb, None) <= 1e-8


def test_resonance_exists_at_the_documented_angles():
    # docs/theory.md, The elastic zone: mu = 20 deg gives theta_w = 16.472 or 53.528 deg
    for theta in (16.472, 53.528):
        assert alpha1(theta, 20.0) == pytest.approx(resonant_alpha1(NU), abs=2e-3)


def test_invalid_theory_is_refused():
    # nu (1 + k) < 1
    with pytest.raises(TheoryInvalidError, match="intermediate"):
        SliceTheory(0.2, 3.0, 3.0, 5.0)


PAPER_SETS = [(t, n) for t in (15.0, 30.0) for n in (5.0, 10.0, 15.0)]


@pytest.mark.parametrize("theta_w,N", PAPER_SETS)
def test_the_papers_qualitative_conclusions(theta_w, N):
    """What the paper concludes from its figures, asserted on the data behind ours.

    1. Elastic filling: the wall pressure peaks in the middle part of the hopper.
    2. Elastic filling: active (sigma_x < sigma_z) below, passive above; at the
       outlet w = 0, so sigma_x/sigma_z = nu/(1 - nu) exactly.
    3. The elastic filling solution violates the yield condition near the free
       surface (and only there): which is why P' exists.
    4. Discharge: the outlet passive zone P'' grows (xi increases with u1) and,
       once the interface pressure has overtaken the filling peak left in the
       elastic zone, the wall pressure peaks at the moving interface xi; the
       discharge's peak wall pressure sits at xi. (Early in stage 2 the peak is
       still the filling one, and just before P'' meets P' it moves into P'':
       measured, xi at the max holds from 7-33 % to 90-92 % of stage 2 in these
       cases, so 40-85 % is asserted.)
    """
    from fem_hopper.material.mohr_coulomb import MohrCoulomb, yield_function
    a = alpha1(theta_w)
    el = SliceTheory(NU, a, 3.0, N, plasticity=False)
    z = np.linspace(1.0, N, 2001)
    p = el.snapshot(0.0).evaluate(z)
    z_peak = z[np.argmax(p["sigma_x"])]
    assert 1 + 0.25 * (N - 1) < z_peak < 1 + 0.75 * (N - 1)
    ratio = p["sigma_x"][:-1] / p["sigma_z"][:-1]
    assert ratio[0] == pytest.approx(NU / (1 - NU), rel=1e-12)
    switch = z[np.flatnonzero(ratio > 1)[0]]
    assert np.all(ratio[z[:-1] < switch] < 1) and np.all(ratio[z[:-1] >= switch] > 1)
    f = yield_function(np.stack([p["sigma_x"], p["sigma_y"], p["sigma_z"]], -1),
                       MohrCoulomb(1.0, NU, 30.0, 0.0))
    violated = z[f > 1e-12 * np.abs(p["sigma_x"]).max()]
    assert violated.size > 0 and violated.min() > 1 + 0.9 * (N - 1)
    assert np.all(f[z < violated.min()] <= 0)
    # the elasto-plastic filling puts P' where the elastic solution fails
    th = SliceTheory(NU, a, 3.0, N)
    assert th.eta_filling > 1 + 0.9 * (N - 1)
    xis = 1 + (th.xi_fully_passive - 1) * np.linspace(0.4, 0.85, 6)
    u1s = [th.u1_of_xi(x) for x in xis]
    assert np.all(np.diff(u1s) > 0)
    for x, u in zip(xis, u1s):
        snap = th.snapshot(u)
        assert snap.xi == pytest.approx(x, rel=1e-9)
        zz = snap.points(4001)
        sx = snap.evaluate(zz)["sigma_x"]
        # the grid spacing bounds how close the sampled peak can sit to xi
        assert abs(zz[np.argmax(sx)] - x) <= (N - 1) / 4000 + 1e-12
