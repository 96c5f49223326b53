"""The first paragraph of ``comparison.md``: does vertical flow hold here, and by how much
do the 1D slice and the 2D wedge differ?

The answer is read off the segment forces (``comparison_wall_forces.csv``): the 2D
loads that converge with the mesh. The wall is cut into the bottom quarter (next to
the outlet), the body (the middle half) and the top quarter (towards the free
surface), each segment by its mid-height; in each zone the ratio 2D / 1D of a
segment's normal force over every compared state gives a median and a range. The
slice model's vertical-flow assumption is said to hold in a zone where that median is
within ``HOLDS`` of 1. How sure the 2D figure is: its mesh effect where
``--check-mesh`` measured it, and the branch noise of a 2D segment force that the
robustness grid measured (``fem_hopper.checks.regularisation``; a run measures its
own with ``fem-hopper run --check-regularisation``).

Example
-------
>>> import numpy as np
>>> lo = np.linspace(1.0, 4.6, 10); hi = lo + 0.4
>>> one = np.ones(10)
>>> table = [{"forces": {"1d": (lo, hi, one), "2d": (lo, hi, 1.05 * one)}}]
>>> zones = zone_ratios(table, 5.0)
>>> [round(zones[z][0], 3) for z in ("outlet", "body", "top")]
[1.05, 1.05, 1.05]
"""

from __future__ import annotations

import numpy as np

# a zone's median 2D / 1D ratio within this of 1: the vertical-flow assumption holds
HOLDS = 0.10
ZONES = (("outlet", "next to the outlet (bottom quarter)"),
         ("body", "in the body of the wall (middle half)"),
         ("top", "towards the free surface (top quarter)"))


def zone_ratios(table, N) -> dict:
    """{zone: (median, min, max) of 2D / 1D segment normal force} over the states, and
    ``total``: (median, min, max) of the ratio of the total wall forces."""
    ratios = {name: [] for name, _ in ZONES}
    totals = []
    for row in table:
        lo, hi, one = row["forces"]["1d"][:3]
        two = row["forces"]["2d"][2]
        mid = 0.5 * (np.asarray(lo) + np.asarray(hi))
        quarter = 0.25 * (N - 1)
        zone = np.where(mid < 1 + quarter, 0, np.where(mid > N - quarter, 2, 1))
        ok = np.asarray(one) > 0
        for k, (name, _) in enumerate(ZONES):
            sel = ok & (zone == k)
            ratios[name] += list(np.asarray(two)[sel] / np.asarray(one)[sel])
        totals.append(float(np.sum(two) / np.sum(one)))
    out = {name: _stats(v) for name, v in ratios.items()}
    out["total"] = _stats(totals)
    return out


def _stats(values):
    return (float(np.median(values)), float(np.min(values)), float(np.max(values))) \
        if values else None


def answer(case, table, mesh_rows=None, noise=None, density=None) -> list[str]:
    """The paragraph (lines of markdown). ``mesh_rows``: --check-mesh's table, or None;
    ``noise``: the grid's branch noise of a segment force over the peak wall force;
    ``density``: (the 2D mesh's element size over the default's, the grid's largest
    change of a default-mesh segment force on half its element size), or None."""
    if not table:
        return ["No state was reached by all three models: nothing to compare."]
    zones = zone_ratios(table, case.N)
    said = []
    for name, where in ZONES:
        z = zones[name]
        if z is None:
            continue
        verb = "holds" if abs(z[0] - 1) <= HOLDS else "does not hold"
        said.append(f"{where} it {verb}: the 2D segment forces are {_pct(z[0])} of the 1D "
                    f"slice's in median ({_pct(z[1])} to {_pct(z[2])} over the states)")
    total = zones["total"]
    lines = [
        (f"**Does vertical flow hold here?** Over the {len(table)} compared states "
         f"(u1_bar up to {table[-1]['u1_bar']:.4g}), with the slice model's assumption "
         f"said to hold where the 2D {case.shape}'s wall loads are within {HOLDS:.0%} of "
         f"the 1D slice's: " + "; ".join(said) + f". The total wall force of the 2D "
         f"{case.shape} is "
         f"{_pct(total[0])} of the 1D slice's ({_pct(total[1])} to {_pct(total[2])})."),
        "",
        "**How sure is the 2D figure?** " + _sureness(mesh_rows, noise, density),
    ]
    return lines


def _pct(ratio):
    return f"{ratio:.0%}" if abs(ratio - 1) >= 0.005 else f"{ratio:.1%}"


def _sureness(mesh_rows, noise, density=None):
    if mesh_rows:
        worst = max(r["segment_change"] for r in mesh_rows)
        mesh = (f"Refining its mesh once moves a 2D segment force by at most {worst:.1%} "
                "of the largest (`--check-mesh`, below).")
    else:
        mesh = ("Its own mesh effect was not measured (`fem-hopper compare --check-mesh` "
                "measures it)")
        if density and density[1]:
            size = ("is the default density" if abs(density[0] - 1) < 0.05 else
                    f"has {density[0]:.2g} x the default element size")
            mesh += (f"; its mesh {size}, and on the (plane wedge) robustness grid a "
                     f"segment force of the default mesh moves by up to {density[1]:.1%} of "
                     "the peak wall force on half its element size")
        mesh += "."
    if noise:
        noise_said = (f" On the (plane wedge) robustness grid a single 2D segment force "
                      f"carries a branch noise of up to {noise:.1%} of the peak wall force "
                      "(the non-unique "
                      "increments of the non-associated model); `fem-hopper run "
                      "--check-regularisation` measures a run's own.")
    else:
        noise_said = (" Its branch noise (the non-unique increments of the non-associated "
                      "model) is measured by `fem-hopper run --check-regularisation`.")
    return mesh + noise_said + " Differences smaller than these are not the model's."
