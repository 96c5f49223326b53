"""Segment wall forces: exact integration, the slice theory's closed form, the 2D
reactions, and the output files."""

import csv
import math

import numpy as np
import pytest
from conftest import cli
from scipy.integrate import quad

from fem_hopper.case import case_from_dict
from fem_hopper.post.wall_forces import segment_forces, segment_mean_pressure, wall_forces
from fem_hopper.run import model_for, run
from fem_hopper.theory.slice_theory import SliceTheory

WEDGE = {"hopper": {"theta_w": 30.0, "wall_friction": 20.0, "z1": 1.0, "z2": 5.0},
         "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0}}


def test_p2_integration_is_exact_for_quadratics_on_cut_edges():
    # three P2 edges on [1, 4]; segments cut them off their nodes
    z = np.linspace(1.0, 4.0, 7)
    lo, hi, N, T = segment_forces(z, z * z, True, 1.0, 4.0, 4, 0.0, np.full(7, 0.5))
    exact = (hi ** 3 - lo ** 3) / 3
    np.testing.assert_allclose(N, exact, rtol=1e-14)
    np.testing.assert_allclose(T, 0.5 * exact, rtol=1e-14)
    # the wall length is dz / cos(theta_w)
    np.testing.assert_allclose(segment_forces(z, z * z, True, 1.0, 4.0, 4, 60.0)[2],
                               2 * exact, rtol=1e-14)


def test_theory_segments_match_the_integral_of_its_closed_form():
    case = case_from_dict({**WEDGE, "model": {"kind": "theory"}})
    th = SliceTheory.from_case(case)
    snap = th.snapshot(0.0)
    state = next(s for s, _, _ in run(case))
    lo, hi, N, T = wall_forces(case, state)
    c = math.cos(math.radians(case.theta_w))
    for a, b, n in zip(lo, hi, N):
        ref = quad(lambda z: case.wall_factor * float(snap.evaluate(np.array([z]))["sigma_x"][0]),
                   a, b, limit=200)[0] / c
        # 401 samples (h = 0.01) joined linearly: O(h^2) relative, measured <= 3.2e-5
        # (the last segment, which holds the P' interface at eta = 4.75 and sigma_n -> 0)
        assert n == pytest.approx(ref, rel=1e-4)
    np.testing.assert_allclose(T, case.tan_mu * N, rtol=1e-14)


def test_segment_mean_pressure_is_the_mean_of_sigma_n_over_the_segment():
    """N_bar over the segment's wall length: the plain mean of sigma_n over its height
    (the cos theta_w of the length cancels), against quad of the closed form."""
    case = case_from_dict({**WEDGE, "model": {"kind": "theory"}})
    snap = SliceTheory.from_case(case).snapshot(0.0)
    state = next(s for s, _, _ in run(case))
    lo, hi, p = segment_mean_pressure(case, state)
    for a, b, mean in zip(lo, hi, p):
        ref = quad(lambda z: case.wall_factor * float(snap.evaluate(np.array([z]))["sigma_x"][0]),
                   a, b, limit=200)[0] / (b - a)
        # the same sampling error as the segment forces above (<= 3.2e-5 measured)
        assert mean == pytest.approx(ref, rel=1e-4)


def _converged_2d(h):
    """A converged 2D state at u1_bar = 1 and its reactions (coarse mesh)."""
    case = case_from_dict({**WEDGE, "discharge": {"u1_bar_max": 1.0, "steps": 1},
                           "model": {"kind": "2d"}})
    fe = model_for(case, h=h)
    last = {}
    states = [s for s, _, _ in run(case, fe, checkpoint=lambda p: last.update(p=p))]
    p = last["p"]
    # the last increment evaluated again from its start gives its converged stresses
    # (from the committed state the return would be rate independent)
    trial = fe.evaluate(p.w, p.prev_state, 1.0).trial
    # internal - gravity, no wall law
    R = fe.fe.internal_force(trial["sigma"]) - fe.weight
    return case, fe, states[-1], R


def test_2d_segment_total_is_the_wall_reactions():
    """The recovered pressure is p_i = f_i / m_i on the wall nodes but the corner
    (whose reaction holds the outlet's too; p = 0 there), m_i the lumped P2 wall
    mass (Simpson's weights), and the segments integrate the P2 interpolant
    exactly, which is Simpson's rule: the total is the sum of those nodal normal
    reactions, an identity to round-off."""
    case, fe, state, R = _converged_2d(0.4)
    n = fe.dofs.wall_normals
    right = n[:, 0] > 0
    ix, iz = fe.dofs.wall_nodes[right, 0], fe.dofs.wall_nodes[right, 1]
    reactions = -(R[ix] * n[right, 0] + R[iz] * n[right, 1]).sum()
    _, _, N, T = wall_forces(case, state)
    assert N.sum() == pytest.approx(reactions, rel=1e-12)
    # fully mobilised friction: T = tan(mu) N on every segment
    np.testing.assert_allclose(T, case.tan_mu * N, rtol=1e-12)


def test_runs_write_wall_forces_and_their_totals(case_file, tmp_path):
    out = tmp_path / "o"
    r = cli("run", case_file(hopper={"wall_friction": 20.0},
                             discharge={"u1_bar_max": 1.0, "steps": 2, "record": [1.0]},
                             model={"elements": 40}), "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader((out / "wall_forces.csv").read_text().splitlines()))
    assert len(rows) == 2 * 10          # end of filling and u1_bar = 1, 10 segments each
    assert [int(x["segment"]) for x in rows[:10]] == list(range(1, 11))
    hist = list(csv.DictReader((out / "history.csv").read_text().splitlines()))
    last = [x for x in rows if x["u1_bar"] == "1.0"]
    assert float(hist[-1]["N_bar_wall"]) == pytest.approx(sum(float(x["N_bar"]) for x in last),
                                                          rel=1e-12)
