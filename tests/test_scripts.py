"""Every script in benchmarks/ and verification/ runs against the package as it is.

Each is run as a user runs it, in a subprocess, on its smallest size, and what it
writes is read back: a script whose imports or whose use of the package has gone
stale fails here, not the next time someone needs its numbers. The records
themselves (the shipped CSVs) are checked in test_records.py.
"""

import csv
import subprocess
import sys

import numpy as np
from conftest import ROOT

BENCH, VERIF = ROOT / "benchmarks", ROOT / "verification"


def script(path, *args, cwd):
    r = subprocess.run([sys.executable, str(path), *map(str, args)], capture_output=True,
                       text=True, cwd=cwd, check=False, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    return r.stdout


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_the_benchmarks_run(tmp_path):
    out = script(BENCH / "bench_1d.py", cwd=tmp_path)
    assert "1D FE seed case" in out and "slice theory discharge sweep" in out
    out = script(BENCH / "bench_2d.py", "--sizes", "200", cwd=tmp_path)
    assert "per Newton iteration" in out and ", completed" in out
    out = script(BENCH / "bench_2d.py", "--solvers", "--sizes", "200", cwd=tmp_path)
    assert "superlu" in out and "unknowns" in out
    out = script(BENCH / "bench_axisymmetric.py", "--sizes", "0.5", "--repeats", "1",
                 cwd=tmp_path)
    assert "ms cone" in out and "per Newton iteration" in out
    out = script(BENCH / "bench_chart.py", "--workers", "1", "--points", "2,2,2", cwd=tmp_path)
    assert "chart: 16 points" in out
    out = script(BENCH / "friction_limit_2d.py", "--mu", "20", cwd=tmp_path)
    assert "mu =  20.0 deg: filling converged" in out
    out = script(BENCH / "wall_force_convergence.py", "--sizes", "100,200", "--out",
                 tmp_path / "wfc.json", cwd=tmp_path)
    assert "u1_bar 4: max segment change" in out
    speed = tmp_path / "speed.csv"
    script(BENCH / "speed.py", "--out", speed, "--meshes", "h", "--repeats", "1",
           "--discharge-steps", "2", cwd=tmp_path)
    timed = rows(speed)
    assert [r["model"] for r in timed] == ["theory", "1d", "2d"]
    assert all(r["completed"] == "True" and float(r["seconds"]) > 0 for r in timed)
    script(BENCH / "speed.py", "--figure", speed, "--png", tmp_path / "speed.png",
           cwd=tmp_path)
    assert (tmp_path / "speed.png").stat().st_size > 0


def test_the_grid_and_its_noise_study_run_a_row(tmp_path):
    grid = tmp_path / "grid.csv"
    # the first row of the grid is the first of its half fraction: one row on h and h/2
    script(VERIF / "grid_2d.py", "--meshes", "h,h/2", "--first", "1", "--u1-bar-max", "2",
           "--steps", "2", "--half", "--forces", tmp_path / "forces", "--out", grid,
           cwd=tmp_path)
    row, fine = rows(grid)
    assert (row["mesh"], fine["mesh"]) == ("h", "h/2") and fine["completed"] == "True"
    assert row["completed"] == "True" and float(row["u1_bar_reached"]) == 2.0
    assert float(row["half_segment_over_peak_wall_force"]) >= 0
    assert (tmp_path / "forces" / "h_15_10full_30_5_0.json").is_file()
    assert "| h | 1 | 1 |" in script(VERIF / "grid_2d.py", "--table", grid, cwd=tmp_path)
    noise = tmp_path / "noise.csv"
    script(VERIF / "branch_noise.py", "--first", "1", "--u1-bar-max", "2", "--steps", "2",
           "--out", noise, cwd=tmp_path)
    (row,) = rows(noise)
    assert row["completed"] == "True" and row["noise_ratio"]
    assert all(row[f"{v}_segment"] for v in ("half", "minus1", "plus1", "steps2"))
    effect = tmp_path / "mesh_effect.csv"
    script(VERIF / "mesh_effect.py", "--forces", tmp_path / "forces", "--noise", noise,
           "--out", effect, cwd=tmp_path)
    (pair,) = rows(effect)
    assert (pair["coarse"], pair["fine"]) == ("h", "h/2") and pair["coarse_branch_noise"]
    # the total is the sum of the 10 segments, so it moves by at most 10 segment changes
    assert 10 * float(pair["segment"]) >= float(pair["total"]) >= 0
    assert "| h -> h/2 | 1 |" in script(VERIF / "mesh_effect.py", "--table", effect,
                                        cwd=tmp_path)


def test_the_untuned_sample_runs_a_case(tmp_path):
    sys.path.insert(0, str(VERIF))
    import untuned_2d
    # the first seed whose first draw is on the default mesh, so that one case is quick
    seed = next(s for s in range(100)
                if untuned_2d.draw(np.random.default_rng(s), 0)[1] is None)
    out = tmp_path / "untuned.csv"
    script(VERIF / "untuned_2d.py", "--cases", "1", "--seed", seed, "--discharge", "2,2",
           "--half", "--out", out, cwd=tmp_path)
    (row,) = rows(out)
    assert row["completed"] == "True" and float(row["u1_bar_reached"]) == 2.0
    assert row["within_branch_noise"] in ("True", "False") and row["noise_ratio"]
    assert "| 1 | 1 |" in script(VERIF / "untuned_2d.py", "--table", out, cwd=tmp_path)


def test_the_sawtooth_sweep_runs_a_case(tmp_path):
    """One case of the sweep on the default mesh (60 increments)."""
    out = tmp_path / "saw.csv"
    script(VERIF / "sawtooth.py", "--cases", "1", "--meshes", "h", "--viscosities", "0.5",
           "--out", out, cwd=tmp_path)
    (row,) = rows(out)
    assert row["completed"] == "True" and 0.5 < float(row["ratio_median"]) < 1.5


def test_the_readme_figure_is_drawn(tmp_path):
    out = tmp_path / "figure.png"
    script(VERIF / "readme_figure.py", "--out", out, cwd=tmp_path)
    assert out.stat().st_size > 20000


def test_the_cone_figure_is_drawn(tmp_path):
    out = tmp_path / "cone.png"
    script(VERIF / "cone_figure.py", "--out", out, "--steps", "4", cwd=tmp_path)
    # two panels with six profiles and two peak histories; empty axes make about 20 kB
    assert out.stat().st_size > 40000


def test_the_robustness_figure_is_drawn(tmp_path):
    out = tmp_path / "robustness.png"
    script(VERIF / "robustness_figure.py", "--out", out, cwd=tmp_path)
    # two empty axes on this canvas make 17 kB; the points, labels and legends add more
    assert out.stat().st_size > 40000
