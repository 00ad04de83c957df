"""Unit tests of scvx_reentry.physics against hand-computed values of Rizvi et al. 2012.

Complex-step checks: the solver differentiates the dynamics and path limits by complex step,
d f / d x = Im f(x + i h) / h, so every such function is compared with a central difference.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import math
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import scvx_reentry.physics as phys
from scvx_reentry.physics import (
    EARTH_EXPONENTIAL,
    EARTH_GRAVITY,
    MU_EARTH,
    R_EARTH,
    STAGNATION_HEATING,
    WAVERIDER,
    WAVERIDER_AERO,
    WAVERIDER_AERO_PRINTED,
    WING_BODY,
    WING_BODY_AERO,
    WING_BODY_AERO_PRINTED,
    ExponentialAtmosphere,
    InverseSquareGravity,
    PolynomialAero,
    Vehicle,
    burnout_speed,
    crossrange,
    cumulative_heat_load,
    downrange,
    dynamic_pressure,
    dynamic_pressure_velocity_bound,
    equivalent_heat_rate_limit,
    flight_quantities,
    heat_load,
    heat_rate_limit_for_temperature,
    heat_rate_velocity_bound,
    lift_drag_accelerations,
    normal_load,
    point_mass_3dof,
    vehicle,
    wall_temperature,
)

REPO_ROOT = Path(__file__).resolve().parents[2]
DEG = math.pi / 180.0
CS_STEP = 1e-30


# ----------------------------------------------------------------------------- helpers
def cs_derivative(f, x):
    """Complex-step derivative of an elementwise f at real x."""
    return np.imag(f(x + 1j * CS_STEP)) / CS_STEP


def fd_derivative(f, x, floor=1.0):
    """Central finite difference of an elementwise f at real x; relative step, floored."""
    d = 1e-6 * np.maximum(np.abs(x), floor)
    return (f(x + d) - f(x - d)) / (2.0 * d)


def assert_cs_matches_fd(f, x, floor=1.0, rtol=1e-6):
    x = np.asarray(x, dtype=float)
    out = f(x + 1j * CS_STEP)
    assert np.iscomplexobj(out), "complex input must give complex output (no silent real cast)"
    cs = cs_derivative(f, x)
    fd = fd_derivative(f, x, floor)
    scale = np.max(np.abs(fd)) + 1e-300
    np.testing.assert_allclose(cs, fd, rtol=rtol, atol=rtol * scale)


# Nominal states on the WB trajectory envelope: (r, theta, phi, V, gamma, psi, alpha, sigma).
STATES = np.array(
    [
        [R_EARTH + 80e3, 0.00, 0.00, 4113.0, -15 * DEG, 90 * DEG, 12 * DEG, 0 * DEG],
        [R_EARTH + 45e3, 0.02, 0.01, 3800.0, -3 * DEG, 80 * DEG, 50 * DEG, -30 * DEG],
        [R_EARTH + 30e3, 0.08, 0.06, 2500.0, 2 * DEG, 45 * DEG, 12 * DEG, -60 * DEG],
        [R_EARTH + 10e3, 0.11, 0.10, 900.0, -60 * DEG, 20 * DEG, -5 * DEG, 20 * DEG],
    ]
)


# ----------------------------------------------------------------------------- atmosphere, gravity
def test_density_hand_values():
    # rho(0) = rho0 = 1.225; rho(beta) = 1.225 / e = 0.450652 kg/m^3 (eq. 1).
    assert EARTH_EXPONENTIAL.density(0.0) == pytest.approx(1.225, rel=1e-15)
    assert EARTH_EXPONENTIAL.density(7200.0) == pytest.approx(0.4506523154, rel=1e-9)
    custom = ExponentialAtmosphere(rho0=0.02, scale_height=11e3)
    assert custom.density(11e3) == pytest.approx(0.02 / math.e, rel=1e-14)


def test_gravity_hand_values():
    # g(r_e) = 3.986e14 / 6378e3^2 = 3.986e14 / 4.0678884e13 = 9.79870 m/s^2 (eq. 16).
    assert EARTH_GRAVITY.acceleration(R_EARTH) == pytest.approx(9.7986955591, rel=1e-10)
    assert EARTH_GRAVITY.altitude(R_EARTH + 80e3) == pytest.approx(80e3)
    assert EARTH_GRAVITY.radius_from_altitude(80e3) == pytest.approx(6458e3)
    assert EARTH_GRAVITY.radius == R_EARTH and EARTH_GRAVITY.mu == MU_EARTH


def test_models_validate_parameters():
    with pytest.raises(ValueError, match="scale_height"):
        ExponentialAtmosphere(scale_height=0.0)
    with pytest.raises(ValueError, match="mu"):
        InverseSquareGravity(mu=-1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        EARTH_EXPONENTIAL.rho0 = 1.0  # type: ignore[misc]


# ----------------------------------------------------------------------------- aerodynamics
def test_cl_cd_at_12_deg():
    a = 12 * DEG  # 0.2094395 rad; a^2 = 0.0438649; a^3 = 0.0091870
    # WB: CL = -0.034 + 0.93 * 0.2094395 = 0.160779
    assert WING_BODY_AERO.cl(a) == pytest.approx(0.1607787445, rel=1e-9)
    # WB: CD = 0.037 - 0.01*0.2094395 + 0.736*0.0438649 + 0.937*0.0091870
    #        = 0.037 - 0.0020944 + 0.0322846 + 0.0086082 = 0.0757984
    assert WING_BODY_AERO.cd(a) == pytest.approx(0.0757984386, rel=1e-9)
    # WR: CL = -0.04 + 0.8 * 0.2094395 = 0.1275516
    #     CD = 0.012 - 0.0020944 + 0.6 * 0.0438649 = 0.012 - 0.0020944 + 0.0263189 = 0.0362245
    assert WAVERIDER_AERO.cl(a) == pytest.approx(0.1275516082, rel=1e-9)
    assert WAVERIDER_AERO.cd(a) == pytest.approx(0.03622455, rel=1e-8)
    # Printed drag differs by -0.09 a = -0.0188496 in the linear term only.
    assert WING_BODY_AERO_PRINTED.cd(a) - WING_BODY_AERO.cd(a) == pytest.approx(-0.09 * a, rel=1e-12)
    assert WAVERIDER_AERO_PRINTED.cl(a) == WAVERIDER_AERO.cl(a)


def test_aero_coefficients_are_tuples_and_callables():
    assert WING_BODY_AERO.cl == (-0.034, 0.93)
    assert WING_BODY_AERO.cd == (0.037, -0.01, 0.736, 0.937)
    custom = PolynomialAero("flat", cl=[0.0, 2.0], cd=[0.05])
    np.testing.assert_allclose(custom.cl(np.array([0.1, 0.2])), [0.2, 0.4])
    assert np.shape(custom.cd(np.zeros((2, 3)))) == (2, 3)  # constant polynomial keeps the shape
    with pytest.raises(ValueError, match="cd"):
        PolynomialAero("bad", cl=(0.0, 1.0), cd=())


@pytest.mark.parametrize(
    "aero, ld_lo, ld_hi, deg_lo, deg_hi",
    [
        (WING_BODY_AERO, 2.05, 2.20, 11.0, 13.5),  # study: 2.123 at 12.36 deg ("close to 2.0")
        (WAVERIDER_AERO, 3.45, 3.60, 10.5, 12.5),  # study: 3.530 at 11.30 deg ("greater than 3")
        (WING_BODY_AERO_PRINTED, 2.78, 2.87, 11.0, 13.0),  # printed eq. 3: 2.823 at 11.95 deg
        (WAVERIDER_AERO_PRINTED, 7.70, 7.85, 9.0, 10.5),  # printed eq. 5: 7.780 at 9.68 deg
    ],
)
def test_max_lift_to_drag(aero, ld_lo, ld_hi, deg_lo, deg_hi):
    alpha_star, ld_max = aero.max_lift_to_drag()
    assert ld_lo < ld_max < ld_hi
    assert deg_lo < alpha_star / DEG < deg_hi
    grid = np.linspace(-10 * DEG, 50 * DEG, 200001)
    brute = aero.lift_to_drag(grid)
    assert ld_max == pytest.approx(brute.max(), rel=1e-9)  # exact root beats the grid
    assert ld_max >= brute.max()


def test_max_lift_to_drag_rejects_vanishing_drag():
    with pytest.raises(ValueError, match="vanishes"):
        PolynomialAero("bad", cl=(0.0, 1.0), cd=(0.0, 1.0)).max_lift_to_drag()


# ----------------------------------------------------------------------------- heating
def test_heat_rate_wing_body_45km_3p8kms():
    # rho(45 km) = 1.225 exp(-6.25) = 1.225 * 0.00193045 = 0.00236481 kg/m^3, sqrt = 0.0486293
    # K / sqrt(R_N) = 0.5 * 18300e4 / sqrt(0.075) = 9.15e7 / 0.2738613 = 3.341108e8
    # (3800 / 1e4)^3.05 = exp(3.05 ln 0.38) = 0.0522805
    # Qdot = 3.341108e8 * 0.0486293 * 0.0522805 = 8.4943e5 W/m^2 = 0.85 MW/m^2.
    # Plausible: the paper says the WB reaches its 1.0 MW/m^2 limit "approximately at 45 km
    # and 3.8 km/s"; 0.85 MW/m^2 is 15 % below, i.e. the limit is met ~2.4 km lower.
    rho = EARTH_EXPONENTIAL.density(45e3)
    qdot = STAGNATION_HEATING.heat_rate(rho, 3800.0, WING_BODY.nose_radius)
    assert qdot == pytest.approx(8.49431e5, rel=1e-5)
    assert 0.5e6 < qdot < 1.5e6
    # Same flight condition, WR nose: 5 times more (eq. 23).
    qdot_wr = STAGNATION_HEATING.heat_rate(rho, 3800.0, WAVERIDER.nose_radius)
    assert qdot_wr / qdot == pytest.approx(5.0, rel=1e-14)


@pytest.mark.parametrize(
    "qdot_mw, paper_k, rel",
    [
        # (1e6 / (5.67e-8 * 0.8))^0.25 = (2.2046e13)^0.25 = 2166.9 K; paper "approximately 2170".
        (1.0, 2170.0, 3e-3),
        # 2166.9 * 1.5^0.25 = 2398.0 K; paper 2400.
        (1.5, 2400.0, 3e-3),
        # 2166.9 * 5^0.25 = 3240.2 K; paper 3240.
        (5.0, 3240.0, 1e-3),
        # 2166.9 * 7.5^0.25 = 3585.9 K; paper 3600 (0.4 % off: rounded to the nearest 100 K).
        (7.5, 3600.0, 5e-3),
    ],
)
def test_wall_temperature_against_paper(qdot_mw, paper_k, rel):
    T = wall_temperature(qdot_mw * 1e6)
    assert T == pytest.approx(paper_k, rel=rel)
    assert heat_rate_limit_for_temperature(T) == pytest.approx(qdot_mw * 1e6, rel=1e-13)


def test_carbon_carbon_limit():
    # Paper: 3073 K "corresponds to approximately 4.0 MW/m^2"; 5.67e-8*0.8*3073^4 = 4.045 MW/m^2.
    assert heat_rate_limit_for_temperature(3073.0) == pytest.approx(4.045e6, rel=1e-3)


def test_equivalent_heat_rate_limit_factor_five():
    # eq. 23: sqrt(0.075 / 0.003) = sqrt(25) = 5; 1.5 -> 7.5 and 1.0 -> 5.0 MW/m^2 (Table 2).
    assert equivalent_heat_rate_limit(1.0, 0.075, 0.003) == pytest.approx(5.0, rel=1e-14)
    np.testing.assert_allclose(equivalent_heat_rate_limit(np.array([1.5e6, 1.0e6]), 0.075, 0.003), [7.5e6, 5.0e6])


def test_heat_load_trapezoid():
    t = np.linspace(0.0, 10.0, 11)
    assert heat_load(t, np.full_like(t, 1e6)) == pytest.approx(1e7)  # 1 MW/m^2 for 10 s
    assert heat_load(t, 2.0 * t) == pytest.approx(100.0)  # int_0^10 2t dt, exact for linear
    running = cumulative_heat_load(t, 2.0 * t)
    np.testing.assert_allclose(running, t**2, atol=1e-12)
    with pytest.raises(ValueError, match="last axis"):
        heat_load(t, np.ones(5))


# ----------------------------------------------------------------------------- loads
def test_dynamic_pressure_terminal():
    # q = 0.5 * 1.225 * 720^2 = 0.6125 * 518400 = 317520 Pa (the paper's "about 320 kPa").
    assert dynamic_pressure(EARTH_EXPONENTIAL.density(0.0), 720.0) == pytest.approx(317520.0, rel=1e-14)


def test_lift_drag_accelerations_hand_value():
    # WB at 12 deg, sea level, 720 m/s: q S / m = 317520 * 2.5 / 1000 = 793.8 m/s^2
    # L = 0.1607787 * 793.8 = 127.626 m/s^2, D = 0.0757984 * 793.8 = 60.169 m/s^2.
    L, D = lift_drag_accelerations(12 * DEG, 1.225, 720.0, WING_BODY_AERO, 2.5, 1000.0)
    assert L == pytest.approx(0.1607787445 * 793.8, rel=1e-9)
    assert D == pytest.approx(0.0757984386 * 793.8, rel=1e-9)


def test_normal_load_sanity():
    g = 9.8
    assert normal_load(9.8, 5.0, 0.0, g) == pytest.approx(1.0)  # alpha = 0: n_z = L / g
    assert normal_load(3.0, 9.8, math.pi / 2, g) == pytest.approx(1.0)  # alpha = 90 deg: D / g
    # 12 deg, L = 10 g, D = L / 2.12: n_z = 10 cos 12 + 4.717 sin 12 = 9.7815 + 0.9807 = 10.762
    assert normal_load(98.0, 98.0 / 2.12, 12 * DEG, g) == pytest.approx(10.7622, rel=1e-4)
    assert normal_load(-30.0, 5.0, -5 * DEG, g) < 0  # terminal dive: negative g (section 6)


# ----------------------------------------------------------------------------- limits
def test_dynamic_pressure_bound_is_exact():
    h = np.linspace(0.0, 80e3, 41)
    v_max = dynamic_pressure_velocity_bound(h, 320e3)
    q = dynamic_pressure(EARTH_EXPONENTIAL.density(h), v_max)
    np.testing.assert_allclose(q, 320e3, rtol=1e-12)
    # Closed form: sqrt(2 q_max / rho0) exp(h / (2 beta)); sea level sqrt(640e3 / 1.225) = 722.8 m/s.
    np.testing.assert_allclose(v_max, np.sqrt(2 * 320e3 / 1.225) * np.exp(h / 14400.0), rtol=1e-13)
    assert v_max[0] == pytest.approx(722.80, rel=1e-4)


@pytest.mark.parametrize("veh, qdot_max", [(WING_BODY, 1.0e6), (WING_BODY, 1.5e6), (WAVERIDER, 7.5e6)])
def test_heat_rate_bound_is_exact(veh, qdot_max):
    h = np.linspace(0.0, 80e3, 41)
    v_max = heat_rate_velocity_bound(h, qdot_max, veh.nose_radius)
    qdot = STAGNATION_HEATING.heat_rate(EARTH_EXPONENTIAL.density(h), v_max, veh.nose_radius)
    np.testing.assert_allclose(qdot, qdot_max, rtol=1e-12)
    c = (qdot_max * np.sqrt(veh.nose_radius) / (STAGNATION_HEATING.coefficient * np.sqrt(1.225))) ** (1 / 3.05)
    np.testing.assert_allclose(v_max, 1e4 * c * np.exp(h / (2 * 3.05 * 7200.0)), rtol=1e-12)


def test_heat_rate_bound_matches_paper_point():
    # WB at 1.0 MW/m^2 and 45 km: V_max = 3800 * (1e6 / 8.4943e5)^(1/3.05) = 3800 * 1.0549 = 4009 m/s.
    assert heat_rate_velocity_bound(45e3, 1.0e6, 0.075) == pytest.approx(4008.6, rel=1e-3)


def test_infinite_limits_give_infinite_bounds():
    assert np.isinf(heat_rate_velocity_bound(np.array([10e3, 50e3]), np.inf, 0.075)).all()
    assert np.isinf(dynamic_pressure_velocity_bound(10e3, np.inf))


@pytest.mark.parametrize(
    "bound",
    [
        lambda h: dynamic_pressure_velocity_bound(h, 320e3),
        lambda h: heat_rate_velocity_bound(h, 1.0e6, 0.075),
        lambda h: heat_rate_velocity_bound(h, 7.5e6, 0.003),
    ],
)
def test_velocity_bound_tangent_is_conservative(bound):
    # Convex V_max(h): every tangent lies below the curve, so the linearization is an inner one.
    h = np.linspace(0.0, 90e3, 181)
    for h_k in (5e3, 30e3, 60e3):
        slope = cs_derivative(bound, np.array(h_k))
        tangent = bound(h_k) + slope * (h - h_k)
        assert np.all(tangent <= bound(h) * (1 + 1e-12))


# ----------------------------------------------------------------------------- ballistic, ranges
def test_burnout_speed_2000_km():
    # R/222.4 = 8.993 deg, tan = 0.158256; 45 - R/444.8 = 40.504 deg, tan = 0.854189
    # V = 11.19 * sqrt(0.158256 * 0.854189) = 11.19 * 0.367672 = 4.11425 km/s (paper: 4.113).
    assert burnout_speed(2000.0) == pytest.approx(4114.21, rel=1e-5)
    assert burnout_speed(2000.0) == pytest.approx(4113.0, rel=1e-3)
    assert np.shape(burnout_speed(np.array([1000.0, 2000.0, 3000.0]))) == (3,)


def test_ranges():
    assert downrange(0.1) == pytest.approx(637.8e3)
    assert crossrange(800e3 / R_EARTH) == pytest.approx(800e3)
    assert crossrange(1.0, radius=1.0) == 1.0


# ----------------------------------------------------------------------------- vehicles
def test_vehicle_data():
    assert WING_BODY.mass == 1000.0 and WING_BODY.ref_area == pytest.approx(2.5)
    assert WING_BODY.wing_loading == pytest.approx(400.0)
    assert WING_BODY.nose_radius == 0.075 and WING_BODY.aero is WING_BODY_AERO
    assert WAVERIDER.nose_radius == 0.003 and WAVERIDER.aero is WAVERIDER_AERO
    assert WAVERIDER.wing_loading == pytest.approx(400.0)


def test_vehicle_lookup():
    assert vehicle("WB") is WING_BODY
    assert vehicle("wr") is WAVERIDER
    assert vehicle("Wb", drag="PRINTED").aero is WING_BODY_AERO_PRINTED
    assert vehicle("WR", drag="printed").aero is WAVERIDER_AERO_PRINTED
    assert vehicle("wr", "printed").nose_radius == 0.003
    with pytest.raises(ValueError, match=r"name='XB'.*'WB'.*'WR'.*Fix"):
        vehicle("XB")
    with pytest.raises(ValueError, match=r"drag='wind'.*'study'.*'printed'.*Fix"):
        vehicle("WB", drag="wind")


def test_vehicle_variants_do_not_mutate():
    heavy = dataclasses.replace(WING_BODY, mass=2000.0)
    assert heavy.wing_loading == pytest.approx(800.0)
    assert WING_BODY.mass == 1000.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        WING_BODY.mass = 5.0  # type: ignore[misc]
    built = Vehicle.from_wing_loading("x", 500.0, 250.0, 0.1, WAVERIDER_AERO)
    assert built.ref_area == pytest.approx(2.0)
    with pytest.raises(ValueError, match="nose_radius"):
        Vehicle("bad", 1.0, 1.0, 0.0, WAVERIDER_AERO)
    with pytest.raises(ValueError, match="aero"):
        Vehicle("bad", 1.0, 1.0, 1.0, aero=object())


# ----------------------------------------------------------------------------- equations of motion
def test_eom_level_flight_zero_lift():
    # gamma = 0 and C_L = 0 (alpha = 0.034 / 0.93): dgamma = -(g - V^2/r) / V, dr = 0, dV = -D.
    r, V = R_EARTH + 40e3, 3000.0
    alpha0 = 0.034 / 0.93
    d = point_mass_3dof(r, 0.0, 0.0, V, 0.0, math.pi / 2, alpha0, 0.3, vehicle=WING_BODY)
    g = MU_EARTH / r**2
    assert d["gamma"] == pytest.approx(-(g - V**2 / r) / V, rel=1e-12)
    assert d["r"] == 0.0
    _, D = lift_drag_accelerations(alpha0, EARTH_EXPONENTIAL.density(40e3), V, WING_BODY_AERO, 2.5, 1000.0)
    assert d["V"] == pytest.approx(-D, rel=1e-14)
    assert d["psi"] == pytest.approx(0.0, abs=1e-18)  # no lift, equator: no turn


def test_eom_heading_orientation():
    r, V = R_EARTH + 80e3, 4113.0
    east = point_mass_3dof(r, 0.0, 0.0, V, 0.0, math.pi / 2, 12 * DEG, 0.0, vehicle=WING_BODY)
    assert east["theta"] == pytest.approx(V / r, rel=1e-14)  # eastward: longitude grows
    assert abs(east["phi"]) < 1e-15 * east["theta"]  # ... latitude does not
    north = point_mass_3dof(r, 0.0, 0.0, V, 0.0, 0.0, 12 * DEG, 0.0, vehicle=WING_BODY)
    assert north["phi"] == pytest.approx(V / r, rel=1e-14)  # psi = 0 is due north
    assert north["theta"] == 0.0
    # From an eastward start a negative bank turns the heading north (psi decreases).
    banked = point_mass_3dof(r, 0.0, 0.0, V, 0.0, math.pi / 2, 12 * DEG, -30 * DEG, vehicle=WING_BODY)
    assert banked["psi"] < 0.0


def test_eom_gravity_term_and_flight_path():
    # Zero-lift dive gamma = -15 deg: dr = V sin(gamma); dV includes -g sin(gamma) > 0.
    r, V, gam = R_EARTH + 80e3, 4113.0, -15 * DEG
    d = point_mass_3dof(r, 0, 0, V, gam, math.pi / 2, 0.034 / 0.93, 0.0, vehicle=WING_BODY)
    assert d["r"] == pytest.approx(V * math.sin(gam))
    assert d["V"] > 0.0  # D is tiny at 80 km


def test_eom_east_convention_matches_north():
    r, th, ph, V, gam, psi, al, sg = STATES.T
    north = point_mass_3dof(r, th, ph, V, gam, psi, al, sg, vehicle=WING_BODY)
    east = point_mass_3dof(r, th, ph, V, gam, math.pi / 2 - psi, al, sg, vehicle=WING_BODY, heading_convention="east")
    for key in ("r", "theta", "phi", "V", "gamma"):
        np.testing.assert_allclose(east[key], north[key], rtol=1e-13, atol=1e-18)
    np.testing.assert_allclose(east["psi"], -north["psi"], rtol=1e-13, atol=1e-18)
    with pytest.raises(ValueError, match="heading_convention"):
        point_mass_3dof(*STATES[0], vehicle=WING_BODY, heading_convention="south")


def test_eom_broadcasting_and_keys():
    r = (R_EARTH + np.array([20e3, 40e3, 60e3]))[:, None]
    alpha = np.linspace(-5, 40, 4)[None, :] * DEG
    d = point_mass_3dof(r, 0.0, 0.1, 3000.0, -0.1, 1.2, alpha, 0.2, vehicle=WAVERIDER)
    assert set(d) == {"r", "theta", "phi", "V", "gamma", "psi"} == set(phys.STATE_NAMES)
    assert all(np.shape(v) == (3, 4) for v in d.values())


def test_eom_same_values_with_and_without_the_common_shape_fast_path():
    cols = [np.ascontiguousarray(c) for c in STATES.T]  # 8 arrays of one shape and dtype
    fast = point_mass_3dof(*cols, vehicle=WING_BODY)
    mixed = point_mass_3dof(*cols[:-1], list(cols[-1]), vehicle=WING_BODY)  # broadcast path
    cplx = point_mass_3dof(*(c + 0j for c in cols), vehicle=WING_BODY)  # complex fast path
    for key in fast:
        np.testing.assert_array_equal(fast[key], mixed[key])
        np.testing.assert_allclose(cplx[key].real, fast[key], rtol=1e-14, atol=0.0)
        assert fast[key].dtype == float and cplx[key].dtype == complex


def test_eom_pluggable_models():
    class UserAtmosphere:
        """A user atmosphere (another exponential), analytic ops only."""

        def density(self, h):
            return 1.2 * np.exp(-h / 8000.0)

    class ConstantGravity:
        radius = R_EARTH

        def acceleration(self, r):
            return 9.81 + 0.0 * r

        def altitude(self, r):
            return r - self.radius

    class LinearAero:
        def cl(self, a):
            return 1.5 * a

        def cd(self, a):
            return 0.05 + 1.0 * a**2

    user = Vehicle("user", 500.0, 1.0, 0.1, LinearAero())
    x = STATES[1].copy()
    d = point_mass_3dof(*x, vehicle=user, atmosphere=UserAtmosphere(), gravity=ConstantGravity())
    rho = 1.2 * math.exp(-45e3 / 8000.0)
    D = (0.05 + x[6] ** 2) * 0.5 * rho * x[3] ** 2 * 1.0 / 500.0
    assert d["V"] == pytest.approx(-D - 9.81 * math.sin(x[4]), rel=1e-13)
    q = flight_quantities(*x, vehicle=user, atmosphere=UserAtmosphere(), gravity=ConstantGravity())
    assert q["rho"] == pytest.approx(rho)
    assert isinstance(UserAtmosphere(), phys.AtmosphereModel)


def test_flight_quantities():
    t = np.array([0.0, 10.0, 20.0, 30.0])
    r, th, ph, V, gam, psi, al, sg = STATES.T
    q = flight_quantities(r, th, ph, V, gam, psi, al, sg, vehicle=WING_BODY, t=t)
    expected = {
        "h", "rho", "g", "q", "heat_rate", "CL", "CD", "L", "D", "n_z", "L_over_D",
        "wall_temperature", "downrange", "crossrange", "heat_load",
    }
    assert set(q) == expected
    assert all(np.shape(v) == (4,) for v in q.values())
    np.testing.assert_allclose(q["h"], r - R_EARTH)
    np.testing.assert_allclose(q["heat_rate"][1], 8.49431e5, rtol=1e-5)  # 45 km, 3.8 km/s
    np.testing.assert_allclose(q["n_z"], (q["L"] * np.cos(al) + q["D"] * np.sin(al)) / q["g"])
    np.testing.assert_allclose(q["crossrange"], R_EARTH * ph)
    assert q["heat_load"][0] == 0.0 and np.all(np.diff(q["heat_load"]) > 0)
    np.testing.assert_allclose(q["L_over_D"], WING_BODY_AERO.lift_to_drag(al))


# ----------------------------------------------------------------------------- complex step
H_GRID = np.linspace(0.0, 85e3, 18)
R_GRID = R_EARTH + H_GRID
ALPHA_GRID = np.linspace(-10, 50, 13) * DEG
V_GRID = np.linspace(700.0, 4200.0, 18)
RHO_GRID = EARTH_EXPONENTIAL.density(H_GRID)

# (function, points[, step floor]): the finite-difference step is 1e-6 * max(|x|, floor).
ELEMENTWISE_CASES = {
    "density": (EARTH_EXPONENTIAL.density, H_GRID, 1e5),
    "gravity": (EARTH_GRAVITY.acceleration, R_GRID),
    "altitude": (EARTH_GRAVITY.altitude, R_GRID),
    "radius_from_altitude": (EARTH_GRAVITY.radius_from_altitude, H_GRID, 1e5),
    "cl_wb": (WING_BODY_AERO.cl, ALPHA_GRID),
    "cd_wb": (WING_BODY_AERO.cd, ALPHA_GRID),
    "cd_wr_printed": (WAVERIDER_AERO_PRINTED.cd, ALPHA_GRID),
    "ld_wr": (WAVERIDER_AERO.lift_to_drag, ALPHA_GRID),
    "heat_rate_rho": (lambda x: STAGNATION_HEATING.heat_rate(x, 3000.0, 0.075), RHO_GRID, 1e-12),
    "heat_rate_V": (lambda x: STAGNATION_HEATING.heat_rate(0.01, x, 0.075), V_GRID),
    "heat_rate_RN": (lambda x: STAGNATION_HEATING.heat_rate(0.01, 3000.0, x), np.array([0.003, 0.075])),
    "q_rho": (lambda x: dynamic_pressure(x, 3000.0), RHO_GRID, 1e-12),
    "q_V": (lambda x: dynamic_pressure(0.01, x), V_GRID),
    "L_alpha": (lambda x: lift_drag_accelerations(x, 0.01, 3000.0, WING_BODY_AERO, 2.5, 1e3)[0], ALPHA_GRID),
    "D_alpha": (lambda x: lift_drag_accelerations(x, 0.01, 3000.0, WING_BODY_AERO, 2.5, 1e3)[1], ALPHA_GRID),
    "L_V": (lambda x: lift_drag_accelerations(0.2, 0.01, x, WING_BODY_AERO, 2.5, 1e3)[0], V_GRID),
    "D_rho": (lambda x: lift_drag_accelerations(0.2, x, 3000.0, WING_BODY_AERO, 2.5, 1e3)[1], RHO_GRID, 1e-12),
    "nz_alpha": (lambda x: normal_load(50.0, 20.0, x, 9.8), ALPHA_GRID),
    "nz_L": (lambda x: normal_load(x, 20.0, 0.3, 9.8), V_GRID / 100),
    "nz_g": (lambda x: normal_load(50.0, 20.0, 0.3, x), np.array([9.5, 9.8])),
    "wall_temperature": (wall_temperature, np.array([1e5, 1e6, 7.5e6])),
    "qdot_for_T": (heat_rate_limit_for_temperature, np.array([1500.0, 3000.0])),
    "q_bound": (lambda h: dynamic_pressure_velocity_bound(h, 320e3), H_GRID, 1e5),
    "qdot_bound_wb": (lambda h: heat_rate_velocity_bound(h, 1.0e6, 0.075), H_GRID, 1e5),
    "qdot_bound_wr": (lambda h: heat_rate_velocity_bound(h, 7.5e6, 0.003), H_GRID, 1e5),
    "downrange": (downrange, np.array([0.0, 0.1])),
    "crossrange": (crossrange, np.array([0.0, 0.1])),
}


@pytest.mark.parametrize("name", sorted(ELEMENTWISE_CASES))
def test_complex_step_matches_finite_difference(name):
    f, x, *floor = ELEMENTWISE_CASES[name]
    assert_cs_matches_fd(f, x, *floor)


@pytest.mark.parametrize("veh", [WING_BODY, WAVERIDER], ids=["WB", "WR"])
@pytest.mark.parametrize("convention", ["north", "east"])
@pytest.mark.parametrize("j", range(8), ids=["r", "theta", "phi", "V", "gamma", "psi", "alpha", "sigma"])
def test_eom_complex_step_jacobian(veh, convention, j):
    def f(xj):
        args = [STATES[:, k] for k in range(8)]
        args[j] = xj
        d = point_mass_3dof(*args, vehicle=veh, heading_convention=convention)
        return np.stack([d[k] for k in phys.STATE_NAMES])

    x = STATES[:, j]
    out = f(x + 1j * CS_STEP)
    assert np.iscomplexobj(out)
    cs = np.imag(out) / CS_STEP
    fd = fd_derivative(f, x)
    # Rows have very different scales (rad/s vs m/s); compare each row to its own scale.
    for row_cs, row_fd in zip(cs, fd):
        scale = np.max(np.abs(row_fd)) + 1e-300
        np.testing.assert_allclose(row_cs, row_fd, rtol=1e-5, atol=1e-6 * scale)


@pytest.mark.parametrize("veh", [WING_BODY, WAVERIDER], ids=["WB", "WR"])
@pytest.mark.parametrize("convention", ["north", "east"])
def test_eom_analytic_jacobian_equals_complex_step(veh, convention):
    """point_mass_3dof_jacobian (what the reentry models give the solver) against the
    complex step of point_mass_3dof, column by column, each row on its own scale; with a
    non-default atmosphere and gravity so that their derivatives enter too."""
    atm = phys.ExponentialAtmosphere(rho0=1.1, scale_height=7000.0)
    grav = phys.InverseSquareGravity(mu=3.9e14, radius=6.4e6)
    kw = dict(vehicle=veh, heading_convention=convention, atmosphere=atm, gravity=grav)
    args = [STATES[:, k] for k in range(8)]
    A, B = phys.point_mass_3dof_jacobian(*args, **kw)
    K = STATES.shape[0]
    assert A.shape == (6, 6, K) and B.shape == (6, 2, K)
    J = np.concatenate([A, B], axis=1)
    for j in range(8):
        pert = [np.asarray(a, complex) for a in args]
        pert[j] = pert[j] + 1j * CS_STEP
        d = point_mass_3dof(*pert, **kw)
        cs = np.stack([np.imag(d[k]) / CS_STEP for k in phys.STATE_NAMES])
        for i in range(6):
            scale = np.max(np.abs(cs[i])) + np.max(np.abs(J[i])) * 1e-3 + 1e-300
            np.testing.assert_allclose(J[i, j], cs[i], rtol=0, atol=1e-13 * scale,
                                       err_msg=f"d f_{phys.STATE_NAMES[i]} / d x_{j}")
    assert np.count_nonzero(np.abs(J) > 0) > 20 * K  # not a vacuous comparison


_ANALYTIC_FUNCTIONS = [
    phys.ExponentialAtmosphere.density,
    phys.InverseSquareGravity.acceleration,
    phys.InverseSquareGravity.altitude,
    phys.InverseSquareGravity.radius_from_altitude,
    phys.AscendingPolynomial.__call__,
    phys.PolynomialAero.lift_to_drag,
    phys.StagnationHeating.heat_rate,
    phys.wall_temperature,
    phys.heat_rate_limit_for_temperature,
    phys.equivalent_heat_rate_limit,
    phys.dynamic_pressure,
    phys.lift_drag_accelerations,
    phys.normal_load,
    phys.dynamic_pressure_velocity_bound,
    phys.heat_rate_velocity_bound,
    phys.point_mass_3dof,
    phys.downrange,
    phys.crossrange,
]
_BANNED_CALLS = {"abs", "float", "int", "min", "max", "round"}
_BANNED_ATTRS = {
    "abs", "absolute", "fabs", "maximum", "minimum", "fmax", "fmin", "clip", "where", "sign",
    "heaviside", "real", "imag", "floor", "ceil", "max", "min", "select", "piecewise",
}


@pytest.mark.parametrize("func", _ANALYTIC_FUNCTIONS, ids=lambda f: f.__qualname__)
def test_analytic_functions_use_no_branching_ops(func):
    tree = ast.parse(textwrap.dedent(inspect.getsource(func)))
    for node in ast.walk(tree):
        assert not isinstance(node, (ast.Compare, ast.IfExp)), f"comparison in {func.__qualname__}"
        if isinstance(node, ast.Call):
            target = node.func
            if isinstance(target, ast.Name):
                assert target.id not in _BANNED_CALLS, f"{target.id}() in {func.__qualname__}"
            if isinstance(target, ast.Attribute):
                assert target.attr not in _BANNED_ATTRS, f".{target.attr}() in {func.__qualname__}"
                base = target.value
                assert not (isinstance(base, ast.Name) and base.id in {"math", "cmath"}), (
                    f"math.* in {func.__qualname__}"
                )


# ----------------------------------------------------------------------------- isolation
def test_physics_imports_no_solver_module():
    # Fresh interpreter; the parent package is stubbed so only physics' own imports count.
    code = textwrap.dedent(
        f"""
        import sys, types
        pkg = types.ModuleType("scvx_reentry")
        pkg.__path__ = [{str(REPO_ROOT / "scvx_reentry")!r}]
        sys.modules["scvx_reentry"] = pkg
        before = set(sys.modules)
        import scvx_reentry.physics
        new = set(sys.modules) - before
        banned = ("cvxpy", "clarabel", "scipy", "casadi", "matplotlib")
        bad = sorted(m for m in new if m.split(".")[0] in banned
                     or (m.startswith("scvx_reentry.") and not m.startswith("scvx_reentry.physics")))
        print(repr(bad))
        """
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO_ROOT, timeout=60
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


def test_physics_sources_import_only_allowed_modules():
    allowed = {"numpy", "math", "dataclasses", "typing", "__future__"}
    for path in (REPO_ROOT / "scvx_reentry" / "physics").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    assert alias.name.split(".")[0] in allowed, f"{path.name}: import {alias.name}"
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                assert node.module.split(".")[0] in allowed, f"{path.name}: from {node.module}"
