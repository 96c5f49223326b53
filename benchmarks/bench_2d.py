"""Speed of the 2D wedge model (not a test).

Seed-like case theta_w = 30 deg, N = 5, mu = 20 deg, phi = 30 deg (mu < phi so that
fully mobilised friction has a static solution; the seed's mu = phi is refused by
the 2D model), half meshes of about 2k, 8k and 30k P2 triangles. For each: the
time per Newton iteration split into assembly, return mapping and linear solve,
the iterations per increment, and (``--total``) the time for filling plus 100
discharge increments to u1_bar = 4.

    python benchmarks/bench_2d.py [--total] [--sizes 2000,8000,30000] [--psi 15]
        [--eta 0.004] [--linear-solver auto|superlu|pardiso] [--threads 1]

Defaults are what users run: psi = 15 (the issue's measurements), the model's
own viscosity_2d and linear_solver = auto (Pardiso where the ``fast`` extra is
installed and the reduced system has 20000 unknowns or more). The times per
iteration divide by every Newton iteration made, failed attempts included;
"reduction" is P K T on its fixed pattern, "factorisation and solve" the linear
solver's own call (for Pardiso: the numerical factorisation with the analysis
reused, the solve and the residual check).
"""

import argparse
import math
import sys
import time
from collections import defaultdict

import numpy as np

from fem_hopper.case import case_from_dict
from fem_hopper.errors import SolverError
from fem_hopper.increments import loading_programme, run_increments
from fem_hopper.wedge.linear import PardisoSolver, Reduction, SuperLUSolver
from fem_hopper.wedge.model import WedgeFE

CLOCK = defaultdict(float)
CALLS = defaultdict(int)


def timed(name, fun):
    def wrapper(*args, **kwargs):
        t0 = time.perf_counter()
        CALLS[name] += 1
        try:
            return fun(*args, **kwargs)
        finally:
            CLOCK[name] += time.perf_counter() - t0
    return wrapper


def case_for(steps, psi=0.0, eta=None, linear_solver=None, threads=None):
    """The benchmark case; a ``[solver]`` key only where a flag gave one (None:
    the model's default, what users run)."""
    solver = {k: v for k, v in (("viscosity_2d", eta), ("linear_solver", linear_solver),
                                ("solver_threads", threads)) if v is not None}
    return case_from_dict({
        "hopper": {"theta_w": 30.0, "wall_friction": 20.0, "z1": 1.0, "z2": 5.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": psi, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 4.0, "steps": steps}, "model": {"kind": "2d"},
        "solver": solver})


def h_for(triangles, case):
    # a half mesh has 2 nx nz triangles, nx = width(mid)/h, nz = (z2 - z1)/h
    width = 0.5 * (case.z1 + case.z2) * math.tan(math.radians(case.theta_w))
    return math.sqrt(2 * width * (case.z2 - case.z1) / triangles)


def bench(triangles, steps, psi, eta, linear_solver, threads):
    case = case_for(steps, psi, eta, linear_solver, threads)
    fe = WedgeFE(case, h=h_for(triangles, case))
    fe.update = timed("return map", fe.update)   # a plain function, copied along
    CLOCK.clear()
    CALLS.clear()
    t0 = time.perf_counter()
    its, status = [], "completed"
    try:
        for s, _, _ in run_increments(fe, loading_programme(case), case.tolerance,
                                      case.max_iterations, case.max_cutbacks):
            its.append(s.iterations)
            # progress, so that a run cut short still says how far it got
            print(f"  increment {len(its)}: load {s.load_factor:.3g}, u1_bar "
                  f"{s.u1_bar:.4g}, {s.iterations} iterations, "
                  f"{time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)
    except SolverError as exc:
        status = f"stopped ({exc.kind}) at u1_bar {exc.where}"
    except KeyboardInterrupt:
        # a run cut short (Ctrl-C, or ``timeout -s INT``) still reports its split
        status = "interrupted"
    total = time.perf_counter() - t0
    n_eval = max(1, CALLS["linear solve"])   # one solve per Newton iteration
    assembly = CLOCK["evaluate"] - CLOCK["return map"]
    solvers = [s for _, s in fe._linear_cache.values()]
    name = solvers[0].name if solvers else "none"
    extra = ""
    if name == "pardiso":
        extra = (f", {sum(s.analyses for s in solvers)} analyses, "
                 f"{sum(s.fallbacks for s in solvers)} SuperLU fallbacks")
    print(f"{len(fe.mesh.t.T)} triangles, {fe.ndofs} dofs, {fe.nqp} quadrature points, "
          f"psi {psi:g}, viscosity_2d {fe.viscosity:g}, linear solver {name}{extra}: "
          f"{len(its)} increments, {status}")
    print(f"  per Newton iteration: assembly {assembly / n_eval * 1e3:.1f} ms, return map "
          f"{CLOCK['return map'] / n_eval * 1e3:.1f} ms, linear solve "
          f"{CLOCK['linear solve'] / n_eval * 1e3:.1f} ms (of which reduction "
          f"{CLOCK['reduction'] / n_eval * 1e3:.1f} ms, factorisation and solve "
          f"{CLOCK['factorise'] / n_eval * 1e3:.1f} ms) over {n_eval} iterations "
          "(evaluations include line search)")
    print(f"  iterations per increment: mean {np.mean(its):.2f}, max {max(its)}; "
          f"total {total:.1f} s")


def instrument():
    """Time the evaluation and the linear solve on the class, once.

    Not on the instance: the unilateral wall hands the driver copies of the
    model (``with_contact``), and a bound method of the first one would go on
    solving with its contact set instead of the copy's (before this, every
    discharge increment of the benchmark failed its contact re-solves).
    """
    WedgeFE.correction = timed("linear solve", WedgeFE.correction)
    WedgeFE.evaluate = timed("evaluate", WedgeFE.evaluate)
    Reduction.__call__ = timed("reduction", Reduction.__call__)
    for solver in (SuperLUSolver, PardisoSolver):
        solver.solve = timed("factorise", solver.solve)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--total", action="store_true", help="filling + 100 discharge increments")
    p.add_argument("--sizes", default="2000,8000,30000")
    p.add_argument("--psi", type=float, default=15.0, help="dilatancy angle (deg)")
    p.add_argument("--eta", type=float, default=None,
                   help="[solver] viscosity_2d (default: the model's)")
    p.add_argument("--linear-solver", default=None,
                   help="[solver] linear_solver: auto, superlu or pardiso (default: auto)")
    p.add_argument("--threads", type=int, default=None, help="[solver] solver_threads")
    args = p.parse_args()
    instrument()
    for n in (int(x) for x in args.sizes.split(",")):
        bench(n, 100 if args.total else 4, args.psi, args.eta, args.linear_solver,
              args.threads)


if __name__ == "__main__":
    main()
