"""The results page's cone figure: the switch in a cone beside the wedge of the same angles.

The hopper of ``examples/cone_sand.toml`` (theta_w = 20 deg, mu = 20 deg, phi = 35
deg, nu = 0.3, N = 7) as a plane wedge and as a cone, by the slice theory. Left: the
wall pressure at the end of filling, at the state of the peak and fully passive.
Middle: the largest wall pressure over the height against the outlet displacement,
from filling to the fully passive state: the peak above the steady value, in each
shape. Right: the 2D model (plane strain for the wedge, axisymmetric for the cone,
default settings) beside the theory, as wall segment means (the 2D wall pressure
that converges with the mesh), at the end of filling and at the end of a discharge
to 1.2 times the fully passive outlet displacement in ``--steps`` increments.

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

from fem_hopper.post.wall_forces import segment_mean_pressure
from fem_hopper.run import model_for, run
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


def _segments(ax, shape, th, steps):
    """The 2D run's and the theory's segment means at the end of filling and of the
    discharge, as steps against z_bar."""
    case = hopper_case(*HOPPER, shape, model={"kind": "2d"},
                       discharge={"u1_bar_max": 1.2 * th.u1_fully_passive, "steps": steps})
    fe = [s for s, _, _ in run(case, model_for(case)) if s.load_factor == 1.0]
    exact = {s.u1_bar: s for s, _, _ in run(hopper_case(*HOPPER, shape, discharge={
        "u1_bar_max": 1.2 * th.u1_fully_passive, "steps": steps}))}
    for colour, s in (("C0", fe[0]), ("C2", fe[-1])):
        for kind, state, lw in (("2D", s, 2.0), ("theory", exact[s.u1_bar], 0.9)):
            lo, hi, mean = segment_mean_pressure(case, state)
            # each segment's mean as a vertical line over its height, joined
            ax.plot(np.repeat(mean, 2), np.c_[lo, hi].ravel(), STYLE[shape], color=colour,
                    lw=lw, label=f"{shape} {kind}, u1_bar = {s.u1_bar:.3g}")


def draw(out: Path, steps: int = 60):
    fig, (left, right, seg) = plt.subplots(1, 3, figsize=(16, 5.2))
    for shape in ("wedge", "cone"):
        case = hopper_case(*HOPPER, shape)
        th = SliceTheory.from_case(case)
        _profiles(left, shape, case, th, key_results(case))
        _peak_history(right, shape, case, th)
        _segments(seg, shape, th, steps)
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
    seg.set_xlabel("wall segment mean sigma_n_bar (thick: 2D; thin: slice theory)")
    seg.set_ylabel("z_bar")
    seg.set_title("2D beside the theory: end of filling (blue), steady (green)",
                  fontsize=10)
    seg.legend(fontsize=6, loc="upper right")
    for ax in (left, right, seg):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("docs/figures/cone_vs_wedge.png"))
    p.add_argument("--steps", type=int, default=60,
                   help="the 2D runs' discharge increments (default 60)")
    a = p.parse_args(argv)
    draw(a.out, a.steps)


if __name__ == "__main__":
    main()
