"""The declaration layer: a mutable :class:`Model` builder, frozen into a :class:`ProblemSpec`.

Example
-------
>>> import numpy as np, scvx_reentry as sr
>>> m = sr.Model("brachistochrone")
>>> x = m.state("x", bounds=(0, 20), initial=0.0, final=10.0, scale=10)
>>> y = m.state("y", bounds=(-20, 0), initial=0.0, final=-5.0, scale=10)
>>> v = m.state("v", bounds=(0, 30), initial=0.0, scale=10)
>>> theta = m.control("theta", bounds=(0, np.pi))
>>> m.final_time(bounds=(0.1, 10), guess=2.0)
>>> m.dynamics(lambda s, c, p: {"x": s.v * np.sin(c.theta),
...                             "y": -s.v * np.cos(c.theta),
...                             "v": 9.81 * np.cos(c.theta)})
>>> m.minimize(m.tf)
"""

from __future__ import annotations

import keyword
import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np

from ..errors import ModelError, ModelTypeError, ScvxError
from .spec import (
    Boundary,
    FinalTimeSpec,
    LinearConstraintSpec,
    ObjectiveSpec,
    PathConstraintSpec,
    ProblemSpec,
    VariableSpec,
    frozen_mapping,
)

__all__ = ["Model", "Symbol"]

_CHECK_NODES = 7  # nodes of the default guess used to test user functions at freeze time

# names that would be ambiguous: ``sol["t"]`` / ``sol["time"]`` are the node times and
# ``tf`` is the name of the final time (``model.tf``)
RESERVED_NAMES = frozenset({"t", "time", "tf"})


@dataclass(frozen=True)
class Symbol:
    """Handle of a declared component (state, control, parameter or the final time).

    Used to name things in objectives, e.g. ``m.maximize(phi)`` maximizes ``phi(t_f)``.
    """

    kind: str
    name: str

    def __repr__(self) -> str:
        return f"<{self.kind} {self.name}>"


def _finite_or_inf(x, item: str, what: str, bound: bool = False) -> float:
    """``float(x)``, refusing non-numbers and NaN (``bound``: inf means "no bound")."""
    if isinstance(x, (str, bytes)) or np.ndim(x) != 0:
        raise ModelTypeError(f"{item}: {what} must be a number, got {x!r}; give a single "
                             "real number (a float or an int)")
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise ModelTypeError(f"{item}: {what} must be a number, got {x!r}; give a single "
                             "real number (a float or an int)") from None
    if math.isnan(v):
        hint = "give a number, or None / +-inf for no bound" if bound else "give a finite number"
        raise ModelError(f"{item}: {what} is NaN; {hint}")
    return v


def _as_bounds(bounds, item: str) -> tuple[float, float]:
    if bounds is None:
        return (-math.inf, math.inf)
    try:
        lo, hi = bounds
    except (TypeError, ValueError):
        raise ModelTypeError(
            f"{item}: bounds must be a pair (lower, upper), got {bounds!r}; "
            "use None or -np.inf/np.inf for a missing side"
        ) from None
    lo = -math.inf if lo is None else _finite_or_inf(lo, item, "lower bound", bound=True)
    hi = math.inf if hi is None else _finite_or_inf(hi, item, "upper bound", bound=True)
    if lo == math.inf:
        raise ModelError(f"{item}: lower bound is +inf, which no value satisfies; give a finite "
                         "lower bound, or None / -inf for none")
    if hi == -math.inf:
        raise ModelError(f"{item}: upper bound is -inf, which no value satisfies; give a finite "
                         "upper bound, or None / +inf for none")
    if lo > hi:
        raise ModelError(
            f"{item}: lower bound {lo:g} is above upper bound {hi:g}; swap them or fix the typo"
        )
    return lo, hi


def _as_boundary(value, item: str, lo: float, hi: float) -> Boundary:
    if value is None:
        return Boundary("free")
    if isinstance(value, (tuple, list)):
        blo, bhi = _as_bounds(value, item)
        if blo > hi or bhi < lo:
            raise ModelError(
                f"{item}: interval [{blo:g}, {bhi:g}] does not meet the bounds "
                f"[{lo:g}, {hi:g}]; widen the bounds or correct the condition"
            )
        return Boundary("interval", max(blo, lo), min(bhi, hi))
    v = _finite_or_inf(value, item, "value")
    if not math.isfinite(v):
        raise ModelError(f"{item}: a fixed boundary value must be finite, got {v}; give a "
                         "finite value, a pair (lower, upper) for an interval, or None for free")
    if not (lo <= v <= hi):
        raise ModelError(
            f"{item}: value {v:g} is outside the bounds [{lo:g}, {hi:g}]; "
            "widen the bounds or correct the value (check its units)"
        )
    return Boundary("fixed", v, v)


def _as_scale(scale, lo: float, hi: float, item: str, magnitude: float) -> tuple[float, float]:
    """Return ``(scale, offset)`` with ``x_hat = (x - offset) / scale``."""
    if scale is None:
        if math.isfinite(lo) and math.isfinite(hi) and hi > lo:
            return hi - lo, lo
        return max(1.0, magnitude), 0.0
    if isinstance(scale, (tuple, list)):
        try:
            ref0, ref = (float(s) for s in scale)
        except (TypeError, ValueError):
            raise ModelTypeError(f"{item}: scale must be a number or a pair (ref0, ref)") from None
        if not (math.isfinite(ref0) and math.isfinite(ref)) or ref == ref0:
            raise ModelError(
                f"{item}: scale pair ({ref0}, {ref}) must be finite with ref != ref0; "
                "ref0 maps to 0 and ref to 1 in the scaled problem"
            )
        return ref - ref0, ref0
    s = _finite_or_inf(scale, item, "scale")
    if not (math.isfinite(s) and s > 0):
        raise ModelError(
            f"{item}: scale must be a positive finite reference magnitude, got {scale!r}; "
            "use a typical size of the variable in its units (e.g. 1e5 for an altitude in m)"
        )
    return s, 0.0


def _check_name(name, taken: Mapping[str, str], item: str) -> str:
    if not isinstance(name, str):
        raise ModelTypeError(f"{item} name must be a string, got {name!r}")
    if not name.isidentifier() or keyword.iskeyword(name) or name.startswith("_"):
        raise ModelError(
            f"{item} name {name!r} is not a valid identifier; use letters, digits and "
            "underscores, not starting with a digit or underscore (it becomes s.<name>)"
        )
    if name in RESERVED_NAMES:
        raise ModelError(
            f"{item} name {name!r} is reserved: sol['t'] and sol['time'] are the node times "
            "and 'tf' names the final time (model.tf); choose another name, e.g. "
            f"{name + '_' + item.split()[0]!r}"
        )
    if name in taken:
        raise ModelError(
            f"{item} name {name!r} is already used by a {taken[name]}; names must be unique "
            "across states, controls, parameters and constraints"
        )
    return name


def _check_linear_range(name: str, coefs: Mapping[str, float], lo: float, hi: float,
                        variables: Mapping[str, dict]) -> None:
    """Refuse a linear constraint that no point of the variables' bounds can satisfy."""
    vmin = vmax = 0.0
    for k, a in coefs.items():
        if a == 0.0:
            continue
        v = variables[k]
        ends = (a * v["lower"], a * v["upper"])
        vmin, vmax = vmin + min(ends), vmax + max(ends)
    if vmin > hi or vmax < lo:
        terms = " + ".join(f"{a:g}*{k}" for k, a in coefs.items())
        raise ModelError(
            f"linear constraint {name!r}: {terms} can only take values in [{vmin:g}, {vmax:g}] "
            f"within the bounds of {sorted(coefs)}, which does not meet [{lo:g}, {hi:g}]; "
            "widen those bounds or correct the limits (check their units)"
        )


class Model:
    """Pyomo-style builder of a continuous-time optimal-control problem.

    Declare named states, controls and parameters with bounds, units and scales, the
    final time, vectorized dynamics, path constraints, boundary conditions and an
    objective; then call :func:`scvx_reentry.solve`. ``freeze()`` validates everything
    and returns an immutable :class:`ProblemSpec`; the solver only sees that.
    """

    def __init__(self, name: str = "model"):
        self.name = str(name)
        self._states: list[dict] = []
        self._controls: list[dict] = []
        self._params: dict[str, dict] = {}
        self._names: dict[str, str] = {}
        self._tf: dict | None = None
        self._dynamics: Callable | None = None
        self._dynamics_jac: Callable | None = None
        self._dynamics_kernel: tuple[Callable, np.ndarray, Callable | None] | None = None
        self._path: list[dict] = []
        self._linear: list[dict] = []
        self._objective: dict | None = None

    # --- components ----------------------------------------------------------------
    def state(
        self,
        name: str,
        *,
        bounds: tuple[float | None, float | None] | None = None,
        initial: float | tuple[float, float] | None = None,
        final: float | tuple[float, float] | None = None,
        scale: float | tuple[float, float] | None = None,
        units: str = "",
        guess: float | tuple[float, float] | None = None,
    ) -> Symbol:
        """Declare a state.

        Parameters
        ----------
        name : str
            Identifier; the dynamics read it as ``s.<name>``.
        bounds : (lower, upper), optional
            Box bounds at every node, in the state's units (``None``/inf for none).
        initial, final : float or (lower, upper), optional
            Fixed boundary value, an interval, or ``None`` for free.
        scale : float or (ref0, ref), optional
            Reference magnitude (``x_hat = x / scale``) or a pair mapping ``ref0 -> 0`` and
            ``ref -> 1``. Default: the bounds' range when both are finite, else the
            magnitude of the boundary values.
        units : str
            For display only.
        guess : float or (x0, xf), optional
            Constant or linear initial guess; default linear between the boundary values.
        """
        item = f"state {name!r}"
        return self._add_variable(self._states, "state", name, item, bounds, scale, units,
                                  guess, initial, final)

    def control(
        self,
        name: str,
        *,
        bounds: tuple[float | None, float | None] | None = None,
        scale: float | tuple[float, float] | None = None,
        units: str = "",
        guess: float | tuple[float, float] | None = None,
    ) -> Symbol:
        """Declare a control (first-order hold between nodes); arguments as :meth:`state`."""
        item = f"control {name!r}"
        return self._add_variable(self._controls, "control", name, item, bounds, scale, units,
                                  guess, None, None)

    def _add_variable(self, store, kind, name, item, bounds, scale, units, guess, initial, final):
        _check_name(name, self._names, kind)
        lo, hi = _as_bounds(bounds, item)
        ini = _as_boundary(initial, f"{item} initial condition", lo, hi)
        fin = _as_boundary(final, f"{item} final condition", lo, hi)
        mags = [abs(b) for bc in (ini, fin) for b in (bc.lower, bc.upper) if math.isfinite(b)]
        sc, off = _as_scale(scale, lo, hi, item, max(mags, default=1.0))
        if guess is not None:
            vals = guess if isinstance(guess, (tuple, list)) else (guess,)
            if len(vals) not in (1, 2):
                raise ModelTypeError(f"{item}: guess must be a number or a pair (x0, xf)")
            for g in vals:
                gv = _finite_or_inf(g, item, "guess")
                if not math.isfinite(gv):
                    raise ModelError(f"{item}: guess must be finite, got {g!r}")
        store.append(dict(name=name, kind=kind, lower=lo, upper=hi, scale=sc, offset=off,
                          units=str(units), initial=ini, final=fin, guess=guess))
        self._names[name] = kind
        return Symbol(kind, name)

    def parameter(self, name: str, value: float, *, units: str = "") -> Symbol:
        """Declare a static parameter, read as ``p.<name>`` by user functions.

        Its value can be overridden per solve (``solve(model, parameters={...})``) without
        rebuilding or recompiling anything.
        """
        _check_name(name, self._names, "parameter")
        v = _finite_or_inf(value, f"parameter {name!r}", "value")
        if not math.isfinite(v):
            raise ModelError(f"parameter {name!r}: value must be finite, got {value!r}")
        self._params[name] = dict(value=v, units=str(units))
        self._names[name] = "parameter"
        return Symbol("parameter", name)

    def final_time(
        self,
        *,
        fixed: float | None = None,
        bounds: tuple[float, float] | None = None,
        guess: float | None = None,
        scale: float | None = None,
    ) -> Symbol:
        """Declare the final time ``t_f`` (s): ``fixed=value`` or free within ``bounds``.

        A free final time is a decision variable; the dynamics are integrated on a
        normalized grid ``tau in [0, 1]`` with ``dx/dtau = t_f f`` (time dilation).
        """
        item = "final time"
        if fixed is not None and bounds is not None:
            raise ModelError(
                f"{item}: give either fixed=... or bounds=..., not both; a fixed final time "
                "has no bounds"
            )
        if fixed is None and bounds is None:
            raise ModelError(f"{item}: give fixed=<t_f> or bounds=(lower, upper) for a free t_f")
        if fixed is not None:
            v = _finite_or_inf(fixed, item, "fixed value")
            if not (math.isfinite(v) and v > 0):
                raise ModelError(f"{item}: fixed value must be positive and finite, got {fixed!r}")
            lo = hi = v
            g = v if guess is None else guess
        else:
            lo, hi = _as_bounds(bounds, item)
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise ModelError(
                    f"{item}: bounds ({lo}, {hi}) must both be finite for a free final time"
                )
            if lo <= 0:
                raise ModelError(f"{item}: lower bound must be positive, got {lo:g}")
            if lo == hi:
                raise ModelError(f"{item}: lower == upper ({lo:g}); use fixed={lo:g} instead")
            g = 0.5 * (lo + hi) if guess is None else guess
        g = _finite_or_inf(g, item, "guess")
        if not (lo <= g <= hi):
            fix = ("a fixed final time is its own guess: omit guess=" if fixed is not None else
                   f"give a guess inside the bounds, or omit guess= (default: the middle, "
                   f"{0.5 * (lo + hi):g})")
            raise ModelError(f"{item}: guess {g:g} is outside [{lo:g}, {hi:g}]; {fix}")
        if scale is None:
            sc, off = (hi - lo, lo) if hi > lo else (max(abs(g), 1e-12), 0.0)
        else:
            sc, off = _as_scale(scale, lo, hi, item, abs(g))
        self._tf = dict(fixed=fixed is not None, lower=lo, upper=hi, guess=g, scale=sc, offset=off)
        return self.tf

    @property
    def tf(self) -> Symbol:
        """Symbol of the final time, e.g. ``m.minimize(m.tf)``."""
        return Symbol("final_time", "tf")

    def dynamics(self, fun: Callable, *, jacobian: Callable | None = None,
                 kernel: tuple[Callable, Any] | None = None) -> None:
        """Set ``dx/dt = fun(s, c, p)``.

        Parameters
        ----------
        fun : callable
            ``fun(s, c, p) -> {state_name: array}``; ``s``, ``c``, ``p`` give the states,
            controls and parameters by attribute (``s.V``). Arrays have the node axis last
            and may carry leading axes: write it with elementwise numpy functions. It must
            be complex-step safe (no ``abs``, ``np.maximum``, comparisons or ``np.arctan2``
            on variables) unless ``jacobian`` is given.
        jacobian : callable, optional
            ``jacobian(s, c, p) -> (A, B)`` with ``A[i, j] = d f_i / d x_j`` of shape
            ``(n, n, K)`` and ``B`` of shape ``(n, m, K)``.
        kernel : tuple, optional
            ``(point_fun, constants)`` or ``(point_fun, constants, point_jacobian)``: the
            same dynamics at ONE point, ``point_fun(x, u, constants, out)`` writing ``f``
            into ``out`` (n,) from ``x`` (n,), ``u`` (m,) and a 1-D float array of
            constants, and optionally its Jacobians, ``point_jacobian(x, u, constants, A,
            B)`` writing ``A`` (n, n) and ``B`` (n, m), in plain scalar Python that numba
            can compile. With numba installed (``pip install scvx-reentry[fast]``) the RK4
            propagations, and with ``point_jacobian`` the discretizations, run compiled,
            several times faster (transcription/compiled.py). The kernel must not depend
            on the model's parameters; it is checked against ``fun`` (and ``jacobian``, or
            the complex-step Jacobian) at the default guess when the model is frozen, and
            again with a solve's parameter values when they differ from the declared ones.
        """
        if not callable(fun):
            raise ModelTypeError(f"dynamics must be callable, got {type(fun).__name__}")
        if jacobian is not None and not callable(jacobian):
            raise ModelTypeError("dynamics jacobian must be callable or None")
        if kernel is not None:
            rule = ("dynamics kernel must be a pair (point_fun, constants) or a triple "
                    "(point_fun, constants, point_jacobian): callables point_fun(x, u, "
                    "constants, out) and point_jacobian(x, u, constants, A, B) and a 1-D "
                    "float array of constants")
            try:
                point_fun, constants, *rest = kernel
                constants = np.array(constants, dtype=float)
            except (TypeError, ValueError):
                raise ModelTypeError(f"{rule}, got {type(kernel).__name__}") from None
            point_jac = rest[0] if len(rest) == 1 else None
            if (not callable(point_fun) or constants.ndim != 1 or len(rest) > 1
                    or not (point_jac is None or callable(point_jac))):
                raise ModelTypeError(rule)
            constants.setflags(write=False)
            kernel = (point_fun, constants, point_jac)
        self._dynamics, self._dynamics_jac, self._dynamics_kernel = fun, jacobian, kernel

    def path_constraint(
        self,
        name: str,
        fun: Callable,
        *,
        upper: float | None = None,
        lower: float | None = None,
        scale: float | None = None,
        conservative: bool = False,
        units: str = "",
    ) -> Symbol:
        """Declare a smooth nonconvex path constraint ``lower <= fun(s, c, p) <= upper``.

        It is linearized about the previous iterate each iteration, with a buffer under
        an exact L1 penalty, and imposed at every node.

        Parameters
        ----------
        fun : callable
            ``fun(s, c, p) -> array (K,)``, complex-step safe like the dynamics. It is
            differentiated only in the variables it reads as ``s.name`` or ``s["name"]``
            (found by one evaluation); one that reads a namespace as a whole
            (``keys()``, ``in``, ``vars``) is differentiated in every variable.
        upper, lower : float, optional
            At least one must be given.
        scale : float, optional
            Reference magnitude of ``fun`` (default: the larger finite limit, at least 1).
        conservative : bool
            Declare that the linearization is an inner approximation: ``fun`` is concave
            where ``upper`` is imposed (convex where ``lower`` is). Then every subproblem
            solution satisfies the true constraint at the nodes. Write e.g. a limit as
            ``V - Vmax(h) <= 0`` with ``Vmax`` convex rather than as ``q(h, V) <= qmax``.
        """
        _check_name(name, self._names, "path constraint")
        if not callable(fun):
            raise ModelTypeError(f"path constraint {name!r}: fun must be callable")
        if upper is None and lower is None:
            raise ModelError(f"path constraint {name!r}: give upper=..., lower=... or both")
        lo, hi = _as_bounds((lower, upper), f"path constraint {name!r}")
        if scale is None:
            mag = max([abs(v) for v in (lo, hi) if math.isfinite(v)], default=1.0)
            scale = max(1.0, mag)
        sc, _ = _as_scale(scale, lo, hi, f"path constraint {name!r}", 1.0)
        if not isinstance(conservative, (bool, np.bool_)):
            raise ModelTypeError(f"path constraint {name!r}: conservative must be True or False, "
                                 f"got {conservative!r}")
        self._path.append(dict(name=name, fun=fun, lower=lo, upper=hi, scale=sc,
                               conservative=bool(conservative), units=str(units)))
        self._names[name] = "path constraint"
        return Symbol("path_constraint", name)

    def linear_constraint(
        self,
        name: str,
        coefficients: Mapping[str, float],
        *,
        upper: float | None = None,
        lower: float | None = None,
    ) -> Symbol:
        """Declare a convex path constraint ``lower <= sum_i a_i z_i <= upper`` (exact)."""
        _check_name(name, self._names, "linear constraint")
        if upper is None and lower is None:
            raise ModelError(f"linear constraint {name!r}: give upper=..., lower=... or both")
        if not isinstance(coefficients, Mapping):
            raise ModelTypeError(
                f"linear constraint {name!r}: coefficients must be a mapping {{variable name: "
                f"coefficient}}, got {type(coefficients).__name__}; e.g. {{'x': 1.0, 'u': -2.0}}"
            )
        if not coefficients:
            raise ModelError(f"linear constraint {name!r}: coefficients are empty; give at "
                             "least one {variable name: coefficient}")
        lo, hi = _as_bounds((lower, upper), f"linear constraint {name!r}")
        coefs = {}
        for k, a in coefficients.items():
            if self._names.get(k) not in ("state", "control"):
                raise ModelError(
                    f"linear constraint {name!r}: {k!r} is not a declared state or control; "
                    "declare the variable before the constraint that uses it"
                )
            av = _finite_or_inf(a, f"linear constraint {name!r}", f"coefficient of {k}")
            if not math.isfinite(av):
                raise ModelError(f"linear constraint {name!r}: coefficient of {k} is not finite")
            coefs[k] = av
        variables = {d["name"]: d for d in self._states + self._controls}
        _check_linear_range(name, coefs, lo, hi, variables)
        self._linear.append(dict(name=name, coefficients=coefs, lower=lo, upper=hi))
        self._names[name] = "linear constraint"
        return Symbol("linear_constraint", name)

    # --- objective -------------------------------------------------------------------
    def minimize(self, mayer: Symbol | Callable | None = None, *,
                 lagrange: Callable | None = None, scale: float | None = None) -> None:
        """Minimize ``mayer(x(t_f), t_f, p) + integral_0^{t_f} lagrange(x, u, p) dt``.

        Parameters
        ----------
        mayer : Symbol or callable, optional
            A state symbol (its final value), ``m.tf``, or ``fun(xf, tf, p) -> float``
            where ``xf`` is a namespace of final state values.
        lagrange : callable, optional
            ``fun(s, c, p) -> array (K,)``, integrated by the trapezoidal rule on the grid.
        scale : float, optional
            Reference magnitude of the cost (default: the symbol's scale, else 1).
        """
        self._set_objective(+1, mayer, lagrange, scale)

    def maximize(self, mayer: Symbol | Callable | None = None, *,
                 lagrange: Callable | None = None, scale: float | None = None) -> None:
        """Maximize; arguments as :meth:`minimize`."""
        self._set_objective(-1, mayer, lagrange, scale)

    def _set_objective(self, sense, mayer, lagrange, scale):
        if mayer is None and lagrange is None:
            raise ModelError("objective: give a Mayer term, a Lagrange integrand, or both")
        if mayer is not None and not (isinstance(mayer, Symbol) or callable(mayer)):
            raise ModelTypeError(
                f"objective: mayer must be a state symbol, model.tf or a callable, got {mayer!r}"
            )
        if isinstance(mayer, Symbol) and mayer.kind not in ("state", "final_time"):
            raise ModelError(
                f"objective: {mayer!r} is a {mayer.kind}; a Mayer term names a state "
                "(its final value) or model.tf"
            )
        if isinstance(mayer, Symbol) and mayer.kind == "final_time" and mayer.name != "tf":
            raise ModelError(
                f"objective: {mayer!r} is not this library's final-time symbol; use model.tf"
            )
        if lagrange is not None and not callable(lagrange):
            raise ModelTypeError("objective: lagrange must be callable")
        if scale is not None:
            scale, _ = _as_scale(scale, -math.inf, math.inf, "objective", 1.0)
        self._objective = dict(sense=sense, mayer=mayer, lagrange=lagrange, scale=scale)

    # --- freeze ------------------------------------------------------------------------
    def freeze(self) -> ProblemSpec:
        """Validate the declaration and return an immutable :class:`ProblemSpec`.

        Raises
        ------
        ModelError, ModelTypeError
            Naming the item, the rule broken, and a fix.
        """
        if not self._states:
            raise ModelError(f"model {self.name!r} has no states; declare them with model.state()")
        if not self._controls:
            raise ModelError(
                f"model {self.name!r} has no controls; declare at least one with model.control()"
            )
        if self._tf is None:
            raise ModelError(
                f"model {self.name!r}: final time not declared; call "
                "model.final_time(fixed=...) or model.final_time(bounds=(lo, hi))"
            )
        if self._dynamics is None:
            raise ModelError(f"model {self.name!r}: dynamics not set; call model.dynamics(fun)")
        if self._objective is None:
            raise ModelError(
                f"model {self.name!r}: no objective; call model.minimize(...) or model.maximize(...)"
            )
        states = tuple(VariableSpec(**d) for d in self._states)
        controls = tuple(VariableSpec(**d) for d in self._controls)
        tf = FinalTimeSpec(**self._tf)
        params = frozen_mapping({k: v["value"] for k, v in self._params.items()})

        obj = self._objective
        mayer = obj["mayer"]
        scale = obj["scale"]
        description = ""
        if isinstance(mayer, Symbol):
            sym = mayer
            if sym.kind == "final_time":
                mayer_fun = lambda xf, tf_, p: tf_  # noqa: E731
                default_scale = tf.scale
                description = "t_f"
            else:
                names = [v.name for v in states]
                if sym.name not in names:
                    raise ModelError(
                        f"objective: state {sym.name!r} is not declared in model {self.name!r}; declared "
                        f"states: {names}. Use the symbol returned by this model's state()"
                    )
                idx = names.index(sym.name)
                mayer_fun = lambda xf, tf_, p, _n=sym.name: xf[_n]  # noqa: E731
                default_scale = states[idx].scale
                description = f"{sym.name}(t_f)"
            scale = default_scale if scale is None else scale
        else:
            mayer_fun = mayer
            if mayer is not None:
                description = getattr(mayer, "__name__", "mayer")
        if obj["lagrange"] is not None:
            description += (" + " if description else "") + "integral " + getattr(
                obj["lagrange"], "__name__", "lagrange")
        objective = ObjectiveSpec(sense=obj["sense"], mayer=mayer_fun, lagrange=obj["lagrange"],
                                  scale=1.0 if scale is None else float(scale),
                                  description=("minimize " if obj["sense"] > 0 else "maximize ")
                                  + description)
        path = tuple(PathConstraintSpec(**d) for d in self._path)
        linear = tuple(LinearConstraintSpec(name=d["name"],
                                            coefficients=frozen_mapping(d["coefficients"]),
                                            lower=d["lower"], upper=d["upper"])
                       for d in self._linear)
        units = {d["name"]: d["units"] for d in self._states + self._controls}
        spec = ProblemSpec(name=self.name, states=states, controls=controls, parameters=params,
                           final_time=tf, dynamics=self._dynamics,
                           dynamics_jacobian=self._dynamics_jac, path_constraints=path,
                           linear_constraints=linear, objective=objective,
                           units=frozen_mapping(units), dynamics_kernel=self._dynamics_kernel)
        _check_functions(spec)
        return spec

    # --- display -------------------------------------------------------------------------
    def pprint(self, file=None) -> None:
        """Print a Pyomo-style summary of every component, its bounds and scaling."""
        print(self.summary(), file=file)

    def summary(self) -> str:
        """The text printed by :meth:`pprint`."""

        def rng(lo, hi):
            return f"[{lo:.6g}, {hi:.6g}]"

        def bc(b: Boundary):
            return {"free": "free", "fixed": f"= {b.lower:.6g}",
                    "interval": rng(b.lower, b.upper)}[b.kind]

        lines = [f"Model {self.name!r}"]
        lines.append(f"  {len(self._states)} states")
        lines.append(f"    {'name':<10} {'units':<8} {'bounds':<26} {'initial':<20} "
                     f"{'final':<20} scale (offset)")
        for d in self._states:
            lines.append(
                f"    {d['name']:<10} {d['units']:<8} {rng(d['lower'], d['upper']):<26} "
                f"{bc(d['initial']):<20} {bc(d['final']):<20} {d['scale']:.4g} ({d['offset']:.4g})"
            )
        lines.append(f"  {len(self._controls)} controls")
        for d in self._controls:
            lines.append(f"    {d['name']:<10} {d['units']:<8} {rng(d['lower'], d['upper']):<26} "
                         f"scale {d['scale']:.4g} ({d['offset']:.4g})")
        if self._params:
            lines.append(f"  {len(self._params)} parameters")
            for k, v in self._params.items():
                lines.append(f"    {k:<10} = {v['value']:.6g} {v['units']}")
        if self._tf:
            t = self._tf
            kind = f"fixed = {t['lower']:.6g}" if t["fixed"] else (
                f"free in {rng(t['lower'], t['upper'])}, guess {t['guess']:.6g}")
            lines.append(f"  final time: {kind} s")
        kernel = self._dynamics_kernel
        lines.append(f"  dynamics: {'set' if self._dynamics else 'NOT SET'}"
                     + (" (analytic Jacobian" if self._dynamics_jac else " (complex-step Jacobian")
                     + ("" if kernel is None else ", point kernel"
                        + (" with Jacobian" if kernel[2] is not None else ""))
                     + ")")
        if self._path:
            lines.append(f"  {len(self._path)} nonconvex path constraints (linearized, buffered)")
            for d in self._path:
                lines.append(f"    {d['name']:<12} {rng(d['lower'], d['upper'])} scale {d['scale']:.4g}"
                             + ("  conservative" if d["conservative"] else ""))
        if self._linear:
            lines.append(f"  {len(self._linear)} linear path constraints (exact)")
            for d in self._linear:
                terms = " + ".join(f"{a:g}*{k}" for k, a in d["coefficients"].items())
                lines.append(f"    {d['name']:<12} {d['lower']:.6g} <= {terms} <= {d['upper']:.6g}")
        if self._objective:
            o = self._objective
            sense = "minimize" if o["sense"] > 0 else "maximize"
            what = repr(o["mayer"]) if o["mayer"] is not None else ""
            if o["lagrange"] is not None:
                what += " + integral of lagrange"
            lines.append(f"  objective: {sense} {what}")
        return "\n".join(lines)


def default_guess_values(spec: ProblemSpec, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Default initial guess on normalized times ``tau`` (K,): shapes ``(n, K)``, ``(m, K)``.

    A declared guess is used as given (constant or linear); otherwise linear between the
    initial and final conditions (interval midpoints). A free end takes the middle of the
    bounds when both are finite, else the other end's value; with both ends free and
    infinite bounds the guess is 0.
    """

    def ends(v: VariableSpec) -> tuple[float, float]:
        if v.guess is not None:
            g = v.guess if isinstance(v.guess, (tuple, list)) else (v.guess, v.guess)
            return float(g[0]), float(g[-1])
        vals = []
        for b in (v.initial, v.final):
            vals.append(None if b.kind == "free" else 0.5 * (b.lower + b.upper))
        if vals[0] is None and vals[1] is None:
            if math.isfinite(v.lower) and math.isfinite(v.upper):
                mid = 0.5 * (v.lower + v.upper)
            elif math.isfinite(v.lower):
                mid = v.lower
            elif math.isfinite(v.upper):
                mid = v.upper
            else:
                mid = 0.0
            return mid, mid
        # a free end goes to the middle of finite bounds (a state held constant, e.g. a
        # speed of zero, can make the first linearization degenerate), else stays level
        both = math.isfinite(v.lower) and math.isfinite(v.upper)
        mid = 0.5 * (v.lower + v.upper) if both else None
        a = vals[0] if vals[0] is not None else (mid if both else vals[1])
        b = vals[1] if vals[1] is not None else (mid if both else vals[0])
        return a, b

    def lin(seq):
        out = np.empty((len(seq), tau.size))
        for i, v in enumerate(seq):
            a, b = ends(v)
            out[i] = np.clip(a + (b - a) * tau, v.lower, v.upper)
        return out

    return lin(spec.states), lin(spec.controls)


def _evaluate(fun, item, spec, X, U, params):
    s, c, p = spec.namespaces(X, U, params)
    try:
        with np.errstate(all="ignore"):
            return fun(s, c, p)
    except Exception as exc:  # user code: report where it failed
        raise ModelError(
            f"{item} raised {type(exc).__name__}: {exc} when evaluated at the initial guess; "
            "it must accept numpy arrays (node axis last) for every state and control"
        ) from exc


def _numeric(val, item: str, expected: str) -> np.ndarray:
    """``np.asarray(val)`` of a user function's result, refusing non-numeric values."""
    try:
        arr = np.asarray(val)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.dtype.kind not in "biufc":
        shown = repr(val)
        shown = shown if len(shown) <= 60 else shown[:57] + "..."
        raise ModelTypeError(
            f"{item} returned {type(val).__name__} {shown}, not a number or numeric array; "
            f"return {expected} computed with numpy from the inputs"
        )
    return arr


def check_dynamics_output(out, spec: ProblemSpec, K: int, item: str = "dynamics") -> np.ndarray:
    """Validate a dynamics return value and stack it into an array of shape ``(n, K)``."""
    names = spec.state_names
    if type(out) is dict and len(out) == len(names):
        # fast path of the SCvx loop: every state, real arrays (K,)
        try:
            F = np.array([out[k] for k in names])
        except (KeyError, ValueError, TypeError):
            F = None  # the checks below name the item and the rule
        if F is not None and F.dtype.kind in "fiu" and F.shape == (len(names), K):
            return F.astype(float, copy=False)
    if not isinstance(out, Mapping):
        raise ModelTypeError(
            f"{item} must return a dict {{state_name: derivative}}, got {type(out).__name__}"
        )
    missing = [k for k in names if k not in out]
    unknown = [k for k in out if k not in names]
    if missing:
        raise ModelError(f"{item} returned no derivative for state(s) {missing}; "
                         "return one entry per declared state")
    if unknown:
        raise ModelError(f"{item} returned unknown name(s) {unknown}; declared states: "
                         f"{list(names)}")
    F = np.empty((len(names), K))
    try:  # fast path of the SCvx loop: numeric arrays (K,) or scalars
        for i, k in enumerate(names):
            v = out[k]
            if not isinstance(v, (np.ndarray, float, int, np.floating, np.integer)):
                raise TypeError
            F[i] = v.real if np.iscomplexobj(v) else v
        return F
    except (TypeError, ValueError):
        pass  # the checks below name the item and the rule
    for i, k in enumerate(names):
        val = _numeric(out[k], f"{item}: derivative of {k!r}", f"an array ({K},) or a scalar")
        if np.iscomplexobj(val):
            val = val.real
        try:
            F[i] = np.broadcast_to(val, (K,))
        except ValueError:
            raise ModelError(
                f"{item}: derivative of {k!r} has shape {val.shape}, expected ({K},) or a "
                "scalar; use elementwise numpy operations on the node arrays"
            ) from None
    return F


def _pointwise(val, item: str, K: int) -> np.ndarray:
    """A path constraint's or integrand's value at the K check nodes, as a real array."""
    g = _numeric(val, item, f"an array ({K},) or a scalar")
    try:
        g = np.broadcast_to(g.real if np.iscomplexobj(g) else g, (K,))
    except ValueError:
        raise ModelError(f"{item} returned shape {g.shape}, expected ({K},) or a scalar; use "
                         "elementwise numpy operations on the node arrays") from None
    return g


_COMPLEX_STEP_RULE = (
    "under complex-step differentiation (every input complex, with a leading axis of one "
    "perturbed direction per variable); write it with elementwise analytic numpy functions "
    "on the inputs: no abs, np.maximum, comparisons, np.arctan2, float(), reshape or "
    "assignment into real arrays"
)


def _differentiate(call, item: str, fix: str = ""):
    """Run one complex-step evaluation of the solver, turning a failure into ModelError."""
    try:
        with np.errstate(all="ignore"):
            return call()
    except ScvxError:
        raise
    except Exception as exc:  # user code under complex inputs
        raise ModelError(f"{item} raised {type(exc).__name__}: {str(exc).strip()} "
                         f"{_COMPLEX_STEP_RULE}{fix}") from exc


def _check_jacobian(spec: ProblemSpec, X, U, params, K: int) -> None:
    n, m = spec.n, spec.m
    out = _evaluate(spec.dynamics_jacobian, "dynamics jacobian", spec, X, U, params)
    shapes = {"A": (n, n, K), "B": (n, m, K)}
    if not (isinstance(out, (tuple, list)) and len(out) == 2):
        raise ModelTypeError(
            f"dynamics jacobian must return a pair (A, B) with A[i, j] = d f_i / d x_j of shape "
            f"(n, n, K) = {shapes['A']} and B of shape (n, m, K) = {shapes['B']}, got "
            f"{type(out).__name__}"
        )
    for name, M in zip("AB", out):
        arr = _numeric(M, f"dynamics jacobian: {name}", f"an array of shape {shapes[name]}")
        try:
            np.broadcast_to(arr, shapes[name])
        except ValueError:
            raise ModelError(
                f"dynamics jacobian: {name} has shape {arr.shape}, expected {shapes[name]} "
                "(variables first, node axis last) or a shape that broadcasts to it"
            ) from None
        bad = ~np.isfinite(arr)
        if bad.any():
            raise ModelError(f"dynamics jacobian: {name} is not finite at the default guess (entry "
                             f"{tuple(int(i) for i in np.argwhere(bad)[0])}); check for division "
                             "by zero, or tighten the bounds / give a guess")


#: relative agreement required of a dynamics kernel with the dynamics (rounding only), and
#: of its Jacobian with the solver's (looser: that one may be the complex-step Jacobian)
KERNEL_RTOL, KERNEL_JACOBIAN_RTOL = 1e-10, 1e-8


def check_kernel(spec: ProblemSpec, params: Mapping[str, float]) -> None:
    """:func:`_check_kernel` with the parameter values ``params`` (a solve's, when they
    differ from the declared ones: a kernel's constants cannot follow the parameters)."""
    tau = np.linspace(0.0, 1.0, _CHECK_NODES)
    X, U = default_guess_values(spec, tau)
    changed = {k: v for k, v in params.items() if spec.parameters.get(k) != v}
    _check_kernel(spec, X, U, params,
                  where=f" with the parameters {changed} (a kernel's constants cannot follow "
                  "the parameters: solve with Options(compiled_dynamics=False))")


def _kernel_check_points(spec: ProblemSpec, X, U):
    """The default guess ``X (n, K)``, ``U (m, K)`` and as many points moved off it by up
    to 0.3 of each variable's scale (a fixed pattern, clipped to the bounds): at the guess
    alone a term can vanish (cos(theta) at theta = pi/2) and hide a wrong kernel."""
    K = X.shape[1]
    def moved(A, kind):
        sc = spec.vectors("scale", kind)[:, None]
        lo, hi = spec.vectors("lower", kind)[:, None], spec.vectors("upper", kind)[:, None]
        i = np.arange(A.shape[0])[:, None] + (0 if kind == "state" else spec.n)
        pattern = np.sin(1.7 * np.arange(K)[None, :] + 0.9 * i + 0.3)
        return np.clip(A + 0.3 * sc * pattern, lo, hi)
    return (np.hstack([X, moved(X, "state")]), np.hstack([U, moved(U, "control")]))


def _at(spec: ProblemSpec, x, u) -> str:
    """The point ``x``, ``u`` by name, for a message."""
    names = spec.state_names + spec.control_names
    return "(" + ", ".join(f"{k}={v:.6g}" for k, v in zip(names, np.concatenate([x, u]))) + ")"


def _check_kernel(spec: ProblemSpec, X, U, params, where: str = "") -> None:
    """The point kernel, run as plain Python at every node of the default guess and at as
    many points near it (:func:`_kernel_check_points`), must give the derivatives of the
    dynamics to rounding, and its Jacobian those of the solver's Jacobian (analytic or
    complex step). ``where`` is added to the message."""
    from ..transcription.derivatives import FunctionEvaluator

    fun, constants, jac = spec.dynamics_kernel
    n, m = spec.n, spec.m
    X, U = _kernel_check_points(spec, X, U)
    with np.errstate(all="ignore"):
        F = check_dynamics_output(_evaluate(spec.dynamics, "dynamics", spec, X, U, params),
                                  spec, X.shape[1])
    out, A, B = np.empty(n), np.empty((n, n)), np.empty((n, m))
    if jac is not None:
        with np.errstate(all="ignore"):
            _, A_ref, B_ref = FunctionEvaluator(spec, params).dynamics_jacobian(X, U)
    for k in range(F.shape[1]):
        if not np.all(np.isfinite(F[:, k])):
            continue  # a moved point where the dynamics are not defined
        x, u = np.array(X[:, k], float), np.array(U[:, k], float)
        try:
            fun(x, u, constants, out)
            if jac is not None:
                jac(x, u, constants, A, B)
        except Exception as exc:
            raise ModelError(f"dynamics kernel raised {type(exc).__name__}: {exc} at "
                             f"{_at(spec, x, u)}; it must write f(x, u) into out (and the "
                             "Jacobians into A, B) for one point with scalar arithmetic") from None
        tol = KERNEL_RTOL * (1.0 + np.abs(F[:, k]))
        bad = np.flatnonzero(~(np.abs(out - F[:, k]) <= tol))
        if bad.size:
            i = bad[0]
            raise ModelError(
                f"dynamics kernel: derivative of {spec.state_names[i]!r} is {float(out[i]):.10g} at "
                f"{_at(spec, x, u)}{where}, the dynamics give {float(F[i, k]):.10g}; the kernel must "
                "compute the same dynamics (same constants, same state order), or leave "
                "kernel=None")
        if jac is not None:
            for name, got, ref in (("A", A, A_ref[k]), ("B", B, B_ref[k])):
                # each entry to rounding, relative to its row's largest
                tol = KERNEL_JACOBIAN_RTOL * (np.abs(ref) + 1e-6 * np.max(np.abs(ref), axis=1,
                                                                          keepdims=True))
                bad = np.argwhere(~(np.abs(got - ref) <= tol))
                if bad.size:
                    i, j = bad[0]
                    raise ModelError(
                        f"dynamics kernel jacobian: {name}[{i}, {j}] is {float(got[i, j]):.10g} at "
                        f"{_at(spec, x, u)}{where}, the dynamics' Jacobian gives "
                        f"{float(ref[i, j]):.10g}; it must be the Jacobian of the same dynamics, or "
                        "leave it out of the kernel")


def _check_functions(spec: ProblemSpec) -> None:
    tau = np.linspace(0.0, 1.0, _CHECK_NODES)
    X, U = default_guess_values(spec, tau)
    params = dict(spec.parameters)
    K = tau.size
    F = check_dynamics_output(_evaluate(spec.dynamics, "dynamics", spec, X, U, params), spec, K)
    bad = ~np.isfinite(F)
    if bad.any():
        i, k = np.argwhere(bad)[0]
        raise ModelError(
            f"dynamics: derivative of {spec.state_names[i]!r} is {F[i, k]} at the default guess "
            f"(node {k} of {K}); check for division by zero or log of a non-positive value, or "
            "tighten the bounds / give a guess"
        )
    if spec.dynamics_jacobian is not None:
        _check_jacobian(spec, X, U, params, K)
    if spec.dynamics_kernel is not None:
        _check_kernel(spec, X, U, params)
    for pc in spec.path_constraints:
        item = f"path constraint {pc.name!r}"
        g = _pointwise(_evaluate(pc.fun, item, spec, X, U, params), item, K)
        if not np.all(np.isfinite(g)):
            raise ModelError(f"{item}: value is not finite at the default guess ({g}); fix the "
                             "function or its domain")
    obj = spec.objective
    xf = {name: X[i, -1] for i, name in enumerate(spec.state_names)}
    from .spec import Namespace

    if obj.mayer is not None:
        try:
            val = obj.mayer(Namespace(xf), spec.final_time.guess, Namespace(params))
        except Exception as exc:
            raise ModelError(f"objective: the Mayer term raised {type(exc).__name__}: {exc}; it "
                             "takes (xf, tf, p) with xf.<state> the final values") from exc
        arr = _numeric(val, "objective: the Mayer term", "a finite scalar")
        if arr.ndim != 0 or not np.isfinite(arr.real):
            raise ModelError(f"objective: the Mayer term must return a finite scalar, got {val!r}")
    if obj.lagrange is not None:
        val = _pointwise(_evaluate(obj.lagrange, "objective lagrange", spec, X, U, params),
                         "objective: lagrange", K)
        if not np.all(np.isfinite(val)):
            raise ModelError("objective: lagrange integrand is not finite at the default guess")
    _check_differentiable(spec, X, U, params)


def _check_differentiable(spec: ProblemSpec, X, U, params) -> None:
    """Evaluate every function exactly as the solver differentiates it, at the default guess,
    so that a function that works on real node arrays but not under complex-step
    differentiation fails here, with its name, and not inside the solve."""
    from ..transcription.derivatives import FunctionEvaluator

    ev = FunctionEvaluator(spec, params)
    if spec.dynamics_jacobian is None:
        _differentiate(lambda: ev.dynamics_jacobian(X, U), "dynamics",
                       "; or give model.dynamics(fun, jacobian=...)")
    else:
        _differentiate(lambda: ev.dynamics_jacobian(X, U), "dynamics jacobian")
    for pc in spec.path_constraints:
        _differentiate(lambda: ev.pointwise_gradient(pc.fun, X, U),
                       f"path constraint {pc.name!r}")
    obj = spec.objective
    if obj.lagrange is not None:
        _differentiate(lambda: ev.pointwise_gradient(obj.lagrange, X, U), "objective lagrange")
    if obj.mayer is not None:
        _differentiate(lambda: ev.mayer_gradient(X[:, -1].astype(float),
                                                 float(spec.final_time.guess)),
                       "objective: the Mayer term", " (it receives xf.<state> and tf as complex "
                       "arrays of one entry per direction)")
