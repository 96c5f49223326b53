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


def test_gmsh_mesh_has_the_named_boundaries_and_runs(tmp_path, case_file):
    path = tmp_path / "wedge.msh"
    r = subprocess.run([sys.executable, str(ROOT / "meshes" / "make_wedge_gmsh.py"),
                        "--theta-w", "30", "--z1", "1", "--z2", "3", "--h", "0.3", "-o",
                        str(path)], capture_output=True, text=True, check=False)
    assert r.returncode == 0, r.stderr
    n = int(r.stdout.split(": ")[1].split()[0])
    assert n > 20
    case = case_from_dict({
        "hopper": {"theta_w": 30.0, "wall_friction": 20.0, "z1": 1.0, "z2": 3.0},
        "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "model": {"kind": "2d", "mesh": str(path)}})
    mesh = load_mesh(case)
    assert {"wall", "outlet", "surface", "axis"} <= set(mesh.boundaries)
    assert mesh.t.shape[1] == n
    r = cli("run", case_file(hopper={"wall_friction": 20.0, "z2": 3.0},
                             discharge={"u1_bar_max": 0.5, "steps": 2},
                             model={"kind": "2d"}), "--mesh", path, "--out", tmp_path / "o",
            "--quiet")
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["status"] == "completed"
