"""How long each model takes on the bundled examples: the record of the speed table.

Rows: the slice theory and the 1D model (400 P2 elements) on the seed case
(``examples/seed.toml``: 5 filling and 200 discharge increments to u1_bar = 300),
and the 2D wedge on the 2D example (``examples/wedge2d.toml``: 5 filling and 16
discharge increments to u1_bar = 4) on generated half meshes of the default element
size (z2 - z1)/24 and of a half and a quarter of it. Each is timed from the model's
construction to its last State (imports excluded), the best of ``--repeats`` runs;
Newton iterations count every iteration made, those of failed attempts included.

    python benchmarks/speed.py --out benchmarks/speed.csv       # about 3 minutes
    python benchmarks/speed.py --table benchmarks/speed.csv     # the docs' table
    python benchmarks/speed.py --figure benchmarks/speed.csv --png docs/figures/speed.png

Record it on a quiet machine, one BLAS thread (``OMP_NUM_THREADS=1``): the row's
seconds are wall-clock.
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import time
from pathlib import Path

from fem_hopper.case import load_case, with_overrides
from fem_hopper.run import model_for, run

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
COLUMNS = ("job", "model", "mesh", "elements", "unknowns", "increments",
           "newton_iterations", "cutbacks", "seconds", "ms_per_iteration", "completed",
           "machine")
# the 2D meshes: the default element size over this divisor
MESHES = {"h": 1, "h/2": 2, "h/4": 4}


def _counted(model):
    """The model with its Newton corrections counted (one per iteration)."""
    if model is None:
        return None
    original = model.correction

    def correction(*args, **kwargs):
        correction.calls += 1
        return original(*args, **kwargs)
    correction.calls = 0
    model.correction = correction
    return model


def _elements(model, case):
    if model is None:
        return ""
    if case.kind == "1d":
        return str(case.elements)
    return str(model.mesh.t.shape[1])


def time_run(case, h=None):
    """(seconds, model, states) of one run of ``case`` from the model's construction."""
    t0 = time.perf_counter()
    model = _counted(model_for(case, **({} if h is None else {"h": h})))
    states = [(s, cuts) for s, _, cuts in run(case, model)]
    return time.perf_counter() - t0, model, states


def row(job, case, mesh="", h=None, repeats=1):
    """One CSV row: the best of ``repeats`` runs of ``case``."""
    best = None
    for _ in range(repeats):
        seconds, model, states = time_run(case, h)
        if best is None or seconds < best[0]:
            best = (seconds, model, states)
    seconds, model, states = best
    # the theory solves no equations by Newton: no iterations, no cut-backs
    iterations = "" if model is None else model.correction.calls
    last = states[-1][0]
    return {"job": job, "model": case.kind, "mesh": mesh,
            "elements": _elements(model, case),
            "unknowns": "" if model is None else model.ndofs,
            "increments": len(states), "newton_iterations": iterations,
            "cutbacks": "" if model is None else sum(c for _, c in states),
            "seconds": f"{seconds:.3f}",
            "ms_per_iteration": f"{1e3 * seconds / iterations:.2f}" if iterations else "",
            "completed": abs(last.u1_bar - case.u1_bar_max) < 1e-9 and last.load_factor == 1,
            "machine": f"{platform.machine()}, {os.cpu_count()} cores"}


def record(meshes, repeats, discharge_steps=None):
    """Every row: theory and 1D on the seed case, the 2D example on each mesh."""
    seed = load_case(EXAMPLES / "seed.toml")
    wedge = with_overrides(load_case(EXAMPLES / "wedge2d.toml"), mesh="")
    if discharge_steps is not None:   # a quick look (the smoke test)
        seed = with_overrides(seed, discharge_steps=discharge_steps)
        wedge = with_overrides(wedge, discharge_steps=discharge_steps)
    out = [row("seed case", with_overrides(seed, kind="theory"), repeats=repeats),
           row("seed case", with_overrides(seed, kind="1d"), repeats=repeats)]
    for mesh in meshes:
        h = (wedge.z2 - wedge.z1) / 24 / MESHES[mesh]
        out.append(row("2D example", wedge, mesh, h, repeats=1))
    return out


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def table(rows):
    """The docs' table, one line a row of the record."""
    out = [("| job | model | mesh | elements | unknowns | increments | Newton iterations "
           "| cut-backs | seconds | ms per iteration |"),
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        cells = [r["job"], r["model"], r["mesh"], r["elements"], r["unknowns"],
                 r["increments"], r["newton_iterations"], r["cutbacks"],
                 f"{float(r['seconds']):.3g}", r["ms_per_iteration"]]
        cells = [str(c) or "-" for c in cells]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def figure(rows, png):
    """Seconds per Newton iteration of the 2D rows against their unknowns (log-log),
    beside every row's total seconds."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.8))
    labels = [f"{r['model']} {r['mesh']} ({r['job']})".replace("  ", " ") for r in rows]
    left.barh(labels, [float(r["seconds"]) for r in rows], color="tab:blue")
    left.set_xscale("log")
    left.set_xlabel("seconds for the whole run (log)")
    left.invert_yaxis()
    left.set_title("each model on its bundled example", fontsize=10)
    two = [r for r in rows if r["model"] == "2d"]
    x = [int(r["unknowns"]) for r in two]
    right.loglog(x, [float(r["ms_per_iteration"]) for r in two], "o-", color="tab:red",
                 label="2D wedge, P2 half meshes")
    for r, xi in zip(two, x):
        right.annotate(f"{r['mesh']}: {r['elements']} triangles",
                       (xi, float(r["ms_per_iteration"])), textcoords="offset points",
                       xytext=(6, -12), ha="left", fontsize=7)
    right.set_xlim(min(x) / 1.5, max(x) * 3)
    right.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    right.set_xlabel("unknowns")
    right.set_ylabel("ms per Newton iteration")
    right.set_title("2D: cost of one iteration (assembly, return map, solve)", fontsize=10)
    right.grid(alpha=0.3, which="both")
    right.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=110)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", help="CSV file to write")
    p.add_argument("--table", metavar="CSV", help="print the docs' table of a record")
    p.add_argument("--figure", metavar="CSV", help="draw the docs' figure of a record")
    p.add_argument("--png", default="speed.png", help="the figure's file")
    p.add_argument("--meshes", default="h,h/2,h/4", help="a comma list of h, h/2, h/4")
    p.add_argument("--repeats", type=int, default=3,
                   help="runs of the theory and 1D rows, the best kept (2D: one)")
    p.add_argument("--discharge-steps", type=int, default=None,
                   help="replace every case's discharge increments (a quick look)")
    a = p.parse_args(argv)
    if a.table:
        print(table(read(a.table)))
    elif a.figure:
        figure(read(a.figure), a.png)
    elif a.out:
        rows = record(a.meshes.split(","), a.repeats, a.discharge_steps)
        with open(a.out, "w", newline="") as f:
            w = csv.DictWriter(f, COLUMNS)
            w.writeheader()
            w.writerows(rows)
        print(table(read(a.out)))
    else:
        p.error("one of --out, --table or --figure is needed")


if __name__ == "__main__":
    main()
