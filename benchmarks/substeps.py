"""What the RK4 substeps and the path points between the nodes cost and buy.

``Options.substeps`` sets the RK4 steps per interval of every propagation and
discretization; ``Options.path_points_per_interval`` (default: every substep) the points
inside each interval where the nonconvex path constraints are imposed. For each setting
this solves the feasible seed cases (``problems.rizvi2012.study.solve_case``, the
library's other defaults) one after the other and reports the solve time, the iterations
and what the re-integration of the controls (``Solution.verify``, dense grid) gives: the
peak dynamic pressure against its 320 kPa limit, the peak heat rate against the case's
limit, the largest terminal error and the crossrange. Run:

    python benchmarks/substeps.py [--nodes 100 200] [--settings 8/7 4/3 8/3]

A setting ``S/P`` is ``substeps = S``, ``path_points_per_interval = P``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from problems.rizvi2012.cases import CASES  # noqa: E402
from problems.rizvi2012.study import STUDY_OPTIONS, solve_case, summarize  # noqa: E402

Q_LIMIT_KPA = 320.0  # the study's dynamic-pressure limit (REFERENCE.md)


def run(nodes: int, substeps: int, points: int) -> list[dict]:
    """Solve every feasible case with one setting; one row per case."""
    opts = STUDY_OPTIONS.replace(substeps=substeps, path_points_per_interval=points)
    rows = []
    for case in CASES:
        if case.vehicle == "WR" and case.heat_limit_MW == 5.0:
            continue  # infeasible: nothing to verify
        t0 = time.perf_counter()
        sol, veh = solve_case(case, nodes=nodes, options=opts)
        wall = time.perf_counter() - t0
        s = summarize(case, sol, veh)
        rows.append(dict(case=case.name, time=wall, iterations=s["iterations"],
                         status=sol.status.name,
                         q=100 * (s["q_peak_kPa"] / Q_LIMIT_KPA - 1),
                         qdot=(100 * (s["Qdot_peak_MW"] / case.heat_limit_MW - 1)
                               if case.heat_limit_MW else None),
                         terminal=max(abs(v) for v in s["verify"]["terminal_errors"].values()),
                         rcross=s["Rcross_km"]))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nodes", type=int, nargs="+", default=[100, 200])
    ap.add_argument("--settings", nargs="+", default=["8/7", "4/3", "8/3"],
                    help="substeps/path_points_per_interval pairs")
    args = ap.parse_args()
    print("| N | substeps / path points | solve time, all cases [s] | iterations | worst q "
          "over its limit | worst heat rate over its limit | largest terminal error | "
          "R_cross per case [km] |")
    print("|---:|---|---:|---:|---:|---:|---:|---|")
    for nodes in args.nodes:
        for setting in args.settings:
            S, P = (int(v) for v in setting.split("/"))
            rows = run(nodes, S, P)
            print(f"| {nodes} | {S} / {P} | {sum(r['time'] for r in rows):.1f} | "
                  f"{sum(r['iterations'] for r in rows)} | "
                  f"{max(r['q'] for r in rows):+.3f} % | "
                  f"{max(r['qdot'] for r in rows if r['qdot'] is not None):+.4f} % | "
                  f"{max(r['terminal'] for r in rows):.1e} | "
                  + ", ".join(f"{r['case']} {r['rcross']:.2f}" for r in rows) + " |",
                  flush=True)


if __name__ == "__main__":
    main()
