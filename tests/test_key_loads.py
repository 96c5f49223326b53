"""summary.json's results: one set of names for every model, read off the run's own
files, SI values the normalised ones times their scales."""

import csv
import json
import math

import pytest
from conftest import SMALL_WEDGE, cli

# every discharge increment recorded, so that profiles.csv holds every state
DISCHARGE = {"u1_bar_max": 12.0, "steps": 12, "record": [float(i) for i in range(1, 13)]}


def _run(case_file, tmp_path, kind, **tables):
    out = tmp_path / kind
    r = cli("run", case_file(**tables), "--out", out, "--model", kind, "--quiet")
    assert r.returncode == 0, r.stderr
    with open(out / "history.csv") as f:
        hist = list(csv.DictReader(f))
    with open(out / "profiles.csv") as f:
        prof = list(csv.DictReader(f))
    with open(out / "wall_forces.csv") as f:
        forces = list(csv.DictReader(f))
    return json.loads((out / "summary.json").read_text()), hist, prof, forces


def _si(summary):
    case = summary["case"]
    gamma, z1, E = (case["material"]["gamma"], case["hopper"]["z1"], case["material"]["E"])
    return gamma * z1 / 1e3, gamma * z1 * z1 / 1e3, gamma * z1 * z1 / E, z1


@pytest.mark.parametrize("kind", ["theory", "1d"])
def test_the_slice_models_results_are_their_profiles(case_file, tmp_path, kind):
    summary, hist, prof, _ = _run(case_file, tmp_path, kind, discharge=DISCHARGE,
                                  hopper={"wall_friction": 20.0}, model={"elements": 80})
    assert list(summary)[:6] == ["title", "model", "status", "reason", "stopped_at",
                                 "results"]
    res = summary["results"]
    kpa, kn, metre_u1, z1 = _si(summary)
    # the peak wall pressure over the run is the largest sigma_n of profiles.csv, whose
    # states are all the run's (filling's end and every discharge increment)
    top = max(prof, key=lambda r: float(r["sigma_n_bar"]))
    peak = res["peak_wall_pressure"]
    assert peak["sigma_n_bar"] == pytest.approx(float(top["sigma_n_bar"]), rel=1e-12)
    assert peak["z_bar"] == pytest.approx(float(top["z_bar"]), rel=1e-12)
    assert peak["u1_bar"] == pytest.approx(float(top["u1_bar"]), rel=1e-12)
    filled = [r for r in prof if float(r["u1_bar"]) == 0.0]
    fill = max(float(r["sigma_n_bar"]) for r in filled)
    assert res["peak_wall_pressure_filling"]["sigma_n_bar"] == pytest.approx(fill, rel=1e-12)
    assert res["overpressure_over_filling"] == pytest.approx(peak["sigma_n_bar"] / fill,
                                                             rel=1e-12)
    # the switch: the first increment whose stage is discharge-2 in history.csv
    first = next(r for r in hist if r["stage"] in ("discharge-2", "discharge-3"))
    assert res["switch"]["u1_bar"] == float(first["u1_bar"])
    # SI: the normalised values times gamma z1, gamma z1^2, gamma z1^2/E and z1
    assert peak["sigma_n_kPa"] == pytest.approx(peak["sigma_n_bar"] * kpa, rel=1e-12)
    assert peak["u1_m"] == pytest.approx(peak["u1_bar"] * metre_u1, rel=1e-12)
    assert peak["z_m"] == pytest.approx(peak["z_bar"] * z1, rel=1e-12)
    end = res["wall_force_end"]
    assert end["N_kN_per_m"] == pytest.approx(end["N_bar"] * kn, rel=1e-12)
    assert end["N_bar"] == pytest.approx(float(hist[-1]["N_bar_wall"]), rel=1e-12)


def test_the_theory_switch_brackets_the_closed_form(case_file, tmp_path):
    # the first passive increment is the first schedule point past the theory's own
    # u1_bar_first_passive, so it lies within one increment (1.0) above it
    summary, *_ = _run(case_file, tmp_path, "theory", discharge=DISCHARGE,
                       hopper={"wall_friction": 20.0})
    exact = summary["key_results"]["u1_bar_first_passive"]
    assert exact <= summary["results"]["switch"]["u1_bar"] < exact + 1.0


def test_the_2d_results_are_its_segment_forces(case_file, tmp_path):
    summary, hist, _, forces = _run(
        case_file, tmp_path, "2d", **SMALL_WEDGE,
        discharge={"u1_bar_max": 1.0, "steps": 2, "record": [0.5, 1.0]})
    res = summary["results"]
    assert "segments" in res["read_from"] and res["switch"] is None
    # every state is recorded: the peak is the largest segment mean pressure of
    # wall_forces.csv, N_bar over the segment's wall length (z_hi - z_lo)/cos(theta_w)
    cos = math.cos(math.radians(summary["case"]["hopper"]["theta_w"]))

    def mean(r):
        return float(r["N_bar"]) / ((float(r["z_bar_hi"]) - float(r["z_bar_lo"])) / cos)

    top = max(forces, key=mean)
    peak = res["peak_wall_pressure"]
    assert peak["sigma_n_bar"] == pytest.approx(mean(top), rel=1e-12)
    assert peak["z_bar"] == pytest.approx(
        0.5 * (float(top["z_bar_lo"]) + float(top["z_bar_hi"])), rel=1e-12)
    last = [r for r in forces if r["step"] == hist[-1]["step"]]
    assert res["wall_force_end"]["N_bar"] == pytest.approx(
        sum(float(r["N_bar"]) for r in last), rel=1e-12)
    assert res["wall_force_end"]["T_bar"] == pytest.approx(
        sum(float(r["T_bar"]) for r in last), rel=1e-12)
