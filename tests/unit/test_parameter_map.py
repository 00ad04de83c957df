"""CVXPY's compiled parameter map applied directly (scvx_reentry.convex.parameter_map):
the same problem data as ``get_problem_data``, to the bit, or no map at all."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest
from cvxpy import settings as s

import scvx_reentry as sr
from scvx_reentry.convex import clear_cache, get_subproblem
from scvx_reentry.convex.parameter_map import ParameterMap, _equal
from scvx_reentry.convex.subproblem import BlockParameter

from test_subproblem import N, OPTS, brachistochrone


@pytest.fixture(autouse=True)
def empty_cache():
    clear_cache()
    yield
    clear_cache()


def _same_as_cvxpy(problem, pmap) -> bool:
    """Whether the map's data equal CVXPY's for the current values (all four arrays and
    the objective's constant), without counting a check."""
    data, _, inv = problem.get_problem_data(cp.CLARABEL)
    ours, _, our_inv = pmap.apply()
    return (ours.keys() == data.keys()
            and all(_equal(ours[k], data[k]) for k in (s.P, s.C, s.A, s.B) if k in data)
            and our_inv[-1][s.OFFSET] == inv[-1][s.OFFSET])


def _perturb(params, rng) -> None:
    """New values for the Parameters ``params`` (nonnegative ones stay so; sparse and
    block-sparse ones keep their pattern)."""
    for p in params:
        if isinstance(p, BlockParameter):
            p.assign(rng.standard_normal((p.K, p.a, p.b)))
            continue
        if p.attributes["sparsity"]:
            rows, cols = p.attributes["sparsity"]
            v = np.zeros(p.shape)
            v[rows, cols] = rng.standard_normal(len(rows))
            p.value = v
            continue
        v = np.asarray(p.value, float)
        new = v * (1 + 0.3 * rng.standard_normal(v.shape)) + 0.1 * rng.standard_normal(v.shape)
        p.value = np.abs(new) if p.attributes["nonneg"] else new


@pytest.mark.parametrize("norm", ["inf", "2"])
def test_the_subproblem_data_equal_cvxpys_to_the_bit(norm):
    """After a few iterations the subproblem's map is built and trusted; for random new
    values of every Parameter (dense, nonnegative, block-sparse) it gives exactly the data
    CVXPY gives, for the box and for the ball (SOC rows) trust region."""
    spec = brachistochrone(path=True).freeze()
    sr.solve(spec, nodes=N, max_iterations=4, trust_region_norm=norm, **OPTS)
    sub, cached = get_subproblem(spec, N, norm, sr.Options().interior_points, False)
    assert cached
    assert isinstance(sub._map, ParameterMap) and sub._map.verified
    assert s.P in sub._map.template  # the quasi-Newton model: a QP
    rng = np.random.default_rng(3)
    for _ in range(3):
        _perturb(sub.P.values(), rng)
        assert _same_as_cvxpy(sub.problem, sub._map)


@pytest.mark.filterwarnings("ignore:.*sparse CVXPY expression:RuntimeWarning")
def test_an_lp_and_a_qp_with_every_kind_of_parameter():
    x = cp.Variable(3)
    a, w = cp.Parameter(3), cp.Parameter(nonneg=True)
    S, q = cp.Parameter((4, 3), sparsity=([0, 1, 3], [0, 2, 1])), cp.Parameter(4)
    lp = cp.Problem(cp.Minimize(a @ x + w * cp.norm1(x)), [x >= -1, x <= 2])
    qp = cp.Problem(cp.Minimize(cp.sum_squares(S @ x - q) + w * cp.norm1(x) + a @ x),
                    [cp.norm(x, 2) <= 3, x >= -a - 3])
    a.value, w.value, q.value = np.array([1.0, -2.0, 0.5]), 2.0, np.arange(4.0)
    S.value = np.array([[1.0, 0, 0], [0, 0, 2.0], [0, 0, 0], [0, 3.0, 0]])
    rng = np.random.default_rng(0)
    for prob, has_P in ((lp, False), (qp, True)):
        data, chain, inv = prob.get_problem_data(cp.CLARABEL)
        pmap = ParameterMap.build(prob, data, chain, inv)
        assert pmap is not None and (s.P in data) == has_P
        assert pmap.check(data, inv) and not pmap.verified
        _perturb(prob.parameters(), rng)
        data, _, inv = prob.get_problem_data(cp.CLARABEL)
        assert pmap.check(data, inv) and pmap.verified
        _perturb(prob.parameters(), rng)
        assert _same_as_cvxpy(prob, pmap)


def test_a_parameter_without_a_value_gives_no_data():
    x, a = cp.Variable(2), cp.Parameter(2)
    prob = cp.Problem(cp.Minimize(cp.sum_squares(x) + a @ x), [x >= -1])
    a.value = np.ones(2)
    data, chain, inv = prob.get_problem_data(cp.CLARABEL)
    pmap = ParameterMap.build(prob, data, chain, inv)
    a.value = None
    assert pmap.apply() is None


def test_a_map_that_disagrees_is_dropped_and_the_solve_is_unchanged(monkeypatch):
    """If the map's data ever differ from CVXPY's (here: a map that gets b wrong), the
    subproblem drops it and every solve goes through get_problem_data; the history is
    the same as with a map, to the bit."""
    spec = brachistochrone(path=True).freeze()
    with_map = sr.solve(spec, nodes=N, **OPTS)
    sub, _ = get_subproblem(spec, N, "inf", sr.Options().interior_points, False)
    assert sub._map and sub._map.verified
    clear_cache()
    good_apply = ParameterMap.apply

    def wrong_b(self):
        data, chain, inv = good_apply(self)
        data["b"] = data["b"] + 1e-12
        return data, chain, inv

    monkeypatch.setattr(ParameterMap, "apply", wrong_b)
    without = sr.solve(spec, nodes=N, **OPTS)
    sub, _ = get_subproblem(spec, N, "inf", sr.Options().interior_points, False)
    assert sub._map is False
    assert [r.penalized_cost for r in without.history] == [r.penalized_cost
                                                            for r in with_map.history]
    np.testing.assert_array_equal(without.X, with_map.X)
