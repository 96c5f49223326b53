"""The 2D history's outlet stress: the outlet's mean vertical pressure, from its reactions."""

import numpy as np
import pytest

from fem_hopper.case import case_from_dict
from fem_hopper.output.writer import history_row
from fem_hopper.run import model_for, run


def hopper(kind, theta_w, mu, phi, n, u1_bar_max):
    return case_from_dict({
        "hopper": {"theta_w": theta_w, "wall_friction": mu, "z1": 1.0, "z2": float(n)},
        "material": {"E": 1.0, "nu": 0.3, "phi": phi, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": u1_bar_max, "steps": 4, "record": [u1_bar_max]},
        "model": {"kind": kind}})


def recorded(case):
    return [s for s, rec, _ in run(case, model_for(case)) if rec]


def test_a_narrow_smooth_wedge_carries_the_slice_theorys_outlet_stress():
    # theta_w = mu = 5 deg: the section is nearly uniform, the slice theory's
    # vertical-flow assumption nearly holds. Measured 2.381 (2D, 96 triangles)
    # against 2.366: 0.66 %. The 2 % bar is three times that, because the
    # theory's own error here has no closed form to put a bar on.
    fe, = [s.sigma_z_bottom_bar for s in recorded(hopper("2d", 5.0, 5.0, 30.0, 5, 4.0))
           if s.stage == "filling"]
    slice_, = [s.sigma_z_bottom_bar for s in recorded(hopper("theory", 5.0, 5.0, 30.0, 5, 4.0))
               if s.stage == "filling"]
    assert fe == pytest.approx(slice_, rel=0.02)


def test_the_outlet_stress_is_not_read_at_the_singular_corner():
    # the untuned 20/25/36/6/0 discharge, where the nodal stress at the wall's
    # outlet corner read -0.21 to -0.25 gamma z1: below -c cot(phi), the least
    # normal stress a Mohr-Coulomb point holds (c = 1e-3, the regularising
    # cohesion). The outlet's mean pressure stays compressive.
    case = hopper("2d", 20.0, 25.0, 36.0, 6, 5.0)
    end = recorded(case)[-1]
    assert end.sigma_z_bar[0] < -0.1
    row = history_row(case, end)
    assert row["sigma_z_bottom_bar"] == end.sigma_z_outlet_bar > 0.1
    assert np.isnan(recorded(hopper("1d", 20.0, 25.0, 36.0, 6, 5.0))[-1].sigma_z_outlet_bar)
