"""The two simulator models against what they must reproduce (issue 14).

* paper: the per-stop overhead on stops spaced like the paper's (4.5 m on
  average, 1.1 m/s) is 0.9-1.2 s (the paper's figures give 1.06 s), and no
  stop is overshot past its acceptance radius;
* px4: rest-to-rest straight legs of 1-30 m take within 5 % of the closed-form
  jerk-limited time, computed here from its own formula (not sitl.px4).
"""

import math

import numpy as np
import pytest

import sitl

PAPER = sitl.QuadrotorParams.preset("paper")
PX4 = sitl.QuadrotorParams.preset("px4")


def _chain(n=40, seed=2, altitude=5.0):
    """Stops 2-7 m apart (4.5 m on average) in random horizontal directions, heading held."""
    rng = np.random.default_rng(seed)
    cur = np.array([0.0, 0.0, altitude])
    wps = [sitl.Waypoint("takeoff", cur.copy(), stop=True)]
    for _ in range(n):
        length, th = rng.uniform(2.0, 7.0), rng.uniform(0, 2 * math.pi)
        cur = cur + length * np.array([math.cos(th), math.sin(th), 0.0])
        wps.append(sitl.Waypoint("waypoint", cur.copy(), stop=True))
    return wps


def _stop_overheads(params, wps, speed=1.1, record_dt=0.05):
    start = np.array([wps[0].position[0], wps[0].position[1], 0.0])
    r = sitl.fly(params, start, wps + [sitl.Waypoint("land", start)], speed, record_dt=record_dt)
    assert r.finished and r.landed
    t = np.array([tt for _, tt in r.reached])[: len(wps)]
    pos = np.array([w.position for w in wps])
    legs = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    return np.diff(t) - legs / speed, legs, r


def test_paper_model_stop_overhead_matches_the_paper():
    over, legs, _ = _stop_overheads(PAPER, _chain())
    assert 4.0 <= legs.mean() <= 5.0
    assert 0.9 <= over.mean() <= 1.2, over.mean()


def test_paper_model_does_not_overshoot_stops():
    """Once inside a stop's acceptance radius the vehicle stays inside until the next waypoint is active."""
    wps = _chain(n=15, seed=5)
    _, _, r = _stop_overheads(PAPER, wps, record_dt=0.01)
    traj = r.trajectory
    for k, w in enumerate(wps[1:], start=1):
        rows = traj[traj[:, 10] == k]
        d = np.linalg.norm(rows[:, 1:4] - w.position, axis=1)
        inside = np.flatnonzero(d < w.acceptance)
        assert len(inside), k
        assert d[inside[0]:].max() < w.acceptance, (k, d[inside[0]:].max())


def _closed_form_rest_to_rest(length, v, a, j):
    """Time-optimal rest-to-rest time with speed <= v, |acceleration| <= a, |jerk| <= j.

    Speeding up from rest to a peak w and back takes t_w = w/a + a/j when
    w >= a^2/j (acceleration saturates), else 2 sqrt(w/j); the distance is
    w * t_w. Cruise fills the rest of the length at v; a shorter leg peaks
    below v, found from the distance equation.
    """
    def ramp(w):
        return w / a + a / j if w >= a * a / j else 2.0 * math.sqrt(w / j)

    if length >= v * ramp(v):
        return length / v + ramp(v)
    # peak below v: w * ramp(w) = length; saturated branch is the quadratic w^2/a + w a/j = length
    w = (-a / j + math.sqrt((a / j) ** 2 + 4.0 * length / a)) * a / 2.0
    if w < a * a / j:
        w = (length * length * j / 4.0) ** (1.0 / 3.0)  # 2 w sqrt(w/j) = length
    return 2.0 * ramp(w)


@pytest.mark.parametrize("direction", [(1.0, 0.0, 0.0), (0.6, -0.8, 0.0)])
def test_px4_straight_legs_take_the_closed_form_jerk_limited_time(direction):
    lengths = [1.0, 2.0, 4.5, 10.0, 30.0]
    u = np.array(direction)
    legs = [np.array([[0.0, 0.0, 5.0], [0.0, 0.0, 5.0] + L * u]) for L in lengths]
    t = sitl.leg_times(PX4, legs, 1.1, acceptance=0.3)
    want = np.array([_closed_form_rest_to_rest(L, 1.1, PX4.acc_hor, PX4.jerk) for L in lengths])
    assert np.all(np.abs(t / want - 1.0) <= 0.05), list(zip(lengths, t, want))


def test_px4_mission_reaches_every_stop_and_lands():
    wps = _chain(n=10, seed=7)
    over, _, r = _stop_overheads(PX4, wps)
    assert [j for j, _ in r.reached] == list(range(len(wps) + 1))
    # rest to rest at 1.1 m/s with MPC_ACC_HOR 3, MPC_JERK_AUTO 4: 2 sqrt(v / j) = 1.05 s a stop
    assert np.all(over > 0.9) and np.all(over < 1.3), over


def test_px4_preset_and_bad_model():
    assert PX4.px4_trajectory == 1.0 and PAPER.px4_trajectory == 0.0
    assert PX4.mass == PAPER.mass  # one airframe
    with pytest.raises(sitl.ParamsError, match="model"):
        sitl.QuadrotorParams.preset("ardupilot")
    with pytest.raises(sitl.ParamsError, match="px4_trajectory"):
        sitl.QuadrotorParams(px4_trajectory=2)
