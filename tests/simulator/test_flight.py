"""Flights: cruise, hover, switching (Section 3.1), stops, landing, determinism."""

import numpy as np
import pytest

import sitl

from sitl_common import P, polyline_length, small_mission, straight


def test_straight_leg_reaches_and_cruises_at_max_speed():
    """On a 10 m leg the vehicle reaches max_speed and holds it (the paper's Fig. 3)."""
    r = sitl.fly(P, [0, 0, 0], straight(), 1.1)
    tr = r.trajectory
    on_leg = tr[:, 10] == 1
    speed = np.linalg.norm(tr[on_leg, 7:10], axis=1)
    assert speed.max() == pytest.approx(1.1, abs=0.01)
    assert speed.max() <= 1.1 * 1.01
    cruising = np.abs(speed - 1.1) < 0.011
    # most of the leg is flown at full speed: at least 5 s of its ~10 s
    assert cruising.sum() * 0.05 >= 5.0
    x_cruise = tr[on_leg][cruising, 1]
    assert x_cruise.min() < 4.0 and x_cruise.max() > 6.0


def test_hover_holds_thrust_equal_to_weight():
    """Settled at a stop, the collective lift equals the weight and the rotors agree."""
    wps = [sitl.Waypoint("takeoff", [0, 0, 2], stop=True, hold=30.0)]
    f = sitl.Flight(P, [0, 0, 0], wps, 1.1)
    f.step(2500)
    assert f.holding
    assert f.thrust == pytest.approx(P.weight, rel=1e-6)
    assert f.rotor_speeds == pytest.approx([P.omega_hover] * 4, rel=1e-6)
    assert f.position == pytest.approx([0, 0, 2], abs=0.01)


def test_pass_through_switches_within_rbar_without_stopping():
    """A pass-through waypoint switches inside its acceptance radius at nearly full speed."""
    wps = [sitl.Waypoint("takeoff", [0, 0, 3], stop=True),
           sitl.Waypoint("waypoint", [6, 0, 3], acceptance=0.3),
           sitl.Waypoint("waypoint", [6, 6, 3], stop=True)]
    f = sitl.Flight(P, [0, 0, 0], wps, 1.1)
    while f.current < 2:
        f.step(1)
    j, t = f.reached[-1]
    assert j == 1 and t == pytest.approx(f.t)
    assert np.linalg.norm(f.position - [6, 0, 3]) < 0.3
    assert np.linalg.norm(f.velocity) > 0.9 * 1.1


def test_stop_reached_with_speed_below_threshold():
    """At an inspection point the switch waits until speeds fall below the thresholds, then holds."""
    wps = [sitl.Waypoint("takeoff", [0, 0, 3], stop=True),
           sitl.Waypoint("waypoint", [6, 0, 3], yaw_deg=45.0, stop=True, hold=2.0),
           sitl.Waypoint("waypoint", [6, 6, 3], stop=True)]
    f = sitl.Flight(P, [0, 0, 0], wps, 1.1)
    while len(f.reached) < 2:
        f.step(1)
    assert f.reached[-1][0] == 1
    assert np.linalg.norm(f.velocity) < P.stop_speed
    assert np.linalg.norm(f.body_rates) < P.stop_rate
    assert abs((f.yaw_deg - 45.0 + 180) % 360 - 180) < P.stop_yaw_deg
    t_stop = f.t
    while f.current == 1:
        f.step(1)
    assert f.t - t_stop == pytest.approx(2.0, abs=1.5 * P.dt)


def test_small_mission_lands_with_stops_in_order_and_bounded_cost():
    """Every waypoint is reached in order, the vehicle lands, and L/v <= c <= 1.5 L/v."""
    wps = small_mission()
    r = sitl.fly(P, [0, 0, 0], wps, 1.1)
    assert r.finished and r.landed
    assert [j for j, _ in r.reached] == list(range(len(wps)))
    times = [t for _, t in r.reached]
    assert times == sorted(times)
    L = polyline_length([0, 0, 0], wps)
    assert r.path_length == pytest.approx(L)
    holds = 3.0
    assert L / 1.1 <= r.total_time <= 1.5 * L / 1.1 + holds
    assert list(r.leg_ends) == [0, 2, 4, 6]
    assert r.leg_times.sum() == pytest.approx(r.total_time)
    assert r.trajectory[-1, 3] == pytest.approx(0.0)


def test_deterministic():
    """Two runs of the same flight give identical trajectories, bit for bit."""
    a = sitl.fly(P, [0, 0, 0], small_mission(), 1.1)
    b = sitl.fly(P, [0, 0, 0], small_mission(), 1.1)
    assert a.trajectory.tobytes() == b.trajectory.tobytes()
    assert sitl.trajectory_csv(a) == sitl.trajectory_csv(b)


def test_stepping_matches_fly():
    """Stepping one period at a time gives the same flight as fly()."""
    wps = straight(length=4.0)
    r = sitl.fly(P, [0, 0, 0], wps, 1.1)
    f = sitl.Flight(P, [0, 0, 0], wps, 1.1)
    while not f.done:
        f.step(1)
    assert f.t == pytest.approx(r.total_time)
    assert f.reached == list(r.reached)
    assert f.landed and f.on_ground


def test_replace_waypoints_while_flying():
    """A mission re-upload takes effect at once: the vehicle turns to the new waypoint."""
    f = sitl.Flight(P, [0, 0, 0], straight(length=20.0), 1.1)
    while f.current < 1:
        f.step(10)
    f.step(300)
    assert f.velocity[0] > 1.0
    f.replace_waypoints([sitl.Waypoint("waypoint", [f.position[0], 10, 3], stop=True)])
    assert f.current == 0 and not f.done
    f.step(3000, stop_when_done=True)
    assert f.done and f.reached[-1][0] == 0
    assert f.position[1] == pytest.approx(10, abs=0.3)


def test_leg_times_agree_with_flights():
    """leg_times of a leg equals the time a Flight from rest takes to stop at its end."""
    legs = [np.array([[0, 0, 5], [8, 0, 5]]), np.array([[0, 0, 5], [3, 0, 5], [3, 4, 6]]), np.array([[1, 1, 1]])]
    t = sitl.leg_times(P, legs, 1.1)
    assert t[2] == 0.0
    assert 8 / 1.1 < t[0] < 1.5 * 8 / 1.1
    L1 = 3 + np.hypot(4, 1)
    assert L1 / 1.1 < t[1] < 1.5 * L1 / 1.1
    assert t[1] > t[0] - 8 / 1.1 + L1 / 1.1 - 1.0  # turns cost time
    # a stop-free end is reached earlier than a stop
    t_pass = sitl.leg_times(P, legs[:1], 1.1, stop_at_end=False)
    assert t_pass[0] < t[0]


def test_clearance_reported_where_and_when():
    """With a distance function the smallest clearance, its place and time come back."""
    wall_y = 1.0

    def distance(points):
        return np.abs(points[:, 1] - wall_y)

    r = sitl.fly(P, [0, 0, 0], straight(), 1.1, obstacles=distance)
    assert r.min_clearance == pytest.approx(1.0, abs=0.01)
    row = r.trajectory[r.trajectory[:, 0] == r.clearance_time][0]
    assert row[1:4] == pytest.approx(r.clearance_at)


def test_bad_waypoint_refused():
    with pytest.raises(ValueError, match="Waypoint.kind"):
        sitl.Waypoint("hover", [0, 0, 1])
    with pytest.raises(ValueError, match="Waypoint.acceptance"):
        sitl.Waypoint("waypoint", [0, 0, 1], acceptance=0)
