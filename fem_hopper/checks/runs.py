"""Two runs of one case compared by their wall segment forces.

The measure of every check: the wall's normal force on 10 equal segments
(:func:`fem_hopper.post.wall_forces.wall_forces`, ``N_bar`` compression positive,
per gamma z1^2) at the states both runs reached, against the peak wall force
(the largest total normal force on the wall over the run). Beside the largest
state-by-state change of a segment: the same over the largest single segment
force, the change of the total, and the change of each segment's envelope (its
largest force over the states compared, the load a design takes from a run).

Example
-------
>>> import numpy as np
>>> a = {1.0: np.array([1.0, 2.0]), 2.0: np.array([1.5, 4.0])}
>>> b = {1.0: np.array([1.0, 2.01]), 2.0: np.array([1.5, 4.02]), 3.0: np.ones(2)}
>>> {k: round(v, 6) if isinstance(v, float) else v for k, v in force_change(a, b).items()}
{'segment_change_over_peak_wall_force': 0.003636, 'segment_change_over_peak_segment_force': 0.005, 'total_change_over_peak_wall_force': 0.003636, 'envelope_change_over_peak_wall_force': 0.003636, 'at_u1_bar': 2.0, 'segment': 2, 'states_compared': 2}
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..case import Case
from ..errors import SolverError
from ..post.wall_forces import wall_forces
from ..run import run


def segment_normal_forces(case: Case, state) -> np.ndarray:
    """N_bar of the 10 wall segments of one State (compression positive)."""
    return np.asarray(wall_forces(case, state)[2])


def force_change(forces: dict, other: dict) -> dict:
    """Largest change of a segment force between two runs, over the peak of the first.

    ``forces`` and ``other`` map u1_bar (rounded alike) to the segment N_bar
    arrays; only the u1_bar both hold are compared (cut steps add states of their
    own). Segments are numbered from 1 at the outlet.
    """
    common = sorted(set(forces) & set(other))
    if not common:
        raise ValueError("the two runs share no state")
    peak = max(float(np.abs(forces[k]).max()) for k in common)
    peak_total = max(abs(float(forces[k].sum())) for k in common)
    diff, at = max((float(np.abs(forces[k] - other[k]).max()), k) for k in common)
    total = max(abs(float(forces[k].sum() - other[k].sum())) for k in common)
    segment = int(np.argmax(np.abs(forces[at] - other[at]))) + 1
    envelope = float(np.abs(np.max([forces[k] for k in common], axis=0)
                            - np.max([other[k] for k in common], axis=0)).max())
    return {"segment_change_over_peak_wall_force": diff / peak_total,
            "segment_change_over_peak_segment_force": diff / peak,
            "total_change_over_peak_wall_force": total / peak_total,
            "envelope_change_over_peak_wall_force": envelope / peak_total,
            "at_u1_bar": at, "segment": segment, "states_compared": len(common)}


def noise_ratio(half: float, control: float) -> float:
    """The control's segment change over the half change (both
    ``segment_change_over_peak_wall_force``): about 0.02 for a smooth effect of the
    value, about 1 where the half change is branch noise."""
    return control / half if half > 0 else float("nan")


def run_forces(model, progress: Callable | None = None) -> tuple[dict | None, str]:
    """({u1_bar: segment N_bar} of every state of ``model``'s run of its case, ""),
    or (None, where and why it stopped); ``progress`` sees each State."""
    case, forces = model.case, {}
    try:
        for state, _, _ in run(case, model):
            forces[round(state.u1_bar, 9)] = segment_normal_forces(case, state)
            if progress is not None:
                progress(state)
    except SolverError as exc:
        return None, f"{exc.where}: {exc}"
    return forces, ""


def second_run(model, forces: dict, progress: Callable | None = None) -> tuple[dict | None, str]:
    """:func:`force_change` of ``model``'s run against ``forces``, or (None, why it
    stopped)."""
    other, why = run_forces(model, progress)
    return (None, why) if other is None else (force_change(forces, other), "")
