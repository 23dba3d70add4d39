"""show draws a mesh obstacle by its original triangles, and its convex parts with --parts."""

from __future__ import annotations

import numpy as np

from missionplan.view import view_data


def test_view_draws_the_triangles_and_optionally_the_parts(mesh_dir, mesh_scene):
    """The zone mesh holds the model's own faces once (not its parts); parts=True adds one layer of parts."""
    s = mesh_scene(mesh_dir, "torus.stl", [[0, 0, 3]])
    d = view_data(s)
    m = s.meshes[0]
    assert d.parts == () and len(d.meshes) == 1
    assert d.meshes[0].names == ("model",) and np.array_equal(d.meshes[0].triangles, m.faces)
    with_parts = view_data(s, parts=True)
    (p,) = with_parts.parts
    assert len(p.names) == len(s.obstacles) and len(p.triangles) == sum(len(o.polytope.triangles) for o in s.obstacles)


def test_show_parts_writes_a_png(mesh_dir, mesh_scene, tmp_path):
    """`missionplan show --parts` on a mesh scene writes the picture (exit 0)."""
    import yaml
    from typer.testing import CliRunner

    from missionplan.cli import app

    scene = tmp_path / "s.yaml"
    scene.write_text(yaml.safe_dump({
        "missionplan": 1, "start": [12.0, 0.0, 0.0], "vehicle": {"clearance": 0.5},
        "obstacles": [{"name": "model", "mesh": {"file": str(mesh_dir / "torus.stl")}}],
        "inspection_points": [[0.0, 0.0, 3.0], [7.0, 0.0, 3.0]],
        "planner": {"intermediate_points": 300, "global_intermediate_points": 200}}))
    out = tmp_path / "v.png"
    r = CliRunner().invoke(app, ["show", str(scene), "-o", str(out), "--parts"])
    assert r.exit_code == 0, r.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
