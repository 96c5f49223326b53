"""Speed of the 2D wedge model (not a test).

Seed-like case theta_w = 30 deg, N = 5, mu = 20 deg, phi = 30 deg (mu < phi so that
fully mobilised friction has a static solution), half meshes of about 2k, 8k and
30k P2 triangles. For each: the time per Newton iteration split into the
evaluation (assembly and return map) and the linear solve, the evaluations and
iterations per increment, and (``--total``) the time for filling plus 100
discharge increments to u1_bar = 4. ``--solvers`` times SuperLU and Pardiso
(its analysis reused) on the reduced tangent of the end of filling of each size:
the measurement behind ``fem_hopper.wedge.linear.AUTO_PARDISO_UNKNOWNS``.

    python benchmarks/bench_2d.py [--total] [--solvers] [--sizes 2000,8000,30000]
        [--psi 15] [--eta 0.004] [--linear-solver auto|superlu|pardiso] [--threads 1]

Defaults are what users run: psi = 15, the model's own viscosity_2d and
linear_solver = auto. The times per iteration divide by every Newton iteration
made, failed attempts included.
"""

import argparse
import math
import sys
import time
from collections import defaultdict
from dataclasses import replace

import numpy as np

from fem_hopper.case import case_from_dict
from fem_hopper.errors import SolverError
from fem_hopper.run import run
from fem_hopper.wedge.linear import PardisoSolver, SuperLUSolver, pardiso_available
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
    CLOCK.clear()
    CALLS.clear()
    t0 = time.perf_counter()
    its, status = [], "completed"
    try:
        for s, _, _ in run(case, fe):
            its.append(s.iterations)
            # progress, so that a run cut short still says how far it got
            print(f"  increment {len(its)}: load {s.load_factor:.3g}, u1_bar "
                  f"{s.u1_bar:.4g}, {s.iterations} iterations, "
                  f"{time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)
    except SolverError as exc:
        status = f"stopped ({exc.kind}) at {exc.where}"
    except KeyboardInterrupt:
        # a run cut short (Ctrl-C, or ``timeout -s INT``) still reports its split
        status = "interrupted"
    total = time.perf_counter() - t0
    n = max(1, CALLS["correction"])   # one linear solve per Newton iteration
    extra = ""
    if fe.solver.name == "pardiso":
        extra = f", {fe.solver.analyses} analyses, {fe.solver.fallbacks} SuperLU fallbacks"
    print(f"{len(fe.mesh.t.T)} triangles, {fe.ndofs} dofs, {fe.reduction.shape[1]} "
          f"unknowns, psi {psi:g}, viscosity_2d {fe.regularisation.viscosity:g}, linear "
          f"solver {fe.solver.name}{extra}: {len(its)} increments, {status}")
    print(f"  per Newton iteration: evaluation {CLOCK['evaluate'] / n * 1e3:.1f} ms "
          f"({CALLS['evaluate'] / n:.2f} evaluations, line search included), linear solve "
          f"{CLOCK['correction'] / n * 1e3:.1f} ms over {n} iterations")
    print(f"  iterations per increment: mean {np.mean(its):.2f}, max {max(its)}; "
          f"total {total:.1f} s")


def solvers(triangles, psi):
    """SuperLU and Pardiso on the reduced tangent at the end of filling."""
    case = replace(case_for(1, psi), filling_steps=1, u1_bar_max=0.0, record=())
    fe = WedgeFE(case, h=h_for(triangles, case))
    position = {}
    for _ in run(case, fe, checkpoint=lambda p: position.update(p=p)):
        pass
    p = position["p"]
    ev = fe.evaluate(p.w, p.prev_state, 1.0)
    A, b = fe.contact.constrain(fe.reduction(ev.tangent.K), -(fe.dofs.P @ ev.residual),
                                ev.tangent.contact, ev.tangent.gap)
    out = [f"{len(fe.mesh.t.T)} triangles, {A.shape[0]} unknowns:"]
    for solver in [SuperLUSolver()] + ([PardisoSolver(1)] if pardiso_available() else []):
        solver.solve(A, b)        # Pardiso's analysis, done once per pattern
        repeats = max(3, int(2e5 / A.shape[0]))
        t0 = time.perf_counter()
        for _ in range(repeats):
            solver.solve(A, b)
        out.append(f"{solver.name} {(time.perf_counter() - t0) / repeats * 1e3:.2f} ms")
    print(" ".join(out))


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--total", action="store_true", help="filling + 100 discharge increments")
    p.add_argument("--solvers", action="store_true",
                   help="time SuperLU and Pardiso on one reduced tangent of each size")
    p.add_argument("--sizes", default="2000,8000,30000")
    p.add_argument("--psi", type=float, default=15.0, help="dilatancy angle (deg)")
    p.add_argument("--eta", type=float, default=None,
                   help="[solver] viscosity_2d (default: the model's)")
    p.add_argument("--linear-solver", default=None,
                   help="[solver] linear_solver: auto, superlu or pardiso (default: auto)")
    p.add_argument("--threads", type=int, default=None, help="[solver] solver_threads")
    args = p.parse_args(argv)
    WedgeFE.correction = timed("correction", WedgeFE.correction)
    WedgeFE.evaluate = timed("evaluate", WedgeFE.evaluate)
    for n in (int(x) for x in args.sizes.split(",")):
        if args.solvers:
            solvers(n, args.psi)
        else:
            bench(n, 100 if args.total else 4, args.psi, args.eta, args.linear_solver,
                  args.threads)


if __name__ == "__main__":
    main()
