"""Block quasi-Newton curvature of the Lagrangian, one block per interval (numpy only).

The linearized subproblem has no second-order information, so near a solution its steps
sit on the trust-region boundary and SCvx converges linearly at best. Each interval's
variables ``w_k = [x_k, u_k, u_{k+1}, t_f]`` (scaled) get a positive-definite block
``B_k`` updated by damped BFGS (Powell 1978; Nocedal & Wright, Procedure 18.2) from the
step ``s_k`` and the change ``y_k`` of the gradient of the Lagrangian

    l(z) = J(z) + sum_k lambda_k . (x_{k+1} - F_k(w_k)),

with ``lambda_k`` the subproblem's multipliers of the dynamics. The subproblem adds
``1/2 sum_k s_k' B_k s_k`` to its cost (a convex quadratic model), the ratio test predicts
with it. Partitioned updates of this kind are those of multiple-shooting SQP codes.

Every block starts (and restarts, after a trust-region reset) from

    B_k(0) = b0 I + beta D' D,    D s_k = du_{k+1} - du_k,

(:func:`initial_block`): ``beta`` (``Options.control_smoothing``) is curvature against
steps whose control change differs between the interval's two nodes. With the
near-linear model of the first iterations (``b0`` small) the subproblem is almost an LP
whose controls jump between their bounds from node to node; some of those pulses
survived as local optima (the wing-body at 1 MW/m^2 converged 0.9-6 % short of the best
crossrange from 8 of 20 guesses, docs/robustness.md). The term is a quadratic in the
step, zero at a zero step: it changes the path, not the stationary points. While BFGS has
not yet replaced it, the model is stiffer than the Lagrangian, so the Newton-decrement
stopping test sees less of the remaining gain (docs/quickstart.md, section 6).
"""

from __future__ import annotations

import numpy as np

try:  # the gufunc behind np.linalg.cholesky (private; absent, the public function is used)
    from numpy.linalg._umath_linalg import cholesky_lo as _CHOLESKY_LO
except ImportError:  # pragma: no cover
    _CHOLESKY_LO = None

__all__ = ["BlockBFGS", "initial_block", "cost_gradient_blocks", "refined_blocks"]


def cost_gradient_blocks(grad_z: np.ndarray, grad_tf: float, n: int) -> np.ndarray:
    """Split a per-node cost gradient ``(N, n+m)`` and ``grad_tf`` over the interval blocks
    ``(K, d)`` so that the blocks add back up to it: ``x_k`` lives in block ``k`` only,
    ``u_k`` is shared by blocks ``k-1`` and ``k``, ``t_f`` by all. (The final state is in no
    block's ``x`` slot; a Mayer term's curvature in it is not estimated.)"""
    N = grad_z.shape[0]
    K = N - 1
    gu = grad_z[:, n:]
    share = np.full(N, 0.5)
    share[0] = share[-1] = 1.0
    gu = gu * share[:, None]
    return np.hstack([grad_z[:-1, :n], gu[:-1], gu[1:], np.full((K, 1), grad_tf / K)])


def initial_block(n: int, m: int, b0: float, smoothing: float = 0.0) -> np.ndarray:
    """``(d, d)`` start ``b0 I + smoothing D' D`` of a block ``[x_k, u_k, u_{k+1}, t_f]``
    (``d = n + 2m + 1``), with ``D w = u_{k+1} - u_k``; positive definite for ``b0 > 0``."""
    d = n + 2 * m + 1
    D = np.zeros((m, d))
    D[:, n:n + m] = -np.eye(m)
    D[:, n + m:n + 2 * m] = np.eye(m)
    return b0 * np.eye(d) + smoothing * D.T @ D


def refined_blocks(B: np.ndarray, tau_coarse: np.ndarray, tau_fine: np.ndarray) -> np.ndarray:
    """The blocks ``B (K_c, d, d)`` of a coarse grid carried to a finer one, ``(K_f, d, d)``.

    Each fine interval takes the block of the coarse interval that holds its midpoint,
    scaled by the ratio of their lengths: an interval's block models the curvature of
    ``lambda_k . F_k(w_k)``, and the flow ``F_k`` departs from ``x_k`` by an integral over
    the interval, so its second derivatives are proportional to the interval's length
    (the blocks of a bisected interval add up to the parent's). Scaled variables are the
    same on both grids. Used by the grid continuation, so that the finer grid starts
    with what BFGS learnt on the coarser one instead of from ``B0``."""
    tau_coarse, tau_fine = np.asarray(tau_coarse, float), np.asarray(tau_fine, float)
    mid = 0.5 * (tau_fine[1:] + tau_fine[:-1])
    parent = np.clip(np.searchsorted(tau_coarse, mid) - 1, 0, tau_coarse.size - 2)
    share = np.diff(tau_fine) / np.diff(tau_coarse)[parent]
    return B[parent] * share[:, None, None]


class BlockBFGS:
    """Damped BFGS blocks ``B (K, d, d)``, each starting from the matrix ``B0 (d, d)``;
    ``damping`` is Powell's threshold (``Options.bfgs_damping``, the same default): the
    curvature a block keeps along a step, relative to its own, where the Lagrangian's is
    lower."""

    def __init__(self, K: int, B0: np.ndarray, start: np.ndarray | None = None,
                 damping: float = 0.2):
        self.damping = float(damping)
        self.B0 = np.array(B0, float)
        self.B = np.broadcast_to(self.B0, (K,) + self.B0.shape).copy()
        if start is not None:  # e.g. refined_blocks of a coarser grid's blocks
            self.B[...] = start

    def reset(self) -> None:
        """Every block back to ``B0``."""
        self.B[...] = self.B0

    def update(self, s: np.ndarray, y: np.ndarray) -> None:
        """Damped BFGS update of every block with steps ``s`` and gradient changes ``y``
        (both ``(K, d)``); blocks with a negligible step are left unchanged."""
        Bs = np.einsum("kij,kj->ki", self.B, s)
        sBs = np.einsum("ki,ki->k", s, Bs)
        sy = np.einsum("ki,ki->k", s, y)
        ok = sBs > 1e-14 * max(1.0, float(np.max(sBs, initial=0.0)))
        c = self.damping
        theta = np.where(sy >= c * sBs, 1.0, (1.0 - c) * sBs / np.maximum(sBs - sy, 1e-300))
        r = theta[:, None] * y + (1.0 - theta)[:, None] * Bs
        sr = np.einsum("ki,ki->k", s, r)
        ok &= sr > 0
        if not ok.any():
            return
        Bn = (self.B - np.einsum("ki,kj->kij", Bs, Bs) / np.where(ok, sBs, 1.0)[:, None, None]
              + np.einsum("ki,kj->kij", r, r) / np.where(ok, sr, 1.0)[:, None, None])
        self.B[ok] = 0.5 * (Bn[ok] + np.swapaxes(Bn[ok], 1, 2))

    def cholesky(self) -> np.ndarray:
        """Lower Cholesky factors ``C (K, d, d)`` with ``B = C C'`` (blocks that lost
        definiteness to round-off are reset to ``B0``)."""
        if _CHOLESKY_LO is None:  # numpy without the gufunc: find the failures one by one
            try:
                return np.linalg.cholesky(self.B)
            except np.linalg.LinAlgError:
                for k in range(self.B.shape[0]):
                    try:
                        np.linalg.cholesky(self.B[k])
                    except np.linalg.LinAlgError:
                        self.B[k] = self.B0
                return np.linalg.cholesky(self.B)
        # np.linalg.cholesky's own gufunc (the same LAPACK call per block, so the same
        # factors) without its raise: a block that fails comes back filled with NaN. On
        # WR inf about every second iteration has such a block, and finding it block by
        # block cost 0.6 ms at N = 100 against 0.07 ms for the whole batch
        with np.errstate(invalid="ignore", over="ignore", divide="ignore", under="ignore"):
            C = _CHOLESKY_LO(self.B, signature="d->d")
        failed = np.isnan(C[:, 0, 0])
        if failed.any():
            self.B[failed] = self.B0
            C[failed] = np.linalg.cholesky(self.B0)
        return C
