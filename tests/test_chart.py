"""fem-hopper chart: the theory over a grid, invalid points kept, parallel = serial."""

import csv

import pytest
from conftest import cli

from fem_hopper.studies.chart import run_chart

SWEEP = """[sweep]
theta_w = [15.0, 30.0]
wall_friction = [30.0]
phi = [15.0, 30.0]
N = [15.0]
"""


def test_chart_writes_rows_maps_and_marks_invalid_points(tmp_path):
    sweep = tmp_path / "s.toml"
    sweep.write_text(SWEEP)
    out = tmp_path / "chart"
    r = cli("chart", sweep, "--out", out, "--workers", "2", "--quiet")
    assert r.returncode == 0, r.stderr
    with open(out / "chart.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4
    # phi = 15 deg: k = 1.70 < (1 - nu)/nu = 2, the theory refuses it: kept, with why
    bad = [x for x in rows if x["phi"] == "15.0"]
    assert all(x["valid"] == "False" and "(1 - nu)/nu" in x["reason"] for x in bad)
    seed = next(x for x in rows if x["theta_w"] == "15.0" and x["phi"] == "30.0")
    # docs/theory.md, Reference values, for the seed case: local 2.81, global 4.3326/4.0561
    assert float(seed["overpressure_local"]) == pytest.approx(2.81, abs=0.01)
    assert float(seed["overpressure_global"]) == pytest.approx(4.3326 / 4.0561, rel=1e-4)
    assert float(seed["u1_bar_switch"]) == pytest.approx(0.680155, rel=1e-6)
    for m in ("overpressure_local", "overpressure_global", "peak_over_filling",
              "peak_over_en_discharge", "u1_bar_switch"):
        assert (out / f"{m}.png").stat().st_size > 1000


def test_parallel_rows_equal_serial_rows():
    grid = {"theta_w": [20.0], "wall_friction": [20.0, 25.0], "phi": [35.0], "N": [5.0]}
    assert run_chart(grid, 1 / 3, workers=2) == run_chart(grid, 1 / 3, workers=1)


@pytest.mark.parametrize("text,message", [
    ("[sweep]\ntheta_w = []\nwall_friction = [1.0]\nphi = [30.0]\nN = [5.0]\n",
     "[sweep] theta_w = [] is not a non-empty list of numbers"),
    ("[sweep]\ntheta_w = [95.0]\nwall_friction = [1.0]\nphi = [30.0]\nN = [5.0]\n",
     "[sweep] theta_w value 95.0 is outside (0, 90)"),
    ("[sweep]\ntheta = [1.0]\n", "[sweep] unknown key 'theta'"),
])
def test_bad_sweep_is_one_line_exit_2(tmp_path, text, message):
    sweep = tmp_path / "s.toml"
    sweep.write_text(text)
    r = cli("chart", sweep, "--out", tmp_path / "c")
    assert r.returncode == 2 and message in r.stderr
    assert r.stderr.count("\n") == 1 and not (tmp_path / "c").exists()


def test_a_dask_cluster_gives_the_same_rows():
    """An in-process local cluster stands in for a remote one (same Client API)."""
    distributed = pytest.importorskip("dask.distributed")
    grid = {"theta_w": [20.0], "wall_friction": [20.0, 25.0], "phi": [35.0], "N": [5.0]}
    with distributed.LocalCluster(processes=False, n_workers=1, threads_per_worker=2,
                                  dashboard_address=None) as cluster:
        rows = run_chart(grid, 1 / 3, scheduler=cluster.scheduler_address)
    assert rows == run_chart(grid, 1 / 3, workers=1)


def test_1d_fe_chart_rows_match_the_theory_rows():
    """The FE chart (model = "1d", 400 P2 elements) against the theory chart at the
    same points. Bars: the local factor is read at the outlet at the switch, by
    extrapolation from the two lowest quadrature points and the last two stage-1
    increments (measured 4e-6 to 2e-5; bar 2e-4; read at the first quadrature
    point it was 0.6-1.1 % low);
    the global factor and the peak ratios take the max over quadrature points and
    increments (measured 2-5e-4; bar 1e-3); the switch comes from the outlet-gap
    estimator of check 3 (measured 4e-5 to 5e-4; bar 2e-3)."""
    grid = {"theta_w": [15.0, 35.0], "wall_friction": [30.0, 15.0], "phi": [30.0],
            "N": [15.0]}
    grid_fe = dict(grid, theta_w=[15.0], wall_friction=[30.0])
    theory = {(r["theta_w"], r["wall_friction"]): r for r in run_chart(grid, 1 / 3)}
    rows = run_chart(grid_fe, 1 / 3, workers=1, model="1d")
    rows += run_chart({"theta_w": [35.0], "wall_friction": [15.0], "phi": [40.0],
                       "N": [5.0]}, 1 / 3, model="1d")
    theory[(35.0, 15.0)] = run_chart({"theta_w": [35.0], "wall_friction": [15.0],
                                      "phi": [40.0], "N": [5.0]}, 1 / 3)[0]
    for fe in rows:
        th = theory[(fe["theta_w"], fe["wall_friction"])]
        assert fe["valid"] and th["valid"], (fe["reason"], th["reason"])
        assert fe["overpressure_local"] == pytest.approx(th["overpressure_local"], rel=2e-4)
        for m in ("overpressure_global", "peak_over_filling", "peak_over_en_discharge"):
            assert fe[m] == pytest.approx(th[m], rel=1e-3), m
        assert fe["u1_bar_switch"] == pytest.approx(th["u1_bar_switch"], rel=2e-3)


def test_1d_fe_chart_covers_points_the_theory_refuses(tmp_path):
    """phi = 15 deg with nu = 1/3: nu (1 + k) < 1, the theory refuses the point (the
    outlet is active after filling); the FE runs it and the CLI marks the model."""
    sweep = tmp_path / "s.toml"
    sweep.write_text('[sweep]\ntheta_w = [30.0]\nwall_friction = [20.0]\nphi = [15.0]\n'
                     'N = [5.0]\nmodel = "1d"\n')
    r = cli("chart", sweep, "--out", tmp_path / "c")
    assert r.returncode == 0, r.stderr
    assert "(1d)" in r.stderr
    row = next(csv.DictReader((tmp_path / "c" / "chart.csv").read_text().splitlines()))
    assert row["valid"] == "True", row["reason"]
    assert float(row["overpressure_local"]) > 1 and float(row["u1_bar_switch"]) > 0
    theory = run_chart({"theta_w": [30.0], "wall_friction": [20.0], "phi": [15.0],
                        "N": [5.0]}, 1 / 3)[0]
    assert not theory["valid"] and "active after filling" in theory["reason"]


def test_a_cone_sweep_charts_the_cones_theory_and_jeniks_limit(tmp_path):
    from fem_hopper.studies.grid import case_of
    from fem_hopper.theory.model import key_results
    from fem_hopper.theory.radial import cone_limit
    grid = {"theta_w": [15.0, 35.0], "wall_friction": [20.0], "phi": [35.0], "N": [8.0]}
    rows = run_chart(grid, 0.3, shape="cone")
    for r in rows:
        kr = key_results(case_of(r["theta_w"], 20.0, 35.0, 8.0, 0.3, "cone"))
        assert r["overpressure_global"] == pytest.approx(kr["overpressure_global"], rel=1e-6)
        # the cone's flow pattern: mass flow below Jenike's half-angle (27.6 deg here)
        assert r["mass_flow"] == (r["theta_w"] < cone_limit(20.0, 35.0))
    assert [r["mass_flow"] for r in rows] == [True, False]
    # the cone's own theory, not the wedge's
    assert rows[0]["overpressure_global"] != run_chart(grid, 0.3)[0]["overpressure_global"]
    sweep = tmp_path / "s.toml"
    sweep.write_text(SWEEP + 'shape = "cone"\n')
    r = cli("chart", sweep, "--out", tmp_path / "chart", "--quiet")
    assert r.returncode == 0, r.stderr
    sweep.write_text(SWEEP + 'shape = "pyramid"\n')
    r = cli("chart", sweep, "--out", tmp_path / "chart2", "--quiet")
    assert r.returncode == 2 and "shape = 'pyramid' is not one of wedge, cone" in r.stderr
