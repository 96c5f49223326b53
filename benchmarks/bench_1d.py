"""Speed of the 1D model and the slice theory on the seed case (not a test).

Seed case theta_w = 15 deg, N = 15, 400 P2 elements, 5 filling and 200 discharge
increments to u1_bar = 300. Prints the solve time (imports and set-up excluded),
Newton iterations per increment, the residual sequence of one plastic increment,
and the time of a full slice-theory discharge sweep.

    python benchmarks/bench_1d.py
"""

import time
from pathlib import Path

import numpy as np

from fem_hopper.case import load_case
from fem_hopper.model1d import SliceFE
from fem_hopper.solver import Settings, loading_programme, run_increments
from fem_hopper.theory.slice_theory import SliceTheory

CASE = Path(__file__).resolve().parent.parent / "examples" / "seed.toml"


def bench_fe(case, repeats=3):
    best, states = float("inf"), None
    for _ in range(repeats):
        model = SliceFE(case)
        targets = loading_programme(case)
        t0 = time.perf_counter()
        run = list(run_increments(model, targets, Settings.of(case)))
        best = min(best, time.perf_counter() - t0)
        states = run
    return best, states


def bench_theory(case, repeats=3):
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        th = SliceTheory.from_case(case)
        for u in case.discharge_schedule():
            th.snapshot(float(u))
        best = min(best, time.perf_counter() - t0)
    return best


def main():
    case = load_case(CASE)
    t, run = bench_fe(case)
    its = np.array([s.iterations for s, _, _ in run])
    cuts = sum(c for _, _, c in run)
    print(f"1D FE seed case: {len(run)} increments, solve {t:.3f} s (best of 3)")
    print(f"  Newton iterations per increment: mean {its.mean():.2f}, max {its.max()}, "
          f"cut-backs {cuts}")
    plastic = [s for s, _, _ in run if s.stage == "discharge-2" and s.iterations >= 2]
    if plastic:
        s = plastic[0]
        seq = ", ".join(f"{r:.2e}" for r in s.residuals)
        print(f"  residual sequence, step {s.step} (u1_bar = {s.u1_bar:g}, stage 2): {seq}")
    print(f"slice theory discharge sweep ({len(case.discharge_schedule())} states): "
          f"{bench_theory(case):.3f} s")


if __name__ == "__main__":
    main()
