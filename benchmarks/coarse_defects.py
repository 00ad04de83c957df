"""The defects of a coarse grid's solution with the last grid's substeps (the check of
``COARSE_DEFECT_MAX`` in scvx/loop.py's grid continuation).

For each seed case from its own guess, and for random guesses of
``problems.rizvi2012.robustness`` given as ``CASE:SEED:RUN``, this solves the 50-node
coarse grid of an N = 100 solve alone, with the coarse grid's options
(``Options.coarse_grid()``: 4 substeps), and prints the largest scaled defect of its
solution propagated with the coarse substeps and with the last grid's (8), and the
interval where it is. A solution near 1e-7 with 4 substeps and near 1 with 8 is a
trajectory only the few substeps allow. With ``--nodes N`` it solves the seed cases at N
instead (the whole grid continuation) and prints the defect the check measured on each
coarse grid (``timing["grids"][i]["coarse_defect"]``). Run:

    python benchmarks/coarse_defects.py [--random WB_1:10:10 WR_inf:11:7]
        [--options '{"qp_eliminate_squares": true}']
    python benchmarks/coarse_defects.py --nodes 400
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from seed_cases import FEASIBLE  # noqa: E402

from problems.rizvi2012.cases import CASES  # noqa: E402
from problems.rizvi2012.robustness import random_guesses  # noqa: E402
from problems.rizvi2012.study import GRID_CLUSTERING, STUDY_OPTIONS, build  # noqa: E402
from scvx_reentry import solve  # noqa: E402
from scvx_reentry.transcription import FunctionEvaluator, Grid  # noqa: E402
from scvx_reentry.transcription.linearize import Reference, evaluate  # noqa: E402
from scvx_reentry.transcription.scaling import Scaling  # noqa: E402


def guess_of(name: str, seed: int | None, run: int | None):
    """The case's own guess, or run ``run`` of the robustness script's seed ``seed``."""
    case = {c.name: c for c in CASES}[name]
    model, guess, veh = build(case)
    if seed is not None:
        *_, (_, guess) = random_guesses(case, veh, seed, run + 1)
    return model.freeze(), guess


def coarse_defects(spec, guess, options, nodes: int = 100) -> tuple:
    """``(solution, [(substeps, largest scaled defect, interval)])`` of the first coarse
    grid of an N = ``nodes`` solve."""
    grid = Grid.clustered(nodes, GRID_CLUSTERING).coarsened((nodes + 1) // 2)
    coarse = options.coarse_grid().replace(grid_continuation=False)
    sol = solve(spec, nodes=grid.tau, guess=guess, options=coarse)
    ev, sc = FunctionEvaluator(spec, sol.parameters), Scaling.from_spec(spec)
    out = []
    for S in (coarse.substeps, options.substeps):
        lin = evaluate(spec, ev, grid, Reference(sol.X, sol.U, sol.tf), S, [])
        d = np.abs(lin.disc.defect / sc.x_scale)
        out.append((S, float(d.max()), int(np.argmax(d.max(axis=1)))))
    return sol, out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--random", nargs="*", default=["WB_1:10:10", "WR_inf:11:7"],
                   help="robustness runs as CASE:SEED:RUN")
    p.add_argument("--options", default="{}", help="changes to the study's options (JSON)")
    p.add_argument("--nodes", type=int, default=None,
                   help="solve the seed cases at this N and print the checked defects")
    a = p.parse_args(argv)
    options = STUDY_OPTIONS.replace(**json.loads(a.options))
    if a.nodes is not None:
        tau = Grid.clustered(a.nodes, GRID_CLUSTERING).tau
        for name in FEASIBLE:
            spec, guess = guess_of(name, None, None)
            sol = solve(spec, nodes=tau, guess=guess, options=options)
            print(f"{name:7s} N = {a.nodes}: {sol.status.name}; " + "; ".join(
                f"N = {g['nodes']} ({g['substeps']} substeps): {g['coarse_defect']:.2e}"
                for g in sol.timing["grids"] if g["coarse_defect"] is not None), flush=True)
        return 0
    jobs = [(n, None, None) for n in FEASIBLE]
    for r in a.random:
        name, seed, run = r.split(":")
        jobs.append((name, int(seed), int(run)))
    for name, seed, run in jobs:
        spec, guess = guess_of(name, seed, run)
        sol, rows = coarse_defects(spec, guess, options)
        start = "own guess" if seed is None else f"seed {seed} run {run}"
        print(f"{name:7s} {start:18s} {sol.status.name} in {sol.iterations:3d} iterations; "
              + "; ".join(f"{S} substeps: {d:.2e} (interval {k})" for S, d, k in rows),
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
