"""benchmarks/iterate_path.py: path length against net displacement of accepted steps."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from scvx_reentry.scvx import loop


@pytest.fixture(scope="module")
def script(load_script):
    return load_script("benchmarks/iterate_path.py")


def _rec(accepted=True, radius=1.0, step_length=1.0):
    return SimpleNamespace(accepted=accepted, radius=radius, step_length=step_length)


def test_summary_of_steps_that_go_back_and_forth(script):
    U0 = np.zeros((2, 1))
    up, back = np.full((2, 1), 0.5), np.full((2, 1), 0.25)
    # +0.5, a rejected candidate, -0.25: net 0.25 per entry, path 0.75
    candidates = [(0, U0 + up, 1.0), (1, U0 + 9.0, 1.0), (2, U0 + up - back, 1.0)]
    records = [_rec(radius=0.5), _rec(accepted=False), _rec(radius=1.0)]
    s = script.path_summary((U0, 1.0), candidates, records)
    assert s["steps"] == 2
    assert s["path_over_net"] == pytest.approx(3.0)
    np.testing.assert_allclose(s["net_max"], [0.25])
    np.testing.assert_allclose(s["path_max"], [0.75])
    assert s["cos"] == pytest.approx(-1.0)
    # the first step's entries sit on its box (0.5 = r), the second's do not
    assert (s["full"], s["at_box"], s["box_share"]) == (2, 1, 1.0)
    row = script.row("X", 50, 3, s, ["a"])
    assert row == "| X | 50 | 3 | 2 | 3.0 | a 0.25 / 0.75 | -1.00 | 1 of 2 (up to 100 %) |"


def test_no_accepted_step(script):
    s = script.path_summary((np.zeros((2, 1)), 1.0), [(0, np.ones((2, 1)), 1.0)],
                            [_rec(accepted=False)])
    assert s == {"steps": 0}
    assert script.row("X", 50, 1, s, ["a"]) == "| X | 50 | 1 | 0 | - | - | - | - |"


def test_recorder_restores_the_loop(script):
    original = loop._Loop._linearize
    with script.PathRecorder() as rec:
        assert loop._Loop._linearize is not original
    assert loop._Loop._linearize is original and rec.loops == []
