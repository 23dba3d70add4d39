"""Eqs. 1-3 of the paper as plain functions (the compiled versions are in ``_kernel``).

State layout (12,): ``[x, y, z, vx, vy, vz, roll, pitch, yaw, p, q, r]``,
local ENU metres and m/s, ZYX Euler angles in radians (yaw 0 = east, counter-
clockwise positive; see :func:`compass_to_enu_yaw`), body rates rad/s about
the body axes (x forward, y left, z up). Rotors: 1 front, 2 right, 3 back,
4 left; 1 and 3 spin counter-clockwise seen from above.
"""

from __future__ import annotations

import math

import numpy as np

from sitl import _kernel
from sitl.params import QuadrotorParams

__all__ = ["derivatives", "rotor_inputs", "compass_to_enu_yaw", "enu_to_compass_yaw"]


def rotor_inputs(omega, params: QuadrotorParams) -> tuple[float, float, float, float, float]:
    """Eqs. 1-2: ``(u1, u2, u3, u4, Omega_r)`` from the rotor speeds Omega_1..4 (rad/s).

    u1 is the collective lift (N), u2 and u3 the roll and pitch torques and
    u4 the yaw torque (N m); Omega_r = Om1 - Om2 + Om3 - Om4 (rad/s).

    Examples
    --------
    >>> p = QuadrotorParams()
    >>> u1, u2, u3, u4, _ = rotor_inputs([p.omega_hover] * 4, p)
    >>> round(u1 / p.weight, 12), u2, u3, u4
    (1.0, 0.0, 0.0, 0.0)
    """
    om = np.asarray(omega, float)
    return tuple(float(v) for v in _kernel.inputs(om[0], om[1], om[2], om[3], params.packed()))


def derivatives(state, omega, params: QuadrotorParams) -> np.ndarray:
    """Eq. 3 and the Euler kinematics: the time derivative of ``state``, (12,)."""
    x = np.asarray(state, float).copy()
    out = np.empty(12)
    P = params.packed()
    u1, u2, u3, u4, omr = rotor_inputs(omega, params)
    _kernel.deriv(x, u1, u2, u3, u4, omr, P, out)
    return out


def compass_to_enu_yaw(yaw_deg: float) -> float:
    """Compass degrees (0 north, 90 east) to the ENU yaw angle, radians (0 east, CCW).

    >>> round(compass_to_enu_yaw(90.0), 12), round(compass_to_enu_yaw(0.0), 6)
    (0.0, 1.570796)
    """
    return math.radians(90.0 - yaw_deg)


def enu_to_compass_yaw(psi: float) -> float:
    """ENU yaw (radians) to compass degrees in [0, 360).

    >>> enu_to_compass_yaw(0.0), enu_to_compass_yaw(math.pi / 2)
    (90.0, 0.0)
    """
    return (90.0 - math.degrees(psi)) % 360.0
