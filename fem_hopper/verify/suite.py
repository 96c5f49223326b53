"""``fem-hopper verify``: run the checks, write report.md, verification.json, figures.

Example
-------
>>> from fem_hopper.verify.suite import CHECKS
>>> CHECKS[-3:]
('radial', 'cone', 'axisymmetric')
"""

from __future__ import annotations

import os
import platform
import time
from importlib import resources
from pathlib import Path

from ..output.progress import Bar
from . import figures
from .axisymmetric import check_axisymmetric
from .common import PAPER_CASES, QUICK_CASES
from .cone import check_cone
from .constitutive import check_constitutive
from .dilatancy import check_dilatancy
from .elastic1d import check_elastic
from .newton import check_newton
from .paper import check_paper
from .plane2d import check_plane2d
from .plastic1d import check_plastic
from .radial import check_radial
from .report import write_json, write_report
from .rows import load_thresholds

CHECKS = ("constitutive", "elastic", "plastic", "newton", "dilatancy", "paper", "plane2d",
          "radial", "cone", "axisymmetric")
# the cases and thresholds ship inside the package (a wheel has no checkout to walk up to)
VERIFICATION_DIR = Path(str(resources.files("fem_hopper.verify") / "data"))




def _run_checks(checks, thresholds, cases_dir, cases, quick, out, fig_dir, done, say):
    """Run the selected checks in order, appending their records to ``done``;
    ``say(message)`` as each starts (a progress bar's step)."""
    if "constitutive" in checks:
        say("verify: 1 constitutive law")
        done.append(check_constitutive(thresholds))
    if "elastic" in checks:
        say("verify: 2 elastic 1D FE")
        rec, curves = check_elastic(thresholds, cases_dir, cases)
        figures.elastic_convergence(curves, fig_dir / "elastic_convergence.png")
        rec.figures.append("elastic_convergence.png")
        done.append(rec)
    runs = {}
    if "plastic" in checks or "newton" in checks:
        say("verify: 3 elasto-plastic 1D FE")
        plots = []

        def draw(name, case, th, kr, meshes):
            figures.plastic_convergence(name, meshes, th, kr, fig_dir / f"convergence_{name}.png")
            figures.sigma_n_profiles(name, case, th, meshes[-1], fig_dir / f"sigma_n_{name}.png")
            plots.extend([f"convergence_{name}.png", f"sigma_n_{name}.png"])

        rec, runs = check_plastic(thresholds, cases_dir, cases, draw)
        rec.figures.extend(plots)
        if "plastic" in checks:
            done.append(rec)
    if "newton" in checks:
        say("verify: 4 Newton")
        rec, seqs = check_newton(thresholds, cases_dir, runs)
        figures.newton_sequences(seqs, fig_dir / "newton.png")
        rec.figures.append("newton.png")
        done.append(rec)
    if "dilatancy" in checks:
        say("verify: 5 dilatancy")
        done.append(check_dilatancy(thresholds, cases_dir, cases[:1] if quick else cases[::3]))
    if "paper" in checks:
        say("verify: 6 the paper's numbers (through the command line)")
        done.append(check_paper(thresholds, cases_dir, out / "paper_runs"))
    if "plane2d" in checks:
        say("verify: 7 2D assembly and wedge model")
        done.append(check_plane2d(thresholds, quick,
                                  lambda name, c: figures.prandtl(c, fig_dir / f"{name}.png")))
    if "radial" in checks:
        say("verify: 8 radial stress field")
        done.append(check_radial(thresholds, quick))
    if "cone" in checks:
        say("verify: 9 conical hopper")
        done.append(check_cone(thresholds, quick))
    if "axisymmetric" in checks:
        say("verify: 10 axisymmetric elastic")
        done.append(check_axisymmetric(thresholds))


def run_suite(out, quick=False, verification_dir=VERIFICATION_DIR, checks=CHECKS,
              quiet=False):
    """Run the selected checks; write the report into ``out``. Returns (passed, meta)."""
    t0 = time.perf_counter()
    out = Path(out)
    fig_dir = out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    thresholds = load_thresholds(Path(verification_dir) / "thresholds.toml")
    cases_dir = Path(verification_dir) / "cases"
    cases = QUICK_CASES if quick else PAPER_CASES
    done = []
    with Bar(len(checks), "verify", quiet) as bar:
        _run_checks(checks, thresholds, cases_dir, cases, quick, out, fig_dir, done, bar.step)
    rows = [r for rec in done for r in rec.rows]
    meta = {"quick": quick, "checks": list(checks), "cases": list(cases),
            "passed": all(r.passed for r in rows), "total_rows": len(rows),
            "passed_rows": sum(r.passed for r in rows),
            "elapsed": time.perf_counter() - t0,
            "machine": f"{platform.machine()}, {os.cpu_count()} cores, "
                       f"Python {platform.python_version()}"}
    write_report(out, done, meta)
    write_json(out, done, meta)
    failed = [f"{r.check} / {r.case} / {r.quantity}" for r in rows if not r.passed]
    return meta["passed"], meta, failed
