"""The compiled core: eqs. 1-3, the three nested loops, Section 3.1 switching.

Everything here is scalar float code compiled by numba (``cache=True``), so
that one control period costs about a microsecond. The public face is
:mod:`sitl.flight`; nothing here is part of the API.

Conventions
-----------
State ``x`` (12,): position (x, y, z) local ENU metres; velocity (m/s);
attitude (roll phi, pitch theta, yaw psi) in radians, ZYX Euler angles of the
body frame (x forward, y left, z up) in ENU, so ``R = Rz(psi) Ry(theta)
Rx(phi)`` maps body to world (the paper's R(t)^T) and psi = 0 faces east;
body rates (p, q, r) in rad/s.

Rotors ("+" layout): 1 front (+x body), 2 right (-y), 3 back (-x), 4 left
(+y). Rotors 1 and 3 spin counter-clockwise seen from above (their drag
torque on the body is -z), 2 and 4 clockwise, so eq. 2 holds as written:
u2 = a (L4 - L2) rolls about +x, u3 = a (L3 - L1) pitches about +y,
u4 = (T2 + T4) - (T1 + T3) yaws about +z, and the rotors' net angular
momentum along body +z is J_p Omega_r with Omega_r = Om1 - Om2 + Om3 - Om4.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sitl import px4

# parameter indices (sitl.params.FIELD_INDEX; checked by the tests)
MASS, GRAV, ARM, IX, IY, IZ, JP, B, D, OMAX, OIDLE = range(11)
VMAX, AMAX, ABRAKE, TILT, RATE, YAWRATE, KPOS, KVEL, KATT, KRATE = range(11, 21)
STOPV, STOPW, STOPYAW, LANDDEPTH, DT, PX4TRAJ = range(21, 27)

# integer controller state
I_STEP, I_CUR, I_MODE, I_LANDED, I_DONE, I_HOLD0, I_CONTACT, I_RSEG, I_LANDPH = range(9)
NI = 9
# float controller state
F_YAWREF, F_GROUND, F_SPEED, F_U1, F_OM, F_HOVER, F_LANDZ = 0, 1, 2, 3, 4, 8, 11  # F_OM: 4 values, F_HOVER: 3
# PX4 reference (sitl.px4): position (3), segment start (3), direction (3), length, time into the
# segment, entry and exit speed, the 7 phase durations
F_RPOS, F_RSTART, F_RDIR, F_RLEN, F_RTAU, F_RVIN, F_RVEND, F_RPH = 12, 15, 18, 21, 22, 23, 24, 25
# the platform the vehicle stands on above the ground (sitl.Ground): top centre (3), radius (0: none)
F_PAD, F_PADR = 32, 35
NF = 36

GOTO, HOLD, HOVER, LANDED = 1, 2, 3, 4
TAKEOFF, WAYPOINT, LAND = 0, 1, 2
NREC = 11  # t, x, y, z, roll, pitch, yaw, vx, vy, vz, active


@njit(cache=True)
def wrap_pi(a):
    """Angle in [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def inputs(om1, om2, om3, om4, P):
    """Eqs. 1-2: u1..u4 and Omega_r from the rotor speeds."""
    b = P[B]
    d = P[D]
    s1 = om1 * om1
    s2 = om2 * om2
    s3 = om3 * om3
    s4 = om4 * om4
    u1 = b * (s1 + s2 + s3 + s4)
    u2 = P[ARM] * b * (s4 - s2)
    u3 = P[ARM] * b * (s3 - s1)
    u4 = d * (s2 + s4) - d * (s1 + s3)
    return u1, u2, u3, u4, om1 - om2 + om3 - om4


@njit(cache=True)
def deriv(x, u1, u2, u3, u4, omr, P, out):
    """Eq. 3 plus the Euler-angle kinematics: ``out = dx/dt``."""
    phi = x[6]
    th = x[7]
    psi = x[8]
    p = x[9]
    q = x[10]
    r = x[11]
    sphi = math.sin(phi)
    cphi = math.cos(phi)
    sth = math.sin(th)
    cth = math.cos(th)
    spsi = math.sin(psi)
    cpsi = math.cos(psi)
    f = u1 / P[MASS]
    out[0] = x[3]
    out[1] = x[4]
    out[2] = x[5]
    out[3] = f * (cpsi * sth * cphi + spsi * sphi)
    out[4] = f * (spsi * sth * cphi - cpsi * sphi)
    out[5] = f * (cth * cphi) - P[GRAV]
    out[6] = p + (sphi * q + cphi * r) * sth / cth
    out[7] = cphi * q - sphi * r
    out[8] = (sphi * q + cphi * r) / cth
    ix = P[IX]
    iy = P[IY]
    iz = P[IZ]
    jp = P[JP]
    out[9] = (iy - iz) / ix * q * r + u2 / ix - jp / ix * q * omr
    out[10] = (iz - ix) / iy * p * r + u3 / iy + jp / iy * p * omr
    out[11] = (ix - iy) / iz * p * q + u4 / iz


@njit(cache=True)
def rk4(x, om1, om2, om3, om4, P, h, k1, k2, k3, k4, tmp):
    """One RK4 step of length ``h`` with the rotor speeds held."""
    u1, u2, u3, u4, omr = inputs(om1, om2, om3, om4, P)
    deriv(x, u1, u2, u3, u4, omr, P, k1)
    for j in range(12):
        tmp[j] = x[j] + 0.5 * h * k1[j]
    deriv(tmp, u1, u2, u3, u4, omr, P, k2)
    for j in range(12):
        tmp[j] = x[j] + 0.5 * h * k2[j]
    deriv(tmp, u1, u2, u3, u4, omr, P, k3)
    for j in range(12):
        tmp[j] = x[j] + h * k3[j]
    deriv(tmp, u1, u2, u3, u4, omr, P, k4)
    for j in range(12):
        x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


@njit(cache=True)
def carrot(x, rx, ry, rz, togo, vmax, P):
    """The paper model's position loop: a speed-limited velocity command towards the reference."""
    ex = rx - x[0]
    ey = ry - x[1]
    ez = rz - x[2]
    dist = math.sqrt(ex * ex + ey * ey + ez * ez)
    togo_total = dist + togo
    vmag = min(vmax, P[KPOS] * togo_total, math.sqrt(2.0 * P[ABRAKE] * togo_total))
    if dist <= 1e-12:
        return 0.0, 0.0, 0.0
    return ex / dist * vmag, ey / dist * vmag, ez / dist * vmag


@njit(cache=True)
def control(x, vcx, vcy, vcz, afx, afy, afz, yaw_ref, P, omr):
    """The inner loops: velocity -> attitude -> rate -> rotors, for velocity command ``vc``.

    ``af`` is an acceleration feedforward (m/s^2; zero for the paper model).
    Returns the four rotor speeds (rad/s) and the collective thrust u1 (N).
    """
    m = P[MASS]
    g = P[GRAV]
    # velocity loop: acceleration command, limited
    ax = afx + P[KVEL] * (vcx - x[3])
    ay = afy + P[KVEL] * (vcy - x[4])
    az = afz + P[KVEL] * (vcz - x[5])
    amax = P[AMAX]
    ah = math.sqrt(ax * ax + ay * ay)
    if ah > amax:
        ax *= amax / ah
        ay *= amax / ah
    az = min(max(az, -amax), amax)
    fx = m * ax
    fy = m * ay
    fz = m * (az + g)
    fz = max(fz, 0.1 * m * g)
    fh = math.sqrt(fx * fx + fy * fy)
    tmax = math.tan(P[TILT] * math.pi / 180.0)
    if fh > fz * tmax:
        fx *= fz * tmax / fh
        fy *= fz * tmax / fh
    fn = math.sqrt(fx * fx + fy * fy + fz * fz)
    phi = x[6]
    th = x[7]
    psi = x[8]
    sphi = math.sin(phi)
    cphi = math.cos(phi)
    sth = math.sin(th)
    cth = math.cos(th)
    spsi = math.sin(psi)
    cpsi = math.cos(psi)
    fxh = cpsi * fx + spsi * fy
    fyh = -spsi * fx + cpsi * fy
    phid = math.asin(-fyh / fn)
    thd = math.atan2(fxh, fz)
    # collective thrust: the desired force projected on the actual body z
    u1 = fx * (cpsi * sth * cphi + spsi * sphi) + fy * (spsi * sth * cphi - cpsi * sphi) + fz * cth * cphi
    u1 = max(u1, 0.0)
    # attitude loop: Euler-angle errors -> Euler rates -> body rates
    yawrate = P[YAWRATE] * math.pi / 180.0
    rate = P[RATE] * math.pi / 180.0
    dphi = P[KATT] * (phid - phi)
    dth = P[KATT] * (thd - th)
    dpsi = P[KATT] * wrap_pi(yaw_ref - psi)
    dpsi = min(max(dpsi, -yawrate), yawrate)
    pc = dphi - sth * dpsi
    qc = cphi * dth + sphi * cth * dpsi
    rc = -sphi * dth + cphi * cth * dpsi
    pc = min(max(pc, -rate), rate)
    qc = min(max(qc, -rate), rate)
    rc = min(max(rc, -yawrate), yawrate)
    # rate loop with the gyroscopic and inertial coupling of eq. 3 cancelled
    p = x[9]
    q = x[10]
    r = x[11]
    ix = P[IX]
    iy = P[IY]
    iz = P[IZ]
    jp = P[JP]
    k = P[KRATE]
    tx = ix * k * (pc - p) - (iy - iz) * q * r + jp * q * omr
    ty = iy * k * (qc - q) - (iz - ix) * p * r - jp * p * omr
    tz = iz * k * (rc - r) - (ix - iy) * p * q
    # motor mixing: invert eq. 2 (yaw gets at most 20 % of the collective)
    b = P[B]
    kdb = P[D] / b
    tzmax = 0.2 * u1 * kdb
    tz = min(max(tz, -tzmax), tzmax)
    a = P[ARM]
    sa = 0.5 * (u1 + tz / kdb)  # L2 + L4
    sb = 0.5 * (u1 - tz / kdb)  # L1 + L3
    l4 = 0.5 * (sa + tx / a)
    l2 = 0.5 * (sa - tx / a)
    l3 = 0.5 * (sb + ty / a)
    l1 = 0.5 * (sb - ty / a)
    lmin = b * P[OIDLE] * P[OIDLE]
    lmax = b * P[OMAX] * P[OMAX]
    l1 = min(max(l1, lmin), lmax)
    l2 = min(max(l2, lmin), lmax)
    l3 = min(max(l3, lmin), lmax)
    l4 = min(max(l4, lmin), lmax)
    return math.sqrt(l1 / b), math.sqrt(l2 / b), math.sqrt(l3 / b), math.sqrt(l4 / b), u1


@njit(cache=True)
def togo_after(wpos, wstop, wkind):
    """Metres along the path from each waypoint to the next stop (0 at stops)."""
    n = wpos.shape[0]
    out = np.zeros(n)
    for i in range(n - 2, -1, -1):
        if wstop[i] != 0 or wkind[i] == LAND:
            out[i] = 0.0
        else:
            dx = wpos[i + 1, 0] - wpos[i, 0]
            dy = wpos[i + 1, 1] - wpos[i, 1]
            dz = wpos[i + 1, 2] - wpos[i, 2]
            out[i] = math.sqrt(dx * dx + dy * dy + dz * dz) + out[i + 1]
    return out


@njit(cache=True)
def activate(i, wyaw, wkind, x, fst, ist):
    """Make waypoint ``i`` the reference: take its yaw when it has one.

    A landing first flies level (at the altitude it is activated at) to
    above its touchdown point, then descends, as PX4's NAV_LAND does.
    """
    if i < wyaw.shape[0]:
        if not math.isnan(wyaw[i]):
            fst[F_YAWREF] = wyaw[i]
        if wkind[i] == LAND:
            fst[F_LANDZ] = x[2]
            ist[I_LANDPH] = 0


@njit(cache=True)
def on_pad(fst, x, y):
    """Within the platform's radius of its centre, horizontally (never, without a platform)."""
    r = fst[F_PADR]
    dx = x - fst[F_PAD]
    dy = y - fst[F_PAD + 1]
    return r > 0.0 and dx * dx + dy * dy <= r * r


@njit(cache=True)
def touchdown_z(fst, x, y, zg):
    """Where a landing at (x, y) touches down: the platform's top above it, else the ground plane."""
    return max(zg, fst[F_PAD + 2]) if on_pad(fst, x, y) else zg


@njit(cache=True)
def reset_reference(x, fst, ist):
    """The PX4 reference starts again at rest at the vehicle's position (new mission, take-off)."""
    for j in range(3):
        fst[F_RPOS + j] = x[j]
        fst[F_RSTART + j] = x[j]
    fst[F_RVEND] = 0.0
    ist[I_RSEG] = -1


@njit(cache=True)
def reference(ist, fst, P, wpos, wkind, wvx, i, zg, h):
    """Advance the PX4 reference one period towards waypoint ``i``: (p, v, a) and whether it arrived.

    A segment is planned (:func:`sitl.px4.plan`) when its target changes; a
    landing is two segments: level to above the touchdown point, then down
    at ``land_speed``.
    """
    tx = wpos[i, 0]
    ty = wpos[i, 1]
    tz = wpos[i, 2]
    key = 2 * i
    if wkind[i] == LAND:
        tz = max(fst[F_LANDZ], zg) if ist[I_LANDPH] == 0 else zg - P[LANDDEPTH]
        key += ist[I_LANDPH]
    j = P[px4.JERK]
    if ist[I_RSEG] != key:
        dx = tx - fst[F_RPOS]
        dy = ty - fst[F_RPOS + 1]
        dz = tz - fst[F_RPOS + 2]
        length = math.sqrt(dx * dx + dy * dy + dz * dz)
        vmax, amax = px4.segment_limits(dx, dy, dz, fst[F_SPEED], P)
        if wkind[i] == TAKEOFF:
            vmax = min(vmax, P[px4.TKOSPEED])
        if wkind[i] == LAND and ist[I_LANDPH] == 1:
            vmax = min(vmax, P[px4.LANDSPEED])
        for k in range(3):
            fst[F_RSTART + k] = fst[F_RPOS + k]
        fst[F_RDIR] = dx / length if length > 1e-12 else 0.0
        fst[F_RDIR + 1] = dy / length if length > 1e-12 else 0.0
        fst[F_RDIR + 2] = dz / length if length > 1e-12 else 0.0
        fst[F_RLEN] = length
        fst[F_RTAU] = 0.0
        fst[F_RVIN] = fst[F_RVEND]
        vout = wvx[i] if wkind[i] != LAND else 0.0
        fst[F_RVEND] = px4.plan(fst[F_RVIN], length, vout, vmax, amax, j, fst[F_RPH : F_RPH + 7])
        ist[I_RSEG] = key
    fst[F_RTAU] += h
    phases = fst[F_RPH : F_RPH + 7]
    done = fst[F_RTAU] >= px4.duration(phases) - 1e-9
    if done:
        s = fst[F_RLEN]
        v = fst[F_RVEND]
        a = 0.0
    else:
        s, v, a = px4.evaluate(phases, fst[F_RVIN], j, fst[F_RTAU])
        s = min(s, fst[F_RLEN])
    for k in range(3):
        fst[F_RPOS + k] = fst[F_RSTART + k] + fst[F_RDIR + k] * s
    d = fst[F_RDIR : F_RDIR + 3]
    return fst[F_RPOS], fst[F_RPOS + 1], fst[F_RPOS + 2], d[0] * v, d[1] * v, d[2] * v, d[0] * a, d[1] * a, d[2] * a, done


@njit(cache=True)
def advance(x, ist, fst, P, wpos, wyaw, wstop, whold, wacc, wkind, wtogo, wvx, nsteps, rec_every, rec, reach,
            stop_when_done):
    """Run up to ``nsteps`` control periods; returns (records written, reach events written).

    Stops early when the mission is done and ``stop_when_done``; otherwise
    the vehicle idles on the ground after landing, or hovers at the last
    waypoint of a mission without landing. ``rec`` receives a row every
    ``rec_every`` periods (0: none); ``reach`` receives (waypoint index, t).
    With ``P[PX4TRAJ]`` the position reference is the jerk-limited trajectory
    of :func:`reference` (``wvx``: exit speeds, :func:`sitl.px4.exit_speeds`).
    """
    n = wpos.shape[0]
    h = P[DT]
    k1 = np.empty(12)
    k2 = np.empty(12)
    k3 = np.empty(12)
    k4 = np.empty(12)
    tmp = np.empty(12)
    nrec = 0
    nreach = 0
    zg = fst[F_GROUND]
    stop_yaw = P[STOPYAW] * math.pi / 180.0
    traj = P[PX4TRAJ] != 0.0
    for _ in range(nsteps):
        if stop_when_done and ist[I_DONE] != 0:
            break
        mode = ist[I_MODE]
        i = ist[I_CUR]
        om1 = fst[F_OM]
        om2 = fst[F_OM + 1]
        om3 = fst[F_OM + 2]
        om4 = fst[F_OM + 3]
        omr = om1 - om2 + om3 - om4
        if mode == LANDED:
            om1 = om2 = om3 = om4 = P[OIDLE]
            u1 = 4.0 * P[B] * P[OIDLE] * P[OIDLE]
        else:
            rdone = False
            vcx = vcy = vcz = afx = afy = afz = 0.0
            if mode == HOVER:
                rx = fst[F_HOVER]
                ry = fst[F_HOVER + 1]
                rz = fst[F_HOVER + 2]
                togo = 0.0
                if traj:
                    vcx = P[KPOS] * (rx - x[0])
                    vcy = P[KPOS] * (ry - x[1])
                    vcz = P[KPOS] * (rz - x[2])
            elif traj:
                zl = touchdown_z(fst, wpos[i, 0], wpos[i, 1], zg)
                rx, ry, rz, rvx, rvy, rvz, afx, afy, afz, rdone = reference(ist, fst, P, wpos, wkind, wvx, i, zl, h)
                vcx = rvx + P[KPOS] * (rx - x[0])
                vcy = rvy + P[KPOS] * (ry - x[1])
                vcz = rvz + P[KPOS] * (rz - x[2])
                if rdone and wkind[i] == LAND and ist[I_LANDPH] == 0:
                    ist[I_LANDPH] = 1
            else:
                rx = wpos[i, 0]
                ry = wpos[i, 1]
                rz = wpos[i, 2]
                if wkind[i] == LAND:
                    hx = x[0] - rx
                    hy = x[1] - ry
                    zl = touchdown_z(fst, rx, ry, zg)
                    if math.sqrt(hx * hx + hy * hy) < wacc[i]:
                        rz = zl - P[LANDDEPTH]
                    else:
                        rz = max(fst[F_LANDZ], zl)
                togo = wtogo[i] if mode == GOTO else 0.0
                vcx, vcy, vcz = carrot(x, rx, ry, rz, togo, fst[F_SPEED], P)
            om1, om2, om3, om4, u1 = control(x, vcx, vcy, vcz, afx, afy, afz, fst[F_YAWREF], P, omr)
        fst[F_OM] = om1
        fst[F_OM + 1] = om2
        fst[F_OM + 2] = om3
        fst[F_OM + 3] = om4
        fst[F_U1] = u1
        zprev = x[2]
        rk4(x, om1, om2, om3, om4, P, h, k1, k2, k3, k4, tmp)
        contact = 0
        zs = zg  # the ground plane; the platform holds the vehicle up only from above (it can be flown under)
        if zprev >= fst[F_PAD + 2] - 1e-9 and on_pad(fst, x[0], x[1]):
            zs = max(zg, fst[F_PAD + 2])
        if x[2] < zs:
            x[2] = zs
            for j in (3, 4, 5, 6, 7, 9, 10, 11):
                x[j] = 0.0
            contact = 1
        ist[I_CONTACT] = contact
        ist[I_STEP] += 1
        step = ist[I_STEP]
        t = step * h
        # Section 3.1: switching
        if mode == GOTO:
            dx = x[0] - wpos[i, 0]
            dy = x[1] - wpos[i, 1]
            dz = x[2] - wpos[i, 2]
            dist = math.sqrt(dx * dx + dy * dy + dz * dz)
            arrived = False
            if wkind[i] == LAND:
                if contact == 1 and math.sqrt(dx * dx + dy * dy) < wacc[i]:
                    ist[I_MODE] = LANDED
                    ist[I_LANDED] = 1
                    ist[I_DONE] = 1
                    reach[nreach, 0] = i
                    reach[nreach, 1] = t
                    nreach += 1
            elif traj and wstop[i] == 0:
                arrived = rdone
            elif traj:  # PX4: horizontal radius, NAV_MC_ALT_RAD, MIS_YAW_ERR, once the trajectory is at rest
                arrived = (rdone and math.sqrt(dx * dx + dy * dy) < wacc[i] and abs(dz) < P[px4.ALTRAD]
                           and abs(wrap_pi(fst[F_YAWREF] - x[8])) < stop_yaw)
            elif dist < wacc[i]:
                if wstop[i] == 0:
                    arrived = True
                else:
                    speed = math.sqrt(x[3] * x[3] + x[4] * x[4] + x[5] * x[5])
                    w = math.sqrt(x[9] * x[9] + x[10] * x[10] + x[11] * x[11])
                    if speed < P[STOPV] and w < P[STOPW] and abs(wrap_pi(fst[F_YAWREF] - x[8])) < stop_yaw:
                        arrived = True
            if arrived:
                reach[nreach, 0] = i
                reach[nreach, 1] = t
                nreach += 1
                ist[I_MODE] = HOLD
                ist[I_HOLD0] = step
        if ist[I_MODE] == HOLD:
            if (step - ist[I_HOLD0]) * h >= whold[i] - 1e-12:
                i += 1
                ist[I_CUR] = i
                if i >= n:
                    ist[I_MODE] = HOVER
                    ist[I_DONE] = 1
                    fst[F_HOVER] = wpos[n - 1, 0]
                    fst[F_HOVER + 1] = wpos[n - 1, 1]
                    fst[F_HOVER + 2] = wpos[n - 1, 2]
                else:
                    ist[I_MODE] = GOTO
                    activate(i, wyaw, wkind, x, fst, ist)
        if rec_every > 0 and step % rec_every == 0 and nrec < rec.shape[0]:
            rec[nrec, 0] = t
            for j in range(9):
                rec[nrec, 1 + j] = x[j] if j < 3 else (x[j + 3] if j < 6 else x[j - 3])
            rec[nrec, 10] = ist[I_CUR]
            nrec += 1
        if stop_when_done and ist[I_DONE] != 0:
            break
    return nrec, nreach
