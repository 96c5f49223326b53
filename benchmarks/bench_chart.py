"""Speed of ``fem-hopper chart`` on a 10,000-point theory sweep (not a test).

The grid: 25 theta_w in [10, 40] deg x 20 mu in [10, 38] deg x 10 phi in
[25, 45] deg x N in {5, 15} (``--points`` sets the first three counts). Runs the CLI end to end (sweep, chart.csv and the
five heat maps) with the given number of local workers and prints the wall time,
the rows and how many of them are valid.

    python benchmarks/bench_chart.py [--workers 2] [--points 25,20,10]
"""

import argparse
import csv
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def sweep_text(points=(25, 20, 10)):
    def axis(lo, hi, n):
        return ", ".join(f"{x:.6g}" for x in np.linspace(lo, hi, n))
    nt, nm, nphi = points
    return ("[sweep]\n"
            f"theta_w = [{axis(10, 40, nt)}]\n"
            f"wall_friction = [{axis(10, 38, nm)}]\n"
            f"phi = [{axis(25, 45, nphi)}]\n"
            "N = [5.0, 15.0]\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--points", default="25,20,10",
                    help="points on the theta_w, mu and phi axes")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        sweep = Path(tmp) / "sweep10k.toml"
        sweep.write_text(sweep_text(tuple(int(x) for x in args.points.split(","))))
        out = Path(tmp) / "chart"
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "fem_hopper", "chart", str(sweep),
                        "--out", str(out), "--workers", str(args.workers), "--quiet"],
                       check=True)
        wall = time.perf_counter() - t0
        rows = list(csv.DictReader((out / "chart.csv").read_text().splitlines()))
    valid = sum(r["valid"] == "True" for r in rows)
    print(f"chart: {len(rows)} points ({valid} valid), {args.workers} worker(s): "
          f"{wall:.1f} s wall, {1e3 * wall * args.workers / len(rows):.1f} ms a point "
          "per worker (heat maps included)")


if __name__ == "__main__":
    main()
