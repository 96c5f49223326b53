"""The wedge's walls: Coulomb friction folded into the wall rows, unilateral
(Signorini) contact, and the wall pressure recovered from the reactions.

A mixin of :class:`fem_hopper.wedge.model.WedgeFE`; it needs the model's wall
maps (``Tw``, ``Nw``, ``wall_nodes``, ``_T_bilateral``), its CSR pattern and its
wall mass, set up by the model. **Compression positive**: sigma_n > 0 pushes on
the wall.
"""

from __future__ import annotations

import copy

import numpy as np
import scipy.sparse as sp

# relative size (of the largest wall force, or of the largest displacement) below
# which a wall node's tension or penetration is round-off, not a contact change
CONTACT_TOLERANCE = 1e-9


class WedgeWalls:
    """friction, the friction fold, wall_pressure and the contact active set."""

    def friction(self, u_t):
        """g and dg/du_t: the mobilised fraction of tan(mu) against the slip u_t (< 0 down).

        "full": g = 1 (fully mobilised against downward slip, the slice theory's
        assumption). "regularised": g = tanh(-u_t/delta), a stick-slip Coulomb
        law that sticks where the material does not slide and reverses with the
        slip; delta = ``[model] slip_scale`` in w_bar units.
        """
        if self.case.wall_law == "full":
            return np.ones_like(u_t), np.zeros_like(u_t)
        d = self.case.slip_scale
        g = np.tanh(-u_t / d)
        return g, -(1 - g * g) / d

    def _fold(self, K, g, rn=None, dg=None):
        """K + Tw diag(tan mu g) Nw^T K (+ Tw diag(tan mu rn dg) Tw^T), in place on K's pattern.

        The second term is the regularised law's dg/du_t (None for the full
        law, whose g is constant). A wall node's x and z rows have the same
        columns (the vector element couples both components to the same dofs),
        so Nw^T K is a combination of two aligned rows, and adding it back along
        the tangent keeps K's pattern; the second term lives on the node's own
        2 x 2 block, also in the pattern. Why in place and not the sparse
        products: those cost as much as the return map at 2k triangles, and a
        fixed pattern lets the reduction and the linear solver's analysis be
        done once (:mod:`.linear`). K comes from ``evaluate`` on the assembly's
        CSR pattern, whose slots ``_fold_indices`` located once.
        """
        px, pz, node, tx, tz, nx, nz = self._rows
        d = K.data
        w = self.tan_mu * g[node] * (nx[node] * d[px] + nz[node] * d[pz])
        if dg is not None:
            c = self.tan_mu * rn * dg
            sxx, sxz, szx, szz = self._blocks
            d[sxx] += c * tx * tx
            d[sxz] += c * tx * tz
            d[szx] += c * tz * tx
            d[szz] += c * tz * tz
        d[px] += tx[node] * w
        d[pz] += tz[node] * w
        return K

    def _fold_indices(self):
        """(rows, blocks): the slots of the wall nodes' x and z rows in the CSR pattern
        with their geometry, and the slots of each node's (x, z) x (x, z) block."""
        ptr, idx = self._csr.indptr, self._csr.indices
        px, pz, node = [np.zeros(0, int)], [np.zeros(0, int)], [np.zeros(0, int)]
        for j, (ix, iz) in enumerate(self.wall_nodes):
            a = np.arange(ptr[ix], ptr[ix + 1])
            b = np.arange(ptr[iz], ptr[iz + 1])
            if not np.array_equal(idx[a], idx[b]):
                raise RuntimeError("the x and z rows of a wall node differ in pattern")
            px.append(a)
            pz.append(b)
            node.append(np.full(a.size, j))
        tw = np.asarray(self.Tw.sum(axis=1)).ravel()   # each dof row holds one entry
        wn = self.wall_nodes.reshape(-1, 2)
        normals = self.wall_normals.reshape(-1, 2)
        # the pattern's data holds its own slot numbers
        blocks = tuple(np.asarray(self._csr[wn[:, a], wn[:, b]]).ravel().astype(int)
                       for a, b in ((0, 0), (0, 1), (1, 0), (1, 1)))
        rows = (np.concatenate(px), np.concatenate(pz), np.concatenate(node),
                tw[wn[:, 0]], tw[wn[:, 1]], normals[:, 0], normals[:, 1])
        return rows, blocks

    # -- wall values ---------------------------------------------------------
    def wall_pressure(self, R):
        """sigma_n (compression positive) at the wall's P2 points, from the reactions.

        The wall's nodal force on the material is -R (R = internal - external);
        its normal component against the outward normal is the nodal pressure
        force f_i, spread back into a pressure by the lumped (row-sum) boundary
        mass: p_i = f_i / m_i, m_i the node's share of the wall length (Simpson's
        weights on each P2 edge). Why lumped and not the consistent M p = f: the
        weights are positive, so a wall that only pushes (f >= 0, unilateral
        contact) reads p >= 0 everywhere, where the consistent solve turned one
        tensile corner reaction of -0.042 into -0.386 gamma z1; it is also
        smoother (max second difference over max, 30/20/30 at u1_bar 6: 0.209
        against 0.322). Simpson integrates the P2 interpolant exactly, so the
        wall's total force is the sum of the nodal reactions either way. The
        outlet corner node carries the outlet reaction too and is left out (NaN).
        """
        ix, iz = self._wall_pairs[self._keep].T
        n = self._keep_normals
        p = np.full(len(self._wall_scalar), np.nan)
        p[self._keep] = -(R[ix] * n[:, 0] + R[iz] * n[:, 1]) / self._wall_lumped
        return p

    # -- unilateral contact --------------------------------------------------
    def contact_update(self, u, trial, load):
        """The model with the wall nodes that pull released, or None if none changes.

        Signorini contact, one active-set pass per call (the driver re-solves the
        increment with the model returned): a wall node in contact whose normal
        wall force is tensile (the wall would pull the material) is released, both
        of its dofs free and no friction; a released node that has moved into the
        wall (u . n > 0, n outward) is put back in contact. Why: with the wall
        bilateral the cohesionless material at the wall/free-surface corner hung
        from the wall (a nodal reaction of -0.042 of the largest 1.82 at the end
        of filling, the seed case).
        """
        R = trial["force"] - load * self.weight
        force = -(self.Nw.T @ R)
        gap = self.Nw.T @ u
        released = self.released.copy()
        pulls = force < -CONTACT_TOLERANCE * max(np.abs(force).max(), 1e-300)
        released[~self.released & pulls] = True
        enters = gap > CONTACT_TOLERANCE * max(np.abs(u).max(), 1e-300)
        released[self.released & enters] = False
        if np.array_equal(released, self.released):
            return None
        return self.with_contact(released)

    def with_contact(self, released):
        """A copy whose reduced maps release the wall nodes ``released`` (a mask
        over ``wall_nodes``): each gets its normal displacement back as an unknown,
        and its normal balance as an equation."""
        other = copy.copy(self)
        other.released = np.asarray(released, dtype=bool).copy()
        other.T = sp.hstack([self._T_bilateral, self.Nw[:, other.released]]).tocsr()
        other.P = other.T.T.tocsr()
        return other

    def contact_project(self, u):
        """u with the normal displacement of the wall nodes in contact set to 0."""
        contact = ~self.released
        un = self.Nw.T @ u
        return u - self.Nw @ np.where(contact, un, 0.0)
