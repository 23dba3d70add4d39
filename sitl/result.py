"""What a simulated flight reports: times, distance, clearance, trajectory."""

from __future__ import annotations

import io
import math
from dataclasses import dataclass

import numpy as np

__all__ = ["FlightResult", "COLUMNS", "trajectory_csv", "plot_positions"]

#: trajectory columns: seconds; metres local ENU; radians (ZYX, yaw 0 = east, CCW); m/s; index
COLUMNS = ("t", "x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz", "active")


@dataclass(frozen=True, eq=False)
class FlightResult:
    """The outcome of :func:`sitl.fly`.

    Attributes
    ----------
    total_time : float
        Seconds from rotor start to touchdown (or to the end of the last
        waypoint): the paper's cost c.
    finished, landed : bool
        Every waypoint done; touched down on a ``land`` waypoint.
    leg_times : (k,) float
        Seconds between consecutive stops (take-off, each stop waypoint, the
        landing), holds counted in the leg that follows them.
    leg_ends : (k,) int
        Waypoint index ending each leg.
    distance : float
        Metres flown (along the recorded trajectory).
    path_length : float
        Metres along the waypoint polyline from the start (the paper's L).
    speed : float
        Cruise speed flown, m/s.
    reached : tuple of (int, float)
        (waypoint index, t) of each waypoint done, in order.
    trajectory : (m, 11) float
        Rows of :data:`COLUMNS`, every ``record_dt`` seconds and at the end.
    min_clearance : float or None
        Smallest distance of a trajectory row to an obstacle, metres (None
        without obstacles); ``clearance_at`` (3,) and ``clearance_time`` where
        and when.
    """

    total_time: float
    finished: bool
    landed: bool
    leg_times: np.ndarray
    leg_ends: np.ndarray
    distance: float
    path_length: float
    speed: float
    reached: tuple
    trajectory: np.ndarray
    n_waypoints: int
    min_clearance: float | None = None
    clearance_at: np.ndarray | None = None
    clearance_time: float | None = None

    @classmethod
    def of(cls, flight, path_length: float, obstacles=None) -> "FlightResult":
        """Collect a (finished or abandoned) :class:`~sitl.Flight`."""
        traj = flight.trajectory()
        reached = tuple(flight.reached)
        stops = {j for j, w in enumerate(flight.waypoints) if w.is_stop}
        ends, times, last = [], [], 0.0
        for j, t in reached:
            if j in stops:
                ends.append(j)
                times.append(t - last)
                last = t
        dist = float(np.linalg.norm(np.diff(traj[:, 1:4], axis=0), axis=1).sum()) if len(traj) > 1 else 0.0
        clr = at = when = None
        if obstacles is not None and len(traj):
            fn = getattr(obstacles, "distance", obstacles)
            d = np.asarray(fn(traj[:, 1:4]), float).reshape(-1)
            k = int(np.argmin(d))
            clr, at, when = float(d[k]), traj[k, 1:4].copy(), float(traj[k, 0])
        return cls(
            total_time=flight.t,
            finished=flight.done,
            landed=flight.landed,
            leg_times=np.array(times, float),
            leg_ends=np.array(ends, np.int64),
            distance=dist,
            path_length=float(path_length),
            speed=flight.speed,
            reached=reached,
            trajectory=traj,
            n_waypoints=len(flight.waypoints),
            min_clearance=clr,
            clearance_at=at,
            clearance_time=when,
        )

    @property
    def nominal_time(self) -> float:
        """L / v: the polyline length flown at cruise speed all the way, seconds."""
        return self.path_length / self.speed

    def summary(self) -> dict:
        """JSON-ready summary (seconds, metres)."""
        out = {
            "flight_time": round(self.total_time, 3),
            "finished": self.finished,
            "landed": self.landed,
            "distance": round(self.distance, 3),
            "path_length": round(self.path_length, 3),
            "speed": self.speed,
            "nominal_time": round(self.nominal_time, 3),
            "time_ratio": round(self.total_time / self.nominal_time, 4) if self.nominal_time > 0 else None,
            "waypoints": self.n_waypoints,
            "waypoints_reached": len(self.reached),
            "reached": [[j, round(t, 3)] for j, t in self.reached],
            "leg_times": [round(float(t), 3) for t in self.leg_times],
            "leg_ends": [int(j) for j in self.leg_ends],
            "min_clearance": None if self.min_clearance is None else round(self.min_clearance, 4),
            "clearance_at": None if self.clearance_at is None else [round(float(v), 3) for v in self.clearance_at],
            "clearance_time": None if self.clearance_time is None else round(self.clearance_time, 3),
        }
        return out


def trajectory_csv(result: FlightResult) -> str:
    """The trajectory as CSV text, a header of :data:`COLUMNS` then fixed-precision rows."""
    buf = io.StringIO()
    buf.write(",".join(COLUMNS) + "\n")
    for row in result.trajectory:
        buf.write(
            f"{row[0]:.3f},{row[1]:.4f},{row[2]:.4f},{row[3]:.4f},{row[4]:.5f},{row[5]:.5f},{row[6]:.5f},"
            f"{row[7]:.4f},{row[8]:.4f},{row[9]:.4f},{int(row[10])}\n"
        )
    return buf.getvalue()


def plot_positions(result: FlightResult, waypoints=None, title: str | None = None) -> bytes:
    """PNG bytes: x, y, z against time, like the paper's Fig. 3.

    With ``waypoints`` (the flown :class:`~sitl.Waypoint` list) the active
    reference of each axis is drawn dashed.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    traj = result.trajectory
    fig = Figure(figsize=(9, 5), dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    t = traj[:, 0]
    for col, name, colour in ((1, "x", "tab:blue"), (2, "y", "tab:orange"), (3, "z", "tab:green")):
        ax.plot(t, traj[:, col], color=colour, label=name)
        if waypoints:
            ref = np.array([w.position for w in waypoints])
            idx = np.clip(traj[:, 10].astype(int), 0, len(ref) - 1)
            ax.plot(t, ref[idx, col - 1], color=colour, linestyle="--", linewidth=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("position (m, local ENU)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    ax.set_title(title or f"simulated flight: {result.total_time:.1f} s, {result.distance:.1f} m")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    return buf.getvalue()


def _finite(v) -> bool:
    return v is not None and math.isfinite(v)
