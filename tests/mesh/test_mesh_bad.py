"""Bad mesh input: exit 2, one line naming the field and the file, no traceback, nothing written."""

from __future__ import annotations

import struct

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from missionplan.cli import app

runner = CliRunner()


def _stl(tris: np.ndarray) -> bytes:
    """A binary STL of triangles (k, 3, 3)."""
    out = [b"\0" * 80, struct.pack("<I", len(tris))]
    for t in tris:
        out.append(struct.pack("<12fH", 0, 0, 0, *np.asarray(t, float).ravel(), 0))
    return b"".join(out)


def _box(scale: float = 1.0) -> np.ndarray:
    import trimesh

    return trimesh.creation.box(extents=[scale, scale, scale]).triangles


CASES = {
    "missing": (None, r"no such file"),
    "folder": ("DIR", r"is a folder"),
    "empty": (b"", r"is empty"),
    "garbage": (b"\x13\x37 not a mesh at all \xff" * 7, r"(not a readable STL mesh|has no faces)"),
    "nan": (_stl(np.where(np.arange(108).reshape(12, 3, 3) == 4, np.nan, _box())), r"vertex \d+ is not finite"),
    "no-faces": (b"solid x\nendsolid x\n", r"has no faces"),
    "huge": (_stl(_box(20_000.0)), r"larger than 10000 m: wrong units\? set obstacles\[model\]\.mesh\.scale"),
    "tiny": (_stl(_box(0.005)), r"smaller than 0\.01 m: wrong units\? set obstacles\[model\]\.mesh\.scale"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_mesh_file_is_exit_2_naming_field_and_file(tmp_path, case):
    """Each broken model file: exit 2, one line naming obstacles[model].mesh.file and the file; no output written."""
    content, pattern = CASES[case]
    model = tmp_path / "model.stl"
    if content == "DIR":
        model.mkdir()
    elif content is not None:
        model.write_bytes(content)
    scene = tmp_path / "s.yaml"
    scene.write_text(yaml.safe_dump({
        "missionplan": 1, "origin": {"lat": 45.0, "lon": 9.0, "alt": 0.0}, "start": [30.0, 0.0, 0.0],
        "obstacles": [{"name": "model", "mesh": {"file": "model.stl"}}], "inspection_points": [[25.0, 0.0, 2.0]]}))
    out = tmp_path / "out.plan"
    r = runner.invoke(app, ["build", str(scene), "-o", str(out)])
    text = (r.stderr if hasattr(r, "stderr") else r.output).strip()
    assert r.exit_code == 2, text
    assert "Traceback" not in r.output and len(text.splitlines()) == 1, text
    assert "obstacles[model].mesh.file" in text and "model.stl" in text, text
    import re

    assert re.search(pattern, text), text
    assert not out.exists()


def test_more_faces_than_the_limit_names_it_and_how_to_decimate(tmp_path, monkeypatch):
    """A model over MAX_FACES is refused before any decomposition, naming the limit and a decimation tool."""
    from missionplan.errors import SceneError
    from missionplan.geometry import mesh as meshmod

    monkeypatch.setattr(meshmod, "MAX_FACES", 10)
    (tmp_path / "model.stl").write_bytes(_stl(_box(2.0)))
    with pytest.raises(SceneError, match=r"has 12 faces, more than the limit 10; decimate it first"):
        meshmod.load_mesh(tmp_path / "model.stl", name="model", where="obstacles[model].mesh.file")


@pytest.mark.parametrize("field, value, pattern", [
    ("concavity", 0.0, r"obstacles\[model\]\.mesh\.concavity: must be in \[0\.01, 1\]"),
    ("scale", -1.0, r"obstacles\[model\]\.mesh\.scale: must be positive"),
    ("translate", [0, 0], r"obstacles\[model\]\.mesh\.translate: must be a list of three numbers"),
    ("colour", 1, r"obstacles\[model\]\.mesh\.colour: unknown key"),
])
def test_bad_mesh_fields(tmp_path, field, value, pattern):
    """The mesh mapping's own fields are checked like any other."""
    from missionplan.errors import SceneError
    from missionplan.scene import parse_scene

    (tmp_path / "model.stl").write_bytes(_stl(_box(2.0)))
    raw = {"missionplan": 1, "start": [30.0, 0.0, 0.0], "inspection_points": [[25.0, 0.0, 2.0]],
           "obstacles": [{"name": "model", "mesh": {"file": "model.stl", field: value}}]}
    with pytest.raises(SceneError, match=pattern):
        parse_scene(raw, source=str(tmp_path / "s.yaml"))
