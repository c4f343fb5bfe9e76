"""Analytic model of Parez & Aharonov (2015), "Long runout landslides: a solution from
granular mechanics" (Front. Phys. 3:80): equations in, numbers out.

Modules: rheology (Eqs. 4-6, 9), modes (the eigenvalues and modes of Eq. 8, Table 1),
series (Eq. 8, Eqs. 10-11), slope (Eqs. 12-15),
flat (Eqs. 16-19), runout (Eqs. 20-25), spreading (Eqs. 22-24 in 2-D), solver (independent numerical PDE solver).
SI units; angles in degrees; y is depth below the free surface.
Extension beyond the paper: Navier basal slip, Rheology(slip_length_d=...) (docs/theory_slip.md),
honoured by the series, steady state and solve_slope.
"""
from .flat import braking_distance, flat_distance, flat_distance_profile, flat_transient_time, layer_distance, lock_delay
from .modes import kappa, mode_shapes
from .rheology import B_coefficient, C_coefficient, Rheology, diffusivity
from .runout import (
    ComRunout,
    Runout,
    com_runout,
    com_runout_limit,
    eq20_prefactor,
    eq25_plug_prefactor,
    eq25_prefactor,
    max_com_velocity,
    runout,
    spread_length,
)
from .series import (
    ModeSeries,
    acceleration_time,
    basal_slip_velocity,
    com_velocity,
    mode_series,
    series_coefficients,
    steady_com_velocity,
    steady_profile,
    steady_velocity_scale,
    velocity_profile,
)
from .slope import (
    exit_kinetic_energy,
    exit_kinetic_energy_short,
    exit_kinetic_energy_steady,
    exit_surface_velocity,
    exit_velocity_profile,
    slope_exit_time,
    slope_exit_time_short,
    slope_exit_time_steady,
    threshold_thickness,
)
from .solver import FlatSolution, SlopeSolution, solve_flat, solve_slope
from .spreading import (
    Runout2D,
    collapse_height_triangle,
    collapse_runout_triangle,
    deposit_area_2d,
    deposit_length_2d,
    runout_2d,
    spread_length_2d,
    total_runout,
    triangle_angle,
)

__all__ = [
    "Rheology", "B_coefficient", "C_coefficient", "diffusivity",
    "kappa", "acceleration_time", "steady_profile", "steady_velocity_scale", "velocity_profile",
    "steady_com_velocity", "basal_slip_velocity",
    "com_velocity", "mode_series", "mode_shapes", "series_coefficients", "ModeSeries",
    "slope_exit_time", "slope_exit_time_short", "slope_exit_time_steady", "exit_velocity_profile",
    "exit_surface_velocity", "exit_kinetic_energy", "exit_kinetic_energy_steady",
    "exit_kinetic_energy_short", "threshold_thickness",
    "flat_distance", "flat_distance_profile", "flat_transient_time", "layer_distance", "lock_delay",
    "braking_distance",
    "com_runout", "com_runout_limit", "ComRunout", "Runout", "spread_length", "runout",
    "max_com_velocity", "eq20_prefactor", "eq25_prefactor", "eq25_plug_prefactor",
    "solve_slope", "solve_flat", "SlopeSolution", "FlatSolution",
    "deposit_area_2d", "deposit_length_2d", "spread_length_2d", "triangle_angle", "total_runout",
    "runout_2d", "Runout2D", "collapse_runout_triangle", "collapse_height_triangle",
]
