"""The wedge's linear solves: the fixed-pattern reduction P K T, SuperLU, and
Pardiso (the optional fast extra) with its analysis reused, its residual check
and its SuperLU fallback; auto without the extra; the refusal of pardiso
without it."""

import json

import numpy as np
import pytest
import scipy.sparse as sp
from conftest import cli, merged, write_case

from fem_hopper.case import case_from_dict, load_case
from fem_hopper.errors import CaseError
from fem_hopper.wedge import linear
from fem_hopper.wedge.linear import Reduction, SuperLUSolver, linear_solver, pardiso_available
from fem_hopper.wedge.model import WedgeFE

WEDGE_2D = {"hopper": {"wall_friction": 20.0, "z2": 3.0},
            "discharge": {"u1_bar_max": 0.5, "steps": 2, "record": [0.5]},
            "model": {"kind": "2d"}}
needs_pardiso = pytest.mark.skipif(not pardiso_available(),
                                   reason="the optional fast extra is not installed")


def wedge(**solver):
    return WedgeFE(case_from_dict({
        "hopper": {"theta_w": 30.0, "wall_friction": 20.0, "z1": 1.0, "z2": 3.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": 10.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 1.0, "steps": 4}, "model": {"kind": "2d"},
        "solver": solver}), h=0.3)


def plastic_tangent(fe, seed=3):
    """A folded tangent at a random plastic, sliding state (nonsymmetric)."""
    u = np.random.default_rng(seed).normal(size=fe.ndofs) * 0.05
    ev = fe.evaluate(u, fe.initial_state(), 1.0)
    assert np.any(ev.trial["region"] != 0)
    return ev.residual, ev.tangent.K


def reduction(fe):
    return Reduction(fe.dofs.P, fe.dofs.T, fe.fe._csr)


def test_reduction_equals_the_sparse_product():
    """(P K T) from the fixed map equals SciPy's P @ K @ T: bar 1e-13 of max |K| (the
    sums are the same products in another order); its pattern keeps the entries
    that cancel."""
    fe = wedge()
    P, T = fe.dofs.P, fe.dofs.T
    _, K = plastic_tangent(fe)
    red = reduction(fe)
    Kr = red(K)
    ref = (P @ K @ T).tocsc()
    assert Kr.shape == ref.shape
    assert abs(Kr - ref).max() <= 1e-13 * abs(K).max()
    assert Kr.nnz >= ref.nnz
    # another K on the same pattern: the same map
    _, K2 = plastic_tangent(fe, seed=8)
    assert abs(red(K2) - (P @ K2 @ T)).max() <= 1e-13 * abs(K2).max()


def test_reduction_refuses_another_pattern():
    fe = wedge()
    red = reduction(fe)
    with pytest.raises(ValueError, match="pattern"):
        red(sp.identity(fe.ndofs, format="csr"))


def test_superlu_solves_the_reduced_tangent():
    fe = wedge()
    _, K = plastic_tangent(fe)
    Kr = reduction(fe)(K)
    b = np.random.default_rng(1).normal(size=Kr.shape[0])
    x = SuperLUSolver().solve(Kr, b)
    assert np.linalg.norm(Kr @ x - b) <= 1e-10 * np.linalg.norm(b)


def test_auto_is_superlu_below_the_size_or_without_the_extra(monkeypatch):
    assert linear_solver("auto", 100).name == "superlu"
    assert linear_solver("superlu", 10 ** 6).name == "superlu"
    monkeypatch.setattr(linear, "pardiso_available", lambda: False)
    assert linear_solver("auto", 10 ** 6).name == "superlu"
    with pytest.raises(CaseError, match="fast extra"):
        linear_solver("pardiso", 10)


def test_pardiso_without_the_extra_is_refused_in_one_line(tmp_path):
    """Without the extra, a 2D case asking for pardiso exits 2 with one line and
    writes nothing. Where the extra is installed, PYPARDISO_MKL_RT pointing at no
    library hides it (PyPardiso then cannot load MKL)."""
    import os
    import subprocess
    import sys
    case = write_case(tmp_path / "c.toml", merged(
        solver={"linear_solver": "pardiso"}, **WEDGE_2D))
    env = dict(os.environ, PYPARDISO_MKL_RT=str(tmp_path / "no_mkl_rt.so"))
    r = subprocess.run([sys.executable, "-m", "fem_hopper", "run", str(case), "--out",
                        str(tmp_path / "o"), "--quiet"], capture_output=True, text=True,
                       env=env, check=False)
    assert r.returncode == 2
    line = r.stderr.strip()
    assert "\n" not in line and "Traceback" not in line
    assert "[solver] linear_solver = 'pardiso' needs the optional fast extra" in line
    assert not (tmp_path / "o").exists()


def test_summary_names_the_linear_solver(tmp_path):
    case = write_case(tmp_path / "c.toml", merged(**WEDGE_2D))
    r = cli("run", case, "--out", tmp_path / "o", "--quiet")
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["linear_solver"]["asked"] == "auto"
    # auto: pardiso where the extra is installed and the system is large enough
    unknowns = WedgeFE(load_case(case)).reduction.shape[1]
    big = pardiso_available() and unknowns >= linear.AUTO_PARDISO_UNKNOWNS
    assert s["linear_solver"]["used"] == ("pardiso" if big else "superlu")


@needs_pardiso
def test_pardiso_reuses_its_analysis_and_matches_superlu():
    """Pardiso on two tangents of one pattern: one analysis, residuals within
    RESIDUAL_BAR, and the same corrections as SuperLU to 1e-8 relative (both
    are direct solves of the same system, whose condition here is ~1e5)."""
    fe = wedge()
    red = reduction(fe)
    solver = linear.PardisoSolver(threads=1)
    for seed in (3, 8):
        _, K = plastic_tangent(fe, seed)
        Kr = red(K)
        b = np.random.default_rng(seed).normal(size=Kr.shape[0])
        x = solver.solve(Kr, b)
        ref = SuperLUSolver().solve(Kr, b)
        assert np.linalg.norm(Kr @ x - b) <= linear.RESIDUAL_BAR * np.linalg.norm(b)
        assert np.linalg.norm(x - ref) <= 1e-8 * np.linalg.norm(ref)
    assert solver.analyses == 1 and solver.fallbacks == 0


@needs_pardiso
def test_pardiso_falls_back_to_superlu_when_its_residual_fails(monkeypatch):
    """With a residual bar no solve can meet, Pardiso analyses again, then hands
    the solve to SuperLU, whose answer is returned and counted."""
    fe = wedge()
    _, K = plastic_tangent(fe)
    Kr = reduction(fe)(K)
    b = np.ones(Kr.shape[0])
    monkeypatch.setattr(linear, "RESIDUAL_BAR", -1.0)
    solver = linear.PardisoSolver()
    x = solver.solve(Kr, b)
    assert solver.analyses == 2 and solver.fallbacks == 1
    assert np.linalg.norm(Kr @ x - b) <= 1e-10 * np.linalg.norm(b)


@needs_pardiso
def test_a_2d_run_with_pardiso_equals_the_superlu_run():
    """The same case through both solvers: the wall pressure agrees to 1e-8 of its
    largest value (Newton's tolerance is 1e-10 on the residual; the two differ
    by round-off in each correction)."""
    from fem_hopper.solver import Settings, loading_programme, run_increments
    out = {}
    for name in ("superlu", "pardiso"):
        fe = wedge(linear_solver=name)
        case = fe.case
        states = [s for s, _, _ in run_increments(fe, loading_programme(case),
                                                  Settings.of(case))]
        out[name] = states[-1]
        assert fe.solver.name == name
    a, b = out["superlu"].sigma_n_bar, out["pardiso"].sigma_n_bar
    m = np.isfinite(a)
    assert out["superlu"].u1_bar == out["pardiso"].u1_bar == 1.0
    assert np.abs(a[m] - b[m]).max() <= 1e-8 * np.abs(a[m]).max()
