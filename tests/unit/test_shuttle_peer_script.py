"""benchmarks/shuttle_peer.py: the scvx guess in the peer's units, and the table row."""

from __future__ import annotations

import numpy as np
import pytest

from problems.shuttle import GRAVITY, shuttle_guess


@pytest.fixture(scope="module")
def script(load_script):
    return load_script("benchmarks/shuttle_peer.py")


def test_guess_in_english_units_and_the_peers_state_order(script):
    g = shuttle_guess()
    t, X, U, T = script.peer_guess(g)
    assert X.shape == (6, t.size) and U.shape == (2, t.size) and T == t[-1]
    assert X[0, 0] == pytest.approx(260000.0)  # ft
    assert X[3, 0] == pytest.approx(25600.0)  # ft/s
    np.testing.assert_allclose(X[0], (np.asarray(g.states["r"]) - GRAVITY.radius) / 0.3048)
    np.testing.assert_array_equal(X[2], g.states["phi"])  # latitude third, as in Betts
    np.testing.assert_array_equal(U[1], g.controls["sigma"])


def test_row_gives_the_gaps_to_betts(script):
    r = dict(status="CONVERGED", iterations=23, time=0.78, core=None, latitude=30.6255 * 1.001,
             tf=2198.67)
    assert script.row(70.0, "scvx_reentry", r) == (
        "| q <= 70 BTU/ft^2/s | scvx_reentry | CONVERGED | 23 | 0.78 | 30.6561 | +0.1000 % | "
        "2198.67 | +0.0000 % |")
    r.update(core=0.18, status="Solve_Succeeded")
    assert "| 0.78 (0.18 in IPOPT) |" in script.row(None, "CasADi + IPOPT", r)
