"""``fem-hopper run CASE --out DIR`` and ``fem-hopper run --resume DIR``: one run into
one folder with progress on stderr, the checks asked for, and the closing line or
where and why the run stopped.
"""

from __future__ import annotations

import signal
import sys
from pathlib import Path

from ..case import load_case, with_overrides
from ..checks import CONTROL_FACTOR, STEPS_FACTOR, checks_viscosity, effect_line, mesh_line
from ..output.progress import Progress
from ..output.writer import prepare_out_dir
from ..run import check_case, model_for, planned_increments
from ..session import CHECKPOINT, load_checkpoint, run_to_folder, terminate_as_interrupt
from ..solver.driver import CHECKPOINT_FORMAT
from .common import err, mesh_argument


def main(args):
    """``fem-hopper run``: a run (or ``--resume``) into its folder; the exit status (0,
    1 on a stop, 2 on bad input, 130/143 interrupted)."""
    if args.resume:
        return _resume(args)
    if not args.case or not args.out:
        return err("run needs a CASE and --out OUT (or --resume DIR alone)")
    case = load_case(args.case)
    kind = args.model or case.kind
    case = with_overrides(case, kind=kind)
    if args.mesh:
        if kind != "2d":
            return err(f"--mesh {args.mesh}: a mesh is for the 2d model, not {kind}")
        problem = mesh_argument(args.mesh)
        if problem:
            return err(problem)
        case = with_overrides(case, mesh=str(Path(args.mesh).resolve()))
    for warning in check_case(case):
        print(f"warning: {warning}", file=sys.stderr)
    model = model_for(case)
    problem = prepare_out_dir(args.out, args.force)
    if problem:
        return err(problem)
    check = args.check_regularisation
    if check and not (kind == "2d" and checks_viscosity(model)):
        print("warning: --check-regularisation: this run has no discharge viscosity to "
              "halve (2D with viscosity_2d > 0 only)", file=sys.stderr)
        check = False
    if args.check_mesh and kind != "2d":
        print(f"warning: --check-mesh: a {kind} run has no 2D mesh to refine", file=sys.stderr)
    return _execute(args, case, model, Path(args.out), check, args.check_mesh and kind == "2d")


def _resume(args):
    """fem-hopper run --resume DIR: continue the stopped run in DIR from its checkpoint."""
    if (args.case or args.out or args.model or args.mesh or args.check_regularisation
            or args.check_mesh):
        return err(f"--resume {args.resume} continues that run with its own case and "
                   "settings: give no CASE, --out, --model, --mesh, "
                   "--check-regularisation or --check-mesh with it")
    out = Path(args.resume)
    try:
        data = load_checkpoint(out)
    except FileNotFoundError:
        return err(f"--resume {out}: no {CHECKPOINT} there (only a stopped 1d or 2d run "
                   "can be resumed; a completed run removes its checkpoint)")
    case = data["case"]
    pos = data["driver"]
    if pos.format != CHECKPOINT_FORMAT:
        return err(f"--resume {out}: its {CHECKPOINT} has layout {pos.format}, this version "
                   f"of fem-hopper continues layout {CHECKPOINT_FORMAT} only: run the case "
                   "again")
    if not args.quiet:
        print(f"resuming {out} at step {pos.increments} (u1_bar {pos.u1:.6g}, load "
              f"{pos.load:.6g})", file=sys.stderr)
    return _execute(args, case, model_for(case), out, data["check_regularisation"],
                    data.get("check_mesh", False), data)


def _execute(args, case, model, out, check, check_mesh=False, resume=None):
    """Run (or resume) into ``out`` with progress; the closing line or the error."""
    kind = case.kind
    progress = Progress(args.quiet, planned_increments(case), case.u1_bar_max, label=kind)
    again = Progress(args.quiet, planned_increments(case), case.u1_bar_max,
                     label="check run")
    if check and not args.quiet:
        eta = model.regularisation.viscosity
        print(f"--check-regularisation: the run is repeated with viscosity_2d = {eta / 2:g} "
              f"and {CONTROL_FACTOR * eta:g} (the control: {100 * (CONTROL_FACTOR - 1):g} % "
              f"more), and in {STEPS_FACTOR}x the discharge increments at its end",
              file=sys.stderr)
    if check_mesh and not args.quiet:
        print("--check-mesh: the run is repeated on its mesh refined once at its end",
              file=sys.stderr)
    previous = signal.signal(signal.SIGTERM, terminate_as_interrupt)
    try:
        o = run_to_folder(case, out, model, progress, check_regularisation=check,
                          on_check=again, resume=resume, check_mesh=check_mesh)
    finally:
        signal.signal(signal.SIGTERM, previous)
        progress.close()
        again.close()
    effect = o.summary.get("regularisation", {}).get("half_value_effect")
    if effect and not args.quiet:
        print(effect_line(effect), file=sys.stderr)
    refined = o.summary.get("mesh", {}).get("refined_effect")
    if refined and not args.quiet:
        print(mesh_line(refined, o.summary["mesh"]["triangles"]), file=sys.stderr)
    if o.status != "completed":
        more = (f"; continue it with: fem-hopper run --resume {out}"
                if (out / CHECKPOINT).exists() else "")
        print(f"error: run {o.status} at {o.where}: {o.reason}; the {len(o.writer.history)} "
              f"finished increments are in {out}{o.hint}{more}", file=sys.stderr)
    elif not args.quiet:
        checks = o.summary.get("check_seconds")
        own = o.summary["elapsed_seconds"] - (checks or 0.0)
        beside = f" (the checks' runs: {checks:.2f} s more)" if checks is not None else ""
        print(f"{kind}: {len(o.writer.history)} increments in {own:.2f} s{beside}, results "
              f"in {out}", file=sys.stderr)
    return o.code
