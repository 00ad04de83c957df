"""Faults during a solve end in a status, never a traceback (issue 5, "Reliability").

All on the brachistochrone of docs/quickstart.md with 11 nodes (a solve takes ~0.1 s):
Clarabel failing, the dynamics turning NaN partway, Ctrl-C (KeyboardInterrupt) inside the
loop, the iteration limit, and contradictory conditions. In each case ``solve`` returns a
:class:`~scvx_reentry.Solution` with the best (last accepted) iterate, the history of the
iterations done and a message naming what went wrong.
"""

from __future__ import annotations

import numpy as np
import pytest

import scvx_reentry as sr
from problems.brachistochrone import brachistochrone
from problems.brachistochrone import dynamics as _dynamics
from scvx_reentry.convex.subproblem import Subproblem, SubproblemResult, SubproblemStatus

NODES = 11


def _assert_solution_shape(sol: sr.Solution) -> None:
    assert sol.X.shape == (NODES, 3) and sol.U.shape == (NODES, 1)
    assert np.all(np.isfinite(sol.X)) and np.all(np.isfinite(sol.U)) and np.isfinite(sol.tf)
    assert sol.success is False and isinstance(sol.message, str) and sol.message
    assert isinstance(sol.history, tuple) and isinstance(sol.report, tuple)


def _failing_after(k: int, fault):
    """Subproblem.solve that works for ``k`` calls, then returns/raises ``fault()``."""
    original = Subproblem.solve
    calls = [0]

    def solve(self, settings, **kw):
        calls[0] += 1
        if calls[0] > k:
            return fault()
        return original(self, settings, **kw)

    return solve, calls


def test_baseline_converges():
    sol = sr.solve(brachistochrone(), nodes=NODES)
    assert sol.status is sr.Status.CONVERGED and sol.success
    assert sol.tf == pytest.approx(1.8013, abs=2e-3)


# --- (a) Clarabel failure ----------------------------------------------------------------------
def test_clarabel_failing_from_the_start_is_subproblem_failed(monkeypatch):
    monkeypatch.setattr(Subproblem, "solve",
                        lambda self, settings, **kw: SubproblemResult(SubproblemStatus.FAILED,
                                                                      "test"))
    sol = sr.solve(brachistochrone(), nodes=NODES)
    assert sol.status is sr.Status.SUBPROBLEM_FAILED
    opts = sr.Options()
    assert sol.message.startswith(f"Clarabel failed {opts.max_subproblem_retries + 1} times in a "
                                  "row (last: test)")
    assert sol.history == ()  # no subproblem was solved, so no iteration was recorded
    _assert_solution_shape(sol)
    # the best iterate is then the projected initial guess, with its boundary values
    assert sol.tf == 2.0 and sol.final["x"] == 10.0 and sol.final["y"] == -5.0
    assert sol.report and sol.report[0]["kind"] == "dynamics"


def test_clarabel_failing_midway_keeps_the_best_iterate_and_history(monkeypatch):
    # one Clarabel solve per iteration (no second-order corrections): the first two
    # iterations run, then every solve fails
    linear = dict(second_order_correction=0)
    two = sr.solve(brachistochrone(), nodes=NODES, max_iterations=2, **linear)
    assert two.status is sr.Status.MAX_ITERATIONS and len(two.history) == 2
    solve, calls = _failing_after(2, lambda: SubproblemResult(SubproblemStatus.FAILED, "test"))
    monkeypatch.setattr(Subproblem, "solve", solve)
    sol = sr.solve(brachistochrone(), nodes=NODES, **linear)
    assert sol.status is sr.Status.SUBPROBLEM_FAILED
    assert "Clarabel failed 6 times in a row (last: test)" in sol.message
    assert calls[0] == 2 + 6
    _assert_solution_shape(sol)
    assert [r.iteration for r in sol.history] == [1, 2]
    # the same two iterations as a solve stopped after them (all but the timings)
    same = ("objective", "penalized_cost", "rho", "step", "radius", "accepted", "virtual")
    assert ([[getattr(r, k) for k in same] for r in sol.history]
            == [[getattr(r, k) for k in same] for r in two.history])
    # the returned trajectory is the last accepted iterate, the same as after 2 iterations
    np.testing.assert_array_equal(sol.X, two.X)
    np.testing.assert_array_equal(sol.U, two.U)
    assert sol.tf == two.tf


# --- (b) NaN in the dynamics partway through ---------------------------------------------------
def _nan_after(k: int):
    """The dynamics, returning NaN for dv/dt from its (k+1)-th call on."""
    calls = [0]

    def dynamics(s, c, p):
        calls[0] += 1
        out = _dynamics(s, c, p)
        if calls[0] > k:
            out["v"] = out["v"] * np.nan
        return out

    return dynamics, calls


def _calls_of(**kw) -> tuple[int, sr.Solution]:
    counting, calls = _nan_after(10 ** 9)
    sol = sr.solve(brachistochrone(dynamics=counting), nodes=NODES, **kw)
    return calls[0], sol


def test_dynamics_nan_at_the_first_linearization_is_numerical_error():
    m = brachistochrone()
    dynamics, calls = _nan_after(0)
    m.dynamics(dynamics)
    with pytest.raises(sr.ModelError, match=r"derivative of 'v' is nan at the default guess"):
        m.freeze()  # freeze() evaluates the function, so NaN from the start is refused there
    dynamics, calls = _nan_after(2)  # freeze makes 2 calls (values, complex step); then NaN
    sol = sr.solve(brachistochrone(dynamics=dynamics), nodes=NODES)
    assert calls[0] > 2
    assert sol.status is sr.Status.NUMERICAL_ERROR
    assert sol.message.startswith("non-finite value at the initial guess: ")
    assert sol.iterations == 0 and sol.history == ()
    # names the quantity, the state and the node
    assert "derivative of state v at node" in sol.message, sol.message


def test_numerical_error_names_the_state_whose_derivative_is_nan():
    dynamics, _ = _nan_after(2)
    sol = sr.solve(brachistochrone(dynamics=dynamics), nodes=NODES)
    assert sol.status is sr.Status.NUMERICAL_ERROR
    assert "state v" in sol.message, sol.message


def test_dynamics_nan_after_the_first_iteration_is_numerical_error_with_the_best_iterate():
    first, one = _calls_of(max_iterations=1)  # the calls of freeze + iteration 1
    assert one.history[0].accepted
    dynamics, calls = _nan_after(first)
    sol = sr.solve(brachistochrone(dynamics=dynamics), nodes=NODES)
    assert sol.status is sr.Status.NUMERICAL_ERROR
    assert sol.message.startswith("non-finite values at every trial step: ")
    assert "derivative of state v at node" in sol.message, sol.message
    _assert_solution_shape(sol)
    hist = sol.history
    assert len(hist) >= 2 and hist[0].accepted and not any(r.accepted for r in hist[1:])
    assert all(np.isnan(r.objective) and r.rho == -np.inf for r in hist[1:])
    # the trust region shrank at every NaN trial until below radius_min
    assert hist[-1].radius / sr.Options().shrink < sr.Options().radius_min
    # the returned iterate is iteration 1's, the last finite accepted one
    np.testing.assert_array_equal(sol.X, one.X)
    assert sol.tf == one.tf


# --- (c) KeyboardInterrupt inside the loop -----------------------------------------------------
def test_keyboard_interrupt_in_the_loop_is_interrupted(monkeypatch):
    def interrupt():
        raise KeyboardInterrupt

    solve, calls = _failing_after(2, interrupt)  # the 3rd Clarabel call raises
    monkeypatch.setattr(Subproblem, "solve", solve)
    sol = sr.solve(brachistochrone(), nodes=NODES)
    assert calls[0] == 3
    assert sol.status is sr.Status.INTERRUPTED
    assert sol.message.startswith("interrupted; the best (last accepted) iterate is returned")
    _assert_solution_shape(sol)
    done = len(sol.history)
    assert done >= 1 and sol.history[-1].iteration == done
    monkeypatch.undo()
    # the iterations before the interrupt are exactly those of a solve stopped there
    ref = sr.solve(brachistochrone(), nodes=NODES, max_iterations=done)
    assert [r.objective for r in sol.history] == [r.objective for r in ref.history]
    np.testing.assert_array_equal(sol.X, ref.X)
    assert sol.tf == ref.tf


# --- (d) iteration limit -------------------------------------------------------------------------
def test_max_iterations():
    sol = sr.solve(brachistochrone(), nodes=NODES, max_iterations=2)
    assert sol.status is sr.Status.MAX_ITERATIONS
    assert sol.success is False and sol.status.success is False
    assert sol.message.startswith("stopping test not passed after 2 iterations")
    assert len(sol.history) == 2 and sol.iterations == 2
    _assert_solution_shape(sol)
    # the open defects are named, by state, in the message and the report
    assert sol.report and sol.report[0]["constraint"].startswith("dynamics of ")
    assert sol.report[0]["summary"] in sol.message


# --- (e) contradictions --------------------------------------------------------------------------
def test_final_time_too_short_is_infeasible():
    m = brachistochrone("brachistochrone-rush")
    m.final_time(bounds=(0.1, 1.0), guess=1.0)  # the fastest descent takes 1.80 s
    m.minimize(m.tf)
    sol = sr.solve(m, nodes=NODES)
    assert sol.status is sr.Status.INFEASIBLE
    assert "with nonzero virtual controls or buffers" in sol.message
    assert sol.tf == pytest.approx(1.0)
    _assert_solution_shape(sol)
    assert sol.report[0]["kind"] == "dynamics" and sol.report[0]["max"] > 1e-3


def test_contradictory_terminal_condition_is_infeasible():
    m = brachistochrone("brachistochrone-z")
    m.state("z", bounds=(-10, 10), initial=0.0, final=5.0, units="m")  # but dz/dt = 0
    m.dynamics(lambda s, c, p: {**_dynamics(s, c, p), "z": 0.0 * s.x})
    m.minimize(m.tf)
    sol = sr.solve(m, nodes=NODES)
    assert sol.status is sr.Status.INFEASIBLE
    assert "dynamics of z: virtual control/defect up to 0.5" in sol.message
    assert [e["constraint"] for e in sol.report] == ["dynamics of z"]
    # the total defect of z is the contradiction, 5 m, spread over the intervals
    assert sol.report[0]["max"] * (NODES - 1) == pytest.approx(5.0, rel=1e-3)


def test_impossible_path_limit_is_infeasible():
    m = brachistochrone("brachistochrone-floor")
    m.path_constraint("floor", lambda s, c, p: s.y, lower=-4.0, units="m")  # but y(tf) = -5
    m.minimize(m.tf)
    sol = sr.solve(m, nodes=NODES)
    assert sol.status is sr.Status.INFEASIBLE
    assert "path constraint floor (lower limit -4) exceeded by up to 1" in sol.message
    path = [e for e in sol.report if e["kind"] == "path"]
    assert path and path[0]["constraint"] == "floor" and path[0]["max"] == pytest.approx(1.0)


# --- faults the loop does not yet turn into a status ----------------------------------------------
def test_user_function_raising_midway_ends_in_a_status():
    first, one = _calls_of(max_iterations=1)  # the calls of freeze + iteration 1
    calls = [0]

    def dynamics(s, c, p):
        calls[0] += 1
        if calls[0] > first:
            raise ZeroDivisionError("boom")
        return _dynamics(s, c, p)

    sol = sr.solve(brachistochrone(dynamics=dynamics), nodes=NODES)
    assert sol.status is sr.Status.NUMERICAL_ERROR
    assert "ZeroDivisionError raised while evaluating the model: boom" in sol.message
    # the last accepted iterate and the history so far are kept
    assert len(sol.history) >= 1 and sol.history[0].accepted
    np.testing.assert_array_equal(sol.X, one.X)


def test_unexpected_solver_exception_ends_in_a_status(monkeypatch):
    def crash():
        raise RuntimeError("solver crashed")

    solve, _ = _failing_after(2, crash)
    monkeypatch.setattr(Subproblem, "solve", solve)
    sol = sr.solve(brachistochrone(), nodes=NODES)
    assert sol.status is sr.Status.SUBPROBLEM_FAILED


# --- (d) the non-finite check itself ---------------------------------------------------------
def test_nonfinite_location_names_each_array_and_passes_huge_finite_values():
    from dataclasses import replace

    from scvx_reentry.model.guess import guess_on_grid
    from scvx_reentry.scvx.diagnostics import nonfinite_location
    from scvx_reentry.transcription import FunctionEvaluator, Grid
    from scvx_reentry.transcription.linearize import Reference, linearize

    spec = brachistochrone().freeze()
    grid = Grid.from_nodes(NODES)
    ref = Reference(*guess_on_grid(spec, grid.tau, None))
    lin = linearize(spec, FunctionEvaluator(spec, spec.merged_parameters(None)), grid, ref, 4)
    assert nonfinite_location(spec, grid, ref, lin) == ""

    def spoiled(array, value, index):
        out = array.copy()
        out[index] = value
        return out

    disc = lin.disc
    cases = [
        (replace(ref, X=spoiled(ref.X, np.nan, (3, 1))), lin, "state y at node/interval 3"),
        (ref, replace(lin, disc=replace(disc, x_prop=spoiled(disc.x_prop, np.inf, (2, 0)))),
         "propagated state x at node/interval 2"),
        (ref, replace(lin, disc=replace(disc, A=spoiled(disc.A, np.nan, (4, 2, 0)))),
         "state-transition matrix row of v at node/interval 4"),
        (ref, replace(lin, cost_grad_z=spoiled(lin.cost_grad_z, -np.inf, (0, 0))),
         "objective or its gradient"),
    ]
    for r, ln, text in cases:
        assert nonfinite_location(spec, grid, r, ln).startswith(text)
    # finite values whose sum overflows are finite: the full check runs and finds nothing
    huge = replace(lin, disc=replace(disc, A=np.full_like(disc.A, 1e308)))
    assert nonfinite_location(spec, grid, ref, huge) == ""


def test_nonfinite_value_at_an_interior_path_point_is_located():
    # between the nodes the RK4 substeps are not projected on the bounds, so a path
    # constraint can be NaN there while every node value is finite
    from types import SimpleNamespace

    from scvx_reentry.scvx.diagnostics import nonfinite_location
    from scvx_reentry.transcription.grid import Grid

    m = sr.Model("interior-nan")
    m.state("x", bounds=(0, 1), initial=0.0, final=1.0)
    m.control("u", bounds=(0, 1))
    m.final_time(fixed=1.0)
    m.dynamics(lambda s, c, p: {"x": c.u})
    m.minimize(m.tf)
    spec = m.freeze()
    N, K, P = 4, 3, 2
    ref = SimpleNamespace(X=np.zeros((N, 1)), U=np.zeros((N, 1)), tf=1.0)
    disc = SimpleNamespace(x_prop=np.zeros((K, 1)), A=None, Bm=None, Bp=None)
    g_int = np.zeros((1, K, P))
    lin = SimpleNamespace(disc=disc, g=np.zeros((1, N)), G=None, cost=0.0, cost_grad_z=None,
                          g_int=g_int, G_int=None)
    grid = Grid.uniform(N)
    assert nonfinite_location(spec, grid, ref, lin) == ""
    g_int[0, 2, 1] = np.nan
    assert nonfinite_location(spec, grid, ref, lin) == (
        "path constraint side 0 inside interval 2 (tau=0.6667), interior point 1")
    g_int[0, 2, 1] = 0.0
    lin.G = np.zeros((1, N, 2))
    lin.G[0, 3, 1] = np.inf  # one entry of a node gradient (this branch raised IndexError)
    assert nonfinite_location(spec, grid, ref, lin) == "gradient of path constraint side 0 at node 3"
    lin.G[0, 3, 1] = 0.0
    lin.G_int = np.zeros((1, K, P, 3))
    lin.G_int[0, 1, 0, 2] = np.inf
    assert nonfinite_location(spec, grid, ref, lin).startswith(
        "gradient of path constraint side 0 inside interval 1")
