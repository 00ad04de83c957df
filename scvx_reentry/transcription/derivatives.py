"""Values and exact Jacobians of the user's functions, batched over all points at once.

Complex-step differentiation: for an analytic ``f``, ``df/dx_j = Im f(x + i h e_j) / h``
with no subtractive cancellation, so ``h = 1e-30`` gives derivatives exact to machine
precision (Squire & Trapp 1998; Martins et al. 2003). All ``n + m`` directions are
evaluated in ONE call of the user's vectorized function by adding a leading axis of
length ``n + m`` to every input array; for a scalar-per-node function (a path constraint,
the Lagrange integrand), only the directions of the variables it reads (:class:`_Reads`).
"""

from __future__ import annotations

from typing import Callable, Mapping

import numpy as np

from ..errors import ModelError
from ..model.builder import check_dynamics_output, check_kernel
from ..model.spec import Namespace, ProblemSpec

__all__ = ["FunctionEvaluator", "COMPLEX_STEP"]

COMPLEX_STEP = 1e-30


class _Reads(Namespace):
    """Stands in for a :class:`Namespace` in one real evaluation of a user function and
    records the names the function reads (attributes or items) in ``seen``; reading the
    namespace as a whole (``keys``, ``in``, ``vars``) puts ``None`` there, for "all"."""

    def __init__(self, data: dict, seen: set):
        object.__setattr__(self, "_data", data)
        object.__setattr__(self, "_seen", seen)

    def __getattribute__(self, name: str):
        data = object.__getattribute__(self, "_data")
        if name in data:
            object.__getattribute__(self, "_seen").add(name)
            return data[name]
        if name in ("keys", "__dict__"):
            object.__getattribute__(self, "_seen").add(None)
        return object.__getattribute__(self, name)

    def __getattr__(self, name: str):  # neither a variable nor an attribute of ours
        raise AttributeError(f"no variable named {name!r}; available: "
                             f"{sorted(object.__getattribute__(self, '_data'))}")

    def __getitem__(self, name: str):
        object.__getattribute__(self, "_seen").add(name)
        return object.__getattribute__(self, "_data")[name]

    def __contains__(self, name: str) -> bool:
        object.__getattribute__(self, "_seen").add(None)
        return name in object.__getattribute__(self, "_data")

    def keys(self):
        return object.__getattribute__(self, "_data").keys()

    def __repr__(self) -> str:
        return f"Namespace({', '.join(object.__getattribute__(self, '_data'))})"


class FunctionEvaluator:
    """Evaluate dynamics, path constraints and the objective of a spec with derivatives.

    Arrays follow the layout ``X (n, K)``, ``U (m, K)``: variables first, points last.
    """

    def __init__(self, spec: ProblemSpec, params: Mapping[str, float], compiled: bool = True):
        self.spec = spec
        self.params = dict(params)
        self._p = Namespace(self.params)
        self.n, self.m = spec.n, spec.m
        self._names = (spec.state_names, spec.control_names)
        # the compiled loops of the dynamics' point kernel: built on first use (None: numpy)
        self._use_kernel = compiled and spec.dynamics_kernel is not None
        self._propagator = self._discretizer = None
        self._kernel_checked = False  # against f at this evaluator's parameter values
        self._directions: dict = {}  # scalar function -> indices in [x, u] it reads
        # position in [x, u] of each state's and each control's name
        self._position = ({name: i for i, name in enumerate(spec.state_names)},
                          {name: spec.n + i for i, name in enumerate(spec.control_names)})

    @property
    def kernel_propagator(self):
        """``(prop, constants)`` of :func:`.compiled.rk4_propagator` for the dynamics' point
        kernel, or None (no kernel, numba not installed, or ``compiled=False``)."""
        return self._compiled("_propagator")

    @property
    def kernel_discretizer(self):
        """``(sens, constants)`` of :func:`.compiled.rk4_sensitivities` for the dynamics'
        point kernel and its Jacobian, or None (no kernel Jacobian, no numba, or
        ``compiled=False``)."""
        if self._use_kernel and self.spec.dynamics_kernel[2] is None:
            return None
        return self._compiled("_discretizer")

    def _compiled(self, attr: str):
        """The compiled loop kept in ``attr``, built on first use (None: numpy)."""
        if not self._use_kernel:
            return None
        if getattr(self, attr) is None:
            from . import compiled

            fun, constants, jac = self.spec.dynamics_kernel
            dims = dict(n=self.n, m=self.m)
            loop = (compiled.rk4_propagator(fun, jac, **dims) if attr == "_propagator"
                    else compiled.rk4_sensitivities(fun, jac, **dims))
            if loop is None:  # numba not installed
                self._use_kernel = False
                return None
            if self.params != dict(self.spec.parameters) and not self._kernel_checked:
                check_kernel(self.spec, self.params)  # raises if the kernel disagrees
                self._kernel_checked = True
            setattr(self, attr, (loop, constants))
        return getattr(self, attr)

    # --- helpers --------------------------------------------------------------------
    def _perturbed(self, X: np.ndarray, U: np.ndarray):
        """Complex inputs of shape (n, n+m, K) and (m, n+m, K), one direction per row."""
        n, m = self.n, self.m
        K = X.shape[-1]
        Xc = np.empty((n, n + m, K), dtype=complex)
        Xc[...] = X[:, None, :]
        Uc = np.empty((m, n + m, K), dtype=complex)
        Uc[...] = U[:, None, :]
        ar_n, ar_m = np.arange(n), np.arange(m)
        Xc[ar_n, ar_n, :] += 1j * COMPLEX_STEP
        Uc[ar_m, n + ar_m, :] += 1j * COMPLEX_STEP
        return Xc, Uc

    def _call(self, fun: Callable, X, U):
        s, c = Namespace.of(self._names[0], X), Namespace.of(self._names[1], U)
        with np.errstate(all="ignore"):
            return fun(s, c, self._p)

    # --- dynamics ----------------------------------------------------------------------
    def dynamics(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        """``f(x, u)`` of shape (n, K) in physical units per second."""
        K = X.shape[-1]
        return check_dynamics_output(self._call(self.spec.dynamics, X, U), self.spec, K)

    def dynamics_jacobian(self, X: np.ndarray, U: np.ndarray):
        """``(f, A, B)``: ``f`` (n, K), ``A = df/dx`` (K, n, n), ``B = df/du`` (K, n, m)."""
        n, K = self.n, X.shape[-1]
        if self.spec.dynamics_jacobian is not None:
            f = self.dynamics(X, U)
            A, B = self._call(self.spec.dynamics_jacobian, X, U)
            A = np.broadcast_to(np.asarray(A, float), (n, n, K))
            B = np.broadcast_to(np.asarray(B, float), (n, self.m, K))
            return f, np.moveaxis(A, -1, 0), np.moveaxis(B, -1, 0)
        Xc, Uc = self._perturbed(X, U)
        out = self._call(self.spec.dynamics, Xc, Uc)
        J = np.empty((K, n, n + self.m))
        f = np.empty((n, K))
        for i, name in enumerate(self.spec.state_names):
            try:
                val = np.broadcast_to(out[name], (n + self.m, K))
            except KeyError:
                check_dynamics_output(out, self.spec, K)  # raises the precise message
                raise
            except ValueError:
                raise ModelError(
                    f"dynamics: derivative of {name!r} has shape {np.shape(out[name])}; it "
                    "must broadcast against the node arrays (use elementwise numpy)"
                ) from None
            f[i] = val[0].real
            J[:, i, :] = (val.imag / COMPLEX_STEP).T
        return f, J[:, :, :n], J[:, :, n:]

    # --- scalar-per-node functions (path constraints, Lagrange integrand) ---------------
    def pointwise(self, fun: Callable, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        """Value of ``fun(s, c, p)`` at every point, shape (K,)."""
        K = X.shape[-1]
        g = np.asarray(self._call(fun, X, U))
        return np.broadcast_to(g.real if np.iscomplexobj(g) else g, (K,)).astype(float)

    def read_variables(self, fun: Callable, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        """Indices into ``[x, u]`` of the variables ``fun(s, c, p)`` reads, sorted.

        Found once per function (and per evaluator, so per parameter values) by one real
        evaluation at ``X (n, K)``, ``U (m, K)`` on namespaces that record what is read
        (:class:`_Reads`); all of them when the function reads a namespace as a whole,
        or fails or gives another value on the recorders than on plain namespaces. A
        function's derivative in a variable it never reads is zero, so the complex step
        needs only these directions."""
        found = self._directions.get(fun)
        if found is None:
            try:
                probe, read = self._call_reading(fun, X, U)
                # a function that computes something else on the recorders is not read
                # correctly by them
                same = np.array_equal(np.asarray(probe), np.asarray(self._call(fun, X, U)),
                                      equal_nan=True)
            except Exception:  # it failed on them: differentiate in everything
                same = False
            found = (np.array(sorted(read), dtype=int) if same and read is not None
                     else np.arange(self.n + self.m))
            self._directions[fun] = found
        return found

    def _call_reading(self, fun: Callable, X, U):
        """``(fun(s, c, p), read)`` on namespaces that record what ``fun`` reads: ``read``
        the set of positions in ``[x, u]`` of the names read, None if it read a
        namespace as a whole."""
        seen_x, seen_u = set(), set()
        names_x, names_u = self._names
        with np.errstate(all="ignore"):
            out = fun(_Reads(dict(zip(names_x, X)), seen_x),
                      _Reads(dict(zip(names_u, U)), seen_u), self._p)
        if None in seen_x or None in seen_u:
            return out, None
        at_x, at_u = self._position
        return out, {at_x[k] for k in seen_x} | {at_u[k] for k in seen_u}

    def pointwise_gradient(self, fun: Callable, X: np.ndarray, U: np.ndarray):
        """``(g, G)``: value (K,) and gradient w.r.t. ``[x, u]`` (K, n+m).

        Only the directions of :meth:`read_variables` are evaluated (the rest of ``G`` is
        zero). Each row of the complex evaluation is the same elementwise arithmetic as
        with all ``n + m`` directions, so the result is the same to the bit; the reentry
        limits need 2 directions of 8 (docs/algorithm.md, section 3). The evaluation
        records what it reads too: a function that reads another variable this time (a
        branch on the data) is evaluated again in every direction, and is from then on."""
        n, m, K = self.n, self.m, X.shape[-1]
        dirs = self.read_variables(fun, X, U)
        if dirs.size == 0:  # reads no variable: a constant
            return self.pointwise(fun, X, U), np.zeros((K, n + m))
        d = dirs.size
        # a complex (d, K) array for each variable read, with + i h in its own row; the
        # others are not read (checked below), so their real values serve
        Z = [*X, *U]
        for row, v in enumerate(dirs):
            z = np.empty((d, K), dtype=complex)
            z[...] = Z[v]
            z[row] += 1j * COMPLEX_STEP
            Z[v] = z
        if d == n + m:
            out = self._call(fun, Z[:n], Z[n:])
        else:
            out, read = self._call_reading(fun, Z[:n], Z[n:])
            if read is None or not read <= set(dirs.tolist()):
                self._directions[fun] = np.arange(n + m)
                return self.pointwise_gradient(fun, X, U)
        g = np.broadcast_to(np.asarray(out), (d, K))
        G = np.zeros((K, n + m))
        G[:, dirs] = (np.imag(g) / COMPLEX_STEP).T
        return g[0].real.copy(), G

    # --- Mayer term ---------------------------------------------------------------------
    def mayer(self, xf: np.ndarray, tf: float) -> float:
        fun = self.spec.objective.mayer
        if fun is None:
            return 0.0
        ns = Namespace({name: xf[i] for i, name in enumerate(self.spec.state_names)})
        return float(np.real(fun(ns, tf, self._p)))

    def mayer_gradient(self, xf: np.ndarray, tf: float):
        """``(phi, dphi/dxf (n,), dphi/dtf)``."""
        n = self.n
        fun = self.spec.objective.mayer
        if fun is None:
            return 0.0, np.zeros(n), 0.0
        Xc = np.empty((n, n + 1), dtype=complex)
        Xc[...] = xf[:, None]
        Xc[np.arange(n), np.arange(n)] += 1j * COMPLEX_STEP
        tfc = np.full(n + 1, tf, dtype=complex)
        tfc[n] += 1j * COMPLEX_STEP
        ns = Namespace({name: Xc[i] for i, name in enumerate(self.spec.state_names)})
        val = np.broadcast_to(np.asarray(fun(ns, tfc, self._p)), (n + 1,))
        grad = np.imag(val) / COMPLEX_STEP
        return float(val[0].real), grad[:n].copy(), float(grad[n])
