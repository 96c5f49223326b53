"""Cost of the axisymmetric P2 assembly against the plane-strain one (not a test).

One Newton iteration of a 2D model is an evaluation (strains, the tensor return
map, the internal force and the consistent tangent at every quadrature point) and a
sparse solve of the tangent. The axisymmetric assembly
(:class:`fem_hopper.wedge.assembly.AxisymmetricFE`) adds the hoop row and the
measure r dr dz; the tangent's pattern, and so the solve, is the plane-strain
one's. Both are timed on the same structured half-plane mesh at the same plastic
strain field (radial compression growing with height, so that the return map
visits its elastic, face and edge regions), interleaved, the median of
``--repeats``; the solve is SciPy's SuperLU of the tangent with the bottom edge held.

    python benchmarks/bench_axisymmetric.py [--cells 16,32] [--repeats 5]

The axisymmetric 2D model itself (its wall contact and outlet) is not built yet:
this measures the part of its iteration that differs from the wedge's.
"""

import argparse
import time

import numpy as np
import scipy.sparse.linalg as spla
from skfem import MeshTri

from fem_hopper.material.mohr_coulomb import MohrCoulomb
from fem_hopper.wedge.assembly import AxisymmetricFE, PlaneStrainFE


def iteration(fe, u, state, fixed_mask):
    """(evaluation seconds, solve seconds) of one Newton iteration."""
    t0 = time.perf_counter()
    R, K, _ = fe.evaluate(u, state, 0.0)
    t1 = time.perf_counter()
    free = np.nonzero(~fixed_mask)[0]
    spla.splu(K[free][:, free].tocsc()).solve(-R[free])
    return t1 - t0, time.perf_counter() - t1


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cells", default="16,32", help="cells per side of the square mesh")
    p.add_argument("--repeats", type=int, default=5)
    a = p.parse_args(argv)
    mat = MohrCoulomb(1.0, 0.3, 30.0, 5.0, 1e-4)
    for n in (int(c) for c in a.cells.split(",")):
        mesh = MeshTri.init_tensor(np.linspace(0.05, 1.0, n + 1), np.linspace(0.0, 1.0, n + 1))
        fes = {"plane strain": PlaneStrainFE(mesh, mat), "axisymmetric": AxisymmetricFE(mesh, mat)}
        times = {k: [] for k in fes}
        for _ in range(a.repeats):
            for name, fe in fes.items():
                loc = fe.basis.doflocs
                u = np.where(np.arange(fe.ndofs) % 2 == 0, -2e-3 * loc[0] * loc[1] ** 2,
                             6e-4 * loc[1] ** 2)
                fixed = np.isclose(loc[1], 0.0)
                times[name].append(iteration(fe, u, fe.initial_state(), fixed))
        med = {k: np.median(np.array(v), axis=0) for k, v in times.items()}
        (pe, ps), (ae, as_) = med["plane strain"], med["axisymmetric"]
        print(f"{2 * n * n} triangles, {fes['axisymmetric'].ndofs} unknowns: evaluation "
              f"{1e3 * pe:.1f} ms plane strain, {1e3 * ae:.1f} ms axisymmetric "
              f"({ae / pe:.2f}x); solve {1e3 * ps:.1f} / {1e3 * as_:.1f} ms; per Newton "
              f"iteration {(ae + as_) / (pe + ps):.2f}x")


if __name__ == "__main__":
    main()
