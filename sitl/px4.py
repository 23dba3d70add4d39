"""A jerk-limited position reference with PX4's auto-mode limits (compiled with numba).

PX4 multicopters in missions track a trajectory whose acceleration is bounded
by MPC_ACC_HOR (vertically MPC_ACC_UP_MAX / MPC_ACC_DOWN_MAX), whose jerk is
bounded by MPC_JERK_AUTO and whose speed is bounded by the cruise speed
(vertically MPC_Z_V_AUTO_UP / DN). It comes to rest at a waypoint that needs
a stop, and passes other waypoints at a speed bounded by the turn
(PX4 ``TrajMath``: sqrt(MPC_XY_TRAJ_P * MPC_ACC_HOR * r * tan(alpha / 2))).

Here the reference moves along the straight segment to the active waypoint
with a 7-phase speed profile (jerk +j, 0, -j; cruise; -j, 0, +j), planned
when the segment starts from the entry speed, the segment's length and the
highest exit speed the following segments allow. Acceleration is zero at
every waypoint. Rest to rest on one straight segment, this is the
time-optimal jerk-limited profile. How it differs from PX4's online
generator is in ``docs/sitl.md``.

Parameter indices come from :data:`sitl.params.FIELD_INDEX` (checked by the
tests); units are metres, seconds, m/s, m/s^2, m/s^3.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# indices into the packed parameters (see sitl.params.FIELD_INDEX)
VMAX = 11
ACCHOR, JERK, ACCUP, ACCDOWN, ZVUP, ZVDOWN, TRAJP, ALTRAD, TKOSPEED, LANDSPEED = range(27, 37)

#: phases of a segment profile: jerk sign of each (cruise has none)
PHASE_JERK = (1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0)
NPHASE = 7


@njit(cache=True)
def ramp_times(dv, a, j):
    """(T1, T2): jerk-limited change of speed by ``dv`` >= 0 with acceleration <= a."""
    if dv <= 0.0:
        return 0.0, 0.0
    if dv >= a * a / j:
        return a / j, dv / a - a / j
    return math.sqrt(dv / j), 0.0


@njit(cache=True)
def change_distance(v0, v1, a, j):
    """Metres covered changing speed from v0 to v1 (zero acceleration at both ends)."""
    t1, t2 = ramp_times(abs(v1 - v0), a, j)
    return 0.5 * (v0 + v1) * (2.0 * t1 + t2)


@njit(cache=True)
def speed_within(v0, length, a, j, up):
    """Highest (``up``) or lowest final speed reachable from v0 within ``length`` metres."""
    lo = v0 if up else 0.0
    hi = v0 + 100.0 if up else v0
    if not up and change_distance(v0, 0.0, a, j) <= length:
        return 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        d = change_distance(v0, mid, a, j)
        if (d <= length) == up:
            lo = mid
        else:
            hi = mid
    return lo if up else hi


@njit(cache=True)
def entry_speed_for(v1, length, a, j):
    """Highest speed from which one can slow to v1 within ``length`` metres."""
    lo = v1
    hi = v1 + 100.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if change_distance(mid, v1, a, j) <= length:
            lo = mid
        else:
            hi = mid
    return lo


@njit(cache=True)
def segment_limits(dx, dy, dz, cruise, P):
    """(speed, acceleration) limits along a segment of direction (dx, dy, dz)."""
    n = math.sqrt(dx * dx + dy * dy + dz * dz)
    if n < 1e-12:
        return cruise, P[ACCHOR]
    uxy = math.sqrt(dx * dx + dy * dy) / n
    uz = dz / n
    v = 1e300
    a = 1e300
    if uxy > 1e-9:
        v = cruise / uxy
        a = P[ACCHOR] / uxy
    if abs(uz) > 1e-9:
        v = min(v, (P[ZVUP] if uz > 0 else P[ZVDOWN]) / abs(uz))
        a = min(a, min(P[ACCUP], P[ACCDOWN]) / abs(uz))
    return v, a


@njit(cache=True)
def plan(v_in, length, v_out_max, vmax, a, j, out):
    """Fill ``out[0:7]`` with the phase durations of one segment; returns the exit speed.

    Starts at ``v_in`` (zero acceleration), covers ``length`` metres, cruises
    at most at ``vmax`` and leaves at the highest speed <= ``v_out_max`` it
    can reach.
    """
    v_out = min(v_out_max, vmax)
    if v_out > v_in:
        if change_distance(v_in, v_out, a, j) > length:
            v_out = speed_within(v_in, length, a, j, True)
    elif v_out < v_in and change_distance(v_in, v_out, a, j) > length:
        v_out = speed_within(v_in, length, a, j, False)  # cannot slow enough: as slow as possible
    base = max(v_in, v_out)
    vp = base
    cruise_t = 0.0
    top = max(vmax, base)
    d_top = change_distance(v_in, top, a, j) + change_distance(top, v_out, a, j)
    if d_top <= length:
        vp = top
        cruise_t = (length - d_top) / top if top > 0 else 0.0
    else:
        lo = base
        hi = top
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if change_distance(v_in, mid, a, j) + change_distance(mid, v_out, a, j) <= length:
                lo = mid
            else:
                hi = mid
        vp = lo
        rest = length - change_distance(v_in, vp, a, j) - change_distance(vp, v_out, a, j)
        cruise_t = rest / vp if vp > 1e-9 else 0.0
    t1, t2 = ramp_times(vp - v_in, a, j)
    t5, t6 = ramp_times(vp - v_out, a, j)
    out[0] = t1
    out[1] = t2
    out[2] = t1
    out[3] = max(cruise_t, 0.0)
    out[4] = t5
    out[5] = t6
    out[6] = t5
    return v_out


@njit(cache=True)
def evaluate(phases, v_in, j, tau):
    """(s, v, a) at ``tau`` seconds into a planned segment (clamped at its end)."""
    s = 0.0
    v = v_in
    acc = 0.0
    left = tau
    for k in range(NPHASE):
        jk = 0.0
        if k == 0 or k == 6:
            jk = j
        elif k == 2 or k == 4:
            jk = -j
        h = min(left, phases[k])
        if h > 0.0:
            s += v * h + 0.5 * acc * h * h + jk * h * h * h / 6.0
            v += acc * h + 0.5 * jk * h * h
            acc += jk * h
        left -= phases[k]
        if left <= 0.0:
            break
    return s, v, acc


@njit(cache=True)
def duration(phases):
    """Seconds of a planned segment."""
    t = 0.0
    for k in range(NPHASE):
        t += phases[k]
    return t


@njit(cache=True)
def corner_speed(p0, p1, p2, acceptance, cruise, P):
    """PX4's speed limit at pass-through waypoint p1 between p0 -> p1 -> p2 (0: stop there).

    It stops when the altitude changes by NAV_MC_ALT_RAD or more on either
    side, or when p2 lies within the acceptance radius of p1 (horizontally).
    """
    ex = p1[0] - p0[0]
    ey = p1[1] - p0[1]
    nx = p2[0] - p1[0]
    ny = p2[1] - p1[1]
    le = math.sqrt(ex * ex + ey * ey)
    ln = math.sqrt(nx * nx + ny * ny)
    if abs(p1[2] - p0[2]) >= P[ALTRAD] or abs(p2[2] - p1[2]) >= P[ALTRAD]:
        return 0.0
    if ln < max(acceptance, 1e-3) or le < 1e-9:
        return 0.0
    # alpha: angle at p1 between the way back (p1 -> p0) and the way on (p1 -> p2); pi = straight on
    c = (-ex * nx - ey * ny) / (le * ln)
    alpha = math.acos(min(max(c, -1.0), 1.0))
    alpha = min(alpha, math.pi - 1e-6)
    return min(math.sqrt(P[TRAJP] * P[ACCHOR] * acceptance * math.tan(0.5 * alpha)), cruise)


@njit(cache=True)
def exit_speeds(wpos, wstop, wkind, wacc, cruise, P, land_kind, start):
    """Highest speed at which the reference may pass each waypoint (0 at stops and landings).

    A backward pass: the turn limit of :func:`corner_speed`, the speed limits
    of both segments, and what the next segment needs to slow down to its
    own exit speed.
    """
    n = wpos.shape[0]
    out = np.zeros(n)
    for i in range(n - 2, -1, -1):
        if wstop[i] != 0 or wkind[i] == land_kind or wkind[i + 1] == land_kind:
            continue
        p0 = start if i == 0 else wpos[i - 1]
        v = corner_speed(p0, wpos[i], wpos[i + 1], wacc[i], cruise, P)
        if v <= 0.0:
            continue
        d = wpos[i] - p0
        vin, _ = segment_limits(d[0], d[1], d[2], cruise, P)
        d = wpos[i + 1] - wpos[i]
        vnx, anx = segment_limits(d[0], d[1], d[2], cruise, P)
        length = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        v = min(v, vin, vnx, entry_speed_for(out[i + 1], length, anx, P[JERK]))
        out[i] = v
    return out


@njit(cache=True)
def timeline(wpos, wstop, wacc, cruise, P, start, first_kind_takeoff):
    """Seconds the reference spends on each segment ``previous -> wpos[i]``, as the kernel flies it.

    The same plans as :func:`sitl._kernel.reference` (exit speeds from
    :func:`exit_speeds`, one control period per started period), without the
    vehicle: the flight-time estimate of the PX4 model adds stops' heading
    waits and the landing to these.
    """
    n = wpos.shape[0]
    kinds = np.zeros(n, np.int64)  # all pass-through or stop waypoints (no landing here)
    wvx = exit_speeds(wpos, wstop, kinds, wacc, cruise, P, -1, start)
    out = np.zeros(n)
    phases = np.zeros(NPHASE)
    h = P[25]  # dt
    v_in = 0.0
    prev = start.copy()
    for i in range(n):
        d = wpos[i] - prev
        length = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        vmax, amax = segment_limits(d[0], d[1], d[2], cruise, P)
        if i == 0 and first_kind_takeoff:
            vmax = min(vmax, P[TKOSPEED])
        v_in = plan(v_in, length, wvx[i], vmax, amax, P[JERK], phases)
        out[i] = math.ceil(duration(phases) / h - 1e-9) * h
        prev = wpos[i].copy()
    return out
