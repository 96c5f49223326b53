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
