"""Diagnostics of a solve: where virtual controls and buffers stay nonzero, where values
are not finite. Reported by constraint name, node and time, in physical units."""

from __future__ import annotations

import math

import numpy as np

from ..model.spec import ProblemSpec
from ..transcription.grid import Grid
from ..transcription.linearize import Linearization, Reference
from ..transcription.scaling import Scaling
from .options import Options

__all__ = ["feasibility_report", "nonfinite_location", "nodes_text"]


def nodes_text(nodes: np.ndarray, times: np.ndarray) -> str:
    """``"node 3 (t=12.5 s), ..."``, or the first and last of more than four nodes."""
    if nodes.size <= 4:
        return ", ".join(f"node {k} (t={t:.4g} s)" for k, t in zip(nodes, times))
    return (f"{nodes.size} nodes from {nodes[0]} (t={times[0]:.4g} s) to {nodes[-1]} "
            f"(t={times[-1]:.4g} s)")


def feasibility_report(spec: ProblemSpec, sc: Scaling, grid: Grid, ref: Reference,
                       lin: Linearization, res, sides, opts: Options) -> list[dict]:
    """Constraints whose virtual controls, buffers, defects or violations exceed tolerance.

    Each entry has ``constraint`` (name), ``kind`` ("dynamics" or "path"), ``max`` (physical
    units), ``nodes`` and ``times`` (s) where it exceeds tolerance, and ``summary`` (text).
    Entries are sorted by scaled magnitude, largest first.
    """
    t = grid.tau * ref.tf
    entries = []
    K = grid.N - 1
    nu = res.nu if res is not None else np.zeros((K, spec.n))
    defect = lin.disc.defect / sc.x_scale
    for i, v in enumerate(spec.states):
        mag = np.maximum(np.abs(nu[:, i]), np.abs(defect[:, i]))
        bad = np.flatnonzero(mag > max(opts.tol_virtual, opts.tol_defect))
        if bad.size:
            worst = float(mag.max())
            entries.append(dict(
                constraint=f"dynamics of {v.name}", kind="dynamics", scaled=worst,
                max=worst * v.scale, nodes=(bad + 1).tolist(), times=t[bad + 1].tolist(),
                summary=(f"dynamics of {v.name}: virtual control/defect up to "
                         f"{worst * v.scale:.3g} {v.units} on intervals ending at "
                         f"{nodes_text(bad + 1, t[bad + 1])}")))
    s = res.s if res is not None else np.zeros((grid.N, len(sides)))
    P = lin.g_int.shape[2] if lin.g_int is not None else 0
    s_int = res.s_int if res is not None and res.s_int is not None else np.zeros((K, 0))
    for i, (j, side) in enumerate(sides):
        pc = spec.path_constraints[j]
        mag = np.maximum(s[:, i] if s.size else 0.0, np.maximum(lin.g[i], 0.0))
        mag_int = np.zeros(K)
        if P:
            gi = np.maximum(lin.g_int[i], 0.0).max(axis=1)
            si = s_int[:, i * P:(i + 1) * P].max(axis=1) if s_int.size else 0.0
            mag_int = np.maximum(gi, si)
        bad = np.flatnonzero(mag > opts.tol_buffer)
        bad_int = np.flatnonzero(mag_int > opts.tol_buffer)
        if bad.size or bad_int.size:
            worst = float(max(mag.max(), mag_int.max(initial=0.0)))
            limit = pc.upper if side == "upper" else pc.lower
            where = []
            if bad.size:
                where.append(nodes_text(bad, t[bad]))
            if bad_int.size:
                where.append(f"inside {bad_int.size} intervals starting at "
                             + nodes_text(bad_int, t[bad_int]))
            entries.append(dict(
                constraint=pc.name, kind="path", side=side, scaled=worst, max=worst * pc.scale,
                nodes=bad.tolist(), times=t[bad].tolist(), intervals=bad_int.tolist(),
                summary=(f"path constraint {pc.name} ({side} limit {limit:.6g}) exceeded by up "
                         f"to {worst * pc.scale:.3g} {pc.units} at {'; '.join(where)}")))
    entries.sort(key=lambda e: -e["scaled"])
    if entries:
        # where the limits are reached: an unmet dynamics equation next to an active limit
        # usually means the limit cannot be met there (e.g. a heat-rate limit below what
        # the vehicle can fly)
        for i, (j, side) in enumerate(sides):
            pc = spec.path_constraints[j]
            act = np.flatnonzero(lin.g[i] > -1e-3)
            if act.size:
                limit = pc.upper if side == "upper" else pc.lower
                entries.append(dict(
                    constraint=pc.name, kind="active", side=side, scaled=0.0, max=0.0,
                    nodes=act.tolist(), times=t[act].tolist(),
                    summary=(f"path constraint {pc.name} at its {side} limit {limit:.6g} "
                             f"{pc.units} at {nodes_text(act, t[act])}")))
    return entries


def _nonfinite_derivative(spec: ProblemSpec, grid: Grid, ref: Reference, ev) -> str:
    """The first state whose derivative is not finite at a node of ``ref``, or ''."""
    try:
        F = np.asarray(ev.dynamics(ref.X.T, ref.U.T), float)  # (n, N)
    except Exception:  # the dynamics themselves fail: the caller reports it
        return ""
    bad = ~np.isfinite(F)
    if not bad.any():
        return ""
    k = int(np.flatnonzero(bad.any(axis=0))[0])
    names = [spec.state_names[i] for i in np.flatnonzero(bad[:, k])]
    return (f"derivative of state {', '.join(names)} at node {k} "
            f"(tau={grid.tau[k]:.4g}) is not finite")


def _all_finite(ref: Reference, lin: Linearization) -> bool:
    """Quick test that every array :func:`nonfinite_location` checks is finite: the sum of an
    array with a NaN or an infinity is not finite. (A sum of finite values can overflow;
    then the full check runs and finds nothing.)"""
    arrays = [ref.X, ref.U, lin.disc.x_prop, lin.g]
    if lin.g_int is not None:
        arrays.append(lin.g_int)
    if lin.disc.A is not None:
        arrays += [lin.disc.A, lin.disc.Bm, lin.disc.Bp]
    if lin.G is not None:
        arrays.append(lin.G)
    if lin.G_int is not None:
        arrays.append(lin.G_int)
    if lin.cost_grad_z is not None:
        arrays.append(lin.cost_grad_z)
    with np.errstate(over="ignore", invalid="ignore"):
        return math.isfinite(lin.cost) and all(math.isfinite(float(a.sum())) for a in arrays)


def nonfinite_location(spec: ProblemSpec, grid: Grid, ref: Reference, lin: Linearization,
                       ev=None) -> str:
    """Text naming the first non-finite quantity of a linearization, or '' if all finite.

    With the :class:`~scvx_reentry.transcription.derivatives.FunctionEvaluator` ``ev``,
    a non-finite propagation is traced to the state whose derivative is not finite at a
    node (a NaN in one derivative spreads to every state within one RK4 step).
    """
    if _all_finite(ref, lin):
        return ""
    if ev is not None and not np.all(np.isfinite(lin.disc.x_prop)):
        named = _nonfinite_derivative(spec, grid, ref, ev)
        if named:
            return named
    checks = [("state", ref.X, spec.state_names), ("control", ref.U, spec.control_names),
              ("propagated state", lin.disc.x_prop, spec.state_names)]
    if lin.disc.A is not None:  # a linearization (not only an evaluation)
        checks += [("state-transition matrix row of",
                    lin.disc.A.reshape(lin.disc.A.shape[0], spec.n, -1).max(axis=2),
                    spec.state_names),
                   ("control sensitivity row of", np.abs(lin.disc.Bm).sum(axis=2)
                    + np.abs(lin.disc.Bp).sum(axis=2), spec.state_names)]
    for what, arr, names in checks:
        bad = ~np.isfinite(arr)
        if bad.any():
            k, i = np.argwhere(bad)[0]
            return f"{what} {names[i]} at node/interval {k} (tau={grid.tau[min(k, grid.N - 1)]:.4g})"
    if not np.all(np.isfinite(lin.g)):
        i, k = np.argwhere(~np.isfinite(lin.g))[0]
        return f"path constraint side {i} at node {k}"
    if lin.g_int is not None and not np.all(np.isfinite(lin.g_int)):
        # between the nodes the RK4 substeps are not projected on the bounds: a step can
        # take them where a limit's formula is undefined (a negative speed to a power)
        i, k, j = np.argwhere(~np.isfinite(lin.g_int))[0]
        return (f"path constraint side {i} inside interval {k} (tau={grid.tau[k]:.4g}), "
                f"interior point {j}")
    if lin.G is not None and not np.all(np.isfinite(lin.G)):
        i, k = np.argwhere((~np.isfinite(lin.G)).any(axis=2))[0]
        return f"gradient of path constraint side {i} at node {k}"
    if lin.G_int is not None and not np.all(np.isfinite(lin.G_int)):
        i, k, j = np.argwhere((~np.isfinite(lin.G_int)).any(axis=3))[0]
        return (f"gradient of path constraint side {i} inside interval {k} "
                f"(tau={grid.tau[k]:.4g}), interior point {j}")
    if not (np.isfinite(lin.cost) and (lin.cost_grad_z is None
                                       or np.all(np.isfinite(lin.cost_grad_z)))):
        return "objective or its gradient"
    return ""
