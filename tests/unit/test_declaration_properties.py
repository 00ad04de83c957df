"""Property-based tests of the declaration layer (hypothesis).

* Random VALID declarations (any number of states and controls, bounds, scales, boundary
  values inside the bounds, linear dynamics, a fixed or free final time, parameters, linear
  and path constraints) freeze without error, and the frozen spec keeps what was declared.
* Random INVALID declarations (a valid one with one rule broken, chosen at random) raise a
  subclass of :class:`scvx_reentry.ScvxError`, never anything else.
* Junk (None, strings, NaN, arrays, objects, ...) put into one argument of a valid
  declaration, of ``Options`` or of a ``Guess`` is either accepted or refused with a
  ScvxError; it never escapes as a bare ValueError, TypeError, IndexError or numpy error.

A declaration is drawn as a plain "recipe" (dicts and lists) and built by :func:`build`,
so that a mutation can change one entry of it.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import scvx_reentry as sr

SETTINGS = settings(max_examples=50, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
width = st.floats(1e-2, 1e3, allow_nan=False, allow_infinity=False)
positive = st.floats(1e-3, 1e4, allow_nan=False, allow_infinity=False)
unit = st.floats(0.0, 1.0, allow_nan=False, allow_infinity=False)


# --- valid recipes -----------------------------------------------------------------------------
@st.composite
def variable(draw, name: str, with_conditions: bool) -> dict:
    lo = draw(st.one_of(st.none(), finite))
    hi = draw(st.one_of(st.none(), width.map(lambda w: (0.0 if lo is None else lo) + w)))
    d = dict(name=name, bounds=(lo, hi))

    def inside(t):  # a point of the bounds: t in [0, 1] across them (20 wide if infinite)
        if lo is None:
            a = -10.0 if hi is None else hi - 20.0
        else:
            a = lo
        b = (a + 20.0) if hi is None else hi
        return min(max(a + t * (b - a), a), b)

    kinds = st.sampled_from(["scale", "pair", "none"])
    kind = draw(kinds)
    if kind == "scale":
        d["scale"] = draw(positive)
    elif kind == "pair":
        ref0 = draw(finite)
        d["scale"] = (ref0, ref0 + draw(width))
    if with_conditions:
        for end in ("initial", "final"):
            c = draw(st.sampled_from(["fixed", "interval", "free"]))
            if c == "fixed":
                d[end] = inside(draw(unit))
            elif c == "interval":
                t0, t1 = sorted((draw(unit), draw(unit)))
                d[end] = (inside(t0), inside(t1))
    if draw(st.booleans()):
        d["guess"] = (inside(draw(unit)), inside(draw(unit)))
    return d


@st.composite
def recipes(draw) -> dict:
    n = draw(st.integers(1, 4))
    m = draw(st.integers(1, 3))
    states = [draw(variable(f"x{i}", True)) for i in range(n)]
    controls = [draw(variable(f"u{k}", False)) for k in range(m)]
    coef = st.floats(-2.0, 2.0, allow_nan=False)
    A = [[draw(coef) for _ in range(n)] for _ in range(n)]
    B = [[draw(coef) for _ in range(m)] for _ in range(n)]
    params = {f"p{j}": draw(finite) for j in range(draw(st.integers(0, 2)))}
    if draw(st.booleans()):
        tf = dict(fixed=draw(positive))
    else:
        lo = draw(positive)
        tf = dict(bounds=(lo, lo + draw(width)))
        if draw(st.booleans()):
            tf["guess"] = lo + draw(unit) * (tf["bounds"][1] - lo)
    objective = draw(st.sampled_from(["tf", "state", "lagrange", "mayer"]))
    r = dict(name="random", states=states, controls=controls, A=A, B=B, params=params,
             final_time=tf, objective=objective, path=[], linear=[])
    if draw(st.booleans()):
        r["path"].append(dict(name="limit", state=0, upper=draw(finite)))
    if draw(st.booleans()):
        r["linear"].append(dict(name="combo", coefficients={"x0": 1.0, "u0": draw(coef)}))
    return r


def linear_dynamics(names, controls, A, B):
    def f(s, c, p):
        out = {}
        for i, k in enumerate(names):
            d = 0.0 * s[names[0]]
            for j, q in enumerate(names):
                d = d + A[i][j] * s[q]
            for j, q in enumerate(controls):
                d = d + B[i][j] * c[q]
            out[k] = d
        return out
    return f


def _linear_limits(model: sr.Model, coefs: dict) -> tuple[float | None, float]:
    """An upper limit every box point below which exists (so the constraint is feasible)."""
    lo = 0.0
    declared = {v["name"]: v for v in model._states + model._controls}
    for k, a in (coefs.items() if isinstance(coefs, dict) else ()):
        if k in declared and isinstance(a, float) and a:  # else: the library refuses it
            lo += min(a * declared[k]["lower"], a * declared[k]["upper"])
    return None, (lo + 1.0 if math.isfinite(lo) else 0.0)


def build(r: dict) -> sr.Model:
    m = sr.Model(r["name"])
    for d in r["states"]:
        m.state(d["name"], **{k: v for k, v in d.items() if k != "name"})
    for d in r["controls"]:
        m.control(d["name"], **{k: v for k, v in d.items() if k != "name"})
    for k, v in r["params"].items():
        m.parameter(k, v)
    m.final_time(**r["final_time"])
    names = [d["name"] for d in r["states"]]
    cnames = [d["name"] for d in r["controls"]]
    dyn = r.get("dynamics", None)
    m.dynamics(linear_dynamics(names, cnames, r["A"], r["B"]) if dyn is None else dyn)
    for pc in r["path"]:
        kw = {k: v for k, v in pc.items() if k not in ("name", "state", "fun")}
        fun = pc.get("fun", None)
        if fun is None:
            fun = lambda s, c, p, _k=names[pc["state"]]: s[_k]  # noqa: E731
        m.path_constraint(pc["name"], fun, **kw)
    for lc in r["linear"]:
        limits = lc.get("limits", None)
        lower, upper = _linear_limits(m, lc["coefficients"]) if limits is None else limits
        m.linear_constraint(lc["name"], lc["coefficients"], lower=lower, upper=upper)
    obj = r["objective"]
    if not isinstance(obj, str) or obj not in ("tf", "state", "lagrange", "mayer"):
        if obj is not None:
            m.minimize(obj)
    elif obj == "tf":
        m.minimize(m.tf)
    elif obj == "state":
        m.maximize(sr.Symbol("state", names[0]))
    elif obj == "lagrange":
        m.minimize(lagrange=lambda s, c, p: sum(c[k] ** 2 for k in cnames))
    else:
        m.minimize(lambda xf, tf, p: tf + 0.5 * xf[names[-1]] ** 2)
    return m


@SETTINGS
@given(recipes())
def test_valid_declarations_freeze(r):
    spec = build(r).freeze()
    assert spec.n == len(r["states"]) and spec.m == len(r["controls"])
    for v in spec.states + spec.controls:
        assert v.lower <= v.upper and v.scale > 0 and math.isfinite(v.scale)
        for b in (v.initial, v.final):
            if b.kind != "free":
                assert v.lower <= b.lower <= b.upper <= v.upper
    ft = spec.final_time
    assert 0 < ft.lower <= ft.guess <= ft.upper
    assert dict(spec.parameters) == r["params"]


# --- one rule broken ---------------------------------------------------------------------------
def _set(path, value):
    """A mutation that sets one entry of the recipe (``path`` a tuple of keys/indices)."""
    def mutate(r):
        obj = r
        for k in path[:-1]:
            obj = obj[k]
        obj[path[-1]] = value
    return mutate


def _state_bounds(lo, hi, **extra):
    def mutate(r):
        r["states"][0].update(bounds=(lo, hi), **extra)
    return mutate


MUTATIONS = {
    "duplicate name": lambda r: r["controls"][0].update(name=r["states"][0]["name"]),
    "duplicate parameter": lambda r: r["params"].update({r["states"][-1]["name"]: 1.0}),
    "name not an identifier": _set(("states", 0, "name"), "2x"),
    "name with a dash": _set(("controls", 0, "name"), "u-1"),
    "keyword name": _set(("states", 0, "name"), "class"),
    "reserved name t": _set(("states", 0, "name"), "t"),
    "reserved name tf": _set(("controls", 0, "name"), "tf"),
    "non-string name": _set(("states", 0, "name"), 7),
    "bounds reversed": _state_bounds(5.0, 1.0),
    "bound NaN": _state_bounds(0.0, math.nan),
    "lower bound +inf": _state_bounds(math.inf, None),
    "bounds not a pair": _set(("states", 0, "bounds"), 3.0),
    "initial outside bounds": _state_bounds(0.0, 1.0, initial=2.0),
    "final outside bounds": _state_bounds(0.0, 1.0, final=-0.5),
    "final interval outside": _state_bounds(0.0, 1.0, final=(3.0, 4.0)),
    "initial infinite": _set(("states", 0, "initial"), math.inf),
    "scale zero": _set(("states", 0, "scale"), 0.0),
    "scale negative": _set(("controls", 0, "scale"), -1.0),
    "scale infinite": _set(("states", 0, "scale"), math.inf),
    "scale NaN": _set(("controls", 0, "scale"), math.nan),
    "scale pair equal": _set(("states", 0, "scale"), (2.0, 2.0)),
    "guess NaN": _set(("states", 0, "guess"), (0.0, math.nan)),
    "guess of three values": _set(("controls", 0, "guess"), (0.0, 1.0, 2.0)),
    "final time fixed and bounds": _set(("final_time",), dict(fixed=2.0, bounds=(1.0, 3.0))),
    "final time neither": _set(("final_time",), dict()),
    "final time fixed non-positive": _set(("final_time",), dict(fixed=0.0)),
    "final time lower bound zero": _set(("final_time",), dict(bounds=(0.0, 3.0))),
    "final time unbounded": _set(("final_time",), dict(bounds=(1.0, math.inf))),
    "final time guess outside": _set(("final_time",), dict(bounds=(1.0, 3.0), guess=5.0)),
    "final time equal bounds": _set(("final_time",), dict(bounds=(2.0, 2.0))),
    "dynamics omits a state": lambda r: r.update(dynamics=lambda s, c, p: {}),
    "dynamics unknown name": lambda r: r.update(dynamics=_extra_name(r)),
    "dynamics wrong shape": lambda r: r.update(dynamics=_each(r, lambda s, c, p: np.ones(3))),
    "dynamics NaN": lambda r: r.update(dynamics=_each(r, lambda s, c, p: np.nan * s[_first(r)])),
    "dynamics inf": lambda r: r.update(
        dynamics=_each(r, lambda s, c, p: 1.0 / (0.0 * s[_first(r)]))),
    "dynamics non-numeric": lambda r: r.update(dynamics=_each(r, lambda s, c, p: "fast")),
    "dynamics not a dict": lambda r: r.update(dynamics=lambda s, c, p: [0.0]),
    "dynamics raises": lambda r: r.update(dynamics=lambda s, c, p: {"x0": s.nothing}),
    "dynamics not callable": lambda r: r.update(dynamics="f"),
    "dynamics not complex-step safe": lambda r: r.update(
        dynamics=_each(r, lambda s, c, p: np.arctan2(s[_first(r)], 2.0))),
    "path constraint not finite": lambda r: r["path"].append(
        dict(name="bad", state=0, upper=1.0, fun=lambda s, c, p: np.nan * s[_first(r)])),
    "path constraint without limit": lambda r: r["path"].append(dict(name="bad", state=0)),
    "path constraint limits reversed": lambda r: r["path"].append(
        dict(name="bad", state=0, lower=2.0, upper=1.0)),
    "path constraint not callable": lambda r: r["path"].append(
        dict(name="bad", state=0, upper=1.0, fun=3.0)),
    "path constraint wrong shape": lambda r: r["path"].append(
        dict(name="bad", state=0, upper=1.0, fun=lambda s, c, p: np.ones(2))),
    "linear constraint unknown variable": lambda r: r["linear"].append(
        dict(name="bad", coefficients={"nope": 1.0}, limits=(None, 1.0))),
    "linear constraint outside bounds": lambda r: (
        _state_bounds(0.0, 1.0)(r), r["linear"].append(
            dict(name="bad", coefficients={"x0": 1.0}, limits=(5.0, None)))),
    "linear constraint empty": lambda r: r["linear"].append(dict(name="bad", coefficients={})),
    "objective unknown state": _set(("objective",), sr.Symbol("state", "nowhere")),
    "objective a control": _set(("objective",), sr.Symbol("control", "u0")),
    "objective a string": _set(("objective",), "x0"),
    "objective missing": _set(("objective",), None),
    "objective mayer not finite": _set(("objective",), lambda xf, tf, p: np.nan),
}


def _first(r):
    return r["states"][0]["name"]


def _each(r, value):
    names = [d["name"] for d in r["states"]]
    return lambda s, c, p: {k: value(s, c, p) for k in names}


def _extra_name(r):
    base = linear_dynamics([d["name"] for d in r["states"]], [d["name"] for d in r["controls"]],
                           r["A"], r["B"])
    return lambda s, c, p: {**base(s, c, p), "stowaway": 0.0}


@pytest.mark.parametrize("rule", sorted(MUTATIONS))
@settings(SETTINGS, max_examples=6)
@given(r=recipes())
def test_one_broken_rule_raises_a_library_error(r, rule):
    r = copy.deepcopy(r)
    MUTATIONS[rule](r)
    with pytest.raises(sr.ScvxError):
        build(r).freeze()


# --- junk in one argument ----------------------------------------------------------------------
JUNK = st.sampled_from([
    None, "abc", "", b"x", [], [1.0], (1.0, 2.0, 3.0), {}, {"a": 1}, object(), math.nan,
    math.inf, -math.inf, -1.0, 0.0, 1e300, 1j, True, np.array([1.0, 2.0]), np.float32(2.0),
    np.int64(3), np.bool_(True), lambda *a: None,
])

SLOTS = [
    ("states", 0, "name"), ("states", 0, "bounds"), ("states", 0, "initial"),
    ("states", 0, "final"), ("states", 0, "scale"), ("states", 0, "guess"),
    ("states", 0, "units"), ("controls", 0, "bounds"), ("controls", 0, "scale"),
    ("controls", 0, "guess"), ("final_time", "fixed"), ("final_time", "bounds"),
    ("final_time", "guess"), ("final_time", "scale"), ("objective",), ("dynamics",),
    ("params", "p0"), ("path", 0, "upper"), ("path", 0, "lower"), ("path", 0, "scale"),
    ("path", 0, "conservative"), ("path", 0, "units"), ("path", 0, "fun"),
    ("linear", 0, "coefficients"), ("linear", 0, "limits"),
]


@SETTINGS
@given(recipes(), st.sampled_from(SLOTS), JUNK)
def test_junk_in_a_declaration_is_accepted_or_refused_by_the_library(r, slot, junk):
    r = copy.deepcopy(r)
    if slot[0] == "path" and not r["path"]:
        r["path"].append(dict(name="limit", state=0, upper=1.0))
    if slot[0] == "linear" and not r["linear"]:
        r["linear"].append(dict(name="combo", coefficients={"x0": 1.0}))
    if slot[0] == "linear" and slot[-1] == "limits" and not (
            isinstance(junk, tuple) and len(junk) == 2):
        junk = (junk, None)
    _set(slot, junk)(r)
    try:
        build(r).freeze()
    except sr.ScvxError:
        pass


OPTION_NAMES = sorted(f.name for f in __import__("dataclasses").fields(sr.Options))


@SETTINGS
@given(st.sampled_from(OPTION_NAMES), JUNK)
def test_junk_option_is_accepted_or_refused_by_the_library(name, junk):
    try:
        opts = sr.Options(**{name: junk})
    except sr.OptionsError:
        return
    # accepted values are stored as plain Python values (the solution file is JSON)
    value = getattr(opts, name)
    assert not isinstance(value, np.generic)


@SETTINGS
@given(st.sampled_from(["t", "states", "controls", "state", "control"]), JUNK)
def test_junk_guess_is_accepted_or_refused_by_the_library(where, junk):
    from scvx_reentry.model.guess import guess_on_grid

    spec = build(dict(name="g", states=[dict(name="x0", bounds=(0.0, 1.0), initial=0.0)],
                      controls=[dict(name="u0", bounds=(-1.0, 1.0))], A=[[0.0]], B=[[1.0]],
                      params={}, final_time=dict(bounds=(1.0, 2.0)), objective="tf",
                      path=[], linear=[])).freeze()
    t = np.linspace(0.0, 1.5, 4)
    kw = dict(t=t, states={}, controls={})
    if where in ("t", "states", "controls"):
        kw[where] = junk
    else:
        kw[where + "s"] = {where[0] + "0": junk}
    tau = np.linspace(0.0, 1.0, 5)
    try:
        X, U, tf = guess_on_grid(spec, tau, sr.Guess(**kw))
    except sr.GuessError:
        return
    assert np.all(np.isfinite(X)) and np.all(np.isfinite(U)) and 1.0 <= tf <= 2.0


@SETTINGS
@given(st.one_of(JUNK, st.dictionaries(st.sampled_from(["g", "k", "gravity"]), JUNK,
                                       max_size=2)))
def test_junk_parameter_overrides_are_accepted_or_refused_by_the_library(overrides):
    spec = build(dict(name="p", states=[dict(name="x0", initial=0.0)],
                      controls=[dict(name="u0", bounds=(-1.0, 1.0))], A=[[0.0]], B=[[1.0]],
                      params={"g": 9.81, "k": 1.0}, final_time=dict(fixed=1.0),
                      objective="tf", path=[], linear=[])).freeze()
    try:
        params = spec.merged_parameters(overrides)
    except sr.ScvxError:
        return
    assert set(params) == {"g", "k"}
    assert all(type(v) is float and math.isfinite(v) for v in params.values())
