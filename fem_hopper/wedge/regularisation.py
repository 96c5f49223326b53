"""The 2D model's regularisations: the material the return map uses at each load.

Four regularisations of the rate-independent Mohr-Coulomb law, each switched by
a ``[solver]`` key:

* a **cohesion** c_2d (``cohesion_2d``, default ``COHESION_2D`` = 1e-3 gamma z1)
  given to a cohesionless material and grown with the gravity factor, c = load
  c_2d. With c = 0 the stress-free start of filling sends the iterates near the
  free surface into tension, where every point returns to the apex; with a
  cohesion that scales with gravity the first filling increment stays
  self-similar (the state at load l is l times the one at load 1), so the later
  filling increments are its exact rescalings. A real cohesion is not scaled.
* an **apex tangent** (``apex_stiffness``): ``APEX_STIFFNESS_2D`` of the elastic
  tangent while gravity ramps up, where whole free-surface patches sit at the
  apex and a consistent (near-zero) tangent leaves Newton near-singular, and
  ``APEX_STIFFNESS_2D_DISCHARGE`` after, where few points are at the apex and
  the inconsistent 1e-2 slowed Newton's tail to a linear rate. The tangent does
  not change converged states.
* a **Duvaut-Lions viscosity** eta (``viscosity_2d``, default ``VISCOSITY_2D``,
  u1_bar units) in discharge, with the outlet displacement as pseudo-time: the
  viscous ratio of an increment is q = eta / (u1 - u1_old). Rate independent, a
  cohesionless discharge with psi = 0 has no unique increment once a mechanism
  forms; the viscosity makes the increment well posed, and its stresses tend to
  the rate-independent ones as eta -> 0.
* the same viscosity in **filling** (``filling_viscosity_2d``, default
  ``FILLING_VISCOSITY_2D``, in units of the gravity factor), with the gravity
  factor as pseudo-time: q = eta_f / (load - load_old). A filling increment can be
  as ill posed as a discharge one: where the wall is rougher than a shear band
  next to it can be (tan mu > sin phi at psi = 0), the band's place is not unique,
  and on fine meshes Newton wanders between its places at any step size. eta_f is
  small enough that a whole filling increment (q = 5e-5 for 5 steps) is all but
  rate independent, and large enough that a step cut to 2^-10 of one (q = 0.05) is
  well posed.

Example
-------
>>> from fem_hopper.material.mohr_coulomb import MohrCoulomb
>>> reg = Regularisation(MohrCoulomb(1.0, 0.3, 30.0, 0.0, 1e-3), scales=True,
...                      apex_filling=1e-2, viscosity=4e-3, filling_viscosity=1e-5)
>>> m = reg.material(0.5, du1=0.0)
>>> m.c, m.apex_stiffness, m.viscous_ratio
(0.0005, 0.01, 0.0)
>>> reg.material(1.0, du1=0.5).viscous_ratio
0.008
>>> reg.material(0.5, du1=0.0, dload=0.1).viscous_ratio
0.0001
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from ..material.mohr_coulomb import MohrCoulomb

COHESION_2D = 1e-3
APEX_STIFFNESS_2D = 1e-2
APEX_STIFFNESS_2D_DISCHARGE = 1e-4
VISCOSITY_2D = 4e-3
FILLING_VISCOSITY_2D = 1e-5


@dataclass(frozen=True)
class Regularisation:
    """The material at load 1 in discharge (``base``: its cohesion the one used),
    whether the cohesion grows with the load (``scales``), the apex tangent while
    filling, the discharge viscosity and the filling one."""

    base: MohrCoulomb
    scales: bool
    apex_filling: float
    viscosity: float
    filling_viscosity: float = 0.0

    @classmethod
    def of(cls, case) -> Regularisation:
        """The regularisations of ``case`` (its ``[solver]`` keys, or the defaults)."""
        c = case.c_bar if case.c_bar > 0 else (
            COHESION_2D if case.cohesion_2d is None else case.cohesion_2d)
        given = case.apex_stiffness is not None
        base = MohrCoulomb(E=1.0, nu=case.nu, phi=case.phi, psi=case.psi, c=c,
                           apex_stiffness=case.apex_stiffness if given
                           else APEX_STIFFNESS_2D_DISCHARGE)
        eta = VISCOSITY_2D if case.viscosity_2d is None else case.viscosity_2d
        eta_f = (FILLING_VISCOSITY_2D if case.filling_viscosity_2d is None
                 else case.filling_viscosity_2d)
        return cls(base, case.c_bar == 0, case.apex_stiffness if given else APEX_STIFFNESS_2D,
                   eta, eta_f)

    def material(self, load: float, du1: float, extra_ratio: float = 0.0,
                 dload: float = 0.0) -> MohrCoulomb:
        """The material of an evaluation at gravity factor ``load`` whose outlet has
        moved by ``du1`` and whose gravity factor by ``dload`` since the committed
        state; ``extra_ratio`` a viscous ratio added to the model's own (a viscosity
        homotopy's stage)."""
        changes = {}
        if self.scales:
            changes["c"] = load * self.base.c
        if load < 1.0:
            changes["apex_stiffness"] = self.apex_filling
        q = extra_ratio + (self.viscosity / du1 if self.viscosity > 0 and du1 > 0 else 0.0)
        if self.filling_viscosity > 0 and dload > 0 and du1 == 0:
            q += self.filling_viscosity / dload
        if q > 0:
            changes["viscous_ratio"] = q
        return replace(self.base, **changes) if changes else self.base
