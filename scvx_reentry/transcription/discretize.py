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
Python loop over nodes. The state is propagated first (:func:`propagate_stages`); the
sensitivities follow from the Jacobians at all its stage points, evaluated in one call
(:func:`discretize`; docs/algorithm.md section 4). For a linear time-invariant system the
result equals the matrix-exponential FOH discretization to the RK4 truncation error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .derivatives import FunctionEvaluator

__all__ = ["Discretization", "Propagation", "discretize", "propagate", "propagate_stages",
           "interval_blocks"]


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


#: RK4 stage positions inside a substep (fractions of it)
_NODES = np.array([0.0, 0.5, 0.5, 1.0])


@dataclass(frozen=True)
class Propagation:
    """The nonlinear RK4 propagation of every interval, with its stage states.

    Attributes
    ----------
    x_prop : (K, n)
        State at the end of each interval, from its node ``X[k]``.
    x_stage : (S, 4, K, n)
        State at stage ``i`` of substep ``j`` of interval ``k`` (``x_stage[j, 0]`` is the
        state at the start of substep ``j``); the points where :func:`discretize` evaluates
        the Jacobians.
    X, U, tf
        The reference it was computed from (``discretize`` reuses it only for the same one).
    f_stage : (S, 4, K, n) or None
        ``f(x, u)`` at those stage points (physical units per second), kept by the compiled
        propagation so that its discretization does not evaluate them again; None in numpy,
        whose discretization has them from the complex steps of the Jacobians.
    """

    x_prop: np.ndarray
    x_stage: np.ndarray
    X: np.ndarray
    U: np.ndarray
    tf: float
    f_stage: np.ndarray | None = None

    def interior_states(self, interior) -> np.ndarray:
        """States at the start of the substeps ``interior``: (K, P, n)."""
        return np.moveaxis(self.x_stage[list(interior), 0], 0, 1)

    def matches(self, X: np.ndarray, U: np.ndarray, tf: float, substeps: int) -> bool:
        """Whether this is the propagation of the reference ``(X, U, tf)`` with
        ``substeps`` RK4 steps per interval."""
        return (self.x_stage.shape[0] == substeps and float(tf) == self.tf
                and np.array_equal(X, self.X) and np.array_equal(U, self.U))


def _stage_fractions(substeps: int) -> np.ndarray:
    """(S, 4) positions in the interval, in [0, 1], of every RK4 stage of every substep."""
    return (np.arange(substeps)[:, None] + _NODES[None, :]) / substeps


def _stage_controls(U: np.ndarray, substeps: int) -> np.ndarray:
    """(S, 4, K, m) first-order-hold controls at every RK4 stage of every interval."""
    fr = _stage_fractions(substeps)[:, :, None, None]
    return (1.0 - fr) * U[:-1] + fr * U[1:]


def propagate_stages(ev: FunctionEvaluator, tau: np.ndarray, X: np.ndarray, U: np.ndarray,
                     tf: float, substeps: int) -> Propagation:
    """Fixed-step RK4 of ``dx/dtau = t_f f(x, u)`` with FOH controls over every interval at
    once (``substeps`` steps per interval, from the node ``X[k]``), keeping the stage states.
    With the compiled kernel of ``ev`` (:attr:`FunctionEvaluator.kernel_propagator`) the
    same steps run compiled.

    Parameters
    ----------
    tau : (N,) normalized grid; X : (N, n), U : (N, m) node values (physical units)
    tf : float
        Final time (s).
    """
    compiled = ev.kernel_propagator
    if compiled is not None:  # the same RK4 as below, compiled (transcription/compiled.py)
        prop, constants = compiled
        x, xs, fs = prop(np.ascontiguousarray(X, float), np.ascontiguousarray(U, float),
                         np.ascontiguousarray(tau, float), float(tf), int(substeps), constants)
        return Propagation(x_prop=x, x_stage=xs, X=X, U=U, tf=float(tf), f_stage=fs)
    K, n = X.shape[0] - 1, X.shape[1]
    h = (np.diff(tau) / substeps)[:, None]  # (K, 1) substep lengths
    half_h, sixth_h = 0.5 * h, h / 6.0
    us = np.swapaxes(_stage_controls(U, substeps), 2, 3)  # (S, 4, m, K)
    xs = np.empty((substeps, 4, K, n))

    def rhs(j, i, x):
        xs[j, i] = x
        return tf * ev.dynamics(x.T, us[j, i]).T

    x = X[:-1].copy()
    for j in range(substeps):
        k1 = rhs(j, 0, x)
        k2 = rhs(j, 1, x + half_h * k1)
        k3 = rhs(j, 2, x + half_h * k2)
        k4 = rhs(j, 3, x + h * k3)
        x = x + sixth_h * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return Propagation(x_prop=x, x_stage=xs, X=X, U=U, tf=float(tf))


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
    prop = propagate_stages(ev, tau, X, U, tf, substeps)
    if interior:
        return prop.x_prop, prop.interior_states(interior)
    return prop.x_prop


def _sensitivities(ev: FunctionEvaluator, tau: np.ndarray, propagation: Propagation,
                   U: np.ndarray, tf: float, S: int, interior):
    """``(Phi (K, n, n), G (K, n, 2m+1), Psi_int (K, P, n, d) or None)`` of :func:`discretize`
    in numpy: the Jacobians at every stage point in one call, the RK4 stages of ``Psi``
    batched over all substeps and intervals, the product over the substeps sequential."""
    K, n = propagation.x_prop.shape
    m = U.shape[1]
    # stage-major (4, S, K, ...) so that every stage's slice is contiguous
    xs = np.moveaxis(propagation.x_stage, 1, 0)
    fr = _stage_fractions(S).T[:, :, None, None]  # (4, S, 1, 1)
    us = np.moveaxis(_stage_controls(U, S), 1, 0)  # (4, S, K, m)
    f, A, B = ev.dynamics_jacobian(xs.reshape(-1, n).T, us.reshape(-1, m).T)
    a = tf * A.reshape(4, S, K, n, n)
    tB = tf * B.reshape(4, S, K, n, m)
    # forcing of Psi = [Phi | Gm, Gp, s]: zero for Phi, [t_f B lam_m, t_f B lam_p, f] after
    E = np.concatenate([(1.0 - fr[..., None]) * tB, fr[..., None] * tB,
                        f.T.reshape(4, S, K, n, 1)], axis=-1)  # (4, S, K, n, 2m+1)
    # the stages of RK4 on the linear part: K_i = P_i Psi + Q_i (Q_i on the forced columns)
    h = (np.diff(tau) / S)[None, :, None, None]  # (1, K, 1, 1)
    P, Q = a[0], E[0]
    Psum, Qsum = P.copy(), Q.copy()
    for i, (c, w) in enumerate(((0.5, 2.0), (0.5, 2.0), (1.0, 1.0)), start=1):
        ch = c * h
        P, Q = a[i] + ch * (a[i] @ P), E[i] + ch * (a[i] @ Q)
        Psum += w * P
        Qsum += w * Q
    M = (h / 6.0) * Psum  # (S, K, n, n), without the identity
    F = (h / 6.0) * Qsum  # (S, K, n, 2m+1)
    Phi = np.broadcast_to(np.eye(n), (K, n, n)).copy()
    G = np.zeros((K, n, 2 * m + 1))
    record = set(interior)
    saved = []
    for j in range(S):
        if j in record:
            saved.append(np.concatenate([Phi, G], axis=-1))
        Phi, G = Phi + M[j] @ Phi, G + M[j] @ G + F[j]
    return Phi, G, (np.stack(saved, axis=1) if saved else None)  # Psi_int (K, P, n, d)


def discretize(ev: FunctionEvaluator, tau: np.ndarray, X: np.ndarray, U: np.ndarray,
               tf: float, substeps: int, interior: list[int] = (),
               propagation: Propagation | None = None) -> Discretization:
    """Linearize and discretize the dynamics about the reference ``(X, U, tf)``.

    The result is the RK4 integration of the augmented system ``[x | Psi]`` (the module
    docstring), which is the exact derivative of the RK4 flow map of :func:`propagate`.
    Because ``Psi`` enters its equations linearly and the state part does not depend on
    it, it is computed without integrating ``Psi`` stage by stage: the states are
    propagated first (:func:`propagate_stages`), the Jacobians evaluated at every stage of
    every substep of every interval in ONE call, and each substep's affine map
    ``Psi -> Psi + M_j Psi + F_j`` built from them batched over all substeps and intervals;
    only the product of the ``substeps`` maps of each interval is sequential.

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
    propagation : Propagation, optional
        The propagation of this same reference (e.g. from :func:`propagate_stages` when
        the point was evaluated as a trial point), reused instead of propagating again.
    """
    N, n = X.shape
    m = U.shape[1]
    S = substeps
    U0, U1 = U[:-1], U[1:]
    compiled = ev.kernel_discretizer
    # a propagation is reused for the same reference only, and by the compiled loops only
    # with its stage derivatives (a numpy propagation has none)
    if (propagation is None or not propagation.matches(X, U, tf, S)
            or (compiled is not None and propagation.f_stage is None)):
        propagation = propagate_stages(ev, tau, X, U, tf, S)
    if compiled is not None:  # the same recurrences, compiled (transcription/compiled.py)
        sens, constants = compiled
        Phi, G, Psi_int = sens(propagation.x_stage, propagation.f_stage,
                               np.ascontiguousarray(U, float),
                               np.ascontiguousarray(tau, float), float(tf), S, constants,
                               np.array(sorted(set(interior)), dtype=np.int64))
    else:
        Phi, G, Psi_int = _sensitivities(ev, tau, propagation, U, tf, S, interior)
    x_prop = propagation.x_prop
    Bm, Bp, Sv = G[:, :, :m], G[:, :, m:2 * m], G[:, :, -1]
    if interior:
        y_int = np.concatenate([propagation.interior_states(interior)[..., None], Psi_int],
                               axis=-1)
        fractions = np.array(interior, dtype=float) / S
    else:
        y_int, fractions = None, np.zeros(0)
    c = (x_prop - np.einsum("kij,kj->ki", Phi, X[:-1]) - np.einsum("kij,kj->ki", Bm, U0)
         - np.einsum("kij,kj->ki", Bp, U1) - Sv * tf)
    return Discretization(A=Phi, Bm=Bm, Bp=Bp, S=Sv, c=c, x_prop=x_prop, defect=x_prop - X[1:],
                          fractions=fractions, y_interior=y_int)
