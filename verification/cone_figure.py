"""The results page's cone figure: the switch in a cone beside the wedge of the same angles.

The hopper of ``examples/cone_sand.toml`` (theta_w = 20 deg, mu = 20 deg, phi = 35
deg, nu = 0.3, N = 7) as a plane wedge and as a cone, by the slice theory. Left: the
wall pressure at the end of filling, at the state of the peak and fully passive.
Right: the largest wall pressure over the height against the outlet displacement,
from filling to the fully passive state: the peak above the steady value, in each
shape.

    python verification/cone_figure.py --out docs/figures/cone_vs_wedge.png

Normalised units (sigma_bar = sigma/(gamma z1), u1_bar = E u1/(gamma z1^2)),
compression positive.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from fem_hopper.theory.model import key_results, state_of
from fem_hopper.theory.slice_theory import SliceTheory
from fem_hopper.verify.common import hopper_case

HOPPER = (20.0, 20.0, 35.0, 0.3, 7.0)
STYLE = {"wedge": "-", "cone": "--"}


def _profiles(ax, shape, case, th, t):
    states = [(0.0, "end of filling"),
              (t["u1_bar_at_sigma_n_peak"], "the peak"),
              (1.05 * th.u1_fully_passive, "fully passive")]
    for colour, (u1, label) in zip(("C0", "C3", "C2"), states):
        s = state_of(th, th.snapshot(u1), 0, 401)
        ax.plot(s.wall_pressure(case.wall_factor), s.z_bar, STYLE[shape], color=colour,
                label=f"{shape}, {label} (u1_bar = {u1:.3g})")


def _peak_history(ax, shape, case, th):
    u1 = np.concatenate([[0.0], np.geomspace(1e-2, 1.3 * th.u1_fully_passive, 120)])
    z = np.linspace(1.0, case.N, 401)
    peak = [case.wall_factor * float(np.max(th.snapshot(float(u)).evaluate(z)["sigma_x"]))
            for u in u1]
    ax.plot(u1[1:], peak[1:], STYLE[shape], color="k", label=f"{shape}")
    ax.axvline(th.u1_first_passive, ls=STYLE[shape], color="C1", lw=0.8)
    ax.axvline(th.u1_fully_passive, ls=STYLE[shape], color="C2", lw=0.8)


def draw(out: Path):
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 5.2))
    for shape in ("wedge", "cone"):
        case = hopper_case(*HOPPER, shape)
        th = SliceTheory.from_case(case)
        _profiles(left, shape, case, th, key_results(case))
        _peak_history(right, shape, case, th)
    left.set_xlabel("wall pressure sigma_n_bar, compression positive")
    left.set_ylabel("z_bar = z / z1 (up from the apex)")
    left.set_title("wall pressure: wedge (solid) and cone (dashed)\n"
                   "theta_w = mu = 20 deg, phi = 35 deg, N = 7, slice theory", fontsize=10)
    left.legend(fontsize=7, loc="upper right")
    right.set_xscale("log")
    right.set_xlabel("outlet displacement u1_bar (orange: the switch; green: fully "
                     "passive)", fontsize=9)
    right.set_ylabel("largest sigma_n_bar over the height")
    right.set_title("the switch's peak and the steady value", fontsize=10)
    right.legend(fontsize=8)
    for ax in (left, right):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("docs/figures/cone_vs_wedge.png"))
    draw(p.parse_args(argv).out)


if __name__ == "__main__":
    main()
