"""One run of one case written into one folder: what ``fem-hopper run`` does.

:func:`run_to_folder` runs the case's model, streams every converged increment
into the folder's files (:class:`fem_hopper.output.writer.RunWriter`: history.csv,
wall_forces.csv, profiles.csv, ``fields/*.vtu``, fields.pvd), writes summary.json
and the PNG plots, and on a failure or Ctrl-C keeps what it finished and writes
the last converged state too. ``fem-hopper run`` and ``fem-hopper compare``
(one folder per model) both go through here, so a compare's per-model folders
hold what a run of that model would. Normalised units, compression positive.

Example
-------
>>> import tempfile
>>> from fem_hopper.case import case_from_dict
>>> from fem_hopper.session import run_to_folder
>>> case = case_from_dict({
...     "hopper": {"theta_w": 30.0, "wall_friction": 30.0, "z1": 1.0, "z2": 5.0},
...     "material": {"E": 1.0, "nu": 1/3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
...     "discharge": {"u1_bar_max": 1.0, "steps": 2, "record": [1.0]},
...     "model": {"kind": "1d", "elements": 20}})
>>> with tempfile.TemporaryDirectory() as out:
...     outcome = run_to_folder(case, out, plots=False)
...     (outcome.status, outcome.summary["model"], len(outcome.writer.history))
('completed', '1d', 7)
"""

from __future__ import annotations

import contextlib
import os
import pickle
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .case import SCHEMA, Case
from .checks import (
    checks_viscosity,
    default_density_summary,
    half_viscosity_effect,
    increments_control,
    refined_mesh_effect,
    regularisation_summary,
    segment_normal_forces,
)
from .errors import SolverError
from .output.plots import write_plots
from .output.writer import RunWriter
from .post.key_results import FEKeyResults
from .run import key_results, model_for, run
from .theory.model import state_of
from .theory.slice_theory import SliceTheory
from .wedge.mesh import element_size_ratio


@dataclass(frozen=True)
class Outcome:
    """How a run ended: status "completed" | "failed" | "interrupted", the reason
    and where, the exit code (0, 1, 130), summary.json as a dict, the writer (its
    ``history`` and ``recorded``), the model's advice on a failure, and the model."""

    status: str
    reason: str
    where: str
    code: int
    summary: dict
    writer: RunWriter
    hint: str
    model: object


def run_to_folder(case: Case, out, model=None, on_state: Callable | None = None,
                  check_regularisation: bool = False, plots: bool = True,
                  on_check: Callable | None = None, resume: dict | None = None,
                  check_mesh: bool = False) -> Outcome:
    """Run ``case`` (its ``kind``) into the existing empty folder ``out``.

    ``on_state(state)`` is called after each converged increment is written
    (progress). With ``check_regularisation`` a completed 2D run with a discharge
    viscosity is run again with half of it and with its two noise controls
    (:func:`fem_hopper.checks.half_viscosity_effect`; ``on_check(state)`` sees
    their increments) and summary.json's ``regularisation`` gets the measured
    ``half_value_effect``. With ``check_mesh`` a completed 2D run is run again on
    its mesh refined once and summary.json's ``mesh`` gets ``refined_effect``
    (:func:`fem_hopper.checks.refined_mesh_effect`).
    Ctrl-C stops the run as "interrupted".

    An FE run keeps ``CHECKPOINT`` in ``out`` after each converged increment
    and removes it when it completes; :func:`load_checkpoint` reads it, and
    ``resume`` (what it returned) continues the stopped run in the same folder,
    with the same results as an uninterrupted run.
    """
    out = Path(out)
    kind = case.kind
    model = model_for(case) if model is None and kind != "theory" else model
    check = check_regularisation and kind == "2d" and checks_viscosity(model)
    check_mesh = check_mesh and kind == "2d"
    writer = RunWriter(out, case, kind, resume=resume and resume["writer"])
    log = RunLog.start(case, check or check_mesh, resume)
    saved = [len(writer.recorded) if resume else -1]   # recorded States on disk

    def save(position):
        _save_checkpoint(out, {"case": case, "check_regularisation": check_regularisation,
                               "check_mesh": check_mesh, "driver": position,
                               "writer": writer.snapshot(), **log.snapshot()}, saved)

    ending = Ending()
    try:
        for state, recorded, cuts in run(case, model, resume=resume and resume["driver"],
                                         checkpoint=None if kind == "theory" else save):
            with _interrupt_deferred():
                writer.add(state, recorded, cuts)
                log.add(case, state)
                if on_state is not None:
                    on_state(state)
    except (SolverError, KeyboardInterrupt) as exc:
        ending = Ending.of(exc, writer)
    extra = ending.summary_fields()
    if not ending.completed and writer.record_last():
        extra["last_converged_recorded"] = True
    if kind == "2d":
        extra.update(model_summary(model), **log.summary_fields(writer))
        if ending.completed and (check or check_mesh):
            t0 = time.perf_counter()
            extra.update(_checks(case, model, log.forces, extra, check, check_mesh, on_check))
            # elapsed_seconds holds the checks' runs too; the run's own time is the rest
            extra["check_seconds"] = time.perf_counter() - t0
    results = key_results(case, log.fe_results) if ending.completed else {}
    summary = writer.finish(ending.status, ending.reason, ending.where, results,
                            extra or None)
    if plots:
        write_plots(out, case, kind, writer.recorded, writer.history,
                    _theory_reference(case, writer) if ending.completed else None)
    hint = failure_hint(case, ending.in_filling) if ending.status == "failed" else ""
    if ending.completed:
        for name in (CHECKPOINT, RECORDED):
            (out / name).unlink(missing_ok=True)
    return Outcome(ending.status, ending.reason, ending.where, ending.code, summary,
                   writer, hint, model)


@dataclass(frozen=True)
class Ending:
    """How the loop over a run's increments ended: "completed", "failed" (a
    SolverError: its message, where, the exit code 1, what it stopped on, whether in
    filling) or "interrupted" (Ctrl-C, exit 130, or SIGTERM, exit 143)."""

    status: str = "completed"
    reason: str = ""
    where: str = ""
    code: int = 0
    stopped_on: str = ""
    in_filling: bool = False

    @classmethod
    def of(cls, exc, writer):
        """The ending an exception of the loop makes (``writer``: where it was)."""
        if isinstance(exc, SolverError):
            return cls("failed", str(exc), exc.where, 1, exc.kind, exc.filling)
        if exc.args == (TERMINATED,):
            reason, code = "terminated (SIGTERM)", 143
        else:
            reason, code = "interrupted by the user (Ctrl-C)", 130
        where = f"step {writer.last.step}" if writer.last else "the start"
        return cls("interrupted", reason, where, code)

    @property
    def completed(self):
        return self.status == "completed"

    def summary_fields(self):
        return {"stopped_on": self.stopped_on} if self.stopped_on else {}


@dataclass
class RunLog:
    """What a run keeps of its increments beside the writer's files, for
    summary.json and the checks: the FE key results (1D), the wall segment forces
    (u1_bar -> N_bar, where a check will compare them), the increments (2D) whose
    contact set was still changing, those the viscosity homotopy reached after the
    cut-backs and those Newton without its stall stop reached, the last recovery. Kept in the checkpoint
    (:meth:`snapshot`) so that a resumed run's summary equals an uninterrupted one's."""

    fe_results: FEKeyResults | None
    keep_forces: bool
    forces: dict = field(default_factory=dict)
    unsettled: list = field(default_factory=list)
    walks: list = field(default_factory=list)
    patient: list = field(default_factory=list)

    @classmethod
    def start(cls, case, keep_forces, resume=None):
        """A new log, or the checkpoint's (``resume``)."""
        if resume is None:
            return cls(FEKeyResults(case) if case.kind == "1d" else None, keep_forces)
        return cls(resume["fe_results"], keep_forces, resume["forces"],
                   list(resume.get("unsettled", [])),
                   list(resume.get("viscous_walks", [])),
                   list(resume.get("patient_newton", [])))

    def add(self, case, state):
        if self.fe_results is not None:
            self.fe_results.add(state)
        if self.keep_forces:
            self.forces[round(state.u1_bar, 9)] = segment_normal_forces(case, state)
        if not state.contact_settled:
            self.unsettled.append(state.u1_bar)
        if state.viscous_walk:
            # the homotopy ends on the model's own rate-independent solve: its
            # answer's viscous ratio is 0
            self.walks.append({"load": state.load_factor, "u1_bar": state.u1_bar,
                               "viscous_ratio": 0.0,
                               "relaxation_steps": state.relaxation_steps})
        if state.patient_newton:
            self.patient.append({"load": state.load_factor, "u1_bar": state.u1_bar})

    def snapshot(self):
        """The checkpoint's fields of the log."""
        return {"forces": self.forces,
                "unsettled": self.unsettled, "viscous_walks": self.walks,
                "patient_newton": self.patient, "fe_results": self.fe_results}

    def summary_fields(self, writer):
        """summary.json's fields of a 2D run's log."""
        return {"viscous_walks": self.walks,
                "patient_newton": self.patient,
                "contact": _contact_summary(writer, self.unsettled)}


def _checks(case, model, forces, extra, check, check_mesh, on_check):
    """summary.json's ``regularisation`` and ``mesh`` with the checks asked for:
    the half-value runs and their controls, the run on the refined mesh."""
    out = {}
    if check:
        reg = dict(extra["regularisation"])
        finer = increments_control(case, model, forces, on_check)
        reg["half_value_effect"] = half_viscosity_effect(case, model, forces, on_check,
                                                         control=True, increments=finer)
        out["regularisation"] = reg
    if check_mesh:
        out["mesh"] = dict(extra["mesh"],
                           refined_effect=refined_mesh_effect(case, model, forces, on_check))
    return out


TERMINATED = "SIGTERM"


def terminate_as_interrupt(signum, frame):
    """A SIGTERM handler (a batch scheduler's or ``timeout``'s stop): the run stops as
    on Ctrl-C, keeping its increments and writing summary.json."""
    raise KeyboardInterrupt(TERMINATED)


@contextlib.contextmanager
def _interrupt_deferred():
    """Hold a Ctrl-C (or a SIGTERM handled by :func:`terminate_as_interrupt`) that
    comes while an increment is being written until it is written whole: landing
    between its history row and the writer's ``last`` (or half way through its
    profile rows) it would leave summary.json's last converged increment unrecorded
    while the writer had recorded the one before."""
    ours = {signal.SIGINT: signal.default_int_handler, signal.SIGTERM: terminate_as_interrupt}
    held = [s for s, h in ours.items() if signal.getsignal(s) is h]
    if threading.current_thread() is not threading.main_thread() or not held:
        yield
        return
    caught = []
    previous = {s: signal.signal(s, lambda signum, frame: caught.append(signum)) for s in held}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    if caught:
        raise KeyboardInterrupt(*([TERMINATED] if caught[0] == signal.SIGTERM else []))


# the driver's position and the writer's, after the last converged increment; the
# recorded States go in their own file, written again only when one is added
CHECKPOINT = "checkpoint.pkl"
RECORDED = "checkpoint_recorded.pkl"


def _save_checkpoint(out, data, saved):
    """Write the checkpoint atomically (a Ctrl-C mid-write leaves the last one);
    the recorded States only when ``saved[0]``, the count on disk, is behind."""
    writer = dict(data["writer"])
    recorded = writer.pop("recorded")
    writer["recorded_count"] = len(recorded)
    if saved[0] != len(recorded):
        _atomic_pickle(out / RECORDED, recorded)
        saved[0] = len(recorded)
    _atomic_pickle(out / CHECKPOINT, dict(data, writer=writer))


def _atomic_pickle(path, obj):
    tmp = path.with_suffix(".tmp")
    with open(tmp, "wb") as f:
        pickle.dump(obj, f, protocol=pickle.HIGHEST_PROTOCOL)
    os.replace(tmp, path)


def load_checkpoint(out) -> dict:
    """The checkpoint of a stopped run in ``out`` (its case under "case"), for
    ``run_to_folder(..., resume=...)``. Raises FileNotFoundError without one.

    The files are pickles written by this package into the run's own folder:
    resume only runs you made (a pickle can run code when loaded).
    """
    out = Path(out)
    with open(out / CHECKPOINT, "rb") as f:
        data = pickle.load(f)
    with open(out / RECORDED, "rb") as f:
        recorded = pickle.load(f)
    data["writer"]["recorded"] = recorded[:data["writer"].pop("recorded_count")]
    return data


def model_summary(model) -> dict:
    """summary.json's fields of a 2D model: its mesh, the regularising cohesion it
    used, its regularisation and its linear solver."""
    case, solver = model.case, model.solver
    linear = {"asked": case.linear_solver, "used": solver.name}
    if solver.name == "pardiso":
        linear.update(threads=case.solver_threads, analyses=solver.analyses,
                      superlu_fallbacks=solver.fallbacks)
    return {"mesh": {"source": case.mesh or "generated", "refinements": model.refinements,
                     "triangles": int(model.mesh.t.shape[1]),
                     "vertices": int(model.mesh.p.shape[1]),
                     **default_density_summary(element_size_ratio(model.mesh, case))},
            "cohesion_bar_used": model.regularisation.base.c,
            "regularisation": regularisation_summary(model),
            "linear_solver": linear}


def failure_hint(case, filling: bool) -> str:
    """Advice appended to a failed run's message (``filling``: it stopped in
    filling), or "": the solver limits the case lowers below their defaults, and
    for a rate-independent 2D discharge with psi = 0 why it may stop."""
    lowered = [f"{key} to {getattr(case, key)} (default {SCHEMA['solver'][key][1]})"
               for key in ("max_iterations", "max_cutbacks")
               if getattr(case, key) < SCHEMA["solver"][key][1]]
    words = [f"the case lowers [solver] {', '.join(lowered)}"] if lowered else []
    if (case.kind == "2d" and not filling and case.psi == 0 and case.plasticity
            and case.viscosity_2d == 0):
        words.append("with psi = 0 and viscosity_2d = 0 the discharge increment is not "
                     "unique once a mechanism forms; the default viscosity makes it well posed")
    return f" ({'; '.join(words)})" if words else ""


def _contact_summary(writer, unsettled):
    """summary.json's ``contact``: the 2D wall's unilateral contact, how many
    increments converged with a contact set that the last Newton iteration still
    changed (a node at zero pressure and zero gap, where either choice satisfies
    the contact conditions to the tolerance) and at which u1_bar, and the lowest
    wall pressure of the recorded states."""
    lows = [float(np.nanmin(s.sigma_n_bar)) for s, _ in writer.recorded
            if s.sigma_n_bar is not None and np.isfinite(s.sigma_n_bar).any()]
    return {"law": "unilateral (Signorini), decided in every Newton iteration; released "
                   "nodes free of the wall",
            "unsettled_increments": len(unsettled), "unsettled_at_u1_bar": unsettled[:20],
            "sigma_n_min_bar_recorded": min(lows) if lows else None}


def _theory_reference(case, writer):
    """The slice theory's States at the recorded FE states, or None (theory run or
    a case outside the theory's assumptions)."""
    if case.kind == "theory" or not case.theory_validity()[0]:
        return None
    th = SliceTheory.from_case(case)
    return [state_of(th, th.snapshot(s.u1_bar), s.step) for s, _ in writer.recorded]
