"""How much the 2D regularisations (the discharge viscosity, the micro-rotations'
length) and the mesh move the wall loads of one run.

The 2D model regularises discharge with a Duvaut-Lions viscosity (default
``fem_hopper.wedge.regularised.VISCOSITY_2D``). Its effect on what a run reports is
measured the way issue 15 asks: the same case run again with half of it, and the
largest change of a wall segment's normal force (``wall_forces``, 10 segments,
``N_bar`` compression positive, per gamma z1^2) over the states both runs
reached, against the peak wall force (the largest total normal force on the
wall over the run): the criterion is 1 % of it. Beside it, the same change over
the largest single segment force (stricter, 3-10x), the change of the total, and
the change of each segment's envelope (its largest force over the states
compared, the load a design takes from a run): in steady discharge the segment
forces of one run move from state to state by up to 1-1.6 % of the peak wall
force, and the viscosity shifts when they move, so the state-by-state change
can exceed the change of what the run's loads reach.

A run's own branch noise is measured by two controls: the same case with 1 % more
of the value (``CONTROL_FACTOR``), which no rate or size effect moves by more than
about a fiftieth of what halving does, and the same case in twice the discharge
increments (``STEPS_FACTOR``, :func:`increments_control`), which is no change of the
model. Where either moves a segment force as much as halving, the change is the
choice between the answers of a non-unique plastic increment, not the
regularisation's effect (``verification/branch_noise.py`` measures both over the
robustness grid). A small noise ratio alone proves no rate effect: a 1 % change need
not switch a branch that halving switches.

Example
-------
>>> import numpy as np
>>> from fem_hopper.regularisation import force_change
>>> a = {1.0: np.array([1.0, 2.0]), 2.0: np.array([1.5, 4.0])}
>>> b = {1.0: np.array([1.0, 2.01]), 2.0: np.array([1.5, 4.02]), 3.0: np.ones(2)}
>>> {k: round(v, 6) if isinstance(v, float) else v for k, v in force_change(a, b).items()}
{'segment_change_over_peak_wall_force': 0.003636, 'segment_change_over_peak_segment_force': 0.005, 'total_change_over_peak_wall_force': 0.003636, 'envelope_change_over_peak_wall_force': 0.003636, 'at_u1_bar': 2.0, 'segment': 2, 'states_compared': 2}
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .case import Case
from .errors import SolverError
from .run import run
from .wall_forces import wall_forces

# the criterion of issue 15: the half-viscosity run's segment forces within this
# fraction of the peak wall force (the run's largest total normal wall force)
CRITERION = 0.01

# the control run's factor on the halved value. A smooth effect is about linear over
# a change this small, so it moves the loads by (1.01 - 1) / (1 - 0.5) = 0.02 of the
# half change (the noise ratio); branch noise moves them by as much as halving.
# 1 % is large enough that round-off alone does not make the control a copy
CONTROL_FACTOR = 1.01

# the second control: the same value in this many times the discharge increments.
# The pseudo-time u1 discretised finer is no change of the model; on the robustness
# grid it moves a segment force by 1 % or more on 13 of the 14 rows whose half change
# does, the 1 % control on 8 (verification/branch_noise.csv): the stronger probe
STEPS_FACTOR = 2

# the fields of force_change that summary.json keeps of each control run
CONTROL_FIELDS = ("segment_change_over_peak_wall_force", "total_change_over_peak_wall_force",
                  "envelope_change_over_peak_wall_force", "at_u1_bar", "segment")


def segment_normal_forces(case: Case, state) -> np.ndarray:
    """N_bar of the 10 wall segments of one State (compression positive)."""
    return np.asarray(wall_forces(case, state)[2])


def force_change(forces: dict, other: dict) -> dict:
    """Largest change of a segment force between two runs, over the peak of the first.

    ``forces`` and ``other`` map u1_bar (rounded alike) to the segment N_bar
    arrays; only the u1_bar both hold are compared (cut-backs add states of their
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


def _second_run(other_model, forces, progress):
    """:func:`force_change` of ``other_model``'s run against ``forces``, or
    ``(None, why it stopped)``."""
    other_case = other_model.case
    other = {}
    try:
        for state, _, _ in run(other_case, other_model):
            other[round(state.u1_bar, 9)] = segment_normal_forces(other_case, state)
            if progress is not None:
                progress(state)
    except SolverError as exc:
        return None, f"{exc.where}: {exc}"
    return force_change(forces, other), ""


def _half_run(copy, value, forces, progress, key, control, increments=None):
    """The half run's :func:`force_change` against ``forces`` under ``key``; with
    ``control``, the control run's beside it (and ``increments``, an
    :func:`increments_control` result, in its noise verdict). ``copy(v)`` is the
    model with the value ``v``."""
    half = 0.5 * value
    change, why = _second_run(copy(half), forces, progress)
    if change is None:
        return {key: half, "half_run_failed": why}
    out = {key: half, **change, "criterion": CRITERION,
           "below_criterion": change["segment_change_over_peak_wall_force"] < CRITERION}
    if control:
        out.update(_control(copy, value, forces, progress, change, increments))
    return out


def _control(copy, value, forces, progress, half_change, increments=None):
    """The control run's fields: its value and change, the noise ratio, and whether
    the run's own noise (the control's, or that of ``increments``) reaches the
    criterion."""
    more = CONTROL_FACTOR * value
    change, why = _second_run(copy(more), forces, progress)
    if change is None:
        return {"control": {"value": more, "run_failed": why}}
    seg = change["segment_change_over_peak_wall_force"]
    out = {"control": {"value": more, **{k: change[k] for k in CONTROL_FIELDS}},
           "noise_ratio": noise_ratio(half_change["segment_change_over_peak_wall_force"], seg),
           "branch_noise_reaches_criterion": seg >= CRITERION}
    if increments is not None:
        finer = increments.get("segment_change_over_peak_wall_force", 0.0)
        out["increments_control"] = increments
        out["branch_noise_reaches_criterion"] = max(seg, finer) >= CRITERION
    return out


def increments_control(case: Case, model, forces: dict,
                       progress: Callable | None = None) -> dict:
    """Run ``case`` again with ``STEPS_FACTOR`` times its discharge increments, the
    same settings and mesh (``model.with_discharge_steps``), and compare its wall
    loads as :func:`force_change` does, over the states both runs reached (the
    first run's planned increments end on the second's; a cut-back's intermediate
    states need not).

    The finer discretisation of the pseudo-time u1 is no change of the model, so
    whatever it moves is the run's branch noise: the choice between the answers of
    non-unique increments. Returns ``discharge_steps`` and :func:`force_change`'s
    fields, or ``run_failed`` (where, and why).
    """
    steps = STEPS_FACTOR * case.discharge_steps
    change, why = _second_run(model.with_discharge_steps(steps), forces, progress)
    if change is None:
        return {"discharge_steps": steps, "run_failed": why}
    return {"discharge_steps": steps, **{k: change[k] for k in CONTROL_FIELDS}}


def half_viscosity_effect(case: Case, model, forces: dict,
                          progress: Callable | None = None, control: bool = False,
                          increments: dict | None = None) -> dict:
    """Run ``case`` again with half of ``model.viscosity`` and compare its wall loads.

    The second run is ``model``'s copy with half the viscosity
    (``model.with_viscosity``), on the same mesh whatever made it. ``forces`` are
    the first run's segment forces by u1_bar (rounded to 9 digits), ``progress``
    is called with each State of the second run (and of the control's). Returns the
    half viscosity, :func:`force_change`'s fields and ``below_criterion``, or the
    reason the second run stopped (``half_run_failed``: where, and why).

    With ``control`` a third run has ``CONTROL_FACTOR`` times the viscosity:
    ``control`` holds its value and change (or ``run_failed``), ``noise_ratio``
    the ratio of its segment change to the half run's, and
    ``branch_noise_reaches_criterion`` whether that 1 % change alone moves a
    segment force by the criterion or more (then the half change is no measure of
    a rate effect). ``increments``, an :func:`increments_control` result, joins that
    verdict (``increments_control``): a 1 % change need not switch a branch that
    halving does, and a small noise ratio alone does not prove a rate effect.
    """
    return _half_run(model.with_viscosity, model.viscosity, forces, progress,
                     "half_viscosity_2d", control, increments)


def refined_mesh_effect(case: Case, model, forces: dict,
                        progress: Callable | None = None) -> dict:
    """Run ``case`` again on ``model``'s mesh refined once (``model.refined()``: every
    triangle split in four) and compare its wall loads as :func:`force_change` does.

    Returns the refined mesh's ``triangles`` and :func:`force_change`'s fields, or
    the reason the refined run stopped (``refined_run_failed``). The change includes
    the run's branch noise (the control of :func:`half_viscosity_effect`).
    """
    fine = model.refined()
    change, why = _second_run(fine, forces, progress)
    out = {"triangles": int(fine.mesh.t.shape[1]), "refinements": fine.refinements}
    return {**out, "refined_run_failed": why} if change is None else {**out, **change}


def half_value_checks(model) -> list[tuple[str, str, str, float, Callable]]:
    """The halvings ``--check-regularisation`` runs for ``model``: (summary key, what
    is halved in words, case key, half value, effect function) of each regularisation
    it has switched on (the 2D discharge viscosity, the micro-rotation length)."""
    checks = (("half_value_effect", "the viscosity", "viscosity_2d",
               getattr(model, "viscosity", 0.0), half_viscosity_effect),
              ("half_length_effect", "the micro-rotation length", "cosserat_length_2d",
               getattr(model, "cosserat_length", 0.0), half_length_effect))
    return [(key, what, name, value / 2, effect) for key, what, name, value, effect in checks
            if value > 0]


def half_length_effect(case: Case, model, forces: dict,
                       progress: Callable | None = None, control: bool = False,
                       increments: dict | None = None) -> dict:
    """As :func:`half_viscosity_effect`, for half the micro-rotations' internal length
    (``[solver] cosserat_length_2d``, ``model.with_cosserat_length``): the size
    effect of the length on the run's wall loads (the control: 1 % more length)."""
    return _half_run(model.with_cosserat_length, model.cosserat_length, forces, progress,
                     "half_cosserat_length_2d", control, increments)


def effect_line(effect, what="the viscosity"):
    """One line on a half-value check's outcome (``what`` was halved)."""
    if "half_run_failed" in effect:
        return (f"--check-regularisation: the run with half {what} stopped: "
                f"{effect['half_run_failed']}")
    x = effect["segment_change_over_peak_wall_force"]
    return (f"--check-regularisation: half {what} moves a wall segment force by "
            f"{100 * x:.3g} % of the peak wall force (segment {effect['segment']}, u1_bar "
            f"{effect['at_u1_bar']:.4g}; criterion {100 * effect['criterion']:g} %: "
            f"{'met' if effect['below_criterion'] else 'NOT met'}), the largest segment "
            f"force it reaches by {100 * effect['envelope_change_over_peak_wall_force']:.3g} %"
            + control_words(effect))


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


def control_words(effect):
    """What the control run says of the half change: the run's own branch noise."""
    control = effect.get("control")
    if control is None:
        return ""
    if "run_failed" in control:
        return f"; the control run stopped: {control['run_failed']}"
    x = control["segment_change_over_peak_wall_force"]
    words = (f"; {100 * (CONTROL_FACTOR - 1):g} % more of it moves one by {100 * x:.3g} % "
             f"(noise ratio {effect['noise_ratio']:.2g}; a smooth effect reads about "
             f"{2 * (CONTROL_FACTOR - 1):.2g})")
    finer = effect.get("increments_control")
    if finer is not None and "run_failed" in finer:
        words += f"; the run in {STEPS_FACTOR}x the increments stopped: {finer['run_failed']}"
    elif finer is not None:
        words += (f", the same in {STEPS_FACTOR}x the increments by "
                  f"{100 * finer['segment_change_over_peak_wall_force']:.3g} %")
    if effect["branch_noise_reaches_criterion"]:
        words += (": this run's branch noise alone reaches the criterion, so the half "
                  "change is no measure of the effect; read the envelope or the total")
    return words
