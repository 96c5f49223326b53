"""The 2D wedge model: mesh, exact wall constraint, friction law, outputs."""

import json
import math

import meshio
import numpy as np
import pytest
from conftest import cli, small_wedge

from fem_hopper.case import case_from_dict, with_overrides
from fem_hopper.regularisation import (
    force_change,
    half_viscosity_effect,
    increments_control,
    segment_normal_forces,
)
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


def test_wall_contact_is_signorini_and_friction_fully_mobilised():
    """At the end of the run, on every wall node: no penetration (u . n = 0 in
    contact, u . n <= 0 released), no pull (compressive normal force in contact,
    zero released) and, in contact, the tangential force tan(mu) times the normal
    one (fully mobilised friction)."""
    case = wedge_case()
    fe = WedgeFE(case, h=0.3)
    last = {}
    run = list(run_case(case, fe, checkpoint=last.update))
    assert run[-1][0].u1_bar == pytest.approx(1.0)
    # the last increment's start: re-evaluating from it reproduces the converged
    # (viscous) stresses; from the committed state the return would be rate independent
    w, state, released = last["w"], last["prev_state"], last["released"]
    assert released.sum() >= 1        # the wall/free-surface corner node lets go
    ix, iz = fe.wall_nodes[:, 0], fe.wall_nodes[:, 1]
    n = fe.wall_normals
    un = w[ix] * n[:, 0] + w[iz] * n[:, 1]
    contact = ~released
    assert np.abs(un[contact]).max() <= 1e-14 * np.abs(w).max()
    assert np.all(un[released] <= 1e-9 * np.abs(w).max())
    from fem_hopper.wedge.assembly import PlaneStrainFE
    R, _, _ = PlaneStrainFE.evaluate(fe, w, state, 1.0)   # internal - gravity, no wall
    f_n = -(R[ix] * n[:, 0] + R[iz] * n[:, 1])        # compressive normal nodal force
    t = np.c_[-n[:, 1], n[:, 0]] * np.sign(n[:, 0])[:, None]   # up along the wall
    f_t = R[ix] * t[:, 0] + R[iz] * t[:, 1]
    # the contact tolerance (1e-9 of the largest force) and the solver's (1e-10)
    assert f_n[contact].min() >= -1e-9 * f_n.max()
    assert np.abs(f_n[released]).max(initial=0.0) <= 1e-8 * f_n.max()
    np.testing.assert_allclose(f_t[contact], fe.tan_mu * f_n[contact], rtol=1e-8,
                               atol=1e-10 * f_n.max())


def test_the_wall_never_pulls_the_seed_case():
    """Issue 15: the seed case in 2D (regularised wall) read -0.386 gamma z1 at the
    wall/free-surface corner with a bilateral wall. With unilateral contact and
    the lumped recovery no sigma_n is below minus the regularising cohesion's
    scale (1e-3 gamma z1), at the end of filling and after discharge starts."""
    case = case_from_dict({
        "hopper": {"theta_w": 15.0, "wall_friction": 30.0, "z1": 1.0, "z2": 15.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 2.0, "steps": 4, "record": [2.0]},
        "model": {"kind": "2d", "wall_law": "regularised"}})
    states = [s for s, r, _ in run_case(case) if r]
    assert len(states) == 2
    for s in states:
        sn = s.sigma_n_bar[np.isfinite(s.sigma_n_bar)]
        assert sn.min() >= -1e-3 and sn.max() > 3.0


def test_a_released_corner_whose_resolve_stalls_is_settled_by_a_smaller_increment():
    """Grid row 15/20/40/5/0 (full wall, psi = 0, default mesh): at u1_bar 17-19 the
    free-surface corner node pulls, and its re-solve over the whole increment
    stalled (relative residual 3e-4 to 2e-3), so the node stayed on the wall and
    sigma_n reached -0.0070 gamma z1. Retrying half the increment with the node
    released (contact.CONTACT_CUTBACKS) settles it: every state's contact is
    settled and sigma_n >= -1e-3 gamma z1 (the regularising cohesion's scale)."""
    case = case_from_dict({
        "hopper": {"theta_w": 15.0, "wall_friction": 20.0, "z1": 1.0, "z2": 5.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 40.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 22.0, "steps": 22},
        "model": {"kind": "2d"}})
    states = [s for s, _, _ in run_case(case)]
    assert states[-1].u1_bar == pytest.approx(22.0)
    assert all(s.contact_settled for s in states)
    assert min(float(np.nanmin(s.sigma_n_bar)) for s in states) >= -1e-3


def test_a_first_increment_whose_release_resolve_stalls_settles_along_a_viscosity_walk():
    """Grid row 15/30/30/5/0 (regularised wall at mu = phi, psi = 0, default mesh): in
    the first filling increment the free-surface corner node pulls and its re-solve
    with the node released stalled, so the increment kept the node on the wall and
    sigma_n reached -0.0045 gamma z1. The re-solve tried again along the viscosity
    walk (a Duvaut-Lions ratio from 1 down to none, the last stage the model's own
    solve) settles it: every state's contact is settled, sigma_n >= -1e-3 gamma z1
    (the regularising cohesion's scale), and no increment was left viscous."""
    case = case_from_dict({
        "hopper": {"theta_w": 15.0, "wall_friction": 30.0, "z1": 1.0, "z2": 5.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 1.0, "steps": 1},
        "model": {"kind": "2d", "wall_law": "regularised"}})
    states = [s for s, _, _ in run_case(case)]
    assert states[-1].u1_bar == pytest.approx(1.0)
    assert all(s.contact_settled for s in states)
    assert min(float(np.nanmin(s.sigma_n_bar)) for s in states) >= -1e-3
    assert all(s.walk_viscous_ratio == 0.0 for s in states)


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
    grid = pv.read(out / "fields" / "state_0001.vtu")
    for name in ("displacement", "stress", "sigma_1", "sigma_3",
                 "plastic_strain", "plastic_fraction"):
        assert name in grid.array_names
    # the wall values on the wall polyline, part 1 of the PVD: no NaN padding, every
    # point but the outlet corner's finite, and the same sigma_n as profiles.csv
    wall = pv.read(out / "fields" / "wall_0001.vtu")
    sn = np.asarray(wall.point_data["sigma_n_bar"])
    assert np.asarray(wall.points)[:, 0].min() > 0   # a half mesh: the right wall only
    assert np.isfinite(sn).sum() == sn.size - 1
    assert wall.n_cells == (sn.size - 1) // 2 and "tau_w" in wall.array_names
    assert 'part="1" file="fields/wall_0001.vtu"' in (out / "fields.pvd").read_text()
    multi = pv.read(out / "fields.pvd")
    assert multi.n_blocks == 2
    import csv
    last = [r for r in csv.DictReader((out / "profiles.csv").read_text().splitlines())
            if r["step"] == str(json.loads((out / "summary.json").read_text())
                                ["last_converged"]["step"])]
    zw, ok = np.asarray(wall.point_data["z_bar"]), np.isfinite(sn)
    for r in last:
        if r["sigma_n_bar"] not in ("", "nan"):
            k = np.argmin(np.abs(zw - float(r["z_bar"])) + np.where(ok, 0, 1e9))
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
    import fem_hopper.wedge.model as m2
    case = case_from_dict({
        "hopper": {"theta_w": 30.0, "wall_friction": 20.0, "z1": 1.0, "z2": 5.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 2.0, "steps": 8, "record": [2.0]}, "model": {"kind": "2d"}})
    runs = []
    for c in (1e-3, 5e-4):
        monkeypatch.setattr(m2, "COHESION_2D", c)
        runs.append([s for s, r, _ in run_case(case, m2.WedgeFE(case, h=0.2)) if r])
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
    verdict = md[md.index("## Verdict"):md.index("| state |")]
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
    assert (out / "compare_0001.png").stat().st_size > 1000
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
            "discharge viscosity_2d = 0.004 (model default), classical continuum") in md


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
    loc = fixed.basis.doflocs[:, extra]
    assert np.allclose(loc[1], 1.0)                          # all on the outlet


def test_friction_tangent_matches_finite_differences():
    """The wall rows of K (friction folded in) against central differences of R,
    for both wall laws, on an elastic wedge at a random displacement. Bar 1e-6
    relative: h = 1e-7 central differences of a smooth (tanh) law."""
    for law in ("full", "regularised"):
        fe = WedgeFE(wedge_case(plasticity=False, wall_law=law, slip_scale=0.05), h=0.6)
        u = np.random.default_rng(1).normal(size=fe.ndofs) * 0.05
        st = fe.initial_state()
        _R, K, _ = fe.evaluate(u, st, 1.0)
        cols = fe.wall_nodes.ravel()[:6]
        h = 1e-7
        for j in cols:
            e = np.zeros(fe.ndofs)
            e[j] = h
            fd = (fe.evaluate(u + e, st, 1.0)[0] - fe.evaluate(u - e, st, 1.0)[0]) / (2 * h)
            col = K[:, j].toarray().ravel()
            assert np.abs(fd - col).max() <= 1e-6 * np.abs(col).max(), (law, j)


def test_regularised_friction_sticks_and_allows_mu_at_phi(case_file, tmp_path):
    case = wedge_case(wall_law="regularised", slip_scale=0.05)
    fe = WedgeFE(case, h=0.5)
    g, _ = fe.friction(np.array([-1.0, 0.0, 1.0]))
    np.testing.assert_allclose(g, [np.tanh(20.0), 0.0, -np.tanh(20.0)])
    r = cli("run", case_file(hopper={"z2": 3.0}, model={"kind": "2d", "wall_law": "regularised"},
                             discharge={"u1_bar_max": 0.2, "steps": 1}),
            "--out", tmp_path / "o", "--quiet")
    # mu = phi: refused with fully mobilised friction, and it converges with this law
    assert r.returncode == 0, r.stderr


def test_start_walk_enters_the_first_increment_through_associated_flow():
    from fem_hopper.increments import Newton
    from fem_hopper.walks import start_walk
    fe = WedgeFE(wedge_case(), h=0.3)
    # the paths: associated flow with 10x, then 1x the cohesion; psi from phi to
    # the model's (the model itself at its end)
    (assoc_path, step_a), (psi_path, step_p) = fe.start_paths
    assert (step_a, step_p) == (1.0, 0.5)
    assert [(v.material.psi, v.cohesion / fe.cohesion) for v in
            (assoc_path(1.0), assoc_path(0.0), psi_path(1.0), psi_path(0.5))] == \
        [(30.0, 10.0), (30.0, 1.0), (30.0, 1.0), (15.0, 1.0)]
    assert psi_path(0.0) is fe
    newton = Newton(fe, 1e-10, 25)
    w0, st0 = np.zeros(fe.ndofs), fe.initial_state()
    w, *_ = start_walk(newton, fe, w0, st0, 0.2, 0.0, None, 50)
    assert fe.material.psi == 0.0 and fe.cohesion == 1e-3   # the real model untouched
    w_plain, *_ = newton.solve(w0, st0, 0.2, 0.0)
    # the same increment's equations: the predictor changes the path, not the answer
    # (both solves stop with quadratic convergence at 1e-10 residual; bar 1e-6)
    assert np.abs(w - w_plain).max() <= 1e-6 * np.abs(w_plain).max()
    assoc = WedgeFE(wedge_case(), h=0.3)
    assoc.material = type(assoc.material)(**{**assoc.material.__dict__, "psi": 30.0})
    assert assoc.start_paths == ()


class _Stage:
    """One stage of a fake start path: R = w - a, which Newton solves only from
    a predictor within ``reach`` of the answer a (further away: a non-finite
    residual, as a 2D stage that diverges)."""

    ndofs, weight, prescribed_dofs = 1, np.ones(1), np.zeros(0, dtype=int)

    def __init__(self, a, reach):
        self.a, self.reach = a, reach

    def prescribed(self, u1):
        return np.zeros(0)

    def evaluate(self, w, state, load):
        r = w - self.a
        return (r if abs(r[0]) <= self.reach else np.full(1, np.nan)), None, {}

    def correction(self, K, R, dwb):
        return -R

    def equations(self, R):
        return R


class _Walked(_Stage):
    """A model whose one start path moves the answer from 0 (s = 1) to its own,
    10 (s = 0), logging the s of every stage it hands out."""

    def __init__(self, reach):
        super().__init__(10.0, reach)
        self.asked = []

        def path(s):
            self.asked.append(s)
            return self if s == 0.0 else _Stage(10.0 * (1.0 - s), reach)
        self.start_paths = ((path, 0.5),)


def test_start_walk_halves_a_step_that_fails():
    """Steps of half the path move the answer by 5, beyond the stages' reach of
    2: the walk halves them to an eighth (1.25) and goes on in eighths to the
    model's own solve. With a reach that would need steps below START_MIN_STEP
    it gives up, and the model's solve from the last answer reached fails."""
    from fem_hopper.errors import DivergedError
    from fem_hopper.increments import Newton
    from fem_hopper.walks import START_MIN_STEP, start_walk
    model = _Walked(2.0)
    w, _, _, res, _ = start_walk(Newton(model, 1e-10, 5), model, np.zeros(1), {}, 1.0,
                                  0.0, np.zeros(1), 10)
    assert w[0] == 10.0 and res == 0.0
    assert model.asked == [1.0, 0.5, 0.75] + [1.0 - k / 8 for k in range(1, 8)]
    # (the model's own solve, s = 0, is the driver's Newton on the model itself)
    far = _Walked(10.0 * START_MIN_STEP / 2)
    with pytest.raises(DivergedError):
        start_walk(Newton(far, 1e-10, 5), far, np.zeros(1), {}, 1.0, 0.0, np.zeros(1), 10)
    assert far.asked == [1.0, 0.5, 0.75, 0.875, 0.9375]


def test_the_start_walk_fills_where_the_fixed_detour_fails():
    """A case tuned on nothing (theta_w 20, mu 15 full, phi 38, N 8, psi 0, 1652
    triangles): with the fixed detour (psi = phi, then halfway, then the model) the
    first increment fails; with its steps halved where one fails it converges, to
    the solver's tolerance (the model's own solve decides it)."""
    from fem_hopper.errors import DivergedError
    from fem_hopper.newton import Newton
    from fem_hopper.walks import start_walk
    case = case_from_dict({
        "hopper": {"theta_w": 20.0, "wall_friction": 15.0, "z1": 1.0, "z2": 8.0},
        "material": {"E": 1.0, "nu": 0.3, "phi": 38.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 1.0, "steps": 1}, "model": {"kind": "2d"}})
    fe = WedgeFE(case, h=0.12)
    assert fe.mesh.t.shape[1] == 1652 and fe.self_similar_start
    w0, st0 = np.zeros(fe.ndofs), fe.initial_state()
    with pytest.raises(DivergedError):
        start_walk(Newton(fe, case.tolerance, case.max_iterations), fe, w0, st0, 0.2, 0.0,
                    None, 2 * case.max_iterations, halve=False)
    w, _, _, res, _ = start_walk(Newton(fe, case.tolerance, case.max_iterations), fe,
                                  w0, st0, 0.2, 0.0, None, 2 * case.max_iterations)
    assert res <= case.tolerance and np.abs(w).max() > 0


def test_filling_is_self_similar_with_the_load_scaled_cohesion():
    """A cohesionless body under gravity alone scales with the load, and the
    regularising cohesion grows with it (WedgeFE.material_at): w(l)/l is the same at
    every filling load. Newton stops at a 1e-10 residual, so the bar is 1e-7."""
    case = wedge_case(discharge={"u1_bar_max": 0.1, "steps": 1, "record": [0.1]})
    fe = WedgeFE(case, h=0.3)
    filling = [s for s, _, _ in run_case(case, fe)
               if s.u1_bar == 0.0]
    assert len(filling) >= 3
    ref = filling[-1]
    for s in filling[:-1]:
        scaled = s.w_bar / s.load_factor
        assert np.abs(scaled - ref.w_bar).max() <= 1e-7 * np.abs(ref.w_bar).max()
        assert np.abs(s.sigma_n_bar / s.load_factor - ref.sigma_n_bar)[1:].max() \
            <= 1e-7 * np.nanmax(ref.sigma_n_bar)


def test_a_failing_first_increment_is_not_cut_back():
    """The virgin increment of a self-similar 2D problem at load l repeats the one
    at load 2l scaled by 1/2: the same iteration count and the same relative
    residuals (to round-off; bar 1e-6 on residuals whose tail is ~1e-11). So
    halving it cannot help, and the driver stops after one attempt."""
    from fem_hopper.errors import SolverError
    from fem_hopper.increments import Newton
    from fem_hopper.walks import start_walk
    fe = WedgeFE(wedge_case(), h=0.3)
    assert fe.self_similar_start
    newton = Newton(fe, 1e-10, 25)
    w0, st0 = np.zeros(fe.ndofs), fe.initial_state()
    runs = []
    for load in (0.2, 0.1):
        runs.append(start_walk(newton, fe, w0, st0, load, 0.0, None, 50))
    (w2, _, its2, _, res2), (w1, _, its1, _, res1) = runs
    assert its1 == its2
    assert np.abs(np.array(res1[:-1]) - np.array(res2[:-1])).max() <= 1e-6 * max(res1)
    assert np.abs(w1 - 0.5 * w2).max() <= 1e-7 * np.abs(w1).max()
    # too few iterations for the first increment: one attempt, then the error
    case = wedge_case(solver={"max_iterations": 2})
    fe = WedgeFE(case, h=0.3)
    calls = []
    solve = Newton.solve

    def counted(self, w0, state0, load, u1, **kw):
        if self.model is fe:   # the real solves, not the detour's variants
            calls.append(load)
        return solve(self, w0, state0, load, u1, **kw)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(Newton, "solve", counted)
        with pytest.raises(SolverError, match="self-similar.*halved down to 0.0625 of the way"):
            for _ in run_case(case, fe):
                pass
    # once, at load 0.2: never at a cut-back load, and the second walk (halving the
    # detour's steps) reuses the first's failed solves instead of repeating them
    assert calls == [0.2]
    # with a real cohesion the problem does not scale, and cut-backs are tried
    assert not WedgeFE(case_from_dict({**case.raw, "material": {
        **case.raw["material"], "c": 0.01}}), h=0.3).self_similar_start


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


def test_discharge_passes_a_bifurcation_by_a_branch_switch(tmp_path):
    """theta_w = 15, mu = 30, phi = 40 deg (examples/compare_t15_mu30_phi40.toml, the
    same increments up to u1_bar = 5.736): at u1_bar = 5.2655 the tangent of the
    converged state has a negative real eigenvalue (measured -9.5e-4) and plain
    cut-back stalls, since the critical mode is not driven by the outlet. The run
    must pass it by a branch switch that summary.json reports (rate independent,
    viscosity_2d = 0), and the switched
    state must be close to the last one before it (a branch next to the old path,
    not a jump: the max sigma_n moves by 1.7e-5 of its maximum at this switch and
    by 1e-3 and 3e-3 at the two later ones of the full run; bar 5 %)."""
    import json
    from pathlib import Path
    src = Path(__file__).resolve().parent.parent / "examples" / "compare_t15_mu30_phi40.toml"
    text = src.read_text().replace("u1_bar_max = 14.34", "u1_bar_max = 5.736") \
        .replace("steps = 60", "steps = 24").replace("record = [0.3089, 6.114, 14.34]",
                                                     "record = [0.3089]")
    # rate independent: the default discharge viscosity takes the run round the
    # bifurcation without a switch, and the switch is what this test is about
    text += "\n[solver]\nviscosity_2d = 0.0\n"
    case = tmp_path / "c.toml"
    case.write_text(text)
    r = cli("run", case, "--model", "2d", "--out", tmp_path / "o", "--quiet")
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    switches = summary["branch_switches"]
    assert switches and all(s["eigenvalue"] < 0 for s in switches)
    # where it switches depends on the increments before: 5.3252 while the step
    # to 5.258 kept an unsettled contact set, 5.3215 (eigenvalue -1.2e-3) once
    # that step was retried at a smaller size and settled (session 7), 5.3252
    # (-9.5e-4) again since the contact re-solve of the step to 4.302 is walked
    # to its rate-independent answer (summary.json viscous_walks, session 9) and
    # the path from there is the first one's (the 1e-3 bar tells the two apart)
    assert switches[0]["u1_bar"] == pytest.approx(5.3252, abs=1e-3)
    assert summary["viscous_walks"] == [{"load": 1.0, "u1_bar": 4.302, "viscous_ratio": 0.0,
                                         "relaxation_steps": 0}]
    import csv
    hist = list(csv.DictReader((tmp_path / "o" / "history.csv").read_text().splitlines()))
    u = [float(h["u1_bar"]) for h in hist]
    sn = [float(h["sigma_n_max_bar"]) for h in hist]
    k = u.index(min(u, key=lambda x: abs(x - switches[0]["u1_bar"])))
    assert abs(sn[k] - sn[k - 1]) <= 0.05 * max(sn)


@pytest.mark.parametrize("wall_law", ["full", "regularised"])
def test_in_place_friction_fold_equals_the_sparse_products(wall_law):
    """The fold of the friction into K on K's own pattern (``_fold``) must equal
    its sparse-product form, written out here, K + Tw diag(tan mu g) Nw^T K +
    Tw diag(tan mu rn dg) Tw^T, at a plastic, sliding state, for both wall laws:
    bar 1e-13 of max |K| (round-off of one fold); its pattern stays K's."""
    import scipy.sparse as sp

    from fem_hopper.wedge.assembly import PlaneStrainFE
    case = wedge_case() if wall_law == "full" else wedge_case(wall_law="regularised")
    fe = WedgeFE(case, h=0.3)
    u = np.random.default_rng(5).normal(size=fe.ndofs) * 0.05
    R0, K0, trial = PlaneStrainFE.evaluate(fe, u, fe.initial_state(), 1.0)
    assert np.any(trial["region"] != 0)
    g, dg = fe.friction(fe.Tw.T @ u)
    rn = fe.Nw.T @ R0
    if wall_law == "full":
        dg = None
        products = K0 + fe.Tw @ sp.diags(fe.tan_mu * g) @ (fe.Nw.T @ K0)
    else:
        assert np.abs(dg).max() > 0
        products = K0 + fe.Tw @ sp.diags(fe.tan_mu * g) @ (fe.Nw.T @ K0) \
            + fe.Tw @ sp.diags(fe.tan_mu * rn * dg) @ fe.Tw.T
    folded = fe._fold(K0.copy(), g, rn, dg)
    assert abs(products - folded).max() <= 1e-13 * abs(products).max()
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


class _Hard(_Stage):
    """A fake model whose answer w = 10 load^2 its own Newton finds from a predictor
    within ``reach`` of it, and between loads 0.3 and 0.5 only from within 1e-4: the
    secant predictor of a step dl misses by 10 dl^2, so two cut-backs of a 0.1 step do
    not get there. Its ``viscous_paths`` (when ``walk``) are stages whose answer is
    off by q(s) = 4^(-8 (1 - s)), as the 2D model's viscous stages approach its own."""

    def __init__(self, walk=True, hard_reach=1e-4, viscous_accept=0.0):
        super().__init__(0.0, 2.0)
        self.walk, self.asked, self.hard_reach = walk, [], hard_reach
        self.viscous_accept = viscous_accept

    def answer(self, load):
        return 10.0 * load * load

    def evaluate(self, w, state, load):
        r = w - self.answer(load)
        reach = self.hard_reach if 0.3 < load <= 0.5 else self.reach
        return (r if abs(r[0]) <= reach else np.full(1, np.nan)), None, {}

    def initial_state(self):
        return {}

    def commit(self, trial, u1):
        return {}

    def make_state(self, w, trial, inc):
        from fem_hopper.state import State
        one = np.ones(1)
        return State(inc.step, "filling", inc.u1_bar, inc.load_factor, one, w.copy(), one,
                     one, one, np.array(["E"]), iterations=inc.iterations,
                     residual=inc.residual)

    @property
    def viscous_paths(self):
        if not self.walk:
            return ()
        hard = self

        class Viscous(_Stage):
            def __init__(self, q):
                super().__init__(0.0, 2.0)
                self.walk_viscous_ratio = q

            def evaluate(self, w, state, load):
                off = self.walk_viscous_ratio
                return _Stage.evaluate(self, w - hard.answer(load) - off + self.a, state, load)

        def path(s):
            self.asked.append(s)
            return self if s == 0.0 else Viscous(4.0 ** (-8 * (1 - s)))
        return ((path, 1 / 8),)


def test_an_increment_newton_cannot_find_is_reached_along_a_viscosity_walk():
    """The driver's last resort after the cut-backs: the same increment along the
    model's viscosity walk, whose last stage is the model's own solve (so the answer
    is the model's, to the tolerance), and then the steps grow again. Without the
    walk the same run stops, saying what it tried."""
    from fem_hopper.errors import SolverError
    from fem_hopper.increments import Target, run_increments
    targets = [Target(k / 10, 0.0, True, k == 10) for k in range(1, 11)]
    model = _Hard()
    states = [s for s, _, _ in run_increments(model, targets, 1e-10, 5, 2)]
    assert states[-1].load_factor == 1.0
    for s in states:
        assert abs(s.w_bar[0] - model.answer(s.load_factor)) <= 1e-10 * s.load_factor
    walked = [s.load_factor for s in states if s.viscous_walk]
    # every hard increment is walked (an eighth of the way per stage, q 1 ... 6e-5 -> 0)
    assert walked and all(0.3 < x <= 0.5 for x in walked)
    assert model.asked[:9] == [1.0 - k / 8 for k in range(8)] + [1.0]
    # after a walk the steps double again: the 0.4 -> 0.5 target needs few increments
    assert len([s for s in states if 0.4 < s.load_factor <= 0.5]) <= 4
    with pytest.raises(SolverError, match=r"failed after 2 cut-backs: ") as err:
        list(run_increments(_Hard(walk=False), targets, 1e-10, 5, 2))
    assert "viscosity walk" not in str(err.value) and "load 0.3" in str(err.value)


def test_where_the_walk_cannot_end_rate_independent_its_last_stage_may_stand():
    """A model whose own solve never converges in the hard loads: the walk's last
    viscous stage stands as the increment only if its q is within the model's
    ``viscous_accept``, and the State says so; below it the run stops and says that
    a viscosity walk was tried. The last stage is s = 1/16 (q = 4^-7.5): the walk in
    eighths fails at its end, and the second walk halves that last step once,
    to START_MIN_STEP."""
    from fem_hopper.errors import SolverError
    from fem_hopper.increments import Target, run_increments
    targets = [Target(k / 10, 0.0, True, k == 10) for k in range(1, 11)]
    q = 4.0 ** -7.5
    model = _Hard(hard_reach=0.0, viscous_accept=4.0 ** -7)
    states = [s for s, _, _ in run_increments(model, targets, 1e-10, 5, 2)]
    hard = [s for s in states if 0.3 < s.load_factor <= 0.5]
    assert hard and all(s.viscous_walk and s.walk_viscous_ratio == q for s in hard)
    for s in hard:     # the viscous stage's own answer, off the model's by q
        assert abs(s.w_bar[0] - model.answer(s.load_factor) - q) <= 1e-10
    assert all(not s.viscous_walk for s in states if not 0.3 < s.load_factor <= 0.5)
    with pytest.raises(SolverError, match="cut-backs and a viscosity walk"):
        list(run_increments(_Hard(hard_reach=0.0, viscous_accept=4.0 ** -8), targets, 1e-10,
                            5, 2))


def test_the_half_viscosity_check_runs_on_the_first_runs_mesh():
    # a model on a mesh of its own (h = 0.4, not the case's default): the check's
    # second run must be the same problem with half the viscosity, which a model
    # built afresh on that mesh with half the viscosity solves independently
    case = wedge_case(discharge={"u1_bar_max": 4.0, "steps": 4})
    model = WedgeFE(case, h=0.4)
    assert model.mesh.t.shape[1] != WedgeFE(case).mesh.t.shape[1]

    def forces(c, m):
        return {round(s.u1_bar, 9): segment_normal_forces(c, s) for s, _, _ in run_case(c, m)}

    def fresh(eta):
        c = with_overrides(case, viscosity_2d=eta)
        return force_change(first, forces(c, WedgeFE(c, h=0.4)))

    first = forces(case, model)
    effect = half_viscosity_effect(case, model, first, control=True)
    half = 0.5 * model.viscosity
    expected = fresh(half)
    assert effect["half_viscosity_2d"] == half
    assert effect["states_compared"] == len(first) == expected["states_compared"]
    # the same solves, so the same numbers to round-off (the segment change is
    # ~1e-3 of the peak wall force here; 1e-9 relative leaves room for solver noise)
    keys = ("segment_change_over_peak_wall_force", "total_change_over_peak_wall_force")
    for key in keys:
        assert effect[key] == pytest.approx(expected[key], rel=1e-9, abs=1e-12)
    # the control (the run's branch noise) is the case with 1 % more viscosity, on
    # the same mesh, solved independently here as well
    control = effect["control"]
    assert control["value"] == pytest.approx(1.01 * model.viscosity, rel=1e-15)
    expected = fresh(1.01 * model.viscosity)
    for key in keys:
        assert control[key] == pytest.approx(expected[key], rel=1e-9, abs=1e-12)
    seg = control["segment_change_over_peak_wall_force"]
    assert 0 < seg and effect["noise_ratio"] == seg / effect[keys[0]]
    assert effect["branch_noise_reaches_criterion"] == (seg >= 0.01)
    # the second control: the same case in twice the discharge increments, solved
    # independently on the same mesh; the first run's increments end on its own
    finer = increments_control(case, model, first)
    c = with_overrides(case, discharge_steps=8)
    expected = force_change(first, forces(c, WedgeFE(c, h=0.4)))
    assert finer["discharge_steps"] == 8
    for key in keys:
        assert finer[key] == pytest.approx(expected[key], rel=1e-9, abs=1e-12)
    assert 0 < finer[keys[0]]
    joined = half_viscosity_effect(case, model, first, control=True, increments=finer)
    assert joined["increments_control"] == finer
    assert joined["branch_noise_reaches_criterion"] == (max(seg, finer[keys[0]]) >= 0.01)


def test_the_finer_increments_alone_can_say_the_half_change_is_noise(monkeypatch):
    """The noise verdict takes the larger of the two controls: a 1 % control that
    moves nothing does not hide finer increments that move a segment by the
    criterion (untuned case 4 of verification/untuned_2d.py: noise ratio 0.012, yet
    twice the increments move a segment by 3.1 %)."""
    from fem_hopper import regularisation as reg

    change = {"segment_change_over_peak_wall_force": 0.02,
              "total_change_over_peak_wall_force": 0.001,
              "envelope_change_over_peak_wall_force": 0.005, "at_u1_bar": 3.0, "segment": 2,
              "states_compared": 5}
    small = dict(change, segment_change_over_peak_wall_force=2e-4)
    monkeypatch.setattr(reg, "_second_run",
                        lambda model, forces, progress: (small if model > 0.004 else change, ""))
    for finer, noisy in ((0.012, True), (0.005, False)):
        effect = reg._half_run(lambda v: v, 0.004, {}, None, "half", True,
                               dict(small, segment_change_over_peak_wall_force=finer))
        assert effect["noise_ratio"] == pytest.approx(0.01)
        assert effect["branch_noise_reaches_criterion"] is noisy
        line = reg.effect_line(effect)
        assert f"the same in 2x the increments by {100 * finer:.3g} %" in line
        assert ("branch noise alone reaches the criterion" in line) is noisy
