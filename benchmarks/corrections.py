"""How the second-order corrections are solved: by the working set or by Clarabel.

For each case and grid size, solves the seed case with the study's options and counts the
outcomes of every working-set attempt (``convex/active_set.py``): solved after k changes
of the working set, or handed to Clarabel and why (``ActiveSetQP.refusal``). Run:

    python benchmarks/corrections.py [--cases WR_inf WB_1.5] [--nodes 100 400]
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from problems.rizvi2012.cases import CASES  # noqa: E402
from problems.rizvi2012.study import STUDY_OPTIONS, solve_case  # noqa: E402
from scvx_reentry.convex import active_set  # noqa: E402


def count_outcomes(case, nodes: int):
    """``(solution, Counter)`` of the working-set outcomes of one solve."""
    tally: collections.Counter = collections.Counter()
    original = active_set.ActiveSetQP.solve

    def counted(self, b):
        res = original(self, b)
        if res is not None:
            tally[f"solved after {res.iterations} changes"] += 1
        else:  # the kind of refusal, without its numbers
            tally["to Clarabel: " + active_set.ActiveSetQP.refusal_kind(self.refusal)] += 1
        return res

    active_set.ActiveSetQP.solve = counted
    try:
        # one grid (no grid continuation): the working set's record on that grid size
        sol, _ = solve_case(case, nodes, options=STUDY_OPTIONS.replace(grid_continuation=False))
    finally:
        active_set.ActiveSetQP.solve = original
    return sol, tally


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--cases", nargs="*", default=["WR_inf", "WB_1.5"])
    p.add_argument("--nodes", nargs="*", type=int, default=[100, 400])
    args = p.parse_args(argv)
    by_name = {c.name: c for c in CASES}
    for name in args.cases:
        for N in args.nodes:
            t0 = time.perf_counter()
            sol, tally = count_outcomes(by_name[name], N)
            attempts = sum(tally.values())
            solved = sum(v for k, v in tally.items() if k.startswith("solved"))
            qps = sum(r.solves for r in sol.history)
            print(f"{name} N={N}: {sol.status.name} in {sol.iterations} iterations, "
                  f"{time.perf_counter() - t0:.1f} s; {attempts} working-set attempts, "
                  f"{solved} solved, {qps} Clarabel solves")
            for k, v in sorted(tally.items(), key=lambda kv: -kv[1]):
                print(f"    {v:4d}  {k}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
