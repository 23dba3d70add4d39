"""Hostile mission files (issue 15, D3, D4, D9-D12, D16): every reader checks ranges and the scene."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from test_hostile_cli import _cli, one_line_error

HOSTILE = Path(__file__).resolve().parent / "data" / "hostile"
BASE = HOSTILE / "base.yaml"


@pytest.mark.parametrize("name, needle", [
    ("D3_bigint_param.plan", "a number too large"),
    ("D8_lat1000.plan", "latitude 1000"),
    ("D10_nan_home.plan", "plannedHomePosition: must be finite"),
    ("D11_nan_altitude.plan", "altitude nan"),
    ("D11_inf_altitude.plan", "altitude inf"),
])
@pytest.mark.parametrize("command", [("check",), ("fly", "--sitl"), ("show",)])
def test_bad_values_are_refused_by_every_reader(tmp_path, name, needle, command):
    if command == ("show",):
        args = ("show", BASE, "--mission", HOSTILE / name, "-o", tmp_path / "v.png")
    else:
        args = (*command, HOSTILE / name, "--scene", BASE)
    line = one_line_error(_cli(*args))
    assert needle in line and name in line, line


def test_a_plan_nested_100000_levels_deep(tmp_path):
    p = tmp_path / "deep.plan"
    p.write_text('{"fileType": "Plan", "x": ' + "[" * 100_000 + "]" * 100_000 + "}")
    one_line_error(_cli("check", p, "--scene", BASE))
    one_line_error(_cli("fly", p, "--sitl", "--scene", BASE))


def test_another_scenes_mission_fails_the_landing_check():
    """D10: the landing is compared with the scene's start, not the file's own home."""
    r = _cli("check", HOSTILE / "D9_other_scene.plan", "--scene", BASE, "--json")
    assert r.returncode == 1, r.stdout + r.stderr
    rows = {c["name"]: c for c in json.loads(r.stdout)["checks"]}
    assert not rows["landing"]["passed"] and "home is 20.00 m from the scene's start" in rows["landing"]["detail"]


def _plan_with(items_of):
    d = json.loads((HOSTILE / "base_good.plan").read_text())
    d["mission"]["items"] = items_of(d["mission"]["items"])
    return d


def test_a_mission_without_landing_does_not_finish(tmp_path):
    p = tmp_path / "noland.plan"
    p.write_text(json.dumps(_plan_with(lambda items: [i for i in items if i["command"] != 21])))
    r = _cli("fly", p, "--sitl", "--scene", BASE, "--json")
    assert r.returncode == 1 and "without landing" in r.stderr, r.stderr
    assert json.loads(r.stdout)["finished"] is False


def test_the_time_limit_grows_with_the_item_count(tmp_path):
    """D16: 20,000 waypoints at one spot fly for about 300 s simulated, beyond the old fixed 3 L / v + 120 s."""
    def many(items):
        wp = next(i for i in items if i["command"] == 16)
        return items[:3] + [dict(wp, doJumpId=k + 4) for k in range(20_000)] + items[-1:]

    p = tmp_path / "many.plan"
    p.write_text(json.dumps(_plan_with(many)))
    r = _cli("fly", p, "--sitl", "--scene", BASE, "--json", timeout=300)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["finished"] and out["waypoints_reached"] == out["waypoints"] > 20_000
