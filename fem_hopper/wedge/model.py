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

import copy
import math
from dataclasses import replace

import numpy as np
import scipy.sparse as sp
from skfem import Basis, BilinearForm, ElementTriP2, FacetBasis

from ..case import Case
from ..errors import CaseError
from ..material.mohr_coulomb import MohrCoulomb
from .assembly import PlaneStrainFE
from .branch import WedgeBranch
from .linear import PARDISO_MISSING, Reduction, linear_solver, pardiso_available
from .mesh import load_mesh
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

# Duvaut-Lions relaxation length (u1_bar) of discharge when the case does not set
# [solver] viscosity_2d. Rate independent, a cohesionless discharge with psi = 0 has
# no unique incremental solution once a mechanism forms (Newton chatters at
# relative residuals of 1e-8 and the increment is cut back to nothing): 21 of the 48
# default-mesh rows of verification/grid_2d.py stopped, between u1_bar 3.75 and 57.6.
# With 0.004 every row of the grid that finishes filling discharges to the end.
# Filling has no outlet motion and stays rate independent; viscosity_2d = 0
# restores the rate-independent discharge.
VISCOSITY_2D = 4e-3
# Halving it, on the same grid (``--half``): the largest change of a wall segment
# force over the run's peak wall force, and how many of the rows with a half run
# stay within the 1 % criterion (verification/grid_2d.csv, column
# half_segment_over_peak_wall_force; tests/test_grid_2d.py keeps both equal to it)
MEASURED_HALF_VISCOSITY_EFFECT = 0.03607
MEASURED_ROWS_WITHIN_CRITERION = (41, 55)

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


class WedgeFE(WedgeWalls, WedgeBranch, WedgeStates, PlaneStrainFE):
    """The 2D model for one Case; answers the Newton driver like the 1D model."""

    def __init__(self, case: Case, h: float | None = None, half: bool = True):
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
        super().__init__(load_mesh(case, h, half), material, case.plasticity)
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

    def _wall_mass(self):
        """Boundary mass of the wall, to turn nodal normal reactions into pressure."""
        fb = FacetBasis(self.mesh, ElementTriP2(), facets=self.mesh.boundaries["wall"])

        @BilinearForm
        def mass(u, v, _):
            return u * v

        M = mass.assemble(fb).tocsr()
        dofs = fb.get_dofs(self.mesh.boundaries["wall"]).flatten()
        self._wall_scalar = np.unique(dofs)
        self._wall_M = M[self._wall_scalar][:, self._wall_scalar].tocsc()
        scalar_locs = Basis(self.mesh, ElementTriP2()).doflocs
        self.wall_xz = scalar_locs[:, self._wall_scalar]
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
        # row sums of the P2 wall mass: (1/6, 4/6, 1/6) of each edge's length, Simpson's
        # weights, all positive
        self._wall_lumped = np.asarray(self._wall_M.sum(axis=1)).ravel()[self._keep]

    # -- the driver's questions ---------------------------------------------
    @property
    def ndofs(self):
        return self.basis.N

    def prescribed(self, u1):
        return u1 * self.coef

    # the detour into the first increment starts from associated flow with this
    # factor on the regularising cohesion: what let the first filling increment
    # on 8k triangles converge (10 iterations; without it that stage already
    # failed)
    START_COHESION = 10.0

    @property
    def start_paths(self):
        """The detour into the first increment: ((path, first step), ...), for the driver.

        With non-associated flow (psi < phi) plain Newton wanders on fine meshes
        in the first increment, while with associated flow it converges. So the
        driver solves the first increment, from the virgin state, along these
        paths of model copies, each ``path(s)`` walked from s = 1 to s = 0 (each
        from the last answer, :func:`fem_hopper.increments._start_detour`):
        associated flow with START_COHESION times the regularising cohesion, then
        with the model's, in one step; then psi from phi down to the model's, in
        steps of half the way that the driver halves where one fails. The last
        answer is the predictor of the real (psi) solve, which alone defines the
        new state. Empty when elastic or already associated. (Using the detour on
        every retried increment as well was tried: it made a mu = phi run with
        the regularised wall law fail.)
        """
        mat = self.material
        if not self.case.plasticity or mat.psi >= mat.phi:
            return ()

        def associated(s):
            return self._variant(mat.phi, 1.0 + s * (self.START_COHESION - 1.0))

        def dilatant(s):
            return self if s == 0.0 else self._variant(mat.psi + s * (mat.phi - mat.psi))

        return ((associated, 1.0), (dilatant, 0.5))

    def _variant(self, psi, c_factor=1.0):
        """A shallow copy with another psi and a factor on the regularising cohesion
        (the mesh, maps and factorisations are shared, read only)."""
        other = copy.copy(self)
        other.material = replace(self.material, psi=psi)
        other.cohesion = self.cohesion * c_factor
        return other

    def commit(self, trial, u1):
        """The converged material state, with u1 as the pseudo-time of the
        viscous regularisation (``material_for`` reads it)."""
        return {"eps_p": trial["eps_p"], "region": trial["region"], "u1": u1}

    def summary_fields(self):
        """Model settings for summary.json: the regularisations it used.

        ``regularisation`` states the discharge viscosity, where it came from and
        its measured effect: this run's own when ``fem-hopper run
        --check-regularisation`` measured it (the caller adds it), else the
        largest found on the shipped grid, named as such.
        """
        given = self.case.viscosity_2d is not None
        reg = {"viscosity_2d": self.viscosity,
               "viscosity_2d_source": "case [solver]" if given else "model default",
               "rate_independent": self.viscosity == 0 or not self.case.plasticity,
               "applies_to": "discharge only (filling has no outlet motion)"}
        if self.viscosity > 0 and self.case.plasticity:
            within, rows = MEASURED_ROWS_WITHIN_CRITERION
            reg["half_value_effect_on_grid"] = {
                "segment_change_over_peak_wall_force": MEASURED_HALF_VISCOSITY_EFFECT,
                "criterion": 0.01,
                "rows_within_criterion": f"{within} of {rows}",
                "measured_by": "verification/grid_2d.py --half (verification/grid_2d.csv)",
                "note": "the grid's largest, not this run's: fem-hopper run "
                        "--check-regularisation measures this run's"}
        return {"cohesion_bar_used": self.cohesion, "regularisation": reg,
                "linear_solver": self.linear_solver_summary()}

    def failure_hint(self):
        """Advice appended to a failed run's message, or ""."""
        c = self.case
        if c.psi == 0 and c.plasticity and self.viscosity == 0:
            # measured: the default viscosity completes the grid's rows that stop
            return (" (2D with psi = 0 and viscosity_2d = 0 has no unique discharge "
                    f"increment once a mechanism forms; the default {VISCOSITY_2D:g} "
                    "lets it run: README, \"2D on fine meshes with psi = 0\")")
        return ""

    def material_at(self, load):
        """The regularising cohesion grows with the gravity factor (c = load c_2d).

        A cohesionless Mohr-Coulomb body under gravity alone is self-similar: the
        state at load l is l times the state at load 1, so the filling increments
        after the first are exact rescalings and the secant predictor lands on
        them. A constant regularising cohesion broke that at small loads (at
        load 0.07 it is 1.4 % of gamma l z1) and filling on 8k triangles failed
        there; scaled with the load it keeps the self-similarity, and at the end of
        filling (load 1, all of discharge) it is the reported cohesion_bar_used.
        A real cohesion ([material] c > 0) is not scaled.

        The apex tangent is APEX_STIFFNESS_2D of the elastic one while the gravity
        ramps (load < 1), where whole free-surface patches sit at the apex and a
        consistent (near-zero) apex tangent leaves Newton near-singular, and
        APEX_STIFFNESS_2D_DISCHARGE from the end of filling on: there only a few
        points are at the apex, and the inconsistent 1e-2 tangent slowed Newton's
        tail to a linear rate of about 0.4 and stalled discharge increments at
        relative residuals of 1e-8. A given [solver] apex_stiffness holds
        throughout. The tangent does not change converged states.
        """
        changes = {}
        if self.cohesion_scales:
            changes["c"] = load * self.cohesion
        if load < 1.0:
            changes["apex_stiffness"] = self.apex_filling
        return replace(self.material, **changes) if changes else self.material

    def material_for(self, u, state, load):
        """material_at(load), with the Duvaut-Lions ratio of the increment.

        With the viscosity eta > 0 (``[solver] viscosity_2d``, default
        VISCOSITY_2D) the outlet displacement is the
        pseudo-time: q = eta/(u1 - u1_old), u1 read from u's outlet dofs and
        u1_old from the converged state (``state["u1"]``, set by the driver).
        Filling (no outlet motion) stays rate independent. Why: with psi = 0 on
        fine meshes the rate-independent discharge has no unique incremental
        solution and Newton chatters (README); the viscosity restores a
        well-posed increment, and its stresses tend to the rate-independent ones
        as eta -> 0 (measured in the README).
        """
        mat = self.material_at(load)
        eta = self.viscosity
        if eta <= 0 or not self.case.plasticity:
            return mat
        du = self.outlet_u1(u) - state.get("u1", 0.0)
        return replace(mat, viscous_ratio=eta / du) if du > 0 else mat

    def outlet_u1(self, u):
        """u1 of a displacement field, from its prescribed outlet dofs."""
        c = self.coef
        return float(c @ u[self.prescribed_dofs] / (c @ c))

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
        return self.P @ R

    def _linear(self):
        """(Reduction, solver) of this contact set, built once and kept.

        The cache is shared by the model's copies (start variants, contact
        sets); a node that flips back finds its set's analysis again. Bounded
        because one entry holds a factorisation (hundreds of MB at 30k triangles).
        """
        key = self.released.tobytes()
        cache = self._linear_cache
        if key not in cache:
            if len(cache) >= LINEAR_CACHE:
                old = cache.pop(next(iter(cache)))[1]
                for k in self._linear_evicted:
                    self._linear_evicted[k] += getattr(old, k, 0)
            cache[key] = (Reduction(self.P, self.T, self._csr),
                          linear_solver(self.case.linear_solver, self.T.shape[1],
                                        self.case.solver_threads))
        return cache[key]

    def reduced(self, K):
        """P K T: the tangent on the free and wall-tangential unknowns (CSC)."""
        return self._linear()[0](K)

    def correction(self, K, R, dwb):
        dw = np.zeros_like(R)
        dw[self.prescribed_dofs] = dwb
        if np.any(dwb):
            R = R + K[:, self.prescribed_dofs] @ dwb
        reduction, solver = self._linear()
        dw += self.T @ solver.solve(reduction(K), -(self.P @ R))
        return dw

    def linear_solver_summary(self):
        """For summary.json: the linear solver asked for and used, and for Pardiso
        its analyses and the solves handed to SuperLU after its residual check."""
        kept = [s for _, s in self._linear_cache.values()]
        if not kept:   # nothing solved yet: build this contact set's
            kept = [self._linear()[1]]
        out = {"asked": self.case.linear_solver, "used": kept[-1].name}
        if kept[-1].name == "pardiso":
            out.update(threads=self.case.solver_threads,
                       analyses=self._linear_evicted["analyses"] + sum(s.analyses for s in kept),
                       superlu_fallbacks=self._linear_evicted["fallbacks"]
                       + sum(s.fallbacks for s in kept))
        return out
