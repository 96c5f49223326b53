"""How far do the 2D wedge's wall segment forces move on a mesh of half the element size?

The robustness grid (``grid_2d.py --forces DIR``) keeps every row's segment forces of
every recorded state. For each row of its half fraction that ran on two meshes, one
the other's element size halved (h and h/2, h/2 and h/4), this compares the two runs as
``--check-mesh`` does (``fem_hopper.checks.force_change``): the largest change of a
wall segment force, of the total and of a segment's envelope (its largest force over
the run), over the coarse run's peak wall force, with the u1_bar and segment where the
segment change is largest. Beside it, the coarse row's branch noise from
``branch_noise.csv`` (the larger segment change of its 1 % viscosity and twice-the-
increments controls), because a mesh change cannot be measured finer than the
run-to-run noise of a non-unique increment.

The largest changes on the default mesh h are what ``fem-hopper check`` quotes for
the default 2D mesh density (``fem_hopper.checks.mesh.DEFAULT_MESH_EFFECT``; a test
keeps the two equal).

    python verification/grid_2d.py --meshes h,h/2 --half --forces forces --out grid.csv
    python verification/mesh_effect.py --forces forces --noise verification/branch_noise.csv \\
        --out verification/mesh_effect.csv
    python verification/mesh_effect.py --table verification/mesh_effect.csv

Compression positive; wall forces normalised by gamma z1^2.
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import grid_2d
import numpy as np

from fem_hopper.checks import force_change

PAIRS = (("h", "h/2"), ("h/2", "h/4"))
KEYS = ("theta_w", "mu", "wall_law", "phi", "N", "psi")
MEASURES = (("segment", "segment_change_over_peak_wall_force"),
            ("total", "total_change_over_peak_wall_force"),
            ("envelope", "envelope_change_over_peak_wall_force"),
            ("at_u1_bar", "at_u1_bar"), ("at_segment", "segment"))
COLUMNS = ("coarse", "fine", *KEYS, *(m for m, _ in MEASURES), "states_compared",
           "coarse_branch_noise")


def _forces(path):
    return {float(k): np.asarray(v) for k, v in json.loads(path.read_text()).items()}


def _noise(rows, mesh, row):
    """The coarse row's branch noise: its larger control's segment change."""
    for r in rows:
        if r["mesh"] == mesh and all(float(r[k]) == float(row[k]) for k in
                                     ("theta_w", "phi", "N", "psi")) \
                and r["wall_law"] == row["wall"][2] and _mu(r, row):
            return max(float(r[f"{v}_segment"]) for v in ("minus1", "plus1", "steps2"))
    return None


def _mu(r, row):
    mu = row["wall"][1]
    return float(r["mu"]) == (row["phi"] if mu is None else mu)


def rows_of(forces, noise_rows):
    """One CSV row per half-fraction row and mesh pair whose two force files exist."""
    out = []
    for row in grid_2d.half_fraction(grid_2d.material_rows()):
        for coarse, fine in PAIRS:
            a, b = (Path(forces) / f"{grid_2d.row_name(m, row)}.json" for m in (coarse, fine))
            if not (a.exists() and b.exists()):
                continue
            change = force_change(_forces(a), _forces(b))
            noise = _noise(noise_rows, coarse, row)
            mu = row["wall"][1]
            out.append({"coarse": coarse, "fine": fine, "theta_w": row["theta_w"],
                        "mu": row["phi"] if mu is None else mu, "wall_law": row["wall"][2],
                        "phi": row["phi"], "N": row["N"], "psi": row["psi"],
                        **{m: (f"{change[k]:.4e}" if m in ("segment", "total", "envelope")
                               else change[k]) for m, k in MEASURES},
                        "states_compared": change["states_compared"],
                        "coarse_branch_noise": "" if noise is None else f"{noise:.4e}"})
    return out


def largest(rows, coarse, measure):
    """The largest ``measure`` change of the rows whose coarse mesh is ``coarse``."""
    return max(float(r[measure]) for r in rows if r["coarse"] == coarse)


def table(rows):
    """The docs' table: one line per mesh pair."""
    out = [("| meshes | rows | segment / peak wall force (max) | envelope (max) | "
           "total (max) | rows whose segment change is within their branch noise |"),
           "|---|---|---|---|---|---|"]
    for coarse, fine in PAIRS:
        rs = [r for r in rows if r["coarse"] == coarse]
        if not rs:
            continue
        within = [r for r in rs if r["coarse_branch_noise"]
                  and float(r["segment"]) <= float(r["coarse_branch_noise"])]
        noted = sum(bool(r["coarse_branch_noise"]) for r in rs)
        out.append(f"| {coarse} -> {fine} | {len(rs)} | "
                   f"{100 * largest(rs, coarse, 'segment'):.2f} % | "
                   f"{100 * largest(rs, coarse, 'envelope'):.2f} % | "
                   f"{100 * largest(rs, coarse, 'total'):.2f} % | {len(within)} of {noted} |")
    return "\n".join(out)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--forces", metavar="DIR", help="grid_2d.py's --forces folder")
    p.add_argument("--noise", metavar="CSV", help="branch_noise.py's CSV")
    p.add_argument("--out", help="CSV file to write")
    p.add_argument("--table", metavar="CSV", help="print the docs' table of a CSV")
    a = p.parse_args(argv)
    if a.table:
        print(table(grid_2d.read_rows(a.table)))
        return 0
    if not (a.forces and a.noise and a.out):
        p.error("--forces DIR, --noise CSV and --out CSV are needed to measure")
    rows = rows_of(a.forces, grid_2d.read_rows(a.noise))
    if not rows:
        p.error(f"--forces {a.forces}: no row has force files on two meshes")
    with open(a.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    print(table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
