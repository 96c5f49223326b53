"""Check 3: the elasto-plastic 1D FE against the slice theory, with mesh refinement.

For each paper case (phi = 30 deg, psi = 0) the FE records the end of filling,
a stage-1 state, three stage-2 states (xi at 25, 50 and 75 % of stage 2, from
the theory) and a stage-3 state, on four meshes of (N - 1) * (5, 10, 20, 40)
P2 elements (h = 0.2 down to 0.025).
"""

from __future__ import annotations

import numpy as np

from ..post.estimators import u1_first_passive
from ..theory.model import key_results
from ..theory.slice_theory import SliceTheory
from .common import fe_run, observed_order, paper_case, profile_errors
from .rows import COMPARISON_FAILURES, Recorder

MESH_FACTORS = (5, 10, 20, 40)
XI_FRACTIONS = (0.25, 0.5, 0.75)


def record_points(th, kr):
    """(label, u1_bar) of the recorded discharge states, all placed by the theory."""
    pts = [("stage 1", 0.5 * th.u1_first_passive), ("stage 1, late", 0.9 * th.u1_first_passive),
           ("outlet yield onset", th.u1_first_passive)]
    for f in XI_FRACTIONS:
        xi = 1 + f * (th.xi_fully_passive - 1)
        pts.append((f"stage 2, xi = {xi:.3f}", th.u1_of_xi(xi)))
    pts.append(("peak wall pressure", kr["u1_bar_at_sigma_n_peak"]))
    pts.append(("stage 3", 1.1 * th.u1_fully_passive))
    return sorted(pts, key=lambda p: p[1])


def max_gap(k, sigma_z, sigma_x):
    """Largest normalised yield gap (k sigma_z - sigma_x)/(k sigma_z) (the free surface left out)."""
    return float(np.max((k * sigma_z[:-1] - sigma_x[:-1]) / (k * sigma_z[:-1])))


def u1_fully_passive(k, samples):
    """u1 where the elastic zone vanishes. Its largest yield gap shrinks like the
    square of its length, so linearly in u1: the root of a quadratic fitted to
    the last three stage-2 samples (u1, sigma_z, sigma_x)."""
    if len(samples) < 3:
        return float("nan")
    u = np.array([x[0] for x in samples[-3:]])
    g = np.array([max_gap(k, x[1], x[2]) for x in samples[-3:]])
    roots = np.roots(np.polyfit(u, g, 2))
    roots = roots[np.isreal(roots)].real
    return float(roots[np.argmin(np.abs(roots - u[-1]))]) if roots.size else float("nan")


def theory_samples(th, us, n=4001):
    """The same samples from the slice theory (for the estimators' own bias)."""
    out = []
    for u in us:
        snap = th.snapshot(u)
        z = snap.points(n)
        p = snap.evaluate(z)
        out.append((u, z, p["sigma_z"], p["sigma_x"]))
    return out


def kink(state, skip=1):
    """The FE's own interface xi and wall-pressure peak there, reconstructed.

    In stage 2 sigma_x has a kink at xi, inside some element, so the largest
    quadrature-point value underestimates the peak by O(h). Lines through two
    quadrature points on each side, ``skip`` points away from the zone change
    (clear of the cut element), meet at (xi, sigma_x(xi)) to O(h^2).
    """
    zone, z, s = np.asarray(state.zone), state.z_bar, state.sigma_x_bar
    change = np.flatnonzero(zone != "passive")
    if change.size == 0 or change[0] - skip - 2 < 0 or change[0] + skip + 2 > len(z):
        return float("nan"), float("nan")
    i = int(change[0]) - 1
    a, b = [i - skip - 1, i - skip], [i + 1 + skip, i + 2 + skip]
    pa, pb = np.polyfit(z[a], s[a], 1), np.polyfit(z[b], s[b], 1)
    zk = (pb[1] - pa[1]) / (pa[0] - pb[0])
    return float(zk), float(np.polyval(pa, zk))


def overpressures(case, states, peak_state):
    """Local and global overpressure and the peak sigma_n_bar over the discharge.

    The passive reference is the FE's own last (fully passive) state; the top
    quadrature point is left out of the local ratio, as sigma_n -> 0 there. The
    peak is reconstructed at the kink of the state recorded at the theory's
    peak (the peak is flat in u1 there).
    """
    passive = states[-1].sigma_x_bar
    dis = [s for s in states if s.stage != "filling"]
    local = max(float(np.max(s.sigma_x_bar[:-1] / passive[:-1])) for s in dis)
    _, peak = kink(peak_state)
    return local, peak / float(np.max(passive)), case.wall_factor * peak


class _Mesh:
    """What one FE run on one mesh yields for the comparison."""

    def __init__(self, case, th, labels):
        run = fe_run(case)
        states = [s for s, _ in run]
        rec = [s for s, r in run if r]
        k = case.k
        self.h = (case.N - 1) / case.elements
        self.states, self.recorded, self.labels = states, rec, ["filling"] + labels
        self.errors = [profile_errors(case, s, th)[0]["sigma_n"] for s in rec]
        self.eta = rec[0].eta_bar
        self.xi = [s.xi_bar for s, lab in zip(rec, self.labels) if lab.startswith("stage 2")]
        s1 = [(s.u1_bar, s.z_bar, s.sigma_z_bar, s.sigma_x_bar) for s in states
              if s.stage == "discharge-1"]
        s2 = [(s.u1_bar, s.sigma_z_bar, s.sigma_x_bar) for s in states
              if s.stage == "discharge-2"]
        self.u1_first = u1_first_passive(k, s1)
        self.u1_full = u1_fully_passive(k, s2)
        # the same estimators on the theory at the same u1: their bias, without FE error
        t1 = theory_samples(th, [x[0] for x in s1[-2:]])
        t2 = [(u, sz, sx) for u, _, sz, sx in theory_samples(th, [x[0] for x in s2[-3:]])]
        self.u1_first_th, self.u1_full_th = u1_first_passive(k, t1), u1_fully_passive(k, t2)
        peak_state = rec[self.labels.index("peak wall pressure")]
        self.local, self.glob, self.peak = overpressures(case, states, peak_state)
        self.xi_peak = kink(peak_state)[0]
        self.iterations = np.array([s.iterations for s in states])


def check_plastic(thresholds, cases_dir, cases, figures):
    """Rows of check 3 and the runs (for checks 4 and the figures)."""
    rec = Recorder("3 elasto-plastic 1D FE vs slice theory", thresholds)
    runs = {}
    for name in cases:
        base = paper_case(cases_dir, name)
        th = SliceTheory.from_case(base)
        kr = key_results(base)
        pts = record_points(th, kr)
        meshes = []
        try:
            for f in MESH_FACTORS:
                case = paper_case(cases_dir, name, kind="1d",
                                  elements=round(f * (base.N - 1)),
                                  u1_bar_max=1.2 * th.u1_fully_passive, discharge_steps=200,
                                  record=tuple(sorted(u for _, u in pts)))
                meshes.append(_Mesh(case, th, [lab for lab, _ in pts]))
        except COMPARISON_FAILURES as exc:
            rec.failed(name, exc)
            continue
        runs[name] = (case, th, meshes)
        _rows(rec, name, th, kr, meshes)
        figures(name, case, th, kr, meshes)
    return rec, runs


def _rows(rec, name, th, kr, meshes):
    fine = meshes[-1]
    hs = [m.h for m in meshes]
    for i, label in enumerate(fine.labels):
        errs = [m.errors[i] for m in meshes]
        rec.add(name, f"sigma_n max rel. error, {label}", errs[-1], 0.0,
                "plastic.sigma_n_error", error=errs[-1])
        rec.add(name, f"sigma_n order, {label}", observed_order(hs, errs), 0.0,
                "plastic.sigma_n_order")
    # interfaces: error in elements of the finest mesh
    rec.add(name, "eta at end of filling [elements]", fine.eta, th.eta_filling,
            "plastic.interface", error=abs(fine.eta - th.eta_filling) / fine.h)
    xis = [1 + f * (th.xi_fully_passive - 1) for f in XI_FRACTIONS]
    for x_fe, x_th in zip(fine.xi, xis):
        rec.add(name, f"xi at stage 2, xi = {x_th:.3f} [elements]", x_fe, x_th,
                "plastic.interface", error=abs(x_fe - x_th) / fine.h)
    vals = [m.xi_peak for m in meshes]
    rec.add(name, "xi at the peak, reconstructed from the kink [elements]", vals[-1],
            kr["xi_bar_at_sigma_n_peak"], "plastic.interface",
            error=abs(vals[-1] - kr["xi_bar_at_sigma_n_peak"]) / fine.h)
    errs = [abs(v - kr["xi_bar_at_sigma_n_peak"]) for v in vals]
    rec.add(name, "xi at the peak, reconstructed: order", observed_order(hs, errs), 0.0,
            "plastic.xi_peak_order")
    for attr, ref, key in (("u1_first", th.u1_first_passive, "u1_first_passive"),
                           ("u1_full", th.u1_fully_passive, "u1_fully_passive")):
        vals = [getattr(m, attr) for m in meshes]
        rec.add(name, key.replace("_", " "), vals[-1], ref, f"plastic.{key}")
        # order of the FE part of the error: estimator on FE against estimator on theory
        errs = [abs(getattr(m, attr) - getattr(m, attr + "_th")) / ref for m in meshes]
        rec.add(name, f"{key.replace('_', ' ')} order (FE part)", observed_order(hs, errs),
                0.0, f"plastic.{key}_order")
    for attr, ref, key in (("local", kr["overpressure_local"], "overpressure_local"),
                           ("glob", kr["overpressure_global"], "overpressure_global"),
                           ("peak", kr["sigma_n_bar_peak"], "sigma_n_peak")):
        vals = [getattr(m, attr) for m in meshes]
        rec.add(name, key.replace("_", " "), vals[-1], ref, f"plastic.{key}")
        errs = [abs(v - ref) / abs(ref) for v in vals]
        rec.add(name, f"{key.replace('_', ' ')} order", observed_order(hs, errs), 0.0,
                f"plastic.{key}_order")
