"""Micro-rotations against the saw-tooth: the 2D wall pressure with an internal length.

The cases of ``verification/sawtooth.py`` (N = 5, filled and discharged to
u1_bar = 60 in 60 increments, default settings otherwise: the discharge
viscosity 0.004 included), each with ``[solver] cosserat_length_2d`` = l / z1
(:mod:`fem_hopper.wedge.cosserat`) on the meshes h, h/2 and h/4 of that
sweep. Over every state with 6 <= u1_bar <= 60:

* ``ratio_*`` and ``roughness``: the pointwise spread of sigma_n against the
  radial stress field over 1.2 < z_bar < 3, as in ``sawtooth.py`` (l = 0 is that
  sweep's viscosity-0.004 row);
* ``change_to_finer``: the largest change of that ratio profile to the next finer
  mesh, at u1_bar 15, 30 and 60 (as in ``sawtooth.py``);
* ``segment_change_to_finer``: the largest change of a segment wall force
  (``wall_forces.csv``'s N_bar, segments 2-10: segment 1 holds the singular
  outlet corner) to the next finer mesh over the largest segment force, every
  state with u1_bar in 0 (end of filling), 15, 30, 60;
* ``half_length_segment_change``: the same against the run with l / 2 on the
  same mesh (the size effect of the length; empty where l / 2 was not run);
* ``radial_segment_min``, ``radial_segment_max``: each steady state's mean wall
  pressure of segments 2-5 (z_bar 1.4-3) over the radial stress field's
  gamma z S_n / cos(theta_w) at the segment's middle (the exact rate-independent
  value for a fully plastic section; cases 15/30/40, whose section there is
  fully plastic);
* ``total_N_bar``: the total wall force at u1_bar = 60.

    python verification/cosserat.py --meshes h,h/2 --cases 0,1 --out verification/cosserat.csv
    python verification/cosserat.py --table verification/cosserat.csv

The shipped CSV is that command's (re-run in session 16, after the held micro-rotations
left the solve to the displacements; the bounded skew stress acting from the end of
filling): the two 15/30/40 cases on h and h/2. The h/4 runs and the 30 deg cases
of session 13's elastic sweep were not re-run (an h/4 run took over 30 minutes with the
machine shared: its filling is now the classical model's).

Compression positive; sigma_n normalised by gamma z1, forces by gamma z1^2.
"""

from __future__ import annotations

import csv
import math
from concurrent.futures import ProcessPoolExecutor

import grid_2d
import numpy as np
import sawtooth

from fem_hopper.regularisation import segment_normal_forces
from fem_hopper.theory.radial import radial_field
from fem_hopper.wall_forces import segment_mean_pressure

LENGTHS = (0.0125, 0.025, 0.05)
MESHES = ("h", "h/2", "h/4")
FORCE_STATES = (0.0, 15.0, 30.0, 60.0)
RADIAL_SEGMENTS = slice(1, 5)     # segments 2-5: z_bar 1.4-3.0 when N = 5
COLUMNS = ("theta_w", "mu", "phi", "N", "psi", "mesh", "triangles", "cosserat_length_2d",
           "completed", "seconds", "increments", "cutbacks", "states", "ratio_min",
           "ratio_max", "ratio_median", "ratio_p5", "ratio_p95", "roughness",
           "change_to_finer", "segment_change_to_finer", "half_length_segment_change",
           "radial_segment_min", "radial_segment_max", "total_N_bar", "stopped")


def case_for(theta_w, mu, phi, n, psi, length):
    """sawtooth.py's case with the default viscosity and the micro-rotation length."""
    return sawtooth.case_for(theta_w, mu, phi, n, psi, cosserat_length_2d=length)


def segment_change(a, b):
    """Largest |N_a - N_b| over segments 2-10 and the states both have, over max N_b."""
    common = sorted(set(a) & set(b))
    if not common:
        return None
    return max(float(np.abs(a[k][1:] - b[k][1:]).max() / np.abs(b[k]).max()) for k in common)


def one(job):
    """One (case, mesh, length): its CSV row, ratio profiles and segment forces."""
    (tw, mu, phi, n, psi), mesh, length = job
    h = grid_2d.mesh_size(n, mesh)
    case = case_for(tw, mu, phi, n, psi, length)
    field = radial_field(tw, mu, phi)
    reference = field.sigma_n_over_gamma_z / math.cos(math.radians(tw))
    model, runs, seconds, stopped = grid_2d.run_case(case, h)
    steady = [s for s, _ in runs if s.stage == "discharge"
              and sawtooth.STEADY[0] <= s.u1_bar <= sawtooth.STEADY[1]]
    out = {"theta_w": tw, "mu": mu, "phi": phi, "N": n, "psi": psi, "mesh": mesh,
           "triangles": model.mesh.t.shape[1], "cosserat_length_2d": length,
           "completed": not stopped, "seconds": round(seconds, 1), "increments": len(runs),
           "cutbacks": sum(c for _, c in runs), "states": len(steady), "stopped": stopped}
    profiles, forces = {}, {}
    # the end of filling is the last filling state (u1_bar = 0)
    for s, _ in runs:
        if round(s.u1_bar, 9) in FORCE_STATES:
            forces[round(s.u1_bar, 9)] = segment_normal_forces(case, s)
    if steady:
        pairs = [sawtooth.radial_ratio(s, reference) for s in steady]
        out.update(sawtooth.spread([r for _, r in pairs], [r * reference * z for z, r in pairs]))
        for s, (z, r) in zip(steady, pairs):
            if round(s.u1_bar, 9) in sawtooth.PROFILE_STATES:
                profiles[round(s.u1_bar, 9)] = np.interp(sawtooth.PROFILE_Z, z, r)
        ratios = []
        for s in steady:
            lo, hi, p = segment_mean_pressure(case, s)
            ratios.append((p / (reference * 0.5 * (lo + hi)))[RADIAL_SEGMENTS])
        out["radial_segment_min"] = float(np.min(ratios))
        out["radial_segment_max"] = float(np.max(ratios))
        if 60.0 in forces:
            out["total_N_bar"] = float(forces[60.0].sum())
    return out, profiles, forces


def _fmt(v):
    return f"{v:.4g}" if isinstance(v, float) else v


def table(rows):
    """The docs' table: one line per case, mesh and length."""
    def num(r, k, f="{:.3f}"):
        return f.format(float(r[k])) if r.get(k) else "-"

    out = [("| case theta_w/mu/phi/N/psi | mesh (triangles) | l / z1 | sigma_n / radial: min - "
            "max (median) | roughness | profile change to finer | segment change to finer | "
            "half-length segment change | segments 2-5 / radial | seconds |"),
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        name = "/".join(f"{float(r[k]):g}" for k in ("theta_w", "mu", "phi", "N", "psi"))
        head = f"| {name} | {r['mesh']} ({r['triangles']}) | {float(r['cosserat_length_2d']):g}"
        if r["completed"] != "True":
            out.append(head + f" | stopped ({r['stopped'].split(': ')[0]}) | | | | | | |")
            continue
        pct = "{:.1%}"
        out.append(
            f"{head} | {float(r['ratio_min']):.2f} - {float(r['ratio_max']):.2f} "
            f"({float(r['ratio_median']):.3f}) | {num(r, 'roughness')} | "
            f"{num(r, 'change_to_finer')} | {num(r, 'segment_change_to_finer', pct)} | "
            f"{num(r, 'half_length_segment_change', pct)} | "
            f"{num(r, 'radial_segment_min', '{:.2f}')} - {num(r, 'radial_segment_max', '{:.2f}')}"
            f" | {float(r['seconds']):.0f} |")
    return "\n".join(out)


def main(argv=None):
    p = sawtooth.sweep_parser(__doc__.split("\n")[0], MESHES)
    p.add_argument("--lengths", default=",".join(f"{v:g}" for v in LENGTHS))
    p.add_argument("--jobs", type=int, default=1)
    a = p.parse_args(argv)
    if a.table:
        print(table(sawtooth.read_rows(a.table)))
        return
    if not a.out:
        p.error("--out CSV is needed to run")
    meshes = a.meshes.split(",")
    lengths = [float(v) for v in a.lengths.split(",")]
    cases = [sawtooth.CASES[int(i)] for i in a.cases.split(",")]
    jobs = [(c, m, length) for c in cases for m in meshes for length in lengths]
    # the longest jobs (finest meshes) first, so that two workers finish together
    order = sorted(range(len(jobs)), key=lambda i: -meshes.index(jobs[i][1]))
    with ProcessPoolExecutor(a.jobs) as pool:
        done = dict(zip(order, pool.map(one, [jobs[i] for i in order])))
    by_key = {jobs[i]: done[i] for i in range(len(jobs))}
    for (c, m, length), (row, prof, forces) in by_key.items():
        k = meshes.index(m) + 1
        if k < len(meshes) and (c, meshes[k], length) in by_key:
            _, fprof, fforces = by_key[(c, meshes[k], length)]
            common = sorted(set(prof) & set(fprof))
            if common:
                row["change_to_finer"] = max(float(np.abs(prof[s] - fprof[s]).max())
                                             for s in common)
            row["segment_change_to_finer"] = segment_change(forces, fforces)
        half = (c, m, length / 2)
        if half in by_key:
            row["half_length_segment_change"] = segment_change(by_key[half][2], forces)
    with open(a.out, "w", newline="") as f:
        w = csv.DictWriter(f, COLUMNS, lineterminator="\n")
        w.writeheader()
        for i in range(len(jobs)):
            row = done[i][0]
            w.writerow({k: _fmt(row.get(k, "")) for k in COLUMNS})
    print(table(sawtooth.read_rows(a.out)))


if __name__ == "__main__":
    main()
