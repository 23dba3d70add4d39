"""`missionplan sitl` and `missionplan fly --connect` / `upload --connect` as separate processes, as a user runs them."""

from __future__ import annotations

import json

import pytest

from tests.mavlink.common import HOME, LossyProxy, VehicleProcess, cli, quiet_port, write_small_plan

pytestmark = pytest.mark.timeout(150)

HOME_ARG = ",".join(map(str, HOME))


def test_fly_connect_two_processes(tmp_path):
    """sitl + fly --connect: identical round trip, every item reached in order, landed at start."""
    plan = write_small_plan(tmp_path)
    vehicle = VehicleProcess("--home", HOME_ARG, "--speedup", 20, "--out", "udpin://127.0.0.1:0")
    try:
        (url,) = vehicle.listening()
        run = cli("fly", plan, "--connect", url, "--json", timeout=120)
        assert run.returncode == 0, run.stderr
        rep = json.loads(run.stdout.strip().splitlines()[-1])
        flown = vehicle.result(timeout=30)
    finally:
        vehicle.stop()
    assert rep["upload"]["verified"] is True
    assert rep["outcome"] == "landed" and rep["in_order"] and rep["reached"] == list(range(rep["total"]))
    assert rep["landing_offset_m"] < 0.2
    assert flown["outcome"] == "landed"
    assert [s for s, _ in flown["reached"]] == list(range(rep["total"]))
    assert max(abs(v) for v in flown["position"][:2]) < 0.2


def test_upload_over_lossy_link(tmp_path):
    """10 % of datagrams dropped and 5 % duplicated both ways (seeded): the upload still verifies identical."""
    plan = write_small_plan(tmp_path)
    proxy = LossyProxy(drop=0.10, dup=0.05, seed=7)
    vehicle = VehicleProcess("--home", HOME_ARG, "--out", f"udpout://127.0.0.1:{proxy.vehicle_port}",
                             exit_after_landing=False)
    try:
        run = cli("upload", plan, "--connect", f"udpout://127.0.0.1:{proxy.client_port}", "--json", "--timeout", 10,
                  timeout=120)
    finally:
        vehicle.stop()
        proxy.close()
    assert proxy.dropped > 0 and proxy.duplicated > 0
    assert run.returncode == 0, run.stderr
    rep = json.loads(run.stdout.strip().splitlines()[-1])
    assert rep["verified"] is True and rep["items"] == 7


def test_upload_nobody_there_is_one_line_error(tmp_path):
    """No vehicle (a socket the test holds that never answers): exit 1 with one line naming the URL, within the --timeout."""
    plan = write_small_plan(tmp_path)
    sock, port = quiet_port()
    with sock:
        run = cli("upload", plan, "--connect", f"udpout://127.0.0.1:{port}", "--timeout", 1.5, timeout=60)
    assert run.returncode == 1
    lines = run.stderr.strip().splitlines()
    assert lines[-1].startswith(f"error: --connect udpout://127.0.0.1:{port}") and "no MAVLink autopilot heard" in lines[-1]
    assert "Traceback" not in run.stderr


def test_sitl_bad_home_exit_2():
    """A malformed --home names the option, exit 2."""
    run = cli("sitl", "--home", "45.0,abc", timeout=30)
    assert run.returncode == 2
    assert "--home" in run.stderr and "Traceback" not in run.stderr
