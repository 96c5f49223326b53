"""1D finite-element slice model in z (scikit-fem), normalised units.

Unknown: the downward displacement w(z_bar) on [1, N]. Strains, compression
positive: eps_z = dw/dz, eps_x = w/z, and the third principal strain eps_y = 0
in the plane wedge (plane strain) or the hoop strain eps_y = w/z in the cone
(the material slides along the wall, so eps_r = eps_theta); sigma_x, sigma_y,
sigma_z are principal. Slice equilibrium with the wall reaction folded into
alpha1 gives the (non-symmetric) weak form

    integral (sigma_z dv/dz + S alpha1 sigma_x v/z) z^S dz = load * integral v z^S dz,

S = 1 (wedge) or 2 (cone, sigma_x the radial stress), with sigma_z(N) = 0
natural and w(1) = u1 essential (0 while filling).

Example
-------
>>> from fem_hopper.case import case_from_dict
>>> from fem_hopper.model1d import SliceFE
>>> case = case_from_dict({
...     "hopper": {"theta_w": 30.0, "wall_friction": 30.0, "z1": 1.0, "z2": 5.0},
...     "material": {"E": 1.0, "nu": 1/3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
...     "model": {"elements": 20}})
>>> int(SliceFE(case).basis.N)
41
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_banded
from skfem import Basis, BilinearForm, ElementLineP1, ElementLineP2, LinearForm, MeshLine

from ..case import Case
from ..material.mohr_coulomb import (
    MohrCoulomb,
    elastic_update,
    equivalent_plastic_strain,
    initial_state,
    return_map,
    yield_function,
)
from ..solver.protocol import Evaluation
from ..state import Increment, State, interfaces, stage_of

# Chosen by the integration-order study (tests/test_model1d.py, docs/findings.md): reduced
# integration for both, one point for P1 and two for P2; full integration locks
# the isochoric plastic flow (eps_x^p + eps_z^p = 0) in the passive zones.
DEFAULT_INTORDER = {1: 1, 2: 3}
ZONE_TOL = 1e-6


def gauss_line(intorder):
    """Gauss-Legendre rule on the reference line [0, 1], exact to degree intorder.

    skfem's own line rules never go below two points; one-point (midpoint)
    integration of P1 is what keeps the isochoric plastic flow from locking.
    """
    npts = intorder // 2 + 1
    x, wts = np.polynomial.legendre.leggauss(npts)
    return np.array([0.5 * (x + 1)]), 0.5 * wts


def graded_nodes(N, elements, grading):
    """Nodes on [1, N], refined towards both ends for grading in (0, 1)."""
    s = np.linspace(0.0, 1.0, elements + 1)
    t = (1 - grading) * s + grading * (s - np.sin(2 * np.pi * s) / (2 * np.pi))
    return 1.0 + (N - 1.0) * t


def slice_forms(alpha1, S=1):
    """The residual and tangent forms of the slice equilibrium for one alpha1 and
    shape exponent S (``Dzx``, ``Dxx``: the stresses' derivatives by eps_x with
    the hoop strain, which moves with it in the cone, included)."""

    @LinearForm
    def internal_force(v, w):
        return (w.sz * v.grad[0] + S * alpha1 * w.sx * v / w.x[0]) * w.x[0] ** S

    @LinearForm
    def weight(v, w):
        return v * w.x[0] ** S

    @BilinearForm
    def tangent(du, v, w):
        ez, ex = du.grad[0], du / w.x[0]
        dsz = w.Dzz * ez + w.Dzx * ex
        dsx = w.Dxz * ez + w.Dxx * ex
        return (dsz * v.grad[0] + S * alpha1 * dsx * v / w.x[0]) * w.x[0] ** S

    return internal_force, weight, tangent


class SliceFE:
    """The 1D model: mesh, forms and material for one Case (normalised units).

    The dofs are numbered along z (dof 0 is the outlet node), so that the
    tangent is banded with half-bandwidth ``order``. The skfem forms of
    :func:`slice_forms` define the discretisation; the hot path evaluates the
    same integrals with element arrays precomputed from the skfem basis
    (one einsum each), which a test checks against skfem's own assembly.
    """

    X, Y, Z = 0, 1, 2  # principal components (x, y, z)
    # Newton from the predictor reaches every increment of the slice model
    start = None
    recoveries = ()

    def __init__(self, case: Case, alpha1: float | None = None):
        self.case = case
        self.N = case.N
        self.alpha1 = case.alpha1 if alpha1 is None else alpha1
        self.S = case.S
        # principal strains (x, y, z) from (eps_z, eps_x): eps_y = 0 in the wedge,
        # the hoop strain eps_x in the cone
        self._P = np.array([[0.0, 1.0], [0.0, self.S - 1.0], [1.0, 0.0]])
        mesh = MeshLine(graded_nodes(self.N, case.elements, case.grading))
        element = ElementLineP2() if case.order == 2 else ElementLineP1()
        self.intorder = case.intorder or DEFAULT_INTORDER[case.order]
        self.basis = Basis(mesh, element, quadrature=gauss_line(self.intorder))
        self.zq = np.asarray(self.basis.global_coordinates())[0]       # (nel, nqp)
        self.internal_force, weight, self.tangent_form = slice_forms(self.alpha1, self.S)
        # skfem dof i sits at position rank[i] along z
        self.rank = np.argsort(np.argsort(self.basis.doflocs[0], kind="stable"))
        self.weight = np.empty(self.basis.N)
        self.weight[self.rank] = weight.assemble(self.basis)
        self.prescribed_dofs = np.array([0])
        self.free = np.arange(1, self.basis.N)
        self.band = case.order
        self._element_arrays()
        # no [solver] apex_stiffness: the material's own default
        apex = MohrCoulomb.apex_stiffness if case.apex_stiffness is None else \
            case.apex_stiffness
        self.material = MohrCoulomb(E=1.0, nu=case.nu, phi=case.phi, psi=case.psi,
                                    c=case.c_bar, apex_stiffness=apex)
        self.update = return_map if case.plasticity else elastic_update
        self._order = np.argsort(self.zq.ravel(), kind="stable")

    def _element_arrays(self):
        """Strain-displacement arrays B (eps_z, eps_x rows) and the test arrays Bt."""
        b = self.basis
        phi = np.stack([np.asarray(f[0]) for f in b.basis], axis=-1)          # (e, q, i)
        dphi = np.stack([np.asarray(f[0].grad[0]) for f in b.basis], axis=-1)
        z = self.zq[..., None]
        self.B = np.stack([dphi, phi / z], axis=2)                            # (e, q, 2, i)
        # test functions carry S alpha1 on the x row and the measure z^S dx
        zdx = (self.zq ** self.S * b.dx)[..., None, None]
        self.Bt = self.B * np.array([1.0, self.S * self.alpha1])[:, None] * zdx
        self._BtT = self.Bt.reshape(len(self.zq), -1, self.Bt.shape[-1]).transpose(0, 2, 1)
        self.dofs = self.rank[b.element_dofs.T]                               # (e, i)
        n, u = b.N, self.band
        rows = self.dofs[:, :, None]
        cols = self.dofs[:, None, :]
        self._band_index = ((u + rows - cols) * n + cols).ravel()
        self._band_shape = (2 * u + 1, n)

    @property
    def ndofs(self):
        return self.basis.N

    def initial_state(self):
        return initial_state(self.zq.size)

    def commit(self, trial, u1):
        """The material state the next increment starts from (rate independent)."""
        return {"eps_p": trial["eps_p"], "region": trial["region"]}

    def solver_state(self):
        """None: nothing beyond the material state, each banded solve starts afresh."""

    def restore_solver(self, state):
        pass

    def prescribed(self, u1):
        """Value of the prescribed outlet dof at outlet displacement u1 (w(1) = u1)."""
        return np.full(1, u1)

    def strains(self, w):
        """Principal strains (x, y, z) at the quadrature points, and w there."""
        wl = w[self.dofs]
        ezx = np.einsum("eqai,ei->eqa", self.B, wl)
        eps = ezx @ self._P.T
        return eps.reshape(-1, 3), ezx[..., 1] * self.zq

    def evaluate(self, w, state, load) -> Evaluation:
        """Residual, banded tangent and trial material state at w (load: gravity factor)."""
        eps, wq = self.strains(w)
        sig, D, new = self.update(eps, state, self.material)
        shape = self.zq.shape
        idx = [self.Z, self.X]
        s2 = sig[:, idx].reshape(shape + (2,))
        D2 = (D[:, idx] @ self._P).reshape(shape + (2, 2))
        n = self.ndofs
        R = np.bincount(self.dofs.ravel(), np.einsum("eqai,eqa->ei", self.Bt, s2).ravel(),
                        minlength=n) - load * self.weight
        # batched matmul: several times faster than a three-operand einsum here
        ne = shape[0]
        Ke = self._BtT @ (D2 @ self.B).reshape(ne, -1, self.B.shape[-1])
        K = np.bincount(self._band_index, Ke.ravel(),
                        minlength=self._band_shape[0] * n).reshape(self._band_shape)
        return Evaluation(R, K, dict(new, sigma=sig, w=wq), R[self.free])

    def correction(self, ev: Evaluation, dwb):
        """Newton correction with the outlet increment dwb prescribed (banded LU)."""
        K, R = ev.tangent, ev.residual
        u = self.band
        rhs = -R[1:]
        rhs[:u] -= K[u + 1:, 0] * dwb[0]
        dw = np.empty_like(R)
        dw[0] = dwb[0]
        dw[1:] = solve_banded((u, u), K[:, 1:], rhs, check_finite=False)
        return dw

    def assembled(self, w, state, load):
        """R and K (sparse, along-z numbering) assembled by skfem itself, for checks."""
        p = np.argsort(self.rank)  # along-z position -> skfem dof
        eps, _ = self.strains(w)
        sig, D, _ = self.update(eps, state, self.material)
        shape = self.zq.shape
        X, Z = self.X, self.Z
        D2 = D[:, [Z, X]] @ self._P
        R = self.internal_force.assemble(self.basis, sz=sig[:, Z].reshape(shape),
                                         sx=sig[:, X].reshape(shape))
        K = self.tangent_form.assemble(
            self.basis, Dzz=D2[:, 0, 0].reshape(shape), Dzx=D2[:, 0, 1].reshape(shape),
            Dxz=D2[:, 1, 0].reshape(shape), Dxx=D2[:, 1, 1].reshape(shape))
        return R[p] - load * self.weight, K[p][:, p]

    def make_state(self, w, trial, inc: Increment) -> State:
        """A State of quadrature-point values sorted along z."""
        o = self._order
        sig = trial["sigma"][o]
        zone = zones(sig, self.material) if self.case.plasticity else \
            np.full(len(o), "elastic")
        z = self.zq.ravel()[o]
        eta, xi = interfaces(z, zone)
        return State(step=inc.step, stage=stage_of(zone, inc.filling), u1_bar=inc.u1_bar,
                     load_factor=inc.load_factor, z_bar=z, w_bar=trial["w"].ravel()[o],
                     sigma_z_bar=sig[:, self.Z], sigma_x_bar=sig[:, self.X],
                     sigma_y_bar=sig[:, self.Y], zone=zone, eta_bar=eta, xi_bar=xi,
                     iterations=inc.iterations, residual=inc.residual,
                     plastic_strain=equivalent_plastic_strain(trial["eps_p"][o]),
                     residuals=inc.residuals)


def zones(sigma, material):
    """'passive'/'active' where the stress is on the yield surface, else 'elastic'.

    Uses the stress (x, y, z columns), not the last increment's return, so that
    plastic material that is momentarily not loading still counts as plastic,
    as in the slice theory.
    """
    f = yield_function(sigma, material)
    scale = np.abs(sigma).max(axis=-1) + abs(material.c) + 1e-300
    plastic = f >= -ZONE_TOL * scale
    passive = sigma[:, 0] >= sigma[:, 2]
    return np.where(plastic, np.where(passive, "passive", "active"), "elastic")
