"""How the iteration counts of the seed cases depend on the constant-control guess.

Every feasible seed case is solved at N = 100 (the study's clustered grid and the
library's defaults) from ``reentry.constant_control_guess`` with each pair of constant
angle of attack and bank angle given, instead of the study's 12 deg / -30 deg. For each
pair it prints the guess's final latitude (its crossrange before any iteration), the
iterations of every case and their sum, and the objectives (so a pair that reaches another
local optimum shows). Run:

    python benchmarks/guess_scan.py [--alpha 8 10 12 16 20] [--sigma -15 -22 -30 -45 -60]
        [--cases WB_inf WR_inf] [--nodes 100]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import seed_cases  # noqa: E402
from problems.rizvi2012.cases import CASES  # noqa: E402
from problems.rizvi2012.study import GRID_CLUSTERING, STUDY_OPTIONS, model_of  # noqa: E402
from scvx_reentry import reentry, solve  # noqa: E402
from scvx_reentry.transcription import Grid  # noqa: E402

DEG = np.pi / 180


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--alpha", nargs="+", type=float, default=[8, 10, 12, 16, 20],
                   help="constant angles of attack of the guess (deg)")
    p.add_argument("--sigma", nargs="+", type=float, default=[-15, -22, -30, -45, -60],
                   help="constant bank angles of the guess (deg)")
    p.add_argument("--cases", nargs="+", default=seed_cases.FEASIBLE, choices=[c.name for c in CASES])
    p.add_argument("--nodes", type=int, default=100)
    args = p.parse_args(argv)
    tau = Grid.clustered(args.nodes, GRID_CLUSTERING).tau
    cases = [c for c in CASES if c.name in args.cases]
    print(f"N = {args.nodes}; per case: iterations (objective, rad); 'guess' is the final "
          "latitude of the guess (rad) for each vehicle")
    totals = []
    for a in args.alpha:
        for s in args.sigma:
            t0 = time.perf_counter()
            row, total, phi = [], 0, {}
            for case in cases:
                model, veh = model_of(case)
                guess = reentry.constant_control_guess(veh, alpha=a * DEG, sigma=s * DEG)
                phi[case.vehicle] = float(guess.states["phi"][-1])
                sol = solve(model, nodes=tau, guess=guess, options=STUDY_OPTIONS)
                total += sol.iterations
                mark = "" if sol.status.name == "CONVERGED" else f" {sol.status.name}"
                row.append(f"{case.name} {sol.iterations} ({sol.objective:.5f}){mark}")
            totals.append(total)
            guesses = " / ".join(f"{k} {v:.3f}" for k, v in phi.items())
            print(f"alpha {a:5.1f} sigma {s:6.1f}: guess {guesses}; {total:4d} iterations: "
                  f"{', '.join(row)}  [{time.perf_counter() - t0:.0f} s]", flush=True)
    print(f"sums of iterations: min {min(totals)}, median {int(np.median(totals))}, "
          f"max {max(totals)} over {len(totals)} guesses")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
