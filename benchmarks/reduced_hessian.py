"""The curvature the SCvx model has, and the one it would need, on the space of feasible steps.

The subproblem's quadratic model is one damped-BFGS block per interval
(``scvx/curvature.py``), a model of the Lagrangian's Hessian in the full space of states,
controls and ``t_f``. What decides a step, though, is that Hessian on the steps that keep
the linearized constraints: the **reduced Hessian** ``Z' H Z``. This script stops one
seed-case solve at chosen iterations of one grid and compares, on that space,

* ``exact``: the exact Hessian of the Lagrangian, from the blocks of ``-lambda_k . F_k``
  by forward differences (``exact_hessian.exact_blocks``; ``lambda`` the subproblem's
  dynamics multipliers) and the Mayer term's Hessian in the final state;
* ``BFGS``: the blocks the loop holds after that iteration's update.

The steps: controls and ``t_f`` free, states following by the linearized dynamics from the
fixed initial state (``Z``, by the recursion of the scaled ``M_k``), then held by the
fixed final states, the controls at a bound and the path-constraint sides within 1e-6 of
their limit at the nodes (their linearized rows, as equalities). For each iteration it
prints the reduced Hessians' extreme eigenvalues and how many are negative, and the
decrease a Newton step on the reduced quadratic model would predict, ``1/2 g' H^-1 g``
(``g`` the reduced gradient of the linearized cost), with each Hessian (the exact one
only where it is positive definite), against the decrease of the cost that the rest of
that grid's solve achieved. Run:

    python benchmarks/reduced_hessian.py [--case WR_inf] [--grid 50]
        [--iterations 10 20 30 40 50]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from exact_hessian import STEP, exact_blocks  # noqa: E402

from problems.rizvi2012.cases import CASES  # noqa: E402
from problems.rizvi2012.study import solve_case  # noqa: E402
from scvx_reentry.scvx import loop  # noqa: E402


def step_basis(M: np.ndarray, N: int, n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """``(Sx (N, n, p), W (K, d, p))``: the scaled states' and each block ``w_k``'s change
    per unit change of ``v = [vec U, t_f]`` (``p = N m + 1``), with ``x_0`` fixed and
    ``x_{k+1} = M_k w_k``."""
    K, p = N - 1, N * m + 1
    Sx = np.zeros((N, n, p))
    W = np.zeros((K, n + 2 * m + 1, p))
    for k in range(K):
        W[k, :n] = Sx[k]
        W[k, n + np.arange(m), k * m + np.arange(m)] = 1.0
        W[k, n + m + np.arange(m), (k + 1) * m + np.arange(m)] = 1.0
        W[k, -1, -1] = 1.0
        Sx[k + 1] = M[k] @ W[k]
    return Sx, W


def mayer_hessian(lp, xf: np.ndarray, tf: float) -> np.ndarray:
    """Forward-difference Hessian (n, n) of the scaled cost's Mayer term in the scaled final
    state."""
    sc, n = lp.sc, lp.spec.n
    k = lp.spec.objective.sense / lp.spec.objective.scale

    def grad(x):
        return k * np.asarray(lp.ev.mayer_gradient(x, tf)[1], float) * sc.x_scale

    g0 = grad(xf)
    H = np.empty((n, n))
    for j in range(n):
        x = xf.copy()
        x[j] += STEP * sc.x_scale[j]
        H[:, j] = (grad(x) - g0) / STEP
    return 0.5 * (H + H.T)


def held_rows(lp, lin, Sx: np.ndarray, bounds_tol: float = 1e-6) -> np.ndarray:
    """Rows ``C (r, p)`` of the steps held at zero: fixed final states, controls at a bound,
    path-constraint sides within ``bounds_tol`` of their limit at the nodes."""
    spec, sc = lp.spec, lp.sc
    N, n, m = lp.grid.N, spec.n, spec.m
    p = N * m + 1
    rows = [Sx[-1, i] for i, v in enumerate(spec.states) if v.final.kind == "fixed"]
    U = lp.ref.U
    lo, hi = spec.vectors("lower", "control"), spec.vectors("upper", "control")
    for k in range(N):
        for i in range(m):
            span = hi[i] - lo[i] if np.isfinite(hi[i] - lo[i]) else 1.0
            if min(U[k, i] - lo[i], hi[i] - U[k, i]) <= bounds_tol * span:
                e = np.zeros(p)
                e[k * m + i] = 1.0
                rows.append(e)
    if lin.g.size:
        Gs = np.swapaxes(lin.G, 0, 1) * sc.z_scale  # (N, q, n + m), scaled like pc_G
        for k, j in zip(*np.nonzero(lin.g.T >= -bounds_tol)):
            e = Gs[k, j, :n] @ Sx[k]
            e[k * m:(k + 1) * m] += Gs[k, j, n:]
            rows.append(e)
    return np.array(rows).reshape(-1, p)


def null_space(C: np.ndarray, p: int) -> np.ndarray:
    """Orthonormal basis ``(p, p - rank C)`` of the steps ``v`` with ``C v = 0``."""
    if not C.size:
        return np.eye(p)
    _, s, Vt = np.linalg.svd(C)
    rank = int(np.sum(s > 1e-10 * s[0]))
    return Vt[rank:].T


def condense(W: np.ndarray, blocks: np.ndarray) -> np.ndarray:
    """``W' blockdiag(blocks) W`` ``(p, p)``: interval blocks ``(K, d, d)`` on ``w_k``
    carried onto ``v`` by :func:`step_basis`'s ``W (K, d, p)``."""
    K, d, p = W.shape
    T = np.einsum("kde,kep->kdp", blocks, W)
    return W.reshape(K * d, p).T @ T.reshape(K * d, p)


def exact_reduced(lp, lin, lam) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(H_r (p, p), Sx, W)``: the exact Hessian of the Lagrangian on ``v`` at the loop's
    reference (the exact blocks, symmetrized, and the Mayer term's Hessian), with
    :func:`step_basis` of the linearization ``lin`` of that reference."""
    spec, ref = lp.spec, lp.ref
    M, _ = lp._scaled(lin)
    Sx, W = step_basis(M, lp.grid.N, spec.n, spec.m)
    H = exact_blocks(lp, ref.X, ref.U, float(ref.tf), lam)
    H = 0.5 * (H + np.swapaxes(H, 1, 2))
    Hm = mayer_hessian(lp, ref.X[-1], float(ref.tf))
    return condense(W, H) + Sx[-1].T @ Hm @ Sx[-1], Sx, W


def analyse(lp, lin, lam, B: np.ndarray) -> dict:
    """The reduced Hessians and Newton decreases at the loop's current reference."""
    spec, sc = lp.spec, lp.sc
    N, n, m = lp.grid.N, spec.n, spec.m
    H_r, Sx, W = exact_reduced(lp, lin, lam)
    B_r = condense(W, B)
    gz = lin.cost_grad_z * sc.z_scale  # (N, n + m) scaled
    g = np.einsum("kn,knp->p", gz[:, :n], Sx)
    g[:N * m] += gz[:, n:].reshape(-1)
    g[-1] += lin.cost_grad_tf * sc.tf_scale
    Q = null_space(held_rows(lp, lin, Sx), N * m + 1)
    Hq, Bq, gq = Q.T @ H_r @ Q, Q.T @ B_r @ Q, Q.T @ g
    wh, wb = np.linalg.eigvalsh(Hq), np.linalg.eigvalsh(Bq)
    exact_decrease = 0.5 * gq @ np.linalg.solve(Hq, gq) if wh[0] > 0 else np.nan
    return dict(dim=Q.shape[1], exact_min=wh[0], exact_max=wh[-1],
                exact_negative=int(np.sum(wh < 0)), bfgs_min=wb[0], bfgs_max=wb[-1],
                exact_decrease=exact_decrease,
                bfgs_decrease=0.5 * gq @ np.linalg.solve(Bq, gq),
                gradient=float(np.linalg.norm(gq)))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", default="WR_inf", choices=[c.name for c in CASES])
    p.add_argument("--nodes", type=int, default=100, help="the solve's grid")
    p.add_argument("--grid", type=int, default=50, help="the grid whose iterations to stop at")
    p.add_argument("--iterations", nargs="+", type=int, default=[10, 20, 30, 40, 50],
                   help="iterations of that grid (counted from 1 on it)")
    args = p.parse_args(argv)
    rows, costs = {}, []
    original = loop._Loop._update_curvature

    def update(self, lin, lin_c, lam, dZ, dtf):
        original(self, lin, lin_c, lam, dZ, dtf)
        if self.grid.N != args.grid:
            return
        count = len([r for r in self.history]) + 1  # this iteration, not yet recorded
        if count in args.iterations and count not in rows:
            rows[count] = analyse(self, lin, lam, self.bfgs.B.copy())
            rows[count]["cost"] = self._cost(lin)

    loop._Loop._update_curvature = update
    try:
        case = next(c for c in CASES if c.name == args.case)
        sol, _ = solve_case(case, nodes=args.nodes)
    finally:
        loop._Loop._update_curvature = original
    on_grid = [r for r in sol.history if r.nodes == args.grid]
    final_cost = on_grid[-1].penalized_cost if on_grid else np.nan
    print(f"{args.case}, N = {args.nodes}, stopped on the N = {args.grid} grid "
          f"({len(on_grid)} iterations there, {sol.status.name}); reduced Hessians on the "
          "feasible steps, scaled units")
    print(f"{'it':>3} {'dim':>4} {'exact: min eig':>14} {'max':>8} {'neg':>4} "
          f"{'BFGS: min eig':>13} {'max':>8} {'|g|':>8} {'Newton decr. exact':>18} "
          f"{'BFGS':>9} {'rest of grid':>12}")
    for it in sorted(rows):
        r = rows[it]
        print(f"{it:3d} {r['dim']:4d} {r['exact_min']:14.3g} {r['exact_max']:8.3g} "
              f"{r['exact_negative']:4d} {r['bfgs_min']:13.3g} {r['bfgs_max']:8.3g} "
              f"{r['gradient']:8.3g} {r['exact_decrease']:18.3g} {r['bfgs_decrease']:9.3g} "
              f"{r['cost'] - final_cost:12.3g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
