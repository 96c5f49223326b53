"""The 1D FE model against the slice theory's closed forms."""

import numpy as np
import pytest

from fem_hopper.case import case_from_dict, with_overrides
from fem_hopper.model1d import SliceFE
from fem_hopper.run import run as run_case
from fem_hopper.theory.slice_theory import SliceTheory


def make_case(theta_w=15.0, N=15.0, **model):
    discharge = model.pop("discharge", {"record": [0.5, 2.0, 20.0, 100.0]})
    return case_from_dict({
        "hopper": {"theta_w": theta_w, "wall_friction": 30.0, "z1": 1.0, "z2": N},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": discharge, "model": model})


def recorded_states(case):
    return [s for s, rec, _ in run_case(case, SliceFE(case))
            if rec]


def l2(fe, z, err):
    """Discrete L2 over quadrature points (the basis weights)."""
    return float(np.sqrt(np.sum(err ** 2 * fe.basis.dx.ravel()[fe._order])))


def test_elastic_convergence_orders():
    orders = {}
    for stage_u1 in (0.0, 1.5):
        errs = []
        hs = []
        for n in (10, 20, 40, 80):
            case = make_case(30.0, 5.0, elements=n, plasticity=False,
                             discharge={"u1_bar_max": 1.5, "steps": 1})
            th = SliceTheory.from_case(case)
            fe = SliceFE(case)
            last = [s for s, _, _ in run_case(case, fe)]
            st = last[4] if stage_u1 == 0 else last[-1]
            ref = th.snapshot(st.u1_bar).evaluate(st.z_bar)
            errs.append([l2(fe, st.z_bar, st.w_bar - ref["u"]),
                         l2(fe, st.z_bar, st.sigma_z_bar - ref["sigma_z"]),
                         l2(fe, st.z_bar, st.sigma_x_bar - ref["sigma_x"])])
            hs.append(4.0 / n)
        e = np.log(np.array(errs))
        slopes = np.polyfit(np.log(hs), e, 1)[0]
        orders[stage_u1] = slopes
        # P2: w in L2 O(h^3), stresses O(h^2); the required observed orders 2.8 and 1.8
        assert slopes[0] >= 2.8, slopes
        assert slopes[1] >= 1.8 and slopes[2] >= 1.8, slopes


@pytest.mark.parametrize("theta_w", [15.0, 30.0])
def test_elastoplastic_seed_case_matches_theory(theta_w):
    case = make_case(theta_w, 15.0, discharge={"record": [0.5, 2.0, 20.0, 100.0],
                                               "u1_bar_max": 100.0, "steps": 67})
    th = SliceTheory.from_case(case)
    h = (case.N - 1) / case.elements
    states = recorded_states(case)
    assert [s.u1_bar for s in states] == [0.0, 0.5, 2.0, 20.0, 100.0]
    for st in states:
        snap = th.snapshot(st.u1_bar)
        ref = snap.evaluate(st.z_bar)
        sn_err = np.max(np.abs(st.sigma_x_bar - ref["sigma_x"])) / np.max(ref["sigma_x"])
        assert sn_err < 1e-2, (st.u1_bar, sn_err)
        assert abs(st.eta_bar - snap.eta) <= h, (st.u1_bar, st.eta_bar, snap.eta)
        if not np.isnan(snap.xi):
            assert abs(st.xi_bar - snap.xi) <= h, (st.u1_bar, st.xi_bar, snap.xi)
        else:
            assert np.isnan(st.xi_bar)


def test_full_integration_locks_and_reduced_does_not():
    # the integration-order study in one assertion: 3-point Gauss on P2 and
    # 2-point on P1 lock the isochoric flow; the defaults (2-point, 1-point) do not
    errs = {}
    for order, io in ((2, 3), (2, 4), (1, 1), (1, 3)):
        case = make_case(15.0, 15.0, order=order, intorder=io, elements=100 * order,
                         discharge={"record": [20.0], "u1_bar_max": 20.0, "steps": 40})
        st = recorded_states(case)[-1]
        ref = SliceTheory.from_case(case).snapshot(20.0).evaluate(st.z_bar)
        errs[(order, io)] = np.max(np.abs(st.sigma_x_bar - ref["sigma_x"])) / np.max(
            ref["sigma_x"])
    assert errs[(2, 3)] < 5e-3 and errs[(1, 1)] < 5e-3, errs
    # locking is an O(1) defect, not a discretisation error: 10x worse at least
    assert errs[(2, 4)] > 10 * errs[(2, 3)] and errs[(1, 3)] > 10 * errs[(1, 1)], errs


def test_apex_regularisation_does_not_change_stresses():
    base = make_case(15.0, 5.0, elements=100, discharge={"record": [5.0], "u1_bar_max": 12.0,
                                                         "steps": 60})
    out = {}
    for a in (1e-8, 1e-6, 1e-3):
        case = with_overrides(base, apex_stiffness=a)
        fe = SliceFE(case)
        states = [s for s, rec, _ in run_case(case, fe)]
        out[a] = np.concatenate([states[-1].sigma_z_bar, states[-1].sigma_x_bar])
    ref = out[1e-6]
    for a, s in out.items():
        # converged to the residual tolerance 1e-10; the stresses agree to that order
        assert np.max(np.abs(s - ref)) <= 1e-8 * np.max(np.abs(ref)), a


@pytest.mark.parametrize("order", [1, 2])
def test_einsum_assembly_equals_skfem_assembly(order):
    """The hot-path arrays reproduce skfem's own assembly of the same forms.

    A random displacement and a random old plastic strain put the points in
    every region of the return map (checked below), so every tangent form
    enters. Tolerance: both sides sum the same O(1) products in a different
    order, so they agree to round-off (1e-12).
    """
    from fem_hopper.solver import sparse_correction
    fe = SliceFE(make_case(15.0, 15.0, elements=30, order=order))
    rng = np.random.default_rng(0)
    mat = fe.initial_state()
    mat = {"eps_p": rng.normal(size=mat["eps_p"].shape) * 0.3, "region": mat["region"]}
    w = rng.normal(size=fe.ndofs) * 0.1 + 1.0
    ev = fe.evaluate(w, mat, 1.0)
    R, K, trial = ev.residual, ev.tangent, ev.trial
    assert set(np.unique(trial["region"])) == {0, 1, 2, 3, 4}
    R_ref, K_ref = fe.assembled(w, mat, 1.0)
    u = fe.band
    dense = np.zeros((fe.ndofs, fe.ndofs))
    for d in range(-u, u + 1):
        i = np.arange(max(0, -d), min(fe.ndofs, fe.ndofs - d))
        dense[i, i + d] = K[u - d, i + d]
    assert np.abs(R - R_ref).max() <= 1e-12 * np.abs(R_ref).max()
    assert np.abs(dense - K_ref.toarray()).max() <= 1e-12 * np.abs(dense).max()
    dw = fe.correction(ev, np.array([0.3]))
    dw_ref = sparse_correction(K_ref, R_ref, fe.free, fe.prescribed_dofs, np.array([0.3]))
    # two different direct solvers agree to (condition number) x (round-off);
    # the apex points (tangent 1e-6 D) make this random tangent ill-conditioned
    cond = np.linalg.cond(dense[1:, 1:])
    assert np.abs(dw - dw_ref).max() <= 100 * cond * 2.3e-16 * np.abs(dw_ref).max()
