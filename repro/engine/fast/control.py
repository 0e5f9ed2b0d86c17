"""highway-env's lane-following controller (`ControlledVehicle.steering_control`),
compiled with numba on a lane row (`repro.engine.fast.geometry`).

It does the IEEE operations of `repro.engine.fast.vehicles`'s float version
(itself highway-env's, tests/repro/engine/test_fast_engine.py) in the same
order; tests/repro/engine/test_compiled_lanes.py checks it bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from repro.engine.fast.geometry import heading_at, local_coordinates, wrap_to_pi

_EPS = 1e-2  # highway_env.utils.not_zero's
_QUARTER = math.pi / 4  # the bound on the heading command


@njit(cache=True)
def not_zero(x: float) -> float:
    """`highway_env.utils.not_zero`."""
    if abs(x) > _EPS:
        return x
    return _EPS if x >= 0 else -_EPS


@njit(cache=True)
def clip(x: float, low: float, high: float) -> float:
    """`numpy.clip` on a float."""
    return low if x < low else (high if x > high else x)


@njit(cache=True)
def steering_control(
    rows: np.ndarray,
    lane: int,
    x: float,
    y: float,
    heading: float,
    speed: float,
    tau_pursuit: float,
    kp_lateral: float,
    kp_heading: float,
    length: float,
    bound: float,
) -> float:
    """The steering angle that follows lane row `lane` of `rows` from the state
    (x, y, heading, speed), with the vehicle's TAU_PURSUIT, KP_LATERAL,
    KP_HEADING, LENGTH and MAX_STEERING_ANGLE."""
    s, r = local_coordinates(rows[lane], x, y)
    future_heading = heading_at(rows[lane], s + speed * tau_pursuit)
    lateral_speed_command = -kp_lateral * r
    heading_command = math.asin(
        clip(lateral_speed_command / not_zero(speed), -1.0, 1.0)
    )
    heading_ref = future_heading + clip(heading_command, -_QUARTER, _QUARTER)
    heading_rate_command = kp_heading * wrap_to_pi(heading_ref - heading)
    slip_angle = math.asin(
        clip(length / 2 / not_zero(speed) * heading_rate_command, -1.0, 1.0)
    )
    steering_angle = math.atan(2 * math.tan(slip_angle))
    return clip(steering_angle, -bound, bound)
