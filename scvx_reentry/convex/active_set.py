"""Re-solve a convex QP from the active set of an earlier solution (second-order corrections).

A second-order correction solves the same subproblem again with only the dynamics' constant
terms changed (the constraint vector ``b``). When the set of active inequalities does not
change, the new solution is that of the equality-constrained QP

    minimize 1/2 x'Px + q'x   subject to   A_E x = b_E
    (E = the equality rows and the inequality rows active at the earlier solution)

whose KKT matrix ``[[P, A_E'], [A_E, 0]]`` is the same for every correction: it is
factorized once and each correction costs a few triangular solves instead of an
interior-point solve (about 25 factorizations). When the active set does change (in the
seed study, usually by one or two bounds of the trust-region box), a working-set method
moves to the new one with a few more factorizations: while the point is infeasible it
adds many violated inequalities at once (those that share no variable); from the first
feasible point on it is the primal method of Nocedal & Wright (Numerical Optimization,
Algorithm 16.3): every inequality with a negative multiplier leaves, and the point steps
towards the new solution up to the first inequality in its way, which enters. This is
the second-order correction of SQP methods, which starts from the working set of the step
it corrects (ibid., section 18.3). A result is used only if it meets the KKT conditions
of the full QP (primal feasibility, multipliers of the active inequalities >= 0), so it is
the QP's solution, as Clarabel's would be; otherwise the caller solves the QP with
Clarabel.

Conventions are Clarabel's (``A x + s = b``, ``s`` in the zero cone for the first
``zero`` rows and in the nonnegative orthant for the next ``nonneg`` rows, duals ``z``).
"""

from __future__ import annotations

import re
import time
from types import SimpleNamespace

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = ["ActiveSetQP"]


def no_progress(counts: list[int], patience: int) -> bool:
    """True when the last ``patience`` of ``counts`` (KKT violations after each working-set
    change) came no lower than the earlier ones, of which there are more than ``patience``: the
    method of a degenerate QP then cycles or wanders (on an infeasible waverider at
    N = 200, 37 attempts ran to MAX_CHANGES, 7.5 s of its 26 s) and Clarabel is cheaper."""
    return (len(counts) > 2 * patience
            and min(counts[-patience:]) >= min(counts[:-patience]))


def _factorize(Ku, previous=None):
    """LDL' of the quasi-definite KKT matrix given by its upper triangle ``Ku`` (CSC).

    By QDLDL (a dependency of cvxpy): a new factorization orders the matrix (AMD) first,
    5.9 ms for the wing-body subproblem at N = 100; ``previous``, a factorization of a
    matrix with the same pattern, is refactorized numerically in its ordering instead
    (0.6 ms; benchmarks/bench_engine.py). Without QDLDL, SuperLU of the full matrix."""
    try:
        import qdldl
    except ImportError:  # pragma: no cover - cvxpy requires qdldl
        return spla.splu(sp.csc_matrix(Ku + sp.triu(Ku, 1).T), permc_spec="COLAMD")
    if previous is not None:
        previous.update(Ku, upper=True)
        return previous
    return qdldl.Solver(Ku, upper=True)


class _Structure:
    """The pattern of the full KKT matrix's upper triangle for the patterns of ``P`` and
    ``A`` (CSC), shared by every QP with the same patterns (every subproblem of one
    compiled problem, in practice).

    The COO entries, in order: the strictly upper entries of ``P``, the diagonal (n, with
    the regularization), ``A'`` above the diagonal, the (2,2) diagonal; ``order`` maps the
    CSC positions to them.
    """

    # a column in more than HUB_SHARE of the rows (and more than HUB_ROWS rows) is shared
    # by rows that are otherwise unrelated (the final time), not a coupling between them
    HUB_SHARE, HUB_ROWS = 0.1, 100

    def __init__(self, P, A):
        rows_A, n = A.shape
        self.key = (A.shape, P.indptr.copy(), P.indices.copy(), A.indptr.copy(),
                    A.indices.copy())
        P_row = P.indices
        P_col = np.repeat(np.arange(n), np.diff(P.indptr))
        self.P_off = np.flatnonzero(P_row < P_col)
        self.P_diag = np.flatnonzero(P_row == P_col)
        self.P_diag_index = P_row[self.P_diag]
        self.P_off_row, self.P_off_col = P_row[self.P_off], P_col[self.P_off]
        self.A_row = A.indices
        A_col = np.repeat(np.arange(n), np.diff(A.indptr))
        i_a = self.P_off.size + n
        self.a = slice(i_a, i_a + A.indices.size)
        self.d = slice(i_a + A.indices.size, None)
        dim = n + rows_A
        size = self.d.start + rows_A
        pos = sp.csc_matrix(
            (np.arange(size, dtype=float),
             (np.concatenate([self.P_off_row, np.arange(n), A_col, n + np.arange(rows_A)]),
              np.concatenate([self.P_off_col, np.arange(n), n + self.A_row,
                              n + np.arange(rows_A)]))), shape=(dim, dim))
        self.order = pos.data.astype(np.intp)  # CSC position -> COO entry
        # each row's columns (CSR pattern of A), with the columns that most rows share
        # (the final time: every interval's rows hold it) left out: rows that share no
        # other column can enter the working set together without making it inconsistent
        A_csr = sp.csc_matrix((np.ones(A.indices.size), A.indices, A.indptr),
                              shape=A.shape).tocsr()
        degree = np.diff(A.indptr)
        self.hub = degree > max(self.HUB_SHARE * rows_A, self.HUB_ROWS)
        self.row_ptr, self.row_cols = A_csr.indptr, A_csr.indices
        self.indices, self.indptr, self.shape = pos.indices, pos.indptr, pos.shape

    def matches(self, P, A) -> bool:
        """Whether ``P`` and ``A`` have this structure's patterns."""
        shape, pp, pi, ap, ai = self.key
        return (A.shape == shape and np.array_equal(P.indptr, pp)
                and np.array_equal(P.indices, pi) and np.array_equal(A.indptr, ap)
                and np.array_equal(A.indices, ai))


class ActiveSetQP:
    """A convex QP re-solved by a primal working-set method from one of its solutions.

    The working set starts as the active set of the earlier solution ``(s, z)``, its rows
    with a multiplier above the dual tolerance (:meth:`active_rows`). Each
    :meth:`solve` factorizes the KKT matrix of the working set (kept between calls while
    the set does not change) and changes the set, for at most ``MAX_CHANGES`` changes
    (none when more than ``max_moves`` inequalities would have to move): while no KKT
    point has been feasible, the inequalities the new point violates enter (of those on
    the same variables, the most violated: :meth:`_separable`); at a feasible one, every
    active inequality with a negative multiplier leaves, and from then on the point moves
    from the last feasible one towards each new KKT point only up to the first inequality
    it would violate, which enters (a primal step: every point stays feasible). The
    answer is returned only when it meets the KKT conditions of the full QP (equality
    rows to ``TOL_EQ``, inequalities to ``TOL``, multipliers >= ``-TOL_DUAL``), so it is
    the QP's solution; otherwise None and the caller solves with Clarabel.

    Every working set has the KKT matrix of ALL rows, ``[[P + reg I, A'], [A, D]]``, with
    the rows outside the set switched off (their entries of ``A`` zero, ``D_ii = -1``, so
    their multipliers are zero) and ``D_ii = -reg`` on the set. The pattern is then the
    same for every working set and every QP of the same structure, and each change of
    the set is a numerical refactorization in one fixed ordering.

    Parameters
    ----------
    P, q, A, b
        Clarabel data of the solved QP (``P`` upper triangular or full).
    zero, nonneg : int
        Row counts of the zero cone and of the nonnegative cone (no other cones).
    s, z : arrays
        Slacks and duals of the earlier solution.
    previous : ActiveSetQP, optional
        A solver of an earlier QP; its factorization is reused (refactorized in place,
        so ``previous`` must not solve again) when the patterns agree.
    """

    # An inactive inequality counts as violated below -TOL * (1 + |b_i|), its own
    # right-hand side: with 1e-8 * (1 + max|b|) (max|b| about 200 for the seed
    # subproblems) a hot-started subproblem returned points 1.3e-6 outside a linearized
    # path constraint with a zero buffer; the ratio test then predicted a decrease the
    # nonlinear problem never gave, and a wing-body solve crawled at radius_min to
    # MAX_ITERATIONS (docs/robustness.md; with 1e-7 the N = 200 cases ended STALLED)
    TOL = 1e-8  # of the inequalities, relative to 1 + |b_i|
    TOL_EQ = 1e-8  # of the equality rows, relative to 1 + max|b| (an active set that
    # over-determines the new point gives a least-squares answer: refused here)
    TOL_DUAL = 1e-8  # of the multipliers' sign, relative to 1 + max|y|
    REG = 1e-8  # regularization of the (1,1) and (2,2) blocks
    MAX_CHANGES = 30  # working-set changes per solve before giving up
    # give up at once when more inequalities than max(MAX_MOVES, MOVES_FRACTION * their
    # count) must enter or leave. A fixed 60 refused every hot start on the 400-node grid
    # of WB 1.5 (80-155 rows to move among 23962, each attempt then solved by Clarabel at
    # 0.3 s); 1 % keeps 60 up to the 100-node grids (5962 rows at most in the seed study)
    MAX_MOVES = 60
    MOVES_FRACTION = 0.01
    PATIENCE = 10  # give up when the last PATIENCE changes brought no fewer violations
    # (KKT violations: violated inequalities + negative multipliers) than before them
    refusal = ""  # why the last solve returned None (empty after a success)

    @staticmethod
    def refusal_kind(refusal: str) -> str:
        """A :attr:`refusal` without its numbers and its parenthesis, e.g. ``"not optimal
        after # changes"``: the class of reason, for counting attempts by it."""
        return re.sub(r"\d+", "#", re.sub(r" \(.*\)", "", refusal))

    def __init__(self, P, q, A, b, zero: int, nonneg: int, s, z,
                 previous: "ActiveSetQP | None" = None):
        self.q = np.asarray(q, float).copy()
        P, A = sp.csc_matrix(P), sp.csc_matrix(A)
        rows_A, n = A.shape
        self.n, self.zero, self.nonneg = n, zero, nonneg
        self.max_moves = max(self.MAX_MOVES, int(self.MOVES_FRACTION * nonneg))
        self.ineq = np.arange(zero, zero + nonneg)
        self.A = A
        st = previous._st if previous is not None else None
        if st is None or not st.matches(P, A):
            st = _Structure(P, A)
        self._st = st
        # the upper triangle's entries in the COO order of the pattern (see _Structure)
        self._Pdiag = np.zeros(n)
        self._Pdiag[st.P_diag_index] = P.data[st.P_diag]
        self._Poff = P.data[st.P_off]
        self._Pdiag_reg = self._Pdiag + self.REG
        self._A_data = A.data
        self._vals = np.concatenate([self._Poff, self._Pdiag_reg, A.data,
                                     np.full(rows_A, -self.REG)])
        self.Ku = sp.csc_matrix((np.empty(st.order.size), st.indices, st.indptr),
                                shape=st.shape)
        # its transpose, a CSR view of the same arrays (the data are swapped in below:
        # building the view anew cost 0.1 ms a change)
        self._KuT = self.Ku.T
        # same pattern: the earlier factorization's ordering serves (None: a new one)
        self.lu = previous.lu if previous is not None and previous._st is st else None
        self._set_working(self.ineq[self.active_rows(s, z, zero, nonneg)])

    @classmethod
    def active_rows(cls, s, z, zero: int, nonneg: int) -> np.ndarray:
        """Mask of the inequalities that start in the working set: active at the solution
        ``(s, z)`` (slack below multiplier) with a multiplier above the dual tolerance.
        A degenerate row (slack and multiplier both near zero) starts outside: if the new
        point violates it, it enters with others in one change (:meth:`_separable`),
        whereas a row held in the set that must leave costs a change of its own. On the
        wing-body at 1 MW/m^2 at N = 400 the rows held by ``s < z`` alone left 9-41
        multipliers negative after 20-30 changes: the working set solved none of the 13
        QPs it was given on that grid, and Clarabel was called 14 times (10.5 s of QP
        time); with the tolerance it solved 12 of 13, 2 Clarabel calls (1.4 s)."""
        zi = z[zero:zero + nonneg]
        return (s[zero:zero + nonneg] < zi) & (
            zi > cls.TOL_DUAL * (1.0 + np.max(np.abs(z), initial=0.0)))

    def _quadratic(self, x: np.ndarray) -> float:
        """``x' P x`` from the upper triangle."""
        st = self._st
        return (2.0 * float(self._Poff @ (x[st.P_off_row] * x[st.P_off_col]))
                + float(self._Pdiag @ (x * x)))

    def _set_working(self, active: np.ndarray) -> None:
        """Refactorize the KKT matrix for the equality rows and the inequalities
        ``active`` (see the class docstring: the other rows switched off)."""
        n = self.n
        self.active = np.sort(active)
        self.E = np.concatenate([np.arange(self.zero), self.active])
        on = np.zeros(self.A.shape[0], bool)
        on[self.E] = True
        self._on = on
        self.inactive = self.ineq[~on[self.ineq]]
        st = self._st
        vals = self._vals.copy()
        vals[st.a] = np.where(on[st.A_row], self._A_data, 0.0)
        d22 = np.where(on, -self.REG, -1.0)
        vals[st.d] = d22
        self.Ku.data = vals[st.order]
        self._KuT.data = self.Ku.data
        # K - diag(reg): the unregularized matrix the solutions are refined against
        self._diag = np.concatenate([self._Pdiag_reg, d22])
        self.reg = np.concatenate([np.full(n, self.REG), np.where(on, -self.REG, 0.0)])
        try:
            self.lu = _factorize(self.Ku, self.lu)
        except Exception:
            self.lu = None  # a failed refactorization is not reused
            raise

    @classmethod
    def build(cls, P, q, A, b, zero: int, nonneg: int, s, z,
              previous: "ActiveSetQP | None" = None) -> "ActiveSetQP | None":
        """The working-set solver started at the solution ``(s, z)``, or None when it cannot
        serve: a vertex (as many active rows as variables, which any change of ``b`` moves
        off) or a singular KKT matrix."""
        if zero + int(np.count_nonzero(cls.active_rows(s, z, zero, nonneg))) >= A.shape[1]:
            return None
        try:
            return cls(P, q, A, b, zero, nonneg, s, z, previous)
        except (RuntimeError, ValueError):  # singular KKT matrix
            return None

    def _kkt_point(self, b: np.ndarray):
        """Solution ``(x, y)`` of the working set's KKT system for ``b`` (``y`` on the rows
        ``E``)."""
        rhs = np.concatenate([-self.q, np.where(self._on, b, 0.0)])
        sol = self.lu.solve(rhs)
        Ku, KuT = self.Ku, self._KuT
        for _ in range(2):  # refine against the unregularized KKT matrix K - diag(reg)
            Ks = Ku @ sol + KuT @ sol - self._diag * sol
            sol = sol + self.lu.solve(rhs - (Ks - self.reg * sol))
        return sol[:self.n], sol[self.n:][self.E]

    def _separable(self, violated: np.ndarray, slack: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The violated inequalities that enter the working set at this change: most
        violated first, each one only if it shares no column (the final time aside) with
        one taken before. Rows on the same variables (two bounds of one variable,
        neighbouring interior points of a path constraint) entering together fix those
        variables twice, often inconsistently; the ones left out enter at a later change
        if the new point still violates them."""
        st = self._st
        order = violated[np.argsort(slack[violated] / (1.0 + np.abs(b[violated])))]
        touched = np.zeros(self.n, bool)
        taken = []
        ptr, cols_all, hub = st.row_ptr, st.row_cols, st.hub
        for r in order:
            cols = cols_all[ptr[r]:ptr[r + 1]]
            cols = cols[~hub[cols]]
            if touched[cols].any():
                continue
            touched[cols] = True
            taken.append(r)
        return np.array(taken, dtype=violated.dtype)

    def solve(self, b: np.ndarray):
        """A Clarabel-like solution for the constraint vector ``b``, or None when no
        working set within ``MAX_CHANGES`` changes meets the KKT conditions (the caller
        then solves in full)."""
        t0 = time.perf_counter()
        scale_b = 1.0 + np.max(np.abs(b), initial=0.0)
        bad_counts = []
        x_feasible = None  # the last feasible point, once a KKT point was feasible
        for change in range(self.MAX_CHANGES + 1):
            x, y = self._kkt_point(b)
            if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
                self.refusal = "non-finite KKT solution"
                return None
            slack = b - self.A @ x
            if np.max(np.abs(slack[self.E]), initial=0.0) > self.TOL_EQ * scale_b:
                self.refusal = f"equality rows not met after {change} changes"
                return None  # no point meets these rows: over-determined working set
            violated = self.inactive[slack[self.inactive]
                                     < -self.TOL * (1.0 + np.abs(b[self.inactive]))]
            ya = y[self.zero:]  # multipliers of the active inequalities
            tol_d = self.TOL_DUAL * (1.0 + np.max(np.abs(y), initial=0.0))
            negative = ya < -tol_d
            if not violated.size and not negative.any():
                break  # KKT point of the full QP
            n_bad = violated.size + int(np.count_nonzero(negative))
            bad_counts.append(n_bad)
            if (change == self.MAX_CHANGES or n_bad > self.max_moves
                    or no_progress(bad_counts, self.PATIENCE)):
                self.refusal = (f"not optimal after {change} changes ({violated.size} "
                                f"violated inequalities, {n_bad - violated.size} negative "
                                "multipliers)")
                return None
            active = self.active
            if violated.size and x_feasible is not None:
                # a primal step from the feasible point towards x, up to the first
                # inequality it would cross, which enters
                s0 = np.maximum((b - self.A @ x_feasible)[violated], 0.0)
                alpha = s0 / (s0 - slack[violated])
                first = int(np.argmin(alpha))
                x_feasible = x_feasible + alpha[first] * (x - x_feasible)
                active = np.concatenate([active, violated[first:first + 1]])
            elif violated.size:
                active = np.concatenate([active, self._separable(violated, slack, b)])
            else:
                # a feasible point: every inequality with a negative multiplier leaves
                # at once. Dropping them one per change (a refactorization each) ran
                # out of changes where a heat-limited arc moved by a few intervals
                # (20-29 interior path-constraint rows on the wing-body at 1 MW/m^2 at
                # N = 400, each such QP then solved by Clarabel at 0.3 s); dropping
                # them all and jumping to the new KKT point instead left it outside
                # thousands of rows. The primal steps that follow keep it feasible
                x_feasible = x
                active = np.delete(active, np.flatnonzero(negative))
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
        obj = 0.5 * self._quadratic(x) + float(self.q @ x)
        return SimpleNamespace(status="Solved", x=x, z=z, s=s, obj_val=obj,
                               solve_time=time.perf_counter() - t0, iterations=change)
