"""The brachistochrone of docs/quickstart.md: the library's smallest complete problem.

Used by the quickstart, the tests (tests/unit, tests/integration: its analytic cycloid
solution is the reference) and the benchmark (benchmarks/run.py). One definition here.
"""

from __future__ import annotations

import math

import numpy as np

import scvx_reentry as sr

__all__ = ["brachistochrone", "dynamics", "cycloid"]


def dynamics(s, c, p):
    """Slide without friction under gravity ``p.g``: ``theta`` from the downward vertical."""
    return {"x": s.v * np.sin(c.theta), "y": -s.v * np.cos(c.theta), "v": p.g * np.cos(c.theta)}


def brachistochrone(name: str = "brachistochrone", dynamics=dynamics, g: float = 9.81,
                    xf: float = 10.0, yf: float = -5.0) -> sr.Model:
    """Minimum time from rest at the origin to ``(xf, yf)`` (m), free final time."""
    m = sr.Model(name)
    m.state("x", bounds=(0, 20), initial=0.0, final=xf, scale=10, units="m")
    m.state("y", bounds=(-20, 0), initial=0.0, final=yf, scale=10, units="m")
    m.state("v", bounds=(0, 30), initial=0.0, scale=10, units="m/s")
    m.control("theta", bounds=(0, np.pi), units="rad")
    m.parameter("g", g, units="m/s^2")
    m.final_time(bounds=(0.1, 10), guess=2.0)
    m.dynamics(dynamics)
    m.minimize(m.tf)
    return m


def cycloid(xf: float, yf: float, g: float):
    """Analytic brachistochrone from rest at the origin to (xf, yf), yf < 0:
    ``(phi_f, R, T)``.

    Reference: the cycloid solution of Johann Bernoulli's problem (1696), e.g. Bryson &
    Ho, "Applied Optimal Control" (1975), brachistochrone example. The curve is
    x = R (phi - sin phi), y = -R (1 - cos phi), traversed with phi = t sqrt(g/R); the
    end parameter solves (phi - sin phi)/(1 - cos phi) = xf/(-yf), and R = -yf/(1 - cos
    phi_f), T = phi_f sqrt(R/g). Along it the velocity direction (sin theta, -cos theta)
    is parallel to (1 - cos phi, -sin phi), i.e. theta = phi/2.
    """
    from scipy.optimize import brentq

    phi_f = brentq(lambda p: (p - math.sin(p)) / (1 - math.cos(p)) - xf / (-yf),
                   1e-3, 2 * math.pi - 1e-3, xtol=1e-15)
    R = -yf / (1 - math.cos(phi_f))
    return phi_f, R, phi_f * math.sqrt(R / g)
