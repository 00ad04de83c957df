"""A penalized trust region (PTR) against the ratio test, on the seed cases.

PTR (Malyuta et al. 2022, "Convex optimization for trajectory generation") accepts every
subproblem solution and keeps the steps short by a quadratic penalty on them instead of
a ratio test. Here: the library's proximal term ``w_proximal * ||z - z_ref||^2`` (scaled)
with the weight given, the hard trust region opened to ``--radius`` (10: inactive), no
backtracking, and every step whose trial point is finite accepted at an unchanged radius
(``scvx.loop.update_radius`` patched; a non-finite trial point is still rejected). The
quasi-Newton blocks, the second-order corrections, the grid continuation and the
stopping test are the library's. It is an experiment on the library's internals, not
part of it. Run:

    python benchmarks/ptr.py [--weights 0.01 0.1 1 10] [--radius 10] [--cases WR_inf]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import seed_cases  # noqa: E402
from problems.rizvi2012.cases import CASES  # noqa: E402
from problems.rizvi2012.study import STUDY_OPTIONS  # noqa: E402
from scvx_reentry.scvx import loop  # noqa: E402


def accept_every_finite_step(rho, radius, opts, step_fraction=1.0):
    """PTR's acceptance: every step, at the same radius (``rho = -inf``: a non-finite
    trial point, rejected as by the library)."""
    if rho == -float("inf"):
        return False, radius / opts.shrink
    return True, radius


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--weights", nargs="+", type=float, default=[0.01, 0.1, 1.0, 10.0])
    p.add_argument("--radius", type=float, default=10.0)
    p.add_argument("--nodes", type=int, default=100)
    p.add_argument("--cases", nargs="+", default=seed_cases.FEASIBLE, choices=[c.name for c in CASES])
    args = p.parse_args(argv)
    print(f"ratio test (the library's defaults), N = {args.nodes}:")
    seed_cases.run(args.cases, args.nodes, STUDY_OPTIONS)
    original = loop.update_radius
    loop.update_radius = accept_every_finite_step
    try:
        for w in args.weights:
            opts = STUDY_OPTIONS.replace(w_proximal=w, radius_initial=args.radius,
                                         radius_max=args.radius, backtracking=0)
            print(f"PTR, w_proximal = {w:g}, radius {args.radius:g}:")
            seed_cases.run(args.cases, args.nodes, opts)
    finally:
        loop.update_radius = original
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
