"""Physical and control parameters of the simulated quadrotor.

The paper (Section 2.1, and Section 2.2 on its "rather large drone platform
with high inertia and with maximum speed bounded to a rather low value of
1.1 m/s") gives the model's structure but none of its numbers; it refers to
its reference [9] for them. The defaults below are therefore a consistent
set for a 5 kg, 15-inch-propeller "+" quadrotor, each value derived from a
stated assumption (see the ``Notes`` of :class:`QuadrotorParams` and
``docs/sitl.md``). Override any of them from YAML with
:meth:`QuadrotorParams.from_yaml` or in code with :meth:`QuadrotorParams.replace`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

__all__ = ["QuadrotorParams", "ParamsError"]


class ParamsError(ValueError):
    """A parameter file or override is not valid (unknown key, bad value).

    Attributes
    ----------
    field : str
        The offending key.
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        super().__init__(f"{field}: {message}")


@dataclass(frozen=True)
class QuadrotorParams:
    """The quadrotor of eqs. 1-3 and its three nested control loops.

    SI units throughout (kg, m, s, rad/s, N); angles in the names ending in
    ``_deg`` are degrees.

    Notes
    -----
    Physical values (a 5 kg, 0.9 m motor-to-motor "+" quadrotor with 15 x 5
    inch propellers, thrust-to-weight ratio 2):

    * ``mass`` 5.0 kg: "large" platform (frame, 4 motors, a 6S battery, a
      camera gimbal).
    * ``arm`` 0.45 m: a_r, centre of mass to rotor hub (0.9 m diagonal frame
      class, needed to swing 15-inch propellers).
    * ``Ix = Iy`` 0.16, ``Iz`` 0.30 kg m^2: point-mass estimate, four 0.35 kg
      motor+arm masses at 0.45 m (2 * 0.35 * 0.45^2 = 0.142 about x and y,
      twice that about z) plus 0.02 kg m^2 for the central body.
    * ``Jp`` 4.5e-4 kg m^2: one propeller (30 g, 0.38 m: m L^2 / 12 = 3.6e-4)
      plus the motor bell.
    * ``b`` 6.5e-5 N s^2: b = C_T rho D^4 / (4 pi^2), static C_T = 0.10,
      rho = 1.225 kg/m^3, D = 0.381 m. Hover at 434 rad/s (4150 rpm).
    * ``d`` 1.8e-6 N m s^2: d = C_Q rho D^5 / (4 pi^2), C_Q = C_P / (2 pi)
      with C_P = 0.045.
    * ``omega_max`` 620 rad/s: thrust-to-weight 2 (sqrt(2) x hover speed).
    * ``omega_idle`` 60 rad/s: ESC idle (~10 % of full speed), the rotor
      speed on the ground and the floor of the mixer while flying.

    Control values:

    * ``max_speed`` 1.1 m/s: the paper's speed bound; the commanded mission
      speed is clipped to it.
    * ``max_accel`` 1.5 m/s^2, ``brake_accel`` 1.0 m/s^2: a high-inertia
      platform manoeuvres gently (1.5 m/s^2 needs 8.7 deg of tilt); braking
      plans with two thirds of the limit so that the velocity loop's lag
      does not overshoot stops.
    * ``max_tilt_deg`` 20: attitude command limit (never reached at
      ``max_accel``; it bounds transients).
    * ``max_rate_deg`` 90 deg/s roll and pitch, ``max_yaw_rate_deg``
      30 deg/s: PX4-like conservative limits for a large airframe.
    * Gains ``k_pos`` 1.2, ``k_vel`` 3.0, ``k_att`` 9.0, ``k_rate`` 25.0
      (1/s): each loop about 3x slower than the one inside it; the rate loop
      at 25 1/s with a 100 Hz control period keeps k dt = 0.25. With these a
      stop costs about 1.4 s more than flying its leg at cruise speed.
    * ``stop_speed`` 0.05 m/s, ``stop_rate`` 0.05 rad/s,
      ``stop_yaw_deg`` 5: an inspection point is "reached" when inside its
      acceptance radius, slower than both thresholds and within 5 deg of its
      yaw. The paper's 1e-6 is an idealisation: with exponential settling at
      ~1 1/s it would add ~14 s per stop for no physical benefit.
    * ``land_depth`` 0.2 m: the landing reference lies this far below the
      start so that the vehicle touches down at ~0.24 m/s instead of
      approaching the ground asymptotically.
    * ``dt`` 0.01 s: fixed control period; each period is one RK4 step with
      rotor speeds held (zero-order hold, ideal ESCs).
    """

    mass: float = 5.0
    gravity: float = 9.81
    arm: float = 0.45
    Ix: float = 0.16
    Iy: float = 0.16
    Iz: float = 0.30
    Jp: float = 4.5e-4
    b: float = 6.5e-5
    d: float = 1.8e-6
    omega_max: float = 620.0
    omega_idle: float = 60.0
    max_speed: float = 1.1
    max_accel: float = 1.5
    brake_accel: float = 1.0
    max_tilt_deg: float = 20.0
    max_rate_deg: float = 90.0
    max_yaw_rate_deg: float = 30.0
    k_pos: float = 1.2
    k_vel: float = 3.0
    k_att: float = 9.0
    k_rate: float = 25.0
    stop_speed: float = 0.05
    stop_rate: float = 0.05
    stop_yaw_deg: float = 5.0
    land_depth: float = 0.2
    dt: float = 0.01

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParamsError(f.name, f"must be a number (got {value!r})")
            if not math.isfinite(value) or value <= 0:
                raise ParamsError(f.name, f"must be a positive finite number (got {value!r})")
            object.__setattr__(self, f.name, float(value))
        if self.omega_idle >= self.omega_max:
            raise ParamsError("omega_idle", f"must be below omega_max (got {self.omega_idle!r})")
        if 4 * self.b * self.omega_max**2 <= self.mass * self.gravity:
            raise ParamsError("omega_max", "4 b omega_max^2 must exceed the weight mass * gravity")
        if self.max_tilt_deg >= 80:
            raise ParamsError("max_tilt_deg", f"must be below 80 (got {self.max_tilt_deg!r})")

    # -- construction --------------------------------------------------------
    def replace(self, **changes) -> "QuadrotorParams":
        """A copy with some values changed; unknown names raise :class:`ParamsError`."""
        known = {f.name for f in fields(self)}
        for key in changes:
            if key not in known:
                raise ParamsError(str(key), f"unknown parameter (known: {', '.join(sorted(known))})")
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_mapping(cls, mapping) -> "QuadrotorParams":
        """Defaults overridden by a mapping of parameter names to numbers."""
        if mapping is None:
            return cls()
        if not isinstance(mapping, dict):
            raise ParamsError("<model>", f"must be a mapping of parameter names to numbers (got {type(mapping).__name__})")
        return cls().replace(**{str(k): v for k, v in mapping.items()})

    @classmethod
    def from_yaml(cls, path) -> "QuadrotorParams":
        """Defaults overridden by a YAML file of ``name: value`` pairs.

        Raises
        ------
        ParamsError
            Unreadable file, not a mapping, unknown key or bad value.
        """
        import yaml

        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise ParamsError(str(path), f"cannot read ({exc.strerror})") from None
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise ParamsError(str(path), f"not valid YAML ({str(exc).splitlines()[0]})") from None
        return cls.from_mapping({} if data is None else data)

    # -- derived values ------------------------------------------------------
    @property
    def weight(self) -> float:
        """mass * gravity, N."""
        return self.mass * self.gravity

    @property
    def omega_hover(self) -> float:
        """Rotor speed at which the four lifts equal the weight, rad/s."""
        return math.sqrt(self.weight / (4.0 * self.b))

    def packed(self) -> np.ndarray:
        """The values as one float array, in field order (for the compiled kernel)."""
        return np.array([getattr(self, f.name) for f in fields(self)], dtype=np.float64)


#: index of each field in :meth:`QuadrotorParams.packed`
FIELD_INDEX = {f.name: i for i, f in enumerate(fields(QuadrotorParams))}
