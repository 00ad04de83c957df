"""Solution.active_bounds: the declared bounds a trajectory reaches, and only those."""

from __future__ import annotations

import numpy as np
import pytest

import scvx_reentry as sr
from scvx_reentry.errors import ModelError


def _spec(fixed_tf: bool = False):
    m = sr.Model("bounds")
    m.state("x", bounds=(0.0, 10.0), initial=0.0, final=10.0, scale=10.0, units="m")
    m.state("v", bounds=(0.0, 5.0), initial=0.0, scale=5.0, units="m/s")
    m.control("a", bounds=(-1.0, 1.0), units="m/s^2")
    if fixed_tf:
        m.final_time(fixed=4.0)
    else:
        m.final_time(bounds=(1.0, 4.0), guess=2.0)
    m.dynamics(lambda s, c, p: {"x": s.v, "v": c.a})
    m.minimize(m.tf)
    return m.freeze()


def _solution(spec, X, U, tf):
    N = X.shape[0]
    return sr.Solution(spec=spec, tau=np.linspace(0.0, 1.0, N), X=X, U=U, tf=tf,
                       status=sr.Status.CONVERGED, message="", objective=tf)


def test_bounds_reached_by_states_controls_and_final_time():
    spec = _spec()
    X = np.array([[0.0, 0.0], [2.0, 5.0], [6.0, 5.0], [10.0, 0.0]])
    U = np.array([[1.0], [1.0], [0.0], [-1.0]])
    sol = _solution(spec, X, U, 4.0)
    got = {(e["name"], e["side"]): e["nodes"] for e in sol.active_bounds()}
    # x = 0 at node 0 and x = 10 at node 3 are its boundary conditions, not bounds; v = 0
    # at node 0 is fixed too, but v = 0 at the free final node is a bound reached
    assert got == {("v", "lower"): [3], ("v", "upper"): [1, 2], ("a", "lower"): [3],
                   ("a", "upper"): [0, 1], ("tf", "upper"): [3]}
    entry = next(e for e in sol.active_bounds() if e["name"] == "v" and e["side"] == "upper")
    assert entry["kind"] == "state" and entry["bound"] == 5.0
    assert entry["times"] == pytest.approx([4.0 / 3, 8.0 / 3])
    assert "state v at its upper bound 5 m/s at node 1" in entry["summary"]
    assert "final time at its upper bound 4 s" in sol.summary()


def test_inside_the_bounds_nothing_is_reported_and_a_fixed_final_time_is_not_a_bound():
    X = np.array([[0.0, 0.0], [3.0, 2.0], [7.0, 2.0], [10.0, 1.0]])
    U = np.array([[0.5], [0.0], [-0.5], [-0.5]])
    assert _solution(_spec(), X, U, 3.0).active_bounds() == []
    assert _solution(_spec(fixed_tf=True), X, U, 4.0).active_bounds() == []


def test_the_tolerance_is_relative_to_the_variable_scale():
    # v is 2e-6 m/s below its bound of 5 m/s: 4e-7 of its scale, 5 m/s
    X = np.array([[0.0, 0.0], [3.0, 5.0 - 2e-6], [7.0, 2.0], [10.0, 1.0]])
    sol = _solution(_spec(), X, np.zeros((4, 1)), 3.0)
    assert [e["name"] for e in sol.active_bounds()] == ["v"]  # within 1e-6 of the scale
    assert sol.active_bounds(tol=1e-7) == []


def test_needs_the_model():
    sol = sr.Solution(spec=None, tau=np.linspace(0, 1, 3), X=np.zeros((3, 1)),
                      U=np.zeros((3, 1)), tf=1.0, status=sr.Status.CONVERGED, message="",
                      objective=0.0, state_names=("x",), control_names=("a",))
    with pytest.raises(ModelError, match="needs the model"):
        sol.active_bounds()
    assert "bound" not in sol.summary()
