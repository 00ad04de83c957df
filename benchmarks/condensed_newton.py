"""An experiment: the SCvx model with the exact reduced Hessian in place of the BFGS blocks.

``reduced_hessian.py`` shows that the BFGS blocks' curvature on the feasible steps is
10-30 times stiffer than the exact one at the top of its spectrum. This script replaces
the quadratic model of the subproblem, for one solve, by the exact Hessian of the
Lagrangian condensed onto ``v = [vec U, t_f]`` (scaled; ``reduced_hessian.step_basis``:
the states following by the linearized dynamics from the fixed initial state), made
positive definite by clipping its eigenvalues at ``--floor``, as a dense term
``1/2 |R (v - v_ref)|^2`` with ``R' R`` that matrix (a Parameter added to the compiled
subproblem). The blocks keep only ``hessian_initial * I``. The multipliers are the
subproblem's of the last update; until there is one, and on the first iteration of
every grid, the model is the library's. The ratio test predicts with the same quadratic.
It patches ``Subproblem`` and ``_Loop`` for the run; it is not part of the library.
Prints, per case, status, iterations per grid, objective and time (``seed_cases.run``)
with the defaults, then with the condensed model.
Run:

    python benchmarks/condensed_newton.py [--cases WB_inf WR_inf] [--nodes 100]
        [--floor 1e-3]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cvxpy as cp
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from reduced_hessian import exact_reduced  # noqa: E402
import seed_cases  # noqa: E402

from problems.rizvi2012.cases import CASES  # noqa: E402
from problems.rizvi2012.study import STUDY_OPTIONS  # noqa: E402
from scvx_reentry.convex import clear_cache  # noqa: E402
from scvx_reentry.convex import subproblem as subproblem_module  # noqa: E402
from scvx_reentry.scvx import loop  # noqa: E402


def condensed_hessian(lp, lin, lam, floor: float) -> np.ndarray:
    """``(p, p)`` exact Hessian of the Lagrangian on ``v`` at the loop's reference
    (``reduced_hessian.exact_reduced``), its eigenvalues clipped at ``floor``."""
    Hr, _, _ = exact_reduced(lp, lin, lam)
    w, V = np.linalg.eigh(0.5 * (Hr + Hr.T))
    return (V * np.maximum(w, floor)) @ V.T


def install(floor: float, only_nodes: int | None = None):
    """Patch the subproblem and the loop (the model on every grid, or on the grid of
    ``only_nodes`` nodes only); returns the function that undoes it."""
    original_init = subproblem_module.Subproblem.__init__
    original_chol, original_update = loop._Loop._chol, loop._Loop._update_curvature
    original_quadratic = loop._model_quadratic
    state = {}  # the loop's current R, by the loop

    def init(self, spec, N, *args, **kwargs):
        original_init(self, spec, N, *args, **kwargs)
        p = N * spec.m + 1
        R, r = cp.Parameter((p, p), name="R"), cp.Parameter(p, name="r_ref")
        v = cp.hstack([cp.reshape(self.U, (N * spec.m,), order="C"),
                       cp.reshape(self.tf, (1,), order="C")])
        self.P["R"], self.P["r_ref"] = R, r
        obj = self.problem.objective.args[0] + 0.5 * cp.sum_squares(R @ v - r)
        self.problem = cp.Problem(cp.Minimize(obj), self.problem.constraints)
        assert self.problem.is_dpp()

    def chol(self):
        N, n, m = self.grid.N, self.spec.n, self.spec.m
        p = N * m + 1
        lam = getattr(self, "_cn_lam", None)
        lin = next((li for r, li in getattr(self, "_cn_lin", []) if r is self.ref), None)
        if lam is None or lin is None or only_nodes not in (None, N):
            C, R = original_chol(self), np.zeros((p, p))
        else:
            Hr = condensed_hessian(self, lin, lam, floor)
            R = np.linalg.cholesky(Hr).T  # R' R = Hr
            d = self.bfgs.B.shape[1]
            C = np.broadcast_to(np.sqrt(self.opts.hessian_initial) * np.eye(d),
                                self.bfgs.B.shape).copy()
        sc = self.sc
        Uh = (self.ref.U - sc.u_offset) / sc.u_scale
        tfh = (float(self.ref.tf) - sc.tf_offset) / sc.tf_scale
        v_ref = np.concatenate([Uh.reshape(-1), [tfh]])
        self.sub.set_parameters({"R": R, "r_ref": R @ v_ref})
        state["R"], state["m"] = R, m
        return C

    def update(self, lin, lin_c, lam, dZ, dtf):
        original_update(self, lin, lin_c, lam, dZ, dtf)
        self._cn_lam = lam

    original_linearize = loop._Loop._linearize

    def linearize(self, ref, evaluated=None):
        out = original_linearize(self, ref, evaluated)
        # the linearizations of the reference and of the latest candidate (by identity)
        self._cn_lin = [(ref, out)] + [(r, li) for r, li in getattr(self, "_cn_lin", [])
                                       if r is self.ref and r is not ref]
        return out

    def quadratic(chol, dZ, dtf, n):
        q = original_quadratic(chol, dZ, dtf, n)
        R = state.get("R")
        if R is None:
            return q
        dv = np.concatenate([dZ[:, n:].reshape(-1), [dtf]])
        return q + 0.5 * float(np.sum((R @ dv) ** 2))

    subproblem_module.Subproblem.__init__ = init
    loop._Loop._chol, loop._Loop._update_curvature = chol, update
    loop._Loop._linearize, loop._model_quadratic = linearize, quadratic

    def undo():
        subproblem_module.Subproblem.__init__ = original_init
        loop._Loop._chol, loop._Loop._update_curvature = original_chol, original_update
        loop._Loop._linearize, loop._model_quadratic = original_linearize, original_quadratic
        clear_cache()
    return undo


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", nargs="+", default=seed_cases.FEASIBLE,
                   choices=[c.name for c in CASES])
    p.add_argument("--nodes", type=int, default=100)
    p.add_argument("--floor", type=float, default=1e-3,
                   help="smallest eigenvalue of the condensed Hessian")
    p.add_argument("--last-grid-only", action="store_true",
                   help="the condensed model on the last grid only (BFGS on the coarse ones)")
    args = p.parse_args(argv)
    print("defaults (BFGS blocks):")
    seed_cases.run(args.cases, args.nodes, STUDY_OPTIONS)
    clear_cache()
    undo = install(args.floor, args.nodes if args.last_grid_only else None)
    try:
        print(f"condensed exact Hessian, eigenvalues clipped at {args.floor:g}"
              f"{', on the last grid only' if args.last_grid_only else ''}:")
        seed_cases.run(args.cases, args.nodes, STUDY_OPTIONS)
    finally:
        undo()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
