"""``fem-hopper compare CASE --out DIR``: the theory, the 1D and the 2D model on one
case, side by side.
"""

from __future__ import annotations

import sys
from pathlib import Path

from ..case import load_case
from ..output.writer import prepare_out_dir
from ..studies.compare import check_compare, run_compare
from .common import err


def main(args):
    """``fem-hopper compare``: the three models on one case into its folder; the exit
    status."""
    case = load_case(args.case)
    check_compare(case)
    problem = prepare_out_dir(args.out, args.force, own=("comparison.csv", "comparison.md",
                                                         "comparison_wall_forces.csv",
                                                         "theory", "1d", "2d",
                                                         "2d_refined"))
    if problem:
        return err(problem)
    if not args.quiet:
        print("compare: running the theory, the 1D and the 2D model", file=sys.stderr)
    table = run_compare(case, args.out, quiet=args.quiet, check_mesh=args.check_mesh)
    if not args.quiet:
        print(f"compare: {len(table)} states in {Path(args.out) / 'comparison.md'}",
              file=sys.stderr)
    return 0
