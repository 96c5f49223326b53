"""``fem-hopper compare``: slice theory, 1D slice FE and 2D FE (wedge or cone) on one case.

Writes ``comparison.csv`` (z_bar and sigma_n_bar of each model at each recorded
state, on a common grid), ``comparison_wall_forces.csv`` (each model's segment
wall forces, :mod:`fem_hopper.post.wall_forces`), ``compare_NNNN.png`` (the three wall
pressures per state), one folder per model (``theory/``, ``1d/``, ``2d/``: what
``fem-hopper run`` writes for it, summary.json included), and ``comparison.md``:
the differences (max, and at the peak) and how far the 2D stress departs from depending on z alone (the spread of sigma_z across
the width, the width-mean of sigma_z against the slice's sigma_z, the shear at
mid-width). Normalised units, compression positive. The 2D outlet corner is a
stress singularity: 2D differences are taken over z_bar > 1.2. The verdict and the
files are written by :mod:`.compare_report`; ``--check-mesh``'s second 2D run on the
refined mesh is measured by :mod:`.compare_mesh`.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..case import Case, with_overrides
from ..checks.mesh import DEFAULT_MESH_SEGMENT
from ..checks.regularisation import GRID_ONE_PERCENT, GRID_TWICE_INCREMENTS
from ..errors import CaseError
from ..output.plots import plot_compare, plot_peaks
from ..output.progress import Progress
from ..post.wall_forces import segment_means, wall_forces
from ..run import planned_increments
from ..session import run_to_folder
from ..theory.radial import radial_field
from ..theory.slice_theory import SliceTheory
from ..wedge.model import WedgeFE
from . import compare_mesh
from .compare_answer import answer
from .compare_report import (
    MODELS,
    RADIAL_WINDOW,
    TOP_FRACTION,
    settings_2d,
    verdict,
    write_forces,
    write_md,
)

GRID = 201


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


class Recorded(NamedTuple):
    """One model's run in a comparison."""
    states: list       # its recorded States, end of filling first
    why: str           # why it stopped, "" when it completed
    peaks: list        # each discharge increment's largest segment mean wall pressure
    summary: dict      # its summary.json
    peak_u1: list      # the u1_bar of each of peaks


def _recorded(case, kind, folder, quiet=True, model=None, label=None) -> Recorded:
    """Run one model (``model``, else the case's) into ``folder`` (what ``fem-hopper
    run`` writes: summary.json, history.csv, wall_forces.csv, fields, plots); the
    peaks are for the overpressure factor."""
    progress = Progress(quiet, planned_increments(case), case.u1_bar_max,
                        label=label or kind)
    folder.mkdir(parents=True, exist_ok=True)
    try:
        o = run_to_folder(with_overrides(case, kind=kind), folder, model, on_state=progress)
    finally:
        progress.close()
    # every increment's largest segment mean wall pressure (history.csv's
    # sigma_n_segment_max_bar)
    rows = [r for r in o.writer.history if r["u1_bar"] > 0]
    peaks = [r["sigma_n_segment_max_bar"] for r in rows]
    out = [s for s, _ in o.writer.recorded]
    if o.summary.get("last_converged_recorded"):
        out = out[:-1]   # written for the user, not one of the case's records
    why = f"{o.reason} ({o.where})" if o.status != "completed" else ""
    return Recorded(out, why, peaks, o.summary, [r["u1_bar"] for r in rows])


# the discharge fractions compared when the case names no states of its own
DEFAULT_FRACTIONS = (0.25, 0.5, 0.75, 1.0)


def compared_states(case: Case) -> Case:
    """``case`` with the states to compare: its own ``record`` list, or, when it has
    none, the end of filling and u1_bar_max times each of ``DEFAULT_FRACTIONS`` (so
    that a comparison always covers the discharge, not the filling alone).

    >>> from fem_hopper.case import case_from_dict
    >>> c = case_from_dict({"hopper": {"theta_w": 30.0, "wall_friction": 20.0, "z1": 1.0,
    ...                                "z2": 5.0},
    ...                     "material": {"E": 1.0, "nu": 0.3, "phi": 30.0, "psi": 0.0,
    ...                                  "c": 0.0, "gamma": 1.0},
    ...                     "discharge": {"u1_bar_max": 8.0, "steps": 16}})
    >>> compared_states(c).record
    (2.0, 4.0, 6.0, 8.0)
    """
    if case.record:
        return case
    return with_overrides(case, record=tuple(f * case.u1_bar_max for f in DEFAULT_FRACTIONS))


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


def run_compare(case: Case, out, quiet: bool = True, check_mesh: bool = False) -> list[dict]:
    """Run the three models and write the comparison into ``out``; returns the table rows.

    Progress of each model's run on stderr unless ``quiet``
    (:class:`fem_hopper.output.progress.Progress`). With ``check_mesh`` the 2D model runs
    again on its mesh refined once (``2d_refined/``, :mod:`.compare_mesh`)."""
    out = Path(out)
    case = compared_states(case)
    res = {m: _recorded(case, m, out / m, quiet) for m in MODELS}
    mesh = _mesh_check(case, out, quiet, res["2d"]) if check_mesh else None
    radial = radial_field(case.theta_w, case.wall_friction, case.phi, case.shape)
    th = SliceTheory.from_case(case)
    passive = (lambda zz: case.wall_factor * th.top.sigma_x(zz)) if case.plasticity else None
    n = min(len(res[m].states) for m in MODELS)
    rows, table = [], []
    for i in range(n):
        st = {m: res[m].states[i] for m in MODELS}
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
    write_forces(out / "comparison_wall_forces.csv", table)
    plot_peaks({m: (res[m].peak_u1, res[m].peaks) for m in MODELS}, out / "peaks.png")
    # the 2D States say where their wall values are read (above the outlet corner)
    corner = res["2d"].states[0].corner_z_bar if res["2d"].states else float("nan")
    lines = verdict(case, table, {m: res[m].peaks for m in MODELS}, corner, mesh)
    settings = settings_2d(res["2d"].summary)
    noise = max(GRID_ONE_PERCENT, GRID_TWICE_INCREMENTS) or None
    size = res["2d"].summary.get("mesh", {}).get("element_size_over_default")
    lead = answer(case, table, None if mesh is None else mesh[0], noise,
                  None if size is None else (size, DEFAULT_MESH_SEGMENT))
    write_md(case, out, table, {m: res[m].why for m in MODELS}, corner, lines,
             None if mesh is None else mesh[0], settings, lead)
    return table


def _mesh_check(case, out, quiet, coarse):
    """The 2D run on its mesh refined once, against ``coarse`` (the 2D run's
    :func:`_recorded`): (mesh_table rows, (triangles coarse, fine), why the refined
    run stopped or "")."""
    fine = WedgeFE(with_overrides(case, kind="2d"), refine=compare_mesh.REFINE)
    refined = _recorded(case, "2d", out / "2d_refined", quiet, model=fine,
                        label="2d refined")
    rows = compare_mesh.mesh_table(case, coarse.states, refined.states)
    return rows, (coarse.summary["mesh"]["triangles"],
                  refined.summary["mesh"]["triangles"]), refined.why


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

