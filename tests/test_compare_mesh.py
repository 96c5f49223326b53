"""The 2D mesh check of ``fem-hopper compare --check-mesh``: the refined mesh is the
same wedge at half the element size, segment forces converge along it, and the
verdict's numbers are those of the two runs' own wall_forces.csv."""

import csv
import json
import math
import re

import numpy as np
import pytest
from conftest import cli, small_wedge

from fem_hopper.case import load_case
from fem_hopper.checks import force_change, segment_normal_forces
from fem_hopper.run import run as run_case
from fem_hopper.studies.compare_mesh import ERROR_PER_CHANGE, segment_changes
from fem_hopper.wedge.model import WedgeFE


def _areas(mesh):
    p, t = mesh.p, mesh.t
    a, b = p[:, t[1]] - p[:, t[0]], p[:, t[2]] - p[:, t[0]]
    # skfem sorts each triangle's vertices, so the orientation is not kept
    return 0.5 * np.abs(a[0] * b[1] - a[1] * b[0])


def _longest_edge(mesh):
    p, t = mesh.p, mesh.t
    return max(np.linalg.norm(p[:, t[i]] - p[:, t[j]], axis=0).max()
               for i, j in ((0, 1), (1, 2), (2, 0)))


def test_the_refined_mesh_is_the_same_wedge_at_half_the_element_size():
    case = small_wedge()
    coarse, fine = WedgeFE(case, h=0.5), WedgeFE(case, h=0.5, refine=1)
    assert fine.mesh.t.shape[1] == 4 * coarse.mesh.t.shape[1]
    # the half wedge's area, tan(theta_w) (z2^2 - z1^2) / 2, exactly (straight edges)
    exact = math.tan(math.radians(30.0)) * (9.0 - 1.0) / 2
    for m in (coarse, fine):
        assert _areas(m.mesh).min() > 0
        assert _areas(m.mesh).sum() == pytest.approx(exact, rel=1e-12)
    # the named boundaries keep their names, twice the facets, and the wall's
    # vertices stay on the wall x = z tan(theta_w)
    for name in ("wall", "outlet", "surface", "axis"):
        assert len(fine.mesh.boundaries[name]) == 2 * len(coarse.mesh.boundaries[name])
    nodes = np.unique(fine.mesh.facets[:, fine.mesh.boundaries["wall"]])
    x, z = fine.mesh.p[:, nodes]
    assert np.abs(x - z * math.tan(math.radians(30.0))).max() <= 1e-12
    assert _longest_edge(fine.mesh) == pytest.approx(0.5 * _longest_edge(coarse.mesh),
                                                     rel=1e-12)
    from fem_hopper.session import model_summary
    from fem_hopper.wedge.mesh import wedge_mesh_for_case
    summary = model_summary(fine)["mesh"]
    assert {k: summary[k] for k in ("source", "refinements", "triangles", "vertices")} == {
        "source": "generated", "refinements": 1, "triangles": fine.mesh.t.shape[1],
        "vertices": fine.mesh.p.shape[1]}
    # the density against the default mesh (h = (z2 - z1)/24) of the same half wedge
    default = len(wedge_mesh_for_case(case, half=True).cells_dict["triangle"])
    assert summary["element_size_over_default"] == pytest.approx(
        math.sqrt(default / fine.mesh.t.shape[1]), rel=1e-12)
    assert "default_density_effect_on_grid" in summary


def test_segment_forces_converge_along_the_refinements():
    """An elastic wedge filled (no branch noise: the elastic problem with the full
    wall law has one answer per contact set): the change from one refinement to the
    next shrinks, as the mesh check assumes when it reads twice the change as the
    coarse mesh's error. Measured (24, 96, 384 triangles): 0.101 then 0.042 of the
    largest segment force, both in segment 1 at the singular outlet corner (an
    observed order of 1.3; the next refinement, 1536 triangles, changes it by 0.024);
    the bar, the second change below 0.7 of the first, fails for any order below
    0.51."""
    case = small_wedge(plasticity=False)
    forces = []
    for k in range(3):
        model = WedgeFE(case, h=0.5, refine=k)
        filled = next(s for s, _, _ in run_case(case, model) if s.u1_bar == 0.0)
        forces.append(segment_normal_forces(case, filled))
    first = segment_changes(forces[0], forces[1])["segment_change"]
    second = segment_changes(forces[1], forces[2])["segment_change"]
    assert 0 < second < 0.7 * first


def test_compare_check_mesh_states_what_the_two_runs_wrote(wedge_file, tmp_path):
    out = tmp_path / "cmp"
    case = wedge_file({"u1_bar_max": 1.0, "steps": 2, "record": [1.0]}, elements=60)
    r = cli("compare", case, "--out", out, "--quiet", "--check-mesh")
    assert r.returncode == 0, r.stderr
    coarse = json.loads((out / "2d" / "summary.json").read_text())["mesh"]
    fine = json.loads((out / "2d_refined" / "summary.json").read_text())["mesh"]
    assert fine["refinements"] == 1 and fine["triangles"] == 4 * coarse["triangles"]

    def forces(folder):
        with open(out / folder / "wall_forces.csv") as f:
            rows = list(csv.DictReader(f))
        by = {}
        for x in rows:
            by.setdefault(float(x["u1_bar"]), []).append(float(x["N_bar"]))
        return {u: np.array(v) for u, v in by.items()}

    a, b = forces("2d"), forces("2d_refined")
    assert set(a) == set(b) == {0.0, 1.0}
    seg = [np.abs(b[u] - a[u]).max() / np.abs(a[u]).max() for u in a]
    tot = [abs(b[u].sum() - a[u].sum()) / a[u].sum() for u in a]
    md = (out / "comparison.md").read_text()
    verdict = md[md.index("## Zone by zone"):md.index("| state |")]
    line = next(x for x in verdict.splitlines() if x.startswith("* **2D mesh effect**"))
    assert f"{coarse['triangles']} -> {fine['triangles']} triangles" in line
    # the verdict prints percentages to two decimals: half a unit of the last, 5e-5
    got = float(line.split("move by at most ")[1].split("%")[0]) / 100
    assert got == pytest.approx(max(seg), abs=5e-5)
    got = float(line.split("the total by at most ")[1].split("%")[0]) / 100
    assert got == pytest.approx(max(tot), abs=5e-5)
    # the body's segment-states whose 2D - theory difference exceeds twice the mesh
    # change, counted here from comparison_wall_forces.csv and the two runs' CSVs
    lo, hi = map(int, re.search(r"segments (\d+)-(\d+), z_bar", verdict).groups())
    with open(out / "comparison_wall_forces.csv") as f:
        rows = [x for x in csv.DictReader(f) if lo <= int(x["segment"]) <= hi]
    above = sum(abs(float(x["N_bar_2d"]) - float(x["N_bar_theory"]))
                > ERROR_PER_CHANGE * abs(b[float(x["u1_bar"])][int(x["segment"]) - 1]
                                         - a[float(x["u1_bar"])][int(x["segment"]) - 1])
                for x in rows)
    assert f"mesh change on {above} of {len(rows)} segment-states" in line
    assert "## The 2D mesh effect (`--check-mesh`)" in md


def test_run_check_mesh_measures_the_refined_run(wedge_file, tmp_path):
    """fem-hopper run --check-mesh: summary.json's mesh.refined_effect is the change
    of the segment forces to the same case solved here on a model built with
    ``refine=1`` (another path to the refined mesh than the run's model.refined())."""
    out = tmp_path / "run"
    path = wedge_file({"u1_bar_max": 1.0, "steps": 2, "record": [1.0]})
    r = cli("run", path, "--out", out, "--check-mesh")
    assert r.returncode == 0, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    mesh = summary["mesh"]
    effect = mesh["refined_effect"]
    # the closing line gives the run's own time and the checks' beside it: the refined
    # run has 4x the triangles, so it alone takes longer than the run it checks
    own = summary["elapsed_seconds"] - summary["check_seconds"]
    assert 0 < own < summary["check_seconds"]
    rows = len((out / "history.csv").read_text().splitlines()) - 1
    assert (f"2d: {rows} increments in {own:.2f} s (the checks' "
            f"runs: {summary['check_seconds']:.2f} s more)") in r.stderr
    assert effect["triangles"] == 4 * mesh["triangles"] and effect["refinements"] == 1

    case = load_case(path)
    forces = [{round(s.u1_bar, 9): segment_normal_forces(case, s)
               for s, _, _ in run_case(case, WedgeFE(case, refine=k))} for k in (0, 1)]
    expected = force_change(*forces)
    # the same solves, so the same numbers to round-off
    for key in ("segment_change_over_peak_wall_force", "total_change_over_peak_wall_force",
                "envelope_change_over_peak_wall_force"):
        assert effect[key] == pytest.approx(expected[key], rel=1e-9, abs=1e-12)
    assert effect["states_compared"] == expected["states_compared"] == len(forces[0])
    assert "--check-mesh: the run is repeated on its mesh refined once at its end" in r.stderr
    line = next(x for x in r.stderr.splitlines()
                if x.startswith("--check-mesh: on the mesh refined once"))
    assert f"({mesh['triangles']} -> {effect['triangles']} triangles)" in line
    assert f"{100 * effect['segment_change_over_peak_wall_force']:.3g} %" in line


def test_check_mesh_is_refused_on_resume_and_warned_for_1d(wedge_file, tmp_path):
    r = cli("run", "--resume", tmp_path, "--check-mesh")
    assert r.returncode == 2 and "--check-mesh" in r.stderr
    path = wedge_file({"u1_bar_max": 1.0, "steps": 2, "record": [1.0]})
    r = cli("run", path, "--out", tmp_path / "o", "--model", "1d", "--check-mesh", "--quiet")
    assert r.returncode == 0 and "warning: --check-mesh: a 1d run has no 2D mesh" in r.stderr
    assert "check_seconds" not in json.loads((tmp_path / "o" / "summary.json").read_text())
