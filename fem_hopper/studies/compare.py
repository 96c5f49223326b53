"""``fem-hopper compare``: slice theory, 1D slice FE and 2D wedge FE on one case.

Writes ``comparison.csv`` (z_bar and sigma_n_bar of each model at each recorded
state, on a common grid), ``comparison_wall_forces.csv`` (each model's segment
wall forces, :mod:`fem_hopper.wall_forces`), ``compare_NNNN.png`` (the three wall
pressures per state), one folder per model (``theory/``, ``1d/``, ``2d/``: what
``fem-hopper run`` writes for it, summary.json included), and ``comparison.md``:
the differences (max, and at the peak) and how far the 2D stress departs from depending on z alone (the spread of sigma_z across
the width, the width-mean of sigma_z against the slice's sigma_z, the shear at
mid-width). Normalised units, compression positive. The 2D outlet corner is a
stress singularity: 2D differences are taken over z_bar > 1.2.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ..case import Case, with_overrides
from ..errors import CaseError
from ..plots import plot_compare
from ..progress import Progress
from ..run import planned_increments
from ..session import run_to_folder
from ..theory.radial import radial_field
from ..theory.slice_theory import SliceTheory
from ..wall_forces import segment_means, wall_forces

MODELS = ("theory", "1d", "2d")
# where the radial stress field is compared: above the 2D outlet corner, near the outlet
RADIAL_WINDOW = (1.2, 3.0)
GRID = 201
# the top part of the wall, z_bar > 1 + TOP_FRACTION (N - 1), is reported apart: the
# 2D wall pressure falls off towards the free surface sooner than the slice's
TOP_FRACTION = 0.75


def intervals(z, zone):
    """Runs of equal zone labels along the wall as 'label a-b' strings, bottom first."""
    z, zone = np.asarray(z), np.asarray(zone)
    cuts = np.flatnonzero(zone[1:] != zone[:-1]) + 1
    starts, ends = np.r_[0, cuts], np.r_[cuts - 1, len(z) - 1]
    return ", ".join(f"{zone[a]} {z[a]:.3g}" + (f"-{z[b]:.3g}" if b > a else "")
                     for a, b in zip(starts, ends))


def check_compare(case: Case) -> None:
    """Raise CaseError where the three models cannot all run ``case``."""
    ok, why = case.theory_validity()
    if not ok:
        raise CaseError(f"{case.source}: slice theory invalid: {why}")
    if case.surcharge != 0:
        raise CaseError(f"{case.source}: [hopper] surcharge = {case.surcharge:g} Pa: the "
                        "models have a free surface (surcharge 0)")
    if case.wall_friction >= case.phi:
        raise CaseError(f"{case.source}: [hopper] wall_friction = {case.wall_friction:g} deg "
                        f"is not < [material] phi = {case.phi:g} deg (the 2D model needs it)")


def _recorded(case, kind, folder, quiet=True):
    """Run one model into ``folder`` (what ``fem-hopper run`` writes: summary.json,
    history.csv, wall_forces.csv, fields, plots) and return its recorded States
    (end of filling first), the failure if any, the branch switches, and the
    largest segment mean wall pressure of every discharge increment (for the
    overpressure factor)."""
    progress = Progress(quiet, planned_increments(case), case.u1_bar_max, label=kind)
    folder.mkdir(parents=True, exist_ok=True)
    try:
        o = run_to_folder(with_overrides(case, kind=kind), folder, on_state=progress)
    finally:
        progress.close()
    # the run's own records: its branch switches (2D) and every increment's largest
    # segment mean wall pressure (history.csv's sigma_n_segment_max_bar)
    switches = [b["u1_bar"] for b in o.summary.get("branch_switches", [])]
    peaks = [r["sigma_n_segment_max_bar"] for r in o.writer.history if r["u1_bar"] > 0]
    out = [s for s, _ in o.writer.recorded]
    if o.summary.get("last_converged_recorded"):
        out = out[:-1]   # written for the user, not one of the case's records
    why = f"{o.reason} ({o.where})" if o.status != "completed" else ""
    return out, why, switches, peaks


def _on_grid(z, zs, values):
    """Linear interpolation at z of the finite values (the 2D corner point has none)."""
    ok = np.isfinite(values)
    return np.interp(z, zs[ok], values[ok])


def width_profile(fields, levels):
    """Across-width statistics of the 2D field at rows of vertices near ``levels``.

    Returns rows (z_bar, mean sigma_zz over the width, (max - min)/mean of sigma_zz,
    |tau_xz|/sigma_zz at mid-width). The slice theory has no shear inside a slice;
    on the axis the 2D shear vanishes by symmetry (the full-width test shows it to
    round-off), so it is read half way to the wall.
    """
    p = fields["points"]
    stress = fields["point_data"]["stress"]
    szz, sxz = stress[:, 8], stress[:, 2]
    zs = np.unique(np.round(p[:, 2], 10))
    out = []
    for lev in levels:
        z = zs[np.argmin(np.abs(zs - lev))]
        row = np.isclose(p[:, 2], z) & (p[:, 0] >= -1e-12)
        x, s, t = p[row, 0], szz[row], sxz[row]
        o = np.argsort(x)
        x, s, t = x[o], s[o], t[o]
        mean = float(np.trapezoid(s, x) / (x[-1] - x[0])) if x[-1] > x[0] else float(s.mean())
        xm = 0.5 * x[-1]
        mid = abs(float(np.interp(xm, x, t))) / abs(float(np.interp(xm, x, s)))
        out.append((float(z), mean, float((s.max() - s.min()) / abs(mean)), mid))
    return out


def run_compare(case: Case, out, quiet: bool = True) -> list[dict]:
    """Run the three models and write the comparison into ``out``; returns the table rows.

    Progress of each model's run on stderr unless ``quiet``
    (:class:`fem_hopper.progress.Progress`)."""
    out = Path(out)
    res = {m: _recorded(case, m, out / m, quiet) for m in MODELS}
    radial = radial_field(case.theta_w, case.wall_friction, case.phi)
    th = SliceTheory.from_case(case)
    passive = (lambda zz: case.wall_factor * th.top.sigma_x(zz)) if case.plasticity else None
    n = min(len(res[m][0]) for m in MODELS)
    rows, table = [], []
    for i in range(n):
        st = {m: res[m][0][i] for m in MODELS}
        # the grid spans what every model covers (the 1D FE's values are at its
        # quadrature points, inside [1, N]): no extrapolation
        z = np.linspace(max(st[m].z_bar[0] for m in MODELS),
                        min(st[m].z_bar[-1] for m in MODELS), GRID)
        corner = st["2d"].corner_z_bar
        away = z > corner
        sn = {m: _on_grid(z, st[m].z_bar, st[m].wall_pressure(case.wall_factor))
              for m in MODELS}
        u1 = st["theory"].u1_bar
        for j in range(GRID):
            rows.append([i, u1, z[j]] + [sn[m][j] for m in MODELS])
        forces = {m: wall_forces(case, st[m]) for m in MODELS}
        table.append(dict(_metrics(case, i, u1, z, away, sn, st),
                          radial=_against_radial(z, sn, st["2d"], radial, passive),
                          forces=forces))
        plot_compare(case, z, sn, u1, out / f"compare_{i:04d}.png", corner, radial,
                     {m: segment_means(case, forces[m]) for m in ("theory", "2d")})
    with open(out / "comparison.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["state", "u1_bar", "z_bar"] + [f"sigma_n_bar_{m}" for m in MODELS])
        w.writerows(rows)
    _write_forces(out / "comparison_wall_forces.csv", table)
    # the 2D States say where their wall values are read (above the outlet corner)
    corner = res["2d"][0][0].corner_z_bar if res["2d"][0] else float("nan")
    verdict = _verdict(case, table, {m: res[m][3] for m in MODELS}, corner)
    _write_md(case, out, table, {m: res[m][1] for m in MODELS}, corner, res["2d"][2], verdict)
    return table


def _against_radial(z, sn, st2d, radial, passive):
    """Ratios to the radial field's sigma_n = z S_n / cos theta_w over RADIAL_WINDOW.

    (median, min, max) of the 2D wall pressure and of the slice theory's fully
    passive one (stage 3) over the radial field's, and the 2D plastic fraction of
    the triangles whose centroids lie in the window; None without a radial field.
    """
    if not radial.exists:
        return None
    sel = (z > RADIAL_WINDOW[0]) & (z < RADIAL_WINDOW[1])
    ref = z[sel] * radial.sigma_n_over_gamma_z

    def stats(v):
        q = v / ref
        return float(np.median(q)), float(q.min()), float(q.max())

    return {"2d": stats(sn["2d"][sel]),
            "stage3": stats(passive(z[sel])) if passive is not None else None,
            "plastic_fraction_2d": plastic_fraction_in(st2d.fields, RADIAL_WINDOW)}


def plastic_fraction_in(fields, window):
    """Mean plastic fraction of the 2D triangles whose centroids lie in window (z_bar)."""
    p, (_, tri) = fields["points"], fields["cells"][0]
    zc = p[tri, 2].mean(axis=1)
    inside = (zc > window[0]) & (zc < window[1])
    return float(fields["cell_data"]["plastic_fraction"][inside].mean())


def _metrics(case, i, u1, z, away, sn, st):
    st2d, st1d = st["2d"], st["1d"]
    th, d1, d2 = sn["theory"], sn["1d"], sn["2d"]
    scale = np.abs(th).max()
    k = {m: int(np.argmax(np.where(away, sn[m], -np.inf))) for m in MODELS}
    levels = 1 + (case.N - 1) * np.array([0.25, 0.5, 0.75])
    wp = width_profile(st2d.fields, levels)
    sz1 = {round(lev, 6): float(np.interp(lev, st1d.z_bar, st1d.sigma_z_bar)) for lev in levels}
    top = z > 1 + TOP_FRACTION * (case.N - 1)
    body = away & ~top
    return {
        "state": i, "u1_bar": u1,
        "regions": {name: (float(np.abs(d2 - th)[sel].max() / scale),
                           float(np.median((d2 - th)[sel]) / scale))
                    for name, sel in (("body", body), ("top", top))},
        "zones": {m: intervals(st[m].z_bar, st[m].zone) for m in ("theory", "2d")},
        "max_1d_vs_theory": float(np.abs(d1 - th).max() / scale),
        "max_2d_vs_theory": float(np.abs(d2 - th)[away].max() / scale),
        "max_2d_vs_1d": float(np.abs(d2 - d1)[away].max() / np.abs(d1).max()),
        "peak": {m: (float(sn[m][k[m]]), float(z[k[m]])) for m in MODELS},
        "width": wp,
        "sigma_z_1d_at_levels": sz1,
    }


def _write_forces(path, table):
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


def _verdict(case, table, peaks, corner):
    """One line a zone: body, top quarter, near the outlet, and the overpressure."""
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
    return lines


def _segment_verdict(table, corner, top):
    """The verdict's line on the segment forces of the body of the wall and the total."""
    lo, hi = table[0]["forces"]["theory"][:2]
    body = (lo >= corner - 1e-12) & (hi <= top + 1e-12)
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
            f"refinement, its pointwise sigma_n does not; {where}): {seg} over the "
            f"{len(table)} states; total wall force 2D / theory {min(totals):.3f} to "
            f"{max(totals):.3f}. The plots draw them as steps.")


def _write_md(case, out, table, failures, corner, switches=(), verdict=()):
    lines = [f"# Slice theory, 1D and 2D on {case.title or case.source}", "",
             (f"theta_w = {case.theta_w:g} deg, mu = {case.wall_friction:g} deg, "
             f"phi = {case.phi:g} deg, nu = {case.nu:g}, N = {case.N:g}. Normalised units "
             "(sigma_bar = sigma/(gamma z1)), compression positive. 2D differences and "
             f"peaks over z_bar > {corner:g}: the outlet corner is singular."), ""]
    lines += ["## Verdict", "", *verdict, ""]
    lines += [("Each model's own run, as `fem-hopper run` writes it (summary.json, "
               "history.csv, wall_forces.csv, fields.pvd, plots), is in "
               + ", ".join(f"`{m}/`" for m in MODELS) + "."), ""]
    for m, why in failures.items():
        if why:
            lines += [(f"**The {m} run stopped early**: {why}. Only the states it reached "
                      "are compared."), ""]
    if switches:
        lines += [("**The 2d run switched branch** at a bifurcation (a near-zero or "
                   "negative eigenvalue of its tangent; `2d/summary.json` lists them under "
                   "`branch_switches`) "
                   "at u1_bar = "
                   + ", ".join(f"{u:.4g}" for u in switches) + "."), ""]
    lines += [("| state | u1_bar | 1D vs theory | 2D vs theory | 2D vs 1D | peak theory (z) "
              "| peak 1D (z) | peak 2D (z) |"),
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
