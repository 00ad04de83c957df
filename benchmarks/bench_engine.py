"""Engine speed figures (issue 2) for a 6-state, 2-control problem (the wing-body reentry).

Measures: one linearization + discretization at N=100; per-iteration time outside Clarabel
vs Clarabel's own time; the first DPP compile at N=200; and that a second solve of the same
structure with other parameter values pays no compile. Run: python benchmarks/bench_engine.py
"""

from __future__ import annotations

import time

import numpy as np

from scvx_reentry import physics, reentry, solve
from scvx_reentry.convex import clear_cache
from scvx_reentry.model.guess import guess_on_grid
from scvx_reentry.transcription import FunctionEvaluator, Grid
from scvx_reentry.transcription.linearize import Reference, linearize


def median_time(fn, repeat=20):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def main():
    veh = physics.WING_BODY
    model = reentry.reentry_model(veh, heat_rate_limit=1.5e6)
    spec = model.freeze()
    guess = reentry.constant_control_guess(veh)
    print("6-state, 2-control wing-body reentry model")
    for N in (100,):
        grid = Grid.uniform(N)
        X, U, tf = guess_on_grid(spec, grid.tau, guess)
        ev = FunctionEvaluator(spec, dict(spec.parameters))
        for sub in (4, 8):
            t = median_time(lambda: linearize(spec, ev, grid, Reference(X, U, tf), sub))
            print(f"  N={N}: one linearization + discretization, {sub} RK4 substeps: "
                  f"{1e3 * t:.1f} ms (median of 20)")
    for N in (100, 200):
        clear_cache()
        sol = solve(model, nodes=N, guess=guess, max_iterations=15, substeps=8)
        h = sol.history
        clar = np.array([r.t_solver for r in h])
        outside = np.array([r.t_discretize + r.t_cvxpy for r in h])
        print(f"  N={N}: first solve compile (DPP canonicalization + first Clarabel call) "
              f"{sol.timing['compile_s']:.2f} s")
        kkt = np.array([r.t_active_set for r in h])
        print(f"  N={N}: per iteration (median of {len(h)}): QP solves (Clarabel calls incl. setup, "
              f"active-set corrections) {1e3 * np.median(clar):.1f} ms, "
              f"outside them {1e3 * np.median(outside):.1f} ms "
              f"({100 * np.median(outside / clar):.0f} %)")
        print(f"  N={N}: counting the active-set corrections as outside: Clarabel calls "
              f"{1e3 * np.median(clar - kkt):.1f} ms, outside {1e3 * np.median(outside + kkt):.1f} ms "
              f"({100 * np.median((outside + kkt) / (clar - kkt)):.0f} %)")
        sol2 = solve(model, nodes=N, guess=guess, max_iterations=3, substeps=8,
                     parameters={"qdot_max": 1.0e6, "q_max": 300e3})
        print(f"  N={N}: second solve, other parameter values: cached subproblem = "
              f"{sol2.timing['cached_subproblem']}, compile {sol2.timing['compile_s']:.2f} s, "
              f"first iteration cvxpy overhead {1e3 * sol2.history[0].t_cvxpy:.1f} ms")


if __name__ == "__main__":
    main()
