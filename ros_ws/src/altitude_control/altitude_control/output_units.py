"""What the altitude controller publishes on ``cmd_vel.linear.z``: SI or ardrone_autonomy's fraction.

The control laws compute a vertical-speed command u in m/s (the reduced model (3.116): the
AR.Drone's onboard loop tracks a commanded climb rate). The drone's ``cmd_vel`` has two
semantics (``cmd_vel_units`` of ardrone_driver_node and quad_sim_node):

==================  ==========================================  ==============================
``output_units``    ``cmd_vel.linear.z``                        the drone flies
==================  ==========================================  ==============================
``normalized``      u / control_vz_max, in [-1, 1]              fraction × its control_vz_max
``si``              u [m/s], |u| <= control_vz_max               u m/s
==================  ==========================================  ==============================

Either way the drone must never clip what the controller sends (a clip there would be a second,
unreported saturation that the adaptive laws do not see): the controller saturates at
min(output_limit, control_vz_max) itself and reports it in ``ControllerState.saturated``. The
controller's ``control_vz_max`` must therefore equal the drone's (both default to the
AR.Drone's 0.7 m/s; the mission demos set both to the dissertation's 1 m/s).
"""

from __future__ import annotations

import math

OUTPUT_UNITS = ('normalized', 'si')
#: ``ControllerState.output_units`` for each setting: the unit of ``control``.
UNIT_LABELS = {'normalized': 'fraction', 'si': 'm/s'}


def check_units(units: str) -> str:
    """``units`` if it is one of :data:`OUTPUT_UNITS`; raises ValueError naming the choices."""
    if units not in OUTPUT_UNITS:
        raise ValueError(f'output_units must be one of {", ".join(OUTPUT_UNITS)}, got {units!r}')
    return units


def saturation_limit(output_limit: float, control_vz_max: float) -> float:
    """The controller's own saturation [m/s]: the smaller of its ``output_limit`` and the drone's
    ``control_vz_max``, so that the drone never clips the command. Raises ValueError for a
    non-positive or non-finite limit."""
    for name, value in (('output_limit', output_limit), ('control_vz_max', control_vz_max)):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f'{name} must be positive and finite, got {value}')
    return min(float(output_limit), float(control_vz_max))


def command_value(u: float, units: str, control_vz_max: float) -> float:
    """``cmd_vel.linear.z`` for the vertical-speed command ``u`` [m/s] in ``units``: u itself
    (``si``) or u / control_vz_max (``normalized``). Raises ValueError for unknown units."""
    check_units(units)
    return float(u) if units == 'si' else float(u) / float(control_vz_max)
