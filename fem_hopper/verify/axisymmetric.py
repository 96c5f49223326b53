"""Check 10: the axisymmetric P2 assembly against exact elastic solutions.

The assembly of the cone's 2D model
(:class:`fem_hopper.wedge.assembly.AxisymmetricFE`: the hoop strain -u_r/r as a
principal strain, the measure r dr dz), linear elastic, each against a closed form
it does not use:

* the patch test: u_r = a r, u_z = b z (uniform strain, eps_tt = eps_rr) prescribed
  on the boundary of a distorted mesh; the interior reproduces it;
* a solid cylinder under external pressure P, u_r = 0 on the axis, plane strain
  along z: u_r = -P (1 + nu)(1 - 2 nu) r / E, sigma_rr = sigma_tt = P, sigma_zz =
  2 nu P (compression positive), linear in r, so in the P2 space: round-off only;
* Lame's thick cylinder (a = 1, b = 2) under internal pressure P, plane strain:
  u_r = (1 + nu) P a^2 / (E (b^2 - a^2)) ((1 - 2 nu) r + b^2 / r), the relative L2
  error of u_r (weighted by r) on three meshes and its observed order (P2: 3).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla
from skfem import ElementTriP2, ElementVector, FacetBasis, LinearForm, MeshTri

from ..material.mohr_coulomb import MohrCoulomb
from ..wedge.assembly import AxisymmetricFE
from .common import observed_order
from .plane2d import component_dofs
from .rows import Recorder

__all__ = ["check_axisymmetric", "lame_error", "patch_test", "solid_cylinder"]

E, NU, P = 1.0, 0.3, 1e-3
LAME_MESHES = (4, 8, 16)


def elastic(mesh):
    return AxisymmetricFE(mesh, MohrCoulomb(E, NU, 30.0, 0.0), plasticity=False)


def pressure_load(fe, r_face, p):
    """Load vector of the traction t = (p, 0) (tension positive, per radian) on the
    facets at r = r_face: p > 0 pulls outwards."""
    facets = fe.mesh.facets_satisfying(lambda x: np.isclose(x[0], r_face))
    fb = FacetBasis(fe.mesh, ElementVector(ElementTriP2()), facets=facets)

    @LinearForm
    def traction(v, w):
        return p * v[0] * w.x[0]

    return traction.assemble(fb)


def solve(fe, f, fixed, values):
    """u with u[fixed] = values and the other dofs in equilibrium with f."""
    _, K, _ = fe.evaluate(np.zeros(fe.ndofs), fe.initial_state(), 0.0)
    u = np.zeros(fe.ndofs)
    u[fixed] = values
    free = np.setdiff1d(np.arange(fe.ndofs), fixed)
    rhs = f[free] - K[free][:, fixed] @ u[fixed]
    u[free] = spla.spsolve(K[free][:, free].tocsc(), rhs)
    return u


def stresses(fe, u):
    return fe.update(fe.strains(u), fe.initial_state(), fe.material)[0]


def patch_test():
    """(max |u - exact| / max |exact|, spread of sigma_rr, max |sigma_tt - sigma_rr|)."""
    mesh = MeshTri.init_tensor(np.linspace(0.5, 2.0, 5), np.linspace(0.0, 1.0, 4))
    x = mesh.p.copy()
    inner = (x[0] > 0.5 + 1e-9) & (x[0] < 2.0 - 1e-9) & (x[1] > 1e-9) & (x[1] < 1 - 1e-9)
    x[:, inner] += 0.08 * (np.random.default_rng(7).random((2, inner.sum())) - 0.5)
    fe = elastic(MeshTri(x, mesh.t))
    a, b = -2e-3, 1e-3
    exact = np.where(np.arange(fe.ndofs) % 2 == 0, a * fe.basis.doflocs[0],
                     b * fe.basis.doflocs[1])
    boundary = fe.basis.get_dofs().flatten()
    u = solve(fe, np.zeros(fe.ndofs), boundary, exact[boundary])
    sig = stresses(fe, u)
    scale = np.abs(sig).max()
    return (float(np.abs(u - exact).max() / np.abs(exact).max()),
            float(np.ptp(sig[:, 0, 0]) / scale),
            float(np.abs(sig[:, 1, 1] - sig[:, 0, 0]).max() / scale))


def solid_cylinder():
    """(u error, stress error), each relative, of the solid cylinder under pressure P."""
    mesh = MeshTri.init_tensor(np.linspace(0.0, 1.0, 6), np.linspace(0.0, 0.5, 4))
    fe = elastic(mesh)
    fixed = np.unique(np.concatenate([
        component_dofs(fe, 0, lambda r, z: np.isclose(r, 0.0)),
        component_dofs(fe, 1, lambda r, z: np.isclose(z, 0.0) | np.isclose(z, 0.5))]))
    u = solve(fe, pressure_load(fe, 1.0, -P), fixed, 0.0)
    radial = np.arange(fe.ndofs) % 2 == 0
    exact = np.where(radial, -P * (1 + NU) * (1 - 2 * NU) * fe.basis.doflocs[0] / E, 0.0)
    sig = stresses(fe, u)
    want = {(0, 0): P, (1, 1): P, (2, 2): 2 * NU * P, (0, 2): 0.0}
    stress = max(float(np.abs(sig[:, a, b] - v).max()) for (a, b), v in want.items()) / P
    return float(np.abs(u - exact).max() / np.abs(exact).max()), stress


def lame_error(n):
    """Relative L2 error of u_r (weighted by r) of the thick cylinder on n x n/2 cells."""
    a, b = 1.0, 2.0
    mesh = MeshTri.init_tensor(np.linspace(a, b, n + 1), np.linspace(0.0, 0.5, n // 2 + 1))
    fe = elastic(mesh)
    fixed = component_dofs(fe, 1, lambda r, z: np.isclose(z, 0.0) | np.isclose(z, 0.5))
    u = solve(fe, pressure_load(fe, a, P), fixed, 0.0)
    ur = np.asarray(fe.basis.interpolate(u)[0])
    r = fe.xq[0]
    exact = (1 + NU) * P * a * a / (E * (b * b - a * a)) * ((1 - 2 * NU) * r + b * b / r)
    return float(np.sqrt(np.sum((ur - exact) ** 2 * fe.dx) / np.sum(exact ** 2 * fe.dx)))


def check_axisymmetric(thresholds):
    rec = Recorder("10 axisymmetric elastic", thresholds)
    eu, spread, hoop = patch_test()
    rec.add("patch test, distorted mesh", "max error of u (linear field)", eu, 0.0,
            "axisymmetric.exact", error=eu)
    rec.add("patch test, distorted mesh", "spread of sigma_rr (uniform field)", spread, 0.0,
            "axisymmetric.exact", error=spread)
    rec.add("patch test, distorted mesh", "sigma_tt - sigma_rr (equal hoop and radial)", hoop,
            0.0, "axisymmetric.exact", error=hoop)
    eu, es = solid_cylinder()
    rec.add("solid cylinder, external pressure", "max error of u_r", eu, 0.0,
            "axisymmetric.exact", error=eu)
    rec.add("solid cylinder, external pressure", "max error of the stresses / P", es, 0.0,
            "axisymmetric.exact", error=es)
    errors = [lame_error(n) for n in LAME_MESHES]
    rec.add(f"thick cylinder, internal pressure, {LAME_MESHES[-1]} cells radially",
            "u_r relative L2 error", errors[-1], 0.0, "axisymmetric.lame_error",
            error=errors[-1])
    rec.add("thick cylinder, internal pressure", "u_r L2 observed order (P2 theory 3)",
            observed_order([1.0 / n for n in LAME_MESHES], errors), 3.0,
            "axisymmetric.lame_order")
    return rec
