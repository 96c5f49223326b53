"""The axisymmetric P2 assembly (the cone's 2D model's) against exact elastic solutions
(:mod:`fem_hopper.verify.axisymmetric`: a patch test, a solid cylinder under external
pressure, whose answer is linear in r and so in the P2 space, and Lame's thick
cylinder), and its tangent against finite differences of its internal force."""

import numpy as np
from skfem import MeshTri

from fem_hopper.material.mohr_coulomb import MohrCoulomb
from fem_hopper.verify.axisymmetric import LAME_MESHES, lame_error, patch_test, solid_cylinder
from fem_hopper.wedge.assembly import AxisymmetricFE


def test_the_patch_test_is_passed_on_a_distorted_mesh():
    # round-off of O(1e-3) displacements and stresses through a sparse solve
    assert max(patch_test()) <= 1e-12


def test_a_solid_cylinder_under_external_pressure_is_exact():
    eu, es = solid_cylinder()
    assert eu <= 1e-12 and es <= 1e-12


def test_lames_thick_cylinder_converges_at_the_p2_rate():
    errors = [lame_error(n) for n in LAME_MESHES]
    order = np.polyfit(np.log([1.0 / n for n in LAME_MESHES]), np.log(errors), 1)[0]
    # P2 displacements converge in L2 at rate 3; measured 2.91 over n = 4, 8, 16
    assert order >= 2.8, (order, errors)
    assert errors[-1] <= 1e-5


def test_the_axisymmetric_tangent_is_the_internal_forces_derivative():
    mesh = MeshTri.init_tensor(np.linspace(0.2, 1.0, 4), np.linspace(0.0, 1.0, 4))
    fe = AxisymmetricFE(mesh, MohrCoulomb(1.0, 0.3, 30.0, 5.0, 1e-4), plasticity=True)
    loc = fe.basis.doflocs
    # radial compression growing with z: elastic near z = 0, on the yield surface's
    # face and edge above (regions 0, 1, 2 of the return map)
    u = np.where(np.arange(fe.ndofs) % 2 == 0, -2e-3 * loc[0] * loc[1] ** 2,
                 6e-4 * loc[1] ** 2)
    state = fe.initial_state()
    _, K, trial = fe.evaluate(u, state, 0.0)
    assert len(np.unique(trial["region"])) >= 3
    d = np.random.default_rng(1).standard_normal(fe.ndofs)
    # strains of order 1e-3 make the return map's curvature large: the central
    # difference errs by O(h^2) (3e-5 of the largest entry at h = 1e-7, 3e-7 at 1e-8,
    # as the plane-strain assembly does on the same field)
    h = 1e-8
    fd = (fe.evaluate(u + h * d, state, 0.0)[0] - fe.evaluate(u - h * d, state, 0.0)[0]) / (2 * h)
    assert np.abs(K @ d - fd).max() <= 1e-5 * np.abs(fd).max()
