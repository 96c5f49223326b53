"""Check 2: the elastic 1D FE (yield disabled) against the closed form.

Filling (w(1) = 0) and discharge to u1_bar = 1.5 for each paper case, on four
meshes of (N - 1) * (2.5, 5, 10, 20) P2 elements (h = 0.4 down to 0.05).
Errors are maxima over the quadrature points, relative to max |theory|.
"""

from __future__ import annotations

from .common import fe_run, observed_order, paper_case, profile_errors
from .rows import COMPARISON_FAILURES, Recorder

MESH_FACTORS = (2.5, 5, 10, 20)
QUANTITIES = ("sigma_z", "sigma_x", "sigma_n", "w")
U1 = 1.5


def elastic_errors(cases_dir, name):
    """{(stage, quantity): [error per mesh]} and the element sizes."""
    errs, hs = {}, []
    for f in MESH_FACTORS:
        base = paper_case(cases_dir, name)
        n = round(f * (base.N - 1))
        case = paper_case(cases_dir, name, kind="1d", plasticity=False, elements=n,
                          u1_bar_max=U1, discharge_steps=1, record=(U1,))
        states = [s for s, r in fe_run(case) if r]
        hs.append((case.N - 1) / n)
        for stage, st in (("filling", states[0]), (f"discharge u1_bar = {U1:g}", states[1])):
            e, _ = profile_errors(case, st)
            for q in QUANTITIES:
                errs.setdefault((stage, q), []).append(e[q])
    return errs, hs


def check_elastic(thresholds, cases_dir, cases):
    rec = Recorder("2 elastic 1D FE vs closed form", thresholds)
    curves = {}
    for name in cases:
        try:
            errs, hs = elastic_errors(cases_dir, name)
        except COMPARISON_FAILURES as exc:
            rec.failed(name, exc)
            continue
        curves[name] = (hs, errs)
        for (stage, q), e in errs.items():
            kind = "w" if q == "w" else "stress"
            rec.add(name, f"{q} max rel. error, {stage}", e[-1], 0.0,
                    f"elastic.{kind}_error", error=e[-1])
            rec.add(name, f"{q} order, {stage}", observed_order(hs, e), 0.0,
                    f"elastic.{kind}_order")
    return rec, curves
