"""Three-degree-of-freedom point-mass equations of motion (Rizvi et al. 2012, eqs. 6-11).

Non-rotating spherical Earth, no thrust. Two corrections to the printed equations
(see REFERENCE.md):

1. Eq. 10 is used in its standard form dgamma = [L cos(sigma) - (g - V^2/r) cos(gamma)] / V;
   the print lacks the 1/V on the lift term.
2. The heading psi is measured from north (eqs. 7-8: dtheta ~ sin(psi), dphi ~ cos(psi)), so
   an eastward equatorial start is psi = pi/2, not the printed psi(0) = 0.

With the paper's sign in eq. 11, positive bank sigma turns the heading clockwise (from north
towards east); from an eastward start a negative bank turns north and raises the latitude.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from ._arrays import as_array
from .atmosphere import EARTH_EXPONENTIAL
from .constants import EMISSIVITY
from .gravity import EARTH_GRAVITY
from .heating import STAGNATION_HEATING, StagnationHeating, cumulative_heat_load, wall_temperature
from .loads import dynamic_pressure, lift_drag_accelerations, normal_load
from .protocols import AtmosphereModel, GravityModel
from .ranges import crossrange, downrange
from .vehicles import Vehicle

#: State names, in the order of the equations of motion (eqs. 6-11).
STATE_NAMES: tuple[str, ...] = ("r", "theta", "phi", "V", "gamma", "psi")

#: Control names: angle of attack and bank angle [rad].
CONTROL_NAMES: tuple[str, ...] = ("alpha", "sigma")

#: Accepted values of ``heading_convention``.
HEADING_CONVENTIONS: tuple[str, ...] = ("north", "east")


def _heading_from_east(heading_convention: str) -> bool:
    # Validated outside the dynamics so that point_mass_3dof holds no comparisons.
    if heading_convention not in HEADING_CONVENTIONS:
        raise ValueError(
            f"heading_convention={heading_convention!r} is not allowed; use 'north' (psi from "
            "north, clockwise, the paper's eqs. 7-11; east is psi = pi/2) or 'east' (psi from "
            "east towards north; east is psi = 0)."
        )
    return heading_convention == "east"


def point_mass_3dof(
    r: npt.ArrayLike,
    theta: npt.ArrayLike,
    phi: npt.ArrayLike,
    V: npt.ArrayLike,
    gamma: npt.ArrayLike,
    psi: npt.ArrayLike,
    alpha: npt.ArrayLike,
    sigma: npt.ArrayLike,
    *,
    vehicle: Vehicle,
    atmosphere: AtmosphereModel = EARTH_EXPONENTIAL,
    gravity: GravityModel = EARTH_GRAVITY,
    heading_convention: str = "north",
) -> dict[str, np.ndarray]:
    """Time derivatives of the 3-DOF point-mass state (Rizvi et al. 2012, eqs. 6-11).

    dr = V sin(gamma)                                                   (eq. 6)
    dtheta = V cos(gamma) sin(psi) / (r cos(phi))                       (eq. 7)
    dphi = V cos(gamma) cos(psi) / r                                    (eq. 8)
    dV = -D - g sin(gamma)                                              (eq. 9)
    dgamma = [L cos(sigma) - (g - V^2/r) cos(gamma)] / V                (eq. 10, corrected)
    dpsi = [L sin(sigma) / cos(gamma) + V^2 cos(gamma) sin(psi) tan(phi) / r] / V   (eq. 11)

    with L, D = C_{L,D}(alpha) rho V^2 S / (2 m), rho = rho(r - r_e) (eq. 1), g = mu / r^2
    (eq. 16). Complex-step safe and vectorized: all inputs broadcast together, float or
    complex; every output has the broadcast shape.

    Parameters
    ----------
    r : array_like
        Radial distance [m].
    theta : array_like
        Longitude [rad] (does not enter the right-hand side; kept for a uniform signature).
    phi : array_like
        Latitude [rad].
    V : array_like
        Speed [m/s], positive.
    gamma : array_like
        Flight-path angle [rad], positive up.
    psi : array_like
        Heading [rad]; from north, clockwise (default), or from east towards north.
    alpha : array_like
        Angle of attack [rad].
    sigma : array_like
        Bank angle [rad], sign as in eq. 11.
    vehicle : Vehicle
        Any object with ``mass`` [kg], ``ref_area`` [m^2] and ``aero`` (``cl``/``cd`` of alpha).
    atmosphere : AtmosphereModel, optional
        Any object with ``density(h)``; default the exponential atmosphere of eq. 1.
    gravity : GravityModel, optional
        Any object with ``acceleration(r)`` and ``altitude(r)``; default eq. 16.
    heading_convention : {"north", "east"}, optional
        "north": psi from north, clockwise, exactly eqs. 7, 8, 11 (east is psi = pi/2).
        "east": psi_e = pi/2 - psi_north (east is psi = 0); the bank sign keeps its physical
        meaning, so a control history gives the same trajectory in both conventions.

    Returns
    -------
    dict of str to ndarray
        Keys "r" [m/s], "theta" [rad/s], "phi" [rad/s], "V" [m/s^2], "gamma" [rad/s],
        "psi" [rad/s]; each with the broadcast shape of the inputs.

    Raises
    ------
    ValueError
        If ``heading_convention`` is not "north" or "east".
    """
    from_east = _heading_from_east(heading_convention)
    r, theta, phi, V = as_array(r), as_array(theta), as_array(phi), as_array(V)
    gamma, psi, alpha, sigma = as_array(gamma), as_array(psi), as_array(alpha), as_array(sigma)

    rho = atmosphere.density(gravity.altitude(r))
    g = gravity.acceleration(r)
    L, D = lift_drag_accelerations(alpha, rho, V, vehicle.aero, vehicle.ref_area, vehicle.mass)

    sin_g, cos_g = np.sin(gamma), np.cos(gamma)
    if from_east:
        # psi_e = pi/2 - psi_n: sin(psi_n) = cos(psi_e), cos(psi_n) = sin(psi_e), dpsi_e = -dpsi_n.
        east_part, north_part, turn_sign = np.cos(psi), np.sin(psi), -1.0
    else:
        east_part, north_part, turn_sign = np.sin(psi), np.cos(psi), 1.0

    V_cos_g, V2 = V * cos_g, V**2
    d_r = V * sin_g
    d_theta = V_cos_g * east_part / (r * np.cos(phi))
    d_phi = V_cos_g * north_part / r
    d_V = -D - g * sin_g
    d_gamma = (L * np.cos(sigma) - (g - V2 / r) * cos_g) / V
    d_psi = turn_sign * (L * np.sin(sigma) / cos_g + V2 * cos_g * east_part * np.tan(phi) / r) / V

    out = {"r": d_r, "theta": d_theta, "phi": d_phi, "V": d_V, "gamma": d_gamma, "psi": d_psi}
    if _one_shape_and_dtype((r, theta, phi, V, gamma, psi, alpha, sigma)):
        return out  # the batched calls of the SCvx loop: about a tenth of the call saved
    # Adding a broadcast zero gives every output the common shape and dtype (analytic, exact).
    zero = 0.0 * (r + theta + phi + V + gamma + psi + alpha + sigma)
    return {k: v + zero for k, v in out.items()}


#: Layout of the constants array of :func:`point_mass_3dof_point`: ``[rho0, beta, mu, r_e,
#: S / (2 m), n_L, n_D, cl_0 .. cl_{n_L-1}, cd_0 .. cd_{n_D-1}]``.
POINT_CONSTANTS_HEADER = 7


def point_mass_3dof_constants(vehicle: Vehicle, atmosphere: AtmosphereModel = EARTH_EXPONENTIAL,
                              gravity: GravityModel = EARTH_GRAVITY) -> np.ndarray | None:
    """Constants of :func:`point_mass_3dof_point` for these models, or None when one of them
    is not of the built-in kind it hard-codes (an :class:`ExponentialAtmosphere`, an
    :class:`InverseSquareGravity`, a :class:`PolynomialAero`).

    Returns
    -------
    ndarray, shape (7 + len(cl) + len(cd),) or None
        ``[rho0, beta, mu, r_e, S / (2 m), len(cl), len(cd), cl..., cd...]``.
    """
    from .aerodynamics import PolynomialAero
    from .atmosphere import ExponentialAtmosphere
    from .gravity import InverseSquareGravity

    aero = vehicle.aero
    if not (type(atmosphere) is ExponentialAtmosphere and type(gravity) is InverseSquareGravity
            and type(aero) is PolynomialAero):
        return None
    return np.array([atmosphere.rho0, atmosphere.scale_height, gravity.mu, gravity.radius,
                     vehicle.ref_area / (2.0 * vehicle.mass), len(aero.cl), len(aero.cd),
                     *aero.cl, *aero.cd], dtype=float)


def point_mass_3dof_point(x, u, c, out) -> None:
    """:func:`point_mass_3dof` (heading from north) at ONE point, in plain scalar Python.

    The same equations, written so that numba can compile them (``scvx_reentry[fast]``):
    the RK4 propagation then runs as compiled code instead of 4 numpy calls per substep
    (transcription/compiled.py). Without numba it is only a slow reference.

    Parameters
    ----------
    x : (6,) float array
        ``r, theta, phi, V, gamma, psi`` [m, rad, rad, m/s, rad, rad].
    u : (2,) float array
        ``alpha, sigma`` [rad].
    c : float array
        :func:`point_mass_3dof_constants`.
    out : (6,) float array
        Written with the time derivatives, in the order of :data:`STATE_NAMES`.
    """
    r, phi, V, gamma, psi = x[0], x[2], x[3], x[4], x[5]
    alpha, sigma = u[0], u[1]
    n_l, n_d = int(c[5]), int(c[6])
    rho = c[0] * math.exp(-(r - c[3]) / c[1])
    g = c[2] / r**2
    # ascending polynomials by Horner's rule, as AscendingPolynomial.__call__
    i0 = POINT_CONSTANTS_HEADER
    cl = c[i0 + n_l - 1]
    for i in range(n_l - 2, -1, -1):
        cl = cl * alpha + c[i0 + i]
    i0 += n_l
    cd = c[i0 + n_d - 1]
    for i in range(n_d - 2, -1, -1):
        cd = cd * alpha + c[i0 + i]
    q = c[4] * rho * V**2
    L, D = cl * q, cd * q
    sin_g, cos_g = math.sin(gamma), math.cos(gamma)
    east_part, north_part = math.sin(psi), math.cos(psi)
    V_cos_g, V2 = V * cos_g, V**2
    out[0] = V * sin_g
    out[1] = V_cos_g * east_part / (r * math.cos(phi))
    out[2] = V_cos_g * north_part / r
    out[3] = -D - g * sin_g
    out[4] = (L * math.cos(sigma) - (g - V2 / r) * cos_g) / V
    out[5] = (L * math.sin(sigma) / cos_g + V2 * cos_g * east_part * math.tan(phi) / r) / V


def point_mass_3dof_point_jacobian(x, u, c, A, B) -> None:
    """:func:`point_mass_3dof_jacobian` (heading from north) at ONE point, in plain scalar
    Python that numba can compile: the derivatives of :func:`point_mass_3dof_point`, with
    ``d rho / dr = -rho / beta``, ``dg/dr = -2 mu / r^3`` and the polynomials' derivatives.

    Parameters
    ----------
    x, u, c
        As in :func:`point_mass_3dof_point`.
    A : (6, 6) float array
        Written with ``A[i, j] = d f_i / d x_j`` [SI units].
    B : (6, 2) float array
        Written with ``B[i, j] = d f_i / d u_j``.
    """
    r, phi, V, gamma, psi = x[0], x[2], x[3], x[4], x[5]
    alpha, sigma = u[0], u[1]
    n_l, n_d = int(c[5]), int(c[6])
    rho = c[0] * math.exp(-(r - c[3]) / c[1])
    rho_r = -rho / c[1]
    g = c[2] / r**2
    g_r = -2.0 * c[2] / r**3
    i0 = POINT_CONSTANTS_HEADER
    cl, cl_a = c[i0 + n_l - 1], 0.0
    for i in range(n_l - 2, -1, -1):
        cl_a = cl_a * alpha + cl
        cl = cl * alpha + c[i0 + i]
    i0 += n_l
    cd, cd_a = c[i0 + n_d - 1], 0.0
    for i in range(n_d - 2, -1, -1):
        cd_a = cd_a * alpha + cd
        cd = cd * alpha + c[i0 + i]
    k = c[4]
    qk = k * rho * V**2
    L, D = cl * qk, cd * qk
    L_r, D_r = cl * k * rho_r * V**2, cd * k * rho_r * V**2
    L_V, D_V = 2.0 * L / V, 2.0 * D / V
    L_a, D_a = cl_a * qk, cd_a * qk
    sg, cg = math.sin(gamma), math.cos(gamma)
    cphi, tphi = math.cos(phi), math.tan(phi)
    ss, cs = math.sin(sigma), math.cos(sigma)
    e, nth, e_p, nth_p = math.sin(psi), math.cos(psi), math.cos(psi), -math.sin(psi)
    for i in range(6):
        for j in range(6):
            A[i, j] = 0.0
        B[i, 0] = 0.0
        B[i, 1] = 0.0
    A[0, 3], A[0, 4] = sg, V * cg
    f_th = V * cg * e / (r * cphi)
    A[1, 0], A[1, 2] = -f_th / r, f_th * tphi
    A[1, 3] = cg * e / (r * cphi)
    A[1, 4] = -V * sg * e / (r * cphi)
    A[1, 5] = V * cg * e_p / (r * cphi)
    f_ph = V * cg * nth / r
    A[2, 0], A[2, 3] = -f_ph / r, cg * nth / r
    A[2, 4], A[2, 5] = -V * sg * nth / r, V * cg * nth_p / r
    A[3, 0], A[3, 3], A[3, 4] = -D_r - g_r * sg, -D_V, -g * cg
    B[3, 0] = -D_a
    f_ga = (L * cs - (g - V**2 / r) * cg) / V
    A[4, 0] = (L_r * cs - (g_r + V**2 / r**2) * cg) / V
    A[4, 3] = (L_V * cs + 2.0 * V / r * cg) / V - f_ga / V
    A[4, 4] = (g - V**2 / r) * sg / V
    B[4, 0], B[4, 1] = L_a * cs / V, -L * ss / V
    Vcg = V * cg
    A[5, 0] = L_r * ss / Vcg - Vcg * e * tphi / r**2
    A[5, 2] = Vcg * e / (r * cphi**2)
    A[5, 3] = L_V * ss / Vcg - L * ss / (V * Vcg) + cg * e * tphi / r
    A[5, 4] = L * ss * sg / (Vcg * cg) - V * sg * e * tphi / r
    A[5, 5] = Vcg * e_p * tphi / r
    B[5, 0], B[5, 1] = L_a * ss / Vcg, L * cs / Vcg


def _one_shape_and_dtype(args) -> bool:
    """True when every argument is an ndarray of the first one's shape and dtype (then
    every output of :func:`point_mass_3dof` has them already)."""
    first = args[0]
    if type(first) is not np.ndarray:
        return False
    shape, dtype = first.shape, first.dtype
    for a in args:
        if type(a) is not np.ndarray or a.shape != shape or a.dtype is not dtype:
            return False
    return True


def _complex_step_derivative(fun, x: np.ndarray) -> np.ndarray:
    """``d fun / dx`` of a scalar complex-step-safe function, elementwise (exact)."""
    h = 1e-30
    return np.imag(fun(x + 1j * h)) / h


def point_mass_3dof_jacobian(
    r: npt.ArrayLike,
    theta: npt.ArrayLike,
    phi: npt.ArrayLike,
    V: npt.ArrayLike,
    gamma: npt.ArrayLike,
    psi: npt.ArrayLike,
    alpha: npt.ArrayLike,
    sigma: npt.ArrayLike,
    *,
    vehicle: Vehicle,
    atmosphere: AtmosphereModel = EARTH_EXPONENTIAL,
    gravity: GravityModel = EARTH_GRAVITY,
    heading_convention: str = "north",
) -> tuple[np.ndarray, np.ndarray]:
    """Analytic Jacobians of :func:`point_mass_3dof` with respect to states and controls.

    The derivatives of eqs. 6-11 by the chain rule, with the scalar model functions
    ``rho(h(r))``, ``g(r)``, ``C_L(alpha)`` and ``C_D(alpha)`` differentiated by one complex
    step each, so any complex-step-safe atmosphere, gravity or aerodynamic model works. Exact
    to rounding; with the right-hand side itself, 0.19 ms against 0.23 ms for the
    complex-step Jacobian of the whole right-hand side (8 perturbed directions at once) at
    99 points (benchmarks/bench_engine.py).

    Parameters
    ----------
    r, theta, phi, V, gamma, psi, alpha, sigma, vehicle, atmosphere, gravity, heading_convention
        As in :func:`point_mass_3dof`; real arrays that broadcast together, shape ``S``.

    Returns
    -------
    A : ndarray, shape (6, 6) + S
        ``A[i, j] = d f_i / d x_j`` in the state order of :data:`STATE_NAMES` (SI units).
    B : ndarray, shape (6, 2) + S
        ``B[i, j] = d f_i / d u_j`` for the controls ``(alpha, sigma)``.
    """
    from_east = _heading_from_east(heading_convention)
    r, phi, V, gamma, psi, alpha, sigma = np.broadcast_arrays(
        *(np.asarray(a, float) for a in (r, phi, V, gamma, psi, alpha, sigma)))
    shape = r.shape
    aero = vehicle.aero
    rho = atmosphere.density(gravity.altitude(r))
    rho_r = _complex_step_derivative(lambda x: atmosphere.density(gravity.altitude(x)), r)
    g = gravity.acceleration(r)
    g_r = _complex_step_derivative(gravity.acceleration, r)
    cl, cd = aero.cl(alpha), aero.cd(alpha)
    cl_a = _complex_step_derivative(aero.cl, alpha)
    cd_a = _complex_step_derivative(aero.cd, alpha)
    k = vehicle.ref_area / (2.0 * vehicle.mass)
    qk = k * rho * V**2  # L = C_L qk, D = C_D qk
    L, D = cl * qk, cd * qk
    L_r, D_r = cl * k * rho_r * V**2, cd * k * rho_r * V**2
    L_V, D_V = 2.0 * L / V, 2.0 * D / V
    L_a, D_a = cl_a * qk, cd_a * qk

    sg, cg = np.sin(gamma), np.cos(gamma)
    cphi, tphi = np.cos(phi), np.tan(phi)
    ss, cs = np.sin(sigma), np.cos(sigma)
    if from_east:  # psi_e = pi/2 - psi_n, dpsi_e = -dpsi_n (see point_mass_3dof)
        e, nth, e_p, nth_p, ts = np.cos(psi), np.sin(psi), -np.sin(psi), np.cos(psi), -1.0
    else:
        e, nth, e_p, nth_p, ts = np.sin(psi), np.cos(psi), np.cos(psi), -np.sin(psi), 1.0

    A = np.zeros((6, 6) + shape)
    B = np.zeros((6, 2) + shape)
    # (eq. 6) dr = V sin(gamma)
    A[0, 3], A[0, 4] = sg, V * cg
    # (eq. 7) dtheta = V cos(gamma) e / (r cos(phi))
    f_th = V * cg * e / (r * cphi)
    A[1, 0], A[1, 2] = -f_th / r, f_th * tphi
    A[1, 3], A[1, 4], A[1, 5] = cg * e / (r * cphi), -V * sg * e / (r * cphi), V * cg * e_p / (r * cphi)
    # (eq. 8) dphi = V cos(gamma) n / r
    f_ph = V * cg * nth / r
    A[2, 0], A[2, 3], A[2, 4], A[2, 5] = -f_ph / r, cg * nth / r, -V * sg * nth / r, V * cg * nth_p / r
    # (eq. 9) dV = -D - g sin(gamma)
    A[3, 0], A[3, 3], A[3, 4] = -D_r - g_r * sg, -D_V, -g * cg
    B[3, 0] = -D_a
    # (eq. 10) dgamma = [L cos(sigma) - (g - V^2/r) cos(gamma)] / V
    f_ga = (L * cs - (g - V**2 / r) * cg) / V
    A[4, 0] = (L_r * cs - (g_r + V**2 / r**2) * cg) / V
    A[4, 3] = (L_V * cs + 2.0 * V / r * cg) / V - f_ga / V
    A[4, 4] = (g - V**2 / r) * sg / V
    B[4, 0], B[4, 1] = L_a * cs / V, -L * ss / V
    # (eq. 11) dpsi = ts [L sin(sigma) / (V cos(gamma)) + V cos(gamma) e tan(phi) / r]
    Vcg = V * cg
    A[5, 0] = ts * (L_r * ss / Vcg - Vcg * e * tphi / r**2)
    A[5, 2] = ts * Vcg * e / (r * cphi**2)
    A[5, 3] = ts * (L_V * ss / Vcg - L * ss / (V * Vcg) + cg * e * tphi / r)
    A[5, 4] = ts * (L * ss * sg / (Vcg * cg) - V * sg * e * tphi / r)
    A[5, 5] = ts * Vcg * e_p * tphi / r
    B[5, 0], B[5, 1] = ts * L_a * ss / Vcg, ts * L * cs / Vcg
    return A, B


def flight_quantities(
    r: npt.ArrayLike,
    theta: npt.ArrayLike,
    phi: npt.ArrayLike,
    V: npt.ArrayLike,
    gamma: npt.ArrayLike,
    psi: npt.ArrayLike,
    alpha: npt.ArrayLike,
    sigma: npt.ArrayLike,
    *,
    vehicle: Vehicle,
    atmosphere: AtmosphereModel = EARTH_EXPONENTIAL,
    gravity: GravityModel = EARTH_GRAVITY,
    heating: StagnationHeating = STAGNATION_HEATING,
    emissivity: float = EMISSIVITY,
    t: npt.ArrayLike | None = None,
) -> dict[str, np.ndarray]:
    """Derived time histories of a trajectory, for reporting (Rizvi et al. 2012, Table 3, Figs. 4-11).

    Parameters
    ----------
    r, theta, phi, V, gamma, psi : array_like, shape (N,) or broadcastable
        States as in :func:`point_mass_3dof` [m, rad, rad, m/s, rad, rad].
    alpha, sigma : array_like, broadcastable
        Controls [rad].
    vehicle : Vehicle
        Vehicle (mass, ref_area, nose_radius, aero).
    atmosphere, gravity : optional
        Pluggable models as in :func:`point_mass_3dof`.
    heating : StagnationHeating, optional
        Heat-rate model (eq. 13); anything with ``heat_rate(rho, V, nose_radius)``.
    emissivity : float, optional
        Emissivity for the wall temperature (eq. 25).
    t : array_like, shape (N,), optional
        Time grid [s]; when given, the running heat load "heat_load" is included.

    Returns
    -------
    dict of str to ndarray, broadcast shape
        "h" altitude [m] (eq. 1), "rho" [kg/m^3] (eq. 1), "g" [m/s^2] (eq. 16),
        "q" dynamic pressure [Pa] (eq. 22), "heat_rate" [W/m^2] (eq. 13), "CL", "CD" [-],
        "L", "D" [m/s^2], "n_z" [g, local g] (eq. 15), "L_over_D" [-],
        "wall_temperature" [K] (eq. 25), "downrange", "crossrange" [m] (r_e theta, r_e phi),
        and, if ``t`` is given, "heat_load" [J/m^2] (eq. 14, cumulative, starts at 0).
    """
    r, theta, phi, V = (np.asarray(x) for x in (r, theta, phi, V))
    gamma, psi, alpha, sigma = (np.asarray(x) for x in (gamma, psi, alpha, sigma))
    zero = 0.0 * (r + theta + phi + V + gamma + psi + alpha + sigma)
    h = gravity.altitude(r) + zero
    rho = atmosphere.density(h)
    g = gravity.acceleration(r) + zero
    CL = vehicle.aero.cl(alpha) + zero
    CD = vehicle.aero.cd(alpha) + zero
    L, D = lift_drag_accelerations(alpha, rho, V, vehicle.aero, vehicle.ref_area, vehicle.mass)
    heat_rate = heating.heat_rate(rho, V, vehicle.nose_radius) + zero
    radius = getattr(gravity, "radius", None)
    radius_kw = {} if radius is None else {"radius": radius}
    out = {
        "h": h,
        "rho": rho,
        "g": g,
        "q": dynamic_pressure(rho, V) + zero,
        "heat_rate": heat_rate,
        "CL": CL,
        "CD": CD,
        "L": L + zero,
        "D": D + zero,
        "n_z": normal_load(L, D, alpha, g) + zero,
        "L_over_D": CL / CD,
        "wall_temperature": wall_temperature(heat_rate, emissivity),
        "downrange": downrange(theta, **radius_kw) + zero,
        "crossrange": crossrange(phi, **radius_kw) + zero,
    }
    if t is not None:
        out["heat_load"] = cumulative_heat_load(t, heat_rate)
    return out


__all__ = [
    "STATE_NAMES",
    "CONTROL_NAMES",
    "HEADING_CONVENTIONS",
    "point_mass_3dof",
    "flight_quantities",
]
