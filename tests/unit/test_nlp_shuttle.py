"""benchmarks/nlp_shuttle.py, the peer written in Betts's English units, against the
library's SI model of problems/shuttle: the same equations, and Betts's answer."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("casadi", reason="the NLP peer needs the bench extra")

from problems import shuttle  # noqa: E402
from scvx_reentry.physics import point_mass_3dof  # noqa: E402

FT = 0.3048


@pytest.fixture(scope="module")
def peer(load_script):
    return load_script("benchmarks/nlp_shuttle.py")


def test_same_dynamics_and_heat_rate_as_the_si_model(peer):
    rng = np.random.default_rng(3)
    k = 50
    h = rng.uniform(80e3, 260e3, k)  # ft
    lon, lat = rng.uniform(0, 1.5, k), rng.uniform(-0.5, 0.6, k)
    v = rng.uniform(2500, 25600, k)  # ft/s
    gamma, psi = rng.uniform(-0.3, 0.1, k), rng.uniform(0, 2, k)
    alpha, beta = rng.uniform(0, 0.7, k), rng.uniform(-1.5, 0.0, k)
    english = peer.rhs([h, lon, lat, v, gamma, psi], [alpha, beta])
    R = shuttle.GRAVITY.radius
    si = point_mass_3dof(R + h * FT, lon, lat, v * FT, gamma, psi, alpha, beta,
                         vehicle=shuttle.VEHICLE, atmosphere=shuttle.ATMOSPHERE,
                         gravity=shuttle.GRAVITY)
    for got, name, unit in zip(english, ("r", "theta", "phi", "V", "gamma", "psi"),
                               (FT, 1, 1, FT, 1, 1)):
        np.testing.assert_allclose(got * unit, si[name], rtol=1e-9, atol=1e-15, err_msg=name)
    np.testing.assert_allclose(peer.heat_rate([h, lon, lat, v], [alpha]),
                               shuttle.heat_rate(alpha, h * FT, v * FT), rtol=1e-12)


def test_peer_reaches_betts(peer, load_script):
    guess = load_script("benchmarks/shuttle_peer.py").peer_guess(shuttle.shuttle_guess())
    res = peer.solve_case(None, n_intervals=49, guess=guess)
    assert res["success"], res["status"]
    ref = shuttle.BETTS[None]
    assert res["latitude_deg"] == pytest.approx(ref["latitude_deg"], rel=1e-4)
    assert res["T_s"] == pytest.approx(ref["tf_s"], rel=1e-4)
