"""The feasible seed cases one after the other: iterations per grid, objective, solve time
and a fingerprint of the iteration history, for comparing two versions of the code.

Each case is solved by ``problems.rizvi2012.study.solve_case`` (the study's clustered grid
and initial guess) with the library's defaults, or with the options given as JSON; the
time per iteration is given for each grid of the grid continuation, coarsest first. The
fingerprint is a SHA-256 of every iteration's penalized cost, as exact floats: equal
fingerprints mean histories identical to the bit, so a change that should not alter the
path can be checked exactly, whatever the machine's speed. Times are wall times of the
whole ``solve_case``; compare them only within one run, or side by side. Run:

    python benchmarks/seed_cases.py [--nodes 100] [--options '{"coarse_substeps": null}']
        [--cases WB_inf WR_inf]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from problems.rizvi2012.cases import CASES  # noqa: E402
from problems.rizvi2012.study import STUDY_OPTIONS, solve_case  # noqa: E402

FEASIBLE = [c.name for c in CASES if not (c.vehicle == "WR" and c.heat_limit_MW == 5.0)]


def fingerprint(sol) -> str:
    """First 12 hex digits of the SHA-256 of the history's penalized costs (bit-exact)."""
    h = hashlib.sha256()
    for r in sol.history:
        h.update(float(r.penalized_cost).hex().encode())
    return h.hexdigest()[:12]


def run(cases: list[str], nodes: int, options) -> tuple[int, float]:
    """Solve the named cases with ``options`` and print one line each (status,
    iterations per grid, objective, time, ms per iteration per grid, fingerprint) and a
    total; returns ``(iterations, seconds)`` summed over the cases."""
    by_name = {c.name: c for c in CASES}
    total_it, total_t = 0, 0.0
    for name in cases:
        t0 = time.perf_counter()
        sol, _ = solve_case(by_name[name], nodes, options=options)
        dt = time.perf_counter() - t0
        grids = Counter(r.nodes for r in sol.history)
        per_grid = " + ".join(f"{k} on {n}" for n, k in sorted(grids.items()))
        stages = sol.timing.get("grids") or [dict(nodes=sol.history[-1].nodes,
                                                  iterations=sol.iterations,
                                                  total_s=sol.timing["total_s"])]
        per_it = " / ".join(f"{1e3 * g['total_s'] / max(g['iterations'], 1):.1f}"
                            for g in stages)
        total_it += sol.iterations
        total_t += dt
        print(f"{name:7s} {sol.status.name:14s} {sol.iterations:4d} iterations ({per_grid}), "
              f"objective {sol.objective:.8f}, {dt:6.2f} s ({per_it} ms per iteration), "
              f"history {fingerprint(sol)}",
              flush=True)
    print(f"total   {total_it} iterations, {total_t:.2f} s", flush=True)
    return total_it, total_t


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--nodes", type=int, default=100)
    p.add_argument("--options", default="{}", help="Options overrides as a JSON object")
    p.add_argument("--cases", nargs="+", default=FEASIBLE,
                   choices=[c.name for c in CASES])
    args = p.parse_args(argv)
    run(args.cases, args.nodes, STUDY_OPTIONS.replace(**json.loads(args.options)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
