"""The docs' table of a `fem-hopper verify` run: each check, its rows, the row nearest its bar.

For every check of a run's ``verification.json``: how many rows pass, and the row that
comes nearest its threshold (yes/no rows left out unless they fail) (the largest error over the limit for a ``max`` bar, the
smallest value over the limit for a ``min`` bar) with its case, quantity, measured
error or value, reference, bar and the bar's reason from ``thresholds.toml``.

    fem-hopper verify --quick --out v && cp v/verification.json verification/verify_quick.json
    python verification/verify_table.py verification/verify_quick.json

``tests/test_verify.py`` runs the quick suite afresh and checks that its rows are the
shipped record's, so the page's numbers are a fresh run's.
"""

from __future__ import annotations

import argparse
import json

from fem_hopper.verify.rows import load_thresholds
from fem_hopper.verify.suite import VERIFICATION_DIR


def margin(row):
    """How far the row is used of its bar: error / limit for a ``max`` bar, limit /
    value for a ``min`` one (1 is at the bar, above 1 fails)."""
    limit = row["threshold"]
    if row["sense"] == "max":
        return abs(row["error"]) / limit if limit else float("inf")
    value = row["value"]
    return limit / value if value else float("inf")


def _is_flag(row):
    """A yes/no row (1 = yes) at its bar: it says nothing of how near a bar a
    measurement comes, so it is shown only if it fails."""
    return row["sense"] == "min" and row["threshold"] == 1.0 and row["value"] in (0, 1)


def _number(x):
    return "-" if x is None else f"{x:.3g}"


def _reference(row):
    """The row's reference value; a bound on an observed order has none (0)."""
    none = row.get("reference") in (None, 0) and row["sense"] == "min"
    return "-" if none else _number(row.get("reference"))


def table(data, thresholds):
    """The markdown table of one verification.json (as a dict)."""
    out = [(f"{data['passed_rows']} of {data['total_rows']} rows pass "
           f"({'quick' if data['quick'] else 'full'} suite)."), "",
           ("| check | rows passing | nearest its bar: case, quantity | measured | reference "
           "| bar | used of the bar | why the bar is that size |"),
           "|---|---|---|---|---|---|---|---|"]
    for check in data["checks"]:
        rows = check["rows"]
        measured_rows = [r for r in rows if not _is_flag(r) or not r["passed"]] or rows
        worst = max(measured_rows, key=margin)
        measured = worst["error"] if worst["sense"] == "max" else worst["value"]
        sense = "<=" if worst["sense"] == "max" else ">="
        why = thresholds[worst["threshold_name"]].why.replace("|", "\\|")
        out.append(f"| {check['check']} | {sum(r['passed'] for r in rows)} of {len(rows)} | "
                   f"{worst['case']}: {worst['quantity']} | {_number(measured)} | "
                   f"{_reference(worst)} | {sense} {worst['threshold']:g} | "
                   f"{margin(worst):.2g} | {why} |")
    return "\n".join(out)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("json", help="a verify run's verification.json")
    a = p.parse_args(argv)
    with open(a.json) as f:
        data = json.load(f)
    print(table(data, load_thresholds(VERIFICATION_DIR / "thresholds.toml")))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
