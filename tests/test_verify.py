"""The verification suite: it passes on the model, and it can fail."""

import json
import shutil
from pathlib import Path

import pytest
from conftest import ROOT, cli

from fem_hopper.model1d import SliceFE
from fem_hopper.verify.suite import VERIFICATION_DIR, run_suite


def test_quick_suite_passes_and_writes_its_report(tmp_path):
    out = tmp_path / "verify"
    r = cli("verify", "--quick", "--out", out)
    assert r.returncode == 0, r.stderr
    assert "rows pass, passed" in r.stderr
    data = json.loads((out / "verification.json").read_text())
    assert data["passed"] and data["quick"]
    assert [c["check"].split()[0] for c in data["checks"]] == [str(i) for i in range(1, 11)]
    rows = [row for c in data["checks"] for row in c["rows"]]
    assert len(rows) == data["total_rows"] > 100
    assert all(row["passed"] for row in rows)
    report = (out / "report.md").read_text()
    assert "**PASSED**" in report and "phi = 30 deg is our assumption" in report
    assert "0.01914" in report and "0.0164" in report     # the caption value explained
    for c in data["checks"]:
        for fig in c["figures"]:
            assert (out / "figures" / fig).stat().st_size > 1000
            assert f"figures/{fig}" in report
    _same_as_the_shipped_record(data)


def _same_as_the_shipped_record(data):
    """The docs' verification table is printed from verification/verify_quick.json;
    a fresh quick run must have its rows: the same rows, each passing alike, and each
    measured number within a thousandth of its bar of the record's (machines differ in
    round-off, which lies far below that; a changed model does not)."""
    shipped = json.loads((ROOT / "verification" / "verify_quick.json").read_text())
    key = ("check", "case", "quantity")

    def rows(d):
        return {tuple(r[k] for k in key): r for c in d["checks"] for r in c["rows"]}

    fresh, record = rows(data), rows(shipped)
    assert fresh.keys() == record.keys()
    for k, r in record.items():
        f = fresh[k]
        measured = "error" if r["sense"] == "max" else "value"
        assert f["passed"] == r["passed"], k
        assert abs(f[measured] - r[measured]) <= 1e-3 * r["threshold"], k


def test_a_broken_weak_form_fails_the_suite(tmp_path, monkeypatch):
    """alpha1 replaced by 1 in the FE weak form (the theory keeps the true one)."""
    original = SliceFE.__init__

    def broken(self, case, alpha1=None):
        original(self, case, alpha1=1.0)

    monkeypatch.setattr(SliceFE, "__init__", broken)
    passed, _, failed = run_suite(tmp_path / "v", quick=True,
                                     checks=("elastic", "plastic", "cone"), quiet=True)
    assert not passed
    assert any(f.startswith("2 elastic") for f in failed)
    assert any(f.startswith("3 elasto-plastic") for f in failed)
    assert any(f.startswith("9 conical") for f in failed)
    data = json.loads((tmp_path / "v" / "verification.json").read_text())
    assert data["passed"] is False
    assert "**FAILED**" in (tmp_path / "v" / "report.md").read_text()


def _copy_verification(tmp_path):
    vdir = tmp_path / "verification"
    shutil.copytree(VERIFICATION_DIR, vdir)
    return vdir


def test_a_tightened_threshold_fails_with_exit_1(tmp_path):
    vdir = _copy_verification(tmp_path)
    t = vdir / "thresholds.toml"
    t.write_text(t.read_text().replace("limit_stress = { limit = 1e-10",
                                       "limit_stress = { limit = 1e-17"))
    r = cli("verify", "--only", "constitutive", "--verification-dir", vdir, "--out",
            tmp_path / "v", "--quiet")
    assert r.returncode == 1
    assert "FAILED" in r.stderr and "failed: 1 constitutive law" in r.stderr


@pytest.mark.parametrize("args,message", [
    (["--only", "speed"], "--only 'speed' is not one of constitutive"),
    (["--verification-dir", "nowhere"], "has no thresholds.toml"),
])
def test_bad_verify_arguments_are_one_line_exit_2(tmp_path, args, message):
    r = cli("verify", *args, "--out", tmp_path / "v")
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [r.stderr.strip()]
    assert message in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "v").exists()


def test_a_threshold_without_its_reason_is_refused(tmp_path):
    vdir = _copy_verification(tmp_path)
    t = vdir / "thresholds.toml"
    text = t.read_text()
    start = text.index("limit_stress = {")
    end = text.index("\n", start)
    t.write_text(text[:start] + 'limit_stress = { limit = 1e-10, sense = "max" }' + text[end:])
    out = tmp_path / "v"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    r = cli("verify", "--only", "constitutive", "--verification-dir", vdir, "--out", out,
            "--force")
    assert r.returncode == 2
    assert "[constitutive] limit_stress needs limit, sense and why" in r.stderr
    assert (out / "keep.txt").read_text() == "mine"
    assert Path(out / "report.md").exists() is False


def test_the_only_option_names_every_check():
    from fem_hopper.cli import build_parser
    from fem_hopper.verify.suite import CHECKS
    verify = build_parser()._subparsers._group_actions[0].choices["verify"]
    only = next(a for a in verify._actions if a.dest == "only").help
    assert only.split("subset of: ")[1].split(", ") == list(CHECKS)
