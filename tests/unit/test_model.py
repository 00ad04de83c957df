"""Model declarations, validation at declaration and freeze time, the default guess rule
and the read-only views handed to user functions."""

from __future__ import annotations

import dataclasses
import io
import math

import numpy as np
import pytest

import scvx_reentry as sr
from scvx_reentry import ModelError, ModelTypeError
from scvx_reentry.model import Namespace, default_guess_values


def demo_model() -> sr.Model:
    m = sr.Model("demo")
    m.state("h", bounds=(0, 1e5), initial=8e4, final=(0, 100), units="m")
    m.state("V", bounds=(100, 8000), initial=7000, scale=1000, units="m/s")
    m.control("alpha", bounds=(-0.2, 0.8), units="rad")
    m.parameter("rho0", 1.225, units="kg/m3")
    m.final_time(bounds=(10, 2000))
    m.dynamics(lambda s, c, p: {"h": -0.1 * s.V,
                                "V": -p.rho0 * np.exp(-s.h / 7000) * s.V ** 2 * 1e-4})
    m.path_constraint("qdot", lambda s, c, p: s.V ** 3 * np.exp(-s.h / 7000) * 1e-6,
                      upper=500.0, units="W/cm2")
    m.linear_constraint("combo", {"alpha": 1.0, "h": 1e-5}, upper=1.5)
    m.maximize(sr.Symbol("state", "V"))
    return m


def small_model(**overrides) -> sr.Model:
    """A valid double integrator; ``overrides`` replace its dynamics/objective/path."""
    m = sr.Model("small")
    m.state("x", bounds=(0, 1), initial=0.0, final=1.0)
    m.state("v", bounds=(-5, 5), initial=0.0, final=0.0)
    m.control("u", bounds=(-10, 10))
    m.final_time(fixed=1.0)
    m.dynamics(overrides.get("dynamics", lambda s, c, p: {"x": s.v, "v": c.u}))
    if "path" in overrides:
        m.path_constraint("pc", overrides["path"], upper=1.0)
    m.minimize(overrides.get("mayer"), lagrange=overrides.get("lagrange", lambda s, c, p: c.u ** 2))
    return m


# --- declarations and display ----------------------------------------------------------------
def test_declarations_return_symbols():
    m = sr.Model("m")
    assert m.state("x", initial=0.0) == sr.Symbol("state", "x")
    assert m.control("u") == sr.Symbol("control", "u")
    assert m.parameter("k", 2.0) == sr.Symbol("parameter", "k")
    assert m.final_time(fixed=3.0) == m.tf == sr.Symbol("final_time", "tf")
    assert repr(m.tf) == "<final_time tf>"


def test_pprint_names_every_component():
    m = demo_model()
    buf = io.StringIO()
    m.pprint(file=buf)
    text = buf.getvalue()
    assert text == m.summary() + "\n"
    for word in ("Model 'demo'", "2 states", "h ", "V ", "m/s", "1 controls", "alpha", "rad",
                 "1 parameters", "rho0", "1.225", "kg/m3", "final time: free in [10, 2000]",
                 "dynamics: set (complex-step Jacobian)", "qdot", "[-inf, 500]",
                 "combo", "1*alpha + 1e-05*h <= 1.5", "objective: maximize <state V>",
                 "= 80000", "[0, 100]", "free", "1000 (0)", "scale 1 (-0.2)"):
        assert word in text, word


def test_freeze_builds_an_immutable_spec():
    spec = demo_model().freeze()
    assert spec.state_names == ("h", "V") and spec.control_names == ("alpha",)
    assert (spec.n, spec.m) == (2, 1)
    assert dict(spec.parameters) == {"rho0": 1.225}
    h, V = spec.states
    assert (h.lower, h.upper, h.scale, h.offset) == (0.0, 1e5, 1e5, 0.0)  # scale: bounds range
    assert (V.scale, V.offset) == (1000.0, 0.0)  # declared scale
    assert (h.initial.kind, h.initial.value) == ("fixed", 8e4)
    assert (h.final.kind, h.final.lower, h.final.upper) == ("interval", 0.0, 100.0)
    assert V.final.kind == "free"
    assert spec.objective.sense == -1 and spec.objective.scale == 1000.0
    assert spec.objective.description == "maximize V(t_f)"
    assert spec.units["V"] == "m/s"
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.name = "other"
    with pytest.raises(TypeError):
        spec.parameters["rho0"] = 1.0
    with pytest.raises(TypeError):
        spec.units["V"] = "km/s"


def test_spec_does_not_follow_later_changes_of_the_model():
    m = demo_model()
    spec = m.freeze()
    m.state("extra", initial=1.0)
    m.parameter("k", 3.0)
    m.dynamics(lambda s, c, p: {"h": -0.1 * s.V, "V": 0 * s.V, "extra": 0 * s.V})
    assert spec.state_names == ("h", "V") and "k" not in spec.parameters
    assert m.freeze().state_names == ("h", "V", "extra")


def test_scale_pair_sets_offset():
    m = small_model()
    m.state("T", bounds=(200, 400), scale=(300, 350), initial=300.0)
    m.dynamics(lambda s, c, p: {"x": s.v, "v": c.u, "T": 0 * s.T})
    T = m.freeze().states[2]
    assert (T.scale, T.offset) == (50.0, 300.0)


# --- bad declarations -------------------------------------------------------------------------
def _declare(action):
    m = sr.Model("bad")
    m.state("x", bounds=(0, 1))
    action(m)


@pytest.mark.parametrize("action, exc, match", [
    (lambda m: m.control("x"), ModelError, r"'x' is already used by a state"),
    (lambda m: m.parameter("x", 1.0), ModelError, r"already used"),
    (lambda m: m.state("2x"), ModelError, r"'2x' is not a valid identifier"),
    (lambda m: m.state("_y"), ModelError, r"not a valid identifier"),
    (lambda m: m.state("class"), ModelError, r"not a valid identifier"),
    (lambda m: m.state("a-b"), ModelError, r"not a valid identifier"),
    (lambda m: m.state(3), ModelTypeError, r"name must be a string"),
    (lambda m: m.state("y", bounds=(2, 1)), ModelError, r"lower bound 2 is above upper bound 1"),
    (lambda m: m.state("y", bounds=(0, float("nan"))), ModelError, r"is NaN"),
    (lambda m: m.state("y", bounds=5), ModelTypeError, r"bounds must be a pair"),
    (lambda m: m.state("y", bounds=("a", 1)), ModelTypeError, r"must be a number"),
    (lambda m: m.state("y", bounds=(0, 1), initial=5.0), ModelError,
     r"state 'y' initial condition: value 5 is outside the bounds \[0, 1\]"),
    (lambda m: m.state("y", bounds=(0, 1), final=-1.0), ModelError, r"final condition.*outside"),
    (lambda m: m.state("y", bounds=(0, 1), final=(2, 3)), ModelError, r"does not meet the bounds"),
    (lambda m: m.state("y", initial=math.inf), ModelError, r"must be finite"),
    (lambda m: m.state("y", scale=0.0), ModelError, r"scale must be a positive finite"),
    (lambda m: m.state("y", scale=-2.0), ModelError, r"scale must be a positive finite"),
    (lambda m: m.control("u", scale=(1.0, 1.0)), ModelError, r"ref != ref0"),
    (lambda m: m.state("y", guess=(1, 2, 3)), ModelTypeError, r"guess must be a number or a pair"),
    (lambda m: m.final_time(fixed=1.0, bounds=(0.5, 2.0)), ModelError,
     r"give either fixed=\.\.\. or bounds=\.\.\., not both"),
    (lambda m: m.final_time(), ModelError, r"give fixed=<t_f> or bounds"),
    (lambda m: m.final_time(fixed=-1.0), ModelError, r"positive and finite"),
    (lambda m: m.final_time(bounds=(0.0, 2.0)), ModelError, r"lower bound must be positive"),
    (lambda m: m.final_time(bounds=(1.0, math.inf)), ModelError, r"must both be finite"),
    (lambda m: m.final_time(bounds=(1.0, 2.0), guess=3.0), ModelError, r"guess 3 is outside"),
    (lambda m: m.dynamics("f"), ModelTypeError, r"dynamics must be callable"),
    (lambda m: m.path_constraint("g", lambda s, c, p: s.x), ModelError, r"give upper=\.\.\."),
    (lambda m: m.linear_constraint("lc", {"z": 1.0}, upper=1.0), ModelError,
     r"'z' is not a declared state or control"),
    (lambda m: m.minimize(sr.Symbol("parameter", "k")), ModelError, r"is a parameter"),
    (lambda m: m.minimize(), ModelError, r"give a Mayer term, a Lagrange integrand, or both"),
    (lambda m: m.minimize("x"), ModelTypeError, r"mayer must be a state symbol"),
])
def test_bad_declaration_raises(action, exc, match):
    with pytest.raises(exc, match=match):
        _declare(action)


def test_objective_naming_a_control_raises():
    m = sr.Model("bad")
    u = m.control("u")
    with pytest.raises(ModelError, match=r"<control u> is a control; a Mayer term names a state"):
        m.minimize(u)


@pytest.mark.parametrize("overrides, exc, match", [
    (dict(dynamics=lambda s, c, p: {"x": s.v}), ModelError,
     r"dynamics returned no derivative for state\(s\) \['v'\]"),
    (dict(dynamics=lambda s, c, p: {"x": s.v, "v": c.u, "w": c.u}), ModelError,
     r"dynamics returned unknown name\(s\) \['w'\]"),
    (dict(dynamics=lambda s, c, p: [s.v, c.u]), ModelTypeError, r"must return a dict"),
    (dict(dynamics=lambda s, c, p: {"x": s.v, "v": np.sqrt(s.x - 5.0)}), ModelError,
     r"derivative of 'v' is nan at the default guess \(node 0 of 7\)"),
    (dict(dynamics=lambda s, c, p: {"x": s.v, "v": 1.0 / s.x}), ModelError,
     r"derivative of 'v' is inf at the default guess"),
    (dict(dynamics=lambda s, c, p: {"x": s.v, "v": c.u[:3]}), ModelError,
     r"derivative of 'v' has shape \(3,\)"),
    (dict(dynamics=lambda s, c, p: {"x": s.v, "v": c.thrust}), ModelError,
     r"dynamics raised AttributeError.*no variable named 'thrust'"),
    (dict(path=lambda s, c, p: np.log(s.x)), ModelError,
     r"path constraint 'pc': value is not finite at the default guess"),
    (dict(path=lambda s, c, p: np.ones(4)), ModelError, r"returned shape \(4,\)"),
    (dict(mayer=lambda xf, tf, p: np.array([xf.x, xf.v])), ModelError,
     r"Mayer term must return a finite scalar"),
    (dict(mayer=lambda xf, tf, p: xf.speed), ModelError, r"the Mayer term raised AttributeError"),
    (dict(lagrange=lambda s, c, p: c.u / s.x * 0.0), ModelError,
     r"lagrange integrand is not finite"),
])
def test_bad_functions_raise_at_freeze(overrides, exc, match):
    m = small_model(**overrides)
    with pytest.raises(exc, match=match):
        m.freeze()


@pytest.mark.parametrize("builder, match", [
    (lambda m: None, r"has no states"),
    (lambda m: m.state("x"), r"has no controls"),
    (lambda m: (m.state("x"), m.control("u")), r"final time not declared"),
    (lambda m: (m.state("x"), m.control("u"), m.final_time(fixed=1.0)), r"dynamics not set"),
    (lambda m: (m.state("x"), m.control("u"), m.final_time(fixed=1.0),
                m.dynamics(lambda s, c, p: {"x": c.u})), r"no objective"),
])
def test_incomplete_model_raises_at_freeze(builder, match):
    m = sr.Model("incomplete")
    builder(m)
    with pytest.raises(ModelError, match=match):
        m.freeze()


@pytest.mark.parametrize("nodes, exc", [(2, ModelError), (0, ModelError), (3.0, ModelError),
                                        (True, ModelError)])
def test_solve_rejects_too_few_nodes(nodes, exc):
    with pytest.raises(exc, match=r"nodes"):
        sr.solve(small_model(), nodes=nodes)


def test_solve_rejects_undeclared_parameter():
    with pytest.raises(ModelError, match=r"parameter 'g' is not declared in model 'small'"):
        sr.solve(small_model(), nodes=5, parameters={"g": 9.81})


def test_model_errors_are_value_and_type_errors():
    assert issubclass(ModelError, ValueError) and issubclass(ModelError, sr.ScvxError)
    assert issubclass(ModelTypeError, TypeError) and issubclass(ModelTypeError, sr.ScvxError)


# --- the default guess rule ---------------------------------------------------------------------
def test_default_guess_rule():
    m = sr.Model("guess")
    m.state("fixed_fixed", initial=0.0, final=10.0)            # linear between the values
    m.state("interval_end", bounds=(0, 1e5), initial=8e4, final=(0, 100))  # midpoint 50
    m.state("free_end_finite", bounds=(100, 8000), initial=7000)  # free end: middle of bounds
    m.state("free_end_infinite", bounds=(0, None), initial=3.0)   # free end: stays level
    m.state("free_start_finite", bounds=(-4, 2), final=1.0)       # free start: middle of bounds
    m.state("both_free_finite", bounds=(-4, 2))                   # middle of bounds
    m.state("both_free_lower", bounds=(5, None))                  # the finite bound
    m.state("both_free_upper", bounds=(None, -5))
    m.state("both_free_none")                                     # 0
    m.state("declared_const", bounds=(0, 10), initial=1.0, guess=2.5)
    m.state("declared_pair", bounds=(0, 10), initial=1.0, guess=(1.0, 4.0))
    m.state("declared_clipped", bounds=(0, 10), guess=(-5.0, 20.0))  # clipped to the bounds
    m.control("u", bounds=(-0.2, 0.8))                           # controls: middle of bounds
    m.control("w")                                               # 0
    m.control("w_guess", guess=(1.0, -1.0))
    m.final_time(fixed=1.0)
    m.dynamics(lambda s, c, p: {k: 0.0 * c.u for k in s.keys()})
    m.minimize(m.tf)
    spec = m.freeze()
    tau = np.linspace(0.0, 1.0, 5)
    X, U = default_guess_values(spec, tau)
    assert X.shape == (12, 5) and U.shape == (3, 5)
    expected = {
        "fixed_fixed": 10.0 * tau,
        "interval_end": 8e4 + (50.0 - 8e4) * tau,
        "free_end_finite": 7000 + (4050.0 - 7000) * tau,
        "free_end_infinite": np.full(5, 3.0),
        "free_start_finite": -1.0 + 2.0 * tau,
        "both_free_finite": np.full(5, -1.0),
        "both_free_lower": np.full(5, 5.0),
        "both_free_upper": np.full(5, -5.0),
        "both_free_none": np.zeros(5),
        "declared_const": np.full(5, 2.5),
        "declared_pair": 1.0 + 3.0 * tau,
        "declared_clipped": np.clip(-5.0 + 25.0 * tau, 0, 10),
    }
    for i, name in enumerate(spec.state_names):
        np.testing.assert_allclose(X[i], expected[name], rtol=1e-15, err_msg=name)
    np.testing.assert_allclose(U[0], np.full(5, 0.3), rtol=1e-15)
    np.testing.assert_array_equal(U[1], np.zeros(5))
    np.testing.assert_allclose(U[2], 1.0 - 2.0 * tau, rtol=1e-15)


def test_default_final_time_guess_is_middle_of_bounds():
    m = small_model()
    m.final_time(bounds=(2.0, 6.0))
    assert m.freeze().final_time.guess == 4.0
    m.final_time(fixed=2.5)
    ft = m.freeze().final_time
    assert (ft.fixed, ft.lower, ft.upper, ft.guess) == (True, 2.5, 2.5, 2.5)


# --- read-only views ------------------------------------------------------------------------------
def test_namespace_is_read_only():
    ns = Namespace({"x": np.arange(3.0)})
    np.testing.assert_array_equal(ns.x, ns["x"])
    assert "x" in ns and "y" not in ns and list(ns.keys()) == ["x"]
    with pytest.raises(AttributeError, match="read-only"):
        ns.x = np.zeros(3)
    with pytest.raises(AttributeError, match="read-only"):
        ns.y = 1.0
    with pytest.raises(AttributeError, match="read-only"):
        del ns.x
    with pytest.raises(AttributeError, match=r"no variable named 'y'; available: \['x'\]"):
        ns.y  # noqa: B018
    with pytest.raises(TypeError):
        ns["x"] = 1.0


def test_user_function_cannot_assign_into_the_namespace():
    def dyn(s, c, p):
        s.x = 0.0
        return {"x": s.v, "v": c.u}

    with pytest.raises(ModelError, match=r"dynamics raised AttributeError: Namespace is read-only"):
        small_model(dynamics=dyn).freeze()


def test_namespace_copies_its_mapping():
    d = {"x": 1.0}
    ns = Namespace(d)
    d["x"] = 2.0
    d["y"] = 3.0
    assert ns.x == 1.0 and "y" not in ns


def test_objective_naming_an_undeclared_state_raises_model_error():
    other = sr.Model("other")
    zz = other.state("zz")
    m = small_model()
    m.minimize(zz)
    with pytest.raises(ModelError, match=r"objective.*'zz'"):
        m.freeze()
