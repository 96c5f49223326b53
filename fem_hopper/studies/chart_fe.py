"""One chart point from the 1D FE model (``[sweep] model = "1d"``).

The same metrics as the theory's chart point, read off the FE's own states: the
1D slice FE (P2, ``ELEMENTS`` elements) is run through filling and a discharge of
``STEPS`` increments to past the fully passive state, and

* the run stops at the first fully passive state (stage ``discharge-3``), whose
  wall pressure is the steady passive one: the stresses stop changing there;
* ``overpressure_local`` is the max over the discharge of sigma_n(z) over that
  passive sigma_n(z), at the quadrature points where the passive value is above
  1 % of its maximum (the ratio is 0/0 at the free surface), and at the outlet
  when it first yields, where the theory puts it: the ratio extrapolated to
  z = 1 from the two lowest quadrature points, then in u1 from the last two
  stage-1 increments to the switch (the first quadrature point alone read it
  0.6-1.1 % low);
* ``overpressure_global``, ``peak_over_filling`` and ``peak_over_en_discharge`` use
  the max over z of each state's sigma_n;
* ``u1_bar_switch`` is where the yield gap k sigma_z - sigma_x, extrapolated to
  the outlet, reaches zero, extrapolated from the last two increments before
  the outlet zone turns passive (:mod:`fem_hopper.post.estimators`; the metrics are :class:`fem_hopper.post.key_results.FEKeyResults`).

Where the theory is valid, it only sets the schedule's end: the discharge runs
to 1.2 times its fully passive u1_bar (elsewhere to ``U1_BAR_DEFAULT``), in
``STEPS`` equal increments plus a geometric ladder of ``LADDER`` values from
1e-3 of the end, which resolves the early discharge. A point whose run fails, or
never becomes fully passive, is kept as invalid with the reason. Normalised
units, compression positive.
"""

from __future__ import annotations

import numpy as np

from ..errors import CaseError, SolverError, TheoryInvalidError
from ..post.key_results import FEKeyResults
from ..run import run
from ..theory.slice_theory import SliceTheory
from .grid import AXES, case_of, en_discharge_max

ELEMENTS = 400   # the 1D model's default mesh, the one the verification measures
STEPS = 200
U1_BAR_DEFAULT = 300.0
LADDER = 120


def _schedule(case):
    """(u1_bar_max, extra recorded u1_bar values) of a chart point's discharge.

    The recorded values, a geometric ladder from 1e-3 u1_bar_max, refine the early
    discharge where the switch happens; they are hit exactly by the increments.
    """
    u_max = U1_BAR_DEFAULT
    ok, _ = case.theory_validity()
    if ok:
        try:
            u_max = 1.2 * SliceTheory.from_case(case).u1_fully_passive
        except TheoryInvalidError:
            pass
    return u_max, [float(u) for u in np.geomspace(1e-3 * u_max, u_max, LADDER)[:-1]]


def fe_point(theta_w, mu, phi, N, nu, shape="wedge"):
    """The chart row of one grid point from the 1D FE."""
    row = dict(zip(AXES, (theta_w, mu, phi, N)), valid=False, reason="")
    try:
        base = case_of(theta_w, mu, phi, N, nu, shape)
        u_max, record = _schedule(base)
        case = case_of(theta_w, mu, phi, N, nu, shape,
                        discharge={"u1_bar_max": u_max, "steps": STEPS, "record": record},
                        model={"kind": "1d", "elements": ELEMENTS})
        acc = FEKeyResults(case)
        for s, _, _ in run(case):
            acc.add(s)
            if acc.fully_passive:
                break   # fully passive: the stresses stop changing
    except (CaseError, SolverError, ValueError) as exc:
        row["reason"] = str(exc)
        return row
    if not acc.fully_passive:
        row["reason"] = f"not fully passive by u1_bar = {u_max:.6g}"
        return row
    kr = acc.result()
    peak = kr["sigma_n_bar_peak"]
    row.update(valid=True,
               overpressure_local=kr["overpressure_local"],
               overpressure_global=kr["overpressure_global"],
               peak_over_filling=peak / kr["sigma_n_bar_max_filling"],
               peak_over_en_discharge=peak / en_discharge_max(case),
               u1_bar_switch=kr["u1_bar_first_passive"])
    return row
