"""The Space Shuttle's maximum-crossrange reentry (Betts 2010): a second reference problem.

The classic benchmark of trajectory-optimization codes (GPOPS, dymos, ASSET and others
ship it as an example): the orbiter glides from 260,000 ft at 25,600 ft/s to the terminal
area, 80,000 ft at 2,500 ft/s, and maximizes its final latitude, with the angle of attack
and the bank as controls, optionally under a limit of 70 BTU/ft^2/s on the heat rate of
its wing leading edge. It differs from the seed study (``problems/rizvi2012``) in every
datum: vehicle, aerodynamics, atmosphere, gravity, flight time (about 2,000 s against
800 s), the heat-rate model (which depends on the angle of attack as well as altitude and
speed, so it enters as a general nonconvex path constraint, not as the study's
convexified speed bound) and the English units of its statement.

Reference
---------
J. T. Betts, *Practical Methods for Optimal Control and Estimation Using Nonlinear
Programming*, 2nd ed., SIAM, 2010, the Space Shuttle reentry example (p. 248, the page
dymos cites). Its data are those below; its optimal final latitude and time,
:data:`BETTS`, are the ones the dymos test suite checks its own solutions against
(``dymos/examples/shuttle_reentry/test/test_reentry.py``, "Expected results from Betts",
to 1 %).

The model is the library's 3-DOF point mass (``reentry.add_point_mass_3dof``: the same
equations as Betts's, non-rotating spherical Earth, heading from north, a negative bank
turning an eastward flight north) with the data converted exactly to SI: 1 ft = 0.3048 m,
1 slug = 14.593902937206364 kg; the heat rate is computed in its own units. Mind the
names: Betts's longitude ``phi`` and latitude ``theta`` are the library's ``theta`` and
``phi`` (docs/notation.md), his bank ``beta`` is ``sigma``, his altitude ``h`` is
``r - R_e``.
``python -m problems.shuttle.make_docs`` writes docs/shuttle.md.
"""

from __future__ import annotations

import numpy as np

from scvx_reentry import Model, reentry
from scvx_reentry.model import Guess
from scvx_reentry.physics.aerodynamics import PolynomialAero
from scvx_reentry.physics.atmosphere import ExponentialAtmosphere
from scvx_reentry.physics.gravity import InverseSquareGravity
from scvx_reentry.physics.vehicles import Vehicle

__all__ = ["BETTS", "VEHICLE", "ATMOSPHERE", "GRAVITY", "ENTRY", "TERMINAL", "HEAT_LIMIT",
           "GUESS_SIGMA", "heat_rate", "shuttle_model", "shuttle_guess"]

FT = 0.3048  # m
SLUG = 14.593902937206364  # kg (1 lbf s^2 / ft)
DEG = np.pi / 180.0
_SLUG_PER_FT3 = SLUG / FT**3  # kg/m^3

#: Betts (2010), p. 248, as quoted by dymos: final latitude (deg) and final time (s),
#: without the heat limit (None) and with 70 BTU/ft^2/s.
BETTS = {None: {"latitude_deg": 34.1412, "tf_s": 2008.59},
         70.0: {"latitude_deg": 30.6255, "tf_s": 2198.67}}

#: Weight 203,000 lb (mass = W / 32.174 ft/s^2), reference area 2,690 ft^2; C_L = a0 + a1 a,
#: C_D = b0 + b1 a + b2 a^2 with ``a`` in degrees, re-expressed in powers of alpha in rad.
#: The nose radius is required by ``Vehicle`` and used only by the stagnation-point heat
#: rate of the seed study, which this problem does not use.
VEHICLE = Vehicle(
    name="Space Shuttle (Betts 2010)", mass=203000.0 / 32.174 * SLUG, ref_area=2690.0 * FT**2,
    nose_radius=1.0,
    aero=PolynomialAero("Space Shuttle (Betts 2010)",
                        cl=(-0.20704, 0.029244 / DEG),
                        cd=(0.07854, -0.61592e-2 / DEG, 0.621408e-3 / DEG**2)))

#: rho = 0.002378 slug/ft^3 exp(-h / 23,800 ft).
ATMOSPHERE = ExponentialAtmosphere(rho0=0.002378 * _SLUG_PER_FT3, scale_height=23800.0 * FT)

#: mu = 0.14076539e17 ft^3/s^2, R_e = 20,902,900 ft.
GRAVITY = InverseSquareGravity(mu=0.14076539e17 * FT**3, radius=20902900.0 * FT)

#: 260,000 ft, 25,600 ft/s, flight-path angle -1 deg, heading east, from (0, 0).
ENTRY = reentry.EntryConditions(h=260000.0 * FT, V=25600.0 * FT, gamma=-1.0 * DEG,
                                psi=90.0 * DEG)

#: 80,000 ft, 2,500 ft/s, -5 deg (the terminal area energy management interface).
TERMINAL = reentry.TerminalConditions(h=80000.0 * FT, V=2500.0 * FT, gamma=-5.0 * DEG)

#: Betts's limit on the leading-edge heat rate, BTU/ft^2/s.
HEAT_LIMIT = 70.0


def heat_rate(alpha, h, V):
    """Leading-edge heat rate q = q_a q_r (BTU/ft^2/s) of Betts (2010), p. 248.

    ``q_a = c0 + c1 a + c2 a^2 + c3 a^3`` with ``a`` the angle of attack in degrees and
    ``q_r = 17700 sqrt(rho) (1e-4 v)^3.07`` with rho in slug/ft^3 and v in ft/s.
    Complex-step safe and vectorized.

    Parameters
    ----------
    alpha : array_like
        Angle of attack [rad].
    h : array_like
        Altitude [m].
    V : array_like
        Speed [m/s].
    """
    a = alpha / DEG
    q_a = 1.0672181 + a * (-0.19213774e-1 + a * (0.21286289e-3 + a * (-0.10117249e-5)))
    rho = ATMOSPHERE.density(h) / _SLUG_PER_FT3
    return q_a * 17700.0 * np.sqrt(rho) * (1e-4 * V / FT) ** 3.07


def shuttle_model(heat_limit: float | None = None, *,
                  longitude_bounds=reentry.LONGITUDE_BOUNDS) -> Model:
    """The maximum-crossrange problem, with the heat-rate limit ``heat_limit``
    (BTU/ft^2/s; None: none).

    Controls as in Betts: angle of attack in [-90, 90] deg, bank in [-89, 1] deg. The
    final time is free in [500, 4000] s; the objective, the final latitude, is scaled by
    0.5 rad (its order). The limit is the parameter ``q_max`` (so ``solve(...,
    parameters={"q_max": 60.0})`` or ``solve_continuation(model, "q_max", [...])`` moves
    it), imposed as ``q - q_max <= 0``. ``longitude_bounds`` (rad) is the longitude's
    domain (``reentry.add_point_mass_3dof``; docs/shuttle.md shows the old [-1, 1.5]).
    """
    m = Model("shuttle" if heat_limit is None else f"shuttle-q{heat_limit:g}")
    sym = reentry.add_point_mass_3dof(
        m, VEHICLE, entry=ENTRY, terminal=TERMINAL, atmosphere=ATMOSPHERE, gravity=GRAVITY,
        alpha_bounds=(-90.0 * DEG, 90.0 * DEG), sigma_bounds=(-89.0 * DEG, 1.0 * DEG),
        longitude_bounds=longitude_bounds)
    m.final_time(bounds=(500.0, 4000.0), guess=2000.0, scale=4000.0)
    if heat_limit is not None:
        R = GRAVITY.radius
        m.parameter("q_max", heat_limit, units="BTU/ft^2/s")
        m.path_constraint("heat_rate",
                          lambda s, c, p: heat_rate(c.alpha, s.r - R, s.V) - p.q_max,
                          upper=0.0, scale=heat_limit, units="BTU/ft^2/s")
    m.maximize(sym["phi"], scale=0.5)
    return m


#: The bank of :func:`shuttle_guess` (rad): halfway to the bound, a turn towards the north.
GUESS_SIGMA = -45.0 * DEG


def shuttle_guess() -> Guess:
    """The library's constant-control guess (``reentry.constant_control_guess``: a
    forward simulation, then a blend to the terminal conditions) at the angle of attack
    of maximum L/D and the bank :data:`GUESS_SIGMA`: no knowledge of the answer."""
    alpha, _ = VEHICLE.aero.max_lift_to_drag()
    return reentry.constant_control_guess(VEHICLE, alpha=alpha, sigma=GUESS_SIGMA,
                                          entry=ENTRY, terminal=TERMINAL,
                                          atmosphere=ATMOSPHERE, gravity=GRAVITY)
