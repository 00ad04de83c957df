"""Per-state virtual-control weights (scvx/weights.py) and the penalty that uses them."""

import cvxpy as cp
import numpy as np
import pytest

import scvx_reentry as sr
from problems.brachistochrone import brachistochrone, cycloid
from scvx_reentry.convex.penalties import penalty, penalty_expression
from scvx_reentry.scvx.weights import adapted_weights


def test_weights_follow_the_largest_multiplier_of_each_state_between_floor_and_cap():
    lam = np.array([[0.5, -1e-7, 20.0],
                    [-2.0, 3e-8, 1.0]])  # (K=2, n=3)
    w = adapted_weights(lam, w=30.0, margin=3.0, floor=0.01)
    # 3 * 2.0 = 6; 3 * 1e-7 is below the floor 0.3; 3 * 20 = 60 is above the cap 30
    np.testing.assert_allclose(w, [6.0, 0.3, 30.0])


def test_a_state_with_a_nonzero_virtual_control_gets_its_weight_raised_by_the_margin():
    # at a nonzero virtual control the multiplier equals the weight (L1 subgradient)
    w = np.array([0.3, 0.3])
    for _ in range(10):
        w = adapted_weights(np.array([[w[0], 0.0]]), w=30.0, margin=3.0, floor=0.01)
    np.testing.assert_allclose(w, [30.0, 0.3])


def test_the_numpy_and_cvxpy_penalties_agree_with_per_state_weights():
    rng = np.random.default_rng(1)
    nu, s = rng.normal(size=(4, 3)), np.abs(rng.normal(size=(5, 2)))
    wv = np.array([1.0, 0.1, 7.0])
    expected = float(np.sum(np.abs(nu) @ wv) + 2.0 * s.sum())
    assert penalty(wv, 2.0, nu, s) == pytest.approx(expected, rel=1e-14)
    assert penalty(3.0, 2.0, nu, s) == pytest.approx(3.0 * np.abs(nu).sum() + 2.0 * s.sum())
    V, B = cp.Variable((4, 3)), cp.Variable((5, 2))
    V.value, B.value = nu, s
    W = cp.Parameter(3, nonneg=True, value=wv)
    assert penalty_expression(W, 2.0, V, B).value == pytest.approx(expected, rel=1e-12)


def test_adaptive_and_fixed_weights_reach_the_same_brachistochrone():
    T = cycloid(10.0, -5.0, 9.81)[2]
    for adaptive in (True, False):
        sol = sr.solve(brachistochrone(), nodes=51, adaptive_weights=adaptive)
        assert sol.status is sr.Status.CONVERGED
        assert sol.tf == pytest.approx(T, rel=1e-3)
