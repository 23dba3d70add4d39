"""Camera and gimbal: the gimbal pitch at each stop and the camera actions of the scene.

:func:`gimbal_pitch_for` / :func:`apply_camera` set them on a
:class:`~missionplan.mission.Mission` (fixed pitch, or ``auto``: aimed at the
nearest obstacle point).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..geometry.surfaces import nearest_surface

__all__ = ["gimbal_pitch_for", "apply_camera"]


def gimbal_pitch_for(mission, scene) -> np.ndarray | None:
    """Gimbal pitch at each waypoint of ``mission``, degrees (0 level, -90 down).

    With ``camera.gimbal_pitch`` a number, that number at every stop; with
    ``auto`` (``None``), the elevation angle from the stop to the nearest
    point of any obstacle, clipped to the scene format's range [-90, 30]
    (0 when the scene has no obstacle). A point carrying its own pitch
    (``scene.pitch``: generated coverage viewpoints) keeps it. NaN at
    transit waypoints. ``None`` when the scene has no ``camera`` section.

    Examples
    --------
    >>> from missionplan.scene import parse_scene
    >>> s = parse_scene({"missionplan": 1, "start": [0, 0, 0], "camera": {"gimbal_pitch": "auto"},
    ...                  "obstacles": [{"box": {"min": [2, -1, 0], "max": [3, 1, 1]}}],
    ...                  "inspection_points": [[0, 0, 3]]})
    >>> class M: positions = np.array([[0.0, 0.0, 3.0]]); stop = np.array([True])
    >>> gimbal_pitch_for(M, s).round(1).tolist()
    [-45.0]
    """
    cam = scene.camera
    if cam is None:
        return None
    x = np.asarray(mission.positions, float).reshape(-1, 3)
    stop = np.asarray(mission.stop, bool)
    out = np.full(len(x), np.nan)
    idx = np.flatnonzero(stop)
    if not len(idx):
        return out
    if cam.gimbal_pitch is not None:
        out[idx] = float(cam.gimbal_pitch)
    elif not scene.obstacles:
        out[idx] = 0.0
    else:
        target = nearest_surface(scene, x[idx])[0]
        v = target - x[idx]
        horiz = np.hypot(v[:, 0], v[:, 1])
        pitch = np.degrees(np.arctan2(v[:, 2], horiz))
        out[idx] = np.clip(pitch, -90.0, 30.0)
    own = getattr(scene, "pitch", None)
    point = getattr(mission, "point", None)
    if own is not None and point is not None:
        p = np.asarray(point, int)[idx]
        mine = np.where(p >= 0, np.asarray(own, float)[np.maximum(p, 0)], np.nan)
        out[idx] = np.where(np.isfinite(mine), mine, out[idx])
    return out


def apply_camera(mission, scene):
    """``mission`` with the scene's camera and gimbal pitch set (unchanged without ``camera``).

    See `gimbal_pitch_for`; the exporters (`mission_items`) then write the
    gimbal item before each stop and the photo after each hold.
    """
    if scene.camera is None:
        return mission
    return dataclasses.replace(mission, camera=scene.camera, gimbal_pitch=gimbal_pitch_for(mission, scene))
