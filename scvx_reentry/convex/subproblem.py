"""The convex subproblem: ONE parametrized CVXPY problem per model structure and grid.

In scaled variables (hats dropped) with ``z_k = [x_k, u_k]`` and ``w_k = [x_k, u_k, u_{k+1}, t_f]``:

    minimize    c_z . Z + c_tf t_f  +  sum_i w_virtual,i sum_k |nu_k,i|  +  w_buffer sum s
                + 1/2 sum_k ||C_k' (w_k - w_ref,k)||^2                 (quasi-Newton)
                + w_proximal (||Z - Zref||^2 + (t_f - tfref)^2)       (optional)
    subject to  x_{k+1} = M_k w_k + c_k + nu_k                  k = 0..N-2  (dynamics)
                max(lo, ref - r) <= z_k <= min(hi, ref + r)      (bounds and box trust
                                                                  region, one row pair)
                x_0, x_{N-1} fixed or in intervals; t_f fixed or in bounds
                a . z_k within [lo, hi]                          (linear path constraints)
                g_j + G_j (z_k - zref_k) <= s_kj, s >= 0         (linearized nonconvex)

The trust radius is ``r`` for controls and t_f and ``state_radius_factor * r`` for states;
with ``trust_region_norm="2"`` it is a per-node 2-norm ball instead of the box.
The per-interval blocks (``M_k``, ``C_k'``, interior constraint rows) are sparse
block-diagonal Parameters (:class:`BlockParameter`).
Every family is one vectorized expression; every number is a ``cvxpy.Parameter``, so the
problem is compiled once (DPP, asserted) and each SCvx iteration only assigns values.
Compiled problems are cached by structure: another heat limit, vehicle or entry angle of
the same structure reuses the compiled problem.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from enum import Enum
from types import SimpleNamespace

import cvxpy as cp
import numpy as np
from cvxpy.reductions.solvers.conic_solvers.conic_solver import ConicSolver

from ..model.spec import ProblemSpec
from ..transcription.linearize import constraint_sides
from .active_set import ActiveSetQP
from .elimination import QuadraticElimination
from .parameter_map import ParameterMap
from .penalties import penalty_expression

__all__ = ["Subproblem", "SubproblemResult", "SubproblemStatus", "get_subproblem",
           "clear_cache"]


class SubproblemStatus(Enum):
    SOLVED = "solved"
    INACCURATE = "solved_inaccurate"  # Clarabel AlmostSolved: usable
    FAILED = "failed"


@dataclass
class SubproblemResult:
    """Solution of one convex subproblem, scaled units.

    ``X (N, n)``, ``U (N, m)``, ``tf`` scalar, ``nu (N-1, n)`` virtual controls,
    ``s (N, q)`` buffers (q = number of linearized constraint sides).
    """

    status: SubproblemStatus
    message: str
    X: np.ndarray | None = None
    U: np.ndarray | None = None
    tf: float | None = None
    nu: np.ndarray | None = None
    s: np.ndarray | None = None
    s_int: np.ndarray | None = None  # interior buffers (N-1, q P)
    lam: np.ndarray | None = None  # multipliers of the dynamics (N-1, n), scaled
    solve_time: float = 0.0  # time in the QP solvers (s): the Clarabel call (setup and
    # solve) and the working-set attempt (KKT factorizations and solves)
    wall_time: float = 0.0  # whole cvxpy solve call (s)
    iterations: int = 0
    method: str = "clarabel"  # or "active-set" (solved by the working-set method: a
    # second-order correction or a hot-started subproblem)
    active_set_time: float = 0.0  # part of solve_time in the working-set attempt (s)


class _SparseParameter(cp.Parameter):
    """A sparse Parameter whose ``value`` is its scipy sparse array (``value_sparse``).

    CVXPY reads ``value`` of every Parameter before each solve only to test it for None;
    the dense ``(K a, K b)`` matrix it would build meant allocating and filling several MB
    (9.5 MB for the curvature blocks at N = 100) after every assignment.
    """

    @property
    def value(self):
        return None if self._value is None else self.value_sparse

    @value.setter
    def value(self, val) -> None:
        cp.Parameter.value.fset(self, val)


def _assign_dense(p: cp.Parameter, v) -> None:
    """``p.value = v`` for a dense Parameter, with its shape (and, for a nonnegative one,
    its sign) checked here instead of by CVXPY's generic attribute check (0.1 ms a call,
    40 calls an iteration)."""
    arr = np.array(v, dtype=float)  # a copy: the caller may reuse its array
    if arr.shape != p.shape:
        raise ValueError(f"parameter {p.name()!r} has shape {p.shape}, got {arr.shape}")
    if p.attributes["nonneg"] and not np.all(arr >= 0.0):
        raise ValueError(f"parameter {p.name()!r} must be nonnegative")
    p.save_value(arr)


class _Entries:
    """What ``Leaf.save_value(val, sparse_path=True)`` reads of a sparse value: the
    entries ``val.data`` in the canonical order of the Parameter's sparsity pattern."""

    __slots__ = ("data",)

    def __init__(self, data: np.ndarray):
        self.data = data


class BlockParameter:
    """A sparse ``cp.Parameter`` with K blocks ``A_k (a, b)`` on its block diagonal.

    ``apply(V)`` is the ``(K, a)`` expression of the rows ``A_k V[k]`` of a ``(K, b)``
    expression. The compile time grows with the parameter entries that multiply
    variables and with every operation applied to them: one dense ``(K, a b)`` Parameter
    expanded through ``multiply`` and selection-matrix products made the first (DPP)
    compile take 6.5 s at N = 100 (23 s at N = 200); one block-diagonal sparse Parameter
    times the stacked rows takes 0.2 s (0.5 s).
    """

    def __init__(self, name: str, K: int, a: int, b: int):
        self.K, self.a, self.b = K, a, b
        ii, jj = np.nonzero(np.ones((a, b), bool))  # row-major: canonical COO order
        k = np.repeat(np.arange(K), a * b)
        self.rows = k * a + np.tile(ii, K)
        self.cols = k * b + np.tile(jj, K)
        self.shape = (K * a, K * b)
        self.param = _SparseParameter(self.shape, name=name, sparsity=(self.rows, self.cols))

    def apply(self, V) -> cp.Expression:
        """``(K, a)`` expression of the rows ``A_k V[k]`` of a ``(K, b)`` expression."""
        return cp.reshape(self.param @ cp.vec(V, order="C"), (self.K, self.a), order="C")

    def assign(self, blocks: np.ndarray) -> None:
        """Set the value from dense blocks ``(K, a, b)``."""
        data = np.array(blocks, dtype=float).ravel()  # a copy: the caller may reuse it
        if data.size != self.rows.size:
            raise ValueError(f"parameter {self.param.name()!r} takes {self.K} blocks of "
                             f"shape ({self.a}, {self.b}), got {np.shape(blocks)}")
        # the entries are in the canonical order of the sparsity pattern by construction,
        # so CVXPY's check of the pattern (sort, compare, project: 1.2 ms a call at
        # N = 100, 7 % of the time outside Clarabel) is skipped, and so is the sparse
        # array whose entries save_value(..., sparse_path=True) would keep (0.14 ms)
        self.param.save_value(_Entries(data), True)


# Clarabel settings of every subproblem solve (Options.clarabel overrides them). Iterative
# refinement of the KKT solves doubled Clarabel's time on the seed problem (N = 100: 125-139
# ms -> 56-65 ms per solve, same IPM iterations, same SCvx results to 1e-4 relative) and
# Clarabel's own residual checks still decide convergence.
CLARABEL_DEFAULTS = {"iterative_refinement_enable": False}


class Subproblem:
    """Parametrized convex subproblem of a problem structure on an N-node grid.

    Parameters
    ----------
    spec : ProblemSpec
        Only its structure (which bounds are finite, which conditions exist) is used here.
    N : int
        Number of nodes.
    trust_region_norm : {"inf", "2"}
        Box trust region on every scaled variable (merged with the bounds into one pair
        of rows per variable), or a per-node 2-norm ball.
    interior_points : int
        Points ``P`` inside every interval where each path constraint is also imposed,
        linearized in the interval's ``w_k`` (buffers ``s_int (K, q P)``).
    proximal : bool
        Include the proximal term ``w_proximal ||z - z_ref||^2``.

    Notes
    -----
    Parameters are set by name through :meth:`set_parameters`; the block-diagonal
    families (``M``, ``hess``, ``pc_G``, ``pci_G``) take dense blocks ``(K, a, b)``.
    """

    def __init__(self, spec: ProblemSpec, N: int, trust_region_norm: str = "inf",
                 interior_points: int = 0, proximal: bool = True):
        t0 = time.perf_counter()
        n, m, K = spec.n, spec.m, N - 1
        d = n + 2 * m + 1
        self.N, self.n, self.m, self.d = N, n, m, d
        self.trust_region_norm = trust_region_norm

        X = cp.Variable((N, n), name="x")
        U = cp.Variable((N, m), name="u")
        tf = cp.Variable(name="tf")
        nu = cp.Variable((K, n), name="nu")
        self.X, self.U, self.tf, self.nu = X, U, tf, nu
        P = {}  # all parameters by name (BlockParameter for the block families)

        def par(name, shape, **kw):
            P[name] = cp.Parameter(shape, name=name, **kw)
            return P[name]

        def blocks(name, a, b, count=K):
            P[name] = BlockParameter(name, count, a, b)
            return P[name]

        cons = []
        # w_k = [x_k, u_k, u_{k+1}, t_f] of every interval, stacked row by row
        W = cp.hstack([X[:-1], U[:-1], U[1:], np.ones((K, 1)) @ cp.reshape(tf, (1, 1), order="C")])
        # dynamics: x_{k+1} = M_k w_k + c_k + nu_k
        M = blocks("M", n, d)
        self._dynamics = X[1:] == M.apply(W) + par("c", (K, n)) + nu
        cons.append(self._dynamics)

        Xr, Ur, tfr = par("x_ref", (N, n)), par("u_ref", (N, m)), par("tf_ref", ())
        self._idx: dict[str, np.ndarray] = {}
        if trust_region_norm == "inf":
            # bounds and the box trust region as ONE pair of rows per variable: the
            # values are max(lower, ref - r) and min(upper, ref + r) (convex/data.py)
            cons += [X >= par("x_lo", (N, n)), X <= par("x_hi", (N, n)),
                     U >= par("u_lo", (N, m)), U <= par("u_hi", (N, m))]
            if not spec.final_time.fixed:
                cons += [tf >= par("tf_lo", ()), tf <= par("tf_hi", ())]
        else:
            xlo, xhi = spec.vectors("lower", "state"), spec.vectors("upper", "state")
            ulo, uhi = spec.vectors("lower", "control"), spec.vectors("upper", "control")
            for var, lo, hi, tag in ((X, xlo, xhi, "x"), (U, ulo, uhi, "u")):
                for side, mask in (("lo", np.isfinite(lo)), ("hi", np.isfinite(hi))):
                    idx = np.flatnonzero(mask)
                    self._idx[f"{tag}_{side}"] = idx
                    if idx.size:
                        b = par(f"{tag}_{side}", (N, idx.size))
                        cons.append(var[:, idx] >= b if side == "lo" else var[:, idx] <= b)
            rx = par("radius_states", (), nonneg=True)
            r = par("radius", (), nonneg=True)
            cons += [cp.norm(X - Xr, 2, axis=1) <= rx, cp.norm(U - Ur, 2, axis=1) <= r]
            if not spec.final_time.fixed:
                cons += [tf >= par("tf_lo", ()), tf <= par("tf_hi", ()),
                         cp.abs(tf - tfr) <= r]
        if spec.final_time.fixed:
            cons.append(tf == par("tf_eq", ()))

        # boundary conditions
        for which, row in (("initial", 0), ("final", N - 1)):
            lo, hi = spec.boundary_arrays(which)
            kinds = [getattr(v, which).kind for v in spec.states]
            fixed = np.array([k == "fixed" for k in kinds])
            interval = np.array([k == "interval" for k in kinds])
            for tag, mask in ((f"{which}_eq", fixed),
                              (f"{which}_lo", interval & np.isfinite(lo)),
                              (f"{which}_hi", interval & np.isfinite(hi))):
                idx = np.flatnonzero(mask)
                self._idx[tag] = idx
                if not idx.size:
                    continue
                b = par(tag, (idx.size,))
                expr = X[row, idx]
                cons.append(expr == b if tag.endswith("eq") else
                            (expr >= b if tag.endswith("lo") else expr <= b))

        Z = cp.hstack([X, U])
        self.Z = Z
        # linear path constraints a . z in [lo, hi]
        for j, lc in enumerate(spec.linear_constraints):
            a = par(f"lin{j}_a", (n + m,))
            expr = Z @ a
            if np.isfinite(lc.lower):
                cons.append(expr >= par(f"lin{j}_lo", ()))
            if np.isfinite(lc.upper):
                cons.append(expr <= par(f"lin{j}_hi", ()))

        # linearized nonconvex path constraints, all sides at all nodes in one family:
        # g0_kj + G_kj . z_k <= s_kj (block k is (q, n + m))
        self.sides = constraint_sides(spec)
        q = len(self.sides)
        self.s = cp.Variable((N, q), nonneg=True, name="s") if q else None
        if q:
            G = blocks("pc_G", q, n + m, count=N)
            cons.append(G.apply(Z) + par("pc_g0", (N, q)) <= self.s)
        # the same sides at P points inside every interval, linear in w_k
        npt = interior_points if q else 0
        self.P_int = npt
        self.s_int = cp.Variable((K, q * npt), nonneg=True, name="s_int") if npt else None
        if npt:
            Gi = blocks("pci_G", q * npt, d)
            cons.append(Gi.apply(W) + par("pci_g0", (K, q * npt)) <= self.s_int)

        # cost: linearized objective + the exact penalty
        cz, ctf = par("c_z", (N, n + m)), par("c_tf", ())
        wv, wb = par("w_virtual", (n,), nonneg=True), par("w_buffer", (), nonneg=True)
        obj = cp.sum(cp.multiply(cz, Z)) + ctf * tf + penalty_expression(
            wv, wb, nu, [b for b in (self.s, self.s_int) if b is not None])
        # quasi-Newton model 1/2 sum_k ||C_k' (w_k - w_ref,k)||^2 with B_k = C_k C_k'
        # (scvx/curvature.py); "hess_ref" = C_k' w_ref,k
        H = blocks("hess", d, d)
        obj = obj + 0.5 * cp.sum_squares(H.apply(W) - par("hess_ref", (K, d)))
        # proximal term w_p ||z - z_ref||^2 as ||sqrt(w_p) z - sqrt(w_p) z_ref||^2 (DPP)
        self.proximal = proximal
        if proximal:
            sw = par("prox_w", (), nonneg=True)
            obj = obj + cp.sum_squares(sw * Z - par("prox_ref", (N, n + m))) \
                + cp.square(sw * tf - par("prox_tf", ()))
        self.problem = cp.Problem(cp.Minimize(obj), cons)
        assert self.problem.is_dpp(), "subproblem must be DPP"
        self.P = P
        self.build_time = time.perf_counter() - t0
        self.compile_time: float | None = None  # set by the first solve
        self.solves = 0
        self._last = None  # data, solution, chain, inverse data and c of the last solve
        # its KKT system, factorized on demand (False: not usable for this solution)
        self._active: ActiveSetQP | None | bool = None
        self._active_prev: ActiveSetQP | None = None  # the last one built
        self._c_map = None  # how c enters the constraint vector (found on first use)
        self._x_map = None  # where the variables we read sit in a solver solution (same)
        # Clarabel's QP without CVXPY's sum-of-squares variables (None: not looked for
        # yet; False: the data have none)
        self._elim: QuadraticElimination | None | bool = None
        # the problem data as a function of the Parameters (None: not built yet; False:
        # not usable, every solve goes through get_problem_data)
        self._map: ParameterMap | None | bool = None

    @property
    def q(self) -> int:
        """Number of buffered constraint sides."""
        return len(self.sides)

    def set_parameters(self, values: dict[str, np.ndarray | float]) -> None:
        """Assign parameter values by name (every parameter must be set before solving)."""
        for k, v in values.items():
            p = self.P[k]
            if isinstance(p, BlockParameter):
                p.assign(v)
            else:
                _assign_dense(p, v)

    def reset(self) -> None:
        """Forget the last solution, so that the next solve does not start from it (each
        SCvx solve calls this first: its results must not depend on earlier solves)."""
        self._last = self._active = None

    def solve(self, settings: dict, correction: bool = False,
              hot_start: bool = False, eliminate: bool = False) -> SubproblemResult:
        """Solve with Clarabel and map its status (``optimal_inaccurate`` is usable).

        With ``correction=True`` (a second-order correction: only the Parameter ``"c"``
        changed since the last solve) the QP is first solved by the working-set method of
        :mod:`.active_set`, started at the active set of the last solution, with the
        constraint vector moved by the change of ``c`` alone. With ``hot_start=True`` any
        QP is first solved by that method from the last solution's active set, on the new
        problem data. Clarabel solves the QP only when the method finds no KKT point.
        ``SubproblemResult.method`` says which solved it. With ``eliminate=True`` Clarabel
        solves it without CVXPY's auxiliary variables of the sum-of-squares terms
        (:mod:`.elimination`), and its solution is expanded back to the full QP's, on which
        the working-set method goes on.
        """
        t0 = time.perf_counter()
        opts = {**CLARABEL_DEFAULTS, **settings}
        method, raw, t_cl, t_as, data = "clarabel", None, 0.0, 0.0, None
        try:
            if correction and self._last is not None:
                t_as = time.perf_counter()
                raw = self._active_set_solve()
                t_as = time.perf_counter() - t_as
                if raw is not None:
                    method, inv, chain = "active-set", self._last["inv"], self._last["chain"]
            elif hot_start and self._last is not None:
                data, chain, inv = self._problem_data(opts)
                t_as = time.perf_counter()
                raw = self._hot_start(data)
                t_as = time.perf_counter() - t_as
                if raw is not None:
                    method = "active-set"
                    self._remember(data, raw, chain, inv)
            if raw is None:
                if data is None:
                    data, chain, inv = self._problem_data(opts)
                # a new Clarabel solver every time: reusing the solver object and
                # updating its data (CVXPY's warm_start=True) saves 10-20 ms per solve
                # but made the answers depend on the problems solved before
                elim = self._elimination(data) if eliminate else None
                t_cl = time.perf_counter()
                if elim is None:
                    raw = chain.solver.solve_via_data(data, False, False, opts)
                else:
                    raw = elim.expand(chain.solver.solve_via_data(elim.reduce(data), False,
                                                                  False, opts), data)
                t_cl = time.perf_counter() - t_cl
                self._remember(data, raw, chain, inv)
                self._active = None
            st, iters, values = self._read(raw, chain, inv) or self._invert(raw, chain, inv)
        except cp.error.SolverError as exc:
            self._last = self._active = None
            return SubproblemResult(SubproblemStatus.FAILED, f"Clarabel solver error: {exc}",
                                    wall_time=time.perf_counter() - t0)
        wall = time.perf_counter() - t0
        if self.compile_time is None:
            self.compile_time = wall
        self.solves += 1
        # the QP solvers' time: Clarabel's setup (equilibration, KKT structure) and solve,
        # the whole call, where Clarabel's own solve_time leaves the setup out; and the
        # working-set attempt, whether it solved the QP or handed it to Clarabel
        solve_time = t_cl + t_as
        if st in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
            status = SubproblemStatus.SOLVED if st == cp.OPTIMAL else SubproblemStatus.INACCURATE
            X, U, tf, nu, s_nodes, s_int, lam = values
            if any(v is None or v.shape == () and v.dtype == object
                   or not np.all(np.isfinite(v)) for v in (X, U, tf, nu)):
                return SubproblemResult(SubproblemStatus.FAILED,
                                        f"Clarabel returned {st} without finite values",
                                        solve_time=solve_time, wall_time=wall, iterations=iters)
            return SubproblemResult(status, st, X=X.reshape(self.N, self.n).copy(),
                                    U=U.reshape(self.N, self.m).copy(), tf=float(tf),
                                    nu=nu.reshape(self.N - 1, self.n).copy(),
                                    s=np.maximum(s_nodes, 0.0).reshape(self.N, -1).copy(),
                                    lam=(None if lam is None else
                                         np.asarray(lam, float).reshape(self.N - 1, self.n)),
                                    s_int=np.maximum(s_int, 0.0).reshape(self.N - 1, -1).copy(),
                                    solve_time=solve_time, wall_time=wall, iterations=iters,
                                    method=method, active_set_time=t_as)
        self._last = self._active = None
        return SubproblemResult(SubproblemStatus.FAILED, f"Clarabel status {st}",
                                solve_time=solve_time, wall_time=wall, iterations=iters)

    def _problem_data(self, opts: dict):
        """``get_problem_data(cp.CLARABEL)`` for the current Parameter values: by the
        :class:`.ParameterMap` of this compiled problem once it has agreed with CVXPY's
        data to the bit on the first solves, else by CVXPY (and from then on, if it ever
        disagreed)."""
        pmap = self._map
        if pmap and pmap.verified:
            found = pmap.apply()
            if found is not None:
                return found
        data, chain, inv = self.problem.get_problem_data(cp.CLARABEL, solver_opts=opts)
        if pmap is None:
            pmap = self._map = ParameterMap.build(self.problem, data, chain, inv) or False
        if pmap and not pmap.verified and not pmap.check(data, inv):
            self._map = False
        return data, chain, inv

    #: solver statuses whose solution is read directly (any other goes through CVXPY)
    _READ_STATUS = {"Solved": cp.OPTIMAL, "AlmostSolved": cp.OPTIMAL_INACCURATE}

    def _read(self, raw, chain, inv):
        """``(status, iterations, (X, U, tf, nu, s, s_int, lam))`` of a solved QP, read from
        the solver's ``x`` and ``z`` by the index map of :meth:`_x_to_vars`, or None (other
        statuses, or no such map): what ``chain.invert`` would give, to the bit, without its
        0.6 ms per solve at N = 100 (a tenth of a wing-body iteration's time outside the
        QP solvers)."""
        st = self._READ_STATUS.get(str(raw.status))
        if st is None or raw.x is None or raw.z is None:
            return None
        xmap = self._x_to_vars(chain, inv)
        if xmap is None:
            return None
        x, z = np.asarray(raw.x, float), np.asarray(raw.z, float)
        out = [x[idx] for idx in xmap[:-1]]
        idx, sign = xmap[-1]
        out.append(None if idx is None else sign * z[idx])
        return st, int(raw.iterations or 0), out

    def _invert(self, raw, chain, inv):
        """:meth:`_read`'s answer through CVXPY's ``chain.invert``, for any status (the
        values None unless solved), without evaluating the objective
        (``Problem.unpack_results`` would, reading every Parameter densely)."""
        sol = chain.invert(raw, inv)
        iters = int(sol.attr.get("num_iters") or 0)
        if sol.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
            return sol.status, iters, None
        pv = sol.primal_vars

        def val(var):
            return None if var is None else np.asarray(pv.get(var.id), float)

        X, U, tf, nu = (val(v) for v in (self.X, self.U, self.tf, self.nu))
        s_nodes = val(self.s) if self.s is not None else np.zeros((self.N, 0))
        s_int = val(self.s_int) if self.s_int is not None else np.zeros((self.N - 1, 0))
        return sol.status, iters, [X, U, tf, nu, s_nodes, s_int,
                                   sol.dual_vars.get(self._dynamics.id)]

    def _x_to_vars(self, chain, inv):
        """Index arrays into a solver solution: ``x[idx]`` is each variable this class reads
        (X, U, t_f, nu, s, s_int, in their shapes) and ``sign * z[idx]`` the multipliers of
        the dynamics, found once per compiled problem by inverting a probe solution whose
        entries are their own positions (as :meth:`_c_to_b` probes ``c``); None if CVXPY's
        inversion does more than select entries (then every solve is inverted by it)."""
        if self._x_map is None:
            self._x_map = self._probe_positions(chain, inv) or False
        return self._x_map or None

    def _probe_positions(self, chain, inv):
        """The maps of :meth:`_x_to_vars`, or None."""
        rows, cols = self._last["data"]["A"].shape  # the solved QP's (same pattern)
        probe = SimpleNamespace(status="Solved", x=np.arange(1.0, cols + 1.0),
                                z=np.arange(1.0, rows + 1.0), s=np.zeros(rows),
                                obj_val=0.0, solve_time=0.0, iterations=0)
        try:
            sol = chain.invert(probe, inv)
        except Exception:  # an inversion that needs more than x and z
            return None
        maps = []
        for var, empty in ((self.X, None), (self.U, None), (self.tf, None),
                           (self.nu, None), (self.s, (self.N, 0)),
                           (self.s_int, (self.N - 1, 0))):
            if var is None:
                maps.append(np.zeros(empty, dtype=int))
                continue
            found = _positions(sol.primal_vars.get(var.id))
            if found is None or np.any(found[1] < 0):
                return None
            maps.append(found[0])
        lam = sol.dual_vars.get(self._dynamics.id)
        found = (None, 1.0) if lam is None else _positions(lam)
        return None if found is None else maps + [found]

    def _elimination(self, data) -> QuadraticElimination | None:
        """The elimination of ``data``'s sum-of-squares variables (found once per compiled
        problem), or None (none, or data of another pattern)."""
        if self._elim is None:
            self._elim = QuadraticElimination.find(data) or False
        return self._elim if self._elim and self._elim.matches(data) else None

    def _remember(self, data, raw, chain, inv) -> None:
        """Keep a solved QP as the start of the next working-set attempt."""
        # CVXPY refills the arrays of data in place on its next call: copy b
        self._last = dict(data=data, raw=raw, chain=chain, inv=inv,
                          b=np.array(data["b"], float), c=np.array(self.P["c"].value, float))

    def _c_to_b(self):
        """``(rows, signs)``: the constraint-vector entry ``b[rows[i]]`` moves by
        ``signs[i] * dc[i]`` when ``vec(c)`` moves by ``dc`` (found once by probing);
        None if ``c`` does not enter ``b`` that way."""
        if self._c_map is None:
            c_now = np.array(self.P["c"].value, float)
            c0, b0 = self._last["c"], self._last["b"]  # the last solve's c and b
            probe = np.arange(1.0, c0.size + 1.0).reshape(c0.shape)
            self.P["c"].value = c0 + probe
            try:
                b1 = self.problem.get_problem_data(cp.CLARABEL)[0]["b"]
            finally:
                self.P["c"].value = c_now
            db = b1 - b0
            rows = np.flatnonzero(np.abs(db) > 0.5)
            idx = np.rint(np.abs(db[rows])).astype(int) - 1
            ok = (rows.size == c0.size and np.allclose(np.abs(db[rows]), idx + 1, atol=1e-9)
                  and np.array_equal(np.sort(idx), np.arange(c0.size)))
            if ok:
                order = np.argsort(idx)
                self._c_map = (rows[order], np.sign(db[rows[order]]))
            else:
                self._c_map = False
        return self._c_map or None

    def _start_dims(self, data, raw):
        """Cone dimensions of ``data`` when the working-set method can start from the
        solution ``raw`` on it (zero and nonnegative cones only, a solved ``raw``), else
        None."""
        dims = data[ConicSolver.DIMS]
        if dims.soc or dims.psd or dims.exp or getattr(dims, "p3d", None):
            return None
        if raw.x is None or raw.s is None or raw.z is None or str(raw.status) != "Solved":
            return None
        return dims

    def _working_set(self, data, b, dims, raw) -> ActiveSetQP | None:
        """The working-set solver of the QP ``data`` with constraint vector ``b``, started
        at the active set of ``raw`` (None: a vertex or a singular KKT matrix); it keeps
        the factorization of the last one built when the patterns agree."""
        act = ActiveSetQP.build(data["P"], data["c"], data["A"], b, dims.zero, dims.nonneg,
                                np.asarray(raw.s), np.asarray(raw.z), self._active_prev)
        if act is not None:
            self._active_prev = act  # its ordering serves the next QPs
        return act

    def _hot_start(self, data):
        """The QP of ``data`` solved by the working-set method from the active set of the
        last solution, or None (then ``self._active`` is cleared). On success the solver
        becomes ``self._active``, its working set the new solution's active set."""
        raw_prev = self._last["raw"]
        self._active = None
        dims = self._start_dims(data, raw_prev)
        if dims is None:
            return None
        b = np.array(data["b"], float)
        act = self._working_set(data, b, dims, raw_prev)
        if act is None:
            return None
        raw = act.solve(b)
        if raw is not None:
            self._active = act
        return raw

    def _active_set_solve(self):
        """Clarabel-like solution from the active set of the last solution for the current
        ``c``, or None (other cones, no usable map of ``c``, or no KKT point found)."""
        last = self._last
        data, raw = last["data"], last["raw"]
        dims = self._start_dims(data, raw)
        if dims is None:
            return None
        cmap = self._c_to_b()
        if cmap is None:
            return None
        if self._active is None:  # built once per solution
            self._active = self._working_set(data, last["b"], dims, raw) or False
        if self._active is False:
            return None
        rows, signs = cmap
        b = last["b"].copy()
        dc = (np.asarray(self.P["c"].value, float) - last["c"]).ravel()
        b[rows] += signs * dc
        return self._active.solve(b)


def _positions(v):
    """``(idx, sign)`` with ``v == sign * (idx + 1)`` entrywise, for the values ``v`` of a
    probe whose entries were their own positions plus one; None if ``v`` is not that."""
    if v is None:
        return None
    v = np.asarray(v, float)
    idx = np.rint(np.abs(v)).astype(int) - 1
    sign = np.sign(v)
    if not (np.array_equal(np.abs(v), idx + 1.0) and np.all(idx >= 0)):
        return None
    return idx, sign


_CACHE: dict[tuple, Subproblem] = {}


def get_subproblem(spec: ProblemSpec, N: int, trust_region_norm: str,
                   interior_points: int = 0, proximal: bool = True) -> tuple[Subproblem, bool]:
    """Compiled subproblem for this structure and grid, from the cache when possible.

    Returns
    -------
    subproblem, cached : (Subproblem, bool)
        ``cached`` is True when an existing compiled problem is reused (no DPP compile).
    """
    key = (spec.structure_key(), N, trust_region_norm, interior_points, proximal)
    if key in _CACHE:
        return _CACHE[key], True
    sub = Subproblem(spec, N, trust_region_norm, interior_points, proximal)
    _CACHE[key] = sub
    return sub, False


def clear_cache() -> None:
    """Forget every compiled subproblem (the next solve compiles again)."""
    _CACHE.clear()
