"""``missionplan build`` through Typer's CliRunner on the tiny scene."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from pathlib import Path as _Path

_ROOT = _Path(__file__).resolve().parents[1]
BAD_SCENES = _ROOT / "tests" / "data" / "scenes" / "bad"
SCENES = _ROOT / "tests" / "data" / "scenes"
from missionplan.cli import app

runner = CliRunner()
TINY = SCENES / "tiny.yaml"


def _build(*args):
    return runner.invoke(app, ["build", *map(str, args)])


def test_build_writes_plan_and_waypoints_and_prints_report(tmp_path):
    for name in ("t.plan", "t.waypoints"):
        out = tmp_path / name
        r = _build(TINY, "-o", out)
        assert r.exit_code == 0, r.output + r.stderr
        assert out.is_file() and out.stat().st_size > 0
        assert "tour length" in r.stdout and "lower bound" in r.stdout and str(out) in r.stdout
    assert json.loads((tmp_path / "t.plan").read_text())["fileType"] == "Plan"
    assert (tmp_path / "t.waypoints").read_text().startswith("QGC WPL 110")


@pytest.mark.parametrize("extra, method, seed", [([], "hierarchical", 0), (["--flat"], "flat", 0),
                                                (["--no-refine"], "hierarchical", 0), (["--seed", "5"], "hierarchical", 5)])
def test_json_report_has_the_keys(tmp_path, extra, method, seed):
    """Each flag reaches the planner: the report names the method and the seed it ran with."""
    r = _build(TINY, "--json", *extra)
    assert r.exit_code == 0, r.output + r.stderr
    rep = json.loads(r.stdout)
    assert (rep["method"], rep["seed"]) == (method, seed)
    for key in ("tour_length", "lower_bound", "euclidean_tour", "bound_method", "zones", "timings"):
        assert key in rep
    assert rep["tour_length"] >= rep["lower_bound"] > 0
    assert {"graph", "paths", "tsp", "total"} <= set(rep["timings"])


def _one_line_error(r):
    assert r.exit_code == 2, (r.exit_code, r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), r.stderr
    assert "Traceback" not in r.stderr + r.stdout
    return lines[0]


@pytest.mark.parametrize("bad", ["box-min-not-below-max.yaml", "malformed.yaml", "point-inside-obstacle.yaml",
                                 "unknown-key.yaml", "nan-coordinate.yaml"])
def test_bad_scene_exit_2_one_line_no_output(tmp_path, bad):
    path = BAD_SCENES / bad
    expect = [ln.split(":", 1)[1].strip() for ln in path.read_text().splitlines() if ln.startswith("# expect:")]
    out = tmp_path / "new.plan"
    line = _one_line_error(_build(path, "-o", out))
    assert not out.exists()
    if expect:
        assert expect[0] in line
    kept = tmp_path / "kept.plan"
    kept.write_text("old contents")
    _one_line_error(_build(path, "-o", kept))
    assert kept.read_text() == "old contents"


def test_missing_scene_file_exit_2(tmp_path):
    out = tmp_path / "x.plan"
    line = _one_line_error(_build(tmp_path / "nope.yaml", "-o", out))
    assert "nope.yaml" in line and not out.exists()


def test_output_in_missing_folder_fails_before_planning(tmp_path, monkeypatch):
    import missionplan.planning.planner as plan_module

    def boom(*a, **k):
        raise AssertionError("planned despite a bad output path")

    monkeypatch.setattr(plan_module, "plan", boom)
    out = tmp_path / "no" / "such" / "x.plan"
    line = _one_line_error(_build(TINY, "-o", out))
    assert "does not exist" in line and not out.parent.exists()


@pytest.mark.parametrize("name", ["x.txt", "x", "x.kml"])
def test_unknown_suffix_exit_2(tmp_path, name):
    line = _one_line_error(_build(TINY, "-o", tmp_path / name))
    assert "unknown format" in line and not (tmp_path / name).exists()


def test_same_scene_and_seed_give_byte_identical_plan(tmp_path):
    a, b, c = tmp_path / "a.plan", tmp_path / "b.plan", tmp_path / "c.plan"
    for out, seed in ((a, "4"), (b, "4"), (c, "9")):
        assert _build(TINY, "-o", out, "--seed", seed).exit_code == 0
    assert a.read_bytes() == b.read_bytes()
    assert a.read_bytes() != c.read_bytes()


def test_workers_give_the_same_bytes_and_quiet_json_is_clean(tmp_path):
    a, b = tmp_path / "a.plan", tmp_path / "b.plan"
    assert _build(TINY, "-o", a, "--workers", "1").exit_code == 0
    r = _build(TINY, "-o", b, "--workers", "2", "--quiet", "--json")
    assert r.exit_code == 0, r.output + r.stderr
    assert a.read_bytes() == b.read_bytes()
    assert json.loads(r.stdout)["tour_length"] > 0  # stdout is exactly one JSON object


def test_build_reads_a_scene_from_a_pipe(tmp_path):
    """``missionplan build /dev/stdin`` fed by a pipe (a generator, a shell's <(...)): before, mmap failed with a traceback."""
    import os
    import subprocess
    import sys

    out = tmp_path / "piped.plan"
    proc = subprocess.run([sys.executable, "-m", "missionplan", "build", "/dev/stdin", "-o", str(out), "--quiet"],
                          input=TINY.read_bytes(), capture_output=True, cwd=tmp_path,
                          env=dict(os.environ, PYTHONPATH=str(_ROOT)))
    assert proc.returncode == 0, proc.stderr.decode()[-2000:]
    assert out.is_file() and b"Traceback" not in proc.stderr
    r = _build(TINY, "-o", tmp_path / "direct.plan")
    assert r.exit_code == 0 and (tmp_path / "direct.plan").read_bytes() == out.read_bytes()
