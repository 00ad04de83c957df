"""First-order-hold discretization of the linearized dynamics, batched over all intervals.

On interval ``k`` (``tau_k <= tau <= tau_{k+1}``) the control is
``u(tau) = lam_m(tau) u_k + lam_p(tau) u_{k+1}`` with ``lam_p = (tau - tau_k)/dtau_k`` and
``lam_m = 1 - lam_p``; the state obeys ``dx/dtau = t_f f(x, u)``. Propagating from the
reference node ``x_k`` with the reference controls gives ``x_prop,k`` and, from the
variational equations along that same trajectory (``Psi = [Phi, Gm, Gp, s]``),

    dPhi/dtau = t_f A(tau) Phi,                   Phi(tau_k) = I
    dGm/dtau  = t_f A(tau) Gm + t_f B(tau) lam_m, Gm(tau_k)  = 0
    dGp/dtau  = t_f A(tau) Gp + t_f B(tau) lam_p, Gp(tau_k)  = 0
    ds/dtau   = t_f A(tau) s  + f(x, u),          s(tau_k)   = 0

the exact linearization of the flow map,

    x_{k+1} ~ A_k x_k + Bm_k u_k + Bp_k u_{k+1} + S_k t_f + c_k,
    A_k = Phi, Bm_k = Gm, Bp_k = Gp, S_k = s,
    c_k = x_prop,k - A_k x_k - Bm_k u_k - Bp_k u_{k+1} - S_k t_f,

and the nonlinear defect ``d_k = x_prop,k - x_{k+1}``. Every interval is integrated at
once with a fixed-step RK4 (``substeps`` steps per interval): no adaptive integrator and no
Python loop over nodes. For a linear time-invariant system the result equals the
matrix-exponential FOH discretization to the RK4 truncation error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .derivatives import FunctionEvaluator

__all__ = ["Discretization", "discretize", "propagate", "interval_blocks"]


@dataclass(frozen=True)
class Discretization:
    """Linearized, discretized dynamics about a reference (physical units, K = N-1).

    Attributes
    ----------
    A : (K, n, n)
    Bm, Bp : (K, n, m)
        Sensitivities of ``x_{k+1}`` to ``u_k`` and ``u_{k+1}``.
    S : (K, n)
        Sensitivity to the final time ``t_f``.
    c : (K, n)
        Affine term.
    x_prop : (K, n)
        Nonlinear propagation of each interval from the reference node ``x_k``.
    defect : (K, n)
        ``x_prop - x_{k+1}``.
    """

    A: np.ndarray
    Bm: np.ndarray
    Bp: np.ndarray
    S: np.ndarray
    c: np.ndarray
    x_prop: np.ndarray
    defect: np.ndarray
    fractions: np.ndarray = None  # (P,) positions of the interior points in the intervals
    y_interior: np.ndarray = None  # (K, P, n, 1 + d): [x | Psi] at the interior points


def interval_blocks(Z: np.ndarray, tf: float, n: int) -> np.ndarray:
    """``(K, d)`` blocks ``w_k = [x_k, u_k, u_{k+1}, t_f]`` of a per-node array
    ``Z (N, n+m)`` (values or changes): the variables interval ``k``'s flow map, and so
    ``A_k, Bm_k, Bp_k, S_k``, depend on."""
    K = Z.shape[0] - 1
    return np.hstack([Z[:-1], Z[1:, n:], np.full((K, 1), tf)])


def interior_steps(substeps: int, points: int) -> list[int]:
    """Substep indices ``j`` (``0 < j < substeps``) of ``points`` evenly spread interior
    points per interval, at ``tau_k + (j / substeps) dtau_k``."""
    js = sorted({int(round(i * substeps / (points + 1))) for i in range(1, points + 1)})
    return [j for j in js if 0 < j < substeps]


def _rk4(rhs, y, h, nsub, record=()):
    """Fixed-step RK4 of ``dy/dtau = rhs(frac, y)`` over ``nsub`` substeps of each interval.

    ``h`` (K,) are the substep lengths; ``frac`` is the position inside the interval in
    [0, 1] (scalar, the same for every interval). With ``record`` (substep indices) it
    returns ``(y_end, [y after substep j for j in record])``.
    """
    shape = (-1,) + (1,) * (y.ndim - 1)
    hh = h.reshape(shape)
    saved = []
    for j in range(nsub):
        if j in record:
            saved.append(y)
        f0 = j / nsub
        k1 = rhs(f0, y)
        k2 = rhs(f0 + 0.5 / nsub, y + 0.5 * hh * k1)
        k3 = rhs(f0 + 0.5 / nsub, y + 0.5 * hh * k2)
        k4 = rhs(f0 + 1.0 / nsub, y + hh * k3)
        y = y + hh / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return (y, saved) if record else y


def propagate(ev: FunctionEvaluator, tau: np.ndarray, X: np.ndarray, U: np.ndarray,
              tf: float, substeps: int, interior: list[int] = ()):
    """Propagate every interval from its node ``X[k]`` with FOH controls (no
    sensitivities: the same RK4 steps as :func:`discretize`, so the same defects).

    Parameters
    ----------
    X : (N, n), U : (N, m)
        Node values in physical units.
    tf : float
        Final time (s).
    interior : list of int
        Substep indices at which the states are also returned.

    Returns
    -------
    x_prop : (N-1, n), or ``(x_prop, x_interior (N-1, P, n))`` when ``interior`` is given
    """
    dtau = np.diff(tau)
    U0, U1 = U[:-1], U[1:]

    def rhs(frac, x):  # x: (K, n)
        u = (1.0 - frac) * U0 + frac * U1
        return tf * ev.dynamics(x.T, u.T).T

    if interior:
        y, saved = _rk4(rhs, X[:-1].copy(), dtau / substeps, substeps, record=tuple(interior))
        return y, np.stack(saved, axis=1)
    return _rk4(rhs, X[:-1].copy(), dtau / substeps, substeps)


def discretize(ev: FunctionEvaluator, tau: np.ndarray, X: np.ndarray, U: np.ndarray,
               tf: float, substeps: int, interior: list[int] = ()) -> Discretization:
    """Linearize and discretize the dynamics about the reference ``(X, U, tf)``.

    Parameters
    ----------
    ev : FunctionEvaluator
    tau : (N,) normalized grid
    X : (N, n), U : (N, m)
        Reference node values, physical units.
    tf : float
        Reference final time (s).
    substeps : int
        RK4 steps per interval.
    interior : list of int
        Substep indices at which the state and its sensitivities are also returned
        (``y_interior``), for path constraints between the nodes.
    """
    N, n = X.shape
    m = U.shape[1]
    K = N - 1
    d = n + 2 * m + 1
    U0, U1 = U[:-1], U[1:]
    # augmented state y = [x | Psi] with Psi = [Phi, Gm, Gp, s]: shape (K, n, 1 + d)
    y = np.zeros((K, n, 1 + d))
    y[:, :, 0] = X[:-1]
    y[:, :, 1:1 + n] = np.eye(n)

    def rhs(frac, yy):
        x = yy[:, :, 0]
        u = (1.0 - frac) * U0 + frac * U1
        f, A, B = ev.dynamics_jacobian(x.T, u.T)
        dy = np.empty_like(yy)
        dy[:, :, 0] = tf * f.T
        dy[:, :, 1:] = tf * (A @ yy[:, :, 1:])
        tB = tf * B
        dy[:, :, 1 + n:1 + n + m] += (1.0 - frac) * tB
        dy[:, :, 1 + n + m:1 + n + 2 * m] += frac * tB
        dy[:, :, -1] += f.T
        return dy

    if interior:
        y, saved = _rk4(rhs, y, np.diff(tau) / substeps, substeps, record=tuple(interior))
        y_int = np.stack(saved, axis=1)
        fractions = np.array(interior, dtype=float) / substeps
    else:
        y = _rk4(rhs, y, np.diff(tau) / substeps, substeps)
        y_int, fractions = None, np.zeros(0)
    x_prop = y[:, :, 0]
    Ad = y[:, :, 1:1 + n]
    Bm = y[:, :, 1 + n:1 + n + m]
    Bp = y[:, :, 1 + n + m:1 + n + 2 * m]
    S = y[:, :, -1]
    c = (x_prop - np.einsum("kij,kj->ki", Ad, X[:-1]) - np.einsum("kij,kj->ki", Bm, U0)
         - np.einsum("kij,kj->ki", Bp, U1) - S * tf)
    return Discretization(A=Ad, Bm=Bm, Bp=Bp, S=S, c=c, x_prop=x_prop, defect=x_prop - X[1:],
                          fractions=fractions, y_interior=y_int)
