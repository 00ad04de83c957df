"""Physics of the seed study (Rizvi et al. 2012): Earth, atmosphere, aerodynamics, heating,
loads, path limits, vehicles and the 3-DOF point-mass equations of motion.

Imports only numpy and the standard library; nothing from the solver. Everything the dynamics or
the path constraints call is vectorized and complex-step safe.
"""

from .aerodynamics import (
    ALPHA_RANGE,
    AscendingPolynomial,
    PolynomialAero,
    WAVERIDER_AERO,
    WAVERIDER_AERO_PRINTED,
    WING_BODY_AERO,
    WING_BODY_AERO_PRINTED,
)
from .atmosphere import EARTH_EXPONENTIAL, ExponentialAtmosphere
from .ballistic import burnout_speed
from .constants import EMISSIVITY, G0, MU_EARTH, R_EARTH, RHO0, SCALE_HEIGHT, SIGMA_SB
from .eom import (CONTROL_NAMES, HEADING_CONVENTIONS, STATE_NAMES, flight_quantities,
                  point_mass_3dof, point_mass_3dof_constants, point_mass_3dof_jacobian,
                  point_mass_3dof_point, point_mass_3dof_point_jacobian)
from .gravity import EARTH_GRAVITY, InverseSquareGravity
from .heating import (
    NONCATALYTIC_FACTOR,
    SCOTT_COEFFICIENT_W_CM2,
    STAGNATION_HEATING,
    StagnationHeating,
    cumulative_heat_load,
    equivalent_heat_rate_limit,
    heat_load,
    heat_rate_limit_for_temperature,
    wall_temperature,
)
from .limits import dynamic_pressure_velocity_bound, heat_rate_velocity_bound
from .loads import dynamic_pressure, lift_drag_accelerations, normal_load
from .protocols import AeroModel, AtmosphereModel, GravityModel
from .ranges import crossrange, downrange
from .vehicles import WAVERIDER, WAVERIDER_PRINTED, WING_BODY, WING_BODY_PRINTED, Vehicle, vehicle

__all__ = [
    # constants
    "R_EARTH", "MU_EARTH", "RHO0", "SCALE_HEIGHT", "SIGMA_SB", "EMISSIVITY", "G0",
    # models and protocols
    "AtmosphereModel", "GravityModel", "AeroModel",
    "ExponentialAtmosphere", "EARTH_EXPONENTIAL",
    "InverseSquareGravity", "EARTH_GRAVITY",
    "ALPHA_RANGE", "AscendingPolynomial", "PolynomialAero",
    "WING_BODY_AERO", "WING_BODY_AERO_PRINTED", "WAVERIDER_AERO", "WAVERIDER_AERO_PRINTED",
    "SCOTT_COEFFICIENT_W_CM2", "NONCATALYTIC_FACTOR", "StagnationHeating", "STAGNATION_HEATING",
    # heating
    "heat_load", "cumulative_heat_load", "wall_temperature", "heat_rate_limit_for_temperature",
    "equivalent_heat_rate_limit",
    # limits and loads
    "dynamic_pressure_velocity_bound", "heat_rate_velocity_bound",
    "dynamic_pressure", "lift_drag_accelerations", "normal_load",
    # misc
    "burnout_speed", "downrange", "crossrange",
    # vehicles
    "Vehicle", "WING_BODY", "WAVERIDER", "WING_BODY_PRINTED", "WAVERIDER_PRINTED", "vehicle",
    # dynamics
    "STATE_NAMES", "CONTROL_NAMES", "HEADING_CONVENTIONS", "point_mass_3dof",
    "point_mass_3dof_jacobian", "point_mass_3dof_point", "point_mass_3dof_constants",
    "point_mass_3dof_point_jacobian",
    "flight_quantities",
]
