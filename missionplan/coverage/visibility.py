"""Which surface samples a camera sees, and which samples any camera could see.

A sample ``s`` (outward normal ``n``) is **seen** by a camera at ``c`` with
compass yaw and gimbal pitch when all of these hold:

* distance: ``min <= |c - s| <= max`` (``coverage.distance``);
* incidence: the angle between ``c - s`` and ``n`` is at most ``max_incidence``;
* frustum: in the camera frame (forward from yaw and pitch, right, up) the
  direction to ``s`` is ahead, within ``hfov / 2`` sideways and ``vfov / 2``
  up or down (a pinhole's rectangular frustum, compared as tangents);
* occlusion: the segment from ``c`` to ``s`` meets no obstacle
  (:mod:`missionplan.coverage.occlusion`, exact).

A sample is **coverable** when some free camera position (at least
``clearance`` from every obstacle, ``clearance`` above ``ground``, under
``geofence.max_altitude``) sees it with a gimbal pitch in the camera's range.
:func:`probe` decides it over a fixed set of rays per sample (the normal,
then 48 directions spread over the cone of ``max_incidence`` at three
distances), aiming each ray's camera at the sample: an under-estimate of the
true coverable set only where a sample is visible solely through gaps
narrower than that ray spacing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..geometry.obstacles import points_clearance_ok
from .occlusion import Occluders, occluders
from .spec import DEFAULT_HFOV, DEFAULT_VFOV

__all__ = ["ViewModel", "view_model", "camera_axes", "aim", "free_positions", "seen_pairs", "probe", "cone_rays",
           "PITCH_RANGE", "FREE_MARGIN"]

#: Gimbal pitch range of the scene format, degrees (0 level, -90 down).
PITCH_RANGE = (-90.0, 30.0)

#: Metres beyond ``clearance`` a generated camera position keeps (float rounding in the exports).
FREE_MARGIN = 0.01

_ANGLE_EPS = 1e-9


@dataclass(frozen=True, eq=False)
class ViewModel:
    """The camera, the coverage rules and the scene's free space, prepared once."""

    dmin: float
    dmax: float
    cos_incidence: float
    tan_h: float
    tan_v: float
    vfov: float
    pitch_lo: float
    pitch_hi: float
    clearance: float
    floor: float
    ceiling: float
    obstacle_set: object
    occluders: Occluders
    max_incidence: float


def view_model(scene, spec) -> ViewModel:
    """Prepare the rules of :mod:`missionplan.coverage.visibility` for ``scene`` and ``spec``."""
    cam = scene.camera
    hfov = getattr(cam, "hfov", DEFAULT_HFOV)
    vfov = getattr(cam, "vfov", DEFAULT_VFOV)
    fixed = None if cam is None else cam.gimbal_pitch
    lo, hi = PITCH_RANGE if fixed is None else (float(fixed), float(fixed))
    floor = -np.inf if scene.ground is None else scene.ground + scene.vehicle.clearance
    ceiling = np.inf
    if scene.geofence is not None and scene.geofence.max_altitude is not None:
        ceiling = float(scene.start[2]) + scene.geofence.max_altitude
    return ViewModel(dmin=float(spec.distance[0]), dmax=float(spec.distance[1]),
                     cos_incidence=math.cos(math.radians(spec.max_incidence)),
                     tan_h=math.tan(math.radians(hfov / 2)), tan_v=math.tan(math.radians(vfov / 2)), vfov=vfov,
                     pitch_lo=lo, pitch_hi=hi, clearance=scene.vehicle.clearance, floor=floor, ceiling=ceiling,
                     obstacle_set=scene.obstacle_set, occluders=occluders(scene),
                     max_incidence=float(spec.max_incidence))


def camera_axes(yaw, pitch):
    """Forward, right and up unit vectors (m, 3) of cameras at compass ``yaw`` and ``pitch`` (degrees)."""
    psi = np.radians(np.asarray(yaw, float))
    th = np.radians(np.asarray(pitch, float))
    f = np.stack([np.cos(th) * np.sin(psi), np.cos(th) * np.cos(psi), np.sin(th)], axis=-1)
    r = np.stack([np.cos(psi), -np.sin(psi), np.zeros_like(psi)], axis=-1)
    return f, r, np.cross(r, f)


def aim(model: ViewModel, cameras, targets):
    """Yaw and gimbal pitch (degrees) pointing each camera at its target, pitch clipped to the range.

    Straight above or below the target the yaw is 0 (any yaw sees it).
    """
    d = np.asarray(targets, float) - np.asarray(cameras, float)
    horiz = np.hypot(d[:, 0], d[:, 1])
    yaw = np.where(horiz > 1e-9, np.mod(np.degrees(np.arctan2(d[:, 0], d[:, 1])), 360.0), 0.0)
    pitch = np.clip(np.degrees(np.arctan2(d[:, 2], horiz)), model.pitch_lo, model.pitch_hi)
    return yaw, pitch


def free_positions(model: ViewModel, x) -> np.ndarray:
    """Whether each camera position is free: clearance (+ :data:`FREE_MARGIN`), above ground, under the ceiling."""
    x = np.asarray(x, float).reshape(-1, 3)
    ok = (x[:, 2] >= model.floor + FREE_MARGIN) & (x[:, 2] <= model.ceiling - FREE_MARGIN)
    if len(model.obstacle_set) and ok.any():
        idx = np.flatnonzero(ok)
        ok[idx] = points_clearance_ok(model.obstacle_set, x[idx], model.clearance + FREE_MARGIN)
    return ok


def _dot(a, b):
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]


def _geometric(model: ViewModel, cams, yaw, pitch, points, normals, ci, si):
    """Pairs (camera ``ci``, sample ``si``) passing the distance, incidence and frustum tests, in stages."""
    d = points[si] - cams[ci]
    dist = np.sqrt(_dot(d, d))
    ok = (dist >= model.dmin - 1e-9) & (dist <= model.dmax + 1e-9)
    ok &= -_dot(d, normals[si]) >= model.cos_incidence * dist - 1e-12
    ci, si, d = ci[ok], si[ok], d[ok]
    f, r, u = camera_axes(yaw, pitch)
    z = _dot(d, f[ci])
    ok = z > 1e-9
    ok &= np.abs(_dot(d, r[ci])) <= model.tan_h * z + _ANGLE_EPS
    ok &= np.abs(_dot(d, u[ci])) <= model.tan_v * z + _ANGLE_EPS
    return ci[ok], si[ok]


def seen_pairs(model: ViewModel, samples, cameras, yaw, pitch, tree: cKDTree | None = None):
    """All (camera, sample) pairs where the camera sees the sample; two int arrays, sorted by camera."""
    cams = np.asarray(cameras, float).reshape(-1, 3)
    if not len(cams) or not len(samples):
        return np.zeros(0, int), np.zeros(0, int)
    tree = tree or cKDTree(samples.points)
    pairs = cKDTree(cams).sparse_distance_matrix(tree, model.dmax + 1e-6, output_type="ndarray")
    ci, si = _geometric(model, cams, yaw, pitch, samples.points, samples.normals,
                        pairs["i"].astype(np.int64), pairs["j"].astype(np.int64))
    order = np.argsort(ci * len(samples) + si, kind="stable")
    ci, si = ci[order], si[order]
    vis = ~model.occluders.blocked(cams[ci], samples.points[si])
    return ci[vis], si[vis]


def cone_rays(max_incidence: float, n: int = 48) -> np.ndarray:
    """(n, 2) polar and azimuth angles (radians) spread evenly over the cone of ``max_incidence``.

    A Fibonacci spiral on the spherical cap, the rim kept one degree inside.
    """
    cap = math.radians(max(max_incidence - 1.0, 0.5 * max_incidence))
    k = np.arange(n) + 0.5
    cos_polar = 1.0 - (1.0 - math.cos(cap)) * k / n
    azimuth = np.mod(k * math.pi * (3.0 - math.sqrt(5.0)), 2 * math.pi)
    return np.c_[np.arccos(cos_polar), azimuth]


def _tangents(n: np.ndarray):
    a = np.where(np.abs(n[:, 2:3]) < 0.9, np.array([[0.0, 0.0, 1.0]]), np.array([[1.0, 0.0, 0.0]]))
    t1 = np.cross(a, n)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    return t1, np.cross(n, t1)


def _ray_test(model: ViewModel, s, n, v, d):
    """Cameras at s + d v aimed at s: free, pitch reachable, unoccluded. Returns (ok, cams, yaw, pitch)."""
    cams = s + d[:, None] * v
    ok = free_positions(model, cams)
    yaw, pitch = aim(model, cams, s)
    want = np.degrees(np.arcsin(np.clip(-v[:, 2], -1.0, 1.0)))  # elevation of s - c
    ok &= np.abs(want - pitch) <= 0.5 * model.vfov - 1e-6
    idx = np.flatnonzero(ok)
    if len(idx):
        ok[idx] = ~model.occluders.blocked(cams[idx], s[idx])
    return ok, cams, yaw, pitch


def probe(model: ViewModel, samples, index=None, want: int = 1):
    """Coverability of samples by rays, with up to ``want`` witness cameras each.

    Rays per sample, in order: the normal at the middle distance; then the
    :func:`cone_rays` directions at three distances in the range. Samples
    stop once ``want`` rays succeed.

    Returns
    -------
    found : (k,) int
        Successful rays per sample of ``index`` (at most ``want``).
    witnesses : tuple of arrays
        ``(sample, camera (w, 3), yaw (w,), pitch (w,))`` of each success.
    """
    index = np.arange(len(samples)) if index is None else np.asarray(index, int)
    found = np.zeros(len(index), int)
    out_s, out_c, out_y, out_p = [], [], [], []
    span = model.dmax - model.dmin
    mid = model.dmin + 0.5 * span
    dists = (model.dmin + 0.15 * span, mid, model.dmax - 0.15 * span)
    rays = [(0.0, 0.0, mid)] + [(a, b, d) for d in (mid, dists[0], dists[2]) for a, b in cone_rays(model.max_incidence)]
    t1, t2 = _tangents(samples.normals[index])
    for polar, azimuth, dist in rays:
        todo = np.flatnonzero(found < want)
        if not len(todo):
            break
        n = samples.normals[index[todo]]
        v = math.cos(polar) * n + math.sin(polar) * (math.cos(azimuth) * t1[todo] + math.sin(azimuth) * t2[todo])
        ok, cams, yaw, pitch = _ray_test(model, samples.points[index[todo]], n, v, np.full(len(todo), dist))
        hit = todo[ok]
        found[hit] += 1
        out_s.append(index[hit])
        out_c.append(cams[ok])
        out_y.append(yaw[ok])
        out_p.append(pitch[ok])
    if not out_s:
        return found, (np.zeros(0, int), np.zeros((0, 3)), np.zeros(0), np.zeros(0))
    return found, (np.concatenate(out_s), np.vstack(out_c), np.concatenate(out_y), np.concatenate(out_p))
