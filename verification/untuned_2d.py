"""Does the 2D model run to the end by default on cases nobody tuned it on?

The robustness grid (``grid_2d.py``) has two levels per factor, normalised units
(E = gamma = z1 = 1), c = 0 and u1_bar to 60 in 60 increments. This script draws
cases from a seeded generator over wide ranges instead, in SI units, and runs each
as a user would: ``[model] kind = "2d"`` and the wall law, no ``[solver]`` keys.

* theta_w 10-35 deg; phi 25-45 deg; psi 0 in one case of three (isochoric flow, where
  the grid's hard rows are), else 0 to min(15, phi - 20) deg; N = z2/z1 3-16;
* the wall: two thirds full (mu 8 deg to phi - 3), one third regularised at mu = phi;
* E 2-50 MPa (log-uniform), nu 0.2-0.4, gamma 13-20 kN/m^3, z1 0.2-2 m;
* c = 0 in three cases of four, else up to 0.05 gamma z1 (the 2D model has a free
  surface: no surcharge);
* half of the cases leave ``[discharge]`` to the schema's defaults (u1_bar to 300 in
  200 increments) and ``[filling]`` too (5 steps); the others draw u1_bar_max 20-80,
  0.5-1.5 increments per unit of it, and 2-8 filling steps;
* three cases of four on the default mesh, the others on a finer generated one
  (``fem-hopper mesh --h``: the default size over 1.5-3).

``--shape cone`` draws conical hoppers for the axisymmetric model instead, in mass
flow (the models describe no other flow): phi 28-45 deg, mu 8 deg to phi - 3 (redrawn
until Jenike's limiting half-angle, the closed form of
``fem_hopper.theory.radial.closed_form_cone_limit``, is at least 10 deg) and theta_w
from 5 deg to 2 deg below that limit; the wall full in two cases of three, else
regularised at the same mu (a cone's wall at mu = phi is outside mass flow); the rest
as for the wedge.

For each case: whether it completed, how far it got, increments, cut-backs, Newton
iterations, seconds, the lowest wall pressure over gamma z1 (the wall never pulls:
>= -1e-3, the regularising cohesion), the increments the solver's recoveries
reached and, with ``--half``, what ``fem-hopper run --check-regularisation``
measures: the run with half the discharge viscosity and the two noise controls (1 %
more viscosity, twice the discharge increments), their changes of a segment force
and of its envelope over the peak wall force, the noise ratio, and whether the
half change is within the run's own branch noise, for each case whose first run
took at most ``--half-within`` seconds (600; ``half_note`` says where they were not
run).

    python verification/untuned_2d.py --cases 24 --seed 17 --half --jobs 2 \\
        --out verification/untuned_2d.csv
    python verification/untuned_2d.py --table verification/untuned_2d.csv
    python verification/untuned_2d.py --shape cone --cases 6 --seed 17 --half \\
        --out verification/untuned_cone_2d.csv

Compression positive; wall forces normalised by gamma z1^2.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed

import grid_2d
import numpy as np

from fem_hopper.case import case_from_dict
from fem_hopper.checks import half_viscosity_effect, increments_control
from fem_hopper.run import check_case
from fem_hopper.theory.radial import closed_form_cone_limit

COLUMNS = ("case", "theta_w", "mu", "wall_law", "phi", "psi", "N", "E", "nu", "gamma", "z1",
           "c", "u1_bar_max", "discharge_steps", "filling_steps", "h",
           "triangles", "completed", "u1_bar_reached", "increments", "cutbacks", "iterations",
           "seconds", "sigma_n_min_bar", "viscous_walks",
           "relaxed_increments", "stopped", "half_segment_over_peak_wall_force",
           "half_total_over_peak_wall_force", "half_envelope_over_peak_wall_force",
           "control_segment_over_peak_wall_force", "control_envelope_over_peak_wall_force",
           "steps2_segment_over_peak_wall_force", "steps2_envelope_over_peak_wall_force",
           "noise_ratio", "within_branch_noise", "half_note")
DEFAULT_SIZE_PER_HEIGHT = 1 / 24   # the model's default element size, (z2 - z1)/24


# the narrowest Jenike limit a cone draw accepts, and the margin below it [deg]
CONE_LIMIT_LEAST, CONE_MARGIN = 10.0, 2.0


def _wedge_walls(rng):
    """(phi, full wall, mu, theta_w) of a wedge draw."""
    phi = rng.uniform(25.0, 45.0)
    full = rng.random() < 2 / 3
    mu = rng.uniform(8.0, phi - 3.0) if full else phi
    return phi, full, mu, None


def _cone_walls(rng):
    """(phi, full wall, mu, theta_w) of a cone draw, in mass flow."""
    phi = rng.uniform(28.0, 45.0)
    full = rng.random() < 2 / 3
    mu = rng.uniform(8.0, phi - 3.0)
    while not closed_form_cone_limit(mu, phi) >= CONE_LIMIT_LEAST:
        mu = rng.uniform(8.0, phi - 3.0)
    return phi, full, mu, rng.uniform(5.0, closed_form_cone_limit(mu, phi) - CONE_MARGIN)


def draw(rng, index, shape="wedge"):
    """One case's dict, and the element size (None: the default mesh)."""
    phi, full, mu, theta_w = (_cone_walls if shape == "cone" else _wedge_walls)(rng)
    z1, gamma = rng.uniform(0.2, 2.0), rng.uniform(13e3, 20e3)
    n = rng.uniform(3.0, 16.0)
    if theta_w is None:
        theta_w = rng.uniform(10.0, 35.0)
    d = {"title": f"untuned {shape} {index}" if shape == "cone" else f"untuned {index}",
         "hopper": {"shape": shape, "theta_w": theta_w, "wall_friction": mu, "z1": z1,
                    "z2": n * z1},
         "material": {"E": math.exp(rng.uniform(math.log(2e6), math.log(5e7))),
                      "nu": rng.uniform(0.2, 0.4), "phi": phi,
                      "psi": (0.0 if rng.random() < 1 / 3
                              else rng.uniform(0.0, min(15.0, phi - 20.0))),
                      "c": 0.0 if rng.random() < 0.75 else rng.uniform(0, 0.05) * gamma * z1,
                      "gamma": gamma},
         "model": {"kind": "2d", "wall_law": "full" if full else "regularised"}}
    if rng.random() < 0.5:
        u1_max = rng.uniform(20.0, 80.0)
        d["discharge"] = {"u1_bar_max": u1_max,
                          "steps": max(1, round(u1_max * rng.uniform(0.5, 1.5))),
                          "record": [u1_max / 2, u1_max]}
        d["filling"] = {"steps": int(rng.integers(2, 9))}
    else:
        d["discharge"] = {"record": [10.0, 100.0, 300.0]}
    finer = rng.random() < 0.25
    # [m], as fem-hopper mesh --h takes it
    h = (n - 1) * z1 * DEFAULT_SIZE_PER_HEIGHT / rng.uniform(1.5, 3.0) if finer else None
    return d, h


def one_case(job):
    """Run one drawn case; returns its CSV row as a dict."""
    index, d, h, half_within, forces = job
    case = case_from_dict(d)
    check_case(case)
    print(f"case {index}: started", file=sys.stderr, flush=True)
    model, states, seconds, stopped = grid_2d.run_case(case, h)
    grid_2d.save_forces(forces, f"untuned_{index}", case, states)
    out = {"case": index, "theta_w": case.theta_w, "mu": case.wall_friction,
           "wall_law": case.wall_law, "phi": case.phi, "psi": case.psi,
           "N": case.z2 / case.z1, "E": case.E, "nu": case.nu, "gamma": case.gamma,
           "z1": case.z1, "c": case.c,
           "u1_bar_max": case.u1_bar_max, "discharge_steps": case.discharge_steps,
           "filling_steps": case.filling_steps, "h": "" if h is None else h,
           **grid_2d.run_columns(model, states, seconds, stopped)}
    if half_within is not None and not stopped and seconds > half_within:
        out["half_note"] = f"not run: the run took {seconds:.0f} s > {half_within:g} s"
    elif half_within is not None and not stopped:
        out.update(_half_columns(case, model, grid_2d.segments(case, states)))
    return out


def _half_columns(case, model, forces):
    """The half-viscosity run and the two noise controls of --check-regularisation,
    as CSV columns (``stopped`` where one of them stopped)."""
    finer = increments_control(case, model, forces)
    change = half_viscosity_effect(case, model, forces, control=True, increments=finer)
    if "half_run_failed" in change:
        return {"stopped": "the half-viscosity run: " + change["half_run_failed"]}
    out = {}
    for key in ("segment", "total", "envelope"):
        out[f"half_{key}_over_peak_wall_force"] = \
            f"{change[f'{key}_change_over_peak_wall_force']:.3e}"
    for name, run in (("control", change["control"]), ("steps2", finer)):
        if "run_failed" in run:
            out["stopped"] = f"the {name} run: {run['run_failed']}"
            return out
        for key in ("segment", "envelope"):
            out[f"{name}_{key}_over_peak_wall_force"] = \
                f"{run[f'{key}_change_over_peak_wall_force']:.3e}"
    out["noise_ratio"] = f"{change['noise_ratio']:.3g}"
    out["within_branch_noise"] = change["within_branch_noise"]
    return out


def jobs(cases, seed, half_within=None, forces=None, discharge=None, shape="wedge"):
    """The drawn cases as jobs; ``half_within`` (seconds, None: no half runs) bounds
    the first run's time for which the half-viscosity run and its control follow;
    ``forces`` a folder for each run's segment forces (grid_2d.save_forces);
    ``discharge`` (u1_bar_max, steps) replaces every case's own (a quick look)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(cases):
        d, h = draw(rng, i, shape)
        if discharge is not None:
            d = dict(d, discharge={"u1_bar_max": discharge[0], "steps": discharge[1],
                                   "record": [discharge[0]]})
        out.append((i, d, h, half_within, forces))
    return out


def summary_table(rows):
    """The docs' table: what completed, what the solver needed, and the half-viscosity
    change against each case's own branch noise."""
    def num(r, k):
        return float(r[k]) if r.get(k) not in ("", None, "nan") else float("nan")

    done = [r for r in rows if r["completed"] == "True"]
    half = [r for r in rows if r.get("half_segment_over_peak_wall_force")]
    over = [r for r in half if num(r, "half_segment_over_peak_wall_force") >= 0.01]
    noisy = [r for r in over if max(num(r, "control_segment_over_peak_wall_force"),
                                    num(r, "steps2_segment_over_peak_wall_force")) >= 0.01]
    tri = [int(r["triangles"]) for r in rows]
    seconds = [num(r, "seconds") for r in rows]
    rec = " / ".join(str(sum(int(r[k]) for r in rows))
                     for k in ("viscous_walks", "relaxed_increments"))
    header = ("| cases | completed | triangles | increments (max) | cut-backs (all) | "
              "seconds (all / max) | min sigma_n_bar | homotopy / relaxed "
              "| half viscosity: segment / peak wall force (max) | cases within 1 % | "
              "within the case's own branch noise | above 1 % with the noise above 1 % too |")
    line = (f"| {len(rows)} | {len(done)} | {min(tri)}-{max(tri)} | "
            f"{max(int(r['increments']) for r in rows)} | "
            f"{sum(int(r['cutbacks']) for r in rows)} | "
            f"{sum(seconds):.0f} / {max(seconds):.0f} | "
            f"{min(num(r, 'sigma_n_min_bar') for r in rows):.1e} | {rec} | ")
    if half:
        line += (f"{100 * max(num(r, 'half_segment_over_peak_wall_force') for r in half):.2f}"
                 f" % | {len(half) - len(over)} of {len(half)} | "
                 f"{sum(r.get('within_branch_noise') == 'True' for r in half)} of {len(half)} | "
                 f"{len(noisy)} of {len(over)} |")
    else:
        line += "- | - | - | - |"
    return "\n".join([header, "|" + "---|" * 12, line])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", help="CSV file to write")
    p.add_argument("--table", metavar="CSV", help="print the README's table of a CSV")
    p.add_argument("--cases", type=int, default=24)
    p.add_argument("--seed", type=int, default=17)
    p.add_argument("--half", action="store_true",
                   help="also run with half the viscosity and with 1 %% more (the control)")
    p.add_argument("--half-within", type=float, default=600.0, metavar="SECONDS",
                   help=("with --half, only after a first run of at most this many seconds "
                         "(default 600: the half run and the control take about as long)"))
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--shape", choices=("wedge", "cone"), default="wedge",
                   help="draw plane wedges (the default) or conical hoppers")
    p.add_argument("--forces", metavar="DIR",
                   help="also write each case's segment forces of every state to DIR")
    p.add_argument("--discharge", metavar="U1_BAR_MAX,STEPS",
                   help="discharge every case to U1_BAR_MAX in STEPS increments instead of "
                        "its own (a quick look; the record uses each case's own)")
    a = p.parse_args(argv)
    if a.table:
        print(summary_table(grid_2d.read_rows(a.table)))
        return
    if not a.out:
        p.error("--out CSV is needed to run the cases")
    discharge = None
    if a.discharge:
        u1, steps = a.discharge.split(",")
        discharge = (float(u1), int(steps))
    done = []
    with open(a.out, "w", newline="") as f, ProcessPoolExecutor(a.jobs) as pool:
        w = csv.DictWriter(f, COLUMNS)
        w.writeheader()
        # each row as it ends, so a stopped study keeps the finished cases
        futures = [pool.submit(one_case, j)
                   for j in jobs(a.cases, a.seed, a.half_within if a.half else None,
                                 a.forces, discharge, a.shape)]
        for future in as_completed(futures):
            out = future.result()
            done.append(out)
            w.writerow(out)
            f.flush()
            print(" ".join(f"{k}={out.get(k, '')}" for k in COLUMNS), flush=True)
    with open(a.out, "w", newline="") as f:    # in the order of the draws
        w = csv.DictWriter(f, COLUMNS)
        w.writeheader()
        w.writerows(sorted(done, key=lambda r: r["case"]))


if __name__ == "__main__":
    main()
