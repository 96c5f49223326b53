"""The State every model produces and every writer consumes.

A State holds one converged (or analytic) state of the hopper in the paper's
normalised units (``_bar``): z_bar = z/z1, sigma_bar = sigma/(gamma z1),
w_bar = E w/(gamma z1^2). Compression is positive and w is positive downward.
Stresses are the principal ones of the slice model (sigma_z, sigma_x, sigma_y);
the wall pressure is sigma_n = sigma_x/(1 - tan mu tan theta_w). The 2D model's
States hold the values along its wall (z_bar of the wall points), its own
sigma_n from the wall reactions, and the whole-domain fields for the VTU.

Example
-------
A stage-2 zone pattern along z: P'' at the outlet, E, then P' at the top.

>>> from fem_hopper.state import interfaces, stage_of
>>> z = [1.0, 2.0, 3.0, 4.0, 5.0]
>>> zone = ["passive", "passive", "elastic", "passive", "passive"]
>>> interfaces(z, zone)      # (eta, xi), each halfway across its transition
(3.5, 2.5)
>>> stage_of(zone, filling=False)
'discharge-2'
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

ZONES = ("elastic", "passive", "active")


@dataclass(frozen=True)
class State:
    """One state of the hopper (normalised, compression positive)."""

    step: int
    stage: str
    u1_bar: float
    load_factor: float
    z_bar: np.ndarray
    w_bar: np.ndarray
    sigma_z_bar: np.ndarray
    sigma_x_bar: np.ndarray
    sigma_y_bar: np.ndarray
    zone: np.ndarray
    eta_bar: float = float("nan")
    xi_bar: float = float("nan")
    iterations: int = 0
    residual: float = 0.0
    plastic_strain: np.ndarray | None = None
    residuals: tuple = field(default=(), repr=False)
    # the 2D model's wall pressure from the wall reactions (None: sigma_x times
    # the wall factor, the slice models' relation) and its whole-domain fields
    sigma_n_bar: np.ndarray | None = None
    fields: dict | None = field(default=None, repr=False)
    # True where the increment was reached by Newton without its stall stop, the last
    # recovery (solver.recoveries.PatientNewton)
    patient_newton: bool = False
    # the wall values are read above this z_bar only: the 2D outlet corner is a
    # stress singularity (-inf: everywhere, the slice models)
    corner_z_bar: float = float("-inf")
    # the wall samples are P2 edges (vertex, mid-side, vertex, ...: the 2D model) and
    # tan(mu) times the mobilised friction fraction there (None: tan(mu), full)
    wall_p2: bool = False
    wall_mobilised: np.ndarray | None = field(default=None, repr=False)
    # the 2D model's share of the section's area on the yield surface (nan: the slice
    # models, whose plastic share is that of the wall length, from ``zone``)
    plastic_fraction: float = float("nan")
    # False where the last Newton iteration of the 2D increment still changed the set
    # of wall nodes in contact (a node at zero pressure and zero gap)
    contact_settled: bool = True
    # reached by the solver's viscosity homotopy after the cut-backs (its answer the
    # model's own rate-independent solve), and the number of viscous steps it was
    # relaxed at its load before that solve converged (0: not relaxed)
    viscous_walk: bool = False
    relaxation_steps: int = 0
    # the outlet's mean vertical pressure, from its reactions (the 2D model); nan: the
    # slice models, whose sigma_z_bar[0] is the section's mean at the outlet
    sigma_z_outlet_bar: float = float("nan")

    @property
    def sigma_z_bottom_bar(self) -> float:
        """The mean vertical stress on the outlet (compression positive)."""
        return (self.sigma_z_outlet_bar if np.isfinite(self.sigma_z_outlet_bar)
                else float(self.sigma_z_bar[0]))

    def wall_pressure(self, wall_factor: float) -> np.ndarray:
        """sigma_n_bar at z_bar: the model's own, or wall_factor * sigma_x_bar."""
        return wall_factor * self.sigma_x_bar if self.sigma_n_bar is None else self.sigma_n_bar

    def wall_mask(self, wall_factor: float) -> np.ndarray:
        """True where the wall values are read: sigma_n finite and above the corner."""
        return np.isfinite(self.wall_pressure(wall_factor)) & (self.z_bar > self.corner_z_bar)


@dataclass(frozen=True)
class Increment:
    """What the Newton driver knows of one converged increment (normalised).

    Handed to a model's ``make_state`` with the displacement and the trial
    material state, so that the model can build its :class:`State`.
    """

    step: int
    filling: bool
    u1_bar: float
    load_factor: float
    iterations: int
    residual: float
    residuals: tuple = ()
    contact_settled: bool = True


def stage_of(zone, filling: bool) -> str:
    """Name of the loading stage from the zone pattern along z (bottom first).

    ``filling`` while gravity is ramped; then ``discharge-1`` (outlet elastic),
    ``discharge-2`` (passive zone at the outlet, elastic material above it) or
    ``discharge-3`` (fully passive).
    """
    if filling:
        return "filling"
    zone = np.asarray(zone)
    if zone[0] != "passive":
        return "discharge-1"
    if np.all(zone == "passive"):
        return "discharge-3"
    return "discharge-2"


def interfaces(z, zone) -> tuple[float, float]:
    """(eta, xi) from a zone pattern sampled at increasing z.

    eta is the lower end of the passive run that reaches the free surface, xi the
    upper end of the passive run that starts at the outlet, each placed halfway
    between the last sample inside the run and the first outside it. Either is
    nan where its run is absent, and both are nan once the column is fully
    passive (the interfaces have met and vanished).
    """
    z = np.asarray(z)
    passive = np.asarray(zone) == "passive"
    if passive.all():
        return float("nan"), float("nan")
    not_passive = np.flatnonzero(~passive)
    eta = xi = float("nan")
    if passive[-1]:
        i = not_passive[-1]
        eta = 0.5 * (z[i] + z[i + 1])
    if passive[0]:
        j = not_passive[0]
        xi = 0.5 * (z[j - 1] + z[j])
    return float(eta), float(xi)
