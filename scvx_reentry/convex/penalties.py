"""The single definition of every penalty of the SCvx method.

Both the nonlinear penalized cost (virtual terms = nonlinear defects and constraint
violations) and the linear model cost of the subproblem (virtual terms = the subproblem's
virtual controls ``nu`` and buffers ``s``) use the SAME exact L1 penalty

    P(nu, s) = sum_i w_virtual,i sum_k |nu_k,i| + w_buffer * sum_{k,j} s_kj,   s >= 0,

evaluated in scaled units, with one virtual-control weight per state (scvx/weights.py; a
scalar weight is the same for every state). ``penalty`` is the numpy form, ``penalty_expression`` the
CVXPY form of the same formula. With unit weights it is the infeasibility
``theta`` (``infeasibility``) that the objective-first acceptance of the loop bounds.
"""

from __future__ import annotations

import numpy as np

from ..transcription.discretize import interval_blocks

__all__ = ["penalty", "penalty_expression", "nonlinear_cost", "linear_cost", "model_residuals",
           "infeasibility", "model_cost_change"]


def penalty(w_virtual, w_buffer: float, virtual: np.ndarray, buffers: np.ndarray) -> float:
    """Exact L1 penalty of virtual controls (K, n) and nonnegative buffers (N, q);
    ``w_virtual`` is a number or one weight per state ``(n,)``."""
    return float(np.sum(np.abs(virtual) * w_virtual) + w_buffer * np.sum(buffers))


def penalty_expression(w_virtual, w_buffer, virtual, buffers):
    """CVXPY expression of :func:`penalty`; weights may be Parameters (DPP-safe), the
    virtual-control weight a vector ``(n,)`` over the columns of ``virtual``."""
    import cvxpy as cp

    expr = cp.sum(cp.abs(virtual) @ w_virtual)
    for b in (buffers if isinstance(buffers, (list, tuple)) else [buffers]):
        if b is not None:
            expr = expr + w_buffer * cp.sum(b)
    return expr


def _violation(lin) -> float:
    """Sum of the positive parts of the scaled path-constraint sides, at the nodes and at
    the points inside the intervals."""
    viol = float(np.maximum(lin.g, 0.0).sum())
    if lin.g_int is not None:
        viol += float(np.maximum(lin.g_int, 0.0).sum())
    return viol


def nonlinear_cost(lin, x_scale: np.ndarray, w_virtual, w_buffer: float) -> float:
    """Penalized nonlinear cost ``J(z) = cost(z) + P(defect(z), max(0, g(z)))`` (scaled).

    ``lin`` is the :class:`~scvx_reentry.transcription.linearize.Linearization` at ``z``
    (its defects and constraint values are those of the nonlinear problem).
    """
    return lin.cost + penalty(w_virtual, w_buffer, lin.disc.defect / x_scale, _violation(lin))


def infeasibility(lin, x_scale: np.ndarray) -> float:
    """``theta(z) = P(defect(z), max(0, g(z)))`` with unit weights: the sum of the scaled
    nonlinear defects' magnitudes and of the scaled path-constraint violations (nodes and
    interval interiors) of the trajectory ``z`` whose linearization is ``lin``."""
    return penalty(1.0, 1.0, lin.disc.defect / x_scale, _violation(lin))


def model_cost_change(lin_ref, dz_hat: np.ndarray, dtf_hat: float, z_scale: np.ndarray,
                      tf_scale: float, quadratic: float = 0.0) -> float:
    """Change of the cost (without the penalty) that the subproblem's model predicts for
    the scaled step ``dz_hat (N, n+m)``, ``dtf_hat``: the linearized cost plus the
    quasi-Newton term ``quadratic``."""
    return (float(np.sum(lin_ref.cost_grad_z * z_scale * dz_hat))
            + lin_ref.cost_grad_tf * tf_scale * dtf_hat + quadratic)


def linear_cost(lin_ref, dz_hat: np.ndarray, dtf_hat: float, z_scale: np.ndarray,
                tf_scale: float, nu: np.ndarray, s: np.ndarray, w_virtual,
                w_buffer: float, quadratic: float = 0.0) -> float:
    """Model cost ``L(z)`` of a subproblem solution, consistent with its objective.

    ``dz_hat (N, n+m)`` and ``dtf_hat`` are the scaled changes from the reference;
    ``quadratic`` is the quasi-Newton term ``1/2 sum_k dw_k' B_k dw_k`` of the step.
    """
    return (lin_ref.cost + model_cost_change(lin_ref, dz_hat, dtf_hat, z_scale, tf_scale,
                                             quadratic)
            + penalty(w_virtual, w_buffer, nu, s))


def model_residuals(lin_ref, dz_hat: np.ndarray, dtf_hat: float, z_scale: np.ndarray,
                    tf_scale: float) -> tuple[np.ndarray, np.ndarray]:
    """Virtual controls ``(K, n)`` and buffers (flat) that the linear model needs at the
    point ``z_ref + dz``: the residual of the linearized dynamics and the positive part of
    the linearized path constraints, in scaled units.

    Computed from the changes ``dz_hat (N, n+m)``, ``dtf_hat`` (scaled) rather than read
    from the QP solution: a QP solver meets the rows of its absolute-variable form only
    to a tolerance relative to their right-hand sides (~1e-6 here), and a buffer it leaves
    at zero on a row violated by that much makes the ratio test predict a decrease the
    nonlinear problem never delivers (a solve then crawls at the smallest radius).
    """
    disc = lin_ref.disc
    n = disc.defect.shape[1]
    dz = dz_hat * z_scale  # physical
    dtf = dtf_hat * tf_scale
    dx, du = dz[:, :n], dz[:, n:]
    lin_next = (np.einsum("kij,kj->ki", disc.A, dx[:-1]) + np.einsum("kij,kj->ki", disc.Bm, du[:-1])
                + np.einsum("kij,kj->ki", disc.Bp, du[1:]) + disc.S * dtf)
    nu = (dx[1:] - lin_next - disc.defect) / z_scale[:n]
    parts = []
    if lin_ref.G is not None and lin_ref.g.size:
        parts.append(np.maximum(lin_ref.g + np.einsum("qkj,kj->qk", lin_ref.G, dz), 0.0).ravel())
    if lin_ref.G_int is not None and lin_ref.g_int.size:
        dw = interval_blocks(dz, dtf, n)
        parts.append(np.maximum(lin_ref.g_int + np.einsum("qkpj,kj->qkp", lin_ref.G_int, dw),
                                0.0).ravel())
    return nu, (np.concatenate(parts) if parts else np.zeros(0))
