"""Re-solve a convex QP on the active set of an earlier solution (second-order corrections).

A second-order correction solves the same subproblem again with only the dynamics' constant
terms changed (the constraint vector ``b``). When the set of active inequalities does not
change, the new solution is that of the equality-constrained QP

    minimize 1/2 x'Px + q'x   subject to   A_E x = b_E
    (E = the equality rows and the inequality rows active at the earlier solution)

whose KKT matrix ``[[P, A_E'], [A_E, 0]]`` is the same for every correction: it is
factorized once and each correction costs a few triangular solves instead of an
interior-point solve (about 25 factorizations). This is the second-order correction of SQP
methods, which keeps the working set of the step it corrects (Nocedal & Wright, Numerical
Optimization, section 18.3). The result is used only if every inactive inequality still
holds (the point is feasible for the full subproblem) and the equality rows are met to the
solver's tolerance; otherwise the caller solves the QP with Clarabel. Multipliers of the
active inequalities are not required to keep their sign: the corrected point is judged by
the ratio test like any candidate, and the multipliers of the dynamics (used by the
quasi-Newton update) come from the equality rows, which are exact.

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
    """The KKT system of a QP at the active set of one of its solutions.

    Parameters
    ----------
    P, q, A, b
        Clarabel data of the solved QP (``P`` upper triangular or full).
    zero, nonneg : int
        Row counts of the zero cone and of the nonnegative cone (no other cones).
    s, z : arrays
        Slacks and duals of the earlier solution.
    """

    TOL = 1e-7  # relative tolerance of the inactive inequalities
    TOL_EQ = 1e-8  # of the equality rows: Clarabel's tol_feas (an active set that
    # over-determines the new point gives a least-squares answer: refused here)
    REG = 1e-10  # regularization of the (1,1) and (2,2) blocks

    def __init__(self, P, q, A, b, zero: int, nonneg: int, s, z):
        self.q = np.asarray(q, float).copy()
        n = A.shape[1]
        self.n, self.zero, self.nonneg = n, zero, nonneg
        ineq = np.arange(zero, zero + nonneg)
        act = ineq[s[zero:zero + nonneg] < z[zero:zero + nonneg]]
        self.E = np.concatenate([np.arange(zero), act])
        self.inactive = np.setdiff1d(ineq, act, assume_unique=True)
        self.active = act
        Pf = sp.triu(P, format="csc")
        Pf = Pf + sp.triu(Pf, 1, format="csc").T
        self.Pfull = Pf
        self.A = sp.csr_matrix(A)
        AE = self.A[self.E]
        m = AE.shape[0]
        K = sp.bmat([[Pf + self.REG * sp.eye(n), AE.T], [AE, -self.REG * sp.eye(m)]],
                    format="csc")
        self.K0 = sp.bmat([[Pf, AE.T], [AE, None]], format="csr")
        self.lu = _factorize(K)

    @classmethod
    def build(cls, P, q, A, b, zero: int, nonneg: int, s, z) -> "ActiveSetQP | None":
        """The KKT system of the solution ``(s, z)``, or None when it cannot serve: a vertex
        (as many active rows as variables, which any change of ``b`` moves off, so the
        factorization would only be refused) or a singular KKT matrix."""
        lo, hi = zero, zero + nonneg
        if zero + int(np.count_nonzero(s[lo:hi] < z[lo:hi])) >= A.shape[1]:
            return None
        try:
            return cls(P, q, A, b, zero, nonneg, s, z)
        except (RuntimeError, ValueError):  # singular KKT matrix
            return None

    def solve(self, b: np.ndarray):
        """A Clarabel-like solution for the constraint vector ``b``, or None when the
        active set no longer describes the solution (the caller then solves in full)."""
        t0 = time.perf_counter()
        n, E = self.n, self.E
        rhs = np.concatenate([-self.q, b[E]])
        sol = self.lu.solve(rhs)
        for _ in range(2):  # refine against the unregularized KKT matrix
            sol = sol + self.lu.solve(rhs - self.K0 @ sol)
        if not np.all(np.isfinite(sol)):
            return None
        x, y = sol[:n], sol[n:]
        scale_b = 1.0 + np.max(np.abs(b), initial=0.0)
        r = self.A @ x
        slack = b - r
        if np.max(np.abs(slack[E]), initial=0.0) > self.TOL_EQ * scale_b:
            return None  # no point meets these rows: the active set must change
        if self.inactive.size and np.min(slack[self.inactive]) < -self.TOL * scale_b:
            return None  # an inactive inequality would be violated: the active set changed
        z = np.zeros(b.shape[0])
        z[E] = y
        z[self.active] = np.maximum(z[self.active], 0.0)
        s = np.zeros(b.shape[0])
        s[self.inactive] = slack[self.inactive]
        obj = 0.5 * float(x @ (self.Pfull @ x)) + float(self.q @ x)
        return SimpleNamespace(status="Solved", x=x, z=z, s=s, obj_val=obj,
                               solve_time=time.perf_counter() - t0, iterations=0)
