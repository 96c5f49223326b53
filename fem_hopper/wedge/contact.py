"""Unilateral (Signorini) contact of the wedge's wall, decided inside every Newton iteration.

Each wall node j has a normal displacement g_j = n . u_j (n outward: g > 0 is
into the wall) and a normal reaction lambda_j = -n . R_j, the wall's push on the
material (compression positive). Signorini's conditions g <= 0, lambda >= 0,
lambda g = 0 are one equation per node, the complementarity function

    C_j = min(lambda_j, -c g_j) = 0,        c = E (the stiffness scale),

solved by semi-smooth Newton with the rest of the equations (the primal-dual
active set method of Hintermueller, Ito and Kunisch, SIAM J. Optim. 13 (2002)
865-888). At every evaluation a node is in contact where lambda_j + c g_j >= 0:
its equation is then g_j = 0, and its u_n is held at the wall (the reduced
system's row for it becomes the identity); elsewhere it is released, with its
normal balance lambda_j = 0 as its equation and no friction (the folded friction
is tan(mu) g lambda_j, which vanishes with it). The set follows the iterate, so
no outer loop settles it; C is continuous, so a node at lambda = g = 0 that
flips between the two does not keep the residual from converging.

Example
-------
A node pressed on (lambda > 0) stays in contact; one pulled away with a gap
opening is released; one pushed into the wall is put back:

>>> import numpy as np
>>> lam, gap = np.array([2.0, -1.0, 0.0]), np.array([0.0, -0.5, 0.3])
>>> contact = in_contact(lam, gap, 1.0)
>>> contact.tolist(), complementarity(lam, gap, contact, 1.0).tolist()
([True, False, True], [-0.0, -1.0, -0.3])
"""

from __future__ import annotations

import numpy as np


def in_contact(lam, gap, c):
    """True where a wall node is in contact: lambda + c g >= 0."""
    return lam + c * gap >= 0


def complementarity(lam, gap, contact, c):
    """C = min(lambda, -c g), the branch of each node as ``contact`` chose it."""
    return np.where(contact, -c * gap, lam)


class WallContact:
    """The contact of one wedge's wall nodes on its reduced system's fixed pattern.

    Parameters
    ----------
    dofs : WedgeDofs
        The wall nodes, their normal map ``Nw`` and where their u_n sit among the
        reduced unknowns.
    indices, indptr : ndarray
        The CSC pattern of the reduced tangent (:class:`.linear.Reduction`).
    stiffness : float
        c of the complementarity function (E: 1 in normalised units).
    """

    def __init__(self, dofs, indices, indptr, stiffness=1.0):
        self.Nw, self.c = dofs.Nw, stiffness
        self.rows = dofs.normal_unknowns
        self.size = m = indptr.size - 1
        node_of_row = np.full(m, -1)
        node_of_row[self.rows] = np.arange(self.rows.size)
        # for every stored entry of the reduced tangent: the wall node whose normal
        # row it lies in (-1: another row), and where each normal row's diagonal is
        self._entry_node = node_of_row[indices]
        column = np.repeat(np.arange(m), np.diff(indptr))
        diagonal = (indices == column) & (node_of_row[column] >= 0)
        self._diagonal = np.flatnonzero(diagonal)[np.argsort(node_of_row[column[diagonal]])]

    def decide(self, u, R):
        """(contact, gap, lambda) of the wall nodes at displacement u, residual R."""
        lam = -(self.Nw.T @ R)
        gap = self.Nw.T @ u
        return in_contact(lam, gap, self.c), gap, lam

    def equations(self, lam, gap, contact):
        """The complementarity function of every wall node."""
        return complementarity(lam, gap, contact, self.c)

    def constrain(self, A, b, contact, gap):
        """The reduced system (A x = b, A in CSC on the fixed pattern) with each
        contact node's normal row replaced by c du_n = -c g: in place."""
        held = self._entry_node >= 0
        held[held] = contact[self._entry_node[held]]
        A.data[held] = 0.0
        A.data[self._diagonal[contact]] = self.c
        b[self.rows[contact]] = -self.c * gap[contact]
        return A, b

    def free_unknowns(self, contact):
        """The reduced unknowns this contact set leaves free (every one but the
        held u_n of the nodes in contact)."""
        keep = np.ones(self.size, dtype=bool)
        keep[self.rows[contact]] = False
        return np.flatnonzero(keep)
