"""solve_continuation: stages along one parameter, each from the last solution."""

import pytest

import scvx_reentry as sr
from problems.brachistochrone import brachistochrone, cycloid


def test_continuation_in_gravity_follows_the_cycloid():
    gs = [9.81, 3.71, 1.62]  # Earth, Mars, Moon
    stages = sr.solve_continuation(brachistochrone(), "g", gs, nodes=31)
    assert [s.status for s in stages] == [sr.Status.CONVERGED] * 3
    for g, s in zip(gs, stages):
        assert s.parameters["g"] == g
        T = cycloid(10.0, -5.0, g)[2]
        assert s.tf == pytest.approx(T, rel=2e-3)


def test_continuation_stops_at_the_first_stage_that_does_not_converge():
    stages = sr.solve_continuation(brachistochrone(), "g", [9.81, 3.71], nodes=21,
                                   max_iterations=2)
    assert len(stages) == 1
    assert stages[0].status is sr.Status.MAX_ITERATIONS


@pytest.mark.parametrize("parameter, values, exc, match", [
    ("gravity", [9.81], sr.ModelError, "'gravity' is not declared.*declared: \\['g'\\]"),
    ("g", [], sr.ModelError, "at least one value"),
    ("g", [9.81, float("nan")], sr.ModelError, "all finite"),
    ("g", ["heavy"], sr.ModelTypeError, "sequence of real numbers"),
])
def test_continuation_rejects_bad_input(parameter, values, exc, match):
    with pytest.raises(exc, match=match):
        sr.solve_continuation(brachistochrone(), parameter, values, nodes=11)
