"""The untuned sample (verification/untuned_2d.py): cases drawn where the driver was
not tuned, run with default settings. The draws must cover what the script's
docstring says they cover, and the README's table must be the shipped CSV's."""

import math
import sys

import numpy as np
from conftest import ROOT

from fem_hopper.case import case_from_dict
from fem_hopper.run import check_case

sys.path.insert(0, str(ROOT / "verification"))
import grid_2d
import untuned_2d

UNTUNED_CSV = ROOT / "verification" / "untuned_2d.csv"


def test_the_draws_span_the_stated_ranges_and_are_valid_cases():
    rng = np.random.default_rng(0)
    draws = [untuned_2d.draw(rng, i) for i in range(400)]
    cases = [case_from_dict(d) for d, _ in draws]
    for case in cases:
        check_case(case)    # every draw is a 2D case the CLI accepts
        assert 10 <= case.theta_w <= 35 and 25 <= case.phi <= 45
        assert 0 <= case.psi <= min(15, case.phi - 20)
        assert 3 <= case.z2 / case.z1 <= 16 and 2e6 <= case.E <= 5e7
        if case.wall_law == "full":
            assert 8 <= case.wall_friction <= case.phi - 3
        else:
            assert case.wall_friction == case.phi
        assert case.c <= 0.05 * case.gamma * case.z1
    n = len(cases)
    # each stated share, from 400 draws (seeded, so deterministic): a binomial's sigma
    # is at most 0.025 (p = 1/2), and 0.087 is 3.5 of it: a wrong share of 1/10 fails
    shares = {"full wall": (sum(c.wall_law == "full" for c in cases) / n, 2 / 3),
              "psi = 0": (sum(c.psi == 0 for c in cases) / n, 1 / 3),
              "c = 0": (sum(c.c == 0 for c in cases) / n, 3 / 4),
              "schema's discharge": (sum(c.discharge_steps == 200 and c.u1_bar_max == 300
                                         for c in cases) / n, 1 / 2),
              "default mesh": (sum(h is None for _, h in draws) / n, 3 / 4)}
    for name, (seen, stated) in shares.items():
        assert abs(seen - stated) < 0.087, name
    # a finer mesh is the default size over 1.5-3
    for case, (_, h) in zip(cases, draws):
        if h is not None:
            ratio = (case.z2 - case.z1) / 24 / h
            assert 1.5 <= ratio <= 3.0 and math.isfinite(ratio)


def test_the_draws_are_the_seeds():
    a, b = untuned_2d.jobs(6, 17), untuned_2d.jobs(6, 17)
    assert [j[1] for j in a] == [j[1] for j in b]
    assert [j[1] for j in a] != [j[1] for j in untuned_2d.jobs(6, 18)]


def test_the_readme_table_is_the_shipped_csv():
    rows = grid_2d.read_rows(UNTUNED_CSV)
    assert len(rows) == 24
    assert untuned_2d.summary_table(rows) in (ROOT / "README.md").read_text()


def test_what_the_readme_says_of_the_sample_is_what_it_measured():
    rows = grid_2d.read_rows(UNTUNED_CSV)

    def f(r, k):
        return float(r[k])

    half = [r for r in rows if r["half_segment_over_peak_wall_force"]]
    over = [r for r in half if f(r, "half_segment_over_peak_wall_force") >= 0.01]
    noisy = sum(f(r, "control_segment_over_peak_wall_force") >= 0.01 for r in over)
    flat = " ".join((ROOT / "README.md").read_text().split())
    done = sum(r["completed"] == "True" for r in rows)
    assert f"**All {done} fill and discharge to their end by default**" in flat
    assert done == len(rows)
    assert (f"on {len(over)} of the {len(half)} cases it was run on** (case 0 skipped: "
            f"`--half-within`, 600 s), up to "
            f"{100 * max(f(r, 'half_segment_over_peak_wall_force') for r in half):.2f} %, and "
            f"the total by up to "
            f"{100 * max(f(r, 'half_total_over_peak_wall_force') for r in half):.2f} %") in flat
    assert f"On {noisy} of the {len(over)} the 1 % control alone" in flat
    assert [r["case"] for r in rows if not r["half_segment_over_peak_wall_force"]] == ["0"]
    assert min(f(r, "sigma_n_min_bar") for r in rows) >= -1e-3   # the wall never pulls
