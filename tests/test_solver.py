"""The solver (fem_hopper.solver) on problems whose answers are known in closed form.

Newton's result says how a solve ended; the step controller lands on every target
and grows back after easy steps; the driver tries its recoveries in the model's
order and stops with a message that names them; the viscosity homotopy relaxes
at the load where its walk stalls, by the number of steps the closed form of a
two-spring model predicts. The 2D model's uses of them are in test_wedge_model.
"""

import math
from fractions import Fraction

import numpy as np
import pytest

from fem_hopper.errors import SolverError
from fem_hopper.model1d import SliceFE
from fem_hopper.solver import (
    Converged,
    Evaluation,
    Newton,
    PatientNewton,
    Position,
    Settings,
    Step,
    StepController,
    Target,
    ViscousHomotopy,
    run_increments,
)
from fem_hopper.solver.protocol import Model
from fem_hopper.solver.steps import GROW_ITERATIONS
from fem_hopper.state import State


class Cubic:
    """R(w) = w + w^3 - load: Newton converges quadratically from anywhere."""

    weight, prescribed_dofs, ndofs = np.ones(1), np.zeros(0, dtype=int), 1

    def prescribed(self, u1):
        return np.zeros(0)

    def evaluate(self, w, state, load):
        r = w + w ** 3 - load
        return Evaluation(r, 1 + 3 * w ** 2, {}, r)

    def correction(self, ev, dwb):
        return -ev.residual / ev.tangent


def test_newton_returns_a_result_with_its_residual_history():
    result = Newton(Cubic(), 1e-12, 20).solve(np.zeros(1), {}, 10.0, 0.0)
    assert result.converged and result.reason == "converged" and result.settled
    assert float(result.w[0] + result.w[0] ** 3) == pytest.approx(10.0, rel=1e-12)
    assert len(result.residuals) == result.iterations
    # quadratic once close: each residual at most about the square of the one before
    r = result.residuals
    assert r[-2] <= 10 * r[-3] ** 2


class Plateau(Cubic):
    """A residual stuck at 1e-3 of the load whatever the correction does (as Newton
    on a plateau of return-map region changes): Newton stalls."""

    def evaluate(self, w, state, load):
        r = np.full(1, 1e-3 * load)
        return Evaluation(r, 1.0, {}, r)

    def correction(self, ev, dwb):
        return np.ones(1)


def test_a_stalled_solve_stops_early_and_says_why():
    result = Newton(Plateau(), 1e-12, 25).solve(np.zeros(1), {}, 1.0, 0.0)
    assert not result.converged and result.reason.startswith("stalled")
    # six iterations that do not halve the best residual before them, from the
    # eighth on: the first chance is the eighth iteration
    assert result.iterations == 8


class LongPlateau(Cubic):
    """R stuck at the load while w < 11, each correction moving w by 1 (region changes
    that settle late), then the cubic in w - 11."""

    def evaluate(self, w, state, load):
        if w[0] < 11 - 1e-9:
            r = np.full(1, load)
            return Evaluation(r, None, {}, r)
        return super().evaluate(w - 11, state, load)

    def correction(self, ev, dwb):
        return np.ones(1) if ev.tangent is None else super().correction(ev, dwb)


def test_the_patient_newton_recovery_leaves_a_plateau_the_stall_stop_gives_up_on():
    """The stall stop gives up at the eighth iteration; without it the solve leaves the
    plateau at the twelfth and converges to the cubic's root (w - 11 = 2 at load 10)
    within the same iteration limit."""
    newton = Newton(LongPlateau(), 1e-12, 25)
    step = Step(np.zeros(1), {}, {}, 0.0, 0.0, 1.0, 0.0)
    assert newton.solve(np.zeros(1), {}, 1.0, 0.0).reason.startswith("stalled")
    result = PatientNewton().attempt(newton, step)
    assert result.converged and 12 < result.iterations <= 25
    assert float(result.w[0] - 11) + float(result.w[0] - 11) ** 3 == pytest.approx(1.0)
    assert PatientNewton.marks["patient_newton"]


def test_a_mechanism_is_told_from_a_failure():
    class Sliding(Cubic):
        """Equilibrium at once, and a correction that never settles."""

        def evaluate(self, w, state, load):
            r = np.full(1, 1e-13)
            return Evaluation(r, 1.0, {}, r)

        def correction(self, ev, dwb):
            return np.ones(1)

    result = Newton(Sliding(), 1e-12, 5).solve(np.zeros(1), {}, 1.0, 0.0)
    assert not result.converged and result.mechanism and "mechanism" in result.reason


def test_the_step_controller_lands_on_every_target_and_grows_back():
    c = StepController.for_cutbacks(10)
    done, ends = Fraction(0), []
    for event in ("fail", "fail", "ok", "ok", "ok", "ok", "ok"):
        if event == "fail":
            c = c.cut()
            continue
        end = Fraction(c.fraction(float(done)))
        ends.append(end)
        done = end % 1
        c = c.accepted(GROW_ITERATIONS)
    # a quarter step (after two cuts), again a quarter (no growth right after the
    # cut), then a half, then whole increments: the fractions are dyadic and add up
    # to exactly 1 at the target
    assert ends == [Fraction(1, 4), Fraction(1, 2), Fraction(1), Fraction(1), Fraction(1)]
    assert c.size == 1.0
    # a hard step (many iterations) does not grow the next one
    assert StepController(0.5 ** 10, 0.5).accepted(GROW_ITERATIONS + 1).size == 0.5


def test_at_a_new_target_a_cut_controller_tries_the_whole_increment_once():
    cut = StepController(0.5 ** 10, 0.5 ** 6)
    probe = cut.new_target()
    assert probe.size == 1.0
    # its failure goes back to the size reached, not down from the whole increment
    assert probe.cut().size == 0.5 ** 6 and probe.cut().reached is None
    # its success keeps the whole increment
    assert probe.accepted(GROW_ITERATIONS + 5).size == 1.0
    # a whole-increment controller has nothing to try
    assert StepController(0.5 ** 10).new_target() == StepController(0.5 ** 10)


class Hard:
    """w = 10 load^2, which Newton finds from a predictor within ``reach`` of it, and
    between loads 0.3 and 0.5 only from within ``hard``: the secant predictor of a
    step dl misses by 10 dl^2, so only short steps pass there."""

    ndofs, weight, prescribed_dofs = 1, np.ones(1), np.zeros(0, dtype=int)
    start = None

    def __init__(self, hard=2e-2, reach=2.0, recoveries=()):
        self.hard, self.reach, self.recoveries = hard, reach, recoveries

    def prescribed(self, u1):
        return np.zeros(0)

    def evaluate(self, w, state, load):
        r = w - 10.0 * load * load
        reach = self.hard if 0.3 < load <= 0.5 else self.reach
        bad = abs(r[0]) > reach
        return Evaluation(np.full(1, np.nan) if bad else r, 1.0, {}, r)

    def correction(self, ev, dwb):
        return -ev.residual / ev.tangent

    def initial_state(self):
        return {}

    def commit(self, trial, u1):
        return {}

    def make_state(self, w, trial, inc):
        one = np.ones(1)
        return State(inc.step, "filling", inc.u1_bar, inc.load_factor, one, w.copy(), one,
                     one, one, np.array(["elastic"]), iterations=inc.iterations,
                     residual=inc.residual)


TARGETS = [Target(k / 10, 0.0, True, k == 10) for k in range(1, 11)]


def test_the_driver_lands_on_every_target_and_returns_to_whole_steps():
    out = list(run_increments(Hard(), TARGETS, Settings(1e-10, 10, 10)))
    assert all(isinstance(c, Converged) for c in out)
    loads = [c.state.load_factor for c in out]
    assert [t.load for t in TARGETS] == [x for x in loads if x in {t.load for t in TARGETS}]
    for c in out:
        assert c.state.w_bar[0] == pytest.approx(10 * c.state.load_factor ** 2, abs=1e-9)
    cut = [c for c in out if c.cutbacks]
    assert cut and all(0.3 < c.state.load_factor <= 0.5 for c in cut)
    # past the hard loads the step is whole again at once: the first target after
    # them is tried whole (StepController.new_target), one step per target from 0.6 on
    assert [x for x in loads if x > 0.5 + 1e-12] == pytest.approx([0.6, 0.7, 0.8, 0.9, 1.0])
    assert out[-1].recorded and not any(c.recorded for c in out[:-1])


class Always:
    """A recovery that reaches any step (the answer w = 10 load^2, exact)."""

    name, marks = "an oracle", {"viscous_walk": True}

    def attempt(self, newton, step):
        w = np.array([10.0 * step.load ** 2])
        return step.solve(newton, predictor=w)


def test_after_the_cut_backs_the_recoveries_are_tried_in_order_and_named():
    never = Hard(hard=1e-9)
    with pytest.raises(SolverError, match=r"failed after 2 cut-backs: ") as err:
        list(run_increments(never, TARGETS, Settings(1e-10, 5, 2)))
    assert "load 0.3" in str(err.value) and err.value.filling
    rescued = list(run_increments(Hard(hard=1e-9, recoveries=(Always(),)), TARGETS,
                                  Settings(1e-10, 5, 2)))
    hard = [c.state for c in rescued if 0.3 < c.state.load_factor <= 0.5]
    assert hard and all(s.viscous_walk for s in hard)        # the recovery's marks
    assert not any(s.viscous_walk for s in (c.state for c in rescued) if s.load_factor <= 0.3)

    class Useless(Always):
        name, marks = "nothing", {}

        def attempt(self, newton, step):
            return step.solve(newton, predictor=np.array([1e9]))

    with pytest.raises(SolverError, match="failed after 2 cut-backs and nothing: "):
        list(run_increments(Hard(hard=1e-9, recoveries=(Useless(),)), TARGETS,
                            Settings(1e-10, 5, 2)))


def test_a_checkpoint_of_another_layout_is_refused():
    model = Hard()
    position = Position.initial(model, Settings(1e-10, 5, 2))
    from dataclasses import replace
    with pytest.raises(ValueError, match="checkpoint format"):
        next(run_increments(model, TARGETS, Settings(1e-10, 5, 2),
                            resume=replace(position, format=0)))


def test_both_models_answer_the_solvers_protocol():
    from conftest import small_wedge

    from fem_hopper.case import case_from_dict
    from fem_hopper.wedge.model import WedgeFE
    one_d = SliceFE(case_from_dict({
        "hopper": {"theta_w": 30.0, "wall_friction": 30.0, "z1": 1.0, "z2": 5.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": 0.0, "c": 0.0,
                     "gamma": 1.0}}))
    for model in (one_d, WedgeFE(small_wedge(), h=0.5)):
        assert isinstance(model, Model)
    assert one_d.start is None and one_d.recoveries == ()


# -- the viscosity homotopy and its relaxation at the load ---------------------
# A spring k1 beside an elastic perfectly plastic spring (k2, yield Y) under a load
# L > Y: the rate-independent answer is w = (L - Y)/k1 with the plastic spring at
# Y, its plastic displacement p* = w - Y/k2. The model's own Newton finds it only
# from a committed state within ``reach`` of p* (as the 2D psi = 0 filling on fine
# meshes); its Duvaut-Lions stages find theirs from anywhere, but those below
# q = 1/4 fail. One Duvaut-Lions step of ratio q from a state short of p* by e
# leaves it short by e r/(1 + r), r = q (1 + k2/k1) (backward Euler, from the
# equilibrium of the two springs): the closed form of the relaxation's steps.
K1, K2, Y, LOAD = 1.0, 4.0, 1.0, 2.0
STALL_Q = 0.25


def plastic_spring(w, p, q):
    """(force, tangent, new p) of the plastic spring from its committed p:
    Duvaut-Lions of ratio q (0: rate independent), backward Euler."""
    trial = K2 * (w - p)
    if abs(trial) <= Y:
        return trial, K2, p
    force = (math.copysign(Y, trial) + q * trial) / (1 + q)
    return force, q * K2 / (1 + q), w - force / K2


P_STAR = (LOAD - Y) / K1 - Y / K2


class Springs:
    ndofs, weight, prescribed_dofs = 1, np.ones(1), np.zeros(0, dtype=int)
    start, recoveries = None, ()

    def __init__(self, reach, q=0.0):
        self.reach, self.q = reach, q

    def regularised(self, q):
        return self if q == 0 else Springs(self.reach, q)

    def evaluate(self, w, state, load):
        force, kt, p = plastic_spring(w[0], state["p"], self.q)
        out = (abs(state["p"] - P_STAR) > self.reach if self.q == 0.0 else self.q < STALL_Q)
        r = np.full(1, np.nan) if out else np.array([K1 * w[0] + force - load])
        return Evaluation(r, K1 + kt, {"p": p}, r)

    def correction(self, ev, dwb):
        return -ev.residual / ev.tangent

    def prescribed(self, u1):
        return np.zeros(0)

    def commit(self, trial, u1):
        return {"p": trial["p"]}


def closed_form_steps(reach):
    """The first n >= 1 relaxation steps whose state is within reach of p*: the stage
    of ratio 1/4 from the virgin state leaves p* r/(1 + r) to go, each step at 1/4
    again times r/(1 + r), r = 1/4 (1 + k2/k1)."""
    r = STALL_Q * (1 + K2 / K1)
    e, n = P_STAR * r / (1 + r), 1
    while e > reach:
        e, n = e * r / (1 + r), n + 1
    return n


@pytest.mark.parametrize("reach", [0.05, 1e-3])
def test_where_the_walk_stalls_the_step_is_relaxed_at_its_load_to_the_closed_form(reach):
    model = Springs(reach)
    homotopy = ViscousHomotopy(model.regularised, model.commit)
    step = Step(np.zeros(1), {"p": 0.0}, {"p": 0.0}, 0.0, 0.0, LOAD, 0.0)
    newton = Newton(model, 1e-12, 20)
    assert not step.solve(newton).converged
    result = homotopy.attempt(newton, step)
    assert result.converged
    assert result.notes["relaxation_steps"] == closed_form_steps(reach)
    # the model's own rate-independent answer
    assert result.w[0] == pytest.approx((LOAD - Y) / K1, rel=1e-10)
    assert result.trial["p"] == pytest.approx(P_STAR, rel=1e-10)


def test_a_step_that_moves_the_outlet_is_not_relaxed():
    model = Springs(1e-3)
    homotopy = ViscousHomotopy(model.regularised, model.commit)
    step = Step(np.zeros(1), {"p": 0.0}, {"p": 0.0}, 0.0, 0.0, LOAD, 0.5)
    result = homotopy.attempt(Newton(model, 1e-12, 20), step)
    assert not result.converged and "relaxation_steps" not in result.notes
