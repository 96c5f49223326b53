"""Coulomb friction at the wedge's walls, folded into the wall nodes' tangential rows.

The wall's tangential nodal force on the material is tan(mu) g times its normal
(compressive) one, lambda = -R . n, and acts up the wall against the downward
slip; g is the mobilised fraction of the friction (:meth:`WallFriction.mobilised`).
Adding tan(mu) g (R . n) t to R makes each wall node's tangential equation
t . R = tan(mu) g lambda and leaves its normal component, the pressure,
unchanged (t . n = 0). **Compression positive**: lambda > 0 pushes on the wall.

Example
-------
>>> import numpy as np
>>> g, dg = mobilised(np.array([-1.0, 0.0, 1.0]), "regularised", 0.1)
>>> np.round(g, 3).tolist(), np.round(dg, 3).tolist()
([1.0, -0.0, -1.0], [-0.0, -10.0, -0.0])
"""

from __future__ import annotations

import numpy as np


class WallFriction:
    """Friction of one wedge's wall nodes: the law and its fold into R and K.

    Parameters
    ----------
    dofs : WedgeDofs
        The wall nodes and their geometry.
    pattern : scipy.sparse.csr_matrix
        The assembly's CSR pattern whose ``data`` holds each entry's slot number;
        K's wall rows are folded in place on it.
    tan_mu : float
    law : str
        "full" or "regularised" (``[model] wall_law``).
    slip_scale : float
        The regularised law's slip scale delta (w_bar units).
    """

    def __init__(self, dofs, pattern, tan_mu, law, slip_scale):
        self.dofs, self.tan_mu, self.law, self.slip_scale = dofs, tan_mu, law, slip_scale
        self._rows, self._blocks = _fold_slots(dofs, pattern)

    def mobilised(self, u_t):
        """g and dg/du_t at the wall nodes' slips ``u_t`` (:func:`mobilised`)."""
        return mobilised(u_t, self.law, self.slip_scale)

    def fold(self, u, R, K):
        """(R, K) with the friction folded into the wall nodes' tangential rows; K in
        place on its own pattern.

        K gains Tw diag(tan mu g) Nw^T K and, for the regularised law, the
        derivative of g, Tw diag(tan mu (R . n) dg) Tw^T. A wall node's x and z rows
        have the same columns (the vector element couples both components to the
        same dofs), so Nw^T K is a combination of two aligned rows and adding it back
        along the tangent keeps K's pattern; the second term lives on the node's own
        2 x 2 block. In place and not by sparse products: those cost as much as the
        return map at 2k triangles, and a fixed pattern lets the reduction and the
        linear solver's analysis be done once (:mod:`.linear`).
        """
        d = self.dofs
        g, dg = self.mobilised(d.Tw.T @ u)
        rn = d.Nw.T @ R
        R = R + d.Tw @ (self.tan_mu * g * rn)
        px, pz, node, tx, tz, nx, nz = self._rows
        data = K.data
        w = self.tan_mu * g[node] * (nx[node] * data[px] + nz[node] * data[pz])
        if self.law != "full":
            c = self.tan_mu * rn * dg
            sxx, sxz, szx, szz = self._blocks
            data[sxx] += c * tx * tx
            data[sxz] += c * tx * tz
            data[szx] += c * tz * tx
            data[szz] += c * tz * tz
        data[px] += tx[node] * w
        data[pz] += tz[node] * w
        return R, K


def mobilised(u_t, law, slip_scale):
    """g and dg/du_t: the mobilised fraction of tan(mu) against the slip u_t (< 0 down).

    "full": g = 1, fully mobilised against downward slip, the slice theory's
    assumption. "regularised": g = tanh(-u_t/delta), delta = ``slip_scale``, a
    stick-slip Coulomb law that sticks where the material does not slide and
    reverses with the slip.
    """
    if law == "full":
        return np.ones_like(u_t), np.zeros_like(u_t)
    g = np.tanh(-u_t / slip_scale)
    return g, -(1 - g * g) / slip_scale


def _fold_slots(dofs, pattern):
    """(rows, blocks): the slots of the wall nodes' x and z rows in the CSR pattern
    with their geometry, and the slots of each node's (x, z) x (x, z) block."""
    ptr, idx = pattern.indptr, pattern.indices
    wn = dofs.wall_nodes
    starts_x, starts_z = ptr[wn[:, 0]], ptr[wn[:, 1]]
    counts = ptr[wn[:, 0] + 1] - starts_x
    if np.any(ptr[wn[:, 1] + 1] - starts_z != counts):
        raise RuntimeError("the x and z rows of a wall node differ in pattern")
    node = np.repeat(np.arange(len(wn)), counts)
    offset = np.arange(node.size) - np.repeat(np.cumsum(counts) - counts, counts)
    px, pz = starts_x[node] + offset, starts_z[node] + offset
    if not np.array_equal(idx[px], idx[pz]):
        raise RuntimeError("the x and z rows of a wall node differ in pattern")
    t, n = dofs.wall_tangents, dofs.wall_normals
    blocks = tuple(np.asarray(pattern[wn[:, a], wn[:, b]]).ravel().astype(int)
                   for a, b in ((0, 0), (0, 1), (1, 0), (1, 1)))
    return (px, pz, node, t[:, 0], t[:, 1], n[:, 0], n[:, 1]), blocks
