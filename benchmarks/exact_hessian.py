"""What exact second derivatives of the dynamics would buy over the BFGS blocks.

The subproblem's quadratic model uses one damped-BFGS block per interval
(``scvx/curvature.py``). This script replaces those blocks by the exact Hessian of each
interval's part of the Lagrangian, ``-lambda_k . F_k(w_k)`` (scaled ``w_k = [x_k, u_k,
u_{k+1}, t_f]``), by forward differences of its gradient ``-M_k(w)' lambda_k`` (11 extra
discretizations per update, batched over all intervals), made positive definite per
block, and solves the five feasible seed cases at N = 100:

- ``--mode every``: exact blocks at every update, on every grid;
- ``fine-start``: exact blocks once, at the first update of the last grid, BFGS after;
- ``fine-every``: exact blocks at every update of the last grid, BFGS on the coarse one;
- ``--clip abs`` replaces each block's eigenvalues by ``max(|e|, hessian_initial)``,
  ``floor`` by ``max(e, hessian_initial)``.

It first checks the difference quotients at the first update of the last grid of WR inf:
for random steps ``s`` of two sizes, how well ``H s`` and the BFGS blocks' ``B s``
predict the change of the gradient ``y``, and how many blocks (and their control and
``t_f`` parts) are indefinite. It is an
experiment on the library's internals (it patches ``_Loop``), not part of it. Run:

    python benchmarks/exact_hessian.py [--mode every fine-start fine-every] [--clip abs floor]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import seed_cases  # noqa: E402
from problems.rizvi2012.cases import CASES  # noqa: E402
from problems.rizvi2012.study import STUDY_OPTIONS, solve_case  # noqa: E402
from scvx_reentry.convex.data import scaled_dynamics  # noqa: E402
from scvx_reentry.scvx import loop  # noqa: E402
from scvx_reentry.transcription.discretize import discretize, interval_blocks  # noqa: E402

STEP = 1e-6  # forward-difference step in scaled units


def lagrangian_gradient(lp, X, U, tf, lam) -> np.ndarray:
    """``(K, d)`` gradients ``M_k(w_k)' lambda_k`` of every interval at ``(X, U, tf)``."""
    disc = discretize(lp.ev, lp.grid.tau, X, U, tf, lp.opts.substeps)
    M, _ = scaled_dynamics(lp.sc, disc)
    return np.einsum("kij,ki->kj", M, lam)


def exact_blocks(lp, X, U, tf, lam) -> np.ndarray:
    """``(K, d, d)`` forward-difference Hessians of ``-lambda_k . F_k`` (not symmetrized).

    A state column perturbs every node at once (``x_k`` enters interval ``k`` only); a
    control column perturbs the even nodes, then the odd ones, which gives the ``u_k``
    column of the intervals of that parity and the ``u_{k+1}`` column of the others."""
    sc, n, m = lp.sc, lp.spec.n, lp.spec.m
    K = X.shape[0] - 1
    g0 = lagrangian_gradient(lp, X, U, tf, lam)
    H = np.zeros((K, n + 2 * m + 1, n + 2 * m + 1))
    for j in range(n):
        Xp = X.copy()
        Xp[:, j] += STEP * sc.x_scale[j]
        H[:, :, j] = -(lagrangian_gradient(lp, Xp, U, tf, lam) - g0) / STEP
    parity = np.arange(K) % 2
    for i in range(m):
        for p in (0, 1):
            Up = U.copy()
            Up[p::2, i] += STEP * sc.u_scale[i]
            col = -(lagrangian_gradient(lp, X, Up, tf, lam) - g0) / STEP
            left = parity == p
            H[left, :, n + i] = col[left]
            H[~left, :, n + m + i] = col[~left]
    H[:, :, -1] = -(lagrangian_gradient(lp, X, U, tf + STEP * sc.tf_scale, lam) - g0) / STEP
    return H


def convexified(H: np.ndarray, clip: str, floor: float) -> np.ndarray:
    """Symmetric part of every block with its eigenvalues clipped (``abs`` or ``floor``)."""
    w, V = np.linalg.eigh(0.5 * (H + np.swapaxes(H, 1, 2)))
    w = np.maximum(np.abs(w), floor) if clip == "abs" else np.maximum(w, floor)
    return np.einsum("kij,kj,klj->kil", V, w, V)


def check(lp, ref, lam) -> list[str]:
    """Lines on the difference quotients at ``ref``: prediction of ``y`` by ``H s`` and by
    the BFGS blocks, asymmetry, indefinite blocks."""
    sc, n = lp.sc, lp.spec.n
    X, U, tf = ref.X, ref.U, float(ref.tf)
    H = exact_blocks(lp, X, U, tf, lam)
    g0 = lagrangian_gradient(lp, X, U, tf, lam)
    Hs = 0.5 * (H + np.swapaxes(H, 1, 2))
    w = np.linalg.eigvalsh(Hs)
    indefinite = int(np.sum(w[:, 0] < -1e-8 * np.abs(w).max(axis=1)))
    wu = np.linalg.eigvalsh(Hs[:, n:, n:])  # the controls' and t_f's part of each block
    out = [f"  N = {lp.grid.N}: {indefinite} of {H.shape[0]} blocks indefinite; eigenvalues "
           f"from {w.min():.3g} to {w.max():.3g}; |H - H'| / |H| = "
           f"{np.linalg.norm(H - np.swapaxes(H, 1, 2)) / np.linalg.norm(H):.1e}",
           f"  their [u_k, u_k+1, t_f] parts: {int(np.sum(wu[:, 0] < 0))} of {H.shape[0]} "
           f"indefinite, eigenvalues from {wu.min():.3g} to {wu.max():.3g}"]
    rng = np.random.default_rng(0)
    for size in (1e-3, 1e-4):
        dZ = rng.normal(size=X.shape[:1] + (n + lp.spec.m,)) * size
        dtf = float(rng.normal()) * size
        y = -(lagrangian_gradient(lp, X + dZ[:, :n] * sc.x_scale, U + dZ[:, n:] * sc.u_scale,
                                  tf + dtf * sc.tf_scale, lam) - g0)
        s = interval_blocks(dZ, dtf, n)
        ny = np.linalg.norm(y)
        e_h = np.linalg.norm(np.einsum("kij,kj->ki", H, s) - y) / ny
        e_b = np.linalg.norm(np.einsum("kij,kj->ki", lp.bfgs.B, s) - y) / ny
        out.append(f"  random step of size {size:g}: |H s - y| / |y| = {e_h:.1e}, "
                   f"BFGS blocks |B s - y| / |y| = {e_b:.2g}")
    return out


def patched(mode: str, clip: str, final_nodes: int, report: list | None = None):
    """Install the exact blocks in ``_Loop`` (returns the function that undoes it)."""
    original_linearize, original_update = loop._Loop._linearize, loop._Loop._update_curvature

    def linearize(self, ref, evaluated=None):
        self._exact_ref = ref  # the last linearized point: the chosen candidate
        return original_linearize(self, ref, evaluated)

    def update(self, lin, lin_c, lam, dZ, dtf):
        fine = self.grid.N == final_nodes
        first = not getattr(self, "_exact_done", False)
        if report is not None and fine and first:
            report.extend(check(self, self._exact_ref, lam))
        use = (mode == "every" or (mode == "fine-every" and fine)
               or (mode == "fine-start" and fine and first))
        if mode == "bfgs" or not use:
            original_update(self, lin, lin_c, lam, dZ, dtf)
        else:
            r = self._exact_ref
            H = exact_blocks(self, r.X, r.U, float(r.tf), lam)
            self.bfgs.B[...] = convexified(H, clip, self.opts.hessian_initial)
        if fine:
            self._exact_done = True

    loop._Loop._linearize, loop._Loop._update_curvature = linearize, update

    def undo():
        loop._Loop._linearize, loop._Loop._update_curvature = original_linearize, original_update
    return undo


def run(mode: str, clip: str, nodes: int, cases: list[str]) -> None:
    """:func:`seed_cases.run` with the exact blocks of ``mode`` installed."""
    undo = patched(mode, clip, nodes)
    try:
        seed_cases.run(cases, nodes, STUDY_OPTIONS)
    finally:
        undo()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--mode", nargs="+", default=["every", "fine-start", "fine-every"],
                   choices=["every", "fine-start", "fine-every"])
    p.add_argument("--clip", nargs="+", default=["abs", "floor"], choices=["abs", "floor"])
    p.add_argument("--nodes", type=int, default=100)
    p.add_argument("--cases", nargs="+", default=seed_cases.FEASIBLE, choices=[c.name for c in CASES])
    args = p.parse_args(argv)
    report: list[str] = []
    undo = patched("bfgs", "abs", args.nodes, report)
    try:
        solve_case({c.name: c for c in CASES}["WR_inf"], args.nodes, options=STUDY_OPTIONS)
    finally:
        undo()
    print("difference quotients at the first update of the last grid, WR_inf:")
    print("\n".join(report))
    print("BFGS blocks (the library's default):")
    run("bfgs", "abs", args.nodes, args.cases)
    for mode in args.mode:
        for clip in args.clip:
            print(f"exact blocks, --mode {mode} --clip {clip}:")
            run(mode, clip, args.nodes, args.cases)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
