"""The saw-tooth of the 2D wall pressure in steady discharge, measured.

For each case, mesh and discharge viscosity (``[solver] viscosity_2d``), a 2D
run filled and discharged to u1_bar = 60 in 60 increments, otherwise with
default settings. Over every state with 6 <= u1_bar <= 60, at the wall's P2
points with 1.2 < z_bar < 3, the ratio of sigma_n to the radial stress field's
gamma z S_n / cos(theta_w) (Jenike/Sokolovskii, ``fem_hopper.theory.radial``:
the exact rate-independent wall pressure of a fully plastic section):

* ``ratio_min``, ``ratio_max``, ``ratio_median``, ``ratio_p5``, ``ratio_p95``
  over all those states and points (the pointwise spread);
* ``roughness``: the median over the states of max |second difference| of
  sigma_n over its maximum in the window (0 for a linear profile);
* ``change_to_finer``: the largest difference of the ratio profile from the
  next finer mesh's (same case and viscosity), at u1_bar = 15, 30 and 60,
  sampled at 35 heights (linear interpolation between wall points): whether
  the pointwise profile converges under refinement;
* with ``--half``: the same run with half the viscosity, and the largest change
  of a wall segment force and of the total over the peak wall force
  (``fem_hopper.checks.half_viscosity_effect``).

    python verification/sawtooth.py --meshes h,h/2 --jobs 2 --half \
        --out verification/sawtooth.csv
    python verification/sawtooth.py --table verification/sawtooth.csv
    python verification/sawtooth.py --cases 0,1 --meshes h/4,h/8 --viscosities 0.2,0.5 \
        --jobs 2 --out fine.csv       # a finer pair, about an hour

Compression positive; sigma_n normalised by gamma z1.
"""

from __future__ import annotations

import argparse
import csv
import math
from concurrent.futures import ProcessPoolExecutor

import grid_2d
import numpy as np

from fem_hopper.case import case_from_dict
from fem_hopper.checks import half_viscosity_effect
from fem_hopper.theory.radial import radial_field

# (theta_w, mu, phi, N, psi): a steady-discharge case, with psi = 10
# beside it, the verify check 8's second case and the compare example's hopper
CASES = ((15.0, 30.0, 40.0, 5, 0.0), (15.0, 30.0, 40.0, 5, 10.0), (30.0, 30.0, 40.0, 5, 0.0),
         (30.0, 20.0, 30.0, 5, 0.0))
MESHES = ("h", "h/2", "h/4")
VISCOSITIES = (0.004, 0.05, 0.2, 0.5)
WINDOW = (1.2, 3.0)
STEADY = (6.0, 60.0)
PROFILE_STATES = (15.0, 30.0, 60.0)
PROFILE_Z = np.linspace(1.25, 2.95, 35)
COLUMNS = ("theta_w", "mu", "phi", "N", "psi", "mesh", "triangles", "viscosity_2d",
           "completed", "seconds", "states", "ratio_min", "ratio_max", "ratio_median",
           "ratio_p5", "ratio_p95", "roughness", "change_to_finer",
           "half_segment_over_peak_wall_force", "half_total_over_peak_wall_force", "stopped")


def case_for(theta_w, mu, phi, n, psi, viscosity=None, **solver):
    """The sweep's case; ``viscosity`` None keeps the model's default, ``solver`` adds
    other [solver] keys."""
    if viscosity is not None:
        solver["viscosity_2d"] = viscosity
    return case_from_dict({
        "hopper": {"theta_w": theta_w, "wall_friction": mu, "z1": 1.0, "z2": float(n)},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": phi, "psi": psi, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 60.0, "steps": 60},
        "model": {"kind": "2d"}, "solver": solver})


def radial_ratio(state, reference):
    """(z, sigma_n / (reference z)) at the wall points inside WINDOW."""
    z, s = np.asarray(state.z_bar), np.asarray(state.sigma_n_bar)
    w = (z > WINDOW[0]) & (z < WINDOW[1])
    return z[w], s[w] / (reference * z[w])


def spread(ratios, profiles):
    """The pointwise spread and roughness of a run's steady states.

    ``ratios`` are the ratio arrays of the states, ``profiles`` the sigma_n arrays
    in the window; roughness is the median over states of max |second
    difference| over the maximum.

    >>> z = np.linspace(1.2, 3.0, 10)
    >>> out = spread([np.ones(10)], [2.0 * z])
    >>> out["ratio_min"], out["ratio_max"], round(out["roughness"], 12)
    (1.0, 1.0, 0.0)
    """
    r = np.concatenate(ratios)
    rough = [np.abs(np.diff(p, 2)).max() / p.max() for p in profiles]
    return {"ratio_min": float(r.min()), "ratio_max": float(r.max()),
            "ratio_median": float(np.median(r)), "ratio_p5": float(np.percentile(r, 5)),
            "ratio_p95": float(np.percentile(r, 95)), "roughness": float(np.median(rough))}


def one(job):
    """One (case, mesh, viscosity): its CSV row and its profiles at PROFILE_STATES."""
    (tw, mu, phi, n, psi), mesh, eta, half = job
    h = grid_2d.mesh_size(n, mesh)
    case = case_for(tw, mu, phi, n, psi, eta)
    field = radial_field(tw, mu, phi)
    reference = field.sigma_n_over_gamma_z / math.cos(math.radians(tw))
    model, runs, seconds, stopped = grid_2d.run_case(case, h)
    steady = [s for s, _ in runs if s.stage == "discharge" and STEADY[0] <= s.u1_bar <= STEADY[1]]
    out = {"theta_w": tw, "mu": mu, "phi": phi, "N": n, "psi": psi, "mesh": mesh,
           "triangles": model.mesh.t.shape[1], "viscosity_2d": eta, "completed": not stopped,
           "seconds": round(seconds, 1), "states": len(steady), "stopped": stopped}
    profiles = {}
    if steady:
        pairs = [radial_ratio(s, reference) for s in steady]
        out.update(spread([r for _, r in pairs], [r * reference * z for z, r in pairs]))
        for s, (z, r) in zip(steady, pairs):
            if round(s.u1_bar, 9) in PROFILE_STATES:
                profiles[round(s.u1_bar, 9)] = np.interp(PROFILE_Z, z, r)
    if half and not stopped:
        change = half_viscosity_effect(case, model, grid_2d.segments(case, runs))
        if "half_run_failed" in change:
            out["stopped"] = "the half-viscosity run: " + change["half_run_failed"]
        else:
            out["half_segment_over_peak_wall_force"] = change["segment_change_over_peak_wall_force"]
            out["half_total_over_peak_wall_force"] = change["total_change_over_peak_wall_force"]
    return out, profiles


def _fmt(v):
    return f"{v:.4g}" if isinstance(v, float) else v


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def table(rows):
    """The docs' table: one line per case, mesh and viscosity."""
    def pct(r, k):
        return f"{100 * float(r[k]):.2f} %" if r.get(k) else "-"

    header = ("| case theta_w/mu/phi/N/psi | mesh (triangles) | viscosity_2d | sigma_n / radial: "
              "min - max (median) | 5 - 95 % | roughness | change to finer mesh | half: segment "
              "/ total over peak wall force |")
    out = [header, "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        name = "/".join(f"{float(r[k]):g}" for k in ("theta_w", "mu", "phi", "N", "psi"))
        if r["completed"] != "True":
            where = r["stopped"].split(": ")[0]
            out.append(f"| {name} | {r['mesh']} ({r['triangles']}) | {float(r['viscosity_2d']):g}"
                       f" | stopped ({where}) | | | | |")
            continue
        fin = f"{float(r['change_to_finer']):.3f}" if r["change_to_finer"] else "-"
        out.append(
            f"| {name} | {r['mesh']} ({r['triangles']}) | {float(r['viscosity_2d']):g} | "
            f"{float(r['ratio_min']):.2f} - {float(r['ratio_max']):.2f} "
            f"({float(r['ratio_median']):.3f}) | {float(r['ratio_p5']):.2f} - "
            f"{float(r['ratio_p95']):.2f} | {float(r['roughness']):.3f} | {fin} | "
            f"{pct(r, 'half_segment_over_peak_wall_force')} / "
            f"{pct(r, 'half_total_over_peak_wall_force')} |")
    return "\n".join(out)


def sweep_parser(description, meshes):
    """The arguments of the sweep."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--out", help="CSV file to write")
    p.add_argument("--table", metavar="CSV", help="print the docs' table of a CSV")
    p.add_argument("--meshes", default=",".join(meshes), help="of h, h/2, h/4, h/8")
    p.add_argument("--cases", default=",".join(str(i) for i in range(len(CASES))),
                   help="indices into CASES")
    return p


def main(argv=None):
    p = sweep_parser(__doc__.split("\n")[0], MESHES)
    p.add_argument("--viscosities", default=",".join(f"{v:g}" for v in VISCOSITIES))
    p.add_argument("--half", action="store_true",
                   help="also run with half the viscosity (h and h/2 only)")
    p.add_argument("--jobs", type=int, default=1)
    a = p.parse_args(argv)
    if a.table:
        print(table(read_rows(a.table)))
        return
    if not a.out:
        p.error("--out CSV is needed to run")
    meshes = a.meshes.split(",")
    etas = [float(v) for v in a.viscosities.split(",")]
    cases = [CASES[int(i)] for i in a.cases.split(",")]
    jobs = [(c, m, eta, a.half and m in ("h", "h/2")) for c in cases for m in meshes
            for eta in etas]
    with ProcessPoolExecutor(a.jobs) as pool:
        results = list(pool.map(one, jobs))
    by_key = {(job[0], job[1], job[2]): res for job, res in zip(jobs, results)}
    for (c, m, eta), (row, prof) in by_key.items():
        finer = meshes[meshes.index(m) + 1] if meshes.index(m) + 1 < len(meshes) else None
        other = by_key.get((c, finer, eta), (None, {}))[1] if finer else {}
        common = sorted(set(prof) & set(other))
        if common:
            row["change_to_finer"] = max(float(np.abs(prof[k] - other[k]).max()) for k in common)
    with open(a.out, "w", newline="") as f:
        w = csv.DictWriter(f, COLUMNS, lineterminator="\n")
        w.writeheader()
        for row, _ in results:
            w.writerow({k: _fmt(row.get(k, "")) for k in COLUMNS})
    print(table(read_rows(a.out)))


if __name__ == "__main__":
    main()
