"""The branch-noise study (verification/branch_noise.py) and what the docs say of it.

The study's reading rests on one property of its measure: a smooth rate effect,
whose size a small change of the viscosity scales, reads a noise ratio of about
0.02 (a 1 % change against a 50 % one); a test checks that on a synthetic smooth
effect, and that a jump between two branches reads about 1. The shipped CSV is
then the one the docs' table is printed from, so neither can drift.
"""

import sys

import numpy as np
import pytest
from conftest import ROOT

from fem_hopper.regularisation import force_change
from fem_hopper.wedge import regularised

sys.path.insert(0, str(ROOT / "verification"))
import branch_noise
import grid_2d

CSV = ROOT / "verification" / "branch_noise.csv"


def _loads(eta, branch=None):
    """Segment forces of 10 segments over 20 states, with a smooth rate effect
    (linear and quadratic in eta) and, given ``branch``, a jump of one segment's
    force that depends only on which side of 0.004 eta is."""
    u1 = np.arange(1.0, 21.0)
    base = np.outer(np.sqrt(u1), np.linspace(1.0, 0.2, 10))
    out = {}
    for k, f in zip(u1, base):
        f = f * (1 + 3.0 * eta + 40.0 * eta ** 2)
        if branch is not None and eta < 0.004 and k > 10:
            f = f.copy()
            f[4] += branch
        out[k] = f
    return out


def _ratio(branch=None):
    eta = 0.004
    base = _loads(eta, branch)
    c = {f: force_change(base, _loads(f * eta, branch))["segment_change_over_peak_wall_force"]
         for f in (0.5, 0.99, 1.01)}
    return branch_noise.noise_ratio(c[0.5], c[0.99], c[1.01])


def test_a_smooth_rate_effect_reads_two_hundredths_and_a_branch_jump_reads_one():
    # a 1 % change of a smooth effect is 2 % of a 50 % change to first order; the
    # quadratic term here moves it by 2.5 % (0.0205), so the bar is 5 %
    assert _ratio() == pytest.approx(0.02, rel=0.05)
    # a jump taken by any run below 0.004, whether 1 % or 50 % below; the smooth
    # effect rides along in both changes (here 3 % of the jump), so the bar is 10 %
    assert _ratio(branch=0.5) == pytest.approx(1.0, rel=0.1)


def _rows():
    return branch_noise.read_rows(CSV)


def test_the_study_covers_the_grid_and_the_docs_table_is_the_shipped_csv():
    rows = _rows()
    assert len([r for r in rows if r["mesh"] == "h"]) == len(grid_2d.material_rows())
    assert all(r["completed"] == "True" and r["noise_ratio"] for r in rows)
    models = (ROOT / "docs" / "models.md").read_text()
    assert branch_noise.table(rows) in models


def test_the_half_viscosity_changes_it_reproduces_are_the_grid_csvs():
    """The study's base and half runs are the grid's own (same settings, deterministic
    path): their changes agree with grid_2d.csv's to its printed digits."""
    grid = {tuple(r[k] for k in ("mesh", "theta_w", "mu", "wall_law", "phi", "N", "psi")):
            r["half_segment_over_peak_wall_force"]
            for r in grid_2d.read_rows(ROOT / "verification" / "grid_2d.csv")}
    for r in _rows():
        key = tuple(r[k] for k in ("mesh", "theta_w", "mu", "wall_law", "phi", "N", "psi"))
        assert float(r["half_segment"]) == pytest.approx(float(grid[key]), rel=2e-3), key


def _default_mesh():
    return [r for r in _rows() if r["mesh"] == "h"]


def test_what_the_readme_and_docs_say_of_it_is_what_it_measured():
    rows = _default_mesh()

    def f(r, k):
        return float(r[k])

    fail = [r for r in rows if f(r, "half_segment") >= 0.01]
    controls = [max(f(r, "minus1_segment"), f(r, "plus1_segment"), f(r, "steps2_segment"))
                for r in fail]
    one_percent = max(max(f(r, "minus1_segment"), f(r, "plus1_segment")) for r in rows)
    steps = [f(r, "steps2_segment") for r in rows]
    n15 = sorted(f(r, "noise_ratio") for r in rows if r["N"] == "15")
    smooth = [x for x in n15 if 0.01 <= x <= 0.03]
    readme = (ROOT / "README.md").read_text()
    models = (ROOT / "docs" / "models.md").read_text()
    said = (f"on {sum(c >= 0.01 for c in controls)} of the {len(fail)} default-mesh rows "
            "above the bar")
    assert said in " ".join(readme.split())
    assert f"(up to {100 * max(controls):.2f} %)" in " ".join(readme.split())
    assert max(controls) == one_percent      # the largest is a 1 % run's
    assert (f"twice the increments alone does so on {sum(s >= 0.01 for s in steps)} of the "
            f"{len(rows)} rows") in " ".join(readme.split())
    flat = " ".join(models.split())
    assert f"up to {100 * max(steps):.2f} %" in flat
    assert (f"{len(smooth)} of the {len(n15)} N = 15 rows read {min(smooth):.3f} - "
            f"{max(smooth):.3f}") in flat
    half2 = [r for r in _rows() if r["mesh"] == "h/2"]
    fail2 = [max(f(r, "minus1_segment"), f(r, "plus1_segment"), f(r, "steps2_segment"))
             for r in half2 if f(r, "half_segment") >= 0.01]
    assert all(c >= 0.01 for c in fail2)
    tri = sorted(int(r["triangles"]) for r in half2)
    assert (f"On the {len(half2)} h/2 rows ({tri[0]}-{tri[-1]} triangles) all {len(fail2)} "
            f"above the bar have a control above it too ({100 * min(fail2):.2f} - "
            f"{100 * max(fail2):.2f} %)") in flat


def test_summary_json_quotes_the_study():
    rows = _default_mesh()

    def f(r, k):
        return float(r[k])

    fail = [r for r in rows if f(r, "half_segment") >= 0.01]
    noisy = sum(max(f(r, "minus1_segment"), f(r, "plus1_segment"), f(r, "steps2_segment"))
                >= 0.01 for r in fail)
    assert regularised.MEASURED_NOISE_ROWS == (noisy, len(fail))
    assert regularised.MEASURED_ONE_PERCENT_EFFECT == pytest.approx(
        max(max(f(r, "minus1_segment"), f(r, "plus1_segment")) for r in rows), rel=1e-3)
    assert regularised.MEASURED_TWICE_INCREMENTS_EFFECT == pytest.approx(
        max(f(r, "steps2_segment") for r in rows), rel=1e-3)


def test_the_second_control_is_the_stronger_probe_as_the_docs_say():
    """--check-regularisation's twice-the-increments control exists because, over the
    study's rows above the bar, it reaches the bar more often than the 1 % control
    (regularisation.STEPS_FACTOR's comment and docs/models.md say how often)."""
    def f(r, k):
        return float(r[k])

    fail = [r for r in _rows() if f(r, "half_segment") >= 0.01]
    plus = sum(f(r, "plus1_segment") >= 0.01 for r in fail)
    steps = sum(f(r, "steps2_segment") >= 0.01 for r in fail)
    assert steps > plus
    flat = " ".join((ROOT / "docs" / "models.md").read_text().split())
    assert (f"Of the {len(fail)} rows of the table above whose half change reaches the bar, "
            f"the 1 % more control reaches it on {plus}, twice the increments on {steps}.") in flat
