"""EN 1991-4 (section 6) hopper pressures for a plane wedge or a conical hopper.

The design code's hopper load model, beside the slice theory and the FE:

* mean vertical stress p_v(x) = gamma h_h/(n - 1) [(x/h_h) - (x/h_h)^n]
  + p_vft (x/h_h)^n, x measured up from the apex, h_h the hopper height
  (here z2: the hopper runs from its apex to the free surface or transition);
* normal pressure p_n = F p_v and wall friction p_t = mu_heff F p_v;
* steep hoppers: F_f = 1 - b/(1 + tan(beta)/mu_h) filling, b = 0.2, and
  F_e = (1 + sin(phi_i) cos(eps))/(1 - sin(phi_i) cos(2 beta + eps)) discharge,
  eps = phi_wh + asin(sin(phi_wh)/sin(phi_i)), phi_wh = atan(mu_h);
* shallow hoppers (tan(beta) >= (1 - K)/(2 mu_h)): mu_heff = (1 - K)/(2 tan(beta))
  and F = 1 - b/(1 + tan(beta)/mu_heff) for filling and discharge alike;
* K = 1.1 (1 - sin(phi_i)) (EN 1991-4 eq. 4.7, the mean lateral pressure ratio).

The exponent n
--------------
EN 1991-4 eq. (6.2) writes n = S (F mu cot(beta) + F) - 2 (S = 2 cone, 1 wedge).
The slice balance (docs/theory.md, Equilibrium), d(z sigma_z)/dz =
alpha1 sigma_x - z with sigma_n = F sigma_z, so sigma_x = F (1 - mu tan(beta))
sigma_z and alpha1 (1 - mu tan(beta)) = 1 + mu cot(beta), is

    z sigma_z' = (F (1 + mu cot(beta)) - 1) sigma_z - z,

whose solution with sigma_z(h_h) = p_vft is the EN form with
n = F (1 + mu cot(beta)) - 1. The same balance for a cone (cross-section
~ z^2, perimeter ~ z) gives n = 2 (F (1 + mu cot(beta)) - 1). So the
consistent exponent is n = S (F (1 + mu cot(beta)) - 1): it agrees with the
code's for S = 2 and is larger by one for a wedge. We use it; the shallow-hopper
exponent n = S (1 - b) mu_heff cot(beta) is the same formula with F inserted.

Example
-------
>>> from fem_hopper.theory.en1991 import en_loads
>>> loads = en_loads(beta=15.0, wall_friction=20.0, phi=30.0)
>>> loads.steep, round(loads.F_filling, 6), round(loads.F_discharge, 6)
(True, 0.884805, 1.192869)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

B_FACTOR = 0.2  # EN 1991-4 (6.5): b, an empirical coefficient for hoppers
S_WEDGE = 1.0


@dataclass(frozen=True)
class HopperLoads:
    """The EN 1991-4 coefficients of one hopper (angles in degrees; S = 1 wedge,
    2 cone: the exponent's factor, eq. 6.2)."""

    beta: float
    mu_h: float
    phi: float
    K: float
    steep: bool
    mu_heff: float
    F_filling: float
    F_discharge: float
    S: float = S_WEDGE

    @property
    def n_filling(self):
        return exponent_n(self.F_filling, self.mu_heff, self.beta, self.S)

    @property
    def n_discharge(self):
        return exponent_n(self.F_discharge, self.mu_heff, self.beta, self.S)

    def as_dict(self):
        return {"steep": self.steep, "K": self.K, "mu_heff": self.mu_heff,
                "F_filling": self.F_filling, "F_discharge": self.F_discharge,
                "n_filling": self.n_filling, "n_discharge": self.n_discharge}


def lateral_ratio(phi):
    """K = 1.1 (1 - sin(phi_i)), EN 1991-4 eq. (4.7)."""
    return 1.1 * (1 - math.sin(math.radians(phi)))


def is_steep(beta, mu_h, K):
    """EN 1991-4 (6.1): steep when tan(beta) < (1 - K)/(2 mu_h), written without the
    division (a smooth wall, mu_h = 0, is steep at every beta)."""
    return 2 * mu_h * math.tan(math.radians(beta)) < 1 - K


def filling_factor(beta, mu, b=B_FACTOR):
    """F_f = 1 - b/(1 + tan(beta)/mu) (steep filling; shallow with mu = mu_heff), as
    1 - b mu/(mu + tan(beta)) so that a smooth wall (mu = 0) gives its limit 1."""
    return 1 - b * mu / (mu + math.tan(math.radians(beta)))


def discharge_factor(beta, mu_h, phi):
    """F_e of a steep hopper; needs phi_wh = atan(mu_h) <= phi_i."""
    phi_wh = math.atan(mu_h)
    s = math.sin(math.radians(phi))
    if math.sin(phi_wh) > s:
        raise ValueError(f"EN 1991-4 F_e needs the wall friction angle "
                         f"{math.degrees(phi_wh):.6g} deg <= phi = {phi:g} deg")
    eps = phi_wh + math.asin(math.sin(phi_wh) / s)
    b = math.radians(beta)
    return (1 + s * math.cos(eps)) / (1 - s * math.cos(2 * b + eps))


def exponent_n(F, mu, beta, S=S_WEDGE):
    """n = S (F (1 + mu cot(beta)) - 1): the slice-consistent exponent (see above)."""
    return S * (F * (1 + mu / math.tan(math.radians(beta))) - 1)


def vertical_stress(x, h_h, gamma, n, p_vft=0.0):
    """p_v(x) = gamma h_h/(n - 1) [(x/h_h) - (x/h_h)^n] + p_vft (x/h_h)^n.

    Written as -gamma x expm1((n - 1) ln(x/h_h))/(n - 1) so that n -> 1 gives
    the limit -gamma x ln(x/h_h) without cancellation.
    """
    x = np.asarray(x, dtype=float)
    t = np.log(x / h_h)
    d = n - 1
    shape = -x * t if abs(d) < 1e-12 else -x * np.expm1(d * t) / d
    return gamma * shape + p_vft * np.exp(n * t)


def en_loads(beta: float, wall_friction: float, phi: float,
             K: float | None = None, S: float = S_WEDGE) -> HopperLoads:
    """The EN 1991-4 coefficients for a hopper of half-angle beta (all in degrees):
    a wedge (S = 1) or a cone (S = 2); the factors F are the same for both, the
    exponent n is S times the wedge's."""
    mu_h = math.tan(math.radians(wall_friction))
    K = lateral_ratio(phi) if K is None else K
    steep = is_steep(beta, mu_h, K)
    if steep:
        return HopperLoads(beta, mu_h, phi, K, True, mu_h, filling_factor(beta, mu_h),
                           discharge_factor(beta, mu_h, phi), S)
    mu_eff = (1 - K) / (2 * math.tan(math.radians(beta)))
    F = filling_factor(beta, mu_eff)
    return HopperLoads(beta, mu_h, phi, K, False, mu_eff, F, F, S)


def en_profiles(case, z_bar):
    """EN p_v, p_n, p_t in the paper's normalised units at z_bar (filling, discharge).

    h_h = z2 (N in z_bar units), gamma = 1, p_vft = surcharge/(gamma z1).
    """
    loads = en_loads(case.theta_w, case.wall_friction, case.phi, S=case.S)
    q = case.surcharge / case.stress_scale
    out = {}
    for name, F in (("filling", loads.F_filling), ("discharge", loads.F_discharge)):
        n = exponent_n(F, loads.mu_heff, loads.beta, loads.S)
        pv = vertical_stress(z_bar, case.N, 1.0, n, q)
        out[name] = {"p_v": pv, "p_n": F * pv, "p_t": loads.mu_heff * F * pv}
    return loads, out
