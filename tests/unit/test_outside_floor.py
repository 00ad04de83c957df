"""benchmarks/outside_floor.py: the compiled loops timed per grid, and put back after."""

from __future__ import annotations

import numpy as np
import pytest

from scvx_reentry.transcription import compiled


@pytest.fixture(scope="module")
def script(load_script):
    return load_script("benchmarks/outside_floor.py")


def test_kernel_calls_are_counted_by_grid_and_the_loops_restored(script, monkeypatch):
    def propagate(X, *rest):
        return X[1:]

    def sensitivities(x_stage, *rest):
        return x_stage.shape

    loops = {"_propagate": propagate, "_sensitivities": sensitivities}
    monkeypatch.setattr(compiled, "_COMPILED", {"key": dict(loops)})
    with script.KernelTimer() as timer:
        run = compiled._COMPILED["key"]
        assert run["_propagate"](np.zeros((51, 6))).shape == (50, 6)  # results unchanged
        run["_propagate"](np.zeros((51, 6)))
        run["_propagate"](np.zeros((101, 6)))
        assert run["_sensitivities"](np.zeros((8, 4, 100, 6))) == (8, 4, 100, 6)
    assert compiled._COMPILED["key"] == loops  # the originals again
    seconds, calls = timer.on(101)
    assert calls == {"_propagate": 1, "_sensitivities": 1} and seconds >= 0.0
    assert timer.on(51)[1] == {"_propagate": 2}
    assert timer.on(200) == (0.0, {})


def test_row_gives_the_floor_as_kernels_over_qp_time(script):
    f = dict(iterations=16, iteration=0.010, qp=0.006, outside=0.004, kernels=0.0015,
             calls={"_propagate": 2.75, "_sensitivities": 1.0}, status="CONVERGED")
    assert script.row("X", f) == ("| X | 16 | 10.0 | 6.0 | 4.0 (67 %) | 1.5 (2.8 propagations, "
                                  "1.0 sensitivities) | 2.5 | **25 %** |")
