"""``fem-hopper compare --check-mesh``: how far the 2D segment forces move when the
2D run is repeated on its mesh refined once.

The refined mesh splits every triangle into four (:class:`fem_hopper.wedge.WedgeFE`
``refine``): half the element size, the same grading, any mesh (generated or
``[model] mesh``). Its run goes into ``2d_refined/`` as ``fem-hopper run`` writes
it. Per state both runs reached: the largest change of a segment normal force
(``N_bar``, compression positive, per gamma z1^2) over that state's largest segment
force, the same over segments 2-10 (segment 1 holds the singular outlet corner),
and the change of the total over the total. The change includes the run's branch
noise (``fem-hopper run --check-regularisation``): on N = 5, psi = 0 cases a
non-unique increment can move a segment by 1-4 % of the peak wall force whatever
the mesh.

Example
-------
>>> import numpy as np
>>> from fem_hopper.studies.compare_mesh import segment_changes
>>> coarse = np.array([1.0, 2.0, 1.0])
>>> {k: round(v, 6) for k, v in segment_changes(coarse, coarse * 1.01).items()}
{'segment_change': 0.01, 'segment': 2, 'body_segment_change': 0.01, 'total_change': 0.01}
"""

from __future__ import annotations

import numpy as np

from ..post.wall_forces import wall_forces

# refinements of the 2D run's mesh (each splits every triangle into four)
REFINE = 1
# the coarse run's error from the refinement's change: with e_h = C h^p the change
# is e_h (1 - 2^-p), so e_h = change / (1 - 2^-p) <= 2 change for any order p >= 1
# (the observed orders of the convergence study are 0.9-2.4). A 2D - theory
# difference larger than that is the model's, not the mesh's
ERROR_PER_CHANGE = 2.0


def segment_changes(coarse: np.ndarray, fine: np.ndarray) -> dict:
    """Change of one state's segment normal forces from ``coarse`` to ``fine``.

    Returns the largest |change| over the largest coarse segment force, the
    segment where it is (numbered from 1 at the outlet), the same over segments
    2-10, and the change of the total over the coarse total.
    """
    d = np.abs(np.asarray(fine) - np.asarray(coarse))
    peak = float(np.abs(coarse).max())
    return {"segment_change": float(d.max()) / peak, "segment": int(np.argmax(d)) + 1,
            "body_segment_change": float(d[1:].max()) / peak,
            "total_change": abs(float(np.sum(fine) - np.sum(coarse)))
            / abs(float(np.sum(coarse)))}


def mesh_table(case, coarse_states, fine_states) -> list[dict]:
    """:func:`segment_changes` for every recorded state both runs reached (matched
    by u1_bar), with the u1_bar and both runs' segment forces."""
    fine = {round(s.u1_bar, 9): s for s in fine_states}
    rows = []
    for i, s in enumerate(coarse_states):
        other = fine.get(round(s.u1_bar, 9))
        if other is None:
            continue
        a, b = wall_forces(case, s)[2], wall_forces(case, other)[2]
        rows.append({"state": i, "u1_bar": s.u1_bar, "coarse": np.asarray(a),
                     "fine": np.asarray(b), **segment_changes(a, b)})
    return rows


def resolved_count(table, rows, body) -> tuple[int, int]:
    """(segment-states of the body whose |2D - theory| exceeds ERROR_PER_CHANGE
    times that segment's mesh change, body segment-states compared). ``table`` is
    the comparison's rows (their ``forces``), ``rows`` :func:`mesh_table`'s."""
    by_state = {r["state"]: r for r in rows}
    above = total = 0
    for r in table:
        m = by_state.get(r["state"])
        if m is None:
            continue
        th, d2 = r["forces"]["theory"][2], r["forces"]["2d"][2]
        change = np.abs(m["fine"] - m["coarse"])
        above += int(np.sum(np.abs(d2 - th)[body] > ERROR_PER_CHANGE * change[body]))
        total += int(np.sum(body))
    return above, total


def verdict_line(rows, triangles, why, counts) -> str:
    """The verdict's line on the 2D mesh effect (``rows`` None: not measured)."""
    if rows is None:
        return ("* **2D mesh effect**: not measured; `fem-hopper compare --check-mesh` runs "
                "the 2D model again on its mesh refined once and states how far its "
                "segment forces move.")
    if not rows:
        return f"* **2D mesh effect**: the refined 2D run reached no recorded state ({why})."
    worst = max(rows, key=lambda r: r["segment_change"])
    stopped = f" The refined run stopped: {why}." if why else ""
    above, total = counts
    return (f"* **2D mesh effect** (the 2D run again with every triangle split in four, "
            f"{triangles[0]} -> {triangles[1]} triangles, `2d_refined/`): segment forces "
            f"move by at most {worst['segment_change']:.2%} of the largest (u1_bar "
            f"{worst['u1_bar']:.4g}, segment {worst['segment']}; segments 2-10 "
            f"{max(r['body_segment_change'] for r in rows):.2%}), the total by at most "
            f"{max(r['total_change'] for r in rows):.2%}. In the body of the wall the 2D - "
            f"theory difference of a segment force exceeds {ERROR_PER_CHANGE:g} times its "
            f"mesh change on {above} of {total} segment-states: there the difference is the "
            f"2D model's, not its mesh's.{stopped}")


def mesh_md(rows) -> list[str]:
    """comparison.md's section on the mesh check (empty when it did not run)."""
    if rows is None:
        return []
    lines = ["", "## The 2D mesh effect (`--check-mesh`)", "",
             ("The 2D run on the same mesh refined once (every triangle split in four; "
              "`2d_refined/`): per state the largest change of a segment force over the "
              "largest segment force, over segments 2-10 only, and the change of the "
              "total. It includes the run's branch noise."), "",
             "| state | u1_bar | largest segment change (segment) | segments 2-10 | total |",
             "|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['state']} | {r['u1_bar']:.4g} | {r['segment_change']:.2%} "
                     f"({r['segment']}) | {r['body_segment_change']:.2%} | "
                     f"{r['total_change']:.2%} |")
    return lines
