"""``fem-hopper chart SWEEP --out DIR``: the slice theory's (or the 1D model's) key
results over a parameter grid, with heat maps.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

from ..output.progress import Bar
from ..output.writer import prepare_out_dir
from ..studies.chart import load_sweep, run_chart, write_chart
from .common import err


def main(args):
    """``fem-hopper chart``: the sweep into chart.csv and its heat maps; the exit
    status."""
    sweep = load_sweep(args.sweep)
    grid, model = sweep.grid, sweep.model
    if args.workers < 1:
        return err(f"--workers {args.workers} is not >= 1")
    problem = prepare_out_dir(args.out, args.force, own=("chart.csv",))
    if problem:
        return err(problem)
    n = math.prod(len(v) for v in grid.values())
    t0 = time.perf_counter()
    if not args.quiet:
        where = f"the Dask cluster at {args.scheduler}" if args.scheduler else \
            f"{args.workers} worker(s)"
        print(f"chart: {n} grid points ({model}) of {sweep.shape} hoppers on {where}",
              file=sys.stderr)
    try:
        with Bar(n, "chart", quiet=args.quiet) as bar:
            rows = run_chart(grid, sweep.nu, args.workers, args.scheduler, model, bar.step,
                             sweep.shape)
    except OSError as exc:
        return err(f"--scheduler {args.scheduler}: cannot reach the Dask scheduler ({exc})")
    write_chart(rows, grid, args.out, model, sweep.shape)
    if not args.quiet:
        valid = sum(r["valid"] for r in rows)
        print(f"chart: {valid}/{n} points valid, {time.perf_counter() - t0:.1f} s, results in "
              f"{Path(args.out) / 'chart.csv'}", file=sys.stderr)
    return 0
