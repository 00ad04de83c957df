"""The RK4 propagation and discretization compiled with numba, for dynamics that come with
a point kernel.

:func:`~.discretize.propagate_stages` makes ``4 * substeps`` sequential batched calls of
the numpy dynamics; on the seed models each costs about 50 us, nearly all of it numpy's
per-call overhead on arrays of ~100 points, so a propagation at N = 100 takes 2.4-5.7 ms
and an SCvx iteration makes about four (the trial point and its second-order
corrections); a discretization adds the Jacobians at every stage point and batched 6x6
products. With a point kernel (``model.dynamics(..., kernel=(point_fun, constants,
point_jacobian))``) and numba installed (the optional ``fast`` extra), the same RK4, stage
for stage, and the same recurrences of the sensitivities run as compiled loops
(benchmarks/bench_engine.py). numba is optional: without it, or with
``Options.compiled_dynamics=False``, everything is numpy's.

The loops below are plain Python source for numba: ``kernel`` and ``jacobian`` are globals
of the module they are compiled in. For a kernel importable by its module and name (the
built-in one is), that module is generated once into a cache directory
(``SCVX_REENTRY_CACHE_DIR``, default ``~/.cache/scvx_reentry``) and compiled with numba's
on-disk cache, so only the first process on a machine pays the compilation (several
seconds); its name holds a hash of the kernels' and these loops' source, so an edit
compiles afresh. Other kernels (local functions) are compiled in memory, once per process.

The loops repeat the numpy expressions in the same order, so their results agree with
numpy's to rounding (the transcendental functions come from other libraries, the 6x6
products sum in another order), not to the bit.
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import os
import sys
from pathlib import Path
from types import SimpleNamespace
from typing import Callable

import numpy as np

from ..errors import ModelError

__all__ = ["available", "rk4_propagator", "rk4_sensitivities", "cache_dir"]

_COMPILED: dict = {}


def available() -> bool:
    """Whether numba can be imported (the ``fast`` extra)."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def cache_dir() -> Path:
    """Where the generated kernel modules and numba's cache of them are kept."""
    env = os.environ.get("SCVX_REENTRY_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "scvx_reentry"


# --- the compiled loops: numba source, copied into the generated modules, whose globals
# `kernel` and `jacobian` are the compiled point kernels and `NX`, `NU` the numbers of
# states and controls (never called from this module). numba compiles module globals as
# constants, so every small loop has a fixed trip count that LLVM unrolls: the
# sensitivities took 1.5 ms instead of 2.2 ms at N = 100 (8 substeps, the reentry model),
# with bit-identical results (the sums keep their order)
kernel = jacobian = None
NX = NU = 0


def _plus_product(C, alpha, A, B, out, rows, inner, cols):
    """``out = C + alpha * (A @ B)`` for small 2-D arrays of ``rows x inner`` and
    ``inner x cols`` (``out`` distinct from ``B``)."""
    for i in range(rows):
        for l in range(cols):
            acc = 0.0
            for r in range(inner):
                acc += A[i, r] * B[r, l]
            out[i, l] = C[i, l] + alpha * acc


def _foh_control(U, k, j, stage, substeps, u):
    """Write into ``u`` the first-order-hold control of interval ``k`` at RK4 stage
    ``stage`` of substep ``j`` (as ``discretize._stage_controls``); return its weight."""
    node = 0.0 if stage == 0 else (1.0 if stage == 3 else 0.5)
    fr = (j + node) / substeps
    for i in range(u.size):
        u[i] = (1.0 - fr) * U[k, i] + fr * U[k + 1, i]
    return fr


def _propagate(X, U, tau, tf, substeps, c):
    K, n, m = X.shape[0] - 1, NX, NU
    xs = np.empty((substeps, 4, K, n))
    fs = np.empty((substeps, 4, K, n))
    x_prop = np.empty((K, n))
    k1, k2, k3, k4 = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    f, xt, u = np.empty(n), np.empty(n), np.empty(m)
    x = np.empty(n)
    for k in range(K):
        h = (tau[k + 1] - tau[k]) / substeps
        half_h, sixth_h = 0.5 * h, h / 6.0
        for i in range(n):
            x[i] = X[k, i]
        for j in range(substeps):
            for stage in range(4):
                _foh_control(U, k, j, stage, substeps, u)
                for i in range(n):
                    if stage == 0:
                        xt[i] = x[i]
                    elif stage == 1:
                        xt[i] = x[i] + half_h * k1[i]
                    elif stage == 2:
                        xt[i] = x[i] + half_h * k2[i]
                    else:
                        xt[i] = x[i] + h * k3[i]
                    xs[j, stage, k, i] = xt[i]
                kernel(xt, u, c, f)
                for i in range(n):
                    fs[j, stage, k, i] = f[i]
                kk = k1 if stage == 0 else (k2 if stage == 1 else (k3 if stage == 2 else k4))
                for i in range(n):
                    kk[i] = tf * f[i]
            for i in range(n):
                x[i] = x[i] + sixth_h * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        for i in range(n):
            x_prop[k, i] = x[i]
    return x_prop, xs, fs


def _sensitivities(x_stage, f_stage, U, tau, tf, substeps, c, interior):
    K, n, m = x_stage.shape[2], NX, NU
    q = 2 * NU + 1
    Phi = np.zeros((K, n, n))
    G = np.zeros((K, n, q))
    Psi_int = np.empty((K, interior.size, n, n + q))
    a = np.empty((4, n, n))
    E = np.empty((4, n, q))
    A, B = np.empty((n, n)), np.empty((n, m))
    u = np.empty(m)
    P, Q, Pn, Qn = np.empty((n, n)), np.empty((n, q)), np.empty((n, n)), np.empty((n, q))
    Psum, Qsum = np.empty((n, n)), np.empty((n, q))
    M, F = np.empty((n, n)), np.empty((n, q))
    Phi_n, G_n = np.empty((n, n)), np.empty((n, q))
    for k in range(K):
        h = (tau[k + 1] - tau[k]) / substeps
        for i in range(n):
            Phi[k, i, i] = 1.0
        saved = 0
        for j in range(substeps):
            for stage in range(4):
                fr = _foh_control(U, k, j, stage, substeps, u)
                x, f = x_stage[j, stage, k], f_stage[j, stage, k]
                jacobian(x, u, c, A, B)
                # forcing of Psi = [Phi | Gm, Gp, s]: [t_f B lam_m, t_f B lam_p, f]
                for i in range(n):
                    for l in range(n):
                        a[stage, i, l] = tf * A[i, l]
                    for l in range(m):
                        tB = tf * B[i, l]
                        E[stage, i, l] = (1.0 - fr) * tB
                        E[stage, i, m + l] = fr * tB
                    E[stage, i, q - 1] = f[i]
            # the RK4 stages of the linear part: K_i = P_i Psi + Q_i
            for i in range(n):
                for l in range(n):
                    P[i, l] = Psum[i, l] = a[0, i, l]
                for l in range(q):
                    Q[i, l] = Qsum[i, l] = E[0, i, l]
            for stage in range(1, 4):
                cc = 1.0 if stage == 3 else 0.5
                w = 1.0 if stage == 3 else 2.0
                ch = cc * h
                _plus_product(a[stage], ch, a[stage], P, Pn, NX, NX, NX)
                _plus_product(E[stage], ch, a[stage], Q, Qn, NX, NX, 2 * NU + 1)
                for i in range(n):
                    for l in range(n):
                        P[i, l] = Pn[i, l]
                        Psum[i, l] += w * P[i, l]
                    for l in range(q):
                        Q[i, l] = Qn[i, l]
                        Qsum[i, l] += w * Q[i, l]
            for i in range(n):
                for l in range(n):
                    M[i, l] = (h / 6.0) * Psum[i, l]
                for l in range(q):
                    F[i, l] = (h / 6.0) * Qsum[i, l]
            if saved < interior.size and interior[saved] == j:
                for i in range(n):
                    for l in range(n):
                        Psi_int[k, saved, i, l] = Phi[k, i, l]
                    for l in range(q):
                        Psi_int[k, saved, i, n + l] = G[k, i, l]
                saved += 1
            # one substep: Phi <- Phi + M Phi, G <- G + M G + F
            _plus_product(Phi[k], 1.0, M, Phi[k], Phi_n, NX, NX, NX)
            _plus_product(G[k], 1.0, M, G[k], G_n, NX, NX, 2 * NU + 1)
            for i in range(n):
                for l in range(n):
                    Phi[k, i, l] = Phi_n[i, l]
                for l in range(q):
                    G[k, i, l] = G_n[i, l] + F[i, l]
    return Phi, G, Psi_int


_HEADER = '''"""Generated by scvx_reentry.transcription.compiled; do not edit."""
import numba
import numpy as np

kernel = numba.njit(error_model="numpy")(_point_fun)
jacobian = None if _point_jacobian is None else numba.njit(error_model="numpy")(_point_jacobian)
NX = {n}
NU = {m}
'''
# error_model="numpy": a division by zero gives inf or nan, as in the numpy dynamics (with
# numba's default it raises ZeroDivisionError)
_DECORATOR = '@numba.njit(error_model="numpy", cache={cache})\n'


def _importable(fun) -> tuple[str, str] | None:
    """``(module, name)`` under which ``fun`` can be imported again, or None."""
    if fun is None:
        return None
    mod, name = getattr(fun, "__module__", None), getattr(fun, "__qualname__", "")
    module = sys.modules.get(mod)
    if (module is None or mod == "__main__" or "." in name or "<" in name
            or getattr(module, name, None) is not fun or not getattr(module, "__file__", None)):
        return None
    return mod, name


def _module_source(with_jacobian: bool, cache: bool, imports: str, n: int, m: int) -> str:
    """Source of a module of the compiled loops (the sensitivities only ``with_jacobian``)
    for ``n`` states and ``m`` controls, after ``imports``, which bind ``_point_fun`` and
    ``_point_jacobian``."""
    loops = [inspect.getsource(_foh_control), inspect.getsource(_propagate)]
    if with_jacobian:
        loops += [inspect.getsource(_plus_product), inspect.getsource(_sensitivities)]
    deco = _DECORATOR.format(cache=cache)
    return (imports + _HEADER.format(n=int(n), m=int(m)) + "\n\n"
            + "\n\n".join(deco + src for src in loops))


def _load(point_fun, point_jacobian, n: int, m: int):
    """The module of the compiled loops for these kernels and dimensions: generated into
    the cache directory and imported (numba's on-disk cache) when both kernels are
    importable and the directory writable, else executed in memory (compiled once per
    process)."""
    import numba

    where = [_importable(point_fun)] + ([_importable(point_jacobian)]
                                        if point_jacobian is not None else [])
    if all(w is not None for w in where):
        imports = f"from {where[0][0]} import {where[0][1]} as _point_fun\n"
        imports += (f"from {where[1][0]} import {where[1][1]} as _point_jacobian\n"
                    if point_jacobian is not None else "_point_jacobian = None\n")
        source = _module_source(point_jacobian is not None, True, imports, n, m)
        try:
            # the kernels' source is in the name: numba's cache would not see their edits
            stamp = hashlib.sha256("\n".join(
                [source, inspect.getsource(point_fun), numba.__version__]
                + ([inspect.getsource(point_jacobian)] if point_jacobian is not None else [])
            ).encode()).hexdigest()[:16]
            name = f"scvx_reentry_kernels_{stamp}"
            folder = cache_dir()
            folder.mkdir(parents=True, exist_ok=True)
            path = folder / f"{name}.py"
            if not path.exists() or path.read_text() != source:  # absent, or not ours
                tmp = folder / f"{name}.{os.getpid()}.tmp"
                tmp.write_text(source)
                os.replace(tmp, path)  # atomic: concurrent processes write the same text
            spec = importlib.util.spec_from_file_location(name, path)
            module = importlib.util.module_from_spec(spec)
            sys.modules[name] = module  # numba's cache finds the module again by its name
            spec.loader.exec_module(module)
            return module
        except OSError:
            pass  # no source to hash or no writable cache: compile in memory
    namespace = {"_point_fun": point_fun, "_point_jacobian": point_jacobian}
    exec(compile(_module_source(point_jacobian is not None, False, "", n, m),
                 "<scvx_reentry kernels>", "exec"), namespace)
    return SimpleNamespace(**namespace)


def _guarded(compiled, point_fun, numba, n: int, m: int, u_arg: int):
    """``compiled`` with numba's typing errors (raised on the first call, which compiles)
    turned into a ModelError that names the kernel, and the sizes of its state array
    (first argument) and control array (argument ``u_arg``) checked against the ``n``, ``m``
    it was compiled for (the loops do not check their bounds)."""
    def run(*args):
        if args[0].shape[-1] != n or args[u_arg].shape[-1] != m:
            raise ValueError(f"compiled RK4 loops for n = {n} states and m = {m} controls "
                             f"called with arrays of {args[0].shape[-1]} states and "
                             f"{args[u_arg].shape[-1]} controls")
        try:
            return compiled(*args)
        except numba.core.errors.NumbaError as exc:
            raise ModelError(
                f"dynamics kernel {getattr(point_fun, '__name__', point_fun)!r} could not be "
                f"compiled by numba ({type(exc).__name__}: {str(exc).splitlines()[0]}); write "
                "it with scalar arithmetic and math functions only, or solve with "
                "Options(compiled_dynamics=False)") from None
    return run


#: the argument holding the controls ``U``, per compiled loop
_CONTROL_ARGUMENT = {"_propagate": 1, "_sensitivities": 2}


def _compiled(point_fun, point_jacobian, n: int, m: int, attr: str):
    key = (point_fun, point_jacobian, int(n), int(m))
    if key not in _COMPILED:
        try:
            import numba
        except ImportError:
            return None
        module = _load(point_fun, point_jacobian, n, m)
        _COMPILED[key] = {a: _guarded(getattr(module, a), point_fun, numba, n, m, u_arg)
                          for a, u_arg in _CONTROL_ARGUMENT.items() if hasattr(module, a)}
    return _COMPILED[key].get(attr)


def rk4_propagator(point_fun: Callable, point_jacobian: Callable | None = None, *, n: int,
                   m: int) -> Callable | None:
    """``prop(X, U, tau, tf, substeps, c) -> (x_prop (K, n), x_stage (S, 4, K, n),
    f_stage (S, 4, K, n))``: RK4 with FOH controls from every node ``X[k]``, compiled
    around ``point_fun(x, u, c, out)`` for ``n`` states and ``m`` controls; ``f_stage`` are
    the kernel's derivatives at the stage points ``x_stage``. None without numba."""
    return _compiled(point_fun, point_jacobian, n, m, "_propagate")


def rk4_sensitivities(point_fun: Callable, point_jacobian: Callable, *, n: int, m: int
                      ) -> Callable | None:
    """``sens(x_stage, f_stage, U, tau, tf, substeps, c, interior) -> (Phi (K, n, n),
    G (K, n, 2m+1), Psi_int (K, P, n, n+2m+1))``: the sensitivities of
    :func:`~.discretize.discretize` from the stage states ``x_stage (S, 4, K, n)`` of a
    propagation and the derivatives ``f_stage`` there, with the Jacobians of
    ``point_jacobian(x, u, c, A, B)`` at every stage point; ``interior`` (sorted substep
    indices) says where ``Psi`` is also kept. The recurrences of the numpy version, per
    interval, compiled for ``n`` states and ``m`` controls. None without numba."""
    return _compiled(point_fun, point_jacobian, n, m, "_sensitivities")
