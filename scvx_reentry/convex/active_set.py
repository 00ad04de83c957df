"""Re-solve a convex QP from the active set of an earlier solution (second-order corrections).

A second-order correction solves the same subproblem again with only the dynamics' constant
terms changed (the constraint vector ``b``). When the set of active inequalities does not
change, the new solution is that of the equality-constrained QP

    minimize 1/2 x'Px + q'x   subject to   A_E x = b_E
    (E = the equality rows and the inequality rows active at the earlier solution)

whose KKT matrix ``[[P, A_E'], [A_E, 0]]`` is the same for every correction: it is
factorized once and each correction costs a few triangular solves instead of an
interior-point solve (about 25 factorizations). When the active set does change (in the
seed study, usually by one or two bounds of the trust-region box), a primal working-set
method (Nocedal & Wright, Numerical Optimization, Algorithm 16.3, here adding every
violated inequality, or dropping every negative multiplier, at once) moves to the new one with a few more factorizations. This is
the second-order correction of SQP methods, which starts from the working set of the step
it corrects (ibid., section 18.3). A result is used only if it meets the KKT conditions
of the full QP (primal feasibility, multipliers of the active inequalities >= 0), so it is
the QP's solution, as Clarabel's would be; otherwise the caller solves the QP with
Clarabel.

Conventions are Clarabel's (``A x + s = b``, ``s`` in the zero cone for the first
``zero`` rows and in the nonnegative orthant for the next ``nonneg`` rows, duals ``z``).
"""

from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = ["ActiveSetQP"]


def _factorize(K):
    """LDL' of the quasi-definite KKT matrix by QDLDL (installed with cvxpy: 4.5 ms for
    the seed problem's 9159 x 9159 system), else SuperLU (35 ms)."""
    try:
        import qdldl
    except ImportError:  # pragma: no cover - cvxpy requires qdldl
        return spla.splu(K, permc_spec="COLAMD")
    return qdldl.Solver(K)


class ActiveSetQP:
    """A convex QP re-solved by a primal working-set method from one of its solutions.

    The working set starts as the active set of the earlier solution ``(s, z)``. Each
    :meth:`solve` factorizes the KKT matrix of the working set (kept between calls while
    the set does not change), adds every inequality the new point violates or else drops
    every active inequality with a negative multiplier, for at most ``MAX_CHANGES``
    changes (none when more than ``MAX_MOVES`` inequalities would have to move). The answer is returned only when it meets the KKT conditions of the full QP
    (equality rows to ``TOL_EQ``, inequalities to ``TOL``, multipliers >= ``-TOL_DUAL``),
    so it is the QP's solution; otherwise None and the caller solves with Clarabel.

    Parameters
    ----------
    P, q, A, b
        Clarabel data of the solved QP (``P`` upper triangular or full).
    zero, nonneg : int
        Row counts of the zero cone and of the nonnegative cone (no other cones).
    s, z : arrays
        Slacks and duals of the earlier solution.
    """

    TOL = 1e-7  # relative tolerance of the inequalities
    TOL_EQ = 1e-8  # of the equality rows: Clarabel's tol_feas (an active set that
    # over-determines the new point gives a least-squares answer: refused here)
    TOL_DUAL = 1e-7  # relative tolerance of the multipliers' sign
    REG = 1e-10  # regularization of the (1,1) and (2,2) blocks
    MAX_CHANGES = 4  # working-set changes per solve before giving up
    MAX_MOVES = 10  # give up at once when more inequalities must enter or leave
    refusal = ""  # why the last solve returned None (empty after a success)

    def __init__(self, P, q, A, b, zero: int, nonneg: int, s, z):
        self.q = np.asarray(q, float).copy()
        n = A.shape[1]
        self.n, self.zero, self.nonneg = n, zero, nonneg
        self.ineq = np.arange(zero, zero + nonneg)
        Pt = sp.triu(P, format="coo")
        off = Pt.row != Pt.col
        # the full symmetric P and its regularized diagonal, in COO, for every assembly
        self._P_coo = (np.concatenate([Pt.row, Pt.col[off], np.arange(n)]),
                       np.concatenate([Pt.col, Pt.row[off], np.arange(n)]),
                       np.concatenate([Pt.data, Pt.data[off], np.full(n, self.REG)]))
        self.Pfull = sp.csr_matrix((np.concatenate([Pt.data, Pt.data[off]]),
                                    (self._P_coo[0][:-n], self._P_coo[1][:-n])), shape=(n, n))
        self.A = sp.csr_matrix(A)
        self._set_working(self.ineq[s[zero:zero + nonneg] < z[zero:zero + nonneg]])

    def _set_working(self, active: np.ndarray) -> None:
        """Factorize the KKT matrix ``[[P + reg I, A_E'], [A_E, -reg I]]`` of the equality
        rows and the inequalities ``active`` (one COO assembly)."""
        n = self.n
        self.active = np.sort(active)
        self.E = np.concatenate([np.arange(self.zero), self.active])
        self.inactive = np.setdiff1d(self.ineq, self.active, assume_unique=True)
        AE = self.A[self.E].tocoo()
        m = AE.shape[0]
        pr, pc, pv = self._P_coo
        rows = np.concatenate([pr, n + AE.row, AE.col, n + np.arange(m)])
        cols = np.concatenate([pc, AE.col, n + AE.row, n + np.arange(m)])
        vals = np.concatenate([pv, AE.data, AE.data, np.full(m, -self.REG)])
        self.K = sp.csc_matrix((vals, (rows, cols)), shape=(n + m, n + m))
        self.reg = np.concatenate([np.full(n, self.REG), np.full(m, -self.REG)])
        self.lu = _factorize(self.K)

    @classmethod
    def build(cls, P, q, A, b, zero: int, nonneg: int, s, z) -> "ActiveSetQP | None":
        """The working-set solver started at the solution ``(s, z)``, or None when it cannot
        serve: a vertex (as many active rows as variables, which any change of ``b`` moves
        off) or a singular KKT matrix."""
        lo, hi = zero, zero + nonneg
        if zero + int(np.count_nonzero(s[lo:hi] < z[lo:hi])) >= A.shape[1]:
            return None
        try:
            return cls(P, q, A, b, zero, nonneg, s, z)
        except (RuntimeError, ValueError):  # singular KKT matrix
            return None

    def _kkt_point(self, b: np.ndarray):
        """Solution ``(x, y)`` of the working set's KKT system for ``b``."""
        rhs = np.concatenate([-self.q, b[self.E]])
        sol = self.lu.solve(rhs)
        for _ in range(2):  # refine against the unregularized KKT matrix K - diag(reg)
            sol = sol + self.lu.solve(rhs - (self.K @ sol - self.reg * sol))
        return sol[:self.n], sol[self.n:]

    def solve(self, b: np.ndarray):
        """A Clarabel-like solution for the constraint vector ``b``, or None when no
        working set within ``MAX_CHANGES`` changes meets the KKT conditions (the caller
        then solves in full)."""
        t0 = time.perf_counter()
        scale_b = 1.0 + np.max(np.abs(b), initial=0.0)
        for change in range(self.MAX_CHANGES + 1):
            x, y = self._kkt_point(b)
            if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
                self.refusal = "non-finite KKT solution"
                return None
            slack = b - self.A @ x
            if np.max(np.abs(slack[self.E]), initial=0.0) > self.TOL_EQ * scale_b:
                self.refusal = f"equality rows not met after {change} changes"
                return None  # no point meets these rows: over-determined working set
            violated = self.inactive[slack[self.inactive] < -self.TOL * scale_b]
            ya = y[self.zero:]  # multipliers of the active inequalities
            tol_d = self.TOL_DUAL * (1.0 + np.max(np.abs(y), initial=0.0))
            negative = ya < -tol_d
            if not violated.size and not negative.any():
                break  # KKT point of the full QP
            n_bad = violated.size + int(np.count_nonzero(negative))
            if change == self.MAX_CHANGES or n_bad > self.MAX_MOVES:
                self.refusal = (f"not optimal after {change} changes ({violated.size} "
                                f"violated inequalities, {n_bad - violated.size} negative "
                                "multipliers)")
                return None
            active = self.active
            if violated.size:
                active = np.concatenate([active, violated])
            else:  # every active inequality with a negative multiplier leaves at once
                active = active[~negative]
            if self.zero + active.size >= self.n:
                self.refusal = f"a vertex after {change + 1} changes"
                return None  # a vertex or over-determined: Clarabel's job
            try:
                self._set_working(active)
            except (RuntimeError, ValueError):  # singular KKT matrix
                self.refusal = f"singular KKT matrix after {change + 1} changes"
                return None
        self.refusal = ""
        z = np.zeros(b.shape[0])
        z[self.E] = y
        z[self.active] = np.maximum(z[self.active], 0.0)
        s = np.zeros(b.shape[0])
        s[self.inactive] = np.maximum(slack[self.inactive], 0.0)
        obj = 0.5 * float(x @ (self.Pfull @ x)) + float(self.q @ x)
        return SimpleNamespace(status="Solved", x=x, z=z, s=s, obj_val=obj,
                               solve_time=time.perf_counter() - t0, iterations=change)
