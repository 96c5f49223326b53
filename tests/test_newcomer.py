"""What a new user meets first: check, bad meshes, progress, units, each with its check."""

import io
import json
import math
import time
from contextlib import redirect_stderr

import meshio
import numpy as np
from conftest import ROOT, cli, merged, write_case

from fem_hopper.output.progress import Bar, Progress
from fem_hopper.state import State
from fem_hopper.wedge.mesh import wedge_mesh, write_mesh

WEDGE_2D = {"hopper": {"wall_friction": 20.0, "z2": 3.0},
            "discharge": {"u1_bar_max": 0.5, "steps": 2, "record": [0.5]},
            "model": {"kind": "2d"}}


def test_check_says_per_model_whether_it_runs():
    r = cli("check", ROOT / "examples" / "seed.toml")
    assert r.returncode == 0
    assert "--model theory: runs" in r.stdout and "--model 1d: runs" in r.stdout
    # mu = phi: the 2D model refuses it, and check says so with what to change
    line = next(x for x in r.stdout.splitlines() if "--model 2d:" in x)
    assert "refused" in line and 'wall_law = "regularised"' in line


def test_a_wall_rougher_than_the_material_warns(tmp_path):
    case = write_case(tmp_path / "rough.toml", merged(
        hopper={"theta_w": 15.0, "wall_friction": 35.0},
        discharge={"u1_bar_max": 1.0, "steps": 2}))
    for args in (("check", case), ("run", case, "--model", "1d", "--out", tmp_path / "o",
                                   "--quiet")):
        r = cli(*args)
        assert r.returncode == 0, r.stderr
        assert "wall_friction = 35 deg > phi = 30 deg" in r.stderr


def test_check_on_a_sweep_file_says_what_it_is():
    r = cli("check", ROOT / "examples" / "sweep.toml")
    assert r.returncode == 2
    assert "sweep file for `fem-hopper chart`" in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.splitlines()) == 1


def _mesh_without(tmp_path, name, drop):
    m = wedge_mesh(30.0, 1.0, 3.0, 0.5, half=True)
    if drop == "triangles":
        keep = [i for i, c in enumerate(m.cells) if c.type != "triangle"]
        m = meshio.Mesh(m.points, [m.cells[i] for i in keep],
                        cell_data={k: [v[i] for i in keep] for k, v in m.cell_data.items()},
                        field_data=m.field_data)
    else:
        m.field_data.pop(drop)
    write_mesh(m, tmp_path / name)
    return tmp_path / name


def test_bad_meshes_are_named_before_solving(case_file, tmp_path):
    case = case_file(**WEDGE_2D)
    cases = ((_mesh_without(tmp_path, "lines.msh", "triangles"), "has no triangles"),
             (_mesh_without(tmp_path, "noaxis.msh", "axis"),
              "no boundary named 'axis' (boundaries found: outlet, surface, wall"))
    for mesh, message in cases:
        r = cli("run", case, "--mesh", mesh, "--out", tmp_path / "o", "--quiet")
        assert r.returncode == 2 and message in r.stderr, r.stderr
        assert len(r.stderr.splitlines()) == 1 and "Traceback" not in r.stderr
        assert not (tmp_path / "o").exists()      # refused before anything is written


def _broken_meshes(tmp_path):
    """(file, what the error must say) for meshes that cannot be read."""
    good = tmp_path / "good.msh"
    write_mesh(wedge_mesh(30.0, 1.0, 3.0, 0.5, half=True), good)
    text = good.read_bytes()
    files = {"case.msh.toml": (b"[hopper]\n", "is not a gmsh .msh file"),
             "empty.msh": (b"", "is empty"),
             "truncated.msh": (text[: len(text) // 2], "truncated, corrupt or not a mesh"),
             "garbage.msh": (bytes(range(256)) * 40, "truncated, corrupt or not a mesh")}
    out = []
    for name, (data, message) in files.items():
        (tmp_path / name).write_bytes(data)
        out.append((tmp_path / name, message))
    # a mesh for another hopper: the wall at 30 deg, z 1-5, for a case at 22 deg, z 1-3
    other = tmp_path / "other.msh"
    write_mesh(wedge_mesh(22.0, 1.0, 5.0, 0.5, half=True), other)
    out.append((other, ("does not fit the case's hopper: z from 1 to 5 m against z1 = 1, "
                        "z2 = 3 m; its wall at 22 deg against theta_w = 30 deg")))
    return out


def test_an_unreadable_or_misfitting_mesh_is_refused_by_name(case_file, tmp_path):
    case = case_file(**WEDGE_2D)
    (tmp_path / "o").mkdir()
    (tmp_path / "o" / "mine.txt").write_text("kept")
    for mesh, message in _broken_meshes(tmp_path):
        for args in (("run", case, "--mesh", mesh, "--out", tmp_path / "o", "--force",
                      "--quiet"), ("check", case, "--mesh", mesh)):
            r = cli(*args)
            assert r.returncode == 2, (args, r.stderr)
            line = next(x for x in r.stderr.splitlines() if x.startswith("error:"))
            assert message in line and str(mesh.name) in line, line
            assert "Traceback" not in r.stderr and "warning" not in r.stderr
        # refused before --force touched the folder
        assert (tmp_path / "o" / "mine.txt").read_text() == "kept"


def test_check_reads_the_mesh_it_is_given(case_file, tmp_path):
    mesh = tmp_path / "m.msh"
    made = wedge_mesh(30.0, 1.0, 3.0, 0.4, half=True)
    write_mesh(made, mesh)
    r = cli("check", case_file(**WEDGE_2D), "--mesh", mesh)
    assert r.returncode == 0, r.stderr
    n = len(made.cells_dict["triangle"])
    assert f"--model 2d: runs; mesh {mesh}: {n} triangles (half wedge" in r.stdout


def test_run_takes_a_mesh_on_the_command_line(case_file, tmp_path):
    mesh = tmp_path / "m.msh"
    write_mesh(wedge_mesh(30.0, 1.0, 3.0, 0.4, half=True), mesh)
    r = cli("run", case_file(**WEDGE_2D), "--mesh", mesh, "--out", tmp_path / "o", "--quiet")
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["status"] == "completed"
    r = cli("run", case_file(), "--mesh", mesh, "--out", tmp_path / "p")
    assert r.returncode == 2 and "a mesh is for the 2d model" in r.stderr


def test_summary_is_strict_json_and_echoes_the_model_that_ran(case_file, tmp_path):
    r = cli("run", case_file(discharge={"u1_bar_max": 1.0, "steps": 2}), "--model", "theory",
            "--out", tmp_path / "o", "--quiet")
    assert r.returncode == 0, r.stderr

    def refuse(name):
        raise ValueError(f"{name} in summary.json")

    text = (tmp_path / "o" / "summary.json").read_text()
    summary = json.loads(text, parse_constant=refuse)   # NaN, Infinity are not JSON
    assert summary["case"]["model"]["kind"] == "theory"
    assert summary["last_converged"]["xi_bar"] is None or \
        math.isfinite(summary["last_converged"]["xi_bar"])


def test_progress_counts_increments_not_steps_of_a_total():
    state = State(step=462, stage="discharge-2", u1_bar=30.0, load_factor=1.0,
                  z_bar=np.zeros(2), w_bar=np.zeros(2), sigma_z_bar=np.zeros(2),
                  sigma_x_bar=np.zeros(2), sigma_y_bar=np.zeros(2), zone=np.array(["a"] * 2),
                  iterations=3)
    progress = Progress(False, 209, 60.0)
    progress.t0 -= 2.0                    # as if the run had lasted 2 s
    progress.last -= 2.0
    err = io.StringIO()
    with redirect_stderr(err):
        progress(state)
    line = err.getvalue()
    # 462 increments after cut-backs of a plan of 209: no "462/209"
    assert "462/209" not in line and "increment   462 (209 planned, cut steps add more)" in line
    assert "u1_bar = 30 of 60" in line
    within = Progress(False, 500, 60.0)
    within.t0 -= 2.0
    within.last -= 2.0
    err = io.StringIO()
    with redirect_stderr(err):
        within(state)
    assert "increment   462 (of 500 planned)" in err.getvalue()
    quiet = Progress(True, 209, 60.0)
    quiet.t0 = time.perf_counter() - 2.0
    err = io.StringIO()
    with redirect_stderr(err):
        quiet(state)
    assert err.getvalue() == ""


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_is_a_bar_on_a_terminal_and_quiet_when_asked():
    """On a TTY the run's progress is a tqdm bar over u1_bar with the increment, load
    and Newton iterations; on a file it is the increment lines; --quiet: nothing."""
    state = State(step=7, stage="discharge", u1_bar=30.0, load_factor=1.0,
                  z_bar=np.zeros(2), w_bar=np.zeros(2), sigma_z_bar=np.zeros(2),
                  sigma_x_bar=np.zeros(2), sigma_y_bar=np.zeros(2), zone=np.array(["a"] * 2),
                  iterations=4)
    tty = _Terminal()
    progress = Progress(False, 20, 60.0, label="2d", stream=tty)
    progress(state)
    progress.close()
    text = tty.getvalue()
    assert "u1_bar 30/60" in text and "increment 7" in text and "newton 4" in text
    assert "planned" not in text        # the bar, not the log line
    for quiet in (True, False):
        tty = _Terminal()
        with Bar(3, "verify", quiet=quiet, stream=tty) as bar:
            bar.step("verify: 1 constitutive law")
        assert (tty.getvalue() == "") == quiet
        assert "1/3" in tty.getvalue() or quiet
    log = io.StringIO()
    with Bar(3, "verify", stream=log) as bar:
        bar.step("verify: 1 constitutive law")
    assert log.getvalue() == "verify: 1 constitutive law\n"


def test_2d_vtu_has_the_p2_nodes_and_a_tension_positive_tensor(case_file, tmp_path):
    import pyvista as pv
    r = cli("run", case_file(**WEDGE_2D), "--out", tmp_path / "o", "--quiet")
    assert r.returncode == 0, r.stderr
    grid = pv.read(tmp_path / "o" / "fields" / "state_0001.vtu")
    assert set(grid.celltypes) == {22}                     # VTK_QUADRATIC_TRIANGLE
    # Euler on a triangulated disc: edges = vertices + triangles - 1, one node each
    vertices = len(np.unique(grid.cells_dict[22][:, :3]))
    assert grid.n_points == vertices + (vertices + grid.n_cells - 1)
    np.testing.assert_array_equal(grid["stress_tension_positive"], -grid["stress"])
    # mid-side nodes carry the field: the midpoint of a straight edge in the P2 mesh
    tri = grid.cells_dict[22]
    p = grid.points
    np.testing.assert_allclose(p[tri[:, 3]], 0.5 * (p[tri[:, 0]] + p[tri[:, 1]]), atol=1e-12)


def test_1d_runs_report_the_theory_key_results_read_off_their_states(case_file, tmp_path):
    """A 1D run through the fully passive state (theta_w = mu = phi = 30, N = 5,
    200 P2 elements, 200 increments to 1.2 times the theory's fully passive u1_bar)
    against the theory's key results. Measured: overpressure factors, switch and peak
    within 4.4e-4 (O(h^2) stresses, bar 2e-3); eta within one element (h = 0.02); the
    peak's z and u1 within 1.6 % and 2.9 % (the peak is flat and sampled per
    increment and quadrature point; bar 5 %); the first fully passive increment
    brackets the theory's transition from above by less than one increment."""
    from fem_hopper.case import case_from_dict
    from fem_hopper.theory.model import key_results
    base = {"hopper": {"theta_w": 30.0, "wall_friction": 30.0, "z1": 1.0, "z2": 5.0},
            "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": 0.0, "c": 0.0,
                         "gamma": 1.0}}
    theory = key_results(case_from_dict(base))
    u_max = 1.2 * theory["u1_bar_fully_passive"]
    r = cli("run", case_file(discharge={"u1_bar_max": u_max, "steps": 200},
                             model={"elements": 200}), "--out", tmp_path / "o", "--quiet")
    assert r.returncode == 0, r.stderr
    fe = json.loads((tmp_path / "o" / "summary.json").read_text())["key_results"]
    assert fe["fully_passive"] is True
    for key in ("overpressure_global", "overpressure_local", "u1_bar_first_passive",
                "sigma_n_bar_peak", "sigma_n_bar_max_filling", "sigma_n_bar_max_passive"):
        assert abs(fe[key] / theory[key] - 1) <= 2e-3, key
    assert abs(fe["eta_bar_filling"] - theory["eta_bar_filling"]) <= 0.02
    for key in ("z_bar_at_sigma_n_peak", "u1_bar_at_sigma_n_peak"):
        assert abs(fe[key] / theory[key] - 1) <= 0.05, key
    assert 0 <= fe["u1_bar_fully_passive_reached"] - theory["u1_bar_fully_passive"] \
        <= u_max / 200


def test_mesh_makes_the_mesh_its_case_names(tmp_path):
    # `fem-hopper mesh CASE` takes a case whose [model] mesh is the file it is asked to
    # make (which cannot exist yet)
    case = write_case(tmp_path / "fine.toml", merged(
        **{**WEDGE_2D, "model": {"kind": "2d", "mesh": "fine.msh"}}))
    assert cli("check", case).returncode == 2
    r = cli("mesh", case, "-o", tmp_path / "fine.msh", "--half", "--h", "0.5")
    assert r.returncode == 0, r.stderr
    r = cli("run", case, "--out", tmp_path / "out", "--quiet")
    assert r.returncode == 0, r.stderr
    # the rest of the case is still validated
    bad = write_case(tmp_path / "bad.toml", merged(
        hopper={"z2": 0.5}, model={"kind": "2d", "mesh": "none.msh"}))
    r = cli("mesh", bad, "-o", tmp_path / "none.msh")
    assert r.returncode == 2 and "z2 = 0.5 is not > z1" in r.stderr


def test_mesh_writes_the_cases_own_mesh_without_o(tmp_path):
    # without -o the mesh goes to the case's [model] mesh (relative to the case file),
    # and a case that names none is told to give -o, in one line
    (tmp_path / "sub").mkdir()
    case = write_case(tmp_path / "sub" / "c.toml", merged(
        **{**WEDGE_2D, "model": {"kind": "2d", "mesh": "own.msh"}}))
    r = cli("mesh", case, "--half", "--h", "0.5", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "sub" / "own.msh").stat().st_size > 0
    r = cli("mesh", case, "--half", "--h", "0.5", cwd=tmp_path)
    assert r.returncode == 2 and "exists" in r.stderr          # not overwritten
    plain = write_case(tmp_path / "plain.toml", merged(**WEDGE_2D))
    r = cli("mesh", plain)
    assert r.returncode == 2 and "-o FILE" in r.stderr and len(r.stderr.splitlines()) == 1


def test_values_that_read_as_another_unit_warn(case_file):
    # E = 15 meant as MPa; theta_w = 0.384 meant as radians
    r = cli("check", case_file(material={"E": 15.0, "gamma": 14500.0},
                               hopper={"theta_w": 0.384}))
    assert r.returncode == 0, r.stderr
    warnings = [x for x in r.stderr.splitlines() if x.startswith("warning:")]
    assert any("[hopper] theta_w = 0.384 deg is below 1 deg" in w and "22 deg" in w
               for w in warnings), r.stderr
    assert any("[material] E = 15 Pa is below 1 kPa" in w for w in warnings), r.stderr
    # normalised units (E = gamma = z1 = 1) and a smooth wall (mu = 0) are plausible
    r = cli("check", case_file(material={"E": 1.0, "gamma": 1.0},
                               hopper={"wall_friction": 0.0}))
    assert r.returncode == 0 and "below 1" not in r.stderr, r.stderr


def test_the_seed_case_says_once_that_it_is_outside_mass_flow():
    r = cli("check", ROOT / "examples" / "seed.toml")
    assert "slice theory assumptions hold: partly" in r.stdout
    assert "FUNNEL FLOW" in r.stdout and "outside mass flow" in r.stderr


def test_version():
    from importlib.metadata import version
    r = cli("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"fem-hopper {version('fem-hopper')}"
