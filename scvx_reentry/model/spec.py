"""Frozen, validated description of an optimal-control problem (the output of ``Model.freeze``).

Everything downstream (transcription, convex subproblem, SCvx loop, solution) reads only
these objects; nothing reaches back into the :class:`~scvx_reentry.model.Model` builder.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from functools import cached_property
from types import MappingProxyType
from typing import Any, Callable, Mapping

import numpy as np

__all__ = [
    "Boundary",
    "VariableSpec",
    "FinalTimeSpec",
    "PathConstraintSpec",
    "LinearConstraintSpec",
    "ObjectiveSpec",
    "ProblemSpec",
    "Namespace",
]


class Namespace:
    """Read-only attribute/item access to named arrays, as passed to user functions.

    ``s.V`` and ``s["V"]`` are the same array. Arrays have the node axis last, so a
    vectorized elementwise numpy function works unchanged on any leading axes.
    """

    # The names live in the instance __dict__, so ``s.V`` is a plain attribute hit: with a
    # __slots__ dict behind __getattr__ every access first failed the normal lookup, and
    # the eight reads of the reentry dynamics cost 6 us of an 84 us call.

    def __init__(self, data: Mapping[str, Any]):
        object.__setattr__(self, "__dict__", dict(data))

    @classmethod
    def of(cls, names, values) -> "Namespace":
        """``Namespace(dict(zip(names, values)))`` without the copy (the hot path of the
        function evaluations)."""
        ns = object.__new__(cls)
        object.__setattr__(ns, "__dict__", dict(zip(names, values)))
        return ns

    def __getattr__(self, name: str) -> Any:  # only names not in the namespace get here
        raise AttributeError(
            f"no variable named {name!r}; available: {sorted(vars(self))}"
        )

    def __getitem__(self, name: str) -> Any:
        return vars(self)[name]

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("Namespace is read-only")

    def __delattr__(self, name: str) -> None:
        raise AttributeError("Namespace is read-only")

    def __contains__(self, name: str) -> bool:
        return name in vars(self)

    def keys(self):
        return vars(self).keys()

    def __repr__(self) -> str:
        return f"Namespace({', '.join(vars(self))})"


@dataclass(frozen=True)
class Boundary:
    """Condition on a state at the initial or final time.

    ``kind`` is ``"fixed"`` (``lower == upper`` is the value), ``"interval"`` or ``"free"``.
    """

    kind: str
    lower: float = -np.inf
    upper: float = np.inf

    @property
    def value(self) -> float:
        return self.lower


@dataclass(frozen=True)
class VariableSpec:
    """One state or control.

    ``scale`` and ``offset`` define the scaled variable ``x_hat = (x - offset) / scale`` that
    the convex subproblem works with; they come from the declared ``scale`` or bounds.
    """

    name: str
    kind: str  # "state" | "control"
    lower: float
    upper: float
    scale: float
    offset: float
    units: str = ""
    initial: Boundary = Boundary("free")
    final: Boundary = Boundary("free")
    guess: Any = None  # None, float, or (value_at_t0, value_at_tf)


@dataclass(frozen=True)
class FinalTimeSpec:
    """Final time ``t_f`` in s: fixed (``lower == upper``) or free within bounds."""

    fixed: bool
    lower: float
    upper: float
    guess: float
    scale: float
    offset: float


@dataclass(frozen=True)
class PathConstraintSpec:
    """Nonconvex path constraint ``lower <= g(x, u, p) <= upper`` imposed at every node.

    Linearized about the previous iterate each SCvx iteration with its own nonnegative
    buffer (virtual slack) under an exact L1 penalty. ``conservative=True`` declares that
    ``g`` is concave where an upper bound is imposed (convex for a lower bound), so its
    tangent over-estimates it and the linearized constraint is an inner approximation:
    every subproblem solution whose buffer is zero satisfies the true constraint at the nodes.
    """

    name: str
    fun: Callable
    lower: float
    upper: float
    scale: float
    conservative: bool
    units: str = ""


@dataclass(frozen=True)
class LinearConstraintSpec:
    """Convex path constraint ``lower <= sum_i a_i z_i <= upper`` at every node (exact)."""

    name: str
    coefficients: Mapping[str, float]
    lower: float
    upper: float


@dataclass(frozen=True)
class ObjectiveSpec:
    """``sense * (mayer(x_f, t_f, p) + integral of lagrange(x, u, p) dt)``.

    ``sense`` is +1 to minimize and -1 to maximize; ``scale`` is the reference magnitude
    the cost is divided by inside the subproblem, so the penalty weights are order one
    relative to it.
    """

    sense: int
    mayer: Callable | None
    lagrange: Callable | None
    scale: float
    description: str


@dataclass(frozen=True)
class ProblemSpec:
    """Immutable, validated optimal-control problem.

    Attributes
    ----------
    states, controls : tuple of VariableSpec
        In declaration order; ``n = len(states)``, ``m = len(controls)``.
    parameters : Mapping[str, float]
        Default values of static parameters (overridable per solve).
    final_time : FinalTimeSpec
    dynamics : callable
        ``f(s, c, p) -> {state_name: dx/dt}``, vectorized over the last axis.
    dynamics_jacobian : callable or None
        Optional analytic Jacobians ``(s, c, p) -> (A, B)`` with shapes ``(n, n, K)`` and
        ``(n, m, K)``; ``None`` means complex-step differentiation.
    path_constraints : tuple of PathConstraintSpec
    linear_constraints : tuple of LinearConstraintSpec
    objective : ObjectiveSpec
    dynamics_kernel : (callable, ndarray, callable or None) or None
        Optional point kernel ``(fun, constants, jacobian)`` of the same dynamics:
        ``fun(x, u, constants, out)`` writes ``f`` at one point, ``jacobian(x, u,
        constants, A, B)`` its Jacobians (numba-compilable scalar code), used by the
        compiled RK4 propagation and discretization when numba is installed.
    """

    name: str
    states: tuple[VariableSpec, ...]
    controls: tuple[VariableSpec, ...]
    parameters: Mapping[str, float]
    final_time: FinalTimeSpec
    dynamics: Callable
    dynamics_jacobian: Callable | None
    path_constraints: tuple[PathConstraintSpec, ...]
    linear_constraints: tuple[LinearConstraintSpec, ...]
    objective: ObjectiveSpec
    units: Mapping[str, str] = field(default_factory=dict)
    dynamics_kernel: tuple[Callable, np.ndarray, Callable | None] | None = None

    # --- derived views -------------------------------------------------------------
    @property
    def n(self) -> int:
        return len(self.states)

    @property
    def m(self) -> int:
        return len(self.controls)

    @cached_property  # read at every function evaluation
    def state_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.states)

    @cached_property
    def control_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.controls)

    @cached_property  # read at every trial point (model.guess.project)
    def projection_bounds(self) -> tuple[np.ndarray, ...]:
        """``(x_lower, x_upper, u_lower, u_upper, x0_lower, x0_upper, xf_lower, xf_upper)``:
        the variable bounds ``(n,)``/``(m,)`` and the initial and final conditions ``(n,)``
        (read-only arrays)."""
        arrays = (self.vectors("lower", "state"), self.vectors("upper", "state"),
                  self.vectors("lower", "control"), self.vectors("upper", "control"),
                  *self.boundary_arrays("initial"), *self.boundary_arrays("final"))
        for a in arrays:
            a.flags.writeable = False
        return arrays

    def vectors(self, attr: str, kind: str) -> np.ndarray:
        """Array of one attribute over the states (``kind="state"``) or controls."""
        seq = self.states if kind == "state" else self.controls
        return np.array([getattr(v, attr) for v in seq], dtype=float)

    def boundary_arrays(self, which: str) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper limits of the initial (``"initial"``) or final conditions, (n,)."""
        b = [getattr(v, which) for v in self.states]
        return (np.array([x.lower for x in b]), np.array([x.upper for x in b]))

    def namespaces(self, X, U, params: Mapping[str, float]):
        """Namespaces ``(s, c, p)`` for user functions from arrays with variables first.

        ``X`` has shape ``(n, ...)`` and ``U`` shape ``(m, ...)``.
        """
        return (Namespace.of(self.state_names, X), Namespace.of(self.control_names, U),
                Namespace(params))

    def merged_parameters(self, overrides: Mapping[str, float] | None) -> dict[str, float]:
        """Default parameter values updated with ``overrides`` (names checked)."""
        from ..errors import ModelError, ModelTypeError

        params = dict(self.parameters)
        if overrides is None:
            return params
        if not isinstance(overrides, Mapping):
            raise ModelTypeError(
                f"parameters must be a mapping {{name: value}}, got {type(overrides).__name__}; "
                f"e.g. parameters={{{next(iter(params), 'name')!r}: 1.0}}"
            )
        for k, v in overrides.items():
            if k not in params:
                raise ModelError(
                    f"parameter {k!r} is not declared in model {self.name!r}; declared: "
                    f"{sorted(params)}. Declare it with model.parameter({k!r}, value=...)."
                )
            try:
                if isinstance(v, (str, bytes, bool)) or np.ndim(v) != 0:
                    raise TypeError
                fv = float(v)
            except (TypeError, ValueError):
                raise ModelTypeError(
                    f"parameter {k!r} = {v!r}: a parameter value must be a single real number; "
                    f"e.g. parameters={{{k!r}: {params[k]!r}}} (its declared value)"
                ) from None
            if not np.isfinite(fv):
                raise ModelError(f"parameter {k!r} = {v!r} must be finite; give a finite number "
                                 f"(declared value {params[k]!r})")
            params[k] = fv
        return params

    def structure_key(self) -> tuple:
        """Hashable key of everything that shapes the convex subproblem (not the numbers).

        Two specs with the same key (and the same grid size) can share one compiled
        CVXPY problem: only Parameter values differ.
        """

        def fin(a):
            return tuple(bool(np.isfinite(x)) for x in a)

        xlo, xhi = self.vectors("lower", "state"), self.vectors("upper", "state")
        ulo, uhi = self.vectors("lower", "control"), self.vectors("upper", "control")
        bcs = tuple(
            (v.initial.kind, np.isfinite(v.initial.lower), np.isfinite(v.initial.upper),
             v.final.kind, np.isfinite(v.final.lower), np.isfinite(v.final.upper))
            for v in self.states
        )
        pcs = tuple((np.isfinite(c.lower), np.isfinite(c.upper)) for c in self.path_constraints)
        lcs = tuple((np.isfinite(c.lower), np.isfinite(c.upper)) for c in self.linear_constraints)
        return (self.n, self.m, fin(xlo), fin(xhi), fin(ulo), fin(uhi), bcs,
                self.final_time.fixed, pcs, lcs)

    def fingerprint(self) -> str:
        """Short hash of the problem's names, bounds, conditions and scaling (for files)."""
        desc = {
            "name": self.name,
            "states": [_var_desc(v) for v in self.states],
            "controls": [_var_desc(v) for v in self.controls],
            "parameters": sorted(self.parameters),
            "final_time": [self.final_time.fixed, self.final_time.lower, self.final_time.upper],
            "path": [[c.name, c.lower, c.upper] for c in self.path_constraints],
            "linear": [[c.name, dict(c.coefficients), c.lower, c.upper]
                       for c in self.linear_constraints],
            "objective": [self.objective.sense, self.objective.description],
        }
        text = json.dumps(desc, sort_keys=True, default=repr)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def _var_desc(v: VariableSpec) -> list:
    return [v.name, v.kind, v.lower, v.upper, v.initial.kind, v.initial.lower,
            v.initial.upper, v.final.kind, v.final.lower, v.final.upper]


def frozen_mapping(d: Mapping) -> Mapping:
    return MappingProxyType(dict(d))
