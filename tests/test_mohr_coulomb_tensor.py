"""The tensor return map: rotation terms, frame invariance, agreement with principal."""

import numpy as np
import pytest

from fem_hopper.material.mohr_coulomb import MohrCoulomb, initial_state, return_map, yield_function
from fem_hopper.material.mohr_coulomb_tensor import initial_state_tensor, return_map_tensor

MATERIALS = [MohrCoulomb(1.0, 0.3, 30.0, 0.0, 0.0, apex_stiffness=0.0),
             MohrCoulomb(1.0, 0.25, 35.0, 10.0, 0.02, apex_stiffness=0.0)]


def random_tensors(n, seed):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, 3, 3)) * 1e-2
    return 0.5 * (a + a.transpose(0, 2, 1)) + np.eye(3) * rng.normal(size=(n, 1, 1)) * 1e-2


def rotations(n, seed):
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(n, 3, 3)))
    return q * np.sign(np.einsum("nii->ni", r))[:, None, :]


@pytest.mark.parametrize("mat", MATERIALS)
def test_diagonal_strain_gives_the_principal_return(mat):
    e = np.random.default_rng(3).normal(size=(500, 3)) * 1e-2
    eps = np.zeros((500, 3, 3))
    eps[:, [0, 1, 2], [0, 1, 2]] = e
    sig, C, st = return_map_tensor(eps, initial_state_tensor(500), mat)
    s_ref, D_ref, st_ref = return_map(e, initial_state(500), mat)
    # eigh reorders the axes, so this checks the scatter back to the fixed frame;
    # round-off of the eigen-decomposition (1e-16) times the O(1e-2) stresses
    np.testing.assert_allclose(np.einsum("nii->ni", sig), s_ref, atol=1e-15)
    np.testing.assert_array_equal(st["region"], st_ref["region"])
    blocks = C[:, [0, 1, 2], [0, 1, 2]][:, :, [0, 1, 2], [0, 1, 2]]
    np.testing.assert_allclose(blocks, D_ref, atol=1e-12)


@pytest.mark.parametrize("mat", MATERIALS)
def test_frame_invariance_and_yield(mat):
    eps = random_tensors(800, 4)
    Q = rotations(800, 5)
    sig, _, st = return_map_tensor(eps, initial_state_tensor(800), mat)
    eps_r = Q @ eps @ Q.transpose(0, 2, 1)
    sig_r, _, _ = return_map_tensor(eps_r, initial_state_tensor(800), mat)
    np.testing.assert_allclose(sig_r, Q @ sig @ Q.transpose(0, 2, 1), atol=1e-15)
    f = yield_function(np.linalg.eigvalsh(sig), mat)
    plastic = st["region"] != 0
    assert plastic.sum() > 100 and (~plastic).sum() > 100
    scale = np.abs(sig).max(axis=(1, 2)) + mat.c + 1e-300  # apex of c = 0 is sigma = 0
    assert np.abs(f[plastic] / scale[plastic]).max() <= 1e-10
    assert set(np.unique(st["region"])) == {0, 1, 2, 3, 4}


VISCOUS = MohrCoulomb(1.0, 0.3, 30.0, 0.0, 0.0, apex_stiffness=0.0, viscous_ratio=0.5)


@pytest.mark.parametrize("mat", MATERIALS + [VISCOUS])
def test_tangent_with_rotation_terms_equals_finite_differences(mat):
    """d sigma / d eps by central differences on all six strain components.

    Points whose region changes under the perturbation straddle a kink and are
    skipped. Tolerance 1e-6 relative (the required accuracy); the FD truncation error
    with h = 1e-8 on O(1e-2) strains is ~1e-8.
    """
    n = 600
    eps = random_tensors(n, 6)
    st0 = initial_state_tensor(n)
    _, C, st = return_map_tensor(eps, st0, mat)
    h, ok = 1e-8, np.ones(n, bool)
    worst = 0.0
    for k, l in [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]:
        d = np.zeros((3, 3))
        d[k, l] = d[l, k] = h
        sp, _, rp = return_map_tensor(eps + d, st0, mat)
        sm, _, rm = return_map_tensor(eps - d, st0, mat)
        ok &= (rp["region"] == st["region"]) & (rm["region"] == st["region"])
        fd = (sp - sm) / (2 * h)
        an = np.einsum("nijkl,kl->nij", C, d / h)
        scale = mat.E  # relative to the elastic stiffness (the apex tangent is 0)
        err = np.abs(fd - an).max(axis=(1, 2)) / scale
        worst = max(worst, float(err[ok].max()))
    assert ok.sum() > 0.9 * n
    assert worst <= 1e-6, worst
    # both minor symmetries
    np.testing.assert_allclose(C, C.transpose(0, 2, 1, 3, 4), atol=1e-14)
    np.testing.assert_allclose(C, C.transpose(0, 1, 2, 4, 3), atol=1e-14)


def test_plastic_strain_and_elastic_points():
    mat = MATERIALS[1]
    eps = random_tensors(400, 7)
    old = initial_state_tensor(400)
    old["eps_p"] = random_tensors(400, 8) * 0.1
    sig, _, st = return_map_tensor(eps, old, mat)
    elastic = st["region"] == 0
    np.testing.assert_array_equal(st["eps_p"][elastic], old["eps_p"][elastic])
    # sigma = C_el : (eps - eps_p) holds at every point, plastic or not
    ee = eps - st["eps_p"]
    tr = np.trace(ee, axis1=1, axis2=2)[:, None, None]
    np.testing.assert_allclose(sig, mat.lam * tr * np.eye(3) + 2 * mat.G * ee, atol=1e-15)


@pytest.mark.parametrize("mat", MATERIALS)
def test_closed_form_plane_eigenframe_equals_numpy_eigh(mat, monkeypatch):
    """Plane tensors (no xy, yz parts) take the closed-form x-z eigenframe; stress,
    tangent and state must equal the numpy.linalg.eigh path to round-off (bar
    1e-12 of the largest entry), plastic points included."""
    import fem_hopper.material.mohr_coulomb_tensor as mt
    eps = random_tensors(2000, 11)
    eps[:, 0, 1] = eps[:, 1, 0] = eps[:, 1, 2] = eps[:, 2, 1] = 0.0
    eps[:20, 0, 2] = eps[:20, 2, 0] = 0.0          # already principal
    eps[:10, 2, 2] = eps[:10, 0, 0]                # repeated in-plane eigenvalues
    st0 = initial_state_tensor(2000)
    sig, C, st = return_map_tensor(eps, st0, mat)
    assert np.any(st["region"] != 0)
    monkeypatch.setattr(mt, "_eigh", np.linalg.eigh)
    sig_ref, C_ref, st_ref = return_map_tensor(eps, st0, mat)
    assert np.abs(sig - sig_ref).max() <= 1e-12 * np.abs(sig_ref).max()
    assert np.abs(C - C_ref).max() <= 1e-12 * np.abs(C_ref).max()
    assert np.array_equal(st["region"], st_ref["region"])


def test_duvaut_lions_overstress_and_its_rate_independent_limit():
    """q = eta/dt > 0: a plastic point's stress is (sigma_inv + q sigma_tr)/(1 + q),
    so on the main plane f(sigma) = f_tr q/(1 + q) (f is linear there), elastic
    points are untouched, and q -> 0 gives the rate-independent map. Bars:
    round-off of O(1e-2) stresses (1e-15 absolute)."""
    from dataclasses import replace
    n = 400
    eps = random_tensors(n, 11)
    st0 = initial_state_tensor(n)
    mat = MATERIALS[0]
    sig0, _, r0 = return_map_tensor(eps, st0, mat)
    q = 0.5
    sig, _, r = return_map_tensor(eps, st0, replace(mat, viscous_ratio=q))
    np.testing.assert_array_equal(r["region"], r0["region"])
    el = r["region"] == 0
    np.testing.assert_array_equal(sig[el], sig0[el])
    tr = np.trace(eps, axis1=1, axis2=2)[:, None, None]
    sig_tr = mat.lam * tr * np.eye(3) + 2 * mat.G * eps
    pl = ~el
    assert pl.sum() > 50
    np.testing.assert_allclose(sig[pl], (sig0[pl] + q * sig_tr[pl]) / (1 + q), atol=1e-15)
    plane = r["region"] == 1
    f = yield_function(np.linalg.eigvalsh(sig[plane]), mat)
    f_tr = yield_function(np.linalg.eigvalsh(sig_tr[plane]), mat)
    np.testing.assert_allclose(f, f_tr * q / (1 + q), atol=1e-15)
    # q = 1e-12 moves a stress by q times its overstress, below 1e-12 |sigma_tr|
    tiny, _, _ = return_map_tensor(eps, st0, replace(mat, viscous_ratio=1e-12))
    np.testing.assert_allclose(tiny, sig0, atol=1e-12 * np.abs(sig_tr).max())
