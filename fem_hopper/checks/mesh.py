"""How far a 2D run's wall loads move on its mesh refined once (``--check-mesh``).

Example
-------
>>> effect = {"triangles": 960, "segment_change_over_peak_wall_force": 0.012,
...           "segment": 3, "at_u1_bar": 6.0, "total_change_over_peak_wall_force": 0.001,
...           "envelope_change_over_peak_wall_force": 0.004}
>>> mesh_line(effect, 240)[:61]
'--check-mesh: on the mesh refined once (240 -> 960 triangles)'
"""

from __future__ import annotations

from collections.abc import Callable

from ..case import Case
from .runs import second_run

# how far the default mesh density's segment forces move on a mesh of half its element
# size, over the peak wall force, on the robustness grid's half fraction: the largest
# change of a segment force and of a segment's envelope, and the rows whose segment
# change is within their own branch noise (verification/mesh_effect.csv)
DEFAULT_MESH_SEGMENT, DEFAULT_MESH_ENVELOPE = 0.046349, 0.02114
DEFAULT_MESH_ROWS_WITHIN_NOISE = (0, 8)


def default_density_words() -> str:
    """What the robustness grid measured of the default mesh density, for ``check``."""
    within, rows = DEFAULT_MESH_ROWS_WITHIN_NOISE
    return (f"on the robustness grid a wall segment force of the default mesh moves by up "
            f"to {100 * DEFAULT_MESH_SEGMENT:.2g} % of the peak wall force on half its "
            f"element size, the largest force a segment reaches by up to "
            f"{100 * DEFAULT_MESH_ENVELOPE:.2g} % (beyond the runs' branch noise on "
            f"{rows - within} of {rows} rows); --check-mesh measures this case's")


def default_density_summary(size_ratio: float) -> dict:
    """summary.json's ``mesh`` fields on its density."""
    return {"element_size_over_default": size_ratio,
            "default_density_effect_on_grid": {
                "segment_change_over_peak_wall_force": DEFAULT_MESH_SEGMENT,
                "envelope_change_over_peak_wall_force": DEFAULT_MESH_ENVELOPE,
                "rows_within_branch_noise": (f"{DEFAULT_MESH_ROWS_WITHIN_NOISE[0]} of "
                                             f"{DEFAULT_MESH_ROWS_WITHIN_NOISE[1]}"),
                "measured_by": "verification/mesh_effect.py (verification/mesh_effect.csv): "
                               "the default mesh h against h/2",
                "note": "the grid's largest, not this run's: --check-mesh measures this "
                        "run's"}}


def refined_mesh_effect(case: Case, model, forces: dict,
                        progress: Callable | None = None) -> dict:
    """Run ``case`` again on ``model``'s mesh refined once (``model.refined()``: every
    triangle split in four) and compare its wall loads
    (:func:`~fem_hopper.checks.runs.force_change`).

    Returns the refined mesh's ``triangles`` and the change's fields, or the reason
    the refined run stopped (``refined_run_failed``). The change includes the run's
    branch noise (:mod:`fem_hopper.checks.regularisation`).
    """
    fine = model.refined()
    change, why = second_run(fine, forces, progress)
    out = {"triangles": int(fine.mesh.t.shape[1]), "refinements": fine.refinements}
    return {**out, "refined_run_failed": why} if change is None else {**out, **change}


def mesh_line(effect, triangles):
    """One line on the --check-mesh run's outcome."""
    head = (f"--check-mesh: on the mesh refined once ({triangles} -> "
            f"{effect['triangles']} triangles)")
    if "refined_run_failed" in effect:
        return f"{head} the run stopped: {effect['refined_run_failed']}"
    return (f"{head} a wall segment force moves by "
            f"{100 * effect['segment_change_over_peak_wall_force']:.3g} % of the peak wall "
            f"force (segment {effect['segment']}, u1_bar {effect['at_u1_bar']:.4g}), the total "
            f"by {100 * effect['total_change_over_peak_wall_force']:.3g} %, the largest segment "
            f"force it reaches by {100 * effect['envelope_change_over_peak_wall_force']:.3g} %")
