"""What a verification check produces: rows of (measured, reference, error, threshold).

A threshold comes from ``verification/thresholds.toml`` with the reason for its
size; a row passes when ``error <= limit`` (``sense = "max"``, errors) or
``value >= limit`` (``sense = "min"``, observed orders and counts).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..case import read_toml
from ..errors import CaseError, SolverError

# what can stop a comparison part way: it then becomes a failed row, with the reason
COMPARISON_FAILURES = (SolverError, ValueError, ZeroDivisionError, IndexError,
                       np.linalg.LinAlgError, RuntimeError)


@dataclass(frozen=True)
class Threshold:
    name: str
    limit: float
    sense: str
    why: str


@dataclass(frozen=True)
class Row:
    check: str
    case: str
    quantity: str
    value: float
    reference: float
    error: float
    threshold: Threshold

    @property
    def passed(self):
        x = self.error if self.threshold.sense == "max" else self.value
        if not math.isfinite(x):
            return False
        return x <= self.threshold.limit if self.threshold.sense == "max" else \
            x >= self.threshold.limit

    def as_dict(self):
        d = asdict(self)
        d["threshold"] = self.threshold.limit
        d["sense"] = self.threshold.sense
        d["threshold_name"] = self.threshold.name
        d["passed"] = self.passed
        return d


def rel_err(value, reference):
    """|value - reference| / |reference| (absolute where the reference is 0)."""
    scale = abs(reference) if reference != 0 else 1.0
    return abs(value - reference) / scale


def load_thresholds(path):
    """Thresholds by dotted name, e.g. ``"elastic.sigma_error"``."""
    path = Path(path)
    data = read_toml(path, "thresholds file")
    out = {}
    for group, table in data.items():
        for name, t in table.items():
            key = f"{group}.{name}"
            try:
                out[key] = Threshold(key, float(t["limit"]), t["sense"], t["why"])
            except (KeyError, TypeError, ValueError):
                raise CaseError(f"{path}: [{group}] {name} needs limit, sense and why"
                                ) from None
            if out[key].sense not in ("max", "min"):
                raise CaseError(f"{path}: [{group}] {name} sense = {t['sense']!r} is not "
                                "one of max, min")
    return out


class Recorder:
    """Collects the rows of one check; ``add`` looks the threshold up by name."""

    def __init__(self, check, thresholds):
        self.check, self.thresholds, self.rows = check, thresholds, []
        self.figures, self.notes = [], []

    def add(self, case, quantity, value, reference, threshold, error=None):
        value, reference = float(value), float(reference)
        if error is None:
            error = rel_err(value, reference)
        row = Row(self.check, case, quantity, value, reference, float(error),
                  self.thresholds[threshold])
        self.rows.append(row)
        return row

    def failed(self, case, exc):
        """A comparison that could not be completed: one failing row saying why."""
        self.rows.append(Row(self.check, case, f"comparison completed ({exc})", 0.0, 1.0,
                             1.0, self.thresholds["suite.completed"]))
