"""Helpers shared by the 1D checks: the paper cases, FE runs, profile errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..case import case_from_dict, load_case, with_overrides
from ..run import run
from ..theory.slice_theory import SliceTheory

PAPER_CASES = [f"seed_t{t}_N{n}" for t in (15, 30) for n in (5, 10, 15)]
QUICK_CASES = ["seed_t15_N15", "seed_t30_N5"]


def paper_case(cases_dir, name, **changes):
    return with_overrides(load_case(Path(cases_dir) / f"{name}.toml"), **changes)


def hopper_case(theta_w, mu, phi, nu, N, shape="wedge", **tables):
    """A normalised hopper of ``shape`` (gamma = E = z1 = 1, z2 = N), psi = c = 0;
    ``tables`` add whole case tables (``discharge``, ``model``)."""
    return case_from_dict({
        "hopper": {"shape": shape, "theta_w": theta_w, "wall_friction": mu, "z1": 1.0,
                   "z2": N},
        "material": {"E": 1.0, "nu": nu, "phi": phi, "psi": 0.0, "c": 0.0, "gamma": 1.0},
        **tables})


def fe_run(case, model=None):
    """All converged increments of the 1D model: list of (State, recorded)."""
    return [(s, rec) for s, rec, _ in run(with_overrides(case, kind="1d"), model)]


def recorded(run):
    return [s for s, rec in run if rec]


def profile_errors(case, state, theory=None):
    """Max errors of sigma_z, sigma_x, sigma_n, w against the theory, relative to max|theory|."""
    th = SliceTheory.from_case(case) if theory is None else theory
    ref = th.snapshot(state.u1_bar).evaluate(state.z_bar)
    out = {}
    for name, fe, r in (("sigma_z", state.sigma_z_bar, ref["sigma_z"]),
                        ("sigma_x", state.sigma_x_bar, ref["sigma_x"]),
                        ("w", state.w_bar, ref["u"])):
        out[name] = float(np.abs(fe - r).max() / np.abs(r).max())
    # sigma_n = wall_factor * sigma_x: the same relative error, reported by its name
    out["sigma_n"] = out["sigma_x"]
    return out, ref


def observed_order(h, err):
    """Least-squares slope of log(err) against log(h)."""
    h, err = np.asarray(h, float), np.asarray(err, float)
    ok = err > 0
    if ok.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(h[ok]), np.log(err[ok]), 1)[0])
