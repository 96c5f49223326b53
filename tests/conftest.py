import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

BASE = {
    "title": "test",
    "hopper": {"theta_w": 30.0, "wall_friction": 30.0, "z1": 1.0, "z2": 5.0},
    "material": {"E": 1.0, "nu": 1 / 3, "phi": 30.0, "psi": 0.0, "c": 0.0, "gamma": 1.0},
}


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v + '"'
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return repr(v)


def write_case(path, data):
    lines = []
    for key, value in data.items():
        if not isinstance(value, dict):
            lines.append(f"{key} = {toml_value(value)}")
    for table, body in data.items():
        if isinstance(body, dict):
            lines.append(f"[{table}]")
            lines += [f"{k} = {toml_value(v)}" for k, v in body.items()]
    path.write_text("\n".join(lines) + "\n")
    return path


def merged(**tables):
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in BASE.items()}
    for table, body in tables.items():
        data.setdefault(table, {}).update(body)
    return data


SMALL_WEDGE = {"hopper": {"wall_friction": 20.0, "z2": 3.0}}


def small_wedge(discharge=None, solver=None, **model):
    """The tests' small 2D wedge as a Case: theta_w 30, mu 20, phi 30, psi 0, z 1-3,
    discharged to u1_bar 1 in 2 increments unless ``discharge`` says otherwise;
    ``model`` keys go to [model] (kind 2d), ``solver`` to [solver]."""
    from fem_hopper.case import case_from_dict
    return case_from_dict(merged(
        **SMALL_WEDGE, model={"kind": "2d", **model}, solver=dict(solver or {}),
        discharge=discharge or {"u1_bar_max": 1.0, "steps": 2, "record": [1.0]}))


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "fem_hopper", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, check=False)


@pytest.fixture
def wedge_file(case_file):
    """The small 2D wedge the CLI tests run (theta_w 30, mu 20, phi 30, N 3), with the
    given [discharge] table (and [model] keys)."""
    def make(discharge, **model):
        return case_file(**SMALL_WEDGE, discharge=discharge, model={"kind": "2d", **model})
    return make


@pytest.fixture
def case_file(tmp_path):
    def make(**tables):
        return write_case(tmp_path / "case.toml", merged(**tables))
    return make
