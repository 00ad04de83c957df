"""Second-order corrections re-solved on the active set (convex/active_set.py) give the
full QP's solution when the active set holds, and refuse when it does not."""

from __future__ import annotations

import clarabel
import numpy as np
import pytest
import scipy.sparse as sp

import scvx_reentry as sr
from problems.brachistochrone import brachistochrone
from scvx_reentry.convex.active_set import ActiveSetQP, no_progress
from scvx_reentry.scvx.loop import _Loop
from scvx_reentry.transcription import Grid


def qp(b_eq: float):
    """min 1/2 |x|^2 + q.x  s.t.  sum(x) = b_eq, x <= 1 (Clarabel form A x + s = b)."""
    n = 6
    q = np.array([-3.0, -2.0, -1.0, 0.5, 1.0, 2.0])
    A = sp.vstack([sp.csr_matrix(np.ones((1, n))), sp.eye(n)], format="csc")
    b = np.concatenate([[b_eq], np.ones(n)])
    P = sp.eye(n, format="csc")
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    cones = [clarabel.ZeroConeT(1), clarabel.NonnegativeConeT(n)]
    sol = clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()
    return P, q, A, b, sol


def test_same_active_set_reproduces_the_qp_solution():
    P, q, A, b, sol = qp(1.0)
    act = ActiveSetQP(P, q, A, b, 1, 6, np.array(sol.s), np.array(sol.z))
    assert act.active.size >= 1  # x_0 = 1 is at its bound
    again = act.solve(b)
    np.testing.assert_allclose(again.x, sol.x, atol=1e-6)
    # a small move of the equality keeps the active set: same answer as a full solve
    P, q, A, b2, sol2 = qp(1.1)
    moved = act.solve(b2)
    assert moved is not None
    np.testing.assert_allclose(moved.x, sol2.x, atol=1e-6)


def test_a_degenerate_row_starts_outside_the_working_set_and_enters_when_violated():
    """active_rows holds a row only with slack below multiplier AND a multiplier above the
    dual tolerance: a row with both near zero (degenerate) starts outside the set."""
    s = np.array([0.0, 1e-12, 1e-12, 0.5, 1e-13])
    z = np.array([7.0, 2.0, 1e-11, 0.0, 5e-12])
    # row 0 is an equality; rows 1-4 inequalities: strongly active, degenerate, inactive,
    # degenerate with s < z
    np.testing.assert_array_equal(ActiveSetQP.active_rows(s, z, 1, 4),
                                  [True, False, False, False])
    # min 1/2 |x|^2 + q.x s.t. x_0 <= 1, x_1 <= 1, x_2 <= 0 (x_3 free): x = (1, 1, 0, -0.5),
    # where x_2 <= 0 holds with zero slack and zero multiplier
    P = sp.eye(4, format="csc")
    q = np.array([-2.0, -2.0, 0.0, 0.5])
    A = sp.csc_matrix(np.eye(4)[:3])
    b = np.array([1.0, 1.0, 0.0])
    s0 = np.array([0.0, 0.0, 1e-12])
    z0 = np.array([1.0, 1.0, 2e-12])  # s < z: the rule without the tolerance held it
    act = ActiveSetQP(P, q, A, b, 0, 3, s0, z0)
    np.testing.assert_array_equal(act.active, [0, 1])
    # a new q pushes x_2 up: the degenerate row is violated and enters
    act.q = np.array([-2.0, -2.0, -1.0, 0.5])
    out = act.solve(b)
    assert out is not None and act.refusal == ""
    np.testing.assert_allclose(out.x, [1.0, 1.0, 0.0, -0.5], atol=1e-7)
    np.testing.assert_array_equal(act.active, [0, 1, 2])
    assert out.z[2] == pytest.approx(1.0, abs=1e-7)


def test_a_move_that_violates_an_inactive_constraint_is_refused():
    P, q, A, b, sol = qp(1.0)
    act = ActiveSetQP(P, q, A, b, 1, 6, np.array(sol.s), np.array(sol.z))
    _, _, _, b_far, _ = qp(8.0)  # pushes the free x above their bound 1
    assert act.solve(b_far) is None


def test_subproblem_correction_equals_a_full_solve():
    spec = brachistochrone().freeze()
    # (without the control smoothing the third subproblem's solution is vertex-like,
    # which the last check needs)
    loop = _Loop(spec, Grid.uniform(11), sr.Options(max_iterations=3, control_smoothing=0.0),
                 spec.merged_parameters(None), None)
    loop.run()
    sub = loop.sub
    sub.solve({})
    c = np.array(sub.P["c"].value)
    sub.set_parameters({"c": c + 1e-8})
    corrected = sub.solve({}, correction=True)
    assert corrected.method == "active-set"
    sub._last = None  # force Clarabel on the same data
    full = sub.solve({})
    assert full.method == "clarabel"
    # Clarabel's interior-point answer sits ~1e-6 off the vertex the active set describes
    np.testing.assert_allclose(corrected.X, full.X, atol=1e-5)
    np.testing.assert_allclose(corrected.U, full.U, atol=1e-5)
    # a larger move over-determines this vertex-like solution: refused, Clarabel solves
    sub.set_parameters({"c": c + 1e-4})
    assert sub.solve({}, correction=True).method == "clarabel"

@pytest.mark.parametrize("b_new", [4.5, -3.0])
def test_a_changed_active_set_is_found_by_the_working_set_method(b_new):
    """From the solution at sum(x) = 1, a larger sum puts more x at their bound 1 and a
    smaller one frees x_0: the working-set method finds the new active set and Clarabel's
    answer, with the working-set changes reported as iterations."""
    P, q, A, b, sol = qp(1.0)
    act = ActiveSetQP(P, q, A, b, 1, 6, np.array(sol.s), np.array(sol.z))
    before = act.active.copy()
    _, _, _, b2, sol2 = qp(b_new)
    moved = act.solve(b2)
    assert moved is not None, act.refusal
    assert moved.iterations >= 1 and not np.array_equal(act.active, before)
    np.testing.assert_allclose(moved.x, sol2.x, atol=1e-6)
    assert np.all(moved.z[1:] >= 0)  # the inequalities; z[0] is the equality's multiplier
    assert np.all((A @ moved.x)[1:] <= b2[1:] + 1e-9)


def test_a_qp_of_the_same_pattern_reuses_the_ordering_and_gives_its_own_answer():
    """A solver built with ``previous`` of the same sparsity pattern refactorizes the kept
    factorization (no new ordering) and still returns its own QP's solution, also its
    objective value; a QP of another pattern gets a factorization of its own."""
    P, q, A, b, sol = qp(1.0)
    first = ActiveSetQP(P, q, A, b, 1, 6, np.array(sol.s), np.array(sol.z))
    q2 = q + np.array([0.3, -0.2, 0.1, 0.0, -0.4, 0.2])
    P2 = 2.0 * P
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    cones = [clarabel.ZeroConeT(1), clarabel.NonnegativeConeT(6)]
    ref = clarabel.DefaultSolver(P2, q2, A, b, cones, settings).solve()
    second = ActiveSetQP(P2, q2, A, b, 1, 6, np.array(ref.s), np.array(ref.z), previous=first)
    assert second.lu is first.lu and second._st is first._st
    got = second.solve(b)
    assert got is not None, second.refusal
    np.testing.assert_allclose(got.x, ref.x, atol=1e-6)
    np.testing.assert_allclose(got.obj_val, ref.obj_val, rtol=1e-6)
    # another pattern: an extra off-diagonal entry in P
    P3 = (P2 + sp.csc_matrix(([0.1, 0.1], ([0, 1], [1, 0])), shape=(6, 6))).tocsc()
    ref3 = clarabel.DefaultSolver(sp.triu(P3, format="csc"), q2, A, b, cones, settings).solve()
    third = ActiveSetQP(P3, q2, A, b, 1, 6, np.array(ref3.s), np.array(ref3.z),
                        previous=second)
    assert third._st is not second._st and third.lu is not second.lu
    got3 = third.solve(b)
    assert got3 is not None, third.refusal
    np.testing.assert_allclose(got3.x, ref3.x, atol=1e-6)
    np.testing.assert_allclose(got3.obj_val, ref3.obj_val, rtol=1e-6)


def test_a_hot_started_subproblem_equals_a_full_solve():
    """A changed subproblem (objective gradient, box) solved by the working-set method from
    the last solution's active set gives Clarabel's answer on the same data."""
    spec = brachistochrone().freeze()
    loop = _Loop(spec, Grid.uniform(11), sr.Options(max_iterations=4, qp_hot_start=False),
                 spec.merged_parameters(None), None)
    loop.run()
    sub = loop.sub
    sub.solve({})  # the last subproblem, by Clarabel
    # a new objective gradient and a slightly smaller box (trust region and bounds)
    cz = np.array(sub.P["c_z"].value)
    lo, hi = np.array(sub.P["u_lo"].value), np.array(sub.P["u_hi"].value)
    sub.set_parameters({"c_z": 1.001 * cz, "u_hi": hi - 1e-4 * (hi - lo)})
    hot = sub.solve({}, hot_start=True)
    assert hot.method == "active-set"
    obj_hot = sub._last["raw"].obj_val  # the QP objective (without CVXPY's constant)
    sub.reset()
    assert sub.solve({}, hot_start=True).method == "clarabel"  # nothing to start from
    full = sub.solve({})
    obj_full = sub._last["raw"].obj_val
    # the same optimal value; the point agrees to the accuracy of Clarabel's interior
    # point on this degenerate QP (its L1 penalties make faces of optima)
    assert abs(obj_hot - obj_full) <= 1e-7 * max(1.0, abs(obj_full))
    assert obj_hot <= obj_full + 1e-9 * max(1.0, abs(obj_full))
    np.testing.assert_allclose(hot.X, full.X, atol=1e-4)
    np.testing.assert_allclose(hot.U, full.U, atol=1e-4)
    np.testing.assert_allclose(hot.tf, full.tf, rtol=1e-5)


def test_a_solve_does_not_depend_on_the_solves_before_it():
    """The compiled subproblem is shared by solves of the same structure; the hot start
    must not carry one solve's active set into the next."""
    m = brachistochrone()
    first = sr.solve(m, nodes=11)
    sr.solve(m, nodes=11, parameters={"g": 3.71})  # another solve in between
    again = sr.solve(m, nodes=11)
    assert [r.penalized_cost for r in first.history] == [r.penalized_cost for r in again.history]
    for name in ("x", "y", "v", "theta"):
        np.testing.assert_array_equal(first[name], again[name])


def test_each_inequality_is_met_to_its_own_scale():
    """A row with a small right-hand side is met to ~1e-8 of its own size, not of the
    largest |b| of the QP: with a tolerance relative to max|b| (~500 here) the working set
    returned x_0 = 1 on a row x_0 <= 1 - 2e-6 (a linearized path constraint left violated
    by that much, with a zero buffer, made the SCvx ratio test crawl)."""
    P = sp.eye(2, format="csc")
    q = np.array([-1.0, 0.0])  # unconstrained minimum x = (1, 0)
    A = sp.csc_matrix(np.array([[1.0, 0.0], [0.0, 1.0]]))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    cones = [clarabel.NonnegativeConeT(2)]
    b_loose = np.array([2.0, 500.0])  # neither row active at (1, 0)
    sol = clarabel.DefaultSolver(P, q, A, b_loose, cones, settings).solve()
    act = ActiveSetQP(P, q, A, b_loose, 0, 2, np.array(sol.s), np.array(sol.z))
    assert act.active.size == 0
    b = np.array([1.0 - 2e-6, 500.0])
    moved = act.solve(b)
    assert moved is not None, act.refusal
    assert np.all(A @ moved.x <= b + 1e-12)
    np.testing.assert_allclose(moved.x, [1.0 - 2e-6, 0.0], atol=1e-12)


def test_two_violated_bounds_of_one_variable_enter_one_at_a_time():
    """x_0 has two upper bounds (2 and 1.8). From a solution where both are inactive, a
    move of the equality violates both; as equalities together they would fix x_0 at 2
    and at 1.8, a working set no point meets. The most violated one enters alone, the
    other is then met: Clarabel's answer, x_0 = 1.8."""
    n = 6
    q = np.array([-3.0, -2.0, -1.0, 0.5, 1.0, 2.0])
    A = sp.vstack([sp.csr_matrix(np.ones((1, n))), sp.eye(n),
                   sp.csr_matrix(([1.0], ([0], [0])), shape=(1, n))], format="csc")
    P = sp.eye(n, format="csc")
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    cones = [clarabel.ZeroConeT(1), clarabel.NonnegativeConeT(n + 1)]

    def data(b_eq):
        b = np.concatenate([[b_eq], np.full(n, 2.0), [1.8]])
        return b, clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()

    b, sol = data(-12.0)
    act = ActiveSetQP(P, q, A, b, 1, n + 1, np.array(sol.s), np.array(sol.z))
    assert act.active.size == 0  # x_0 = 0.58: no bound active
    b2, sol2 = data(1.0)
    moved = act.solve(b2)
    assert moved is not None, act.refusal
    np.testing.assert_allclose(moved.x, sol2.x, atol=1e-6)
    assert moved.x[0] == pytest.approx(1.8, abs=1e-9)
    np.testing.assert_array_equal(act.active, [1 + n])  # the 1.8 bound, not the 2


def test_without_the_working_set_clarabel_solves_every_qp_to_the_same_answer():
    spec = brachistochrone().freeze()
    default = sr.solve(spec, nodes=21)
    plain = sr.solve(spec, nodes=21, qp_working_set=False)
    assert default.status is plain.status is sr.Status.CONVERGED
    assert any(r.t_active_set > 0 for r in default.history)
    assert all(r.t_active_set == 0 for r in plain.history)
    # every QP went to Clarabel: one solve per subproblem and per correction
    assert sum(r.solves for r in plain.history) > sum(r.solves for r in default.history)
    assert plain.objective == pytest.approx(default.objective, rel=1e-6)


def test_working_set_gives_up_only_without_progress():
    assert not no_progress([30, 20, 10], 10)  # too few changes to judge
    falling = list(range(40, 15, -1))  # one violation fewer per change
    assert not no_progress(falling, 10)
    cycle = [15, 13, 15] * 7  # the same counts again and again (a cycle)
    assert no_progress(cycle, 10)
    late = [9, 12, 11, 10, 10, 10, 9, 9, 9, 9, 10, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 8]
    assert not no_progress(late, 10)  # a new low in the last 10 changes: keep going
    assert no_progress(late[:-1], 10)


def test_every_negative_multiplier_leaves_in_one_change():
    """From a set where all six bounds x_i <= 1 are active (the solution for q = -3), a
    new q = 1 makes all six multipliers negative at a feasible point: they leave together,
    and one change solves the QP (x = -1), even with a single change allowed."""
    n = 6
    P, A, b = sp.eye(n, format="csc"), sp.eye(n, format="csc"), np.ones(n)
    act = ActiveSetQP(P, np.ones(n), A, b, 0, n, np.zeros(n), np.full(n, 2.0))
    assert act.active.size == n
    act.MAX_CHANGES = 1
    out = act.solve(b)
    assert out is not None, act.refusal
    assert out.iterations == 1
    np.testing.assert_allclose(out.x, -np.ones(n), atol=1e-9)
    assert act.active.size == 0


def _clarabel(P, q, A, b, nonneg):
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    return clarabel.DefaultSolver(P, q, A, b, [clarabel.NonnegativeConeT(nonneg)],
                                  settings).solve()


def test_after_the_drop_the_point_steps_only_to_the_first_row_in_its_way():
    """min 1/2|x|^2 + q.x, x <= 1, x0 + x1 <= 1.5, -(x2 + x3) <= 1. For q = -3 the bounds
    of x2..x5 and the first coupling row are active. For the new q the bounds' multipliers
    are negative: they leave, and the new KKT point (x2 = x3 = -1) would cross the second
    coupling row; the primal step stops on it (x2 = x3 = -0.5), the row enters, and the
    next KKT point is the QP's solution, as Clarabel's."""
    n = 6
    rows = np.vstack([np.eye(n), [1, 1, 0, 0, 0, 0], [0, 0, -1, -1, 0, 0]])
    A, b, P = sp.csc_matrix(rows), np.concatenate([np.ones(n), [1.5, 1.0]]), sp.eye(n, format="csc")
    start = _clarabel(P, -3.0 * np.ones(n), A, b, n + 2)
    act = ActiveSetQP(P, np.array([-3.0, -3.0, 1.0, 1.0, 1.0, 1.0]), A, b, 0, n + 2,
                      np.array(start.s), np.array(start.z))
    np.testing.assert_array_equal(act.active, [2, 3, 4, 5, 6])
    out = act.solve(b)
    assert out is not None, act.refusal
    assert out.iterations == 2  # the four bounds leave; the row in the step's way enters
    np.testing.assert_array_equal(act.active, [6, 7])
    ref = _clarabel(P, act.q, A, b, n + 2)
    np.testing.assert_allclose(out.x, ref.x, atol=1e-7)
    np.testing.assert_allclose(out.x, [0.75, 0.75, -0.5, -0.5, -1.0, -1.0], atol=1e-9)


def test_a_replay_of_recorded_attempts_gives_the_live_outcomes(load_script):
    """benchmarks/working_set_replay.py: the attempts recorded during a solve, replayed
    with this tree's ActiveSetQP, are solved or refused as they were in the solve, and
    every refusal says why."""
    replay = load_script("benchmarks/working_set_replay.py")
    model = brachistochrone().freeze()
    events = replay.record_events(lambda: sr.solve(model, nodes=21))
    live = [e[3] for e in events if e[0] == "solve"]
    assert sum(live) > 0
    seconds, results, refusals = replay.replay_events(ActiveSetQP, events)
    assert [r is not None for r in results] == live
    assert all((r is None) == bool(why) for r, why in zip(results, refusals))


def test_a_refusal_kind_drops_the_numbers_and_the_parenthesis():
    why = "not optimal after 12 changes (3 violated inequalities, 15 negative multipliers)"
    assert ActiveSetQP.refusal_kind(why) == "not optimal after # changes"
    assert ActiveSetQP.refusal_kind("") == ""


@pytest.mark.parametrize("filler, solved", [(1000, False), (7500, True)])
def test_the_move_limit_grows_with_the_number_of_inequalities(filler, solved):
    """70 upper bounds of x_0 (1.8, 1.801, ...) become violated at once. Among 1000 other,
    inactive rows that is more than the 60 moves allowed (a refusal before any change);
    among 7500 the limit is 1 % of the rows (75) and the most violated bound enters,
    as Clarabel's answer has it."""
    n, k = 6, 70
    q = np.array([-3.0, -2.0, -1.0, 0.5, 1.0, 2.0])
    e0 = sp.csr_matrix((np.ones(k), (np.arange(k), np.zeros(k))), shape=(k, n))
    e1 = sp.csr_matrix((np.ones(filler), (np.arange(filler), np.ones(filler))),
                       shape=(filler, n))
    A = sp.vstack([sp.csr_matrix(np.ones((1, n))), e0, e1], format="csc")
    P = sp.eye(n, format="csc")
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    cones = [clarabel.ZeroConeT(1), clarabel.NonnegativeConeT(k + filler)]

    def data(b_eq):
        b = np.concatenate([[b_eq], 1.8 + 1e-3 * np.arange(k), np.full(filler, 100.0)])
        return b, clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()

    b, sol = data(-12.0)
    act = ActiveSetQP(P, q, A, b, 1, k + filler, np.array(sol.s), np.array(sol.z))
    assert act.active.size == 0 and act.max_moves == max(60, (k + filler) // 100)
    b2, sol2 = data(1.0)
    moved = act.solve(b2)
    if not solved:
        assert moved is None and act.refusal.startswith(f"not optimal after 0 changes ({k} ")
        return
    assert moved is not None, act.refusal
    np.testing.assert_allclose(moved.x, sol2.x, atol=1e-6)
    assert moved.x[0] == pytest.approx(1.8, abs=1e-9)
