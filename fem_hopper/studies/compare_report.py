"""``fem-hopper compare``'s report: the verdict, ``comparison.md`` and
``comparison_wall_forces.csv``, from the rows :func:`fem_hopper.studies.compare.run_compare`
builds (normalised units, compression positive).

Example
-------
>>> from fem_hopper.studies.compare_report import MODELS, TOP_FRACTION
>>> MODELS, 1 + TOP_FRACTION * (5 - 1)       # the top quarter of N = 5 starts at z_bar 4
(('theory', '1d', '2d'), 4.0)
"""

from __future__ import annotations

import csv

import numpy as np

from . import compare_mesh

MODELS = ("theory", "1d", "2d")
# where the radial stress field is compared: above the 2D outlet corner, near the outlet
RADIAL_WINDOW = (1.2, 3.0)
# the top part of the wall, z_bar > 1 + TOP_FRACTION (N - 1), is reported apart: the
# 2D wall pressure falls off towards the free surface sooner than the slice's
TOP_FRACTION = 0.75


def write_forces(path, table):
    """comparison_wall_forces.csv: each model's segment N_bar and T_bar, side by side."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["state", "u1_bar", "segment", "z_bar_lo", "z_bar_hi"]
                   + [f"N_bar_{m}" for m in MODELS] + [f"T_bar_{m}" for m in MODELS])
        for r in table:
            lo, hi = r["forces"]["theory"][:2]
            for k in range(len(lo)):
                w.writerow([r["state"], r["u1_bar"], k + 1, lo[k], hi[k]]
                           + [r["forces"][m][2][k] for m in MODELS]
                           + [r["forces"][m][3][k] for m in MODELS])


def _forces_md(table):
    """comparison.md's section on the segment wall forces."""
    lines = ["", "## Wall forces on 10 equal segments of the height", "",
             ("N_bar = normal force per unit thickness / (gamma z1^2) on one wall, integrated "
              "from the wall pressure (wall_forces.csv of a run; the 2D segment 1 holds the "
              "singular outlet corner). Per state: theory, 1D, 2D, and 2D / theory."), ""]
    for r in table:
        lines += [f"State {r['state']}, u1_bar = {r['u1_bar']:.4g}:", "",
                  "| segment | z_bar | theory | 1D | 2D | 2D / theory |",
                  "|---|---|---|---|---|---|"]
        f = r["forces"]
        lo, hi = f["theory"][:2]
        for k in range(len(lo)):
            th, d1, d2 = (f[m][2][k] for m in MODELS)
            ratio = f"{d2 / th:.3f}" if th > 0 else "-"
            lines.append(f"| {k + 1} | {lo[k]:.3g}-{hi[k]:.3g} | {th:.4g} | {d1:.4g} | "
                         f"{d2:.4g} | {ratio} |")
        total = [float(np.sum(f[m][2])) for m in MODELS]
        lines += [(f"| total | | {total[0]:.4g} | {total[1]:.4g} | {total[2]:.4g} | "
                   f"{total[2] / total[0]:.3f} |"), ""]
    return lines


def _radial_md(table):
    """comparison.md's section on the radial stress field."""
    a, b = RADIAL_WINDOW
    lines = ["", "## Against the radial stress field near the outlet", ""]
    if not table or table[0]["radial"] is None:
        return lines + ["No radial stress field: wall_friction >= phi has no passive wall root.",
                        ""]
    lines += [(f"sigma_n over the radial field's z S_n / cos theta_w, over {a:g} < z_bar < "
               f"{b:g}: median (min-max). The slice theory's fully passive state (stage 3) "
               "is one curve for all states; the 2D plastic fraction is the mean over the "
               "triangles in that window."), "",
              "| state | u1_bar | 2D / radial | stage 3 / radial | 2D plastic fraction |",
              "|---|---|---|---|---|"]
    for r in table:
        q = r["radial"]
        s3 = q["stage3"]
        s3 = f"{s3[0]:.3f} ({s3[1]:.3f}-{s3[2]:.3f})" if s3 else "-"
        lines.append(f"| {r['state']} | {r['u1_bar']:.4g} | {q['2d'][0]:.3f} "
                     f"({q['2d'][1]:.3f}-{q['2d'][2]:.3f}) | {s3} | "
                     f"{q['plastic_fraction_2d']:.2f} |")
    return lines


def verdict(case, table, peaks, corner, mesh=None):
    """One line a zone: body, top quarter, near the outlet, the segment forces, the
    overpressure and the 2D mesh effect (``mesh``: :func:`_mesh_check`'s, or None)."""
    if not table:
        return ["No state was reached by all three models."]
    top = 1 + TOP_FRACTION * (case.N - 1)

    def spread(region):
        med = [r["regions"][region][1] for r in table]
        return f"{min(med):+.1%} to {max(med):+.1%}"

    lines = [(f"* **Body of the wall** ({corner:g} < z_bar <= {top:.3g}): 2D - theory a "
              f"median {spread('body')} of the theory's maximum over the {len(table)} "
              "states."),
             (f"* **Top quarter** (z_bar > {top:.3g}): {spread('top')}; the 2D wall pressure "
              "falls off towards the free surface sooner.")]
    last = table[-1]["radial"]
    if last is not None:
        s3 = f", slice stage 3 / radial {last['stage3'][0]:.3f}" if last["stage3"] else ""
        lines.append(f"* **Near the outlet** ({RADIAL_WINDOW[0]:g} < z_bar < "
                     f"{RADIAL_WINDOW[1]:g}, last state u1_bar = {table[-1]['u1_bar']:.4g}): "
                     f"2D / radial stress field a median {last['2d'][0]:.3f}{s3}; the 2D "
                     f"section there is {last['plastic_fraction_2d']:.0%} plastic.")
    lines.append(_segment_verdict(table, corner, top))
    factors = []
    for m in ("theory", "2d"):
        p = peaks[m]
        factors.append(f"{m} {max(p) / p[-1]:.3f}" if p and p[-1] > 0 else f"{m} -")
    lines.append("* **Overpressure** (the largest segment mean wall pressure over the "
                 "discharge / at its last increment; the theory's last is steady only if it "
                 f"reached stage 3): {', '.join(factors)}.")
    if mesh is None:
        lines.append(compare_mesh.verdict_line(None, None, "", None))
    else:
        rows, triangles, why = mesh
        counts = compare_mesh.resolved_count(table, rows, _body(table, corner, top))
        lines.append(compare_mesh.verdict_line(rows, triangles, why, counts))
    return lines


def _body(table, corner, top):
    """The segments that lie in the body of the wall: above the outlet corner and
    below the top quarter."""
    lo, hi = table[0]["forces"]["theory"][:2]
    return (lo >= corner - 1e-12) & (hi <= top + 1e-12)


def _segment_verdict(table, corner, top):
    """The verdict's line on the segment forces of the body of the wall and the total."""
    lo, hi = table[0]["forces"]["theory"][:2]
    body = _body(table, corner, top)
    ratios, totals = [], []
    for r in table:
        th, d2 = r["forces"]["theory"][2], r["forces"]["2d"][2]
        ok = body & (th > 0)
        ratios += list(d2[ok] / th[ok])
        totals.append(d2.sum() / th.sum())
    k = np.flatnonzero(body) + 1
    where = f"segments {k[0]}-{k[-1]}, z_bar {lo[body][0]:.3g}-{hi[body][-1]:.3g}" \
        if k.size else "no segment"
    seg = (f"2D / theory {min(ratios):.3f} to {max(ratios):.3f} (median "
           f"{np.median(ratios):.3f})") if ratios else "no segment lies there"
    return ("* **Segment forces** (the 2D loads to read: they converge under mesh "
            "refinement, its pointwise sigma_n does not; how far they are from converged "
            f"on this mesh is the 2D mesh effect below; {where}): {seg} over the "
            f"{len(table)} states; total wall force 2D / theory {min(totals):.3f} to "
            f"{max(totals):.3f}. The plots draw them as steps.")


def settings_2d(summary: dict) -> str:
    """What the 2D run ran with, from its summary.json: the mesh and the
    regularisations (the loads depend on both)."""
    mesh, reg = summary.get("mesh", {}), summary.get("regularisation", {})
    if not mesh:
        return ""
    source = "generated" if mesh["source"] == "generated" else f"`{mesh['source']}`"
    return (f" The 2D run: {mesh['triangles']} triangles ({source} mesh), discharge "
            f"viscosity_2d = {reg.get('viscosity_2d', 0):g} ({reg.get('viscosity_2d_source')})"
            " (`2d/summary.json`).")


def write_md(case, out, table, failures, corner, verdict=(), mesh_rows=None, settings="",
             lead=()):
    lines = [f"# Slice theory, 1D and 2D on {case.title or case.source}", "",
             (f"theta_w = {case.theta_w:g} deg, mu = {case.wall_friction:g} deg, "
             f"phi = {case.phi:g} deg, nu = {case.nu:g}, N = {case.N:g}. Normalised units "
             "(sigma_bar = sigma/(gamma z1)), compression positive. 2D differences and "
             f"peaks over z_bar > {corner:g}: the outlet corner is singular.{settings}"), ""]
    lines += [*lead, "", "![The peak wall pressure of each model](peaks.png)", "",
              "## Zone by zone, against the slice theory", "", *verdict, ""]
    lines += [("Each model's own run, as `fem-hopper run` writes it (summary.json, "
               "history.csv, wall_forces.csv, fields.pvd, plots), is in "
               + ", ".join(f"`{m}/`" for m in MODELS) + "."), ""]
    for m, why in failures.items():
        if why:
            lines += [(f"**The {m} run stopped early**: {why}. Only the states it reached "
                      "are compared."), ""]
    lines += [("The pointwise differences below are not the ones to read for 2D: its "
               "pointwise sigma_n is a saw-tooth that does not converge with the mesh; its "
               "segment forces (above, and `comparison_wall_forces.csv`) do."), "",
              ("| state | u1_bar | 1D vs theory | 2D vs theory (pointwise) | 2D vs 1D "
               "(pointwise) | peak theory (z) | peak 1D (z) | peak 2D, pointwise (z) |"),
              "|---|---|---|---|---|---|---|---|"]
    for r in table:
        pk = " | ".join(f"{r['peak'][m][0]:.4g} ({r['peak'][m][1]:.3g})" for m in MODELS)
        lines.append(f"| {r['state']} | {r['u1_bar']:.4g} | {r['max_1d_vs_theory']:.2%} | "
                     f"{r['max_2d_vs_theory']:.2%} | {r['max_2d_vs_1d']:.2%} | {pk} |")
    lines += ["", "Differences: max over z of |a - b| / max |reference| (theory, or 1D).", "",
              (f"2D against the theory in the body of the wall ({corner:g} < z_bar <= "
               f"{1 + TOP_FRACTION * (case.N - 1):.3g}) and near the free surface (above), "
               "as max |2D - theory| and the median of 2D - theory, over max |theory|:"), "",
              "| state | body max | body median | top max | top median |",
              "|---|---|---|---|---|"]
    for r in table:
        (bm, bd), (tm, td) = r["regions"]["body"], r["regions"]["top"]
        lines.append(f"| {r['state']} | {bm:.1%} | {bd:+.1%} | {tm:.1%} | {td:+.1%} |")
    lines += ["", ("Zones along the wall (2D: labelled relative to the wall, passive where "
                   "sigma_n exceeds the in-plane mean stress; the outlet corner is always "
                   "plastic):"), ""]
    for r in table:
        lines += [f"* state {r['state']}: theory: {r['zones']['theory']}",
                  f"  2D: {r['zones']['2d']}"]
    lines += _radial_md(table)
    lines += _forces_md(table)
    lines += compare_mesh.mesh_md(mesh_rows)
    lines += ["",
              "## Does the 2D stress depend on z alone?", "",
              ("| state | z_bar | 2D width-mean sigma_zz | 1D sigma_z | 2D (max - min)/mean of "
              "sigma_zz across the width | 2D tau_xz/sigma_zz at mid-width |"),
              "|---|---|---|---|---|---|"]
    for r in table:
        for (zl, mean, spread, mid), s1 in zip(r["width"], r["sigma_z_1d_at_levels"].values()):
            lines.append(f"| {r['state']} | {zl:.3g} | {mean:.4g} | {s1:.4g} | {spread:.2%} "
                         f"| {mid:.3g} |")
    lines += ["", ("On the axis the 2D shear vanishes by symmetry (a full-width run "
                   "reproduces the half model and has tau_xz = 0 there to round-off, "
                   "tests/test_model2d.py); the slice theory has none inside a slice.")]
    lines.append("")
    (out / "comparison.md").write_text("\n".join(lines))
