"""D1: tighten never cuts a corner, and ``build`` certifies every leg before writing.

The clearance of the written legs is measured with python-fcl
(:mod:`missionplan.verify`), not with the planner's polytope code.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from missionplan.cli import app
from missionplan.errors import SafetyError
from missionplan.geometry.polytope import box
from missionplan.geometry.obstacles import ObstacleSet
from missionplan.planning.paths import tighten
from missionplan.verify.certify import certify_polyline
from missionplan.verify.legs import fcl_leg_distances

HOSTILE = Path(__file__).resolve().parent / "data" / "hostile"

runner = CliRunner()
BOX = box([0, 0, 0], [4, 4, 3])


@pytest.mark.parametrize("repeat", [0.0, 1e-7, 5e-7])
def test_tighten_keeps_a_repeated_corner(repeat):
    """A clear detour around a box corner whose corner vertex is repeated (or nearly)."""
    A, V, B = np.array([4.9, 2.0, 1.5]), np.array([5.0, 5.0, 1.5]), np.array([2.0, 4.9, 1.5])
    line = np.array([A, V, V + repeat, B])
    out, kept = tighten([line], ObstacleSet.of([BOX]), 0.6, fixed=[np.array([True, False, False, True])],
                        return_kept=True)
    d = fcl_leg_distances(out[0], [BOX])
    assert d.min() >= 0.6 - 1e-6, (out[0].tolist(), d.ravel().tolist())
    assert len(out[0]) == 3 and kept[0].tolist() in ([0, 1, 3], [0, 2, 3])


def test_tighten_still_drops_straight_vertices():
    line = np.array([[10.0, 0, 0], [10.0, 1, 0], [10.0, 2, 0], [10.0, 3, 0]])
    out = tighten([line], ObstacleSet.of([BOX]), 0.6)
    assert out[0].tolist() == [[10.0, 0, 0], [10.0, 3, 0]]


@pytest.mark.parametrize("scene", ["D1_tighten_drops_duplicate_vertex_scene.yaml", "D1_original_s0184.yaml"])
def test_d1_scene_builds_a_mission_check_passes(tmp_path, scene):
    out = tmp_path / "d1.plan"
    r = runner.invoke(app, ["build", str(HOSTILE / scene), "-o", str(out)])
    assert r.exit_code == 0, r.output
    r = runner.invoke(app, ["check", str(out), "--scene", str(HOSTILE / scene)])
    assert r.exit_code == 0, r.output


def test_certify_names_the_leg():
    from missionplan.scene import parse_scene

    sc = parse_scene({"missionplan": 1, "start": [10, 10, 0], "vehicle": {"clearance": 0.5},
                      "obstacles": [{"box": {"min": [0, 0, 0], "max": [4, 4, 3]}, "name": "block"}],
                      "inspection_points": [[5, 2, 1]]})
    poly = np.array([[10, 10, 0], [10, 10, 1], [5, 2, 1], [-1, 2, 1], [10, 10, 0]], float)
    labels = ["start", "take-off", "waypoint 1", "waypoint 2", "landing"]
    with pytest.raises(SafetyError, match=r"leg 3 of 4 \(waypoint 1 .* -> waypoint 2 .*\) enters obstacle 'block'"):
        certify_polyline(poly, labels, sc)
    assert certify_polyline(poly[[0, 1, 2, 4]], labels[:3] + labels[4:], sc) >= 0.5


def test_build_refuses_to_write_an_uncertified_mission(tmp_path, monkeypatch):
    """A planner that cuts a corner (simulated by dropping the detour) gets exit 1 and no file."""
    import missionplan.planning.planner as planner

    real = planner._tighten_tour

    def cut(scene, path, labels):
        path, labels = real(scene, path, labels)
        keep = (labels >= 0) | (np.arange(len(labels)) == 0) | (np.arange(len(labels)) == len(labels) - 1)
        return path[keep], labels[keep]

    monkeypatch.setattr(planner, "_tighten_tour", cut)
    out = tmp_path / "cut.plan"
    r = runner.invoke(app, ["build", str(HOSTILE / "D1_tighten_drops_duplicate_vertex_scene.yaml"), "-o", str(out)])
    assert r.exit_code == 1, r.output
    line = r.stderr.strip().splitlines()
    assert len(line) == 1 and line[0].startswith("error: mission: leg ") and "nothing written" in line[0], r.stderr
    assert not out.exists()
