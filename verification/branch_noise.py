"""Is the half-viscosity change of a 2D run's segment forces a rate effect, or noise?

Every row of the robustness grid (``grid_2d.py``: default settings, u1_bar to
60 in 60 increments) is run once as it is and then four times more:

* ``half``: the discharge viscosity times 0.5 (the criterion's run);
* ``minus1``, ``plus1``: the viscosity times 0.99 and 1.01;
* ``steps2``: the same viscosity, 120 increments instead of 60 (the
  pseudo-time u1 discretised twice as finely, which is no change of the model).

For each second run: the largest change of a wall segment force, of the total and
of a segment's envelope (its largest force over the run) over the peak wall force
(``fem_hopper.checks.force_change``), with the u1_bar and segment where the segment
change is largest.

Why: a rate effect is a smooth function of the viscosity, so a 1 % change of it
moves the loads by about a fiftieth of what halving it does (``noise_ratio``, the
larger 1 % change over the half change, is then about 0.02; a test checks the
measure reads so on a smooth synthetic effect). Where a 1 % change moves a
segment force as much as halving does, the change is not the viscosity's effect
but the choice between the solutions of a non-unique increment (perfectly
plastic, non-associated flow), which any perturbation makes; no viscosity small
enough to leave the loads alone can make it smaller than that noise.

    python verification/branch_noise.py --jobs 2 --out verification/branch_noise.csv
    python verification/branch_noise.py --table verification/branch_noise.csv

Compression positive; wall forces normalised by gamma z1^2.
"""

from __future__ import annotations

import argparse
import csv
from concurrent.futures import ProcessPoolExecutor

import grid_2d

from fem_hopper import checks
from fem_hopper.case import case_from_dict
from fem_hopper.checks import CRITERION, force_change
from fem_hopper.run import check_case
from fem_hopper.wedge.regularisation import VISCOSITY_2D

# (name, factor on the viscosity, factor on the increments)
VARIANTS = (("half", 0.5, 1), ("minus1", 0.99, 1), ("plus1", 1.01, 1), ("steps2", 1.0, 2))
MEASURES = (("segment", "segment_change_over_peak_wall_force"),
            ("total", "total_change_over_peak_wall_force"),
            ("envelope", "envelope_change_over_peak_wall_force"),
            ("at_u1_bar", "at_u1_bar"), ("at_segment", "segment"))
COLUMNS = (("mesh", "theta_w", "mu", "wall_law", "phi", "N", "psi", "triangles", "completed",
            "seconds")
           + tuple(f"{v}_{m}" for v, _, _ in VARIANTS for m, _ in MEASURES)
           + ("noise_ratio", "stopped"))


def noise_ratio(half, minus1, plus1):
    """The larger 1 % change of a segment force over the half-viscosity change:
    about 0.02 for a smooth rate effect, about 1 where the change is noise."""
    return checks.noise_ratio(half, max(minus1, plus1))


def _forces(row, mesh, viscosity_factor, steps_factor, discharge):
    """(triangles, u1_bar -> segment N_bar, seconds, stopped) of one run of a grid row,
    discharged to ``discharge`` = (u1_bar_max, steps) with its steps times steps_factor."""
    solver = ({"viscosity_2d": viscosity_factor * VISCOSITY_2D}
              if viscosity_factor != 1.0 else None)
    u1_bar_max, steps = discharge
    d = grid_2d.case_dict(row, solver, u1_bar_max, steps * steps_factor)
    h = grid_2d.mesh_size(row["N"], mesh)
    case = case_from_dict(d)
    check_case(case)
    model, states, seconds, stopped = grid_2d.run_case(case, h)
    return model.mesh.t.shape[1], grid_2d.segments(case, states), seconds, stopped


def one_row(job):
    """The base run of one grid row and its four variants; its CSV row as a dict."""
    row, mesh, discharge = job
    triangles, base, seconds, stopped = _forces(row, mesh, 1.0, 1, discharge)
    _, mu, law = row["wall"]
    out = {"mesh": mesh, "theta_w": row["theta_w"], "mu": row["phi"] if mu is None else mu,
           "wall_law": law, "phi": row["phi"], "N": row["N"], "psi": row["psi"],
           "triangles": triangles, "completed": not stopped, "seconds": round(seconds, 2),
           "stopped": stopped}
    if stopped:
        return out
    for name, fv, fs in VARIANTS:
        _, other, _, why = _forces(row, mesh, fv, fs, discharge)
        if why:
            out["stopped"] += f"{name}: {why}; "
            continue
        change = force_change(base, other)
        for m, key in MEASURES:
            v = change[key]
            out[f"{name}_{m}"] = f"{v:.3e}" if m in ("segment", "total", "envelope") else v
    if all(f"{v}_segment" in out for v in ("half", "minus1", "plus1")):
        ratio = noise_ratio(*(float(out[f"{v}_segment"]) for v in ("half", "minus1", "plus1")))
        out["noise_ratio"] = f"{ratio:.3f}"
    return out


read_rows = grid_2d.read_rows


def table(rows):
    """The docs' table: every row whose half-viscosity change fails the criterion,
    then one line for the rows that meet it."""
    def pct(r, k):
        return f"{100 * float(r[k]):.2f} %" if r.get(k) else "-"

    head = ("| row theta_w/mu/phi/N/psi | mesh | half: segment (u1_bar, segment) | "
            "x 0.99 | x 1.01 | 2x increments | noise ratio | half: total |")
    out = [head, "|---|---|---|---|---|---|---|---|"]
    done = [r for r in rows if r.get("half_segment")]
    fail = [r for r in done if float(r["half_segment"]) >= CRITERION]
    for r in fail:
        name = "/".join(f"{float(r[k]):g}" for k in ("theta_w", "mu", "phi", "N", "psi"))
        where = f"{float(r['half_at_u1_bar']):g}, {r['half_at_segment']}"
        out.append(f"| {name} ({r['wall_law']}) | {r['mesh']} | {pct(r, 'half_segment')} "
                   f"({where}) | {pct(r, 'minus1_segment')} | {pct(r, 'plus1_segment')} | "
                   f"{pct(r, 'steps2_segment')} | {float(r['noise_ratio']):.2f} | "
                   f"{pct(r, 'half_total')} |")
    rest = [r for r in done if float(r["half_segment"]) < CRITERION]
    if rest:
        def worst(k):
            return f"{100 * max(float(r[k]) for r in rest if r.get(k)):.2f} %"
        out.append(f"| the other {len(rest)} rows (max) | | {worst('half_segment')} | "
                   f"{worst('minus1_segment')} | {worst('plus1_segment')} | "
                   f"{worst('steps2_segment')} | | {worst('half_total')} |")
    return "\n".join(out)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", help="CSV file to write")
    p.add_argument("--table", metavar="CSV", help="print the docs' table of a CSV")
    p.add_argument("--meshes", default="h", help="a comma list of h, h/2, h/4")
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--first", type=int, default=None, metavar="N",
                   help="only the first N rows of each mesh (a quick look)")
    p.add_argument("--u1-bar-max", type=float, default=grid_2d.U1_BAR_MAX,
                   help=f"the discharge's end (default {grid_2d.U1_BAR_MAX:g}, the grid's)")
    p.add_argument("--steps", type=int, default=grid_2d.STEPS,
                   help=f"its increments (default {grid_2d.STEPS}, the grid's)")
    a = p.parse_args(argv)
    if a.table:
        print(table(read_rows(a.table)))
        return
    if not a.out:
        p.error("--out CSV is needed to run the study")
    rows = grid_2d.material_rows()
    jobs = [(r, mesh, (a.u1_bar_max, a.steps)) for mesh in a.meshes.split(",")
            for r in (rows if mesh == "h" else grid_2d.half_fraction(rows))[:a.first]]
    with open(a.out, "w", newline="") as f:
        w = csv.DictWriter(f, COLUMNS)
        w.writeheader()
        with ProcessPoolExecutor(a.jobs) as pool:
            for out in pool.map(one_row, jobs):
                w.writerow(out)
                f.flush()
                print(" ".join(f"{k}={out.get(k, '')}" for k in COLUMNS[:7] + COLUMNS[10:11]
                               + ("noise_ratio",)), flush=True)


if __name__ == "__main__":
    main()
