"""What the wedge model reports of a converged state: wall values and 2D fields.

:class:`WedgeStates` turns a converged displacement and trial state into the
State the driver yields (right wall, sorted by z) with the wall zones labelled
relative to the wall, and the vertex fields written to the VTU. Stresses are
**compression positive**; sigma_n is the wall normal pressure recovered from
the reactions.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from ..material.mohr_coulomb import equivalent_plastic_strain
from ..state import Increment, State, interfaces
from .assembly import XX, YY, ZZ, lumped_boundary_mass

# the wall above this z_bar is clear of the outlet corner's singularity
CORNER_Z_BAR = 1.2


class WedgeStates:
    """The States and fields of one wedge model.

    Parameters
    ----------
    case : Case
    fe : PlaneStrainFE
        The assembly (mesh, quadrature points, projection onto the vertices).
    dofs : WedgeDofs
        The wall nodes, their normals and tangential map.
    friction : WallFriction
        The wall's friction law (the mobilised friction at each wall point).
    """

    def __init__(self, case, fe, dofs, friction):
        self.case, self.fe, self.dofs, self.friction = case, fe, dofs, friction
        # the cone's reactions are per radian of azimuth, over the measure r ds
        self.axisymmetric = case.shape == "cone"
        self.mesh, self.weight = fe.mesh, fe.weight
        self.tan_w, self.tan_mu = math.tan(math.radians(case.theta_w)), case.tan_mu
        self._wall_mass()
        tree = cKDTree(fe.xq.reshape(2, -1).T)
        self._near = tree.query(self.wall_xz.T)[1]
        node = {int(ix): j for j, (ix, _) in enumerate(dofs.wall_nodes)}
        self._wall_node_of = np.array([node.get(int(ix), -1) for ix in self._wall_pairs[:, 0]])
        self._outlet = self._outlet_nodes()

    def _wall_mass(self):
        """Boundary mass of the wall, to turn nodal normal reactions into pressure."""
        self._wall_scalar, lumped, self.wall_xz = lumped_boundary_mass(
            self.mesh, self.mesh.boundaries["wall"], self.axisymmetric)
        # vector dof pairs of the same wall points, in the same order (the corner,
        # prescribed, has none)
        vec = {tuple(np.round(self.fe.basis.doflocs[:, ix], 12)): (ix, iz)
               for ix, iz in self.dofs.wall_nodes}
        self._wall_pairs = np.array([vec.get(tuple(np.round(p, 12)), (-1, -1))
                                     for p in self.wall_xz.T])
        normal = {(i, j): n for (i, j), n in zip(map(tuple, self.dofs.wall_nodes),
                                                 self.dofs.wall_normals)}
        self._keep = np.flatnonzero(self._wall_pairs[:, 0] >= 0)
        kept = self._wall_pairs[self._keep]
        self._keep_normals = np.array([normal[(i, j)] for i, j in kept]).reshape(-1, 2)
        self._wall_lumped = lumped[self._keep]

    def make_state(self, u, trial, inc: Increment) -> State:
        """A State of the wall values (right wall, sorted by z) plus the 2D fields."""
        sig = trial["sigma"]
        R = trial["force"] - inc.load_factor * self.weight
        eps_p = equivalent_plastic_strain(trial["eps_p"].reshape(-1, 9))
        nodal = self.fe.project(np.c_[sig[:, XX, XX], sig[:, YY, YY], sig[:, ZZ, ZZ],
                                   sig[:, XX, ZZ], eps_p])
        p_wall = self.wall_pressure(R)
        right = self.wall_xz[0] > 0
        order = np.flatnonzero(right)[np.argsort(self.wall_xz[1, right])]
        w_nodes = self._wall_scalar[order]
        sx, sy, sz, _, ep = nodal[w_nodes].T
        # zones from the nearest quadrature point: the projected plastic indicator
        # oscillates between vertex and midpoint values
        q = self._nearest_qp(order)
        zone = np.where(trial["region"][q] != 0,
                        np.where(self.wall_passive(sig[q]), "passive", "active"), "elastic")
        z = self.wall_xz[1, order]
        # the outlet corner is a stress singularity and always plastic: stages and
        # interfaces are read above it
        away = z > CORNER_Z_BAR
        eta, xi = interfaces(z[away], zone[away])
        pairs = self._wall_pairs[order]
        uz = np.where(pairs[:, 1] >= 0, u[np.maximum(pairs[:, 1], 0)], -inc.u1_bar)
        fields = self._fields(u, nodal)
        mobilised = self._mobilised(u)
        fields["wall"] = self._wall_line(p_wall, mobilised)
        ne, nq = self.fe.dx.shape
        reg = trial["region"].reshape(ne, nq)
        passive = (sig[:, XX, XX] >= sig[:, ZZ, ZZ]).reshape(ne, nq)
        # per triangle: the share of its quadrature points on the yield surface, and
        # the share on it with the horizontal stress the larger (passive)
        fields["cell_data"] = {
            "plastic_fraction": (reg != 0).mean(axis=1),
            "plastic_passive_fraction": ((reg != 0) & passive).mean(axis=1)}
        # the slice theory's stage names do not fit the 2D wall, where the passive zone
        # comes in patches: 2D states are "filling" or "discharge", and the measured
        # passive fraction of the wall and plastic fraction of the section say the rest
        weight = self.fe.dx.ravel()
        plastic = float(np.sum(weight * (trial["region"] != 0)) / np.sum(weight))
        return State(step=inc.step, stage="filling" if inc.filling else "discharge",
                     u1_bar=inc.u1_bar, load_factor=inc.load_factor, z_bar=z, w_bar=-uz,
                     sigma_z_bar=sz, sigma_x_bar=sx, sigma_y_bar=sy, zone=zone, eta_bar=eta,
                     xi_bar=xi, iterations=inc.iterations, residual=inc.residual,
                     plastic_strain=ep, residuals=inc.residuals, sigma_n_bar=p_wall[order],
                     fields=fields, corner_z_bar=CORNER_Z_BAR, wall_p2=True,
                     plastic_fraction=plastic, contact_settled=inc.contact_settled,
                     wall_mobilised=mobilised[order], sigma_z_outlet_bar=self.outlet_pressure(R))

    def wall_pressure(self, R):
        """sigma_n (compression positive) at the wall's P2 points, from the reactions.

        The wall's nodal force on the material is -R (R = internal - external);
        its normal component against the outward normal is the nodal pressure
        force f_i, spread back into a pressure by the lumped (row-sum) boundary
        mass: p_i = f_i / m_i, m_i the node's share of the wall length (Simpson's
        weights on each P2 edge). Lumped and not the consistent M p = f: the
        weights are positive, so a wall that only pushes (f >= 0, unilateral
        contact) reads p >= 0 everywhere, where the consistent solve turns one
        tensile corner reaction into a ten times larger tensile pressure; it is
        also smoother. Simpson integrates the P2 interpolant exactly, so the wall's
        total force is the sum of the nodal reactions either way. The outlet corner
        node carries the outlet reaction too and is left out (NaN).
        """
        ix, iz = self._wall_pairs[self._keep].T
        n = self._keep_normals
        p = np.full(len(self._wall_scalar), np.nan)
        p[self._keep] = -(R[ix] * n[:, 0] + R[iz] * n[:, 1]) / self._wall_lumped
        return p

    def outlet_pressure(self, R):
        """The outlet's mean vertical pressure (compression positive), from its reactions.

        The slice models' sigma_z at z1 is the section's mean vertical stress,
        which the outlet carries. In 2D the nodal stress at the wall's outlet
        corner (a singularity) is no estimate of it: it read -0.2 gamma z1 in
        discharge. Instead it is read as sigma_n is at the wall: the outlet's
        nodal reactions against its outward normal (0, -1), R_z, over the outlet
        length they stand for (Simpson's weights on each P2 edge), the corner
        node left out because it carries the wall's reaction too.
        """
        iz, m = self._outlet
        return float(R[iz].sum() / m.sum())

    def _outlet_nodes(self):
        """The outlet's vertical dofs without the corners, and their lumped lengths."""
        scalar, lumped, xz = lumped_boundary_mass(self.mesh, self.mesh.boundaries["outlet"],
                                                  self.axisymmetric)
        corner = np.isclose(np.abs(xz[0]), self.tan_w * xz[1])
        # the vector dofs pair (u_x, u_z) in the scalar dofs' order (see _fields)
        return 2 * scalar[~corner] + 1, lumped[~corner]

    def _mobilised(self, u):
        """tan(mu) g at every wall P2 point (g the friction law's mobilised fraction
        at each wall node's slip; 1 at the corner, whose pressure the recovery
        leaves out)."""
        j = self._wall_node_of
        g, _ = self.friction.mobilised(self.dofs.Tw.T @ u)
        return self.tan_mu * np.where(j >= 0, g[np.maximum(j, 0)], 1.0)

    def wall_passive(self, sig):
        """True where the right wall's normal stress exceeds the in-plane mean stress.

        The slice theory calls a zone passive when sigma_x = k sigma_z, its principal
        stresses with no shear. At a rough inclined wall the shear rotates the
        principal axes: a plastic point with fully mobilised friction has its major
        principal stress at omega = (mu + asin(sin mu / sin phi))/2 from the wall
        normal in the passive state and at 90 deg + (mu - asin(...))/2 in the active
        one (the two points of the Mohr circle with tau = tan(mu) sigma_n). With
        theta_w + omega > 45 deg (30 + 31.6 for theta_w = 30, mu = 20, phi = 30)
        the passive wall state has sigma_zz > sigma_xx, so comparing sigma_xx with
        sigma_zz labelled it active. The wall-relative test is sigma_n > p, i.e. the
        major axis within 45 deg of the wall normal. Compression positive.
        """
        c, s = math.cos(math.radians(self.case.theta_w)), math.sin(math.radians(self.case.theta_w))
        snn = c * c * sig[:, XX, XX] - 2 * c * s * sig[:, XX, ZZ] + s * s * sig[:, ZZ, ZZ]
        return snn >= 0.5 * (sig[:, XX, XX] + sig[:, ZZ, ZZ])

    def _nearest_qp(self, order):
        return self._near[order]

    def _wall_line(self, p_wall, mobilised):
        """The wall as its own quadratic polyline (VTK line3, every wall P2 point):
        sigma_n_bar and the friction traction tau_w_bar = tan(mu) g sigma_n_bar (both
        compression positive, NaN at the outlet corner, whose pressure the recovery
        leaves out), so that ParaView plots the wall values without NaN padding."""
        wall = self.mesh.boundaries["wall"]
        nv = self.mesh.p.shape[1]
        ends = self.mesh.facets[:, wall]
        dofs = np.vstack([ends, nv + wall])   # line3: end, end, middle
        cells = np.searchsorted(self._wall_scalar, dofs).T
        xz = self.wall_xz
        return {"points": np.c_[xz[0], np.zeros(xz.shape[1]), xz[1]],
                "cells": [("line3", cells)],
                "point_data": {"sigma_n_bar": p_wall, "tau_w_bar": mobilised * p_wall,
                               "z_bar": xz[1]}}

    def _fields(self, u, nodal):
        """Point fields for the VTU on the P2 mesh itself: every vertex and mid-side
        node, quadratic triangles (VTK type 22), normalised units.

        Scalar P2 dofs are the vertices then the facets (edge midpoints), and the
        projected values come in that order; the vector dofs pair (u_x, u_z) the same
        way. skfem's t2f lists a triangle's edges as (0, 1), (1, 2), (0, 2), which is
        VTK's quadratic-triangle order.
        """
        nv = self.mesh.p.shape[1]
        xz = np.hstack([self.mesh.p, 0.5 * (self.mesh.p[:, self.mesh.facets[0]]
                                            + self.mesh.p[:, self.mesh.facets[1]])])
        n = xz.shape[1]
        ux, uz = u[0::2], u[1::2]
        sxx, syy, szz, sxz, ep = nodal.T
        tensor = np.zeros((n, 9))
        tensor[:, 0], tensor[:, 4], tensor[:, 8] = sxx, syy, szz
        tensor[:, 2] = tensor[:, 6] = sxz
        principal = np.linalg.eigvalsh(tensor.reshape(n, 3, 3))[:, ::-1]
        points = np.c_[xz[0], np.zeros(n), xz[1]]
        tri6 = np.vstack([self.mesh.t, nv + self.mesh.t2f]).T
        axis = np.isclose(self.mesh.p[0], 0.0)
        order = np.flatnonzero(axis)[np.argsort(self.mesh.p[1, axis])]
        point_data = {"displacement": np.c_[ux, np.zeros(n), uz], "stress": tensor,
                      "sigma_1": principal[:, 0], "sigma_2": principal[:, 1],
                      "sigma_3": principal[:, 2], "plastic_strain": ep}
        if self.axisymmetric:
            # the tensor's yy is the hoop stress; a scalar of its own to colour by
            point_data["sigma_theta"] = syy
        return {"points": points, "cells": [("triangle6", tri6)], "point_data": point_data,
                "axis": {"z_bar": self.mesh.p[1, order], "sigma_z_bar": szz[order],
                         "sigma_x_bar": sxx[order], "tau_xz_bar": sxz[order]}}
