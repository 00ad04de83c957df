"""Initial guesses: user time histories interpolated onto the grid, then made consistent
with the convex constraints (bounds, boundary conditions, final-time bounds)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from ..errors import GuessError
from .builder import default_guess_values
from .spec import ProblemSpec

__all__ = ["Guess", "guess_on_grid", "project"]


@dataclass(frozen=True)
class Guess:
    """Time histories of some or all states and controls.

    Parameters
    ----------
    t : (K,) array
        Increasing times in s, starting at 0; ``t[-1]`` is the guessed final time.
    states, controls : mapping name -> (K,) array
        Missing variables take the model's default guess.
    """

    t: np.ndarray
    states: Mapping[str, np.ndarray] = field(default_factory=dict)
    controls: Mapping[str, np.ndarray] = field(default_factory=dict)

    def as_guess(self) -> "Guess":
        return self


def guess_on_grid(spec: ProblemSpec, tau: np.ndarray, guess=None
                  ) -> tuple[np.ndarray, np.ndarray, float]:
    """Node values ``X (N, n)``, ``U (N, m)`` and ``tf`` from a guess, projected.

    ``guess`` is ``None`` (the declared/default guess), a :class:`Guess`, or any object
    with ``as_guess()`` (e.g. a :class:`~scvx_reentry.Solution`, on any grid).
    Projection clips to the bounds, imposes fixed boundary values, clips to boundary
    intervals and to the final-time bounds, so the first reference satisfies every
    convex constraint except linear path constraints.
    """
    X, U = default_guess_values(spec, tau)
    tf = spec.final_time.guess
    if guess is not None:
        if not hasattr(guess, "as_guess"):
            raise GuessError(f"guess must be None, a Guess or a Solution, got "
                             f"{type(guess).__name__}; e.g. guess=sr.Guess(t=t, states={{...}}, "
                             "controls={...})")
        g = guess.as_guess()
        t = _float_array(g.t, "guess.t")
        if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise GuessError(f"guess.t must be a finite, strictly increasing 1-D array of >= 2 "
                             f"times, got shape {t.shape}; e.g. t=numpy.linspace(0, tf, K)")
        tf = float(t[-1] - t[0])
        tg = (t - t[0]) / tf
        groups = (("states", g.states, spec.states, X), ("controls", g.controls, spec.controls, U))
        for group, store, seq, out in groups:
            if not isinstance(store, Mapping):
                raise GuessError(f"guess.{group} must be a mapping {{name: values (K,)}}, got "
                                 f"{type(store).__name__}; e.g. {group}={{'x': x_values}}")
            names = [v.name for v in seq]
            for k, vals in store.items():
                if k not in names:
                    other = "controls" if group == "states" else "states"
                    other_names = spec.control_names if group == "states" else spec.state_names
                    fix = (f"it is one of the {other}: pass it in {other}=" if k in other_names
                           else "correct the name or declare the variable")
                    raise GuessError(f"guess names {k!r} in {group}=, which is not a declared "
                                     f"{seq[0].kind if seq else 'variable'}; declared: {names}; "
                                     f"{fix}")
                vals = _float_array(vals, f"guess of {k!r}")
                if vals.shape != t.shape:
                    raise GuessError(f"guess of {k!r} has shape {vals.shape}, expected {t.shape} "
                                     "(one value per entry of guess.t)")
                if not np.all(np.isfinite(vals)):
                    i = int(np.flatnonzero(~np.isfinite(vals))[0])
                    raise GuessError(f"guess of {k!r} contains NaN or inf (first at index {i}, "
                                     f"t = {t[i]:g} s); give finite values, or leave {k!r} out "
                                     "to use the model's default guess")
                out[names.index(k)] = np.interp(tau, tg, vals)
    return project(spec, X.T.copy(), U.T.copy(), tf)


def _float_array(values, item: str) -> np.ndarray:
    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GuessError(f"{item} cannot be read as an array of numbers ({exc}); give a 1-D "
                         "numeric array") from None


def project(spec: ProblemSpec, X: np.ndarray, U: np.ndarray, tf: float
            ) -> tuple[np.ndarray, np.ndarray, float]:
    """Clip node values ``X (N, n)``, ``U (N, m)`` and ``tf`` onto the bounds, boundary
    conditions and final-time bounds (exact values for fixed conditions)."""
    ft = spec.final_time
    tf = float(np.clip(tf, ft.lower, ft.upper))
    xlo, xhi, ulo, uhi, x0lo, x0hi, xflo, xfhi = spec.projection_bounds
    X = np.clip(X, xlo, xhi)
    U = np.clip(U, ulo, uhi)
    X[0] = np.clip(X[0], x0lo, x0hi)
    X[-1] = np.clip(X[-1], xflo, xfhi)
    return X, U, tf
