"""The RK4 propagation compiled with numba, for dynamics that come with a point kernel.

:func:`~.discretize.propagate_stages` makes ``4 * substeps`` sequential batched calls of
the numpy dynamics; on the seed models each costs about 50 us, nearly all of it numpy's
per-call overhead on arrays of ~100 points, so a propagation at N = 100 takes ~2.4 ms and an
SCvx iteration makes about four (the trial point and its second-order corrections). With a
point kernel (``model.dynamics(..., kernel=(point_fun, constants))``) and numba installed
(the optional ``fast`` extra), the same RK4, stage for stage, runs as one compiled loop
(0.3 ms). numba is optional: without it, or with ``Options.compiled_dynamics=False``, every
propagation is numpy's.

The compiled loop repeats the numpy expressions of ``propagate_stages`` in the same order,
so its states agree with numpy's to rounding (a few 1e-17 relative on the seed models;
the transcendental functions come from different libraries), not to the bit.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..errors import ModelError

__all__ = ["available", "rk4_propagator"]

_COMPILED: dict[Callable, Callable] = {}


def available() -> bool:
    """Whether numba can be imported (the ``fast`` extra)."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def rk4_propagator(point_fun: Callable) -> Callable | None:
    """``prop(X, U, tau, tf, substeps, c) -> (x_prop (K, n), x_stage (S, 4, K, n))``: RK4 with
    FOH controls from every node ``X[k]``, compiled around ``point_fun(x, u, c, out)``; one
    compilation per kernel and process (about a second on first use). None without numba.
    """
    if point_fun in _COMPILED:
        return _COMPILED[point_fun]
    try:
        import numba
    except ImportError:
        return None
    # error_model="numpy": a division by zero gives inf or nan, as in the numpy dynamics
    # (with numba's default it raises ZeroDivisionError)
    kernel = numba.njit(error_model="numpy")(point_fun)

    @numba.njit(error_model="numpy")
    def compiled(X, U, tau, tf, substeps, c):
        K, n = X.shape[0] - 1, X.shape[1]
        m = U.shape[1]
        xs = np.empty((substeps, 4, K, n))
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
                    # the stage's FOH weight, as _stage_fractions and _stage_controls
                    node = 0.0 if stage == 0 else (1.0 if stage == 3 else 0.5)
                    fr = (j + node) / substeps
                    for i in range(m):
                        u[i] = (1.0 - fr) * U[k, i] + fr * U[k + 1, i]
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
                    kk = k1 if stage == 0 else (k2 if stage == 1 else (k3 if stage == 2 else k4))
                    for i in range(n):
                        kk[i] = tf * f[i]
                for i in range(n):
                    x[i] = x[i] + sixth_h * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            for i in range(n):
                x_prop[k, i] = x[i]
        return x_prop, xs

    def prop(X, U, tau, tf, substeps, c):
        try:
            return compiled(X, U, tau, tf, substeps, c)
        except numba.core.errors.NumbaError as exc:  # compiled on the first call
            raise ModelError(
                f"dynamics kernel {getattr(point_fun, '__name__', point_fun)!r} could not be "
                f"compiled by numba ({type(exc).__name__}: {str(exc).splitlines()[0]}); write "
                "it with scalar arithmetic and math functions only, or solve with "
                "Options(compiled_dynamics=False)") from None

    _COMPILED[point_fun] = prop
    return prop
