"""Reentry building blocks: put the 3-DOF point-mass physics into a :class:`Model`.

This is the one module that joins the physics (``scvx_reentry.physics``) and the modeling
layer; neither of those imports the other. Any vehicle, atmosphere, gravity or heating
model with the interfaces of ``scvx_reentry.physics.protocols`` can be used.

Example
-------
>>> import numpy as np
>>> from scvx_reentry import reentry, physics, solve
>>> m = reentry.reentry_model(physics.WING_BODY, heat_rate_limit=1.0e6)
>>> sol = solve(m, nodes=100, guess=reentry.constant_control_guess(physics.WING_BODY))
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .model import Guess, Model
from .physics import (EARTH_EXPONENTIAL, EARTH_GRAVITY, STAGNATION_HEATING,
                      dynamic_pressure_velocity_bound, heat_rate_velocity_bound,
                      point_mass_3dof, point_mass_3dof_constants, point_mass_3dof_jacobian,
                      point_mass_3dof_point, point_mass_3dof_point_jacobian)
from .physics.vehicles import Vehicle

__all__ = ["EntryConditions", "TerminalConditions", "LONGITUDE_BOUNDS", "LATITUDE_BOUNDS",
           "add_point_mass_3dof", "reentry_model", "constant_control_guess"]

DEG = np.pi / 180.0

#: Default domain of the longitude ``theta`` and the latitude ``phi`` (rad): two turns of
#: longitude, the latitudes off the poles (where the equations are singular).
LONGITUDE_BOUNDS = (-2 * np.pi, 2 * np.pi)
LATITUDE_BOUNDS = (-89 * DEG, 89 * DEG)


@dataclass(frozen=True)
class EntryConditions:
    """Initial state: altitude h (m), speed V (m/s), flight-path angle gamma (rad),
    heading psi (rad from north), longitude theta and latitude phi (rad)."""

    h: float = 80e3
    V: float = 4113.0
    gamma: float = -15.0 * DEG
    psi: float = 90.0 * DEG
    theta: float = 0.0
    phi: float = 0.0


@dataclass(frozen=True)
class TerminalConditions:
    """Final altitude h (m), speed V (m/s) and flight-path angle gamma (rad); None = free."""

    h: float | None = 0.0
    V: float | None = 720.0
    gamma: float | None = -80.0 * DEG


def add_point_mass_3dof(model: Model, vehicle: Vehicle, *, entry: EntryConditions,
                        terminal: TerminalConditions, atmosphere=EARTH_EXPONENTIAL,
                        gravity=EARTH_GRAVITY, h_max: float = 200e3, h_scale: float = 20e3,
                        alpha_bounds=(-10 * DEG, 50 * DEG),
                        sigma_bounds=(-90 * DEG, 90 * DEG),
                        longitude_bounds=LONGITUDE_BOUNDS,
                        latitude_bounds=LATITUDE_BOUNDS) -> dict:
    """Declare the states ``r, theta, phi, V, gamma, psi``, controls ``alpha, sigma`` and the
    dynamics of :func:`~scvx_reentry.physics.point_mass_3dof` on ``model``.

    Scales: ``r`` maps ``[R, R + h_scale]`` to [0, 1] (a few density scale heights, so the
    trust region is uniform in how nonlinear the atmosphere is), speeds are in units of
    the entry speed, angles in radians (order one already).

    The bounds of the longitude and the latitude are the model's domain, not design
    limits: their defaults (two turns of longitude; the latitudes off the poles, where the
    equations are singular) bind no entry flight, and :meth:`Solution.active_bounds`
    reports any bound a solution reaches. (Both were once fixed at [-1, 1.5] rad: the
    Space Shuttle's heat-limited flight of ``problems/shuttle`` then ended on the
    longitude bound, 86 deg, at 2137 s instead of its optimum's 2199 s.)

    Returns
    -------
    dict
        The declared symbols by name.
    """
    R = gravity.radius
    sym = {}
    sym["r"] = model.state("r", bounds=(R, R + h_max), initial=R + entry.h, scale=(R, R + h_scale), units="m",
                final=None if terminal.h is None else R + terminal.h)
    sym["theta"] = model.state("theta", bounds=longitude_bounds, initial=entry.theta, scale=1.0, units="rad")
    sym["phi"] = model.state("phi", bounds=latitude_bounds, initial=entry.phi, scale=1.0, units="rad")
    sym["V"] = model.state("V", bounds=(10.0, 2.0 * entry.V), initial=entry.V, final=terminal.V,
                scale=entry.V, units="m/s")
    sym["gamma"] = model.state("gamma", bounds=(-89 * DEG, 89 * DEG), initial=entry.gamma,
                final=terminal.gamma, scale=1.0, units="rad")
    sym["psi"] = model.state("psi", bounds=(-np.pi, 2 * np.pi), initial=entry.psi, scale=1.0, units="rad")
    sym["alpha"] = model.control("alpha", bounds=alpha_bounds, units="rad", scale=1.0)
    sym["sigma"] = model.control("sigma", bounds=sigma_bounds, units="rad", scale=1.0)

    def dynamics(s, c, p):
        return point_mass_3dof(s.r, s.theta, s.phi, s.V, s.gamma, s.psi, c.alpha, c.sigma,
                               vehicle=vehicle, atmosphere=atmosphere, gravity=gravity)

    def jacobian(s, c, p):  # analytic: 0.19 ms against 0.23 ms for the complex step
        return point_mass_3dof_jacobian(s.r, s.theta, s.phi, s.V, s.gamma, s.psi, c.alpha,
                                        c.sigma, vehicle=vehicle, atmosphere=atmosphere,
                                        gravity=gravity)

    constants = point_mass_3dof_constants(vehicle, atmosphere, gravity)
    kernel = (None if constants is None else
              (point_mass_3dof_point, constants, point_mass_3dof_point_jacobian))
    model.dynamics(dynamics, jacobian=jacobian, kernel=kernel)
    return sym


def reentry_model(vehicle: Vehicle, *, heat_rate_limit: float | None = None,
                  q_limit: float | None = 320e3, entry: EntryConditions = EntryConditions(),
                  terminal: TerminalConditions = TerminalConditions(),
                  tf_bounds=(50.0, 4000.0), tf_guess: float = 800.0, objective="crossrange",
                  atmosphere=EARTH_EXPONENTIAL, gravity=EARTH_GRAVITY,
                  heating=STAGNATION_HEATING, objective_scale: float = 0.1,
                  longitude_bounds=LONGITUDE_BOUNDS,
                  latitude_bounds=LATITUDE_BOUNDS,
                  name: str | None = None) -> Model:
    """Maximum-crossrange (or -downrange) lifting reentry with q and heat-rate limits.

    The limits are declared in the convexified form of REFERENCE.md: with an exponential
    atmosphere both are ``V <= Vmax(h)`` with ``Vmax`` convex in ``h``, so their tangents
    are conservative (``conservative=True``): every subproblem solution meets the true
    limit at the nodes.

    Parameters
    ----------
    heat_rate_limit : float or None
        Stagnation heat-rate limit Qdot_max (W/m^2); None for none.
    q_limit : float or None
        Dynamic-pressure limit (Pa); None for none.
    objective : {"crossrange", "downrange"}
        Maximize the final latitude ``phi(t_f)`` or longitude ``theta(t_f)``.
    objective_scale : float
        Reference magnitude of the objective (rad); 0.1 rad is 638 km of range, the order
        of the seed study's answers, so the scaled cost and its multipliers are order one.
    longitude_bounds, latitude_bounds : (float, float)
        Domain of the longitude ``theta`` and the latitude ``phi`` (rad), as in
        :func:`add_point_mass_3dof`.
    """
    R = gravity.radius
    m = Model(name or f"reentry-{vehicle.name}")
    sym = add_point_mass_3dof(m, vehicle, entry=entry, terminal=terminal,
                              atmosphere=atmosphere, gravity=gravity,
                              longitude_bounds=longitude_bounds,
                              latitude_bounds=latitude_bounds)
    m.final_time(bounds=tf_bounds, guess=tf_guess, scale=tf_bounds[1])
    V_scale = entry.V
    if q_limit is not None:
        m.parameter("q_max", q_limit, units="Pa")
        m.path_constraint(
            "dynamic_pressure",
            lambda s, c, p: s.V - dynamic_pressure_velocity_bound(s.r - R, p.q_max, atmosphere),
            upper=0.0, scale=V_scale, conservative=True, units="m/s")
    if heat_rate_limit is not None:
        m.parameter("qdot_max", heat_rate_limit, units="W/m^2")
        m.path_constraint(
            "heat_rate",
            lambda s, c, p: s.V - heat_rate_velocity_bound(s.r - R, p.qdot_max,
                                                           vehicle.nose_radius, heating,
                                                           atmosphere),
            upper=0.0, scale=V_scale, conservative=True, units="m/s")
    if objective == "crossrange":
        m.maximize(sym["phi"], scale=objective_scale)
    elif objective == "downrange":
        m.maximize(sym["theta"], scale=objective_scale)
    else:
        raise ValueError(f"objective={objective!r}: use 'crossrange' or 'downrange'")
    return m


def constant_control_guess(vehicle: Vehicle, *, alpha: float = 12 * DEG, sigma: float = -30 * DEG,
                           entry: EntryConditions = EntryConditions(),
                           terminal: TerminalConditions = TerminalConditions(),
                           blend_speed_factor: float = 2.0, t_max: float = 4000.0,
                           atmosphere=EARTH_EXPONENTIAL, gravity=EARTH_GRAVITY) -> Guess:
    """Initial guess that needs no knowledge of the answer.

    A forward simulation at constant ``alpha`` and ``sigma`` from the entry state until the
    speed falls to ``blend_speed_factor`` times the terminal speed (or the ground), then a
    straight-line blend to the terminal conditions over the time a constant-speed dive
    would take. The first part is dynamically feasible; the blend spreads the terminal
    mismatch over many intervals instead of one jump at the last node.
    """
    R = gravity.radius
    names = ("r", "theta", "phi", "V", "gamma", "psi")

    def rhs(t, y):
        d = point_mass_3dof(*y, alpha, sigma, vehicle=vehicle, atmosphere=atmosphere,
                            gravity=gravity)
        return [d[k] for k in names]

    def ground(t, y):
        return y[0] - R

    V_switch = blend_speed_factor * (terminal.V if terminal.V is not None else 0.0)

    def slow(t, y):
        return y[3] - V_switch

    for ev in (ground, slow):
        ev.terminal, ev.direction = True, -1
    y0 = [R + entry.h, entry.theta, entry.phi, entry.V, entry.gamma, entry.psi]
    sim = solve_ivp(rhs, (0.0, t_max), y0, events=(ground, slow), rtol=1e-8, atol=1e-6,
                    dense_output=True, max_step=5.0)
    t1 = sim.t[-1]
    t = np.linspace(0.0, t1, 300)
    Y = sim.sol(t)
    y1 = Y[:, -1]
    yf = y1.copy()
    if terminal.h is not None:
        yf[0] = R + terminal.h
    if terminal.V is not None:
        yf[3] = terminal.V
    if terminal.gamma is not None:
        yf[4] = terminal.gamma
    dh = y1[0] - yf[0]
    v_mean = 0.5 * (y1[3] + yf[3])
    sin_g = max(np.sin(0.5 * abs(y1[4] + yf[4])), 0.2)
    t_dive = max(dh / (v_mean * sin_g), 10.0)
    tb = np.linspace(0.0, t_dive, 60)[1:]
    lam = tb / t_dive
    Yb = y1[:, None] + (yf - y1)[:, None] * lam[None, :]
    # keep the ground track moving along the heading during the blend
    rates = point_mass_3dof(*y1, alpha, sigma, vehicle=vehicle, atmosphere=atmosphere,
                            gravity=gravity)
    for i, name in ((1, "theta"), (2, "phi")):
        Yb[i] = y1[i] + rates[name] * tb * (1 - 0.5 * lam)
    t = np.concatenate([t, t1 + tb])
    Y = np.hstack([Y, Yb])
    states = {k: Y[i] for i, k in enumerate(names)}
    states["r"] = np.maximum(states["r"], R)
    return Guess(t=t, states=states,
                 controls={"alpha": np.full(t.size, alpha), "sigma": np.full(t.size, sigma)})
