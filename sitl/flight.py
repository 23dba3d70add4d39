"""A steppable simulated flight: waypoints in, a flown trajectory out.

:class:`Flight` is the vehicle standing at ``start`` with its rotors idling
and a list of :class:`Waypoint` to fly; each :meth:`Flight.step` advances
fixed control periods (one RK4 step of eqs. 1-3 per period, the three nested
loops computing rotor speeds at the start of the period). :func:`fly` runs a
flight to its end and returns a :class:`~sitl.result.FlightResult`.

Path following (the paper's Section 3.1):

* the active waypoint is the position reference; far from it the position
  loop commands the mission speed towards it (a speed-limited carrot), and it
  brakes (``brake_accel``) for the next *stop*, not for pass-through
  waypoints, so the vehicle cruises at ``speed`` through them;
* a pass-through waypoint is done when the vehicle comes within its
  acceptance radius (r-bar): the reference switches to the next one;
* a stop (``stop=True``; take-off with ``stop``) is reached when the vehicle
  is within its acceptance radius, slower than ``stop_speed`` (m/s) and
  ``stop_rate`` (rad/s) and within ``stop_yaw_deg`` of its yaw; then the
  reference is held ``hold`` seconds before switching;
* a ``land`` waypoint is reached at touchdown; the rotors then idle.

Where the vehicle can stand is a :class:`Ground`: by default the plane
through ``start``; given a ground plane below the start, the vehicle stands
on a platform at the start (a roof, a mast, a launch table) and lands back
on it, and flies anywhere above the ground plane elsewhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sitl import _kernel as K
from sitl import _legs
from sitl import px4 as _px4
from sitl.params import QuadrotorParams
from sitl.result import FlightResult

__all__ = ["Ground", "Waypoint", "Flight", "fly", "leg_times"]

_KINDS = {"takeoff": K.TAKEOFF, "waypoint": K.WAYPOINT, "land": K.LAND}


@dataclass(frozen=True)
class Ground:
    """Where the vehicle can stand: a ground plane, and a platform above it at the start.

    Attributes
    ----------
    z : float
        The ground plane, local ENU metres.
    pad : (x, y, z) or None
        The top centre of a platform above the ground plane where the vehicle
        stands before take-off (a start on a roof). It holds the vehicle up
        from above within ``pad_radius`` of (x, y): a landing there touches
        down on it. From below and beside it, it is not there: the structure
        it stands on is the scene's business (its obstacles), not the
        simulator's.
    pad_radius : float
        Metres.
    """

    z: float
    pad: tuple | None = None
    pad_radius: float = 1.0

    def __post_init__(self) -> None:
        if not math.isfinite(float(self.z)):
            raise ValueError(f"Ground.z: must be finite (got {self.z!r})")
        if self.pad is not None:
            pad = tuple(float(v) for v in np.asarray(self.pad, float).reshape(3))
            if not all(math.isfinite(v) for v in pad) or pad[2] < self.z:
                raise ValueError(f"Ground.pad: must be three finite numbers, not below z {self.z} (got {self.pad!r})")
            object.__setattr__(self, "pad", pad)
        if not (math.isfinite(self.pad_radius) and self.pad_radius > 0):
            raise ValueError(f"Ground.pad_radius: must be > 0 (got {self.pad_radius!r})")
        object.__setattr__(self, "z", float(self.z))

    def surface(self, x: float, y: float) -> float:
        """The z a landing at (x, y) touches down on."""
        if self.pad is not None and math.hypot(x - self.pad[0], y - self.pad[1]) <= self.pad_radius:
            return self.pad[2]
        return self.z


@dataclass(frozen=True, eq=False)
class Waypoint:
    """One waypoint of a simulated mission.

    Attributes
    ----------
    kind : "takeoff", "waypoint" or "land"
    position : (3,)
        Local ENU metres. For ``land``, the touchdown point: the vehicle flies
        level to above it, then descends until it touches down (on the
        :class:`Ground`'s platform when the point is on it, else on its plane;
        the position's z is ignored).
    yaw_deg : float
        Compass degrees (0 north, 90 east) to face once this waypoint is the
        reference; NaN keeps the current heading.
    stop : bool
        Stop here (inspection point) rather than pass through.
    hold : float
        Seconds to hover once stopped.
    acceptance : float
        Metres: r-bar for a pass-through waypoint, the position tolerance of a stop.
    """

    kind: str
    position: np.ndarray
    yaw_deg: float = math.nan
    stop: bool = False
    hold: float = 0.0
    acceptance: float = 0.3

    def __post_init__(self) -> None:
        if self.kind not in _KINDS:
            raise ValueError(f"Waypoint.kind: must be one of takeoff, waypoint, land (got {self.kind!r})")
        pos = np.array(self.position, dtype=float).reshape(-1)
        if pos.shape != (3,) or not np.all(np.isfinite(pos)):
            raise ValueError(f"Waypoint.position: must be three finite numbers (got {self.position!r})")
        pos.setflags(write=False)
        object.__setattr__(self, "position", pos)
        object.__setattr__(self, "yaw_deg", float(self.yaw_deg))
        object.__setattr__(self, "stop", bool(self.stop))
        hold = float(self.hold)
        if not math.isfinite(hold) or hold < 0:
            raise ValueError(f"Waypoint.hold: must be >= 0 (got {self.hold!r})")
        object.__setattr__(self, "hold", hold)
        acc = float(self.acceptance)
        if not math.isfinite(acc) or acc <= 0:
            raise ValueError(f"Waypoint.acceptance: must be > 0 (got {self.acceptance!r})")
        object.__setattr__(self, "acceptance", acc)

    @property
    def is_stop(self) -> bool:
        """A stop ends a leg: ``stop`` waypoints and landings."""
        return self.stop or self.kind == "land"


def _arrays(waypoints):
    wps = tuple(waypoints)
    for j, w in enumerate(wps):
        if not isinstance(w, Waypoint):
            raise TypeError(f"waypoints[{j}]: expected sitl.Waypoint, got {type(w).__name__}")
    n = len(wps)
    wpos = np.array([w.position for w in wps], float).reshape(n, 3)
    wyaw = np.array([math.radians(90.0 - w.yaw_deg) if math.isfinite(w.yaw_deg) else math.nan for w in wps], float)
    wstop = np.array([1 if w.stop else 0 for w in wps], np.int64)
    whold = np.array([w.hold if w.stop else 0.0 for w in wps], float)
    wacc = np.array([w.acceptance for w in wps], float)
    wkind = np.array([_KINDS[w.kind] for w in wps], np.int64)
    wtogo = K.togo_after(wpos, wstop, wkind) if n else np.zeros(0)
    return wps, (wpos, wyaw, wstop, whold, wacc, wkind, wtogo)


class Flight:
    """A simulated flight, advanced step by step.

    Parameters
    ----------
    params : QuadrotorParams
    start : (3,)
        Where the vehicle stands (local ENU metres).
    waypoints : sequence of Waypoint
    speed : float
        Mission cruise speed, m/s (clipped to ``params.max_speed``).
    dt : float, optional
        Control period, s (default ``params.dt``).
    yaw_deg : float, optional
        Initial heading, compass degrees (default: the first waypoint yaw
        given, else north).
    record_every : int, optional
        Record a trajectory row every this many periods (0: none).
    ground : Ground, optional
        Where the vehicle can stand (default: the plane through ``start``).

    Notes
    -----
    The simulation is deterministic: the same inputs give bit-identical
    states. Time is ``steps * dt``, never a running float sum.
    """

    def __init__(self, params: QuadrotorParams, start, waypoints, speed: float, dt: float | None = None,
                 *, yaw_deg: float | None = None, record_every: int = 0, ground: Ground | None = None) -> None:
        if dt is not None:
            params = params.replace(dt=dt)
        if not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
            raise ValueError(f"speed: must be a positive number of m/s (got {speed!r})")
        self.params = params
        self._P = params.packed()
        self.start = np.array(start, float).reshape(3)
        self.speed = float(min(speed, params.max_speed))
        self._record_every = int(record_every)
        self._records: list[np.ndarray] = []
        self._reached: list[tuple[int, float]] = []
        self._x = np.zeros(12)
        self._x[:3] = self.start
        self._ist = np.zeros(K.NI, np.int64)
        self._fst = np.zeros(K.NF)
        self.ground = ground if ground is not None else Ground(float(self.start[2]))
        self._fst[K.F_GROUND] = self.ground.z
        if self.ground.pad is not None:
            self._fst[K.F_PAD : K.F_PAD + 3] = self.ground.pad
            self._fst[K.F_PADR] = self.ground.pad_radius
        self._fst[K.F_SPEED] = self.speed
        self._fst[K.F_OM : K.F_OM + 4] = params.omega_idle
        self._fst[K.F_U1] = 4 * params.b * params.omega_idle**2
        self._wps, self._w = self._with_exit_speeds(*_arrays(waypoints))
        if yaw_deg is None:
            yaw_deg = next((w.yaw_deg for w in self._wps if math.isfinite(w.yaw_deg)), 0.0)
        self._x[8] = math.radians(90.0 - float(yaw_deg))
        self._fst[K.F_YAWREF] = self._x[8]
        self._start_mission(0)
        if self._record_every:
            self._records.append(self._row()[None, :])

    # -- mission ---------------------------------------------------------------
    def _with_exit_speeds(self, wps, w):
        """Append the PX4 reference's exit speed at each waypoint (zeros for the paper model)."""
        wpos, _, wstop, _, wacc, wkind, _ = w
        if self.params.px4_trajectory and len(wps):
            wvx = _px4.exit_speeds(wpos, wstop, wkind, wacc, self.speed, self._P, K.LAND, self.start)
        else:
            wvx = np.zeros(len(wps))
        return wps, (*w, wvx)

    def _start_mission(self, current: int) -> None:
        n = len(self._wps)
        if not 0 <= current <= n:
            raise ValueError(f"current: must be in [0, {n}] (got {current!r})")
        self._ist[K.I_CUR] = current
        self._ist[K.I_DONE] = 0
        if current >= n:
            if self._ist[K.I_MODE] == K.LANDED or self._ist[K.I_STEP] == 0:
                self._ist[K.I_MODE] = K.LANDED
                self._ist[K.I_LANDED] = 1
            else:
                self._ist[K.I_MODE] = K.HOVER
                self._fst[K.F_HOVER : K.F_HOVER + 3] = self._x[:3]
            self._ist[K.I_DONE] = 1
            return
        self._ist[K.I_MODE] = K.GOTO
        self._ist[K.I_LANDED] = 0
        K.reset_reference(self._x, self._fst, self._ist)
        K.activate(current, self._w[1], self._w[5], self._x, self._fst, self._ist)

    def replace_waypoints(self, waypoints, current: int = 0) -> None:
        """Upload a new mission while flying (or on the ground) and make ``current`` active.

        The vehicle's state is kept; :attr:`reached` keeps its history (its
        indices refer to the mission current at that time).
        """
        self._wps, self._w = self._with_exit_speeds(*_arrays(waypoints))
        self._start_mission(int(current))

    def set_speed(self, speed: float) -> None:
        """Change the cruise speed (m/s, clipped to ``max_speed``), like DO_CHANGE_SPEED."""
        if not (math.isfinite(speed) and speed > 0):
            raise ValueError(f"speed: must be a positive number of m/s (got {speed!r})")
        self.speed = float(min(speed, self.params.max_speed))
        self._fst[K.F_SPEED] = self.speed
        self._wps, self._w = self._with_exit_speeds(self._wps, self._w[:7])

    # -- stepping --------------------------------------------------------------
    def step(self, n: int = 1, *, stop_when_done: bool = False) -> int:
        """Advance ``n`` control periods; returns how many were run.

        With ``stop_when_done`` it returns early once the mission is over;
        otherwise the vehicle keeps idling on the ground after landing (or
        hovering after the last waypoint of a mission without landing).
        """
        n = int(n)
        if n <= 0:
            return 0
        every = self._record_every
        rec = np.empty((n // every + 1 if every else 0, K.NREC))
        reach = np.empty((min(n, len(self._wps)) + 1, 2))
        before = int(self._ist[K.I_STEP])
        wpos, wyaw, wstop, whold, wacc, wkind, wtogo, wvx = self._w
        if len(self._wps) == 0:
            wpos = np.zeros((1, 3))  # never read: the vehicle is idle or hovering
        nrec, nreach = K.advance(self._x, self._ist, self._fst, self._P, wpos, wyaw, wstop, whold, wacc, wkind,
                                 wtogo, wvx, n, every, rec, reach, stop_when_done)
        if nrec:
            self._records.append(rec[:nrec].copy())
        self._reached.extend((int(reach[j, 0]), float(reach[j, 1])) for j in range(nreach))
        return int(self._ist[K.I_STEP]) - before

    def _row(self) -> np.ndarray:
        x = self._x
        return np.array([self.t, *x[0:3], *x[6:9], *x[3:6], float(self._ist[K.I_CUR])])

    def trajectory(self) -> np.ndarray:
        """Recorded rows (m, 11): t, x, y, z, roll, pitch, yaw, vx, vy, vz, active waypoint."""
        if not self._records:
            return np.zeros((0, K.NREC))
        rows = np.vstack(self._records)
        if self._records and rows[-1, 0] != self.t:
            rows = np.vstack([rows, self._row()])
        return rows

    # -- state -----------------------------------------------------------------
    @property
    def t(self) -> float:
        """Simulated seconds since the start."""
        return int(self._ist[K.I_STEP]) * self.params.dt

    @property
    def steps(self) -> int:
        """Control periods run."""
        return int(self._ist[K.I_STEP])

    @property
    def position(self) -> np.ndarray:
        """(3,) local ENU metres."""
        return self._x[0:3].copy()

    @property
    def velocity(self) -> np.ndarray:
        """(3,) m/s, local ENU."""
        return self._x[3:6].copy()

    @property
    def attitude(self) -> np.ndarray:
        """(roll, pitch, yaw) radians: ZYX Euler angles, body FLU in ENU, yaw 0 = east, CCW."""
        return self._x[6:9].copy()

    @property
    def body_rates(self) -> np.ndarray:
        """(p, q, r) rad/s about the body axes (x forward, y left, z up)."""
        return self._x[9:12].copy()

    @property
    def yaw_deg(self) -> float:
        """Heading, compass degrees in [0, 360) (0 north, 90 east)."""
        return (90.0 - math.degrees(self._x[8])) % 360.0

    @property
    def rotor_speeds(self) -> np.ndarray:
        """Omega_1..4 (rad/s) applied during the last period."""
        return self._fst[K.F_OM : K.F_OM + 4].copy()

    @property
    def thrust(self) -> float:
        """Collective lift u1 (N) applied during the last period."""
        return float(self.params.b * np.sum(self._fst[K.F_OM : K.F_OM + 4] ** 2))

    @property
    def waypoints(self) -> tuple:
        return self._wps

    @property
    def current(self) -> int:
        """Index of the active waypoint (``len(waypoints)`` once all are done)."""
        return int(self._ist[K.I_CUR])

    @property
    def holding(self) -> bool:
        """Stopped at the active waypoint, counting down its hold."""
        return int(self._ist[K.I_MODE]) == K.HOLD

    @property
    def reached(self) -> list:
        """(waypoint index, t) of each waypoint done, in order (append-only)."""
        return self._reached

    @property
    def landed(self) -> bool:
        """Touched down on a ``land`` waypoint (or never took off)."""
        return bool(self._ist[K.I_LANDED])

    @property
    def on_ground(self) -> bool:
        """In contact with the ground (its plane or its platform) during the last period."""
        return bool(self._ist[K.I_CONTACT]) or self.landed

    @property
    def done(self) -> bool:
        """Every waypoint is done (landed, or hovering after the last one)."""
        return bool(self._ist[K.I_DONE])


def fly(params: QuadrotorParams, start, waypoints, speed: float, *, dt: float | None = None,
        record_dt: float = 0.05, yaw_deg: float | None = None, max_time: float | None = None,
        obstacles=None, progress=None, progress_every: float = 10.0, ground: Ground | None = None):
    """Fly ``waypoints`` from ``start`` to the end and report it.

    Parameters
    ----------
    params, start, waypoints, speed, dt, yaw_deg, ground
        As for :class:`Flight`.
    record_dt : float
        Seconds between trajectory rows (rounded to whole control periods).
    max_time : float, optional
        Simulated seconds after which the flight is abandoned (``finished``
        False in the result). Default: 3 (L / speed + holds) + 120 s + 10 s
        per waypoint, L the polyline length from ``start`` through the
        waypoints (a mission of 200,000 waypoints at one spot still ends).
    obstacles : callable or object with ``distance``, optional
        ``distance(points (m, 3)) -> (m,)`` metres to the nearest obstacle;
        the result then reports the smallest clearance along the trajectory.
    progress : callable, optional
        ``progress(t, t_expected)`` every ``progress_every`` simulated seconds.

    Returns
    -------
    FlightResult
    """
    fl_dt = params.dt if dt is None else dt
    every = max(1, int(round(record_dt / fl_dt)))
    flight = Flight(params, start, waypoints, speed, dt, yaw_deg=yaw_deg, record_every=every, ground=ground)
    pts = np.vstack([flight.start[None, :]] + [w.position[None, :] for w in flight.waypoints])
    length = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
    holds = float(sum(w.hold for w in flight.waypoints if w.stop))
    expected = length / flight.speed + holds
    if max_time is None:  # bounded by the mission's own size: its length, holds, and every waypoint it has
        max_time = 3.0 * expected + 120.0 + 10.0 * len(flight.waypoints)
    chunk = max(1, int(round(progress_every / flight.params.dt)))
    limit = int(math.ceil(max_time / flight.params.dt))
    while not flight.done and flight.steps < limit:
        flight.step(min(chunk, limit - flight.steps), stop_when_done=True)
        if progress is not None:
            progress(flight.t, expected)
    return FlightResult.of(flight, length, obstacles)


def leg_times(params: QuadrotorParams, legs, speed: float, stop_at_end: bool = True, *,
              acceptance: float = 0.3, dt: float | None = None, max_factor: float = 5.0) -> np.ndarray:
    """Simulated seconds to fly each polyline leg (the paper's F_t(p_i, p_j)).

    Each leg starts hovering at rest at its first point, passes its inner
    points within ``acceptance`` (r-bar) and ends stopped at its last point
    (``stop_at_end``) or on entering its acceptance radius. Heading is held.

    Parameters
    ----------
    legs : sequence of (k_i, 3) arrays
        Polylines, local ENU metres.
    speed : float
        Cruise speed, m/s (clipped to ``params.max_speed``).

    Returns
    -------
    (len(legs),) float
        Seconds; NaN for a leg that does not finish within
        ``max_factor * L / speed + 60`` s.

    Examples
    --------
    >>> t = leg_times(QuadrotorParams(), [[[0, 0, 5], [10, 0, 5]]], 1.1)
    >>> bool(10 / 1.1 < t[0] < 1.5 * 10 / 1.1)
    True
    """
    if dt is not None:
        params = params.replace(dt=dt)
    arrs = [np.asarray(leg, float).reshape(-1, 3) for leg in legs]
    if not arrs:
        return np.zeros(0)
    offsets = np.zeros(len(arrs) + 1, np.int64)
    offsets[1:] = np.cumsum([len(a) for a in arrs])
    pts = np.vstack(arrs)
    return _legs.leg_times(params.packed(), pts, offsets, float(speed), float(acceptance), bool(stop_at_end),
                       float(max_factor))
