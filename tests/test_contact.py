"""The 2D wall's unilateral contact (fem_hopper.wedge.contact), decided inside Newton.

Signorini's conditions must hold at every converged state: no penetration, no
pull, and where a node is in contact, friction fully mobilised; the set of nodes
in contact follows the iterate, so a node that lets go during an increment's
iterations does so inside that one solve.
"""

import numpy as np
import pytest
from conftest import small_wedge

from fem_hopper.case import case_from_dict
from fem_hopper.run import run
from fem_hopper.solver.newton import Newton, Step
from fem_hopper.wedge.contact import complementarity, in_contact
from fem_hopper.wedge.model import WedgeFE


def test_the_complementarity_function_is_signorinis_conditions():
    # in contact: pushed (lambda > 0, no gap) or pushed into the wall (gap > 0);
    # released: a gap opening with no force; on the boundary lambda = g = 0 either
    lam = np.array([2.0, 0.0, -1.0, 0.0, -0.5])
    gap = np.array([0.0, 0.3, -0.5, 0.0, 0.2])
    contact = in_contact(lam, gap, 1.0)
    assert contact.tolist() == [True, True, False, True, False]
    c = complementarity(lam, gap, contact, 1.0)
    np.testing.assert_array_equal(c, np.minimum(lam, -gap))
    # C = 0 exactly where the conditions hold: the pushed node and the gap with no force
    sat = complementarity(np.array([2.0, 0.0]), np.array([0.0, -0.5]),
                          in_contact(np.array([2.0, 0.0]), np.array([0.0, -0.5]), 1.0), 1.0)
    assert np.all(sat == 0.0)


def _end_of_run(case, fe):
    last = {}
    states = [s for s, _, _ in run(case, fe, checkpoint=lambda p: last.update(p=p))]
    return states, last["p"]


def test_every_wall_node_meets_signorini_and_coulomb_at_the_end_of_a_run():
    """On every wall node of the converged last increment: no penetration (u . n = 0
    in contact, u . n <= 0 released), no pull (a compressive normal force in contact,
    none released) and, in contact, the tangential force tan(mu) times the normal one.
    Bars: the solver's tolerance (1e-10 of the load's scale) on the forces, round-off
    on the held normal displacements."""
    case = small_wedge({"u1_bar_max": 1.0, "steps": 4, "record": [1.0]})
    fe = WedgeFE(case, h=0.3)
    states, p = _end_of_run(case, fe)
    assert states[-1].u1_bar == pytest.approx(1.0)
    # the last increment evaluated from its start reproduces its converged stresses
    ev = fe.evaluate(p.w, p.prev_state, 1.0)
    contact = ev.tangent.contact
    assert (~contact).sum() >= 1        # the wall/free-surface corner node lets go
    ix, iz = fe.dofs.wall_nodes.T
    n, t = fe.dofs.wall_normals, fe.dofs.wall_tangents
    un = p.w[ix] * n[:, 0] + p.w[iz] * n[:, 1]
    scale = np.abs(p.w).max()
    assert np.abs(un[contact]).max() <= 1e-14 * scale
    assert np.all(un[~contact] <= 1e-12 * scale)
    R, _, _ = fe.fe.evaluate(p.w, p.prev_state, 1.0, fe.regularisation.material(
        1.0, fe.outlet_u1(p.w) - p.prev_state["u1"]))            # no wall in R
    f_n = -(R[ix] * n[:, 0] + R[iz] * n[:, 1])
    f_t = R[ix] * t[:, 0] + R[iz] * t[:, 1]
    tol = 1e-9 * f_n.max()
    assert f_n[contact].min() >= -tol
    assert np.abs(f_n[~contact]).max() <= tol
    np.testing.assert_allclose(f_t[contact], case.tan_mu * f_n[contact], rtol=1e-8,
                               atol=tol)


def test_a_node_lets_go_inside_the_solve_of_one_increment():
    """The first filling increment of the small wedge: the free-surface corner node is
    in contact at first and released within that one solve (the homotopy's stages
    and the model's own solve, no outer loop), whose last iteration no longer
    changes the set."""
    case = small_wedge()
    fe = WedgeFE(case, h=0.3)
    seen = []
    evaluate = fe.evaluate

    def watched(u, state, load, extra_ratio=0.0):
        ev = evaluate(u, state, load, extra_ratio)
        seen.append(ev.tangent.contact.copy())
        return ev

    fe.evaluate = watched
    state = fe.initial_state()
    step = Step(np.zeros(fe.ndofs), state, state, 0.0, 0.0, 0.2, 0.0)
    result = fe.start.attempt(Newton(fe, case.tolerance, case.max_iterations), step)
    assert result.converged and result.settled
    corner = np.argmax(fe.fe.basis.doflocs[1, fe.dofs.wall_nodes[:, 0]])
    assert any(s[corner] for s in seen) and not seen[-1][corner]
    assert len({s.tobytes() for s in seen}) >= 2


def test_the_wall_never_pulls_the_seed_case():
    """The seed case in 2D (regularised wall): no sigma_n below minus the regularising
    cohesion's scale (1e-3 gamma z1), at the end of filling and after discharge starts;
    with a bilateral wall the wall/free-surface corner read -0.386 gamma z1."""
    case = case_from_dict({
        "hopper": {"theta_w": 15.0, "wall_friction": 30.0, "z1": 1.0, "z2": 15.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 2.0, "steps": 4, "record": [2.0]},
        "model": {"kind": "2d", "wall_law": "regularised"}})
    states = [s for s, r, _ in run(case) if r]
    assert len(states) == 2
    for s in states:
        sn = s.sigma_n_bar[np.isfinite(s.sigma_n_bar)]
        assert sn.min() >= -1e-3 and sn.max() > 3.0


def test_a_released_free_surface_corner_stays_off_the_wall_in_discharge():
    """Grid row 15/20/40/5/0 (full wall, psi = 0, default mesh): from u1_bar 17 the
    free-surface corner node pulls if held; released, it never does: every state's
    sigma_n >= -1e-3 gamma z1 (the regularising cohesion's scale)."""
    case = case_from_dict({
        "hopper": {"theta_w": 15.0, "wall_friction": 20.0, "z1": 1.0, "z2": 5.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 40.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 22.0, "steps": 22},
        "model": {"kind": "2d"}})
    states = [s for s, _, _ in run(case)]
    assert states[-1].u1_bar == pytest.approx(22.0)
    assert min(float(np.nanmin(s.sigma_n_bar)) for s in states) >= -1e-3


def test_the_held_rows_are_the_identity_on_the_fixed_pattern():
    """The correction's reduced system: each contact node's u_n row is c times the
    identity with right-hand side -c g (the gap closed in one step), every other row
    the mechanical one, on the reduction's own pattern (its indices unchanged)."""
    fe = WedgeFE(small_wedge(), h=0.5)
    u = np.random.default_rng(3).normal(size=fe.ndofs) * 1e-2
    ev = fe.evaluate(u, fe.initial_state(), 1.0)
    A0 = fe.reduction(ev.tangent.K)
    b0 = -(fe.dofs.P @ ev.residual)
    contact = np.zeros(len(fe.dofs.wall_nodes), dtype=bool)
    contact[::2] = True
    gap = fe.dofs.Nw.T @ u
    A, b = fe.contact.constrain(fe.reduction(ev.tangent.K), b0.copy(), contact, gap)
    assert np.array_equal(A.indices, A0.indices) and np.array_equal(A.indptr, A0.indptr)
    rows = fe.dofs.normal_unknowns
    dense, dense0 = A.toarray(), A0.toarray()
    for j, r in enumerate(rows):
        if contact[j]:
            expected = np.zeros(A.shape[1])
            expected[r] = fe.contact.c
            np.testing.assert_array_equal(dense[r], expected)
            assert b[r] == -fe.contact.c * gap[j]
        else:
            np.testing.assert_array_equal(dense[r], dense0[r])
    others = np.setdiff1d(np.arange(A.shape[0]), rows)
    np.testing.assert_array_equal(dense[others], dense0[others])
