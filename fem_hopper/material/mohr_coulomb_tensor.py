"""Mohr-Coulomb return map for full strain tensors (the 2D model's interface).

The principal return of :mod:`fem_hopper.material.mohr_coulomb` applied in the
eigenframe of the trial elastic strain, with the consistent tangent completed
by the eigenvector rotation (spin) terms. Pure and vectorised:
``(strain, old state, parameters) -> (stress, tangent, new state)``.
**Compression is positive** for stress and strain.

Example
-------
>>> import numpy as np
>>> from fem_hopper.material.mohr_coulomb import MohrCoulomb
>>> from fem_hopper.material.mohr_coulomb_tensor import return_map_tensor, initial_state_tensor
>>> mat = MohrCoulomb(E=1.0, nu=0.3, phi=30.0, psi=0.0, c=0.0)
>>> eps = np.zeros((1, 3, 3)); eps[0, 0, 0] = 2e-3; eps[0, 2, 2] = -5e-4
>>> eps[0, 0, 2] = eps[0, 2, 0] = 2e-4         # a trial state beyond yield
>>> sig, C, st = return_map_tensor(eps, initial_state_tensor(1), mat)
>>> s = np.linalg.eigvalsh(sig[0])
>>> bool(abs((s[2] - s[0]) - (s[2] + s[0]) * 0.5) < 1e-15)   # on the yield surface
True
"""

from __future__ import annotations

import numpy as np

from .mohr_coulomb import MohrCoulomb, return_map

# relative gap below which two trial eigenvalues count as repeated in the spin terms
REPEATED = 1e-9


def _elastic_tensor(mat):
    eye = np.eye(3)
    return (mat.lam * np.einsum("ij,kl->ijkl", eye, eye)
            + mat.G * (np.einsum("ik,jl->ijkl", eye, eye) + np.einsum("il,jk->ijkl", eye, eye)))


def _rotated_tangent(e, s, V, Dp):
    """C of the isotropic tensor function: principal part plus the spin terms (Notes 3)."""
    de = e[:, :, None] - e[:, None, :]
    ds = s[:, :, None] - s[:, None, :]
    diag = np.einsum("naa->na", Dp)
    limit = diag[:, :, None] - Dp
    gap = np.abs(de) <= REPEATED * (np.abs(e).max(axis=1)[:, None, None] + 1e-300)
    coef = np.where(gap, limit, ds / np.where(gap, 1.0, de))
    idx = np.arange(3)
    coef[:, idx, idx] = 0.0
    # batched products of 9-vectors (an order of magnitude faster than einsum)
    n = len(e)
    nanb = (V[:, :, None, :, None] * V[:, None, :, None, :]).reshape(n, 9, 3, 3)
    nn = nanb[:, :, idx, idx]                                    # n_a n_a, (n, 9, 3)
    C = nn @ Dp @ nn.transpose(0, 2, 1)
    a, b = np.triu_indices(3, 1)
    sym = 0.5 * (nanb[:, :, a, b] + nanb[:, :, b, a])            # (n, 9, 3 pairs)
    # sum over a != b of c_ab (n_a n_b) sym_ab = sum over a < b of 2 c_ab sym_ab sym_ab
    C += (sym * (2 * coef[:, a, b])[:, None, :]) @ sym.transpose(0, 2, 1)
    return C.reshape(n, 3, 3, 3, 3)


def _eigh(t):
    """Eigenvalues (n, 3) and eigenvectors (columns, (n, 3, 3)) of symmetric tensors.

    Plane tensors (no xy, yz components, as in plane strain) get the closed form
    of their x-z block, 5x faster than ``numpy.linalg.eigh``; the order of the
    eigenpairs does not matter to the principal return.
    """
    if np.any(t[:, 0, 1]) or np.any(t[:, 1, 2]):
        return np.linalg.eigh(t)
    a, d, b = t[:, 0, 0], t[:, 2, 2], t[:, 0, 2]
    th = 0.5 * np.arctan2(2 * b, a - d)
    c, s = np.cos(th), np.sin(th)
    e = np.stack([a * c * c + 2 * b * c * s + d * s * s, t[:, 1, 1],
                  a * s * s - 2 * b * c * s + d * c * c], axis=1)
    V = np.zeros_like(t)
    V[:, 0, 0], V[:, 2, 0] = c, s
    V[:, 1, 1] = 1.0
    V[:, 0, 2], V[:, 2, 2] = -s, c
    return e, V


def initial_state_tensor(n: int) -> dict:
    """Virgin state for n points: zero plastic strain tensor."""
    return {"eps_p": np.zeros((n, 3, 3)), "region": np.zeros(n, dtype=int)}


def _elastic_stress(mat, e):
    """lam tr(e) I + 2 G e for strain tensors (n, 3, 3)."""
    tr = np.trace(e, axis1=-2, axis2=-1)[:, None, None]
    return mat.lam * tr * np.eye(3) + 2 * mat.G * e


def _compliance(mat, sigma):
    tr = np.trace(sigma, axis1=-2, axis2=-1)[..., None, None]
    return ((1 + mat.nu) * sigma - mat.nu * tr * np.eye(3)) / mat.E


def return_map_tensor(strain: np.ndarray, state: dict,
                      mat: MohrCoulomb) -> tuple[np.ndarray, np.ndarray, dict]:
    """Implicit Mohr-Coulomb return for symmetric strain tensors.

    Parameters
    ----------
    strain : ndarray (n, 3, 3)
        Total small-strain tensors, compression positive (plane strain: the
        out-of-plane row and column zero).
    state : dict
        ``eps_p`` (n, 3, 3): plastic strain at the start of the increment.
    mat : fem_hopper.material.mohr_coulomb.MohrCoulomb

    Returns
    -------
    stress : ndarray (n, 3, 3)
    tangent : ndarray (n, 3, 3, 3, 3)
        Consistent tangent d stress_ij / d strain_kl, with both minor symmetries.
    new_state : dict
        ``eps_p`` (n, 3, 3) and ``region`` (n,) as in ``return_map``.

    Notes
    -----
    1. Trial elastic strain e_tr = eps - eps_p_old; its eigenvalues e_a and
       eigenvectors n_a (``numpy.linalg.eigh``). Isotropic elasticity makes the
       trial stress coaxial with it. Plane tensors take the closed form of
       their x-z block (``_eigh``).
    2. The principal return (``return_map``) gives the principal stresses s_a
       and their derivatives D_ab = d s_a / d e_b. The returned stress is
       sigma = sum_a s_a n_a n_a: the return does not rotate the axes.
    3. The tangent of this isotropic tensor function is::

           C = sum_ab D_ab (n_a n_a)(n_b n_b)
             + sum_(a != b) c_ab (n_a n_b) sym(n_a n_b),
           c_ab = (s_a - s_b) / (e_a - e_b),

       the second sum being the rotation of the eigenvectors with the strain.
       For (nearly) repeated trial eigenvalues c_ab takes its limit
       D_aa - D_ab.
    4. With ``mat.viscous_ratio`` q = eta/dt > 0 (Duvaut-Lions viscoplasticity,
       backward Euler), a plastic point takes the overstress form
       sigma = (sigma_inv + q sigma_tr)/(1 + q) and
       C = (C_inv + q C_el)/(1 + q), sigma_inv and C_inv being steps 2-3. The
       yield function on the main plane is then f_tr q/(1 + q); q -> 0 is the
       rate-independent map.
    5. eps_p_new = eps - C_el^-1 sigma (exact for every region).
    """
    strain = np.asarray(strain, dtype=float)
    e_tr = strain - state["eps_p"]
    e, V = _eigh(e_tr)
    s, Dp, principal = return_map(e, {"eps_p": np.zeros_like(e)}, mat)
    stress = (V * s[:, None, :]) @ V.transpose(0, 2, 1)
    n = len(e)
    elastic = principal["region"] == 0
    # elastic points: the isotropic elastic tensor, whatever the eigenvectors
    C = np.broadcast_to(_elastic_tensor(mat), (n, 3, 3, 3, 3)).copy()
    p = np.flatnonzero(~elastic)
    if p.size:
        C[p] = _rotated_tangent(e[p], s[p], V[p], Dp[p])
    q = mat.viscous_ratio
    if q > 0 and p.size:
        stress[p] = (stress[p] + q * _elastic_stress(mat, e_tr[p])) / (1 + q)
        C[p] = (C[p] + q * _elastic_tensor(mat)) / (1 + q)
    eps_p = strain - _compliance(mat, stress)
    eps_p[elastic] = state["eps_p"][elastic]
    return stress, C, {"eps_p": eps_p, "region": principal["region"]}


def elastic_update_tensor(strain: np.ndarray, state: dict,
                          mat: MohrCoulomb) -> tuple[np.ndarray, np.ndarray, dict]:
    """Linear elastic update with the same signature (yield disabled)."""
    strain = np.asarray(strain, dtype=float)
    stress = _elastic_stress(mat, strain - state["eps_p"])
    n = strain.shape[0]
    return stress, np.broadcast_to(_elastic_tensor(mat), (n, 3, 3, 3, 3)), {
        "eps_p": state["eps_p"], "region": np.zeros(n, dtype=int)}
