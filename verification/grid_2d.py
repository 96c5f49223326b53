"""Does the 2D wedge run to the end with default settings? The robustness grid.

Every row is a 2D case with **no [solver] keys** (what a user runs), filled and
then discharged to ``u1_bar_max = 60`` in 60 increments. The grid:

* all 48 material rows on the default mesh (``fem-hopper mesh``'s h):
  theta_w 15 and 30; wall (mu 10 full, mu 20 full, mu = phi regularised);
  phi 30 and 40; N 5 and 15; psi 0 and 10;
* a half fraction of them (8 rows, every level of every factor present) on the
  h/2 and h/4 meshes (up to 8064 triangles) and on a gmsh mesh
  (``meshes/make_wedge_gmsh.py``; needs gmsh).

For each row: whether it completed, the u1_bar reached, increments, cut-backs,
Newton iterations and seconds, the lowest wall pressure (``sigma_n_min_bar``), the
increments the viscosity homotopy reached after the cut-backs and those relaxed at
their load, the increments whose last Newton
iteration still changed the contact set, the linear solver that ``auto`` chose
(pardiso where the ``fast`` extra is installed), and with ``--half`` the same run
with half the discharge viscosity and the largest change of a wall segment force
against the peak wall force of the run, against the largest segment force, of the
total, and of each segment's envelope (its largest force over the run).

    python verification/grid_2d.py --out grid.csv            # default mesh rows
    python verification/grid_2d.py --meshes all --half --jobs 2 --out grid.csv
    python verification/grid_2d.py --table grid.csv           # the docs' table

The shipped ``verification/grid_2d.csv`` is ``--meshes h,h/2 --half`` followed by the
h/4 and gmsh rows (``--meshes h/4,gmsh``, without the half-viscosity runs, which would
double their time).

Compression positive; wall forces normalised by gamma z1^2.
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import itertools
import json
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from fem_hopper.case import case_from_dict
from fem_hopper.checks import half_viscosity_effect, segment_normal_forces
from fem_hopper.errors import SolverError
from fem_hopper.run import check_case, model_for, run

WALLS = (("10 full", 10.0, "full"), ("20 full", 20.0, "full"), ("phi reg", None, "regularised"))
FACTORS = {"theta_w": (15.0, 30.0), "wall": WALLS, "phi": (30.0, 40.0), "N": (5, 15),
           "psi": (0.0, 10.0)}
U1_BAR_MAX, STEPS = 60.0, 60
COLUMNS = ("mesh", "theta_w", "mu", "wall_law", "phi", "N", "psi", "triangles", "completed",
           "u1_bar_reached", "increments", "cutbacks", "iterations", "seconds", "sigma_n_min_bar",
           "viscous_walks", "relaxed_increments",
           "unsettled_increments", "linear_solver", "stopped",
           "half_segment_over_peak_wall_force", "half_segment_over_peak_segment_force",
           "half_total_over_peak_wall_force", "half_envelope_over_peak_wall_force")


_HALF = {"segment_change_over_peak_wall_force": "half_segment_over_peak_wall_force",
         "segment_change_over_peak_segment_force": "half_segment_over_peak_segment_force",
         "total_change_over_peak_wall_force": "half_total_over_peak_wall_force",
         "envelope_change_over_peak_wall_force": "half_envelope_over_peak_wall_force"}


def material_rows():
    """The 48 rows of the full factorial, as dicts."""
    return [dict(zip(FACTORS, v)) for v in itertools.product(*FACTORS.values())]


def half_fraction(rows):
    """8 of the 48: a 2^(5-2)-like fraction, every level of every factor present."""
    keep = []
    for r in rows:
        a = FACTORS["theta_w"].index(r["theta_w"])
        b = FACTORS["phi"].index(r["phi"])
        c = FACTORS["N"].index(r["N"])
        d = FACTORS["psi"].index(r["psi"])
        w = FACTORS["wall"].index(r["wall"])
        # psi = theta_w xor phi xor N; the wall level cycles with (theta_w, phi)
        if d == (a ^ b ^ c) and w == (a + 2 * b + c) % 3:
            keep.append(r)
    return keep


def case_dict(row, solver=None, u1_bar_max=U1_BAR_MAX, steps=STEPS):
    _, mu, law = row["wall"]
    mu = row["phi"] if mu is None else mu
    d = {"hopper": {"theta_w": row["theta_w"], "wall_friction": mu, "z1": 1.0,
                    "z2": float(row["N"])},
         "material": {"E": 1.0, "nu": 1 / 3, "phi": row["phi"], "psi": row["psi"], "c": 0.0,
                      "gamma": 1.0},
         "discharge": {"u1_bar_max": u1_bar_max, "steps": steps,
                       "record": [u1_bar_max / 4, u1_bar_max / 2, u1_bar_max]},
         "model": {"kind": "2d", "wall_law": law}}
    if solver:
        d["solver"] = solver
    return d


GMSH_SCRIPT = Path(__file__).resolve().parents[1] / "meshes" / "make_wedge_gmsh.py"


def _gmsh_mesh(row, folder):
    """A gmsh mesh of the row's hopper (about 2k triangles), or None without gmsh.

    Made by the gmsh script in a process of its own: gmsh loaded into this one
    changes MKL's round-off, and so Pardiso's answers (by 5e-13 of sigma_n on a
    test wedge), which a non-associated increment can turn into another branch."""
    if importlib.util.find_spec("gmsh") is None:
        return None
    path = Path(folder) / f"gmsh_t{row['theta_w']:g}_N{row['N']}.msh"
    if not path.exists():
        subprocess.run([sys.executable, str(GMSH_SCRIPT), "--theta-w", str(row["theta_w"]),
                        "--z1", "1", "--z2", str(float(row["N"])), "--h",
                        str((row["N"] - 1) / 48), "-o", str(path)],
                       check=True, capture_output=True)
    return path


def run_case(case, h):
    """(model, [(State, cut-backs)], seconds, stopped) of one run of ``case`` on the
    mesh of size h (None: the default); stopped is "" when it completed."""
    model = model_for(case, h=h)
    t0 = time.perf_counter()
    states, stopped = [], ""
    try:
        for s, _, cuts in run(case, model):
            states.append((s, cuts))
    except SolverError as exc:
        stopped = f"{exc.where}: {exc}"
    return model, states, time.perf_counter() - t0, stopped


def segments(case, states):
    """u1_bar -> N_bar of the 10 segments, for every state."""
    return {round(s.u1_bar, 9): segment_normal_forces(case, s) for s, _ in states}


def mesh_size(n, mesh):
    """The element size of the named mesh "h", "h/2", "h/4" or "h/8" of a case with
    N = z2/z1 (z1 = 1): None for "h" (the model's default, (z2 - z1)/24), else that
    default halved once, twice or three times."""
    if mesh == "h":
        return None
    return (n - 1) / 24 / {"h/2": 2, "h/4": 4, "h/8": 8}[mesh]


def run_columns(model, states, seconds, stopped):
    """The columns of one :func:`run_case` run that every robustness study writes:
    triangles, completed, u1_bar reached, increments, cut-backs, Newton iterations,
    seconds, the lowest wall pressure of any state (the wall never pulls: >= -1e-3),
    the increments the viscosity homotopy reached after the cut-backs and those
    relaxed at their load, and why it stopped."""
    last = states[-1][0] if states else None
    return {"triangles": model.mesh.t.shape[1], "completed": not stopped,
            "u1_bar_reached": last.u1_bar if last else 0.0, "increments": len(states),
            "cutbacks": sum(c for _, c in states),
            "iterations": sum(s.iterations for s, _ in states), "seconds": round(seconds, 2),
            "sigma_n_min_bar": min((float(np.nanmin(s.sigma_n_bar)) for s, _ in states),
                                   default=float("nan")),
            "viscous_walks": sum(s.viscous_walk for s, _ in states),
            "relaxed_increments": sum(s.relaxation_steps > 0 for s, _ in states),
            "stopped": stopped}


def row_name(mesh, row):
    """A row's name in file names: mesh_theta_wall_phi_N_psi ("h-2_30_20full_40_5_0")."""
    wall = row["wall"][0].replace(" ", "")
    return (f"{mesh.replace('/', '-')}_{row['theta_w']:g}_{wall}_{row['phi']:g}_{row['N']}_"
            f"{row['psi']:g}")


def save_forces(folder, name, case, states):
    """``folder/name.json``: {u1_bar: [N_bar of the 10 wall segments]} of every state
    of a run (compression positive, per gamma z1^2), for comparing runs afterwards."""
    if folder is None:
        return
    data = {repr(k): v.tolist() for k, v in segments(case, states).items()}
    Path(folder).mkdir(parents=True, exist_ok=True)
    (Path(folder) / f"{name}.json").write_text(json.dumps(data))


def one_row(job):
    """Run one grid row; returns its CSV row as a dict."""
    row, mesh, folder, half, solver, forces, (u1_bar_max, steps) = job
    d = case_dict(row, solver, u1_bar_max, steps)
    h = None
    if mesh == "gmsh":
        path = _gmsh_mesh(row, folder)
        if path is None:
            return None
        d["model"]["mesh"] = str(path)
    elif mesh != "h":
        h = mesh_size(row["N"], mesh)
    case = case_from_dict(d)
    check_case(case)
    model, states, seconds, stopped = run_case(case, h)
    save_forces(forces, row_name(mesh, row), case, states)
    out = {"mesh": mesh, "theta_w": row["theta_w"], "mu": case.wall_friction,
           "wall_law": case.wall_law, "phi": row["phi"], "N": row["N"], "psi": row["psi"],
           **run_columns(model, states, seconds, stopped),
           # increments whose last Newton iteration still changed the contact set
           "unsettled_increments": sum(not s.contact_settled for s, _ in states),
           # auto takes pardiso on the larger meshes where the fast extra is installed
           "linear_solver": model.solver.name}
    if half and not stopped:
        change = half_viscosity_effect(case, model, segments(case, states))
        if "half_run_failed" in change:
            out["stopped"] = "the half-viscosity run: " + change["half_run_failed"]
        else:
            for key, column in _HALF.items():
                out[column] = f"{change[key]:.3e}"
    return out


def read_rows(path):
    """The rows of a grid CSV as dicts (strings as written)."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def summary_table(rows):
    """The docs' table: one line per mesh, from the grid CSV's rows."""
    def num(r, k):
        return float(r[k]) if r.get(k) not in ("", "nan", None) else float("nan")

    header = ("| mesh | rows | completed | triangles | increments (max) | cut-backs (all) | "
              "seconds (all / max) | min sigma_n_bar | homotopy / relaxed "
              "| half viscosity: segment / peak wall force (max) | rows within 1 % | "
              "envelope / peak wall force (max) | total / peak wall force (max) |")
    out = [header, "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for mesh in ("h", "h/2", "h/4", "gmsh"):
        rs = [r for r in rows if r["mesh"] == mesh]
        if not rs:
            continue
        tri = [int(r["triangles"]) for r in rs]
        done = sum(r["completed"] == "True" for r in rs)
        rec = " / ".join(str(sum(int(r[k]) for r in rs))
                         for k in ("viscous_walks", "relaxed_increments"))
        half = [num(r, "half_segment_over_peak_wall_force") for r in rs
                if r.get("half_segment_over_peak_wall_force")]
        env = [num(r, "half_envelope_over_peak_wall_force") for r in rs
               if r.get("half_envelope_over_peak_wall_force")]
        tot = [num(r, "half_total_over_peak_wall_force") for r in rs
               if r.get("half_total_over_peak_wall_force")]
        cells = (f"{100 * max(half):.2f} % | {sum(h < 0.01 for h in half)} of {len(half)} | "
                 f"{100 * max(env):.2f} % | {100 * max(tot):.2f} %" if half
                 else "- | - | - | -")
        seconds = [num(r, "seconds") for r in rs]
        out.append(f"| {mesh} | {len(rs)} | {done} | {min(tri)}-{max(tri)} | "
                   f"{max(int(r['increments']) for r in rs)} | "
                   f"{sum(int(r['cutbacks']) for r in rs)} | "
                   f"{sum(seconds):.0f} / {max(seconds):.0f} | "
                   f"{min(num(r, 'sigma_n_min_bar') for r in rs):.1e} | {rec} | {cells} |")
    return "\n".join(out)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", help="CSV file to write")
    p.add_argument("--table", metavar="CSV", help="print the README's table of a grid CSV")
    p.add_argument("--meshes", default="h",
                   help="h | all (h, h/2, h/4, gmsh) | a comma list of those")
    p.add_argument("--half", action="store_true",
                   help="also run with half the viscosity")
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--forces", metavar="DIR",
                   help="also write each row's segment forces of every state to DIR/ROW.json")
    p.add_argument("--first", type=int, default=None, metavar="N",
                   help="only the first N rows of each mesh (a quick look)")
    p.add_argument("--u1-bar-max", type=float, default=U1_BAR_MAX,
                   help=f"the discharge's end (default {U1_BAR_MAX:g}, the grid's)")
    p.add_argument("--steps", type=int, default=STEPS,
                   help=f"its increments (default {STEPS}, the grid's)")
    p.add_argument("--solver", action="append", default=[], metavar="KEY=VALUE",
                   help="a [solver] setting for every row (default: none, as users run)")
    a = p.parse_args(argv)
    solver = {k: float(v) for k, v in (x.split("=") for x in a.solver)}
    if a.table:
        print(summary_table(read_rows(a.table)))
        return
    if not a.out:
        p.error("--out CSV is needed to run the grid")
    rows = material_rows()
    jobs = []
    with tempfile.TemporaryDirectory() as folder:
        meshes = ["h", "h/2", "h/4", "gmsh"] if a.meshes == "all" else a.meshes.split(",")
        for mesh in meshes:
            for r in (rows if mesh == "h" else half_fraction(rows))[:a.first]:
                jobs.append((r, mesh, folder, a.half, solver, a.forces, (a.u1_bar_max, a.steps)))
        if "gmsh" in meshes:   # write the gmsh meshes once, before the pool
            for r in half_fraction(rows):
                _gmsh_mesh(r, folder)
        with open(a.out, "w", newline="") as f:
            w = csv.DictWriter(f, COLUMNS)
            w.writeheader()
            with ProcessPoolExecutor(a.jobs) as pool:
                for out in pool.map(one_row, jobs):
                    if out is None:
                        continue
                    w.writerow(out)
                    f.flush()
                    print(" ".join(f"{k}={out.get(k, '')}" for k in COLUMNS), flush=True)


if __name__ == "__main__":
    main()
