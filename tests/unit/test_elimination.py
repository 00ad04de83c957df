"""convex/elimination.py: the QP without CVXPY's sum-of-squares variables is the same QP.

Reference: the full QP as CVXPY hands it to Clarabel, solved by Clarabel; the reduced one
must give the same primal solution, the same objective and, expanded, a point that meets
the full QP's KKT conditions.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest
import scipy.sparse as sp
from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import CLARABEL

from scvx_reentry.convex.elimination import QuadraticElimination


def _qp(seed=0, soc=False):
    rng = np.random.default_rng(seed)
    n, k, m = 12, 4, 5
    x = cp.Variable(n)
    H = [cp.Parameter((3, 3), value=rng.normal(size=(3, 3))) for _ in range(k)]
    r = cp.Parameter((k, 3), value=rng.normal(size=(k, 3)))
    # blocks on overlapping slices, as the interval blocks share u_{k+1} and t_f
    cost = sum(cp.sum_squares(H[i] @ x[[2 * i, 2 * i + 1, n - 1]] - r[i]) for i in range(k))
    cost = 0.5 * cost + rng.normal(size=n) @ x
    A = rng.normal(size=(m, n))
    cons = [A @ x == rng.normal(size=m), x >= -1.0, x <= 1.0]
    if soc:
        cons.append(cp.norm(x[:3]) <= 2.0)
    prob = cp.Problem(cp.Minimize(cost), cons)
    data = prob.get_problem_data(cp.CLARABEL)[0]
    return data


def _solve(data):
    return CLARABEL().solve_via_data(data, False, False, {})


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_reduced_qp_has_the_full_qps_solution(seed):
    data = _qp(seed)
    elim = QuadraticElimination.find(data)
    assert elim is not None and elim.columns.size == 4 * 3  # one t per row of H_i
    red = elim.reduce(data)
    assert red["A"].shape == (data["A"].shape[0] - 12, data["A"].shape[1] - 12)
    assert red["dims"].zero == data["dims"].zero - 12
    assert np.all(sp.triu(red["P"]).toarray() == red["P"].toarray())  # upper triangle
    full, small = _solve(data), _solve(red)
    assert str(full.status) == str(small.status) == "Solved"
    back = elim.expand(small, data)
    np.testing.assert_allclose(back.x, full.x, atol=1e-7)
    assert abs(back.obj_val - full.obj_val) <= 1e-7 * (1 + abs(full.obj_val))
    # the expanded point meets the full QP's KKT conditions: stationarity, its rows
    P = data["P"] + sp.triu(data["P"], 1).T
    np.testing.assert_allclose(P @ back.x + data["c"] + data["A"].T @ back.z, 0.0, atol=1e-7)
    np.testing.assert_allclose(data["A"] @ back.x + back.s, data["b"], atol=1e-7)
    zero = data["dims"].zero
    assert np.all(back.z[zero:] >= -1e-9) and np.all(back.s[zero:] >= -1e-9)
    assert np.all(back.s[:zero] == 0.0)


def test_the_reduction_follows_new_parameter_values_of_the_same_pattern():
    a, b = _qp(0), _qp(5)  # same structure, other numbers
    elim = QuadraticElimination.find(a)
    assert elim.matches(b)
    assert not elim.matches(_qp(0, soc=True))  # another pattern: its positions mean nothing
    back = elim.expand(_solve(elim.reduce(b)), b)
    np.testing.assert_allclose(back.x, _solve(b).x, atol=1e-7)


def test_nothing_to_eliminate_without_squares_or_with_other_cones():
    x = cp.Variable(3)
    lp = cp.Problem(cp.Minimize(cp.sum(x)), [x >= 0, cp.sum(x) == 1])
    assert QuadraticElimination.find(lp.get_problem_data(cp.CLARABEL)[0]) is None
    assert QuadraticElimination.find(_qp(0, soc=True)) is None
