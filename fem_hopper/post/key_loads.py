"""The loads a user reads off a run, one set of names for every model, in SI beside _bar.

:func:`key_loads` reads them off the run's own ``history.csv`` rows (every converged
increment), so that they are exactly what the files say:

* ``peak_wall_pressure_filling``: the largest wall pressure at the end of filling,
  where it acts;
* ``peak_wall_pressure``: the largest over the whole run, where and at which outlet
  displacement u1;
* ``overpressure_over_filling``: that peak over the filling one (how much the switch
  raises the wall pressure above the filled hopper's);
* ``overpressure_over_passive``: that peak over the steady passive one, the peak of
  the first fully passive state (how far the moving interface's peak exceeds the
  pressure the discharge settles to; slice models only, where they reach that state);
* ``switch`` and ``fully_passive``: the first increment whose outlet zone is passive
  (``discharge-2``) and the first fully passive one (``discharge-3``), upper bounds
  of the transitions at the increments' spacing (slice models only: the 2D wall's
  passive zone comes in patches, not in the slice stages);
* ``wall_force_filling``, ``wall_force_end`` and ``wall_force_peak``: the total
  normal and shear (friction drag) force on one wall per unit length of the hopper,
  at the end of filling, at the last increment and where the normal force is
  largest.

The slice models' wall pressure is the pointwise sigma_n (above the outlet corner);
the 2D model's is the wall segments' mean pressure (``wall_forces.csv``: the loads
that converge with the mesh; its pointwise sigma_n is a saw-tooth that does not).
Pressures in kPa, forces in kN/m, heights and u1 in m; compression positive.

Example
-------
>>> from fem_hopper.case import case_from_dict
>>> case = case_from_dict({
...     "hopper": {"theta_w": 30.0, "wall_friction": 20.0, "z1": 1.0, "z2": 5.0},
...     "material": {"E": 1e7, "nu": 0.3, "phi": 30.0, "psi": 0.0, "c": 0.0,
...                  "gamma": 1e4}})
>>> rows = [{"stage": "filling", "u1_bar": 0.0, "sigma_n_max_bar": 2.0,
...          "z_bar_at_sigma_n_max": 1.5, "N_bar_wall": 6.0, "T_bar_wall": 2.2},
...         {"stage": "discharge-2", "u1_bar": 1.0, "sigma_n_max_bar": 5.0,
...          "z_bar_at_sigma_n_max": 1.0, "N_bar_wall": 7.0, "T_bar_wall": 2.5}]
>>> r = key_loads(case, "1d", rows)
>>> r["peak_wall_pressure"]["sigma_n_kPa"], r["overpressure_over_filling"]
(50.0, 2.5)
"""

from __future__ import annotations

# the history columns each model's wall pressure is read from
POINTWISE = ("sigma_n_max_bar", "z_bar_at_sigma_n_max")
SEGMENT_MEANS = ("sigma_n_segment_max_bar", "z_bar_at_sigma_n_segment_max")
READ_FROM = {
    "pointwise": "the wall pressure sigma_n at its largest point above the outlet corner",
    "segments": "the largest mean wall pressure of the 10 wall segments (wall_forces.csv): "
                "the 2D loads that converge with the mesh, not its pointwise saw-tooth",
}


def key_loads(case, kind: str, history: list[dict]) -> dict:
    """The key loads of a run of ``case`` under model ``kind`` from its history rows
    (see the module docstring); {} before the first increment."""
    if not history:
        return {}
    value, where = SEGMENT_MEANS if kind == "2d" else POINTWISE
    scales = _Scales(case)
    filling = [r for r in history if r["stage"] == "filling"]
    end_of_filling = filling[-1] if filling else None
    peak = max(history, key=lambda r: r[value])
    out = {"read_from": READ_FROM["segments" if kind == "2d" else "pointwise"],
           "peak_wall_pressure_filling": (scales.pressure(end_of_filling, value, where)
                                          if end_of_filling else None),
           "peak_wall_pressure": scales.pressure(peak, value, where, at=True)}
    out["overpressure_over_filling"] = (peak[value] / end_of_filling[value]
                                        if end_of_filling and end_of_filling[value] > 0
                                        else None)
    switch = _first(history, "discharge-2", "discharge-3")
    passive = _first(history, "discharge-3")
    out["overpressure_over_passive"] = (peak[value] / passive[value]
                                        if passive and passive[value] > 0 else None)
    out["switch"] = scales.displacement(switch) if kind != "2d" else None
    out["fully_passive"] = scales.displacement(passive) if kind != "2d" else None
    out["wall_force_filling"] = scales.force(end_of_filling) if end_of_filling else None
    out["wall_force_end"] = scales.force(history[-1], at=True)
    out["wall_force_peak"] = scales.force(max(history, key=lambda r: r["N_bar_wall"]),
                                          at=True)
    return out


def _first(history, *stages):
    return next((r for r in history if r["stage"] in stages), None)


class _Scales:
    """The case's scales: gamma z1 (Pa), gamma z1^2 (N/m), z1 (m), gamma z1^2/E (m)."""

    def __init__(self, case):
        self.stress, self.z1 = case.stress_scale, case.z1
        self.line_force = case.stress_scale * case.z1
        self.u1 = case.displacement_scale

    def _at(self, row):
        return {"u1_bar": row["u1_bar"], "u1_m": row["u1_bar"] * self.u1}

    def pressure(self, row, value, where, at=False):
        out = {"sigma_n_bar": row[value], "sigma_n_kPa": row[value] * self.stress / 1e3,
               "z_bar": row[where], "z_m": row[where] * self.z1}
        return {**out, **self._at(row)} if at else out

    def displacement(self, row):
        return self._at(row) if row else None

    def force(self, row, at=False):
        out = {"N_bar": row["N_bar_wall"], "N_kN_per_m": row["N_bar_wall"] * self.line_force / 1e3,
               "T_bar": row["T_bar_wall"], "T_kN_per_m": row["T_bar_wall"] * self.line_force / 1e3}
        return {**out, **self._at(row)} if at else out
