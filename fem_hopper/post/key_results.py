"""The slice theory's key results read off the States of a 1D FE run, as they come.

:class:`FEKeyResults` takes the States one at a time (so a long run keeps no
list of them) and gives the theory's key results where the FE has them:

* ``eta_bar_filling`` and ``sigma_n_bar_max_filling`` at the end of filling;
* ``u1_bar_first_passive``: where the yield gap k sigma_z - sigma_x, extrapolated
  to the outlet, reaches zero, from the last two increments before the outlet
  zone turns passive (:mod:`fem_hopper.post.estimators`);
* the peak wall pressure over the discharge, where and when (largest sample:
  the FE's values are at its quadrature points);
* once the column is fully passive (stage ``discharge-3``, the steady passive
  wall pressure): ``u1_bar_fully_passive_reached`` (the first such increment, an
  upper bound of the transition), ``sigma_n_bar_max_passive``,
  ``overpressure_global`` (peak over the passive maximum) and
  ``overpressure_local``: the max over the discharge of sigma_n(z) over the
  passive sigma_n(z) where the latter is above ``PASSIVE_FLOOR`` of its maximum,
  and at the outlet at the switch (the ratio extrapolated to z = 1 from the two
  lowest points, then in u1 to the switch), where the theory puts it.

Normalised units, compression positive.

Example
-------
A coarse 1D run (40 elements) against the theory's switch, 0.80633:

>>> from fem_hopper.case import case_from_dict
>>> from fem_hopper.run import run
>>> from fem_hopper.theory.slice_theory import SliceTheory
>>> case = case_from_dict({
...     "hopper": {"theta_w": 30.0, "wall_friction": 30.0, "z1": 1.0, "z2": 5.0},
...     "material": {"E": 1.0, "nu": 1/3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
...     "discharge": {"u1_bar_max": 3.0, "steps": 30}, "model": {"elements": 40}})
>>> acc = FEKeyResults(case)
>>> for state, _, _ in run(case):
...     acc.add(state)
>>> r = acc.result()
>>> exact = SliceTheory.from_case(case).u1_first_passive
>>> abs(r["u1_bar_first_passive"] / exact - 1) < 1e-2, r["fully_passive"]
(True, False)
"""

from __future__ import annotations

import math

import numpy as np

from .estimators import at_outlet, at_switch, u1_first_passive

PASSIVE_FLOOR = 0.01


class FEKeyResults:
    """Streaming key results of one FE run of ``case`` (see the module docstring)."""

    def __init__(self, case):
        self.case = case
        self.filling = None            # (eta_bar, max sigma_n) at the end of filling
        self.stage1 = []               # (u1, z[:2], sigma_z[:2], sigma_x[:2], sn at z = 1)
        self.outlet_passive = False    # the outlet zone has turned passive
        self.peak = None               # (sigma_n, z_bar, u1_bar) over the discharge
        self.envelope = None           # elementwise max of sigma_n over the discharge
        self.passive = None            # (u1_bar, z, sigma_n) of the first fully passive state

    @property
    def fully_passive(self) -> bool:
        return self.passive is not None

    def add(self, state) -> None:
        """Take one converged State (in order)."""
        sn = state.wall_pressure(self.case.wall_factor)
        if state.u1_bar == 0:
            self.filling = (state.eta_bar, float(np.max(sn)))
            return
        if self.fully_passive:
            return                     # the stresses stop changing
        if state.zone[0] != "passive" and not self.outlet_passive:
            z = state.z_bar
            self.stage1 = self.stage1[-1:] + [(state.u1_bar, z[:2], state.sigma_z_bar[:2],
                                               state.sigma_x_bar[:2], at_outlet(z, sn))]
        else:
            self.outlet_passive = True
        i = int(np.argmax(sn))
        if self.peak is None or sn[i] > self.peak[0]:
            self.peak = (float(sn[i]), float(state.z_bar[i]), float(state.u1_bar))
        self.envelope = sn.copy() if self.envelope is None else np.maximum(self.envelope, sn)
        if state.stage == "discharge-3":
            self.passive = (float(state.u1_bar), state.z_bar.copy(), sn.copy())

    def switch(self) -> float:
        """u1_bar where the outlet first yields passively (nan before it has)."""
        if not self.outlet_passive:
            return math.nan
        return float(u1_first_passive(self.case.k, [s[:4] for s in self.stage1]))

    def result(self) -> dict:
        """The key results so far (the passive ones only once fully passive)."""
        out = {"model": "1d FE", "fully_passive": self.fully_passive}
        if self.filling is not None:
            out.update(eta_bar_filling=self.filling[0], sigma_n_bar_max_filling=self.filling[1])
        out["u1_bar_first_passive"] = self.switch()
        if self.peak is not None:
            out.update(sigma_n_bar_peak=self.peak[0], z_bar_at_sigma_n_peak=self.peak[1],
                       u1_bar_at_sigma_n_peak=self.peak[2])
        if self.fully_passive:
            u1, z, passive = self.passive
            use = passive > PASSIVE_FLOOR * passive.max()
            local = float((self.envelope[use] / passive[use]).max())
            out.update(u1_bar_fully_passive_reached=u1,
                       sigma_n_bar_max_passive=float(passive.max()),
                       overpressure_global=self.peak[0] / float(passive.max()),
                       overpressure_local=float(np.nanmax([local, self._outlet_local(z,
                                                                                     passive)])))
        return out

    def _outlet_local(self, z, passive) -> float:
        """sigma_n/sigma_n_passive at z = 1 at the switch (nan without one)."""
        switch = self.switch()
        if not math.isfinite(switch):
            return math.nan
        p = at_outlet(z, passive)
        return float(at_switch(switch, [(s[0], s[4] / p) for s in self.stage1]))
