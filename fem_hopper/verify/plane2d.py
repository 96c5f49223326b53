"""Check 7: the 2D plane-strain assembly against closed forms.

* Patch test: a linear displacement on the boundary of a distorted square mesh
  is reproduced exactly inside, with a homogeneous stress.
* Manufactured solution: u_x = sin(pi x) sin(pi z), u_z = 0 on the unit square
  with the body force that balances it; P2 errors in L2 (u) and of the stress,
  with observed orders on three meshes (theory: 3 and 2).
* Homogeneous plane-strain compression through the 2D assembly and the tensor
  return map: lateral pressure P0 held by tractions, the top pushed down; the
  vertical stress reaches the Mohr-Coulomb limit k P0 + 2 c sqrt(k) at every
  quadrature point, and the platen reaction equals it.
"""

from __future__ import annotations

import math

import numpy as np
from skfem import ElementTriP2, ElementVector, FacetBasis, LinearForm, MeshTri

from ..case import case_from_dict
from ..material.mohr_coulomb import MohrCoulomb
from ..run import model_for, run
from ..solver.newton import Newton, sparse_correction
from ..solver.protocol import Evaluation
from ..wedge.assembly import XX, ZZ, PlaneStrainFE
from .common import observed_order
from .rows import Recorder

ELASTIC = MohrCoulomb(1.0, 0.3, 30.0, 0.0, 0.0)
# the footings are driven in fixed steps with no cut-back, into their limit load
# where the tangent is nearly singular: Newton with six line-search tries and no
# stall test (the driver's impatient Newton stops the phi = 30 footing at its third
# step, on a plateau of residual 0.1 that the longer search leaves)
PATIENT = {"line_search": 6, "stall": False}


def square(n, distort=0.0):
    """Unit-square triangles, n x n cells, interior vertices moved by ``distort`` h."""
    m = MeshTri.init_tensor(np.linspace(0, 1, n + 1), np.linspace(0, 1, n + 1))
    if distort:
        p = m.p.copy()
        inner = (p[0] > 1e-12) & (p[0] < 1 - 1e-12) & (p[1] > 1e-12) & (p[1] < 1 - 1e-12)
        rng = np.random.default_rng(0)
        p[:, inner] += distort / n * rng.uniform(-1, 1, size=(2, inner.sum()))
        m = MeshTri(p, m.t)
    return m


def component_dofs(fe, comp, where):
    """Dofs of displacement component ``comp`` (0: u_x, 1: u_z) at points where
    ``where(x, z)`` holds (vector dofs interleave u_x, u_z per point)."""
    d = np.arange(comp, fe.ndofs, 2)
    x, z = fe.basis.doflocs[:, d]
    return d[where(x, z)]


class _Dirichlet:
    """A PlaneStrainFE with some dofs prescribed (u1 times coef) and a fixed load."""

    def __init__(self, fe, dofs, coef, load_vector, offset=0.0):
        self.fe, self.prescribed_dofs = fe, np.asarray(dofs)
        self.coef = np.asarray(coef, float)
        self.offset = offset    # the prescribed values at u1 = 0 (a converged start)
        self.free = np.setdiff1d(np.arange(fe.ndofs), self.prescribed_dofs)
        self.weight = load_vector
        self.ndofs = fe.ndofs

    def evaluate(self, u, state, load):
        R, K, trial = self.fe.evaluate(u, state, 0.0)
        R = R - load * self.weight
        return Evaluation(R, K, trial, R[self.free])

    def correction(self, ev, dwb):
        return sparse_correction(ev.tangent, ev.residual, self.free, self.prescribed_dofs, dwb)

    def prescribed(self, u1):
        return self.offset + u1 * self.coef


def _solved(result):
    """(u, trial) of a converged solve; a check whose reference solve fails stops."""
    if not result.converged:
        raise RuntimeError(f"the check's Newton solve failed: {result.reason}")
    return result.w, result.trial


def patch_test():
    fe = PlaneStrainFE(square(4, distort=0.3), ELASTIC, plasticity=False)
    A = np.array([[1.0e-3, 2.0e-4], [-3.0e-4, 5.0e-4]])
    x = fe.basis.doflocs
    # vector dofs interleave (u_x, u_z); doflocs gives each dof's point
    exact = np.where(np.arange(fe.ndofs) % 2 == 0, (A @ x)[0], (A @ x)[1])
    bnd = fe.basis.get_dofs().flatten()
    model = _Dirichlet(fe, bnd, exact[bnd], np.zeros(fe.ndofs))
    u, trial = _solved(Newton(model, 1e-12, 5).solve(np.zeros(fe.ndofs), fe.initial_state(),
                                                     0.0, 1.0))
    sig = trial["sigma"]
    return float(np.abs(u - exact).max() / np.abs(exact).max()), \
        float(np.abs(sig - sig.mean(axis=0)).max() / np.abs(sig).max())


def manufactured(n):
    """Max-free L2 errors of u and of the stress for the manufactured solution."""
    fe = PlaneStrainFE(square(n), ELASTIC, plasticity=False)
    a, lam, G = math.pi, ELASTIC.lam, ELASTIC.G

    def u_exact(x, z):
        return np.sin(a * x) * np.sin(a * z), 0.0 * x

    def body(x, z):
        return (a * a * (lam + 3 * G) * np.sin(a * x) * np.sin(a * z),
                -a * a * (lam + G) * np.cos(a * x) * np.cos(a * z))

    f = fe.body_force(body)
    bnd = fe.basis.get_dofs().flatten()
    model = _Dirichlet(fe, bnd, np.zeros(bnd.size), f)
    u, trial = _solved(Newton(model, 1e-12, 5).solve(np.zeros(fe.ndofs), fe.initial_state(),
                                                     1.0, 0.0))
    xq, zq = fe.xq
    uq = np.einsum("ceqi,ei->ceq", fe._V, u[fe.dofs])
    ux, uz = u_exact(xq, zq)
    err_u = np.sqrt(np.sum(((uq[0] - ux) ** 2 + (uq[1] - uz) ** 2) * fe.dx))
    norm_u = np.sqrt(np.sum((ux ** 2 + uz ** 2) * fe.dx))
    # exact stresses, compression positive (eps = -sym grad u)
    exx = -a * np.cos(a * xq) * np.sin(a * zq)
    gxz = -a * np.sin(a * xq) * np.cos(a * zq)
    sxx, szz, sxz = (lam + 2 * G) * exx, lam * exx, G * gxz
    sig = trial["sigma"].reshape(xq.shape + (3, 3))
    d = (sig[..., XX, XX] - sxx) ** 2 + (sig[..., ZZ, ZZ] - szz) ** 2 + \
        2 * (sig[..., XX, ZZ] - sxz) ** 2
    err_s = np.sqrt(np.sum(d * fe.dx))
    norm_s = np.sqrt(np.sum((sxx ** 2 + szz ** 2 + 2 * sxz ** 2) * fe.dx))
    return err_u / norm_u, err_s / norm_s


def compression(mat, p0=1.0, n=3):
    """Plane-strain compression of the unit square to the limit; (sigma_zz, reaction)."""
    fe = PlaneStrainFE(square(n, distort=0.2), mat, plasticity=True)
    m = fe.mesh
    vb = FacetBasis(m, ElementVector(ElementTriP2()),
                    facets=m.facets_satisfying(lambda x: np.isclose(x[0], 0) | np.isclose(x[0], 1)))

    @LinearForm
    def lateral(v, w):
        # pressure p0 pushing inward on x = 0 and x = 1 (traction -p0 n)
        return -p0 * (v[0] * w.n[0] + v[1] * w.n[1])

    f = lateral.assemble(vb)
    top = component_dofs(fe, 1, lambda x, z: np.isclose(z, 1))
    bot = component_dofs(fe, 1, lambda x, z: np.isclose(z, 0))
    # u_x of the (0, 0) vertex: no rigid translation
    corner = component_dofs(fe, 0, lambda x, z: np.isclose(x, 0) & np.isclose(z, 0))
    dofs = np.concatenate([top, bot, corner])
    coef = np.concatenate([-np.ones(top.size), np.zeros(bot.size + corner.size)])
    model = _Dirichlet(fe, dofs, coef, f)
    newton = Newton(model, 1e-12, 30)
    u, state = np.zeros(fe.ndofs), fe.initial_state()
    e_iso = p0 / (3 * mat.lam + 2 * mat.G)
    # first the isotropic state (lateral pressure and the matching platen strain),
    # then the platen pushed well past yield
    for u1 in np.r_[e_iso, np.linspace(e_iso, e_iso + 10 * p0 / mat.E, 21)[1:]]:
        u, trial = _solved(newton.solve(u, state, 1.0, u1))
        state = fe.commit(trial, u1)
    R = model.evaluate(u, state, 1.0).residual
    return trial["sigma"], float(-R[top].sum())


def check_plane2d(thresholds, quick=False, figure=None):
    rec = Recorder("7 2D plane-strain assembly and wedge model", thresholds)
    eu, es = patch_test()
    rec.add("patch test, distorted mesh", "max error of u (linear field)", eu, 0.0,
            "plane2d.patch", error=eu)
    rec.add("patch test, distorted mesh", "stress spread (homogeneous field)", es, 0.0,
            "plane2d.patch", error=es)
    ns = (4, 8, 16)
    errs = [manufactured(n) for n in ns]
    hs = [1.0 / n for n in ns]
    for k, (name, key, order) in enumerate((("u, L2", "u", 3), ("stress, L2", "stress", 2))):
        e = [x[k] for x in errs]
        rec.add("manufactured solution", f"{name} relative error, h = 1/{ns[-1]}", e[-1], 0.0,
                f"plane2d.mms_{key}_error", error=e[-1])
        rec.add("manufactured solution", f"{name} observed order (P2 theory {order})",
                observed_order(hs, e), float(order), f"plane2d.mms_{key}_order")
    for label, mat in (("cohesionless", MohrCoulomb(1000.0, 0.3, 30.0, 0.0, 0.0)),
                       ("c = 0.2", MohrCoulomb(1000.0, 0.3, 30.0, 0.0, 0.2))):
        sig, reaction = compression(mat)
        limit = mat.k * 1.0 + 2 * mat.c * math.sqrt(mat.k)
        dev = float(np.abs(sig[:, ZZ, ZZ] - limit).max())
        rec.add(f"plane-strain compression, {label}", "max |sigma_zz - (k P0 + 2c sqrt k)| "
                "over the quadrature points", dev, 0.0, "plane2d.limit", error=dev / limit)
        rec.add(f"plane-strain compression, {label}", "platen reaction / width", reaction,
                limit, "plane2d.limit")
    _frictional_footing(rec, quick)
    if quick:
        rec.notes.append("quick mode: the Prandtl footing, the frictional footing on the "
                         "finer mesh and the wedge mesh-convergence study run in the full "
                         "suite only")
        return rec
    curves = {}
    for n in ((16, 11), (32, 22)):
        q = prandtl(*n)
        curves[n] = q
        rec.add(f"Prandtl strip footing, {n[0]} x {n[1]} cells",
                "limit pressure q/c (exact 2 + pi)", q[-1][1], 2 + math.pi,
                "plane2d.prandtl_coarse" if n[0] == 16 else "plane2d.prandtl")
    if figure is not None:
        figure("prandtl", curves)
        rec.figures.append("prandtl.png")
    for label, (e0, e1, p) in wedge_convergence().items():
        rec.add("wedge wall pressure, h = 0.4, 0.2 against 0.1", f"sigma_n difference, "
                f"h = 0.2, {label} (z_bar in [1.2, 4.8])", e1, 0.0, "plane2d.wedge_error",
                error=e1)
        rec.add("wedge wall pressure, h = 0.4, 0.2 against 0.1", f"sigma_n observed order, "
                f"{label}", p, 0.0, "plane2d.wedge_order")
    return rec


def _frictional_footing(rec, quick):
    """Rows of the Prandtl-Reissner footing (phi = 30, associated), and psi = 0 beside it."""
    errors = []
    for n in ((16, 11),) if quick else ((16, 11), (32, 22)):
        out, ref = prandtl_reissner(*n)
        q = out[-1][1] if len(out) == 12 else math.nan   # nan: it stopped early
        errors.append(abs(q / ref - 1))
        rec.add(f"Prandtl-Reissner footing, phi = 30, {n[0]} x {n[1]} cells",
                "limit pressure q/q0 (exact Nq + Nc c = 18.431)", q, ref,
                "plane2d.reissner_coarse" if n[0] == 16 else "plane2d.reissner")
    if len(errors) == 2:
        rec.add("Prandtl-Reissner footing, phi = 30", "error ratio 16 x 11 / 32 x 22 "
                "(converging from above)", errors[0] / errors[1], 1.0,
                "plane2d.reissner_refinement")
    out, _ = prandtl_reissner(16, 11, psi=0.0)
    rec.notes.append("Prandtl-Reissner footing with psi = 0 (non-associated), 16 x 11: "
                     + ("plain Newton fails in the first footing increment (d = "
                        f"{0.05 / 12:.2g} b), the non-associated start failure that the wedge "
                        "model's viscosity homotopy works around" if not out else
                        f"q/q0 = {out[-1][1]:.4g} at d = {out[-1][0]:.3g} b"))


def graded(n, a, b, towards, ratio=6.0):
    """n + 1 points on [a, b], cells shrinking geometrically towards ``towards`` (a or b)."""
    r = ratio ** (1.0 / max(n - 1, 1))
    d = r ** np.arange(n)
    t = np.r_[0.0, np.cumsum(d)] / d.sum()
    return a + (b - a) * (1 - t[::-1]) if towards == b else a + (b - a) * t


def footing_mesh(nx=20, nz=14, half_width=1.0, width=5.0, depth=4.0):
    """Half of a strip footing problem, refined towards the footing edge (x = b, z = 0)."""
    n1 = nx // 2
    x = np.unique(np.r_[graded(n1, 0.0, half_width, half_width, 3.0),
                        half_width + graded(nx - n1, 0.0, width - half_width, 0.0, 8.0)])
    z = graded(nz, -depth, 0.0, 0.0, 8.0)
    return MeshTri.init_tensor(x, z)


def prandtl(nx=32, nz=22, target=0.1, steps=20):
    """Pressure-settlement of a smooth rigid strip footing on a weightless phi = 0 soil.

    The exact (Prandtl) limit is (2 + pi) c. phi = 1e-3 deg stands for 0 (the
    return map needs phi > 0) and psi = 0, so the plastic flow is isochoric: the
    locking test of the elements. Half model (x >= 0, footing half-width b = 1,
    domain 5 b wide and 4 b deep), E = 1000 c. Returns [(settlement, q/c)].
    """
    c = 1.0
    mat = MohrCoulomb(1000.0, 0.3, 1e-3, 0.0, c)
    fe = PlaneStrainFE(footing_mesh(nx, nz), mat, plasticity=True)
    width, depth = fe.mesh.p[0].max(), fe.mesh.p[1].min()
    sides = component_dofs(fe, 0, lambda x, z: np.isclose(x, 0) | np.isclose(x, width))
    bottom = np.r_[component_dofs(fe, 0, lambda x, z: np.isclose(z, depth)),
                   component_dofs(fe, 1, lambda x, z: np.isclose(z, depth))]
    foot = component_dofs(fe, 1, lambda x, z: np.isclose(z, 0.0) & (x <= 1.0 + 1e-9))
    dofs = np.unique(np.r_[sides, bottom, foot])
    model = _Dirichlet(fe, dofs, np.where(np.isin(dofs, foot), -1.0, 0.0), np.zeros(fe.ndofs))
    newton = Newton(model, 1e-10, 40, **PATIENT)
    u, state, out = np.zeros(fe.ndofs), fe.initial_state(), []
    for d in np.linspace(0, target, steps + 1)[1:]:
        u, trial = _solved(newton.solve(u, state, 0.0, d))
        state = fe.commit(trial, d)
        R = model.evaluate(u, state, 0.0).residual
        out.append((float(d), float(-R[foot].sum()) / c))   # half footing of b = 1
    return out


def bearing_factor(phi):
    """Prandtl-Reissner Nq = exp(pi tan phi) tan^2(45 + phi/2) (18.40 at phi = 30)."""
    t = math.tan(math.radians(phi))
    return math.exp(math.pi * t) * math.tan(math.radians(45 + phi / 2)) ** 2


def prandtl_reissner(nx=32, nz=22, phi=30.0, psi=None, c=1e-3, target=0.05, steps=12):
    """Pressure-settlement of a smooth rigid strip footing on a weightless
    cohesionless soil under a surcharge q0 = 1 (phi, associated flow by default).

    The exact limit pressure is Nq q0 (Prandtl-Reissner); a regularising cohesion
    ``c`` (in units of q0) adds Nc c exactly, Nc = (Nq - 1) cot phi, and is part of
    the reference (3e-2 of q0 at phi = 30). First the surcharge is ramped over the
    whole surface (an elastic K0 state: nu/(1 - nu) = 0.43 > Ka = 0.33), then the
    footing's nodes are pushed down from there and the rest keeps q0. Half model
    (footing half-width b = 1, domain 8 b wide and 5 b deep, the log-spiral zone
    of phi = 30 inside it), E = 1e4 q0. Returns ([(settlement, q/q0)], reference),
    the list ending where Newton failed, if it did.
    """
    psi = phi if psi is None else psi
    fe = PlaneStrainFE(footing_mesh(nx, nz, 1.0, 8.0, 5.0), MohrCoulomb(1e4, 0.3, phi, psi, c),
                       plasticity=True)
    width, depth = fe.mesh.p[0].max(), fe.mesh.p[1].min()
    top = fe.mesh.facets_satisfying(lambda x: np.isclose(x[1], 0.0))
    fb = FacetBasis(fe.mesh, ElementVector(ElementTriP2()), facets=top, intorder=4)

    @LinearForm
    def surcharge(v, w):
        return -v[1] * (w.x[0] >= w.b)   # q0 = 1 downwards where x >= b

    everywhere = surcharge.assemble(fb, b=-1.0)
    beside = surcharge.assemble(fb, b=1.0 - 1e-12)
    sides = component_dofs(fe, 0, lambda x, z: np.isclose(x, 0) | np.isclose(x, width))
    bottom = np.r_[component_dofs(fe, 0, lambda x, z: np.isclose(z, depth)),
                   component_dofs(fe, 1, lambda x, z: np.isclose(z, depth))]
    foot = component_dofs(fe, 1, lambda x, z: np.isclose(z, 0.0) & (x <= 1.0 + 1e-9))
    fixed = np.unique(np.r_[sides, bottom])
    newton = Newton(_Dirichlet(fe, fixed, np.zeros(fixed.size), everywhere), 1e-10, 40)
    u, state = np.zeros(fe.ndofs), fe.initial_state()
    for load in (0.25, 0.5, 0.75, 1.0):
        u, trial = _solved(newton.solve(u, state, load, 0.0))
        state = fe.commit(trial, 0.0)
    dofs = np.unique(np.r_[fixed, foot])
    model = _Dirichlet(fe, dofs, np.where(np.isin(dofs, foot), -1.0, 0.0), beside,
                       offset=u[dofs])
    newton = Newton(model, 1e-10, 60, **PATIENT)
    nq = bearing_factor(phi)
    reference = nq + (nq - 1) / math.tan(math.radians(phi)) * c
    out = []
    for d in np.linspace(0, target, steps + 1)[1:]:
        result = newton.solve(u, state, 1.0, d)
        if not result.converged:
            break
        u, trial = result.w, result.trial
        state = fe.commit(trial, d)
        R = model.evaluate(u, state, 1.0).residual
        out.append((float(d), float(-R[foot].sum())))   # half footing of b = 1
    return out, reference


def wedge_convergence(hs=(0.4, 0.2, 0.1), u1=2.0):
    """sigma_n along the wall of the example wedge (theta_w = 30, N = 5, mu = 20,
    phi = 30 deg, half model) on three meshes, at the end of filling and at u1_bar.

    Returns {state: (e_coarse, e_medium, order)}: differences from the finest mesh
    in the max norm over z_bar in [1.2, 4.8] (the outlet corner is singular), and
    the order p from e_coarse/e_medium = 2^p + 1 (the finest mesh as reference).
    """
    case = case_from_dict({
        "hopper": {"theta_w": 30.0, "wall_friction": 20.0, "z1": 1.0, "z2": 5.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": u1, "steps": 8, "record": [u1]}, "model": {"kind": "2d"}})
    z = np.linspace(1.2, 4.8, 181)
    curves = []
    for h in hs:
        states = [s for s, r, _ in run(case, model_for(case, h=h)) if r]
        curves.append([np.interp(z, s.z_bar, s.sigma_n_bar) for s in states])
    out = {}
    for i, label in enumerate(("filling", f"u1_bar = {u1:g}")):
        ref = curves[-1][i]
        e = [float(np.abs(c[i] - ref).max() / np.abs(ref).max()) for c in curves[:-1]]
        out[label] = (e[0], e[1], math.log2(max(e[0] / e[1] - 1.0, 1e-300)))
    return out
