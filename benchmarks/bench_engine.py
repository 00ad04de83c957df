"""Engine speed figures (issue 2) for a 6-state, 2-control problem (the wing-body reentry).

Measures: one linearization + discretization at N=100; per-iteration time outside Clarabel
vs Clarabel's own time; the subproblem's problem data by CVXPY and by its compiled
parameter map applied directly; the first DPP compile at N=200; and that a second solve of the same
structure with other parameter values pays no compile. Run: python benchmarks/bench_engine.py

Every solve here is on the one grid named (``grid_continuation=False``): the figures are
those of the engine at that N.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from scvx_reentry import physics, reentry, solve
from scvx_reentry.convex import clear_cache
from scvx_reentry.model.guess import guess_on_grid
from scvx_reentry.transcription import FunctionEvaluator, Grid
from scvx_reentry.transcription.discretize import interior_steps, propagate_stages
from scvx_reentry.transcription.linearize import Reference, evaluate, linearize


def median_time(fn, repeat=20):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def problem_data_times(model, guess, N):
    """The subproblem's problem data by CVXPY's ``get_problem_data`` against the same data
    by its compiled parameter map applied directly (convex/parameter_map.py), on the
    subproblem of a short solve (which compiles it and trusts the map)."""
    import cvxpy as cp

    from scvx_reentry.scvx import loop

    captured = []
    original = loop.get_subproblem

    def capture(*args, **kwargs):
        sub, cached = original(*args, **kwargs)
        captured.append(sub)
        return sub, cached

    loop.get_subproblem = capture
    try:
        solve(model, nodes=N, guess=guess, max_iterations=3, substeps=8, grid_continuation=False)
    finally:
        loop.get_subproblem = original
    sub = captured[-1]
    if not (sub._map and sub._map.verified):
        print(f"  N={N}: no trusted parameter map (every solve goes through get_problem_data)")
        return
    t_cvxpy = median_time(lambda: sub.problem.get_problem_data(cp.CLARABEL), 50)
    t_map = median_time(sub._map.apply, 50)
    print(f"  N={N}: subproblem data for new parameter values: CVXPY get_problem_data "
          f"{1e3 * t_cvxpy:.2f} ms, its compiled map applied directly {1e3 * t_map:.2f} ms "
          f"(median of 50)")


def kkt_factorization_times(model, guess, N):
    """A new QDLDL factorization (with its AMD ordering) of the working-set KKT matrix
    against a numerical refactorization in the kept ordering (convex/active_set.py)."""
    import qdldl

    from scvx_reentry.convex import active_set

    captured = []
    original = active_set._factorize

    def capture(Ku, previous=None):
        captured.append(Ku.copy())
        return original(Ku, previous)

    active_set._factorize = capture
    try:
        solve(model, nodes=N, guess=guess, max_iterations=6, substeps=8, grid_continuation=False)
    finally:
        active_set._factorize = original
    if not captured:
        print(f"  N={N}: no working-set KKT matrix was factorized")
        return
    Ku = captured[-1]
    fresh = median_time(lambda: qdldl.Solver(Ku, upper=True))
    lu = qdldl.Solver(Ku, upper=True)
    again = median_time(lambda: lu.update(Ku, upper=True))
    print(f"  N={N}: working-set KKT matrix {Ku.shape[0]} x {Ku.shape[0]}: new factorization "
          f"(AMD ordering + numeric) {1e3 * fresh:.1f} ms, refactorization in the kept "
          f"ordering {1e3 * again:.2f} ms (median of 20)")


def per_iteration_split(sol, N, working_set):
    """Print the split of the solve's iterations: Clarabel calls against everything else."""
    h = sol.history
    clarabel = np.array([r.t_solver - r.t_active_set for r in h])
    qp = np.array([r.t_solver for r in h])
    whole = np.array([r.t_iteration for r in h])
    label = ("default options (working-set QP solves on)" if working_set else
             "qp_working_set=False (Clarabel solves every QP)")
    print(f"  N={N}, {label}: per iteration (median of {len(h)}): whole iteration "
          f"{1e3 * np.median(whole):.1f} ms = Clarabel calls (setup and solve) "
          f"{1e3 * np.median(clarabel):.1f} ms + outside them "
          f"{1e3 * np.median(whole - clarabel):.1f} ms, of which discretization "
          f"{1e3 * np.median([r.t_discretize for r in h]):.1f} ms, CVXPY "
          f"{1e3 * np.median([r.t_cvxpy for r in h]):.1f} ms, working-set QP solves "
          f"{1e3 * np.median([r.t_active_set for r in h]):.1f} ms; "
          f"{sum(r.solves for r in h)} Clarabel calls, {whole.sum():.2f} s in all")
    # an iteration whose QPs were all solved by the working set has no Clarabel time
    with np.errstate(divide="ignore", invalid="ignore"):
        per_it = (whole - clarabel) / clarabel
    line = (f"  N={N}, {label}: time outside Clarabel / Clarabel's own time: median "
            f"{100 * np.median(per_it):.0f} % ({int(np.sum(clarabel == 0))} iterations "
            f"without a Clarabel call), whole solve "
            f"{100 * (whole.sum() - clarabel.sum()) / clarabel.sum():.0f} %")
    if working_set:
        line += (f" (counting the working-set solves as QP time: "
                 f"{100 * (whole.sum() - qp.sum()) / qp.sum():.0f} %)")
    print(line)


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
        xk, uk = X[:-1].T.copy(), U[:-1].T.copy()
        spec_cs = dataclasses.replace(spec, dynamics_jacobian=None)
        ev_cs = FunctionEvaluator(spec_cs, dict(spec.parameters))
        t_an = median_time(lambda: ev.dynamics_jacobian(xk, uk), 200)
        t_cs = median_time(lambda: ev_cs.dynamics_jacobian(xk, uk), 200)
        t_f = median_time(lambda: ev.dynamics(xk, uk), 1000)
        args = [*xk, *uk]
        t_phys = median_time(lambda: physics.point_mass_3dof(*args, vehicle=veh), 1000)
        print(f"  N={N}: dynamics alone at {N - 1} points (one RK4 stage of a propagation): "
              f"{1e6 * t_f:.0f} us, of which the physics (physics.point_mass_3dof) "
              f"{1e6 * t_phys:.0f} us (median of 1000)")
        print(f"  N={N}: dynamics with Jacobians at {N - 1} points: analytic "
              f"(physics.point_mass_3dof_jacobian) {1e3 * t_an:.2f} ms, complex step "
              f"{1e3 * t_cs:.2f} ms (median of 200)")
        ev_np = FunctionEvaluator(spec, dict(spec.parameters), compiled=False)
        t_np = median_time(lambda: propagate_stages(ev_np, grid.tau, X, U, tf, 8), 200)
        line = (f"  N={N}: one RK4 propagation, 8 substeps (32 sequential stages): numpy "
                f"{1e3 * t_np:.2f} ms")
        if ev.kernel_propagator is not None:
            propagate_stages(ev, grid.tau, X, U, tf, 8)  # JIT compile
            t_c = median_time(lambda: propagate_stages(ev, grid.tau, X, U, tf, 8), 200)
            line += f", compiled (numba, the point kernel) {1e3 * t_c:.2f} ms"
        else:
            line += " (numba not installed: no compiled figure)"
        print(line + " (median of 200)")
        for sub in (4, 8):  # with the path constraints at every substep, as in the solve
            interior = interior_steps(sub, sub - 1)
            line = f"  N={N}: one linearization + discretization, {sub} RK4 substeps:"
            for label, e in (("numpy", ev_np), ("compiled", ev)):
                if label == "compiled" and ev.kernel_discretizer is None:
                    break
                linearize(spec, e, grid, Reference(X, U, tf), sub, interior)  # JIT compile
                t = median_time(lambda: linearize(spec, e, grid, Reference(X, U, tf), sub,
                                                  interior))
                line += f" {label} {1e3 * t:.1f} ms"
            print(line + " (median of 20)")
        t = median_time(lambda: evaluate(spec, ev, grid, Reference(X, U, tf), 8, interior))
        print(f"  N={N}: one trial point (propagation and functions, no derivatives), 8 RK4 "
              f"substeps: {1e3 * t:.1f} ms (median of 20)")
        trial = evaluate(spec, ev, grid, Reference(X, U, tf), 8, interior)
        t = median_time(lambda: linearize(spec, ev, grid, Reference(X, U, tf), 8, interior,
                                          evaluated=trial))
        print(f"  N={N}: linearization of an evaluated trial point (its propagation reused), "
              f"8 RK4 substeps: {1e3 * t:.1f} ms (median of 20)")
    for N in (100, 200):
        clear_cache()
        first = solve(model, nodes=N, guess=guess, max_iterations=2, substeps=8,
                      grid_continuation=False)  # compiles
        print(f"  N={N}: first solve compile (DPP canonicalization + first Clarabel call) "
              f"{first.timing['compile_s']:.2f} s")
        for working_set in (True, False):
            sol = solve(model, nodes=N, guess=guess, max_iterations=15, substeps=8,
                        grid_continuation=False, qp_working_set=working_set)
            per_iteration_split(sol, N, working_set)
        if N == 100:
            problem_data_times(model, guess, N)
            kkt_factorization_times(model, guess, N)
        sol2 = solve(model, nodes=N, guess=guess, max_iterations=3, substeps=8,
                     parameters={"qdot_max": 1.0e6, "q_max": 300e3}, grid_continuation=False)
        print(f"  N={N}: second solve, other parameter values: cached subproblem = "
              f"{sol2.timing['cached_subproblem']}, compile {sol2.timing['compile_s']:.2f} s, "
              f"first iteration cvxpy overhead {1e3 * sol2.history[0].t_cvxpy:.1f} ms")


if __name__ == "__main__":
    main()
