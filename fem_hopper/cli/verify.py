"""``fem-hopper verify --out DIR [--quick] [--only ...]``: the verification suite and
its report.
"""

from __future__ import annotations

import sys
from pathlib import Path

from ..output.writer import prepare_out_dir
from ..verify.rows import load_thresholds
from ..verify.suite import CHECKS, VERIFICATION_DIR, run_suite
from .common import err


def main(args):
    """``fem-hopper verify``: the suite into its report folder; the exit status (1 when
    a row fails)."""
    vdir = Path(args.verification_dir) if args.verification_dir else VERIFICATION_DIR
    if not (vdir / "thresholds.toml").is_file():
        return err(f"--verification-dir {vdir} has no thresholds.toml (expected a folder "
                   "like the package's fem_hopper/verify/data)")
    load_thresholds(vdir / "thresholds.toml")  # a bad file stops here, before any output
    checks = CHECKS
    if args.only:
        checks = tuple(c.strip() for c in args.only.split(","))
        bad = [c for c in checks if c not in CHECKS]
        if bad:
            return err(f"--only {bad[0]!r} is not one of {', '.join(CHECKS)}")
    problem = prepare_out_dir(args.out, args.force,
                              own=("report.md", "verification.json", "figures", "paper_runs"))
    if problem:
        return err(problem)
    passed, meta, failed = run_suite(args.out, quick=args.quick, verification_dir=vdir,
                                     checks=checks, quiet=args.quiet)
    verdict = "passed" if passed else "FAILED"
    print(f"verify ({'quick' if args.quick else 'full'}): {meta['passed_rows']}/"
          f"{meta['total_rows']} rows pass, {verdict}, {meta['elapsed']:.1f} s; report in "
          f"{Path(args.out) / 'report.md'}", file=sys.stderr)
    for f in failed:
        print(f"  failed: {f}", file=sys.stderr)
    return 0 if passed else 1
