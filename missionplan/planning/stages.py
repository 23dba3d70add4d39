"""What the hierarchical and the flat planner share: the clock, connected roadmaps, smoothed legs."""

from __future__ import annotations

import logging
import time

import numpy as np

from ..errors import UnreachableError
from .legs import Legs
from ..geometry.polyline import polyline_lengths
from .paths import chain, shortest_path_closure, smooth_chains
from .roadmap import build_roadmap, sample_free_points
from .zones import region_padding
from .nearpaths import check_memory
from .roadmap import EDGE_CHUNK, candidate_estimate

__all__ = ["Clock", "connected_roadmap", "smoothed_legs", "scene_region", "DENSIFY_ROUNDS"]

log = logging.getLogger("missionplan")

#: How many times a disconnected roadmap gets more samples before giving up.
DENSIFY_ROUNDS = 3


class Clock:
    """Seconds per planning phase (``graph``, ``paths``, ``tsp``, more on demand)."""

    def __init__(self) -> None:
        self.t = {"graph": 0.0, "paths": 0.0, "tsp": 0.0}

    def add(self, phase: str, since: float) -> float:
        now = time.perf_counter()
        self.t[phase] = self.t.get(phase, 0.0) + now - since
        return now

    def merge(self, other: dict) -> None:
        for k, v in other.items():
            self.t[k] = self.t.get(k, 0.0) + v


def scene_region(scene) -> tuple[np.ndarray, np.ndarray]:
    """Box around every obstacle, point and the depot, padded; the global roadmap samples there."""
    parts = [scene.points, scene.depot[None], scene.start[None]]
    parts += [o.polytope.vertices for o in scene.obstacles]
    allp = np.vstack(parts)
    pad = max(region_padding(scene), 0.25 * scene.planner.global_edge_radius)
    lower = allp.min(axis=0) - pad
    upper = allp.max(axis=0) + pad
    if scene.ground is not None:
        lower[2] = max(lower[2], scene.ground + scene.vehicle.clearance)
    upper[2] = max(upper[2], lower[2] + pad)
    return lower, upper


def connected_roadmap(scene, label, terminals, names, lower, upper, n, radius, rng, clock, *, anchor=None,
                      fixed_samples=None, long_samples=None, long_radius=None,
                      knob="planner.intermediate_points", obstacles=None):
    """Sample, connect, and densify until every terminal is connected (bounded).

    Nodes are the terminals, ``n`` fresh samples in the box (more on each
    densification), ``fixed_samples`` and ``long_samples``; pairs among the
    terminals and ``long_samples`` may reach ``long_radius``. ``obstacles``
    (default all of the scene's) are the ones the roadmap can meet.
    """
    obstacles = scene.obstacle_set if obstacles is None else obstacles
    clearance = scene.vehicle.clearance
    t = time.perf_counter()
    fixed = np.zeros((0, 3)) if fixed_samples is None else fixed_samples
    longs = np.zeros((0, 3)) if long_samples is None else long_samples
    drawn = sample_free_points(rng, lower, upper, n, obstacles, clearance)
    for round_ in range(DENSIFY_ROUNDS + 1):
        samples = np.vstack([drawn, fixed, longs])
        _check_roadmap_memory(np.vstack([terminals, samples]), max(radius, long_radius or 0.0), knob, label)
        long_nodes = None
        if long_radius is not None:
            first_long = len(terminals) + len(drawn) + len(fixed)
            long_nodes = np.r_[np.arange(len(terminals)), first_long + np.arange(len(longs))]
        rm = build_roadmap(label, terminals, samples, radius, obstacles, clearance,
                           long_radius=long_radius, long_nodes=long_nodes)
        comp = rm.terminal_components()
        main = comp[anchor] if anchor is not None else np.bincount(comp).argmax()
        bad = np.flatnonzero(comp != main)
        if not len(bad):
            clock.add("graph", t)
            return rm
        if round_ < DENSIFY_ROUNDS:
            log.info("%s: %d terminals unconnected, densifying", label, len(bad))
            more = max(n, 200) * (2**round_)
            drawn = np.vstack([drawn, sample_free_points(rng, lower, upper, more, obstacles, clearance)])
    clock.add("graph", t)
    nodes = len(terminals) + len(samples)
    spacing = float(np.prod(np.maximum(np.asarray(upper) - np.asarray(lower), 1e-9)) / nodes) ** (1.0 / 3.0)
    detail = f"roadmap {label!r} after {DENSIFY_ROUNDS} densifications"
    if radius < spacing:  # edges shorter than the samples' spacing: more samples cannot help, longer edges can
        knob = _RADIUS_KNOB.get(knob, knob)
        detail += f"; edge radius {radius:g} m is below the samples' spacing of about {spacing:.3g} m"
    raise UnreachableError([names[i] for i in bad], knob, detail)


#: The edge-radius knob beside each sample-count knob (the advice when edges, not samples, are short).
_RADIUS_KNOB = {"planner.intermediate_points": "planner.edge_radius",
                "planner.global_intermediate_points": "planner.global_edge_radius"}


#: Roadmaps of more nodes get a memory estimate before their candidate edges are built.
CHECK_FROM = 20_000
#: Bytes per candidate edge while a roadmap is built (pairs, sort, kept edges, lengths, graph).
BYTES_PER_CANDIDATE = 96.0


def _check_roadmap_memory(nodes, radius, knob, label) -> None:
    if len(nodes) < CHECK_FROM:
        return

    need = BYTES_PER_CANDIDATE * candidate_estimate(nodes, radius) + 400.0 * EDGE_CHUNK
    check_memory(need, f"roadmap {label!r} ({len(nodes)} nodes, its candidate edges)", knob)


def smoothed_legs(scene, rm, clock, subset=None, closure=None, obstacles=None) -> Legs:
    """Shortest roadmap paths between all pairs of ``subset`` terminals, each smoothed.

    Indices in the returned :class:`Legs` are positions in ``subset``
    (default: all terminals).
    """
    t = time.perf_counter()
    closure = closure or shortest_path_closure(rm)
    sub = np.arange(rm.n_terminals) if subset is None else np.asarray(subset)
    n = len(sub)
    pairs = [(a, b) for a in range(n) for b in range(a + 1, n)]
    chains = [rm.nodes[chain(closure, int(sub[a]), int(sub[b]))] for a, b in pairs]
    obstacles = scene.obstacle_set if obstacles is None else obstacles
    smooth = smooth_chains(chains, obstacles, scene.vehicle.clearance)
    length = np.zeros((n, n))
    if pairs:
        i, j = np.array(pairs).T
        length[i, j] = length[j, i] = polyline_lengths(smooth)
    polylines = dict(zip(pairs, smooth))
    clock.add("paths", t)
    return Legs(length=length, polylines=polylines)
