"""The shipped bridge (6 pylons, 180 points) end to end through ``missionplan build``.

One test per method. The written .plan is read back (lat/lon quantised to
about 1 cm), its stops must be the scene's points; the same plan computed
in process (deterministic) gives the exact mission whose legs are checked
by python-fcl at 1e-6 m.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from pathlib import Path as _Path

_ROOT = _Path(__file__).resolve().parents[1]
MISSIONS = _ROOT / "missions"
from missionplan.cli import app
from missionplan.export.read import load_flight_plan
from missionplan.mission import from_plan
from missionplan.planning.planner import plan
from missionplan.verify.legs import assert_mission_clear, assert_visits_once, fcl_leg_distances

runner = CliRunner()
BRIDGE = MISSIONS / "bridge.yaml"
#: Measured 1.0097 (hierarchical) and 1.0094 (flat); the paper reports 1.032.
MAX_RATIO = 1.03


def _run(method, bridge_scene, tmp_path, rebuild):
    flag = ["--flat"] if method == "flat" else []
    out = tmp_path / "bridge.plan"
    r = runner.invoke(app, ["build", str(BRIDGE), "-o", str(out), "--json", *flag])
    assert r.exit_code == 0, r.output + r.stderr
    rep = json.loads(r.stdout)
    ratio = rep["tour_length"] / rep["lower_bound"]
    print(f"{method}: length/lower_bound = {ratio:.4f}")
    assert ratio <= MAX_RATIO, f"{method}: length/lower_bound = {ratio:.4f} > {MAX_RATIO}"
    assert ratio >= 1.0, f"{method}: ratio {ratio:.4f} below the proven bound"
    fp = load_flight_plan(out, bridge_scene.origin)
    # every point visited: the read-back positions hit each point within quantisation
    pos = np.asarray(fp.positions)
    d = np.linalg.norm(bridge_scene.points[:, None] - pos[None], axis=2)
    assert np.all(d.min(axis=1) < 0.02), "some point is not a waypoint of the written mission"
    # the file's legs (quantised) keep the clearance up to 2 cm
    flown = np.vstack([fp.start, fp.takeoff, pos, fp.land] if fp.takeoff is not None else [fp.start, pos, fp.land])
    legs = fcl_leg_distances(flown, [o.polytope for o in bridge_scene.obstacles]).min(axis=1)
    assert legs.min() >= bridge_scene.vehicle.clearance - 0.02, f"file leg {int(legs.argmin())} at {legs.min():.4f} m"
    # the exact mission behind it
    p = plan(bridge_scene, method=method)
    mission = from_plan(p)
    assert p.length == pytest.approx(rep["tour_length"], abs=1e-3), "in-process plan differs from the CLI's"
    assert len(mission.positions) == len(pos)
    np.testing.assert_allclose(mission.positions, pos, atol=0.02)
    assert_visits_once(mission, bridge_scene)
    assert_mission_clear(mission, bridge_scene, tol=1e-6)
    if rebuild:
        again = tmp_path / "again.plan"
        r2 = runner.invoke(app, ["build", str(BRIDGE), "-o", str(again), *flag])
        assert r2.exit_code == 0, r2.output + r2.stderr
        assert again.read_bytes() == out.read_bytes(), "rebuild is not byte-identical"
    return ratio


def test_bridge_hierarchical_end_to_end(bridge_scene, tmp_path):
    _run("hierarchical", bridge_scene, tmp_path, rebuild=True)


def test_bridge_flat_end_to_end(bridge_scene, tmp_path):
    _run("flat", bridge_scene, tmp_path, rebuild=False)
