"""The checks that run a 2D case again (fem_hopper.checks): what they compare, and
that their second runs are the problems they say, solved independently here."""

import numpy as np
import pytest
from conftest import small_wedge

from fem_hopper.case import with_overrides
from fem_hopper.checks import (
    force_change,
    half_viscosity_effect,
    increments_control,
    segment_normal_forces,
)
from fem_hopper.checks import regularisation as reg
from fem_hopper.run import run
from fem_hopper.wedge.model import WedgeFE


def test_the_envelope_change_sees_what_the_loads_reach_not_when():
    """Two runs whose segment forces move alike, one state apart: state by state
    they differ by the whole swing, their envelopes (each segment's largest force)
    not at all; a run whose swing is larger differs in its envelope by the excess."""
    swing = np.array([0.0, 0.2, 0.0, 0.2])
    base = {u: np.array([1.0, 2.0 + swing[u]]) for u in range(4)}
    late = {u: np.array([1.0, 2.0 + np.roll(swing, 1)[u]]) for u in range(4)}
    change = force_change(base, late)
    peak_total = 3.2
    assert change["segment_change_over_peak_wall_force"] == pytest.approx(0.2 / peak_total)
    assert change["envelope_change_over_peak_wall_force"] == 0.0
    larger = {u: np.array([1.0, 2.0 + 1.5 * swing[u]]) for u in range(4)}
    assert force_change(base, larger)["envelope_change_over_peak_wall_force"] == \
        pytest.approx(0.1 / peak_total)


def _forces(case, model):
    return {round(s.u1_bar, 9): segment_normal_forces(case, s) for s, _, _ in run(case, model)}


def test_the_second_runs_are_the_changed_case_on_the_first_runs_mesh():
    """A model on a mesh of its own (h = 0.4, not the case's default): each second run
    must be the same problem with the value changed, which a model built afresh on
    that mesh solves independently: the same numbers to round-off (the changes are
    ~1e-3 of the peak wall force here; 1e-9 relative leaves room for solver noise)."""
    case = small_wedge({"u1_bar_max": 4.0, "steps": 4})
    model = WedgeFE(case, h=0.4)
    assert model.mesh.t.shape[1] != WedgeFE(case).mesh.t.shape[1]
    first = _forces(case, model)

    def fresh(**changes):
        c = with_overrides(case, **changes)
        return force_change(first, _forces(c, WedgeFE(c, h=0.4)))

    keys = ("segment_change_over_peak_wall_force", "total_change_over_peak_wall_force",
            "envelope_change_over_peak_wall_force")
    eta = model.regularisation.viscosity
    finer = increments_control(case, model, first)
    expected = fresh(discharge_steps=8)
    assert finer["discharge_steps"] == 8
    for key in keys:
        assert finer[key] == pytest.approx(expected[key], rel=1e-9, abs=1e-12)
    effect = half_viscosity_effect(case, model, first, control=True, increments=finer)
    expected = fresh(viscosity_2d=0.5 * eta)
    assert effect["half_viscosity_2d"] == 0.5 * eta
    assert effect["states_compared"] == len(first) == expected["states_compared"]
    for key in keys:
        assert effect[key] == pytest.approx(expected[key], rel=1e-9, abs=1e-12)
    control = effect["control"]
    assert control["value"] == pytest.approx(1.01 * eta, rel=1e-15)
    expected = fresh(viscosity_2d=1.01 * eta)
    for key in keys:
        assert control[key] == pytest.approx(expected[key], rel=1e-9, abs=1e-12)
    # the verdict: the half change against the larger control, and the band
    half = effect["segment_change_over_peak_wall_force"]
    noise = max(control["segment_change_over_peak_wall_force"],
                finer["segment_change_over_peak_wall_force"])
    assert effect["branch_noise_over_peak_wall_force"] == noise
    assert effect["within_branch_noise"] == (half <= noise)
    assert effect["uncertainty_over_peak_wall_force"]["segment"] == max(half, noise)


def test_the_larger_control_decides_and_the_line_says_so(monkeypatch):
    """A 1 % control that moves nothing does not hide finer increments that move a
    segment by more than halving does: the half change is then within the run's
    noise, and the band the segment forces are known to is the finer run's."""
    change = {"segment_change_over_peak_wall_force": 0.02,
              "total_change_over_peak_wall_force": 0.001,
              "envelope_change_over_peak_wall_force": 0.005, "at_u1_bar": 3.0, "segment": 2,
              "states_compared": 5}
    small = dict(change, segment_change_over_peak_wall_force=2e-4)

    class Model:
        class regularisation:
            viscosity = 0.004

        case = small_wedge()

        def __init__(self, eta=0.004):
            self.eta = eta

    monkeypatch.setattr(reg, "_with", lambda model, **c: Model(c["viscosity_2d"]))
    monkeypatch.setattr(reg, "second_run", lambda m, forces, progress: (
        small if m.eta > 0.004 else change, ""))
    for finer, within in ((0.03, True), (0.005, False)):
        increments = dict(small, segment_change_over_peak_wall_force=finer)
        effect = half_viscosity_effect(Model.case, Model(), {}, control=True,
                                       increments=increments)
        assert effect["noise_ratio"] == pytest.approx(0.01)
        assert effect["within_branch_noise"] is within
        band = effect["uncertainty_over_peak_wall_force"]["segment"]
        assert band == max(0.02, finer)
        line = reg.effect_line(effect)
        assert f"the same in 2x the increments by {100 * finer:.3g} %" in line
        assert ("within this run's branch noise" in line) is within
        assert f"known to {100 * band:.3g} % of the peak wall force" in line


def test_a_mesh_says_its_element_size_against_the_default():
    """The generated mesh is the default density (1); a mesh made at half the default
    element size, and the default refined once (every triangle split in four), read
    about 0.5: the square root of the triangle count ratio on the same wedge."""
    from skfem import MeshTri

    from fem_hopper.wedge.mesh import element_size_ratio, load_mesh, wedge_mesh_for_case

    case = small_wedge()
    default = load_mesh(case)
    assert element_size_ratio(default, case) == pytest.approx(1.0)
    assert element_size_ratio(default.refined(), case) == pytest.approx(0.5)
    fine = wedge_mesh_for_case(case, h=(case.z2 - case.z1) / 48)
    mesh = MeshTri(fine.points[:, :2].T, fine.cells_dict["triangle"].T)
    # the rows and columns are whole numbers, so half the size is only about half
    assert element_size_ratio(mesh, case) == pytest.approx(0.5, rel=0.1)
