"""`missionplan fly --sitl --mavlink SCENE.yaml` / `fly --connect URL SCENE.yaml`: the scene is planned first."""

from __future__ import annotations

import json

import pytest

from tests.mavlink.common import HOME, VehicleProcess, cli, quiet_port

pytestmark = pytest.mark.timeout(150)

TINY = "tests/data/scenes/tiny.yaml"


def _report(run) -> dict:
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout.strip().splitlines()[-1])


def test_fly_sitl_mavlink_plans_a_scene():
    """Tiny scene: planned, uploaded, verified and flown to landing by the built-in vehicle."""
    rep = _report(cli("fly", "--sitl", "--mavlink", TINY, "--speedup", 20, "--json", "--timeout", 5,
                      timeout=120))
    assert rep["upload"]["verified"] is True
    assert rep["upload"]["yaw_mode"] == 0 and rep["upload"]["yaw_mode_set"] is False
    assert rep["outcome"] == "landed" and rep["in_order"] and rep["reached"] == list(range(rep["total"]))
    # take-off, speed, 4 inspection points with their camera items, return, landing: more than the points alone
    assert rep["total"] > 4
    assert rep["landing_offset_m"] < 0.2


def test_fly_connect_plans_a_scene_and_passes_set_yaw_mode():
    """fly --connect URL SCENE.yaml --set-yaw-mode against a vehicle started with MIS_YAWMODE = 1."""
    vehicle = VehicleProcess("--home", ",".join(map(str, HOME)), "--speedup", 20, "--yaw-mode", 1,
                             "--out", "udpin://127.0.0.1:0")
    try:
        (url,) = vehicle.listening()
        rep = _report(cli("fly", TINY, "--connect", url, "--json", "--timeout", 5,
                          "--set-yaw-mode", timeout=120))
        flown = vehicle.result(timeout=30)
    finally:
        vehicle.stop()
    assert rep["outcome"] == "landed" and rep["in_order"] and rep["reached"] == list(range(rep["total"]))
    assert rep["upload"]["yaw_mode_set"] is True and rep["upload"]["yaw_mode"] == 0
    assert flown["outcome"] == "landed"


def test_fly_scene_with_scene_option_is_refused():
    """A scene as MISSION plus --scene: one line naming --scene, exit 2, no traceback."""
    run = cli("fly", "--sitl", "--mavlink", TINY, "--scene", TINY, timeout=60)
    assert run.returncode == 2
    assert run.stderr.strip().splitlines()[-1].startswith("error: --scene ")
    assert "Traceback" not in run.stderr


def test_fly_connect_timeout_reaches_the_link():
    """Nobody at the URL: exit 1, one line naming the URL and the --timeout given (after planning the scene)."""
    sock, port = quiet_port()
    with sock:
        run = cli("fly", TINY, "--connect", f"udpout://127.0.0.1:{port}", "--timeout", 1.5, timeout=60)
    assert run.returncode == 1
    last = run.stderr.strip().splitlines()[-1]
    assert last.startswith(f"error: --connect udpout://127.0.0.1:{port}") and "within 1.5 s" in last
    assert "Traceback" not in run.stderr
