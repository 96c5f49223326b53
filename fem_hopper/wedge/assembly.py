"""Plane-strain small-strain assembly with vector P2 triangles (scikit-fem).

Compression positive: eps = -sym(grad u); the internal force and consistent
tangent of integral sigma : eps(v) dA from the Mohr-Coulomb tensor return map
at every quadrature point, evaluated with element arrays precomputed from the
skfem basis (batched products, no Python loop over elements). eps_yy = 0
(plane strain); sigma_yy is kept. Used by the wedge model and by the
verification's patch and homogeneous-compression tests on any mesh.

Example
-------
>>> import numpy as np
>>> from skfem import MeshTri
>>> from fem_hopper.wedge.assembly import PlaneStrainFE
>>> from fem_hopper.material.mohr_coulomb import MohrCoulomb
>>> fe = PlaneStrainFE(MeshTri().refined(2), MohrCoulomb(1.0, 0.3, 30.0, 0.0), False)
>>> R, K, _ = fe.evaluate(np.zeros(fe.ndofs), fe.initial_state(), 0.0)
>>> float(abs(R).max()), K.shape == (fe.ndofs, fe.ndofs)
(0.0, True)
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from skfem import Basis, BilinearForm, ElementTriP1, ElementTriP2, ElementVector, FacetBasis

from ..material.mohr_coulomb_tensor import (
    elastic_update_tensor,
    initial_state_tensor,
    return_map_tensor,
)

INTORDER = 2  # three-point rule: exact for the P2 stiffness on straight triangles
XX, YY, ZZ = 0, 1, 2  # tensor axes (x, y, z); y is the plane-strain direction


class PlaneStrainFE:
    """Vector P2 plane strain on a skfem MeshTri whose coordinates are (x, z).

    ``COMPONENTS`` are the tensor components the strain-displacement rows give, in
    their order (a shear row is the engineering strain 2 eps_ab).
    """

    COMPONENTS = ((XX, XX), (ZZ, ZZ), (XX, ZZ))

    def __init__(self, mesh, material, plasticity=True):
        self.mesh = mesh
        self.material = material
        self.plasticity = plasticity
        self.update = return_map_tensor if plasticity else elastic_update_tensor
        self.basis = Basis(mesh, ElementVector(ElementTriP2()), intorder=INTORDER)
        self._element_arrays()
        self._proj = None

    @property
    def ndofs(self):
        return self.basis.N

    def initial_state(self):
        return initial_state_tensor(self.nqp)

    def commit(self, trial, u1):
        """The material state the next increment starts from (rate independent)."""
        return {"eps_p": trial["eps_p"], "region": trial["region"]}

    def _strain_rows(self, G, V):
        """Compression-positive (eps_xx, eps_zz, gamma_xz) rows per local dof."""
        return -np.stack([G[0, 0], G[1, 1], G[0, 1] + G[1, 0]], axis=2)  # (e, q, 3, i)

    def _measure(self):
        """The quadrature weights of integral ... dA."""
        return np.asarray(self.basis.dx)

    def _element_arrays(self):
        """B: the strain rows of :meth:`_strain_rows` per local dof, and dx."""
        b = self.basis
        G = np.stack([np.asarray(f[0].grad) for f in b.basis], axis=-1)  # (2, 2, e, q, i)
        V = np.stack([np.asarray(f[0]) for f in b.basis], axis=-1)  # (2, e, q, i)
        self.xq = np.asarray(b.global_coordinates())                       # (2, e, q)
        self.B = self._strain_rows(G, V)
        self.dx = self._measure()
        self.BtW = (self.B * self.dx[..., None, None]).reshape(
            self.dx.shape[0], -1, self.B.shape[-1]).transpose(0, 2, 1)     # (e, i, q*3)
        self.dofs = b.element_dofs.T                                        # (e, i)
        self._V = V
        # gravity b = (0, -1) per unit load
        self.weight = self.body_force(lambda x, z: (0.0 * x, -1.0 + 0.0 * z))
        rows = np.repeat(self.dofs, self.dofs.shape[1], axis=1).ravel()
        cols = np.tile(self.dofs, (1, self.dofs.shape[1])).ravel()
        pattern = sp.csr_matrix((np.arange(rows.size) + 1.0, (rows, cols)), shape=(b.N, b.N))
        pattern.sum_duplicates()
        # map every element-matrix entry to its slot in the CSR data array
        pattern.data = np.arange(pattern.nnz, dtype=float)
        self._csr = pattern
        self._slot = np.asarray(pattern[rows, cols]).ravel().astype(int)
        self.nqp = self.dx.size

    def body_force(self, fun):
        """Load vector of the body force ``fun(x, z) -> (b_x, b_z)`` (per unit volume)."""
        bx, bz = fun(self.xq[0], self.xq[1])
        f = np.einsum("eqi,eq->ei", self._V[0], bx * self.dx) + \
            np.einsum("eqi,eq->ei", self._V[1], bz * self.dx)
        return np.bincount(self.dofs.ravel(), f.ravel(), minlength=self.basis.N)

    def strains(self, u):
        n = len(self.COMPONENTS)
        e = np.einsum("eqai,ei->eqa", self.B, u[self.dofs]).reshape(-1, n)
        eps = np.zeros((e.shape[0], 3, 3))
        for k, (a, b) in enumerate(self.COMPONENTS):
            if a == b:
                eps[:, a, a] = e[:, k]
            else:
                eps[:, a, b] = eps[:, b, a] = 0.5 * e[:, k]
        return eps

    def internal_force(self, sig):
        """Assembled integral sigma : eps(v) for quadrature-point stress tensors (n, 3, 3)."""
        ne, nq = self.dx.shape
        n = len(self.COMPONENTS)
        s = np.stack([sig[:, a, b] for a, b in self.COMPONENTS], axis=-1)
        return np.bincount(self.dofs.ravel(), (self.BtW @ s.reshape(ne, nq * n, 1))[..., 0]
                           .ravel(), minlength=self.ndofs)

    def evaluate(self, u, state, load, material=None):
        """(R, K, trial) at displacement u from the committed ``state``: R = internal
        force - load * weight, K its consistent tangent (CSR on the assembly's fixed
        pattern), trial the return map's new state with the stress ``sigma`` and the
        internal force ``force``. ``material`` replaces the assembly's own (the
        wedge's regularised material at this load)."""
        mat = self.material if material is None else material
        sig, C, new = self.update(self.strains(u), state, mat)
        ne, nq = self.dx.shape
        ij, n = self.COMPONENTS, len(self.COMPONENTS)
        D = np.stack([np.stack([C[:, a, b, k, l] for k, l in ij], axis=-1)
                      for a, b in ij], axis=1)                           # (n_qp, n, n)
        force = self.internal_force(sig)
        DB = (D.reshape(ne, nq, n, n) @ self.B).reshape(ne, nq * n, -1)
        Ke = self.BtW @ DB
        # K shares the pattern's index arrays (never changed in place): the wedge's
        # reduction recognises its pattern by the arrays' address, not by comparing
        # millions of indices
        p = self._csr
        data = np.bincount(self._slot, Ke.ravel(), minlength=p.nnz)
        K = sp.csr_matrix((data, p.indices, p.indptr), shape=p.shape, copy=False)
        # "force": the internal force of this evaluation, which the wall and outlet
        # reactions are read from
        return force - load * self.weight, K, dict(new, sigma=sig, force=force)

    def _projector(self):
        """L2 projection of quadrature values onto continuous P1 (factorised once).

        P1, not P2: the three quadrature points of the stresses integrate the P1
        mass matrix and right-hand side exactly, whereas a P2 projection from
        them is under-integrated (6 dofs per element from 3 values).
        """
        if self._proj is None:

            @BilinearForm
            def mass(u, v, _):
                return u * v

            sb = Basis(self.mesh, ElementTriP1(), intorder=INTORDER)
            phi = np.stack([np.asarray(f[0]) for f in sb.basis], axis=-1)   # (e, q, i)
            self._proj = (sb, spla.splu(mass.assemble(sb).tocsc()),
                          phi * np.asarray(sb.dx)[..., None], sb.element_dofs.T)
        return self._proj

    def project(self, values):
        """Values of quadrature-point ``values`` (n_qp, k) at the scalar P2 dof points.

        The L2 projection onto continuous P1 gives the vertex values; an edge
        midpoint takes the mean of its two vertices (exact for the P1 field).
        """
        sb, lu, phidx, dofs = self._projector()
        ne, nq = self.dx.shape
        v = np.asarray(values).reshape(ne, nq, -1)
        rhs = np.stack([np.bincount(dofs.ravel(), np.einsum("eqi,eq->ei", phidx, v[..., k])
                                    .ravel(), minlength=sb.N) for k in range(v.shape[-1])],
                       axis=-1)
        vert = lu.solve(rhs)
        mid = 0.5 * (vert[self.mesh.facets[0]] + vert[self.mesh.facets[1]])
        return np.vstack([vert, mid])


class AxisymmetricFE(PlaneStrainFE):
    """Vector P2 on the half plane r >= 0 of an axisymmetric body, coordinates (r, z).

    The strain rows add the hoop strain, eps_tt = -u_r/r (compression positive),
    as the tensor's y component, so the return map sees the hoop stress as a
    principal stress; every integral carries the measure r dr dz (per radian). The
    axis condition u_r = 0 is the caller's (a Dirichlet condition on the axis
    dofs); the quadrature points lie inside the triangles, never on the axis.

    Example
    -------
    A solid cylinder under uniform strain eps_rr = eps_tt = a (u_r = -a r): the hoop
    row gives the same strain as the radial one at every quadrature point.

    >>> import numpy as np
    >>> from skfem import MeshTri
    >>> from fem_hopper.material.mohr_coulomb import MohrCoulomb
    >>> fe = AxisymmetricFE(MeshTri().refined(1), MohrCoulomb(1.0, 0.3, 30.0, 0.0), False)
    >>> r = fe.basis.doflocs[0]
    >>> u = np.where(np.arange(fe.ndofs) % 2 == 0, -0.01 * r, 0.0)
    >>> eps = fe.strains(u)
    >>> bool(np.allclose(eps[:, 0, 0], 0.01) and np.allclose(eps[:, 1, 1], 0.01))
    True
    """

    COMPONENTS = ((XX, XX), (ZZ, ZZ), (XX, ZZ), (YY, YY))

    def _strain_rows(self, G, V):
        hoop = -V[0] / self.xq[0][..., None]
        return np.concatenate([super()._strain_rows(G, V), hoop[:, :, None, :]], axis=2)

    def _measure(self):
        return np.asarray(self.basis.dx) * self.xq[0]


def lumped_boundary_mass(mesh, facets, axisymmetric=False):
    """(dofs, lumped, xz) of the scalar P2 dofs on ``facets``: the dofs (sorted), the
    row sums of their boundary mass (Simpson's 1/6, 4/6, 1/6 of each edge's length,
    all positive) and their locations. A nodal reaction over its lumped length is
    the boundary pressure the wall and the outlet are read with.

    ``axisymmetric``: the mass of the measure r ds (per radian), as the
    axisymmetric reactions are. Its row sums are positive off the axis and 0 at a
    node on it (a vertex function of a P2 edge has zero moment in r along it)."""
    fb = FacetBasis(mesh, ElementTriP2(), facets=facets)

    @BilinearForm
    def mass(u, v, w):
        return u * v * w.x[0] if axisymmetric else u * v

    dofs = np.unique(fb.get_dofs(facets).flatten())
    M = mass.assemble(fb).tocsr()[dofs][:, dofs].tocsc()
    return dofs, np.asarray(M.sum(axis=1)).ravel(), fb.doflocs[:, dofs]
