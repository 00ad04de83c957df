"""Linearization of the whole problem about a reference trajectory (numpy only).

Gathers, in physical units, everything the convex subproblem needs and everything the
ratio test needs to evaluate the nonlinear penalized cost of the same point: the FOH
discretization with its nonlinear defects, the values and gradients of every path
constraint side at the nodes, and the value and gradient of the objective.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.spec import ProblemSpec
from .derivatives import FunctionEvaluator
from .discretize import Discretization, Propagation, discretize, propagate_stages
from .grid import Grid

__all__ = ["Reference", "Linearization", "linearize", "evaluate", "constraint_sides"]


@dataclass(frozen=True)
class Reference:
    """A trajectory on the grid in physical units: ``X (N, n)``, ``U (N, m)``, ``tf`` (s)."""

    X: np.ndarray
    U: np.ndarray
    tf: float


@dataclass(frozen=True)
class Linearization:
    """Problem linearized about a :class:`Reference`.

    Attributes
    ----------
    disc : Discretization
    g : (q, N)
        Signed, scaled violation of every path-constraint side: ``(g - upper)/scale`` or
        ``(lower - g)/scale`` (feasible where <= 0).
    G : (q, N, n+m)
        Gradient of ``g`` w.r.t. the physical ``z = [x, u]``.
    cost : float
        Objective ``sense * (phi + integral L) / scale`` at the reference.
    cost_grad_z : (N, n+m)
        Gradient of ``cost`` w.r.t. physical node values.
    cost_grad_tf : float
    objective_value : float
        The user's objective (unscaled, with its own sign) at the reference.
    g_int : (q, K, P)
        The same signed scaled violations at ``P`` interior points of every interval.
    G_int : (q, K, P, d)
        Their gradients w.r.t. the interval's physical ``w_k = [x_k, u_k, u_{k+1}, t_f]``
        (through the state sensitivities of the discretization).
    """

    disc: Discretization
    g: np.ndarray
    G: np.ndarray
    cost: float
    cost_grad_z: np.ndarray
    cost_grad_tf: float
    objective_value: float
    g_int: np.ndarray = None
    G_int: np.ndarray = None
    propagation: Propagation = None  # set by evaluate(): reused by linearize(evaluated=)


def constraint_sides(spec: ProblemSpec) -> list[tuple[int, str]]:
    """The (constraint index, "upper"|"lower") sides with a finite limit, in order."""
    sides = []
    for j, pc in enumerate(spec.path_constraints):
        if np.isfinite(pc.upper):
            sides.append((j, "upper"))
        if np.isfinite(pc.lower):
            sides.append((j, "lower"))
    return sides


def linearize(spec: ProblemSpec, ev: FunctionEvaluator, grid: Grid, ref: Reference,
              substeps: int, interior: list[int] = (),
              evaluated: Linearization | None = None) -> Linearization:
    """Linearize dynamics, path constraints and objective about ``ref``.

    ``interior`` (substep indices) adds the path constraints at those points inside every
    interval (between the nodes), linearized through the state sensitivities.
    ``evaluated``, the result of :func:`evaluate` at this same ``ref`` (a trial point that
    was chosen), lends its state propagation, so only the derivatives are computed.
    """
    X, U, tf = ref.X, ref.U, float(ref.tf)
    N = grid.N
    sides = constraint_sides(spec)
    disc = discretize(ev, grid.tau, X, U, tf, substeps, interior if sides else (),
                      propagation=None if evaluated is None else evaluated.propagation)
    q = len(sides)
    nz = spec.n + spec.m
    g = np.zeros((q, N))
    G = np.zeros((q, N, nz))
    XA, UA = _all_points(X, U, None if disc.y_interior is None or not sides
                         else disc.y_interior[:, :, :, 0], disc.fractions)
    cache: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for i, (j, side) in enumerate(sides):
        pc = spec.path_constraints[j]
        if j not in cache:
            cache[j] = ev.pointwise_gradient(pc.fun, XA, UA)
        val, grad = cache[j][0][:N], cache[j][1][:N]
        if side == "upper":
            g[i], G[i] = (val - pc.upper) / pc.scale, grad / pc.scale
        else:
            g[i], G[i] = (pc.lower - val) / pc.scale, -grad / pc.scale

    g_int, G_int = _interior_constraints(spec, disc, sides,
                                         {j: (v[N:], gr[N:]) for j, (v, gr) in cache.items()})
    obj = spec.objective
    phi, dphi_dx, dphi_dtf = ev.mayer_gradient(X[-1], tf)
    grad_z = np.zeros((N, nz))
    grad_z[-1, :spec.n] = dphi_dx
    grad_tf = dphi_dtf
    value = phi
    if obj.lagrange is not None:
        w = grid.trapezoid_weights()
        L, dL = ev.pointwise_gradient(obj.lagrange, X.T, U.T)
        integral = tf * float(w @ L)
        value += integral
        grad_z += tf * w[:, None] * dL
        grad_tf += float(w @ L)
    k = obj.sense / obj.scale
    return Linearization(disc=disc, g=g, G=G, cost=k * value, cost_grad_z=k * grad_z,
                         cost_grad_tf=k * grad_tf, objective_value=value, g_int=g_int,
                         G_int=G_int)


def evaluate(spec: ProblemSpec, ev: FunctionEvaluator, grid: Grid, ref: Reference,
             substeps: int, interior: list[int] = ()) -> Linearization:
    """The nonlinear values of :func:`linearize` without any derivative: defects, path
    constraint sides at the nodes and interior points, cost and objective.

    What the ratio test needs at a trial point, several times cheaper than
    :func:`linearize` (the states are propagated without their sensitivities and the
    functions evaluated without complex steps). The derivative fields (``disc.A``,
    ``disc.Bm``, ``disc.Bp``, ``disc.S``, ``disc.c``, ``G``, ``G_int``, ``cost_grad_z``,
    ``cost_grad_tf``) are None.
    """
    X, U, tf = ref.X, ref.U, float(ref.tf)
    N = grid.N
    K = N - 1
    sides = constraint_sides(spec)
    q = len(sides)
    prop = propagate_stages(ev, grid.tau, X, U, tf, substeps)
    x_prop = prop.x_prop
    if interior and sides:
        x_int = prop.interior_states(interior)
        fr = np.array(interior, dtype=float) / substeps
    else:
        x_int, fr = None, np.zeros(0)
    disc = Discretization(A=None, Bm=None, Bp=None, S=None, c=None, x_prop=x_prop,
                          defect=x_prop - X[1:], fractions=fr, y_interior=None)
    g = np.zeros((q, N))
    g_int = np.zeros((q, K, fr.size))
    P = fr.size
    XA, UA = _all_points(X, U, x_int, fr)
    values: dict[int, tuple[np.ndarray, np.ndarray | None]] = {}
    for i, (j, side) in enumerate(sides):
        pc = spec.path_constraints[j]
        if j not in values:
            v = np.asarray(ev.pointwise(pc.fun, XA, UA), float)
            values[j] = (v[:N], None if x_int is None else v[N:].reshape(K, P))
        val, vint = values[j]
        sign, limit = (1.0, pc.upper) if side == "upper" else (-1.0, pc.lower)
        g[i] = sign * (val - limit) / pc.scale
        if vint is not None:
            g_int[i] = sign * (vint - limit) / pc.scale
    obj = spec.objective
    value = ev.mayer(X[-1], tf)
    if obj.lagrange is not None:
        L = np.asarray(ev.pointwise(obj.lagrange, X.T, U.T), float)
        value += tf * float(grid.trapezoid_weights() @ L)
    k = obj.sense / obj.scale
    return Linearization(disc=disc, g=g, G=None, cost=k * value, cost_grad_z=None,
                         cost_grad_tf=None, objective_value=value, g_int=g_int, G_int=None,
                         propagation=prop)


def _all_points(X: np.ndarray, U: np.ndarray, x_int: np.ndarray | None, f: np.ndarray):
    """States ``(n, N + K P)`` and controls ``(m, N + K P)`` at the nodes ``X (N, n)``,
    ``U (N, m)`` and then at the interior points (states ``x_int (K, P, n)``, at the
    fractions ``f (P,)`` of every interval, with first-order-hold controls), so that a path
    constraint is evaluated at all of them in one call (it is elementwise: the values are
    those of separate calls); the nodes only when ``x_int`` is None."""
    if x_int is None:
        return X.T, U.T
    n, m = X.shape[1], U.shape[1]
    ui = (1.0 - f)[None, :, None] * U[:-1, None, :] + f[None, :, None] * U[1:, None, :]
    return (np.concatenate([X.T, x_int.reshape(-1, n).T], axis=1),
            np.concatenate([U.T, ui.reshape(-1, m).T], axis=1))


def _interior_constraints(spec, disc, sides, values):
    """Path-constraint sides at the interior points: values (q, K, P), gradients
    (q, K, P, d) w.r.t. ``w_k``, from ``values[j] = (value (K P,), gradient (K P, n+m))``
    of constraint ``j`` at the points; empty arrays when there are none."""
    n, m = spec.n, spec.m
    d = n + 2 * m + 1
    K = disc.x_prop.shape[0]
    if disc.y_interior is None or not sides:
        return np.zeros((len(sides), K, 0)), np.zeros((len(sides), K, 0, d))
    f = disc.fractions  # (P,)
    P = f.size
    Psi = disc.y_interior[:, :, :, 1:].reshape(K * P, n, d)
    fr = np.broadcast_to(f[None, :], (K, P)).reshape(-1)
    g_int = np.zeros((len(sides), K, P))
    G_int = np.zeros((len(sides), K, P, d))
    cache = {}
    for i, (j, side) in enumerate(sides):
        pc = spec.path_constraints[j]
        if j not in cache:
            val, grad = values[j]
            Gw = np.einsum("ai,aij->aj", grad[:, :n], Psi)
            Gw[:, n:n + m] += (1.0 - fr)[:, None] * grad[:, n:]
            Gw[:, n + m:n + 2 * m] += fr[:, None] * grad[:, n:]
            cache[j] = (val.reshape(K, P), Gw.reshape(K, P, d))
        val, Gw = cache[j]
        if side == "upper":
            g_int[i], G_int[i] = (val - pc.upper) / pc.scale, Gw / pc.scale
        else:
            g_int[i], G_int[i] = (pc.lower - val) / pc.scale, -Gw / pc.scale
    return g_int, G_int
