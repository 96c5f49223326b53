"""The robustness page's figure: how far the 2D segment forces are known.

Left: every default-mesh and h/2 row of the branch-noise record
(``verification/branch_noise.csv``), the largest change of a wall segment force when
the discharge viscosity is halved against the row's own branch noise (the larger of
its two controls, 1 % more viscosity and twice the discharge increments), both over
the row's peak wall force. A point below the diagonal is a half change that cannot be
told apart from the noise. Right: the h -> h/2 change of the same measure for the
half-fraction rows of ``verification/mesh_effect.csv`` against the same noise.

    python verification/robustness_figure.py --out docs/figures/robustness.png

Compression positive; forces normalised by gamma z1^2 (the ratios are unit-free).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

HERE = Path(__file__).resolve().parent


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _noise(r):
    """A branch-noise row's noise: the larger segment change of its two controls."""
    return max(float(r["plus1_segment"]), float(r["steps2_segment"]))


def _panel(ax, pairs, title, ylabel):
    """Scatter (noise, change) in per cent, by wall law, with the diagonal."""
    top = 1.1 * max(max(p[0], p[1]) for p in pairs) * 100
    for law, marker in (("full", "o"), ("regularised", "s")):
        pts = [(100 * n, 100 * c) for n, c, w in pairs if w == law]
        if pts:
            ax.scatter(*zip(*pts), marker=marker, s=22, alpha=0.75,
                       label=f"{law} wall ({len(pts)} rows)")
    ax.plot([0, top], [0, top], "k--", lw=1, label="change = branch noise")
    ax.set_xlim(0, top)
    ax.set_ylim(0, top)
    ax.set_aspect("equal")
    ax.set_xlabel("branch noise: the larger control's segment change\n"
                  "(% of the peak wall force)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)


def figure(noise_csv, mesh_csv, out):
    """Draw the two panels from the two records into ``out``."""
    noise = _rows(noise_csv)
    half = [(_noise(r), float(r["half_segment"]), r["wall_law"]) for r in noise
            if r["completed"] == "True" and r["half_segment"]]
    mesh = [(float(r["coarse_branch_noise"]), float(r["segment"]), r["wall_law"])
            for r in _rows(mesh_csv) if r["coarse_branch_noise"]]
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.2))
    _panel(axes[0], half, "half the discharge viscosity\n(grid rows, h and h/2 meshes)",
           "half-viscosity segment change (% of the peak wall force)")
    _panel(axes[1], mesh, "the default mesh h against h/2\n(half-fraction rows)",
           "h -> h/2 segment change (% of the peak wall force)")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", required=True, help="PNG file to write")
    p.add_argument("--noise", default=str(HERE / "branch_noise.csv"))
    p.add_argument("--mesh", default=str(HERE / "mesh_effect.csv"))
    a = p.parse_args(argv)
    figure(a.noise, a.mesh, a.out)


if __name__ == "__main__":
    main()
