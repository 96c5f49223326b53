"""The conical hopper (S = 2): the slice theory against the cone's own ODEs, the
fully passive column against its closed form, EN 1991-4's exponent, and the 1D FE
against the theory; the case key and its refusals."""

import math
import subprocess
import sys

import numpy as np
import pytest

from fem_hopper.case import case_from_dict
from fem_hopper.errors import CaseError
from fem_hopper.model1d import SliceFE
from fem_hopper.run import run as run_case
from fem_hopper.theory import en1991
from fem_hopper.theory.elastic import ElasticBasis, elastic_solution
from fem_hopper.theory.slice_theory import SliceTheory

# cones nobody tuned the code on: (theta_w, mu, phi, nu, N)
CONES = [(20.0, 20.0, 30.0, 0.3, 10.0), (12.0, 27.0, 36.0, 0.25, 7.0),
         (33.0, 14.0, 41.0, 0.35, 13.0)]


def cone_case(theta_w, mu, phi, nu, N, psi=0.0, **tables):
    data = {"hopper": {"shape": "cone", "theta_w": theta_w, "wall_friction": mu,
                       "z1": 1.0, "z2": N},
            "material": {"E": 1.0, "nu": nu, "phi": phi, "psi": psi, "c": 0.0,
                         "gamma": 1.0}}
    return case_from_dict({**data, **tables})


def fd(f, z, h=1e-5):
    return (f(z + h) - f(z - h)) / (2 * h)


def cone_strains(sz, sx, nu):
    """(eps_x, eps_z) of 3D Hooke's law with sigma_theta = sigma_r = sigma_x (E = 1)."""
    return (1 - nu) * sx - nu * sz, sz - 2 * nu * sx


def zone_residual(th, part, ufun, za, zb, plastic):
    """Residuals of the cone's equilibrium d(z^2 sigma_z)/dz = 2 alpha1 z sigma_x - z^2
    and of its kinematics (elastic: u/z = eps_x, u' = eps_z; passive: eps_z^p =
    -2 M eps_x^p, both the radial and the hoop plane flowing), relative to scale."""
    z = np.linspace(za, zb, 41)[1:-1]
    z = z[(z - za > 2e-5) & (zb - z > 2e-5)]
    if zb - za < 1e-3 or len(z) == 0:
        return 0.0
    sz, sx = part.sigma_z(z), part.sigma_x(z)
    eq = fd(lambda s: s * s * part.sigma_z(s), z) - (2 * th.alpha1 * z * sx - z * z)
    res = [np.max(np.abs(eq)) / (np.max(np.abs(2 * th.alpha1 * z * sx)) + np.max(z * z))]
    u, du = ufun(z), fd(ufun, z)
    ex, ez = cone_strains(sz, sx, th.nu)
    scale = np.max(np.abs(du)) + np.max(np.abs(u / z)) + 1e-300
    if not plastic:
        res += [np.max(np.abs(u / z - ex)) / scale, np.max(np.abs(du - ez)) / scale]
    else:
        res += [np.max(np.abs((du - ez) + 2 * th.M * (u / z - ex))) / scale,
                np.max(np.abs(sx - th.k * sz)) / np.max(np.abs(sx))]
    # the hoop stress equals the radial one in every zone
    res.append(np.max(np.abs(part.sigma_y(z) - sx)) / np.max(np.abs(sx)))
    return max(res)


@pytest.mark.parametrize("cone", CONES)
@pytest.mark.parametrize("psi", [0.0, 10.0])
def test_every_cone_zone_satisfies_the_cones_odes(cone, psi):
    th = SliceTheory.from_case(cone_case(*cone, psi=psi))
    assert th.S == 2
    u = [0.0, 0.5 * th.u1_first_passive, 1.001 * th.u1_first_passive,
         0.3 * th.u1_fully_passive, 0.9 * th.u1_fully_passive, 1.2 * th.u1_fully_passive]
    stages = set()
    for snap in (th.snapshot(x) for x in u):
        stages.add(snap.stage)
        for za, zb, label, part, ufun in snap.parts:
            # central differences with h = 1e-5 err by ~h^2 |f'''| ~ 1e-9 relative
            assert zone_residual(th, part, ufun, za, zb, label != "elastic") <= 1e-8
        assert abs(float(snap.parts[-1][3].sigma_z(th.N))) <= 1e-12 * th.N
        assert float(snap.parts[0][4](1.0)) == pytest.approx(snap.u1, rel=1e-9, abs=1e-9)
        # the interfaces are continuous in both stresses and in w
        for left, right in zip(snap.parts[:-1], snap.parts[1:]):
            z0 = left[1]
            for f in ("sigma_z", "sigma_x"):
                a, b = getattr(left[3], f)(z0), getattr(right[3], f)(z0)
                assert float(a) == pytest.approx(float(b), rel=1e-9, abs=1e-12)
            assert float(left[4](z0)) == pytest.approx(float(right[4](z0)), rel=1e-9)
    assert stages == {"filling", "discharge-1", "discharge-2", "discharge-3"}


def test_the_fully_passive_cone_is_the_power_law():
    for theta_w, mu, phi, nu, N in CONES:
        case = cone_case(theta_w, mu, phi, nu, N)
        th = SliceTheory.from_case(case)
        m = 2 * case.alpha1 * case.k - 3
        z = np.linspace(1.0, N, 201)
        sz = th.snapshot(1.5 * th.u1_fully_passive).evaluate(z)["sigma_z"]
        closed = (z / m) * (1 - (z / N) ** m)
        assert np.max(np.abs(sz - closed)) <= 1e-9 * np.max(closed)


def test_the_en1991_exponent_is_the_passive_cone_slice():
    # EN 1991-4's power law p_v ~ (x/h_h) - (x/h_h)^n with n = S (F (1 + mu cot beta) - 1),
    # F = k/(1 - tan mu tan beta) the wall pressure over the mean vertical stress, is
    # the passive slice sigma_z = (z/m)(1 - (z/N)^m) with n = m + 1
    for theta_w, mu, phi, nu, N in CONES:
        case = cone_case(theta_w, mu, phi, nu, N)
        th = SliceTheory.from_case(case)
        F = case.k * case.wall_factor
        n = en1991.exponent_n(F, case.tan_mu, theta_w, S=2)
        assert n == pytest.approx(th.top.m + 1, rel=1e-12)


def test_the_cones_resonance_is_finite_and_continuous():
    # det(I - M) = (6 - 2 alpha1 (1 + 2 nu))/(1 - nu) vanishes at alpha1 = 3/(1 + 2 nu)
    nu = 0.3
    a_res = 3 / (1 + 2 * nu)
    assert ElasticBasis(nu, a_res, S=2).resonant
    z = np.linspace(1.0, 8.0, 101)
    sols = []
    for a in (a_res - 1e-6, a_res, a_res + 1e-6):
        e = elastic_solution(ElasticBasis(nu, a, S=2), 8.0, 0.7)
        sols.append(np.concatenate([e.sigma_z(z), e.sigma_x(z), e.u(z)]))
        assert np.all(np.isfinite(sols[-1]))
    for s in sols:
        assert np.max(np.abs(s - sols[1])) <= 1e-5 * np.max(np.abs(sols[1]))
    th = SliceTheory(nu, a_res, 3.0, 8.0, plasticity=False, S=2)
    za, zb, _, part, ufun = th.snapshot(0.4).parts[0]
    assert zone_residual(th, part, ufun, za, zb, False) <= 1e-8


def fe_against_theory(cone, elements):
    """Max over the recorded states of |sigma_x^FE - sigma_x| / max sigma_x (sigma_n
    is sigma_x times the wall factor), one state per stage and two in stage 2."""
    base = cone_case(*cone)
    th = SliceTheory.from_case(base)
    ufp = th.u1_fully_passive
    record = [0.5 * th.u1_first_passive, 0.3 * ufp, 0.7 * ufp, 1.3 * ufp]
    case = cone_case(*cone, discharge={"u1_bar_max": record[-1], "steps": 40,
                                       "record": record},
                     model={"elements": elements})
    errors, stages = [], []
    for state, recorded, _ in run_case(case, SliceFE(case)):
        if recorded:
            snap = th.snapshot(state.u1_bar)
            ref = snap.evaluate(state.z_bar)["sigma_x"]
            errors.append(np.max(np.abs(state.sigma_x_bar - ref)) / np.max(ref))
            stages.append(snap.stage)
    return max(errors), stages


@pytest.mark.parametrize("cone", CONES[:2])
def test_the_cone_1d_fe_equals_the_cone_theory(cone):
    # 400 P2 elements: the wedge's FE meets its theory to 2e-4 in sigma_n over the
    # stages at this resolution (fem-hopper verify, check 3); the cone to the same bar
    error, stages = fe_against_theory(cone, 400)
    assert stages == ["filling", "discharge-1", "discharge-2", "discharge-2", "discharge-3"]
    assert error <= 2e-4, error


def test_the_cone_1d_tangent_is_the_residuals_derivative():
    case = cone_case(*CONES[0], model={"elements": 12})
    fe = SliceFE(case)
    # a compressive field (eps_z, eps_x > 0) whose return reaches both the passive
    # edge (eps_x large near the outlet) and the elastic region: the tangent is
    # consistent there (at the apex it is a deliberate fraction of the elastic one)
    z = np.sort(fe.basis.doflocs[0])
    w = 0.02 * (z - 1.0) + 0.4 * np.exp(-3 * (z - 1.0))
    w[0] = 0.4
    state = fe.initial_state()
    ev = fe.evaluate(w, state, 1.0)
    regions = set(np.unique(ev.trial["region"]))
    assert len(regions) >= 2, regions
    K = np.zeros((fe.ndofs, fe.ndofs))
    u = fe.band
    for j in range(fe.ndofs):         # the banded tangent, unpacked
        for i in range(max(0, j - u), min(fe.ndofs, j + u + 1)):
            K[i, j] = ev.tangent[u + i - j, j]
    h = 1e-7
    for j in range(fe.ndofs):
        e = np.zeros(fe.ndofs)
        e[j] = h
        col = (fe.evaluate(w + e, state, 1.0).residual
               - fe.evaluate(w - e, state, 1.0).residual) / (2 * h)
        assert np.allclose(K[:, j], col, rtol=1e-6, atol=1e-6 * np.abs(K).max())
    R, Ks = fe.assembled(w, state, 1.0)
    assert np.allclose(R, ev.residual, atol=1e-12) and np.allclose(Ks.toarray(), K, atol=1e-12)


def test_the_shape_key_is_validated():
    base = {"hopper": {"theta_w": 20.0, "wall_friction": 20.0, "z1": 1.0, "z2": 5.0},
            "material": {"E": 1e7, "nu": 0.3, "phi": 30.0, "psi": 0.0, "c": 0.0,
                         "gamma": 1e4}}
    assert case_from_dict(base).shape == "wedge" and case_from_dict(base).S == 1
    with pytest.raises(CaseError, match=r"\[hopper\] shape = 'pyramid' is not one of "
                                        r"wedge, cone"):
        case_from_dict({**base, "hopper": {**base["hopper"], "shape": "pyramid"}})
    cone = {**base, "hopper": {**base["hopper"], "shape": "cone"}}
    with pytest.raises(CaseError, match="deformation_theory = true needs"):
        case_from_dict({**cone, "model": {"deformation_theory": True}})
    assert case_from_dict(cone).derived()["shape"] == "cone"
    assert case_from_dict({**cone, "model": {"kind": "2d"}}).shape == "cone"


def test_a_cone_run_writes_its_shape_and_hoop_stress(tmp_path):
    path = tmp_path / "cone.toml"
    path.write_text('[hopper]\nshape = "cone"\ntheta_w = 20.0\nwall_friction = 20.0\n'
                    'z1 = 1.0\nz2 = 5.0\n[material]\nE = 1e7\nnu = 0.3\nphi = 30.0\n'
                    'psi = 0.0\nc = 0.0\ngamma = 1e4\n[discharge]\nu1_bar_max = 5.0\n'
                    'steps = 5\n[model]\nelements = 40\n')
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "fem_hopper", "run", str(path), "--out",
                        str(out), "--quiet"], capture_output=True, text=True, check=False)
    assert r.returncode == 0, r.stderr
    import json
    summary = json.loads((out / "summary.json").read_text())
    assert summary["derived"]["shape"] == "cone" and summary["derived"]["S"] == 2
    assert math.isfinite(summary["derived"]["alpha1"])


def test_the_cones_flow_pattern_is_jeniks_limit_from_the_cone_field():
    from fem_hopper.theory.derived import derived, flow_warning
    from fem_hopper.theory.radial import cone_limit
    for theta_w, mu, phi, nu, N in CONES:
        d = derived(cone_case(theta_w, mu, phi, nu, N))
        fp, field = d["flow_pattern"], d["radial_stress_field"]
        assert field["geometry"] == "cone" and "wedge" in field
        # the limit is where the cone field's own ODE loses its axis stress (phi > 30)
        if phi > 30:
            assert fp["limit_theta_w"] == pytest.approx(cone_limit(mu, phi), abs=1e-6)
            assert field["jenike_theta_c"] == pytest.approx(fp["limit_theta_w"], abs=1e-6)
        assert fp["mass_flow"] == (theta_w < fp["limit_theta_w"])
        # at the limiting wall friction the limit half-angle is theta_w itself
        at = derived(cone_case(theta_w, fp["limit_wall_friction"], phi, nu, N))
        assert at["flow_pattern"]["limit_theta_w"] == pytest.approx(theta_w, abs=1e-8)
        # EN 1991-4: the same factors F as the wedge of these angles, twice its exponent
        wedge = derived(case_from_dict({
            "hopper": {"theta_w": theta_w, "wall_friction": mu, "z1": 1.0, "z2": N},
            "material": {"E": 1.0, "nu": nu, "phi": phi, "psi": 0.0, "c": 0.0,
                         "gamma": 1.0}}))["en1991_4"]
        assert d["en1991_4"]["F_discharge"] == wedge["F_discharge"]
        assert d["en1991_4"]["n_discharge"] == pytest.approx(2 * wedge["n_discharge"],
                                                             rel=1e-12)
    funnel = cone_case(30.0, 20.0, 40.0, 0.3, 5.0)
    assert "limiting cone half-angle 26.99 deg" in flow_warning(funnel)


def test_a_low_friction_angle_gives_no_cone_limit_and_says_so():
    # sin phi <= 1/3: the printed criterion's acos has no argument in range; derived
    # (and so check) must still answer for both shapes
    from fem_hopper.theory.derived import derived, flow_warning
    cone = cone_case(20.0, 10.0, 15.0, 0.45, 5.0)
    d = derived(cone)
    assert math.isnan(d["flow_pattern"]["limit_theta_w"]) and not d["flow_pattern"]["mass_flow"]
    assert "gives no limiting half-angle" in flow_warning(cone)
    wedge = case_from_dict({"hopper": {"theta_w": 20.0, "wall_friction": 10.0, "z1": 1.0,
                                       "z2": 5.0},
                            "material": {"E": 1.0, "nu": 0.45, "phi": 15.0, "psi": 0.0,
                                         "c": 0.0, "gamma": 1.0}})
    assert derived(wedge)["flow_pattern"]["mass_flow"]       # tan 10 < sin 15


def test_a_wall_rougher_than_the_material_gives_no_cone_limit_and_says_so():
    # mu > phi: the wall condition sin mu = sin phi sin b has no root, so neither the
    # cone field nor Jenike's limit exists; check and the chart must still answer
    from fem_hopper.theory.derived import derived, flow_warning
    from fem_hopper.theory.radial import closed_form_cone_limit
    assert math.isnan(closed_form_cone_limit(40.0, 36.0))
    assert closed_form_cone_limit(36.0, 36.0) < 0      # mu = phi: a limit, below 0 deg
    cone = cone_case(15.0, 40.0, 36.0, 0.3, 4.0)
    fp = derived(cone)["flow_pattern"]
    assert math.isnan(fp["limit_theta_w"]) and not fp["mass_flow"]
    assert "wall_friction = 40 deg > phi = 36 deg: no radial stress field" in flow_warning(cone)
