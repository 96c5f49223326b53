"""The README's figure: the switch of the seed case, and the 1D slice against the 2D wedge.

Left: the slice theory's wall pressure of the seed case (theta_w = 15 deg, N = 15,
mu = phi = 30 deg) at the end of filling, at the switch (the outlet's first passive
yield), while the passive zone climbs (stage 2, up to its peak) and fully passive:
the peak at the moving interface xi stands above the steady passive value. Right: the
bundled comparison case (theta_w = 30, mu = 20, phi = 30 deg, N = 5) at its last
recorded state, the 1D slice's sigma_n against the 2D wedge's wall segment means (the
2D loads that converge with the mesh) and the radial stress field near the outlet.

    python verification/readme_figure.py --out docs/figures/switch_and_wedge.png

Normalised units (sigma_bar = sigma/(gamma z1)), compression positive.
"""

from __future__ import annotations

import argparse
from importlib.resources import files
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from fem_hopper.case import load_case, with_overrides
from fem_hopper.post.wall_forces import segment_mean_pressure
from fem_hopper.run import run
from fem_hopper.theory.model import state_of
from fem_hopper.theory.radial import radial_field
from fem_hopper.theory.slice_theory import SliceTheory


def _starter(name):
    """A starter case of the package (``fem-hopper init``'s)."""
    return load_case(Path(str(files("fem_hopper.starters").joinpath(name))))


def _seed_panel(ax):
    case = _starter("seed.toml")
    th = SliceTheory.from_case(case)
    peak_xi = 9.15
    u1s = [(0.0, "end of filling"), (th.u1_first_passive, "switch: outlet turns passive"),
           (float(th.u1_of_xi(3.0)), "passive zone up to xi = 3"),
           (float(th.u1_of_xi(peak_xi)), f"xi = {peak_xi}: the peak"),
           (1.02 * th.u1_fully_passive, "fully passive (steady)")]
    for i, (u1, label) in enumerate(u1s):
        s = state_of(th, th.snapshot(u1), i, 401)
        ax.plot(s.wall_pressure(case.wall_factor), s.z_bar,
                label=f"u1_bar = {u1:.3g}: {label}")
    ax.set_title("the switch: seed case, slice theory\n"
                 "(theta_w = 15 deg, N = 15, mu = phi = 30 deg)", fontsize=10)
    ax.set_xlabel("wall pressure sigma_n_bar, compression positive")
    ax.set_ylabel("z_bar = z / z1 (up from the apex)")
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(alpha=0.3)


def _last(case):
    state = None
    for s, recorded, _ in run(case):
        if recorded:
            state = s
    return state


def _wedge_panel(ax):
    case = _starter("compare.toml")
    one = _last(with_overrides(case, kind="1d"))
    two = _last(with_overrides(case, kind="2d"))
    ax.plot(one.wall_pressure(case.wall_factor), one.z_bar, "C0", lw=2,
            label="1D slice (vertical flow)")
    lo, hi, p = segment_mean_pressure(case, two)
    ax.plot(np.repeat(p, 2), np.column_stack([lo, hi]).ravel(), "C3", lw=2.2,
            label="2D wedge, wall segment means")
    radial = radial_field(case.theta_w, case.wall_friction, case.phi)
    z = np.linspace(1.0, 3.0, 20)
    ax.plot(radial.sigma_n_over_gamma_z * z, z, color="saddlebrown", ls=":", lw=2,
            label="radial stress field (near the outlet)")
    ax.set_title(f"1D slice against 2D wedge, u1_bar = {two.u1_bar:.4g}\n"
                 "(theta_w = 30, mu = 20, phi = 30 deg, N = 5)", fontsize=10)
    ax.set_xlabel("wall pressure sigma_n_bar, compression positive")
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(alpha=0.3)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="PNG file to write")
    a = p.parse_args(argv)
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 5.2))
    _seed_panel(left)
    _wedge_panel(right)
    fig.tight_layout()
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.out, dpi=100)
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
