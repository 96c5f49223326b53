"""PNG plots of States (matplotlib, Agg). Normalised units, compression positive."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import meshio
import numpy as np
from matplotlib.lines import Line2D
from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

from ..post.wall_forces import segment_mean_pressure
from ..theory.en1991 import en_profiles
from ..theory.radial import radial_field

ZONE_COLOURS = {"passive": "#f4c7c3", "active": "#c6dbef"}


def _shade_zones(ax, state):
    """Shade the passive and active runs of z_bar; each zone named once in the legend."""
    zone = np.asarray(state.zone)
    z = state.z_bar
    start, named = 0, set()
    for i in range(1, len(zone) + 1):
        if i == len(zone) or zone[i] != zone[start]:
            if zone[start] in ZONE_COLOURS:
                label = None if zone[start] in named else f"{zone[start]} (plastic)"
                named.add(zone[start])
                ax.axhspan(z[start], z[i - 1], color=ZONE_COLOURS[zone[start]], alpha=0.6,
                           lw=0, label=label)
            start = i


def _legend_outside(ax):
    """The legend right of the axes, where it covers no curve."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=8)


def _shade_corner(ax, state):
    if math.isfinite(state.corner_z_bar) and state.corner_z_bar > 1.0:
        ax.axhspan(1.0, state.corner_z_bar, color="0.85", lw=0,
                   label="2D outlet corner (singular)")


def plot_state(case, state, path, kind):
    """sigma_z, sigma_x, sigma_y, sigma_n against z_bar, plastic zones shaded."""
    fig, ax = plt.subplots(figsize=(8.0, 6))
    _shade_corner(ax, state)
    _shade_zones(ax, state)
    ax.plot(state.sigma_z_bar, state.z_bar, label="sigma_z_bar")
    ax.plot(state.sigma_x_bar, state.z_bar, label="sigma_x_bar")
    ax.plot(state.sigma_y_bar, state.z_bar,
            label="sigma_y_bar (hoop)" if case.shape == "cone" else "sigma_y_bar")
    ax.plot(state.wall_pressure(case.wall_factor), state.z_bar, "k", lw=2, label="sigma_n_bar")
    ax.set_xlabel("stress / (gamma z1), compression positive")
    ax.set_ylabel("z_bar = z / z1 (up from apex)")
    where = "along the wall" if kind == "2d" else "of the slices"
    ax.set_title(f"{kind}, {case.shape}: {state.stage}, u1_bar = {state.u1_bar:.4g}: the "
                 f"stresses {where}")
    _legend_outside(ax)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_sigma_n(case, states, path, kind, reference=None):
    """Wall pressure sigma_n_bar(z_bar) of every recorded state, one colour a state, its
    slice-theory curve (``reference``) dashed in the same colour; in 2D the pointwise
    values thin and the segment means (the loads that converge) as thick steps. The
    legend lists the states, then what each line style is, then the fixed references
    (the radial stress field, EN 1991-4), always in that order."""
    fig, ax = plt.subplots(figsize=(8.0, 6))
    _shade_corner(ax, states[0])
    p2 = states[0].wall_p2
    for i, s in enumerate(states):
        colour = f"C{i % 10}"
        ax.plot(s.wall_pressure(case.wall_factor), s.z_bar, color=colour,
                lw=0.7 if p2 else 2, label=f"u1_bar = {s.u1_bar:.4g}")
        if p2:
            _segment_steps(ax, segment_mean_pressure(case, s), colour, None)
        if reference is not None:
            r = reference[i]
            ax.plot(case.wall_factor * r.sigma_x_bar, r.z_bar, color=colour, ls="--",
                    lw=1.1, zorder=5)
    keys = []
    if p2:
        keys += [Line2D([], [], color="0.4", lw=0.7, label="thin: pointwise sigma_n"),
                 Line2D([], [], color="0.4", lw=2.2,
                        label="thick steps: segment means (wall_forces.csv)")]
    if reference is not None:
        keys.append(Line2D([], [], color="0.4", ls="--", lw=1.1,
                           label="dashed: slice theory, same colour (hidden where they agree)"))
    _radial_line(ax, radial_field(case.theta_w, case.wall_friction, case.phi, case.shape),
                 states[0].z_bar)
    _en_curves(ax, case)
    handles, labels = ax.get_legend_handles_labels()
    order = ([h for h, lab in zip(handles, labels) if lab.startswith("u1_bar")] + keys
             + [h for h, lab in zip(handles, labels) if not lab.startswith("u1_bar")])
    ax.set_xlabel("sigma_n_bar = sigma_n / (gamma z1), compression positive")
    ax.set_ylabel("z_bar = z / z1 (up from the apex)")
    ax.set_title(f"{kind}, {case.shape}: wall normal pressure")
    ax.legend(handles=order, loc="upper left", bbox_to_anchor=(1.02, 1.0),
              borderaxespad=0.0, fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _radial_line(ax, radial, z):
    """sigma_n = z S_n / cos theta_w of the radial stress field over z_bar <= 3."""
    if radial is None or not radial.exists:
        return
    zr = np.linspace(z[0], min(3.0, z[-1]), 50)
    # a colour outside the states' cycle (tab10), so that no state is taken for it
    ax.plot(zr * radial.sigma_n_over_gamma_z, zr, color="saddlebrown", ls=(0, (1, 1)), lw=2.5,
            label="radial stress field (near the outlet)")


def _en_curves(ax, case):
    """EN 1991-4 p_n for filling and discharge, in the same normalised units."""
    z = np.linspace(1.0, case.N, 200)
    try:
        loads, prof = en_profiles(case, z)
    except ValueError:
        return  # no EN discharge factor (wall friction above phi): nothing to draw
    kind = "steep" if loads.steep else "shallow"
    for name, style in (("filling", ":"), ("discharge", "-.")):
        ax.plot(prof[name]["p_n"], z, "k" + style, lw=1.2,
                label=f"EN 1991-4 {name} ({kind}, n = {getattr(loads, 'n_' + name):.3g})")


def plot_history(rows, path, kind):
    """The discharge against u1_bar: above, the peak wall pressure (the slice models'
    pointwise maximum and, in stage 2, the pressure at the moving interface; the 2D
    model's largest segment mean, its pointwise maximum thin and marked as the
    saw-tooth); below, the slice models' interfaces xi and eta, or for 2D the total
    normal and friction force on the wall."""
    rows = [r for r in rows if r["stage"] != "filling"]
    if not rows:
        return
    u = np.array([r["u1_bar"] for r in rows])
    two_d = kind == "2d"
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8.0, 6), sharex=True)
    peak = np.array([r["sigma_n_max_bar"] for r in rows])
    if two_d:
        a1.plot(u, [r["sigma_n_segment_max_bar"] for r in rows], "k.-", ms=3, lw=1.8,
                label="largest segment mean (wall_forces.csv)")
        a1.plot(u, peak, color="0.6", lw=0.7,
                label="pointwise maximum (saw-tooth: not the load to read)")
    else:
        a1.plot(u, peak, "k.-", ms=3, label="maximum over z")
        sn_xi = np.array([r["sigma_n_xi_bar"] for r in rows], dtype=float)
        if np.isfinite(sn_xi).any():
            a1.plot(u, sn_xi, "r--", lw=1.5, label="at the moving interface xi")
    a1.set_ylabel("sigma_n_bar")
    a1.set_title(f"{kind}: wall pressure during discharge")
    _legend_outside(a1)
    a1.grid(alpha=0.3)
    _history_lower(a2, rows, u, two_d)
    a2.set_xlabel("u1_bar = E u1 / (gamma z1^2)")
    a2.grid(alpha=0.3)
    if np.nanmin(u) > 0 and not math.isclose(np.nanmax(u), np.nanmin(u)):
        a2.set_xscale("log")
        # plain numbers, and no minor labels: log minor labels overlap on short ranges
        a2.xaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
        a2.xaxis.set_major_formatter(ScalarFormatter())
        a2.xaxis.set_minor_formatter(NullFormatter())
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _history_lower(ax, rows, u, two_d):
    """The lower history panel: the interfaces, or the 2D wall's total forces."""
    if two_d:
        ax.plot(u, [r["N_bar_wall"] for r in rows], ".-", ms=3, label="N_bar_wall (normal)")
        ax.plot(u, [r["T_bar_wall"] for r in rows], ".-", ms=3,
                label="T_bar_wall (friction drag)")
        ax.set_ylabel("force / (gamma z1^2)")
    else:
        for key, label in (("xi_bar", "xi_bar (top of outlet passive zone)"),
                           ("eta_bar", "eta_bar (bottom of top zone)")):
            values = np.array([r[key] for r in rows], dtype=float)
            # a curve only where it has values: an all-nan one is an empty legend entry
            if np.isfinite(values).any():
                ax.plot(u, values, ".-", ms=3, label=label)
        ax.set_ylabel("z_bar")
    if ax.get_legend_handles_labels()[0]:
        _legend_outside(ax)


def plot_plastic_zone(vtu, path, state):
    """The 2D plastic zone: each triangle's plastic fraction over the mesh in metres,
    the wall, the axis and the outlet named, the colour bar beside the drawing."""
    mesh = meshio.read(vtu)
    cells = next(c.data for c in mesh.cells if c.type.startswith("triangle"))
    frac = next(v for (c, v) in zip(mesh.cells, mesh.cell_data["plastic_fraction"])
                if c.type.startswith("triangle"))
    x, z = mesh.points[:, 0], mesh.points[:, 2]   # the VTU's plane is x-z
    fig, ax = plt.subplots(figsize=(6.0, 6.5))
    tpc = ax.tripcolor(x, z, cells[:, :3], facecolors=frac, cmap="Reds", vmin=0.0, vmax=1.0,
                       edgecolors="0.75", linewidth=0.15)
    fig.colorbar(tpc, ax=ax, shrink=0.7, pad=0.12,
                 label="plastic fraction (share of the triangle's quadrature points on "
                       "the yield surface)")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m] (from the axis)")
    ax.set_ylabel("z [m] (up from the apex)")
    ax.set_title(f"2d: plastic zone, {state.stage}, u1_bar = {state.u1_bar:.4g}")
    top, bottom = z.max(), z.min()
    right = x[np.isclose(z, top)].max()
    ax.annotate("wall", xy=(0.5 * (right + x[np.isclose(z, bottom)].max()), 0.5 * (top + bottom)),
                xytext=(12, 0), textcoords="offset points", ha="left", va="center")
    pad = 0.06 * (top - bottom)
    ax.set_ylim(bottom - pad, top + pad)
    ax.annotate("outlet", xy=(0.0, bottom), xytext=(2, -3), textcoords="offset points",
                ha="left", va="top")
    ax.annotate("free surface", xy=(0.0, top), xytext=(2, 3), textcoords="offset points",
                ha="left", va="bottom")
    if x.min() > -1e-12:
        ax.annotate("axis", xy=(0.0, 0.5 * (top + bottom)), xytext=(3, 0),
                    textcoords="offset points", ha="left", va="center", rotation=90)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def write_plots(out, case, kind, recorded, history, reference=None):
    """Every PNG of a run in ``out``: ``recorded`` is [(State, VTU path relative to
    out)] of the recorded states, ``history`` the history.csv rows as dicts."""
    states = [s for s, _ in recorded]
    for i, (s, vtu) in enumerate(recorded):
        if s.fields is not None:
            plot_plastic_zone(out / vtu, out / f"plastic_{i:04d}.png", s)
    for i, s in enumerate(states):
        plot_state(case, s, out / f"state_{i:04d}.png", kind)
    if states:
        plot_sigma_n(case, states, out / "sigma_n.png", kind, reference)
    plot_history(history, out / "history.png", kind)


def _segment_steps(ax, segments, color, label, lw=2.2, ls="-"):
    """Each segment's mean sigma_n_bar drawn over its height (wall_forces.csv / length)."""
    lo, hi, p = segments
    ax.plot(np.repeat(p, 2), np.column_stack([lo, hi]).ravel(), color=color, lw=lw, ls=ls,
            label=label)


def plot_compare(case, z, sn, u1, path, corner_z_bar, radial=None, segments=None):
    """The wall pressure of the three models at one state (2D corner zone shaded),
    with the radial stress field near the outlet where it exists.

    ``segments`` ({model: (z_bar_lo, z_bar_hi, mean sigma_n_bar)}) adds the 2D and
    theory segment means as steps: the 2D value to read, since its pointwise
    sigma_n is a saw-tooth that does not converge with the mesh (docs/models.md).
    """
    fig, ax = plt.subplots(figsize=(8.0, 6))
    ax.axhspan(1.0, corner_z_bar, color="0.85", lw=0, label="2D outlet corner (singular)")
    for m, style in (("theory", "k-"), ("1d", "C0--")):
        ax.plot(sn[m], z, style, lw=1.5, label=m)
    pointwise = "2d" if segments is None else "2d pointwise (saw-tooth)"
    ax.plot(sn["2d"], z, "C3-", lw=1.5 if segments is None else 0.8,
            alpha=1.0 if segments is None else 0.6, label=pointwise)
    if segments is not None:
        _segment_steps(ax, segments["theory"], "k", "theory, segment mean", lw=1.0, ls=":")
        _segment_steps(ax, segments["2d"], "C3", "2d, segment mean (wall_forces.csv)")
    _radial_line(ax, radial, z)
    ax.set_xlabel("sigma_n_bar = sigma_n / (gamma z1)")
    ax.set_ylabel("z_bar")
    ax.set_title(f"wall pressure, u1_bar = {u1:.4g}\ntheta_w = {case.theta_w:g}, "
                 f"mu = {case.wall_friction:g}, phi = {case.phi:g} deg")
    _legend_outside(ax)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_peaks(curves, path):
    """``compare``'s figure: each model's largest segment mean wall pressure against
    u1_bar over the discharge (``curves``: {model: (u1_bar list, peak list)}), the
    loads that converge for every model, on one axis."""
    fig, ax = plt.subplots(figsize=(8.0, 4.5))
    # the theory dashed on top: where the 1D FE agrees with it, it would hide
    styles = {"theory": ("k", "--", 3), "1d": ("C0", "-", 2), "2d": ("C3", "-", 2)}
    for model, (u, p) in curves.items():
        colour, ls, z = styles.get(model, ("0.5", "-", 2))
        if len(u):
            ax.plot(u, p, color=colour, ls=ls, lw=1.6 if ls == "-" else 1.2, zorder=z,
                    label=model)
    ax.set_xlabel("u1_bar = E u1 / (gamma z1^2)")
    ax.set_ylabel("largest segment mean sigma_n_bar")
    ax.set_title("peak wall pressure during discharge (segment means, wall_forces.csv)")
    if all(len(u) and min(u) > 0 for u, _ in curves.values()):
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
    _legend_outside(ax)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
