"""``fem-hopper chart``: the slice theory (or the 1D FE) over a grid of (theta_w, mu, phi, N).

A sweep file (TOML) lists the grid; every point is a normalised case (gamma = E =
z1 = 1) run through the theory's key results (or, with ``model = "1d"``, the 1D
FE's, :mod:`fem_hopper.studies.chart_fe`), in parallel local processes or on a Dask
cluster. Writes
``chart.csv`` (one row a point; invalid points are kept, with the reason) and
heat maps of the overpressure factors, the peak wall pressure over the filling
maximum and over the EN 1991-4 discharge pressure, and the outlet displacement at
which the switch starts.

Example sweep::

    [sweep]
    theta_w = [15.0, 20.0, 25.0, 30.0]
    wall_friction = [20.0, 25.0, 30.0]
    phi = [30.0, 35.0]
    N = [5.0, 15.0]
    nu = 0.3333333333333333      # optional, default 1/3
    model = "theory"             # optional: "theory" (default) or "1d"
    shape = "wedge"              # optional: "wedge" (default) or "cone"
"""

from __future__ import annotations

import csv
import itertools
import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import NamedTuple

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ..case import SHAPES, read_toml
from ..errors import CaseError, TheoryInvalidError
from ..theory.kinematics import flow_pattern, mass_flow
from ..theory.model import key_results
from ..theory.radial import radial_field
from .chart_fe import fe_point
from .grid import AXES, case_of, en_discharge_max

MODELS = ("theory", "1d")
RADIAL_COLUMNS = ("radial_sigma_n_over_gamma_z", "mass_flow")
RADIAL_STEPS = 100
METRICS = ("overpressure_local", "overpressure_global", "peak_over_filling",
           "peak_over_en_discharge", "u1_bar_switch")


class Sweep(NamedTuple):
    """A sweep file, validated: the grid {axis: [values]}, nu, the model and the
    hopper's shape."""

    grid: dict
    nu: float
    model: str
    shape: str


class GridPoint(NamedTuple):
    """One point of a chart, as the workers get it."""

    theta_w: float
    mu: float
    phi: float
    N: float
    nu: float
    model: str = "theory"
    shape: str = "wedge"


def load_sweep(path) -> Sweep:
    """The sweep file at ``path``, validated."""
    path = Path(path)
    data = read_toml(path, "sweep file")
    sweep = data.get("sweep")
    if not isinstance(sweep, dict):
        raise CaseError(f"{path}: needs a [sweep] table with {', '.join(AXES)}")
    unknown = set(sweep) - set(AXES) - {"nu", "model", "shape"}
    if unknown:
        raise CaseError(f"{path}: [sweep] unknown key '{min(unknown)}' "
                        f"(allowed: {', '.join(AXES)}, nu, model, shape)")
    model = sweep.get("model", "theory")
    if model not in MODELS:
        raise CaseError(f"{path}: [sweep] model = {model!r} is not one of "
                        f"{', '.join(MODELS)}")
    shape = sweep.get("shape", "wedge")
    if shape not in SHAPES:
        raise CaseError(f"{path}: [sweep] shape = {shape!r} is not one of "
                        f"{', '.join(SHAPES)}")
    grid = {}
    for axis in AXES:
        v = sweep.get(axis)
        if not isinstance(v, list) or not v or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            raise CaseError(f"{path}: [sweep] {axis} = {v!r} is not a non-empty list of numbers")
        grid[axis] = [float(x) for x in v]
    for axis, lo, hi in (("theta_w", 0, 90), ("wall_friction", 0, 90), ("phi", 0, 90)):
        bad = [x for x in grid[axis] if not lo < x < hi and not (axis == "wall_friction"
                                                                and x == 0)]
        if bad:
            raise CaseError(f"{path}: [sweep] {axis} value {bad[0]!r} is outside ({lo}, {hi})")
    if any(x <= 1 for x in grid["N"]):
        raise CaseError(f"{path}: [sweep] N value {min(grid['N'])!r} is not > 1")
    nu = sweep.get("nu", 1 / 3)
    if not isinstance(nu, (int, float)) or not -1 < nu < 0.5:
        raise CaseError(f"{path}: [sweep] nu = {nu!r} is outside (-1, 0.5)")
    return Sweep(grid, float(nu), model, shape)


def point(p: GridPoint):
    """Key results of one grid point (a dict); invalid points carry the reason. The
    slice theory's, or the 1D FE's for ``p.model`` "1d"
    (:func:`fem_hopper.studies.chart_fe.fe_point`)."""
    theta_w, mu, phi, N, nu = p[:5]
    if p.model == "1d":
        return fe_point(theta_w, mu, phi, N, nu, p.shape)
    row = dict(zip(AXES, (theta_w, mu, phi, N)), valid=False, reason="")
    try:
        case = case_of(theta_w, mu, phi, N, nu, shape=p.shape)
        ok, why = case.theory_validity()
        if not ok:
            row["reason"] = why
            return row
        # coarser scans than a single run's: over a 48-point grid the peak agrees
        # with it to 2.3e-9 and the filling maximum to 3.7e-6, at 6.6 ms a point
        kr = key_results(case, scan=41, points=401, refine=2)
    except (CaseError, TheoryInvalidError, ValueError) as exc:
        row["reason"] = str(exc)
        return row
    row.update(valid=True, overpressure_local=kr["overpressure_local"],
               overpressure_global=kr["overpressure_global"],
               peak_over_filling=kr["sigma_n_bar_peak"] / kr["sigma_n_bar_max_filling"],
               peak_over_en_discharge=kr["sigma_n_bar_peak"] / en_discharge_max(case),
               u1_bar_switch=kr["u1_bar_first_passive"])
    return row


def radial_point(args):
    """(theta_w, mu, phi, shape) -> the chart's radial-field columns (independent of N
    and nu): the field of that geometry and its flow pattern (the wedge's kinematic
    criterion, the cone's Jenike limit).

    100 RK4 steps: S_n to ~2e-10 relative (the step study's 200 give 1e-11), at
    about 6 ms a triple.
    """
    theta_w, mu, phi, shape = args
    f = radial_field(theta_w, mu, phi, shape, steps=RADIAL_STEPS)
    flow = (mass_flow(f) if shape == "wedge"
            else flow_pattern(theta_w, mu, phi, shape)["mass_flow"])
    return {"radial_sigma_n_over_gamma_z": f.sigma_n_over_gamma_z, "mass_flow": flow}


def _map(fun, items, workers, scheduler, done=None):
    """fun over items, in order: on a Dask cluster, local processes or serially;
    ``done()`` is called as each result arrives (in order; at once on Dask)."""
    done = done or (lambda: None)
    if scheduler:
        try:
            from dask.distributed import Client
        except ImportError:
            raise CaseError("--scheduler needs Dask: pip install -e '.[dask]'") from None
        with Client(scheduler) as client:
            out = client.gather(client.map(fun, items, pure=False))
        for _ in out:
            done()
        return out
    out = []
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            for r in pool.map(fun, items, chunksize=max(1, len(items) // (4 * workers))):
                out.append(r)
                done()
        return out
    for p in items:
        out.append(fun(p))
        done()
    return out


def run_chart(grid: dict, nu: float, workers: int = 1, scheduler: str | None = None,
              model: str = "theory", done=None, shape: str = "wedge") -> list[dict]:
    """Rows of every grid point, in grid order.

    ``workers`` local processes, or, with ``scheduler`` (a Dask scheduler address,
    e.g. ``tcp://host:8786``), the workers of an existing Dask cluster. ``model``
    is "theory" (the slice theory) or "1d" (the 1D FE, some 100x slower a point);
    ``shape`` the hoppers' "wedge" or "cone".
    Every row also carries the radial stress field's wall pressure and the flow
    pattern (:func:`radial_point`), computed once per (theta_w, mu, phi).
    ``done()`` is called once per grid point computed (a progress bar).
    """
    pts = [GridPoint(*p, nu, model, shape)
           for p in itertools.product(*(grid[a] for a in AXES))]
    rows = _map(point, pts, workers, scheduler, done)
    triples = sorted({p[:3] for p in pts})
    radial = dict(zip(triples, _map(radial_point, [(*t, shape) for t in triples], workers,
                                    scheduler)))
    return [dict(r, **radial[p[:3]]) for r, p in zip(rows, pts)]


def write_chart(rows: list[dict], grid: dict, out, model: str = "theory",
                shape: str = "wedge") -> list[str]:
    out = Path(out)
    cols = list(AXES) + ["valid"] + list(METRICS) + list(RADIAL_COLUMNS) + ["reason"]
    with open(out / "chart.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in rows:
            w.writerow([r.get(c, "") for c in cols])
    return [heat_map(rows, grid, m, out / f"{m}.png", model, shape) for m in METRICS]


def _ticks(n, most=8):
    """Indices of at most ``most`` evenly spread tick positions out of n."""
    return list(range(0, n, max(1, math.ceil(n / most))))


# panels with at most this many cells print their values in the cells
ANNOTATE_CELLS = 64
# up to this many panels each has its own colour scale; more share one per N column
# (a colour bar a panel took 20 s more on the 10,000-point chart's 20 panels)
PANEL_SCALES = 8


def _panel(rows_by_key, th, mu, phi, N, metric):
    """(values on the (mu, theta_w) grid, invalid cells) of one (phi, N) panel."""
    Z = np.full((len(mu), len(th)), np.nan)
    bad = []
    for a, t in enumerate(th):
        for b, m in enumerate(mu):
            r = rows_by_key[(t, m, phi, N)]
            if r["valid"]:
                Z[b, a] = r[metric]
            else:
                bad.append((a, b))
    return Z, bad


def heat_map(rows, grid, metric, path, model="theory", shape="wedge"):
    """theta_w across, wall friction up, one panel per (phi, N); invalid points crossed.

    Each panel has its own colour scale and colour bar (up to ``PANEL_SCALES``
    panels; beyond, one per N column): the factors differ several times between
    N = 5 and 15, and one shared scale flattens the smaller panels. Small panels
    (at most ``ANNOTATE_CELLS`` cells) print every value.
    """
    phis, Ns = grid["phi"], grid["N"]
    th, mu = grid["theta_w"], grid["wall_friction"]
    # no constrained layout and at most ~8 tick labels an axis: with them a
    # 10,000-point chart spent 30 s in layout alone
    fig, axes = plt.subplots(len(phis), len(Ns), figsize=(4.2 * len(Ns) + 0.6,
                                                          3.0 * len(phis) + 0.8),
                             squeeze=False)
    fig.subplots_adjust(left=0.1, right=0.95, bottom=0.07, top=0.9, hspace=0.55,
                        wspace=0.45)
    by_key = {(r["theta_w"], r["wall_friction"], r["phi"], r["N"]): r for r in rows}
    tx, ty = _ticks(len(th)), _ticks(len(mu))
    annotate = len(th) * len(mu) <= ANNOTATE_CELLS
    per_panel = len(phis) * len(Ns) <= PANEL_SCALES
    panels = {(i, j): _panel(by_key, th, mu, phi, N, metric)
              for i, phi in enumerate(phis) for j, N in enumerate(Ns)}

    def limits(arrays):
        finite = np.concatenate([a[np.isfinite(a)] for a in arrays])
        lo, hi = (finite.min(), finite.max()) if finite.size else (0.0, 1.0)
        return lo, hi if hi > lo else lo + 1e-12

    column = {j: limits([panels[(i, j)][0] for i in range(len(phis))]) for j in range(len(Ns))}
    for i, phi in enumerate(phis):
        for j, N in enumerate(Ns):
            ax = axes[i, j]
            Z, bad = panels[(i, j)]
            lo, hi = limits([Z]) if per_panel else column[j]
            im = ax.imshow(Z, origin="lower", aspect="auto", vmin=lo, vmax=hi, cmap="viridis")
            if per_panel or i == 0:
                bar = fig.colorbar(im, ax=ax if per_panel else axes[:, j].tolist(),
                                   fraction=0.06 if per_panel else 0.03, pad=0.03)
                bar.ax.tick_params(labelsize=7)
            if bad:
                ax.plot(*np.transpose(bad), "kx", ms=6, ls="none")
            if annotate:
                for (b, a), v in np.ndenumerate(Z):
                    if math.isfinite(v):
                        dark = v < lo + 0.5 * (hi - lo)
                        ax.text(a, b, f"{v:.3g}", ha="center", va="center", fontsize=6,
                                color="white" if dark else "black")
            ax.set_xticks(tx, [f"{th[a]:.3g}" for a in tx], fontsize=7)
            ax.set_yticks(ty, [f"{mu[b]:.3g}" for b in ty], fontsize=7)
            ax.set_title(f"phi = {phi:g}, N = {N:g}", fontsize=8)
            ax.set_xlabel("theta_w [deg]", fontsize=7)
            ax.set_ylabel("mu [deg]", fontsize=7)
    what = "slice theory; x: invalid, theory refused" if model == "theory" else \
        "1D FE; x: invalid, the run failed"
    scales = "one colour scale a panel" if per_panel else "one colour scale an N column"
    fig.suptitle(f"{metric}, {shape} ({what}); {scales}", fontsize=9)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path.name
