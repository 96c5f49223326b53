"""Cost of a Newton iteration of the axisymmetric 2D model (cone) against the plane-strain
one (wedge) on the same mesh (not a test).

One Newton iteration of the 2D model is an evaluation (strains, the tensor return
map, the internal force and the consistent tangent at every quadrature point, the
wall friction folded in and the contact decided) and a correction (the reduced,
contact-constrained tangent solved). The cone's assembly
(:class:`fem_hopper.wedge.assembly.AxisymmetricFE`) adds the hoop row and the
measure r dr dz; the tangent's pattern, and so the solve, is the wedge's. Both
models run the same case (``[hopper] shape`` the only difference) on the same
generated half mesh to a discharged state, u1_bar = 10 in 10 increments, so that the
return map visits its elastic, face and edge regions as in a real run; then one
iteration at that state is timed for each, interleaved, the median of
``--repeats``.

    python benchmarks/bench_axisymmetric.py [--sizes 0.167,0.083] [--repeats 7]

``--sizes`` are element sizes in units of z1 (the default mesh of the case is
(z2 - z1)/24 = 0.167).
"""

import argparse
import time

import numpy as np

from fem_hopper.case import case_from_dict
from fem_hopper.solver.driver import Settings, loading_programme, run_increments
from fem_hopper.wedge.model import WedgeFE


def case(shape):
    return case_from_dict({
        "hopper": {"shape": shape, "theta_w": 20.0, "wall_friction": 20.0, "z1": 1.0,
                   "z2": 5.0},
        "material": {"E": 1.0, "nu": 0.3, "phi": 36.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 10.0, "steps": 10}, "model": {"kind": "2d"}})


def discharged(model):
    """(w, committed state) of the model's run at its last increment."""
    last = []
    for _ in run_increments(model, loading_programme(model.case), Settings.of(model.case),
                            checkpoint=last.append):
        pass
    return last[-1].w, last[-1].state


def iteration(model, w, state):
    """(evaluation seconds, correction seconds) of one Newton iteration at w."""
    t0 = time.perf_counter()
    ev = model.evaluate(w, state, 1.0)
    t1 = time.perf_counter()
    model.correction(ev, np.zeros(len(model.prescribed_dofs)))
    return t1 - t0, time.perf_counter() - t1


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", default="0.167,0.083", help="element sizes over z1")
    p.add_argument("--repeats", type=int, default=7)
    a = p.parse_args(argv)
    for h in (float(x) for x in a.sizes.split(",")):
        models = {s: WedgeFE(case(s), h=h) for s in ("wedge", "cone")}
        at = {s: discharged(m) for s, m in models.items()}
        times = {s: [] for s in models}
        for _ in range(a.repeats):
            for s, m in models.items():
                times[s].append(iteration(m, *at[s]))
        med = {s: np.median(np.array(v), axis=0) for s, v in times.items()}
        (we, ws), (ce, cs) = med["wedge"], med["cone"]
        m = models["cone"]
        print(f"h = {h:g} z1: {m.mesh.t.shape[1]} triangles, {m.ndofs} unknowns: evaluation "
              f"{1e3 * we:.1f} ms wedge, {1e3 * ce:.1f} ms cone ({ce / we:.2f}x); "
              f"correction {1e3 * ws:.1f} / {1e3 * cs:.1f} ms; per Newton iteration "
              f"{(ce + cs) / (we + ws):.2f}x")


if __name__ == "__main__":
    main()
