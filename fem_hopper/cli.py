"""Command line: ``fem-hopper check | run | verify | mesh | init | compare | chart``.

Bad input is one line on stderr, ``error: ...``, exit status 2, no traceback,
and nothing already written is touched. A run that fails or is interrupted
part way keeps every finished increment and says in ``summary.json`` where and
why it stopped (exit 1, or 130 on Ctrl-C and 143 on SIGTERM).

Each command imports its own modules when it runs (the one place in the package,
with its lazy exports, where imports wait): the models load scikit-fem, SciPy and
matplotlib, which ``--help`` and ``check`` do not need, so both start at once.
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
import time
from pathlib import Path

from .case import load_case, read_toml, with_overrides
from .errors import CaseError, TheoryInvalidError


def _err(msg, code=2):
    print(f"error: {msg}", file=sys.stderr)
    return code


def cmd_check(args):
    from .admission import check_case
    from .theory.derived import derived

    case = load_case(args.case)
    if args.mesh:
        problem = _mesh_argument(args.mesh)
        if problem:
            return _err(problem)
        case = with_overrides(case, mesh=str(Path(args.mesh).resolve()))
    d = derived(case)
    print(f"case: {args.case}  ({case.title})")
    rows = [("alpha1", d["alpha1"]), ("k = (1+sin phi)/(1-sin phi)", d["k"]),
            ("wall factor 1/(1 - tan mu tan theta_w)", d["wall_factor"]), ("N = z2/z1", d["N"]),
            ("stress scale gamma*z1 [Pa]", d["stress_scale"]),
            ("displacement scale gamma*z1^2/E [m]", d["displacement_scale"]),
            ("u1_max [m]", d["u1_max"]), ("u1_bar_max", d["u1_bar_max"])]
    for name, value in rows:
        print(f"  {name:40s} {value:.10g}")
    _print_references(d)
    refusals = {}
    for kind in ("theory", "1d", "2d"):
        line, refusal = _will_run(with_overrides(case, kind=kind), read_mesh=(
            kind == "2d" and (case.kind == "2d" or bool(args.mesh))))
        print(f"  --model {kind}: {line}")
        if refusal:
            refusals[kind] = refusal
        elif "; mesh " in line:
            print(f"  2D mesh effect: {_density_words()}")
    # the case's own model, or the 2D model of a mesh asked about, decides the status
    asked = case.kind if case.kind in refusals else ("2d" if args.mesh and "2d" in refusals
                                                     else None)
    if asked:
        return _err(refusals[asked])
    for warning in check_case(case):
        print(f"warning: {warning}", file=sys.stderr)
    return 0


def _print_references(d):
    """The EN 1991-4 loads, the theory's validity, the radial field and the flow."""
    en = d["en1991_4"]
    if "error" in en:
        print(f"  EN 1991-4 hopper loads: not available ({en['error']})")
    else:
        print(f"  EN 1991-4 hopper: {'steep' if en['steep'] else 'shallow'}, K = {en['K']:.6g}, "
              f"F_f = {en['F_filling']:.6g}, F_e = {en['F_discharge']:.6g}, "
              f"n_f = {en['n_filling']:.6g}, n_e = {en['n_discharge']:.6g}")
    rsf, fp = d["radial_stress_field"], d["flow_pattern"]
    if not d["theory_valid"]:
        print(f"  slice theory assumptions hold: no ({d['theory_invalid_reason']})")
    elif not fp["mass_flow"]:
        print("  slice theory assumptions hold: partly (its solution exists, but outside "
              "mass flow the material would not slide along the whole wall, as it assumes: "
              "see the flow pattern)")
    else:
        print("  slice theory assumptions hold: yes")
    if rsf["exists"]:
        print(f"  radial stress field (wedge): sigma_n/(gamma z) = "
              f"{rsf['sigma_n_over_gamma_z']:.6g} along the wall, S_n = {rsf['S_n']:.6g}, "
              f"omega = {rsf['omega']:.4g} deg, axis sigma_z/(gamma z) = "
              f"{rsf['axis_sigma_z']:.6g}")
    else:
        print("  radial stress field (wedge): none (wall_friction >= phi: no passive wall "
              "root)")
    print(f"  flow pattern: {'mass flow' if fp['mass_flow'] else 'FUNNEL FLOW'} "
          f"(plane flow needs wall_friction < {fp['limit_wall_friction']:.4g} deg)")


def _mesh_argument(mesh):
    """Why a --mesh path cannot be a mesh ("" when it is a file)."""
    return "" if Path(mesh).is_file() else f"--mesh {mesh} is not a readable file"


def _will_run(case, read_mesh=False):
    """('runs' with its warnings and, read_mesh, the mesh, or 'refused: why'; the
    refusal's one-line message or "") for the case under case.kind. The 2D line reads
    the mesh (the case's file or the generated one) only where ``read_mesh``: it loads
    scikit-fem."""
    from .admission import check_case
    mesh = ""
    try:
        warnings = check_case(case)
        if read_mesh:
            mesh = _mesh_line(case)
    except (CaseError, TheoryInvalidError) as exc:
        return "refused: " + str(exc).split(": ", 1)[-1], str(exc)
    extra = [w for w in warnings if "outside mass flow" not in w]
    return "runs" + (f" (warning: {'; '.join(extra)})" if extra else "") + mesh, ""


def _density_words():
    """What the robustness grid measured of the default mesh density (loads the
    studies, as reading the mesh loads scikit-fem: only where a 2D line reads it)."""
    from .checks.mesh import default_density_words
    return default_density_words()


def _mesh_line(case):
    """'; mesh FILE: N triangles, ...' of the mesh the 2D model would take."""
    from .wedge.mesh import element_size_ratio, load_mesh
    try:
        mesh = load_mesh(case)
    except ValueError as exc:
        raise CaseError(f"{case.source}: {exc}") from None
    where = case.mesh or "generated"
    half = "half" if mesh.p[0].min() > -1e-9 else "whole"
    return (f"; mesh {where}: {mesh.t.shape[1]} triangles ({half} wedge, "
            f"{mesh.p.shape[1]} vertices, element size "
            f"{element_size_ratio(mesh, case):.2g} x the default (z2 - z1)/24)")


def cmd_run(args):
    from .checks import checks_viscosity
    from .output.writer import prepare_out_dir
    from .run import check_case, model_for

    if args.resume:
        return _resume(args)
    if not args.case or not args.out:
        return _err("run needs a CASE and --out OUT (or --resume DIR alone)")
    case = load_case(args.case)
    kind = args.model or case.kind
    case = with_overrides(case, kind=kind)
    if args.mesh:
        if kind != "2d":
            return _err(f"--mesh {args.mesh}: a mesh is for the 2d model, not {kind}")
        problem = _mesh_argument(args.mesh)
        if problem:
            return _err(problem)
        case = with_overrides(case, mesh=str(Path(args.mesh).resolve()))
    for warning in check_case(case):
        print(f"warning: {warning}", file=sys.stderr)
    model = model_for(case)
    problem = prepare_out_dir(args.out, args.force)
    if problem:
        return _err(problem)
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
    from .run import model_for
    from .session import CHECKPOINT, load_checkpoint

    if (args.case or args.out or args.model or args.mesh or args.check_regularisation
            or args.check_mesh):
        return _err(f"--resume {args.resume} continues that run with its own case and "
                    "settings: give no CASE, --out, --model, --mesh, "
                    "--check-regularisation or --check-mesh with it")
    out = Path(args.resume)
    try:
        data = load_checkpoint(out)
    except FileNotFoundError:
        return _err(f"--resume {out}: no {CHECKPOINT} there (only a stopped 1d or 2d run "
                    "can be resumed; a completed run removes its checkpoint)")
    case = data["case"]
    pos = data["driver"]
    if not args.quiet:
        print(f"resuming {out} at step {pos.increments} (u1_bar {pos.u1:.6g}, load "
              f"{pos.load:.6g})", file=sys.stderr)
    return _execute(args, case, model_for(case), out, data["check_regularisation"],
                    data.get("check_mesh", False), data)


def _execute(args, case, model, out, check, check_mesh=False, resume=None):
    """Run (or resume) into ``out`` with progress; the closing line or the error."""
    from .checks import CONTROL_FACTOR, STEPS_FACTOR, effect_line, mesh_line
    from .output.progress import Progress
    from .run import planned_increments
    from .session import CHECKPOINT, run_to_folder, terminate_as_interrupt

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


def cmd_verify(args):
    from .output.writer import prepare_out_dir
    from .verify.rows import load_thresholds
    from .verify.suite import CHECKS, VERIFICATION_DIR, run_suite

    vdir = Path(args.verification_dir) if args.verification_dir else VERIFICATION_DIR
    if not (vdir / "thresholds.toml").is_file():
        return _err(f"--verification-dir {vdir} has no thresholds.toml (expected a folder "
                    "like the package's fem_hopper/verify/data)")
    load_thresholds(vdir / "thresholds.toml")  # a bad file stops here, before any output
    checks = CHECKS
    if args.only:
        checks = tuple(c.strip() for c in args.only.split(","))
        bad = [c for c in checks if c not in CHECKS]
        if bad:
            return _err(f"--only {bad[0]!r} is not one of {', '.join(CHECKS)}")
    problem = prepare_out_dir(args.out, args.force,
                              own=("report.md", "verification.json", "figures", "paper_runs"))
    if problem:
        return _err(problem)
    passed, meta, failed = run_suite(args.out, quick=args.quick, verification_dir=vdir,
                                     checks=checks, quiet=args.quiet)
    verdict = "passed" if passed else "FAILED"
    print(f"verify ({'quick' if args.quick else 'full'}): {meta['passed_rows']}/"
          f"{meta['total_rows']} rows pass, {verdict}, {meta['elapsed']:.1f} s; report in "
          f"{Path(args.out) / 'report.md'}", file=sys.stderr)
    for f in failed:
        print(f"  failed: {f}", file=sys.stderr)
    return 0 if passed else 1


def cmd_mesh(args):
    from .wedge.mesh import wedge_mesh_for_case, write_mesh

    # the case's own [model] mesh may be the file this makes: it need not exist
    case = load_case(args.case, mesh_file=False)
    if args.h is not None and not args.h > 0:
        return _err(f"--h {args.h:g} is not > 0 (element size in metres)")
    named = (read_toml(Path(args.case)).get("model") or {}).get("mesh")
    if named is not None and not isinstance(named, str):
        return _err(f"{args.case}: [model] mesh = {named!r} is not a string (a .msh path)")
    if args.output is None and not named:
        return _err(f"{args.case} names no [model] mesh: give the file to write with -o FILE")
    # a named mesh is relative to the case file, as the run reads it
    out = Path(args.output) if args.output is not None else Path(args.case).parent / named
    if out.suffix != ".msh":
        return _err(f"-o {out} does not end in .msh (gmsh format)")
    if out.exists() and not args.force:
        return _err(f"-o {out} exists (use --force to overwrite)")
    out.parent.mkdir(parents=True, exist_ok=True)
    mesh = wedge_mesh_for_case(case, args.h, args.half)
    write_mesh(mesh, out)
    ntri = len(mesh.cells_dict["triangle"])
    print(f"{out}: {ntri} triangles, {len(mesh.points)} vertices, boundaries "
          f"{', '.join(n for n in mesh.field_data if n != 'hopper')}", file=sys.stderr)
    return 0


def cmd_compare(args):
    from .output.writer import prepare_out_dir
    from .studies.compare import check_compare, run_compare

    case = load_case(args.case)
    check_compare(case)
    problem = prepare_out_dir(args.out, args.force, own=("comparison.csv", "comparison.md",
                                                         "comparison_wall_forces.csv",
                                                         "theory", "1d", "2d",
                                                         "2d_refined"))
    if problem:
        return _err(problem)
    if not args.quiet:
        print("compare: running the theory, the 1D and the 2D model", file=sys.stderr)
    table = run_compare(case, args.out, quiet=args.quiet, check_mesh=args.check_mesh)
    if not args.quiet:
        print(f"compare: {len(table)} states in {Path(args.out) / 'comparison.md'}",
              file=sys.stderr)
    return 0


def cmd_chart(args):
    from .output.progress import Bar
    from .output.writer import prepare_out_dir
    from .studies.chart import load_sweep, run_chart, write_chart

    grid, nu, model = load_sweep(args.sweep)
    if args.workers < 1:
        return _err(f"--workers {args.workers} is not >= 1")
    problem = prepare_out_dir(args.out, args.force, own=("chart.csv",))
    if problem:
        return _err(problem)
    n = math.prod(len(v) for v in grid.values())
    t0 = time.perf_counter()
    if not args.quiet:
        where = f"the Dask cluster at {args.scheduler}" if args.scheduler else \
            f"{args.workers} worker(s)"
        print(f"chart: {n} grid points ({model}) on {where}", file=sys.stderr)
    try:
        with Bar(n, "chart", quiet=args.quiet) as bar:
            rows = run_chart(grid, nu, args.workers, args.scheduler, model, bar.step)
    except OSError as exc:
        return _err(f"--scheduler {args.scheduler}: cannot reach the Dask scheduler ({exc})")
    write_chart(rows, grid, args.out, model)
    if not args.quiet:
        valid = sum(r["valid"] for r in rows)
        print(f"chart: {valid}/{n} points valid, {time.perf_counter() - t0:.1f} s, results in "
              f"{Path(args.out) / 'chart.csv'}", file=sys.stderr)
    return 0


def _version():
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("fem-hopper")
    except PackageNotFoundError:   # run from a checkout that was never installed
        return "unknown (not installed)"


def cmd_init(args):
    from . import starters

    out = Path(args.dir)
    if out.exists() and not out.is_dir():
        return _err(f"init {out}: exists and is not a folder")
    there = [n for n in starters.NAMES if (out / n).exists()]
    if there and not args.force:
        return _err(f"init {out}: {there[0]} exists (use --force to overwrite the starter "
                    "files; nothing else in the folder is touched)")
    out.mkdir(parents=True, exist_ok=True)
    for name in starters.NAMES:
        (out / name).write_text(starters.text(name))
    print(f"{out}: {', '.join(starters.NAMES)}; next:\n"
          f"  fem-hopper run {out / 'seed.toml'} --out {out / 'results' / 'seed'}\n"
          f"  fem-hopper run {out / 'wedge2d.toml'} --out {out / 'results' / 'wedge'}\n"
          f"  fem-hopper compare {out / 'compare.toml'} --out {out / 'results' / 'compare'}\n"
          f"  fem-hopper chart {out / 'sweep.toml'} --out {out / 'results' / 'chart'}",
          file=sys.stderr)
    return 0


def build_parser():
    p = argparse.ArgumentParser(prog="fem-hopper", description=(
        "Wall pressure of a granular solid in a plane wedge hopper during filling and "
        "discharge: slice theory and finite elements (compression positive)."))
    p.add_argument("--version", action="version", version=f"fem-hopper {_version()}")
    sub = p.add_subparsers(dest="command", required=True)
    c = sub.add_parser("check", help="validate a case file and print derived quantities")
    c.add_argument("case")
    c.add_argument("--mesh", help="2D: check this gmsh mesh against the case instead of "
                   "[model] mesh")
    c.set_defaults(func=cmd_check)
    r = sub.add_parser("run", help="run a case and write the output contract")
    r.add_argument("case", nargs="?", help="the case file (not with --resume)")
    r.add_argument("--out", help="output folder (refused if not empty)")
    r.add_argument("--model", choices=("theory", "1d", "2d"), help="overrides [model] kind")
    r.add_argument("--mesh", help="2D: a gmsh mesh instead of [model] mesh (a mesh study "
                   "without edited copies of the case)")
    r.add_argument("--force", action="store_true", help="overwrite a non-empty --out")
    r.add_argument("--quiet", action="store_true", help="no progress on stderr")
    r.add_argument("--check-regularisation", action="store_true",
                   help="2D: run again with half the discharge viscosity, then with 1 %% "
                        "more of it and in twice the discharge increments (the controls: "
                        "the run's own branch noise), and write how much the wall segment "
                        "forces move into summary.json (about five times the time)")
    r.add_argument("--check-mesh", action="store_true",
                   help="2D: run again on the mesh refined once (every triangle split in "
                        "four: 4-11x the time on the compare examples) and write how much "
                        "the wall segment forces move into summary.json "
                        "(mesh.refined_effect)")
    r.add_argument("--resume", metavar="DIR",
                   help="continue the stopped 1d/2d run in DIR from its last converged "
                        "increment (same results as an uninterrupted run)")
    r.set_defaults(func=cmd_run)
    v = sub.add_parser("verify", help="run the verification suite and write its report")
    v.add_argument("--out", required=True, help="report folder (refused if not empty)")
    v.add_argument("--quick", action="store_true",
                   help="two paper cases instead of six (the CI subset)")
    v.add_argument("--only", help="comma-separated subset of: constitutive, elastic, "
                   "plastic, newton, dilatancy, paper, plane2d, radial")
    v.add_argument("--verification-dir", help="folder with thresholds.toml and cases/ "
                   "(default: the cases and thresholds shipped in fem_hopper/verify/data)")
    v.add_argument("--force", action="store_true", help="overwrite a non-empty --out")
    v.add_argument("--quiet", action="store_true", help="no progress on stderr")
    v.set_defaults(func=cmd_verify)
    m = sub.add_parser("mesh", help="write a triangular wedge mesh (gmsh 2.2) for the 2D model")
    m.add_argument("case")
    m.add_argument("-o", "--output", help="the .msh file to write (default: the case's "
                   "[model] mesh)")
    m.add_argument("--h", type=float, help="element size at mid-height [m] "
                   "(default (z2 - z1)/24); rows shrink towards the outlet")
    m.add_argument("--half", action="store_true", help="right half with a symmetry axis")
    m.add_argument("--force", action="store_true", help="overwrite an existing file")
    m.set_defaults(func=cmd_mesh)
    i = sub.add_parser("init", help="write starter case files into a folder (the seed "
                       "hopper, a 2D wedge, a comparison, a chart sweep)")
    i.add_argument("dir")
    i.add_argument("--force", action="store_true", help="overwrite existing starter files")
    i.set_defaults(func=cmd_init)
    c2 = sub.add_parser("compare", help="theory, 1D and 2D wall pressures on one case")
    c2.add_argument("case")
    c2.add_argument("--out", required=True, help="output folder (refused if not empty)")
    c2.add_argument("--force", action="store_true", help="overwrite a non-empty --out")
    c2.add_argument("--quiet", action="store_true", help="no progress on stderr")
    c2.add_argument("--check-mesh", action="store_true",
                    help="run the 2D model again on its mesh refined once (every triangle "
                         "split in four: 4-11x the 2D time on the examples) and state how "
                         "far its segment forces move")
    c2.set_defaults(func=cmd_compare)
    ch = sub.add_parser("chart", help="slice-theory key results over a parameter grid")
    ch.add_argument("sweep", help="sweep file ([sweep] theta_w, wall_friction, phi, N lists)")
    ch.add_argument("--out", required=True, help="output folder (refused if not empty)")
    ch.add_argument("--workers", type=int, default=1, help="local worker processes")
    ch.add_argument("--scheduler", help="address of an existing Dask scheduler (the dask "
                    "extra); the sweep runs on its workers instead of local processes")
    ch.add_argument("--force", action="store_true", help="overwrite a non-empty --out")
    ch.add_argument("--quiet", action="store_true", help="no progress on stderr")
    ch.set_defaults(func=cmd_chart)
    return p


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (CaseError, TheoryInvalidError) as exc:
        return _err(str(exc))


if __name__ == "__main__":
    sys.exit(main())
