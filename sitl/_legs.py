"""Batch simulated leg times (the planner's edge weights), compiled with numba.

Each leg is flown by :func:`sitl._kernel.advance` from rest at its first
point; the public face is :func:`sitl.flight.leg_times`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sitl import px4
from sitl._kernel import (F_GROUND, F_OM, F_SPEED, F_U1, GOTO, GRAV, I_CUR, I_DONE, I_MODE, LAND, MASS, NF, NI,
                          NREC, PX4TRAJ, VMAX, WAYPOINT, B, DT, advance, reset_reference, togo_after)


@njit(cache=True)
def leg_times(P, pts, offsets, speed, acc, stop_at_end, max_factor):
    """Simulated time of each polyline leg, from rest at its first point.

    ``pts`` (N, 3) stacks the legs; leg k is ``pts[offsets[k]:offsets[k+1]]``.
    NaN where a leg does not finish within ``max_factor * L / speed + 60`` s.
    """
    nl = offsets.shape[0] - 1
    out = np.empty(nl)
    vmax = min(speed, P[VMAX])
    for k in range(nl):
        a = offsets[k]
        e = offsets[k + 1]
        m = e - a - 1
        if m <= 0:
            out[k] = 0.0
            continue
        wpos = pts[a + 1 : e].copy()
        length = 0.0
        for j in range(a, e - 1):
            dx = pts[j + 1, 0] - pts[j, 0]
            dy = pts[j + 1, 1] - pts[j, 1]
            dz = pts[j + 1, 2] - pts[j, 2]
            length += math.sqrt(dx * dx + dy * dy + dz * dz)
        wyaw = np.full(m, np.nan)
        wstop = np.zeros(m, np.int64)
        if stop_at_end:
            wstop[m - 1] = 1
        whold = np.zeros(m)
        wacc = np.full(m, acc)
        wkind = np.full(m, WAYPOINT, np.int64)
        wtogo = togo_after(wpos, wstop, wkind)
        if not stop_at_end:
            wtogo[m - 1] = 0.0
        x = np.zeros(12)
        x[0] = pts[a, 0]
        x[1] = pts[a, 1]
        x[2] = pts[a, 2]
        ist = np.zeros(NI, np.int64)
        ist[I_CUR] = 0
        ist[I_MODE] = GOTO
        fst = np.zeros(NF)
        fst[F_GROUND] = -1e300
        fst[F_SPEED] = vmax
        oh = math.sqrt(P[MASS] * P[GRAV] / (4.0 * P[B]))
        for j in range(4):
            fst[F_OM + j] = oh
        fst[F_U1] = P[MASS] * P[GRAV]
        reset_reference(x, fst, ist)
        wvx = px4.exit_speeds(wpos, wstop, wkind, wacc, vmax, P, LAND, pts[a]) if P[PX4TRAJ] != 0.0 else np.zeros(m)
        if not stop_at_end:
            wvx[m - 1] = vmax
        nsteps = int((max_factor * length / vmax + 60.0) / P[DT])
        rec = np.empty((0, NREC))
        reach = np.empty((m + 1, 2))
        _, nreach = advance(x, ist, fst, P, wpos, wyaw, wstop, whold, wacc, wkind, wtogo, wvx, nsteps, 0, rec, reach,
                             True)
        if ist[I_DONE] != 0 and nreach > 0:
            out[k] = reach[nreach - 1, 1]
        else:
            out[k] = np.nan
    return out
