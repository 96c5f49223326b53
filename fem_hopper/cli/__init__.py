"""Command line: ``fem-hopper check | run | verify | mesh | init | compare | chart``.

Bad input is one line on stderr, ``error: ...``, exit status 2, no traceback,
and nothing already written is touched. A run that fails or is interrupted
part way keeps every finished increment and says in ``summary.json`` where and
why it stopped (exit 1, or 130 on Ctrl-C and 143 on SIGTERM).

Each command is a module of this room (``check``, ``run``, ``verify``, ``mesh``,
``compare``, ``chart``, ``init``) with a ``main(args)``, imported only when that
command runs (the one place in the package, with its lazy exports, where imports
wait): the models load scikit-fem, SciPy and matplotlib, which ``--help`` and
``check`` do not need, so both start at once.

Lives here: the parser and :func:`main` (this module), the shared one-line error
(:mod:`.common`), and one module a command.

May import: every room below it; nothing imports the command line but
``__main__``.
"""

from __future__ import annotations

import argparse
import importlib
from importlib.metadata import PackageNotFoundError, version

from ..errors import CaseError, TheoryInvalidError
from .common import err


def _version():
    try:
        return version("fem-hopper")
    except PackageNotFoundError:   # run from a checkout that was never installed
        return "unknown (not installed)"


def build_parser():
    p = argparse.ArgumentParser(prog="fem-hopper", description=(
        "Wall pressure of a granular solid in a plane wedge hopper during filling and "
        "discharge: slice theory and finite elements (compression positive)."))
    p.add_argument("--version", action="version", version=f"fem-hopper {_version()}")
    sub = p.add_subparsers(dest="subcommand", required=True)
    c = sub.add_parser("check", help="validate a case file and print derived quantities")
    c.add_argument("case")
    c.add_argument("--mesh", help="2D: check this gmsh mesh against the case instead of "
                   "[model] mesh")
    c.set_defaults(command="check")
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
    r.set_defaults(command="run")
    v = sub.add_parser("verify", help="run the verification suite and write its report")
    v.add_argument("--out", required=True, help="report folder (refused if not empty)")
    v.add_argument("--quick", action="store_true",
                   help="two paper cases instead of six (the CI subset)")
    v.add_argument("--only", help="comma-separated subset of: constitutive, elastic, "
                   "plastic, newton, dilatancy, paper, plane2d, radial, cone, axisymmetric")
    v.add_argument("--verification-dir", help="folder with thresholds.toml and cases/ "
                   "(default: the cases and thresholds shipped in fem_hopper/verify/data)")
    v.add_argument("--force", action="store_true", help="overwrite a non-empty --out")
    v.add_argument("--quiet", action="store_true", help="no progress on stderr")
    v.set_defaults(command="verify")
    m = sub.add_parser("mesh", help="write a triangular mesh (gmsh 2.2) of the hopper for "
                       "the 2D model")
    m.add_argument("case")
    m.add_argument("-o", "--output", help="the .msh file to write (default: the case's "
                   "[model] mesh)")
    m.add_argument("--h", type=float, help="element size at mid-height [m] "
                   "(default (z2 - z1)/24); rows shrink towards the outlet")
    m.add_argument("--half", action="store_true", help="right half with a symmetry axis "
                   "(a cone's mesh always is: its meridian half plane)")
    m.add_argument("--force", action="store_true", help="overwrite an existing file")
    m.set_defaults(command="mesh")
    i = sub.add_parser("init", help="write starter case files into a folder (the seed "
                       "hopper, a 2D wedge, a comparison, a chart sweep)")
    i.add_argument("dir")
    i.add_argument("--force", action="store_true", help="overwrite existing starter files")
    i.set_defaults(command="init")
    c2 = sub.add_parser("compare", help="theory, 1D and 2D wall pressures on one case")
    c2.add_argument("case")
    c2.add_argument("--out", required=True, help="output folder (refused if not empty)")
    c2.add_argument("--force", action="store_true", help="overwrite a non-empty --out")
    c2.add_argument("--quiet", action="store_true", help="no progress on stderr")
    c2.add_argument("--check-mesh", action="store_true",
                    help="run the 2D model again on its mesh refined once (every triangle "
                         "split in four: 4-11x the 2D time on the examples) and state how "
                         "far its segment forces move")
    c2.set_defaults(command="compare")
    ch = sub.add_parser("chart", help="slice-theory key results over a parameter grid")
    ch.add_argument("sweep", help="sweep file ([sweep] theta_w, wall_friction, phi, N lists)")
    ch.add_argument("--out", required=True, help="output folder (refused if not empty)")
    ch.add_argument("--workers", type=int, default=1, help="local worker processes")
    ch.add_argument("--scheduler", help="address of an existing Dask scheduler (the dask "
                    "extra); the sweep runs on its workers instead of local processes")
    ch.add_argument("--force", action="store_true", help="overwrite a non-empty --out")
    ch.add_argument("--quiet", action="store_true", help="no progress on stderr")
    ch.set_defaults(command="chart")
    return p


def main(argv=None):
    """The ``fem-hopper`` entry point: parse ``argv``, run the command's module."""
    args = build_parser().parse_args(argv)
    command = importlib.import_module(f"{__name__}.{args.command}")
    try:
        return command.main(args)
    except (CaseError, TheoryInvalidError) as exc:
        return err(str(exc))

