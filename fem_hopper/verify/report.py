"""report.md and verification.json of a verification run."""

from __future__ import annotations

import json
import math

from ..output.writer import strict_json

ASSUMPTIONS = """\
* Parameter sets of the paper: nu = 1/3, wall friction mu = 30 deg, theta_w = 15
  and 30 deg, N = z2/z1 = 5, 10, 15. **phi = 30 deg is our assumption**: the paper
  does not state the internal friction angle. psi = 0 (isochoric plastic flow, the
  paper's) except in check 5.
* Units: checks 2-5 use the paper's normalised units (z_bar = z/z1, sigma_bar =
  sigma/(gamma z1), w_bar = E w/(gamma z1^2)). Check 6 runs the command line on the
  paper's dimensional inputs, N = 5, z1 = 0.1 m, gamma = E = 1, in which the
  caption stresses are sigma = sigma_bar/10 and the outlet displacement is
  u1 = (1 - nu^2) X.
* The caption value at theta_w = 15 deg, X = 0.007 (0.0164) is past the outlet's
  yield onset (X* = 0.00626): the paper extrapolated the elastic-bottom solution.
  The admissible three-zone value, which we compute, is 0.01914; check 6 shows
  both and that the extrapolated stress violates the yield condition.
* Compression is positive throughout.
* Every reference is independent of the FE model: closed forms, the slice
  theory (a separate code path sharing only the Case), the quoted numbers of the
  paper and the independent reference values of docs/theory.md.
"""


def _cell(text):
    return str(text).replace("|", "\\|")


def _fmt(x):
    if isinstance(x, float) and not math.isfinite(x):
        return "nan"
    return f"{x:.6g}"


def write_report(out, checks, meta):
    verdict = "PASSED" if meta["passed"] else "FAILED"
    head = (f"Mode: {'quick' if meta['quick'] else 'full'}; {meta['passed_rows']}/"
            f"{meta['total_rows']} rows pass; **{verdict}**; {meta['elapsed']:.1f} s on "
            f"{meta['machine']}.")
    lines = ["# fem-hopper verification report", "", head, "", "## Assumptions", "",
             ASSUMPTIONS]
    for rec in checks:
        ok = all(r.passed for r in rec.rows)
        lines += [f"## Check {rec.check} ({'pass' if ok else 'FAIL'})", "",
                  "| case | quantity | value | reference | error | threshold | pass |",
                  "|---|---|---|---|---|---|---|"]
        for r in rec.rows:
            sense = "<=" if r.threshold.sense == "max" else ">="
            shown = "" if r.threshold.sense == "min" else _fmt(r.error)
            lines.append(f"| {_cell(r.case)} | {_cell(r.quantity)} | {_fmt(r.value)} "
                         f"| {_fmt(r.reference)} "
                         f"| {shown} | {sense} {_fmt(r.threshold.limit)} | "
                         f"{'yes' if r.passed else '**NO**'} |")
        lines += ["", "Thresholds (from `fem_hopper/verify/data/thresholds.toml`):", ""]
        for t in {r.threshold.name: r.threshold for r in rec.rows}.values():
            sense = "error <=" if t.sense == "max" else "value >="
            lines.append(f"* `{t.name}` ({sense} {_fmt(t.limit)}): {t.why}")
        if rec.notes:
            lines += [""] + [f"* {n}" for n in rec.notes]
        if rec.figures:
            lines += [""] + [f"![{f}](figures/{f})" for f in rec.figures]
        lines.append("")
    (out / "report.md").write_text("\n".join(lines))


def write_json(out, checks, meta):
    data = dict(meta, checks=[{"check": rec.check,
                               "passed": all(r.passed for r in rec.rows),
                               "notes": rec.notes, "figures": rec.figures,
                               "rows": [r.as_dict() for r in rec.rows]} for rec in checks])
    (out / "verification.json").write_text(json.dumps(strict_json(data), indent=1))
