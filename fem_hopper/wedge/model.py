"""2D plane-strain wedge model (scikit-fem, vector P2 triangles), normalised units.

Coordinates (x, z) = (x, z)/z1 with z up from the apex; E = gamma = 1, as in
the 1D model. Unknown: the displacement u = (u_x, u_z) (u_z < 0 is downward;
``w = -u_z``). Strains and stresses are **compression positive**:
eps = -sym(grad u), and the weak form is

    integral sigma : eps(v) dA = integral b . v dA,     b = (0, -load),

with eps_yy = 0 (plane strain, sigma_yy kept) and the Mohr-Coulomb tensor
return map at every quadrature point.

Boundary conditions
-------------------
* wall (x = +-z tan(theta_w)): unilateral contact (:mod:`.walls`); a node in
  contact has no penetration, u . n = 0, exact: it keeps one unknown, its
  tangential displacement u_t (u = t u_t). Its
  equation is the nodal balance along d = t + tan(mu) n, which says that the
  wall's tangential nodal force on the material is tan(mu) times its normal
  (compressive) nodal force and acts upward along the wall: Coulomb friction
  fully mobilised against the downward slip. A node whose wall force would
  pull is released (both dofs free, no friction). The wall normal reaction is
  recovered as a pressure sigma_n by the wall's lumped boundary mass.
* outlet (z = z1): u_z = -u1 (0 while filling), u_x free (smooth gate) or, with
  ``[model] outlet = "fixed"``, u_x = 0; the outlet-wall corner moves along the
  wall either way (no penetration wins there).
* axis (half model): u_x = 0. Surface: traction free.

Example
-------
>>> from fem_hopper.case import case_from_dict
>>> from fem_hopper.wedge.model import WedgeFE
>>> case = case_from_dict({
...     "hopper": {"theta_w": 30.0, "wall_friction": 20.0, "z1": 1.0, "z2": 3.0},
...     "material": {"E": 1.0, "nu": 0.3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
...     "model": {"kind": "2d"}})
>>> fe = WedgeFE(case, h=0.5)
>>> fe.ndofs > 0 and fe.wall_nodes.size > 0
True
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from ..case import Case
from ..errors import CaseError
from ..material.mohr_coulomb import MohrCoulomb
from .assembly import PlaneStrainFE, lumped_boundary_mass
from .branch import WedgeBranch
from .cosserat import couple_state
from .linear import PARDISO_MISSING, Reduction, linear_solver, pardiso_available
from .mesh import load_mesh
from .regularised import VISCOSITY_2D, WedgeRegularised
from .states import WedgeStates
from .walls import WedgeWalls

# Apex tangent fraction during filling when the case does not set [solver]
# apex_stiffness: in 2D the cohesionless free surface puts whole patches at the
# apex in the first filling increment, and 1e-6 D there leaves the Newton matrix
# near-singular. The stresses (and so the converged state) do not depend on this
# value. From the end of filling on the tangent is APEX_STIFFNESS_2D_DISCHARGE:
# 1e-2 made Newton's tail linear there, and 1e-6 stalled more runs than 1e-4
# (WedgeFE.material_at).
APEX_STIFFNESS_2D = 1e-2
APEX_STIFFNESS_2D_DISCHARGE = 1e-4
# Cohesion (in units of gamma z1) given to a cohesionless material in 2D. With
# c = 0 the stress-free start of filling sends the Newton iterates near the free
# surface into tension, where every point returns to the apex and the iteration
# runs away on fine meshes; a cohesion of 1e-3 gamma z1 lets those points stay
# elastic on the way. It shifts the yield surface by 2 c cos(phi) ~ 2e-3 of the
# stress at one outlet depth; tests/test_model2d.py measures its effect on the
# wall pressure (halving it changes sigma_n by < 1e-3 relative). While filling it
# grows with the gravity factor (WedgeFE.material_at); with that and the start
# detour, filling on 8k triangles converges with this value. ``[solver]
# cohesion_2d`` sets it.
COHESION_2D = 1e-3

# below this margin (deg) between wall friction and phi the 2D model warns
FRICTION_MARGIN = 4.0
# contact sets whose reduction and factorisation a model keeps (WedgeFE._linear)
LINEAR_CACHE = 4


def check_case(case: Case) -> list[str]:
    """Warnings for a case the 2D model will run; CaseError for one it refuses.

    With fully mobilised wall friction (``wall_law = "full"``) a wall rougher
    than the material is a failure plane and no static solution exists; close
    to phi one may not exist either.
    """
    if case.linear_solver == "pardiso" and not pardiso_available():
        raise CaseError(f"{case.source}: {PARDISO_MISSING}")
    if case.wall_law != "full":
        return []
    if case.wall_friction >= case.phi:
        raise CaseError(
            f"{case.source}: [hopper] wall_friction = {case.wall_friction:g} deg is not < "
            f"[material] phi = {case.phi:g} deg: with fully mobilised wall friction the "
            "wall is a failure plane and the 2D model has no static solution (use "
            "[model] wall_law = \"regularised\")")
    if case.wall_friction > case.phi - FRICTION_MARGIN:
        return [(f"wall_friction = {case.wall_friction:g} deg is within "
                 f"{FRICTION_MARGIN:g} deg of phi = {case.phi:g} deg: a static solution with "
                 "fully mobilised friction may not exist")]
    return []


class WedgeFE(WedgeRegularised, WedgeWalls, WedgeBranch, WedgeStates, PlaneStrainFE):
    """The 2D model for one Case; answers the Newton driver like the 1D model.

    ``h`` and ``half`` make the generated mesh (no ``[model] mesh``); ``mesh``, a
    MeshTri in z1 units, replaces the case's. ``refine`` splits every triangle of
    the mesh into four that many times (the wall, axis, outlet and surface keep
    their names): half the element size, the same grading (``--check-mesh``).
    """

    def __init__(self, case: Case, h: float | None = None, half: bool = True,
                 refine: int = 0, mesh=None):
        self.case = case
        given = case.apex_stiffness is not None
        self.cohesion_scales = case.c_bar == 0
        self.cohesion = case.c_bar if case.c_bar > 0 else (
            COHESION_2D if case.cohesion_2d is None else case.cohesion_2d)
        self.viscosity = VISCOSITY_2D if case.viscosity_2d is None else case.viscosity_2d
        # a given apex stiffness holds throughout; else APEX_STIFFNESS_2D while
        # filling and APEX_STIFFNESS_2D_DISCHARGE after
        self.apex_filling = case.apex_stiffness if given else APEX_STIFFNESS_2D
        material = MohrCoulomb(E=1.0, nu=case.nu, phi=case.phi, psi=case.psi, c=self.cohesion,
                               apex_stiffness=case.apex_stiffness if given
                               else APEX_STIFFNESS_2D_DISCHARGE)
        mesh = load_mesh(case, h, half) if mesh is None else mesh
        self._unrefined_mesh, self.refinements = mesh, refine
        for _ in range(refine):
            mesh = mesh.refined()
        super().__init__(mesh, material, case.plasticity)
        # the mesh is in z1 units, and so is the case's length
        self.cosserat_length = case.cosserat_length_2d
        if self.cosserat_length > 0:
            self.add_micro_rotations(self.cosserat_length)
        self.tan_w = math.tan(math.radians(case.theta_w))
        self.tan_mu = case.tan_mu
        # gravity alone, no real cohesion, the full wall law: the first filling
        # increment scales with the load (material_at), see increments._self_similar
        self.self_similar_start = self.cohesion_scales and case.wall_law == "full"
        self._constraints()
        self._wall_mass()
        self._rows, self._blocks = self._fold_indices()
        # (Reduction, linear solver) per contact set, shared by the copies, and
        # the counts of the solvers evicted from it
        self._linear_cache = {}
        self._linear_evicted = {"analyses": 0, "fallbacks": 0}

    # -- set-up --------------------------------------------------------------
    def _constraints(self):
        """Prescribed dofs (outlet, axis, corner), wall rotations, reduced maps T and P."""
        b, m = self.basis, self.mesh
        N = b.N
        locs = b.doflocs
        node = {}
        for name in m.boundaries:
            d = b.get_dofs(name)
            xs = np.concatenate([d.nodal["u^1"], d.facet["u^1"]])
            zs = np.concatenate([d.nodal["u^2"], d.facet["u^2"]])
            for ix, iz in zip(xs, zs):
                node.setdefault((int(ix), int(iz)), set()).add(name)
        presc, coef = [], []
        cols_T = []   # (dof indices, tangent) of each wall node's reduced unknown
        wall_nodes = []
        constrained = set()
        for (ix, iz), names in node.items():
            x = locs[0, ix]
            side = 1.0 if x >= 0 else -1.0
            n_out = np.array([side, -self.tan_w]) / math.hypot(1.0, self.tan_w)
            t = np.array([side * self.tan_w, 1.0]) / math.hypot(1.0, self.tan_w)
            if "outlet" in names and "wall" in names:
                presc += [ix, iz]
                coef += [-side * self.tan_w, -1.0]     # slides down along the wall
                constrained.update((ix, iz))
            elif "outlet" in names:
                presc.append(iz)
                coef.append(-1.0)
                constrained.add(iz)
                if "axis" in names or self.case.outlet == "fixed":
                    presc.append(ix)
                    coef.append(0.0)
                    constrained.add(ix)
            elif "wall" in names:
                cols_T.append(([ix, iz], t))
                wall_nodes.append((ix, iz, n_out))
                constrained.update((ix, iz))
            elif "axis" in names:
                presc.append(ix)
                coef.append(0.0)
                constrained.add(ix)
        free = np.setdiff1d(np.arange(N), np.fromiter(constrained, int))
        self.prescribed_dofs = np.array(presc, dtype=int)
        self.coef = np.array(coef)
        self.free = free
        self.wall_nodes = np.array([(i, j) for i, j, _ in wall_nodes], dtype=int)
        self.wall_normals = np.array([n for _, _, n in wall_nodes])
        nred = free.size + len(cols_T)
        r_T = list(free)
        c_T = list(range(free.size))
        v_T = [1.0] * free.size
        for k, (ids, t) in enumerate(cols_T):
            r_T += ids
            c_T += [free.size + k] * 2
            v_T += list(t)
        self._T_bilateral = sp.csr_matrix((v_T, (r_T, c_T)), shape=(N, nred))
        # the equations: the free dofs' rows, and each wall node's balance along its
        # tangent (friction is folded into R by evaluate), so P = T^T
        self.T = self._T_bilateral
        self.P = self.T.T.tocsr()
        # wall tangents and outward normals as (N, n_wall) columns
        nw = len(wall_nodes)
        rows = np.ravel([[i, j] for i, j, _ in wall_nodes]) if nw else np.zeros(0, int)
        cols = np.repeat(np.arange(nw), 2)
        t_vals = np.ravel([t for (_, t) in cols_T]) if nw else np.zeros(0)
        n_vals = np.ravel([n for _, _, n in wall_nodes]) if nw else np.zeros(0)
        self.Tw = sp.csr_matrix((t_vals, (rows, cols)), shape=(N, nw))
        self.Nw = sp.csr_matrix((n_vals, (rows, cols)), shape=(N, nw)).tocsc()
        # unilateral contact: wall nodes released from the wall (none to start with)
        self.released = np.zeros(nw, dtype=bool)
        if self.rotation_basis is not None:
            self._rotation_constraints()

    def _rotation_constraints(self):
        """The micro-rotation dofs in the maps: free, but 0 on the symmetry axis (a
        rotation is odd about it); the wall maps get zero rows for them."""
        wb, n_u = self.rotation_basis, self.basis.N
        n_w, n = wb.N, self.ndofs
        axis = (np.unique(wb.get_dofs("axis").flatten()) if "axis" in self.mesh.boundaries
                else np.zeros(0, dtype=int))
        free = np.setdiff1d(np.arange(n_w), axis)

        def rows(M):
            M = sp.csr_matrix(M)
            return sp.vstack([M, sp.csr_matrix((n_w, M.shape[1]))]).tocsr()

        E = sp.csr_matrix((np.ones(free.size), (n_u + free, np.arange(free.size))),
                          shape=(n, free.size))
        # omega's columns of T (the contact's released normals come after them)
        start = self._T_bilateral.shape[1]
        self._omega_columns = np.arange(start, start + free.size)
        self._T_bilateral = sp.hstack([rows(self._T_bilateral), E]).tocsr()
        self.T = self._T_bilateral
        self.P = self.T.T.tocsr()
        self.Tw = rows(self.Tw)
        self.Nw = rows(self.Nw).tocsc()
        self.prescribed_dofs = np.concatenate([self.prescribed_dofs, n_u + axis])
        self.coef = np.concatenate([self.coef, np.zeros(axis.size)])
        self.free = np.concatenate([self.free, n_u + free])

    def _wall_mass(self):
        """Boundary mass of the wall, to turn nodal normal reactions into pressure."""
        self._wall_scalar, lumped, self.wall_xz = lumped_boundary_mass(
            self.mesh, self.mesh.boundaries["wall"])
        # vector dof pairs of the same wall points, in the same order
        vec = {tuple(np.round(self.basis.doflocs[:, ix], 12)): (ix, iz)
               for ix, iz in self.wall_nodes}
        pairs = []
        for p in self.wall_xz.T:
            key = tuple(np.round(p, 12))
            pairs.append(vec.get(key, (-1, -1)))
        self._wall_pairs = np.array(pairs)
        # for wall_pressure: the pairs with a vector wall node (the corner has none),
        # their outward normals and the factorised wall mass on them
        normal = {(i, j): n for (i, j), n in zip(map(tuple, self.wall_nodes),
                                                 self.wall_normals)}
        self._keep = np.flatnonzero(self._wall_pairs[:, 0] >= 0)
        kept = self._wall_pairs[self._keep]
        self._keep_normals = np.array([normal[(i, j)] for i, j in kept]).reshape(-1, 2)
        self._wall_lumped = lumped[self._keep]

    # -- the driver's questions ---------------------------------------------
    def prescribed(self, u1):
        return u1 * self.coef

    def commit(self, trial, u1):
        """The converged material state, with u1 as the pseudo-time of the
        viscous regularisation (``material_for`` reads it)."""
        return {"eps_p": trial["eps_p"], "region": trial["region"], "u1": u1,
                **couple_state(trial)}

    def rescaled_state(self, state, factor):
        """The committed state of this self-similar problem at ``factor`` times the
        load: the plastic strains scale with the load, the regions stay (used by the
        driver's rescaled filling, :func:`fem_hopper.walks.rescaled_increment`)."""
        scaled = {"eps_p": factor * state["eps_p"], "region": state["region"],
                  "u1": state["u1"]}
        scaled.update({k: factor * v for k, v in couple_state(state).items()})
        return scaled

    def couple_active(self, state):
        """The micro-rotations act from the end of filling (the state that holds
        their reference, set at load 1), so filling is the classical continuum's,
        untouched; they measure from the end of filling."""
        return "couple_ref" in state

    def refined(self):
        """A new model of the same case on this model's mesh refined once more."""
        return WedgeFE(self.case, mesh=self._unrefined_mesh, refine=self.refinements + 1)

    def summary_fields(self):
        """Model settings for summary.json: the mesh, the regularising cohesion, the
        regularisations (:meth:`regularisation_summary`) and the linear solver."""
        return {"mesh": {"source": self.case.mesh or "generated",
                         "refinements": self.refinements,
                         "triangles": int(self.mesh.t.shape[1]),
                         "vertices": int(self.mesh.p.shape[1])},
                "cohesion_bar_used": self.cohesion,
                "regularisation": self.regularisation_summary(),
                "linear_solver": self.linear_solver_summary()}

    def evaluate(self, u, state, load):
        """R and K with the wall friction folded into the wall nodes' tangential rows.

        The wall's tangential nodal force on the material is tan(mu) g times its
        compressive normal one, -R . n: adding tan(mu) g (R . n) t to R makes the
        tangential equation t . R = 0, and leaves R . n (the pressure) unchanged.
        """
        R, K, trial = super().evaluate(u, state, load)
        g, dg = self.friction(self.Tw.T @ u)
        rn = self.Nw.T @ R
        R = R + self.Tw @ (self.tan_mu * g * rn)
        K = self._fold(K, g, rn, None if self.case.wall_law == "full" else dg)
        return R, K, trial

    def equations(self, R):
        """The residual's components that must vanish: the reduced equations of the
        last evaluation's system (the displacements' alone while the micro-rotations
        are held, as in the classical model)."""
        return (self._linear()[3] if self.rotations_held else self.P) @ R

    def _linear(self):
        """(Reduction, solver, T, P) of this contact set, built once and kept; while
        the micro-rotations are held, of the displacements' unknowns alone.

        The cache is shared by the model's copies (start variants, contact
        sets); a node that flips back finds its set's analysis again. Bounded
        because one entry holds a factorisation (hundreds of MB at 30k triangles).
        """
        held = self.rotations_held
        key = (self.released.tobytes(), held)
        cache = self._linear_cache
        if key not in cache:
            if len(cache) >= LINEAR_CACHE:
                old = cache.pop(next(iter(cache)))[1]
                for k in self._linear_evicted:
                    self._linear_evicted[k] += getattr(old, k, 0)
            T, P = self.T, self.P
            if held:
                # the displacements' unknowns alone, in the classical model's order:
                # the classical reduced tangent and solves to the last bit, so that
                # filling is the classical one (a non-associated increment can have
                # more than one answer, which round-off can choose between), and a
                # system without omega's unknowns (half as many again) to factorise
                keep = np.setdiff1d(np.arange(T.shape[1]), self._omega_columns)
                T = T[:, keep].tocsr()
                P = T.T.tocsr()
            cache[key] = (Reduction(P, T, self._csr),
                          linear_solver(self.case.linear_solver, T.shape[1],
                                        self.case.solver_threads), T, P)
        return cache[key]

    def reduced(self, K):
        """P K T: the tangent on the free and wall-tangential unknowns (CSC)."""
        return self._linear()[0](K)

    def correction(self, K, R, dwb):
        dw = np.zeros_like(R)
        dw[self.prescribed_dofs] = dwb
        if np.any(dwb):
            R = R + K[:, self.prescribed_dofs] @ dwb
        reduction, solver, T, P = self._linear()
        dw += T @ solver.solve(reduction(K), -(P @ R))
        return dw

    def linear_solver_summary(self):
        """For summary.json: the linear solver asked for and used, and for Pardiso
        its analyses and the solves handed to SuperLU after its residual check."""
        kept = [s for _, s, _, _ in self._linear_cache.values()]
        if not kept:   # nothing solved yet: build this contact set's
            kept = [self._linear()[1]]
        out = {"asked": self.case.linear_solver, "used": kept[-1].name}
        if kept[-1].name == "pardiso":
            out.update(threads=self.case.solver_threads,
                       analyses=self._linear_evicted["analyses"] + sum(s.analyses for s in kept),
                       superlu_fallbacks=self._linear_evicted["fallbacks"]
                       + sum(s.fallbacks for s in kept))
        return out
