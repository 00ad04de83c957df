"""Where an SCvx iteration's time goes: QP solves, corrections, propagations.

For each seed case solved with the study's options (``problems.rizvi2012.study``), counts
and times, over the whole solve (every grid of the grid continuation):

* the QP solves, split into each iteration's first subproblem and its second-order
  corrections, and by who solved them (Clarabel, or the working-set method of
  ``convex/active_set.py``);
* the state propagations (``transcription.discretize.propagate_stages``: trial points,
  corrections, backtracking) and the linearizations;
* the ratio ``rho`` of each iteration's first step, before any correction, and after the
  last correction kept: how far the linear model of the dynamics is from the nonlinear
  defects the exact penalty counts.

The counts come from wrapping those functions for the run (as ``corrections.py`` does), so
the solve itself is unchanged. Run:

    python benchmarks/iteration_profile.py [--cases WB_inf WR_inf] [--nodes 100]
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from seed_cases import FEASIBLE  # noqa: E402

from problems.rizvi2012.cases import CASES  # noqa: E402
from problems.rizvi2012.study import solve_case  # noqa: E402
from scvx_reentry.scvx import loop  # noqa: E402

# the modules (the package re-exports functions of the same names)
discretize = importlib.import_module("scvx_reentry.transcription.discretize")
linearize = importlib.import_module("scvx_reentry.transcription.linearize")


class _Tally:
    """Calls and seconds of the wrapped functions during one solve."""

    def __init__(self):
        self.qp = []  # (first subproblem or correction, method, seconds in the QP solvers)
        self.raw_rho = []  # the ratio of each iteration's first step, before corrections
        self.awaiting = False  # an iteration's first subproblem was solved, no ratio yet
        self.calls = {"propagation": [], "linearization": []}

    def timed(self, name, fun):
        def wrapped(*args, **kwargs):
            t0 = time.perf_counter()
            out = fun(*args, **kwargs)
            self.calls[name].append(time.perf_counter() - t0)
            return out
        return wrapped


def profile(case, nodes: int) -> tuple[object, _Tally]:
    """Solve ``case`` on ``nodes`` nodes with the wrappers in place."""
    tally = _Tally()
    originals = (loop._Loop._solve_subproblem, loop.ratio, linearize.propagate_stages,
                 discretize.propagate_stages, loop.linearize)

    def solve_subproblem(self, settings, correction=False, hot_start=False):
        res = originals[0](self, settings, correction=correction, hot_start=hot_start)
        tally.qp.append(("correction" if correction else "first", res.method,
                         res.solve_time))
        tally.awaiting = not correction
        return res

    def ratio(actual, predicted, reference):
        value = originals[1](actual, predicted, reference)
        if tally.awaiting:  # the first ratio after an iteration's first subproblem
            tally.raw_rho.append(value)
            tally.awaiting = False
        return value

    loop._Loop._solve_subproblem = solve_subproblem
    loop.ratio = ratio
    linearize.propagate_stages = tally.timed("propagation", originals[2])
    discretize.propagate_stages = tally.timed("propagation", originals[3])
    loop.linearize = tally.timed("linearization", originals[4])
    try:
        sol, _ = solve_case(case, nodes=nodes)
    finally:
        (loop._Loop._solve_subproblem, loop.ratio, linearize.propagate_stages,
         discretize.propagate_stages, loop.linearize) = originals
    return sol, tally


def report(case, nodes: int) -> str:
    sol, t = profile(case, nodes)
    its = sol.iterations
    first = [q for q in t.qp if q[0] == "first"]
    corr = [q for q in t.qp if q[0] == "correction"]
    clarabel = [q[2] for q in t.qp if q[1] == "clarabel"]
    working = [q[2] for q in t.qp if q[1] == "active-set"]
    prop, lin = t.calls["propagation"], t.calls["linearization"]
    corrected = [r for r in sol.history if r.corrected]
    raw = np.array([v for v in t.raw_rho if np.isfinite(v)])
    after = np.array([r.rho for r in corrected if np.isfinite(r.rho)])

    def q(a, p):
        return float(np.percentile(a, p)) if a.size else float("nan")

    return (f"| {case.name} | {nodes} | {its} | {sol.timing['total_s']:.2f} | "
            f"{len(first)} + {len(corr)} ({len(corr) / its:.1f} per iteration) | "
            f"{len(clarabel)}, {1e3 * np.mean(clarabel) if clarabel else 0:.1f} ms | "
            f"{len(working)}, {1e3 * np.mean(working) if working else 0:.2f} ms | "
            f"{len(prop)}, {1e3 * np.mean(prop):.2f} ms | {len(lin)}, {1e3 * np.mean(lin):.2f} ms | "
            f"{q(raw, 50):.3g} ({q(raw, 10):.3g} to {q(raw, 90):.3g}) | "
            f"{len(corrected)}, {q(after, 50):.2f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=list(FEASIBLE))
    ap.add_argument("--nodes", type=int, nargs="+", default=[100])
    args = ap.parse_args()
    by_name = {c.name: c for c in CASES}
    print("| case | N | iterations | solve [s] | QP solves: first + corrections | Clarabel "
          "calls, mean | working-set solves, mean | propagations, mean | linearizations, "
          "mean | rho of the first step, median (10th to 90th percentile) | corrected "
          "iterations, median rho after |")
    print("|---|---:|---:|---:|---|---|---|---|---|---|---|")
    for nodes in args.nodes:
        for name in args.cases:
            print(report(by_name[name], nodes), flush=True)


if __name__ == "__main__":
    main()
