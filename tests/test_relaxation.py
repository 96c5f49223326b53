"""The relaxation at a fixed load (walks.relax_at_load), the driver's last resort in filling.

A spring k1 beside an elastic perfectly plastic spring (k2, yield Y), under a load L > Y:
the rate-independent answer is w = (L - Y)/k1 with the plastic spring at Y, its plastic
displacement p* = w - Y/k2 (closed form). The fake model's own Newton finds it only from
a committed state within ``reach`` of p* (as the 2D psi = 0 filling on fine meshes, where
Newton finds no increment from the virgin state); its Duvaut-Lions stages find theirs
from anywhere, but those below q = 1/4 fail (where the 2D walk stalled). One
Duvaut-Lions step of ratio q from a state short of p* by e leaves it short by
e r/(1 + r), r = q (1 + k2/k1) (backward Euler, from equilibrium of the two springs):
the closed form of how many steps the relaxation takes.
"""

import math

import numpy as np
import pytest

from fem_hopper.errors import SolverError
from fem_hopper.increments import Target, run_increments
from fem_hopper.state import State

K1, K2, Y, LOAD = 1.0, 4.0, 1.0, 2.0
# the smallest Duvaut-Lions ratio whose stage converges: the walk reaches q = 4^-1
STALL_Q = 0.25


def plastic_spring(w, p, q, y=Y):
    """(force, tangent, new p) of the plastic spring (yield force y) from its committed
    p: Duvaut-Lions of ratio q (0: rate independent), backward Euler, the 2D law's
    overstress form."""
    trial = K2 * (w - p)
    if abs(trial) <= y:
        return trial, K2, p
    force = (math.copysign(y, trial) + q * trial) / (1 + q)
    return force, q * K2 / (1 + q), w - force / K2


def p_star(load, y=Y):
    return max(0.0, (load - y) / K1 - y / K2)


class Springs:
    ndofs, weight, prescribed_dofs = 1, np.ones(1), np.zeros(0, dtype=int)
    walk_viscous_ratio = 0.0
    viscous_accept = 0.0

    def __init__(self, reach, q=0.0, self_similar=False):
        self.reach, self.q, self.self_similar_start = reach, q, self_similar

    def yield_force(self, load):
        return Y

    def evaluate(self, w, state, load):
        y = self.yield_force(load)
        force, kt, p = plastic_spring(w[0], state["p"], self.q, y)
        out_of_reach = (abs(state["p"] - p_star(load, y)) > self.reach if self.q == 0.0
                        else self.q < STALL_Q)
        if out_of_reach:
            return np.full(1, np.nan), 1.0, {"p": p}
        return np.array([K1 * w[0] + force - load]), K1 + kt, {"p": p}

    def correction(self, K, R, dwb):
        return -R / K

    def equations(self, R):
        return R

    def prescribed(self, u1):
        return np.zeros(0)

    def initial_state(self):
        return {"p": 0.0}

    def commit(self, trial, u1):
        return {"p": trial["p"]}

    def make_state(self, w, trial, inc):
        one = np.ones(1)
        return State(inc.step, "filling", inc.u1_bar, inc.load_factor, one, w.copy(), one,
                     one, one, np.array(["P"]), iterations=inc.iterations,
                     residual=inc.residual, plastic_strain=np.array([trial["p"]]))

    @property
    def viscous_paths(self):
        def path(s):
            if s == 0.0:
                return self
            # a stage of the same kind as the model (Escalating's stages escalate too)
            stage = type(self)(self.reach, 4.0 ** (-8 * (1 - s)))
            stage.walk_viscous_ratio = stage.q
            return stage
        return ((path, 1 / 8),)


def _run(model, filling=True):
    # no cut-backs: the one increment from the virgin state goes to the walk at once
    return [s for s, _, _ in run_increments(model, [Target(LOAD, 0.0, filling, True)],
                                            1e-12, 20, 0)]


def closed_form_steps(reach, q=STALL_Q, q_relax=None):
    """Relaxation steps: the first n >= 1 whose state is within reach of p* (the
    stage of ratio q from the virgin state leaves p* r/(1 + r) to go, each step of
    ratio q_relax (default q) times r/(1 + r) with its own r = q (1 + k2/k1))."""
    def shrink(ratio):
        r = ratio * (1 + K2 / K1)
        return r / (1 + r)
    e, n = p_star(LOAD) * shrink(q), 1
    while e > reach:
        e, n = e * shrink(q if q_relax is None else q_relax), n + 1
    return n


@pytest.mark.parametrize("self_similar", [False, True])
def test_a_filling_increment_out_of_newtons_reach_is_relaxed_to_the_closed_form(self_similar):
    # both ways into the last resort: after the cut-backs, and the first increment of
    # a self-similar model (no cut-backs)
    reach = 1e-3
    s = _run(Springs(reach, self_similar=self_similar))[-1]
    assert s.viscous_walk and s.walk_viscous_ratio == 0.0
    assert s.relaxation_steps == closed_form_steps(reach) == 12
    # the answer is the rate-independent closed form, to Newton's tolerance
    assert abs(s.w_bar[0] - (LOAD - Y) / K1) <= 1e-10
    assert abs(s.plastic_strain[0] - p_star(LOAD)) <= 1e-10


class Escalating(Springs):
    """Stages below q = 1 converge from the virgin state only (as on 30k triangles,
    where the first relaxation step at the walk's last q did not converge)."""

    def evaluate(self, w, state, load):
        if 0.0 < self.q < 1.0 and state["p"] != 0.0:
            return np.full(1, np.nan), 1.0, {"p": state["p"]}
        return super().evaluate(w, state, load)


def test_a_relaxation_step_that_fails_is_taken_more_viscous():
    # the walk's last stage is q = 1/4; its relaxation steps fail, q = 1 (the next
    # stage up) converges: the shortfall then shrinks by r/(1 + r), r = 1 + k2/k1
    reach = 1e-3
    s = _run(Escalating(reach))[-1]
    assert abs(s.w_bar[0] - (LOAD - Y) / K1) <= 1e-10 and s.walk_viscous_ratio == 0.0
    assert s.relaxation_steps == closed_form_steps(reach, STALL_Q, 1.0) == 35


def test_relaxation_is_for_filling_only():
    # the same increment as a discharge target: a discharge increment's viscosity is
    # the outlet's own, so its walk's stage is not relaxed, and the run stops saying
    # what it tried
    with pytest.raises(SolverError, match="cut-backs and a viscosity walk: ") as err:
        _run(Springs(1e-3), filling=False)
    assert "relax" not in str(err.value)


def test_a_relaxation_that_does_not_arrive_stops_and_says_so():
    # reach 1e-12 needs 46 steps of 5/9, more than RELAX_STEPS
    from fem_hopper.walks import RELAX_STEPS
    assert closed_form_steps(1e-12) > RELAX_STEPS
    with pytest.raises(SolverError, match="a viscosity walk and a relaxation at the load"):
        _run(Springs(1e-12))
    with pytest.raises(SolverError, match="a viscosity walk and a relaxation at the load"):
        _run(Springs(1e-12, self_similar=True))


@pytest.fixture(scope="module")
def hopper_30_30_40_5_0():
    """theta_w 30, full wall mu 30, phi 40, N 5, psi 0: its first filling increment
    has no answer Newton finds on 2016 triangles (start walk and viscosity walk fail;
    the viscosity walk reaches q = 0.0625), and a direct one on 528."""
    from fem_hopper.case import case_from_dict
    return case_from_dict({
        "hopper": {"theta_w": 30.0, "wall_friction": 30.0, "z1": 1.0, "z2": 5.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 40.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 1.0, "steps": 1},
        "model": {"kind": "2d", "wall_law": "full"}})


def test_the_2d_psi_0_filling_that_stopped_on_2016_triangles_is_relaxed(hopper_30_30_40_5_0):
    """The wedge's own first filling increment, through the driver: it is reached by a
    relaxation, rate independent at the end, its contact settles, the next filling
    increment is its rescaling, and its wall segment forces are within
    1 % of the total wall force of the direct answer on the default mesh (528
    triangles), which Newton finds there. 1 % is the issue's bar for an effect on the
    wall loads; measured 0.58 % (the outlet segment; the others within 0.20 %), where
    psi = 10 (direct on both meshes) moves 0.07 % between the two meshes."""
    from fem_hopper.run import model_for
    from fem_hopper.wall_forces import wall_forces
    case = hopper_30_30_40_5_0

    def filling(model):
        targets = [Target(0.2, 0.0, True, True), Target(0.4, 0.0, True, True)]
        return [s for s, _, _ in run_increments(model, targets, case.tolerance,
                                                case.max_iterations, case.max_cutbacks)]

    (fine, fine_next), (coarse, _) = filling(model_for(case, h=4 / 48)), \
        filling(model_for(case))
    assert fine.viscous_walk and fine.relaxation_steps >= 1 and fine.walk_viscous_ratio == 0.0
    assert fine.residual <= case.tolerance
    assert not coarse.viscous_walk
    n_fine, n_coarse = wall_forces(case, fine)[2], wall_forces(case, coarse)[2]
    assert np.abs(n_fine - n_coarse).max() <= 0.01 * n_coarse.sum()
    # its contact set settles (relaxed too): the wall does not pull (it read -1.7e-3
    # gamma z1 with the set unsettled), and so neither does its rescaling
    assert fine.contact_settled and np.nanmin(fine.sigma_n_bar) >= -1e-12
    # the next filling increment is the rescaling (walks.rescaled_increment): one
    # iteration, twice the wall forces (to the solver's tolerance, 1e-10 relative)
    assert fine_next.iterations == 1 and not fine_next.viscous_walk
    assert np.allclose(wall_forces(case, fine_next)[2], 2 * n_fine, rtol=1e-9, atol=0)


YS = 0.5   # the scaled springs' yield force per unit load


class ScaledSprings(Springs):
    """The springs with the yield force growing with the load (YS load): self-similar,
    as the cohesionless wedge with its load-scaled cohesion. Its committed state at f
    times the load is the plastic displacement times f."""

    def yield_force(self, load):
        return YS * load

    def rescaled_state(self, state, factor):
        return {"p": factor * state["p"]}


@pytest.mark.parametrize("self_similar", [True, False])
def test_after_a_relaxed_self_similar_first_increment_filling_is_its_rescaling(self_similar):
    # filling in two increments, to load 1 and 2. The first is relaxed; from it the
    # second is out of Newton's reach (its p* is twice as far). A self-similar model
    # takes the second as the first scaled by 2: one iteration, the closed form at load
    # 2 (w = 2 (1 - YS)/K1). A model that does not say it scales solves it again: more
    # cut-backs, the walk and a second relaxation.
    reach = 1e-3
    targets = [Target(1.0, 0.0, True, False), Target(2.0, 0.0, True, True)]
    states = [s for s, _, _ in run_increments(ScaledSprings(reach, self_similar=self_similar),
                                              targets, 1e-12, 20, 0)]
    first, end = states[0], states[-1]
    assert first.relaxation_steps >= 1 and abs(first.w_bar[0] - (1 - YS) / K1) <= 1e-10
    assert abs(end.w_bar[0] - 2 * (1 - YS) / K1) <= 1e-10
    if self_similar:
        assert len(states) == 2 and end.iterations == 1 and not end.viscous_walk
        assert end.w_bar[0] == pytest.approx(2 * first.w_bar[0], rel=1e-14)
    else:
        assert end.relaxation_steps >= 1
