"""``fem-hopper init DIR``: the starter case files, and what to run next."""

from __future__ import annotations

import sys
from pathlib import Path

from .. import starters
from .common import err


def main(args):
    """``fem-hopper init``: write the starter cases; the exit status."""
    out = Path(args.dir)
    if out.exists() and not out.is_dir():
        return err(f"init {out}: exists and is not a folder")
    there = [n for n in starters.NAMES if (out / n).exists()]
    if there and not args.force:
        return err(f"init {out}: {there[0]} exists (use --force to overwrite the starter "
                   "files; nothing else in the folder is touched)")
    out.mkdir(parents=True, exist_ok=True)
    for name in starters.NAMES:
        (out / name).write_text(starters.text(name))
    print(f"{out}: {', '.join(starters.NAMES)}; next:\n"
          f"  fem-hopper run {out / 'seed.toml'} --out {out / 'results' / 'seed'}\n"
          f"  fem-hopper run {out / 'wedge2d.toml'} --out {out / 'results' / 'wedge'}\n"
          f"  fem-hopper compare {out / 'compare.toml'} --out {out / 'results' / 'compare'}\n"
          f"  fem-hopper chart {out / 'sweep.toml'} --out {out / 'results' / 'chart'}",
          file=sys.stderr)
    return 0
