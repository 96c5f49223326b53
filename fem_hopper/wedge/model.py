"""The 2D hopper model (scikit-fem, vector P2 triangles), normalised units.

Coordinates (x, z) = (x, z)/z1 with z up from the apex; E = gamma = 1, as in
the 1D model. Unknown: the displacement u = (u_x, u_z) (u_z < 0 is downward;
``w = -u_z``). Strains and stresses are **compression positive**:
eps = -sym(grad u), and the weak form is

    integral sigma : eps(v) dA = integral b . v dA,     b = (0, -load),

with the Mohr-Coulomb tensor return map at every quadrature point. The plane
wedge (``[hopper] shape = "wedge"``) is plane strain: eps_yy = 0, sigma_yy kept.
The cone (``shape = "cone"``) is axisymmetric on its meridian half plane, x the
radius r: the tensor's y component is the hoop strain eps_yy = -u_x/r and its
stress, dA is r dr dz (per radian), and the axis x = 0 holds u_x = 0
(:class:`.assembly.AxisymmetricFE`). Everything else, the wall, the outlet and
the solver, is the same for both.

:class:`WedgeFE` is composed of parts with one job each: the assembly
(:mod:`.assembly`), the dofs and their constraints (:mod:`.dofs`: outlet, axis,
the sliding corner), the wall friction (:mod:`.walls`), the unilateral wall
contact (:mod:`.contact`), the regularised material
(:mod:`fem_hopper.wedge.regularisation`),
the linear solves on the reduced system (:mod:`.linear`) and the States and
fields (:mod:`.states`). It answers the solver's
:class:`~fem_hopper.solver.protocol.Model`.

Example
-------
>>> from fem_hopper.case import case_from_dict
>>> from fem_hopper.wedge.model import WedgeFE
>>> case = case_from_dict({
...     "hopper": {"theta_w": 30.0, "wall_friction": 20.0, "z1": 1.0, "z2": 3.0},
...     "material": {"E": 1.0, "nu": 0.3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
...     "model": {"kind": "2d"}})
>>> fe = WedgeFE(case, h=0.5)
>>> fe.ndofs > 0 and len(fe.dofs.wall_nodes) > 0
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..case import Case
from ..solver.protocol import Evaluation
from ..solver.recoveries import PatientNewton, ViscousHomotopy
from .assembly import AxisymmetricFE, PlaneStrainFE
from .contact import WallContact
from .dofs import wedge_dofs
from .linear import Reduction, linear_solver
from .mesh import load_mesh
from .regularisation import Regularisation
from .states import WedgeStates
from .walls import WallFriction


@dataclass(frozen=True)
class Linearised:
    """The wedge's tangent at one evaluation: K (friction folded in), and the
    contact set and wall gaps its correction holds the normal rows with."""

    K: sp.csr_matrix
    contact: np.ndarray
    gap: np.ndarray


class WedgeFE:
    """The 2D model of one Case.

    ``h`` and ``half`` make the generated mesh (no ``[model] mesh``); ``mesh``, a
    MeshTri in z1 units, replaces the case's. ``refine`` splits every triangle of
    the mesh into four that many times (the wall, axis, outlet and surface keep
    their names): half the element size, the same grading.
    """

    def __init__(self, case: Case, h: float | None = None, half: bool = True,
                 refine: int = 0, mesh=None):
        self.case = case
        self.unrefined_mesh = load_mesh(case, h, half) if mesh is None else mesh
        self.refinements = refine
        mesh = self.unrefined_mesh
        for _ in range(refine):
            mesh = mesh.refined()
        self.mesh = mesh
        self.regularisation = Regularisation.of(case)
        assembly = AxisymmetricFE if case.shape == "cone" else PlaneStrainFE
        self.fe = assembly(mesh, self.regularisation.base, case.plasticity)
        self.dofs = wedge_dofs(self.fe.basis, mesh, case.theta_w, case.outlet)
        self.prescribed_dofs, self.weight = self.dofs.prescribed_dofs, self.fe.weight
        self.ndofs = self.fe.ndofs
        self.friction = WallFriction(self.dofs, self.fe._csr, case.tan_mu, case.wall_law,
                                     case.slip_scale)
        self.reduction = Reduction(self.dofs.P, self.dofs.T, self.fe._csr)
        self.contact = WallContact(self.dofs, self.reduction.indices, self.reduction.indptr)
        self.solver = linear_solver(case.linear_solver, self.reduction.shape[1],
                                    case.solver_threads)
        self.states = WedgeStates(case, self.fe, self.dofs, self.friction)
        homotopy = ViscousHomotopy(self.regularised, self.commit)
        self.start = homotopy if case.plasticity else None
        self.recoveries = (homotopy, PatientNewton()) if case.plasticity else ()

    # -- the solver's questions ------------------------------------------------
    def prescribed(self, u1):
        return u1 * self.dofs.coef

    def initial_state(self):
        return dict(self.fe.initial_state(), u1=0.0, load=0.0)

    def commit(self, trial, u1):
        """The converged material state, with u1 and the gravity factor of the trial
        as the pseudo-times of the discharge and filling viscosities."""
        return {"eps_p": trial["eps_p"], "region": trial["region"], "u1": u1,
                "load": trial["load"]}

    def make_state(self, u, trial, inc):
        return self.states.make_state(u, trial, inc)

    def solver_state(self):
        """What a checkpoint keeps of the model beyond the material state: its linear
        solver's (Pardiso's analysed matrix; nothing for SuperLU)."""
        return self.solver.state()

    def restore_solver(self, state):
        """Continue from a checkpoint's :meth:`solver_state`."""
        self.solver.restore(state)

    def evaluate(self, u, state, load, extra_ratio=0.0) -> Evaluation:
        """The model at u from ``state``: the residual with the wall friction folded
        in, the tangent, and the equations (the free and wall-tangential balances,
        and each wall node's contact complementarity). ``extra_ratio`` is a viscous
        ratio added to the discharge one (:meth:`regularised`)."""
        du1 = self.outlet_u1(u) - state["u1"]
        mat = self.regularisation.material(load, du1, extra_ratio, load - state["load"])
        R, K, trial = self.fe.evaluate(u, state, load, mat)
        trial = dict(trial, load=load)
        R, K = self.friction.fold(u, R, K)
        contact, gap, lam = self.contact.decide(u, R)
        balance = self.dofs.P @ R
        n = self.dofs.free.size + len(self.dofs.wall_nodes)
        equations = np.concatenate([balance[:n], self.contact.equations(lam, gap, contact)])
        return Evaluation(R, Linearised(K, contact, gap), trial, equations, contact.tobytes())

    def correction(self, ev: Evaluation, dwb):
        lin, R = ev.tangent, ev.residual
        dw = np.zeros_like(R)
        dw[self.prescribed_dofs] = dwb
        if np.any(dwb):
            R = R + lin.K[:, self.prescribed_dofs] @ dwb
        A, b = self.contact.constrain(self.reduction(lin.K), -(self.dofs.P @ R),
                                      lin.contact, lin.gap)
        dw += self.dofs.T @ self.solver.solve(A, b)
        return dw

    # -- what the recoveries use -----------------------------------------------
    def regularised(self, ratio: float):
        """This model with the viscous ratio ``ratio`` added to its own (itself at 0),
        for the viscosity homotopy."""
        return self if ratio == 0 else _Regularised(self, ratio)

    # -- helpers ---------------------------------------------------------------
    def outlet_u1(self, u):
        """u1 of a displacement field, from its prescribed outlet dofs."""
        c = self.dofs.coef
        return float(c @ u[self.prescribed_dofs] / (c @ c))

    def refined(self):
        """A new model of the same case on this model's mesh refined once more."""
        return WedgeFE(self.case, mesh=self.unrefined_mesh, refine=self.refinements + 1)

    def rebuilt(self, case: Case):
        """A new model of ``case`` on this model's mesh (the same refinements): a
        second run beside this one, with solvers of its own."""
        return WedgeFE(case, mesh=self.unrefined_mesh, refine=self.refinements)


class _Regularised:
    """A wedge model with a viscous ratio added to its own: one stage of the
    viscosity homotopy (the model's set-up and solver are its, not copied)."""

    def __init__(self, model: WedgeFE, ratio: float):
        self.model, self.ratio = model, ratio
        self.weight, self.prescribed_dofs = model.weight, model.prescribed_dofs

    def prescribed(self, u1):
        return self.model.prescribed(u1)

    def evaluate(self, u, state, load):
        return self.model.evaluate(u, state, load, extra_ratio=self.ratio)

    def correction(self, ev, dwb):
        return self.model.correction(ev, dwb)
