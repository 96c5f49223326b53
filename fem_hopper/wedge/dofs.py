"""The wedge's degrees of freedom: what is prescribed, what is free, and the wall's.

* outlet (z = z1): u_z = -u1 (0 while filling); u_x free (a smooth gate) or, with
  ``[model] outlet = "fixed"``, 0; on the axis u_x = 0 as well;
* the outlet-wall corner slides down along the wall with the outlet:
  (u_x, u_z) = -u1 (side tan(theta_w), 1);
* axis (half model): u_x = 0;
* every other wall node has its displacement in wall coordinates, a tangential
  u_t and a normal u_n (positive outward, into the wall), whose equations the
  wall contact chooses (:mod:`.contact`).

The reduced unknowns are x = (the free dofs, u_t of each wall node, u_n of each
wall node): u = T x + the prescribed values, and the reduced equations are
P R with P = T^T.

Example
-------
>>> from skfem import Basis, ElementTriP2, ElementVector
>>> from fem_hopper.wedge.mesh import load_mesh
>>> from fem_hopper.case import case_from_dict
>>> case = case_from_dict({
...     "hopper": {"theta_w": 30.0, "wall_friction": 20.0, "z1": 1.0, "z2": 3.0},
...     "material": {"E": 1.0, "nu": 0.3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
...     "model": {"kind": "2d"}})
>>> mesh = load_mesh(case, h=0.5)
>>> dofs = wedge_dofs(Basis(mesh, ElementVector(ElementTriP2())), mesh, 30.0, "smooth")
>>> dofs.T.shape[1] == dofs.free.size + 2 * len(dofs.wall_nodes)
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp


@dataclass(frozen=True)
class WedgeDofs:
    """The dof maps of one wedge mesh.

    ``prescribed_dofs`` move as u1 * ``coef``; ``free`` are the unconstrained
    dofs; ``wall_nodes`` (n, 2) the (x, z) dof pair of each wall node (the
    outlet corner excluded), ``wall_normals`` and ``wall_tangents`` (n, 2) its
    outward normal and upward tangent; ``Tw`` and ``Nw`` (ndofs x n) put a
    tangential and a normal value at each wall node; ``T`` and ``P`` the reduced
    unknowns' map and the reduced equations'.
    """

    prescribed_dofs: np.ndarray
    coef: np.ndarray
    free: np.ndarray
    wall_nodes: np.ndarray
    wall_normals: np.ndarray
    wall_tangents: np.ndarray
    Tw: sp.csr_matrix
    Nw: sp.csc_matrix
    T: sp.csr_matrix
    P: sp.csr_matrix

    @property
    def normal_unknowns(self) -> np.ndarray:
        """The positions of the wall nodes' u_n among the reduced unknowns."""
        n = len(self.wall_nodes)
        return self.free.size + n + np.arange(n)


def _named_nodes(basis, mesh):
    """{(x dof, z dof): set of boundary names} of every boundary node."""
    node = {}
    for name in mesh.boundaries:
        d = basis.get_dofs(name)
        xs = np.concatenate([d.nodal["u^1"], d.facet["u^1"]])
        zs = np.concatenate([d.nodal["u^2"], d.facet["u^2"]])
        for ix, iz in zip(xs, zs):
            node.setdefault((int(ix), int(iz)), set()).add(name)
    return node


def _classify(node, locs, tan_w, outlet):
    """(prescribed [(dof, coef)], wall [(ix, iz, side)]) of the boundary nodes."""
    prescribed, wall = [], []
    for (ix, iz), names in node.items():
        side = 1.0 if locs[0, ix] >= 0 else -1.0
        if "outlet" in names and "wall" in names:
            prescribed += [(ix, -side * tan_w), (iz, -1.0)]    # slides down the wall
        elif "outlet" in names:
            prescribed.append((iz, -1.0))
            if "axis" in names or outlet == "fixed":
                prescribed.append((ix, 0.0))
        elif "wall" in names:
            wall.append((ix, iz, side))
        elif "axis" in names:
            prescribed.append((ix, 0.0))
    return prescribed, wall


def _columns(pairs, vectors, n):
    """An (n x len(pairs)) map putting vectors[k] on the dof pair pairs[k]."""
    m = len(pairs)
    rows = np.asarray(pairs, dtype=int).reshape(-1)
    cols = np.repeat(np.arange(m), 2)
    return sp.csr_matrix((np.asarray(vectors, float).reshape(-1), (rows, cols)), shape=(n, m))


def wedge_dofs(basis, mesh, theta_w: float, outlet: str) -> WedgeDofs:
    """The dof maps of ``basis`` (vector P2) on the wedge ``mesh``, wall angle
    ``theta_w`` (deg), ``outlet`` "smooth" or "fixed"."""
    tan_w = math.tan(math.radians(theta_w))
    prescribed, wall = _classify(_named_nodes(basis, mesh), basis.doflocs, tan_w, outlet)
    n = basis.N
    presc = np.array([d for d, _ in prescribed], dtype=int)
    coef = np.array([c for _, c in prescribed], dtype=float)
    pairs = np.array([(ix, iz) for ix, iz, _ in wall], dtype=int).reshape(-1, 2)
    side = np.array([s for _, _, s in wall], dtype=float)
    norm = math.hypot(1.0, tan_w)
    normals = np.c_[side, -tan_w * np.ones_like(side)] / norm
    tangents = np.c_[side * tan_w, np.ones_like(side)] / norm
    free = np.setdiff1d(np.arange(n), np.concatenate([presc, pairs.ravel()]))
    Tw, Nw = _columns(pairs, tangents, n), _columns(pairs, normals, n)
    E = sp.csr_matrix((np.ones(free.size), (free, np.arange(free.size))), shape=(n, free.size))
    T = sp.hstack([E, Tw, Nw]).tocsr()
    return WedgeDofs(presc, coef, free, pairs, normals, tangents, Tw, Nw.tocsc(), T,
                     T.T.tocsr())
