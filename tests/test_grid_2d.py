"""The 2D robustness grid (verification/grid_2d.py): defaults that run to the end.

Two things are checked. The shipped grid CSV (every row run with no [solver]
keys, filling and discharge to u1_bar = 60) must have every row completed, and
the README's table and the model's quoted half-viscosity effect must be the ones
computed from it, so neither can drift from the measurement. And a
representative subset is run here, on the default mesh, with default settings:
psi = 0 (the rows that stalled rate independently between u1_bar 7 and 26), a
full and a regularised wall, to a shorter u1_bar_max than the grid's 60 to keep
the suite fast (the stalls came from u1_bar 7 on).
"""

import sys

import numpy as np
import pytest
from conftest import ROOT

from fem_hopper.case import case_from_dict
from fem_hopper.run import model_for, run
from fem_hopper.wedge import regularised as wedge

sys.path.insert(0, str(ROOT / "verification"))
import grid_2d

GRID_CSV = ROOT / "verification" / "grid_2d.csv"


def test_every_shipped_row_that_filled_discharged_to_the_end():
    """Discharge with default settings runs to u1_bar = 60 wherever filling finished;
    the rows that stopped, stopped in filling, and the README lists each of them."""
    rows = grid_2d.read_rows(GRID_CSV)
    assert len(rows) == 48 + 3 * 8, "48 default-mesh rows and 8 on each of h/2, h/4, gmsh"
    # the half-viscosity runs on the default and h/2 meshes (the fine ones skip them)
    assert all(r["half_segment_over_peak_wall_force"] for r in rows
               if r["mesh"] in ("h", "h/2") and r["completed"] == "True")
    assert max(int(r["triangles"]) for r in rows) >= 6000      # "up to about 8k"
    assert all(r["mesh"] != "h" or r["completed"] == "True" for r in rows)
    readme = (ROOT / "README.md").read_text()
    for r in rows:
        if r["completed"] == "True":
            assert float(r["u1_bar_reached"]) == 60.0
        else:
            assert float(r["u1_bar_reached"]) == 0.0 and "towards u1_bar 0 " in r["stopped"] \
                or "first increment" in r["stopped"]
            label = (f"`{r['mesh']} {float(r['theta_w']):g}/{float(r['mu']):g}/"
                     f"{float(r['phi']):g}/{r['N']}/{float(r['psi']):g}`")
            assert label in readme, f"{label} failed and the README does not say so"


def test_the_readme_table_and_the_quoted_effect_are_the_grid_csv():
    rows = grid_2d.read_rows(GRID_CSV)
    readme = (ROOT / "README.md").read_text()
    assert grid_2d.summary_table(rows) in readme
    half = [float(r["half_segment_over_peak_wall_force"]) for r in rows
            if r["half_segment_over_peak_wall_force"]]
    assert wedge.MEASURED_HALF_VISCOSITY_EFFECT == pytest.approx(max(half), rel=1e-3)
    assert wedge.MEASURED_ROWS_WITHIN_CRITERION == (sum(h < 0.01 for h in half), len(half))
    envelope = [float(r["half_envelope_over_peak_wall_force"]) for r in rows
                if r["half_envelope_over_peak_wall_force"]]
    assert wedge.MEASURED_HALF_ENVELOPE_EFFECT == pytest.approx(max(envelope), rel=1e-3)
    assert wedge.MEASURED_ENVELOPE_ROWS_WITHIN_CRITERION == (
        sum(e < 0.01 for e in envelope), len(envelope))


@pytest.mark.parametrize("row", [
    {"theta_w": 15.0, "wall": grid_2d.WALLS[0], "phi": 30.0, "N": 5, "psi": 0.0},
    {"theta_w": 15.0, "wall": grid_2d.WALLS[2], "phi": 40.0, "N": 5, "psi": 0.0},
], ids=["mu10-full", "mu=phi-regularised"])
def test_default_settings_run_past_the_old_stalls(row):
    d = grid_2d.case_dict(row)
    d["discharge"] = {"u1_bar_max": 20.0, "steps": 20, "record": [20.0]}
    case = case_from_dict(d)
    assert "solver" not in d
    states = [s for s, _, _ in run(case, model_for(case))]
    assert states[-1].u1_bar == 20.0
    # the wall never pulls by more than a trace (the regularising cohesion, 1e-3)
    assert min(np.nanmin(s.sigma_n_bar) for s in states) >= -1e-2


def test_the_envelope_change_sees_what_the_loads_reach_not_when():
    """Two runs whose segment forces move alike, one state apart: state by state
    they differ by the whole swing, their envelopes (each segment's largest force)
    not at all; a run whose swing is larger differs in its envelope by the excess."""
    from fem_hopper.regularisation import force_change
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
