"""Physical and control parameters of the simulated quadrotor.

The paper (Section 2.1, and Section 2.2 on its "rather large drone platform
with high inertia and with maximum speed bounded to a rather low value of
1.1 m/s") gives the model's structure but none of its numbers; it refers to
its reference [9] for them. The airframe below is therefore a documented real
quadrotor (the Holybro X500 as PX4 models it), and the loop gains and limits
are calibrated so that a stop costs what the paper's figures imply (about
1.06 s); see the ``Notes`` of :class:`QuadrotorParams` and ``docs/sitl.md``. Override any of them from YAML with
:meth:`QuadrotorParams.from_yaml` or in code with :meth:`QuadrotorParams.replace`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

__all__ = ["QuadrotorParams", "ParamsError", "MODELS"]

#: the named models of :meth:`QuadrotorParams.preset`
MODELS = ("paper", "px4")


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
    """The quadrotor of eqs. 1-3, its three nested control loops and its reference.

    SI units throughout (kg, m, s, rad/s, N); angles in the names ending in
    ``_deg`` are degrees. ``QuadrotorParams()`` is the calibrated paper model;
    :meth:`preset` ``("px4")`` the same airframe flying PX4's jerk-limited
    auto-mode trajectory. Every value and its source: ``docs/sitl.md``.

    Notes
    -----
    Airframe: the Holybro X500 as PX4 models it for simulation (PX4-Autopilot
    ``Tools/simulation/gz/models/x500_base/model.sdf`` and ``x500/model.sdf``):
    ``mass`` 2.0 kg, ``Ix = Iy`` 0.02167 and ``Iz`` 0.04 kg m^2, rotor hubs at
    (+-0.174, +-0.174) m so ``arm`` = 0.246 m, ``Jp`` 2.65e-5 kg m^2 (rotor link
    izz), ``b`` 8.54858e-6 N s^2 (``motorConstant``), ``d`` = 0.016 m x b
    (``momentConstant``), ``omega_max`` 1000 rad/s (``maxRotVelocity``). The
    X500 is an X frame; eq. 2 is the paper's "+" mixer with the same arm.

    Loops of the paper model (calibrated: ~1.05 s per stop on 4.5 m legs at
    1.1 m/s with the heading held, the paper's figures give 1.06 s):
    ``k_pos`` 2.0, ``k_vel`` 5.0, ``k_att`` 12, ``k_rate`` 30 1/s,
    ``max_accel`` 3.0 m/s^2 (PX4's default MPC_ACC_HOR), ``brake_accel``
    2.0 m/s^2 (2/3 of it: the velocity loop's lag must not overshoot stops),
    ``max_yaw_rate_deg`` 45 (PX4's MPC_YAWRAUTO_MAX).

    ``px4_trajectory`` 0 flies the paper's speed-limited carrot; 1 replaces the
    position reference by the jerk-limited trajectory of :mod:`sitl.px4` with
    the PX4 limits ``acc_hor`` .. ``land_speed`` (PX4 parameter names in
    ``docs/sitl.md``).
    """

    mass: float = 2.0
    gravity: float = 9.81
    arm: float = 0.2461
    Ix: float = 0.02167
    Iy: float = 0.02167
    Iz: float = 0.04
    Jp: float = 2.65e-5
    b: float = 8.54858e-6
    d: float = 1.3677728e-7
    omega_max: float = 1000.0
    omega_idle: float = 100.0
    max_speed: float = 1.1
    max_accel: float = 3.0
    brake_accel: float = 2.0
    max_tilt_deg: float = 20.0
    max_rate_deg: float = 90.0
    max_yaw_rate_deg: float = 45.0
    k_pos: float = 2.0
    k_vel: float = 5.0
    k_att: float = 12.0
    k_rate: float = 30.0
    stop_speed: float = 0.05
    stop_rate: float = 0.05
    stop_yaw_deg: float = 5.0
    land_depth: float = 0.2
    dt: float = 0.01
    px4_trajectory: float = 0.0
    acc_hor: float = 3.0
    jerk: float = 4.0
    acc_up: float = 4.0
    acc_down: float = 3.0
    z_speed_up: float = 3.0
    z_speed_down: float = 1.5
    traj_p: float = 0.5
    alt_radius: float = 0.8
    takeoff_speed: float = 1.5
    land_speed: float = 0.7

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "px4_trajectory":
                if value not in (0, 1, False, True):
                    raise ParamsError(f.name, f"must be 0 (paper carrot) or 1 (PX4 trajectory) (got {value!r})")
                object.__setattr__(self, f.name, float(value))
                continue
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
    def preset(cls, name: str) -> "QuadrotorParams":
        """The parameters of a named model: ``"paper"`` (the defaults) or ``"px4"``.

        ``px4``: the same airframe, PX4's jerk-limited auto-mode trajectory as
        position reference and PX4's default position and velocity gains
        (MPC_XY_P 0.95, MPC_XY_VEL_P_ACC 1.8 1/s), speed bound (MPC_XY_VEL_MAX 12 m/s: it
        cruises at the mission's speed), tilt limit (MPC_TILTMAX_AIR
        45 deg), rate limit (MC_ROLLRATE_MAX 220 deg/s) and heading acceptance
        (MIS_YAW_ERR 12 deg).
        """
        if name == "paper":
            return cls()
        if name == "px4":
            return cls(px4_trajectory=1.0, max_speed=12.0, k_pos=0.95, k_vel=1.8, max_accel=10.0, max_tilt_deg=45.0,
                       max_rate_deg=220.0, stop_yaw_deg=12.0)
        raise ParamsError("model", f"must be one of {', '.join(MODELS)} (got {name!r})")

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
