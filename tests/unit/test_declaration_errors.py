"""Every bad declaration raises the library's own exception, with a message that names the
item, states the rule and suggests a fix (issue 5, "Reliability").

Each case builds on the brachistochrone of docs/quickstart.md and breaks one rule. Errors
are raised where the information is first complete: at the declaration call (names,
bounds, boundary values, scales, the final time), at ``freeze()`` (user functions, checked
at the default guess, also under complex-step differentiation), or by ``solve`` before
any subproblem is built (nodes, options, guess, parameter overrides).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import scvx_reentry as sr
from problems.brachistochrone import brachistochrone
from problems.brachistochrone import dynamics as _dynamics
from scvx_reentry import GuessError, ModelError, ModelTypeError, OptionsError


def _with_dynamics(fun, **kw):
    def action(m):
        m.dynamics(fun, **kw)
        m.freeze()
    return action


def _freeze_after(change):
    def action(m):
        change(m)
        m.freeze()
    return action


def _solve(**kw):
    # every case below fails before a subproblem is built, so this is fast
    return lambda m: sr.solve(m, nodes=kw.pop("nodes", 11), **kw)


_T3 = np.array([0.0, 1.0, 2.0])

CASES = [
    # --- names ---------------------------------------------------------------------------
    pytest.param(lambda m: m.state("x"), ModelError,
                 r"state name 'x' is already used by a state; names must be unique",
                 id="duplicate-state"),
    pytest.param(lambda m: m.path_constraint("theta", lambda s, c, p: s.v, upper=1.0), ModelError,
                 r"path constraint name 'theta' is already used by a control",
                 id="duplicate-across-kinds"),
    pytest.param(lambda m: m.state("2x"), ModelError,
                 r"state name '2x' is not a valid identifier; use letters, digits and underscores",
                 id="name-not-identifier"),
    pytest.param(lambda m: m.control("lambda"), ModelError, r"'lambda' is not a valid identifier",
                 id="name-keyword"),
    pytest.param(lambda m: m.state("t"), ModelError,
                 r"state name 't' is reserved: sol\['t'\] and sol\['time'\] are the node times"
                 r".*choose another name, e.g. 't_state'", id="name-reserved-t"),
    pytest.param(lambda m: m.parameter("tf", 1.0), ModelError,
                 r"parameter name 'tf' is reserved.*'tf' names the final time",
                 id="name-reserved-tf"),
    pytest.param(lambda m: m.state(3), ModelTypeError, r"state name must be a string, got 3",
                 id="name-not-string"),
    # --- dynamics (checked at freeze, at the default guess) --------------------------------
    pytest.param(_with_dynamics(lambda s, c, p: {"x": s.v, "y": s.v}), ModelError,
                 r"dynamics returned no derivative for state\(s\) \['v'\]; return one entry per "
                 r"declared state", id="dynamics-omits-state"),
    pytest.param(_with_dynamics(lambda s, c, p: {**_dynamics(s, c, p), "w": s.v}), ModelError,
                 r"dynamics returned unknown name\(s\) \['w'\]; declared states: \['x', 'y', 'v'\]",
                 id="dynamics-unknown-name"),
    pytest.param(_with_dynamics(lambda s, c, p: {**_dynamics(s, c, p), "v": c.theta[:3]}),
                 ModelError, r"derivative of 'v' has shape \(3,\), expected \(7,\) or a scalar",
                 id="dynamics-wrong-shape"),
    pytest.param(_with_dynamics(lambda s, c, p: {**_dynamics(s, c, p), "x": None}),
                 ModelTypeError,
                 r"dynamics: derivative of 'x' returned NoneType None, not a number",
                 id="dynamics-non-numeric"),
    pytest.param(_with_dynamics(lambda s, c, p: [s.v, s.v, c.theta]), ModelTypeError,
                 r"dynamics must return a dict \{state_name: derivative\}, got list",
                 id="dynamics-not-a-dict"),
    pytest.param(_with_dynamics(lambda s, c, p: {**_dynamics(s, c, p), "v": np.sqrt(s.y - 1.0)}),
                 ModelError, r"derivative of 'v' is nan at the default guess \(node 0 of 7\); "
                 r"check for division by zero", id="dynamics-nan-at-guess"),
    pytest.param(_with_dynamics(lambda s, c, p: {**_dynamics(s, c, p), "x": s.v / s.x}),
                 ModelError, r"derivative of 'x' is (nan|inf) at the default guess",
                 id="dynamics-inf-at-guess"),
    pytest.param(_with_dynamics(lambda s, c, p: {
                     **_dynamics(s, c, p), "v": p.g * np.cos(np.arctan2(c.theta, 1.0 + s.x))}),
                 ModelError, r"dynamics raised TypeError: .*arctan2.* under complex-step "
                 r"differentiation.*or give model.dynamics\(fun, jacobian=\.\.\.\)",
                 id="dynamics-not-complex-step-safe"),
    pytest.param(_with_dynamics(_dynamics, jacobian=lambda s, c, p: (np.zeros((3, 3)),
                                                                     np.zeros((3, 1, 7)))),
                 ModelError, r"dynamics jacobian: A has shape \(3, 3\), expected \(3, 3, 7\)",
                 id="jacobian-wrong-shape"),
    pytest.param(_with_dynamics(_dynamics, jacobian=lambda s, c, p: np.zeros((3, 3, 7))),
                 ModelTypeError, r"dynamics jacobian must return a pair \(A, B\)",
                 id="jacobian-not-a-pair"),
    pytest.param(lambda m: m.dynamics("f"), ModelTypeError, r"dynamics must be callable, got str",
                 id="dynamics-not-callable"),
    # --- guesses declared with the variables -----------------------------------------------
    pytest.param(lambda m: m.state("z", guess=math.nan), ModelError,
                 r"state 'z': guess is NaN; give a finite number", id="declared-guess-nan"),
    pytest.param(lambda m: m.control("w", guess=(0.0, math.inf)), ModelError,
                 r"control 'w': guess must be finite, got inf", id="declared-guess-inf"),
    # --- bounds and boundary values --------------------------------------------------------
    pytest.param(lambda m: m.state("z", bounds=(2, 1)), ModelError,
                 r"state 'z': lower bound 2 is above upper bound 1; swap them",
                 id="bounds-reversed"),
    pytest.param(lambda m: m.state("z", bounds=(math.inf, math.inf)), ModelError,
                 r"state 'z': lower bound is \+inf, which no value satisfies",
                 id="bounds-lower-inf"),
    pytest.param(lambda m: m.control("w", bounds=(0, math.nan)), ModelError,
                 r"control 'w': upper bound is NaN; give a number, or None / \+-inf for no bound",
                 id="bounds-nan"),
    pytest.param(lambda m: m.state("z", bounds=(0, 1), initial=5.0), ModelError,
                 r"state 'z' initial condition: value 5 is outside the bounds \[0, 1\]; widen the "
                 r"bounds or correct the value", id="initial-outside-bounds"),
    pytest.param(lambda m: m.state("z", bounds=(0, 1), final=-1.0), ModelError,
                 r"state 'z' final condition: value -1 is outside the bounds \[0, 1\]",
                 id="final-outside-bounds"),
    pytest.param(lambda m: m.state("z", bounds=(0, 1), final=(2, 3)), ModelError,
                 r"final condition: interval \[2, 3\] does not meet the bounds \[0, 1\]",
                 id="final-interval-outside-bounds"),
    pytest.param(lambda m: m.state("z", initial=math.inf), ModelError,
                 r"initial condition: a fixed boundary value must be finite, got inf",
                 id="initial-infinite"),
    # --- scales ------------------------------------------------------------------------------
    pytest.param(lambda m: m.state("z", scale=0.0), ModelError,
                 r"state 'z': scale must be a positive finite reference magnitude, got 0.0; use a "
                 r"typical size", id="scale-zero"),
    pytest.param(lambda m: m.state("z", scale=-3.0), ModelError, r"scale must be a positive finite",
                 id="scale-negative"),
    pytest.param(lambda m: m.control("w", scale=math.inf), ModelError,
                 r"control 'w': scale must be a positive finite", id="scale-infinite"),
    pytest.param(lambda m: m.state("z", scale=math.nan), ModelError,
                 r"state 'z': scale is NaN; give a finite number", id="scale-nan"),
    pytest.param(lambda m: m.state("z", scale=(1.0, 1.0)), ModelError,
                 r"scale pair \(1.0, 1.0\) must be finite with ref != ref0",
                 id="scale-pair-degenerate"),
    pytest.param(lambda m: m.minimize(m.tf, scale=0), ModelError,
                 r"objective: scale must be a positive finite", id="objective-scale-zero"),
    # --- final time ----------------------------------------------------------------------------
    pytest.param(lambda m: m.final_time(fixed=2.0, bounds=(1.0, 3.0)), ModelError,
                 r"final time: give either fixed=\.\.\. or bounds=\.\.\., not both",
                 id="final-time-fixed-and-bounds"),
    pytest.param(lambda m: m.final_time(fixed=2.0, guess=3.0), ModelError,
                 r"final time: guess 3 is outside \[2, 2\]; a fixed final time is its own guess",
                 id="final-time-fixed-other-guess"),
    pytest.param(lambda m: m.final_time(bounds=(0.1, 10), guess=20.0), ModelError,
                 r"final time: guess 20 is outside \[0.1, 10\]; give a guess inside the bounds",
                 id="final-time-guess-outside"),
    pytest.param(lambda m: m.final_time(bounds=(0.0, 10)), ModelError,
                 r"final time: lower bound must be positive, got 0", id="final-time-nonpositive"),
    pytest.param(lambda m: m.final_time(fixed=math.nan), ModelError,
                 r"final time: fixed value is NaN; give a finite number", id="final-time-nan"),
    # --- grid ----------------------------------------------------------------------------------
    pytest.param(_solve(nodes=2), ModelError,
                 r"nodes = 2 is too few; the transcription needs N >= 3 nodes", id="nodes-2"),
    pytest.param(_solve(nodes=[0.0, 1.0]), ModelError,
                 r"nodes: an array of normalized times needs >= 3 entries", id="nodes-array-short"),
    # --- path and linear constraints -----------------------------------------------------------
    pytest.param(_freeze_after(lambda m: m.path_constraint("depth", lambda s, c, p: np.log(s.y),
                                                           upper=1.0)),
                 ModelError, r"path constraint 'depth': value is not finite at the default guess",
                 id="path-not-finite-at-guess"),
    pytest.param(_freeze_after(lambda m: m.path_constraint("depth", lambda s, c, p: None,
                                                           upper=1.0)),
                 ModelTypeError, r"path constraint 'depth' returned NoneType None, not a number",
                 id="path-non-numeric"),
    pytest.param(lambda m: m.path_constraint("depth", lambda s, c, p: s.y, lower=1.0, upper=0.0),
                 ModelError, r"path constraint 'depth': lower bound 1 is above upper bound 0",
                 id="path-limits-reversed"),
    pytest.param(lambda m: m.path_constraint("depth", lambda s, c, p: s.y), ModelError,
                 r"path constraint 'depth': give upper=\.\.\., lower=\.\.\. or both",
                 id="path-no-limit"),
    pytest.param(lambda m: m.linear_constraint("wall", {"q": 1.0}, lower=0.0), ModelError,
                 r"linear constraint 'wall': 'q' is not a declared state or control",
                 id="linear-unknown-variable"),
    pytest.param(lambda m: m.linear_constraint("wall", {"x": 1.0, "y": 1.0}, lower=25.0),
                 ModelError, r"linear constraint 'wall': 1\*x \+ 1\*y can only take values in "
                 r"\[-20, 20\] within the bounds of \['x', 'y'\], which does not meet \[25, inf\]",
                 id="linear-outside-bounds"),
    pytest.param(lambda m: m.linear_constraint("wall", [("x", 1.0)], lower=0.0), ModelTypeError,
                 r"coefficients must be a mapping \{variable name: coefficient\}, got list",
                 id="linear-not-a-mapping"),
    # --- objective -----------------------------------------------------------------------------
    pytest.param(_freeze_after(lambda m: m.minimize(sr.Model("other").state("zz"))), ModelError,
                 r"objective: state 'zz' is not declared in model 'brachistochrone'; declared "
                 r"states: \['x', 'y', 'v'\]", id="objective-unknown-state"),
    pytest.param(lambda m: m.minimize("x"), ModelTypeError,
                 r"objective: mayer must be a state symbol, model.tf or a callable, got 'x'",
                 id="objective-non-symbol"),
    pytest.param(lambda m: m.maximize(sr.Symbol("control", "theta")), ModelError,
                 r"<control theta> is a control; a Mayer term names a state",
                 id="objective-control"),
    pytest.param(lambda m: m.minimize(sr.Symbol("final_time", "t_end")), ModelError,
                 r"<final_time t_end> is not this library's final-time symbol; use model.tf",
                 id="objective-foreign-final-time"),
    pytest.param(_freeze_after(lambda m: m.minimize(lambda xf, tf, p: "fast")), ModelTypeError,
                 r"objective: the Mayer term returned str 'fast', not a number",
                 id="objective-mayer-non-numeric"),
    pytest.param(_freeze_after(lambda m: m.minimize(lambda xf, tf, p: float(tf))), ModelError,
                 r"objective: the Mayer term raised TypeError.*under complex-step differentiation",
                 id="objective-mayer-not-complex-step-safe"),
    pytest.param(_freeze_after(lambda m: m.minimize(lagrange=lambda s, c, p: np.log(s.y - 1))),
                 ModelError, r"objective: lagrange integrand is not finite at the default guess",
                 id="objective-lagrange-not-finite"),
    # --- options -------------------------------------------------------------------------------
    pytest.param(_solve(rho1=0.9), OptionsError,
                 r"option rho0 = 0.0: thresholds must increase: rho0 < rho1 < rho2 <= 1 "
                 r"\(got 0.0, 0.9, 0.7\)", id="options-rho-not-increasing"),
    pytest.param(_solve(radius_initial=-1.0), OptionsError,
                 r"option radius_initial = -1.0: must be a positive finite number",
                 id="options-negative-radius"),
    pytest.param(_solve(weight_margin=1.0), OptionsError,
                 r"option weight_margin = 1.0: must be a finite number > 1; e.g. 3.0",
                 id="options-weight-margin"),
    pytest.param(_solve(weight_floor=0.0), OptionsError,
                 r"option weight_floor = 0.0: must be a number in \(0, 1\]",
                 id="options-weight-floor"),
    pytest.param(_solve(correction_progress=1.0), OptionsError,
                 r"option correction_progress = 1.0: must be a number in \[0, 1\)",
                 id="options-correction-progress"),
    pytest.param(_solve(coarsest_nodes=2), OptionsError,
                 r"option coarsest_nodes = 2: must be an integer >= 3", id="options-coarsest"),
    pytest.param(lambda m: sr.Options(max_iter=10), OptionsError,
                 r"unknown option\(s\) \['max_iter'\]; known options: \[", id="options-unknown"),
    pytest.param(_solve(max_iter=10), OptionsError, r"unknown option\(s\) \['max_iter'\]",
                 id="options-unknown-in-solve"),
    pytest.param(_solve(max_iterations=2.5), OptionsError,
                 r"option max_iterations = 2.5: must be an integer >= 1", id="options-non-integer"),
    pytest.param(lambda m: sr.Options(tol_step=True), OptionsError,
                 r"option tol_step = True: must be a real number; e.g. tol_step=1e-07 \(the "
                 r"default\)", id="options-bool-for-number"),
    pytest.param(lambda m: sr.Options(verbose="yes"), OptionsError,
                 r"option verbose = 'yes': must be True or False", id="options-non-bool"),
    pytest.param(lambda m: sr.Options(clarabel={"max_iters": 50}), OptionsError,
                 r"option clarabel: unknown Clarabel setting\(s\) \['max_iters'\]; known "
                 r"settings: \[.*'max_iter'", id="options-clarabel-unknown"),
    pytest.param(lambda m: sr.Options(clarabel={"max_iter": 50.0}), OptionsError,
                 r"option clarabel: setting 'max_iter' = 50.0 is not accepted by Clarabel",
                 id="options-clarabel-wrong-type"),
    # --- guesses given to solve ----------------------------------------------------------------
    pytest.param(_solve(guess=sr.Guess(t=_T3, states={"w": _T3})), GuessError,
                 r"guess names 'w' in states=, which is not a declared state; declared: "
                 r"\['x', 'y', 'v'\]", id="guess-unknown-name"),
    pytest.param(_solve(guess=sr.Guess(t=_T3, states={"theta": _T3})), GuessError,
                 r"it is one of the controls: pass it in controls=", id="guess-wrong-group"),
    pytest.param(_solve(guess=sr.Guess(t=_T3, controls={"theta": [0.1, 0.2]})), GuessError,
                 r"guess of 'theta' has shape \(2,\), expected \(3,\)", id="guess-wrong-shape"),
    pytest.param(_solve(guess=sr.Guess(t=_T3, states={"v": [0.0, np.nan, 3.0]})), GuessError,
                 r"guess of 'v' contains NaN or inf \(first at index 1, t = 1 s\)",
                 id="guess-non-finite"),
    pytest.param(_solve(guess=sr.Guess(t=_T3, states={"v": ["a", "b", "c"]})), GuessError,
                 r"guess of 'v' cannot be read as an array of numbers", id="guess-non-numeric"),
    pytest.param(_solve(guess=sr.Guess(t=[0.0, 2.0, 1.0])), GuessError,
                 r"guess.t must be a finite, strictly increasing 1-D array",
                 id="guess-t-decreasing"),
    pytest.param(_solve(guess=sr.Guess(t=_T3, states=[_T3])), GuessError,
                 r"guess.states must be a mapping", id="guess-states-not-mapping"),
    pytest.param(_solve(guess={"x": _T3}), GuessError,
                 r"guess must be None, a Guess or a Solution, got dict", id="guess-not-a-guess"),
    # --- parameter overrides -------------------------------------------------------------------
    pytest.param(_solve(parameters={"gravity": 1.0}), ModelError,
                 r"parameter 'gravity' is not declared in model 'brachistochrone'; declared: "
                 r"\['g'\]. Declare it with model.parameter\('gravity', value=\.\.\.\)",
                 id="parameter-unknown"),
    pytest.param(_solve(parameters={"g": math.inf}), ModelError,
                 r"parameter 'g' = inf must be finite; give a finite number "
                 r"\(declared value 9.81\)",
                 id="parameter-non-finite"),
    pytest.param(_solve(parameters={"g": "9.81"}), ModelTypeError,
                 r"parameter 'g' = '9.81': a parameter value must be a single real number",
                 id="parameter-non-numeric"),
    pytest.param(_solve(parameters=[("g", 1.0)]), ModelTypeError,
                 r"parameters must be a mapping \{name: value\}, got list",
                 id="parameters-not-mapping"),
    pytest.param(lambda m: m.parameter("k", math.nan), ModelError,
                 r"parameter 'k': value is NaN; give a finite number", id="parameter-declared-nan"),
]


@pytest.mark.parametrize("action, exc, match", CASES)
def test_bad_declaration_raises_the_library_exception(action, exc, match):
    m = brachistochrone()
    with pytest.raises(exc, match=match) as info:
        action(m)
    assert type(info.value) is exc  # the exact class, not a parent or a sibling
    assert isinstance(info.value, sr.ScvxError)


def test_cases_are_distinct_and_enough():
    ids = [c.id for c in CASES]
    assert len(ids) == len(set(ids)) and len(ids) >= 24


def test_exception_classes_are_exported_and_subclass_builtins():
    builtin = {sr.ModelError: ValueError, sr.ModelTypeError: TypeError,
               sr.OptionsError: ValueError, sr.GuessError: ValueError,
               sr.SolutionFileError: ValueError}
    for cls, base in builtin.items():
        assert issubclass(cls, sr.ScvxError) and issubclass(cls, base), cls
        assert cls.__name__ in sr.__all__ and getattr(sr, cls.__name__) is cls
    assert "ScvxError" in sr.__all__


def test_valid_declarations_still_freeze():
    """The checks added for these cases accept the documented examples."""
    m = brachistochrone()
    m.state("z", bounds=(0, 1), initial=0.0, final=(0.5, 2.0), scale=(0.0, 1.0))
    m.dynamics(lambda s, c, p: {**_dynamics(s, c, p), "z": 0.1 + 0.0 * s.x})
    m.linear_constraint("wall", {"y": 1.0, "x": 0.5}, lower=-1.5)
    m.path_constraint("floor", lambda s, c, p: -4.5 - 0.05 * (s.x - 6.0) ** 2 - s.y, upper=0.0)
    m.minimize(m.tf, lagrange=lambda s, c, p: 0.0 * s.x)
    spec = m.freeze()
    assert spec.state_names == ("x", "y", "v", "z")
    opts = sr.Options(max_iterations=np.int64(50), tol_step=np.float32(1e-7),
                      clarabel={"max_iter": 100, "tol_gap_abs": 1e-9}, verbose=np.bool_(False))
    assert type(opts.max_iterations) is int and type(opts.tol_step) is float
    assert opts.verbose is False
    assert spec.merged_parameters({"g": np.float64(1.62)}) == {"g": 1.62}
