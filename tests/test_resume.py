"""fem-hopper run --resume DIR: a stopped run continued equals an uninterrupted one.

The runs are stopped by a KeyboardInterrupt raised from the progress callback
(what Ctrl-C does between two increments), then resumed through the command
line. Every CSV and the PVD must be byte-identical to the uninterrupted run's,
and every VTU array equal to the last bit: the checkpoint holds the driver's
whole position, so the resumed arithmetic is the same arithmetic.
"""

import filecmp
import json

import numpy as np
import pytest
from conftest import cli

from fem_hopper.case import load_case
from fem_hopper.session import CHECKPOINT, load_checkpoint, run_to_folder

FILES = ("history.csv", "profiles.csv", "wall_forces.csv", "axis.csv", "fields.pvd")


def _stop_at(step):
    def stop(state):
        if state.step == step:
            raise KeyboardInterrupt
    return stop


def _same_runs(a, b):
    for name in FILES:
        if (a / name).exists():
            assert filecmp.cmp(a / name, b / name, shallow=False), name
    assert sorted(p.name for p in a.rglob("*")) == sorted(p.name for p in b.rglob("*"))
    import pyvista as pv
    for f in sorted((a / "fields").glob("*.vtu")):
        ga, gb = pv.read(f), pv.read(b / "fields" / f.name)
        for k in ga.point_data:
            assert np.array_equal(np.asarray(ga.point_data[k]), np.asarray(gb.point_data[k]),
                                  equal_nan=True), (f.name, k)
    sa, sb = (json.loads((p / "summary.json").read_text()) for p in (a, b))
    assert {k: v for k, v in sa.items() if not k.startswith("elapsed")} == \
        {k: v for k, v in sb.items() if not k.startswith("elapsed")}


@pytest.mark.parametrize("kind, overrides", [
    ("1d", {"model": {"elements": 40}}),
    # 15/10/40, N = 5: its discharge has cut steps, so the run is stopped right after
    # the first one and resumes in the middle of a target (a fraction of it done)
    ("2d", {"hopper": {"theta_w": 15.0, "wall_friction": 10.0}, "material": {"phi": 40.0}}),
])
def test_a_resumed_run_equals_an_uninterrupted_one(case_file, tmp_path, kind, overrides):
    u1_max = 30.0 if kind == "2d" else 2.0
    path = case_file(discharge={"u1_bar_max": u1_max, "steps": 30 if kind == "2d" else 8,
                                "record": [u1_max / 2, u1_max]},
                     model=dict(overrides.get("model", {}), kind=kind),
                     **{k: v for k, v in overrides.items() if k != "model"})
    case = load_case(path)
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    done = run_to_folder(case, a)
    assert done.status == "completed"
    assert not (a / CHECKPOINT).exists()          # a completed run keeps none
    planned = set(case.discharge_schedule()) | {0.0}
    # 1D: any increment; 2D: the one after the first that ends inside a target
    inside = [r["step"] for r in done.writer.history if float(r["u1_bar"]) not in planned]
    stop = 9 if kind == "1d" else int(inside[0]) + 1
    o = run_to_folder(case, b, on_state=_stop_at(stop))
    assert o.status == "interrupted"
    position = load_checkpoint(b)["driver"]
    assert position.increments == stop - 1       # the increment the stop cut short
    if kind == "2d":
        assert 0 < position.done < 1              # inside a cut target
    r = cli("run", "--resume", b, "--quiet")
    assert r.returncode == 0, r.stderr
    assert not (b / CHECKPOINT).exists()
    _same_runs(a, b)


def test_resume_refuses_what_it_cannot_continue(case_file, tmp_path):
    out = tmp_path / "done"
    case = case_file(discharge={"u1_bar_max": 1.0, "steps": 2}, model={"elements": 20})
    assert cli("run", case, "--out", out, "--quiet").returncode == 0
    r = cli("run", "--resume", out)
    assert r.returncode == 2 and "no checkpoint.pkl there" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    r = cli("run", case, "--resume", out)
    assert r.returncode == 2 and "give no CASE" in r.stderr
    r = cli("run", case)
    assert r.returncode == 2 and "--out" in r.stderr


def test_a_checkpoint_of_another_layout_is_refused_in_one_line(case_file, tmp_path):
    import pickle
    from dataclasses import replace
    case = load_case(case_file(discharge={"u1_bar_max": 2.0, "steps": 8},
                               model={"elements": 20}))
    out = tmp_path / "stopped"
    out.mkdir()
    assert run_to_folder(case, out, on_state=_stop_at(4)).status == "interrupted"
    data = pickle.loads((out / CHECKPOINT).read_bytes())
    data["driver"] = replace(data["driver"], format=data["driver"].format - 1)
    (out / CHECKPOINT).write_bytes(pickle.dumps(data))
    before = sorted(p.name for p in out.rglob("*"))
    r = cli("run", "--resume", out, "--quiet")
    assert r.returncode == 2 and "has layout" in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert sorted(p.name for p in out.rglob("*")) == before      # nothing destroyed
