"""What the wedge model reports of a converged state: wall values and 2D fields.

A mixin of :class:`fem_hopper.wedge.model.WedgeFE`: the State the driver yields
(right wall, sorted by z) with the wall zones labelled relative to the wall,
and the vertex fields written to the VTU. Stresses are **compression
positive**; sigma_n is the wall normal pressure recovered from the reactions.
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
    """make_state and its helpers; needs the WedgeFE wall maps and projection."""

    def make_state(self, u, trial, inc: Increment) -> State:
        """A State of the wall values (right wall, sorted by z) plus the 2D fields."""
        sig = trial["sigma"]
        R = trial["force"] - inc.load_factor * self.weight
        eps_p = equivalent_plastic_strain(trial["eps_p"].reshape(-1, 9))
        nodal = self.project(np.c_[sig[:, XX, XX], sig[:, YY, YY], sig[:, ZZ, ZZ],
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
        ne, nq = self.dx.shape
        reg = trial["region"].reshape(ne, nq)
        passive = (sig[:, XX, XX] >= sig[:, ZZ, ZZ]).reshape(ne, nq)
        # per triangle: the share of its quadrature points on the yield surface, and
        # the share on it with the horizontal stress the larger (passive)
        fields["cell_data"] = {
            "plastic_fraction": (reg != 0).mean(axis=1),
            "plastic_passive_fraction": ((reg != 0) & passive).mean(axis=1)}
        if self.rotation_basis is not None:
            self._couple_fields(trial, fields)
        # the slice theory's stage names do not fit the 2D wall, where the passive zone
        # comes in patches: 2D states are "filling" or "discharge", and the measured
        # passive fraction of the wall and plastic fraction of the section say the rest
        weight = self.dx.ravel()
        plastic = float(np.sum(weight * (trial["region"] != 0)) / np.sum(weight))
        return State(step=inc.step, stage="filling" if inc.filling else "discharge",
                     u1_bar=inc.u1_bar, load_factor=inc.load_factor, z_bar=z, w_bar=-uz,
                     sigma_z_bar=sz, sigma_x_bar=sx, sigma_y_bar=sy, zone=zone, eta_bar=eta,
                     xi_bar=xi, iterations=inc.iterations, residual=inc.residual,
                     plastic_strain=ep, residuals=inc.residuals, sigma_n_bar=p_wall[order],
                     fields=fields, corner_z_bar=CORNER_Z_BAR, wall_p2=True,
                     plastic_fraction=plastic, contact_settled=inc.contact_settled,
                     wall_mobilised=mobilised[order], sigma_z_outlet_bar=self.outlet_pressure(R))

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
        if getattr(self, "_outlet", None) is None:
            self._outlet = self._outlet_nodes()
        iz, m = self._outlet
        return float(R[iz].sum() / m.sum())

    def _outlet_nodes(self):
        """The outlet's vertical dofs without the corners, and their lumped lengths."""
        scalar, lumped, xz = lumped_boundary_mass(self.mesh, self.mesh.boundaries["outlet"])
        corner = np.isclose(np.abs(xz[0]), self.tan_w * xz[1])
        # the vector dofs pair (u_x, u_z) in the scalar dofs' order (see _fields)
        return 2 * scalar[~corner] + 1, lumped[~corner]

    def _mobilised(self, u):
        """tan(mu) g at every wall P2 point (g the friction law's mobilised fraction
        at each wall node's slip; 1 at the corner, whose pressure the recovery
        leaves out)."""
        if getattr(self, "_wall_node_of", None) is None:
            node = {int(ix): j for j, (ix, _) in enumerate(self.wall_nodes)}
            self._wall_node_of = np.array([node.get(int(ix), -1)
                                           for ix in self._wall_pairs[:, 0]])
        j = self._wall_node_of
        g, _ = self.friction(self.Tw.T @ u)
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
        if getattr(self, "_near", None) is None:
            tree = cKDTree(self.xq.reshape(2, -1).T)
            self._near = tree.query(self.wall_xz.T)[1]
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

    def _couple_fields(self, trial, fields):
        """The micro-rotations' stresses for the VTU, in place on ``fields``:
        ``skew_stress`` tau and ``couple_stress`` (m_x, 0, m_z) at the points
        (projected as the stress is) and the cell share of quadrature points whose
        skew stress is at its bound tau_y (``skew_bound_fraction``). All zero in
        filling, where they do not act (omega is held at 0)."""
        ne, nq = self.dx.shape
        s = trial.get("couple_stress")
        if s is None:
            s, bound = np.zeros((ne * nq, 3)), np.zeros((ne, nq), dtype=bool)
        else:
            # the viscous bound leaves tau a little above tau_y (its overstress)
            bound = (np.abs(s[:, 0]) >= (1 - 1e-9) * np.maximum(trial["couple_strength"], 0)
                     ).reshape(ne, nq)
        nodal = self.project(s)
        fields["point_data"]["skew_stress"] = nodal[:, 0]
        fields["point_data"]["couple_stress"] = np.c_[nodal[:, 1], np.zeros(len(nodal)),
                                                      nodal[:, 2]]
        fields["cell_data"]["skew_bound_fraction"] = bound.mean(axis=1)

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
        ux, uz = u[0:self.basis.N:2], u[1:self.basis.N:2]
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
        if self.rotation_basis is not None:
            # scalar P2 dofs: vertices then edge midpoints, the points' order
            point_data["micro_rotation"] = u[self.basis.N:]
        return {"points": points, "cells": [("triangle6", tri6)], "point_data": point_data,
                "axis": {"z_bar": self.mesh.p[1, order], "sigma_z_bar": szz[order],
                         "sigma_x_bar": sxx[order], "tau_xz_bar": sxz[order]}}
