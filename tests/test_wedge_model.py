"""The 2D wedge model: mesh, constraints, friction law, the way into filling, outputs.

The wall contact has its own tests (test_contact.py), and so do the checks that run
a case again (test_checks.py).
"""

import json
import math
import re

import meshio
import numpy as np
import pytest
from conftest import cli, small_wedge

from fem_hopper.case import case_from_dict
from fem_hopper.run import run as run_case
from fem_hopper.wedge.mesh import wedge_mesh, write_mesh
from fem_hopper.wedge.model import WedgeFE, load_mesh


def wedge_case(**model):
    discharge = model.pop("discharge", {"u1_bar_max": 1.0, "steps": 4, "record": [1.0]})
    return small_wedge(discharge, model.pop("solver", {}), **model)


@pytest.mark.parametrize("half", [True, False])
def test_mesh_covers_the_trapezoid_with_named_boundaries(tmp_path, half):
    m = wedge_mesh(30.0, 1.0, 3.0, 0.3, half=half)
    p, t = m.points[:, :2], m.cells_dict["triangle"]
    a, b = p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]]
    area = 0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    assert np.all(area > 0)
    exact = math.tan(math.radians(30.0)) * (3.0 ** 2 - 1.0) * (0.5 if half else 1.0)
    assert area.sum() == pytest.approx(exact, rel=1e-12)
    write_mesh(m, tmp_path / "w.msh")
    back = meshio.read(tmp_path / "w.msh")
    assert set(back.field_data) >= {"wall", "outlet", "surface", "hopper"}
    assert ("axis" in back.field_data) == half


def test_mesh_file_without_a_wall_is_refused(tmp_path):
    m = wedge_mesh(30.0, 1.0, 3.0, 0.5, half=True)
    m.field_data.pop("wall")
    write_mesh(m, tmp_path / "nowall.msh")
    case = wedge_case(mesh=str(tmp_path / "nowall.msh"))
    with pytest.raises(ValueError, match="no boundary named 'wall'"):
        load_mesh(case)


def test_run_2d_writes_fields_that_pyvista_reads(wedge_file, tmp_path):
    import pyvista as pv
    out = tmp_path / "out"
    case = wedge_file({"u1_bar_max": 0.5, "steps": 2, "record": [0.5]})
    r = cli("run", case, "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr
    # the solver's log of how increments were reached: none needed a recovery here
    summary = json.loads((out / "summary.json").read_text())
    assert summary["viscous_walks"] == summary["patient_newton"] == []
    assert isinstance(summary["viscous_walks"], list)
    grid = pv.read(out / "fields" / "state_0001.vtu")
    for name in ("displacement", "stress", "sigma_1", "sigma_3",
                 "plastic_strain", "plastic_fraction"):
        assert name in grid.array_names
    # the wall values on the wall polyline, part 1 of the PVD: every point finite, the
    # outlet corner (no pressure is read there: its node carries the outlet's reaction
    # too) showing its neighbour's one-sided value, and the same sigma_n as profiles.csv
    wall = pv.read(out / "fields" / "wall_0001.vtu")
    sn = np.asarray(wall.point_data["sigma_n_bar"])
    assert np.asarray(wall.points)[:, 0].min() > 0   # a half mesh: the right wall only
    assert np.isfinite(sn).all() and np.isfinite(wall.point_data["tau_w_bar"]).all()
    zw = np.asarray(wall.point_data["z_bar"])
    corner, above = np.argsort(zw)[:2]
    assert sn[corner] == sn[above]
    assert wall.n_cells == (sn.size - 1) // 2 and "tau_w" in wall.array_names
    # the PVD's timestep is a multiblock with named blocks
    assert 'file="fields/state_0001.vtm"' in (out / "fields.pvd").read_text()
    blocks = pv.read(out / "fields.pvd")[0]
    assert blocks.keys() == ["hopper", "wall"]
    assert blocks["wall"].n_points == wall.n_points and blocks["hopper"].n_cells == grid.n_cells
    import csv
    last = [r for r in csv.DictReader((out / "profiles.csv").read_text().splitlines())
            if r["step"] == str(json.loads((out / "summary.json").read_text())
                                ["last_converged"]["step"])]
    assert last and all(r["sigma_n_bar"] not in ("", "nan") for r in last)
    for r in last:
        k = np.argmin(np.abs(zw - float(r["z_bar"])))
        assert sn[k] == pytest.approx(float(r["sigma_n_bar"]), rel=1e-9, abs=1e-12)
    frac = np.asarray(grid.cell_data["plastic_fraction"])
    assert frac.min() >= 0 and frac.max() <= 1 and frac.max() > 0
    assert (out / "plastic_0001.png").stat().st_size > 5000
    assert grid.n_cells > 50
    assert (out / "axis.csv").read_text().startswith("step,u1_bar,z,z_bar,sigma_z")
    assert "sigma_n" in (out / "profiles.csv").read_text().splitlines()[0]
    # history's maximum wall pressure is read above the outlet corner (where the 2D
    # sigma_n is NaN at the corner point and singular next to it), as in the profiles
    import csv
    hist = list(csv.DictReader((out / "history.csv").read_text().splitlines()))
    prof = [r for r in csv.DictReader((out / "profiles.csv").read_text().splitlines())
            if r["step"] == hist[-1]["step"] and float(r["z_bar"]) > 1.2]
    assert all(math.isfinite(float(r["sigma_n_max_bar"])) for r in hist)
    assert float(hist[-1]["sigma_n_max_bar"]) == max(float(r["sigma_n_bar"]) for r in prof)


def test_wall_friction_not_below_phi_is_refused(case_file, tmp_path):
    r = cli("run", case_file(model={"kind": "2d"}), "--out", tmp_path / "o")
    assert r.returncode == 2
    assert "wall_friction = 30 deg is not < [material] phi = 30 deg" in r.stderr
    assert not (tmp_path / "o").exists()


def test_mesh_command(case_file, tmp_path):
    out = tmp_path / "m" / "w.msh"
    r = cli("mesh", case_file(), "-o", out, "--half", "--h", "0.5")
    assert r.returncode == 0 and out.is_file()
    assert "boundaries wall, outlet, surface, axis" in r.stderr
    r = cli("mesh", case_file(), "-o", out)
    assert r.returncode == 2 and "exists" in r.stderr
    r = cli("mesh", case_file(), "-o", tmp_path / "w.vtu")
    assert r.returncode == 2 and "does not end in .msh" in r.stderr


def test_regularising_cohesion_barely_moves_the_wall_pressure(monkeypatch):
    """Halving COHESION_2D (1e-3 -> 5e-4 gamma z1) changes sigma_n away from the outlet
    corner (z_bar > 1.2) by 6-8e-4 relative (measured); the effect is linear in c, so
    the whole regularisation is worth ~1.5e-3. Bar: 2e-3 for the halving."""
    import fem_hopper.wedge.regularisation as reg
    case = case_from_dict({
        "hopper": {"theta_w": 30.0, "wall_friction": 20.0, "z1": 1.0, "z2": 5.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 2.0, "steps": 8, "record": [2.0]}, "model": {"kind": "2d"}})
    runs = []
    for c in (1e-3, 5e-4):
        monkeypatch.setattr(reg, "COHESION_2D", c)
        runs.append([s for s, r, _ in run_case(case, WedgeFE(case, h=0.2)) if r])
    for a, b in zip(*runs):
        sel = a.z_bar > 1.2
        diff = np.abs(a.sigma_n_bar[sel] - b.sigma_n_bar[sel]).max()
        assert diff <= 2e-3 * np.abs(b.sigma_n_bar[sel]).max()
        assert diff > 0   # it does act


def test_compare_writes_the_three_models_side_by_side(wedge_file, tmp_path):
    import csv
    out = tmp_path / "cmp"
    case = wedge_file({"u1_bar_max": 1.0, "steps": 4, "record": [1.0]}, elements=100)
    r = cli("compare", case, "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr
    with open(out / "comparison.csv") as f:
        rows = list(csv.DictReader(f))
    assert {row["state"] for row in rows} == {"0", "1"}
    # the 1D FE against the theory at the same points: the 1D model's own accuracy
    # (100 P2 elements on N = 3: <= 1e-2, check 3 of the verification is far tighter)
    th = np.array([float(x["sigma_n_bar_theory"]) for x in rows])
    d1 = np.array([float(x["sigma_n_bar_1d"]) for x in rows])
    assert np.abs(d1 - th).max() <= 1e-2 * np.abs(th).max()
    assert all(np.isfinite(float(x["sigma_n_bar_2d"])) for x in rows)
    md = (out / "comparison.md").read_text()
    assert "Does the 2D stress depend on z alone?" in md
    # the verdict leads: one line a zone, before the tables
    verdict = md[md.index("## Zone by zone"):md.index("| state |")]
    for zone in ("Body of the wall", "Top quarter", "Near the outlet", "Segment forces",
                 "Overpressure"):
        assert zone in verdict
    # without --check-mesh the verdict says the mesh effect was not measured, and how to
    assert "**2D mesh effect**: not measured; `fem-hopper compare --check-mesh`" in verdict
    assert not (out / "2d_refined").exists()
    # the verdict's total-force ratios are those of comparison_wall_forces.csv
    with open(out / "comparison_wall_forces.csv") as f:
        seg = list(csv.DictReader(f))
    totals = [sum(float(x["N_bar_2d"]) for x in seg if x["state"] == k)
              / sum(float(x["N_bar_theory"]) for x in seg if x["state"] == k) for k in "01"]
    assert f"total wall force 2D / theory {min(totals):.3f} to {max(totals):.3f}" in verdict
    # the paragraph before them answers the question, from the same CSV: 2D / 1D totals
    lead = md[:md.index("## Zone by zone")]
    assert lead.index("**Does vertical flow hold here?**") < lead.index("**How sure")
    ratio = [sum(float(x["N_bar_2d"]) for x in seg if x["state"] == k)
             / sum(float(x["N_bar_1d"]) for x in seg if x["state"] == k) for k in "01"]
    said = re.search(r"total wall force of the 2D wedge is ([\d.]+)% of the 1D slice's "
                     r"\(([\d.]+)% to ([\d.]+)%\)", lead)
    # percentages printed to whole units (a tenth near 100 %): half a unit, 0.005
    for got, want in zip(said.groups(), (np.median(ratio), min(ratio), max(ratio))):
        assert float(got) / 100 == pytest.approx(want, abs=0.005)
    assert "mesh effect was not measured" in lead
    assert (out / "compare_0001.png").stat().st_size > 1000
    assert (out / "peaks.png").stat().st_size > 1000 and "](peaks.png)" in lead
    # each model's own run folder, as `fem-hopper run` writes it: its summary is the
    # model's, and the compare's sigma_n at the recorded states is the run's own
    for m in ("theory", "1d", "2d"):
        summary = json.loads((out / m / "summary.json").read_text())
        assert summary["model"] == m and summary["status"] == "completed"
        assert f"`{m}/`" in md
    with open(out / "2d" / "wall_forces.csv") as f:
        forces = [r for r in csv.DictReader(f) if r["step"] == str(summary["last_converged"]["step"])]
    assert len(forces) == 10
    assert summary["regularisation"]["viscosity_2d_source"] == "model default"
    # the report names what the 2D run ran with: its mesh and its regularisation
    assert (f"The 2D run: {summary['mesh']['triangles']} triangles (generated mesh), "
            "discharge viscosity_2d = 0.004 (model default) (`2d/summary.json`)") in md


def test_compare_refuses_an_invalid_theory_case(case_file, tmp_path):
    r = cli("compare", case_file(material={"nu": 0.2}), "--out", tmp_path / "c")
    assert r.returncode == 2 and "slice theory invalid" in r.stderr
    assert not (tmp_path / "c").exists()


def test_fixed_outlet_holds_the_gate_nodes():
    smooth = WedgeFE(wedge_case(), h=0.5)
    fixed = WedgeFE(wedge_case(outlet="fixed"), h=0.5)
    extra = np.setdiff1d(fixed.prescribed_dofs, smooth.prescribed_dofs)
    assert extra.size > 0 and np.all(extra % 2 == 0)        # only u_x dofs are added
    assert np.all(fixed.prescribed(1.0)[np.isin(fixed.prescribed_dofs, extra)] == 0.0)
    loc = fixed.fe.basis.doflocs[:, extra]
    assert np.allclose(loc[1], 1.0)                          # all on the outlet


def test_friction_tangent_matches_finite_differences():
    """The wall rows of K (friction folded in) against central differences of R,
    for both wall laws, on an elastic wedge at a random displacement. Bar 1e-6
    relative: h = 1e-7 central differences of a smooth (tanh) law."""
    for law in ("full", "regularised"):
        fe = WedgeFE(wedge_case(plasticity=False, wall_law=law, slip_scale=0.05), h=0.6)
        u = np.random.default_rng(1).normal(size=fe.ndofs) * 0.05
        st = fe.initial_state()
        K = fe.evaluate(u, st, 1.0).tangent.K
        cols = fe.dofs.wall_nodes.ravel()[:6]
        h = 1e-7
        for j in cols:
            e = np.zeros(fe.ndofs)
            e[j] = h
            fd = (fe.evaluate(u + e, st, 1.0).residual
                  - fe.evaluate(u - e, st, 1.0).residual) / (2 * h)
            col = K[:, j].toarray().ravel()
            assert np.abs(fd - col).max() <= 1e-6 * np.abs(col).max(), (law, j)


def test_regularised_friction_sticks_and_allows_mu_at_phi(case_file, tmp_path):
    case = wedge_case(wall_law="regularised", slip_scale=0.05)
    fe = WedgeFE(case, h=0.5)
    g, _ = fe.friction.mobilised(np.array([-1.0, 0.0, 1.0]))
    np.testing.assert_allclose(g, [np.tanh(20.0), 0.0, -np.tanh(20.0)])
    r = cli("run", case_file(hopper={"z2": 3.0}, model={"kind": "2d", "wall_law": "regularised"},
                             discharge={"u1_bar_max": 0.2, "steps": 1}),
            "--out", tmp_path / "o", "--quiet")
    # mu = phi: refused with fully mobilised friction, and it converges with this law
    assert r.returncode == 0, r.stderr


def test_passive_wall_points_have_the_mohr_circle_angle():
    """At a plastic wall point with tau = tan(mu) sigma_n the major principal stress
    sits omega = (mu + asin(sin mu / sin phi))/2 = 31.58 deg from the wall normal in
    the passive state (the Mohr circle's point nearer sigma_1). The points labelled
    passive in discharge must show it. They also have sigma_zz > sigma_xx, which is
    why the label is wall-relative (WedgeFE.wall_passive). Bar 1.5 deg on the median:
    the projected vertex stress is a P1 smoothing of quadrature values up to h/3
    off the wall (measured 30.4-31.8 deg, median 31.49, on h = 0.2)."""
    case = case_from_dict({
        "hopper": {"theta_w": 30.0, "wall_friction": 20.0, "z1": 1.0, "z2": 5.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 4.0, "steps": 8, "record": [4.0]}, "model": {"kind": "2d"}})
    fe = WedgeFE(case, h=0.2)
    last = [s for s, r, _ in run_case(case, fe) if r][-1]
    mu, phi, th = (math.radians(a) for a in (20.0, 30.0, 30.0))
    omega = math.degrees(0.5 * (mu + math.asin(math.sin(mu) / math.sin(phi))))
    f = last.fields
    p, S = f["points"], f["point_data"]["stress"].reshape(-1, 3, 3)
    n = np.array([math.cos(th), -math.sin(th)])
    angles, vertical_major = [], []
    on_wall = {round(z, 9): zone for z, zone in zip(last.z_bar, last.zone)}
    for i in np.flatnonzero(np.isclose(p[:, 0], p[:, 2] * math.tan(th), atol=1e-9)):
        if p[i, 2] <= 1.2 or on_wall.get(round(p[i, 2], 9)) != "passive":
            continue
        s2 = S[i][np.ix_([0, 2], [0, 2])]
        v = np.linalg.eigh(s2)[1][:, 1]
        angles.append(math.degrees(math.acos(min(1.0, abs(v @ n)))))
        vertical_major.append(s2[1, 1] > s2[0, 0])
    assert len(angles) >= 4, "no passive zone on the wall at u1_bar = 4"
    assert abs(np.median(angles) - omega) <= 1.5, (np.median(angles), omega)
    assert all(vertical_major)


def test_full_width_model_is_symmetric_and_equals_the_half_model():
    """The full-width mesh is the mirror image of the half mesh, so the full model
    must reproduce the half model, give equal pressures on both walls and zero
    shear on the axis, to round-off (measured 1e-14; bar 1e-10). This is the test
    that the half model's axis condition (u_x = 0, free u_z) is the symmetry plane,
    and that the full solution has not bifurcated into an asymmetric one."""
    case = wedge_case()
    runs = {half: [s for s, r, _ in run_case(case, WedgeFE(case, h=0.3, half=half)) if r]
            for half in (True, False)}
    tw = math.tan(math.radians(30.0))
    for a, b in zip(runs[True], runs[False]):
        sel = a.z_bar > 1.2
        scale = np.abs(a.sigma_n_bar[sel]).max()
        assert np.abs(np.interp(a.z_bar[sel], b.z_bar, b.sigma_n_bar)
                      - a.sigma_n_bar[sel]).max() <= 1e-10 * scale
        p, sn = b.fields["wall"]["points"], b.fields["wall"]["point_data"]["sigma_n_bar"]
        right = np.isclose(p[:, 0], p[:, 2] * tw, atol=1e-9) & np.isfinite(sn)
        left = np.isclose(p[:, 0], -p[:, 2] * tw, atol=1e-9) & np.isfinite(sn)
        r, l = np.argsort(p[right, 2]), np.argsort(p[left, 2])
        assert np.allclose(p[right, 2][r], p[left, 2][l])
        assert np.abs(sn[right][r] - sn[left][l]).max() <= 1e-10 * scale
        ax = b.fields["axis"]
        assert np.abs(ax["tau_xz_bar"]).max() <= 1e-10 * np.abs(ax["sigma_z_bar"]).max()


@pytest.mark.parametrize("wall_law", ["full", "regularised"])
def test_in_place_friction_fold_equals_the_sparse_products(wall_law):
    """The fold of the friction into K on K's own pattern (``WallFriction.fold``) must
    equal its sparse-product form, written out here, K + Tw diag(tan mu g) Nw^T K +
    Tw diag(tan mu rn dg) Tw^T, at a plastic, sliding state, for both wall laws:
    bar 1e-13 of max |K| (round-off of one fold); its pattern stays K's."""
    import scipy.sparse as sp

    case = wedge_case() if wall_law == "full" else wedge_case(wall_law="regularised")
    fe = WedgeFE(case, h=0.3)
    u = np.random.default_rng(5).normal(size=fe.ndofs) * 0.05
    R0, K0, trial = fe.fe.evaluate(u, fe.initial_state(), 1.0)
    assert np.any(trial["region"] != 0)
    Tw, Nw, tan_mu = fe.dofs.Tw, fe.dofs.Nw, case.tan_mu
    g, dg = fe.friction.mobilised(Tw.T @ u)
    rn = Nw.T @ R0
    products = K0 + Tw @ sp.diags(tan_mu * g) @ (Nw.T @ K0)
    if wall_law == "regularised":
        assert np.abs(dg).max() > 0
        products = products + Tw @ sp.diags(tan_mu * rn * dg) @ Tw.T
    R, folded = fe.friction.fold(u, R0, K0.copy())
    assert abs(products - folded).max() <= 1e-13 * abs(products).max()
    np.testing.assert_allclose(R, R0 + Tw @ (tan_mu * g * rn), rtol=0, atol=1e-15)
    assert np.array_equal(folded.indices, K0.indices)
    assert abs(folded - K0).max() > 0   # the fold does act


def test_zone_intervals_merge_runs_along_the_wall():
    from fem_hopper.studies.compare import intervals
    z = np.array([1.0, 1.5, 2.0, 2.5, 3.0])
    zone = np.array(["passive", "passive", "elastic", "active", "active"])
    assert intervals(z, zone) == "passive 1-1.5, elastic 2, active 2.5-3"


def test_viscosity_tends_to_the_rate_independent_discharge():
    """[solver] viscosity_2d (Duvaut-Lions, pseudo-time u1_bar) leaves filling exactly
    as it was and moves the discharge wall pressure by an amount that falls with eta:
    measured at u1_bar = 1 on this mesh 0.95 % of the maximum for eta = 0.01 and
    0.38 % for eta = 0.004 (first order in eta). Bars: 1 % for 0.004 and a drop of
    at least 1.6x from 0.01 to 0.004 (2.5x measured; first order gives 2.5x)."""
    def run(eta):
        case = wedge_case(discharge={"u1_bar_max": 1.0, "steps": 10, "record": [1.0]},
                          solver={"viscosity_2d": eta})
        return [s for s, _, _ in run_case(case, WedgeFE(case, h=0.2))]
    ref = run(0.0)
    away = ref[-1].z_bar > 1.2
    peak = np.nanmax(ref[-1].sigma_n_bar[away])
    diffs = []
    for eta in (0.01, 0.004):
        states = run(eta)
        fill, fill_ref = (next(s for s in reversed(x) if s.u1_bar == 0.0) for x in (states, ref))
        np.testing.assert_array_equal(fill.sigma_n_bar, fill_ref.sigma_n_bar)
        diffs.append(np.nanmax(np.abs(states[-1].sigma_n_bar - ref[-1].sigma_n_bar)[away])
                     / peak)
    assert diffs[1] <= 1e-2
    assert diffs[0] >= 1.6 * diffs[1]




def test_a_non_associated_first_increment_is_entered_along_the_viscosity_homotopy():
    """Grid row 30/10/40/5/0 (psi = 0) on its default mesh: plain Newton from the virgin
    state diverges in the first filling increment, as the whole free surface yields at
    once; the model's start, the viscosity homotopy, reaches it, and its answer is the
    model's own rate-independent solve: Newton from it converges at once."""
    from fem_hopper.solver.newton import Newton, Step
    case = case_from_dict({
        "hopper": {"theta_w": 30.0, "wall_friction": 10.0, "z1": 1.0, "z2": 5.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 40.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "model": {"kind": "2d"}})
    fe = WedgeFE(case)
    state = fe.initial_state()
    step = Step(np.zeros(fe.ndofs), state, state, 0.0, 0.0, 0.2, 0.0)
    newton = Newton(fe, case.tolerance, case.max_iterations)
    assert not step.solve(newton).converged
    entered = fe.start.attempt(newton, step)
    assert entered.converged and "relaxation_steps" not in entered.notes
    again = step.solve(newton, predictor=entered.w)
    assert again.converged and again.iterations <= 2
    assert np.abs(again.w - entered.w).max() <= 1e-8 * np.abs(entered.w).max()


def _filling(case):
    return [s for s, _, _ in run_case(case, WedgeFE(case, h=0.3)) if s.u1_bar == 0.0]


def test_filling_is_self_similar_with_the_load_scaled_cohesion():
    """A cohesionless body under gravity alone with fully mobilised friction, rate
    independent (no filling viscosity): the state at load l is l times the one at
    load 1, so the filling increments after the first land on the secant predictor's
    rescaling (one confirming iteration), and the wall pressure at the end of filling
    is the first increment's scaled by 1/l (to the solver's tolerance, 1e-10; bar
    1e-8). The default filling viscosity (q = 5e-5 a whole increment) departs from
    it by less than 1e-4 of the largest wall pressure."""
    states = _filling(wedge_case(solver={"filling_viscosity_2d": 0.0}))
    assert [s.load_factor for s in states] == pytest.approx([0.2, 0.4, 0.6, 0.8, 1.0])
    assert all(s.iterations <= 2 for s in states[1:])
    first, last = states[0], states[-1]
    ok = np.isfinite(last.sigma_n_bar)
    np.testing.assert_allclose(last.sigma_n_bar[ok], first.sigma_n_bar[ok] / 0.2,
                               rtol=1e-8, atol=1e-8 * np.nanmax(last.sigma_n_bar))
    viscous = _filling(wedge_case())[-1]
    gap = np.nanmax(np.abs(viscous.sigma_n_bar - last.sigma_n_bar))
    assert 0 < gap < 1e-4 * np.nanmax(last.sigma_n_bar)


def test_a_regularised_wall_fills_from_a_shorter_first_step():
    """Grid row 30/30/30/15/0 (the regularised wall at mu = phi, psi = 0) on its default
    mesh: its first filling increment (load 0.2) is not reached even along the
    homotopy, as its first stage's Newton stalls; the problem is not self-similar (the
    wall law has a slip scale), and the step controller's shorter first step fills
    it, reported as the first target's cut-backs."""
    case = case_from_dict({
        "hopper": {"theta_w": 30.0, "wall_friction": 30.0, "z1": 1.0, "z2": 15.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 1.0, "steps": 1},
        "model": {"kind": "2d", "wall_law": "regularised"}})
    out = list(run_case(case))
    first = next(c for c in out if c.state.load_factor == 0.2)
    assert first.cutbacks >= 1 and out[0].state.load_factor < 0.2
    assert out[-1].state.u1_bar == 1.0
