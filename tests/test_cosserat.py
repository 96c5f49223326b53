"""Elastic micro-rotations (``[solver] cosserat_length_2d``): the operator's closed
forms, the tangent, the wall reactions, and what the length does to the wall loads:
mesh-independent segment forces and the radial stress field (issue 15, parts 2-4)."""

import csv
import functools
import json
import math

import meshio
import numpy as np
import pytest
import scipy.sparse as sp
from conftest import cli, small_wedge
from skfem import Basis, ElementTriP2, ElementVector, MeshTri

from fem_hopper.case import case_from_dict
from fem_hopper.increments import Newton, loading_programme
from fem_hopper.material.mohr_coulomb import MohrCoulomb
from fem_hopper.material.mohr_coulomb_tensor import elastic_update_tensor
from fem_hopper.run import run
from fem_hopper.state import Increment
from fem_hopper.theory.radial import radial_field
from fem_hopper.wall_forces import segment_mean_pressure, wall_forces
from fem_hopper.wedge.assembly import PlaneStrainFE
from fem_hopper.wedge.cosserat import COUPLING_RATIO, couple_update, micro_rotation_operator
from fem_hopper.wedge.model import WedgeFE


def _wedge(length, solver=(), **extra):
    return small_wedge(solver={"cosserat_length_2d": length, **dict(solver)}, **extra)


def _discharging(fe):
    """A state the wedge's micro-rotations act from (a discharge state, whose
    reference kappa is set): here the undeformed one."""
    return dict(fe.initial_state(), couple_ref=np.zeros((fe.nqp, 3)))


def test_operator_energy_matches_its_closed_form_on_the_unit_square():
    """w^T L w = 2 W_c. With u = 0: omega = 1 gives k_s A = 4 G_c; omega = x gives
    k_s / 3 + k_b = 4 G_c / 3 + 4 G l^2 (P2 holds x exactly and the 3-point rule
    integrates x^2 exactly): bar 1e-12, round-off."""
    G, length = 0.4, 0.1
    vb = Basis(MeshTri().refined(2), ElementVector(ElementTriP2()), intorder=2)
    L, wb = micro_rotation_operator(vb, G, length)
    assert L.shape == (vb.N + wb.N,) * 2
    assert abs(L - L.T).max() <= 1e-14
    gc = COUPLING_RATIO * G
    for omega, exact in ((np.ones(wb.N), 4 * gc), (wb.doflocs[0], 4 * gc / 3 + 4 * G * length ** 2)):
        w = np.concatenate([np.zeros(vb.N), omega])
        assert float(w @ L @ w) == pytest.approx(exact, rel=1e-12)


def test_tangent_with_micro_rotations_matches_finite_differences():
    """K against central differences of R (h = 1e-7) in u and omega columns (wall
    nodes, whose rows carry the friction fold, an inner node and micro-rotations),
    elastic wedge at a random displacement: bar 1e-6 of max |K column|. Elastic
    because the 2D apex tangent is deliberately not consistent (wedge/regularised.py)
    and the plastic tangent has its own tests; the micro-rotation part is linear."""
    fe = WedgeFE(_wedge(0.1, plasticity=False), h=0.6)
    assert fe.ndofs == fe.basis.N + fe.rotation_basis.N
    u = np.random.default_rng(3).normal(size=fe.ndofs) * 0.05
    st = _discharging(fe)
    K = fe.evaluate(u, st, 1.0)[1]
    h = 1e-7
    for j in [*fe.wall_nodes.ravel()[:3], 7, fe.basis.N + 2, fe.ndofs - 1]:
        e = np.zeros(fe.ndofs)
        e[j] = h
        fd = (fe.evaluate(u + e, st, 1.0)[0] - fe.evaluate(u - e, st, 1.0)[0]) / (2 * h)
        col = K[:, j].toarray().ravel()
        assert np.abs(fd - col).max() <= 1e-6 * np.abs(col).max(), j


def test_couple_update_keeps_its_bound_and_its_derivatives_are_exact():
    """Random generalised strains, plastic parts and strengths (a third of them 0,
    the free surface's): |tau| <= tau_y (bar 1e-12 relative, round-off), the bound
    active somewhere and inactive somewhere, elastic inside it and for the couple
    stress everywhere, and D and g match central differences in kappa and the
    strength (h = 1e-7, bar 1e-6 of k_s), rate independent and viscous (q = 0.3,
    the overstress form)."""
    rng = np.random.default_rng(5)
    n, ks, kb = 400, 4.0, 0.04
    kappa, kappa_p = rng.normal(size=(n, 3)), 0.3 * rng.normal(size=(n, 3))
    strength = np.where(rng.random(n) < 0.33, 0.0, 3.0 * rng.random(n))
    s, D, g, new = couple_update(kappa, kappa_p, strength, ks, kb)
    assert np.all(np.abs(s[:, 0]) <= strength * (1 + 1e-12))
    bound = g[:, 0] != 0
    assert 0 < bound.sum() < n
    assert np.allclose(s[~bound, 0], ks * (kappa - kappa_p)[~bound, 0], rtol=1e-12)
    assert np.allclose(s[:, 1:], kb * (kappa - kappa_p)[:, 1:], rtol=1e-12)
    assert np.array_equal(new[~bound], kappa_p[~bound])
    assert np.array_equal(new[:, 1:], kappa_p[:, 1:])
    h = 1e-7
    on = strength > 0   # at 0 the bound is one-sided
    for q in (0.0, 0.3):     # rate independent, and Duvaut-Lions viscous
        s, D, g, new = couple_update(kappa, kappa_p, strength, ks, kb, q)
        for a in range(3):
            e = np.zeros(3)
            e[a] = h
            fd = (couple_update(kappa + e, kappa_p, strength, ks, kb, q)[0]
                  - couple_update(kappa - e, kappa_p, strength, ks, kb, q)[0]) / (2 * h)
            assert np.abs(fd - D[:, :, a]).max() <= 1e-6 * ks
        plus = couple_update(kappa, kappa_p, strength + h, ks, kb, q)[0]
        minus = couple_update(kappa, kappa_p, np.maximum(strength - h, 0.0), ks, kb, q)[0]
        assert np.abs(((plus - minus) / (2 * h) - g)[on]).max() <= 1e-6
        # the elastic part of kappa carries the stress
        assert np.allclose(ks * (kappa - new)[:, 0], s[:, 0], rtol=1e-12, atol=1e-12)
    tau_tr = ks * (kappa - kappa_p)[bound, 0]
    viscous = (np.sign(tau_tr) * strength[bound] + 0.3 * tau_tr) / 1.3
    assert np.allclose(s[bound, 0], viscous, rtol=1e-12)


def test_elastic_range_of_the_bounded_terms_is_the_operator():
    """An elastic body (no strength to bound by): the micro-rotations add exactly the
    skfem forms' Hessian of W_c (micro_rotation_operator) to the classical tangent
    (an independent assembly of the same energy): bar 1e-12 of max |L|."""
    mesh, mat, length = MeshTri().refined(2), MohrCoulomb(1.0, 0.3, 30.0, 0.0), 0.1
    fe0, fe1 = PlaneStrainFE(mesh, mat, False), PlaneStrainFE(mesh, mat, False)
    fe1.add_micro_rotations(length)
    u = np.random.default_rng(2).normal(size=fe1.ndofs)
    R1, K1, _ = fe1.evaluate(u, fe1.initial_state(), 0.0)
    R0, K0, _ = fe0.evaluate(u[:fe0.ndofs], fe0.initial_state(), 0.0)
    L, _ = micro_rotation_operator(fe0.basis, mat.G, length)
    pad = sp.block_diag([K0, sp.csr_matrix((fe1.ndofs - fe0.ndofs,) * 2)])
    assert abs(K1 - pad - L).max() <= 1e-12 * abs(L).max()
    R0 = np.concatenate([R0, np.zeros(fe1.ndofs - fe0.ndofs)])
    assert np.abs(R1 - R0 - L @ u).max() <= 1e-12 * np.abs(L @ u).max()


def test_tangent_with_active_bounds_matches_finite_differences():
    """The bounded terms' tangent, the strength's derivative through the symmetric
    tangent included, against central differences of R (h = 1e-7, bar 1e-6 of max
    |K column|) on a wedge at a random displacement where the bound is active at
    most points. The symmetric stress is the elastic update's here (its strength
    is then the elastic stress's): the Mohr-Coulomb tangent has its own tests, and
    its apex tangent is deliberately not consistent. Rate independent: a random
    displacement moves the outlet dofs, on which the viscous ratio depends (the
    driver prescribes them; their columns never enter a correction)."""
    fe = WedgeFE(_wedge(0.3, solver={"viscosity_2d": 0.0}), h=0.6)
    fe.update = elastic_update_tensor
    u = np.random.default_rng(3).normal(size=fe.ndofs) * 0.05
    st = _discharging(fe)
    _, K, trial = fe.evaluate(u, st, 1.0)
    moved = trial["couple_p"][:, 0] != 0
    assert 0.3 < moved.mean() < 1.0
    h = 1e-7
    for j in range(0, fe.ndofs, 3):
        e = np.zeros(fe.ndofs)
        e[j] = h
        fd = (fe.evaluate(u + e, st, 1.0)[0] - fe.evaluate(u - e, st, 1.0)[0]) / (2 * h)
        col = K[:, j].toarray().ravel()
        assert np.abs(fd - col).max() <= 1e-6 * np.abs(col).max(), j


def test_wall_forces_are_the_reactions_with_the_skew_stress():
    """The wall's total normal force is the sum of its nodal normal reactions, the
    micro-rotations' share of the internal force included (trial["force"]): an
    identity to round-off (Simpson's rule on the lumped recovery), bar 1e-12. The
    skew stress does act on the wall: the classical continuum's reactions differ."""
    case = _wedge(0.1)
    fe = WedgeFE(case, h=0.4)
    newton = Newton(fe, 1e-10, 50)
    w, st = np.zeros(fe.ndofs), fe.initial_state()
    for t in loading_programme(case):
        w, trial, *_ = newton.solve(w, st, t.load, t.u1)
        st = fe.commit(trial, t.u1)
    R = trial["force"] - fe.weight
    n = fe.wall_normals
    right = n[:, 0] > 0
    ix, iz = fe.wall_nodes[right, 0], fe.wall_nodes[right, 1]
    reactions = -(R[ix] * n[right, 0] + R[iz] * n[right, 1]).sum()
    state = fe.make_state(w, trial, Increment(1, False, 1.0, 1.0, 1, 0.0))
    assert wall_forces(case, state)[2].sum() == pytest.approx(reactions, rel=1e-12)
    symmetric = fe.internal_force(trial["sigma"]) - fe.weight
    classical = -(symmetric[ix] * n[right, 0] + symmetric[iz] * n[right, 1]).sum()
    assert abs(classical - reactions) > 1e-6 * abs(reactions)
    # a rotation is odd about the symmetry axis: omega = 0 there
    axis = np.unique(fe.rotation_basis.get_dofs("axis").flatten())
    assert np.all(w[fe.basis.N + axis] == 0.0) and np.abs(w[fe.basis.N:]).max() > 0


@functools.cache
def _steady_run(length, h):
    """15/30/40/5/0 (sawtooth.py's first case) filled and discharged to u1_bar = 60."""
    case = case_from_dict({
        "hopper": {"theta_w": 15.0, "wall_friction": 30.0, "z1": 1.0, "z2": 5.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 40.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 60.0, "steps": 60},
        "model": {"kind": "2d"}, "solver": {"cosserat_length_2d": length}})
    return case, [s for s, _, _ in run(case, WedgeFE(case, h=h))]


def test_filling_is_the_classical_continuums_and_omega_starts_at_discharge():
    """The micro-rotations start acting at the end of filling: every filling state is
    the classical model's to the last bit (held, they have no equations, and the
    solves are the classical ones: a non-associated increment can have more than one
    answer, so round-off alone may pick another), omega is 0 there, and the first
    discharge state differs (they act)."""
    runs = []
    for length in (0.1, 0.0):
        case = _wedge(length)
        runs.append((case, [s for s, _, _ in run(case, WedgeFE(case, h=0.4))]))
    (case, cosserat), (_, classical) = runs
    assert len(cosserat) == len(classical)
    for a, b in zip(cosserat, classical):
        fa, fb = wall_forces(case, a)[2], wall_forces(case, b)[2]
        if a.stage == "filling":
            np.testing.assert_array_equal(fa, fb)
            np.testing.assert_array_equal(a.sigma_n_bar, b.sigma_n_bar)
            np.testing.assert_array_equal(a.fields["point_data"]["displacement"],
                                          b.fields["point_data"]["displacement"])
            assert a.residuals == b.residuals
            assert np.abs(a.fields["point_data"]["micro_rotation"]).max() == 0.0
        else:
            assert np.abs(fa - fb).max() > 1e-4 * np.abs(fb).max()


def test_the_outlet_segment_holds_its_load_in_steady_discharge():
    """15/30/40/5/0 on the default mesh with l = 0.05: from u1_bar 15 to 60 the outlet
    segment's force moves by 0.9 % (0.211 to 0.209 gamma z1^2, measured) and the
    total by 0.01 %; bar 3 % and 0.5 %. Session 13's elastic skew stress kept
    growing with u1 at the outlet corner and unloaded that segment: 0.145 to 0.130
    (10 %) over the same states, the total 0.26 %."""
    case, states = _steady_run(0.05, None)
    by_u1 = {round(s.u1_bar, 9): wall_forces(case, s)[2] for s in states}
    a, b = by_u1[15.0], by_u1[60.0]
    assert abs(b[0] - a[0]) <= 0.03 * a[0]
    assert abs(b.sum() - a.sum()) <= 0.005 * a.sum()


# slow (about 4 and 2.5 minutes: the h/2 runs); CI runs the default-mesh steady
# run of the outlet-segment test and the filling, tangent and output tests
@pytest.mark.slow
def test_segment_forces_converge_with_the_mesh_at_a_fixed_length():
    """l = 0.05 z1 on the default mesh (240 triangles) and on h/2 (960): segments 2-10
    at the end of filling and at u1_bar 15 and 60 change by at most 1.6 % of the
    largest (measured; verification/cosserat.csv, which also takes u1_bar 30); bar 2 %. Without the length the
    same pair moves single segments by 12.6 - 15.9 % at u1_bar 15, 30 and 60
    (measured in session 13): the band pattern changes with h."""
    runs = [_steady_run(0.05, h) for h in (None, 4 / 24 / 2)]
    picked = []
    for case, states in runs:
        by_u1 = {}
        for s in states:
            by_u1[round(s.u1_bar, 9)] = wall_forces(case, s)[2]   # the last filling state
        picked.append([by_u1[u] for u in (0.0, 15.0, 60.0)])
    for coarse, fine in zip(*picked):
        assert np.abs(coarse[1:] - fine[1:]).max() <= 0.02 * fine.max()


# slow (about 4 and 2.5 minutes: the h/2 runs); CI runs the default-mesh steady
# run of the outlet-segment test and the filling, tangent and output tests
@pytest.mark.slow
def test_segment_pressures_near_the_outlet_follow_the_radial_stress_field():
    """l = 0.025 z1 on h/2 (960 triangles), every state 6 <= u1_bar <= 60: the mean
    wall pressure of segments 2-5 (z_bar 1.4-3) over the radial stress field's
    gamma z S_n / cos(theta_w) at the segment's middle (Jenike/Sokolovskii, the
    exact steady value of a fully plastic section) is 0.89 - 1.11 (measured,
    verification/cosserat.csv). Bar 0.85 - 1.15: the radial field is the limit of an
    infinite wedge, and this one has an outlet corner below and a free surface at
    N = 5; the classical continuum's segments on this mesh reach 0.80 (at u1_bar =
    30, session 13), outside it."""
    case, states = _steady_run(0.025, 4 / 24 / 2)
    field = radial_field(15.0, 30.0, 40.0)
    reference = field.sigma_n_over_gamma_z / math.cos(math.radians(15.0))
    steady = [s for s in states if s.stage == "discharge" and 6 <= s.u1_bar <= 60]
    assert len(steady) >= 55      # the 55 steady states, and any that cut-backs add
    for s in steady:
        lo, hi, p = segment_mean_pressure(case, s)
        ratio = (p / (reference * 0.5 * (lo + hi)))[1:5]
        assert np.all((ratio > 0.85) & (ratio < 1.15)), (s.u1_bar, ratio)


def _wedge_file(case_file, length):
    return case_file(hopper={"wall_friction": 20.0, "z2": 3.0}, model={"kind": "2d"},
                     discharge={"u1_bar_max": 1.0, "steps": 2, "record": [1.0]},
                     solver={"cosserat_length_2d": length})


def test_run_states_the_continuum_and_writes_the_micro_rotation(case_file, tmp_path):
    out = tmp_path / "o"
    case = _wedge_file(case_file, 0.05)
    r = cli("run", case, "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr
    reg = json.loads((out / "summary.json").read_text())["regularisation"]
    assert reg["cosserat_length_2d"] == 0.05 and reg["continuum"].startswith("Cosserat")
    vtu = max((out / "fields").glob("state_*.vtu"))
    omega = meshio.read(vtu).point_data["micro_rotation"]
    assert np.abs(omega).max() > 0
    with open(out / "wall_forces.csv") as f:
        assert len(list(csv.DictReader(f))) == 20


def test_the_vtu_holds_the_skew_and_couple_stresses_in_their_units(case_file, tmp_path):
    """Filling (micro-rotations held) writes zero skew and couple stresses; discharge
    writes them, with the bound active somewhere (the outlet corner's flow). SI values
    are the normalised ones times their own scales (a rotation gamma z1 / E, a couple
    stress gamma z1^2, a skew stress gamma z1), on a case where those differ from 1."""
    E, gamma, z1 = 2.0e6, 1.5e4, 0.5
    case = case_file(hopper={"wall_friction": 20.0, "z1": z1, "z2": 3 * z1},
                     material={"E": E, "gamma": gamma}, model={"kind": "2d"},
                     discharge={"u1_bar_max": 1.0, "steps": 2, "record": [1.0]},
                     solver={"cosserat_length_2d": 0.05})
    out = tmp_path / "o"
    r = cli("run", case, "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr
    first, *_, last = sorted((out / "fields").glob("state_*.vtu"))
    filled, discharged = meshio.read(first), meshio.read(last)
    for name in ("skew_stress", "couple_stress", "micro_rotation"):
        assert np.abs(filled.point_data[name]).max() == 0.0
    assert np.abs(filled.cell_data["skew_bound_fraction"][0]).max() == 0.0
    pd = discharged.point_data
    assert pd["couple_stress"].shape[1] == 3 and np.abs(pd["couple_stress"][:, 1]).max() == 0
    assert np.abs(pd["skew_stress_bar"]).max() > 0
    assert discharged.cell_data["skew_bound_fraction"][0].max() > 0
    for name, scale in (("micro_rotation", gamma * z1 / E), ("couple_stress", gamma * z1 ** 2),
                        ("skew_stress", gamma * z1)):
        np.testing.assert_allclose(pd[name], pd[name + "_bar"] * scale, rtol=1e-12)


def test_a_negative_length_is_refused_in_one_line(case_file, tmp_path):
    r = cli("run", _wedge_file(case_file, -0.1), "--out", tmp_path / "o")
    assert r.returncode == 2
    assert "cosserat_length_2d" in r.stderr and "-0.1" in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_check_regularisation_halves_the_length_too(case_file, tmp_path):
    """--check-regularisation on a run with micro-rotations and no viscosity repeats it
    with half the length only, and states the change of its wall loads: the copy's
    moduli are the half length's own."""
    out = tmp_path / "o"
    case = case_file(hopper={"wall_friction": 20.0, "z2": 3.0}, model={"kind": "2d"},
                     discharge={"u1_bar_max": 1.0, "steps": 2, "record": [1.0]},
                     solver={"cosserat_length_2d": 0.2, "viscosity_2d": 0.0})
    r = cli("run", case, "--out", out, "--check-regularisation")
    assert r.returncode == 0, r.stderr
    assert ("cosserat_length_2d = 0.1 and 0.202 (the control: 1 % more), and in 2x the "
            "discharge increments at its end") in r.stderr
    assert "half the micro-rotation length moves a wall segment force by" in r.stderr
    reg = json.loads((out / "summary.json").read_text())["regularisation"]
    assert "half_value_effect" not in reg
    effect = reg["half_length_effect"]
    assert effect["half_cosserat_length_2d"] == 0.1 and effect["states_compared"] == 3
    assert effect["segment_change_over_peak_wall_force"] > 0
    # the control: the same run with 1 % more length, its change beside the half one's
    assert effect["control"]["value"] == pytest.approx(0.202, rel=1e-12)
    assert effect["noise_ratio"] == (effect["control"]["segment_change_over_peak_wall_force"]
                                     / effect["segment_change_over_peak_wall_force"])
    assert f"noise ratio {effect['noise_ratio']:.2g}" in r.stderr
    # the finer-increments control is the classical-length run's, in 4 increments
    assert effect["increments_control"]["discharge_steps"] == 4
    fe = WedgeFE(_wedge(0.2), h=0.6)
    half = fe.with_cosserat_length(0.1)
    fresh = WedgeFE(_wedge(0.1), h=0.6)
    assert half._couple == pytest.approx(fresh._couple, rel=1e-14)
    assert fe._couple[1] == pytest.approx(4 * fresh._couple[1])   # the original keeps its own
    assert half.case.cosserat_length_2d == 0.1 and fe.case.cosserat_length_2d == 0.2


def test_the_sweep_is_what_the_docs_say():
    """verification/cosserat.csv against docs/models.md's table and claims: every run
    completes; on h/2 every length's roughness is below the classical continuum's at
    the same viscosity (sawtooth.csv, 0.73) but not the elastic version's
    convergence (it rises from h to h/2 for l = 0.05); the totals at u1_bar 60 do
    not depend on l (within 0.3 %); halving the length moves a segment force by
    8.1 % of the largest or more (the size effect the docs state)."""
    import sys
    from pathlib import Path
    root = Path(__file__).resolve().parent.parent
    sys.path.insert(0, str(root / "verification"))
    import cosserat as sweep
    import sawtooth
    rows = sawtooth.read_rows(root / "verification" / "cosserat.csv")
    models = (root / "docs" / "models.md").read_text()
    assert "\n".join("  " + line for line in sweep.table(rows).splitlines()) in models
    assert len(rows) == 12 and all(r["completed"] == "True" for r in rows)
    classical = [float(r["roughness"]) for r in sawtooth.read_rows(
        root / "verification" / "sawtooth.csv")
        if r["psi"] == "0" and r["theta_w"] == "15" and float(r["viscosity_2d"]) == 0.004
        and r["mesh"] == "h/2"]
    assert len(classical) == 1
    fine = [r for r in rows if r["mesh"] == "h/2"]
    assert all(float(r["roughness"]) < classical[0] for r in fine)
    by = {(r["psi"], r["mesh"], float(r["cosserat_length_2d"])): r for r in rows}
    assert float(by[("0", "h/2", 0.05)]["roughness"]) > float(by[("0", "h", 0.05)]["roughness"])
    for psi in ("0", "10"):
        for mesh in ("h", "h/2"):
            totals = [float(by[(psi, mesh, v)]["total_N_bar"]) for v in (0.0125, 0.025, 0.05)]
            assert max(totals) - min(totals) <= 0.003 * max(totals)
    halves = [float(r["half_length_segment_change"]) for r in rows
              if r["half_length_segment_change"]]
    assert min(halves) >= 0.080     # "8.1 %" in the table


def test_the_grid_with_micro_rotations_is_what_the_readme_says():
    """verification/grid_2d_cosserat_0.025.csv: the 48 default-mesh grid rows with
    cosserat_length_2d = 0.025 all reach u1_bar = 60, with the cut-backs and the
    lowest sigma_n the README quotes, and the half-value effects the README and
    docs/models.md quote (default mesh and h/2)."""
    import sys
    from pathlib import Path
    root = Path(__file__).resolve().parent.parent
    sys.path.insert(0, str(root / "verification"))
    import grid_2d
    every = grid_2d.read_rows(root / "verification" / "grid_2d_cosserat_0.025.csv")
    assert all(r["completed"] == "True" for r in every)      # the h/2 and gmsh rows too
    rows = [r for r in every if r["mesh"] == "h"]
    assert len(rows) == 48
    assert all(r["completed"] == "True" and float(r["u1_bar_reached"]) == 60.0 for r in rows)
    cuts = sum(int(r["cutbacks"]) for r in rows)
    lowest = min(float(r["sigma_n_min_bar"]) for r in rows)
    assert sum(int(r["unsettled_increments"]) for r in rows) == 0
    readme = (root / "README.md").read_text().replace("\n", " ")
    assert (f"{cuts} cut-backs in all, no unsettled contact, lowest sigma_n "
            f"{lowest:.2g}") in readme
    # the half runs (--half): the viscosity's effect and the length's own
    visc = [float(r["half_segment_over_peak_wall_force"]) for r in rows]
    length = [float(r["half_length_segment_over_peak_wall_force"]) for r in rows]
    assert f"at most {100 * max(visc):.2f} % of the peak wall force" in readme
    assert f"{sum(v < 0.01 for v in visc)} of the 48 rows within 1 %" in readme
    models = (root / "docs" / "models.md").read_text().replace("\n", " ")
    within = sum(v < 0.01 for v in length)
    assert f"by up to {100 * max(length):.1f} %" in models.replace("    ", " ")
    assert f"({within} of 48 rows within 1 %" in models.replace("    ", " ")
    fine = [r for r in every if r["mesh"] == "h/2"]
    visc = [float(r["half_segment_over_peak_wall_force"]) for r in fine]
    length = [float(r["half_length_segment_over_peak_wall_force"]) for r in fine]
    flat = " ".join(models.split())
    assert (f"On the 8 h/2 rows: at most {100 * max(visc):.2f} % "
            f"({sum(v < 0.01 for v in visc)} of 8 within 1 %)") in flat
    assert (f"on the h/2 rows by up to {100 * max(length):.2f} % "
            f"({sum(v < 0.01 for v in length)} of 8 within 1 %)") in flat
    assert f"with {sum(int(r['cutbacks']) for r in fine)} cut-backs (elastic: none)" in flat


def test_check_names_the_continuum(case_file):
    r = cli("check", _wedge_file(case_file, 0.05))
    assert r.returncode == 0, r.stderr
    assert ("2D continuum: Cosserat, micro-rotation length l = 0.05 z1 = 0.05 m, in "
            "discharge" in r.stdout)
    r = cli("check", _wedge_file(case_file, 0.0))
    assert "2D continuum: classical (cosserat_length_2d = 0)" in r.stdout


def test_a_branch_switch_while_the_micro_rotations_are_held_is_the_classical_one(
        monkeypatch):
    """While held (filling) the reduced tangent has no omega unknowns, so the critical
    mode must be expanded with that reduction's T: with the full T it raised a
    dimension mismatch (grid row 30/40/40/5/0, regularised wall, l = 0.025, session
    16's re-run). Held, the predictors' displacements are the classical model's to
    the last bit and their micro-rotations 0. The eigenvalue bar is lifted so that
    the (elastic) test state qualifies."""
    from fem_hopper.wedge import branch
    monkeypatch.setattr(branch, "BRANCH_EIGEN_FRACTION", 10.0)
    classical, held = WedgeFE(_wedge(0.0), h=0.5), WedgeFE(_wedge(0.05), h=0.5)
    n_u = classical.ndofs
    w = np.random.default_rng(3).normal(size=held.ndofs) * 1e-3
    w[n_u:] = 0.0
    expected = classical.branch_predictors(w[:n_u], classical.initial_state(), 0.5, 0.0)
    got = held.branch_predictors(w, held.initial_state(), 0.5, 0.0)
    assert held.rotations_held and len(got) == len(expected) == 4
    for (lam_h, p_h), (lam_c, p_c) in zip(got, expected):
        assert lam_h == lam_c
        assert np.array_equal(p_h[:n_u], p_c) and not np.any(p_h[n_u:])
