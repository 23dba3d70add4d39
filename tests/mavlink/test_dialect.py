"""Which autopilot a file is for and which one answers: refusing the other, unless --force."""

from __future__ import annotations

import json

import pytest

from missionplan.errors import LinkError
from missionplan.mavlink.dialect import check_dialect, plan_autopilot
from tests.mavlink.common import HOME, VehicleProcess, cli, small_mission

pytestmark = pytest.mark.timeout(120)


def test_plan_autopilot_reads_firmware_type(tmp_path):
    from missionplan.export import write_qgc_plan

    write_qgc_plan(small_mission(), tmp_path / "p.plan")
    write_qgc_plan(small_mission(), tmp_path / "a.plan", firmware="ardupilot")
    (tmp_path / "x.plan").write_text("{not json")
    assert plan_autopilot(tmp_path / "p.plan") == "px4"
    assert plan_autopilot(tmp_path / "a.plan") == "ardupilot"
    assert plan_autopilot(tmp_path / "x.plan") is None and plan_autopilot(tmp_path / "w.waypoints") is None


def test_check_dialect_refuses_a_mismatch_unless_forced():
    assert check_dialect("px4", "px4") is None and check_dialect(None, "ardupilot") is None
    with pytest.raises(LinkError, match="written for ArduPilot but the vehicle's heartbeat says PX4"):
        check_dialect("ardupilot", "px4")
    assert "--force" in check_dialect("px4", "ardupilot", force=True)


def test_upload_of_an_ardupilot_plan_to_the_px4_vehicle_exits_1(tmp_path):
    from missionplan.export import write_qgc_plan

    plan = tmp_path / "a.plan"
    write_qgc_plan(small_mission(), plan, firmware="ardupilot")
    vehicle = VehicleProcess("--home", ",".join(map(str, HOME)), "--out", "udpin://127.0.0.1:0",
                             exit_after_landing=False)
    try:
        (url,) = vehicle.listening()
        refused = cli("upload", plan, "--connect", url, timeout=60)
        forced = cli("upload", plan, "--connect", url, "--force", "--json", timeout=60)
    finally:
        vehicle.stop()
    assert refused.returncode == 1 and "Traceback" not in refused.stderr
    assert refused.stderr.strip().splitlines()[-1].startswith("error: the mission is written for ArduPilot")
    assert forced.returncode == 0, forced.stderr
    assert json.loads(forced.stdout.strip().splitlines()[-1])["verified"] is True
    assert "--force: uploaded anyway" in forced.stderr


def test_sitl_unknown_autopilot_exit_2():
    run = cli("sitl", "--home", ",".join(map(str, HOME)), "--autopilot", "inav", timeout=30)
    assert run.returncode == 2 and "px4, ardupilot" in run.stderr and "Traceback" not in run.stderr
