"""The QP without CVXPY's auxiliary variables of its sum-of-squares terms.

CVXPY writes ``1/2 ||H w - r||^2`` (the quasi-Newton model of every interval; the proximal
term) as ``1/2 t't`` with a new variable ``t`` and the equality rows ``t = H w - r``: at
N = 100 that is ``K d = 1089`` variables and as many equality rows more than the QP needs.
Each such column ``t_j`` has a diagonal entry ``p_j`` of ``P`` and nothing else in ``P``,
and one entry ``a_j`` of ``A``, in a zero-cone row ``i`` (``a_j t_j + A_i,w w = b_i``)
that holds no other such column. Substituting ``t_j = (b_i - A_i,w w) / a_j`` gives the
same QP in ``w`` alone,

    P_w += sum_j (p_j / a_j^2) A_i,w' A_i,w,
    q_w -= sum_j (p_j b_i / a_j^2 + q_j / a_j) A_i,w',

without the column and the row, whose values follow from the reduced solution:
``t_j`` as above and the row's multiplier ``z_i = -(p_j t_j + q_j) / a_j`` (the
stationarity of ``t_j``: ``p_j t_j + q_j + a_j z_i = 0``, Clarabel's convention
``P x + q + A'z = 0``). Clarabel then factorizes a KKT matrix 18 % smaller (12318 ->
10140 at N = 100). The working-set method of :mod:`.active_set` keeps the full QP: in the
reduced one ``P`` holds the quasi-Newton blocks ``B_k = C_k C_k'`` themselves, and its
regularized LDL' gave inaccurate KKT points from N = 200 on (docs/algorithm.md, section 6).

The patterns of ``P`` and ``A`` are those of one compiled problem, the same for every
value of its Parameters, so :meth:`QuadraticElimination.find` runs once per pattern and
:meth:`~QuadraticElimination.reduce` only gathers and scatters values.
"""

from __future__ import annotations

import copy
from types import SimpleNamespace

import numpy as np
import scipy.sparse as sp

__all__ = ["QuadraticElimination"]


class QuadraticElimination:
    """Elimination of the auxiliary columns of one QP pattern (see the module docstring).

    Built by :meth:`find` from a problem's data (CVXPY's ``get_problem_data`` for
    Clarabel: ``P`` CSC, upper triangular or full, ``c``, ``A`` CSC, ``b``, ``dims``);
    positions refer to the ``data`` arrays of ``P`` and ``A`` in that pattern.

    Attributes
    ----------
    columns, rows : (k,) int arrays
        The eliminated columns ``t_j`` and their rows ``i``.
    keep_cols, keep_rows : int arrays
        The columns and rows left, in order; ``col_pos`` and ``row_pos`` map an index of
        the full problem to its index in the reduced one (-1: eliminated).
    """

    def __init__(self, P, A, zero: int, columns: np.ndarray, rows: np.ndarray):
        n_rows, n_cols = A.shape
        self.shape = A.shape
        self.columns, self.rows = columns, rows
        self.keep_cols = np.setdiff1d(np.arange(n_cols), columns)
        self.keep_rows = np.setdiff1d(np.arange(n_rows), rows)
        self.col_pos = np.full(n_cols, -1)
        self.col_pos[self.keep_cols] = np.arange(self.keep_cols.size)
        self.row_pos = np.full(n_rows, -1)
        self.row_pos[self.keep_rows] = np.arange(self.keep_rows.size)
        self.zero = zero - columns.size
        self._pattern = [np.array(v) for v in (P.indptr, P.indices, A.indptr, A.indices)]
        n_keep = self.keep_cols.size
        self._p_at = _diagonal_positions(P, columns)  # P.data positions of p_j
        self._a_at = A.indptr[columns]  # A.data positions of a_j (their only entry)
        # the reduced A: the kept entries of A, which stay in CSC order
        a_col = np.repeat(np.arange(n_cols), np.diff(A.indptr))
        a_row = A.indices
        kept = (self.col_pos[a_col] >= 0) & (self.row_pos[a_row] >= 0)
        self._A_keep = np.flatnonzero(kept)
        A_indptr = np.concatenate(
            [[0], np.cumsum(np.bincount(self.col_pos[a_col[kept]], minlength=n_keep))])
        # the eliminated rows' coefficients A_i,w on kept columns
        which = np.full(n_rows, -1)
        which[rows] = np.arange(rows.size)
        on_row = (which[a_row] >= 0) & (self.col_pos[a_col] >= 0)
        self._w_at = np.flatnonzero(on_row)  # positions in A.data
        self._w_elim = which[a_row[on_row]]  # which eliminated row, 0..k-1
        self._w_col = self.col_pos[a_col[on_row]]  # reduced column
        # the reduced P's upper triangle: P's kept upper entries plus, for every
        # eliminated row, the products A_i,u A_i,v. Rows on the same columns (the d rows
        # of one interval's block C_k') are summed first, batched: W' diag(p/a^2) W for
        # each group, so only one upper triangle per group is scattered
        p_col = np.repeat(np.arange(n_cols), np.diff(P.indptr))
        p_row = P.indices
        up = np.flatnonzero((p_row <= p_col) & (self.col_pos[p_row] >= 0)
                            & (self.col_pos[p_col] >= 0))
        self._P_keep_at = up
        by_row = np.lexsort((self._w_col, self._w_elim))  # entries row by row, by column
        bounds = np.searchsorted(self._w_elim[by_row], np.arange(rows.size + 1))
        groups: dict[tuple, list[int]] = {}
        for e in range(rows.size):  # once per pattern
            cols = tuple(self._w_col[by_row[bounds[e]:bounds[e + 1]]].tolist())
            groups.setdefault(cols, []).append(e)
        buckets: dict[tuple, list] = {}  # (rows per group, columns per row) -> groups
        for cols, members in groups.items():
            buckets.setdefault((len(members), len(cols)), []).append((cols, members))
        self._buckets = []  # (entry positions (G, R, L), rows (G, R), upper (iu, ju))
        r_parts = [self.col_pos[p_row[up]]]
        c_parts = [self.col_pos[p_col[up]]]
        for (R, L), items in buckets.items():
            members = np.array([m for _, m in items])  # (G, R)
            cols = np.array([c for c, _ in items])  # (G, L), ascending
            at = np.stack([[self._w_at[by_row[bounds[e]:bounds[e + 1]]] for e in m]
                           for m in members.tolist()])  # (G, R, L) positions in A.data
            iu, ju = np.triu_indices(L)
            self._buckets.append((at, members, iu, ju))
            r_parts.append(cols[:, iu].ravel())
            c_parts.append(cols[:, ju].ravel())
        r_all, c_all = np.concatenate(r_parts), np.concatenate(c_parts)
        keys, self._P_target = np.unique(c_all * n_keep + r_all, return_inverse=True)
        P_indptr = np.concatenate([[0], np.cumsum(np.bincount(keys // n_keep,
                                                               minlength=n_keep))])
        # matrices of the reduced patterns, copied with new values by reduce()
        self._P_template = sp.csc_matrix(
            (np.zeros(keys.size), keys % n_keep, P_indptr), shape=(n_keep, n_keep))
        self._A_template = sp.csc_matrix(
            (np.zeros(self._A_keep.size), self.row_pos[a_row[kept]], A_indptr),
            shape=(self.keep_rows.size, n_keep))

    @classmethod
    def find(cls, data) -> "QuadraticElimination | None":
        """The elimination of ``data``'s auxiliary columns, or None if it has none (or
        cones other than zero and nonnegative ones, or matrices not in canonical CSC)."""
        dims = data["dims"]
        if dims.soc or dims.psd or dims.exp or getattr(dims, "p3d", None):
            return None
        P, A = data.get("P"), data["A"]
        if P is None or not all(sp.issparse(M) and M.format == "csc"
                                and M.has_canonical_format for M in (P, A)):
            return None
        n_rows, n_cols = A.shape
        p_col = np.repeat(np.arange(n_cols), np.diff(P.indptr))
        on_diag = P.indices == p_col
        diag = np.zeros(n_cols)
        diag[p_col[on_diag]] = P.data[on_diag]
        off = np.bincount(p_col[~on_diag], minlength=n_cols) \
            + np.bincount(P.indices[~on_diag], minlength=n_cols)
        in_A = np.diff(A.indptr)
        row = np.full(n_cols, -1)
        row[in_A == 1] = A.indices[A.indptr[:-1][in_A == 1]]
        cand = np.flatnonzero((diag > 0) & (off == 0) & (row >= 0) & (row < dims.zero))
        rows = row[cand]
        # a row that holds two of them defines neither: keep the rows with exactly one
        single = np.bincount(rows, minlength=n_rows)[rows] == 1
        cand, rows = cand[single], rows[single]
        return cls(P, A, dims.zero, cand, rows) if cand.size else None

    def matches(self, data) -> bool:
        """Whether ``data`` has the patterns of ``P`` and ``A`` this elimination was found
        on (its positions mean nothing in others)."""
        P, A = data.get("P"), data["A"]
        return (P is not None and A.shape == self.shape and P.shape[1] == self.shape[1]
                and all(np.array_equal(a, b) for a, b in zip(
                    (P.indptr, P.indices, A.indptr, A.indices), self._pattern)))

    def _values(self, data):
        P, A = data["P"], data["A"]
        Pd, Ad = np.asarray(P.data, float), np.asarray(A.data, float)
        q, b = np.asarray(data["c"], float), np.asarray(data["b"], float)
        return Pd, Ad, q, b, Pd[self._p_at], Ad[self._a_at]

    def reduce(self, data) -> dict:
        """The reduced problem of ``data``: the same keys, ``P`` upper triangular, ``dims``
        with fewer zero rows."""
        Pd, Ad, q, b, p, a = self._values(data)
        w = Ad[self._w_at]
        coef = p / a ** 2  # of A_i,w' A_i,w
        lin = p * b[self.rows] / a ** 2 + q[self.columns] / a  # of -A_i,w'
        q_red = q[self.keep_cols] - np.bincount(self._w_col, weights=w * lin[self._w_elim],
                                                minlength=self.keep_cols.size)
        parts = [Pd[self._P_keep_at]]
        for at, members, iu, ju in self._buckets:
            W = Ad[at]  # (G, R, L)
            M = np.swapaxes(W * coef[members][:, :, None], 1, 2) @ W  # W' diag(coef) W
            parts.append(M[:, iu, ju].ravel())
        P_data = np.bincount(self._P_target, weights=np.concatenate(parts),
                             minlength=self._P_template.nnz)
        dims = copy.copy(data["dims"])
        dims.zero = self.zero
        return {"P": _with_data(self._P_template, P_data), "c": q_red,
                "A": _with_data(self._A_template, Ad[self._A_keep]),
                "b": b[self.keep_rows], "dims": dims}

    def expand(self, raw, data):
        """A solution ``raw`` of the reduced problem of ``data`` as one of ``data``'s: ``x``
        with the eliminated ``t_j``, ``z`` with their rows' multipliers, ``s`` zero there,
        the objective with the constant the reduction dropped."""
        Pd, Ad, q, b, p, a = self._values(data)
        x = z = s = t = None
        if raw.x is not None:
            xr = np.asarray(raw.x, float)
            Aw_x = np.bincount(self._w_elim, weights=Ad[self._w_at] * xr[self._w_col],
                               minlength=self.rows.size)
            t = (b[self.rows] - Aw_x) / a
            x = np.empty(self.shape[1])
            x[self.keep_cols], x[self.columns] = xr, t
        if raw.z is not None:
            z = np.zeros(self.shape[0])
            z[self.keep_rows] = np.asarray(raw.z, float)
            if t is not None:
                z[self.rows] = -(p * t + q[self.columns]) / a
        if getattr(raw, "s", None) is not None:
            s = np.zeros(self.shape[0])
            s[self.keep_rows] = np.asarray(raw.s, float)
        obj = getattr(raw, "obj_val", None)
        if obj is not None:
            bi = b[self.rows]
            obj = obj + float(np.sum(0.5 * p * bi ** 2 / a ** 2 + q[self.columns] * bi / a))
        return SimpleNamespace(status=raw.status, x=x, z=z, s=s, obj_val=obj,
                               solve_time=getattr(raw, "solve_time", 0.0),
                               iterations=getattr(raw, "iterations", 0))


def _with_data(template, data: np.ndarray):
    """A matrix of ``template``'s pattern (shared, not copied) with the values ``data``."""
    out = copy.copy(template)
    out.data = data
    return out


def _diagonal_positions(P, columns) -> np.ndarray:
    """Positions in ``P.data`` of the diagonal entries of ``columns`` (each has one)."""
    p_col = np.repeat(np.arange(P.shape[1]), np.diff(P.indptr))
    diag = np.flatnonzero(P.indices == p_col)
    where = np.full(P.shape[1], -1)
    where[p_col[diag]] = diag
    return where[columns]
