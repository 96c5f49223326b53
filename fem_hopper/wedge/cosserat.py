"""Micro-rotations (a Cosserat continuum) with a bounded skew stress and an elastic
couple stress: an internal length for the 2D wedge.

The option ``[solver] cosserat_length_2d`` = l / z1 > 0 gives every point of the
wedge an independent rotation omega (about the out-of-plane axis, a scalar P2
field). Within their bounds its stresses derive from the energy

    W_c = 1/2 integral [ k_s (theta(u) - omega)^2 + k_b |grad omega|^2 ] dA,

    theta(u) = 1/2 (du_x/dz - du_z/dx),   k_s = 4 G_c,   k_b = 4 G l^2,

with G_c = G (COUPLING_RATIO): the skew-symmetric stress tau = k_s (theta - omega)
= 2 G_c (2 (theta - omega)) resists a material rotation that the micro-rotation
does not follow, and the couple stress m = k_b grad omega = 4 G l^2 grad omega
resists a micro-rotation that varies over less than l (de Borst's 1991 m = 2 G
l_c^2 grad omega with l_c = sqrt(2) l). Their Hessian is
:func:`micro_rotation_operator`.

**The bound** (:func:`couple_update`): |tau| <= tau_y, with tau_y = sin(phi) p +
c cos(phi) the in-plane Mohr-Coulomb shear strength of the symmetric stress at
the same point (p the in-plane mean stress), perfectly plastic beyond it (with the
discharge viscosity's Duvaut-Lions overstress, as the symmetric stress); the
couple stress, which acts on omega alone, stays elastic. Why: an elastic skew
stress grows without bound where the perfectly plastic flow keeps rotating the
material. At the outlet corner (the outlet moves down past the fixed wall) theta
grows with u1, and in session 13's elastic version the stored energy grew
linearly with u1 (0.23 at u1_bar 5, 4.6 at 60, l = 0.05, 30/40/40/5/10 on 528
triangles) and the skew stress reached 26 gamma z1, several times the Mohr-
Coulomb stresses. That stress shielded the outlet segment (its wall force fell
from 0.73 gamma z1^2 at u1_bar 5 to 0.21 at 60; classical 0.86 - 0.91; bounded
0.83 to 0.61, settled from u1_bar 30) and made the length's size effect grow
with u1. A granular material cannot carry a shear stress above its strength,
skew or symmetric. The symmetric stress, its Mohr-Coulomb return map and the
wall law are unchanged.

Why an internal length at all: the rate-independent non-associated flow of the
classical continuum forms shear bands one element wide, whose number and place
change with the mesh (the 2D wall-pressure saw-tooth, docs/models.md). Inside a
band narrower than l the material rotation theta jumps; omega cannot follow it
without paying k_b, so the band pays k_s: a band's width is set by l, not by h
(Muehlhaus and Vardoulakis 1987; de Borst 1991; Tejchman's silo-flow shear
zones). Where the deformation varies slowly on the scale l, omega = theta and the
micro-rotations carry nothing.

Boundary conditions: omega = 0 on the symmetry axis of a half model (a rotation
is odd about a mirror line); zero couple traction (natural) elsewhere. Stresses
are **compression positive** elsewhere in the model (tau_y uses that p); W_c is a
quadratic form and does not depend on that sign.

Example
-------
A rigid rotation with the matching micro-rotation stores no energy:

>>> import numpy as np
>>> from skfem import Basis, ElementTriP2, ElementVector, MeshTri
>>> mesh = MeshTri().refined(2)
>>> vb = Basis(mesh, ElementVector(ElementTriP2()))
>>> L, wb = micro_rotation_operator(vb, shear_modulus=0.4, length=0.1)
>>> x, z = vb.doflocs[0], vb.doflocs[1]
>>> u = np.where(np.arange(vb.N) % 2 == 0, z, -x)   # theta = 1/2 (1 - (-1)) = 1
>>> w = np.concatenate([u, np.ones(wb.N)])
>>> bool(np.abs(L @ w).max() < 1e-12)
True
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from skfem import Basis, BilinearForm, ElementTriP2

# G_c / G: the skew (coupling) modulus, a common choice where no test fixes it
COUPLING_RATIO = 1.0


def _theta(v):
    """The material rotation 1/2 (dv_x/dz - dv_z/dx) of a vector field (coordinates x, z)."""
    return 0.5 * (v.grad[0][1] - v.grad[1][0])


def micro_rotation_operator(vector_basis, shear_modulus, length, coupling=COUPLING_RATIO):
    """(L, omega_basis): the Hessian of W_c over [u, omega], and omega's scalar P2 basis.

    ``L`` is symmetric positive semi-definite, of size (N_u + N_omega) square, the u
    dofs first in ``vector_basis``'s order; ``length`` is l in the mesh's units.
    """
    ks = 4.0 * coupling * shear_modulus
    kb = 4.0 * shear_modulus * length ** 2
    wb = Basis(vector_basis.mesh, ElementTriP2(), quadrature=(vector_basis.X, vector_basis.W))

    @BilinearForm
    def skew_uu(u, v, _):
        return ks * _theta(u) * _theta(v)

    @BilinearForm
    def skew_u_omega(omega, v, _):
        return -ks * omega * _theta(v)

    @BilinearForm
    def rotation(omega, eta, _):
        return ks * omega * eta + kb * (omega.grad[0] * eta.grad[0]
                                        + omega.grad[1] * eta.grad[1])

    Kuw = skew_u_omega.assemble(wb, vector_basis)
    L = sp.bmat([[skew_uu.assemble(vector_basis), Kuw],
                 [Kuw.T, rotation.assemble(wb)]]).tocsr()
    L.sum_duplicates()
    return L, wb


def couple_moduli(shear_modulus, length, coupling=COUPLING_RATIO):
    """(k_s, k_b): the moduli :func:`couple_update` takes, for l in mesh units."""
    return 4.0 * coupling * shear_modulus, 4.0 * shear_modulus * length ** 2


def couple_state(trial):
    """The micro-rotations' part of a converged state: the plastic parts and the
    reference kappa they act from (empty without them)."""
    return {k: trial[k] for k in ("couple_p", "couple_ref") if k in trial}


def couple_arrays(vector_basis, rotation_basis):
    """Bc (elements, quadrature points, 3, 18): the generalised strains
    kappa = (theta(u) - omega, d omega/dx, d omega/dz) at every quadrature point
    from an element's 12 displacement dofs then its 6 micro-rotation dofs."""
    G = np.stack([np.asarray(f[0].grad) for f in vector_basis.basis], axis=-1)  # (2, 2, e, q, i)
    w = rotation_basis.basis
    V = np.stack([np.asarray(f[0]) for f in w], axis=-1)                        # (e, q, j)
    dV = np.stack([np.asarray(f[0].grad) for f in w], axis=-1)                  # (2, e, q, j)
    zu = np.zeros_like(G[0, 0])
    rows = [np.concatenate([0.5 * (G[0, 1] - G[1, 0]), -V], axis=-1),
            np.concatenate([zu, dV[0]], axis=-1), np.concatenate([zu, dV[1]], axis=-1)]
    return np.stack(rows, axis=2)


def couple_update(kappa, kappa_p, strength, ks, kb, viscous_ratio=0.0):
    """The skew stress bounded by the shear strength, the couple stress elastic: a
    pure vectorised update.

    Parameters
    ----------
    kappa, kappa_p : ndarray (n, 3)
        Generalised strains (theta - omega, d omega/dx, d omega/dz) and their
        plastic parts at the start of the increment (only the first column's
        plastic part ever moves).
    strength : ndarray (n,)
        The shear strength tau_y at each point (the in-plane Mohr-Coulomb radius
        sin(phi) p + c cos(phi) of the current symmetric stress; below 0 counts
        as 0).
    ks, kb : float
        The skew modulus k_s and the bending modulus k_b = 4 G l^2.
    viscous_ratio : float
        q = eta / dt of the symmetric stress's Duvaut-Lions viscosity (0: rate
        independent).

    Returns
    -------
    s : ndarray (n, 3)
        (tau, m_x, m_z): the skew stress and the couple stress vector.
    D : ndarray (n, 3, 3)
        d s / d kappa at fixed strength.
    g : ndarray (n, 3)
        d s / d strength at fixed kappa (its first entry non-zero where the bound
        is active).
    kappa_p : ndarray (n, 3)
        The new plastic parts (a new array; the old one is not changed).

    Notes
    -----
    1. Trial: tau_tr = k_s (kappa_0 - kappa_p0).
    2. Bound |tau| <= tau_y: beyond it tau = tau_y sign(tau_tr), D_00 = 0,
       g_0 = sign(tau_tr), and the excess (tau_tr - tau) / k_s goes to kappa_p0
       (perfectly plastic); inside it tau = tau_tr, D_00 = k_s.
       With q > 0 the bound is Duvaut-Lions viscous, as the symmetric stress's
       return map (mohr_coulomb_tensor, Notes 4): tau = (tau_y sign + q tau_tr) /
       (1 + q), D_00 = q k_s / (1 + q), g_0 = sign / (1 + q), and kappa_p0 =
       kappa_0 - tau / k_s. Why: the rate-independent bound's active set chattered
       at relative residuals of 1e-3 - 1e-4 on a steady discharge, with cut-backs
       where the viscous one converges.
    3. The couple stress stays elastic, m = k_b (kappa_12 - kappa_p12). Why: it
       acts on omega alone (the displacements see the micro-rotations only through
       tau, which is bounded), and it keeps omega's equation elliptic. With m
       bounded by l tau_y too, omega had no stiffness where both bounds were
       active, and Newton diverged on a test wedge (38 iterations) where this
       converges in 5.

    Inside the bound the update is the elastic one, whose Hessian is
    :func:`micro_rotation_operator`.

    Examples
    --------
    >>> import numpy as np
    >>> s, D, g, kp = couple_update(np.array([[2.0, 0.1, 0.0]]), np.zeros((1, 3)),
    ...                             np.array([1.0]), 4.0, 0.04)
    >>> [float(x) for x in (s[0, 0], s[0, 1], D[0, 0, 0], g[0, 0], kp[0, 0])]
    [1.0, 0.004, 0.0, 1.0, 1.75]
    """
    tau_y = np.maximum(strength, 0.0)
    e = kappa - kappa_p
    tau_tr = ks * e[:, 0]
    bound = np.abs(tau_tr) > tau_y
    q = viscous_ratio
    s = np.empty_like(e)
    s[:, 0] = np.where(bound, (np.clip(tau_tr, -tau_y, tau_y) + q * tau_tr) / (1 + q), tau_tr)
    s[:, 1:] = kb * e[:, 1:]
    D = np.zeros(e.shape + (3,))
    D[:, 0, 0] = np.where(bound, q * ks / (1 + q), ks)
    D[:, 1, 1] = D[:, 2, 2] = kb
    g = np.zeros_like(e)
    g[:, 0] = np.where(bound, np.sign(tau_tr) / (1 + q), 0.0)
    new = kappa_p.copy()
    new[:, 0] += (tau_tr - s[:, 0]) / ks
    return s, D, g, new


def element_pattern(element_dofs, n):
    """The CSR pattern (data = slot numbers) of every pair of each element's dofs.

    ``element_dofs`` (elements, dofs per element) lists all of an element's unknowns
    (u and omega); the pattern keeps the pairs whose values happen to be zero, so
    the x and z rows of a wall node have the same columns (the friction fold needs
    it) and the pattern never changes between iterations.
    """
    k = element_dofs.shape[1]
    rows = np.repeat(element_dofs, k, axis=1).ravel()
    cols = np.tile(element_dofs, (1, k)).ravel()
    pattern = sp.csr_matrix((np.ones(rows.size), (rows, cols)), shape=(n, n))
    pattern.sum_duplicates()
    pattern.sort_indices()
    pattern.data = np.arange(pattern.nnz, dtype=float)
    return pattern
