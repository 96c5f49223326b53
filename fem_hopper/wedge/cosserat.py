"""Elastic micro-rotations (a Cosserat continuum): an internal length for the 2D wedge.

The option ``[solver] cosserat_length_2d`` = l / z1 > 0 gives every point of the
wedge an independent rotation omega (about the out-of-plane axis, a scalar P2
field) and adds the energy

    W_c = 1/2 integral [ k_s (theta(u) - omega)^2 + k_b |grad omega|^2 ] dA,

    theta(u) = 1/2 (du_x/dz - du_z/dx),   k_s = 4 G_c,   k_b = 4 G l^2,

with G_c = G (COUPLING_RATIO): the skew-symmetric stress k_s (theta - omega) =
2 G_c (2 (theta - omega)) resists a material rotation that the micro-rotation does
not follow, and the couple stress m = k_b grad omega = 4 G l^2 grad omega resists
a micro-rotation that varies over less than l (de Borst's 1991 m = 2 G l_c^2 grad
omega with l_c = sqrt(2) l). The symmetric stress, the Mohr-Coulomb return map and the wall law are
unchanged; W_c is linear and load independent, so it adds a constant operator L
to the residual (L w) and to the tangent.

Why: the rate-independent non-associated flow of the classical continuum forms
shear bands one element wide, whose number and place change with the mesh (the
2D wall-pressure saw-tooth, docs/models.md). Inside a band narrower than l the
material rotation theta jumps; omega cannot follow it without paying k_b, so
the band pays k_s: a band's width is set by l, not by h (Muehlhaus and
Vardoulakis 1987; de Borst 1991; Tejchman's silo-flow shear zones). Where the
deformation varies slowly on the scale l, omega = theta and W_c vanishes.

Boundary conditions: omega = 0 on the symmetry axis of a half model (a rotation
is odd about a mirror line); zero couple traction (natural) elsewhere. Stresses
are **compression positive** elsewhere in the model; W_c is a quadratic form and
does not depend on that sign.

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
