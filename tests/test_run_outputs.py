"""The output contract of `fem-hopper run`, failures part way and Ctrl-C."""

import csv
import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from conftest import cli

from fem_hopper.output.writer import HISTORY_COLUMNS, PROFILE_COLUMNS

SMALL = {"discharge": {"u1_bar_max": 12.0, "steps": 24, "record": [0.5, 5.0]},
         "model": {"elements": 60}}


def read_csv(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize("model", ["theory", "1d"])
def test_run_writes_the_contract(case_file, tmp_path, model):
    out = tmp_path / "out"
    r = cli("run", case_file(**SMALL), "--out", out, "--model", model, "--quiet")
    assert r.returncode == 0, r.stderr
    # --quiet: no progress; warnings still come, and this mu = phi case is outside mass
    # flow, so the funnel-flow warning is the one line
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning:") and "funnel flow" in lines[0]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["model"] == model
    assert summary["derived"]["alpha1"] == pytest.approx(3.0, rel=1e-12)
    hist = read_csv(out / "history.csv")
    assert tuple(hist[0]) == HISTORY_COLUMNS
    assert float(hist[-1]["u1_bar"]) == 12.0
    # the Newton statistics are those of history.csv's rows, filling included
    # (the theory is closed form: no Newton, and none counted)
    newton, its = summary["newton"], [int(h["iterations"]) for h in hist]
    if model == "theory":
        assert newton is None and set(its) == {0}
    else:
        assert newton["increments"] == len(hist) and newton["iterations"] == sum(its)
        assert newton["max_iterations"] == max(its)
        assert newton["mean_iterations"] == pytest.approx(sum(its) / len(hist), rel=1e-12)
    if model == "theory":
        # passive_fraction (the zone samples integrated along z) against the theory's
        # own interfaces: P'' on [1, xi], P' on [eta, N]. The samples include every
        # interface, so each one costs at most half a 0.01 spacing of the 4-long
        # column (1.25e-3); two interfaces give the 3e-3 bar
        seen = set()
        for h in hist:
            eta, xi = float(h["eta_bar"]), float(h["xi_bar"])
            if h["stage"] == "discharge-3":
                expected = 1.0
            else:
                expected = ((0.0 if np.isnan(xi) else xi - 1.0)
                            + (0.0 if np.isnan(eta) else 5.0 - eta)) / 4.0
            assert float(h["passive_fraction"]) == pytest.approx(expected, abs=3e-3)
            seen.add(h["stage"])
        assert seen == {"filling", "discharge-1", "discharge-2", "discharge-3"}
    prof = read_csv(out / "profiles.csv")
    assert tuple(prof[0]) == PROFILE_COLUMNS
    assert sorted({float(p["u1_bar"]) for p in prof}) == [0.0, 0.5, 5.0]
    # sigma_n = sigma_x/(1 - tan 30 tan 30) = 1.5 sigma_x
    p = prof[10]
    assert float(p["sigma_n"]) == pytest.approx(float(p["sigma_x"]) * 1.5, rel=1e-12)
    assert {p["zone"] for p in prof} <= {"elastic", "passive", "active"}
    for name in ("sigma_n.png", "history.png", "fields.pvd"):
        assert (out / name).is_file()


def test_vtu_reads_back_with_pyvista(case_file, tmp_path):
    pv = pytest.importorskip("pyvista")
    out = tmp_path / "out"
    assert cli("run", case_file(**SMALL), "--out", out, "--quiet").returncode == 0
    prof = read_csv(out / "profiles.csv")
    grid = pv.read(out / "fields" / "state_0002.vtu")
    last = [p for p in prof if float(p["u1_bar"]) == 5.0]
    np.testing.assert_allclose(grid.point_data["sigma_n"], [float(p["sigma_n"]) for p in last],
                               rtol=1e-12)
    np.testing.assert_allclose(grid.points[:, 2], [float(p["z"]) for p in last], rtol=1e-12)
    assert "plastic_strain" in grid.point_data and "zone" in grid.point_data
    pvd = (out / "fields.pvd").read_text()
    assert pvd.count("<DataSet") == 3


def test_non_empty_out_is_refused_and_untouched(case_file, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    r = cli("run", case_file(**SMALL), "--out", out)
    assert r.returncode == 2 and "not empty" in r.stderr
    assert [f.name for f in out.iterdir()] == ["keep.txt"]
    r = cli("run", case_file(**SMALL), "--out", out, "--force", "--quiet")
    assert r.returncode == 0


def test_failure_part_way_keeps_finished_increments(case_file, tmp_path):
    out = tmp_path / "out"
    # four Newton iterations and no cut-back: the (linear) filling converges, the
    # large plastic discharge increments cannot
    case = case_file(discharge={"u1_bar_max": 12.0, "steps": 3, "record": [0.5, 5.0]},
                     model={"elements": 60},
                     solver={"max_iterations": 4, "max_cutbacks": 0})
    r = cli("run", case, "--out", out, "--quiet")
    assert r.returncode == 1
    assert "error: run failed at step" in r.stderr
    assert f"continue it with: fem-hopper run --resume {out}" in r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed"
    assert "failed after 0 cut-backs" in summary["reason"]
    hist = read_csv(out / "history.csv")
    assert len(hist) >= 1
    assert summary["last_converged"]["step"] == int(hist[-1]["step"])
    assert summary["stopped_at"].startswith(f"step {len(hist) + 1}")


@pytest.mark.parametrize("sig, code, reason", [
    (signal.SIGINT, 130, "interrupted by the user (Ctrl-C)"),
    (signal.SIGTERM, 143, "terminated (SIGTERM)")], ids=["ctrl-c", "sigterm"])
def test_ctrl_c_keeps_finished_increments(case_file, tmp_path, sig, code, reason):
    out = tmp_path / "out"
    case = case_file(discharge={"u1_bar_max": 300.0, "steps": 4000}, model={"elements": 400})
    # the child installs Python's KeyboardInterrupt handler itself: a shell that starts
    # the tests in the background ignores SIGINT, and Python then installs none
    child = ("import runpy, signal, sys; signal.signal(signal.SIGINT, "
             "signal.default_int_handler); sys.argv[0] = 'fem-hopper'; "
             "runpy.run_module('fem_hopper', run_name='__main__')")
    p = subprocess.Popen([sys.executable, "-c", child, "run", str(case), "--out",
                          str(out), "--quiet"], stderr=subprocess.PIPE, text=True)
    hist = out / "history.csv"
    deadline = time.time() + 60
    while time.time() < deadline:
        if hist.exists() and len(hist.read_text().splitlines()) > 20:
            break
        time.sleep(0.05)
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert p.returncode == code, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["reason"] == reason
    assert f"continue it with: fem-hopper run --resume {out}" in err
    rows = read_csv(hist)
    assert len(rows) >= 20 and summary["last_converged"]["step"] == int(rows[-1]["step"])
    assert "Traceback" not in err
    assert "error: run interrupted at step " in err and "at after" not in err
    # the last converged state is written as fields, a profile and a plot
    assert summary["last_converged_recorded"] is True
    assert summary["recorded_u1_bar"][-1] == summary["last_converged"]["u1_bar"]
    vtus = sorted((out / "fields").glob("state_*.vtu"))
    assert len(vtus) == len(summary["recorded_u1_bar"]) >= 2
    assert (out / f"state_{len(vtus) - 1:04d}.png").stat().st_size > 1000


def test_ctrl_c_inside_the_writing_of_an_increment_waits_for_it(case_file, tmp_path,
                                                              monkeypatch):
    # a Ctrl-C delivered between an increment's history row and the writer taking it as
    # its last left summary.json with a last converged increment newer than the last
    # recorded one (CI saw 1.275 against 1.2); the subprocess test above hits that window
    # only by chance, so here the signal is sent from inside the history row's writing
    from fem_hopper.case import load_case
    from fem_hopper.output import writer as output
    from fem_hopper.session import run_to_folder

    case = load_case(case_file(discharge={"u1_bar_max": 12.0, "steps": 24}, model={"elements": 40}))
    armed, fmt = [], output._fmt

    def fmt_then_interrupt(x):
        if armed and armed.pop():
            signal.raise_signal(signal.SIGINT)
        return fmt(x)

    def arm(state):
        if state.u1_bar > 0 and state.step == 12:
            armed.append(True)

    monkeypatch.setattr(output, "_fmt", fmt_then_interrupt)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        (tmp_path / "out").mkdir()
        outcome = run_to_folder(case, tmp_path / "out", on_state=arm, plots=False)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert outcome.status == "interrupted" and outcome.code == 130
    summary, rows = outcome.summary, read_csv(tmp_path / "out" / "history.csv")
    # the interrupted increment is written whole: its row, and it is the one recorded last
    assert summary["last_converged"]["step"] == int(rows[-1]["step"]) == 13
    assert summary["last_converged_recorded"] is True
    assert summary["recorded_u1_bar"][-1] == summary["last_converged"]["u1_bar"]


def test_a_stop_under_lowered_solver_limits_says_so(case_file, tmp_path):
    # one Newton iteration and no cut-back: the 2D first filling increment (psi = 0)
    # cannot converge, whatever the homotopy tries. The hint names the limits the case
    # lowered, and not the rate-independent discharge's (a filling stop)
    out = tmp_path / "out"
    case = case_file(material={"phi": 40.0, "psi": 0.0},
                     discharge={"u1_bar_max": 2.0, "steps": 2},
                     model={"kind": "2d"},
                     solver={"max_iterations": 1, "max_cutbacks": 0, "viscosity_2d": 0.0})
    r = cli("run", case, "--out", out, "--quiet")
    assert r.returncode == 1
    assert ("the case lowers [solver] max_iterations to 1 (default 25), max_cutbacks to 0 "
            "(default 10)") in r.stderr
    assert "discharge increment is not unique" not in r.stderr
    assert json.loads((out / "summary.json").read_text())["status"] == "failed"
    # stopped in its first increment: no checkpoint, so no --resume to suggest
    assert not (out / "checkpoint.pkl").exists() and "--resume" not in r.stderr


def test_check_regularisation_reports_the_half_viscosity_run(wedge_file, tmp_path):
    out = tmp_path / "out"
    case = wedge_file({"u1_bar_max": 4.0, "steps": 4, "record": [4.0]})
    r = cli("run", case, "--out", out, "--check-regularisation")
    assert r.returncode == 0, r.stderr
    effect = json.loads((out / "summary.json").read_text())["regularisation"]["half_value_effect"]
    assert effect["half_viscosity_2d"] == 0.002
    assert effect["states_compared"] >= 5          # filling and the four discharge states
    line = next(x for x in r.stderr.splitlines() if x.startswith("--check-regularisation: half"))
    assert f"{100 * effect['segment_change_over_peak_wall_force']:.3g} %" in line
    assert f"by {100 * effect['envelope_change_over_peak_wall_force']:.3g} %" in line
    # the control run (1 % more viscosity) and its noise ratio, on the same line
    assert effect["control"]["value"] == pytest.approx(0.00404, rel=1e-12)
    x = effect["control"]["segment_change_over_peak_wall_force"]
    assert f"1 % more of it moves one by {100 * x:.3g} %" in line
    assert f"noise ratio {effect['noise_ratio']:.2g}" in line
    # and the same run in twice the discharge increments, the second control
    finer = effect["increments_control"]
    assert finer["discharge_steps"] == 8
    assert (f"the same in 2x the increments by "
            f"{100 * finer['segment_change_over_peak_wall_force']:.3g} %") in line
    assert effect["branch_noise_reaches_criterion"] == (
        max(x, finer["segment_change_over_peak_wall_force"]) >= 0.01)
    # a segment's largest force cannot move by more than the largest state-by-state change
    assert (effect["envelope_change_over_peak_wall_force"]
            <= effect["segment_change_over_peak_wall_force"] + 1e-15)
