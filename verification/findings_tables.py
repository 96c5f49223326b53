"""The tables of docs/findings.md, computed: the seed case by the theory and the 1D FE,
and the paper's deformation theory against the flow theory.

* ``--table seed``: the seed case (theta_w = 15 deg, N = 15, mu = phi = 30 deg, the
  starter ``seed.toml``): the slice theory's key results beside the 1D FE's (400 P2
  elements, the case's own discharge), and the largest difference of the 1D wall
  pressure from the theory's, over the theory's maximum, at each recorded state.
* ``--table integration``: the 1D model's integration-order study, the error of its
  sigma_x at u1_bar = 20 against the theory (seed hopper, 200 P2 or 100 P1 elements)
  with the default reduced rules and with full integration, which locks the
  isochoric plastic flow (psi = 0: eps_x^p + eps_z^p = 0) in the passive zones.
* ``--table deformation``: the outlet displacement u1_bar of the flow theory and of
  the paper's deformation theory at the same xi (N = 15, theta_w = 15 and 30 deg), and
  how much lower the latter is.
* ``--table cone``: the switch in a cone against the wedge of the same angles, by
  the slice theory and the 1D FE (a coarser 1D mesh than the seed table's: the
  FE column shows that the 1D model carries the cone as it does the wedge);
* ``--table cone2d``: the 2D model, plane strain and axisymmetric, on the same
  hoppers: its largest wall segment mean over the slice theory's at the end of
  filling, over the discharge and in steady discharge, from the record
  ``verification/cone_vs_wedge_2d.csv`` that ``--record-cone2d`` writes;
* ``--table radial``: near the outlet, the radial stress field's wall pressure beside
  the slice theory's fully passive one at the apex (its closed-form limit) and the 2D
  wedge's mean over 1.2 < z_bar < 3 at u1_bar = 15, as the quick verification suite
  measured it (its record ``verification/verify_quick.json``).

    python verification/findings_tables.py --table seed
    python verification/findings_tables.py --table deformation
    python verification/findings_tables.py --table integration
    python verification/findings_tables.py --table radial
    python verification/findings_tables.py --table cone
    python verification/findings_tables.py --record-cone2d verification/cone_vs_wedge_2d.csv
    python verification/findings_tables.py --table cone2d

Normalised units (sigma_bar = sigma/(gamma z1), u1_bar = E u1/(gamma z1^2)),
compression positive.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from importlib.resources import files
from pathlib import Path

import numpy as np

from fem_hopper.case import case_from_dict, load_case, with_overrides
from fem_hopper.errors import SolverError
from fem_hopper.post.key_results import FEKeyResults
from fem_hopper.post.wall_forces import wall_totals
from fem_hopper.run import key_results, model_for, run
from fem_hopper.theory.en1991 import exponent_n
from fem_hopper.theory.model import key_results as theory_key_results
from fem_hopper.theory.radial import radial_field
from fem_hopper.theory.slice_theory import SliceTheory
from fem_hopper.verify.common import hopper_case

XI = (1.01, 2.0, 6.0, 12.0)


def seed_case():
    """The starter seed case (``fem-hopper init``'s ``seed.toml``)."""
    return load_case(Path(str(files("fem_hopper.starters").joinpath("seed.toml"))))


def _fe_errors(case, th):
    """{u1_bar: max |sigma_n FE - theory| / max sigma_n theory} at the recorded states,
    and the FE's key results."""
    errors = {}
    acc = FEKeyResults(case)
    for state, recorded, _ in run(case):
        acc.add(state)
        if not recorded:
            continue
        exact = th.snapshot(state.u1_bar).evaluate(state.z_bar)
        ref = np.asarray(exact["sigma_x"]) * case.wall_factor
        fe = state.wall_pressure(case.wall_factor)
        errors[state.u1_bar] = float(np.abs(fe - ref).max() / np.abs(ref).max())
    return errors, key_results(case, acc)


def seed_table():
    case = seed_case()
    th = SliceTheory.from_case(case)
    t = theory_key_results(case)
    errors, fe = _fe_errors(case, th)
    rows = ["| | theory | 1D FE, 400 P2 elements |", "|---|---|---|",
            (f"| eta_bar at the end of filling | {t['eta_bar_filling']:.6f} | "
            f"{fe['eta_bar_filling']:.6f} |"),
            (f"| u1_bar at the switch (the outlet's first passive yield) | "
            f"{t['u1_bar_first_passive']:.6f} | {_num(fe['u1_bar_first_passive'])} |"),
            (f"| u1_bar when fully passive (xi_bar) | {t['u1_bar_fully_passive']:.2f} "
            f"({t['xi_bar_fully_passive']:.3f}) | {_num(fe['u1_bar_fully_passive_reached'])} "
            "(the first fully passive increment) |"),
            (f"| peak sigma_n_bar of the discharge (z_bar) | {t['sigma_n_bar_peak']:.4f} "
            f"({t['z_bar_at_sigma_n_peak']:.3f}) | {fe['sigma_n_bar_peak']:.4f} "
            f"({fe['z_bar_at_sigma_n_peak']:.3f}) |"),
            (f"| overpressure local / global | {t['overpressure_local']:.3f} / "
            f"{t['overpressure_global']:.4f} | {fe['overpressure_local']:.3f} / "
            f"{fe['overpressure_global']:.4f} |"),
            "| max \\|sigma_n FE - theory\\| / max sigma_n theory at u1_bar = "
            + ", ".join(f"{u:g}" for u in errors) + " | | "
            + ", ".join(f"{e:.1e}" for e in errors.values()) + " |"]
    return "\n".join(rows)


def _num(x, digits=6):
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}g}"


def deformation_table():
    case = seed_case()
    out = ["| xi_bar | " + " | ".join(f"{x:g}" for x in XI) + " |",
           "|---|" + "---|" * len(XI)]
    for theta_w in (15.0, 30.0):
        th = SliceTheory.from_case(case)
        a1 = math.tan(math.radians(theta_w + case.wall_friction)) / math.tan(
            math.radians(theta_w))
        flow = SliceTheory(th.nu, a1, th.k, case.N)
        dfm = SliceTheory(th.nu, a1, th.k, case.N, deformation=True)
        u = [(float(flow.u1_of_xi(x)), float(dfm.u1_of_xi(x))) for x in XI]
        out.append(f"| theta_w = {theta_w:g} deg: u1_bar flow / deformation | "
                   + " | ".join(f"{a:.5g} / {b:.5g}" for a, b in u) + " |")
        out.append("| deformation theory lower by | "
                   + " | ".join(f"{100 * (a - b) / a:.2g} %" for a, b in u) + " |")
    return "\n".join(out)


# (element order, its polynomial exactness of the rule, the points, which rule)
RULES = ((2, 3, 2, "default"), (2, 5, 3, "full"), (1, 1, 1, "default"), (1, 3, 2, "full"))


def integration_table():
    out = [("| element | Gauss points | rule | max \\|sigma_x - theory\\| / max sigma_x at "
           "u1_bar = 20 |"), "|---|---|---|---|"]
    for order, exact, points, rule in RULES:
        case = case_from_dict({
            "hopper": {"theta_w": 15.0, "wall_friction": 30.0, "z1": 1.0, "z2": 15.0},
            "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": 0.0, "c": 0.0,
                         "gamma": 1.0},
            "discharge": {"record": [20.0], "u1_bar_max": 20.0, "steps": 40},
            "model": {"kind": "1d", "order": order, "intorder": exact,
                      "elements": 100 * order}})
        state = [s for s, recorded, _ in run(case) if recorded][-1]
        ref = SliceTheory.from_case(case).snapshot(20.0).evaluate(state.z_bar)["sigma_x"]
        error = np.abs(state.sigma_x_bar - ref).max() / np.abs(ref).max()
        out.append(f"| P{order}, {100 * order} elements | {points} | {rule} | {error:.2g} |")
    return "\n".join(out)


# (theta_w, mu, phi) of the radial-field table; the first two are the 2D discharges of
# check 8 of the verification suite
RADIAL = ((15.0, 30.0, 40.0), (30.0, 30.0, 40.0), (30.0, 20.0, 30.0))
VERIFY_RECORD = Path(__file__).resolve().parent / "verify_quick.json"


def _slice_apex_limit(theta_w, mu, phi):
    """The slice theory's fully passive sigma_n/(gamma z) at the apex, F/(n - 1), with
    F = k/(1 - tan mu tan theta_w) and n the EN 1991-4 exponent of that F (the slice
    balance's, :func:`fem_hopper.theory.en1991.exponent_n`)."""
    k = (1 + math.sin(math.radians(phi))) / (1 - math.sin(math.radians(phi)))
    tm = math.tan(math.radians(mu))
    f = k / (1 - tm * math.tan(math.radians(theta_w)))
    return f / (exponent_n(f, tm, theta_w) - 1)


def _verify_2d_ratios(path=VERIFY_RECORD):
    """{(theta_w, mu, phi): 2D / radial mean wall pressure} from a verify record."""
    data = json.loads(Path(path).read_text())
    out = {}
    for check in data["checks"]:
        for r in check["rows"]:
            if r.get("threshold_name") == "radial.discharge_2d":
                key = tuple(float(x) for x in r["case"].split()[2].rstrip(",").split("/"))
                out[key] = r["value"]
    return out


def radial_table():
    fe = _verify_2d_ratios()
    out = [("| theta_w / mu / phi (deg) | radial field: sigma_n / (gamma z) | slice theory, "
            "fully passive at the apex | slice / radial | 2D / radial, mean over "
            "1.2 < z_bar < 3 at u1_bar = 15 |"), "|---|---|---|---|---|"]
    for case in RADIAL:
        radial = radial_field(*case).sigma_n_over_gamma_z
        slice_ = _slice_apex_limit(*case)
        two = f"{fe[case]:.4f}" if case in fe else "-"
        out.append(f"| {'/'.join(f'{x:g}' for x in case)} | {radial:.4f} | {slice_:.4f} | "
                   f"{slice_ / radial:.3f} | {two} |")
    return "\n".join(out)


# (theta_w, mu, phi, nu, N) of the cone-against-wedge table: mass flow in both shapes
# (tan mu < sin phi, theta_w below Jenike's limiting cone half-angle); the last is
# examples/cone_sand.toml's hopper
CONE_VS_WEDGE = ((15.0, 20.0, 35.0, 0.3, 10.0), (30.0, 15.0, 40.0, 0.3, 10.0),
                 (20.0, 20.0, 35.0, 0.3, 7.0))


def cone_table():
    out = [("| theta_w / mu / phi, nu, N | shape | eta_bar, filling | u1_bar at the switch "
            "| u1_bar fully passive (xi_bar) | max sigma_n_bar: filling / passive / peak "
            "(z_bar) | overpressure local / global | 1D FE peak / theory peak - 1 |"),
           "|---|---|---|---|---|---|---|---|"]
    for hopper in CONE_VS_WEDGE:
        for shape in ("wedge", "cone"):
            case = hopper_case(*hopper, shape)
            t = theory_key_results(case)
            fe_case = hopper_case(*hopper, shape, model={"elements": 200},
                                  discharge={"u1_bar_max": 1.2 * t["u1_bar_fully_passive"],
                                             "steps": 120})
            acc = FEKeyResults(fe_case)
            for state, _, _ in run(fe_case):
                acc.add(state)
            fe = key_results(fe_case, acc)
            name = (f"{hopper[0]:g} / {hopper[1]:g} / {hopper[2]:g}, {hopper[3]:g}, "
                    f"{hopper[4]:g}")
            out.append(
                f"| {name} | {shape} | {t['eta_bar_filling']:.4f} | "
                f"{t['u1_bar_first_passive']:.4f} | {t['u1_bar_fully_passive']:.4g} "
                f"({t['xi_bar_fully_passive']:.3f}) | {t['sigma_n_bar_max_filling']:.4f} / "
                f"{t['sigma_n_bar_max_passive']:.4f} / {t['sigma_n_bar_peak']:.4f} "
                f"({t['z_bar_at_sigma_n_peak']:.3f}) | {t['overpressure_local']:.3f} / "
                f"{t['overpressure_global']:.4f} | "
                f"{fe['sigma_n_bar_peak'] / t['sigma_n_bar_peak'] - 1:.1e} |")
    return "\n".join(out)


CONE2D_RECORD = Path(__file__).resolve().parent / "cone_vs_wedge_2d.csv"
CONE2D_COLUMNS = ("theta_w", "mu", "phi", "nu", "N", "shape", "steps", "triangles",
                  "completed", "u1_bar_end", "filling_2d", "filling_theory", "peak_2d",
                  "peak_2d_u1_bar", "peak_theory", "steady_2d", "steady_theory")
# the discharge increments of the 2D runs, the 1D table's 120 and half of them (a
# single 2D state's branch noise shows as their difference)
CONE2D_STEPS = (120, 60)


def _largest_means(case, states):
    """{u1_bar: the largest segment mean sigma_n_bar} of the States of one run."""
    return {s.u1_bar: wall_totals(case, s)[2] for s in states if s.load_factor == 1.0}


def _cone2d_row(hopper, shape, steps):
    """The 2D run and the theory of one hopper and shape: the record's row."""
    t = theory_key_results(hopper_case(*hopper, shape))
    discharge = {"u1_bar_max": 1.2 * t["u1_bar_fully_passive"], "steps": steps}
    case = hopper_case(*hopper, shape, discharge=discharge, model={"kind": "2d"})
    th = _largest_means(case, [st for st, _, _ in run(with_overrides(case, kind="theory"))])
    model, states = model_for(case), []
    try:
        states += [st for st, _, _ in run(case, model)]
    except SolverError:
        pass   # the row says it did not complete, and how far it got
    fe = _largest_means(case, states)
    end, peak = max(th), max(fe, key=fe.get)
    return dict(zip(CONE2D_COLUMNS[:6], (*hopper[:3], hopper[3], hopper[4], shape)),
                steps=steps, triangles=model.mesh.t.shape[1], completed=end in fe,
                u1_bar_end=end, filling_2d=fe[0.0], filling_theory=th[0.0],
                peak_2d=fe[peak], peak_2d_u1_bar=peak, peak_theory=max(th.values()),
                steady_2d=fe.get(end, math.nan), steady_theory=th[end])


def cone2d_record(path):
    """Run the 2D model and the theory on the cone-against-wedge hoppers, in both
    shapes and at both CONE2D_STEPS, into the CSV at ``path``."""
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, CONE2D_COLUMNS)
        w.writeheader()
        for hopper in CONE_VS_WEDGE:
            for shape in ("wedge", "cone"):
                for steps in CONE2D_STEPS:
                    w.writerow(_cone2d_row(hopper, shape, steps))
                    f.flush()


def cone2d_table():
    """The 2D model beside the slice theory on the cone-against-wedge hoppers, from
    the record: the largest wall segment mean at the end of filling, its largest
    over the discharge and at its end (steady), each over the theory's at the same
    states, in 120 discharge increments (and in 60)."""
    with open(CONE2D_RECORD, newline="") as f:
        rows = {(r["theta_w"], r["mu"], r["phi"], r["shape"], int(r["steps"])): r
                for r in csv.DictReader(f)}
    out = [("| theta_w / mu / phi, nu, N | shape | triangles | filling: 2D / theory | "
            "largest over discharge: 2D / theory (2D's u1_bar) | steady, u1_bar end: 2D / "
            "theory, 120 increments (60) | 2D completed |"), "|---|---|---|---|---|---|---|"]
    for hopper in CONE_VS_WEDGE:
        for shape in ("wedge", "cone"):
            key = tuple(str(v) for v in hopper[:3]) + (shape,)
            a, b = rows[(*key, CONE2D_STEPS[0])], rows[(*key, CONE2D_STEPS[1])]
            ratio = {k: float(a[f"{k}_2d"]) / float(a[f"{k}_theory"])
                     for k in ("filling", "peak", "steady")}
            other = float(b["steady_2d"]) / float(b["steady_theory"])
            name = (f"{hopper[0]:g} / {hopper[1]:g} / {hopper[2]:g}, {hopper[3]:g}, "
                    f"{hopper[4]:g}")
            out.append(f"| {name} | {shape} | {a['triangles']} | {ratio['filling']:.3f} | "
                       f"{ratio['peak']:.3f} ({float(a['peak_2d_u1_bar']):.4g}) | "
                       f"{ratio['steady']:.3f} ({other:.3f}) | "
                       f"{a['completed'] == 'True' and b['completed'] == 'True'} |")
    return "\n".join(out)


TABLES = {"seed": seed_table, "deformation": deformation_table,
          "integration": integration_table, "radial": radial_table, "cone": cone_table,
          "cone2d": cone2d_table}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--table", choices=tuple(TABLES))
    p.add_argument("--record-cone2d", metavar="CSV",
                   help="run the 2D cone-against-wedge study into CSV (the record that "
                        "--table cone2d prints, verification/cone_vs_wedge_2d.csv)")
    a = p.parse_args(argv)
    if a.record_cone2d:
        cone2d_record(a.record_cone2d)
        return 0
    if not a.table:
        p.error("give --table or --record-cone2d")
    print(TABLES[a.table]())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
