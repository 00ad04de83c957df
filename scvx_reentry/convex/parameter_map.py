"""CVXPY's compiled map from Parameter values to Clarabel's problem data, applied directly.

A DPP problem compiles once into sparse tensors: the problem data ``(P, q, A, b)`` that
Clarabel receives are linear in the vector ``p`` of all Parameter entries (with a constant
1 appended). ``Problem.get_problem_data`` applies them on every call, but also walks the
reduction chain, copies the lowered sparse Parameters and, for ``q``, multiplies a sparse
tensor by ``p`` converted to a sparse column: 2.8 ms per call at N = 100, where the products
themselves take 0.2 ms (``benchmarks/bench_engine.py``; a quarter of a wing-body iteration
outside the QP solvers).

:class:`ParameterMap` takes those tensors from CVXPY's compiled problem and applies them
itself: the same products in the same order, so the data agree to the bit. It reads
CVXPY internals (the ``ParamConeProg`` of the Clarabel chain, the reduced Parameters of
``CvxAttr2Constr``), so :meth:`ParameterMap.check` compares its data with CVXPY's on the
first solves of each compiled problem, and any difference (or a CVXPY whose internals
moved) sends every later solve back through ``get_problem_data``.
"""

from __future__ import annotations

import copy

import numpy as np
import scipy.sparse as sp
from cvxpy import settings as s
from cvxpy.lin_ops import lin_op as lo
from cvxpy.reductions.cvx_attr2constr import CvxAttr2Constr

__all__ = ["ParameterMap"]


class ParameterMap:
    """The problem data of one compiled CVXPY problem as a function of its Parameters.

    Build it with :meth:`build` from a ``get_problem_data(cp.CLARABEL)`` result; then
    :meth:`apply` returns ``(data, chain, inverse_data)`` as that call would for the
    Parameters' current values, once :meth:`check` has agreed with CVXPY ``CHECKS`` times.
    """

    #: solves whose data are compared with CVXPY's before the map is trusted
    CHECKS = 2

    def __init__(self, entries, const_col, size, n, Tq, TA, A_index, TP, P_index, data,
                 chain, inv):
        self.entries = entries  # (parameter, column in p, size) per Parameter
        self.const_col, self.size, self.n = const_col, size, n
        self.Tq, self.TA, self.TP = Tq, TA, TP
        self.A_index, self.P_index = A_index, P_index
        self.template, self.chain, self.inv = data, chain, inv
        self.checks = 0

    @classmethod
    def build(cls, problem, data: dict, chain, inv: list) -> ParameterMap | None:
        """The map of ``problem`` from the result ``(data, chain, inv)`` of its
        ``get_problem_data(cp.CLARABEL)``, or None when the compiled problem is not of the
        form this class reads (parametric variable bounds, other CVXPY internals)."""
        try:
            prog = data[s.PARAM_PROB]
            if prog.lb_tensor is not None or prog.ub_tensor is not None:
                return None
            reduced = {}
            for red in chain.reductions:
                if isinstance(red, CvxAttr2Constr):
                    reduced.update(red._parameters)
            entries = []
            for p in problem.parameters():
                pid = reduced[p].id if p in reduced else p.id
                entries.append((p, prog.param_id_to_col[pid], prog.param_id_to_size[pid]))
            prog.reduced_A.cache(False)
            A_index = prog.reduced_A.problem_data_index
            TP = P_index = None
            if prog.P is not None:  # a QP (an LP has no P in its data)
                prog.reduced_P.cache(False)
                P_index = prog.reduced_P.problem_data_index
                if P_index is None:
                    return None
                TP = sp.csr_array(prog.reduced_P.reduced_mat)
            if A_index is None or (s.P in data) != (TP is not None):
                return None
            return cls(entries, prog.param_id_to_col[lo.CONSTANT_ID],
                       prog.total_param_size + 1, prog.x.size, sp.csr_array(prog.q),
                       sp.csr_array(prog.reduced_A.reduced_mat), A_index, TP, P_index,
                       data, chain, inv)
        except (AttributeError, KeyError, TypeError, ValueError):
            return None

    @property
    def verified(self) -> bool:
        """Whether :meth:`check` has agreed with CVXPY often enough to trust the map."""
        return self.checks >= self.CHECKS

    def parameter_vector(self) -> np.ndarray | None:
        """``p``: every Parameter's entries (the lowered ones of sparse Parameters, which
        store only those) in CVXPY's column order, then 1; None if one has no value."""
        pv = np.zeros(self.size)
        pv[self.const_col] = 1.0
        for p, col, size in self.entries:
            v = p._value
            if v is None:
                return None
            pv[col:col + size] = np.asarray(v, float).ravel(order="F")
        return pv

    def apply(self) -> tuple[dict, object, list] | None:
        """``(data, chain, inverse_data)`` for the current Parameter values, as
        ``get_problem_data(cp.CLARABEL)`` gives them; None if a Parameter has no value."""
        pv = self.parameter_vector()
        if pv is None:
            return None
        n = self.n
        qd = self.Tq @ pv  # q, then the objective's constant
        a = self.TA @ pv  # A's entries column by column, then b's
        indices, indptr, (m, _) = self.A_index
        nnz = indptr[n]
        b = np.zeros(m)
        b[indices[nnz:]] = a[nnz:]
        data = dict(self.template)
        if self.TP is not None:
            Pi, Pp, Pshape = self.P_index
            data[s.P] = sp.csc_array((self.TP @ pv, Pi, Pp), shape=Pshape)
        data[s.C] = qd[:n]
        # CVXPY writes A x + s = b with s in the cones; Clarabel's data carry -A
        data[s.A] = sp.csc_array((-a[:nnz], indices[:nnz], indptr[:n + 1]), shape=(m, n))
        data[s.B] = b
        inv = list(self.inv)
        inv[-1] = _with_offset(inv[-1], qd[n])
        return data, self.chain, inv

    def check(self, data: dict, inv: list) -> bool:
        """Whether :meth:`apply` gives ``data`` and the objective offset of ``inv`` (a
        ``get_problem_data`` result for the current values) to the bit; counts an
        agreement towards :attr:`verified`."""
        try:
            mine = self.apply()
        except (AttributeError, IndexError, KeyError, TypeError, ValueError):
            return False
        if mine is None:
            return False
        ours, _, our_inv = mine
        same = all(_equal(ours[k], data[k]) for k in (s.P, s.C, s.A, s.B) if k in data)
        same = same and ours.keys() == data.keys() and \
            np.array_equal(our_inv[-1][s.OFFSET], inv[-1][s.OFFSET])
        self.checks += same
        return same


def _with_offset(solver_inverse, offset):
    """A copy of the solver's inverse data (CVXPY's ``SolverInverseData`` around a dict,
    or the dict) with the objective's constant ``offset``."""
    if isinstance(solver_inverse, dict):
        return {**solver_inverse, s.OFFSET: offset}
    out = copy.copy(solver_inverse)
    out.inverse_data = {**solver_inverse.inverse_data, s.OFFSET: offset}
    return out


def _equal(a, b) -> bool:
    """Whether two arrays, or two CSC matrices in their stored form, are identical."""
    if sp.issparse(a) or sp.issparse(b):
        if not (sp.issparse(a) and sp.issparse(b)) or a.shape != b.shape:
            return False
        a, b = sp.csc_array(a), sp.csc_array(b)
        return (np.array_equal(a.indptr, b.indptr) and np.array_equal(a.indices, b.indices)
                and np.array_equal(a.data, b.data))
    return np.shape(a) == np.shape(b) and np.array_equal(a, b)
