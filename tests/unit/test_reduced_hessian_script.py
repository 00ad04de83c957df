"""benchmarks/reduced_hessian.py's linear algebra: the basis of the feasible steps."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture(scope="module")
def rh(load_script):
    return load_script("benchmarks/reduced_hessian.py")


def test_step_basis_follows_the_linearized_dynamics_from_a_fixed_initial_state(rh):
    rng = np.random.default_rng(1)
    N, n, m = 5, 3, 2
    M = rng.normal(size=(N - 1, n, n + 2 * m + 1))
    Sx, W = rh.step_basis(M, N, n, m)
    v = rng.normal(size=N * m + 1)
    U, tf = v[:-1].reshape(N, m), v[-1]
    x = np.zeros(n)  # x_0 fixed
    np.testing.assert_allclose(Sx[0] @ v, x)
    for k in range(N - 1):
        w = np.concatenate([x, U[k], U[k + 1], [tf]])
        np.testing.assert_allclose(W[k] @ v, w, atol=1e-12)
        x = M[k] @ w
        np.testing.assert_allclose(Sx[k + 1] @ v, x, atol=1e-10)


def test_null_space_is_an_orthonormal_basis_of_the_held_steps(rh):
    rng = np.random.default_rng(2)
    C = rng.normal(size=(3, 8))
    C = np.vstack([C, C[0] + C[1]])  # a dependent row does not reduce the space further
    Q = rh.null_space(C, 8)
    assert Q.shape == (8, 5)
    np.testing.assert_allclose(C @ Q, 0.0, atol=1e-12)
    np.testing.assert_allclose(Q.T @ Q, np.eye(5), atol=1e-12)
    assert rh.null_space(np.zeros((0, 4)), 4).shape == (4, 4)


def test_condense_is_the_block_diagonal_matrix_seen_through_the_step_basis(rh):
    rng = np.random.default_rng(3)
    K, d, p = 4, 3, 5
    W, B = rng.normal(size=(K, d, p)), rng.normal(size=(K, d, d))
    full = np.zeros((K * d, K * d))
    for k in range(K):
        full[k * d:(k + 1) * d, k * d:(k + 1) * d] = B[k]
    Wf = W.reshape(K * d, p)
    np.testing.assert_allclose(rh.condense(W, B), Wf.T @ full @ Wf, atol=1e-12)
