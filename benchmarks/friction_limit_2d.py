"""Where does the 2D filling stop having a static solution as mu rises towards phi?

theta_w = 30 deg, phi = 30 deg, N = 5, default half mesh; filling only (5 gravity
increments). Prints, for each wall friction angle, whether filling converged and
the stop kind (mechanism or solver). Not a test: a study.

    python benchmarks/friction_limit_2d.py [--mu 20,22,24,25,26,27,28,29,29.5]
"""

import argparse
import time

from fem_hopper.case import case_from_dict
from fem_hopper.errors import SolverError
from fem_hopper.solver import Settings, loading_programme, run_increments
from fem_hopper.wedge.model import WedgeFE


def filling_converges(mu, theta_w=30.0, phi=30.0):
    case = case_from_dict({
        "hopper": {"theta_w": theta_w, "wall_friction": mu, "z1": 1.0, "z2": 5.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": phi, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 1.0, "steps": 1}, "model": {"kind": "2d"}})
    targets = [t for t in loading_programme(case) if t.filling]
    try:
        states = [s for s, _, _ in run_increments(WedgeFE(case), targets,
                                                  Settings.of(case))]
    except SolverError as exc:
        return False, exc.kind
    return states[-1].load_factor == 1.0, ""


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--mu", default="20,22,24,25,26,27,28,29,29.5",
                   help="the wall friction angles to fill with (deg)")
    args = p.parse_args(argv)
    for mu in (float(x) for x in args.mu.split(",")):
        t0 = time.perf_counter()
        ok, kind = filling_converges(mu)
        print(f"mu = {mu:5.1f} deg: filling {'converged' if ok else 'FAILED (' + kind + ')'} "
              f"in {time.perf_counter() - t0:.1f} s", flush=True)


if __name__ == "__main__":
    main()
