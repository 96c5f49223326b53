"""The saw-tooth measurement (verification/sawtooth.py) and what docs/models.md says of it.

The measure itself is checked against the radial stress field it divides by: a
wall pressure equal to the field's gamma z S_n / cos(theta_w) reads a ratio of 1
everywhere and no roughness, and a known ripple reads its own amplitude. The
shipped CSV is then the one the docs' table and sentences are read from, so they
cannot drift from the measurement.
"""

import math
import sys
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import ROOT

from fem_hopper.theory.radial import radial_field

sys.path.insert(0, str(ROOT / "verification"))
import grid_2d
import sawtooth

CSV = ROOT / "verification" / "sawtooth.csv"


def _state(z, sigma_n):
    return SimpleNamespace(z_bar=z, sigma_n_bar=sigma_n)


def test_the_radial_field_itself_reads_one_and_a_ripple_reads_its_amplitude():
    tw, mu, phi = 15.0, 30.0, 40.0
    ref = radial_field(tw, mu, phi).sigma_n_over_gamma_z / math.cos(math.radians(tw))
    z = np.linspace(0.0, 5.0, 201)            # wall points, some outside the window
    zw, r = sawtooth.radial_ratio(_state(z, ref * z), ref)
    assert zw.min() > sawtooth.WINDOW[0] and zw.max() < sawtooth.WINDOW[1]
    out = sawtooth.spread([r], [ref * zw])
    # a linear profile: ratio 1 and no second difference, to round-off
    assert out["ratio_min"] == pytest.approx(1.0, abs=1e-12)
    assert out["ratio_max"] == pytest.approx(1.0, abs=1e-12)
    assert out["roughness"] < 1e-12
    # a +-20 % saw-tooth on alternate points: ratio 0.8 - 1.2, median 1
    ripple = 1.0 + 0.2 * (-1.0) ** np.arange(zw.size)
    out = sawtooth.spread([ripple], [ref * zw * ripple])
    assert (out["ratio_min"], out["ratio_max"]) == pytest.approx((0.8, 1.2), abs=1e-12)
    assert out["ratio_median"] == pytest.approx(1.0, abs=0.2)
    assert out["roughness"] > 0.5      # second differences of 0.8 ref z against max 1.2 ref z


def _rows():
    return sawtooth.read_rows(CSV)


def test_the_docs_table_is_the_shipped_csv():
    models = (ROOT / "docs" / "models.md").read_text()
    # indented as a list item's table
    assert "\n".join("  " + line for line in sawtooth.table(_rows()).splitlines()) in models


def test_the_sweep_is_whole_and_every_row_completes():
    rows = _rows()
    assert len(rows) == len(sawtooth.CASES) * len(sawtooth.MESHES) * len(sawtooth.VISCOSITIES)
    stopped = {(r["theta_w"], r["mu"], r["phi"], r["N"], r["psi"], r["mesh"])
               for r in rows if r["completed"] != "True"}
    # 30/30/40/5/0 on h/2 and h/4 stopped in their first increment until the relaxation
    # at the load; run again (session 12), every row completes
    assert stopped == set()
    models = (ROOT / "docs" / "models.md").read_text()
    assert "30/30/40/5/0 stopped in its first filling increment on h/2 and h/4" in models


def _get(rows, case, mesh, eta):
    (r,) = [r for r in rows if tuple(float(r[k]) for k in ("theta_w", "mu", "phi", "N", "psi"))
            == case and r["mesh"] == mesh and float(r["viscosity_2d"]) == eta]
    return r


def test_what_the_docs_say_of_the_sweep_is_what_it_measured():
    rows = _rows()
    psi0, psi10 = (15.0, 30.0, 40.0, 5.0, 0.0), (15.0, 30.0, 40.0, 5.0, 10.0)
    rough = {eta: [float(_get(rows, psi0, m, eta)["roughness"]) for m in sawtooth.MESHES]
             for eta in (0.004, 0.5)}
    # the default's band pattern gets rougher with refinement; 0.5 gets smoother
    assert rough[0.004] == sorted(rough[0.004])
    assert rough[0.5] == sorted(rough[0.5], reverse=True)
    change = [float(_get(rows, psi0, m, 0.5)["change_to_finer"]) for m in ("h", "h/2")]
    assert change[1] < 0.05 < change[0]          # 0.129 then 0.025 of the radial value
    assert float(_get(rows, psi0, "h/2", 0.004)["change_to_finer"]) > 0.5
    assert float(_get(rows, psi10, "h/2", 0.2)["change_to_finer"]) < 0.05
    # the price: halving 0.5 moves the total wall force more than halving 0.004
    for r5 in (r for r in rows if float(r["viscosity_2d"]) == 0.5
               and r["half_total_over_peak_wall_force"]):
        case = tuple(float(r5[k]) for k in ("theta_w", "mu", "phi", "N", "psi"))
        r0 = _get(rows, case, r5["mesh"], 0.004)
        assert float(r5["half_total_over_peak_wall_force"]) > 0.019      # docs: 1.96 - 2.91 %
        assert float(r0["half_total_over_peak_wall_force"]) < 0.0031     # docs: at most 0.30 %


def test_the_fine_pair_and_the_recipe_grid_are_what_the_docs_say():
    models = (ROOT / "docs" / "models.md").read_text()
    fine = sawtooth.read_rows(ROOT / "verification" / "sawtooth_fine.csv")
    assert "\n".join("  " + line for line in sawtooth.table(fine).splitlines()) in models
    psi10 = (15.0, 30.0, 40.0, 5.0, 10.0)
    assert [round(float(_get(fine, psi10, "h/4", eta)["change_to_finer"]), 3)
            for eta in (0.2, 0.5)] == [0.019, 0.002]
    # psi = 0 on h/8: complete since the relaxation at the load (session 13's re-run),
    # and only 0.5 converges pointwise (docs: 0.185 at 0.2, 0.005 at 0.5)
    psi0 = (15.0, 30.0, 40.0, 5.0, 0.0)
    assert all(r["completed"] == "True" for r in fine)
    assert [round(float(_get(fine, psi0, "h/4", eta)["change_to_finer"]), 3)
            for eta in (0.2, 0.5)] == [0.185, 0.005]
    # the recipe, viscosity_2d = 0.5, on the 48 default-mesh grid rows
    recipe = grid_2d.read_rows(ROOT / "verification" / "grid_2d_viscosity_0.5.csv")
    default = [r for r in grid_2d.read_rows(ROOT / "verification" / "grid_2d.csv")
               if r["mesh"] == "h"]
    assert len(recipe) == len(default) == 48
    assert all(r["completed"] == "True" and float(r["u1_bar_reached"]) == 60.0 for r in recipe)
    cuts = [sum(int(r["cutbacks"]) for r in rows) for rows in (recipe, default)]
    assert cuts == [13, 187]
    readme = (ROOT / "README.md").read_text()
    assert "13 cut-backs in all against 187 at the default" in readme.replace("\n", " ")
