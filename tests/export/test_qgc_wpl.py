"""The QGC WPL 110 writer and reader."""

from __future__ import annotations

import numpy as np
import pytest

from missionplan.errors import ExportError, MissionFileError
from missionplan.export import home_position, load_flight_plan, mission_items, qgc_wpl_lines, read_qgc_wpl, write_qgc_wpl


def test_layout(mission):
    """Header, home as item 0 (frame 0, current 1, AMSL), then our items with seq from 1; 12 tab fields."""
    lines = list(qgc_wpl_lines(mission))
    assert lines[0] == "QGC WPL 110"
    rows = [ln.split("\t") for ln in lines[1:]]
    assert all(len(r) == 12 for r in rows)
    assert rows[0][:4] == ["0", "1", "0", "16"]
    lat, lon, alt = home_position(mission)
    assert float(rows[0][8]) == pytest.approx(lat, abs=1e-10) and float(rows[0][10]) == pytest.approx(alt, abs=1e-6)
    items = mission_items(mission)
    assert [int(r[0]) for r in rows[1:]] == list(range(1, len(items) + 1))
    assert [int(r[3]) for r in rows[1:]] == [i.command for i in items]
    assert all(r[1] == "0" for r in rows[1:])


def test_bytes_deterministic_lf(camera_mission, build_mission, tmp_path):
    a = write_qgc_wpl(camera_mission, tmp_path / "a.waypoints").read_bytes()
    b = write_qgc_wpl(build_mission(gimbal=True, camera=camera_mission.camera), tmp_path / "b.waypoints").read_bytes()
    assert a == b and b"\r" not in a and a.endswith(b"\n") and b" " not in a.split(b"\n", 1)[1]


def test_read_back(camera_mission, tmp_path):
    """Our reader returns home and the items to the written precision (1e-10 deg, 1e-6 elsewhere)."""
    path = write_qgc_wpl(camera_mission, tmp_path / "m.waypoints")
    home, items = read_qgc_wpl(path)
    assert np.allclose(home, home_position(camera_mission), atol=1e-6)
    want = mission_items(camera_mission)
    assert [(i.command, i.frame) for i in items] == [(i.command, i.frame) for i in want]
    got = np.array([i.all_params for i in items])
    ref = np.array([i.all_params for i in want])
    assert np.allclose(got, ref, atol=1e-6, equal_nan=True)
    fp = load_flight_plan(path, origin=camera_mission.origin)
    assert np.allclose(fp.positions, camera_mission.positions, atol=1e-4)
    assert np.allclose(fp.start, camera_mission.start, atol=1e-4)


def test_no_origin(build_mission, tmp_path):
    with pytest.raises(ExportError, match="origin"):
        write_qgc_wpl(build_mission(origin=None), tmp_path / "m.waypoints")
    assert not (tmp_path / "m.waypoints").exists()


@pytest.mark.parametrize("content, match", [
    ("", "not a QGC WPL"),
    ("QGC WPL 120\n", "only 'QGC WPL 110'"),
    ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t45\t9\n", "12 fields"),
    ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t45\t9\tx\t1\n", "not numbers"),
    ("QGC WPL 110\n1\t1\t0\t16\t0\t0\t0\t0\t45\t9\t100\t1\n", "sequence number 1, expected 0"),
])
def test_malformed(tmp_path, content, match):
    path = tmp_path / "bad.waypoints"
    path.write_text(content)
    with pytest.raises(MissionFileError, match=match):
        read_qgc_wpl(path)
