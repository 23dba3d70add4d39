"""The HTML page: self-contained, deterministic, merged layers; drawn by headless Chromium offline."""

from __future__ import annotations

import re

import numpy as np

from missionplan.view import write_view
from missionplan.view.html import DIV_ID, figure, html_page
from viewkit import make_mission, make_plan, make_scene, render

_URL_ATTR = re.compile(r"""\b(?:src|href|action|data)\s*=\s*["']?\s*(?:https?:)?//""", re.I)


def _outside_scripts(html: str) -> str:
    return re.sub(r"<script\b[^>]*>.*?</script>", "<script></script>", html, flags=re.S | re.I)


def _screenshot_stats(path):
    from PIL import Image

    img = np.asarray(Image.open(path).convert("RGB")).astype(int)
    flat = img.reshape(-1, 3)
    colours = len(np.unique(flat[:, 0] * 65536 + flat[:, 1] * 256 + flat[:, 2]))
    ink = float((flat.min(axis=1) < 235).mean())  # not white / near-white background
    vivid = float(((flat.max(axis=1) - flat.min(axis=1)) > 60).mean())  # tour, points, coloured meshes
    return img.shape[1], img.shape[0], colours, ink, vivid


def test_page_loads_nothing_by_reference(small):
    """No tag outside the inlined scripts points at a URL, and no script has a src: plotly.js is inline."""
    page = html_page(*small)
    assert "plotly.js v" in page  # the library itself is in the page
    assert not re.search(r"<script\b[^>]*\bsrc\s*=", page, re.I)
    assert not _URL_ATTR.search(_outside_scripts(page))
    assert "cdn.plot.ly" not in _outside_scripts(page)
    assert '"displaylogo":false' in page.replace(" ", "")


def test_page_is_deterministic_with_fixed_div_id(small):
    """Same inputs, same bytes; the div id is ours, not plotly's random one."""
    a = html_page(*small)
    b = html_page(*small)
    assert a == b
    assert f'id="{DIV_ID}"' in a


def test_traces_are_merged_per_layer(small):
    """One mesh per zone, one line trace per roadmap, one trace for all points; roadmaps start hidden."""
    scene, plan, mission = small
    fig = figure(scene, plan, mission)
    types = [t.type for t in fig.data]
    assert types.count("mesh3d") == len(plan.zones)
    roadmaps = [t for t in fig.data if t.name.startswith("roadmap ")]
    assert len(roadmaps) == len(plan.roadmaps)
    assert all(t.visible == "legendonly" for t in roadmaps)
    for t, r in zip(roadmaps, plan.roadmaps):
        assert len(t.x) == 3 * len(r.edges)  # two ends and a gap per edge
        assert np.isnan(np.asarray(t.x, float)[2::3]).all()
    pts = [t for t in fig.data if t.name.startswith("inspection points")]
    assert len(pts) == 1 and len(pts[0].x) == len(scene.points)


def test_hover_names_order_and_yaw(small):
    """Each inspection point's hover text gives its name, its place in the tour and its yaw."""
    scene, plan, mission = small
    fig = figure(scene, plan, mission)
    text = next(t for t in fig.data if t.name.startswith("inspection points")).text
    first = int(plan.order[0])
    assert text[first].startswith(f"{scene.point_names[first]} (point {first})<br>tour #1 of {len(scene.points)}")
    w = int(np.flatnonzero(mission.point == first)[0])
    assert f"yaw {mission.yaw[w]:.1f}°" in text[first]


def test_tour_direction_and_yaw_arrows_present(small):
    """The tour is coloured along its length, with direction cones; yaw arrows at every point."""
    scene, plan, mission = small
    fig = figure(scene, plan, mission)
    tour = next(t for t in fig.data if t.name == "tour" and t.showlegend is False)
    assert len(tour.line.color) == len(mission.polyline)
    assert tour.line.color[0] == 0.0 and tour.line.color[-1] == 1.0
    cones = [t for t in fig.data if t.type == "cone"]
    assert {t.name for t in cones} == {"tour direction", "yaw"}
    yaw = next(t for t in cones if t.name == "yaw")
    assert len(yaw.x) == len(scene.points)
    u, v = np.asarray(yaw.u, float), np.asarray(yaw.v, float)
    heading = np.mod(np.degrees(np.arctan2(u, v)), 360.0)
    expect = np.array([mission.yaw[np.flatnonzero(mission.point == i)[0]] for i in range(len(scene.points))])
    np.testing.assert_allclose(heading, expect, atol=1e-3)


def test_chromium_draws_page_offline(small, chromium, tmp_path):
    """Headless Chromium draws the plot (WebGL canvas and svg, a screenshot full of colour),
    logs no console error or plotly warning, and the page requests nothing from the network."""
    page = write_view(tmp_path / "view.html", *small)
    out = render(page, tmp_path, size=(1200, 900))
    assert out["returncode"] == 0, out["stderr"][-2000:]
    bad = [line for line in out["console"] if re.search(r"Uncaught|Error|WARN:", line)]
    assert not bad, bad
    assert out["netlog"], "chromium wrote no net log"
    assert out["requests"] == [], out["requests"]
    dom = out["dom"]
    assert f'id="{DIV_ID}"' in dom and "js-plotly-plot" in dom  # plotly ran on our div
    assert "gl-container" in dom and "<canvas" in dom and 'class="main-svg"' in dom
    assert "inspection points (12)" in dom  # the legend was laid out
    w, h, colours, ink, vivid = _screenshot_stats(out["screenshot"])
    assert (w, h) == (1200, 900)
    assert colours > 1000, colours
    assert ink > 0.05, ink
    assert vivid > 0.01, vivid


def test_network_detector_sees_a_fetch(chromium, tmp_path):
    """Control for the test above: a page that does load a URL is caught by the same check."""
    page = tmp_path / "fetches.html"
    page.write_text('<html><body><img src="https://cdn.example.com/x.png"><p>x</p></body></html>')
    out = render(page, tmp_path, size=(400, 300), budget_ms=2000)
    assert out["requests"] == ["https://cdn.example.com/x.png"]


def test_3600_point_page_under_20_mb_and_draws(chromium, tmp_path, record_property):
    """A 3,600-point scene (60 pylons, 500 roadmap nodes each, ~1e6 edges) stays under 20 MB
    (roadmap decimated) and Chromium still draws it offline."""
    scene = make_scene(pylons=60, per_pylon=60, name="scale-3600")
    plan = make_plan(scene, nodes_per_zone=500)
    mission = make_mission(scene, plan)
    assert len(scene.points) == 3600
    total = sum(len(r.edges) for r in plan.roadmaps)
    assert total > 500_000
    page = write_view(tmp_path / "big.html", scene, plan, mission)
    size = page.stat().st_size
    record_property("html_bytes", size)
    print(f"\n3600-point page: {size / 1e6:.2f} MB ({total} roadmap edges before decimation)")
    assert size < 20e6
    out = render(page, tmp_path, size=(1200, 900), budget_ms=30000)
    assert out["returncode"] == 0
    assert out["requests"] == []
    assert not [line for line in out["console"] if re.search(r"Uncaught|Error|WARN:", line)]
    assert "gl-container" in out["dom"] and "inspection points (3600)" in out["dom"]
    _, _, colours, ink, _ = _screenshot_stats(out["screenshot"])
    assert colours > 1000 and ink > 0.05
