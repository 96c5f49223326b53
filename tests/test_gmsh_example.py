"""meshes/make_wedge_gmsh.py: a mesh made with gmsh's own Python API runs in the 2D model.

gmsh is in the dev extra (it installs from PyPI here), so CI runs this; where it is
missing the test is skipped, not passed.
"""

import importlib.util
import json
import subprocess
import sys

import pytest
from conftest import ROOT, cli

from fem_hopper.case import case_from_dict
from fem_hopper.wedge.model import load_mesh

# run as a user runs it, in a process of its own: gmsh loaded into the test process
# would change MKL's round-off under every later in-process 2D run that uses Pardiso
pytestmark = pytest.mark.skipif(importlib.util.find_spec("gmsh") is None,
                                reason="gmsh is not installed")


def _gmsh(*args):
    r = subprocess.run([sys.executable, str(ROOT / "meshes" / "make_wedge_gmsh.py"),
                        *map(str, args)], capture_output=True, text=True, check=False)
    assert r.returncode == 0, r.stderr
    return int(r.stdout.split(": ")[1].split()[0])


def test_a_gmsh_mesh_made_from_the_case_runs_and_one_for_another_hopper_is_refused(
        tmp_path, case_file):
    case = case_file(hopper={"wall_friction": 20.0, "z2": 3.0},
                     discharge={"u1_bar_max": 0.5, "steps": 2}, model={"kind": "2d"})
    path = tmp_path / "wedge.msh"
    n = _gmsh("--case", case, "--h", "0.3", "-o", path)
    assert n > 20
    mesh = load_mesh(case_from_dict({
        "hopper": {"theta_w": 30.0, "wall_friction": 20.0, "z1": 1.0, "z2": 3.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "model": {"kind": "2d", "mesh": str(path)}}))
    assert {"wall", "outlet", "surface", "axis"} <= set(mesh.boundaries)
    assert mesh.t.shape[1] == n
    r = cli("run", case, "--mesh", path, "--out", tmp_path / "o", "--quiet")
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["status"] == "completed"
    # the script's own geometry (30 deg, z 1-5) is another hopper than the case's (z 1-3)
    other = tmp_path / "other.msh"
    _gmsh("-o", other)
    r = cli("run", case, "--mesh", other, "--out", tmp_path / "o2", "--quiet")
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1, r.stderr
    assert "does not fit the case's hopper: z from 1 to 5 m" in r.stderr
    assert not (tmp_path / "o2").exists()
