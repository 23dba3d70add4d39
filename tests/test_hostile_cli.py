"""Hostile input at the command line: one ``error:`` line, exit 2, strict JSON (issue 15)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from missionplan.cli.app import json_text
from missionplan.errors import SceneError

HOSTILE = Path(__file__).resolve().parent / "data" / "hostile"
ROOT = Path(__file__).resolve().parents[1]


def _cli(*args, timeout=60):
    return subprocess.run([sys.executable, "-m", "missionplan", *map(str, args)], capture_output=True, text=True,
                          cwd=ROOT, timeout=timeout)


def one_line_error(r, code=2):
    assert r.returncode == code, (r.returncode, r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), r.stderr
    assert "Traceback" not in r.stderr + r.stdout and "Usage" not in r.stderr
    return lines[0]


@pytest.mark.parametrize("args, needle", [
    (("build", HOSTILE / "base.yaml", "--seed", "-1"), "--seed"),
    (("build", HOSTILE / "base.yaml", "--seed", str(2**64)), "9223372036854775807"),
    (("fly", HOSTILE), "directory"),
    (("check", HOSTILE, "--scene", HOSTILE / "base.yaml"), ""),
    (("nosuchcommand",), "nosuchcommand"),
])
def test_usage_errors_are_one_line(args, needle):
    assert needle in one_line_error(_cli(*args))


def test_seed_limit_is_the_scenes():
    from missionplan.scene import parse_scene

    base = {"missionplan": 1, "start": [0, 0, 0], "inspection_points": [[3, 0, 2]]}
    assert parse_scene({**base, "planner": {"seed": 2**63 - 1}}).planner.seed == 2**63 - 1
    with pytest.raises(SceneError, match="planner.seed"):
        parse_scene({**base, "planner": {"seed": 2**63}})


def test_help_and_version_still_work():
    r = _cli("build", "--help")
    assert r.returncode == 0 and "SCENE" in r.stdout.upper()
    r = _cli("--version")
    assert r.returncode == 0 and r.stdout.startswith("missionplan ")


def test_json_text_is_strict():
    text = json_text({"a": float("inf"), "b": [float("nan"), 1.5], "c": {"d": -float("inf")}})
    assert json.loads(text, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}")) == {
        "a": None, "b": [None, 1.5], "c": {"d": None}}


def test_advice_names_the_radius_when_edges_are_too_short():
    """edge_radius 1e-9: more samples cannot connect anything; the advice is the radius, not the count."""
    from missionplan.errors import UnreachableError
    from missionplan.planning import plan
    from missionplan.scene import parse_scene

    base = {"missionplan": 1, "start": [0, -5, 0], "ground": 0.0,
            "obstacles": [{"box": {"min": [0, 0, 0], "max": [2, 2, 5]}}],
            "inspection_points": [[3, 1, 2], [-1, 1, 3], [1, 3, 4]],
            "planner": {"intermediate_points": 200, "global_intermediate_points": 200}}
    for key, knob in (("edge_radius", "planner.edge_radius"), ("global_edge_radius", "planner.global_edge_radius")):
        sc = parse_scene({**base, "planner": {**base["planner"], key: 1e-9}})
        with pytest.raises(UnreachableError, match=f"raise {knob} "):
            plan(sc)
