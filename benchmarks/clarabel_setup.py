"""Clarabel's setup against its solve, and what reusing one solver would save.

Every subproblem that reaches Clarabel gets a new ``clarabel.DefaultSolver`` (see
``Subproblem.solve``): its setup (equilibration, KKT assembly, ordering, symbolic
factorization) is paid on every call. This script captures the QPs Clarabel solves in one
seed-case solve (the problem data CVXPY hands it, with the library's settings), then times
each of them, best of ``--repeats``, solved four ways:

* ``fresh``: a new solver with the library's settings, as the engine does;
* ``fresh, no equilibration``: a new solver with ``equilibrate_enable = False``;
* ``updated, no equilibration``: one solver per QP shape, built on the first QP and given
  every later one through ``DefaultSolver.update`` (presolve and equilibration off, as
  updating requires / as keeps it exact);
* ``updated``: the same with equilibration on, which keeps the first QP's scaling.

It prints the summed setup and solve times, the IPM iterations, and how far each way's
solution is from the fresh solve it should reproduce (``updated, no equilibration``
against ``fresh, no equilibration``; the others against ``fresh``). Run:

    python benchmarks/clarabel_setup.py [--case WR_7.5] [--nodes 100] [--repeats 5]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import clarabel  # noqa: E402
from cvxpy.reductions.solvers.conic_solvers import clarabel_conif  # noqa: E402
from cvxpy.reductions.solvers.conic_solvers.conic_solver import ConicSolver  # noqa: E402

from problems.rizvi2012.cases import CASES  # noqa: E402
from problems.rizvi2012.study import solve_case  # noqa: E402
from scvx_reentry.convex.subproblem import CLARABEL_DEFAULTS  # noqa: E402

WAYS = ("fresh", "fresh, no equilibration", "updated, no equilibration", "updated")


def capture(case_name: str, nodes: int) -> list[dict]:
    """The problem data of every Clarabel call of one solve (after a first solve that
    compiles), in call order."""
    calls = []
    original = clarabel_conif.CLARABEL.solve_via_data

    def recording(self, data, warm_start, verbose, solver_opts, solver_cache=None):
        calls.append(data)
        return original(self, data, warm_start, verbose, solver_opts, solver_cache)

    case = {c.name: c for c in CASES}[case_name]
    solve_case(case, nodes)
    clarabel_conif.CLARABEL.solve_via_data = recording
    try:
        solve_case(case, nodes)
    finally:
        clarabel_conif.CLARABEL.solve_via_data = original
    return calls


def settings(**changes) -> clarabel.DefaultSettings:
    s = clarabel.DefaultSettings()
    s.verbose = False
    for k, v in {**CLARABEL_DEFAULTS, **changes}.items():
        setattr(s, k, v)
    return s


def measure(calls: list[dict], repeats: int) -> dict:
    """Per way: summed best setup and solve times (s), IPM iterations, and the largest
    difference of its solutions from the fresh solve it should reproduce."""
    total = {w: dict(setup=0.0, solve=0.0, iterations=0, dx=0.0) for w in WAYS}
    kept: dict[tuple, clarabel.DefaultSolver] = {}
    for data in calls:
        P = sp.triu(data["P"]).tocsc()
        q, A, b = data["c"], data["A"].tocsc(), data["b"]
        cones = clarabel_conif.dims_to_solver_cones(data[ConicSolver.DIMS])
        for way, eq in (("updated, no equilibration", False), ("updated", True)):
            key = (way, A.shape)
            if key not in kept:  # built on the first QP of its shape, as a loop would
                kept[key] = clarabel.DefaultSolver(P, q, A, b, cones, settings(
                    equilibrate_enable=eq, presolve_enable=False))
                kept[key].solve()
        best, x = {}, {}
        for _ in range(repeats):
            for way in WAYS:
                t0 = time.perf_counter()
                if way == "fresh":
                    solver = clarabel.DefaultSolver(P, q, A, b, cones, settings())
                elif way == "fresh, no equilibration":
                    solver = clarabel.DefaultSolver(P, q, A, b, cones,
                                                    settings(equilibrate_enable=False))
                else:
                    solver = kept[(way, A.shape)]
                    solver.update(P=P, q=q, A=A, b=b)
                t1 = time.perf_counter()
                res = solver.solve()
                t2 = time.perf_counter()
                old = best.get(way, (np.inf, np.inf, 0))
                best[way] = (min(old[0], t1 - t0), min(old[1], t2 - t1), res.iterations)
                x[way] = np.array(res.x)
        for way in WAYS:
            ref = x["fresh, no equilibration" if way == "updated, no equilibration" else "fresh"]
            t = total[way]
            t["setup"] += best[way][0]
            t["solve"] += best[way][1]
            t["iterations"] += best[way][2]
            t["dx"] = max(t["dx"], float(np.max(np.abs(x[way] - ref))))
    return total


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--case", default="WR_7.5")
    p.add_argument("--nodes", type=int, default=100)
    p.add_argument("--repeats", type=int, default=5)
    a = p.parse_args(argv)
    calls = capture(a.case, a.nodes)
    print(f"{a.case} at N = {a.nodes}: {len(calls)} Clarabel calls, "
          f"shapes {sorted({d['A'].shape for d in calls})}; best of {a.repeats}")
    for way, t in measure(calls, a.repeats).items():
        against = ("fresh, no equilibration" if way == "updated, no equilibration"
                   else "fresh")
        print(f"  {way:26s} setup {1e3 * t['setup']:7.1f} ms  solve {1e3 * t['solve']:7.1f} ms"
              f"  {t['iterations']:4d} IPM iterations  solutions vs {against}: "
              f"{t['dx']:.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
