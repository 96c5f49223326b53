"""The slice theory as a model: States along the loading programme, key results.

``run_theory(case)`` yields one State at the end of filling and one per
discharge increment of ``case.discharge_schedule()``, exactly like the FE
models, so that the writers treat all models alike. Normalised units,
compression positive.

Example
-------
>>> from fem_hopper.case import case_from_dict
>>> from fem_hopper.theory_model import run_theory
>>> case = case_from_dict({
...     "hopper": {"theta_w": 30.0, "wall_friction": 30.0, "z1": 1.0, "z2": 15.0},
...     "material": {"E": 1.0, "nu": 1/3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
...     "discharge": {"steps": 4, "u1_bar_max": 2.0}})
>>> [s.stage for s in run_theory(case)]
['filling', 'discharge-1', 'discharge-1', 'discharge-2', 'discharge-2']
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize_scalar

from .slice_theory import SliceTheory
from .state import State

PROFILE_POINTS = 401


def state_of(theory, snapshot, step, n=PROFILE_POINTS):
    z = snapshot.points(n)
    p = snapshot.evaluate(z)
    return State(step=step, stage=snapshot.stage, u1_bar=snapshot.u1, load_factor=1.0,
                 z_bar=z, w_bar=p["u"], sigma_z_bar=p["sigma_z"], sigma_x_bar=p["sigma_x"],
                 sigma_y_bar=p["sigma_y"], zone=p["zone"].astype(str),
                 eta_bar=snapshot.eta, xi_bar=snapshot.xi)


def recorded_steps(case):
    """Steps of run_theory that are recorded: the end of filling and every record value."""
    return {0} | {i + 1 for i, u in enumerate(case.discharge_schedule())
                  if case.is_recorded(float(u))}


def run_theory(case, n=PROFILE_POINTS):
    """Yield the States of the slice theory for ``case`` (filling, then discharge)."""
    theory = SliceTheory.from_case(case)
    yield state_of(theory, theory.snapshot(0.0), 0, n)
    for step, u1 in enumerate(case.discharge_schedule(), start=1):
        yield state_of(theory, theory.snapshot(float(u1)), step, n)


def _peak_of(theory, xi, n=801):
    """Max over z of sigma_x in stage 2 at xi, and where (z, eta)."""
    eta = theory.eta_of_xi(xi)
    snap = theory._three_zone(xi, eta, float("nan"))
    z = snap.points(n)
    sx = snap.evaluate(z)["sigma_x"]
    i = int(np.argmax(sx))
    return float(sx[i]), float(z[i])


def key_results(case, scan=161, points=801):
    """The theory's key results in normalised units (see ``README.md``).

    Returns a dict with eta at the end of filling, u1_bar at first passive yield
    of the outlet and at the fully passive state, the peak wall pressure over the
    discharge (value, z_bar, xi_bar), and the local and global overpressure
    factors against the steady (fully passive) wall pressure.
    """
    th = SliceTheory.from_case(case)
    wf = case.wall_factor
    z = np.linspace(1.0, th.N, points)
    sx_pass = th.top.sigma_x(z)
    zi = z[:-1]  # sigma_n = 0 at the free surface: the local ratio is 0/0 there
    sx_pass_i = sx_pass[:-1]
    if not case.plasticity:
        return {"model": "theory-elastic"}
    fill = th.snapshot(0.0)
    sx_fill = fill.evaluate(z)["sigma_x"]
    # stage 2 carries the peak: scan xi, then refine around the best grid point
    xis = np.linspace(1.0, th.xi_fully_passive, scan)
    peaks = [_peak_of(th, x, points) for x in xis[:-1]]
    j = int(np.argmax([p[0] for p in peaks]))
    lo, hi = xis[max(j - 1, 0)], xis[min(j + 1, len(xis) - 2)]
    best = minimize_scalar(lambda x: -_peak_of(th, x, points)[0], bounds=(lo, hi),
                           method="bounded", options={"xatol": 1e-10})
    xi_peak = float(best.x) if -best.fun >= peaks[j][0] else float(xis[j])
    sx_peak, z_peak = _peak_of(th, xi_peak, points)
    # local overpressure: max over the discharge of sigma_n(z)/sigma_n_passive(z);
    # it peaks at the outlet when the outlet first yields (xi -> 1)
    local = max(float(np.max(th.snapshot(u).evaluate(zi)["sigma_x"] / sx_pass_i))
                for u in (0.0, th.u1_first_passive))
    for x in xis[1:-1]:
        snap = th._three_zone(x, th.eta_of_xi(x), float("nan"))
        local = max(local, float(np.max(snap.evaluate(zi)["sigma_x"] / sx_pass_i)))
    return {
        "eta_bar_filling": th.eta_filling,
        "u1_bar_first_passive": th.u1_first_passive,
        "eta_bar_first_passive": th.eta_first_passive,
        "u1_bar_fully_passive": th.u1_fully_passive,
        "xi_bar_fully_passive": th.xi_fully_passive,
        "sigma_n_bar_max_filling": wf * float(np.max(sx_fill)),
        "sigma_n_bar_max_passive": wf * float(np.max(sx_pass)),
        "sigma_n_bar_peak": wf * sx_peak,
        "z_bar_at_sigma_n_peak": z_peak,
        "xi_bar_at_sigma_n_peak": xi_peak,
        "u1_bar_at_sigma_n_peak": th.u1_of_xi(xi_peak),
        "overpressure_local": local,
        "overpressure_global": sx_peak / float(np.max(sx_pass)),
    }
