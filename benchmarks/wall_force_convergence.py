"""Do the 2D segment wall forces converge under mesh refinement? (a study, not a test)

theta_w = 30, mu = 20, phi = 30 deg, N = 5, half meshes of about 2k, 8k and 30k P2
triangles (benchmarks/bench_2d.py's sizes), psi = 15 deg by default, with the
model's default settings (``--eta`` sets ``[solver] viscosity_2d``; 0 is rate
independent). States: the end of filling and u1_bar = 1, 2, 4. For each state:
the largest change of a segment's N_bar between successive meshes relative to the
largest N_bar, and the observed order from the three meshes. Writes the forces to
``--out`` (JSON) as it goes.

    python benchmarks/wall_force_convergence.py [--sizes 2000,8000,30000] [--psi 15]
        [--eta 0] [--out F]
"""

import argparse
import itertools
import json
import math
import sys
import time

import numpy as np

from fem_hopper.case import case_from_dict
from fem_hopper.post.wall_forces import wall_forces
from fem_hopper.run import model_for, run

RECORD = [1.0, 2.0, 4.0]


def case_for(eta, psi):
    solver = {} if eta is None else {"viscosity_2d": eta}
    return case_from_dict({
        "hopper": {"theta_w": 30.0, "wall_friction": 20.0, "z1": 1.0, "z2": 5.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": psi, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 4.0, "steps": 8, "record": RECORD},
        "model": {"kind": "2d"}, "solver": solver})


def h_for(triangles, case):
    # a half mesh has 2 nx nz triangles, nx = width(mid)/h, nz = (z2 - z1)/h
    width = 0.5 * (case.z1 + case.z2) * math.tan(math.radians(case.theta_w))
    return math.sqrt(2 * width * (case.z2 - case.z1) / triangles)


def forces(triangles, eta, psi):
    case = case_for(eta, psi)
    fe = model_for(case, h=h_for(triangles, case))
    t0, out = time.perf_counter(), {}
    for s, recorded, _ in run(case, fe):
        print(f"  {triangles}: u1_bar {s.u1_bar:.4g} load {s.load_factor:.3g}, "
              f"{time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
        if recorded:
            out[f"{s.u1_bar:g}"] = wall_forces(case, s)[2].tolist()
    return len(fe.mesh.t.T), out, time.perf_counter() - t0


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--sizes", default="2000,8000,30000")
    p.add_argument("--eta", type=float, default=None,
                   help="[solver] viscosity_2d (default: none given, the model's 0.004)")
    p.add_argument("--psi", type=float, default=15.0)
    p.add_argument("--out", default="wall_force_convergence.json")
    args = p.parse_args(argv)
    runs = []
    for n in (int(x) for x in args.sizes.split(",")):
        tri, f, secs = forces(n, args.eta, args.psi)
        runs.append({"triangles": tri, "seconds": secs, "N_bar": f})
        with open(args.out, "w") as fh:
            json.dump(runs, fh, indent=1)
        print(f"{tri} triangles: {secs:.0f} s", flush=True)
    for state in runs[0]["N_bar"]:
        N = [np.array(r["N_bar"][state]) for r in runs if state in r["N_bar"]]
        if len(N) < 2:
            continue
        d = [np.abs(b - a).max() / np.abs(N[-1]).max() for a, b in itertools.pairwise(N)]
        line = f"u1_bar {state}: max segment change " + ", ".join(f"{x:.2%}" for x in d)
        if len(d) == 2 and d[1] > 0:
            ratio = math.sqrt(runs[1]["triangles"] / runs[0]["triangles"])
            line += f"; observed order {math.log(d[0] / d[1]) / math.log(ratio):.2f}"
        print(line, flush=True)


if __name__ == "__main__":
    main()
