"""How much the SCvx options move the seed cases' iteration counts: one option at a time.

Solves the five feasible seed cases at N = 100 (``problems.rizvi2012.study.solve_case``:
the study's clustered grid and constant-control guess) with the library's defaults, then
once per variant, each variant the defaults with the options given changed. Prints one row
per variant: iterations per case (all grids of the grid continuation counted, as goal (5)
of issue 4 counts them), their total, the status of any case that did not converge, the
largest relative loss of objective against the defaults' (crossrange: positive means a
lower optimum), and the summed solve time (after an untimed first round, which pays the
compiles that every later solve finds cached), with the Clarabel calls and the seconds in
them (``IterationRecord.solves``, ``t_solver - t_active_set``). The default variants are
those of docs/algorithm.md, section 9 (*How much the options move the iteration count*);
pass others as JSON objects. Times are wall times of one run, one case after the other;
the iteration counts do not depend on the machine's speed. Run:

    python benchmarks/option_sweep.py [--variants '{"grow": 3.0}' '{"rho1": 0.1}']
        [--nodes 100] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from seed_cases import FEASIBLE  # noqa: E402

from problems.rizvi2012.cases import CASES  # noqa: E402
from problems.rizvi2012.study import STUDY_OPTIONS, solve_case  # noqa: E402

# one option at a time, each on both sides of its default where both make sense
VARIANTS = (
    {"grow": 3.0},
    {"shrink": 1.5},
    {"rho1": 0.1},
    {"rho2": 0.5},
    {"radius_max": 100.0},
    {"state_radius_factor": 30.0},
    {"hessian_initial": 1e-2},
    {"bfgs_damping": 0.1},
    {"bfgs_damping": 0.3},
    {"control_smoothing": 0.3},
    {"control_smoothing": 3.0},
    {"correction_progress": 0.1},
    {"correction_progress": 0.6},
    {"second_order_correction": 1},
    {"second_order_correction": 2},
    {"second_order_correction": 8, "correction_progress": 0.1},
    {"radius_initial": 0.3},
    {"w_virtual": 10.0, "w_buffer": 10.0},
    {"w_virtual": 100.0, "w_buffer": 100.0},
    {"adaptive_weights": True},
    {"backtracking": 4},
    {"theta_max": 0.3},
    {"coarsest_nodes": 20},
    {"tol_cost_coarse": 1e-3},
    {"tol_cost_coarse": 1e-5},
    {"tol_cost_coarse": 1e-2},
    {"coarse_substeps": 2},
    {"coarse_substeps": None},
    {"grid_continuation": False},
    # Clarabel's duality-gap tolerances (default 1e-8) nearer the SCvx stopping test's
    {"clarabel": {"tol_gap_abs": 1e-7, "tol_gap_rel": 1e-7}},
    {"clarabel": {"tol_gap_abs": 1e-6, "tol_gap_rel": 1e-6}},
    # Clarabel's multithreaded sparse LDL' (faer) instead of QDLDL
    {"clarabel": {"direct_solve_method": "faer"}},
)


def solve_all(nodes: int, overrides: dict) -> dict:
    """``{case: (status name, iterations, objective, seconds, Clarabel calls, seconds in
    them)}`` for the feasible cases."""
    by_name = {c.name: c for c in CASES}
    options = STUDY_OPTIONS.replace(**overrides)
    out = {}
    for name in FEASIBLE:
        t0 = time.perf_counter()
        sol, _ = solve_case(by_name[name], nodes, options=options)
        out[name] = (sol.status.name, sol.iterations, float(sol.objective),
                     time.perf_counter() - t0, sum(r.solves for r in sol.history),
                     sum(r.t_solver - r.t_active_set for r in sol.history))
    return out


def table(rows: list[tuple[dict, dict]]) -> str:
    """Markdown table of ``(overrides, solve_all result)`` rows, the defaults' (``{}``)
    first: the objective loss of each case is against that first row's objective."""
    cases = list(rows[0][1])
    base = {c: rows[0][1][c][2] for c in cases}
    head = ("| variant | " + " | ".join(cases)
            + " | total | not converged | largest objective loss | time s | Clarabel calls "
            "(s) |")
    lines = [head, "|" + "---|" * (len(cases) + 6)]
    for overrides, res in rows:
        label = json.dumps(overrides) if overrides else "defaults"
        its = [res[c][1] for c in cases]
        failed = ", ".join(f"{c} {res[c][0]}" for c in cases if res[c][0] != "CONVERGED")
        loss = max((base[c] - res[c][2]) / abs(base[c]) for c in cases)
        seconds = sum(res[c][3] for c in cases)
        calls, in_calls = sum(res[c][4] for c in cases), sum(res[c][5] for c in cases)
        lines.append(f"| `{label}` | " + " | ".join(str(i) for i in its)
                     + f" | {sum(its)} | {failed or '-'} | {100 * loss:+.3f} % | "
                     f"{seconds:.1f} | {calls} ({in_calls:.2f}) |")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--nodes", type=int, default=100)
    p.add_argument("--variants", nargs="+", type=json.loads, default=list(VARIANTS),
                   help="option overrides, one JSON object per variant")
    p.add_argument("--json", type=Path, help="also write the results to this file")
    args = p.parse_args(argv)
    solve_all(args.nodes, {})  # untimed: the first solves pay the compiles (cached after)
    rows = []
    for overrides in [{}] + args.variants:
        rows.append((overrides, solve_all(args.nodes, overrides)))
        print(f"done: {json.dumps(overrides) if overrides else 'defaults'}", flush=True)
    print(table(rows))
    if args.json:
        args.json.write_text(json.dumps(
            [{"overrides": o, "cases": {c: dict(zip(("status", "iterations", "objective",
                                                     "seconds", "clarabel_calls",
                                                     "clarabel_s"), v))
                                        for c, v in r.items()}} for o, r in rows],
            indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
