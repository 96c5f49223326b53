"""The grid of a chart: its axes and the normalised case of one grid point.

Shared by the theory's chart points (:mod:`fem_hopper.studies.chart`) and the
1D FE's (:mod:`fem_hopper.studies.chart_fe`). Normalised units (gamma = E =
z1 = 1), psi = 0, compression positive.

Example
-------
>>> from fem_hopper.studies.grid import case_of
>>> case = case_of(30.0, 20.0, 30.0, 5.0, 1 / 3)
>>> case.N, case.kind
(5.0, '1d')
"""

from __future__ import annotations

import math

import numpy as np

from ..case import Case, case_from_dict
from ..theory.en1991 import en_profiles

AXES = ("theta_w", "wall_friction", "phi", "N")


def case_of(theta_w, mu, phi, N, nu, shape="wedge", **extra) -> Case:
    """The normalised case of one grid point of a hopper of ``shape``; ``extra``
    tables are added as given."""
    return case_from_dict(dict({
        "hopper": {"shape": shape, "theta_w": theta_w, "wall_friction": mu, "z1": 1.0,
                   "z2": N},
        "material": {"E": 1.0, "nu": nu, "phi": phi, "psi": 0.0, "c": 0.0, "gamma": 1.0}},
        **extra))


def en_discharge_max(case: Case) -> float:
    """Max over the wall of EN 1991-4's discharge p_n (normalised), nan without F_e."""
    try:
        _, prof = en_profiles(case, np.linspace(1.0, case.N, 201))
    except ValueError:
        return math.nan   # EN has no F_e for wall friction above phi
    return float(np.max(prof["discharge"]["p_n"]))
