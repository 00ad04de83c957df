"""benchmarks/parallel_kernels.py: the library's RK4 loops with their intervals split over
threads give the same arrays to the bit."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")


def test_chunked_loops_agree_with_the_library_loops_to_the_bit(load_script):
    script = load_script("benchmarks/parallel_kernels.py")
    serial, parallel = script.modules()
    from problems.rizvi2012.cases import CASES

    c = script._constants({case.name: case for case in CASES}["WB_1"])
    tau = np.linspace(0.0, 1.0, 7)
    X = np.column_stack([6.478e6 - 1.0e4 * tau, 0.01 * tau, 0.02 * tau, 4000.0 - 2000.0 * tau,
                         -0.2 + 0.1 * tau, 0.3 + 0.2 * tau])
    U = np.column_stack([0.2 + 0.0 * tau, -0.5 + 0.3 * tau])
    r = script.compare(serial, parallel, X, U, tau, 600.0, 3, c)
    assert r["identical"]
    assert all(t > 0.0 for t in r["propagate"] + r["sensitivities"])
