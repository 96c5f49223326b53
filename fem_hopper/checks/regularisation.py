"""The 2D discharge viscosity's effect on one run's wall loads, against the run's
own branch noise (``fem-hopper run --check-regularisation``).

The 2D model regularises discharge with a Duvaut-Lions viscosity
(:mod:`fem_hopper.wedge.regularisation`). Its effect is measured by running the
case again with half of it and comparing the wall segment forces
(:func:`~fem_hopper.checks.runs.force_change`). The rate-independent
non-associated model has non-unique increments: two runs that differ by no
change of the model can pick different answers and so differ by a branch noise
of a few per cent in a single segment force. Two controls measure that noise
for the run itself:

* the same case with ``CONTROL_FACTOR`` (1 %) more viscosity: a smooth effect
  moves the loads by (1.01 - 1)/(1 - 0.5) = 0.02 of the half change, branch noise
  as much as halving does;
* the same case in ``STEPS_FACTOR`` times the discharge increments: the pseudo-time
  u1 discretised finer is no change of the model at all.

The half change is judged against the larger of the two: where it is no larger,
the viscosity's effect is within the run's own noise. The band a run's segment
forces are known to is the largest of the three changes
(``uncertainty_over_peak_wall_force``). ``CRITERION`` (1 % of the peak wall
force) is reported beside it.

Example
-------
>>> effect_line({"segment_change_over_peak_wall_force": 0.004, "segment": 2,
...              "at_u1_bar": 10.0, "criterion": 0.01, "below_criterion": True,
...              "envelope_change_over_peak_wall_force": 0.001})[:60]
'--check-regularisation: half the viscosity moves a wall segm'
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from ..case import Case
from .runs import noise_ratio, second_run

CRITERION = 0.01
CONTROL_FACTOR = 1.01
STEPS_FACTOR = 2
# what the robustness grid measured of the default viscosity, quoted in every 2D
# summary.json (tests/test_records.py keeps these equal to verification/grid_2d.csv
# and verification/branch_noise.csv): the largest half-viscosity change of a segment
# force and of a segment's envelope over the peak wall force, the rows within 1 %,
# the largest change that is no rate effect (1 % more or less viscosity, twice the
# increments) on the default-mesh rows, and of those rows above 1 %, how many see
# such a change above it too
GRID_HALF_SEGMENT, GRID_HALF_ENVELOPE = 0.02946, 0.01839
GRID_ROWS_WITHIN, GRID_ENVELOPE_ROWS_WITHIN = (45, 56), (54, 56)
GRID_ONE_PERCENT, GRID_TWICE_INCREMENTS = 0.03266, 0.04035
GRID_NOISE_ROWS = (7, 8)
# the fields of force_change that summary.json keeps of each control run
CONTROL_FIELDS = ("segment_change_over_peak_wall_force", "total_change_over_peak_wall_force",
                  "envelope_change_over_peak_wall_force", "at_u1_bar", "segment")
MEASURES = ("segment", "total", "envelope")


def checks_viscosity(model) -> bool:
    """Whether ``model`` has a discharge viscosity to halve (a plastic 2D model with
    viscosity_2d > 0)."""
    reg = getattr(model, "regularisation", None)
    return reg is not None and reg.viscosity > 0 and model.case.plasticity


def _with(model, **changes):
    """A new model of the case changed by ``changes`` on ``model``'s mesh."""
    return model.rebuilt(replace(model.case, **changes))


def increments_control(case: Case, model, forces: dict,
                       progress: Callable | None = None) -> dict:
    """The run in ``STEPS_FACTOR`` times the discharge increments against ``forces``:
    ``discharge_steps`` and the change's fields, or ``run_failed``."""
    steps = STEPS_FACTOR * case.discharge_steps
    change, why = second_run(_with(model, discharge_steps=steps), forces, progress)
    if change is None:
        return {"discharge_steps": steps, "run_failed": why}
    return {"discharge_steps": steps, **{k: change[k] for k in CONTROL_FIELDS}}


def half_viscosity_effect(case: Case, model, forces: dict,
                          progress: Callable | None = None, control: bool = False,
                          increments: dict | None = None) -> dict:
    """Run ``case`` again with half the viscosity on ``model``'s mesh and compare its
    wall loads with the first run's ``forces`` (u1_bar rounded to 9 digits ->
    segment N_bar); ``progress`` sees each State of the runs.

    Returns ``half_viscosity_2d``, the change's fields, ``criterion`` and
    ``below_criterion``, or ``half_run_failed``. With ``control``, the 1 % control
    run too (``control``, ``noise_ratio``) and, with ``increments`` (an
    :func:`increments_control` result), the finer-increments one: then
    ``branch_noise_over_peak_wall_force`` (the larger control's segment change),
    ``within_branch_noise`` (the half change no larger), ``branch_noise_reaches_
    criterion`` and ``uncertainty_over_peak_wall_force`` (the largest of the three
    changes, per measure).
    """
    eta = model.regularisation.viscosity
    change, why = second_run(_with(model, viscosity_2d=0.5 * eta), forces, progress)
    if change is None:
        return {"half_viscosity_2d": 0.5 * eta, "half_run_failed": why}
    out = {"half_viscosity_2d": 0.5 * eta, **change, "criterion": CRITERION,
           "below_criterion": change["segment_change_over_peak_wall_force"] < CRITERION}
    if control:
        out.update(_controls(model, eta, forces, progress, change, increments))
    return out


def _controls(model, eta, forces, progress, half, increments):
    """The control runs' fields and the verdict of the half change against them."""
    more = CONTROL_FACTOR * eta
    change, why = second_run(_with(model, viscosity_2d=more), forces, progress)
    if change is None:
        return {"control": {"value": more, "run_failed": why}}
    out = {"control": {"value": more, **{k: change[k] for k in CONTROL_FIELDS}},
           "noise_ratio": noise_ratio(half["segment_change_over_peak_wall_force"],
                                      change["segment_change_over_peak_wall_force"])}
    runs = [change] + ([increments] if increments and "run_failed" not in increments else [])
    if increments is not None:
        out["increments_control"] = increments
    noise = {m: max(r[f"{m}_change_over_peak_wall_force"] for r in runs) for m in MEASURES}
    out.update(branch_noise_over_peak_wall_force=noise["segment"],
               within_branch_noise=half["segment_change_over_peak_wall_force"]
               <= noise["segment"],
               branch_noise_reaches_criterion=noise["segment"] >= CRITERION,
               uncertainty_over_peak_wall_force={
                   m: max(noise[m], half[f"{m}_change_over_peak_wall_force"])
                   for m in MEASURES})
    return out


def regularisation_summary(model) -> dict:
    """summary.json's ``regularisation`` of a 2D model: the discharge viscosity,
    where it came from and what it applies to (the measured effect is added by
    ``--check-regularisation``)."""
    case, eta = model.case, model.regularisation.viscosity
    out = {"viscosity_2d": eta,
           "viscosity_2d_source": "case [solver]" if case.viscosity_2d is not None
           else "model default",
           "rate_independent": eta == 0 or not case.plasticity,
           "applies_to": "discharge, the outlet displacement u1_bar as pseudo-time",
           "filling_viscosity_2d": model.regularisation.filling_viscosity,
           "filling_viscosity_2d_source": "case [solver]"
           if case.filling_viscosity_2d is not None else "model default"}
    if eta > 0 and case.plasticity:
        out.update(_on_grid())
    return out


def _on_grid():
    """What the robustness grid measured of the default viscosity and its noise."""
    return {
        "half_value_effect_on_grid": {
            "segment_change_over_peak_wall_force": GRID_HALF_SEGMENT,
            "criterion": CRITERION,
            "rows_within_criterion": f"{GRID_ROWS_WITHIN[0]} of {GRID_ROWS_WITHIN[1]}",
            "envelope_change_over_peak_wall_force": GRID_HALF_ENVELOPE,
            "envelope_rows_within_criterion":
                f"{GRID_ENVELOPE_ROWS_WITHIN[0]} of {GRID_ENVELOPE_ROWS_WITHIN[1]}",
            "measured_by": "verification/grid_2d.py --half (verification/grid_2d.csv)",
            "note": "the grid's largest, not this run's: fem-hopper run "
                    "--check-regularisation measures this run's, against its own noise"},
        "noise_on_grid": {
            "one_percent_viscosity_change_over_peak_wall_force": GRID_ONE_PERCENT,
            "twice_the_increments_change_over_peak_wall_force": GRID_TWICE_INCREMENTS,
            "default_mesh_rows_above_criterion_where_these_exceed_it_too":
                f"{GRID_NOISE_ROWS[0]} of {GRID_NOISE_ROWS[1]}",
            "measured_by": "verification/branch_noise.py (verification/branch_noise.csv)",
            "note": "changes that are no rate effect: the answers of non-unique "
                    "increments differ by this much"}}


def effect_line(effect):
    """One line on the half-viscosity check's outcome."""
    if "half_run_failed" in effect:
        return ("--check-regularisation: the run with half the viscosity stopped: "
                f"{effect['half_run_failed']}")
    x = effect["segment_change_over_peak_wall_force"]
    return (f"--check-regularisation: half the viscosity moves a wall segment force by "
            f"{100 * x:.3g} % of the peak wall force (segment {effect['segment']}, u1_bar "
            f"{effect['at_u1_bar']:.4g}; criterion {100 * effect['criterion']:g} %: "
            f"{'met' if effect['below_criterion'] else 'NOT met'}), the largest segment "
            f"force it reaches by {100 * effect['envelope_change_over_peak_wall_force']:.3g} %"
            + _control_words(effect))


def _control_words(effect):
    """What the control runs say of the half change: the run's own branch noise."""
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
    band = effect["uncertainty_over_peak_wall_force"]["segment"]
    if effect["within_branch_noise"]:
        words += (f": the viscosity's effect is within this run's branch noise; its segment "
                  f"forces are known to {100 * band:.3g} % of the peak wall force")
    else:
        words += (f": the viscosity's effect exceeds this run's branch noise; its segment "
                  f"forces are known to {100 * band:.3g} % of the peak wall force")
    return words
