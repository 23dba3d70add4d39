"""The ArduCopter item layout: CONDITION_YAW after each stop's NAV_WAYPOINT, a hold that covers the turn."""

from __future__ import annotations

import json

import pytest

from missionplan.errors import ExportError
from missionplan.export import mission_items, qgc_plan_dict, qgc_wpl_lines
from missionplan.export.ardupilot import (
    CONDITION_DISTANCE,
    CONDITION_YAW,
    DO_DIGICAM_CONTROL,
    SETTLE,
    YAW_RATE,
    ardupilot_items,
)
from missionplan.export.dialects import dialect_items
from missionplan.scene import Camera


def _blocks(items):
    """NAV_WAYPOINTs with the non-NAV items that follow each (what ArduCopter runs while it is active)."""
    out = []
    for it in items:
        if it.command in (16, 21, 22):
            out.append((it, []))
        elif out:
            out[-1][1].append(it)
    return out


def test_each_stop_is_followed_by_absolute_condition_yaw_then_mount_then_photo(build_mission):
    m = build_mission(gimbal=True, camera=Camera(trigger=True, protocol="gimbal_manager"))
    blocks = _blocks(ardupilot_items(m))
    waypoints = [b for b in blocks if b[0].command == 16]
    assert len(waypoints) == len(m)
    for (nav, after), stop, yaw, pitch in zip(waypoints, m.stop, m.yaw, m.gimbal_pitch):
        if not stop:
            assert after == [] and nav.params[0] == 0.0
            continue
        assert [a.command for a in after] == [CONDITION_YAW, 205, CONDITION_DISTANCE, DO_DIGICAM_CONTROL]
        cy = after[0]
        assert cy.params == (yaw, YAW_RATE, 0.0, 0.0) and cy.frame == 2
        assert after[1].params[0] == pitch and after[1].z == 2
        assert after[3].x == 1.0  # shoot


def test_hold_covers_the_turn_from_the_previous_heading(build_mission):
    m = build_mission()
    navs = [it for it in ardupilot_items(m) if it.command == 16]
    prev = [m.yaw[0], *m.yaw[:-1]]
    for nav, stop, hold, yaw, before in zip(navs, m.stop, m.hold, m.yaw, prev):
        if stop:
            turn = abs((yaw - before + 180) % 360 - 180)
            assert nav.params[0] >= hold + turn / YAW_RATE + SETTLE - 1e-9
            assert nav.params[0] <= hold + turn / YAW_RATE + SETTLE + 0.1


def test_px4_layout_is_unchanged_and_the_dialects_differ(mission):
    assert dialect_items(mission) == mission_items(mission)
    assert dialect_items(mission, "ardupilot") != mission_items(mission)
    with pytest.raises(ExportError, match="accepted: px4, ardupilot"):
        dialect_items(mission, "inav")


def test_files_carry_the_dialect(mission):
    d = qgc_plan_dict(mission, firmware="ardupilot")
    assert d["mission"]["firmwareType"] == 3
    assert CONDITION_YAW in [it["command"] for it in d["mission"]["items"]]
    json.dumps(d, allow_nan=False)
    lines = list(qgc_wpl_lines(mission, "ardupilot"))
    assert sum(ln.split("\t")[3] == str(CONDITION_YAW) for ln in lines[1:]) == int(mission.stop.sum())


def test_scene_autopilot_and_cli_flag(tmp_path):
    import re

    from typer.testing import CliRunner

    from missionplan.cli import app

    runner = CliRunner()
    text = open("tests/data/scenes/tiny.yaml").read()
    vehicle = re.search(r"^vehicle:\n", text, flags=re.M)
    scene = tmp_path / "ap.yaml"
    scene.write_text(text.replace("vehicle:\n", "vehicle:\n  autopilot: ardupilot\n", 1) if vehicle
                     else text + "vehicle:\n  autopilot: ardupilot\n")
    out = tmp_path / "ap.plan"
    assert runner.invoke(app, ["build", str(scene), "-o", str(out)]).exit_code == 0
    assert json.loads(out.read_text())["mission"]["firmwareType"] == 3
    r = runner.invoke(app, ["build", str(scene), "-o", str(out), "--autopilot", "px4"])
    assert r.exit_code == 0 and json.loads(out.read_text())["mission"]["firmwareType"] == 12
    bad = tmp_path / "bad.yaml"
    bad.write_text(scene.read_text().replace("autopilot: ardupilot", "autopilot: betaflight"))
    r = runner.invoke(app, ["build", str(bad), "-o", str(tmp_path / "b.plan")])
    assert r.exit_code == 2 and "vehicle.autopilot" in r.stderr and "px4, ardupilot" in r.stderr
    r = runner.invoke(app, ["build", str(scene), "-o", str(tmp_path / "c.plan"), "--autopilot", "inav"])
    assert r.exit_code == 2 and "px4, ardupilot" in r.stderr
    assert not (tmp_path / "b.plan").exists() and not (tmp_path / "c.plan").exists()


def test_sorties_count_the_ardupilot_items(tmp_path):
    """vehicle.max_items holds for the dialect written: each sortie's file within it, its item count as reported."""
    from typer.testing import CliRunner

    from missionplan.cli import app

    text = open("tests/data/scenes/tiny.yaml").read()
    scene = tmp_path / "few.yaml"
    scene.write_text(text.replace("vehicle:\n", "vehicle:\n  max_items: 10\n", 1))
    out = tmp_path / "f.plan"
    r = CliRunner().invoke(app, ["build", str(scene), "-o", str(out), "--autopilot", "ardupilot", "--json"])
    assert r.exit_code == 0, r.stderr
    rows = json.loads(r.stdout)["sorties"]
    assert len(rows) >= 2
    for row in rows:
        items = json.loads(open(row["file"]).read())["mission"]["items"]
        assert len(items) == row["items"] <= 10
        assert CONDITION_YAW in [it["command"] for it in items]


def test_a_battery_the_px4_dialect_fits_splits_the_ardupilot_dialect_into_sorties(tmp_path):
    """The estimate counts the ArduPilot dialect's longer holds: the tiny scene fits 40 s as PX4, not as ArduPilot."""
    from typer.testing import CliRunner

    from missionplan.cli import app

    text = open("tests/data/scenes/tiny.yaml").read()
    scene = tmp_path / "battery.yaml"
    scene.write_text(text.replace("vehicle:\n", "vehicle:\n  max_flight_time: 40\n", 1))
    runs = {}
    for dialect in ("px4", "ardupilot"):
        out = tmp_path / f"{dialect}.plan"
        r = CliRunner().invoke(app, ["build", str(scene), "-o", str(out), "--autopilot", dialect, "--json"])
        assert r.exit_code == 0, r.stderr
        runs[dialect] = json.loads(r.stdout)
    assert runs["px4"].get("sorties") is None and runs["px4"]["flight_time_estimate"] <= 40
    assert runs["ardupilot"]["flight_time_estimate"] > 40
    rows = runs["ardupilot"]["sorties"]
    assert len(rows) >= 2
    for row in rows:
        assert row["time"] <= 40
        chk = CliRunner().invoke(app, ["check", row["file"], "--scene", str(scene), "--json"])
        assert chk.exit_code == 0, chk.stdout
        assert json.loads(chk.stdout)["flight_time"] <= 40


def test_estimate_of_the_ardupilot_dialect_within_3_percent_of_fly_sitl(tmp_path):
    """``fly --sitl`` flies an ArduPilot file's p1 holds (it ignores CONDITION_YAW and waits for p4 as PX4 does).

    The tiny scene's ArduPilot estimate matches that flight within 3 %, and the PX4 dialect's estimate of
    the same tour (holds not lengthened) is more than 3 % short of it. Built ``--no-refine``: the holds are
    what is tested, and the refined tour's legs, re-planned locally to hug the block at clearance, turn
    at transit corners 0.5 m apart that slow the flight in a way the paper model's leg time does not see
    (estimate 45.2 s against 46.91 s flown there, 3.6 % short: the estimate's own limit, noted in issue 12's note).
    """
    from typer.testing import CliRunner

    from missionplan.cli import app

    est = {}
    for dialect in ("px4", "ardupilot"):
        out = tmp_path / f"{dialect}.plan"
        r = CliRunner().invoke(app, ["build", "tests/data/scenes/tiny.yaml", "-o", str(out), "--autopilot", dialect,
                                     "--no-refine", "--json"])
        assert r.exit_code == 0, r.stderr
        est[dialect] = json.loads(r.stdout)["flight_time_estimate"]
    r = CliRunner().invoke(app, ["fly", str(tmp_path / "ardupilot.plan"), "--scene", "tests/data/scenes/tiny.yaml",
                                 "--sitl", "--json"])
    assert r.exit_code == 0, r.stderr
    flown = json.loads(r.stdout)["flight_time"]
    assert abs(est["ardupilot"] - flown) <= 0.03 * flown, (est, flown)
    assert flown - est["px4"] > 0.03 * flown, (est, flown)
