"""The axisymmetric 2D model of a conical hopper: its wall and outlet recoveries
against the weight of the cone, a default run through filling and discharge, its
mesh and its VTU hoop stress, and the meshes it refuses."""

import json
import math
import subprocess
import sys

import meshio
import numpy as np
import pytest

from fem_hopper.case import case_from_dict
from fem_hopper.run import model_for, run
from fem_hopper.wedge.mesh import wedge_mesh, write_mesh

CONE = ('[hopper]\nshape = "cone"\ntheta_w = 15.0\nwall_friction = 22.0\nz1 = 0.5\n'
        'z2 = 2.0\n[material]\nE = 1e7\nnu = 0.3\nphi = 36.0\npsi = 0.0\nc = 0.0\n'
        'gamma = 1.5e4\n[discharge]\nu1_bar_max = 12.0\nsteps = 12\nrecord = [12.0]\n'
        '[model]\nkind = "2d"\n')


def fem_hopper(*args):
    return subprocess.run([sys.executable, "-m", "fem_hopper", *map(str, args)],
                          capture_output=True, text=True, check=False)


def filled(h, shape="cone", theta_w=20.0, mu=15.0, n=4.0):
    """The State of an elastic hopper filled."""
    case = case_from_dict({
        "hopper": {"shape": shape, "theta_w": theta_w, "wall_friction": mu, "z1": 1.0,
                   "z2": n},
        "material": {"E": 1.0, "nu": 0.3, "phi": 40.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        "discharge": {"u1_bar_max": 1.0, "steps": 1}, "model": {"kind": "2d",
                                                               "plasticity": False}})
    return next(s for s, _, _ in run(case, model_for(case, h=h)) if s.load_factor == 1.0)


def balance(h, shape="cone", theta_w=20.0, mu=15.0, n=4.0):
    """(wall + outlet vertical force - weight) / weight of an elastic hopper filled,
    per radian for the cone, per unit thickness for the wedge."""
    s = filled(h, shape, theta_w, mu, n)
    th, t = math.radians(theta_w), math.tan(math.radians(theta_w))
    z = s.z_bar
    sn = np.nan_to_num(s.sigma_n_bar)      # the corner node (NaN) is in neither recovery
    mob = np.nan_to_num(s.wall_mobilised)
    r = z * t if shape == "cone" else np.ones_like(z)
    # the wall's push -sigma_n n and its friction up the wall, vertical parts, over
    # ds = dz / cos(theta_w); Simpson on each P2 wall edge integrates the P2 field
    f = sn * (math.sin(th) + mob * math.cos(th)) * r / math.cos(th)
    za, zb = z[0:-1:2], z[2::2]
    wall = np.sum((zb - za) / 6 * (f[0:-1:2] + 4 * f[1::2] + f[2::2]))
    outlet = s.sigma_z_outlet_bar * (t * t / 2 if shape == "cone" else t)
    weight = t * t * (n ** 3 - 1) / 6 if shape == "cone" else t * (n * n - 1) / 2
    return (wall + outlet - weight) / weight


def test_the_cones_wall_and_outlet_carry_its_weight():
    # the weight of the cone per radian, integral of r dr dz = tan^2 (N^3 - 1)/6, is
    # carried by the wall pressure and friction (recovered over r ds) and the outlet
    # pressure (over r dr); only the outlet corner node, which both recoveries leave
    # out, carries the rest, and its share shrinks as the elements there do
    coarse, fine = balance(0.5), balance(0.25)
    assert abs(coarse) < 5e-3 and abs(fine) < abs(coarse) / 2
    # the plane wedge's recoveries on the same meshes close alike
    assert abs(balance(0.25, "wedge")) < 5e-3


def test_on_the_axis_the_projected_hoop_stress_is_the_radial_one():
    # u_r/r -> du_r/dr at r = 0: the L2-projected nodal stresses, which never divide by
    # r, agree there to the discretisation error: measured 2.9e-2 of the axis stress at
    # h = 0.5 and 1.0e-2 at 0.25 (3.2e-3 at 0.125)
    def gap(h):
        f = filled(h).fields
        axis = np.isclose(f["points"][:, 0], 0.0)
        s = f["point_data"]["stress"][axis]
        return np.max(np.abs(s[:, 0] - s[:, 4])) / np.max(np.abs(s[:, 4]))
    coarse, fine = gap(0.5), gap(0.25)
    assert coarse < 5e-2 and fine < coarse / 1.5


def test_a_cone_runs_by_default_to_its_end_on_its_own_half_mesh(tmp_path):
    case = tmp_path / "cone.toml"
    case.write_text(CONE)
    msh = tmp_path / "cone.msh"
    r = fem_hopper("mesh", case, "-o", msh, "--h", 0.25)
    assert r.returncode == 0, r.stderr
    mesh = meshio.read(msh)
    assert "axis" in mesh.field_data and mesh.points[:, 0].min() >= 0.0
    out = tmp_path / "out"
    r = fem_hopper("run", case, "--mesh", msh, "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["derived"]["shape"] == "cone"
    # the wall never pulls: at most the regularising cohesion (1e-3 gamma z1) of tension
    assert summary["contact"]["sigma_n_min_bar_recorded"] >= -1e-3
    vtu = sorted((out / "fields").glob("state_*.vtu"))
    field = meshio.read([p for p in vtu if "wall" not in p.name][-1])
    hoop = field.point_data["sigma_theta_bar"]
    assert np.array_equal(hoop, field.point_data["stress_bar"][:, 4])
    # sand in a cone is compressed around the hoop as well
    assert np.median(hoop) > 0


def test_a_cone_refuses_a_whole_width_mesh(tmp_path):
    case = tmp_path / "cone.toml"
    case.write_text(CONE)
    msh = tmp_path / "whole.msh"
    write_mesh(wedge_mesh(15.0, 0.5, 2.0, 0.3, half=False), msh)
    out = tmp_path / "out"
    r = fem_hopper("run", case, "--mesh", msh, "--out", out, "--quiet")
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "meridian half plane" in r.stderr and not out.exists()


@pytest.mark.parametrize("half", [False, True])
def test_the_mesh_command_writes_a_cones_half_plane(tmp_path, half):
    case = tmp_path / "cone.toml"
    case.write_text(CONE)
    msh = tmp_path / "cone.msh"
    r = fem_hopper("mesh", case, "-o", msh, *(["--half"] if half else []))
    assert r.returncode == 0, r.stderr
    points = meshio.read(msh).points
    assert points[:, 0].min() == 0.0 and points[:, 0].max() > 0.0
