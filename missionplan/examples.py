"""The example scenes shipped in ``missions/``, generated deterministically.

:func:`bridge` is the paper's Section 4 scenario (six identical bridge
pylons, 30 random inspection points in confined regions near each pylon's
surface); :func:`gas_station` is its Fig. 1 (a canopy on four columns, fuel
pumps under it, a shop with a gable roof), and uses all three obstacle
forms. Both return a plain scene mapping that :func:`~missionplan.scene.parse_scene`
accepts; ``python -m missionplan.examples [--out DIR]`` writes them as
``bridge.yaml`` and ``gas_station.yaml`` (default folder: ``missions``), and
the mesh scenes of :mod:`missionplan.mesh_examples` with their model files
(``arch_bridge.yaml`` + ``.stl``, ``truss_tower.yaml`` + ``.obj``).

Coordinates are local ENU metres (x east, y north, z up).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml

from .atomic import write_atomic
from .mesh_examples import arch_bridge, truss_tower

__all__ = ["bridge", "pylon_grid", "gas_station", "dump", "PYLON_SIZE", "PYLON_SPACING", "PYLON_X0", "main"]

#: Pylon footprint and height (x, y, z extent), metres.
PYLON_SIZE = (2.0, 4.0, 12.0)
#: Distance between the west faces of consecutive pylons along x, metres.
PYLON_SPACING = 11.0
#: West face of the first pylon, metres; the pylons stand at y in [0, 4].
PYLON_X0 = 15.0

_BRIDGE_POINT_OFFSET = (0.9, 1.8)  # distance to the pylon surface: clearance + 0.3 .. 1.8 m
_BRIDGE_POINT_Z = (1.0, 11.0)


def bridge(n_pylons: int = 6, points_per_pylon: int = 30, seed: int = 0) -> dict:
    """The bridge of the paper's Section 4, as a scene mapping.

    ``n_pylons`` identical box pylons (2 m x 4 m footprint, 12 m tall) stand
    in one row along x, west faces at ``15 + 11 i`` m, y from 0 to 4 m.
    Around each, ``points_per_pylon`` inspection points are drawn (seeded)
    in the confined region 0.9 to 1.8 m from one of its four side faces
    (the sides taken in turn, shuffled), within the face's horizontal extent
    and at z from 1 to 11 m, so each point's distance to its pylon is
    exactly its drawn offset. The start [10, -1, 0] is 5 m from the first
    pylon.

    Parameters
    ----------
    n_pylons : int
        Pylons in the row (the benchmarks use 2 to 48).
    points_per_pylon : int
        Inspection points around each pylon.
    seed : int
        Seed of the inspection point draw (not the planner's seed, which is 0).

    Examples
    --------
    >>> from missionplan.scene import parse_scene
    >>> s = parse_scene(bridge(n_pylons=2, points_per_pylon=5))
    >>> len(s.obstacles), s.points.shape
    (2, (10, 3))
    """
    if n_pylons < 1 or points_per_pylon < 1:
        raise ValueError("n_pylons and points_per_pylon must be positive")
    corners = [(PYLON_X0 + PYLON_SPACING * i, 0.0) for i in range(n_pylons)]
    obstacles, points = _pylons(corners, points_per_pylon, seed)
    return {
        "missionplan": 1,
        "name": f"bridge-{n_pylons}-pylons",
        "origin": {"lat": 45.4785, "lon": 9.2272, "alt": 122.0},
        "start": [10.0, -1.0, 0.0],
        "ground": 0.0,
        "vehicle": {"max_speed": 1.1, "clearance": 0.6, "acceptance_radius": 0.3, "hold_time": 0.0},
        "obstacles": obstacles,
        "inspection_points": points,
        "planner": {
            "intermediate_points": 1000,
            "edge_radius": 3.0,
            "global_intermediate_points": 1000,
            "global_edge_radius": 12.0,
            "seed": 0,
        },
    }


def _pylons(corners, points_per_pylon: int, seed: int) -> tuple[list, list]:
    """Box pylons with their south-west corners at ``corners`` (x, y) and points drawn around each."""
    rng = np.random.default_rng(seed)
    sx, sy, sz = PYLON_SIZE
    obstacles, points = [], []
    for i, (x0, y0) in enumerate(corners):
        lo = np.array([x0, y0, 0.0])
        hi = lo + np.array([sx, sy, sz])
        obstacles.append({"name": f"pylon-{i + 1}", "box": {"min": _floats(lo), "max": _floats(hi)}})
        sides = rng.permutation(np.arange(points_per_pylon) % 4)
        offset = rng.uniform(*_BRIDGE_POINT_OFFSET, points_per_pylon)
        along = rng.uniform(0.0, 1.0, points_per_pylon)
        z = rng.uniform(*_BRIDGE_POINT_Z, points_per_pylon)
        for side, d, t, h in zip(sides, offset, along, z):
            if side == 0:  # west face, x = lo
                p = (lo[0] - d, lo[1] + t * sy, h)
            elif side == 1:  # east face
                p = (hi[0] + d, lo[1] + t * sy, h)
            elif side == 2:  # south face, y = lo
                p = (lo[0] + t * sx, lo[1] - d, h)
            else:  # north face
                p = (lo[0] + t * sx, hi[1] + d, h)
            points.append(_floats(p))
    return obstacles, points


def pylon_grid(columns: int, rows: int, points_per_pylon: int = 30, spacing: float = 14.0, seed: int = 0) -> dict:
    """A field of ``columns x rows`` bridge pylons, ``spacing`` m apart both ways (the scaling benchmark).

    The pylons and their points are those of :func:`bridge`; the planner
    draws 1000 samples per zone and ``global_intermediate_points`` grows
    with the field (about 33 per pylon: 16000 for 24 x 20 pylons).

    Examples
    --------
    >>> from missionplan.scene import parse_scene
    >>> s = parse_scene(pylon_grid(3, 2, points_per_pylon=4))
    >>> len(s.obstacles), s.points.shape
    (6, (24, 3))
    """
    if columns < 1 or rows < 1 or points_per_pylon < 1:
        raise ValueError("columns, rows and points_per_pylon must be positive")
    corners = [(PYLON_X0 + spacing * i, spacing * j) for j in range(rows) for i in range(columns)]
    obstacles, points = _pylons(corners, points_per_pylon, seed)
    scene = bridge(1, 1)
    scene.update(name=f"pylon-grid-{columns}x{rows}", obstacles=obstacles, inspection_points=points)
    scene["planner"] = dict(scene["planner"], global_intermediate_points=int(round(16000 * columns * rows / 480)))
    return scene


def gas_station() -> dict:
    """The gas station of the paper's Fig. 1, as a scene mapping.

    A forecourt canopy (a 12 m x 8 m slab, 0.4 m thick, underside at 5 m;
    given by its vertices) on four 0.4 m columns, three fuel pumps (boxes,
    1.8 m tall) under it, and a shop (a box, 4.5 m tall) east of it with a
    gable roof (given as halfspaces, ridge at 6.5 m). Twenty inspection
    points: the canopy's underside and edges, the pumps, the columns, the
    shop's walls and roof; some carry a name and a yaw. The forecourt
    obstacles share the zone label ``forecourt``, the shop and its roof
    ``shop``. The start is in the open, south-west of the canopy.
    """
    obstacles = _gas_station_obstacles()
    points = _gas_station_points()
    return {
        "missionplan": 1,
        "name": "gas-station",
        "origin": {"lat": 45.4642, "lon": 9.1900, "alt": 120.0},
        "start": [-6.0, -5.0, 0.0],
        "ground": 0.0,
        "vehicle": {"max_speed": 1.1, "clearance": 0.6, "acceptance_radius": 0.3, "hold_time": 1.0},
        "obstacles": obstacles,
        "inspection_points": points,
        "planner": {
            "intermediate_points": 600,
            "edge_radius": 3.0,
            "global_intermediate_points": 800,
            "global_edge_radius": 12.0,
            "seed": 0,
        },
    }


def _gas_station_obstacles() -> list[dict]:
    """Canopy, columns and pumps (zone ``forecourt``), the shop and its gable roof (zone ``shop``)."""
    canopy = [[x, y, z] for z in (5.0, 5.4) for x, y in ((0.0, 0.0), (12.0, 0.0), (12.0, 8.0), (0.0, 8.0))]
    columns = [(0.6, 0.6), (11.0, 0.6), (0.6, 7.0), (11.0, 7.0)]
    obstacles: list[dict] = [{"name": "canopy", "zone": "forecourt", "vertices": canopy}]
    for k, (x, y) in enumerate(columns, start=1):
        obstacles.append(
            {"name": f"column-{k}", "zone": "forecourt", "box": {"min": [x, y, 0.0], "max": [x + 0.4, y + 0.4, 5.0]}}
        )
    for k, x in enumerate((3.0, 6.0, 9.0), start=1):
        obstacles.append(
            {"name": f"pump-{k}", "zone": "forecourt", "box": {"min": [x - 0.4, 3.2, 0.0], "max": [x + 0.4, 4.8, 1.8]}}
        )
    obstacles.append({"name": "shop", "zone": "shop", "box": {"min": [18.0, -2.0, 0.0], "max": [30.0, 8.0, 4.5]}})
    # Gable roof over the shop: x in [18, 30], z >= 4.5, both slopes rise 0.4 m per metre to y = 3.
    obstacles.append(
        {
            "name": "shop-roof",
            "zone": "shop",
            "halfspaces": {
                "A": [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, -0.4, 1.0], [0.0, 0.4, 1.0]],
                "b": [30.0, -18.0, -4.5, 5.3, 7.7],
            },
        }
    )
    return obstacles


def _gas_station_points() -> list:
    """The twenty inspection points of the gas station, some named and with a yaw."""
    points: list = [
        # Under the canopy: its underside, between the pumps.
        [1.8, 2.0, 3.6],
        [4.5, 2.0, 4.2],
        [7.5, 2.0, 4.2],
        [10.2, 2.0, 3.6],
        [4.5, 6.0, 4.2],
        [7.5, 6.0, 3.6],
        {"position": [4.5, 4.0, 2.4], "yaw": 270.0, "name": "pump-1-display"},
        {"position": [7.5, 4.0, 2.4], "yaw": 90.0, "name": "pump-3-display"},
        [6.0, 1.8, 2.2],
        # Canopy edges and top.
        [-1.2, 4.0, 5.2],
        [13.2, 4.0, 5.2],
        [6.0, -1.2, 5.2],
        {"position": [6.0, 4.0, 6.4], "name": "canopy-top"},
        # Columns.
        [0.8, -0.6, 1.5],
        [11.2, 8.6, 1.5],
        # Shop walls and roof.
        {"position": [16.8, 3.0, 2.0], "yaw": 90.0, "name": "shop-door"},
        [24.0, -3.2, 3.0],
        [31.2, 3.0, 2.5],
        [24.0, 9.2, 3.5],
        {"position": [24.0, 3.0, 7.4], "name": "roof-ridge"},
    ]
    return points


def _floats(values) -> list[float]:
    """Plain Python floats, rounded to the millimetre (readable YAML, stable bytes)."""
    return [round(float(v), 3) + 0.0 for v in values]


class _Dumper(yaml.SafeDumper):
    """Block mappings, flow lists of scalars ([x, y, z] on one line)."""


def _represent_list(dumper, data):
    flow = all(not isinstance(v, (list, tuple, dict)) for v in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_Dumper.add_representer(list, _represent_list)


def dump(scene: dict, header: str = "") -> str:
    """A scene mapping as YAML text, ``header`` lines first as comments."""
    body = yaml.dump(scene, Dumper=_Dumper, sort_keys=False, width=110, allow_unicode=False)
    lines = "".join(f"# {line}\n".replace("# \n", "#\n") for line in header.splitlines())
    return lines + body


_GENERATED = (
    "Generated by `python -m missionplan.examples`, from {call}.\n"
    "Do not edit by hand: change missionplan/examples.py and regenerate."
)


def main(argv: list[str] | None = None) -> int:
    """Write ``bridge.yaml``, ``gas_station.yaml`` and the mesh scenes (with their models) into ``--out``."""

    parser = argparse.ArgumentParser(prog="python -m missionplan.examples", description=main.__doc__)
    parser.add_argument("--out", default="missions", help="folder to write into (default: missions)")
    args = parser.parse_args(argv)
    out = Path(args.out)
    files = {
        "bridge.yaml": (bridge(), "missionplan.examples.bridge(n_pylons=6, points_per_pylon=30, seed=0)"),
        "gas_station.yaml": (gas_station(), "missionplan.examples.gas_station()"),
    }
    for filename, (scene, call) in files.items():
        write_atomic(out / filename, dump(scene, _GENERATED.format(call=call)))
    for make in (arch_bridge, truss_tower):  # mesh scenes: the model file beside the scene
        scene, model = make()
        write_atomic(out / scene["obstacles"][0]["mesh"]["file"], model)
        call = f"missionplan.mesh_examples.{make.__name__}()"
        write_atomic(out / f"{make.__name__}.yaml", dump(scene, _GENERATED.format(call=call)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
