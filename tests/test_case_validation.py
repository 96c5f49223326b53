"""Every validation rule: one line on stderr naming the field, exit status 2."""

import pytest
from conftest import ROOT, cli, merged, write_case

RULES = [
    ({"material": {"E": 0.0}}, "[material] E = 0.0 is not > 0"),
    ({"material": {"nu": 0.6}}, "[material] nu = 0.6 is outside (-1, 0.5)"),
    ({"material": {"nu": -1.0}}, "[material] nu = -1.0 is outside (-1, 0.5)"),
    ({"material": {"phi": 0.0}}, "[material] phi = 0.0 is outside (0, 90)"),
    ({"material": {"phi": 90.0}}, "[material] phi = 90.0 is outside (0, 90)"),
    ({"material": {"psi": -1.0}}, "[material] psi = -1.0 is not >= 0"),
    ({"material": {"psi": 31.0}}, "[material] psi = 31.0 is outside [0, phi = 30.0]"),
    ({"material": {"c": -1.0}}, "[material] c = -1.0 is not >= 0"),
    ({"material": {"gamma": 0.0}}, "[material] gamma = 0.0 is not > 0"),
    ({"hopper": {"theta_w": 0.0}}, "[hopper] theta_w = 0.0 is outside (0, 90)"),
    ({"hopper": {"theta_w": 90.0}}, "[hopper] theta_w = 90.0 is outside (0, 90)"),
    ({"hopper": {"wall_friction": -1.0}}, "[hopper] wall_friction = -1.0 is outside [0, 90)"),
    ({"hopper": {"wall_friction": 90.0}}, "[hopper] wall_friction = 90.0 is outside [0, 90)"),
    ({"hopper": {"theta_w": 60.0}}, "[hopper] theta_w + wall_friction = 90.0 is not < 90"),
    ({"hopper": {"z1": 0.0}}, "[hopper] z1 = 0.0 is not > 0"),
    ({"hopper": {"surcharge": -1.0}}, "[hopper] surcharge = -1.0 is not >= 0"),
    ({"hopper": {"z2": 1.0}}, "[hopper] z2 = 1.0 is not > z1 = 1.0"),
    ({"filling": {"steps": 0}}, "[filling] steps = 0 is not >= 1"),
    ({"discharge": {"steps": 0}}, "[discharge] steps = 0 is not >= 1"),
    ({"model": {"elements": 0}}, "[model] elements = 0 is not >= 1"),
    ({"model": {"order": 3}}, "[model] order = 3 is not one of 1, 2"),
    ({"model": {"kind": "3d"}}, "[model] kind = '3d' is not one of theory, 1d, 2d"),
    ({"model": {"outlet": "rough"}}, "[model] outlet = 'rough' is not one of smooth, fixed"),
    ({"solver": {"linear_solver": "mumps"}},
     "[solver] linear_solver = 'mumps' is not one of auto, superlu, pardiso"),
    ({"solver": {"solver_threads": 0}}, "[solver] solver_threads = 0 is not >= 1"),
    ({"discharge": {"u1_bar_max": 10.0, "record": [11.0]}},
     "[discharge] record value 11.0 is outside (0, u1_bar_max = 10]"),
    ({"discharge": {"record": [0.0]}}, "[discharge] record value 0.0 is outside (0, u1_bar_max"),
    ({"discharge": {"u1_bar_max": 10.0, "u1_max": 1.0}},
     "[discharge] u1_max and u1_bar_max are both given"),
    ({"model": {"mesh": "meshes/none.msh"}}, "[model] mesh = 'meshes/none.msh' is not a readable"),
    ({"material": {"gama": 1.0}}, "[material] unknown key 'gama'"),
    ({"materials": {"E": 1.0}}, "unknown table [materials]"),
    ({"material": {"E": "big"}}, "[material] E = 'big' is not a number"),
    ({"filling": {"steps": 2.5}}, "[filling] steps = 2.5 is not an integer"),
    ({"model": {"deformation_theory": True}, "material": {"psi": 5.0}},
     "[model] deformation_theory = true needs [material] psi = 0"),
]


@pytest.mark.parametrize("change,message", RULES, ids=[m for _, m in RULES])
def test_rule_is_one_line_exit_2(tmp_path, change, message):
    path = write_case(tmp_path / "case.toml", merged(**change))
    r = cli("check", path)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("error: case.toml: ")
    assert message in lines[0]
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize("table,key", [(t, k) for t in ("hopper", "material")
                                       for k in merged()[t]])
def test_required_keys(tmp_path, table, key):
    data = merged()
    del data[table][key]
    r = cli("check", write_case(tmp_path / "case.toml", data))
    assert r.returncode == 2
    assert f"[{table}] {key} is required" in r.stderr


def test_toml_syntax_error_names_line(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text("[hopper]\ntheta_w = 15.0\nz1 = = 1\n")
    r = cli("check", path)
    assert r.returncode == 2
    assert "TOML syntax error" in r.stderr and "line 3" in r.stderr


def test_missing_case_file(tmp_path):
    r = cli("check", tmp_path / "nope.toml")
    assert r.returncode == 2 and "cannot read case file" in r.stderr


def test_u1_max_in_metres_is_normalised(tmp_path):
    from fem_hopper.case import load_case
    data = merged(discharge={"u1_max": 0.3},
                  material={"E": 1e7, "gamma": 1e4}, hopper={"z1": 1.0})
    case = load_case(write_case(tmp_path / "case.toml", data))
    # u1_bar = E u1/(gamma z1^2) = 1e7 * 0.3 / 1e4
    assert case.u1_bar_max == pytest.approx(300.0, rel=1e-14)


def test_check_prints_derived(case_file):
    r = cli("check", case_file())
    assert r.returncode == 0
    # alpha1 = tan(60)/tan(30) = 3 exactly; k = 3 for phi = 30
    assert "alpha1" in r.stdout and " 3\n" in r.stdout
    # the base case (mu = phi = 30) is outside mass flow, which check says
    assert "slice theory assumptions hold: partly" in r.stdout


def test_check_reports_invalid_theory(case_file):
    # nu (1 + k) < 1: nu = 0.2, phi = 30 -> 0.8 < 1
    r = cli("check", case_file(material={"nu": 0.2}))
    assert r.returncode == 0
    assert "slice theory assumptions hold: no" in r.stdout


def test_run_theory_invalid_is_exit_2_and_writes_nothing(case_file, tmp_path):
    out = tmp_path / "out"
    r = cli("run", case_file(material={"nu": 0.2}), "--out", out, "--model", "theory")
    assert r.returncode == 2
    assert "slice theory invalid" in r.stderr and "(1 - nu)/nu" in r.stderr
    assert not out.exists()


def test_schedule_lands_on_record_values(case_file):
    from fem_hopper.case import load_case
    case = load_case(case_file(discharge={"u1_bar_max": 10.0, "steps": 3,
                                          "record": [0.5, 10.0 / 3]}))
    u = case.discharge_schedule()
    assert 0.5 in u and 10.0 / 3 in u and u[-1] == 10.0
    assert len(u) == 4  # 3 steps, one split at 0.5; 10/3 is already a step


@pytest.mark.parametrize("model", ["theory", "1d"])
def test_surcharge_is_refused_by_the_models_and_writes_nothing(case_file, tmp_path, model):
    out = tmp_path / "out"
    r = cli("run", case_file(hopper={"surcharge": 500.0}), "--out", out, "--model", model)
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1
    assert "[hopper] surcharge = 500 Pa" in r.stderr and "EN 1991-4" in r.stderr
    assert not out.exists()


def test_check_prints_the_en1991_coefficients(case_file):
    # theta_w = 30, mu = 30, phi = 30 deg: K = 0.55, (1 - K)/(2 tan 30) = 0.3897 < tan 30
    r = cli("check", case_file())
    assert r.returncode == 0
    assert "EN 1991-4 hopper: shallow, K = 0.55" in r.stdout


def test_the_case_reference_is_generated_from_the_schema():
    # docs/case_reference.md is schema_reference() verbatim: regenerate it with
    # python -c "from fem_hopper.case import schema_reference; print(schema_reference(), end='')"
    from fem_hopper.case import SCHEMA, schema_reference
    assert (ROOT / "docs" / "case_reference.md").read_text() == schema_reference()
    # the user guide's hand-written table (with units) names every key too (a key
    # added to the schema and not to the guide fails here)
    guide = (ROOT / "docs" / "case_files.md").read_text()
    for table, keys in SCHEMA.items():
        for key in keys:
            assert f"`[{table}] {key}`" in guide, f"[{table}] {key} missing from case_files.md"
