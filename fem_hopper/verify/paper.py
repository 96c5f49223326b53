"""Check 6: the paper's own numbers (Figs 8-9 captions), through the command line.

``fem-hopper run`` is called on ``verification/cases/paper_fig8_9_t{15,30}.toml``
(N = 5, z1 = 0.1 m, gamma = E = 1: the paper's units) for the theory and the 1D
FE, and sigma_z at the outlet is read back from ``profiles.csv``. The values
quoted in ``fem_hopper/verify/data/paper_caption.toml`` are compared in units of their
last digit.
"""

from __future__ import annotations

import csv
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from ..case import load_case
from ..theory.slice_theory import SliceTheory
from .rows import Recorder

KEYS = ("filling", "X_0_001", "X_0_005", "X_0_007")


def run_cli(case_path, model, out):
    """``fem-hopper run`` in a subprocess; raises if it does not exit 0."""
    r = subprocess.run([sys.executable, "-m", "fem_hopper", "run", str(case_path), "--model",
                        model, "--out", str(out), "--force", "--quiet"],
                       capture_output=True, text=True, check=False)
    if r.returncode != 0:
        raise RuntimeError(f"fem-hopper run {case_path} --model {model} failed: "
                           f"{r.stderr.strip()}")
    return out


def outlet_sigma_z(out):
    """sigma_z [Pa] at z = z1 of each recorded state, filling first.

    The theory writes z = z1 itself; the FE starts at its first quadrature
    point, so the two lowest points are extrapolated linearly to z1.
    """
    with open(Path(out) / "profiles.csv") as f:
        rows = list(csv.DictReader(f))
    steps = sorted({int(r["step"]) for r in rows})
    vals = []
    for st in steps:
        pts = [(float(r["z_bar"]), float(r["sigma_z"])) for r in rows if int(r["step"]) == st]
        (z0, s0), (z1, s1) = pts[0], pts[1]
        vals.append(s0 + (1.0 - z0) * (s1 - s0) / (z1 - z0))
    return vals


def elastic_bottom_extrapolation(th, u1_bar):
    """The two-zone (elastic outlet) solution continued past the outlet's yield.

    This is what the paper's caption value at theta_w = 15 deg, X = 0.007 is:
    eta from u^E(1; eta) = u1 below eta at first passive yield. Returns
    (sigma_z(1), sigma_x(1)) in normalised units.
    """
    eta = brentq(lambda e: float(th.elastic_below(e).u(1.0)) - u1_bar,
                 0.5 * (1 + th.eta_first_passive), th.eta_first_passive, xtol=1e-13)
    e = th.elastic_below(eta)
    return float(e.sigma_z(1.0)), float(e.sigma_x(1.0))


def check_paper(thresholds, cases_dir, workdir, with_fe=True):
    rec = Recorder("6 the paper's own numbers (Figs 8-9, paper units)", thresholds)
    cases_dir = Path(cases_dir)
    caption = tomllib.loads((cases_dir.parent / "paper_caption.toml").read_text())
    for t in (15, 30):
        path = cases_dir / f"paper_fig8_9_t{t}.toml"
        quoted = caption[f"t{t}"]
        case = load_case(path)
        th_vals = outlet_sigma_z(run_cli(path, "theory", Path(workdir) / f"theory_t{t}"))
        fe_vals = (outlet_sigma_z(run_cli(path, "1d", Path(workdir) / f"fe_t{t}"))
                   if with_fe else [np.nan] * len(th_vals))
        label = f"theta_w = {t} deg"
        for key, ours, fe in zip(KEYS, th_vals, fe_vals):
            q = quoted[key]
            what = "filling" if key == "filling" else "X = " + key[2:].replace("_", ".")
            rec.add(label, f"theory sigma_z(z1), {what}, vs the reference [last digits]",
                    ours, q["reference"], "paper.digits",
                    error=abs(ours - q["reference"]) / q["digit"])
            if "extrapolated" not in q:
                rec.add(label, f"theory sigma_z(z1), {what}, vs the paper's caption "
                        "[last digits]", ours, q["paper"], "paper.caption_digits",
                        error=abs(ours - q["paper"]) / q["digit_paper"])
            if with_fe:
                rec.add(label, f"1D FE sigma_z(z1), {what}, vs theory", fe, ours,
                        "paper.fe_vs_theory")
        if "onset_X" in quoted:
            _extrapolated(rec, label, case, quoted)
    return rec


def _extrapolated(rec, label, case, quoted):
    """Why the 15 deg, X = 0.007 caption value differs from ours."""
    th = SliceTheory.from_case(case)
    x_star = th.u1_first_passive / (100 * (1 - case.nu ** 2))
    rec.add(label, "outlet yield onset X* (u1 = (1 - nu^2) X) [last digits]", x_star,
            quoted["onset_X"]["reference"], "paper.digits",
            error=abs(x_star - quoted["onset_X"]["reference"]) / quoted["onset_X"]["digit"])
    q = quoted["X_0_007"]
    u1_bar = 100 * (1 - case.nu ** 2) * 0.007
    sz, sx = elastic_bottom_extrapolation(th, u1_bar)
    sz_pa = sz * case.stress_scale
    rec.add(label, "elastic-bottom extrapolation at X = 0.007 vs the paper's caption "
            "[last digits]", sz_pa, q["paper"], "paper.caption_digits",
            error=abs(sz_pa - q["paper"]) / q["digit_paper"])
    rec.add(label, "elastic-bottom extrapolation at X = 0.007 vs the reference [last digits]",
            sz_pa, q["extrapolated"], "paper.digits",
            error=abs(sz_pa - q["extrapolated"]) / q["digit"])
    # it is inadmissible: sigma_x exceeds the passive limit k sigma_z at the outlet
    rec.add(label, "that extrapolation's outlet sigma_x / (k sigma_z) (> 1: violates yield)",
            sx / (case.k * sz), 1.0, "paper.violation")
    rec.notes.append(
        f"{label}: X = 0.007 lies past the outlet's yield onset X* = {x_star:.5f}. The "
        f"paper's caption value {q['paper']} is the elastic-bottom solution continued past "
        f"X* ({sz_pa:.5f} here), whose outlet stress violates the yield condition "
        f"(sigma_x = {sx / (case.k * sz):.3f} k sigma_z). The admissible three-zone value "
        f"is {q['reference']} (ours above).")
