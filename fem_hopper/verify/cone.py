"""Check 9: the conical hopper (S = 2), the 1D FE against the cone's slice theory.

The FE model of a cone differs from the wedge's in its weights (z^2, 2 alpha1) and
in its third principal strain, the hoop strain w/z, which the return map turns
into a hoop stress and, at yield, an edge return of the Mohr-Coulomb pyramid. The
theory never sees the return map: its plastic zones are the closed forms on the
edge. Rows, each cone:

* sigma_n and w of the 1D FE against the theory at the end of filling, in stage
  1, at three points of stage 2 (the outlet passive zone at 25, 50 and 75 % of its
  climb) and fully passive;
* the theory's fully passive column against the closed form
  sigma_z = (z/m)(1 - (z/N)^m), m = 2 alpha1 k - 3, written out here;
* EN 1991-4's conical exponent n = 2 (F (1 + tan(mu) cot(theta_w)) - 1),
  F = k/(1 - tan mu tan theta_w), against the passive slice's m + 1.
"""

from __future__ import annotations

import math

import numpy as np

from ..theory.en1991 import exponent_n
from ..theory.slice_theory import SliceTheory
from .common import fe_run, hopper_case, profile_errors
from .rows import COMPARISON_FAILURES, Recorder

# (theta_w, mu, phi, nu, N): cones in mass flow that the tests do not use; the quick
# suite takes the first
CONES = ((18.0, 22.0, 34.0, 0.28, 9.0), (28.0, 12.0, 38.0, 0.32, 6.0),
         (10.0, 30.0, 42.0, 0.25, 12.0))
XI_FRACTIONS = (0.25, 0.5, 0.75)
# elements per unit of z_bar: h = 0.025, the wedge's finest mesh in check 3
ELEMENTS_PER_UNIT = 40


def _name(cone):
    return "cone {:g}/{:g}/{:g}, nu {:g}, N {:g}".format(*cone)


def _stage_points(th):
    pts = [("filling", 0.0), ("stage 1", 0.5 * th.u1_first_passive)]
    pts += [(f"stage 2, {int(100 * f)} %", float(th.u1_of_xi(1 + f * (th.xi_fully_passive - 1))))
            for f in XI_FRACTIONS]
    return pts + [("stage 3", 1.1 * th.u1_fully_passive)]


def _fe_rows(rec, cone, th):
    pts = _stage_points(th)
    case = hopper_case(*cone, "cone",
                       model={"elements": int(ELEMENTS_PER_UNIT * (cone[4] - 1))},
                       discharge={"u1_bar_max": 1.2 * th.u1_fully_passive, "steps": 120,
                                  "record": [u for _, u in pts[1:]]})
    states = [s for s, r in fe_run(case) if r]
    for (label, _), s in zip(pts, states):
        err, _ = profile_errors(case, s, th)
        rec.add(_name(cone), f"sigma_n max rel. error, {label}", err["sigma_n"], 0.0,
                "cone.sigma_n_error", error=err["sigma_n"])
        rec.add(_name(cone), f"w max rel. error, {label}", err["w"], 0.0,
                "cone.w_error", error=err["w"])


def _closed_form_rows(rec, cone, th):
    theta_w, mu, phi, _, N = cone
    k = (1 + math.sin(math.radians(phi))) / (1 - math.sin(math.radians(phi)))
    t_mu, t_th = math.tan(math.radians(mu)), math.tan(math.radians(theta_w))
    alpha1 = (t_mu + t_th) / ((1 - t_mu * t_th) * t_th)
    m = 2 * alpha1 * k - 3
    z = np.linspace(1.0, N, 201)
    closed = (z / m) * (1 - (z / N) ** m)
    sz = th.snapshot(1.1 * th.u1_fully_passive).evaluate(z)["sigma_z"]
    err = float(np.abs(sz - closed).max() / np.abs(closed).max())
    rec.add(_name(cone), "fully passive sigma_z vs (z/m)(1 - (z/N)^m), m = 2 alpha1 k - 3",
            err, 0.0, "cone.passive_column", error=err)
    n = exponent_n(k / (1 - t_mu * t_th), t_mu, theta_w, S=2)
    rec.add(_name(cone), "EN 1991-4 conical exponent n vs the passive slice's m + 1", n,
            m + 1, "cone.en_exponent")


def check_cone(thresholds, quick):
    rec = Recorder("9 conical hopper", thresholds)
    for cone in CONES[:1] if quick else CONES:
        th = SliceTheory.from_case(hopper_case(*cone, "cone"))
        _closed_form_rows(rec, cone, th)
        try:
            _fe_rows(rec, cone, th)
        except COMPARISON_FAILURES as exc:
            rec.failed(_name(cone), exc)
    return rec
